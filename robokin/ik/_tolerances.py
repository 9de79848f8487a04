"""The tolerances and thresholds of the IK layer, each with its reason, in one place.

Solvers take their defaults from here; tests and the analytic solvers read them from here instead
of re-typing the numbers. Lengths are in metres, angles in radians, joint values in radians
(revolute) or metres (prismatic).
"""

from __future__ import annotations

from .._lie import _SMALL_ANGLE

__all__ = [
    "EPS_OMEGA",
    "EPS_V",
    "FAR_REFERENCE",
    "HUGE_RANGE",
    "NEWTON_MAX_ITERATIONS",
    "ORIENTATION_TOLERANCE",
    "POSITION_TOLERANCE",
    "PROGRESS",
    "REFINE_STEP",
    "SAME_SOLUTION",
    "SAME_SOLUTION_NEWTON",
    "SINGULAR_RATIO",
    "SMALL_ANGLE",
    "TINY_SIN",
]

#: Default success threshold on the tip position error [m]. Far above double-precision rounding
#: for arms up to ~1e6 m; solvers tighten it to ``1e-6 · L`` for arms whose length scale L is
#: under 1 m, so that a small arm is held to the same relative accuracy.
POSITION_TOLERANCE = 1e-6
#: Default success threshold on the orientation error angle [rad].
ORIENTATION_TOLERANCE = 1e-6

#: The book's default tolerances of Newton–Raphson (MR Example 6.1) on the error *twist*: εω on
#: ‖ω‖ [rad] and εv on ‖v‖ [m]. ‖v‖ is not the tip's position error (in the space form it is the
#: velocity of the point at the base origin), so these differ in kind, not only in size, from the
#: pose tolerances above that every other solver tests.
EPS_OMEGA = 1e-3
EPS_V = 1e-4
#: The iteration cap of the book's reference code.
NEWTON_MAX_ITERATIONS = 20

#: Below this rotation angle θ [rad], θ / sin θ is evaluated by its Taylor series 1 + θ²/6
#: (the truncation error, θ⁴·7/360 < 2e-14 at 1e-3, is below rounding in the quotient). The same
#: threshold as the Lie-group layer's series branches (``robokin._lie``), taken from there.
SMALL_ANGLE: float = _SMALL_ANGLE
#: Where sin θ of a rotation error is below this and θ > π/2, the rotation axis is read from the
#: symmetric part of the rotation: the antisymmetric part, used elsewhere, vanishes at θ = π.
TINY_SIN = 1e-9

#: Two solutions of a numerical ``solve_all`` are the same when every joint agrees within this
#: [rad or m] (periodic joints modulo 2π). Numerical answers are only accurate to about the
#: success tolerances divided by the smallest singular value of the Jacobian; 1e-4 keeps answers
#: from two seeds converging to one solution (to 1e-6 m) from being listed twice.
SAME_SOLUTION = 1e-4
#: The same threshold for the book's Newton–Raphson (``solver="newton"``), whose own default
#: stopping test (εω = 1e-3 rad, εv = 1e-4 m) is looser; kept at its historical 1e-6 so that
#: ``solve_all`` of the book solver lists what it always listed.
SAME_SOLUTION_NEWTON = 1e-6

#: σ_min / σ_max of the task Jacobian below which a numerical solution is reported singular.
SINGULAR_RATIO = 1e-6

#: A relative decrease of the LM objective E smaller than this counts as no progress.
PROGRESS = 1e-3
#: Null-space refinement stops when the null-space move is below this [rad or m].
REFINE_STEP = 1e-9
#: A rest posture farther than this from the current joint values [rad or m] pulls as if it were
#: this far (steps are limited far below it anyway); keeps absurd ``q_rest`` from overflowing.
FAR_REFERENCE = 1e6

#: A prismatic joint whose admissible range is wider than this many length scales of the arm
#: "dwarfs the arm" (a mobile base, a long rail): sampling it uniformly over its range would put
#: almost every random start out of reach, so restarts sample it around the value the target
#: needs instead (see :class:`~robokin.ik._joints.JointSpace`).
HUGE_RANGE = 20.0
