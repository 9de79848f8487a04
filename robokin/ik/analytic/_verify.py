"""Pose errors of closed-form answers on the true chain, for the near-singular repair.

The leaves of the branch trees are checked by the compiled kernels
(:func:`robokin._kernels._closed_form.solve` and ``check``); the repair of :mod:`._repair`
evaluates T(θ) = G₁ Z(θ₁) K₁ ⋯ Z(θₘ) Kₘ (the factored product of exponentials of
:mod:`robokin._kinematics`) by stacked 4×4 products (:class:`StackedCheck`) together with its
Jacobians. This module also turns ‖R − R_target‖_F into an angle.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..._kinematics import PoEModel
from ...typing import FloatArray

__all__ = [
    "StackedCheck",
    "frobenius_bound",
    "interleave",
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
