"""Compiled product-of-exponentials kernels: poses, running products and Jacobians.

The chain is evaluated in the factored form of :mod:`robokin._kinematics` (MR eq. 4.14 rewritten
with one constant frame per joint axis):

    T(θ) = G₁ Z(θ₁) K₁ Z(θ₂) K₂ ⋯ Z(θₘ) Kₘ,

where Z(θ) is the screw motion along z (rotation θ about z with translation hθ along it for a
revolute joint of pitch h, translation θ along z for a prismatic joint) and Kₖ = Gₖ⁻¹Gₖ₊₁ are
constant. The running product Rₖ = G₁ Z(θ₁)K₁ ⋯ Z(θₖ)Kₖ is the current frame of joint k + 1: its
z column is the joint's axis and its origin a point on it, so the space Jacobian column of that
joint is read off directly (MR eq. 5.11): ω = z, v = o × z + h z for a revolute joint, (0, z) for
a prismatic one.

Every kernel takes the chain's constants in the same leading order,
``first`` ``(4, 4)`` G₁, ``steps`` ``(m, 4, 4)`` Kₖ, ``revolute`` ``(m,)`` bool, ``pitch`` ``(m,)``
[m/rad], then ``q`` ``(m,)`` joint values [rad or m] of the moving joints (or ``(N, m)`` for the
batched kernels), and writes into preallocated outputs. A batched kernel is a loop over its
single-configuration kernel. All of them run uncompiled (``NUMBA_DISABLE_JIT=1``) with the same
results.

Jacobian frames (``form``): 0 space (MR's J_s), 1 body (J_b = Ad_{T⁻¹} J_s), 2 world-aligned
(ω and the velocity of the frame's origin, both in base axes).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ._jit import jit

Floats = NDArray[np.float64]
# Joint-type flags: bool, or float (nonzero = revolute) in the packed form.
Bools = NDArray[np.bool_] | NDArray[np.float64]
Ints = NDArray[np.intp]

__all__ = [
    "BODY",
    "SPACE",
    "WORLD",
    "factors",
    "frame_and_jacobian",
    "frame_and_jacobian_batch",
    "frame_pose",
    "frame_pose_batch",
    "link_poses",
    "link_poses_batch",
    "packed_body_jacobian",
    "packed_factors",
    "packed_frame_jacobian",
    "packed_frame_jacobian_batch",
    "packed_frame_pose",
    "packed_frame_pose_batch",
    "packed_link_poses_batch",
    "packed_running_frames_batch",
    "packed_space_jacobian",
    "packed_tip_jacobian",
    "packed_tip_pose",
    "packed_world_jacobian",
    "running_frames",
    "running_frames_batch",
    "space_to_body",
    "space_to_world",
    "tip_and_space_jacobian",
    "tip_pose",
]

#: Codes of the Jacobian frames accepted by the ``form`` argument.
SPACE = 0
BODY = 1
WORLD = 2


@jit
def _start(first: Floats, t: Floats) -> None:
    """Copy the ``(4, 4)`` ``first`` (G₁, the running product R₀, or another frame) into ``t``."""
    for i in range(4):
        for j in range(4):
            t[i, j] = first[i, j]


@jit
def _advance(t: Floats, step: Floats, revolute: bool, pitch: float, qk: float) -> None:
    """Replace ``t`` by t · Z(qk) · step in place (rigid ``(4, 4)`` ``t`` and ``step``; bottom row kept)."""
    if revolute:
        advance_by(t, step, math.cos(qk), math.sin(qk), pitch * qk)
    else:
        advance_by(t, step, 1.0, 0.0, qk)


@jit(inline=True)
def advance_by(t: Floats, step: Floats, c: float, s: float, shift: float) -> None:
    """Replace ``t`` by t · Z · step in place, Z the screw motion given by (cos θ, sin θ) and its shift.

    Right-multiplying by Z turns the x and y columns of ``t`` about its z column by θ (c = cos θ,
    s = sin θ; 1 and 0 for a prismatic joint) and moves its origin along z by ``shift`` (hθ for a
    revolute joint of pitch h, the extension for a prismatic one); the rows are independent, so
    each is updated from scalars. Callers that hold (cos θ, sin θ) already (the closed-form
    trees' checks) pass them instead of θ.
    """
    for i in range(3):
        x = t[i, 0]
        y = t[i, 1]
        z = t[i, 2]
        a = x * c + y * s
        b = y * c - x * s
        o = t[i, 3] + shift * z
        t[i, 0] = a * step[0, 0] + b * step[1, 0] + z * step[2, 0]
        t[i, 1] = a * step[0, 1] + b * step[1, 1] + z * step[2, 1]
        t[i, 2] = a * step[0, 2] + b * step[1, 2] + z * step[2, 2]
        t[i, 3] = a * step[0, 3] + b * step[1, 3] + z * step[2, 3] + o


@jit
def _space_column(t: Floats, revolute: bool, pitch: float, jac: Floats, k: int) -> None:
    """Column k of the space Jacobian from joint k's current frame ``t`` (MR eq. 5.11)."""
    zx = t[0, 2]
    zy = t[1, 2]
    zz = t[2, 2]
    if revolute:
        ox = t[0, 3]
        oy = t[1, 3]
        oz = t[2, 3]
        jac[0, k] = zx
        jac[1, k] = zy
        jac[2, k] = zz
        # v = −ω × o = o × z, plus h·ω for a screw of pitch h.
        jac[3, k] = oy * zz - oz * zy + pitch * zx
        jac[4, k] = oz * zx - ox * zz + pitch * zy
        jac[5, k] = ox * zy - oy * zx + pitch * zz
    else:
        jac[0, k] = 0.0
        jac[1, k] = 0.0
        jac[2, k] = 0.0
        jac[3, k] = zx
        jac[4, k] = zy
        jac[5, k] = zz


@jit
def _times(a: Floats, b: Floats, out: Floats) -> None:
    """Write a · b into ``out``, for rigid ``(4, 4)`` transforms (``out`` distinct from both)."""
    for i in range(3):
        for j in range(4):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]
        out[i, 3] += a[i, 3]
    out[3, 0] = 0.0
    out[3, 1] = 0.0
    out[3, 2] = 0.0
    out[3, 3] = 1.0


@jit
def _times_in_place(t: Floats, b: Floats) -> None:
    """Replace the rigid ``(4, 4)`` ``t`` by t · b (row by row: a row of the product needs only its own)."""
    for i in range(3):
        x = t[i, 0]
        y = t[i, 1]
        z = t[i, 2]
        o = t[i, 3]
        for j in range(4):
            t[i, j] = x * b[0, j] + y * b[1, j] + z * b[2, j]
        t[i, 3] += o


@jit
def tip_pose(first: Floats, steps: Floats, revolute: Bools, pitch: Floats, q: Floats, out: Floats) -> None:
    """Tip pose T(θ) = G₁ Z(θ₁)K₁ ⋯ Z(θₘ)Kₘ.

    Args:
        first: ``(4, 4)`` G₁.
        steps: ``(m, 4, 4)`` Kₖ.
        revolute: ``(m,)`` True for revolute joints.
        pitch: ``(m,)`` screw pitch [m/rad] (ignored for prismatic joints).
        q: ``(m,)`` values of the moving joints [rad or m].
        out: ``(4, 4)`` receives ``T_base_tip``.
    """
    _start(first, out)
    for k in range(q.shape[0]):
        _advance(out, steps[k], revolute[k], pitch[k], q[k])


@jit
def running_frames(
    first: Floats, steps: Floats, revolute: Bools, pitch: Floats, q: Floats, out: Floats
) -> None:
    """Running products R₀ … R_u, u = ``out.shape[0] − 1`` ≤ m (R₀ = G₁; Rₖ is joint k + 1's frame).

    Args:
        first: ``(4, 4)`` G₁.
        steps: ``(m, 4, 4)`` Kₖ.
        revolute: ``(m,)`` True for revolute joints.
        pitch: ``(m,)`` screw pitch [m/rad] (ignored for prismatic joints).
        q: ``(m,)`` values of the moving joints [rad or m].
        out: ``(u + 1, 4, 4)`` receives R₀ … R_u (Rₘ is the tip pose).
    """
    _start(first, out[0])
    for k in range(out.shape[0] - 1):
        _start(out[k], out[k + 1])
        _advance(out[k + 1], steps[k], revolute[k], pitch[k], q[k])


@jit
def factors(first: Floats, steps: Floats, revolute: Bools, pitch: Floats, q: Floats, out: Floats) -> None:
    """The factors A₁ = G₁Z(θ₁)K₁ and Aₖ = Z(θₖ)Kₖ (k > 1), whose product is the tip pose.

    Args:
        first: ``(4, 4)`` G₁.
        steps: ``(m, 4, 4)`` Kₖ.
        revolute: ``(m,)`` True for revolute joints.
        pitch: ``(m,)`` screw pitch [m/rad] (ignored for prismatic joints).
        q: ``(m,)`` values of the moving joints [rad or m].
        out: ``(m, 4, 4)`` receives A₁ … Aₘ.
    """
    for k in range(q.shape[0]):
        a = out[k]
        if k == 0:
            _start(first, a)
        else:
            for i in range(4):
                for j in range(4):
                    a[i, j] = 1.0 if i == j else 0.0
        _advance(a, steps[k], revolute[k], pitch[k], q[k])


@jit
def frame_pose(
    first: Floats,
    steps: Floats,
    revolute: Bools,
    pitch: Floats,
    q: Floats,
    upto: int,
    local: Floats,
    out: Floats,
) -> None:
    """Pose R_upto · L of a frame fixed after the first ``upto`` moving joints.

    Args:
        first: ``(4, 4)`` G₁.
        steps: ``(m, 4, 4)`` Kₖ.
        revolute: ``(m,)`` True for revolute joints.
        pitch: ``(m,)`` screw pitch [m/rad] (ignored for prismatic joints).
        q: ``(m,)`` values of the moving joints [rad or m].
        upto: Number of moving joints between the base and the frame, 0 ≤ upto ≤ m.
        local: ``(4, 4)`` the frame's pose L in joint ``upto + 1``'s frame (in the tip frame for
            upto = m).
        out: ``(4, 4)`` receives ``T_base_frame``.
    """
    _start(first, out)
    for k in range(upto):
        _advance(out, steps[k], revolute[k], pitch[k], q[k])
    _times_in_place(out, local)


@jit
def link_poses(
    first: Floats,
    steps: Floats,
    revolute: Bools,
    pitch: Floats,
    q: Floats,
    levels: Ints,
    locals_: Floats,
    out: Floats,
) -> None:
    """Poses of L frames, frame i being R_{levels[i]} · locals_[i].

    Args:
        first: ``(4, 4)`` G₁.
        steps: ``(m, 4, 4)`` Kₖ.
        revolute: ``(m,)`` True for revolute joints.
        pitch: ``(m,)`` screw pitch [m/rad] (ignored for prismatic joints).
        q: ``(m,)`` values of the moving joints [rad or m].
        levels: ``(L,)`` int, number of moving joints before each frame (0…m).
        locals_: ``(L, 4, 4)`` each frame's pose in its joint frame (see :func:`frame_pose`).
        out: ``(L, 4, 4)`` receives the poses ``T_base_frame``.
    """
    _link_poses(first, steps, revolute, pitch, q, levels, locals_, np.empty((4, 4)), out)


@jit
def _link_poses(
    first: Floats,
    steps: Floats,
    revolute: Bools,
    pitch: Floats,
    q: Floats,
    levels: Ints,
    locals_: Floats,
    t: Floats,
    out: Floats,
) -> None:
    """:func:`link_poses` with the running product kept in the scratch ``t`` ``(4, 4)``."""
    _start(first, t)
    for k in range(q.shape[0] + 1):
        for i in range(levels.shape[0]):
            if levels[i] == k:
                _times(t, locals_[i], out[i])
        if k < q.shape[0]:
            _advance(t, steps[k], revolute[k], pitch[k], q[k])


@jit
def _to_body_or_world(t: Floats, jac: Floats, form: int) -> None:
    """Convert space Jacobian columns in place: u = v − p × ω, then body (Rᵀω, Rᵀu) or world (ω, u)."""
    px = t[0, 3]
    py = t[1, 3]
    pz = t[2, 3]
    for k in range(jac.shape[1]):
        wx = jac[0, k]
        wy = jac[1, k]
        wz = jac[2, k]
        ux = jac[3, k] - (py * wz - pz * wy)
        uy = jac[4, k] - (pz * wx - px * wz)
        uz = jac[5, k] - (px * wy - py * wx)
        if form == BODY:
            for i in range(3):
                jac[i, k] = t[0, i] * wx + t[1, i] * wy + t[2, i] * wz
                jac[3 + i, k] = t[0, i] * ux + t[1, i] * uy + t[2, i] * uz
        else:
            jac[3, k] = ux
            jac[4, k] = uy
            jac[5, k] = uz


@jit
def space_to_body(t: Floats, jac: Floats) -> None:
    """Space Jacobian ``(6, m)`` → body Jacobian of the frame with pose ``t`` (Ad_{T⁻¹}), in place."""
    _to_body_or_world(t, jac, BODY)


@jit
def space_to_world(t: Floats, jac: Floats) -> None:
    """Space Jacobian ``(6, m)`` → world-aligned Jacobian at the origin of ``t``, in place."""
    _to_body_or_world(t, jac, WORLD)


@jit
def tip_and_space_jacobian(
    first: Floats, steps: Floats, revolute: Bools, pitch: Floats, q: Floats, T_out: Floats, J_out: Floats
) -> None:
    """Tip pose and space Jacobian in one sweep.

    Args:
        first: ``(4, 4)`` G₁.
        steps: ``(m, 4, 4)`` Kₖ.
        revolute: ``(m,)`` True for revolute joints.
        pitch: ``(m,)`` screw pitch [m/rad] (ignored for prismatic joints).
        q: ``(m,)`` values of the moving joints [rad or m].
        T_out: ``(4, 4)`` receives ``T_base_tip``.
        J_out: ``(6, m)`` receives the space Jacobian, rows (ω, v).
    """
    _start(first, T_out)
    for k in range(q.shape[0]):
        _space_column(T_out, revolute[k], pitch[k], J_out, k)
        _advance(T_out, steps[k], revolute[k], pitch[k], q[k])


@jit
def frame_and_jacobian(
    first: Floats,
    steps: Floats,
    revolute: Bools,
    pitch: Floats,
    q: Floats,
    upto: int,
    local: Floats,
    form: int,
    T_out: Floats,
    J_out: Floats,
) -> None:
    """Pose and Jacobian of a frame fixed after the first ``upto`` moving joints.

    Args:
        first: ``(4, 4)`` G₁.
        steps: ``(m, 4, 4)`` Kₖ.
        revolute: ``(m,)`` True for revolute joints.
        pitch: ``(m,)`` screw pitch [m/rad] (ignored for prismatic joints).
        q: ``(m,)`` values of the moving joints [rad or m].
        upto: Number of moving joints before the frame (its columns beyond are zero).
        local: ``(4, 4)`` the frame's pose in joint ``upto + 1``'s frame (see :func:`frame_pose`).
        form: ``SPACE``, ``BODY`` or ``WORLD``.
        T_out: ``(4, 4)`` receives ``T_base_frame``.
        J_out: ``(6, m)`` receives the Jacobian, rows (ω, v).
    """
    _start(first, T_out)
    for k in range(upto):
        _space_column(T_out, revolute[k], pitch[k], J_out, k)
        _advance(T_out, steps[k], revolute[k], pitch[k], q[k])
    for k in range(upto, q.shape[0]):
        for i in range(6):
            J_out[i, k] = 0.0
    _times_in_place(T_out, local)
    if form != SPACE:
        _to_body_or_world(T_out, J_out, form)


@jit
def frame_pose_batch(
    first: Floats,
    steps: Floats,
    revolute: Bools,
    pitch: Floats,
    q: Floats,
    upto: int,
    local: Floats,
    out: Floats,
) -> None:
    """:func:`frame_pose` of each row of ``q`` ``(N, m)`` into ``out`` ``(N, 4, 4)``."""
    for n in range(q.shape[0]):
        frame_pose(first, steps, revolute, pitch, q[n], upto, local, out[n])


@jit
def frame_and_jacobian_batch(
    first: Floats,
    steps: Floats,
    revolute: Bools,
    pitch: Floats,
    q: Floats,
    upto: int,
    local: Floats,
    form: int,
    T_out: Floats,
    J_out: Floats,
) -> None:
    """:func:`frame_and_jacobian` of each row of ``q`` ``(N, m)``.

    ``T_out`` is ``(N, 4, 4)`` and ``J_out`` ``(N, 6, m)``.
    """
    for n in range(q.shape[0]):
        frame_and_jacobian(first, steps, revolute, pitch, q[n], upto, local, form, T_out[n], J_out[n])


@jit
def running_frames_batch(
    first: Floats, steps: Floats, revolute: Bools, pitch: Floats, q: Floats, out: Floats
) -> None:
    """:func:`running_frames` of each row of ``q`` ``(N, m)`` into ``out`` ``(N, u + 1, 4, 4)``."""
    for n in range(q.shape[0]):
        running_frames(first, steps, revolute, pitch, q[n], out[n])


@jit
def link_poses_batch(
    first: Floats,
    steps: Floats,
    revolute: Bools,
    pitch: Floats,
    q: Floats,
    levels: Ints,
    locals_: Floats,
    out: Floats,
) -> None:
    """:func:`link_poses` of each row of ``q`` ``(N, m)`` into ``out`` ``(N, L, 4, 4)``."""
    t = np.empty((4, 4))
    for n in range(q.shape[0]):
        _link_poses(first, steps, revolute, pitch, q[n], levels, locals_, t, out[n])


# ---------------------------------------------------------------------- packed constants
# The chain's own calls pass its constants as one array (fewer arguments to unbox per call):
# packed[0] = G₁, packed[k + 1] = Kₖ with its bottom row replaced by (revolute, pitch, 0, 1).
# No kernel reads a step's bottom row (it is (0, 0, 0, 1) for every rigid Kₖ), so the views below
# feed the very kernels above. The single-configuration forms also report whether every joint
# value is finite (the chain's input check, done here to save a pass over q in Python).


@jit
def _finite(q: Floats) -> bool:
    """True if every entry of ``q`` ``(m,)`` is finite."""
    for k in range(q.shape[0]):  # noqa: SIM110 (an explicit loop: numba compiles it to a plain loop)
        if not math.isfinite(q[k]):
            return False
    return True


@jit
def packed_frame_pose(packed: Floats, q: Floats, upto: int, local: Floats, out: Floats) -> bool:
    """:func:`frame_pose` on packed constants ``(m + 1, 4, 4)``; returns whether all of ``q`` is finite."""
    steps = packed[1:]
    finite = _finite(q)
    frame_pose(packed[0], steps, steps[:, 3, 0], steps[:, 3, 1], q, upto, local, out)
    return finite


@jit
def packed_tip_pose(packed: Floats, q: Floats, out: Floats) -> bool:
    """:func:`tip_pose` on packed constants ``(m + 1, 4, 4)``; returns whether all of ``q`` is finite."""
    steps = packed[1:]
    finite = _finite(q)
    tip_pose(packed[0], steps, steps[:, 3, 0], steps[:, 3, 1], q, out)
    return finite


@jit
def packed_tip_jacobian(packed: Floats, q: Floats, form: int, T_out: Floats, J_out: Floats) -> bool:
    """Tip pose and Jacobian in frame ``form`` on packed constants (see :func:`frame_and_jacobian`).

    Returns:
        Whether every joint value in ``q`` is finite.
    """
    steps = packed[1:]
    finite = _finite(q)
    tip_and_space_jacobian(packed[0], steps, steps[:, 3, 0], steps[:, 3, 1], q, T_out, J_out)
    if form != SPACE:
        _to_body_or_world(T_out, J_out, form)
    return finite


@jit
def packed_space_jacobian(packed: Floats, q: Floats, J_out: Floats) -> bool:
    """The tip's space Jacobian alone: :func:`packed_tip_jacobian` with ``form=SPACE``.

    Two arguments fewer to pass per call than :func:`packed_tip_jacobian` (the pose is kept in a
    scratch frame), for ``Chain.jacobian``.
    """
    return packed_tip_jacobian(packed, q, SPACE, np.empty((4, 4)), J_out)


@jit
def packed_body_jacobian(packed: Floats, q: Floats, J_out: Floats) -> bool:
    """The tip's body Jacobian alone (see :func:`packed_space_jacobian`)."""
    return packed_tip_jacobian(packed, q, BODY, np.empty((4, 4)), J_out)


@jit
def packed_world_jacobian(packed: Floats, q: Floats, J_out: Floats) -> bool:
    """The tip's world-aligned Jacobian alone (see :func:`packed_space_jacobian`)."""
    return packed_tip_jacobian(packed, q, WORLD, np.empty((4, 4)), J_out)


@jit
def packed_frame_jacobian(
    packed: Floats, q: Floats, upto: int, local: Floats, form: int, T_out: Floats, J_out: Floats
) -> bool:
    """:func:`frame_and_jacobian` on packed constants; returns whether all of ``q`` is finite."""
    steps = packed[1:]
    finite = _finite(q)
    frame_and_jacobian(packed[0], steps, steps[:, 3, 0], steps[:, 3, 1], q, upto, local, form, T_out, J_out)
    return finite


@jit
def packed_frame_pose_batch(packed: Floats, q: Floats, upto: int, local: Floats, out: Floats) -> None:
    """:func:`frame_pose_batch` on packed constants: ``q`` ``(N, m)``, ``out`` ``(N, 4, 4)``."""
    steps = packed[1:]
    frame_pose_batch(packed[0], steps, steps[:, 3, 0], steps[:, 3, 1], q, upto, local, out)


@jit
def packed_frame_jacobian_batch(
    packed: Floats, q: Floats, upto: int, local: Floats, form: int, T_out: Floats, J_out: Floats
) -> None:
    """:func:`frame_and_jacobian_batch` on packed constants: ``(N, 4, 4)`` and ``(N, 6, m)``."""
    steps = packed[1:]
    frame_and_jacobian_batch(
        packed[0], steps, steps[:, 3, 0], steps[:, 3, 1], q, upto, local, form, T_out, J_out
    )


@jit
def packed_running_frames_batch(packed: Floats, q: Floats, out: Floats) -> None:
    """:func:`running_frames_batch` on packed constants: ``out`` ``(N, u + 1, 4, 4)``."""
    steps = packed[1:]
    running_frames_batch(packed[0], steps, steps[:, 3, 0], steps[:, 3, 1], q, out)


@jit
def packed_link_poses(packed: Floats, q: Floats, levels: Ints, locals_: Floats, out: Floats) -> bool:
    """:func:`link_poses` of one configuration on packed constants: ``out`` ``(L, 4, 4)``.

    Returns:
        Whether every joint value in ``q`` is finite.
    """
    steps = packed[1:]
    finite = _finite(q)
    link_poses(packed[0], steps, steps[:, 3, 0], steps[:, 3, 1], q, levels, locals_, out)
    return finite


@jit
def packed_link_poses_batch(packed: Floats, q: Floats, levels: Ints, locals_: Floats, out: Floats) -> None:
    """:func:`link_poses_batch` on packed constants: ``out`` ``(N, L, 4, 4)``."""
    steps = packed[1:]
    link_poses_batch(packed[0], steps, steps[:, 3, 0], steps[:, 3, 1], q, levels, locals_, out)


@jit
def packed_factors(packed: Floats, q: Floats, out: Floats) -> None:
    """:func:`factors` on packed constants: ``out`` ``(m, 4, 4)``."""
    steps = packed[1:]
    factors(packed[0], steps, steps[:, 3, 0], steps[:, 3, 1], q, out)
