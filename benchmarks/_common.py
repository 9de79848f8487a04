"""Timing helpers shared by the benchmarks: medians of repeated runs, printed as tables.

The UR5 and WAM screw models (MR Examples 4.5 and 4.7) are the tests' reference data
(``tests/reference.py``), re-exported here; run the benchmarks from the repository root.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence

from tests.reference import UR5_HOME, UR5_SPACE, WAM_BODY, WAM_HOME

__all__ = ["UR5_HOME", "UR5_SPACE", "WAM_BODY", "WAM_HOME", "median_seconds", "table"]


def median_seconds(fn: Callable[[], object], *, number: int, repeat: int = 15) -> float:
    """Median over ``repeat`` runs of the mean time of ``number`` calls [s]."""
    fn()  # warm-up
    samples = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        samples.append((time.perf_counter() - start) / number)
    return statistics.median(samples)


def table(title: str, header: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """A plain-text table with a title line."""
    cells = [list(map(str, header))] + [[str(c) for c in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    lines = [title, "  ".join(h.ljust(w) for h, w in zip(cells[0], widths, strict=True))]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) for r in cells[1:]]
    return "\n".join(lines)
