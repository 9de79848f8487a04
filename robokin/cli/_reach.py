"""``robokin reach``: compute a reachability map of a robot and save it (``robokin.workspace``)."""

from __future__ import annotations

import argparse
from typing import Any, TextIO

from ._common import Parser, count, load, positive, robot_arguments

__all__ = ["configure", "run"]


def configure(p: Parser) -> None:
    """Add the options of ``robokin reach``."""
    robot_arguments(p)
    p.add_argument(
        "--resolution", type=positive(float), default=0.05, metavar="M", help="voxel edge [m] (default 0.05)"
    )
    p.add_argument(
        "--orientations", type=positive(int), default=64, metavar="N",
        help="orientations per voxel, evenly on SO(3) (default 64)",
    )  # fmt: skip
    p.add_argument(
        "--workers", type=count, metavar="W",
        help="Dask worker processes of a local cluster; 0 computes in this process "
        "(default: a local cluster with one worker per core for large maps when Dask is installed)",
    )  # fmt: skip
    p.add_argument(
        "--bounds", nargs=6, type=float, metavar=("XMIN", "XMAX", "YMIN", "YMAX", "ZMIN", "ZMAX"),
        help="box to map [m] (default: the cube around the arm's reach)",
    )  # fmt: skip
    p.add_argument("--solver", default="auto", metavar="NAME", help="IK solver (default: auto)")
    p.add_argument("--seed", type=count, default=0, help="seed of numerical solvers' restarts (default 0)")
    p.add_argument("--chunk", type=positive(int), metavar="V", help="voxels per task (default: automatic)")
    p.add_argument("--out", default="reach.npz", metavar="MAP.npz", help="output file (default reach.npz)")
    p.add_argument("--png", metavar="SLICE.png", help="also plot the z slice through the reach centre")
    bar = p.add_mutually_exclusive_group()
    bar.add_argument(
        "--progress", dest="progress", action="store_true", default=None, help="show a progress bar"
    )
    bar.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Compute the map, save it and print a summary; errors are RobokinErrors (one line)."""
    from ..workspace import reachability_map

    stream = out
    chain = load(args)
    client: Any
    if args.workers is None:
        client = None
    elif args.workers == 0:
        client = "process"
    else:
        client = "local"
    bounds = None if args.bounds is None else [args.bounds[0:2], args.bounds[2:4], args.bounds[4:6]]
    rmap = reachability_map(
        chain,
        args.resolution,
        args.orientations,
        bounds=bounds,
        solver=args.solver,
        client=client,
        workers=args.workers or None,
        chunk=args.chunk,
        seed=args.seed,
        progress=args.progress,
    )
    path = rmap.save(args.out)
    info = rmap.info
    index = rmap.index
    stream.write(
        f"{chain.dof}-joint arm {chain.base_link} -> {chain.tip_link}, solver {info['solver']}: "
        f"{rmap.grid.count} voxels of {rmap.resolution:g} m x {rmap.rotations.shape[0]} orientations, "
        f"{info['solves']} solves in {info['seconds']:.1f} s "
        f"({info['executor']}, {info['workers']} worker(s))\n"
        f"reachable voxels: {int((index > 0).sum())}; mean index over them: "
        f"{float(index[index > 0].mean()) if (index > 0).any() else 0.0:.3f}\n"
        f"wrote {path}\n"
    )
    if args.png:
        centre = info["reach_centre"][2]
        value = (
            centre
            if rmap.grid.lower[2] <= centre <= rmap.grid.lower[2] + (rmap.shape[2] - 1) * rmap.resolution
            else None
        )
        rmap.plot_slice(args.png, axis="z", value=value)
        stream.write(f"wrote {args.png}\n")
    return 0
