"""Compiled branch tree of the decoupled 6R families on general axes (IK-Geo), with the check of every leaf.

Three consecutive axes meet in a point C at one end of the arm (``robokin.ik.analytic._families``
derives the method): the three joints at the other end carry one point x to y (subproblem 5,
:func:`._subproblems.three_circles_checked`, up to four roots), then the three meeting joints
make the rotation left (subproblem 2 then 1, :func:`._subproblems.three_axes_orientation`, two
branches each). Slot ``2 r + w`` holds position root r (in order of its first angle) and wrist
branch w.

* **wrist** (axes 4–6 meet at C): x = C, y = T M⁻¹ C; R₄R₅R₆ = (R₁R₂R₃)ᵀ R_T R_Mᵀ.
* **shoulder** (axes 1–3 meet at C): x = M T⁻¹ C, y = C; R₁R₂R₃ = R_T R_Mᵀ (R₄R₅R₆)ᵀ.

A 7R arm with an end joint locked at v is the same 6R tree on a moved target (``lock``): the
last joint, T ← T e^(−[B]v) with B its body screw; the first, T ← e^(−[S]v) T with S its space
screw — folded into the kernel so that a batch of locked values is one call.

:func:`solve` has the outputs and the per-leaf stages of :func:`._closed_form.solve` (angles in
(−π, π], :func:`._closed_form.wrap` into the limits, the pose errors on the true chain by
:func:`._poe.tip_pose`), so the pipeline reads both alike.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ._closed_form import wrap
from ._jit import jit
from ._poe import tip_pose
from ._subproblems import rotate_vector, three_axes_orientation, three_circles_checked

__all__ = ["GEOMETRY", "LOCK_FIRST", "LOCK_LAST", "LOCK_NONE", "SLOTS", "solve", "tree"]

Floats = NDArray[np.float64]
Bools = NDArray[np.bool_]

#: Leaves of the tree: four position roots × two wrist branches.
SLOTS = 8
#: Floats of the arm's geometry read by :func:`tree`.
GEOMETRY = 58
#: ``lock`` codes of :func:`solve`: no locked joint, the last joint, the first joint.
LOCK_NONE = 0
LOCK_LAST = 1
LOCK_FIRST = 2


@jit
def _screw_exp(screw: Floats, theta: float, out: Floats) -> None:
    """``out (4, 4)`` = e^([S]θ) for a screw (ω, v) with unit ω (MR eq. 3.88)."""
    w = screw[:3]
    v0, v1, v2 = screw[3], screw[4], screw[5]
    c, s = math.cos(theta), math.sin(theta)
    for j in range(3):
        e0 = 1.0 if j == 0 else 0.0
        e1 = 1.0 if j == 1 else 0.0
        e2 = 1.0 if j == 2 else 0.0
        r0, r1, r2 = rotate_vector(w, theta, e0, e1, e2)
        out[0, j], out[1, j], out[2, j] = r0, r1, r2
    # p = (Iθ + (1 − cos θ)[ω] + (θ − sin θ)[ω]²) v.
    x0, x1, x2 = w[1] * v2 - w[2] * v1, w[2] * v0 - w[0] * v2, w[0] * v1 - w[1] * v0
    y0, y1, y2 = w[1] * x2 - w[2] * x1, w[2] * x0 - w[0] * x2, w[0] * x1 - w[1] * x0
    out[0, 3] = theta * v0 + (1.0 - c) * x0 + (theta - s) * y0
    out[1, 3] = theta * v1 + (1.0 - c) * x1 + (theta - s) * y1
    out[2, 3] = theta * v2 + (1.0 - c) * x2 + (theta - s) * y2
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0


@jit
def _product(A: Floats, B: Floats, out: Floats) -> None:
    """``out (4, 4)`` = A B for homogeneous transforms."""
    for i in range(3):
        for j in range(4):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]
        out[i, 3] += A[i, 3]
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0


@jit
def _residual(pose: Floats, T: Floats, out: Floats) -> None:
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
            equations for a root to count.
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
        k[a0], k[a1], k[a2], d1, v1, d3, v3, row, tol, pos, pos_ok, pos_sing, scratch[14:25]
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
def solve(
    geometry: Floats,
    lock: int,
    lock_screw: Floats,
    lock_values: Floats,
    T: Floats,
    ref: Floats,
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
    """Every leaf of N targets: joint values, wrapped into the limits, and pose errors on the true chain.

    Args:
        geometry: The idealised 6R arm, as :func:`tree` reads it.
        lock: :data:`LOCK_NONE`, :data:`LOCK_LAST` or :data:`LOCK_FIRST` (see the module).
        lock_screw: ``(6,)`` the locked joint's body screw (last) or space screw (first), (ω, v).
        lock_values: ``(1,)`` or ``(N,)`` the locked values [rad] (ignored without a lock).
        T: ``(N, 4, 4)`` target poses (of the 7R arm when a joint is locked).
        ref: ``(1, 6)`` or ``(N, 6)`` per joint the value a free joint takes [rad].
        first: ``(4, 4)`` G₁ of the true 6R chain (:class:`robokin._kinematics.PoEModel`).
        steps: ``(6, 4, 4)`` its Kₖ.
        revolute: ``(6,)`` True for revolute joints.
        pitch: ``(6,)`` screw pitches [m/rad].
        limits: ``(6, 6)`` the joint limits as :func:`._closed_form.wrap` reads them.
        mode: Its mode bits.
        sharp: ``(2,)`` bounds on the two errors under which a leaf needs no polishing.
        compact: For one target: move the leaves with a root to the front (in slot order).
        joints: ``(2, N, 8, 6)`` receives the angles in (−π, π] and wrapped into the limits.
        flags: ``(3, N, 8)`` receives per leaf: has a root, singular, within the limits.
        norms: ``(N, 8, 2)`` receives ‖p − p_target‖ [m] and ‖R − R_target‖_F of each leaf.
        slots: ``(8,)`` receives the slots of the kept leaves (``compact``).

    Returns:
        ``(k, sharp)`` as for :func:`._closed_form.solve`.
    """
    scratch = np.empty((30, 5))
    bits = np.empty((4, 4), np.bool_)
    n = joints.shape[3]
    q_leaf = np.empty((SLOTS, n))
    pose = np.empty((4, 4))
    moved = np.empty((4, 4))
    E = np.empty((4, 4))
    shared = ref.shape[0] == 1
    shared_lock = lock_values.shape[0] == 1
    kept = 0
    clean = True
    for i in range(T.shape[0]):
        target = T[i]
        if lock != LOCK_NONE:
            if i == 0 or not shared_lock:
                _screw_exp(lock_screw, -lock_values[0 if shared_lock else i], E)
            if lock == LOCK_LAST:
                _product(target, E, moved)
            else:
                _product(E, target, moved)
            target = moved
        oks = flags[0, i]
        singular = flags[1, i]
        tree(geometry, target, ref[0 if shared else i], q_leaf, oks, singular, scratch, bits)
        count = 0
        for b in range(SLOTS):
            if not oks[b] and compact:
                continue
            at = count if compact else b
            q = joints[0, i, at]
            for j in range(n):
                x = (q_leaf[b, j] + math.pi) % (2.0 * math.pi) - math.pi
                # [−π, π) → (−π, π]: −π is moved to π.
                q[j] = math.pi if x == -math.pi else x
            within = wrap(q, limits, mode, True, joints[1, i, at])
            if compact:
                oks[at] = True
                singular[at] = singular[b]
                slots[at] = b
            flags[2, i, at] = within
            count += 1
            if not oks[at]:
                norms[i, at, 0] = 0.0
                norms[i, at, 1] = 0.0
                count -= 1
                continue
            tip_pose(first, steps, revolute, pitch, joints[1, i, at], pose)
            _residual(pose, target, norms[i, at])
            # not (≤): a NaN error is not sharp either.
            if not (norms[i, at, 0] <= sharp[0] and norms[i, at, 1] <= sharp[1]) or (
                singular[at] and not within
            ):
                clean = False
        kept += count
    return kept, clean
