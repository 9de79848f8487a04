"""Tests of ``Chain.from_urdf``: kinematics against yourdfpy and scipy, trees, mimics, bad input.

References are independent of robokin: yourdfpy's own scene-graph transforms (after
``update_cfg``), transforms composed here with scipy's ``Rotation`` from the rpy/xyz written in
the test, and central finite differences of ``fk`` for Jacobians.
"""

from __future__ import annotations

import io
import math
import re
import time
from pathlib import Path

import numpy as np
import pytest
import yourdfpy
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import robokin
from robokin import Chain, UnknownNameError, UnsupportedJointError, URDFError, XacroError
from robokin._urdf import MAX_MOVING_JOINTS
from robokin._urdf._structure import urdf_structure
from tests.reference import fd_jacobians

FIXTURES = Path(__file__).parent / "fixtures"
GRIPPER = FIXTURES / "gripper_arm.urdf"
TWO_ARMS = FIXTURES / "two_arms.urdf"
TOL = 1e-10


# ----------------------------------------------------------------------------- references


def reference(source: str | Path) -> yourdfpy.URDF:
    """yourdfpy's model with its scene graph (its own forward kinematics)."""
    if isinstance(source, Path):
        return yourdfpy.URDF.load(str(source), build_scene_graph=True, load_meshes=False)
    return yourdfpy.URDF.load(io.BytesIO(source.encode()), build_scene_graph=True, load_meshes=False)


def reference_pose(model: yourdfpy.URDF, values: dict[str, float], link: str, base: str) -> np.ndarray:
    model.update_cfg(values)
    return np.asarray(model.get_transform(frame_to=link, frame_from=base))


def sample(chain: Chain, rng: np.random.Generator) -> np.ndarray:
    lo = np.where(np.isfinite(chain.lower), chain.lower, -math.pi)
    hi = np.where(np.isfinite(chain.upper), chain.upper, math.pi)
    return rng.uniform(lo, hi)


def check_jacobians(chain: Chain, q: np.ndarray, link: str | None = None) -> None:
    js, jb = fd_jacobians(chain, q, link)
    np.testing.assert_allclose(chain.jacobian(q, "space", link=link), js, atol=1e-7)
    np.testing.assert_allclose(chain.jacobian(q, "body", link=link), jb, atol=1e-7)


def check_against_yourdfpy(chain: Chain, source: str | Path, seed: int, count: int = 10) -> None:
    """fk of every chain frame equals yourdfpy's transform from the chain's base."""
    model = reference(source)
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q = sample(chain, rng)
        values = dict(zip(chain.joint_names, q, strict=True))
        for link in chain.link_names:
            expected = reference_pose(model, values, link, chain.base_link)
            np.testing.assert_allclose(chain.fk(q, link=link), expected, atol=TOL, err_msg=link)


def transform(xyz, rpy) -> np.ndarray:
    """URDF origin: translation xyz, then fixed-axis roll, pitch, yaw (R = Rz Ry Rx)."""
    t = np.eye(4)
    t[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()
    t[:3, 3] = xyz
    return t


def urdf(body: str, name: str = "test") -> str:
    return f'<?xml version="1.0"?>\n<robot name="{name}">\n{body}\n</robot>\n'


def links(*names: str) -> str:
    return "".join(f'<link name="{n}"/>' for n in names)


def joint(name, kind, parent, child, xyz="0 0 0", rpy="0 0 0", axis="0 0 1", extra="", limit=True) -> str:
    lim = '<limit lower="-2" upper="2" effort="1" velocity="1"/>' if limit and kind != "fixed" else ""
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{lim}{extra}</joint>'
    )


def serial(kinds: list[str], extras: dict[int, str] | None = None) -> str:
    """A serial chain l0 → l1 → … with joints j1 … of the given types."""
    extras = extras or {}
    body = links(*(f"l{i}" for i in range(len(kinds) + 1)))
    for i, kind in enumerate(kinds, start=1):
        body += joint(
            f"j{i}",
            kind,
            f"l{i - 1}",
            f"l{i}",
            xyz=f"0.1 0.2 {0.1 * i}",
            rpy="0.3 -0.2 0.5",
            axis="0 1 0" if i % 2 else "1 0 0",
            extra=extras.get(i, ""),
        )
    return urdf(body)


# ----------------------------------------------------------------------------- random serial chains


@st.composite
def serial_urdfs(draw: st.DrawFn):
    """A random serial URDF (string) with its joint specs, at least one moving joint."""
    n = draw(st.integers(1, 6))
    floats = st.floats(-1.0, 1.0, allow_nan=False)
    angles = st.floats(-math.pi, math.pi, allow_nan=False)
    kinds = draw(
        st.lists(
            st.sampled_from(["revolute", "continuous", "prismatic", "fixed"]), min_size=n, max_size=n
        ).filter(lambda ks: any(k != "fixed" for k in ks))
    )
    specs = []
    body = unit_body = links(*(f"l{i}" for i in range(n + 1)))
    for i, kind in enumerate(kinds, start=1):
        xyz = [draw(floats) for _ in range(3)]
        rpy = [draw(angles) for _ in range(3)]
        direction = np.array([draw(floats) for _ in range(3)])
        if np.linalg.norm(direction) < 0.1:
            direction = np.array([0.0, 0.0, 1.0])
        scale = draw(st.floats(0.2, 5.0))
        axis = direction * scale
        unit = direction / np.linalg.norm(direction)
        specs.append((kind, xyz, rpy, unit))
        origin = {"xyz": " ".join(map(repr, xyz)), "rpy": " ".join(map(repr, rpy))}
        body += joint(f"j{i}", kind, f"l{i - 1}", f"l{i}", axis=" ".join(map(repr, axis.tolist())), **origin)
        unit_body += joint(
            f"j{i}", kind, f"l{i - 1}", f"l{i}", axis=" ".join(map(repr, unit.tolist())), **origin
        )
    # yourdfpy moves a prismatic joint by q times its axis without normalising it, so it is given
    # the same robot written with unit axes.
    return urdf(body), urdf(unit_body), specs


def scipy_fk(specs, q_moving: np.ndarray) -> list[np.ndarray]:
    """Poses of l0 … ln composed from the specs with scipy (independent of robokin and yourdfpy)."""
    poses = [np.eye(4)]
    it = iter(q_moving)
    for kind, xyz, rpy, axis in specs:
        t = poses[-1] @ transform(xyz, rpy)
        if kind in ("revolute", "continuous"):
            motion = np.eye(4)
            motion[:3, :3] = Rotation.from_rotvec(axis * next(it)).as_matrix()
            t = t @ motion
        elif kind == "prismatic":
            motion = np.eye(4)
            motion[:3, 3] = axis * next(it)
            t = t @ motion
        poses.append(t)
    return poses


@settings(max_examples=40)
@given(serial_urdfs(), st.integers(0, 2**32 - 1))
def test_random_serial_chains_match_scipy_and_yourdfpy(case, seed):
    text, unit_text, specs = case
    chain = Chain.from_urdf(text)
    moving = [s for s in specs if s[0] != "fixed"]
    assert chain.dof == len(moving)
    assert chain.base_link == "l0"
    assert chain.tip_link == f"l{len(specs)}"
    types = ["prismatic" if s[0] == "prismatic" else "revolute" for s in moving]
    assert [str(t) for t in chain.joint_types] == types
    rng = np.random.default_rng(seed)
    q = sample(chain, rng)
    poses = scipy_fk(specs, q)
    for i, pose in enumerate(poses):
        np.testing.assert_allclose(chain.fk(q, link=f"l{i}"), pose, atol=TOL)
    np.testing.assert_allclose(
        chain.fk(np.zeros(chain.dof)), scipy_fk(specs, np.zeros(chain.dof))[-1], atol=TOL
    )
    check_against_yourdfpy(chain, unit_text, seed, count=2)
    check_jacobians(chain, q)
    check_jacobians(chain, q, link=f"l{len(specs) // 2}")


def test_origin_rpy_is_fixed_axis_roll_pitch_yaw():
    rpy, xyz = (0.3, -1.1, 2.0), (0.5, -0.25, 1.0)
    text = urdf(
        links("a", "b", "c")
        + joint("f", "fixed", "a", "b", xyz=" ".join(map(str, xyz)), rpy=" ".join(map(str, rpy)))
        + joint("j", "revolute", "b", "c")
    )
    chain = Chain.from_urdf(text)
    expected = np.eye(4)
    cr, sr, cp, sp, cy, sy = (f(a) for a in rpy for f in (math.cos, math.sin))
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    expected[:3, :3] = rz @ ry @ rx
    expected[:3, 3] = xyz
    np.testing.assert_allclose(chain.home, expected, atol=1e-14)
    # The revolute joint turns about z of its own frame: ω = R e_z, through the point xyz.
    np.testing.assert_allclose(chain.screws_space[0, :3], expected[:3, 2], atol=1e-14)
    np.testing.assert_allclose(chain.screws_space[0, 3:], -np.cross(expected[:3, 2], xyz), atol=1e-14)


# ----------------------------------------------------------------------------- trees


def test_gripper_arm_chains_for_each_tip():
    tcp = Chain.from_urdf(GRIPPER, tip="tcp")
    assert tcp.joint_names == ("joint1", "joint2", "joint3")
    assert set(tcp.link_names) == {
        "base_link",
        "link1",
        "link2",
        "link3",
        "camera_link",
        "flange",
        "hand",
        "tcp",
    }
    assert tcp.link_parent_joint("camera_link") == 2
    assert tcp.link_parent_joint("hand") == 3
    check_against_yourdfpy(tcp, GRIPPER, seed=1)
    left = Chain.from_urdf(GRIPPER, tip="left_finger")
    assert left.joint_names == ("joint1", "joint2", "joint3", "left_finger_joint")
    assert [str(t) for t in left.joint_types] == ["revolute"] * 3 + ["prismatic"]
    assert "tcp" in left.link_names
    assert "right_finger" not in left.link_names
    check_against_yourdfpy(left, GRIPPER, seed=2)
    # The tcp frame is the same rigid attachment in both chains.
    q = np.array([0.3, -0.4, 0.9])
    np.testing.assert_allclose(left.fk(np.append(q, 0.02), link="tcp"), tcp.fk(q), atol=TOL)


def test_gripper_arm_without_tip_lists_the_leaves():
    with pytest.raises(URDFError, match="4 leaf links") as info:
        Chain.from_urdf(GRIPPER)
    for leaf in ("camera_link", "tcp", "left_finger", "right_finger"):
        assert repr(leaf) in str(info.value)
    assert "gripper_arm.urdf" in str(info.value)


def _off_path_reference(model: yourdfpy.URDF, values: dict[str, float], stand_ins: dict[str, tuple]) -> None:
    """yourdfpy's configuration for a chain whose stand-in variables follow off-path masters."""
    cfg = dict(values)
    for name, (master, multiplier, offset) in stand_ins.items():
        cfg[master] = (cfg.pop(name) - offset) / multiplier
    model.update_cfg(cfg)


def test_mimic_whose_master_is_off_the_path_is_a_variable():
    with pytest.warns(robokin.URDFWarning, match="'left_finger_joint', which is not on the path"):
        right = Chain.from_urdf(GRIPPER, tip="right_finger")
    assert right.joint_names == ("joint1", "joint2", "joint3", "right_finger_joint")
    model = reference(GRIPPER)
    master = model.joint_map["left_finger_joint"].limit
    assert (right.lower[3], right.upper[3]) == (master.lower, master.upper)  # multiplier 1, offset 0
    rng = np.random.default_rng(4)
    for _ in range(10):
        q = sample(right, rng)
        _off_path_reference(
            model,
            dict(zip(right.joint_names, q, strict=True)),
            {"right_finger_joint": ("left_finger_joint", 1, 0)},
        )
        for link in right.link_names:
            expected = np.asarray(model.get_transform(frame_to=link, frame_from=right.base_link))
            np.testing.assert_allclose(right.fk(q, link=link), expected, atol=TOL, err_msg=link)
        check_jacobians(right, q)


# Two followers on the path of a master on a side branch: the first stands in, the second follows it.
OFF_PATH = urdf(
    links("l0", "l1", "l2", "side", "l3", "tip")
    + joint("j1", "revolute", "l0", "l1", xyz="0 0 0.2")
    + joint("j2", "revolute", "l1", "l2", xyz="0 0 0.3", axis="0 1 0")
    + joint("master", "revolute", "l2", "side", xyz="0 0.1 0", axis="1 0 0")
    + joint(
        "f1",
        "revolute",
        "l2",
        "l3",
        xyz="0.3 0 0",
        axis="0 1 0",
        extra='<mimic joint="master" multiplier="-0.5" offset="0.2"/>',
    )
    + joint(
        "f2",
        "prismatic",
        "l3",
        "tip",
        xyz="0.2 0 0",
        axis="1 0 0",
        extra='<mimic joint="master" multiplier="0.1" offset="-0.05"/>',
    )
)


def test_followers_of_an_off_path_master_share_one_variable():
    with pytest.warns(robokin.URDFWarning, match="'f1' mimics 'master', which is not on the path"):
        chain = Chain.from_urdf(OFF_PATH, tip="tip")
    assert chain.joint_names == ("j1", "j2", "f1")
    assert chain.moving_joint_names == ("j1", "j2", "f1", "f2")
    # master's range [-2, 2] through q = -0.5 q_master + 0.2, and its velocity limit 1 times 0.5
    np.testing.assert_allclose([chain.lower[2], chain.upper[2]], [-0.8, 1.2], atol=1e-15)
    assert chain.velocity_limits[2] == 0.5
    model = reference(OFF_PATH)
    rng = np.random.default_rng(5)
    for _ in range(10):
        q = sample(chain, rng)
        _off_path_reference(
            model, dict(zip(chain.joint_names, q, strict=True)), {"f1": ("master", -0.5, 0.2)}
        )
        for link in chain.link_names:
            expected = np.asarray(model.get_transform(frame_to=link, frame_from=chain.base_link))
            np.testing.assert_allclose(chain.fk(q, link=link), expected, atol=TOL, err_msg=link)
        check_jacobians(chain, q)
    T = chain.fk(q)
    result = chain.ik(T[:3, 3], q0=q + 0.05)  # 3 variables: the tip position
    assert result.success


def test_off_path_master_with_multiplier_zero_is_refused():
    text = OFF_PATH.replace('multiplier="-0.5" offset="0.2"', 'multiplier="0" offset="0.2"')
    with pytest.raises(URDFError, match="multiplier 0") as info:
        Chain.from_urdf(text, tip="tip")
    assert info.value.element == "f1"


def test_folded_fixed_joints_leave_no_zero_columns():
    chain = Chain.from_urdf(GRIPPER, tip="tcp")
    assert chain.screws_space.shape == (3, 6)
    jac = chain.jacobian(np.array([0.2, 0.5, -0.7]))
    assert np.linalg.norm(jac, axis=0).min() > 0.5
    # Home pose of tcp = product of the fixture's origins (composed here with scipy).
    expected = (
        transform((0, 0, 0.3), (0, 0, 0))
        @ transform((0.02, 0, 0.2), (0.1, 0.2, 0.3))
        @ transform((0.25, 0, 0), (0, 0, 0))
        @ transform((0.1, 0, 0), (0, math.pi / 2, 0))
        @ transform((0, 0, 0.05), (0, 0, math.pi / 4))
        @ transform((0, 0, 0.1), (0, 0, 0))
    )
    np.testing.assert_allclose(chain.home, expected, atol=TOL)
    camera = (
        transform((0, 0, 0.3), (0, 0, 0))
        @ transform((0.02, 0, 0.2), (0.1, 0.2, 0.3))
        @ transform((0.05, 0.05, 0.1), (0, -0.4, 1.2))
    )
    np.testing.assert_allclose(chain.fk(np.zeros(3), link="camera_link"), camera, atol=TOL)


def test_two_arms_on_one_torso():
    left = Chain.from_urdf(TWO_ARMS, tip="left_tool")
    right = Chain.from_urdf(TWO_ARMS, tip="right_tool")
    assert left.joint_names == ("torso_joint", "left_j1", "left_j2", "left_j3")
    assert right.joint_names == ("torso_joint", "right_j1", "right_j2", "right_j3")
    assert left.lower[0] == -math.inf
    assert left.upper[0] == math.inf
    assert "head" in left.link_names
    assert "right_base" in left.link_names
    assert "right_link1" not in left.link_names
    check_against_yourdfpy(left, TWO_ARMS, seed=3)
    check_against_yourdfpy(right, TWO_ARMS, seed=4)
    rng = np.random.default_rng(5)
    for _ in range(3):
        check_jacobians(left, sample(left, rng))
        check_jacobians(right, sample(right, rng), link="right_link2")
    with pytest.raises(URDFError, match="3 leaf links"):
        Chain.from_urdf(TWO_ARMS)


def test_base_other_than_the_root():
    chain = Chain.from_urdf(TWO_ARMS, base="left_base", tip="left_tool")
    assert chain.joint_names == ("left_j1", "left_j2", "left_j3")
    np.testing.assert_allclose(chain.fk(np.zeros(3), link="left_base"), np.eye(4), atol=TOL)
    # Links rigidly attached to the base upwards (torso, head, the other arm's mount) come along;
    # world hangs behind the torso joint, which is not on the path.
    assert {"torso", "head", "right_base"} <= set(chain.link_names)
    assert "world" not in chain.link_names
    model = reference(TWO_ARMS)
    rng = np.random.default_rng(6)
    for _ in range(10):
        q = sample(chain, rng)
        values = {"torso_joint": rng.uniform(-3, 3), **dict(zip(chain.joint_names, q, strict=True))}
        for link in chain.link_names:
            expected = reference_pose(model, values, link, "left_base")
            np.testing.assert_allclose(chain.fk(q, link=link), expected, atol=TOL, err_msg=link)
    torso_chain = Chain.from_urdf(TWO_ARMS, base="torso", tip="right_tool")
    assert torso_chain.joint_names == ("right_j1", "right_j2", "right_j3")
    check_against_yourdfpy(torso_chain, TWO_ARMS, seed=7)


# ----------------------------------------------------------------------------- mimic joints

MIMIC = urdf(
    links("l0", "l1", "l2", "l3", "l4", "l5")
    + joint("j1", "revolute", "l0", "l1", xyz="0 0 0.2")
    + joint("j2", "revolute", "l1", "l2", xyz="0 0 0.3", axis="0 1 0")
    + joint(
        "j3",
        "revolute",
        "l2",
        "l3",
        xyz="0.3 0 0",
        axis="0 1 0",
        extra='<mimic joint="j2" multiplier="-0.5" offset="0.2"/>',
    )
    + joint("j4", "prismatic", "l3", "l4", xyz="0.2 0 0", axis="1 0 0")
    + joint(
        "j5", "revolute", "l4", "l5", xyz="0 0 0.1", axis="0 0 1", extra='<mimic joint="j1" multiplier="2"/>'
    )
)


def test_mimic_joints_follow_their_master():
    chain = Chain.from_urdf(MIMIC)
    assert chain.joint_names == ("j1", "j2", "j4")
    assert chain.moving_joint_names == ("j1", "j2", "j3", "j4", "j5")
    assert chain.screws_space.shape == (5, 6)
    check_against_yourdfpy(chain, MIMIC, seed=8)  # yourdfpy applies <mimic> in update_cfg
    rng = np.random.default_rng(9)
    for _ in range(5):
        q = sample(chain, rng)
        check_jacobians(chain, q)  # the master's column includes its followers' contributions
        check_jacobians(chain, q, link="l3")


def test_mimic_of_a_mimic_resolves_to_the_first_master():
    text = urdf(
        links("l0", "l1", "l2", "l3", "l4")
        + joint("j1", "revolute", "l0", "l1", xyz="0 0 0.2")
        + joint(
            "j2",
            "revolute",
            "l1",
            "l2",
            xyz="0.3 0 0",
            axis="0 1 0",
            extra='<mimic joint="j1" multiplier="2" offset="0.1"/>',
        )
        + joint(
            "j3",
            "prismatic",
            "l2",
            "l3",
            xyz="0.3 0 0",
            axis="1 0 0",
            extra='<mimic joint="j2" multiplier="-1.5" offset="0.3"/>',
        )
        + joint("j4", "revolute", "l3", "l4", xyz="0 0 0.1", axis="1 0 0")
    )
    chain = Chain.from_urdf(text)
    assert chain.joint_names == ("j1", "j4")
    # Reference: the same robot without <mimic>, driven with the mimic relations applied by hand.
    plain = reference(
        text.replace('<mimic joint="j1" multiplier="2" offset="0.1"/>', "").replace(
            '<mimic joint="j2" multiplier="-1.5" offset="0.3"/>', ""
        )
    )
    for q1, q4 in [(0.3, -0.2), (-1.1, 0.7), (1.9, 1.4)]:
        q2 = 2 * q1 + 0.1
        q3 = -1.5 * q2 + 0.3
        expected = reference_pose(plain, {"j1": q1, "j2": q2, "j3": q3, "j4": q4}, "l4", "l0")
        np.testing.assert_allclose(chain.fk([q1, q4]), expected, atol=TOL)
        check_jacobians(chain, np.array([q1, q4]))


def test_mimic_cycle_names_the_joints():
    text = serial(["revolute", "revolute", "revolute"], {2: '<mimic joint="j3"/>', 3: '<mimic joint="j2"/>'})
    with pytest.raises(URDFError, match="cycle") as info:
        Chain.from_urdf(text)
    assert "'j2'" in str(info.value)
    assert "'j3'" in str(info.value)


def test_mimic_of_a_missing_joint():
    text = serial(["revolute", "revolute"], {2: '<mimic joint="jj1"/>'})
    with pytest.raises(URDFError, match=r"mimics joint 'jj1', which does not exist.*'j1'"):
        Chain.from_urdf(text)


# ----------------------------------------------------------------------------- joints and limits


def test_limits_velocities_and_unlimited_joints():
    text = urdf(
        links("a", "b", "c", "d", "e")
        + joint("r", "revolute", "a", "b", limit=False)
        + joint("c1", "continuous", "b", "c", extra='<limit effort="1" velocity="3"/>', limit=False)
        + joint(
            "p",
            "prismatic",
            "c",
            "d",
            extra='<limit lower="-0.1" upper="0.4" effort="1" velocity="0.5"/>',
            limit=False,
        )
        + joint("r2", "revolute", "d", "e", extra='<limit lower="-1" upper="1.5" effort="1"/>', limit=False)
    )
    with pytest.warns(robokin.URDFWarning, match=r"joint 'r' is revolute but has no <limit>") as caught:
        chain = Chain.from_urdf(text)
    assert [w.filename for w in caught] == [__file__]  # attributed to the caller, not to robokin
    np.testing.assert_array_equal(chain.lower, [-np.inf, -np.inf, -0.1, -1.0])
    np.testing.assert_array_equal(chain.upper, [np.inf, np.inf, 0.4, 1.5])
    np.testing.assert_array_equal(chain.velocity_limits, [np.inf, 3.0, 0.5, np.inf])
    assert any("'r'" in w and "no <limit>" in w for w in chain.warnings)
    assert not any("'c1'" in w for w in chain.warnings)


@pytest.mark.parametrize(
    ("limit", "words"),
    [
        ('<limit lower="1" upper="-1" effort="1" velocity="1"/>', "lower limit 1.0 > upper limit -1.0"),
        ('<limit lower="nan" upper="1" effort="1" velocity="1"/>', "NaN position limit"),
        ('<limit lower="0" upper="1" effort="1" velocity="-2"/>', "velocity limit -2.0"),
    ],
)
def test_bad_limits(limit, words):
    text = urdf(links("a", "b") + joint("bad", "revolute", "a", "b", extra=limit, limit=False))
    with pytest.raises(URDFError, match=words) as info:
        Chain.from_urdf(text)
    assert info.value.element == "bad"


def test_non_unit_axis_is_normalised():
    unit = Chain.from_urdf(serial(["revolute", "prismatic"]))
    scaled = Chain.from_urdf(
        serial(["revolute", "prismatic"])
        .replace('axis xyz="0 1 0"', 'axis xyz="0 7 0"')
        .replace('axis xyz="1 0 0"', 'axis xyz="0.01 0 0"')
    )
    q = np.array([0.7, 0.3])
    np.testing.assert_allclose(scaled.fk(q), unit.fk(q), atol=TOL)
    np.testing.assert_allclose(np.linalg.norm(scaled.screws_space[:, :3], axis=1), [1, 0], atol=1e-14)


def test_zero_axis_names_the_joint():
    text = serial(["revolute", "prismatic"]).replace('axis xyz="1 0 0"', 'axis xyz="0 0 0"')
    with pytest.raises(URDFError, match=r"'j2' .*zero axis") as info:
        Chain.from_urdf(text)
    assert info.value.element == "j2"
    # A zero axis on a fixed joint (common in exported files) is harmless.
    fixed = serial(["revolute", "fixed"]).replace('axis xyz="1 0 0"', 'axis xyz="0 0 0"')
    assert Chain.from_urdf(fixed).dof == 1


@pytest.mark.parametrize("kind", ["planar", "floating"])
def test_planar_and_floating_joints_on_the_path_are_refused(kind):
    text = serial(["revolute", kind, "revolute"])
    with pytest.raises(UnsupportedJointError, match=f"'j2' .* is {kind}") as info:
        Chain.from_urdf(text)
    assert info.value.element == "j2"
    # Beyond the base, or on a branch off the path, they do not matter.
    assert Chain.from_urdf(text, base="l2").joint_names == ("j3",)
    branch = urdf(
        links("a", "b", "c", "d")
        + joint("j", "revolute", "a", "b")
        + joint("f", "fixed", "b", "c")
        + joint("x", kind, "a", "d")
    )
    assert Chain.from_urdf(branch, tip="c").joint_names == ("j",)


def test_no_moving_joint_on_the_path():
    text = serial(["revolute", "fixed"])
    with pytest.raises(URDFError, match="no moving joint"):
        Chain.from_urdf(text, base="l1", tip="l2")


def test_too_many_moving_joints_are_refused_clearly():
    text = serial(["revolute"] * (MAX_MOVING_JOINTS + 1))
    with pytest.raises(URDFError, match=f"more than {MAX_MOVING_JOINTS} moving joints"):
        Chain.from_urdf(text)


# ----------------------------------------------------------------------------- bad files

SIMPLE = serial(["revolute", "revolute"])


def test_missing_file(tmp_path):
    missing = tmp_path / "nope.urdf"
    with pytest.raises(URDFError, match="not found") as info:
        Chain.from_urdf(missing)
    assert str(missing) in str(info.value)
    with pytest.raises(URDFError, match="not found"):
        Chain.from_urdf(str(missing))
    with pytest.raises(URDFError, match="folder"):
        Chain.from_urdf(tmp_path)


def test_malformed_xml_names_the_file(tmp_path):
    path = tmp_path / "broken.urdf"
    path.write_text('<robot name="r"><link name="a"></robot>')
    with pytest.raises(URDFError, match="malformed XML") as info:
        Chain.from_urdf(path)
    assert "broken.urdf" in str(info.value)
    assert "line 1" in str(info.value)
    with pytest.raises(URDFError, match="<string>: malformed XML"):
        Chain.from_urdf('<robot name="r"><link name="a"/>')


def test_source_kinds_agree(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(SIMPLE)
    q = np.array([0.4, -1.2])
    poses = [Chain.from_urdf(s).fk(q) for s in (SIMPLE, path, str(path))]
    np.testing.assert_allclose(poses[0], poses[1], atol=0)
    np.testing.assert_allclose(poses[0], poses[2], atol=0)
    assert Chain.from_urdf(path).metadata == {
        "source": str(path),
        "robot_name": "test",
        "urdf_links": ("l0", "l1", "l2"),
    }
    assert Chain.from_urdf(SIMPLE).metadata["source"] == "<string>"
    with pytest.raises(robokin.InputError, match="int"):
        Chain.from_urdf(42)  # type: ignore[arg-type]


def test_unknown_link_lists_close_matches():
    with pytest.raises(UnknownNameError, match="Did you mean 'l2'") as info:
        Chain.from_urdf(SIMPLE, tip="l22")
    assert isinstance(info.value, LookupError)
    assert info.value.available == ("l0", "l1", "l2")
    with pytest.raises(UnknownNameError, match="unknown link 'bse'"):
        Chain.from_urdf(SIMPLE, base="bse")


def test_tip_not_below_base():
    with pytest.raises(URDFError, match="'l1' is not below base 'l2'"):
        Chain.from_urdf(SIMPLE, base="l2", tip="l1")
    with pytest.raises(URDFError, match="same link"):
        Chain.from_urdf(SIMPLE, base="l1", tip="l1")
    with pytest.raises(URDFError, match="no link lies below base 'l2'"):
        Chain.from_urdf(SIMPLE, base="l2")


@pytest.mark.parametrize(
    ("text", "words"),
    [
        (
            urdf(links("a", "b") + joint("j", "revolute", "a", "b")).replace(
                'type="revolute"', 'type="revolut"'
            ),
            "type 'revolut'; URDF joint types are continuous, fixed",
        ),
        (
            urdf(links("a", "b") + '<joint name="j" type="fixed"><child link="b"/></joint>'),
            "joint 'j' \\(line 3\\): has no <parent link=\"...\"/>",
        ),
        (
            urdf(links("a", "b") + joint("j", "revolute", "a", "c")),
            "refers to link 'c', which is not defined",
        ),
        (urdf(links("a", "b", "a") + joint("j", "revolute", "a", "b")), "link names must be unique.*'a'"),
        (
            urdf(links("a", "b", "c") + joint("j", "revolute", "a", "c") + joint("k", "revolute", "b", "c")),
            "'c' is the child of two joints, 'j' and 'k'",
        ),
        (
            urdf(
                links("a", "b", "c", "d")
                + joint("j", "revolute", "a", "b")
                + joint("k", "revolute", "c", "d")
            ),
            "2 root links \\('a', 'c'\\)",
        ),
        (
            urdf(links("a", "b") + joint("j", "revolute", "a", "b") + joint("k", "revolute", "b", "a")),
            "child of two joints|no root link",
        ),
        (
            urdf(links("a", "b") + joint("j", "revolute", "a", "b", xyz="1 2 3 4")),
            "'1 2 3 4' has 4 numbers, expected 3",
        ),
        (
            urdf(links("a", "b") + joint("j", "revolute", "a", "b", rpy="0 x 0")),
            "'0 x 0' is not a list of numbers",
        ),
        (urdf(links("a", "b") + joint("j", "revolute", "a", "b", xyz="nan 0 0")), "non-finite <origin>"),
        (urdf(links("a", "b") + joint("j", "revolute", "a", "b", extra="<mimic/>")), "<mimic> has no joint"),
        (
            urdf(links("a", "b") + '<joint type="fixed"><parent link="a"/><child link="b"/></joint>'),
            "a <joint> \\(line 3\\): has no name",
        ),
        ('<?xml version="1.0"?><robt name="x"/>', "root element is <robt>"),
        ('<robot><link name="a"/></robot>', "<robot> has no name"),
    ],
)
def test_broken_urdfs_name_the_element(text, words):
    with pytest.raises(URDFError, match=words):
        Chain.from_urdf(text)


XACRO_HEAD = '<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">'


@pytest.mark.parametrize(
    "text",
    [
        XACRO_HEAD + '<xacro:property name="l" value="1"/><link name="a"/></robot>',
        '<robot name="r"><link name="a"/><link name="b"/><joint name="j" type="fixed"><parent link="a"/>'
        '<child link="b"/><origin xyz="${l} 0 0"/></joint></robot>',
        '<robot name="r"><link name="a"><visual><geometry><mesh filename="$(find pkg)/m.stl"/></geometry>'
        "</visual></link></robot>",
    ],
)
def test_xacro_is_refused_with_advice(text):
    with pytest.raises(XacroError, match=r"xacro file, not plain URDF.*expand it first"):
        Chain.from_urdf(text)


def test_xacro_markers_in_comments_are_harmless():
    text = SIMPLE.replace("<robot", "<!-- generated from ${robot}.xacro with xmlns:xacro -->\n<robot")
    assert Chain.from_urdf(text).dof == 2


@pytest.mark.parametrize(
    "head",
    [
        '<!DOCTYPE robot [<!ENTITY a "aaaaaaaaaa"><!ENTITY b "&a;&a;&a;&a;&a;&a;&a;&a;&a;&a;">]>',
        '<!DOCTYPE robot [<!ENTITY secret SYSTEM "file:///etc/passwd">]>',
        '<!DOCTYPE robot SYSTEM "http://example.invalid/robot.dtd">',
    ],
)
def test_doctype_and_entities_are_refused(head):
    text = SIMPLE.replace('<?xml version="1.0"?>\n', '<?xml version="1.0"?>\n' + head + "\n")
    text = text.replace('<robot name="test">', '<robot name="test"><link name="x&b;&secret;"/>')
    with pytest.raises(URDFError, match=r"DOCTYPE declarations are not accepted.*never expands"):
        Chain.from_urdf(text)


def test_undeclared_entity_is_malformed():
    with pytest.raises(URDFError, match="malformed XML"):
        Chain.from_urdf(SIMPLE.replace('name="l1"', 'name="&ent;"'))


# ----------------------------------------------------------------------------- visuals, meshes, inertials


def test_visuals_and_inertials_of_the_chain_links():
    chain = Chain.from_urdf(GRIPPER, tip="tcp")
    by_link = {v.link: v for v in chain.visuals}
    assert set(by_link) == {"base_link", "link1", "camera_link"}
    base = by_link["base_link"]
    assert base.kind == "box"
    assert base.material == "grey"
    assert base.rgba == (0.5, 0.5, 0.5, 1.0)
    np.testing.assert_array_equal(base.size, [0.2, 0.2, 0.1])
    np.testing.assert_allclose(base.T_link_visual, transform((0, 0, 0.05), (0, 0, 0)))
    assert by_link["link1"].kind == "cylinder"
    assert by_link["link1"].rgba is None
    np.testing.assert_array_equal(by_link["link1"].size, [0.05, 0.3])
    assert by_link["camera_link"].rgba == (1.0, 0.0, 0.0, 1.0)
    (inertial,) = chain.inertials
    assert inertial.link == "link1"
    assert inertial.mass == 2.0
    np.testing.assert_allclose(inertial.T_link_com, transform((0, 0, 0.1), (0, 0, 0)))
    np.testing.assert_allclose(inertial.inertia, np.diag([0.02, 0.02, 0.01]))
    assert chain.warnings == ()


def collision_urdf(folder: Path | None = None) -> str:
    """Links with collision-only, visual-only, both and neither geometry; a side link off the path."""
    mesh = (
        ""
        if folder is None
        else f'<collision><geometry><mesh filename="{folder / "c.stl"}"/></geometry></collision>'
    )
    body = (
        '<link name="l0"><collision><origin xyz="0 0 0.05" rpy="0 0 0.5"/><geometry><box size="0.2 0.3 0.1"/>'
        "</geometry></collision></link>"
        '<link name="l1"><visual><geometry><cylinder radius="0.05" length="0.3"/></geometry></visual>'
        '<collision name="c1"><geometry><cylinder radius="0.06" length="0.32"/></geometry></collision>'
        '<collision><origin xyz="0 0 0.2"/><geometry><sphere radius="0.07"/></geometry></collision></link>'
        '<link name="l2"><visual><origin xyz="0.1 0 0"/><geometry><box size="0.1 0.1 0.1"/></geometry>'
        f"</visual>{mesh}</link>"
        '<link name="l3"><visual><geometry><sphere radius="0.01"/></geometry></visual></link>'
        '<link name="empty"/>'
        '<link name="side"><collision><geometry><sphere radius="1"/></geometry></collision></link>'
        + joint("j1", "revolute", "l0", "l1")
        + joint("j2", "revolute", "l1", "l2", xyz="0 0 0.3")
        + joint("j3", "revolute", "l2", "l3", xyz="0 0 0.3")
        + joint("fe", "fixed", "l3", "empty")
        + joint("js", "revolute", "l1", "side")
    )
    return urdf(body)


def test_collision_elements_are_read_like_visuals():
    chain = Chain.from_urdf(collision_urdf(), tip="empty")
    assert [(c.link, c.kind) for c in chain.collisions] == [
        ("l0", "box"),
        ("l1", "cylinder"),
        ("l1", "sphere"),
    ]
    box, cylinder, sphere = chain.collisions
    np.testing.assert_array_equal(box.size, [0.2, 0.3, 0.1])
    np.testing.assert_allclose(box.T_link_visual, transform((0, 0, 0.05), (0, 0, 0.5)), atol=1e-15)
    np.testing.assert_array_equal(cylinder.size, [0.06, 0.32])
    np.testing.assert_array_equal(sphere.size, [0.07])
    np.testing.assert_allclose(sphere.T_link_visual, transform((0, 0, 0.2), (0, 0, 0)))
    assert all(c.rgba is None and c.material is None and c.mesh is None for c in chain.collisions)
    assert not box.T_link_visual.flags.writeable
    # The visuals are unchanged by the collision elements beside them.
    assert [(v.link, v.kind) for v in chain.visuals] == [("l1", "cylinder"), ("l2", "box"), ("l3", "sphere")]
    assert chain.warnings == ()


def test_collision_geometry_agrees_with_yourdfpy():
    text = collision_urdf()
    chain = Chain.from_urdf(text, tip="empty")
    model = yourdfpy.URDF.load(io.BytesIO(text.encode()), build_scene_graph=False, load_meshes=False)
    expected = [
        (link.name, np.eye(4) if c.origin is None else c.origin)
        for link in model.robot.links
        if link.name in chain.link_names
        for c in link.collisions
    ]
    assert [c.link for c in chain.collisions] == [name for name, _ in expected]
    for c, (_, origin) in zip(chain.collisions, expected, strict=True):
        np.testing.assert_allclose(c.T_link_visual, origin, atol=1e-15)


def test_collision_from_visual_fills_only_links_without_collision():
    chain = Chain.from_urdf(collision_urdf(), tip="empty", collision_from_visual=True)
    got = [(c.link, c.kind) for c in chain.collisions]
    assert got == [("l0", "box"), ("l1", "cylinder"), ("l1", "sphere"), ("l2", "box"), ("l3", "sphere")]
    # A link's own <collision> wins over its visuals; a link with neither has none.
    np.testing.assert_array_equal(chain.collisions[1].size, [0.06, 0.32])
    assert not any(c.link == "empty" for c in chain.collisions)
    l2 = chain.collisions[3]
    np.testing.assert_allclose(l2.T_link_visual, transform((0.1, 0, 0), (0, 0, 0)))
    with pytest.raises(robokin.InputError, match="collision_from_visual must be True or False"):
        Chain.from_urdf(collision_urdf(), tip="empty", collision_from_visual=1)


def test_collision_meshes_resolve_and_missing_ones_warn(tmp_path):
    (tmp_path / "c.stl").write_text("solid c\nendsolid c\n")
    path = tmp_path / "arm.urdf"
    path.write_text(collision_urdf(tmp_path))
    chain = Chain.from_urdf(path, tip="empty")
    (mesh,) = [c for c in chain.collisions if c.kind == "mesh"]
    assert (mesh.link, mesh.mesh, mesh.mesh_uri) == ("l2", str(tmp_path / "c.stl"), str(tmp_path / "c.stl"))
    np.testing.assert_array_equal(mesh.size, [1, 1, 1])
    (tmp_path / "c.stl").unlink()
    with pytest.warns(robokin.MeshWarning, match=r"link 'l2': collision mesh .*c\.stl' not found") as caught:
        chain = Chain.from_urdf(path, tip="empty")
    assert caught[0].filename == __file__
    assert [c.mesh for c in chain.collisions if c.kind == "mesh"] == [None]
    assert "not checked for collisions" in chain.warnings[0]


def test_bad_collision_elements_are_dropped_with_a_warning():
    body = (
        '<link name="a"><collision><geometry><box size="1 1"/></geometry></collision>'
        '<collision><geometry><sphere radius="0.1"/></geometry></collision></link><link name="b"/>'
        + joint("j", "revolute", "a", "b")
    )
    with pytest.warns(robokin.URDFWarning, match=r"<collision> on line \d+ ignored: <box size='1 1' has 2"):
        chain = Chain.from_urdf(urdf(body))
    assert [c.kind for c in chain.collisions] == ["sphere"]


def test_bad_visuals_and_inertials_are_warnings_only():
    body = (
        '<link name="l0"><visual><origin xyz="0 0"/><geometry><box size="1 1 1"/></geometry></visual>'
        '<visual><geometry><capsule radius="1" length="2"/></geometry></visual>'
        "<visual></visual>"
        '<visual><geometry><cylinder radius="1"/></geometry></visual>'
        "<collision><geometry/></collision>"
        '<inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="-5" ixy="0" ixz="0" iyz="0"/></inertial>'
        "</link>"
        '<link name="l1"><inertial><mass value="0"/></inertial>'
        '<inertial><mass value="2"/><inertia ixx="1" iyy="1"/></inertial>'
        '<visual><geometry><sphere radius="0.1"/></geometry></visual></link>'
        + joint("j", "revolute", "l0", "l1")
    )
    with pytest.warns(robokin.URDFWarning, match="7 findings") as caught:
        chain = Chain.from_urdf(urdf(body))
    assert len(caught) == 1  # one warning per category, every finding on chain.warnings
    assert len(chain.warnings) == 7
    assert chain.collisions == ()
    assert chain.dof == 1
    assert [v.link for v in chain.visuals] == ["l1"]
    assert chain.inertials == ()
    text = "\n".join(chain.warnings)
    for words in (
        "'0 0' has 2 numbers",
        "unsupported geometry <capsule>",
        "no <geometry>",
        "<cylinder> has no length",
        "not positive semi-definite",
        "<inertia> lacks ixy, ixz, iyz, izz",
    ):
        assert words in text


@pytest.fixture
def workspace(tmp_path):
    """A ROS-like workspace: src/my_robot/{urdf,meshes}, plus another package elsewhere."""
    package = tmp_path / "ws" / "src" / "my_robot"
    (package / "urdf").mkdir(parents=True)
    (package / "meshes").mkdir()
    (package / "meshes" / "base.stl").write_text("solid base\nendsolid base\n")
    other = tmp_path / "elsewhere" / "tools_pkg"
    (other / "meshes").mkdir(parents=True)
    (other / "meshes" / "gripper.dae").write_text("<COLLADA/>")
    return package, other


def mesh_urdf(filenames: list[str]) -> str:
    visuals = "".join(
        f'<visual><geometry><mesh filename="{f}" scale="0.001 0.002 0.003"/></geometry></visual>'
        for f in filenames
    )
    return urdf(f'<link name="a">{visuals}</link><link name="b"/>' + joint("j", "revolute", "a", "b"))


def test_mesh_references_are_resolved(workspace):
    package, other = workspace
    base = package / "meshes" / "base.stl"
    refs = [
        "package://my_robot/meshes/base.stl",
        "package://tools_pkg/meshes/gripper.dae",
        "../meshes/base.stl",
        "meshes/base.stl",
        f"file://{base}",
        str(base),
    ]
    path = package / "urdf" / "arm.urdf"
    path.write_text(mesh_urdf(refs))
    chain = Chain.from_urdf(path, package_dirs={"tools_pkg": other})
    assert chain.warnings == ()
    meshes = [v.mesh for v in chain.visuals]
    assert meshes == [str(base), str(other / "meshes" / "gripper.dae")] + [str(base)] * 4
    assert [v.mesh_uri for v in chain.visuals] == refs
    np.testing.assert_array_equal(chain.visuals[0].size, [0.001, 0.002, 0.003])


def test_unresolvable_meshes_are_warnings_only(workspace):
    package, _ = workspace
    refs = ["package://tools_pkg/meshes/gripper.dae", "meshes/missing.stl", "http://example.invalid/m.stl"]
    path = package / "urdf" / "arm.urdf"
    path.write_text(mesh_urdf(refs))
    with pytest.warns(robokin.MeshWarning, match="3 mesh findings"):
        chain = Chain.from_urdf(path)
    assert chain.dof == 1
    assert [v.mesh for v in chain.visuals] == [None, None, None]
    assert len(chain.warnings) == 3
    assert "package_dirs={'tools_pkg': ...}" in chain.warnings[0]
    assert "'meshes/missing.stl' not found" in chain.warnings[1]
    assert "not supported" in chain.warnings[2]
    with pytest.warns(robokin.MeshWarning, match="load the URDF from its file"):
        from_string = Chain.from_urdf(mesh_urdf(["meshes/base.stl"]))
    assert from_string.visuals[0].mesh is None
    assert "load the URDF from its file" in from_string.warnings[0]


# ----------------------------------------------------------------------------- size


def test_large_tree_loads_in_linear_time():
    """A 20 000-link comb: a 40-joint spine, every spine link carrying a long fixed whisker."""
    spine, whisker = 40, 499
    parts = ['<robot name="comb"><link name="s0"/>']
    for i in range(1, spine + 1):
        parts.append(f'<link name="s{i}"/>')
        parts.append(
            joint(
                f"j{i}", "revolute", f"s{i - 1}", f"s{i}", xyz="0 0 0.1", axis="0 1 0" if i % 2 else "1 0 0"
            )
        )
        parent = f"s{i}"
        for k in range(whisker):
            child = f"w{i}_{k}"
            parts.append(f'<link name="{child}"/>')
            parts.append(joint(f"f{i}_{k}", "fixed", parent, child, xyz="0.001 0 0"))
            parent = child
    parts.append("</robot>")
    text = "".join(parts)
    start = time.perf_counter()
    chain = Chain.from_urdf(text, tip=f"s{spine}")
    elapsed = time.perf_counter() - start
    assert chain.dof == spine
    assert len(chain.link_names) == 1 + spine * (whisker + 1)
    q = np.random.default_rng(10).uniform(-1, 1, spine)
    last = f"w{spine}_{whisker - 1}"
    expected = chain.fk(q) @ transform((0.001 * whisker, 0, 0), (0, 0, 0))
    np.testing.assert_allclose(chain.fk(q, link=last), expected, atol=1e-9)
    assert elapsed < 30.0


def test_robot_without_links():
    with pytest.raises(URDFError, match="defines no links"):
        Chain.from_urdf('<robot name="empty"/>')


def test_package_dirs_must_be_a_mapping_of_paths():
    with pytest.raises(robokin.InputError, match="package_dirs must map"):
        Chain.from_urdf(SIMPLE, package_dirs=["a"])  # type: ignore[arg-type]
    with pytest.raises(robokin.InputError, match="folder paths"):
        Chain.from_urdf(SIMPLE, package_dirs={"a": 3})  # type: ignore[dict-item]


# ----------------------------------------------------------------------------- vendor markup


def test_undeclared_namespace_prefixes_load_with_a_warning():
    body = (
        '<link name="a" drake:flag="1"><drake:proximity_properties><drake:mu value="1"/>'
        '</drake:proximity_properties></link><link name="b"/>'
        + joint("j", "revolute", "a", "b", extra='<drake:acceleration lower="-1" upper="1"/>')
    )
    with pytest.warns(robokin.URDFWarning, match=r"<drake:proximity_properties> \(1× on line 3\)") as caught:
        chain = Chain.from_urdf(urdf(body))
    (message,) = chain.warnings
    assert "<drake:acceleration>" in message
    assert "attribute drake:flag" in message
    assert "drake:mu" not in message  # inside an ignored element: not listed on its own
    assert len(caught) == 1
    np.testing.assert_array_equal(chain.lower, [-2.0])


def test_undeclared_prefixes_do_not_excuse_malformed_xml():
    body = '<link name="a"><drake:x></link><link name="b"/>' + joint("j", "revolute", "a", "b")
    with pytest.raises(URDFError, match="malformed XML"):
        Chain.from_urdf(urdf(body))


# ----------------------------------------------------------------------------- structure listing


def test_structure_matches_yourdfpy():
    structure = urdf_structure(GRIPPER)
    model = reference(GRIPPER)
    assert structure.robot_name == "gripper_arm"
    assert structure.link_names == tuple(link.name for link in model.robot.links)
    assert structure.joint_names == tuple(joint.name for joint in model.robot.joints)
    assert structure.roots == ("base_link",)
    for joint in model.robot.joints:
        info = structure.joint(joint.name)
        assert (info.type, info.parent, info.child) == (joint.type, joint.parent, joint.child)
        np.testing.assert_allclose(info.T_parent_joint, joint.origin, atol=1e-15)
        assert not info.T_parent_joint.flags.writeable
        if joint.type == "fixed":
            assert info.axis is None
        else:
            np.testing.assert_allclose(info.axis, joint.axis)
        if joint.limit is not None:
            assert (info.lower, info.upper, info.velocity) == (
                joint.limit.lower,
                joint.limit.upper,
                joint.limit.velocity,
            )
    for link in model.robot.links:
        info = structure.link(link.name)
        parents = [j.name for j in model.robot.joints if j.child == link.name]
        assert info.parent_joint == (parents[0] if parents else None)
        assert info.child_joints == tuple(j.name for j in model.robot.joints if j.parent == link.name)
        assert info.visuals == len(link.visuals)
    assert set(structure.leaves) == {"camera_link", "tcp", "left_finger", "right_finger"}
    right = structure.joint("right_finger_joint")
    assert right.mimic is not None
    assert right.mimic.joint == "left_finger_joint"
    assert structure.link("link1").mass == 2.0


def test_structure_prints_an_indented_tree():
    text = str(urdf_structure(GRIPPER))
    lines = text.splitlines()
    assert lines[0].startswith("robot 'gripper_arm'")
    assert lines[1].startswith("base_link")
    # Every joint appears once, indented one step deeper than its parent joint's line.
    structure = urdf_structure(GRIPPER)
    depth = {}
    for line in lines[2:]:
        name = line.split("── ", 1)[1].split(" [", 1)[0]
        depth[name] = line.index("── ")
    assert set(depth) == set(structure.joint_names)
    for joint in structure.joints:
        up = structure.link(joint.parent).parent_joint
        assert depth[joint.name] == (1 if up is None else depth[up] + 4)
    assert "joint1 [revolute, axis (0, 0, 1), [-2.5, 2.5] rad, 1.5 rad/s] → link1" in text
    assert "mimics 'left_finger_joint'" in text


def test_structure_lists_what_a_chain_refuses():
    text = urdf(
        links("world", "a", "b", "c")
        + joint("float", "floating", "world", "a")
        + joint("p", "planar", "a", "b")
        + joint("f", "fixed", "a", "c")
    )
    structure = urdf_structure(text)
    assert [j.type for j in structure.joints] == ["floating", "planar", "fixed"]
    assert [j.name for j in structure.path("world", "b")] == ["float", "p"]
    with pytest.raises(URDFError, match="not below base"):
        structure.path("b", "c")
    with pytest.raises(UnknownNameError, match="Did you mean 'world'"):
        structure.link("wrold")
    with pytest.raises(UnknownNameError, match="unknown joint"):
        structure.joint("nope")


def test_structure_reports_missing_meshes_and_refuses_broken_trees(workspace):
    package, other = workspace
    path = package / "urdf" / "arm.urdf"
    path.write_text(mesh_urdf(["package://tools_pkg/meshes/gripper.dae", "meshes/nope.stl"]))
    assert urdf_structure(path).link("a").missing_meshes == (
        "package://tools_pkg/meshes/gripper.dae",
        "meshes/nope.stl",
    )
    found = urdf_structure(path, package_dirs={"tools_pkg": other})
    assert found.link("a").missing_meshes == ("meshes/nope.stl",)
    with pytest.raises(URDFError, match="child of two joints"):
        urdf_structure(
            urdf(links("a", "b") + joint("j1", "fixed", "a", "b") + joint("j2", "fixed", "a", "b"))
        )


def test_link_off_the_chain_is_recorded_for_messages():
    chain = Chain.from_urdf(GRIPPER, tip="tcp")
    assert "right_finger" in chain.metadata["urdf_links"]
    assert "right_finger" not in chain.link_names


def test_base_below_the_tip_suggests_swapping_them():
    with pytest.raises(URDFError, match=r"the base lies below the tip.*swap base and tip"):
        Chain.from_urdf(GRIPPER, base="link3", tip="link1")
    with pytest.raises(URDFError, match="going up from the tip reaches the root"):
        Chain.from_urdf(GRIPPER, base="link3", tip="camera_link")


_PREFIX = st.sampled_from(["drake", "gz", "sensor", "controller", "x1", "ns.a-b", "ドレイク"])
_LOCAL = st.sampled_from(["acceleration", "plugin", "proximity_properties", "joint", "link", "mu"])


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.tuples(_PREFIX, _LOCAL, st.booleans(), st.integers(0, 10**6)), min_size=1, max_size=6),
    st.booleans(),
)
def test_prefixed_markup_never_changes_the_chain(insertions, declared):
    """Prefixed elements and attributes anywhere change nothing but the one warning naming them."""
    text = GRIPPER.read_text()
    # Where a start tag's attributes end (before its '>' or '/>').
    openings = [m.end() for m in re.finditer(r"<(link|joint|visual|limit|origin)\b[^>]*?(?=/?>)", text)]
    names = set()
    # From the back, so that each insertion leaves the positions before it valid.
    # An attribute twice on one element would be malformed XML: one insertion per kind and place.
    unique = {(p, n, a, openings[w % len(openings)]) for p, n, a, w in insertions}
    for prefix, local, attribute, at in sorted(unique, key=lambda i: -i[3]):
        if attribute:
            text = f'{text[:at]} {prefix}:{local}="1"{text[at:]}'
            names.add(f"attribute {prefix}:{local}")
        else:  # after the start tag: its first child, or the next sibling of an empty element
            end = text.index(">", at) + 1
            text = f'{text[:end]}<{prefix}:{local} value="2"><{prefix}:inner/></{prefix}:{local}>{text[end:]}'
            names.add(f"<{prefix}:{local}>")
    if declared:
        prefixes = sorted({p for p, *_ in insertions})
        xmlns = "".join(f' xmlns:{p}="urn:test:{k}"' for k, p in enumerate(prefixes))
        text = text.replace('<robot name="gripper_arm"', f'<robot name="gripper_arm"{xmlns}', 1)
    plain = Chain.from_urdf(GRIPPER, tip="tcp")
    with pytest.warns(robokin.URDFWarning, match="vendor-extension markup ignored") as caught:
        marked = Chain.from_urdf(text, tip="tcp")
    (message,) = marked.warnings
    assert len(caught) == 1
    for name in names:
        assert name in message
    assert ":inner" not in message
    assert marked.link_names == plain.link_names
    q = np.random.default_rng(len(text)).uniform(-1, 1, plain.dof)
    for link in plain.link_names:
        np.testing.assert_array_equal(marked.fk(q, link=link), plain.fk(q, link=link))
    assert [(v.link, v.kind) for v in marked.visuals] == [(v.link, v.kind) for v in plain.visuals]
