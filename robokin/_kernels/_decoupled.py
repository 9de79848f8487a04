"""Compiled branch tree of the decoupled 6R families on general axes (IK-Geo), with the check of every leaf.

Three consecutive axes meet in a point C at one end of the arm (``robokin.ik.analytic._families``
derives the method): the three joints at the other end carry one point x to y (subproblem 5,
:func:`._subproblems.three_circles_checked`, up to four roots), then the three meeting joints
make the rotation left (subproblem 2 then 1, :func:`._subproblems.three_axes_orientation`, two
branches each). Slot ``2 r + w`` holds position root r (in order of its first angle) and wrist
branch w.

* **wrist** (axes 4–6 meet at C): x = C, y = T M⁻¹ C; R₄R₅R₆ = (R₁R₂R₃)ᵀ R_T R_Mᵀ.
* **shoulder** (axes 1–3 meet at C): x = M T⁻¹ C, y = C; R₁R₂R₃ = R_T R_Mᵀ (R₄R₅R₆)ᵀ.

:func:`family_tree` is :func:`tree` in the interface of the closed-form families' trees: the
pipeline runs it through :func:`._closed_form.solve` / :func:`._closed_form.solve_one` (family
code :data:`._closed_form_codes.DECOUPLED`), which wrap and check its leaves as for every other
family. :func:`sew_solve` runs the 7R shoulder–elbow–wrist tree (:func:`sew_tree`) with the same
outputs and per-leaf stages (angles in (−π, π], :func:`._closed_form.wrap` into the limits, the
pose errors on the true chain by :func:`._poe.tip_pose`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from . import _closed_form  # its module, not its names: _closed_form imports this module too
from ._jit import jit
from ._poe import tip_pose
from ._subproblems import (
    branch,
    circle_terms,
    rotate_vector,
    three_axes_orientation,
    three_circles_checked,
    trig,
)

__all__ = [
    "GEOMETRY",
    "SEW_GEOMETRY",
    "SLOTS",
    "family_tree",
    "pack_layout",
    "sew_solve",
    "sew_tree",
    "tree",
]

Floats = NDArray[np.float64]
Bools = NDArray[np.bool_]

#: Leaves of the tree: four position roots × two wrist branches.
SLOTS = 8
#: Floats of the arm's geometry read by :func:`tree`.
GEOMETRY = 59


@jit
def tree(
    geometry: Floats,
    T: Floats,
    ref: Floats,
    q: Floats,
    ok: Bools,
    singular: Bools,
    scratch: Floats,
    bits: Bools,
) -> None:
    """Every leaf of one target ``T (4, 4)``: joint angles [rad] ``q (8, 6)``, ``ok``, ``singular`` ``(8,)``.

    Args:
        geometry: The arm, :data:`GEOMETRY` floats: unit axis directions k ``(6, 3)``, a point on
            each axis c ``(6, 3)`` [m], the home pose M ``(4, 4)``, the point C where the meeting
            axes meet (3) [m], 1 if they are joints 1–3 (else 4–6), the length scale of the arm
            [m] (balances subproblem 5's equations), the largest residual [m] of subproblem 5's
            equations for a root to count, and how far [m] a decoupled equation may be out of
            reach and still give a clamped seed (0 on exact geometry; see
            :func:`._subproblems.three_circles_checked`).
        T: The target pose.
        ref: ``(6,)`` values [rad] free joints take.
        q: Receives the angles of each leaf.
        ok: Receives whether the leaf has a root.
        singular: Receives whether it is singular (a double root or a free joint).
        scratch: ``(30, 5)`` float scratch.
        bits: ``(4, 4)`` boolean scratch.
    """
    k = geometry[0:18].reshape((6, 3))
    c = geometry[18:36].reshape((6, 3))
    home = geometry[36:52].reshape((4, 4))
    centre = geometry[52:55]
    shoulder = geometry[55] != 0.0
    row = geometry[56]
    tol = geometry[57]
    miss = geometry[58]
    m0, m1, m2 = (0, 1, 2) if shoulder else (3, 4, 5)  # meeting
    a0, a1, a2 = (3, 4, 5) if shoulder else (0, 1, 2)  # positioning
    # Rd = R_T R_Mᵀ.
    Rd = scratch[0:3, :3]
    for i in range(3):
        for j in range(3):
            Rd[i, j] = T[i, 0] * home[j, 0] + T[i, 1] * home[j, 1] + T[i, 2] * home[j, 2]
    x = scratch[3, :3]
    y = scratch[4, :3]
    loc = scratch[5, :3]
    if shoulder:  # x = M T⁻¹ C = R_M R_Tᵀ (C − p_T) + p_M, y = C
        d0, d1_, d2 = centre[0] - T[0, 3], centre[1] - T[1, 3], centre[2] - T[2, 3]
        for i in range(3):
            y[i] = centre[i]
        for i in range(3):
            loc[i] = T[0, i] * d0 + T[1, i] * d1_ + T[2, i] * d2
        for i in range(3):
            x[i] = home[i, 0] * loc[0] + home[i, 1] * loc[1] + home[i, 2] * loc[2] + home[i, 3]
    else:  # x = C, y = T M⁻¹ C = R_T (R_Mᵀ (C − p_M)) + p_T
        d0, d1_, d2 = centre[0] - home[0, 3], centre[1] - home[1, 3], centre[2] - home[2, 3]
        for i in range(3):
            loc[i] = home[0, i] * d0 + home[1, i] * d1_ + home[2, i] * d2
        for i in range(3):
            x[i] = centre[i]
            y[i] = T[i, 0] * loc[0] + T[i, 1] * loc[1] + T[i, 2] * loc[2] + T[i, 3]
    # Subproblem 5 relative to a point on the middle positioning axis:
    # d₁ + R(k_a0, −θa0)(y − c_a0) = R(k_a1, θa1)(d₃ + R(k_a2, θa2)(x − c_a2)).
    d1, v1, d3, v3 = scratch[6, :3], scratch[7, :3], scratch[8, :3], scratch[9, :3]
    for i in range(3):
        d1[i] = c[a0, i] - c[a1, i]
        v1[i] = y[i] - c[a0, i]
        d3[i] = c[a2, i] - c[a1, i]
        v3[i] = x[i] - c[a2, i]
    pos = scratch[10:14, :3]
    pos_ok, pos_sing = bits[0], bits[1]
    three_circles_checked(
        k[a0], k[a1], k[a2], d1, v1, d3, v3, row, tol, miss, pos, pos_ok, pos_sing, scratch[14:25]
    )
    Ror = scratch[25:28, :3]
    ori = scratch[28:30, :3]
    flags = bits[2:4, :2]
    for r in range(4):
        t0, t1, t2 = pos[r, 0], pos[r, 1], pos[r, 2]
        if shoulder:
            # R_or = Rd R_posᵀ: its rows are R_pos applied to Rd's rows.
            for i in range(3):
                u0, u1, u2 = rotate_vector(k[a2], t2, Rd[i, 0], Rd[i, 1], Rd[i, 2])
                u0, u1, u2 = rotate_vector(k[a1], t1, u0, u1, u2)
                u0, u1, u2 = rotate_vector(k[a0], t0, u0, u1, u2)
                Ror[i, 0], Ror[i, 1], Ror[i, 2] = u0, u1, u2
        else:
            # R_or = R_posᵀ Rd: R_posᵀ applied to Rd's columns.
            for j in range(3):
                u0, u1, u2 = rotate_vector(k[a0], -t0, Rd[0, j], Rd[1, j], Rd[2, j])
                u0, u1, u2 = rotate_vector(k[a1], -t1, u0, u1, u2)
                u0, u1, u2 = rotate_vector(k[a2], -t2, u0, u1, u2)
                Ror[0, j], Ror[1, j], Ror[2, j] = u0, u1, u2
        three_axes_orientation(k[m0], k[m1], k[m2], Ror, ref[m0], ref[m2], ori, flags)
        for w in range(2):
            slot = 2 * r + w
            row_q = q[slot]
            row_q[a0], row_q[a1], row_q[a2] = t0, t1, t2
            row_q[m0], row_q[m1], row_q[m2] = ori[w, 0], ori[w, 1], ori[w, 2]
            ok[slot] = pos_ok[r] and flags[w, 0]
            singular[slot] = ok[slot] and (pos_sing[r] or flags[w, 1])


@jit
def family_tree(
    c: Floats, T: Floats, ref: Floats, reach: float, values: Floats, oks: Bools, flags: Bools
) -> None:
    """:func:`tree` in the interface of the closed-form families' trees (``_closed_form._tree``).

    Args:
        c: Constants; ``c[:GEOMETRY]`` the arm as :func:`tree` reads it.
        T: ``(4, 4)`` the target pose.
        ref: ``(6, 2)`` (cos, sin) of the values free joints take.
        reach: Unused (the decoupled tree accepts no roots out of reach; the pipeline refines
            approximate geometry).
        values: ``(8, 12)`` receives per leaf (cos θ, sin θ) of each joint.
        oks: ``(8,)`` receives whether each leaf has a root.
        flags: ``(8,)`` receives whether it is singular.
    """
    scratch = np.empty((30, 5))
    bits = np.empty((4, 4), np.bool_)
    q_leaf = np.empty((SLOTS, 6))
    angles = np.empty(6)
    for j in range(6):
        angles[j] = math.atan2(ref[j, 1], ref[j, 0])
    tree(c[:GEOMETRY], T, angles, q_leaf, oks, flags, scratch, bits)
    for b in range(SLOTS):
        for j in range(6):
            values[b, 2 * j] = math.cos(q_leaf[b, j])
            values[b, 2 * j + 1] = math.sin(q_leaf[b, j])


@jit
def pack_layout(n: int, geometry: int) -> tuple[int, int, int, int, int, int, int]:
    """Offsets in a packed solver of ``n`` joints after ``geometry`` floats of its tree.

    Returns:
        ``(first, steps, revolute, pitch, limits, mode, sharp)``; the pack has ``sharp + 2`` floats.
    """
    first = geometry
    steps = first + 16
    revolute = steps + 16 * n
    pitch = revolute + n
    limits = pitch + n
    mode = limits + 6 * n
    return first, steps, revolute, pitch, limits, mode, mode + 1


@jit
def _solve_packed(
    pack: Floats,
    T: Floats,
    ref: Floats,
    psi: Floats,
    compact: bool,
    joints: Floats,
    flags: Bools,
    norms: Floats,
    slots: NDArray[np.int64],
) -> tuple[int, bool]:
    """:func:`sew_solve`: the SEW tree at angles ``psi``, then every leaf's stages (:func:`_stages`)."""
    n = joints.shape[3]
    size = SEW_GEOMETRY
    o_first, o_steps, o_rev, o_pitch, o_limits, o_mode, o_sharp = pack_layout(n, size)
    geometry = pack[:size]
    first = pack[o_first : o_first + 16].reshape((4, 4))
    steps = pack[o_steps : o_steps + 16 * n].reshape((n, 4, 4))
    revolute = pack[o_rev : o_rev + n] != 0.0
    pitch = pack[o_pitch : o_pitch + n]
    limits = pack[o_limits : o_limits + 6 * n].reshape((6, n))
    mode = int(pack[o_mode])
    sharp = pack[o_sharp : o_sharp + 2]
    scratch = np.empty((30, 5))
    bits = np.empty((4, 4), np.bool_)
    q_leaf = np.empty((SLOTS, n))
    shared = ref.shape[0] == 1
    one_psi = psi.shape[0] == 1
    kept = 0
    clean = True
    for i in range(T.shape[0]):
        r = ref[0 if shared else i]
        sew_tree(geometry, T[i], psi[0 if one_psi else i], r, q_leaf, flags[0, i], flags[1, i], scratch, bits)
        count, sharp_i = _stages(
            q_leaf,
            T[i],
            i,
            first,
            steps,
            revolute,
            pitch,
            limits,
            mode,
            sharp,
            compact,
            joints,
            flags,
            norms,
            slots,
        )
        kept += count
        clean = clean and sharp_i
    return kept, clean


@jit
def _stages(
    q_leaf: Floats,
    T: Floats,
    i: int,
    first: Floats,
    steps: Floats,
    revolute: Bools,
    pitch: Floats,
    limits: Floats,
    mode: int,
    sharp: Floats,
    compact: bool,
    joints: Floats,
    flags: Bools,
    norms: Floats,
    slots: NDArray[np.int64],
) -> tuple[int, bool]:
    """Target ``i``'s leaves ``q_leaf (8, n)`` [rad] into ``joints``, ``flags``, ``norms``.

    Angles into (−π, π], wrapped into the limits, the pose of each leaf with a root checked against
    ``T``. Returns the number of leaves with a root and whether all are sharp (as :func:`sew_solve`).
    """
    n = joints.shape[3]
    pose = np.empty((4, 4))
    oks = flags[0, i]
    singular = flags[1, i]
    count = 0
    clean = True
    for b in range(SLOTS):
        if not oks[b] and compact:
            continue
        at = count if compact else b
        q = joints[0, i, at]
        for j in range(n):
            x = (q_leaf[b, j] + math.pi) % (2.0 * math.pi) - math.pi
            # [−π, π) → (−π, π]: −π is moved to π.
            q[j] = math.pi if x == -math.pi else x
        within = _closed_form.wrap(q, limits, mode, True, joints[1, i, at])
        if compact:
            oks[at] = True
            singular[at] = singular[b]
            slots[at] = b
        flags[2, i, at] = within
        if not oks[at]:
            norms[i, at, 0] = 0.0
            norms[i, at, 1] = 0.0
            continue
        count += 1
        tip_pose(first, steps, revolute, pitch, joints[1, i, at], pose)
        _closed_form.pose_residual(pose, T, norms[i, at])
        # not (≤): a NaN error is not sharp either.
        if not (norms[i, at, 0] <= sharp[0] and norms[i, at, 1] <= sharp[1]) or (singular[at] and not within):
            clean = False
    return count, clean


# ---------------------------------------------------------------------------------- SEW arms

#: Floats of a shoulder–elbow–wrist arm's geometry read by :func:`sew_tree`.
SEW_GEOMETRY = 21 + 21 + 16 + 3 * 4 + 2


@jit
def _unit3(v: Floats) -> float:
    """Normalise ``v`` ``(3,)`` in place; returns its former length."""
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if n > 0.0:
        v[0], v[1], v[2] = v[0] / n, v[1] / n, v[2] / n
    return n


@jit
def _normal_part(v: Floats, u: Floats, out: Floats) -> float:
    """``out`` = the unit part of ``v`` normal to the unit ``u``; returns that part's length.

    A part of length 0 (v along u) is replaced by a unit vector normal to u (any).
    """
    d = v[0] * u[0] + v[1] * u[1] + v[2] * u[2]
    for i in range(3):
        out[i] = v[i] - d * u[i]
    n = _unit3(out)
    if n <= 1e-300:
        h = 0 if abs(u[0]) <= abs(u[1]) and abs(u[0]) <= abs(u[2]) else (1 if abs(u[1]) <= abs(u[2]) else 2)
        for i in range(3):
            out[i] = (1.0 if i == h else 0.0) - u[h] * u[i]
        _unit3(out)
    return n


@jit
def sew_tree(
    geometry: Floats,
    T: Floats,
    psi: float,
    ref: Floats,
    q: Floats,
    ok: Bools,
    singular: Bools,
    scratch: Floats,
    bits: Bools,
) -> None:
    """Every solution of a 7R shoulder–elbow–wrist arm at the SEW angle ``psi`` [rad]: ``q (8, 7)``.

    Joints 1–3 turn about the shoulder point S and joints 5–7 about the wrist point W; joint 4 (the
    elbow) turns about an axis through the elbow point E₀ (at home). Joints 5–7 do not move W, so
    the wrist centre of the target is W_t = T M⁻¹ W; joints 1–3 keep distances from S, so
    ‖W_t − S‖ fixes θ4 (subproblem 3, two roots). The elbow E = S + R_s (E₀ − S) then lies on a
    circle about the line S W_t (its distances from S and W_t are fixed), and the SEW angle picks
    its point: E − S = α u + ρ (cos ψ n₁ + sin ψ n₂), with u the unit S → W_t, n₁ the unit part
    of the reference direction normal to u and n₂ = u × n₁. The shoulder rotation R_s is the one
    taking (W₄ − S, E₀ − S) to (W_t − S, E − S) (W₄: W turned by θ4 at home), and joints 1–3
    make it (two branches), joints 5–7 the rest R₄ᵀ R_sᵀ R_T R_Mᵀ (two branches). Slot
    4 i₄ + 2 i_s + i_w. Singular: a near-double root of θ4 (a stretched elbow, where ψ fixes
    nothing), u along the reference direction (ψ undefined), or a free joint.

    Args:
        geometry: :data:`SEW_GEOMETRY` floats: unit axis directions ``(7, 3)``, a point on each
            axis ``(7, 3)`` [m], the home pose M ``(4, 4)``, S, W, E₀ (3 each) [m], the
            reference direction (3, unit), the length scale [m], the singularity tolerance
            [m²] of subproblem 3.
        T: ``(4, 4)`` the target pose.
        psi: The SEW angle [rad].
        ref: ``(7,)`` values [rad] free joints take.
        q: Receives the angles of each leaf.
        ok: Receives whether the leaf has a root.
        singular: Receives whether it is singular.
        scratch: ``(30, 5)`` float scratch.
        bits: ``(4, 4)`` boolean scratch.
    """
    k = geometry[0:21].reshape((7, 3))
    c = geometry[21:42].reshape((7, 3))
    home = geometry[42:58].reshape((4, 4))
    S, W, E0, er = geometry[58:61], geometry[61:64], geometry[64:67], geometry[67:70]
    tol = geometry[71]
    Rd = scratch[0:3, :3]  # R_T R_Mᵀ
    for i in range(3):
        for j in range(3):
            Rd[i, j] = T[i, 0] * home[j, 0] + T[i, 1] * home[j, 1] + T[i, 2] * home[j, 2]
    u = scratch[3, :3]  # S → W_t, then its unit
    loc = scratch[4, :3]
    for i in range(3):
        loc[i] = (
            home[0, i] * (W[0] - home[0, 3])
            + home[1, i] * (W[1] - home[1, 3])
            + home[2, i] * (W[2] - home[2, 3])
        )
    for i in range(3):
        u[i] = T[i, 0] * loc[0] + T[i, 1] * loc[1] + T[i, 2] * loc[2] + T[i, 3] - S[i]
    d = _unit3(u)
    # θ4: ‖S − (c₄ + R(k₄, θ4)(W − c₄))‖ = d, i.e. (S − c₄)·R(k₄, θ4)(W − c₄) = (‖p‖² + ‖s‖² − d²)/2.
    p = scratch[5, :3]
    sv = scratch[6, :3]
    for i in range(3):
        p[i] = W[i] - c[3, i]
        sv[i] = S[i] - c[3, i]
    a0, b0, g0 = circle_terms(k[3], p, sv)
    pp = p[0] * p[0] + p[1] * p[1] + p[2] * p[2]
    ss = sv[0] * sv[0] + sv[1] * sv[1] + sv[2] * sv[2]
    elbow = trig(b0, g0, 0.5 * (pp + ss - d * d) - a0, tol, 1.0, math.cos(ref[3]), math.sin(ref[3]))
    n1 = scratch[7, :3]
    aligned = _normal_part(er, u, n1) <= 1e-9
    n2 = scratch[8, :3]
    n2[0], n2[1], n2[2] = (
        u[1] * n1[2] - u[2] * n1[1],
        u[2] * n1[0] - u[0] * n1[2],
        u[0] * n1[1] - u[1] * n1[0],
    )
    cp, sp = math.cos(psi), math.sin(psi)
    f2 = scratch[9, :3]  # unit direction of E − S normal to u
    for i in range(3):
        f2[i] = cp * n1[i] + sp * n2[i]
    f3 = scratch[10, :3]
    f3[0], f3[1], f3[2] = (
        u[1] * f2[2] - u[2] * f2[1],
        u[2] * f2[0] - u[0] * f2[2],
        u[0] * f2[1] - u[1] * f2[0],
    )
    x = scratch[11, :3]  # E₀ − S
    for i in range(3):
        x[i] = E0[i] - S[i]
    e1, e2, e3 = scratch[12, :3], scratch[13, :3], scratch[14, :3]
    Rs = scratch[15:18, :3]
    Rw = scratch[18:21, :3]
    ori = scratch[21:23, :3]
    wri = scratch[23:25, :3]
    fl = bits[0:2, :2]
    fw = bits[2:4, :2]
    for i4 in range(2):
        c4, s4, ok4, sing4 = branch(elbow, i4)
        t4 = math.atan2(s4, c4)
        w0, w1, w2 = rotate_vector(k[3], t4, p[0], p[1], p[2])  # W₄ − c₄
        for i in range(3):
            e1[i] = (w0, w1, w2)[i] + c[3, i] - S[i]
        _unit3(e1)
        stretched = _normal_part(x, e1, e2) <= 1e-9 * geometry[70]
        e3[0], e3[1], e3[2] = (
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        )
        # R_s = [u f₂ f₃][e₁ e₂ e₃]ᵀ.
        for i in range(3):
            for j in range(3):
                Rs[i, j] = u[i] * e1[j] + f2[i] * e2[j] + f3[i] * e3[j]
        three_axes_orientation(k[0], k[1], k[2], Rs, ref[0], ref[2], ori, fl)
        # R_w = R₄ᵀ R_sᵀ Rd: columns of R_sᵀ Rd turned back about axis 4.
        for j in range(3):
            v0 = Rs[0, 0] * Rd[0, j] + Rs[1, 0] * Rd[1, j] + Rs[2, 0] * Rd[2, j]
            v1 = Rs[0, 1] * Rd[0, j] + Rs[1, 1] * Rd[1, j] + Rs[2, 1] * Rd[2, j]
            v2 = Rs[0, 2] * Rd[0, j] + Rs[1, 2] * Rd[1, j] + Rs[2, 2] * Rd[2, j]
            v0, v1, v2 = rotate_vector(k[3], -t4, v0, v1, v2)
            Rw[0, j], Rw[1, j], Rw[2, j] = v0, v1, v2
        three_axes_orientation(k[4], k[5], k[6], Rw, ref[4], ref[6], wri, fw)
        for i_s in range(2):
            for i_w in range(2):
                slot = 4 * i4 + 2 * i_s + i_w
                row = q[slot]
                row[0], row[1], row[2] = ori[i_s, 0], ori[i_s, 1], ori[i_s, 2]
                row[3] = t4
                row[4], row[5], row[6] = wri[i_w, 0], wri[i_w, 1], wri[i_w, 2]
                ok[slot] = ok4 and fl[i_s, 0] and fw[i_w, 0]
                singular[slot] = ok[slot] and (sing4 or stretched or aligned or fl[i_s, 1] or fw[i_w, 1])


@jit
def sew_solve(
    pack: Floats,
    T: Floats,
    psi: Floats,
    ref: Floats,
    compact: bool,
    joints: Floats,
    flags: Bools,
    norms: Floats,
    slots: NDArray[np.int64],
) -> tuple[int, bool]:
    """Every leaf of N targets of a 7R SEW arm (:func:`sew_tree`) at SEW angles ``psi`` [rad].

    Args:
        pack: The packed solver (:func:`pack_layout`): :data:`SEW_GEOMETRY` floats of the arm as
            :func:`sew_tree` reads it, then the true chain (G₁, Kₖ, revolute flags as 0/1,
            pitches of :class:`robokin._kinematics.PoEModel`), the :func:`._closed_form.wrap`
            table of its limits, its mode and the two sharp bounds.
        T: ``(N, 4, 4)`` target poses.
        psi: ``(1,)`` or ``(N,)`` SEW angles [rad].
        ref: ``(1, 7)`` or ``(N, 7)`` per joint the value a free joint takes [rad].
        compact: For one target: move the leaves with a root to the front (in slot order).
        joints: ``(2, N, 8, 7)`` receives the angles in (−π, π] and wrapped into the limits.
        flags: ``(3, N, 8)`` receives per leaf: has a root, singular, within the limits.
        norms: ``(N, 8, 2)`` receives ‖p − p_target‖ [m] and ‖R − R_target‖_F of each leaf.
        slots: ``(8,)`` receives the slots of the kept leaves (``compact``).

    Returns:
        ``(k, sharp)``: the number of leaves with a root (of all targets), and whether every one
        is within the sharp bounds and none is singular outside the limits (as
        :func:`._closed_form.solve`).
    """
    return _solve_packed(pack, T, ref, psi, compact, joints, flags, norms, slots)
