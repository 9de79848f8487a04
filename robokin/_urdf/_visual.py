"""Visual and collision geometry, mass properties and mesh-file resolution for a chain's links.

Nothing here can make a load fail: a mesh that cannot be found, an unusable visual or collision
element or an invalid inertia becomes a finding (a warning), because none of them affects
kinematics.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal
from urllib.parse import unquote

import numpy as np

from .._geometry import Inertial, Visual, VisualKind
from ..errors import InputError
from ..typing import FloatArray
from ._findings import Findings

__all__ = ["MeshResolver", "collisions_of", "inertial_of", "visuals_of"]

_PACKAGE = "package://"
_FILE = "file://"


class MeshResolver:
    """Maps mesh references of one URDF to existing files.

    ``package://pkg/rest`` is looked up as ``package_dirs[pkg]/rest``, then, for the URDF's folder
    and each of its ancestors A, as ``A/pkg/rest`` and (when A is itself named pkg) ``A/rest``.
    ``file://`` URIs and absolute paths are used as they are; relative paths are taken relative
    to the URDF's folder and then to its ancestors.

    Args:
        folder: Folder of the URDF file, None when it was given as a string.
        package_dirs: Folder of each ROS package, by package name.
    """

    def __init__(
        self, folder: Path | None, package_dirs: Mapping[str, str | os.PathLike[str]] | None
    ) -> None:
        if package_dirs is not None and not isinstance(package_dirs, Mapping):
            raise InputError(
                f"package_dirs must map package names to folders; got {type(package_dirs).__name__}"
            )
        try:
            self._packages = {str(k): Path(v).expanduser() for k, v in (package_dirs or {}).items()}
        except TypeError:
            raise InputError(f"package_dirs values must be folder paths; got {package_dirs!r}") from None
        self._ancestors = () if folder is None else (folder, *folder.parents)
        self._cache: dict[str, tuple[str | None, str]] = {}

    def resolve(self, uri: str) -> tuple[str | None, str]:
        """Return ``(absolute path or None, explanation when None)`` for a mesh reference."""
        if uri not in self._cache:
            self._cache[uri] = self._resolve(uri)
        return self._cache[uri]

    def _resolve(self, uri: str) -> tuple[str | None, str]:
        if uri.startswith(_PACKAGE):
            package, _, rest = uri[len(_PACKAGE) :].partition("/")
            candidates = [self._packages[package] / rest] if package in self._packages else []
            for folder in self._ancestors:
                candidates.append(folder / package / rest)
                if folder.name == package:
                    candidates.append(folder / rest)
            hint = "" if package in self._packages else f"; pass package_dirs={{{package!r}: ...}}"
        else:
            if uri.startswith(_FILE):
                text = unquote(uri[len(_FILE) :])
                text = text[len("localhost") :] if text.startswith("localhost/") else text
            elif "://" in uri:
                return None, f"the URI scheme of {uri!r} is not supported"
            else:
                text = uri
            path = Path(text).expanduser()
            candidates = [path] if path.is_absolute() else [folder / path for folder in self._ancestors]
            hint = "" if self._ancestors or path.is_absolute() else "; load the URDF from its file"
        for candidate in candidates:
            if candidate.is_file():
                return str(candidate.resolve()), ""
        looked = ", ".join(str(c) for c in candidates[:4]) + (" ..." if len(candidates) > 4 else "")
        return None, f"mesh {uri!r} not found (looked in: {looked or 'nowhere'}){hint}"


def _pose(origin: Any) -> FloatArray:
    return np.eye(4) if origin is None else np.asarray(origin, dtype=np.float64)


def _rgba(
    material: Any, materials: Mapping[str, Any]
) -> tuple[tuple[float, float, float, float] | None, str | None]:
    if material is None:
        return None, None
    color = material.color
    if color is None and material.name in materials:
        color = materials[material.name].color
    if color is None:
        return None, material.name
    r, g, b, a = (float(x) for x in color.rgba)
    return (r, g, b, a), material.name


def _geometry(
    link: Any,
    element: Any,
    meshes: MeshResolver,
    findings: Findings,
    role: Literal["visual", "collision"],
    rgba: tuple[float, float, float, float] | None = None,
    material: str | None = None,
) -> Visual | None:
    """One ``<visual>`` or ``<collision>`` of a yourdfpy ``Link`` as a :class:`Visual`."""
    geometry = element.geometry
    mesh = uri = None
    kind: VisualKind
    if geometry.box is not None:
        kind, size = "box", geometry.box.size
    elif geometry.cylinder is not None:
        kind, size = "cylinder", [geometry.cylinder.radius, geometry.cylinder.length]
    elif geometry.sphere is not None:
        kind, size = "sphere", [geometry.sphere.radius]
    else:
        kind, uri = "mesh", geometry.mesh.filename
        scale = geometry.mesh.scale
        size = np.ones(3) if scale is None else np.broadcast_to(np.asarray(scale, dtype=np.float64), (3,))
        mesh, problem = meshes.resolve(uri)
        if mesh is None:
            if role == "visual":
                findings.mesh(f"link {link.name!r}: {problem}; it is not drawn")
            else:
                findings.mesh(f"link {link.name!r}: collision {problem}; it is not checked for collisions")
    try:
        return Visual(
            link=link.name,
            kind=kind,
            size=np.asarray(size, dtype=np.float64),
            T_link_visual=_pose(element.origin),
            mesh=mesh,
            mesh_uri=uri,
            rgba=rgba,
            material=material,
        )
    except InputError as exc:
        findings.add(f"link {link.name!r}: a {kind} {role} is ignored: {exc}")
        return None


def visuals_of(
    link: Any, materials: Mapping[str, Any], meshes: MeshResolver, findings: Findings
) -> list[Visual]:
    """The visuals of a yourdfpy ``Link``; problems are recorded in ``findings``."""
    out = []
    for visual in link.visuals:
        rgba, material = _rgba(visual.material, materials)
        shape = _geometry(link, visual, meshes, findings, "visual", rgba, material)
        if shape is not None:
            out.append(shape)
    return out


def collisions_of(link: Any, meshes: MeshResolver, findings: Findings) -> list[Visual]:
    """The collision geometry of a yourdfpy ``Link`` (no colour); problems go to ``findings``.

    Meshes are resolved like those of visuals; one that cannot be found is kept with
    ``mesh=None`` (the link then has no usable geometry of that element) and recorded.
    """
    out = []
    for collision in link.collisions:
        shape = _geometry(link, collision, meshes, findings, "collision")
        if shape is not None:
            out.append(shape)
    return out


def inertial_of(link: Any, findings: Findings) -> Inertial | None:
    """The mass properties of a yourdfpy ``Link``, None when it has none or zero mass."""
    inertial = link.inertial
    if inertial is None or inertial.mass is None or inertial.mass == 0.0:
        return None
    inertia = np.zeros((3, 3)) if inertial.inertia is None else inertial.inertia
    try:
        return Inertial(
            link=link.name, mass=float(inertial.mass), T_link_com=_pose(inertial.origin), inertia=inertia
        )
    except InputError as exc:
        findings.add(f"link {link.name!r}: <inertial> ignored: {exc}")
        return None
