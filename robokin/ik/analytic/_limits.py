"""Joint ranges and the conventions of reported joint values.

Revolute values are reported in (−π, π] when that value is within the joint's limits, otherwise as
the 2π-equivalent counted from the lower limit (so a range such as −45°…225° is used in full); a
value with no equivalent in range keeps its (−π, π] form and the solution is flagged as outside
the limits. Prismatic values are never changed.

The joint-space layer shared by every solver (:mod:`robokin.ik._joints`) provides the 2π
arithmetic and the "same solution" test used here; what stays in this module is the closed-form
solvers' own reporting convention above (a principal value first, then the equivalent counted
from the lower limit), which the numerical solvers' wrap windows do not follow.
"""

from __future__ import annotations

import math

import numpy as np

from ..._chain import Chain, JointType
from ...typing import FloatArray
from .._joints import TWO_PI, same_solution

__all__ = ["JointLimits"]

_TWO_PI = TWO_PI


class JointLimits:
    """The limits of a chain's joint variables, with a slack ``tolerance`` [rad or m].

    Attributes:
        revolute: ``(n,)`` True for revolute joints.
        prismatic: Indices of the prismatic joints.
        lower: ``(n,)`` lower limits (−inf where none).
        upper: ``(n,)`` upper limits (+inf where none).
        reference: ``(n,)`` the default value of a free joint: 0 clipped into the limits.
    """

    def __init__(self, chain: Chain, tolerance: float) -> None:
        self.tolerance = tolerance
        self.revolute = np.array([t is JointType.REVOLUTE for t in chain.joint_types])
        self.prismatic = np.flatnonzero(~self.revolute)
        self.lower = np.array(chain.lower, dtype=np.float64)
        self.upper = np.array(chain.upper, dtype=np.float64)
        lo_ok, hi_ok = np.isfinite(self.lower), np.isfinite(self.upper)
        self._has_start = self.revolute & (lo_ok | hi_ok)
        lo = np.where(lo_ok, self.lower, 0.0)
        hi = np.where(hi_ok, self.upper, 0.0)
        # Equivalents counted from the lower limit, or else down from the upper one.
        self._start = np.where(lo_ok, lo - tolerance, np.where(hi_ok, hi + tolerance - _TWO_PI, -math.pi))
        # Joints whose limits may exclude a value: prismatic ones, and revolute ones whose range does
        # not contain all of (−π, π].
        contains = (self.lower <= -math.pi) & (self.upper >= math.pi)
        self._checked = np.flatnonzero(~self.revolute | ~contains)
        self.reference = np.where(self.revolute, np.clip(0.0, self.lower, self.upper), 0.0)
        self._lo, self._hi = self.lower - tolerance, self.upper + tolerance
        # The fast path of wrap() (see there) applies to ranges containing (−π, π] or narrower than 2π.
        narrow = self.revolute & ~contains & lo_ok & hi_ok & (self._hi - self._lo < _TWO_PI)
        fast = bool(np.all(~self.revolute | contains | narrow))
        edge = np.where(narrow, self._hi, math.pi)
        #: The limits as the compiled :func:`robokin._kernels._closed_form.wrap` reads them.
        self.table = np.ascontiguousarray(
            np.stack((self._lo, self._hi, self._start, edge, self.revolute, self._has_start)).astype(
                np.float64
            )
        )
        self.mode = (1 if fast else 0) | (2 if self._checked.size else 0) | (4 if self.prismatic.size else 0)

    def wrap(self, q: FloatArray, *, principal: bool = False) -> tuple[FloatArray, np.ndarray]:
        """Revolute joints into (−π, π] if that is within the limits, else into the limits.

        The fast path writes each revolute value as e − ((e − q) mod 2π) ∈ (e − 2π, e]: e = π
        gives (−π, π] for ranges containing it; for a range narrower than 2π, e = upper (plus the
        slack) gives the one equivalent in range whenever there is one (which is the (−π, π] value
        if that fits), so only the lower limit needs checking. Other ranges (one-sided, or wider
        than 2π without containing (−π, π]) count equivalents from the lower limit. One compiled
        implementation (:func:`robokin._kernels._closed_form.wrap`) serves this method and the
        compiled trees.

        Args:
            q: ``(..., n)`` joint values (revolute ones in any 2π range).
            principal: The revolute values of ``q`` already lie in (−π, π] (as atan2 gives them).

        Returns:
            ``(..., n)`` values and ``(...)`` flags "every joint within its limits".
        """
        from ..._kernels._closed_form import wrap_rows

        rows = np.ascontiguousarray(q, dtype=np.float64).reshape(-1, q.shape[-1])
        out = np.empty_like(rows)
        within = np.empty(rows.shape[0], dtype=bool)
        wrap_rows(rows, self.table, self.mode, principal, out, within)
        return out.reshape(q.shape), within.reshape(q.shape[:-1])

    def equivalents(self, row: FloatArray) -> list[list[float]]:
        """Per joint, every in-range 2π-equivalent of a within-limits solution ``(n,)``.

        Joints without both limits (or prismatic ones) keep their single value.
        """
        choices = []
        for j, value in enumerate(row.tolist()):
            lo, hi = self.lower[j] - self.tolerance, self.upper[j] + self.tolerance
            if self.revolute[j] and np.isfinite(lo) and np.isfinite(hi):
                first = value - _TWO_PI * math.floor((value - lo) / _TWO_PI)
                choices.append([first + k * _TWO_PI for k in range(int((hi - first) // _TWO_PI) + 1)])
            else:
                choices.append([value])
        return choices

    def inside(self, row: FloatArray) -> np.ndarray:
        """``(n,)`` whether each joint of ``row`` (revolute ones modulo 2π) is within its limits."""
        lo, hi = self._lo, self._hi
        span = hi - lo
        wide = ~(span < _TWO_PI)  # also one-sided and unlimited ranges
        offset = np.mod(row - np.where(wide, 0.0, lo), _TWO_PI)
        periodic = wide | (offset <= np.where(wide, 0.0, span))
        return np.asarray(np.where(self.revolute, periodic, (row >= lo) & (row <= hi)))

    def slide(self, row: FloatArray, i: int, j: int, sign: float) -> float | None:
        """The shift t of smallest |t| that puts θi + t and θj − sign·t within their limits.

        For two revolute joints whose axes coincide (a singular wrist: only θi + sign·θj is
        determined), modulo 2π each. None when no shift fits both ranges.
        """
        intervals = []
        for joint, direction in ((i, 1.0), (j, -sign)):
            lo, hi = self._lo[joint] - row[joint], self._hi[joint] - row[joint]
            if not (np.isfinite(lo) and np.isfinite(hi)) or hi - lo >= _TWO_PI:
                intervals.append([(-math.inf, math.inf)])
                continue
            if direction < 0.0:  # θ − t ∈ [lower, upper] ⇔ t ∈ [θ − upper, θ − lower]
                lo, hi = -hi, -lo
            intervals.append([(lo + _TWO_PI * k, hi + _TWO_PI * k) for k in range(-3, 4)])
        best: float | None = None
        for a_lo, a_hi in intervals[0]:
            for b_lo, b_hi in intervals[1]:
                lo, hi = max(a_lo, b_lo), min(a_hi, b_hi)
                if lo <= hi:
                    t = min(max(0.0, lo), hi)
                    if best is None or abs(t) < abs(best):
                        best = t
        return best

    def nearest(self, q: FloatArray, ref: FloatArray) -> FloatArray:
        """Each revolute value as its 2π-equivalent nearest ``ref`` (broadcastable), if within limits.

        One compiled implementation (:func:`robokin._kernels._closed_form.nearest_rows`) serves this
        method and :meth:`ClosedFormSolver.solve`'s choice of the nearest solution.
        """
        from ..._kernels._closed_form import nearest_rows

        values = np.asarray(q, dtype=np.float64)
        seed = np.asarray(ref, dtype=np.float64)
        n = values.shape[-1]
        rows = np.ascontiguousarray(values).reshape(-1, n)
        if seed.ndim == 1:  # one seed for every row
            seeds, per = seed.reshape(1, n), max(rows.shape[0], 1)
        else:
            seeds, per = np.ascontiguousarray(np.broadcast_to(seed, values.shape)).reshape(-1, n), 1
        out = np.empty_like(rows)
        nearest_rows(rows, seeds, per, self.table, out)
        return out.reshape(values.shape)

    def same(self, a: FloatArray, b: FloatArray, tolerance: float = 1e-9) -> bool:
        """Whether two configurations agree (revolute joints modulo 2π) within ``tolerance``."""
        return bool(same_solution(a, b, self.revolute, tolerance))
