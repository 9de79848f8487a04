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
def _box_separation(
    ca: FloatArray,
    axa: FloatArray,
    ha: FloatArray,
    cb: FloatArray,
    axb: FloatArray,
    hb: FloatArray,
    enough: float,
) -> float:
    """Largest separating-axis gap [m] of two boxes (≤ 0 when they overlap on every axis).

    Args:
        ca: ``(3,)`` centre of box a [m].
        axa: ``(3, 3)`` axes of box a, as columns.
        ha: ``(3,)`` half extents of box a along its axes [m].
        cb: ``(3,)`` centre of box b [m].
        axb: ``(3, 3)`` axes of box b, as columns.
        hb: ``(3,)`` half extents of box b [m].
        enough: Stop at the first axis whose gap exceeds this [m] (``inf``: try all 15); the
            value returned is then a smaller lower bound, still above ``enough``.
    """
    t0 = cb[0] - ca[0]
    t1 = cb[1] - ca[1]
    t2 = cb[2] - ca[2]
    best = -math.inf
    axis = np.empty(3)
    for k in range(15):
        if k < 3:
            axis[0] = axa[0, k]
            axis[1] = axa[1, k]
            axis[2] = axa[2, k]
        elif k < 6:
            axis[0] = axb[0, k - 3]
            axis[1] = axb[1, k - 3]
            axis[2] = axb[2, k - 3]
        else:
            i = (k - 6) // 3
            j = (k - 6) % 3
            axis[0] = axa[1, i] * axb[2, j] - axa[2, i] * axb[1, j]
            axis[1] = axa[2, i] * axb[0, j] - axa[0, i] * axb[2, j]
            axis[2] = axa[0, i] * axb[1, j] - axa[1, i] * axb[0, j]
            norm = math.sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2])
            if norm < _PARALLEL:
                continue
            axis[0] /= norm
            axis[1] /= norm
            axis[2] /= norm
        gap = abs(t0 * axis[0] + t1 * axis[1] + t2 * axis[2])
        for c in range(3):
            gap -= ha[c] * abs(axa[0, c] * axis[0] + axa[1, c] * axis[1] + axa[2, c] * axis[2])
            gap -= hb[c] * abs(axb[0, c] * axis[0] + axb[1, c] * axis[1] + axb[2, c] * axis[2])
        if gap > best:
            best = gap
            if best > enough:
                break
    return best


@jit
def _compose(frame: FloatArray, local: FloatArray, rot: FloatArray, pos: FloatArray) -> None:
    """``rot, pos`` ← rotation and translation of ``frame @ local`` (both ``(4, 4)`` rigid)."""
    for i in range(3):
        for j in range(3):
            rot[i, j] = frame[i, 0] * local[0, j] + frame[i, 1] * local[1, j] + frame[i, 2] * local[2, j]
        pos[i] = (
            frame[i, 0] * local[0, 3] + frame[i, 1] * local[1, 3] + frame[i, 2] * local[2, 3] + frame[i, 3]
        )


@jit
def broad_phase(
    frames: FloatArray,
    parent: IntArray,
    local: FloatArray,
    bounds: FloatArray,
    pairs: IntArray,
    padding: float,
    full: bool,
    rot: FloatArray,
    pos: FloatArray,
    lower: FloatArray,
    order: IntArray,
) -> int:
    """Place every piece of one configuration and bound the distance of every pair from below.

    Args:
        frames: ``(F, 4, 4)`` parent frames in the base frame (link frames of one configuration).
        parent: ``(G,)`` index of each piece's parent in ``frames``; −1 for pieces fixed in the
            base frame (obstacles), whose ``rot``/``pos`` are left untouched (set once by the
            caller).
        local: ``(G, 2, 4, 4)`` per piece: ``T_parent_piece`` (the shape's pose) and
            ``T_parent_box`` (its bounding box's centre and axes), both constant.
        bounds: ``(G, 4)`` per piece: box half extents ``(3,)`` and bounding-sphere radius [m]
            (the sphere is centred on the box centre).
        pairs: ``(P, 2)`` piece indices of the pairs to bound.
        padding: Pairs whose lower bound is ≤ this [m] are the candidates.
        full: True: the tightest bound of every pair, and every pair ranked (for distance
            queries). False: bounds of pairs beyond ``padding`` stop at the first bound that
            exceeds it, and only the candidates are ranked (for yes/no queries). The candidates,
            their bounds and their order are the same either way.
        rot: ``(G, 3, 3)`` out: rotation of each piece in the base frame.
        pos: ``(G, 3)`` out: position of each piece in the base frame [m].
        lower: ``(P,)`` out: lower bound of each pair's distance [m] (see the module docstring).
        order: ``(P,)`` out: the candidates by increasing lower bound (ties by pair index), then
            (if ``full``) the other pairs likewise.

    Returns:
        ``count``: the number of candidates, pairs whose lower bound is ≤ ``padding``.
    """
    count = parent.shape[0]
    box_rot = np.empty((count, 3, 3))
    box_pos = np.empty((count, 3))
    for g in range(count):
        f = parent[g]
        if f < 0:
            box_rot[g] = local[g, 1, :3, :3]
            box_pos[g] = local[g, 1, :3, 3]
        else:
            _compose(frames[f], local[g, 0], rot[g], pos[g])
            _compose(frames[f], local[g, 1], box_rot[g], box_pos[g])
    enough = math.inf if full else padding + CULL_TOLERANCE
    found = 0
    for p in range(pairs.shape[0]):
        a = pairs[p, 0]
        b = pairs[p, 1]
        dx = box_pos[a, 0] - box_pos[b, 0]
        dy = box_pos[a, 1] - box_pos[b, 1]
        dz = box_pos[a, 2] - box_pos[b, 2]
        bound = math.sqrt(dx * dx + dy * dy + dz * dz) - bounds[a, 3] - bounds[b, 3]
        if bound <= enough:
            box = _box_separation(
                box_pos[a], box_rot[a], bounds[a, :3], box_pos[b], box_rot[b], bounds[b, :3], enough
            )
            bound = max(bound, box)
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
    bounds: FloatArray,
    pairs: IntArray,
    padding: float,
    full: bool,
    rot: FloatArray,
    pos: FloatArray,
    lower: FloatArray,
    order: IntArray,
    found: IntArray,
) -> None:
    """:func:`broad_phase` of N configurations: ``frames`` ``(N, F, 4, 4)``; outputs with a leading N.

    ``rot`` ``(N, G, 3, 3)`` and ``pos`` ``(N, G, 3)`` must hold the fixed pieces' placements in
    every row; ``found`` ``(N,)`` receives each configuration's candidate count.
    """
    for i in range(frames.shape[0]):
        found[i] = broad_phase(
            frames[i], parent, local, bounds, pairs, padding, full, rot[i], pos[i], lower[i], order[i]
        )
