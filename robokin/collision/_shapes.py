"""Obstacles placed in the base frame, and the conversion of all geometry to coal objects.

Every piece of geometry (a link's collision element or an obstacle) becomes one :class:`Piece`:
its coal shape, its fixed pose in its owner's frame, an oriented bounding box and a bounding
sphere. The bounding volumes let the checker's compiled broad phase skip every pair that cannot
touch; only the remaining pairs reach coal's narrow phase.
"""

from __future__ import annotations

import os
import threading
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import coal  # type: ignore[import-untyped]
import numpy as np

from .._geometry import Visual
from .._validate import transform_single
from ..errors import InputError
from ..typing import ArrayLike, FloatArray
from ._errors import CollisionWarning

__all__ = ["MeshMode", "Obstacle", "ObstacleKind", "Piece", "obstacle_pieces", "visual_pieces"]

ObstacleKind = Literal["box", "cylinder", "sphere", "mesh"]
#: How meshes are checked: ``"triangles"`` (the surface, as pinocchio does) or ``"convex"``
#: (their convex hull: conservative, much faster distances, signed penetration depths).
MeshMode = Literal["triangles", "convex"]
MESH_MODES: tuple[MeshMode, ...] = ("triangles", "convex")
_SIZES = {"box": 3, "cylinder": 2, "sphere": 1, "mesh": 3}

# Meshes read from files, shared by every checker: path → (vertices (V, 3), faces (F, 3)).
_MESHES: dict[str, tuple[FloatArray, Any]] = {}
_MESH_LOCK = threading.Lock()


def _frozen(value: ArrayLike, shape: tuple[int, ...], name: str) -> FloatArray:
    array = np.array(value, dtype=np.float64)
    if array.shape != shape:
        raise InputError(f"{name} must have shape {shape}; got {array.shape}")
    if not np.isfinite(array).all():
        raise InputError(f"{name} must be finite; got {array.tolist()}")
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Obstacle:
    """A fixed obstacle in the base frame of the chain.

    Build one with :meth:`box`, :meth:`sphere`, :meth:`cylinder` or :meth:`from_mesh`.

    Attributes:
        name: Unique name (used in pair reports and SRDF pairs).
        kind: ``"box"``, ``"cylinder"`` (along its local z, centred), ``"sphere"`` or ``"mesh"``.
        size: Box edge lengths ``(3,)`` [m]; cylinder ``(radius, length)`` [m]; sphere
            ``(radius,)`` [m]; mesh scale factors ``(3,)``.
        T_base_obstacle: ``(4, 4)`` pose of the shape in the base frame.
        mesh: For ``"mesh"``: a ``trimesh.Trimesh`` or the path of a mesh file.
    """

    name: str
    kind: ObstacleKind
    size: FloatArray
    T_base_obstacle: FloatArray
    mesh: Any = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise InputError(f"an obstacle needs a non-empty name; got {self.name!r}")
        if self.kind not in _SIZES:
            raise InputError(f"obstacle kind {self.kind!r} is not one of {tuple(_SIZES)}")
        size = _frozen(self.size, (_SIZES[self.kind],), f"size of obstacle {self.name!r}")
        if self.kind != "mesh" and not (size > 0.0).all():
            raise InputError(f"obstacle {self.name!r} needs positive sizes [m]; got {size.tolist()}")
        object.__setattr__(self, "size", size)
        pose = transform_single(self.T_base_obstacle, f"T_base_obstacle of {self.name!r}")
        if pose.shape != (4, 4):
            raise InputError(f"T_base_obstacle of {self.name!r} must be (4, 4); got {pose.shape}")
        object.__setattr__(self, "T_base_obstacle", _frozen(pose, (4, 4), "T_base_obstacle"))
        if self.kind == "mesh":
            if isinstance(self.mesh, (str, os.PathLike)):
                if not Path(self.mesh).is_file():
                    raise InputError(f"mesh file {str(self.mesh)!r} of obstacle {self.name!r} does not exist")
            elif not (hasattr(self.mesh, "vertices") and hasattr(self.mesh, "faces")):
                raise InputError(
                    f"obstacle {self.name!r}: mesh must be a trimesh.Trimesh or a file path; "
                    f"got {type(self.mesh).__name__}"
                )

    @classmethod
    def box(cls, name: str, size: ArrayLike, T_base_obstacle: ArrayLike | None = None) -> Obstacle:
        """A box of edge lengths ``size`` ``(3,)`` [m], centred at its pose (default: the base origin)."""
        return cls(name, "box", np.asarray(size, dtype=np.float64), _pose(T_base_obstacle))

    @classmethod
    def sphere(cls, name: str, radius: float, center: ArrayLike = (0.0, 0.0, 0.0)) -> Obstacle:
        """A sphere of ``radius`` [m] centred at ``center`` ``(3,)`` [m] in the base frame."""
        pose = np.eye(4)
        pose[:3, 3] = _frozen(center, (3,), "center")
        return cls(name, "sphere", np.array([radius], dtype=np.float64), pose)

    @classmethod
    def cylinder(
        cls, name: str, radius: float, length: float, T_base_obstacle: ArrayLike | None = None
    ) -> Obstacle:
        """A cylinder of ``radius`` and ``length`` [m] along the local z axis, centred at its pose."""
        return cls(name, "cylinder", np.array([radius, length], dtype=np.float64), _pose(T_base_obstacle))

    @classmethod
    def from_mesh(
        cls,
        name: str,
        mesh: Any,
        T_base_obstacle: ArrayLike | None = None,
        scale: ArrayLike = (1.0, 1.0, 1.0),
    ) -> Obstacle:
        """A triangle mesh (a ``trimesh.Trimesh`` or a mesh file), placed at ``T_base_obstacle``."""
        factors = np.broadcast_to(np.asarray(scale, dtype=np.float64), (3,))
        return cls(name, "mesh", factors, _pose(T_base_obstacle), mesh)


def _pose(value: ArrayLike | None) -> FloatArray:
    return np.eye(4) if value is None else np.asarray(value, dtype=np.float64)


@dataclass(frozen=True, eq=False)
class Piece:
    """One coal shape of a link or obstacle (internal).

    Attributes:
        owner: Link or obstacle name.
        frame: Index of the owner in ``chain.link_names``, or -1 for an obstacle.
        T_owner_piece: ``(4, 4)`` pose of the shape in its owner's frame (the base for obstacles).
        shape: The coal collision geometry.
        T_owner_box: ``(4, 4)`` centre and axes of the shape's bounding box in its owner's frame.
        half: ``(3,)`` half extents of the bounding box along its axes [m].
        radius: Radius [m] of the bounding sphere, centred on the box centre.
        keep: An object the shape depends on (the mesh model of a convex hull), kept alive.
    """

    owner: str
    frame: int
    T_owner_piece: FloatArray
    shape: Any
    T_owner_box: FloatArray
    half: FloatArray
    radius: float
    keep: Any = None

    @property
    def center(self) -> FloatArray:
        """``(3,)`` bounding-sphere (and box) centre in the owner's frame [m]."""
        return self.T_owner_box[:3, 3]


def _mesh_arrays(mesh: Any, what: str) -> tuple[FloatArray, Any] | None:
    """``(vertices, faces)`` of a trimesh or a mesh file (cached by path), None if unusable."""
    if not isinstance(mesh, (str, os.PathLike)):
        return np.asarray(mesh.vertices, dtype=np.float64), np.asarray(mesh.faces, dtype=np.int64)
    key = str(Path(mesh).resolve())
    with _MESH_LOCK:
        cached = _MESHES.get(key)
    if cached is not None:
        return cached
    import trimesh

    try:
        loaded = trimesh.load(key, force="mesh")
    except Exception as exc:  # trimesh raises many kinds; each becomes a warning
        warnings.warn(f"{what}: mesh {key!r} could not be read ({exc}); it is left out", CollisionWarning, 3)
        return None
    loaded_mesh: Any = loaded
    arrays = (
        np.array(loaded_mesh.vertices, dtype=np.float64),
        np.array(loaded_mesh.faces, dtype=np.int64),
    )
    for array in arrays:  # shared by every checker of the process: read-only
        array.setflags(write=False)
    with _MESH_LOCK:
        _MESHES[key] = arrays
    return arrays


def _bvh(vertices: FloatArray, faces: Any) -> Any:
    model = coal.BVHModelOBBRSS()
    model.beginModel(int(faces.shape[0]), int(vertices.shape[0]))
    model.addVertices(np.ascontiguousarray(vertices))
    model.addTriangles(np.ascontiguousarray(faces))
    model.endModel()
    return model


def _hull(model: Any, what: str) -> Any:
    """The convex hull of a mesh model (coal's qhull), or None (with a warning) when degenerate."""
    try:
        model.buildConvexHull(False, "Qt")
    except Exception as exc:  # qhull refuses flat or tiny meshes in several ways
        warnings.warn(
            f"{what}: no convex hull ({exc}); its triangles are checked instead", CollisionWarning, 4
        )
        return None
    return model.convex


def _piece(
    owner: str,
    frame: int,
    kind: str,
    size: FloatArray,
    pose: FloatArray,
    mesh: Any,
    what: str,
    meshes: MeshMode = "triangles",
) -> Piece | None:
    """The coal shape and bounding sphere of one element, or None (with a warning) if unusable."""
    keep: Any = None
    box = np.eye(4)  # bounding box centre and axes in the element's frame
    if kind == "box":
        shape: Any = coal.Box(*size.tolist())
        half, radius = 0.5 * size, 0.5 * float(np.linalg.norm(size))
    elif kind == "cylinder":
        shape = coal.Cylinder(float(size[0]), float(size[1]))
        half = np.array([size[0], size[0], 0.5 * size[1]])
        radius = float(np.hypot(size[0], 0.5 * size[1]))
    elif kind == "sphere":
        shape = coal.Sphere(float(size[0]))
        half, radius = np.full(3, float(size[0])), float(size[0])
    else:
        if mesh is None:
            warnings.warn(f"{what}: its mesh file was not found; it is left out", CollisionWarning, 3)
            return None
        arrays = _mesh_arrays(mesh, what)
        if arrays is None:
            return None
        vertices, faces = arrays
        if faces.ndim != 2 or faces.shape[0] == 0 or faces.shape[1] != 3:
            warnings.warn(f"{what}: mesh {mesh!r} has no triangles; it is left out", CollisionWarning, 3)
            return None
        vertices = vertices * size
        keep = shape = _bvh(vertices, faces)
        if meshes == "convex":
            hull = _hull(shape, what)
            shape = shape if hull is None else hull
        box, half = _bounding_box(vertices)
        radius = float(np.sqrt(((vertices - box[:3, 3]) ** 2).sum(axis=1).max()))
    frozen_pose = np.array(pose, dtype=np.float64)
    frozen_pose.setflags(write=False)
    owner_box = frozen_pose @ box
    for array in (owner_box, half):
        array.setflags(write=False)
    return Piece(owner, frame, frozen_pose, shape, owner_box, half, radius, keep)


def _bounding_box(vertices: FloatArray) -> tuple[FloatArray, FloatArray]:
    """A box holding every vertex: ``(4, 4)`` centre and axes, ``(3,)`` half extents [m].

    The smaller (by volume) of the box along the mesh's own axes and the box along the principal
    axes of its vertices; a hull's vertices are a subset of the mesh's, so the box holds the
    convex hull too.
    """
    candidates = [np.eye(3)]
    if vertices.shape[0] >= 4:
        spread = vertices - vertices.mean(axis=0)
        _, vectors = np.linalg.eigh(spread.T @ spread)
        if np.linalg.det(vectors) < 0.0:
            vectors[:, 0] = -vectors[:, 0]
        candidates.append(vectors)
    boxes = []
    for axes in candidates:
        coordinates = vertices @ axes
        lo, hi = coordinates.min(axis=0), coordinates.max(axis=0)
        boxes.append((float(np.prod(hi - lo)), axes, lo, hi))
    _, axes, lo, hi = min(boxes, key=lambda item: item[0])
    box = np.eye(4)
    box[:3, :3] = axes
    box[:3, 3] = axes @ (0.5 * (lo + hi))
    return box, 0.5 * (hi - lo)


def visual_pieces(
    visuals: Sequence[Visual], link_index: dict[str, int], meshes: MeshMode = "triangles"
) -> list[Piece]:
    """Coal pieces of a chain's collision elements (``robokin.Visual`` records)."""
    out = []
    for visual in visuals:
        if not isinstance(visual, Visual):
            raise InputError(
                f"collision geometry must be robokin.Visual records; got {type(visual).__name__}"
            )
        piece = _piece(
            visual.link,
            link_index[visual.link],
            visual.kind,
            visual.size,
            visual.T_link_visual,
            visual.mesh,
            f"collision geometry of link {visual.link!r}",
            meshes,
        )
        if piece is not None:
            out.append(piece)
    return out


def obstacle_pieces(
    obstacles: Sequence[Any], meshes: MeshMode = "triangles"
) -> tuple[tuple[Obstacle, ...], list[Piece]]:
    """Validate obstacles (``Obstacle`` or bare ``trimesh.Trimesh`` in the base frame) → pieces."""
    if isinstance(obstacles, (Obstacle, str)) or hasattr(obstacles, "faces"):
        obstacles = (obstacles,)
    checked: list[Obstacle] = []
    for i, item in enumerate(obstacles):
        if isinstance(item, Obstacle):
            checked.append(item)
        elif hasattr(item, "vertices") and hasattr(item, "faces"):
            checked.append(Obstacle.from_mesh(f"obstacle{i}", item))
        else:
            raise InputError(
                f"obstacles[{i}] is a {type(item).__name__}; use robokin.collision.Obstacle "
                "(box, sphere, cylinder, from_mesh) or a trimesh.Trimesh in the base frame"
            )
    names = [o.name for o in checked]
    if len(set(names)) != len(names):
        raise InputError(f"obstacle names must be unique; got {names}")
    pieces = []
    for obstacle in checked:
        piece = _piece(
            obstacle.name,
            -1,
            obstacle.kind,
            obstacle.size,
            obstacle.T_base_obstacle,
            obstacle.mesh,
            f"obstacle {obstacle.name!r}",
            meshes,
        )
        if piece is not None:
            pieces.append(piece)
    return tuple(checked), pieces
