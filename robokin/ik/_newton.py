"""Newton–Raphson inverse kinematics exactly as in Modern Robotics §6.2 (Algorithms p. 228–229).

This is the book's algorithm and nothing more: no damping, no step limit, no joint wrapping and
no joint limits. It converges quadratically near a regular solution, but from a poor guess it
may diverge, stall at a singularity or wind joints up to tens of radians (MR Exercise 6.12).
Use the ``"robust"`` solver for a default that practically always succeeds.

Body form (MR p. 228): with θ⁰ the initial guess and i = 0,

    [Vb] = log(T_sb⁻¹(θⁱ) T_sd),   stop if ‖ωb‖ ≤ εω and ‖vb‖ ≤ εv,   else θⁱ⁺¹ = θⁱ + Jb†(θⁱ) Vb.

Space form (MR p. 229): the same iteration with Vs = Ad_{T_sb(θⁱ)} Vb and the space Jacobian Js.
J† is the Moore–Penrose pseudoinverse. Twists are ordered (ω, v).
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from .._chain import Chain, JointType
from .._validate import transform_batch, vector_batch
from ..errors import ShapeError
from ..typing import ArrayLike, FloatArray, Frame
from ._base import IKResult, IKSolutions, IKSolver, IKStep, IKTrace, check_option_names, register_solver
from ._joints import periodic_joints, same_solution
from ._pose import pose_errors
from ._problem import TipModel
from ._settings import NewtonSettings
from ._tolerances import EPS_OMEGA, EPS_V, SAME_SOLUTION_NEWTON
from ._tolerances import NEWTON_MAX_ITERATIONS as MAX_ITERATIONS

__all__ = ["NewtonRaphson", "newton_raphson"]

_FORMS: tuple[Frame, Frame] = ("body", "space")
_OPTIONS = NewtonSettings.names()


def newton_raphson(
    chain: Chain,
    T_base_target: ArrayLike,
    q0: ArrayLike,
    *,
    form: Frame = "body",
    eps_omega: float = EPS_OMEGA,
    eps_v: float = EPS_V,
    max_iterations: int = MAX_ITERATIONS,
    trace: bool = False,
) -> IKResult:
    """Run the book's Newton–Raphson iteration (MR §6.2) from ``q0`` toward ``T_base_target``.

    The stopping test is on the error *twist* in the chosen frame, exactly as in the book:
    ‖ω‖ ≤ ``eps_omega`` and ‖v‖ ≤ ``eps_v``. ‖ω‖ is the orientation error angle; ‖v‖ is not the
    tip's position error (in the space form it is the velocity of the point at the base origin,
    so it grows with the distance of the tip from the base). ``success`` reports whether this
    test was met within ``max_iterations`` updates; joint limits are ignored and joints are not
    wrapped. The result's ``position_error`` [m] and ``orientation_error`` [rad] are the tip's
    actual errors (:func:`~robokin.ik.pose_errors`).

    Analytic solvers call this with tight tolerances to polish approximate closed-form answers.

    Args:
        chain: The chain.
        T_base_target: ``(4, 4)`` target pose T_sd of the tip in the base frame.
        q0: ``(n,)`` initial guess θ⁰ [rad or m].
        form: ``"body"`` (Vb, Jb; MR p. 228) or ``"space"`` (Vs, Js; MR p. 229).
        eps_omega: εω, tolerance on ‖ω‖ of the error twist [rad], > 0.
        eps_v: εv, tolerance on ‖v‖ of the error twist [m], > 0.
        max_iterations: Maximum number of updates θⁱ → θⁱ⁺¹, ≥ 0.
        trace: Record every iteration (θⁱ, T_sb(θⁱ), the twist and its norms) in ``trace``.

    Returns:
        The result; ``iterations`` is the number of updates performed.

    Raises:
        ShapeError, NonFiniteError, NotSE3Error: Bad target or initial guess.
        OptionError: ``form`` is not ``"body"`` or ``"space"``.
        InputError: Non-positive tolerance or negative ``max_iterations``.
    """
    target = transform_batch(T_base_target, "T_base_target")
    if target.shape != (4, 4):
        raise ShapeError("T_base_target", target.shape, "(4, 4)")
    guess = vector_batch(q0, chain.dof, "q0", what="initial joint values")
    if guess.shape != (chain.dof,):
        raise ShapeError("q0", guess.shape, f"({chain.dof},) initial joint values")
    settings = NewtonSettings(form=form, eps_omega=eps_omega, eps_v=eps_v, max_iterations=max_iterations)
    eps_w, eps_v = settings.eps_omega, settings.eps_v
    return _iterate(chain, target, guess, settings.form, eps_w, eps_v, settings.max_iterations, trace)


def _iterate(
    chain: Chain,
    target: FloatArray,
    q0: FloatArray,
    form: Frame,
    eps_omega: float,
    eps_v: float,
    max_iterations: int,
    record: bool,
) -> IKResult:
    from .._kernels import _lm
    from .._kernels._newton import newton_raphson as kernel

    tip = chain._cached(("tip-model",), lambda: TipModel.of(chain))
    params = np.zeros(_lm.P_SIZE)
    params[_lm.P_MIMIC] = float(tip.mapped)
    n = chain.dof
    rows = max_iterations + 1 if record else 1
    qs = np.empty((rows, n))
    poses = np.empty((rows, 4, 4))
    twists = np.empty((rows, 6))
    i, converged = kernel(
        tip.frames,
        tip.revolute,
        tip.pitch,
        tip.mimic,
        params,
        np.array(target, dtype=np.float64),
        np.array(q0, dtype=np.float64),
        form == "body",
        float(eps_omega),
        float(eps_v),
        int(max_iterations),
        record,
        qs,
        poses,
        twists,
    )
    last = i if record else 0
    q, T_base_tip, twist = qs[last], poses[last], twists[last]
    w_norm = float(np.linalg.norm(twist[:3]))
    v_norm = float(np.linalg.norm(twist[3:]))
    steps: list[IKStep] = []
    if record:
        for k in range(i + 1):
            w_k = float(np.linalg.norm(twists[k, :3]))
            v_k = float(np.linalg.norm(twists[k, 3:]))
            steps.append(IKStep(k, qs[k], poses[k], twists[k], w_k, v_k))
    position_error, orientation_error = pose_errors(T_base_tip, target)
    sub = "b" if form == "body" else "s"
    if converged:
        message = f"converged after {i} iterations: ‖ω{sub}‖ ≤ εω and ‖v{sub}‖ ≤ εv"
    else:
        message = (
            f"not converged after {i} iterations: ‖ω{sub}‖ = {w_norm:.3g} (εω = {eps_omega:g}), "
            f"‖v{sub}‖ = {v_norm:.3g} (εv = {eps_v:g})"
        )
    return IKResult(
        q=q,
        success=bool(converged),
        position_error=float(position_error),
        orientation_error=float(orientation_error),
        iterations=i,
        solver=NewtonRaphson.name,
        message=message,
        trace=IKTrace(form, tuple(steps)) if record else None,
    )


@register_solver
class NewtonRaphson(IKSolver):
    """The book's Newton–Raphson IK (MR §6.2), registered as ``"newton"``.

    ``chain.ik(T, q0, solver="newton", form="space", eps_omega=1e-3, eps_v=1e-4)`` runs
    :func:`newton_raphson` from ``q0`` (from q = 0 when ``q0`` is None). ``success`` means the
    book's stopping test on the error twist was met (see :func:`newton_raphson`); joint limits
    are ignored and joints are not wrapped, so the answer may lie outside the limits or at tens
    of radians. :meth:`solve_all` runs the iteration from q = 0 and from ``all_seeds − 1``
    random starts and keeps the distinct converged answers.

    Args:
        chain: The chain to solve for.
        form: ``"body"`` or ``"space"``.
        eps_omega: εω [rad].
        eps_v: εv [m].
        max_iterations: Maximum number of updates per run.
        trace: Record the iterations of :meth:`solve` in ``IKResult.trace``.
        all_seeds: Number of starts :meth:`solve_all` tries, ≥ 1.
        seed: Seed of the random starts of :meth:`solve_all`.
    """

    name: ClassVar[str] = "newton"

    def __init__(
        self,
        chain: Chain,
        *,
        form: Frame = "body",
        eps_omega: float = EPS_OMEGA,
        eps_v: float = EPS_V,
        max_iterations: int = MAX_ITERATIONS,
        trace: bool = False,
        all_seeds: int = 8,
        seed: int = 0,
    ) -> None:
        super().__init__(chain)
        settings = NewtonSettings(
            form=form,
            eps_omega=eps_omega,
            eps_v=eps_v,
            max_iterations=max_iterations,
            trace=trace,
            all_seeds=all_seeds,
            seed=seed,
        )
        self.settings = settings
        self.form: Frame = settings.form
        self.eps_omega = settings.eps_omega
        self.eps_v = settings.eps_v
        self.max_iterations = settings.max_iterations
        self.trace = settings.trace
        self.all_seeds = settings.all_seeds
        self.seed = settings.seed

    @classmethod
    def accepted_options(cls) -> frozenset[str]:
        """The keyword options of the class (see its docstring)."""
        return frozenset(_OPTIONS)

    @classmethod
    def for_chain(cls, chain: Chain, **options: Any) -> NewtonRaphson:
        """Prepare the solver; see the class docstring for the options.

        Raises:
            UnknownOptionError: An unknown option (an :class:`~robokin.InputError`).
            InputError: A bad value.
        """
        check_option_names(cls.name, options, _OPTIONS)
        return cls(chain, **options)

    def solve(self, T_base_target: FloatArray, q0: FloatArray | None = None) -> IKResult:
        """Newton–Raphson from ``q0`` (or q = 0); see :func:`newton_raphson`."""
        start = np.zeros(self.chain.dof) if q0 is None else np.asarray(q0, dtype=np.float64)
        return _iterate(
            self.chain,
            T_base_target,
            start,
            self.form,
            self.eps_omega,
            self.eps_v,
            self.max_iterations,
            self.trace,
        )

    def solve_all(self, T_base_target: FloatArray) -> IKSolutions:
        """The distinct converged answers from q = 0 and ``all_seeds − 1`` random starts.

        Random starts are uniform within the joint limits, revolute joints restricted to a 2π
        window (−π, π] where unlimited, prismatic joints to ±1 m where unlimited. Two answers
        are the same when every joint agrees within 1e-6 (revolute joints without screw pitch
        modulo 2π).
        """
        chain = self.chain
        n = chain.dof
        rng = np.random.default_rng(self.seed)
        revolute = np.array([t is JointType.REVOLUTE for t in chain.joint_types])
        low = np.where(np.isfinite(chain.lower), chain.lower, np.where(revolute, -np.pi, -1.0))
        high = np.where(np.isfinite(chain.upper), chain.upper, np.where(revolute, np.pi, 1.0))
        starts = [np.zeros(n)] + [rng.uniform(low, high) for _ in range(self.all_seeds - 1)]
        found: list[IKResult] = []
        periodic = periodic_joints(chain)
        for start in starts:
            result = _iterate(
                chain, T_base_target, start, self.form, self.eps_omega, self.eps_v, self.max_iterations, False
            )
            seen = any(same_solution(result.q, r.q, periodic, SAME_SOLUTION_NEWTON) for r in found)
            if result.success and not seen:
                found.append(result)
        q = np.array([r.q for r in found]).reshape(len(found), n)
        within = np.all((q >= chain.lower) & (q <= chain.upper), axis=1)
        return IKSolutions(
            q=q,
            labels=tuple(() for _ in found),
            singular=np.zeros(len(found), bool),
            within_limits=within,
            position_error=np.array([r.position_error for r in found]),
            orientation_error=np.array([r.orientation_error for r in found]),
            solver=self.name,
        )
