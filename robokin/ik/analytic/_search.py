"""6R arms with only two intersecting axes at one end: a 1-D search over one joint (IK-Geo).

When two consecutive axes at one end of a 6R arm meet in a point and no three do, no closed
form applies, but fixing one more joint leaves subproblems (Elias & Wen, "Unified robot inverse
kinematics using subproblem decomposition", the 1-D search family):

* :class:`WristPairSearch` — axes 5 and 6 meet at P. P is fixed by joints 5 and 6, so
  e^[S₁]θ1 ⋯ e^[S₄]θ4 P = T M⁻¹ P. For each θ4, subproblem 5 gives up to four (θ1, θ2, θ3);
  then R₅R₆ = R_w = (R₁R₂R₃R₄)ᵀ R_T R_Mᵀ must hold, which needs the scalar
  e(θ4) = k₅·(R_w k₆) − k₅·k₆ to vanish (R₅ keeps k₅, R₆ keeps k₆). θ5, θ6 then follow by
  subproblem 1.
* :class:`ShoulderPairSearch` — axes 1 and 2 meet at S: the same search on the reversed arm.
  T⁻¹ = M⁻¹ e^(−[S₆]θ6) ⋯ e^(−[S₁]θ1) is a 6R arm with screws −Ad_{M⁻¹} S₇₋ⱼ (axes −R_Mᵀ kⱼ
  through M⁻¹ cⱼ) and home M⁻¹ whose *last* two axes meet, so the search runs over θ3.

The search itself is one compiled kernel (:mod:`robokin._kernels._search`, which documents the
method): samples of the searched angle, halving of every sample interval where the roots of
subproblem 5 do not continue cleanly (folds, fast branches) or where |e| is small for how far the
joints move (a pair of close zeros), Illinois steps on every sign change, and Newton–Raphson on
the six joints of each candidate, kept only when the pose matches. Up to 16 solutions, labelled
``("search-i",)`` in order of the searched angle; a solution whose Jacobian is rank-deficient is
flagged singular. :meth:`_SearchFamily.search_report` gives the completeness estimate.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..._chain import Chain
from ...typing import FloatArray
from .._base import NotApplicable, register_solver
from ._families import self_test
from ._frames import Target
from ._geometry import AxisMatcher, IdealAxes
from ._options import AnalyticSettings
from ._solver import ClosedFormSolver, Emit
from ._subproblems import Ops, Vectorised

__all__ = ["SAMPLES", "SearchReport", "ShoulderPairSearch", "WristPairSearch"]

#: Samples of the searched angle over one turn (each interval is halved further where needed).
SAMPLES = 128
_SLOTS = 16


@dataclass(frozen=True)
class SearchReport:
    """How the 1-D search went for one target.

    Attributes:
        samples: Evenly spaced samples of the searched angle.
        halvings: Sample intervals halved because the roots of subproblem 5 did not continue
            cleanly across them (folds, fast branches) or |e| was small there.
        brackets: Candidates polished by Newton–Raphson (sign changes, fold roots, near-zeros).
        unresolved: Candidates whose Newton steps did not converge to a solution.
        solutions: Distinct solutions found.
        complete: No unresolved candidate and no more than 16 solutions: every zero the search
            located became a solution.
    """

    samples: int
    halvings: int
    brackets: int
    unresolved: int
    solutions: int
    complete: bool


def _matrices(target: Target) -> tuple[FloatArray, FloatArray]:
    """``(R (N, 3, 3), p (N, 3))`` of the target poses (floats give N = 1)."""
    t = target
    rows = [[t.r00, t.r01, t.r02], [t.r10, t.r11, t.r12], [t.r20, t.r21, t.r22]]
    R = np.moveaxis(np.array(rows, dtype=np.float64).reshape(3, 3, -1), -1, 0)
    p = np.array([t.p0, t.p1, t.p2], dtype=np.float64).reshape(3, -1).T
    return R, p


def _kernel() -> Any:
    """The compiled search (imported on first use: ``import robokin`` does not load numba)."""
    from ..._kernels._search import search_wrist_pair

    return search_wrist_pair


class _SearchFamily(ClosedFormSolver):
    """Two intersecting axes at one end, a 1-D search over a joint of the other three."""

    branches: ClassVar[tuple[tuple[str, ...], ...]] = tuple((f"search-{i + 1}",) for i in range(_SLOTS))
    depth: ClassVar[int] = 4
    _pair: ClassVar[tuple[int, int]]
    _what: ClassVar[str]
    _reversed: ClassVar[bool]

    def __init__(
        self, chain: Chain, ideal: IdealAxes, settings: AnalyticSettings, centre: FloatArray, off: int = 0
    ) -> None:
        super().__init__(chain, ideal, settings)
        self._off = off
        k = np.asarray(ideal.directions, dtype=np.float64)
        c = np.asarray(ideal.points, dtype=np.float64)
        home = np.asarray(ideal.home, dtype=np.float64)
        centre = np.asarray(centre, dtype=np.float64)
        if self._reversed:  # the reversed arm: axes −R_Mᵀ k through M⁻¹ c, home M⁻¹
            Rm, pm = home[:3, :3], home[:3, 3]
            k = np.negative(k[::-1] @ Rm)
            c = (c[::-1] - pm) @ Rm
            centre = (centre - pm) @ Rm
            home = np.asarray(np.linalg.inv(home), dtype=np.float64)
        self._k = np.ascontiguousarray(k)
        self._c = np.ascontiguousarray(c)
        self._home = np.ascontiguousarray(home)
        self._centre = np.ascontiguousarray(centre)
        self._scale = float(ideal.scale)
        self.samples = SAMPLES
        searched = (3 if off == 0 else 0) if not self._reversed else (2 if off == 0 else 5)
        #: 0-based index of the searched joint (in the chain's own order).
        self.searched_joint = searched
        self.match_note = (
            f"{self.match_note}; 1-D search over joint {searched + 1} "
            f"({SAMPLES} samples, intervals halved where needed)"
        )

    @classmethod
    def _match(cls, chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> Any:
        matcher.structure("RRRRRR")
        centre = matcher.intersecting(list(cls._pair), cls._what)
        ideal = matcher.finish()
        # Search the joint next to the pair; if the arm's axes make subproblem 5 degenerate
        # there (two of its axes parallel), the joint at the far end.
        solver = cls(chain, ideal, settings, centre, 0)
        try:
            self_test(solver)
        except NotApplicable:
            solver = cls(chain, ideal, settings, centre, 1)
            self_test(solver)
        return solver

    def _search(self, T: FloatArray) -> tuple[FloatArray, np.ndarray, np.ndarray, FloatArray]:
        """All solutions of ``(N, 4, 4)`` targets: ``(q (N, 16, 6), ok, singular (N, 16), report (N, 3))``."""
        T = np.ascontiguousarray(T, dtype=np.float64)
        n = T.shape[0]
        if self._reversed:
            Rt = np.swapaxes(T[:, :3, :3], -1, -2)
            inv = np.zeros_like(T)
            inv[:, :3, :3] = Rt
            inv[:, :3, 3] = -np.einsum("nij,nj->ni", Rt, T[:, :3, 3])
            inv[:, 3, 3] = 1.0
            T = inv
        q = np.empty((n, _SLOTS, 6))
        ok = np.empty((n, _SLOTS), dtype=bool)
        singular = np.empty((n, _SLOTS), dtype=bool)
        report = np.empty((n, 3))
        _kernel()(
            self._k,
            self._c,
            self._home,
            self._centre,
            T,
            SAMPLES,
            self._scale,
            q,
            ok,
            singular,
            report,
            self._off,
        )
        if self._reversed:
            q = q[..., ::-1]
        return q, ok, singular, report

    def search_report(self, T_base_target: FloatArray) -> SearchReport:
        """The completeness estimate of the search for one ``(4, 4)`` target."""
        T = np.asarray(T_base_target, dtype=np.float64).reshape(1, 4, 4)
        _, ok, _, report = self._search(T)
        solutions = int(ok[0].sum())
        candidates, halvings, unresolved = (int(v) for v in report[0])
        return SearchReport(
            SAMPLES, halvings, candidates, unresolved, solutions, unresolved == 0 and solutions <= _SLOTS
        )

    def _tree(self, ops: Ops, target: Target, ref: Sequence[tuple[Any, Any]], emit: Emit) -> None:
        R, p = _matrices(target)
        n = R.shape[0]
        T = np.zeros((n, 4, 4))
        T[:, :3, :3], T[:, :3, 3], T[:, 3, 3] = R, p, 1.0
        q, ok, singular, _ = self._search(T)
        c, s = np.cos(q), np.sin(q)
        if isinstance(ops, Vectorised):
            shape = (2,) * self.depth + (n,)
            values = []
            for j in range(6):
                values += [c[..., j].T.reshape(shape), s[..., j].T.reshape(shape)]
            emit((tuple(values), ok.T.reshape(shape), singular.T.reshape(shape)))
            return
        cs = np.stack((c[0], s[0]), axis=-1).reshape(_SLOTS, 12).tolist()
        for slot in range(_SLOTS):
            emit((tuple(cs[slot]), bool(ok[0, slot]), bool(singular[0, slot])))


@register_solver
class WristPairSearch(_SearchFamily):
    """6R arms whose last two axes meet (and no closed form applies): 1-D search over θ4."""

    name: ClassVar[str] = "search-wrist-pair"
    auto: ClassVar[bool] = False  # for one solution the numerical default is faster (ik)
    auto_all: ClassVar[bool] = True  # for every solution (ik_all), where it proves complete:
    auto_all_check: ClassVar[int] = 64  # a search can miss roots on some axes (iCub's neck)
    _pair = (4, 5)
    _what = "the wrist point"
    _reversed = False


@register_solver
class ShoulderPairSearch(_SearchFamily):
    """6R arms whose first two axes meet (and no closed form applies): 1-D search over θ3."""

    name: ClassVar[str] = "search-shoulder-pair"
    auto: ClassVar[bool] = False  # for one solution the numerical default is faster (ik)
    auto_all: ClassVar[bool] = True  # for every solution (ik_all), where it proves complete:
    auto_all_check: ClassVar[int] = 64  # a search can miss roots on some axes (iCub's neck)
    _pair = (0, 1)
    _what = "the shoulder point"
    _reversed = True
