"""Decoupled 6R families on general axes: a spherical wrist or a spherical shoulder (IK-Geo).

When three consecutive axes meet in a point, inverse kinematics splits into a position problem
for the other three joints and an orientation problem for the three that meet (Pieper). The
bundled PUMA- and Stanford-type solvers need extra structure in the positioning joints (axes 2
and 3 parallel, or axes 1 and 2 meeting); here the three positioning axes are arbitrary lines,
and the position problem is IK-Geo's subproblem 5 (three circles, up to four roots; Elias & Wen,
"Unified robot inverse kinematics using subproblem decomposition"):

* :class:`SphericalWrist` — axes 4, 5, 6 meet at W. Joints 4–6 do not move W, so
  e^[S₁]θ1 e^[S₂]θ2 e^[S₃]θ3 W = T M⁻¹ W (subproblem 5), then R₄R₅R₆ = (R₁R₂R₃)ᵀ R_T R_Mᵀ
  (subproblem 2 on axis 6's direction, subproblem 1 for θ6).
* :class:`SphericalShoulder` — axes 1, 2, 3 meet at S. Joints 1–3 do not move S, so
  e^[S₄]θ4 e^[S₅]θ5 e^[S₆]θ6 (M T⁻¹ S) = S (subproblem 5), then R₁R₂R₃ = R_T R_Mᵀ (R₄R₅R₆)ᵀ.
  With one joint locked this family solves 7-DOF arms such as the Panda, the xArm7 and the WAM
  (joints 1–3 meet at the shoulder; see :mod:`._redundant`).

Up to 8 solutions, labelled ``("position-i", "wrist-noflip" | "wrist-flip")`` where i numbers
the roots of subproblem 5 in order of their searched angle (the labels are stable for one
target, not along a path: roots are not continued). A double root (a tangency of the circles)
and a free angle (axes aligned) are flagged singular, the free joint taking its reference.

The position step is written once in numpy over the batch (one target is a batch of one), so
the float and array backends of the base class get the same arithmetic.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from ..._chain import Chain
from ...typing import FloatArray
from .._base import NotApplicable, register_solver
from ._frames import Target
from ._geometry import AxisMatcher, IdealAxes
from ._options import AnalyticSettings
from ._solver import ClosedFormSolver, Emit
from ._subproblems import Ops, Vectorised, _cross, rotate, sp1, sp2, three_joint_position

__all__ = ["SphericalShoulder", "SphericalWrist", "orient_three", "rotation_about", "self_test"]

_WRIST = ("wrist-noflip", "wrist-flip")
_BRANCHES = tuple((f"position-{r + 1}", w) for r in range(4) for w in _WRIST)
# Random configurations a new solver must solve at construction (the degenerate-geometry check).
_SELF_TEST = 6


def rotation_about(k: FloatArray, theta: FloatArray) -> FloatArray:
    """``(..., 3, 3)`` R(k, θ) for ``(3,)`` or ``(..., 3)`` unit axes and ``(...)`` angles [rad]."""
    k = np.asarray(k, dtype=np.float64)
    theta = np.asarray(theta, dtype=np.float64)
    c, s = np.cos(theta)[..., None, None], np.sin(theta)[..., None, None]
    kk = np.broadcast_to(k, (*theta.shape, 3))
    hat = np.zeros((*theta.shape, 3, 3))
    hat[..., 0, 1], hat[..., 0, 2], hat[..., 1, 2] = -kk[..., 2], kk[..., 1], -kk[..., 0]
    hat = hat - np.swapaxes(hat, -1, -2)
    out: FloatArray = np.eye(3) + s * hat + (1.0 - c) * (hat @ hat)
    return out


def orient_three(k: FloatArray, R: FloatArray, ref: FloatArray) -> tuple[FloatArray, np.ndarray, np.ndarray]:
    """Three revolute joints on axes through one point: R(k₁, θ1) R(k₂, θ2) R(k₃, θ3) = R.

    Subproblem 2 takes k₃ to R k₃ about k₁, k₂ (two branches); subproblem 1 then gives θ3 from a
    direction normal to k₃. A free θ1 (k₃ aligned with k₁) takes ``ref[0]``.

    Args:
        k: ``(3, 3)`` unit axes.
        R: ``(..., 3, 3)`` rotations.
        ref: ``(..., 3)`` reference angles [rad] for free joints.

    Returns:
        ``(theta (..., 2, 3), ok (..., 2), singular (..., 2))``.
    """
    batch = R.shape[:-2]
    k1, k2, k3 = (np.broadcast_to(k[i], (*batch, 3)) for i in range(3))
    q = np.einsum("...ij,...j->...i", R, k3)
    angles, status = sp2(k1, k2, k3, q)
    t1, t2 = angles[..., 0], angles[..., 1]
    free1 = status[..., 2] & (_tilt(k1, q) <= 1e-12)[..., None]
    t1 = np.where(free1, ref[..., None, 0], t1)
    helper = np.eye(3)[int(np.argmin(np.abs(k[2])))]
    e = helper - (helper @ k[2]) * k[2]
    e = np.broadcast_to(e / np.linalg.norm(e), (*batch, 2, 3))
    target = np.einsum("...ij,...j->...i", R, e[..., 0, :])
    back = rotate(k1[..., None, :], -t1, np.broadcast_to(target[..., None, :], e.shape))
    back = rotate(k2[..., None, :], -t2, back)
    t3, free3 = sp1(np.broadcast_to(k3[..., None, :], e.shape), e, back)
    t3 = np.where(free3, ref[..., None, 2], t3)
    return np.stack((t1, t2, t3), axis=-1), status[..., 0], status[..., 1] | free3


def _tilt(k: FloatArray, q: FloatArray) -> FloatArray:
    """‖k × q‖ (how far q is from the line of k)."""
    out: FloatArray = np.linalg.norm(_cross(k, q), axis=-1)
    return out


def self_test(solver: ClosedFormSolver, samples: int = _SELF_TEST, allowed: int = 1) -> None:
    """Refuse geometry a solver's subproblems degenerate on: solve random poses, find their q.

    Raises:
        NotApplicable: More than ``allowed`` of ``samples`` random configurations are not recovered.
    """
    rng = np.random.default_rng(7)
    q = rng.uniform(-np.pi, np.pi, (samples, solver.chain.dof))
    T = np.asarray(solver.chain.fk(q), dtype=np.float64)
    found = solver._block(T, None)
    missed = 0
    for i in range(samples):
        rows = found.q[i][found.ok[i]]
        gap = np.abs((rows - q[i] + np.pi) % (2.0 * np.pi) - np.pi).max(axis=1) if len(rows) else [np.inf]
        missed += bool(np.min(gap) > 1e-6)
    if missed > allowed:
        raise NotApplicable(
            solver.name,
            f"the subproblems degenerate on these axes ({missed} of {samples} random poses not recovered)",
        )


def _matrices(target: Target) -> tuple[FloatArray, FloatArray]:
    """``(R (N, 3, 3), p (N, 3))`` of the target poses (floats give N = 1)."""
    t = target
    rows = [[t.r00, t.r01, t.r02], [t.r10, t.r11, t.r12], [t.r20, t.r21, t.r22]]
    R = np.moveaxis(np.array(rows, dtype=np.float64).reshape(3, 3, -1), -1, 0)
    p = np.array([t.p0, t.p1, t.p2], dtype=np.float64).reshape(3, -1).T
    return R, p


class _Decoupled(ClosedFormSolver):
    """Three axes meeting in a point at one end, three general axes at the other."""

    branches: ClassVar[tuple[tuple[str, ...], ...]] = _BRANCHES
    depth: ClassVar[int] = 3
    #: 0-based joints of the meeting axes, and of the positioning ones.
    _meeting: ClassVar[tuple[int, int, int]]
    _moving: ClassVar[tuple[int, int, int]]
    _what: ClassVar[str]

    def __init__(
        self, chain: Chain, ideal: IdealAxes, settings: AnalyticSettings, centre: FloatArray
    ) -> None:
        super().__init__(chain, ideal, settings)
        d, p = ideal.directions, ideal.points
        self._k = d.copy()
        self._c = p.copy()
        self._centre = np.asarray(centre, dtype=np.float64)
        self._home = np.asarray(ideal.home, dtype=np.float64)
        self._home_inv = np.linalg.inv(self._home)
        scale = ideal.scale
        # Residual [m²] of subproblem 5's equations under which a root counts (the final check
        # against the true chain decides): well above rounding, far below any real miss.
        self._tol5 = 1e-8 * scale * scale

    @classmethod
    def _build(cls, chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> Any:
        matcher.structure("RRRRRR")
        centre = matcher.intersecting(list(cls._meeting), cls._what)
        a, b, _ = cls._moving
        matcher.not_parallel(a, b, "the positioning axes must not all be parallel")
        solver = cls(chain, matcher.finish(), settings, centre)
        self_test(solver)
        return solver

    @abstractmethod
    def _position(self, R: FloatArray, p: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``(x (N, 3), y (N, 3))``: the point the positioning joints carry, and where it must go."""

    @abstractmethod
    def _orientation(self, R: FloatArray, R_pos: FloatArray) -> FloatArray:
        """``(N, 4, 3, 3)``: the rotation the meeting joints must make, per position root."""

    def _tree(self, ops: Ops, target: Target, ref: Sequence[tuple[Any, Any]], emit: Emit) -> None:
        R, p = _matrices(target)
        n = R.shape[0]
        refs = np.stack([np.broadcast_to(np.arctan2(s, c), (n,)) for c, s in ref], axis=-1)
        x, y = self._position(R, p)
        mv, mt = list(self._moving), list(self._meeting)
        pos, ok_p, sing_p = three_joint_position(self._k[mv], self._c[mv], x, y, self._tol5)
        # (N, 4, 3, 3): rotation of the positioning joints, per root.
        R_pos = rotation_about(self._k[mv[0]], pos[..., 0])
        R_pos = R_pos @ rotation_about(self._k[mv[1]], pos[..., 1])
        R_pos = R_pos @ rotation_about(self._k[mv[2]], pos[..., 2])
        R_or = self._orientation(R[:, None], R_pos)
        ori, ok_o, sing_o = orient_three(self._k[mt], R_or, np.broadcast_to(refs[:, None, mt], (n, 4, 3)))
        leaves = np.empty((n, 4, 2, 6))
        leaves[..., mv] = pos[:, :, None, :]
        leaves[..., mt] = ori
        ok = (ok_p[..., None] & ok_o).reshape(n, 8)
        singular = (sing_p[..., None] | sing_o).reshape(n, 8)
        q = leaves.reshape(n, 8, 6)
        c, s = np.cos(q), np.sin(q)
        if isinstance(ops, Vectorised):
            shape = (2, 2, 2, n)
            values = []
            for j in range(6):
                values += [c[..., j].T.reshape(shape), s[..., j].T.reshape(shape)]
            emit((tuple(values), ok.T.reshape(shape), singular.T.reshape(shape)))
            return
        cs = np.stack((c[0], s[0]), axis=-1).reshape(8, 12).tolist()
        for slot in range(8):
            emit((tuple(cs[slot]), bool(ok[0, slot]), bool(singular[0, slot])))


@register_solver
class SphericalWrist(_Decoupled):
    """6R arms whose last three axes meet in a point, on any first three axes (IK-Geo).

    Covers what the PUMA-type solver leaves out: positioning axes without parallel or
    intersecting pairs (offset shoulders and elbows). Up to 8 solutions.
    """

    name: ClassVar[str] = "spherical-wrist"
    auto: ClassVar[bool] = False  # opt in by name: slower than the families auto picks
    _meeting = (3, 4, 5)
    _moving = (0, 1, 2)
    _what = "the wrist centre"

    @classmethod
    def _match(cls, chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> SphericalWrist:
        solver: SphericalWrist = cls._build(chain, matcher, settings)
        return solver

    def _position(self, R: FloatArray, p: FloatArray) -> tuple[FloatArray, FloatArray]:
        w = self._home_inv[:3, :3] @ self._centre + self._home_inv[:3, 3]  # W in the tip frame
        return np.broadcast_to(self._centre, p.shape), np.einsum("nij,j->ni", R, w) + p

    def _orientation(self, R: FloatArray, R_pos: FloatArray) -> FloatArray:
        out: FloatArray = np.swapaxes(R_pos, -1, -2) @ R @ self._home[:3, :3].T
        return out


@register_solver
class SphericalShoulder(_Decoupled):
    """6R arms whose first three axes meet in a point, on any last three axes (IK-Geo).

    The mirror of :class:`SphericalWrist`: the shoulder point S is fixed by joints 1–3, so
    joints 4–6 must carry M T⁻¹ S back to S. Up to 8 solutions.
    """

    name: ClassVar[str] = "spherical-shoulder"
    auto: ClassVar[bool] = False  # opt in by name: slower than the families auto picks
    _meeting = (0, 1, 2)
    _moving = (3, 4, 5)
    _what = "the shoulder point"

    @classmethod
    def _match(cls, chain: Chain, matcher: AxisMatcher, settings: AnalyticSettings) -> SphericalShoulder:
        solver: SphericalShoulder = cls._build(chain, matcher, settings)
        return solver

    def _position(self, R: FloatArray, p: FloatArray) -> tuple[FloatArray, FloatArray]:
        # M T⁻¹ S with T⁻¹ S = Rᵀ(S − p).
        local = np.einsum("nji,nj->ni", R, self._centre - p)
        x = local @ self._home[:3, :3].T + self._home[:3, 3]
        return x, np.broadcast_to(self._centre, p.shape)

    def _orientation(self, R: FloatArray, R_pos: FloatArray) -> FloatArray:
        out: FloatArray = R @ self._home[:3, :3].T @ np.swapaxes(R_pos, -1, -2)
        return out
