"""The robust default IK solver: adaptive damped least squares with limits and random restarts.

Each iteration solves the Levenberg–Marquardt normal equations for the task error e,

    Δθ = Jᵀ (J Jᵀ + λ I)⁻¹ e   (or (JᵀJ + λ I)⁻¹ Jᵀ e when the chain has fewer joints than rows),
    λ = w·E + λ_min,   E = ½‖e‖²,

with Sugihara's adaptive damping (T. Sugihara, "Solvability-unconcerned inverse kinematics by the
Levenberg–Marquardt method", IEEE T-RO 27(5), 2011): strong damping far from the target, almost
Gauss–Newton close to it. The step is limited to ``max_step`` per joint and iteration.

Task error and Jacobian ("error twist" e = (ω, v), MR order):
    * ω = log(R_target Rᵀ), the rotation vector taking the tip orientation R to the target's,
      in base-frame axes [rad]; ‖ω‖ is the orientation error angle.
    * v = p_target − p, the tip position error in base-frame axes [m]; ‖v‖ is the tip's
      position error. This is *not* the linear part of a space twist (which would be the
      velocity of the point at the base origin).
    * J = [[Jω], [Jv − [p] Jω]] from the space Jacobian Js = [[Jω], [Jv]], so J θ̇ = (ω_s, ṗ).
    * The linear rows are divided by a length scale of the chain (the summed distances between
      consecutive joint axes and the tip at home) so that E and λ are dimensionless.

Joint handling: revolute joints are wrapped by multiples of 2π into their limits (into (−π, π]
when unlimited) after every step, so answers never wind up (screw joints with a pitch, and
masters of mimic joints that do not follow by whole turns, are never wrapped: a 2π shift would
move them). Limits are enforced without the
flips that plain clamping causes: joints that a step would push past a limit are clamped there
and frozen, and the step of the remaining joints is recomputed for the error left over
(clamping with re-linearisation, i.e. an active-set step). An attempt that stops making
progress is abandoned and restarted from a random configuration within the limits.
"""

from __future__ import annotations

import copy
import math
import time
from typing import Any, ClassVar

import numpy as np
from scipy.linalg.lapack import dgesdd

from .._chain import Chain
from .._validate import as_float_array, require_finite
from ..errors import ShapeError
from ..typing import ArrayLike, FloatArray
from ._base import (
    IKBatchResult,
    IKResult,
    IKSolutions,
    IKSolver,
    check_option_names,
    register_solver,
)
from ._joints import JointSpace
from ._lm import damped_step, restart_generator
from ._lm import solve_spd_batch as _solve_spd_batch  # noqa: F401  (its former home; tests use it)
from ._pose import pose_errors_single, pose_gap_single, rotation_error_single
from ._problem import LMProblem
from ._robust_batch import BatchRun
from ._settings import RobustSettings, Secondary, Task
from ._tolerances import (
    FAR_REFERENCE,
    ORIENTATION_TOLERANCE,
    POSITION_TOLERANCE,
    PROGRESS,
    REFINE_STEP,
    SAME_SOLUTION,
    SINGULAR_RATIO,
)
from ._velocity import _potential_step

__all__ = ["RobustSolver", "Secondary", "Task"]


_OPTIONS = RobustSettings.names()


@register_solver
class RobustSolver(IKSolver):
    """Adaptive damped least squares (Levenberg–Marquardt) with limits and restarts: ``"robust"``.

    This is the solver ``chain.ik(T)`` uses when no analytic solver matches the chain. See the
    module docstring for the iteration; in short: Sugihara's damping λ = w·E + λ_min, a step
    limit, revolute joints (without pitch) wrapped into their limits, an active-set treatment of
    joint limits,
    and seeded random restarts within a budget.

    **Success** means: the tip position error ‖p_target − p‖ ≤ ``position_tolerance`` [m] and the
    orientation error angle ‖log(R_target Rᵀ)‖ ≤ ``orientation_tolerance`` [rad] (in the
    constrained directions only, when ``mask``/``task`` leave some free) and, when
    ``enforce_limits``, every joint within its limits. It is not a test on the linear part of a
    space twist. Every reported success is measured at exactly the returned ``q``.
    ``position_error``/``orientation_error`` of the result are always the full pose errors.

    **Masks** select rows of the error twist e = (ωx, ωy, ωz, vx, vy, vz): ω is the rotation
    vector from the tip orientation to the target's and v the tip position error, both in
    *base-frame axes*. ``task="position"`` is ``mask=(False,)*3 + (True,)*3``; a planar 2R arm
    in the xy-plane solves position targets with ``mask=(0, 0, 0, 1, 1, 0)`` (or
    ``task="position"`` when the target lies in the plane), a planar 3R arm full planar poses
    with ``mask=(0, 0, 1, 1, 1, 0)``.

    **Redundancy**: when the task Jacobian has a null space (more joints than independent
    constrained rows, e.g. a 7-joint arm, or a planar 3R arm on a position task), ``secondary``
    selects a null-space objective applied after convergence: ``"rest"`` minimises ‖θ − q_rest‖²,
    ``"center"`` minimises Σ((θᵢ − cᵢ)/hᵢ)² over the range centres cᵢ and half-ranges hᵢ
    (unlimited joints: cᵢ = 0 and hᵢ = π rad, or the length scale for prismatic joints). Each
    refinement step is the weighted minimum-norm correction
    Δθ = G e + (I − G J)(r − θ), G = W⁻¹Jᵀ(J W⁻¹ Jᵀ)⁻¹ (see
    :func:`~robokin.ik.joint_velocities`), repeated until the null-space move vanishes; the
    refined answer is kept only if it still meets the tolerances. ``None`` (default) returns the
    first solution found.

    Args:
        chain: The chain to solve for.
        position_tolerance: Success threshold on the tip position error [m]. Default: 1e-6 m,
            tightened to 1e-6 · L for chains whose length scale L (``length_scale``) is under
            1 m, so that small arms are held to the same relative accuracy.
        orientation_tolerance: Success threshold on the orientation error angle [rad].
        max_iterations: Iteration cap of one attempt (one seed).
        max_restarts: Random restarts after the first attempt.
        timeout: Wall-clock budget of one :meth:`solve` (or of a whole :meth:`solve_batch`)
            [s], or None. A run cut short by it depends on the machine's speed.
        seed: Seed of the random restarts, an integer ≥ 0; equal calls give equal answers.
        enforce_limits: Keep every joint within ``chain.lower``/``chain.upper`` (True or
            False). If False, revolute joints are still wrapped into (−π, π].
        task: ``"pose"`` (all six rows) or ``"position"`` (tip position only).
        mask: Six booleans over (ωx, ωy, ωz, vx, vy, vz) (see above); overrides ``task``.
        secondary: ``None``, ``"rest"`` or ``"center"``: null-space objective (see above).
        q_rest: ``(n,)`` rest posture for ``secondary="rest"`` (default: q = 0).
        damping: w of λ = w·E + λ_min, ≥ 0.
        min_damping: λ_min, > 0 (default 1e-8: small enough that ill-conditioned chains,
            σ_min/σ_max ~ 1e-4, still converge like Gauss–Newton near the solution).
        max_step: Largest change of any joint per iteration [rad or m], > 0.
        stall_iterations: An attempt is abandoned after this many iterations in a row without
            reducing E by 0.1 %.
        all_seeds: Number of seeds :meth:`solve_all` tries.
        length_scale: Length [m] dividing the position rows (default: from the chain).

    Raises:
        InputError, OptionError, ShapeError: Bad option values.
    """

    name: ClassVar[str] = "robust"

    def __init__(
        self,
        chain: Chain,
        *,
        position_tolerance: float | None = None,
        orientation_tolerance: float = ORIENTATION_TOLERANCE,
        max_iterations: int = 100,
        max_restarts: int = 100,
        timeout: float | None = None,
        seed: int = 0,
        enforce_limits: bool = True,
        task: Task = "pose",
        mask: ArrayLike | None = None,
        secondary: Secondary | None = None,
        q_rest: ArrayLike | None = None,
        damping: float = 0.1,
        min_damping: float = 1e-8,
        max_step: float = 1.0,
        stall_iterations: int = 5,
        all_seeds: int = 16,
        length_scale: float | None = None,
    ) -> None:
        super().__init__(chain)
        n = chain.dof
        settings = RobustSettings(
            position_tolerance=position_tolerance,
            orientation_tolerance=orientation_tolerance,
            max_iterations=max_iterations,
            max_restarts=max_restarts,
            timeout=timeout,
            seed=seed,
            enforce_limits=enforce_limits,
            task=task,
            mask=mask,
            secondary=secondary,
            q_rest=q_rest,
            damping=damping,
            min_damping=min_damping,
            max_step=max_step,
            stall_iterations=stall_iterations,
            all_seeds=all_seeds,
            length_scale=length_scale,
        )
        self.settings = settings
        tolerance = settings.position_tolerance
        self.orientation_tolerance = settings.orientation_tolerance
        self.max_iterations = settings.max_iterations
        self.max_restarts = settings.max_restarts
        self.timeout = settings.timeout
        self.seed = settings.seed
        self.enforce_limits = settings.enforce_limits
        self.mask = np.array(settings.mask, dtype=bool)
        self.secondary: Secondary | None = settings.secondary
        self.damping = settings.damping
        self.min_damping = settings.min_damping
        self.max_step = settings.max_step
        self.stall_iterations = settings.stall_iterations
        self.all_seeds = settings.all_seeds
        scale = settings.length_scale
        self._plan = JointSpace(chain, self.enforce_limits, scale)
        # Absolute for arms of a metre and more (1e-6 m stays far above double-precision rounding
        # up to ~1e6 m); relative below, so that a 0.1 mm arm is not allowed a 1 % error.
        self.position_tolerance = (
            POSITION_TOLERANCE * min(1.0, self._plan.length) if tolerance is None else tolerance
        )
        rows = np.flatnonzero(self.mask)
        self._rows = rows
        self._full = bool(self.mask.all())
        self._mask_w = tuple(bool(x) for x in self.mask[:3])
        self._mask_v = tuple(bool(x) for x in self.mask[3:])
        # Row scaling: 1 for the ω rows, 1/L for the position rows.
        self._row_scale = np.where(np.arange(6) < 3, 1.0, 1.0 / self._plan.length)[rows]
        self._inv_length = 1.0 / self._plan.length
        self._weights, self._reference = self._objective(settings.q_rest, n)
        self.problem = LMProblem(
            joints=self._plan,
            mask=self.mask,
            rows=rows,
            full=self._full,
            row_scale=self._row_scale,
            inv_length=self._inv_length,
            position_tolerance=self.position_tolerance,
            orientation_tolerance=self.orientation_tolerance,
            damping=self.damping,
            min_damping=self.min_damping,
            max_step=self.max_step,
            max_iterations=self.max_iterations,
            max_restarts=self.max_restarts,
            stall_iterations=self.stall_iterations,
            timeout=self.timeout,
            seed=self.seed,
            secondary=self.secondary,
            weights=self._weights,
            reference=self._reference,
        )

    # ------------------------------------------------------------------ construction

    @classmethod
    def accepted_options(cls) -> frozenset[str]:
        """The keyword options of the class (see its docstring)."""
        return frozenset(_OPTIONS)

    @classmethod
    def for_chain(cls, chain: Chain, **options: Any) -> RobustSolver:
        """Prepare the solver for ``chain``; the options are those of the class.

        Raises:
            UnknownOptionError: An unknown option (an :class:`~robokin.InputError`).
            InputError: A bad value.
        """
        check_option_names(cls.name, options, _OPTIONS)
        return cls(chain, **options)

    @property
    def joints(self) -> JointSpace:
        """The joint-space layer of this solver (limits, wrapping, sampling)."""
        return self.problem.joints

    def for_tracking(self, max_joint_step: float) -> RobustSolver:
        """A copy for warm-started path tracking: no wrapping, no restarts, steps ≤ ``max_joint_step``.

        Args:
            max_joint_step: Largest change of any joint per iteration [rad or m].

        Returns:
            The copy (this solver is unchanged).
        """
        clone = copy.copy(self)
        clone.problem = self.problem.for_tracking(max_joint_step)
        clone._plan = clone.problem.joints
        clone.max_restarts = clone.problem.max_restarts
        clone.max_step = clone.problem.max_step
        return clone

    # The name path IK used before ``for_tracking`` was public.
    _for_tracking = for_tracking

    def _objective(self, q_rest: ArrayLike | None, n: int) -> tuple[FloatArray | None, FloatArray | None]:
        """Diagonal weights W and reference r of the null-space objective ½(θ − r)ᵀW(θ − r)."""
        plan = self._plan
        if self.secondary is None:
            return None, None
        if self.secondary == "rest":
            if q_rest is None:
                reference = np.zeros(n)
            else:
                reference = as_float_array(q_rest, "q_rest")
                if reference.shape != (n,):
                    raise ShapeError("q_rest", reference.shape, f"({n},) joint values")
                require_finite(reference, "q_rest")
                reference = reference.astype(np.float64)
            return np.ones(n), reference
        lo, hi = np.array(self.chain.lower), np.array(self.chain.upper)
        bounded = np.isfinite(lo) & np.isfinite(hi)
        lo, hi = np.where(bounded, lo, 0.0), np.where(bounded, hi, 0.0)
        centre = 0.5 * (lo + hi)
        half = np.where(bounded, 0.5 * (hi - lo), np.where(plan.revolute, np.pi, plan.length))
        half = np.maximum(half, 1e-9)
        return 1.0 / half**2, centre

    # ------------------------------------------------------------------ single target

    def solve(self, T_base_target: FloatArray, q0: FloatArray | None = None) -> IKResult:
        """Solve one validated ``(4, 4)`` target from ``q0`` (or a random start), with restarts.

        ``q0`` is first wrapped and clamped into the limits. Restarts use configurations drawn
        uniformly within the limits from a generator seeded with ``seed``.

        Returns:
            The result; on failure ``q`` is the best attempt (smallest weighted error).
        """
        deadline = None if self.timeout is None else time.perf_counter() + self.timeout
        target = tuple(np.asarray(T_base_target, dtype=np.float64)[:3].ravel().tolist())
        if q0 is None:
            rng = restart_generator(self.seed)
            return self._search(target, self._plan.sample(rng, targets=_position(target)), rng, deadline)
        seed = self._plan.admit(q0)
        return self._search(target, seed, None, deadline, reference=seed)

    def _search(
        self,
        target: tuple[float, ...],
        q: FloatArray,
        rng: np.random.Generator | None,
        deadline: float | None,
        *,
        restarts: int = 0,
        iterations: int = 0,
        best: tuple[float, FloatArray] | None = None,
        refine: bool = True,
        reference: FloatArray | None = None,
    ) -> IKResult:
        """Attempts from ``q``, then from random restarts, until success or the budget is spent.

        Args:
            target: The target's top three rows, flattened.
            q: First seed, within the limits.
            rng: Generator of the restarts (created from ``seed`` when first needed if None).
            deadline: ``time.perf_counter()`` value at which to stop, or None.
            restarts: Restarts already used (by a batched run handing over).
            iterations: Iterations already used.
            best: ``(E, q)`` of the best attempt so far.
            refine: Apply the secondary objective to a converged answer.
            reference: Where multi-turn joints of the answer should be, nearest (default: the
                centres of their ranges).
        """
        total = iterations
        best = (math.inf, q) if best is None else best
        while True:
            q_end, converged, used, energy, tip, jac = self._attempt(q, target, deadline)
            total += used
            if converged:
                if refine and self.secondary is not None:
                    q_end, more, tip, jac = self._refine(q_end, target, tip, jac, deadline)
                    total += more
                return self._result(q_end, target, tip, jac, True, total, restarts, "converged", reference)
            if energy < best[0]:
                best = (energy, q_end)
            out_of_time = deadline is not None and time.perf_counter() > deadline
            if restarts >= self.max_restarts or out_of_time:
                why = "the time budget ran out" if out_of_time else "the restart budget ran out"
                message = f"not converged: {why} after {restarts} restarts ({total} iterations)"
                return self._result(best[1], target, None, None, False, total, restarts, message, reference)
            restarts += 1
            if rng is None:
                rng = restart_generator(self.seed)
            q = self._plan.sample(rng, targets=_position(target))

    def _attempt(
        self, q: FloatArray, target: tuple[float, ...], deadline: float | None
    ) -> tuple[FloatArray, bool, int, float, FloatArray, FloatArray]:
        """One damped least-squares run from ``q``.

        Returns:
            ``(q, converged, iterations, E, T_base_tip, Js)`` with the pose and the space
            Jacobian evaluated at the returned ``q``.
        """
        chain = self.chain
        damping, min_damping, max_step = self.damping, self.min_damping, self.max_step
        tol_p, tol_w = self.position_tolerance, self.orientation_tolerance
        patience = self.stall_iterations
        best = math.inf
        stall = 0
        energy = math.inf
        for it in range(self.max_iterations + 1):
            tip, jac = chain.fk_jacobian(q)
            e, err_w, err_p = self._task_error(tip, target)
            if err_w <= tol_w and err_p <= tol_p:
                return q, True, it, 0.5 * float(e.dot(e)), tip, jac
            energy = 0.5 * float(e.dot(e))
            if it == self.max_iterations or (deadline is not None and time.perf_counter() > deadline):
                break
            if energy < best * (1.0 - PROGRESS):
                best = energy
                stall = 0
            else:
                stall += 1
                if stall >= patience:
                    break
            j = self._task_jacobian(jac, tip)
            lam = damping * energy + min_damping
            step = damped_step(j, e, lam)
            biggest = max(map(abs, step.tolist()))
            if biggest > max_step:
                step *= max_step / biggest
            q = self._advance(q, step, j, e, lam)
        return q, False, it, energy, tip, jac

    def _task_jacobian(self, jac: FloatArray, tip: FloatArray) -> FloatArray:
        """``(m, n)`` masked, scaled task Jacobian: rows [[Jω], [Jv − [p] Jω] / L] of Js."""
        px, py, pz = tip[:3, 3].tolist()
        s = self._inv_length
        x, y, z = px * s, py * s, pz * s
        # (ω, ṗ/L) = P (ω, v_s) with P = [[I, 0], [−[p]/L, I/L]].
        p = np.array(
            (
                (1.0, 0.0, 0.0, 0.0, 0.0, 0.0),
                (0.0, 1.0, 0.0, 0.0, 0.0, 0.0),
                (0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
                (0.0, z, -y, s, 0.0, 0.0),
                (-z, 0.0, x, 0.0, s, 0.0),
                (y, -x, 0.0, 0.0, 0.0, s),
            )
        )
        out: FloatArray = p.dot(jac) if self._full else p[self._rows].dot(jac)
        return out

    def _task_error(self, tip: FloatArray, target: tuple[float, ...]) -> tuple[FloatArray, float, float]:
        """Task error of the tip against the target, and the constrained error norms.

        Args:
            tip: ``(4, 4)`` tip pose.
            target: The target's top three rows, flattened (12 floats).

        Returns:
            ``(e, orientation error [rad], position error [m])``: e is the masked error twist
            (ω, v/L), the norms cover only the constrained rows.
        """
        # Rd Rᵀ: trace and antisymmetric part (= sin θ · ω).
        cos_t, ax, ay, az, vx, vy, vz = pose_gap_single(tip, target)
        wx, wy, wz = rotation_error_single(tip, target, cos_t, ax, ay, az)
        s = self._inv_length
        e = np.array((wx, wy, wz, vx * s, vy * s, vz * s))
        if self._full:
            return e, math.sqrt(wx * wx + wy * wy + wz * wz), math.sqrt(vx * vx + vy * vy + vz * vz)
        mw, mv = self._mask_w, self._mask_v
        err_w = math.sqrt(sum(c * c for c, m in zip((wx, wy, wz), mw, strict=True) if m))
        err_p = math.sqrt(sum(c * c for c, m in zip((vx, vy, vz), mv, strict=True) if m))
        return e[self._rows], err_w, err_p

    def _advance(
        self, q: FloatArray, step: FloatArray, j: FloatArray, e: FloatArray, lam: float
    ) -> FloatArray:
        """Take a step: wrap, then clamp joints pushed past a limit, freeze them, re-solve the rest."""
        plan = self._plan
        new = q + step
        if plan.inside(new):
            return new
        new = plan.wrap(new)
        if not plan.limited:
            return new
        lower, upper = plan.lower, plan.upper
        violated = (new < lower) | (new > upper)
        if not violated.any():
            return new
        frozen = np.zeros(plan.n, dtype=bool)
        for _ in range(plan.n):
            frozen |= violated
            fixed_move = np.where(frozen, np.minimum(np.maximum(new, lower), upper) - q, 0.0)
            free = ~frozen
            if not free.any():
                return q + fixed_move
            sub = damped_step(j[:, free], e - j.dot(fixed_move), lam)
            biggest = float(np.abs(sub).max())
            if biggest > self.max_step:
                sub *= self.max_step / biggest
            moved = q.copy()
            moved[free] += sub
            new = np.where(frozen, q + fixed_move, plan.wrap(moved))
            violated = ((new < lower) | (new > upper)) & free
            if not violated.any():
                return new
        return np.minimum(np.maximum(new, lower), upper)

    def _refine(
        self,
        q: FloatArray,
        target: tuple[float, ...],
        tip: FloatArray,
        jac: FloatArray,
        deadline: float | None,
    ) -> tuple[FloatArray, int, FloatArray, FloatArray]:
        """Null-space descent on the secondary objective from a converged ``q``.

        Returns:
            ``(q, iterations, T_base_tip, Js)``: the refined solution if it still meets the
            tolerances, otherwise the input.
        """
        weights, reference = self._weights, self._reference
        if weights is None or reference is None:
            return q, 0, tip, jac
        plan = self._plan
        w_inv = 1.0 / weights
        best = (q, tip, jac)
        current = q
        used = 0
        for _ in range(self.max_iterations):
            e, err_w, err_p = self._task_error(tip, target)
            ok = err_w <= self.orientation_tolerance and err_p <= self.position_tolerance
            if ok:
                best = (current, tip, jac)
            j = self._task_jacobian(jac, tip)
            # ∇h of h = −½(θ − r)ᵀW(θ − r), with r no farther than FAR_REFERENCE from θ.
            gradient = weights * np.clip(reference - current, -FAR_REFERENCE, FAR_REFERENCE)
            step, null_move = _potential_step(j, e, w_inv, gradient)
            blocked = plan.blocked(current, step)
            if blocked is not None:
                # Joints on a limit that the step pushes outward get infinite weight: they stay.
                step, null_move = _potential_step(j, e, np.where(blocked, 0.0, w_inv), gradient)
            if ok and float(np.abs(null_move).max()) <= REFINE_STEP:
                break
            if deadline is not None and time.perf_counter() > deadline:
                break
            biggest = float(np.abs(step).max())
            if biggest > self.max_step:
                step *= self.max_step / biggest
            current = plan.admit(current + step)
            tip, jac = self.chain.fk_jacobian(current)
            used += 1
        _, err_w, err_p = self._task_error(tip, target)
        if err_w <= self.orientation_tolerance and err_p <= self.position_tolerance:
            best = (current, tip, jac)
        return best[0], used, best[1], best[2]

    def _result(
        self,
        q: FloatArray,
        target: tuple[float, ...],
        tip: FloatArray | None,
        jac: FloatArray | None,
        converged: bool,
        iterations: int,
        restarts: int,
        message: str,
        reference: FloatArray | None = None,
    ) -> IKResult:
        plan = self._plan
        relabelled = plan.canonical_single(q, reference)
        if relabelled is not q:
            q, tip, jac = relabelled, None, None
        if tip is None or jac is None:
            tip, jac = self.chain.fk_jacobian(q)
        position_error, orientation_error = pose_errors_single(tip, target)
        # Success is measured at exactly the q returned, after any relabelling.
        _, err_w, err_p = self._task_error(tip, target)
        reached = err_w <= self.orientation_tolerance and err_p <= self.position_tolerance
        within = plan.within_limits(q)
        sigma = dgesdd(self._task_jacobian(jac, tip), compute_uv=0)[1]
        singular = bool(sigma[-1] <= SINGULAR_RATIO * max(float(sigma[0]), 1e-300))
        return IKResult(
            q=q,
            success=bool(converged and reached and within),
            position_error=position_error,
            orientation_error=orientation_error,
            iterations=iterations,
            solver=self.name,
            restarts=restarts,
            message=message,
            singular=singular,
        )

    # ------------------------------------------------------------------ several solutions

    def solve_all(self, T_base_target: FloatArray) -> IKSolutions:
        """The distinct solutions found from ``all_seeds`` random starts (one attempt each).

        Two solutions are the same when every joint agrees within 1e-4 (revolute joints modulo
        2π). Redundant chains have infinitely many solutions; this returns those found.
        """
        plan = self._plan
        rng = restart_generator(self.seed)
        flat = tuple(np.asarray(T_base_target, dtype=np.float64)[:3].ravel().tolist())
        deadline = None if self.timeout is None else time.perf_counter() + self.timeout
        found: list[IKResult] = []
        for _ in range(self.all_seeds):
            start = plan.sample(rng, targets=_position(flat))
            q_end, converged, used, _, tip, jac = self._attempt(start, flat, deadline)
            if converged and self.secondary is not None:
                q_end, _, tip, jac = self._refine(q_end, flat, tip, jac, deadline)
            if converged:
                result = self._result(q_end, flat, tip, jac, True, used, 0, "converged")
                if result.success and not any(self._same(result.q, r.q) for r in found):
                    found.append(result)
            if deadline is not None and time.perf_counter() > deadline:
                break
        n = self.chain.dof
        return IKSolutions(
            q=np.array([r.q for r in found]).reshape(len(found), n),
            labels=tuple(() for _ in found),
            singular=np.array([r.singular for r in found], dtype=bool),
            within_limits=np.ones(len(found), dtype=bool),
            position_error=np.array([r.position_error for r in found]),
            orientation_error=np.array([r.orientation_error for r in found]),
            solver=self.name,
        )

    def _same(self, a: FloatArray, b: FloatArray) -> bool:
        return bool(self._plan.same(a, b, SAME_SOLUTION))

    # ------------------------------------------------------------------ batches

    def solve_batch(self, T_base_target: FloatArray, q0: FloatArray | None = None) -> IKBatchResult:
        """Solve ``(N, 4, 4)`` validated targets at once, vectorised over the batch.

        All unfinished targets advance together: one batched Jacobian evaluation, one batched
        solve of the damped normal equations per iteration. Converged targets leave the active
        set; targets whose attempt stalls are restarted from a random configuration (only
        those), until ``max_restarts`` per target or ``timeout`` for the whole call.

        Args:
            T_base_target: ``(N, 4, 4)`` targets.
            q0: ``(N, n)`` seeds, or None for random ones.

        Returns:
            Results of batch shape ``(N,)``; ``iterations`` counts the iterations per target,
            summed over its restarts.
        """
        targets = np.asarray(T_base_target, dtype=np.float64)
        return BatchRun(self.problem, self.chain, self.name, targets, q0, self._search).run()


# ---------------------------------------------------------------------------- helpers


def _position(target: tuple[float, ...]) -> tuple[float, float, float]:
    """The target position [m] from its top three rows, flattened."""
    return target[3], target[7], target[11]
