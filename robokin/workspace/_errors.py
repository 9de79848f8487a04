"""Errors of the workspace tools (they join robokin's tree at :class:`~robokin.RobokinError`)."""

from __future__ import annotations

from ..errors import RobokinError

__all__ = ["MapFormatError", "MissingDependencyError"]


class MissingDependencyError(RobokinError, ImportError):
    """An optional dependency of a workspace feature is not installed.

    Attributes:
        package: The missing distribution (e.g. ``"distributed"``).
        extra: The robokin extra that installs it (e.g. ``"scale"``), or None.
    """

    def __init__(self, package: str, extra: str | None, feature: str) -> None:
        self.package = package
        self.extra = extra
        how = f'pip install "robokin[{extra}]"' if extra else f"pip install {package}"
        super().__init__(
            f"{feature} needs the optional dependency {package!r}, which is not installed; "
            f"install it with: {how}"
        )


class MapFormatError(RobokinError):
    """A file is not a reachability map robokin can read (wrong format, version or content)."""
