"""Closed-form IK solvers, matched to a chain by its screw-axis geometry.

Importing this package registers, in this order (the order ``solver="auto"`` tries them):
``planar-2r``, ``planar-3r``, ``ur-type``, ``stanford-type``, ``puma-type``. Each is chosen from
the directions and points of the joint axes alone (see :mod:`._geometry`), returns every branch
at once (``Chain.ik_all``), and refines its answers by Newton–Raphson when the geometry matches
only within tolerance.

It also registers ``spherical-wrist`` and ``spherical-shoulder`` (any 6R arm with three
intersecting axes at one end), which ``solver="auto"`` takes where none of the above matches (on
approximate geometry for every solution, ``Chain.ik_all``, only: for one solution the numerical
default is faster than the refinement there); the 1-D searches ``search-wrist-pair`` and
``search-shoulder-pair`` (two intersecting axes at one end), which it takes for ``ik_all``
likewise where they recover 64 random poses of the chain; and solvers that ``solver="auto"``
does not try (opt in by name; see ``docs/families.md``): ``free-joint`` (7R arms with one joint
as the free parameter: ``Chain.ik_all(T, free=…)``, ``Chain.self_motion``) and ``sew-angle`` (7R
arms with a spherical shoulder and wrist, the shoulder–elbow–wrist angle as the free parameter:
``free_joint="sew"``).
"""

# isort: off
# Importing registers the solvers; the import order is their priority for solver="auto".
from ._planar import Planar2R, Planar3R
from ._ur import URType
from ._spherical import PumaType, StanfordType
from ._families import SphericalShoulder, SphericalWrist
from ._search import SearchReport, ShoulderPairSearch, WristPairSearch
from ._redundant import FreeJointSolver, SelfMotion, SEWAngleSolver

# isort: on
from .._base import IKSolutionsBatch
from ._geometry import GeometryTolerances
from ._options import OPTION_DEFAULTS, AnalyticSettings, AnalyticTask
from ._solver import ClosedFormSolver

__all__ = [
    "OPTION_DEFAULTS",
    "AnalyticSettings",
    "AnalyticTask",
    "ClosedFormSolver",
    "FreeJointSolver",
    "GeometryTolerances",
    "IKSolutionsBatch",
    "Planar2R",
    "Planar3R",
    "PumaType",
    "SEWAngleSolver",
    "SearchReport",
    "SelfMotion",
    "ShoulderPairSearch",
    "SphericalShoulder",
    "SphericalWrist",
    "StanfordType",
    "URType",
    "WristPairSearch",
]
