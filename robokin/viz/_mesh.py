"""Mesh files → meshcat triangle geometry, read with trimesh (STL, DAE, OBJ, … in any case).

Each part of a file becomes a :class:`TriangleSoup`: triangles whose corners carry normals
smoothed only within :data:`CREASE_ANGLE` (curved surfaces look round, CAD edges stay sharp) and,
when the file has them, colours. Corners that agree in position, normal and colour are stored
once and the triangles index them, which keeps a scene about three times smaller than one copy
of every corner. A soup is sent to the page once (see :func:`library_object`) and every shape
that draws it refers to it by its uuid (:meth:`TriangleSoup.reference`).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import meshcat.geometry as mg
import numpy as np
from numpy.typing import ArrayLike

from ._errors import ViewerError
from ._scene import RGBA, Shape

__all__ = ["CREASE_ANGLE", "MESH_TYPES", "MeshProblem", "TriangleSoup", "load_mesh", "simplified"]

#: Mesh file types trimesh reads for the viewer (compared case-insensitively).
MESH_TYPES = ("stl", "dae", "obj", "ply", "glb", "gltf", "off")

#: Edges whose faces meet at more than this angle [rad] are drawn sharp.
CREASE_ANGLE = math.radians(35.0)


class MeshProblem(ViewerError):
    """A mesh file cannot be drawn: it is missing, of an unsupported type, or unreadable."""


def load_mesh(path: str, scale: ArrayLike, T: Any, rgba: RGBA | None) -> list[Shape]:
    """Read a mesh file with trimesh and turn each of its parts into a triangle mesh.

    The file type is taken from the extension in any case (``.STL``, ``.Dae``, …). A URDF colour
    (``rgba``) wins over the file's own colours; without one, each part keeps its material
    colour or its vertex or face colours (textures are not drawn). A COLLADA file's
    ``<unit meter>`` is applied, as ROS tools do. Normals are smoothed across edges sharper than
    :data:`CREASE_ANGLE` only, so curved surfaces look round and CAD edges stay crisp.

    Args:
        path: Path of the mesh file.
        scale: ``(3,)`` scale factors of the URDF ``<mesh scale>``; a negative product mirrors the
            mesh, and its triangles are reoriented so that they keep facing outwards.
        T: ``(4, 4)`` pose of the mesh in its node's frame.
        rgba: The URDF colour, or None.

    Returns:
        One shape per part of the file (a DAE or OBJ scene may hold several).

    Raises:
        MeshProblem: The file is missing, of an unsupported type, or cannot be read (a
            :class:`~robokin.viz.ViewerError`).
    """
    import trimesh

    file = Path(path)
    kind = file.suffix.lower().lstrip(".")
    if kind not in MESH_TYPES:
        raise MeshProblem(f"mesh {path!r} has an unsupported file type {kind!r}; supported: {MESH_TYPES}")
    if not file.is_file():
        raise MeshProblem(f"mesh file {path!r} does not exist")
    try:
        scene: Any = trimesh.load(str(file), file_type=kind, force="scene")
        parts = [g for g in scene.dump(concatenate=False) if isinstance(g, trimesh.Trimesh)]
        unit = _collada_unit(file) if kind == "dae" else 1.0
    except Exception as exc:  # trimesh's readers raise many unrelated types for bad files
        raise MeshProblem(f"cannot read mesh file {path!r}: {type(exc).__name__}: {exc}") from exc
    if not any(len(p.faces) for p in parts):
        raise MeshProblem(f"cannot read mesh file {path!r}: it holds no triangles")
    factors = np.asarray(scale, dtype=float) * unit
    pose = np.asarray(T, dtype=float)
    shapes = []
    for part in parts:
        faces = np.asarray(part.faces, dtype=np.int64)
        if len(faces) == 0:
            continue
        vertices = np.asarray(part.vertices, dtype=float) * factors
        if np.prod(factors) < 0:
            faces = faces[:, ::-1]
        color, corners = (rgba, None) if rgba is not None else _part_colors(part, faces)
        geometry = TriangleSoup(vertices, faces, corners)
        shapes.append(Shape(geometry, pose, color, vertex_colors=corners is not None))
    return shapes


class TriangleSoup(mg.Geometry):  # type: ignore[misc]
    """Indexed triangles whose corners carry their own normals (and colours).

    Args:
        vertices: ``(V, 3)`` vertex positions [m].
        faces: ``(F, 3)`` vertex indices of each triangle, counter-clockwise seen from outside.
        corner_colors: ``(F, 3, 3)`` colour of each corner in [0, 1], or None.

    Attributes:
        points: ``(P, 3)`` float32 positions of the distinct corners [m].
        normals: ``(P, 3)`` float32 unit normals of the distinct corners.
        colors: ``(P, 3)`` float32 colours of the distinct corners, or None.
        index: ``(F, 3)`` uint32 corner numbers of each triangle.
    """

    def __init__(self, vertices: Any, faces: Any, corner_colors: Any = None) -> None:
        super().__init__()
        v, f = _merged(np.asarray(vertices, dtype=float), np.asarray(faces, dtype=np.int64))
        corners = [v[f].reshape(-1, 3).astype(np.float32), _corner_normals(v, f).astype(np.float32)]
        if corner_colors is not None:
            corners.append(np.asarray(corner_colors, np.float32).reshape(-1, 3))
        table = np.ascontiguousarray(np.concatenate(corners, axis=1))
        rows = table.view(np.dtype((np.void, table.dtype.itemsize * table.shape[1]))).ravel()
        _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
        distinct = table[first]
        self.points = np.ascontiguousarray(distinct[:, :3])
        self.normals = np.ascontiguousarray(distinct[:, 3:6])
        self.colors = None if corner_colors is None else np.ascontiguousarray(distinct[:, 6:9])
        self.index = inverse.reshape(-1, 3).astype(np.uint32)

    @property
    def positions(self) -> Any:
        """``(3F, 3)`` corner positions, three per triangle in order."""
        return self.points[self.index.ravel()]

    @property
    def vertices(self) -> Any:
        """``(P, 3)`` distinct corner positions."""
        return self.points

    @property
    def triangles(self) -> int:
        """Number of triangles."""
        return int(self.index.shape[0])

    def lower(self, object_data: Any) -> dict[str, Any]:
        """The three.js ``BufferGeometry`` JSON, arrays packed as msgpack extension types."""
        attributes = {
            "position": mg.pack_numpy_array(np.ascontiguousarray(self.points.T)),
            "normal": mg.pack_numpy_array(np.ascontiguousarray(self.normals.T)),
        }
        if self.colors is not None:
            attributes["color"] = mg.pack_numpy_array(np.ascontiguousarray(self.colors.T))
        index = mg.pack_numpy_array(np.ascontiguousarray(self.index.ravel()[None]))
        return {
            "uuid": self.uuid,
            "type": "BufferGeometry",
            "data": {"attributes": attributes, "index": index},
        }

    def reference(self) -> GeometryReference:
        """A stand-in for this soup in ``set_object`` commands: its uuid and no data.

        The page's script replaces it by the geometry sent once under that uuid.
        """
        return GeometryReference(self.uuid)


class GeometryReference(mg.Geometry):  # type: ignore[misc]
    """The uuid of a geometry sent once to the page, as an (empty) three.js ``BufferGeometry``."""

    def __init__(self, uuid: str) -> None:
        super().__init__()
        self.uuid = uuid

    def lower(self, object_data: Any) -> dict[str, Any]:
        """An empty ``BufferGeometry`` carrying only the uuid; the page swaps in the real one."""
        empty = {"itemSize": 3, "type": "Float32Array", "array": [], "normalized": False}
        return {
            "uuid": self.uuid,
            "type": "BufferGeometry",
            "userData": {"robokinShared": True},
            "data": {"attributes": {"position": empty}},
        }


def simplified(shape: Shape, max_triangles: int) -> tuple[Shape, int]:
    """A shape whose mesh is reduced to at most ``max_triangles`` triangles, for display only.

    Vertex clustering (Rossignac and Borrel, 1993): the vertices falling in one cell of a cubic
    grid become their mean, and triangles left with fewer than three distinct corners vanish;
    the smallest cell (found by bisection) that meets the budget is used. Coarse, but quick and
    enough for a preview; the shape keeps its place and colour (the mean of per-corner colours).

    Returns:
        ``(shape, triangles before)``; the shape itself when it is not a mesh or is small enough.
    """
    soup = shape.geometry
    if not isinstance(soup, TriangleSoup):
        return shape, 0
    if soup.triangles <= max_triangles:
        return shape, soup.triangles
    points = soup.points.astype(float)
    faces = soup.index.astype(np.int64)
    span = float(np.ptp(points, axis=0).max()) or 1.0
    low, high = span * 2e-6, span
    best = _clustered(points, faces, high)
    for _ in range(14):
        cell = math.sqrt(low * high)
        candidate = _clustered(points, faces, cell)
        if len(candidate[1]) <= max_triangles:
            high, best = cell, candidate
        else:
            low = cell
    rgba = shape.rgba
    if rgba is None and soup.colors is not None:
        r, g, b = (float(c) for c in soup.colors.mean(axis=0))
        rgba = (r, g, b, 1.0)
    vertices, kept = best
    if len(kept) == 0:  # the budget is below what any cell leaves: keep the bounding box
        import trimesh

        box = trimesh.creation.box(bounds=np.stack([points.min(axis=0), points.max(axis=0)]))
        vertices, kept = np.asarray(box.vertices), np.asarray(box.faces)
    return Shape(TriangleSoup(vertices, kept), shape.T_node_shape, rgba), soup.triangles


def _clustered(points: Any, faces: Any, cell: float) -> tuple[Any, Any]:
    """Vertices merged per grid cell of edge ``cell`` (their mean) and the triangles that survive."""
    keys = np.floor((points - points.min(axis=0)) / cell).astype(np.int64)
    keys = (keys[:, 0] << 42) | (keys[:, 1] << 21) | keys[:, 2]  # ≤ 2²¹ cells a side
    _, cluster = np.unique(keys, return_inverse=True)
    cluster = cluster.ravel()
    count = np.bincount(cluster)
    merged = np.stack([np.bincount(cluster, weights=points[:, i]) for i in range(3)], axis=1) / count[:, None]
    f = cluster[faces]
    alive = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])
    f = f[alive]
    ordered = np.sort(f, axis=1)
    _, first = np.unique((ordered[:, 0] << 42) | (ordered[:, 1] << 21) | ordered[:, 2], return_index=True)
    return merged, f[np.sort(first)]


def _merged(vertices: Any, faces: Any) -> tuple[Any, Any]:
    """Vertices at the same position (to float32 precision) made one, faces renumbered.

    Many exported meshes repeat a vertex for every triangle that uses it; merged, the triangles
    around a vertex find each other, so that smooth surfaces get smooth normals.
    """
    if len(vertices) == 0:
        return vertices, faces
    keys = np.ascontiguousarray(vertices.astype(np.float32))
    rows = keys.view(np.dtype((np.void, keys.dtype.itemsize * 3))).ravel()
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    return vertices[first], inverse.ravel()[faces]


def _corner_normals(vertices: Any, faces: Any) -> Any:
    """``(3F, 3)`` unit normals of the triangle corners, smoothed within :data:`CREASE_ANGLE`.

    At each corner: the area-weighted mean of the normals of the faces around that vertex that
    lie within the crease angle of the corner's own face.
    """
    e1 = vertices[faces[:, 1]] - vertices[faces[:, 0]]
    e2 = vertices[faces[:, 2]] - vertices[faces[:, 0]]
    weighted = np.cross(e1, e2)  # |n| = twice the area
    area = np.linalg.norm(weighted, axis=1)
    unit = weighted / np.maximum(area, 1e-300)[:, None]
    corner_vertex = faces.ravel()
    corner_face = np.repeat(np.arange(len(faces)), 3)
    order = np.argsort(corner_vertex, kind="stable")
    sorted_vertex = corner_vertex[order]
    starts = np.flatnonzero(np.r_[True, sorted_vertex[1:] != sorted_vertex[:-1]])
    counts = np.diff(np.r_[starts, len(order)])
    group_start = np.repeat(starts, counts)  # for each sorted corner, its group's start
    group_size = np.repeat(counts, counts)
    # Every pair (a, b) of corners at the same vertex: a repeated, b running over a's group.
    a = np.repeat(np.arange(len(order)), group_size)
    offsets = np.arange(len(a)) - np.repeat(np.cumsum(group_size) - group_size, group_size)
    b = group_start[a] + offsets
    fa, fb = corner_face[order[a]], corner_face[order[b]]
    keep = np.einsum("ij,ij->i", unit[fa], unit[fb]) >= math.cos(CREASE_ANGLE)
    normals = np.zeros((len(order), 3))
    np.add.at(normals, order[a[keep]], weighted[fb[keep]])
    length = np.linalg.norm(normals, axis=1)
    normals = np.where(length[:, None] > 0, normals / np.maximum(length, 1e-300)[:, None], unit[corner_face])
    return normals


def _part_colors(part: Any, faces: Any) -> tuple[RGBA | None, Any]:
    """A part's own colours: ``(uniform rgba, None)``, ``(None, (F, 3, 3) corner colours)`` or none."""
    visual = part.visual
    if visual is None or not visual.defined:
        return None, None
    if visual.kind == "texture":
        main = getattr(getattr(visual, "material", None), "main_color", None)
        return (None, None) if main is None else (_rgba(np.asarray(main, dtype=float) / 255.0), None)
    if visual.kind == "face":
        corners = np.repeat(np.asarray(visual.face_colors, dtype=float)[:, None, :], 3, axis=1)
    else:
        corners = np.asarray(visual.vertex_colors, dtype=float)[faces]
    corners = corners / 255.0
    flat = corners.reshape(-1, corners.shape[-1])
    if float(np.ptp(flat, axis=0).max()) < 1.0 / 255.0:
        return _rgba(flat[0]), None
    return None, corners[..., :3]


def _rgba(values: Any) -> RGBA:
    v = [float(x) for x in values]
    return (v[0], v[1], v[2], v[3] if len(v) > 3 else 1.0)


def _collada_unit(file: Path) -> float:
    """The length of a COLLADA file's unit in metres (``<asset><unit meter="…">``; 1 if absent)."""
    import xml.etree.ElementTree as ET

    for _, element in ET.iterparse(file):
        if element.tag.rsplit("}", 1)[-1] == "unit" and "meter" in element.attrib:
            return float(element.attrib["meter"])
        if element.tag.rsplit("}", 1)[-1] == "asset":
            break
    return 1.0
