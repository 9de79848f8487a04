"""Compiled branch trees of the closed-form families, with the forward-kinematics check of every leaf.

A closed-form solver is a *branch tree*: each ± choice of a quadratic-like step (shoulder,
elbow, wrist) is one level, so a 6R arm has 2³ = 8 leaves, written in slot order (level 0
varying slowest). Each family below is one function that takes its precomputed constants and
one target pose and writes every leaf: per joint (cos θ, sin θ) for a revolute joint or
(d, 0) for a prismatic one, whether the leaf has a root (``ok``) and whether it is singular (a
near-double root or a free joint, which then takes the reference angle). The derivations are in
the solver modules that prepare the constants (``robokin.ik.analytic._ur``, ``_spherical``,
``_planar``, ``_families``; the decoupled tree itself is in :mod:`._decoupled`); the
subproblems are :mod:`._subproblems`.

:func:`solve` runs one family's tree on each of N targets and then checks every leaf: its joint
values θ = atan2(sin, cos) in (−π, π] and the position and rotation errors
‖p − p_target‖ [m], ‖R − R_target‖_F of its pose on the true chain (:func:`._poe.tip_pose`). One
target is the batch of one.

Constants are one flat ``float64`` array ``c``; rigid maps x ↦ R x + p in it are 12 entries,
R row-major then p (:data:`._closed_form_codes.MAP`), referred to by their offset.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from . import (
    _decoupled,  # its module, not its names: _decoupled imports this module too
    _refine,
)
from ._closed_form_codes import (
    DECOUPLED,
    HEADER,
    MAP,
    P_ANGLE,
    P_BOUNDS,
    P_FAMILY,
    P_FIRST,
    P_LEAVES,
    P_LIMITS,
    P_MODE,
    P_N,
    P_PITCH,
    P_POSE,
    P_REACH,
    P_REFINE,
    P_REVOLUTE,
    P_SHARP,
    P_STEPS,
    PLANAR_2R,
    PUMA_ELBOW,
    PUMA_SHOULDER,
    STANFORD,
    TWO_AXES,
    UR,
)
from ._jit import jit
from ._poe import advance_by
from ._subproblems import angle, branch, root, root_branch, trig, two_axes, two_axes_branch, unit

__all__ = [
    "check",
    "is_pose",
    "nearest_rows",
    "pick_nearest",
    "pose_residual",
    "solve",
    "solve_one",
    "wrap",
    "wrap_rows",
]

Floats = NDArray[np.float64]
Bools = NDArray[np.bool_]

# ---------------------------------------------------------------------------------- rigid maps


@jit(inline=True)
def _point(m: Floats, o: int, x: float, y: float, z: float) -> tuple[float, float, float]:
    """R v + p of the map at ``m[o:o + 12]``."""
    return (
        m[o] * x + m[o + 1] * y + m[o + 2] * z + m[o + 9],
        m[o + 3] * x + m[o + 4] * y + m[o + 5] * z + m[o + 10],
        m[o + 6] * x + m[o + 7] * y + m[o + 8] * z + m[o + 11],
    )


@jit(inline=True)
def _vector(m: Floats, o: int, x: float, y: float, z: float) -> tuple[float, float, float]:
    """R v."""
    return (
        m[o] * x + m[o + 1] * y + m[o + 2] * z,
        m[o + 3] * x + m[o + 4] * y + m[o + 5] * z,
        m[o + 6] * x + m[o + 7] * y + m[o + 8] * z,
    )


@jit(inline=True)
def _inverse_vector(m: Floats, o: int, x: float, y: float, z: float) -> tuple[float, float, float]:
    """Rᵀ v."""
    return (
        m[o] * x + m[o + 3] * y + m[o + 6] * z,
        m[o + 1] * x + m[o + 4] * y + m[o + 7] * z,
        m[o + 2] * x + m[o + 5] * y + m[o + 8] * z,
    )


@jit(inline=True)
def _unturn_point(
    m: Floats, o: int, c: float, s: float, x: float, y: float, z: float
) -> tuple[float, float, float]:
    """R Rz(−θ) v + p."""
    return _point(m, o, c * x + s * y, c * y - s * x, z)


@jit(inline=True)
def _unturn_vector(
    m: Floats, o: int, c: float, s: float, x: float, y: float, z: float
) -> tuple[float, float, float]:
    """R Rz(−θ) v."""
    return _vector(m, o, c * x + s * y, c * y - s * x, z)


@jit(inline=True)
def _compose(a: Floats, oa: int, b: Floats, ob: int, out: Floats) -> None:
    """``out[:12]`` = the map a ∘ b (b first): R = R_a R_b, p = R_a p_b + p_a."""
    for i in range(3):
        for j in range(3):
            out[3 * i + j] = (
                a[oa + 3 * i] * b[ob + j]
                + a[oa + 3 * i + 1] * b[ob + 3 + j]
                + a[oa + 3 * i + 2] * b[ob + 6 + j]
            )
    x, y, z = b[ob + 9], b[ob + 10], b[ob + 11]
    for i in range(3):
        out[9 + i] = a[oa + 3 * i] * x + a[oa + 3 * i + 1] * y + a[oa + 3 * i + 2] * z + a[oa + 9 + i]


@jit(inline=True)
def _target(T: Floats, out: Floats) -> None:
    """``out[:12]`` = the pose ``T`` ``(4, 4)`` as a map."""
    for i in range(3):
        for j in range(3):
            out[3 * i + j] = T[i, j]
        out[9 + i] = T[i, 3]


@jit
def is_pose(T: Floats, tolerance: float) -> bool:
    """Whether ``T`` ``(4, 4)`` is finite and a rigid transform within ``tolerance``.

    The checks of ``robokin._validate.transform_single``, in the same order of operations (so
    both give the same verdict): every entry finite, the columns of R orthonormal and the bottom
    row (0, 0, 0, 1) within ``tolerance`` entry-wise, det R ≥ 0.
    """
    total = 0.0
    for i in range(4):
        for j in range(4):
            total += T[i, j]
    if not math.isfinite(total):
        return False
    gram = 0.0
    for a in range(3):
        for b in range(a, 3):
            dot = T[0, a] * T[0, b] + T[1, a] * T[1, b] + T[2, a] * T[2, b]
            gram = max(gram, abs(dot - 1.0) if a == b else abs(dot))
    bottom = max(abs(T[3, 0]), abs(T[3, 1]), abs(T[3, 2]), abs(T[3, 3] - 1.0))
    det = (
        T[0, 0] * (T[1, 1] * T[2, 2] - T[1, 2] * T[2, 1])
        - T[0, 1] * (T[1, 0] * T[2, 2] - T[1, 2] * T[2, 0])
        + T[0, 2] * (T[1, 0] * T[2, 1] - T[1, 1] * T[2, 0])
    )
    return gram <= tolerance and bottom <= tolerance and det >= 0.0


@jit(inline=True)
def _linear(c: Floats, o: int, cos: float, sin: float) -> tuple[float, float, float]:
    """Cos θ · A + sin θ · B + C from the 9 constants ``c[o:o + 9]`` = A, B, C (see ``_frames.swing``)."""
    return (
        cos * c[o] + sin * c[o + 3] + c[o + 6],
        cos * c[o + 1] + sin * c[o + 4] + c[o + 7],
        cos * c[o + 2] + sin * c[o + 5] + c[o + 8],
    )


# ---------------------------------------------------------------------------------- the families


@jit
def _wrist(
    c: Floats,
    o: int,
    ya: tuple[float, float, float],
    yb: tuple[float, float, float],
    ref: Floats,
    reach: float,
    slot: int,
    head: tuple[float, float, float, float, float, float],
    ok: bool,
    singular: bool,
    values: Floats,
    oks: Bools,
    flags: Bools,
) -> None:
    """Joints 4, 5, 6 about axes through the wrist centre, R₄R₅R₆ = R_w: leaves ``slot``, ``slot + 1``.

    Works in the axis frames F4, F5, F6 (common origin W). ``ya``, ``yb`` are R_w applied to axis
    6 and to F6's x-axis e, in F4: subproblem 2 on the direction of axis 6 gives θ4, θ5
    (*wrist-noflip*/*wrist-flip*), then θ6 is the angle taking e to R₅ᵀR₄ᵀR_w e. ``head`` holds
    the (cos, sin) or (d, 0) pairs of joints 1–3, ``ok`` and ``singular`` their flags.
    """
    tol = c[o + 6 + 3 + TWO_AXES + 15]
    sp2 = o + 9
    prepared = two_axes(c, sp2, c[o + 6], c[o + 7], c[o + 8], ya[0], ya[1], ya[2], 1.0, tol, reach)
    t = o + 9 + TWO_AXES  # F4 → F5 (9 entries), then two rows of F5 → F6 (6)
    x0, x1, x2 = yb
    for k in range(2):
        c4, s4, c5, s5, okw, singw = two_axes_branch(
            c, sp2, prepared, k, tol, ref[3, 0], ref[3, 1], ref[4, 0], ref[4, 1]
        )
        # y = R₅ᵀR₄ᵀ yb: turn back about axis 4, map F4 → F5, turn back about axis 5, map F5 → F6.
        w0 = c4 * x0 + s4 * x1
        w1 = c4 * x1 - s4 * x0
        v0 = c[t] * w0 + c[t + 1] * w1 + c[t + 2] * x2
        v1 = c[t + 3] * w0 + c[t + 4] * w1 + c[t + 5] * x2
        v2 = c[t + 6] * w0 + c[t + 7] * w1 + c[t + 8] * x2
        w0 = c5 * v0 + s5 * v1
        w1 = c5 * v1 - s5 * v0
        c6, s6, free = unit(
            c[t + 9] * w0 + c[t + 10] * w1 + c[t + 11] * v2,
            c[t + 12] * w0 + c[t + 13] * w1 + c[t + 14] * v2,
            tol,
            ref[5, 0],
            ref[5, 1],
        )
        row = values[slot + k]
        for j in range(6):
            row[j] = head[j]
        row[6] = c4
        row[7] = s4
        row[8] = c5
        row[9] = s5
        row[10] = c6
        row[11] = s6
        oks[slot + k] = ok and okw
        flags[slot + k] = singular or singw or free


@jit(inline=True)
def _wrist_directions(
    c: Floats, o: int, t1: Floats
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """R_target Mᵣᵀ applied to axis 6 and to F6's x-axis, through the map ``t1``."""
    return _vector(t1, 0, c[o], c[o + 1], c[o + 2]), _vector(t1, 0, c[o + 3], c[o + 4], c[o + 5])


@jit
def _puma_elbow(
    c: Floats, T: Floats, ref: Floats, reach: float, values: Floats, oks: Bools, flags: Bools
) -> None:
    """PUMA-type arm with axes 2 ∥ 3 (``_spherical.PumaType``, mode "elbow").

    Constants: maps F1⁻¹ (0), F1 → F2 (12), F2 → F4 (24); the wrist centre in tip axes (36),
    R₃W in F2 as swing constants (39), the elbow's a, b, k, tol (48), the plane of θ1 b (52),
    its offset and tolerance (55, 56), g₃ (57), tol_turn (58), the wrist (59).
    """
    t1 = np.empty(MAP)
    _target(T, t1)
    tc = np.empty(MAP)
    _compose(c, 0, t1, 0, tc)  # the target in F1
    u0, u1, u2 = _point(tc, 0, c[36], c[37], c[38])  # the target wrist centre
    ya, yb = _wrist_directions(c, 59, tc)
    a, b, k, tol3 = c[48], c[49], c[50], c[51]
    bx, by, bz = c[52], c[53], c[54]
    g3, tol_turn = c[57], c[58]
    shoulder = trig(bx * u0 + by * u1, bx * u1 - by * u0, c[55] - bz * u2, c[56], reach, ref[0, 0], ref[0, 1])
    for i1 in range(2):
        c1, s1, ok1, sing1 = branch(shoulder, i1)
        v0, v1, v2 = _unturn_point(c, 12, c1, s1, u0, u1, u2)  # the wrist centre from axis 2, in F2
        ya1 = _unturn_vector(c, 12, c1, s1, ya[0], ya[1], ya[2])  # R₁ᵀ applied to R_w's columns
        yb1 = _unturn_vector(c, 12, c1, s1, yb[0], yb[1], yb[2])
        elbow = trig(a, b, k - 0.5 * (v0 * v0 + v1 * v1 + v2 * v2), tol3, reach, ref[2, 0], ref[2, 1])
        for i3 in range(2):
            c3, s3, ok3, sing3 = branch(elbow, i3)
            w = _linear(c, 39, c3, s3)
            c2, s2, free2 = angle(w[0], w[1], v0, v1, tol_turn, ref[1, 0], ref[1, 1])
            # R₃ᵀR₂ᵀ applied to R_w's columns (given in F2), then the wrist.
            c23 = c2 * c3 - g3 * s2 * s3
            s23 = s2 * c3 + g3 * c2 * s3
            ya3 = _unturn_vector(c, 24, c23, s23, ya1[0], ya1[1], ya1[2])
            yb3 = _unturn_vector(c, 24, c23, s23, yb1[0], yb1[1], yb1[2])
            head = (c1, s1, c2, s2, c3, s3)
            _wrist(
                c,
                59,
                ya3,
                yb3,
                ref,
                reach,
                4 * i1 + 2 * i3,
                head,
                ok1 and ok3,
                sing1 or sing3 or free2,
                values,
                oks,
                flags,
            )


@jit
def _puma_shoulder(
    c: Floats, T: Floats, ref: Floats, reach: float, values: Floats, oks: Bools, flags: Bools
) -> None:
    """PUMA-type arm with axes 1, 2 meeting (``_spherical.PumaType``, mode "shoulder"; elbow outer).

    Constants: maps F1⁻¹ (0), F1 → F2 (12), F2 → F3 (24), F3 → F4 (36); the wrist centre in tip
    axes (48), R₃W in F2 (51), the elbow's a, b, k, tol (60), subproblem 2 about axes 1, 2 (64),
    tol_turn (71), the wrist (72).
    """
    t1 = np.empty(MAP)
    _target(T, t1)
    tc = np.empty(MAP)
    _compose(c, 0, t1, 0, tc)
    u0, u1, u2 = _point(tc, 0, c[48], c[49], c[50])
    ya, yb = _wrist_directions(c, 72, tc)
    tol_turn = c[71]
    elbow = trig(
        c[60], c[61], c[62] - 0.5 * (u0 * u0 + u1 * u1 + u2 * u2), c[63], reach, ref[2, 0], ref[2, 1]
    )
    for i3 in range(2):
        c3, s3, ok3, sing3 = branch(elbow, i3)
        x0, x1, x2 = _linear(c, 51, c3, s3)
        prepared = two_axes(c, 64, x0, x1, x2, u0, u1, u2, x0 * x0 + x1 * x1 + x2 * x2, tol_turn, reach)
        for i1 in range(2):
            c1, s1, c2, s2, ok1, sing1 = two_axes_branch(
                c, 64, prepared, i1, tol_turn, ref[0, 0], ref[0, 1], ref[1, 0], ref[1, 1]
            )
            ya1 = _unturn_vector(c, 12, c1, s1, ya[0], ya[1], ya[2])
            yb1 = _unturn_vector(c, 12, c1, s1, yb[0], yb[1], yb[2])
            ya2 = _unturn_vector(c, 24, c2, s2, ya1[0], ya1[1], ya1[2])
            yb2 = _unturn_vector(c, 24, c2, s2, yb1[0], yb1[1], yb1[2])
            ya3 = _unturn_vector(c, 36, c3, s3, ya2[0], ya2[1], ya2[2])
            yb3 = _unturn_vector(c, 36, c3, s3, yb2[0], yb2[1], yb2[2])
            head = (c1, s1, c2, s2, c3, s3)
            _wrist(
                c,
                72,
                ya3,
                yb3,
                ref,
                reach,
                4 * i3 + 2 * i1,
                head,
                ok1 and ok3,
                sing1 or sing3,
                values,
                oks,
                flags,
            )


@jit
def _stanford(
    c: Floats, T: Floats, ref: Floats, reach: float, values: Floats, oks: Bools, flags: Bools
) -> None:
    """Stanford-type RRPRRR arm (``_spherical.StanfordType``; the slide outer).

    Constants: maps F1⁻¹ (0), F1 → F2 (12), F2 → F4 (24); the wrist centre in tip axes (36),
    u and v in F2 (39, 42), v·u (45), ‖u‖² (46), tol [length²] (47), subproblem 2 about axes 1, 2
    (48), the wrist (55).
    """
    t1 = np.empty(MAP)
    _target(T, t1)
    tc = np.empty(MAP)
    _compose(c, 0, t1, 0, tc)
    y0, y1, y2 = _point(tc, 0, c[36], c[37], c[38])  # the target wrist centre, from the shoulder
    ya, yb = _wrist_directions(c, 55, tc)
    vu, tol2 = c[45], c[47]
    # ‖u + d3 v‖² = ‖y‖²: d3 = −v·u ± √((v·u)² − ‖u‖² + ‖y‖²).
    slide = root(vu * vu - c[46] + (y0 * y0 + y1 * y1 + y2 * y2), tol2, reach)
    for i3 in range(2):
        m, ok3, sing3 = root_branch(slide, i3)
        d3 = m - vu
        x0 = c[39] + d3 * c[42]
        x1 = c[40] + d3 * c[43]
        x2 = c[41] + d3 * c[44]
        prepared = two_axes(c, 48, x0, x1, x2, y0, y1, y2, x0 * x0 + x1 * x1 + x2 * x2, tol2, reach)
        for i1 in range(2):
            c1, s1, c2, s2, ok1, sing1 = two_axes_branch(
                c, 48, prepared, i1, tol2, ref[0, 0], ref[0, 1], ref[1, 0], ref[1, 1]
            )
            ya1 = _unturn_vector(c, 12, c1, s1, ya[0], ya[1], ya[2])
            yb1 = _unturn_vector(c, 12, c1, s1, yb[0], yb[1], yb[2])
            ya2 = _unturn_vector(c, 24, c2, s2, ya1[0], ya1[1], ya1[2])
            yb2 = _unturn_vector(c, 24, c2, s2, yb1[0], yb1[1], yb1[2])
            head = (c1, s1, c2, s2, d3, 0.0)
            _wrist(
                c,
                55,
                ya2,
                yb2,
                ref,
                reach,
                4 * i3 + 2 * i1,
                head,
                ok3 and ok1,
                sing3 or sing1,
                values,
                oks,
                flags,
            )


@jit
def _ur_distance2(
    c: Floats,
    tip: Floats,
    c1: float,
    s1: float,
    c6: float,
    s6: float,
    p4: tuple[float, float, float],
    e2: tuple[float, float, float],
) -> tuple[float, float, float, float, float]:
    """Axis 4's point (x₀, x₁, x₂) and F2's x-axis (f₀, f₁) in F2, for θ1 and θ6 (UR step 4)."""
    x = _unturn_point(tip, 0, c6, s6, p4[0], p4[1], p4[2])
    f = _unturn_vector(tip, 0, c6, s6, e2[0], e2[1], e2[2])
    x0, x1, x2 = _unturn_point(c, 12, c1, s1, x[0], x[1], x[2])
    f0, f1, _ = _unturn_vector(c, 12, c1, s1, f[0], f[1], f[2])
    return x0, x1, x2, f0, f1


@jit
def _ur(c: Floats, T: Floats, ref: Floats, reach: float, values: Floats, oks: Bools, flags: Bools) -> None:
    """UR-type arm (``_ur.URType``; levels shoulder, wrist, elbow).

    Constants: maps F1⁻¹ (0), F1 → F2 (12), F6 → tip at home (24), tip → F6 axes (36); the wrist
    point and axis 6 in tip axes (48, 51), R₁'s plane normal b in F1 (54), its offset and tolerance
    (57, 58), θ5's a, b, k (59) and tolerance (62), swing constants of b, axis 4's point and
    F2's x-axis in F6 (63, 72, 81) and of axis 4's point in F2 (90), the elbow's a, b, k, tol
    (99), its radius (103), the axis signs g₂, g₃, g₄ (104), tol (107), tol_turn (108).
    """
    t1 = np.empty(MAP)
    _target(T, t1)
    tc = np.empty(MAP)
    _compose(c, 0, t1, 0, tc)  # the target in F1
    tip = np.empty(MAP)
    _compose(tc, 0, c, 24, tip)  # F6 at the target, in F1
    bx, by, bz = c[54], c[55], c[56]
    u0, u1, u2 = _point(tc, 0, c[48], c[49], c[50])  # the target wrist point
    y6 = _vector(tc, 0, c[51], c[52], c[53])  # R_e ω₆
    shoulder = trig(bx * u0 + by * u1, bx * u1 - by * u0, c[57] - bz * u2, c[58], reach, ref[0, 0], ref[0, 1])
    ga = bx * y6[0] + by * y6[1]
    gb = bx * y6[1] - by * y6[0]
    gc = bz * y6[2]
    a5, b5, k5, tol5 = c[59], c[60], c[61], c[62]
    a3, b3, k3, tol3, r3 = c[99], c[100], c[101], c[102], c[103]
    g2, g3, g4, tol, tol_turn = c[104], c[105], c[106], c[107], c[108]
    for i1 in range(2):
        c1, s1, ok1, sing1 = branch(shoulder, i1)
        # 2. θ5 from g = (R₁ b)·(R_e ω₆).
        wrist = trig(a5, b5, c1 * ga + s1 * gb + gc - k5, tol5, reach, ref[4, 0], ref[4, 1])
        # θ5 at its (merged) double root: the tool axis is taken as parallel to b, so θ6 is
        # free; the vectors θ6 would be read from are then rounding noise.
        aligned = not wrist[6]
        # 3. y = Mᵣ R_tᵀ R₁ b, in F6.
        rb = _inverse_vector(tc, 0, c1 * bx - s1 * by, s1 * bx + c1 * by, bz)
        y0, y1, _ = _vector(c, 36, rb[0], rb[1], rb[2])
        for i5 in range(2):
            c5, s5, ok5, sing5 = branch(wrist, i5)
            # R₅ᵀ b in F6 (x, y), and θ6 turning it onto y.
            c6, s6, free6 = angle(
                y0,
                y1,
                c5 * c[63] + s5 * c[66] + c[69],
                c5 * c[64] + s5 * c[67] + c[70],
                tol,
                ref[5, 0],
                ref[5, 1],
            )
            if aligned:
                c6, s6, free6 = ref[5, 0], ref[5, 1], True
            # 4. e^−[S₁]θ₁ T_e e^−[S₆]θ₆ e^−[S₅]θ₅ applied to axis 4's point and to F2's x-axis.
            p4 = _linear(c, 72, c5, s5)
            e2 = _linear(c, 81, c5, s5)
            x0, x1, x2, f0, f1 = _ur_distance2(c, tip, c1, s1, c6, s6, p4, e2)
            h = k3 - 0.5 * (x0 * x0 + x1 * x1 + x2 * x2)
            if free6 and abs(h) > r3:
                # A singular wrist: with axis 6 parallel to axes 2–4, joints 2, 3, 4 and 6 form
                # a planar 4R chain, so θ6 is free but decides where axis 4 must be: turning
                # about axis 6 moves that point on a circle, ‖x(θ6)‖² = C + A cos θ6 + B sin θ6
                # (the distance from axis 2, squared). Where the free value puts it out of the
                # elbow's reach, θ6 solves ‖x‖² = 2k₃ (the elbow at the middle of its range; the
                # root nearer the current θ6), or comes as close as the circle allows.
                n0 = _norm2(_ur_distance2(c, tip, c1, s1, 1.0, 0.0, p4, e2))
                n90 = _norm2(_ur_distance2(c, tip, c1, s1, 0.0, 1.0, p4, e2))
                n180 = _norm2(_ur_distance2(c, tip, c1, s1, -1.0, 0.0, p4, e2))
                mid = 0.5 * (n0 + n180)
                roots = trig(0.5 * (n0 - n180), n90 - mid, 2.0 * k3 - mid, tol_turn, reach, c6, s6)
                ca, sa, _, _ = branch(roots, 0)
                cb, sb, _, _ = branch(roots, 1)
                if ca * c6 + sa * s6 >= cb * c6 + sb * s6:
                    c6, s6 = ca, sa
                else:
                    c6, s6 = cb, sb
                x0, x1, x2, f0, f1 = _ur_distance2(c, tip, c1, s1, c6, s6, p4, e2)
                h = k3 - 0.5 * (x0 * x0 + x1 * x1 + x2 * x2)
            elbow = trig(a3, b3, h, tol3, reach, ref[2, 0], ref[2, 1])
            ok15 = ok1 and ok5
            sing156 = sing1 or sing5 or free6
            for i3 in range(2):
                c3, s3, ok3, sing3 = branch(elbow, i3)
                w = _linear(c, 90, c3, s3)
                c2, s2, free2 = angle(w[0], w[1], x0, x1, tol_turn, ref[1, 0], ref[1, 1])
                # θ4 = g4 (φ − g2 θ2 − g3 θ3), φ the turn of F2's x-axis about b, as (cos, sin).
                h0 = f0 * c2 + g2 * f1 * s2
                h1 = f1 * c2 - g2 * f0 * s2
                c4 = h0 * c3 + g3 * h1 * s3
                s4 = h1 * c3 - g3 * h0 * s3
                slot = 4 * i1 + 2 * i5 + i3
                row = values[slot]
                row[0] = c1
                row[1] = s1
                row[2] = c2
                row[3] = s2
                row[4] = c3
                row[5] = s3
                row[6] = c4
                row[7] = g4 * s4
                row[8] = c5
                row[9] = s5
                row[10] = c6
                row[11] = s6
                oks[slot] = ok15 and ok3
                flags[slot] = sing156 or sing3 or free2


@jit
def _norm2(x: tuple[float, float, float, float, float]) -> float:
    """‖(x₀, x₁, x₂)‖² of the point in :func:`_ur_distance2`'s answer."""
    return x[0] * x[0] + x[1] * x[1] + x[2] * x[2]


@jit
def _two_link(
    c: Floats, p0: float, p1: float, p2: float, ref: Floats, reach: float, k: int
) -> tuple[float, float, float, float, bool, bool]:
    """The planar 2R position step, branch ``k``: ``(c1, s1, c2, s2, ok, singular)`` for a base point.

    Constants: F1⁻¹ (0), F2 in F1 (12), the tip point in F2 (24), its height along the axes (27),
    the elbow's a, b, k (28) and tolerance (31), tol_turn (32). Subproblem 3 about axis 2 gives
    θ2 (the + branch bends the elbow negatively from the stretched arm), subproblem 1 about axis
    1 gives θ1.
    """
    t0, t1, _ = _point(c, 0, p0, p1, p2)
    h = c[27]  # project onto the plane of motion: replace t_z by the point's height
    delta2 = t0 * t0 + t1 * t1 + h * h
    elbow = trig(c[28], c[29], c[30] - 0.5 * delta2, c[31], reach, ref[1, 0], ref[1, 1])
    c2, s2, ok, merged = branch(elbow, k)
    w0, w1, w2 = c[24], c[25], c[26]
    x = _point(c, 12, c2 * w0 - s2 * w1, s2 * w0 + c2 * w1, w2)
    c1, s1, free = angle(x[0], x[1], t0, t1, c[32], ref[0, 0], ref[0, 1])
    return c1, s1, c2, s2, ok, merged or free


@jit
def _planar_2r(
    c: Floats, T: Floats, ref: Floats, reach: float, values: Floats, oks: Bools, flags: Bools
) -> None:
    """Planar 2R arm (``_planar.Planar2R``): the target position, two branches."""
    for k in range(2):
        c1, s1, c2, s2, ok, singular = _two_link(c, T[0, 3], T[1, 3], T[2, 3], ref, reach, k)
        values[k, 0] = c1
        values[k, 1] = s1
        values[k, 2] = c2
        values[k, 3] = s2
        oks[k] = ok
        flags[k] = singular


@jit
def _planar_3r(
    c: Floats, T: Floats, ref: Floats, reach: float, values: Floats, oks: Bools, flags: Bools
) -> None:
    """Planar 3R arm (``_planar.Planar3R``).

    Constants after the 2R step's: axis 3's point in tip axes (33), F1's x-axis in tip axes (36),
    F1's rotation transposed as a map (39), the axis signs g₁, g₂, g₃ (51). θ3 makes up the tool
    angle φ = g1 θ1 + g2 θ2 + g3 θ3, read off F1's x-axis turned by R_target Mᵣᵀ.
    """
    t = np.empty(MAP)
    _target(T, t)
    e = _vector(t, 0, c[36], c[37], c[38])
    f0, f1, _ = _vector(c, 39, e[0], e[1], e[2])
    p = _point(t, 0, c[33], c[34], c[35])
    g1, g2, g3 = c[51], c[52], c[53]
    for k in range(2):
        c1, s1, c2, s2, ok, singular = _two_link(c, p[0], p[1], p[2], ref, reach, k)
        # θ3 = g3 (φ − g1 θ1 − g2 θ2), as (cos, sin).
        b1 = -g1 * s1
        a0 = f0 * c1 - f1 * b1
        a1 = f0 * b1 + f1 * c1
        b2 = -g2 * s2
        values[k, 0] = c1
        values[k, 1] = s1
        values[k, 2] = c2
        values[k, 3] = s2
        values[k, 4] = a0 * c2 - a1 * b2
        values[k, 5] = g3 * (a0 * b2 + a1 * c2)
        oks[k] = ok
        flags[k] = singular


# ---------------------------------------------------------------------------------- joint limits


@jit(inline=True)
def _mod_two_pi(d: float) -> float:
    """``d mod 2π`` in [0, 2π); ``d`` itself when it already lies there (the same float, no division)."""
    two_pi = 2.0 * math.pi
    if 0.0 <= d < two_pi:
        return d
    return d % two_pi


@jit(inline=True)
def _wrap_joint(x: float, limits: Floats, j: int, mode: int, principal: bool) -> tuple[float, bool]:
    """Joint j's value ``x`` as :func:`wrap` reports it, and whether it is within its limits."""
    two_pi = 2.0 * math.pi
    lo = limits[0, j]
    hi = limits[1, j]
    if limits[4, j] == 0.0:  # prismatic: kept, checked
        return x, lo <= x <= hi
    plain = x if principal else math.pi - _mod_two_pi(math.pi - x)
    if (mode & 2) == 0:  # no limit excludes any value of (−π, π]
        return plain, True
    if mode & 1:
        # e − ((e − q) mod 2π) ∈ (e − 2π, e]: e = π gives (−π, π] for ranges containing it;
        # for a range narrower than 2π, e = upper (plus the slack) gives the one equivalent in
        # range whenever there is one, so only the lower limit needs checking.
        edge = limits[3, j]
        shifted = edge - _mod_two_pi(edge - x)
        fits = shifted >= lo
        return (shifted if fits else plain), fits
    wrapped = math.pi - _mod_two_pi(math.pi - x)
    if limits[5, j] == 0.0:  # no limit on either side
        return wrapped, True
    inside = lo <= wrapped <= hi
    shifted = wrapped - two_pi * math.floor((wrapped - limits[2, j]) / two_pi)
    fits = inside or shifted <= hi
    return (wrapped if inside or not fits else shifted), fits


@jit
def wrap(q: Floats, limits: Floats, mode: int, principal: bool, out: Floats) -> bool:
    """Revolute joints of ``q`` ``(n,)`` into (−π, π] if that is within the limits, else into them.

    The closed-form solvers' convention (``robokin.ik.analytic._limits.JointLimits``): a value in
    (−π, π] within the limits is kept; otherwise the 2π-equivalent counted from the lower limit
    (or down from the upper one); a value with no in-range equivalent keeps its (−π, π] form.
    Prismatic values are never changed.

    Args:
        q: Joint values (revolute ones in any 2π range).
        limits: ``(6, n)`` rows: lower − slack, upper + slack, where equivalents are counted
            from, the fast path's edge e, 1 for revolute joints, 1 for joints with a limit on
            either side (revolute).
        mode: Bits: 1 the fast path applies (every range contains (−π, π] or is narrower than
            2π), 2 some limit excludes a value of (−π, π] (or a joint is prismatic), 4 some joint
            is prismatic.
        principal: The revolute values already lie in (−π, π] (as atan2 gives them).
        out: ``(n,)`` receives the values.

    Returns:
        Whether every joint is within its limits.
    """
    within = True
    for j in range(q.shape[0]):
        value, fits = _wrap_joint(q[j], limits, j, mode, principal)
        out[j] = value
        within = within and fits
    return within


# ---------------------------------------------------------------------------------- the driver


@jit
def _tree(
    family: int, c: Floats, T: Floats, ref: Floats, reach: float, values: Floats, oks: Bools, flags: Bools
) -> None:
    """Run ``family``'s branch tree on one target (``c``: the packed constants, see :func:`solve`)."""
    if family == UR:
        _ur(c, T, ref, reach, values, oks, flags)
    elif family == PUMA_ELBOW:
        _puma_elbow(c, T, ref, reach, values, oks, flags)
    elif family == PUMA_SHOULDER:
        _puma_shoulder(c, T, ref, reach, values, oks, flags)
    elif family == STANFORD:
        _stanford(c, T, ref, reach, values, oks, flags)
    elif family == PLANAR_2R:
        _planar_2r(c, T, ref, reach, values, oks, flags)
    elif family == DECOUPLED:
        _decoupled.family_tree(c, T, ref, reach, values, oks, flags)
    else:
        _planar_3r(c, T, ref, reach, values, oks, flags)


@jit
def _unpack(
    pack: Floats,
) -> tuple[int, int, int, float, Floats, Floats, Floats, Floats, Floats, int, float, float, float]:
    """The fields of a packed solver (:data:`._closed_form_codes.HEADER` documents them), as views."""
    h = pack.shape[0] - HEADER
    n = int(pack[h + P_N])
    first = int(pack[h + P_FIRST])
    steps = int(pack[h + P_STEPS])
    revolute = int(pack[h + P_REVOLUTE])
    pitch = int(pack[h + P_PITCH])
    limits = int(pack[h + P_LIMITS])
    return (
        int(pack[h + P_FAMILY]),
        n,
        int(pack[h + P_LEAVES]),
        pack[h + P_REACH],
        pack[first : first + 16].reshape((4, 4)),
        pack[steps : steps + 16 * n].reshape((n, 4, 4)),
        pack[revolute : revolute + n],
        pack[pitch : pitch + n],
        pack[limits : limits + 6 * n].reshape((6, n)),
        int(pack[h + P_MODE]),
        pack[h + P_SHARP],
        pack[h + P_SHARP + 1],
        pack[h + P_ANGLE],
    )


@jit(inline=True)
def _advance(
    prefix: Floats,
    start: int,
    steps: Floats,
    revolute: Floats,
    pitch: Floats,
    values: Floats,
    q: Floats,
) -> None:
    """``prefix[k + 1]`` = ``prefix[k]`` · Z(θₖ)Kₖ for k ≥ ``start``: ``prefix[n]`` is the tip pose.

    ``prefix[0]`` holds G₁ (only rows 0–2 are read and written), and ``prefix[1 … start]`` the
    products of a configuration that shares its first ``start`` joints with this one (the leaves
    of one branch share the joints above it). The pose is T(θ) = G₁ Z(θ₁)K₁ ⋯ Z(θₙ)Kₙ
    (:func:`._poe.tip_pose`), with each revolute factor Z(θ) built from the (cos θ, sin θ) the
    tree already holds (``values`` ``(2n,)``) instead of from θ: the branch trees never evaluate
    a trigonometric function for their check.
    ``q`` ``(n,)`` gives the prismatic extensions and the screw shifts hθ.
    """
    for k in range(start, q.shape[0]):
        pose = prefix[k + 1]
        for r in range(3):
            for col in range(4):
                pose[r, col] = prefix[k, r, col]
        if revolute[k] != 0.0:
            advance_by(pose, steps[k], values[2 * k], values[2 * k + 1], pitch[k] * q[k])
        else:
            advance_by(pose, steps[k], 1.0, 0.0, q[k])  # one source: robokin._kernels._poe


@jit(inline=True)
def pose_residual(pose: Floats, T: Floats, out: Floats) -> None:
    """``out`` = (‖p − p_target‖ [m], ‖R − R_target‖_F) of ``pose`` at the target ``T``."""
    position = 0.0
    rotation = 0.0
    for r in range(3):
        for col in range(3):
            d = pose[r, col] - T[r, col]
            rotation += d * d
        d = pose[r, 3] - T[r, 3]
        position += d * d
    out[0] = math.sqrt(position)
    out[1] = math.sqrt(rotation)


@jit(inline=True)
def _same_joint(values: Floats, a: int, b: int, j: int) -> bool:
    """Whether leaves ``a`` and ``b`` hold the same (cos, sin) pair for joint j."""
    return values[a, 2 * j] == values[b, 2 * j] and values[a, 2 * j + 1] == values[b, 2 * j + 1]


@jit
def _target_leaves(
    pack: Floats,
    fields: tuple[int, int, int, float, Floats, Floats, Floats, Floats, Floats, int, float, float, float],
    T: Floats,
    cs: Floats,
    compact: bool,
    values: Floats,
    raw: Floats,
    wrapped: Floats,
    oks: Bools,
    singular: Bools,
    within: Bools,
    norms: Floats,
    slots: NDArray[np.int64],
    last: Floats,
    fits: Bools,
    prefix: Floats,
) -> tuple[int, bool]:
    """Every leaf of one target: the tree, then each leaf's angles, wrap and pose check.

    Args:
        pack: The packed solver (see :func:`solve`).
        fields: Its fields (:func:`_unpack`).
        T: ``(4, 4)`` the target pose.
        cs: ``(n, 2)`` (cos, sin) of the reference values a free joint takes.
        compact: Move the leaves with a root to the front (in slot order); skip the others.
        values: ``(B, 2n)`` scratch: the tree's (cos, sin) pairs.
        raw: ``(B, n)`` receives the joint values, revolute ones atan2(sin, cos) in (−π, π].
        wrapped: ``(B, n)`` receives them wrapped into the limits.
        oks: ``(B,)`` receives whether each leaf has a root.
        singular: ``(B,)`` receives whether it is singular.
        within: ``(B,)`` receives whether it is within the limits.
        norms: ``(B, 2)`` receives ‖p − p_target‖ [m] and ‖R − R_target‖_F of each leaf with a
            root at its wrapped values (0 for the others; NaN for all on idealised axes, which
            are not checked).
        slots: ``(B,)`` receives the slots of the kept leaves (``compact``).
        last: ``(2, n)`` scratch: the previous leaf's raw and wrapped values.
        fits: ``(n,)`` scratch: whether each of them was within its limits.
        prefix: ``(n + 1, 4, 4)`` scratch for the pose products (:func:`_advance`), G₁ in ``prefix[0]``.

    Returns:
        ``(k, clean)``: the number of leaves with a root, and whether each is within the sharp
        bounds and none is singular outside the limits.

    A joint whose (cos, sin) pair equals that of the previous leaf (the leaves of one branch share
    the joints above it) takes that leaf's angle and wrap, and the pose products of the shared
    leading joints are kept: the same operations on the same numbers, done once.
    """
    family, n, b_count, reach, _, steps, revolute, pitch, limits, mode, sharp_p, sharp_r, _ = fields
    _tree(family, pack, T, cs, reach, values, oks, singular)
    idealised = pack[pack.shape[0] - HEADER + P_REFINE] != 0.0
    k = 0
    clean = True
    previous = -1  # the last leaf whose angles are in ``last``
    posed = -1  # the last leaf whose pose products are in ``prefix``
    for b in range(b_count):
        if not oks[b] and compact:
            continue
        row = k if compact else b
        inside = True
        for j in range(n):
            if previous < 0 or not _same_joint(values, b, previous, j):
                if revolute[j] != 0.0:
                    # Adding 0.0 turns a sine of −0.0 into +0.0; a sine of −1e-17 with a cosine
                    # of −1 still rounds to −π, which is moved to π: (−π, π], never −π.
                    x = math.atan2(values[b, 2 * j + 1] + 0.0, values[b, 2 * j])
                    last[0, j] = math.pi if x == -math.pi else x
                else:
                    last[0, j] = values[b, 2 * j]
                last[1, j], fits[j] = _wrap_joint(last[0, j], limits, j, mode, True)
            raw[row, j] = last[0, j]
            wrapped[row, j] = last[1, j]
            inside = inside and fits[j]
        previous = b
        if compact:
            oks[row] = True
            singular[row] = singular[b]
            slots[row] = b
        within[row] = inside
        if not oks[row]:
            norms[row, 0] = 0.0
            norms[row, 1] = 0.0
            continue
        k += 1
        if idealised:  # refined before any check (see P_REFINE): not final
            norms[row, 0] = math.nan
            norms[row, 1] = math.nan
            clean = False
            continue
        start = 0
        if posed >= 0:
            while start < n and _same_joint(values, b, posed, start):
                start += 1
        _advance(prefix, start, steps, revolute, pitch, values[b], wrapped[row])
        posed = b
        pose_residual(prefix[n], T, norms[row])
        # not (≤): a NaN error is not sharp either.
        if not (norms[row, 0] <= sharp_p and norms[row, 1] <= sharp_r) or (singular[row] and not inside):
            clean = False
    return k, clean


@jit
def _references(ref: Floats, cs: Floats) -> None:
    """``cs`` ``(n, 2)`` = (cos, sin) of the reference values ``ref`` ``(n,)``."""
    for j in range(ref.shape[0]):
        cs[j, 0] = math.cos(ref[j])
        cs[j, 1] = math.sin(ref[j])


@jit
def solve(
    pack: Floats,
    T: Floats,
    ref: Floats,
    compact: bool,
    joints: Floats,
    flags: Bools,
    norms: Floats,
    slots: NDArray[np.int64],
    start: int,
    stop: int,
) -> tuple[int, bool]:
    """Every leaf of targets ``start … stop − 1``: joint values, wrapped, and pose errors on the true chain.

    Args:
        pack: The packed solver: the family's constants (from 0, in the layout its tree
            documents), the true chain (G₁, Kₖ, revolute flags, pitches of
            :class:`robokin._kinematics.PoEModel`), the :func:`wrap` table of its limits and the
            scalars of :data:`._closed_form_codes.HEADER` at the end (built by
            ``robokin.ik.analytic._pipeline.Pipeline``).
        T: ``(N, 4, 4)`` target poses.
        ref: ``(1, n)`` or ``(N, n)`` per joint the value a free joint takes.
        compact: For one target: move the leaves with a root to the front (in slot order).
        joints: ``(2, N, B, n)`` receives per leaf the joint values, revolute ones atan2(sin, cos)
            in (−π, π] (``joints[0]``), and the same wrapped into the limits (``joints[1]``).
        flags: ``(3, N, B)`` receives per leaf whether it has a root, whether it is singular, and
            whether it is within the limits.
        norms: ``(N, B, 2)`` receives ‖p − p_target‖ [m] and ‖R − R_target‖_F at the wrapped
            values of each leaf with a root (0 for the others).
        slots: ``(B,)`` receives the slots of the kept leaves (``compact``).
        start: The first target solved.
        stop: One past the last: only rows ``start … stop − 1`` of the outputs are written, so
            that threads may solve disjoint spans of one batch (``robokin._threads.run_spans``).

    Returns:
        ``(k, sharp)``: the number of leaves with a root (of these targets), and whether every
        one of them is within the sharp bounds and none is singular outside the limits (the
        stages of the pipeline then have nothing to repair).
    """
    b_count = joints.shape[2]
    n = joints.shape[3]
    values = np.empty((b_count, 2 * n))
    last = np.empty((2, n))
    fits = np.empty(n, dtype=np.bool_)
    prefix = np.empty((n + 1, 4, 4))
    cs = np.empty((n, 2))
    fields = _unpack(pack)
    prefix[0] = fields[4]
    shared = ref.shape[0] == 1
    kept = 0
    clean = True
    for i in range(start, stop):
        if i == start or not shared:
            _references(ref[0 if shared else i], cs)
        k, sharp = _target_leaves(
            pack,
            fields,
            T[i],
            cs,
            compact,
            values,
            joints[0, i],
            joints[1, i],
            flags[0, i],
            flags[1, i],
            flags[2, i],
            norms[i],
            slots,
            last,
            fits,
            prefix,
        )
        kept += k
        clean = clean and sharp
    return kept, clean


@jit
def _refined(
    pack: Floats,
    fields: tuple[int, int, int, float, Floats, Floats, Floats, Floats, Floats, int, float, float, float],
    T: Floats,
    k: int,
    raw: Floats,
    wrapped: Floats,
    singular: Bools,
    within: Bools,
    refined: Bools,
    iterations: NDArray[np.int64],
    norms: Floats,
    slots: NDArray[np.int64],
    prefix: Floats,
) -> tuple[int, bool]:
    """The k leaves of one target from an approximate match, repaired as the pipeline's stages do.

    Each leaf is refined on the true chain (:func:`._refine.refine_target`), wrapped into the
    limits (revolute values in any range), checked (kept within ``bounds``: position [m],
    ‖ΔR‖_F) and listed once (:func:`._refine.dedupe_target`); the survivors move to the front.
    The refinement's ``params`` and the bounds are read from the pack (``P_REFINE``, ``P_BOUNDS``).

    Returns:
        ``(k, clean)``: the solutions left, and False where a singular leaf lies outside the
        limits (the pipeline then slides it along its free joint: this result is not final).
    """
    _, n, b_count, _, first, steps, revolute, pitch, limits, mode, _, _, _ = fields
    h = pack.shape[0] - HEADER
    start = int(pack[h + P_REFINE])
    params = pack[start : start + _refine.P_SIZE]
    bounds = pack[h + P_BOUNDS : h + P_BOUNDS + 2]
    rows = 3 if params[_refine.P_POSITION_ROWS] != 0.0 else 6
    flags = np.empty(n, dtype=np.bool_)
    turns = np.empty(n)
    for j in range(n):
        flags[j] = revolute[j] != 0.0
        turns[j] = 2.0 * math.pi if flags[j] else 0.0
    ok = np.ones(k, dtype=np.bool_)
    lost = _refine.refine_target(
        (first, steps, flags, pitch),
        T,
        raw[:k],
        ok,
        params,
        refined[:k],
        iterations[:k],
        singular[:k],
        _refine.scratch(rows, b_count, n),
    )
    values = np.empty(2 * n)
    for r in range(k):
        if lost and not refined[r]:
            ok[r] = False
        within[r] = wrap(raw[r], limits, mode, False, wrapped[r])
        if not ok[r]:
            continue
        if singular[r] and not within[r]:
            return k, False
        _pose_check(prefix, steps, revolute, pitch, values, wrapped[r], T, norms[r])
        # not (≤): a NaN error is not kept either.
        if not (norms[r, 0] <= bounds[0] and norms[r, 1] <= bounds[1]):
            ok[r] = False
    _refine.dedupe_target(wrapped[:k], ok, turns, params[_refine.P_SAME], np.empty(k, dtype=np.bool_))
    kept = 0
    for r in range(k):
        if not ok[r]:
            continue
        if kept != r:
            raw[kept] = raw[r]
            wrapped[kept] = wrapped[r]
            singular[kept] = singular[r]
            within[kept] = within[r]
            refined[kept] = refined[r]
            iterations[kept] = iterations[r]
            norms[kept] = norms[r]
            slots[kept] = slots[r]
        kept += 1
    return kept, True


@jit
def solve_one(
    pack: Floats,
    T: Floats,
    ref: Floats,
    seed: Floats,
    q: Floats,
    errors: Floats,
    flags: Bools,
) -> tuple[int, int, bool, int, float]:
    """The leaves with a root of one target, ready to report, and the one nearest a seed.

    The single-pose path of :func:`solve` (the same per-target code), with its answers laid out as
    the public result holds them. On an approximate match (the pack holds the refinement's
    parameters) the leaves are repaired on the true chain as the pipeline's stages do
    (:func:`_refined`).

    Args:
        pack: The packed solver (see :func:`solve`).
        T: ``(4, 4)`` the target pose.
        ref: ``(n,)`` per joint the value a free joint takes.
        seed: ``(n,)`` the seed to pick the nearest solution for, or ``(0,)`` for none.
        q: ``(B + 1, n)`` receives the k solutions, wrapped into the limits, in rows 0 … k − 1
            (in slot order) and, with a seed, the chosen one as :func:`pick_nearest` gives it in
            row B.
        errors: ``(4, B)`` receives per solution ‖p − p_target‖ [m], ‖R − R_target‖_F, when
            the packed angle factor f is positive the orientation error f · ‖R − R_target‖_F
            [rad] (the small-angle form of 2 asin(‖ΔR‖_F / 2√2), f = 1/√2; on an approximate
            match the exact angle 2 asin(min(1, ‖ΔR‖_F / 2√2))), and the refinement's steps
            (0: none).
        flags: ``(3, B)`` receives per solution whether it is singular, whether it is within
            the limits and whether it was refined.

    Returns:
        ``(k, mask, clean, best, distance)``: the number of solutions, the bit mask of their
        slots, whether they are final (exact match: none needs repair, as for :func:`solve`;
        approximate: no singular leaf lies outside the limits), and with a seed the index of
        the chosen one and its squared distance (as :func:`pick_nearest`; 0 and 0.0 without).
        ``k`` is −1, and nothing is written, when ``T`` is not a finite rigid transform within
        the packed tolerance (:func:`is_pose`): the caller's own check then says what is wrong.
    """
    if not is_pose(T, pack[pack.shape[0] - HEADER + P_POSE]):
        return -1, 0, False, 0, 0.0
    n = ref.shape[0]
    b_count = q.shape[0] - 1
    # Three allocations, not ten: the scratch arrays of each type are views of one block.
    scratch = np.empty(b_count * (3 * n + 2) + 2 * n + 16 * (n + 1) + 2 * n)
    values = scratch[: b_count * 2 * n].reshape((b_count, 2 * n))
    at = b_count * 2 * n
    raw = scratch[at : at + b_count * n].reshape((b_count, n))
    at += b_count * n
    norms = scratch[at : at + 2 * b_count].reshape((b_count, 2))
    at += 2 * b_count
    last = scratch[at : at + 2 * n].reshape((2, n))
    at += 2 * n
    prefix = scratch[at : at + 16 * (n + 1)].reshape((n + 1, 4, 4))
    at += 16 * (n + 1)
    cs = scratch[at : at + 2 * n].reshape((n, 2))
    marks = np.empty(b_count + n, dtype=np.bool_)
    oks = marks[:b_count]
    fits = marks[b_count:]
    counters = np.empty(2 * b_count, dtype=np.int64)
    slots = counters[:b_count]
    iterations = counters[b_count:]
    _references(ref, cs)
    fields = _unpack(pack)
    prefix[0] = fields[4]
    wrapped = q[:b_count]
    k, clean = _target_leaves(
        pack,
        fields,
        T,
        cs,
        True,
        values,
        raw,
        wrapped,
        oks,
        flags[0],
        flags[1],
        norms,
        slots,
        last,
        fits,
        prefix,
    )
    approximate = pack[pack.shape[0] - HEADER + P_REFINE] != 0.0
    for r in range(k):
        flags[2, r] = False
        iterations[r] = 0
    if approximate and k:
        k, clean = _refined(
            pack, fields, T, k, raw, wrapped, flags[0], flags[1], flags[2], iterations, norms, slots, prefix
        )
    scale = pack[pack.shape[0] - HEADER + P_ANGLE]
    mask = 0
    for r in range(k):
        mask |= 1 << slots[r]
        errors[0, r] = norms[r, 0]
        errors[1, r] = norms[r, 1]
        if approximate:
            errors[2, r] = _refine.rotation_angle(norms[r, 1])
        else:
            errors[2, r] = scale * norms[r, 1]
        errors[3, r] = iterations[r]
    best, distance = 0, 0.0
    if seed.shape[0] == n and k > 0:
        near = np.empty((k, n))
        best, distance = pick_nearest(wrapped[:k], flags[1, :k], seed, fields[8], near)
        q[b_count] = near[best]
    return k, mask, clean, best, distance


@jit
def _pose_check(
    prefix: Floats,
    steps: Floats,
    revolute: Floats,
    pitch: Floats,
    values: Floats,
    q: Floats,
    T: Floats,
    out: Floats,
) -> None:
    """``out`` = (‖p − p_target‖ [m], ‖R − R_target‖_F) of the true chain at ``q`` ``(n,)``.

    ``prefix`` holds G₁ in ``prefix[0]`` (:func:`_advance`); ``values`` ``(2n,)`` is scratch.
    """
    for j in range(q.shape[0]):
        values[2 * j] = math.cos(q[j])
        values[2 * j + 1] = math.sin(q[j])
    _advance(prefix, 0, steps, revolute, pitch, values, q)
    pose_residual(prefix[q.shape[0]], T, out)


@jit
def check(pack: Floats, T: Floats, q: Floats, norms: Floats) -> None:
    """‖p − p_target‖ [m] and ‖R − R_target‖_F of ``(M, n)`` configurations at ``(M, 4, 4)`` targets.

    ``pack`` is a packed solver (see :func:`solve`; only its chain is read); ``norms`` ``(M, 2)``
    receives the errors.
    """
    _, n, _, _, first, steps, revolute, pitch, _, _, _, _, _ = _unpack(pack)
    prefix = np.empty((n + 1, 4, 4))
    prefix[0] = first
    values = np.empty(2 * n)
    for i in range(q.shape[0]):
        _pose_check(prefix, steps, revolute, pitch, values, q[i], T[i], norms[i])


@jit
def wrap_rows(q: Floats, limits: Floats, mode: int, principal: bool, out: Floats, within: Bools) -> None:
    """:func:`wrap` of each row of ``q`` ``(M, n)`` into ``out`` ``(M, n)``, the flags into ``within``."""
    for i in range(q.shape[0]):
        within[i] = wrap(q[i], limits, mode, principal, out[i])


# ---------------------------------------------------------------------------------- the nearest solution


@jit
def _nearest(x: float, r: float, limits: Floats, j: int) -> float:
    """Joint j's value ``x`` as its 2π-equivalent nearest ``r`` if that is within the limits."""
    if limits[4, j] != 0.0:
        near = r + (np.mod(x - r + math.pi, 2.0 * math.pi) - math.pi)
        if limits[0, j] <= near <= limits[1, j]:
            return near
    return x


@jit
def nearest_rows(q: Floats, ref: Floats, per: int, limits: Floats, out: Floats) -> None:
    """Each revolute value of ``q`` ``(M, n)`` as its 2π-equivalent nearest a seed, if in limits.

    Row i of ``q`` is compared with row ``i // per`` of ``ref`` ``(R, n)``. The equivalent is
    r + ((q − r + π) mod 2π − π); it replaces the value only where it lies within the (slackened)
    limits (rows 0, 1 of ``limits``, as for :func:`wrap`). Prismatic values are copied.
    """
    for i in range(q.shape[0]):
        r = ref[i // per]
        for j in range(q.shape[1]):
            out[i, j] = _nearest(q[i, j], r[j], limits, j)


@jit
def pick_nearest(q: Floats, within: Bools, ref: Floats, limits: Floats, out: Floats) -> tuple[int, float]:
    """The solution nearest ``ref``: in-limit solutions first, else the nearest of all.

    Args:
        q: ``(k, n)`` solutions, k ≥ 1.
        within: ``(k,)`` whether each solution is within the limits.
        ref: ``(n,)`` the seed.
        limits: The :func:`wrap` table of the chain's limits.
        out: ``(k, n)`` receives each solution as :func:`nearest_rows` writes it.

    Returns:
        The index of the chosen row and its squared distance to ``ref`` (in units of the largest
        |difference| when a difference exceeds 1e100, a seed far beyond any joint range: only
        the order of the distances matters, and it cannot overflow).
    """
    k, n = q.shape
    scale = 0.0
    for i in range(k):
        for j in range(n):
            out[i, j] = _nearest(q[i, j], ref[j], limits, j)
            scale = max(scale, abs(out[i, j] - ref[j]))
    huge = scale > 1e100
    best_in, best_all = -1, 0
    d_in, d_all = math.inf, math.inf
    for i in range(k):
        s = 0.0
        for j in range(n):
            d = out[i, j] - ref[j]
            if huge:
                d = d / scale
            s += d * d
        if s < d_all:
            best_all, d_all = i, s
        if within[i] and s < d_in:
            best_in, d_in = i, s
    if best_in >= 0:
        return best_in, d_in
    return best_all, d_all
