"""Showing a collision check in the browser viewer (``robokin.viz``).

Uses the viewer's ``reset_link_colors``/``set_link_colors``, ``show_geometry`` and
``show_segment``; the viewer is passed in, so this module imports nothing of ``robokin.viz``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .._geometry import Visual
from ..errors import InputError
from ..typing import ArrayLike
from ._checker import CollisionChecker
from ._shapes import Obstacle

__all__ = ["show"]

RGBA = tuple[float, float, float, float]
#: Colour of colliding links.
COLLIDING: RGBA = (0.9, 0.1, 0.1, 1.0)
#: Colour of obstacles.
OBSTACLE: RGBA = (0.55, 0.55, 0.6, 0.6)
#: Colour of the closest-point segment.
SEGMENT: RGBA = (1.0, 0.8, 0.0, 1.0)
_NEEDED = ("display", "reset_link_colors", "set_link_colors", "show_geometry", "show_segment")


def _drawable(obstacle: Obstacle) -> Any:
    """The obstacle as the viewer draws it: a scaled copy of its trimesh, or a ``robokin.Visual``."""
    if obstacle.kind == "mesh" and hasattr(obstacle.mesh, "faces"):
        mesh = obstacle.mesh.copy()
        mesh.apply_transform(np.diag([*obstacle.size.tolist(), 1.0]))
        return mesh
    path = None if obstacle.mesh is None else str(obstacle.mesh)
    return Visual(obstacle.name, obstacle.kind, obstacle.size, np.eye(4), mesh=path)


def show(
    viewer: Any,
    checker: CollisionChecker,
    q: ArrayLike,
    *,
    closest: bool = True,
    colliding_color: RGBA = COLLIDING,
    obstacle_color: RGBA = OBSTACLE,
    segment_color: RGBA = SEGMENT,
) -> tuple[tuple[str, str], ...]:
    """Draw configuration ``q`` with its colliding links in red, the obstacles and the closest pair.

    Args:
        viewer: A :class:`robokin.viz.Viewer` of the checker's chain.
        checker: The collision checker.
        q: ``(n,)`` joint values.
        closest: Also draw the segment between the closest points (``min_distance``).
        colliding_color: RGBA of links in a colliding pair (the others get their own colours back).
        obstacle_color: RGBA of the obstacles.
        segment_color: RGBA of the closest-point segment.

    Returns:
        The colliding pairs.

    Raises:
        InputError: The viewer lacks the drawing methods this needs (an older robokin.viz).
    """
    missing = [name for name in _NEEDED if not callable(getattr(viewer, name, None))]
    if missing:
        raise InputError(
            f"the viewer has no {', '.join(missing)}; robokin.collision.show needs a robokin.viz.Viewer "
            "with reset_link_colors, set_link_colors, show_geometry and show_segment"
        )
    pairs: tuple[tuple[str, str], ...] = checker.colliding_pairs(q)
    viewer.display(q)
    links = set(checker.chain.link_names)
    red = {name for pair in pairs for name in pair if name in links}
    viewer.reset_link_colors()
    if red:
        viewer.set_link_colors({name: colliding_color for name in checker.links if name in red})
    for obstacle in checker.obstacles:
        viewer.show_geometry(
            f"obstacle-{obstacle.name}", _drawable(obstacle), obstacle.T_base_obstacle, rgba=obstacle_color
        )
    if closest:
        nearest = checker.min_distance(q)
        if nearest.pair is not None:
            viewer.show_segment("closest", nearest.point_a, nearest.point_b, rgba=segment_color)
    return pairs
