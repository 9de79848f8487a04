"""Repairs of closed-form answers on the true chain: approximate geometry and near-singular roots.

A closed form is exact for the axes it was derived on. Two situations need Newton–Raphson
steps (MR §6.2) on the true chain afterwards:

* **Approximate geometry** (a vendor file with rounded constants): the tree runs on the
  idealised axes and every leaf of every target is refined together by
  :meth:`Repair.refine` — one stacked task Jacobian per leaf, a few chord-Newton steps that
  reuse it, and per-leaf convergence masks. Leaves it cannot bring to the tolerances go one by
  one through a local Newton with fresh Jacobians and, failing that, the book's
  Newton–Raphson (:func:`robokin.ik._newton.newton_raphson`).
* **Near-singular roots** of an exact match: :meth:`Repair.polish` (a few local steps that
  stay on the leaf's branch), :meth:`Repair.slide` (a free wrist pair shifted into the limits)
  and :meth:`Repair.track` (``solve`` follows a seed that solves a singular target).

The task rows are the full pose (ω, v of the tip point, in base axes) or, for a position task,
the tip point's velocity only.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np

from ..._chain import Chain
from ..._kinematics import PoEModel
from ..._lie import _inverse, _log_transform
from ...typing import FloatArray
from ._limits import JointLimits
from ._options import AnalyticSettings
from ._tuning import (
    COINCIDENT,
    CONTRACTION,
    INV_SQRT2,
    MUCH_NEARER,
    POLISH_STEPS,
    POLISHED,
    RCOND,
    SAME_LEAF,
    SMALL_ROWS,
    TINY,
    TRACK_STEPS,
    TRACKED,
)
from ._verify import StackedCheck, interleave, rotation_angle

__all__ = ["Repair"]

# Leaves refined together at most (bounds the (M, n, 4, 4) temporaries to a few tens of MB).
_CHUNK = 8192


class Repair:
    """Newton–Raphson repairs of closed-form leaves on a chain (see the module docstring).

    Args:
        chain: The true chain.
        model: Its factored product of exponentials.
        check: The stacked forward-kinematics check of its solutions.
        limits: Its joint limits.
        settings: The solver's options.
        position_rows: Newton steps act on the tip position only (a 2R arm cannot correct its
            orientation); convergence is then measured on the position alone.
        position_task: Success means the position alone (``task="position"``).
        scale: A typical length of the arm [m].
    """

    def __init__(
        self,
        chain: Chain,
        model: PoEModel,
        check: StackedCheck,
        limits: JointLimits,
        settings: AnalyticSettings,
        *,
        position_rows: bool,
        position_task: bool,
        scale: float,
    ) -> None:
        self.chain = chain
        self.settings = settings
        self.position_rows = position_rows
        self.position_task = position_task
        self._model = model
        self._check = check
        self._limits = limits
        self._scale = scale
        self._n = chain.dof
        self._revolute = np.asarray(model.revolute)
        self._first = np.ascontiguousarray(model.first_frame[:3])
        self._prismatic = np.flatnonzero(~self._revolute)
        self._turns = np.where(limits.revolute, 2.0 * math.pi, 0.0)  # 2π per revolute joint
        self._pairs: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._coefficients = model.coefficients
        self._sqrt_singular = math.sqrt(settings.singularity_tolerance)

    # ------------------------------------------------------------------ approximate geometry

    def refine(
        self,
        T: FloatArray,
        q: FloatArray,
        ok: np.ndarray,
        singular: np.ndarray,
        refined: np.ndarray,
        iterations: np.ndarray,
    ) -> np.ndarray:
        """Refine every valid leaf of ``q`` ``(N, B, n)`` on the true chain, in place.

        All leaves of all targets go through :meth:`newton` together; the few that it does not
        converge (a target the idealised chain reaches but the true one does not, a root near a
        singularity) are retried one by one by :meth:`fallback`; leaves that still fail are
        dropped from ``ok``. The singular flags of the idealised tree are replaced by those of
        the true chain's task Jacobian (a near-double root of the idealised equations is not a
        singularity of the true chain).

        Returns:
            ``(N, B)`` converged flags (False where ``ok`` was False).
        """
        rows = np.nonzero(ok)
        converged = np.zeros(ok.shape, dtype=bool)
        if not rows[0].size:
            return converged
        start = q[rows]
        targets = T[rows[0]]
        out = np.empty_like(start)
        done = np.empty(start.shape[0], dtype=bool)
        steps = np.empty(start.shape[0], dtype=np.int64)
        flags = np.empty(start.shape[0], dtype=bool)
        for lo in range(0, start.shape[0], _CHUNK):
            part = slice(lo, lo + _CHUNK)
            out[part], done[part], steps[part], flags[part] = self.newton(targets[part], start[part])
        q[rows], iterations[rows], singular[rows] = out, steps, flags
        refined[rows] = done
        converged[rows] = done
        for m in np.flatnonzero(~done).tolist():
            i, k = int(rows[0][m]), int(rows[1][m])
            answer = self.fallback(T[i], start[m])
            if answer is None:
                ok[i, k] = False
                continue
            q[i, k], iterations[i, k] = answer
            refined[i, k] = converged[i, k] = True
            singular[i, k] = self.singular_at(q[i, k])
        return converged

    def newton(self, T: FloatArray, q0: FloatArray) -> tuple[FloatArray, np.ndarray, np.ndarray, np.ndarray]:
        """Chord Newton steps from ``(M, n)`` leaves towards ``(M, 4, 4)`` targets, all at once.

        The task Jacobian J is evaluated at the leaves (they are within the geometric deviation
        of the solution), and its inverse — or, where its Frobenius condition number reaches
        1/RCOND, its pseudoinverse truncated at RCOND — is reused for the following steps:
        Δθ = J⁺ e with e = (½ vee(R_t Rᵀ − R Rᵀ_t), p_t − p), the small-angle space rotation
        error (its error, θ³/6, is far below the deviation). The chord method converges
        linearly at the rate ‖J⁺‖ ‖J(θ) − J(θ₀)‖ ≈ ‖Δθ‖, so a deviation of 1e-5 reaches
        rounding error in two steps. A step is kept only where it lowers the error relative to
        the tolerances (per-leaf masks); a leaf whose error did not fall by the factor
        :data:`~._tuning.CONTRACTION` gets the Jacobian at its current θ (Newton's method
        proper). A leaf stops when its error is at most :data:`~._tuning.POLISHED`
        (converged), or a step with a current Jacobian does not improve it, or after
        ``refine_max_iterations`` steps.

        Returns:
            ``(q (M, n), converged (M,), steps (M,), singular (M,))``: ``singular`` is the rank
            test of :meth:`singular_at`, decided from the condition number at the leaf when
            that is clear by a margin over the distance moved, else recomputed at the answer.
        """
        tips, J = self._tip_jacobian(q0)
        residual, error = self._residual(tips, T)
        pinv, ratio = self._pseudoinverse(J)
        q = q0.copy()
        steps = np.zeros(q.shape[0], dtype=np.int64)
        fresh = np.ones(q.shape[0], dtype=bool)  # the Jacobian is the one at the current q
        active = error > POLISHED
        for _ in range(self.settings.refine_max_iterations):
            idx = np.flatnonzero(active)
            if not idx.size:
                break
            trial = q[idx] + np.matmul(pinv[idx], residual[idx, :, None])[..., 0]
            trial_residual, trial_error = self._residual(self._tips(trial), T[idx])
            before = error[idx]
            better = trial_error < before  # False for NaN
            take = idx[better]
            q[take], residual[take], error[take] = trial[better], trial_residual[better], trial_error[better]
            steps[take] += 1
            fresh[take] = False
            # A step that did not improve with the Jacobian at q ends the leaf; one with a stale
            # Jacobian that did not improve, or contracted the error by less than CONTRACTION,
            # is retried with the Jacobian at the current q (near a singularity, or a large
            # deviation, where the chord method slows down).
            stop = idx[~better & fresh[idx]]
            active[stop] = False
            active[take] = error[take] > POLISHED
            slow = idx[active[idx] & (~better | (trial_error > CONTRACTION * before))]
            if slow.size:
                _, J_slow = self._tip_jacobian(q[slow])
                pinv[slow], ratio[slow] = self._pseudoinverse(J_slow)
                fresh[slow] = True
        converged = error <= POLISHED
        lost = np.flatnonzero(~converged)
        if lost.size:
            self._plain_newton(T, q0, lost, q, converged, steps)
        moved = np.abs(q - q0).max(axis=1, initial=0.0)
        singular = np.zeros(q.shape[0], dtype=bool)
        # The σ ratio changes by about the distance moved (J is Lipschitz in θ at unit rate
        # relative to its norm); where the ratio at the Jacobian's θ does not clear the
        # threshold by 10× that, the singular values are computed at the answer.
        unsure = np.flatnonzero(ratio <= self._sqrt_singular + 10.0 * moved)
        if unsure.size:
            _, J_end = self._tip_jacobian(q[unsure])
            sigma = np.linalg.svd(J_end, compute_uv=False)
            singular[unsure] = sigma[:, -1] <= self._sqrt_singular * sigma[:, 0]
        return q, converged, steps, singular

    def _plain_newton(
        self,
        T: FloatArray,
        q0: FloatArray,
        rows: np.ndarray,
        q: FloatArray,
        converged: np.ndarray,
        steps: np.ndarray,
    ) -> None:
        """Newton–Raphson proper from the leaves ``rows`` of ``q0`` that the masked steps lost.

        A leaf of the idealised tree near one of its singularities may lie where no step that
        lowers the error exists (its root moved by ~√deviation); full steps with a fresh
        Jacobian each iteration, accepted whatever the error does (the book's iteration, MR
        §6.2), usually still reach a solution — possibly another leaf's, removed later as a
        duplicate. Converged leaves are written into ``q``, ``converged``, ``steps``.
        """
        x = q0[rows].copy()
        targets = T[rows]
        pending = np.arange(rows.size)
        for step in range(1, self.settings.refine_max_iterations + 1):
            tips, J = self._tip_jacobian(x)
            residual, error = self._residual(tips, targets)
            done = error <= POLISHED
            if done.any():
                won = rows[pending[done]]
                q[won], converged[won], steps[won] = x[done], True, step - 1
            keep = ~done & np.isfinite(error)
            if not keep.any():
                return
            pending, x, targets = pending[keep], x[keep], targets[keep]
            pinv, _ = self._pseudoinverse(J[keep])
            x = x + np.matmul(pinv, residual[keep][:, :, None])[..., 0]

    def fallback(self, T: FloatArray, q: FloatArray) -> tuple[FloatArray, int] | None:
        """One leaf the vectorised refinement did not converge: local Newton, then the book's.

        First :meth:`local_newton`, which stays on the leaf's branch (fresh truncated-SVD
        steps); a leaf it cannot bring to ~1e-12 goes through the book's Newton–Raphson (body
        form) instead, which may change branch (duplicates are removed afterwards).

        Returns:
            ``(q, steps)`` or None when neither converges.
        """
        from .._newton import newton_raphson

        s = self.settings
        local, steps, error = self.local_newton(T, q, s.refine_max_iterations)
        if error <= POLISHED:
            return local, steps
        result = newton_raphson(
            self.chain,
            T,
            q,
            form="body",
            eps_omega=s.refine_eps_omega,
            eps_v=s.refine_eps_v,
            max_iterations=s.refine_max_iterations,
        )
        if not (result.success and np.isfinite(result.q).all()):
            return None
        # One more step: the twist test stops as soon as ‖V_b‖ ≤ ε, which leaves the joints off
        # by up to ε/σ_min on an ill-conditioned arm; the quadratic step removes that.
        polished = newton_raphson(
            self.chain, T, result.q, form="body", eps_omega=TINY, eps_v=TINY, max_iterations=1
        )
        better = (
            np.isfinite(polished.q).all()
            and polished.position_error <= max(result.position_error, TINY)
            and polished.orientation_error <= max(result.orientation_error, TINY)
        )
        return (polished.q if better else result.q), result.iterations + 1

    def _tip_jacobian(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Tip poses ``(M, 3, 4)`` and task Jacobians ``(M, r, n)`` of ``(M, n)`` configurations.

        The rows are (ω, v of the tip point) in base axes: column k is (zₖ, zₖ × (p − oₖ)) for a
        revolute joint and (0, zₖ) for a prismatic one, zₖ and oₖ the axis and origin of the
        joint's current frame and p the tip (MR eq. 5.11 with the velocity taken at the tip
        point); r = 3 (the velocity rows) for position rows. The frames are the running
        products of :mod:`robokin._kinematics`: stacked 4×4 products for a few rows, the
        batched sweep (batch in the last axis) for many.
        """
        count, n = q.shape
        if count > SMALL_ROWS:
            tip_soa, jac = self._model.jacobian_batch(np.ascontiguousarray(q.T))  # (3, 4, M), (6, n, M)
            tips = np.ascontiguousarray(tip_soa.transpose(2, 0, 1))
            p = tip_soa[:, 3, None, :]
            w, v = jac[:3], jac[3:]
            # v + ω × p: the velocity of the tip point instead of the base origin's.
            jv = np.empty_like(v)
            jv[0] = v[0] + w[1] * p[2] - w[2] * p[1]
            jv[1] = v[1] + w[2] * p[0] - w[0] * p[2]
            jv[2] = v[2] + w[0] * p[1] - w[1] * p[0]
            rows = jv if self.position_rows else np.concatenate((w, jv))
            return tips, np.ascontiguousarray(rows.transpose(2, 0, 1))
        x = np.empty((count, 3 * n + 1))
        np.cos(q, out=x[:, :n])
        np.sin(q, out=x[:, n : 2 * n])
        x[:, 2 * n : 3 * n] = q
        x[:, 3 * n] = 1.0
        factors = (x @ self._coefficients).reshape(count, n, 4, 4)
        frames = np.empty((count, n + 1, 3, 4))
        frames[:, 0] = self._first
        frames[:, 1] = factors[:, 0, :3]
        for k in range(1, n):
            np.matmul(frames[:, k], factors[:, k], out=frames[:, k + 1])
        z = frames[:, :n, :, 2]
        lever = frames[:, n, None, :, 3] - frames[:, :n, :, 3]
        r = 3 if self.position_rows else 6
        J = np.empty((count, r, n))
        top = r - 3
        J[:, top] = z[..., 1] * lever[..., 2] - z[..., 2] * lever[..., 1]
        J[:, top + 1] = z[..., 2] * lever[..., 0] - z[..., 0] * lever[..., 2]
        J[:, top + 2] = z[..., 0] * lever[..., 1] - z[..., 1] * lever[..., 0]
        if top:
            J[:, :3] = z.transpose(0, 2, 1)
        if self._prismatic.size:
            J[:, top:, self._prismatic] = z[:, self._prismatic].transpose(0, 2, 1)
            if top:
                J[:, :3, self._prismatic] = 0.0
        return frames[:, n], J

    def _residual(self, tips: FloatArray, T: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Task residuals ``(M, r)`` and errors relative to the tolerances ``(M,)``.

        The residual is (½ vee(R_t Rᵀ − R R_tᵀ), p_t − p) (velocity rows only for position
        rows); the error is the larger of ‖Δp‖ / position_tolerance and θ /
        orientation_tolerance, θ = ‖R − R_t‖_F / √2 (the angle to a relative θ²/24: the
        errors compared here are small).
        """
        s = self.settings
        d = T[:, :3] - tips
        dp = d[:, :, 3]
        error = np.sqrt(np.einsum("ij,ij->i", dp, dp)) * (1.0 / s.position_tolerance)
        if self.position_rows:
            return np.ascontiguousarray(dp), error
        e = T[:, :3, :3] @ np.swapaxes(tips[:, :, :3], -1, -2)
        residual = np.empty((tips.shape[0], 6))
        residual[:, 0] = e[:, 2, 1] - e[:, 1, 2]
        residual[:, 1] = e[:, 0, 2] - e[:, 2, 0]
        residual[:, 2] = e[:, 1, 0] - e[:, 0, 1]
        residual[:, :3] *= 0.5
        residual[:, 3:] = dp
        dr = d[:, :, :3]
        angle = np.sqrt(np.einsum("ijk,ijk->i", dr, dr)) * (INV_SQRT2 / s.orientation_tolerance)
        return residual, np.maximum(error, angle)

    def _pseudoinverse(self, J: FloatArray, rcond: float = RCOND) -> tuple[FloatArray, FloatArray]:
        """``(M, n, r)`` inverses (truncated pseudoinverses where ill-conditioned) and σ ratios.

        The ratio is a lower bound of σ_min / σ_max (exact where the SVD was taken): 1 / the
        Frobenius condition number for the rows inverted directly.
        """
        count, r, n = J.shape
        pinv = np.empty((count, n, r))
        ratio = np.zeros(count)
        svd = np.ones(count, dtype=bool)
        if r == n:
            norms = np.sqrt(np.einsum("ijk,ijk->i", J, J))
            try:
                inv = np.linalg.inv(J)
            except np.linalg.LinAlgError:  # an exactly singular leaf: every row through the SVD
                inv = None
            if inv is not None:
                # ‖J⁻¹‖_F may overflow for a nearly singular leaf: bounded entries keep it finite.
                clipped = np.clip(inv, -1e100, 1e100)
                condition = norms * np.sqrt(np.einsum("ijk,ijk->i", clipped, clipped))
                direct = np.isfinite(inv).all(axis=(1, 2)) & (condition < 1.0 / rcond)
                pinv[direct] = inv[direct]
                ratio[direct] = 1.0 / condition[direct]
                svd = ~direct
        if svd.any():
            u, sigma, vt = np.linalg.svd(J[svd], full_matrices=False)
            top = sigma[:, :1]
            keep = sigma > rcond * top
            inverse_sigma = np.where(keep, 1.0 / np.where(keep, sigma, 1.0), 0.0)
            pinv[svd] = np.swapaxes(vt, -1, -2) @ (inverse_sigma[..., None] * np.swapaxes(u, -1, -2))
            ratio[svd] = np.where(
                top[:, 0] > 0.0, sigma[:, -1] / np.where(top[:, 0] > 0.0, top[:, 0], 1.0), 0.0
            )
        return pinv, ratio

    def _tips(self, q: FloatArray) -> FloatArray:
        """``(M, 3, 4)`` tip poses [R | p] of ``(M, n)`` configurations on the true chain."""
        if q.shape[0] <= SMALL_ROWS:
            return self._check.tips(interleave(q), q)
        out: FloatArray = np.ascontiguousarray(
            self._model.tip_batch(np.ascontiguousarray(q.T)).transpose(2, 0, 1)
        )
        return out

    # ------------------------------------------------------------------ near-singular roots

    def polish(
        self, T: FloatArray, q: FloatArray, rows: np.ndarray, refined: np.ndarray, iterations: np.ndarray
    ) -> bool:
        """Local Newton–Raphson steps on the leaves ``rows`` of ``q`` ``(N, B, n)`` that miss by > 1e-10.

        Near a singularity the closed form is ill-conditioned: a root computed from a
        discriminant d carries an error of about √(rounding of d), so a leaf near a singular
        configuration may miss its target by up to ~1e-8 (exact leaves miss by ~1e-16). Up to
        :data:`~._tuning.POLISH_STEPS` steps of :meth:`local_newton` on the true chain remove
        that without leaving the leaf's branch. Changed leaves are flagged in ``refined`` with
        their step count in ``iterations`` (in place).

        Returns:
            Whether any leaf changed.
        """
        changed = False
        for i, k in zip(*np.nonzero(rows), strict=True):
            best, steps, _ = self.local_newton(T[i], q[i, k], POLISH_STEPS)
            if steps:
                q[i, k], refined[i, k], iterations[i, k], changed = best, True, steps, True
        return changed

    def relative_error(self, T: FloatArray, q: FloatArray, *, position_only: bool | None = None) -> float:
        """The larger of ``q``'s position and orientation errors at ``T``, each over its tolerance.

        The orientation is left out for position rows (default) or when ``position_only``.
        """
        pos, ori = self._check.errors(interleave(q[None]), q[None], T[:3])
        s = self.settings
        error = float(pos[0]) / s.position_tolerance
        alone = self.position_rows if position_only is None else position_only
        return error if alone else max(error, float(ori[0]) / s.orientation_tolerance)

    def local_newton(self, T: FloatArray, q: FloatArray, max_steps: int) -> tuple[FloatArray, int, float]:
        """Newton–Raphson (MR §6.2) from ``q`` ``(n,)`` towards ``T`` that stays near ``q``.

        Each step solves J Δθ = V (body twist and Jacobian; tip position for position rows)
        with the pseudoinverse truncated at singular values below :data:`~._tuning.RCOND`
        times the largest: near a singularity the plain pseudoinverse turns a 1e-9 error into a
        step of radians along the near-self-motion (e.g. θ4 − θ6 of a nearly straight wrist),
        onto another branch. A step is kept only while it lowers the larger of the position and
        orientation errors (each relative to its tolerance), so ``q`` is never made worse.

        Returns:
            ``(q, steps kept, error relative to the tolerances)``.
        """
        best = np.array(q, dtype=np.float64)
        worst = self.relative_error(T, best)
        steps = 0
        while steps < max_steps and worst > POLISHED:
            tip = self.chain.fk(best)
            if self.position_rows:
                jac, error = self.task_jacobian(best), T[:3, 3] - tip[:3, 3]
            else:
                jac, error = self.chain.jacobian(best, "body"), _log_transform(_inverse(tip) @ T)
            u, sigma, vt = np.linalg.svd(jac, full_matrices=False)
            keep = sigma > RCOND * sigma[0]
            trial = best + vt[keep].T @ ((u[:, keep].T @ error) / sigma[keep])
            if not np.isfinite(trial).all():
                break
            error_now = self.relative_error(T, trial)
            if not error_now < worst:
                break
            best, worst, steps = trial, error_now, steps + 1
        return best, steps, worst

    def track(
        self, T: FloatArray, seed: FloatArray, distance: float, bounds: FloatArray
    ) -> tuple[FloatArray, float, float, int] | None:
        """A solution near ``seed`` when the closed form's nearest one is singular, or None.

        At (or within ~1e-7 of) a singularity the solutions form a near-continuum (θ4 ± θ6 of a
        straight wrist): the closed form returns one representative, which can lie radians
        from a seed that solves the target as well (a robot holding a straight wrist, asked
        for the pose it is at); on approximate geometry the refinement may even lose the
        seed's branch there. :meth:`local_newton` from the seed is kept when it meets the
        tolerances to within 1e-3 of them, respects the limits, is at most a tenth as far from
        the seed as the representative (``distance``, squared) and meets the solver's
        acceptance ``bounds`` (‖Δp‖, ‖ΔR‖_F) of the task, so that otherwise the free joint
        keeps the seed's value as documented in ``solve``.

        Returns:
            ``(q, position error, orientation error, steps)`` or None.
        """
        q, steps, error = self.local_newton(T, seed, TRACK_STEPS)
        if error > TRACKED:
            return None
        wrapped, within = self._limits.wrap(q[None])
        near = self._limits.nearest(wrapped, seed)[0]
        if not within[0] or float(((near - seed) ** 2).sum()) >= MUCH_NEARER * distance:
            return None
        norms = self._check.norms(interleave(near[None]), near[None], T[:3])
        if not (norms <= bounds).all():
            return None
        return near, float(norms[0, 0]), float(rotation_angle(norms[:, 1])[0]), steps

    def slide(
        self, T: FloatArray, q: FloatArray, rows: np.ndarray, within: np.ndarray, bounds: FloatArray
    ) -> bool:
        """Bring singular leaves ``rows`` of ``q`` ``(N, B, n)`` into the limits along their free pair.

        At a singular target two revolute joints may turn about one line (θ5 = 0 of a spherical
        wrist lines up axes 4 and 6), so only θi + g·θj is determined (g = ±1 by the axis
        directions) and the representative puts the whole sum into one joint, perhaps beyond
        its limit. Such a pair is found where the space Jacobian's columns i and j agree up to
        sign to rounding error (MR §5.3: the screw axes at q; the joints of a merely
        near-singular wrist are not free and are left alone); the shift of smallest size that
        puts both joints within their limits is applied if every other joint already is, and
        kept only if the pose still meets the acceptance ``bounds``. Updates ``q`` and
        ``within`` in place.

        Returns:
            Whether any leaf changed.
        """
        changed = False
        limits, revolute = self._limits, self._limits.revolute
        scale = self._scale
        weights = np.array([1.0, 1.0, 1.0, 1.0 / scale, 1.0 / scale, 1.0 / scale])
        for i, k in zip(*np.nonzero(rows), strict=True):
            row = q[i, k]
            outside = set(np.flatnonzero(~limits.inside(row)).tolist())
            jac = self.chain.jacobian(row, "space")
            for a, b in itertools.combinations(np.flatnonzero(revolute).tolist(), 2):
                if not outside <= {a, b}:
                    continue
                for g in (1.0, -1.0):
                    if np.abs((jac[:, a] - g * jac[:, b]) * weights).max() > COINCIDENT:
                        continue
                    t = limits.slide(row, a, b, g)
                    if t is None:
                        continue
                    moved = row.copy()
                    moved[a] += t
                    moved[b] -= g * t
                    moved, inside = limits.wrap(moved)
                    norms = self._check.norms(interleave(moved[None]), moved[None], T[i, :3])
                    if inside and (norms <= bounds).all():
                        q[i, k], within[i, k], changed = moved, True, True
                        break
                if within[i, k]:
                    break
        return changed

    # ------------------------------------------------------------------ rank and duplicates

    def task_jacobian(self, q: FloatArray) -> FloatArray:
        """The space Jacobian ``(6, n)`` at ``q`` (MR eq. 5.11), or ``(3, n)`` for position rows.

        For position rows the rows are the velocity v + ω × p of the tip point p.
        """
        jac = self.chain.jacobian(q, "space")
        if self.position_rows:
            p = self.chain.fk(q)[:3, 3]
            jac = jac[3:] + np.cross(jac[:3].T, p).T
        return np.asarray(jac, dtype=np.float64)

    def singular_at(self, q: FloatArray) -> bool:
        """Whether the task Jacobian at ``q`` loses rank.

        That is, its smallest singular value (of the min(rows, n) the task can have) is below
        √singularity_tolerance times the largest: the scale at which the closed forms'
        discriminants fall below singularity_tolerance.
        """
        jac = self.task_jacobian(q)
        sigma = np.linalg.svd(jac, compute_uv=False)
        return bool(sigma[min(jac.shape) - 1] <= self._sqrt_singular * sigma[0])

    def dedupe(self, q: FloatArray, ok: np.ndarray, targets: Sequence[int] | None = None) -> None:
        """Drop leaves equal (mod 2π for revolute joints, to 1e-9) to an earlier valid leaf.

        Only the ``targets`` given (default: all) are checked; all pairs of one target's
        ``B`` slots are compared at once.
        """
        if targets is not None:
            if not len(targets):
                return
            index = np.asarray(targets, dtype=np.intp)
            sub_ok = ok[index]
            self.dedupe(q[index], sub_ok)
            ok[index] = sub_ok
            return
        b = q.shape[1]
        if b < 2 or not ok.any():
            return
        pairs = self._pairs.get(b)
        if pairs is None:
            pairs = self._pairs[b] = np.tril_indices(b, -1)  # pairs (k, j) with j < k
        later, earlier = pairs
        d = q[:, later] - q[:, earlier]  # (N, pairs, n)
        d -= self._turns * np.rint(d * (0.5 / math.pi))  # revolute joints modulo 2π
        same = np.abs(d).max(axis=-1) <= SAME_LEAF  # False for NaN (slots without a root)
        same &= ok[:, earlier] & ok[:, later]
        if not same.any():
            return
        rows, which = np.nonzero(same)
        ok[rows, later[which]] = False
