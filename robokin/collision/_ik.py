"""Collision-aware inverse kinematics and joint-path checks, built on the public solvers.

* :func:`flag_solutions` / :func:`ik_all`: every IK branch, flagged (or dropped) when it collides.
* :func:`collision_free_ik`: one solution that reaches the target *and* is collision-free.
  Analytic chains pick the nearest collision-free branch of ``ik_all``. Numerical chains reject
  colliding answers and restart from random seeds; for redundant arms (n > 6) a colliding
  answer is first pushed along the null space of the task Jacobian, up the gradient of the
  closest pair's distance (Δq = α N ∇d, N = I − J⁺J), and pulled back onto the target.
* :func:`check_path`: every waypoint and interpolated sub-step of a joint path, reporting the
  first configuration that collides.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._chain import Chain, JointType
from .._validate import as_float_array, require_finite
from ..errors import InputError, ShapeError
from ..ik import IKResult, IKSolutions, IKSolutionsBatch, IKSolver, get_solver
from ..ik._base import ORIENTATION_TOLERANCE, POSITION_TOLERANCE
from ..typing import ArrayLike, FloatArray
from ._checker import CollisionChecker

__all__ = ["PathCollision", "check_path", "collision_free_ik", "flag_solutions", "ik_all"]

#: Default number of random restarts of :func:`collision_free_ik` after the first answer.
MAX_RESTARTS = 30
#: Default number of null-space steps tried on one colliding answer of a redundant arm.
NULLSPACE_STEPS = 20
#: Default length of one null-space step [rad or m, in joint space].
NULLSPACE_STEP = 0.1
#: Default number of interpolated configurations checked between two waypoints.
SUBSTEPS = 8


def _same_chain(chain: Chain, checker: CollisionChecker) -> None:
    if not isinstance(checker, CollisionChecker):
        raise InputError(
            f"collision must be a robokin.collision.CollisionChecker; got {type(checker).__name__}"
        )
    if checker.chain is not chain:
        raise InputError("the collision checker was built for a different chain")


def flag_solutions(
    checker: CollisionChecker, solutions: IKSolutions | IKSolutionsBatch, *, collision_free_only: bool = False
) -> Any:
    """Fill ``in_collision`` of IK solutions, and optionally drop the colliding ones.

    Args:
        checker: The collision checker of the solutions' chain.
        solutions: An :class:`~robokin.ik.IKSolutions` (``(k, n)``) or
            :class:`~robokin.ik.IKSolutionsBatch` (``(N, K, n)``).
        collision_free_only: Drop colliding solutions (rows of ``IKSolutions``; for a batch, the
            slots become empty: ``valid`` False and NaN values).

    Returns:
        A new result of the same type with ``in_collision`` set (all False after dropping).
    """
    if isinstance(solutions, IKSolutionsBatch):
        valid = np.asarray(solutions.valid)
        slots = np.zeros(valid.shape, dtype=bool)
        if valid.any():
            slots[valid] = checker.in_collision(solutions.q[valid])
        if not collision_free_only:
            return dataclasses.replace(solutions, in_collision=slots)
        drop = slots
        q = solutions.q.copy()
        q[drop] = np.nan
        position = np.array(solutions.position_error)
        orientation = np.array(solutions.orientation_error)
        position[drop] = np.nan
        orientation[drop] = np.nan
        return dataclasses.replace(
            solutions,
            q=q,
            valid=valid & ~drop,
            position_error=position,
            orientation_error=orientation,
            in_collision=np.zeros(valid.shape, dtype=bool),
        )
    if not isinstance(solutions, IKSolutions):
        raise InputError(f"solutions must be IKSolutions or IKSolutionsBatch; got {type(solutions).__name__}")
    flags: Any = checker.in_collision(solutions.q) if len(solutions) else np.zeros(0, dtype=bool)
    if not collision_free_only:
        return dataclasses.replace(solutions, in_collision=flags)
    keep = np.flatnonzero(~flags)
    return IKSolutions(
        q=solutions.q[keep].reshape(-1, solutions.q.shape[1]),
        labels=tuple(solutions.labels[i] for i in keep),
        singular=solutions.singular[keep],
        within_limits=solutions.within_limits[keep],
        position_error=solutions.position_error[keep],
        orientation_error=solutions.orientation_error[keep],
        solver=solutions.solver,
        refined=solutions.refined[keep],
        in_collision=np.zeros(keep.size, dtype=bool),
    )


def ik_all(
    chain: Chain,
    T_base_target: ArrayLike,
    collision: CollisionChecker,
    *,
    collision_free_only: bool = False,
    solver: str | IKSolver = "auto",
    **options: Any,
) -> IKSolutions:
    """``chain.ik_all`` with every solution checked for collisions (see :func:`flag_solutions`).

    Args:
        chain: The chain.
        T_base_target: ``(4, 4)`` target pose of the tip.
        collision: Checker built for ``chain``.
        collision_free_only: Drop the colliding solutions.
        solver: As for :meth:`robokin.Chain.ik_all`.
        **options: Solver settings, as for :meth:`robokin.Chain.ik_all`.

    Returns:
        The solutions, with ``in_collision`` filled.
    """
    _same_chain(chain, collision)
    solutions = chain.ik_all(T_base_target, solver=solver, **options)
    flagged: IKSolutions = flag_solutions(collision, solutions, collision_free_only=collision_free_only)
    return flagged


def _is_analytic(chain: Chain, solver: str | IKSolver) -> bool:
    if isinstance(solver, IKSolver):
        return solver.analytic
    if solver == "auto":
        return chain.analytic_solver is not None
    return bool(get_solver(solver).analytic)


def _wrapped_distance(chain: Chain, q: FloatArray, ref: FloatArray) -> FloatArray:
    diff = q - ref
    revolute = np.array([t is JointType.REVOLUTE for t in chain.joint_types])
    diff[..., revolute] = (diff[..., revolute] + np.pi) % (2 * np.pi) - np.pi
    return np.asarray(np.linalg.norm(diff, axis=-1))


def _sampler(chain: Chain, rng: np.random.Generator) -> FloatArray:
    lower = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
    upper = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
    return rng.uniform(lower, upper)


def _push(
    chain: Chain,
    checker: CollisionChecker,
    T_base_target: ArrayLike,
    result: IKResult,
    solver: str | IKSolver,
    options: dict[str, Any],
    steps: int,
    step: float,
) -> IKResult | None:
    """Null-space escape of a redundant arm from a colliding answer (None when it fails)."""
    q = np.array(result.q)
    iterations = result.iterations
    for _ in range(steps):
        _, grad = checker.distance_gradient(q)
        jac = chain.jacobian(q, "space")
        projected = grad - np.linalg.pinv(jac) @ (jac @ grad)
        norm = float(np.linalg.norm(projected))
        if norm < 1e-12:
            return None
        q = np.clip(q + (step / norm) * projected, chain.lower, chain.upper)
        # Pull back onto the target from the pushed configuration (the step is first order).
        back = chain.ik(T_base_target, q, solver=solver, **options)
        iterations += back.iterations
        if not back.success:
            continue
        q = np.array(back.q)
        if not checker.in_collision(q):
            return dataclasses.replace(
                back, iterations=iterations, message="collision-free after null-space steps away from contact"
            )
    return None


def collision_free_ik(
    chain: Chain,
    T_base_target: ArrayLike,
    q0: ArrayLike | None = None,
    collision: CollisionChecker | None = None,
    *,
    solver: str | IKSolver = "auto",
    collision_restarts: int = MAX_RESTARTS,
    collision_seed: int = 0,
    nullspace_steps: int = NULLSPACE_STEPS,
    nullspace_step: float = NULLSPACE_STEP,
    **options: Any,
) -> IKResult:
    """One IK solution that reaches the target and does not collide.

    ``success`` is True only when the solver reached the target (its own criterion: tolerances
    and limits) *and* ``collision.in_collision(q)`` is False. Otherwise the result has
    ``success=False`` and holds the best attempt (a pose-reaching but colliding answer when one
    was found), with the reason in ``message``.

    Args:
        chain: The chain.
        T_base_target: ``(4, 4)`` target pose of the tip.
        q0: ``(n,)`` initial guess / preferred configuration.
        collision: Checker built for ``chain`` (required).
        solver: As for :meth:`robokin.Chain.ik`. With an analytic solver every branch is checked
            and the collision-free one nearest ``q0`` is returned (no restarts needed).
        collision_restarts: Random seeds (uniform within the limits) tried after the first
            answer. (Named apart from the solvers' own ``max_restarts``/``seed``, which pass
            through ``options``.)
        collision_seed: Seed of those restarts (equal calls give equal answers).
        nullspace_steps: Null-space steps tried on each colliding answer of a redundant arm.
        nullspace_step: Length of one null-space step [rad or m].
        **options: Solver settings, as for :meth:`robokin.Chain.ik`.

    Returns:
        An :class:`~robokin.ik.IKResult`; ``restarts`` counts the random seeds used.

    Raises:
        InputError: No checker, a checker of another chain, or bad budgets.
    """
    if collision is None:
        raise InputError("collision_free_ik needs collision=CollisionChecker(chain, ...)")
    _same_chain(chain, collision)
    budgets = (
        ("collision_restarts", collision_restarts),
        ("nullspace_steps", nullspace_steps),
        ("collision_seed", collision_seed),
    )
    for name, value in budgets:
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
            raise InputError(f"{name} must be an integer ≥ 0; got {value!r}")
    if not (
        isinstance(nullspace_step, (int, float)) and math.isfinite(nullspace_step) and nullspace_step > 0
    ):
        raise InputError(f"nullspace_step must be a positive number [rad or m]; got {nullspace_step!r}")
    first = chain.ik(T_base_target, q0, solver=solver, **options)
    if first.success and not collision.in_collision(first.q):
        return first
    if _is_analytic(chain, solver):
        return _analytic(chain, collision, T_base_target, q0, first, solver, options)
    redundant = chain.dof > 6
    colliding: IKResult | None = first if first.success else None
    if first.success and redundant:
        pushed = _push(
            chain, collision, T_base_target, first, solver, options, nullspace_steps, nullspace_step
        )
        if pushed is not None:
            return pushed
    rng = np.random.default_rng(collision_seed)
    iterations = first.iterations
    for restart in range(1, collision_restarts + 1):
        result = chain.ik(T_base_target, _sampler(chain, rng), solver=solver, **options)
        iterations += result.iterations
        if not result.success:
            continue
        if not collision.in_collision(result.q):
            return dataclasses.replace(
                result,
                restarts=restart,
                iterations=iterations,
                message=f"collision-free after {restart} restarts",
            )
        colliding = colliding or result
        if redundant:
            pushed = _push(
                chain, collision, T_base_target, result, solver, options, nullspace_steps, nullspace_step
            )
            if pushed is not None:
                return dataclasses.replace(pushed, restarts=restart)
    best = colliding or first
    why = (
        f"every solution found collides ({collision_restarts} restarts)"
        if colliding is not None
        else f"the target was not reached ({collision_restarts} restarts)"
    )
    return dataclasses.replace(
        best, success=False, restarts=collision_restarts, iterations=iterations, message=why
    )


def _analytic(
    chain: Chain,
    checker: CollisionChecker,
    T_base_target: ArrayLike,
    q0: ArrayLike | None,
    first: IKResult,
    solver: str | IKSolver,
    options: dict[str, Any],
) -> IKResult:
    solutions = ik_all(chain, T_base_target, checker, solver=solver, **options)
    reached = (
        np.asarray(solutions.within_limits)
        & (solutions.position_error <= POSITION_TOLERANCE)
        & (solutions.orientation_error <= ORIENTATION_TOLERANCE)
    )
    free = np.flatnonzero(reached & ~np.asarray(solutions.in_collision, dtype=bool))
    if free.size == 0:
        why = "every closed-form solution collides" if reached.any() else first.message
        return dataclasses.replace(first, success=False, message=why)
    ref = np.zeros(chain.dof) if q0 is None else as_float_array(q0, "q0")
    best = int(free[np.argmin(_wrapped_distance(chain, solutions.q[free], ref))])
    return dataclasses.replace(
        first,
        q=solutions.q[best],
        success=True,
        position_error=float(solutions.position_error[best]),
        orientation_error=float(solutions.orientation_error[best]),
        label=solutions.labels[best],
        singular=bool(solutions.singular[best]),
        refined=bool(solutions.refined[best]),
        message="nearest collision-free closed-form solution",
    )


def _frozen(value: Any, dtype: Any = np.float64) -> Any:
    array = np.array(value, dtype=dtype)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class PathCollision:
    """The result of :func:`check_path` on a ``(K, n)`` joint path.

    Attributes:
        collision_free: True when no waypoint and no sub-step collides.
        segment: Index i of the first collision: at waypoint i when ``fraction == 0``, else on
            the straight joint-space segment from waypoint i to i + 1; None when collision-free.
        fraction: Position of the first collision along that segment, in [0, 1); None when
            collision-free.
        q: ``(n,)`` the first colliding configuration, or None.
        pairs: The pairs colliding there (empty when collision-free).
        waypoint_in_collision: ``(K,)`` whether each waypoint collides.
        checked: Number of configurations checked (waypoints and sub-steps).
    """

    collision_free: bool
    segment: int | None
    fraction: float | None
    q: FloatArray | None
    pairs: tuple[tuple[str, str], ...]
    waypoint_in_collision: Any
    checked: int

    def __post_init__(self) -> None:
        if self.q is not None:
            object.__setattr__(self, "q", _frozen(self.q))
        object.__setattr__(self, "waypoint_in_collision", _frozen(self.waypoint_in_collision, bool))


def check_path(
    checker: CollisionChecker, q_path: ArrayLike, *, substeps: int = SUBSTEPS, max_step: float | None = None
) -> PathCollision:
    """Check every waypoint of a joint path and the configurations interpolated between them.

    Between waypoints i and i + 1 the path is the straight line in joint space (what a joint
    controller interpolates); ``substeps`` evenly spaced interior configurations are checked on
    each segment, more where ``max_step`` asks for a finer resolution.

    Args:
        checker: The collision checker.
        q_path: ``(K, n)`` waypoints (or ``(n,)``, one configuration).
        substeps: Interior configurations checked per segment, ≥ 0.
        max_step: Largest joint change between two checked configurations [rad or m], or None.

    Returns:
        A :class:`PathCollision` reporting the first colliding configuration in path order.

    Raises:
        ShapeError, NonFiniteError: Bad ``q_path``.
        InputError: Bad ``substeps`` or ``max_step``.
    """
    n = checker.chain.dof
    path = as_float_array(q_path, "q_path")
    if path.shape == (n,):
        path = path.reshape(1, n)
    if path.ndim != 2 or path.shape[1] != n or path.shape[0] == 0:
        raise ShapeError("q_path", path.shape, f"(K, {n}) waypoints with K ≥ 1")
    require_finite(path, "q_path")
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 0:
        raise InputError(f"substeps must be an integer ≥ 0; got {substeps!r}")
    if max_step is not None and not (
        isinstance(max_step, (int, float)) and max_step > 0 and math.isfinite(max_step)
    ):
        raise InputError(f"max_step must be a positive number [rad or m] or None; got {max_step!r}")
    configs = [path[:1]]
    segment = [0]
    fraction = [0.0]
    for i in range(path.shape[0] - 1):
        count = int(substeps)
        if max_step is not None:
            count = max(count, math.ceil(float(np.abs(path[i + 1] - path[i]).max()) / max_step) - 1)
        s = np.arange(1, count + 1) / (count + 1)
        configs.append(path[i] + s[:, None] * (path[i + 1] - path[i]))
        configs.append(path[i + 1 : i + 2])
        segment += [i] * count + [i + 1]
        fraction += [*s.tolist(), 0.0]
    stacked = np.concatenate(configs)
    flags = checker.in_collision(stacked)
    waypoint_flags = flags[np.array(fraction) == 0.0]
    hits = np.flatnonzero(flags)
    if hits.size == 0:
        return PathCollision(True, None, None, None, (), waypoint_flags, int(stacked.shape[0]))
    j = int(hits[0])
    return PathCollision(
        False,
        segment[j],
        fraction[j],
        stacked[j],
        checker.colliding_pairs(stacked[j]),
        waypoint_flags,
        int(stacked.shape[0]),
    )
