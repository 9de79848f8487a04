"""Errors and warnings of the collision package (importable without the collision library)."""

from __future__ import annotations

from ..errors import InputError, MissingDependencyError, RobokinWarning

__all__ = ["CollisionDependencyError", "CollisionWarning", "SRDFError"]


class CollisionDependencyError(MissingDependencyError):
    """The collision library robokin uses (coal) is not installed.

    A :class:`robokin.MissingDependencyError` (the one class of every missing extra) whose
    message names the extra: ``pip install "robokin[collision]"``.

    Attributes:
        package: The missing distribution (``"coal"``).
        extra: The pip extra that installs it (``"collision"``).
        feature: ``"robokin.collision (collision checking)"``.
    """

    def __init__(self, missing: str = "coal", extra: str = "collision") -> None:
        super().__init__(missing, extra, "robokin.collision (collision checking)")


class SRDFError(InputError):
    """An SRDF cannot be read (not XML, or not a ``<robot>`` document).

    Attributes:
        source: File name (or ``"<string>"``) of the SRDF.
    """

    def __init__(self, message: str, *, source: str = "<string>") -> None:
        self.source = source
        super().__init__(f"{source}: {message}")


class CollisionWarning(RobokinWarning):
    """Collision geometry that cannot be used (a missing or empty mesh) was left out of the checks."""
