"""Closed-form IK at and near singular configurations, with huge seeds and at extreme arm sizes.

Each test draws configurations on (or within 1e-6 rad of) a singularity of a bundled arm, takes
their poses as targets, and checks the solvers' contract against independent references: the
pose of every returned solution, recomputed here with a naive product of exponentials (scipy's
``expm``), must match the target to 1e-9; the drawn configuration (or, where a joint is free,
its shoulder branch and its determined joints) must be among the answers; an in-limit target
must give ``ik(...).success``; singular answers are flagged.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import robokin as rk
import robokin.robots
from robokin.ik import get_solver
from tests.strategies import poe_fk, scaled_chain

TOL = 1e-9


def naive_fk(chain: rk.Chain, q: np.ndarray) -> np.ndarray:
    """T(q) = e^[S₁]q₁ ⋯ e^[Sₙ]qₙ M (MR eq. 4.14), one ``expm`` per joint: ``(k, 4, 4)``."""
    screws, home = np.asarray(chain.screws_space), np.asarray(chain.home)
    return np.array([poe_fk(screws, home, row) for row in np.atleast_2d(q)])


def pose_gaps(chain: rk.Chain, q: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and orientation [rad] errors of ``(k, n)`` answers, by :func:`naive_fk`."""
    tip = naive_fk(chain, q)
    dp = np.linalg.norm(tip[:, :3, 3] - target[:3, 3], axis=-1)
    r = np.swapaxes(tip[:, :3, :3], -1, -2) @ target[:3, :3]
    cos = (np.trace(r, axis1=-2, axis2=-1) - 1.0) / 2.0
    skew = np.stack((r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]), axis=-1)
    return dp, np.arctan2(0.5 * np.linalg.norm(skew, axis=-1), cos)  # accurate near 0, unlike acos


def joint_gaps(chain: rk.Chain, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(k, n)`` |a − b| per joint, revolute joints modulo 2π."""
    d = np.atleast_2d(a) - b
    revolute = np.array([t is rk.JointType.REVOLUTE for t in chain.joint_types])
    d[:, revolute] = (d[:, revolute] + np.pi) % (2 * np.pi) - np.pi
    return np.abs(d)


def draw(chain: rk.Chain, rng: np.random.Generator, n: int, wrist: float) -> np.ndarray:
    """``(n, dof)`` configurations within the limits (and (−π, π]) with joint 5 at ``wrist``."""
    q = rng.uniform(np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi), (n, chain.dof))
    q[:, 4] = wrist
    return q


def check_all(chain: rk.Chain, found: rk.ik.IKSolutions, target: np.ndarray) -> None:
    assert np.isfinite(found.q).all()
    dp, dw = pose_gaps(chain, found.q, target)
    assert (dp <= TOL).all(), dp
    assert (dw <= TOL).all(), dw
    assert (np.asarray(found.position_error) >= dp - 1e-12).all()


@pytest.mark.parametrize("wrist", [0.0, math.pi, -math.pi + 1e-12])
def test_ur_singular_wrist_targets_are_solved_with_both_shoulders(wrist: float) -> None:
    """θ5 = 0 or π: axis 6 is parallel to axes 2–4 and θ6 is free (a planar 4R remainder).

    The free θ6 must be chosen so that the elbow reaches: every drawn target has solutions,
    among them the drawn shoulder branch with the drawn θ1 (lefty *and* righty appear), and
    ``ik`` succeeds.
    """
    chain = robokin.robots.load("ur5")
    rng = np.random.default_rng(5)
    for q in draw(chain, rng, 120, wrist):
        target = chain.fk(q)
        found = chain.ik_all(target)
        assert len(found), q
        check_all(chain, found, target)
        assert np.asarray(found.singular).any()
        assert (joint_gaps(chain, found.q, q)[:, 0] <= 1e-9).any(), (q, found.q)
        assert chain.ik(target, q).success
        assert chain.ik(target).success


@pytest.mark.parametrize("name", ["ur5", "puma560"])
@pytest.mark.parametrize("theta5", [1e-6, -3e-7, 1e-7])
def test_near_singular_wrists_keep_every_branch_to_full_precision(name: str, theta5: float) -> None:
    """θ5 within the singularity tolerance but not 0: the roots are distinct solutions.

    Both wrist roots of an arm branch are reported (the PUMA's spherical wrist always has its
    flip: 8 solutions) and reproduce the pose to 1e-9; the drawn configuration is among them;
    every solution the numerical solver finds from random seeds is among them too.
    """
    chain = robokin.robots.load(name)
    rng = np.random.default_rng(11)
    for q in draw(chain, rng, 10, theta5):
        target = chain.fk(q)
        found = chain.ik_all(target)
        check_all(chain, found, target)
        assert joint_gaps(chain, found.q, q).max(axis=1).min() <= 1e-7 + 10 * abs(theta5), (q, found.q)
        assert len(set(found.labels)) == len(found)
        if name == "puma560":
            assert len(found) == 8, found.labels
        for seed in rng.uniform(-np.pi, np.pi, (12, chain.dof)):
            # tight tolerances: near the singularity a whole curve of configurations is within
            # 1e-6 of the target, but only the exact solutions are within 1e-12
            numeric = chain.ik(
                target,
                seed,
                solver="robust",
                max_restarts=0,
                position_tolerance=1e-12,
                orientation_tolerance=1e-12,
            )
            if numeric.success:
                assert joint_gaps(chain, found.q, numeric.q).max(axis=1).min() <= 1e-5, numeric.q


def test_near_singular_batches_agree_with_single_calls() -> None:
    chain = robokin.robots.load("ur5")
    solver = get_solver("ur-type").for_chain(chain)
    rng = np.random.default_rng(3)
    q = np.vstack([draw(chain, rng, 12, w) for w in (0.0, 1e-6, -1e-7, math.pi)])
    targets = chain.fk(q)
    batch = solver.solve_all_batch(targets)
    for i, target in enumerate(targets):
        single = solver.solve_all(target)
        assert int(batch.valid[i].sum()) == len(single), i
        got = batch.q[i][batch.valid[i]]
        dp, dw = pose_gaps(chain, got, target)
        assert (dp <= TOL).all()
        assert (dw <= TOL).all()
    assert np.asarray(solver.solve_batch(targets, q).success).all()


@pytest.mark.parametrize("name", ["stanford", "puma560"])
def test_spherical_wrist_singularity_splits_the_free_pair_within_the_limits(name: str) -> None:
    """θ5 = 0 lines up axes 4 and 6: only θ4 ± θ6 is fixed, and the split must respect the limits.

    The representative takes θ4 from the seed (or 0), which can push θ6 past its limit; the
    solver must shift the pair (θ4 + t, θ6 ∓ t) back into the limits, so that every in-limit
    target is solved within the limits, single and batched.
    """
    chain = robokin.robots.load(name)
    solver = get_solver(chain.analytic_solver).for_chain(chain)
    rng = np.random.default_rng(7)
    q = draw(chain, rng, 300, 0.0)
    q = q[np.all((q >= chain.lower) & (q <= chain.upper), axis=1)]
    targets = chain.fk(q)
    for qi, target in zip(q, targets, strict=True):
        for seed in (None, qi + 0.3):
            result = chain.ik(target, seed)
            assert result.success, (qi, result)
            assert np.all(result.q >= chain.lower - 1e-10)
            assert np.all(result.q <= chain.upper + 1e-10)
            dp, dw = pose_gaps(chain, result.q, target)
            assert dp[0] <= TOL
            assert dw[0] <= TOL
        found = chain.ik_all(target)
        check_all(chain, found, target)
        assert np.asarray(found.within_limits).any()
        assert np.asarray(found.singular).any()
        # the drawn configuration's determined joints are among the singular answers
        drawn = joint_gaps(chain, found.q, qi)[:, [0, 1, 2, 4]].max(axis=1) <= 1e-9
        assert (drawn & np.asarray(found.singular)).any()
    assert np.asarray(solver.solve_batch(targets).success).all()


def test_free_pair_is_left_alone_when_the_limits_cannot_hold_it() -> None:
    """Limits too narrow for any split: the answer stays flagged outside the limits, not faked."""
    base = robokin.robots.load("puma560")
    lower, upper = np.array(base.lower), np.array(base.upper)
    lower[3], upper[3] = -0.1, 0.1
    lower[5], upper[5] = -0.1, 0.1
    chain = rk.Chain.from_screws(base.screws_space, base.home, lower=lower, upper=upper)
    q = np.array([0.2, -0.4, 0.3, 0.0, 0.0, 0.0])
    target = chain.fk(q)
    q_far = q.copy()
    q_far[3], q_far[5] = 1.0, -1.0  # θ4 + θ6 = 0 is kept, but from a seed outside both ranges
    result = chain.ik(target, q_far)
    assert result.success  # (0.0, 0.0) is within the ±0.1 ranges: the shift finds it
    assert abs(result.q[3]) <= 0.1 + 1e-10
    assert abs(result.q[5]) <= 0.1 + 1e-10
    # a target whose θ4 + θ6 = 1.0 cannot be split into two values of ±0.1
    q[5] = 1.0
    target = chain.fk(q)
    result = chain.ik(target)
    assert not result.success
    found = chain.ik_all(target)
    check_all(chain, found, target)
    assert not np.asarray(found.within_limits).any()


@pytest.mark.parametrize("seed_value", [1.3e154, 1e300, -1.7e308])
@pytest.mark.parametrize("name", ["ur5", "puma560", "stanford", "planar3r"])
def test_huge_finite_seeds_neither_overflow_nor_fail(name: str, seed_value: float) -> None:
    chain = robokin.robots.load(name)
    q = np.clip(np.full(chain.dof, 0.3), chain.lower, chain.upper)
    target = chain.fk(q)
    seeds = np.full((3, chain.dof), seed_value)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = chain.ik(target, seeds[0])
        batch = chain.ik_batch(np.stack([target] * 3), seeds)
    assert result.success
    assert np.asarray(batch.success).all()
    dp, dw = pose_gaps(chain, result.q, target)
    assert dp[0] <= TOL
    assert dw[0] <= TOL


@pytest.mark.parametrize("factor", [1e-4, 1e-2, 1e3])
@pytest.mark.parametrize("name", ["ur5", "puma560", "stanford", "planar2r", "planar3r"])
def test_arms_of_any_size_are_recognised_and_solved(name: str, factor: float) -> None:
    """A 0.1 mm or a 1 km arm has the same geometry: the same solver matches, exactly."""
    base = robokin.robots.load(name)
    chain = scaled_chain(base, factor)
    assert chain.analytic_solver == base.analytic_solver
    solver = get_solver(chain.analytic_solver).for_chain(chain)
    assert not solver.approximate
    rng = np.random.default_rng(2)
    revolute = np.array([t is rk.JointType.REVOLUTE for t in chain.joint_types])
    lo = np.where(revolute, np.maximum(chain.lower, -np.pi), chain.lower)
    hi = np.where(revolute, np.minimum(chain.upper, np.pi), chain.upper)
    for q in rng.uniform(lo, hi, (40, chain.dof)):
        target = chain.fk(q)
        found = chain.ik_all(target)
        assert (joint_gaps(chain, found.q, q).max(axis=1) <= 1e-8).any()
        dp, dw = pose_gaps(chain, found.q, target)
        assert (dp <= 1e-12 * max(factor, 1.0) + 1e-9 * factor).all()
        if not solver.position_only:
            assert (dw <= TOL).all()


# ------------------------------------------------------------------------ regressions (found while hardening)


def test_regression_ur_singular_target_with_an_unreachable_reference_theta6() -> None:
    chain = robokin.robots.load("ur5")
    q = np.array([2.6074662, -6.26810964, 0.04227284, -0.79586529, 0.0, -2.19983561])  # θ5 = 0
    target = chain.fk(q)
    found = chain.ik_all(target)
    assert len(found) > 0  # was 0: θ6 = 0 put axis 4 out of the elbow's reach
    check_all(chain, found, target)
    assert chain.ik(target).success


def test_regression_ur_singular_target_keeps_its_shoulder_branch() -> None:
    chain = robokin.robots.load("ur5")
    q = np.array([0.3, -0.7, 0.3, 0.4, 0.0, 0.6])
    assert "lefty" in {label[0] for label in chain.ik_all(chain.fk(q)).labels}  # was righty only


def test_regression_ur_near_singular_target_keeps_eight_branches() -> None:
    chain = robokin.robots.load("ur5")
    q = np.array([0.3, -0.7, 0.9, 0.4, 1e-6, 0.6])
    found = chain.ik_all(chain.fk(q))
    assert len(found) == 8  # was 4: merged wrist roots missed the target by 1e-6 rad
    check_all(chain, found, chain.fk(q))


def test_regression_stanford_singular_target_within_the_limits() -> None:
    chain = robokin.robots.load("stanford")
    q = np.array([-1.32073782, 2.89471412, 0.84581343, -0.44538479, 0.0, -2.72424608])
    assert np.all(q >= chain.lower)
    assert np.all(q <= chain.upper)
    result = chain.ik(chain.fk(q))
    assert result.success  # was "no closed-form solution within the joint limits"
    assert np.all(result.q >= chain.lower - 1e-10)
    assert np.all(result.q <= chain.upper + 1e-10)
