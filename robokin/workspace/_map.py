"""The :class:`ReachabilityMap` result: queries, a versioned file format, slice plots."""

from __future__ import annotations

import io
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from .._validate import as_float_array, require_finite, transform_batch
from ..errors import InputError, OptionError, ShapeError
from ..typing import ArrayLike, FloatArray
from ._errors import MapFormatError, MissingDependencyError
from ._grid import VoxelGrid

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "ReachabilityMap"]

#: Value of the ``format`` metadata entry of a saved map.
FORMAT_NAME = "robokin.reachability_map"
#: Version of the file layout written by :meth:`ReachabilityMap.save`.
FORMAT_VERSION = 1

Quantity = Literal["index", "manipulability"]
Axis = Literal["x", "y", "z"]
_AXES: tuple[Axis, ...] = ("x", "y", "z")
_QUANTITIES: tuple[Quantity, ...] = ("index", "manipulability")


def _readonly(array: Any) -> Any:
    out = np.array(array)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class ReachabilityMap:
    """Where a chain's tip reaches which orientations, voxel by voxel (in the base frame).

    Voxel v (flat number, C order over the grid's ``(i, j, k)``) was tried with every one of
    the M orientations ``rotations[m]`` at its centre. ``reached[v, m]`` says whether the pose
    was solved (within the joint limits and, if a collision test was given, free of
    collisions); the **reachability index** of a voxel is the fraction of orientations reached.

    Attributes:
        grid: The voxel grid (centres, resolution, shape).
        rotations: ``(M, 3, 3)`` orientations ``R_base_tip`` tried in every voxel.
        reached: ``(V, M)`` bool (read-only).
        orientation_manipulability: ``(V, M)`` float32, the largest Yoshikawa manipulability
            among the solutions of each pose, 0 where not reached (read-only).
        solutions: ``(V, M, n)`` the most manipulable solution of each pose (NaN where not
            reached), or None unless the map was computed with ``keep_solutions=True``.
        info: JSON-compatible facts about the computation (chain, solver, seed, timing…).
    """

    grid: VoxelGrid
    rotations: FloatArray
    reached: NDArray[np.bool_]
    orientation_manipulability: NDArray[np.float32]
    solutions: FloatArray | None = None
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        v, m = self.grid.count, self.rotations.shape[0]
        if self.rotations.shape != (m, 3, 3):
            raise ShapeError("rotations", self.rotations.shape, "(M, 3, 3)")
        for name in ("reached", "orientation_manipulability"):
            if np.shape(getattr(self, name)) != (v, m):
                raise ShapeError(name, np.shape(getattr(self, name)), f"({v}, {m}): voxels × orientations")
        if self.solutions is not None and np.shape(self.solutions)[:2] != (v, m):
            raise ShapeError("solutions", np.shape(self.solutions), f"({v}, {m}, n)")
        object.__setattr__(self, "rotations", _readonly(np.asarray(self.rotations, dtype=np.float64)))
        object.__setattr__(self, "reached", _readonly(np.asarray(self.reached, dtype=bool)))
        object.__setattr__(
            self,
            "orientation_manipulability",
            _readonly(np.asarray(self.orientation_manipulability, dtype=np.float32)),
        )
        if self.solutions is not None:
            object.__setattr__(self, "solutions", _readonly(np.asarray(self.solutions, dtype=np.float64)))
        object.__setattr__(self, "info", dict(self.info))

    @classmethod
    def _owned(
        cls,
        grid: VoxelGrid,
        rotations: FloatArray,
        reached: NDArray[np.bool_],
        manipulability: NDArray[np.float32],
        solutions: FloatArray | None,
        info: Mapping[str, Any],
    ) -> ReachabilityMap:
        """Wrap arrays built for this map (right shapes and dtypes, referenced nowhere else).

        They are made read-only in place instead of copied, so that assembling a map never
        holds its result arrays twice.
        """
        for array in (rotations, reached, manipulability, solutions):
            if array is not None:
                array.setflags(write=False)
        self = object.__new__(cls)
        for name, value in (
            ("grid", grid),
            ("rotations", rotations),
            ("reached", reached),
            ("orientation_manipulability", manipulability),
            ("solutions", solutions),
            ("info", dict(info)),
        ):
            object.__setattr__(self, name, value)
        return self

    # ------------------------------------------------------------------ grid values

    @property
    def shape(self) -> tuple[int, int, int]:
        """Voxels along x, y, z."""
        return self.grid.shape

    @property
    def resolution(self) -> float:
        """Voxel edge [m]."""
        return self.grid.resolution

    @property
    def centers(self) -> FloatArray:
        """``(V, 3)`` voxel centres [m] in the base frame, in flat voxel order."""
        return self.grid.centers()

    @property
    def index(self) -> FloatArray:
        """``(nx, ny, nz)`` reachability index: fraction of the orientations reached, in [0, 1]."""
        return np.asarray(self.reached.mean(axis=1).reshape(self.shape))

    @property
    def manipulability(self) -> FloatArray:
        """``(nx, ny, nz)`` best manipulability over the orientations (0 where nothing is reached)."""
        return np.asarray(self.orientation_manipulability.max(axis=1).astype(np.float64).reshape(self.shape))

    def _points(self, points: ArrayLike) -> tuple[FloatArray, tuple[int, ...]]:
        p = as_float_array(points, "points")
        if p.ndim == 0 or p.shape[-1] != 3:
            raise ShapeError("points", p.shape, "(3,) or (..., 3) positions in metres")
        require_finite(p, "points")
        return p.reshape(-1, 3), p.shape[:-1]

    def index_at(self, points: ArrayLike) -> FloatArray:
        """Reachability index of the voxels containing ``points`` (base frame).

        Args:
            points: ``(3,)`` or ``(..., 3)`` positions [m].

        Returns:
            ``()`` or ``(...)`` indices in [0, 1]; NaN for points outside the grid (not mapped).
        """
        p, batch = self._points(points)
        flat, inside = self.grid.locate(p)
        values = np.where(inside, self.reached.mean(axis=1)[flat], np.nan)
        return np.asarray(values.reshape(batch))

    def manipulability_at(self, points: ArrayLike) -> FloatArray:
        """Best manipulability in the voxels containing ``points`` (NaN outside the grid).

        Args:
            points: ``(3,)`` or ``(..., 3)`` positions [m].

        Returns:
            ``()`` or ``(...)`` values.
        """
        p, batch = self._points(points)
        flat, inside = self.grid.locate(p)
        best = self.orientation_manipulability.max(axis=1).astype(np.float64)
        return np.asarray(np.where(inside, best[flat], np.nan).reshape(batch))

    def lookup(self, T_base_tip: ArrayLike) -> tuple[NDArray[np.bool_], FloatArray, NDArray[np.bool_]]:
        """Whether the map reached poses: the voxel of each position, the nearest mapped orientation.

        The answer is the map's record for that voxel and orientation, an approximation of the
        pose within half a voxel and the orientation set's spacing.

        Args:
            T_base_tip: ``(4, 4)`` or ``(..., 4, 4)`` poses in the base frame.

        Returns:
            ``(reached, manipulability, inside)``, each of the poses' batch shape; outside the
            grid ``reached`` is False and the manipulability 0.
        """
        T = transform_batch(T_base_tip, "T_base_tip")
        batch = T.shape[:-2]
        flat_T = T.reshape(-1, 4, 4)
        voxel, inside = self.grid.locate(flat_T[:, :3, 3])
        nearest = _nearest_rotation(self.rotations, flat_T[:, :3, :3])
        reached = inside & self.reached[voxel, nearest]
        manip = np.where(reached, self.orientation_manipulability[voxel, nearest], 0.0).astype(np.float64)
        return reached.reshape(batch), manip.reshape(batch), inside.reshape(batch)

    # ------------------------------------------------------------------ files

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the map to a compressed ``.npz`` file (format version :data:`FORMAT_VERSION`).

        Layout (version 1): arrays ``metadata`` (a JSON string: ``format``, ``version``,
        ``lower``, ``resolution``, ``shape``, ``orientations``, ``dof`` and the :attr:`info`
        entries), ``rotations`` ``(M, 3, 3)`` float64, ``reached`` ``(V, ⌈M/8⌉)`` uint8 (bits
        of :attr:`reached` packed along the orientations with ``numpy.packbits``),
        ``manipulability`` ``(V, M)`` float32, and ``solutions`` ``(V, M, n)`` float64 only
        when kept. The file is written exactly at ``path`` (no suffix is added) and readable
        with ``numpy.load(path)`` without pickles.

        Returns:
            The path written.
        """
        meta = {
            "format": FORMAT_NAME,
            "version": FORMAT_VERSION,
            "lower": list(self.grid.lower),
            "resolution": self.grid.resolution,
            "shape": list(self.grid.shape),
            "orientations": int(self.rotations.shape[0]),
            "solutions": self.solutions is not None,
            "info": dict(self.info),
        }
        arrays: dict[str, Any] = {
            "metadata": np.array(json.dumps(meta)),
            "rotations": self.rotations,
            "reached": np.packbits(self.reached, axis=1),
            "manipulability": self.orientation_manipulability,
        }
        if self.solutions is not None:
            arrays["solutions"] = self.solutions
        target = Path(path)
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays)
        target.write_bytes(buffer.getvalue())
        return target

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> ReachabilityMap:
        """Read a map written by :meth:`save`.

        Raises:
            MapFormatError: The file is not a robokin reachability map, or of a newer version.
            OSError: The file cannot be read.
        """
        try:
            with np.load(Path(path), allow_pickle=False) as data:
                arrays = {name: data[name] for name in data.files}
        except (ValueError, EOFError) as exc:
            raise MapFormatError(f"{os.fspath(path)!r} is not a reachability map (.npz): {exc}") from None
        try:
            meta = json.loads(str(arrays["metadata"]))
        except (KeyError, json.JSONDecodeError):
            raise MapFormatError(f"{os.fspath(path)!r} has no robokin map metadata") from None
        if not isinstance(meta, dict) or meta.get("format") != FORMAT_NAME:
            raise MapFormatError(f"{os.fspath(path)!r} is not a robokin reachability map")
        version = meta.get("version")
        if version != FORMAT_VERSION:
            raise MapFormatError(
                f"{os.fspath(path)!r} is a map of format version {version!r}; this robokin reads "
                f"version {FORMAT_VERSION}"
            )
        try:
            lower, shape = meta["lower"], meta["shape"]
            grid = VoxelGrid(
                (float(lower[0]), float(lower[1]), float(lower[2])),
                float(meta["resolution"]),
                (int(shape[0]), int(shape[1]), int(shape[2])),
            )
            m = int(meta["orientations"])
            reached = np.unpackbits(arrays["reached"], axis=1, count=m).astype(bool)
            return cls(
                grid=grid,
                rotations=arrays["rotations"],
                reached=reached,
                orientation_manipulability=arrays["manipulability"],
                solutions=arrays.get("solutions"),
                info=meta.get("info", {}),
            )
        except (KeyError, TypeError, ValueError, IndexError, ShapeError) as exc:
            raise MapFormatError(f"{os.fspath(path)!r} holds an inconsistent map: {exc}") from None

    # ------------------------------------------------------------------ plots

    def plot_slice(
        self,
        path: str | os.PathLike[str] | None = None,
        *,
        axis: Axis = "z",
        value: float | None = None,
        quantity: Quantity = "index",
    ) -> Figure:
        """Plot one layer of voxels normal to ``axis`` (needs matplotlib).

        Args:
            path: Where to write the figure as PNG (or None: only return it).
            axis: ``"x"``, ``"y"`` or ``"z"``: the layer's normal.
            value: Coordinate of the layer along ``axis`` [m] (default: the middle layer).
            quantity: ``"index"`` (reachability index) or ``"manipulability"``.

        Returns:
            The matplotlib figure.

        Raises:
            MissingDependencyError: matplotlib is not installed.
            OptionError: Bad ``axis`` or ``quantity``.
        """
        a = _AXES.index(_choice(axis, "axis", _AXES))
        what = _choice(quantity, "quantity", _QUANTITIES)
        try:
            from matplotlib.figure import Figure
        except ImportError as exc:
            raise MissingDependencyError("matplotlib", None, "ReachabilityMap.plot_slice") from exc
        grid = self.grid
        if value is None:
            layer = grid.shape[a] // 2
        else:
            layer = round((float(value) - grid.lower[a]) / grid.resolution)
            if not 0 <= layer < grid.shape[a]:
                raise InputError(f"{axis} = {value} lies outside the map's grid")
        data = (self.index if what == "index" else self.manipulability).take(layer, axis=a)
        rest = [i for i in range(3) if i != a]
        lo = [grid.lower[i] - 0.5 * grid.resolution for i in rest]
        hi = [grid.lower[i] + (grid.shape[i] - 0.5) * grid.resolution for i in rest]
        fig = Figure(figsize=(6.0, 5.0))
        ax = fig.subplots()
        vmax = 1.0 if what == "index" else max(float(data.max()), 1e-12)
        image = ax.imshow(
            data.T, origin="lower", extent=(lo[0], hi[0], lo[1], hi[1]), cmap="viridis", vmin=0.0, vmax=vmax
        )
        ax.set_xlabel(f"{_AXES[rest[0]]} [m]")
        ax.set_ylabel(f"{_AXES[rest[1]]} [m]")
        coordinate = grid.lower[a] + layer * grid.resolution
        ax.set_title(f"{what} at {axis} = {coordinate:.3f} m")
        fig.colorbar(image, ax=ax, label="reachability index" if what == "index" else "manipulability")
        if path is not None:
            fig.savefig(Path(path), format="png", dpi=100)
        return fig


def _choice(value: Any, name: str, options: tuple[Any, ...]) -> Any:
    if isinstance(value, str) and value in options:
        return value
    raise OptionError(name, value, options)


def _nearest_rotation(rotations: FloatArray, R: FloatArray, block: int = 8192) -> NDArray[np.int64]:
    """Index of the rotation of ``rotations`` (M, 3, 3) nearest each of ``R`` (N, 3, 3).

    The angle between two rotations grows as trace(AᵀB) falls, so the nearest maximises it.
    """
    flat = rotations.reshape(-1, 9)
    out = np.empty(R.shape[0], dtype=np.int64)
    for s in range(0, R.shape[0], block):
        out[s : s + block] = np.argmax(R[s : s + block].reshape(-1, 9) @ flat.T, axis=1)
    return out
