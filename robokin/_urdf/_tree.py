"""The kinematic tree of a parsed URDF: roots, leaves, the path base → tip, rigid attachments.

Every operation is linear in the size of the part of the tree it visits (no repeated scans of
the joint list), so that very large files stay tractable.
"""

from __future__ import annotations

import difflib
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from ..errors import UnknownNameError, URDFError

__all__ = ["Tree", "close_matches"]

#: How many names an error message lists before summarising the rest.
_LISTED = 12


def _listing(names: Sequence[str]) -> str:
    shown = ", ".join(repr(n) for n in names[:_LISTED])
    return shown if len(names) <= _LISTED else f"{shown} and {len(names) - _LISTED} more"


def close_matches(name: str, names: Iterable[str]) -> str:
    """A " (did you mean ...?)" hint for a misspelt name, or an empty string."""
    matches = difflib.get_close_matches(name, list(names), n=3)
    return f" (did you mean {', '.join(repr(m) for m in matches)}?)" if matches else ""


def _check_loops(
    links: dict[str, Any],
    parent_joint: dict[str, Any],
    child_joints: dict[str, list[Any]],
    source: str,
) -> None:
    """Raise if some links are unreachable from every root: they then lie on or below a loop.

    A link has at most one parent joint, so going up from an unreachable link must come back to
    a link already visited; the links in between are the loop that is reported.
    """
    stack = [name for name in links if name not in parent_joint]
    reached = set(stack)
    while stack:
        for joint in child_joints[stack.pop()]:
            reached.add(joint.child)
            stack.append(joint.child)
    if len(reached) == len(links):
        return
    link = next(name for name in links if name not in reached)
    order: dict[str, int] = {}
    while link not in order:
        order[link] = len(order)
        link = parent_joint[link].parent
    loop = [name for name, k in order.items() if k >= order[link]]
    loop.reverse()  # from parent to child
    joints = [parent_joint[name].name for name in loop[1:]] + [parent_joint[loop[0]].name]
    path = " → ".join(repr(n) for n in [*loop, loop[0]])
    raise URDFError(
        f"the joints {_listing(joints)} form a closed loop {path}; a URDF must be a tree, and "
        f"links on a loop have no root link (closed chains are not supported)",
        source=source,
        element=joints[0],
    )


@dataclass(frozen=True)
class Tree:
    """Links and joints of a URDF indexed by name, with the parent/child relations.

    Attributes:
        source: File name for error messages.
        links: Link name → yourdfpy ``Link``, in file order.
        joints: Joint name → yourdfpy ``Joint``, in file order.
        parent_joint: Link name → the joint whose child it is (absent for roots).
        child_joints: Link name → the joints whose parent it is.
    """

    source: str
    links: dict[str, Any]
    joints: dict[str, Any]
    parent_joint: dict[str, Any]
    child_joints: dict[str, list[Any]]

    @classmethod
    def build(cls, robot: Any, source: str) -> Tree:
        """Index a yourdfpy ``Robot`` and check that its joints form a tree of existing links.

        Raises:
            URDFError: No links, duplicate link or joint names, a joint naming a missing link, a link
                that is the child of two joints, a joint whose parent is its child, or joints
                that form a closed loop.
        """
        if not robot.links:
            raise URDFError("the URDF defines no links", source=source)
        links = {link.name: link for link in robot.links}
        joints = {joint.name: joint for joint in robot.joints}
        for kind, items, index in (("link", robot.links, links), ("joint", robot.joints, joints)):
            if len(index) != len(items):
                twice = [n for n, c in Counter(x.name for x in items).items() if c > 1]
                raise URDFError(
                    f"{kind} names must be unique; defined more than once: {_listing(twice)}",
                    source=source,
                    element=twice[0],
                )
        parent_joint: dict[str, Any] = {}
        child_joints: dict[str, list[Any]] = {name: [] for name in links}
        for joint in robot.joints:
            for end in (joint.parent, joint.child):
                if end not in links:
                    raise URDFError(
                        f"joint {joint.name!r} refers to link {end!r}, which is not defined"
                        f"{close_matches(end, links)}",
                        source=source,
                        element=joint.name,
                    )
            if joint.parent == joint.child:
                raise URDFError(
                    f"joint {joint.name!r} connects link {joint.child!r} to itself",
                    source=source,
                    element=joint.name,
                )
            other = parent_joint.setdefault(joint.child, joint)
            if other is not joint:
                raise URDFError(
                    f"link {joint.child!r} is the child of two joints, {other.name!r} and "
                    f"{joint.name!r}; a URDF must be a tree (closed loops are not supported)",
                    source=source,
                    element=joint.name,
                )
            child_joints[joint.parent].append(joint)
        _check_loops(links, parent_joint, child_joints, source)
        return cls(source, links, joints, parent_joint, child_joints)

    def _fail(self, message: str, element: str | None = None) -> URDFError:
        return URDFError(message, source=self.source, element=element)

    def require_link(self, name: str) -> str:
        """Return ``name`` if it is a link, else raise :class:`UnknownNameError` listing the links."""
        if name not in self.links:
            raise UnknownNameError("link", name, self.links)
        return name

    def root(self) -> str:
        """The single root link (the default base).

        Raises:
            URDFError: There is no root (a loop) or there are several.
        """
        roots = [name for name in self.links if name not in self.parent_joint]
        if len(roots) == 1:
            return roots[0]
        if not roots:
            raise self._fail("the URDF has no root link: every link is the child of a joint (a loop)")
        raise self._fail(
            f"the URDF has {len(roots)} root links ({_listing(roots)}), so the base is ambiguous; "
            "join them with joints, or pass base=...",
        )

    def leaves_below(self, base: str) -> list[str]:
        """Links without children in the subtree below ``base``, in depth-first order."""
        leaves = []
        stack = [base]
        seen = {base}
        while stack:
            link = stack.pop()
            children = self.child_joints[link]
            if not children and link != base:
                leaves.append(link)
            for joint in reversed(children):
                if joint.child in seen:
                    raise self._fail(f"joint {joint.name!r} closes a loop", joint.name)
                seen.add(joint.child)
                stack.append(joint.child)
        return leaves

    def default_tip(self, base: str) -> str:
        """The single leaf below ``base``.

        Raises:
            URDFError: ``base`` has no links below it, or several leaves.
        """
        leaves = self.leaves_below(base)
        if len(leaves) == 1:
            return leaves[0]
        if not leaves:
            raise self._fail(f"no link lies below base {base!r}, so there is no chain", base)
        raise self._fail(
            f"{len(leaves)} leaf links lie below base {base!r}, so the tip is ambiguous; "
            f"pass tip=... with one of {_listing(leaves)}",
            base,
        )

    def _is_below(self, link: str, ancestor: str) -> bool:
        """Whether ``link`` lies in the subtree below ``ancestor`` (the tree has no loops)."""
        while link in self.parent_joint:
            link = self.parent_joint[link].parent
            if link == ancestor:
                return True
        return False

    def path(self, base: str, tip: str) -> list[Any]:
        """The joints from ``base`` down to ``tip``, in order from the base.

        Raises:
            URDFError: ``tip`` equals ``base`` or does not lie below it.
        """
        if tip == base:
            raise self._fail(f"base and tip are the same link {base!r}", base)
        joints = []
        link = tip
        seen = {tip}
        while link != base:
            joint = self.parent_joint.get(link)
            if joint is None:
                if self._is_below(base, tip):
                    raise self._fail(
                        f"tip {tip!r} is not below base {base!r}: the base lies below the tip "
                        "(a chain runs from a link down to one of its descendants); swap base and tip",
                        tip,
                    )
                raise self._fail(
                    f"tip {tip!r} is not below base {base!r}: going up from the tip reaches the "
                    f"root {link!r} without passing the base; choose a tip from {base!r}'s subtree "
                    f"(its leaves: {_listing(self.leaves_below(base)) or 'none'})",
                    tip,
                )
            if joint.parent in seen:
                raise self._fail(f"joint {joint.name!r} closes a loop", joint.name)
            seen.add(joint.parent)
            joints.append(joint)
            link = joint.parent
        joints.reverse()
        return joints
