"""The tuning constants of the closed-form pipeline, each with its reason, in one place.

They are interdependent: the errors are measured *relative to the tolerances* (an error of 1
means "exactly at ``position_tolerance`` / ``orientation_tolerance``"), so with the default
tolerances of 1e-6 a relative error of 1e-6 is an absolute one of about 1e-12 m or rad. The
user-facing tolerances are options (:class:`~robokin.ik.analytic.AnalyticSettings`); these are
not, because changing one alone breaks the balance with the others.
"""

from __future__ import annotations

import math

__all__ = [
    "COINCIDENT",
    "CONTRACTION",
    "INV_SQRT2",
    "MUCH_NEARER",
    "POLISHED",
    "POLISH_STEPS",
    "RCOND",
    "SAME_LEAF",
    "SHARP",
    "TINY",
    "TRACKED",
    "TRACK_STEPS",
]

#: θ = 2 asin(‖ΔR‖_F / (2√2)) = ‖ΔR‖_F / √2 to a relative θ²/24: the small-angle shortcut.
INV_SQRT2 = 1.0 / math.sqrt(2.0)
#: A twist tolerance no step meets: one unconditional Newton–Raphson step of the book solver.
TINY = 1e-300
#: A chord-Newton step (the Jacobian of an earlier θ) must shrink a leaf's error by this factor;
#: otherwise the leaf gets the Jacobian at its current θ. A deviation δ converges as δ, δ², …
#: while the chord is good, so a weaker contraction means a large deviation or a singularity.
CONTRACTION = 1e-2
#: Local Newton–Raphson steps that polish a near-singular leaf of an exact match: a root off
#: by ~√(rounding) ≈ 1e-8 reaches rounding error in two quadratic steps; one spare.
POLISH_STEPS = 3
#: Error (relative to the tolerances) under which a refined or polished leaf counts as
#: converged: 1e-6 of the default tolerances, ~1e-12 m / rad, a few hundred ulps of a 1 m arm.
POLISHED = 1e-6
#: Leaves whose errors exceed this fraction of the tolerances (1e-10 by default) are polished:
#: exact closed-form leaves miss by ~1e-16, near-singular ones by up to ~1e-8.
SHARP = 1e-4
#: Singular values below this fraction of the largest are left out of a Newton step: near a
#: singularity the plain pseudoinverse turns a 1e-9 error into a step of radians along the
#: near-self-motion, onto another branch. The vectorised refinement inverts a square task
#: Jacobian directly when its Frobenius condition number (an upper bound of the 2-norm one) is
#: below 1/RCOND, where the truncation would keep every singular value anyway.
RCOND = 1e-6
#: Local Newton steps from the seed at a singular target (seed following in ``solve``).
TRACK_STEPS = 5
#: Error (relative to the tolerances) the followed seed must meet to be preferred to the
#: closed form's representative.
TRACKED = 1e-3
#: The followed seed must be this much nearer than the representative (squared distances: a
#: tenth of the distance), so that otherwise the free joint keeps the seed's value.
MUCH_NEARER = 0.01
#: Largest difference of two unit screws (moments relative to the arm's scale) on one line: a
#: shift of the free pair along axes this close moves the tip by under 1e-10 per radian.
COINCIDENT = 1e-10
#: Two leaves of one target whose joints agree to this [rad or m] (revolute ones modulo 2π) are
#: one solution: refined or polished leaves that converged onto the same root are listed once.
SAME_LEAF = 1e-9
