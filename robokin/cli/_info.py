"""``robokin info``: joints, limits, screw axes, home pose and analytic solver of a robot."""

from __future__ import annotations

import argparse
from typing import TextIO

from ._common import Parser, cli_wording, digits_argument, load, num, robot_arguments, row, table


def configure(p: Parser) -> None:
    """Add the options of ``robokin info``."""
    robot_arguments(p)
    digits_argument(p)


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Print the chain's description."""
    chain = load(args)
    digits = args.digits
    name = chain.metadata.get("robot_name") or args.robot
    out.write(f"robot: {name}   {chain!r}\n")
    out.write(f"base link: {chain.base_link}   tip link: {chain.tip_link}\n\n")
    rows = [
        [j, str(t), num(lo, digits), num(hi, digits), num(v, digits)]
        for j, t, lo, hi, v in zip(
            chain.joint_names, chain.joint_types, chain.lower, chain.upper, chain.velocity_limits, strict=True
        )
    ]
    out.write("joints [rad or m; velocity rad/s or m/s]:\n")
    out.write(table(["name", "type", "lower", "upper", "velocity"], rows) + "\n\n")
    for title, screws in (("space screws S_i", chain.screws_space), ("body screws B_i", chain.screws_body)):
        header = ["joint", "ωx", "ωy", "ωz", "vx", "vy", "vz"]
        body = [
            [j, *(num(x, digits) for x in s)] for j, s in zip(chain.moving_joint_names, screws, strict=True)
        ]
        out.write(f"{title} (rows (ω, v)):\n{table(header, body)}\n\n")
    out.write("home pose M = T_base_tip at q = 0:\n" + "\n".join("  " + row(r, digits) for r in chain.home))
    out.write(
        f"\n\nanalytic solver: {chain.analytic_solver or 'none (the robust numerical solver is used)'}\n"
    )
    for match in chain.solver_report():
        out.write(f"  {match.name:14s} {'matched' if match.matched else 'no':8s} {match.reason}\n")
    for warning in chain.warnings:
        out.write(f"warning: {cli_wording(warning)}\n")
    return 0
