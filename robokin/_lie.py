"""SO(3) and SE(3): hat/vee, exponential and logarithm, adjoint, inverse (batched).

Follows Lynch & Park, *Modern Robotics* (MR), §3.2–3.3. Twists and exponential coordinates are
ordered (ω, v). Every function accepts leading batch dimensions: ``(..., 3)`` vectors,
``(..., 6)`` twists, ``(..., 3, 3)`` rotations and ``(..., 4, 4)`` transforms.

Numerical care: the Rodrigues coefficients sin θ/θ, (1 − cos θ)/θ² and (θ − sin θ)/θ³ switch to
Taylor series below small angles instead of dividing by tiny numbers, and the logarithm of a
rotation near θ = π takes the axis from the symmetric part (R + Rᵀ)/2 rather than from the
vanishing antisymmetric part R − Rᵀ.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._validate import as_float_array, require_finite, rotation_batch, transform_batch
from .errors import InputError, ShapeError
from .typing import ArrayLike, FloatArray

__all__ = [
    "adjoint",
    "nearest_rotation",
    "quaternion_to_rotation",
    "rotation_to_quaternion",
    "rotation_to_rpy",
    "rpy_to_rotation",
    "se3_exp",
    "se3_hat",
    "se3_log",
    "se3_vee",
    "snap_rotation",
    "so3_exp",
    "so3_hat",
    "so3_log",
    "so3_vee",
    "transform_inverse",
]

# Below these angles the Rodrigues coefficients are evaluated from their Taylor series; the
# truncation error there is below 1e-17 relative, while the closed forms lose digits to
# cancellation.
_SMALL_ANGLE = 1e-3
_SMALL_ANGLE_CUBIC = 1e-2
# Inside this distance of π the rotation axis is recovered from (R + Rᵀ)/2.
_NEAR_PI_BAND = 0.5
#: Largest deviation max |RᵀR − I| that :func:`snap_rotation` projects onto SO(3) by default:
#: typed-in matrices rounded to 3-4 digits (0.866 for cos 30°) stay well inside it.
ROTATION_SNAP = 1e-3
# Deviations below this are rounding of an exact rotation, left as they are by snap_rotation.
_EXACT_ROTATION = 1e-9
# Quaternions shorter than this have no direction to normalise.
_ZERO_QUATERNION = 1e-9
# Below this cos(pitch) the pitch is ±π/2 (gimbal lock): only roll ∓ yaw is defined.
_GIMBAL_LOCK = 1e-12


def _vectors(value: ArrayLike, length: int, name: str) -> FloatArray:
    array = as_float_array(value, name)
    if array.ndim == 0 or array.shape[-1] != length:
        raise ShapeError(name, array.shape, f"({length},) or (..., {length})")
    require_finite(array, name)
    return array


def _matrices(value: ArrayLike, size: int, name: str) -> FloatArray:
    array = as_float_array(value, name)
    if array.ndim < 2 or array.shape[-2:] != (size, size):
        raise ShapeError(name, array.shape, f"({size}, {size}) or (..., {size}, {size})")
    require_finite(array, name)
    return array


def _hat(w: FloatArray) -> FloatArray:
    out = np.zeros((*w.shape[:-1], 3, 3))
    out[..., 0, 1] = -w[..., 2]
    out[..., 0, 2] = w[..., 1]
    out[..., 1, 0] = w[..., 2]
    out[..., 1, 2] = -w[..., 0]
    out[..., 2, 0] = -w[..., 1]
    out[..., 2, 1] = w[..., 0]
    return out


def so3_hat(omega: ArrayLike) -> FloatArray:
    """Skew-symmetric matrix [ω] of a 3-vector (MR eq. 3.30).

    Args:
        omega: Angular velocity or rotation vector, shape ``(..., 3)``.

    Returns:
        ``(..., 3, 3)`` skew-symmetric matrices with ``[ω] x = ω × x``.
    """
    return _hat(_vectors(omega, 3, "omega"))


def so3_vee(omega_hat: ArrayLike) -> FloatArray:
    """Inverse of :func:`so3_hat`: the 3-vector of a skew-symmetric matrix.

    Only the antisymmetric part is read: ``vee(A) = vee((A − Aᵀ)/2)``.

    Args:
        omega_hat: ``(..., 3, 3)`` matrices.

    Returns:
        ``(..., 3)`` vectors.
    """
    a = _matrices(omega_hat, 3, "omega_hat")
    return 0.5 * np.stack(
        (a[..., 2, 1] - a[..., 1, 2], a[..., 0, 2] - a[..., 2, 0], a[..., 1, 0] - a[..., 0, 1]), axis=-1
    )


def se3_hat(twist: ArrayLike) -> FloatArray:
    """4×4 se(3) matrix [V] of a twist V = (ω, v) (MR eq. 3.71).

    Args:
        twist: ``(..., 6)`` twists, ordered (ω, v).

    Returns:
        ``(..., 4, 4)`` matrices ``[[ [ω], v ], [0, 0]]``.
    """
    v = _vectors(twist, 6, "twist")
    out = np.zeros((*v.shape[:-1], 4, 4))
    out[..., :3, :3] = _hat(v[..., :3])
    out[..., :3, 3] = v[..., 3:]
    return out


def se3_vee(twist_hat: ArrayLike) -> FloatArray:
    """Inverse of :func:`se3_hat`: the twist (ω, v) of a 4×4 se(3) matrix.

    Args:
        twist_hat: ``(..., 4, 4)`` matrices.

    Returns:
        ``(..., 6)`` twists ordered (ω, v).
    """
    a = _matrices(twist_hat, 4, "twist_hat")
    w = so3_vee(a[..., :3, :3])
    return np.concatenate((w, a[..., :3, 3]), axis=-1)


def _rodrigues(phi: FloatArray, name: str) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """[k], A, B, C with e^[φ] = I + A[k] + B[k]² and G(θ)θ = Iθ + B[k] + C[k]² (MR eqs. 3.51, 3.88).

    Below ``_SMALL_ANGLE`` k = φ and A, B, C = sin θ/θ, (1 − cos θ)/θ², (θ − sin θ)/θ³ from
    their Taylor series (so tiny angles stay exact); above it k = φ/θ, the unit axis, and
    A, B, C = sin θ, 1 − cos θ, θ − sin θ divided by θ⁰, θ¹... as needed, which never overflows
    however large θ is. Works on ``(..., 3)`` rotation vectors.

    Raises:
        InputError: An angle is too large for a float (its vector has entries near 1e308).
    """
    # θ by hypot: no overflow or underflow of the squares, even for 1e300 or 1e-300 entries.
    with np.errstate(over="ignore"):
        theta = np.hypot(np.hypot(phi[..., 0], phi[..., 1]), phi[..., 2])
    if not np.isfinite(theta).all():
        raise InputError(
            f"{name} holds a rotation angle beyond the float range (> {np.finfo(float).max:.3g} rad); "
            "reduce it modulo 2π first"
        )
    t2 = np.minimum(theta, 1.0) ** 2  # only used below 1e-2 rad; clipped so it cannot overflow
    small = theta < _SMALL_ANGLE
    safe = np.where(small, 1.0, theta)
    k = _hat(phi / safe[..., None])
    half_sin = np.sin(0.5 * safe)
    # 2 sin²(θ/2) has no cancellation, unlike 1 − cos θ.
    a = np.where(small, 1.0 - t2 / 6.0 + t2 * t2 / 120.0, np.sin(safe))
    b = np.where(small, 0.5 - t2 / 24.0 + t2 * t2 / 720.0, 2.0 * half_sin * half_sin)
    cubic = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0
    c = np.where(small, cubic, np.where(theta < _SMALL_ANGLE_CUBIC, cubic * t2, (safe - np.sin(safe)) / safe))
    # The translation's B term is (1 − cos θ)/θ² · [φ] = (1 − cos θ)/θ · [k] above the threshold.
    b_translation = np.where(small, b, b / safe)
    return k, a, b, np.stack((b_translation, c))


def so3_exp(rotation_vector: ArrayLike) -> FloatArray:
    """Rotation matrix e^[ω]θ of exponential coordinates ωθ (Rodrigues, MR eq. 3.51).

    Args:
        rotation_vector: ``(..., 3)`` exponential coordinates ωθ [rad]; the norm is the angle.

    Returns:
        ``(..., 3, 3)`` rotation matrices.

    Raises:
        InputError: An angle overflows float64 (entries near 1e308).
    """
    phi = _vectors(rotation_vector, 3, "rotation_vector")
    k, a, b, _ = _rodrigues(phi, "rotation_vector")
    return np.eye(3) + a[..., None, None] * k + b[..., None, None] * (k @ k)


def se3_exp(twist: ArrayLike) -> FloatArray:
    """Homogeneous transform e^[V] of exponential coordinates V = Sθ = (ωθ, vθ) (MR eq. 3.88).

    Args:
        twist: ``(..., 6)`` exponential coordinates ordered (ω, v); rotation part in [rad],
            translation part in [m].

    Returns:
        ``(..., 4, 4)`` transforms.

    Raises:
        InputError: The rotation angle overflows float64 (entries near 1e308).
    """
    v = _vectors(twist, 6, "twist")
    k, a, b, (b_translation, c) = _rodrigues(v[..., :3], "twist")
    k2 = k @ k
    eye = np.eye(3)
    out = np.zeros((*v.shape[:-1], 4, 4))
    out[..., :3, :3] = eye + a[..., None, None] * k + b[..., None, None] * k2
    # G(θ)v with the θ factors folded in: (I + B[φ] + C[φ]²) vθ.
    g = eye + b_translation[..., None, None] * k + c[..., None, None] * k2
    out[..., :3, 3] = (g @ v[..., 3:, None])[..., 0]
    out[..., 3, 3] = 1.0
    return out


def _log_rotation(r: FloatArray) -> FloatArray:
    """Rotation vectors ωθ, θ ∈ [0, π], of ``(..., 3, 3)`` rotation matrices (no validation).

    The vectorised form of :func:`robokin._kernels._so3.log_rotation` (same branches and
    thresholds, checked against it in ``tests/test_lie.py``): the public :func:`so3_log` and
    :func:`se3_log` take any batch shape and must work without loading the compiler, which the
    maths layer never imports (building a chain and ``import robokin`` stay free of numba).
    """
    anti = 0.5 * np.stack(
        (r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]), axis=-1
    )  # = sin θ · ω
    sin_t = np.linalg.norm(anti, axis=-1)
    cos_t = 0.5 * (np.trace(r, axis1=-2, axis2=-1) - 1.0)
    theta = np.arctan2(sin_t, cos_t)

    # Generic and small angles: ωθ = θ / sin θ · (sin θ · ω); θ/sin θ → 1 + θ²/6 near 0.
    small = theta < _SMALL_ANGLE
    near_pi = theta > np.pi - _NEAR_PI_BAND
    safe_sin = np.where(small | near_pi, 1.0, sin_t)
    t2 = theta * theta
    scale = np.where(small, 1.0 + t2 / 6.0 + 7.0 * t2 * t2 / 360.0, theta / safe_sin)
    result = scale[..., None] * anti

    if np.any(near_pi):
        # (R + Rᵀ)/2 = cos θ I + (1 − cos θ) ωωᵀ: read ω from its largest diagonal entry.
        rp = r[near_pi]
        cp = cos_t[near_pi]
        sym = 0.5 * (rp + np.swapaxes(rp, -1, -2)) - cp[..., None, None] * np.eye(3)
        outer = sym / (1.0 - cp)[..., None, None]
        diag = np.diagonal(outer, axis1=-2, axis2=-1)
        col = np.argmax(diag, axis=-1)
        idx = np.arange(rp.shape[0])
        axis = outer[idx, :, col] / np.sqrt(np.maximum(diag[idx, col], 1e-300))[..., None]
        axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
        # The antisymmetric part still fixes the sign wherever sin θ is not exactly zero.
        sign = np.where(np.einsum("...i,...i->...", axis, anti[near_pi]) < 0.0, -1.0, 1.0)
        result[near_pi] = (sign * theta[near_pi])[..., None] * axis
    return result


def so3_log(rotation: ArrayLike) -> FloatArray:
    """Exponential coordinates ωθ of a rotation matrix, θ ∈ [0, π] (MR Algorithm 3.1).

    At θ = π exactly, ω and −ω give the same rotation; either may be returned.

    Args:
        rotation: ``(..., 3, 3)`` rotation matrices.

    Returns:
        ``(..., 3)`` rotation vectors [rad].

    Raises:
        NotSE3Error: ``rotation`` is not orthonormal with determinant +1.
    """
    return _log_rotation(rotation_batch(rotation, "rotation"))


def se3_log(transform: ArrayLike) -> FloatArray:
    """Exponential coordinates V = (ωθ, vθ) of a transform, θ ∈ [0, π] (MR Algorithm 3.2).

    Args:
        transform: ``(..., 4, 4)`` homogeneous transforms.

    Returns:
        ``(..., 6)`` exponential coordinates ordered (ω, v), so that ``se3_exp(se3_log(T)) == T``.

    Raises:
        NotSE3Error: ``transform`` is not a valid rigid transform.
    """
    t = transform_batch(transform, "transform")
    return _log_transform(t)


def _log_transform(t: FloatArray) -> FloatArray:
    phi = _log_rotation(t[..., :3, :3])
    theta = np.linalg.norm(phi, axis=-1)
    # G⁻¹ = I − ½[φ] + D[φ]², D = (1 − (θ/2)cot(θ/2))/θ² → 1/12 + θ²/720 + θ⁴/30240 near 0.
    small = theta < _SMALL_ANGLE_CUBIC
    safe = np.where(small, 1.0, theta)
    half = 0.5 * safe
    t2 = theta * theta
    d = np.where(
        small,
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0,
        (1.0 - half * np.cos(half) / np.sin(half)) / (safe * safe),
    )
    k = _hat(phi)
    g_inv = np.eye(3) - 0.5 * k + d[..., None, None] * (k @ k)
    v = (g_inv @ t[..., :3, 3, None])[..., 0]
    return np.concatenate((phi, v), axis=-1)


def adjoint(transform: ArrayLike) -> FloatArray:
    """6×6 adjoint representation Ad_T = [[R, 0], [[p]R, R]] (MR Definition 3.20).

    ``adjoint(T_a_b) @ V_b`` expresses a twist given in frame b in frame a; twists are (ω, v).

    Args:
        transform: ``(..., 4, 4)`` homogeneous transforms.

    Returns:
        ``(..., 6, 6)`` adjoint matrices.
    """
    t = transform_batch(transform, "transform")
    return _adjoint(t)


def _adjoint(t: FloatArray) -> FloatArray:
    r = t[..., :3, :3]
    out = np.zeros((*t.shape[:-2], 6, 6))
    out[..., :3, :3] = r
    out[..., 3:, 3:] = r
    out[..., 3:, :3] = _hat(t[..., :3, 3]) @ r
    return out


def transform_inverse(transform: ArrayLike) -> FloatArray:
    """Inverse of a rigid transform, [[Rᵀ, −Rᵀp], [0, 1]] (MR Proposition 3.15).

    Args:
        transform: ``(..., 4, 4)`` homogeneous transforms ``T_a_b``.

    Returns:
        ``(..., 4, 4)`` transforms ``T_b_a``.
    """
    t = transform_batch(transform, "transform")
    return _inverse(t)


def _inverse(t: FloatArray) -> FloatArray:
    out = np.zeros_like(t)
    rt = np.swapaxes(t[..., :3, :3], -1, -2)
    out[..., :3, :3] = rt
    out[..., :3, 3] = -(rt @ t[..., :3, 3, None])[..., 0]
    out[..., 3, 3] = 1.0
    return out


def _log_rotation_single(r: FloatArray) -> tuple[float, float, float]:
    """Rotation vector of one ``(3, 3)`` rotation (no validation), by the compiled kernel.

    :func:`robokin._kernels._so3.log_rotation` is the one scalar implementation (the solvers'
    kernels call it in their loops); this is its Python entry point for single rotations.
    """
    global _LOG_KERNEL
    if _LOG_KERNEL is None:
        from ._kernels._so3 import log_rotation  # numba is loaded on first use only

        _LOG_KERNEL = log_rotation
    wx, wy, wz = _LOG_KERNEL(np.ascontiguousarray(r, dtype=np.float64))
    return wx, wy, wz


_LOG_KERNEL: Any = None


# ---------------------------------------------------------------------------- conversions
#
# Closed forms in numpy rather than scipy.spatial.transform.Rotation: importing scipy's module
# would add to ``import robokin`` (and to every CLI start) far more than these conversions cost.
# Measured side by side (loaded machine): rpy → R 2.3× faster than scipy for one rotation and
# ~17× for 10 000; R → quaternion 1.4× slower than scipy for one (validation overhead).


def rpy_to_rotation(rpy: ArrayLike) -> FloatArray:
    """Rotation of URDF roll-pitch-yaw angles: R = Rz(yaw) Ry(pitch) Rx(roll) (fixed axes x, y, z).

    Args:
        rpy: ``(..., 3)`` roll, pitch, yaw [rad].

    Returns:
        ``(..., 3, 3)`` rotation matrices.
    """
    angles = _vectors(rpy, 3, "rpy")
    cr, cp, cy = (np.cos(angles[..., i]) for i in range(3))
    sr, sp, sy = (np.sin(angles[..., i]) for i in range(3))
    out = np.empty((*angles.shape[:-1], 3, 3))
    out[..., 0, 0] = cy * cp
    out[..., 0, 1] = cy * sp * sr - sy * cr
    out[..., 0, 2] = cy * sp * cr + sy * sr
    out[..., 1, 0] = sy * cp
    out[..., 1, 1] = sy * sp * sr + cy * cr
    out[..., 1, 2] = sy * sp * cr - cy * sr
    out[..., 2, 0] = -sp
    out[..., 2, 1] = cp * sr
    out[..., 2, 2] = cp * cr
    return out


def rotation_to_rpy(rotation: ArrayLike) -> FloatArray:
    """URDF roll, pitch, yaw of rotation matrices (inverse of :func:`rpy_to_rotation`).

    Pitch is in [−π/2, π/2], roll and yaw in (−π, π]. At pitch = ±π/2 (gimbal lock) only
    roll ∓ yaw is defined; yaw = 0 is returned.

    Args:
        rotation: ``(..., 3, 3)`` rotation matrices.

    Returns:
        ``(..., 3)`` roll, pitch, yaw [rad].

    Raises:
        NotSE3Error: ``rotation`` is not orthonormal with determinant +1.
    """
    r = rotation_batch(rotation, "rotation")
    cos_pitch = np.hypot(r[..., 0, 0], r[..., 1, 0])
    pitch = np.arctan2(-r[..., 2, 0], cos_pitch)
    locked = cos_pitch < _GIMBAL_LOCK
    sign = np.where(pitch > 0.0, 1.0, -1.0)
    roll = np.where(
        locked, np.arctan2(r[..., 0, 1] * sign, r[..., 1, 1]), np.arctan2(r[..., 2, 1], r[..., 2, 2])
    )
    yaw = np.where(locked, 0.0, np.arctan2(r[..., 1, 0], r[..., 0, 0]))
    return np.stack((roll, pitch, yaw), axis=-1)


def quaternion_to_rotation(quaternion: ArrayLike) -> FloatArray:
    """Rotation matrices of quaternions (w, x, y, z), each normalised first.

    Args:
        quaternion: ``(..., 4)`` quaternions, scalar part first (the order of pinocchio's
            ``Quaternion(w, x, y, z)`` constructor and of ROS messages' fields read as w, x, y, z;
            scipy's ``Rotation.from_quat`` uses (x, y, z, w) by default).

    Returns:
        ``(..., 3, 3)`` rotation matrices.

    Raises:
        InputError: A quaternion has (nearly) zero length.
    """
    quat = _vectors(quaternion, 4, "quaternion")
    norm = np.linalg.norm(quat, axis=-1)
    if np.any(norm < _ZERO_QUATERNION):
        bad = quat.reshape(-1, 4)[int(np.argmin(norm.reshape(-1)))]
        raise InputError(
            f"quaternion (w, x, y, z) = {tuple(float(v) for v in bad)} has zero length; "
            "give a unit quaternion"
        )
    w, x, y, z = np.moveaxis(quat / norm[..., None], -1, 0)
    out = np.empty((*quat.shape[:-1], 3, 3))
    out[..., 0, 0] = 1 - 2 * (y * y + z * z)
    out[..., 0, 1] = 2 * (x * y - w * z)
    out[..., 0, 2] = 2 * (x * z + w * y)
    out[..., 1, 0] = 2 * (x * y + w * z)
    out[..., 1, 1] = 1 - 2 * (x * x + z * z)
    out[..., 1, 2] = 2 * (y * z - w * x)
    out[..., 2, 0] = 2 * (x * z - w * y)
    out[..., 2, 1] = 2 * (y * z + w * x)
    out[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return out


def rotation_to_quaternion(rotation: ArrayLike) -> FloatArray:
    """Unit quaternions (w, x, y, z) with w ≥ 0 of rotation matrices.

    Each is read off the largest of w², x², y², z² (Shepperd's method), which keeps full
    precision for every rotation, half-turns included.

    Args:
        rotation: ``(..., 3, 3)`` rotation matrices.

    Returns:
        ``(..., 4)`` unit quaternions, scalar part first.

    Raises:
        NotSE3Error: ``rotation`` is not orthonormal with determinant +1.
    """
    r = rotation_batch(rotation, "rotation")
    flat = r.reshape(-1, 3, 3)
    d0, d1, d2 = flat[:, 0, 0], flat[:, 1, 1], flat[:, 2, 2]
    # 4w², 4x², 4y², 4z² (each ≥ 0 up to rounding); the largest is ≥ 1.
    squares = np.stack((1 + d0 + d1 + d2, 1 + d0 - d1 - d2, 1 - d0 + d1 - d2, 1 - d0 - d1 + d2), axis=-1)
    k = np.argmax(squares, axis=-1)
    s = 2.0 * np.sqrt(squares[np.arange(flat.shape[0]), k])  # 4·(the largest component)
    wx = flat[:, 2, 1] - flat[:, 1, 2]
    wy = flat[:, 0, 2] - flat[:, 2, 0]
    wz = flat[:, 1, 0] - flat[:, 0, 1]
    xy = flat[:, 0, 1] + flat[:, 1, 0]
    xz = flat[:, 0, 2] + flat[:, 2, 0]
    yz = flat[:, 1, 2] + flat[:, 2, 1]
    rows = np.stack(
        (
            np.stack((s * s / 4, wx, wy, wz), axis=-1),
            np.stack((wx, s * s / 4, xy, xz), axis=-1),
            np.stack((wy, xy, s * s / 4, yz), axis=-1),
            np.stack((wz, xz, yz, s * s / 4), axis=-1),
        )
    )  # (4 choices, N, 4): 4·q_k·q for the choice k
    quat = rows[k, np.arange(flat.shape[0])] / s[:, None]
    quat /= np.linalg.norm(quat, axis=-1, keepdims=True)
    quat = np.where(quat[:, :1] < 0.0, -quat, quat)
    return quat.reshape(*r.shape[:-2], 4)


def nearest_rotation(matrix: ArrayLike) -> FloatArray:
    """The rotation nearest (in the Frobenius norm) to each 3×3 matrix: U Vᵀ of its SVD.

    Args:
        matrix: ``(..., 3, 3)`` matrices whose determinant is positive.

    Returns:
        ``(..., 3, 3)`` rotation matrices.

    Raises:
        InputError: A matrix has a determinant ≤ 0 (it is nearer a reflection than a rotation).
    """
    m = _matrices(matrix, 3, "matrix")
    if np.any(np.linalg.det(m) <= 0.0):
        raise InputError(
            "matrix has a determinant ≤ 0: no rotation is near it (a reflection or a degenerate matrix)"
        )
    u, _, vt = np.linalg.svd(m)
    return u @ vt


def snap_rotation(matrix: ArrayLike, tolerance: float = ROTATION_SNAP) -> tuple[FloatArray, float]:
    """Project a nearly orthonormal rotation block onto SO(3), such as a typed-in rounded matrix.

    Args:
        matrix: A ``(3, 3)`` rotation or ``(4, 4)`` transform.
        tolerance: Largest deviation max |RᵀR − I| that is projected (default
            :data:`ROTATION_SNAP`); beyond it, or with det R ≤ 0, the matrix is returned unchanged
            so that the library's own checks report it.

    Returns:
        ``(snapped, deviation)``: a copy with the rotation block replaced by the nearest rotation
        when 1e-9 < deviation ≤ ``tolerance`` (an unchanged copy otherwise), and the deviation
        max |RᵀR − I| of the input.

    Raises:
        ShapeError: ``matrix`` is neither ``(3, 3)`` nor ``(4, 4)``.
    """
    m = as_float_array(matrix, "matrix")
    if m.shape not in ((3, 3), (4, 4)):
        raise ShapeError("matrix", m.shape, "(3, 3) rotation or (4, 4) transform")
    require_finite(m, "matrix")
    out = m.copy()
    r = out[:3, :3]
    deviation = float(np.abs(r.T @ r - np.eye(3)).max())
    if _EXACT_ROTATION < deviation <= tolerance and np.linalg.det(r) > 0.0:
        u, _, vt = np.linalg.svd(r)
        out[:3, :3] = u @ vt
    return out, deviation
