"""The frozen description of one damped least-squares IK problem, packed for its compiled kernel.

:class:`LMProblem` holds everything the Levenberg–Marquardt iteration of the robust solver needs
besides the targets: the chain's product-of-exponentials model of the tip (mimic joints and the
tip's tool frame folded in), which task rows are constrained and how they are scaled, the
tolerances, the damping and step limits, the joint-space layer (limits, wrapping, sampling), the
restart budget and the null-space objective. :attr:`LMProblem.kernel` packs it into the flat
arrays of :mod:`robokin._kernels._lm`, the one implementation of the iteration, which
:class:`~robokin.ik.RobustSolver` calls for one target and for batches alike.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._chain import Chain
from ..typing import FloatArray
from ._joints import JointSpace
from ._settings import Secondary
from ._tolerances import (
    FAR_REFERENCE,
    PROGRESS,
    REFINE_STEP,
    SINGULAR_RATIO,
    SMALL_ANGLE,
    TINY_SIN,
)

__all__ = ["KernelArrays", "LMProblem", "TipModel"]


@dataclass(frozen=True, eq=False)
class TipModel:
    """The chain's tip as the kernel evaluates it (all arrays read-only).

    Attributes:
        frames: ``(k + 2, 4, 4)``: G₁, the tip link's frame in the running frame after joint k,
            then the steps K₁…Kₖ of the product of exponentials (k moving joints up to the tip).
        revolute: ``(k,)`` True for revolute joints.
        pitch: ``(k,)`` screw pitch of each joint [m/rad].
        mimic: ``(k, n + 1)``: the moving joints' values A θ + b as ``[A | b]``.
        mapped: Whether ``mimic`` is used (mimic joints, or a tip short of the last joint).
    """

    frames: FloatArray
    revolute: Any
    pitch: FloatArray
    mimic: FloatArray
    mapped: bool

    @classmethod
    def of(cls, chain: Chain) -> TipModel:
        """The tip model of ``chain``: its :attr:`~robokin.Chain.poe_model`, tip placement and mimic map."""
        model = chain.poe_model
        k, local = chain.frame_placement()
        n = chain.dof
        frames = np.empty((k + 2, 4, 4))
        frames[0] = model.first_frame
        frames[1] = local
        frames[2:] = model.steps[:k]
        mimic_map = chain.mimic_map
        mimic = np.zeros((k, n + 1))
        if mimic_map is None:
            mimic[:, :n] = np.eye(k, n)
        else:
            mimic[:, :n] = mimic_map[0][:k]
            mimic[:, n] = mimic_map[1][:k]
        mapped = mimic_map is not None or k < model.dof
        arrays = (frames, np.array(model.revolute[:k], dtype=np.bool_), np.array(model.pitch[:k]), mimic)
        for array in arrays:
            array.setflags(write=False)
        return cls(frames=arrays[0], revolute=arrays[1], pitch=arrays[2], mimic=arrays[3], mapped=mapped)


@dataclass(frozen=True, eq=False)
class KernelArrays:
    """The problem packed for :mod:`robokin._kernels._lm` (see its module docstring)."""

    frames: FloatArray
    revolute: Any
    pitch: FloatArray
    mimic: FloatArray
    joints: FloatArray
    params: FloatArray

    def args(self) -> tuple[Any, ...]:
        """The leading arguments of every kernel entry point."""
        return (self.frames, self.revolute, self.pitch, self.mimic, self.joints, self.params)


@dataclass(frozen=True, eq=False)
class LMProblem:
    """One prepared damped least-squares problem (see the module docstring).

    Attributes:
        tip: The chain's tip model.
        joints: The chain's joint-space layer under this problem's limits policy.
        mask: ``(6,)`` bool over the error twist rows (ωx, ωy, ωz, vx, vy, vz).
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

    tip: TipModel
    joints: JointSpace
    mask: Any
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

    @functools.cached_property
    def kernel(self) -> KernelArrays:
        """The flat arrays of the compiled kernel (built once)."""
        from .._kernels import _lm as lm  # numba is loaded on first use only

        plan = self.joints
        n = plan.n
        joints = np.zeros((lm.J_ROWS, n))
        joints[lm.J_LOWER] = plan.lower
        joints[lm.J_UPPER] = plan.upper
        joints[lm.J_WRAP_LOW] = plan.wrap_low
        joints[lm.J_WRAP_HIGH] = plan.wrap_high
        joints[lm.J_INNER_LOW] = plan.inner_low_array
        joints[lm.J_INNER_HIGH] = plan.inner_high_array
        joints[lm.J_WEIGHT] = 1.0 if self.weights is None else self.weights
        joints[lm.J_REST] = 0.0 if self.reference is None else self.reference
        joints[lm.J_CENTRE] = plan.centre
        joints[lm.J_MULTI, plan.multi_turn] = 1.0
        params = np.zeros(lm.P_SIZE)
        if plan.huge:
            joints[lm.J_HUGE, plan.huge] = 1.0
            joints[lm.J_AIM : lm.J_AIM + 3, plan.huge] = plan.aim.T
            params[lm.P_HOME : lm.P_HOME + 3] = plan.home_tip
            params[lm.P_HUGE] = 1.0
        params[lm.P_INV_LENGTH] = self.inv_length
        params[lm.P_TOL_P] = self.position_tolerance
        params[lm.P_TOL_W] = self.orientation_tolerance
        params[lm.P_DAMPING] = self.damping
        params[lm.P_MIN_DAMPING] = self.min_damping
        params[lm.P_MAX_STEP] = self.max_step
        params[lm.P_MAX_ITERATIONS] = self.max_iterations
        params[lm.P_STALL] = self.stall_iterations
        params[lm.P_MAX_RESTARTS] = self.max_restarts
        params[lm.P_LIMITED] = float(plan.limited)
        params[lm.P_SECONDARY] = float(self.secondary is not None and self.weights is not None)
        params[lm.P_MIMIC] = float(self.tip.mapped)
        params[lm.P_MASK : lm.P_MASK + 6] = np.asarray(self.mask, dtype=np.float64)
        params[lm.P_PROGRESS] = PROGRESS
        params[lm.P_REFINE_STEP] = REFINE_STEP
        params[lm.P_FAR] = FAR_REFERENCE
        params[lm.P_SINGULAR] = SINGULAR_RATIO
        params[lm.P_SMALL_ANGLE] = SMALL_ANGLE
        params[lm.P_TINY_SIN] = TINY_SIN
        for array in (joints, params):
            array.setflags(write=False)
        tip = self.tip
        return KernelArrays(tip.frames, tip.revolute, tip.pitch, tip.mimic, joints, params)
