"""Family codes, constant layouts and thresholds of :mod:`._closed_form`, importable without numba.

The solver modules build their constants when a chain is matched, which happens before any
solve (and so before numba is loaded); they read the codes from here.
"""

from __future__ import annotations

__all__ = [
    "DECOUPLED",
    "FREE",
    "HEADER",
    "MAP",
    "MERGE",
    "PLANAR_2R",
    "PLANAR_3R",
    "PUMA_ELBOW",
    "PUMA_SHOULDER",
    "P_ANGLE",
    "P_BOUNDS",
    "P_FAMILY",
    "P_FIRST",
    "P_LEAVES",
    "P_LIMITS",
    "P_MODE",
    "P_N",
    "P_PITCH",
    "P_POSE",
    "P_REACH",
    "P_REFINE",
    "P_REVOLUTE",
    "P_SHARP",
    "P_STEPS",
    "STANFORD",
    "TWO_AXES",
    "UR",
    "WRIST",
]

#: Family codes of :func:`._closed_form.solve`.
UR = 0
PUMA_ELBOW = 1
PUMA_SHOULDER = 2
STANFORD = 3
PLANAR_2R = 4
PLANAR_3R = 5
#: The decoupled 6R families on general axes (:func:`._decoupled.family_tree`).
DECOUPLED = 6
#: A packed solver (:func:`._closed_form.solve`) is one float64 array: the family's constants
#: from entry 0, then the true chain and its limits, then HEADER scalars, at these positions
#: counted from the start of the header: the family code (−1: none, the chain only), the number
#: of joints n, of leaves B, the reach factor, the offsets of G₁ (16 entries), of the Kₖ (16n), of
#: the revolute flags (n, 1.0 or 0.0), of the pitches (n) and of the limits table (6n), the
#: limits mode bits, the two sharp bounds (position [m], ‖ΔR‖_F), the factor turning
#: ‖ΔR‖_F into the reported orientation error (0: computed outside the kernel), the offset of the
#: refinement's ``params`` (``robokin._kernels._refine``, ``P_SIZE`` entries; 0 on exact geometry)
#: where the tree solves idealised axes (an approximate match: its leaves are refined before any
#: check, so the trees skip theirs), the two bounds a solution must meet (position [m],
#: ‖ΔR‖_F), and the tolerance of the single-pose kernel's check that the target is a rigid
#: transform (``robokin._validate.SE3_TOLERANCE``).
P_FAMILY = 0
P_N = 1
P_LEAVES = 2
P_REACH = 3
P_FIRST = 4
P_STEPS = 5
P_REVOLUTE = 6
P_PITCH = 7
P_LIMITS = 8
P_MODE = 9
P_SHARP = 10
P_ANGLE = 12
P_REFINE = 13
P_BOUNDS = 14
P_POSE = 16
HEADER = 17
#: Entries of one rigid map x ↦ R x + p in the constants: r00 … r22, then p0, p1, p2.
MAP = 12
#: Constants of subproblem 2 (:func:`._subproblems.two_axes`): k, 1 − k², 1/√(1 − k²), u₀, u₁, w₀, w₁.
TWO_AXES = 7
#: Constants of the spherical wrist (:func:`._closed_form._wrist`): axis 6 and F6's x-axis in tip
#: axes (3 + 3), axis 6 in F5 (3), subproblem 2 about axes 4, 5, the map F4 → F5 (9) and two rows
#: of F5 → F6 (6), the tolerance (1).
WRIST = 6 + 3 + TWO_AXES + 15 + 1
#: Fraction of the singularity tolerance under which two roots count as one double root. The
#: singularity tolerance (relative 1e-12 by default) flags roots within about 1e-6 of merging;
#: within 1e-3 of it (a relative slack of 1e-15, a few rounding errors) they are one root.
MERGE = 1e-3
#: Subproblem 1 compares ‖x‖‖y‖ (or ‖x‖) with its tolerance: the angle is free only below 1e-4
#: of it (1e-16 by default: e.g. a vector of the 1e-10 an exact match may deviate, times one of
#: the ~5e-8 a merged double root hides). Vectors that are merely short (near a singularity,
#: e.g. θ5 ≈ 1e-7 of a wrist) still fix the angle to the precision the pose needs.
FREE = 1e-4
