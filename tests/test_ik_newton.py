"""The book's Newton–Raphson IK (MR §6.2) against the book's worked numbers.

References: Example 6.1's iteration table, the 3-joint example chain's results (body and
space), Exercises 6.9, 6.12 and 6.13 (values from ../shared/reference/README.md). Iterations are
re-derived independently here with scipy's matrix logarithm and exponential.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm, logm

from robokin import Chain, InputError, NotSE3Error, OptionError, ShapeError
from robokin.ik import NewtonRaphson, newton_raphson, pose_errors
from tests.reference import UR5_HOME, UR5_SPACE, UR5_TARGET, WAM_BODY, WAM_HOME, WAM_TARGET
from tests.strategies import ad, hat6

DEG = math.pi / 180.0

# ----------------------------------------------------------------------------- chains of the book

PLANAR_HOME = np.array([[1.0, 0, 0, 2], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
PLANAR_BODY = np.array([[0.0, 0, 1, 0, 2, 0], [0, 0, 1, 0, 1, 0]])

RRP_HOME = np.array([[-1.0, 0, 0, 0], [0, 1, 0, 6], [0, 0, -1, 2], [0, 0, 0, 1]])
RRP_BODY = np.array([[0.0, 0, -1, 2, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 1, 0, 0, 0.1]])
RRP_SPACE = np.array([[0.0, 0, 1, 4, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, -1, -6, 0, -0.1]])
RRP_TARGET = np.array([[0.0, 1, 0, -5], [1, 0, 0, 4], [0, 0, -1, 1.6858], [0, 0, 0, 1]])


@pytest.fixture(scope="module")
def planar() -> Chain:
    return Chain.from_screws(PLANAR_BODY, PLANAR_HOME, "body")


# ----------------------------------------------------------------------------- independent reference


def vee6(m: np.ndarray) -> np.ndarray:
    return np.array([m[2, 1], m[0, 2], m[1, 0], m[0, 3], m[1, 3], m[2, 3]])


def body_fk(body: np.ndarray, home: np.ndarray, q: np.ndarray) -> np.ndarray:
    """T = M e^[B1]θ1 ⋯ e^[Bn]θn (MR eq. 4.16) with scipy's expm."""
    t = home.copy()
    for b, th in zip(body, q, strict=True):
        t = t @ expm(hat6(b) * th)
    return t


def body_jacobian(body: np.ndarray, q: np.ndarray) -> np.ndarray:
    """J_bi = Ad(e^−[B_n]θ_n ⋯ e^−[B_i+1]θ_i+1) B_i (MR eq. 5.18)."""
    n = len(q)
    cols = []
    for i in range(n):
        t = np.eye(4)
        for k in range(n - 1, i, -1):
            t = t @ expm(-hat6(body[k]) * q[k])
        cols.append(ad(t) @ body[i])
    return np.array(cols).T


def log6(t: np.ndarray) -> np.ndarray:
    """Exponential coordinates of T: scipy's logm, or MR Algorithm 3.1's θ = π branch."""
    r = t[:3, :3]
    if abs(np.trace(r) + 1.0) > 1e-9:
        return vee6(np.real(logm(t)))
    # tr R = −1: θ = π, ω = (r13, r23, 1 + r33) / √(2(1 + r33)) (MR eq. 3.58, first case).
    w = np.array([r[0, 2], r[1, 2], 1.0 + r[2, 2]]) / math.sqrt(2.0 * (1.0 + r[2, 2]))
    theta = math.pi
    wh = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    g_inv = np.eye(3) / theta - wh / 2 + (1 / theta - 1 / math.tan(theta / 2) / 2) * wh @ wh
    return np.concatenate((w * theta, g_inv @ t[:3, 3] * theta))


def reference_newton(body: np.ndarray, home: np.ndarray, target: np.ndarray, q0: np.ndarray, steps: int):
    """The body-form iteration of MR p. 228 from its definition, with logm and finite formulas."""
    rows = []
    q = np.array(q0, dtype=float)
    for _ in range(steps + 1):
        t = body_fk(body, home, q)
        twist = log6(np.linalg.inv(t) @ target)
        rows.append((q.copy(), t, twist))
        q = q + np.linalg.pinv(body_jacobian(body, q)) @ twist
    return rows


# ----------------------------------------------------------------------------- Example 6.1

# The book's table (3 decimals; angles 2 decimals): θ [deg], (x, y), Vb = (ωzb, vxb, vyb), ‖ωb‖, ‖vb‖.
EXAMPLE_6_1 = [
    ((0.00, 30.00), (1.866, 0.500), (1.571, 0.498, 1.858), 1.571, 1.924),
    ((34.23, 79.18), (0.429, 1.480), (0.115, -0.074, 0.108), 0.115, 0.131),
    ((29.98, 90.22), (0.363, 1.364), (-0.004, 0.000, -0.004), 0.004, 0.004),
    ((30.00, 90.00), (0.366, 1.366), (0.000, 0.000, 0.000), 0.000, 0.000),
]


def test_example_6_1_table_row_by_row(planar: Chain) -> None:
    target = planar.fk(np.array([30.0, 90.0]) * DEG)  # θd = (30°, 90°): the book's T_sd unrounded
    np.testing.assert_allclose(
        target, [[-0.5, -0.866, 0, 0.366], [0.866, -0.5, 0, 1.366], [0, 0, 1, 0], [0, 0, 0, 1]], atol=5e-4
    )
    result = newton_raphson(planar, target, np.array([0.0, 30.0]) * DEG, trace=True)
    assert result.success
    assert result.iterations == 3
    assert result.trace is not None
    steps = result.trace.steps
    assert [s.iteration for s in steps] == [0, 1, 2, 3]
    for i, (step, (theta, xy, twist, w_norm, v_norm)) in enumerate(zip(steps, EXAMPLE_6_1, strict=True)):
        np.testing.assert_allclose(np.degrees(step.q), theta, atol=0.005 + 1e-9, err_msg=f"row {i} θ")
        np.testing.assert_allclose(step.T_base_tip[:2, 3], xy, atol=0.0005 + 1e-9, err_msg=f"row {i} (x, y)")
        planar_twist = step.twist[[2, 3, 4]]
        np.testing.assert_allclose(step.twist[[0, 1, 5]], 0.0, atol=1e-12)
        if i == 2:
            # At full precision these are −0.0035, 0.0003, −0.0035 and ‖ωb‖ = 0.0035: the book
            # prints them rounded up to 0.004 (the reference notes ωzb = −0.0034…).
            np.testing.assert_allclose(planar_twist, (-0.0035, 0.0003, -0.0035), atol=1e-4)
            assert step.omega_norm == pytest.approx(0.0035, abs=1e-4)
            assert step.v_norm == pytest.approx(v_norm, abs=0.0005)
            continue
        np.testing.assert_allclose(planar_twist, twist, atol=0.0005 + 1e-9, err_msg=f"row {i} Vb")
        assert step.omega_norm == pytest.approx(w_norm, abs=0.0005 + 1e-9)
        assert step.v_norm == pytest.approx(v_norm, abs=0.0005 + 1e-9)
    # The norms are those of the twist's parts, and the last row meets the stopping test.
    for step in steps:
        assert step.omega_norm == pytest.approx(np.linalg.norm(step.twist[:3]))
        assert step.v_norm == pytest.approx(np.linalg.norm(step.twist[3:]))
    assert steps[-1].omega_norm <= 1e-3
    assert steps[-1].v_norm <= 1e-4
    assert steps[-2].omega_norm > 1e-3


def test_example_6_1_matches_the_definition_of_the_iteration(planar: Chain) -> None:
    target = planar.fk(np.array([30.0, 90.0]) * DEG)
    result = newton_raphson(planar, target, np.array([0.0, 30.0]) * DEG, trace=True)
    assert result.trace is not None
    reference = reference_newton(PLANAR_BODY, PLANAR_HOME, target, np.array([0.0, 30.0]) * DEG, 3)
    for step, (q, t, twist) in zip(result.trace.steps, reference, strict=True):
        np.testing.assert_allclose(step.q, q, atol=1e-9)
        np.testing.assert_allclose(step.T_base_tip, t, atol=1e-9)
        np.testing.assert_allclose(step.twist, twist, atol=1e-8)


def test_example_6_1_table_prints_like_the_book(planar: Chain) -> None:
    target = planar.fk(np.array([30.0, 90.0]) * DEG)
    result = newton_raphson(planar, target, np.array([0.0, 30.0]) * DEG, trace=True)
    assert result.trace is not None
    lines = result.trace.table(planar=True).splitlines()
    assert len(lines) == 5
    assert "Vb" in lines[0]
    assert lines[1] == "0 | (0.000°, 30.000°) | (1.866, 0.500) | (1.571, 0.498, 1.858) | 1.571 | 1.924"
    assert "(0.429, 1.480) | (0.115, -0.074, 0.108) | 0.115 | 0.131" in lines[2]
    assert lines[4] == "3 | (30.000°, 90.000°) | (0.366, 1.366) | (0.000, 0.000, 0.000) | 0.000 | 0.000"


# ----------------------------------------------------------------------------- 3-joint chain


def test_rrp_chain_reaches_the_books_pose() -> None:
    for screws, frame in ((RRP_BODY, "body"), (RRP_SPACE, "space")):
        chain = Chain.from_screws(screws, RRP_HOME, frame)
        np.testing.assert_allclose(
            chain.fk([np.pi / 2, 3.0, np.pi]),
            [[0, 1, 0, -5], [1, 0, 0, 4], [0, 0, -1, 1.68584073], [0, 0, 0, 1]],
            atol=1e-8,
        )


@pytest.mark.parametrize(
    ("form", "expected"),
    [("body", (1.57073819, 2.999667, 3.14153913)), ("space", (1.57073783, 2.99966384, 3.1415342))],
)
def test_rrp_chain_newton_raphson_results(form: str, expected: tuple[float, ...]) -> None:
    chain = Chain.from_screws(RRP_BODY, RRP_HOME, "body")
    result = newton_raphson(chain, RRP_TARGET, [1.5, 2.5, 3.0], form=form, eps_omega=0.01, eps_v=0.001)  # type: ignore[arg-type]
    assert result.success
    np.testing.assert_allclose(result.q, expected, atol=5e-7)
    assert result.solver == "newton"


def test_space_form_stops_on_the_space_twist() -> None:
    chain = Chain.from_screws(RRP_BODY, RRP_HOME, "body")
    result = newton_raphson(
        chain, RRP_TARGET, [1.5, 2.5, 3.0], form="space", eps_omega=0.01, eps_v=0.001, trace=True
    )
    assert result.trace is not None
    assert result.trace.frame == "space"
    for step in result.trace.steps:
        vb = vee6(np.real(logm(np.linalg.inv(step.T_base_tip) @ RRP_TARGET)))
        np.testing.assert_allclose(step.twist, ad(step.T_base_tip) @ vb, atol=1e-8)  # Vs = Ad_Tsb Vb
    # The reported errors are the tip's, not the twist norms.
    dp, dw = pose_errors(chain.fk(result.q), RRP_TARGET)
    assert result.position_error == pytest.approx(float(dp))
    assert result.orientation_error == pytest.approx(float(dw))


# ----------------------------------------------------------------------------- Exercise 6.9


def test_exercise_6_9_trace_toward_90_120(planar: Chain) -> None:
    # The first error is a rotation by exactly π (120° + 90° − 30°), where log R is ambiguous;
    # the book's MatrixLog3 picks ω = +z there, and so does robokin.
    q0 = np.array([0.0, 30.0]) * DEG
    target = planar.fk(np.array([90.0, 120.0]) * DEG)
    result = newton_raphson(planar, target, q0, trace=True)
    assert result.success
    assert result.trace is not None
    steps = result.trace.steps
    reference = reference_newton(PLANAR_BODY, PLANAR_HOME, target, q0, len(steps) - 1)
    for step, (q, _t, twist) in zip(steps, reference, strict=True):
        np.testing.assert_allclose(step.q, q, atol=1e-8)
        x = math.cos(step.q[0]) + math.cos(step.q[0] + step.q[1])
        y = math.sin(step.q[0]) + math.sin(step.q[0] + step.q[1])
        np.testing.assert_allclose(step.T_base_tip[:2, 3], (x, y), atol=1e-12)
        np.testing.assert_allclose(step.twist, twist, atol=1e-7)
    assert len(result.trace.table(planar=True).splitlines()) == len(steps) + 1
    dp, dw = pose_errors(body_fk(PLANAR_BODY, PLANAR_HOME, result.q), target)
    assert dw <= 1e-3
    assert dp <= 2e-4


# ----------------------------------------------------------------------------- Exercises 6.12, 6.13


def test_exercise_6_12_ur5_space_form_converges_wound_up() -> None:
    chain = Chain.from_screws(UR5_SPACE, UR5_HOME)
    result = newton_raphson(chain, UR5_TARGET, np.full(6, 0.1), form="space")
    assert result.success
    assert result.iterations <= 20
    # As the book warns, the answer is far off: joint 4 near 82.8 rad.
    assert result.q[3] == pytest.approx(82.8, abs=0.05)
    assert np.abs(result.q).max() > 2 * np.pi
    from tests.strategies import poe_fk

    dp, dw = pose_errors(poe_fk(UR5_SPACE, UR5_HOME, result.q), UR5_TARGET)
    assert dw <= 1e-3
    assert dp <= 1e-3


def test_exercise_6_13_wam_body_form_converges() -> None:
    chain = Chain.from_screws(WAM_BODY, WAM_HOME, "body")
    result = newton_raphson(chain, WAM_TARGET, np.full(7, 0.1), form="body")
    assert result.success
    assert np.abs(result.q).max() > np.pi  # large joint values, as the reference notes
    dp, dw = pose_errors(body_fk(WAM_BODY, WAM_HOME, result.q), WAM_TARGET)
    assert dw <= 1e-3
    assert dp <= 1e-3


# ----------------------------------------------------------------------------- solver interface


def test_registered_solver_matches_the_function(planar: Chain) -> None:
    target = planar.fk(np.array([30.0, 90.0]) * DEG)
    q0 = np.array([0.0, 30.0]) * DEG
    via_chain = planar.ik(target, q0, solver="newton", trace=True)
    direct = newton_raphson(planar, target, q0)
    np.testing.assert_array_equal(via_chain.q, direct.q)
    assert via_chain.trace is not None
    assert len(via_chain.trace.steps) == 4
    assert via_chain.solver == "newton"
    solver = NewtonRaphson.for_chain(planar, form="space")
    assert solver.solve(target, q0).success


def test_no_convergence_is_reported_not_raised(planar: Chain) -> None:
    far = np.eye(4)
    far[:3, 3] = (5.0, 0.0, 0.0)  # beyond the 2 m reach
    result = newton_raphson(planar, far, [0.1, 0.2], max_iterations=7)
    assert not result.success
    assert result.iterations == 7
    assert "not converged" in result.message
    assert result.position_error >= 3.0 - 1e-9


def test_zero_iterations_only_tests_the_guess(planar: Chain) -> None:
    target = planar.fk([0.3, 0.4])
    assert newton_raphson(planar, target, [0.3, 0.4], max_iterations=0).success
    assert not newton_raphson(planar, target, [0.0, 0.0], max_iterations=0).success


def test_ignores_limits_and_says_so_in_success() -> None:
    chain = Chain.from_screws(PLANAR_BODY, PLANAR_HOME, "body", lower=-0.1, upper=0.1)
    target = chain.fk([1.0, 1.0])
    result = newton_raphson(chain, target, [0.9, 0.9])
    assert result.success  # converged on the twist, although outside the limits
    assert np.abs(result.q).max() > 0.1


def test_solve_all_returns_distinct_converged_answers(planar: Chain) -> None:
    target = planar.fk([0.4, 1.1])
    solutions = NewtonRaphson.for_chain(planar, eps_omega=1e-9, eps_v=1e-9, all_seeds=12).solve_all(target)
    assert 1 <= len(solutions) <= 12
    for q in solutions.q:
        dp, dw = pose_errors(body_fk(PLANAR_BODY, PLANAR_HOME, q), target)
        assert dp <= 1e-8
        assert dw <= 1e-8
    wrapped = (solutions.q + np.pi) % (2 * np.pi) - np.pi
    for i in range(len(solutions)):
        for j in range(i):
            assert np.abs(wrapped[i] - wrapped[j]).max() > 1e-6


def test_bad_inputs_raise(planar: Chain) -> None:
    target = planar.fk([0.1, 0.2])
    with pytest.raises(OptionError):
        newton_raphson(planar, target, [0, 0], form="world")  # type: ignore[arg-type]
    with pytest.raises(InputError):
        newton_raphson(planar, target, [0, 0], eps_omega=0.0)
    with pytest.raises(InputError):
        newton_raphson(planar, target, [0, 0], max_iterations=-1)
    with pytest.raises(ShapeError):
        newton_raphson(planar, target, [0, 0, 0])
    with pytest.raises(ShapeError):
        newton_raphson(planar, target[:3], [0, 0])
    bad = target.copy()
    bad[0, 0] = 2.0
    with pytest.raises(NotSE3Error):
        newton_raphson(planar, bad, [0, 0])
    with pytest.raises(InputError, match="accepted"):
        planar.ik(target, [0, 0], solver="newton", tolerance=1e-3)
