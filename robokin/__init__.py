"""robokin: robot arm kinematics in product-of-exponentials form (Lynch & Park, *Modern Robotics*).

Twists and screws are ordered (ω, v) everywhere; screw lists are ``(n, 6)``, one row per joint.
"""

from typing import TYPE_CHECKING, Any

from . import paths as paths
from . import robots as robots
from ._chain import Chain, Ellipsoid, Ellipsoids, JointType, Mimic
from ._geometry import Inertial, Visual
from ._lie import (
    adjoint,
    nearest_rotation,
    quaternion_to_rotation,
    rotation_to_quaternion,
    rotation_to_rpy,
    rpy_to_rotation,
    se3_exp,
    se3_hat,
    se3_log,
    se3_vee,
    snap_rotation,
    so3_exp,
    so3_hat,
    so3_log,
    so3_vee,
    transform_inverse,
)
from ._threads import get_num_threads, limit_threads, set_num_threads
from .errors import (
    InputError,
    InvalidScrewError,
    MeshWarning,
    MissingDependencyError,
    NonFiniteError,
    NotApplicable,
    NotSE3Error,
    OptionError,
    RobokinError,
    RobokinWarning,
    ShapeError,
    SolverError,
    SolverWarning,
    UnknownNameError,
    UnsupportedJointError,
    URDFError,
    URDFWarning,
    XacroError,
)

if TYPE_CHECKING:
    from ._urdf import URDFJoint, URDFLink, URDFMimic, URDFStructure, urdf_structure

#: Names served by :func:`__getattr__` on first use: the URDF reader stays unimported until a
#: file is read (``robokin robots`` and ``import robokin`` start without it).
_LAZY = frozenset({"URDFJoint", "URDFLink", "URDFMimic", "URDFStructure", "urdf_structure"})


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        from . import _urdf

        value = getattr(_urdf, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'robokin' has no attribute {name!r}")


__version__ = "0.1.0"

__all__ = [
    "Chain",
    "Ellipsoid",
    "Ellipsoids",
    "Inertial",
    "InputError",
    "InvalidScrewError",
    "JointType",
    "MeshWarning",
    "Mimic",
    "MissingDependencyError",
    "NonFiniteError",
    "NotApplicable",
    "NotSE3Error",
    "OptionError",
    "RobokinError",
    "RobokinWarning",
    "ShapeError",
    "SolverError",
    "SolverWarning",
    "URDFError",
    "URDFJoint",
    "URDFLink",
    "URDFMimic",
    "URDFStructure",
    "URDFWarning",
    "UnknownNameError",
    "UnsupportedJointError",
    "Visual",
    "XacroError",
    "__version__",
    "adjoint",
    "get_num_threads",
    "limit_threads",
    "nearest_rotation",
    "quaternion_to_rotation",
    "rotation_to_quaternion",
    "rotation_to_rpy",
    "rpy_to_rotation",
    "se3_exp",
    "se3_hat",
    "se3_log",
    "se3_vee",
    "set_num_threads",
    "snap_rotation",
    "so3_exp",
    "so3_hat",
    "so3_log",
    "so3_vee",
    "transform_inverse",
    "urdf_structure",
]
