"""Collision-aware IK (flagging, filtering, steering) and joint-path checks."""

from __future__ import annotations

import numpy as np
import pytest

import robokin as rk
from robokin.ik import IKSolutionsBatch, pose_errors
from tests.third_party import erd_arm, erd_package_dirs, erd_path

pytest.importorskip("coal", reason="the collision extra is not installed (pip install 'robokin[collision]')")

from robokin.collision import (
    CollisionChecker,
    Obstacle,
    PathCollision,
    check_path,
    collision_free_ik,
    flag_solutions,
    ik_all,
)
from tests.test_collision import _pose, planar_arm, slider


def _vendor(name: str) -> CollisionChecker:
    arm = erd_arm(name)
    chain = rk.Chain.from_urdf(erd_path(arm.urdf), arm.base, arm.tip, package_dirs=erd_package_dirs())
    if not chain.collisions:
        pytest.skip("Chain.from_urdf does not read <collision> elements yet")
    assert arm.srdf is not None
    return CollisionChecker(chain, srdf=erd_path(arm.srdf))


@pytest.fixture(scope="module")
def ur5() -> CollisionChecker:
    return _vendor("ur5")


@pytest.fixture(scope="module")
def panda() -> CollisionChecker:
    return _vendor("panda")


def _free_configs(checker: CollisionChecker, count: int, seed: int) -> np.ndarray:
    chain = checker.chain
    q = np.random.default_rng(seed).uniform(chain.lower, chain.upper, (4 * count, chain.dof))
    return q[~checker.in_collision(q)][:count]


def _reached(chain: rk.Chain, q: np.ndarray, target: np.ndarray) -> bool:
    dp, dw = pose_errors(chain.fk(q), target)
    return bool(
        dp <= 1e-6 and dw <= 1e-6 and np.all(q >= chain.lower - 1e-12) and np.all(q <= chain.upper + 1e-12)
    )


def test_ik_all_flags_and_drops_colliding_branches(ur5: CollisionChecker) -> None:
    chain = ur5.chain
    rng = np.random.default_rng(0)
    some_flagged = False
    for q in rng.uniform(chain.lower, chain.upper, (15, chain.dof)):
        target = chain.fk(q)
        flagged = ik_all(chain, target, ur5)
        plain = chain.ik_all(target)
        np.testing.assert_array_equal(flagged.q, plain.q)
        assert flagged.in_collision.tolist() == [ur5.in_collision(x) for x in plain.q]
        some_flagged |= bool(flagged.in_collision.any())
        kept = ik_all(chain, target, ur5, collision_free_only=True)
        assert len(kept) == int((~flagged.in_collision).sum())
        assert not kept.in_collision.any()
        assert not ur5.in_collision(kept.q).any() if len(kept) else True
        assert plain.in_collision is None
    assert some_flagged


def test_flag_solutions_of_a_batch(ur5: CollisionChecker) -> None:
    chain = ur5.chain
    q = np.random.default_rng(1).uniform(chain.lower, chain.upper, (3, chain.dof))
    singles = [chain.ik_all(t) for t in chain.fk(q)]
    k = max(len(s) for s in singles)
    shape = (3, k)
    qq = np.full((3, k, chain.dof), np.nan)
    valid = np.zeros(shape, bool)
    for i, s in enumerate(singles):
        qq[i, : len(s)] = s.q
        valid[i, : len(s)] = True
    batch = IKSolutionsBatch(
        q=qq,
        valid=valid,
        labels=tuple(("slot",) for _ in range(k)),
        singular=np.zeros(shape, bool),
        within_limits=valid,
        position_error=np.where(valid, 0.0, np.nan),
        orientation_error=np.where(valid, 0.0, np.nan),
        solver="test",
    )
    flagged = flag_solutions(ur5, batch)
    for i, s in enumerate(singles):
        assert flagged.in_collision[i, : len(s)].tolist() == ur5.in_collision(s.q).tolist()
    kept = flag_solutions(ur5, batch, collision_free_only=True)
    np.testing.assert_array_equal(kept.valid, valid & ~flagged.in_collision)
    assert np.isnan(kept.q[~kept.valid]).all()


def test_analytic_ik_returns_the_nearest_collision_free_branch(ur5: CollisionChecker) -> None:
    chain = ur5.chain
    targets = chain.fk(_free_configs(ur5, 25, 2))
    for target in targets:
        result = collision_free_ik(chain, target, np.zeros(chain.dof), ur5)
        assert result.success
        assert not ur5.in_collision(result.q)
        assert _reached(chain, result.q, target)


def test_numerical_ik_never_reports_a_colliding_answer(panda: CollisionChecker) -> None:
    chain = panda.chain
    targets = chain.fk(_free_configs(panda, 12, 3))
    successes = 0
    for target in targets:
        result = collision_free_ik(chain, target, None, panda, collision_restarts=10)
        if result.success:
            successes += 1
            assert not panda.in_collision(result.q)
            assert _reached(chain, result.q, target)
    assert successes >= 11


def test_obstacle_on_the_first_answer_is_avoided(panda: CollisionChecker) -> None:
    chain = panda.chain
    q_start = np.array([0.3, -0.4, 0.2, -2.0, 0.1, 1.8, 0.5])
    target = chain.fk(q_start)
    first = chain.ik(target, q_start)
    assert first.success
    # A ball around the elbow of the answer the solver gives first.
    elbow = chain.fk(first.q, "panda_link4")[:3, 3]
    checker = CollisionChecker(
        chain, srdf=panda.disabled_pairs, obstacles=[Obstacle.sphere("ball", 0.06, elbow)]
    )
    assert checker.in_collision(first.q)
    result = collision_free_ik(chain, target, q_start, checker)
    assert result.success, result.message
    assert not checker.in_collision(result.q)
    assert _reached(chain, result.q, target)


def test_unreachable_target_is_not_a_success(ur5: CollisionChecker) -> None:
    chain = ur5.chain
    far = _pose(5.0, 0.0, 0.0)
    result = collision_free_ik(chain, far, None, ur5)
    assert not result.success


def test_every_answer_colliding_gives_failure_with_the_attempt() -> None:
    chain = slider(0.1)
    wall = Obstacle.box("wall", (0.2, 1.0, 1.0), _pose(1.0))
    checker = CollisionChecker(chain, obstacles=[wall])
    target = chain.fk([1.0])  # the carriage inside the wall
    result = collision_free_ik(chain, target, [0.0], checker, collision_restarts=3)
    assert not result.success
    assert "collides" in result.message
    assert checker.in_collision(result.q)


def test_collision_ik_bad_arguments(ur5: CollisionChecker) -> None:
    other = planar_arm()
    with pytest.raises(rk.InputError, match="different chain"):
        collision_free_ik(other, np.eye(4), None, ur5)
    with pytest.raises(rk.InputError, match="needs collision"):
        collision_free_ik(ur5.chain, np.eye(4), None, None)
    with pytest.raises(rk.InputError, match="collision_restarts"):
        collision_free_ik(ur5.chain, np.eye(4), None, ur5, collision_restarts=-1)
    with pytest.raises(rk.InputError, match="CollisionChecker"):
        ik_all(ur5.chain, np.eye(4), "checker")  # type: ignore[arg-type]


# ---------------------------------------------------------------------------- paths


def test_path_check_reports_the_first_colliding_waypoint() -> None:
    checker = CollisionChecker(planar_arm())
    path = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 1.0], [0.0, 2.8, 2.8], [0.0, 0.0, 0.0]])
    result = check_path(checker, path, substeps=0)
    assert isinstance(result, PathCollision)
    assert not result.collision_free
    assert result.waypoint_in_collision.tolist() == [False, False, True, False]
    assert result.segment == 2
    assert result.fraction == 0.0
    np.testing.assert_array_equal(result.q, path[2])
    assert ("l1", "l3") in result.pairs
    assert result.checked == 4


def test_path_check_finds_a_collision_between_free_waypoints() -> None:
    chain = slider(0.1)
    wall = Obstacle.box("wall", (0.02, 1.0, 1.0), _pose(1.0))
    checker = CollisionChecker(chain, obstacles=[wall])
    path = np.array([[0.0], [2.0]])
    assert check_path(checker, path, substeps=0).collision_free
    hit = check_path(checker, path, substeps=9)
    assert not hit.collision_free
    assert hit.segment == 0
    assert hit.fraction == pytest.approx(0.5)
    assert hit.waypoint_in_collision.tolist() == [False, False]
    assert hit.checked == 11
    # max_step refines where substeps alone would miss it.
    fine = check_path(checker, path, substeps=1, max_step=0.01)
    assert not fine.collision_free
    assert fine.q is not None
    assert checker.in_collision(fine.q)
    # The first colliding sub-step is the first one whose cube reaches the wall.
    assert fine.q[0] == pytest.approx(1.0 - 0.01 - 0.05, abs=0.011)


def test_path_check_collision_free_and_bad_input() -> None:
    checker = CollisionChecker(planar_arm())
    free = check_path(checker, np.zeros((3, 3)))
    assert free.collision_free
    assert free.segment is None
    assert free.q is None
    assert free.pairs == ()
    assert free.checked == 3 + 2 * 8
    with pytest.raises(rk.ShapeError):
        check_path(checker, np.zeros((3, 2)))
    with pytest.raises(rk.InputError, match="substeps"):
        check_path(checker, np.zeros((3, 3)), substeps=-1)
    with pytest.raises(rk.InputError, match="max_step"):
        check_path(checker, np.zeros((3, 3)), max_step=0.0)
