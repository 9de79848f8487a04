"""Options of the closed-form solvers, validated once when a solver is prepared for a chain."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np

from ...errors import InputError, UnknownNameError
from .._base import ORIENTATION_TOLERANCE, POSITION_TOLERANCE
from ._geometry import GeometryTolerances

__all__ = ["OPTION_DEFAULTS", "AnalyticSettings"]

#: Default value of every option a closed-form solver accepts (see :class:`AnalyticSettings`).
OPTION_DEFAULTS: Mapping[str, float | int | bool] = MappingProxyType(
    {
        "angle_tolerance": GeometryTolerances.angle,
        "distance_tolerance": GeometryTolerances.distance,
        "exact_tolerance": GeometryTolerances.exact,
        "singularity_tolerance": 1e-12,
        "limit_tolerance": 1e-10,
        "position_tolerance": POSITION_TOLERANCE,
        "orientation_tolerance": ORIENTATION_TOLERANCE,
        "all_equivalents": False,
        "refine_eps_omega": 1e-12,
        "refine_eps_v": 1e-12,
        "refine_max_iterations": 20,
    }
)


@dataclass(frozen=True)
class AnalyticSettings:
    """Options of the closed-form solvers (keyword arguments of ``for_chain`` and ``Chain.ik``).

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
            A refined answer
            (approximate geometry) is flagged singular when the smallest singular value of the
            true chain's task Jacobian is below √singularity_tolerance times the largest.
        limit_tolerance: Slack [rad or m] (default 1e-10) allowed outside the joint limits.
        position_tolerance: Largest tip position error [m] (default 1e-6 · min(1, L)) of a
            reported solution, and the success threshold of :meth:`ClosedFormSolver.solve`.
        orientation_tolerance: Largest orientation error [rad] (default 1e-6), likewise.
        all_equivalents: If True, ``solve_all`` also lists every 2π-equivalent of a revolute
            joint value that lies within a joint range wider than 2π (default False).
        refine_eps_omega: Newton–Raphson tolerance on ‖ω_b‖ [rad] when refining (1e-12).
        refine_eps_v: Newton–Raphson tolerance on ‖v_b‖ [m] when refining (1e-12).
        refine_max_iterations: Newton–Raphson iteration cap when refining (20).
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
            default = OPTION_DEFAULTS[name]
            if isinstance(default, bool):
                if not isinstance(value, (bool, np.bool_)):
                    raise InputError(f"option {name}={value!r} of solver {solver!r} must be True or False")
                values[name] = bool(value)
            elif isinstance(default, int):
                if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                    raise InputError(f"option {name}={value!r} of solver {solver!r} must be an integer ≥ 1")
                values[name] = int(value)
            else:
                try:
                    number = float(value)
                except (TypeError, ValueError):
                    number = math.nan
                if not math.isfinite(number) or number <= 0.0:
                    raise InputError(
                        f"option {name}={value!r} of solver {solver!r} must be a positive finite number"
                    )
                values[name] = number
        geometry = GeometryTolerances(
            angle=values.pop("angle_tolerance"),
            distance=values.pop("distance_tolerance"),
            exact=values.pop("exact_tolerance"),
        )
        return cls(geometry=geometry, **values)
