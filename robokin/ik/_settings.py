"""Typed settings of the numerical IK solvers: frozen dataclasses validated on construction.

``Chain.ik(T, solver="robust", max_restarts=10)`` passes its keyword options to the solver, which
builds its settings from them (:class:`RobustSettings`, :class:`NewtonSettings`); a bad value
raises :class:`~robokin.InputError` (or :class:`~robokin.OptionError` for an option string) from
``__post_init__``, an unknown name :class:`~robokin.ik.UnknownOptionError`. The validators
(:func:`positive`, :func:`count`, :func:`flag`) are the one set every numerical solver uses.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .._validate import as_float_array, choice, require_finite
from ..errors import InputError
from ..typing import ArrayLike, Frame
from ._tolerances import EPS_OMEGA, EPS_V, NEWTON_MAX_ITERATIONS, ORIENTATION_TOLERANCE

__all__ = [
    "NewtonSettings",
    "RobustSettings",
    "Secondary",
    "Task",
    "count",
    "flag",
    "positive",
    "task_mask",
]

Task = Literal["pose", "position"]
"""What a target constrains: the full pose, or only the tip position."""

Secondary = Literal["rest", "center"]
"""Null-space objective of redundant chains: stay near ``q_rest``, or near the range centres."""

_TASKS: tuple[Task, Task] = ("pose", "position")
_SECONDARY: tuple[Secondary, Secondary] = ("rest", "center")
_FORMS: tuple[Frame, Frame] = ("body", "space")


def positive(value: object, name: str, *, allow_zero: bool = False) -> float:
    """``value`` as a finite float > 0 (≥ 0 with ``allow_zero``), else :class:`InputError`."""
    ok = isinstance(value, (int, float, np.floating, np.integer)) and not isinstance(value, bool)
    number = float(value) if ok else math.nan  # type: ignore[arg-type]
    if not (math.isfinite(number) and (number > 0.0 or (allow_zero and number == 0.0))):
        bound = "≥ 0" if allow_zero else "> 0"
        raise InputError(f"{name} must be a finite number {bound}; got {value!r}")
    return number


def count(value: object, name: str, minimum: int) -> int:
    """``value`` as an integer ≥ ``minimum`` (booleans refused), else :class:`InputError`."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InputError(f"{name} must be an integer ≥ {minimum}; got {value!r}")
    return int(value)


def flag(value: object, name: str) -> bool:
    """``value`` as a bool (numpy bools accepted), else :class:`InputError`."""
    if not isinstance(value, (bool, np.bool_)):
        raise InputError(f"{name} must be True or False; got {value!r}")
    return bool(value)


def task_mask(task: str, mask: ArrayLike | None) -> tuple[bool, ...]:
    """The six-row mask over (ωx, ωy, ωz, vx, vy, vz) from ``task`` or an explicit ``mask``."""
    kind = choice(task, "task", _TASKS)
    if mask is None:
        return (kind == "pose",) * 3 + (True,) * 3
    if kind != "pose":
        raise InputError("give either task='position' or a mask, not both")
    raw = np.asarray(mask)
    if raw.shape != (6,) or not (raw.dtype == bool or np.isin(raw, (0, 1)).all()):
        raise InputError(
            f"mask must be six booleans over (ωx, ωy, ωz, vx, vy, vz); got {np.asarray(mask).tolist()!r}"
        )
    out = tuple(bool(x) for x in raw)
    if not any(out):
        raise InputError("mask selects no row: at least one of (ωx, ωy, ωz, vx, vy, vz) must be True")
    return out


def _set(settings: object, name: str, value: Any) -> None:
    object.__setattr__(settings, name, value)


@dataclass(frozen=True)
class RobustSettings:
    """Settings of the robust solver (``solver="robust"``; see :class:`~robokin.ik.RobustSolver`).

    Every field is a keyword option of ``Chain.ik``/``ik_batch``/``ik_all``; values are
    validated and normalised on construction (``mask`` becomes six bools, ``q_rest`` a tuple).

    Attributes:
        position_tolerance: Success threshold on the tip position error [m], > 0; None for
            1e-6 · min(1, L) with L the chain's length scale.
        orientation_tolerance: Success threshold on the orientation error angle [rad], > 0.
        max_iterations: Iteration cap of one attempt, ≥ 1.
        max_restarts: Random restarts after the first attempt, ≥ 0.
        timeout: Wall-clock budget of one solve (or one batch) [s], > 0, or None.
        seed: Seed of the random restarts, ≥ 0.
        enforce_limits: Keep every joint within the chain's limits.
        task: ``"pose"`` or ``"position"``.
        mask: Six booleans over (ωx, ωy, ωz, vx, vy, vz) (overrides ``task``), or None.
        secondary: ``None``, ``"rest"`` or ``"center"``: null-space objective.
        q_rest: Rest posture for ``secondary="rest"`` (default q = 0), or None.
        damping: w of λ = w·E + λ_min, ≥ 0.
        min_damping: λ_min, > 0.
        max_step: Largest change of any joint per iteration [rad or m], > 0.
        stall_iterations: Iterations without 0.1 % progress before an attempt is abandoned, ≥ 1.
        all_seeds: Seeds tried by ``solve_all``, ≥ 1.
        length_scale: Length [m] dividing the position rows, > 0, or None (from the chain).
    """

    position_tolerance: float | None = None
    orientation_tolerance: float = ORIENTATION_TOLERANCE
    max_iterations: int = 100
    max_restarts: int = 100
    timeout: float | None = None
    seed: int = 0
    enforce_limits: bool = True
    task: Task = "pose"
    mask: Any = None
    secondary: Secondary | None = None
    q_rest: Any = None
    damping: float = 0.1
    min_damping: float = 1e-8
    max_step: float = 1.0
    stall_iterations: int = 5
    all_seeds: int = 16
    length_scale: float | None = None

    def __post_init__(self) -> None:
        if self.position_tolerance is not None:
            _set(self, "position_tolerance", positive(self.position_tolerance, "position_tolerance"))
        _set(self, "orientation_tolerance", positive(self.orientation_tolerance, "orientation_tolerance"))
        _set(self, "max_iterations", count(self.max_iterations, "max_iterations", 1))
        _set(self, "max_restarts", count(self.max_restarts, "max_restarts", 0))
        if self.timeout is not None:
            _set(self, "timeout", positive(self.timeout, "timeout"))
        _set(self, "seed", count(self.seed, "seed", 0))
        _set(self, "enforce_limits", flag(self.enforce_limits, "enforce_limits"))
        _set(self, "mask", task_mask(self.task, self.mask))
        if self.secondary is not None:
            _set(self, "secondary", choice(self.secondary, "secondary", _SECONDARY))
        _set(self, "damping", positive(self.damping, "damping", allow_zero=True))
        _set(self, "min_damping", positive(self.min_damping, "min_damping"))
        _set(self, "max_step", positive(self.max_step, "max_step"))
        _set(self, "stall_iterations", count(self.stall_iterations, "stall_iterations", 1))
        _set(self, "all_seeds", count(self.all_seeds, "all_seeds", 1))
        if self.length_scale is not None:
            _set(self, "length_scale", positive(self.length_scale, "length_scale"))
        if self.q_rest is not None:
            if self.secondary != "rest":
                raise InputError("q_rest is only used with secondary='rest'")
            rest = as_float_array(self.q_rest, "q_rest")
            if rest.ndim == 1:
                require_finite(rest, "q_rest")
            # A tuple of floats; any other shape is kept as an array for the solver's ShapeError.
            _set(self, "q_rest", tuple(rest.tolist()) if rest.ndim == 1 else rest)

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The option names, in field order."""
        return tuple(f.name for f in dataclasses.fields(cls))


@dataclass(frozen=True)
class NewtonSettings:
    """Settings of the book's Newton–Raphson solver (``solver="newton"``; MR §6.2).

    Attributes:
        form: ``"body"`` (Vb, Jb; MR p. 228) or ``"space"`` (Vs, Js; MR p. 229).
        eps_omega: εω, tolerance on ‖ω‖ of the error twist [rad], > 0 (book: 1e-3).
        eps_v: εv, tolerance on ‖v‖ of the error twist [m], > 0 (book: 1e-4). Not the tip's
            position error: in the space form it is the velocity of the point at the base origin.
        max_iterations: Maximum number of updates, ≥ 0 (book: 20).
        trace: Record every iteration.
        all_seeds: Starts tried by ``solve_all``, ≥ 1.
        seed: Seed of those random starts, ≥ 0.
    """

    form: Frame = "body"
    eps_omega: float = EPS_OMEGA
    eps_v: float = EPS_V
    max_iterations: int = NEWTON_MAX_ITERATIONS
    trace: bool = False
    all_seeds: int = 8
    seed: int = 0

    def __post_init__(self) -> None:
        _set(self, "form", choice(self.form, "form", _FORMS))
        for name in ("eps_omega", "eps_v"):
            value = getattr(self, name)
            real = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
            if not (real and math.isfinite(value) and value > 0.0):
                raise InputError(f"{name} must be a positive finite number; got {value!r}")
            _set(self, name, float(value))
        if isinstance(self.max_iterations, bool) or not isinstance(self.max_iterations, (int, np.integer)):
            raise InputError(f"max_iterations must be an integer; got {self.max_iterations!r}")
        if self.max_iterations < 0:
            raise InputError(f"max_iterations must be ≥ 0; got {self.max_iterations}")
        _set(self, "max_iterations", int(self.max_iterations))
        _set(self, "all_seeds", count(self.all_seeds, "all_seeds", 1))
        _set(self, "seed", count(self.seed, "seed", 0))
        _set(self, "trace", flag(self.trace, "trace"))

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The option names, in field order."""
        return tuple(f.name for f in dataclasses.fields(cls))
