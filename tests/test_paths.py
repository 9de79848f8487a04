"""Pose paths and time scalings (MR §9.1-9.2) against the book's formulas, and retimed path IK."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.linalg import expm, logm

import robokin as rk
from robokin import paths, robots
from robokin.ik import solve_path
from tests.strategies import random_transform


def _log(T: np.ndarray) -> np.ndarray:
    """The se(3) matrix log with scipy (an independent reference)."""
    return np.real(logm(T))


@given(st.integers(0, 10_000))
def test_screw_line_is_one_constant_screw_motion(seed: int) -> None:
    rng = np.random.default_rng(seed)
    start, end = random_transform(rng), random_transform(rng)
    # keep the rotation angle away from π, where the log (the screw axis) is not unique
    if np.arccos(np.clip((np.trace(start[:3, :3].T @ end[:3, :3]) - 1) / 2, -1, 1)) > 3.0:
        return
    path = paths.line(start, end, 9)
    assert path.kind == "screw"
    np.testing.assert_allclose(path.poses[0], start, atol=1e-12)
    np.testing.assert_allclose(path.poses[-1], end, atol=1e-9)
    np.testing.assert_allclose(path.s, np.linspace(0, 1, 9))
    # X(s) = X_start expm(log(X_start⁻¹ X_end) s): every step is the same relative motion
    twist = _log(np.linalg.inv(start) @ end)
    for k, s in enumerate(path.s):
        np.testing.assert_allclose(path.poses[k], start @ expm(twist * s), atol=1e-9)
    steps = [np.linalg.inv(a) @ b for a, b in zip(path.poses[:-1], path.poses[1:], strict=True)]
    for step in steps[1:]:
        np.testing.assert_allclose(step, steps[0], atol=1e-9)


@given(st.integers(0, 10_000))
def test_decoupled_line_moves_the_origin_straight_and_turns_on_the_geodesic(seed: int) -> None:
    rng = np.random.default_rng(seed)
    start, end = random_transform(rng), random_transform(rng)
    path = paths.line(start, end, np.array([0.0, 0.1, 0.5, 0.75, 1.0]), kind="decoupled")
    for pose, s in zip(path.poses, path.s, strict=True):
        np.testing.assert_allclose(pose[:3, 3], (1 - s) * start[:3, 3] + s * end[:3, 3], atol=1e-12)
        r = pose[:3, :3]
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-12)
    # equal steps in s turn by equal angles about one fixed axis (in the start frame)
    rel = [start[:3, :3].T @ p[:3, :3] for p in path.poses]
    angle = [np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1)) for r in rel]
    total = angle[-1]
    np.testing.assert_allclose(angle, np.array(path.s) * total, atol=1e-7)
    np.testing.assert_allclose(path.poses[-1], end, atol=1e-9)


def test_screw_and_decoupled_differ_when_the_frame_turns() -> None:
    start = np.eye(4)
    end = np.eye(4)
    end[:3, :3] = expm(np.array([[0, -1, 0], [1, 0, 0], [0, 0, 0]]) * np.pi / 2)
    end[:3, 3] = [1.0, 0.0, 0.0]
    screw = paths.line(start, end, 5)
    straight = paths.line(start, end, 5, "decoupled")
    mid = 2
    np.testing.assert_allclose(straight.poses[mid][:3, 3], [0.5, 0, 0], atol=1e-12)
    assert np.linalg.norm(screw.poses[mid][:3, 3] - [0.5, 0, 0]) > 0.05  # a helix, not a line
    np.testing.assert_allclose(screw.poses[mid][:3, :3], straight.poses[mid][:3, :3], atol=1e-12)


@pytest.mark.parametrize("make", [paths.cubic, paths.quintic, paths.trapezoidal])
def test_time_scalings_are_monotone_with_zero_end_velocity(make) -> None:
    timing = make(2.5, 201)
    assert isinstance(timing, paths.TimeScaling)
    assert len(timing) == 201
    assert timing.duration == 2.5
    np.testing.assert_allclose([timing.s[0], timing.s[-1]], [0.0, 1.0], atol=1e-15)
    np.testing.assert_allclose([timing.times[0], timing.times[-1]], [0.0, 2.5])
    assert np.all(np.diff(timing.s) >= 0.0)
    assert timing.s_dot[0] == pytest.approx(0.0, abs=1e-15)
    assert timing.s_dot[-1] == pytest.approx(0.0, abs=1e-12)
    assert np.all(timing.s_dot >= -1e-15)
    # ṡ and s̈ are the derivatives of s (central differences inside)
    dt = timing.times[1] - timing.times[0]
    np.testing.assert_allclose(np.gradient(timing.s, dt)[1:-1], timing.s_dot[1:-1], atol=5e-3)
    if make is not paths.trapezoidal:  # the trapezoid's s̈ jumps at the corners
        np.testing.assert_allclose(np.gradient(timing.s_dot, dt)[2:-2], timing.s_ddot[2:-2], atol=5e-3)
    # ∫ ṡ dt = 1
    assert np.trapezoid(timing.s_dot, timing.times) == pytest.approx(1.0, abs=1e-3)
    with pytest.raises(ValueError, match="read-only"):
        timing.s[0] = 1.0


def test_book_values_of_the_polynomial_scalings() -> None:
    # MR §9.2.1: cubic peak ṡ = 3/(2T) at T/2, quintic peak ṡ = 15/(8T) with s̈(0) = s̈(T) = 0
    T = 4.0
    cubic = paths.cubic(T, 5)
    assert cubic.s[2] == pytest.approx(0.5)
    assert cubic.s_dot[2] == pytest.approx(3 / (2 * T))
    assert cubic.s_ddot[0] == pytest.approx(6 / T**2)
    quintic = paths.quintic(T, 5)
    assert quintic.s[2] == pytest.approx(0.5)
    assert quintic.s_dot[2] == pytest.approx(15 / (8 * T))
    assert quintic.s_ddot[0] == pytest.approx(0.0)
    assert quintic.s_ddot[-1] == pytest.approx(0.0, abs=1e-12)


def test_trapezoid_cruises_at_the_given_speed() -> None:
    # MR eq. 9.16-9.18: with v, a and T = (a + v²)/(va) the profile reaches s = 1 at T
    T, v = 2.0, 0.8
    timing = paths.trapezoidal(T, 2001, velocity=v)
    a = v * v / (v * T - 1)
    assert (a + v * v) / (v * a) == pytest.approx(T)
    assert timing.s_dot.max() == pytest.approx(v)
    assert np.abs(timing.s_ddot).max() == pytest.approx(a)
    cruise = (timing.times > v / a + 1e-9) & (timing.times < T - v / a - 1e-9)
    np.testing.assert_allclose(timing.s_dot[cruise], v)
    bang = paths.trapezoidal(T, 101, velocity=2 / T)  # no cruise phase
    assert bang.s[50] == pytest.approx(0.5)
    with pytest.raises(rk.InputError, match="velocity must lie"):
        paths.trapezoidal(T, 11, velocity=0.4)
    with pytest.raises(rk.InputError, match="velocity must lie"):
        paths.trapezoidal(T, 11, velocity=1.2)
    with pytest.raises(rk.InputError, match="duration"):
        paths.cubic(0.0, 11)
    with pytest.raises(rk.InputError, match="steps"):
        paths.quintic(1.0, 1)


def test_line_sampled_by_a_time_scaling_keeps_its_times() -> None:
    start, end = np.eye(4), random_transform(np.random.default_rng(1), 0.3)
    timing = paths.quintic(3.0, 31)
    path = paths.line(start, end, timing)
    np.testing.assert_array_equal(path.s, timing.s)
    np.testing.assert_array_equal(path.times, timing.times)
    assert len(path) == 31
    with pytest.raises(rk.OptionError, match="kind"):
        paths.line(start, end, 5, kind="linear")
    with pytest.raises(rk.InputError, match=r"\[0, 1\]"):
        paths.line(start, end, [0.0, 1.5])
    with pytest.raises(rk.NotSE3Error):
        paths.line(2 * np.eye(4), end, 5)


def test_via_passes_through_every_pose_once() -> None:
    rng = np.random.default_rng(3)
    poses = np.stack([random_transform(rng) for _ in range(4)])
    path = paths.via(poses, 6)
    assert len(path) == 3 * 5 + 1
    for i in range(4):
        np.testing.assert_allclose(path.poses[5 * i], poses[i], atol=1e-9)
    np.testing.assert_allclose(path.s[[0, 5, 10, 15]], [0, 1 / 3, 2 / 3, 1])
    assert np.all(np.diff(path.s) > 0)
    timed = paths.via(poses, paths.cubic(1.0, 6), kind="screw")
    np.testing.assert_allclose(timed.times[[0, 5, 10, 15]], [0.0, 1.0, 2.0, 3.0])
    assert np.all(np.diff(timed.times) > 0)
    with pytest.raises(rk.ShapeError, match="poses"):
        paths.via(poses[:1], 5)
    with pytest.raises(rk.InputError, match="start at 0"):
        paths.via(poses, [0.2, 1.0])


def test_solve_path_follows_a_timed_line_and_retimes_within_velocity_limits() -> None:
    chain = robots.load("ur5")
    q0 = np.array([0.3, -1.2, 1.4, -1.6, -1.5, 0.2])
    start = chain.fk(q0)
    end = start.copy()
    end[:3, 3] += [0.0, 0.35, -0.1]
    path = paths.line(start, end, paths.quintic(0.3, 40), "decoupled")  # much too fast for the arm
    plain = solve_path(chain, path, q0)
    assert plain.all_succeeded
    assert plain.time_scale == 1.0
    np.testing.assert_array_equal(plain.times, path.times)
    speed = np.abs(plain.joint_velocity) / chain.velocity_limits
    assert speed.max() > 1.0  # the given timing breaks the limits ...
    retimed = solve_path(chain, path, q0, retime=True)
    np.testing.assert_array_equal(retimed.q, plain.q)  # ... retiming changes only the times
    assert retimed.time_scale == pytest.approx(speed.max(), rel=1e-9)
    np.testing.assert_allclose(retimed.times, path.times * retimed.time_scale)
    assert np.all(np.abs(retimed.joint_velocity) <= chain.velocity_limits)
    # the velocity is the finite difference of the joint path over the retimed clock
    np.testing.assert_allclose(
        retimed.joint_velocity, np.diff(retimed.q, axis=0) / np.diff(retimed.times)[:, None]
    )
    # a slow path is left as it is
    slow = solve_path(chain, path.poses, q0, times=path.times * 100, retime=True)
    assert slow.time_scale == 1.0
    with pytest.raises(rk.InputError, match="retime=True needs"):
        solve_path(chain, path.poses, q0, retime=True)
    with pytest.raises(rk.InputError, match="increasing"):
        solve_path(chain, path.poses, q0, times=np.zeros(len(path)))
    with pytest.raises(rk.ShapeError, match="times"):
        solve_path(chain, path.poses, q0, times=np.arange(3.0))


@given(st.integers(0, 1000), st.floats(0.05, 5.0))
def test_retimed_paths_never_exceed_the_limits(seed: int, duration: float) -> None:
    chain = rk.Chain.from_screws(
        robots.load("puma560").screws_space,
        robots.load("puma560").home,
        velocity_limits=np.random.default_rng(seed).uniform(0.1, 3.0, 6),
    )
    rng = np.random.default_rng(seed)
    q0 = rng.uniform(-1.0, 1.0, 6)
    start = chain.fk(q0)
    end = start.copy()
    end[:3, 3] += rng.uniform(-0.05, 0.05, 3)
    path = paths.line(start, end, paths.trapezoidal(duration, 12))
    result = solve_path(chain, path, q0, retime=True)
    assert result.time_scale >= 1.0
    assert np.all(np.abs(result.joint_velocity) <= chain.velocity_limits)
