"""Broad phase of the collision checker: piece placements and conservative lower bounds per pair.

A *piece* is one collision shape, fixed to a parent frame (a link, or the base for obstacles).
Each piece carries two bounding volumes, both fixed in its parent frame: an oriented box (centre
and axes ``T_parent_box``, half extents ``h``) and a sphere about the box centre (radius ``r``).
For a pair of pieces a and b, two lower bounds of the distance between the shapes follow:

* spheres: ``‖c_a − c_b‖ − r_a − r_b``;
* boxes (separating-axis theorem, Gottschalk, Lin & Manocha 1996, "OBBTree", §4): for a unit
  axis L, the projections of the boxes onto L are intervals of half widths
  ``ρ_x = Σᵢ h_x,ᵢ |A_x,ᵢ · L|`` around ``c_x · L``, and since projection onto a unit vector is
  1-Lipschitz, ``|(c_b − c_a) · L| − ρ_a − ρ_b`` bounds the distance from below. The 15 axes of
  the theorem are tried (3 + 3 face normals, 9 normalised edge cross products).

The larger of the two, less :data:`CULL_TOLERANCE` (so that rounding and the narrow phase's own
tolerances can never turn a contact into a culled pair), is the pair's lower bound. A pair whose
bound exceeds the padding cannot collide and never reaches the narrow phase.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..typing import FloatArray
from ._jit import jit

IntArray = NDArray[np.intp]

__all__ = ["CULL_TOLERANCE", "broad_phase", "broad_phase_batch"]

#: Slack [m] subtracted from every lower bound: far above rounding (≈ 1e-15 m on metre-sized
#: scenes) and above coal's GJK tolerance (1e-6), far below any useful padding.
CULL_TOLERANCE = 1e-5
# Cross-product axes shorter than this (near-parallel edges) are skipped: their direction is
# ill-defined and the face axes already cover that case.
_PARALLEL = 1e-6


@jit
def _box_separation(placed: FloatArray, local: FloatArray, a: int, b: int, enough: float) -> float:
    """Largest separating-axis gap [m] of the boxes of pieces a and b (≤ 0 if they overlap).

    Args:
        placed: ``(2G, 4, 3)`` placements (see :func:`broad_phase`); box g is at row G + g.
        local: ``(G, 2, 4, 4)`` piece constants; ``local[g, 1, 3, :3]`` are box g's half extents.
        a: Index of the first piece.
        b: Index of the second piece.
        enough: Stop at the first axis whose gap exceeds this [m] (``inf``: try all 15); the
            value returned is then a smaller lower bound, still above ``enough``.
    """
    count = local.shape[0]
    ia = count + a
    ib = count + b
    t0 = placed[ib, 3, 0] - placed[ia, 3, 0]
    t1 = placed[ib, 3, 1] - placed[ia, 3, 1]
    t2 = placed[ib, 3, 2] - placed[ia, 3, 2]
    best = -math.inf
    for k in range(15):
        if k < 3:
            x, y, z = placed[ia, 0, k], placed[ia, 1, k], placed[ia, 2, k]
        elif k < 6:
            x, y, z = placed[ib, 0, k - 3], placed[ib, 1, k - 3], placed[ib, 2, k - 3]
        else:
            i = (k - 6) // 3
            j = (k - 6) % 3
            x = placed[ia, 1, i] * placed[ib, 2, j] - placed[ia, 2, i] * placed[ib, 1, j]
            y = placed[ia, 2, i] * placed[ib, 0, j] - placed[ia, 0, i] * placed[ib, 2, j]
            z = placed[ia, 0, i] * placed[ib, 1, j] - placed[ia, 1, i] * placed[ib, 0, j]
            norm = math.sqrt(x * x + y * y + z * z)
            if norm < _PARALLEL:
                continue
            x, y, z = x / norm, y / norm, z / norm
        gap = abs(t0 * x + t1 * y + t2 * z)
        for c in range(3):
            gap -= local[a, 1, 3, c] * abs(placed[ia, 0, c] * x + placed[ia, 1, c] * y + placed[ia, 2, c] * z)
            gap -= local[b, 1, 3, c] * abs(placed[ib, 0, c] * x + placed[ib, 1, c] * y + placed[ib, 2, c] * z)
        if gap > best:
            best = gap
            if best > enough:
                break
    return best


@jit
def _compose(
    frames: FloatArray, f: int, local: FloatArray, g: int, s: int, placed: FloatArray, h: int
) -> None:
    """``placed[h]`` ← rotation (rows 0–2) and translation (row 3) of ``frames[f] @ local[g, s]``.

    Only the first three rows of ``local[g, s]`` are read (rigid transforms). Indices rather than
    sub-array views: views cost more than this arithmetic in compiled code.
    """
    for i in range(3):
        for j in range(3):
            placed[h, i, j] = (
                frames[f, i, 0] * local[g, s, 0, j]
                + frames[f, i, 1] * local[g, s, 1, j]
                + frames[f, i, 2] * local[g, s, 2, j]
            )
        placed[h, 3, i] = (
            frames[f, i, 0] * local[g, s, 0, 3]
            + frames[f, i, 1] * local[g, s, 1, 3]
            + frames[f, i, 2] * local[g, s, 2, 3]
            + frames[f, i, 3]
        )


@jit
def broad_phase(
    frames: FloatArray,
    parent: IntArray,
    local: FloatArray,
    pairs: IntArray,
    padding: float,
    full: bool,
    placed: FloatArray,
    lower: FloatArray,
    order: IntArray,
) -> int:
    """Place every piece of one configuration and bound the distance of every pair from below.

    Args:
        frames: ``(F, 4, 4)`` parent frames in the base frame (link frames of one configuration).
        parent: ``(G,)`` index of each piece's parent in ``frames``; −1 for pieces fixed in the
            base frame (obstacles), whose placement rows are left untouched (set once by the
            caller).
        local: ``(G, 2, 4, 4)`` per piece, constant: ``T_parent_piece`` (the shape's pose) and
            ``T_parent_box`` (its bounding box's centre and axes), whose last row (0 0 0 1 in a
            transform) holds instead the box half extents ``(3,)`` and the radius of the
            bounding sphere, centred on the box [m].
        pairs: ``(P, 2)`` piece indices of the pairs to bound.
        padding: Pairs whose lower bound is ≤ this [m] are the candidates.
        full: True: the tightest bound of every pair, and every pair ranked (for distance
            queries). False: bounds of pairs beyond ``padding`` stop at the first bound that
            exceeds it, and only the candidates are ranked (for yes/no queries). The candidates,
            their bounds and their order are the same either way.
        placed: ``(2G, 4, 3)`` out: row g < G the placement of piece g in the base frame,
            rotation in rows 0–2 and position [m] in row 3 (coal's ``setTransform(placed[g, :3],
            placed[g, 3])``); rows G + g that of its bounding box (scratch).
        lower: ``(P,)`` out: lower bound of each pair's distance [m] (see the module docstring).
        order: ``(P,)`` out: the candidates by increasing lower bound (ties by pair index), then
            (if ``full``) the other pairs likewise.

    Returns:
        ``count``: the number of candidates, pairs whose lower bound is ≤ ``padding``.
    """
    count = parent.shape[0]
    for g in range(count):
        f = parent[g]
        if f < 0:
            for i in range(3):
                for j in range(3):
                    placed[count + g, i, j] = local[g, 1, i, j]
                placed[count + g, 3, i] = local[g, 1, i, 3]
        else:
            _compose(frames, f, local, g, 0, placed, g)
            _compose(frames, f, local, g, 1, placed, count + g)
    enough = math.inf if full else padding + CULL_TOLERANCE
    found = 0
    for p in range(pairs.shape[0]):
        a = pairs[p, 0]
        b = pairs[p, 1]
        dx = placed[count + a, 3, 0] - placed[count + b, 3, 0]
        dy = placed[count + a, 3, 1] - placed[count + b, 3, 1]
        dz = placed[count + a, 3, 2] - placed[count + b, 3, 2]
        bound = math.sqrt(dx * dx + dy * dy + dz * dz) - local[a, 1, 3, 3] - local[b, 1, 3, 3]
        if bound <= enough:
            bound = max(bound, _box_separation(placed, local, a, b, enough))
        lower[p] = bound - CULL_TOLERANCE
        if lower[p] <= padding:
            # Insertion into the ranked candidates (few, and nearly sorted in practice).
            i = found
            while i > 0 and lower[order[i - 1]] > lower[p]:
                order[i] = order[i - 1]
                i -= 1
            order[i] = p
            found += 1
    if full and found < pairs.shape[0]:
        rest = np.empty(pairs.shape[0] - found, dtype=np.intp)
        k = 0
        for p in range(pairs.shape[0]):
            if lower[p] > padding:
                rest[k] = p
                k += 1
        ranked = np.argsort(lower[rest], kind="mergesort")
        for i in range(rest.shape[0]):
            order[found + i] = rest[ranked[i]]
    return found


@jit
def broad_phase_batch(
    frames: FloatArray,
    parent: IntArray,
    local: FloatArray,
    pairs: IntArray,
    padding: float,
    full: bool,
    placed: FloatArray,
    lower: FloatArray,
    order: IntArray,
    found: IntArray,
) -> None:
    """:func:`broad_phase` of N configurations: ``frames`` ``(N, F, 4, 4)``; outputs with a leading N.

    ``placed`` ``(N, 2G, 4, 3)`` must hold the fixed pieces' placements in every row; ``found``
    ``(N,)`` receives each configuration's candidate count.
    """
    for i in range(frames.shape[0]):
        found[i] = broad_phase(frames[i], parent, local, pairs, padding, full, placed[i], lower[i], order[i])
