"""7-DOF arms with one free parameter: lock a joint, solve the 6R arm left in closed form.

A 7R arm reaches a pose along a one-parameter family of configurations (its self-motion). Fixing
one joint value v leaves a 6R arm, and when that arm belongs to a closed-form family (or to any
analytic solver) every solution at that v is found at once — He & Liu's q7 for the Panda, whose
first three axes meet at the shoulder, so the locked arm is a
:class:`~robokin.ik.analytic._families.SphericalShoulder` (Elias & Wen show the same for any
7R arm with a 6R sub-arm IK-Geo solves).

Locking an end joint keeps the 6R arm's geometry independent of v; only the target moves
(space screws S, home M, joint j at value v):

* last joint: e^[S₁]θ1 ⋯ e^[S₆]θ6 M = T e^(−[B₇]v), with B₇ = Ad(M⁻¹) S₇ the body screw;
* first joint: e^[S₂]θ2 ⋯ e^[S₇]θ7 M = e^(−[S₁]v) T.

So one 6R solver serves every v and a batch of v values is one vectorised call. A middle joint
j moves the later axes with it (S_k → Ad(e^[S_j]v) S_k for k > j, M → e^[S_j]v M): the 6R arm
is rebuilt for each value (slower; chosen only when asked for with ``free_joint``).

:class:`FreeJointSolver` answers the solver interface with the free joint at its reference
value (``solve_all``), near the seed's value (``solve``), at a given value (``solve_all(T,
free=v)``) and swept over its range (:meth:`FreeJointSolver.self_motion`).

For shoulder–elbow–wrist arms (axes 1–3 and 5–7 each meeting in a point: the iiwa, the Gen3
7-DOF) :class:`SEWAngleSolver` (``free_joint="sew"``) takes the SEW angle as the free parameter
instead: the angle of the shoulder–elbow–wrist plane about the shoulder–wrist line, measured
from a reference half-plane (the class documents the convention). Every solution at that angle
comes from one compiled tree (:func:`robokin._kernels._decoupled.sew_tree`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..._chain import Chain, JointType
from ..._lie import _inverse
from ...errors import InputError
from ...typing import FloatArray
from .._base import (
    AnalyticSolver,
    IKBatchResult,
    IKResult,
    IKSolutions,
    IKSolutionsBatch,
    IKSolver,
    NotApplicable,
    get_solver,
    register_solver,
    solver_names,
)
from . import _families, _search  # noqa: F401  (register the families the locked arms may need)
from ._families import pack_solver
from ._options import AnalyticSettings
from ._solver import ClosedFormSolver

__all__ = ["FreeJointSolver", "SEWAngleSolver", "SelfMotion", "locked_target"]

# The solver solve() falls back to when no in-limit solution exists near the seed's free value.
_FALLBACK = "robust"
_EYE4 = np.eye(4)
_EYE4.setflags(write=False)
# Seed-value offsets [rad] tried by solve() when no in-limit solution exists at the seed's value.
_STEPS = (0.0, 0.02, -0.02, 0.05, -0.05, 0.1, -0.1, 0.2, -0.2, 0.4, -0.4, 0.8, -0.8, 1.6, -1.6)


def _adjoint(T: FloatArray) -> FloatArray:
    """``(6, 6)`` Ad_T for twists (ω, v)."""
    R, p = T[:3, :3], T[:3, 3]
    hat = np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])
    out = np.zeros((6, 6))
    out[:3, :3] = R
    out[3:, 3:] = R
    out[3:, :3] = hat @ R
    return out


def locked_target(chain: Chain, joint: int, value: FloatArray, T: FloatArray) -> FloatArray:
    """The target of the 6R arm left by locking an end joint: ``(..., 4, 4)``.

    Args:
        chain: The 7R chain.
        joint: 0 (first) or ``dof − 1`` (last).
        value: ``(...)`` the locked values [rad].
        T: ``(..., 4, 4)`` targets of the 7R chain.

    Raises:
        InputError: ``joint`` is not an end joint.
    """
    screws = np.asarray(chain.screws_space, dtype=np.float64)
    n = screws.shape[0]
    if joint in (0, n - 1):
        value = np.asarray(value, dtype=np.float64)
        T = np.asarray(T, dtype=np.float64)
        shape = np.broadcast_shapes(value.shape, T.shape[:-2])
        values = np.broadcast_to(value, shape).reshape(-1)
        targets = np.broadcast_to(T, (*shape, 4, 4)).reshape(-1, 4, 4)
        return _factor(chain, joint).apply_many(values, targets).reshape(*shape, 4, 4)
    raise InputError(f"locked_target needs an end joint (0 or {n - 1}); got {joint}")


class _LockedFactor:
    """e^(−[X]v) of a locked end joint, for one value or many: its constants prepared once.

    X is the last joint's body screw B = Ad(M⁻¹) S (the target moves as T e^(−[B]v)) or the first
    joint's space screw (e^(−[S]v) T). With θ = −v, R = I + sin θ [ω] + (1 − cos θ)[ω]² and
    p = (Iθ + (1 − cos θ)[ω] + (θ − sin θ)[ω]²) v_X (MR eq. 3.88).
    """

    def __init__(self, screw: FloatArray, right: bool) -> None:
        w, v = screw[:3], screw[3:]
        hat = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
        self._hat, self._hat2 = hat, hat @ hat
        self._v, self._hv, self._h2v = v.copy(), hat @ v, hat @ hat @ v
        self.right = right
        # E = I + sin θ · A + (1 − cos θ) · B + θ · C as 4 × 4 blocks (one value: three products).
        self._a = np.zeros((4, 4))
        self._a[:3, :3], self._a[:3, 3] = hat, -self._h2v
        self._b = np.zeros((4, 4))
        self._b[:3, :3], self._b[:3, 3] = self._hat2, self._hv
        self._c = np.zeros((4, 4))
        self._c[:3, 3] = self._v + self._h2v

    def apply(self, value: float, T: FloatArray) -> FloatArray:
        """The locked target ``(4, 4)`` of one target ``T`` at one value [rad]."""
        theta = -value
        E = _EYE4 + math.sin(theta) * self._a + (1.0 - math.cos(theta)) * self._b + theta * self._c
        out: FloatArray = T @ E if self.right else E @ T
        return out

    def matrices(self, values: FloatArray) -> FloatArray:
        """``(N, 4, 4)`` e^(−[X]v) for ``(N,)`` values v [rad]."""
        theta = -np.asarray(values, dtype=np.float64).reshape(-1)
        c, s = np.cos(theta)[:, None, None], np.sin(theta)[:, None, None]
        E = np.zeros((theta.size, 4, 4))
        E[:, :3, :3] = np.eye(3) + s * self._hat + (1.0 - c) * self._hat2
        t, c1, s1 = theta[:, None], c[:, :, 0], s[:, :, 0]
        E[:, :3, 3] = t * self._v + (1.0 - c1) * self._hv + (t - s1) * self._h2v
        E[:, 3, 3] = 1.0
        return E

    def apply_many(self, values: FloatArray, T: FloatArray) -> FloatArray:
        """The locked targets ``(N, 4, 4)`` of ``(N, 4, 4)`` targets at ``(N,)`` values [rad]."""
        E = self.matrices(values)
        out: FloatArray = T @ E if self.right else E @ T
        return out


def _factor(chain: Chain, joint: int) -> _LockedFactor:
    """The locked factor of end joint ``joint`` (0 or dof − 1) of ``chain``."""
    screws = np.asarray(chain.screws_space, dtype=np.float64)
    if joint == 0:
        return _LockedFactor(screws[0], right=False)
    body = _adjoint(_inverse(np.asarray(chain.home, dtype=np.float64))) @ screws[-1]
    return _LockedFactor(body, right=True)


@dataclass(frozen=True, eq=False)
class SelfMotion:
    """Solutions of one target along a sweep of the free joint: the self-motion curves.

    Slot k of consecutive samples is continued by nearest neighbours, so ``q[:, k]`` traces one
    curve (a branch may end where it leaves the workspace; its slot is then empty).

    Attributes:
        free_joint: 0-based index of the swept joint.
        values: ``(S,)`` the swept values [rad].
        q: ``(S, K, n)`` solutions (NaN in empty slots; read-only).
        valid: ``(S, K)`` True where the slot holds a solution.
        within_limits: ``(S, K)`` True where the solution respects the joint limits.
        singular: ``(S, K)`` True where the solution is singular.
        solver: The solver of the locked arm.
    """

    free_joint: int
    values: FloatArray
    q: FloatArray
    valid: Any
    within_limits: Any
    singular: Any
    solver: str

    def __post_init__(self) -> None:
        for name in ("values", "q", "valid", "within_limits", "singular"):
            array = np.array(getattr(self, name))
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    def curves(self) -> list[FloatArray]:
        """The non-empty slots as curves: ``(S, n)`` arrays with NaN rows where a branch is absent."""
        return [self.q[:, k] for k in range(self.q.shape[1]) if self.valid[:, k].any()]


class _Locked:
    """The 6R arm left by locking one joint, and its analytic solver."""

    def __init__(
        self, chain: Chain, joint: int, value: float, exclude: str, options: dict[str, Any] | None = None
    ) -> None:
        screws = np.asarray(chain.screws_space, dtype=np.float64)
        home = np.asarray(chain.home, dtype=np.float64)
        keep = [k for k in range(chain.dof) if k != joint]
        sub = screws[keep].copy()
        if 0 < joint < chain.dof - 1:  # the later axes turn with the locked joint
            moved = _LockedFactor(screws[joint], right=False).matrices(np.array([-value]))[0]  # e^[S]v
            sub[joint:] = (_adjoint(moved) @ sub[joint:].T).T
            home = moved @ home
        self.chain = Chain.from_screws(sub, home, lower=chain.lower[keep], upper=chain.upper[keep])
        self.keep = keep
        reasons = []
        self.solver: IKSolver | None = None
        for name in solver_names(analytic=True):
            if name == exclude:
                continue
            try:
                self.solver = get_solver(name).for_chain(self.chain, **(options or {}))
                break
            except NotApplicable as exc:
                reasons.append(f"{name}: {exc.reason}")
        self.reasons = reasons
        self.options = dict(options or {})


@register_solver
class FreeJointSolver(AnalyticSolver):
    """Every solution of a 7R arm with one joint fixed (the free parameter), by a 6R closed form.

    Attributes:
        free_joint: 0-based index of the locked joint.
        inner: The analytic solver of the 6R arm left (its name is in :attr:`match_note`).
        match_note: Which joint is locked and which family solves the rest.
    """

    name: ClassVar[str] = "free-joint"
    auto: ClassVar[bool] = False  # opt in by name: slower than the families auto picks

    def __init__(self, chain: Chain, joint: int, locked: _Locked) -> None:
        super().__init__(chain)
        if locked.solver is None:
            raise NotApplicable(self.name, "; ".join(locked.reasons))
        self.free_joint = joint
        self._locked = locked
        self.inner: IKSolver = locked.solver
        self._end = joint in (0, chain.dof - 1)
        self._factor = _factor(chain, joint) if self._end else None
        self._keep = np.array(locked.keep)
        # The locked arm's joints as a slice of the 7R row (an end joint: contiguous).
        self._columns = slice(1, None) if joint == 0 else slice(0, -1) if self._end else self._keep
        # The compiled single-pose path of the locked arm's closed form (an end joint only: one
        # solver serves every value), or None.
        self._fast_inner = self.inner if self._end and isinstance(self.inner, ClosedFormSolver) else None
        lo, hi = float(chain.lower[joint]), float(chain.upper[joint])
        # The free value counts as within the limits to 1e-12 rad (as every joint of an answer).
        self._free_bounds = (lo - 1e-12, hi + 1e-12)
        self._lower_tol = np.asarray(chain.lower, dtype=np.float64) - 1e-12
        self._upper_tol = np.asarray(chain.upper, dtype=np.float64) + 1e-12
        self._zeros = np.zeros(chain.dof)
        self._range = (max(lo, -math.pi), min(hi, math.pi)) if hi - lo >= 2 * math.pi else (lo, hi)
        self.reference = min(max(0.0, lo), hi)
        where = "the first" if joint == 0 else "the last" if joint == chain.dof - 1 else f"joint {joint + 1}"
        self.match_note = (
            f"7R arm with {where} joint ({chain.joint_names[joint]}) as the free parameter; the 6R arm "
            f"left is solved by {self.inner.name!r} ({getattr(self.inner, 'match_note', 'matched')})"
        )

    @classmethod
    def for_chain(cls, chain: Chain, **options: Any) -> FreeJointSolver:
        """Choose the free joint and the 6R solver of the arm left.

        Args:
            chain: A chain of 7 revolute joints.
            **options: ``free_joint`` (0-based index; default: the last joint, else the first,
                whichever leaves an arm a closed form covers; a 1-D search only when neither
                end leaves a closed form; ``"sew"``: the shoulder–elbow–wrist angle, which
                returns a :class:`SEWAngleSolver`); any other option goes to the 6R arm's solver
                (see :class:`~robokin.ik.analytic.AnalyticSettings`).

        Raises:
            NotApplicable: Not a 7R chain, or no end joint leaves a solvable 6R arm (the reason
                lists each solver's refusal), or ``free_joint`` does not.
            UnknownNameError: An unknown option (the message lists the accepted ones).
            InputError: A bad ``free_joint`` or option value.
        """
        free = options.pop("free_joint", None)
        if free == "sew":
            return SEWAngleSolver.for_chain(chain, **options)  # type: ignore[return-value]
        AnalyticSettings.from_options(cls.name, options)  # unknown options are named as ours
        n = chain.dof
        if chain.screws_space.shape[0] != n:
            raise NotApplicable(
                cls.name,
                f"the chain has {chain.screws_space.shape[0]} moving joints for {n} variables (mimic "
                "joints); needs one independent joint per variable",
            )
        if n != 7 or any(t is not JointType.REVOLUTE for t in chain.joint_types):
            raise NotApplicable(cls.name, f"needs 7 revolute joints; the chain has {n} DOF")
        if free is not None:
            if isinstance(free, bool) or not isinstance(free, (int, np.integer)) or not 0 <= free < n:
                raise InputError(f"free_joint must be a joint index 0…{n - 1}; got {free!r}")
            candidates: Sequence[int] = (int(free),)
        else:
            candidates = (n - 1, 0)
        notes = []
        searched: tuple[int, _Locked] | None = None
        for joint in candidates:
            locked = _Locked(chain, joint, 0.0, cls.name, options)
            if locked.solver is None:
                notes.append(f"locking joint {joint + 1}: " + "; ".join(locked.reasons))
            elif locked.solver.name.startswith("search-"):  # prefer a closed form at the other end
                searched = searched or (joint, locked)
            else:
                return cls(chain, joint, locked)
        if searched is not None:
            return cls(chain, *searched)
        raise NotApplicable(
            cls.name, "no locked joint leaves a 6R arm with a closed form (" + " | ".join(notes) + ")"
        )

    # ------------------------------------------------------------------ the locked arm

    def _check_value(self, free: Any) -> float:
        """One free value [rad] as a float (raises InputError when it is not finite)."""
        try:
            value = float(free)
        except (TypeError, ValueError):
            value = math.nan
        if not math.isfinite(value):
            raise InputError(f"free must be a finite joint value [rad]; got {free!r}")
        return value

    def _check_free(self, free: Any) -> FloatArray:
        value = np.asarray(free, dtype=np.float64)
        if not np.all(np.isfinite(value)):
            raise InputError(f"free must be finite joint values [rad]; got {free!r}")
        return value

    def _inner_for(self, value: float) -> IKSolver:
        if self._end:
            return self.inner
        locked = _Locked(self.chain, self.free_joint, value, self.name, self._locked.options)
        if locked.solver is None:
            raise NotApplicable(
                self.name,
                f"at {value:g} rad the 6R arm left has no closed form: " + "; ".join(locked.reasons),
            )
        return locked.solver

    def _sub_target(self, value: FloatArray, T: FloatArray) -> FloatArray:
        """The 6R arm's targets ``(N, 4, 4)`` for ``(N,)`` free values (an end joint)."""
        if self._factor is not None:
            return self._factor.apply_many(value, np.asarray(T, dtype=np.float64))
        return np.asarray(T, dtype=np.float64)

    def _insert(self, q6: FloatArray, value: Any) -> FloatArray:
        """``(..., 7)`` configurations from the locked arm's ``(..., 6)`` and the free value(s)."""
        out = np.empty((*q6.shape[:-1], self.chain.dof))
        out[..., self._columns] = q6
        out[..., self.free_joint] = value
        return out

    @staticmethod
    def _no_flags(k: int) -> np.ndarray:
        """``(k,)`` read-only all-False flags."""
        out = np.zeros(k, bool)
        out.setflags(write=False)
        return out

    def _free_within(self, value: FloatArray) -> np.ndarray:
        j = self.free_joint
        tol = 1e-12
        return np.asarray((value >= self.chain.lower[j] - tol) & (value <= self.chain.upper[j] + tol))

    # ------------------------------------------------------------------ answers

    def solve_all(self, T_base_target: FloatArray, free: float | None = None) -> IKSolutions:
        """Every solution of one ``(4, 4)`` target with the free joint at ``free`` [rad].

        Args:
            T_base_target: ``(4, 4)`` target pose.
            free: The free joint's value; default :attr:`reference` (0 clipped into its limits).
        """
        value = self.reference if free is None else self._check_value(free)
        T = np.asarray(T_base_target, dtype=np.float64)
        lo, hi = self._free_bounds
        if self._fast_inner is not None and self._factor is not None:
            # One kernel call of the locked arm's closed form; its arrays are final and read-only.
            fast = self._fast_inner._fast_all(self._factor.apply(value, T))
            if fast is not None:
                q6, labels, singular, within, position, orientation, refined = fast
                q = self._insert(q6, value)
                q.setflags(write=False)
                if not lo <= value <= hi:
                    within = self._no_flags(len(labels))
                return IKSolutions._trusted(
                    q, labels, singular, within, position, orientation, self.name, refined
                )
        inner = self._inner_for(value)
        found = inner.solve_all(T if self._factor is None else self._factor.apply(value, T))
        k = len(found)
        q = self._insert(np.asarray(found.q).reshape(k, 6), value)
        q.setflags(write=False)
        within = np.asarray(found.within_limits, bool)
        if not lo <= value <= hi:
            within = self._no_flags(k)
        refined = found.refined if found.refined is not None else np.zeros(k, bool)
        # The inner solver's arrays are final and read-only: shared, not copied.
        return IKSolutions._trusted(
            q,
            found.labels,
            _frozen_bool(found.singular),
            _frozen_bool(within),
            _frozen_float(found.position_error),
            _frozen_float(found.orientation_error),
            self.name,
            _frozen_bool(refined),
        )

    def solve_all_batch(self, T_base_target: FloatArray, free: Any = None) -> IKSolutionsBatch:
        """Every solution of ``(N, 4, 4)`` targets, the free joint at ``free`` (scalar or ``(N,)``).

        Slots are those of the locked arm's solver (``labels``).
        """
        T = np.asarray(T_base_target, dtype=np.float64).reshape(-1, 4, 4)
        n_targets = T.shape[0]
        value = np.broadcast_to(self._check_free(self.reference if free is None else free), (n_targets,))
        if not self._end:
            raise NotApplicable(self.name, "batched solutions need an end joint as the free parameter")
        solve = getattr(self.inner, "solve_all_batch", None)
        if solve is None:
            raise NotApplicable(self.name, f"the locked arm's solver {self.inner.name!r} has no batch form")
        found: IKSolutionsBatch = solve(self._sub_target(value, T))
        q = self._insert(np.asarray(found.q), value[:, None])
        within = np.asarray(found.within_limits) & self._free_within(value)[:, None]
        return IKSolutionsBatch(
            q=q,
            valid=found.valid,
            labels=found.labels,
            singular=found.singular,
            within_limits=within & found.valid,
            position_error=found.position_error,
            orientation_error=found.orientation_error,
            solver=self.name,
            refined=found.refined,
        )

    def solve(self, T_base_target: FloatArray, q0: FloatArray | None = None) -> IKResult:
        """The solution nearest ``q0``, the free joint near ``q0``'s value.

        The free joint first takes ``q0``'s value (the reference without a seed); when no
        solution within the limits exists there, values up to 1.6 rad away are tried, nearest
        first, and the first that has one is used. When none has, the numerical ``robust``
        solver (which keeps the joints within their limits) answers instead.
        """
        T = np.asarray(T_base_target, dtype=np.float64)
        seed = None if q0 is None else np.asarray(q0, dtype=np.float64)
        start = self.reference if seed is None else float(seed[self.free_joint])
        lo, hi = float(self.chain.lower[self.free_joint]), float(self.chain.upper[self.free_joint])
        best: IKResult | None = None
        for step in _STEPS:
            value = start + step
            if not lo <= value <= hi:
                continue
            found = self.solve_all(T, free=value)
            if not len(found):
                continue
            result = self._nearest(found, seed, value)
            if result.success:
                return result
            best = best or result
        # No in-limit solution with the free joint near the seed's value: the numerical solver,
        # which keeps every joint within its limits, searches the whole self-motion.
        fallback = get_solver(_FALLBACK).for_chain(self.chain).solve(T, seed)
        if fallback.success or best is None:
            return fallback
        return best

    def _nearest(self, found: IKSolutions, seed: FloatArray | None, value: float) -> IKResult:
        """The solution of ``found`` nearest ``seed`` (wrapped joint distances), in-limit ones first."""
        ref = self._zeros if seed is None else seed
        # (q − ref + π) mod 2π − π, in place on the one fresh array; its row norms (as
        # np.linalg.norm computes them) rank the solutions.
        diff = found.q - ref
        diff += math.pi
        np.remainder(diff, 2.0 * math.pi, out=diff)
        diff -= math.pi
        dist = np.sqrt(np.add.reduce(diff * diff, axis=1))
        within = found.within_limits
        best = int(np.argmin(np.where(within, dist, math.inf))) if within.any() else int(np.argmin(dist))
        q = found.q[best]  # a row of a read-only array
        if seed is not None:  # the 2π-equivalent nearest the seed, when it stays within the limits
            near = ref + diff[best]
            if (near >= self._lower_tol).all() and (near <= self._upper_tol).all():
                near.setflags(write=False)
                q = near
        ok = bool(within[best])
        return IKResult._trusted(
            q,
            ok,
            float(found.position_error[best]),
            float(found.orientation_error[best]),
            0,
            self.name,
            (
                f"closed-form solution with joint {self.free_joint + 1} fixed at {value:.6g} rad"
                if ok
                else "no solution within the joint limits"
            ),
            found.labels[best],
            bool(found.singular[best]),
            bool(found.refined[best]) if found.refined is not None else False,
        )

    def solve_batch(self, T_base_target: FloatArray, q0: FloatArray | None = None) -> IKBatchResult:
        """The solution nearest ``q0[i]`` per target, the free joint at ``q0[i]``'s value.

        One vectorised call of the locked arm's solver; targets that fail there are retried one
        by one with :meth:`solve` (which also tries nearby free values).
        """
        T = np.asarray(T_base_target, dtype=np.float64).reshape(-1, 4, 4)
        n_targets = T.shape[0]
        if not self._end or not hasattr(self.inner, "solve_batch") or n_targets == 0:
            return super().solve_batch(T, q0)
        seed = None if q0 is None else np.asarray(q0, dtype=np.float64).reshape(n_targets, -1)
        value = np.full(n_targets, self.reference) if seed is None else seed[:, self.free_joint]
        keep = self._locked.keep
        result = self.inner.solve_batch(self._sub_target(value, T), None if seed is None else seed[:, keep])
        q = self._insert(np.array(result.q), value)
        success = np.array(result.success) & self._free_within(value)
        pos, ori = np.array(result.position_error), np.array(result.orientation_error)
        for i in np.flatnonzero(~success):
            retry = self.solve(T[i], None if seed is None else seed[i])
            q[i], success[i] = retry.q, retry.success
            pos[i], ori[i] = retry.position_error, retry.orientation_error
        return IKBatchResult(
            q=q,
            success=success,
            position_error=pos,
            orientation_error=ori,
            iterations=np.zeros(n_targets, np.int64),
            solver=self.name,
        )

    def self_motion(self, T_base_target: FloatArray, samples: int = 64) -> SelfMotion:
        """Sweep the free joint over its range and return the solution curves of one target.

        Args:
            T_base_target: ``(4, 4)`` target pose.
            samples: Number of free values, evenly spaced over the joint's range (over (−π, π]
                for a joint with a range of 2π or more).

        Raises:
            InputError: ``samples`` is not a positive integer.
        """
        if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
            raise InputError(f"samples must be a positive integer; got {samples!r}")
        lo, hi = self._range
        full = hi - lo >= 2 * math.pi - 1e-12
        values = np.linspace(lo, hi, int(samples), endpoint=not full) if samples > 1 else np.array([lo])
        T = np.asarray(T_base_target, dtype=np.float64)
        if self._end and hasattr(self.inner, "solve_all_batch"):
            batch = self.solve_all_batch(np.broadcast_to(T, (values.size, 4, 4)), values)
            q, valid = np.array(batch.q), np.array(batch.valid)
            within, singular = np.array(batch.within_limits), np.array(batch.singular)
        else:
            rows = [self.solve_all(T, free=float(v)) for v in values]
            k = max((len(r) for r in rows), default=0)
            q = np.full((values.size, k, self.chain.dof), np.nan)
            valid = np.zeros((values.size, k), bool)
            within, singular = valid.copy(), valid.copy()
            for i, r in enumerate(rows):
                m = len(r)
                q[i, :m], valid[i, :m] = r.q, True
                within[i, :m], singular[i, :m] = r.within_limits, r.singular
        q, valid, within, singular = _continue(q, valid, within, singular)
        return SelfMotion(self.free_joint, values, q, valid, within, singular, self.inner.name)


def _frozen_bool(a: Any) -> np.ndarray:
    """``a`` as a read-only bool array (no copy when it already is one)."""
    out = np.asarray(a, dtype=bool)
    if out.flags.writeable:
        out = out.copy()
        out.setflags(write=False)
    return out


def _frozen_float(a: Any) -> FloatArray:
    """``a`` as a read-only float64 array (no copy when it already is one)."""
    out: FloatArray = np.asarray(a, dtype=np.float64)
    if out.flags.writeable:
        out = out.copy()
        out.setflags(write=False)
    return out


def _continue(
    q: FloatArray, valid: np.ndarray, within: np.ndarray, singular: np.ndarray
) -> tuple[FloatArray, np.ndarray, np.ndarray, np.ndarray]:
    """Reorder the slots of each sample so that slot k continues slot k of the previous sample.

    Greedy nearest-neighbour matching (distances modulo 2π): the closest pair first.
    """
    q, valid, within, singular = q.copy(), valid.copy(), within.copy(), singular.copy()
    for i in range(1, q.shape[0]):
        prev, cur = q[i - 1], q[i]
        diff = (cur[None, :, :] - prev[:, None, :] + np.pi) % (2 * np.pi) - np.pi
        dist = np.linalg.norm(diff, axis=-1)  # (previous slot, current slot)
        dist = np.where(valid[i - 1][:, None] & valid[i][None, :], dist, np.inf)
        order = np.full(q.shape[1], -1)
        taken = np.zeros(q.shape[1], bool)
        for flat in np.argsort(dist, axis=None):
            a, b = divmod(int(flat), q.shape[1])
            if not np.isfinite(dist[a, b]):
                break
            if order[a] < 0 and not taken[b]:
                order[a], taken[b] = b, True
        rest = iter(np.flatnonzero(~taken & valid[i]).tolist() + np.flatnonzero(~taken & ~valid[i]).tolist())
        free_slots = [a for a in range(q.shape[1]) if order[a] < 0]
        # New branches go to slots that were empty before, where possible.
        free_slots.sort(key=lambda a: bool(valid[i - 1, a]))
        for a in free_slots:
            order[a] = next(rest)
        q[i], valid[i], within[i], singular[i] = (
            q[i, order],
            valid[i, order],
            within[i, order],
            singular[i, order],
        )
    return q, valid, within, singular


def _sew_kernel() -> Any:
    """The compiled SEW tree (imported on first use: ``import robokin`` does not load numba)."""
    from ..._kernels._decoupled import sew_solve

    return sew_solve


@register_solver
class SEWAngleSolver(AnalyticSolver):
    """Every solution of a 7R shoulder–elbow–wrist arm at a fixed SEW angle ψ (iiwa, Gen3 7-DOF).

    The arm: axes 1–3 meet at the shoulder S, axes 5–7 at the wrist W, joint 4 is the elbow
    (the point E₀ on its axis nearest S is the elbow point). The SEW angle ψ of a configuration
    is the angle about the line S → W from the *reference half-plane* — spanned by that line
    and the reference direction r (``sew_reference``, a base-frame vector) — to the half-plane
    through the elbow E: with u the unit S → W, n₁ the unit part of r normal to u and
    n₂ = u × n₁, ψ = atan2((E − S)·n₂, (E − S)·n₁) (the conventional SEW angle of the IK-Geo
    literature; undefined where S → W is along r, and where the elbow is stretched). Fixing ψ
    leaves up to 8 solutions: elbow (two roots of θ4) × shoulder (two) × wrist (two), labelled
    ``("elbow-i", "shoulder-j", "wrist-k")``; the method is in
    :func:`robokin._kernels._decoupled.sew_tree`. Exact geometry only (a chain matching within
    tolerance is refused).

    Attributes:
        reference: ``(3,)`` the unit reference direction r.
        match_note: The matched geometry and the reference direction.
    """

    name: ClassVar[str] = "sew-angle"
    auto: ClassVar[bool] = False  # opt in: chain.ik_all(T, free=ψ, free_joint="sew")
    free_joint: ClassVar[int] = -1  # SelfMotion.free_joint of a SEW sweep
    _LABELS: ClassVar[tuple[tuple[str, ...], ...]] = tuple(
        (f"elbow-{a}", f"shoulder-{b}", f"wrist-{c}") for a in (1, 2) for b in (1, 2) for c in (1, 2)
    )

    def __init__(self, chain: Chain, ideal: Any, settings: AnalyticSettings, reference: FloatArray) -> None:
        super().__init__(chain)
        from ..._kinematics import PoEModel
        from ._limits import JointLimits
        from ._tuning import SHARP
        from ._verify import frobenius_bound

        k, c = np.asarray(ideal.directions, float), np.asarray(ideal.points, float)
        S, W = c[0].copy(), c[4].copy()
        E0 = c[3] + ((S - c[3]) @ k[3]) * k[3]  # the point of axis 4 nearest S
        scale = float(ideal.scale) if ideal.scale > 0 else 1.0
        self.reference = reference
        self.settings = settings
        self._geometry = np.ascontiguousarray(
            np.concatenate(
                (
                    k.ravel(),
                    c.ravel(),
                    np.ravel(ideal.home),
                    S,
                    W,
                    E0,
                    reference,
                    (scale, 1e-12 * scale * scale),
                )
            )
        )
        self._geometry.setflags(write=False)
        self._S, self._W, self._E0, self._k, self._c = S, W, E0, k, c
        model = PoEModel.build(np.asarray(chain.screws_space, float), np.asarray(chain.home, float))
        self._fk = (model.first_frame, model.steps, model.revolute, model.pitch)
        self._limits = JointLimits(chain, settings.limit_tolerance)
        self._bounds = np.array(
            [settings.position_tolerance, frobenius_bound(settings.orientation_tolerance)]
        )
        self._sharp = self._bounds * SHARP
        self._ref = np.ascontiguousarray(self._limits.reference, dtype=np.float64).reshape(1, 7)
        self._pack7 = pack_solver(self._geometry, self._fk, self._limits, self._sharp)
        self._pack7.setflags(write=False)
        self.match_note = (
            f"{ideal.note}; SEW angle about S → W from the plane of r = {np.round(reference, 6).tolist()}"
        )

    @classmethod
    def for_chain(cls, chain: Chain, **options: Any) -> SEWAngleSolver:
        """Match a shoulder–elbow–wrist 7R arm.

        Args:
            chain: A chain of 7 revolute joints.
            **options: ``sew_reference`` (``(3,)`` base-frame direction r; default: the base axis
                least aligned with S → W at home), and the closed-form settings
                (:class:`~robokin.ik.analytic.AnalyticSettings`).

        Raises:
            NotApplicable: Not a 7R arm, axes 1–3 or 5–7 do not meet in a point, or the geometry
                matches only approximately.
            InputError: A bad ``sew_reference``.
        """
        from ._geometry import AxisMatcher

        reference = options.pop("sew_reference", None)
        settings = AnalyticSettings.from_options(cls.name, options)
        if chain.dof != 7 or any(t is not JointType.REVOLUTE for t in chain.joint_types):
            raise NotApplicable(cls.name, f"needs 7 revolute joints; the chain has {chain.dof} DOF")
        matcher = AxisMatcher(cls.name, chain, settings.geometry)
        matcher.structure("RRRRRRR")
        S = matcher.intersecting([0, 1, 2], "the shoulder point")
        W = matcher.intersecting([4, 5, 6], "the wrist point")
        matcher.point_off_axis(S, 3, "the shoulder point must not lie on the elbow axis")
        matcher.point_off_axis(W, 3, "the wrist point must not lie on the elbow axis")
        ideal = matcher.finish()
        if ideal.approximate:
            raise NotApplicable(cls.name, f"the SEW solver needs exact geometry ({ideal.note})")
        if reference is None:
            u = (W - S) / max(float(np.linalg.norm(W - S)), 1e-300)
            r = np.eye(3)[int(np.argmin(np.abs(u)))]
        else:
            r = np.asarray(reference, dtype=np.float64)
            if r.shape != (3,) or not np.all(np.isfinite(r)) or np.linalg.norm(r) == 0.0:
                raise InputError(f"sew_reference must be a nonzero finite (3,) vector; got {reference!r}")
        return cls(chain, ideal, settings, r / np.linalg.norm(r))

    def sew_angle(self, q: FloatArray) -> FloatArray:
        """The SEW angle ψ [rad] of configurations ``(..., 7)`` (see the class): ``(...)``."""
        q = np.asarray(q, dtype=np.float64)
        flat = q.reshape(-1, 7)
        out = np.empty(flat.shape[0])
        for i, row in enumerate(flat):
            R = np.eye(3)
            for j in range(3):  # R_s = R(k₁, θ1) R(k₂, θ2) R(k₃, θ3)
                R = R @ _rotation(self._k[j], row[j])
            w4 = self._c[3] + _rotation(self._k[3], row[3]) @ (self._W - self._c[3])
            u = R @ (w4 - self._S)
            e = R @ (self._E0 - self._S)
            u = u / np.linalg.norm(u)
            n1 = self.reference - (self.reference @ u) * u
            n1 = n1 / np.linalg.norm(n1)
            out[i] = math.atan2(float(e @ np.cross(u, n1)), float(e @ n1))
        return out.reshape(q.shape[:-1])

    def _run(self, T: FloatArray, psi: FloatArray, compact: bool) -> tuple[Any, ...]:
        n_targets = T.shape[0]
        joints = np.empty((2, n_targets, 8, 7))
        flags = np.empty((3, n_targets, 8), dtype=bool)
        norms = np.empty((n_targets, 8, 2))
        slots = np.empty(8, dtype=np.int64)
        count, _ = _sew_kernel()(
            self._pack7,
            np.ascontiguousarray(T, dtype=np.float64),
            np.ascontiguousarray(psi, dtype=np.float64).reshape(-1),
            self._ref,
            compact,
            joints,
            flags,
            norms,
            slots,
        )
        ok = flags[0] & (norms <= self._bounds).all(axis=-1)
        return count, joints[1], ok, flags[1], flags[2], norms, slots

    def _psi(self, free: Any, n_targets: int) -> FloatArray:
        value = np.asarray(0.0 if free is None else free, dtype=np.float64)
        if not np.all(np.isfinite(value)):
            raise InputError(f"free must be finite SEW angles [rad]; got {free!r}")
        return np.ascontiguousarray(np.broadcast_to(value, (n_targets,)) if value.ndim else value.reshape(1))

    def solve_all(self, T_base_target: FloatArray, free: float | None = None) -> IKSolutions:
        """Every solution of one ``(4, 4)`` target at the SEW angle ``free`` [rad] (default 0)."""
        from ._verify import rotation_angle

        T = np.asarray(T_base_target, dtype=np.float64).reshape(1, 4, 4)
        count, q, ok, singular, within, norms, slots = self._run(T, self._psi(free, 1).reshape(1), True)
        keep = np.flatnonzero(ok[0, :count])
        # Fresh arrays of this call: frozen and wrapped without the checked constructor's copies.
        return IKSolutions._trusted(
            _frozen_float(q[0, keep]),
            tuple(self._LABELS[int(slots[i])] for i in keep),
            _frozen_bool(singular[0, keep]),
            _frozen_bool(within[0, keep]),
            _frozen_float(norms[0, keep, 0]),
            _frozen_float(rotation_angle(norms[0, keep, 1])),
            self.name,
            _frozen_bool(np.zeros(keep.size, bool)),
        )

    def solve_all_batch(self, T_base_target: FloatArray, free: Any = None) -> IKSolutionsBatch:
        """Every solution of ``(N, 4, 4)`` targets at SEW angles ``free`` (scalar or ``(N,)``)."""
        from ._verify import rotation_angle

        T = np.asarray(T_base_target, dtype=np.float64).reshape(-1, 4, 4)
        _, q, ok, singular, within, norms, _ = self._run(T, self._psi(free, T.shape[0]), False)
        return IKSolutionsBatch(
            q=np.where(ok[..., None], q, np.nan),
            valid=ok,
            labels=self._LABELS,
            singular=singular & ok,
            within_limits=within & ok,
            position_error=np.where(ok, norms[..., 0], np.nan),
            orientation_error=np.where(ok, rotation_angle(norms[..., 1]), np.nan),
            solver=self.name,
        )

    def solve(self, T_base_target: FloatArray, q0: FloatArray | None = None) -> IKResult:
        """The solution nearest ``q0``, the SEW angle first at ``q0``'s (0 without a seed).

        When no in-limit solution exists there, angles up to 1.6 rad away are tried, nearest first;
        then the numerical ``robust`` solver answers.
        """
        T = np.asarray(T_base_target, dtype=np.float64)
        seed = None if q0 is None else np.asarray(q0, dtype=np.float64)
        start = 0.0 if seed is None else float(self.sew_angle(seed))
        if not math.isfinite(start):
            start = 0.0
        ref = np.zeros(7) if seed is None else seed
        for step in _STEPS:
            found = self.solve_all(T, free=start + step)
            within = np.asarray(found.within_limits, bool)
            if not within.any():
                continue
            diff = (found.q - ref + np.pi) % (2.0 * np.pi) - np.pi
            best = int(np.argmin(np.where(within, np.linalg.norm(diff, axis=1), np.inf)))
            return IKResult(
                q=found.q[best],
                success=True,
                position_error=float(found.position_error[best]),
                orientation_error=float(found.orientation_error[best]),
                iterations=0,
                solver=self.name,
                message=f"closed-form solution at the SEW angle {start + step:.6g} rad",
                label=found.labels[best],
                singular=bool(found.singular[best]),
            )
        return get_solver(_FALLBACK).for_chain(self.chain).solve(T, seed)

    def self_motion(self, T_base_target: FloatArray, samples: int = 64) -> SelfMotion:
        """Sweep the SEW angle over (−π, π] and return the solution curves of one target.

        Raises:
            InputError: ``samples`` is not a positive integer.
        """
        if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
            raise InputError(f"samples must be a positive integer; got {samples!r}")
        values = np.linspace(-math.pi, math.pi, int(samples), endpoint=False)
        T = np.asarray(T_base_target, dtype=np.float64)
        batch = self.solve_all_batch(np.broadcast_to(T, (values.size, 4, 4)), values)
        q, valid, within, singular = _continue(
            np.array(batch.q), np.array(batch.valid), np.array(batch.within_limits), np.array(batch.singular)
        )
        return SelfMotion(self.free_joint, values, q, valid, within, singular, self.name)


def _rotation(k: FloatArray, theta: float) -> FloatArray:
    """R(k, θ) ``(3, 3)`` for a unit axis (Rodrigues)."""
    hat = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    out: FloatArray = np.eye(3) + math.sin(theta) * hat + (1.0 - math.cos(theta)) * (hat @ hat)
    return out
