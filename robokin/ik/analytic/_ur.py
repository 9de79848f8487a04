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

This module matches the geometry and prepares the constants once per chain; the tree
itself is compiled (``robokin._kernels._closed_form``: ``_ur``), on the subproblems of
``robokin._kernels._subproblems``.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ..._chain import Chain
from ..._kernels import _closed_form_codes as codes
from .._base import register_solver
from ._frames import Affine, axis_frame, pack, swing
from ._geometry import AxisMatcher, IdealAxes
from ._options import AnalyticSettings
from ._solver import ClosedFormSolver
from ._subproblems import distance_constants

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
        f1_inv = f1.inverse()
        f3_to_f2 = f2.inverse() @ f3
        f5_to_f6 = f6.inverse() @ f5
        # 1. θ1: (R₁ b)·u = b·(P − q₁), b in F1.
        b1 = f1_inv.const_vector(b)
        tol1 = tol * float(np.hypot(b1[0], b1[1])) * ideal.scale
        # 2. θ5: (R₅ω₆)·b = a5 cos θ5 + b5 sin θ5 + k5, in F5.
        w6 = f5.inverse().const_vector(d[5])
        b5 = f5.inverse().const_vector(b)
        eq5 = (w6[0] * b5[0] + w6[1] * b5[1], w6[0] * b5[1] - w6[1] * b5[0], w6[2] * b5[2])
        tol5 = tol * float(np.hypot(eq5[0], eq5[1]))
        # 3., 4. Turned back through joint 5 into F6 (linear in cos θ5, sin θ5): b for θ6, and for
        # the planar remainder axis 4's point and F2's x-axis.
        b_f6 = swing(f5_to_f6, b5, sense=-1.0, point=False)
        p4_f6 = swing(f5_to_f6, f5.inverse().const_point(p[3]), sense=-1.0, point=False)
        e_f6 = swing(f5_to_f6, f5.inverse().const_vector(f2.rotation[:, 0]), sense=-1.0, point=False)
        w3 = np.array(f3.inverse().const_point(p[3]))
        w3_f2 = swing(f3_to_f2, w3, sense=1.0, point=True)  # axis 4's point turned by θ3, in F2
        a3, bb3, k3, r3 = distance_constants(w3, np.array(f3.inverse().const_point(p[1])))
        signs = tuple(float(np.sign(x)) for x in d[1:4] @ b)
        # In the layout :func:`robokin._kernels._closed_form._ur` reads.
        self._compiled = (
            codes.UR,
            pack(
                f1_inv,
                f2.inverse() @ f1,
                tip_inv @ f6,
                Affine(f6.rotation.T @ rm),  # (F6ᵀ Mᵣ): tip axes → F6 axes
                tip_inv.const_point(wrist),
                tip_inv.const_vector(d[5]),
                b1,
                float(b @ (wrist - p[0])),
                tol1,
                eq5,
                tol5,
                b_f6,
                p4_f6,
                e_f6,
                w3_f2,
                (a3, bb3, k3, tol * r3),
                r3,
                signs,
                tol,
                tol * ideal.scale * ideal.scale,
            ),
        )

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
