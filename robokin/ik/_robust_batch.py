"""The vectorised batch run of the robust IK solver (:meth:`RobustSolver.solve_batch`)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from ..typing import FloatArray
from ._base import IKBatchResult
from ._lm import damped_step_batch, restart_generator
from ._pose import pose_errors, rotation_error_batch
from ._tolerances import FAR_REFERENCE, PROGRESS, REFINE_STEP
from ._velocity import _potential_step

if TYPE_CHECKING:
    from .._chain import Chain
    from ._base import IKResult
    from ._problem import LMProblem

    #: The single-target search a batch hands its last few targets to (``RobustSolver._search``).
    Search = Callable[..., IKResult]

__all__ = ["BatchRun"]

# A batched run finishes the last unsolved targets one by one when this few are left: below
# it, the fixed cost of a vectorised iteration exceeds that of scalar ones.
_SCALAR_TAIL = 12
# A batched run keeps about this many rows busy by trying several random seeds side by side for
# targets whose attempts failed, at most this many per target.
_FILL_ROWS = 1024
_MAX_PARALLEL = 8


class BatchRun:
    """State of one vectorised :meth:`RobustSolver.solve_batch` call on an :class:`LMProblem`.

    The run advances *rows*, each an attempt at one target; a target starts with one row. When
    a row stalls and its target has restarts left, the row is reseeded at random and the
    target gets up to ``_MAX_PARALLEL`` rows at once, so that hard targets try several
    seeds side by side instead of one after another. A target is finished when one of its
    rows converges, or when its restarts are spent and its last row has stalled.
    """

    def __init__(
        self,
        problem: LMProblem,
        chain: Chain,
        name: str,
        targets: FloatArray,
        q0: FloatArray | None,
        search: Search,
    ) -> None:
        plan = problem.joints
        count = targets.shape[0]
        self.problem = problem
        self.chain = chain
        self.name = name
        self.search = search
        self.plan = plan
        self.rng = restart_generator(problem.seed)
        self.targets = targets
        self.positions = targets[:, :3, 3]
        if q0 is None:
            start = plan.sample(self.rng, count, self.positions)
        else:
            start = plan.admit(np.asarray(q0, dtype=np.float64))
        start = np.array(start, dtype=np.float64).reshape(count, plan.n)
        self.reference = None if q0 is None else start.copy()
        # Per target.
        self.q = start.copy()
        self.iterations = np.zeros(count, dtype=np.int64)
        self.restarts = np.zeros(count, dtype=np.int64)
        self.converged = np.zeros(count, dtype=bool)
        self.open = np.ones(count, dtype=bool)
        self.best_energy = np.full(count, np.inf)
        self.best_q = start.copy()
        # Per row.
        self.row_target = np.arange(count)
        self.row_q = start
        self.row_best = np.full(count, np.inf)
        self.row_stall = np.zeros(count, dtype=np.int64)
        self.row_iterations = np.zeros(count, dtype=np.int64)
        self.deadline = None if problem.timeout is None else time.perf_counter() + problem.timeout

    def run(self) -> IKBatchResult:
        problem = self.problem
        while self.row_target.size:
            if self.deadline is not None and time.perf_counter() > self.deadline:
                break
            if self.row_target.size <= _SCALAR_TAIL:
                self._finish_one_by_one()
                break
            self._iterate()
        q = np.where(self.converged[:, None], self.q, self.best_q)
        if problem.secondary is not None and self.converged.any():
            q = self._refine(q)
        q = self.plan.canonical(q, self.reference)
        tips = self.chain.fk(q)
        position_error, orientation_error = pose_errors(tips, self.targets)
        ok = self._meets_tolerance(tips, np.arange(q.shape[0]))
        ok &= np.all((q >= self.plan.lower) & (q <= self.plan.upper), axis=1)
        return IKBatchResult(
            q=q,
            success=ok,
            position_error=position_error,
            orientation_error=orientation_error,
            iterations=self.iterations,
            solver=self.name,
        )

    def _keep_rows(self, keep: Any) -> None:
        self.row_target = self.row_target[keep]
        self.row_q = self.row_q[keep]
        self.row_best = self.row_best[keep]
        self.row_stall = self.row_stall[keep]
        self.row_iterations = self.row_iterations[keep]

    def _iterate(self) -> None:
        problem = self.problem
        targets, q = self.row_target, self.row_q
        tip, jac = self.chain.fk_jacobian(q)
        twist, err_w, err_p = self._errors(targets, tip)
        done = (err_w <= problem.orientation_tolerance) & (err_p <= problem.position_tolerance)
        if done.any():
            # A target may converge in several rows at once: any of them will do.
            finished = targets[done]
            self.q[finished] = q[done]
            self.converged[finished] = True
            self.open[finished] = False
            keep = self.open[targets]
            self._keep_rows(keep)
            targets, q = self.row_target, self.row_q
            tip, jac, twist = tip[keep], jac[keep], twist[:, keep]
            if targets.size == 0:
                return
        e = (twist[problem.rows] * problem.row_scale[:, None]).T  # (k, m)
        energy = 0.5 * np.einsum("km,km->k", e, e)
        np.minimum.at(self.best_energy, targets, energy)
        improved = energy <= self.best_energy[targets]
        self.best_q[targets[improved]] = q[improved]
        progress = energy < self.row_best * (1.0 - PROGRESS)
        self.row_best = np.where(progress, energy, self.row_best)
        self.row_stall = np.where(progress, 0, self.row_stall + 1)
        stalled = self.row_stall >= problem.stall_iterations
        give_up = stalled | (self.row_iterations >= problem.max_iterations)
        step_rows = ~give_up
        j = self._task_jacobians(tip[step_rows], jac[step_rows])
        moving = np.flatnonzero(step_rows)
        if moving.size:
            lam = problem.damping * energy[moving] + problem.min_damping
            e_m = e[moving]
            step = damped_step_batch(j, e_m, lam)
            biggest = np.abs(step).max(axis=1)
            step *= np.minimum(1.0, problem.max_step / np.maximum(biggest, 1e-300))[:, None]
            self.row_q[moving] = self._advance(q[moving], step, j, e_m, lam)
            self.row_iterations[moving] += 1
            np.add.at(self.iterations, targets[moving], 1)
        if give_up.any():
            self._restart(np.flatnonzero(give_up))

    def _restart(self, rows: Any) -> None:
        """Reseed stalled rows whose targets have restarts left; drop the others."""
        problem = self.problem
        targets = self.row_target[rows]
        left = problem.max_restarts - self.restarts[targets]
        # Rows of the same target share its budget: number them within their target.
        order = np.argsort(targets, kind="stable")
        sorted_targets = targets[order]
        first = np.searchsorted(sorted_targets, sorted_targets, side="left")
        rank = np.empty(rows.size, dtype=np.int64)
        rank[order] = np.arange(rows.size) - first
        reseed = rank < left
        again = rows[reseed]
        if again.size:
            self.row_q[again] = self.plan.sample(self.rng, again.size, self.positions[self.row_target[again]])
            self.row_best[again] = np.inf
            self.row_stall[again] = 0
            self.row_iterations[again] = 0
            np.add.at(self.restarts, self.row_target[again], 1)
        keep = np.ones(self.row_target.size, dtype=bool)
        keep[rows[~reseed]] = False
        self._keep_rows(keep)
        counts = np.bincount(self.row_target, minlength=self.open.size)
        # Targets left with no row are finished (failed).
        self.open &= counts > 0
        # Targets that restarted get extra rows while their budget allows, the more the fewer
        # rows are left: a vectorised iteration costs about the same for a few rows as for
        # a few hundred.
        parallel = min(_MAX_PARALLEL, -(-_FILL_ROWS // max(self.row_target.size, 1)))
        spare = np.minimum(parallel - counts, problem.max_restarts - self.restarts)
        spare = np.where(self.open & (counts > 0), np.maximum(spare, 0), 0)
        grow = np.unique(targets[reseed])
        extra = np.repeat(grow, spare[grow])
        if extra.size:
            self.row_target = np.concatenate((self.row_target, extra))
            fresh = self.plan.sample(self.rng, extra.size, self.positions[extra])
            self.row_q = np.concatenate((self.row_q, fresh))
            self.row_best = np.concatenate((self.row_best, np.full(extra.size, np.inf)))
            self.row_stall = np.concatenate((self.row_stall, np.zeros(extra.size, dtype=np.int64)))
            self.row_iterations = np.concatenate((self.row_iterations, np.zeros(extra.size, dtype=np.int64)))
            np.add.at(self.restarts, extra, 1)

    def _finish_one_by_one(self) -> None:
        """Hand the last few rows to the scalar search, which has far less overhead per step."""
        targets = np.unique(self.row_target)
        for t in targets.tolist():
            rows = np.flatnonzero(self.row_target == t)
            seed = self.row_q[rows[np.argmin(self.row_best[rows])]]
            result = self.search(
                tuple(self.targets[t, :3].ravel().tolist()),
                seed,
                self.rng,
                self.deadline,
                restarts=int(self.restarts[t]),
                iterations=int(self.iterations[t]),
                best=(float(self.best_energy[t]), self.best_q[t]),
                refine=False,
                reference=None if self.reference is None else self.reference[t],
            )
            self.q[t] = result.q
            self.best_q[t] = result.q
            self.iterations[t] = result.iterations
            self.restarts[t] = result.restarts
            self.converged[t] = result.success
            self.open[t] = False
        self._keep_rows(np.zeros(self.row_target.size, dtype=bool))

    def _meets_tolerance(self, tips: FloatArray, targets: Any) -> Any:
        """``(k,)`` whether ``(k, 4, 4)`` tip poses meet the tolerances of ``targets``."""
        _, err_w, err_p = self._errors(targets, tips)
        problem = self.problem
        return (err_w <= problem.orientation_tolerance) & (err_p <= problem.position_tolerance)

    def _errors(self, targets: Any, tip: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Error twists ``(6, k)`` (unscaled) and constrained error norms against ``targets``."""
        target = self.targets[targets]
        w = rotation_error_batch(tip[:, :3, :3], target[:, :3, :3])
        v = (target[:, :3, 3] - tip[:, :3, 3]).T
        mask = self.problem.mask
        if self.problem.full:
            err_w = np.sqrt((w * w).sum(axis=0))
            err_p = np.sqrt((v * v).sum(axis=0))
        else:
            err_w = np.sqrt((w[mask[:3]] ** 2).sum(axis=0))
            err_p = np.sqrt((v[mask[3:]] ** 2).sum(axis=0))
        return np.concatenate((w, v)), err_w, err_p

    def _task_jacobians(self, tip: FloatArray, jac: FloatArray) -> FloatArray:
        """Masked, scaled task Jacobians ``(k, m, n)`` from space Jacobians ``(k, 6, n)``."""
        p = tip[:, :3, 3, None]  # (k, 3, 1)
        jw, jv = jac[:, :3], jac[:, 3:]
        # Jv − p × Jω, column by column.
        out = np.empty_like(jac)
        out[:, :3] = jw
        out[:, 3] = jv[:, 0] - (p[:, 1] * jw[:, 2] - p[:, 2] * jw[:, 1])
        out[:, 4] = jv[:, 1] - (p[:, 2] * jw[:, 0] - p[:, 0] * jw[:, 2])
        out[:, 5] = jv[:, 2] - (p[:, 0] * jw[:, 1] - p[:, 1] * jw[:, 0])
        out[:, 3:] *= self.problem.inv_length
        return out if self.problem.full else out[:, self.problem.rows]

    def _advance(
        self, q: FloatArray, step: FloatArray, j: FloatArray, e: FloatArray, lam: FloatArray
    ) -> FloatArray:
        """Batched :meth:`RobustSolver._advance`: only rows leaving the limits or windows do more work."""
        plan = self.plan
        new = q + step
        outside = (new < plan.inner_low_array) | (new > plan.inner_high_array)
        rows = np.flatnonzero(outside.any(axis=1))
        if rows.size == 0:
            return new
        wrapped = plan.wrap(new[rows])
        if plan.limited:
            wrapped = self._limit(q[rows], wrapped, j[rows], e[rows], lam[rows])
        new[rows] = wrapped
        return new

    def _limit(
        self, q: FloatArray, new: FloatArray, j: FloatArray, e: FloatArray, lam: FloatArray
    ) -> FloatArray:
        """Batched active-set limit handling (see :meth:`RobustSolver._advance`).

        Each round freezes the newly violating joints at their limits and re-solves the rows
        that had a new violation, so later rounds touch fewer and fewer rows.
        """
        plan, problem = self.plan, self.problem
        lower, upper = plan.lower, plan.upper
        violated = (new < lower) | (new > upper)
        rows = np.flatnonzero(violated.any(axis=1))
        if rows.size == 0:
            return new
        new = new.copy()
        frozen = violated[rows]
        for _ in range(plan.n):
            q_r = q[rows]
            fixed_move = np.where(frozen, np.minimum(np.maximum(new[rows], lower), upper) - q_r, 0.0)
            free = ~frozen
            j_r = j[rows]
            residual = e[rows] - np.einsum("kmn,kn->km", j_r, fixed_move)
            sub = damped_step_batch(j_r * free[:, None, :], residual, lam[rows]) * free
            biggest = np.abs(sub).max(axis=1)
            sub *= np.minimum(1.0, problem.max_step / np.maximum(biggest, 1e-300))[:, None]
            candidate = np.where(frozen, q_r + fixed_move, plan.wrap(q_r + sub))
            new[rows] = candidate
            again = ((candidate < lower) | (candidate > upper)) & free
            still = again.any(axis=1)
            if not still.any():
                break
            rows, frozen = rows[still], frozen[still] | again[still]
        return np.minimum(np.maximum(new, lower), upper)

    def _refine(self, q: FloatArray) -> FloatArray:
        """Batched null-space refinement of the converged targets (see :meth:`RobustSolver._refine`)."""
        problem, plan = self.problem, self.plan
        weights, reference = problem.weights, problem.reference
        if weights is None or reference is None:
            return q
        q = q.copy()
        idx = np.flatnonzero(self.converged)
        current = q[idx]
        best = current.copy()
        w_inv = 1.0 / weights
        moving = np.ones(idx.size, dtype=bool)
        for _ in range(problem.max_iterations):
            if not moving.any() or (self.deadline is not None and time.perf_counter() > self.deadline):
                break
            sel = np.flatnonzero(moving)
            tip, jac = self.chain.fk_jacobian(current[sel])
            twist, err_w, err_p = self._errors(idx[sel], tip)
            ok = (err_w <= problem.orientation_tolerance) & (err_p <= problem.position_tolerance)
            best[sel[ok]] = current[sel[ok]]
            e = (twist[problem.rows] * problem.row_scale[:, None]).T
            j = self._task_jacobians(tip, jac)
            gradient = weights * np.clip(reference - current[sel], -FAR_REFERENCE, FAR_REFERENCE)
            step, null_move = _potential_step(j, e, w_inv, gradient)
            blocked = plan.blocked(current[sel], step)
            if blocked is not None:
                step, null_move = _potential_step(j, e, np.where(blocked, 0.0, w_inv), gradient)
            settled = ok & (np.abs(null_move).max(axis=1) <= REFINE_STEP)
            biggest = np.abs(step).max(axis=1)
            step *= np.minimum(1.0, problem.max_step / np.maximum(biggest, 1e-300))[:, None]
            current[sel] = plan.admit(current[sel] + step)
            moving[sel[settled]] = False
            self.iterations[idx[sel]] += 1
        # Keep the last iterate where it still meets the tolerances.
        ok = self._meets_tolerance(self.chain.fk(current), idx)
        best[ok] = current[ok]
        q[idx] = best
        return q
