"""Showing a collision check in the browser viewer (``robokin.viz``).

Uses the viewer's ``set_link_colors``, ``show_geometry`` and ``show_segment``; the viewer is
passed in, so this module imports nothing of ``robokin.viz`` itself.
"""

from __future__ import annotations

from typing import Any

from ..errors import InputError
from ..typing import ArrayLike
from ._checker import CollisionChecker

__all__ = ["show"]

RGBA = tuple[float, float, float, float]
#: Colour of colliding links.
COLLIDING: RGBA = (0.9, 0.1, 0.1, 1.0)
#: Colour of obstacles.
OBSTACLE: RGBA = (0.55, 0.55, 0.6, 0.6)
#: Colour of the closest-point segment.
SEGMENT: RGBA = (1.0, 0.8, 0.0, 1.0)
_NEEDED = ("display", "set_link_colors", "show_geometry", "show_segment")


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
        colliding_color: RGBA of links in a colliding pair (the others keep their colours).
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
            "with set_link_colors, show_geometry and show_segment"
        )
    pairs: tuple[tuple[str, str], ...] = checker.colliding_pairs(q)
    viewer.display(q)
    links = set(checker.chain.link_names)
    red = {name for pair in pairs for name in pair if name in links}
    viewer.set_link_colors({name: (colliding_color if name in red else None) for name in checker.links})
    for obstacle in checker.obstacles:
        viewer.show_geometry(f"obstacles/{obstacle.name}", obstacle, obstacle.T_base_obstacle, obstacle_color)
    if closest:
        nearest = checker.min_distance(q)
        if nearest.pair is not None:
            viewer.show_segment("collision/closest", nearest.point_a, nearest.point_b, segment_color)
    return pairs
