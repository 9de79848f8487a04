"""Numerical IK: success rate and time per solve of the robust default solver (issue 4 targets).

Targets: N = 500 poses from ``fk`` of configurations drawn uniformly within the joint limits
(``np.random.default_rng(0)``), on the bundled UR5, PUMA 560 and Panda models. Starts:
(a) a configuration drawn uniformly within the limits; (b) the target's configuration plus
N(0, 0.1 rad) per joint. A solve counts as a success when the returned configuration is within
the limits and its ``fk`` is within 1e-6 m and 1e-6 rad of the target; every reported success
is re-checked this way. Single solves go through ``chain.ik`` (input validation included);
"batched" is one ``chain.ik_batch`` call on all N targets from start (a); "direct" rows time
``RobustSolver.solve`` without ``chain.ik``'s input validation. For context, the book's
Newton–Raphson (``solver="newton"``, MR defaults) from the same starts (a).

A second table: random-start ``ik`` on mobile manipulators whose x/y base joints have ±999999 m
limits (the fixture ``tests/fixtures/mobile/mobile_ur.urdf`` and TIAGo from example-robot-data on
a holonomic base), targets with the base anywhere in that range (issue 12.4: ≥ 99.9 %, ≤ 10 ms).

Run: ``python benchmarks/bench_ik.py [--n 500] [--quick]``. The machine is shared and noisy:
compare ratios rather than absolutes.
"""

from __future__ import annotations

import argparse
import functools
import time
from collections.abc import Callable

import numpy as np

import robokin as rk
from benchmarks._common import UR5_HOME, UR5_SPACE, table
from robokin.ik import RobustSolver, pose_errors

TARGETS = {"a": (99.9, 1.0), "b": (100.0, 0.15), "batch": 0.1}
ROBOTS = ("ur5", "puma560", "panda")


def load(name: str) -> rk.Chain:
    """A bundled robot; the UR5 falls back to MR's screw model with ±2π limits if needed."""
    try:
        import robokin.robots

        return robokin.robots.load(name)
    except (ImportError, rk.RobokinError):
        if name != "ur5":
            raise
        return rk.Chain.from_screws(UR5_SPACE, UR5_HOME, lower=-2 * np.pi, upper=2 * np.pi)


def successes(chain: rk.Chain, q: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Independent re-check: within limits and within 1e-6 m / 1e-6 rad of the targets."""
    dp, dw = pose_errors(chain.fk(q), targets)
    inside = np.all((q >= chain.lower) & (q <= chain.upper), axis=-1)
    ok: np.ndarray = (dp <= 1e-6) & (dw <= 1e-6) & inside
    return ok


def _chain_ik(
    chain: rk.Chain, targets: np.ndarray, q0: np.ndarray, solver: rk.ik.IKSolver, i: int
) -> rk.ik.IKResult:
    return chain.ik(targets[i], q0[i], solver=solver)


def _random_start(chain: rk.Chain, targets: np.ndarray, solver: rk.ik.IKSolver, i: int) -> rk.ik.IKResult:
    return chain.ik(targets[i], solver=solver)


def _direct(solver: rk.ik.IKSolver, targets: np.ndarray, q0: np.ndarray, i: int) -> rk.ik.IKResult:
    return solver.solve(targets[i], q0[i])


def per_solve(solve: Callable[[int], rk.ik.IKResult], count: int) -> tuple[np.ndarray, np.ndarray, bool]:
    """Solve every target once, timing each call: (q, seconds, no false success)."""
    q, seconds, claimed = [], [], []
    for i in range(count):
        start = time.perf_counter()
        result = solve(i)
        seconds.append(time.perf_counter() - start)
        q.append(result.q)
        claimed.append(result.success)
    return np.array(q), np.array(seconds), np.array(claimed)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--n", type=int, default=500, help="targets per robot")
    parser.add_argument("--quick", action="store_true", help="50 targets (smoke test)")
    args = parser.parse_args(argv)
    count = 50 if args.quick else args.n
    rows = []
    for name in ROBOTS:
        chain = load(name)
        rng = np.random.default_rng(0)
        q_true = rng.uniform(chain.lower, chain.upper, (count, chain.dof))
        targets = chain.fk(q_true)
        starts = {
            "a": rng.uniform(chain.lower, chain.upper, (count, chain.dof)),
            "b": q_true + rng.normal(0.0, 0.1, (count, chain.dof)),
        }
        solver = RobustSolver.for_chain(chain)
        chain.ik(targets[0], starts["a"][0], solver=solver)  # warm-up
        for start, q0 in starts.items():
            rate_target, time_target = TARGETS[start]
            calls = {
                f"robust ({start})": functools.partial(_chain_ik, chain, targets, q0, solver),
                f"robust direct ({start})": functools.partial(_direct, solver, targets, q0),
            }
            for label, call in calls.items():
                q, seconds, claimed = per_solve(call, count)
                ok = successes(chain, q, targets)
                rows.append(
                    [
                        name,
                        label,
                        f"{100 * ok.mean():.1f}",
                        f"≥ {rate_target:g}",
                        f"{1e3 * np.median(seconds):.3f}",
                        f"≤ {time_target:g}",
                        f"{1e3 * seconds.mean():.3f}",
                        "yes" if bool(np.all(ok[claimed])) else "NO",
                    ]
                )
        start_time = time.perf_counter()
        batch = chain.ik_batch(targets, starts["a"], solver=solver)
        elapsed = time.perf_counter() - start_time
        ok = successes(chain, batch.q, targets)
        rows.append(
            [
                name,
                "robust batched (a)",
                f"{100 * ok.mean():.1f}",
                "≥ 99.9",
                f"{1e3 * elapsed / count:.3f} /target",
                f"≤ {TARGETS['batch']:g}",
                "",
                "yes" if bool(np.all(ok[batch.success])) else "NO",
            ]
        )
        newton = rk.ik.NewtonRaphson.for_chain(chain)
        q, seconds, claimed = per_solve(
            functools.partial(_chain_ik, chain, targets, starts["a"], newton), count
        )
        ok = successes(chain, q, targets)
        rows.append(
            [
                name,
                "newton, book (a)",
                f"{100 * ok.mean():.1f}",
                "",
                f"{1e3 * np.median(seconds):.3f}",
                "",
                f"{1e3 * seconds.mean():.3f}",
                f"{100 * claimed.mean():.1f}% converged",
            ]
        )
    print(
        table(
            f"robokin numerical IK, N = {count} targets per robot (success: 1e-6 m, 1e-6 rad, in limits)",
            [
                "robot",
                "solver (start)",
                "success %",
                "target",
                "median [ms]",
                "target",
                "mean [ms]",
                "honest",
            ],
            rows,
        )
    )

    print()
    print(mobile(count))


def mobile_chains() -> dict[str, rk.Chain]:
    """Mobile manipulators with ±999999 m x/y base joints (issue 12.4): the test fixture, TIAGo."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    chains = {"mobile-ur (9 DOF)": rk.Chain.from_urdf(root / "tests/fixtures/mobile/mobile_ur.urdf")}
    try:
        from tests.test_ik_mobile import mobile_tiago

        chains["tiago + base (11 DOF)"] = mobile_tiago()
    except Exception as exc:  # example-robot-data missing: the row is left out, saying why
        print(f"(TIAGo row left out: {exc})")
    return chains


def mobile(count: int) -> str:
    """Random-start ``ik`` on mobile manipulators; targets with the base anywhere in ±999999 m."""
    rows = []
    for name, chain in mobile_chains().items():
        rng = np.random.default_rng(0)
        lo = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
        hi = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
        q_true = rng.uniform(lo, hi, (count, chain.dof))
        q_true[:, :2] = rng.uniform(-999999.0, 999999.0, (count, 2))
        targets = chain.fk(q_true)
        solver = RobustSolver.for_chain(chain)
        chain.ik(targets[0], solver=solver)  # warm-up
        q, seconds, claimed = per_solve(functools.partial(_random_start, chain, targets, solver), count)
        ok = successes(chain, q, targets)
        rows.append(
            [
                name,
                f"{100 * ok.mean():.1f}",
                "≥ 99.9",
                f"{1e3 * np.median(seconds):.3f}",
                "≤ 10",
                f"{1e3 * seconds.mean():.3f}",
                "yes" if bool(np.all(ok[claimed])) else "NO",
            ]
        )
    return table(
        f"mobile manipulators, random starts, N = {count} (base joints ±999999 m)",
        ["robot", "success %", "target", "median [ms]", "target", "mean [ms]", "honest"],
        rows,
    )


if __name__ == "__main__":
    main()
