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

The iteration is compiled, in one place: :mod:`robokin._kernels._lm` runs the whole search of a
target (attempts, restarts, refinement, success test) and loops it over a batch, so
:meth:`RobustSolver.solve` is the batch of one of :meth:`RobustSolver.solve_batch` and a batch
equals its looped single solves bit for bit. Restart configurations are drawn in Python, once
per solver, from the generator seeded with ``seed``: every call sees the same draws.
"""

from __future__ import annotations

import copy
import threading
import time
from typing import Any, ClassVar

import numpy as np

from .._chain import Chain
from .._threads import run_spans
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
from ._lm import restart_generator
from ._problem import LMProblem, TipModel
from ._settings import RobustSettings, Secondary, Task
from ._tolerances import ORIENTATION_TOLERANCE, POSITION_TOLERANCE, SAME_SOLUTION

__all__ = ["RobustSolver", "Secondary", "Task"]


_OPTIONS = RobustSettings.names()
# Restart configurations are drawn in blocks of this many (the stream is the same whatever the
# block size); a search needing more is driven attempt by attempt from Python.
_BLOCK = 256
#: Targets per thread below which a batch is not split: one numerical solve costs 20–50 µs,
#: starting a span on the pool ~20 µs.
_MIN_SPAN = 4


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
            [s], or None, read between attempts (an attempt, at most ``max_iterations``
            iterations, is never cut short). A run cut short by it depends on the machine's
            speed.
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
        weights, reference = self._objective(settings.q_rest, n)
        self.problem = LMProblem(
            tip=TipModel.of(chain),
            joints=self._plan,
            mask=self.mask,
            inv_length=1.0 / self._plan.length,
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
            weights=weights,
            reference=reference,
        )
        self._draws = _Draws(self._plan, self.seed)
        self._fast: tuple[tuple[Any, ...], FloatArray, FloatArray] | None = None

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
        clone._fast = None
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
        uniformly within the limits from a generator seeded with ``seed`` (the same draws for
        every call: equal calls give equal answers). This is the batch of one of
        :meth:`solve_batch`.

        Returns:
            The result; on failure ``q`` is the best attempt (smallest weighted error).
        """
        targets = np.empty((1, 4, 4))
        targets[0] = T_base_target
        seeds = np.empty((1, self.chain.dof))
        random = q0 is None
        seeds[0] = self._draws.rows(1)[0] if random else q0
        q, state = self._run(targets, seeds, random)
        return self._result(q[0], state[0])

    def _prepared(self) -> tuple[tuple[Any, ...], FloatArray, FloatArray] | None:
        """The kernel's problem arguments and the restart rows after a random / a given seed.

        None when the search must be driven attempt by attempt from Python (a time budget, or
        more restarts than one block of draws).
        """
        prepared = self._fast
        if prepared is None and self.timeout is None and self.max_restarts <= _BLOCK:
            rows = self._draws.rows(1 + self.max_restarts)
            prepared = (self.problem.kernel.args(), rows[1:], rows[: self.max_restarts])
            self._fast = prepared
        return prepared

    def _run(self, targets: FloatArray, seeds: FloatArray, random: bool) -> tuple[FloatArray, FloatArray]:
        """Run the kernel on fresh ``(N, 4, 4)`` targets from fresh ``(N, n)`` seeds.

        Returns:
            ``(q, state)``: ``(N, n)`` answers and ``(N, S_SIZE)`` outcomes.
        """
        lm = _LM or _kernel()
        count, n = seeds.shape
        q = np.empty((count, n))
        state = np.empty((count, lm.S_SIZE))
        prepared = self._prepared()
        if prepared is not None:
            args, after_random, after_seed = prepared
            rows = after_random if random else after_seed

            def solve_span(start: int, stop: int) -> None:  # the rows start … stop − 1 of q and state
                span = slice(start, stop)
                lm.solve_batch(*args, targets[span], seeds[span], random, rows, state[span], q[span])

            # Spans of the batch on several threads (the kernel releases the GIL; each target is
            # solved alone, so the answers do not depend on the split).
            run_spans(solve_span, count, min_span=_MIN_SPAN)
            return q, state
        deadline = None if self.timeout is None else time.perf_counter() + self.timeout
        for t in range(count):
            self._search(targets[t], seeds[t], random, deadline, q[t], state[t])
        return q, state

    def _search(
        self,
        target: FloatArray,
        seed: FloatArray,
        random: bool,
        deadline: float | None,
        q: FloatArray,
        state: FloatArray,
    ) -> None:
        """One target driven attempt by attempt (a time budget, or more restarts than a block).

        The same kernel steps as :func:`robokin._kernels._lm.solve_batch` in the same order, with
        the clock read between attempts; ``q`` and ``state`` are written.
        """
        lm = _LM or _kernel()
        args = self.problem.kernel.args()
        plan = self._plan
        state[:] = 0.0
        state[lm.S_BEST_ENERGY] = np.inf
        if random:
            reference = np.array(plan.centre)
            first = seed
        else:
            reference = np.array(seed, dtype=np.float64)
            lm.admit(self.problem.kernel.joints, reference)
            first = reference
        q[:] = first
        lm.run_starts(*args, target, first.reshape(1, -1), random, False, state, q)
        offset = 1 if random else 0
        done = 0
        step = 1 if deadline is not None else _BLOCK
        while state[lm.S_DONE] == 0.0 and not (deadline is not None and time.perf_counter() > deadline):
            rows = self._draws.rows(offset + done + step)[offset + done :]
            lm.run_starts(*args, target, rows, True, True, state, q)
            done += step
        lm.finish(*args, target, reference, state, q)

    def _result(self, q: FloatArray, state: FloatArray) -> IKResult:
        """The result of one kernel outcome."""
        lm = _LM or _kernel()
        values = state.tolist()
        restarts = int(values[lm.S_RESTARTS])
        total = int(values[lm.S_ITERATIONS])
        if values[lm.S_CONVERGED]:
            message = "converged"
        else:
            spent = restarts >= self.max_restarts and values[lm.S_DONE]
            why = "the restart budget ran out" if spent else "the time budget ran out"
            message = f"not converged: {why} after {restarts} restarts ({total} iterations)"
        return IKResult(
            q=q,
            success=values[lm.S_SUCCESS] != 0.0,
            position_error=values[lm.S_POSITION_ERROR],
            orientation_error=values[lm.S_ORIENTATION_ERROR],
            iterations=total,
            solver=self.name,
            restarts=restarts,
            message=message,
            singular=values[lm.S_SINGULAR] != 0.0,
        )

    # ------------------------------------------------------------------ several solutions

    def solve_all(self, T_base_target: FloatArray) -> IKSolutions:
        """The distinct solutions found from ``all_seeds`` random starts (one attempt each).

        Two solutions are the same when every joint agrees within 1e-4 (revolute joints modulo
        2π). Redundant chains have infinitely many solutions; this returns those found.
        """
        lm = _LM or _kernel()
        args = self.problem.kernel.args()
        target = np.array(T_base_target, dtype=np.float64)
        deadline = None if self.timeout is None else time.perf_counter() + self.timeout
        n = self.chain.dof
        rows = self._draws.rows(self.all_seeds)
        found: list[IKResult] = []
        for s in range(self.all_seeds):
            state = np.zeros(lm.S_SIZE)
            state[lm.S_BEST_ENERGY] = np.inf
            q = np.array(rows[s])
            lm.run_starts(*args, target, rows[s : s + 1], True, False, state, q)
            if state[lm.S_CONVERGED] != 0.0:
                lm.finish(*args, target, np.array(self._plan.centre), state, q)
                result = self._result(q, state)
                if result.success and not any(self._same(result.q, r.q) for r in found):
                    found.append(result)
            if deadline is not None and time.perf_counter() > deadline:
                break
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
        """Solve ``(N, 4, 4)`` validated targets, each exactly as :meth:`solve` would.

        One compiled call runs the single-target search of every target in turn (the same
        restart draws for each), so ``solve_batch(T, q0).q[i]`` equals ``solve(T[i], q0[i]).q``
        bit for bit; ``timeout`` bounds the whole call.

        Args:
            T_base_target: ``(N, 4, 4)`` targets.
            q0: ``(N, n)`` seeds, or None for random ones.

        Returns:
            Results of batch shape ``(N,)``; ``iterations`` counts the iterations per target,
            summed over its restarts.
        """
        lm = _LM or _kernel()
        targets = np.array(T_base_target, dtype=np.float64, order="C")
        count, n = targets.shape[0], self.chain.dof
        if q0 is None:
            seeds = np.repeat(self._draws.rows(1), count, axis=0)
        else:
            seeds = np.array(q0, dtype=np.float64, order="C").reshape(count, n)
        q, state = self._run(targets, seeds, q0 is None)
        return IKBatchResult(
            q=q,
            success=state[:, lm.S_SUCCESS] != 0.0,
            position_error=state[:, lm.S_POSITION_ERROR].copy(),
            orientation_error=state[:, lm.S_ORIENTATION_ERROR].copy(),
            iterations=state[:, lm.S_ITERATIONS].astype(np.int64),
            solver=self.name,
        )


# ---------------------------------------------------------------------------- helpers


class _Draws:
    """The restart configurations of one seed, drawn once and kept (the same for every call).

    Row i is the i-th draw of :meth:`JointSpace.sample` from ``restart_generator(seed)``
    before the shift of huge prismatic joints toward a target (which the kernel applies): the
    first row is the random start of a solve without ``q0``, the following rows its restarts;
    with ``q0`` the restarts are the rows from the first. Rows are drawn in blocks as needed.
    """

    def __init__(self, plan: JointSpace, seed: int) -> None:
        self._low = plan.sample_low
        self._high = plan.sample_high
        self._seed = seed
        self._rng: np.random.Generator | None = None
        self._rows = np.empty((0, plan.n))
        self._lock = threading.Lock()

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        del state["_lock"]  # a lock cannot be pickled; a copy gets its own
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._lock = threading.Lock()

    def rows(self, count: int) -> FloatArray:
        """The first ``count`` draws, ``(count, n)`` (do not write to them)."""
        rows = self._rows
        if rows.shape[0] >= count:
            return rows[:count]
        with self._lock:
            rows = self._rows
            if rows.shape[0] < count:
                if self._rng is None:
                    self._rng = restart_generator(self._seed)
                more = max(count - rows.shape[0], min(_BLOCK, max(rows.shape[0], 1)))
                fresh = self._rng.uniform(self._low, self._high, (more, self._low.shape[0]))
                rows = np.concatenate((rows, fresh))
                self._rows = rows
        return rows[:count]


_LM: Any = None


def _kernel() -> Any:
    """The compiled kernel module (imported, and numba loaded, on first use)."""
    global _LM
    from .._kernels import _lm

    _LM = _lm
    return _lm
