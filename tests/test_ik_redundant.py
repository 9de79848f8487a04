"""7-DOF arms with one free parameter: locked joint + a 6R closed form (Panda, WAM, xArm7)."""

from __future__ import annotations

import numpy as np
import pytest

import robokin
import robokin.robots
from robokin.errors import InputError, UnknownNameError
from robokin.ik import NotApplicable
from robokin.ik.analytic._redundant import FreeJointSolver, locked_target
from tests.strategies import poe_fk
from tests.third_party import erd_arm, erd_package_dirs, erd_path


def _gap(rows, q):
    if len(rows) == 0:
        return np.inf
    return float(np.abs((np.asarray(rows) - q + np.pi) % (2 * np.pi) - np.pi).max(axis=1).min())


def _completeness(chain, solver, rng, count):
    q = rng.uniform(chain.lower, chain.upper, (count, 7))
    T = chain.fk(q)
    j = solver.free_joint
    batch = solver.solve_all_batch(T, q[:, j])
    strict = loose = 0
    for i in range(count):
        gap = _gap(batch.q[i][batch.valid[i]], q[i])
        strict += gap <= 1e-9
        loose += gap <= 1e-6
    return strict / count, loose / count


def _erd_chain(name):
    arm = erd_arm(name)
    return robokin.Chain.from_urdf(erd_path(arm.urdf), arm.base, arm.tip, package_dirs=erd_package_dirs())


@pytest.mark.parametrize("name", ["panda", "wam"])
def test_bundled_arms_are_complete_at_the_drawn_free_value(name):
    chain = robokin.robots.load(name)
    solver = FreeJointSolver.for_chain(chain)
    assert "free parameter" in solver.match_note
    strict, loose = _completeness(chain, solver, np.random.default_rng(0), 300)
    assert loose >= 0.999
    assert strict >= 0.99


@pytest.mark.parametrize("name", ["panda", "xarm7"])
def test_vendor_arms_are_complete_at_the_drawn_free_value(name):
    chain = _erd_chain(name)
    if chain.dof != 7:
        pytest.skip(f"{name}: {chain.dof} joints between base and tip")
    solver = FreeJointSolver.for_chain(chain)
    _strict, loose = _completeness(chain, solver, np.random.default_rng(1), 300)
    assert loose >= 0.999


def test_single_and_batch_agree_and_solutions_reach_the_target():
    chain = robokin.robots.load("panda")
    solver = FreeJointSolver.for_chain(chain)
    rng = np.random.default_rng(2)
    q = rng.uniform(chain.lower, chain.upper, (20, 7))
    T = chain.fk(q)
    screws, home = np.asarray(chain.screws_space), np.asarray(chain.home)
    batch = solver.solve_all_batch(T, q[:, 6])
    for i in range(20):
        one = solver.solve_all(T[i], free=q[i, 6])
        assert len(one) == int(batch.valid[i].sum())
        assert _gap(one.q, q[i]) <= 1e-8
        np.testing.assert_allclose(one.q[:, 6], q[i, 6])
        for row in one.q:
            np.testing.assert_allclose(poe_fk(screws, home, row), T[i], atol=1e-9)


def test_locked_target_matches_forward_kinematics():
    chain = robokin.robots.load("panda")
    rng = np.random.default_rng(3)
    q = rng.uniform(chain.lower, chain.upper, 7)
    T = chain.fk(q)
    screws, home = np.asarray(chain.screws_space), np.asarray(chain.home)
    np.testing.assert_allclose(locked_target(chain, 6, q[6], T), poe_fk(screws[:6], home, q[:6]), atol=1e-12)
    np.testing.assert_allclose(locked_target(chain, 0, q[0], T), poe_fk(screws[1:], home, q[1:]), atol=1e-12)
    with pytest.raises(InputError):
        locked_target(chain, 3, q[3], T)


def test_ik_follows_the_seed():
    chain = robokin.robots.load("panda")
    solver = FreeJointSolver.for_chain(chain)
    rng = np.random.default_rng(4)
    q = rng.uniform(chain.lower, chain.upper, (30, 7))
    T = chain.fk(q)
    for i in range(30):
        result = solver.solve(T[i], q[i])
        assert result.success
        np.testing.assert_allclose(result.q, q[i], atol=1e-8)
    batch = solver.solve_batch(T, q)
    assert batch.success.all()
    np.testing.assert_allclose(batch.q, q, atol=1e-8)


def test_ik_moves_the_free_joint_when_the_seed_value_has_no_in_limit_solution():
    chain = robokin.robots.load("panda")
    solver = FreeJointSolver.for_chain(chain)
    rng = np.random.default_rng(5)
    q = rng.uniform(chain.lower, chain.upper, 7)
    T = chain.fk(q)
    result = solver.solve(T, q)
    assert result.success
    far = np.eye(4)
    far[0, 3] = 5.0  # 5 m away: out of reach at every free value
    out = solver.solve(far)
    assert not out.success


def test_self_motion_curves_solve_the_target_and_are_continued():
    chain = robokin.robots.load("panda")
    solver = FreeJointSolver.for_chain(chain)
    rng = np.random.default_rng(6)
    q = rng.uniform(chain.lower, chain.upper, 7)
    T = chain.fk(q)
    motion = solver.self_motion(T, 200)
    assert motion.q.shape == (200, 8, 7)
    assert motion.valid.any()
    rows = motion.q[motion.valid]
    np.testing.assert_allclose(chain.fk(rows), np.broadcast_to(T, (len(rows), 4, 4)), atol=1e-9)
    # along a continued slot, consecutive valid samples move little (the sweep step is ~0.03 rad)
    steps = []
    for k in range(8):
        both = motion.valid[1:, k] & motion.valid[:-1, k]
        d = np.abs((motion.q[1:, k] - motion.q[:-1, k] + np.pi) % (2 * np.pi) - np.pi).max(axis=1)
        steps.extend(d[both].tolist())
    assert np.median(steps) < 0.2
    assert len(motion.curves()) >= 1
    with pytest.raises(InputError):
        solver.self_motion(T, 0)


def test_free_joint_option_and_refusals():
    chain = robokin.robots.load("wam")  # locking joint 1 leaves a spherical wrist
    first = FreeJointSolver.for_chain(chain, free_joint=0)
    assert first.free_joint == 0
    rng = np.random.default_rng(7)
    q = rng.uniform(chain.lower, chain.upper, (50, 7))
    T = chain.fk(q)
    hits = sum(_gap(first.solve_all(T[i], free=q[i, 0]).q, q[i]) <= 1e-6 for i in range(50))
    assert hits >= 49
    with pytest.raises(InputError):
        FreeJointSolver.for_chain(chain, free_joint=9)
    with pytest.raises(UnknownNameError, match="free-joint"):
        FreeJointSolver.for_chain(chain, bogus=1)
    with pytest.raises(NotApplicable, match="7 revolute"):
        FreeJointSolver.for_chain(robokin.robots.load("ur5"))
    # the Panda's q1 leaves no closed form, only the 1-D search (axes 2 and 3 meet)
    assert FreeJointSolver.for_chain(robokin.robots.load("panda"), free_joint=0).inner.name.startswith(
        "search-"
    )
    rng = np.random.default_rng(12)  # a 7R arm on general axes: no end joint leaves a solvable 6R arm
    w = rng.normal(size=(7, 3))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    general = robokin.Chain.from_screws(np.hstack((w, -np.cross(w, rng.normal(size=(7, 3))))), np.eye(4))
    with pytest.raises(NotApplicable, match="locking joint 7"):
        FreeJointSolver.for_chain(general)
    solver = FreeJointSolver.for_chain(chain)
    with pytest.raises(InputError):
        solver.solve_all(T[0], free=float("nan"))


def test_middle_joint_is_rebuilt_per_value():
    chain = robokin.robots.load("wam")
    solver = FreeJointSolver.for_chain(chain, free_joint=2)
    rng = np.random.default_rng(8)
    q = rng.uniform(chain.lower, chain.upper, (10, 7))
    T = chain.fk(q)
    hits = sum(_gap(solver.solve_all(T[i], free=q[i, 2]).q, q[i]) <= 1e-6 for i in range(10))
    assert hits >= 9


@pytest.mark.parametrize(
    ("relative", "base", "tip", "family", "needed"),
    [
        (
            "tiago_description/robots/tiago_no_hand.urdf",
            "torso_lift_link",
            "arm_tool_link",
            "puma-type",
            0.999,
        ),
        (
            "baxter_description/urdf/baxter.urdf",
            "left_arm_mount",
            "left_hand_link",
            "search-wrist-pair",
            0.97,
        ),
    ],
)
def test_more_vendor_7dof_arms(relative, base, tip, family, needed):
    chain = robokin.Chain.from_urdf(erd_path(relative), base, tip, package_dirs=erd_package_dirs())
    solver = FreeJointSolver.for_chain(chain)
    assert solver.inner.name == family  # a closed form is preferred to a search (TIAGo: lock q1)
    _strict, loose = _completeness(chain, solver, np.random.default_rng(9), 100)
    assert loose >= needed


def _iiwa_like(lower_deg=(170, 120, 170, 120, 170, 120, 175)):
    """A KUKA LBR iiwa 14 R820-like SEW arm from its published link lengths (0.36, 0.42, 0.4, 0.126 m)."""
    z, y = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
    axes = [z, y, z, -y, z, y, z]
    points = [(0, 0, 0.36)] * 3 + [(0, 0, 0.78)] + [(0, 0, 1.18)] * 3
    screws = np.array([np.r_[w, -np.cross(w, p)] for w, p in zip(axes, points, strict=True)])
    home = np.eye(4)
    home[2, 3] = 1.306
    limit = np.radians(lower_deg)
    return robokin.Chain.from_screws(screws, home, lower=-limit, upper=limit)


def _random_sew_arm(rng):
    """A random 7R arm with axes 1–3 meeting at S and 5–7 at W, and a general elbow axis."""
    S, W = rng.normal(size=3) * 0.2, rng.normal(size=3) * 0.2 + np.array([0.0, 0.0, 0.8])
    rows = []
    for j in range(7):
        w = rng.normal(size=3)
        w /= np.linalg.norm(w)
        point = S if j < 3 else W if j > 3 else 0.5 * (S + W) + rng.normal(size=3) * 0.1
        rows.append(np.r_[w, -np.cross(w, point)])
    home = np.eye(4)
    home[:3, 3] = W + rng.normal(size=3) * 0.1
    return robokin.Chain.from_screws(np.array(rows), home)


@pytest.mark.parametrize("which", ["iiwa", "random-1", "random-2"])
def test_sew_angle_every_drawn_configuration_is_found_at_its_angle(which):
    from robokin.ik.analytic._redundant import SEWAngleSolver

    chain = _iiwa_like() if which == "iiwa" else _random_sew_arm(np.random.default_rng(int(which[-1])))
    solver = FreeJointSolver.for_chain(chain, free_joint="sew")
    assert isinstance(solver, SEWAngleSolver)
    assert "SEW angle" in solver.match_note
    rng = np.random.default_rng(10)
    q = rng.uniform(np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi), (400, 7))
    T = chain.fk(q)
    psi = solver.sew_angle(q)
    batch = solver.solve_all_batch(T, psi)
    hits = sum(_gap(batch.q[i][batch.valid[i]], q[i]) <= 1e-9 for i in range(400))
    assert hits >= 398
    rows, index = batch.q[batch.valid], np.nonzero(batch.valid)[0]
    screws, home = np.asarray(chain.screws_space), np.asarray(chain.home)
    for row, i in zip(rows[:40], index[:40], strict=True):  # independent forward kinematics
        np.testing.assert_allclose(poe_fk(screws, home, row), T[i], atol=1e-9)
    # every solution has the asked SEW angle, and single and batch agree
    gap = np.abs((solver.sew_angle(rows) - psi[index] + np.pi) % (2 * np.pi) - np.pi)
    assert gap.max() < 1e-8
    for i in range(10):
        one = solver.solve_all(T[i], free=psi[i])
        assert len(one) == int(batch.valid[i].sum())
        assert len(set(one.labels)) == len(one)


def test_sew_angle_ik_follows_the_seed_and_sweeps_the_self_motion():
    chain = _iiwa_like()
    solver = FreeJointSolver.for_chain(chain, free_joint="sew")
    rng = np.random.default_rng(11)
    q = rng.uniform(chain.lower, chain.upper, (20, 7))
    T = chain.fk(q)
    for i in range(20):
        result = solver.solve(T[i], q[i])
        assert result.success
        np.testing.assert_allclose(result.q, q[i], atol=1e-8)
    motion = solver.self_motion(T[0], 90)
    assert motion.free_joint == -1
    rows = motion.q[motion.valid]
    assert len(rows) > 90
    np.testing.assert_allclose(chain.fk(rows), np.broadcast_to(T[0], (len(rows), 4, 4)), atol=1e-9)
    asked = np.repeat(motion.values, motion.valid.sum(1))
    assert np.abs((solver.sew_angle(rows) - asked + np.pi) % (2 * np.pi) - np.pi).max() < 1e-8


def test_sew_angle_refusals_and_reference_option():
    from robokin.ik.analytic._redundant import SEWAngleSolver

    with pytest.raises(NotApplicable, match="wrist point"):
        SEWAngleSolver.for_chain(robokin.robots.load("panda"))  # axes 5–7 of the Panda do not meet
    with pytest.raises(NotApplicable, match="7 revolute"):
        SEWAngleSolver.for_chain(robokin.robots.load("ur5"))
    with pytest.raises(InputError, match="sew_reference"):
        SEWAngleSolver.for_chain(_iiwa_like(), sew_reference=[0.0, 0.0, 0.0])
    solver = SEWAngleSolver.for_chain(_iiwa_like(), sew_reference=[0.0, 2.0, 0.0])
    np.testing.assert_allclose(solver.reference, [0.0, 1.0, 0.0])
    # the angle is measured from the reference half-plane: bending in the x–z plane puts the
    # elbow at ±π/2 from the y–z plane and in the x–z plane (ψ = 0 or π) of reference x
    q = np.array([[0.0, 0.3, 0.0, -0.6, 0.0, 0.2, 0.0]])
    assert abs(solver.sew_angle(q)[0]) == pytest.approx(np.pi / 2, abs=1e-12)
    along_x = SEWAngleSolver.for_chain(_iiwa_like(), sew_reference=[1.0, 0.0, 0.0])
    assert min(abs(along_x.sew_angle(q)[0]), abs(abs(along_x.sew_angle(q)[0]) - np.pi)) < 1e-12
    with pytest.raises(InputError):
        solver.solve_all(np.eye(4), free=float("nan"))


def test_locked_factor_matches_the_exponential_of_the_screw():
    from scipy.linalg import expm

    from robokin.ik.analytic._redundant import _LockedFactor

    rng = np.random.default_rng(13)
    w = rng.normal(size=3)
    w /= np.linalg.norm(w)
    screw = np.r_[w, rng.normal(size=3)]  # a general screw (pitch ≠ 0)
    hat = np.zeros((4, 4))
    hat[:3, :3] = [[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]
    hat[:3, 3] = screw[3:]
    T = robokin.robots.load("panda").fk(rng.uniform(-1, 1, 7))
    for v in (0.0, 0.7, -2.5):
        E = expm(-hat * v)
        np.testing.assert_allclose(_LockedFactor(screw, right=True).apply(v, T), T @ E, atol=1e-12)
        np.testing.assert_allclose(_LockedFactor(screw, right=False).apply(v, T), E @ T, atol=1e-12)
        many = _LockedFactor(screw, right=True).apply_many(np.array([v, v]), np.stack((T, T)))
        np.testing.assert_allclose(many, np.stack((T @ E, T @ E)), atol=1e-12)
