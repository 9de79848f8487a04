"""Errors and warnings of the collision package (importable without the collision library)."""

from __future__ import annotations

from ..errors import InputError, RobokinError, RobokinWarning

__all__ = ["CollisionDependencyError", "CollisionWarning", "SRDFError"]


class CollisionDependencyError(RobokinError, ImportError):
    """The collision library robokin uses (coal) is not installed.

    Attributes:
        extra: The pip extra that installs it (``"collision"``).
    """

    def __init__(self, missing: str, extra: str = "collision") -> None:
        self.extra = extra
        super().__init__(
            f"robokin.collision needs the collision library {missing!r}, which is not installed; "
            f"install it with: pip install 'robokin[{extra}]' (or: pip install coal)",
            name=missing,
        )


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
