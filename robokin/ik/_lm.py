"""Numerical kernels of the damped least-squares (Levenberg–Marquardt) IK solver.

Rotation errors, pose errors in scalar code, damped steps (one system or a stack of them, with a
vectorised Cholesky factorisation for large stacks), the chain's length scale and the seeded
restart generator. Twists are ordered (ω, v).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from scipy.linalg.lapack import dpotrf, dpotrs

from .._chain import Chain
from .._lie import _log_rotation_single
from ..typing import FloatArray

__all__ = [
    "FAR_REFERENCE",
    "PROGRESS",
    "REFINE_STEP",
    "TINY_SIN",
    "damped_step",
    "damped_step_batch",
    "identity",
    "length_scale_of",
    "pose_errors_single",
    "pose_gap_single",
    "restart_generator",
    "rotation_error_batch",
    "solve_spd",
    "solve_spd_batch",
]

#: A relative decrease of E smaller than this counts as no progress.
PROGRESS = 1e-3
#: Null-space refinement stops when the null-space move is below this [rad or m].
REFINE_STEP = 1e-9
#: A rest posture farther than this from the current joint values [rad or m] pulls as if it were
#: this far (the steps are limited far below it anyway); keeps absurd ``q_rest`` from overflowing.
FAR_REFERENCE = 1e6
#: Where sin θ of a rotation error is below this and θ > π/2, its axis is read from the symmetric
#: part of the rotation (the antisymmetric part, used elsewhere, vanishes at θ = π).
TINY_SIN = 1e-9
# Batches of at least this many systems are solved with the vectorised Cholesky factorisation.
_SOA_SOLVE = 384
# Mixed into the ``seed`` of the restart generator.
_RESTART_SALT = 0x6B696E


def rotation_error_batch(r: FloatArray, rd: FloatArray) -> FloatArray:
    """Rotation vectors log(R_d Rᵀ), ``(3, N)``, of rotations ``r``, ``rd`` ``(N, 3, 3)``."""
    err = rd @ np.swapaxes(r, 1, 2)
    anti = np.stack((err[:, 2, 1] - err[:, 1, 2], err[:, 0, 2] - err[:, 2, 0], err[:, 1, 0] - err[:, 0, 1]))
    cos_t = 0.5 * (np.trace(err, axis1=1, axis2=2) - 1.0)
    sin_t = 0.5 * np.sqrt((anti * anti).sum(axis=0))  # the antisymmetric part is sin θ · ω
    theta = np.arctan2(sin_t, cos_t)
    small = theta < 1e-3
    flat = (sin_t < TINY_SIN) & (cos_t < 0.0)
    # ω θ = (θ / sin θ) · (sin θ · ω); θ / sin θ → 1 + θ²/6 at small angles.
    safe = np.where(small | flat, 1.0, sin_t)
    out = anti * np.where(small, 0.5 + theta * theta / 12.0, 0.5 * theta / safe)
    if flat.any():
        # At θ ≈ π the antisymmetric part vanishes; read the axis from the symmetric part.
        for i in np.flatnonzero(flat).tolist():
            out[:, i] = _log_rotation_single(err[i])
    return out


def restart_generator(seed: int) -> np.random.Generator:
    """The restart generator of ``seed``, salted.

    The salt keeps it from replaying the stream of a user's own ``np.random.default_rng(seed)``
    (targets drawn from that stream would otherwise be hit exactly by a restart).
    """
    return np.random.default_rng((_RESTART_SALT, seed))


def length_scale_of(chain: Chain) -> float:
    """A characteristic length of the chain [m]: the length of a path through its joint axes.

    Starting at the base origin, the path goes to the nearest point of each revolute joint's
    axis in turn (prismatic joints do not move it), then to the tip, all at q = 0. Returns 1
    for chains whose path has no length (e.g. only prismatic joints along the base origin).
    """
    point = np.zeros(3)
    total = 0.0
    for screw in chain.screws_space:
        w, v = screw[:3], screw[3:]
        if w.dot(w) < 0.25:
            continue
        on_axis = np.cross(w, v)  # the axis point nearest the base origin
        nearest = on_axis + (point - on_axis).dot(w) * w
        total += float(np.linalg.norm(nearest - point))
        point = nearest
    total += float(np.linalg.norm(chain.home[:3, 3] - point))
    return total if total > 1e-9 else 1.0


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
    """Tip position error [m] and orientation error angle [rad], as :func:`pose_errors`."""
    cos_t, ax, ay, az, dx, dy, dz = pose_gap_single(tip, target)
    angle = math.atan2(0.5 * math.sqrt(ax * ax + ay * ay + az * az), cos_t)
    return math.sqrt(dx**2 + dy**2 + dz**2), angle


def damped_step(j: FloatArray, e: FloatArray, lam: float) -> FloatArray:
    """Levenberg–Marquardt step minimising ‖J Δ − e‖² + λ‖Δ‖², for ``(m, n)`` J, λ > 0."""
    m, n = j.shape
    if n < m:
        return solve_spd(j.T.dot(j) + lam * identity(n), j.T.dot(e))
    return j.T.dot(solve_spd(j.dot(j.T) + lam * identity(m), e))


@functools.cache
def identity(size: int) -> FloatArray:
    eye = np.eye(size)
    eye.setflags(write=False)
    return eye


def solve_spd(a: FloatArray, b: FloatArray) -> FloatArray:
    """Solve the small symmetric positive-definite system a x = b (Cholesky; lstsq as a fallback)."""
    factor, info = dpotrf(a)
    if info == 0:
        x, info = dpotrs(factor, b)
        if info == 0:
            out: FloatArray = x
            return out
    fallback: Any = np.linalg.lstsq(a, b, rcond=None)[0]
    return np.asarray(fallback, dtype=np.float64)


def damped_step_batch(j: FloatArray, e: FloatArray, lam: FloatArray) -> FloatArray:
    """Batched :func:`damped_step`: ``(k, m, n)`` J, ``(k, m)`` e, ``(k,)`` λ → ``(k, n)``."""
    _, m, n = j.shape
    jt = np.swapaxes(j, 1, 2)
    out: Any
    if n < m:
        a = jt @ j + lam[:, None, None] * identity(n)
        out = solve_spd_batch(a, (jt @ e[:, :, None])[:, :, 0])
    else:
        a = j @ jt + lam[:, None, None] * identity(m)
        out = (jt @ solve_spd_batch(a, e)[:, :, None])[:, :, 0]
    return out


def solve_spd_batch(a: FloatArray, b: FloatArray) -> FloatArray:
    """Solve ``(k, m, m)`` symmetric positive-definite systems for ``(k, m)`` right-hand sides.

    Large batches use a Cholesky factorisation written over the batch axis (a few vector
    operations per matrix entry, much cheaper than one LAPACK call per system); small ones, or
    any system whose factorisation fails, go to ``np.linalg.solve``.
    """
    k, m, _ = a.shape
    if k < _SOA_SOLVE:
        out: Any = np.linalg.solve(a, b[:, :, None])[:, :, 0]
        return out
    soa = a.transpose(1, 2, 0)  # (m, m, k): entry (i, j) is a contiguous-enough row of k values
    lower: list[list[Any]] = [[None] * m for _ in range(m)]
    with np.errstate(invalid="ignore", divide="ignore"):
        for c in range(m):
            diagonal = soa[c, c] - sum(lower[c][p] * lower[c][p] for p in range(c))
            root = np.sqrt(diagonal)
            lower[c][c] = root
            for r in range(c + 1, m):
                lower[r][c] = (soa[r, c] - sum(lower[r][p] * lower[c][p] for p in range(c))) / root
        y: list[Any] = []
        for r in range(m):
            y.append((b[:, r] - sum(lower[r][p] * y[p] for p in range(r))) / lower[r][r])
        x: list[Any] = [None] * m
        for r in reversed(range(m)):
            x[r] = (y[r] - sum(lower[p][r] * x[p] for p in range(r + 1, m))) / lower[r][r]
    result = np.stack(x, axis=1)
    bad = ~np.isfinite(result).all(axis=1)
    if bad.any():
        result[bad] = np.linalg.solve(a[bad], b[bad][:, :, None])[:, :, 0]
    return result


# ---------------------------------------------------------------------------- option checks
