"""SO(3)/SE(3) maths against MR's worked numbers, scipy's expm/logm, and round-trip properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

import robokin as rk
from tests.strategies import ad, hat6, random_transform

finite = st.floats(-10, 10, allow_nan=False, allow_infinity=False)
unit_axes = st.tuples(finite, finite, finite).map(np.array).filter(lambda v: np.linalg.norm(v) > 1e-3)


def axis(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


# ---------------------------------------------------------------- worked numbers (MR ch. 3)


def test_so3_log_reference_value() -> None:
    r = np.array([[0, 0, 1], [1, 0, 0], [0, 1, 0]], float)
    np.testing.assert_allclose(rk.so3_log(r), [1.20919958] * 3, atol=1e-8)


def test_se3_log_reference_value() -> None:
    t = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 3], [0, 0, 0, 1]], float)
    np.testing.assert_allclose(rk.se3_log(t), [np.pi / 2, 0, 0, 0, 2.35619449, 2.35619449], atol=1e-8)


def test_hat_vee() -> None:
    w = np.array([1.0, 2.0, 3.0])
    np.testing.assert_array_equal(rk.so3_hat(w), [[0, -3, 2], [3, 0, -1], [-2, 1, 0]])
    np.testing.assert_array_equal(rk.so3_vee(rk.so3_hat(w)), w)
    x = np.array([0.3, -0.1, 2.0])
    np.testing.assert_allclose(rk.so3_hat(w) @ x, np.cross(w, x))
    twist = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    np.testing.assert_array_equal(rk.se3_hat(twist), hat6(twist))
    np.testing.assert_array_equal(rk.se3_vee(rk.se3_hat(twist)), twist)


# ---------------------------------------------------------------- against scipy


@given(st.integers(0, 2**31), st.floats(0, 3.2))
def test_exp_matches_scipy_expm(seed: int, angle: float) -> None:
    rng = np.random.default_rng(seed)
    w = axis(rng.normal(size=3)) * angle
    v = rng.normal(size=3)
    np.testing.assert_allclose(rk.so3_exp(w), expm(rk.so3_hat(w)), atol=1e-13)
    twist = np.concatenate((w, v))
    np.testing.assert_allclose(rk.se3_exp(twist), expm(hat6(twist)), atol=1e-12)


@given(st.integers(0, 2**31))
def test_so3_log_matches_scipy_rotvec(seed: int) -> None:
    r = Rotation.random(rng=np.random.default_rng(seed))
    np.testing.assert_allclose(rk.so3_log(r.as_matrix()), r.as_rotvec(), atol=1e-12)


# ---------------------------------------------------------------- round trips, incl. near 0 and π

small = st.floats(0, 1e-8) | st.floats(1e-8, 1e-3) | st.floats(0.0, np.pi)
near_pi = st.floats(0, 1e-8).map(lambda e: np.pi - e)


@given(unit_axes, small | near_pi)
def test_so3_log_exp_round_trip(direction: np.ndarray, angle: float) -> None:
    phi = axis(direction) * angle
    r = rk.so3_exp(phi)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-14)
    back = rk.so3_log(r)
    if angle > np.pi - 1e-6:
        # ω and −ω are the same rotation at θ = π: compare the rotations and the angle.
        np.testing.assert_allclose(rk.so3_exp(back), r, atol=1e-13)
        assert abs(np.linalg.norm(back) - angle) < 1e-7
    else:
        np.testing.assert_allclose(back, phi, atol=1e-13, rtol=1e-12)


@given(unit_axes, small | near_pi, st.tuples(finite, finite, finite).map(np.array))
def test_se3_exp_log_round_trip(direction: np.ndarray, angle: float, v: np.ndarray) -> None:
    twist = np.concatenate((axis(direction) * angle, v))
    t = rk.se3_exp(twist)
    np.testing.assert_allclose(rk.se3_exp(rk.se3_log(t)), t, atol=1e-11)
    if angle < np.pi - 1e-6:
        np.testing.assert_allclose(rk.se3_log(t), twist, atol=1e-10)


@given(st.integers(0, 2**31))
def test_log_exp_round_trip_transforms(seed: int) -> None:
    t = random_transform(np.random.default_rng(seed), scale=3.0)
    np.testing.assert_allclose(rk.se3_exp(rk.se3_log(t)), t, atol=1e-12)


def test_small_angle_accuracy() -> None:
    # Relative accuracy at tiny angles, where naive (1 − cos θ)/θ² loses all digits.
    for angle in (1e-12, 1e-9, 1e-6, 1e-4, 2e-3):
        phi = np.array([angle, 0.0, 0.0])
        r = rk.so3_exp(phi)
        assert abs(r[2, 1] - np.sin(angle)) <= 4e-16 * angle
        assert abs(r[1, 1] - np.cos(angle)) <= 2.3e-16
        np.testing.assert_allclose(rk.so3_log(r), phi, rtol=1e-12)
        # Exponential coordinates (ωθ, vθ) = ((0, 0, θ), (0, 1, 0)): p = G(θ)v with v = (0, 1/θ, 0),
        # whose x component is −(1 − cos θ)/θ = −2 sin²(θ/2)/θ (written without cancellation).
        t = rk.se3_exp(np.array([0, 0, angle, 0, 1.0, 0]))
        np.testing.assert_allclose(t[0, 3], -2 * np.sin(angle / 2) ** 2 / angle, rtol=1e-12)
        # and y = sin θ/θ.
        np.testing.assert_allclose(t[1, 3], np.sin(angle) / angle, rtol=1e-15)


def test_rotation_exactly_pi() -> None:
    for w in (np.array([1.0, 0, 0]), axis(np.array([1.0, 1, 0])), axis(np.array([1.0, -2, 3]))):
        r = rk.so3_exp(np.pi * w)
        back = rk.so3_log(r)
        assert abs(np.linalg.norm(back) - np.pi) < 1e-12
        assert abs(abs(back @ w) - np.pi) < 1e-12
        # A rotation within 1e-12 of π, where R − Rᵀ carries almost no information.
        r2 = rk.so3_exp((np.pi - 1e-12) * w)
        np.testing.assert_allclose(rk.so3_log(r2), (np.pi - 1e-12) * w, atol=1e-11)


def test_identity_log_is_zero() -> None:
    np.testing.assert_array_equal(rk.so3_log(np.eye(3)), np.zeros(3))
    np.testing.assert_array_equal(rk.se3_log(np.eye(4)), np.zeros(6))


# ---------------------------------------------------------------- adjoint and inverse


@given(st.integers(0, 2**31))
def test_adjoint_and_inverse(seed: int) -> None:
    rng = np.random.default_rng(seed)
    t = random_transform(rng, 2.0)
    np.testing.assert_allclose(rk.adjoint(t), ad(t), atol=1e-14)
    np.testing.assert_allclose(rk.transform_inverse(t) @ t, np.eye(4), atol=1e-13)
    v = rng.normal(size=6)
    # Ad_T V = vee(T [V] T⁻¹)  (MR Proposition 3.20)
    np.testing.assert_allclose(rk.adjoint(t) @ v, rk.se3_vee(t @ hat6(v) @ np.linalg.inv(t)), atol=1e-12)


# ---------------------------------------------------------------- batching


@pytest.mark.parametrize("batch", [(), (1,), (5,), (2, 3)])
def test_batched_equals_looped(batch: tuple[int, ...]) -> None:
    rng = np.random.default_rng(7)
    twists = rng.normal(size=(*batch, 6)) * 2.0
    t = rk.se3_exp(twists)
    assert t.shape == (*batch, 4, 4)
    flat_t, flat_v = t.reshape(-1, 4, 4), twists.reshape(-1, 6)
    for i in range(flat_v.shape[0]):
        np.testing.assert_allclose(flat_t[i], rk.se3_exp(flat_v[i]), atol=1e-15)
    logs = rk.se3_log(t)
    assert logs.shape == (*batch, 6)
    for i in range(flat_v.shape[0]):
        np.testing.assert_allclose(logs.reshape(-1, 6)[i], rk.se3_log(flat_t[i]), atol=1e-15)
    assert rk.adjoint(t).shape == (*batch, 6, 6)
    assert rk.transform_inverse(t).shape == (*batch, 4, 4)
    assert rk.so3_log(t[..., :3, :3]).shape == (*batch, 3)


def test_mixed_batch_with_near_pi_entries() -> None:
    w = axis(np.array([0.2, -0.5, 1.0]))
    angles = np.array([0.0, 1e-9, 1.0, np.pi - 1e-9, np.pi, 2.0])
    r = rk.so3_exp(angles[:, None] * w)
    back = rk.so3_log(r)
    np.testing.assert_allclose(np.linalg.norm(back, axis=1), angles, atol=1e-12)
    np.testing.assert_allclose(rk.so3_exp(back), r, atol=1e-13)


# ---------------------------------------------------------------- bad input


def test_bad_inputs_raise() -> None:
    with pytest.raises(rk.ShapeError, match=r"shape \(4,\).*\(3,\)"):
        rk.so3_exp(np.zeros(4))
    with pytest.raises(rk.ShapeError, match="expected"):
        rk.se3_exp(np.zeros(5))
    with pytest.raises(rk.NonFiniteError, match="NaN or infinite"):
        rk.se3_exp([np.nan, 0, 0, 0, 0, 0])
    with pytest.raises(rk.NotSE3Error, match="orthonormal"):
        rk.se3_log(np.diag([2.0, 1.0, 1.0, 1.0]))
    with pytest.raises(rk.NotSE3Error, match="bottom row"):
        rk.transform_inverse(np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [1, 0, 0, 1.0]]))
    with pytest.raises(rk.NotSE3Error, match="reflection"):
        rk.so3_log(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(rk.InputError, match="real numbers"):
        rk.so3_hat(["a", "b", "c"])
    with pytest.raises(ValueError, match="NaN"):  # robokin errors are also ValueErrors
        rk.adjoint(np.full((4, 4), np.inf))


def test_inputs_not_mutated() -> None:
    t = random_transform(np.random.default_rng(3))
    t.setflags(write=False)
    twist = rk.se3_log(t)
    twist.setflags(write=False)
    rk.se3_exp(twist)
    rk.adjoint(t)
    rk.transform_inverse(t)


@given(unit_axes, small | near_pi | st.floats(np.pi - 0.6, np.pi - 0.4))
def test_scalar_rotation_log_matches_batched(direction: np.ndarray, angle: float) -> None:
    from robokin._lie import _log_rotation, _log_rotation_single

    r = rk.so3_exp(axis(direction) * angle)
    np.testing.assert_allclose(_log_rotation_single(r), _log_rotation(r), atol=1e-13)


def test_log_of_exact_half_turns_is_warning_free() -> None:
    # sin θ is exactly 0 here: the generic branch must not divide by it (warnings are errors).
    for r in (np.diag([-1.0, -1.0, 1.0]), np.array([[-1.0, 0, 0], [0, 0, 1], [0, 1, 0]])):
        phi = rk.so3_log(r)
        assert abs(np.linalg.norm(phi) - np.pi) < 1e-15
        np.testing.assert_allclose(rk.so3_exp(phi), r, atol=1e-15)
        np.testing.assert_allclose(rk.so3_log(np.stack([r, np.eye(3)]))[0], phi, atol=1e-15)


@given(st.integers(0, 2**31), st.sampled_from(["ok", "scale", "reflect", "bottom", "nan", "shape", "skew"]))
def test_single_transform_check_agrees_with_batched(seed: int, damage: str) -> None:
    from robokin._validate import transform_batch, transform_single

    t = random_transform(np.random.default_rng(seed))
    if damage == "scale":
        t[:3, :3] *= 1.001
    elif damage == "reflect":
        t[:3, 0] *= -1
    elif damage == "bottom":
        t[3, 1] = 0.01
    elif damage == "nan":
        t[1, 3] = np.nan
    elif damage == "shape":
        t = t[:3]
    elif damage == "skew":
        t[0, 1] += 1e-3
    outcomes = []
    for check in (transform_single, transform_batch):
        try:
            check(t, "T")
            outcomes.append("ok")
        except rk.RobokinError as exc:
            outcomes.append(f"{type(exc).__name__}: {exc}")
    assert outcomes[0] == outcomes[1]
    assert (outcomes[0] == "ok") == (damage == "ok")


# ---------------------------------------------------------------- rpy / quaternion conversions


@given(st.integers(0, 2**31))
def test_rpy_and_quaternions_match_scipy(seed: int) -> None:
    from robokin._lie import (
        quaternion_to_rotation,
        rotation_to_quaternion,
        rotation_to_rpy,
        rpy_to_rotation,
    )

    rng = np.random.default_rng(seed)
    rpy = rng.uniform(-np.pi, np.pi, (5, 3))
    rpy[:, 1] /= 2.0  # pitch within (−π/2, π/2): the angles are then unique
    # URDF rpy = extrinsic rotations about x, then y, then z (scipy's lower-case "xyz")
    expected = Rotation.from_euler("xyz", rpy).as_matrix()
    np.testing.assert_allclose(rpy_to_rotation(rpy), expected, atol=1e-14)
    np.testing.assert_allclose(rotation_to_rpy(expected), rpy, atol=1e-10)
    quat = rotation_to_quaternion(expected)
    xyzw = Rotation.from_matrix(expected).as_quat()
    wxyz = np.concatenate((xyzw[:, 3:], xyzw[:, :3]), axis=1)
    wxyz *= np.where(wxyz[:, :1] < 0, -1.0, 1.0)
    np.testing.assert_allclose(quat, wxyz, atol=1e-12)
    assert np.all(quat[:, 0] >= 0.0)
    np.testing.assert_allclose(quaternion_to_rotation(3.0 * quat), expected, atol=1e-14)
    np.testing.assert_allclose(quaternion_to_rotation(-quat), expected, atol=1e-14)


def test_conversions_at_half_turns_and_gimbal_lock() -> None:
    from robokin._lie import quaternion_to_rotation, rotation_to_quaternion, rotation_to_rpy, rpy_to_rotation

    for r in (np.diag([-1.0, -1.0, 1.0]), np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0])):
        np.testing.assert_allclose(quaternion_to_rotation(rotation_to_quaternion(r)), r, atol=1e-15)
    for pitch in (np.pi / 2, -np.pi / 2):
        r = rpy_to_rotation([0.4, pitch, -0.3])
        rpy = rotation_to_rpy(r)
        assert rpy[2] == 0.0
        assert rpy[1] == pytest.approx(pitch)
        np.testing.assert_allclose(rpy_to_rotation(rpy), r, atol=1e-12)
    with pytest.raises(rk.InputError, match="zero length"):
        quaternion_to_rotation([0.0, 0.0, 0.0, 0.0])
    with pytest.raises(rk.NotSE3Error):
        rotation_to_rpy(np.diag([1.0, 1.0, -1.0]))


def test_snap_rotation_projects_only_near_rotations() -> None:
    from robokin._lie import ROTATION_SNAP, nearest_rotation, snap_rotation

    rounded = np.array([[0.866, -0.5, 0.0], [0.5, 0.866, 0.0], [0.0, 0.0, 1.0]])
    T = np.eye(4)
    T[:3, :3] = rounded
    T[:3, 3] = [1.0, 2.0, 3.0]
    before = T.copy()
    snapped, deviation = snap_rotation(T)
    np.testing.assert_array_equal(T, before)  # the input is not modified
    assert 1e-9 < deviation <= ROTATION_SNAP
    r = snapped[:3, :3]
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-15)
    np.testing.assert_allclose(r, nearest_rotation(rounded), atol=1e-15)
    np.testing.assert_allclose(r, Rotation.from_euler("z", np.radians(30)).as_matrix(), atol=1e-4)
    np.testing.assert_array_equal(snapped[:3, 3], T[:3, 3])
    far, big = snap_rotation(2.0 * rounded)
    assert big > ROTATION_SNAP
    np.testing.assert_array_equal(far, 2.0 * rounded)
    with pytest.raises(rk.InputError, match="determinant"):
        nearest_rotation(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(rk.ShapeError):
        snap_rotation(np.eye(5))


def test_rotation_messages_say_what_is_wrong() -> None:
    scaled = np.eye(4)
    scaled[:3, :3] *= 1.0001
    with pytest.raises(rk.NotSE3Error, match=r"lengths 1\.0001, 1\.0001, 1\.0001.*scaled by 1\.0001"):
        rk.se3_log(scaled)
    one = np.eye(3)
    one[0, 0] = 1.00001
    with pytest.raises(rk.NotSE3Error, match=r"lengths 1\.00001, 1, 1"):
        rk.so3_log(one)
    sheared = np.eye(3)
    sheared[0, 1] = 1e-4
    with pytest.raises(rk.NotSE3Error, match=r"not perpendicular.*1\.0e-04"):
        rk.so3_log(sheared)
    with pytest.raises(rk.NotSE3Error, match=r"matrix \(1,\)"):
        rk.so3_log(np.stack([np.eye(3), 0.99 * np.eye(3)]))
    with pytest.raises(rk.NotSE3Error, match="entry of size 1e"):
        rk.so3_log(np.diag([1e200, 1.0, 1.0]))
