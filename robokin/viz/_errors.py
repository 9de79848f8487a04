"""Errors raised by the viewer (they join robokin's error tree at :class:`~robokin.RobokinError`)."""

from __future__ import annotations

from ..errors import MissingDependencyError, RobokinError

__all__ = ["MissingDependencyError", "ViewerError"]


class ViewerError(RobokinError):
    """The viewer cannot do what was asked (its server failed or stopped, no browser answered)."""
