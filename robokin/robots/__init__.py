"""The robot models bundled with robokin, loadable by name.

>>> import robokin.robots
>>> robokin.robots.names()
('panda', 'planar2r', 'planar3r', 'puma560', 'stanford', 'ur5', 'wam')
>>> chain = robokin.robots.load("ur5")

Each model is a URDF written from published parameters (its header comment cites them), with
root link ``base_link`` and tip ``tool0``. In an installed wheel the files live in the package
folder ``robokin/_robots``; in a source checkout, in the repository's top-level ``robots/``.
"""

from __future__ import annotations

import functools
import importlib.resources
import os
import threading
from collections.abc import Mapping, Sequence
from pathlib import Path

from .._chain import Chain
from ..errors import InputError, RobokinError, UnknownNameError

__all__ = ["load", "names", "path"]


def _locate(candidates: Sequence[Path]) -> Path:
    """The first candidate folder that holds ``.urdf`` files.

    Raises:
        RobokinError: None of them does.
    """
    for folder in candidates:
        if folder.is_dir() and any(folder.glob("*.urdf")):
            return folder
    looked = ", ".join(str(c) for c in candidates)
    raise RobokinError(
        f"the bundled robot files were not found (looked in: {looked}); the robokin installation "
        "is incomplete, reinstall it"
    )


@functools.cache
def _folder() -> Path:
    package = Path(__file__).resolve().parents[1]
    candidates = []
    installed = importlib.resources.files("robokin") / "_robots"
    if isinstance(installed, Path):
        candidates.append(installed)
    candidates.append(package.parent / "robots")  # source checkout or editable install
    return _locate(candidates)


@functools.cache
def names() -> tuple[str, ...]:
    """Names of the bundled robots, sorted."""
    return tuple(sorted(p.stem for p in _folder().glob("*.urdf")))


def path(name: str) -> Path:
    """Absolute path of the URDF file of a bundled robot.

    Raises:
        UnknownNameError: ``name`` is not one of :func:`names`.
    """
    if name not in names():
        raise UnknownNameError("robot", str(name), names())
    return _folder() / f"{name}.urdf"


def load(
    name: str,
    base: str | None = None,
    tip: str | None = None,
    *,
    package_dirs: Mapping[str, str | os.PathLike[str]] | None = None,
    collision_from_visual: bool = False,
) -> Chain:
    """Load a bundled robot as a chain (by default ``base_link`` → ``tool0``).

    Chains are immutable, so repeated loads with the same arguments return the same object.

    Args:
        name: One of :func:`names`, e.g. ``"puma560"``.
        base: Base link (default: the root, ``base_link``).
        tip: Tip link (default: ``tool0``).
        package_dirs: As for :meth:`robokin.Chain.from_urdf`.
        collision_from_visual: As for :meth:`robokin.Chain.from_urdf`. The bundled files have
            no ``<collision>`` elements, so their chains have collision geometry only with
            ``True`` (their visuals are simple boxes, cylinders and spheres).

    Raises:
        UnknownNameError: ``name`` is not a bundled robot, or ``base``/``tip`` not one of its links.
        InputError: ``collision_from_visual`` is not a bool.
    """
    file = path(name)
    if not isinstance(collision_from_visual, bool):
        raise InputError(f"collision_from_visual must be True or False; got {collision_from_visual!r}")
    if package_dirs is not None:
        return Chain.from_urdf(
            file, base, tip, package_dirs=package_dirs, collision_from_visual=collision_from_visual
        )
    return _load_cached(file, base, tip, collision_from_visual)


_LOADED: dict[tuple[Path, str | None, str | None, object], Chain] = {}
_LOADED_LOCK = threading.Lock()


def _load_cached(file: Path, base: str | None, tip: str | None, collision_from_visual: bool) -> Chain:
    # A lock, not functools.lru_cache: concurrent first loads must return one and the same chain.
    key = (file, base, tip, collision_from_visual)
    with _LOADED_LOCK:
        chain = _LOADED.get(key)
        if chain is None:
            chain = Chain.from_urdf(file, base, tip, collision_from_visual=collision_from_visual)
            _LOADED[key] = chain
    return chain
