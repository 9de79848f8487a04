"""Checks of the bundled robot model files in ``robots/``.

Each URDF is loaded with yourdfpy and its forward kinematics base_link -> tool0 is compared
with an independent reference written here from the published parameters (standard and
modified DH products, product of exponentials with Modern Robotics' screw axes, the UR5, WAM and
PUMA 560 figures from tests/reference.py).
robokin itself is deliberately not imported.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yourdfpy

from tests.reference import PUMA_DH, PUMA_LIMITS_DEG, UR5_HOME, UR5_SPACE, WAM_BODY, WAM_HOME
from tests.strategies import ad, poe_fk, poe_fk_body

ROBOTS_DIR = Path(__file__).resolve().parents[1] / "robots"
N_SAMPLES = 20
TOL = 1e-10
PI = math.pi

# ----------------------------------------------------------------------------- reference maths


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    T = np.eye(4)
    T[1:3, 1:3] = [[c, -s], [s, c]]
    return T


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    T = np.eye(4)
    T[0:2, 0:2] = [[c, -s], [s, c]]
    return T


def trans(x: float, y: float, z: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def dh_standard(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Distal DH: Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    return rot_z(theta) @ trans(0, 0, d) @ trans(a, 0, 0) @ rot_x(alpha)


def dh_modified(a: float, alpha: float, d: float, theta: float) -> np.ndarray:
    """Proximal (Craig) DH: Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)."""
    return rot_x(alpha) @ trans(a, 0, 0) @ rot_z(theta) @ trans(0, 0, d)


def poe_space(M, screws, q) -> np.ndarray:
    return poe_fk(np.asarray(screws, float), np.asarray(M, float), np.asarray(q, float))


def poe_body(M, screws, q) -> np.ndarray:
    return poe_fk_body(np.asarray(screws, float), np.asarray(M, float), np.asarray(q, float))


# ----------------------------------------------------------------------------- published models
# Modern Robotics Example 6.1: planar 2R, links of 1 m (body form).
P2_M = trans(2, 0, 0)
P2_B = [(0, 0, 1, 0, 2, 0), (0, 0, 1, 0, 1, 0)]

# Planar 3R, L = (3, 2, 1): joints at x = 0, 3, 5, tool at x = 6 (space form).
P3_M = trans(6, 0, 0)
P3_S = [(0, 0, 1, 0, 0, 0), (0, 0, 1, 0, -3, 0), (0, 0, 1, 0, -5, 0)]

# Corke's Stanford arm, standard DH rows (theta, d, a, alpha); None marks the joint variable.
STANFORD_DH = [
    (None, 0.412, 0.0, -PI / 2),
    (None, 0.154, 0.0, PI / 2),
    (-PI / 2, None, 0.0203, 0.0),
    (None, 0.0, 0.0, -PI / 2),
    (None, 0.0, 0.0, PI / 2),
    (None, 0.0, 0.0, 0.0),
]
STANFORD_LIMITS = [
    (math.radians(-170), math.radians(170)),
    (math.radians(-170), math.radians(170)),
    (0.3048, 1.27),
    (math.radians(-170), math.radians(170)),
    (math.radians(-90), math.radians(90)),
    (math.radians(-170), math.radians(170)),
]

# Franka Panda, modified DH rows (a_{j-1}, alpha_{j-1}, d_j) exactly as in the reference table,
# which lists the 0.107 m flange distance as d7. Rz(q7) and Tz(d7) commute, so this single
# product equals "frame 7 with d7 = 0, then the flange 0.107 along z7".
PANDA_MDH = [
    (0.0, 0.0, 0.333),
    (0.0, -PI / 2, 0.0),
    (0.0, PI / 2, 0.316),
    (0.0825, PI / 2, 0.0),
    (-0.0825, -PI / 2, 0.384),
    (0.0, PI / 2, 0.0),
    (0.088, PI / 2, 0.107),
]
PANDA_LIMITS = [
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-3.0718, -0.0698),
    (-2.8973, 2.8973),
    (-0.0175, 3.7525),
    (-2.8973, 2.8973),
]


def fk_puma(q):
    T = np.eye(4)
    for (d, a, alpha), th in zip(PUMA_DH, q, strict=True):
        T = T @ dh_standard(th, d, a, alpha)
    return T


def fk_stanford(q):
    T = np.eye(4)
    for (theta, d, a, alpha), qi in zip(STANFORD_DH, q, strict=True):
        # revolute rows take q as theta; the prismatic row (fixed theta) takes q as d
        A = dh_standard(qi, d, a, alpha) if theta is None else dh_standard(theta, qi, a, alpha)
        T = T @ A
    return T


def fk_panda(q):
    T = np.eye(4)
    for (a, alpha, d), th in zip(PANDA_MDH, q, strict=True):
        T = T @ dh_modified(a, alpha, d, th)
    return T


# name -> (dof, reference forward kinematics, joint types, expected limits or None)
ROBOTS = {
    "planar2r": (2, lambda q: poe_body(P2_M, P2_B, q), "RR", [(-PI, PI)] * 2),
    "planar3r": (3, lambda q: poe_space(P3_M, P3_S, q), "RRR", [(-PI, PI)] * 3),
    "ur5": (6, lambda q: poe_space(UR5_HOME, UR5_SPACE, q), "RRRRRR", [(-2 * PI, 2 * PI)] * 6),
    "wam": (7, lambda q: poe_body(WAM_HOME, WAM_BODY, q), "RRRRRRR", None),
    "puma560": (6, fk_puma, "RRRRRR", [tuple(map(math.radians, lim)) for lim in PUMA_LIMITS_DEG]),
    "stanford": (6, fk_stanford, "RRPRRR", STANFORD_LIMITS),
    "panda": (7, fk_panda, "RRRRRRR", PANDA_LIMITS),
}
NAMES = sorted(ROBOTS)


# ----------------------------------------------------------------------------- helpers


@pytest.fixture(scope="module", params=NAMES)
def robot(request):
    return request.param, load(request.param)


def load(name: str) -> yourdfpy.URDF:
    return yourdfpy.URDF.load(str(ROBOTS_DIR / f"{name}.urdf"), build_scene_graph=True, load_meshes=False)


def joint_names(dof: int) -> list[str]:
    return [f"joint{i}" for i in range(1, dof + 1)]


def fk_urdf(urdf: yourdfpy.URDF, q) -> np.ndarray:
    urdf.update_cfg({f"joint{i}": float(v) for i, v in enumerate(q, start=1)})
    return np.array(urdf.get_transform("tool0", "base_link"))


def limits_of(urdf: yourdfpy.URDF, dof: int):
    return [(urdf.joint_map[n].limit.lower, urdf.joint_map[n].limit.upper) for n in joint_names(dof)]


def random_configs(urdf: yourdfpy.URDF, dof: int, seed: int):
    rng = np.random.default_rng(seed)
    lims = np.array(limits_of(urdf, dof), dtype=float)
    return rng.uniform(lims[:, 0], lims[:, 1], size=(N_SAMPLES, dof))


# ----------------------------------------------------------------------------- kinematics


@pytest.mark.parametrize("name", NAMES)
def test_forward_kinematics_matches_reference(name):
    dof, fk_ref, _, _ = ROBOTS[name]
    urdf = load(name)
    seed = 1000 + NAMES.index(name)
    for q in random_configs(urdf, dof, seed):
        T_urdf = fk_urdf(urdf, q)
        T_ref = fk_ref(q)
        err = np.abs(T_urdf - T_ref).max()
        assert err < TOL, f"{name}: |T_urdf - T_ref| = {err:.3e} at q = {q.tolist()}"


@pytest.mark.parametrize("name", NAMES)
def test_zero_configuration_matches_reference(name):
    dof, fk_ref, _, _ = ROBOTS[name]
    urdf = load(name)
    np.testing.assert_allclose(fk_urdf(urdf, np.zeros(dof)), fk_ref(np.zeros(dof)), atol=TOL, rtol=0)


def test_planar_home_poses():
    np.testing.assert_allclose(fk_urdf(load("planar2r"), [0, 0]), trans(2, 0, 0), atol=TOL, rtol=0)
    np.testing.assert_allclose(fk_urdf(load("planar3r"), [0, 0, 0]), trans(6, 0, 0), atol=TOL, rtol=0)


def test_planar2r_example_6_1_goal():
    """MR Example 6.1: theta_d = (30 deg, 90 deg) reaches T_sd (given to 3 decimals)."""
    T_sd = np.array([[-0.5, -0.866, 0, 0.366], [0.866, -0.5, 0, 1.366], [0, 0, 1, 0], [0, 0, 0, 1]])
    T = fk_urdf(load("planar2r"), np.radians([30.0, 90.0]))
    np.testing.assert_allclose(T, T_sd, atol=5e-4, rtol=0)


def test_ur5_home_is_M():
    np.testing.assert_allclose(fk_urdf(load("ur5"), np.zeros(6)), UR5_HOME, atol=TOL, rtol=0)


def test_ur5_reference_pose():
    T_ref = np.array([[0, -1, 0, 0.095], [1, 0, 0, 0.109], [0, 0, 1, 0.988], [0, 0, 0, 1]], float)
    T = fk_urdf(load("ur5"), [0, -PI / 2, 0, 0, PI / 2, 0])
    np.testing.assert_allclose(T, T_ref, atol=1e-9, rtol=0)


def test_wam_home_is_M():
    np.testing.assert_allclose(fk_urdf(load("wam"), np.zeros(7)), WAM_HOME, atol=TOL, rtol=0)


def test_wam_reference_pose():
    """The reference pose is printed to 6 decimals."""
    T_ref = np.array([[0, 0, -1, 0.315729], [0, 1, 0, 0], [1, 0, 0, 0.657089], [0, 0, 0, 1]], float)
    T = fk_urdf(load("wam"), [0, PI / 4, 0, -PI / 4, 0, -PI / 2, 0])
    np.testing.assert_allclose(T, T_ref, atol=1e-6, rtol=0)


def space_screws_from_urdf(urdf: yourdfpy.URDF, dof: int) -> np.ndarray:
    """Joint screw axes at q = 0, in base_link, from the URDF's joint frames."""
    urdf.update_cfg(np.zeros(dof))
    screws = []
    for n in joint_names(dof):
        j = urdf.joint_map[n]
        T = np.array(urdf.get_transform(j.child, "base_link"))  # joint frame at q = 0
        w = T[:3, :3] @ (np.asarray(j.axis, float) / np.linalg.norm(j.axis))
        p = T[:3, 3]
        screws.append(np.concatenate([w, -np.cross(w, p)]))
    return np.array(screws)


def test_ur5_space_screws_are_mr():
    np.testing.assert_allclose(space_screws_from_urdf(load("ur5"), 6), UR5_SPACE, atol=TOL, rtol=0)


def test_wam_space_screws_are_ad_M_of_body_screws():
    expected = np.array([ad(WAM_HOME) @ B for B in WAM_BODY])
    np.testing.assert_allclose(space_screws_from_urdf(load("wam"), 7), expected, atol=TOL, rtol=0)


def test_panda_flange_distance():
    """tool0 sits 0.107 m along z of link7 (the flange), for any q."""
    urdf = load("panda")
    urdf.update_cfg([0.4, -0.3, 0.2, -1.5, 0.1, 1.5, 0.7])
    T = np.array(urdf.get_transform("tool0", "link7"))
    np.testing.assert_allclose(T, trans(0, 0, 0.107), atol=TOL, rtol=0)


def test_reference_fk_is_not_trivial():
    """Guard: the reference functions respond to q (so the comparisons above can fail)."""
    for name in NAMES:
        dof, fk_ref, _, _ = ROBOTS[name]
        q = np.full(dof, 0.3)
        assert np.abs(fk_ref(q) - fk_ref(np.zeros(dof))).max() > 1e-3, name


# ----------------------------------------------------------------------------- structure


def test_structure(robot):
    name, urdf = robot
    dof, _, types, _ = ROBOTS[name]
    assert urdf.robot.name == name
    assert urdf.base_link == "base_link"
    parents = {j.parent for j in urdf.robot.joints}
    leaves = [link.name for link in urdf.robot.links if link.name not in parents]
    assert leaves == ["tool0"]
    assert urdf.actuated_joint_names == joint_names(dof)
    # single serial chain: base_link -> link1 -> ... -> linkN -> tool0
    chain = ["base_link"] + [f"link{i}" for i in range(1, dof + 1)] + ["tool0"]
    assert sorted(link.name for link in urdf.robot.links) == sorted(chain)
    assert len(urdf.robot.joints) == dof + 1
    for i in range(1, dof + 1):
        j = urdf.joint_map[f"joint{i}"]
        assert (j.parent, j.child) == (chain[i - 1], chain[i])
        assert j.type == {"R": "revolute", "P": "prismatic"}[types[i - 1]]
    fixed = [j for j in urdf.robot.joints if j.type == "fixed"]
    assert len(fixed) == 1
    assert (fixed[0].parent, fixed[0].child) == (f"link{dof}", "tool0")


def test_joint_limits(robot):
    name, urdf = robot
    dof, _, _, expected = ROBOTS[name]
    for n in joint_names(dof):
        lim = urdf.joint_map[n].limit
        assert lim is not None, n
        for v in (lim.lower, lim.upper, lim.effort, lim.velocity):
            assert v is not None, n
            assert math.isfinite(v), n
        assert lim.lower < lim.upper, n
        assert lim.effort > 0, n
        assert lim.velocity > 0, n
    if expected is not None:
        np.testing.assert_allclose(np.array(limits_of(urdf, dof)), np.array(expected), atol=1e-12, rtol=0)


def test_wam_limits_symmetric_pi():
    urdf = load("wam")
    np.testing.assert_allclose(np.array(limits_of(urdf, 7)), [(-PI, PI)] * 7, atol=1e-12, rtol=0)


def test_inertials(robot):
    name, urdf = robot
    moving = [j.child for j in urdf.robot.joints if j.type != "fixed"]
    assert moving, name
    for link_name in moving:
        inertial = urdf.link_map[link_name].inertial
        assert inertial is not None, f"{name}/{link_name} has no inertial"
        assert inertial.mass is not None, f"{name}/{link_name}"
        assert inertial.mass > 0, f"{name}/{link_name}"
        inertia = np.asarray(inertial.inertia, float)
        assert np.allclose(inertia, inertia.T)
        eig = np.linalg.eigvalsh(inertia)
        assert eig.min() > 0, f"{name}/{link_name}: inertia not positive definite {eig}"
        # a real body: each principal moment is at most the sum of the other two
        assert eig[2] <= eig[0] + eig[1] + 1e-12, f"{name}/{link_name}: triangle inequality {eig}"
        assert np.all(np.isfinite(inertial.origin))


def test_inertia_attributes_written_out():
    """yourdfpy fills missing ixx/iyy/izz with 1.0: check the XML itself has all six."""
    for name in NAMES:
        root = ET.parse(ROBOTS_DIR / f"{name}.urdf").getroot()
        for link in root.findall("link"):
            inertial = link.find("inertial")
            if inertial is None:
                continue
            inertia = inertial.find("inertia")
            assert inertia is not None, f"{name}/{link.get('name')}"
            assert {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"} <= set(inertia.attrib)
            assert inertial.find("mass") is not None
            assert inertial.find("origin") is not None


def test_visuals_and_materials():
    for name in NAMES:
        root = ET.parse(ROBOTS_DIR / f"{name}.urdf").getroot()
        materials = {m.get("name"): m for m in root.findall("material")}
        assert len(materials) >= 3, name
        for m in materials.values():
            rgba = [float(x) for x in m.find("color").get("rgba").split()]
            assert len(rgba) == 4
            assert all(0.0 <= x <= 1.0 for x in rgba)
        for link in root.findall("link"):
            visuals = link.findall("visual")
            assert visuals, f"{name}/{link.get('name')} has no visual"
            for v in visuals:
                assert v.find("geometry") is not None
                assert v.find("material").get("name") in materials


def test_files_start_with_source_comment():
    for name in NAMES:
        text = (ROBOTS_DIR / f"{name}.urdf").read_text(encoding="utf-8")
        if text.startswith("<?xml"):
            text = text[text.index("?>") + 2 :]
        assert text.lstrip().startswith("<!--"), name
