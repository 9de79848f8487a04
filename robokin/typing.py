"""Array aliases and option types used across robokin's public signatures."""

from __future__ import annotations

from typing import Literal, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["ArrayLike", "FloatArray", "Frame", "FrameLike", "JacobianFrame", "JacobianFrameLike"]

FloatArray: TypeAlias = NDArray[np.float64]
"""A float64 numpy array; shapes are documented where it is used."""

Frame: TypeAlias = Literal["space", "body"]
"""Which frame a Jacobian or a screw list is expressed in (Modern Robotics §4.1, §5.1)."""

FrameLike: TypeAlias = Frame | str

JacobianFrame: TypeAlias = Literal["space", "body", "world"]
"""Frame of a Jacobian: space (MR §5.1.1), body (§5.1.2), or world-aligned at the tip point.

``"world"`` gives the velocity of the tip (or link) origin and the angular velocity, both in
base axes: roboticstoolbox's ``jacob0`` and pinocchio's ``LOCAL_WORLD_ALIGNED`` (rows swapped).
"""

JacobianFrameLike: TypeAlias = JacobianFrame | str
