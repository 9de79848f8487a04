"""The 1-D search of 6R arms whose last two axes meet (IK-Geo's 1-D search family), compiled.

The arm: six revolute axes (unit directions ``k (6, 3)``, points ``c (6, 3)``), home pose M, axes
5 and 6 through one point P. Joints 5 and 6 do not move P, so joints 1–4 must carry P to
y = T M⁻¹ P. For a value of θ4 the point x = e^[S₄]θ4 P is known and joints 1–3 must carry x to y:
subproblem 5 (three circles). Relative to a point c₂ on axis 2,

    d₁ + R(k₁, −θ1) v₁ = R(k₂, θ2) (d₃ + R(k₃, θ3) v₃),
    d₁ = c₁ − c₂, v₁ = y − c₁, d₃ = c₃ − c₂, v₃ = x − c₃,

and the component along k₂ and the squared length of both sides do not depend on θ2: two
equations A u₁ + a₀ = B u₃ + b₀ in u = (cos θ, sin θ) (Rodrigues makes each linear in u). The
better-conditioned block is solved for its unit vector, and |u|² = 1 becomes a trigonometric
polynomial of degree 2 in the other angle: a quartic in t = tan(ψ/2) after a shift of the angle
that keeps the quartic's leading coefficient large (so θ = π is not special), solved in closed
form (Ferrari, complex arithmetic) and polished by Newton steps. θ2 follows by subproblem 1.
Each of the up to four roots gives R₁R₂R₃R₄ and the scalar error
e(θ4) = k₅·(R_w k₆) − k₅·k₆ with R_w = (R₁R₂R₃R₄)ᵀ R_T R_Mᵀ, which vanishes exactly when
subproblem 1 gives θ5 and θ6 with R₅R₆ = R_w.

Every zero of e along every branch of subproblem 5, from ``samples`` evenly spaced values of θ4:

* **continuation**: the roots of neighbouring samples are paired by mutual nearness (max of the
  wrapped differences of θ1–θ3). An interval is *clean* when both ends have as many roots and
  every pair moves less than ``_STEP``;
* **halving**: an interval that is not clean — a fold (two roots of subproblem 5 merge), or a
  branch that moves fast (θ2 whirls near an axis) — is halved, down to ``_DEPTH`` halvings; so is
  a clean interval whose e keeps its sign but comes within ``_CURVE`` · (joint motion)² of zero
  (e'' is bounded by the squared motion, so only there can two close zeros hide);
* **brackets**: a sign change along a continued pair is located by Illinois steps in θ4; at the
  finest level the roots left without a continuation (a fold) are paired on their own side, and
  a sign change between them, or a near-zero e at them, is a candidate too.

Each candidate (θ1–θ4, θ5 and θ6 by subproblem 1) is polished by Newton–Raphson on the six joints
of the arm itself, kept when the pose matches to ``_CONVERGED`` (one more step after that, so the
joints are at rounding too) and it is not a duplicate: no false solution is returned.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from ._subproblems import rotate_cs as _rc
from ._subproblems import three_circles_cs
from ._subproblems import wrap_angle as _wrap

__all__ = ["search_wrist_pair"]

#: Most solutions of a 6R arm.
SLOTS = 16
# Columns of a root row: θ1–θ3, their (cos, sin) (the layout of three_circles_cs), then e.
_E = 9
_ROW = 10
# Illinois steps locating a zero in θ4, and the |e| at which it counts as located.
_BRACKET = 10
_LOCATED = 1e-10
# |e| under which a root at a fold is a start for Newton.
_NEAR = 1e-3
# Most candidates polished per pose.
_CANDIDATES = 96
# Halvings of a sample interval where the roots do not continue cleanly (folds, fast branches).
_DEPTH = 8
# Largest joint motion [rad] across a clean interval.
_STEP = 0.25
# Bound on e'' per squared joint motion: a same-signed interval with min |e| under
# _CURVE · motion² is halved (a pair of zeros could hide in it).
_CURVE = 0.3
# Newton iterations on the six joints, and the pose residual (relative to the arm's scale)
# under which a polished candidate is a solution.
_NEWTON = 12
_CONVERGED = 1e-12
# Two polished solutions closer than this [rad] are one.
_SAME = 1e-7
# A Jacobian pivot ratio under this flags a solution singular.
_SINGULAR = 1e-9


@jit
def _dot(a: np.ndarray, b: np.ndarray) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@jit
def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@jit
def _mv(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """A v for a (3, 3) A (written out: small products beat a BLAS call)."""
    out = np.empty(3)
    for i in range(3):
        out[i] = A[i, 0] * v[0] + A[i, 1] * v[1] + A[i, 2] * v[2]
    return out


@jit
def _mm(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A B for (3, 3) matrices."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[0, j] + A[i, 1] * B[1, j] + A[i, 2] * B[2, j]
    return out


@jit
def _mtm(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Aᵀ B for (3, 3) matrices."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = A[0, i] * B[0, j] + A[1, i] * B[1, j] + A[2, i] * B[2, j]
    return out


@jit
def _mmt(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """A Bᵀ for (3, 3) matrices."""
    out = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = A[i, 0] * B[j, 0] + A[i, 1] * B[j, 1] + A[i, 2] * B[j, 2]
    return out


@jit
def _rot(k: np.ndarray, t: float) -> np.ndarray:
    """R(k, θ) (Rodrigues) as a (3, 3) array."""
    c, s = math.cos(t), math.sin(t)
    v = 1.0 - c
    x, y, z = k[0], k[1], k[2]
    R = np.empty((3, 3))
    R[0, 0] = c + x * x * v
    R[0, 1] = x * y * v - z * s
    R[0, 2] = x * z * v + y * s
    R[1, 0] = y * x * v + z * s
    R[1, 1] = c + y * y * v
    R[1, 2] = y * z * v - x * s
    R[2, 0] = z * x * v - y * s
    R[2, 1] = z * y * v + x * s
    R[2, 2] = c + z * z * v
    return R


@jit
def _column(
    k: np.ndarray,
    c: np.ndarray,
    P: np.ndarray,
    y: np.ndarray,
    Rd: np.ndarray,
    c4: float,
    s4: float,
    row: float,
    out: np.ndarray,
    work: np.ndarray,
    off: int,
) -> int:
    """Subproblem 5 and the error at a value θ of the searched joint (``c4`` = cos θ, ``s4`` = sin θ).

    ``off`` 0: joint 4 is searched, subproblem 5 solves joints 1–3; ``off`` 1: joint 1 is
    searched (joints 2–4 carry P to e^(−[S₁]θ1) y). Rows of ``out (4, 10)``: the three
    subproblem-5 angles in joint order, their (cos, sin) (:func:`three_circles_cs`), then e
    (column ``_E``). ``work`` is an ``(11, 5)`` scratch array. Returns the root count.
    """
    i0, i1, i2 = off, off + 1, off + 2
    if off == 0:  # x = e^[S₄]θ4 P, y as given
        x0, x1, x2 = _rc(k[3], c4, s4, P[0] - c[3, 0], P[1] - c[3, 1], P[2] - c[3, 2])
        x0, x1, x2 = x0 + c[3, 0], x1 + c[3, 1], x2 + c[3, 2]
        y0, y1, y2 = y[0], y[1], y[2]
    else:  # x = P, y ← e^(−[S₁]θ1) y
        x0, x1, x2 = P[0], P[1], P[2]
        y0, y1, y2 = _rc(k[0], c4, -s4, y[0] - c[0, 0], y[1] - c[0, 1], y[2] - c[0, 2])
        y0, y1, y2 = y0 + c[0, 0], y1 + c[0, 1], y2 + c[0, 2]
    d1, v1, d3, v3 = work[0], work[1], work[2], work[3]
    for i in range(3):
        d1[i], d3[i] = c[i0, i] - c[i1, i], c[i2, i] - c[i1, i]
    v1[0], v1[1], v1[2] = y0 - c[i0, 0], y1 - c[i0, 1], y2 - c[i0, 2]
    v3[0], v3[1], v3[2] = x0 - c[i2, 0], x1 - c[i2, 1], x2 - c[i2, 2]
    # Subproblem 5 (one source: robokin._kernels._subproblems) writes θ1–θ3 of each root.
    count = three_circles_cs(k[i0], k[i1], k[i2], d1, v1, d3, v3, row, out, work[4:11])
    if off == 0:
        h0, h1, h2 = _rc(k[3], c4, s4, k[4, 0], k[4, 1], k[4, 2])
    else:
        h0, h1, h2 = k[4, 0], k[4, 1], k[4, 2]
    k6 = k[5]
    g0 = Rd[0, 0] * k6[0] + Rd[0, 1] * k6[1] + Rd[0, 2] * k6[2]
    g1 = Rd[1, 0] * k6[0] + Rd[1, 1] * k6[1] + Rd[1, 2] * k6[2]
    g2 = Rd[2, 0] * k6[0] + Rd[2, 1] * k6[1] + Rd[2, 2] * k6[2]
    k56 = k[4, 0] * k6[0] + k[4, 1] * k6[1] + k[4, 2] * k6[2]
    n = 0
    for i in range(count):
        r = out[i]
        # e = (R₁R₂R₃R₄ k₅)·(R_d k₆) − k₅·k₆.
        u0, u1, u2 = _rc(k[i2], r[7], r[8], h0, h1, h2)
        u0, u1, u2 = _rc(k[i1], r[5], r[6], u0, u1, u2)
        u0, u1, u2 = _rc(k[i0], r[3], r[4], u0, u1, u2)
        if off == 1:
            u0, u1, u2 = _rc(k[0], c4, s4, u0, u1, u2)
        out[n, _E] = u0 * g0 + u1 * g1 + u2 * g2 - k56
        n += 1
    return n


@jit
def _turn(a: float, b: float) -> float:
    """|a − b| wrapped to [0, π] for angles a, b in [−π, π] (no modulo: this runs in every pairing)."""
    d = abs(a - b)
    return 2.0 * math.pi - d if d > math.pi else d


@jit
def _gap(a: np.ndarray, b: np.ndarray) -> float:
    """Joint distance of two roots: max of the wrapped differences of θ1, θ2 and θ3."""
    return max(_turn(a[0], b[0]), _turn(a[1], b[1]), _turn(a[2], b[2]))


@jit
def _add(cand: np.ndarray, n: int, a: np.ndarray, b: np.ndarray, ta: float, tb: float, s: float) -> int:
    """Append the candidate interpolated at fraction ``s`` from root a (θ4 = ta) to b (tb)."""
    if n >= cand.shape[0]:
        return n
    s = min(max(s, 0.0), 1.0)
    for j in range(3):
        cand[n, j] = a[j] + s * _wrap(b[j] - a[j])
    cand[n, 3] = ta + s * (tb - ta)
    return n + 1


@jit
def _bracket(
    k: np.ndarray,
    c: np.ndarray,
    P: np.ndarray,
    y: np.ndarray,
    Rd: np.ndarray,
    row: float,
    ra: np.ndarray,
    rb: np.ndarray,
    ta: float,
    tb: float,
    cand: np.ndarray,
    n: int,
    off: int,
    col: np.ndarray,
    work: np.ndarray,
    track: np.ndarray,
) -> int:
    """Append the zero of e on the branch from root ``ra`` (θ4 = ta) to ``rb`` (tb), of opposite signs.

    Illinois (modified regula falsi) steps, the branch followed by its nearest root: the zero
    is located in θ4 before the six-joint Newton steps, so that two zeros close together (near a
    double root) each get a start of their own. ``col (4, 10)``, ``work (11, 5)`` and
    ``track (10,)`` are scratch.
    """
    a, fa, b, fb = ta, ra[_E], tb, rb[_E]
    track[:] = ra
    side = 0
    t_best = ta
    for _ in range(_BRACKET):
        t = (a * fb - b * fa) / (fb - fa) if fb != fa else 0.5 * (a + b)
        m = _column(k, c, P, y, Rd, math.cos(t), math.sin(t), row, col, work, off)
        pick, near = -1, _STEP
        for i in range(m):
            g = _gap(col[i], track)
            if g < near:
                pick, near = i, g
        if pick < 0:
            break
        track[:] = col[pick]
        t_best = t
        fc = track[_E]
        if abs(fc) <= _LOCATED:
            break
        if (fc > 0.0) == (fa > 0.0):
            a, fa = t, fc
            if side == -1:
                fb *= 0.5
            side = -1
        else:
            b, fb = t, fc
            if side == 1:
                fa *= 0.5
            side = 1
    if t_best == ta:  # the branch was lost: fall back to interpolation
        return _add(cand, n, ra, rb, ta, tb, ra[_E] / (ra[_E] - rb[_E]))
    return _add(cand, n, track, track, t_best, t_best, 0.0)


@jit
def _interval(
    A: np.ndarray, na: int, B: np.ndarray, nb: int, pair: np.ndarray, loose: bool, gaps: np.ndarray
) -> bool:
    """Continue the roots of one sample to the next: ``pair[a]`` (−1: none); True when clean.

    Clean: as many roots on both sides, each the mutual nearest of one root of the other side
    (distance: :func:`_gap`) within ``_STEP``. With ``loose`` every mutual nearest pair is kept.
    ``gaps`` is a ``(4, 4)`` scratch array (the distances, computed once).
    """
    clean = na == nb
    for a in range(na):
        for b in range(nb):
            gaps[a, b] = _gap(A[a], B[b])
    for a in range(na):
        best, pick = np.inf, -1
        for b in range(nb):
            g = gaps[a, b]
            if g < best:
                best, pick = g, b
        mutual = False
        if pick >= 0:
            near, x_best = np.inf, -1
            for x in range(na):
                g = gaps[x, pick]
                if g < near:
                    near, x_best = g, x
            mutual = x_best == a
        if mutual and (loose or best <= _STEP):
            pair[a] = pick
        else:
            pair[a] = -1
            clean = False
    return clean


@jit
def _fk(
    k: np.ndarray, c: np.ndarray, M: np.ndarray, q: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(R (3, 3), p (3,), J (6, 6))``: tip pose and the space Jacobian's rows (ω, tip velocity).

    Product of exponentials: e^[S]θ moves a point x to c + R(k, θ)(x − c).
    """
    R = np.eye(3)
    Rj = np.empty((3, 3))
    tmp = np.empty((3, 3))
    t = np.zeros(3)
    J = np.empty((6, 6))
    for j in range(6):
        kj, cj = k[j], c[j]
        for i in range(3):
            J[i, j] = R[i, 0] * kj[0] + R[i, 1] * kj[1] + R[i, 2] * kj[2]  # ω = R k
        p0 = R[0, 0] * cj[0] + R[0, 1] * cj[1] + R[0, 2] * cj[2] + t[0]
        p1 = R[1, 0] * cj[0] + R[1, 1] * cj[1] + R[1, 2] * cj[2] + t[1]
        p2 = R[2, 0] * cj[0] + R[2, 1] * cj[1] + R[2, 2] * cj[2] + t[2]
        # v = −ω × point (the tip's velocity adds ω × p below).
        J[3, j] = p1 * J[2, j] - p2 * J[1, j]
        J[4, j] = p2 * J[0, j] - p0 * J[2, j]
        J[5, j] = p0 * J[1, j] - p1 * J[0, j]
        cs, sn = math.cos(q[j]), math.sin(q[j])
        v = 1.0 - cs
        x, y, z = kj[0], kj[1], kj[2]
        Rj[0, 0], Rj[0, 1], Rj[0, 2] = cs + x * x * v, x * y * v - z * sn, x * z * v + y * sn
        Rj[1, 0], Rj[1, 1], Rj[1, 2] = y * x * v + z * sn, cs + y * y * v, y * z * v - x * sn
        Rj[2, 0], Rj[2, 1], Rj[2, 2] = z * x * v - y * sn, z * y * v + x * sn, cs + z * z * v
        # t ← R (c − Rj c) + t, R ← R Rj.
        e0 = cj[0] - (Rj[0, 0] * cj[0] + Rj[0, 1] * cj[1] + Rj[0, 2] * cj[2])
        e1 = cj[1] - (Rj[1, 0] * cj[0] + Rj[1, 1] * cj[1] + Rj[1, 2] * cj[2])
        e2 = cj[2] - (Rj[2, 0] * cj[0] + Rj[2, 1] * cj[1] + Rj[2, 2] * cj[2])
        for i in range(3):
            t[i] += R[i, 0] * e0 + R[i, 1] * e1 + R[i, 2] * e2
        for i in range(3):
            for m in range(3):
                tmp[i, m] = R[i, 0] * Rj[0, m] + R[i, 1] * Rj[1, m] + R[i, 2] * Rj[2, m]
        R[:, :] = tmp
    p = np.empty(3)
    for i in range(3):
        p[i] = R[i, 0] * M[0, 3] + R[i, 1] * M[1, 3] + R[i, 2] * M[2, 3] + t[i]
    for j in range(6):
        w0, w1, w2 = J[0, j], J[1, j], J[2, j]
        J[3, j] += w1 * p[2] - w2 * p[1]
        J[4, j] += w2 * p[0] - w0 * p[2]
        J[5, j] += w0 * p[1] - w1 * p[0]
    return _mm(R, M[:3, :3]), p, J


@jit
def _solve6(J: np.ndarray, r: np.ndarray, dq: np.ndarray) -> float:
    """Solve J dq = r by Gaussian elimination with partial pivoting; returns min/max |pivot|."""
    A = J.copy()
    b = r.copy()
    small, large = np.inf, 0.0
    for col in range(6):
        piv = col
        for i in range(col + 1, 6):
            if abs(A[i, col]) > abs(A[piv, col]):
                piv = i
        if piv != col:
            for j in range(6):
                A[col, j], A[piv, j] = A[piv, j], A[col, j]
            b[col], b[piv] = b[piv], b[col]
        pv = A[col, col]
        small, large = min(small, abs(pv)), max(large, abs(pv))
        if pv == 0.0:
            dq[:] = 0.0
            return 0.0
        for i in range(col + 1, 6):
            f = A[i, col] / pv
            for j in range(col, 6):
                A[i, j] -= f * A[col, j]
            b[i] -= f * b[col]
    for i in range(5, -1, -1):
        s = b[i]
        for j in range(i + 1, 6):
            s -= A[i, j] * dq[j]
        dq[i] = s / A[i, i]
    return small / large if large > 0.0 else 0.0


@jit
def _residual(R: np.ndarray, p: np.ndarray, Rt: np.ndarray, pt: np.ndarray, r: np.ndarray) -> float:
    """Pose error as a space twist (ω from the skew part of R_T Rᵀ, then the position); its size."""
    E = _mmt(Rt, R)
    r[0] = 0.5 * (E[2, 1] - E[1, 2])
    r[1] = 0.5 * (E[0, 2] - E[2, 0])
    r[2] = 0.5 * (E[1, 0] - E[0, 1])
    r[3:] = pt - p
    # The skew part loses the angle near π: count the trace too, so a flipped pose never converges.
    return max(np.abs(r).max(), 0.5 * (3.0 - (E[0, 0] + E[1, 1] + E[2, 2])))


@jit
def _pair_angles(k: np.ndarray, Rw: np.ndarray) -> tuple[float, float]:
    """θ5, θ6 with R(k₅, θ5) R(k₆, θ6) ≈ R_w (subproblem 1 twice)."""
    k5, k6 = k[4], k[5]
    v = _mv(Rw, k6)
    vp = v - _dot(v, k5) * k5
    kp = k6 - _dot(k6, k5) * k5
    t5 = math.atan2(_dot(k5, _cross(kp, vp)), _dot(kp, vp))
    helper = np.zeros(3)
    helper[np.argmin(np.abs(k6))] = 1.0
    e = helper - _dot(helper, k6) * k6
    e /= math.sqrt(_dot(e, e))
    g = _mv(_rot(k5, -t5), _mv(Rw, e))
    gp = g - _dot(g, k6) * k6
    t6 = math.atan2(_dot(k6, _cross(e, gp)), _dot(e, gp))
    return t5, t6


@jit
def _search_one(
    k: np.ndarray,
    c: np.ndarray,
    M: np.ndarray,
    P: np.ndarray,
    w: np.ndarray,
    T: np.ndarray,
    samples: int,
    trig: np.ndarray,
    scale: float,
    q_out: np.ndarray,
    sing_out: np.ndarray,
    report: np.ndarray,
    off: int,
) -> int:
    """Every solution of one target ``T (4, 4)`` into ``q_out (16, 6)``; returns their count.

    ``trig (samples, 2)`` holds (cos, sin) of the samples, shared by every target.
    """
    Rt, pt = T[:3, :3], T[:3, 3]
    y = _mv(Rt, w) + pt
    Rd = _mmt(Rt, M[:3, :3])
    row = scale if scale > 0.0 else 1.0
    step = 2.0 * math.pi / samples
    cols = np.empty((samples, 4, _ROW))
    work = np.empty((11, 5))
    count = np.zeros(samples, np.int64)
    for i in range(samples):
        count[i] = _column(k, c, P, y, Rd, trig[i, 0], trig[i, 1], row, cols[i], work, off)
    cand = np.empty((_CANDIDATES, 4))
    n = 0
    grazes = 0
    halved = 0
    # Depth-first refinement of each sample interval: (θ4 at both ends, their roots, depth).
    cap = _DEPTH + 2
    st_t = np.empty((cap, 2))
    st_c = np.empty((cap, 2, 4, _ROW))
    st_n = np.empty((cap, 2), np.int64)
    st_d = np.empty(cap, np.int64)
    pair = np.empty(4, np.int64)
    back = np.empty(4, np.int64)
    mid_col = np.empty((4, _ROW))
    gaps = np.empty((4, 4))
    b_col = np.empty((4, _ROW))
    b_work = np.empty((11, 5))
    b_track = np.empty(_ROW)
    for i in range(samples):
        j = (i + 1) % samples
        top = 0
        st_t[0, 0], st_t[0, 1] = -math.pi + i * step, -math.pi + (i + 1) * step
        st_c[0, 0], st_c[0, 1] = cols[i], cols[j]
        st_n[0, 0], st_n[0, 1], st_d[0] = count[i], count[j], 0
        top = 1
        while top > 0:
            top -= 1
            ta, tb = st_t[top, 0], st_t[top, 1]
            A, B = st_c[top, 0], st_c[top, 1]
            na, nb, depth = st_n[top, 0], st_n[top, 1], st_d[top]
            last = depth >= _DEPTH
            clean = _interval(A, na, B, nb, pair, last, gaps)
            if clean and not last:
                # A pair of zeros may hide in a clean interval only where |e| is small for how
                # far the joints move (e'' is bounded by the squared motion).
                for a in range(na):
                    b = pair[a]
                    if (A[a, _E] > 0.0) == (B[b, _E] > 0.0):
                        move = tb - ta
                        for x in range(3):
                            move += _turn(B[b, x], A[a, x])
                        if min(abs(A[a, _E]), abs(B[b, _E])) < _CURVE * move * move:
                            clean = False
            if not clean and not last:
                tm = 0.5 * (ta + tb)
                m = _column(k, c, P, y, Rd, math.cos(tm), math.sin(tm), row, mid_col, work, off)
                halved += 1
                # Right half, then left half on top (processed first).
                st_t[top + 1, 0], st_t[top + 1, 1] = ta, tm
                st_c[top + 1, 0] = A  # A and B are views of this entry: copy A out first
                st_c[top + 1, 1] = mid_col
                st_n[top + 1, 0], st_n[top + 1, 1], st_d[top + 1] = na, m, depth + 1
                st_t[top, 0], st_t[top, 1] = tm, tb
                st_c[top, 0] = mid_col
                st_n[top, 0], st_n[top, 1], st_d[top] = m, nb, depth + 1
                top += 2
                continue
            # Sign changes along the continued roots.
            for a in range(na):
                b = pair[a]
                if b >= 0 and (A[a, _E] > 0.0) != (B[b, _E] > 0.0):
                    n = _bracket(
                        k, c, P, y, Rd, row, A[a], B[b], ta, tb, cand, n, off, b_col, b_work, b_track
                    )
                elif b >= 0 and last and min(abs(A[a, _E]), abs(B[b, _E])) < _CURVE * (tb - ta):
                    grazes += 1
                    n = _add(cand, n, A[a], B[b], ta, tb, 0.5)
            if not last:
                continue
            # Roots without a continuation at the finest interval: folds; pair them by nearness
            # on their own side and test e between the two.
            for side in range(2):
                here, nn, t_here = (A, na, ta) if side == 0 else (B, nb, tb)
                for x in range(nn):
                    back[x] = 0
                if side == 0:
                    for a in range(na):
                        if pair[a] >= 0:
                            back[a] = 1
                else:
                    for a in range(na):
                        if pair[a] >= 0:
                            back[pair[a]] = 1
                for u in range(nn):
                    if back[u]:
                        continue
                    best, pick = np.inf, -1
                    for v in range(nn):
                        if v != u and not back[v]:
                            g = _gap(here[u], here[v])
                            if g < best:
                                best, pick = g, v
                    back[u] = 1
                    if pick < 0:
                        if abs(here[u, _E]) < _NEAR:
                            n = _add(cand, n, here[u], here[u], t_here, t_here, 0.0)
                        continue
                    back[pick] = 1
                    eu, ev = here[u, _E], here[pick, _E]
                    if (eu > 0.0) != (ev > 0.0):
                        n = _add(cand, n, here[u], here[pick], t_here, t_here, eu / (eu - ev))
                    elif min(abs(eu), abs(ev)) < _NEAR:  # a zero pair may sit at the fold
                        n = _add(cand, n, here[u], here[u], t_here, t_here, 0.0)
                        n = _add(cand, n, here[pick], here[pick], t_here, t_here, 0.0)
    # Polish every candidate on the six joints; keep the converged, distinct ones.
    found = 0
    q = np.empty(6)
    r = np.empty(6)
    dq = np.empty(6)
    unresolved = 0
    for ci in range(n):
        # Candidates hold the subproblem-5 joints, then the searched one.
        if off == 0:
            q[0], q[1], q[2], q[3] = cand[ci, 0], cand[ci, 1], cand[ci, 2], cand[ci, 3]
        else:
            q[0], q[1], q[2], q[3] = cand[ci, 3], cand[ci, 0], cand[ci, 1], cand[ci, 2]
        R4 = _mm(_mm(_rot(k[0], q[0]), _rot(k[1], q[1])), _mm(_rot(k[2], q[2]), _rot(k[3], q[3])))
        q[4], q[5] = _pair_angles(k, _mtm(R4, Rd))
        ok = False
        ratio = 1.0
        for it in range(_NEWTON):
            R, p, J = _fk(k, c, M, q)
            size = _residual(R, p, Rt, pt, r)
            if it >= 5 and size > 1e-4 * max(row, 1.0):
                break  # not converging quadratically: a start outside every basin
            r[3:] = r[3:] / row
            J[3:] = J[3:] / row
            if size <= _CONVERGED * max(row, 1.0):
                if ok:
                    break
                ok = True  # one more step: the joints, not only the pose, to rounding
            ratio = _solve6(J, r, dq)
            if not np.isfinite(dq).all():
                break
            big = np.abs(dq).max()
            if big > 1.0:  # a damped step far from a solution
                dq /= big
            q += dq
        if not ok:
            R, p, J = _fk(k, c, M, q)
            ok = _residual(R, p, Rt, pt, r) <= 1e-10 * max(row, 1.0)
        if not ok:
            unresolved += 1
            continue
        R, p, J = _fk(k, c, M, q)
        J[3:] = J[3:] / row
        ratio = _solve6(J, r, dq)
        for j in range(6):
            q[j] = _wrap(q[j])
        dup = False
        for f in range(found):
            gap = 0.0
            for j in range(6):
                gap = max(gap, abs(_wrap(q[j] - q_out[f, j])))
            if gap < _SAME:
                dup = True
                break
        if dup:
            continue
        if found < SLOTS:
            q_out[found] = q
            sing_out[found] = ratio < _SINGULAR
            found += 1
    report[0] = n
    report[1] = halved
    report[2] = unresolved
    return found


@jit
def search_wrist_pair(
    k: np.ndarray,
    c: np.ndarray,
    M: np.ndarray,
    P: np.ndarray,
    T: np.ndarray,
    samples: int,
    scale: float,
    q_out: np.ndarray,
    ok_out: np.ndarray,
    sing_out: np.ndarray,
    report: np.ndarray,
    off: int,
) -> None:
    """Every solution of ``(N, 4, 4)`` targets of a 6R arm whose axes 5 and 6 meet at P.

    Args:
        k: ``(6, 3)`` unit axis directions.
        c: ``(6, 3)`` a point on each axis (axes 5 and 6 through P).
        M: ``(4, 4)`` home pose of the tip.
        P: ``(3,)`` the point where axes 5 and 6 meet [m].
        T: ``(N, 4, 4)`` targets.
        samples: Samples of θ4 over one turn.
        scale: Typical length of the arm [m] (scales the position residual).
        q_out: ``(N, 16, 6)`` output joint values [rad], in order of θ4.
        ok_out: ``(N, 16)`` output: the slot holds a solution.
        sing_out: ``(N, 16)`` output: the solution is singular (rank-deficient Jacobian).
        report: ``(N, 3)`` output: candidates polished, intervals halved, candidates that did not
            converge.
        off: 0 searches joint 4 (subproblem 5 on joints 1–3), 1 searches joint 1 (subproblem 5
            on joints 2–4): the arm's own geometry may make one of the two degenerate (two of
            the three subproblem-5 axes parallel, as the Panda's joints 5 and 7).
    """
    d = P - M[:3, 3]
    w = np.empty(3)  # P in the tip frame
    for i in range(3):
        w[i] = M[0, i] * d[0] + M[1, i] * d[1] + M[2, i] * d[2]
    order = np.empty(SLOTS, np.int64)
    qs = np.empty((SLOTS, 6))
    ss = np.zeros(SLOTS, np.bool_)
    step = 2.0 * math.pi / samples
    trig = np.empty((samples, 2))
    for i in range(samples):
        trig[i, 0], trig[i, 1] = math.cos(-math.pi + i * step), math.sin(-math.pi + i * step)
    for i in range(T.shape[0]):
        found = _search_one(k, c, M, P, w, T[i], samples, trig, scale, qs, ss, report[i], off)
        order[:found] = np.argsort(qs[:found, 3 if off == 0 else 0])
        for s in range(SLOTS):
            if s < found:
                q_out[i, s] = qs[order[s]]
                sing_out[i, s] = ss[order[s]]
                ok_out[i, s] = True
            else:
                q_out[i, s] = 0.0
                sing_out[i, s] = False
                ok_out[i, s] = False
