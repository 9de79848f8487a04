"""Reachability maps in the browser viewer (``robokin.viz``), as voxels coloured by their index."""

from __future__ import annotations

from typing import Any, Literal

import numpy as np

from ..errors import InputError, OptionError
from ._map import ReachabilityMap

__all__ = ["show_map"]


def show_map(
    viewer: Any,
    rmap: ReachabilityMap,
    *,
    name: str = "reachability",
    quantity: Literal["index", "manipulability"] = "index",
    minimum: float = 0.0,
    colormap: str = "viridis",
    opacity: float = 1.0,
) -> int:
    """Draw a map's voxels in a viewer, coloured by reachability index (or manipulability).

    Only voxels whose index exceeds ``minimum`` are drawn (by default every voxel reaching at
    least one orientation). Manipulability is scaled by the map's largest value to [0, 1].

    Args:
        viewer: A ``robokin.viz.Viewer`` (anything with its ``show_voxels`` method).
        rmap: The map (its voxel centres are in the chain's base frame).
        name: Name of the voxel set in the viewer (the same name replaces it).
        quantity: ``"index"`` or ``"manipulability"``.
        minimum: Draw only voxels with index > ``minimum``, in [0, 1).
        colormap: A colour map name of ``Viewer.show_voxels``.
        opacity: Opacity in (0, 1].

    Returns:
        The number of voxels drawn.

    Raises:
        OptionError: Unknown ``quantity``.
        InputError: ``minimum`` outside [0, 1), or the viewer has no ``show_voxels``.
    """
    if quantity not in ("index", "manipulability"):
        raise OptionError("quantity", quantity, ("index", "manipulability"))
    if not 0.0 <= float(minimum) < 1.0:
        raise InputError(f"minimum must lie in [0, 1); got {minimum!r}")
    if not callable(getattr(viewer, "show_voxels", None)):
        raise InputError(
            f"viewer must have a show_voxels method (robokin.viz.Viewer); got {type(viewer).__name__}"
        )
    index = rmap.index.reshape(-1)
    keep = index > float(minimum)
    if quantity == "index":
        values = index[keep]
        title = f"{name}: reachability index"
    else:
        best = rmap.manipulability.reshape(-1)[keep]
        top = float(best.max()) if best.size else 0.0
        values = best / top if top > 0.0 else np.zeros_like(best)
        title = f"{name}: manipulability / {top:.3g}"
    viewer.show_voxels(
        name,
        rmap.centers[keep],
        rmap.resolution,
        np.clip(values, 0.0, 1.0),
        colormap=colormap,
        title=title,
        opacity=opacity,
    )
    return int(keep.sum())
