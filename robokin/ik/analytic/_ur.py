"""UR-type 6R arms: axes 2, 3, 4 parallel, axes 5 and 6 intersecting, no spherical wrist.

UR3/UR5/UR10 and similar arms (MR Example 4.5 for the UR5). Write b for the common direction of
axes 2, 3, 4 and T_e = T_target M⁻¹ = e^[S₁]θ₁ ⋯ e^[S₆]θ₆. Rotations about axes parallel to b
leave the b-component of every point and vector unchanged, which decouples the problem:

1. **θ1** (*lefty*/*righty*): the point P where axes 5 and 6 meet is fixed by joints 5 and 6,
   so e^[S₂]θ₂e^[S₃]θ₃e^[S₄]θ₄ P = e^−[S₁]θ₁ T_e P, whose b-component must stay b·P:
   subproblem 4 about axis 1.
2. **θ5** (*wrist-noflip*/*wrist-flip*): the direction ω₆ is fixed by joint 6, so
   b·(R₅ω₆) = b·(R₁ᵀ R_e ω₆): subproblem 4 about axis 5.
3. **θ6**: b is fixed by joints 2–4, so R₅R₆(R_eᵀR₁b) = b: subproblem 1 about axis 6.
4. **θ2, θ3, θ4** (*elbow-up*/*elbow-down*): what remains, e^[S₂]θ₂e^[S₃]θ₃e^[S₄]θ₄ =
   e^−[S₁]θ₁ T_e e^−[S₆]θ₆ e^−[S₅]θ₅, is a planar 3R problem: a point of axis 4 gives θ3 and θ2
   (subproblems 3 and 1), and the total turn about b gives θ4.

Up to 8 solutions. In MR's frame this is the familiar UR solution (θ1 from the wrist point's
offset W1 + W2, θ5 from the tool axis' b-component, θ6, then the planar elbow), with no frame
assumed here. Singular targets: the tool axis parallel to b (θ6 is then free and takes its
reference value) and a stretched elbow give one representative, flagged singular. Labels name
the roots (``+`` root first), measured with the chain's own axis directions.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from ..._chain import Chain
from .._base import register_solver
from ._frames import Affine, Target, Vec, axis_frame, swing, turn
from ._geometry import AxisMatcher, IdealAxes
from ._options import AnalyticSettings
from ._solver import ClosedFormSolver, Emit
from ._subproblems import Ops, distance_constants

__all__ = ["URType"]


@register_solver
class URType(ClosedFormSolver):
    """6R arms with axes 2, 3, 4 parallel and axes 5, 6 intersecting (UR3/5/10 and similar).

    Axis 1 must not be parallel to axes 2–4, nor axis 5. Up to 8 solutions labelled
    (shoulder, elbow, wrist): ``lefty``/``righty``, ``elbow-up``/``elbow-down``,
    ``wrist-noflip``/``wrist-flip``.
    """

    name: ClassVar[str] = "ur-type"
    # Levels in the order solved: shoulder (θ1), wrist (θ5), elbow (θ3).
    branches: ClassVar[tuple[tuple[str, ...], ...]] = tuple(
        (a, b, c)
        for a in ("lefty", "righty")
        for c in ("wrist-noflip", "wrist-flip")
        for b in ("elbow-up", "elbow-down")
    )

    def __init__(self, chain: Chain, ideal: IdealAxes, settings: AnalyticSettings) -> None:
        super().__init__(chain, ideal, settings)
        d, p, home = ideal.directions, ideal.points, ideal.home
        tol = settings.singularity_tolerance
        rm, pm = home[:3, :3], home[:3, 3]
        b = d[1]
        wrist = p[4]  # where axes 5 and 6 meet
        f1 = axis_frame(d[0], p[0], b)
        f2 = axis_frame(d[1], p[1])
        f3 = axis_frame(d[2], p[2], f2.rotation[:, 0])
        f5 = axis_frame(d[4], wrist, np.cross(d[4], d[5]))
        f6 = axis_frame(d[5], wrist, d[4])
        tip_inv = Affine(rm.T, -rm.T @ pm)  # base → tip coordinates at home
        self._f1 = f1
        self._f1_inv = f1.inverse()
        self._f1_to_f2 = f2.inverse() @ f1
        self._f3_to_f2 = f2.inverse() @ f3
        self._f5_to_f6 = f6.inverse() @ f5
        self._f6_to_tip = tip_inv @ f6
        self._base_to_f6 = Affine(f6.rotation.T @ rm)  # (F6ᵀ Mᵣ): tip axes → F6 axes
        self._p_tip = tip_inv.const_point(wrist)
        self._a6_tip = tip_inv.const_vector(d[5])
        # 1. θ1: (R₁ b)·u = b·(P − q₁), b in F1.
        self._b1 = self._f1_inv.const_vector(b)
        self._d1 = float(b @ (wrist - p[0]))
        self._tol1 = tol * float(np.hypot(self._b1[0], self._b1[1])) * ideal.scale
        # 2. θ5: (R₅ω₆)·b = a5 cos θ5 + b5 sin θ5 + k5, in F5.
        w6 = f5.inverse().const_vector(d[5])
        b5 = f5.inverse().const_vector(b)
        self._eq5 = (w6[0] * b5[0] + w6[1] * b5[1], w6[0] * b5[1] - w6[1] * b5[0], w6[2] * b5[2])
        self._tol5 = tol * float(np.hypot(self._eq5[0], self._eq5[1]))
        # 3., 4. Turned back through joint 5 into F6 (linear in cos θ5, sin θ5): b for θ6, and for
        # the planar remainder axis 4's point and F2's x-axis.
        self._b_f6 = swing(self._f5_to_f6, b5, sense=-1.0, point=False)
        self._p4_f6 = swing(self._f5_to_f6, f5.inverse().const_point(p[3]), sense=-1.0, point=False)
        self._e_f6 = swing(
            self._f5_to_f6, f5.inverse().const_vector(f2.rotation[:, 0]), sense=-1.0, point=False
        )
        w3 = np.array(f3.inverse().const_point(p[3]))
        self._w3_f2 = swing(self._f3_to_f2, w3, sense=1.0, point=True)  # axis 4's point turned by θ3, in F2
        a3, bb3, k3, r3 = distance_constants(w3, np.array(f3.inverse().const_point(p[1])))
        self._eq3 = (a3, bb3, k3, tol * r3)
        self._r3 = r3
        signs = d[1:4] @ b
        self._g2, self._g3, self._g4 = (float(np.sign(x)) for x in signs)
        self._tol = tol
        self._tol_turn = tol * ideal.scale * ideal.scale

    def _reach_elbow(
        self, ops: Ops, tip: Target, c1: Any, s1: Any, p4: Vec, e2: Vec, loose: Any, c6: Any, s6: Any
    ) -> tuple[Any, Any]:
        """θ6 of a singular wrist, chosen so that the elbow can reach (where ``loose``).

        With axis 6 parallel to axes 2–4 (θ5 at its double root) joints 2, 3, 4 and 6 form a
        planar 4R chain, so θ6 is free but decides where axis 4 must be: turning about axis 6
        moves that point on a circle, and ‖x(θ6)‖² = C + A cos θ6 + B sin θ6 (the distance
        from axis 2, squared). The free value (the reference) may put it out of the elbow's
        reach although other values do not; then θ6 solves ‖x‖² = 2k₃, the elbow at the middle
        of its range (the root nearer the current θ6), or comes as close as the circle allows.
        """

        def distance2(c: float, s: float) -> Any:
            x = self._f1_to_f2.unturn_pair(c1, s1, *tip.unturn_pair(c, s, p4, e2))[0]
            return x[0] * x[0] + x[1] * x[1] + x[2] * x[2]

        n0, n90, n180 = distance2(1.0, 0.0), distance2(0.0, 1.0), distance2(-1.0, 0.0)
        mid = 0.5 * (n0 + n180)
        roots = ops.trig(0.5 * (n0 - n180), n90 - mid, 2.0 * self._eq3[2] - mid, self._tol_turn, c6, s6)
        ca, sa, _, _ = ops.pick(roots, 1.0)
        cb, sb, _, _ = ops.pick(roots, -1.0)
        first = ca * c6 + sa * s6 >= cb * c6 + sb * s6
        return ops.where(loose, ops.where(first, ca, cb), c6), ops.where(loose, ops.where(first, sa, sb), s6)

    @classmethod
    def _match(cls, chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> URType:
        matcher.structure("RRRRRR")
        matcher.parallel([1, 2, 3])
        matcher.distinct(1, 2)
        matcher.distinct(2, 3)
        matcher.not_parallel(0, 1, "joint 1 must turn the plane of axes 2, 3 and 4")
        matcher.not_parallel(4, 1, "joint 5 must tilt the tool out of the plane of axes 2, 3 and 4")
        matcher.intersecting([4, 5], "the wrist point")
        return cls(chain, matcher.finish(), settings)

    def _tree(self, ops: Ops, target: Target, ref: Sequence[tuple[Any, Any]], emit: Emit) -> None:
        bx, by, bz = self._b1
        t1 = target.mapped(self._f1_inv)  # the targets in F1
        u0, u1, u2 = t1.point(self._p_tip)  # the target wrist point
        y6 = t1.vector(self._a6_tip)  # R_e ω₆
        shoulder = ops.trig(bx * u0 + by * u1, bx * u1 - by * u0, self._d1 - bz * u2, self._tol1, *ref[0])
        ga, gb, gc = bx * y6[0] + by * y6[1], bx * y6[1] - by * y6[0], bz * y6[2]
        a5, b5, k5 = self._eq5
        a3, b3, k3, tol3 = self._eq3
        r3 = self._r3
        g2, g3, g4 = self._g2, self._g3, self._g4
        tip = t1.composed(self._f6_to_tip)  # F6 at the target, in F1
        f1_to_f2, tol, tol_turn = self._f1_to_f2, self._tol, self._tol_turn
        ba0, ba1, _, bb0, bb1, _, bc0, bc1, _ = self._b_f6
        pa0, pa1, pa2, pb0, pb1, pb2, pc0, pc1, pc2 = self._p4_f6
        ea0, ea1, ea2, eb0, eb1, eb2, ec0, ec1, ec2 = self._e_f6
        wa0, wa1, _, wb0, wb1, _, wc0, wc1, _ = self._w3_f2
        # The references unpacked once (not per call in the loops).
        (r2c, r2s), (r3c, r3s), (r5c, r5s), (r6c, r6s) = ref[1], ref[2], ref[4], ref[5]
        b1, base_to_f6, tol5 = self._b1, self._base_to_f6, self._tol5
        for c1, s1, ok1, sing1 in ops.branches(shoulder, 0):
            # 2. θ5 from g = (R₁ b)·(R_e ω₆).
            wrist = ops.trig(a5, b5, c1 * ga + s1 * gb + gc - k5, tol5, r5c, r5s)
            # θ5 at its (merged) double root: the tool axis is taken as parallel to b, so θ6 is
            # free; the vectors θ6 would be read from are then rounding noise.
            aligned = ops.where(wrist[6], False, True)
            # 3. y = Mᵣ R_tᵀ R₁ b, in F6.
            y0, y1, _ = base_to_f6.vector(t1.inverse_vector(turn(c1, s1, b1)))
            for c5, s5, ok5, sing5 in ops.branches(wrist, 1):
                # R₅ᵀ b in F6 (x, y), and θ6 turning it onto y.
                c6, s6, free6 = ops.angle(
                    y0, y1, c5 * ba0 + s5 * bb0 + bc0, c5 * ba1 + s5 * bb1 + bc1, tol, r6c, r6s
                )
                if ops.some(aligned):
                    c6, s6, free6 = ops.where(aligned, r6c, c6), ops.where(aligned, r6s, s6), free6 | aligned
                # 4. e^−[S₁]θ₁ T_e e^−[S₆]θ₆ e^−[S₅]θ₅ applied to axis 4's point and to F2's x-axis.
                p4 = (c5 * pa0 + s5 * pb0 + pc0, c5 * pa1 + s5 * pb1 + pc1, c5 * pa2 + s5 * pb2 + pc2)
                e2 = (c5 * ea0 + s5 * eb0 + ec0, c5 * ea1 + s5 * eb1 + ec1, c5 * ea2 + s5 * eb2 + ec2)
                (x0, x1, x2), (f0, f1, _) = f1_to_f2.unturn_pair(c1, s1, *tip.unturn_pair(c6, s6, p4, e2))
                h = k3 - 0.5 * (x0 * x0 + x1 * x1 + x2 * x2)
                if ops.some(free6):  # a singular wrist (rare): θ6 may have to let the elbow reach
                    loose = free6 & (abs(h) > r3)
                    if ops.some(loose):
                        c6, s6 = self._reach_elbow(ops, tip, c1, s1, p4, e2, loose, c6, s6)
                        (x0, x1, x2), (f0, f1, _) = f1_to_f2.unturn_pair(
                            c1, s1, *tip.unturn_pair(c6, s6, p4, e2)
                        )
                        h = k3 - 0.5 * (x0 * x0 + x1 * x1 + x2 * x2)
                elbow = ops.trig(a3, b3, h, tol3, r3c, r3s)
                ok15, sing156 = ok1 & ok5, sing1 | sing5 | free6
                for c3, s3, ok3, sing3 in ops.branches(elbow, 2):
                    c2, s2, free2 = ops.angle(
                        c3 * wa0 + s3 * wb0 + wc0, c3 * wa1 + s3 * wb1 + wc1, x0, x1, tol_turn, r2c, r2s
                    )
                    # θ4 = g4 (φ − g2 θ2 − g3 θ3), φ the turn of F2's x-axis about b, as (cos, sin).
                    h0, h1 = f0 * c2 + g2 * f1 * s2, f1 * c2 - g2 * f0 * s2
                    c4, s4 = h0 * c3 + g3 * h1 * s3, h1 * c3 - g3 * h0 * s3
                    emit(
                        (
                            (c1, s1, c2, s2, c3, s3, c4, g4 * s4, c5, s5, c6, s6),
                            ok15 & ok3,
                            sing156 | sing3 | free2,
                        )
                    )
