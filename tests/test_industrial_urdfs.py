"""robokin on robot descriptions written the way ROS-Industrial and vendor packages write them.

The fixtures in ``tests/fixtures/industrial/`` are written here from published kinematic
parameters (ABB IRB 2400, KUKA KR 6 R900, UR10e, a KUKA-iiwa-like 7R arm) in the layout of
third-party URDFs: ``base_link``/``flange``/``tool0`` frames, a ``world`` link above the robot,
flipped joint axes, π/2 printed as 1.5708 or 1.570796327, inertials, primitive visuals and
``package://`` meshes that cannot be found.

Every check compares robokin with something it does not compute itself: yourdfpy's scene graph,
a naive product of the URDF's joint transforms read here with ``xml.etree`` (``NaiveURDF``),
central finite differences of that product, and the joint values the targets were made from.
"""

from __future__ import annotations

import itertools
import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import yourdfpy

from robokin import Chain, URDFError
from robokin.ik import get_solver
from tests.reference import UR5_HOME, UR5_SPACE
from tests.strategies import poe_fk

FIXTURES = Path(__file__).resolve().parent / "fixtures" / "industrial"
N_FK = 20
N_IK = 300
N_REDUNDANT = 100
FK_TOL = 1e-10
Q_TOL = 1e-8
POSE_TOL = 1e-9
LIMIT_SLACK = 1e-10
TWO_PI = 2.0 * math.pi
# The quarter turns the ABB fixture writes as 1.5708 (rewritten at full precision for a variant).
ROUNDED_QUARTER = re.compile(r"(?<![\d.])1\.5708(?!\d)")


# ----------------------------------------------------------------------------- naive URDF kinematics


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF's fixed-axis roll-pitch-yaw: Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (f(a) for a in (roll, pitch, yaw) for f in (math.cos, math.sin))
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def rotations_about(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rodrigues' formula for a unit ``axis`` and ``(N,)`` angles: ``(N, 4, 4)`` rotations."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    out = np.tile(np.eye(4), (angles.shape[0], 1, 1))
    out[:, :3, :3] = np.eye(3) + s * k + (1.0 - c) * (k @ k)
    return out


def rotation_angle(r: np.ndarray) -> np.ndarray:
    """Angle [rad] of ``(..., 3, 3)`` rotations, accurate near 0."""
    anti = np.stack(
        (r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]), -1
    )
    return np.arctan2(0.5 * np.linalg.norm(anti, axis=-1), 0.5 * (np.trace(r, axis1=-2, axis2=-1) - 1.0))


@dataclass(frozen=True)
class UrdfJoint:
    name: str
    kind: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float
    velocity: float


class NaiveURDF:
    """Forward kinematics straight from the XML: the product of joint origins and joint rotations."""

    def __init__(self, path: Path) -> None:
        root = ET.parse(path).getroot()
        self.joints: dict[str, UrdfJoint] = {}
        self.parent_joint: dict[str, UrdfJoint] = {}
        self.visual_meshes: list[tuple[str, str]] = []
        for link in root.iter("link"):
            for mesh in link.findall("visual/geometry/mesh"):
                self.visual_meshes.append((link.get("name", ""), mesh.get("filename", "")))
        self.inertial_links = {
            link.get("name") for link in root.iter("link") if link.find("inertial") is not None
        }
        for element in root.findall("joint"):
            origin = np.eye(4)
            o = element.find("origin")
            if o is not None:
                origin[:3, :3] = rpy_matrix(*map(float, o.get("rpy", "0 0 0").split()))
                origin[:3, 3] = [float(x) for x in o.get("xyz", "0 0 0").split()]
            a = element.find("axis")
            axis = np.array([float(x) for x in (a.get("xyz") if a is not None else "1 0 0").split()])
            lim = element.find("limit")
            lower = float(lim.get("lower", "-inf")) if lim is not None else -math.inf
            upper = float(lim.get("upper", "inf")) if lim is not None else math.inf
            velocity = float(lim.get("velocity", "inf")) if lim is not None else math.inf
            joint = UrdfJoint(
                element.get("name", ""),
                element.get("type", ""),
                element.find("parent").get("link"),
                element.find("child").get("link"),
                origin,
                axis / np.linalg.norm(axis),
                lower,
                upper,
                velocity,
            )
            self.joints[joint.name] = joint
            self.parent_joint[joint.child] = joint

    def path(self, link: str) -> list[UrdfJoint]:
        """Joints from the root down to ``link``."""
        out = []
        while link in self.parent_joint:
            joint = self.parent_joint[link]
            out.append(joint)
            link = joint.parent
        return out[::-1]

    def moving_joints(self, base: str, tip: str) -> list[UrdfJoint]:
        below_base = {j.name for j in self.path(base)}
        return [j for j in self.path(tip) if j.kind != "fixed" and j.name not in below_base]

    def _from_root(self, link: str, values: dict[str, np.ndarray], count: int) -> np.ndarray:
        t = np.tile(np.eye(4), (count, 1, 1))
        for joint in self.path(link):
            t = t @ joint.origin
            if joint.kind != "fixed":
                t = t @ rotations_about(joint.axis, values[joint.name])
        return t

    def fk(self, q: np.ndarray, names: tuple[str, ...], link: str, base: str) -> np.ndarray:
        """``(N, 4, 4)`` poses T_base_link at ``(N, n)`` joint values (or ``(4, 4)`` for ``(n,)``)."""
        batch = np.atleast_2d(np.asarray(q, dtype=float))
        values = {name: batch[:, i] for i, name in enumerate(names)}
        t = np.linalg.inv(self._from_root(base, values, batch.shape[0])) @ self._from_root(
            link, values, batch.shape[0]
        )
        return t[0] if np.ndim(q) == 1 else t


# ----------------------------------------------------------------------------- published models


def _screw(direction: tuple[float, ...], point: tuple[float, ...]) -> np.ndarray:
    w = np.array(direction, dtype=float)
    return np.concatenate((w, -np.cross(w, point)))


def _pose(rotation: list[list[float]], position: tuple[float, ...]) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = rotation
    t[:3, 3] = position
    return t


# Tool z along base x, tool x along base −z (tool0 of the ABB and KUKA arms at q = 0).
_FORWARD = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]]


def abb_irb2400_model() -> tuple[list[np.ndarray], np.ndarray]:
    d1, a1, a2, a3, d4, d6 = 0.615, 0.100, 0.705, 0.135, 0.755, 0.085
    shoulder, elbow, wrist = (a1, 0, d1), (a1, 0, d1 + a2), (a1 + d4, 0, d1 + a2 + a3)
    x, y, z = (1, 0, 0), (0, 1, 0), (0, 0, 1)
    screws = [_screw(z, (0, 0, 0)), _screw(y, shoulder), _screw(y, elbow)]
    screws += [_screw(x, wrist), _screw(y, wrist), _screw(x, wrist)]
    return screws, _pose(_FORWARD, (a1 + d4 + d6, 0, d1 + a2 + a3))


def kuka_kr6_model() -> tuple[list[np.ndarray], np.ndarray]:
    a1, d1, a2, a3, d4, d6 = 0.025, 0.400, 0.455, 0.035, 0.420, 0.080
    wrist = (a1 + a2 + d4, 0, d1 + a3)
    screws = [
        _screw((0, 0, -1), (0, 0, 0)),
        _screw((0, 1, 0), (a1, 0, d1)),
        _screw((0, -1, 0), (a1 + a2, 0, d1)),
    ]
    screws += [_screw((-1, 0, 0), wrist), _screw((0, 1, 0), wrist), _screw((-1, 0, 0), wrist)]
    return screws, _pose(_FORWARD, (a1 + a2 + d4 + d6, 0, d1 + a3))


def ur10e_dh(q: np.ndarray) -> np.ndarray:
    """world → tool0 of the UR10e fixture: its mounting, Rz(π), then the standard DH product."""
    d = (0.1807, 0, 0, 0.17415, 0.11985, 0.11655)
    a = (0, -0.6127, -0.57155, 0, 0, 0)
    alpha = (math.pi / 2, 0, 0, math.pi / 2, -math.pi / 2, 0)
    t = _pose(rpy_matrix(0, 0, math.pi / 4), (0.2, -0.1, 0.75)) @ _pose(rpy_matrix(0, 0, math.pi), (0, 0, 0))
    for qi, di, ai, al in zip(q, d, a, alpha, strict=True):
        t = t @ _pose(rpy_matrix(0, 0, qi), (0, 0, 0)) @ _pose(rpy_matrix(al, 0, 0), (ai, 0, di))
    return t


def seven_dof_model() -> tuple[list[np.ndarray], np.ndarray]:
    d1, d3, d5, d7 = 0.36, 0.42, 0.40, 0.126
    z, y = (0, 0, 1), (0, 1, 0)
    screws = [
        _screw(z, (0, 0, 0)),
        _screw(y, (0, 0, d1)),
        _screw(z, (0, 0, 0)),
        _screw((0, -1, 0), (0, 0, d1 + d3)),
    ]
    screws += [_screw(z, (0, 0, 0)), _screw(y, (0, 0, d1 + d3 + d5)), _screw(z, (0, 0, 0))]
    return screws, _pose(np.eye(3).tolist(), (0, 0, d1 + d3 + d5 + d7))


# ----------------------------------------------------------------------------- the robots


@dataclass(frozen=True)
class Robot:
    """A fixture and what robokin is expected to make of it."""

    key: str
    file: str
    tip: str | None
    solver: str | None
    approximate: bool
    precise: bool = False  # rewrite the rounded quarter turns at full precision


ROBOTS = (
    Robot("abb_irb2400", "abb_irb2400_like.urdf", None, "puma-type", approximate=True),
    Robot("abb_irb2400_precise", "abb_irb2400_like.urdf", None, "puma-type", approximate=False, precise=True),
    Robot("kuka_kr6", "kuka_kr6_like.urdf", None, "puma-type", approximate=False),
    Robot("ur10e", "ur10e_like.urdf", "tool0", "ur-type", approximate=False),
    Robot("seven_dof", "seven_dof_like.urdf", None, None, approximate=False),
)
SIX_DOF = tuple(r for r in ROBOTS if r.solver is not None)


@dataclass(frozen=True)
class Loaded:
    robot: Robot
    path: Path
    chain: Chain
    naive: NaiveURDF

    def reference_fk(self, q: np.ndarray, link: str | None = None) -> np.ndarray:
        chain = self.chain
        return self.naive.fk(q, chain.joint_names, link or chain.tip_link, chain.base_link)

    def random_q(self, rng: np.random.Generator, count: int) -> np.ndarray:
        return rng.uniform(self.chain.lower, self.chain.upper, size=(count, self.chain.dof))


@pytest.fixture(scope="module")
def loaded(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Loaded:
    robot: Robot = request.param
    path = FIXTURES / robot.file
    if robot.precise:
        text = path.read_text(encoding="utf-8")
        text, count = ROUNDED_QUARTER.subn(repr(math.pi / 2), text)
        assert count >= 4
        path = tmp_path_factory.mktemp(robot.key) / robot.file
        path.write_text(text, encoding="utf-8")
    chain = Chain.from_urdf(path, tip=robot.tip)
    return Loaded(robot, path, chain, NaiveURDF(path))


def _param(robots: tuple[Robot, ...]) -> pytest.MarkDecorator:
    return pytest.mark.parametrize("loaded", robots, ids=[r.key for r in robots], indirect=True)


def _seed(loaded: Loaded, salt: int) -> np.random.Generator:
    return np.random.default_rng([salt, *loaded.robot.key.encode()])


def _pose_gap(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position distance [m] and rotation angle [rad] between poses ``(..., 4, 4)``."""
    dp = np.linalg.norm(a[..., :3, 3] - b[..., :3, 3], axis=-1)
    r = np.swapaxes(a[..., :3, :3], -1, -2) @ b[..., :3, :3]
    return dp, rotation_angle(r)


def _assert_reaches(reached: np.ndarray, targets: np.ndarray, tol: float) -> None:
    """Every pose within ``tol`` of its target, in position [m] and in rotation angle [rad]."""
    dp, dw = _pose_gap(reached, targets)
    assert dp.max() <= tol, f"position error {dp.max():.3g} m"
    assert dw.max() <= tol, f"orientation error {dw.max():.3g} rad"


def _wrapped(d: np.ndarray) -> np.ndarray:
    return (d + math.pi) % TWO_PI - math.pi


def _in_limits(chain: Chain, q: np.ndarray) -> np.ndarray:
    return np.all((q >= chain.lower - LIMIT_SLACK) & (q <= chain.upper + LIMIT_SLACK), axis=-1)


# ----------------------------------------------------------------------------- loading


@_param(ROBOTS)
def test_loads_with_warnings_for_the_missing_meshes(loaded: Loaded) -> None:
    chain, naive = loaded.chain, loaded.naive
    assert naive.visual_meshes, "each fixture references at least one mesh"
    for link, uri in naive.visual_meshes:
        assert uri.startswith("package://")
        assert any(link in w and uri in w and "not found" in w for w in chain.warnings), (link, uri)
    # Nothing else is wrong with these files: every warning is about a missing (visual or
    # collision) mesh, and each visual mesh has one.
    assert all(" mesh 'package://" in w and "not found" in w for w in chain.warnings), chain.warnings
    assert sum("collision mesh" not in w for w in chain.warnings) == len(naive.visual_meshes)
    drawn = {(v.link, v.kind) for v in chain.visuals}
    assert any(kind in ("box", "cylinder") for _, kind in drawn)
    assert all(v.mesh is None for v in chain.visuals if v.kind == "mesh")
    on_chain = set(chain.link_names)
    assert {i.link for i in chain.inertials} == naive.inertial_links & on_chain


@_param(ROBOTS)
def test_joints_and_limits_are_the_files(loaded: Loaded) -> None:
    chain, naive = loaded.chain, loaded.naive
    joints = naive.moving_joints(chain.base_link, chain.tip_link)
    assert chain.joint_names == tuple(j.name for j in joints)
    np.testing.assert_array_equal(chain.lower, [j.lower for j in joints])
    np.testing.assert_array_equal(chain.upper, [j.upper for j in joints])
    np.testing.assert_array_equal(chain.velocity_limits, [j.velocity for j in joints])


def test_package_dirs_resolve_a_mesh_and_silence_its_warning(tmp_path: Path) -> None:
    mesh = tmp_path / "meshes" / "irb2400" / "visual" / "base_link.stl"
    mesh.parent.mkdir(parents=True)
    mesh.write_text("solid base_link\nendsolid base_link\n", encoding="ascii")
    chain = Chain.from_urdf(
        FIXTURES / "abb_irb2400_like.urdf", package_dirs={"abb_irb2400_like_support": tmp_path}
    )
    found = {v.link: v.mesh for v in chain.visuals if v.kind == "mesh"}
    assert found["base_link"] is not None
    assert Path(found["base_link"]).samefile(mesh)
    assert found["link_4"] is None
    assert len(chain.warnings) == 1
    assert "link_4.dae" in chain.warnings[0]


def test_ur_tip_must_be_named_when_two_leaves_hang_below_the_base() -> None:
    # ur_description's layout: the ROS-Industrial "base" frame is a second leaf besides tool0.
    with pytest.raises(URDFError, match="ambiguous") as info:
        Chain.from_urdf(FIXTURES / "ur10e_like.urdf")
    assert "'tool0'" in str(info.value)
    assert "'base'" in str(info.value)
    mounted = Chain.from_urdf(FIXTURES / "ur10e_like.urdf", tip="tool0")
    on_robot = Chain.from_urdf(FIXTURES / "ur10e_like.urdf", base="base_link", tip="tool0")
    assert mounted.base_link == "world"
    assert on_robot.base_link == "base_link"
    assert mounted.analytic_solver == on_robot.analytic_solver == "ur-type"
    q = np.linspace(-1.0, 1.2, 6)
    np.testing.assert_allclose(
        mounted.fk(q), mounted.fk(np.zeros(6), "base_link") @ on_robot.fk(q), rtol=0, atol=FK_TOL
    )


# ----------------------------------------------------------------------------- forward kinematics


@_param(ROBOTS)
def test_fixture_encodes_the_published_parameters(loaded: Loaded) -> None:
    # Guards the fixtures themselves: base → tip as written from the published numbers. π/2
    # printed as 1.5708 moves the ABB's tool by micrometres (|1.5708 − π/2| ≈ 3.7e-6 rad).
    key = loaded.robot.key
    tol = 1e-5 if key == "abb_irb2400" else 1e-9
    qs = loaded.random_q(_seed(loaded, 10), N_FK)
    if key == "ur10e":
        expected = np.array([ur10e_dh(q) for q in qs])
    else:
        model = {"kuka_kr6": kuka_kr6_model, "seven_dof": seven_dof_model}.get(key, abb_irb2400_model)
        screws, home = model()
        expected = np.array([poe_fk(screws, home, q) for q in qs])
    np.testing.assert_allclose(loaded.reference_fk(qs), expected, rtol=0, atol=tol)
    np.testing.assert_allclose(loaded.chain.fk(qs), expected, rtol=0, atol=tol)


@_param(ROBOTS)
def test_fk_matches_yourdfpy_for_every_frame(loaded: Loaded) -> None:
    chain = loaded.chain
    urdf = yourdfpy.URDF.load(
        str(loaded.path), load_meshes=False, build_collision_scene_graph=False, load_collision_meshes=False
    )
    assert set(chain.joint_names) <= set(urdf.actuated_joint_names)
    qs = loaded.random_q(_seed(loaded, 1), N_FK)
    links = chain.link_names
    assert len(links) >= chain.dof + 2
    batch = chain.link_frames(qs)
    for i, q in enumerate(qs):
        urdf.update_cfg(dict(zip(chain.joint_names, q.tolist(), strict=True)))
        for k, link in enumerate(links):
            expected = urdf.get_transform(frame_to=link, frame_from=chain.base_link)
            np.testing.assert_allclose(chain.fk(q, link), expected, rtol=0, atol=FK_TOL, err_msg=link)
            np.testing.assert_allclose(batch[i, k], expected, rtol=0, atol=FK_TOL, err_msg=link)


@_param(ROBOTS)
def test_fk_matches_the_naive_product_of_the_files_joints(loaded: Loaded) -> None:
    chain = loaded.chain
    qs = loaded.random_q(_seed(loaded, 2), N_FK)
    for link in chain.link_names:
        np.testing.assert_allclose(chain.fk(qs, link), loaded.reference_fk(qs, link), rtol=0, atol=FK_TOL)


def _numerical_jacobians(loaded: Loaded, q: np.ndarray, link: str, h: float = 1e-6) -> tuple[np.ndarray, ...]:
    """Central differences of the naive fk: (J_space, J_body), rows (ω, v)."""
    n = q.shape[0]
    steps = np.concatenate((q + h * np.eye(n), q - h * np.eye(n)))
    t = loaded.reference_fk(q, link)
    moved = loaded.reference_fk(steps, link)
    dt = (moved[:n] - moved[n:]) / (2.0 * h)  # dT/dq_i
    t_inv = np.linalg.inv(t)

    def vee(m: np.ndarray) -> np.ndarray:
        return np.stack((m[:, 2, 1], m[:, 0, 2], m[:, 1, 0], m[:, 0, 3], m[:, 1, 3], m[:, 2, 3]), axis=1).T

    return vee(dt @ t_inv), vee(t_inv @ dt)


@_param(ROBOTS)
def test_jacobians_match_central_differences(loaded: Loaded) -> None:
    chain = loaded.chain
    qs = loaded.random_q(_seed(loaded, 3), 4)
    for link in chain.link_names:
        for q in qs:
            j_space, j_body = _numerical_jacobians(loaded, q, link)
            np.testing.assert_allclose(chain.jacobian(q, "space", link), j_space, rtol=0, atol=1e-8)
            np.testing.assert_allclose(chain.jacobian(q, "body", link), j_body, rtol=0, atol=1e-8)


# ----------------------------------------------------------------------------- closed-form detection


@_param(ROBOTS)
def test_closed_form_detection(loaded: Loaded) -> None:
    chain, robot = loaded.chain, loaded.robot
    assert chain.analytic_solver == robot.solver
    report = {m.name: m for m in chain.solver_report()}
    assert {"puma-type", "ur-type"} <= set(report)
    if robot.solver is None:
        assert not any(m.matched for m in report.values())
        for m in report.values():
            if not get_solver(m.name).auto:  # opt-in solvers are not tried by auto
                assert "opt in" in m.reason or get_solver(m.name).auto_all, m
                continue
            assert "7 DOF" in m.reason, m
        return
    match = report[robot.solver]
    assert match.matched
    assert match.reason.startswith("approximate" if robot.approximate else "exact"), match.reason
    if robot.approximate:
        assert "wrist centre" in match.reason  # the rounded quarter turns tilt axis 6 off it
    other = "ur-type" if robot.solver == "puma-type" else "puma-type"
    assert not report[other].matched
    assert report[other].reason


# ----------------------------------------------------------------------------- closed-form answers


@_param(SIX_DOF)
def test_ik_all_is_complete_and_every_solution_reaches_the_target(loaded: Loaded) -> None:
    chain, robot = loaded.chain, loaded.robot
    qs = loaded.random_q(_seed(loaded, 4), N_IK)
    targets = loaded.reference_fk(qs)
    gaps, solutions, rows = [], [], []
    for i, (q, target) in enumerate(zip(qs, targets, strict=True)):
        found = chain.ik_all(target)
        assert found.solver == robot.solver
        assert len(found) >= 1, f"no solution for q = {q.tolist()}"
        diff = np.abs(_wrapped(found.q - q)).max(axis=1)
        gaps.append(diff.min())
        # Distinct branches give distinct solutions at these (non-singular) configurations.
        pairwise = np.abs(_wrapped(found.q[:, None] - found.q[None])).max(axis=-1)
        assert (pairwise + np.eye(len(found)) > 1e-6).all(), f"repeated solutions for q = {q.tolist()}"
        np.testing.assert_array_equal(found.within_limits, _in_limits(chain, found.q))
        np.testing.assert_array_equal(found.refined, np.full(len(found), robot.approximate))
        solutions.append(found.q)
        rows.extend([i] * len(found))
    worst = int(np.argmax(gaps))
    assert gaps[worst] <= Q_TOL, f"q = {qs[worst].tolist()} is missing (nearest at {gaps[worst]:.3g} rad)"
    reached = loaded.reference_fk(np.concatenate(solutions))
    _assert_reaches(reached, targets[rows], POSE_TOL)


@_param(SIX_DOF)
def test_ik_near_a_seed_returns_the_configuration_within_limits(loaded: Loaded) -> None:
    chain, robot = loaded.chain, loaded.robot
    rng = _seed(loaded, 5)
    qs = loaded.random_q(rng, N_IK)
    seeds = qs + rng.normal(scale=1e-3, size=qs.shape)
    targets = loaded.reference_fk(qs)
    answers = []
    for q, seed, target in zip(qs, seeds, targets, strict=True):
        result = chain.ik(target, q0=seed, solver=robot.solver)
        assert result.success, (q.tolist(), result.message)
        assert result.solver == robot.solver
        assert result.refined == robot.approximate
        answers.append(result.q)
        # auto: the closed form on exact geometry, the numerical default on approximate geometry
        automatic = chain.ik(target, q0=seed)
        assert automatic.success, (q.tolist(), automatic.message)
        assert automatic.solver == ("robust" if robot.approximate else robot.solver)
    answers = np.array(answers)
    assert _in_limits(chain, answers).all()
    # q itself is an in-limit solution, so the one nearest the seed is no farther than q. Within
    # about 1e-3 rad of a singularity that may be the other branch; elsewhere it is q.
    to_answer = np.linalg.norm(answers - seeds, axis=1)
    to_q = np.linalg.norm(qs - seeds, axis=1)
    assert (to_answer <= to_q + Q_TOL).all()
    same = np.abs(answers - qs).max(axis=1) <= Q_TOL
    assert same.mean() >= 0.98, f"{int((~same).sum())} of {N_IK} answers are not q"
    _assert_reaches(loaded.reference_fk(answers), targets, POSE_TOL)


@_param(tuple(r for r in SIX_DOF if not r.approximate))
def test_straight_wrist_keeps_the_seed(loaded: Loaded) -> None:
    # θ5 = 0 lines up axes 4 and 6 (PUMA-type) or axis 6 with axes 2–4 (UR-type): the usual
    # posture of an industrial wrist. The target is singular and the free joint keeps the seed's
    # value, so a seed that solves the target comes back unchanged. (The approximately matched
    # ABB file is left out: its refined answers do not keep the seed there.)
    chain = loaded.chain
    qs = loaded.random_q(_seed(loaded, 11), 100)
    qs[:, 4] = 0.0
    targets = loaded.reference_fk(qs)
    answers = []
    for q, target in zip(qs, targets, strict=True):
        result = chain.ik(target, q0=q)
        assert result.success
        assert result.singular
        answers.append(result.q)
    np.testing.assert_allclose(np.array(answers), qs, rtol=0, atol=Q_TOL)


@_param(SIX_DOF)
def test_all_equivalents_lists_every_in_limit_turn(loaded: Loaded) -> None:
    # Joints with ranges wider than 2π (ABB joint 6: ±400°, UR: ±2π) reach some angles twice or
    # three times; the list is enumerated here from the limits alone.
    chain = loaded.chain
    qs = loaded.random_q(_seed(loaded, 7), 40)
    for target in loaded.reference_fk(qs):
        base = chain.ik_all(target)
        full = chain.ik_all(target, all_equivalents=True)
        expected = []
        for row, within in zip(base.q, base.within_limits, strict=True):
            if not within:  # out-of-limit solutions are listed once, as they are
                expected.append(tuple(row))
                continue
            turns = [
                [
                    x + TWO_PI * k
                    for k in range(-3, 4)
                    if lo - LIMIT_SLACK <= x + TWO_PI * k <= hi + LIMIT_SLACK
                ]
                for x, lo, hi in zip(row, chain.lower, chain.upper, strict=True)
            ]
            expected.extend(itertools.product(*turns))
        assert len(full) == len(expected)
        order = np.lexsort(np.round(np.array(expected), 9).T)
        found = np.lexsort(np.round(full.q, 9).T)
        np.testing.assert_allclose(full.q[found], np.array(expected)[order], rtol=0, atol=1e-12)
        assert full.within_limits.sum() == len(expected) - (~base.within_limits).sum()


@_param(SIX_DOF)
def test_ik_batch_answers_like_single_calls(loaded: Loaded) -> None:
    chain = loaded.chain
    rng = _seed(loaded, 8)
    qs = loaded.random_q(rng, 100)
    seeds = qs + rng.normal(scale=1e-3, size=qs.shape)
    targets = loaded.reference_fk(qs)
    batch = chain.ik_batch(
        targets.reshape(10, 10, 4, 4), q0=seeds.reshape(10, 10, -1), solver=loaded.robot.solver
    )
    assert batch.q.shape == (10, 10, chain.dof)
    assert batch.success.all()
    answers = batch.q.reshape(-1, chain.dof)
    assert _in_limits(chain, answers).all()
    to_answer = np.linalg.norm(answers - seeds, axis=1)
    assert (to_answer <= np.linalg.norm(qs - seeds, axis=1) + Q_TOL).all()
    _assert_reaches(loaded.reference_fk(answers), targets, POSE_TOL)
    automatic = chain.ik_batch(targets, q0=seeds)  # the numerical default on approximate geometry
    assert automatic.success.all()
    assert automatic.solver == ("robust" if loaded.robot.approximate else loaded.robot.solver)


# ----------------------------------------------------------------------------- the redundant arm


@_param(tuple(r for r in ROBOTS if r.solver is None))
def test_redundant_arm_ik_from_random_starts(loaded: Loaded) -> None:
    chain = loaded.chain
    rng = _seed(loaded, 6)
    goals = loaded.random_q(rng, N_REDUNDANT)
    starts = loaded.random_q(rng, N_REDUNDANT)
    targets = loaded.reference_fk(goals)
    results = [chain.ik(t, q0=s) for t, s in zip(targets, starts, strict=True)]
    answers = np.array([r.q for r in results])
    success = np.array([r.success for r in results])
    assert _in_limits(chain, answers).all(), "an answer left the joint limits"
    assert success.mean() >= 0.99, f"{int((~success).sum())} of {N_REDUNDANT} targets failed"
    # The numerical solver's default tolerances: 1e-6 m and 1e-6 rad.
    _assert_reaches(loaded.reference_fk(answers[success]), targets[success], 1e-6)
    assert {r.solver for r in results} == {"robust"}


@_param(tuple(r for r in ROBOTS if r.solver is None))
def test_redundant_arm_ik_batch_from_random_starts(loaded: Loaded) -> None:
    chain = loaded.chain
    rng = _seed(loaded, 9)
    goals = loaded.random_q(rng, N_REDUNDANT)
    starts = loaded.random_q(rng, N_REDUNDANT)
    targets = loaded.reference_fk(goals)
    batch = chain.ik_batch(targets, q0=starts)
    assert _in_limits(chain, batch.q).all(), "an answer left the joint limits"
    assert batch.success.mean() >= 0.99
    _assert_reaches(loaded.reference_fk(batch.q[batch.success]), targets[batch.success], 1e-6)


# ------------------------------------------------------------------ regressions found with these files
# ik(fk(q), q0=q) near a wrist singularity must come back to q (q solves the target exactly):
# a merged double root once took θ6 from rounding noise (UR-type, axis 6 tilted by 1e-10 rad,
# below the exact-match tolerance), and an undamped Newton polish / refinement left the seed's
# branch on rounded π/2 geometry (1.5708).


def _ur5_with_axis6_tilted(angle: float) -> Chain:
    """MR's UR5 with axis 6 turned by ``angle`` [rad] about base x around its own point."""
    screws = np.array(UR5_SPACE, dtype=float)
    w, v = screws[5, :3], screws[5, 3:]
    point = np.cross(w, v)
    c, s = math.cos(angle), math.sin(angle)
    w2 = np.array([w[0], c * w[1] - s * w[2], s * w[1] + c * w[2]])
    screws[5] = np.concatenate((w2, -np.cross(w2, point)))
    return Chain.from_screws(screws, UR5_HOME)


def test_regression_ur_near_singular_minimal_ur5_axis6_tilted_1e10_rad() -> None:
    """One seed that is an exact solution; the answer lies 1.56 rad away."""
    chain = _ur5_with_axis6_tilted(1e-10)
    assert chain.analytic_solver == "ur-type"  # an exact match: nothing is refined
    q = np.array([0.67, 1.442, 0.2741, 2.7336, 1e-8, -3.1244])
    result = chain.ik(chain.fk(q), q0=q)
    # Was: q = [0.67, 0.9522, 1.1027, 3.9556, 0.0, -4.6852] (1.56 rad away), singular=True,
    # position error 3e-9 m. With _ur5_with_axis6_tilted(0.0) the answer is q.
    assert np.abs(result.q - q).max() < 1e-6, (result.q, result.singular, result.position_error)


def test_regression_ur_near_singular_statistics_ur5() -> None:
    """How often the answer leaves an exact seed, ideal vs tilted axis 6."""
    rng = np.random.default_rng(0)
    qs = rng.uniform(-math.pi, math.pi, (100, 6))
    qs[:, 4] = 1e-8
    moved = {}
    for angle in (0.0, 1e-10):
        chain = _ur5_with_axis6_tilted(angle)
        moved[angle] = sum(np.abs(chain.ik(chain.fk(q), q0=q).q - q).max() > 1e-6 for q in qs)
    # Was: {0.0: 1 (by 7e-6 rad), 1e-10: 93 (up to 2.84 rad)}.
    assert moved[1e-10] <= 5, moved


def test_regression_ur_near_singular_ur10e_fixture_as_written() -> None:
    """The same on the UR10e fixture (π/2 written 1.570796327, as in ur_description)."""
    chain = Chain.from_urdf(FIXTURES / "ur10e_like.urdf", tip="tool0")
    q = np.array([-0.861729, -1.409211, -1.162905, 0.941895, 1e-8, 1.724157])
    target = chain.fk(q)
    result = chain.ik(target, q0=q)
    # Was: q = [-0.8617, -1.1395, -1.5618, -0.4587, 0.0, 3.254] (2.78 rad away). ik_all lists one
    # representative here (θ5 = 1e-8 is within rounding of the double root), with q's θ1.
    assert np.abs(result.q - q).max() < 1e-6, result.q
    found = chain.ik_all(target)
    assert np.abs((found.q[:, 0] - q[0] + math.pi) % (2 * math.pi) - math.pi).min() < 1e-6


def _abb(precise: bool) -> Chain:
    text = (FIXTURES / "abb_irb2400_like.urdf").read_text(encoding="utf-8")
    if precise:
        text = re.sub(r"(?<![\d.])1\.5708(?!\d)", repr(math.pi / 2), text)
    return Chain.from_urdf(text)


def test_regression_rounded_abb_straight_wrist_minimal_abb_straight_wrist() -> None:
    """A straight wrist (θ5 = 0): the free joint does not keep its seed value."""
    chain = _abb(precise=False)
    assert chain.analytic_solver == "puma-type"
    q = np.array([0.3, 0.2, -0.1, 0.5, 0.0, -0.4])
    result = chain.ik(chain.fk(q), q0=q)
    # Was: q = [0.3, 0.2, -0.100001, 3.44325, -0.000001, -3.34325], singular=True,
    # refined=True: θ4 moved by 2.94 rad although q0 solves the target exactly (error 0).
    # _abb(precise=True) returns q.
    assert np.abs(result.q - q).max() < 1e-6, (result.q, result.singular, result.refined)


def test_regression_rounded_abb_straight_wrist_statistics_abb() -> None:
    """How often the answer leaves an exact seed at θ5 = 0, precise vs rounded π/2."""
    rng = np.random.default_rng(0)
    moved = {}
    for precise in (True, False):
        chain = _abb(precise)
        count = 0
        for _ in range(100):
            q = rng.uniform(chain.lower, chain.upper)
            q[4] = 0.0
            count += np.abs(chain.ik(chain.fk(q), q0=q).q - q).max() > 1e-6
        moved[precise] = count
    # Was: {True: 0, False: 28 (up to about 3 rad)}.
    assert moved[False] <= 2, moved
