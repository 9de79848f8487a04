"""Pose paths and time scalings (Lynch & Park, *Modern Robotics* §9.1–9.2).

A *path* is a sequence of poses ``X(s)``, s ∈ [0, 1]; a *time scaling* s(t), t ∈ [0, T], says how
fast it is traversed. Build a path with :func:`line` (one segment) or :func:`via` (through several
poses), optionally sampled at the path parameters of a time scaling (:func:`cubic`,
:func:`quintic`, :func:`trapezoidal`), and hand it to :func:`robokin.ik.solve_path`, which solves
it continuously and, given the times, can slow it down so that the joints' velocity limits hold.

>>> import numpy as np
>>> from robokin import paths
>>> timing = paths.quintic(2.0, 50)               # 2 s, 50 samples, zero end velocities
>>> T_end = np.eye(4); T_end[:3, 3] = [0.1, 0.0, 0.2]
>>> path = paths.line(np.eye(4), T_end, timing)    # a constant screw motion
>>> path.poses.shape, float(path.times[-1])
((50, 4, 4), 2.0)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from ._lie import _inverse, _log_rotation, _log_transform, se3_exp, so3_exp
from ._validate import as_float_array, choice, transform_batch
from .errors import InputError, ShapeError
from .typing import ArrayLike, FloatArray

__all__ = ["PosePath", "TimeScaling", "cubic", "line", "quintic", "trapezoidal", "via"]

PathKind = Literal["screw", "decoupled"]
"""How a segment interpolates: one screw motion, or a straight origin line with SO(3) rotation."""
_KINDS: tuple[PathKind, ...] = ("screw", "decoupled")


def _frozen(value: ArrayLike) -> FloatArray:
    out = np.array(value, dtype=np.float64)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class TimeScaling:
    """A time scaling s(t) of MR §9.2 sampled at K instants (arrays read-only).

    Attributes:
        times: ``(K,)`` instants from 0 to ``duration`` [s], increasing.
        s: ``(K,)`` path parameter s(t) from 0 to 1, non-decreasing.
        s_dot: ``(K,)`` ds/dt [1/s]; 0 at both ends.
        s_ddot: ``(K,)`` d²s/dt² [1/s²].
        duration: Total time T [s].
        kind: ``"cubic"``, ``"quintic"`` or ``"trapezoidal"``.
    """

    times: FloatArray
    s: FloatArray
    s_dot: FloatArray
    s_ddot: FloatArray
    duration: float
    kind: str

    def __post_init__(self) -> None:
        for name in ("times", "s", "s_dot", "s_ddot"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))

    def __len__(self) -> int:
        return int(self.times.shape[0])


@dataclass(frozen=True, eq=False)
class PosePath:
    """Poses along a path (arrays read-only).

    Attributes:
        poses: ``(K, 4, 4)`` transforms ``T_base_target``, first to last.
        s: ``(K,)`` path parameter of each pose, 0 to 1 (for :func:`via`, segment i of m spans
            [i/m, (i+1)/m]).
        times: ``(K,)`` instants [s] when the path was sampled from a :class:`TimeScaling`
            (else None); :func:`robokin.ik.solve_path` uses them to check and retime joint speeds.
        kind: ``"screw"`` or ``"decoupled"``.
    """

    poses: FloatArray
    s: FloatArray
    times: FloatArray | None
    kind: PathKind

    def __post_init__(self) -> None:
        object.__setattr__(self, "poses", _frozen(self.poses))
        object.__setattr__(self, "s", _frozen(self.s))
        if self.times is not None:
            object.__setattr__(self, "times", _frozen(self.times))

    def __len__(self) -> int:
        return int(self.poses.shape[0])


# ---------------------------------------------------------------------------- time scaling


def _duration(value: float) -> float:
    real = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    if not (real and np.isfinite(value) and value > 0):
        raise InputError(f"duration must be a positive finite number of seconds; got {value!r}")
    return float(value)


def _sample_times(duration: float, steps: int) -> tuple[float, FloatArray, FloatArray]:
    """``(T, t, τ)``: the validated duration, K instants equally spaced over it, and τ = t/T."""
    total, count = _duration(duration), _count(steps)
    t = np.linspace(0.0, total, count)
    return total, t, t / total


def _count(steps: int, what: str = "steps") -> int:
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 2:
        raise InputError(
            f"{what} must be an integer ≥ 2 (the number of samples, both ends included); got {steps!r}"
        )
    return int(steps)


def cubic(duration: float, steps: int) -> TimeScaling:
    """Third-order polynomial time scaling s = 3τ² − 2τ³, τ = t/T (MR eq. 9.7–9.9).

    Zero velocity at both ends; the peak ṡ = 3/(2T) is at the midpoint, and s̈ jumps at the ends.

    Args:
        duration: T [s], > 0.
        steps: Number K ≥ 2 of samples, equally spaced in time, both ends included.

    Returns:
        The sampled scaling.

    Raises:
        InputError: Bad ``duration`` or ``steps``.
    """
    total, t, tau = _sample_times(duration, steps)
    return TimeScaling(
        times=t,
        s=3 * tau**2 - 2 * tau**3,
        s_dot=(6 * tau - 6 * tau**2) / total,
        s_ddot=(6 - 12 * tau) / total**2,
        duration=total,
        kind="cubic",
    )


def quintic(duration: float, steps: int) -> TimeScaling:
    """Fifth-order polynomial time scaling s = 10τ³ − 15τ⁴ + 6τ⁵, τ = t/T (MR eq. 9.11).

    Zero velocity and acceleration at both ends (no jump in s̈); the peak ṡ = 15/(8T).

    Args:
        duration: T [s], > 0.
        steps: Number K ≥ 2 of samples, equally spaced in time, both ends included.

    Returns:
        The sampled scaling.

    Raises:
        InputError: Bad ``duration`` or ``steps``.
    """
    total, t, tau = _sample_times(duration, steps)
    return TimeScaling(
        times=t,
        s=10 * tau**3 - 15 * tau**4 + 6 * tau**5,
        s_dot=(30 * tau**2 - 60 * tau**3 + 30 * tau**4) / total,
        s_ddot=(60 * tau - 180 * tau**2 + 120 * tau**3) / total**2,
        duration=total,
        kind="quintic",
    )


def trapezoidal(duration: float, steps: int, *, velocity: float | None = None) -> TimeScaling:
    """Trapezoidal motion profile: constant acceleration, cruise, constant deceleration (MR §9.2.2.3).

    With cruise speed v and acceleration a = v²/(vT − 1), the ramps last v/a each
    (MR eq. 9.16–9.18 for s from 0 to 1).

    Args:
        duration: T [s], > 0.
        steps: Number K ≥ 2 of samples, equally spaced in time, both ends included.
        velocity: Cruise speed v of s [1/s], in (1/T, 2/T] (2/T: no cruise, a "bang-bang"
            profile). Default 1.5/T (each ramp a third of the time).

    Returns:
        The sampled scaling.

    Raises:
        InputError: Bad ``duration`` or ``steps``, or ``velocity`` outside (1/T, 2/T].
    """
    total, count = _duration(duration), _count(steps)
    v = 1.5 / total if velocity is None else velocity
    real = isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
    if not (real and np.isfinite(v) and 1.0 / total < v <= 2.0 / total * (1 + 1e-12)):
        raise InputError(
            f"velocity must lie in (1/T, 2/T] = ({1 / total:.6g}, {2 / total:.6g}] 1/s for duration "
            f"{total:g} s (slower never reaches s = 1, faster needs more than T to stop); got {velocity!r}"
        )
    v = min(float(v), 2.0 / total)
    a = v * v / (v * total - 1.0)
    ramp = v / a
    t = np.linspace(0.0, total, count)
    rising = t < ramp
    falling = t > total - ramp
    s = np.where(rising, 0.5 * a * t**2, v * t - 0.5 * v * v / a)
    s = np.where(falling, (2 * a * v * total - 2 * v * v - a * a * (t - total) ** 2) / (2 * a), s)
    s_dot = np.where(rising, a * t, np.where(falling, a * (total - t), v))
    s_ddot = np.where(rising, a, np.where(falling, -a, 0.0))
    s[-1], s_dot[-1], s_dot[0] = 1.0, 0.0, 0.0
    return TimeScaling(
        times=t, s=np.clip(s, 0.0, 1.0), s_dot=s_dot, s_ddot=s_ddot, duration=total, kind="trapezoidal"
    )


# ---------------------------------------------------------------------------- paths


def _parameters(steps: int | ArrayLike | TimeScaling) -> tuple[FloatArray, FloatArray | None]:
    """Path parameters (and times) from a count, an array of s values, or a time scaling."""
    if isinstance(steps, TimeScaling):
        return np.array(steps.s), np.array(steps.times)
    if isinstance(steps, (int, np.integer)) and not isinstance(steps, bool):
        return np.linspace(0.0, 1.0, _count(int(steps))), None
    if isinstance(steps, bool):
        _count(steps)
    s = as_float_array(steps, "steps")
    if s.ndim != 1 or s.shape[0] < 1:
        raise ShapeError("steps", s.shape, "a count K ≥ 2, a (K,) array of path parameters, or a TimeScaling")
    if not np.all(np.isfinite(s)) or s.min() < 0.0 or s.max() > 1.0:
        raise InputError("path parameters must be finite numbers in [0, 1]")
    return s.copy(), None


def _single(value: ArrayLike, name: str) -> FloatArray:
    t = transform_batch(value, name)
    if t.shape != (4, 4):
        raise ShapeError(name, t.shape, "(4, 4): one homogeneous transform")
    return t


def _segment(start: FloatArray, end: FloatArray, s: FloatArray, kind: PathKind) -> FloatArray:
    """Poses at parameters ``s`` ``(K,)`` between two transforms."""
    if kind == "screw":
        # X(s) = X_start exp(log(X_start⁻¹ X_end) s)  (MR eq. 9.3)
        twist = _log_transform(_inverse(start) @ end)
        return start @ se3_exp(s[:, None] * twist)
    # p(s) = p_start + s (p_end − p_start),  R(s) = R_start exp(log(R_startᵀ R_end) s)  (MR eq. 9.4-9.5)
    phi = _log_rotation(start[:3, :3].T @ end[:3, :3])
    out = np.zeros((s.shape[0], 4, 4))
    out[:, :3, :3] = start[:3, :3] @ so3_exp(s[:, None] * phi)
    out[:, :3, 3] = start[:3, 3] + s[:, None] * (end[:3, 3] - start[:3, 3])
    out[:, 3, 3] = 1.0
    return out


def line(
    T_start: ArrayLike,
    T_end: ArrayLike,
    steps: int | ArrayLike | TimeScaling,
    kind: PathKind | str = "screw",
) -> PosePath:
    """A straight path from one pose to another (MR §9.1).

    ``kind="screw"``: one constant screw motion, X(s) = X_start exp(log(X_start⁻¹X_end) s) — the
    tool frame turns about and slides along one fixed axis, so its origin follows a helix in
    general. ``kind="decoupled"``: the origin moves on the straight line between the two
    positions while the rotation follows the SO(3) geodesic R_start exp(log(R_startᵀR_end) s).

    Args:
        T_start: ``(4, 4)`` first pose.
        T_end: ``(4, 4)`` last pose.
        steps: How to sample s: a count K ≥ 2 (equally spaced), a ``(K,)`` array of values in
            [0, 1], or a :class:`TimeScaling` (then the path keeps its times).
        kind: ``"screw"`` or ``"decoupled"``.

    Returns:
        The sampled path.

    Raises:
        ShapeError, NonFiniteError, NotSE3Error: Bad poses.
        InputError: Bad ``steps``.
        OptionError: Unknown ``kind``.
    """
    form = choice(kind, "kind", _KINDS)
    start, end = _single(T_start, "T_start"), _single(T_end, "T_end")
    s, times = _parameters(steps)
    return PosePath(poses=_segment(start, end, s, form), s=s, times=times, kind=form)


def via(
    poses: ArrayLike,
    steps: int | ArrayLike | TimeScaling,
    kind: PathKind | str = "decoupled",
) -> PosePath:
    """A path through several poses, one :func:`line` segment between each consecutive pair.

    The segments share their end poses (each appears once). Each segment is sampled alike;
    with a :class:`TimeScaling` every segment starts and stops at rest, and the path's times run
    on from one segment to the next.

    Args:
        poses: ``(m + 1, 4, 4)`` poses to pass through, m ≥ 1 segments.
        steps: Samples per segment, as for :func:`line`.
        kind: ``"decoupled"`` (default) or ``"screw"``.

    Returns:
        The sampled path, ``m·(K − 1) + 1`` poses; its ``s`` runs from 0 to 1, segment i
        covering [i/m, (i + 1)/m].

    Raises:
        ShapeError: ``poses`` is not ``(m + 1, 4, 4)`` with m ≥ 1.
        NonFiniteError, NotSE3Error, InputError, OptionError: As for :func:`line`.
    """
    form = choice(kind, "kind", _KINDS)
    stack = transform_batch(poses, "poses")
    if stack.ndim != 3 or stack.shape[0] < 2:
        raise ShapeError("poses", stack.shape, "(m + 1, 4, 4) with at least two poses")
    s, times = _parameters(steps)
    if s.shape[0] < 2 or s[0] != 0.0 or s[-1] != 1.0:
        raise InputError(
            "via samples each segment from s = 0 to s = 1: the path parameters must start at 0 and end at 1"
        )
    segments = stack.shape[0] - 1
    pieces, params, clock = [], [], []
    for i in range(segments):
        first = 0 if i == 0 else 1  # do not repeat the shared pose
        pieces.append(_segment(stack[i], stack[i + 1], s[first:], form))
        params.append((i + s[first:]) / segments)
        if times is not None:
            clock.append(i * times[-1] + times[first:])
    return PosePath(
        poses=np.concatenate(pieces),
        s=np.concatenate(params),
        times=None if times is None else np.concatenate(clock),
        kind=form,
    )
