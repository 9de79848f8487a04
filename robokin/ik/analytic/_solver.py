"""Closed-form solvers: construction for a chain, and the public answers.

:class:`ClosedFormSolver` is what the family modules (``_planar``, ``_ur``, ``_spherical``, …)
subclass: they provide ``name``, ``branches``, ``depth``, ``_match`` and ``_tree`` (see
:class:`._pipeline.Pipeline`, which runs the branch tree and the stages shared by one target and
a batch). This module turns the stages' output into answers: every solution of one target
(:meth:`ClosedFormSolver.solve_all`) or of many (:meth:`ClosedFormSolver.solve_all_batch`), or the
one nearest a seed (:meth:`ClosedFormSolver.solve`, :meth:`ClosedFormSolver.solve_batch`).

A 4×4 target means the full pose for every solver (``task="pose"``, the default); with
``task="position"`` only the tip position is solved and checked, by the solvers whose closed form
has a position task (:attr:`Pipeline.tasks`): the planar 2R arm. The 6-DOF families refuse it
with :class:`~robokin.ik.NotApplicable` — with the orientation free their solutions form a
three-parameter family (the wrist joints), which no branch tree lists — so that ``solver="auto"``
falls back to a numerical solver.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from typing import Any, ClassVar, TypeVar

import numpy as np

from ..._chain import Chain
from ..._validate import transform_single
from ...typing import FloatArray
from .._base import IKBatchResult, IKResult, IKSolutions, IKSolutionsBatch, NotApplicable
from .._joints import length_scale_of
from ._geometry import AxisMatcher
from ._options import OPTION_DEFAULTS, AnalyticSettings
from ._pipeline import Block, Emit, Leaf, Pipeline, _kernels, frozen

__all__ = ["OPTION_DEFAULTS", "AnalyticSettings", "ClosedFormSolver", "Emit", "Leaf"]

_S = TypeVar("_S", bound="ClosedFormSolver")


def _distances(d: FloatArray, huge: bool = True) -> FloatArray:
    """A monotone measure of ‖d‖ along the last axis that cannot overflow (any finite d).

    ‖d‖² itself, or (‖d‖/m)² with m the largest |dₖ| of the whole array when that exceeds
    1e100 (a seed far beyond any joint range): only the order of the distances matters.
    ``huge=False`` says the caller knows every |dₖ| is far below that (skips the test).
    """
    if huge:
        m = float(np.max(np.abs(d), initial=0.0))
        if m > 1e100:
            d = d / m
    out: FloatArray = (d * d).sum(axis=-1)
    return out


class ClosedFormSolver(Pipeline):
    """Base of the bundled closed-form solvers (see :mod:`._pipeline` for the stages).

    Subclasses set ``name``, ``depth``, ``branches`` and implement ``_match`` and ``_tree``
    (:class:`._pipeline.Pipeline` documents them); ``tasks`` lists the tasks the closed form
    solves (default: the full pose only).
    """

    #: :meth:`solve_all` and :meth:`solve` check a ``(4, 4)`` float64 target themselves (the
    #: single-pose kernel does, at no cost; the other paths call the checked reader), so that
    #: ``robokin.ik._dispatch`` may hand them the caller's array unchecked (uncopied as well,
    #: since they only read it: ``reads_inputs_only``). A subclass whose ``solve_all`` or
    #: ``solve`` reads a target before checking it must set this False.
    validates_targets: ClassVar[bool] = True

    @classmethod
    def for_chain(cls: type[_S], chain: Chain, **options: Any) -> _S:
        """Match the chain's axis geometry and prepare the closed form.

        Args:
            chain: The chain.
            **options: See :class:`AnalyticSettings` (``angle_tolerance``, ``distance_tolerance``,
                ``exact_tolerance``, ``singularity_tolerance``, ``limit_tolerance``,
                ``position_tolerance``, ``orientation_tolerance``, ``all_equivalents``,
                ``refine_eps_omega``, ``refine_eps_v``, ``refine_max_iterations``, ``task``).

        Raises:
            NotApplicable: The geometry does not fit (the reason names the failed relation and
                its measured value), or the solver has no closed form for ``task``.
            UnknownNameError, InputError: Bad options.
        """
        settings = AnalyticSettings.from_options(cls.name, options, length_scale_of(chain))
        if settings.task not in cls.tasks:
            raise NotApplicable(
                cls.name,
                f"it solves task={', '.join(map(repr, cls.tasks))} only, not task={settings.task!r} "
                "(with the orientation free the solutions of a 6-DOF arm are not a finite set); "
                "a numerical solver such as 'robust' solves it",
            )
        matcher = AxisMatcher(cls.name, chain, settings.geometry)
        return cls._match(chain, matcher, settings)

    def solve_all(self, T_base_target: FloatArray) -> IKSolutions:
        """Every closed-form solution of one ``(4, 4)`` target (none if it is out of reach).

        Revolute joints are wrapped into their limits (into (−π, π] when unlimited); solutions
        outside the limits are kept, flagged ``within_limits=False``. A singular target (a free
        joint) gives one representative with the free joint at 0 (clipped into its limits),
        flagged ``singular``. With ``all_equivalents=True`` every in-range 2π-equivalent of a
        revolute joint value is listed too.
        """
        T = np.ascontiguousarray(T_base_target, dtype=np.float64)
        fast = self._fast_all(T)
        if fast is not None:  # one kernel call gave the final answers
            q, labels, singular, within, position, orientation, refined = fast
            return IKSolutions._trusted(
                q, labels, singular, within, position, orientation, self.name, refined
            )
        T = transform_single(T, "T_base_target")  # (the kernel, where it ran, checked it too)
        found = self._one(T, None)
        slots = found.slots
        labels = self._labels if len(slots) == len(self._labels) else tuple(self._labels[k] for k in slots)
        if self.settings.all_equivalents and slots:
            q, labels, columns, errors = self._equivalents(
                found.q,
                labels,
                [found.singular, found.within, found.refined],
                [found.position_error, found.orientation_error],
            )
            return IKSolutions(
                q=q,
                labels=labels,
                singular=columns[0],
                within_limits=columns[1],
                position_error=errors[0],
                orientation_error=errors[1],
                solver=self.name,
                refined=columns[2],
            )
        return IKSolutions._trusted(
            frozen(found.q),
            labels,
            frozen(found.singular),
            frozen(found.within),
            frozen(found.position_error),
            frozen(found.orientation_error),
            self.name,
            frozen(found.refined),
        )

    def _fast_all(
        self, T: FloatArray
    ) -> tuple[FloatArray, tuple[tuple[str, ...], ...], Any, Any, FloatArray, FloatArray, Any] | None:
        """Every solution of one target from one kernel call, or None when :meth:`solve_all` needs the stages.

        Args:
            T: The validated target, a C-contiguous float64 array (any shape: only ``(4, 4)``
                takes this path).

        Returns:
            ``(q (k, n), labels, singular (k,), within (k,), position_error (k,) [m],
            orientation_error (k,) [rad], refined (k,))``, all read-only (the fields of
            :class:`~robokin.ik.IKSolutions` in its order, without the solver name), or None: no
            compiled single-pose path (:attr:`_fast`), ``all_equivalents``, or a leaf that needs
            repair (see :meth:`_one_fast`).
        """
        if not self._fast or self.settings.all_equivalents or T.shape != (4, 4):
            return None
        # The raw tuple, not Pipeline._one_fast's named one: this is the whole of a closed-form
        # ik_all, where each Python object costs (about 0.2 µs per numpy call).
        count, mask, clean, _, _, q, errors, flags = self._kernel_one(T, self._default_ref_row, self._no_seed)
        if not clean:
            return None
        q.setflags(write=False)
        errors.setflags(write=False)
        flags.setflags(write=False)
        return (
            q[:count],
            self._labels_of(mask),
            flags[0, :count],
            flags[1, :count],
            errors[0, :count],
            errors[2, :count] if self._kernel_angles else frozen(self._angle_of(errors[1, :count])),
            flags[2, :count] if self.approximate else self._no_flags[count],
        )

    def _equivalents(
        self,
        q: FloatArray,
        labels: tuple[tuple[str, ...], ...],
        columns: list[np.ndarray],
        errors: list[FloatArray],
    ) -> tuple[FloatArray, tuple[tuple[str, ...], ...], list[np.ndarray], list[FloatArray]]:
        """Add the 2π-equivalents that fit in joint ranges wider than 2π."""
        out_q, out_labels, index = [], [], []
        for r, row in enumerate(q):
            choices = self._limits.equivalents(row) if columns[1][r] else [[float(x)] for x in row]
            for combo in itertools.product(*choices):
                out_q.append(combo)
                out_labels.append(labels[r])
                index.append(r)
        pick = np.array(index)
        return (
            np.array(out_q, dtype=np.float64).reshape(-1, self._n),
            tuple(out_labels),
            [c[pick] for c in columns],
            [e[pick] for e in errors],
        )

    def solve_all_batch(self, T_base_target: FloatArray, *, verify: bool = True) -> IKSolutionsBatch:
        """Every closed-form solution of ``(N, 4, 4)`` targets in one vectorised call.

        Slot k of each target holds branch ``labels[k]``; see :class:`~robokin.ik.IKSolutionsBatch`.
        Wrapping, limits and singular representatives are as in :meth:`solve_all`
        (``all_equivalents`` does not apply: the slots are fixed).

        Args:
            T_base_target: ``(N, 4, 4)`` validated target poses.
            verify: Evaluate the forward kinematics of every solution and drop those that miss
                the target (the default). With False the check is skipped for speed: the errors
                are NaN and a clamped near-singular root is not filtered.
        """
        T = np.asarray(T_base_target, dtype=np.float64).reshape(-1, 4, 4)
        if T.shape[0] == 0:
            slots = (0, len(self._labels))
            none = np.zeros(slots, dtype=bool)
            return IKSolutionsBatch(
                q=np.zeros((*slots, self._n)),
                valid=none,
                labels=self._labels,
                singular=none,
                within_limits=none,
                position_error=np.zeros(slots),
                orientation_error=np.zeros(slots),
                solver=self.name,
            )
        block = self._block(T, None, verify=verify)
        # Every array of the block was made by this call: frozen in place, not copied.
        return IKSolutionsBatch._trusted(
            np.where(block.ok[..., None], block.q, np.nan),
            block.ok,
            self._labels,
            block.singular,
            block.within,
            np.where(block.ok, block.position_error, np.nan),
            np.where(block.ok, block.orientation_error, np.nan),
            self.name,
            block.refined,
        )

    def _pick(
        self, block: Block, q0: FloatArray | None
    ) -> tuple[np.ndarray, FloatArray, np.ndarray, np.ndarray]:
        """Index of the solution nearest q0 per target, and that solution as its nearest equivalent.

        Returns:
            ``(best (N,), q (N, n), found (N,), within (N,))``.
        """
        n_targets = block.q.shape[0]
        ref = np.zeros((n_targets, self._n)) if q0 is None else np.broadcast_to(q0, (n_targets, self._n))
        ref3 = ref[:, None, :]
        q = self._limits.nearest(block.q, ref3)
        dist = _distances(q - ref3)
        good = block.ok & block.within
        usable = np.where(good.any(axis=1)[:, None], good, block.ok)
        best = np.argmin(np.where(usable, dist, np.inf), axis=1)
        rows = np.arange(n_targets)
        return best, q[rows, best], block.ok[rows, best], good[rows, best]

    def _success(self, block: Block, best: np.ndarray, found: np.ndarray, within: np.ndarray) -> np.ndarray:
        rows = np.arange(best.shape[0])
        ok = found & within & (block.position_error[rows, best] <= self.settings.position_tolerance)
        if not self.position_only:
            ok &= block.orientation_error[rows, best] <= self.settings.orientation_tolerance
        return np.asarray(ok)

    def solve(self, T_base_target: FloatArray, q0: FloatArray | None = None) -> IKResult:
        """The closed-form solution nearest ``q0`` (default: the home configuration q = 0).

        In-limit solutions are preferred; each revolute joint takes the 2π-equivalent of its
        value nearest ``q0`` that respects its limits, so a seed outside (−π, π] is tracked. At a
        singular target the free joint keeps its value from ``q0``; if ``q0`` itself (nearly)
        solves such a target, the answer is ``q0`` polished by local Newton steps instead of a
        representative radians away (see :meth:`._repair.Repair.track`; the label is then empty).

        Returns:
            ``success=False`` with ``q = q0`` (or zeros) when the target is out of reach, and
            the nearest out-of-limit solution with ``success=False`` when none is within limits.
        """
        T = np.ascontiguousarray(T_base_target, dtype=np.float64)
        ref = None if q0 is None else np.ascontiguousarray(q0, dtype=np.float64)
        start = np.zeros(self._n) if ref is None else ref
        if self._fast and T.shape == (4, 4) and start.shape == (self._n,):
            fast = self._one_fast(T, self._default_ref_row if ref is None else ref, start)
            if fast is not None and fast.kept:  # one kernel call: the solutions and the nearest
                best, errors, flags = fast.best, fast.errors, fast.flags
                return self._nearest_answer(
                    T,
                    ref,
                    start,
                    fast.q[-1],
                    bool(flags[1, best]),
                    float(errors[0, best]),
                    float(errors[2, best] if self._kernel_angles else self._angle_of(errors[1, best])),
                    self._labels_of(fast.mask)[best],
                    bool(flags[0, best]),
                    bool(flags[2, best]),
                    int(errors[3, best]),
                    fast.distance,
                )
        T = transform_single(T, "T_base_target")
        found = self._one(T, ref)
        if not found.slots:
            message = "the target is out of reach: no closed-form solution exists"
            label: tuple[str, ...] = ()
            twin = self._position_twin()
            if twin is not None:  # the best attempt: the nearest branch that reaches the position
                attempt = twin.solve(T, ref)
                if attempt.success:
                    start, label = attempt.q, attempt.label
                    message = (
                        "no branch meets the target orientation (this arm's orientation follows "
                        "from its tip position): the nearest branch that reaches the position"
                    )
            pos, ori = self._errors_at(start[None], T[None])
            return IKResult(
                q=start,
                success=False,
                position_error=float(pos[0]),
                orientation_error=float(ori[0]),
                iterations=0,
                solver=self.name,
                message=message,
                label=label,
            )
        # In-limit solutions first, else the nearest of all; each revolute joint as its
        # 2π-equivalent nearest the seed where that is within its limits (one compiled call).
        q = np.empty_like(found.q)
        best, distance = _kernels().pick_nearest(found.q, found.within, start, self._limits.table, q)
        return self._nearest_answer(
            T,
            ref,
            start,
            q[best],
            bool(found.within[best]),
            float(found.position_error[best]),
            float(found.orientation_error[best]),
            self._labels[found.slots[best]],
            bool(found.singular[best]),
            bool(found.refined[best]),
            int(found.iterations[best]),
            distance,
        )

    def _nearest_answer(
        self,
        T: FloatArray,
        ref: FloatArray | None,
        start: FloatArray,
        answer: FloatArray,
        within: bool,
        position_error: float,
        orientation_error: float,
        label: tuple[str, ...],
        singular: bool,
        refined: bool,
        iterations: int,
        distance: float,
    ) -> IKResult:
        """The :class:`IKResult` of :meth:`solve` from the solution nearest the seed ``start``.

        ``answer`` is that solution (each revolute joint as its 2π-equivalent nearest the seed), a
        row of an array made by this call (it is frozen and returned without a copy),
        ``distance`` its squared distance to the seed; the other arguments are its flags and
        errors, and ``ref`` the seed as given (None: no seed).
        """
        ok = within and position_error <= self.settings.position_tolerance
        if not self.position_only:
            ok = ok and orientation_error <= self.settings.orientation_tolerance
        # Near a singularity the representative may lie far from a seed that solves the target
        # too; on approximate geometry a branch may also be lost there: then follow the seed.
        tracked = None
        if ref is not None and (
            (ok and singular)
            or (
                self.approximate
                and (not ok or distance > 1e-12)
                and self._repair.relative_error(T, start, position_only=self.position_only) <= 1e3
            )
        ):
            tracked = self._repair.track(T, start, distance if ok else math.inf, self._bounds)
            if tracked is not None:  # not a leaf of the tree: no branch label
                answer, position_error, orientation_error, iterations = tracked
                ok = refined = True
                label, singular = (), self._repair.singular_at(answer)
        if not ok:
            message = "no closed-form solution within the joint limits"
        elif refined:
            message = "closed-form solution, refined by Newton–Raphson"
        else:
            message = "closed-form solution"
        if tracked is None:  # a row of an array this call made (the kernel's or the pick's): final
            answer.setflags(write=False)
            return IKResult._trusted(
                answer,
                ok,
                position_error,
                orientation_error,
                iterations,
                self.name,
                message,
                label,
                singular,
                refined,
            )
        return IKResult(
            q=answer,
            success=ok,
            position_error=position_error,
            orientation_error=orientation_error,
            iterations=iterations,
            solver=self.name,
            message=message,
            label=label,
            singular=singular,
            refined=refined,
        )

    def _position_twin(self) -> ClosedFormSolver | None:
        """For a pose task of a solver that also has a position task: the same solver for it.

        Such a solver (the planar 2R arm) sets its orientation by its position, so when no
        branch meets a full-pose target its best attempt is the nearest branch that reaches
        the position. None for other solvers (built once, then kept).
        """
        if self.position_only or "position" not in self.tasks:
            return None
        twin: ClosedFormSolver | None = self.__dict__.get("_twin")
        if twin is None:
            twin = type(self)._match(
                self.chain,
                AxisMatcher(self.name, self.chain, self.settings.geometry),
                dataclasses.replace(self.settings, task="position"),
            )
            self.__dict__["_twin"] = twin
        return twin

    def solve_batch(self, T_base_target: FloatArray, q0: FloatArray | None = None) -> IKBatchResult:
        """The solution nearest ``q0[i]`` for each of ``(N, 4, 4)`` targets, in one vectorised call.

        As :meth:`solve`, per target; targets out of reach keep ``q0[i]`` (or zeros).
        """
        T = np.asarray(T_base_target, dtype=np.float64).reshape(-1, 4, 4)
        if T.shape[0] == 0:
            return IKBatchResult(
                q=np.zeros((0, self._n)),
                success=np.zeros(0, dtype=bool),
                position_error=np.zeros(0),
                orientation_error=np.zeros(0),
                iterations=np.zeros(0, dtype=np.int64),
                solver=self.name,
            )
        ref = None if q0 is None else np.asarray(q0, dtype=np.float64).reshape(-1, self._n)
        block = self._block(T, ref)
        best, q, found, within = self._pick(block, ref)
        rows = np.arange(T.shape[0])
        pos = block.position_error[rows, best].copy()
        ori = block.orientation_error[rows, best].copy()
        if not found.all():
            missing = np.flatnonzero(~found)
            start = np.zeros((missing.size, self._n)) if ref is None else ref[missing]
            twin = self._position_twin()
            if twin is not None:  # the best attempt: the nearest branch that reaches the position
                attempt = twin.solve_batch(T[missing], start)
                start = np.where(attempt.success[:, None], attempt.q, start)
            q[missing] = start
            pos[missing], ori[missing] = self._errors_at(start, T[missing])
        return IKBatchResult(
            q=q,
            success=self._success(block, best, found, within),
            position_error=pos,
            orientation_error=ori,
            iterations=block.iterations[rows, best],
            solver=self.name,
        )
