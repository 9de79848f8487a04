"""Closed-form IK side by side with EAIK: every solution of one pose, and of a batch, per pose.

Run in the peers' venv (EAIK is a peer, never a dependency; robokin is installed there editable):
``/tmp/peers-venv/bin/python benchmarks/peers_closed_form.py`` (``--quick`` for a smoke run,
``--batch N`` poses per batched call). Without EAIK the robokin columns are still measured.

* Arms: the UR5 of ``example-robot-data`` (``ur-type``), the bundled PUMA 560 and two vendor-style
  fixtures of ``tests/fixtures/industrial`` (``puma-type``): a KUKA KR 6-like arm and an ABB IRB
  2400-like arm with its rounded constants written exactly (the exact twin, as in
  ``bench_analytic.py``).
* ``solve_all`` is the solver's own call on one validated pose; ``ik_all`` adds ``Chain.ik_all``'s
  validation; ``ik`` is ``Chain.ik(T, q0)`` (all solutions, then the one nearest q0). EAIK's
  ``IK`` is its one-pose call (every solution), ``IK_batched`` its batched one.
* ``batched`` is the wall-clock time per pose of one ``solve_all_batch`` call on N poses, with
  robokin's default threads (every core: ``robokin.get_num_threads()``) against EAIK's
  ``IK_batched`` with its default ``num_worker_threads=4``; ``1 thread`` the same calls with one
  thread each (``robokin.limit_threads(1)``, ``num_worker_threads=1``). Both libraries split a
  batch over threads, so the CPU time of a batched call says nothing about how long it takes.
* Timings are medians of repeated runs on a shared machine: read the ratios. robokin's ``ik_all``
  and batched call are timed in blocks alternating with EAIK's (the ratio columns are medians of
  the per-block ratios, so both sides see the same machine load). The targets of issue 19: one
  pose ≤ 2× EAIK's ``IK``; batched ≥ 2× ahead of ``IK_batched``.
* ``sols`` compares the number of solutions on the timed poses (robokin / EAIK), a sanity check
  that both solve the same problem.
* The second table (issue 12, item 1: ``auto`` never more than 1.2× slower than the best
  applicable solver) times ``Chain.ik(T, q0)`` through ``solver="auto"``, the chain's analytic
  solver and ``solver="robust"``, from a seed near the answer (``near``: the true configuration
  plus 0.05 rad of noise per joint) and from a random one (``random``), on the UR5, the PUMA 560
  and the Panda (no analytic solver: ``auto`` is the numerical one). ``auto/best`` is the median
  of per-block ratios against the fastest of the others in the same run; ``success`` the share
  of verified successes of each.
* Single-pose times are process CPU time (``time.process_time``): on a machine shared with
  other work the wall clock counts the time other processes run, and those calls are
  single-threaded. Batched calls use threads and are timed by the wall clock.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sysconfig
import time
import warnings
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path

import numpy as np

import robokin
import robokin.robots
from benchmarks._common import table
from benchmarks.bench_analytic import FIXTURES, _exactly
from robokin.ik import get_solver

try:  # a peer, for the side-by-side columns only
    from eaik.IK_HP import HPRobot  # noqa: F401 - availability check

    from benchmarks.bench_families import eaik_model, eaik_target
except ImportError:  # pragma: no cover - robokin's own venv
    eaik_model = eaik_target = None

HEADER = (
    "arm",
    "solver",
    "solve_all [µs]",
    "ik_all [µs]",
    "ik [µs]",
    "EAIK IK [µs]",
    "ik_all/EAIK",
    "batched [µs/pose]",
    "EAIK batched [µs/pose]",
    "EAIK/batched",
    "1 thread [µs/pose]",
    "EAIK 1 thread [µs/pose]",
    "EAIK/1 thread",
    "sols",
)


def _erd_root() -> Path | None:
    """The ``example-robot-data`` share folder of this interpreter, or None (as ``tests/third_party``)."""
    for key in ("purelib", "platlib"):
        root = Path(sysconfig.get_paths()[key]) / "cmeel.prefix" / "share" / "example-robot-data"
        if root.is_dir():
            return root
    return None


def arms() -> list[tuple[str, robokin.Chain]]:
    """The timed arms (the UR5 is left out where example-robot-data is not installed)."""
    out = []
    root = _erd_root()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # vendor files without their meshes
        if root is not None:
            urdf = root / "robots" / "ur_description" / "urdf" / "ur5_robot.urdf"
            dirs = {"example-robot-data": str(root)}
            out.append(
                ("ur5 (erd)", robokin.Chain.from_urdf(urdf, base="base_link", tip="tool0", package_dirs=dirs))
            )
        out.append(("puma560", robokin.robots.load("puma560")))
        out.append(("kuka kr6-like", robokin.Chain.from_urdf(FIXTURES / "kuka_kr6_like.urdf")))
        text = _exactly((FIXTURES / "abb_irb2400_like.urdf").read_text())
        out.append(("abb irb2400-like (exact)", robokin.Chain.from_urdf(text)))
    return out


class _Cycle:
    """Calls ``fn`` on the poses in turn (so that no call sees a warm cache of the previous pose)."""

    def __init__(self, fn: Callable[..., object], poses: Sequence[object], *extra: object) -> None:
        self.fn, self.poses, self.extra, self.k = fn, poses, extra, 0

    def __call__(self) -> object:
        self.k += 1
        return self.fn(self.poses[self.k % len(self.poses)], *self.extra)


_clock = time.process_time


def median_seconds(fn: Callable[[], object], *, number: int, repeat: int) -> float:
    """Median over ``repeat`` blocks of the mean CPU time of ``number`` calls [s]."""
    fn()  # warm-up
    samples = []
    for _ in range(repeat):
        start = _clock()
        for _ in range(number):
            fn()
        samples.append((_clock() - start) / number)
    return statistics.median(samples)


def _paired(
    ours: Callable[[], object],
    peer: Callable[[], object],
    number: int,
    repeat: int,
    clock: Callable[[], float] = _clock,
) -> tuple[float, ...]:
    """Medians [s] of ``ours`` and ``peer`` and of their ratio, timed alternately (same machine load).

    On a shared machine the load changes within a run; timing the two in alternating blocks of
    ``number`` calls and taking the median of the per-block ratios keeps the ratio honest.
    """
    ours()
    peer()
    a, b, ratio = [], [], []
    for _ in range(repeat):
        start = clock()
        for _ in range(number):
            ours()
        middle = clock()
        for _ in range(number):
            peer()
        end = clock()
        a.append((middle - start) / number)
        b.append((end - middle) / number)
        ratio.append((middle - start) / (end - middle))
    return statistics.median(a), statistics.median(b), statistics.median(ratio)


def _one_thread(call: Callable[[], object]) -> object:
    """``call()`` with robokin's batched kernels on one thread."""
    with robokin.limit_threads(1):
        return call()


def _eaik_count(model, target: np.ndarray) -> int:
    """EAIK's number of exact solutions of one pose."""
    found = model.IK(target)
    return int(np.count_nonzero(~np.asarray(found.is_LS, dtype=bool)))


def rows(quick: bool = False, n_batch: int = 1000) -> list[list[str]]:
    """One table row per arm: robokin and EAIK timings and their same-run ratios."""
    number, repeat, n_batch = (20, 3, min(n_batch, 100)) if quick else (200, 9, n_batch)
    rng = np.random.default_rng(0)
    out = []
    for name, chain in arms():
        solver = get_solver(chain.analytic_solver).for_chain(chain)
        lo, hi = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)
        q = rng.uniform(lo, hi, (n_batch, chain.dof))
        T = chain.fk(q)
        poses = list(T[:16])
        solve_all = median_seconds(_Cycle(solver.solve_all, poses), number=number, repeat=repeat)
        ik = median_seconds(_Cycle(chain.ik, poses, q[0] + 0.1), number=number, repeat=repeat)
        many = partial(solver.solve_all_batch, T)
        counts = "-"
        one = partial(_one_thread, many)
        if eaik_model is None:
            ik_all = median_seconds(_Cycle(chain.ik_all, poses), number=number, repeat=repeat)
            batched = median_seconds(many, number=1, repeat=repeat) / n_batch
            single = median_seconds(one, number=1, repeat=repeat) / n_batch
            peer = peer_batched = ratio = batch_ratio = peer_single = single_ratio = math.nan
        else:
            model = eaik_model(chain)
            targets = eaik_target(chain, T)
            peer_poses = list(targets[:16])
            ik_all, peer, ratio = _paired(
                _Cycle(chain.ik_all, poses), _Cycle(model.IK, peer_poses), number, repeat
            )
            wall = time.perf_counter
            batched, peer_batched, batch_ratio = _paired(
                many, partial(model.IK_batched, list(targets)), 1, repeat, wall
            )
            single, peer_single, single_ratio = _paired(
                one, partial(model.IK_batched, list(targets), num_worker_threads=1), 1, repeat, wall
            )
            batched, peer_batched = batched / n_batch, peer_batched / n_batch
            single, peer_single = single / n_batch, peer_single / n_batch
            ours = sum(len(solver.solve_all(t)) for t in poses)
            theirs = sum(_eaik_count(model, t) for t in peer_poses)
            counts = f"{ours}/{theirs}"
        out.append(
            [
                name,
                solver.name,
                f"{solve_all * 1e6:.1f}",
                f"{ik_all * 1e6:.1f}",
                f"{ik * 1e6:.1f}",
                f"{peer * 1e6:.1f}",
                f"{ratio:.2f}" if ratio == ratio else "-",
                f"{batched * 1e6:.2f}",
                f"{peer_batched * 1e6:.2f}",
                f"{1.0 / batch_ratio:.2f}" if batch_ratio == batch_ratio else "-",
                f"{single * 1e6:.2f}",
                f"{peer_single * 1e6:.2f}",
                f"{1.0 / single_ratio:.2f}" if single_ratio == single_ratio else "-",
                counts,
            ]
        )
    return out


AUTO_HEADER = (
    "arm",
    "seed",
    "analytic",
    "auto [µs]",
    "analytic [µs]",
    "robust [µs]",
    "auto/best",
    "success auto/analytic/robust",
)


def _timed_blocks(calls: Sequence[Callable[[], object]], number: int, repeat: int) -> list[list[float]]:
    """Per call, ``repeat`` block times [s per call], the calls timed in turn within each block.

    The order of the calls rotates from block to block, so that none is always first.
    """
    for fn in calls:
        fn()
    out: list[list[float]] = [[] for _ in calls]
    for r in range(repeat):
        for step in range(len(calls)):
            k = (r + step) % len(calls)
            start = _clock()
            for _ in range(number):
                calls[k]()
            out[k].append((_clock() - start) / number)
    return out


def _ik_at(chain: robokin.Chain, T: np.ndarray, q0: np.ndarray, solver: str, i: int) -> object:
    """``chain.ik`` of target i from seed i."""
    return chain.ik(T[i], q0[i], solver=solver)


def auto_rows(quick: bool = False) -> list[list[str]]:
    """``Chain.ik`` through ``auto`` against the analytic and the robust solver, near and random seeds."""
    number, repeat, targets = (10, 3, 8) if quick else (40, 9, 32)
    rng = np.random.default_rng(1)
    out = []
    chains = [(name, chain) for name, chain in arms() if name in ("ur5 (erd)", "puma560")]
    chains.append(("panda", robokin.robots.load("panda")))
    for name, chain in chains:
        lo, hi = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)
        q = rng.uniform(lo, hi, (targets, chain.dof))
        T = chain.fk(q)
        seeds = {
            "near": q + rng.normal(0.0, 0.05, q.shape),
            "random": rng.uniform(lo, hi, q.shape),
        }
        analytic = chain.analytic_solver
        solvers = ["auto", analytic, "robust"] if analytic else ["auto", "robust"]
        for seed_name, q0 in seeds.items():
            calls = [_Cycle(partial(_ik_at, chain, T, q0, solver), range(targets)) for solver in solvers]
            blocks = _timed_blocks(calls, number, repeat)
            medians = [statistics.median(b) for b in blocks]
            ratio = statistics.median(blocks[0][r] / min(b[r] for b in blocks[1:]) for r in range(repeat))
            success = [
                np.mean([chain.ik(T[i], q0[i], solver=solver).success for i in range(targets)])
                for solver in solvers
            ]
            if not analytic:
                medians.insert(1, math.nan)
                success.insert(1, math.nan)
            out.append(
                [
                    name,
                    seed_name,
                    analytic or "-",
                    f"{medians[0] * 1e6:.1f}",
                    "-" if medians[1] != medians[1] else f"{medians[1] * 1e6:.1f}",
                    f"{medians[2] * 1e6:.1f}",
                    f"{ratio:.2f}",
                    "/".join("-" if x != x else f"{100 * x:.0f}%" for x in success),
                ]
            )
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a smoke run: few repeats, small batches")
    parser.add_argument("--batch", type=int, default=1000, help="poses per batched call")
    args = parser.parse_args()
    print(
        table(
            "Closed-form IK, robokin vs EAIK (medians; ratios from this run)",
            HEADER,
            rows(args.quick, args.batch),
        )
    )
    print()
    print(
        table(
            "Chain.ik(T, q0): auto vs the applicable solvers (medians; ratio from this run)",
            AUTO_HEADER,
            auto_rows(args.quick),
        )
    )


if __name__ == "__main__":
    main()
