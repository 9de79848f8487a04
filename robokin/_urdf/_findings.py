"""Findings of a URDF load: kept as text on the chain and issued as :mod:`warnings`.

A load collects its findings (a mesh that is not found, a joint without limits, vendor markup
that is ignored …) while it runs, and issues them only once the chain is built, so that a load
that fails raises its error alone. Findings of one category are issued as one warning (the first
few listed, the rest counted), so that a vendor file with forty missing meshes does not print
forty warnings; :attr:`robokin.Chain.warnings` keeps every finding, one line each.
"""

from __future__ import annotations

import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import MeshWarning, URDFWarning

__all__ = ["Findings"]

#: How many findings of one category a warning lists before counting the rest.
_LISTED = 8

#: The folder of the robokin package: frames in it are skipped when a warning is attributed.
_PACKAGE = str(Path(__file__).resolve().parents[1])


def _user_stacklevel() -> int:
    """The ``stacklevel`` of the innermost caller outside robokin, for ``warnings.warn`` here."""
    frame = sys._getframe(1)  # the caller of this function, which calls warnings.warn
    level = 1
    while frame is not None and frame.f_code.co_filename.startswith(_PACKAGE):
        frame = frame.f_back  # type: ignore[assignment]
        level += 1
    return level


@dataclass
class Findings:
    """The findings of one load, in the order they were made.

    Attributes:
        source: The file name (or ``"<string>"``) that messages name when issued.
        items: ``(message, category)`` pairs.
    """

    source: str
    items: list[tuple[str, type[URDFWarning]]] = field(default_factory=list)

    def add(self, message: str, category: type[URDFWarning] = URDFWarning) -> None:
        """Record a finding (one line, without the file name)."""
        self.items.append((message, category))

    def mesh(self, message: str) -> None:
        """Record a mesh that cannot be found or read."""
        self.add(message, MeshWarning)

    @property
    def messages(self) -> list[str]:
        """Every finding's message, in order (what :attr:`robokin.Chain.warnings` lists)."""
        return [message for message, _ in self.items]

    def issue(self) -> None:
        """Issue the findings with :func:`warnings.warn`, one warning per category.

        The warnings are attributed to the innermost caller outside robokin (the user's call of
        ``Chain.from_urdf`` or ``robots.load``), so that Python's default filter shows each once
        per calling line.
        """
        grouped: dict[type[URDFWarning], list[str]] = {}
        for message, category in self.items:
            grouped.setdefault(category, []).append(message)
        level = _user_stacklevel()
        for category, messages in grouped.items():
            if len(messages) == 1:
                text = f"{self.source}: {messages[0]}"
            else:
                what = "mesh findings" if category is MeshWarning else "findings"
                listed = "\n".join(f"  - {m}" for m in messages[:_LISTED])
                rest = len(messages) - _LISTED
                more = f"\n  … and {rest} more (all are listed in chain.warnings)" if rest > 0 else ""
                text = f"{self.source}: {len(messages)} {what}:\n{listed}{more}"
            warnings.warn(text, category, stacklevel=level)
