"""Subproblems for the closed-form solvers: the constants of the compiled trees.

Every family runs compiled branch trees (:mod:`robokin._kernels._closed_form`,
:mod:`robokin._kernels._decoupled`, :mod:`robokin._kernels._search`) built on the scalar
subproblems of :mod:`robokin._kernels._subproblems` — Paden–Kahan 1–3 (MR §6.1; Murray, Li &
Sastry §3.3) and IK-Geo's subproblem 5 (three circles; Elias & Wen) — which are their one
implementation. This module prepares their constants once per solver
(:func:`distance_constants`, :func:`two_axes_constants`), and names the array backend
:class:`Vectorised` that the pipeline hands to a family's :meth:`Pipeline._tree`.
"""

from __future__ import annotations

import math

import numpy as np

from ..._kernels._closed_form_codes import MERGE
from ...typing import FloatArray
from ._frames import Affine

__all__ = ["MERGE", "Ops", "Vectorised", "distance_constants", "two_axes_constants"]


class Vectorised:
    """The array backend handed to numpy branch trees (:meth:`Pipeline._tree`): N targets at once.

    A tree receives its targets as arrays ``(N,)`` per pose entry and emits one leaf whose arrays
    broadcast to ``(2,) * depth + (N,)``.

    Args:
        depth: Number of branch levels.
        reach: Factor on the tolerances for roots out of reach (1 for exact geometry; larger on
            idealised axes, whose roots the refinement on the true chain then corrects).
    """

    def __init__(self, depth: int, reach: float = 1.0) -> None:
        self.depth = depth
        self.reach = reach
        self.split = reach > 1.0


Ops = Vectorised
"""The backend type of :meth:`Pipeline._tree` (the array backend)."""


def distance_constants(w: FloatArray, c: FloatArray) -> tuple[float, float, float, float]:
    """Subproblem 3 in an axis frame: ‖Rz(θ) w − c‖² = δ² as ``a cos θ + b sin θ = k − δ²/2``.

    ‖Rz w − c‖² = ‖w‖² + ‖c‖² − 2 (Rz w)·c and (Rz w)·c = cos θ (w₀c₀ + w₁c₁) +
    sin θ (w₀c₁ − w₁c₀) + w₂c₂: the law of cosines in the plane normal to the axis.

    Args:
        w: ``(3,)`` the rotating point, in the axis frame.
        c: ``(3,)`` the point the distance is measured from, in the axis frame.

    Returns:
        ``(a, b, k, r)`` with r = √(a² + b²), the largest |a cos θ + b sin θ|.
    """
    w, c = np.asarray(w, dtype=np.float64), np.asarray(c, dtype=np.float64)
    a = float(w[0] * c[0] + w[1] * c[1])
    b = float(w[0] * c[1] - w[1] * c[0])
    k = float(0.5 * (w @ w + c @ c) - w[2] * c[2])
    return a, b, k, math.hypot(a, b)


def two_axes_constants(frame_a: Affine, frame_b: Affine) -> tuple[float, ...]:
    """Constants of subproblem 2, two axes through one point (``robokin._kernels._subproblems.two_axes``).

    R_a(θa) R_b(θb) p = q, with p in b's axis frame and q in a's: u is the direction of axis b
    in a's frame, k = u·e_z, and w the direction of axis a in b's frame.

    Args:
        frame_a: The axis frame (local → base) of the outer rotation.
        frame_b: That of the inner rotation, with the same origin.

    Returns:
        ``(k, 1 − k², 1/√(1 − k²), u₀, u₁, w₀, w₁)``.
    """
    b_in_a = frame_a.inverse() @ frame_b
    u = b_in_a.rotation[:, 2]
    k = float(u[2])
    den = 1.0 - k * k
    w = b_in_a.rotation[2, :2]  # axis a in b's frame
    return (k, den, 1.0 / math.sqrt(den), float(u[0]), float(u[1]), float(w[0]), float(w[1]))
