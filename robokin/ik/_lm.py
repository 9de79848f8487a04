"""Linear-algebra kernels of the damped least-squares (Levenberg–Marquardt) IK solver.

Damped steps (one system or a stack of them, with a vectorised Cholesky factorisation for large
stacks) and the seeded restart generator. Pose and rotation errors live in :mod:`._pose`, the
chain's length scale in :mod:`._joints`, the thresholds in :mod:`._tolerances`.
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np
from scipy.linalg.lapack import dpotrf, dpotrs

from ..typing import FloatArray

__all__ = [
    "damped_step",
    "damped_step_batch",
    "identity",
    "restart_generator",
    "solve_spd",
    "solve_spd_batch",
]

# Batches of at least this many systems are solved with the vectorised Cholesky factorisation.
_SOA_SOLVE = 384
# Mixed into the ``seed`` of the restart generator.
_RESTART_SALT = 0x6B696E


def restart_generator(seed: int) -> np.random.Generator:
    """The restart generator of ``seed``, salted.

    The salt keeps it from replaying the stream of a user's own ``np.random.default_rng(seed)``
    (targets drawn from that stream would otherwise be hit exactly by a restart).
    """
    return np.random.default_rng((_RESTART_SALT, seed))


def damped_step(j: FloatArray, e: FloatArray, lam: float) -> FloatArray:
    """Levenberg–Marquardt step minimising ‖J Δ − e‖² + λ‖Δ‖², for ``(m, n)`` J, λ > 0."""
    m, n = j.shape
    if n < m:
        return solve_spd(j.T.dot(j) + lam * identity(n), j.T.dot(e))
    return j.T.dot(solve_spd(j.dot(j.T) + lam * identity(m), e))


@functools.cache
def identity(size: int) -> FloatArray:
    eye = np.eye(size)
    eye.setflags(write=False)
    return eye


def solve_spd(a: FloatArray, b: FloatArray) -> FloatArray:
    """Solve the small symmetric positive-definite system a x = b (Cholesky; lstsq as a fallback)."""
    factor, info = dpotrf(a)
    if info == 0:
        x, info = dpotrs(factor, b)
        if info == 0:
            out: FloatArray = x
            return out
    fallback: Any = np.linalg.lstsq(a, b, rcond=None)[0]
    return np.asarray(fallback, dtype=np.float64)


def damped_step_batch(j: FloatArray, e: FloatArray, lam: FloatArray) -> FloatArray:
    """Batched :func:`damped_step`: ``(k, m, n)`` J, ``(k, m)`` e, ``(k,)`` λ → ``(k, n)``."""
    _, m, n = j.shape
    jt = np.swapaxes(j, 1, 2)
    out: Any
    if n < m:
        a = jt @ j + lam[:, None, None] * identity(n)
        out = solve_spd_batch(a, (jt @ e[:, :, None])[:, :, 0])
    else:
        a = j @ jt + lam[:, None, None] * identity(m)
        out = (jt @ solve_spd_batch(a, e)[:, :, None])[:, :, 0]
    return out


def solve_spd_batch(a: FloatArray, b: FloatArray) -> FloatArray:
    """Solve ``(k, m, m)`` symmetric positive-definite systems for ``(k, m)`` right-hand sides.

    Large batches use a Cholesky factorisation written over the batch axis (a few vector
    operations per matrix entry, much cheaper than one LAPACK call per system); small ones, or
    any system whose factorisation fails, go to ``np.linalg.solve``.
    """
    k, m, _ = a.shape
    if k < _SOA_SOLVE:
        out: Any = np.linalg.solve(a, b[:, :, None])[:, :, 0]
        return out
    soa = a.transpose(1, 2, 0)  # (m, m, k): entry (i, j) is a contiguous-enough row of k values
    lower: list[list[Any]] = [[None] * m for _ in range(m)]
    with np.errstate(invalid="ignore", divide="ignore"):
        for c in range(m):
            diagonal = soa[c, c] - sum(lower[c][p] * lower[c][p] for p in range(c))
            root = np.sqrt(diagonal)
            lower[c][c] = root
            for r in range(c + 1, m):
                lower[r][c] = (soa[r, c] - sum(lower[r][p] * lower[c][p] for p in range(c))) / root
        y: list[Any] = []
        for r in range(m):
            y.append((b[:, r] - sum(lower[r][p] * y[p] for p in range(r))) / lower[r][r])
        x: list[Any] = [None] * m
        for r in reversed(range(m)):
            x[r] = (y[r] - sum(lower[p][r] * x[p] for p in range(r + 1, m))) / lower[r][r]
    result = np.stack(x, axis=1)
    bad = ~np.isfinite(result).all(axis=1)
    if bad.any():
        result[bad] = np.linalg.solve(a[bad], b[bad][:, :, None])[:, :, 0]
    return result
