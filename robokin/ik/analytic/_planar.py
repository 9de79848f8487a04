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
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from ..._chain import Chain
from ...typing import FloatArray
from .._base import register_solver
from ._frames import Affine, Target, axis_frame, const, cs_mul
from ._geometry import AxisMatcher, IdealAxes
from ._options import AnalyticSettings
from ._solver import ClosedFormSolver, Emit
from ._subproblems import Ops, distance_constants

__all__ = ["Planar2R", "Planar3R"]

_LABELS = (("lefty",), ("righty",))


class _TwoLink:
    """The 2R position step: joints about parallel axes 1, 2 moving a point p onto targets.

    Works in the axis frame F1 of joint 1 (z along n). The ``+`` branch bends the elbow
    negatively about axis 2 from the stretched arm (MR's lefty, θ2 = β − π), the ``−`` branch
    positively (righty, θ2 = π − β).
    """

    def __init__(self, ideal: IdealAxes, point: FloatArray, tol: float) -> None:
        d, p = ideal.directions, ideal.points
        f1 = axis_frame(d[0], p[0])
        f2 = axis_frame(d[1], p[1], f1.rotation[:, 0])
        self.f1_inv = f1.inverse()
        self.f1 = f1
        self.f2_in_f1 = f1.inverse() @ f2
        w = f2.inverse().const_point(point)
        c = f2.inverse().const_point(p[0])
        self.w = w
        self.height = self.f1_inv.const_point(point)[2]
        self.a, self.b, self.k, r = distance_constants(np.array(w), np.array(c))
        self.tol_elbow = tol * r
        self.tol_turn = tol * ideal.scale * ideal.scale

    def solve(self, ops: Ops, point: tuple[Any, Any, Any], ref: Sequence[tuple[Any, Any]], emit: Any) -> None:
        """Call ``emit(c1, s1, c2, s2, ok, singular)`` per branch for base-frame points."""
        t = self.f1_inv.point(point)
        h = self.height  # project onto the plane of motion: replace t_z by the point's height
        delta2 = t[0] * t[0] + t[1] * t[1] + h * h
        elbow = ops.trig(self.a, self.b, self.k - 0.5 * delta2, self.tol_elbow, *ref[1])
        for c2, s2, ok, merged in ops.branches(elbow, 0):
            x = self.f2_in_f1.turn_point(c2, s2, self.w)
            c1, s1, free = ops.angle(x[0], x[1], t[0], t[1], self.tol_turn, *ref[0])
            emit(c1, s1, c2, s2, ok, merged | free)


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
        self._two = _TwoLink(ideal, ideal.home[:3, 3], settings.singularity_tolerance)

    @classmethod
    def _match(cls, chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> Planar2R:
        matcher.structure("RR")
        matcher.parallel([0, 1])
        matcher.distinct(0, 1)
        matcher.point_off_axis(matcher.axes.tip, 1, "the tip lies on axis 2, so joint 2 cannot move it")
        return cls(chain, matcher.finish(), settings)

    def _tree(self, ops: Ops, target: Target, ref: Sequence[tuple[Any, Any]], emit: Emit) -> None:
        def leaf(c1: Any, s1: Any, c2: Any, s2: Any, ok: Any, singular: Any) -> None:
            emit(((c1, s1, c2, s2), ok, singular))

        self._two.solve(ops, (target.p0, target.p1, target.p2), ref, leaf)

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
        self._two = _TwoLink(ideal, wrist, settings.singularity_tolerance)
        rm = home[:3, :3]
        f1 = self._two.f1
        self._wrist_tip = const(rm.T @ (wrist - tip))
        self._e_tip = const(rm.T @ f1.rotation[:, 0])  # F1's x-axis, in tip axes
        self._f1_inv = Affine(f1.rotation.T)
        self._axis_signs = const(np.sign(d @ n))

    @classmethod
    def _match(cls, chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> Planar3R:
        matcher.structure("RRR")
        matcher.parallel([0, 1, 2])
        matcher.distinct(0, 1)
        matcher.distinct(1, 2)
        return cls(chain, matcher.finish(), settings)

    def _tree(self, ops: Ops, target: Target, ref: Sequence[tuple[Any, Any]], emit: Emit) -> None:
        # φ: the turn about n of the tool, R_target Mᵣᵀ, read off F1's x-axis.
        f = self._f1_inv.vector(target.vector(self._e_tip))
        phi = (f[0], f[1])
        g1, g2, g3 = self._axis_signs

        def leaf(c1: Any, s1: Any, c2: Any, s2: Any, ok: Any, singular: Any) -> None:
            # θ3 = g3 (φ − g1 θ1 − g2 θ2), as (cos, sin).
            c, s = cs_mul(cs_mul(phi, (c1, -g1 * s1)), (c2, -g2 * s2))
            emit(((c1, s1, c2, s2, c, g3 * s), ok, singular))

        self._two.solve(ops, target.point(self._wrist_tip), ref, leaf)
