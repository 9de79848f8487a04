"""Paden–Kahan subproblems with two interchangeable backends (MR §6.1; Murray, Li & Sastry §3.3).

The closed forms are written once, against the small interface of :class:`Ops`, and run on

* :data:`SCALAR` — Python floats, for one target: the branches (± roots) are enumerated by
  ``for ... in ops.branches(roots, level)`` loops that run twice each;
* :class:`Vectorised` — numpy arrays ``(N,)``, for N targets at once: ``ops.branches`` yields
  one branch whose arrays have a size-2 axis at position ``level`` of ``(2,) * depth + (N,)``
  (the sign arrays of :meth:`Ops.signs`), so the same loop body runs once and broadcasting fans
  the branches out to ``(2, 2, 2, N)``.

Angles are carried as (cos θ, sin θ); no trigonometric function is evaluated before the final
``atan2``. Degenerate cases never produce NaN or raise: a *free* angle (any θ solves the
equation, e.g. a vector on the rotation axis) takes the caller's reference (cos, sin) and is
flagged singular; a *near-double* root (a near-tangency, e.g. an arm stretched to within the
singularity tolerance of its reach) is flagged singular, and its two roots are computed from the
slack r − |c| so they keep full precision; only roots that agree to rounding error (a slack
below :data:`MERGE` times the tolerance) are reported once, in the ``sign = +1`` branch, as one
double root. An equation without real roots marks its rows not ``ok``. Tolerances are absolute,
in the units of the quantity tested.

Picking a branch from prepared roots is the same arithmetic for both backends (:func:`pick`,
:func:`pick_root`: the flags combine with ``&``/``|``, which act on Python bools and on boolean
arrays alike); the float backend unrolls both signs in one call.

The subproblems, in an axis frame (z along the rotation axis):

* :meth:`Ops.trig` / :meth:`Ops.branches` — ``a cos θ + b sin θ = c``, the core of subproblems 3
  (a distance: the law of cosines) and 4 (a component along a fixed direction):
  θ = atan2(b, a) ± acos(c / √(a² + b²));
* :meth:`Ops.angle` — subproblem 1, the rotation about z taking x to y:
  θ = atan2(x₀y₁ − x₁y₀, x₀y₀ + x₁y₁);
* :meth:`Ops.root` / :meth:`Ops.root_branches` — ±√v, for the quadratic of subproblem 2 and of a
  prismatic joint;
* :meth:`Ops.unit` — subproblem 1 from the x-axis: the angle of a vector (x₀, x₁);
* :class:`TwoAxes` — subproblem 2, rotations about two intersecting axes, built from the above.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

from ...typing import FloatArray
from ._frames import Affine, Vec

#: Fraction of the singularity tolerance under which two roots count as one double root. The
#: singularity tolerance (relative 1e-12 by default) flags roots within about 1e-6 of merging;
#: within 1e-3 of it (a relative slack of 1e-15, a few rounding errors) they are one root.
MERGE = 1e-3
# Subproblem 1 compares ‖x‖‖y‖ (or ‖x‖) with its tolerance: the angle is free only below 1e-4
# of it (1e-16 by default: e.g. a vector of the 1e-10 an exact match may deviate, times one
# of the ~5e-8 a merged double root hides). Vectors that are merely short (near a
# singularity, e.g. θ5 ≈ 1e-7 of a wrist) still fix the angle to the precision the pose needs.
_FREE = 1e-4

__all__ = [
    "MERGE",
    "SCALAR",
    "Ops",
    "Scalar",
    "TwoAxes",
    "Vectorised",
    "distance_constants",
    "pick",
    "pick_root",
]


def pick(roots: tuple[Any, ...], sign: Any) -> tuple[Any, Any, Any, Any]:
    """``(cos θ, sin θ, ok, singular)`` of the root θ = atan2(b, a) + sign · acos(c/r) (any backend).

    ``roots`` comes from :meth:`Ops.trig`: ``(cos, sin)`` of atan2(b, a), ``(x, y)`` = (cos, sin)
    of acos(c/r), then the flags "within reach", "(near-)double root" and "two distinct roots".
    """
    ca, sa, x, y, reach, singular, multi = roots
    ys = y * sign
    return ca * x - sa * ys, sa * x + ca * ys, reach & ((sign > 0) | multi), singular


def pick_root(root: tuple[Any, ...], sign: Any) -> tuple[Any, Any, Any]:
    """``(sign · √v, ok, singular)`` from :meth:`Ops.root` (any backend)."""
    m, reach, singular, multi = root
    return sign * m, reach & ((sign > 0) | multi), singular


class Ops(Protocol):
    """Elementwise primitives shared by the closed forms (floats or arrays)."""

    def signs(self, level: int) -> Sequence[Any]:
        """The branch signs of one level: ``(1.0, -1.0)``, or one broadcastable array."""

    def trig(self, a: Any, b: Any, c: Any, tol: float, ref_c: Any, ref_s: Any) -> tuple[Any, ...]:
        """Prepare the roots of ``a cos θ + b sin θ = c`` (shared by both branches)."""

    def pick(self, roots: tuple[Any, ...], sign: Any) -> tuple[Any, Any, Any, Any]:
        """``(cos θ, sin θ, ok, singular)`` of the root θ = atan2(b, a) + sign · acos(c/r)."""

    def branches(self, roots: tuple[Any, ...], level: int) -> Sequence[tuple[Any, Any, Any, Any]]:
        """:meth:`pick` for every sign of ``level`` (two tuples, or one of broadcast arrays)."""

    def angle(
        self, x0: Any, x1: Any, y0: Any, y1: Any, tol: float, ref_c: Any, ref_s: Any
    ) -> tuple[Any, Any, Any]:
        """Subproblem 1 about z: ``(cos θ, sin θ, free)`` with Rz(θ)(x₀, x₁) ∥ (y₀, y₁).

        Free (the reference) when ‖x‖‖y‖ ≤ ``tol`` · 1e-4: vectors of rounding size.
        """

    def unit(self, x0: Any, x1: Any, tol: float, ref_c: Any, ref_s: Any) -> tuple[Any, Any, Any]:
        """Subproblem 1 from the x-axis: ``(cos θ, sin θ, free)`` of the direction of (x₀, x₁).

        Free (the reference) when ‖x‖ ≤ ``tol`` · 1e-4.
        """

    def root(self, v: Any, tol: float) -> tuple[Any, ...]:
        """Prepare ±√v (shared by both branches)."""

    def where(self, condition: Any, a: Any, b: Any) -> Any:
        """``a`` where ``condition`` holds, else ``b`` (elementwise)."""

    def some(self, condition: Any) -> bool:
        """Whether ``condition`` holds anywhere."""

    def pick_root(self, root: tuple[Any, ...], sign: Any) -> tuple[Any, Any, Any]:
        """``(sign · √v, ok, singular)``."""

    def root_branches(self, root: tuple[Any, ...], level: int) -> Sequence[tuple[Any, Any, Any]]:
        """:meth:`pick_root` for every sign of ``level``."""


class Scalar:
    """Python floats: one target; branches by loops.

    Args:
        reach: Factor on ``tol`` for how far out of reach a root is still accepted: 1 for exact
            geometry. A solver on idealised axes passes a larger factor: then near-misses are
            clamped to seeds for the refinement on the true chain, and a (near-)double root
            yields two seeds split by about √(reach · tol), since the true chain may have two
            distinct roots there.
    """

    _SIGNS = (1.0, -1.0)

    def __init__(self, reach: float = 1.0) -> None:
        self.reach = reach
        self.split = reach > 1.0

    def signs(self, level: int) -> Sequence[Any]:
        return self._SIGNS

    def trig(self, a: Any, b: Any, c: Any, tol: float, ref_c: Any, ref_s: Any) -> tuple[Any, ...]:
        r = math.hypot(a, b)
        slack = r - abs(c)
        reach = slack >= -tol * self.reach
        if r <= tol:
            return (ref_c, ref_s, 1.0, 0.0, reach, True, False)
        singular = slack <= tol
        if self.split:  # two seeds about √(reach·tol/r) apart, as a unit (cos, sin)
            x = math.copysign(1.0, c) if singular else c / r
            y = math.sqrt(max(1.0 - x * x, min(tol * self.reach / r, 1.0)))
            n = math.hypot(x, y)
            return (a / r, b / r, x / n, y / n, reach, singular, True)
        if slack <= tol * MERGE:  # the two roots agree to rounding error: one double root
            return (a / r, b / r, math.copysign(1.0, c), 0.0, reach, True, False)
        # sin of acos(c/r) from the slack: √(1 − (c/r)²) would lose the digits of a near-double root.
        return (a / r, b / r, c / r, math.sqrt(slack * (r + abs(c))) / r, reach, singular, True)

    pick = staticmethod(pick)

    def branches(self, roots: tuple[Any, ...], level: int) -> Sequence[tuple[Any, Any, Any, Any]]:
        ca, sa, x, y, reach, singular, multi = roots
        cx, sy, sx, cy = ca * x, sa * y, sa * x, ca * y
        return ((cx - sy, sx + cy, reach, singular), (cx + sy, sx - cy, reach and multi, singular))

    def angle(
        self, x0: Any, x1: Any, y0: Any, y1: Any, tol: float, ref_c: Any, ref_s: Any
    ) -> tuple[Any, Any, Any]:
        cc = x0 * y0 + x1 * y1
        ss = x0 * y1 - x1 * y0
        n = math.hypot(cc, ss)
        if n <= tol * _FREE:
            return ref_c, ref_s, True
        return cc / n, ss / n, False

    def unit(self, x0: Any, x1: Any, tol: float, ref_c: Any, ref_s: Any) -> tuple[Any, Any, Any]:
        n = math.hypot(x0, x1)
        if n <= tol * _FREE:
            return ref_c, ref_s, True
        return x0 / n, x1 / n, False

    def root(self, v: Any, tol: float) -> tuple[Any, ...]:
        singular = abs(v) <= tol
        if self.split:
            return math.sqrt(max(v, tol * self.reach)), v >= -tol * self.reach, singular, True
        merged = v <= tol * MERGE
        return (0.0 if merged else math.sqrt(v)), v >= -tol * self.reach, singular, not merged

    def where(self, condition: Any, a: Any, b: Any) -> Any:
        return a if condition else b

    def some(self, condition: Any) -> bool:
        return bool(condition)

    pick_root = staticmethod(pick_root)

    def root_branches(self, root: tuple[Any, ...], level: int) -> Sequence[tuple[Any, Any, Any]]:
        m, reach, singular, multi = root
        return ((m, reach, singular), (-m, reach and multi, singular))


class Vectorised:
    """numpy arrays: N targets; the branches of level k broadcast along axis k of ``(2,)*depth + (N,)``.

    Args:
        depth: Number of branch levels.
        reach: As for :class:`Scalar`.
    """

    def __init__(self, depth: int, reach: float = 1.0) -> None:
        self.reach = reach
        self.split = reach > 1.0
        self._signs = [
            (np.array([1.0, -1.0]).reshape((1,) * k + (2,) + (1,) * (depth - k)),) for k in range(depth)
        ]

    def signs(self, level: int) -> Sequence[Any]:
        return self._signs[level]

    def trig(self, a: Any, b: Any, c: Any, tol: float, ref_c: Any, ref_s: Any) -> tuple[Any, ...]:
        r = np.hypot(a, b)
        free = r <= tol
        any_free = bool(np.any(free))
        safe = np.where(free, 1.0, r) if any_free else r
        slack = r - np.abs(c)
        singular = slack <= tol
        if self.split:  # two seeds about √(reach·tol/r) apart, as a unit (cos, sin)
            x = np.where(singular, np.copysign(1.0, c), np.clip(c / safe, -1.0, 1.0))
            y = np.sqrt(np.maximum(1.0 - x * x, np.minimum(tol * self.reach / safe, 1.0)))
            n = np.hypot(x, y)
            x, y = x / n, y / n
            multi = ~free
        else:
            merged = slack <= tol * MERGE
            x = np.where(merged, np.copysign(1.0, c), np.clip(c / safe, -1.0, 1.0))
            y = np.where(merged, 0.0, np.sqrt(np.maximum(slack, 0.0) * (r + np.abs(c))) / safe)
            multi = ~merged & ~free
        if any_free:
            ca, sa = np.where(free, ref_c, a / safe), np.where(free, ref_s, b / safe)
            x, y = np.where(free, 1.0, x), np.where(free, 0.0, y)
        else:
            ca, sa = a / safe, b / safe
        return (ca, sa, x, y, slack >= -tol * self.reach, singular, multi)

    pick = staticmethod(pick)

    def branches(self, roots: tuple[Any, ...], level: int) -> Sequence[tuple[Any, Any, Any, Any]]:
        return (pick(roots, self._signs[level][0]),)

    def angle(
        self, x0: Any, x1: Any, y0: Any, y1: Any, tol: float, ref_c: Any, ref_s: Any
    ) -> tuple[Any, Any, Any]:
        cc = x0 * y0 + x1 * y1
        ss = x0 * y1 - x1 * y0
        n = np.hypot(cc, ss)
        free = n <= tol * _FREE
        if np.any(free):
            safe = np.where(free, 1.0, n)
            return np.where(free, ref_c, cc / safe), np.where(free, ref_s, ss / safe), free
        return cc / n, ss / n, free

    def unit(self, x0: Any, x1: Any, tol: float, ref_c: Any, ref_s: Any) -> tuple[Any, Any, Any]:
        n = np.hypot(x0, x1)
        free = n <= tol * _FREE
        if np.any(free):
            safe = np.where(free, 1.0, n)
            return np.where(free, ref_c, x0 / safe), np.where(free, ref_s, x1 / safe), free
        return x0 / n, x1 / n, free

    def root(self, v: Any, tol: float) -> tuple[Any, ...]:
        singular = np.abs(v) <= tol
        reach = v >= -tol * self.reach
        if self.split:
            return np.sqrt(np.maximum(v, tol * self.reach)), reach, singular, True
        merged = v <= tol * MERGE
        return np.where(merged, 0.0, np.sqrt(np.maximum(v, 0.0))), reach, singular, ~merged

    def where(self, condition: Any, a: Any, b: Any) -> Any:
        return np.where(condition, a, b)

    def some(self, condition: Any) -> bool:
        return bool(np.any(condition))

    pick_root = staticmethod(pick_root)

    def root_branches(self, root: tuple[Any, ...], level: int) -> Sequence[tuple[Any, Any, Any]]:
        return (pick_root(root, self._signs[level][0]),)


SCALAR: Ops = Scalar()
"""The float backend (one target) for exact geometry."""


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


class TwoAxes:
    """Subproblem 2: R_a(θa) R_b(θb) p = q for axes a, b meeting at a point.

    p is given in b's axis frame, q in a's; both relative to the common point. The vector
    z = R_b p = R_aᵀ q lies on both cones: in a's frame z = α e_z + β u + γ (e_z × u), with u the
    direction of axis b, k = u·e_z, α = (q_z − k p_z)/(1 − k²), β = (p_z − k q_z)/(1 − k²) and
    γ²(1 − k²) = ‖p‖² − α² − β² − 2kαβ. Each sign of γ gives one solution; then θa is
    subproblem 1 taking z to q about a, and θb subproblem 1 taking p to z about b.

    Both subproblems 1 are linear in γ: with A = (u₀q₀ + u₁q₁, u₀q₁ − u₁q₀), θa has
    (cos, sin) ∝ (βA₀ + γA₁, βA₁ − γA₀); in b's frame z has the planar part α(w₀, w₁) + γ(w₁, −w₀)
    (w the direction of axis a, since u ↦ e_z), so with B = (p₀w₀ + p₁w₁, p₀w₁ − p₁w₀), θb has
    (cos, sin) ∝ (αB₀ + γB₁, αB₁ − γB₀). A and B are shared by both branches.
    """

    def __init__(self, frame_a: Affine, frame_b: Affine) -> None:
        """Prepare for two axis frames (local → base) with a common origin."""
        b_in_a = frame_a.inverse() @ frame_b
        u = b_in_a.rotation[:, 2]
        self.k = float(u[2])
        self.den = 1.0 - self.k * self.k
        self.scale = 1.0 / math.sqrt(self.den)
        self.u0, self.u1, self.u2 = (float(x) for x in u)
        self.w0, self.w1 = (float(x) for x in b_in_a.rotation[2, :2])  # axis a in b's frame

    def setup(self, ops: Ops, p: Vec, q: Vec, pp: Any, tol: float) -> tuple[Any, ...]:
        """The part shared by both branches: α, β, A, B and the root of γ² (``pp`` = ‖p‖²)."""
        k, u0, u1, w0, w1 = self.k, self.u0, self.u1, self.w0, self.w1
        p0, p1, p2 = p
        q0, q1, q2 = q
        alpha = (q2 - k * p2) / self.den
        beta = (p2 - k * q2) / self.den
        g2 = pp - alpha * alpha - beta * beta - 2.0 * k * alpha * beta
        return (
            alpha,
            beta,
            u0 * q0 + u1 * q1,
            u0 * q1 - u1 * q0,
            p0 * w0 + p1 * w1,
            p0 * w1 - p1 * w0,
            ops.root(g2, tol),
        )

    def branches(
        self, ops: Ops, prepared: tuple[Any, ...], level: int, tol: float, ref: tuple[Any, Any, Any, Any]
    ) -> list[tuple[Any, Any, Any, Any, Any, Any]]:
        """``(cos θa, sin θa, cos θb, sin θb, ok, singular)`` for each branch (sign of γ) of ``level``.

        ``tol`` is the free-angle threshold on |x'||y'| [length²]; ``ref`` the reference
        (cos θa, sin θa, cos θb, sin θb).
        """
        alpha, beta, a0, a1, b0, b1, root = prepared
        scale = self.scale
        out = []
        for m, ok, near in ops.root_branches(root, level):
            gamma = m * scale
            ca, sa, free_a = ops.unit(beta * a0 + gamma * a1, beta * a1 - gamma * a0, tol, ref[0], ref[1])
            cb, sb, free_b = ops.unit(alpha * b0 + gamma * b1, alpha * b1 - gamma * b0, tol, ref[2], ref[3])
            out.append((ca, sa, cb, sb, ok, near | free_a | free_b))
        return out
