"""The collision checker: self-collision and obstacle queries for one chain, single or batched.

Pairs are checked at the level of owners (links and obstacles); an owner may hold several
shapes. A query runs in two phases:

1. *Broad phase* (one compiled kernel per call, :mod:`robokin._kernels._collision`): every
   shape is placed from ``chain.link_frames(q)``, and every shape pair gets a lower bound of its
   distance from the shapes' bounding spheres and oriented bounding boxes (separating axes). A
   pair whose bound exceeds ``padding`` cannot collide and is culled; the bounds also order and
   prune the distance search.
2. *Narrow phase* (coal): exact tests of the remaining pairs, nearest first, stopping at the
   first collision where only a yes/no answer is wanted. Each shape's coal transform is updated
   at most once per configuration, and request/result objects are reused.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import coal  # type: ignore[import-untyped]
import numpy as np
from numpy.typing import NDArray

from .._chain import Chain
from .._geometry import Visual
from .._validate import as_float_array, choice, require_finite
from ..errors import InputError, ShapeError, UnknownNameError
from ..typing import ArrayLike, FloatArray
from ._errors import CollisionWarning
from ._shapes import MESH_MODES, MeshMode, Obstacle, obstacle_pieces, visual_pieces
from ._srdf import SRDF, DisabledPair, read_srdf

__all__ = ["CollisionChecker", "Distance", "DistanceBatch"]

SrdfLike = str | bytes | os.PathLike[str] | SRDF | Iterable[DisabledPair]


def _frozen(value: Any) -> Any:
    array = np.array(value, dtype=np.float64)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Distance:
    """The closest pair of one configuration, as returned by :meth:`CollisionChecker.min_distance`.

    Attributes:
        distance: Signed distance [m] between the closest checked pair: the clearance when > 0;
            ≤ 0 when the pair is in contact or penetrates (then ``−distance`` is coal's
            penetration depth of the first contact, exact for primitives and an estimate for
            meshes). ``inf`` when no pair was measured (none checked, or all farther than the
            ``upper_bound`` asked for).
        pair: ``(name_a, name_b)`` of the closest pair (links or obstacles), or None.
        point_a: ``(3,)`` closest point on ``pair[0]``, in the base frame [m] (NaN when no pair).
        point_b: ``(3,)`` closest point on ``pair[1]``, in the base frame [m] (NaN when no pair).
    """

    distance: float
    pair: tuple[str, str] | None
    point_a: FloatArray
    point_b: FloatArray

    def __post_init__(self) -> None:
        object.__setattr__(self, "point_a", _frozen(self.point_a))
        object.__setattr__(self, "point_b", _frozen(self.point_b))


@dataclass(frozen=True, eq=False)
class DistanceBatch:
    """:meth:`CollisionChecker.min_distance` of N configurations.

    Attributes:
        distance: ``(N,)`` signed distances [m] (see :class:`Distance`).
        pairs: N closest pairs ``(name_a, name_b)`` (None where no pair was measured).
        point_a: ``(N, 3)`` closest points on ``pairs[i][0]``, base frame [m].
        point_b: ``(N, 3)`` closest points on ``pairs[i][1]``, base frame [m].
    """

    distance: FloatArray
    pairs: tuple[tuple[str, str] | None, ...]
    point_a: FloatArray
    point_b: FloatArray

    def __post_init__(self) -> None:
        for name in ("distance", "point_a", "point_b"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))

    def __len__(self) -> int:
        return int(self.distance.shape[0])

    def __getitem__(self, i: int) -> Distance:
        """The result of configuration ``i``."""
        return Distance(float(self.distance[i]), self.pairs[i], self.point_a[i], self.point_b[i])


_FLOAT64 = np.dtype(np.float64)
_NO_POINT = np.full(3, np.nan)
_NO_POINT.setflags(write=False)


def _disabled_pairs(srdf: SrdfLike | None) -> tuple[DisabledPair, ...]:
    if srdf is None:
        return ()
    if isinstance(srdf, SRDF):
        return srdf.disabled
    if isinstance(srdf, (str, bytes, os.PathLike)):
        return read_srdf(srdf).disabled
    pairs = tuple(srdf)
    for pair in pairs:
        if not isinstance(pair, DisabledPair):
            raise InputError(
                f"srdf must be a path, SRDF text, an SRDF or DisabledPair values; got a {type(pair).__name__}"
            )
    return pairs


def _transform(t: FloatArray) -> Any:
    return coal.Transform3s(np.ascontiguousarray(t[:3, :3]), np.ascontiguousarray(t[:3, 3]))


class CollisionChecker:
    """Self-collision and obstacle checks of a chain, backed by coal.

    Args:
        chain: The chain; its :attr:`~robokin.Chain.collisions` are the link geometry.
        srdf: Pairs not to check: an SRDF file path or text (its ``<disable_collisions>``), a
            :class:`~robokin.collision.SRDF`, or :class:`~robokin.collision.DisabledPair` values
            (e.g. from :func:`~robokin.collision.never_colliding_pairs`). Names the chain does not
            have are ignored (an SRDF describes the whole robot). Pairs may name obstacles.
        obstacles: Fixed shapes in the base frame: :class:`~robokin.collision.Obstacle` values or
            bare ``trimesh.Trimesh`` meshes (named ``obstacle0``, …).
        padding: Safety margin [m] ≥ 0: shapes closer than this count as colliding.
        geometry: Link geometry to use instead of ``chain.collisions`` (e.g. ``chain.visuals``).
        meshes: ``"triangles"`` (default) checks meshes as triangle surfaces, as pinocchio does;
            ``"convex"`` replaces each mesh by its convex hull: conservative (never misses a
            collision of the triangles), distances some 100× faster, and signed penetration
            depths for meshes.

    Pairs of links on the same rigid body (joined by fixed joints) and of adjacent bodies (one
    moving joint apart, counting through bodies without geometry, as MoveIt does) are never
    checked; neither are pairs of two obstacles.

    Queries take ``q`` of shape ``(n,)`` (one configuration) or ``(N, n)`` (a batch) and answer
    per configuration. A checker is not thread-safe (coal caches solver state per pair): make
    one per thread.

    Warns:
        CollisionWarning: Geometry that cannot be used (a missing mesh) was left out, or the
            checker has no pair to check at all (e.g. a URDF without ``<collision>`` elements:
            load it with ``collision_from_visual=True`` or pass ``geometry=``), so that every
            configuration would be reported collision-free.

    Raises:
        InputError: Bad obstacles, padding or srdf.
        UnknownNameError: Geometry attached to a link the chain does not have.
    """

    def __init__(
        self,
        chain: Chain,
        srdf: SrdfLike | None = None,
        obstacles: Sequence[Obstacle | Any] = (),
        padding: float = 0.0,
        *,
        geometry: Sequence[Visual] | None = None,
        meshes: MeshMode = "triangles",
    ) -> None:
        if not isinstance(chain, Chain):
            raise InputError(f"chain must be a robokin.Chain; got {type(chain).__name__}")
        if isinstance(padding, bool) or not isinstance(padding, (int, float, np.integer, np.floating)):
            raise InputError(f"padding must be a number ≥ 0 [m]; got {padding!r}")
        if not (math.isfinite(padding) and padding >= 0.0):
            raise InputError(f"padding must be a finite number ≥ 0 [m]; got {padding!r}")
        mode: MeshMode = choice(meshes, "meshes", MESH_MODES)
        self._chain = chain
        self._padding = float(padding)
        self._meshes = mode
        given = _disabled_pairs(srdf)
        self._arguments = (given, padding, None if geometry is None else tuple(geometry))
        link_index = {name: i for i, name in enumerate(chain.link_names)}
        visuals = chain.collisions if geometry is None else tuple(geometry)
        for visual in visuals:
            if isinstance(visual, Visual) and visual.link not in link_index:
                raise UnknownNameError("link", visual.link, chain.link_names)
        pieces = visual_pieces(visuals, link_index, mode)
        self._obstacles, obstacle_list = obstacle_pieces(obstacles, mode)
        clash = {o.name for o in self._obstacles} & set(link_index)
        if clash:
            raise InputError(f"obstacle names {sorted(clash)} are link names of the chain; rename them")
        pieces.extend(obstacle_list)
        self._pieces = tuple(pieces)
        self._build_pairs(given)
        self._prepare_arrays()
        if not self._pairs:
            if self._links:
                why = "every pair of its links is adjacent or disabled by the srdf"
            else:
                why = (
                    "no link has collision geometry; load the URDF with collision_from_visual=True "
                    "or pass geometry="
                )
            warnings.warn(
                f"this CollisionChecker checks no pair, so every configuration will be reported "
                f"collision-free: {why}",
                CollisionWarning,
                stacklevel=2,
            )

    def __getstate__(self) -> dict[str, Any]:
        """Pickle the construction arguments (coal objects cannot be pickled); rebuilt on load.

        This lets a checker travel to worker processes (multiprocessing, Dask).
        """
        srdf, padding, geometry = self._arguments
        return {
            "chain": self._chain,
            "srdf": srdf,
            "obstacles": self._obstacles,
            "padding": padding,
            "geometry": geometry,
            "meshes": self._meshes,
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Rebuild the checker from the arguments stored by :meth:`__getstate__`."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", CollisionWarning)  # issued when it was first built
            self.__init__(  # type: ignore[misc]
                state["chain"],
                state["srdf"],
                state["obstacles"],
                state["padding"],
                geometry=state["geometry"],
                meshes=state["meshes"],
            )

    # ------------------------------------------------------------------ setup

    def _build_pairs(self, disabled: tuple[DisabledPair, ...]) -> None:
        chain = self._chain
        links = list(dict.fromkeys(p.owner for p in self._pieces if p.frame >= 0))
        obstacles = list(dict.fromkeys(p.owner for p in self._pieces if p.frame < 0))
        body = {name: chain.link_parent_joint(name) for name in links}
        rank = {k: i for i, k in enumerate(sorted(set(body.values())))}
        skipped: dict[frozenset[str], DisabledPair] = {}
        for i, a in enumerate(links):
            for b in links[i + 1 :]:
                if abs(rank[body[a]] - rank[body[b]]) <= 1:
                    pair = DisabledPair(a, b, "Adjacent")
                    skipped[pair.key] = pair
        owners = set(links) | set(obstacles)
        for pair in disabled:
            if pair.link1 in owners and pair.link2 in owners:
                skipped.setdefault(pair.key, pair)
        self._disabled = tuple(skipped.values())
        pairs: list[tuple[str, str]] = []
        for i, a in enumerate(links):
            for b in links[i + 1 :]:
                if frozenset((a, b)) not in skipped:
                    pairs.append((a, b))
        for a in links:
            for b in obstacles:
                if frozenset((a, b)) not in skipped:
                    pairs.append((a, b))
        self._pairs = tuple(pairs)
        self._links = tuple(links)

    def _prepare_arrays(self) -> None:
        from .._kernels._collision import broad_phase, broad_phase_batch

        self._broad_phase = broad_phase
        self._broad_phase_batch = broad_phase_batch
        pieces = self._pieces
        by_owner: dict[str, list[int]] = {}
        for g, piece in enumerate(pieces):
            by_owner.setdefault(piece.owner, []).append(g)
        pi, pj, owner_pair = [], [], []
        for index, (a, b) in enumerate(self._pairs):
            for ga in by_owner[a]:
                for gb in by_owner[b]:
                    pi.append(ga)
                    pj.append(gb)
                    owner_pair.append(index)
        # Plain lists: the narrow phase indexes them one pair at a time from Python.
        self._pi, self._pj, self._owner_pair = pi, pj, owner_pair
        self._piece_pairs = np.array([pi, pj], dtype=np.intp).T.reshape(-1, 2).copy()
        count = len(pieces)
        # Each piece hangs from its link's frame (chain.link_frames) by constant poses; pieces of
        # obstacles (parent −1) are fixed in the base frame.
        self._parent = np.array([p.frame for p in pieces], dtype=np.intp)
        local = np.zeros((count, 2, 4, 4))
        for g, piece in enumerate(pieces):
            local[g, 0] = piece.T_owner_piece
            local[g, 1] = piece.T_owner_box
            local[g, 1, 3] = (*piece.half, piece.radius)  # the kernel's bounds row
        self._local = local
        self._uses_frames = bool((self._parent >= 0).any())
        self._single_shape = (self._chain.dof,)
        # Pieces fixed in the base frame (obstacles) are placed once, here.
        static = np.flatnonzero(self._parent < 0)
        self._static = frozenset(int(g) for g in static)
        self._static_placed = np.zeros((2 * count, 4, 3))
        self._static_placed[static, :3] = local[static, 0, :3, :3]
        self._static_placed[static, 3] = local[static, 0, :3, 3]
        # Buffers of the single-configuration path (a checker is not thread-safe).
        self._placed = self._static_placed.copy()
        self._lower = np.empty(len(pi))
        self._order = np.empty(len(pi), dtype=np.intp)
        # Arguments of the broad-phase kernel around ``full``, bound once (the hot path's calls).
        self._constants = (self._parent, self._local, self._piece_pairs, self._padding)
        self._buffers = (self._placed, self._lower, self._order)
        self._link_frames = self._chain.link_frames
        self._tf = [_transform(p.T_owner_piece) for p in pieces]
        self._collide = [
            coal.ComputeCollision(pieces[a].shape, pieces[b].shape) for a, b in zip(pi, pj, strict=True)
        ]
        self._distance = [
            coal.ComputeDistance(pieces[a].shape, pieces[b].shape) for a, b in zip(pi, pj, strict=True)
        ]
        request = coal.CollisionRequest()
        request.security_margin = self._padding
        self._request = request
        self._result = coal.CollisionResult()  # cleared before each query
        contact = coal.CollisionRequest(coal.CollisionRequestFlag.CONTACT, 1)
        self._contact_request = contact
        self._distance_request = coal.DistanceRequest()

    # ------------------------------------------------------------------ properties

    @property
    def chain(self) -> Chain:
        """The chain being checked."""
        return self._chain

    @property
    def padding(self) -> float:
        """Safety margin [m]: shapes closer than this count as colliding."""
        return self._padding

    @property
    def meshes(self) -> MeshMode:
        """How meshes are checked: ``"triangles"`` or ``"convex"`` (their hulls)."""
        return self._meshes

    @property
    def obstacles(self) -> tuple[Obstacle, ...]:
        """The obstacles, in the base frame."""
        return self._obstacles

    @property
    def links(self) -> tuple[str, ...]:
        """Links that have collision geometry, in chain order."""
        return self._links

    @property
    def pairs(self) -> tuple[tuple[str, str], ...]:
        """The pairs checked: link–link first, then link–obstacle."""
        return self._pairs

    @property
    def disabled_pairs(self) -> tuple[DisabledPair, ...]:
        """Pairs not checked (adjacent or rigidly joined links, then the SRDF's that apply)."""
        return self._disabled

    def __repr__(self) -> str:
        return (
            f"CollisionChecker({len(self._links)} links, {len(self._obstacles)} obstacles, "
            f"{len(self._pairs)} pairs, padding={self._padding})"
        )

    # ------------------------------------------------------------------ internals

    def _configs(self, q: ArrayLike) -> tuple[FloatArray, bool]:
        arr = as_float_array(q, "q")
        n = self._chain.dof
        if arr.shape == (n,):
            single = True
            arr = arr.reshape(1, n)
        elif arr.ndim == 2 and arr.shape[1] == n:
            single = False
        else:
            raise ShapeError("q", arr.shape, f"({n},) or (N, {n}) joint values")
        require_finite(arr, "q")
        return arr, single

    def _broad_one(self, q: FloatArray, full: bool) -> tuple[FloatArray, FloatArray, Any, int]:
        """Placements ``(2G, 4, 3)``, lower bounds ``(P,)``, pair order ``(P,)`` and candidate count.

        ``q`` is one validated configuration; see :func:`robokin._kernels._collision.broad_phase`
        for ``full``. The arrays are the checker's own buffers, overwritten by the next call.
        """
        frames = self._link_frames(q) if self._uses_frames else np.zeros((1, 4, 4))
        count = self._broad_phase(frames, *self._constants, full, *self._buffers)
        return self._placed, self._lower, self._order, int(count)

    def _broad_many(
        self, qb: FloatArray, full: bool
    ) -> tuple[FloatArray, FloatArray, NDArray[np.intp], NDArray[np.intp]]:
        """:meth:`_broad_one` of ``(N, n)`` configurations, with a leading N on every output."""
        count, pairs = qb.shape[0], len(self._pi)
        frames = self._chain.link_frames(qb) if self._uses_frames else np.zeros((count, 1, 4, 4))
        placed = np.empty((count, *self._static_placed.shape))
        placed[:] = self._static_placed
        lower = np.empty((count, pairs))
        order = np.empty((count, pairs), dtype=np.intp)
        found = np.zeros(count, dtype=np.intp)
        self._broad_phase_batch(frames, *self._constants, full, placed, lower, order, found)
        return placed, lower, order, found

    def _place(self, placed: FloatArray, fresh: set[int], g: int) -> Any:
        """Piece ``g``'s coal transform, updated from ``placed`` once per configuration.

        Each piece owns one ``Transform3s`` that is overwritten in place (cheaper than building
        one per query); ``fresh`` holds the pieces already placed for this configuration.
        """
        t = self._tf[g]
        if g not in fresh:
            t.setTransform(placed[g, :3], placed[g, 3])
            fresh.add(g)
        return t

    def _colliding(self, placed: FloatArray, candidates: list[int], first: bool) -> list[int]:
        """Indices of the colliding owner pairs among ``candidates`` (only the first if ``first``)."""
        found: list[int] = []
        fresh = set(self._static)
        seen: set[int] = set()
        request, result = self._request, self._result
        owner_pair, pi, pj, collide = self._owner_pair, self._pi, self._pj, self._collide
        tf = self._tf
        for p in candidates:
            owner = owner_pair[p]
            if owner in seen:
                continue
            a, b = pi[p], pj[p]
            # Each piece's transform is written once per configuration (see _place).
            if a not in fresh:
                tf[a].setTransform(placed[a, :3], placed[a, 3])
                fresh.add(a)
            if b not in fresh:
                tf[b].setTransform(placed[b, :3], placed[b, 3])
                fresh.add(b)
            result.clear()
            collide[p](tf[a], tf[b], request, result)
            if result.isCollision():
                found.append(owner)
                seen.add(owner)
                if first:
                    break
        return found

    def _closest(
        self, placed: FloatArray, lower: FloatArray, order: Any, upper_bound: float
    ) -> tuple[float, int, FloatArray, FloatArray]:
        """Signed distance, piece pair and closest points of the closest pair of one configuration."""
        fresh = set(self._static)
        pi, pj = self._pi, self._pj
        ranked = order.tolist()
        # Penetrating pairs first: a contact query gives the signed depth and points.
        best = (math.inf, -1, _NO_POINT, _NO_POINT)
        for p in ranked:
            if lower[p] > 0.0:
                break
            result = coal.CollisionResult()
            self._collide[p](
                self._place(placed, fresh, pi[p]),
                self._place(placed, fresh, pj[p]),
                self._contact_request,
                result,
            )
            if result.isCollision():
                contact = result.getContact(0)
                depth = min(float(contact.penetration_depth), 0.0)
                if depth < best[0] or best[1] < 0:
                    best = (depth, p, contact.getNearestPoint1(), contact.getNearestPoint2())
        if best[1] >= 0:
            return best
        for p in ranked:
            if lower[p] >= min(best[0], upper_bound):
                break
            result = coal.DistanceResult()
            self._distance[p](
                self._place(placed, fresh, pi[p]),
                self._place(placed, fresh, pj[p]),
                self._distance_request,
                result,
            )
            d = float(result.min_distance)
            if d < best[0] and d <= upper_bound:
                best = (d, p, result.getNearestPoint1(), result.getNearestPoint2())
        return best

    def _owner_names(self, piece_pair: int) -> tuple[str, str]:
        return self._pairs[self._owner_pair[piece_pair]]

    # ------------------------------------------------------------------ queries

    def in_collision(self, q: ArrayLike) -> Any:
        """Whether the chain collides with itself or an obstacle (closer than ``padding``).

        Args:
            q: ``(n,)`` or ``(N, n)`` joint values [rad or m].

        Returns:
            ``bool`` for one configuration, ``(N,)`` bool array for a batch.

        Raises:
            ShapeError, NonFiniteError: Bad ``q``.
        """
        if type(q) is np.ndarray and q.dtype is _FLOAT64 and q.shape == self._single_shape:
            # The hot path, inlined: link_frames validates the values (finite) of one
            # configuration; no new arrays besides the link frames.
            if not self._uses_frames:
                require_finite(q, "q")
                return False  # obstacles alone: no pair to check
            count = self._broad_phase(self._link_frames(q), *self._constants, False, *self._buffers)
            if not count:
                return False
            return bool(self._colliding(self._placed, self._order[:count].tolist(), True))
        qb, single = self._configs(q)
        if single:
            placed, _, order, count = self._broad_one(qb[0], False)
            return bool(count) and bool(self._colliding(placed, order[:count].tolist(), True))
        placements, _, orders, found = self._broad_many(qb, False)
        out = np.zeros(qb.shape[0], dtype=bool)
        for i in np.flatnonzero(found).tolist():
            candidates = orders[i, : found[i]].tolist()
            out[i] = bool(self._colliding(placements[i], candidates, True))
        return out

    def colliding_pairs(self, q: ArrayLike) -> Any:
        """The colliding pairs, in the order of :attr:`pairs`.

        Args:
            q: ``(n,)`` or ``(N, n)`` joint values.

        Returns:
            A tuple of ``(name_a, name_b)`` pairs (empty exactly when :meth:`in_collision` is
            False), or one such tuple per configuration for a batch.
        """
        qb, single = self._configs(q)
        if single:
            placed, _, order, count = self._broad_one(qb[0], False)
            found = sorted(self._colliding(placed, order[:count].tolist(), False))
            return tuple(self._pairs[k] for k in found)
        placements, _, orders, counts = self._broad_many(qb, False)
        out = []
        for i in range(qb.shape[0]):
            candidates = orders[i, : counts[i]].tolist()
            found = sorted(self._colliding(placements[i], candidates, False))
            out.append(tuple(self._pairs[k] for k in found))
        return tuple(out)

    def min_distance(self, q: ArrayLike, *, upper_bound: float = math.inf) -> Any:
        """The closest checked pair and its signed distance, with the closest points.

        The distance ignores ``padding`` (it is geometric); :meth:`in_collision` is True exactly
        when it is below ``padding`` (≤ 0 for ``padding = 0``), up to coal's tolerances.

        Args:
            q: ``(n,)`` or ``(N, n)`` joint values.
            upper_bound: Pairs surely farther than this [m] are not measured (faster); when no
                pair is closer, the result has ``distance = inf``.

        Returns:
            A :class:`Distance`, or a :class:`DistanceBatch` for ``(N, n)``.
        """
        qb, single = self._configs(q)
        if not (isinstance(upper_bound, (int, float)) and upper_bound > 0):
            raise InputError(f"upper_bound must be a positive number [m]; got {upper_bound!r}")
        if single:
            placed, lower, order, _ = self._broad_one(qb[0], True)
            d, p, pa, pb = self._closest(placed, lower, order, float(upper_bound))
            if p < 0:
                return Distance(math.inf, None, _NO_POINT, _NO_POINT)
            return Distance(float(d), self._owner_names(p), pa, pb)
        placements, lowers, orders, _ = self._broad_many(qb, True)
        count = qb.shape[0]
        distance = np.full(count, np.inf)
        points_a = np.full((count, 3), np.nan)
        points_b = np.full((count, 3), np.nan)
        pairs: list[tuple[str, str] | None] = [None] * count
        for i in range(count):
            d, p, pa, pb = self._closest(placements[i], lowers[i], orders[i], float(upper_bound))
            if p >= 0:
                distance[i], points_a[i], points_b[i] = d, pa, pb
                pairs[i] = self._owner_names(p)
        return DistanceBatch(distance, tuple(pairs), points_a, points_b)

    def distance_gradient(
        self, q: ArrayLike, *, upper_bound: float = math.inf
    ) -> tuple[Distance, FloatArray]:
        """The closest pair of one configuration and the gradient of its distance in q.

        For the closest points p_a (on body a) and p_b (on body b) with d = ‖p_b − p_a‖ and
        n = (p_b − p_a)/d, ∂d/∂q = nᵀ (J_b(p_b) − J_a(p_a)), J_x being the base-frame velocity
        Jacobian of the point, fixed to its link (zero for obstacles). For penetrating pairs the
        sign is flipped so that the gradient still points towards separation.

        Args:
            q: ``(n,)`` joint values.
            upper_bound: As for :meth:`min_distance`.

        Returns:
            ``(Distance, (n,) gradient [m/rad or m/m])``; the gradient is zero when no pair was
            measured or the points coincide.
        """
        qb, single = self._configs(q)
        if not single:
            raise ShapeError("q", qb.shape, f"({self._chain.dof},): one configuration")
        result = self.min_distance(qb[0], upper_bound=upper_bound)
        grad = np.zeros(self._chain.dof)
        if result.pair is None:
            return result, grad
        gap = result.point_b - result.point_a
        norm = float(np.linalg.norm(gap))
        if norm < 1e-12:
            return result, grad
        normal = gap / norm
        if result.distance < 0.0:
            normal = -normal
        for name, point, sign in (
            (result.pair[0], result.point_a, -1.0),
            (result.pair[1], result.point_b, 1.0),
        ):
            if name not in self._chain.link_names:
                continue
            jac = self._chain.jacobian(qb[0], "space", link=name)
            # Velocity of the point fixed to the link: v + ω × p (space twist, MR §5.1.1).
            velocity = jac[3:] + np.cross(jac[:3].T, point).T
            grad += sign * normal @ velocity
        return result, grad
