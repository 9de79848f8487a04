"""Path IK: a sequence of target poses solved continuously, without branch jumps.

Each waypoint is solved by the robust solver warm-started from the previous solution, with no
random restarts and no 2π wrapping (both would break continuity). A waypoint is accepted only
if no joint moved by more than ``max_joint_step`` from the previous solution; otherwise the
Cartesian segment to it is halved (position interpolated linearly, orientation along the
geodesic R₀ exp(s log(R₀ᵀR₁))) and the halves are solved in turn, down to
2^``max_subdivisions`` substeps. A waypoint that still cannot be reached that way is reported
in ``failed_waypoints``; the path then continues from the last waypoint that succeeded.

Closed loops (MR §6.4): for a redundant arm (more joints than task dimensions), tracing a
closed loop in task space does not, in general, bring the joints back to where they started:
the joint path can drift along the self-motion manifold, by an amount that depends on the
solver's choices at every step. For a non-redundant arm away from singularities the joints
return to their start (modulo 2π). :func:`loop_closure_error` measures the gap.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .._chain import Chain
from .._lie import _log_rotation_single, so3_exp
from .._validate import as_float_array, require_finite, transform_batch, vector_batch
from ..errors import InputError, ShapeError
from ..paths import PosePath, TimeScaling
from ..typing import ArrayLike, FloatArray
from ._base import IKResult, pose_errors

if TYPE_CHECKING:
    from ..collision import CollisionChecker
from ._robust import RobustSolver

__all__ = ["LoopClosure", "PathResult", "loop_closure_error", "solve_path"]

#: Default largest change of any joint between consecutive solutions [rad or m].
MAX_JOINT_STEP = 0.25
#: Default number of times a segment may be halved (up to 2⁶ = 64 substeps per waypoint).
MAX_SUBDIVISIONS = 6
# Relative margin of retiming below the velocity limits (covers rounding of the stretched times).
_RETIME_HEADROOM = 1e-12


def _frozen(value: Any, dtype: Any = np.float64) -> Any:
    array = np.array(value, dtype=dtype)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class PathResult:
    """The joint path of :func:`solve_path`, K being the number of waypoints.

    Attributes:
        q: ``(K, n)`` joint values, one row per waypoint; where a waypoint failed, the attempt
            at it, or at the intermediate pose where tracking stopped.
        success: ``(K,)`` whether each waypoint was reached within tolerance, within the
            limits and continuously (no joint step above ``max_joint_step``).
        position_error: ``(K,)`` tip position errors [m].
        orientation_error: ``(K,)`` orientation errors [rad].
        joint_step: ``(K,)`` largest joint change from the previous row (from ``q0`` for the
            first) [rad or m].
        substeps: ``(K,)`` number of Cartesian substeps used to reach each waypoint.
        failed_waypoints: Indices of the waypoints that were not reached.
        max_joint_step: The continuity bound that was used [rad or m].
        solver: Name of the solver.
        times: ``(K,)`` instant of each waypoint [s] when times were given (after retiming:
            the given times multiplied by ``time_scale``), else None.
        time_scale: Factor c ≥ 1 by which retiming stretched the given times (1.0 when not
            retimed or not needed): the path then takes c times as long.
        joint_velocity: ``(K − 1, n)`` joint velocity on each segment between consecutive rows,
            (q[k+1] − q[k]) / (t[k+1] − t[k]) [rad/s or m/s], when times were given, else None.
        collision: The :class:`robokin.collision.PathCollision` of the rows of ``q`` (every
            waypoint and sub-steps between consecutive rows) when a collision checker was
            given, else None.
    """

    q: FloatArray
    success: Any
    position_error: FloatArray
    orientation_error: FloatArray
    joint_step: FloatArray
    substeps: Any
    failed_waypoints: tuple[int, ...]
    max_joint_step: float
    solver: str
    times: FloatArray | None = None
    time_scale: float = 1.0
    joint_velocity: FloatArray | None = None
    collision: Any = None

    def __post_init__(self) -> None:
        for name in ("times", "joint_velocity"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _frozen(getattr(self, name)))
        object.__setattr__(self, "q", _frozen(self.q))
        object.__setattr__(self, "success", _frozen(self.success, bool))
        object.__setattr__(self, "position_error", _frozen(self.position_error))
        object.__setattr__(self, "orientation_error", _frozen(self.orientation_error))
        object.__setattr__(self, "joint_step", _frozen(self.joint_step))
        object.__setattr__(self, "substeps", _frozen(self.substeps, np.int64))
        object.__setattr__(self, "failed_waypoints", tuple(int(i) for i in self.failed_waypoints))

    @property
    def all_succeeded(self) -> bool:
        """True when every waypoint was reached."""
        return not self.failed_waypoints

    def __len__(self) -> int:
        return int(self.q.shape[0])


@dataclass(frozen=True)
class LoopClosure:
    """How far a joint path that traces a closed task-space loop is from closing in joint space.

    Attributes:
        joint_gap: ``(n,)`` last minus first joint values, revolute joints wrapped into
            (−π, π] (a joint that turned a full circle counts as closed) [rad or m].
        max_joint_gap: Largest absolute entry of ``joint_gap`` [rad or m].
        position_gap: Distance between the tip positions at the first and last rows [m].
        orientation_gap: Angle between the tip orientations at the first and last rows [rad].
        closed: Whether ``max_joint_gap`` is within the tolerance given to
            :func:`loop_closure_error`.
    """

    joint_gap: tuple[float, ...]
    max_joint_gap: float
    position_gap: float
    orientation_gap: float
    closed: bool


def solve_path(
    chain: Chain,
    T_path: ArrayLike | PosePath,
    q0: ArrayLike,
    *,
    max_joint_step: float = MAX_JOINT_STEP,
    max_subdivisions: int = MAX_SUBDIVISIONS,
    times: ArrayLike | TimeScaling | None = None,
    retime: bool = False,
    collision: CollisionChecker | None = None,
    collision_substeps: int = 8,
    **options: Any,
) -> PathResult:
    """Solve a sequence of target poses continuously, warm-starting each from the previous one.

    See the module docstring for the method. The first waypoint is reached from ``q0`` in the
    same way (continuously); if that fails it is solved with the full robust solver (random
    restarts allowed), so ``joint_step[0]`` may then exceed ``max_joint_step``. Joint values
    are never wrapped by 2π along the path, so a joint without limits that keeps turning
    leaves (−π, π]. A closed loop need not close in joint space for redundant arms (MR §6.4):
    check with :func:`loop_closure_error`.

    Timing: with ``times`` (or a :class:`~robokin.paths.PosePath` sampled from a time scaling)
    the result carries each waypoint's instant and the joint velocity of every segment, the
    joint path being read as linear between waypoints. ``retime=True`` then stretches all times
    by the smallest factor c ≥ 1 for which no segment exceeds the chain's velocity limits
    (``chain.velocity_limits``; unknown limits are inf): |Δq_j| / (c Δt) ≤ v_j on every segment,
    so the retimed path never exceeds them; c is reported as ``time_scale``.

    Args:
        chain: The chain.
        T_path: ``(K, 4, 4)`` target poses of the tip in the base frame, in order, or a
            :class:`~robokin.paths.PosePath` (its ``times`` are used when ``times`` is None).
        q0: ``(n,)`` starting configuration (clamped into the limits when they are enforced).
        max_joint_step: Largest change of any joint between consecutive solutions (and
            substeps) [rad or m], > 0; also caps the solver's step per iteration.
        max_subdivisions: How many times a segment may be halved, ≥ 0.
        times: ``(K,)`` increasing instants of the waypoints [s], or a
            :class:`~robokin.paths.TimeScaling` with K samples.
        retime: Stretch the times so that the joint velocity limits hold (needs times).
        collision: A :class:`robokin.collision.CollisionChecker` of the chain: the joint path
            (its waypoints and ``collision_substeps`` configurations on each straight joint-space
            segment between consecutive rows of ``q``) is checked, and the first collision is
            reported in ``PathResult.collision`` (the move from ``q0`` to the first row is not
            part of the path).
        collision_substeps: Configurations checked between consecutive waypoints, ≥ 0.
        **options: Options of :class:`~robokin.ik.RobustSolver` (tolerances, ``mask``,
            ``secondary``, ``max_iterations``, …); ``max_restarts`` applies to the first
            waypoint's fallback only.

    Returns:
        The joint path; ``failed_waypoints`` lists the waypoints that were not reached.

    Raises:
        ShapeError, NonFiniteError, NotSE3Error: Bad ``T_path`` or ``q0``.
        InputError: Bad ``max_joint_step``, ``max_subdivisions``, ``times`` (not K increasing
            finite values, or missing with ``retime=True``) or solver options.
    """
    if isinstance(T_path, PosePath):
        if times is None:
            times = T_path.times
        T_path = T_path.poses
    targets = transform_batch(T_path, "T_path")
    if targets.ndim != 3 or targets.shape[0] == 0:
        raise ShapeError("T_path", targets.shape, "(K, 4, 4) with K ≥ 1 waypoints")
    clock = _times(times, targets.shape[0], retime)
    start = vector_batch(q0, chain.dof, "q0", what="joint values")
    if start.shape != (chain.dof,):
        raise ShapeError("q0", start.shape, f"({chain.dof},) joint values")
    if not (isinstance(max_joint_step, (int, float)) and np.isfinite(max_joint_step) and max_joint_step > 0):
        raise InputError(f"max_joint_step must be a positive finite number; got {max_joint_step!r}")
    if isinstance(max_subdivisions, bool) or not isinstance(max_subdivisions, int) or max_subdivisions < 0:
        raise InputError(f"max_subdivisions must be an integer ≥ 0; got {max_subdivisions!r}")
    solver = RobustSolver.for_chain(chain, **options)
    tracker = solver.for_tracking(float(max_joint_step))
    tracking = _Tracker(tracker, float(max_joint_step), max_subdivisions)

    count, n = targets.shape[0], chain.dof
    q_out = np.empty((count, n))
    ok = np.zeros(count, dtype=bool)
    steps = np.zeros(count)
    substeps = np.zeros(count, dtype=np.int64)
    q_prev = tracker.joints.admit_continuous(start)
    T_prev = chain.fk(q_prev)
    for k in range(count):
        result, used, reached = tracking.reach(q_prev, T_prev, targets[k])
        if not reached and k == 0:
            fallback = solver.solve(targets[0], q_prev)
            if fallback.success:
                result, reached = fallback, True
        q_out[k] = result.q
        ok[k] = reached
        substeps[k] = used
        steps[k] = float(np.abs(result.q - q_prev).max())
        if reached:
            q_prev, T_prev = np.array(result.q), targets[k]
    position_error, orientation_error = pose_errors(chain.fk(q_out), targets)
    scale, velocity = 1.0, None
    if clock is not None:
        given = clock
        if retime:
            scale = _time_scale(q_out, given, chain.velocity_limits)
            clock = given * scale
            # Rounding of the stretched times may leave a segment a hair too fast: stretch again.
            extra = _time_scale(q_out, clock, chain.velocity_limits)
            if extra > 1.0:
                scale *= extra
                clock = given * scale
        velocity = np.diff(q_out, axis=0) / np.diff(clock)[:, None]
    checked = None
    if collision is not None:
        from ..collision import check_path

        checked = check_path(collision, q_out, substeps=collision_substeps)
    return PathResult(
        collision=checked,
        q=q_out,
        success=ok,
        position_error=position_error,
        orientation_error=orientation_error,
        joint_step=steps,
        substeps=substeps,
        failed_waypoints=tuple(np.flatnonzero(~ok).tolist()),
        max_joint_step=float(max_joint_step),
        solver=solver.name,
        times=clock,
        time_scale=scale,
        joint_velocity=velocity,
    )


def _times(times: ArrayLike | TimeScaling | None, count: int, retime: bool) -> FloatArray | None:
    """The waypoints' instants ``(K,)``, validated, or None."""
    if not isinstance(retime, bool):
        raise InputError(f"retime must be True or False; got {retime!r}")
    if times is None:
        if retime:
            raise InputError(
                "retime=True needs the waypoints' times: pass times=... or a PosePath sampled from a "
                "time scaling (robokin.paths.cubic, quintic, trapezoidal)"
            )
        return None
    values = np.array(times.times if isinstance(times, TimeScaling) else as_float_array(times, "times"))
    if values.shape != (count,):
        raise ShapeError("times", values.shape, f"({count},): one instant per waypoint")
    require_finite(values, "times")
    if count > 1 and not np.all(np.diff(values) > 0.0):
        raise InputError("times must be strictly increasing")
    return values


def _time_scale(q: FloatArray, times: FloatArray, limits: FloatArray) -> float:
    """Smallest c ≥ 1 with |Δq_j| ≤ c Δt v_j on every segment (1.0 for fewer than two rows)."""
    if q.shape[0] < 2:
        return 1.0
    speed = np.abs(np.diff(q, axis=0)) / np.diff(times)[:, None]
    finite = np.isfinite(limits) & (limits > 0.0)
    if not finite.any():
        return 1.0
    ratio = float((speed[:, finite] / limits[finite]).max())
    # A little headroom so that c·Δt, once rounded, still keeps every speed within its limit.
    return max(1.0, ratio * (1.0 + _RETIME_HEADROOM)) if ratio > 1.0 else 1.0


class _Tracker:
    """Reaches one waypoint from a solved configuration by local solves and bisection."""

    def __init__(self, solver: RobustSolver, max_joint_step: float, max_subdivisions: int) -> None:
        self.solver = solver
        self.max_joint_step = max_joint_step
        self.max_depth = max_subdivisions

    def reach(self, q: FloatArray, T_from: FloatArray, T_to: FloatArray) -> tuple[IKResult, int, bool]:
        """Solve ``T_to`` continuously from ``q`` (at pose ``T_from``).

        Returns:
            ``(result, substeps, reached)``; on failure ``result`` is the best attempt.
        """
        return self._reach(q, T_from, T_to, 0)

    def _reach(
        self, q: FloatArray, T_from: FloatArray, T_to: FloatArray, depth: int
    ) -> tuple[IKResult, int, bool]:
        result = self.solver.solve(T_to, q)
        if result.success and float(np.abs(result.q - q).max()) <= self.max_joint_step:
            return result, 1, True
        if depth >= self.max_depth:
            return result, 1, False
        T_mid = _interpolate(T_from, T_to, 0.5)
        first, used_first, ok = self._reach(q, T_from, T_mid, depth + 1)
        if not ok:
            return first, used_first, False
        second, used_second, ok = self._reach(np.array(first.q), T_mid, T_to, depth + 1)
        return second, used_first + used_second, ok


def _interpolate(T_from: FloatArray, T_to: FloatArray, s: float) -> FloatArray:
    """Pose a fraction ``s`` of the way: linear in position, geodesic in orientation."""
    r0, r1 = T_from[:3, :3], T_to[:3, :3]
    out = np.eye(4)
    out[:3, :3] = r0 @ so3_exp(s * np.array(_log_rotation_single(r0.T @ r1)))
    out[:3, 3] = (1.0 - s) * T_from[:3, 3] + s * T_to[:3, 3]
    return out


def loop_closure_error(
    chain: Chain,
    q_path: ArrayLike | PathResult,
    *,
    joint_tolerance: float = 1e-6,
) -> LoopClosure:
    """Check whether a joint path that traces a closed task-space loop also closes in joint space.

    For redundant arms it generally does not (MR §6.4): the joints may end on a different
    point of the self-motion manifold of the start pose. For non-redundant arms away from
    singularities the gap is at the level of the solver tolerance.

    Args:
        chain: The chain.
        q_path: ``(K, n)`` joint path (or a :class:`PathResult`), K ≥ 2, whose first and last
            rows should reach the same pose.
        joint_tolerance: Largest joint gap counted as closed [rad or m].

    Returns:
        The joint gap (revolute joints without screw pitch modulo 2π) and the task-space gap of
        first and last rows.

    Raises:
        ShapeError, NonFiniteError: ``q_path`` is not a ``(K, n)`` finite array with K ≥ 2.
    """
    values = q_path.q if isinstance(q_path, PathResult) else vector_batch(q_path, chain.dof, "q_path")
    if values.ndim != 2 or values.shape[0] < 2:
        raise ShapeError("q_path", values.shape, f"(K, {chain.dof}) with K ≥ 2 rows")
    gap = values[-1] - values[0]
    gap = np.where(chain.periodic, np.pi - (np.pi - gap) % (2.0 * np.pi), gap)  # into (−π, π]
    poses = chain.fk(np.stack((values[0], values[-1])))
    position_gap, orientation_gap = pose_errors(poses[1], poses[0])
    largest = float(np.abs(gap).max())
    return LoopClosure(
        joint_gap=tuple(float(x) for x in gap),
        max_joint_gap=largest,
        position_gap=float(position_gap),
        orientation_gap=float(orientation_gap),
        closed=largest <= joint_tolerance,
    )
