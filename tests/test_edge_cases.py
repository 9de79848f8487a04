"""Numerical edge cases: singular targets, half turns, zero and 1e-300 displacements, arms from
0.1 mm to 1 km, and odd input (float32, integers, lists, views, read-only arrays, empty batches,
wrong dtypes). Each gives a correct result or a clear robokin error, never a wrong answer and
never a bare numpy/scipy exception.

References are independent of robokin: scipy's matrix exponential and rotation classes
(tests/strategies.py), exact half-turn matrices written by hand, and scaling laws.
"""

from __future__ import annotations

import datetime
import warnings

import hypothesis.extra.numpy as hnp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import robokin as rk
import robokin.robots
from robokin.ik import joint_velocities, mass_matrix, newton_raphson, pose_errors, solve_path
from tests.strategies import REVOLUTE, poe_fk, random_chain_case, rotation_error, scaled, scaled_chain

TOL = 1e-6
SLACK = 1.0 + 1e-6
UR5 = robokin.robots.load("ur5")
PUMA = robokin.robots.load("puma560")
WAM = robokin.robots.load("wam")


def gaps(chain: rk.Chain, q: np.ndarray, target: np.ndarray) -> tuple[float, float]:
    """Position [m] and rotation [rad] gaps of fk(q) to the target, by scipy's expm."""
    tip = poe_fk(chain.screws_space, chain.home, q)
    return float(np.linalg.norm(tip[:3, 3] - target[:3, 3])), float(
        np.linalg.norm(rotation_error(tip, target))
    )


def assert_solves(chain: rk.Chain, result, target: np.ndarray, tol: float = TOL) -> None:
    assert result.success, result.message
    dp, dw = gaps(chain, result.q, target)
    assert dp <= tol * SLACK, dp
    assert dw <= tol * SLACK, dw
    assert np.all(result.q >= chain.lower)
    assert np.all(result.q <= chain.upper)


def half_turn(axis: np.ndarray) -> np.ndarray:
    """R = 2 a aᵀ − I, the rotation by exactly π about the unit axis a (written without sin/cos)."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    return 2.0 * np.outer(a, a) - np.eye(3)


def pose(rotation: np.ndarray, position: np.ndarray) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = rotation, position
    return t


# ------------------------------------------------------------------------------ singular targets


def puma_stretched_elbow() -> float:
    """θ3 at which the PUMA's wrist centre is farthest from the shoulder axis (elbow straight).

    In the plane normal to the parallel axes 2 and 3 the squared distance is the law of cosines,
    A + B cos θ3 + C sin θ3; three samples give B, C and the maximum at atan2(C, B).
    """
    s = np.array(PUMA.screws_space)
    # Wrist centre at home: the common point of axes 4, 5, 6 (least squares over the three lines).
    rows, rhs = [], []
    for w, v in zip(s[3:, :3], s[3:, 3:], strict=True):
        projector = np.eye(3) - np.outer(w, w)
        rows.append(projector)
        rhs.append(projector @ np.cross(w, v))
    centre = np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]
    w2, p2 = s[1, :3], np.cross(s[1, :3], s[1, 3:])

    def squared(theta3: float) -> float:
        q = np.zeros(6)
        q[2] = theta3
        # The wrist centre moves with link 3: T(q) T(0)⁻¹ applied to its home position.
        moved = poe_fk(s[:3], np.eye(4), q[:3]) @ np.r_[centre, 1.0]
        d = moved[:3] - p2
        return float(d @ d - (d @ w2) ** 2)

    a, b, c = (squared(x) for x in (0.0, np.pi / 2, np.pi))
    big_b, big_c = 0.5 * (a - c), b - 0.5 * (a + c)
    return float(np.arctan2(big_c, big_b))


UR5_SINGULAR = {
    "wrist θ5=0": [0.3, -0.7, 0.9, 0.4, 0.0, 0.6],
    "wrist θ5=1e-12": [0.3, -0.7, 0.9, 0.4, 1e-12, 0.6],
    "wrist θ5=-1e-9": [0.3, -0.7, 0.9, 0.4, -1e-9, 0.6],
    "elbow θ3=0": [0.3, -0.7, 0.0, 0.4, 0.8, 0.6],
    "elbow θ3=1e-12": [0.3, -0.7, 1e-12, 0.4, 0.8, 0.6],
    "elbow θ3=-1e-9": [0.3, -0.7, -1e-9, 0.4, 0.8, 0.6],
    "shoulder over base": [0.3, -np.pi / 2, 0.0, -np.pi / 2, 0.8, 0.6],
}


@pytest.mark.parametrize("q", UR5_SINGULAR.values(), ids=UR5_SINGULAR.keys())
def test_ur5_targets_at_and_near_singularities(q: list[float]) -> None:
    q = np.array(q)
    target = UR5.fk(q)
    exact = np.any(np.array(q)[[2, 4]] == 0.0)
    sigma = np.linalg.svd(UR5.jacobian(q), compute_uv=False)
    assert (sigma[-1] < 1e-12 * sigma[0]) == exact or not exact
    near = q + 1e-3
    for solver in ("auto", "robust"):
        assert_solves(UR5, UR5.ik(target, near, solver=solver), target)
        assert_solves(UR5, UR5.ik(target, solver=solver), target)
    # The robust solver, started at the singular configuration itself, stays there and says so.
    at = UR5.ik(target, q, solver="robust")
    assert at.iterations == 0
    np.testing.assert_array_equal(at.q, q)
    assert at.singular == bool(sigma[-1] < 1e-6 * sigma[0])
    solutions = UR5.ik_all(target)
    assert len(solutions) > 0
    for qs in solutions.q:
        dp, dw = gaps(UR5, qs, target)
        assert dp <= TOL
        assert dw <= TOL
    # Joint velocities at a singularity are the least-squares ones: finite, and exact in range.
    twist = UR5.jacobian(q) @ np.linspace(-1, 1, 6)
    qdot = joint_velocities(UR5, q, twist)
    assert np.isfinite(qdot).all()
    assert np.abs(qdot).max() <= 10.0
    # Rounding is amplified by the condition number, up to the 1e10 beyond which it is cut off.
    condition = sigma[0] / max(sigma[-1], 1e-10 * sigma[0])
    np.testing.assert_allclose(UR5.jacobian(q) @ qdot, twist, atol=1e-12 + 1e-15 * condition)


@pytest.mark.parametrize("offset", [0.0, 1e-12, -1e-9, 1e-6])
@pytest.mark.parametrize("wrist", [0.0, 0.7])
def test_puma_stretched_elbow_and_wrist_singularities(offset: float, wrist: float) -> None:
    theta3 = puma_stretched_elbow()
    q = np.array([0.4, 0.3, theta3 + offset, 0.5, wrist, -0.2])
    assert np.all(q >= PUMA.lower)
    assert np.all(q <= PUMA.upper)
    target = PUMA.fk(q)
    if offset == 0.0:
        sigma = np.linalg.svd(PUMA.jacobian(q), compute_uv=False)
        assert sigma[-1] < 1e-9 * sigma[0]  # the stretched elbow found above is singular
    for solver in ("auto", "robust"):
        assert_solves(PUMA, PUMA.ik(target, q + 1e-3, solver=solver), target)
    for qs in PUMA.ik_all(target).q:
        dp, dw = gaps(PUMA, qs, target)
        assert dp <= TOL
        assert dw <= TOL


@pytest.mark.parametrize("beyond", [0.0, 1e-9, 1e-6, 1e-3])
def test_targets_at_and_just_beyond_the_stretched_reach(beyond: float) -> None:
    planar = robokin.robots.load("planar2r")
    reach = float(np.linalg.norm(planar.fk(np.zeros(2))[:3, 3]))  # stretched along its home
    target = planar.fk(np.array([0.7, 0.0]))
    target[:3, 3] *= (reach + beyond) / reach
    for solver, options in (("auto", {}), ("robust", {"task": "position", "max_restarts": 3})):
        result = planar.ik(target, solver=solver, **options)
        tip = poe_fk(planar.screws_space, planar.home, result.q)
        dp = float(np.linalg.norm(tip[:3, 3] - target[:3, 3]))
        assert np.isfinite(result.q).all()
        if result.success:  # only within the tolerance: the arm cannot do better than stretch
            assert dp <= TOL * SLACK
        if beyond == 0.0:
            assert result.success, (solver, result.message)
        if beyond > TOL:
            assert not result.success, (solver, dp)
    for q in planar.ik_all(target).q:
        assert float(np.linalg.norm(planar.fk(q)[:3, 3] - target[:3, 3])) <= TOL
        assert abs(((q[1] + np.pi) % (2 * np.pi)) - np.pi) <= 2e-3  # stretched: elbow straight


# ------------------------------------------------------------------------------ half turns

AXES = [
    [1, 0, 0],
    [0, 1, 0],
    [0, 0, 1],
    [1, 1, 0],
    [1, -1, 0],
    [0, 1, -1],
    [1, 1, 1],
    [1, -2, 3],
    [1e-9, 0, 1],
    [1, 1e-12, 0],
]


@pytest.mark.parametrize("axis", AXES)
@pytest.mark.parametrize("delta", [0.0, 1e-15, 1e-12, 1e-9])
def test_rotations_at_and_within_1e_12_of_a_half_turn(axis: list[float], delta: float) -> None:
    a = np.array(axis, float) / np.linalg.norm(axis)
    r = half_turn(a) if delta == 0.0 else Rotation.from_rotvec((np.pi - delta) * a).as_matrix()
    phi = rk.so3_log(r)
    assert abs(np.linalg.norm(phi) - (np.pi - delta)) <= 1e-12
    np.testing.assert_allclose(rk.so3_exp(phi), r, atol=1e-14)
    t = pose(r, [0.3, -1.0, 2.0])
    np.testing.assert_allclose(rk.se3_exp(rk.se3_log(t)), t, atol=1e-13)
    batch = np.stack([r, np.eye(3), r.T])
    np.testing.assert_allclose(rk.so3_exp(rk.so3_log(batch)), batch, atol=1e-14)
    # The error between a pose and its half-turned copy is the angle π − δ.
    _, angle = pose_errors(np.eye(4), t)
    assert abs(float(angle) - (np.pi - delta)) <= 1e-12


@pytest.mark.parametrize("delta", [0.0, 1e-12])
@pytest.mark.parametrize("seed", range(4))
def test_ik_starting_a_half_turn_away_from_the_target(delta: float, seed: int) -> None:
    rng = np.random.default_rng(seed)
    case = random_chain_case(rng, REVOLUTE, ("free",), (0.0,))
    chain = case.chain()
    axis = chain.screws_space[0, :3]
    # Target: the home pose turned about the joint axis by π − δ; seed 0 is π − δ away.
    target = poe_fk(chain.screws_space, chain.home, [np.pi - delta])
    if delta == 0.0:  # the exact half turn, built without trigonometry
        on_axis = np.cross(axis, chain.screws_space[0, 3:])
        turn = pose(half_turn(axis), on_axis - half_turn(axis) @ on_axis)
        target = turn @ chain.home
    start = np.zeros(1)
    for solver, options in (("robust", {}), ("newton", {"eps_omega": 1e-9, "eps_v": 1e-9})):
        result = chain.ik(target, start, solver=solver, **options)
        assert result.success, (solver, result.message)
        dp, dw = gaps(chain, result.q, target)
        assert dp <= TOL
        assert dw <= TOL
        assert abs(abs(result.q[0]) - (np.pi - delta)) <= 1e-6
    batch = chain.ik_batch(np.stack([target] * 20), np.zeros((20, 1)), solver="robust")
    assert batch.success.all()
    np.testing.assert_allclose(np.abs(batch.q[:, 0]), np.pi - delta, atol=1e-6)


@pytest.mark.parametrize("delta", [0.0, 1e-12])
@pytest.mark.parametrize("name", ["ur5", "puma560", "stanford", "wam", "panda"])
def test_arms_from_a_seed_turned_a_half_turn_about_the_last_axis(name: str, delta: float) -> None:
    chain = robokin.robots.load(name)
    rng = np.random.default_rng(7)
    low, high = np.maximum(chain.lower, -2.5), np.minimum(chain.upper, 2.5)
    q = rng.uniform(low + 0.1 * (high - low), high - 0.1 * (high - low))
    target = chain.fk(q)
    seed = q.copy()
    seed[-1] += (np.pi - delta) if q[-1] < 0 else -(np.pi - delta)
    seed = np.clip(seed, chain.lower, chain.upper)
    _, dw = pose_errors(chain.fk(seed), target)
    assert float(dw) > np.pi - 1e-3  # (clipping may shorten the turn a little)
    assert_solves(chain, chain.ik(target, seed, solver="robust"), target)
    assert_solves(chain, chain.ik(target, seed), target)  # analytic where one matches
    newton = chain.ik(target, seed, solver="newton", eps_omega=1e-9, eps_v=1e-9, max_iterations=50)
    if newton.success:
        assert max(gaps(chain, newton.q, target)) <= 1e-8
    batch = chain.ik_batch(np.stack([target] * 14), np.stack([seed] * 14), solver="robust")
    assert batch.success.all()
    for qb in batch.q:
        assert max(gaps(chain, qb, target)) <= TOL * SLACK


@pytest.mark.parametrize(
    "rotation",
    [np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1]), half_turn([1, 1, 0])],
    ids=["x", "y", "z", "xy"],
)
def test_targets_that_are_exact_half_turns_of_the_base_frame(rotation: np.ndarray) -> None:
    target = pose(rotation, [0.4, 0.2, 0.3])
    for chain in (UR5, PUMA):
        for solver in ("auto", "robust"):
            result = chain.ik(target, solver=solver)
            if result.success:
                assert_solves(chain, result, target)
        for q in chain.ik_all(target).q:
            assert max(gaps(chain, q, target)) <= TOL
    assert_solves(UR5, UR5.ik(target), target)


# ------------------------------------------------------------------------------ tiny displacements


@pytest.mark.parametrize("tiny", [1e-300, 5e-324, -1e-300, 1e-160])
def test_zero_and_subnormal_joint_values(tiny: float) -> None:
    for chain in (UR5, robokin.robots.load("stanford")):
        zero = np.zeros(chain.dof)
        t0, j0 = chain.fk(zero), chain.jacobian(zero)
        np.testing.assert_allclose(t0, poe_fk(chain.screws_space, chain.home, zero), atol=1e-15)
        q = np.full(chain.dof, tiny)
        # Each entry moves by at most ~|q|·(link lengths): a few |q|.
        bound = 10 * abs(tiny) + 1e-320
        assert np.abs(chain.fk(q) - t0).max() <= bound
        assert np.abs(chain.jacobian(q) - j0).max() <= bound
        batched = chain.fk(np.stack([q, zero]))
        assert np.abs(batched[0] - batched[1]).max() <= bound
        assert np.abs(batched[1] - t0).max() <= 1e-15
        jb = chain.jacobian(np.stack([q, zero]), "body")
        assert np.abs(jb[0] - jb[1]).max() <= bound


@pytest.mark.parametrize("solver", ["robust", "newton", "auto"])
@pytest.mark.parametrize("displacement", [0.0, 1e-300, 1e-200])
def test_ik_of_a_target_displaced_by_nothing(solver: str, displacement: float) -> None:
    q = np.array([0.2, -1.1, 1.3, -0.4, 1.0, 0.3])
    target = UR5.fk(q)
    target[:3, 3] += displacement
    tilt = rk.so3_exp([displacement, 0.0, 0.0])
    target[:3, :3] = target[:3, :3] @ tilt
    result = UR5.ik(target, q, solver=solver)
    assert result.success
    assert result.iterations == 0
    np.testing.assert_allclose(result.q, q, atol=1e-12)
    assert result.position_error <= 1e-15
    assert result.orientation_error <= 1e-15


def test_exponentials_and_logs_of_tiny_twists() -> None:
    for tiny in (1e-300, 5e-324, 1e-200, 0.0):
        twist = np.array([tiny, -tiny, 0.0, tiny, 0.0, -tiny])
        t = rk.se3_exp(twist)
        np.testing.assert_array_equal(t[:3, :3], np.eye(3) + rk.so3_hat(twist[:3]))
        np.testing.assert_array_equal(t[:3, 3], twist[3:])
        np.testing.assert_array_equal(rk.se3_log(t), twist)
        np.testing.assert_array_equal(rk.so3_log(rk.so3_exp(twist[:3])), twist[:3])
    qdot = joint_velocities(UR5, np.full(6, 0.4), np.full(6, 1e-300))
    reference = joint_velocities(UR5, np.full(6, 0.4), np.ones(6))
    np.testing.assert_allclose(qdot, 1e-300 * reference, rtol=1e-12, atol=0)
    np.testing.assert_array_equal(joint_velocities(UR5, np.full(6, 0.4), np.zeros(6)), np.zeros(6))


# ------------------------------------------------------------------------------ arm size

SCALES = [1e-4, 1e-2, 1.0, 1e2, 1e3]


@pytest.mark.parametrize("scale", SCALES)
def test_fk_and_jacobians_scale_with_the_arm(scale: float) -> None:
    rng = np.random.default_rng(3)
    case = random_chain_case(rng, "RRPRRRP", ("free",) * 7, (0.0,) * 7)
    unit = case.chain()
    big = scaled_chain(unit, scale)
    q = rng.uniform(-3, 3, (20, unit.dof))
    q_big = q.copy()
    q_big[:, [2, 6]] *= scale  # prismatic displacements are lengths too
    t1, t2 = unit.fk(q), big.fk(q_big)
    np.testing.assert_allclose(t2[..., :3, :3], t1[..., :3, :3], atol=1e-13)
    np.testing.assert_allclose(t2[..., :3, 3], scale * t1[..., :3, 3], rtol=0, atol=1e-13 * scale)
    for frame in ("space", "body"):
        j1, j2 = unit.jacobian(q, frame), big.jacobian(q_big, frame)
        rows = np.r_[np.ones(3), np.full(3, scale)][:, None]
        cols = np.where([t is rk.JointType.PRISMATIC for t in unit.joint_types], 1.0 / scale, 1.0)
        np.testing.assert_allclose(j2, j1 * rows * cols, rtol=0, atol=1e-12 * max(scale, 1.0))


@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("name", ["ur5", "wam"])
def test_ik_accuracy_is_relative_to_the_arm_size(scale: float, name: str) -> None:
    chain = scaled_chain(robokin.robots.load(name), scale)
    rng = np.random.default_rng(4)
    q = rng.uniform(np.maximum(chain.lower, -3), np.minimum(chain.upper, 3), (8, chain.dof))
    targets = chain.fk(q)
    reach = np.abs(np.array(chain.home)[:3, 3]).sum() + scale
    for i in range(len(q)):
        for solver in ("robust", "auto"):
            result = chain.ik(targets[i], solver=solver)
            assert result.success, (scale, solver, result.message)
            dp, dw = gaps(chain, result.q, targets[i])
            assert dp <= min(TOL, TOL * reach) * SLACK  # never more than 1e-6 of the arm
            assert dw <= TOL * SLACK
    batch = chain.ik_batch(targets, solver="robust")
    assert batch.success.all()
    assert (batch.position_error <= min(TOL, TOL * reach) * SLACK).all()


def test_a_tiny_arm_is_held_to_the_same_relative_accuracy_as_a_large_one() -> None:
    small, large = scaled_chain(UR5, 1e-4), scaled_chain(UR5, 1e3)
    q = np.array([0.2, -1.1, 1.3, -0.4, 1.0, 0.3])
    for chain, scale in ((small, 1e-4), (large, 1e3)):
        target = chain.fk(q)
        result = chain.ik(target, q + 0.2, solver="robust")
        assert result.success
        # The 1e-6 m default would be 1 % of the tiny arm; it is tightened to its length scale.
        assert result.position_error <= 1e-6 * min(1.0, 2.0 * scale)
    tight = small.ik(small.fk(q), q + 0.2, solver="robust", position_tolerance=1e-13)
    assert tight.success
    assert tight.position_error <= 1e-13


# ------------------------------------------------------------------------------ input types


def views(array: np.ndarray) -> dict[str, object]:
    """The same values as float32, a list, a strided view, Fortran order and read-only."""
    wide = np.zeros((*array.shape[:-1], 2 * array.shape[-1]))
    wide[..., ::2] = array
    readonly = array.copy()
    readonly.setflags(write=False)
    return {
        "list": array.tolist(),
        "strided view": wide[..., ::2],
        "fortran": np.asfortranarray(array),
        "read-only": readonly,
        "float32": array.astype(np.float32),
        "longdouble": array.astype(np.longdouble),
    }


def test_joint_values_of_every_array_kind_give_the_same_results() -> None:
    q = np.array([[0.2, -1.1, 1.3, -0.4, 1.0, 0.3], [0.5, 0.1, -0.2, 2.0, -1.0, 0.0]])
    expected = (UR5.fk(q), UR5.jacobian(q, "body"), UR5.link_frames(q), UR5.joint_frames(q))
    for kind, value in views(q).items():
        got = (UR5.fk(value), UR5.jacobian(value, "body"), UR5.link_frames(value), UR5.joint_frames(value))
        atol = 1e-6 if kind == "float32" else 0.0
        for a, b in zip(got, expected, strict=True):
            np.testing.assert_allclose(a, b, atol=atol, rtol=0, err_msg=kind)
        single = value[0]
        np.testing.assert_allclose(UR5.fk(single), UR5.fk(q[0]), atol=atol, rtol=0, err_msg=kind)
        np.testing.assert_allclose(
            UR5.fk_jacobian(single)[1], UR5.jacobian(q[0]), atol=atol * 10, rtol=0, err_msg=kind
        )
    integers = np.array([[0, 1, -1, 2, 0, 3]])
    np.testing.assert_allclose(UR5.fk(integers), UR5.fk(integers.astype(float)), atol=0)
    small = np.array([0, 1, 2, 2, 0, 0], dtype=np.uint8)
    np.testing.assert_array_equal(UR5.fk(small), UR5.fk(small.astype(float)))


def test_ik_inputs_of_every_array_kind() -> None:
    q = np.array([0.2, -1.1, 1.3, -0.4, 1.0, 0.3])
    target = UR5.fk(q)
    seed = q + 0.05
    expected = UR5.ik(target, seed, solver="robust")
    for kind, t_value in views(target).items():
        for seed_kind, q_value in views(seed).items():
            result = UR5.ik(t_value, q_value, solver="robust")
            if "float32" in (kind, seed_kind):  # other numbers: another (equally good) answer
                assert_solves(UR5, result, target, tol=TOL)
            else:  # the same numbers in another container: the same answer, bit for bit
                np.testing.assert_array_equal(result.q, expected.q, err_msg=f"{kind}, {seed_kind}")
        if kind != "float32":
            np.testing.assert_array_equal(UR5.ik(t_value, seed).q, UR5.ik(target, seed).q, err_msg=kind)
    batch = np.stack([target, target])
    for kind, t_value in views(batch).items():
        got = UR5.ik_batch(t_value, np.stack([seed, seed]), solver="robust")
        assert got.success.all(), kind
    # Integer targets (exact half turns with integer positions) are accepted as they are.
    integer = np.array([[1, 0, 0, 0], [0, -1, 0, 0], [0, 0, -1, 0], [0, 0, 0, 1]])
    integer[:3, 3] = 0
    np.testing.assert_array_equal(UR5.ik(integer).q, UR5.ik(integer.astype(float)).q)


def test_screws_home_and_limits_of_every_array_kind() -> None:
    screws, home = np.array(UR5.screws_space), np.array(UR5.home)
    lower, upper = np.array(UR5.lower), np.array(UR5.upper)
    q = np.array([0.2, -1.1, 1.3, -0.4, 1.0, 0.3])
    expected = rk.Chain.from_screws(screws, home, lower=lower, upper=upper)
    for kind in views(screws):
        s, h = views(screws)[kind], views(home)[kind]
        chain = rk.Chain.from_screws(s, h, lower=views(lower)[kind], upper=views(upper)[kind])
        atol = 1e-6 if kind == "float32" else 1e-15
        np.testing.assert_allclose(chain.fk(q), expected.fk(q), atol=atol, err_msg=kind)
        np.testing.assert_allclose(chain.lower, lower, atol=atol, err_msg=kind)
    # Integer screws and home (a planar RRP arm) work and are normalised exactly.
    ints = rk.Chain.from_screws(
        [[0, 0, 1, 0, 0, 0], [0, 0, 1, 0, -1, 0], [0, 0, 0, 1, 0, 0]], np.eye(4, dtype=int)
    )
    np.testing.assert_allclose(
        ints.fk([np.pi / 2, 0, 2]), poe_fk(ints.screws_space, np.eye(4), [np.pi / 2, 0, 2]), atol=1e-15
    )


def test_inputs_are_never_modified() -> None:
    rng = np.random.default_rng(0)
    q = rng.uniform(-1, 1, (3, 6))
    target = UR5.fk(q[0])
    frozen = {"q": q.copy(), "target": target.copy()}
    UR5.fk(q)
    UR5.jacobian(q, "body")
    UR5.ik(target, q[0], solver="robust")
    UR5.ik(target, q[0])
    UR5.ik_batch(np.stack([target] * 3), q, solver="robust")
    UR5.ik_all(target)
    newton_raphson(UR5, target, q[0])
    solve_path(UR5, np.stack([target, target]), q[0])
    np.testing.assert_array_equal(q, frozen["q"])
    np.testing.assert_array_equal(target, frozen["target"])


# ------------------------------------------------------------------------------ shapes


@pytest.mark.parametrize("batch", [(0,), (3, 0), (0, 2)])
def test_empty_batches_give_empty_results(batch: tuple[int, ...]) -> None:
    n = UR5.dof
    q = np.zeros((*batch, n))
    assert UR5.fk(q).shape == (*batch, 4, 4)
    assert UR5.fk(q, "link3").shape == (*batch, 4, 4)
    assert UR5.jacobian(q).shape == (*batch, 6, n)
    assert UR5.jacobian(q, "body", "link2").shape == (*batch, 6, n)
    t, j = UR5.fk_jacobian(q, "body")
    assert t.shape == (*batch, 4, 4)
    assert j.shape == (*batch, 6, n)
    assert UR5.link_frames(q).shape == (*batch, len(UR5.link_names), 4, 4)
    assert UR5.joint_frames(q).shape == (*batch, n, 4, 4)
    assert mass_matrix(UR5, q).shape == (*batch, n, n)
    targets = np.zeros((*batch, 4, 4))
    for solver in ("auto", "robust", "newton", "ur-type"):
        for seeds in (None, q, np.zeros(n)):
            result = UR5.ik_batch(targets, seeds, solver=solver)
            assert result.q.shape == (*batch, n), solver
            assert result.success.shape == batch
            assert result.position_error.shape == batch
            assert result.iterations.shape == batch
            assert not result.success.any()
    assert rk.so3_exp(np.zeros((*batch, 3))).shape == (*batch, 3, 3)
    assert rk.se3_log(np.zeros((*batch, 4, 4))).shape == (*batch, 6)
    assert rk.adjoint(np.zeros((*batch, 4, 4))).shape == (*batch, 6, 6)


def test_single_configurations_and_scalars() -> None:
    one = rk.Chain.from_screws([[0, 0, 1, 0, 0, 0]], np.eye(4))
    assert one.fk([0.3]).shape == (4, 4)  # a 0-d batch: one configuration
    assert one.fk([[0.3]]).shape == (1, 4, 4)
    with pytest.raises(rk.ShapeError, match=r"q has shape \(\)"):
        one.fk(0.3)
    with pytest.raises(rk.ShapeError, match="T_base_target"):
        one.ik(np.eye(4)[None])
    with pytest.raises(rk.ShapeError, match="T_base_target"):
        one.ik(1.0)
    with pytest.raises(rk.ShapeError, match="q0"):
        one.ik_batch(np.stack([np.eye(4)] * 2), np.zeros((3, 1)))


# ------------------------------------------------------------------------------ wrong dtypes

BAD_VALUES = {
    "complex": lambda shape: np.zeros(shape, complex),
    "complex with imaginary part": lambda shape: np.zeros(shape) + 1j,
    "complex list": lambda shape: (np.zeros(shape) + 0j).tolist(),
    "object with None": lambda shape: np.full(shape, None, dtype=object),
    "numeric strings": lambda shape: np.full(shape, "1.0"),
    "bytes": lambda shape: np.full(shape, b"1"),
    "booleans": lambda shape: np.ones(shape, bool),
    "dates": lambda shape: np.full(shape, np.datetime64("2024-01-01")),
    "time differences": lambda shape: np.full(shape, np.timedelta64(1, "s")),
    "object strings": lambda shape: np.full(shape, "x", dtype=object),
    "huge integer": lambda shape: np.full(shape, 10**400, dtype=object),
    "ragged": lambda shape: [[0.0] * 6, [0.0]],
    "text": lambda shape: "0 0 0 0 0 0",
    "date object": lambda shape: np.full(shape, datetime.date(2024, 1, 1), dtype=object),
}


def entry_points(bad) -> dict[str, object]:
    """Every public call that takes an array, with ``bad(shape)`` in one argument."""
    q, target = np.zeros(6), UR5.fk(np.zeros(6))
    chain_args = {"screws": np.array(UR5.screws_space), "home": np.array(UR5.home)}
    return {
        "fk": lambda: UR5.fk(bad((6,))),
        "fk batch": lambda: UR5.fk(bad((2, 6))),
        "jacobian": lambda: UR5.jacobian(bad((6,)), "body"),
        "fk_jacobian": lambda: UR5.fk_jacobian(bad((3, 6))),
        "link_frames": lambda: UR5.link_frames(bad((6,))),
        "joint_frames": lambda: UR5.joint_frames(bad((6,))),
        "ik target": lambda: UR5.ik(bad((4, 4))),
        "ik robust target": lambda: UR5.ik(bad((4, 4)), solver="robust"),
        "ik seed": lambda: UR5.ik(target, bad((6,))),
        "ik robust seed": lambda: UR5.ik(target, bad((6,)), solver="robust"),
        "ik_batch target": lambda: UR5.ik_batch(bad((2, 4, 4))),
        "ik_batch seed": lambda: UR5.ik_batch(np.stack([target] * 2), bad((2, 6)), solver="robust"),
        "ik_all": lambda: UR5.ik_all(bad((4, 4))),
        "q_rest": lambda: UR5.ik(target, solver="robust", secondary="rest", q_rest=bad((6,))),
        "newton_raphson": lambda: newton_raphson(UR5, target, bad((6,))),
        "solve_path": lambda: solve_path(UR5, bad((2, 4, 4)), q),
        "joint_velocities": lambda: joint_velocities(UR5, q, bad((6,))),
        "mass_matrix": lambda: mass_matrix(UR5, bad((6,))),
        "screws": lambda: rk.Chain.from_screws(bad((6, 6)), chain_args["home"]),
        "home": lambda: rk.Chain.from_screws(chain_args["screws"], bad((4, 4))),
        "lower": lambda: rk.Chain.from_screws(**chain_args, lower=bad((6,))),
        "velocity_limits": lambda: rk.Chain.from_screws(**chain_args, velocity_limits=bad((6,))),
        "so3_exp": lambda: rk.so3_exp(bad((3,))),
        "so3_log": lambda: rk.so3_log(bad((3, 3))),
        "se3_exp": lambda: rk.se3_exp(bad((6,))),
        "se3_log": lambda: rk.se3_log(bad((4, 4))),
        "adjoint": lambda: rk.adjoint(bad((4, 4))),
        "transform_inverse": lambda: rk.transform_inverse(bad((4, 4))),
        "so3_hat": lambda: rk.so3_hat(bad((3,))),
        "se3_vee": lambda: rk.se3_vee(bad((4, 4))),
    }


@pytest.mark.parametrize("kind", BAD_VALUES)
def test_wrong_dtypes_raise_robokin_errors_everywhere(kind: str) -> None:
    bad = BAD_VALUES[kind]
    for name, call in entry_points(bad).items():
        with pytest.raises(rk.InputError) as info:
            call()
        message = str(info.value)
        assert "real numbers" in message or "shape" in message or "SE(3)" in message, (name, message)


@pytest.mark.parametrize(
    ("options", "words"),
    [
        ({"seed": -1}, "seed must be an integer ≥ 0"),
        ({"seed": 1.5}, "seed"),
        ({"seed": "a"}, "seed"),
        ({"enforce_limits": "no"}, "enforce_limits must be True or False"),
        ({"enforce_limits": 0}, "enforce_limits"),
        ({"position_tolerance": "1e-6"}, "position_tolerance"),
        ({"position_tolerance": 0.0}, "position_tolerance"),
        ({"position_tolerance": np.nan}, "position_tolerance"),
        ({"max_restarts": 2.0}, "max_restarts"),
        ({"timeout": -1.0}, "timeout"),
        ({"mask": [1, 0, 0, 0, 0, 2]}, "mask"),
        ({"mask": "xyzxyz"}, "mask"),
        ({"q_rest": np.zeros(6)}, "q_rest"),
    ],
)
def test_bad_robust_options_raise_input_errors(options: dict, words: str) -> None:
    with pytest.raises(rk.InputError, match=words):
        UR5.ik(np.eye(4), solver="robust", **options)


@pytest.mark.parametrize(
    ("options", "words"),
    [
        ({"seed": -1}, "seed"),
        ({"seed": "a"}, "seed"),
        ({"all_seeds": 0}, "all_seeds"),
        ({"eps_v": "1e-3"}, "eps_v"),
        ({"eps_omega": -1.0}, "eps_omega"),
        ({"trace": "yes"}, "trace"),
        ({"max_iterations": -1}, "max_iterations"),
        ({"form": "world"}, "form"),
    ],
)
def test_bad_newton_options_raise_input_errors(options: dict, words: str) -> None:
    with pytest.raises(rk.InputError, match=words):
        UR5.ik_all(np.eye(4), solver="newton", **options)


def test_numpy_scalars_are_accepted_as_options() -> None:
    target = UR5.fk(np.full(6, 0.3))
    result = UR5.ik(
        target, solver="newton", eps_v=np.float32(1e-3), eps_omega=np.float64(1e-3), seed=np.int64(2)
    )
    assert isinstance(result.success, bool)
    assert UR5.ik(target, solver="robust", seed=np.int32(3), enforce_limits=np.bool_(True)).success


@pytest.mark.parametrize("solver", [3, None, ["robust"], 1.5, b"robust"])
def test_a_solver_that_is_not_a_name_raises(solver: object) -> None:
    with pytest.raises(rk.OptionError, match="solver"):
        UR5.ik(np.eye(4), solver=solver)  # type: ignore[arg-type]
    with pytest.raises(rk.OptionError, match="'auto'"):
        UR5.ik_batch(np.eye(4)[None], solver=solver)  # type: ignore[arg-type]


def test_bad_chain_arguments_raise_input_errors() -> None:
    screws, home = np.array(UR5.screws_space), np.array(UR5.home)
    with pytest.raises(rk.InputError, match="not one string"):
        rk.Chain.from_screws(screws[:1], home, joint_names="a")
    with pytest.raises(rk.InputError, match="unit_tolerance"):
        rk.Chain.from_screws(screws, home, unit_tolerance="x")  # type: ignore[arg-type]
    with pytest.raises(rk.InputError, match="unit_tolerance"):
        rk.Chain.from_screws(screws, home, unit_tolerance=2.0)
    with pytest.raises(rk.UnknownNameError, match="link"):
        UR5.fk(np.zeros(6), link=3)  # type: ignore[arg-type]


def test_huge_finite_joint_values_stay_finite() -> None:
    for value in (1e200, -1e300, 1.7e308):
        q = np.full(6, value)
        t = UR5.fk(q)
        assert np.isfinite(t).all()
        assert np.isfinite(UR5.jacobian(q)).all()
        np.testing.assert_allclose(t[:3, :3].T @ t[:3, :3], np.eye(3), atol=1e-12)
        # sin and cos reduce huge arguments exactly: the pose is that of the reduced angles.
        reduced = np.arctan2(np.sin(q), np.cos(q))
        np.testing.assert_allclose(t, poe_fk(UR5.screws_space, UR5.home, reduced), atol=1e-12)
    prismatic = rk.Chain.from_screws([[0, 0, 0, 1, 0, 0]], np.eye(4))
    assert prismatic.fk([1e300])[0, 3] == 1e300


# ------------------------------------------------------------------------------ fuzzing

ODD_FLOATS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 5e-324, 1e-300, 1e300, 1.7976931348623157e308, np.pi, -np.pi]),
)
ODD_ARRAYS = st.one_of(
    hnp.arrays(
        st.sampled_from(
            [np.float64, np.float32, np.int64, np.int8, np.uint16, np.complex128, np.bool_, "U3", object]
        ),
        hnp.array_shapes(min_dims=0, max_dims=4, min_side=0, max_side=7),
        elements=None,
    ),
    hnp.arrays(
        np.float64,
        st.sampled_from([(6,), (2, 6), (4, 4), (2, 4, 4), (3,), (3, 3), (6, 6)]),
        elements=ODD_FLOATS,
    ),
    st.lists(ODD_FLOATS, max_size=8),
    st.none(),
    st.text(max_size=5),
)


# Seeds of the closed-form solvers are fuzzed through the robust solver's entries only.
FUZZED = sorted(set(entry_points(lambda shape: None)) - {"ik seed"})


@settings(max_examples=scaled(60), suppress_health_check=list(HealthCheck))
@given(st.sampled_from(FUZZED), ODD_ARRAYS)
def test_fuzzed_array_arguments_give_results_or_robokin_errors(name: str, value: object) -> None:
    call = entry_points(lambda shape: value)[name]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy warning either: those mean a silent inf or NaN
        try:
            out = call()
        except rk.RobokinError:
            return
    for part in out if isinstance(out, tuple) else (out,):
        if isinstance(part, np.ndarray):
            assert np.isfinite(part).all(), name
