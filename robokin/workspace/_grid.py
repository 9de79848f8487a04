"""The voxel grid over an arm's reach and the orientation sets sampled in every voxel."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._chain import Chain, JointType
from .._validate import as_float_array, require_finite, rotation_batch
from ..errors import InputError, ShapeError
from ..typing import ArrayLike, FloatArray

__all__ = [
    "VoxelGrid",
    "approach_orientations",
    "capability_orientations",
    "reach_sphere",
    "so3_grid",
]

# ψ of the super-Fibonacci spiral: the real root of ψ⁴ = ψ + 4 (Alexa, CVPR 2022).
_PSI = 1.533751168755204288118041
_PHI = math.sqrt(2.0)


@dataclass(frozen=True)
class VoxelGrid:
    """A regular grid of cubic voxels, given by the centre of its first voxel.

    Voxel ``(i, j, k)`` has centre ``lower + (i, j, k) · resolution``; flat voxel numbers run in
    C order over ``(i, j, k)`` (``k`` fastest).

    Attributes:
        lower: ``(3,)`` centre of voxel (0, 0, 0) [m], in the base frame.
        resolution: Edge length of a voxel [m].
        shape: Number of voxels along x, y, z.
    """

    lower: tuple[float, float, float]
    resolution: float
    shape: tuple[int, int, int]

    @classmethod
    def from_bounds(cls, bounds: ArrayLike, resolution: float) -> VoxelGrid:
        """The grid of voxels of edge ``resolution`` centred in a box.

        Along each axis the box holds ``max(1, ceil(extent / resolution))`` voxels placed
        symmetrically about the box's centre (an axis of zero extent gives one layer at that
        coordinate, e.g. the plane of a planar arm).

        Args:
            bounds: ``(3, 2)`` rows ``(min, max)`` of x, y, z [m].
            resolution: Voxel edge [m], > 0.

        Raises:
            ShapeError, NonFiniteError: ``bounds`` is not ``(3, 2)`` finite numbers.
            InputError: ``min > max`` on an axis, or a bad resolution.
        """
        step = _resolution(resolution)
        box = as_float_array(bounds, "bounds")
        if box.shape != (3, 2):
            raise ShapeError("bounds", box.shape, "(3, 2): rows (min, max) of x, y, z in metres")
        require_finite(box, "bounds")
        if (box[:, 0] > box[:, 1]).any():
            raise InputError(f"bounds must have min <= max on every axis; got {box.tolist()}")
        extent = box[:, 1] - box[:, 0]
        counts = np.maximum(1, np.ceil(extent / step - 1e-9)).astype(int)
        centre = 0.5 * (box[:, 0] + box[:, 1])
        lower = centre - 0.5 * (counts - 1) * step
        return cls(_triple(lower), step, (int(counts[0]), int(counts[1]), int(counts[2])))

    @property
    def count(self) -> int:
        """Number of voxels."""
        return int(np.prod(self.shape))

    def centers(self, start: int = 0, stop: int | None = None) -> FloatArray:
        """``(stop − start, 3)`` centres [m] of the voxels numbered ``start`` to ``stop − 1``."""
        end = self.count if stop is None else stop
        ijk = np.stack(np.unravel_index(np.arange(start, end), self.shape), axis=-1)
        return np.asarray(self.lower) + ijk * self.resolution

    def locate(self, points: FloatArray) -> tuple[np.ndarray, np.ndarray]:
        """Flat voxel number of each point and whether it lies in the grid.

        Args:
            points: ``(N, 3)`` positions [m].

        Returns:
            ``(index (N,) int, inside (N,) bool)``; ``index`` is 0 where ``inside`` is False.
        """
        ijk = np.floor((points - np.asarray(self.lower)) / self.resolution + 0.5).astype(np.int64)
        shape = np.asarray(self.shape)
        inside = ((ijk >= 0) & (ijk < shape)).all(axis=-1)
        ijk = np.where(inside[:, None], ijk, 0)
        flat = np.ravel_multi_index(tuple(ijk.T), self.shape)
        return np.asarray(flat, dtype=np.int64), inside


def _resolution(value: float) -> float:
    try:
        step = float(value)
    except (TypeError, ValueError):
        raise InputError(f"resolution must be a positive number of metres; got {value!r}") from None
    if not math.isfinite(step) or step <= 0.0:
        raise InputError(f"resolution must be a positive number of metres; got {value!r}")
    return step


def _triple(values: FloatArray) -> tuple[float, float, float]:
    return (float(values[0]), float(values[1]), float(values[2]))


def reach_sphere(chain: Chain) -> tuple[FloatArray, float]:
    """A ball that holds every position the tip can reach: its centre and radius (cached per chain).

    Take a point a_k on the axis of each revolute joint k, fixed in the link before it. Joint
    k turns everything after it about a line through a_k, so the distance between a_k and
    a_(k+1) (and from the last one to the tip) never changes; a prismatic joint changes it by
    at most the joint's travel. By the triangle inequality the tip stays within
    Σ ‖a_(k+1) − a_k‖ + ‖tip − a_m‖ (+ the prismatic travels) of a_1, a point fixed in the
    base. The points are slid along their axes (at q = 0) to make the sum small, a convex
    problem solved numerically; any choice gives a true bound.

    Returns:
        ``((3,) centre [m], radius [m])``.

    Raises:
        InputError: A prismatic joint has an unbounded range, or a prismatic joint follows
            another joint (mimic): give ``bounds`` instead.
    """
    centre, radius = chain._cached("workspace.reach_sphere", lambda: _reach_sphere(chain))
    return np.array(centre), float(radius)


def _reach_sphere(chain: Chain) -> tuple[FloatArray, float]:
    """Compute :func:`reach_sphere` (uncached)."""
    from scipy.optimize import minimize

    q0 = np.clip(np.zeros(chain.dof), chain.lower, chain.upper)
    frames = chain.joint_frames(q0)
    origins, axes = frames[:, :3, 3], frames[:, :3, 2]
    tip = chain.fk(q0)[:3, 3]
    kinds = chain.joint_types
    revolute = np.array([t is JointType.REVOLUTE for t in kinds])
    travel = 0.0
    if not revolute.all():
        if len(kinds) != chain.dof:
            raise InputError(
                "the reach of a chain with prismatic and mimic joints is not bounded here: give "
                "bounds=[[xmin, xmax], [ymin, ymax], [zmin, zmax]]"
            )
        for j in np.flatnonzero(~revolute):
            t = max(abs(chain.lower[j]), abs(chain.upper[j]))
            if not math.isfinite(t):
                raise InputError(
                    f"joint {chain.joint_names[j]!r} is prismatic with an unbounded range, so the "
                    "reach is unbounded: give bounds=[[xmin, xmax], [ymin, ymax], [zmin, zmax]]"
                )
            travel += float(t)
    free = np.flatnonzero(revolute)

    def pivots(t: FloatArray) -> FloatArray:
        points = origins.copy()
        points[free] += t[:, None] * axes[free]
        return points

    def length(t: FloatArray) -> float:
        points = np.vstack((pivots(t), tip[None]))
        return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())

    best = np.zeros(free.size)
    if free.size:
        found = minimize(length, best, method="Powell", options={"xtol": 1e-6, "ftol": 1e-10, "maxfev": 4000})
        if length(found.x) < length(best):
            best = found.x
    centre = pivots(best)[0]
    return centre, length(best) + travel


def so3_grid(count: int) -> FloatArray:
    """``count`` rotations spread evenly over SO(3): the super-Fibonacci spiral.

    Rotation i (i = 0 … N − 1) is the unit quaternion ``(x, y, z, w) = (r sin α, r cos α,
    R sin β, R cos β)`` with ``s = i + ½``, ``r = √(s/N)``, ``R = √(1 − s/N)``,
    ``α = 2πs/√2`` and ``β = 2πs/ψ``, ψ the real root of ψ⁴ = ψ + 4 (M. Alexa, *Super-Fibonacci
    Spirals: Fast, Low-Discrepancy Sampling of SO(3)*, CVPR 2022). The set is deterministic,
    low-discrepancy for every N (no power-of-two sizes as for Hopf-fibration grids), and
    rotation 0 is not the identity.

    Args:
        count: Number of rotations N ≥ 1.

    Returns:
        ``(N, 3, 3)`` rotation matrices.
    """
    n = _count(count, "orientations")
    s = np.arange(n) + 0.5
    r = np.sqrt(s / n)
    big = np.sqrt(1.0 - s / n)
    alpha = 2.0 * np.pi * s / _PHI
    beta = 2.0 * np.pi * s / _PSI
    x, y = r * np.sin(alpha), r * np.cos(alpha)
    z, w = big * np.sin(beta), big * np.cos(beta)
    return _quaternion_matrices(w, x, y, z)


def _quaternion_matrices(w: FloatArray, x: FloatArray, y: FloatArray, z: FloatArray) -> FloatArray:
    out = np.empty((w.shape[0], 3, 3))
    out[:, 0, 0] = 1 - 2 * (y * y + z * z)
    out[:, 0, 1] = 2 * (x * y - z * w)
    out[:, 0, 2] = 2 * (x * z + y * w)
    out[:, 1, 0] = 2 * (x * y + z * w)
    out[:, 1, 1] = 1 - 2 * (x * x + z * z)
    out[:, 1, 2] = 2 * (y * z - x * w)
    out[:, 2, 0] = 2 * (x * z - y * w)
    out[:, 2, 1] = 2 * (y * z + x * w)
    out[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return out


def _count(value: int, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InputError(f"{name} must be a positive integer; got {value!r}")
    return int(value)


def _unit(value: ArrayLike, name: str) -> FloatArray:
    v = as_float_array(value, name)
    if v.shape != (3,):
        raise ShapeError(name, v.shape, "(3,): a direction")
    require_finite(v, name)
    norm = float(np.linalg.norm(v))
    if norm < 1e-12:
        raise InputError(f"{name} must be a nonzero direction; got {v.tolist()}")
    return v / norm


def _frame_with_axis(directions: FloatArray, tool_axis: FloatArray) -> FloatArray:
    """``(N, 3, 3)`` rotations R with ``R @ tool_axis = directions[i]`` (a fixed, smooth choice)."""

    # Build an orthonormal frame (d, u, w) for each direction, and one (t, a, b) for the tool
    # axis; R maps the second onto the first.
    def frames(d: FloatArray) -> FloatArray:
        helper = np.where(np.abs(d[:, :1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        u = np.cross(d, helper)
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        w = np.cross(d, u)
        return np.stack((d, u, w), axis=-1)

    target = frames(directions)
    source = frames(tool_axis[None])[0]
    return np.asarray(target @ source.T)


def _rolls(axis: FloatArray, count: int) -> FloatArray:
    """``(count, 3, 3)`` rotations by 2πk/count about the unit ``axis`` (Rodrigues)."""
    angles = 2.0 * np.pi * np.arange(count) / count
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    return np.asarray(np.eye(3) + s * k + (1.0 - c) * (k @ k))


def approach_orientations(
    approach: ArrayLike, count: int, tool_axis: ArrayLike = (0.0, 0.0, 1.0)
) -> FloatArray:
    """Rotations that point the tool axis along ``approach``, turned evenly about it.

    For maps of one kind of grasp, such as top-down picks (``approach=(0, 0, -1)``): rotation
    k turns the tool by 2πk/N about its own axis.

    Args:
        approach: ``(3,)`` direction of the tool axis in the base frame.
        count: Number N of turns about the tool axis.
        tool_axis: ``(3,)`` the tool axis in the tip frame (default z).

    Returns:
        ``(N, 3, 3)`` rotations ``R_base_tip``.
    """
    d = _unit(approach, "approach")
    t = _unit(tool_axis, "tool_axis")
    base = _frame_with_axis(d[None], t)[0]
    return np.asarray(base @ _rolls(t, _count(count, "count")))


def capability_orientations(
    directions: int, rolls: int = 1, tool_axis: ArrayLike = (0.0, 0.0, 1.0)
) -> FloatArray:
    """Orientations of a capability map (Zacharias, Borst and Hirzinger, IROS 2007).

    The tool axis points at the voxel from ``directions`` points spread evenly on a sphere
    around it (a Fibonacci lattice), so that the map records from which directions each
    voxel can be approached; each direction is taken with ``rolls`` turns about the tool
    axis. Row ``d · rolls + r`` is direction d, roll r.

    Args:
        directions: Number of approach directions on the sphere (≥ 1).
        rolls: Turns about the tool axis per direction (≥ 1).
        tool_axis: ``(3,)`` the tool axis in the tip frame (default z).

    Returns:
        ``(directions · rolls, 3, 3)`` rotations ``R_base_tip``.
    """
    n = _count(directions, "directions")
    t = _unit(tool_axis, "tool_axis")
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    ring = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    golden = np.pi * (3.0 - math.sqrt(5.0))
    points = np.stack((ring * np.cos(golden * i), ring * np.sin(golden * i), z), axis=-1)
    # The tool approaches the centre from the sphere point: the tool axis is −point.
    base = _frame_with_axis(-points, t)
    spins = _rolls(t, _count(rolls, "rolls"))
    return np.asarray((base[:, None] @ spins[None]).reshape(-1, 3, 3))


def as_orientations(orientations: int | ArrayLike) -> tuple[FloatArray, str]:
    """The rotations of ``orientations`` (a count for :func:`so3_grid`, or ``(M, 3, 3)``) and its kind."""
    if isinstance(orientations, (int, np.integer)) and not isinstance(orientations, bool):
        return so3_grid(int(orientations)), "so3-super-fibonacci"
    rotations = rotation_batch(orientations, "orientations")
    if rotations.ndim != 3 or rotations.shape[0] == 0:
        raise ShapeError("orientations", rotations.shape, "a count N, or (M, 3, 3) rotations with M >= 1")
    return np.array(rotations, dtype=np.float64), "custom"
