"""URDF → :class:`~robokin.Chain` (parsed with yourdfpy), with mesh-file resolution.

``_source`` reads and checks the file, ``_tree`` indexes the kinematic tree, ``_build`` turns the
path base → tip into screws and limits, ``_visual`` collects visual and collision geometry,
inertials and mesh files, ``_findings`` issues what a load found as warnings, and ``_structure``
lists a file's whole tree (:func:`urdf_structure`).

yourdfpy (and trimesh, which it imports) take a second or more to import, so ``_build`` is
imported only when one of its names is first used: ``import robokin`` stays quick.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ._structure import URDFJoint, URDFLink, URDFMimic, URDFStructure, urdf_structure

if TYPE_CHECKING:
    from ._build import MAX_MOVING_JOINTS, chain_from_urdf

__all__ = [
    "MAX_MOVING_JOINTS",
    "URDFJoint",
    "URDFLink",
    "URDFMimic",
    "URDFStructure",
    "chain_from_urdf",
    "urdf_structure",
]

_LAZY = frozenset({"MAX_MOVING_JOINTS", "chain_from_urdf"})


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        from . import _build

        return getattr(_build, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
