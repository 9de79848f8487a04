"""Decoupled 6R families on general axes: a spherical wrist or a spherical shoulder (IK-Geo).

When three consecutive axes meet in a point, inverse kinematics splits into a position problem
for the other three joints and an orientation problem for the three that meet (Pieper). The
bundled PUMA- and Stanford-type solvers need extra structure in the positioning joints (axes 2
and 3 parallel, or axes 1 and 2 meeting); here the three positioning axes are arbitrary lines,
and the position problem is IK-Geo's subproblem 5 (three circles, up to four roots; Elias & Wen,
"Unified robot inverse kinematics using subproblem decomposition"):

* :class:`SphericalWrist` — axes 4, 5, 6 meet at W. Joints 4–6 do not move W, so
  e^[S₁]θ1 e^[S₂]θ2 e^[S₃]θ3 W = T M⁻¹ W (subproblem 5), then R₄R₅R₆ = (R₁R₂R₃)ᵀ R_T R_Mᵀ
  (subproblem 2 on axis 6's direction, subproblem 1 for θ6).
* :class:`SphericalShoulder` — axes 1, 2, 3 meet at S. Joints 1–3 do not move S, so
  e^[S₄]θ4 e^[S₅]θ5 e^[S₆]θ6 (M T⁻¹ S) = S (subproblem 5), then R₁R₂R₃ = R_T R_Mᵀ (R₄R₅R₆)ᵀ.
  With one joint locked this family solves 7-DOF arms such as the Panda, the xArm7 and the WAM
  (joints 1–3 meet at the shoulder; see :mod:`._redundant`).

Up to 8 solutions, labelled ``("position-i", "wrist-noflip" | "wrist-flip")`` where i numbers
the roots of subproblem 5 in order of their first angle (the labels are stable for one
target, not along a path: roots are not continued). A double root (a tangency of the circles)
and a free angle (axes aligned) are flagged singular, the free joint taking its reference.

The tree is one compiled kernel (:func:`robokin._kernels._decoupled.family_tree`, on the
subproblems of :mod:`robokin._kernels._subproblems`), run by the closed-form kernels of the
bundled families (:mod:`robokin._kernels._closed_form`, family code ``DECOUPLED``), which also
wrap every leaf into the limits and check it on the true chain, for one target (one kernel call
with the pick of the nearest solution) or a batch.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from ..._chain import Chain
from ..._kernels import _closed_form_codes as codes
from ...typing import FloatArray
from .._base import NotApplicable, register_solver
from ._geometry import AxisMatcher, IdealAxes
from ._options import AnalyticSettings
from ._pipeline import frozen
from ._solver import ClosedFormSolver

__all__ = ["SphericalShoulder", "SphericalWrist", "pack_solver", "self_test"]

_WRIST = ("wrist-noflip", "wrist-flip")
_BRANCHES = tuple((f"position-{r + 1}", w) for r in range(4) for w in _WRIST)
# Random configurations a new solver must solve at construction (the degenerate-geometry check).
_SELF_TEST = 6


def pack_solver(geometry: FloatArray, fk: tuple[Any, ...], limits: Any, sharp: FloatArray) -> FloatArray:
    """One float array: a tree's geometry, the true chain, its limits and the sharp bounds.

    The order of :func:`robokin._kernels._decoupled.pack_layout` (the SEW-angle solver's kernel
    reads it): geometry, G₁ ``(4, 4)``, Kₖ
    ``(n, 4, 4)``, revolute flags (0/1), pitches, the limits' wrap table ``(6, n)``, its mode,
    the two sharp bounds.
    """
    first, steps, revolute, pitch = fk
    parts = (
        geometry,
        np.ravel(first),
        np.ravel(steps),
        np.asarray(revolute, dtype=np.float64),
        np.ravel(pitch),
        np.ravel(limits.table),
        (float(limits.mode),),
        np.ravel(sharp),
    )
    return np.ascontiguousarray(np.concatenate([np.asarray(p, dtype=np.float64).ravel() for p in parts]))


def self_test(solver: ClosedFormSolver, samples: int = _SELF_TEST, allowed: int = 1) -> None:
    """Refuse geometry a solver's subproblems degenerate on: solve random poses, find their q.

    Raises:
        NotApplicable: More than ``allowed`` of ``samples`` random configurations are not recovered.
    """
    rng = np.random.default_rng(7)
    q = rng.uniform(-np.pi, np.pi, (samples, solver.chain.dof))
    T = np.asarray(solver.chain.fk(q), dtype=np.float64)
    found = solver._block(T, None)
    missed = 0
    for i in range(samples):
        rows = found.q[i][found.ok[i]]
        gap = np.abs((rows - q[i] + np.pi) % (2.0 * np.pi) - np.pi).max(axis=1) if len(rows) else [np.inf]
        missed += bool(np.min(gap) > 1e-6)
    if missed > allowed:
        raise NotApplicable(
            solver.name,
            f"the subproblems degenerate on these axes ({missed} of {samples} random poses not recovered)",
        )


class _Decoupled(ClosedFormSolver):
    """Three axes meeting in a point at one end, three general axes at the other."""

    branches: ClassVar[tuple[tuple[str, ...], ...]] = _BRANCHES
    depth: ClassVar[int] = 3
    #: 0-based joints of the meeting axes, and of the positioning ones.
    _meeting: ClassVar[tuple[int, int, int]]
    _moving: ClassVar[tuple[int, int, int]]
    _what: ClassVar[str]

    def __init__(
        self, chain: Chain, ideal: IdealAxes, settings: AnalyticSettings, centre: FloatArray
    ) -> None:
        super().__init__(chain, ideal, settings)
        scale = float(ideal.scale)
        row = scale if scale > 0.0 else 1.0
        # On idealised axes a decoupled equation out of reach by up to the pipeline's widening
        # (the relative deviation amplified, as the other families accept) still gives a seed.
        miss = self._reach * settings.singularity_tolerance * row if self.approximate else 0.0
        # The arm as robokin._kernels._decoupled.tree reads it. The residual [m] of subproblem
        # 5's equations under which a root counts (the final check against the true chain
        # decides) is well above rounding, far below any real miss.
        self._geometry = frozen(
            np.concatenate(
                (
                    np.ravel(ideal.directions),
                    np.ravel(ideal.points),
                    np.ravel(ideal.home),
                    np.ravel(centre),
                    (1.0 if self._meeting[0] == 0 else 0.0, row, 1e-8 * row, miss),
                )
            ).astype(np.float64)
        )
        # The tree runs in the closed-form kernels (robokin._kernels._closed_form, which wrap and
        # check its leaves on the true chain): one compiled call per pose or batch.
        self._compiled = (codes.DECOUPLED, self._geometry)

    @classmethod
    def _build(cls, chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> Any:
        matcher.structure("RRRRRR")
        centre = matcher.intersecting(list(cls._meeting), cls._what)
        # Two parallel positioning axes are fine (subproblem 5 then has one rank-deficient block:
        # a humanoid leg's hip, knee and ankle pitch); three cannot place a point in space.
        matcher.not_all_parallel(cls._moving, "they cannot place the meeting point in space")
        a, b, c = cls._moving
        for pair in ((a, b), (b, c)):
            if matcher.axes.angle(*pair) <= matcher.tol.angle:
                # Nearly parallel: solved as parallel (a nearly singular block of subproblem 5
                # loses roots), then refined on the true chain like any approximate geometry.
                matcher.parallel(pair)
        solver = cls(chain, matcher.finish(), settings, centre)
        self_test(solver)
        return solver


@register_solver
class SphericalWrist(_Decoupled):
    """6R arms whose last three axes meet in a point, on any first three axes (IK-Geo).

    Covers what the PUMA-type solver leaves out: positioning axes without parallel or
    intersecting pairs (offset shoulders and elbows). Up to 8 solutions.
    """

    name: ClassVar[str] = "spherical-wrist"
    auto: ClassVar[bool] = False  # auto takes it for ik on exact geometry only (auto_exact):
    auto_exact: ClassVar[bool] = True  # approximate, the refinement is ~6x the numerical solver
    auto_all: ClassVar[bool] = True  # for every solution (ik_all) auto takes this closed form
    _meeting = (3, 4, 5)
    _moving = (0, 1, 2)
    _what = "the wrist centre"

    @classmethod
    def _match(cls, chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> SphericalWrist:
        solver: SphericalWrist = cls._build(chain, matcher, settings)
        return solver


@register_solver
class SphericalShoulder(_Decoupled):
    """6R arms whose first three axes meet in a point, on any last three axes (IK-Geo).

    The mirror of :class:`SphericalWrist`: the shoulder point S is fixed by joints 1–3, so
    joints 4–6 must carry M T⁻¹ S back to S. Up to 8 solutions.
    """

    name: ClassVar[str] = "spherical-shoulder"
    auto: ClassVar[bool] = False  # auto takes it for ik on exact geometry only (auto_exact):
    auto_exact: ClassVar[bool] = True  # approximate, the refinement is ~6x the numerical solver
    auto_all: ClassVar[bool] = True  # for every solution (ik_all) auto takes this closed form
    _meeting = (0, 1, 2)
    _moving = (3, 4, 5)
    _what = "the shoulder point"

    @classmethod
    def _match(cls, chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> SphericalShoulder:
        solver: SphericalShoulder = cls._build(chain, matcher, settings)
        return solver
