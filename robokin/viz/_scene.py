"""Geometry → meshcat objects: URDF primitives, triads, lines and labels (meshes: ``_mesh``).

Every function returns a lowered three.js object (the ``"object"`` of a meshcat ``set_object``
command) as a plain dict, so that the same description can be sent live and stored in a static
page. Lengths are in metres, colours are (red, green, blue, alpha) in [0, 1].
"""

from __future__ import annotations

import colorsys
import functools
import math
import uuid
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Literal

import meshcat.geometry as mg
import numpy as np
from numpy.typing import ArrayLike

__all__ = [
    "COLORMAPS",
    "DEFAULT_RGBA",
    "Colormap",
    "Shape",
    "box",
    "colormap",
    "cylinder",
    "distinct_colors",
    "group",
    "label",
    "library_object",
    "lowered",
    "points",
    "polyline",
    "sphere",
    "triad",
]

RGBA = tuple[float, float, float, float]

#: Colour of geometry whose URDF gives none.
DEFAULT_RGBA: RGBA = (0.72, 0.72, 0.72, 1.0)

#: Rotation taking three.js's cylinder axis (y) to the URDF's (z): Rx(+π/2).
Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])


def _hex(rgba: Sequence[float]) -> int:
    r, g, b = (min(255, max(0, round(255 * float(c)))) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def distinct_colors(k: int, *, saturation: float = 0.75, value: float = 0.95) -> list[RGBA]:
    """Return k clearly different opaque colours: hues spaced by the golden angle, starting at blue.

    Args:
        k: Number of colours.
        saturation: HSV saturation in [0, 1].
        value: HSV value in [0, 1].

    Returns:
        k (red, green, blue, 1.0) tuples, all different for any k.
    """
    golden = (math.sqrt(5.0) - 1.0) / 2.0
    colors = []
    for i in range(k):
        hue = (0.6 + i * golden) % 1.0
        colors.append((*colorsys.hsv_to_rgb(hue, saturation, value), 1.0))
    return colors


def _material(rgba: Sequence[float], *, vertex_colors: bool = False) -> mg.MeshPhongMaterial:
    # One material (one uuid) per colour: the shapes of a group drawn in one colour (a ghost,
    # a link) then share one material in the page (``group`` stores each uuid once).
    r, g, b, a = (float(c) for c in rgba)
    return _phong((r, g, b, a), vertex_colors)


@functools.lru_cache(maxsize=1024)
def _phong(rgba: RGBA, vertex_colors: bool) -> mg.MeshPhongMaterial:
    alpha = float(rgba[3])
    translucent = alpha < 1.0
    return mg.MeshPhongMaterial(
        color=0xFFFFFF if vertex_colors else _hex(rgba),
        opacity=alpha,
        transparent=translucent,
        vertexColors=vertex_colors,
        depthWrite=not translucent,  # ghosts do not hide what is behind them
        # Translucent shapes show their outside only: three.js draws double-sided translucent
        # shapes twice (back faces, then front), which doubles the cost of every ghost.
        side=0 if translucent else 2,
        shininess=30,
    )


@dataclass(frozen=True, eq=False)
class Shape:
    """One piece of geometry with its own colour, placed in the frame of the node it hangs from.

    Attributes:
        geometry: The meshcat geometry (box, cylinder, sphere, triangle mesh).
        T_node_shape: ``(4, 4)`` pose of the geometry in its node's frame.
        rgba: Its colour, or None to use the mesh's own vertex colours.
        vertex_colors: Whether ``geometry`` carries per-vertex colours.
    """

    geometry: mg.Geometry
    T_node_shape: Any
    rgba: RGBA | None
    vertex_colors: bool = False

    @property
    def shared(self) -> bool:
        """Whether the geometry is sent once and referred to by uuid (triangle meshes)."""
        return hasattr(self.geometry, "reference")

    def lower(self, override: RGBA | None = None) -> dict[str, Any]:
        """The lowered three.js object, in ``override`` colour when given (ghosts).

        A shared geometry is lowered as a reference to its uuid (see :func:`library_object`).
        """
        if override is not None:
            material = _material(override)
        elif self.vertex_colors and self.rgba is None:
            material = _material((1.0, 1.0, 1.0, 1.0), vertex_colors=True)
        else:
            material = _material(self.rgba or DEFAULT_RGBA)
        geometry = self.geometry.reference() if self.shared else self.geometry
        return lowered(mg.Mesh(geometry, material))


def library_object(shape: Shape) -> dict[str, Any]:
    """The object that carries a shared geometry's data to the page, once per scene.

    The page keeps the geometry under its uuid (it draws nothing at the library's path); every
    shape lowered by :meth:`Shape.lower` refers to it.
    """
    return lowered(mg.Mesh(shape.geometry, _material(DEFAULT_RGBA)))


def group(children: Sequence[tuple[str, dict[str, Any], Any]], name: str = "") -> dict[str, Any]:
    """One lowered three.js ``Group`` holding lowered objects as named, placed children.

    A whole link (or a whole ghost) then travels in one ``set_object`` command and makes one
    meshcat scene node, however many shapes it has: the page stays quick to build (every scene
    node costs meshcat a control panel entry). Geometries and materials used by several
    children are stored once (three.js refers to them by uuid).

    Args:
        children: ``(name, lowered object, (4, 4) pose in the group)`` of each child; a child
            may itself be a group.
        name: Name of the group object.
    """
    stores: dict[str, dict[str, Any]] = {k: {} for k in ("geometries", "materials", "textures", "images")}
    objects = []
    for child_name, data, pose in children:
        for key, store in stores.items():
            for item in data.get(key, ()):
                store.setdefault(item["uuid"], item)
        obj = dict(data["object"])
        own = np.asarray(obj.get("matrix", np.eye(4).ravel()), dtype=float).reshape(4, 4).T
        obj["matrix"] = [float(x) for x in (np.asarray(pose, dtype=float) @ own).T.ravel()]
        obj["name"] = child_name
        objects.append(obj)
    out: dict[str, Any] = {"metadata": {"version": 4.5, "type": "Object"}}
    out.update({key: list(store.values()) for key, store in stores.items() if store})
    out.setdefault("geometries", [])
    out.setdefault("materials", [])
    out["object"] = {
        "uuid": str(uuid.uuid4()),
        "type": "Group",
        "name": name,
        "matrix": [float(x) for x in np.eye(4).ravel()],
        "children": objects,
    }
    return out


def lowered(obj: mg.Object) -> dict[str, Any]:
    """A meshcat object as the dict of a ``set_object`` command."""
    data: dict[str, Any] = obj.lower()
    return data


def box(size: ArrayLike, T: Any, rgba: RGBA | None) -> Shape:
    """A box with edge lengths ``size`` (x, y, z) [m], centred at ``T``."""
    return Shape(mg.Box([float(s) for s in np.asarray(size, dtype=float)]), np.asarray(T, dtype=float), rgba)


def cylinder(radius: float, length: float, T: Any, rgba: RGBA | None) -> Shape:
    """A cylinder along the local z axis of ``T`` (URDF convention), centred at its origin."""
    pose = np.asarray(T, dtype=float) @ Y_TO_Z
    return Shape(mg.Cylinder(float(length), float(radius)), pose, rgba)


def sphere(radius: float, T: Any, rgba: RGBA | None) -> Shape:
    """A sphere of ``radius`` [m] centred at ``T``."""
    return Shape(mg.Sphere(float(radius)), np.asarray(T, dtype=float), rgba)


def triad(scale: float) -> dict[str, Any]:
    """Three axes of length ``scale`` [m]: x red, y green, z blue."""
    return lowered(mg.triad(float(scale)))


def polyline(points: Any, rgba: RGBA) -> dict[str, Any]:
    """A line through ``(N, 3)`` points [m]."""
    positions = np.ascontiguousarray(np.asarray(points, dtype=np.float32).T)
    material = mg.LineBasicMaterial(color=_hex(rgba), opacity=float(rgba[3]), linewidth=2)
    return lowered(mg.Line(mg.PointsGeometry(positions), material))


def label(text: str, rgba: RGBA, height: float) -> dict[str, Any]:
    """A text label that always faces the camera (a three.js sprite), ``height`` [m] tall.

    The page draws the text itself, in the given colour with a dark outline so that it reads on
    meshcat's light and dark backgrounds alike (see ``_html``: ``userData.robokinLabel``), and
    widens the sprite to the text. Drawn there, a label needs no image in the page and is in
    place from the first frame (an image would load asynchronously and cost a second frame).
    """
    ids = [str(uuid.uuid4()) for _ in range(2)]
    matrix = np.diag([height, height, 1.0, 1.0])
    return {
        "metadata": {"version": 4.5, "type": "Object"},
        "materials": [{"uuid": ids[0], "type": "SpriteMaterial", "transparent": True, "depthTest": False}],
        "object": {
            "uuid": ids[1],
            "type": "Sprite",
            "material": ids[0],
            "matrix": [float(x) for x in matrix.T.ravel()],
            "renderOrder": 10,
            "userData": {"robokinLabel": {"text": str(text), "color": f"#{_hex(rgba):06x}"}},
        },
    }


Colormap = Literal["viridis", "plasma", "coolwarm", "red_green", "gray"]

#: Built-in colour maps: anchor colours at evenly spaced values in [0, 1], interpolated linearly
#: (viridis and plasma from a few samples of matplotlib's maps; coolwarm after Moreland).
COLORMAPS: dict[str, tuple[tuple[float, float, float], ...]] = {
    "viridis": (
        (0.267, 0.005, 0.329),
        (0.283, 0.141, 0.458),
        (0.254, 0.265, 0.530),
        (0.207, 0.372, 0.553),
        (0.164, 0.471, 0.558),
        (0.128, 0.567, 0.551),
        (0.135, 0.659, 0.518),
        (0.267, 0.749, 0.441),
        (0.478, 0.821, 0.318),
        (0.741, 0.873, 0.150),
        (0.993, 0.906, 0.144),
    ),
    "plasma": (
        (0.050, 0.030, 0.528),
        (0.294, 0.012, 0.631),
        (0.492, 0.012, 0.658),
        (0.659, 0.134, 0.588),
        (0.798, 0.280, 0.470),
        (0.899, 0.424, 0.360),
        (0.973, 0.586, 0.252),
        (0.994, 0.772, 0.155),
        (0.940, 0.975, 0.131),
    ),
    "coolwarm": ((0.230, 0.299, 0.754), (0.865, 0.865, 0.865), (0.706, 0.016, 0.150)),
    "red_green": ((0.84, 0.15, 0.16), (0.95, 0.85, 0.25), (0.17, 0.63, 0.17)),
    "gray": ((0.1, 0.1, 0.1), (0.95, 0.95, 0.95)),
}


def colormap(values: Any, name: str) -> Any:
    """``(N,)`` values in [0, 1] → ``(N, 3)`` colours of the colour map ``name``.

    Values outside [0, 1] are clipped. ``name`` is a key of :data:`COLORMAPS`.
    """
    anchors = np.asarray(COLORMAPS[name], dtype=float)
    t = np.clip(np.asarray(values, dtype=float), 0.0, 1.0) * (len(anchors) - 1)
    low = np.minimum(np.floor(t).astype(np.int64), len(anchors) - 2)
    frac = (t - low)[:, None]
    return anchors[low] * (1.0 - frac) + anchors[low + 1] * frac


def points(centers: Any, colors: Any, size: float, opacity: float = 1.0) -> dict[str, Any]:
    """One three.js ``Points`` object: ``(N, 3)`` centres [m], ``(N, 3)`` colours, ``size`` [m] squares.

    One geometry for all points keeps 10⁵ of them light: two float32 arrays in the page, one
    draw call. Squares are ``size`` wide at the distance of their centre (size attenuation).
    """
    geometry = mg.PointsGeometry(
        np.ascontiguousarray(np.asarray(centers, dtype=np.float32).T),
        color=np.ascontiguousarray(np.asarray(colors, dtype=np.float32).T),
    )
    data = lowered(mg.Points(geometry, mg.PointsMaterial()))
    translucent = opacity < 1.0
    data["materials"] = [
        {
            "uuid": data["object"]["material"],
            "type": "PointsMaterial",
            "size": float(size),
            "sizeAttenuation": True,
            "vertexColors": True,
            "opacity": float(opacity),
            "transparent": translucent,
            "depthWrite": not translucent,
        }
    ]
    return data
