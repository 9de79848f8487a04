"""The work of one chunk of voxels: build its targets, solve them, keep what the map records.

This module is what a Dask worker runs; everything in a :class:`MapJob` is picklable, and the
answer for a chunk depends only on the job and the chunk's voxel numbers, never on which
process computes it or on what ran before.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from .._chain import Chain
from .._threads import limit_threads
from .._validate import require_finite
from ..errors import InputError, ShapeError
from ..ik._base import IKSolver, get_solver
from ..ik._dispatch import resolve_solver
from ..typing import FloatArray
from ._grid import VoxelGrid

__all__ = ["ChunkResult", "CollisionTest", "MapJob", "manipulability", "solve_bundle", "solve_chunk"]

#: Voxels per numerical solver call. Its random restarts are seeded per tile of this many
#: voxels (numbered from voxel 0), so a map does not depend on the chunk size; chunks are
#: whole tiles. Closed-form solvers take a whole chunk per call.
TILE = 16
# Slack [m] on the reach ball beyond which voxels are skipped as surely unreachable.
_REACH_SLACK = 1e-6
#: Relative margin by which a later branch must be more manipulable than an earlier one to be the
#: chosen solution of a pose: branches equal to rounding (e.g. wrist flips) go to the lowest slot.
BRANCH_TIE_RTOL = 1e-9
# robokin._kernels._workspace once loaded (see _workspace_kernels).
_KERNELS: Any = None


@runtime_checkable
class CollisionTest(Protocol):
    """Anything with a batched collision test (e.g. ``robokin.collision.CollisionChecker``)."""

    def in_collision(self, q: FloatArray) -> Any:
        """``(N,)`` True where configuration ``q[i]`` of the ``(N, n)`` batch collides."""


@dataclass(frozen=True, eq=False)
class MapJob:
    """Everything a worker needs, besides the chain, to compute any chunk of a map.

    Attributes:
        grid: The voxel grid.
        rotations: ``(M, 3, 3)`` orientations ``R_base_tip`` tried in every voxel.
        solver: Registry name of the solver.
        analytic: Whether it is a closed-form solver (all branches per target).
        options: Solver options (a numerical solver also gets a per-tile ``seed``).
        seed: The map's seed.
        keep_solutions: Whether chunks return the chosen joint values.
        manipulability: Whether to compute the solutions' manipulability (else 0, and the first
            admissible branch is the chosen one).
        collision: A collision test applied to the solutions, or None.
        centre: ``(3,)`` centre of the reach ball [m].
        radius: Radius of the reach ball [m] (inf: no pruning).
    """

    grid: VoxelGrid
    rotations: FloatArray
    solver: str
    analytic: bool
    options: dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    keep_solutions: bool = False
    manipulability: bool = True
    collision: Any = None
    centre: FloatArray = field(default_factory=lambda: np.zeros(3))
    radius: float = float("inf")


@dataclass(frozen=True, eq=False)
class ChunkResult:
    """What one chunk of voxels ``start … stop − 1`` contributes to the map.

    Attributes:
        start: First voxel number.
        stop: One past the last voxel number.
        reached: ``(c, M)`` True where orientation m was solved in the voxel.
        manipulability: ``(c, M)`` best manipulability among the solutions (0 where none).
        solutions: ``(c, M, n)`` the most manipulable solution (NaN where none), or None.
        solves: Number of targets given to the solver.
    """

    start: int
    stop: int
    reached: NDArray[np.bool_]
    manipulability: NDArray[np.float32]
    solutions: FloatArray | None
    solves: int


def manipulability(chain: Chain, q: FloatArray) -> FloatArray:
    """Yoshikawa's manipulability of configurations: the product of the Jacobian's singular values.

    That is √det(J Jᵀ) for n ≥ 6 joints (|det J| for n = 6) and √det(JᵀJ) for fewer, with J
    the 6 × n Jacobian in world axes (rows ω [rad/s] and v [m/s] of the tip point; the body
    Jacobian gives the same value, and neither depends on where the base frame is). Computed by
    the compiled kernel the maps use (:mod:`robokin._kernels._workspace`).

    Args:
        chain: The chain.
        q: ``(N, n)`` finite joint values.

    Returns:
        ``(N,)`` manipulability values ≥ 0.

    Raises:
        ShapeError: ``q`` is not ``(N, n)``.
        NonFiniteError: ``q`` holds NaN or inf.
    """
    arr = np.asarray(q, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != chain.dof:
        raise ShapeError("q", arr.shape, f"(N, {chain.dof}) joint values")
    require_finite(arr, "q")
    out = np.empty(arr.shape[0])
    _workspace_kernels().manipulability_batch(*_tip_constants(chain), np.ascontiguousarray(arr), out)
    return out


def _workspace_kernels() -> Any:
    """The compiled kernel module :mod:`robokin._kernels._workspace` (imports numba on first use)."""
    global _KERNELS
    if _KERNELS is None:
        from .._kernels import _workspace

        _KERNELS = _workspace
    return _KERNELS


def _tip_constants(chain: Chain) -> tuple[FloatArray, int, FloatArray, FloatArray, FloatArray, bool]:
    """The chain's arguments of the manipulability kernels (writable copies: one specialisation).

    Returns:
        ``(packed, upto, local, mimic, offset, mapped)`` as the kernels take them.
    """
    upto, local = chain.frame_placement()
    mimic = chain.mimic_map
    m, n = chain.poe_model.dof, chain.dof
    matrix, offset = (np.zeros((m, n)), np.zeros(m)) if mimic is None else (mimic[0].copy(), mimic[1].copy())
    return chain.poe_model.packed.copy(), int(upto), local.copy(), matrix, offset, mimic is not None


def tile_seed(seed: int, tile: int) -> int:
    """The seed of a numerical solver's restarts in tile number ``tile`` of a map seeded ``seed``."""
    return int(np.random.SeedSequence([seed, tile]).generate_state(1, dtype=np.uint32)[0])


def _targets(job: MapJob, centers: FloatArray) -> FloatArray:
    m = job.rotations.shape[0]
    out = np.zeros((centers.shape[0], m, 4, 4))
    out[:, :, :3, :3] = job.rotations[None]
    out[:, :, :3, 3] = centers[:, None, :]
    out[:, :, 3, 3] = 1.0
    return out.reshape(-1, 4, 4)


def _collides(job: MapJob, q: FloatArray) -> NDArray[np.bool_]:
    if q.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    hits = np.asarray(job.collision.in_collision(q))
    if hits.shape != (q.shape[0],):
        raise ShapeError("collision.in_collision(q)", hits.shape, f"({q.shape[0]},) booleans")
    return hits.astype(bool)


def _prepared(chain: Chain, job: MapJob, tile: int) -> IKSolver:
    if job.analytic:
        return resolve_solver(chain, job.solver, dict(job.options))
    options = {**job.options, "seed": tile_seed(job.seed, tile)}
    return get_solver(job.solver).for_chain(chain, **options)


def _solve_tile(
    chain: Chain, job: MapJob, targets: FloatArray, tile: int
) -> tuple[NDArray[np.bool_], FloatArray, FloatArray]:
    """Reached flags, best manipulability and chosen solution of ``(N, 4, 4)`` targets."""
    n = chain.dof
    count = targets.shape[0]
    solver = _prepared(chain, job, tile)
    if job.analytic:
        batch = solver.solve_all_batch(targets)  # type: ignore[attr-defined]
        ok = np.array(batch.valid & batch.within_limits)
        q_all = np.ascontiguousarray(batch.q, dtype=np.float64)
        if job.collision is not None:
            rows, slots = np.nonzero(ok)
            if rows.size:
                ok[rows, slots] = ~_collides(job, q_all[rows, slots])
    else:
        result = solver.solve_batch(targets, None)
        ok = np.array(result.success, dtype=bool).reshape(count, 1)
        q_all = np.array(result.q, dtype=np.float64).reshape(count, 1, n)
        if job.collision is not None and ok.any():
            idx = np.flatnonzero(ok)
            ok[idx[_collides(job, q_all[idx, 0])], 0] = False
    found = np.empty(count, dtype=bool)
    w = np.empty(count)
    q = np.empty((count, n))
    _workspace_kernels().best_branches(
        *_tip_constants(chain), q_all, ok, job.manipulability, BRANCH_TIE_RTOL, found, w, q
    )
    return found, w, q


def solve_chunk(chain: Chain, job: MapJob, start: int, stop: int) -> ChunkResult:
    """Compute voxels ``start … stop − 1`` of a map (tile by tile for a numerical solver).

    Voxels outside the reach ball are not solved (nothing there can be reached).

    Args:
        chain: The chain.
        job: The map's settings.
        start: First voxel number, a multiple of :data:`TILE` (except for the last chunk's end).
        stop: One past the last voxel number.

    Returns:
        The chunk's share of the map.

    Raises:
        InputError: ``start`` is not at a tile boundary.
    """
    if start % TILE:
        raise InputError(f"chunks must start at a multiple of {TILE} voxels; got {start}")
    m = job.rotations.shape[0]
    c = stop - start
    reached = np.zeros((c, m), dtype=bool)
    manip = np.zeros((c, m), dtype=np.float32)
    solutions = np.full((c, m, chain.dof), np.nan) if job.keep_solutions else None
    solves = 0
    # A closed-form solver's answers do not depend on the batch: one call per chunk keeps its
    # batches large. A numerical solver's restarts are seeded per tile.
    step = max(stop - start, 1) if job.analytic else TILE
    for t0 in range(start, stop, step):
        t1 = min(t0 + step, stop)
        centers = job.grid.centers(t0, t1)
        near = np.linalg.norm(centers - job.centre, axis=1) <= job.radius + _REACH_SLACK
        if not near.any():
            continue
        rows = np.flatnonzero(near) + (t0 - start)
        targets = _targets(job, centers[near])
        ok, w, q = _solve_tile(chain, job, targets, t0 // TILE)
        solves += targets.shape[0]
        reached[rows] = ok.reshape(-1, m)
        manip[rows] = w.reshape(-1, m).astype(np.float32)
        if solutions is not None:
            solutions[rows] = q.reshape(-1, m, chain.dof)
    return ChunkResult(start, stop, reached, manip, solutions, solves)


def solve_bundle(bundle: tuple[Chain, MapJob], start: int, stop: int) -> ChunkResult:
    """:func:`solve_chunk` with the chain and the job given as one pair (a Dask task's result).

    Runs on a Dask worker: its kernels use one thread (Dask keeps every core busy already; the
    map is the same with any number of threads).
    """
    chain, job = bundle
    with limit_threads(1):
        return solve_chunk(chain, job, start, stop)
