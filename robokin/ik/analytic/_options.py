"""Options of the closed-form solvers, validated once when a solver is prepared for a chain."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Literal, get_args

import numpy as np

from ...errors import InputError, UnknownNameError
from .._tolerances import ORIENTATION_TOLERANCE, POSITION_TOLERANCE
from ._geometry import GeometryTolerances

__all__ = ["OPTION_DEFAULTS", "AnalyticSettings", "AnalyticTask"]

AnalyticTask = Literal["pose", "position"]
"""What a target asks for: the full pose (default) or the tip position alone."""

_TASKS: tuple[str, ...] = get_args(AnalyticTask)
# Options that are read into GeometryTolerances, by option name and field name.
_GEOMETRY = {"angle_tolerance": "angle", "distance_tolerance": "distance", "exact_tolerance": "exact"}


@dataclass(frozen=True)
class AnalyticSettings:
    """Options of the closed-form solvers (keyword arguments of ``for_chain`` and ``Chain.ik``).

    Validated on construction (:class:`~robokin.InputError` for a bad value). The defaults
    are the fields' defaults; :data:`OPTION_DEFAULTS` lists them by option name.

    Attributes:
        geometry: Tolerances of the axis relations: options ``angle_tolerance`` [rad]
            (default 1e-3), ``distance_tolerance`` [m] (1e-3 · min(1, L), L the chain's length
            scale in m) and ``exact_tolerance`` [rad or m] (1e-10; larger deviations make the
            match approximate and the answers refined).
        singularity_tolerance: Relative tolerance (default 1e-12) under which a root counts as
            near-double (an arm within about 1e-6 of the edge of its workspace, a wrist within
            1e-6 rad of aligning two axes): such solutions are flagged singular and polished by
            Newton–Raphson; roots that agree to rounding error (1e-3 of the tolerance) are
            reported once, and a free joint (exactly aligned axes) takes its reference value.
            A refined answer (approximate geometry) is flagged singular when the smallest
            singular value of the true chain's task Jacobian is below √singularity_tolerance
            times the largest.
        limit_tolerance: Slack [rad or m] (default 1e-10) allowed outside the joint limits.
        position_tolerance: Largest tip position error [m] (default 1e-6 · min(1, L)) of a
            reported solution, and the success threshold of ``solve``.
        orientation_tolerance: Largest orientation error [rad] (default 1e-6), likewise; not
            checked for ``task="position"``.
        all_equivalents: If True, ``solve_all`` also lists every 2π-equivalent of a revolute
            joint value that lies within a joint range wider than 2π (default False).
        refine_eps_omega: Newton–Raphson tolerance on ‖ω_b‖ [rad] of the book iteration that
            refines a leaf the chord-Newton refinement did not converge (1e-12; it also stops
            once the leaf meets the tolerances, and a leaf is kept only within them); on a
            planar arm, the step size at which its refinement stops.
        refine_eps_v: Its tolerance on ‖v_b‖ [m] (1e-12; for position rows on ‖Δp‖).
        refine_max_iterations: Newton steps per leaf when refining (20).
        task: ``"pose"`` (default): a 4×4 target is the full pose, for every solver, the
            planar ones included; ``"position"``: the tip position alone (only solvers whose
            closed form solves a position task accept it, the others raise
            :class:`~robokin.ik.NotApplicable`).
    """

    geometry: GeometryTolerances = field(default_factory=GeometryTolerances)
    singularity_tolerance: float = 1e-12
    limit_tolerance: float = 1e-10
    position_tolerance: float = POSITION_TOLERANCE
    orientation_tolerance: float = ORIENTATION_TOLERANCE
    all_equivalents: bool = False
    refine_eps_omega: float = 1e-12
    refine_eps_v: float = 1e-12
    refine_max_iterations: int = 20
    task: AnalyticTask = "pose"

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == "geometry":
                if not isinstance(value, GeometryTolerances):
                    raise InputError(f"geometry={value!r} must be a GeometryTolerances")
                for name, attribute in _GEOMETRY.items():
                    _check_positive(name, getattr(value, attribute))
            elif f.name == "task":
                if value not in _TASKS:
                    raise InputError(f"option task={value!r} must be one of {', '.join(map(repr, _TASKS))}")
            elif isinstance(f.default, bool):
                if not isinstance(value, bool):
                    raise InputError(f"option {f.name}={value!r} must be True or False")
            elif isinstance(f.default, int):
                if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                    raise InputError(f"option {f.name}={value!r} must be an integer ≥ 1")
            else:
                _check_positive(f.name, value)

    @classmethod
    def from_options(cls, solver: str, options: Mapping[str, Any], length: float = 1.0) -> AnalyticSettings:
        """Validate keyword options (names as in :data:`OPTION_DEFAULTS`).

        Args:
            solver: The solver's name, for messages.
            options: The keyword options.
            length: The chain's length scale L [m]. For arms shorter than 1 m the default
                ``position_tolerance`` and ``distance_tolerance`` (not values given explicitly)
                are multiplied by L, so small arms are held to the same relative accuracy.

        Raises:
            UnknownNameError: An option name is not accepted (the message lists the accepted ones).
            InputError: An option has the wrong type or a non-positive value.
        """
        values: dict[str, Any] = dict(OPTION_DEFAULTS)
        shrink = min(1.0, length) if math.isfinite(length) and length > 0.0 else 1.0
        values["position_tolerance"] *= shrink
        values["distance_tolerance"] *= shrink
        for name, value in options.items():
            if name not in OPTION_DEFAULTS:
                raise UnknownNameError(f"option of solver {solver!r}", name, OPTION_DEFAULTS)
            values[name] = _coerce(solver, name, value, OPTION_DEFAULTS[name])
        geometry = GeometryTolerances(
            **{attribute: values.pop(name) for name, attribute in _GEOMETRY.items()}
        )
        return cls(geometry=geometry, **values)


def _check_positive(name: str, value: Any) -> None:
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not (math.isfinite(value) and value > 0)
    ):
        raise InputError(f"option {name}={value!r} must be a positive finite number")


def _coerce(solver: str, name: str, value: Any, default: Any) -> Any:
    """``value`` of option ``name`` as the type of its default (InputError when it is not one)."""
    if name == "task":
        if not isinstance(value, str) or value not in _TASKS:
            raise InputError(
                f"option task={value!r} of solver {solver!r} must be one of {', '.join(map(repr, _TASKS))}"
            )
        return value
    if isinstance(default, bool):
        if not isinstance(value, (bool, np.bool_)):
            raise InputError(f"option {name}={value!r} of solver {solver!r} must be True or False")
        return bool(value)
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
            raise InputError(f"option {name}={value!r} of solver {solver!r} must be an integer ≥ 1")
        return int(value)
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not math.isfinite(number) or number <= 0.0:
        raise InputError(f"option {name}={value!r} of solver {solver!r} must be a positive finite number")
    return number


def _defaults() -> Mapping[str, Any]:
    """Every option name with its default, read off the dataclasses (never re-typed)."""
    geometry = GeometryTolerances()
    out: dict[str, Any] = {name: getattr(geometry, attribute) for name, attribute in _GEOMETRY.items()}
    for f in dataclasses.fields(AnalyticSettings):
        if f.name != "geometry":
            out[f.name] = f.default
    return MappingProxyType(out)


#: Default value of every option a closed-form solver accepts (see :class:`AnalyticSettings`).
OPTION_DEFAULTS: Mapping[str, Any] = _defaults()
