"""Compiled kernels of reachability maps: manipulability of solutions and the choice among branches.

A map keeps, per target pose, the most manipulable admissible solution among a solver's branches
(or its only solution). Yoshikawa's manipulability w(q) is the product of the singular values of
the 6 × n tip Jacobian J in world axes (rows ω, v; Yoshikawa 1985, MR §5.4):

    w = |det J|            for n = 6,
    w = √det(J Jᵀ)         for n > 6,
    w = √det(Jᵀ J)         for n < 6,

computed here per solution from the Jacobian kernels of :mod:`robokin._kernels._poe`: for n = 6
by an LU factorisation with partial pivoting (the determinant is the signed product of the
pivots, :func:`._linalg.determinant`), otherwise as |det R| of a Householder QR factorisation
(:func:`._linalg.triangular_volume`) of the tall matrix (Jᵀ for n > 6,
J for n < 6; A = QR gives det(AᵀA) = det(R)²), which never squares the Jacobian: near a
singularity the Gram determinant's rounding (~1e-16 of its scale) would become ~1e-8 under
the square root.

The chain's constants come as in :mod:`robokin._kernels._poe` (``packed`` ``(m + 1, 4, 4)``), with
the tip's placement ``(upto, local)`` (``Chain.frame_placement``) and the affine map
θ_moving = A θ + b from the n joint variables to the m moving joints (``Chain.mimic_map``;
``mapped`` False when the variables are the moving joints themselves, A and b then unused).
Batched kernels are loops over the single-solution kernel; all run uncompiled
(``NUMBA_DISABLE_JIT=1``) with the same results.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._jit import jit
from ._linalg import determinant, triangular_volume
from ._poe import WORLD, packed_frame_jacobian

Floats = NDArray[np.float64]
Bools = NDArray[np.bool_]
Ints = NDArray[np.int64]

__all__ = ["best_branches", "manipulability", "manipulability_batch"]


@jit
def manipulability(
    packed: Floats,
    upto: int,
    local: Floats,
    mimic: Floats,
    offset: Floats,
    mapped: bool,
    q: Floats,
    moving: Floats,
    pose: Floats,
    jac_moving: Floats,
    jac: Floats,
    work: Floats,
    pivots: Ints,
) -> float:
    """Yoshikawa's manipulability of one configuration (see the module docstring).

    Args:
        packed: ``(m + 1, 4, 4)`` the chain's packed constants.
        upto: Moving joints before the tip frame.
        local: ``(4, 4)`` the tip's pose in the running frame after joint ``upto``.
        mimic: ``(m, n)`` A of θ_moving = A θ + b (read only when ``mapped``).
        offset: ``(m,)`` b (read only when ``mapped``).
        mapped: Whether the moving joints follow the variables through A and b.
        q: ``(n,)`` joint values [rad or m].
        moving: ``(m,)`` scratch (the moving joints' values).
        pose: ``(4, 4)`` scratch.
        jac_moving: ``(6, m)`` scratch (the Jacobian in the moving joints).
        jac: ``(6, n)`` scratch (the Jacobian in the variables; ``jac_moving`` itself when not mapped).
        work: ``(max(6, n), min(6, n))`` scratch.
        pivots: ``(6,)`` scratch (the LU row order for n = 6).

    Returns:
        w ≥ 0.
    """
    m = moving.shape[0]
    n = q.shape[0]
    if mapped:
        for i in range(m):
            s = offset[i]
            for j in range(n):
                s += mimic[i, j] * q[j]
            moving[i] = s
        packed_frame_jacobian(packed, moving, upto, local, WORLD, pose, jac_moving)
        for r in range(6):
            for j in range(n):
                s = 0.0
                for i in range(m):
                    s += jac_moving[r, i] * mimic[i, j]
                jac[r, j] = s
    else:
        packed_frame_jacobian(packed, q, upto, local, WORLD, pose, jac)
    if n > 6:
        for r in range(6):
            for j in range(n):
                work[j, r] = jac[r, j]  # Jᵀ, n × 6
        return triangular_volume(work)
    for r in range(6):
        for j in range(n):
            work[r, j] = jac[r, j]
    return abs(determinant(work, pivots)) if n == 6 else triangular_volume(work)


@jit
def manipulability_batch(
    packed: Floats,
    upto: int,
    local: Floats,
    mimic: Floats,
    offset: Floats,
    mapped: bool,
    q: Floats,
    out: Floats,
) -> None:
    """:func:`manipulability` of each row of ``q`` ``(N, n)`` into ``out`` ``(N,)``."""
    m = packed.shape[0] - 1
    n = q.shape[1]
    moving = np.empty(m)
    pose = np.empty((4, 4))
    jac_moving = np.empty((6, m))
    jac = np.empty((6, n)) if mapped else jac_moving
    work = np.empty((max(6, n), min(6, n)))
    pivots = np.empty(6, dtype=np.int64)
    for t in range(q.shape[0]):
        out[t] = manipulability(
            packed, upto, local, mimic, offset, mapped, q[t], moving, pose, jac_moving, jac, work, pivots
        )


@jit
def best_branches(
    packed: Floats,
    upto: int,
    local: Floats,
    mimic: Floats,
    offset: Floats,
    mapped: bool,
    q: Floats,
    admissible: Bools,
    score: bool,
    tie: float,
    found: Bools,
    best: Floats,
    q_best: Floats,
) -> None:
    """Per target, the most manipulable admissible branch: whether one exists, its w and its q.

    Branches are taken in slot order, and a later one replaces the chosen one only when its w is
    larger by more than the relative margin ``tie``: branches of equal manipulability (a wrist
    flip often is one) go to the lowest slot, not to whichever rounding favours. With ``score``
    False every admissible branch scores 0 (the first admissible one is chosen, w is 0).

    Args:
        packed: ``(m + 1, 4, 4)`` the chain's packed constants.
        upto: Moving joints before the tip frame.
        local: ``(4, 4)`` the tip's pose in the running frame after joint ``upto``.
        mimic: ``(m, n)`` A of θ_moving = A θ + b (read only when ``mapped``).
        offset: ``(m,)`` b (read only when ``mapped``).
        mapped: Whether the moving joints follow the variables through A and b.
        q: ``(N, S, n)`` the branches of N targets [rad or m] (finite where admissible).
        admissible: ``(N, S)`` which branches count (solved, within limits, collision-free).
        score: Compute the manipulability of the admissible branches.
        tie: Relative margin by which a later branch must be more manipulable to be chosen.
        found: ``(N,)`` receives whether target t has an admissible branch.
        best: ``(N,)`` receives its manipulability (0 where none, or without ``score``).
        q_best: ``(N, n)`` receives its joint values (NaN where none).
    """
    m = packed.shape[0] - 1
    n = q.shape[2]
    moving = np.empty(m)
    pose = np.empty((4, 4))
    jac_moving = np.empty((6, m))
    jac = np.empty((6, n)) if mapped else jac_moving
    work = np.empty((max(6, n), min(6, n)))
    pivots = np.empty(6, dtype=np.int64)
    for t in range(q.shape[0]):
        pick = -1
        top = 0.0
        for s in range(q.shape[1]):
            if not admissible[t, s]:
                continue
            w = 0.0
            if score:
                w = manipulability(
                    packed,
                    upto,
                    local,
                    mimic,
                    offset,
                    mapped,
                    q[t, s],
                    moving,
                    pose,
                    jac_moving,
                    jac,
                    work,
                    pivots,
                )
            if pick < 0 or w > top * (1.0 + tie):
                pick = s
                top = w
        found[t] = pick >= 0
        best[t] = top
        for j in range(n):
            q_best[t, j] = q[t, pick, j] if pick >= 0 else np.nan
