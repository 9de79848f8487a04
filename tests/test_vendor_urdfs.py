"""Robot descriptions written by others: the arms of ``example-robot-data``, and small fixtures of
what vendor files carry (Drake and Gazebo markup, missing meshes, collision-only links).

References are independent of robokin: yourdfpy's scene-graph transforms (``get_transform`` after
``update_cfg``) for forward kinematics of the tip and of every link, central finite differences
for the Jacobians, and yourdfpy's parsed ``<collision>`` elements for collision geometry.
"""

from __future__ import annotations

import contextlib
import io
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import yourdfpy

import robokin
from robokin import Chain, URDFError
from robokin._urdf import urdf_structure
from tests.reference import fd_jacobians
from tests.third_party import erd_package_dirs, erd_path, erd_root

VENDOR = Path(__file__).parent / "fixtures" / "vendor"
TOL = 1e-10


# ----------------------------------------------------------------------------- references


def yourdfpy_model(path: Path) -> yourdfpy.URDF:
    """yourdfpy's own model with its scene graph (its fallback parser prints; silence it)."""
    with contextlib.redirect_stdout(io.StringIO()):
        return yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)


def in_limits(chain: Chain, rng: np.random.Generator) -> np.ndarray:
    lo = np.where(np.isfinite(chain.lower), chain.lower, -math.pi)
    hi = np.where(np.isfinite(chain.upper), chain.upper, math.pi)
    return rng.uniform(lo, hi)


def check_fk_against_yourdfpy(chain: Chain, model: yourdfpy.URDF, seed: int, count: int) -> None:
    """fk of the tip and of every chain frame equals yourdfpy's transform from the chain's base."""
    rng = np.random.default_rng(seed)
    actuated = set(model.actuated_joint_names)
    for _ in range(count):
        q = in_limits(chain, rng)
        values = {name: value for name, value in zip(chain.joint_names, q, strict=True) if name in actuated}
        model.update_cfg(values)
        tip = np.asarray(model.get_transform(frame_to=chain.tip_link, frame_from=chain.base_link))
        np.testing.assert_allclose(chain.fk(q), tip, atol=TOL, err_msg="tip")
        for link in chain.link_names:
            expected = np.asarray(model.get_transform(frame_to=link, frame_from=chain.base_link))
            np.testing.assert_allclose(chain.fk(q, link=link), expected, atol=TOL, err_msg=link)


def check_jacobians(chain: Chain, seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(2):
        q = in_limits(chain, rng)
        js, jb = fd_jacobians(chain, q)
        np.testing.assert_allclose(chain.jacobian(q, "space"), js, atol=1e-7)
        np.testing.assert_allclose(chain.jacobian(q, "body"), jb, atol=1e-7)


def check_collisions_against_yourdfpy(chain: Chain, model: yourdfpy.URDF) -> None:
    """Each chain link's collisions are yourdfpy's, in order, with the same origin and shape."""
    theirs_by_link = {
        link.name: link.collisions for link in model.robot.links if link.name in chain.link_names
    }
    ours_by_link: dict[str, list[robokin.Visual]] = {name: [] for name in theirs_by_link}
    for c in chain.collisions:
        ours_by_link[c.link].append(c)
    for link, theirs_list in theirs_by_link.items():
        assert len(ours_by_link[link]) == len(theirs_list), link
        for ours, theirs in zip(ours_by_link[link], theirs_list, strict=True):
            origin = np.eye(4) if theirs.origin is None else theirs.origin
            np.testing.assert_allclose(ours.T_link_visual, origin, atol=1e-15)
            geometry = theirs.geometry
            if geometry.mesh is not None:
                assert ours.kind == "mesh"
                assert ours.mesh_uri == geometry.mesh.filename
            else:
                kind = next(k for k in ("box", "cylinder", "sphere") if getattr(geometry, k) is not None)
                assert ours.kind == kind


# ----------------------------------------------------------------------------- example-robot-data arms

#: (URDF below example-robot-data/robots, base (None: the root), tip): every arm of the package
#: that forms a serial chain, a mobile base or torso included where it is part of the chain.
ARMS = {
    "ur3": ("ur_description/urdf/ur3_robot.urdf", "base_link", "tool0"),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", "base_link", "tool0"),
    "ur5_limited": ("ur_description/urdf/ur5_joint_limited_robot.urdf", "world", "tool0"),
    "ur5_gripper": ("ur_description/urdf/ur5_gripper.urdf", "base_link", "tool0"),
    "panda": ("panda_description/urdf/panda.urdf", "panda_link0", "panda_link8"),
    "panda_tcp": ("panda_description/urdf/panda_collision.urdf", "panda_link0", "panda_hand_tcp"),
    "panda_finger": ("panda_description/urdf/panda.urdf", "panda_link0", "panda_leftfinger"),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", None, "link_eef"),
    "z1": ("z1_description/urdf/z1.urdf", None, "gripperMover"),
    "so100": ("so_arm_description/urdf/so100.urdf", None, "jaw"),
    "so101": ("so_arm_description/urdf/so101.urdf", None, "gripper_frame_link"),
    "kinova": ("kinova_description/robots/kinova.urdf", None, "j2s6s200_end_effector"),
    "tiago_arm": ("tiago_description/robots/tiago.urdf", "torso_lift_link", "arm_tool_link"),
    "tiago_torso_arm": ("tiago_description/robots/tiago_no_hand.urdf", "base_footprint", "arm_tool_link"),
    "tiago_dual_left": ("tiago_description/robots/tiago_dual.urdf", "torso_lift_link", "arm_left_tool_link"),
    "baxter_left": ("baxter_description/urdf/baxter.urdf", "base", "left_gripper"),
    "baxter_right": ("baxter_description/urdf/baxter.urdf", "torso", "right_gripper"),
    "talos_left": ("talos_data/robots/talos_reduced.urdf", "torso_2_link", "gripper_left_base_link"),
    "talos_left_arm": ("talos_data/robots/talos_left_arm.urdf", None, "gripper_left_base_link"),
    "b1_z1": ("b1_description/urdf/b1-z1.urdf", "link00", "gripperMover"),
    "twodof": ("asr_twodof_description/urdf/TwoDofs.urdf", None, "Tip"),
}

#: Findings that are true of the files as shipped (a chain still loads).
KNOWN_FINDINGS = {
    "tiago_torso_arm": "not positive semi-definite",  # two antenna links' inertia matrices
}


def load_arm(name: str) -> tuple[Chain, Path]:
    urdf, base, tip = ARMS[name]
    path = erd_path(urdf)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        chain = Chain.from_urdf(path, base, tip, package_dirs=erd_package_dirs())
    found = [str(w.message) for w in caught]
    if name in KNOWN_FINDINGS:
        assert any(KNOWN_FINDINGS[name] in text for text in found), found
    else:
        assert found == [], found  # meshes resolve with package_dirs, nothing else to report
    return chain, path


@pytest.fixture(scope="module", params=sorted(ARMS))
def arm(request: pytest.FixtureRequest) -> tuple[str, Chain, yourdfpy.URDF]:
    chain, path = load_arm(request.param)
    return request.param, chain, yourdfpy_model(path)


def test_arm_fk_of_tip_and_every_link_matches_yourdfpy(arm):
    name, chain, model = arm
    check_fk_against_yourdfpy(chain, model, seed=sum(map(ord, name)), count=4)


def test_arm_jacobians_match_finite_differences(arm):
    name, chain, _ = arm
    check_jacobians(chain, seed=len(name))


def test_arm_collisions_are_read_and_their_meshes_resolve(arm):
    _, chain, model = arm
    check_collisions_against_yourdfpy(chain, model)
    for c in chain.collisions:
        if c.kind == "mesh":
            assert c.mesh is not None
            assert Path(c.mesh).is_file(), c.mesh_uri


def test_arm_limits_and_names_match_the_file(arm):
    _, chain, model = arm
    joints = {j.name: j for j in model.robot.joints}
    for k, joint_name in enumerate(chain.joint_names):
        joint = joints[joint_name]
        if joint.type == "continuous":
            assert (chain.lower[k], chain.upper[k]) == (-np.inf, np.inf)
        else:
            assert (chain.lower[k], chain.upper[k]) == (joint.limit.lower, joint.limit.upper)


def test_collision_rich_arms_have_collision_geometry():
    # Every example-robot-data arm used for collision checking ships <collision> for its links.
    for name in ("ur5", "panda", "xarm7", "z1", "kinova", "tiago_arm", "talos_left"):
        chain, _ = load_arm(name)
        links = {c.link for c in chain.collisions}
        moving = {chain.link_names[i] for i in range(len(chain.link_names))}
        assert len(links) >= chain.dof, (name, sorted(links))
        assert links <= moving


def test_link_off_the_chain_is_recorded():
    chain, _ = load_arm("panda")
    assert "panda_rightfinger" in chain.metadata["urdf_links"]
    assert "panda_rightfinger" not in chain.link_names


def test_link_off_the_chain_is_named_with_the_chain_ends():
    chain, _ = load_arm("panda")
    message = "link 'panda_rightfinger' is not between base 'panda_link0' and tip 'panda_link8'"
    with pytest.raises(robokin.UnknownNameError, match=message):
        chain.fk(np.zeros(7), link="panda_rightfinger")


def test_second_finger_whose_master_is_the_first_is_a_variable():
    # The Panda's right finger mimics the left one, which is on another branch: the right finger
    # joint becomes the chain's eighth variable, with the left finger's range.
    path = erd_path("panda_description/urdf/panda.urdf")
    with pytest.warns(robokin.URDFWarning, match="'panda_finger_joint1', which is not on the path"):
        chain = Chain.from_urdf(path, "panda_link0", "panda_rightfinger", package_dirs=erd_package_dirs())
    assert chain.dof == 8
    assert chain.joint_names[-1] == "panda_finger_joint2"
    model = yourdfpy_model(path)
    master = model.joint_map["panda_finger_joint1"]
    assert (chain.lower[-1], chain.upper[-1]) == (master.limit.lower, master.limit.upper)
    rng = np.random.default_rng(11)
    for _ in range(4):
        q = in_limits(chain, rng)
        values = dict(zip(chain.joint_names[:-1], q[:-1], strict=True))
        values["panda_finger_joint1"] = q[-1]  # multiplier 1, offset 0 in the file
        model.update_cfg(values)
        for link in chain.link_names:
            expected = np.asarray(model.get_transform(frame_to=link, frame_from=chain.base_link))
            np.testing.assert_allclose(chain.fk(q, link=link), expected, atol=TOL, err_msg=link)
    check_jacobians(chain, seed=12)
    result = chain.ik(chain.fk(q), q0=in_limits(chain, rng))
    assert result.success


def test_unknown_tip_lists_close_matches():
    with pytest.raises(robokin.UnknownNameError, match="Did you mean 'panda_link8'"):
        Chain.from_urdf(erd_path(ARMS["panda"][0]), "panda_link0", "panda_lnk8")


def test_structure_of_every_arm_file_agrees_with_yourdfpy(arm):
    name, chain, model = arm
    structure = urdf_structure(erd_path(ARMS[name][0]), package_dirs=erd_package_dirs())
    assert structure.link_names == tuple(link.name for link in model.robot.links)
    assert structure.joint_names == tuple(joint.name for joint in model.robot.joints)
    path = structure.path(chain.base_link, chain.tip_link)
    assert [j.name for j in path if j.moving and j.mimic is None] == list(chain.joint_names)
    assert all(not link.missing_meshes for link in structure.links)
    assert str(structure).count("── ") == len(structure.joints)


# ----------------------------------------------------------------------------- every file of the package


def _every_urdf() -> list[str]:
    root = erd_root()
    if root is None:
        return []
    return sorted(str(p.relative_to(root / "robots")) for p in (root / "robots").rglob("*.urdf"))


@pytest.mark.slow
@pytest.mark.parametrize("relative", _every_urdf())
def test_every_chain_of_every_file_matches_yourdfpy(relative):
    """Every root → leaf path of every file: it loads, or it is refused for a stated reason."""
    path = erd_path(relative)
    try:
        structure = urdf_structure(path, package_dirs=erd_package_dirs())
    except URDFError as exc:
        refusal = str(exc)
    else:
        refusal = None
    if refusal is not None:
        assert "no name attribute" in refusal or "defines no links" in refusal  # an empty placeholder
        return
    model = yourdfpy_model(path)
    for leaf in structure.leaves:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", robokin.URDFWarning)
                chain = Chain.from_urdf(path, structure.roots[0], leaf, package_dirs=erd_package_dirs())
        except URDFError as exc:
            refusal = str(exc)
        else:
            check_fk_against_yourdfpy(chain, model, seed=len(leaf), count=1)
            continue
        assert any(reason in refusal for reason in ("no moving joint", "mimics", "same link")), refusal


# ----------------------------------------------------------------------------- vendor fixtures


def test_drake_namespaced_file_loads_with_a_warning_naming_what_was_ignored():
    path = VENDOR / "drake_namespaced.urdf"
    with pytest.warns(robokin.URDFWarning, match="vendor-extension markup ignored") as caught:
        chain = Chain.from_urdf(path)
    (warning,) = caught
    assert warning.filename == __file__
    text = str(warning.message)
    for name in (
        "<drake:proximity_properties> (1× on line 9)",
        "<drake:acceleration> (2× on lines 27, 35)",
        "<drake:collision_filter_group>",
        "attribute drake:declare_convex",
        "attribute drake:ignored_attribute",
    ):
        assert name in text
    assert chain.warnings == (text.split(": ", 1)[1],)
    assert chain.dof == 3
    check_fk_against_yourdfpy(chain, yourdfpy_model(path), seed=1, count=5)
    check_jacobians(chain, seed=2)
    check_collisions_against_yourdfpy(chain, yourdfpy_model(path))
    assert chain.collisions[2].mesh == str(VENDOR / "meshes" / "link2.obj")


def test_gazebo_markup_loads_and_only_prefixed_markup_is_reported():
    path = VENDOR / "gazebo_extensions.urdf"
    with pytest.warns(robokin.URDFWarning) as caught:
        chain = Chain.from_urdf(path)
    (message,) = chain.warnings
    assert "<sensor:camera> (1× on line 39)" in message
    assert "<gz:plugin>" in message
    # Plain <gazebo>, <transmission> and <ros2_control> blocks are URDF conventions: not reported,
    # nor elements inside an ignored one.
    for quiet in ("<gazebo", "ros2_control", "sensor:imageSize", "controller:"):
        assert quiet not in message
    assert len(caught) == 1
    assert chain.link_names[-1] == "camera_link"
    check_fk_against_yourdfpy(chain, yourdfpy_model(path), seed=3, count=5)


def test_missing_meshes_warn_once_and_the_chain_is_complete():
    path = VENDOR / "missing_meshes.urdf"
    with pytest.warns(robokin.MeshWarning, match="5 mesh findings") as caught:
        chain = Chain.from_urdf(path)
    assert len(caught) == 1
    assert caught[0].filename == __file__
    assert "package_dirs={'vendor_arm_description': ...}" in str(caught[0].message)
    assert len(chain.warnings) == 5
    assert sum("not checked for collisions" in w for w in chain.warnings) == 2
    assert sum("it is not drawn" in w for w in chain.warnings) == 3
    assert [c.mesh for c in chain.collisions] == [None, str(VENDOR / "meshes" / "link2.obj"), None]
    assert [v.mesh for v in chain.visuals] == [None, None, None]
    np.testing.assert_array_equal(chain.visuals[1].size, [0.001, 0.001, 0.001])
    check_fk_against_yourdfpy(chain, yourdfpy_model(path), seed=4, count=5)
    # The warning can be silenced by category, and the findings stay on the chain.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", robokin.MeshWarning)
        assert len(Chain.from_urdf(path).warnings) == 5


def test_missing_meshes_resolve_with_package_dirs(tmp_path):
    package = tmp_path / "vendor_arm_description"
    for rel in (
        "visual/base.dae",
        "visual/link1.dae",
        "visual/link2.dae",
        "collision/base.stl",
        "collision/link2.stl",
    ):
        (package / "meshes" / rel).parent.mkdir(parents=True, exist_ok=True)
        (package / "meshes" / rel).write_text("x")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        chain = Chain.from_urdf(
            VENDOR / "missing_meshes.urdf", package_dirs={"vendor_arm_description": package}
        )
    assert chain.warnings == ()
    assert all(c.mesh is not None and Path(c.mesh).is_file() for c in chain.collisions)


def test_collision_only_links():
    path = VENDOR / "collision_only.urdf"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        chain = Chain.from_urdf(path)
        filled = Chain.from_urdf(path, collision_from_visual=True)
    assert [(c.link, c.kind) for c in chain.collisions] == [
        ("base_link", "box"),
        ("link1", "cylinder"),
        ("link1", "sphere"),
        ("link3", "sphere"),
    ]
    assert [v.link for v in chain.visuals] == ["link2", "link3"]
    check_collisions_against_yourdfpy(chain, yourdfpy_model(path))
    # collision_from_visual fills link2 (visual only) and keeps link3's own collision sphere.
    assert [(c.link, c.kind) for c in filled.collisions] == [
        ("base_link", "box"),
        ("link1", "cylinder"),
        ("link1", "sphere"),
        ("link2", "cylinder"),
        ("link3", "sphere"),
    ]
    np.testing.assert_array_equal(filled.collisions[4].size, [0.035])
    np.testing.assert_array_equal(filled.collisions[3].size, [0.04, 0.3])
    check_fk_against_yourdfpy(chain, yourdfpy_model(path), seed=5, count=5)
