"""Show every IK solution of a PUMA 560 target in the browser, then animate a motion.

Run:  python examples/view_ik_solutions.py [--html out.html] [--seconds 60]

Open the printed URL (loopback only) in a browser; the page has play/pause/scrub controls for
the animation under "Animations" in the menu at the top right. ``--html`` also writes the scene
to a self-contained file that opens without any server.
"""

from __future__ import annotations

import argparse
import contextlib
import time

import numpy as np

import robokin.robots
from robokin.viz import Viewer


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="puma560", choices=robokin.robots.names())
    parser.add_argument("--html", help="also save the scene to this HTML file")
    parser.add_argument("--seconds", type=float, default=60.0, help="how long to keep serving")
    args = parser.parse_args()

    chain = robokin.robots.load(args.robot)
    q_start = np.clip(np.zeros(chain.dof), chain.lower, chain.upper)  # within the limits
    q_goal = np.clip(np.linspace(0.4, -0.4, chain.dof), chain.lower, chain.upper)
    target = chain.fk(q_goal)

    with Viewer(chain, q_start) as viewer:
        print(f"viewer: {viewer.url}")
        viewer.show_target(target)
        if chain.analytic_solver is not None:
            solutions = chain.ik_all(target)
            viewer.show_solutions(solutions)
            print(f"{len(solutions)} closed-form solutions ({chain.analytic_solver}):")
            for q, label in zip(solutions.q, solutions.labels, strict=True):
                print(f"  {', '.join(label) or '-':40s} {np.round(q, 3)}")
        motion = np.linspace(q_start, q_goal, 60)
        viewer.show_path(motion)
        viewer.animate(motion, fps=30, repetitions=3)
        if args.html:
            print(f"saved {viewer.save_html(args.html)}")
        with contextlib.suppress(KeyboardInterrupt):
            time.sleep(args.seconds)


if __name__ == "__main__":
    main()
