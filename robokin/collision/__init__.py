"""Collision checking of chains against themselves and obstacles, and collision-aware IK.

Needs the optional extra ``robokin[collision]`` (the coal collision library); importing this
package without it raises :class:`CollisionDependencyError`, which names the extra.
"""

from ._errors import CollisionDependencyError, CollisionWarning, SRDFError

try:
    import coal as _coal  # type: ignore[import-untyped]  # noqa: F401
except ImportError as _exc:
    raise CollisionDependencyError("coal") from _exc

from ._checker import CollisionChecker, Distance, DistanceBatch
from ._ik import PathCollision, check_path, collision_free_ik, flag_solutions, ik_all
from ._pairs import never_colliding_pairs
from ._shapes import Obstacle
from ._show import show
from ._srdf import SRDF, DisabledPair, read_srdf, write_srdf

__all__ = [
    "SRDF",
    "CollisionChecker",
    "CollisionDependencyError",
    "CollisionWarning",
    "DisabledPair",
    "Distance",
    "DistanceBatch",
    "Obstacle",
    "PathCollision",
    "SRDFError",
    "check_path",
    "collision_free_ik",
    "flag_solutions",
    "ik_all",
    "never_colliding_pairs",
    "read_srdf",
    "show",
    "write_srdf",
]
