"""``reachability_map``: set up the job, run its chunks in-process or on Dask, assemble the map."""

from __future__ import annotations

import logging
import math
import os
import sys
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any, Literal

import numpy as np

from .._chain import Chain
from ..errors import InputError, OptionError, SolverError
from ..ik._base import get_solver
from ..ik._dispatch import DEFAULT_NUMERICAL_SOLVER, complete_solver
from ..typing import ArrayLike
from ._compute import TILE, ChunkResult, CollisionTest, MapJob, solve_bundle, solve_chunk
from ._errors import MissingDependencyError
from ._grid import VoxelGrid, _resolution, as_orientations, reach_sphere
from ._map import ReachabilityMap

__all__ = [
    "LOCAL_CLUSTER_MIN_SOLVES",
    "MAP_MAX_RESTARTS",
    "MIN_CHUNKS_PER_WORKER",
    "TARGETS_PER_CHUNK",
    "ClientSpec",
    "reachability_map",
]

#: With ``client=None``, maps of fewer solves than this run in-process: starting worker
#: processes costs seconds, more than such a map takes.
LOCAL_CLUSTER_MIN_SOLVES = 200_000
#: Default ``max_restarts`` of a numerical solver in a map: most targets of a map are out of
#: reach, and each costs every restart the solver is allowed.
MAP_MAX_RESTARTS = 3
#: Default chunk size, in targets (voxels × orientations) per task.
TARGETS_PER_CHUNK = 16384
# On a cluster default chunks are this many times larger: each task's scheduling and result
# round trip (~20 ms on a local cluster) then costs ~6 % of its solving instead of ~25 %. UR5,
# 819 200 targets, two local workers: 2.18–2.25 s against 2.37–2.55 s per map (same run).
_CLUSTER_CHUNK_FACTOR = 4
#: On a cluster, default chunks are made smaller when needed to give each worker this many.
MIN_CHUNKS_PER_WORKER = 8
# Chunks in flight per worker: enough to keep workers busy, few enough to keep memory flat.
_IN_FLIGHT_PER_WORKER = 3

ClientSpec = Literal["local", "process"]
Progress = bool | Callable[[int, int], None] | None


def _solver_job(
    chain: Chain, solver: str, options: dict[str, Any] | None
) -> tuple[str, bool, dict[str, Any]]:
    """Resolve ``solver`` to a registry name, whether it is closed-form, and its options."""
    if not isinstance(solver, str):
        raise InputError(f"solver must be 'auto' or a registered solver name; got {solver!r}")
    opts = dict(options or {})
    if solver == "auto":
        chosen = complete_solver(chain)  # a map keeps every branch: the complete closed forms too
        name = DEFAULT_NUMERICAL_SOLVER if chosen is None else chosen.name
    else:
        name = solver
    cls = get_solver(name)
    analytic = bool(cls.analytic) and hasattr(cls, "solve_all_batch")
    if cls.analytic and not analytic:
        raise SolverError(f"solver {name!r} has no batched solve_all_batch; maps need one")
    if analytic:
        cls.for_chain(chain, **opts)  # raises NotApplicable or a bad-option error now, not on a worker
    else:
        opts = {"max_restarts": MAP_MAX_RESTARTS, **opts}
        if "seed" in opts:
            raise InputError("solver_options must not hold 'seed': the map seeds its chunks from seed=")
        cls.for_chain(chain, **opts, seed=0)
    return name, analytic, opts


def _chunk_voxels(chunk: int | None, orientations: int, voxels: int, workers: int) -> int:
    """Voxels per chunk: ``chunk`` rounded up to whole tiles, or the default for this many workers.

    The default is about :data:`TARGETS_PER_CHUNK` targets in-process; on a cluster
    (``workers`` > 0) four times that (fewer scheduling round trips), but at most what gives each
    worker :data:`MIN_CHUNKS_PER_WORKER` chunks: a small map is then still shared evenly (the
    last chunks, when one worker idles, are short).
    """
    if chunk is None:
        wanted = max(1, TARGETS_PER_CHUNK // orientations)
        if workers > 0:
            wanted = min(_CLUSTER_CHUNK_FACTOR * wanted, max(1, voxels // (MIN_CHUNKS_PER_WORKER * workers)))
    elif isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise InputError(f"chunk must be a positive number of voxels; got {chunk!r}")
    else:
        wanted = int(chunk)
    return TILE * math.ceil(wanted / TILE)


def reachability_map(
    chain: Chain,
    resolution: float,
    orientations: int | ArrayLike = 64,
    *,
    bounds: ArrayLike | None = None,
    solver: str = "auto",
    solver_options: dict[str, Any] | None = None,
    client: Any = None,
    workers: int | None = None,
    chunk: int | None = None,
    seed: int = 0,
    collision: CollisionTest | None = None,
    keep_solutions: bool = False,
    manipulability: bool = True,
    progress: Progress = None,
) -> ReachabilityMap:
    """Compute a reachability map (or capability map) of the tip over a voxel grid.

    Every voxel centre is tried with every orientation; a pose counts as reached if the solver
    finds a solution within the joint limits (and, with ``collision``, one that does not
    collide). With a closed-form solver all branches are solved and the most manipulable
    admissible one is kept (among branches within :data:`BRANCH_TIE_RTOL` of each other, the
    solver's first); with a numerical solver, the one solution it finds.

    **Where it runs** (``client``):

    * ``None`` (default): on a local ``dask.distributed`` cluster, one worker process per core
      (``workers`` to change), started and closed here, when Dask is installed and the map has
      at least :data:`LOCAL_CLUSTER_MIN_SOLVES` solves; otherwise in this process.
    * ``"local"``: always on such a local cluster (raises if Dask is missing).
    * ``"process"``: always in this process, without Dask.
    * a ``dask.distributed.Client``: on its cluster (not closed here).

    The map is the same bit for bit wherever and however it runs: each chunk is a pure function
    of the chain, the settings and its voxel numbers, numerical solvers are seeded per tile of
    :data:`~robokin.workspace.TILE` voxels from ``seed``, and chunks are written into the result
    by their voxel numbers as they complete (a chunk recomputed after a worker died overwrites
    itself with the same values). The driver holds only the result arrays and the chunks in
    flight, never all the targets. On a cluster, scripts must guard their entry point with
    ``if __name__ == "__main__":`` (worker processes are spawned).

    Args:
        chain: The arm.
        resolution: Voxel edge [m].
        orientations: A count N (rotations evenly on SO(3), :func:`so3_grid`), or ``(M, 3, 3)``
            rotations ``R_base_tip``, e.g. from :func:`approach_orientations` or
            :func:`capability_orientations`.
        bounds: ``(3, 2)`` box (rows min, max of x, y, z) [m] in the base frame. Default: the
            cube around the chain's reach ball (:func:`reach_sphere`), with a voxel centred on
            the ball's centre. Voxels outside the ball are not solved.
        solver: ``"auto"`` (the chain's closed-form solver when it has one, else the robust
            numerical solver) or a registered solver name.
        solver_options: Options of the solver. Numerical solvers get ``max_restarts =``
            :data:`MAP_MAX_RESTARTS` unless given, and their ``seed`` from the map.
        client: Where to run, see above.
        workers: Worker processes of a local cluster (default: ``os.cpu_count()``).
        chunk: Voxels per task (rounded up to a multiple of ``TILE``; default: about
            :data:`TARGETS_PER_CHUNK` targets, and on a cluster at most a
            :data:`MIN_CHUNKS_PER_WORKER`-th of each worker's share). Changes speed and memory,
            never the map.
        seed: Seed of the numerical solvers' random restarts (an integer ≥ 0).
        collision: Any object with ``in_collision(q (N, n)) -> (N,) bool``, e.g. a
            ``robokin.collision.CollisionChecker``; colliding solutions do not count. It must
            be picklable to run on Dask.
        keep_solutions: Keep the chosen solution of every pose (``(V, M, n)`` floats).
        manipulability: Compute the manipulability of the solutions (the default). Its
            Jacobians cost several times the closed-form solves themselves; with False the
            map records 0 and is computed at the solver's own speed.
        progress: True for a progress bar (tqdm) on stderr, False for none, a callable
            ``progress(done_chunks, total_chunks)`` called as chunks complete, or None
            (default): a bar when stderr is a terminal.

    Returns:
        The :class:`ReachabilityMap`.

    Raises:
        InputError: Bad resolution, bounds, orientations, chunk, seed or collision object.
        MissingDependencyError: Dask was asked for (``client="local"``) but is not installed.
        NotApplicable, UnknownNameError: The named solver does not apply / does not exist.
    """
    if not isinstance(chain, Chain):
        raise InputError(f"chain must be a robokin Chain; got {type(chain).__name__}")
    rotations, kind = as_orientations(orientations)
    step = _resolution(resolution)
    if bounds is None:
        ball_centre, ball_radius = reach_sphere(chain)
        half = (math.ceil(ball_radius / step - 1e-9) + 0.5) * step
        grid = VoxelGrid.from_bounds(np.stack((ball_centre - half, ball_centre + half), axis=1), step)
    else:
        grid = VoxelGrid.from_bounds(bounds, step)
        ball_centre, ball_radius = reach_sphere_or_none(chain)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed must be an integer >= 0; got {seed!r}")
    if collision is not None and not isinstance(collision, CollisionTest):
        raise InputError(
            "collision must have a method in_collision(q) -> (N,) bool (e.g. "
            f"robokin.collision.CollisionChecker); got {type(collision).__name__}"
        )
    name, analytic, options = _solver_job(chain, solver, solver_options)
    m = rotations.shape[0]
    job = MapJob(
        grid=grid,
        rotations=rotations,
        solver=name,
        analytic=analytic,
        options=options,
        seed=int(seed),
        keep_solutions=bool(keep_solutions),
        manipulability=bool(manipulability),
        collision=collision,
        centre=ball_centre,
        radius=ball_radius,
    )
    _chunk_voxels(chunk, m, grid.count, 1)  # a bad chunk raises before a cluster starts
    v = grid.count
    reached = np.zeros((v, m), dtype=bool)
    manip = np.zeros((v, m), dtype=np.float32)
    solutions = np.full((v, m, chain.dof), np.nan) if keep_solutions else None
    solves = 0

    started = time.perf_counter()
    with _executor(client, workers, v * m) as (run, where, count):
        size = _chunk_voxels(chunk, m, v, 0 if where == "process" else count)
        spans = [(s, min(s + size, v)) for s in range(0, v, size)]
        done = np.zeros(len(spans), dtype=bool)

        def store(i: int, part: ChunkResult) -> None:
            nonlocal solves
            reached[part.start : part.stop] = part.reached
            manip[part.start : part.stop] = part.manipulability
            if solutions is not None and part.solutions is not None:
                solutions[part.start : part.stop] = part.solutions
            if not done[i]:
                solves += part.solves
                done[i] = True

        with _progress(progress, len(spans)) as tick:
            run(chain, job, spans, store, tick)
    seconds = time.perf_counter() - started
    from .. import __version__

    info = {
        "robokin": __version__,
        "chain": {
            "base": chain.base_link,
            "tip": chain.tip_link,
            "dof": chain.dof,
            "joint_names": list(chain.joint_names),
            "source": str(chain.metadata.get("source", "")),
        },
        "solver": name,
        "analytic": analytic,
        "solver_options": {k: _jsonable(x) for k, x in options.items()},
        "seed": int(seed),
        "manipulability": bool(manipulability),
        "orientation_set": kind,
        "collision": None if collision is None else type(collision).__name__,
        "reach_centre": [float(x) for x in ball_centre],
        "reach_radius": float(ball_radius),
        "chunk_voxels": size,
        "chunks": len(spans),
        "solves": int(solves),
        "seconds": seconds,
        "executor": where,
        "workers": count,
    }
    return ReachabilityMap._owned(grid, rotations, reached, manip, solutions, info)


def reach_sphere_or_none(chain: Chain) -> tuple[np.ndarray, float]:
    """The reach ball, or an unbounded one when the chain's reach is unbounded (user bounds)."""
    try:
        return reach_sphere(chain)
    except InputError:
        return np.zeros(3), math.inf


def _jsonable(value: Any) -> Any:
    if isinstance(value, (bool, int, float, str)) or value is None:
        return value
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [_jsonable(x) for x in value]
    return repr(value)


# ---------------------------------------------------------------------------- progress


@contextmanager
def _progress(progress: Progress, total: int) -> Iterator[Callable[[int], None]]:
    """A function called with the number of chunks done so far."""
    if callable(progress) and not isinstance(progress, bool):
        callback = progress
        yield lambda done: callback(done, total)
        return
    if progress is None:
        progress = bool(getattr(sys.stderr, "isatty", lambda: False)())
    if not isinstance(progress, bool):
        raise InputError(f"progress must be True, False, None or a callable; got {progress!r}")
    if not progress:
        yield lambda done: None
        return
    try:
        from tqdm.auto import tqdm  # type: ignore[import-untyped]
    except ImportError as exc:
        raise MissingDependencyError("tqdm", "scale", "the progress bar of reachability_map") from exc
    bar = tqdm(total=total, unit="chunk", desc="reachability map", file=sys.stderr)
    last = 0

    def update(done: int) -> None:
        nonlocal last
        bar.update(done - last)
        last = done

    try:
        yield update
    finally:
        bar.close()


# ---------------------------------------------------------------------------- executors

Store = Callable[[int, ChunkResult], None]
Runner = Callable[[Chain, MapJob, list[tuple[int, int]], Store, Callable[[int], None]], None]


def _in_process(
    chain: Chain, job: MapJob, spans: list[tuple[int, int]], store: Store, tick: Callable[[int], None]
) -> None:
    for i, (start, stop) in enumerate(spans):
        store(i, solve_chunk(chain, job, start, stop))
        tick(i + 1)


def _distributed() -> Any:
    try:
        import distributed
    except ImportError as exc:
        raise MissingDependencyError("distributed", "scale", "reachability_map on Dask") from exc
    return distributed


def _on_client(client: Any) -> Runner:
    def run(
        chain: Chain, job: MapJob, spans: list[tuple[int, int]], store: Store, tick: Callable[[int], None]
    ) -> None:
        distributed = _distributed()
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        token = uuid.uuid4().hex[:12]
        # The chain and settings travel as the result of a task, not as scattered data: a task
        # result lost with a worker is recomputed by Dask, scattered data would be gone.
        bundle = client.submit(_bundle, chain, job, key=f"robokin-reach-{token}-job", pure=False)
        window = _IN_FLIGHT_PER_WORKER * workers
        pending = iter(enumerate(spans))
        numbers: dict[str, int] = {}

        def submit(i: int, span: tuple[int, int]) -> Any:
            key = f"robokin-reach-{token}-{i}"
            numbers[key] = i
            return client.submit(solve_bundle, bundle, span[0], span[1], key=key, pure=False)

        first = [submit(i, span) for i, span in _take(pending, window)]
        stream = distributed.as_completed(first)
        finished = 0
        try:
            for future in stream:
                i = numbers.pop(future.key, None)
                if i is None:  # a chunk reported twice: it is stored already
                    continue
                store(i, future.result())
                future.release()
                finished += 1
                tick(finished)
                for j, span in _take(pending, 1):
                    stream.add(submit(j, span))
        except BaseException:
            for future in list(stream.futures):
                future.cancel()
            raise
        finally:
            bundle.release()

    return run


def _bundle(chain: Chain, job: MapJob) -> tuple[Chain, MapJob]:
    return chain, job


def _take(iterator: Iterator[tuple[int, tuple[int, int]]], n: int) -> list[tuple[int, tuple[int, int]]]:
    out = []
    for _ in range(n):
        try:
            out.append(next(iterator))
        except StopIteration:
            break
    return out


@contextmanager
def _local_cluster(workers: int | None) -> Iterator[Any]:
    distributed = _distributed()
    count = os.cpu_count() or 1 if workers is None else workers
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1:
        raise InputError(f"workers must be a positive integer; got {workers!r}")
    cluster = distributed.LocalCluster(
        n_workers=int(count),
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",  # a free port: the default 8787 may be taken
        silence_logs=logging.ERROR,
    )
    try:
        with distributed.Client(cluster) as client:
            yield client
    finally:
        cluster.close()


@contextmanager
def _executor(client: Any, workers: int | None, solves: int) -> Iterator[tuple[Runner, str, int]]:
    """The runner for ``client``, the name of where it runs and the number of workers."""
    if isinstance(client, str):
        if client == "process":
            yield _in_process, "process", 1
            return
        if client != "local":
            raise OptionError("client", client, ("local", "process"))
        with _local_cluster(workers) as local:
            yield _on_client(local), "local-cluster", len(local.scheduler_info()["workers"])
        return
    if client is None:
        if solves < LOCAL_CLUSTER_MIN_SOLVES:
            yield _in_process, "process", 1
            return
        try:
            _distributed()
        except MissingDependencyError:
            yield _in_process, "process", 1
            return
        with _local_cluster(workers) as local:
            yield _on_client(local), "local-cluster", len(local.scheduler_info()["workers"])
        return
    if not (hasattr(client, "submit") and hasattr(client, "scatter")):
        raise InputError(
            "client must be None, 'local', 'process' or a dask.distributed.Client; "
            f"got {type(client).__name__}"
        )
    yield _on_client(client), "client", len(client.scheduler_info().get("workers", {}))
