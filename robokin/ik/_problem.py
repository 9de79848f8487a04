"""The frozen description of one damped least-squares IK problem, shared by its drivers.

:class:`LMProblem` holds everything the Levenberg–Marquardt iteration of the robust solver needs
besides the chain and the targets: which task rows are constrained and how they are scaled, the
tolerances, the damping and step limits, the joint-space layer (limits, wrapping, sampling), the
restart budget and the null-space objective. The single-target driver
(:meth:`RobustSolver.solve <robokin.ik.RobustSolver.solve>`) and the vectorised batch driver
(:class:`~robokin.ik._robust_batch.BatchRun`) both read it; neither reads the other's state.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from ..typing import FloatArray
from ._joints import JointSpace
from ._settings import Secondary

__all__ = ["LMProblem"]


@dataclass(frozen=True, eq=False)
class LMProblem:
    """One prepared damped least-squares problem (see the module docstring).

    Attributes:
        joints: The chain's joint-space layer under this problem's limits policy.
        mask: ``(6,)`` bool over the error twist rows (ωx, ωy, ωz, vx, vy, vz).
        rows: Indices of the constrained rows.
        full: Whether all six rows are constrained.
        row_scale: ``(m,)`` scale of the constrained rows: 1 for ω, 1/L for position.
        inv_length: 1/L [1/m].
        position_tolerance: Success threshold on the constrained position error [m].
        orientation_tolerance: Success threshold on the constrained rotation error [rad].
        damping: w of λ = w·E + λ_min.
        min_damping: λ_min.
        max_step: Largest change of any joint per iteration [rad or m].
        max_iterations: Iteration cap of one attempt.
        max_restarts: Random restarts per target.
        stall_iterations: Iterations without progress before an attempt is abandoned.
        timeout: Wall-clock budget [s], or None.
        seed: Seed of the restart generator.
        secondary: Null-space objective, or None.
        weights: ``(n,)`` diagonal W of the objective ½(θ − r)ᵀW(θ − r), or None.
        reference: ``(n,)`` its reference r, or None.
    """

    joints: JointSpace
    mask: Any
    rows: Any
    full: bool
    row_scale: FloatArray
    inv_length: float
    position_tolerance: float
    orientation_tolerance: float
    damping: float
    min_damping: float
    max_step: float
    max_iterations: int
    max_restarts: int
    stall_iterations: int
    timeout: float | None
    seed: int
    secondary: Secondary | None
    weights: FloatArray | None
    reference: FloatArray | None

    def for_tracking(self, max_joint_step: float) -> LMProblem:
        """A copy for warm-started path tracking: no wrapping, no restarts, steps ≤ ``max_joint_step``."""
        return dataclasses.replace(
            self,
            joints=self.joints.without_wrapping(),
            max_restarts=0,
            max_step=min(self.max_step, max_joint_step),
        )
