"""robokin: robot arm kinematics in product-of-exponentials form (Lynch & Park, *Modern Robotics*).

Twists and screws are ordered (ω, v) everywhere; screw lists are ``(n, 6)``, one row per joint.
"""

from . import robots as robots
from ._chain import Chain, JointType, Mimic
from ._geometry import Inertial, Visual
from ._lie import (
    adjoint,
    se3_exp,
    se3_hat,
    se3_log,
    se3_vee,
    so3_exp,
    so3_hat,
    so3_log,
    so3_vee,
    transform_inverse,
)
from .errors import (
    InputError,
    InvalidScrewError,
    MeshWarning,
    NonFiniteError,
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
    "Inertial",
    "InputError",
    "InvalidScrewError",
    "JointType",
    "MeshWarning",
    "Mimic",
    "NonFiniteError",
    "NotSE3Error",
    "OptionError",
    "RobokinError",
    "RobokinWarning",
    "ShapeError",
    "SolverError",
    "SolverWarning",
    "URDFError",
    "URDFWarning",
    "UnknownNameError",
    "UnsupportedJointError",
    "Visual",
    "XacroError",
    "__version__",
    "adjoint",
    "se3_exp",
    "se3_hat",
    "se3_log",
    "se3_vee",
    "so3_exp",
    "so3_hat",
    "so3_log",
    "so3_vee",
    "transform_inverse",
]
