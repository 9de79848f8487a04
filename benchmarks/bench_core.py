"""FK, Jacobian and link-frame latency (single call) and throughput (batched), MR UR5 and WAM models.

Every call is one compiled kernel call (``robokin._kernels._poe``); the kernels are compiled (or
loaded from numba's cache) by the warm-up call before timing, so the figures are steady-state.

Run: ``python benchmarks/bench_core.py`` (or ``python benchmarks/run.py`` for every benchmark).
Figures are medians of repeated runs; the machine is shared, so compare ratios, not absolutes.
"""

from __future__ import annotations

import argparse

import numpy as np

import robokin as rk
from benchmarks._common import UR5_HOME, UR5_SPACE, WAM_BODY, WAM_HOME, median_seconds, table

TARGETS = {
    "fk": (7.0, 0.4),
    "jacobian space": (10.0, 1.0),
    "jacobian body": (10.0, 1.0),
    "jacobian world": (10.0, 1.0),
    "manipulability": (40.0, 4.0),
    "link_frames": (10.0, 1.0),
}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--batch", type=int, default=10_000, help="configurations in the batched runs")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (smoke test)")
    args = parser.parse_args(argv)
    repeat = 3 if args.quick else 15
    chains = {
        "UR5 (6R)": rk.Chain.from_screws(UR5_SPACE, UR5_HOME),
        "WAM (7R)": rk.Chain.from_screws(WAM_BODY, WAM_HOME, "body"),
    }
    rng = np.random.default_rng(0)
    rows = []
    for name, chain in chains.items():
        q = rng.uniform(-np.pi, np.pi, chain.dof)
        qb = rng.uniform(-np.pi, np.pi, (args.batch, chain.dof))
        calls = {
            "fk": (lambda q=q, c=chain: c.fk(q), lambda qb=qb, c=chain: c.fk(qb)),
            "jacobian space": (lambda q=q, c=chain: c.jacobian(q), lambda qb=qb, c=chain: c.jacobian(qb)),
            "jacobian body": (
                lambda q=q, c=chain: c.jacobian(q, "body"),
                lambda qb=qb, c=chain: c.jacobian(qb, "body"),
            ),
            "jacobian world": (
                lambda q=q, c=chain: c.jacobian(q, "world"),
                lambda qb=qb, c=chain: c.jacobian(qb, "world"),
            ),
            "manipulability": (
                lambda q=q, c=chain: c.manipulability(q),
                lambda qb=qb, c=chain: c.manipulability(qb),
            ),
            "link_frames": (
                lambda q=q, c=chain: c.link_frames(q),
                lambda qb=qb, c=chain: c.link_frames(qb),
            ),
        }
        for op, (single, batched) in calls.items():
            t1 = median_seconds(single, number=2000 if not args.quick else 200, repeat=repeat) * 1e6
            tb = median_seconds(batched, number=3 if not args.quick else 1, repeat=repeat) * 1e6 / args.batch
            s_target, b_target = TARGETS[op]
            rows.append([name, op, f"{t1:.2f}", f"≤ {s_target:g}", f"{tb:.3f}", f"≤ {b_target:g}"])
    print(
        table(
            f"robokin FK/Jacobian (median; batched at N = {args.batch})",
            ["chain", "operation", "single [µs]", "target", "batched [µs/config]", "target"],
            rows,
        )
    )


if __name__ == "__main__":
    main()
