"""Subproblems for the closed-form solvers: constants of the compiled trees, and IK-Geo's in numpy.

The bundled families (planar, PUMA-, Stanford-, UR-type) run compiled branch trees
(:mod:`robokin._kernels._closed_form`) built on the scalar Paden–Kahan subproblems of
:mod:`robokin._kernels._subproblems` (MR §6.1; Murray, Li & Sastry §3.3); this module prepares
their constants once per solver (:func:`distance_constants`, :func:`two_axes_constants`).

Families written with numpy hand their leaves to the pipeline through :meth:`Pipeline._tree`,
which receives the array backend :class:`Vectorised` (N targets at once). The numpy subproblems
below (IK-Geo's 1–6 and the position IK of three general joints) serve those families.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..._kernels._closed_form_codes import MERGE
from ...typing import FloatArray
from ._frames import Affine

__all__ = [
    "CIRCLE",
    "MERGE",
    "Ops",
    "Vectorised",
    "distance_constants",
    "rotate",
    "rotation_terms",
    "sp1",
    "sp2",
    "sp4",
    "sp5",
    "sp6",
    "three_joint_position",
    "trig_pair",
    "two_axes_constants",
]


class Vectorised:
    """The array backend handed to numpy branch trees (:meth:`Pipeline._tree`): N targets at once.

    A tree receives its targets as arrays ``(N,)`` per pose entry and emits one leaf whose arrays
    broadcast to ``(2,) * depth + (N,)``.

    Args:
        depth: Number of branch levels.
        reach: Factor on the tolerances for roots out of reach (1 for exact geometry; larger on
            idealised axes, whose roots the refinement on the true chain then corrects).
    """

    def __init__(self, depth: int, reach: float = 1.0) -> None:
        self.depth = depth
        self.reach = reach
        self.split = reach > 1.0


Ops = Vectorised
"""The backend type of :meth:`Pipeline._tree` (the array backend)."""


def distance_constants(w: FloatArray, c: FloatArray) -> tuple[float, float, float, float]:
    """Subproblem 3 in an axis frame: ‖Rz(θ) w − c‖² = δ² as ``a cos θ + b sin θ = k − δ²/2``.

    ‖Rz w − c‖² = ‖w‖² + ‖c‖² − 2 (Rz w)·c and (Rz w)·c = cos θ (w₀c₀ + w₁c₁) +
    sin θ (w₀c₁ − w₁c₀) + w₂c₂: the law of cosines in the plane normal to the axis.

    Args:
        w: ``(3,)`` the rotating point, in the axis frame.
        c: ``(3,)`` the point the distance is measured from, in the axis frame.

    Returns:
        ``(a, b, k, r)`` with r = √(a² + b²), the largest |a cos θ + b sin θ|.
    """
    w, c = np.asarray(w, dtype=np.float64), np.asarray(c, dtype=np.float64)
    a = float(w[0] * c[0] + w[1] * c[1])
    b = float(w[0] * c[1] - w[1] * c[0])
    k = float(0.5 * (w @ w + c @ c) - w[2] * c[2])
    return a, b, k, math.hypot(a, b)


def two_axes_constants(frame_a: Affine, frame_b: Affine) -> tuple[float, ...]:
    """Constants of subproblem 2, two axes through one point (``robokin._kernels._subproblems.two_axes``).

    R_a(θa) R_b(θb) p = q, with p in b's axis frame and q in a's: u is the direction of axis b
    in a's frame, k = u·e_z, and w the direction of axis a in b's frame.

    Args:
        frame_a: The axis frame (local → base) of the outer rotation.
        frame_b: That of the inner rotation, with the same origin.

    Returns:
        ``(k, 1 − k², 1/√(1 − k²), u₀, u₁, w₀, w₁)``.
    """
    b_in_a = frame_a.inverse() @ frame_b
    u = b_in_a.rotation[:, 2]
    k = float(u[2])
    den = 1.0 - k * k
    w = b_in_a.rotation[2, :2]  # axis a in b's frame
    return (k, den, 1.0 / math.sqrt(den), float(u[0]), float(u[1]), float(w[0]), float(w[1]))


# ---------------------------------------------------------------------------------------------
# IK-Geo's subproblems 4–6 and the building blocks of the general families (Elias & Wen,
# "Unified robot inverse kinematics using subproblem decomposition"), vectorised over leading
# batch axes ``(...)``: one problem is the batch of one, so a single target and a batch run the
# same arithmetic. Axes are unit vectors through the origin; every rotation R(k, θ) is
# Rodrigues' R = I + sin θ [k] + (1 − cos θ)[k]², so a projection hᵀR(k, θ)p is linear in
# (cos θ, sin θ) (:func:`rotation_terms`); subproblems 4–6 are one or two such equations.
# ---------------------------------------------------------------------------------------------

#: Largest deviation ‖|z| − 1‖ of a root z = e^{iθ} of the quartic of :func:`trig_pair` that
#: still counts as real: a double root moved off the unit circle by rounding error (≈ √ε) is
#: kept, flagged singular, and polished; roots farther off are complex (no solution).
CIRCLE = 1e-5
# Newton steps that polish each root of the quartic on the trigonometric equation itself.
_NEWTON = 3
# Two polished roots closer than this [rad] are one (double) root.
_SAME_ROOT = 1e-9


def _dot(a: FloatArray, b: FloatArray) -> FloatArray:
    out: FloatArray = (a * b).sum(axis=-1)
    return out


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """The cross product a × b along the last axis (np.cross without its axis shuffling: faster)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)


def rotation_terms(h: FloatArray, k: FloatArray, p: FloatArray) -> FloatArray:
    """``(α, β, γ)`` with hᵀ R(k, θ) p = α cos θ + β sin θ + γ (Rodrigues' formula).

    Args:
        h: ``(..., 3)`` the direction projected on.
        k: ``(..., 3)`` unit rotation axis.
        p: ``(..., 3)`` the rotating vector.

    Returns:
        ``(..., 3)`` the coefficients α = hᵀ(p − (k·p)k), β = hᵀ(k × p), γ = (h·k)(k·p).
    """
    kp = _dot(k, p)
    hk = _dot(h, k)
    return np.stack((_dot(h, p) - hk * kp, _dot(h, _cross(k, p)), hk * kp), axis=-1)


def rotate(k: FloatArray, theta: FloatArray, p: FloatArray) -> FloatArray:
    """R(k, θ) p for ``(..., 3)`` unit axes ``k``, angles ``(...)`` [rad] and vectors ``(..., 3)``."""
    c, s = np.cos(theta)[..., None], np.sin(theta)[..., None]
    kp = _dot(k, p)[..., None]
    out: FloatArray = p * c + _cross(k, p) * s + k * kp * (1.0 - c)
    return out


def sp1(k: FloatArray, p: FloatArray, q: FloatArray) -> tuple[FloatArray, np.ndarray]:
    """Subproblem 1: the θ that turns p's component normal to k onto q's, R(k, θ) p ∥ q.

    θ = atan2(k·(p × q), p⊥·q⊥) with p⊥ = p − (k·p)k. Exact when ‖p⊥‖ = ‖q⊥‖ and k·p = k·q;
    otherwise the least-squares angle.

    Args:
        k: ``(..., 3)`` unit axis.
        p: ``(..., 3)`` the vector to turn.
        q: ``(..., 3)`` the vector to reach.

    Returns:
        ``(theta (...), free (...))``: free where p⊥ or q⊥ vanishes (any θ; θ = 0 is returned).
    """
    y = _dot(k, _cross(p, q))
    x = _dot(p, q) - _dot(k, p) * _dot(k, q)
    n = np.hypot(x, y)
    scale = np.sqrt(_dot(p, p) * _dot(q, q))
    free = n <= 1e-14 * np.maximum(scale, 1e-300)
    return np.where(free, 0.0, np.arctan2(y, x)), free


def sp2(k1: FloatArray, k2: FloatArray, p: FloatArray, q: FloatArray) -> tuple[FloatArray, np.ndarray]:
    """Subproblem 2: R(k1, θ1) R(k2, θ2) p = q for non-parallel axes through one point.

    z = R(k2, θ2) p = R(k1, θ1)ᵀ q = α k1 + β k2 + γ (k1 × k2), with α, β from k1·z = k1·q and
    k2·z = k2·p and γ² from ‖z‖ = ‖p‖; each sign of γ gives one (θ1, θ2) by subproblem 1.

    Args:
        k1: ``(..., 3)`` unit axis of the outer rotation.
        k2: ``(..., 3)`` unit axis of the inner rotation (not parallel to k1).
        p: ``(..., 3)`` the vector to turn.
        q: ``(..., 3)`` the vector to reach (of p's length).

    Returns:
        ``(theta (..., 2, 2), status (..., 2, 3))``: per branch (γ ≥ 0 first) the angles
        (θ1, θ2), and the flags (ok, singular, free): ok where the cones meet (γ² ≥ −1e-12 ‖p‖²;
        γ² ≤ 1e-12 ‖p‖² flags a near-tangency singular, and roots that agree to rounding error,
        γ² ≤ 1e-15 ‖p‖², are one double root, reported in branch 0 only), free where a
        subproblem 1 leaves an angle free (θ = 0 taken, flagged singular).
    """
    k12 = _dot(k1, k2)
    den = 1.0 - k12 * k12
    a1, a2 = _dot(k1, q), _dot(k2, p)
    alpha = (a1 - k12 * a2) / den
    beta = (a2 - k12 * a1) / den
    pp = _dot(p, p)
    g2 = (pp - alpha * alpha - beta * beta - 2.0 * k12 * alpha * beta) / den
    tol = 1e-12 * np.maximum(pp, 1e-300)
    ok = g2 >= -tol
    near = g2 <= tol  # a near-tangency: flagged singular
    double = g2 <= tol * MERGE  # the two roots agree to rounding error: reported once
    g = np.sqrt(np.maximum(g2, 0.0))
    n12 = _cross(k1, k2)
    thetas, status = [], []
    for sign in (1.0, -1.0):
        z = alpha[..., None] * k1 + beta[..., None] * k2 + (sign * g)[..., None] * n12
        t2, f2 = sp1(k2, p, z)
        t1, f1 = sp1(k1, z, q)
        thetas.append(np.stack((t1, t2), axis=-1))
        branch_ok = ok if sign > 0 else ok & ~double
        status.append(np.stack((branch_ok, near | f1 | f2, f1 | f2), axis=-1))
    return np.stack(thetas, axis=-2), np.stack(status, axis=-2)


def sp4(h: FloatArray, k: FloatArray, p: FloatArray, d: FloatArray) -> tuple[FloatArray, np.ndarray]:
    """Subproblem 4, a circle against a plane: hᵀ R(k, θ) p = d.

    With (α, β, γ) from :func:`rotation_terms`, α cos θ + β sin θ = d − γ, so
    θ = atan2(β, α) ± acos((d − γ)/√(α² + β²)).

    Args:
        h: ``(..., 3)`` unit normal of the plane.
        k: ``(..., 3)`` unit axis.
        p: ``(..., 3)`` the rotating vector.
        d: ``(...)`` the plane's offset along h.

    Returns:
        ``(theta (..., 2), ok (..., 2))``: the ± roots; where the circle only touches the plane
        (within a relative 1e-12) the root is reported once, in slot 0; where it misses the
        plane, slot 0 holds the nearest angle (``ok`` False). A circle of zero radius in the
        plane makes θ free: slot 0 holds θ = 0 with ``ok`` True.
    """
    t = rotation_terms(h, k, p)
    a, b, c = t[..., 0], t[..., 1], np.asarray(d, dtype=np.float64) - t[..., 2]
    r = np.hypot(a, b)
    scale = np.maximum(np.sqrt(_dot(p, p)), 1e-300)
    tol = 1e-12 * scale
    free = r <= tol
    phi = np.arctan2(b, a)
    x = np.clip(c / np.where(free, 1.0, r), -1.0, 1.0)
    half = np.arccos(x)
    reach = np.abs(c) <= r + tol
    double = np.abs(np.abs(c) - r) <= tol
    theta = np.stack((phi + half, phi - half), axis=-1)
    theta = (theta + np.pi) % (2.0 * np.pi) - np.pi
    theta = np.where(free[..., None], 0.0, theta)
    ok = np.stack((reach | (free & (np.abs(c) <= tol)), reach & ~double & ~free), axis=-1)
    return theta, ok


def _apply2(M: FloatArray, x: FloatArray) -> FloatArray:
    """``(..., r, 2)``: the ``(..., 2, 2)`` matrices M applied to r vectors ``(..., r, 2)`` each."""
    m = M[..., None, :, :]
    x0, x1 = x[..., 0], x[..., 1]
    return np.stack((m[..., 0, 0] * x0 + m[..., 0, 1] * x1, m[..., 1, 0] * x0 + m[..., 1, 1] * x1), axis=-1)


def trig_pair(
    A: FloatArray, C: FloatArray, g: FloatArray, tol: FloatArray | float = 1e-9
) -> tuple[FloatArray, np.ndarray, np.ndarray]:
    """Solve A (cos θ1, sin θ1) + C (cos θ2, sin θ2) = g: two angles, two equations (≤ 4 roots).

    The angle whose 2 × 2 block has the larger determinant (say θ2) is eliminated linearly,
    x2 = u + U x1; then ‖x2‖ = 1 is a trigonometric polynomial of degree 2 in θ1,
    a₀ + b cos 2θ + c sin 2θ + d cos θ + e sin θ = 0, whose roots are the unit-modulus roots of
    the quartic ½(b − ic) z⁴ + ½(d − ie) z³ + a₀ z² + ½(d + ie) z + ½(b + ic) in z = e^{iθ}
    (eigenvalues of its companion matrix; no half-angle substitution, so θ = π is no special
    case). Each root is polished by Newton steps on the trigonometric polynomial.

    Args:
        A: ``(..., 2, 2)`` coefficients of (cos θ1, sin θ1) in the two equations.
        C: ``(..., 2, 2)`` coefficients of (cos θ2, sin θ2).
        g: ``(..., 2)`` right-hand sides.
        tol: Largest residual of the two equations [their units] for a root to count.

    Returns:
        ``(theta (..., 4, 2), ok (..., 4), singular (..., 4))``: per root slot the angles
        (θ1, θ2) in (−π, π], whether the slot holds a solution, and whether it is a (near-)double
        root (a tangency; reported once). Both blocks singular (the equations do not fix the
        angles) gives no solution.
    """
    A, C, g = (np.asarray(x, dtype=np.float64) for x in (A, C, g))
    batch = np.broadcast_shapes(A.shape[:-2], C.shape[:-2], g.shape[:-1])
    A, C = np.broadcast_to(A, (*batch, 2, 2)), np.broadcast_to(C, (*batch, 2, 2))
    g = np.broadcast_to(g, (*batch, 2))
    det_a = A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]
    det_c = C[..., 0, 0] * C[..., 1, 1] - C[..., 0, 1] * C[..., 1, 0]
    swap = np.abs(det_a) > np.abs(det_c)
    E = np.where(swap[..., None, None], A, C)  # the block eliminated linearly
    F = np.where(swap[..., None, None], C, A)  # the block of the searched angle
    det = np.where(swap, det_a, det_c)
    size = np.maximum(np.abs(np.concatenate((A, C), axis=-1)).max(axis=(-2, -1)), 1e-300)
    solvable = np.abs(det) > 1e-12 * size * size
    det = np.where(solvable, det, 1.0)
    inv = (
        np.stack(
            (np.stack((E[..., 1, 1], -E[..., 0, 1]), -1), np.stack((-E[..., 1, 0], E[..., 0, 0]), -1)), -2
        )
        / det[..., None, None]
    )
    u = np.einsum("...ij,...j->...i", inv, g)
    U = -np.einsum("...ij,...jk->...ik", inv, F)
    P = np.einsum("...ji,...jk->...ik", U, U)
    q = np.einsum("...ji,...j->...i", U, u)
    r = _dot(u, u) - 1.0
    a0 = 0.5 * (P[..., 0, 0] + P[..., 1, 1]) + r
    b = 0.5 * (P[..., 0, 0] - P[..., 1, 1])
    c = P[..., 0, 1]
    d, e = 2.0 * q[..., 0], 2.0 * q[..., 1]
    coeffs = np.stack(
        (0.5 * (b - 1j * c), 0.5 * (d - 1j * e), a0 + 0j, 0.5 * (d + 1j * e), 0.5 * (b + 1j * c)), axis=-1
    )
    big = np.maximum(np.abs(coeffs).max(axis=-1), 1e-300)
    lead = coeffs[..., 0]
    # A vanishing leading coefficient (a degree drop) moves two roots to 0 and ∞; a tiny one
    # keeps the companion matrix finite and leaves the unit-circle roots in place.
    floor = 1e-13 * big
    lead = np.where(np.abs(lead) < floor, floor + 0j, lead)
    companion = np.zeros((*batch, 4, 4), dtype=np.complex128)
    companion[..., 1:, :-1] = np.eye(3)
    companion[..., :, -1] = -(coeffs[..., :0:-1] / lead[..., None])
    z = np.linalg.eigvals(companion)
    modulus = np.abs(z)
    real = np.abs(modulus - 1.0) <= CIRCLE
    t1 = np.angle(z)
    a0_, b_, c_, d_, e_ = (x[..., None] for x in (a0, b, c, d, e))
    for _ in range(_NEWTON):
        f = a0_ + b_ * np.cos(2 * t1) + c_ * np.sin(2 * t1) + d_ * np.cos(t1) + e_ * np.sin(t1)
        df = -2 * b_ * np.sin(2 * t1) + 2 * c_ * np.cos(2 * t1) - d_ * np.sin(t1) + e_ * np.cos(t1)
        step = np.where(np.abs(df) > 1e-8 * big[..., None], f / np.where(df == 0.0, 1.0, df), 0.0)
        t1 = t1 - np.clip(step, -0.1, 0.1)
    x1 = np.stack((np.cos(t1), np.sin(t1)), axis=-1)
    x2 = u[..., None, :] + _apply2(U, x1)
    t2 = np.arctan2(x2[..., 1], x2[..., 0])
    # Newton steps on both original equations at once: quadratic convergence also where two
    # roots of the quartic lie close (where steps on one eliminated equation crawl).
    for _ in range(_NEWTON):
        x1 = np.stack((np.cos(t1), np.sin(t1)), axis=-1)
        x2 = np.stack((np.cos(t2), np.sin(t2)), axis=-1)
        res = _apply2(F, x1) + _apply2(E, x2) - g[..., None, :]
        j1 = _apply2(F, np.stack((-x1[..., 1], x1[..., 0]), axis=-1))
        j2 = _apply2(E, np.stack((-x2[..., 1], x2[..., 0]), axis=-1))
        jdet = j1[..., 0] * j2[..., 1] - j2[..., 0] * j1[..., 1]
        good = np.abs(jdet) > 1e-10 * size[..., None] * size[..., None]
        jdet = np.where(good, jdet, 1.0)
        d1 = np.where(good, (j2[..., 1] * res[..., 0] - j2[..., 0] * res[..., 1]) / jdet, 0.0)
        d2 = np.where(good, (j1[..., 0] * res[..., 1] - j1[..., 1] * res[..., 0]) / jdet, 0.0)
        t1, t2 = t1 - np.clip(d1, -0.1, 0.1), t2 - np.clip(d2, -0.1, 0.1)
    x1 = np.stack((np.cos(t1), np.sin(t1)), axis=-1)
    x2 = np.stack((np.cos(t2), np.sin(t2)), axis=-1)
    residual = np.abs(_apply2(F, x1) + _apply2(E, x2) - g[..., None, :]).max(axis=-1)
    ok = real & (residual <= np.asarray(tol)[..., None] if np.ndim(tol) else residual <= tol)
    ok &= solvable[..., None]
    if not np.all(solvable):  # both blocks of rank ≤ 1: the equations decouple
        d1, d2, dok = _decoupled_pair(F, E, g, tol, size)
        keep = solvable[..., None]
        t1, t2, ok = np.where(keep, t1, d1), np.where(keep, t2, d2), np.where(keep, ok, dok)
    t1 = (t1 + np.pi) % (2.0 * np.pi) - np.pi
    t2 = (t2 + np.pi) % (2.0 * np.pi) - np.pi
    # Sort the solutions by θ of the searched angle (a stable slot order), solutions first.
    order = np.argsort(np.where(ok, t1, np.inf), axis=-1)
    t1 = np.take_along_axis(t1, order, -1)
    t2 = np.take_along_axis(t2, order, -1)
    ok = np.take_along_axis(ok, order, -1)
    near = np.take_along_axis((np.abs(modulus - 1.0) > 1e-7) & solvable[..., None], order, -1)

    # A double root shows as two (nearly) equal roots: keep the first, flag it singular.
    def apart(a: Any, b: Any) -> FloatArray:
        out: FloatArray = np.abs((a - b + np.pi) % (2.0 * np.pi) - np.pi)
        return out

    gap = np.maximum(apart(t1[..., 1:], t1[..., :-1]), apart(t2[..., 1:], t2[..., :-1]))
    same = np.zeros(ok.shape, bool)
    same[..., 1:] = ok[..., 1:] & ok[..., :-1] & (gap <= _SAME_ROOT)
    last = ok & np.roll(ok, 1, axis=-1)  # the last root may equal the first (across ±π)
    wrap_gap = np.maximum(apart(t1[..., 0], t1[..., -1]), apart(t2[..., 0], t2[..., -1]))
    singular = near & ok
    singular[..., :-1] |= same[..., 1:]
    singular[..., 0] |= last[..., 0] & (wrap_gap <= _SAME_ROOT)
    ok &= ~same
    first = np.where(swap[..., None], t2, t1)
    second = np.where(swap[..., None], t1, t2)
    return np.stack((first, second), axis=-1), ok, singular


def _trig_roots(a: FloatArray, b: FloatArray, c: FloatArray) -> tuple[FloatArray, np.ndarray]:
    """The two roots ``(..., 2)`` of a cos θ + b sin θ = c and whether each exists."""
    r = np.hypot(a, b)
    safe = np.where(r > 0.0, r, 1.0)
    half = np.arccos(np.clip(c / safe, -1.0, 1.0))
    phi = np.arctan2(b, a)
    reach = (np.abs(c) <= r * (1.0 + 1e-12)) & (r > 0.0)
    roots = np.stack((phi + half, phi - half), axis=-1)
    distinct = np.abs(np.abs(c) - r) > 1e-12 * np.maximum(r, 1e-300)
    return roots, np.stack((reach, reach & distinct), axis=-1)


def _decoupled_pair(
    F: FloatArray, E: FloatArray, g: FloatArray, tol: FloatArray | float, size: FloatArray
) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """:func:`trig_pair` when E has rank ≤ 1: a left null vector w of E leaves wᵀF x1 = wᵀg.

    Then each θ1 root leaves one equation in θ2 (E's larger row): up to 2 × 2 roots,
    ``(θ1 (..., 4), θ2 (..., 4), ok (..., 4))``.
    """
    rows = np.linalg.norm(E, axis=-1)  # (..., 2)
    big = np.argmax(rows, axis=-1)
    r = np.take_along_axis(E, big[..., None, None].repeat(2, axis=-1), axis=-2)[..., 0, :]
    w = np.stack((_dot(E[..., 1, :], r), -_dot(E[..., 0, :], r)), axis=-1)
    wn = np.linalg.norm(w, axis=-1, keepdims=True)
    w = np.where(wn > 0.0, w / np.where(wn > 0.0, wn, 1.0), np.array([1.0, 0.0]))
    wF = np.einsum("...i,...ij->...j", w, F)
    roots1, ok1 = _trig_roots(wF[..., 0], wF[..., 1], _dot(w, g))
    x1 = np.stack((np.cos(roots1), np.sin(roots1)), axis=-1)  # (..., 2, 2)
    h = g[..., None, :] - _apply2(F, x1)  # (..., 2 roots, 2 equations)
    hb = np.take_along_axis(h, big[..., None, None].repeat(2, axis=-2), axis=-1)[..., 0]
    roots2, ok2 = _trig_roots(r[..., None, 0], r[..., None, 1], hb)  # (..., 2, 2)
    t1 = np.repeat(roots1, 2, axis=-1)
    t2 = roots2.reshape(*roots2.shape[:-2], 4)
    ok = (ok1[..., :, None] & ok2).reshape(*ok2.shape[:-2], 4)
    x1 = np.stack((np.cos(t1), np.sin(t1)), axis=-1)
    x2 = np.stack((np.cos(t2), np.sin(t2)), axis=-1)
    residual = np.abs(_apply2(F, x1) + _apply2(E, x2) - g[..., None, :]).max(axis=-1)
    ok &= residual <= (np.asarray(tol)[..., None] if np.ndim(tol) else tol)
    ok &= (rows.max(axis=-1) > 1e-12 * size)[..., None]
    return t1, t2, ok


def sp5(
    p0: FloatArray,
    p1: FloatArray,
    p2: FloatArray,
    p3: FloatArray,
    k1: FloatArray,
    k2: FloatArray,
    k3: FloatArray,
    tol: FloatArray | float = 1e-9,
) -> tuple[FloatArray, np.ndarray, np.ndarray]:
    """Subproblem 5, three circles: p0 + R(k1, θ1) p1 = R(k2, θ2)(p2 + R(k3, θ3) p3).

    Both sides are the same point, so their components along k2 agree (R(k2, ·) keeps them) and
    so do their lengths: two equations, each a sum of a θ1 term and a θ3 term
    (:func:`rotation_terms`), solved by :func:`trig_pair`; θ2 then turns p2 + R3 p3 onto
    p0 + R1 p1 (subproblem 1).

    Args:
        p0: ``(..., 3)`` the fixed offset on the left.
        p1: ``(..., 3)`` the vector turned by θ1.
        p2: ``(..., 3)`` the fixed offset on the right, turned by θ2.
        p3: ``(..., 3)`` the vector turned by θ3, then by θ2.
        k1: ``(..., 3)`` unit axis of θ1 (through the origin, as all three).
        k2: ``(..., 3)`` unit axis of θ2.
        k3: ``(..., 3)`` unit axis of θ3.
        tol: Largest residual [length²] of the two equations for a root to count.

    Returns:
        ``(theta (..., 4, 3), ok (..., 4), singular (..., 4))``: up to four (θ1, θ2, θ3);
        singular flags a double root or a free θ2 (θ2 = 0 taken).
    """
    e1, e3 = rotation_terms(k2, k1, p1), rotation_terms(k2, k3, p3)
    n1, n3 = rotation_terms(p0, k1, p1), rotation_terms(p2, k3, p3)
    A = np.stack((e1[..., :2], 2.0 * n1[..., :2]), axis=-2)
    C = -np.stack((e3[..., :2], 2.0 * n3[..., :2]), axis=-2)
    g = np.stack(
        (
            _dot(k2, p2) + e3[..., 2] - _dot(k2, p0) - e1[..., 2],
            _dot(p2, p2) + _dot(p3, p3) + 2.0 * n3[..., 2] - _dot(p0, p0) - _dot(p1, p1) - 2.0 * n1[..., 2],
        ),
        axis=-1,
    )
    angles, ok, singular = trig_pair(A, C, g, tol)
    t1, t3 = angles[..., 0], angles[..., 1]
    left = p0[..., None, :] + rotate(k1[..., None, :], t1, p1[..., None, :])
    right = p2[..., None, :] + rotate(k3[..., None, :], t3, p3[..., None, :])
    t2, free = sp1(np.broadcast_to(k2[..., None, :], left.shape), right, left)
    return np.stack((t1, t2, t3), axis=-1), ok, singular | (free & ok)


def sp6(
    h: FloatArray, k: FloatArray, p: FloatArray, d: FloatArray, tol: FloatArray | float = 1e-9
) -> tuple[FloatArray, np.ndarray, np.ndarray]:
    """Subproblem 6, four circles in two pairs.

    h₁ᵀR(k₁, θ1)p₁ + h₂ᵀR(k₂, θ2)p₂ = d₁ and h₃ᵀR(k₃, θ1)p₃ + h₄ᵀR(k₄, θ2)p₄ = d₂.

    Args:
        h: ``(..., 4, 3)`` the directions h₁ … h₄.
        k: ``(..., 4, 3)`` unit axes k₁ … k₄ (k₁, k₃ turn θ1; k₂, k₄ turn θ2).
        p: ``(..., 4, 3)`` vectors p₁ … p₄.
        d: ``(..., 2)`` the right-hand sides.
        tol: Largest residual of the two equations for a root to count.

    Returns:
        ``(theta (..., 4, 2), ok (..., 4), singular (..., 4))`` as for :func:`trig_pair`.
    """
    t = rotation_terms(h, k, p)
    A = np.stack((t[..., 0, :2], t[..., 2, :2]), axis=-2)
    C = np.stack((t[..., 1, :2], t[..., 3, :2]), axis=-2)
    g = np.asarray(d, dtype=np.float64) - np.stack(
        (t[..., 0, 2] + t[..., 1, 2], t[..., 2, 2] + t[..., 3, 2]), axis=-1
    )
    return trig_pair(A, C, g, tol)


def three_joint_position(
    k: FloatArray, c: FloatArray, x: FloatArray, y: FloatArray, tol: FloatArray | float = 1e-9
) -> tuple[FloatArray, np.ndarray, np.ndarray]:
    """Position IK of three revolute joints on any lines: e^{[S₁]θ1} e^{[S₂]θ2} e^{[S₃]θ3} x = y.

    Subproblem 5 with the origin on axis 2: c₁ + R(−k₁, θ1)(y − c₁) = R(k₂, θ2)(c₃ + R(k₃, θ3)(x − c₃))
    (points relative to c₂).

    Args:
        k: ``(3, 3)`` unit directions of the three axes.
        c: ``(3, 3)`` a point on each axis.
        x: ``(..., 3)`` the point carried by the joints, at θ = 0.
        y: ``(..., 3)`` where it must go.
        tol: Largest residual [length²] for a root to count.

    Returns:
        ``(theta (..., 4, 3), ok (..., 4), singular (..., 4))``.
    """
    k, c = np.asarray(k, dtype=np.float64), np.asarray(c, dtype=np.float64)
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    shape = np.broadcast_shapes(x.shape, y.shape)
    x, y = np.broadcast_to(x, shape), np.broadcast_to(y, shape)

    def full(v: FloatArray) -> FloatArray:
        return np.broadcast_to(v, shape)

    return sp5(
        full(c[0] - c[1]),
        y - c[0],
        full(c[2] - c[1]),
        x - c[2],
        full(-k[0]),
        full(k[1]),
        full(k[2]),
        tol,
    )
