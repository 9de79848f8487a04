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

On general axes in base coordinates (IK-Geo; the decoupled families and the 1-D search):

* :func:`three_circles` / :func:`three_circles_cs` / :func:`three_circles_checked` — subproblem 5
  (three circles, up to four roots), through :func:`circle_sides`, :func:`trig2_roots` and
  :func:`quartic_roots`;
* :func:`three_axes_orientation` — subproblem 2 then 1: three joints on axes through one point
  making a given rotation (two branches).

Every function runs uncompiled (``NUMBA_DISABLE_JIT=1``) with the same results.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ._closed_form_codes import FREE, MERGE
from ._jit import jit

__all__ = [
    "CLOSED_SLACK",
    "SEARCH_SLACK",
    "angle",
    "branch",
    "circle_sides",
    "circle_terms",
    "quadratic_roots",
    "quartic_roots",
    "root",
    "root_branch",
    "rotate_cs",
    "rotate_vector",
    "three_axes_orientation",
    "three_circles",
    "three_circles_checked",
    "three_circles_cs",
    "trig",
    "trig2_roots",
    "two_axes",
    "two_axes_branch",
    "unit",
    "wrap_angle",
]

Floats = NDArray[np.float64]


@jit
def _length(x: float, y: float) -> float:
    """‖(x, y)‖ as √(x² + y²), within an ulp of ``math.hypot`` at a third of its cost.

    (Measured: hypot was 14 % of a closed-form tree's time.) The trees' vectors are lengths and
    dot products of the arm's scale: their squares neither overflow nor underflow to a wrong
    verdict (a vector so short that its square underflows is far below the tolerances that make
    an angle free).
    """
    return math.sqrt(x * x + y * y)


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
    r = _length(a, b)
    slack = r - abs(c)
    within = slack >= -tol * reach
    if r <= tol:
        return ref_c, ref_s, 1.0, 0.0, within, True, False
    singular = slack <= tol
    if reach > 1.0:  # two seeds about √(reach·tol/r) apart, as a unit (cos, sin)
        x = math.copysign(1.0, c) if singular else c / r
        y = math.sqrt(max(1.0 - x * x, min(tol * reach / r, 1.0)))
        n = _length(x, y)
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
    n = _length(cc, ss)
    if n <= tol * FREE:
        return ref_c, ref_s, True
    return cc / n, ss / n, False


@jit
def unit(x0: float, x1: float, tol: float, ref_c: float, ref_s: float) -> tuple[float, float, bool]:
    """Subproblem 1 from the x-axis: ``(cos θ, sin θ, free)`` of the direction of (x₀, x₁).

    Free (the reference) when ‖x‖ ≤ ``tol`` · :data:`FREE`.
    """
    n = _length(x0, x1)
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


@jit(inline=True)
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


@jit(inline=True)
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


# ---------------------------------------------------------------------------------------------
# IK-Geo's subproblems on general axes (Elias & Wen, "Unified robot inverse kinematics using
# subproblem decomposition"), in base coordinates: unit axes k (3,) through the origin of each
# equation, angles as radians. Rodrigues' R(k, θ) = I + sin θ [k] + (1 − cos θ)[k]² makes every
# projection hᵀR(k, θ)v linear in (cos θ, sin θ) (:func:`circle_terms`).
# ---------------------------------------------------------------------------------------------

#: A double root of the quartic in :func:`quartic_roots` lost to rounding is kept when the
#: discriminant of its quadratic factor is below this (relative) amount negative.
SEARCH_SLACK = 1e-12
#: The same for the closed forms, which check every root's residual afterwards: a near-tangency
#: (a root pair a little off the real axis by rounding) gives its double root, flagged singular.
CLOSED_SLACK = 1e-8
# Newton steps polishing a root of subproblem 5 on its two equations (closed forms).
_POLISH = 3
# Two roots of subproblem 5 closer than this [rad] are one (double) root.
_SAME_ROOT = 1e-9
# |det J| / size² of subproblem 5's two equations under which a root is flagged singular.
_TANGENT = 1e-8
# Relative |det| under which a 2 × 2 block of subproblem 5 has rank ≤ 1.
_RANK = 1e-12


@jit
def wrap_angle(a: float) -> float:
    """``a`` [rad] into [−π, π)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@jit
def rotate_vector(k: Floats, t: float, v0: float, v1: float, v2: float) -> tuple[float, float, float]:
    """R(k, θ) v (Rodrigues) for a unit axis ``k`` ``(3,)``, θ = ``t`` [rad] and v by its components."""
    return rotate_cs(k, math.cos(t), math.sin(t), v0, v1, v2)


@jit
def rotate_cs(k: Floats, c: float, s: float, v0: float, v1: float, v2: float) -> tuple[float, float, float]:
    """:func:`rotate_vector` with the angle given by ``c`` = cos θ and ``s`` = sin θ."""
    kv = (k[0] * v0 + k[1] * v1 + k[2] * v2) * (1.0 - c)
    x = k[1] * v2 - k[2] * v1
    y = k[2] * v0 - k[0] * v2
    z = k[0] * v1 - k[1] * v0
    return c * v0 + s * x + kv * k[0], c * v1 + s * y + kv * k[1], c * v2 + s * z + kv * k[2]


@jit
def circle_terms(k: Floats, v: Floats, h: Floats) -> tuple[float, float, float]:
    """h·R(k, θ) v = α + β cos θ + γ sin θ: ``(α, β, γ)`` for ``(3,)`` arrays."""
    kv = k[0] * v[0] + k[1] * v[1] + k[2] * v[2]
    par = kv * (k[0] * h[0] + k[1] * h[1] + k[2] * h[2])
    hv = h[0] * v[0] + h[1] * v[1] + h[2] * v[2]
    cx = k[1] * v[2] - k[2] * v[1]
    cy = k[2] * v[0] - k[0] * v[2]
    cz = k[0] * v[1] - k[1] * v[0]
    return par, hv - par, h[0] * cx + h[1] * cy + h[2] * cz


@jit
def circle_sides(k: Floats, d: Floats, v: Floats, axis: Floats, sign: float, row: float, out: Floats) -> None:
    """``out (2, 3)``: the ``axis`` component and the squared length / ``row`` of d + R(k, sign·θ) v.

    Each row holds the [constant, cos θ, sin θ] coefficients.
    """
    a, b, g = circle_terms(k, v, axis)
    ad, bd, gd = circle_terms(k, v, d)
    dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    vv = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    out[0, 0] = axis[0] * d[0] + axis[1] * d[1] + axis[2] * d[2] + a
    out[0, 1] = b
    out[0, 2] = sign * g
    out[1, 0] = (dd + vv + 2.0 * ad) / row
    out[1, 1] = 2.0 * bd / row
    out[1, 2] = 2.0 * sign * gd / row


@jit
def quadratic_roots(b: float, c: float, slack: float, roots: Floats, n: int) -> int:
    """Append the real roots of y² + b y + c to ``roots[n:]``; returns the new count.

    A discriminant negative by less than ``slack`` (b² + |c|) counts as 0 (a double root).
    """
    disc = b * b - 4.0 * c
    if disc < 0.0:
        if disc > -slack * (b * b + abs(c)):  # a double root lost to rounding: keep it
            disc = 0.0
        else:
            return n
    sq = math.sqrt(disc)
    # The root away from cancellation first, the other by Vieta.
    r1 = -0.5 * (b + sq) if b >= 0.0 else -0.5 * (b - sq)
    roots[n] = r1
    roots[n + 1] = c / r1 if r1 != 0.0 else 0.0
    return n + 2


@jit
def quartic_roots(c4: float, c3: float, c2: float, c1: float, c0: float, slack: float, roots: Floats) -> int:
    """Real roots of c4 t⁴ + … + c0 (c4 ≠ 0) by Ferrari's method in real arithmetic; their count.

    The resolvent cubic 8m³ + 8p m² + (2p² − 8r) m − q² of the depressed quartic
    y⁴ + p y² + q y + r is −q² ≤ 0 at m = 0, so it has a root m ≥ 0 (the largest), and
    (y² + p/2 + m)² = 2m (y − q/(4m))² splits the quartic into two real quadratics
    (:func:`quadratic_roots` with ``slack``).
    """
    b, c, d, e = c3 / c4, c2 / c4, c1 / c4, c0 / c4
    p = c - 3.0 * b * b / 8.0
    q = d - b * c / 2.0 + b * b * b / 8.0
    r = e - b * d / 4.0 + b * b * c / 16.0 - 3.0 * b**4 / 256.0
    # m³ + A m² + B m + C with A = p, B = p²/4 − r, C = −q²/8: its largest real root.
    A, B, C = p, p * p / 4.0 - r, -q * q / 8.0
    Q = (A * A - 3.0 * B) / 9.0
    R = (2.0 * A**3 - 9.0 * A * B + 27.0 * C) / 54.0
    if R * R < Q**3:
        theta = math.acos(max(-1.0, min(1.0, R / math.sqrt(Q**3))))
        sq = -2.0 * math.sqrt(Q)
        # The largest of the three roots sq · cos((θ + 2πj)/3), sq < 0: (θ + 2π)/3 ∈ [2π/3, π]
        # has the most negative cosine for every θ ∈ [0, π] (ties only at the ends, equal values).
        m = sq * math.cos((theta + 2.0 * math.pi) / 3.0) - A / 3.0
    else:
        big = (abs(R) + math.sqrt(R * R - Q**3)) ** (1.0 / 3.0)
        big = -big if R > 0.0 else big
        m = big + (Q / big if big != 0.0 else 0.0) - A / 3.0
    for _ in range(2):  # Newton on the cubic: the closed form loses digits near multiple roots
        val = ((m + A) * m + B) * m + C
        der = (3.0 * m + 2.0 * A) * m + B
        if der != 0.0:
            m -= val / der
    n = 0
    if m <= 1e-14 * (1.0 + abs(p)):  # q ≈ 0: y⁴ + p y² + r, a quadratic in y²
        n2 = quadratic_roots(p, r, slack, roots, 0)
        y2a, y2b = roots[0], roots[1]
        for i in range(n2):
            y2 = y2a if i == 0 else y2b
            if y2 >= 0.0:
                roots[n], roots[n + 1] = math.sqrt(y2) - b / 4.0, -math.sqrt(y2) - b / 4.0
                n += 2
        return n
    s2m = math.sqrt(2.0 * m)
    off = q / (2.0 * s2m)
    n = quadratic_roots(-s2m, p / 2.0 + m + off, slack, roots, 0)
    n = quadratic_roots(s2m, p / 2.0 + m - off, slack, roots, n)
    for i in range(n):  # in place: the roots y of the depressed quartic become t = y − b/4
        t = roots[i] - b / 4.0
        for _ in range(2):  # Newton on the quartic itself
            val = (((t + b) * t + c) * t + d) * t + e
            der = ((4.0 * t + 3.0 * b) * t + 2.0 * c) * t + d
            if der != 0.0 and abs(val / der) < 0.1 * (1.0 + abs(t)):
                t -= val / der
        roots[i] = t
    return n


@jit
def trig2_roots(f: Floats, slack: float, out: Floats, ts: Floats) -> int:
    """Zeros of f₀ + f₁ cos φ + f₂ sin φ + f₃ cos 2φ + f₄ sin 2φ on the circle, distinct, in ``out``.

    A quartic in tan(ψ/2) (:func:`quartic_roots` with ``slack``; ``ts`` ``(4,)`` scratch).
    """
    # Shift φ = ψ + φ₀ (φ₀ a multiple of π/2) with |f(φ₀ + π)| largest: the quartic in
    # tan(ψ/2) keeps its degree, so θ = π is not special.
    values = (f[0] - f[1] + f[3], f[0] - f[2] - f[3], f[0] + f[1] + f[3], f[0] + f[2] - f[3])
    big, turn = -1.0, 0
    for i in range(4):
        if abs(values[i]) > big:
            big, turn = abs(values[i]), i
    if big <= 0.0:
        return 0
    c1, s1 = (1.0, 0.0, -1.0, 0.0)[turn], (0.0, 1.0, 0.0, -1.0)[turn]
    c2 = 1.0 if turn % 2 == 0 else -1.0
    phi0 = turn * math.pi / 2.0
    a0 = f[0]
    a1 = f[1] * c1 + f[2] * s1
    b1 = f[2] * c1 - f[1] * s1
    a2 = f[3] * c2
    b2 = f[4] * c2
    count = quartic_roots(
        a2 - a1 + a0, 2.0 * b1 - 4.0 * b2, 2.0 * a0 - 6.0 * a2, 4.0 * b2 + 2.0 * b1, a2 + a1 + a0, slack, ts
    )
    n = 0
    for i in range(count):
        # 2 atan(t) + φ₀ lies in (−π, 5π/2): one conditional turn wraps it (no modulo: this runs
        # for every root of every sample of the 1-D search).
        phi = 2.0 * math.atan(ts[i]) + phi0
        if phi >= math.pi:
            phi -= 2.0 * math.pi
        dup = False
        for j in range(n):
            gap = abs(out[j] - phi)
            if min(gap, 2.0 * math.pi - gap) < 1e-9:
                dup = True
        if not dup:
            out[n] = phi
            n += 1
    return n


@jit
def _eliminate(L: Floats, Rr: Floats, slack: float, phis: Floats, out: Floats, ts: Floats, f: Floats) -> int:
    """The (θ1, θ3) of L·(1, cos θ1, sin θ1) = Rr·(1, cos θ3, sin θ3) into ``out[:, 0]``, ``out[:, 2]``.

    An ``out`` of 9 or more columns also receives (cos θ1, sin θ1) in columns 3–4 and
    (cos θ3, sin θ3) in columns 7–8 (the layout of :func:`three_circles_cs`).

    The block with the larger determinant is solved for its unit vector (linear in the other
    angle's), and |u|² = 1 is a trigonometric polynomial of degree 2 (:func:`trig2_roots`).
    Returns the root count (0 when that block's determinant is exactly 0).
    """
    detA = L[0, 1] * L[1, 2] - L[0, 2] * L[1, 1]
    detB = Rr[0, 1] * Rr[1, 2] - Rr[0, 2] * Rr[1, 1]
    # Solve the better-conditioned block: u_other = M u_root + m.
    if abs(detB) >= abs(detA):
        if detB == 0.0:
            return 0
        keep, other, det, first = L, Rr, detB, True
    else:
        keep, other, det, first = Rr, L, detA, False
    g0, g1 = keep[0, 0] - other[0, 0], keep[1, 0] - other[1, 0]
    # other_cs · u_o = keep_cs · u_r + g  →  u_o = inv(other_cs) (keep_cs u_r + g).
    i00, i01, i10, i11 = other[1, 2] / det, -other[0, 2] / det, -other[1, 1] / det, other[0, 1] / det
    M00 = i00 * keep[0, 1] + i01 * keep[1, 1]
    M01 = i00 * keep[0, 2] + i01 * keep[1, 2]
    M10 = i10 * keep[0, 1] + i11 * keep[1, 1]
    M11 = i10 * keep[0, 2] + i11 * keep[1, 2]
    m0, m1 = i00 * g0 + i01 * g1, i10 * g0 + i11 * g1
    Q00, Q01, Q11 = M00 * M00 + M10 * M10, M00 * M01 + M10 * M11, M01 * M01 + M11 * M11
    f[0] = 0.5 * (Q00 + Q11) + m0 * m0 + m1 * m1 - 1.0
    f[1] = 2.0 * (M00 * m0 + M10 * m1)
    f[2] = 2.0 * (M01 * m0 + M11 * m1)
    f[3] = 0.5 * (Q00 - Q11)
    f[4] = Q01
    count = trig2_roots(f, slack, phis, ts)
    cs = out.shape[1] >= 9
    for i in range(count):
        cr, sr = math.cos(phis[i]), math.sin(phis[i])
        uo0, uo1 = M00 * cr + M01 * sr + m0, M10 * cr + M11 * sr + m1
        to = math.atan2(uo1, uo0)
        if first:
            out[i, 0], out[i, 2] = phis[i], to
        else:
            out[i, 0], out[i, 2] = to, phis[i]
        if cs:  # the layout of :func:`three_circles_cs`
            size = math.sqrt(uo0 * uo0 + uo1 * uo1)
            co, so = (uo0 / size, uo1 / size) if size > 0.0 else (1.0, 0.0)
            a, b = (3, 7) if first else (7, 3)
            out[i, a], out[i, a + 1], out[i, b], out[i, b + 1] = cr, sr, co, so
    return count


@jit
def _middle_angle(
    k1: Floats, k2: Floats, k3: Floats, d1: Floats, v1: Floats, d3: Floats, v3: Floats, t1: float, t3: float
) -> tuple[float, bool]:
    """θ2 of subproblem 5 by subproblem 1: R(k₂, θ2)(d₃ + R(k₃, θ3) v₃) ∥ d₁ + R(k₁, −θ1) v₁.

    Returns ``(θ2, free)``: free (θ2 = 0) where either side lies on axis 2.
    """
    t2, _, _, free = _middle_angle_cs(
        k1, k2, k3, d1, v1, d3, v3, math.cos(t1), math.sin(t1), math.cos(t3), math.sin(t3)
    )
    return t2, free


@jit
def _middle_angle_cs(
    k1: Floats,
    k2: Floats,
    k3: Floats,
    d1: Floats,
    v1: Floats,
    d3: Floats,
    v3: Floats,
    c1: float,
    s1: float,
    c3: float,
    s3: float,
) -> tuple[float, float, float, bool]:
    """:func:`_middle_angle` from (cos, sin) of θ1 and θ3; returns ``(θ2, cos θ2, sin θ2, free)``."""
    a0, a1, a2 = rotate_cs(k3, c3, s3, v3[0], v3[1], v3[2])
    a0, a1, a2 = a0 + d3[0], a1 + d3[1], a2 + d3[2]
    b0, b1, b2 = rotate_cs(k1, c1, -s1, v1[0], v1[1], v1[2])
    b0, b1, b2 = b0 + d1[0], b1 + d1[1], b2 + d1[2]
    ak, bk = a0 * k2[0] + a1 * k2[1] + a2 * k2[2], b0 * k2[0] + b1 * k2[1] + b2 * k2[2]
    size = math.sqrt((a0 * a0 + a1 * a1 + a2 * a2) * (b0 * b0 + b1 * b1 + b2 * b2))
    a0, a1, a2 = a0 - ak * k2[0], a1 - ak * k2[1], a2 - ak * k2[2]
    b0, b1, b2 = b0 - bk * k2[0], b1 - bk * k2[1], b2 - bk * k2[2]
    cx, cy, cz = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    y = k2[0] * cx + k2[1] * cy + k2[2] * cz
    x = a0 * b0 + a1 * b1 + a2 * b2
    h = math.hypot(x, y)
    if h <= 1e-14 * size:
        return 0.0, 1.0, 0.0, True
    return math.atan2(y, x), x / h, y / h, False


@jit
def three_circles(
    k1: Floats,
    k2: Floats,
    k3: Floats,
    d1: Floats,
    v1: Floats,
    d3: Floats,
    v3: Floats,
    row: float,
    out: Floats,
    work: Floats,
) -> int:
    """Subproblem 5, three circles: d₁ + R(k₁, −θ1) v₁ = R(k₂, θ2)(d₃ + R(k₃, θ3) v₃).

    Both sides are one point, so their components along k₂ and their squared lengths (divided by
    ``row`` [length], to balance the two equations) agree whatever θ2: two equations linear in
    (cos θ1, sin θ1) and (cos θ3, sin θ3), solved by :func:`_eliminate`; θ2 follows by
    subproblem 1. No residual check (the 1-D search polishes its candidates on the whole arm).

    Args:
        k1: ``(3,)`` unit axis of θ1 (turned by −θ1).
        k2: ``(3,)`` unit axis of θ2.
        k3: ``(3,)`` unit axis of θ3.
        d1: ``(3,)`` offset on the left.
        v1: ``(3,)`` vector turned by −θ1.
        d3: ``(3,)`` offset on the right, turned by θ2.
        v3: ``(3,)`` vector turned by θ3, then θ2.
        row: Length scale [m] of the second equation.
        out: ``(4, ≥3)`` receives (θ1, θ2, θ3) per root in its first three columns.
        work: ``(7, 5)`` scratch.

    Returns:
        The number of roots (≤ 4).
    """
    roots = np.empty((4, 9))
    count = three_circles_cs(k1, k2, k3, d1, v1, d3, v3, row, roots, work)
    for i in range(count):
        out[i, 0], out[i, 1], out[i, 2] = roots[i, 0], roots[i, 1], roots[i, 2]
    return count


@jit
def three_circles_cs(
    k1: Floats,
    k2: Floats,
    k3: Floats,
    d1: Floats,
    v1: Floats,
    d3: Floats,
    v3: Floats,
    row: float,
    out: Floats,
    work: Floats,
) -> int:
    """:func:`three_circles` with the cosines and sines of the roots too (no trigonometric calls for them).

    The 1-D search evaluates subproblem 5 hundreds of times per pose and then rotates by every
    root's angles: their (cos, sin) come out of the elimination and of subproblem 1 at no cost.

    Args:
        k1: ``(3,)`` unit axis of θ1 (turned by −θ1).
        k2: ``(3,)`` unit axis of θ2.
        k3: ``(3,)`` unit axis of θ3.
        d1: ``(3,)`` offset on the left.
        v1: ``(3,)`` vector turned by −θ1.
        d3: ``(3,)`` offset on the right, turned by θ2.
        v3: ``(3,)`` vector turned by θ3, then θ2.
        row: Length scale [m] of the second equation.
        out: ``(4, ≥9)`` receives, per root, (θ1, θ2, θ3, cos θ1, sin θ1, cos θ2, sin θ2, cos θ3,
            sin θ3) in its first nine columns.
        work: ``(7, 5)`` scratch.

    Returns:
        The number of roots (≤ 4).
    """
    L, Rr = work[0:2, :3], work[2:4, :3]
    circle_sides(k1, d1, v1, k2, -1.0, row, L)  # d₁ + R(k₁, −θ1) v₁
    circle_sides(k3, d3, v3, k2, 1.0, row, Rr)  # d₃ + R(k₃, θ3) v₃
    count = _eliminate(L, Rr, SEARCH_SLACK, work[5], out, work[6], work[4])
    for i in range(count):
        t2, c2, s2, _ = _middle_angle_cs(
            k1, k2, k3, d1, v1, d3, v3, out[i, 3], out[i, 4], out[i, 7], out[i, 8]
        )
        out[i, 1], out[i, 5], out[i, 6] = t2, c2, s2
    return count


@jit
def _rank_one_pair(L: Floats, Rr: Floats, out: Floats, miss: float) -> int:
    """The roots when the θ3 block has rank ≤ 1: up to 2 × 2 roots (θ1, θ3) into ``out``.

    With w a left null vector of the θ3 block, wᵀ(θ1 block)(cos θ1, sin θ1) = wᵀg is one
    equation a cos θ1 + b sin θ1 = c (two roots); each leaves the θ3 block's larger row.
    An equation out of reach by at most ``miss`` (≥ 0, the units of the equations) gives its
    clamped (double) root as a seed, for refinement on a true chain the idealised one stands for.
    """
    big = 0 if Rr[0, 1] ** 2 + Rr[0, 2] ** 2 >= Rr[1, 1] ** 2 + Rr[1, 2] ** 2 else 1
    r0, r1 = Rr[big, 1], Rr[big, 2]
    if r0 == 0.0 and r1 == 0.0:
        return 0
    # w ⟂ the θ3 block's rows: w = (−(row 1 · r), row 0 · r) up to sign, normalised.
    w0 = Rr[1, 1] * r0 + Rr[1, 2] * r1
    w1 = -(Rr[0, 1] * r0 + Rr[0, 2] * r1)
    wn = math.hypot(w0, w1)
    w0, w1 = w0 / wn, w1 / wn
    a = w0 * L[0, 1] + w1 * L[1, 1]
    b = w0 * L[0, 2] + w1 * L[1, 2]
    c = w0 * (Rr[0, 0] - L[0, 0]) + w1 * (Rr[1, 0] - L[1, 0])
    n = 0
    r = math.hypot(a, b)
    if r == 0.0 or abs(c) > r * (1.0 + 1e-12) + miss:
        return 0
    phi, half = math.atan2(b, a), math.acos(max(-1.0, min(1.0, c / r)))
    rr = math.hypot(r0, r1)
    for s1 in range(2):
        t1 = phi + half if s1 == 0 else phi - half
        if s1 == 1 and half == 0.0:
            break
        # L₀ + L u₁ = Rr₀ + Rr u₃ along the larger row: r·u₃ = h.
        h = L[big, 0] + L[big, 1] * math.cos(t1) + L[big, 2] * math.sin(t1) - Rr[big, 0]
        if abs(h) > rr * (1.0 + 1e-12) + miss:
            continue
        psi, half3 = math.atan2(r1, r0), math.acos(max(-1.0, min(1.0, h / rr)))
        for s3 in range(2):
            if s3 == 1 and half3 == 0.0:
                break
            out[n, 0] = wrap_angle(t1)
            out[n, 2] = wrap_angle(psi + half3 if s3 == 0 else psi - half3)
            n += 1
    return n


@jit
def _pair_residual(
    L: Floats, Rr: Floats, t1: float, t3: float
) -> tuple[float, float, float, float, float, float]:
    """Residuals (e₀, e₁) of the two equations of subproblem 5 at (θ1, θ3) and their Jacobian."""
    c1, s1, c3, s3 = math.cos(t1), math.sin(t1), math.cos(t3), math.sin(t3)
    e0 = L[0, 0] + L[0, 1] * c1 + L[0, 2] * s1 - Rr[0, 0] - Rr[0, 1] * c3 - Rr[0, 2] * s3
    e1 = L[1, 0] + L[1, 1] * c1 + L[1, 2] * s1 - Rr[1, 0] - Rr[1, 1] * c3 - Rr[1, 2] * s3
    return (
        e0,
        e1,
        -L[0, 1] * s1 + L[0, 2] * c1,
        Rr[0, 1] * s3 - Rr[0, 2] * c3,
        -L[1, 1] * s1 + L[1, 2] * c1,
        Rr[1, 1] * s3 - Rr[1, 2] * c3,
    )


@jit
def three_circles_checked(
    k1: Floats,
    k2: Floats,
    k3: Floats,
    d1: Floats,
    v1: Floats,
    d3: Floats,
    v3: Floats,
    row: float,
    tol: float,
    miss: float,
    out: Floats,
    ok: NDArray[np.bool_],
    singular: NDArray[np.bool_],
    work: Floats,
) -> int:
    """Subproblem 5 for a closed form: :func:`three_circles` with every root polished and checked.

    Each root is polished by Newton steps on both equations at once and kept when both residuals
    are within ``tol``; roots that agree to
    1e-9 rad are one (double) root. Where either 2 × 2 block has rank ≤ 1 (axes 2 and 3
    parallel, or axes 1 and 2: a humanoid leg's hip, knee and ankle pitch; both at once in a
    PUMA), the equations decouple (:func:`_rank_one_pair`).
    A root is flagged singular at a tangency (the two equations' Jacobian nearly singular, or a
    merged double root) or where θ2 is free (θ2 = 0 taken). The kept roots come first, in order
    of θ1.

    Args:
        k1: As for :func:`three_circles` (``k1`` … ``v3``, ``row``).
        k2: Unit axis of θ2.
        k3: Unit axis of θ3.
        d1: Offset on the left.
        v1: Vector turned by −θ1.
        d3: Offset on the right.
        v3: Vector turned by θ3, then θ2.
        row: Length scale [m] of the second equation.
        tol: Largest residual [m] of the two equations (the squared length divided by ``row``)
            for a root to count.
        miss: How far [m] (≥ 0) a rank-one decoupled equation may be out of reach and still
            give its clamped root, then kept with a residual up to ``tol + miss`` and flagged
            singular: 0 on exact geometry; on idealised axes the seeds the refinement on the
            true chain needs near a singularity (where the true roots may exist and the
            idealised ones just not).
        out: ``(4, 3)`` receives (θ1, θ2, θ3) per root.
        ok: ``(4,)`` receives whether each slot holds a root.
        singular: ``(4,)`` receives the singular flags.
        work: ``(11, 5)`` scratch.

    Returns:
        The number of roots kept (≤ 4).
    """
    L, Rr = work[0:2, :3], work[2:4, :3]
    circle_sides(k1, d1, v1, k2, -1.0, row, L)
    circle_sides(k3, d3, v3, k2, 1.0, row, Rr)
    detA = L[0, 1] * L[1, 2] - L[0, 2] * L[1, 1]
    detB = Rr[0, 1] * Rr[1, 2] - Rr[0, 2] * Rr[1, 1]
    size = 0.0
    for i in range(2):
        for j in range(1, 3):
            size = max(size, abs(L[i, j]), abs(Rr[i, j]))
    roots = work[7:11]  # (θ1, unused, θ3, singular flag as 0/1) per root
    if abs(detB) <= _RANK * size * size:
        count = _rank_one_pair(L, Rr, roots, miss)
    elif abs(detA) <= _RANK * size * size:
        # The θ1 block has rank one (axes 1 and 2 parallel): the same decoupling with the sides
        # exchanged (θ3 from the null direction of the θ1 block, then θ1), columns swapped back.
        count = _rank_one_pair(Rr, L, roots, miss)
        for i in range(count):
            roots[i, 0], roots[i, 2] = roots[i, 2], roots[i, 0]
    else:
        # Eliminating a rank-deficient block would leave the other angle's roots double and
        # lose half of them: the rank-one decoupling above takes those cases.
        count = _eliminate(L, Rr, CLOSED_SLACK, work[5], roots, work[6], work[4])
    n = 0
    for i in range(count):
        t1, t3 = roots[i, 0], roots[i, 2]
        for _ in range(_POLISH):
            e0, e1, j00, j01, j10, j11 = _pair_residual(L, Rr, t1, t3)
            det = j00 * j11 - j01 * j10
            if abs(det) <= 1e-14 * size * size:
                break
            t1 -= max(-0.1, min(0.1, (j11 * e0 - j01 * e1) / det))
            t3 -= max(-0.1, min(0.1, (j00 * e1 - j10 * e0) / det))
        e0, e1, j00, j01, j10, j11 = _pair_residual(L, Rr, t1, t3)
        if not (abs(e0) <= tol + miss and abs(e1) <= tol + miss):
            continue
        t1, t3 = wrap_angle(t1), wrap_angle(t3)
        tangent = abs(j00 * j11 - j01 * j10) <= _TANGENT * size * size or max(abs(e0), abs(e1)) > tol
        same = -1
        for j in range(n):
            if (
                abs(wrap_angle(roots[j, 0] - t1)) <= _SAME_ROOT
                and abs(wrap_angle(roots[j, 2] - t3)) <= _SAME_ROOT
            ):
                same = j
        if same >= 0:
            roots[same, 3] = 1.0
            continue
        roots[n, 0], roots[n, 2] = t1, t3
        roots[n, 3] = 1.0 if tangent else 0.0
        n += 1
    # Kept roots in order of θ1 (insertion sort of at most four rows).
    for i in range(1, n):
        j = i
        while j > 0 and roots[j - 1, 0] > roots[j, 0]:
            for col in range(4):
                roots[j - 1, col], roots[j, col] = roots[j, col], roots[j - 1, col]
            j -= 1
    for i in range(4):
        if i < n:
            t2, free = _middle_angle(k1, k2, k3, d1, v1, d3, v3, roots[i, 0], roots[i, 2])
            out[i, 0], out[i, 1], out[i, 2] = roots[i, 0], t2, roots[i, 2]
            ok[i] = True
            singular[i] = roots[i, 3] != 0.0 or free
        else:
            out[i, 0], out[i, 1], out[i, 2] = 0.0, 0.0, 0.0
            ok[i] = False
            singular[i] = False
    return n


@jit
def _turn(k: Floats, p0: float, p1: float, p2: float, q0: float, q1: float, q2: float) -> tuple[float, bool]:
    """Subproblem 1: θ with R(k, θ) p ∥ q (components normal to k); free (θ = 0) where one vanishes."""
    y = k[0] * (p1 * q2 - p2 * q1) + k[1] * (p2 * q0 - p0 * q2) + k[2] * (p0 * q1 - p1 * q0)
    kp = k[0] * p0 + k[1] * p1 + k[2] * p2
    kq = k[0] * q0 + k[1] * q1 + k[2] * q2
    x = p0 * q0 + p1 * q1 + p2 * q2 - kp * kq
    scale = math.sqrt((p0 * p0 + p1 * p1 + p2 * p2) * (q0 * q0 + q1 * q1 + q2 * q2))
    if math.hypot(x, y) <= 1e-14 * max(scale, 1e-300):
        return 0.0, True
    return math.atan2(y, x), False


@jit
def three_axes_orientation(
    k1: Floats,
    k2: Floats,
    k3: Floats,
    R: Floats,
    ref1: float,
    ref3: float,
    out: Floats,
    flags: NDArray[np.bool_],
) -> None:
    """Three revolute joints on axes through one point: R(k₁, θ1) R(k₂, θ2) R(k₃, θ3) = R.

    Subproblem 2 takes k₃ to R k₃ about k₁, k₂: z = R(k₂, θ2) k₃ = α k₁ + β k₂ ± γ (k₁ × k₂)
    with α, β from k₁·z = k₁·(R k₃), k₂·z = k₂·k₃ and γ² from ‖z‖ = 1 (two branches, γ ≥ 0
    first); subproblem 1 gives θ2 and θ1, then θ3 from a direction e normal to k₃.

    Args:
        k1: ``(3,)`` unit axis of θ1 (k₁, k₂ not parallel; so are k₂, k₃).
        k2: ``(3,)`` unit axis of θ2.
        k3: ``(3,)`` unit axis of θ3.
        R: ``(3, 3)`` the rotation.
        ref1: θ1 [rad] taken where it is free (k₃ turned onto k₁: only θ1 + θ3 is fixed).
        ref3: θ3 taken where it is free.
        out: ``(2, 3)`` receives (θ1, θ2, θ3) per branch.
        flags: ``(2, 2)`` receives per branch (ok, singular): ok where the cones meet
            (γ² ≥ −1e-12); a near-tangency (|γ²| ≤ 1e-12) or a free angle is singular, and a
            double root (γ² ≤ 1e-15) is reported in branch 0 only.
    """
    q0 = R[0, 0] * k3[0] + R[0, 1] * k3[1] + R[0, 2] * k3[2]
    q1 = R[1, 0] * k3[0] + R[1, 1] * k3[1] + R[1, 2] * k3[2]
    q2 = R[2, 0] * k3[0] + R[2, 1] * k3[1] + R[2, 2] * k3[2]
    k12 = k1[0] * k2[0] + k1[1] * k2[1] + k1[2] * k2[2]
    den = 1.0 - k12 * k12
    a1 = k1[0] * q0 + k1[1] * q1 + k1[2] * q2
    a2 = k2[0] * k3[0] + k2[1] * k3[1] + k2[2] * k3[2]
    alpha = (a1 - k12 * a2) / den
    beta = (a2 - k12 * a1) / den
    g2 = (1.0 - alpha * alpha - beta * beta - 2.0 * k12 * alpha * beta) / den
    tol = 1e-12
    near = g2 <= tol
    double = g2 <= tol * MERGE
    g = math.sqrt(max(g2, 0.0))
    n0 = k1[1] * k2[2] - k1[2] * k2[1]
    n1 = k1[2] * k2[0] - k1[0] * k2[2]
    n2 = k1[0] * k2[1] - k1[1] * k2[0]
    # k₃ turned onto k₁'s line: θ1 is free (only θ1 + θ3 counts).
    t0, t1_, t2_ = k1[1] * q2 - k1[2] * q1, k1[2] * q0 - k1[0] * q2, k1[0] * q1 - k1[1] * q0
    aligned = math.sqrt(t0 * t0 + t1_ * t1_ + t2_ * t2_) <= 1e-12
    # e: a unit direction normal to k₃ (from the basis vector k₃ is least along).
    a0, a1_, a2_ = abs(k3[0]), abs(k3[1]), abs(k3[2])
    h = 0 if a0 <= a1_ and a0 <= a2_ else (1 if a1_ <= a2_ else 2)
    e0, e1, e2 = -k3[h] * k3[0], -k3[h] * k3[1], -k3[h] * k3[2]
    if h == 0:
        e0 += 1.0
    elif h == 1:
        e1 += 1.0
    else:
        e2 += 1.0
    en = math.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
    e0, e1, e2 = e0 / en, e1 / en, e2 / en
    r0 = R[0, 0] * e0 + R[0, 1] * e1 + R[0, 2] * e2
    r1 = R[1, 0] * e0 + R[1, 1] * e1 + R[1, 2] * e2
    r2 = R[2, 0] * e0 + R[2, 1] * e1 + R[2, 2] * e2
    for b in range(2):
        sign = 1.0 if b == 0 else -1.0
        z0 = alpha * k1[0] + beta * k2[0] + sign * g * n0
        z1 = alpha * k1[1] + beta * k2[1] + sign * g * n1
        z2 = alpha * k1[2] + beta * k2[2] + sign * g * n2
        t2, f2 = _turn(k2, k3[0], k3[1], k3[2], z0, z1, z2)
        t1, f1 = _turn(k1, z0, z1, z2, q0, q1, q2)
        if (f1 or f2) and aligned:
            t1 = ref1
        w0, w1, w2 = rotate_vector(k1, -t1, r0, r1, r2)
        w0, w1, w2 = rotate_vector(k2, -t2, w0, w1, w2)
        t3, f3 = _turn(k3, e0, e1, e2, w0, w1, w2)
        if f3:
            t3 = ref3
        out[b, 0], out[b, 1], out[b, 2] = t1, t2, t3
        flags[b, 0] = g2 >= -tol and (b == 0 or not double)
        flags[b, 1] = near or f1 or f2 or f3
