"""Viewer scenes: HTML size and headless-Chromium render time for 0, 2, 8 and 16 IK-style ghosts.

Run: ``python benchmarks/bench_viz.py`` (``--quick``: the vendor UR5 only, 0 and 8 ghosts;
``--robots ur5-vendor puma560 --ghosts 0 16``: a selection; ``--max-triangles N``: simplified).
Robots: the UR5 and Panda of ``example-robot-data`` with their vendor meshes, and the bundled
robots. For each ghost count the scene is saved with ``Viewer.save_html`` and opened from
``file://`` in Debian's headless Chromium (flags of ``tests/browser.py``, SwiftShader WebGL);
"render" is the wall time from the navigation until the first frame has been drawn and read
back (``viewer.capture_image()``), the median of ``--repeat`` loads. The machine is shared, so
compare each row with the robot alone measured in the same run (the ratio columns).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

import robokin.robots
from benchmarks._common import table
from robokin import Chain
from robokin.viz import Viewer

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from browser import chromium  # noqa: E402  (tests/ on the path first)
from third_party import ERD_ARMS, erd_package_dirs, erd_root  # noqa: E402

GHOSTS = (0, 2, 8, 16)


def _robots(quick: bool, only: list[str] | None) -> dict[str, Chain]:
    chains: dict[str, Chain] = {}
    root = erd_root()
    vendor = ("ur5",) if quick else ("ur5", "panda")
    if root is not None:
        for name in vendor:
            if only and f"{name}-vendor" not in only:
                continue
            arm = ERD_ARMS[name]
            path = root / "robots" / arm.urdf
            chains[f"{name}-vendor"] = Chain.from_urdf(
                path, arm.base, arm.tip, package_dirs=erd_package_dirs()
            )
    if not quick:
        for name in robokin.robots.names():
            if not only or name in only:
                chains[name] = robokin.robots.load(name)
    return chains


def _render_seconds(driver: object, page: Path, repeat: int) -> float:
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        driver.get(page.as_uri())  # type: ignore[attr-defined]
        driver.execute_script("return viewer.capture_image().length;")  # type: ignore[attr-defined]
        samples.append(time.perf_counter() - start)
    return statistics.median(samples)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the vendor UR5 only, 0 and 8 ghosts, one load")
    parser.add_argument("--repeat", type=int, default=3, help="page loads per scene (median)")
    parser.add_argument("--max-triangles", type=int, default=None, help="display simplification budget")
    parser.add_argument("--robots", nargs="+", help="only these (ur5-vendor, panda-vendor, bundled names)")
    parser.add_argument("--ghosts", nargs="+", type=int, help=f"ghost counts (default {GHOSTS})")
    args = parser.parse_args(argv)
    ghost_counts = tuple(args.ghosts) if args.ghosts else ((0, 8) if args.quick else GHOSTS)
    repeat = 1 if args.quick else args.repeat
    rows = []
    with tempfile.TemporaryDirectory() as folder, chromium() as driver:
        driver.set_page_load_timeout(600)
        driver.set_script_timeout(600)
        for name, chain in _robots(args.quick, args.robots).items():
            rng = np.random.default_rng(0)
            lower = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
            upper = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
            base_size = base_time = None
            for k in ghost_counts:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    with Viewer(chain, serve=False, max_triangles=args.max_triangles) as viewer:
                        if k:
                            viewer.show_solutions(rng.uniform(lower, upper, size=(k, chain.dof)))
                        page = viewer.save_html(Path(folder) / f"{name}_{k}.html")
                size = page.stat().st_size
                seconds = _render_seconds(driver, page, repeat)
                base_size = base_size or size
                base_time = base_time or seconds
                rows.append(
                    (
                        name,
                        k,
                        f"{size / 1e6:.2f}",
                        f"{size / base_size:.2f}",
                        f"{seconds:.1f}",
                        f"{seconds / base_time:.1f}",
                    )
                )
                print(*rows[-1], flush=True)
    header = ("robot", "ghosts", "HTML [MB]", "× alone", "render [s]", "× alone")
    print(table("Saved viewer scenes (median render of headless Chromium loads)", header, rows))


if __name__ == "__main__":
    main()
