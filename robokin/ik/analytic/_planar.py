"""Planar arms: 2R (position task) and 3R (position and orientation), MR §6.1 and Exercise 6.1.

All axes are parallel to one direction n; the arm moves in the planes normal to n. For the 2R
arm with link lengths L1 (axis 1 to axis 2) and L2 (axis 2 to the tip), the law of cosines
gives the elbow (MR Fig. 6.1): with r the distance of the target from axis 1,

    cos β = (L1² + L2² − r²) / (2 L1 L2),   θ2 = ±(π − β),

then θ1 from the direction of the target. Here both steps are Paden–Kahan subproblems in the
joints' axis frames, which is the same computation without assuming any base frame:
subproblem 3 (turn the tip about axis 2 to distance r from axis 1) gives θ2, subproblem 1
(turn it about axis 1 onto the target) gives θ1. There are two solutions inside the annulus
|L1 − L2| < r < L1 + L2, one (flagged singular) on its boundary and none outside.

The 3R arm adds the tool angle φ = θ1 + θ2 + θ3 (each θ signed by its axis direction): the
point of axis 3 is placed by the 2R solution, and θ3 makes up the orientation.

This module matches the geometry and prepares the constants once per chain; the tree
itself is compiled (``robokin._kernels._closed_form``: ``_planar_2r``,
``_planar_3r``), on the subproblems of
``robokin._kernels._subproblems``.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ..._chain import Chain
from ..._kernels import _closed_form_codes as codes
from ...typing import FloatArray
from .._base import register_solver
from ._frames import Affine, axis_frame, const, pack
from ._geometry import AxisMatcher, IdealAxes
from ._options import AnalyticSettings
from ._solver import ClosedFormSolver
from ._subproblems import distance_constants

__all__ = ["Planar2R", "Planar3R"]

_LABELS = (("lefty",), ("righty",))


def _two_link(ideal: IdealAxes, point: FloatArray, tol: float) -> tuple[Affine, tuple[float, ...]]:
    """The 2R position step: joints about parallel axes 1, 2 moving ``point`` onto targets.

    Works in the axis frame F1 of joint 1 (z along n): subproblem 3 about axis 2 gives θ2, the
    ``+`` branch bending the elbow negatively about axis 2 from the stretched arm (MR's lefty,
    θ2 = β − π), the ``−`` branch positively (righty, θ2 = π − β); subproblem 1 about axis 1
    turns the point onto the target's direction.

    Returns:
        ``(F1, constants)`` in the layout of :func:`robokin._kernels._closed_form._two_link`.
    """
    d, p = ideal.directions, ideal.points
    f1 = axis_frame(d[0], p[0])
    f2 = axis_frame(d[1], p[1], f1.rotation[:, 0])
    f1_inv = f1.inverse()
    w = f2.inverse().const_point(point)
    a, b, k, r = distance_constants(np.array(w), np.array(f2.inverse().const_point(p[0])))
    height = f1_inv.const_point(point)[2]  # targets are projected onto the plane of motion
    return f1, (
        *f1_inv.entries(),
        *(f1_inv @ f2).entries(),
        *w,
        height,
        a,
        b,
        k,
        tol * r,
        tol * ideal.scale * ideal.scale,
    )


@register_solver
class Planar2R(ClosedFormSolver):
    """Planar 2R arm: 0, 1 or 2 solutions by the workspace annulus (MR §6.1).

    Applies to two revolute joints with parallel, distinct axes and the tip off axis 2. The
    closed form solves the tip position: the target position is projected onto the plane of
    motion, and a target off that plane by more than ``position_tolerance`` has no solution.

    * ``task="pose"`` (the default, as for every solver): a 4×4 target is the full pose. A 2R
      arm controls only its tip position, and the orientation follows from it, so of the (up
      to) two position branches only those whose orientation also meets
      ``orientation_tolerance`` are solutions; ``solve`` reports ``success=False`` with the
      nearest branch (its errors) when none does.
    * ``task="position"``: the position alone; ``orientation_error`` is then the angle to the
      target's orientation, for information, and neither success nor the filter uses it.

    Labels: ``("righty",)`` when the elbow turns positively about axis 2 from the stretched arm
    (MR's θ2 = π − β), ``("lefty",)`` when negatively. Approximate geometry is refined by a
    position-only Gauss–Newton iteration on the true chain (for either task: the orientation is
    not a 2R arm's to correct).
    """

    name: ClassVar[str] = "planar-2r"
    branches: ClassVar[tuple[tuple[str, ...], ...]] = _LABELS
    depth: ClassVar[int] = 1
    tasks: ClassVar[tuple[str, ...]] = ("pose", "position")
    position_rows: ClassVar[bool] = True

    def __init__(self, chain: Chain, ideal: IdealAxes, settings: AnalyticSettings) -> None:
        super().__init__(chain, ideal, settings)
        _, two = _two_link(ideal, ideal.home[:3, 3], settings.singularity_tolerance)
        self._compiled = (codes.PLANAR_2R, pack(two))

    @classmethod
    def _match(cls, chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> Planar2R:
        matcher.structure("RR")
        matcher.parallel([0, 1])
        matcher.distinct(0, 1)
        matcher.point_off_axis(matcher.axes.tip, 1, "the tip lies on axis 2, so joint 2 cannot move it")
        return cls(chain, matcher.finish(), settings)

    def _refine(
        self,
        T: FloatArray,
        q: FloatArray,
        ok: np.ndarray,
        singular: np.ndarray,
        refined: np.ndarray,
        iterations: np.ndarray,
    ) -> None:
        """Position-only Gauss–Newton on the true chain (the orientation is not a 2R task).

        Iterates θ ← θ + J_v⁺ (p_target − p(θ)), J_v the tip-point velocity Jacobian, until the
        step is below ``refine_eps_omega`` or ``refine_max_iterations`` is reached. The tip of a
        slightly non-planar 2R arm moves on a curved surface: a target on it is reached
        exactly by some branches, and the others converge to near misses (least-squares
        points), which are then dropped. Only when no branch reaches the target within
        ``exact_tolerance`` (a target off the surface) are the least-squares points kept, as
        the exact solver keeps the projections of targets off its plane.
        """
        s = self.settings
        for i in np.flatnonzero(ok.any(axis=1)):
            misses = {}
            for k in np.flatnonzero(ok[i]):
                theta = q[i, k].copy()
                target = T[i, :3, 3]
                used = 0
                while used < s.refine_max_iterations:
                    used += 1
                    jv = self._repair.task_jacobian(theta)
                    p = self.chain.fk(theta)[:3, 3]
                    step = np.linalg.lstsq(jv, target - p, rcond=None)[0]
                    theta = theta + step
                    if np.linalg.norm(step) <= s.refine_eps_omega:
                        break
                q[i, k] = theta
                refined[i, k] = True
                iterations[i, k] = used
                singular[i, k] = self._repair.singular_at(theta)
                misses[k] = float(np.linalg.norm(self.chain.fk(theta)[:3, 3] - target))
            if min(misses.values()) <= s.geometry.exact:
                for k, miss in misses.items():
                    if miss > s.geometry.exact:
                        ok[i, k] = False


@register_solver
class Planar3R(ClosedFormSolver):
    """Planar 3R arm: tip position in the plane and tool angle (MR §6.1, Exercise 6.1).

    Applies to three revolute joints with parallel axes, axis 2 distinct from axes 1 and 3. The
    target must be a pose reachable in the plane (rotation about the common axis direction,
    origin in the tip's plane of motion); other targets have no solution. Up to two solutions,
    labelled as for :class:`Planar2R` by the bend of joint 2 (the point of axis 3 plays the
    role of the 2R tip).
    """

    name: ClassVar[str] = "planar-3r"
    branches: ClassVar[tuple[tuple[str, ...], ...]] = _LABELS
    depth: ClassVar[int] = 1

    def __init__(self, chain: Chain, ideal: IdealAxes, settings: AnalyticSettings) -> None:
        super().__init__(chain, ideal, settings)
        d, p, home = ideal.directions, ideal.points, ideal.home
        n = d[0]
        tip = home[:3, 3]
        wrist = p[2] + n * (n @ (tip - p[2]))  # the point of axis 3 in the tip's plane
        f1, two = _two_link(ideal, wrist, settings.singularity_tolerance)
        rm = home[:3, :3]
        # In the layout :func:`robokin._kernels._closed_form._planar_3r` reads: the point of
        # axis 3 and F1's x-axis in tip axes, F1's axes, the axis signs.
        self._compiled = (
            codes.PLANAR_3R,
            pack(
                two,
                const(rm.T @ (wrist - tip)),
                const(rm.T @ f1.rotation[:, 0]),
                Affine(f1.rotation.T),
                const(np.sign(d @ n)),
            ),
        )

    @classmethod
    def _match(cls, chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> Planar3R:
        matcher.structure("RRR")
        matcher.parallel([0, 1, 2])
        matcher.distinct(0, 1)
        matcher.distinct(1, 2)
        return cls(chain, matcher.finish(), settings)
