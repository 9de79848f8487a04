"""Threads of the batched kernels: the setting, its per-thread limit, and results independent of both."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import robokin as rk
import robokin.robots
from robokin import _threads
from robokin.ik import get_solver
from tests.test_ik_approximate_single import _load


@pytest.fixture(autouse=True)
def _default_threads():
    """Each test starts and ends with the default setting."""
    rk.set_num_threads(None)
    yield
    rk.set_num_threads(None)


def test_the_default_is_every_core_or_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("ROBOKIN_NUM_THREADS", raising=False)
    assert rk.get_num_threads() == _threads._cores() >= 1
    monkeypatch.setenv("ROBOKIN_NUM_THREADS", "3")
    rk.set_num_threads(None)  # read again
    assert rk.get_num_threads() == 3
    monkeypatch.setenv("ROBOKIN_NUM_THREADS", "many")
    rk.set_num_threads(None)
    with pytest.raises(rk.InputError, match="ROBOKIN_NUM_THREADS must be a positive integer; got 'many'"):
        rk.get_num_threads()


@pytest.mark.parametrize("bad", [0, -2, 1.5, True, "2"])
def test_bad_thread_counts_are_refused(bad: object) -> None:
    with pytest.raises(rk.InputError, match="must be a positive integer"):
        rk.set_num_threads(bad)  # type: ignore[arg-type]
    with pytest.raises(rk.InputError, match="must be a positive integer"), rk.limit_threads(bad):  # type: ignore[arg-type]
        pass


def test_a_limit_holds_in_its_thread_only_and_nests() -> None:
    rk.set_num_threads(4)
    seen: list[int] = []
    with rk.limit_threads(2):
        assert rk.get_num_threads() == 2
        with rk.limit_threads(3):  # a limit never raises an outer one
            assert rk.get_num_threads() == 2
        with rk.limit_threads(1):
            assert rk.get_num_threads() == 1
        assert rk.get_num_threads() == 2
        other = threading.Thread(target=lambda: seen.append(rk.get_num_threads()))
        other.start()
        other.join()
    assert seen == [4]
    assert rk.get_num_threads() == 4


def test_spans_cover_the_batch_once_in_order() -> None:
    rk.set_num_threads(3)
    calls: list[tuple[int, int, str]] = []

    def record(start: int, stop: int) -> tuple[int, int]:
        calls.append((start, stop, threading.current_thread().name))
        return start, stop

    spans = _threads.run_spans(record, 1000)
    assert spans == [(0, 333), (333, 666), (666, 1000)]
    assert sorted(c[:2] for c in calls) == spans
    assert _threads.run_spans(record, 100) == [(0, 100)]  # too few targets to split
    with rk.limit_threads(1):
        assert _threads.run_spans(record, 1000) == [(0, 1000)]


def _fields(result: object) -> dict[str, np.ndarray]:
    names = ("q", "valid", "singular", "within_limits", "position_error", "orientation_error", "refined")
    return {name: np.asarray(getattr(result, name)) for name in names if hasattr(result, name)}


def _chains() -> list[tuple[str, rk.Chain]]:
    out = [(name, robokin.robots.load(name)) for name in ("ur5", "puma560", "stanford")]
    out.append(("puma560_rounded", _load("puma560_rounded")))  # approximate: the refinement stages too
    return out


@pytest.mark.parametrize("index", range(4))
def test_batched_answers_do_not_depend_on_the_threads(index: int) -> None:
    name, chain = _chains()[index]
    rng = np.random.default_rng(5)
    lo, hi = np.maximum(chain.lower, -3.0), np.minimum(chain.upper, 3.0)
    q = rng.uniform(lo, hi, (301, chain.dof))
    T = chain.fk(q)
    T[-20:, :3, 3] *= 5.0  # some out of reach
    results = {}
    for threads in (1, 2, 3):
        rk.set_num_threads(threads)
        solver = chain.analytic_solver or "auto"
        results[threads] = (chain.ik_all(T), chain.ik_batch(T, q + 0.01, solver=solver))
    for threads in (2, 3):
        for a, b in zip(results[1], results[threads], strict=True):
            for field, value in _fields(a).items():
                np.testing.assert_array_equal(value, _fields(b)[field], err_msg=f"{name}: {field}")
    batch = results[2][0]
    assert not batch.q.flags.writeable
    assert not batch.position_error.flags.writeable
    assert batch.valid.any(axis=1)[:-20].all()


def test_solve_all_batch_is_the_single_pose_answers() -> None:
    chain = robokin.robots.load("puma560")
    solver = get_solver("puma-type").for_chain(chain)
    rng = np.random.default_rng(8)
    T = chain.fk(rng.uniform(chain.lower, chain.upper, (200, chain.dof)))
    rk.set_num_threads(2)
    batch = solver.solve_all_batch(T)
    for i in range(0, 200, 17):
        one, row = solver.solve_all(T[i]), batch[i]
        assert one.labels == row.labels
        np.testing.assert_allclose(one.q, row.q, rtol=0, atol=1e-12)


def test_numerical_batches_do_not_depend_on_the_threads() -> None:
    """The robust solver's batch is split too (targets are solved one by one, restarts shared)."""
    chain = robokin.robots.load("panda")
    rng = np.random.default_rng(9)
    lo, hi = chain.lower, chain.upper
    T = chain.fk(rng.uniform(lo, hi, (60, chain.dof)))
    T[-5:, :3, 3] *= 4.0  # out of reach: the restarts run to the end
    seeds = rng.uniform(lo, hi, (60, chain.dof))
    answers = []
    for threads in (1, 2, 3):
        rk.set_num_threads(threads)
        answers.append((chain.ik_batch(T, seeds, solver="robust"), chain.ik_batch(T, solver="robust")))
    for other in answers[1:]:
        for a, b in zip(answers[0], other, strict=True):
            np.testing.assert_array_equal(a.q, b.q)
            np.testing.assert_array_equal(a.success, b.success)
            np.testing.assert_array_equal(a.position_error, b.position_error)
    assert answers[0][0].success[:-5].all()
    assert not answers[0][0].success[-5:].any()
    single = chain.ik(T[3], seeds[3], solver="robust")
    np.testing.assert_array_equal(single.q, answers[1][0].q[3])


def test_a_forked_child_splits_batches_with_its_own_pool() -> None:
    """The parent's pool threads do not exist in a fork: the child makes its own pool."""
    import multiprocessing

    rk.set_num_threads(2)
    calls = _threads.run_spans(lambda a, b: (a, b), 1000)  # the parent's pool exists now
    assert calls == [(0, 500), (500, 1000)]
    context = multiprocessing.get_context("fork")
    with context.Pool(1) as pool:
        # (without its own pool the child would wait for threads that do not exist: a timeout)
        assert pool.apply_async(_child_spans).get(timeout=60) == [(0, 500), (500, 1000)]


def _child_spans() -> list[tuple[int, int]]:
    return _threads.run_spans(lambda a, b: (a, b), 1000)
