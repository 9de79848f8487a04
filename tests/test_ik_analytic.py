"""Closed-form IK: detection, completeness, accuracy, singularities, limits, batches, refinement.

References are independent of the solvers: the chain's own forward kinematics (and DH tables
converted to screws here), configurations drawn first and looked for among the answers, and
the book's worked numbers.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

import robokin as rk
import robokin.robots
from robokin.errors import InputError, UnknownNameError
from robokin.ik import NotApplicable, get_solver
from tests.strategies import ad, random_screws, random_transform

TOL = 1e-9
D = np.radians

# Corke's standard-DH tables (θ offset, d, a, α), from the shared reference facts.
PUMA_DH = [
    (0, 0.6718, 0, D(90)),
    (0, 0, 0.4318, 0),
    (0, 0.15005, 0.0203, D(-90)),
    (0, 0.4318, 0, D(90)),
    (0, 0, 0, D(-90)),
    (0, 0, 0, 0),
]
PUMA_LIMITS = (D([-160, -45, -225, -110, -100, -266]), D([160, 225, 45, 170, 100, 266]))
STANFORD_DH = [
    (0, 0.412, 0, D(-90)),
    (0, 0.154, 0, D(90)),
    (D(-90), 0, 0.0203, 0),
    (0, 0, 0, D(-90)),
    (0, 0, 0, D(90)),
    (0, 0, 0, 0),
]
STANFORD_LIMITS = (
    np.r_[D([-170, -170]), 0.3048, D([-170, -90, -170])],
    np.r_[D([170, 170]), 1.27, D([170, 90, 170])],
)


def dh_transform(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Standard DH: Rz(θ) Tz(d) Tx(a) Rx(α)."""
    ct, st_, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [[ct, -st_ * ca, st_ * sa, a * ct], [st_, ct * ca, -ct * sa, a * st_], [0, sa, ca, d], [0, 0, 0, 1.0]]
    )


def dh_chain(rows, types, limits=(None, None)) -> rk.Chain:
    """Space screws of a standard-DH chain: joint i turns (or slides) about z of frame i − 1."""
    t = np.eye(4)
    screws = []
    for (theta, d, a, alpha), kind in zip(rows, types, strict=True):
        z, o = t[:3, 2], t[:3, 3]
        screws.append(np.r_[z, -np.cross(z, o)] if kind == "R" else np.r_[0, 0, 0, z])
        t = t @ dh_transform(theta, d, a, alpha)
    return rk.Chain.from_screws(np.array(screws), t, lower=limits[0], upper=limits[1])


def rebuilt(chain: rk.Chain, screws: np.ndarray, home: np.ndarray, lower=None, upper=None) -> rk.Chain:
    return rk.Chain.from_screws(
        screws,
        home,
        lower=chain.lower if lower is None else lower,
        upper=chain.upper if upper is None else upper,
    )


def mounted(chain: rk.Chain, T_world_base: np.ndarray) -> rk.Chain:
    """The same arm with its base placed at T_world_base (screws Ad_T S, home T M)."""
    return rebuilt(chain, (ad(T_world_base) @ np.array(chain.screws_space).T).T, T_world_base @ chain.home)


def flipped(chain: rk.Chain, joints: list[int]) -> rk.Chain:
    """The same arm with the sign convention of ``joints`` reversed (S → −S, q → −q)."""
    s = np.array(chain.screws_space)
    lo, hi = np.array(chain.lower), np.array(chain.upper)
    s[joints] *= -1
    lo[joints], hi[joints] = -np.array(chain.upper)[joints], -np.array(chain.lower)[joints]
    return rebuilt(chain, s, chain.home, lo, hi)


def tilted(chain: rk.Chain, joint: int, angle: float, rng: np.random.Generator) -> rk.Chain:
    """Axis ``joint`` turned by ``angle`` about a normal through a point 0.3 m along the axis."""
    s = np.array(chain.screws_space)
    w, v = s[joint, :3], s[joint, 3:]
    pivot = np.cross(w, v) + 0.3 * w
    n = rng.normal(size=3)
    n -= (n @ w) * w
    w2 = Rotation.from_rotvec(n / np.linalg.norm(n) * angle).as_matrix() @ w
    s[joint] = np.r_[w2, -np.cross(w2, pivot)]
    return rebuilt(chain, s, chain.home)


def revolute_mask(chain: rk.Chain) -> np.ndarray:
    return np.array([t is rk.JointType.REVOLUTE for t in chain.joint_types])


def joint_distance(chain: rk.Chain, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Largest joint difference, revolute joints modulo 2π."""
    d = np.asarray(a) - np.asarray(b)
    rev = revolute_mask(chain)
    d[..., rev] = (d[..., rev] + np.pi) % (2 * np.pi) - np.pi
    return np.abs(d).max(axis=-1)


def pose_gap(chain: rk.Chain, q: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position [m] and rotation-angle [rad] gaps between fk(q) and T, from the chain's own fk."""
    tip = chain.fk(q)
    dp = np.linalg.norm(tip[..., :3, 3] - T[..., :3, 3], axis=-1)
    r = np.swapaxes(tip[..., :3, :3], -1, -2) @ T[..., :3, :3]
    angle = Rotation.from_matrix(r.reshape(-1, 3, 3)).magnitude().reshape(dp.shape)
    return dp, angle


def random_q(chain: rk.Chain, rng: np.random.Generator, n: int) -> np.ndarray:
    lo = np.maximum(chain.lower, -np.pi)
    hi = np.minimum(chain.upper, np.pi)
    return rng.uniform(lo + 1e-6, hi - 1e-6, (n, chain.dof))


ROBOTS = {"puma560": "puma-type", "stanford": "stanford-type", "ur5": "ur-type", "planar3r": "planar-3r"}


def variant(name: str, kind: str, seed: int = 0) -> rk.Chain:
    chain = robokin.robots.load(name)
    rng = np.random.default_rng(seed)
    if kind == "mounted":
        return mounted(chain, random_transform(rng))
    if kind == "flipped":
        return flipped(
            chain, sorted(rng.choice(chain.dof, size=max(1, chain.dof // 2), replace=False).tolist())
        )
    if kind == "both":
        return flipped(mounted(chain, random_transform(rng)), [0, chain.dof - 1])
    return chain


# ---------------------------------------------------------------------------------- detection


@pytest.mark.parametrize(
    ("name", "expected"), [*ROBOTS.items(), ("planar2r", "planar-2r"), ("wam", None), ("panda", None)]
)
def test_bundled_robots_are_recognised_from_geometry(name, expected):
    chain = robokin.robots.load(name)
    assert chain.analytic_solver == expected
    report = {m.name: m for m in chain.solver_report()}
    assert set(report) >= {"planar-2r", "planar-3r", "ur-type", "stanford-type", "puma-type"}
    for m in report.values():
        assert m.reason, m
        if m.matched and m.name != expected:  # a complete family auto keeps for ik_all only
            assert get_solver(m.name).auto_all, m
            assert expected is not None
            assert f"takes {expected!r} first" in m.reason, m
            continue
        assert m.matched == (m.name == expected)
    if expected is not None:
        assert report[expected].reason.startswith("exact geometry")


@pytest.mark.parametrize("kind", ["mounted", "flipped", "both"])
@pytest.mark.parametrize("name", list(ROBOTS))
def test_detection_survives_base_placement_and_sign_conventions(name, kind):
    assert variant(name, kind, seed=3).analytic_solver == ROBOTS[name]


def test_dh_models_match_like_the_urdf_models():
    assert dh_chain(PUMA_DH, "RRRRRR", PUMA_LIMITS).analytic_solver == "puma-type"
    assert dh_chain(STANFORD_DH, "RRPRRR", STANFORD_LIMITS).analytic_solver == "stanford-type"


@pytest.mark.parametrize("kind", ["plain", "mounted", "flipped"])
def test_spherical_wrist_arm_with_a_skew_elbow(kind):
    """Axes 1, 2 meet, axis 3 is not parallel to axis 2: the PUMA-type solver's second mode."""
    rows = [list(r) for r in PUMA_DH]
    rows[1][3] = D(45)  # tilt the elbow axis
    chain = dh_chain(rows, "RRRRRR")
    rng = np.random.default_rng(17)
    if kind == "mounted":
        chain = mounted(chain, random_transform(rng))
    elif kind == "flipped":
        chain = flipped(chain, [1, 2, 4])
    solver = get_solver("puma-type").for_chain(chain)
    assert solver._mode == "shoulder"
    assert "shoulder" in solver.match_note
    check_complete(chain, rng.uniform(-np.pi, np.pi, (300, 6)))


def test_chains_that_must_not_match_are_refused_with_reasons():
    rng = np.random.default_rng(7)
    chain = rk.Chain.from_screws(random_screws(rng, "RRRRRR"), random_transform(rng))
    assert chain.analytic_solver is None
    reasons = {m.name: m.reason for m in chain.solver_report()}
    assert "parallel" in reasons["ur-type"]
    assert "wrist centre" in reasons["puma-type"]
    assert "RRPRRR" in reasons["stanford-type"]
    ur5 = robokin.robots.load("ur5")
    with pytest.raises(NotApplicable, match="do not meet in a point") as info:
        ur5.ik(ur5.fk(np.zeros(6)), solver="puma-type")
    assert info.value.solver == "puma-type"


def test_mimic_chains_are_refused():
    urdf = """<robot name="mimic2r">
      <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
        <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="1 0 0"/>
        <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="1 0 0"/>
        <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
        <mimic joint="j2" multiplier="1"/></joint>
    </robot>"""
    chain = rk.Chain.from_urdf(urdf)
    assert chain.dof == 2
    assert chain.screws_space.shape[0] == 3
    assert chain.analytic_solver is None
    tried = [m for m in chain.solver_report() if get_solver(m.name).auto]
    assert tried
    assert all("mimic" in m.reason for m in tried)
    # Solvers that auto does not try say so, and how to opt in; those it takes for ik_all only
    # (auto_all) are tried by the report and refuse a 2-DOF chain with a reason.
    for m in chain.solver_report():
        if not get_solver(m.name).auto:
            assert not m.matched
            assert ("opt in" in m.reason) != get_solver(m.name).auto_all, m
            if get_solver(m.name).auto_all:
                assert "mimic" in m.reason, m


def test_a_2r_arm_with_tilted_axes_is_refused_beyond_tolerance():
    chain = robokin.robots.load("planar2r")
    tilted_chain = tilted(chain, 1, 0.05, np.random.default_rng(0))
    with pytest.raises(NotApplicable, match="not parallel"):
        get_solver("planar-2r").for_chain(tilted_chain)
    get_solver("planar-2r").for_chain(tilted_chain, angle_tolerance=0.1)


# ---------------------------------------------------------------------------------- completeness


def check_complete(chain: rk.Chain, q: np.ndarray, *, position_only: bool = False) -> None:
    """Every drawn q is among fk(q)'s solutions, and every solution reproduces the pose."""
    T = chain.fk(q)
    solver = get_solver(chain.analytic_solver).for_chain(chain)
    batch = solver.solve_all_batch(T)
    missing = []
    for i in range(len(q)):
        found = batch[i]
        assert np.isfinite(found.q).all()
        dp, dw = pose_gap(chain, found.q, np.broadcast_to(T[i], (len(found), 4, 4)))
        assert (dp <= TOL).all(), dp
        if not position_only:
            assert (dw <= TOL).all(), dw
        if not len(found) or joint_distance(chain, found.q, q[i]).min() > TOL:
            missing.append(i)
    assert not missing, f"{len(missing)} of {len(q)} configurations not found, e.g. q = {q[missing[0]]}"


@pytest.mark.parametrize("kind", ["plain", "mounted", "flipped", "both"])
@pytest.mark.parametrize("name", list(ROBOTS))
def test_solutions_include_the_drawn_configuration_and_reproduce_the_pose(name, kind):
    chain = variant(name, kind, seed=11)
    check_complete(chain, random_q(chain, np.random.default_rng(5), 400))


def test_planar_2r_solutions_reach_the_target_position():
    chain = variant("planar2r", "mounted", seed=2)
    check_complete(chain, random_q(chain, np.random.default_rng(1), 300), position_only=True)


def test_single_and_batched_answers_agree():
    chain = robokin.robots.load("puma560")
    rng = np.random.default_rng(4)
    T = chain.fk(random_q(chain, rng, 12))
    T[3, :3, 3] += 5.0  # out of reach
    solver = get_solver("puma-type").for_chain(chain)
    batch = solver.solve_all_batch(T)
    assert batch.counts[3] == 0
    for i in range(len(T)):
        single = chain.ik_all(T[i])
        assert single.labels == batch[i].labels
        np.testing.assert_allclose(single.q, batch[i].q, atol=1e-12)
    q0 = random_q(chain, rng, 12)
    many = chain.ik_batch(T, q0)
    for i in range(len(T)):
        one = chain.ik(T[i], q0[i])
        assert one.success == many.success[i]
        np.testing.assert_allclose(one.q, many.q[i], atol=1e-12)
    assert not many.success[3]


@settings(max_examples=40)
@given(st.integers(0, 2**32 - 1))
def test_random_mountings_and_flips_of_the_stanford_arm(seed):
    rng = np.random.default_rng(seed)
    chain = robokin.robots.load("stanford")
    joints = [int(j) for j in np.flatnonzero(rng.random(6) < 0.5)]
    chain = flipped(mounted(chain, random_transform(rng, scale=2.0)), joints)
    assert chain.analytic_solver == "stanford-type"
    check_complete(chain, random_q(chain, rng, 5))


# ---------------------------------------------------------------------------------- counts & book numbers


def test_generic_poses_have_eight_solutions():
    for name, q in [("puma560", [0.3, 0.5, -0.4, 0.8, 0.6, -0.2]), ("ur5", [0.3, -1.2, 1.4, -0.7, 1.1, 0.4])]:
        chain = robokin.robots.load(name)
        found = chain.ik_all(chain.fk(np.array(q)))
        assert len(found) == 8
        assert len(set(found.labels)) == 8
        assert not found.singular.any()
        pairwise = joint_distance(chain, found.q[:, None], found.q[None])
        assert (pairwise + np.eye(8) > 1e-3).all()


def test_planar_2r_counts_follow_the_workspace_annulus():
    chain = robokin.robots.load("planar2r")  # L1 = L2 = 1 (MR Example 6.1)

    def target(x: float, y: float) -> np.ndarray:
        t = np.eye(4)
        t[:2, 3] = x, y
        return t

    inside = chain.ik_all(target(1.2, 0.5), task="position")
    assert len(inside) == 2
    assert not inside.singular.any()
    boundary = chain.ik_all(target(2.0 * np.cos(0.4), 2.0 * np.sin(0.4)), task="position")
    assert len(boundary) == 1
    assert boundary.singular.all()
    np.testing.assert_allclose(boundary.q[0], [0.4, 0.0], atol=1e-6)
    assert len(chain.ik_all(target(2.1, 0.3), task="position")) == 0
    centre = chain.ik_all(target(0.0, 0.0), task="position")  # folded: every θ1 works
    assert len(centre) == 1
    assert centre.singular.all()
    assert abs(abs(centre.q[0, 1]) - np.pi) < 1e-9


def test_planar_2r_example_6_1_labels():
    chain = robokin.robots.load("planar2r")
    found = chain.ik_all(chain.fk(D([30.0, 90.0])), task="position")  # both elbows
    by_label = dict(zip(found.labels, found.q, strict=True))
    np.testing.assert_allclose(
        by_label[("righty",)], D([30.0, 90.0]), atol=1e-12
    )  # MR: righty θ2 = π − β > 0
    np.testing.assert_allclose(by_label[("lefty",)], D([120.0, -90.0]), atol=1e-12)


def test_planar_targets_off_the_plane_of_motion_have_no_solution():
    for name, options in [("planar2r", {"task": "position"}), ("planar3r", {})]:
        chain = robokin.robots.load(name)
        T = chain.fk(np.full(chain.dof, 0.4))
        assert len(chain.ik_all(T, **options)) == 2
        T[2, 3] += 1e-3
        assert len(chain.ik_all(T, **options)) == 0
    chain = robokin.robots.load("planar3r")
    T = chain.fk(np.full(3, 0.4))
    T[:3, :3] = T[:3, :3] @ Rotation.from_rotvec([0.01, 0.0, 0.0]).as_matrix()  # tilted tool
    assert len(chain.ik_all(T)) == 0


def test_planar_2r_solves_the_position_task_whatever_the_orientation():
    chain = robokin.robots.load("planar2r")
    T = chain.fk(np.array([0.4, 1.1]))
    T[:3, :3] = Rotation.from_rotvec([0.3, -0.2, 1.0]).as_matrix()
    result = chain.ik(T, solver="planar-2r", task="position")
    assert result.success
    assert result.position_error < 1e-12
    assert result.orientation_error > 0.1
    assert len(chain.ik_all(T, solver="planar-2r", task="position")) == 2


def test_planar_2r_full_pose_target_that_no_branch_meets_is_not_a_success():
    # Issue 12: a 4×4 target means the full pose; planar-2r used to report success with the
    # orientation off by up to 1.7 rad.
    chain = robokin.robots.load("planar2r")
    T = chain.fk(np.array([0.4, 1.1]))
    T[:3, :3] = Rotation.from_rotvec([0.3, -0.2, 1.0]).as_matrix()
    result = chain.ik(T, solver="planar-2r")
    assert not result.success
    assert result.orientation_error > 0.1  # the best attempt, with its honest errors
    dp, dw = pose_gap(chain, result.q[None], T[None])
    np.testing.assert_allclose([result.position_error, result.orientation_error], [dp[0], dw[0]], atol=1e-9)
    assert result.position_error < 1e-12  # the position branch nearest the seed
    assert len(chain.ik_all(T, solver="planar-2r")) == 0
    batch = chain.ik_batch(np.stack([T, chain.fk(np.array([0.4, 1.1]))]), solver="planar-2r")
    assert batch.success.tolist() == [False, True]


def test_planar_2r_full_pose_picks_the_branch_that_meets_the_orientation():
    chain = robokin.robots.load("planar2r")
    for q in (np.array([0.4, 1.1]), np.array([-2.0, -0.7]), np.array([1.5, 2.9])):
        T = chain.fk(q)
        found = chain.ik_all(T)
        assert len(found) == 1  # the other elbow reaches the point with another orientation
        assert joint_distance(chain, found.q, q).min() < TOL
        both = chain.ik_all(T, task="position").q
        other = both[np.argmax(joint_distance(chain, both, q))]  # the elbow with the wrong orientation
        result = chain.ik(T, q0=other)
        assert result.success  # even seeded at the wrong elbow
        assert joint_distance(chain, result.q[None], q).min() < TOL


def test_task_position_is_not_applicable_to_the_six_dof_families():
    for name in ("ur5", "puma560", "stanford", "planar3r"):
        chain = robokin.robots.load(name)
        with pytest.raises(NotApplicable, match="task='position'"):
            get_solver(chain.analytic_solver).for_chain(chain, task="position")
    with pytest.raises(InputError, match="task"):
        get_solver("planar-2r").for_chain(robokin.robots.load("planar2r"), task="orientation")


def test_planar_3r_exercise_6_1():
    chain = robokin.robots.load("planar3r")  # L = 3, 2, 1
    T = np.eye(4)
    T[:2, 3] = 4.0, 2.0
    found = chain.ik_all(T)
    assert len(found) == 2
    # Independent: the wrist point (x − L3, y) = (3, 2); law of cosines for the elbow.
    c2 = (3.0**2 + 2.0**2 - 3.0**2 - 2.0**2) / (2 * 3.0 * 2.0)
    for sign in (1, -1):
        t2 = sign * np.arccos(c2)
        t1 = np.arctan2(2.0, 3.0) - np.arctan2(2.0 * np.sin(t2), 3.0 + 2.0 * np.cos(t2))
        expected = np.array([t1, t2, -t1 - t2])
        assert joint_distance(chain, found.q, expected).min() < 1e-12


# ---------------------------------------------------------------------------------- singularities


def assert_all_reproduce(chain: rk.Chain, found, T: np.ndarray) -> None:
    assert len(found)
    assert np.isfinite(found.q).all()
    dp, dw = pose_gap(chain, found.q, np.broadcast_to(T, (len(found), 4, 4)))
    assert (dp <= TOL).all()
    assert (dw <= TOL).all()


def test_wrist_singularity_gives_flagged_representatives():
    chain = robokin.robots.load("puma560")
    q = np.array([0.3, 0.5, -0.4, 0.8, 0.0, -0.2])  # θ5 = 0 aligns axes 4 and 6
    T = chain.fk(q)
    found = chain.ik_all(T)
    assert_all_reproduce(chain, found, T)
    assert found.singular.any()
    result = chain.ik(T, q0=q + np.array([0.01, -0.01, 0.01, 0.0, 0.01, 0.02]))
    assert result.success
    assert result.singular
    np.testing.assert_allclose(result.q[3], q[3], atol=1e-12)  # the free joint keeps q0's value
    np.testing.assert_allclose(joint_distance(chain, result.q, q), 0.0, atol=1e-9)


def test_ur_wrist_and_elbow_singularities():
    chain = robokin.robots.load("ur5")
    T = chain.fk(np.array([0.3, -1.2, 1.4, -0.7, 0.0, 0.4]))  # tool axis parallel to axes 2-4
    found = chain.ik_all(T)
    assert_all_reproduce(chain, found, T)
    # One shoulder branch aligns the tool with axes 2-4 (θ6 free, one wrist root): 2 + 4 solutions.
    assert len(found) == 6
    assert found.singular.sum() == 2
    q = np.array([0.3, -1.2, 0.0, -0.7, 1.1, 0.4])  # elbow stretched: a double root
    T = chain.fk(q)
    found = chain.ik_all(T)
    assert_all_reproduce(chain, found, T)
    same = joint_distance(chain, found.q, q) < 1e-9
    assert same.sum() == 1
    assert found.singular[same].all()


def test_shoulder_singularity_of_an_arm_without_offsets():
    rows = [list(r) for r in PUMA_DH]
    rows[2][1] = rows[2][2] = 0.0  # no shoulder or elbow offset: the wrist centre can reach axis 1
    chain = dh_chain(rows, "RRRRRR")

    def q_of(t3: float) -> np.ndarray:
        return np.array([0.0, 1.0, t3, 0.2, 0.5, 0.1])

    # tool0 is the wrist centre in this DH model; with θ1 = 0 its x coordinate is its reach.
    t3 = brentq(lambda t: chain.fk(q_of(t))[0, 3], -3.0, 0.0)
    T = chain.fk(q_of(t3))
    assert np.linalg.norm(T[:2, 3]) < 1e-12
    found = chain.ik_all(T)
    assert_all_reproduce(chain, found, T)
    assert found.singular.all()
    result = chain.ik(T, q0=np.array([0.7, 0.0, 0.0, 0.0, 0.0, 0.0]))
    assert result.success
    assert result.singular
    np.testing.assert_allclose(result.q[0], 0.7, atol=1e-12)  # the free joint keeps q0's value


def test_targets_out_of_reach_have_no_solution():
    for name in ["puma560", "ur5", "planar3r"]:
        chain = robokin.robots.load(name)
        T = chain.fk(np.zeros(chain.dof))
        T[:3, 3] += 10.0
        assert len(chain.ik_all(T)) == 0
        result = chain.ik(T)
        assert not result.success
        assert "out of reach" in result.message
        assert np.isfinite(result.position_error)
    # A prismatic joint reaches any distance geometrically; its range decides.
    chain = robokin.robots.load("stanford")
    T = chain.fk(np.zeros(6))
    T[:3, 3] += 10.0
    found = chain.ik_all(T)
    assert len(found)
    assert not found.within_limits.any()
    assert not chain.ik(T).success


# ---------------------------------------------------------------------------------- joint conventions


def test_revolute_values_are_wrapped_into_the_limits():
    chain = robokin.robots.load("puma560")  # joint 2: −45°…225°, joint 3: −225°…45°
    rng = np.random.default_rng(8)
    for q in random_q(chain, rng, 30):
        found = chain.ik_all(chain.fk(q))
        fits = (found.q >= chain.lower - 1e-9) & (found.q <= chain.upper + 1e-9)
        assert (fits.all(axis=1) == found.within_limits).all()
        plain = (found.q > -np.pi) & (found.q <= np.pi)
        # A joint value is either within its limits, or (no equivalent is) in (−π, π].
        assert (fits | plain).all()
        # Where the (−π, π] value is within the limits, it is the one reported.
        wrapped = np.pi - np.mod(np.pi - found.q, 2 * np.pi)
        usable = (wrapped >= chain.lower) & (wrapped <= chain.upper)
        np.testing.assert_allclose(np.where(usable, found.q - wrapped, 0.0), 0.0, atol=1e-12)
    free = rk.Chain.from_screws(chain.screws_space, chain.home)  # no limits
    found = free.ik_all(free.fk(np.array([3.0, -3.0, 2.5, -2.5, 1.0, 3.1])))
    assert ((found.q > -np.pi) & (found.q <= np.pi)).all()
    assert found.within_limits.all()


def test_every_in_range_equivalent_on_request():
    chain = robokin.robots.load("ur5")  # ±2π on every joint
    q = np.array([0.3, -1.2, 1.4, -0.7, 1.1, 0.4])
    T = chain.fk(q)
    base = chain.ik_all(T)
    every = chain.ik_all(T, solver="ur-type", all_equivalents=True)
    assert len(every) == 64 * len(base)
    assert (every.q >= chain.lower).all()
    assert (every.q <= chain.upper).all()
    assert len({tuple(np.round(x, 9)) for x in every.q}) == len(every)
    assert np.abs(every.q - q).max(axis=1).min() < 1e-9  # q itself, not only its wrapped value
    assert_all_reproduce(chain, every, T)


def test_ik_tracks_a_seed_outside_minus_pi_pi():
    chain = robokin.robots.load("ur5")
    q = np.array([0.3, -1.2, 1.4, -0.7, 1.1, 0.4]) + np.array([-2 * np.pi, 0, 0, 2 * np.pi, 0, -2 * np.pi])
    assert (q >= chain.lower).all()
    assert (q <= chain.upper).all()
    result = chain.ik(chain.fk(q), q0=q + 0.01)
    assert result.success
    np.testing.assert_allclose(result.q, q, atol=1e-9)


def test_stanford_respects_the_prismatic_range():
    chain = robokin.robots.load("stanford")
    rng = np.random.default_rng(9)
    for q in random_q(chain, rng, 25):
        T = chain.fk(q)
        found = chain.ik_all(T)
        d3 = found.q[:, 2]
        in_range = (d3 >= chain.lower[2] - 1e-9) & (d3 <= chain.upper[2] + 1e-9)
        assert (found.within_limits <= in_range).all()
        assert (~in_range).any()  # the other root of the quadratic reaches through the base
        result = chain.ik(T)
        assert result.success
        assert chain.lower[2] <= result.q[2] <= chain.upper[2]


# ---------------------------------------------------------------------------------- approximate geometry


@pytest.mark.parametrize(("name", "joint"), [("puma560", 2), ("ur5", 3), ("stanford", 1), ("planar3r", 1)])
def test_nearly_matching_geometry_is_detected_and_refined(name, joint):
    rng = np.random.default_rng(12)
    chain = tilted(robokin.robots.load(name), joint, 1e-5, rng)
    solver = get_solver(ROBOTS[name]).for_chain(chain)
    assert solver.approximate
    assert "approximate" in solver.match_note
    assert "refined" in solver.match_note
    report = {m.name: m for m in chain.solver_report()}
    assert report[ROBOTS[name]].matched
    assert "approximate" in report[ROBOTS[name]].reason
    for q in random_q(chain, rng, 8 if chain.dof == 6 else 30):
        T = chain.fk(q)
        found = chain.ik_all(T)
        assert found.refined.all()
        assert_all_reproduce(chain, found, T)
        assert joint_distance(chain, found.q, q).min() < TOL
    result = chain.ik(T, q0=q, solver=ROBOTS[name])
    assert result.refined
    assert result.success
    assert "refined" in result.message
    # For one solution auto takes the numerical default on approximate geometry (faster there).
    automatic = chain.ik(T, q0=q)
    assert automatic.success
    assert automatic.solver == "robust"
    assert "robust" in report[ROBOTS[name]].reason


def test_nearly_planar_2r_is_refined_in_position():
    chain = tilted(robokin.robots.load("planar2r"), 1, 1e-5, np.random.default_rng(3))
    q = np.array([0.7, -1.3])
    found = chain.ik_all(chain.fk(q))
    assert found.refined.all()
    assert joint_distance(chain, found.q, q).min() < TOL


# ---------------------------------------------------------------------------------- agreement & API


def test_numerical_and_analytic_answers_agree():
    chain = robokin.robots.load("puma560")
    rng = np.random.default_rng(21)
    for q in random_q(chain, rng, 6):
        T = chain.fk(q)
        numeric = chain.ik(T, q0=q + rng.normal(scale=0.05, size=6), solver="robust")
        assert numeric.success  # within the numerical solver's own tolerance (~1e-6 in the pose)
        analytic = chain.ik_all(T)
        assert joint_distance(chain, analytic.q, numeric.q).min() < 1e-3
        nearest = chain.ik(T, q0=numeric.q)
        assert nearest.solver == "puma-type"
        assert joint_distance(chain, nearest.q, numeric.q) < 1e-3
        assert nearest.position_error < 1e-12
        assert nearest.orientation_error < 1e-12


def test_solve_picks_the_solution_nearest_the_seed():
    chain = robokin.robots.load("puma560")
    T = chain.fk(np.array([0.3, 0.5, -0.4, 0.8, 0.6, -0.2]))
    found = chain.ik_all(T)
    assert found.within_limits.sum() >= 2
    for row, label in zip(
        found.q[found.within_limits], np.array(found.labels)[found.within_limits], strict=True
    ):
        result = chain.ik(T, q0=row + 0.02)
        assert result.label == tuple(label)
        assert result.success
        np.testing.assert_allclose(result.q, row, atol=1e-12)


def test_options_are_validated():
    chain = robokin.robots.load("ur5")
    T = chain.fk(np.zeros(6))
    with pytest.raises(UnknownNameError, match="angle_tolerance"):
        chain.ik(T, solver="ur-type", angle_tolerence=1e-3)
    with pytest.raises(InputError, match="positive"):
        chain.ik(T, solver="ur-type", angle_tolerance=-1.0)
    with pytest.raises(InputError, match="True or False"):
        chain.ik(T, solver="ur-type", all_equivalents="yes")
    assert chain.ik(T, solver="ur-type", position_tolerance=1e-9).success
