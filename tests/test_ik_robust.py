"""The robust default solver: round trips, limits, wrapping, masks, redundancy, batches.

Every reported success is re-checked against an independent forward kinematics (scipy's matrix
exponential, tests/strategies.py); optimality of the null-space objective is checked with
scipy's null space of the Jacobian.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import null_space

from robokin import Chain, InputError, JointType, OptionError, ShapeError
from robokin.ik import RobustSolver, pose_errors
from tests.reference import UR5_HOME, UR5_SPACE, UR5_TARGET, WAM_BODY, WAM_HOME, WAM_TARGET
from tests.strategies import chains, poe_fk, poe_jacobian_space, random_transform

TOL = 1e-6
ChainData = tuple[np.ndarray, np.ndarray, str]  # what tests.strategies.chains draws


def ur5_chain(limit: float = 2 * np.pi) -> Chain:
    return Chain.from_screws(UR5_SPACE, UR5_HOME, lower=-limit, upper=limit)


def wam_chain() -> Chain:
    return Chain.from_screws(WAM_BODY, WAM_HOME, "body")


def planar_chain(n: int) -> Chain:
    """Planar nR arm in the xy-plane, links of 1 m, joints unlimited."""
    screws = np.array([[0.0, 0, 1, 0, -float(i), 0] for i in range(n)])
    home = np.eye(4)
    home[0, 3] = float(n)
    return Chain.from_screws(screws, home)


def check_success(chain: Chain, screws_space: np.ndarray, result_q: np.ndarray, target: np.ndarray) -> None:
    """Re-check a reported success with an independent FK and the limits."""
    dp, dw = pose_errors(poe_fk(screws_space, chain.home, result_q), target)
    assert dp <= TOL * 1.01, dp
    assert dw <= TOL * 1.01, dw
    assert np.all(result_q >= chain.lower)
    assert np.all(result_q <= chain.upper)


def limits_for(types: str, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    lower, upper = [], []
    for kind in types:
        if kind == "P":
            lo = rng.uniform(-1.0, 0.0)
            lower.append(lo)
            upper.append(lo + rng.uniform(0.5, 2.0))
        elif rng.random() < 0.3:
            lower.append(-np.inf)
            upper.append(np.inf)
        else:
            lo = rng.uniform(-np.pi, 0.0)
            lower.append(lo)
            upper.append(lo + rng.uniform(1.0, 2 * np.pi))
    return np.array(lower), np.array(upper)


def limited_chain(chain_data: ChainData, seed: int) -> tuple[Chain, np.random.Generator]:
    """A drawn chain with random limits (``limits_for``), and the generator to draw on with."""
    screws, home, types = chain_data
    rng = np.random.default_rng(seed)
    lower, upper = limits_for(types, rng)
    return Chain.from_screws(screws, home, lower=lower, upper=upper), rng


# ----------------------------------------------------------------------------- round trips


@settings(max_examples=60)
@given(chains(min_dof=1, max_dof=8), st.integers(0, 2**31 - 1))
def test_fk_ik_round_trip_over_random_chains(chain_data: ChainData, seed: int) -> None:
    chain, rng = limited_chain(chain_data, seed)
    low = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
    high = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
    q_true = rng.uniform(low, high)
    target = poe_fk(chain.screws_space, chain.home, q_true)
    result = chain.ik(target, rng.uniform(low, high), solver="robust", max_restarts=200)
    assert result.success, result.message
    check_success(chain, chain.screws_space, result.q, target)
    revolute = np.array([t is JointType.REVOLUTE for t in chain.joint_types])
    pitch = np.einsum("ij,ij->i", chain.screws_space[:, :3], chain.screws_space[:, 3:])
    # Only joints that a 2π turn leaves in place (revolute, no pitch) are wrapped into (−π, π].
    unlimited = revolute & (np.abs(pitch) < 1e-12) & ~np.isfinite(chain.lower)
    assert np.all(result.q[unlimited] > -np.pi)
    assert np.all(result.q[unlimited] <= np.pi)


@settings(max_examples=60)
@given(chains(min_dof=1, max_dof=7), st.integers(0, 2**31 - 1))
def test_no_false_successes_and_never_outside_limits(chain_data: ChainData, seed: int) -> None:
    chain, rng = limited_chain(chain_data, seed)
    target = random_transform(rng, scale=2.0)  # often out of reach
    result = chain.ik(target, solver="robust", max_restarts=3, seed=seed)
    assert np.all(result.q >= chain.lower)
    assert np.all(result.q <= chain.upper)
    dp, dw = pose_errors(poe_fk(chain.screws_space, chain.home, result.q), target)
    assert result.position_error == pytest.approx(float(dp), abs=1e-9)
    assert result.orientation_error == pytest.approx(float(dw), abs=1e-9)
    assert result.success == (dp <= TOL and dw <= TOL)


def test_bundled_style_arms_from_random_and_near_starts() -> None:
    rng = np.random.default_rng(7)
    for chain in (ur5_chain(), wam_chain()):
        low = np.maximum(chain.lower, -np.pi)
        high = np.minimum(chain.upper, np.pi)
        solver = RobustSolver.for_chain(chain)
        for _ in range(20):
            q_true = rng.uniform(low, high)
            target = poe_fk(chain.screws_space, chain.home, q_true)
            for start in (rng.uniform(low, high), q_true + rng.normal(0.0, 0.1, chain.dof)):
                result = solver.solve(target, start)
                assert result.success
                check_success(chain, chain.screws_space, result.q, target)


# ----------------------------------------------------------------------------- book exercises


def test_exercise_6_12_robust_gives_a_wrapped_in_limit_answer() -> None:
    chain = ur5_chain()
    result = chain.ik(UR5_TARGET, np.full(6, 0.1), solver="robust")
    assert result.success
    check_success(chain, UR5_SPACE, result.q, UR5_TARGET)
    # ±2π limits admit two values per joint; the answer takes those nearest the seed.
    assert np.all(np.abs(result.q - 0.1) <= np.pi + 1e-12)


def test_exercise_6_13_robust_gives_answers_in_minus_pi_pi() -> None:
    chain = wam_chain()
    result = chain.ik(WAM_TARGET, np.full(7, 0.1), solver="robust")
    assert result.success
    check_success(chain, chain.screws_space, result.q, WAM_TARGET)
    assert np.all(result.q > -np.pi)
    assert np.all(result.q <= np.pi)


# ----------------------------------------------------------------------------- failures


def test_unreachable_target_returns_best_attempt() -> None:
    chain = ur5_chain()
    far = np.eye(4)
    far[:3, 3] = (5.0, 0.0, 0.0)
    result = chain.ik(far, np.zeros(6), solver="robust", max_restarts=4)
    assert not result.success
    assert result.restarts == 4
    assert "not converged" in result.message
    assert result.position_error >= 5.0 - 1.1  # the UR5 reaches about one metre
    assert np.all(np.abs(result.q) <= 2 * np.pi)


def test_planar_arm_cannot_leave_its_plane() -> None:
    chain = planar_chain(2)
    target = np.eye(4)
    target[:3, 3] = (1.0, 0.5, 0.3)
    result = chain.ik(target, solver="robust", task="position", max_restarts=3)
    assert not result.success


def test_timeout_stops_the_search() -> None:
    chain = ur5_chain()
    far = np.eye(4)
    far[:3, 3] = (5.0, 0.0, 0.0)
    result = chain.ik(far, solver="robust", max_restarts=10**6, timeout=0.05)
    assert not result.success
    assert "time budget" in result.message


def test_results_are_reproducible_and_seeded() -> None:
    chain = wam_chain()
    rng = np.random.default_rng(3)
    target = chain.fk(rng.uniform(-2, 2, 7))
    a = chain.ik(target, solver="robust", seed=11)
    b = chain.ik(target, solver="robust", seed=11)
    np.testing.assert_array_equal(a.q, b.q)
    c = chain.ik(target, solver="robust", seed=12)
    assert a.success
    assert c.success
    assert not np.allclose(a.q, c.q)  # a redundant arm: another seed, another solution


# ----------------------------------------------------------------------------- limits and wrapping


def test_limits_are_enforced_and_wrapping_stays_inside() -> None:
    chain = ur5_chain(limit=np.pi / 2 + 0.5)
    rng = np.random.default_rng(5)
    solver = RobustSolver.for_chain(chain, max_restarts=60)
    found = 0
    for _ in range(30):
        q_true = rng.uniform(chain.lower, chain.upper)
        target = chain.fk(q_true)
        result = solver.solve(target, rng.uniform(chain.lower, chain.upper))
        assert np.all(result.q >= chain.lower)
        assert np.all(result.q <= chain.upper)
        if result.success:
            found += 1
            check_success(chain, UR5_SPACE, result.q, target)
    assert found >= 27


def test_enforce_limits_false_allows_other_branches_but_wraps() -> None:
    chain = ur5_chain(limit=0.3)
    q_true = np.array([0.1, -0.2, 0.25, 0.0, 0.2, -0.1])
    target = chain.fk(q_true)
    result = chain.ik(target, np.full(6, 2.5), solver="robust", enforce_limits=False, seed=1)
    assert result.success
    check_success(Chain.from_screws(UR5_SPACE, UR5_HOME), UR5_SPACE, result.q, target)
    assert np.all(result.q > -np.pi)
    assert np.all(result.q <= np.pi)


def test_seed_outside_the_limits_is_wrapped_then_clamped() -> None:
    chain = ur5_chain(limit=np.pi)
    target = chain.fk(np.array([0.3, -1.0, 1.2, 0.2, 0.5, 0.1]))
    result = chain.ik(target, np.array([0.3 + 4 * np.pi, -1.0, 1.2, 0.2, 0.5, 30.0]), solver="robust")
    assert result.success
    assert np.all(np.abs(result.q) <= np.pi)


# ----------------------------------------------------------------------------- masks


def test_planar_2r_position_targets() -> None:
    chain = planar_chain(2)
    rng = np.random.default_rng(2)
    for _ in range(10):
        angle = rng.uniform(0, 2 * np.pi)
        radius = rng.uniform(0.2, 1.95)
        target = np.eye(4)
        target[:3, :3] = random_transform(rng)[:3, :3]  # orientation is unconstrained
        target[:3, 3] = (radius * np.cos(angle), radius * np.sin(angle), 0.0)
        for options in ({"task": "position"}, {"mask": (0, 0, 0, 1, 1, 0)}):
            result = chain.ik(target, solver="robust", **options)
            assert result.success
            tip = poe_fk(chain.screws_space, chain.home, result.q)
            assert np.linalg.norm(tip[:3, 3] - target[:3, 3]) <= TOL
            assert result.position_error <= TOL  # the reported errors are the full pose errors
            assert result.orientation_error == pytest.approx(float(pose_errors(tip, target)[1]), abs=1e-9)


def test_planar_3r_planar_pose_mask() -> None:
    chain = planar_chain(3)
    rng = np.random.default_rng(4)
    for _ in range(10):
        target = chain.fk(rng.uniform(-np.pi, np.pi, 3))
        result = chain.ik(target, solver="robust", mask=(0, 0, 1, 1, 1, 0))
        assert result.success
        dp, dw = pose_errors(poe_fk(chain.screws_space, chain.home, result.q), target)
        assert dp <= TOL
        assert dw <= TOL


def test_mask_success_checks_only_the_constrained_rows() -> None:
    chain = planar_chain(2)
    target = chain.fk([0.4, 0.9])
    target[2, 3] = 0.5  # out of the plane: only z is off
    assert chain.ik(target, solver="robust", mask=(0, 0, 0, 1, 1, 0)).success
    assert not chain.ik(target, solver="robust", task="position", max_restarts=2).success


# ----------------------------------------------------------------------------- redundancy


def null_basis(chain: Chain, q: np.ndarray) -> np.ndarray:
    return null_space(poe_jacobian_space(chain.screws_space, q))


def test_secondary_rest_is_a_constrained_minimum() -> None:
    chain = wam_chain()
    rng = np.random.default_rng(8)
    q_rest = np.array([0.2, 0.5, -0.3, -1.2, 0.4, 0.6, -0.2])
    for _ in range(5):
        target = chain.fk(q_rest + rng.normal(0, 0.6, 7))
        seed = q_rest + rng.normal(0, 0.6, 7)
        plain = chain.ik(target, seed, solver="robust")
        near = chain.ik(target, seed, solver="robust", secondary="rest", q_rest=q_rest)
        assert plain.success
        assert near.success
        check_success(chain, chain.screws_space, near.q, target)
        z = null_basis(chain, near.q)
        assert z.shape[1] == 1
        # First-order optimality: the gradient q − q_rest has no component in the null space.
        assert abs(float(z[:, 0] @ (near.q - q_rest))) <= 1e-6
        assert np.linalg.norm(near.q - q_rest) <= np.linalg.norm(plain.q - q_rest) + 1e-9


def test_secondary_center_is_a_weighted_constrained_minimum() -> None:
    lower = np.array([-2.0, -1.5, -2.5, -2.0, -2.0, -1.5, -2.5])
    upper = np.array([2.5, 1.0, 2.0, 0.5, 2.5, 2.0, 2.0])
    chain = Chain.from_screws(WAM_BODY, WAM_HOME, "body", lower=lower, upper=upper)
    centre, half = (lower + upper) / 2, (upper - lower) / 2
    rng = np.random.default_rng(9)
    for _ in range(4):
        target = chain.fk(centre + rng.uniform(-0.4, 0.4, 7) * half)
        result = chain.ik(target, centre, solver="robust", secondary="center")
        assert result.success
        z = null_basis(chain, result.q)
        gradient = (result.q - centre) / half**2
        assert abs(float(z[:, 0] @ gradient)) <= 1e-5


def test_secondary_in_batches_matches_the_optimality_condition() -> None:
    chain = wam_chain()
    rng = np.random.default_rng(10)
    q_rest = np.zeros(7) + 0.3
    targets = chain.fk(rng.uniform(-1.5, 1.5, (12, 7)))
    batch = chain.ik_batch(targets, solver="robust", secondary="rest", q_rest=q_rest)
    assert batch.success.all()
    for q, target in zip(batch.q, targets, strict=True):
        check_success(chain, chain.screws_space, q, target)
        z = null_basis(chain, q)
        assert abs(float(z[:, 0] @ (q - q_rest))) <= 1e-6


# ----------------------------------------------------------------------------- batches and all solutions


def test_batch_solves_and_reports_per_target() -> None:
    chain = ur5_chain()
    rng = np.random.default_rng(12)
    q_true = rng.uniform(-np.pi, np.pi, (40, 6))
    targets = chain.fk(q_true)
    targets[5, :3, 3] = (4.0, 0.0, 0.0)  # unreachable
    solver = RobustSolver.for_chain(chain, max_restarts=20)
    result = solver.solve_batch(targets, rng.uniform(-np.pi, np.pi, (40, 6)))
    assert result.q.shape == (40, 6)
    assert result.success.shape == (40,)
    assert not result.success[5]
    assert result.success.sum() == 39
    for i in np.flatnonzero(result.success):
        check_success(chain, UR5_SPACE, result.q[i], targets[i])
    dp, dw = pose_errors(chain.fk(result.q), targets)
    np.testing.assert_allclose(result.position_error, dp, atol=1e-12)
    np.testing.assert_allclose(result.orientation_error, dw, atol=1e-12)
    assert np.all(result.iterations >= 0)


def test_batch_shapes_and_shared_seed_through_chain() -> None:
    chain = wam_chain()
    rng = np.random.default_rng(13)
    targets = chain.fk(rng.uniform(-1.0, 1.0, (3, 4, 7)))
    result = chain.ik_batch(targets, np.zeros(7), solver="robust")
    assert result.q.shape == (3, 4, 7)
    assert result.success.shape == (3, 4)
    assert result.success.all()
    random_seeds = chain.ik_batch(targets.reshape(-1, 4, 4), solver="robust")
    assert random_seeds.success.all()


def test_batch_handles_more_targets_than_the_scalar_tail() -> None:
    chain = ur5_chain()
    rng = np.random.default_rng(14)
    targets = chain.fk(rng.uniform(-np.pi, np.pi, (200, 6)))
    result = chain.ik_batch(targets, rng.uniform(-np.pi, np.pi, (200, 6)), solver="robust")
    assert result.success.all()
    dp, dw = pose_errors(poe_fk_batch(UR5_SPACE, UR5_HOME, result.q), targets)
    assert dp.max() <= TOL
    assert dw.max() <= TOL


def poe_fk_batch(screws: np.ndarray, home: np.ndarray, q: np.ndarray) -> np.ndarray:
    return np.array([poe_fk(screws, home, row) for row in q])


def test_solve_all_finds_distinct_verified_solutions() -> None:
    chain = ur5_chain(limit=np.pi)
    target = chain.fk(np.array([0.4, -1.1, 1.3, -0.7, 0.9, 0.5]))
    solutions = chain.ik_all(target, solver="robust", all_seeds=40)
    assert 2 <= len(solutions) <= 8  # the UR5 has at most 8 solutions
    for q in solutions.q:
        check_success(chain, UR5_SPACE, q, target)
    for i in range(len(solutions)):
        for j in range(i):
            diff = (solutions.q[i] - solutions.q[j] + np.pi) % (2 * np.pi) - np.pi
            assert np.abs(diff).max() > 1e-4
    assert solutions.within_limits.all()


def test_auto_uses_robust_without_an_analytic_solver() -> None:
    chain = wam_chain()
    target = chain.fk(np.full(7, 0.3))
    result = chain.ik(target)
    assert result.success
    assert result.solver == "robust"


# ----------------------------------------------------------------------------- options


def test_option_errors() -> None:
    chain = wam_chain()
    target = chain.fk(np.zeros(7))
    with pytest.raises(InputError, match="accepted"):
        chain.ik(target, solver="robust", tolerance=1e-3)
    with pytest.raises(InputError, match="mask"):
        chain.ik(target, solver="robust", mask=(1, 1, 1))
    with pytest.raises(InputError, match="no row"):
        chain.ik(target, solver="robust", mask=(0,) * 6)
    with pytest.raises(InputError, match="either"):
        chain.ik(target, solver="robust", task="position", mask=(1,) * 6)
    with pytest.raises(OptionError):
        chain.ik(target, solver="robust", task="orientation")
    with pytest.raises(OptionError):
        chain.ik(target, solver="robust", secondary="home")
    with pytest.raises(InputError, match="q_rest"):
        chain.ik(target, solver="robust", q_rest=np.zeros(7))
    with pytest.raises(ShapeError):
        chain.ik(target, solver="robust", secondary="rest", q_rest=np.zeros(3))
    with pytest.raises(InputError):
        chain.ik(target, solver="robust", position_tolerance=-1.0)
    with pytest.raises(InputError):
        chain.ik(target, solver="robust", max_restarts=1.5)


def test_kernel_cholesky_solves_spd_systems_and_falls_back_on_others() -> None:
    from robokin._kernels._linalg import solve_spd

    rng = np.random.default_rng(15)
    for m in (2, 6):
        for k in range(20):
            j = rng.normal(size=(m, 7))
            a = j @ j.T + 1e-6 * np.eye(m)
            if k == 3:
                a = -np.eye(m)  # not positive definite: must fall back, not return garbage
            b = rng.normal(size=m)
            x = np.empty(m)
            solve_spd(a, b, m, x, np.empty((m, m)), np.empty(m))
            np.testing.assert_allclose(a @ x, b, atol=1e-8)
