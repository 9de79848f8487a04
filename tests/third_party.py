"""Third-party robot descriptions from the PyPI package ``example-robot-data`` (a test dependency).

The package installs its files under ``<site-packages>/cmeel.prefix/share/example-robot-data``;
``package://example-robot-data/...`` mesh references resolve against that folder's parent.
:func:`erd_path` skips the calling test when the package is not installed (the minimal-install
run), so that tests of vendor files say why they did not run instead of failing.
"""

from __future__ import annotations

import sysconfig
from dataclasses import dataclass
from pathlib import Path

import pytest

__all__ = ["ERD_ARMS", "ErdArm", "erd_arm", "erd_package_dirs", "erd_path", "erd_root"]


def erd_root() -> Path | None:
    """The ``example-robot-data`` share folder, or None when the package is not installed."""
    for key in ("purelib", "platlib"):
        root = Path(sysconfig.get_paths()[key]) / "cmeel.prefix" / "share" / "example-robot-data"
        if root.is_dir():
            return root
    return None


def erd_path(relative: str) -> Path:
    """Absolute path of a file below ``example-robot-data/robots``; skips the test when absent."""
    root = erd_root()
    if root is None:
        pytest.skip("example-robot-data is not installed (pip install example-robot-data)")
    path = root / "robots" / relative
    if not path.exists():
        pytest.skip(f"example-robot-data has no {relative}")
    return path


def erd_package_dirs() -> dict[str, str]:
    """``package_dirs`` that resolve ``package://example-robot-data/...`` references."""
    root = erd_root()
    return {} if root is None else {"example-robot-data": str(root)}


@dataclass(frozen=True)
class ErdArm:
    """An arm of example-robot-data: its URDF (relative to ``robots/``), base and tip links, SRDF."""

    urdf: str
    base: str | None
    tip: str
    srdf: str | None = None


# Arms with 6 or 7 joints between base and tip (and the small ones used for contracts).
ERD_ARMS: dict[str, ErdArm] = {
    "ur3": ErdArm("ur_description/urdf/ur3_robot.urdf", "base_link", "tool0"),
    "ur5": ErdArm("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0", "ur_description/srdf/ur5.srdf"),
    "ur10": ErdArm("ur_description/urdf/ur10_robot.urdf", "base_link", "tool0"),
    "panda": ErdArm(
        "panda_description/urdf/panda.urdf", "panda_link0", "panda_link8", "panda_description/srdf/panda.srdf"
    ),
    "xarm7": ErdArm("xarm_description/urdf/xarm7.urdf", None, "link_eef", "xarm_description/srdf/xarm7.srdf"),
    "z1": ErdArm("z1_description/urdf/z1.urdf", None, "gripperMover", "z1_description/srdf/z1.srdf"),
    "so100": ErdArm("so_arm_description/urdf/so100.urdf", None, "jaw"),
    "twodof": ErdArm("asr_twodof_description/urdf/TwoDofs.urdf", None, "Tip"),
}


def erd_arm(name: str) -> ErdArm:
    """The arm ``name`` of :data:`ERD_ARMS`, its files checked (skips the test when absent)."""
    arm = ERD_ARMS[name]
    erd_path(arm.urdf)
    if arm.srdf is not None:
        erd_path(arm.srdf)
    return arm
