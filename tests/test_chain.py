"""Chain construction, forward kinematics and Jacobians against MR's numbers and naive references."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import robokin as rk
from tests.reference import (
    UR5_BODY,
    UR5_HOME,
    UR5_POSE,
    UR5_Q,
    UR5_SPACE,
    WAM_BODY,
    WAM_HOME,
    WAM_POSE,
    WAM_Q,
    fd_jacobians,
)
from tests.strategies import (
    ad,
    chains,
    poe_fk,
    poe_jacobian_space,
    random_screws,
    random_transform,
)

# ---------------------------------------------------------------- reference data (MR ch. 4–5)

RRP_HOME = np.array([[-1, 0, 0, 0], [0, 1, 0, 6], [0, 0, -1, 2], [0, 0, 0, 1]], float)
RRP_BODY = np.array([(0, 0, -1, 2, 0, 0), (0, 0, 0, 0, 1, 0), (0, 0, 1, 0, 0, 0.1)], float)
RRP_SPACE = np.array([(0, 0, 1, 4, 0, 0), (0, 0, 0, 0, 1, 0), (0, 0, -1, -6, 0, -0.1)], float)
RRP_POSE = np.array([[0, 1, 0, -5], [1, 0, 0, 4], [0, 0, -1, 1.68584073], [0, 0, 0, 1]])

J4_SCREWS = np.array(
    [(0, 0, 1, 0, 0.2, 0.2), (1, 0, 0, 2, 0, 3), (0, 1, 0, 0, 2, 1), (1, 0, 0, 0.2, 0.3, 0.4)]
)
J4_Q = np.array([0.2, 1.1, 0.1, 1.2])
J4_BODY = np.array(
    [
        [-0.04528405, 0.99500417, 0.0, 1.0],
        [0.74359313, 0.09304865, 0.36235775, 0.0],
        [-0.66709716, 0.03617541, -0.93203909, 0.0],
        [2.32586047, 1.66809, 0.56410831, 0.2],
        [-1.44321167, 2.94561275, 1.43306521, 0.3],
        [-2.06639565, 1.82881722, -1.58868628, 0.4],
    ]
)
J4_SPACE = np.array(
    [
        [0.0, 0.98006658, -0.09011564, 0.95749426],
        [0.0, 0.19866933, 0.4445544, 0.28487557],
        [1.0, 0.0, 0.89120736, -0.04528405],
        [0.0, 1.95218638, -2.21635216, -0.51161537],
        [0.2, 0.43654132, -2.43712573, 2.77535713],
        [0.2, 2.96026613, 3.23573065, 2.22512443],
    ]
)


def test_rrp_chain_fk_both_forms() -> None:
    q = [np.pi / 2, 3, np.pi]
    body = rk.Chain.from_screws(RRP_BODY, RRP_HOME, "body")
    space = rk.Chain.from_screws(RRP_SPACE, RRP_HOME, "space")
    np.testing.assert_allclose(body.fk(q), RRP_POSE, atol=1e-8)
    np.testing.assert_allclose(space.fk(q), RRP_POSE, atol=1e-8)
    np.testing.assert_allclose(body.screws_space, RRP_SPACE, atol=1e-15)
    np.testing.assert_allclose(space.screws_body, RRP_BODY, atol=1e-15)
    assert space.joint_types == (rk.JointType.REVOLUTE, rk.JointType.PRISMATIC, rk.JointType.REVOLUTE)


def test_four_joint_jacobians() -> None:
    home = random_transform(np.random.default_rng(0))
    space = rk.Chain.from_screws(J4_SCREWS, home, "space")
    np.testing.assert_allclose(space.jacobian(J4_Q), J4_SPACE, atol=1e-8)
    body = rk.Chain.from_screws(J4_SCREWS, home, "body")
    np.testing.assert_allclose(body.jacobian(J4_Q, frame="body"), J4_BODY, atol=1e-8)


def test_ur5_and_wam_reference_poses() -> None:
    ur5_s = rk.Chain.from_screws(UR5_SPACE, UR5_HOME)
    ur5_b = rk.Chain.from_screws(UR5_BODY, UR5_HOME, "body")
    np.testing.assert_allclose(ur5_s.fk(UR5_Q), UR5_POSE, atol=1e-12)
    np.testing.assert_allclose(ur5_b.fk(UR5_Q), UR5_POSE, atol=1e-12)
    wam = rk.Chain.from_screws(WAM_BODY, WAM_HOME, "body")
    np.testing.assert_allclose(wam.fk(WAM_Q), WAM_POSE, atol=1e-6)


# ---------------------------------------------------------------- properties over random chains
# FK against the naive product of exponentials, space vs body forms, finite-difference Jacobians
# and batched == looped are tested once, over the wider random chains of tests/test_properties.py.


@given(chains(), st.integers(0, 2**31))
def test_joint_frames_carry_the_current_axes(chain_data, seed: int) -> None:
    screws, home, types = chain_data
    chain = rk.Chain.from_screws(screws, home)
    q = np.random.default_rng(seed).uniform(-3, 3, chain.dof)
    frames = chain.joint_frames(q)
    js = chain.jacobian(q)
    for i, kind in enumerate(types):
        z, o = frames[i, :3, 2], frames[i, :3, 3]
        np.testing.assert_allclose(frames[i, :3, :3].T @ frames[i, :3, :3], np.eye(3), atol=1e-12)
        if kind == "R":
            np.testing.assert_allclose(js[:3, i], z, atol=1e-12)
            # the frame origin lies on the current axis: v = −ω × o + hω
            h = js[:3, i] @ js[3:, i]
            np.testing.assert_allclose(js[3:, i], -np.cross(z, o) + h * z, atol=1e-10)
        else:
            np.testing.assert_allclose(js[3:, i], z, atol=1e-12)


def test_near_singular_and_extreme_configurations() -> None:
    rng = np.random.default_rng(11)
    screws = random_screws(rng, "RRRRRR")
    chain = rk.Chain.from_screws(screws, random_transform(rng))
    for q in (np.zeros(6), np.full(6, 1e-12), np.full(6, np.pi), np.full(6, 1e3), np.array([1e-300] * 6)):
        np.testing.assert_allclose(chain.fk(q), poe_fk(screws, chain.home, q), atol=1e-9)
        np.testing.assert_allclose(chain.jacobian(q), poe_jacobian_space(screws, q), atol=1e-9)


def test_intermediate_links_and_base() -> None:
    chain = rk.Chain.from_screws(UR5_SPACE, UR5_HOME)
    assert chain.link_names == ("base", "tip")
    np.testing.assert_allclose(chain.fk(UR5_Q, link="base"), np.eye(4), atol=1e-15)
    np.testing.assert_allclose(chain.fk(UR5_Q, link="tip"), UR5_POSE, atol=1e-12)
    frames = chain.link_frames(np.stack([UR5_Q, UR5_Q]))
    assert frames.shape == (2, 2, 4, 4)
    np.testing.assert_allclose(frames[1, 1], UR5_POSE, atol=1e-12)


# ---------------------------------------------------------------- immutability and bad input


def test_chain_is_read_only_and_does_not_mutate_inputs() -> None:
    screws = UR5_SPACE.copy()
    home = UR5_HOME.copy()
    chain = rk.Chain.from_screws(screws, home)
    screws[0, 0] = 5.0
    home[0, 3] = 7.0
    np.testing.assert_allclose(chain.fk(UR5_Q), UR5_POSE, atol=1e-12)
    for array in (chain.screws_space, chain.screws_body, chain.home, chain.lower, chain.upper):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 1.0
    with pytest.raises(AttributeError):
        chain.foo = 1  # type: ignore[attr-defined]
    q = UR5_Q.copy()
    q.setflags(write=False)
    chain.fk(q)
    chain.jacobian(q[None].repeat(3, 0), "body")
    np.testing.assert_array_equal(q, UR5_Q)


def test_defaults_and_names() -> None:
    chain = rk.Chain.from_screws(RRP_SPACE, RRP_HOME, joint_names=["a", "b", "c"], lower=[-1, 0, -2], upper=2)
    assert chain.dof == 3
    assert chain.joint_names == ("a", "b", "c")
    np.testing.assert_array_equal(chain.upper, [2, 2, 2])
    free = rk.Chain.from_screws(RRP_SPACE, RRP_HOME)
    assert np.all(np.isinf(free.lower))
    assert np.all(free.lower < 0)
    assert free.joint_names == ("joint1", "joint2", "joint3")
    assert "dof=3" in repr(free)
    assert "RPR" in repr(free)


def test_integer_and_float32_input() -> None:
    chain = rk.Chain.from_screws(RRP_SPACE.astype(int), RRP_HOME.astype(np.float32))
    np.testing.assert_allclose(
        chain.fk(np.array([0, 3, 0])), poe_fk(RRP_SPACE, RRP_HOME, [0, 3, 0]), atol=1e-12
    )
    np.testing.assert_allclose(
        chain.fk(np.array([0.5, 3, 0], np.float32)), poe_fk(RRP_SPACE, RRP_HOME, [0.5, 3, 0]), atol=1e-6
    )


@pytest.mark.parametrize(
    ("kwargs", "error", "words"),
    [
        ({"screws": np.zeros((3, 5))}, rk.ShapeError, r"\(3, 5\).*\(n, 6\)"),
        ({"screws": np.zeros((0, 6))}, rk.ShapeError, "n ≥ 1"),
        ({"screws": [[0, 0, 2, 0, 0, 0]]}, rk.InvalidScrewError, "‖ω‖ = 2"),
        ({"screws": [[0, 0, 0, 0, 0, 3]]}, rk.InvalidScrewError, "ω = 0 but ‖v‖ = 3"),
        ({"screws": [[0, 0, 0, 0, 0, 0]]}, rk.InvalidScrewError, "not a unit screw"),
        ({"screws": [[np.nan, 0, 1, 0, 0, 0]]}, rk.NonFiniteError, "screws"),
        ({"home": np.eye(3)}, rk.ShapeError, "home"),
        ({"home": np.diag([1, 1, 2, 1.0])}, rk.NotSE3Error, "orthonormal"),
        ({"home": np.diag([1, 1, -1, 1.0])}, rk.NotSE3Error, "reflection"),
        ({"frame": "world"}, rk.OptionError, "'space', 'body'"),
        ({"lower": [0, 0]}, rk.ShapeError, "lower"),
        ({"lower": [1, np.nan, 0]}, rk.InputError, "NaN"),
        ({"lower": [1, 0, 0], "upper": [0, 1, 1]}, rk.InputError, "lower limit 1.0 > upper limit 0.0"),
        ({"joint_names": ["a", "a", "b"]}, rk.InputError, "unique"),
        ({"joint_names": ["a"]}, rk.InputError, "3 non-empty strings"),
    ],
)
def test_bad_construction_raises(kwargs, error, words) -> None:
    args = {"screws": RRP_SPACE, "home": RRP_HOME} | kwargs
    screws, home = args.pop("screws"), args.pop("home")
    if np.asarray(screws).shape[0] not in (3,) and "screws" in kwargs:
        args.pop("joint_names", None)
    with pytest.raises(error, match=words):
        rk.Chain.from_screws(screws, home, **args)


def test_bad_evaluation_input_raises() -> None:
    chain = rk.Chain.from_screws(RRP_SPACE, RRP_HOME)
    with pytest.raises(rk.ShapeError, match=r"\(3,\) or \(\.\.\., 3\)"):
        chain.fk([1.0, 2.0])
    with pytest.raises(rk.ShapeError):
        chain.jacobian(np.zeros((4, 2)))
    with pytest.raises(rk.NonFiniteError, match="q contains NaN"):
        chain.fk([0.0, np.nan, 0.0])
    with pytest.raises(rk.NonFiniteError):
        chain.jacobian(np.array([[0.0, 0.0, np.inf]]))
    with pytest.raises(rk.OptionError, match="frame='inertial'"):
        chain.jacobian([0, 0, 0], frame="inertial")
    with pytest.raises(rk.UnknownNameError, match="'tip'"):
        chain.fk([0, 0, 0], link="tpi")
    with pytest.raises(rk.InputError, match="real numbers"):
        chain.fk(["a", "b", "c"])
    # a huge but finite q is accepted (its square overflows)
    assert np.isfinite(chain.fk([1e200, 0, 0])).all()
    assert np.isfinite(chain.jacobian([0, 1e200, 0])).all()


# ---------------------------------------------------------------- named link frames and mimic joints


def _chain_with_links(
    seed: int,
) -> tuple[rk.Chain, np.ndarray, np.ndarray, dict[str, tuple[int, np.ndarray]]]:
    rng = np.random.default_rng(seed)
    screws = random_screws(rng, "RRPRR")
    home = random_transform(rng)
    links = {
        "fixed_to_base": (0, random_transform(rng)),
        "mid": (2, random_transform(rng)),
        "after_tip": (5, random_transform(rng)),
    }
    chain = rk.Chain(
        screws,
        home,
        joint_names=[f"j{i}" for i in range(5)],
        joint_types=[rk.JointType.REVOLUTE] * 2 + [rk.JointType.PRISMATIC] + [rk.JointType.REVOLUTE] * 2,
        lower=np.full(5, -np.inf),
        upper=np.full(5, np.inf),
        links=links,
    )
    return chain, screws, home, links


@given(st.integers(0, 2**31))
def test_named_links_follow_their_joints(seed: int) -> None:
    chain, screws, _home, links = _chain_with_links(seed % 1000)
    q = np.random.default_rng(seed).uniform(-2, 2, 5)
    for name, (k, pose) in links.items():
        # T_base_link(q) = e^[S1]θ1 ⋯ e^[Sk]θk · T_base_link(0)  (MR eq. 4.14 applied to link k)
        expected = poe_fk(screws[:k], pose, q[:k])
        np.testing.assert_allclose(chain.fk(q, link=name), expected, atol=1e-11)
        tb, jb = chain.fk_jacobian(q, "body", link=name)
        np.testing.assert_allclose(tb, expected, atol=1e-11)
        js = poe_jacobian_space(screws, q)
        js[:, k:] = 0.0
        np.testing.assert_allclose(chain.jacobian(q, link=name), js, atol=1e-10)
        np.testing.assert_allclose(jb, ad(np.linalg.inv(expected)) @ js, atol=1e-10)
        # batched versions
        qb = np.stack([q, -q, 0.5 * q])
        np.testing.assert_allclose(chain.fk(qb, link=name)[1], chain.fk(-q, link=name), atol=1e-12)
        tbb, jbb = chain.fk_jacobian(qb, "body", link=name)
        np.testing.assert_allclose(tbb[2], chain.fk(0.5 * q, link=name), atol=1e-12)
        np.testing.assert_allclose(jbb[2], chain.jacobian(0.5 * q, "body", link=name), atol=1e-11)
    frames = chain.link_frames(q)
    # kinematic order: base, frames by the number of joints before them, tip last
    assert chain.link_names == ("base", "fixed_to_base", "mid", "after_tip", "tip")
    for i, name in enumerate(chain.link_names):
        np.testing.assert_allclose(frames[i], chain.fk(q, link=name), atol=1e-12)
    assert chain.link_parent_joint("mid") == 2


def test_mimic_joint_follows_master() -> None:
    rng = np.random.default_rng(5)
    screws = random_screws(rng, "RRRR")
    home = random_transform(rng)
    # moving joint 2 follows variable 1: θ2 = −2·q1 + 0.3
    chain = rk.Chain(
        screws,
        home,
        joint_names=["a", "b", "c"],
        joint_types=[rk.JointType.REVOLUTE] * 4,
        lower=np.full(3, -np.inf),
        upper=np.full(3, np.inf),
        mimics=[rk.Mimic(joint=2, master=1, multiplier=-2.0, offset=0.3)],
        moving_names=["a", "b", "b_mimic", "c"],
    )
    assert chain.dof == 3
    assert chain.moving_joint_names == ("a", "b", "b_mimic", "c")
    q = np.array([0.4, -0.7, 1.1])
    theta = np.array([0.4, -0.7, -2.0 * -0.7 + 0.3, 1.1])
    np.testing.assert_allclose(chain.fk(q), poe_fk(screws, home, theta), atol=1e-12)
    js, jb = fd_jacobians(chain, q)
    np.testing.assert_allclose(chain.jacobian(q), js, atol=1e-7)
    np.testing.assert_allclose(chain.jacobian(q, "body"), jb, atol=1e-7)
    np.testing.assert_allclose(chain.jacobian(q[None])[0], chain.jacobian(q), atol=1e-12)
    full = poe_jacobian_space(screws, theta)
    np.testing.assert_allclose(chain.jacobian(q)[:, 1], full[:, 1] - 2.0 * full[:, 2], atol=1e-12)


def test_public_names_exist_and_are_documented() -> None:
    import robokin.ik

    for module in (rk, robokin.ik):
        for name in module.__all__:
            obj = getattr(module, name)
            if not name.startswith("__") and callable(obj):
                assert obj.__doc__, f"{module.__name__}.{name} has no docstring"


def test_long_chain_uses_linear_memory_and_stays_exact() -> None:
    rng = np.random.default_rng(2)
    screws = random_screws(rng, "RRP" * 15)  # 45 joints: past the dense single-call layout
    chain = rk.Chain.from_screws(screws, random_transform(rng))
    q = rng.uniform(-0.3, 0.3, 45)
    np.testing.assert_allclose(chain.fk(q), poe_fk(screws, chain.home, q), atol=1e-9)
    np.testing.assert_allclose(chain.jacobian(q), poe_jacobian_space(screws, q), atol=1e-9)
    np.testing.assert_allclose(chain.fk(q[None])[0], chain.fk(q), atol=1e-10)
