"""Path IK: continuity, subdivision, failed waypoints, limits, and loop closure (MR §6.4)."""

from __future__ import annotations

import numpy as np
import pytest

from robokin import Chain, InputError, ShapeError
from robokin.ik import PathResult, loop_closure_error, pose_errors, solve_path
from tests.reference import UR5_HOME, UR5_SPACE, WAM_BODY, WAM_HOME
from tests.strategies import poe_fk

TOL = 1e-6


def ur5() -> Chain:
    return Chain.from_screws(UR5_SPACE, UR5_HOME, lower=-2 * np.pi, upper=2 * np.pi)


def wam() -> Chain:
    return Chain.from_screws(WAM_BODY, WAM_HOME, "body")


def planar(n: int, lower: float | np.ndarray = -np.inf, upper: float | np.ndarray = np.inf) -> Chain:
    screws = np.array([[0.0, 0, 1, 0, -float(i), 0] for i in range(n)])
    home = np.eye(4)
    home[0, 3] = float(n)
    return Chain.from_screws(screws, home, lower=lower, upper=upper)


def circle(chain: Chain, q0: np.ndarray, radius: float, count: int) -> np.ndarray:
    """A closed circle of tip positions in the base y-z plane at the orientation of fk(q0)."""
    start = chain.fk(q0)
    poses = np.repeat(start[None], count, axis=0)
    s = np.linspace(0.0, 2 * np.pi, count)
    poses[:, 1, 3] += radius * (np.cos(s) - 1.0)
    poses[:, 2, 3] += radius * np.sin(s)
    return poses


def line(start: np.ndarray, offset: np.ndarray, count: int) -> np.ndarray:
    poses = np.repeat(start[None], count, axis=0)
    poses[:, :3, 3] += np.linspace(0.0, 1.0, count)[:, None] * offset
    return poses


def assert_reached(chain: Chain, result: PathResult, targets: np.ndarray) -> None:
    for i in np.flatnonzero(result.success):
        dp, dw = pose_errors(poe_fk(chain.screws_space, chain.home, result.q[i]), targets[i])
        assert dp <= TOL
        assert dw <= TOL
        assert np.all(result.q[i] >= chain.lower)
        assert np.all(result.q[i] <= chain.upper)


def test_dense_path_is_continuous() -> None:
    chain = ur5()
    q0 = np.array([0.3, -1.0, 1.4, -0.6, 0.9, 0.3])
    targets = line(chain.fk(q0), np.array([0.15, 0.1, -0.2]), 60)
    result = solve_path(chain, targets, q0, max_joint_step=0.1)
    assert result.all_succeeded
    assert result.success.all()
    assert len(result) == 60
    assert result.q.shape == (60, 6)
    assert_reached(chain, result, targets)
    steps = np.abs(np.diff(np.vstack((q0, result.q)), axis=0)).max(axis=1)
    np.testing.assert_allclose(result.joint_step, steps)
    assert steps.max() <= 0.1
    assert np.all(result.substeps == 1)
    assert np.all(np.sign(result.q[:, 2]) == np.sign(q0[2]))  # the elbow stays on its side


def test_sparse_waypoints_are_subdivided() -> None:
    chain = ur5()
    q0 = np.array([0.3, -1.0, 1.4, -0.6, 0.9, 0.3])
    offset = np.array([0.15, 0.1, -0.15])
    targets = line(chain.fk(q0), offset, 3)
    result = solve_path(chain, targets, q0, max_joint_step=0.05)
    assert result.all_succeeded
    assert result.substeps[1:].min() > 1
    assert_reached(chain, result, targets)
    dense = solve_path(chain, line(chain.fk(q0), offset, 201), q0, max_joint_step=0.05)
    # Subdividing follows the same branch as tracking the dense path.
    np.testing.assert_allclose(result.q[-1], dense.q[-1], atol=1e-4)


def test_unreachable_stretch_is_reported_and_the_path_resumes() -> None:
    chain = ur5()
    q0 = np.array([0.3, -1.0, 1.4, -0.6, 0.9, 0.3])
    targets = line(chain.fk(q0), np.array([0.0, 0.1, 0.0]), 30)
    targets[10:14, :3, 3] += (3.0, 0.0, 0.0)  # four waypoints far out of reach
    result = solve_path(chain, targets, q0, max_joint_step=0.1, max_subdivisions=3)
    assert result.failed_waypoints == (10, 11, 12, 13)
    assert not result.success[10:14].any()
    assert result.success[:10].all()
    assert result.success[14:].all()
    assert_reached(chain, result, targets)
    assert result.joint_step[14] <= 0.1  # resumed from waypoint 9, continuously


def test_pressing_against_a_limit_stays_continuous() -> None:
    # A planar 3R arm (redundant for a planar position) tracks a line while its null-space
    # objective pulls joint 2 toward −2 rad, below its limit 0.3: joint 2 stays on the limit and
    # the other two joints take over, continuously, without the jumps of a naively clamped step.
    lower = np.array([-np.pi, 0.3, -np.pi])
    upper = np.array([np.pi, 1.5, np.pi])
    chain = planar(3, lower, upper)
    q0 = np.array([0.2, 0.8, 0.4])
    targets = line(chain.fk(q0), np.array([-1.0, 0.8, 0.0]), 80)
    result = solve_path(
        chain,
        targets,
        q0,
        max_joint_step=0.1,
        mask=(0, 0, 0, 1, 1, 0),
        secondary="rest",
        q_rest=np.array([0.5, -2.0, 0.5]),
    )
    assert result.all_succeeded
    np.testing.assert_allclose(result.q[:, 1], 0.3)  # pinned on the limit all along
    assert np.abs(np.diff(result.q, axis=0)).max() <= 0.1
    for q, target in zip(result.q, targets, strict=True):
        tip = poe_fk(chain.screws_space, chain.home, q)
        assert np.linalg.norm(tip[:3, 3] - target[:3, 3]) <= TOL
        assert np.all(q >= lower)
        assert np.all(q <= upper)


def test_no_branch_jump_when_the_branch_runs_into_a_limit() -> None:
    # 2R arm at radius 1.5 m sweeping its polar angle; the elbow-down branch (q2 < 0) needs
    # q1 = φ + 0.72 rad, which passes joint 1's upper limit 2.0 at φ ≈ 1.28, while the
    # elbow-up branch stays within the limits. The path must fail rather than flip branches.
    chain = planar(2, np.array([-0.2, -3.0]), np.array([2.0, 3.0]))
    phi = np.linspace(1.0, 1.6, 25)
    targets = np.repeat(np.eye(4)[None], 25, axis=0)
    targets[:, 0, 3], targets[:, 1, 3] = 1.5 * np.cos(phi), 1.5 * np.sin(phi)
    q2 = -np.arccos((1.5**2 - 2.0) / 2.0)
    q0 = np.array([phi[0] - np.arctan2(np.sin(q2), 1.0 + np.cos(q2)), q2])
    result = solve_path(chain, targets, q0, task="position")
    assert result.success[0]
    ok = result.success
    assert np.all(result.q[ok, 1] < 0.0)  # never on the other branch
    failed = np.array(result.failed_waypoints)
    assert failed.size > 0
    assert np.all(phi[failed] > 1.27)


def test_loop_closes_for_a_non_redundant_arm() -> None:
    chain = ur5()
    q0 = np.array([0.3, -1.0, 1.4, -0.6, 0.9, 0.3])
    result = solve_path(chain, circle(chain, q0, 0.15, 100), q0)
    assert result.all_succeeded
    closure = loop_closure_error(chain, result)
    assert closure.closed
    assert closure.max_joint_gap <= 1e-6
    assert closure.position_gap <= 2 * TOL


def test_loop_need_not_close_for_a_redundant_arm() -> None:
    chain = wam()
    q0 = np.array([0.2, 0.7, -0.3, -1.4, 0.4, 0.6, -0.2])
    result = solve_path(chain, circle(chain, q0, 0.15, 100), q0)
    assert result.all_succeeded
    closure = loop_closure_error(chain, result, joint_tolerance=1e-3)
    assert closure.position_gap <= 2 * TOL
    assert closure.orientation_gap <= 2 * TOL
    assert not closure.closed
    assert closure.max_joint_gap > 1e-2
    assert len(closure.joint_gap) == 7


def test_loop_closure_wraps_full_turns() -> None:
    chain = planar(2)
    path = np.array([[0.1, 0.2], [1.0, 0.5], [0.1 + 2 * np.pi, 0.2]])
    closure = loop_closure_error(chain, path)
    assert closure.closed
    assert closure.max_joint_gap <= 1e-12


def test_bad_arguments() -> None:
    chain = planar(2)
    targets = np.repeat(chain.fk([0.1, 0.2])[None], 3, axis=0)
    with pytest.raises(ShapeError):
        solve_path(chain, targets[0], [0.1, 0.2])
    with pytest.raises(ShapeError):
        solve_path(chain, targets, [0.1, 0.2, 0.3])
    with pytest.raises(InputError):
        solve_path(chain, targets, [0.1, 0.2], max_joint_step=0.0)
    with pytest.raises(InputError):
        solve_path(chain, targets, [0.1, 0.2], max_subdivisions=-1)
    with pytest.raises(InputError, match="accepted"):
        solve_path(chain, targets, [0.1, 0.2], colour="red")
    with pytest.raises(ShapeError):
        loop_closure_error(chain, np.zeros((1, 2)))
    result = solve_path(chain, targets, [0.1, 0.2], task="position")
    with pytest.raises(ValueError, match="read-only"):
        result.q[0, 0] = 1.0
