"""The orientation tolerance of closed-form answers as a Frobenius-norm bound, and back.

The leaves of the branch trees are checked on the true chain by the compiled kernels
(:mod:`robokin._kernels._closed_form`, and :mod:`robokin._kernels._refine` for the repairs),
which compare ‖R − R_target‖_F with a bound instead of taking a rotation log. This module turns
an angle tolerance into that bound (:func:`frobenius_bound`) and a norm into an angle
(:func:`rotation_angle`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...typing import FloatArray

__all__ = ["frobenius_bound", "rotation_angle"]

# ‖R − R_target‖_F = 2√2 sin(θ/2): the factor from the Frobenius norm to sin(θ/2).
_HALF_CHORD = 0.25 * math.sqrt(2.0)


def rotation_angle(frobenius: Any, *, clamp: bool = True) -> FloatArray:
    """The angle θ [rad] of Rᵀ R_target from ‖R − R_target‖_F = 2√2 sin(θ/2) (exact on [0, π]).

    ``clamp=False`` skips the guard against rounding above θ = π, for norms known to be small.
    """
    half_sine = frobenius * _HALF_CHORD
    angle: FloatArray = 2.0 * np.arcsin(np.minimum(half_sine, 1.0) if clamp else half_sine)
    return angle


def frobenius_bound(angle: float) -> float:
    """‖R − R_target‖_F at the rotation angle ``angle`` [rad], ``inf`` from π on.

    A test of the norm against this bound is the same test of the angle against ``angle``.
    """
    return 2.0 * math.sqrt(2.0) * math.sin(0.5 * angle) if angle < math.pi else math.inf
