"""``robokin demo``: the PUMA 560's eight IK solutions of a target, printed and shown."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, TextIO

import numpy as np

from .. import robots
from ._common import Parser, all_solutions, pose_lines, solutions_table
from ._show import show, viewer_arguments

if TYPE_CHECKING:
    from .._chain import Chain
    from ..typing import FloatArray

#: File the demo writes when no browser can be opened and no ``--html`` is given.
DEMO_HTML = "robokin-demo.html"
#: Candidate configurations the demo draws when it picks its target.
DEMO_CANDIDATES = 64


def configure(p: Parser) -> None:
    """Add the options of ``robokin demo``."""
    viewer_arguments(p)


def demo_target(chain: Chain) -> FloatArray:
    """A reachable target whose solutions are many, within the limits and well conditioned.

    Draws seeded configurations within the joint limits and keeps the tip pose whose solutions
    score best: most solutions within the limits, then the largest smallest ratio
    σ_min/σ_max of their Jacobians (far from singularities).
    """
    rng = np.random.default_rng(560)
    low = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
    high = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
    best: tuple[int, float] = (-1, -1.0)
    chosen = chain.fk(np.clip(np.zeros(chain.dof), low, high))
    for q in rng.uniform(low, high, (DEMO_CANDIDATES, chain.dof)):
        target = chain.fk(q)
        solutions = all_solutions(chain, target)
        if len(solutions) == 0:
            continue
        inverse_condition = 1.0 / chain.manipulability(solutions.q, "condition", frame="space")
        score = (int(solutions.within_limits.sum()), float(inverse_condition.min()))
        if score > best:
            best, chosen = score, target
    return chosen


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Print the demo target and its solutions, then show them."""
    chain = robots.load("puma560")
    target = demo_target(chain)
    solutions = all_solutions(chain, target)
    out.write(
        f"robokin demo: the PUMA 560 ({chain.dof} joints; closed-form solver {chain.analytic_solver!r})\n"
        "target pose, reached by the tip at a random configuration within the joint limits:\n"
    )
    out.write("\n".join(pose_lines(target, "T_base_target", 6, False)) + "\n\n")
    out.write(f"{len(solutions)} IK solutions, one per branch (shoulder, elbow, wrist):\n")
    out.write(solutions_table(chain, solutions, 6, False) + "\n\n")
    return show(chain, solutions.q[0], target, solutions, args, out, fallback_html=DEMO_HTML)
