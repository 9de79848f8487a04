"""Determinism and thread safety.

Same inputs and seed give bit-identical results, across repeated calls, fresh ``Chain`` objects,
warm and cold caches and other work done in between; a ``Chain`` shared by 8 threads gives the
sequential results; robokin keeps no module-level random generators or writable arrays and does
not touch numpy's or Python's global random state.
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import random
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import pytest

import robokin as rk
import robokin.robots
from robokin.ik import IKBatchResult, IKResult, IKSolutions, PathResult, solve_path
from robokin.ik._dispatch import resolve_solver
from tests.strategies import random_chain_case, random_transform

THREADS = 8


def fresh(name: str) -> rk.Chain:
    """A new Chain object for a bundled robot (``robots.load`` returns a cached one)."""
    return rk.Chain.from_urdf(robokin.robots.path(name))


def same(a: Any, b: Any) -> None:
    """Bit-identical results: arrays equal element by element (NaN == NaN), other fields equal."""
    if isinstance(a, (IKResult, IKBatchResult, IKSolutions, PathResult)):
        assert type(a) is type(b)
        for field in a.__dataclass_fields__:
            if field != "trace":
                same(getattr(a, field), getattr(b, field))
    elif isinstance(a, tuple) and a and isinstance(a[0], np.ndarray):
        for x, y in zip(a, b, strict=True):
            same(x, y)
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b, strict=True)
    else:
        assert a == b


def targets_of(chain: rk.Chain, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    low, high = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)
    return chain.fk(rng.uniform(low, high, (count, chain.dof)))


def workload(chain: rk.Chain) -> dict[str, Callable[[], Any]]:
    """Calls of every kind, with random starts and restarts, each a deterministic function."""
    rng = np.random.default_rng(1)
    low, high = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)
    q = rng.uniform(low, high, (16, chain.dof))
    targets = chain.fk(q)
    unreachable = random_transform(rng, 5.0)
    unreachable[:3, 3] = [4.0, -3.0, 2.0]  # beyond every bundled arm's reach
    batch = np.concatenate((targets, unreachable[None]))
    calls: dict[str, Callable[[], Any]] = {
        "fk": lambda: chain.fk(q[0]),
        "fk batch": lambda: chain.fk(q),
        "fk link": lambda: chain.fk(q, chain.link_names[-1]),
        "jacobian": lambda: chain.jacobian(q[1], "body"),
        "jacobian batch": lambda: chain.jacobian(q, "space"),
        "fk_jacobian": lambda: chain.fk_jacobian(q[:5], "body"),
        "link_frames": lambda: chain.link_frames(q[:3]),
        "ik": lambda: chain.ik(targets[2], q[3]),
        "ik robust, random start": lambda: chain.ik(targets[4], solver="robust"),
        "ik robust, restarts": lambda: chain.ik(unreachable, solver="robust", max_restarts=6, seed=3),
        "ik robust, options": lambda: chain.ik(targets[5], q[6], solver="robust", secondary="center"),
        "ik newton": lambda: chain.ik(targets[6], q[7], solver="newton"),
        "ik_batch robust": lambda: chain.ik_batch(batch, solver="robust", max_restarts=4),
        "ik_batch auto": lambda: chain.ik_batch(targets),
        "ik_all": lambda: chain.ik_all(targets[8]),
        "ik_all robust": lambda: chain.ik_all(targets[9], solver="robust", all_seeds=4),
        "ik_all newton": lambda: chain.ik_all(targets[10], solver="newton", all_seeds=4),
        "path": lambda: solve_path(chain, targets[11:13], q[11]),
    }
    return calls


CHAINS = ["ur5", "puma560", "panda", "planar3r"]


# ------------------------------------------------------------------------------ determinism


@pytest.mark.parametrize("name", CHAINS)
def test_repeated_calls_and_fresh_chains_give_bit_identical_results(name: str) -> None:
    first = {key: call() for key, call in workload(fresh(name)).items()}
    again = {key: call() for key, call in workload(fresh(name)).items()}  # a new chain, cold caches
    shared = robokin.robots.load(name)
    warm = {key: call() for key, call in workload(shared).items()}
    warm_again = {key: call() for key, call in reversed(workload(shared).items())}  # another order
    for key in first:
        for other in (again, warm, warm_again):
            same(first[key], other[key])
    assert first["ik robust, restarts"].restarts == 6  # the restarts did happen
    assert not first["ik_batch robust"].success[-1]


def test_screw_chains_built_twice_give_bit_identical_results() -> None:
    for seed in range(5):
        rng = np.random.default_rng(seed)
        case = random_chain_case(rng, "RRPRRRR", ("free", "parallel", "intersecting") + ("free",) * 4,
                                 (0.0, 1e-8, 1e-9, 0.0, 0.0, 0.0, 0.0), limits=True)  # fmt: skip
        results = []
        for _ in range(2):
            chain = case.chain()
            calls = workload(chain)
            results.append(
                {key: calls[key]() for key in ("fk batch", "ik", "ik_batch robust", "ik_all robust")}
            )
        for key in results[0]:
            same(results[0][key], results[1][key])


def test_the_seed_is_what_makes_random_starts_repeatable() -> None:
    chain = robokin.robots.load("panda")  # redundant: different starts end at different solutions
    target = targets_of(chain, 1, 5)[0]
    answers = {seed: chain.ik(target, solver="robust", seed=seed) for seed in range(4)}
    assert all(a.success for a in answers.values())
    assert len({a.q.tobytes() for a in answers.values()}) == 4
    for seed, answer in answers.items():
        same(answer, chain.ik(target, solver="robust", seed=seed))


def test_results_do_not_depend_on_earlier_calls_or_on_global_random_state() -> None:
    chain = fresh("wam")
    targets = targets_of(chain, 3, 9)
    np.random.seed(0)  # noqa: NPY002  (the legacy global state is what is checked)
    random.seed(0)
    reference = [chain.ik(t, solver="robust") for t in targets]
    batch = chain.ik_batch(targets, solver="robust")
    # Other work in between, a different global seed, and the same calls again.
    chain.ik(targets_of(chain, 1, 11)[0], solver="robust", max_restarts=3, seed=99)
    chain.ik_batch(targets_of(chain, 20, 12), solver="robust")
    np.random.seed(12345)  # noqa: NPY002
    random.seed(12345)
    numpy_state, python_state = np.random.get_state(), random.getstate()  # noqa: NPY002
    for t, expected in zip(targets, reference, strict=True):
        same(chain.ik(t, solver="robust"), expected)
    same(chain.ik_batch(targets, solver="robust"), batch)
    # robokin never draws from (or reseeds) numpy's or Python's global generators.
    assert random.getstate() == python_state
    after = np.random.get_state()  # noqa: NPY002
    assert after[0] == numpy_state[0]
    np.testing.assert_array_equal(after[1], numpy_state[1])
    assert after[2:] == numpy_state[2:]


def test_pickled_chains_give_the_same_results() -> None:
    import pickle

    chain = robokin.robots.load("ur5")
    copy = pickle.loads(pickle.dumps(chain))
    for key, call in workload(chain).items():
        same(call(), workload(copy)[key]())


# ------------------------------------------------------------------------------ threads


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_a_chain_shared_by_threads_gives_the_sequential_results(name: str) -> None:
    chain = fresh(name)
    calls = workload(chain)
    expected = {key: call() for key, call in calls.items()}
    jobs = [key for key in calls for _ in range(3)]
    random.Random(4).shuffle(jobs)
    with ThreadPoolExecutor(max_workers=THREADS) as pool:
        futures = [(key, pool.submit(calls[key])) for key in jobs]
        results = [(key, future.result()) for key, future in futures]
    for key, result in results:
        same(result, expected[key])


@pytest.mark.parametrize("name", ["ur5", "wam"])
def test_threads_racing_on_a_cold_chain_agree(name: str) -> None:
    expected_chain = fresh(name)
    target = targets_of(expected_chain, 1, 3)[0]
    expected = (expected_chain.ik(target), expected_chain.ik(target, solver="robust"))
    chain = fresh(name)  # nothing cached yet: every thread asks for the prepared solvers at once
    start = threading.Barrier(THREADS)

    def race(_: int) -> tuple[Any, ...]:
        start.wait()
        answers = (chain.ik(target), chain.ik(target, solver="robust"))
        return (*answers, resolve_solver(chain, "auto", {}), resolve_solver(chain, "robust", {}))

    with ThreadPoolExecutor(max_workers=THREADS) as pool:
        results = list(pool.map(race, range(THREADS)))
    for auto, robust, auto_solver, robust_solver in results:
        same(auto, expected[0])
        same(robust, expected[1])
        assert auto_solver is results[0][2]  # one prepared solver, shared by all threads
        assert robust_solver is results[0][3]
    assert chain.analytic_solver == expected_chain.analytic_solver


def test_the_chain_memo_computes_each_entry_once_under_contention() -> None:
    chain = robokin.robots.load("planar2r")
    calls = []
    start = threading.Barrier(THREADS)

    def slow() -> object:
        calls.append(threading.get_ident())
        time.sleep(0.05)  # long enough for every thread to arrive while it runs
        return object()

    def lookup(_: int) -> object:
        start.wait()
        return chain._cached(("test", "memo"), slow)

    with ThreadPoolExecutor(max_workers=THREADS) as pool:
        values = list(pool.map(lookup, range(THREADS)))
    assert len(calls) == 1
    assert all(v is values[0] for v in values)


def test_threads_on_different_chains_do_not_interfere() -> None:
    names = ["ur5", "puma560", "stanford", "wam", "panda", "planar2r", "planar3r"]
    chains = {name: fresh(name) for name in names}
    expected = {name: {key: call() for key, call in workload(c).items()} for name, c in chains.items()}
    jobs = [
        (name, key)
        for name in names
        for key in ("ik", "ik robust, random start", "ik_batch robust", "ik_all")
    ]
    random.Random(2).shuffle(jobs)
    calls = {name: workload(c) for name, c in chains.items()}
    with ThreadPoolExecutor(max_workers=THREADS) as pool:
        futures = [(job, pool.submit(calls[job[0]][job[1]])) for job in jobs]
        for (name, key), future in futures:
            same(future.result(), expected[name][key])


# ------------------------------------------------------------------------------ global state


def _robokin_modules() -> list[Any]:
    """Every robokin module except the viewer's and the command line's entry point.

    ``__main__`` modules run the program when imported, so they are left out.
    """
    skip = ["robokin.viz"]
    if importlib.util.find_spec("coal") is None:  # the collision extra is not installed
        skip.append("robokin.collision")
    names = [m.name for m in pkgutil.walk_packages(rk.__path__, "robokin.", onerror=lambda _: None)]
    return [
        importlib.import_module(n)
        for n in names
        if not n.startswith(tuple(skip)) and not n.endswith(".cli") and not n.endswith(".__main__")
    ]


def _writable_arrays(value: Any) -> bool:
    if isinstance(value, np.ndarray):
        return bool(value.flags.writeable)
    if isinstance(value, (tuple, list, frozenset, set)):
        return any(_writable_arrays(v) for v in value)
    if isinstance(value, dict):
        return any(_writable_arrays(v) for v in value.values())
    return False


def test_no_module_level_random_generators_or_writable_arrays() -> None:
    found = []
    for module in _robokin_modules():
        for attr, value in vars(module).items():
            if isinstance(value, (np.random.Generator, np.random.RandomState, random.Random)):
                found.append(f"{module.__name__}.{attr}: random generator")
            elif _writable_arrays(value):
                found.append(f"{module.__name__}.{attr}: writable array")
    assert not found, found


def test_chain_arrays_and_results_cannot_be_modified_in_place() -> None:
    chain = robokin.robots.load("ur5")
    result = chain.ik(targets_of(chain, 1, 0)[0])
    batch = chain.ik_batch(targets_of(chain, 2, 0))
    solutions = chain.ik_all(targets_of(chain, 1, 0)[0])
    arrays = [
        chain.screws_space,
        chain.screws_body,
        chain.home,
        chain.lower,
        chain.upper,
        chain.velocity_limits,
    ]
    arrays += [result.q, batch.q, batch.success, solutions.q, solutions.within_limits, chain._periodic()]
    for array in arrays:
        with pytest.raises(ValueError, match="read-only"):
            array.flat[0] = 0


def test_concurrent_first_loads_of_a_bundled_robot_return_one_chain() -> None:
    from concurrent.futures import ThreadPoolExecutor

    import robokin.robots
    from robokin.robots import _LOADED, _LOADED_LOCK

    with _LOADED_LOCK:
        for key in [k for k in _LOADED if k[0].stem == "stanford"]:
            del _LOADED[key]
    with ThreadPoolExecutor(8) as pool:
        chains = list(pool.map(lambda _: robokin.robots.load("stanford"), range(16)))
    assert len({id(c) for c in chains}) == 1
