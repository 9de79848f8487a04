"""The closed-form pipeline: branch trees, then one ordered list of stages for one target or many.

A closed-form solver is a *branch tree*: each ± choice of a quadratic-like step (shoulder,
elbow, wrist) is one level, so a 6R arm has 2³ = 8 leaves. Subclasses write the tree once, in
:meth:`Pipeline._tree`, against the backends of :mod:`._subproblems` (floats for one target,
numpy arrays for many). Both entry points — :meth:`Pipeline._one` (one target, floats, only the
k leaves with a root) and :meth:`Pipeline._block` (N targets, every slot) — then run the same
stages, in this order, on ``(N, B, n)`` arrays (:meth:`Pipeline._stages`):

1. **angles**: θ = atan2(sin, cos) of each revolute joint, in (−π, π];
2. **refine** (approximate geometry only): every leaf of every target by vectorised Newton
   steps on the true chain (:meth:`._repair.Repair.refine`), with the singular flags replaced
   by the true chain's rank test;
3. **wrap** revolute joints into their limits (:mod:`._limits`; ``principal`` when the values
   are still atan2's);
4. **slide** singular leaves outside the limits along their free pair;
5. **check** every leaf's pose on the true chain (:mod:`._verify`);
6. **polish** (exact geometry) leaves that miss by more than 1e-4 of the tolerances;
7. **filter** the leaves that miss the target (``position_tolerance`` / ``orientation_tolerance``;
   the position alone for a position task) and, where leaves were changed by steps 2 or 6,
   **dedupe** those that converged onto one solution.

When every leaf of an exact match is already within 1e-4 of the tolerances after step 5 (the
usual case), steps 6 and 7 have nothing to do and are skipped.
"""

from __future__ import annotations

import itertools
import math
from abc import abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar, NamedTuple, TypeVar, cast

import numpy as np

from ..._chain import Chain
from ..._kinematics import PoEModel
from ...typing import FloatArray
from .._base import AnalyticSolver
from ._frames import Target
from ._geometry import AxisMatcher, IdealAxes
from ._limits import JointLimits
from ._options import AnalyticSettings
from ._repair import Repair
from ._subproblems import Ops, Scalar, Vectorised
from ._tuning import INV_SQRT2, SCALAR_TARGETS, SHARP, SMALL_ROWS
from ._verify import StackedCheck, fk_components, fk_plan, frobenius_bound, interleave, rotation_angle

__all__ = ["Emit", "Leaf", "Pipeline"]

_S = TypeVar("_S", bound="Pipeline")

Leaf = tuple[tuple[Any, ...], Any, Any]
"""One leaf of a branch tree, ``(values, ok, singular)``: ``values`` holds (cos θ, sin θ) for each
revolute joint and (value, 0.0) for each prismatic one, in joint order."""

Emit = Callable[[Leaf], None]
"""Receives the leaves of a branch tree (``list.append`` of the list that collects them)."""

_chained = itertools.chain.from_iterable


def frozen(array: Any) -> Any:
    """``array`` made read-only (returned for chaining)."""
    array.setflags(write=False)
    return array


class Found(NamedTuple):
    """The solutions of one target: k rows, in branch order."""

    slots: tuple[int, ...]
    q: FloatArray
    singular: np.ndarray
    within: np.ndarray
    position_error: FloatArray
    orientation_error: FloatArray
    refined: np.ndarray
    iterations: np.ndarray


@dataclass(frozen=True, eq=False)
class Block:
    """All branches of N targets: arrays ``(N, B, ...)``; invalid slots have ``ok`` False."""

    q: FloatArray
    ok: np.ndarray
    singular: np.ndarray
    within: np.ndarray
    position_error: FloatArray
    orientation_error: FloatArray
    refined: np.ndarray
    iterations: np.ndarray


class _Staged(NamedTuple):
    """What the stages leave: ``(N, B, ...)`` arrays.

    ``ok``, ``refined`` and ``iterations`` are None when no stage changed them (every leaf
    valid, none refined); ``norms`` is None when the check was skipped.
    """

    q: FloatArray
    ok: np.ndarray | None
    singular: np.ndarray
    within: np.ndarray
    norms: FloatArray | None
    refined: np.ndarray | None
    iterations: np.ndarray | None
    sharp: bool


class Pipeline(AnalyticSolver):
    """Base of the closed-form solvers: the branch tree's interface and the shared stages.

    Subclasses set ``name``, :attr:`depth` (levels of ± branches), :attr:`branches` (the label
    of each of the 2^depth leaves, level 0 varying slowest; an instance may reorder them in
    ``_labels`` when its tree nests the levels differently) and implement :meth:`_match`
    (geometry detection, raising :class:`~robokin.ik.NotApplicable`) and :meth:`_tree`.

    Attributes:
        ideal: The idealised axes the closed form is built on.
        settings: The validated options.
        approximate: True when the chain matched only within tolerance (answers are refined).
        match_note: How the chain matched, in words.
        position_only: True for a position task (``task="position"``): the orientation is not
            checked.
    """

    branches: ClassVar[tuple[tuple[str, ...], ...]]
    depth: ClassVar[int] = 3
    #: The tasks the closed form solves (``AnalyticSettings.task``); others raise NotApplicable.
    tasks: ClassVar[tuple[str, ...]] = ("pose",)
    #: Newton steps of the refinement act on the tip position only (a 2R arm).
    position_rows: ClassVar[bool] = False

    def __init__(self, chain: Chain, ideal: IdealAxes, settings: AnalyticSettings) -> None:
        super().__init__(chain)
        self.ideal = ideal
        self.settings = settings
        self.approximate = ideal.approximate
        self.match_note = ideal.note
        self.position_only = settings.task == "position"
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
        self._bounds = frozen(np.array([settings.position_tolerance, rotation_bound]))
        self._sharp = frozen(self._bounds * SHARP)
        self._small_angles = not self.position_only and settings.orientation_tolerance <= 1e-5
        self._repair = Repair(
            chain,
            model,
            self._check,
            self._limits,
            settings,
            position_rows=self.position_rows or self.position_only,
            position_task=self.position_only,
            scale=ideal.scale,
        )
        # Read-only arrays shared by the answers of one target: all-False flags, 0 iterations.
        self._no_flags = [frozen(np.zeros(k, bool)) for k in range(len(self.branches) + 1)]
        self._no_iterations = [frozen(np.zeros(k, np.int64)) for k in range(len(self.branches) + 1)]
        self._all_slots = tuple(range(len(self.branches)))
        empty = frozen(np.zeros(0))
        self._nothing = Found(
            (),
            frozen(np.zeros((0, self._n))),
            self._no_flags[0],
            self._no_flags[0],
            empty,
            empty,
            self._no_flags[0],
            self._no_iterations[0],
        )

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

    # ------------------------------------------------------------------ branch trees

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

    # ------------------------------------------------------------------ the stages

    def _angles(self, values: FloatArray) -> FloatArray:
        """Stage 1: joint values ``(..., n)`` from the leaves' ``(..., 2n)`` (cos, sin) pairs."""
        # Adding 0.0 turns a sine of −0.0 into +0.0; a sine of −1e-17 with a cosine of −1 still
        # rounds to −π, which is moved to π: atan2 then gives (−π, π], never −π.
        q = np.arctan2(values[..., 1::2] + 0.0, values[..., 0::2])
        np.copyto(q, math.pi, where=q == -math.pi)
        if self._prismatic.size:
            q[..., self._prismatic] = values[..., 2 * self._prismatic]
        return q

    def _refine(
        self,
        T: FloatArray,
        q: FloatArray,
        ok: np.ndarray,
        singular: np.ndarray,
        refined: np.ndarray,
        iterations: np.ndarray,
    ) -> None:
        """Stage 2: refine the valid leaves of ``q`` ``(N, B, n)`` on the true chain, in place.

        Leaves that do not converge are dropped from ``ok``; see :meth:`._repair.Repair.refine`.
        """
        self._repair.refine(T, q, ok, singular, refined, iterations)

    def _stages(
        self,
        T: FloatArray,
        q: FloatArray,
        values: FloatArray,
        ok: np.ndarray | None,
        singular: np.ndarray,
        *,
        verify: bool = True,
    ) -> _Staged:
        """Stages 2–7 on ``(N, B, n)`` leaves of ``(N, 4, 4)`` targets (see the module docstring).

        Args:
            T: The targets.
            q: Stage 1's joint values (not modified).
            values: The leaves' (cos, sin) pairs ``(N, B, 2n)``.
            ok: Which leaves have a root (None: all of them).
            singular: Their singular flags (not modified).
            verify: Run stages 5–7 (False: skip the check; the norms are None).
        """
        refined = iterations = None
        if self.approximate:
            shape = q.shape[:-1]
            ok = np.ones(shape, dtype=bool) if ok is None else ok.copy()
            q, singular = q.copy(), singular.copy()
            refined, iterations = np.zeros(shape, dtype=bool), np.zeros(shape, dtype=np.int64)
            self._refine(T, q, ok, singular, refined, iterations)
            values = interleave(q)
        q, within = self._limits.wrap(q, principal=not self.approximate)
        stuck = singular & ~within
        if ok is not None:
            stuck &= ok
        if stuck.any():
            q, within = q.copy(), within.copy()
            if self._repair.slide(T, q, stuck, within, self._bounds):
                values = interleave(q)
        if not verify:
            if self.approximate and ok is not None:  # refined leaves may meet: list each solution once
                self._repair.dedupe(q, ok)
            return _Staged(q, ok, singular, within, None, refined, iterations, False)
        norms = self._norms(values, q, T)
        sharp = norms <= self._sharp
        if ok is not None:  # slots without a root do not count
            sharp |= ~ok[..., None]
        # count_nonzero: a much cheaper "all" than a ufunc reduction on a few values.
        if not self.approximate and np.count_nonzero(sharp) == sharp.size:  # all exact: all reached
            return _Staged(q, ok, singular, within, norms, refined, iterations, True)
        polished: list[int] = []
        if not self.approximate:  # exact geometry, but some leaves are off (near a singularity)
            loose = ~sharp.all(axis=-1)
            if ok is not None:
                loose &= ok
            refined, iterations = np.zeros(loose.shape, dtype=bool), np.zeros(loose.shape, dtype=np.int64)
            q, within = q.copy(), within.copy()
            if self._repair.polish(T, q, loose, refined, iterations):
                rows = np.nonzero(loose)
                q[rows], within[rows] = self._limits.wrap(q[rows])
                norms[rows] = self._norms(interleave(q[rows])[:, None], q[rows][:, None], T[rows[0]])[:, 0]
                polished = np.flatnonzero(loose.any(axis=1)).tolist()
        keep = (norms <= self._bounds).all(axis=-1)
        ok = keep if ok is None else ok & keep
        if self.approximate:  # refined leaves may meet: list each solution once
            self._repair.dedupe(q, ok)
        elif polished:
            self._repair.dedupe(q, ok, polished)
        return _Staged(q, ok, singular, within, norms, refined, iterations, False)

    def _norms(self, values: FloatArray, q: FloatArray, T: FloatArray) -> FloatArray:
        """``(N, B, 2)`` ‖p − p_target‖ [m] and ‖R − R_target‖_F of ``(N, B, n)`` solutions.

        ``values`` ``(N, B, 2n)`` holds (cos, sin) per revolute joint as the branch trees emit them.
        The forward kinematics is that of the true chain, never of the idealised axes.
        """
        n_targets, b, n = q.shape
        rows = n_targets * b
        if rows <= SMALL_ROWS:
            target = T[0, :3] if n_targets == 1 else np.repeat(T[:, :3, :], b, axis=0)
            out: FloatArray = self._check.norms(values.reshape(rows, 2 * n), q.reshape(rows, n), target)
            return out.reshape(n_targets, b, 2)
        pose = fk_components(
            self._plan,
            values[..., 0::2].transpose(2, 0, 1),
            values[..., 1::2].transpose(2, 0, 1),
            q.transpose(2, 0, 1),
        )
        goal = T[:, :3, :].reshape(n_targets, 12).T[:, :, None]
        squares = np.zeros((n_targets, b, 2))
        for k in range(12):
            d = pose[k] - goal[k]
            squares[..., 0 if k % 4 == 3 else 1] += d * d
        return np.sqrt(squares, out=squares)

    def _angle(self, frobenius: FloatArray, sharp: bool) -> FloatArray:
        """Orientation errors [rad] from ‖R − R_target‖_F (all within 1e-4 of the tolerance: ``sharp``)."""
        if sharp and self._small_angles:  # θ = 2 asin(‖ΔR‖_F/(2√2)) = ‖ΔR‖_F/√2 to a relative θ²/24 ≤ 5e-12
            out: FloatArray = frobenius * INV_SQRT2
            return out
        return rotation_angle(frobenius, clamp=not sharp or self.position_only)

    # ------------------------------------------------------------------ the two entry points

    def _one(self, T: FloatArray, ref: FloatArray | None) -> Found:
        """Every solution of one ``(4, 4)`` target (``ref``: None or ``(n,)``), with floats.

        The tree runs on floats and only the k leaves with a root go through the stages, as
        one ``(1, k, n)`` block; the answer wraps the final read-only arrays without copying.
        """
        leaves: list[Leaf] = []
        self._tree(self._scalar, Target(T.ravel().tolist()), self._refs(ref), leaves.append)
        kept = [leaf for leaf in leaves if leaf[1]]
        count = len(kept)
        if not count:
            return self._nothing
        slots = (
            self._all_slots if count == len(leaves) else tuple(k for k, leaf in enumerate(leaves) if leaf[1])
        )
        flags = [leaf[2] for leaf in kept]
        # One flat pass over the floats (faster than np.array of a list of tuples).
        width = 2 * self._n
        flat = _chained([leaf[0] for leaf in kept])
        values = np.fromiter(flat, np.float64, count * width).reshape(1, count, width)
        singular = np.array(flags, dtype=bool)[None] if any(flags) else self._no_flags[count][None]
        staged = self._stages(T[None], self._angles(values), values, None, singular)
        q, norms = staged.q[0], cast(FloatArray, staged.norms)  # not None: verified
        if staged.ok is None:  # every leaf kept
            norms = frozen(norms[0])
            return Found(
                slots,
                frozen(q),
                frozen(staged.singular[0]),
                frozen(staged.within[0]),
                norms[:, 0],
                frozen(self._angle(norms[:, 1], staged.sharp)),
                self._no_flags[count] if staged.refined is None else frozen(staged.refined[0]),
                self._no_iterations[count] if staged.iterations is None else frozen(staged.iterations[0]),
            )
        rows = np.flatnonzero(staged.ok[0])
        kept_norms = frozen(norms[0, rows])
        refined = np.zeros(count, bool) if staged.refined is None else staged.refined[0]
        iterations = np.zeros(count, np.int64) if staged.iterations is None else staged.iterations[0]
        return Found(
            tuple(slots[i] for i in rows.tolist()),
            frozen(q[rows]),
            frozen(staged.singular[0, rows]),
            frozen(staged.within[0, rows]),
            kept_norms[:, 0],
            frozen(rotation_angle(kept_norms[:, 1])),
            frozen(refined[rows]),
            frozen(iterations[rows]),
        )

    def _block(self, T: FloatArray, ref: FloatArray | None, *, verify: bool = True) -> Block:
        """All branches of ``(N, 4, 4)`` targets (``ref``: None, ``(n,)`` or ``(N, n)``)."""
        n_targets, b = T.shape[0], len(self._labels)
        if n_targets <= SCALAR_TARGETS:
            values, ok, singular = self._leaves_scalar(T, ref)
        else:
            values, ok, singular = self._leaves_vectorised(T, ref)
        staged = self._stages(T, self._angles(values), values, ok, singular, verify=verify)
        ok = ok if staged.ok is None else staged.ok
        if staged.norms is None:
            pos = ori = np.full((n_targets, b), np.nan)
        else:
            pos, ori = staged.norms[..., 0], self._angle(staged.norms[..., 1], staged.sharp)
        refined = np.zeros((n_targets, b), bool) if staged.refined is None else staged.refined & ok
        iterations = np.zeros((n_targets, b), np.int64) if staged.iterations is None else staged.iterations
        return Block(staged.q, ok, staged.singular & ok, staged.within & ok, pos, ori, refined, iterations)

    def _errors_at(self, q: FloatArray, T: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Position [m] and orientation [rad] errors of ``(M, n)`` configurations at ``(M, 4, 4)`` targets."""
        norms = self._norms(interleave(q)[:, None], q[:, None], T)[:, 0]
        return norms[:, 0], rotation_angle(norms[:, 1])
