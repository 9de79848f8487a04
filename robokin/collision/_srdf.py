"""Reading and writing the collision part of an SRDF (MoveIt's semantic robot description).

Only ``<disable_collisions link1=… link2=… reason=…/>`` elements matter here: each names a pair
of links that the collision checker need not test, with MoveIt setup assistant's reason
(``"Adjacent"``, ``"Default"``, ``"Always"``, ``"Never"``, or a user's own word). Groups,
group states and end effectors are ignored.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

from ..errors import InputError
from ._errors import SRDFError

__all__ = ["SRDF", "DisabledPair", "read_srdf", "write_srdf"]

# Largest SRDF accepted [bytes]: real ones are a few hundred kB at most.
_MAX_BYTES = 50_000_000


@dataclass(frozen=True)
class DisabledPair:
    """Two links (or a link and an obstacle) whose collisions are not checked.

    The pair is unordered: ``link1``/``link2`` are stored sorted, so equal pairs compare equal.

    Attributes:
        link1: Name of one link.
        link2: Name of the other link.
        reason: Why the pair is skipped (MoveIt's ``"Adjacent"``, ``"Default"``, ``"Always"``,
            ``"Never"``, or any other word).
    """

    link1: str
    link2: str
    reason: str = ""

    def __post_init__(self) -> None:
        for name in (self.link1, self.link2):
            if not isinstance(name, str) or not name:
                raise InputError(
                    f"a disabled pair needs two non-empty link names; got {self.link1!r}, {self.link2!r}"
                )
        if self.link1 == self.link2:
            raise InputError(f"a disabled pair needs two different links; got {self.link1!r} twice")
        if self.link2 < self.link1:
            first, second = self.link2, self.link1
            object.__setattr__(self, "link1", first)
            object.__setattr__(self, "link2", second)

    @property
    def key(self) -> frozenset[str]:
        """The unordered pair of names."""
        return frozenset((self.link1, self.link2))


@dataclass(frozen=True)
class SRDF:
    """The collision-relevant content of an SRDF.

    Attributes:
        robot_name: The ``<robot name=…>`` attribute ("" when absent).
        disabled: The ``<disable_collisions>`` pairs, in file order (duplicates removed).
        source: Where it was read from (a path, or ``"<string>"``).
    """

    robot_name: str
    disabled: tuple[DisabledPair, ...]
    source: str = "<string>"


def _text_and_name(source: str | bytes | os.PathLike[str]) -> tuple[str, str]:
    if isinstance(source, bytes):
        return source.decode("utf-8", errors="replace"), "<string>"
    if isinstance(source, str) and source.lstrip().startswith("<"):
        return source, "<string>"
    if not isinstance(source, (str, os.PathLike)):
        raise InputError(f"srdf must be a path or SRDF text; got {type(source).__name__}")
    path = Path(source).expanduser()
    if not path.is_file():
        raise InputError(f"SRDF file {str(path)!r} does not exist (pass a path or the SRDF text itself)")
    if path.stat().st_size > _MAX_BYTES:
        raise SRDFError(f"file is larger than {_MAX_BYTES} bytes", source=str(path))
    return path.read_text(encoding="utf-8", errors="replace"), str(path)


def read_srdf(source: str | bytes | os.PathLike[str]) -> SRDF:
    """Read the ``<disable_collisions>`` pairs of an SRDF.

    Args:
        source: Path of an ``.srdf`` file, or the SRDF text itself (a string starting with ``<``).

    Returns:
        The robot name and the disabled pairs.

    Raises:
        InputError: ``source`` is neither SRDF text nor an existing file.
        SRDFError: The text is not XML, declares entities, or its root is not ``<robot>``, or a
            ``<disable_collisions>`` lacks ``link1``/``link2``.
    """
    text, name = _text_and_name(source)
    if "<!ENTITY" in text:
        raise SRDFError("entity declarations are not accepted in an SRDF", source=name)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise SRDFError(f"not well-formed XML: {exc}", source=name) from None
    if root.tag != "robot":
        raise SRDFError(f"the root element is <{root.tag}>; an SRDF's root is <robot>", source=name)
    pairs: dict[frozenset[str], DisabledPair] = {}
    for element in root.iter("disable_collisions"):
        a, b = element.get("link1"), element.get("link2")
        if not a or not b:
            raise SRDFError(
                f"<disable_collisions> needs link1 and link2 attributes; got {dict(element.attrib)}",
                source=name,
            )
        if a == b:
            continue
        pair = DisabledPair(a, b, element.get("reason", ""))
        pairs.setdefault(pair.key, pair)
    return SRDF(root.get("name", ""), tuple(pairs.values()), name)


def write_srdf(
    pairs: Iterable[DisabledPair], path: str | os.PathLike[str] | None = None, *, robot_name: str = "robot"
) -> str:
    """Write disabled pairs as an SRDF (the ``<disable_collisions>`` elements MoveIt reads).

    Args:
        pairs: The pairs, e.g. from :func:`never_colliding_pairs`.
        path: File to write (UTF-8); nothing is written when None.
        robot_name: The ``<robot name=…>`` attribute; it should match the URDF's robot name.

    Returns:
        The SRDF text.
    """
    lines = ['<?xml version="1.0" encoding="UTF-8"?>', f"<robot name={quoteattr(robot_name)}>"]
    for pair in pairs:
        if not isinstance(pair, DisabledPair):
            raise InputError(f"write_srdf takes DisabledPair values; got {type(pair).__name__}")
        lines.append(
            f"    <disable_collisions link1={quoteattr(pair.link1)} link2={quoteattr(pair.link2)} "
            f"reason={quoteattr(pair.reason)}/>"
        )
    lines.append("</robot>")
    text = "\n".join(lines) + "\n"
    if path is not None:
        Path(path).write_text(text, encoding="utf-8")
    return text
