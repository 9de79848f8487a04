"""The base class of the closed-form solvers: branch trees, refinement, checks and answers.

A closed-form solver is a *branch tree*: each ± choice of a quadratic-like step (shoulder,
elbow, wrist) is one level, so a 6R arm has 2³ = 8 leaves. Subclasses write the tree once, in
:meth:`ClosedFormSolver._tree`, against the backends of :mod:`._subproblems` (floats for one
target, numpy arrays for many). This module then

1. refines the leaves by Newton–Raphson on the true chain when the geometry matched only
   approximately (:func:`robokin.ik._newton.newton_raphson`, body form), and flags a refined
   answer singular only where the true chain's Jacobian loses rank,
2. wraps revolute joints into (−π, π] or into their limits (:mod:`._limits`) and flags the
   solutions that respect the limits,
3. evaluates the forward kinematics of every leaf on the true chain (:mod:`._verify`) and keeps
   only those that reach the target within ``position_tolerance`` / ``orientation_tolerance``
   (exact answers reach it to rounding error; the check guards clamped near-singular roots),
4. packs the result as :class:`~robokin.ik.IKSolutions` (one target) or
   :class:`~robokin.ik.IKSolutionsBatch` (N targets), or picks the solution nearest a seed.

One target (:meth:`ClosedFormSolver.solve_all`, :meth:`ClosedFormSolver.solve`) takes a lean
path: the tree runs on floats, only the k leaves with a root go on, as one ``(k, 2n)`` array,
through steps 1–3 (one stacked product checks all k), and the answer wraps the final read-only
arrays without copying them. Batches carry all 2^depth slots per target.
"""

from __future__ import annotations

import itertools
import math
from abc import abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple, TypeVar

import numpy as np

from ..._chain import Chain
from ..._kinematics import PoEModel
from ..._lie import _inverse, _log_transform
from ...typing import FloatArray
from .._base import (
    AnalyticSolver,
    IKBatchResult,
    IKResult,
    IKSolutions,
    IKSolutionsBatch,
)
from .._lm import length_scale_of
from ._frames import Target
from ._geometry import AxisMatcher, IdealAxes
from ._limits import JointLimits
from ._options import OPTION_DEFAULTS, AnalyticSettings
from ._subproblems import Ops, Scalar, Vectorised
from ._verify import (
    StackedCheck,
    fk_components,
    fk_plan,
    frobenius_bound,
    interleave,
    pose_errors,
    rotation_angle,
)

__all__ = ["OPTION_DEFAULTS", "AnalyticSettings", "ClosedFormSolver", "Emit", "Leaf"]

_S = TypeVar("_S", bound="ClosedFormSolver")
# Checks of up to this many solutions use stacked 4×4 products; more use the component sweep.
_SMALL_ROWS = 256
# Up to this many targets are solved one by one with floats; more at once with numpy arrays.
_SCALAR_TARGETS = 8
_INV_SQRT2 = 1.0 / math.sqrt(2.0)
# A twist tolerance no step meets: one unconditional Newton–Raphson step.
_TINY = 1e-300
# Newton–Raphson steps that polish a near-singular leaf, and the error (relative to the
# tolerances) under which it counts as polished: 1e-6 of the default tolerances, ~1e-12.
_POLISH_STEPS = 3
_POLISHED = 1e-6
# Leaves whose errors exceed this fraction of the tolerances (1e-10 by default) are polished.
_SHARP = 1e-4
# Singular values below this fraction of the largest are left out of a local Newton step.
_RCOND = 1e-6
# Local Newton steps from the seed at a singular target, and the error (relative to the
# tolerances) the result must meet to be preferred to the closed form's representative.
_TRACK_STEPS = 5
_TRACKED = 1e-3
_MUCH_NEARER = 0.01  # squared: a tenth of the distance
# Largest difference of two unit screws (moments relative to the arm's scale) on one line: a
# shift of the free pair along axes this close moves the tip by under 1e-10 per radian.
_COINCIDENT = 1e-10

Leaf = tuple[tuple[Any, ...], Any, Any]
"""One leaf of a branch tree, ``(values, ok, singular)``: ``values`` holds (cos θ, sin θ) for each
revolute joint and (value, 0.0) for each prismatic one, in joint order."""

Emit = Callable[[Leaf], None]
"""Receives the leaves of a branch tree (``list.append`` of the list that collects them)."""


class _Found(NamedTuple):
    """The solutions of one target: k rows, in branch order."""

    slots: tuple[int, ...]
    q: FloatArray
    singular: np.ndarray
    within: np.ndarray
    position_error: FloatArray
    orientation_error: FloatArray
    refined: np.ndarray
    iterations: np.ndarray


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


_chained = itertools.chain.from_iterable


def _frozen(array: Any) -> Any:
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class _Block:
    """All branches of N targets: arrays ``(N, B, ...)``."""

    q: FloatArray
    ok: np.ndarray
    singular: np.ndarray
    within: np.ndarray
    position_error: FloatArray
    orientation_error: FloatArray
    refined: np.ndarray
    iterations: np.ndarray


class ClosedFormSolver(AnalyticSolver):
    """Base of the bundled closed-form solvers (see the module docstring for the pipeline).

    Subclasses set :attr:`name`, :attr:`depth` (levels of ± branches), :attr:`branches` (the
    label of each of the 2^depth leaves, level 0 varying slowest; an instance may reorder them
    in ``_labels`` when its tree nests the levels differently) and implement :meth:`_match`
    (geometry detection, raising :class:`~robokin.ik.NotApplicable`) and :meth:`_tree`.

    Attributes:
        ideal: The idealised axes the closed form is built on.
        settings: The validated options.
        approximate: True when the chain matched only within tolerance (answers are refined).
        match_note: How the chain matched, in words.
    """

    branches: ClassVar[tuple[tuple[str, ...], ...]]
    depth: ClassVar[int] = 3
    #: True for solvers of a position task (planar 2R): the orientation is not checked.
    position_only: ClassVar[bool] = False

    def __init__(self, chain: Chain, ideal: IdealAxes, settings: AnalyticSettings) -> None:
        super().__init__(chain)
        self.ideal = ideal
        self.settings = settings
        self.approximate = ideal.approximate
        self.match_note = ideal.note
        self._labels = self.branches
        self._n = chain.dof
        self._limits = JointLimits(chain, settings.limit_tolerance)
        self._prismatic = self._limits.prismatic
        self._default_ref = tuple((math.cos(x), math.sin(x)) for x in self._limits.reference)
        # On idealised axes, accept roots out of reach by up to ~100× the relative deviation (as
        # clamped seeds): the true chain may reach a target the idealised one just misses, and
        # near a singularity of the arm the deviation reaches the wrist amplified.
        relative = 100.0 * ideal.deviation * max(1.0, 1.0 / ideal.scale) if ideal.approximate else 0.0
        reach = max(1.0, relative / settings.singularity_tolerance)
        self._scalar = Scalar(reach)
        self._vectorised = Vectorised(self.depth, reach)
        model = PoEModel.build(np.asarray(chain.screws_space, float), np.asarray(chain.home, float))
        self._plan = fk_plan(model)
        self._check = StackedCheck(model)
        # Acceptance of a solution: bounds on ‖p − p_target‖ [m] and ‖R − R_target‖_F.
        rotation_bound = math.inf if self.position_only else frobenius_bound(settings.orientation_tolerance)
        self._bounds = _frozen(np.array([settings.position_tolerance, rotation_bound]))
        self._sharp = _frozen(self._bounds * _SHARP)
        self._sharp_angle = math.inf if self.position_only else settings.orientation_tolerance * _SHARP
        self._small_angles = not self.position_only and settings.orientation_tolerance <= 1e-5
        # Read-only arrays shared by the answers of one target: all-False flags, 0 iterations.
        self._no_flags = [_frozen(np.zeros(k, bool)) for k in range(len(self.branches) + 1)]
        self._no_iterations = [_frozen(np.zeros(k, np.int64)) for k in range(len(self.branches) + 1)]
        self._all_slots = tuple(range(len(self.branches)))
        empty = _frozen(np.zeros(0))
        self._nothing = _Found(
            (),
            _frozen(np.zeros((0, self._n))),
            self._no_flags[0],
            self._no_flags[0],
            empty,
            empty,
            self._no_flags[0],
            self._no_iterations[0],
        )

    # ------------------------------------------------------------------ construction

    @classmethod
    def for_chain(cls: type[_S], chain: Chain, **options: Any) -> _S:
        """Match the chain's axis geometry and prepare the closed form.

        Args:
            chain: The chain.
            **options: See :class:`AnalyticSettings` (``angle_tolerance``, ``distance_tolerance``,
                ``exact_tolerance``, ``singularity_tolerance``, ``limit_tolerance``,
                ``position_tolerance``, ``orientation_tolerance``, ``all_equivalents``,
                ``refine_eps_omega``, ``refine_eps_v``, ``refine_max_iterations``).

        Raises:
            NotApplicable: The geometry does not fit (the reason names the failed relation and
                its measured value).
            UnknownNameError, InputError: Bad options.
        """
        settings = AnalyticSettings.from_options(cls.name, options, length_scale_of(chain))
        matcher = AxisMatcher(cls.name, chain, settings.geometry)
        return cls._match(chain, matcher, settings)

    @classmethod
    @abstractmethod
    def _match(cls: type[_S], chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> _S:
        """Check the geometry with ``matcher`` and build the solver (or raise NotApplicable)."""

    @abstractmethod
    def _tree(self, ops: Ops, target: Target, ref: Sequence[tuple[Any, Any]], emit: Emit) -> None:
        """The closed form for the idealised axes, calling ``emit`` once per leaf.

        Args:
            ops: The backend (floats for one target, arrays for a batch).
            target: The target poses in component form.
            ref: Per joint, the (cos, sin) of the reference value a free joint takes.
            emit: Receives the leaves in branch order (level 0 slowest); with the vectorised
                backend it is called once, with arrays that broadcast to ``(2,) * depth + (N,)``.
        """

    # ------------------------------------------------------------------ the pipeline

    def _refs(self, ref: FloatArray | None) -> Sequence[tuple[Any, Any]]:
        if ref is None:
            return self._default_ref
        if ref.ndim == 1:
            return tuple((math.cos(x), math.sin(x)) for x in ref.tolist())
        return tuple((np.cos(ref[:, j]), np.sin(ref[:, j])) for j in range(self._n))

    def _leaves_scalar(
        self, T: FloatArray, ref: FloatArray | None
    ) -> tuple[FloatArray, np.ndarray, np.ndarray]:
        """One target at a time with floats: ``(values (N, B, 2n), ok (N, B), singular (N, B))``."""
        rows: list[tuple[Any, ...]] = []
        for i in range(T.shape[0]):
            leaves: list[Leaf] = []
            refs = self._refs(None if ref is None else (ref if ref.ndim == 1 else ref[i]))
            self._tree(self._scalar, Target(T[i].ravel().tolist()), refs, leaves.append)
            rows.extend((*v, o, g) for v, o, g in leaves)
        table = np.array(rows, dtype=np.float64).reshape(T.shape[0], len(self._labels), -1)
        return table[..., :-2], table[..., -2] != 0.0, table[..., -1] != 0.0

    def _leaves_vectorised(
        self, T: FloatArray, ref: FloatArray | None
    ) -> tuple[FloatArray, np.ndarray, np.ndarray]:
        """All targets at once with arrays: ``(values (N, B, 2n), ok (N, B), singular (N, B))``."""
        n_targets, b = T.shape[0], len(self._labels)
        target = Target(np.ascontiguousarray(T.reshape(n_targets, 16).T))
        out: list[Leaf] = []
        self._tree(self._vectorised, target, self._refs(ref), out.append)
        values, ok, singular = out[0]
        shape = (2,) * self.depth + (n_targets,)
        stacked = np.empty((len(values), *shape))
        for k, v in enumerate(values):
            stacked[k] = v
        flags = np.empty((2, *shape), dtype=bool)
        flags[0], flags[1] = ok, singular
        flat = flags.reshape(2, b, n_targets).transpose(0, 2, 1)
        return stacked.reshape(len(values), b, n_targets).transpose(2, 1, 0), flat[0], flat[1]

    def _one(self, T: FloatArray, ref: FloatArray | None) -> _Found:
        """Every solution of one ``(4, 4)`` target (``ref``: None or ``(n,)``), with floats.

        The same pipeline as :meth:`_block`, on the k leaves that have a root only.
        """
        leaves: list[Leaf] = []
        self._tree(self._scalar, Target(T.ravel().tolist()), self._refs(ref), leaves.append)
        kept = [leaf for leaf in leaves if leaf[1]]
        count = len(kept)
        if not count:
            return self._nothing
        if count == len(leaves):
            slots = self._all_slots
        else:
            slots = tuple(k for k, leaf in enumerate(leaves) if leaf[1])
        flags = [leaf[2] for leaf in kept]
        flagged = any(flags)
        # One flat pass over the floats (faster than np.array of a list of tuples).
        width = 2 * self._n
        flat = _chained([leaf[0] for leaf in kept])
        values = np.fromiter(flat, np.float64, count * width).reshape(count, width)
        # Adding 0.0 turns a sine of −0.0 into +0.0, so that atan2 gives (−π, π], never −π.
        q = np.arctan2(values[:, 1::2] + 0.0, values[:, 0::2])
        if self._prismatic.size:
            q[:, self._prismatic] = values[:, 2 * self._prismatic]
        refined, iterations = self._no_flags[count], self._no_iterations[count]
        converged = None
        if self.approximate:
            converged = np.ones((1, count), bool)
            singular = np.array([flags], dtype=bool)
            refined = np.zeros((1, count), bool)
            iterations = np.zeros((1, count), np.int64)
            self._refine(T[None], q[None], converged, singular, refined, iterations)
            singular, refined, iterations, converged = singular[0], refined[0], iterations[0], converged[0]
            values = interleave(q)
        elif flagged:
            singular = _frozen(np.array(flags, dtype=bool))
        else:
            singular = self._no_flags[count]
        q, within = self._limits.wrap(q, principal=converged is None)
        if flagged and not within.all():
            q, within = q.copy(), within.copy()
            if self._slide(T[None], q[None], (singular & ~within)[None], within[None]):
                values = interleave(q)
        norms = self._check.norms(values, q, T[:3])
        sharp = norms <= self._sharp
        # count_nonzero: a much cheaper "all" than a ufunc reduction on a few values.
        if converged is None and np.count_nonzero(sharp) == sharp.size:  # all exact: all reached
            if self._small_angles:  # θ = 2 asin(‖ΔR‖_F/(2√2)) = ‖ΔR‖_F/√2 to a relative θ²/24 ≤ 5e-12
                ori = norms[:, 1] * _INV_SQRT2
            else:
                ori = rotation_angle(norms[:, 1], clamp=self.position_only)
            norms.setflags(write=False)  # before slicing: the view of the positions is read-only too
            return _Found(
                tuple(slots),
                _frozen(q),
                singular,
                _frozen(within),
                norms[:, 0],
                _frozen(ori),
                refined,
                iterations,
            )
        polished = False
        if converged is None:  # exact geometry, but some leaves are off (near a singularity)
            refined, iterations = np.zeros(count, bool), np.zeros(count, np.int64)
            loose = ~sharp.all(axis=1)
            if self._polish(T[None], q[None], loose[None], refined[None], iterations[None]):
                polished = True
                q, within = self._limits.wrap(q)
                values = interleave(q)
                norms = self._check.norms(values, q, T[:3])
        keep = (norms <= self._bounds).all(axis=1)
        if converged is not None:
            keep &= converged
        if converged is not None or polished:  # refined leaves may meet: list each solution once
            self._dedupe(q[None], keep[None])
        rows_kept = np.flatnonzero(keep)
        norms = _frozen(norms[rows_kept])
        return _Found(
            tuple(slots[i] for i in rows_kept.tolist()),
            _frozen(q[rows_kept]),
            _frozen(singular[rows_kept]),
            _frozen(within[rows_kept]),
            norms[:, 0],
            _frozen(rotation_angle(norms[:, 1])),
            _frozen(refined[rows_kept]),
            iterations[rows_kept],
        )

    def _block(self, T: FloatArray, ref: FloatArray | None, *, verify: bool = True) -> _Block:
        """All branches of ``(N, 4, 4)`` targets (``ref``: None, ``(n,)`` or ``(N, n)``)."""
        n_targets, b = T.shape[0], len(self._labels)
        if n_targets <= _SCALAR_TARGETS:
            values, ok, singular = self._leaves_scalar(T, ref)
        else:
            values, ok, singular = self._leaves_vectorised(T, ref)
        q = np.arctan2(values[..., 1::2], values[..., 0::2])
        if self._prismatic.size:
            q[..., self._prismatic] = values[..., 2 * self._prismatic]
        refined = np.zeros((n_targets, b), bool)
        iterations = np.zeros((n_targets, b), np.int64)
        if self.approximate:
            self._refine(T, q, ok, singular, refined, iterations)
            values = interleave(q)
        q, within = self._limits.wrap(q)
        if self._slide(T, q, ok & singular & ~within, within):
            values = interleave(q)
        polished = False
        if verify:
            pos, ori = self._errors(values, q, T)
            loose = ok & ((pos > self._sharp[0]) | (ori > self._sharp_angle))
            if not self.approximate and loose.any() and self._polish(T, q, loose, refined, iterations):
                polished = True
                rows = np.nonzero(loose)
                q[rows], within[rows] = self._limits.wrap(q[rows])
                pos[rows], ori[rows] = self._errors_at(q[rows], T[rows[0]])
            reached = pos <= self.settings.position_tolerance
            if not self.position_only:
                reached &= ori <= self.settings.orientation_tolerance
            ok &= reached
        else:
            pos = ori = np.full((n_targets, b), np.nan)
        if self.approximate:
            self._dedupe(q, ok)
        elif polished:
            self._dedupe(q, ok, np.flatnonzero(loose.any(axis=1)).tolist())
        return _Block(q, ok, singular & ok, within & ok, pos, ori, refined & ok, iterations)

    def _refine(
        self,
        T: FloatArray,
        q: FloatArray,
        ok: np.ndarray,
        singular: np.ndarray,
        refined: np.ndarray,
        iterations: np.ndarray,
    ) -> None:
        """Polish every valid leaf on the true chain in place (leaves that do not converge drop).

        First by :meth:`_local_newton`, which stays on the leaf's branch; a leaf it cannot bring
        to ~1e-12 goes through the book's Newton–Raphson (:func:`robokin.ik.newton_raphson`,
        body form) instead. The singular flags of the idealised tree are replaced by
        :meth:`_singular_at` of the refined answers: a near-double root of the idealised
        equations is not a singularity of the true chain.
        """
        from .._newton import newton_raphson

        s = self.settings
        for i, k in zip(*np.nonzero(ok), strict=True):
            local, steps, error = self._local_newton(T[i], q[i, k], s.refine_max_iterations)
            if error <= _POLISHED:  # converged without leaving the branch (the usual case)
                q[i, k], refined[i, k], iterations[i, k] = local, True, steps
                singular[i, k] = self._singular_at(local)
                continue
            result = newton_raphson(
                self.chain,
                T[i],
                q[i, k],
                form="body",
                eps_omega=s.refine_eps_omega,
                eps_v=s.refine_eps_v,
                max_iterations=s.refine_max_iterations,
            )
            if not (result.success and np.isfinite(result.q).all()):
                ok[i, k] = False
                continue
            # One more step: the twist test stops as soon as ‖V_b‖ ≤ ε, which leaves the joints
            # off by up to ε/σ_min on an ill-conditioned arm; the quadratic step removes that.
            polished = newton_raphson(
                self.chain, T[i], result.q, form="body", eps_omega=_TINY, eps_v=_TINY, max_iterations=1
            )
            better = (
                np.isfinite(polished.q).all()
                and polished.position_error <= max(result.position_error, _TINY)
                and polished.orientation_error <= max(result.orientation_error, _TINY)
            )
            q[i, k] = polished.q if better else result.q
            refined[i, k] = True
            iterations[i, k] = result.iterations + 1
            singular[i, k] = self._singular_at(q[i, k])

    def _polish(
        self, T: FloatArray, q: FloatArray, rows: np.ndarray, refined: np.ndarray, iterations: np.ndarray
    ) -> bool:
        """Local Newton–Raphson steps on the leaves ``rows`` of ``q`` ``(N, B, n)`` that miss by > 1e-10.

        Near a singularity the closed form is ill-conditioned: a root computed from a
        discriminant d carries an error of about √(rounding of d), so a leaf near a singular
        configuration may miss its target by up to ~1e-8 (exact leaves miss by ~1e-16). Up to
        :data:`_POLISH_STEPS` steps of :meth:`_local_newton` on the true chain remove that
        without leaving the leaf's branch. Changed leaves are flagged in ``refined`` with their
        step count in ``iterations`` (in place).

        Returns:
            Whether any leaf changed.
        """
        changed = False
        for i, k in zip(*np.nonzero(rows), strict=True):
            best, steps, _ = self._local_newton(T[i], q[i, k], _POLISH_STEPS)
            if steps:
                q[i, k], refined[i, k], iterations[i, k], changed = best, True, steps, True
        return changed

    def _local_newton(self, T: FloatArray, q: FloatArray, max_steps: int) -> tuple[FloatArray, int, float]:
        """Newton–Raphson (MR §6.2) from ``q`` ``(n,)`` towards ``T`` that stays near ``q``.

        Each step solves J Δθ = V (body twist and Jacobian; tip position for a position task)
        with the pseudoinverse truncated at singular values below :data:`_RCOND` times the
        largest: near a singularity the plain pseudoinverse turns a 1e-9 error into a step of
        radians along the near-self-motion (e.g. θ4 − θ6 of a nearly straight wrist), onto
        another branch. A step is kept only while it lowers the larger of the position and
        orientation errors (each relative to its tolerance), so ``q`` is never made worse.

        Returns:
            ``(q, steps kept, error relative to the tolerances)``.
        """
        best = np.array(q, dtype=np.float64)
        worst = self._relative_error(T, best)
        steps = 0
        while steps < max_steps and worst > _POLISHED:
            tip = self.chain.fk(best)
            if self.position_only:
                jac, error = self._task_jacobian(best), T[:3, 3] - tip[:3, 3]
            else:
                jac, error = self.chain.jacobian(best, "body"), _log_transform(_inverse(tip) @ T)
            u, sigma, vt = np.linalg.svd(jac, full_matrices=False)
            keep = sigma > _RCOND * sigma[0]
            trial = best + vt[keep].T @ ((u[:, keep].T @ error) / sigma[keep])
            if not np.isfinite(trial).all():
                break
            error_now = self._relative_error(T, trial)
            if not error_now < worst:
                break
            best, worst, steps = trial, error_now, steps + 1
        return best, steps, worst

    def _slide(self, T: FloatArray, q: FloatArray, rows: np.ndarray, within: np.ndarray) -> bool:
        """Bring singular leaves ``rows`` of ``q`` ``(N, B, n)`` into the limits along their free pair.

        At a singular target two revolute joints may turn about one line (θ5 = 0 of a spherical
        wrist lines up axes 4 and 6), so only θi + g·θj is determined (g = ±1 by the axis
        directions) and the representative puts the whole sum into one joint, perhaps beyond
        its limit. Such a pair is found where the space Jacobian's columns i and j agree up to
        sign to rounding error (MR §5.3: the screw axes at q; the joints of a merely
        near-singular wrist are not free and are left alone); the shift of smallest size that
        puts both joints within their limits is applied if every other joint already is, and
        kept only if the pose still meets the tolerances. Updates ``q`` and ``within`` in place.

        Returns:
            Whether any leaf changed.
        """
        changed = False
        limits, revolute = self._limits, self._limits.revolute
        scale = self.ideal.scale
        weights = np.array([1.0, 1.0, 1.0, 1.0 / scale, 1.0 / scale, 1.0 / scale])
        for i, k in zip(*np.nonzero(rows), strict=True):
            row = q[i, k]
            outside = set(np.flatnonzero(~limits.inside(row)).tolist())
            jac = self.chain.jacobian(row, "space")
            for a, b in itertools.combinations(np.flatnonzero(revolute).tolist(), 2):
                if not outside <= {a, b}:
                    continue
                for g in (1.0, -1.0):
                    if np.abs((jac[:, a] - g * jac[:, b]) * weights).max() > _COINCIDENT:
                        continue
                    t = limits.slide(row, a, b, g)
                    if t is None:
                        continue
                    moved = row.copy()
                    moved[a] += t
                    moved[b] -= g * t
                    moved, inside = limits.wrap(moved)
                    norms = self._check.norms(interleave(moved[None]), moved[None], T[i, :3])
                    if inside and (norms <= self._bounds).all():
                        q[i, k], within[i, k], changed = moved, True, True
                        break
                if within[i, k]:
                    break
        return changed

    def _task_jacobian(self, q: FloatArray) -> FloatArray:
        """The space Jacobian ``(6, n)`` at ``q`` (MR eq. 5.11), or ``(3, n)`` for a position task.

        For a position task the rows are the velocity v + ω × p of the tip point p.
        """
        jac = self.chain.jacobian(q, "space")
        if self.position_only:
            p = self.chain.fk(q)[:3, 3]
            jac = jac[3:] + np.cross(jac[:3].T, p).T
        return np.asarray(jac, dtype=np.float64)

    def _singular_at(self, q: FloatArray) -> bool:
        """Whether the task Jacobian at ``q`` loses rank.

        That is, its smallest singular value (of the min(rows, n) the task can have) is below
        √singularity_tolerance times the largest: the scale at which the closed forms'
        discriminants fall below singularity_tolerance.
        """
        jac = self._task_jacobian(q)
        sigma = np.linalg.svd(jac, compute_uv=False)
        return bool(sigma[min(jac.shape) - 1] <= math.sqrt(self.settings.singularity_tolerance) * sigma[0])

    def _dedupe(self, q: FloatArray, ok: np.ndarray, targets: Sequence[int] | None = None) -> None:
        """Drop leaves equal (mod 2π for revolute joints) to an earlier leaf of the same target.

        Only the ``targets`` given (default: all) are checked.
        """
        for i in range(q.shape[0]) if targets is None else targets:
            kept: list[FloatArray] = []
            for k in np.flatnonzero(ok[i]):
                if any(self._limits.same(q[i, k], other) for other in kept):
                    ok[i, k] = False
                else:
                    kept.append(q[i, k])

    def _errors(self, values: FloatArray, q: FloatArray, T: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Position [m] and orientation [rad] errors of ``(N, B, n)`` solutions against their targets.

        ``values`` ``(N, B, 2n)`` holds (cos, sin) per revolute joint as the branch trees emit them.
        The forward kinematics is that of the true chain, never of the idealised axes.
        """
        n_targets, b, n = q.shape
        rows = n_targets * b
        if rows <= _SMALL_ROWS:
            target = np.repeat(T[:, :3, :], b, axis=0)
            pos, ori = self._check.errors(values.reshape(rows, 2 * n), q.reshape(rows, n), target)
            return pos.reshape(n_targets, b), ori.reshape(n_targets, b)
        pose = fk_components(
            self._plan,
            values[..., 0::2].transpose(2, 0, 1),
            values[..., 1::2].transpose(2, 0, 1),
            q.transpose(2, 0, 1),
        )
        return pose_errors(pose, T[:, :3, :].reshape(n_targets, 12).T[:, :, None])

    def _errors_at(self, q: FloatArray, T: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Errors of ``(M, n)`` configurations against ``(M, 4, 4)`` targets."""
        pos, ori = self._errors(interleave(q)[:, None], q[:, None], T)
        return pos[:, 0], ori[:, 0]

    # ------------------------------------------------------------------ public answers

    def solve_all(self, T_base_target: FloatArray) -> IKSolutions:
        """Every closed-form solution of one ``(4, 4)`` target (none if it is out of reach).

        Revolute joints are wrapped into their limits (into (−π, π] when unlimited); solutions
        outside the limits are kept, flagged ``within_limits=False``. A singular target (a free
        joint) gives one representative with the free joint at 0 (clipped into its limits),
        flagged ``singular``. With ``all_equivalents=True`` every in-range 2π-equivalent of a
        revolute joint value is listed too.
        """
        found = self._one(np.asarray(T_base_target, dtype=np.float64), None)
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
            found.q,
            labels,
            found.singular,
            found.within,
            found.position_error,
            found.orientation_error,
            self.name,
            found.refined,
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
        return IKSolutionsBatch(
            q=np.where(block.ok[..., None], block.q, np.nan),
            valid=block.ok,
            labels=self._labels,
            singular=block.singular,
            within_limits=block.within,
            position_error=np.where(block.ok, block.position_error, np.nan),
            orientation_error=np.where(block.ok, block.orientation_error, np.nan),
            solver=self.name,
            refined=block.refined,
        )

    def _pick(
        self, block: _Block, q0: FloatArray | None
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

    def _success(self, block: _Block, best: np.ndarray, found: np.ndarray, within: np.ndarray) -> np.ndarray:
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
        representative radians away (see :meth:`_track`; the label is then empty).

        Returns:
            ``success=False`` with ``q = q0`` (or zeros) when the target is out of reach, and
            the nearest out-of-limit solution with ``success=False`` when none is within limits.
        """
        T = np.asarray(T_base_target, dtype=np.float64)
        ref = None if q0 is None else np.asarray(q0, dtype=np.float64)
        found = self._one(T, ref)
        start = np.zeros(self._n) if ref is None else ref
        if not found.slots:
            pos, ori = self._check.errors(interleave(start[None]), start[None], T[:3])
            return IKResult(
                q=start,
                success=False,
                position_error=float(pos[0]),
                orientation_error=float(ori[0]),
                iterations=0,
                solver=self.name,
                message="the target is out of reach: no closed-form solution exists",
            )
        q = self._limits.nearest(found.q, start)
        # Solutions are bounded by the arm's geometry: only a seed can make the distances overflow.
        dist = _distances(q - start, huge=ref is not None and max(map(abs, start.tolist())) > 1e100)
        within = found.within
        best = int(np.argmin(np.where(within, dist, np.inf)))
        if not within[best]:  # no solution within the limits: the nearest of all
            best = int(np.argmin(dist))
        position_error = float(found.position_error[best])
        orientation_error = float(found.orientation_error[best])
        ok = bool(within[best]) and position_error <= self.settings.position_tolerance
        if not self.position_only:
            ok = ok and orientation_error <= self.settings.orientation_tolerance
        refined = bool(found.refined[best])
        answer, iterations = q[best], int(found.iterations[best])
        label, singular = self._labels[found.slots[best]], bool(found.singular[best])
        # Near a singularity the representative may lie far from a seed that solves the target
        # too; on approximate geometry a branch may also be lost there: then follow the seed.
        if ref is not None and (
            (ok and found.singular[best])
            or (self.approximate and (not ok or dist[best] > 1e-12) and self._relative_error(T, start) <= 1e3)
        ):
            tracked = self._track(T, start, float(dist[best]) if ok else math.inf)
            if tracked is not None:  # not a leaf of the tree: no branch label
                answer, position_error, orientation_error, iterations = tracked
                ok = refined = True
                label, singular = (), self._singular_at(answer)
        if not ok:
            message = "no closed-form solution within the joint limits"
        elif refined:
            message = "closed-form solution, refined by Newton–Raphson"
        else:
            message = "closed-form solution"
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

    def _relative_error(self, T: FloatArray, q: FloatArray) -> float:
        """The larger of ``q``'s position and orientation errors at ``T``, each over its tolerance.

        The orientation is left out for a position task.
        """
        pos, ori = self._check.errors(interleave(q[None]), q[None], T[:3])
        s = self.settings
        error = float(pos[0]) / s.position_tolerance
        return error if self.position_only else max(error, float(ori[0]) / s.orientation_tolerance)

    def _track(
        self, T: FloatArray, seed: FloatArray, distance: float
    ) -> tuple[FloatArray, float, float, int] | None:
        """A solution near ``seed`` when the closed form's nearest one is singular, or None.

        At (or within ~1e-7 of) a singularity the solutions form a near-continuum (θ4 ± θ6 of a
        straight wrist): the closed form returns one representative, which can lie radians
        from a seed that solves the target as well (a robot holding a straight wrist, asked
        for the pose it is at); on approximate geometry the refinement may even lose the
        seed's branch there. :meth:`_local_newton` from the seed is kept when it meets the
        tolerances to within 1e-3 of them, respects the limits and is at most a tenth as far
        from the seed as the representative (``distance``, squared as by :func:`_distances`),
        so that otherwise the free joint keeps the seed's value as documented in :meth:`solve`.

        Returns:
            ``(q, position error, orientation error, steps)`` or None.
        """
        q, steps, error = self._local_newton(T, seed, _TRACK_STEPS)
        if error > _TRACKED:
            return None
        wrapped, within = self._limits.wrap(q[None])
        near = self._limits.nearest(wrapped, seed)[0]
        if not within[0] or float(((near - seed) ** 2).sum()) >= _MUCH_NEARER * distance:
            return None
        pos, ori = self._check.errors(interleave(near[None]), near[None], T[:3])
        return near, float(pos[0]), float(ori[0]), steps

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
