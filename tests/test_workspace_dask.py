"""Reachability maps on a local dask.distributed cluster: same map as in-process, and a killed worker."""

from __future__ import annotations

import os
import signal
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from robokin import Chain, robots
from robokin.workspace import ReachabilityMap, reachability_map

distributed = pytest.importorskip("distributed", reason="the Dask tests need the 'scale' extra")


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    import logging

    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=logging.ERROR
    )
    with distributed.Client(cluster) as c:
        yield c
    cluster.close()


@pytest.fixture(scope="module")
def ur5() -> Chain:
    return robots.load("ur5")


def _same(a: ReachabilityMap, b: ReachabilityMap) -> None:
    np.testing.assert_array_equal(a.reached, b.reached)
    np.testing.assert_array_equal(a.orientation_manipulability, b.orientation_manipulability)
    if a.solutions is not None or b.solutions is not None:
        np.testing.assert_array_equal(a.solutions, b.solutions)


def test_cluster_map_equals_in_process_map(client: Any, ur5: Chain) -> None:
    here = reachability_map(ur5, 0.25, 6, client="process", keep_solutions=True)
    there = reachability_map(ur5, 0.25, 6, client=client, chunk=32, keep_solutions=True)
    assert there.info["executor"] == "client"
    assert there.info["workers"] == 2
    assert there.info["solves"] == here.info["solves"]
    _same(here, there)


def test_cluster_numerical_map_equals_in_process_map(client: Any) -> None:
    panda = robots.load("panda")
    bounds = [[0.2, 0.8], [-0.3, 0.3], [0.2, 0.5]]
    here = reachability_map(panda, 0.15, 3, bounds=bounds, client="process", chunk=64, keep_solutions=True)
    there = reachability_map(panda, 0.15, 3, bounds=bounds, client=client, chunk=16, keep_solutions=True)
    _same(here, there)


def test_killed_worker_neither_loses_nor_duplicates_chunks(client: Any, ur5: Chain) -> None:
    reference = reachability_map(ur5, 0.2, 6, client="process")
    pids = client.run(os.getpid)
    victim = sorted(pids.values())[0]
    killed: list[int] = []
    seen: list[int] = []

    def progress(done: int, total: int) -> None:
        seen.append(done)
        if done == 3 and not killed:
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    disturbed = reachability_map(ur5, 0.2, 6, client=client, chunk=16, progress=progress)
    assert killed == [victim]
    assert seen == list(range(1, disturbed.info["chunks"] + 1))  # every chunk once
    assert disturbed.info["solves"] == reference.info["solves"]
    _same(reference, disturbed)


@pytest.mark.slow
def test_one_and_two_local_workers_give_the_same_map(ur5: Chain) -> None:
    one = reachability_map(ur5, 0.2, 8, client="local", workers=1)
    two = reachability_map(ur5, 0.2, 8, client="local", workers=2, chunk=16)
    assert one.info["executor"] == two.info["executor"] == "local-cluster"
    assert (one.info["workers"], two.info["workers"]) == (1, 2)
    _same(one, two)
