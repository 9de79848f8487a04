"""``robokin links``: the tree of links and joints of a URDF (types, axes, limits).

It reads the file without building a chain, so it also lists trees that no chain could be built
from (floating or planar joints, several branches, no moving joint): use it to choose ``--base``
and ``--tip`` for the other commands.
"""

from __future__ import annotations

import argparse
from typing import TextIO

from ._common import Parser, cli_wording, robot_arguments, robot_source


def configure(p: Parser) -> None:
    """Add the options of ``robokin links``."""
    robot_arguments(p, chain=False)


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Print the file's tree, then the reader's findings."""
    from .._urdf import urdf_structure

    packages = dict(args.package) if args.package else None
    structure = urdf_structure(robot_source(args), package_dirs=packages)
    out.write(f"{structure}\n")
    leaves = ", ".join(structure.leaves) or "none"
    out.write(f"roots: {', '.join(structure.roots)}   leaves (candidate --tip): {leaves}\n")
    for warning in structure.warnings:
        out.write(f"warning: {cli_wording(warning)}\n")
    return 0
