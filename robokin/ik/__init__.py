"""Inverse kinematics: the solver interface, result types, registry and the bundled solvers."""

from . import analytic as analytic
from ._base import (
    AnalyticSolver,
    IKBatchResult,
    IKResult,
    IKSolutions,
    IKSolutionsBatch,
    IKSolver,
    IKStep,
    IKTrace,
    NotApplicable,
    UnknownOptionError,
    get_solver,
    pose_errors,
    register_solver,
    registry_version,
    solver_names,
)
from ._dispatch import DEFAULT_NUMERICAL_SOLVER, SolverMatch
from ._newton import NewtonRaphson, newton_raphson
from ._path import LoopClosure, PathResult, loop_closure_error, solve_path
from ._robust import RobustSolver
from ._settings import NewtonSettings, RobustSettings
from ._velocity import joint_velocities, mass_matrix

__all__ = [
    "DEFAULT_NUMERICAL_SOLVER",
    "AnalyticSolver",
    "IKBatchResult",
    "IKResult",
    "IKSolutions",
    "IKSolutionsBatch",
    "IKSolver",
    "IKStep",
    "IKTrace",
    "LoopClosure",
    "NewtonRaphson",
    "NewtonSettings",
    "NotApplicable",
    "PathResult",
    "RobustSettings",
    "RobustSolver",
    "SolverMatch",
    "UnknownOptionError",
    "get_solver",
    "joint_velocities",
    "loop_closure_error",
    "mass_matrix",
    "newton_raphson",
    "pose_errors",
    "register_solver",
    "registry_version",
    "solve_path",
    "solver_names",
]
