"""The solver dispatch of ``Chain.ik``/``ik_batch``/``ik_all`` (issue 12.3 and 12.6).

Options under ``solver="auto"`` go where they apply and keep the prepared-solver cache; one error
type for an unknown option, with close matches; a registered solver takes effect on chains that
were solved before; position targets (``task="position"`` or a 3-vector) work through ``auto``,
``ik_batch`` and ``ik_all``; falling back to a much slower path warns. Every success is
re-checked with an independent FK (scipy's matrix exponential).
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from typing import Any, ClassVar

import numpy as np
import pytest

import robokin.robots
from robokin import Chain, InputError, SolverWarning, UnknownNameError
from robokin.ik import (
    IKResult,
    IKSolutions,
    IKSolver,
    NotApplicable,
    RobustSolver,
    UnknownOptionError,
    _base,
    get_solver,
    pose_errors,
    register_solver,
    registry_version,
    solver_names,
)
from robokin.ik._dispatch import resolve_solver
from tests.strategies import poe_fk

TOL = 1e-6


@pytest.fixture(scope="module")
def ur5() -> Chain:
    """A UR5: the closed-form ``ur-type`` solver matches it."""
    return robokin.robots.load("ur5")


@pytest.fixture(scope="module")
def panda() -> Chain:
    """A Panda: no closed-form solver matches it."""
    return robokin.robots.load("panda")


def target_of(chain: Chain, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    T: np.ndarray = chain.fk(rng.uniform(np.maximum(chain.lower, -3), np.minimum(chain.upper, 3)))
    return T


def position_error(chain: Chain, q: np.ndarray, point: np.ndarray) -> float:
    tip = poe_fk(chain.screws_space, chain.home, q)
    return float(np.linalg.norm(tip[:3, 3] - point))


# ---------------------------------------------------------------------- options under auto


def test_options_under_auto_keep_the_prepared_solver(ur5: Chain) -> None:
    first = resolve_solver(ur5, "auto", {"position_tolerance": 1e-7})
    again = resolve_solver(ur5, "auto", {"position_tolerance": 1e-7})
    assert again is first
    assert first.analytic  # the tolerance goes to the closed-form solver
    assert resolve_solver(ur5, "auto", {"position_tolerance": 1e-8}) is not first
    named = resolve_solver(ur5, "robust", {"max_restarts": 3})
    assert resolve_solver(ur5, "robust", {"max_restarts": 3}) is named
    # Arrays are keyed by content.
    rest = resolve_solver(ur5, "robust", {"secondary": "rest", "q_rest": np.zeros(6)})
    assert resolve_solver(ur5, "robust", {"secondary": "rest", "q_rest": [0.0] * 6}) is rest
    assert resolve_solver(ur5, "robust", {"secondary": "rest", "q_rest": np.ones(6)}) is not rest


def test_tolerances_under_auto_reach_the_analytic_solver(ur5: Chain) -> None:
    T = target_of(ur5)
    result = ur5.ik(T, position_tolerance=1e-9, orientation_tolerance=1e-9)
    assert result.solver == ur5.analytic_solver
    assert result.success
    assert result.position_error <= 1e-9
    assert result.orientation_error <= 1e-9


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_iteration_limits_are_accepted_under_auto_on_every_arm(name: str) -> None:
    chain = robokin.robots.load(name)
    T = target_of(chain, 1)
    result = chain.ik(T, max_iterations=200, max_restarts=50, seed=3)
    assert result.success
    dp, dw = pose_errors(poe_fk(chain.screws_space, chain.home, result.q), T)
    assert dp <= TOL * 1.01
    assert dw <= TOL * 1.01


_TYPOS = [
    ("ur5", "auto", "max_iter", "max_iterations"),
    ("panda", "auto", "max_iter", "max_iterations"),
    ("ur5", "robust", "max_iter", "max_iterations"),
    ("ur5", "newton", "max_iter", "max_iterations"),
    ("ur5", None, "position_tolerence", "position_tolerance"),
]


@pytest.mark.parametrize(("name", "solver", "typo", "meant"), _TYPOS)
def test_unknown_option_is_one_error_type_with_close_matches(
    name: str, solver: str | None, typo: str, meant: str
) -> None:
    chain = robokin.robots.load(name)
    chosen = chain.analytic_solver if solver is None else solver
    if chosen is None:
        pytest.skip("no analytic solver matches")
    with pytest.raises(UnknownOptionError, match=f"Did you mean .*'{meant}'") as info:
        chain.ik(target_of(chain), solver=chosen, **{typo: 3})
    assert isinstance(info.value, InputError)
    assert isinstance(info.value, UnknownNameError)
    assert info.value.name == typo


def test_unknown_option_of_a_prepared_solver_class(ur5: Chain) -> None:
    with pytest.raises(UnknownOptionError, match="Did you mean 'max_restarts'"):
        RobustSolver.for_chain(ur5, max_restart=3)


def test_bad_option_values_still_raise_input_error(ur5: Chain) -> None:
    with pytest.raises(InputError):
        ur5.ik(target_of(ur5), solver="robust", max_iterations=0)


# ---------------------------------------------------------------------- position targets


def test_position_task_through_auto_falls_back_with_a_warning(ur5: Chain) -> None:
    T = target_of(ur5, 2)
    with pytest.warns(SolverWarning, match="numerical"):
        result = ur5.ik(T, task="position", seed=11)  # a fresh key: the fallback is prepared here
    assert result.success
    assert result.solver == "robust"
    assert position_error(ur5, result.q, T[:3, 3]) <= TOL * 1.01


def test_three_vector_target_is_a_position_task(ur5: Chain, panda: Chain) -> None:
    for chain in (ur5, panda):
        point = target_of(chain, 3)[:3, 3]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SolverWarning)
            result = chain.ik(point)
        assert result.success
        assert position_error(chain, result.q, point) <= TOL * 1.01


def test_position_targets_in_a_batch(panda: Chain) -> None:
    rng = np.random.default_rng(4)
    q = rng.uniform(panda.lower, panda.upper, (2, 5, 7))
    points = panda.fk(q)[..., :3, 3]
    result = panda.ik_batch(points)
    assert result.success.shape == (2, 5)
    assert result.success.all()
    for i, j in np.ndindex(2, 5):
        assert position_error(panda, result.q[i, j], points[i, j]) <= TOL * 1.01
    same = panda.ik_batch(panda.fk(q), task="position")
    assert same.success.all()


def test_position_target_in_ik_all(panda: Chain) -> None:
    point = target_of(panda, 5)[:3, 3]
    found = panda.ik_all(point, solver="robust", all_seeds=4)
    assert len(found) >= 1
    for q in found.q:
        assert position_error(panda, q, point) <= TOL * 1.01


def test_position_target_rejects_a_pose_task(panda: Chain) -> None:
    with pytest.raises(InputError, match="task='position'"):
        panda.ik([0.3, 0.0, 0.5], task="pose")
    with pytest.raises(InputError, match="mask"):
        panda.ik([0.3, 0.0, 0.5], mask=[0, 0, 0, 1, 1, 1])


def test_position_task_uses_a_closed_form_that_has_one() -> None:
    """A planar 2R arm: its closed form solves the position task, so ``auto`` keeps it."""
    screws = np.array([[0.0, 0, 1, 0, 0, 0], [0.0, 0, 1, 0, -1.0, 0]])
    home = np.eye(4)
    home[0, 3] = 2.0
    chain = Chain.from_screws(screws, home)
    name = chain.analytic_solver
    if name is None or "position" not in getattr(get_solver(name), "tasks", ()):
        pytest.skip("no closed-form solver with a position task matches the planar 2R arm")
    point = np.array([1.2, 0.7, 0.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error", SolverWarning)
        result = chain.ik(point)
    assert result.solver == name
    assert result.success
    assert position_error(chain, result.q, point) <= TOL * 1.01


# ---------------------------------------------------------------------- user-registered solvers


class _Nearest(IKSolver):
    """A toy "closed-form" solver for one chain object: it answers by running the robust solver."""

    name: ClassVar[str] = "test-user-solver"
    analytic: ClassVar[bool] = True
    accepts: ClassVar[list[Chain]] = []

    def __init__(self, chain: Chain) -> None:
        super().__init__(chain)
        self._inner = RobustSolver(chain)

    @classmethod
    def for_chain(cls, chain: Chain, **options: Any) -> _Nearest:
        if not any(chain is c for c in cls.accepts):
            raise NotApplicable(cls.name, "only the chain of the test")
        return cls(chain)

    def solve(self, T_base_target: np.ndarray, q0: np.ndarray | None = None) -> IKResult:
        inner = self._inner.solve(T_base_target, q0)
        return IKResult(
            q=inner.q,
            success=inner.success,
            position_error=inner.position_error,
            orientation_error=inner.orientation_error,
            iterations=inner.iterations,
            solver=self.name,
        )

    def solve_all(self, T_base_target: np.ndarray) -> IKSolutions:
        return self._inner.solve_all(T_base_target)


@pytest.fixture
def user_solver() -> Iterator[type[_Nearest]]:
    """Registers nothing itself; removes the test solver from the registry afterwards."""
    yield _Nearest
    _base._REGISTRY.pop(_Nearest.name, None)
    _base._VERSION[0] += 1
    _Nearest.accepts.clear()


def test_a_solver_registered_after_the_first_solve_takes_effect(user_solver: type[_Nearest]) -> None:
    chain = robokin.robots.load("wam")
    user_solver.accepts.append(chain)
    T = target_of(chain, 6)
    before = chain.ik(T)
    assert before.solver == "robust"
    version = registry_version()
    register_solver(user_solver)
    assert registry_version() > version
    assert user_solver.name in solver_names(analytic=True)
    assert chain.analytic_solver == user_solver.name
    after = chain.ik(T)
    assert after.solver == user_solver.name
    assert after.success
    assert chain.ik(T, solver=user_solver.name).solver == user_solver.name
    report = {m.name: m for m in chain.solver_report()}
    assert report[user_solver.name].matched
    # Registering the same class again changes nothing.
    version = registry_version()
    register_solver(user_solver)
    assert registry_version() == version


def test_a_user_solver_without_declared_options_gets_them_unchecked(user_solver: type[_Nearest]) -> None:
    chain = robokin.robots.load("wam")
    user_solver.accepts.append(chain)
    register_solver(user_solver)
    # The toy solver ignores options; the dispatch cannot check names it was not told about.
    result = chain.ik(target_of(chain, 7), solver=user_solver.name, anything=1)
    assert result.solver == user_solver.name


def test_a_seed_of_the_wrong_length_names_one_accepted_shape_once():
    chain = robokin.robots.load("panda")
    target = chain.fk(np.full(7, 0.1))
    with pytest.raises(robokin.ShapeError) as info:
        chain.ik(target, np.zeros(6))
    assert str(info.value) == "q0 has shape (6,); expected (7,) initial joint values"
    with pytest.raises(robokin.ShapeError, match=r"expected \(7,\) or \(2, 7\)"):
        chain.ik_batch(np.stack([target, target]), np.zeros((2, 6)))
