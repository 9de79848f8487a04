"""The ``robokin reach`` command: compute a reachability map of a robot and save it.

The ``robokin`` command line (``robokin.cli``) registers it with :func:`add_reach_parser`; the
command runs :func:`run_reach`.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from typing import Any, TextIO

from .. import robots
from .._chain import Chain
from ..errors import InputError, UnknownNameError
from ._run import reachability_map

__all__ = ["add_reach_parser", "run_reach"]

HELP = "compute a reachability map (voxels x orientations) of a robot and save it as .npz"


def _positive(kind: type) -> Any:
    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a {kind.__name__}") from None
        if not math.isfinite(value) or value <= 0:
            raise argparse.ArgumentTypeError(f"{text!r} must be positive")
        return value

    return parse


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return value


def add_reach_parser(
    subparsers: Any, parents: Sequence[argparse.ArgumentParser] = ()
) -> argparse.ArgumentParser:
    """Add the ``reach`` command to the ``robokin`` command's subparsers.

    Args:
        subparsers: The object returned by ``ArgumentParser.add_subparsers``.
        parents: Parsers whose options the command shares (``-v/--verbose``).

    Returns:
        The command's parser; its default ``run`` is :func:`run_reach`.
    """
    p: argparse.ArgumentParser = subparsers.add_parser(
        "reach", help=HELP, description=HELP, parents=list(parents)
    )
    p.set_defaults(run=run_reach)
    p.add_argument("robot", help=f"a bundled robot ({', '.join(robots.names())}) or the path of a URDF file")
    p.add_argument("--base", metavar="LINK", help="base link (default: the URDF's root link)")
    p.add_argument("--tip", metavar="LINK", help="tip link (default: the single leaf below the base)")
    p.add_argument(
        "--package", action="append", metavar="NAME=DIR", help="folder of a ROS package (repeatable)"
    )
    p.add_argument(
        "--resolution", type=_positive(float), default=0.05, metavar="M", help="voxel edge [m] (default 0.05)"
    )
    p.add_argument(
        "--orientations", type=_positive(int), default=64, metavar="N",
        help="orientations per voxel, evenly on SO(3) (default 64)",
    )  # fmt: skip
    p.add_argument(
        "--workers", type=_count, metavar="W",
        help="Dask worker processes of a local cluster; 0 computes in this process "
        "(default: a local cluster with one worker per core for large maps when Dask is installed)",
    )  # fmt: skip
    p.add_argument(
        "--bounds", nargs=6, type=float, metavar=("XMIN", "XMAX", "YMIN", "YMAX", "ZMIN", "ZMAX"),
        help="box to map [m] (default: the cube around the arm's reach)",
    )  # fmt: skip
    p.add_argument("--solver", default="auto", metavar="NAME", help="IK solver (default: auto)")
    p.add_argument("--seed", type=_count, default=0, help="seed of numerical solvers' restarts (default 0)")
    p.add_argument("--chunk", type=_positive(int), metavar="V", help="voxels per task (default: automatic)")
    p.add_argument("--out", default="reach.npz", metavar="MAP.npz", help="output file (default reach.npz)")
    p.add_argument("--png", metavar="SLICE.png", help="also plot the z slice through the reach centre")
    bar = p.add_mutually_exclusive_group()
    bar.add_argument(
        "--progress", dest="progress", action="store_true", default=None, help="show a progress bar"
    )
    bar.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    return p


def _load(args: argparse.Namespace) -> Chain:
    spec: str = args.robot
    packages = None
    if args.package:
        packages = {}
        for item in args.package:
            name, sep, folder = item.partition("=")
            if not sep or not name or not folder:
                raise InputError(f"--package expects NAME=DIR; got {item!r}")
            packages[name] = folder
    if spec in robots.names():
        return robots.load(spec, args.base, args.tip, package_dirs=packages)
    if os.path.exists(spec) or spec.lower().endswith((".urdf", ".xml", ".xacro")) or os.sep in spec:
        return Chain.from_urdf(spec, args.base, args.tip, package_dirs=packages)
    unknown = UnknownNameError("robot", spec, robots.names())
    raise InputError(f"{unknown}; or give the path of a URDF file")


def run_reach(args: argparse.Namespace, out: TextIO | None = None, err: TextIO | None = None) -> int:
    """Run ``robokin reach``: compute the map, save it, print a summary.

    Args:
        args: Parsed arguments of the ``reach`` parser.
        out: Where the summary goes (default: standard output).
        err: Where the progress bar goes when shown (default: standard error).

    Returns:
        Exit status 0.

    Raises:
        RobokinError: A bad robot, option or solver (the ``robokin`` command prints it in one line).
    """
    stream = sys.stdout if out is None else out
    chain = _load(args)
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
