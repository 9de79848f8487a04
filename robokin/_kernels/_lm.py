"""The Levenberg–Marquardt iteration of the robust IK solver, compiled: one source for one and many.

The maths is documented in :mod:`robokin.ik._robust`; this module is its only implementation. One
target is solved by :func:`_solve_one` — an attempt from the seed, then attempts from the restart
configurations until one converges or the restart budget is spent, the null-space refinement of a
converged answer, the relabelling of multi-turn joints and the success test at exactly the
returned configuration. :func:`solve_batch` loops it over a stack of targets (a single solve is
the batch of one), so a batch equals the looped single solves bit for bit.

The problem is passed as a few flat arrays, laid out by the index constants below (the Python
driver, :class:`robokin.ik._problem.LMProblem`, packs them once per solver):

* ``frames`` ``(k + 2, 4, 4)``: the product-of-exponentials model of the tip's k moving joints —
  G₁, then the tool frame of the tip link in the last joint's running frame, then K₁…Kₖ (the
  fields of :class:`robokin._kinematics.PoEModel`);
* ``revolute`` ``(k,)`` bool and ``pitch`` ``(k,)`` [m/rad] of those joints;
* ``mimic`` ``(k, n + 1)``: θ_internal = A θ + b as ``[A | b]`` (used when ``params[P_MIMIC]``);
* ``joints`` ``(J_ROWS, n)``: per-variable limits, wrap windows, objective and sampling data;
* ``params`` ``(P_SIZE,)``: tolerances, damping, budgets, the task mask and flags.

Restart configurations are drawn in Python from the solver's seeded generator and passed in (rows
of ``restarts``), so that results stay reproducible; prismatic joints whose range dwarfs the arm
are then shifted toward the target here (see :class:`robokin.ik._joints.JointSpace`).

The per-target outcome is written to a ``(S_SIZE,)`` float array (``state``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._lie import _NEAR_PI_BAND, _SMALL_ANGLE
from ._jit import jit
from ._poe import tip_and_space_jacobian, tip_pose

Floats = NDArray[np.float64]
Bools = NDArray[np.bool_]
Ints = NDArray[np.int64]
#: The scratch arrays of one solve (see :func:`_buffers`) and their linear-algebra part.
Scratch = tuple[Floats, Floats, Floats, Floats]
Buffers = tuple[Floats, Floats, Floats, Floats, Floats, Floats, Floats, Floats, Floats, Floats, Scratch]

__all__ = [
    "J_ROWS",
    "P_SIZE",
    "S_SIZE",
    "finish",
    "run_starts",
    "solve_batch",
]

# ---------------------------------------------------------------------------- layouts

#: Rows of ``joints``: enforced limits, wrap windows, the window inside both (no wrapping nor
#: clamping needed), the objective's weights and reference, range centres, multi-turn and huge
#: flags (1.0 / 0.0) and the three columns of the least-squares aim of huge prismatic joints.
J_LOWER, J_UPPER, J_WRAP_LOW, J_WRAP_HIGH, J_INNER_LOW, J_INNER_HIGH = 0, 1, 2, 3, 4, 5
J_WEIGHT, J_REST, J_CENTRE, J_MULTI, J_HUGE, J_AIM = 6, 7, 8, 9, 10, 11
J_ROWS = 14

#: Entries of ``params``.
P_INV_LENGTH, P_TOL_P, P_TOL_W, P_DAMPING, P_MIN_DAMPING, P_MAX_STEP = 0, 1, 2, 3, 4, 5
P_MAX_ITERATIONS, P_STALL, P_MAX_RESTARTS, P_LIMITED, P_SECONDARY, P_MIMIC = 6, 7, 8, 9, 10, 11
P_MASK = 12  # six entries (ωx, ωy, ωz, vx, vy, vz), 1.0 where constrained
P_HOME = 18  # three entries: the tip position at home [m]
P_PROGRESS, P_REFINE_STEP, P_FAR, P_SINGULAR, P_SMALL_ANGLE, P_TINY_SIN = 21, 22, 23, 24, 25, 26
P_HUGE = 27  # 1.0 when some prismatic joint is sampled around the target
P_SIZE = 28

#: Entries of ``state``.
S_BEST_ENERGY, S_ITERATIONS, S_RESTARTS, S_CONVERGED, S_DONE = 0, 1, 2, 3, 4
S_POSITION_ERROR, S_ORIENTATION_ERROR, S_SUCCESS, S_SINGULAR = 5, 6, 7, 8
S_SIZE = 9

_TWO_PI = 2.0 * math.pi


# ---------------------------------------------------------------------------- kinematics


@jit
def _pose_jacobian(
    frames: Floats,
    revolute: Bools,
    pitch: Floats,
    mimic: Floats,
    params: Floats,
    q: Floats,
    qi: Floats,
    raw: Floats,
    T: Floats,
    Js_raw: Floats,
    Js: Floats,
) -> None:
    """Tip pose ``T`` (4, 4) and space Jacobian ``Js`` (6, n) at joint values ``q`` (n,)."""
    k = revolute.shape[0]
    n = q.shape[0]
    if params[P_MIMIC] != 0.0:
        for r in range(k):
            acc = mimic[r, n]
            for c in range(n):
                acc += mimic[r, c] * q[c]
            qi[r] = acc
        tip_and_space_jacobian(frames[0], frames[2:], revolute, pitch, qi, raw, Js_raw)
        for r in range(6):
            for c in range(n):
                acc = 0.0
                for p in range(k):
                    acc += Js_raw[r, p] * mimic[p, c]
                Js[r, c] = acc
    else:
        tip_and_space_jacobian(frames[0], frames[2:], revolute, pitch, q, raw, Js)
    _tool(raw, frames[1], T)


@jit
def _pose(
    frames: Floats,
    revolute: Bools,
    pitch: Floats,
    mimic: Floats,
    params: Floats,
    q: Floats,
    qi: Floats,
    raw: Floats,
    T: Floats,
) -> None:
    """Tip pose ``T`` (4, 4) at joint values ``q`` (n,)."""
    k = revolute.shape[0]
    n = q.shape[0]
    if params[P_MIMIC] != 0.0:
        for r in range(k):
            acc = mimic[r, n]
            for c in range(n):
                acc += mimic[r, c] * q[c]
            qi[r] = acc
        tip_pose(frames[0], frames[2:], revolute, pitch, qi, raw)
    else:
        tip_pose(frames[0], frames[2:], revolute, pitch, q, raw)
    _tool(raw, frames[1], T)


@jit
def _tool(raw: Floats, tool: Floats, T: Floats) -> None:
    """T = raw · tool for homogeneous (4, 4) transforms."""
    for r in range(3):
        for c in range(4):
            acc = raw[r, 0] * tool[0, c] + raw[r, 1] * tool[1, c] + raw[r, 2] * tool[2, c]
            if c == 3:
                acc += raw[r, 3]
            T[r, c] = acc
    T[3, 0] = 0.0
    T[3, 1] = 0.0
    T[3, 2] = 0.0
    T[3, 3] = 1.0


# ---------------------------------------------------------------------------- task error


@jit
def _log_rotation(m: Floats) -> tuple[float, float, float]:
    """Rotation vector of a (3, 3) rotation (the series near 0, the symmetric part near π)."""
    ax = 0.5 * (m[2, 1] - m[1, 2])
    ay = 0.5 * (m[0, 2] - m[2, 0])
    az = 0.5 * (m[1, 0] - m[0, 1])
    sin_t = math.sqrt(ax * ax + ay * ay + az * az)
    cos_t = 0.5 * (m[0, 0] + m[1, 1] + m[2, 2] - 1.0)
    theta = math.atan2(sin_t, cos_t)
    if theta > math.pi - _NEAR_PI_BAND:
        inv = 1.0 / (1.0 - cos_t)
        col = 0
        best = (m[0, 0] - cos_t) * inv
        for i in range(1, 3):
            d = (m[i, i] - cos_t) * inv
            if d > best:
                best = d
                col = i
        w = np.empty(3)
        for i in range(3):
            w[i] = (m[i, i] - cos_t) * inv if i == col else 0.5 * (m[i, col] + m[col, i]) * inv
        root = math.sqrt(max(best, 1e-300))
        wx, wy, wz = w[0] / root, w[1] / root, w[2] / root
        scale = theta / math.sqrt(wx * wx + wy * wy + wz * wz)
        if wx * ax + wy * ay + wz * az < 0.0:
            scale = -scale
        return wx * scale, wy * scale, wz * scale
    if theta < _SMALL_ANGLE:
        t2 = theta * theta
        scale = 1.0 + t2 / 6.0 + 7.0 * t2 * t2 / 360.0
    else:
        scale = theta / sin_t
    return ax * scale, ay * scale, az * scale


@jit
def _gap(T: Floats, target: Floats) -> tuple[float, float, float, float, float, float, float]:
    """The parts of the pose error: cos θ and sin θ · ω of R_d Rᵀ, and the gap p_d − p [m]."""
    cos_t = 0.5 * (
        T[0, 0] * target[0, 0] + T[0, 1] * target[0, 1] + T[0, 2] * target[0, 2]
        + T[1, 0] * target[1, 0] + T[1, 1] * target[1, 1] + T[1, 2] * target[1, 2]
        + T[2, 0] * target[2, 0] + T[2, 1] * target[2, 1] + T[2, 2] * target[2, 2] - 1.0
    )  # fmt: skip
    ax = (target[2, 0] * T[1, 0] + target[2, 1] * T[1, 1] + target[2, 2] * T[1, 2]) - (
        target[1, 0] * T[2, 0] + target[1, 1] * T[2, 1] + target[1, 2] * T[2, 2]
    )
    ay = (target[0, 0] * T[2, 0] + target[0, 1] * T[2, 1] + target[0, 2] * T[2, 2]) - (
        target[2, 0] * T[0, 0] + target[2, 1] * T[0, 1] + target[2, 2] * T[0, 2]
    )
    az = (target[1, 0] * T[0, 0] + target[1, 1] * T[0, 1] + target[1, 2] * T[0, 2]) - (
        target[0, 0] * T[1, 0] + target[0, 1] * T[1, 1] + target[0, 2] * T[1, 2]
    )
    return cos_t, ax, ay, az, target[0, 3] - T[0, 3], target[1, 3] - T[1, 3], target[2, 3] - T[2, 3]


@jit
def _task_error(T: Floats, target: Floats, params: Floats, e: Floats) -> tuple[int, float, float]:
    """Masked task error e = (ω, v/L) into ``e`` and the constrained error norms.

    Returns:
        ``(rows, orientation error [rad], position error [m])``.
    """
    cos_t, ax, ay, az, vx, vy, vz = _gap(T, target)
    sin_t = 0.5 * math.sqrt(ax * ax + ay * ay + az * az)
    if sin_t < params[P_TINY_SIN] and cos_t < 0.0:
        m = np.empty((3, 3))
        for r in range(3):
            for c in range(3):
                m[r, c] = target[r, 0] * T[c, 0] + target[r, 1] * T[c, 1] + target[r, 2] * T[c, 2]
        wx, wy, wz = _log_rotation(m)
    else:
        # ω θ = (θ / sin θ) · (sin θ · ω); θ / sin θ → 1 + θ²/6 at small angles.
        theta = math.atan2(sin_t, cos_t)
        scale = 0.5 + theta * theta / 12.0 if theta < params[P_SMALL_ANGLE] else 0.5 * theta / sin_t
        wx, wy, wz = scale * ax, scale * ay, scale * az
    s = params[P_INV_LENGTH]
    full = (wx, wy, wz, vx * s, vy * s, vz * s)
    raw = (wx, wy, wz, vx, vy, vz)
    rows = 0
    sq_w = 0.0
    sq_p = 0.0
    for i in range(6):
        if params[P_MASK + i] != 0.0:
            e[rows] = full[i]
            rows += 1
            if i < 3:
                sq_w += raw[i] * raw[i]
            else:
                sq_p += raw[i] * raw[i]
    return rows, math.sqrt(sq_w), math.sqrt(sq_p)


@jit
def _task_jacobian(T: Floats, Js: Floats, params: Floats, jt: Floats) -> None:
    """Masked, scaled task Jacobian rows [[Jω], [Jv − [p] Jω] / L] of the space Jacobian into ``jt``."""
    s = params[P_INV_LENGTH]
    px, py, pz = T[0, 3], T[1, 3], T[2, 3]
    n = Js.shape[1]
    for c in range(n):
        w0, w1, w2 = Js[0, c], Js[1, c], Js[2, c]
        col = (
            w0,
            w1,
            w2,
            (Js[3, c] - (py * w2 - pz * w1)) * s,
            (Js[4, c] - (pz * w0 - px * w2)) * s,
            (Js[5, c] - (px * w1 - py * w0)) * s,
        )
        row = 0
        for i in range(6):
            if params[P_MASK + i] != 0.0:
                jt[row, c] = col[i]
                row += 1


# ---------------------------------------------------------------------------- linear algebra


@jit
def _solve_spd(a: Floats, b: Floats, size: int, x: Floats, low: Floats, y: Floats) -> None:
    """Solve the symmetric positive-definite ``a[:size, :size] x = b[:size]`` (Cholesky; lstsq if not SPD).

    ``low`` (≥ size × size) and ``y`` (≥ size) are scratch space.
    """
    ok = True
    for c in range(size):
        d = a[c, c]
        for p in range(c):
            d -= low[c, p] * low[c, p]
        if not d > 0.0:
            ok = False
            break
        root = math.sqrt(d)
        low[c, c] = root
        for r in range(c + 1, size):
            v = a[r, c]
            for p in range(c):
                v -= low[r, p] * low[c, p]
            low[r, c] = v / root
    if ok:
        for r in range(size):
            v = b[r]
            for p in range(r):
                v -= low[r, p] * y[p]
            y[r] = v / low[r, r]
        for r in range(size - 1, -1, -1):
            v = y[r]
            for p in range(r + 1, size):
                v -= low[p, r] * x[p]
            x[r] = v / low[r, r]
        return
    sol = np.linalg.lstsq(np.ascontiguousarray(a[:size, :size]), np.ascontiguousarray(b[:size]), -1.0)[0]
    for r in range(size):
        x[r] = sol[r]


@jit
def _damped_step(
    jt: Floats,
    rows: int,
    cols: Ints,
    count: int,
    e: Floats,
    lam: float,
    out: Floats,
    lin: Scratch,
) -> None:
    """LM step minimising ‖J Δ − e‖² + λ‖Δ‖² over the columns ``cols[:count]`` of ``jt[:rows]``.

    ``out[:count]`` receives Δ: (JᵀJ + λI)⁻¹Jᵀe when fewer columns than rows, else Jᵀ(JJᵀ + λI)⁻¹e.
    ``lin`` is the scratch space of :func:`_buffers`.
    """
    a, b, low, y = lin
    if count < rows:
        for i in range(count):
            ci = cols[i]
            for j in range(i, count):
                cj = cols[j]
                acc = 0.0
                for r in range(rows):
                    acc += jt[r, ci] * jt[r, cj]
                a[i, j] = acc
                a[j, i] = acc
            a[i, i] += lam
            acc = 0.0
            for r in range(rows):
                acc += jt[r, ci] * e[r]
            b[i] = acc
        _solve_spd(a, b, count, out, low, y)
        return
    for i in range(rows):
        for j in range(i, rows):
            acc = 0.0
            for p in range(count):
                acc += jt[i, cols[p]] * jt[j, cols[p]]
            a[i, j] = acc
            a[j, i] = acc
        a[i, i] += lam
    _solve_spd(a, e, rows, b, low, y)
    for p in range(count):
        acc = 0.0
        for r in range(rows):
            acc += jt[r, cols[p]] * b[r]
        out[p] = acc


@jit
def _positive_definite(g: Floats, size: int, shift: float, low: Floats) -> bool:
    """Whether ``g[:size, :size] − shift · I`` is positive definite (a Cholesky attempt)."""
    for c in range(size):
        d = g[c, c] - shift
        for p in range(c):
            d -= low[c, p] * low[c, p]
        if not d > 0.0:
            return False
        root = math.sqrt(d)
        low[c, c] = root
        for r in range(c + 1, size):
            v = g[r, c]
            for p in range(c):
                v -= low[r, p] * low[c, p]
            low[r, c] = v / root
    return True


@jit
def _singular(jt: Floats, rows: int, ratio: float, lin: Scratch) -> bool:
    """Whether σ_min ≤ ratio · σ_max for the singular values of ``jt[:rows]``.

    With G the smaller Gram matrix (J Jᵀ or JᵀJ, s × s) and λ its eigenvalues (σ²), the test is
    λ_min ≤ ratio² λ_max. Since trace(G)/s ≤ λ_max ≤ trace(G), a Cholesky attempt on G − μI
    decides it almost always: positive definite at μ = ratio² trace(G) means not singular, not
    positive definite at μ = ratio² trace(G)/s means singular. The narrow band in between is
    decided by the singular values themselves (:func:`_singular_values_ratio`).
    """
    g, _, low, _ = lin
    n = jt.shape[1]
    size = min(rows, n)
    trace = 0.0
    for i in range(size):
        for j in range(i, size):
            acc = 0.0
            if rows <= n:
                for p in range(n):
                    acc += jt[i, p] * jt[j, p]
            else:
                for p in range(rows):
                    acc += jt[p, i] * jt[p, j]
            g[i, j] = acc
            g[j, i] = acc
        trace += g[i, i]
    if not trace > 0.0:
        return True
    r2 = ratio * ratio
    if _positive_definite(g, size, r2 * trace, low):
        return False
    if not _positive_definite(g, size, r2 * trace / size, low):
        return True
    return _singular_values_ratio(jt, rows) <= ratio


@jit
def _singular_values_ratio(jt: Floats, rows: int) -> float:
    """σ_min / σ_max of ``jt[:rows]`` by one-sided (Hestenes) Jacobi rotations.

    Plane rotations orthogonalise the min(rows, n) columns of J (or of Jᵀ); the singular values
    are then their norms, accurate to relative precision even when tiny.
    """
    n = jt.shape[1]
    b = np.ascontiguousarray(jt[:rows].T) if rows <= n else np.ascontiguousarray(jt[:rows])
    length, cols = b.shape
    for _ in range(60):
        rotated = False
        for p in range(cols - 1):
            for q in range(p + 1, cols):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for i in range(length):
                    alpha += b[i, p] * b[i, p]
                    beta += b[i, q] * b[i, q]
                    gamma += b[i, p] * b[i, q]
                if gamma == 0.0 or abs(gamma) <= 1e-15 * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = c * t
                for i in range(length):
                    bp = b[i, p]
                    bq = b[i, q]
                    b[i, p] = c * bp - s * bq
                    b[i, q] = s * bp + c * bq
        if not rotated:
            break
    largest = 0.0
    smallest = math.inf
    for p in range(cols):
        norm = 0.0
        for i in range(length):
            norm += b[i, p] * b[i, p]
        norm = math.sqrt(norm)
        largest = max(largest, norm)
        smallest = min(smallest, norm)
    return smallest / max(largest, 1e-300)


@jit
def _limit_step(step: Floats, count: int, max_step: float) -> None:
    """Scale ``step[:count]`` so that no entry exceeds ``max_step`` in magnitude."""
    biggest = 0.0
    for i in range(count):
        biggest = max(biggest, abs(step[i]))
    if biggest > max_step:
        factor = max_step / biggest
        for i in range(count):
            step[i] *= factor


# ---------------------------------------------------------------------------- joint space


@jit
def _wrap(x: float, low: float, high: float) -> float:
    """``x`` shifted by a multiple of 2π into [low, high] where possible (else unchanged)."""
    if x < low:
        up = x + _TWO_PI * math.ceil((low - x) / _TWO_PI)
        if up <= high:
            return up
    elif x > high:
        down = x - _TWO_PI * math.ceil((x - high) / _TWO_PI)
        if down >= low:
            return down
    return x


@jit
def _admit(joints: Floats, q: Floats) -> None:
    """Wrap and clamp ``q`` into the limits, in place."""
    for i in range(q.shape[0]):
        x = _wrap(q[i], joints[J_WRAP_LOW, i], joints[J_WRAP_HIGH, i])
        q[i] = min(max(x, joints[J_LOWER, i]), joints[J_UPPER, i])


@jit
def _outside(joints: Floats, q: Floats, i: int) -> bool:
    return q[i] < joints[J_LOWER, i] or q[i] > joints[J_UPPER, i]


@jit
def _advance(
    joints: Floats,
    params: Floats,
    q: Floats,
    step: Floats,
    jt: Floats,
    rows: int,
    e: Floats,
    lam: float,
    new: Floats,
    work: Floats,
    lin: Scratch,
) -> None:
    """Take a step: ``new`` = q + step, wrapped, with an active-set treatment of the limits.

    Joints that the step pushes past a limit are clamped there and frozen, and the step of the
    others is re-solved for the error left over (clamping with re-linearisation).
    """
    n = q.shape[0]
    inside = True
    for i in range(n):
        new[i] = q[i] + step[i]
        if new[i] < joints[J_INNER_LOW, i] or new[i] > joints[J_INNER_HIGH, i]:
            inside = False
    if inside:
        return
    for i in range(n):
        new[i] = _wrap(new[i], joints[J_WRAP_LOW, i], joints[J_WRAP_HIGH, i])
    if params[P_LIMITED] == 0.0:
        return
    violated = np.zeros(n, dtype=np.bool_)
    anything = False
    for i in range(n):
        if _outside(joints, new, i):
            violated[i] = True
            anything = True
    if not anything:
        return
    frozen = np.zeros(n, dtype=np.bool_)
    fixed = np.empty(n)
    free = np.empty(n, dtype=np.int64)
    residual = np.empty(rows)
    max_step = params[P_MAX_STEP]
    for _ in range(n):
        count = 0
        for i in range(n):
            frozen[i] = frozen[i] or violated[i]
            if frozen[i]:
                fixed[i] = min(max(new[i], joints[J_LOWER, i]), joints[J_UPPER, i]) - q[i]
            else:
                fixed[i] = 0.0
                free[count] = i
                count += 1
        if count == 0:
            for i in range(n):
                new[i] = q[i] + fixed[i]
            return
        for r in range(rows):
            acc = 0.0
            for i in range(n):
                acc += jt[r, i] * fixed[i]
            residual[r] = e[r] - acc
        _damped_step(jt, rows, free, count, residual, lam, work, lin)
        _limit_step(work, count, max_step)
        for p in range(count):
            i = free[p]
            new[i] = _wrap(q[i] + work[p], joints[J_WRAP_LOW, i], joints[J_WRAP_HIGH, i])
        anything = False
        for i in range(n):
            if frozen[i]:
                new[i] = q[i] + fixed[i]
                violated[i] = False
            else:
                violated[i] = _outside(joints, new, i)
                anything = anything or violated[i]
        if not anything:
            return
    for i in range(n):
        new[i] = min(max(new[i], joints[J_LOWER, i]), joints[J_UPPER, i])


# ---------------------------------------------------------------------------- one attempt


@jit
def _attempt(
    frames: Floats,
    revolute: Bools,
    pitch: Floats,
    mimic: Floats,
    joints: Floats,
    params: Floats,
    target: Floats,
    q: Floats,
    buffers: Buffers,
) -> tuple[bool, int, float]:
    """One damped least-squares run from ``q`` (updated in place to the last evaluated iterate).

    Returns:
        ``(converged, iterations, E)`` with E = ½‖e‖² at the returned ``q``.
    """
    qi, raw, T, js_raw, js, jt, e, step, new, work, lin = buffers
    max_iterations = int(params[P_MAX_ITERATIONS])
    patience = int(params[P_STALL])
    tol_p, tol_w = params[P_TOL_P], params[P_TOL_W]
    progress = params[P_PROGRESS]
    n = q.shape[0]
    best = math.inf
    stall = 0
    energy = math.inf
    it = 0
    cols = np.arange(n)
    for it in range(max_iterations + 1):
        _pose_jacobian(frames, revolute, pitch, mimic, params, q, qi, raw, T, js_raw, js)
        rows, err_w, err_p = _task_error(T, target, params, e)
        energy = 0.0
        for r in range(rows):
            energy += e[r] * e[r]
        energy *= 0.5
        if err_w <= tol_w and err_p <= tol_p:
            return True, it, energy
        if it == max_iterations:
            break
        if energy < best * (1.0 - progress):
            best = energy
            stall = 0
        else:
            stall += 1
            if stall >= patience:
                break
        _task_jacobian(T, js, params, jt)
        lam = params[P_DAMPING] * energy + params[P_MIN_DAMPING]
        _damped_step(jt, rows, cols, n, e, lam, step, lin)
        _limit_step(step, n, params[P_MAX_STEP])
        _advance(joints, params, q, step, jt, rows, e, lam, new, work, lin)
        for i in range(n):
            q[i] = new[i]
    return False, it, energy


@jit
def _potential_step(
    jt: Floats,
    rows: int,
    e: Floats,
    w_inv: Floats,
    gradient: Floats,
    step: Floats,
    null_move: Floats,
) -> None:
    """Δθ = G e + (I − G J) W⁻¹∇h, G = W⁻¹Jᵀ(J W⁻¹ Jᵀ)⁻¹ via (J W^-½)† (a zero w_inv keeps a joint still)."""
    n = w_inv.shape[0]
    d = np.sqrt(w_inv)
    scaled = np.empty((rows, n))
    for r in range(rows):
        for c in range(n):
            scaled[r, c] = jt[r, c] * d[c]
    pinv = np.linalg.pinv(scaled)  # (n, rows)
    aim = w_inv * gradient
    moved = np.empty(rows)
    for r in range(rows):
        acc = 0.0
        for c in range(n):
            acc += jt[r, c] * aim[c]
        moved[r] = acc
    for c in range(n):
        acc_null = 0.0
        acc_step = 0.0
        for r in range(rows):
            g = d[c] * pinv[c, r]
            acc_null += g * moved[r]
            acc_step += g * e[r]
        null_move[c] = aim[c] - acc_null
        step[c] = acc_step + null_move[c]


@jit
def _refine(
    frames: Floats,
    revolute: Bools,
    pitch: Floats,
    mimic: Floats,
    joints: Floats,
    params: Floats,
    target: Floats,
    q: Floats,
    buffers: Buffers,
) -> int:
    """Null-space descent on ½(θ − r)ᵀW(θ − r) from a converged ``q``, in place.

    ``q`` becomes the refined answer when that still meets the tolerances.

    Returns:
        The number of iterations used.
    """
    qi, raw, T, js_raw, js, jt, e, step = buffers[:8]
    n = q.shape[0]
    tol_p, tol_w = params[P_TOL_P], params[P_TOL_W]
    far = params[P_FAR]
    max_step = params[P_MAX_STEP]
    weights = joints[J_WEIGHT]
    w_inv = 1.0 / weights
    blocked_inv = np.empty(n)
    gradient = np.empty(n)
    null_move = np.empty(n)
    current = q.copy()
    best = q.copy()
    used = 0
    _pose_jacobian(frames, revolute, pitch, mimic, params, current, qi, raw, T, js_raw, js)
    for _ in range(int(params[P_MAX_ITERATIONS])):
        rows, err_w, err_p = _task_error(T, target, params, e)
        ok = err_w <= tol_w and err_p <= tol_p
        if ok:
            best[:] = current
        _task_jacobian(T, js, params, jt)
        for i in range(n):
            gradient[i] = weights[i] * min(max(joints[J_REST, i] - current[i], -far), far)
        _potential_step(jt, rows, e, w_inv, gradient, step, null_move)
        if params[P_LIMITED] != 0.0:
            blocked = False
            for i in range(n):
                out = (current[i] <= joints[J_LOWER, i] and step[i] < 0.0) or (
                    current[i] >= joints[J_UPPER, i] and step[i] > 0.0
                )
                blocked_inv[i] = 0.0 if out else w_inv[i]
                blocked = blocked or out
            if blocked:
                _potential_step(jt, rows, e, blocked_inv, gradient, step, null_move)
        if ok:
            biggest = 0.0
            for i in range(n):
                biggest = max(biggest, abs(null_move[i]))
            if biggest <= params[P_REFINE_STEP]:
                break
        _limit_step(step, n, max_step)
        for i in range(n):
            current[i] += step[i]
        _admit(joints, current)
        _pose_jacobian(frames, revolute, pitch, mimic, params, current, qi, raw, T, js_raw, js)
        used += 1
    _, err_w, err_p = _task_error(T, target, params, e)
    if err_w <= tol_w and err_p <= tol_p:
        best[:] = current
    q[:] = best
    return used


# ---------------------------------------------------------------------------- drivers


@jit
def _buffers(k: int, n: int) -> Buffers:
    """Scratch arrays of one solve, views of one allocation.

    Kinematics, task error and Jacobian, steps, and the linear algebra's Gram matrix,
    right-hand side and factor.
    """
    size = max(6, n)
    flat = np.empty(k + 32 + 6 * k + 12 * n + 6 + 3 * n + 2 * size * size + 2 * size)
    o = 0
    qi = flat[o : o + k]
    o += k
    raw = flat[o : o + 16].reshape(4, 4)
    o += 16
    tip = flat[o : o + 16].reshape(4, 4)
    o += 16
    js_raw = flat[o : o + 6 * k].reshape(6, k)
    o += 6 * k
    js = flat[o : o + 6 * n].reshape(6, n)
    o += 6 * n
    jt = flat[o : o + 6 * n].reshape(6, n)
    o += 6 * n
    e = flat[o : o + 6]
    o += 6
    step = flat[o : o + n]
    o += n
    new = flat[o : o + n]
    o += n
    work = flat[o : o + n]
    o += n
    gram = flat[o : o + size * size].reshape(size, size)
    o += size * size
    rhs = flat[o : o + size]
    o += size
    low = flat[o : o + size * size].reshape(size, size)
    o += size * size
    y = flat[o : o + size]
    return (qi, raw, tip, js_raw, js, jt, e, step, new, work, (gram, rhs, low, y))


@jit
def _start(joints: Floats, params: Floats, target: Floats, row: Floats, shift: bool, q: Floats) -> None:
    """``q`` = a start configuration: ``row``, its huge prismatic joints shifted toward the target."""
    q[:] = row
    if shift and params[P_HUGE] != 0.0:
        for i in range(q.shape[0]):
            if joints[J_HUGE, i] != 0.0:
                need = 0.0
                for a in range(3):
                    need += (target[a, 3] - params[P_HOME + a]) * joints[J_AIM + a, i]
                q[i] = min(max(q[i] + need, joints[J_LOWER, i]), joints[J_UPPER, i])


@jit
def _run(
    frames: Floats,
    revolute: Bools,
    pitch: Floats,
    mimic: Floats,
    joints: Floats,
    params: Floats,
    target: Floats,
    starts: Floats,
    shift: bool,
    restarting: bool,
    state: Floats,
    best_q: Floats,
    buffers: Buffers,
) -> None:
    """Attempts from the rows of ``starts`` until one converges (then refined) or the budget is spent.

    ``restarting``: each attempt counts as a restart (and needs one left in the budget).
    ``state`` and ``best_q`` carry the search over calls (best E, iterations, restarts, outcome).
    """
    n = best_q.shape[0]
    q = np.empty(n)
    max_restarts = params[P_MAX_RESTARTS]
    for s in range(starts.shape[0]):
        if restarting:
            if state[S_RESTARTS] >= max_restarts:
                state[S_DONE] = 1.0
                return
            state[S_RESTARTS] += 1.0
        _start(joints, params, target, starts[s], shift, q)
        converged, used, energy = _attempt(frames, revolute, pitch, mimic, joints, params, target, q, buffers)
        state[S_ITERATIONS] += used
        if converged:
            if params[P_SECONDARY] != 0.0:
                state[S_ITERATIONS] += _refine(
                    frames, revolute, pitch, mimic, joints, params, target, q, buffers
                )
            best_q[:] = q
            state[S_CONVERGED] = 1.0
            state[S_DONE] = 1.0
            return
        if energy < state[S_BEST_ENERGY]:
            state[S_BEST_ENERGY] = energy
            best_q[:] = q
    if state[S_RESTARTS] >= max_restarts:
        state[S_DONE] = 1.0


@jit
def _finish(
    frames: Floats,
    revolute: Bools,
    pitch: Floats,
    mimic: Floats,
    joints: Floats,
    params: Floats,
    target: Floats,
    reference: Floats,
    state: Floats,
    q: Floats,
    buffers: Buffers,
) -> None:
    """Relabel multi-turn joints of ``q`` nearest ``reference``, then measure the result at ``q``."""
    qi, raw, T, js_raw, js, jt, e = buffers[:7]
    n = q.shape[0]
    for i in range(n):
        if joints[J_MULTI, i] != 0.0:
            x, r = q[i], reference[i]
            low, high = joints[J_INNER_LOW, i], joints[J_INNER_HIGH, i]
            turns = np.rint((r - x) / _TWO_PI)
            best = x
            for k in (turns, turns - 1.0, turns + 1.0):
                candidate = x + _TWO_PI * k
                if low <= candidate <= high and abs(candidate - r) < abs(best - r):
                    best = candidate
            q[i] = best
    _pose_jacobian(frames, revolute, pitch, mimic, params, q, qi, raw, T, js_raw, js)
    cos_t, ax, ay, az, dx, dy, dz = _gap(T, target)
    state[S_POSITION_ERROR] = math.sqrt(dx * dx + dy * dy + dz * dz)
    state[S_ORIENTATION_ERROR] = math.atan2(0.5 * math.sqrt(ax * ax + ay * ay + az * az), cos_t)
    rows, err_w, err_p = _task_error(T, target, params, e)
    reached = err_w <= params[P_TOL_W] and err_p <= params[P_TOL_P]
    within = True
    for i in range(n):
        within = within and not _outside(joints, q, i)
    state[S_SUCCESS] = 1.0 if (state[S_CONVERGED] != 0.0 and reached and within) else 0.0
    _task_jacobian(T, js, params, jt)
    state[S_SINGULAR] = 1.0 if _singular(jt, rows, params[P_SINGULAR], buffers[10]) else 0.0


@jit
def _solve_one(
    frames: Floats,
    revolute: Bools,
    pitch: Floats,
    mimic: Floats,
    joints: Floats,
    params: Floats,
    target: Floats,
    seed: Floats,
    random: bool,
    restarts: Floats,
    state: Floats,
    q_out: Floats,
    reference: Floats,
    buffers: Buffers,
) -> None:
    """One target: the attempt from ``seed``, restarts from the rows of ``restarts``, the outcome.

    A ``random`` seed is a draw of the restart generator (its huge prismatic joints are shifted
    toward the target, and answers are relabelled nearest the range centres); otherwise the seed
    is the caller's, wrapped and clamped into the limits, and answers are relabelled nearest it.
    """
    state[:] = 0.0
    state[S_BEST_ENERGY] = math.inf
    if random:
        reference[:] = joints[J_CENTRE]
        first = seed
    else:
        reference[:] = seed
        _admit(joints, reference)
        first = reference
    _start(joints, params, target, first, random, q_out)
    _run(
        frames,
        revolute,
        pitch,
        mimic,
        joints,
        params,
        target,
        first.reshape(1, -1),
        random,
        False,
        state,
        q_out,
        buffers,
    )
    if state[S_DONE] == 0.0:
        _run(
            frames,
            revolute,
            pitch,
            mimic,
            joints,
            params,
            target,
            restarts,
            True,
            True,
            state,
            q_out,
            buffers,
        )
    _finish(frames, revolute, pitch, mimic, joints, params, target, reference, state, q_out, buffers)


@jit
def solve_batch(
    frames: Floats,
    revolute: Bools,
    pitch: Floats,
    mimic: Floats,
    joints: Floats,
    params: Floats,
    targets: Floats,
    seeds: Floats,
    random: bool,
    restarts: Floats,
    states: Floats,
    q_out: Floats,
) -> None:
    """Solve ``(N, 4, 4)`` targets, each as one single solve (the batch of one is a single solve).

    Args:
        frames: ``(k + 2, 4, 4)`` G₁, the tool frame, K₁…Kₖ (see the module docstring).
        revolute: ``(k,)`` True for revolute joints.
        pitch: ``(k,)`` screw pitches [m/rad].
        mimic: ``(k, n + 1)`` the map [A | b] from the variables to the moving joints.
        joints: ``(J_ROWS, n)`` per-variable data.
        params: ``(P_SIZE,)`` scalars and flags.
        targets: ``(N, 4, 4)`` target poses.
        seeds: ``(N, n)`` first configurations.
        random: Whether the seeds are draws of the restart generator (else the caller's).
        restarts: ``(R, n)`` restart configurations, shared by every target, in drawing order.
        states: ``(N, S_SIZE)`` outcome per target (written).
        q_out: ``(N, n)`` answers (written): the converged configuration, else the best attempt.
    """
    n = seeds.shape[1]
    buffers = _buffers(revolute.shape[0], n)
    reference = np.empty(n)
    for t in range(targets.shape[0]):
        _solve_one(
            frames, revolute, pitch, mimic, joints, params, targets[t], seeds[t], random, restarts,
            states[t], q_out[t], reference, buffers,
        )  # fmt: skip


@jit
def run_starts(
    frames: Floats,
    revolute: Bools,
    pitch: Floats,
    mimic: Floats,
    joints: Floats,
    params: Floats,
    target: Floats,
    starts: Floats,
    shift: bool,
    restarting: bool,
    state: Floats,
    best_q: Floats,
) -> None:
    """The attempts of :func:`solve_batch` for one target, a few starts at a time (time budgets)."""
    buffers = _buffers(revolute.shape[0], best_q.shape[0])
    _run(
        frames,
        revolute,
        pitch,
        mimic,
        joints,
        params,
        target,
        starts,
        shift,
        restarting,
        state,
        best_q,
        buffers,
    )


@jit
def finish(
    frames: Floats,
    revolute: Bools,
    pitch: Floats,
    mimic: Floats,
    joints: Floats,
    params: Floats,
    target: Floats,
    reference: Floats,
    state: Floats,
    q: Floats,
) -> None:
    """The outcome of a search run by :func:`run_starts` (``q`` relabelled in place)."""
    buffers = _buffers(revolute.shape[0], q.shape[0])
    _finish(frames, revolute, pitch, mimic, joints, params, target, reference, state, q, buffers)
