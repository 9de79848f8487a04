"""Chain keywords that hand over to the optional parts: free= / self_motion (7R arms),
collision= on ik, ik_all and solve_path."""

from __future__ import annotations

import numpy as np
import pytest

import robokin
import robokin.robots
from robokin.ik import pose_errors, solve_path
from tests.third_party import ERD_ARMS, erd_arm, erd_package_dirs, erd_path


@pytest.fixture(scope="module")
def panda() -> robokin.Chain:
    return robokin.robots.load("panda")


def _draws(chain: robokin.Chain, count: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(chain.lower, chain.upper, size=(count, chain.dof))


def test_ik_all_with_the_free_parameter_finds_the_drawn_configuration(panda: robokin.Chain) -> None:
    qs = _draws(panda, 20, 3)
    for q in qs:
        found = panda.ik_all(panda.fk(q), free=q[6])
        assert found.solver == "free-joint"
        assert np.abs(found.q - q).max(axis=1).min() < 1e-9
        np.testing.assert_allclose(found.q[:, 6], q[6], atol=1e-12)
        for row in found.q:
            position, angle = pose_errors(panda.fk(row), panda.fk(q))
            assert position < 1e-9
            assert angle < 1e-9
    batch = panda.ik_all(panda.fk(qs), free=qs[:, 6])
    assert isinstance(batch, robokin.ik.IKSolutionsBatch)
    for i, q in enumerate(qs):
        single = panda.ik_all(panda.fk(q), free=q[6])
        assert batch.counts[i] == len(single)


def test_self_motion_curves_reach_the_target(panda: robokin.Chain) -> None:
    q = _draws(panda, 1, 5)[0]
    target = panda.fk(q)
    motion = panda.self_motion(target, 12)
    curves = motion.curves()
    assert curves
    for curve in curves:
        for row in curve[np.all(np.isfinite(curve), axis=1)]:
            position, angle = pose_errors(panda.fk(row), target)
            assert position < 1e-8
            assert angle < 1e-8


def test_auto_does_not_pick_the_opt_in_solvers(panda: robokin.Chain) -> None:
    q = _draws(panda, 1, 7)[0]
    assert panda.ik(panda.fk(q), q).solver == "robust"
    report = {m.name: m for m in panda.solver_report()}
    assert not report["free-joint"].matched
    assert "solver='free-joint'" in report["free-joint"].reason
    assert panda.ik(panda.fk(q), q, solver="free-joint").success


def test_free_parameter_needs_the_free_joint_solver(panda: robokin.Chain) -> None:
    with pytest.raises(robokin.InputError, match="free-joint"):
        panda.ik_all(panda.fk(np.zeros(7)), free=0.1, solver="robust")
    with pytest.raises(robokin.NotApplicable):
        robokin.robots.load("ur5").ik_all(np.eye(4), free=0.0)


def test_collision_free_only_needs_a_checker() -> None:
    ur5 = robokin.robots.load("ur5")
    with pytest.raises(robokin.InputError, match="collision"):
        ur5.ik_all(ur5.fk(np.full(6, 0.3)), collision_free_only=True)


def test_collision_keywords_reach_the_checker() -> None:
    pytest.importorskip("coal", reason="collision checks need the collision extra")
    from robokin.collision import CollisionChecker

    arm = erd_arm("ur5")
    assert arm is ERD_ARMS["ur5"]
    chain = robokin.Chain.from_urdf(erd_path(arm.urdf), arm.base, arm.tip, package_dirs=erd_package_dirs())
    checker = CollisionChecker(chain, srdf=erd_path(arm.srdf))
    free = [q for q in _draws(chain, 40, 11) if not checker.in_collision(q)]
    q = free[0]
    target = chain.fk(q)
    flagged = chain.ik_all(target, collision=checker)
    assert flagged.in_collision is not None
    assert flagged.in_collision.shape == (len(flagged),)
    for row, hit in zip(flagged.q, flagged.in_collision, strict=True):
        assert bool(hit) == checker.in_collision(row)
    kept = chain.ik_all(target, collision=checker, collision_free_only=True)
    assert not kept.in_collision.any()
    assert len(kept) == int((~flagged.in_collision).sum())
    answer = chain.ik(target, q, collision=checker)
    assert answer.success
    assert not checker.in_collision(answer.q)
    path = solve_path(chain, np.stack([target, chain.fk(free[1])]), q, collision=checker)
    assert path.collision is not None
    assert path.collision.waypoint_in_collision.shape == (2,)


def test_the_solvers_accessors_rebuild_every_frame() -> None:
    """poe_model, mimic_map and frame_placement are what the IK kernels read: T = R_k(A q + b) L."""
    from pathlib import Path

    from robokin._kernels._poe import running_frames

    fixtures = Path(__file__).parent / "fixtures"
    mimicking = robokin.Chain.from_urdf(fixtures / "collision" / "mimic_arm.urdf")
    gripper = robokin.Chain.from_urdf(fixtures / "gripper_arm.urdf", tip="left_finger")
    plain = robokin.robots.load("ur5")
    assert plain.mimic_map is None
    assert mimicking.mimic_map is not None
    assert mimicking.mimic_map[0].shape == (3, 2)
    rng = np.random.default_rng(4)
    for chain in (mimicking, gripper, plain):
        model = chain.poe_model
        m = model.steps.shape[0]
        for q in rng.uniform(-1.0, 1.0, (5, chain.dof)):
            mapped = chain.mimic_map
            moving = q if mapped is None else mapped[0] @ q + mapped[1]
            running = np.empty((m + 1, 4, 4))
            running_frames(model.first_frame, model.steps, model.revolute, model.pitch, moving, running)
            for link in chain.link_names:
                k, local = chain.frame_placement(link)
                np.testing.assert_allclose(running[k] @ local, chain.fk(q, link), atol=1e-12)
        k, local = chain.frame_placement()
        assert (k, local.tolist()) == (chain.frame_placement(chain.tip_link)[0], np.eye(4).tolist())
        assert not local.flags.writeable
        with pytest.raises(robokin.UnknownNameError):
            chain.frame_placement("no_such_link")
