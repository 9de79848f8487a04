"""Checked inputs → shapes for the viewer's drawing primitives (ellipsoids, voxels, segments, obstacles).

Each builder validates what the user passed (raising robokin errors that say what is accepted)
and returns what the viewer sends: lowered objects and their placements in the base frame.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._geometry import Visual
from .._validate import as_float_array, choice, require_finite, transform_single
from ..errors import InputError, ShapeError
from ..typing import ArrayLike, FloatArray
from . import _scene
from ._mesh import TriangleSoup
from ._rig import _pieces
from ._scene import RGBA, Shape

__all__ = ["check_rgba", "ellipsoid_pose", "gradient", "obstacle_shapes", "point", "pose", "voxel_colors"]

#: Largest |AᵀA − I| accepted for the principal directions of an ellipsoid.
ORTHONORMAL_TOLERANCE = 1e-6


def check_rgba(rgba: Any, name: str = "rgba") -> RGBA:
    """``rgba`` as a (red, green, blue, alpha) tuple in [0, 1], alpha > 0.

    Raises:
        ShapeError, InputError: Not 4 numbers in [0, 1], or alpha 0.
    """
    values = as_float_array(rgba, name)
    if values.shape != (4,):
        raise ShapeError(name, values.shape, "(4,) red, green, blue, alpha in [0, 1]")
    require_finite(values, name)
    if values.min() < 0.0 or values.max() > 1.0 or values[3] <= 0.0:
        raise InputError(f"{name} must hold values in [0, 1] with alpha > 0; got {tuple(values.tolist())}")
    r, g, b, a = (float(v) for v in values)
    return (r, g, b, a)


def point(value: ArrayLike, name: str) -> FloatArray:
    """A finite ``(3,)`` point [m]."""
    p = as_float_array(value, name)
    if p.shape != (3,):
        raise ShapeError(name, p.shape, "(3,) point [m]")
    require_finite(p, name)
    return p.copy()


def ellipsoid_pose(center: ArrayLike, axes: ArrayLike, radii: ArrayLike) -> FloatArray:
    """``(4, 4)`` map of the unit sphere onto the ellipsoid: ``[axes · diag(radii), center]``.

    Zero radii (a flat ellipsoid, at a singularity) are drawn one thousandth of the largest
    radius thick, so the shape stays visible and its normals defined.

    Raises:
        ShapeError, NonFiniteError: Bad shapes or values.
        InputError: ``axes`` not orthonormal columns, or a negative radius.
    """
    c = point(center, "center")
    a = as_float_array(axes, "axes")
    if a.shape != (3, 3):
        raise ShapeError("axes", a.shape, "(3, 3) principal directions as columns")
    require_finite(a, "axes")
    error = float(np.abs(a.T @ a - np.eye(3)).max())
    if error > ORTHONORMAL_TOLERANCE:
        raise InputError(
            f"axes must have orthonormal columns (the principal directions); |AᵀA − I| = {error:.3g}"
        )
    r = as_float_array(radii, "radii")
    if r.shape != (3,):
        raise ShapeError("radii", r.shape, "(3,) semi-axis lengths [m]")
    require_finite(r, "radii")
    if r.min() < 0.0:
        raise InputError(f"radii must be non-negative; got {tuple(r.tolist())}")
    largest = float(r.max())
    floor = 1e-3 * largest if largest > 0 else 1e-9
    if np.linalg.det(a) < 0:  # a reflection: the same ellipsoid with one direction reversed
        a = a * np.array([1.0, 1.0, -1.0])
    pose = np.eye(4)
    pose[:3, :3] = a * np.maximum(r, floor)
    pose[:3, 3] = c
    return pose


def voxel_colors(
    centers: ArrayLike, size: float, values: ArrayLike, colormap: str
) -> tuple[FloatArray, FloatArray, str]:
    """Checked ``(N, 3)`` centres, their ``(N, 3)`` colours, and the colour map's name.

    Raises:
        ShapeError, NonFiniteError: Bad shapes or values.
        InputError: ``size`` not positive, or values outside [0, 1].
        OptionError: Unknown colour map.
    """
    name = choice(colormap, "colormap", tuple(_scene.COLORMAPS))
    c = as_float_array(centers, "centers")
    if c.ndim != 2 or c.shape[1] != 3:
        raise ShapeError("centers", c.shape, "(N, 3) voxel centres [m]")
    require_finite(c, "centers")
    v = as_float_array(values, "values")
    if v.shape != (c.shape[0],):
        raise ShapeError("values", v.shape, f"({c.shape[0]},) values in [0, 1], one per voxel")
    require_finite(v, "values")
    if len(v) and (v.min() < 0.0 or v.max() > 1.0):
        raise InputError(f"values must lie in [0, 1]; got values from {v.min():.6g} to {v.max():.6g}")
    if not (np.isfinite(size) and size > 0):
        raise InputError(f"size must be a positive length [m]; got {size}")
    return c, _scene.colormap(v, name), name


def gradient(colormap: str, stops: int = 7) -> list[str]:
    """CSS colours of ``colormap`` at ``stops`` evenly spaced values, for the legend."""
    colors = _scene.colormap(np.linspace(0.0, 1.0, stops), colormap)
    return [f"rgb({round(255 * r)}, {round(255 * g)}, {round(255 * b)})" for r, g, b in colors]


def obstacle_shapes(shape: Any, rgba: RGBA | None) -> list[Shape]:
    """The shapes that draw a :class:`robokin.Visual` or a ``trimesh.Trimesh``, in its own frame.

    Raises:
        InputError: ``shape`` is neither, or a mesh visual whose file is missing or unreadable.
    """
    if isinstance(shape, Visual):
        from ._mesh import MeshProblem

        try:
            pieces = _pieces(shape, "visual", None)
        except MeshProblem as exc:
            raise InputError(f"cannot draw the mesh visual: {exc}") from exc
        if rgba is not None:
            pieces = [Shape(p.geometry, p.T_node_shape, rgba) for p in pieces]
        return pieces
    vertices = getattr(shape, "vertices", None)
    faces = getattr(shape, "faces", None)
    if vertices is None or faces is None or not hasattr(shape, "is_watertight"):
        raise InputError(
            f"show_geometry needs a robokin.Visual or a trimesh.Trimesh; got {type(shape).__name__}"
        )
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(faces, dtype=np.int64)
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3 or len(f) == 0:
        raise InputError(f"the trimesh has no triangles (vertices {v.shape}, faces {f.shape})")
    require_finite(v, "vertices")
    return [Shape(TriangleSoup(v, f), np.eye(4), rgba or _scene.DEFAULT_RGBA)]


def pose(value: ArrayLike | None, name: str) -> FloatArray:
    """A checked ``(4, 4)`` transform (identity when None)."""
    return np.eye(4) if value is None else transform_single(value, name).copy()
