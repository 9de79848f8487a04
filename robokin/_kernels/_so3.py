"""Rotation errors of one pose, compiled: the rotation logarithm and the pose gap (MR §3.2.3).

The one scalar implementation of what the numerical solvers measure between a tip pose T = (R, p)
and a target T_d = (R_d, p_d):

* :func:`log_rotation` — the rotation vector ωθ, θ ∈ [0, π], of one rotation matrix (MR
  Algorithm 3.1): the series near θ = 0, the symmetric part near θ = π;
* :func:`pose_gap` — the parts of the pose error: cos θ and 2 sin θ · ω of R_d Rᵀ (its trace and
  the axial vector of its antisymmetric part), and p_d − p;
* :func:`rotation_error` — log(R_d Rᵀ) in base axes from those parts (the solvers' task rows);
* :func:`error_twist` — the error twist log(T⁻¹ T_d) (MR §6.2), in the body frame or in the
  space frame (Ad_T);
* :func:`pose_error` — position error [m] and rotation angle [rad], and
  :func:`pose_errors_batch` — the same over stacks (:func:`robokin.ik.pose_errors`).

The angle is θ = atan2(sin θ, cos θ) of the antisymmetric part and the trace: accurate at every
angle, with no division by a vanishing sin θ. The vectorised numpy :func:`robokin._lie.so3_log`
follows the same branches for arbitrary batch shapes (see its module).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._lie import _NEAR_PI_BAND, _SMALL_ANGLE, _SMALL_ANGLE_CUBIC
from ._jit import jit

Floats = NDArray[np.float64]

__all__ = ["error_twist", "log_rotation", "pose_error", "pose_errors_batch", "pose_gap", "rotation_error"]


@jit
def log_rotation(m: Floats) -> tuple[float, float, float]:
    """Rotation vector ωθ [rad], θ ∈ [0, π], of a ``(3, 3)`` rotation matrix.

    Generic angles: ωθ = θ / sin θ · vee((R − Rᵀ)/2), with the series 1 + θ²/6 + 7θ⁴/360 of
    θ / sin θ below ``_SMALL_ANGLE``. Within ``_NEAR_PI_BAND`` of π, where R − Rᵀ vanishes, the
    axis is read from (R + Rᵀ)/2 = cos θ I + (1 − cos θ) ωωᵀ (its largest diagonal entry's
    column), the sign from the antisymmetric part wherever sin θ is not exactly zero.
    """
    ax = 0.5 * (m[2, 1] - m[1, 2])
    ay = 0.5 * (m[0, 2] - m[2, 0])
    az = 0.5 * (m[1, 0] - m[0, 1])
    sin_t = math.sqrt(ax * ax + ay * ay + az * az)
    cos_t = 0.5 * (m[0, 0] + m[1, 1] + m[2, 2] - 1.0)
    theta = math.atan2(sin_t, cos_t)
    if theta > math.pi - _NEAR_PI_BAND:
        inv = 1.0 / (1.0 - cos_t)
        col = 0
        best = (m[0, 0] - cos_t) * inv
        for i in range(1, 3):
            d = (m[i, i] - cos_t) * inv
            if d > best:
                best = d
                col = i
        root = math.sqrt(max(best, 1e-300))
        w = np.empty(3)
        for i in range(3):
            w[i] = ((m[i, i] - cos_t) * inv if i == col else 0.5 * (m[i, col] + m[col, i]) * inv) / root
        scale = theta / math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2])
        if w[0] * ax + w[1] * ay + w[2] * az < 0.0:
            scale = -scale
        return w[0] * scale, w[1] * scale, w[2] * scale
    if theta < _SMALL_ANGLE:
        t2 = theta * theta
        scale = 1.0 + t2 / 6.0 + 7.0 * t2 * t2 / 360.0
    else:
        scale = theta / sin_t
    return ax * scale, ay * scale, az * scale


@jit
def pose_gap(T: Floats, target: Floats) -> tuple[float, float, float, float, float, float, float]:
    """The parts of the error of pose ``T`` against ``target`` (both ``(4, 4)``).

    Returns:
        ``(cos θ, ax, ay, az, dx, dy, dz)``: cos θ = (tr(R_d Rᵀ) − 1) / 2; a = 2 sin θ · ω, the
        axial vector of R_d Rᵀ − (R_d Rᵀ)ᵀ (so ‖a‖ = 2 sin θ, and a vanishes at θ = π);
        d = p_d − p [m].
    """
    cos_t = 0.5 * (
        T[0, 0] * target[0, 0] + T[0, 1] * target[0, 1] + T[0, 2] * target[0, 2]
        + T[1, 0] * target[1, 0] + T[1, 1] * target[1, 1] + T[1, 2] * target[1, 2]
        + T[2, 0] * target[2, 0] + T[2, 1] * target[2, 1] + T[2, 2] * target[2, 2] - 1.0
    )  # fmt: skip
    ax = (target[2, 0] * T[1, 0] + target[2, 1] * T[1, 1] + target[2, 2] * T[1, 2]) - (
        target[1, 0] * T[2, 0] + target[1, 1] * T[2, 1] + target[1, 2] * T[2, 2]
    )
    ay = (target[0, 0] * T[2, 0] + target[0, 1] * T[2, 1] + target[0, 2] * T[2, 2]) - (
        target[2, 0] * T[0, 0] + target[2, 1] * T[0, 1] + target[2, 2] * T[0, 2]
    )
    az = (target[1, 0] * T[0, 0] + target[1, 1] * T[0, 1] + target[1, 2] * T[0, 2]) - (
        target[0, 0] * T[1, 0] + target[0, 1] * T[1, 1] + target[0, 2] * T[1, 2]
    )
    return cos_t, ax, ay, az, target[0, 3] - T[0, 3], target[1, 3] - T[1, 3], target[2, 3] - T[2, 3]


@jit
def rotation_error(
    T: Floats,
    target: Floats,
    cos_t: float,
    ax: float,
    ay: float,
    az: float,
    small_angle: float,
    tiny_sin: float,
) -> tuple[float, float, float]:
    """Rotation vector log(R_d Rᵀ) [rad] in base axes, from the parts of :func:`pose_gap`.

    ωθ = (θ / sin θ) · (sin θ · ω), with θ / sin θ → 1 + θ²/6 below ``small_angle``; where
    sin θ < ``tiny_sin`` near θ = π the antisymmetric part carries no axis, and the full
    logarithm of R_d Rᵀ (:func:`log_rotation`) is taken instead.
    """
    sin_t = 0.5 * math.sqrt(ax * ax + ay * ay + az * az)
    if sin_t < tiny_sin and cos_t < 0.0:
        m = np.empty((3, 3))
        for r in range(3):
            for c in range(3):
                m[r, c] = target[r, 0] * T[c, 0] + target[r, 1] * T[c, 1] + target[r, 2] * T[c, 2]
        return log_rotation(m)
    theta = math.atan2(sin_t, cos_t)
    scale = 0.5 + theta * theta / 12.0 if theta < small_angle else 0.5 * theta / sin_t
    return scale * ax, scale * ay, scale * az


@jit
def pose_error(T: Floats, target: Floats) -> tuple[float, float]:
    """Position error ‖p_d − p‖ [m] and rotation angle θ of R_d Rᵀ [rad] of one pose."""
    cos_t, ax, ay, az, dx, dy, dz = pose_gap(T, target)
    angle = math.atan2(0.5 * math.sqrt(ax * ax + ay * ay + az * az), cos_t)
    return math.sqrt(dx * dx + dy * dy + dz * dz), angle


@jit
def pose_errors_batch(T: Floats, targets: Floats, position: Floats, angle: Floats) -> None:
    """:func:`pose_error` of each ``(N, 4, 4)`` pose against its target into ``(N,)`` outputs."""
    for i in range(T.shape[0]):
        position[i], angle[i] = pose_error(T[i], targets[i])


@jit
def error_twist(T: Floats, target: Floats, body: bool, out: Floats) -> None:
    """Vb = log(T⁻¹ T_d) into ``out`` (6,), or Vs = Ad_T Vb when not ``body``; rows (ω, v)."""
    # E = T⁻¹ T_d = [Rᵀ R_d, Rᵀ (p_d − p)].
    e = np.empty((3, 3))
    d = np.empty(3)
    for r in range(3):
        for c in range(3):
            e[r, c] = T[0, r] * target[0, c] + T[1, r] * target[1, c] + T[2, r] * target[2, c]
        d[r] = (
            T[0, r] * (target[0, 3] - T[0, 3])
            + T[1, r] * (target[1, 3] - T[1, 3])
            + T[2, r] * (target[2, 3] - T[2, 3])
        )
    wx, wy, wz = log_rotation(e)
    theta = math.sqrt(wx * wx + wy * wy + wz * wz)
    # G⁻¹ = I − ½[φ] + D[φ]², D = (1 − (θ/2)cot(θ/2))/θ² → 1/12 + θ²/720 + θ⁴/30240 near 0.
    if theta < _SMALL_ANGLE_CUBIC:
        t2 = theta * theta
        k = 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
    else:
        half = 0.5 * theta
        k = (1.0 - half * math.cos(half) / math.sin(half)) / (theta * theta)
    # [φ] d = φ × d and [φ]² d = φ × (φ × d).
    cx = wy * d[2] - wz * d[1]
    cy = wz * d[0] - wx * d[2]
    cz = wx * d[1] - wy * d[0]
    ccx = wy * cz - wz * cy
    ccy = wz * cx - wx * cz
    ccz = wx * cy - wy * cx
    vx = d[0] - 0.5 * cx + k * ccx
    vy = d[1] - 0.5 * cy + k * ccy
    vz = d[2] - 0.5 * cz + k * ccz
    if body:
        out[0], out[1], out[2], out[3], out[4], out[5] = wx, wy, wz, vx, vy, vz
        return
    # Ad_T (ω, v) = (R ω, p × (R ω) + R v).
    px, py, pz = T[0, 3], T[1, 3], T[2, 3]
    rw = np.empty(3)
    rv = np.empty(3)
    for r in range(3):
        rw[r] = T[r, 0] * wx + T[r, 1] * wy + T[r, 2] * wz
        rv[r] = T[r, 0] * vx + T[r, 1] * vy + T[r, 2] * vz
    out[0], out[1], out[2] = rw[0], rw[1], rw[2]
    out[3] = py * rw[2] - pz * rw[1] + rv[0]
    out[4] = pz * rw[0] - px * rw[2] + rv[1]
    out[5] = px * rw[1] - py * rw[0] + rv[2]
