"""``robokin fk``: the tip pose (or a link's) at given joint values."""

from __future__ import annotations

import argparse
from typing import TextIO

from ..errors import UnknownNameError
from ._common import (
    CommandError,
    Parser,
    digits_argument,
    joint_values,
    load,
    number,
    pose_lines,
    robot_arguments,
)


def configure(p: Parser) -> None:
    """Add the options of ``robokin fk``."""
    robot_arguments(p)
    p.add_argument("q", nargs="+", type=number, help="joint values [rad or m; deg with --deg]")
    p.add_argument("--link", metavar="LINK", help="evaluate this link's frame instead of the tip")
    p.add_argument(
        "--deg", action="store_true", help="revolute joint values (and the printed rpy) in degrees"
    )
    digits_argument(p)


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Print ``T_base_tip`` (or ``T_base_link``) with its rpy and quaternion."""
    chain = load(args)
    q = joint_values(args.q, args.deg, chain, "fk")
    frame = "link" if args.link else "tip"
    name = f"T_base_{frame} ({chain.base_link} → {args.link or chain.tip_link})"
    try:
        T = chain.fk(q, args.link)
    except UnknownNameError as exc:
        raise CommandError(f"--link {exc.name!r}: {exc}") from None
    out.write("\n".join(pose_lines(T, name, args.digits, args.deg)) + "\n")
    return 0
