"""Small dense linear algebra for the kernels: Cholesky, LU, QR volumes, Jacobi SVD and pseudo-inverse.

The solvers' systems are tiny (at most 6 task rows; as many columns as the chain has joints), so
these loops are as fast as LAPACK's and compile in a fraction of the time numba needs for its
own ``np.linalg.lstsq`` / ``pinv`` (several seconds each on an empty cache).

* :func:`cholesky` — L Lᵀ = A − μI, or the answer that no such (positive definite) L exists;
* :func:`solve_spd` — A x = b for symmetric positive-definite A by that factor, and the
  minimum-norm least-squares solution (what ``np.linalg.lstsq(A, b, rcond=-1)`` returns) when
  A is not positive definite in floating point;
* :func:`lu_factor` — P A = L U by Gaussian elimination with partial pivoting, in place, and
  from it :func:`lu_inverse` / :func:`invert` (A⁻¹) and :func:`determinant` (the signed product
  of the pivots);
* :func:`triangular_volume` — |det R| of a Householder QR factorisation A = QR of a tall matrix:
  √det(AᵀA), the product of its singular values, without forming AᵀA;
* :func:`orthogonalise` — one-sided (Hestenes) Jacobi rotations that make the columns of a
  matrix mutually orthogonal: B W with W orthogonal, so the column norms are the singular
  values, accurate to relative precision even when tiny (Demmel & Veselić, 1992);
* :func:`jacobi_svd` — the singular values σₖ of a matrix and its rotated columns σₖ uₖ from
  those rotations (unsorted);
* :func:`truncated_pinv` — the Moore–Penrose pseudo-inverse M⁺ = V Σ⁺ Uᵀ from those rotations,
  with numpy's rank rule: singular values ≤ ``rcond`` · σ_max count as zero
  (``np.linalg.pinv(M, rcond)``; ``np.linalg.lstsq``'s ``rcond=-1`` is ``rcond`` = machine ε),
  and its σ_min / σ_max; :func:`pseudo_inverse` is the same with its work arrays allocated.

All of them work in preallocated arrays (except :func:`pseudo_inverse`) and run uncompiled
(``NUMBA_DISABLE_JIT=1``) alike.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ._jit import jit

Floats = NDArray[np.float64]
Ints = NDArray[np.int64]

__all__ = [
    "EPS",
    "PINV_RCOND",
    "cholesky",
    "determinant",
    "invert",
    "jacobi_svd",
    "lu_factor",
    "lu_inverse",
    "orthogonalise",
    "pseudo_inverse",
    "solve_spd",
    "triangular_volume",
    "truncated_pinv",
]

#: Machine ε of float64: LAPACK's cut-off for ``rcond < 0`` (``np.linalg.lstsq(a, b, -1)``).
EPS = float(np.finfo(np.float64).eps)
#: ``np.linalg.pinv``'s default ``rcond`` (numpy's and numba's alike).
PINV_RCOND = 1e-15
# Jacobi sweeps stop when every pair of columns is orthogonal to this relative level; a sweep
# cap only guards against a pathological input (convergence is quadratic, 6-10 sweeps here).
_ORTHOGONAL = 1e-15
_MAX_SWEEPS = 60


@jit
def cholesky(a: Floats, size: int, shift: float, low: Floats) -> bool:
    """Cholesky factor of ``a[:size, :size] − shift · I`` into the lower triangle of ``low``.

    Args:
        a: ``(≥ size, ≥ size)`` symmetric matrix (only its lower triangle is read).
        size: Order of the leading block that is factored.
        shift: μ subtracted from the diagonal.
        low: ``(≥ size, ≥ size)`` scratch; receives L on and below the diagonal.

    Returns:
        Whether the shifted block is positive definite (else ``low`` is partly written).
    """
    for c in range(size):
        d = a[c, c] - shift
        for p in range(c):
            d -= low[c, p] * low[c, p]
        if not d > 0.0:
            return False
        root = math.sqrt(d)
        low[c, c] = root
        for r in range(c + 1, size):
            v = a[r, c]
            for p in range(c):
                v -= low[r, p] * low[c, p]
            low[r, c] = v / root
    return True


@jit
def solve_spd(a: Floats, b: Floats, size: int, x: Floats, low: Floats, y: Floats) -> None:
    """Solve ``a[:size, :size] x = b[:size]`` for symmetric positive-definite ``a``.

    By Cholesky and two triangular solves; where the factorisation breaks down (``a`` is not
    positive definite in floating point) ``x`` is the minimum-norm least-squares solution,
    A⁺b with singular values ≤ ε σ_max taken as zero, as ``np.linalg.lstsq(a, b, rcond=-1)``.

    Args:
        a: ``(≥ size, ≥ size)`` symmetric matrix.
        b: ``(≥ size,)`` right-hand side.
        size: Order of the system.
        x: ``(≥ size,)`` receives the solution.
        low: ``(≥ size, ≥ size)`` scratch.
        y: ``(≥ size,)`` scratch.
    """
    if cholesky(a, size, 0.0, low):
        for r in range(size):
            v = b[r]
            for p in range(r):
                v -= low[r, p] * y[p]
            y[r] = v / low[r, r]
        for r in range(size - 1, -1, -1):
            v = y[r]
            for p in range(r + 1, size):
                v -= low[p, r] * x[p]
            x[r] = v / low[r, r]
        return
    block = np.empty((size, size))
    for r in range(size):
        for c in range(size):
            block[r, c] = a[r, c]
    inverse = np.empty((size, size))
    pseudo_inverse(block, EPS, inverse)
    for r in range(size):
        acc = 0.0
        for c in range(size):
            acc += inverse[r, c] * b[c]
        x[r] = acc


@jit
def lu_factor(lu: Floats, perm: Ints) -> float:
    """Factor the square ``lu`` ``(n, n)`` in place as P A = L U (Gaussian elimination, partial pivoting).

    On return the strict lower triangle holds L's multipliers (its unit diagonal implied), the
    upper triangle U, and ``perm`` ``(n,)`` the row order: row i of P A is row ``perm[i]`` of A.

    Returns:
        The sign of the permutation, ±1.0; 0.0 when a pivot column is all zeros (A is singular
        and ``lu`` only partly factored).
    """
    n = lu.shape[0]
    for i in range(n):
        perm[i] = i
    sign = 1.0
    for k in range(n):
        pivot = k
        best = abs(lu[k, k])
        for i in range(k + 1, n):
            if abs(lu[i, k]) > best:
                best = abs(lu[i, k])
                pivot = i
        if best == 0.0:
            return 0.0
        if pivot != k:
            for j in range(n):
                x = lu[k, j]
                lu[k, j] = lu[pivot, j]
                lu[pivot, j] = x
            m = perm[k]
            perm[k] = perm[pivot]
            perm[pivot] = m
            sign = -sign
        for i in range(k + 1, n):
            f = lu[i, k] / lu[k, k]
            lu[i, k] = f
            if f != 0.0:
                for j in range(k + 1, n):
                    lu[i, j] -= f * lu[k, j]
    return sign


@jit
def lu_inverse(lu: Floats, perm: Ints, out: Floats) -> None:
    """``out`` ``(n, n)`` = A⁻¹ from the factors of :func:`lu_factor` (L U X = P, by substitution).

    Row by row, every column at once: entry (i, c) takes the same operations in the same order
    as a column-by-column solve, with the innermost loop over contiguous memory.
    """
    n = lu.shape[0]
    for i in range(n):
        for col in range(n):
            out[i, col] = 1.0 if perm[i] == col else 0.0
        for j in range(i):
            f = lu[i, j]
            for col in range(n):
                out[i, col] -= f * out[j, col]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            f = lu[i, j]
            for col in range(n):
                out[i, col] -= f * out[j, col]
        d = lu[i, i]
        for col in range(n):
            out[i, col] /= d


@jit
def invert(a: Floats, lu: Floats, perm: Ints, out: Floats) -> bool:
    """``out`` = a⁻¹ of the square ``a`` ``(n, n)`` (not modified) by LU; False for a zero pivot.

    ``lu`` ``(n, n)`` and ``perm`` ``(n,)`` are work arrays (:func:`lu_factor`).
    """
    n = a.shape[0]
    for i in range(n):
        for j in range(n):
            lu[i, j] = a[i, j]
    if lu_factor(lu, perm) == 0.0:
        return False
    lu_inverse(lu, perm, out)
    return True


@jit
def determinant(a: Floats, perm: Ints) -> float:
    """Determinant of the square ``a`` ``(k, k)``: the signed product of its LU pivots; ``a`` is overwritten.

    ``perm`` ``(k,)`` is a work array. Returns 0 when a pivot column is all zeros.
    """
    det = lu_factor(a, perm)
    if det == 0.0:
        return 0.0
    for c in range(a.shape[0]):
        det *= a[c, c]
    return det


@jit
def triangular_volume(a: Floats) -> float:
    """|det R| of the Householder QR factorisation of ``a`` ``(r, c)``, r ≥ c; ``a`` is overwritten.

    That is the product of the singular values of ``a``, √det(aᵀa), without forming aᵀa.
    """
    rows, cols = a.shape
    volume = 1.0
    for k in range(cols):
        norm2 = 0.0
        for i in range(k, rows):
            norm2 += a[i, k] * a[i, k]
        norm = math.sqrt(norm2)
        if norm == 0.0:
            return 0.0
        volume *= norm  # |R[k, k]|
        # Householder vector v = x − r e₁ with r = R[k, k] = −sign(x₀)‖x‖ (no cancellation in
        # v₀ = x₀ − r), so that ‖v‖² = 2(‖x‖² − r x₀) ≥ 2‖x‖² > 0.
        x0 = a[k, k]
        r_kk = -norm if x0 >= 0.0 else norm
        a[k, k] = x0 - r_kk
        vv = 2.0 * (norm2 - r_kk * x0)
        for j in range(k + 1, cols):
            dot = 0.0
            for i in range(k, rows):
                dot += a[i, k] * a[i, j]
            f = 2.0 * dot / vv
            for i in range(k, rows):
                a[i, j] -= f * a[i, k]
    return volume


@jit
def orthogonalise(b: Floats, w: Floats) -> None:
    """Rotate the columns of ``b`` in place until they are mutually orthogonal (Hestenes).

    Each step is the plane rotation of two columns that zeroes their inner product; sweeps over
    all pairs repeat until none is left above ``_ORTHOGONAL`` relative. On return ``b`` holds
    B₀ W, whose column norms are the singular values of the input B₀.

    Args:
        b: ``(L, c)`` matrix, rotated in place.
        w: ``(c, c)`` receives the orthogonal W (the product of the rotations).
    """
    length, cols = b.shape
    for i in range(cols):
        for j in range(cols):
            w[i, j] = 1.0 if i == j else 0.0
    for _ in range(_MAX_SWEEPS):
        rotated = False
        for p in range(cols - 1):
            for q in range(p + 1, cols):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for i in range(length):
                    alpha += b[i, p] * b[i, p]
                    beta += b[i, q] * b[i, q]
                    gamma += b[i, p] * b[i, q]
                if gamma == 0.0 or abs(gamma) <= _ORTHOGONAL * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = c * t
                for i in range(length):
                    bp = b[i, p]
                    bq = b[i, q]
                    b[i, p] = c * bp - s * bq
                    b[i, q] = s * bp + c * bq
                for i in range(cols):
                    wp = w[i, p]
                    wq = w[i, q]
                    w[i, p] = c * wp - s * wq
                    w[i, q] = s * wp + c * wq
        if not rotated:
            break


@jit
def jacobi_svd(a: Floats, w: Floats, v: Floats, s: Floats) -> None:
    """One-sided Jacobi SVD of ``a`` ``(r, c)`` (not modified): a V = W, W's columns orthogonal.

    ``w`` ``(r, c)`` receives W (its columns are σₖ uₖ), ``v`` ``(c, c)`` the orthogonal V
    (:func:`orthogonalise`) and ``s`` ``(c,)`` the singular values σₖ = ‖wₖ‖, unsorted (a ``c``
    beyond ``r`` gives zeros).
    """
    r, c = a.shape
    for i in range(r):
        for j in range(c):
            w[i, j] = a[i, j]
    orthogonalise(w, v)
    for j in range(c):
        total = 0.0
        for i in range(r):
            total += w[i, j] * w[i, j]
        s[j] = math.sqrt(total)


@jit
def truncated_pinv(m: Floats, rcond: float, b: Floats, w: Floats, s: Floats, out: Floats) -> float:
    """Moore–Penrose pseudo-inverse ``out`` = M⁺ ``(c, r)`` of ``m`` ``(r, c)`` in work arrays.

    With M = U Σ Vᵀ: the columns of M are rotated (``r ≥ c``: M V = U Σ) or those of Mᵀ
    (``r < c``: Mᵀ U = V Σ) until orthogonal, so that M⁺ = V Σ⁺ Uᵀ is read off the rotated
    columns (σⱼ uⱼ or σⱼ vⱼ) and the rotations; 1/σⱼ is replaced by 0 where
    σⱼ ≤ ``rcond`` · σ_max, the rank rule of ``np.linalg.pinv(m, rcond)``.

    Args:
        m: ``(r, c)`` matrix (not modified).
        rcond: Relative cut-off of the singular values.
        b: ``(max(r, c), min(r, c))`` work array (the rotated columns).
        w: ``(k, k)`` work array, k = min(r, c) (the rotations).
        s: ``(k,)`` work array (receives 1/σⱼ², 0 for a dropped σⱼ).
        out: ``(c, r)`` receives M⁺.

    Returns:
        σ_min / σ_max over the k singular values (0 for a zero matrix): the conditioning the
        refinement's rank test reads.
    """
    rows, cols = m.shape
    tall = rows >= cols
    k = cols if tall else rows
    for i in range(rows):
        for j in range(cols):
            if tall:
                b[i, j] = m[i, j]
            else:
                b[j, i] = m[i, j]
    orthogonalise(b, w)
    largest = 0.0
    for j in range(k):
        acc = 0.0
        for i in range(b.shape[0]):
            acc += b[i, j] * b[i, j]
        s[j] = math.sqrt(acc)
        largest = max(largest, s[j])
    smallest = largest
    for j in range(k):
        smallest = min(smallest, s[j])
    cut = rcond * largest
    for j in range(k):
        sigma = s[j]
        s[j] = 1.0 / (sigma * sigma) if sigma > cut else 0.0
    for i in range(cols):
        for r in range(rows):
            acc = 0.0
            for j in range(k):
                # tall: M⁺ = W Σ⁻² (M W)ᵀ; wide: M⁺ = (Mᵀ W) Σ⁻² Wᵀ.
                acc += (w[i, j] * b[r, j] if tall else b[i, j] * w[r, j]) * s[j]
            out[i, r] = acc
    return smallest / largest if largest > 0.0 else 0.0


@jit
def pseudo_inverse(m: Floats, rcond: float, out: Floats) -> None:
    """Moore–Penrose pseudo-inverse ``out`` = M⁺ ``(c, r)`` of ``m`` ``(r, c)`` (:func:`truncated_pinv`).

    Args:
        m: ``(r, c)`` matrix (not modified).
        rcond: Relative cut-off of the singular values (σⱼ ≤ ``rcond`` · σ_max count as zero).
        out: ``(c, r)`` receives M⁺.
    """
    rows, cols = m.shape
    k = min(rows, cols)
    truncated_pinv(m, rcond, np.empty((max(rows, cols), k)), np.empty((k, k)), np.empty(k), out)
