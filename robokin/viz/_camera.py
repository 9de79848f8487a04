"""Where the camera and the floor grid go: a view that frames the robot's reach.

The robot's reach is bounded from the chain's link frames over a few configurations (the one
shown, the middle of the joint limits and some seeded samples within them), each node's origin
widened by the extent of the shapes it carries. The camera looks at the centre of that bound
from :data:`~robokin.viz._commands.CAMERA_DIRECTION`, far enough for the bounding sphere to fit
meshcat's 75° vertical field of view.
"""

from __future__ import annotations

import math

import numpy as np

from .._chain import Chain, JointType
from ..typing import FloatArray
from ._rig import Rig

__all__ = ["FIELD_OF_VIEW", "default_q", "fit_distance", "grid_transform", "reach_sphere", "sample_q"]

#: meshcat's vertical field of view [rad].
FIELD_OF_VIEW = math.radians(75.0)

#: Configurations sampled within the limits (besides the shown one and the middle of the limits).
REACH_SAMPLES = 8

#: Stand-in range of joints without finite limits: revolute ±π [rad], prismatic ± the size [m].
_OPEN_REVOLUTE = math.pi

#: meshcat's default grid: 20 m wide, 40 cells.
GRID_WIDTH = 20.0
GRID_CELLS = 40


def default_q(chain: Chain) -> FloatArray:
    """``(n,)`` joint values shown by default: 0, or the middle of the limits where 0 is outside them."""
    lower, upper = np.asarray(chain.lower, dtype=float), np.asarray(chain.upper, dtype=float)
    outside = (lower > 0.0) | (upper < 0.0)
    middle = 0.5 * (np.where(np.isfinite(lower), lower, upper) + np.where(np.isfinite(upper), upper, lower))
    return np.where(outside, middle, 0.0)


def sample_q(chain: Chain, q: FloatArray, size: float, count: int = REACH_SAMPLES) -> FloatArray:
    """``(2 + count, n)`` configurations: ``q``, the middle of the limits, ``count`` seeded samples."""
    revolute = np.array([t is JointType.REVOLUTE for t in chain.joint_types])
    span = np.where(revolute, _OPEN_REVOLUTE, size)
    lower = np.where(np.isfinite(chain.lower), chain.lower, -span)
    upper = np.where(np.isfinite(chain.upper), chain.upper, span)
    rng = np.random.default_rng(0)
    samples = rng.uniform(lower, upper, size=(count, chain.dof))
    return np.vstack([q[None], 0.5 * (lower + upper)[None], samples])


def reach_sphere(rig: Rig, q_samples: FloatArray) -> tuple[FloatArray, float]:
    """Centre ``(3,)`` and radius [m] of a sphere holding the drawn robot at every sample."""
    origins = rig.poses(q_samples)[..., :3, 3]  # (N, K, 3)
    k = origins.shape[1]
    extent = np.asarray(rig.radius, dtype=float) if len(rig.radius) == k else np.full(k, 0.05 * rig.size)
    low = (origins - extent[None, :, None]).reshape(-1, 3).min(axis=0)
    high = (origins + extent[None, :, None]).reshape(-1, 3).max(axis=0)
    centre = 0.5 * (low + high)
    radius = float((np.linalg.norm(origins - centre, axis=-1) + extent[None]).max())
    return centre, max(radius, 1e-3)


def fit_distance(radius: float, aspect: float = 4.0 / 3.0) -> float:
    """Camera distance at which a sphere of ``radius`` just fits the view (``aspect`` = width/height)."""
    vertical = 0.5 * FIELD_OF_VIEW
    horizontal = math.atan(math.tan(vertical) * min(aspect, 1.0))
    return radius / math.sin(min(vertical, horizontal))


def nice_step(length: float) -> float:
    """The largest of 1, 2, 5 × 10^k [m] not above ``length``."""
    exponent = math.floor(math.log10(length))
    base = 10.0**exponent
    return max(m * base for m in (1.0, 2.0, 5.0) if m * base <= length * (1 + 1e-12))


def grid_transform(size: float) -> FloatArray:
    """``(4, 4)`` scaling of meshcat's grid so that its cells are a round length near ``size / 5``."""
    cell = nice_step(size / 5.0)
    factor = cell * GRID_CELLS / GRID_WIDTH
    return np.diag([factor, factor, factor, 1.0])
