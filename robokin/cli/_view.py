"""``robokin view``: a robot (and the IK solutions of a target) in the browser viewer."""

from __future__ import annotations

import argparse
from typing import TextIO

from ._common import (
    CommandError,
    Parser,
    all_solutions,
    joint_values,
    load,
    number,
    robot_arguments,
    solutions_table,
    target_from_numbers,
)
from ._show import show, viewer_arguments


def configure(p: Parser) -> None:
    """Add the options of ``robokin view``."""
    robot_arguments(p)
    p.add_argument(
        "--q",
        nargs="+",
        type=number,
        metavar="Q",
        help="joint values to show (default: zeros, or the middle of the limits where 0 is outside them)",
    )
    p.add_argument(
        "--ik",
        nargs="+",
        type=number,
        metavar="V",
        help="a target whose IK solutions to show: x y z roll pitch yaw, x y z qw qx qy qz, or 16 numbers",
    )
    p.add_argument("--deg", action="store_true", help="angles in degrees")
    viewer_arguments(p)


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Show the robot at ``--q`` (and the solutions of ``--ik``)."""
    chain = load(args)
    q = None if args.q is None else joint_values(args.q, args.deg, chain, "--q")
    target = None
    solutions = None
    if args.ik is not None:
        target = target_from_numbers(args.ik, args.deg, "--ik", err)
        solutions = all_solutions(chain, target)
        if len(solutions) == 0:
            raise CommandError("the --ik target is out of reach: no IK solution to show")
        out.write(solutions_table(chain, solutions, 6, args.deg) + "\n")
    return show(chain, q, target, solutions, args, out, fallback_html=None)
