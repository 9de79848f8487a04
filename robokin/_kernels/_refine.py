"""Compiled repair of closed-form leaves on the true chain: Newton–Raphson steps, rank, duplicates.

On approximate geometry (a vendor file with rounded constants) the closed-form tree runs on
idealised axes and every leaf is then refined on the true chain by :func:`refine`, one call for
every leaf of every target (a loop over :func:`_refine_leaf`, the one source of the method):

1. **Chord Newton** (MR §6.2 with a frozen Jacobian): the task Jacobian J at the leaf is inverted
   once — directly (LU with partial pivoting) where its Frobenius condition number is below
   1/rcond, else as a pseudoinverse truncated at rcond (one-sided Jacobi SVD) — and reused,
   Δθ = J⁺ e with e = (½ vee(R_t Rᵀ − R R_tᵀ), p_t − p). A step is kept only where it lowers the
   error relative to the tolerances; a step that did not contract the error by ``contraction``
   gets the Jacobian at the current θ (Newton's method proper). Once converged, one more step is
   tried and kept if it lowers the error (the joints then sit at rounding error, not merely
   within the pose tolerance: near a singularity a pose error ε leaves them ε/σ_min off).
2. **Plain Newton** from the leaf (fresh Jacobian each step, every step accepted) for a leaf the
   masked steps lost: near a singularity of the idealised tree no error-lowering step may exist.
3. **Local Newton** (:func:`local_newton`, body twist, truncated pseudoinverse, steps kept only
   while the error falls), which stays on the leaf's branch, then the book's Newton in body form
   (:func:`_book`: the exact log twist, every step taken), which may change branch.
4. **Near-null search** (:func:`_trace`) for the slots of a target whose leaf was lost or met a
   root another leaf had found: near a singularity of the true chain (the PUMA 560's folded arm,
   wrist centre near axis 2) a rounding of 1e-5 moves the true roots up to radians from the
   idealised leaves, along the curve on which the true Jacobian is nearly singular. That curve
   (the five well-conditioned task equations held, e ∥ u_min) is followed from the leaf in both
   directions by predictor steps along v_min and rank-(r − 1) Newton corrections; where the
   remaining residual uₘᵢₙᵀ e changes sign a root lies between, and Newton from there finds it.
   New roots (distinct from every root of the target) fill the free slots.

The task rows are (ω, v of the tip point) in base axes: column k is (zₖ, zₖ × (p − oₖ)) for a
revolute joint (MR eq. 5.11 with the velocity taken at the tip point), or the three velocity rows
alone for a position task. The chain is given as in :mod:`._poe` (``first``, ``steps``,
``revolute``, ``pitch``); the tolerances and tuning constants in one ``params`` array (``P_*``).
Every function runs uncompiled (``NUMBA_DISABLE_JIT=1``) with the same results.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ._jit import jit
from ._linalg import invert, jacobi_svd, truncated_pinv
from ._poe import space_to_body, tip_and_space_jacobian, tip_pose
from ._so3 import error_twist

Floats = NDArray[np.float64]
Bools = NDArray[np.bool_]
Ints = NDArray[np.int64]
#: The true chain as :mod:`._poe` reads it: G₁ ``(4, 4)``, Kₖ ``(n, 4, 4)``, revolute flags, pitches.
Chain = tuple[Floats, Floats, Bools, Floats]
#: Linear-algebra work arrays (:func:`_work`).
Work = tuple[Floats, Floats, Floats, Floats, Ints, Floats, Floats, Floats]
#: One leaf's work arrays (:func:`_frames`): tip pose ``(4, 4)``, space Jacobian ``(6, n)``, task
#: Jacobian ``(r, n)``, its inverse ``(n, r)``, residuals ``(12,)``, two joint vectors ``(n,)``.
Frames = tuple[Floats, Floats, Floats, Floats, Floats, Floats, Floats]

__all__ = [
    "P_BOOK_OMEGA",
    "P_BOOK_V",
    "P_CONTRACTION",
    "P_MAX_ITERATIONS",
    "P_NEGLIGIBLE",
    "P_ORIENTATION",
    "P_POLISHED",
    "P_POSITION",
    "P_POSITION_ROWS",
    "P_RCOND",
    "P_SAME",
    "P_SIZE",
    "P_SQRT_SINGULAR",
    "P_TRACE_LENGTH",
    "P_TRACE_STEP",
    "Scratch",
    "dedupe",
    "dedupe_target",
    "local_newton",
    "norms",
    "refine",
    "refine_target",
    "relative_error",
    "rotation_angle",
    "scratch",
    "singular_at",
]

#: ``params`` layout: position tolerance [m], orientation tolerance [rad], √singularity tolerance,
#: iteration cap, 1.0 for position rows, the convergence threshold (relative to the tolerances),
#: the contraction a chord step must reach, the pseudoinverse's relative cut-off, the size [rad or
#: m] of a last step below which it is not evaluated, the largest joint difference [rad or m] of
#: one solution, the step and length [rad or m] of the near-null search (:func:`_trace`), and the
#: book Newton–Raphson's twist tolerances εω [rad] and εv [m] (:func:`_book`).
P_POSITION = 0
P_ORIENTATION = 1
P_SQRT_SINGULAR = 2
P_MAX_ITERATIONS = 3
P_POSITION_ROWS = 4
P_POLISHED = 5
P_CONTRACTION = 6
P_RCOND = 7
P_NEGLIGIBLE = 8
P_SAME = 9
P_TRACE_STEP = 10
P_TRACE_LENGTH = 11
P_BOOK_OMEGA = 12
P_BOOK_V = 13
P_SIZE = 14

_INV_SQRT2 = 1.0 / math.sqrt(2.0)
# ‖R − R_target‖_F = 2√2 sin(θ/2): the factor from the Frobenius norm to sin(θ/2).
_HALF_CHORD = 0.25 * math.sqrt(2.0)
# Entries of an inverse are bounded by this for its condition number (‖J⁻¹‖_F may overflow).
_HUGE = 1e100


# ---------------------------------------------------------------------------------- small linear algebra


@jit
def _pseudoinverse(a: Floats, rcond: float, work: Work, out: Floats) -> float:
    """``out`` ``(c, r)``: a⁻¹ where ``a`` is square and well conditioned, else the truncated pinv.

    Returns a lower bound of σ_min / σ_max: 1 / the Frobenius condition number ‖a‖_F ‖a⁻¹‖_F
    for the direct inverse (taken when that number is below 1/rcond, where the truncation would
    keep every singular value anyway), the exact ratio where the SVD was taken.
    """
    r, c = a.shape
    _, _, _, lu, perm, pb, pw, ps = work
    if r == c and invert(a, lu, perm, out):
        norm = 0.0
        inverse = 0.0
        finite = True
        for i in range(c):
            for j in range(c):
                norm += a[i, j] * a[i, j]
                x = out[i, j]
                if not math.isfinite(x):
                    finite = False
                x = min(max(x, -_HUGE), _HUGE)
                inverse += x * x
        condition = math.sqrt(norm) * math.sqrt(inverse)
        if finite and condition < 1.0 / rcond:
            return 1.0 / condition
    return truncated_pinv(a, rcond, pb, pw, ps, out)


@jit
def _work(rows: int, n: int) -> Work:
    """The linear-algebra work arrays.

    The SVD's W ``(rows, n)``, V ``(n, n)`` and σ ``(n,)``; LU ``(n, n)`` and its pivots; and the
    pseudo-inverse's (:func:`._linalg.truncated_pinv`, k = min(rows, n)): ``(max(rows, n), k)``,
    ``(k, k)``, ``(k,)``.
    """
    k = min(rows, n)
    return (
        np.empty((rows, n)),
        np.empty((n, n)),
        np.empty(n),
        np.empty((n, n)),
        np.empty(n, dtype=np.int64),
        np.empty((max(rows, n), k)),
        np.empty((k, k)),
        np.empty(k),
    )


@jit
def _singular(task: Floats, params: Floats, work: Work, inverse: Floats) -> bool:
    """Whether ``task`` ``(r, n)`` loses rank: σ_min(r, n) ≤ √singularity_tolerance · σ_max.

    A square matrix is decided from its inverse where that is clear: the Frobenius condition
    number κ_F = ‖J‖_F ‖J⁻¹‖_F bounds the ratio, 1/κ_F ≤ σ_min/σ_max ≤ n/κ_F; the SVD is taken
    only inside that band (and for non-square rows). ``inverse`` ``(n, r)`` is a work array.
    """
    r, n = task.shape
    threshold = params[P_SQRT_SINGULAR]
    w, v, s, lu, perm, _, _, _ = work
    if r == n:
        if not invert(task, lu, perm, inverse):
            return True
        norm = 0.0
        norm_inverse = 0.0
        for i in range(n):
            for j in range(n):
                norm += task[i, j] * task[i, j]
                norm_inverse += inverse[i, j] * inverse[i, j]
        condition = math.sqrt(norm) * math.sqrt(norm_inverse)
        if math.isfinite(condition):
            if threshold * condition < 1.0:
                return False
            if threshold * condition >= n:
                return True
    jacobi_svd(task, w, v, s)
    top = 0.0
    for k in range(n):
        top = max(top, s[k])
    return s[_weakest(s, r)] <= threshold * top


# ---------------------------------------------------------------------------------- the task


@jit
def _task(
    first: Floats,
    steps: Floats,
    revolute: Bools,
    pitch: Floats,
    q: Floats,
    tip: Floats,
    space: Floats,
    task: Floats,
) -> None:
    """Tip pose ``tip`` ``(4, 4)`` and task Jacobian ``task`` ``(r, n)`` (r = 6 or 3) at ``q``.

    ``space`` ``(6, n)`` receives the space Jacobian; the task rows are ω and the tip point's
    velocity v + ω × p (the velocity rows alone when r = 3).
    """
    tip_and_space_jacobian(first, steps, revolute, pitch, q, tip, space)
    top = task.shape[0] - 3
    px = tip[0, 3]
    py = tip[1, 3]
    pz = tip[2, 3]
    for k in range(q.shape[0]):
        wx = space[0, k]
        wy = space[1, k]
        wz = space[2, k]
        task[top, k] = space[3, k] + wy * pz - wz * py
        task[top + 1, k] = space[4, k] + wz * px - wx * pz
        task[top + 2, k] = space[5, k] + wx * py - wy * px
        if top:
            task[0, k] = wx
            task[1, k] = wy
            task[2, k] = wz


@jit
def _residual(tip: Floats, target: Floats, params: Floats, e: Floats) -> float:
    """Residual ``e`` ``(r,)`` at pose ``tip`` and the error relative to the tolerances.

    The residual is (½ vee(R_t Rᵀ − R R_tᵀ), p_t − p) (the velocity rows alone when r = 3); the
    error is the larger of ‖Δp‖ / position tolerance and θ / orientation tolerance with
    θ = ‖R − R_t‖_F / √2 (the angle to a relative θ²/24: the errors compared here are small).
    """
    top = e.shape[0] - 3
    position = 0.0
    for i in range(3):
        d = target[i, 3] - tip[i, 3]
        e[top + i] = d
        position += d * d
    error = math.sqrt(position) / params[P_POSITION]
    if not top:
        return error
    frobenius = 0.0
    for i in range(3):
        for j in range(3):
            d = tip[i, j] - target[i, j]
            frobenius += d * d
    # E = R_t Rᵀ: E_ij = Σₖ R_t[i, k] R[j, k].
    e21 = target[2, 0] * tip[1, 0] + target[2, 1] * tip[1, 1] + target[2, 2] * tip[1, 2]
    e12 = target[1, 0] * tip[2, 0] + target[1, 1] * tip[2, 1] + target[1, 2] * tip[2, 2]
    e02 = target[0, 0] * tip[2, 0] + target[0, 1] * tip[2, 1] + target[0, 2] * tip[2, 2]
    e20 = target[2, 0] * tip[0, 0] + target[2, 1] * tip[0, 1] + target[2, 2] * tip[0, 2]
    e10 = target[1, 0] * tip[0, 0] + target[1, 1] * tip[0, 1] + target[1, 2] * tip[0, 2]
    e01 = target[0, 0] * tip[1, 0] + target[0, 1] * tip[1, 1] + target[0, 2] * tip[1, 2]
    e[0] = 0.5 * (e21 - e12)
    e[1] = 0.5 * (e02 - e20)
    e[2] = 0.5 * (e10 - e01)
    angle = math.sqrt(frobenius) * _INV_SQRT2 / params[P_ORIENTATION]
    return max(error, angle)


@jit
def _relative_error(tip: Floats, target: Floats, params: Floats, position_only: bool) -> float:
    """The larger of ‖Δp‖ and the rotation angle, each over its tolerance (exact angle, any size)."""
    position = 0.0
    frobenius = 0.0
    for i in range(3):
        d = tip[i, 3] - target[i, 3]
        position += d * d
        for j in range(3):
            d = tip[i, j] - target[i, j]
            frobenius += d * d
    error = math.sqrt(position) / params[P_POSITION]
    if position_only:
        return error
    return max(error, rotation_angle(math.sqrt(frobenius)) / params[P_ORIENTATION])


@jit
def rotation_angle(frobenius: float) -> float:
    """The angle θ [rad] of Rᵀ R_target from ‖R − R_target‖_F = 2√2 sin(θ/2), exact on [0, π]."""
    return 2.0 * math.asin(min(frobenius * _HALF_CHORD, 1.0))


@jit
def _step(inverse: Floats, e: Floats, q: Floats, out: Floats) -> bool:
    """``out`` = q + J⁺ e; returns whether every entry is finite."""
    finite = True
    for j in range(q.shape[0]):
        x = q[j]
        for i in range(e.shape[0]):
            x += inverse[j, i] * e[i]
        out[j] = x
        finite = finite and math.isfinite(x)
    return finite


# ---------------------------------------------------------------------------------- one leaf


@jit
def _twist_step(
    tip: Floats,
    space: Floats,
    task: Floats,
    target: Floats,
    q: Floats,
    params: Floats,
    inverse: Floats,
    twist: Floats,
    trial: Floats,
    work: Work,
    book: float,
) -> bool:
    """One Newton–Raphson step θ + J⁺ V from ``q`` into ``trial``, J and T(θ) already evaluated.

    V is the body twist log(T⁻¹ T_target) with the body Jacobian (``space`` turned in place), or
    the tip's position gap with the position rows of ``task``; J⁺ is truncated at
    ``params[P_RCOND]``. With ``book`` > 0 no step is taken where the book's criterion holds
    (‖ω_b‖ ≤ εω and ‖v_b‖ ≤ εv, or ‖Δp‖ ≤ εv): ``twist[0]`` is then set to NaN.

    Returns:
        False where the step is not finite.
    """
    _, _, _, _, _, pb, pw, ps = work
    if task.shape[0] == 3:
        for i in range(3):
            twist[i] = target[i, 3] - tip[i, 3]
        if book > 0.0 and math.sqrt(twist[0] ** 2 + twist[1] ** 2 + twist[2] ** 2) <= params[P_BOOK_V]:
            twist[0] = math.nan
            return True
        truncated_pinv(task, params[P_RCOND], pb, pw, ps, inverse)
        return _step(inverse, twist[:3], q, trial)
    error_twist(tip, target, True, twist)
    if book > 0.0:
        omega = math.sqrt(twist[0] ** 2 + twist[1] ** 2 + twist[2] ** 2)
        speed = math.sqrt(twist[3] ** 2 + twist[4] ** 2 + twist[5] ** 2)
        if omega <= params[P_BOOK_OMEGA] and speed <= params[P_BOOK_V]:
            twist[0] = math.nan
            return True
    space_to_body(tip, space)
    truncated_pinv(space, params[P_RCOND], pb, pw, ps, inverse)
    return _step(inverse, twist[:6], q, trial)


@jit
def _local(
    chain: Chain,
    target: Floats,
    q: Floats,
    max_steps: int,
    params: Floats,
    frames: Frames,
    work: Work,
) -> tuple[int, float]:
    """:func:`local_newton` on work arrays; ``q`` is replaced by the best point in place."""
    first, steps, revolute, pitch = chain
    tip, space, task, inverse, twist, trial, _ = frames
    position_rows = task.shape[0] == 3
    _task(first, steps, revolute, pitch, q, tip, space, task)
    worst = _relative_error(tip, target, params, position_rows)
    kept = 0
    while kept < max_steps and worst > params[P_POLISHED]:
        finite = _twist_step(tip, space, task, target, q, params, inverse, twist, trial, work, -1.0)
        if not finite:
            break
        _task(first, steps, revolute, pitch, trial, tip, space, task)
        now = _relative_error(tip, target, params, position_rows)
        if not now < worst:
            break
        q[:] = trial
        worst = now
        kept += 1
    return kept, worst


@jit
def _book(
    chain: Chain, target: Floats, q: Floats, max_steps: int, params: Floats, frames: Frames, work: Work
) -> int:
    """Newton–Raphson in body form (MR §6.2.2) from ``q``, in place.

    Every step is taken: θ ← θ + J_b⁺ V_b with V_b = log(T⁻¹ T_target), the exact twist (the
    residual of :func:`_residual` is its first-order form, which misleads far from the root),
    and J_b⁺ truncated at ``params[P_RCOND]`` (tip position and velocity rows for position rows).
    It may change branch (duplicates are removed by the caller); revolute joints are kept
    within (−π, π] (whole turns taken off after each step).

    Returns:
        The steps taken to bring the error below ``params[P_POLISHED]`` or to meet the book's
        criterion ‖ω_b‖ ≤ εω and ‖v_b‖ ≤ εv (``params[P_BOOK_OMEGA]``, ``params[P_BOOK_V]``;
        position rows: ‖Δp‖ ≤ εv) within the tolerances, or −1 (``q`` is then left at the last
        iterate).
    """
    first, steps, revolute, pitch = chain
    tip, space, task, inverse, twist, trial, _ = frames
    position_rows = task.shape[0] == 3
    for step in range(max_steps + 1):
        _task(first, steps, revolute, pitch, q, tip, space, task)
        error = _relative_error(tip, target, params, position_rows)
        if error <= params[P_POLISHED]:
            return step
        if step == max_steps or not math.isfinite(error):
            break
        finite = _twist_step(tip, space, task, target, q, params, inverse, twist, trial, work, 1.0)
        if finite and twist[0] != twist[0]:  # the book's criterion is met: no step taken
            return step if error <= 1.0 else -1  # accepted only within the tolerances
        if not finite:
            break
        for m in range(q.shape[0]):  # revolute joints back to (−π, π]: far steps may leave turns behind
            x = trial[m]
            if revolute[m]:
                x -= 2.0 * math.pi * np.rint(x * (0.5 / math.pi))
            q[m] = x
    return -1


@jit
def _refine_leaf(
    chain: Chain, target: Floats, q0: Floats, params: Floats, q: Floats, frames: Frames, work: Work
) -> tuple[bool, int, bool]:
    """Refine one leaf ``q0`` towards ``target`` (steps 1–3 of the module docstring) into ``q``.

    Returns:
        ``(converged, steps kept, singular)``: ``singular`` is the rank test of
        :func:`singular_at` at the answer, skipped where the σ ratio of the last inverted
        Jacobian clears the threshold by 10× the distance moved (J is Lipschitz in θ at unit
        rate relative to its norm, so the ratio changes by about that much).
    """
    first, steps, revolute, pitch = chain
    tip, space, task, inverse, e, trial, x = frames
    rows = task.shape[0]
    residual = e[:rows]
    trial_e = e[rows : 2 * rows]
    polished = params[P_POLISHED]
    rcond = params[P_RCOND]
    max_iterations = int(params[P_MAX_ITERATIONS])
    q[:] = q0
    _task(first, steps, revolute, pitch, q, tip, space, task)
    error = _residual(tip, target, params, residual)
    ratio = _pseudoinverse(task, rcond, work, inverse)
    kept = 0
    fresh = True  # the inverse is the one at the current q
    for _ in range(max_iterations):
        if not error > polished:
            break
        _step(inverse, residual, q, trial)
        tip_pose(first, steps, revolute, pitch, trial, tip)
        trial_error = _residual(tip, target, params, trial_e)
        if trial_error < error:  # False for NaN
            before = error
            q[:] = trial
            residual[:] = trial_e
            error = trial_error
            kept += 1
            fresh = False
            if error <= polished or error <= params[P_CONTRACTION] * before:
                continue
        elif fresh:  # no better step with the Jacobian at q: the leaf is done
            break
        # A stale Jacobian that did not improve, or a step that contracted the error by less
        # than P_CONTRACTION: the Jacobian at the current q (near a singularity, a large deviation).
        _task(first, steps, revolute, pitch, q, tip, space, task)
        ratio = _pseudoinverse(task, rcond, work, inverse)
        fresh = True
    converged = error <= polished
    if converged:
        # One more step: the joints then sit at rounding error rather than within the threshold
        # (a pose error ε leaves them ε/σ_min off, 1e-9 rad near a wrist singularity).
        _step(inverse, residual, q, trial)
        size = 0.0
        for j in range(q.shape[0]):
            size = max(size, abs(trial[j] - q[j]))
        if size > params[P_NEGLIGIBLE]:  # else the joints are that close to the root already
            tip_pose(first, steps, revolute, pitch, trial, tip)
            if _residual(tip, target, params, trial_e) < error:
                q[:] = trial
    else:  # plain Newton from the leaf: every step taken, a fresh Jacobian each
        x[:] = q0
        for step in range(1, max_iterations + 1):
            _task(first, steps, revolute, pitch, x, tip, space, task)
            error = _residual(tip, target, params, residual)
            if error <= polished:
                q[:] = x
                converged = True
                kept = step - 1
                break
            if not math.isfinite(error):
                break
            _pseudoinverse(task, rcond, work, inverse)
            _step(inverse, residual, x, trial)
            x[:] = trial
    if not converged:  # local Newton from the leaf, staying on its branch
        x[:] = q0
        local_steps, worst = _local(chain, target, x, max_iterations, params, frames, work)
        if worst <= polished:
            q[:] = x
            converged = True
            kept = local_steps
            ratio = 0.0  # decide the rank at the answer
    if not converged:  # the book's Newton–Raphson from the leaf (body twist, every step taken)
        x[:] = q0
        book = _book(chain, target, x, max_iterations, params, frames, work)
        if book >= 0:
            q[:] = x
            converged = True
            kept = book
            ratio = 0.0
    moved = 0.0
    for j in range(q.shape[0]):
        moved = max(moved, abs(q[j] - q0[j]))
    singular = False
    if converged and ratio <= params[P_SQRT_SINGULAR] + 10.0 * moved:
        _task(first, steps, revolute, pitch, q, tip, space, task)
        singular = _singular(task, params, work, inverse)
    return converged, kept, singular


@jit
def _weakest(s: Floats, rows: int) -> int:
    """The index of the min(rows, c)-th largest of unsorted singular values ``s`` ``(c,)``."""
    c = s.shape[0]
    keep = min(rows, c)
    for k in range(c):
        larger = 0
        for j in range(c):
            if s[j] > s[k] or (s[j] == s[k] and j < k):
                larger += 1
        if larger == keep - 1:
            return k
    return 0


@jit
def _distinct(x: Floats, roots: Floats, count: int, revolute: Bools, same: float) -> bool:
    """Whether ``x`` differs (revolute joints modulo 2π) by more than ``same`` from ``roots[:count]``."""
    for j in range(count):
        equal = True
        for m in range(x.shape[0]):
            d = x[m] - roots[j, m]
            if revolute[m]:
                d -= 2.0 * math.pi * np.rint(d * (0.5 / math.pi))
            if not abs(d) <= same:  # False for NaN
                equal = False
                break
        if equal:
            return False
    return True


@jit
def _trace(
    chain: Chain,
    target: Floats,
    q0: Floats,
    params: Floats,
    roots: Floats,
    count: int,
    capacity: int,
    frames: Frames,
    work: Work,
    x: Floats,
    out: Floats,
) -> int:
    """Step 4 of the module docstring from ``q0``: new roots appended to ``roots``; returns the count.

    The curve is followed in both directions for ``params[P_TRACE_LENGTH]`` in steps of
    ``params[P_TRACE_STEP]`` (along the unit v_min, so in joint space). At each point x the
    task Jacobian's SVD gives v_min, u_min and the correction Δ = Σₖ≠min vₖ uₖᵀ e / σₖ (the
    rank-(r − 1) Newton step, which leaves uₘᵢₙᵀ e unchanged to first order, so g = uₘᵢₙᵀ e is
    read before it). A sign change of g between two points brackets a root; :func:`_refine_leaf`
    from the later point converges onto it. Stops when ``capacity`` roots are held.

    Args:
        chain: The true chain (see :data:`Chain`).
        target: ``(4, 4)`` the target pose.
        q0: ``(n,)`` the leaf the search starts from [rad or m].
        params: ``(P_SIZE,)`` tolerances and tuning constants.
        roots: ``(B, n)`` the target's distinct roots; rows ``count`` to ``capacity`` receive the
            new ones.
        count: Rows of ``roots`` held on entry.
        capacity: Rows of ``roots`` that may be filled.
        frames: One leaf's work arrays (:func:`_frames`).
        work: Linear-algebra work arrays (:func:`_work`).
        x: ``(n,)`` work array (the point on the curve).
        out: ``(n,)`` work array (a root).
    """
    first, steps, revolute, pitch = chain
    tip, space, task, _, e, _, _ = frames
    w, v, s, _, _, _, _, _ = work
    rows = task.shape[0]
    n = q0.shape[0]
    residual = e[:rows]
    h = params[P_TRACE_STEP]
    rcond = params[P_RCOND]
    same = params[P_SAME]
    direction = np.zeros(n)
    leaf = np.empty(n)
    for sign in (1.0, -1.0):
        x[:] = q0
        g_before = 0.0
        for step in range(int(params[P_TRACE_LENGTH] / h) + 1):
            if step:  # predictor along the curve
                for m in range(n):
                    x[m] += sign * h * direction[m]
            _task(first, steps, revolute, pitch, x, tip, space, task)
            _residual(tip, target, params, residual)
            jacobi_svd(task, w, v, s)
            weak = _weakest(s, rows)
            top = 0.0
            for k in range(n):
                top = max(top, s[k])
            if not top > 0.0:
                break
            dot = 0.0
            for m in range(n):
                dot += v[m, weak] * direction[m]
            flip = -1.0 if step and dot < 0.0 else 1.0  # keep v_min (and u_min) oriented
            g = 0.0
            for i in range(rows):
                g += w[i, weak] * residual[i]
            g *= flip
            for m in range(n):
                direction[m] = flip * v[m, weak]
            for k in range(n):  # corrector: the rank-(r − 1) Newton step
                if k == weak or not s[k] > rcond * top:
                    continue
                f = 0.0
                for i in range(rows):
                    f += w[i, k] * residual[i]
                f /= s[k] * s[k]
                for m in range(n):
                    x[m] += f * v[m, k]
            finite = True
            for m in range(n):
                finite = finite and math.isfinite(x[m])
            if not finite:
                break
            if step and (g > 0.0) != (g_before > 0.0):
                leaf[:] = x
                done, _, _ = _refine_leaf(chain, target, leaf, params, out, frames, work)
                if done and _distinct(out, roots, count, revolute, same):
                    roots[count] = out
                    count += 1
                    if count >= capacity:
                        return count
            g_before = g
    return count


# ---------------------------------------------------------------------------------- entry points


@jit
def _frames(rows: int, n: int) -> Frames:
    """One leaf's work arrays (see :data:`Frames`)."""
    return (
        np.empty((4, 4)),
        np.empty((6, n)),
        np.empty((rows, n)),
        np.empty((n, rows)),
        np.empty(12),
        np.empty(n),
        np.empty(n),
    )


#: Work arrays of :func:`refine_target` (:func:`scratch`): one leaf's frames, the linear-algebra
#: work, two joint vectors, the leaves as given and the roots ``(B, n)``, the free slots ``(B,)``.
Scratch = tuple[Frames, Work, Floats, Floats, Floats, Floats, Ints]


@jit
def scratch(rows: int, b_count: int, n: int) -> Scratch:
    """The work arrays of :func:`refine_target` for ``b_count`` leaves of ``n`` joints."""
    return (
        _frames(rows, n),
        _work(rows, n),
        np.empty(n),
        np.empty(n),
        np.empty((b_count, n)),
        np.empty((b_count, n)),
        np.empty(b_count, dtype=np.int64),
    )


@jit
def refine_target(
    chain: Chain,
    target: Floats,
    q: Floats,
    ok: Bools,
    params: Floats,
    converged: Bools,
    iterations: Ints,
    singular: Bools,
    work_arrays: Scratch,
) -> int:
    """Refine the leaves ``q`` ``(B, n)`` with ``ok`` of one ``(4, 4)`` target, in place.

    Steps 1–3 of the module docstring on each leaf, then step 4 for the slots whose leaf was
    lost or met a root found already. The arguments are one target's rows of :func:`refine`'s;
    ``work_arrays`` is :func:`scratch` for B leaves.

    Returns:
        The number of ``ok`` leaves that did not converge and whose slot step 4 did not fill.
    """
    first, steps, revolute, pitch = chain
    frames, work, out, x, leaves, roots, free = work_arrays
    b_count = q.shape[0]
    leaves[:b_count] = q
    count = 0
    spare = 0  # slots whose leaf was lost or met a root found already
    for b in range(b_count):
        converged[b] = False
        if not ok[b]:
            continue
        done, kept, flag = _refine_leaf(chain, target, q[b], params, out, frames, work)
        if done:
            converged[b] = True
            q[b] = out
            iterations[b] = kept
            singular[b] = flag
            if _distinct(out, roots, count, revolute, params[P_SAME]):
                roots[count] = out
                count += 1
                continue
        free[spare] = b
        spare += 1
    lost = 0
    if spare:  # step 4: roots the leaves missed, into the spare slots
        held = count
        filled = 0
        for j in range(spare):
            if filled == spare:
                break
            count = _trace(
                chain, target, leaves[free[j]], params, roots, count, held + spare, frames, work, x, out
            )
            while filled < spare and held + filled < count:
                b = free[filled]
                q[b] = roots[held + filled]
                converged[b] = True
                iterations[b] = 0
                _task(first, steps, revolute, pitch, q[b], frames[0], frames[1], frames[2])
                singular[b] = _singular(frames[2], params, work, frames[3])
                filled += 1
        for j in range(filled, spare):
            if not converged[free[j]]:
                lost += 1
    return lost


@jit
def refine(
    first: Floats,
    steps: Floats,
    revolute: Bools,
    pitch: Floats,
    T: Floats,
    q: Floats,
    ok: Bools,
    params: Floats,
    converged: Bools,
    iterations: Ints,
    singular: Bools,
) -> int:
    """Refine every leaf of N targets with ``ok`` on the true chain, in place (:func:`refine_target` each).

    Args:
        first: ``(4, 4)`` G₁ of the true chain (:mod:`._poe`).
        steps: ``(n, 4, 4)`` its Kₖ.
        revolute: ``(n,)`` True for revolute joints.
        pitch: ``(n,)`` screw pitches [m/rad].
        T: ``(N, 4, 4)`` targets.
        q: ``(N, B, n)`` leaves [rad or m]; the refined values replace the converged ones.
        ok: ``(N, B)`` which leaves have a root (others are skipped).
        params: ``(P_SIZE,)`` tolerances and tuning constants (``P_*``).
        converged: ``(N, B)`` receives whether each leaf converged (False where not ``ok``).
        iterations: ``(N, B)`` receives the steps kept per converged leaf.
        singular: ``(N, B)`` receives the true chain's rank test of each converged leaf.

    Returns:
        The number of ``ok`` leaves that did not converge (their ``q`` is left as given) and
        whose slot the near-null search (step 4) did not fill.
    """
    rows = 3 if params[P_POSITION_ROWS] != 0.0 else 6
    chain = (first, steps, revolute, pitch)
    work_arrays = scratch(rows, q.shape[1], q.shape[2])
    lost = 0
    for i in range(q.shape[0]):
        lost += refine_target(
            chain, T[i], q[i], ok[i], params, converged[i], iterations[i], singular[i], work_arrays
        )
    return lost


@jit
def local_newton(
    first: Floats,
    steps: Floats,
    revolute: Bools,
    pitch: Floats,
    target: Floats,
    q: Floats,
    max_steps: int,
    params: Floats,
) -> tuple[int, float]:
    """Newton–Raphson (MR §6.2) from ``q`` ``(n,)`` towards ``target`` that stays near ``q``, in place.

    Each step solves J Δθ = V (body twist V = log(T⁻¹ T_target) and body Jacobian; the tip
    position and its velocity rows for position rows) with the pseudoinverse truncated at
    singular values below ``params[P_RCOND]`` times the largest: near a singularity the plain
    pseudoinverse turns a 1e-9 error into a step of radians along the near-self-motion, onto
    another branch. A step is kept only while it lowers the larger of the position and
    orientation errors (each over its tolerance, the exact rotation angle), so ``q`` is never
    made worse; it stops below ``params[P_POLISHED]``.

    Returns:
        ``(steps kept, error relative to the tolerances)``.
    """
    n = q.shape[0]
    rows = 3 if params[P_POSITION_ROWS] != 0.0 else 6
    return _local(
        (first, steps, revolute, pitch), target, q, max_steps, params, _frames(rows, n), _work(rows, n)
    )


@jit
def relative_error(
    first: Floats,
    steps: Floats,
    revolute: Bools,
    pitch: Floats,
    target: Floats,
    q: Floats,
    params: Floats,
    position_only: bool,
) -> float:
    """The larger of ‖Δp‖ and the rotation angle of ``q`` ``(n,)`` at ``target``, each over its tolerance.

    The tolerances are ``params[P_POSITION]`` [m] and ``params[P_ORIENTATION]`` [rad]; the
    angle is exact at any size and left out with ``position_only``.
    """
    tip = np.empty((4, 4))
    tip_pose(first, steps, revolute, pitch, q, tip)
    return _relative_error(tip, target, params, position_only)


@jit
def singular_at(
    first: Floats, steps: Floats, revolute: Bools, pitch: Floats, q: Floats, params: Floats
) -> bool:
    """Whether the task Jacobian at ``q`` ``(n,)`` loses rank (σ_min ≤ √singularity_tolerance σ_max).

    σ_min is the smallest of the min(rows, n) singular values the task can have.
    """
    n = q.shape[0]
    rows = 3 if params[P_POSITION_ROWS] != 0.0 else 6
    tip, space, task, inverse, _, _, _ = _frames(rows, n)
    _task(first, steps, revolute, pitch, q, tip, space, task)
    return _singular(task, params, _work(rows, n), inverse)


@jit
def dedupe_target(q: Floats, ok: Bools, turns: Floats, same: float, drop: Bools) -> int:
    """:func:`dedupe` of one target's leaves ``q`` ``(B, n)`` (``drop`` ``(B,)``: a work array)."""
    b_count, n = q.shape
    for k in range(b_count):
        drop[k] = False
    for k in range(1, b_count):
        if not ok[k]:
            continue
        for j in range(k):
            if not ok[j]:
                continue
            equal = True
            for m in range(n):
                d = q[k, m] - q[j, m]
                d -= turns[m] * np.rint(d * (0.5 / math.pi))
                if not abs(d) <= same:  # False for NaN
                    equal = False
                    break
            if equal:
                drop[k] = True
                break
    dropped = 0
    for k in range(b_count):
        if drop[k]:
            ok[k] = False
            dropped += 1
    return dropped


@jit
def dedupe(q: Floats, ok: Bools, turns: Floats, same: float) -> int:
    """Drop leaves equal (revolute joints modulo 2π) to within ``same`` to an earlier valid leaf.

    Args:
        q: ``(N, B, n)`` leaves.
        ok: ``(N, B)`` valid leaves (updated in place).
        turns: ``(n,)`` 2π for revolute joints, 0 for prismatic ones.
        same: Largest joint difference [rad or m] of one solution.

    Returns:
        The number of leaves dropped. Every pair is compared on the ``ok`` flags as given (a
        leaf equal to a dropped one is dropped too).
    """
    drop = np.empty(q.shape[1], dtype=np.bool_)
    dropped = 0
    for i in range(q.shape[0]):
        dropped += dedupe_target(q[i], ok[i], turns, same, drop)
    return dropped


@jit
def norms(
    first: Floats, steps: Floats, revolute: Bools, pitch: Floats, T: Floats, q: Floats, out: Floats
) -> None:
    """``out`` ``(M, 2)``: ‖p − p_target‖ [m] and ‖R − R_target‖_F of ``(M, n)`` rows.

    The pose of row i is :func:`._poe.tip_pose` of ``q[i]``, compared with ``T[i]`` ``(4, 4)``.
    """
    tip = np.empty((4, 4))
    for i in range(q.shape[0]):
        tip_pose(first, steps, revolute, pitch, q[i], tip)
        position = 0.0
        frobenius = 0.0
        for r in range(3):
            d = tip[r, 3] - T[i, r, 3]
            position += d * d
            for c in range(3):
                d = tip[r, c] - T[i, r, c]
                frobenius += d * d
        out[i, 0] = math.sqrt(position)
        out[i, 1] = math.sqrt(frobenius)
