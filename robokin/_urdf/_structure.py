"""The structure of a URDF file: its tree of links and joints, for listing and for messages.

:func:`urdf_structure` reads a file with the same checks as :meth:`robokin.Chain.from_urdf`
(no xacro, no DTD, no malformed XML; vendor markup ignored) but builds no chain, so that it
works on any tree, also one with floating or planar joints, several branches or no moving joint.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from ..errors import UnknownNameError, URDFError
from ..typing import FloatArray
from ._tree import Tree
from ._visual import MeshResolver

__all__ = ["URDFJoint", "URDFLink", "URDFMimic", "URDFStructure", "urdf_structure"]

URDFJointType = Literal["revolute", "continuous", "prismatic", "fixed", "floating", "planar"]


@dataclass(frozen=True)
class URDFMimic:
    """A ``<mimic>``: the joint follows ``joint`` as ``multiplier · q_joint + offset``.

    Attributes:
        joint: Name of the joint it follows.
        multiplier: Factor (1 when the file gives none).
        offset: Offset [rad or m] (0 when the file gives none).
    """

    joint: str
    multiplier: float
    offset: float


@dataclass(frozen=True, eq=False)
class URDFJoint:
    """One ``<joint>`` of a URDF, as written in the file.

    Attributes:
        name: Joint name.
        type: URDF joint type.
        parent: Parent link name.
        child: Child link name.
        T_parent_joint: ``(4, 4)`` pose of the joint frame in the parent link frame (its
            ``<origin>``), read-only.
        axis: Unit axis ``(3,)`` in the joint frame, or None for fixed and floating joints.
        lower: Lower position limit [rad or m], None when the file gives none (also for
            continuous joints).
        upper: Upper position limit [rad or m], None when the file gives none.
        velocity: Velocity limit [rad/s or m/s], None when the file gives none.
        effort: Effort limit [N·m or N], None when the file gives none.
        mimic: The ``<mimic>`` element, or None.
    """

    name: str
    type: URDFJointType
    parent: str
    child: str
    T_parent_joint: FloatArray
    axis: tuple[float, float, float] | None
    lower: float | None
    upper: float | None
    velocity: float | None
    effort: float | None
    mimic: URDFMimic | None

    @property
    def moving(self) -> bool:
        """Whether the joint is a chain variable (revolute, continuous or prismatic)."""
        return self.type in ("revolute", "continuous", "prismatic")

    def describe(self) -> str:
        """One line: type, axis, limits and mimic, e.g. ``revolute, axis (0, 0, 1), [-2.9, 2.9] rad``."""
        parts: list[str] = [self.type]
        if self.axis is not None and self.type != "planar":
            parts.append("axis (" + ", ".join(f"{a:.4g}" for a in self.axis) + ")")
        elif self.type == "planar" and self.axis is not None:
            parts.append("normal (" + ", ".join(f"{a:.4g}" for a in self.axis) + ")")
        unit = "m" if self.type == "prismatic" else "rad"
        if self.type in ("revolute", "prismatic"):
            if self.lower is None and self.upper is None:
                parts.append("no position limits")
            else:
                low = "?" if self.lower is None else f"{self.lower:.6g}"
                high = "?" if self.upper is None else f"{self.upper:.6g}"
                parts.append(f"[{low}, {high}] {unit}")
        if self.moving and self.velocity is not None:
            parts.append(f"{self.velocity:.6g} {unit}/s")
        if self.mimic is not None:
            m = self.mimic
            parts.append(f"mimics {m.joint!r} (× {m.multiplier:.6g} + {m.offset:.6g})")
        return ", ".join(parts)


@dataclass(frozen=True)
class URDFLink:
    """One ``<link>`` of a URDF.

    Attributes:
        name: Link name.
        parent_joint: The joint whose child it is, None for a root.
        child_joints: The joints whose parent it is, in file order.
        visuals: Number of usable ``<visual>`` elements.
        collisions: Number of usable ``<collision>`` elements.
        mass: Mass [kg] of its ``<inertial>``, None when it has none.
        missing_meshes: Mesh references of its visuals and collisions that cannot be resolved
            to files (with the ``package_dirs`` given).
    """

    name: str
    parent_joint: str | None
    child_joints: tuple[str, ...]
    visuals: int
    collisions: int
    mass: float | None
    missing_meshes: tuple[str, ...]


@dataclass(frozen=True, eq=False)
class URDFStructure:
    """The tree of links and joints of a URDF; ``str()`` gives it as an indented tree.

    Attributes:
        robot_name: The ``<robot name>``.
        source: The file name, or ``"<string>"``.
        links: Every link, in file order.
        joints: Every joint, in file order.
        roots: Links that are no joint's child (one in a well-formed robot).
        warnings: Findings of the reader (ignored vendor markup, unusable elements); the same
            text :attr:`robokin.Chain.warnings` would list. They are not issued as warnings.
    """

    robot_name: str
    source: str
    links: tuple[URDFLink, ...]
    joints: tuple[URDFJoint, ...]
    roots: tuple[str, ...]
    warnings: tuple[str, ...]

    _links: dict[str, URDFLink] = field(init=False, repr=False)
    _joints: dict[str, URDFJoint] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_links", {link.name: link for link in self.links})
        object.__setattr__(self, "_joints", {joint.name: joint for joint in self.joints})

    @property
    def link_names(self) -> tuple[str, ...]:
        """Every link name, in file order."""
        return tuple(self._links)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Every joint name, in file order."""
        return tuple(self._joints)

    @property
    def leaves(self) -> tuple[str, ...]:
        """Links without child joints, in file order (the candidate tips)."""
        return tuple(link.name for link in self.links if not link.child_joints)

    def link(self, name: str) -> URDFLink:
        """The link ``name``.

        Raises:
            UnknownNameError: There is no such link (the message lists close matches).
        """
        if name not in self._links:
            raise UnknownNameError("link", str(name), self._links)
        return self._links[name]

    def joint(self, name: str) -> URDFJoint:
        """The joint ``name``.

        Raises:
            UnknownNameError: There is no such joint (the message lists close matches).
        """
        if name not in self._joints:
            raise UnknownNameError("joint", str(name), self._joints)
        return self._joints[name]

    def path(self, base: str, tip: str) -> tuple[URDFJoint, ...]:
        """The joints from ``base`` down to ``tip``, from the base.

        Raises:
            UnknownNameError: ``base`` or ``tip`` is not a link.
            URDFError: ``tip`` is ``base`` or does not lie below it.
        """
        self.link(base)
        self.link(tip)
        if base == tip:
            raise URDFError(f"base and tip are the same link {base!r}", source=self.source, element=base)
        joints: list[URDFJoint] = []
        link = tip
        while link != base:
            up = self._links[link].parent_joint
            if up is None:
                raise URDFError(
                    f"tip {tip!r} is not below base {base!r}: going up from the tip reaches the root "
                    f"{link!r} without passing the base",
                    source=self.source,
                    element=tip,
                )
            joint = self._joints[up]
            joints.append(joint)
            link = joint.parent
        return tuple(reversed(joints))

    def __str__(self) -> str:
        counts: dict[str, int] = {}
        for joint in self.joints:
            counts[joint.type] = counts.get(joint.type, 0) + 1
        kinds = ", ".join(f"{n} {kind}" for kind, n in counts.items())
        lines = [
            f"robot {self.robot_name!r} ({self.source}): {len(self.links)} links, "
            f"{len(self.joints)} joints" + (f" ({kinds})" if kinds else "")
        ]
        links, joints = self._links, self._joints
        for root in self.roots:
            lines.append(root + _link_note(links[root]))
            # Depth-first with an explicit stack: a URDF may nest thousands of links deep.
            stack = [(name, "") for name in reversed(links[root].child_joints)]
            last = {links[root].child_joints[-1]} if links[root].child_joints else set()
            while stack:
                name, indent = stack.pop()
                joint = joints[name]
                is_last = name in last
                lines.append(
                    f"{indent}{'└── ' if is_last else '├── '}{joint.name} [{joint.describe()}] → "
                    f"{joint.child}{_link_note(links[joint.child])}"
                )
                below = links[joint.child].child_joints
                if below:
                    last.add(below[-1])
                    deeper = indent + ("    " if is_last else "│   ")
                    stack.extend((child, deeper) for child in reversed(below))
        return "\n".join(lines)


def _link_note(link: URDFLink) -> str:
    notes = []
    if link.visuals:
        notes.append(f"{link.visuals} visual{'s' if link.visuals > 1 else ''}")
    if link.collisions:
        notes.append(f"{link.collisions} collision{'s' if link.collisions > 1 else ''}")
    if link.mass is not None:
        notes.append(f"{link.mass:.6g} kg")
    if link.missing_meshes:
        notes.append(f"{len(link.missing_meshes)} missing mesh{'es' if len(link.missing_meshes) > 1 else ''}")
    return f"  ({', '.join(notes)})" if notes else ""


def _number(value: Any) -> float | None:
    return None if value is None else float(value)


def _joint_info(joint: Any) -> URDFJoint:
    origin = np.eye(4) if joint.origin is None else np.array(joint.origin, dtype=np.float64)
    origin.setflags(write=False)
    axis: tuple[float, float, float] | None = None
    if joint.type not in ("fixed", "floating"):
        raw = np.asarray(joint.axis, dtype=np.float64)
        norm = float(np.linalg.norm(raw)) if np.isfinite(raw).all() else 0.0
        if norm > 0.0 and math.isfinite(norm):
            x, y, z = (float(a) for a in raw / norm)
            axis = (x, y, z)
    limit = joint.limit
    mimic = None
    if joint.mimic is not None:
        spec = joint.mimic
        mimic = URDFMimic(
            joint=spec.joint,
            multiplier=1.0 if spec.multiplier is None else float(spec.multiplier),
            offset=0.0 if spec.offset is None else float(spec.offset),
        )
    return URDFJoint(
        name=joint.name,
        type=joint.type,
        parent=joint.parent,
        child=joint.child,
        T_parent_joint=origin,
        axis=axis,
        lower=None if limit is None or joint.type == "continuous" else _number(limit.lower),
        upper=None if limit is None or joint.type == "continuous" else _number(limit.upper),
        velocity=None if limit is None else _number(limit.velocity),
        effort=None if limit is None else _number(limit.effort),
        mimic=mimic,
    )


def _missing_meshes(link: Any, meshes: MeshResolver) -> tuple[str, ...]:
    missing = []
    for element in (*link.visuals, *link.collisions):
        mesh = element.geometry.mesh
        if mesh is not None and meshes.resolve(mesh.filename)[0] is None:
            missing.append(mesh.filename)
    return tuple(missing)


def urdf_structure(
    source: str | bytes | os.PathLike[str],
    *,
    package_dirs: Mapping[str, str | os.PathLike[str]] | None = None,
) -> URDFStructure:
    """Read the tree of links and joints of a URDF, without building a chain.

    Args:
        source: Path of a ``.urdf`` file, the URDF XML text, or the bytes of a file.
        package_dirs: Folder of each ROS package, for ``package://`` mesh references (only
            used to report meshes that cannot be found).

    Returns:
        The structure; ``print(urdf_structure(path))`` shows it as an indented tree, each joint
        with its type, axis, limits and mimic.

    Raises:
        URDFError: The file is missing, malformed, xacro, or its joints do not form a tree of
            existing links (duplicate names, a link with two parents, a closed loop).
    """
    from ._build import read_model  # imports yourdfpy: only when a file is read

    src, findings, model = read_model(source)
    tree = Tree.build(model.robot, src.name)
    meshes = MeshResolver(src.folder, package_dirs)
    links = tuple(
        URDFLink(
            name=name,
            parent_joint=tree.parent_joint[name].name if name in tree.parent_joint else None,
            child_joints=tuple(j.name for j in tree.child_joints[name]),
            visuals=len(link.visuals),
            collisions=len(link.collisions),
            mass=None if link.inertial is None or link.inertial.mass is None else float(link.inertial.mass),
            missing_meshes=_missing_meshes(link, meshes),
        )
        for name, link in tree.links.items()
    )
    return URDFStructure(
        robot_name=str(model.robot.name),
        source=src.name,
        links=links,
        joints=tuple(_joint_info(j) for j in tree.joints.values()),
        roots=tuple(name for name in tree.links if name not in tree.parent_joint),
        warnings=tuple(findings.messages),
    )
