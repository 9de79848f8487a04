"""Compiled Paden–Kahan subproblems on scalars, for the closed-form branch trees (MR §6.1).

Angles are carried as (cos θ, sin θ); no trigonometric function is evaluated before the final
``atan2``. Each equation is written in an axis frame (z along the rotation axis), where a
rotation is the plain turn about z. Degenerate cases never produce NaN: a *free* angle (any θ
solves the equation, e.g. a vector on the rotation axis) takes the caller's reference
(cos, sin) and is flagged; a *near-double* root (a near-tangency, e.g. an arm stretched to within
the singularity tolerance of its reach) is flagged singular, and its two roots are computed
from the slack r − |c| so that they keep full precision; roots that agree to rounding error (a
slack below :data:`MERGE` times the tolerance) are reported once, in the ``+`` branch. An
equation without real roots reports ``ok`` False. Tolerances are absolute, in the units of the
quantity tested.

``reach`` (≥ 1) widens how far out of reach a root is still accepted, as a multiple of the
tolerance: 1 for exact geometry; a solver on idealised axes passes more, and then near-misses
become clamped seeds and a (near-)double root two seeds about √(reach · tol) apart, which the
refinement on the true chain separates (the true chain may have two distinct roots there).

The primitives:

* :func:`trig` / :func:`branch` — ``a cos θ + b sin θ = c``, the core of subproblems 3 (a
  distance: the law of cosines) and 4 (a component along a fixed direction):
  θ = atan2(b, a) ± acos(c / √(a² + b²));
* :func:`angle` — subproblem 1, the turn about z taking (x₀, x₁) to the direction of (y₀, y₁);
* :func:`unit` — subproblem 1 from the x-axis: the direction of (x₀, x₁);
* :func:`root` / :func:`root_branch` — ±√v, for the quadratic of subproblem 2 and of a
  prismatic joint;
* :func:`two_axes` / :func:`two_axes_branch` — subproblem 2, rotations about two intersecting
  axes.

Every function runs uncompiled (``NUMBA_DISABLE_JIT=1``) with the same results.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ._closed_form_codes import FREE, MERGE
from ._jit import jit

__all__ = [
    "angle",
    "branch",
    "root",
    "root_branch",
    "trig",
    "two_axes",
    "two_axes_branch",
    "unit",
]

Floats = NDArray[np.float64]


@jit
def trig(
    a: float, b: float, c: float, tol: float, reach: float, ref_c: float, ref_s: float
) -> tuple[float, float, float, float, bool, bool, bool]:
    """The roots of ``a cos θ + b sin θ = c``, shared by both branches (see :func:`branch`).

    Args:
        a: Coefficient of cos θ.
        b: Coefficient of sin θ.
        c: Right-hand side.
        tol: Singularity tolerance on r − |c| [units of c] (r = √(a² + b²)).
        reach: Factor on ``tol`` for roots out of reach (1: exact geometry; see the module).
        ref_c: cos of the reference angle taken when θ is free (r ≤ ``tol``).
        ref_s: Its sine.

    Returns:
        ``(cos φ, sin φ, x, y, within reach, singular, two roots)`` with φ = atan2(b, a) and
        (x, y) = (cos, sin) of acos(c/r).
    """
    r = math.hypot(a, b)
    slack = r - abs(c)
    within = slack >= -tol * reach
    if r <= tol:
        return ref_c, ref_s, 1.0, 0.0, within, True, False
    singular = slack <= tol
    if reach > 1.0:  # two seeds about √(reach·tol/r) apart, as a unit (cos, sin)
        x = math.copysign(1.0, c) if singular else c / r
        y = math.sqrt(max(1.0 - x * x, min(tol * reach / r, 1.0)))
        n = math.hypot(x, y)
        return a / r, b / r, x / n, y / n, within, singular, True
    if slack <= tol * MERGE:  # the two roots agree to rounding error: one double root
        return a / r, b / r, math.copysign(1.0, c), 0.0, within, True, False
    # sin of acos(c/r) from the slack: √(1 − (c/r)²) would lose the digits of a near-double root.
    return a / r, b / r, c / r, math.sqrt(slack * (r + abs(c))) / r, within, singular, True


@jit
def branch(
    roots: tuple[float, float, float, float, bool, bool, bool], k: int
) -> tuple[float, float, bool, bool]:
    """``(cos θ, sin θ, ok, singular)`` of θ = atan2(b, a) ± acos(c/r): ``k`` 0 for +, 1 for −.

    ``roots`` comes from :func:`trig`; the − root exists only where there are two distinct roots.
    """
    ca, sa, x, y, within, singular, multi = roots
    cx = ca * x
    sy = sa * y
    sx = sa * x
    cy = ca * y
    if k == 0:
        return cx - sy, sx + cy, within, singular
    return cx + sy, sx - cy, within and multi, singular


@jit
def angle(
    x0: float, x1: float, y0: float, y1: float, tol: float, ref_c: float, ref_s: float
) -> tuple[float, float, bool]:
    """Subproblem 1 about z: ``(cos θ, sin θ, free)`` with Rz(θ)(x₀, x₁) ∥ (y₀, y₁).

    θ = atan2(x₀y₁ − x₁y₀, x₀y₀ + x₁y₁); free (the reference) when ‖x‖‖y‖ ≤ ``tol`` · :data:`FREE`.
    """
    cc = x0 * y0 + x1 * y1
    ss = x0 * y1 - x1 * y0
    n = math.hypot(cc, ss)
    if n <= tol * FREE:
        return ref_c, ref_s, True
    return cc / n, ss / n, False


@jit
def unit(x0: float, x1: float, tol: float, ref_c: float, ref_s: float) -> tuple[float, float, bool]:
    """Subproblem 1 from the x-axis: ``(cos θ, sin θ, free)`` of the direction of (x₀, x₁).

    Free (the reference) when ‖x‖ ≤ ``tol`` · :data:`FREE`.
    """
    n = math.hypot(x0, x1)
    if n <= tol * FREE:
        return ref_c, ref_s, True
    return x0 / n, x1 / n, False


@jit
def root(v: float, tol: float, reach: float) -> tuple[float, bool, bool, bool]:
    """√v, shared by the two branches ±√v: ``(√v, within reach, singular, two roots)``.

    Singular when |v| ≤ ``tol``; one (double) root 0 when v ≤ ``tol`` · :data:`MERGE`.
    """
    singular = abs(v) <= tol
    within = v >= -tol * reach
    if reach > 1.0:
        return math.sqrt(max(v, tol * reach)), within, singular, True
    if v <= tol * MERGE:
        return 0.0, within, singular, False
    return math.sqrt(v), within, singular, True


@jit
def root_branch(prepared: tuple[float, bool, bool, bool], k: int) -> tuple[float, bool, bool]:
    """``(±√v, ok, singular)`` from :func:`root`: ``k`` 0 for +, 1 for −."""
    m, within, singular, multi = prepared
    if k == 0:
        return m, within, singular
    return -m, within and multi, singular


@jit
def two_axes(
    c: Floats,
    o: int,
    p0: float,
    p1: float,
    p2: float,
    q0: float,
    q1: float,
    q2: float,
    pp: float,
    tol: float,
    reach: float,
) -> tuple[float, float, float, float, float, float, tuple[float, bool, bool, bool]]:
    """Subproblem 2, R_a(θa) R_b(θb) p = q for axes a, b meeting at a point: the shared part.

    p is given in b's axis frame, q in a's, both relative to the common point. The vector
    z = R_b p = R_aᵀ q lies on both cones: in a's frame z = α e_z + β u + γ (e_z × u), with u
    the direction of axis b, k = u·e_z, α = (q_z − k p_z)/(1 − k²), β = (p_z − k q_z)/(1 − k²)
    and γ²(1 − k²) = ‖p‖² − α² − β² − 2kαβ. Both subproblems 1 that follow are linear in γ:
    with A = (u₀q₀ + u₁q₁, u₀q₁ − u₁q₀), θa has (cos, sin) ∝ (βA₀ + γA₁, βA₁ − γA₀); with
    w the direction of axis a in b's frame and B = (p₀w₀ + p₁w₁, p₀w₁ − p₁w₀), θb has
    (cos, sin) ∝ (αB₀ + γB₁, αB₁ − γB₀).

    Args:
        c: Constants; ``c[o:o + 7]`` = (k, 1 − k², 1/√(1 − k²), u₀, u₁, w₀, w₁).
        o: Offset of the constants in ``c``.
        p0: p, in b's axis frame (x).
        p1: y.
        p2: z.
        q0: q, in a's axis frame (x).
        q1: y.
        q2: z.
        pp: ‖p‖².
        tol: Singularity tolerance on γ² [length²].
        reach: As for :func:`trig`.

    Returns:
        ``(α, β, A₀, A₁, B₀, B₁, root of γ²(1 − k²))`` for :func:`two_axes_branch`.
    """
    k = c[o]
    den = c[o + 1]
    u0 = c[o + 3]
    u1 = c[o + 4]
    w0 = c[o + 5]
    w1 = c[o + 6]
    alpha = (q2 - k * p2) / den
    beta = (p2 - k * q2) / den
    g2 = pp - alpha * alpha - beta * beta - 2.0 * k * alpha * beta
    return (
        alpha,
        beta,
        u0 * q0 + u1 * q1,
        u0 * q1 - u1 * q0,
        p0 * w0 + p1 * w1,
        p0 * w1 - p1 * w0,
        root(g2, tol, reach),
    )


@jit
def two_axes_branch(
    c: Floats,
    o: int,
    prepared: tuple[float, float, float, float, float, float, tuple[float, bool, bool, bool]],
    k: int,
    tol: float,
    ref_ca: float,
    ref_sa: float,
    ref_cb: float,
    ref_sb: float,
) -> tuple[float, float, float, float, bool, bool]:
    """``(cos θa, sin θa, cos θb, sin θb, ok, singular)`` of branch ``k`` (γ ≥ 0 first).

    ``tol`` is the free-angle threshold on the planar vectors [length]; ``ref_*`` the reference
    angles a free θa or θb takes.
    """
    alpha, beta, a0, a1, b0, b1, prepared_root = prepared
    m, ok, near = root_branch(prepared_root, k)
    gamma = m * c[o + 2]
    ca, sa, free_a = unit(beta * a0 + gamma * a1, beta * a1 - gamma * a0, tol, ref_ca, ref_sa)
    cb, sb, free_b = unit(alpha * b0 + gamma * b1, alpha * b1 - gamma * b0, tol, ref_cb, ref_sb)
    return ca, sa, cb, sb, ok, near or free_a or free_b
