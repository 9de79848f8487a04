"""Choosing and running a solver for :meth:`Chain.ik`, :meth:`Chain.ik_batch` and :meth:`Chain.ik_all`."""

from __future__ import annotations

import functools
import math
import threading
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from .._chain import Chain
from .._validate import as_float_array, require_finite, transform_batch, transform_single
from ..errors import InputError, OptionError, ShapeError, SolverError, SolverWarning
from ..typing import ArrayLike, FloatArray
from ._base import (
    IKBatchResult,
    IKResult,
    IKSolutions,
    IKSolver,
    NotApplicable,
    check_option_names,
    get_solver,
    registry_version,
    solver_names,
)

__all__ = [
    "APPROXIMATE_IK",
    "DEFAULT_NUMERICAL_SOLVER",
    "SolverMatch",
    "analytic_matches",
    "complete_solver",
    "resolve_solver",
    "solver_report",
]

#: The numerical solver ``solver="auto"`` uses when no analytic solver matches the chain.
DEFAULT_NUMERICAL_SOLVER = "robust"
#: Why ``solver="auto"`` takes the numerical default for one solution on approximate geometry:
#: the measurement behind that choice (rounded ABB, Kinova, KUKA, PUMA 560 and UR5 files of
#: ``tests/fixtures/industrial``, in-limit targets, same run).
APPROXIMATE_IK = (
    "for one solution 'robust' is faster there than the closed form, which refines every leaf on "
    "the true chain (ik: 25 against 43-57 us from a near seed, 31-48 against 43-54 us from a random "
    "one; ik_batch: 6-7 against 24-110 us per pose from near seeds)"
)


@dataclass(frozen=True)
class SolverMatch:
    """Whether one analytic solver applies to a chain.

    Attributes:
        name: Registry name of the solver.
        matched: True if it applies.
        reason: Why it does not apply (or a note on how it matched, e.g. approximately).
    """

    name: str
    matched: bool
    reason: str


def analytic_matches(chain: Chain) -> tuple[tuple[SolverMatch, ...], IKSolver | None]:
    """Try every registered analytic solver on ``chain`` (memoised per registry version).

    Returns:
        The report for every analytic solver, and the first one that matched (or None).
    """

    def compute() -> tuple[tuple[SolverMatch, ...], IKSolver | None]:
        report = []
        chosen: IKSolver | None = None
        for name in solver_names(analytic=True):
            cls = get_solver(name)
            if not (cls.auto or cls.auto_exact):
                scope = " for ik (for ik_all: see solver_report)" if cls.auto_all else ""
                reason = f"not tried by solver='auto'{scope} (opt in with solver={name!r})"
                report.append(SolverMatch(name, False, reason))
                continue
            try:
                solver = cls.for_chain(chain)
            except NotApplicable as exc:
                report.append(SolverMatch(name, False, exc.reason))
                continue
            if not cls.auto and getattr(solver, "approximate", False):
                reason = (
                    f"{getattr(solver, 'match_note', 'approximate geometry')}; solver='auto' keeps "
                    f"{DEFAULT_NUMERICAL_SOLVER!r} for ik: {APPROXIMATE_IK}"
                )
                report.append(SolverMatch(name, False, reason))
                continue
            note = getattr(solver, "match_note", "matched")
            if getattr(solver, "approximate", False):
                note = (
                    f"{note}; solver='auto' uses it for every solution (ik_all) and keeps "
                    f"{DEFAULT_NUMERICAL_SOLVER!r} for ik and ik_batch: {APPROXIMATE_IK}"
                )
            report.append(SolverMatch(name, True, note))
            if chosen is None:
                chosen = solver
        return tuple(report), chosen

    result: tuple[tuple[SolverMatch, ...], IKSolver | None] = chain._cached(
        ("analytic", registry_version()), compute
    )
    return result


def complete_solver(chain: Chain) -> IKSolver | None:
    """The analytic solver ``solver="auto"`` uses for every solution of a target (``Chain.ik_all``).

    The solver :func:`analytic_matches` chose, else the first registered ``auto_all`` solver
    that matches (a complete closed form slower than the numerical default for one solution);
    memoised per registry version, and tried only when every solution is asked for.
    """
    _, chosen = analytic_matches(chain)
    if chosen is not None:
        return chosen

    def compute() -> IKSolver | None:
        for name in solver_names(analytic=True):
            cls = get_solver(name)
            if cls.auto or not cls.auto_all:
                continue
            try:
                return _complete_candidate(cls, chain)
            except NotApplicable:
                continue
        return None

    result: IKSolver | None = chain._cached(("complete", registry_version()), compute)
    return result


def _complete_candidate(cls: type[IKSolver], chain: Chain) -> IKSolver:
    """``cls`` prepared for ``chain`` and, where it asks for it, shown complete on random poses.

    Raises:
        NotApplicable: It does not apply, or missed more than one of ``cls.auto_all_check``
            random poses (the reason says so and how to opt in regardless).
    """
    solver = cls.for_chain(chain)
    if cls.auto_all_check:
        from .analytic._families import self_test

        try:
            self_test(solver, samples=cls.auto_all_check)  # type: ignore[arg-type]
        except NotApplicable as exc:
            raise NotApplicable(
                cls.name, f"not used by solver='auto' ({exc.reason}; opt in with solver={cls.name!r})"
            ) from None
    return solver


def solver_report(chain: Chain) -> tuple[SolverMatch, ...]:
    """:func:`analytic_matches`' report, with the ``auto_all`` solvers tried on the chain too."""
    report, chosen = analytic_matches(chain)
    complete = complete_solver(chain)
    entries = []
    for entry in report:
        cls = get_solver(entry.name)
        if cls.auto or not cls.auto_all or (chosen is not None and chosen.name == entry.name):
            entries.append(entry)
            continue
        try:
            solver = (
                complete
                if complete is not None and complete.name == entry.name
                else _complete_candidate(cls, chain)
            )
        except NotApplicable as exc:
            entries.append(SolverMatch(entry.name, False, exc.reason))
            continue
        note = getattr(solver, "match_note", "matched")
        if chosen is not None:
            use = f"solver='auto' takes {chosen.name!r} first"
        elif solver is complete:
            use = (
                "solver='auto' uses it for every solution (ik_all, ik_all on a stack, reachability "
                f"maps); ik takes {DEFAULT_NUMERICAL_SOLVER!r}, faster for one solution"
            )
        else:
            use = f"solver='auto' uses {complete.name if complete else DEFAULT_NUMERICAL_SOLVER!r} for ik_all"
        entries.append(SolverMatch(entry.name, True, f"{note}; {use}"))
    return tuple(entries)


def accepted_options(cls: type[IKSolver]) -> frozenset[str] | None:
    """The options a solver class accepts (None when it does not say)."""
    accepted = cls.accepted_options()
    if accepted is None and cls.analytic:
        from .analytic import ClosedFormSolver
        from .analytic._options import OPTION_DEFAULTS

        if issubclass(cls, ClosedFormSolver):
            accepted = frozenset(OPTION_DEFAULTS)
    return accepted


def resolve_solver(
    chain: Chain, solver: str | IKSolver, options: dict[str, Any], *, every: bool = False
) -> IKSolver:
    """The prepared solver for ``solver`` ("auto", a registry name, or a prepared instance).

    With ``every`` (every solution of a target is asked for), ``"auto"`` also considers the
    ``auto_all`` solvers (:func:`complete_solver`).

    Prepared solvers are memoised on the chain, keyed by the solver, the options' values and the
    registry version, so that repeated calls with the same options reuse one preparation and a
    newly registered solver takes effect.

    Raises:
        UnknownOptionError: An option that the solver (under ``"auto"``: neither the analytic
            solver nor the numerical fallback) accepts.
        SolverError: Options given together with a prepared instance, or an instance prepared
            for another chain.
    """
    if type(solver) is str and not options:  # the common call: no isinstance test of the ABC
        version = registry_version()
        if solver == "auto":
            auto_key = ("auto", every, version)
            found: IKSolver | None = chain._cache.get(auto_key)  # prepared already: no closure made
            if found is not None:
                return found
            return chain._cached(auto_key, lambda: _auto(chain, {}, every))
        cls = get_solver(solver)
        return chain._cached(("solver", solver, version), lambda: cls.for_chain(chain))
    if isinstance(solver, IKSolver):
        if solver.chain is not chain:
            raise SolverError("the solver instance was prepared for a different chain")
        if options:
            raise SolverError("options cannot be given together with a prepared solver instance")
        return solver
    if not isinstance(solver, str):
        raise OptionError("solver", solver, ("auto", *solver_names()))
    version = registry_version()
    if not options:
        if solver == "auto":
            return chain._cached(("auto", every, version), lambda: _auto(chain, {}, every))
        cls = get_solver(solver)
        return chain._cached(("solver", solver, version), lambda: cls.for_chain(chain))
    key = _options_key(options)
    if solver == "auto":
        factory = functools.partial(_auto, chain, options, every)
    else:
        cls = get_solver(solver)
        accepted = accepted_options(cls)
        if accepted is not None:
            check_option_names(solver, options, accepted)
        factory = functools.partial(cls.for_chain, chain, **options)
    if key is None:
        return factory()
    return _prepared(chain, (solver, every and solver == "auto", key, version), factory)


def _auto(chain: Chain, options: dict[str, Any], every: bool = False) -> IKSolver:
    """The solver ``"auto"`` uses for ``options`` (and for every solution of a target: ``every``).

    The matching analytic solver (:func:`analytic_matches`, or :func:`complete_solver` with
    ``every``) when it can honour the options (given those it accepts), else the numerical
    default (given the options it accepts).

    On approximate geometry (a closed form matched within tolerance) one solution per target
    (``ik``, ``ik_batch``, paths) is the numerical default's, unless an option only the closed
    form has is given: it beats the closed form there, whose every leaf is refined on the true
    chain (:data:`APPROXIMATE_IK`); every solution (``every``) stays the closed form's.

    Options that only the numerical solver has (iteration caps, restarts, seeds) do not stop the
    analytic solver from being used; options that change the problem it solves do (``mask``,
    ``secondary``, ``q_rest``, ``enforce_limits=False``, a ``task`` its closed form has not), and
    then a :class:`~robokin.SolverWarning` says that the much slower numerical path is taken.
    """
    chosen = complete_solver(chain) if every else analytic_matches(chain)[1]
    numerical = get_solver(DEFAULT_NUMERICAL_SOLVER)
    numerical_names = accepted_options(numerical) or frozenset()
    analytic_names = frozenset() if chosen is None else accepted_options(type(chosen)) or frozenset()
    check_option_names("auto", options, numerical_names | analytic_names)
    if (
        not every
        and chosen is not None
        and getattr(chosen, "approximate", False)
        and not any(name in analytic_names and name not in numerical_names for name in options)
    ):
        # Approximate geometry: for one solution per target the numerical default is faster than
        # the closed form with its refinement of every leaf (see APPROXIMATE_IK).
        chosen = None
    if chosen is not None:
        reasons = _numerical_only(type(chosen), options)
        if not reasons:
            if not options:
                return chosen
            picked = {k: v for k, v in options.items() if k in analytic_names}
            try:
                return type(chosen).for_chain(chain, **picked) if picked else chosen
            except NotApplicable as exc:
                reasons = [exc.reason]
        warnings.warn(
            f"solver='auto' falls back from the closed-form solver {chosen.name!r} to the much slower "
            f"numerical solver {DEFAULT_NUMERICAL_SOLVER!r}: {'; '.join(reasons)}",
            SolverWarning,
            stacklevel=5,
        )
    return numerical.for_chain(chain, **{k: v for k, v in options.items() if k in numerical_names})


def _numerical_only(cls: type[IKSolver], options: dict[str, Any]) -> list[str]:
    """Why the analytic solver ``cls`` cannot honour ``options`` (empty when it can)."""
    reasons = []
    task = options.get("task", "pose")
    tasks: tuple[str, ...] = getattr(cls, "tasks", ("pose",))
    if task != "pose" and task not in tasks:
        reasons.append(f"its closed form has no task={task!r}")
    for name in ("mask", "secondary", "q_rest"):
        if options.get(name) is not None:
            reasons.append(f"{name} is an option of the numerical solver only")
    if options.get("enforce_limits", True) is False:
        reasons.append("enforce_limits=False is an option of the numerical solver only")
    return reasons


# At most this many option-keyed prepared solvers are kept per chain (the oldest is dropped).
_MAX_PREPARED = 32
_PREPARED_LOCK = threading.Lock()


def _prepared(chain: Chain, key: tuple[Any, ...], factory: Callable[[], IKSolver]) -> IKSolver:
    """The prepared solver memoised on ``chain`` under ``key`` (made by ``factory`` once)."""
    store: dict[tuple[Any, ...], IKSolver] = chain._cached("prepared solvers", dict)
    found = store.get(key)
    if found is not None:
        return found
    made = factory()
    with _PREPARED_LOCK:
        found = store.setdefault(key, made)
        while len(store) > _MAX_PREPARED:
            del store[next(iter(store))]
    return found


def _options_key(options: dict[str, Any]) -> tuple[Any, ...] | None:
    """A hashable key of the options' names and values, or None when a value cannot be keyed."""
    items = []
    for name in sorted(options):
        value = _frozen(options[name])
        if value is None and options[name] is not None:
            return None
        items.append((name, value))
    return tuple(items)


def _frozen(value: Any) -> Any:
    """``value`` as a hashable, type-tagged key (arrays and sequences by content), or None."""
    if value is None or isinstance(value, (bool, int, float, str, np.bool_, np.integer, np.floating)):
        return (type(value).__name__, value)
    if isinstance(value, (list, tuple, np.ndarray)):
        try:
            array = np.asarray(value)
        except (TypeError, ValueError):
            return None
        if array.dtype.kind not in "biuf":
            return None
        return (array.dtype.str, array.shape, array.tobytes())
    return None


def _q0(
    chain: Chain, q0: ArrayLike | None, batch: tuple[int, ...], *, copy: bool = True
) -> FloatArray | None:
    """The validated seed, ``(n,)`` or ``(*batch, n)`` (None: none); ``copy=False`` may return q0."""
    if q0 is None:
        return None
    arr = as_float_array(q0, "q0")
    n = chain.dof
    if not batch and arr.shape == (n,):
        if not math.isfinite(sum(arr.tolist())):  # a sum of finite values may overflow: then look closer
            require_finite(arr, "q0")
        return arr.copy() if copy else arr
    if arr.shape == (n,):
        arr = np.broadcast_to(arr, (*batch, n))
    elif arr.shape != (*batch, n):
        shapes = f"({n},)" if not batch else f"({n},) or {(*batch, n)}"
        raise ShapeError("q0", arr.shape, f"{shapes} initial joint values")
    require_finite(arr, "q0")
    return np.array(arr, dtype=np.float64)


def _position_task(options: dict[str, Any]) -> dict[str, Any]:
    """``options`` for a 3-vector target: ``task="position"`` (an explicit other task is an error)."""
    task = options.get("task", "position")
    if task != "position":
        raise InputError(f"a position target (3-vector) asks for task='position'; got task={task!r}")
    if options.get("mask") is not None:
        raise InputError("a position target (3-vector) cannot be combined with a mask; give a (4, 4) target")
    return {**options, "task": "position"}


def _position_poses(points: FloatArray) -> FloatArray:
    """``(..., 4, 4)`` poses with identity rotation at ``(..., 3)`` positions."""
    out = np.broadcast_to(np.eye(4), (*points.shape[:-1], 4, 4)).copy()
    out[..., :3, 3] = points
    return out


def _single_target(value: ArrayLike, options: dict[str, Any]) -> tuple[FloatArray, dict[str, Any]]:
    """One target: a ``(4, 4)`` pose, or a ``(3,)`` position (then ``task="position"``).

    The pose may be the caller's own array (see :func:`_own`).
    """
    if not (isinstance(value, np.ndarray) and value.shape == (4, 4)):
        array = as_float_array(value, "T_base_target")
        if array.shape == (3,):
            require_finite(array, "T_base_target")
            return _position_poses(array), _position_task(options)
    target = transform_single(value, "T_base_target")
    if target.shape != (4, 4):
        raise ShapeError(
            "T_base_target",
            target.shape,
            "(4, 4) pose or (3,) position; use Chain.ik_batch for (..., 4, 4) or (..., 3) targets",
        )
    return target, options


def _solver_and_target(
    chain: Chain, value: ArrayLike, solver: str | IKSolver, options: dict[str, Any], *, every: bool = False
) -> tuple[IKSolver, FloatArray]:
    """The prepared solver for one target, and that target as the solver takes it.

    A ``(4, 4)`` float64 array goes to a solver that checks its targets itself
    (``validates_targets``: the closed forms, in their single-pose kernel) unchecked; any other
    value, or for any other solver, is checked here (a ``(3,)`` position also sets
    ``task="position"``, see :func:`_single_target`).
    """
    if type(value) is np.ndarray and value.shape == (4, 4) and value.dtype == np.float64:
        prepared = resolve_solver(chain, solver, options, every=every)  # a pose: the options stand
        if getattr(prepared, "validates_targets", False):
            return prepared, value
        return prepared, transform_single(value, "T_base_target")
    target, options = _single_target(value, options)
    return resolve_solver(chain, solver, options, every=every), target


def _own(solver: IKSolver, array: FloatArray | None) -> FloatArray | None:
    """``array`` as the solver may hold it: a copy, unless the solver only reads its inputs.

    The closed-form solvers (``reads_inputs_only``) read a target and a seed during the call and
    keep neither; any other solver gets its own copies, so that it cannot change the caller's
    arrays nor see later changes to them.
    """
    if array is None or getattr(solver, "reads_inputs_only", False):
        return array
    return array.copy()


def solve_one(
    chain: Chain,
    T_base_target: ArrayLike,
    q0: ArrayLike | None,
    solver: str | IKSolver,
    options: dict[str, Any],
) -> IKResult:
    """Validate the inputs and run the chosen solver on one target (pose or position)."""
    prepared, target = _solver_and_target(chain, T_base_target, solver, options)
    guess = _q0(chain, q0, (), copy=False)
    return prepared.solve(cast(FloatArray, _own(prepared, target)), _own(prepared, guess))


def solve_batch(
    chain: Chain,
    T_base_target: ArrayLike,
    q0: ArrayLike | None,
    solver: str | IKSolver,
    options: dict[str, Any],
) -> IKBatchResult:
    """Validate the inputs and run the chosen solver on a batch of targets (poses or positions)."""
    raw = as_float_array(T_base_target, "T_base_target")
    if raw.ndim >= 1 and raw.shape[-1] == 3 and raw.shape[-2:] != (4, 4) and raw.shape[-2:] != (3, 3):
        require_finite(raw, "T_base_target")
        target = _position_poses(raw)
        options = _position_task(options)
    else:
        target = transform_batch(raw, "T_base_target")
    batch = target.shape[:-2]
    guess = _q0(chain, q0, batch)
    flat = target.reshape(-1, 4, 4).copy()
    prepared = resolve_solver(chain, solver, options)
    if flat.shape[0] == 0:
        empty = np.zeros(0)
        return IKBatchResult(
            q=np.zeros((*batch, chain.dof)),
            success=empty.astype(bool).reshape(batch),
            position_error=empty.reshape(batch),
            orientation_error=empty.reshape(batch),
            iterations=empty.astype(np.int64).reshape(batch),
            solver=prepared.name,
        )
    result = prepared.solve_batch(flat, None if guess is None else guess.reshape(-1, chain.dof))
    return IKBatchResult(
        q=result.q.reshape(*batch, chain.dof),
        success=result.success.reshape(batch),
        position_error=result.position_error.reshape(batch),
        orientation_error=result.orientation_error.reshape(batch),
        iterations=result.iterations.reshape(batch),
        solver=result.solver,
    )


def solve_all(
    chain: Chain, T_base_target: ArrayLike, solver: str | IKSolver, options: dict[str, Any]
) -> IKSolutions:
    """Validate the target (pose or position) and return every solution the chosen solver finds."""
    prepared, target = _solver_and_target(chain, T_base_target, solver, options, every=True)
    return prepared.solve_all(cast(FloatArray, _own(prepared, target)))
