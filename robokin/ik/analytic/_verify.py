"""The forward-kinematics check of closed-form answers, on the true chain, for many rows at once.

Two evaluations of T(θ) = G₁ Z(θ₁) K₁ ⋯ Z(θₘ) Kₘ (the factored product of exponentials of
:mod:`robokin._kinematics`): stacked 4×4 products for a few rows (:class:`StackedCheck`), and a
component sweep (each of the 12 pose entries an array) that skips exact zeros of the constant
factors, for many rows.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..._kinematics import PoEModel
from ...typing import FloatArray

__all__ = [
    "StackedCheck",
    "errors_from_squares",
    "fk_components",
    "fk_plan",
    "frobenius_bound",
    "interleave",
    "pose_errors",
    "rotation_angle",
]

# Sums of squares of a row-major 3×4 pose difference: column 0 the position, column 1 the rotation.
_SPLIT = np.zeros((12, 2))
_SPLIT[3::4, 0] = 1.0
_SPLIT[:, 1] = 1.0 - _SPLIT[:, 0]
_SPLIT.setflags(write=False)
# ‖R − R_target‖_F = 2√2 sin(θ/2): the factor from the Frobenius norm to sin(θ/2).
_HALF_CHORD = 0.25 * math.sqrt(2.0)


def interleave(q: FloatArray) -> FloatArray:
    """``(..., 2n)`` (cos θ, sin θ) pairs of ``(..., n)`` joint values (prismatic: (d, sin d), unused)."""
    out = np.empty((*q.shape[:-1], 2 * q.shape[-1]))
    out[..., 0::2], out[..., 1::2] = np.cos(q), np.sin(q)
    return out


class StackedCheck:
    """Tip poses and pose errors of a few configurations by stacked 4×4 products (m ≤ 32 joints).

    The factors Aₖ(θₖ) = Z(θₖ)Kₖ (A₁ with G₁ folded in) are affine in (cos θₖ, sin θₖ, θₖ, 1),
    so one matrix product builds all of them for every row. Their columns are ordered
    A₁, A₃, …, A₂, A₄, …, (Aₘ if m is odd), so that the pairwise products A₁A₂, A₃A₄, … are one
    stacked product of two contiguous blocks; the pairs are then chained on 3×4 tops.
    """

    def __init__(self, model: PoEModel) -> None:
        n = model.dof
        coef = model.coefficients
        half = n // 2
        order = [*range(0, 2 * half, 2), *range(1, 2 * half, 2), *range(2 * half, n)]
        columns = (16 * np.array(order)[:, None] + np.arange(16)).ravel()
        cs = np.empty((2 * n, 16 * n))
        cs[0::2], cs[1::2] = coef[:n], coef[n : 2 * n]
        self._cs = cs[:, columns].copy()
        linear = coef[2 * n : 3 * n][:, columns]
        self._linear = linear.copy() if linear.any() else None
        self._one = coef[3 * n, columns].copy()
        self._n, self._half = n, half

    def tips(self, values: FloatArray, q: FloatArray) -> FloatArray:
        """``(M, 3, 4)`` tops [R | p] of the tip poses.

        Args:
            values: ``(M, 2n)`` (cos θ, sin θ) per joint, interleaved (unused for prismatic joints).
            q: ``(M, n)`` joint values (for prismatic joints and screw pitches).
        """
        a = values @ self._cs
        a += self._one
        if self._linear is not None:
            a += q @ self._linear
        n, half = self._n, self._half
        a = a.reshape(-1, n, 4, 4)
        if not half:
            return a[:, 0, :3]
        pairs = np.matmul(a[:, :half], a[:, half : 2 * half])
        t = pairs[:, 0, :3]
        for j in range(1, half):
            t = t @ pairs[:, j]
        return t @ a[:, -1] if n % 2 else t

    def norms(self, values: FloatArray, q: FloatArray, target: FloatArray) -> FloatArray:
        """``(M, 2)`` ‖p − p_target‖ [m] and ‖R − R_target‖_F of ``(M,)`` rows.

        Args:
            values: As for :meth:`tips`.
            q: As for :meth:`tips`.
            target: ``(3, 4)`` or ``(M, 3, 4)`` tops [R | p] of the target poses.
        """
        # In place on the fresh arrays: fewer temporaries, the same arithmetic.
        d = self.tips(values, q)
        d -= target
        np.square(d, out=d)
        roots: FloatArray = d.reshape(-1, 12) @ _SPLIT
        return np.sqrt(roots, out=roots)

    def errors(self, values: FloatArray, q: FloatArray, target: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Position [m] and orientation [rad] errors of ``(M,)`` rows (arguments as for :meth:`norms`)."""
        roots = self.norms(values, q, target)
        return roots[:, 0], rotation_angle(roots[:, 1])


def rotation_angle(frobenius: Any, *, clamp: bool = True) -> FloatArray:
    """The angle θ [rad] of Rᵀ R_target from ‖R − R_target‖_F = 2√2 sin(θ/2) (exact on [0, π]).

    ``clamp=False`` skips the guard against rounding above θ = π, for norms known to be small.
    """
    half_sine = frobenius * _HALF_CHORD
    angle: FloatArray = 2.0 * np.arcsin(np.minimum(half_sine, 1.0) if clamp else half_sine)
    return angle


def frobenius_bound(angle: float) -> float:
    """‖R − R_target‖_F at the rotation angle ``angle`` [rad], ``inf`` from π on.

    A test of the norm against this bound is the same test of the angle against ``angle``.
    """
    return 2.0 * math.sqrt(2.0) * math.sin(0.5 * angle) if angle < math.pi else math.inf


def fk_plan(model: PoEModel) -> tuple[Any, ...]:
    """Constants of the component sweep T = G₁ Z(θ₁) K₁ ⋯ Z(θₘ) Kₘ (as in :mod:`robokin._kinematics`).

    The non-zero terms of each product X·Kₖ are listed once, so exact zeros (frequent: consecutive
    axes are often parallel or perpendicular) cost nothing.
    """
    first = [[float(model.first_frame[i, j]) for j in range(4)] for i in range(3)]
    steps = []
    for k in range(model.dof):
        kk = model.steps[k]
        steps.append(
            [([(i, float(kk[i, j])) for i in range(3) if kk[i, j] != 0.0], j == 3) for j in range(4)]
        )
    return first, steps, tuple(bool(r) for r in model.revolute), tuple(float(h) for h in model.pitch)


def fk_components(plan: tuple[Any, ...], cos: Any, sin: Any, q: Any) -> list[Any]:
    """The 12 entries (row-major 3×4) of the tip poses, from ``(n, ...)`` cos, sin and q."""
    first, steps, revolute, pitch = plan
    x: list[list[Any]] = [list(row) for row in first]
    for k, columns in enumerate(steps):
        if revolute[k]:
            c, s = cos[k], sin[k]
            x = [[r[0] * c + r[1] * s, r[1] * c - r[0] * s, r[2], r[3]] for r in x]
            if pitch[k]:
                x = [[r[0], r[1], r[2], r[3] + (pitch[k] * q[k]) * r[2]] for r in x]
        else:
            x = [[r[0], r[1], r[2], r[3] + q[k] * r[2]] for r in x]
        new = []
        for r in x:
            row = []
            for terms, translation in columns:
                acc: Any = r[3] if translation else None
                for i, value in terms:
                    term = r[i] if value == 1.0 else (-r[i] if value == -1.0 else r[i] * value)
                    acc = term if acc is None else acc + term
                row.append(0.0 if acc is None else acc)
            new.append(row)
        x = new
    return [x[i][j] for i in range(3) for j in range(4)]


def errors_from_squares(position2: Any, rotation2: Any) -> tuple[FloatArray, FloatArray]:
    """Errors from ‖p − p_target‖² and ‖R − R_target‖²_F.

    ‖R − R_target‖_F = 2√2 sin(θ/2) for the angle θ of Rᵀ R_target, so θ = 2 asin(‖·‖_F / (2√2)):
    exact for every θ in [0, π] and accurate near 0 (where it matters: accepted solutions).
    """
    return np.sqrt(position2), rotation_angle(np.sqrt(rotation2))


def pose_errors(pose: Any, target: Any) -> tuple[FloatArray, FloatArray]:
    """Position and orientation errors from 12 pose and 12 target entries (row-major 3×4 each)."""
    position2: Any = 0.0
    rotation2: Any = 0.0
    for k in range(12):
        d = pose[k] - target[k]
        if k % 4 == 3:
            position2 = position2 + d * d
        else:
            rotation2 = rotation2 + d * d
    return errors_from_squares(position2, rotation2)
