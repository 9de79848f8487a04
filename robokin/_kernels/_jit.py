"""The one decorator every kernel is compiled with."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any, TypeVar, overload

import numba

from ..errors import RobokinWarning

F = TypeVar("F", bound=Callable[..., Any])

#: Compiled once per machine (``cache=True`` writes beside the module, or to numba's per-user
#: cache directory when the installation is read-only), releasing the GIL so that threads
#: scale, with numpy's floating-point semantics (no ``fastmath``: results equal the uncompiled
#: source to rounding).
_OPTIONS: dict[str, Any] = {"nogil": True, "error_model": "numpy"}

_warned = False


@overload
def jit(fn: F) -> F: ...


@overload
def jit(*, inline: bool) -> Callable[[F], F]: ...


def jit(fn: F | None = None, *, inline: bool = False) -> Any:
    """Compile ``fn`` with robokin's kernel options (``numba.njit(cache=True, nogil=True)``).

    ``@jit(inline=True)`` marks a small helper that numba inlines into its callers
    (``inline="always"``, at numba's level, before LLVM): the array arguments of a call then need
    no reference counting, which is atomic and cost 10–15 % of the closed-form trees' batch
    (measured with ``perf``; with the helpers of the per-leaf check inlined, 2.7 against 3.4 µs
    per PUMA 560 target). Reserved for helpers called in inner loops: inlining copies the code.

    Where numba finds no writable place for its cache (a read-only installation without a
    writable home directory or ``NUMBA_CACHE_DIR``), the kernels are compiled in memory for each
    session instead, with one :class:`robokin.RobokinWarning` that says how to keep them.
    """
    if fn is None:  # @jit(inline=True)
        return lambda f: _compile(f, inline)
    return _compile(fn, inline)


def _compile(fn: F, inline: bool) -> F:
    options = {**_OPTIONS, "inline": "always"} if inline else _OPTIONS
    global _warned
    try:
        return numba.njit(cache=True, **options)(fn)
    except RuntimeError as exc:  # numba: "cannot cache function ...: no locator available"
        if "cache" not in str(exc):
            raise
        if not _warned:
            _warned = True
            warnings.warn(
                "robokin's compiled kernels cannot be cached here (numba found no writable cache "
                f"directory: {exc}); they are compiled again in every session, which makes the "
                "first calls slow. Set NUMBA_CACHE_DIR to a writable directory to keep them.",
                RobokinWarning,
                stacklevel=3,
            )
        return numba.njit(cache=False, **options)(fn)
