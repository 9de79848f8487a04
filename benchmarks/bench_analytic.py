"""Closed-form IK: latency of one pose, throughput of batches, and completeness on the bundled arms.

Run: ``python benchmarks/bench_analytic.py`` (``--quick`` for a smoke run, ``--batch N`` to change
the batch size). Figures are medians of repeated runs on a shared machine: compare ratios.

* ``solve_all`` is the solver's own call for one validated pose (every solution, with the forward
  kinematics check of each); ``ik_all`` adds ``Chain.ik_all``'s argument validation; ``ik`` is
  ``Chain.ik`` with a seed (all solutions, then the one nearest the seed).
* ``batched`` is ``solve_all_batch`` on N poses (all solutions of all poses in one vectorised
  call), with and without the forward-kinematics check of every solution.
* Completeness: for N random configurations q within the limits, the share of poses fk(q) whose
  solutions include q (revolute joints modulo 2π, to 1e-9), and the largest pose error of any
  returned solution, measured with ``Chain.fk`` (not with the solver's own check).
* Approximate geometry (issue 12): vendor-style files with rounded constants
  (``tests/fixtures/industrial/``: rpy written as 1.57076 or 1.5708, π as 3.1416, a wrist offset of
  0.18 mm or 0.02 mm; a KUKA KR 6 and a UR5 with their quarter and half turns to 4 decimals)
  against the same file with the constants written exactly, in the same run:
  ``ik_all`` of one pose (median over targets), ``ik_all`` of N poses per pose, their ratios to the
  exact twin (target ≤ 2), ``ik`` through ``solver="robust"`` from q = 0 for comparison, completeness
  (share of q found to 1e-9; target ≥ 99.9 %) and the largest pose error of a returned solution.
* Singular wrists: configurations with θ5 at (0, π) or within 1e-7 / 1e-6 rad of the wrist
  singularity: the share of targets with solutions, of in-limit targets that ``solve_batch``
  solves within the limits, of targets whose solutions include q to 1e-7 (near a singularity
  θ4 and θ6 are determined only to ~1e-16/|θ5|), the mean number of solutions and the worst error.
"""

from __future__ import annotations

import argparse
import math
import re
import time
import warnings
from pathlib import Path

import numpy as np

import robokin.robots
from benchmarks._common import median_seconds, table
from robokin.ik import IKSolutionsBatch, get_solver

TIMED = ("puma560", "ur5")
COMPLETE = ("puma560", "stanford", "ur5", "planar2r", "planar3r")
SINGULAR = ("puma560", "stanford", "ur5")
TARGETS = {"single": 50.0, "batched": 5.0, "complete": 99.99, "error": 1e-9}
FIXTURES = Path(__file__).resolve().parents[1] / "tests" / "fixtures" / "industrial"
# Vendor-style fixtures with rounded constants, and how to write them exactly.
APPROXIMATE = (
    "abb_irb4600_like",
    "abb_irb2400_like",
    "kinova_gen3_6dof_like",
    "puma560_rounded",
    "kuka_kr6_rounded",
    "ur5_rounded",
)
_EXACT = (
    (re.compile(r"(?<![\d.])-?1\.57(?:08|076)(?!\d)"), None),  # quarter turns
    (re.compile(r"(?<![\d.])3\.1416(?!\d)"), repr(math.pi)),
    (re.compile(r"(?<![\d.])0\.00017505(?!\d)"), "0"),
    (re.compile(r"(?<![\d.])0\.00002(?!\d)"), "0"),
)


def random_q(chain: robokin.Chain, rng: np.random.Generator, n: int) -> np.ndarray:
    lo = np.maximum(chain.lower, -np.pi)
    hi = np.minimum(chain.upper, np.pi)
    return rng.uniform(lo, hi, (n, chain.dof))


def joint_gaps(chain: robokin.Chain, found: IKSolutionsBatch, q: np.ndarray) -> np.ndarray:
    """Per target, the smallest largest-joint difference of a valid solution from ``q`` (mod 2π)."""
    revolute = np.array([t is robokin.JointType.REVOLUTE for t in chain.joint_types])
    d = found.q - q[:, None, :]
    d[..., revolute] = (d[..., revolute] + np.pi) % (2 * np.pi) - np.pi
    return np.where(found.valid, np.abs(np.nan_to_num(d, nan=np.inf)).max(axis=-1), np.inf).min(axis=1)


def worst_errors(chain: robokin.Chain, found: IKSolutionsBatch, T: np.ndarray, position_only: bool):
    """(largest position error [m], largest orientation error [rad]) of any valid solution, by fk."""
    rows, slots = np.nonzero(found.valid)
    tip = chain.fk(found.q[rows, slots])
    dp = np.linalg.norm(tip[:, :3, 3] - T[rows, :3, 3], axis=-1)
    r = np.swapaxes(tip[:, :3, :3], -1, -2) @ T[rows, :3, :3]
    cos = np.clip((np.trace(r, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    skew = np.stack((r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]), axis=-1)
    dw = np.arctan2(0.5 * np.linalg.norm(skew, axis=-1), cos)
    if position_only:
        dw = np.zeros_like(dw)
    return float(dp.max(initial=0.0)), float(dw.max(initial=0.0))


def completeness(name: str, n: int, rng: np.random.Generator) -> tuple[float, float, float]:
    """(share of q found [%], largest position error [m], largest orientation error [rad])."""
    chain = robokin.robots.load(name)
    solver = get_solver(chain.analytic_solver).for_chain(chain)
    q = random_q(chain, rng, n)
    T = chain.fk(q)
    found = solver.solve_all_batch(T)
    dp, dw = worst_errors(chain, found, T, solver.position_only)
    return 100.0 * float(np.mean(joint_gaps(chain, found, q) <= 1e-9)), dp, dw


def singular_rows(n: int, rng: np.random.Generator) -> list[list[str]]:
    """Targets with the wrist at (θ5 = 0, π) or near (1e-7, 1e-6 rad) its singularity."""
    rows = []
    for name in SINGULAR:
        chain = robokin.robots.load(name)
        solver = get_solver(chain.analytic_solver).for_chain(chain)
        for theta5 in (0.0, np.pi, 1e-7, 1e-6):
            if not chain.lower[4] <= theta5 <= chain.upper[4]:
                continue
            q = random_q(chain, rng, n)
            q[:, 4] = theta5
            inside = np.all((q >= chain.lower) & (q <= chain.upper), axis=1)
            T = chain.fk(q)
            found = solver.solve_all_batch(T)
            nearest = solver.solve_batch(T)
            dp, dw = worst_errors(chain, found, T, False)
            rows.append(
                [
                    name,
                    f"{theta5:.3g}",
                    f"{100.0 * np.mean(found.valid.any(axis=1)):.2f}",
                    f"{100.0 * np.mean(np.asarray(nearest.success)[inside]):.2f}",
                    # at θ5 = 0 or π a joint is free: the answer is a representative, not q itself
                    f"{100.0 * np.mean(joint_gaps(chain, found, q) <= 1e-7):.2f}"
                    if theta5 % np.pi
                    else "(free joint)",
                    f"{found.valid.sum(axis=1).mean():.2f}",
                    f"{dp:.1e}",
                    f"{dw:.1e}",
                ]
            )
    return rows


def _exactly(text: str) -> str:
    """The fixture with its rounded constants written exactly (the idealised arm)."""
    for pattern, value in _EXACT:
        if value is None:
            text = pattern.sub(lambda m: repr(math.copysign(math.pi / 2, float(m.group(0)))), text)
        else:
            text = pattern.sub(value, text)
    return text


def _per_target(fn, targets: np.ndarray, repeat: int) -> float:
    """Median over targets of the best of ``repeat`` calls [s]."""
    times = []
    for t in targets:
        fn(t)
        best = math.inf
        for _ in range(repeat):
            start = time.perf_counter()
            fn(t)
            best = min(best, time.perf_counter() - start)
        times.append(best)
    return float(np.median(times))


def approximate_rows(n: int, repeat: int, rng: np.random.Generator) -> list[list[str]]:
    """Rounded vendor files against their exact twins, measured side by side."""
    rows = []
    for name in APPROXIMATE:
        text = (FIXTURES / f"{name}.urdf").read_text()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the fixtures' missing meshes
            rounded, exact = robokin.Chain.from_urdf(text), robokin.Chain.from_urdf(_exactly(text))
        solvers = [get_solver(c.analytic_solver).for_chain(c) for c in (rounded, exact)]
        q = random_q(rounded, rng, n)
        T = rounded.fk(q)
        single = [_per_target(c.ik_all, T[:40], repeat) for c in (rounded, exact)]
        batched = []
        for s in solvers:
            s.solve_all_batch(T[:10])
            start = time.perf_counter()
            found = s.solve_all_batch(T)
            batched.append((time.perf_counter() - start) / n)
            if s is solvers[0]:
                share = 100.0 * float(np.mean(joint_gaps(rounded, found, q) <= 1e-9))
                dp, dw = worst_errors(rounded, found, T, False)
        robust = _per_target(lambda t, c=rounded: c.ik(t, solver="robust"), T[:20], 1)
        closed = _per_target(lambda t, c=rounded, n=solvers[0].name: c.ik(t, solver=n), T[:20], 1)
        automatic = _per_target(lambda t, c=rounded: c.ik(t), T[:20], 1)  # robust here (faster)
        rows.append(
            [
                f"{name} ({solvers[0].name}, {'approximate' if solvers[0].approximate else 'exact'})",
                f"{single[0] * 1e6:.0f}",
                f"{single[1] * 1e6:.0f}",
                f"{single[0] / single[1]:.2f}",
                f"{batched[0] * 1e6:.1f}",
                f"{batched[1] * 1e6:.1f}",
                f"{batched[0] / batched[1]:.2f}",
                f"{robust * 1e6:.0f}",
                f"{closed * 1e6:.0f}",
                f"{automatic * 1e6:.0f}",
                f"{share:.2f}",
                f"{max(dp, dw):.1e}",
            ]
        )
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument(
        "--batch", type=int, default=10_000, help="poses in the batched and completeness runs"
    )
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (smoke test)")
    args = parser.parse_args(argv)
    repeat = 3 if args.quick else 15
    number = 50 if args.quick else 500
    rng = np.random.default_rng(0)
    rows = []
    for name in TIMED:
        chain = robokin.robots.load(name)
        solver = get_solver(chain.analytic_solver).for_chain(chain)
        T = chain.fk(random_q(chain, rng, 1)[0])
        Tb = chain.fk(random_q(chain, rng, args.batch))
        single = median_seconds(lambda s=solver, t=T: s.solve_all(t), number=number, repeat=repeat) * 1e6
        validated = median_seconds(lambda c=chain, t=T: c.ik_all(t), number=number, repeat=repeat) * 1e6
        seed = np.zeros(chain.dof)
        nearest = (
            median_seconds(lambda c=chain, t=T, s=seed: c.ik(t, q0=s), number=number, repeat=repeat) * 1e6
        )
        batched = median_seconds(
            lambda s=solver, t=Tb: s.solve_all_batch(t), number=1, repeat=max(3, repeat // 3)
        )
        unchecked = median_seconds(
            lambda s=solver, t=Tb: s.solve_all_batch(t, verify=False), number=1, repeat=max(3, repeat // 3)
        )
        rows.append(
            [
                f"{name} ({chain.analytic_solver})",
                f"{single:.1f}",
                f"{validated:.1f}",
                f"{nearest:.1f}",
                f"≤ {TARGETS['single']:g}",
                f"{batched * 1e6 / args.batch:.2f}",
                f"{unchecked * 1e6 / args.batch:.2f}",
                f"≤ {TARGETS['batched']:g}",
            ]
        )
    print(
        table(
            f"robokin closed-form IK, every solution (median; batched at N = {args.batch})",
            [
                "chain",
                "solve_all [µs]",
                "ik_all [µs]",
                "ik [µs]",
                "target",
                "batched [µs/pose]",
                "unchecked [µs/pose]",
                "target",
            ],
            rows,
        )
    )
    print()
    rows = []
    for name in COMPLETE:
        share, dp, dw = completeness(name, args.batch, rng)
        rows.append([name, f"{share:.3f}", f"≥ {TARGETS['complete']:g}", f"{dp:.1e}", f"{dw:.1e}", "≤ 1e-9"])
    print(
        table(
            f"completeness over {args.batch} random in-limit configurations",
            [
                "robot",
                "q found [%]",
                "target",
                "max position error [m]",
                "max orientation error [rad]",
                "target",
            ],
            rows,
        )
    )
    print()
    n_approx = min(args.batch, 1000)
    print(
        table(
            f"approximate geometry (rounded vendor files) against the exact twin, N = {n_approx}",
            [
                "robot",
                "ik_all [µs]",
                "exact [µs]",
                "ratio (≤ 2)",
                "batched [µs/pose]",
                "exact [µs/pose]",
                "ratio (≤ 2)",
                "robust ik [µs]",
                "closed-form ik [µs]",
                "auto ik [µs]",
                "q found [%] (≥ 99.9)",
                "max error",
            ],
            approximate_rows(n_approx, 1 if args.quick else 3, rng),
        )
    )
    print()
    print(
        table(
            f"singular and near-singular wrists, {min(args.batch, 2000)} random configurations each",
            [
                "robot",
                "θ5 [rad]",
                "solved [%]",
                "ik in limits [%]",
                "q found to 1e-7 [%]",
                "solutions",
                "max position error [m]",
                "max orientation error [rad]",
            ],
            singular_rows(min(args.batch, 2000), rng),
        )
    )


if __name__ == "__main__":
    main()
