"""The one decorator every kernel is compiled with."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import numba

F = TypeVar("F", bound=Callable[..., Any])

#: Compiled once per machine (``cache=True`` writes beside the module, or to numba's per-user
#: cache directory when the installation is read-only), releasing the GIL so that threads
#: scale, with numpy's floating-point semantics (no ``fastmath``: results equal the uncompiled
#: source to rounding).
_OPTIONS: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy"}


def jit(fn: F) -> F:
    """Compile ``fn`` with robokin's kernel options (``numba.njit(cache=True, nogil=True)``)."""
    return numba.njit(**_OPTIONS)(fn)
