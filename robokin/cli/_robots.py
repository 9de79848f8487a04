"""``robokin robots``: the bundled robots, read without building their chains.

The listing reads each file's joints with the standard library's XML parser (a few
milliseconds), so the command starts in a fraction of a second; ``--solvers`` builds every
chain (URDF reader and solver registry) to name the analytic solver that matches it.
"""

from __future__ import annotations

import argparse
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import TextIO

from .. import robots
from ._common import Parser, table

#: Joint types that are chain variables (unless they mimic another joint).
_MOVING = {"revolute": "R", "continuous": "R", "prismatic": "P"}


def configure(p: Parser) -> None:
    """Add the options of ``robokin robots``."""
    p.add_argument(
        "--solvers",
        action="store_true",
        help="also name the analytic solver that matches each robot (loads every chain; slower)",
    )


def joint_types(file: Path) -> str:
    """``"RRP…"``: the variables on the path from the root link to the tip (``tool0``, or the leaf).

    Only the bundled files are read this way; they are trusted, well-formed URDF.
    """
    robot = ET.parse(file).getroot()
    parent_joint = {j.find("child").get("link"): j for j in robot.iter("joint")}  # type: ignore[union-attr]
    links = [link.get("name") for link in robot.iter("link")]
    parents = {j.find("parent").get("link") for j in parent_joint.values()}  # type: ignore[union-attr]
    leaves = [name for name in links if name not in parents and name in parent_joint]
    tip = "tool0" if "tool0" in links else (leaves[0] if len(leaves) == 1 else None)
    kinds: list[str] = []
    link = tip
    while link in parent_joint:
        joint = parent_joint[link]
        kind = _MOVING.get(joint.get("type", ""))
        if kind is not None and joint.find("mimic") is None:
            kinds.append(kind)
        link = joint.find("parent").get("link")  # type: ignore[union-attr]
    return "".join(reversed(kinds))


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """List the bundled robots: name, dof, joint types (and the analytic solver)."""
    rows = []
    for name in robots.names():
        types = joint_types(robots.path(name))
        cells = [name, f"dof={len(types)}", f"joints={types}"]
        if args.solvers:
            chain = robots.load(name)
            cells.append(f"analytic={chain.analytic_solver or '-'}")
        rows.append(cells)
    out.write(table(None, rows) + "\n")
    return 0
