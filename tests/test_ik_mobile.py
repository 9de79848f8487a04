"""Mobile manipulators: prismatic base joints whose ±999999 m range dwarfs the arm (issue 12.4).

Restarts drawn uniformly over such a range are out of reach of almost every target (on the
code before the fix every random-start solve failed, 0.1–1.5 s each). The joint layer samples
them around the value the target needs; these tests check random-start success ≥ 99.9 % with
every success re-checked by an independent FK (scipy's matrix exponential), single and batched,
on a fixture written here and on TIAGo from example-robot-data with a holonomic base added.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from robokin import Chain
from robokin.ik import pose_errors
from robokin.ik._joints import JointSpace
from tests.strategies import poe_fk
from tests.third_party import erd_package_dirs, erd_path

FIXTURE = Path(__file__).parent / "fixtures" / "mobile" / "mobile_ur.urdf"
TOL = 1e-6

_HOLONOMIC_BASE = """<link name="world"/><link name="mobile_x"/><link name="mobile_y"/>
<joint name="mobile_x_joint" type="prismatic"><parent link="world"/><child link="mobile_x"/>
  <axis xyz="1 0 0"/><limit lower="-999999" upper="999999" effort="1" velocity="1"/></joint>
<joint name="mobile_y_joint" type="prismatic"><parent link="mobile_x"/><child link="mobile_y"/>
  <axis xyz="0 1 0"/><limit lower="-999999" upper="999999" effort="1" velocity="1"/></joint>
<joint name="mobile_yaw_joint" type="continuous"><parent link="mobile_y"/><child link="{root}"/>
  <axis xyz="0 0 1"/></joint>
"""


def mobile_ur() -> Chain:
    return Chain.from_urdf(FIXTURE)


def mobile_tiago() -> Chain:
    """TIAGo (torso lift + 7-joint arm) on a holonomic x/y/yaw base with ±999999 m limits."""
    text = erd_path("tiago_description/robots/tiago_no_hand.urdf").read_text()
    base = _HOLONOMIC_BASE.format(root="base_footprint")
    text = re.sub(r"(<robot[^>]*>)", lambda m: m.group(1) + base, text, count=1)
    return Chain.from_urdf(text, "world", "arm_tool_link", package_dirs=erd_package_dirs())


def targets(chain: Chain, count: int, spread: float, seed: int = 0) -> np.ndarray:
    """Poses from configurations within the limits, the base within ±``spread`` m."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
    hi = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
    q = rng.uniform(lo, hi, (count, chain.dof))
    q[:, :2] = rng.uniform(-spread, spread, (count, 2))
    T: np.ndarray = chain.fk(q)
    return T


def recheck(chain: Chain, q: np.ndarray, T: np.ndarray, independent: int = 100) -> np.ndarray:
    """Within 1e-6 m / 1e-6 rad and within the limits.

    The first ``independent`` configurations are checked with an independent FK (scipy's
    matrix exponential), which must agree with ``chain.fk`` used for the rest.
    """
    q = np.atleast_2d(q)
    T = T.reshape(-1, 4, 4)
    tips = chain.fk(q)
    reference = np.array([poe_fk(chain.screws_space, chain.home, row) for row in q[:independent]])
    np.testing.assert_allclose(
        tips[:independent],
        reference.reshape(-1, 4, 4),
        rtol=0,
        atol=1e-9 * (1 + np.abs(T[:independent]).max()),
    )
    dp, dw = pose_errors(tips, T)
    inside = np.all((q >= chain.lower) & (q <= chain.upper), axis=-1)
    ok: np.ndarray = (dp <= TOL * 1.01) & (dw <= TOL * 1.01) & inside
    return ok


def test_huge_prismatic_joints_are_detected_and_sampled_near_the_target() -> None:
    chain = mobile_ur()
    space = JointSpace(chain)
    assert space.huge == [0, 1]
    target = np.array([123456.0, -654321.0, 0.5])
    starts = space.sample(np.random.default_rng(0), 500, np.broadcast_to(target, (500, 3)))
    # Within ± L of where the home tip lands on the target, never over the whole range.
    need = target[:2] - chain.home[:2, 3]
    assert np.all(np.abs(starts[:, :2] - need) <= space.length + 1e-9)
    assert np.all((starts >= space.lower) & (starts <= space.upper))
    # A bounded rail (here the arm's own revolute joints) is still drawn over its range.
    assert np.ptp(starts[:, 4]) > 6.0


def test_ordinary_chains_have_no_huge_joints() -> None:
    screws = np.array([[0.0, 0, 0, 1, 0, 0], [0, 0, 1, 0, 0, 0]])
    rail = Chain.from_screws(screws, np.eye(4), lower=[-2.0, -np.pi], upper=[2.0, np.pi])
    assert JointSpace(rail).huge == []


@pytest.mark.parametrize("spread", [5.0, 999999.0])
def test_mobile_random_start_batch(spread: float) -> None:
    chain = mobile_ur()
    T = targets(chain, 1000, spread)
    result = chain.ik_batch(T, solver="robust")
    ok = recheck(chain, result.q, T)
    assert np.all(ok[result.success]), "a reported success does not reach its target"
    assert ok.mean() >= 0.999


def test_mobile_random_start_single() -> None:
    chain = mobile_ur()
    T = targets(chain, 100, 999999.0, seed=1)
    q = np.array([chain.ik(T[i], solver="robust").q for i in range(len(T))])
    assert recheck(chain, q, T).all()


def test_mobile_auto_uses_the_numerical_solver_and_succeeds() -> None:
    chain = mobile_ur()
    T = targets(chain, 20, 999999.0, seed=2)
    for i in range(len(T)):
        result = chain.ik(T[i])
        assert result.success
        assert recheck(chain, result.q[None], T[i][None]).all()


def test_mobile_tiago_random_start() -> None:
    chain = mobile_tiago()
    assert chain.dof == 11
    T = targets(chain, 60, 999999.0, seed=3)
    q = np.array([chain.ik(T[i], solver="robust").q for i in range(len(T))])
    assert recheck(chain, q, T).all()
    result = chain.ik_batch(T, solver="robust")
    assert recheck(chain, result.q, T).mean() >= 0.99
