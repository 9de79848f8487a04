"""Reachability and capability maps, computed in-process or at scale on Dask (extra ``scale``).

``import robokin`` does not import this package, and this package imports Dask only when a map
is computed on a cluster::

    from robokin.workspace import reachability_map

    rmap = reachability_map(chain, resolution=0.05, orientations=64)
    rmap.index_at([0.4, 0.0, 0.3])
"""

from ._compute import BRANCH_TIE_RTOL, TILE, CollisionTest, manipulability
from ._errors import MapFormatError, MissingDependencyError
from ._grid import VoxelGrid, approach_orientations, capability_orientations, reach_sphere, so3_grid
from ._map import FORMAT_NAME, FORMAT_VERSION, ReachabilityMap
from ._placement import BasePlacement, best_base_placements
from ._run import (
    LOCAL_CLUSTER_MIN_SOLVES,
    MAP_MAX_RESTARTS,
    MIN_CHUNKS_PER_WORKER,
    TARGETS_PER_CHUNK,
    reachability_map,
)
from ._view import show_map

__all__ = [
    "BRANCH_TIE_RTOL",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "LOCAL_CLUSTER_MIN_SOLVES",
    "MAP_MAX_RESTARTS",
    "MIN_CHUNKS_PER_WORKER",
    "TARGETS_PER_CHUNK",
    "TILE",
    "BasePlacement",
    "CollisionTest",
    "MapFormatError",
    "MissingDependencyError",
    "ReachabilityMap",
    "VoxelGrid",
    "approach_orientations",
    "best_base_placements",
    "capability_orientations",
    "manipulability",
    "reach_sphere",
    "reachability_map",
    "show_map",
    "so3_grid",
]
