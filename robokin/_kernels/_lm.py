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

from ._jit import jit
from ._linalg import PINV_RCOND, cholesky, orthogonalise, pseudo_inverse, solve_spd
from ._poe import tip_and_space_jacobian, tip_pose
from ._so3 import pose_error, pose_gap, rotation_error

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
    "admit",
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
def _task_error(T: Floats, target: Floats, params: Floats, e: Floats) -> tuple[int, float, float]:
    """Masked task error e = (ω, v/L) into ``e`` and the constrained error norms.

    Returns:
        ``(rows, orientation error [rad], position error [m])``.
    """
    cos_t, ax, ay, az, vx, vy, vz = pose_gap(T, target)
    wx, wy, wz = rotation_error(T, target, cos_t, ax, ay, az, params[P_SMALL_ANGLE], params[P_TINY_SIN])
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
        solve_spd(a, b, count, out, low, y)
        return
    for i in range(rows):
        for j in range(i, rows):
            acc = 0.0
            for p in range(count):
                acc += jt[i, cols[p]] * jt[j, cols[p]]
            a[i, j] = acc
            a[j, i] = acc
        a[i, i] += lam
    solve_spd(a, e, rows, b, low, y)
    for p in range(count):
        acc = 0.0
        for r in range(rows):
            acc += jt[r, cols[p]] * b[r]
        out[p] = acc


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
    if cholesky(g, size, r2 * trace, low):
        return False
    if not cholesky(g, size, r2 * trace / size, low):
        return True
    return _singular_values_ratio(jt, rows) <= ratio


@jit
def _singular_values_ratio(jt: Floats, rows: int) -> float:
    """σ_min / σ_max of ``jt[:rows]`` by one-sided Jacobi rotations (:func:`orthogonalise`).

    The min(rows, n) columns of J (or of Jᵀ) are rotated until orthogonal; the singular values
    are then their norms, accurate to relative precision even when tiny.
    """
    n = jt.shape[1]
    wide = rows <= n
    length, cols = (n, rows) if wide else (rows, n)
    b = np.empty((length, cols))
    for i in range(rows):
        for j in range(n):
            if wide:
                b[j, i] = jt[i, j]
            else:
                b[i, j] = jt[i, j]
    orthogonalise(b, np.empty((cols, cols)))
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
def admit(joints: Floats, q: Floats) -> None:
    """Wrap and clamp ``q`` ``(n,)`` into the limits, in place (how a caller's seed is taken)."""
    for i in range(q.shape[0]):
        x = _wrap(q[i], joints[J_WRAP_LOW, i], joints[J_WRAP_HIGH, i])
        q[i] = min(max(x, joints[J_LOWER, i]), joints[J_UPPER, i])


@jit
def _outside(joints: Floats, q: Floats, i: int) -> bool:
    return q[i] < joints[J_LOWER, i] or q[i] > joints[J_UPPER, i]


@jit
def _freeze(
    joints: Floats, q: Floats, new: Floats, violated: Bools, frozen: Bools, fixed: Floats, free: Ints
) -> int:
    """Freeze the ``violated`` joints: ``fixed`` = their move onto the limit, ``free`` the others.

    Returns:
        The number of free joints (a function result, so that numba types the count as a
        plain int: a counter started at the literal 0 and passed on directly makes it compile
        its callees a second time for the literal).
    """
    count = 0
    for i in range(q.shape[0]):
        frozen[i] = frozen[i] or violated[i]
        if frozen[i]:
            fixed[i] = min(max(new[i], joints[J_LOWER, i]), joints[J_UPPER, i]) - q[i]
        else:
            fixed[i] = 0.0
            free[count] = i
            count += 1
    return count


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
        count = _freeze(joints, q, new, violated, frozen, fixed, free)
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
    cols = np.empty(n, dtype=np.int64)
    for i in range(n):
        cols[i] = i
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
    pinv = np.empty((n, rows))
    pseudo_inverse(scaled, PINV_RCOND, pinv)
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
    current = np.empty(n)
    best = np.empty(n)
    _copy(q, current)
    _copy(q, best)
    used = 0
    _pose_jacobian(frames, revolute, pitch, mimic, params, current, qi, raw, T, js_raw, js)
    for _ in range(int(params[P_MAX_ITERATIONS])):
        rows, err_w, err_p = _task_error(T, target, params, e)
        ok = err_w <= tol_w and err_p <= tol_p
        if ok:
            _copy(current, best)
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
        admit(joints, current)
        _pose_jacobian(frames, revolute, pitch, mimic, params, current, qi, raw, T, js_raw, js)
        used += 1
    _, err_w, err_p = _task_error(T, target, params, e)
    if err_w <= tol_w and err_p <= tol_p:
        _copy(current, best)
    _copy(best, q)
    return used


# ---------------------------------------------------------------------------- drivers


@jit
def _buffers(k: int, n: int) -> Buffers:
    """Scratch arrays of one solve.

    Kinematics, task error and Jacobian, steps, and the linear algebra's Gram matrix,
    right-hand side and factor.
    """
    size = max(6, n)
    lin = (np.empty((size, size)), np.empty(size), np.empty((size, size)), np.empty(size))
    return (
        np.empty(k), np.empty((4, 4)), np.empty((4, 4)), np.empty((6, k)), np.empty((6, n)),
        np.empty((6, n)), np.empty(6), np.empty(n), np.empty(n), np.empty(n), lin,
    )  # fmt: skip


@jit
def _copy(source: Floats, out: Floats) -> None:
    """``out[:] = source`` for ``(n,)`` arrays.

    A loop, because numba's slice assignment brings its shape-mismatch error path (string
    formatting) into the compile, seconds of it on an empty cache.
    """
    for i in range(out.shape[0]):
        out[i] = source[i]


@jit
def _start(joints: Floats, params: Floats, target: Floats, row: Floats, shift: float, q: Floats) -> None:
    """``q`` = a start configuration: ``row``, its huge prismatic joints shifted toward the target.

    ``shift``: 1.0 to shift them (a random start), 0.0 to keep the row as it is.
    """
    _copy(row, q)
    if shift != 0.0 and params[P_HUGE] != 0.0:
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
    shift: float,
    restarting: float,
    state: Floats,
    best_q: Floats,
    buffers: Buffers,
) -> None:
    """Attempts from the rows of ``starts`` until one converges (then refined) or the budget is spent.

    ``shift`` (1.0 / 0.0): shift the huge prismatic joints of each start toward the target.
    ``restarting`` (1.0 / 0.0): each attempt counts as a restart (and needs one left in the budget).
    The flags are floats because numba compiles a callee once per *literal* bool or int argument
    (a call with ``True`` and one with ``False`` would be two compilations of the whole search).
    ``state`` and ``best_q`` carry the search over calls (best E, iterations, restarts, outcome).
    """
    n = best_q.shape[0]
    q = np.empty(n)
    max_restarts = params[P_MAX_RESTARTS]
    for s in range(starts.shape[0]):
        if restarting != 0.0:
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
            _copy(q, best_q)
            state[S_CONVERGED] = 1.0
            state[S_DONE] = 1.0
            return
        if energy < state[S_BEST_ENERGY]:
            state[S_BEST_ENERGY] = energy
            _copy(q, best_q)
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
    state[S_POSITION_ERROR], state[S_ORIENTATION_ERROR] = pose_error(T, target)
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
    for i in range(S_SIZE):
        state[i] = 0.0
    state[S_BEST_ENERGY] = math.inf
    if random:
        _copy(joints[J_CENTRE], reference)
        first = seed
    else:
        _copy(seed, reference)
        admit(joints, reference)
        first = reference
    shift = 1.0 if random else 0.0
    _start(joints, params, target, first, shift, q_out)
    starts = np.empty((1, first.shape[0]))
    _copy(first, starts[0])
    _run(frames, revolute, pitch, mimic, joints, params, target, starts, shift, 0.0, state, q_out, buffers)
    if state[S_DONE] == 0.0:
        _run(
            frames, revolute, pitch, mimic, joints, params, target, restarts, 1.0, 1.0, state, q_out, buffers
        )  # fmt: skip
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
    flags = (1.0 if shift else 0.0, 1.0 if restarting else 0.0)
    _run(frames, revolute, pitch, mimic, joints, params, target, starts, *flags, state, best_q, buffers)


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
