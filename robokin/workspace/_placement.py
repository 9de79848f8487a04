"""Inverse reachability: where to put an arm's base so that it reaches a set of task poses."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .._validate import transform_batch
from ..errors import InputError
from ..typing import ArrayLike, FloatArray
from ._map import ReachabilityMap

__all__ = ["BasePlacement", "best_base_placements"]

# Candidates scored per vectorised block (candidates × task poses lookups).
_BLOCK = 200_000


@dataclass(frozen=True, eq=False)
class BasePlacement:
    """One candidate base pose and how well the map says it serves the task poses.

    Attributes:
        T_world_base: ``(4, 4)`` pose of the base in the frame of the task poses.
        fraction: Fraction of the task poses reached, in [0, 1].
        manipulability: Mean over the task poses of the best manipulability recorded for them
            (0 for the poses not reached).
        reached: ``(T,)`` True where task pose t is reached.
    """

    T_world_base: FloatArray
    fraction: float
    manipulability: float
    reached: NDArray[np.bool_]

    def __post_init__(self) -> None:
        for name in ("T_world_base", "reached"):
            value = np.array(getattr(self, name))
            value.setflags(write=False)
            object.__setattr__(self, name, value)


def _planar_candidates(
    rmap: ReachabilityMap, tasks: FloatArray, height: float, yaw_steps: int, step: float
) -> FloatArray:
    """Upright base poses on the plane z = height around the tasks, every ``step`` and 2π/yaw_steps."""
    radius = float(rmap.info.get("reach_radius", math.inf))
    if not math.isfinite(radius):
        lo = np.asarray(rmap.grid.lower)
        hi = lo + (np.asarray(rmap.shape) - 1) * rmap.resolution
        radius = float(np.linalg.norm(np.maximum(np.abs(lo), np.abs(hi))))
    p = tasks[:, :3, 3]
    lo, hi = p[:, :2].min(axis=0) - radius, p[:, :2].max(axis=0) + radius
    xs = np.arange(lo[0], hi[0] + 0.5 * step, step)
    ys = np.arange(lo[1], hi[1] + 0.5 * step, step)
    yaws = 2.0 * np.pi * np.arange(yaw_steps) / yaw_steps
    gx, gy, gyaw = np.meshgrid(xs, ys, yaws, indexing="ij")
    gx, gy, gyaw = gx.ravel(), gy.ravel(), gyaw.ravel()
    out = np.zeros((gx.size, 4, 4))
    c, s = np.cos(gyaw), np.sin(gyaw)
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1] = c, -s, s, c
    out[:, 2, 2] = out[:, 3, 3] = 1.0
    out[:, 0, 3], out[:, 1, 3], out[:, 2, 3] = gx, gy, height
    return out


def _inverse(T: FloatArray) -> FloatArray:
    out = np.zeros_like(T)
    rt = np.swapaxes(T[..., :3, :3], -1, -2)
    out[..., :3, :3] = rt
    out[..., :3, 3] = -(rt @ T[..., :3, 3:4])[..., 0]
    out[..., 3, 3] = 1.0
    return out


def best_base_placements(
    rmap: ReachabilityMap,
    task_poses: ArrayLike,
    k: int = 5,
    *,
    candidates: ArrayLike | None = None,
    height: float = 0.0,
    yaw_steps: int = 16,
    step: float | None = None,
) -> tuple[BasePlacement, ...]:
    """Rank base poses by how many task poses the map says the arm reaches from them.

    Inverse reachability: a task pose ``T_world_task`` is reached from a base at
    ``T_world_base`` when the map reached ``T_base_task = T_world_base⁻¹ · T_world_task``
    (the map's record for the voxel of its position and the mapped orientation nearest
    its rotation, :meth:`ReachabilityMap.lookup`). Every candidate is scored on all task poses;
    candidates are ranked by the fraction reached, then by the mean manipulability.

    By default the candidates are upright bases (rotated only about the world z axis) on the
    plane ``z = height``: positions every ``step`` (default: the map's resolution) over the
    tasks' footprint widened by the arm's reach, each at ``yaw_steps`` headings. Give
    ``candidates`` to score other poses (e.g. on a rail, or tilted).

    The answer is as good as the map: poses are snapped to voxels and mapped orientations,
    so check the chosen placement with IK on the exact poses before relying on it.

    Args:
        rmap: A reachability map of the arm (in its base frame).
        task_poses: ``(T, 4, 4)`` (or ``(4, 4)``) task poses of the tip, in the world frame.
        k: Number of placements to return.
        candidates: ``(C, 4, 4)`` base poses ``T_world_base`` to score instead of the grid.
        height: z of the default candidates' base [m].
        yaw_steps: Headings per default candidate position.
        step: Spacing of the default candidate positions [m].

    Returns:
        Up to ``k`` placements, best first.

    Raises:
        InputError: ``k``, ``yaw_steps`` or ``step`` are not positive.
        ShapeError, NotSE3Error: Bad ``task_poses`` or ``candidates``.
    """
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
        raise InputError(f"k must be a positive integer; got {k!r}")
    tasks = transform_batch(task_poses, "task_poses").reshape(-1, 4, 4)
    if tasks.shape[0] == 0:
        raise InputError("task_poses is empty: give at least one (4, 4) pose")
    if candidates is None:
        if isinstance(yaw_steps, bool) or not isinstance(yaw_steps, (int, np.integer)) or yaw_steps < 1:
            raise InputError(f"yaw_steps must be a positive integer; got {yaw_steps!r}")
        spacing = rmap.resolution if step is None else float(step)
        if not math.isfinite(spacing) or spacing <= 0.0:
            raise InputError(f"step must be a positive length [m]; got {step!r}")
        bases = _planar_candidates(rmap, tasks, float(height), int(yaw_steps), spacing)
    else:
        bases = transform_batch(candidates, "candidates").reshape(-1, 4, 4)
    inverse = _inverse(bases)
    t = tasks.shape[0]
    reached = np.zeros((bases.shape[0], t), dtype=bool)
    manip = np.zeros((bases.shape[0], t))
    per = max(1, _BLOCK // t)
    for s in range(0, bases.shape[0], per):
        local = inverse[s : s + per, None] @ tasks[None]
        ok, w, _ = rmap.lookup(local)
        reached[s : s + per], manip[s : s + per] = ok, w
    fraction = reached.mean(axis=1)
    mean_w = manip.mean(axis=1)
    order = np.lexsort((-mean_w, -fraction))[: int(k)]
    return tuple(BasePlacement(bases[i], float(fraction[i]), float(mean_w[i]), reached[i]) for i in order)
