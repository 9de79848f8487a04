"""Reading a URDF safely: source handling, xacro and DOCTYPE refusal, XML parsing, format checks.

yourdfpy does the actual parsing of links and joints; this module only makes sure it receives a
plain, well-formed URDF whose numbers it can read. yourdfpy's own loader falls back to a
recovering parser on malformed XML (silently dropping parts of the file), accepts xacro files as
a robot without joints, truncates an ``xyz`` of four numbers and crashes with bare ``KeyError`` or
``TypeError`` on a missing attribute; each of these is caught here with a message that names the
file, the element and its line.

Every source is first turned into UTF-8 text here (the encoding taken from a byte-order mark or
the XML declaration, UTF-8 by default), so that the refusal of xacro and DTD markup sees the
same characters whatever the file's encoding, and a string is never decoded a second time under
the encoding its declaration names.
"""

from __future__ import annotations

import codecs
import os
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from lxml import etree

from ..errors import InputError, URDFError, XacroError
from ._findings import Findings

__all__ = ["JOINT_TYPES", "Source", "parse_checked", "read_source"]

#: Joint types of the URDF specification.
JOINT_TYPES = frozenset({"revolute", "continuous", "prismatic", "fixed", "floating", "planar"})

# Not ``xmlns:xacro`` itself: files expanded by xacro often keep the declaration on <robot>.
_XACRO_MARKERS = (b"<xacro:", b"${", b"$(")
_XACRO_URI = re.compile(rb"""xmlns(?::[\w.-]+)?\s*=\s*["']([^"']*ros\.org/wiki/xacro[^"']*)["']""")
_DTD_MARKERS = (b"<!DOCTYPE", b"<!ENTITY")
_COMMENT = re.compile(rb"<!--.*?-->", re.DOTALL)
#: A prefixed element or attribute name (``<drake:x``, `` gz:y =``), or a namespace declaration.
_PREFIXED = re.compile(rb"""<[^\s/>!?:]+:|\s[^\s=<>:"']+:[^\s=<>"']+\s*=|xmlns\s*=""")
_SHAPES = ("box", "cylinder", "sphere", "mesh")
#: A decimal number as XML Schema's ``double`` writes it (ASCII digits; no ``1_000`` or ``０``,
#: which Python's ``float`` would accept). NaN and infinities pass here and are refused later,
#: with a message about the element they are in.
_NUMBER = re.compile(r"[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?|[+-]?(?i:inf|infinity|nan)")
#: Byte-order marks, longest first (the UTF-32-LE mark begins with the UTF-16-LE one).
_BOMS = (
    (codecs.BOM_UTF32_LE, "utf-32"),
    (codecs.BOM_UTF32_BE, "utf-32"),
    (codecs.BOM_UTF8, "utf-8-sig"),
    (codecs.BOM_UTF16_LE, "utf-16"),
    (codecs.BOM_UTF16_BE, "utf-16"),
)
#: The first four bytes of ``<?`` in encodings that are not ASCII-compatible (XML 1.0, App. F).
_WIDE_STARTS = {
    b"\x00\x00\x00<": "utf-32-be",
    b"<\x00\x00\x00": "utf-32-le",
    b"\x00<\x00?": "utf-16-be",
    b"<\x00?\x00": "utf-16-le",
}
_DECLARED = re.compile(rb"""\A\s*<\?xml[^>]*?\sencoding\s*=\s*["']([A-Za-z0-9._:-]+)["']""")
#: libxml2's message for a namespace prefix used without being declared (elements, attributes).
_UNDECLARED_PREFIX = re.compile(r"Namespace prefix ([^\W\d][\w.-]*) (?:for \S+ )?on \S+ is not defined")
#: The root element's opening up to its name, after the prolog (declaration, comments, PIs).
_ROOT_OPENING = re.compile(rb"(?:\s|<\?.*?\?>|<!--.*?-->)*<[^\s/>!?]+", re.DOTALL)
#: Namespace URI given to undeclared prefixes (followed by a number: prefixes need not be ASCII).
_PLACEHOLDER = b"urn:robokin:undeclared-prefix:"
#: Elements nest at most this deep in libxml2 without its "huge" option (which robokin never sets).
_MAX_DEPTH = 256


@dataclass(frozen=True)
class Source:
    """The bytes of a URDF and where they came from.

    Attributes:
        data: The file's content as UTF-8 text (whatever its original encoding).
        name: The path as given, or ``"<string>"`` for XML text.
        folder: Absolute folder of the file (for relative mesh paths), None for XML text.
    """

    data: bytes
    name: str
    folder: Path | None


def read_source(source: str | bytes | os.PathLike[str]) -> Source:
    """Read a URDF given as a path, as XML text (a string starting with ``<``) or as bytes.

    Bytes are the content of a URDF file, decoded like the file would be.

    Raises:
        InputError: ``source`` is none of these, or an empty string.
        URDFError: The file does not exist or cannot be read, or the text is not valid in its
            encoding.
    """
    if isinstance(source, (bytes, bytearray, memoryview)):
        data = bytes(source)
        if b"<" not in data[:4096]:
            raise URDFError(
                "bytes are read as the content of a URDF file, and these contain no XML (no '<' "
                "in their first 4096 bytes); to load a file, pass its path as str or pathlib.Path",
                source="<bytes>",
            )
        return Source(_utf8(data, "<bytes>"), "<bytes>", None)
    if isinstance(source, str) and source.lstrip("\ufeff \t\r\n").startswith("<"):
        return Source(_encode(source.removeprefix("\ufeff"), "<string>"), "<string>", None)
    if not isinstance(source, (str, os.PathLike)):
        raise InputError(
            "source must be a URDF file path, URDF XML text or the bytes of a URDF file; got "
            f"{type(source).__name__}"
        )
    name = str(source)
    if not name.strip():
        raise InputError("source is an empty or blank string; pass a URDF file path or URDF XML text")
    path = Path(source).expanduser()
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        hint = (
            "" if isinstance(source, os.PathLike) else " (a string is read as XML only if it starts with '<')"
        )
        raise URDFError(f"URDF file not found{hint}", source=name) from None
    except IsADirectoryError:
        raise URDFError("is a folder, not a URDF file", source=name) from None
    except (OSError, ValueError) as exc:  # ValueError: a NUL character in the path
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise URDFError(f"cannot read the URDF file: {reason}", source=name) from None
    return Source(_utf8(data, name), name, path.resolve().parent)


def _encode(text: str, name: str) -> bytes:
    try:
        return text.encode("utf-8")
    except UnicodeEncodeError as exc:
        line = text.count("\n", 0, exc.start) + 1
        raise URDFError(
            f"the text is not valid Unicode: it contains the lone surrogate {text[exc.start]!r} on "
            f"line {line}",
            source=name,
        ) from None


def _utf8(data: bytes, name: str) -> bytes:
    """``data`` decoded by its byte-order mark or XML declaration (default UTF-8), as UTF-8."""
    encoding = next((codec for bom, codec in _BOMS if data.startswith(bom)), None)
    if encoding is None:
        encoding = _WIDE_STARTS.get(data[:4])
    if encoding is None:
        declared = _DECLARED.match(data)
        encoding = declared.group(1).decode("ascii") if declared else "utf-8"
        try:
            is_text = codecs.lookup(encoding)._is_text_encoding
        except LookupError:
            is_text = False
        if not is_text:  # unknown, or a bytes-to-bytes codec such as base64
            raise URDFError(f"the XML declaration names the unknown text encoding {encoding!r}", source=name)
    try:
        text = data.decode(encoding)
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise URDFError(
            f"the file is not valid {encoding} text (byte {exc.start}, line {line}: {exc.reason}); "
            "save it as UTF-8, or declare its encoding, e.g. "
            '<?xml version="1.0" encoding="ISO-8859-1"?>',
            source=name,
        ) from None
    return _encode(text.removeprefix("\ufeff"), name)


def parse_checked(source: Source, findings: Findings) -> bytes:
    """Check a URDF's text and structure; return it ready for yourdfpy.

    The returned XML has comments, processing instructions, vendor-extension markup (elements
    and attributes with a namespace prefix, declared or not) and unusable visual, collision or
    inertial elements removed; each removal is recorded in ``findings``.

    Raises:
        XacroError: The file uses xacro markup.
        URDFError: DOCTYPE/ENTITY declarations, malformed XML, a root other than ``<robot>``,
            or a joint or link that lacks a required attribute or has unreadable numbers.
    """
    _check_text(source)
    parser = etree.XMLParser(
        encoding="utf-8",  # read_source re-encoded the text; a declared encoding no longer applies
        resolve_entities=False,
        no_network=True,
        load_dtd=False,
        remove_comments=True,
        remove_pis=True,
    )
    root = _parse(source, parser)
    _check_namespaces(root, source)
    if not isinstance(root.tag, str) or root.tag != "robot":
        raise URDFError(f"the root element is <{root.tag}>, not <robot>", source=source.name)
    if not root.get("name"):
        raise URDFError("<robot> has no name attribute", source=source.name)
    _strip_extensions(root, source.data, findings)
    checker = _Checker(source.name, findings)
    for link in root.iterchildren("link"):
        checker.link(link)
    for joint in root.iterchildren("joint"):
        checker.joint(joint)
    for material in root.iterchildren("material"):
        problem = _material_problem(material)
        if problem:
            findings.add(f"material {material.get('name')!r} ignored: {problem}")
            root.remove(material)
    return etree.tostring(root)


def _parse(source: Source, parser: etree.XMLParser) -> etree._Element:
    """Parse strictly, except that undeclared namespace prefixes are accepted.

    Vendor files carry extension markup such as ``<drake:joint_damping>`` or
    ``drake:acceleration="…"`` without declaring the prefix. That breaks only the Namespaces in
    XML rules, not XML well-formedness, and yourdfpy's fallback parser and urdfdom read such
    files. When the strict parse fails on undeclared prefixes, each is declared on the root
    element (with a placeholder URI) and the text is parsed strictly again, so that any other
    error is reported exactly as without the prefixes. (libxml2's recovering parser is not used:
    it drops malformed parts, such as content after the root, without a word.)
    """
    try:
        return etree.fromstring(source.data, parser)
    except etree.XMLSyntaxError as exc:
        strict = exc
    prefixes = sorted({m.group(1) for e in strict.error_log if (m := _UNDECLARED_PREFIX.match(e.message))})
    opening = _ROOT_OPENING.match(source.data)
    if not prefixes or opening is None:
        raise URDFError(_syntax_message(strict), source=source.name) from None
    declarations = b"".join(
        b' xmlns:%s="%s%d"' % (p.encode(), _PLACEHOLDER, k) for k, p in enumerate(prefixes)
    )
    at = opening.end()
    try:
        return etree.fromstring(source.data[:at] + declarations + source.data[at:], parser)
    except etree.XMLSyntaxError as exc:
        raise URDFError(_syntax_message(exc), source=source.name) from None


def _qualified(name: str, element: etree._Element) -> str:
    """``prefix:local`` for a namespaced tag or attribute name of ``element``.

    lxml spells a namespace as ``{uri}local``; the prefix is the one the element's scope binds
    to that URI (the file's own, or the one :func:`_parse` declared for it).
    """
    if name.startswith("{"):
        uri, _, local = name[1:].partition("}")
        prefix = next((p for p, u in element.nsmap.items() if u == uri and p), None)
        return f"{prefix}:{local}" if prefix else name
    return name


def _strip_extensions(root: etree._Element, source_text: bytes, findings: Findings) -> None:
    """Remove elements and attributes with a namespace prefix, recording what was removed.

    URDF itself has no namespace, so such markup is a vendor extension (Drake, Gazebo, …) that
    every URDF parser ignores; it is removed so that it cannot be mistaken for URDF below.
    """
    if not _PREFIXED.search(source_text):
        return  # the common case, decided by one scan of the text
    # XPath finds them in C. (Every prefix is declared by now, so a namespace URI marks them.)
    marked = "namespace-uri() != ''"
    found = root.xpath(f"//*[{marked}]")
    named = root.xpath(f"//@*[{marked}]")
    if not found and not named:
        return
    doomed = {id(e) for e in found}

    def inside(element: etree._Element) -> bool:
        return id(element) in doomed or any(id(a) in doomed for a in element.iterancestors())

    elements: dict[str, list[int]] = {}
    attributes: dict[str, list[int]] = {}
    for value in named:
        owner = value.getparent()
        if inside(owner):
            continue
        key = value.attrname
        attributes.setdefault(_qualified(key, owner), []).append(owner.sourceline or 0)
        del owner.attrib[key]
    for element in found:
        if any(id(a) in doomed for a in element.iterancestors()):
            continue  # removed with the enclosing element
        elements.setdefault(_qualified(element.tag, element), []).append(element.sourceline or 0)
        element.getparent().remove(element)
    # Drop the declarations no element uses any more (also the placeholders of _parse): a
    # non-ASCII prefix would not survive serialisation for yourdfpy.
    etree.cleanup_namespaces(root)
    if elements or attributes:
        parts = [f"<{n}> ({_where(lines)})" for n, lines in elements.items()]
        parts += [f"attribute {n} ({_where(lines)})" for n, lines in attributes.items()]
        findings.add("vendor-extension markup ignored (robokin reads plain URDF only): " + ", ".join(parts))


def _where(lines: list[int]) -> str:
    shown = ", ".join(str(n) for n in lines[:3]) + (", …" if len(lines) > 3 else "")
    return f"{len(lines)}× on line{'s' if len(lines) > 1 else ''} {shown}"


def _syntax_message(exc: etree.XMLSyntaxError) -> str:
    line = exc.lineno
    if "Excessive depth" in str(exc):
        return (
            f"malformed XML: elements nest more than {_MAX_DEPTH} levels deep (line {line}); a URDF "
            "nests only a few, so the file is broken or generated wrongly"
        )
    message = str(exc.msg or exc).strip()
    message = re.sub(r"\s*\(<string>, line \d+\)$", "", message)
    return f"malformed XML: {message}" + ("" if f"line {line}" in message else f" (line {line})")


def _check_namespaces(root: etree._Element, source: Source) -> None:
    """Refuse elements in a xacro namespace, however its prefix is spelt."""
    uris = set(_XACRO_URI.findall(source.data))
    for uri in sorted(uris):
        element = next(root.iter(f"{{{uri.decode()}}}*"), None)
        if element is not None:
            raise XacroError(
                f"this is a xacro file, not plain URDF (line {element.sourceline} uses the xacro "
                "namespace); expand it first, e.g. `xacro robot.urdf.xacro > robot.urdf`, and "
                "load the result",
                source=source.name,
            )


def _check_text(source: Source) -> None:
    data = source.data
    if not any(marker in data for marker in _XACRO_MARKERS + _DTD_MARKERS):
        return
    text = _COMMENT.sub(b"", data)  # markers inside comments are harmless
    for marker in _XACRO_MARKERS:
        if marker in text:
            raise XacroError(
                f"this is a xacro file, not plain URDF (it contains {marker.decode()!r}); "
                "expand it first, e.g. `xacro robot.urdf.xacro > robot.urdf`, and load the result",
                source=source.name,
            )
    for marker in _DTD_MARKERS:
        if marker in text:
            raise URDFError(
                f"{marker.decode()} declarations are not accepted: a URDF needs none, and robokin "
                "never expands XML entities; remove the declaration",
                source=source.name,
            )


def _numbers(value: str | None, counts: tuple[int, ...], commas: bool = False) -> str | None:
    """Why ``value`` is not a list of ``counts`` numbers, or None if it is (or is absent)."""
    if value is None:
        return None
    parts = (value.replace(",", " ") if commas else value).split()
    if len(parts) not in counts:
        expected = " or ".join(str(c) for c in counts)
        return f"{value!r} has {len(parts)} number{'' if len(parts) == 1 else 's'}, expected {expected}"
    if not all(_NUMBER.fullmatch(part) for part in parts):
        return f"{value!r} is not a list of numbers"
    return None


def _attributes(
    element: etree._Element, names: tuple[str, ...], counts: tuple[int, ...] = (1,)
) -> str | None:
    for name, value in element.attrib.items():
        if name in names:
            problem = _numbers(value, counts)
            if problem:
                return f"<{element.tag} {name}={problem}"
    return None


def _origin_problem(parent: etree._Element) -> str | None:
    origin = parent.find("origin")
    return None if origin is None else _attributes(origin, ("xyz", "rpy"), (3,))


def _material_problem(material: etree._Element) -> str | None:
    color = material.find("color")
    return None if color is None else _attributes(color, ("rgba",), (4,))


def _shape_problem(shape: etree._Element) -> str | None:
    tag = shape.tag
    if tag == "box":
        if shape.get("size") is None:
            return "<box> has no size"
        problem = _numbers(shape.get("size"), (3,), commas=True)
        return f"<box size={problem}" if problem else None
    if tag in ("cylinder", "sphere"):
        required = ("radius", "length") if tag == "cylinder" else ("radius",)
        missing = [name for name in required if shape.get(name) is None]
        if missing:
            return f"<{tag}> has no {' or '.join(missing)}"
        return _attributes(shape, required)
    if tag == "mesh":
        if not shape.get("filename"):
            return "<mesh> has no filename"
        problem = _numbers(shape.get("scale"), (1, 3), commas=True)
        return f"<mesh scale={problem}" if problem else None
    return f"unsupported geometry <{tag}> (expected one of {', '.join(_SHAPES)})"


def _visual_problem(visual: etree._Element) -> str | None:
    geometry = visual.find("geometry")
    if geometry is None:
        return "it has no <geometry>"
    shapes = [child for child in geometry if isinstance(child.tag, str)]
    if not shapes:
        return "its <geometry> is empty"
    material = visual.find("material")
    return (
        _shape_problem(shapes[0])
        or _origin_problem(visual)
        or (None if material is None else _material_problem(material))
    )


_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _inertial_problem(inertial: etree._Element) -> str | None:
    mass = inertial.find("mass")
    inertia = inertial.find("inertia")
    if inertia is not None:
        # yourdfpy would fill a missing moment with 1 kg m² (and a product with 0).
        missing = [name for name in _INERTIA if inertia.get(name) is None]
        if missing:
            return f"<inertia> lacks {', '.join(missing)}"
    return (
        _origin_problem(inertial)
        or (None if mass is None else _attributes(mass, ("value",)))
        or (None if inertia is None else _attributes(inertia, _INERTIA))
    )


#: Elements a joint has at most once (yourdfpy would silently read one of several).
_SINGLE = ("parent", "child", "origin", "axis", "limit", "mimic")


class _Checker:
    """Format checks of ``<link>`` and ``<joint>`` elements, editing the tree in place."""

    def __init__(self, source: str, findings: Findings) -> None:
        self.source = source
        self.findings = findings

    def fail(self, element: etree._Element, what: str, name: str | None) -> URDFError:
        label = f"{element.tag} {name!r}" if name else f"a <{element.tag}>"
        return URDFError(f"{label} (line {element.sourceline}): {what}", source=self.source, element=name)

    def link(self, link: etree._Element) -> None:
        name = link.get("name")
        if not name:
            raise self.fail(link, "has no name attribute", None)
        self._drop(link, "visual", name, _visual_problem)
        self._drop(link, "collision", name, _visual_problem)
        self._drop(link, "inertial", name, _inertial_problem)

    def _drop(
        self,
        link: etree._Element,
        tag: str,
        name: str,
        problem_of: Callable[[etree._Element], str | None],
    ) -> None:
        for element in link.findall(tag):
            problem = problem_of(element)
            if problem:
                self.findings.add(f"link {name!r}: <{tag}> on line {element.sourceline} ignored: {problem}")
                link.remove(element)

    def joint(self, joint: etree._Element) -> None:
        name = joint.get("name")
        if not name:
            raise self.fail(joint, "has no name attribute", None)
        kind = joint.get("type")
        if kind not in JOINT_TYPES:
            accepted = ", ".join(sorted(JOINT_TYPES))
            got = "no type attribute" if kind is None else f"type {kind!r}"
            raise self.fail(joint, f"has {got}; URDF joint types are {accepted}", name)
        tags = [child.tag for child in joint]
        if len(tags) != len(set(tags)):
            for tag in _SINGLE:
                count = tags.count(tag)
                if count > 1:
                    what = f"has {count} <{tag}> elements; a joint has at most one (which is meant?)"
                    raise self.fail(joint, what, name)
        for end in ("parent", "child"):
            element = joint.find(end)
            if element is None or not element.get("link"):
                raise self.fail(joint, f'has no <{end} link="..."/>', name)
        problem = _origin_problem(joint)
        axis = joint.find("axis")
        if not problem and axis is not None:
            problem = _attributes(axis, ("xyz",), (3,))
        limit = joint.find("limit")
        if not problem and limit is not None:
            problem = _attributes(limit, ("lower", "upper", "effort", "velocity"))
        mimic = joint.find("mimic")
        if not problem and mimic is not None:
            if not mimic.get("joint"):
                problem = '<mimic> has no joint="..." attribute'
            else:
                problem = _attributes(mimic, ("multiplier", "offset"))
        if problem:
            raise self.fail(joint, problem, name)
        # Calibration and safety-controller data are not used; yourdfpy would crash on bad numbers.
        for tag in ("calibration", "safety_controller"):
            for element in joint.findall(tag):
                joint.remove(element)
