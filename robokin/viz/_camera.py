"""Where the camera and the floor grid go: a view that frames the robot's reach.

The robot's reach is bounded from the chain's link frames over a few configurations (the one
shown, the middle of the joint limits and some seeded samples within them), each node's origin
widened by the extent of the shapes it carries. The camera looks at the centre of that bound
from :data:`~robokin.viz._commands.CAMERA_DIRECTION`, just far enough for all of it to fit
meshcat's 75° vertical field of view in a 4:3 window (see :func:`fit_view`).
"""

from __future__ import annotations

import math

import numpy as np

from .._chain import Chain, JointType
from ..typing import FloatArray
from ._rig import Rig

__all__ = [
    "FIELD_OF_VIEW",
    "default_q",
    "fit_view",
    "grid_transform",
    "reach_points",
    "sample_q",
]

#: meshcat's vertical field of view [rad].
FIELD_OF_VIEW = math.radians(75.0)

#: Configurations sampled within the limits (besides the shown one and the middle of the limits).
REACH_SAMPLES = 4

#: Width / height of the view the camera is fitted to, and the margin around the fitted robot.
ASPECT = 4.0 / 3.0
MARGIN = 1.05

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


def reach_points(rig: Rig, q_samples: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``(M, 3)`` node origins at every sample and ``(M,)`` the extent of each node's shapes [m]."""
    origins = rig.poses(q_samples)[..., :3, 3]  # (N, K, 3)
    k = origins.shape[1]
    extent = np.asarray(rig.radius, dtype=float) if len(rig.radius) == k else np.full(k, 0.05 * rig.size)
    return origins.reshape(-1, 3), np.broadcast_to(extent, origins.shape[:2]).ravel()


def fit_view(
    points: FloatArray, extent: FloatArray, direction: FloatArray, aspect: float = ASPECT
) -> tuple[FloatArray, FloatArray]:
    """Camera ``(position, target)`` looking along ``-direction`` at points widened by ``extent``.

    The target is the centre of the points' bounding box; the distance is the smallest at which
    every point's ball lies within the vertical and horizontal fields of view (times
    :data:`MARGIN`), which frames the robot more tightly than its bounding sphere would.
    """
    u = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    right = np.cross(u, [0.0, 0.0, 1.0])
    right = right / np.linalg.norm(right) if np.linalg.norm(right) > 1e-9 else np.array([1.0, 0.0, 0.0])
    up = np.cross(right, u)
    low = (points - extent[:, None]).min(axis=0)
    high = (points + extent[:, None]).max(axis=0)
    centre = 0.5 * (low + high)
    rel = points - centre
    tan_v = math.tan(0.5 * FIELD_OF_VIEW)
    tan_h = tan_v * aspect
    depth = rel @ u + extent
    need = np.maximum((np.abs(rel @ right) + extent) / tan_h, (np.abs(rel @ up) + extent) / tan_v) + depth
    distance = MARGIN * max(float(need.max()), float(extent.max()) * 2.0, 1e-3)
    return centre + distance * u, centre


def nice_step(length: float) -> float:
    """The largest of 1, 2, 5 × 10^k [m] not above ``length``."""
    exponent = math.floor(math.log10(length))
    base = 10.0**exponent
    return max(m * base for m in (1.0, 2.0, 5.0) if m * base <= length * (1 + 1e-12))


def grid_transform(size: float) -> FloatArray:
    """``(4, 4)`` scaling of meshcat's grid so that its cells are a round length near ``size / 8``.

    Its 40 cells then span about 5 robot sizes: the floor around the robot, in front of the
    camera (lines that pass behind the camera are dropped by some software renderers).
    """
    cell = nice_step(size / 8.0)
    factor = cell * GRID_CELLS / GRID_WIDTH
    return np.diag([factor, factor, factor, 1.0])
