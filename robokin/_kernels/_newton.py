"""The book's Newton–Raphson IK iteration (MR §6.2), compiled: the only implementation of it.

Body form (MR p. 228): [Vb] = log(T_sb⁻¹(θⁱ) T_sd); stop if ‖ωb‖ ≤ εω and ‖vb‖ ≤ εv, else
θⁱ⁺¹ = θⁱ + Jb†(θⁱ) Vb. Space form (MR p. 229): Vs = Ad_{T_sb(θⁱ)} Vb with the space Jacobian Js.
J† is the Moore–Penrose pseudoinverse (:func:`robokin._kernels._linalg.pseudo_inverse`, with
numpy's rank rule: singular values ≤ 10⁻¹⁵ σ_max count as zero); twists are ordered (ω, v). No
damping, no step limit, no wrapping, no limits: exactly the book's algorithm (see
:mod:`robokin.ik._newton`).

The chain is passed as the tip model of :class:`robokin.ik._problem.TipModel` (the leading
arguments of :mod:`robokin._kernels._lm`); ``params`` only needs its ``P_MIMIC`` entry.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ._jit import jit
from ._linalg import PINV_RCOND, pseudo_inverse
from ._lm import _pose_jacobian
from ._poe import space_to_body
from ._so3 import error_twist

Floats = NDArray[np.float64]
Bools = NDArray[np.bool_]

__all__ = ["newton_raphson"]


@jit
def newton_raphson(
    frames: Floats,
    revolute: Bools,
    pitch: Floats,
    mimic: Floats,
    params: Floats,
    target: Floats,
    q0: Floats,
    body: bool,
    eps_omega: float,
    eps_v: float,
    max_iterations: int,
    record: bool,
    qs: Floats,
    poses: Floats,
    twists: Floats,
) -> tuple[int, bool]:
    """Run the iteration from ``q0``; iterate i is written to row i (row 0 when not ``record``).

    Args:
        frames: ``(k + 2, 4, 4)`` G₁, the tool frame, K₁…Kₖ of the tip model.
        revolute: ``(k,)`` True for revolute joints.
        pitch: ``(k,)`` screw pitches [m/rad].
        mimic: ``(k, n + 1)`` the map [A | b] from the variables to the moving joints.
        params: ``(P_SIZE,)`` of :mod:`robokin._kernels._lm` (only ``P_MIMIC`` is read).
        target: ``(4, 4)`` T_sd.
        q0: ``(n,)`` θ⁰ [rad or m].
        body: Body form (else space form).
        eps_omega: εω [rad].
        eps_v: εv [m].
        max_iterations: Maximum number of updates.
        record: Keep every iterate (``qs``, ``poses``, ``twists`` then have max_iterations + 1
            rows), else only the last one (one row).
        qs: ``(rows, n)`` θⁱ (written).
        poses: ``(rows, 4, 4)`` T_sb(θⁱ) (written).
        twists: ``(rows, 6)`` the error twists (written).

    Returns:
        ``(i, converged)``: the number of updates performed and whether the test was met.
    """
    n = q0.shape[0]
    k = revolute.shape[0]
    qi = np.empty(k)
    raw = np.empty((4, 4))
    js_raw = np.empty((6, k))
    jac = np.empty((6, n))
    pinv = np.empty((n, 6))
    q = np.empty(n)
    for c in range(n):
        q[c] = q0[c]
    i = 0
    while True:
        row = i if record else 0
        T = poses[row]
        _pose_jacobian(frames, revolute, pitch, mimic, params, q, qi, raw, T, js_raw, jac)
        twist = twists[row]
        error_twist(T, target, body, twist)
        for c in range(n):
            qs[row, c] = q[c]
        w_norm = math.sqrt(twist[0] * twist[0] + twist[1] * twist[1] + twist[2] * twist[2])
        v_norm = math.sqrt(twist[3] * twist[3] + twist[4] * twist[4] + twist[5] * twist[5])
        converged = w_norm <= eps_omega and v_norm <= eps_v
        if converged or i >= max_iterations:
            return i, converged
        if body:
            space_to_body(T, jac)
        pseudo_inverse(jac, PINV_RCOND, pinv)
        for c in range(n):
            acc = 0.0
            for r in range(6):
                acc += pinv[c, r] * twist[r]
            q[c] = q[c] + acc
        i += 1
