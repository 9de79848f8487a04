"""Run every benchmark: ``python benchmarks/run.py [--quick] [--peers]``.

The benchmarks that time robokin beside peer libraries (``bench_collision``: pinocchio + coal and
python-fcl; ``bench_families``: EAIK) need the peers' environment (see ``docs/peers.md``) and run
only with ``--peers``; ``compare_peers.py`` is run on its own.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

#: Benchmarks that import peer libraries (run them in the peers' environment, with --peers).
PEER_BENCHMARKS = frozenset({"bench_collision", "bench_families"})


def main() -> None:
    args = sys.argv[1:]
    quick = ["--quick"] if "--quick" in args else []
    folder = Path(__file__).resolve().parent
    for info in sorted(pkgutil.iter_modules([str(folder)]), key=lambda m: m.name):
        if not info.name.startswith("bench_"):
            continue
        if info.name in PEER_BENCHMARKS and "--peers" not in args:
            print(f"({info.name}: needs the peers' environment; run with --peers there)\n")
            continue
        module = importlib.import_module(f"benchmarks.{info.name}")
        if inspect.signature(module.main).parameters:
            module.main(quick)
        else:  # a benchmark that reads sys.argv itself
            saved, sys.argv = sys.argv, [info.name, *quick]
            try:
                module.main()
            finally:
                sys.argv = saved
        print()


if __name__ == "__main__":
    main()
