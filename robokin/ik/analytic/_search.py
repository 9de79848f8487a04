"""6R arms with only two intersecting axes at one end: a 1-D search over one joint (IK-Geo).

When two consecutive axes at one end of a 6R arm meet in a point and no three do, no closed
form applies, but fixing one more joint leaves subproblems (Elias & Wen, "Unified robot inverse
kinematics using subproblem decomposition", the 1-D search family):

* :class:`WristPairSearch` — axes 5 and 6 meet at P. P is fixed by joints 5 and 6, so
  e^[S₁]θ1 ⋯ e^[S₄]θ4 P = T M⁻¹ P. For each θ4, subproblem 5 gives up to four (θ1, θ2, θ3);
  then R₅R₆ = R_w = (R₁R₂R₃R₄)ᵀ R_T R_Mᵀ must hold, which needs the scalar
  e(θ4) = k₅·(R_w k₆) − k₅·k₆ to vanish (R₅ keeps k₅, R₆ keeps k₆). θ5, θ6 then follow by
  subproblem 1.
* :class:`ShoulderPairSearch` — axes 1 and 2 meet at S; the mirror image: joints 3–6 carry
  M T⁻¹ S to S; the search runs over θ6, subproblem 5 gives (θ3, θ4, θ5) and
  e(θ6) = k₂·(R₁₂ᵀ k₁) − k₁·k₂ with R₁₂ = R_T R_Mᵀ (R₃R₄R₅R₆)ᵀ.

Finding every zero of e (vectorised over targets and samples):

1. **Sampling**: e on ``samples`` evenly spaced values of the searched angle, per root slot of
   subproblem 5.
2. **Bracketing**: between consecutive samples each slot is continued to the slot of the next
   sample nearest in (θ1, θ2, θ3), so swaps of the root order do not hide a sign change; a sign
   change along a continued slot whose joint values jump by less than a continuity bound is a
   bracket.
3. **Polishing**: Illinois (modified regula falsi) steps on every bracket at once, the slot
   re-chosen at each step as the root nearest the bracket's; then the base class polishes the
   leaves by Newton–Raphson on the true chain and checks every one against the target.

Up to 16 solutions, labelled ``("search-i",)`` in order of the searched angle. The completeness
estimate (:meth:`_SearchFamily.search_report`) counts near-misses: local minima of |e| along a
continued slot without a sign change that come within ``graze`` of zero — a pair of zeros
closer together than the sample spacing, which the search would miss.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..._chain import Chain
from ...typing import FloatArray
from .._base import register_solver
from ._families import _matrices, rotation_about, self_test
from ._frames import Target
from ._geometry import AxisMatcher, IdealAxes
from ._options import AnalyticSettings
from ._solver import ClosedFormSolver, Emit
from ._subproblems import Ops, Vectorised, rotate, sp1, three_joint_position

__all__ = ["SAMPLES", "SearchReport", "ShoulderPairSearch", "WristPairSearch"]

#: Samples of the searched angle over one turn.
SAMPLES = 256
# Illinois steps on each bracket (each at least halves the bracket's error after the first).
_STEPS = 24
# Largest jump [rad] of the subproblem-5 joints between continued samples of one branch.
_CONTINUOUS = 0.6
_SLOTS = 16
# Bisection steps that locate a fold of subproblem 5's roots within a sample interval.
_FOLD_STEPS = 30


@dataclass(frozen=True)
class SearchReport:
    """How the 1-D search went for one target.

    Attributes:
        samples: Samples of the searched angle.
        brackets: Sign changes found (each polished into a candidate solution).
        grazes: Local minima of |e| below the graze threshold without a sign change: each may
            hide a pair of zeros the sampling could not separate (0 means the search is complete
            to the sampling's resolution).
        complete: ``grazes == 0`` and no more than 16 brackets.
    """

    samples: int
    brackets: int
    grazes: int
    complete: bool


class _SearchFamily(ClosedFormSolver):
    """Two intersecting axes at one end, a 1-D search over the joint at the other end."""

    branches: ClassVar[tuple[tuple[str, ...], ...]] = tuple((f"search-{i + 1}",) for i in range(_SLOTS))
    depth: ClassVar[int] = 4
    _pair: ClassVar[tuple[int, int]]
    _sp5: ClassVar[tuple[int, int, int]]
    _searched: ClassVar[int]
    _what: ClassVar[str]

    def __init__(
        self, chain: Chain, ideal: IdealAxes, settings: AnalyticSettings, centre: FloatArray
    ) -> None:
        super().__init__(chain, ideal, settings)
        self._k = ideal.directions.copy()
        self._c = ideal.points.copy()
        self._centre = np.asarray(centre, dtype=np.float64)
        self._home = np.asarray(ideal.home, dtype=np.float64)
        self._home_inv = np.linalg.inv(self._home)
        self._tol5 = 1e-8 * ideal.scale * ideal.scale
        self._grid = np.linspace(-np.pi, np.pi, SAMPLES, endpoint=False)
        self.samples = SAMPLES
        self.match_note = f"{self.match_note}; 1-D search over joint {self._searched + 1} ({SAMPLES} samples)"

    @classmethod
    def _match(cls, chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> Any:
        matcher.structure("RRRRRR")
        centre = matcher.intersecting(list(cls._pair), cls._what)
        solver = cls(chain, matcher.finish(), settings, centre)
        self_test(solver, samples=12, allowed=6)  # the search may miss a few (see above)
        return solver

    # ------------------------------------------------------------------ the scalar error

    @abstractmethod
    def _ends(self, R: FloatArray, p: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(x (N, 3), y (N, 3))``: the point carried by the four joints (θ_search = 0) and its goal."""

    @abstractmethod
    def _rest(self, R: FloatArray, angles: FloatArray, ref: FloatArray) -> tuple[FloatArray, FloatArray, Any]:
        """``(error, pair angles (..., 2), singular)`` given the four solved joints ``(..., 4)``."""

    def _evaluate(
        self, R: FloatArray, x: FloatArray, y: FloatArray, theta: FloatArray
    ) -> tuple[FloatArray, np.ndarray, np.ndarray]:
        """Subproblem 5 at searched values ``theta (M,)`` for targets ``(M, ...)``.

        Returns:
            ``(angles (M, 4, 4), ok (M, 4), singular (M, 4))``: the four joints of the search,
            in joint order, per root slot.
        """
        s = self._searched
        xs = self._c[s] + rotate(self._k[s], theta, x - self._c[s])
        idx = list(self._sp5)
        pos, ok, singular = three_joint_position(self._k[idx], self._c[idx], xs, y, self._tol5)
        order = sorted((*idx, s))
        angles = np.empty((*pos.shape[:-1], 4))
        for col, j in enumerate(order):
            angles[..., col] = pos[..., idx.index(j)] if j != s else theta[..., None]
        return angles, ok, singular

    # ------------------------------------------------------------------ the search

    def _search(
        self, R: FloatArray, p: FloatArray, ref: FloatArray
    ) -> tuple[FloatArray, np.ndarray, np.ndarray, FloatArray]:
        """All zeros for ``(N,)`` targets: ``(q (N, 16, 6), ok (N, 16), singular (N, 16), report (N, 3))``."""
        n, S = R.shape[0], SAMPLES
        x, y = self._ends(R, p)
        grid = np.broadcast_to(self._grid, (n, S))
        rep = np.repeat(np.arange(n), S)
        angles, ok, _ = self._evaluate(R[rep], x[rep], y[rep], grid.ravel())
        err, _, _ = self._rest(R[rep][:, None], angles, ref[rep][:, None])
        angles, ok, err = angles.reshape(n, S, 4, 4), ok.reshape(n, S, 4), err.reshape(n, S, 4)
        # Continue each slot to the nearest slot of the next sample (cyclically).
        nxt = np.roll(angles, -1, axis=1)
        d = np.abs((angles[:, :, :, None, :] - nxt[:, :, None, :, :] + np.pi) % (2 * np.pi) - np.pi).max(-1)
        ok_next = np.roll(ok, -1, axis=1)
        d = np.where(ok_next[:, :, None, :], d, np.inf)
        succ = np.argmin(d, axis=-1)  # (n, S, 4)
        jump = np.take_along_axis(d, succ[..., None], -1)[..., 0]
        e_next = np.take_along_axis(np.roll(err, -1, axis=1), succ, -1)
        linked = ok & (jump < _CONTINUOUS)
        bracket = linked & (np.sign(err) != np.sign(e_next))
        report = np.zeros((n, 3))
        report[:, 0] = bracket.sum(axis=(1, 2))
        # Grazes: |e| at a local minimum (along the continued slot) close to zero, no sign change.
        e_prev_idx = np.argmin(
            np.where(
                np.roll(ok, 1, axis=1)[:, :, :, None],
                np.abs(
                    (np.roll(angles, 1, axis=1)[:, :, :, None, :] - angles[:, :, None, :, :] + np.pi)
                    % (2 * np.pi)
                    - np.pi
                ).max(-1),
                np.inf,
            ),
            axis=2,
        )  # for each current slot, the previous sample's slot nearest to it
        e_prev = np.take_along_axis(np.roll(err, 1, axis=1), e_prev_idx, -1)
        scale = np.maximum(np.abs(err).max(axis=(1, 2), initial=0.0), 1e-12)[:, None, None]
        graze = ok & linked & ~bracket & (np.abs(err) < np.abs(e_prev)) & (np.abs(err) < np.abs(e_next))
        graze &= (np.sign(err) == np.sign(e_prev)) & (np.abs(err) < 0.02 * scale)
        report[:, 1] = graze.sum(axis=(1, 2))
        # Polish every bracket at once (Illinois steps), re-choosing the slot nearest the bracket's.
        ti, si, ki = np.nonzero(bracket)
        out_q = np.zeros((n, _SLOTS, 6))
        out_ok = np.zeros((n, _SLOTS), bool)
        out_sing = np.zeros((n, _SLOTS), bool)
        step = 2 * np.pi / S
        a, b = self._grid[si], self._grid[si] + step
        fa, fb = err[ti, si, ki], e_next[ti, si, ki]
        track = angles[ti, si, ki]  # (m, 4)
        # Folds: two roots of subproblem 5 that merge between samples (a branch pair ends, or
        # begins) join one curve; a sign change between them is a zero on one of the two.
        has_pred = np.zeros_like(ok)
        t_l, s_l, k_l = np.nonzero(linked)
        has_pred[t_l, (s_l + 1) % S, succ[t_l, s_l, k_l]] = True
        extra = [self._folds(R, x, y, ref, angles, ok, err, ~linked & ok, +1)]
        extra.append(self._folds(R, x, y, ref, angles, ok, err, ~has_pred & ok, -1))
        extra.append(self._grazes(R, x, y, ref, angles, err, graze))
        for fti, fa_, fb_, ffa, ffb, ftrack in extra:
            ti = np.concatenate((ti, fti))
            a, b, fa, fb = (np.concatenate(v) for v in ((a, fa_), (b, fb_), (fa, ffa), (fb, ffb)))
            track = np.concatenate((track, ftrack))
        m = ti.size
        report[:, 0] = np.bincount(ti, minlength=n)
        if m == 0:
            return out_q, out_ok, out_sing, report
        Rm, xm, ym, refm = R[ti], x[ti], y[ti], ref[ti]
        side = np.zeros(m)
        bad = np.zeros(m, bool)
        for _ in range(_STEPS):
            c = np.where(fa != fb, (a * fb - b * fa) / np.where(fa != fb, fb - fa, 1.0), 0.5 * (a + b))
            c = np.clip(c, np.minimum(a, b), np.maximum(a, b))
            ang, okc, _ = self._evaluate(Rm, xm, ym, c)
            dist = np.abs((ang - track[:, None, :] + np.pi) % (2 * np.pi) - np.pi).max(-1)
            dist = np.where(okc, dist, np.inf)
            pick = np.argmin(dist, axis=-1)
            lost = ~np.isfinite(dist[np.arange(m), pick])
            ang_c = ang[np.arange(m), pick]
            fc, _, _ = self._rest(Rm[:, None], ang_c[:, None], refm[:, None])
            bad |= lost  # the branch ended inside the bracket: not a zero of one branch
            fc = np.where(lost, fa, fc[:, 0])
            track = np.where(lost[:, None], track, ang_c)
            left = (np.sign(fc) == np.sign(fa)) | lost
            # Illinois: halve the stale end's value when the same end is kept twice.
            fb = np.where(left & (side > 0), 0.5 * fb, fb)
            fa = np.where(~left & (side < 0), 0.5 * fa, fa)
            a, fa = np.where(left, c, a), np.where(left, fc, fa)
            b, fb = np.where(left, b, c), np.where(left, fb, fc)
            side = np.where(left, 1.0, -1.0)
        err_c, pair, singular = self._rest(Rm[:, None], track[:, None], refm[:, None])
        full = np.empty((m, 6))
        search_cols = sorted((*self._sp5, self._searched))
        full[:, search_cols] = track
        full[:, list(self._pair)] = pair[:, 0]
        # Only true zeros go on (the base class checks the pose and polishes them).
        zero = ~bad & (np.abs(err_c[:, 0]) <= 1e-6)
        ti, full, singular = ti[zero], full[zero], np.asarray(singular)[zero]
        m = ti.size
        # Slots: per target in order of the searched angle.
        order = np.lexsort((full[:, self._searched], ti))
        ti_sorted = ti[order]
        rank = np.arange(m) - np.searchsorted(ti_sorted, ti_sorted)
        keep = rank < _SLOTS
        rows, slots = ti_sorted[keep], rank[keep]
        out_q[rows, slots] = full[order][keep]
        out_ok[rows, slots] = True
        out_sing[rows, slots] = singular[order, 0][keep]
        return out_q, out_ok, out_sing, report

    def _folds(
        self,
        R: FloatArray,
        x: FloatArray,
        y: FloatArray,
        ref: FloatArray,
        angles: FloatArray,
        ok: np.ndarray,
        err: FloatArray,
        open_end: np.ndarray,
        direction: int,
    ) -> tuple[np.ndarray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """Brackets on the pairs of roots that merge between two samples (folds).

        The pair ends between a sample and the next (``direction`` +1) or begins after the
        previous one (−1): the fold is found by bisection, then the zero lies on the branch
        whose error changes sign between the sample and the fold.

        Returns:
            ``(target index, a, b, e(a), e(b), joints at a)`` per bracket.
        """
        S = self._grid.size
        step = 2 * np.pi / S
        d = np.abs((angles[:, :, :, None, :] - angles[:, :, None, :, :] + np.pi) % (2 * np.pi) - np.pi).max(
            -1
        )
        usable = open_end[:, :, :, None] & open_end[:, :, None, :]
        d = np.where(usable, d, np.inf)
        d[..., np.arange(4), np.arange(4)] = np.inf
        partner = np.argmin(d, axis=-1)
        mutual = np.take_along_axis(partner, partner, -1) == np.arange(4)
        t, si, ka = np.nonzero(open_end & mutual & (np.arange(4) < partner) & np.isfinite(d.min(-1)))
        kb = partner[t, si, ka]
        ea, eb = err[t, si, ka], err[t, si, kb]
        change = np.sign(ea) != np.sign(eb)
        t, si, ka, kb, ea, eb = t[change], si[change], ka[change], kb[change], ea[change], eb[change]
        empty = np.zeros(0)
        if t.size == 0:
            return t, empty, empty, empty, empty, np.zeros((0, 4))
        start = self._grid[si]
        lo, hi = start.copy(), start + direction * step
        track_a, track_b = angles[t, si, ka], angles[t, si, kb]
        Rm, xm, ym = R[t], x[t], y[t]
        rows = np.arange(t.size)
        for _ in range(_FOLD_STEPS):
            mid = 0.5 * (lo + hi)
            ang, okm, _ = self._evaluate(Rm, xm, ym, mid)
            da = np.where(okm, np.abs((ang - track_a[:, None] + np.pi) % (2 * np.pi) - np.pi).max(-1), np.inf)
            pa = np.argmin(da, axis=-1)
            db = np.where(okm, np.abs((ang - track_b[:, None] + np.pi) % (2 * np.pi) - np.pi).max(-1), np.inf)
            db[rows, pa] = np.inf
            pb = np.argmin(db, axis=-1)
            alive = np.isfinite(da[rows, pa]) & np.isfinite(db[rows, pb])
            track_a = np.where(alive[:, None], ang[rows, pa], track_a)
            track_b = np.where(alive[:, None], ang[rows, pb], track_b)
            lo, hi = np.where(alive, mid, lo), np.where(alive, hi, mid)
        fold_a, _, _ = self._rest(Rm[:, None], track_a[:, None], ref[t][:, None])
        on_a = np.sign(fold_a[:, 0]) != np.sign(ea)
        end_e = np.where(
            on_a, fold_a[:, 0], self._rest(Rm[:, None], track_b[:, None], ref[t][:, None])[0][:, 0]
        )
        first = np.where(on_a[:, None], angles[t, si, ka], angles[t, si, kb])
        return t, start, lo, np.where(on_a, ea, eb), end_e, first

    def _track(
        self,
        Rm: FloatArray,
        xm: FloatArray,
        ym: FloatArray,
        refm: FloatArray,
        theta: FloatArray,
        track: FloatArray,
    ) -> tuple[FloatArray, FloatArray, np.ndarray]:
        """The branch nearest ``track (m, 4)`` at ``theta (m,)``: ``(joints (m, 4), e (m,), found (m,))``."""
        rows = np.arange(theta.size)
        ang, okc, _ = self._evaluate(Rm, xm, ym, theta)
        dist = np.where(okc, np.abs((ang - track[:, None, :] + np.pi) % (2 * np.pi) - np.pi).max(-1), np.inf)
        pick = np.argmin(dist, axis=-1)
        found = np.isfinite(dist[rows, pick])
        joints = np.where(found[:, None], ang[rows, pick], track)
        e, _, _ = self._rest(Rm[:, None], joints[:, None], refm[:, None])
        return joints, e[:, 0], found

    def _grazes(
        self,
        R: FloatArray,
        x: FloatArray,
        y: FloatArray,
        ref: FloatArray,
        angles: FloatArray,
        err: FloatArray,
        graze: np.ndarray,
    ) -> tuple[np.ndarray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """Brackets from the near-misses (grazes) of the sampled error.

        A golden-section search finds the extremum of e between the neighbouring samples; past
        zero it splits into two brackets, at zero it is a double root.
        """
        t, si, k = np.nonzero(graze)
        empty = np.zeros(0)
        if t.size == 0:
            return t, empty, empty, empty, empty, np.zeros((0, 4))
        step = 2 * np.pi / self._grid.size
        sign = np.sign(err[t, si, k])
        Rm, xm, ym, refm = R[t], x[t], y[t], ref[t]
        track = angles[t, si, k]
        lo, hi = self._grid[si] - step, self._grid[si] + step
        golden = 0.5 * (np.sqrt(5.0) - 1.0)
        for _ in range(_FOLD_STEPS):
            c1, c2 = hi - golden * (hi - lo), lo + golden * (hi - lo)
            j1, e1, f1 = self._track(Rm, xm, ym, refm, c1, track)
            j2, e2, f2 = self._track(Rm, xm, ym, refm, c2, track)
            v1 = np.where(f1, sign * e1, np.inf)
            v2 = np.where(f2, sign * e2, np.inf)
            left = v1 < v2
            hi, lo = np.where(left, c2, hi), np.where(left, lo, c1)
            track = np.where(left[:, None], j1, j2)
        best = 0.5 * (lo + hi)
        joints, e_best, _ = self._track(Rm, xm, ym, refm, best, track)
        crossed = np.sign(e_best) != sign
        # Two brackets where the extremum crosses zero, [θᵢ₋₁, θ*] and [θ*, θᵢ₊₁]; else θ* itself
        # (a double root or a near miss: the zero test after polishing decides).
        a = np.concatenate((np.where(crossed, self._grid[si] - step, best), best[crossed]))
        b = np.concatenate((best, self._grid[si][crossed] + step))
        ends = np.concatenate(
            (np.where(crossed, self._track(Rm, xm, ym, refm, self._grid[si] - step, track)[1], e_best),)
        )
        after = self._track(
            Rm[crossed],
            xm[crossed],
            ym[crossed],
            refm[crossed],
            self._grid[si][crossed] + step,
            joints[crossed],
        )[1]
        fa = np.concatenate((ends, e_best[crossed]))
        fb = np.concatenate((e_best, after))
        return np.concatenate((t, t[crossed])), a, b, fa, fb, np.concatenate((joints, joints[crossed]))

    def search_report(self, T_base_target: FloatArray) -> SearchReport:
        """The completeness estimate of the search for one ``(4, 4)`` target."""
        T = np.asarray(T_base_target, dtype=np.float64)
        R, p = T[None, :3, :3], T[None, :3, 3]
        _, _, _, report = self._search(R, p, np.zeros((1, 6)))
        brackets, grazes = int(report[0, 0]), int(report[0, 1])
        return SearchReport(SAMPLES, brackets, grazes, grazes == 0 and brackets <= _SLOTS)

    def _tree(self, ops: Ops, target: Target, ref: Sequence[tuple[Any, Any]], emit: Emit) -> None:
        R, p = _matrices(target)
        n = R.shape[0]
        refs = np.stack([np.broadcast_to(np.arctan2(s, c), (n,)) for c, s in ref], axis=-1)
        q, ok, singular, _ = self._search(R, p, refs)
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
    auto: ClassVar[bool] = False  # opt in by name: slower than the families auto picks
    _pair = (4, 5)
    _sp5 = (0, 1, 2)
    _searched = 3
    _what = "the wrist point"

    def _ends(self, R: FloatArray, p: FloatArray) -> tuple[FloatArray, FloatArray]:
        w = self._home_inv[:3, :3] @ self._centre + self._home_inv[:3, 3]
        return np.broadcast_to(self._centre, p.shape), np.einsum("nij,j->ni", R, w) + p

    def _rest(self, R: FloatArray, angles: FloatArray, ref: FloatArray) -> tuple[FloatArray, FloatArray, Any]:
        k = self._k
        R4 = rotation_about(k[0], angles[..., 0]) @ rotation_about(k[1], angles[..., 1])
        R4 = R4 @ rotation_about(k[2], angles[..., 2]) @ rotation_about(k[3], angles[..., 3])
        Rw = np.swapaxes(R4, -1, -2) @ R @ self._home[:3, :3].T
        k5, k6 = k[4], k[5]
        Rk6 = Rw @ k6
        err = Rk6 @ k5 - k5 @ k6
        shape = Rk6.shape
        t5, free5 = sp1(np.broadcast_to(k5, shape), np.broadcast_to(k6, shape), Rk6)
        t5 = np.where(free5, ref[..., 4], t5)
        helper = np.eye(3)[int(np.argmin(np.abs(k6)))]
        e = helper - (helper @ k6) * k6
        e = e / np.linalg.norm(e)
        back = rotate(np.broadcast_to(k5, shape), -t5, Rw @ e)  # R₆ e = R₅ᵀ R_w e
        t6, free6 = sp1(np.broadcast_to(k6, shape), np.broadcast_to(e, shape), back)
        t6 = np.where(free6, ref[..., 5], t6)
        return err, np.stack((t5, t6), axis=-1), free5 | free6


@register_solver
class ShoulderPairSearch(_SearchFamily):
    """6R arms whose first two axes meet (and no closed form applies): 1-D search over θ6."""

    name: ClassVar[str] = "search-shoulder-pair"
    auto: ClassVar[bool] = False  # opt in by name: slower than the families auto picks
    _pair = (0, 1)
    _sp5 = (2, 3, 4)
    _searched = 5
    _what = "the shoulder point"

    def _ends(self, R: FloatArray, p: FloatArray) -> tuple[FloatArray, FloatArray]:
        local = np.einsum("nji,nj->ni", R, self._centre - p)
        x = local @ self._home[:3, :3].T + self._home[:3, 3]
        return x, np.broadcast_to(self._centre, p.shape)

    def _rest(self, R: FloatArray, angles: FloatArray, ref: FloatArray) -> tuple[FloatArray, FloatArray, Any]:
        k = self._k
        R36 = rotation_about(k[2], angles[..., 0]) @ rotation_about(k[3], angles[..., 1])
        R36 = R36 @ rotation_about(k[4], angles[..., 2]) @ rotation_about(k[5], angles[..., 3])
        R12 = R @ self._home[:3, :3].T @ np.swapaxes(R36, -1, -2)
        k1, k2 = k[0], k[1]
        v = np.swapaxes(R12, -1, -2) @ k1  # R₂ᵀ k₁
        err = v @ k2 - k1 @ k2
        shape = v.shape
        t2, free2 = sp1(np.broadcast_to(k2, shape), v, np.broadcast_to(k1, shape))
        t2 = np.where(free2, ref[..., 1], t2)
        helper = np.eye(3)[int(np.argmin(np.abs(k1)))]
        e = helper - (helper @ k1) * k1
        e = e / np.linalg.norm(e)
        turned = rotate(np.broadcast_to(k2, shape), t2, np.broadcast_to(e, shape))
        t1, free1 = sp1(np.broadcast_to(k1, shape), turned, R12 @ e)
        t1 = np.where(free1, ref[..., 0], t1)
        return err, np.stack((t1, t2), axis=-1), free1 | free2
