"""The joint-space layer of the IK solvers: wrapping, 2π-aware distances, sampling, limits.

One home for what every solver does with joint values:

* :func:`periodic_joints` — which variables a 2π shift leaves every frame unchanged
  (``Chain.periodic``); only these are ever wrapped or compared modulo 2π;
* :func:`wrap_difference`, :func:`joint_difference`, :func:`same_solution` — differences and the
  "same solution" test modulo 2π;
* :class:`JointSpace` — everything above prepared once per chain and limits policy, plus the
  wrap windows and the sampling box of random restarts (including prismatic joints whose range
  dwarfs the arm, sampled around where the target needs them). Its arrays are what the compiled
  kernel of the robust solver (:mod:`robokin._kernels._lm`) wraps, clamps and relabels with;
  the methods here serve the Python side (seeds, restart draws, comparisons).

Joint vectors are ``(n,)`` or ``(..., n)`` in chain order, radians or metres.
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np

from .._chain import Chain, JointType
from ..typing import ArrayLike, FloatArray
from ._tolerances import HUGE_RANGE, SAME_SOLUTION

__all__ = [
    "TWO_PI",
    "JointSpace",
    "joint_difference",
    "length_scale_of",
    "periodic_joints",
    "same_solution",
    "wrap_difference",
]

TWO_PI = 2.0 * math.pi


def periodic_joints(chain: Chain) -> np.ndarray:
    """``(n,)`` bool: True for the variables a 2π shift of which leaves every frame unchanged.

    Revolute joints without screw pitch whose mimic followers turn by whole multiples of them.
    Solvers wrap, and compare modulo 2π, only these.
    """
    out: np.ndarray = chain.periodic
    return out


def wrap_difference(diff: FloatArray, mask: Any) -> FloatArray:
    """Differences of joint values with the ``mask``-ed entries taken modulo 2π into [−π, π).

    Args:
        diff: ``(..., n)`` differences a − b.
        mask: ``(n,)`` bool, True where the variable is periodic.

    Returns:
        A new ``(..., n)`` array.
    """
    out: FloatArray = np.where(mask, (diff + np.pi) % TWO_PI - np.pi, diff)
    return out


def joint_difference(a: FloatArray, b: FloatArray, mask: Any) -> FloatArray:
    """``a − b`` per joint, ``mask``-ed (periodic) joints modulo 2π into [−π, π)."""
    return wrap_difference(np.asarray(a, dtype=np.float64) - b, mask)


def same_solution(a: FloatArray, b: FloatArray, mask: Any, tolerance: float = SAME_SOLUTION) -> Any:
    """Whether every joint of ``a`` and ``b`` agrees within ``tolerance`` (periodic ones modulo 2π).

    Args:
        a: ``(..., n)`` joint values.
        b: ``(..., n)`` joint values (broadcast against ``a``).
        mask: ``(n,)`` bool, True where the variable is periodic.
        tolerance: Largest difference per joint [rad or m].

    Returns:
        A bool for ``(n,)`` inputs, else a ``(...)`` bool array.
    """
    close = np.abs(joint_difference(a, b, mask)).max(axis=-1) <= tolerance
    return bool(close) if np.ndim(close) == 0 else close


def length_scale_of(chain: Chain) -> float:
    """A characteristic length of the chain [m]: the length of a path through its joint axes.

    Starting at the base origin, the path goes to the nearest point of each revolute joint's
    axis in turn (prismatic joints do not move it), then to the tip, all at q = 0. Returns 1
    for chains whose path has no length (e.g. only prismatic joints along the base origin).
    """
    point = np.zeros(3)
    total = 0.0
    for screw in chain.screws_space:
        w, v = screw[:3], screw[3:]
        if w.dot(w) < 0.25:
            continue
        on_axis = np.cross(w, v)  # the axis point nearest the base origin
        nearest = on_axis + (point - on_axis).dot(w) * w
        total += float(np.linalg.norm(nearest - point))
        point = nearest
    total += float(np.linalg.norm(chain.home[:3, 3] - point))
    return total if total > 1e-9 else 1.0


class JointSpace:
    """A chain's joint variables prepared for a solver: kinds, limits, wrap windows, sampling.

    Only *periodic* joint variables (:func:`periodic_joints`) are ever shifted by 2π: a 2π turn
    of a screw joint also translates it, and a mimic follower at half speed would end half a turn
    away.

    Args:
        chain: The chain.
        enforce_limits: Keep joints within ``chain.lower``/``chain.upper``; if False every joint
            is treated as unlimited (periodic ones are still wrapped into (−π, π]).
        length_scale: The arm's length scale L [m] (default: :func:`length_scale_of`).

    Attributes:
        n: Number of joint variables.
        revolute: ``(n,)`` True for revolute joints.
        periodic: ``(n,)`` True for periodic variables.
        lower: ``(n,)`` enforced lower limits (−inf where none).
        upper: ``(n,)`` enforced upper limits (+inf where none).
        length: The length scale L [m].
        centre: ``(n,)`` centre of each range (0 for unlimited prismatic joints).
        sample_low: ``(n,)`` lower end of the restart sampling box.
        sample_high: ``(n,)`` upper end of the restart sampling box.
        huge: Indices of the prismatic joints whose range dwarfs the arm (wider than
            ``HUGE_RANGE`` · L), sampled around the value the target needs.
        aim: ``(len(huge), 3)`` least-squares map from a tip displacement [m] to the values of
            the :attr:`huge` joints that produce it (the pseudo-inverse of their home axes).
        home_tip: ``(3,)`` tip position at home [m]: a start of the huge joints is
            ``aim · (p_target − home_tip)``.
        wrap_low: ``(n,)`` lower end of each variable's 2π wrap window (−inf if not periodic).
        wrap_high: ``(n,)`` upper end of each variable's wrap window (+inf if not periodic).
        inner_low_array: ``(n,)`` lower end of the values that need neither wrapping nor clamping.
        inner_high_array: ``(n,)`` upper end of those values.
        multi_turn: Periodic variables whose admissible range spans more than one turn.
        limited: Whether any limit is finite.
    """

    def __init__(self, chain: Chain, enforce_limits: bool = True, length_scale: float | None = None) -> None:
        n = chain.dof
        revolute = np.array([t is JointType.REVOLUTE for t in chain.joint_types], dtype=bool)
        periodic = periodic_joints(chain)
        lower = np.array(chain.lower, dtype=np.float64)
        upper = np.array(chain.upper, dtype=np.float64)
        if not enforce_limits:
            lower[:] = -np.inf
            upper[:] = np.inf
        finite_lo, finite_hi = np.isfinite(lower), np.isfinite(upper)
        # Wrap windows of revolute joints: the limits when both are finite, a 2π window against a
        # single finite limit, and (−π, π] when unlimited (the lower end nudged to exclude −π).
        low = np.where(finite_lo, lower, np.where(finite_hi, upper - TWO_PI, np.nextafter(-np.pi, 0.0)))
        high = np.where(finite_hi, upper, np.where(finite_lo, lower + TWO_PI, np.pi))
        self.revolute = revolute
        self.periodic = periodic
        self.lower = lower
        self.upper = upper
        self.wrap_low = np.where(periodic, low, -np.inf)
        self.wrap_high = np.where(periodic, high, np.inf)
        # Values inside both the wrap window and the limits need neither wrapping nor clamping.
        self.inner_low_array = np.maximum(self.wrap_low, lower)
        self.inner_high_array = np.minimum(self.wrap_high, upper)
        # Periodic joints whose admissible range spans more than one turn have several valid
        # representatives; answers use the one nearest a reference (the seed, or the centre).
        span = self.inner_high_array - self.inner_low_array
        self.multi_turn: list[int] = np.flatnonzero(periodic & (span > TWO_PI)).tolist()
        self.limited = bool(finite_lo.any() or finite_hi.any())
        self.length = length_scale_of(chain) if length_scale is None else float(length_scale)
        # Random restarts: uniform over the limits; periodic joints within a 2π window around the
        # range centre (wrapping reaches the rest), other revolute joints over their whole range
        # (a 2π window where unlimited), unlimited prismatic joints within ± one length scale.
        bounded = finite_lo & finite_hi
        mid = 0.5 * (np.where(bounded, lower, 0.0) + np.where(bounded, upper, 0.0))
        centre = np.where(bounded, mid, 0.5 * (low + high))
        window_lo = np.where(
            periodic, np.maximum(lower, centre - np.pi), np.where(finite_lo, lower, centre - np.pi)
        )
        window_hi = np.where(
            periodic, np.minimum(upper, centre + np.pi), np.where(finite_hi, upper, centre + np.pi)
        )
        s_lo = np.where(revolute, window_lo, np.where(finite_lo, lower, -self.length))
        s_hi = np.where(revolute, window_hi, np.where(finite_hi, upper, self.length))
        s_hi = np.maximum(s_hi, s_lo)
        self.centre = np.where(revolute, centre, np.where(bounded, mid, 0.0))
        # Prismatic joints whose range dwarfs the arm (a mobile base with ±999999 m limits): a
        # start drawn over the whole range is out of reach of almost every target. They are drawn
        # within ± L of the value that brings the tip at home onto the target instead, found by
        # least squares over their home axes (exact for base joints ahead of the arm).
        huge = ~revolute & ((s_hi - s_lo) > 2.0 * HUGE_RANGE * self.length)
        self.huge: list[int] = np.flatnonzero(huge).tolist()
        self.aim: FloatArray = np.zeros((0, 3))
        self.home_tip: FloatArray = np.array(chain.home[:3, 3], dtype=np.float64)
        if self.huge:
            directions = chain.screws_space[self.huge, 3:].T  # (3, k) unit axes at home
            self.aim = np.linalg.pinv(directions)
            s_lo = np.where(huge, -self.length, s_lo)
            s_hi = np.where(huge, self.length, s_hi)
        self.sample_low = s_lo
        self.sample_high = s_hi
        self.n = n

    # ------------------------------------------------------------------ comparisons

    def same(self, a: FloatArray, b: FloatArray, tolerance: float = SAME_SOLUTION) -> Any:
        """:func:`same_solution` with this chain's periodic joints."""
        return same_solution(a, b, self.periodic, tolerance)

    # ------------------------------------------------------------------ wrapping and limits

    def without_wrapping(self) -> JointSpace:
        """A copy that never shifts joints by 2π (limits are still enforced)."""
        space = copy.copy(self)
        space.multi_turn = []
        space.wrap_low = np.full(self.n, -np.inf)
        space.wrap_high = np.full(self.n, np.inf)
        space.inner_low_array = self.lower
        space.inner_high_array = self.upper
        return space

    def admit_continuous(self, q: FloatArray) -> FloatArray:
        """Clamp a seed into the limits without wrapping it."""
        return np.minimum(np.maximum(np.asarray(q, dtype=np.float64), self.lower), self.upper)

    # ------------------------------------------------------------------ sampling

    def sample(
        self, rng: np.random.Generator, size: int | None = None, targets: ArrayLike | None = None
    ) -> FloatArray:
        """Random configurations within the limits: ``(n,)`` or ``(size, n)``.

        Args:
            rng: The generator.
            size: Number of configurations, or None for one ``(n,)``.
            targets: Where the tip should go: ``(3,)`` or ``(size, 3)`` positions [m]. Only
                used by chains with :attr:`huge` prismatic joints, which are then drawn within
                ± L of the value that brings the home tip onto the target (clamped into the
                limits); without targets they are drawn within ± L of 0.

        Returns:
            The configurations (a new array).
        """
        shape = (self.n,) if size is None else (size, self.n)
        out: FloatArray = rng.uniform(self.sample_low, self.sample_high, shape)
        if self.huge:
            cols = self.huge
            if targets is not None:
                need = (np.asarray(targets, dtype=np.float64) - self.home_tip) @ self.aim.T
                out[..., cols] += need
            out[..., cols] = np.clip(out[..., cols], self.lower[cols], self.upper[cols])
        return out
