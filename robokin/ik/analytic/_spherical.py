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
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from ..._chain import Chain
from .._base import register_solver
from ._frames import Affine, Target, Vec, axis_frame, const, dot, swing
from ._geometry import AxisMatcher, IdealAxes, line_distance
from ._options import AnalyticSettings
from ._solver import ClosedFormSolver, Emit
from ._subproblems import Ops, TwoAxes, distance_constants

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
    so θ6 is the angle taking e to R₅ᵀR₄ᵀR_w e.
    """

    def __init__(self, ideal: IdealAxes, tol: float) -> None:
        d, p, home = ideal.directions, ideal.points, ideal.home
        self.f4 = axis_frame(d[3], p[3], np.cross(d[3], d[4]))
        self.f5 = axis_frame(d[4], p[3], np.cross(d[4], d[5]))
        self.f6 = axis_frame(d[5], p[3], d[4])
        rm = home[:3, :3]
        self.a6_tip = const(rm.T @ d[5])
        self.e6_tip = const(rm.T @ self.f6.rotation[:, 0])
        self.sp2 = TwoAxes(self.f4, self.f5)
        self.a6_in_f5 = self.f5.inverse().const_vector(d[5])
        self.f4_to_f5 = self.f5.inverse() @ self.f4
        self.f5_to_f6 = self.f6.inverse() @ self.f5
        # θ6 reads the x, y components of R₅ᵀR₄ᵀ yb in F6: F4 → F5 in full, F5 → F6 two rows.
        self._to_f6 = (
            *(float(x) for x in self.f4_to_f5.rotation.ravel()),
            *(float(x) for x in self.f5_to_f6.rotation[:2].ravel()),
        )
        self.tol = tol

    def directions(self, target: Target) -> tuple[Vec, Vec]:
        """R_target Mᵣᵀ applied to axis 6 and to F6's x-axis (in the frame ``target`` is given in)."""
        return target.vector(self.a6_tip), target.vector(self.e6_tip)

    def solve(
        self,
        ops: Ops,
        ya: Vec,
        yb: Vec,
        ref: Sequence[tuple[Any, Any]],
        level: int,
        emit: Emit,
        head: tuple[Any, ...],
        ok: Any,
        singular: Any,
    ) -> None:
        """Emit the leaves ``head + (c4, s4, c5, s5, c6, s6)``; ``ya``, ``yb`` = R_w(axis 6, e) in F4.

        ``head`` holds the values of joints 1–3 and ``ok``, ``singular`` their flags.
        """
        tol, sp2 = self.tol, self.sp2
        prepared = sp2.setup(ops, self.a6_in_f5, ya, 1.0, tol)
        refs = (ref[3][0], ref[3][1], ref[4][0], ref[4][1])
        ref6c, ref6s = ref[5]
        a00, a01, a02, a10, a11, a12, a20, a21, a22, b00, b01, b02, b10, b11, b12 = self._to_f6
        x0, x1, x2 = yb
        for c4, s4, c5, s5, okw, singw in sp2.branches(ops, prepared, level, tol, refs):
            # y = R₅ᵀR₄ᵀ yb: turn back about axis 4, map F4 → F5, turn back about axis 5, map F5 → F6.
            w0, w1 = c4 * x0 + s4 * x1, c4 * x1 - s4 * x0
            v0 = a00 * w0 + a01 * w1 + a02 * x2
            v1 = a10 * w0 + a11 * w1 + a12 * x2
            v2 = a20 * w0 + a21 * w1 + a22 * x2
            w0, w1 = c5 * v0 + s5 * v1, c5 * v1 - s5 * v0
            c6, s6, free = ops.unit(
                b00 * w0 + b01 * w1 + b02 * v2, b10 * w0 + b11 * w1 + b12 * v2, tol, ref6c, ref6s
            )
            emit(((*head, c4, s4, c5, s5, c6, s6), ok & okw, singular | singw | free))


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
        self._w_tip = const(home[:3, :3].T @ (wrist - home[:3, 3]))
        self._f1_inv = f1.inverse()
        self._f1_to_f2 = f2.inverse() @ f1
        self._f2_to_f3 = f3.inverse() @ f2
        self._f3_to_f2 = f2.inverse() @ f3
        self._wr = _Wrist(ideal, tol)
        self._f3_to_f4 = self._wr.f4.inverse() @ f3
        self._w_in_f3 = f3.inverse().const_point(wrist)
        self._w_f2 = swing(self._f3_to_f2, np.array(self._w_in_f3), sense=1.0, point=True)  # R₃ W, in F2
        if mode == "elbow":
            # Axes 2 and 3 are parallel: R₃ᵀR₂ᵀ is one turn back by θ2 + g θ3 (g = ±1 by their
            # directions) followed by the constant map F2 → F4.
            self._g3 = float(np.sign(d[1] @ d[2]))
            self._f2_to_f4 = self._f3_to_f4 @ self._f2_to_f3
        self._tol_turn = tol * ideal.scale * ideal.scale
        if mode == "elbow":
            # θ1: (R₁ b)·u = b·(W − q₁) with b the direction of axes 2, 3 (subproblem 4).
            b = self._f1_inv.const_vector(d[1])
            self._b = b
            self._plane_d = float(d[1] @ (wrist - p[0]))
            self._tol_plane = tol * float(np.hypot(b[0], b[1])) * ideal.scale
            reference = p[1]  # θ3 is fixed by the distance from axis 2
        else:
            self._shoulder = TwoAxes(f1, f2)
            reference = p[0]  # ... or from the shoulder point, on axes 1 and 2
        a, bb, k, r = distance_constants(
            np.array(self._w_in_f3), np.array(f3.inverse().const_point(reference))
        )
        self._elbow = (a, bb, k, tol * r)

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

    def _tree(self, ops: Ops, target: Target, ref: Sequence[tuple[Any, Any]], emit: Emit) -> None:
        t1 = target.mapped(self._f1_inv)  # the targets in F1
        u = t1.point(self._w_tip)  # the target wrist centre
        ya, yb = self._wr.directions(t1)
        a, b, k, tol3 = self._elbow
        f1_to_f2, f2_to_f3, f3_to_f4 = self._f1_to_f2, self._f2_to_f3, self._f3_to_f4
        wa0, wa1, wa2, wb0, wb1, wb2, wc0, wc1, wc2 = self._w_f2
        tol_turn, wrist = self._tol_turn, self._wr.solve
        (r2c, r2s), (r3c, r3s) = ref[1], ref[2]  # unpacked once, not per call in the loops
        if self._mode == "elbow":
            bx, by, bz = self._b
            u0, u1, u2 = u
            g3, f2_to_f4 = self._g3, self._f2_to_f4
            shoulder = ops.trig(
                bx * u0 + by * u1, bx * u1 - by * u0, self._plane_d - bz * u2, self._tol_plane, *ref[0]
            )
            for c1, s1, ok1, sing1 in ops.branches(shoulder, 0):
                v0, v1, v2 = f1_to_f2.unturn_point(c1, s1, u)  # the wrist centre from axis 2, in F2
                ya1, yb1 = f1_to_f2.unturn_vectors(c1, s1, ya, yb)  # R₁ᵀ applied to R_w's columns
                elbow = ops.trig(a, b, k - 0.5 * (v0 * v0 + v1 * v1 + v2 * v2), tol3, r3c, r3s)
                for c3, s3, ok3, sing3 in ops.branches(elbow, 1):
                    c2, s2, free2 = ops.angle(
                        c3 * wa0 + s3 * wb0 + wc0, c3 * wa1 + s3 * wb1 + wc1, v0, v1, tol_turn, r2c, r2s
                    )
                    # R₃ᵀR₂ᵀ applied to R_w's columns (given in F2), then the wrist.
                    c23, s23 = c2 * c3 - g3 * s2 * s3, s2 * c3 + g3 * c2 * s3
                    ya3, yb3 = f2_to_f4.unturn_vectors(c23, s23, ya1, yb1)
                    head = (c1, s1, c2, s2, c3, s3)
                    wrist(ops, ya3, yb3, ref, 2, emit, head, ok1 & ok3, sing1 | sing3 | free2)
        else:
            elbow = ops.trig(a, b, k - 0.5 * dot(u, u), tol3, r3c, r3s)
            sp2, ref12 = self._shoulder, (*ref[0], *ref[1])
            for c3, s3, ok3, sing3 in ops.branches(elbow, 0):
                x = (c3 * wa0 + s3 * wb0 + wc0, c3 * wa1 + s3 * wb1 + wc1, c3 * wa2 + s3 * wb2 + wc2)
                prepared = sp2.setup(ops, x, u, dot(x, x), tol_turn)
                for c1, s1, c2, s2, ok1, sing1 in sp2.branches(ops, prepared, 1, tol_turn, ref12):
                    ya1, yb1 = f1_to_f2.unturn_vectors(c1, s1, ya, yb)
                    ya3, yb3 = f3_to_f4.unturn_vectors(c3, s3, *f2_to_f3.unturn_vectors(c2, s2, ya1, yb1))
                    head = (c1, s1, c2, s2, c3, s3)
                    wrist(ops, ya3, yb3, ref, 2, emit, head, ok1 & ok3, sing1 | sing3)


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
        self._f1_inv = f1.inverse()
        self._f1_to_f2 = f2.inverse() @ f1
        self._shoulder = TwoAxes(f1, f2)
        self._w_tip = const(home[:3, :3].T @ (wrist - home[:3, 3]))
        u = wrist - shoulder
        self._u = f2.inverse().const_vector(u)
        self._v = f2.inverse().const_vector(d[2])
        self._vu = float(d[2] @ u)
        self._uu = float(u @ u)
        self._wr = _Wrist(ideal, tol)
        self._f2_to_f4 = self._wr.f4.inverse() @ f2
        self._tol_len2 = tol * ideal.scale * ideal.scale

    @classmethod
    def _match(cls, chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> StanfordType:
        matcher.structure("RRPRRR")
        matcher.intersecting([0, 1], "the shoulder")
        matcher.intersecting([3, 4, 5], "the wrist centre")
        return cls(chain, matcher.finish(), settings)

    def _tree(self, ops: Ops, target: Target, ref: Sequence[tuple[Any, Any]], emit: Emit) -> None:
        t1 = target.mapped(self._f1_inv)  # the targets in F1
        y = t1.point(self._w_tip)  # the target wrist centre, from the shoulder
        ya, yb = self._wr.directions(t1)
        # ‖u + d3 v‖² = ‖y‖²: d3 = −v·u ± √((v·u)² − ‖u‖² + ‖y‖²).
        slide = ops.root(self._vu * self._vu - self._uu + dot(y, y), self._tol_len2)
        u, v, vu, tol2 = self._u, self._v, self._vu, self._tol_len2
        sp2, ref12, wrist = self._shoulder, (*ref[0], *ref[1]), self._wr.solve
        f1_to_f2, f2_to_f4 = self._f1_to_f2, self._f2_to_f4
        for m, ok3, sing3 in ops.root_branches(slide, 0):
            d3 = m - vu
            x = (u[0] + d3 * v[0], u[1] + d3 * v[1], u[2] + d3 * v[2])  # the wrist centre, in F2
            prepared = sp2.setup(ops, x, y, dot(x, x), tol2)
            for c1, s1, c2, s2, ok1, sing1 in sp2.branches(ops, prepared, 1, tol2, ref12):
                ya2, yb2 = f2_to_f4.unturn_vectors(c2, s2, *f1_to_f2.unturn_vectors(c1, s1, ya, yb))
                wrist(ops, ya2, yb2, ref, 2, emit, (c1, s1, c2, s2, d3, 0.0), ok3 & ok1, sing3 | sing1)
