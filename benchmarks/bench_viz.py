"""Viewer scenes: HTML size and headless-Chromium render time for 0, 2, 8 and 16 IK-style ghosts.

Run: ``python benchmarks/bench_viz.py`` (``--quick``: the vendor UR5 only, 0 and 8 ghosts;
``--robots ur5-vendor puma560 --ghosts 0 16``: a selection; ``--max-triangles N``: simplified).
Robots: the UR5 and Panda of ``example-robot-data`` with their vendor meshes, and the bundled
robots. For each ghost count the scene is saved with ``Viewer.save_html`` and opened from
``file://`` in Debian's headless Chromium (flags of ``tests/browser.py``, SwiftShader WebGL);
each load in a fresh browser (cold: no compiled shaders or scripts kept from an earlier page);
"first frame" is the page's own time from the navigation until its first frame showing the
whole scene has been drawn and its pixels exist (``viewer.robokinDrawn``), "wall" the time
``driver.get`` until then, both the median of ``--repeat`` loads; the load average of the machine
is printed with each row. The machine is shared, so
compare each row with the robot alone measured in the same run (the ratio columns).
"""

from __future__ import annotations

import argparse
import os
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


def _render_seconds(page: Path, repeat: int) -> tuple[float, float, str]:
    """Median ``(first frame, wall)`` seconds of ``repeat`` cold loads of ``page``, and the renderer.

    Every load gets a fresh browser (a new profile): a browser that has shown a page before
    keeps its compiled shaders and scripts, which hides most of the cost. "first frame": the
    page's own clock from the navigation's start until its first frame showing the whole scene
    has been drawn (``viewer.robokinDrawn``, set after its pixels are read back); "wall": from
    ``driver.get`` until then, as a user waits.
    """
    drawn, wall = [], []
    renderer = ""
    for _ in range(repeat):
        with chromium() as driver:
            driver.set_page_load_timeout(600)
            driver.set_script_timeout(600)
            start = time.perf_counter()
            driver.get(page.as_uri())
            while (ms := driver.execute_script("return viewer.robokinDrawn;")) is None:
                time.sleep(0.05)
            wall.append(time.perf_counter() - start)
            drawn.append(float(ms) / 1e3)
            renderer = str(driver.execute_script("return viewer.robokinRenderer.name;"))
    return statistics.median(drawn), statistics.median(wall), renderer


def _load_average() -> str:
    return " ".join(f"{x:.1f}" for x in os.getloadavg())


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
    renderer = ""
    with tempfile.TemporaryDirectory() as folder:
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
                load = _load_average()
                seconds, wall, renderer = _render_seconds(page, repeat)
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
                        f"{wall:.1f}",
                        load,
                    )
                )
                print(*rows[-1], flush=True)
    header = ("robot", "ghosts", "HTML [MB]", "× alone", "first frame [s]", "× alone", "wall [s]", "load avg")
    title = f"Saved viewer scenes, cold loads in headless Chromium ({renderer}), median of {repeat}"
    print(table(title, header, rows))


if __name__ == "__main__":
    main()
