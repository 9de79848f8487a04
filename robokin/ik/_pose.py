"""Pose and rotation errors of the IK layer: one family, batched and scalar.

* :func:`pose_errors` — tip position error [m] and orientation error angle [rad] of
  ``(..., 4, 4)`` poses against targets (what every result reports);
* :func:`pose_errors_single` — the same for one pose, in Python floats (solvers' hot loops);
* :func:`pose_gap_single` — the parts of one pose error (cos θ, sin θ · ω, position gap);
* :func:`rotation_error_batch` / :func:`rotation_error_single` — rotation vectors log(R_d Rᵀ)
  in base axes, the orientation rows of the numerical solvers' task error.

The angle is always θ = atan2(sin θ, cos θ) from the antisymmetric part and the trace of
R_d Rᵀ: accurate at every angle and free of the division by sin θ that a full logarithm needs.
Twists are ordered (ω, v).
"""

from __future__ import annotations

import math

import numpy as np

from .._lie import _log_rotation_single
from ..typing import FloatArray
from ._tolerances import SMALL_ANGLE, TINY_SIN

__all__ = [
    "pose_errors",
    "pose_errors_single",
    "pose_gap_single",
    "rotation_error_batch",
    "rotation_error_single",
]


def pose_errors(T_base_tip: FloatArray, T_base_target: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Position error [m] and orientation error [rad] between achieved and target poses.

    Args:
        T_base_tip: ``(..., 4, 4)`` achieved poses.
        T_base_target: ``(..., 4, 4)`` target poses.

    Returns:
        ``(position_error, orientation_error)``, each of the batch shape: the distance between the
        tip origins and the angle of the rotation Rᵀ R_target.
    """
    dp = np.linalg.norm(T_base_target[..., :3, 3] - T_base_tip[..., :3, 3], axis=-1)
    r_err = np.swapaxes(T_base_tip[..., :3, :3], -1, -2) @ T_base_target[..., :3, :3]
    anti = np.stack(
        (
            r_err[..., 2, 1] - r_err[..., 1, 2],
            r_err[..., 0, 2] - r_err[..., 2, 0],
            r_err[..., 1, 0] - r_err[..., 0, 1],
        ),
        axis=-1,
    )
    angle = np.arctan2(0.5 * np.linalg.norm(anti, axis=-1), 0.5 * (np.trace(r_err, axis1=-2, axis2=-1) - 1.0))
    return dp, angle


def pose_gap_single(
    tip: FloatArray, target: tuple[float, ...]
) -> tuple[float, float, float, float, float, float, float]:
    """The parts of the error of one tip pose against one target, in Python floats.

    Args:
        tip: ``(4, 4)`` tip pose (R, p).
        target: The target's top three rows, flattened (12 floats): (R_d, p_d).

    Returns:
        ``(cos θ, ax, ay, az, dx, dy, dz)``: cos θ = (tr(R_d Rᵀ) − 1) / 2; a = sin θ · ω, the
        axial vector of the antisymmetric part of R_d Rᵀ (so ‖a‖ = sin θ, but a vanishes at
        θ = π); d = p_d − p [m].
    """
    (a00, a01, a02, px), (a10, a11, a12, py), (a20, a21, a22, pz) = tip[:3].tolist()
    b00, b01, b02, qx, b10, b11, b12, qy, b20, b21, b22, qz = target
    cos_t = 0.5 * (
        a00 * b00 + a01 * b01 + a02 * b02 + a10 * b10 + a11 * b11 + a12 * b12 + a20 * b20 + a21 * b21
        + a22 * b22 - 1.0
    )  # fmt: skip
    ax = (b20 * a10 + b21 * a11 + b22 * a12) - (b10 * a20 + b11 * a21 + b12 * a22)
    ay = (b00 * a20 + b01 * a21 + b02 * a22) - (b20 * a00 + b21 * a01 + b22 * a02)
    az = (b10 * a00 + b11 * a01 + b12 * a02) - (b00 * a10 + b01 * a11 + b02 * a12)
    return cos_t, ax, ay, az, qx - px, qy - py, qz - pz


def pose_errors_single(tip: FloatArray, target: tuple[float, ...]) -> tuple[float, float]:
    """Tip position error [m] and orientation error angle [rad] of one pose, as :func:`pose_errors`."""
    cos_t, ax, ay, az, dx, dy, dz = pose_gap_single(tip, target)
    angle = math.atan2(0.5 * math.sqrt(ax * ax + ay * ay + az * az), cos_t)
    return math.sqrt(dx**2 + dy**2 + dz**2), angle


def rotation_error_single(
    tip: FloatArray, target: tuple[float, ...], cos_t: float, ax: float, ay: float, az: float
) -> tuple[float, float, float]:
    """Rotation vector log(R_d Rᵀ) [rad] of one pose, from the parts of :func:`pose_gap_single`.

    Args:
        tip: ``(4, 4)`` tip pose.
        target: The target's top three rows, flattened (12 floats).
        cos_t: cos θ of R_d Rᵀ.
        ax: x of sin θ · ω.
        ay: y of sin θ · ω.
        az: z of sin θ · ω.

    Returns:
        ``(ωx, ωy, ωz)`` in base axes; its norm is θ.
    """
    sin_t = 0.5 * math.sqrt(ax * ax + ay * ay + az * az)
    theta = math.atan2(sin_t, cos_t)
    if sin_t < TINY_SIN and cos_t < 0.0:
        r_tip = np.array(tip[:3, :3])
        r_target = np.array(target).reshape(3, 4)[:, :3].copy()
        wx, wy, wz = _log_rotation_single(r_target @ r_tip.T)
        return float(wx), float(wy), float(wz)
    # ω θ = (θ / sin θ) · (sin θ · ω); θ / sin θ → 1 + θ²/6 at small angles.
    scale = 0.5 + theta * theta / 12.0 if theta < SMALL_ANGLE else 0.5 * theta / sin_t
    return scale * ax, scale * ay, scale * az


def rotation_error_batch(r: FloatArray, rd: FloatArray) -> FloatArray:
    """Rotation vectors log(R_d Rᵀ), ``(3, N)``, of rotations ``r``, ``rd`` ``(N, 3, 3)``."""
    err = rd @ np.swapaxes(r, 1, 2)
    anti = np.stack((err[:, 2, 1] - err[:, 1, 2], err[:, 0, 2] - err[:, 2, 0], err[:, 1, 0] - err[:, 0, 1]))
    cos_t = 0.5 * (np.trace(err, axis1=1, axis2=2) - 1.0)
    sin_t = 0.5 * np.sqrt((anti * anti).sum(axis=0))  # the antisymmetric part is sin θ · ω
    theta = np.arctan2(sin_t, cos_t)
    small = theta < SMALL_ANGLE
    flat = (sin_t < TINY_SIN) & (cos_t < 0.0)
    # ω θ = (θ / sin θ) · (sin θ · ω); θ / sin θ → 1 + θ²/6 at small angles.
    safe = np.where(small | flat, 1.0, sin_t)
    out = anti * np.where(small, 0.5 + theta * theta / 12.0, 0.5 * theta / safe)
    if flat.any():
        # At θ ≈ π the antisymmetric part vanishes; read the axis from the symmetric part.
        for i in np.flatnonzero(flat).tolist():
            out[:, i] = _log_rotation_single(err[i])
    return out
