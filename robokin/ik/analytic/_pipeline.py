"""The closed-form pipeline: branch trees, then one ordered list of stages for one target or many.

A closed-form solver is a *branch tree*: each ± choice of a quadratic-like step (shoulder,
elbow, wrist) is one level, so a 6R arm has 2³ = 8 leaves. The bundled families' trees are
compiled kernels (:mod:`robokin._kernels._closed_form`; the family prepares their constants and
sets :attr:`Pipeline._compiled`); a family written with numpy overrides :meth:`Pipeline._tree`
instead. Both entry points — :meth:`Pipeline._one` (one target, only the k leaves with a root)
and :meth:`Pipeline._block` (N targets, every slot) — run one kernel call (a target is the batch
of one) and then the same stages, in this order, on ``(N, B, n)`` arrays
(:meth:`Pipeline._stages`):

1. **angles**: θ = atan2(sin, cos) of each revolute joint, in (−π, π];
2. **refine** (approximate geometry only): every leaf of every target by vectorised Newton
   steps on the true chain (:meth:`._repair.Repair.refine`), with the singular flags replaced
   by the true chain's rank test;
3. **wrap** revolute joints into their limits (:mod:`._limits`; ``principal`` when the values
   are still atan2's);
4. **slide** singular leaves outside the limits along their free pair;
5. **check** every leaf's pose on the true chain;
6. **polish** (exact geometry) leaves that miss by more than 1e-4 of the tolerances;
7. **filter** the leaves that miss the target (``position_tolerance`` / ``orientation_tolerance``;
   the position alone for a position task) and, where leaves were changed by steps 2 or 6,
   **dedupe** those that converged onto one solution.

A compiled tree runs stages 1, 3 and 5 in its kernel call (the same wrap and check kernels the
stages use). When every leaf of an exact match is then within 1e-4 of the tolerances and none is
singular outside the limits (the usual case), steps 2, 4, 6 and 7 have nothing to do and the
kernel's answers are returned as they are; otherwise the stages run on them.
"""

from __future__ import annotations

import functools
import itertools
import math
from abc import abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any, ClassVar, NamedTuple, TypeVar, cast

import numpy as np

from ..._chain import Chain
from ..._kernels import _closed_form_codes as codes
from ..._kinematics import PoEModel
from ..._threads import run_spans
from ..._validate import SE3_TOLERANCE, transform_single
from ...typing import FloatArray
from .._base import AnalyticSolver
from ._frames import Target
from ._geometry import AxisMatcher, IdealAxes
from ._limits import JointLimits
from ._options import AnalyticSettings
from ._repair import Repair
from ._subproblems import Ops, Vectorised
from ._tuning import INV_SQRT2, SHARP
from ._verify import frobenius_bound, rotation_angle

__all__ = ["Emit", "Fast", "Leaf", "Pipeline"]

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


@functools.cache
def _kernels() -> ModuleType:
    """The compiled trees and checks (numba is loaded on the first solve, not by ``import robokin``)."""
    from ..._kernels import _closed_form

    return _closed_form


def _solve_one() -> Callable[..., tuple[int, int, bool, int, float]]:
    """The compiled single-pose kernel, looked up once (it is called in loops)."""
    global _SOLVE_ONE
    if _SOLVE_ONE is None:
        _SOLVE_ONE = _kernels().solve_one
    return _SOLVE_ONE


_SOLVE_ONE: Callable[..., tuple[int, int, bool, int, float]] | None = None


class Fast(NamedTuple):
    """What :meth:`Pipeline._one_fast` returns: the kernel's answers for one target.

    Attributes:
        kept: k, the number of solutions.
        mask: The bit mask of their slots (:meth:`Pipeline._labels_of` gives their labels).
        q: ``(B + 1, n)``: rows 0 … k − 1 the solutions, row B the one nearest the seed.
        errors: ``(4, B)``: position errors [m], ‖R − R_target‖_F, the orientation errors
            [rad] when the kernel's small-angle form applies (always on approximate geometry,
            where the kernel writes the exact angle), and the refinement's steps (0: none).
        flags: ``(3, B)``: singular, within the limits, refined on the true chain.
        best: Index of the solution nearest the seed (0 without a seed).
        distance: Its squared distance to the seed (see ``pick_nearest``).
    """

    kept: int
    mask: int
    q: FloatArray
    errors: FloatArray
    flags: np.ndarray
    best: int
    distance: float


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


class _Leaves(NamedTuple):
    """The leaves of N targets, ``(N, B, ...)`` arrays (B leaves, or the k kept ones of a compact call).

    ``wrapped``, ``within`` and ``norms`` are None for a tree written with numpy (the stages
    compute them); ``clean`` says that they are final: exact geometry, every leaf with a root
    within the sharp bounds, none singular outside the limits (stages 2–7 have nothing to do).
    """

    ok: np.ndarray
    singular: np.ndarray
    q: FloatArray
    wrapped: FloatArray | None
    within: np.ndarray | None
    norms: FloatArray | None
    slots: np.ndarray | None
    kept: int
    clean: bool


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
    #: The solver reads a target and a seed during a call and keeps neither (nor changes them), so
    #: that ``robokin.ik._dispatch`` may pass the caller's arrays without copying them. A
    #: subclass that keeps or modifies them must set this False.
    reads_inputs_only: ClassVar[bool] = True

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
        self._default_ref_q = np.ascontiguousarray(self._limits.reference, dtype=np.float64).reshape(
            1, self._n
        )
        self._default_ref_row = self._default_ref_q[0]
        self._no_seed = np.zeros(0)
        # On idealised axes, accept roots out of reach by up to ~100× the relative deviation (as
        # clamped seeds): the true chain may reach a target the idealised one just misses, and
        # near a singularity of the arm the deviation reaches the wrist amplified.
        relative = 100.0 * ideal.deviation * max(1.0, 1.0 / ideal.scale) if ideal.approximate else 0.0
        reach = max(1.0, relative / settings.singularity_tolerance)
        self._reach = reach
        self._vectorised = Vectorised(self.depth, reach)
        model = PoEModel.build(np.asarray(chain.screws_space, float), np.asarray(chain.home, float))
        # The true chain for the compiled check: G₁, Kₖ, revolute flags, pitches.
        self._fk = (model.first_frame, model.steps, model.revolute, model.pitch)
        # Acceptance of a solution: bounds on ‖p − p_target‖ [m] and ‖R − R_target‖_F.
        rotation_bound = math.inf if self.position_only else frobenius_bound(settings.orientation_tolerance)
        self._bounds = frozen(np.array([settings.position_tolerance, rotation_bound]))
        self._sharp = frozen(self._bounds * SHARP)
        self._small_angles = not self.position_only and settings.orientation_tolerance <= 1e-5
        self._repair = Repair(
            chain,
            model,
            self._limits,
            settings,
            position_rows=self.position_rows or self.position_only,
            position_task=self.position_only,
            scale=ideal.scale,
        )
        #: The single-pose kernel writes the reported orientation errors (:class:`Fast`).
        self._kernel_angles = self._small_angles or self.approximate
        self._compiled = None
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

    @property
    def _compiled(self) -> tuple[int, FloatArray] | None:
        """``(family code, constants)`` of a family whose tree is a compiled kernel, or None.

        The codes and constant layouts are those of :mod:`robokin._kernels._closed_form`; None:
        the tree is :meth:`_tree`. Setting it packs the constants with the true chain, its limits
        and the tolerances into the one array the kernels read (:attr:`_pack`), and prepares the
        single-pose path.
        """
        return self.__dict__["_compiled_tree"]

    @_compiled.setter
    def _compiled(self, value: tuple[int, FloatArray] | None) -> None:
        self.__dict__["_compiled_tree"] = value
        self._labels_by_mask: dict[int, tuple[tuple[str, ...], ...]] = {}
        family, constants = (-1, np.zeros(0)) if value is None else value
        first, steps, revolute, pitch = self._fk
        n, b = self._n, len(self.branches)
        parts = [
            np.asarray(constants, dtype=np.float64).ravel(),
            np.asarray(first, dtype=np.float64).ravel(),
            np.asarray(steps, dtype=np.float64).ravel(),
            np.asarray(revolute, dtype=np.float64).ravel(),
            np.asarray(pitch, dtype=np.float64).ravel(),
            self._limits.table.ravel(),
        ]
        if self.approximate:  # the single-pose kernel refines the leaves with these parameters
            parts.append(np.asarray(self._repair.params, dtype=np.float64))
        offsets = np.cumsum([0] + [part.size for part in parts])
        header = np.zeros(codes.HEADER)
        header[codes.P_FAMILY] = family
        header[codes.P_N] = n
        header[codes.P_LEAVES] = b
        header[codes.P_REACH] = self._reach
        for slot, offset in zip(
            (codes.P_FIRST, codes.P_STEPS, codes.P_REVOLUTE, codes.P_PITCH, codes.P_LIMITS),
            offsets[1:6],
            strict=True,
        ):
            header[slot] = offset
        header[codes.P_MODE] = self._limits.mode
        header[codes.P_SHARP : codes.P_SHARP + 2] = self._sharp
        header[codes.P_ANGLE] = INV_SQRT2 if self._small_angles else 0.0
        header[codes.P_REFINE] = offsets[6] if self.approximate else 0.0
        header[codes.P_BOUNDS : codes.P_BOUNDS + 2] = self._bounds
        header[codes.P_POSE] = SE3_TOLERANCE
        #: The packed solver the kernels read (:func:`robokin._kernels._closed_form.solve`).
        self._pack = np.concatenate([*parts, header])
        #: The single-pose path of :meth:`_one_fast` applies: a compiled tree.
        self._fast = value is not None

    def _labels_of(self, mask: int) -> tuple[tuple[str, ...], ...]:
        """The branch labels of the slots in the bit mask ``mask``, in slot order (memoised)."""
        labels = self._labels_by_mask.get(mask)
        if labels is None:
            labels = tuple(label for k, label in enumerate(self._labels) if mask >> k & 1)
            self._labels_by_mask[mask] = labels
        return labels

    @classmethod
    @abstractmethod
    def _match(cls: type[_S], chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> _S:
        """Check the geometry with ``matcher`` and build the solver (or raise NotApplicable)."""

    def _tree(self, ops: Ops, target: Target, ref: Sequence[tuple[Any, Any]], emit: Emit) -> None:
        """The closed form written with numpy, for a family without a compiled tree.

        A family either sets :attr:`_compiled` in its constructor (its tree is a kernel of
        :mod:`robokin._kernels._closed_form`) or overrides this method.

        Args:
            ops: The array backend.
            target: The target poses in component form, arrays ``(N,)``.
            ref: Per joint, the (cos, sin) of the reference value a free joint takes.
            emit: Receives the leaves in branch order (level 0 slowest), called once with arrays
                that broadcast to ``(2,) * depth + (N,)``.

        Raises:
            TypeError: The family has neither a compiled tree nor this method.
        """
        raise TypeError(f"{type(self).__name__} sets no compiled tree and does not override _tree")

    # ------------------------------------------------------------------ branch trees

    def _refs(self, ref: FloatArray | None) -> Sequence[tuple[Any, Any]]:
        if ref is None:
            return self._default_ref
        if ref.ndim == 1:
            return tuple((math.cos(x), math.sin(x)) for x in ref.tolist())
        return tuple((np.cos(ref[:, j]), np.sin(ref[:, j])) for j in range(self._n))

    def _leaves(self, T: FloatArray, ref: FloatArray | None, *, compact: bool = False) -> _Leaves:
        """Every leaf of ``(N, 4, 4)`` targets and stage 1 (the angles); see :class:`_Leaves`.

        A compiled tree also wraps the leaves into the limits and checks them in the same kernel
        call; ``compact`` (one target) moves the leaves with a root to the front.
        """
        if self._compiled is None:
            values, ok, singular = self._leaves_vectorised(T, ref)
            q = self._angles(values)
            if compact:
                rows = ok[0]
                slots = np.flatnonzero(rows)
                return _Leaves(
                    ok[:, rows], singular[:, rows], q[:, rows], None, None, None, slots, slots.size, False
                )
            return _Leaves(ok, singular, q, None, None, None, None, int(np.count_nonzero(ok)), False)
        n_targets, b, n = T.shape[0], len(self._labels), self._n
        joints = np.empty((2, n_targets, b, n))
        flags = np.empty((3, n_targets, b), dtype=bool)
        norms = np.empty((n_targets, b, 2))
        slots = np.empty(b, dtype=np.int64)
        refs = (
            self._default_ref_q if ref is None else np.ascontiguousarray(ref, dtype=np.float64).reshape(-1, n)
        )
        solve, pack = _kernels().solve, self._pack
        # Spans of the batch on several threads (the kernel releases the GIL); one span, in this
        # thread, for a small batch or one target.
        spans = run_spans(
            lambda start, stop: solve(pack, T, refs, compact, joints, flags, norms, slots, start, stop),
            n_targets,
        )
        count = sum(span[0] for span in spans)
        clean = all(span[1] for span in spans)
        if compact:
            return _Leaves(
                flags[0, :, :count],
                flags[1, :, :count],
                joints[0, :, :count],
                joints[1, :, :count],
                flags[2, :, :count],
                norms[:, :count],
                slots[:count],
                count,
                clean and not self.approximate,
            )
        return _Leaves(
            flags[0],
            flags[1],
            joints[0],
            joints[1],
            flags[2],
            norms,
            None,
            count,
            clean and not self.approximate,
        )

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
        ok: np.ndarray | None,
        singular: np.ndarray,
        norms: FloatArray | None = None,
        *,
        verify: bool = True,
    ) -> _Staged:
        """Stages 2–7 on ``(N, B, n)`` leaves of ``(N, 4, 4)`` targets (see the module docstring).

        Args:
            T: The targets.
            q: Stage 1's joint values (not modified).
            ok: Which leaves have a root (None: all of them).
            singular: Their singular flags (not modified).
            norms: ``(N, B, 2)`` the check of ``q`` already made by the compiled tree (None:
                stage 5 evaluates it).
            verify: Run stages 5–7 (False: skip the check; the norms are None).
        """
        refined = iterations = None
        if self.approximate:
            norms = None
            shape = q.shape[:-1]
            ok = np.ones(shape, dtype=bool) if ok is None else ok.copy()
            q, singular = q.copy(), singular.copy()
            refined, iterations = np.zeros(shape, dtype=bool), np.zeros(shape, dtype=np.int64)
            self._refine(T, q, ok, singular, refined, iterations)
        q, within = self._limits.wrap(q, principal=not self.approximate)
        stuck = singular & ~within
        if ok is not None:
            stuck &= ok
        if stuck.any():
            q, within = q.copy(), within.copy()
            if self._repair.slide(T, q, stuck, within, self._bounds):
                norms = None
        if not verify:
            if self.approximate and ok is not None:  # refined leaves may meet: list each solution once
                self._repair.dedupe(q, ok)
            return _Staged(q, ok, singular, within, None, refined, iterations, False)
        if norms is None:
            norms = self._norms(q, T)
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
                norms[rows] = self._norms(q[rows][:, None], T[rows[0]])[:, 0]
                polished = np.flatnonzero(loose.any(axis=1)).tolist()
        keep = (norms <= self._bounds).all(axis=-1)
        ok = keep if ok is None else ok & keep
        if self.approximate:  # refined leaves may meet: list each solution once
            self._repair.dedupe(q, ok)
        elif polished:
            self._repair.dedupe(q, ok, polished)
        return _Staged(q, ok, singular, within, norms, refined, iterations, False)

    def _norms(self, q: FloatArray, T: FloatArray) -> FloatArray:
        """``(N, B, 2)`` ‖p − p_target‖ [m] and ‖R − R_target‖_F of ``(N, B, n)`` solutions.

        The forward kinematics is that of the true chain, never of the idealised axes.
        """
        n_targets, b, n = q.shape
        out = np.empty((n_targets * b, 2))
        goal = T if b == 1 else np.repeat(T, b, axis=0)
        _kernels().check(self._pack, np.ascontiguousarray(goal), np.ascontiguousarray(q.reshape(-1, n)), out)
        return out.reshape(n_targets, b, 2)

    def _angle(self, frobenius: FloatArray, sharp: bool) -> FloatArray:
        """Orientation errors [rad] from ‖R − R_target‖_F (all within 1e-4 of the tolerance: ``sharp``)."""
        if sharp and self._small_angles:  # θ = 2 asin(‖ΔR‖_F/(2√2)) = ‖ΔR‖_F/√2 to a relative θ²/24 ≤ 5e-12
            out: FloatArray = frobenius * INV_SQRT2
            return out
        return rotation_angle(frobenius, clamp=not sharp or self.position_only)

    # ------------------------------------------------------------------ the two entry points

    def _one_fast(self, T: FloatArray, ref: FloatArray, seed: FloatArray) -> Fast | None:
        """Every solution of one ``(4, 4)`` target in one kernel call, or None when it needs the stages.

        For a compiled tree (:attr:`_fast`): the kernel
        (:func:`robokin._kernels._closed_form.solve_one`) runs the tree, wraps and checks the
        leaves and, with a ``seed`` ``(n,)`` (``(0,)``: none), picks the solution nearest it; on
        approximate geometry it first runs stages 2–7 on them (refine, wrap, check, list once),
        as :meth:`_stages` does. None where the stages have more to do: on exact geometry a leaf
        not within the sharp bounds or singular outside the limits (near a singularity), on
        approximate geometry a singular leaf outside the limits; :meth:`_one` then runs them.

        The kernel also checks that ``T`` is a finite rigid transform (callers may pass the
        user's array unchecked, see ``ClosedFormSolver.validates_targets``).

        Raises:
            NonFiniteError, NotSE3Error: ``T`` is not a finite rigid transform.
        """
        count, mask, clean, best, distance, q, errors, flags = self._kernel_one(T, ref, seed)
        if not clean:
            return None
        return Fast(count, mask, q, errors, flags, best, distance)

    def _kernel_one(
        self, T: FloatArray, ref: FloatArray, seed: FloatArray
    ) -> tuple[int, int, bool, int, float, FloatArray, FloatArray, np.ndarray]:
        """The single-pose kernel's raw answers (the fields of :class:`Fast` and its ``clean`` flag).

        Returns ``(k, mask, clean, best, distance, q, errors, flags)`` as :class:`Fast` describes
        them (a plain tuple: :meth:`ClosedFormSolver._fast_all` skips building the named one).

        Raises:
            NonFiniteError, NotSE3Error: ``T`` is not a finite rigid transform.
        """
        b = len(self._labels)
        q = np.empty((b + 1, self._n))
        errors = np.empty((4, b))
        flags = np.empty((3, b), dtype=bool)
        count, mask, clean, best, distance = _solve_one()(self._pack, T, ref, seed, q, errors, flags)
        if count < 0:  # not a rigid transform: the checked reader says what is wrong
            transform_single(T, "T_base_target")
        return count, mask, clean, best, distance, q, errors, flags

    def _angle_of(self, frobenius: FloatArray) -> FloatArray:
        """Orientation errors [rad] of solutions within the sharp bounds, from ‖R − R_target‖_F.

        The kernel writes the small-angle form when it applies (:attr:`_pack`'s angle factor);
        this is the general one.
        """
        return rotation_angle(frobenius, clamp=self.position_only)

    def _one(self, T: FloatArray, ref: FloatArray | None) -> Found:
        """Every solution of one ``(4, 4)`` target (``ref``: None or ``(n,)``).

        The tree runs as a batch of one and only the k leaves with a root go through the stages,
        as one ``(1, k, n)`` block. The arrays are not made read-only here (:meth:`solve` only reads
        them; ``solve_all`` freezes those it returns).
        """
        target = T.reshape(1, 4, 4)
        leaves = self._leaves(target, ref, compact=True)
        count = leaves.kept
        if not count:
            return self._nothing
        if count == len(self._labels):
            slots = self._all_slots
        else:
            slots = tuple(cast(np.ndarray, leaves.slots).tolist())
        if leaves.clean:  # nothing to repair: the kernel's answers are final
            norms = cast(FloatArray, leaves.norms)[0]
            return Found(
                slots,
                cast(FloatArray, leaves.wrapped)[0],
                leaves.singular[0],
                cast(np.ndarray, leaves.within)[0],
                norms[:, 0],
                self._angle(norms[:, 1], True),
                self._no_flags[count],
                self._no_iterations[count],
            )
        staged = self._stages(target, leaves.q, None, leaves.singular, leaves.norms)
        q, norms = staged.q[0], cast(FloatArray, staged.norms)  # not None: verified
        if staged.ok is None:  # every leaf kept
            norms = norms[0]
            return Found(
                slots,
                q,
                staged.singular[0],
                staged.within[0],
                norms[:, 0],
                self._angle(norms[:, 1], staged.sharp),
                self._no_flags[count] if staged.refined is None else staged.refined[0],
                self._no_iterations[count] if staged.iterations is None else staged.iterations[0],
            )
        rows = np.flatnonzero(staged.ok[0])
        kept_norms = norms[0, rows]
        refined = np.zeros(count, bool) if staged.refined is None else staged.refined[0]
        iterations = np.zeros(count, np.int64) if staged.iterations is None else staged.iterations[0]
        return Found(
            tuple(slots[i] for i in rows.tolist()),
            q[rows],
            staged.singular[0, rows],
            staged.within[0, rows],
            kept_norms[:, 0],
            rotation_angle(kept_norms[:, 1]),
            refined[rows],
            iterations[rows],
        )

    def _block(self, T: FloatArray, ref: FloatArray | None, *, verify: bool = True) -> Block:
        """All branches of ``(N, 4, 4)`` targets (``ref``: None, ``(n,)`` or ``(N, n)``)."""
        n_targets, b = T.shape[0], len(self._labels)
        leaves = self._leaves(np.ascontiguousarray(T), ref)
        ok = leaves.ok
        if leaves.clean and verify:  # nothing to repair: the kernel's answers are final
            norms = cast(FloatArray, leaves.norms)
            none = np.zeros((n_targets, b), bool)
            return Block(
                cast(FloatArray, leaves.wrapped),
                ok,
                leaves.singular & ok,
                cast(np.ndarray, leaves.within) & ok,
                norms[..., 0],
                self._angle(norms[..., 1], True),
                none,
                np.zeros((n_targets, b), np.int64),
            )
        staged = self._stages(T, leaves.q, ok, leaves.singular, leaves.norms, verify=verify)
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
        norms = self._norms(q[:, None], T)[:, 0]
        return norms[:, 0], rotation_angle(norms[:, 1])
