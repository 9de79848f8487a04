"""robokin: robot arm kinematics in product-of-exponentials form (Lynch & Park, *Modern Robotics*).

Twists and screws are ordered (ω, v) everywhere; screw lists are ``(n, 6)``, one row per joint.
"""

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
from ._urdf import URDFJoint, URDFLink, URDFMimic, URDFStructure, urdf_structure
from .errors import (
    InputError,
    InvalidScrewError,
    MeshWarning,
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
    "nearest_rotation",
    "quaternion_to_rotation",
    "rotation_to_quaternion",
    "rotation_to_rpy",
    "rpy_to_rotation",
    "se3_exp",
    "se3_hat",
    "se3_log",
    "se3_vee",
    "snap_rotation",
    "so3_exp",
    "so3_hat",
    "so3_log",
    "so3_vee",
    "transform_inverse",
    "urdf_structure",
]
