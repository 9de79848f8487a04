"""The one decorator every kernel is compiled with."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any, TypeVar

import numba

from ..errors import RobokinWarning

F = TypeVar("F", bound=Callable[..., Any])

#: Compiled once per machine (``cache=True`` writes beside the module, or to numba's per-user
#: cache directory when the installation is read-only), releasing the GIL so that threads
#: scale, with numpy's floating-point semantics (no ``fastmath``: results equal the uncompiled
#: source to rounding).
_OPTIONS: dict[str, Any] = {"nogil": True, "error_model": "numpy"}

_warned = False


def jit(fn: F) -> F:
    """Compile ``fn`` with robokin's kernel options (``numba.njit(cache=True, nogil=True)``).

    Where numba finds no writable place for its cache (a read-only installation without a
    writable home directory or ``NUMBA_CACHE_DIR``), the kernels are compiled in memory for each
    session instead, with one :class:`robokin.RobokinWarning` that says how to keep them.
    """
    global _warned
    try:
        return numba.njit(cache=True, **_OPTIONS)(fn)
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
                stacklevel=2,
            )
        return numba.njit(cache=False, **_OPTIONS)(fn)
