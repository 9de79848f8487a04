"""Product-of-exponentials constants of a chain; their evaluation is compiled (numba kernels).

The space-form product of exponentials (MR eq. 4.14)

    T(θ) = e^[S₁]θ₁ ⋯ e^[Sₘ]θₘ M

is evaluated in a factored form. For every joint pick a constant frame Gₖ whose z-axis is the
screw axis and whose origin lies on it; then e^[Sₖ]θₖ = Gₖ Z(θₖ) Gₖ⁻¹, where Z(θ) is a screw
motion along z (rotation θ with translation hθ for a revolute joint of pitch h, translation θ for
a prismatic joint). With Kₖ = Gₖ⁻¹Gₖ₊₁ (and Gₘ₊₁ = M),

    T(θ) = G₁ Z(θ₁) K₁ Z(θ₂) K₂ ⋯ Z(θₘ) Kₘ.

All of Gₖ, Kₖ are precomputed here (:class:`PoEModel`). The running product
Rₖ = G₁ Z(θ₁)K₁ ⋯ Z(θₖ)Kₖ is the current frame of joint k + 1 (z along its axis), which gives the
space Jacobian column of that joint directly (MR eq. 5.11: ωₛ = axis, vₛ = −ωₛ × point + h ωₛ);
every other link frame is some Rₖ times a constant. The sweep itself is
:mod:`robokin._kernels._poe`, the one implementation, loaded on the first evaluation (so that
``import robokin`` does not load numba).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .typing import FloatArray

# Pitches smaller than this [m/rad] are rounding noise of a pure rotation and treated as zero.
_ZERO_PITCH = 1e-12
# Up to this many joints the chain also carries the dense factor map ``coefficients`` (its size
# grows as m²), which the closed-form solvers' verification uses for stacked products.
_DENSE_LIMIT = 32


def axis_frame(screw: FloatArray) -> tuple[FloatArray, float]:
    """A frame G with z along the screw axis and origin on it, and the screw's pitch.

    Args:
        screw: ``(6,)`` unit screw (ω, v), revolute (‖ω‖ = 1) or prismatic (ω = 0, ‖v‖ = 1).

    Returns:
        ``(G, h)``: ``(4, 4)`` frame and pitch h = ω·v [m/rad] (0 for prismatic joints).
    """
    w, v = screw[:3], screw[3:]
    if np.linalg.norm(w) > 0.5:
        z = w
        origin = np.cross(w, v)  # foot of the perpendicular from the base origin to the axis
        pitch = float(w @ v)
        if abs(pitch) < _ZERO_PITCH:
            pitch = 0.0
    else:
        z = v
        origin = np.zeros(3)
        pitch = 0.0
    helper = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = helper - (helper @ z) * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    g = np.eye(4)
    g[:3, 0], g[:3, 1], g[:3, 2], g[:3, 3] = x, y, z, origin
    return g, pitch


def _inverse(t: FloatArray) -> FloatArray:
    out = np.eye(4)
    out[:3, :3] = t[:3, :3].T
    out[:3, 3] = -t[:3, :3].T @ t[:3, 3]
    return out


def _readonly(array: FloatArray) -> FloatArray:
    array.setflags(write=False)
    return array


_IDENTITY = _readonly(np.eye(4))


_POE: Any = None


def kernels() -> Any:
    """The compiled kernel module :mod:`robokin._kernels._poe` (imports numba on first use)."""
    global _POE
    if _POE is None:
        from ._kernels import _poe

        _POE = _poe
    return _POE


@dataclass(frozen=True, eq=False)
class PoEModel:
    """Precomputed constants of a chain of m moving joints (all arrays read-only).

    The compiled kernels of :mod:`robokin._kernels._poe` take ``(first_frame, steps, revolute,
    pitch)`` (or ``packed``, the same constants in one array) and the m joint values.

    Attributes:
        revolute: ``(m,)`` bool, True for revolute joints.
        pitch: ``(m,)`` screw pitch of each revolute joint [m/rad].
        first_frame: ``(4, 4)`` G₁, the home frame of joint 1.
        axis_frames: ``(m + 1, 4, 4)`` home frames G₁…Gₘ of the joints, then M.
        steps: ``(m, 4, 4)`` Kₖ = Gₖ⁻¹Gₖ₊₁ with Gₘ₊₁ = M.
        packed: ``(m + 1, 4, 4)`` G₁, then each Kₖ with its bottom row replaced by
            (revolute, pitch, 0, 1): the kernels' one-array form of the constants.
        coefficients: ``(3m + 1, 16m)`` maps (cos θ, sin θ, θ, 1) to the flattened factors
            Aₖ(θ) = Z(θₖ)Kₖ (A₁ with G₁ folded in), for chains of at most ``_DENSE_LIMIT`` joints;
            else ``(0, 0)``. Row j·m + k (j < 3) and the last row feed the 16 columns of joint k.
    """

    revolute: NDArray[np.bool_]
    pitch: FloatArray
    first_frame: FloatArray
    axis_frames: FloatArray
    steps: FloatArray
    packed: FloatArray
    coefficients: FloatArray

    @classmethod
    def build(cls, screws_space: FloatArray, home: FloatArray) -> PoEModel:
        """Precompute the factored form of ``T(θ) = e^[S₁]θ₁ ⋯ e^[Sₘ]θₘ M``.

        Args:
            screws_space: ``(m, 6)`` unit space screws (ω, v), m ≥ 1.
            home: ``(4, 4)`` home pose M of the tip.
        """
        m = screws_space.shape[0]
        frames = []
        pitch = np.zeros(m)
        revolute = np.zeros(m, dtype=bool)
        for k, screw in enumerate(screws_space):
            g, h = axis_frame(screw)
            frames.append(g)
            pitch[k] = h
            revolute[k] = np.linalg.norm(screw[:3]) > 0.5
        frames.append(home)
        steps = np.stack([_inverse(frames[k]) @ frames[k + 1] for k in range(m)])
        steps[:, 3] = (0.0, 0.0, 0.0, 1.0)
        packed = np.concatenate((frames[0][None], steps))
        packed[1:, 3, 0] = revolute
        packed[1:, 3, 1] = pitch

        if m <= _DENSE_LIMIT:
            # Z(θ) = Z0 + cos θ·Zc + sin θ·Zs + θ·Zh for each joint.
            coefficients = np.zeros((3 * m + 1, 16 * m))
            for k in range(m):
                z0, zc, zs, zh = (np.zeros((4, 4)) for _ in range(4))
                if revolute[k]:
                    z0[2, 2] = z0[3, 3] = 1.0
                    zc[0, 0] = zc[1, 1] = 1.0
                    zs[1, 0], zs[0, 1] = 1.0, -1.0
                    zh[2, 3] = pitch[k]
                else:
                    z0[:] = np.eye(4)
                    zh[2, 3] = 1.0
                left = frames[0] if k == 0 else np.eye(4)  # fold G₁ into A₁
                cols = slice(16 * k, 16 * (k + 1))
                for row, z in zip((k, m + k, 2 * m + k, 3 * m), (zc, zs, zh, z0), strict=True):
                    coefficients[row, cols] = (left @ z @ steps[k]).ravel()
        else:
            coefficients = np.zeros((0, 0))
        axis_frames = np.stack(frames)
        for array in (revolute, pitch, axis_frames, steps, packed, coefficients):
            array.setflags(write=False)
        return cls(
            revolute=revolute,
            pitch=pitch,
            first_frame=axis_frames[0],
            axis_frames=axis_frames,
            steps=steps,
            packed=packed,
            coefficients=coefficients,
        )

    @property
    def dof(self) -> int:
        """Number m of moving joints."""
        return int(self.revolute.shape[0])

    def factors(self, q: FloatArray) -> FloatArray:
        """``(m, 4, 4)`` A₁ = G₁Z(θ₁)K₁ and Aₖ = Z(θₖ)Kₖ (k > 1) of ``(m,)`` joint values."""
        out = np.empty((self.dof, 4, 4))
        kernels().packed_factors(self.packed, _plain(q), out)
        return out

    def tip_batch(self, q: FloatArray) -> FloatArray:
        """Tip poses ``(3, 4, N)`` (rows of [R | p]) of joint values ``(m, N)``."""
        out = np.empty((q.shape[1], 4, 4))
        kernels().packed_frame_pose_batch(self.packed, _plain(q.T), self.dof, _IDENTITY, out)
        return np.ascontiguousarray(out[:, :3].transpose(1, 2, 0))

    def jacobian_batch(self, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Tip poses ``(3, 4, N)`` and space Jacobians ``(6, m, N)`` of joint values ``(m, N)``."""
        n, m = q.shape[1], self.dof
        t = np.empty((n, 4, 4))
        jac = np.empty((n, 6, m))
        kernels().packed_frame_jacobian_batch(self.packed, _plain(q.T), m, _IDENTITY, 0, t, jac)
        return np.ascontiguousarray(t[:, :3].transpose(1, 2, 0)), np.ascontiguousarray(jac.transpose(1, 2, 0))


def _plain(q: FloatArray) -> FloatArray:
    """``q`` as a writable C-contiguous float64 array (the one layout the kernels are compiled for)."""
    if q.flags.c_contiguous and q.flags.writeable and q.dtype == np.float64:
        return q
    return np.array(q, dtype=np.float64, order="C")
