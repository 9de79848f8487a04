"""Reachability maps: throughput in-process and on Dask, a full UR5 map, driver memory.

1. **throughput**: the same targets (a box of voxels in the UR5's reach × SO(3) orientations)
   solved (a) by the single-process batched closed-form solver alone
   (``solve_all_batch`` in blocks of 4096 targets: the baseline), (b) by ``reachability_map``
   in-process (which also filters limits, computes manipulability and assembles the map),
   and (c) by ``reachability_map`` on local Dask clusters of 1 and 2 worker processes
   (started before timing). Medians over ``--repeat`` runs, measured in the same run. Each
   Dask row also gives the CPU seconds spent by the driver (with the scheduler, which a local
   cluster runs in the driver's process) and by the worker processes (with their nannies) per
   map, which shows where the second core goes on a small machine. All of these run robokin's
   kernels on one thread (``robokin.set_num_threads(1)``; a Dask worker runs its chunks on one
   thread anyway), so that "per worker" compares like with like; a last row times the
   in-process map with every thread (the default when no cluster is used).
2. **ceiling**: what two processes get from this machine at all: the baseline solver run in
   one process alone, then in two processes at once (no Dask), same targets; the ratio of
   their throughputs bounds what 2 Dask workers can reach over 1.
3. **full**: the UR5 map at 5 cm with 64 orientations, default settings (a local cluster of
   one worker per core), wall time including the cluster's start and stop.
4. **memory**: the driver's peak traced memory (``tracemalloc``) minus the result arrays, for
   maps of growing voxel counts, in-process and on a 2-worker cluster.

Run from the repository root::

    python benchmarks/bench_workspace.py [--only throughput|ceiling|full|memory] [--repeat 3]
        [--quick] [--resolution 0.05]
"""

from __future__ import annotations

import argparse
import logging
import os
import statistics
import time
import tracemalloc
from typing import Any

import numpy as np

from robokin import get_num_threads, robots, set_num_threads
from robokin.ik._dispatch import resolve_solver
from robokin.workspace import reachability_map, so3_grid
from robokin.workspace._compute import manipulability

try:
    from benchmarks._common import table
except ImportError:  # run as a script from another folder
    from _common import table  # type: ignore[no-redef]


def _cluster(workers: int) -> tuple[Any, Any]:
    import distributed

    cluster = distributed.LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":0",
        silence_logs=logging.ERROR,
    )
    return cluster, distributed.Client(cluster)


def _box(quick: bool) -> np.ndarray:
    """A box well inside the UR5's reach ball: no voxel is skipped, every map solves every target."""
    if quick:
        return np.array([[0.1, 0.5], [-0.3, 0.3], [-0.1, 0.3]])
    return np.array([[0.1, 0.6], [-0.4, 0.4], [-0.1, 0.4]])


def _box_targets(bounds: np.ndarray, resolution: float, orientations: int) -> np.ndarray:
    from robokin.workspace import VoxelGrid

    grid = VoxelGrid.from_bounds(bounds, resolution)
    centers = grid.centers()
    R = so3_grid(orientations)
    T = np.tile(np.eye(4), (centers.shape[0], orientations, 1, 1))
    T[:, :, :3, :3] = R[None]
    T[:, :, :3, 3] = centers[:, None]
    return T.reshape(-1, 4, 4)


def _baseline(solver: Any, targets: np.ndarray) -> None:
    """The single-process batched closed-form solver on ``targets``, in blocks of 4096."""
    for s in range(0, targets.shape[0], 4096):
        solver.solve_all_batch(targets[s : s + 4096])


def _timed(fn: Any, repeat: int) -> float:
    return _timed_cpu(fn, repeat)[0]


def _timed_cpu(fn: Any, repeat: int) -> tuple[float, float]:
    """Median wall and median CPU seconds of this process over ``repeat`` calls after a warm-up."""
    fn()  # warm-up
    wall, cpu = [], []
    for _ in range(repeat):
        c, t = time.process_time(), time.perf_counter()
        fn()
        wall.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    return statistics.median(wall), statistics.median(cpu)


def _cluster_processes(client: Any) -> list[Any]:
    """psutil ``Process`` objects of a local cluster's workers and their nannies."""
    import psutil

    workers = [psutil.Process(pid) for pid in client.run(os.getpid).values()]
    return workers + [w.parent() for w in workers]


def _cpu_seconds(processes: list[Any]) -> float:
    """User + system CPU seconds of live processes (psutil ``Process`` objects)."""
    import psutil

    total = 0.0
    for p in processes:
        try:
            times = p.cpu_times()
        except psutil.NoSuchProcess:  # a process that ended: nothing more to count
            continue
        total += times.user + times.system
    return total


def throughput(repeat: int, quick: bool, res: float = 0.05) -> None:
    ur5 = robots.load("ur5")
    m = 32 if quick else 64
    bounds = _box(quick)
    targets = _box_targets(bounds, res, m)
    solver = resolve_solver(ur5, "auto", {})

    def baseline_manip() -> None:
        for s in range(0, targets.shape[0], 4096):
            b = solver.solve_all_batch(targets[s : s + 4096])
            ok = b.valid & b.within_limits
            manipulability(ur5, b.q[ok])

    n = targets.shape[0]
    rows = []
    # One thread for everything compared per worker (each Dask worker runs its chunks with one:
    # robokin.limit_threads(1)); the in-process map with every thread is its own row below.
    set_num_threads(1)
    t_base, c_base = _timed_cpu(lambda: _baseline(solver, targets), repeat)
    rows.append(
        ["solve_all_batch (baseline)", "no", 1, f"{n / t_base:,.0f}", "1.00", "", f"{c_base:.2f}", ""]
    )
    t_bm, c_bm = _timed_cpu(baseline_manip, repeat)
    rows.append(
        ["solve_all_batch + manipulability", "yes", 1, f"{n / t_bm:,.0f}", "1.00", "", f"{c_bm:.2f}", ""]
    )
    reference = {False: t_base, True: t_bm}
    clusters = {}
    try:
        for workers in (1, 2):
            clusters[workers] = _cluster(workers)
        for manip in (False, True):
            ref = reference[manip]
            t_proc, c_proc = _timed_cpu(
                lambda manip=manip: reachability_map(
                    ur5, res, m, bounds=bounds, client="process", manipulability=manip
                ),
                repeat,
            )
            label = "yes" if manip else "no"
            rows.append(
                [
                    "reachability_map in-process",
                    label,
                    1,
                    f"{n / t_proc:,.0f}",
                    f"{ref / t_proc:.2f}",
                    "",
                    f"{c_proc:.2f}",
                    "",
                ]
            )
            per_worker = {}
            for workers in (1, 2):
                client = clusters[workers][1]
                procs = _cluster_processes(client)
                cpu: dict[str, list[float]] = {"driver": [], "workers": []}

                def one(
                    client: Any = client, manip: bool = manip, cpu: Any = cpu, procs: Any = procs
                ) -> None:
                    d0, w0 = time.process_time(), _cpu_seconds(procs)
                    reachability_map(ur5, res, m, bounds=bounds, client=client, manipulability=manip)
                    cpu["driver"].append(time.process_time() - d0)
                    cpu["workers"].append(_cpu_seconds(procs) - w0)

                t = _timed(one, repeat)
                per_worker[workers] = t
                speedup = "" if workers == 1 else f"{per_worker[1] / t:.2f}x one worker"
                rows.append(
                    [
                        f"reachability_map, Dask {workers} worker(s)",
                        label,
                        workers,
                        f"{n / t:,.0f}",
                        f"{ref / (t * workers):.2f} per worker",
                        speedup,
                        f"{statistics.median(cpu['driver']):.2f}",
                        f"{statistics.median(cpu['workers']):.2f}",
                    ]
                )
        set_num_threads(None)
        threads = get_num_threads()
        for manip in (False, True):
            t_all, c_all = _timed_cpu(
                lambda manip=manip: reachability_map(
                    ur5, res, m, bounds=bounds, client="process", manipulability=manip
                ),
                repeat,
            )
            rows.append(
                [
                    f"reachability_map in-process, {threads} threads",
                    "yes" if manip else "no",
                    1,
                    f"{n / t_all:,.0f}",
                    f"{reference[manip] / t_all:.2f}",
                    "",
                    f"{c_all:.2f}",
                    "",
                ]
            )
    finally:
        set_num_threads(None)
        for cluster, client in clusters.values():
            client.close()
            cluster.close()
    print(
        table(
            f"UR5, {n:,} targets ({n // m} voxels x {m} orientations), medians of {repeat}; "
            f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores",
            [
                "run",
                "manipulability",
                "workers",
                "solves/s",
                "vs 1-process batched solver",
                "scaling",
                "driver CPU s (in-process: all)",
                "workers CPU s",
            ],
            rows,
        )
    )


def _ceiling_process(bounds: np.ndarray, res: float, m: int, repeat: int, barrier: Any, out: Any) -> None:
    """One process of :func:`ceiling`: warm up, wait for the others, time the baseline (one thread)."""
    set_num_threads(1)
    solver = resolve_solver(robots.load("ur5"), "auto", {})
    targets = _box_targets(bounds, res, m)
    _baseline(solver, targets)
    samples = []
    for _ in range(repeat):
        barrier.wait()
        t = time.perf_counter()
        _baseline(solver, targets)
        samples.append(time.perf_counter() - t)
    out.put(samples)


def ceiling(repeat: int, quick: bool, res: float = 0.05) -> None:
    import multiprocessing

    ctx = multiprocessing.get_context("spawn")  # as Dask's workers: no state shared by fork
    m = 32 if quick else 64
    bounds = _box(quick)
    n = _box_targets(bounds, res, m).shape[0]
    rows = []
    rates = {}
    for count in (1, 2):
        barrier = ctx.Barrier(count)
        out = ctx.Queue()
        procs = [
            ctx.Process(target=_ceiling_process, args=(bounds, res, m, repeat, barrier, out))
            for _ in range(count)
        ]
        for p in procs:
            p.start()
        samples = [out.get() for _ in procs]
        for p in procs:
            p.join()
        # Round r of every process ran at the same time; the round's rate is the sum of theirs.
        per_round = [sum(n / s[r] for s in samples) for r in range(repeat)]
        rates[count] = statistics.median(per_round)
        ratio = "" if count == 1 else f"{rates[2] / rates[1]:.2f}x one process"
        rows.append([count, f"{rates[count]:,.0f}", f"{rates[count] / count:,.0f}", ratio])
    print(
        table(
            f"machine ceiling: solve_all_batch on {n:,} UR5 targets in 1 and 2 processes at once, "
            f"medians of {repeat}; load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores",
            ["processes", "solves/s (all)", "solves/s per process", "scaling"],
            rows,
        )
    )


def full(quick: bool) -> None:
    ur5 = robots.load("ur5")
    res, m = (0.1, 32) if quick else (0.05, 64)
    t = time.perf_counter()
    rmap = reachability_map(ur5, res, m, client="local", progress=False)
    wall = time.perf_counter() - t
    info = rmap.info
    print(
        table(
            f"UR5 map at {res * 100:g} cm x {m} orientations (load average {os.getloadavg()[0]:.1f})",
            ["voxels", "solved voxels", "solves", "map s", "wall s (with cluster)", "solves/s", "workers"],
            [
                [
                    rmap.grid.count,
                    info["solves"] // m,
                    f"{info['solves']:,}",
                    f"{info['seconds']:.1f}",
                    f"{wall:.1f}",
                    f"{info['solves'] / info['seconds']:,.0f}",
                    info["workers"],
                ]
            ],
        )
    )


def memory(quick: bool) -> None:
    ur5 = robots.load("ur5")
    resolutions = (0.2, 0.14, 0.1) if quick else (0.2, 0.12, 0.08, 0.06)
    rows = []
    for where in ("process", "dask-2"):
        cluster = client = None
        if where == "dask-2":
            cluster, client = _cluster(2)
        try:
            for res in resolutions:
                tracemalloc.start()
                rmap = reachability_map(ur5, res, 16, client="process" if client is None else client)
                _, peak = tracemalloc.get_traced_memory()
                tracemalloc.stop()
                result = rmap.reached.nbytes + rmap.orientation_manipulability.nbytes
                rows.append(
                    [
                        where,
                        res,
                        rmap.grid.count,
                        f"{result / 1e6:.2f}",
                        f"{peak / 1e6:.2f}",
                        f"{(peak - result) / 1e6:.2f}",
                    ]
                )
        finally:
            if client is not None:
                client.close()
                cluster.close()
    print(
        table(
            "driver peak traced memory, UR5 maps with 16 orientations",
            ["where", "resolution m", "voxels", "result MB", "peak MB", "peak - result MB"],
            rows,
        )
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=("throughput", "ceiling", "full", "memory"))
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="smaller problems")
    parser.add_argument(
        "--resolution", type=float, default=0.05, help="voxel edge of the throughput box [m] (default 0.05)"
    )
    args = parser.parse_args()
    if args.only in (None, "throughput"):
        throughput(args.repeat, args.quick, args.resolution)
    if args.only in (None, "ceiling"):
        ceiling(args.repeat, args.quick, args.resolution)
    if args.only in (None, "memory"):
        memory(args.quick)
    if args.only in (None, "full"):
        full(args.quick)


if __name__ == "__main__":
    main()
