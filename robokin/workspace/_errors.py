"""Errors of the workspace tools (they join robokin's tree at :class:`~robokin.RobokinError`)."""

from __future__ import annotations

from ..errors import MissingDependencyError, RobokinError

__all__ = ["MapFormatError", "MissingDependencyError"]


class MapFormatError(RobokinError):
    """A file is not a reachability map robokin can read (wrong format, version or content)."""
