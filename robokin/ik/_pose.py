"""Pose errors of the IK layer: what every result reports.

:func:`pose_errors` — tip position error [m] and orientation error angle [rad] of
``(..., 4, 4)`` poses against targets. It runs the compiled :mod:`robokin._kernels._so3`, the
one implementation of the pose gap that the numerical solvers' kernels measure in their loops,
so a result's reported errors are computed exactly as the solver's own success test. The angle
is θ = atan2(sin θ, cos θ) from the antisymmetric part and the trace of R_d Rᵀ: accurate at
every angle and free of the division by sin θ that a full logarithm needs.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..typing import FloatArray

__all__ = ["pose_errors"]

_KERNEL: Any = None


def pose_errors(T_base_tip: FloatArray, T_base_target: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Position error [m] and orientation error [rad] between achieved and target poses.

    Args:
        T_base_tip: ``(..., 4, 4)`` achieved poses.
        T_base_target: ``(..., 4, 4)`` target poses.

    Returns:
        ``(position_error, orientation_error)``, each of the batch shape: the distance between the
        tip origins and the angle of the rotation R_target Rᵀ (a numpy float each for one pose).
    """
    global _KERNEL
    if _KERNEL is None:
        from .._kernels._so3 import pose_errors_batch  # numba is loaded on first use only

        _KERNEL = pose_errors_batch
    tip = np.asarray(T_base_tip, dtype=np.float64)
    target = np.asarray(T_base_target, dtype=np.float64)
    shape = np.broadcast_shapes(tip.shape, target.shape)[:-2]
    if tip.shape[:-2] != shape:
        tip = np.broadcast_to(tip, (*shape, 4, 4))
    if target.shape[:-2] != shape:
        target = np.broadcast_to(target, (*shape, 4, 4))
    count = int(np.prod(shape))
    position = np.empty(count)
    angle = np.empty(count)
    _KERNEL(
        np.ascontiguousarray(tip).reshape(count, 4, 4),
        np.ascontiguousarray(target).reshape(count, 4, 4),
        position,
        angle,
    )
    if not shape:
        return position[0], angle[0]
    return position.reshape(shape), angle.reshape(shape)
