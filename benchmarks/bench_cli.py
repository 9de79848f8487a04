"""Start-up time of the ``robokin`` command: ``robokin robots`` against ``python -c pass``.

Run: ``python benchmarks/bench_cli.py [--quick]`` from the repository root. Each command runs in
a fresh interpreter; the figures are medians of the wall-clock times. The machine is shared, so
read the ratios to ``python -c pass`` and ``import robokin`` measured in the same run.

``robokin robots`` reads the bundled files without the URDF reader, the solvers or the viewer
(issue 16.6: at most 0.3 s); ``robokin fk`` loads a URDF and pays for yourdfpy and the file.

The processes may cache bytecode (in a temporary ``PYTHONPYCACHEPREFIX``, even when the
environment sets ``PYTHONDONTWRITEBYTECODE``), as an installed package does: otherwise every
start would compile robokin's sources again and the figures would measure the compiler.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks._common import table

#: Issue 16.6: commands that load no URDF start within this [s].
TARGET_SECONDS = 0.3


def _command() -> list[str]:
    script = Path(sys.executable).with_name("robokin")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "robokin.cli"]


def _median_wall(argv: list[str], repeat: int, env: dict[str, str]) -> float:
    samples = []
    subprocess.run(argv, capture_output=True, check=True, env=env)  # warm the file and bytecode caches
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(argv, capture_output=True, check=True, env=env)
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (smoke test)")
    args = parser.parse_args(argv)
    repeat = 3 if args.quick else 11
    cases = {
        "python -c pass": [sys.executable, "-c", "pass"],
        "python -c 'import numpy'": [sys.executable, "-c", "import numpy"],
        "python -c 'import robokin'": [sys.executable, "-c", "import robokin"],
        "robokin robots": [*_command(), "robots"],
        "robokin --help": [*_command(), "--help"],
        "robokin fk puma560 0 0 0 0 0 0": [*_command(), "fk", "puma560", *["0"] * 6],
    }
    env = dict(os.environ)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    with tempfile.TemporaryDirectory(prefix="robokin-bench-pycache-") as cache:
        env["PYTHONPYCACHEPREFIX"] = cache
        times = {name: _median_wall(cmd, repeat, env) for name, cmd in cases.items()}
    base = times["python -c pass"]
    rows = []
    for name, seconds in times.items():
        target = f"≤ {TARGET_SECONDS:g}" if name in ("robokin robots", "robokin --help") else ""
        rows.append([name, f"{seconds:.3f}", f"{seconds / base:.1f}×", f"+{seconds - base:.3f}", target])
    print(
        table(
            f"robokin command start-up (median of {repeat} fresh processes)",
            ["command", "wall [s]", "vs python -c pass", "extra [s]", "target [s]"],
            rows,
        )
    )


if __name__ == "__main__":
    main()
