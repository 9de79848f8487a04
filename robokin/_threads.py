"""How many threads robokin's batched kernels use, and the pool they run on.

The compiled kernels release the GIL (``robokin._kernels._jit``), so a batch of independent
targets split into equal spans runs on several cores at once from plain Python threads. Each span
writes its own rows of the output arrays: the result is the same, bit for bit, whatever the number
of threads.

The default is every core this process may run on (``os.sched_getaffinity``), or the
``ROBOKIN_NUM_THREADS`` environment variable; :func:`set_num_threads` changes it for the process
and :func:`limit_threads` for the calling thread only (the reachability map's Dask workers run
their chunks with one thread each: Dask already keeps every core busy).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, TypeVar

from .errors import InputError

if TYPE_CHECKING:  # imported on the first split batch: ``import robokin`` stays light
    from concurrent.futures import ThreadPoolExecutor

__all__ = ["get_num_threads", "limit_threads", "set_num_threads"]

_R = TypeVar("_R")

_ENV = "ROBOKIN_NUM_THREADS"
#: Targets below which a batch is not split: starting a span on the pool costs ~20 µs, about
#: the work of 10 closed-form targets.
MIN_SPAN = 64

_setting: list[int | None] = [None]
_local = threading.local()
_pool_lock = threading.Lock()
#: The pool and its number of threads.
_pool: list[tuple[ThreadPoolExecutor, int]] = []


def _after_fork() -> None:
    """In a forked child: the parent's pool threads do not exist there, and its lock may be held."""
    global _pool_lock
    _pool_lock = threading.Lock()
    _pool.clear()


if hasattr(os, "register_at_fork"):  # pragma: no branch - POSIX
    os.register_at_fork(after_in_child=_after_fork)


def _cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - macOS and Windows
        return max(1, os.cpu_count() or 1)


def _check(value: object, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InputError(f"{what} must be a positive integer; got {value!r}")
    return value


def _default() -> int:
    text = os.environ.get(_ENV, "").strip()
    if not text:
        return _cores()
    try:
        return _check(int(text), _ENV)
    except ValueError:
        raise InputError(f"{_ENV} must be a positive integer; got {text!r}") from None


def get_num_threads() -> int:
    """The number of threads a batched call made from this thread may use (1: no splitting)."""
    limit: int | None = getattr(_local, "limit", None)
    if limit is not None:
        return limit
    value = _setting[0]
    if value is None:
        value = _setting[0] = _default()
    return value


def set_num_threads(count: int | None) -> None:
    """Set the threads of robokin's batched kernels for the whole process.

    Args:
        count: A positive number of threads, or None for the default (the ``ROBOKIN_NUM_THREADS``
            environment variable, else every core this process may run on).

    Raises:
        InputError: ``count`` is not a positive integer (or None).

    Results do not depend on it: every target is solved by the same code in any thread.
    """
    _setting[0] = None if count is None else _check(count, "count")


@contextmanager
def limit_threads(count: int) -> Iterator[None]:
    """Within the block, batched calls made from the calling thread use at most ``count`` threads.

    For code that runs its own parallelism (a process pool, Dask workers, a thread per request):
    ``with robokin.limit_threads(1): ...`` keeps robokin's kernels from competing with it.

    Raises:
        InputError: ``count`` is not a positive integer.
    """
    value = _check(count, "count")
    previous = getattr(_local, "limit", None)
    _local.limit = value if previous is None else min(previous, value)
    try:
        yield
    finally:
        _local.limit = previous


def _executor(workers: int) -> ThreadPoolExecutor:
    from concurrent.futures import ThreadPoolExecutor

    with _pool_lock:
        if _pool and _pool[0][1] >= workers:
            return _pool[0][0]
        # A larger pool replaces a smaller one. The old one is not shut down (a batch running in
        # another thread may still submit to it); its idle threads end once it is collected.
        pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="robokin")
        _pool[:] = [(pool, workers)]
        return pool


def _in_span(fn: Callable[[int, int], _R], start: int, stop: int) -> _R:
    _local.limit = 1  # a span never splits again (the pool's threads would wait on each other)
    return fn(start, stop)


def run_spans(fn: Callable[[int, int], _R], count: int, *, min_span: int = MIN_SPAN) -> list[_R]:
    """``fn(start, stop)`` over equal spans of ``range(count)``, on up to :func:`get_num_threads` threads.

    ``fn`` must touch only its own span of any shared output (the kernels write rows
    ``start … stop − 1``). One span, run in the calling thread, when the batch is small
    (fewer than ``min_span`` targets per thread; default :data:`MIN_SPAN`, for targets of a
    few µs each) or one thread is allowed.

    Returns:
        The spans' results, in span order.
    """
    threads = min(get_num_threads(), count // max(1, min_span))
    if threads <= 1:
        return [fn(0, count)]
    bounds = [count * k // threads for k in range(threads + 1)]
    pool = _executor(threads)
    futures = [pool.submit(_in_span, fn, bounds[k], bounds[k + 1]) for k in range(1, threads)]
    results = [fn(bounds[0], bounds[1])]  # the calling thread takes the first span
    results.extend(future.result() for future in futures)
    return results
