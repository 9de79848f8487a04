"""Arms with a spherical wrist: PUMA-type 6R and Stanford-type RRPRRR (MR §6.1.1, §6.1.2).

When axes 4, 5, 6 meet in one point, the wrist centre W, the last three joints do not move W,
so inverse kinematics decouples (Pieper; MR §6.1):

1. **Position**: the target's wrist centre W_t = T_target M⁻¹ W depends on joints 1–3 only.
2. **Orientation**: with joints 1–3 known, R_w = R₃ᵀR₂ᵀR₁ᵀ R_target Mᵣᵀ = R₄R₅R₆ gives the wrist.

The book's PUMA derivation (MR §6.1.1), in its frame, with the wrist centre at (px, py, pz),
shoulder offset d and links a2, a3: θ1 = atan2(py, px) − atan2(d, ±√(px² + py² − d²)) (the
*lefty*/*righty* pair); θ3 from the law of cosines,
cos θ3 = (px² + py² + pz² − d² − a2² − a3²)/(2 a2 a3) (*elbow up/down*); θ2 from a difference of
atan2's; then θ4, θ5, θ6 as Euler angles of R_w, with two solutions that swap the sign of θ5
(*wrist flip*). For the Stanford arm (§6.1.2) θ1 is the same, θ2 = atan2(r, s) from the wrist
centre's reach r and height s, and the prismatic extension is d3 = √(r² + s²), one root of a
quadratic whose other root is negative.

Here the same steps are Paden–Kahan subproblems on the chain's own axes, in each joint's axis
frame, so no frame assignment is assumed and the real PUMA 560's shoulder offset d3 = 0.15005 m
and elbow offset a3 = 0.0203 m need no special case:

* PUMA-type with axes 2 ∥ 3: joints 2 and 3 keep the wrist centre in a plane normal to axis 2,
  so θ1 solves subproblem 4 (*lefty*/*righty*); the distance from axis 2 then fixes θ3
  (subproblem 3, *elbow-up*/*elbow-down*) and subproblem 1 gives θ2.
* PUMA-type with axes 1, 2 meeting at q (axes 2, 3 not parallel): the distance ‖W_t − q‖
  fixes θ3 (subproblem 3), then subproblem 2 gives θ1, θ2.
* Stanford-type (axes 1, 2 meeting at q, joint 3 prismatic): ‖W_t − q‖ fixes d3 through a
  quadratic (*extended*/*retracted*), then subproblem 2 gives θ1, θ2.
* Wrist: subproblem 2 on the direction of axis 6 gives θ4, θ5 (*wrist-noflip*/*wrist-flip*),
  subproblem 1 gives θ6.

Up to 8 solutions. Labels name the roots of these equations (``+`` root first), measured with
the chain's own axis directions: for the usual mounting they match the book's pictures, but with
a flipped joint axis the same physical pose may carry the other label.

This module matches the geometry and prepares the constants once per chain; the tree
itself is compiled (``robokin._kernels._closed_form``: ``_puma_elbow``, ``_puma_shoulder``,
``_stanford``), on the subproblems of
``robokin._kernels._subproblems``.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ..._chain import Chain
from ..._kernels import _closed_form_codes as codes
from .._base import register_solver
from ._frames import Affine, axis_frame, const, pack, swing
from ._geometry import AxisMatcher, IdealAxes, line_distance
from ._options import AnalyticSettings
from ._solver import ClosedFormSolver
from ._subproblems import distance_constants, two_axes_constants

__all__ = ["PumaType", "StanfordType"]

_SHOULDER = ("lefty", "righty")
_ELBOW = ("elbow-up", "elbow-down")
_SLIDE = ("extended", "retracted")
_WRIST = ("wrist-noflip", "wrist-flip")


def _frames(ideal: IdealAxes) -> list[Affine]:
    """Axis frames of the six joints; each x-axis is chosen from the next axis where possible."""
    d, p = ideal.directions, ideal.points
    frames = []
    for i in range(6):
        hint = np.cross(d[i], d[i + 1]) if i < 5 else d[4]
        frames.append(axis_frame(d[i], p[i], hint))
    return frames


class _Wrist:
    """Joints 4, 5, 6 about axes through the wrist centre: R₄R₅R₆ = R_w.

    Works in the axis frames F4, F5, F6 (common origin W). F6's x-axis e is normal to axis 6,
    so θ6 is the angle taking e to R₅ᵀR₄ᵀR_w e; subproblem 2 on the direction of axis 6 gives
    θ4, θ5 (*wrist-noflip*/*wrist-flip*).

    Attributes:
        f4: The axis frame of joint 4 (the trees map into it before the wrist).
        constants: The wrist's constants, in the layout of
            :func:`robokin._kernels._closed_form._wrist` (:data:`codes.WRIST` floats).
    """

    def __init__(self, ideal: IdealAxes, tol: float) -> None:
        d, p, home = ideal.directions, ideal.points, ideal.home
        self.f4 = axis_frame(d[3], p[3], np.cross(d[3], d[4]))
        f5 = axis_frame(d[4], p[3], np.cross(d[4], d[5]))
        f6 = axis_frame(d[5], p[3], d[4])
        rm = home[:3, :3]
        # θ6 reads the x, y components of R₅ᵀR₄ᵀ yb in F6: F4 → F5 in full, F5 → F6 two rows.
        self.constants = (
            *const(rm.T @ d[5]),
            *const(rm.T @ f6.rotation[:, 0]),
            *f5.inverse().const_vector(d[5]),
            *two_axes_constants(self.f4, f5),
            *(float(x) for x in (f5.inverse() @ self.f4).rotation.ravel()),
            *(float(x) for x in (f6.inverse() @ f5).rotation[:2].ravel()),
            tol,
        )


@register_solver
class PumaType(ClosedFormSolver):
    """6R arms with a spherical wrist and an elbow: PUMA 560 and similar (MR §6.1.1).

    Applies when axes 4, 5, 6 meet in a point (the wrist centre) and either axes 2 and 3 are
    parallel (with axis 1 not parallel to them; shoulder axes intersecting or offset), or axes
    1 and 2 intersect. Up to 8 solutions labelled (shoulder, elbow, wrist): ``lefty``/``righty``,
    ``elbow-up``/``elbow-down``, ``wrist-noflip``/``wrist-flip``. Singular targets (the wrist
    centre on axis 1 of an arm without shoulder offset, θ5 aligning axes 4 and 6, a stretched
    elbow) give one representative, flagged singular, with the free joint at its reference.
    """

    name: ClassVar[str] = "puma-type"
    branches: ClassVar[tuple[tuple[str, ...], ...]] = tuple(
        (a, b, c) for a in _SHOULDER for b in _ELBOW for c in _WRIST
    )

    def __init__(self, chain: Chain, ideal: IdealAxes, settings: AnalyticSettings, mode: str) -> None:
        super().__init__(chain, ideal, settings)
        d, p, home = ideal.directions, ideal.points, ideal.home
        tol = settings.singularity_tolerance
        self._mode = mode
        if mode == "shoulder":  # the elbow is solved first: it is the outer branch level
            self._labels = tuple((a, b, c) for b in _ELBOW for a in _SHOULDER for c in _WRIST)
        f1, f2, f3 = _frames(ideal)[:3]
        wrist = p[3]
        w_tip = const(home[:3, :3].T @ (wrist - home[:3, 3]))
        f1_inv = f1.inverse()
        f1_to_f2 = f2.inverse() @ f1
        f2_to_f3 = f3.inverse() @ f2
        wr = _Wrist(ideal, tol)
        f3_to_f4 = wr.f4.inverse() @ f3
        w_in_f3 = f3.inverse().const_point(wrist)
        w_f2 = swing(f2.inverse() @ f3, np.array(w_in_f3), sense=1.0, point=True)  # R₃ W, in F2
        tol_turn = tol * ideal.scale * ideal.scale
        reference = p[1] if mode == "elbow" else p[0]  # θ3 from the distance to axis 2 or to q
        a, bb, k, r = distance_constants(np.array(w_in_f3), np.array(f3.inverse().const_point(reference)))
        elbow = (a, bb, k, tol * r)
        # In the layouts :func:`robokin._kernels._closed_form._puma_elbow` / ``_puma_shoulder`` read.
        if mode == "elbow":
            # Axes 2 and 3 are parallel: R₃ᵀR₂ᵀ is one turn back by θ2 + g θ3 (g = ±1 by their
            # directions) followed by the constant map F2 → F4. θ1: (R₁ b)·u = b·(W − q₁) with b
            # the direction of axes 2, 3 (subproblem 4).
            b = f1_inv.const_vector(d[1])
            self._compiled = (
                codes.PUMA_ELBOW,
                pack(
                    f1_inv,
                    f1_to_f2,
                    f3_to_f4 @ f2_to_f3,
                    w_tip,
                    w_f2,
                    elbow,
                    b,
                    float(d[1] @ (wrist - p[0])),
                    tol * float(np.hypot(b[0], b[1])) * ideal.scale,
                    float(np.sign(d[1] @ d[2])),
                    tol_turn,
                    wr.constants,
                ),
            )
        else:  # axes 1 and 2 meet: subproblem 2 about them
            self._compiled = (
                codes.PUMA_SHOULDER,
                pack(
                    f1_inv,
                    f1_to_f2,
                    f2_to_f3,
                    f3_to_f4,
                    w_tip,
                    w_f2,
                    elbow,
                    two_axes_constants(f1, f2),
                    tol_turn,
                    wr.constants,
                ),
            )

    @classmethod
    def _match(cls, chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> PumaType:
        matcher.structure("RRRRRR")
        wrist = matcher.intersecting([3, 4, 5], "the wrist centre")
        axes, tol = matcher.axes, settings.geometry
        if axes.angle(1, 2) <= tol.angle:
            matcher.parallel([1, 2])
            matcher.distinct(1, 2)
            matcher.not_parallel(0, 1, "joint 1 must turn the plane of axes 2 and 3")
            matcher.point_off_axis(wrist, 2, "the wrist centre must not lie on axis 3")
            return cls(chain, matcher.finish(), settings, "elbow")
        gap = line_distance(axes.points[0], axes.directions[0], axes.points[1], axes.directions[1])
        if axes.angle(0, 1) > tol.angle and gap <= tol.distance:
            shoulder = matcher.intersecting([0, 1], "the shoulder")
            matcher.point_off_axis(wrist, 2, "the wrist centre must not lie on axis 3")
            matcher.point_off_axis(shoulder, 2, "the shoulder point must not lie on axis 3")
            return cls(chain, matcher.finish(), settings, "shoulder")
        raise matcher.fail(
            f"axes 2 and 3 are not parallel (angle {axes.angle(1, 2):.3g} rad > angle_tolerance "
            f"{tol.angle:g} rad) and axes 1 and 2 do not intersect (distance {gap:.3g} m, angle "
            f"{axes.angle(0, 1):.3g} rad)"
        )


@register_solver
class StanfordType(ClosedFormSolver):
    """RRPRRR arms with a spherical wrist: the Stanford arm and similar (MR §6.1.2).

    Applies when axes 1 and 2 intersect (the shoulder), joint 3 is prismatic and axes 4, 5, 6
    meet in a point. Up to 8 solutions labelled (shoulder, slide, wrist): ``lefty``/``righty``,
    ``extended``/``retracted`` (the larger and the smaller root of the quadratic in d3),
    ``wrist-noflip``/``wrist-flip``. Extensions outside the prismatic joint's range are kept
    but flagged ``within_limits=False``, so :meth:`solve` never picks one while an in-range
    solution exists.
    """

    name: ClassVar[str] = "stanford-type"
    branches: ClassVar[tuple[tuple[str, ...], ...]] = tuple(
        (a, b, c) for b in _SLIDE for a in _SHOULDER for c in _WRIST
    )

    def __init__(self, chain: Chain, ideal: IdealAxes, settings: AnalyticSettings) -> None:
        super().__init__(chain, ideal, settings)
        d, p, home = ideal.directions, ideal.points, ideal.home
        tol = settings.singularity_tolerance
        shoulder, wrist = p[0], p[3]
        f1 = axis_frame(d[0], shoulder, np.cross(d[0], d[1]))
        f2 = axis_frame(d[1], shoulder, d[2])
        u = wrist - shoulder
        wr = _Wrist(ideal, tol)
        # In the layout :func:`robokin._kernels._closed_form._stanford` reads.
        self._compiled = (
            codes.STANFORD,
            pack(
                f1.inverse(),
                f2.inverse() @ f1,
                wr.f4.inverse() @ f2,
                const(home[:3, :3].T @ (wrist - home[:3, 3])),
                f2.inverse().const_vector(u),
                f2.inverse().const_vector(d[2]),
                float(d[2] @ u),
                float(u @ u),
                tol * ideal.scale * ideal.scale,
                two_axes_constants(f1, f2),
                wr.constants,
            ),
        )

    @classmethod
    def _match(cls, chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> StanfordType:
        matcher.structure("RRPRRR")
        matcher.intersecting([0, 1], "the shoulder")
        matcher.intersecting([3, 4, 5], "the wrist centre")
        return cls(chain, matcher.finish(), settings)
