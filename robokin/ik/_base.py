"""The IK solver interface, result types and the solver registry.

Every solver, analytic or numerical, implements :class:`IKSolver`: it is prepared for one chain
by :meth:`IKSolver.for_chain` (which raises :class:`NotApplicable` with a reason when the
solver cannot handle that chain), then answers :meth:`IKSolver.solve` (one solution near a seed)
and :meth:`IKSolver.solve_all` (every solution it can find). Pose errors are always reported as
the tip position error [m] and the rotation angle between achieved and target orientation [rad].
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar, TypeAlias, TypeVar

import numpy as np
from numpy.typing import NDArray

from .._chain import Chain, JointType
from ..errors import InputError, SolverError, UnknownNameError
from ..errors import NotApplicable as NotApplicable
from ..typing import FloatArray, Frame
from ._joints import wrap_difference
from ._pose import pose_errors
from ._tolerances import ORIENTATION_TOLERANCE as ORIENTATION_TOLERANCE
from ._tolerances import POSITION_TOLERANCE as POSITION_TOLERANCE

__all__ = [
    "AnalyticSolver",
    "IKBatchResult",
    "IKResult",
    "IKSolutions",
    "IKSolutionsBatch",
    "IKSolver",
    "IKStep",
    "IKTrace",
    "NotApplicable",
    "UnknownOptionError",
    "get_solver",
    "pose_errors",
    "register_solver",
    "registry_version",
    "solver_names",
]


BoolArray: TypeAlias = NDArray[np.bool_]
"""A numpy bool array (flags per solution or per target); shapes are documented where used."""


_D = TypeVar("_D")


def _unchecked(cls: type[_D], **fields: Any) -> _D:
    """A solution set of ``cls`` holding ``fields`` (and no collision flags), without ``__init__``.

    For the trusted constructors: a frozen dataclass refuses attribute assignment, so the fields
    go straight into the instance's dict.
    """
    self = object.__new__(cls)
    self.__dict__.update(fields, in_collision=None)
    return self


def _frozen_array(value: Any, dtype: Any = np.float64) -> Any:
    array = np.array(value, dtype=dtype)
    array.setflags(write=False)
    return array


def _freeze_fields(
    result: IKSolutions | IKSolutionsBatch, q: FloatArray, shape: tuple[int, ...], flags: tuple[str, ...]
) -> None:
    """Store ``q`` and a result's per-solution fields as read-only arrays, in ``__post_init__``.

    ``flags`` name the boolean fields besides ``refined`` (all False when None). Every flag and
    both error fields are reshaped to ``shape``, one value per solution (``(k,)`` or ``(N, K)``).
    """
    object.__setattr__(result, "q", _frozen_array(q))
    refined = np.zeros(shape, bool) if result.refined is None else result.refined
    object.__setattr__(result, "refined", _frozen_array(refined, bool).reshape(shape))
    for name in flags:
        object.__setattr__(result, name, _frozen_array(getattr(result, name), bool).reshape(shape))
    for name in ("position_error", "orientation_error"):
        object.__setattr__(result, name, _frozen_array(getattr(result, name)).reshape(shape))
    if result.in_collision is not None:
        object.__setattr__(result, "in_collision", _frozen_array(result.in_collision, bool).reshape(shape))


@dataclass(frozen=True, eq=False)
class IKStep:
    """One iteration of an iterative solver.

    Attributes:
        iteration: Iteration number i (0 is the initial guess).
        q: ``(n,)`` joint values θⁱ.
        T_base_tip: ``(4, 4)`` pose at θⁱ.
        twist: ``(6,)`` error twist (ω, v) in the solver's frame (body: Vb, space: Vs).
        omega_norm: ‖ω‖ of the error twist [rad].
        v_norm: ‖v‖ of the error twist [m].
    """

    iteration: int
    q: FloatArray
    T_base_tip: FloatArray
    twist: FloatArray
    omega_norm: float
    v_norm: float

    def __post_init__(self) -> None:
        for name in ("q", "T_base_tip", "twist"):
            object.__setattr__(self, name, _frozen_array(getattr(self, name)))


@dataclass(frozen=True, eq=False)
class IKTrace:
    """The iterations of a Newton–Raphson run, printable as in MR Example 6.1 / Exercise 6.9.

    Attributes:
        frame: ``"body"`` or ``"space"``: the frame of the error twists.
        steps: One :class:`IKStep` per iteration, starting with the initial guess.
    """

    frame: Frame
    steps: tuple[IKStep, ...]

    def table(self, *, planar: bool = False, degrees: bool = True, digits: int = 3) -> str:
        """Format the iterations as a text table.

        Args:
            planar: Show only (x, y) and (ωz, vx, vy), as the book does for planar arms.
            degrees: Show joint values in degrees (for all-revolute chains).
            digits: Decimals printed.

        Returns:
            The table, one line per iteration after a header.
        """
        sub = "b" if self.frame == "body" else "s"
        if planar:
            header = f"i | θ | (x, y) | V{sub} = (ωz{sub}, vx{sub}, vy{sub}) | ‖ω{sub}‖ | ‖v{sub}‖"
        else:
            header = f"i | θ | (x, y, z) | V{sub} = (ω{sub}, v{sub}) | ‖ω{sub}‖ | ‖v{sub}‖"
        lines = [header]

        def fmt(values: FloatArray, unit: str = "") -> str:
            # Adding 0.0 turns the −0.0 that tiny negative values round to into 0.0.
            return "(" + ", ".join(f"{round(float(v), digits) + 0.0:.{digits}f}{unit}" for v in values) + ")"

        for step in self.steps:
            theta = fmt(np.degrees(step.q), "°") if degrees else fmt(step.q)
            position = step.T_base_tip[:2, 3] if planar else step.T_base_tip[:3, 3]
            twist = step.twist[[2, 3, 4]] if planar else step.twist
            lines.append(
                f"{step.iteration} | {theta} | {fmt(position)} | {fmt(twist)} | "
                f"{step.omega_norm:.{digits}f} | {step.v_norm:.{digits}f}"
            )
        return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class IKResult:
    """The answer of :meth:`Chain.ik` for one target.

    ``success`` is True only if the pose at ``q`` is within the position tolerance [m] and the
    orientation tolerance [rad] of the target (for masked/position-only tasks: in the constrained
    directions) and, when limits are enforced, ``q`` lies within them. Otherwise ``q`` is the
    best attempt.

    Attributes:
        q: ``(n,)`` joint values [rad or m] (read-only).
        success: Whether ``q`` reaches the target within tolerance (and limits).
        position_error: Distance between the tip and the target origin [m].
        orientation_error: Angle between tip and target orientations [rad].
        iterations: Iterations used (summed over restarts); 0 for closed-form answers.
        solver: Name of the solver that produced ``q``.
        restarts: Random restarts used after the first seed.
        message: Why the solver stopped, in words.
        label: Branch label of an analytic solution (e.g. ``("lefty", "elbow-up")``).
        singular: Whether ``q`` is at (or numerically at) a singularity.
        refined: Whether an analytic answer was polished numerically (approximate geometry).
        trace: The iterations, when the solver was asked to record them.
    """

    q: FloatArray
    success: bool
    position_error: float
    orientation_error: float
    iterations: int
    solver: str
    restarts: int = 0
    message: str = ""
    label: tuple[str, ...] = ()
    singular: bool = False
    refined: bool = False
    trace: IKTrace | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", _frozen_array(self.q))

    @classmethod
    def _trusted(
        cls,
        q: FloatArray,
        success: bool,
        position_error: float,
        orientation_error: float,
        iterations: int,
        solver: str,
        message: str,
        label: tuple[str, ...],
        singular: bool,
        refined: bool,
    ) -> IKResult:
        """Wrap an answer that is already final, without the copy of the checked constructor.

        Kept for the closed-form single-pose answer: the checked constructor costs 3.9 µs against
        0.84 µs, 18 % of a UR5 ``Chain.ik`` near a seed (16.8 µs; timeit minimum, quiet machine).

        For solvers' hot paths only (the closed-form single-pose answer): ``q`` must be a
        read-only ``(n,)`` float64 array the solver made for this answer, the other fields plain
        Python values of their annotated types (``restarts`` 0, no trace).
        """
        self = object.__new__(cls)
        self.__dict__.update(
            q=q,
            success=success,
            position_error=position_error,
            orientation_error=orientation_error,
            iterations=iterations,
            solver=solver,
            restarts=0,
            message=message,
            label=label,
            singular=singular,
            refined=refined,
            trace=None,
        )
        return self


@dataclass(frozen=True, eq=False)
class IKSolutions:
    """Every solution of one target found by :meth:`IKSolver.solve_all` (k may be 0).

    Attributes:
        q: ``(k, n)`` joint values, one solution per row (read-only).
        labels: k branch labels, e.g. ``("lefty", "elbow-up", "wrist-flip")``.
        singular: ``(k,)`` True where the solution is at a singularity (a representative of a
            continuum of solutions).
        within_limits: ``(k,)`` True where the solution respects the chain's joint limits.
        position_error: ``(k,)`` tip position errors [m].
        orientation_error: ``(k,)`` orientation errors [rad].
        solver: Name of the solver.
        refined: ``(k,)`` True where a solution was polished numerically.
        in_collision: ``(k,)`` True where the solution collides (self or obstacles), or None when
            no collision check was asked for.
    """

    q: FloatArray
    labels: tuple[tuple[str, ...], ...]
    singular: Any
    within_limits: Any
    position_error: FloatArray
    orientation_error: FloatArray
    solver: str
    refined: Any = field(default=None)
    in_collision: Any = field(default=None)

    def __post_init__(self) -> None:
        q = np.array(self.q, dtype=np.float64)
        if q.ndim != 2:
            raise SolverError(f"IKSolutions.q must be (k, n); got shape {q.shape}")
        k = q.shape[0]
        if len(self.labels) != k:
            raise SolverError(f"IKSolutions needs {k} labels; got {len(self.labels)}")
        _freeze_fields(self, q, (k,), ("singular", "within_limits"))

    @classmethod
    def _trusted(
        cls,
        q: FloatArray,
        labels: tuple[tuple[str, ...], ...],
        singular: np.ndarray,
        within_limits: np.ndarray,
        position_error: FloatArray,
        orientation_error: FloatArray,
        solver: str,
        refined: np.ndarray,
    ) -> IKSolutions:
        """Wrap arrays that are already final, without copying or checks.

        Kept for the closed-form solvers' single-pose path: the checked constructor copies and
        freezes every array, about 10× the cost of this one: 6–12 % of one UR5 ``ik_all``
        (timeit beside ``benchmarks/bench_analytic.py``'s single-pose case, on a loaded machine;
        below the 10 % bar in some runs, so re-measure before relying on it).

        For solvers' hot paths only: ``q`` must be ``(k, n)`` float64, the flags ``(k,)`` bool and
        the errors ``(k,)`` float64, all of them already read-only (they may be shared between
        results).
        """
        return _unchecked(
            cls,
            q=q,
            labels=labels,
            singular=singular,
            within_limits=within_limits,
            position_error=position_error,
            orientation_error=orientation_error,
            solver=solver,
            refined=refined,
        )

    def __len__(self) -> int:
        return int(self.q.shape[0])


@dataclass(frozen=True, eq=False)
class IKSolutionsBatch:
    """Every solution of N targets from one vectorised call, in K branch slots per target.

    Slot k of every target belongs to the same branch (``labels[k]``); a slot is empty where
    that branch has no solution for that target (out of reach, or the second copy of a double
    root). Empty slots hold NaN in ``q`` and in the errors.

    Attributes:
        q: ``(N, K, n)`` joint values (read-only).
        valid: ``(N, K)`` True where the slot holds a solution.
        labels: K branch labels, one per slot.
        singular: ``(N, K)`` True where the solution is at a singularity.
        within_limits: ``(N, K)`` True where the solution respects the joint limits.
        position_error: ``(N, K)`` tip position errors [m].
        orientation_error: ``(N, K)`` orientation errors [rad].
        solver: Name of the solver.
        refined: ``(N, K)`` True where a solution was polished numerically.
        in_collision: ``(N, K)`` True where the solution collides, or None when no collision
            check was asked for.
    """

    q: FloatArray
    valid: BoolArray
    labels: tuple[tuple[str, ...], ...]
    singular: BoolArray
    within_limits: BoolArray
    position_error: FloatArray
    orientation_error: FloatArray
    solver: str
    refined: Any = field(default=None)
    in_collision: Any = field(default=None)

    def __post_init__(self) -> None:
        q = np.array(self.q, dtype=np.float64)
        if q.ndim != 3:
            raise SolverError(f"IKSolutionsBatch.q must be (N, K, n); got shape {q.shape}")
        shape = q.shape[:2]
        if len(self.labels) != shape[1]:
            raise SolverError(f"IKSolutionsBatch needs {shape[1]} slot labels; got {len(self.labels)}")
        _freeze_fields(self, q, shape, ("valid", "singular", "within_limits"))

    @classmethod
    def _trusted(
        cls,
        q: FloatArray,
        valid: BoolArray,
        labels: tuple[tuple[str, ...], ...],
        singular: BoolArray,
        within_limits: BoolArray,
        position_error: FloatArray,
        orientation_error: FloatArray,
        solver: str,
        refined: BoolArray,
    ) -> IKSolutionsBatch:
        """Wrap arrays a solver made for this result, freezing them in place instead of copying.

        Kept for the closed-form batch: the checked constructor copies every array, 0.5 µs per
        target of a ~4 µs PUMA 560 ``solve_all_batch`` (cProfile, 5000 targets).

        For solvers' hot paths only: ``q`` ``(N, K, n)`` float64, the flags ``(N, K)`` bool and
        the errors ``(N, K)`` float64, none of them seen by anyone else (they become read-only).
        """
        for array in (q, valid, singular, within_limits, position_error, orientation_error, refined):
            array.setflags(write=False)
        return _unchecked(
            cls,
            q=q,
            valid=valid,
            labels=labels,
            singular=singular,
            within_limits=within_limits,
            position_error=position_error,
            orientation_error=orientation_error,
            solver=solver,
            refined=refined,
        )

    def __len__(self) -> int:
        return int(self.q.shape[0])

    @property
    def counts(self) -> Any:
        """``(N,)`` number of solutions of each target."""
        return self.valid.sum(axis=1)

    def __getitem__(self, i: int) -> IKSolutions:
        """The solutions of target ``i`` as an :class:`IKSolutions`."""
        keep = np.flatnonzero(self.valid[i])
        return IKSolutions(
            q=self.q[i, keep],
            labels=tuple(self.labels[k] for k in keep),
            singular=self.singular[i, keep],
            within_limits=self.within_limits[i, keep],
            position_error=self.position_error[i, keep],
            orientation_error=self.orientation_error[i, keep],
            solver=self.solver,
            refined=self.refined[i, keep],
            in_collision=None if self.in_collision is None else self.in_collision[i, keep],
        )


@dataclass(frozen=True, eq=False)
class IKBatchResult:
    """The answers for a batch of targets, ``(...)`` being the batch shape.

    Attributes:
        q: ``(..., n)`` joint values (read-only).
        success: ``(...)`` bool.
        position_error: ``(...)`` [m].
        orientation_error: ``(...)`` [rad].
        iterations: ``(...)`` iterations used per target.
        solver: Name of the solver.
    """

    q: FloatArray
    success: BoolArray
    position_error: FloatArray
    orientation_error: FloatArray
    iterations: NDArray[np.int64]
    solver: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "q", _frozen_array(self.q))
        object.__setattr__(self, "success", _frozen_array(self.success, bool))
        object.__setattr__(self, "position_error", _frozen_array(self.position_error))
        object.__setattr__(self, "orientation_error", _frozen_array(self.orientation_error))
        object.__setattr__(self, "iterations", _frozen_array(self.iterations, np.int64))

    def __len__(self) -> int:
        return int(self.success.shape[0]) if self.success.ndim else 1


class UnknownOptionError(UnknownNameError, InputError):
    """A keyword option that the solver does not accept (the one error type for every solver).

    Both an :class:`~robokin.UnknownNameError` (a name that does not exist, with close matches
    in the message: ``max_iter`` → "Did you mean 'max_iterations'?") and an
    :class:`~robokin.InputError` (bad input to ``Chain.ik``).

    Attributes:
        solver: The solver's name (or ``"auto"``).
        kind: ``"option"``.
        name: The option given.
        available: The options the solver accepts.
    """

    def __init__(self, solver: str, name: str, available: Iterable[str]) -> None:
        super().__init__("option", name, available)
        self.solver = solver
        message = str(self.args[0])
        plain = f"unknown option {name!r}."
        message = message.replace(plain, f"unknown option {name!r} for solver {solver!r}.", 1)
        self.args = (message.replace("Available option names:", "Options accepted:", 1),)


def check_option_names(solver: str, options: Mapping[str, Any], accepted: Iterable[str]) -> None:
    """Raise :class:`UnknownOptionError` for the first option not in ``accepted``.

    Args:
        solver: The solver's name (or ``"auto"``), for the message.
        options: The keyword options given.
        accepted: The option names accepted.
    """
    allowed = tuple(accepted)
    for name in options:
        if name not in allowed:
            raise UnknownOptionError(solver, name, sorted(allowed))


_S = TypeVar("_S", bound="IKSolver")


class IKSolver(ABC):
    """Interface of every IK solver, analytic or numerical.

    Subclasses set :attr:`name` (the registry key) and :attr:`analytic`, and implement
    :meth:`for_chain`, :meth:`solve` and :meth:`solve_all`.
    """

    name: ClassVar[str]
    analytic: ClassVar[bool] = False
    #: Whether ``solver="auto"`` tries this solver; False for solvers one opts in to by name
    #: (slower or not yet complete enough to be chosen silently).
    auto: ClassVar[bool] = True
    #: Whether ``solver="auto"`` uses this (non-``auto``) solver for *every* solution of a target
    #: (``Chain.ik_all``, reachability maps) on a chain that no ``auto`` solver matches: a
    #: complete closed form that the numerical default beats on time for one solution only.
    auto_all: ClassVar[bool] = False
    #: Whether ``solver="auto"`` also tries this (non-``auto``) solver for one solution where
    #: it matches the chain exactly (on approximate geometry its refinement is slower than the
    #: numerical default, which ``auto`` then keeps for ``Chain.ik``).
    auto_exact: ClassVar[bool] = False
    #: For an ``auto_all`` solver: how many random poses of the chain it must solve completely
    #: (the drawn configuration among its answers, one miss allowed) before ``solver="auto"``
    #: uses it (0: the checks of its preparation suffice).
    auto_all_check: ClassVar[int] = 0

    def __init__(self, chain: Chain) -> None:
        self.chain = chain

    @classmethod
    def accepted_options(cls) -> frozenset[str] | None:
        """The keyword options :meth:`for_chain` accepts, or None when the solver does not say.

        ``Chain.ik`` checks option names against it before preparing the solver (raising
        :class:`UnknownOptionError` with close matches), and ``solver="auto"`` uses it to hand
        each option to the solvers it applies to.
        """
        return None

    @classmethod
    @abstractmethod
    def for_chain(cls: type[_S], chain: Chain, **options: Any) -> _S:
        """Prepare the solver for ``chain``.

        Args:
            chain: The chain to solve for.
            **options: Solver settings (tolerances, iteration caps, …).

        Returns:
            A solver bound to ``chain``.

        Raises:
            NotApplicable: The solver cannot handle this chain (the reason says why).
        """

    @abstractmethod
    def solve(self, T_base_target: FloatArray, q0: FloatArray | None = None) -> IKResult:
        """One solution for a validated ``(4, 4)`` target, near ``q0`` when given.

        Args:
            T_base_target: ``(4, 4)`` target pose of the tip in the base frame.
            q0: ``(n,)`` initial guess or preferred configuration.

        Returns:
            The result; ``success=False`` (with the best attempt) when the target is not reached.
        """

    @abstractmethod
    def solve_all(self, T_base_target: FloatArray) -> IKSolutions:
        """Every solution the solver can find for a validated ``(4, 4)`` target.

        Analytic solvers return all of them (none when the target is out of reach); numerical
        solvers return the distinct solutions they found.
        """

    def solve_batch(self, T_base_target: FloatArray, q0: FloatArray | None = None) -> IKBatchResult:
        """Solve ``(N, 4, 4)`` targets; ``q0`` is ``(N, n)`` or None. Solvers may vectorise this.

        Returns:
            Results with batch shape ``(N,)``.
        """
        n = self.chain.dof
        results = [
            self.solve(T_base_target[i], None if q0 is None else q0[i]) for i in range(T_base_target.shape[0])
        ]
        return IKBatchResult(
            q=np.array([r.q for r in results]).reshape(-1, n),
            success=np.array([r.success for r in results], bool),
            position_error=np.array([r.position_error for r in results]),
            orientation_error=np.array([r.orientation_error for r in results]),
            iterations=np.array([r.iterations for r in results], np.int64),
            solver=self.name,
        )


class AnalyticSolver(IKSolver):
    """Base of closed-form solvers: :meth:`solve` picks, among all solutions, the one nearest ``q0``.

    Subclasses implement :meth:`for_chain` (geometry detection) and :meth:`solve_all`.
    """

    analytic: ClassVar[bool] = True

    def solve(self, T_base_target: FloatArray, q0: FloatArray | None = None) -> IKResult:
        """The solution nearest ``q0`` (or the chain's home ``q = 0``), preferring in-limit ones.

        Distances between revolute joint values are measured modulo 2π.

        Returns:
            ``success=False`` with ``q = q0`` (or zeros) when the target has no solution.
        """
        solutions = self.solve_all(T_base_target)
        n = self.chain.dof
        ref = np.zeros(n) if q0 is None else np.asarray(q0, dtype=np.float64)
        if len(solutions) == 0:
            tip = self.chain.fk(ref)
            dp, dw = pose_errors(tip, T_base_target)
            return IKResult(
                q=ref,
                success=False,
                position_error=float(dp),
                orientation_error=float(dw),
                iterations=0,
                solver=self.name,
                message="the target is out of reach: no closed-form solution exists",
            )
        revolute = np.array([t is JointType.REVOLUTE for t in self.chain.joint_types])
        diff = wrap_difference(solutions.q - ref, revolute)
        cost = np.linalg.norm(diff, axis=1) + np.where(solutions.within_limits, 0.0, np.inf)
        if not np.isfinite(cost).any():
            cost = np.linalg.norm(diff, axis=1)
        best = int(np.argmin(cost))
        ok = bool(
            solutions.within_limits[best]
            and solutions.position_error[best] <= POSITION_TOLERANCE
            and solutions.orientation_error[best] <= ORIENTATION_TOLERANCE
        )
        return IKResult(
            q=solutions.q[best],
            success=ok,
            position_error=float(solutions.position_error[best]),
            orientation_error=float(solutions.orientation_error[best]),
            iterations=0,
            solver=self.name,
            message="closed-form solution" if ok else "no closed-form solution within the joint limits",
            label=solutions.labels[best],
            singular=bool(solutions.singular[best]),
            refined=bool(solutions.refined[best]),
        )


_REGISTRY: dict[str, type[IKSolver]] = {}
# Bumped by every registration: memoised solver choices are keyed by it, so that a solver
# registered after a chain's first ``ik`` call takes effect on that chain.
_VERSION = [0]


def registry_version() -> int:
    """A counter that changes whenever a solver is registered (keys memoised solver choices)."""
    return _VERSION[0]


def register_solver(cls: type[_S]) -> type[_S]:
    """Add a solver class to the registry under ``cls.name`` (usable as a decorator).

    Takes effect on every chain, including chains that were solved before (their memoised
    solver choice is keyed by :func:`registry_version`).

    Raises:
        SolverError: The class has no ``name`` or the name is taken by another class.
    """
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not name:
        raise SolverError(f"{cls.__name__} must define a non-empty class attribute 'name'")
    existing = _REGISTRY.get(name)
    if existing is not None and existing is not cls:
        raise SolverError(f"a solver named {name!r} is already registered ({existing.__name__})")
    if existing is None:
        _REGISTRY[name] = cls
        _VERSION[0] += 1
    return cls


def solver_names(*, analytic: bool | None = None) -> tuple[str, ...]:
    """Names of the registered solvers (optionally only analytic or only numerical ones)."""
    return tuple(n for n, c in _REGISTRY.items() if analytic is None or c.analytic == analytic)


def get_solver(name: str) -> type[IKSolver]:
    """The registered solver class called ``name``.

    Raises:
        UnknownNameError: No solver has that name (the message lists the registered ones).
    """
    try:
        return _REGISTRY[name]
    except KeyError:
        raise UnknownNameError("solver", name, _REGISTRY) from None


def registry() -> Mapping[str, type[IKSolver]]:
    """A read-only view of the registry."""
    return dict(_REGISTRY)
