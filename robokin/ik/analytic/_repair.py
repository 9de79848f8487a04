"""Repairs of closed-form answers on the true chain: approximate geometry and near-singular roots.

A closed form is exact for the axes it was derived on. Two situations need Newton–Raphson
steps (MR §6.2) on the true chain afterwards:

* **Approximate geometry** (a vendor file with rounded constants): the tree runs on the
  idealised axes and every leaf of every target is refined together by :meth:`Repair.refine`,
  one compiled call (:func:`robokin._kernels._refine.refine`: chord-Newton steps that reuse the
  Jacobian at the leaf, per-leaf convergence, plain, local and the book's Newton for the leaves
  they lose, and a search along the near-null curve of the true Jacobian for roots the leaves
  missed).
* **Near-singular roots** of an exact match: :meth:`Repair.polish` (a few local steps that
  stay on the leaf's branch), :meth:`Repair.slide` (a free wrist pair shifted into the limits)
  and :meth:`Repair.track` (``solve`` follows a seed that solves a singular target).

The task rows are the full pose (ω, v of the tip point, in base axes) or, for a position task,
the tip point's velocity only. Poses are evaluated by the compiled forward kinematics
(:mod:`robokin._kernels._poe`, through the kernels of :mod:`robokin._kernels._refine`).
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Sequence
from types import ModuleType

import numpy as np

from ..._chain import Chain
from ..._kinematics import PoEModel
from ..._threads import run_spans
from ...typing import FloatArray
from ._limits import JointLimits
from ._options import AnalyticSettings
from ._tuning import (
    COINCIDENT,
    CONTRACTION,
    MUCH_NEARER,
    POLISH_STEPS,
    POLISHED,
    RCOND,
    SAME_LEAF,
    TRACK_STEPS,
    TRACKED,
)
from ._verify import rotation_angle

__all__ = ["Repair"]

#: A last chord step whose joints move by at most this [rad or m] is not evaluated: the leaf is
#: that close to the root already (far below the 1e-9 at which two leaves are one solution).
NEGLIGIBLE = 1e-12
#: The near-null search (:func:`robokin._kernels._refine.refine`, step 4) follows the curve of a
#: nearly singular true Jacobian this far [rad or m] each way from a leaf (a full turn of a joint
#: in all), in predictor steps of this size (small enough that two roots are not stepped over).
TRACE_LENGTH = math.pi
TRACE_STEP = 0.05


# Length of the kernels' ``params`` (``robokin._kernels._refine.P_SIZE``; tested equal, kept here
# so that building a solver does not load numba).
_PARAMS = 14
#: Targets per thread below which the refinement of a batch is not split (a rounded arm's
#: eight leaves take ~20 µs to refine; starting a span on the pool ~20 µs).
_MIN_SPAN = 8


@functools.cache
def _kernels() -> ModuleType:
    """The repair kernels (numba is loaded on the first repair, not by ``import robokin``)."""
    from ..._kernels import _refine

    return _refine


class Repair:
    """Newton–Raphson repairs of closed-form leaves on a chain (see the module docstring).

    Args:
        chain: The true chain.
        model: Its factored product of exponentials.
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
        self._limits = limits
        self._scale = scale
        self._fk = (
            np.ascontiguousarray(model.first_frame, dtype=np.float64),
            np.ascontiguousarray(model.steps, dtype=np.float64),
            np.ascontiguousarray(model.revolute, dtype=np.bool_),
            np.ascontiguousarray(model.pitch, dtype=np.float64),
        )
        self._turns = np.where(limits.revolute, 2.0 * math.pi, 0.0)  # 2π per revolute joint
        #: The refinement kernels' ``params`` (:mod:`robokin._kernels._refine`), read-only.
        self.params = self._parameters(position_rows)
        self._position_params = self._parameters(True)

    def _parameters(self, position_rows: bool) -> FloatArray:
        """The kernels' ``params`` (:mod:`robokin._kernels._refine`) for these settings."""
        s = self.settings
        params = np.empty(_PARAMS)
        params[:] = (
            s.position_tolerance,
            s.orientation_tolerance,
            math.sqrt(s.singularity_tolerance),
            s.refine_max_iterations,
            1.0 if position_rows else 0.0,
            POLISHED,
            CONTRACTION,
            RCOND,
            NEGLIGIBLE,
            SAME_LEAF,
            TRACE_STEP,
            TRACE_LENGTH,
            s.refine_eps_omega,
            s.refine_eps_v,
        )
        params.setflags(write=False)
        return params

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
        """Refine every valid leaf of ``q`` ``(N, B, n)`` towards ``T`` ``(N, 4, 4)``, in place.

        All leaves of all targets go through one kernel call
        (:func:`robokin._kernels._refine.refine`); leaves it does not converge (a target the
        idealised chain reaches but the true one does not) are dropped from ``ok``. The
        singular flags of the idealised tree are replaced by those of the true chain's task
        Jacobian (a near-double root of the idealised equations is not a singularity of the
        true chain). ``refined`` and ``iterations`` are set for the
        converged leaves.

        Returns:
            ``(N, B)`` converged flags (False where ``ok`` was False).
        """
        refine = _kernels().refine
        converged = np.empty(ok.shape, dtype=bool)
        target = np.ascontiguousarray(T, dtype=np.float64)
        arrays = (q, ok, iterations, singular)
        if all(a.flags.c_contiguous for a in arrays):  # the pipeline's fresh copies: in place
            fk, params = self._fk, self.params

            def refine_span(start: int, stop: int) -> int:  # targets start … stop − 1, in place
                span = slice(start, stop)
                return int(
                    refine(
                        *fk,
                        target[span],
                        q[span],
                        ok[span],
                        params,
                        converged[span],
                        iterations[span],
                        singular[span],
                    )
                )

            # Spans of the targets on several threads (each target is refined on its own).
            lost = sum(run_spans(refine_span, target.shape[0], min_span=_MIN_SPAN))
        else:
            x, flags, steps, rank = (np.ascontiguousarray(a) for a in arrays)
            lost = refine(*self._fk, target, x, flags, self.params, converged, steps, rank)
            q[...], iterations[...], singular[...] = x, steps, rank
        refined |= converged
        if lost:
            ok &= converged
        return converged

    def _norms(self, q: FloatArray, T: FloatArray) -> FloatArray:
        """``(M, 2)`` ‖p − p_target‖ [m] and ‖R − R_target‖_F of ``(M, n)`` rows.

        ``T`` is one ``(4, 4)`` target for every row or ``(M, 4, 4)`` targets.
        """
        rows = np.ascontiguousarray(q, dtype=np.float64).reshape(-1, q.shape[-1])
        goal = np.ascontiguousarray(np.broadcast_to(T, (rows.shape[0], 4, 4)), dtype=np.float64)
        out = np.empty((rows.shape[0], 2))
        _kernels().norms(*self._fk, goal, rows, out)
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

        The orientation (the exact rotation angle) is left out for position rows (default) or
        when ``position_only``. One compiled call (:func:`robokin._kernels._refine.relative_error`).
        """
        alone = self.position_rows if position_only is None else position_only
        return float(
            _kernels().relative_error(
                *self._fk,
                np.ascontiguousarray(T, dtype=np.float64),
                np.ascontiguousarray(q, dtype=np.float64),
                self.params,
                alone,
            )
        )

    def local_newton(self, T: FloatArray, q: FloatArray, max_steps: int) -> tuple[FloatArray, int, float]:
        """Newton–Raphson (MR §6.2) from ``q`` ``(n,)`` towards ``T`` ``(4, 4)`` that stays near ``q``.

        Each step solves J Δθ = V (body twist and Jacobian; tip position for position rows)
        with the pseudoinverse truncated at singular values below :data:`~._tuning.RCOND`
        times the largest: near a singularity the plain pseudoinverse turns a 1e-9 error into a
        step of radians along the near-self-motion (e.g. θ4 − θ6 of a nearly straight wrist),
        onto another branch. A step is kept only while it lowers the larger of the position and
        orientation errors (each relative to its tolerance), so ``q`` is never made worse. One
        compiled call (:func:`robokin._kernels._refine.local_newton`).

        Returns:
            ``(q, steps kept, error relative to the tolerances)``.
        """
        best = np.array(q, dtype=np.float64)  # a fresh contiguous copy, stepped in place
        target = np.ascontiguousarray(T, dtype=np.float64)
        steps, worst = _kernels().local_newton(*self._fk, target, best, int(max_steps), self.params)
        return best, int(steps), float(worst)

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
        norms = self._norms(near[None], T)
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
                    norms = self._norms(moved[None], T[i])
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
        row = np.ascontiguousarray(q, dtype=np.float64)
        return bool(_kernels().singular_at(*self._fk, row, self.params))

    def dedupe(self, q: FloatArray, ok: np.ndarray, targets: Sequence[int] | None = None) -> None:
        """Drop leaves equal (mod 2π for revolute joints, to 1e-9) to an earlier valid leaf.

        Only the ``targets`` given (default: all) are checked; every pair of one target's ``B``
        slots is compared on the flags as given, in one compiled call
        (:func:`robokin._kernels._refine.dedupe`).
        """
        if targets is not None:
            if not len(targets):
                return
            index = np.asarray(targets, dtype=np.intp)
            sub_ok = ok[index]
            self.dedupe(q[index], sub_ok)
            ok[index] = sub_ok
            return
        if q.shape[1] < 2:
            return
        flags = ok if ok.flags.c_contiguous else np.ascontiguousarray(ok)
        if _kernels().dedupe(np.ascontiguousarray(q, dtype=np.float64), flags, self._turns, SAME_LEAF):
            ok[...] = flags
