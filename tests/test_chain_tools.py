"""Tool and base frames, the world-aligned Jacobian, ik_all on stacks, periodic, mass_matrix.

References: yourdfpy transforms of a URDF with the tool (or base) written in as a fixed joint,
finite differences of the tip position, and the space Jacobian shifted by the tip point.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yourdfpy
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import robokin as rk
from robokin import robots
from tests.strategies import random_screws, random_transform

ROBOTS = robots.names()


def _rpy_xyz(T: np.ndarray) -> str:
    """The URDF ``<origin>`` of a transform (xyz, rpy about fixed x, y, z)."""
    rpy = " ".join(repr(float(x)) for x in Rotation.from_matrix(T[:3, :3]).as_euler("xyz"))
    xyz = " ".join(repr(float(x)) for x in T[:3, 3])
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def _with_fixed(text: str, parent: str, child: str, T: np.ndarray) -> str:
    """The URDF text with a new link ``child`` fixed to ``parent`` at pose ``T``."""
    joint = (
        f'<link name="{child}"/><joint name="{parent}_to_{child}" type="fixed"><parent link="{parent}"/>'
        f'<child link="{child}"/>{_rpy_xyz(T)}</joint>'
    )
    return text.replace("</robot>", f"{joint}</robot>")


def _tool_pose(seed: int) -> np.ndarray:
    return random_transform(np.random.default_rng(seed), 0.3)


@pytest.mark.parametrize("name", ROBOTS)
def test_with_tool_matches_urdf_with_fixed_tool_joint(name: str, tmp_path: Path) -> None:
    chain = robots.load(name)
    T_tip_tool = _tool_pose(len(name))
    text = robots.path(name).read_text(encoding="utf-8")
    urdf_text = _with_fixed(text, chain.tip_link, "tcp", T_tip_tool)
    urdf = _load(urdf_text, tmp_path)
    tooled = chain.with_tool(T_tip_tool, name="tcp")
    from_file = rk.Chain.from_urdf(robots.path(name), tool=T_tip_tool)
    assert tooled.tip_link == "tcp" == from_file.tip_link
    rng = np.random.default_rng(3)
    for q in rng.uniform(-2.0, 2.0, (4, chain.dof)):
        urdf.update_cfg(dict(zip(chain.joint_names, q.tolist(), strict=True)))
        expected = urdf.get_transform(frame_to="tcp", frame_from=chain.base_link)
        np.testing.assert_allclose(tooled.fk(q), expected, atol=1e-10)
        np.testing.assert_allclose(from_file.fk(q), expected, atol=1e-10)
        for link in chain.link_names:
            np.testing.assert_allclose(tooled.fk(q, link), chain.fk(q, link), atol=1e-12)
    # the family, names, limits and attached data are kept
    assert tooled.analytic_solver == chain.analytic_solver
    assert tooled.joint_names == chain.joint_names
    assert tooled.link_names == (*chain.link_names, "tcp")
    np.testing.assert_array_equal(tooled.lower, chain.lower)
    np.testing.assert_array_equal(tooled.upper, chain.upper)
    np.testing.assert_array_equal(tooled.velocity_limits, chain.velocity_limits)
    assert tooled.visuals == chain.visuals
    assert tooled.collisions == chain.collisions
    assert tooled.inertials == chain.inertials
    assert tooled.metadata["robot_name"] == chain.metadata["robot_name"]
    np.testing.assert_allclose(tooled.metadata["T_tip_tool"], T_tip_tool, atol=1e-12)


def _load(text: str, folder: Path) -> yourdfpy.URDF:
    path = folder / "robot.urdf"
    path.write_text(text, encoding="utf-8")
    return yourdfpy.URDF.load(
        str(path), load_meshes=False, build_collision_scene_graph=False, load_collision_meshes=False
    )


@pytest.mark.parametrize("name", ["puma560", "ur5", "panda"])
def test_with_base_matches_urdf_with_fixed_world_joint(name: str, tmp_path: Path) -> None:
    chain = robots.load(name)
    T_world_base = _tool_pose(7)
    text = robots.path(name).read_text(encoding="utf-8")
    joint = (
        f'<link name="world"/><joint name="world_to_base" type="fixed"><parent link="world"/>'
        f'<child link="{chain.base_link}"/>{_rpy_xyz(T_world_base)}</joint>'
    )
    urdf = _load(text.replace("</robot>", joint + "</robot>"), tmp_path)
    placed = chain.with_base(T_world_base)
    assert placed.base_link == "world"
    assert placed.analytic_solver == chain.analytic_solver
    assert placed.link_names[:2] == ("world", chain.base_link)
    rng = np.random.default_rng(5)
    for q in rng.uniform(-2.0, 2.0, (3, chain.dof)):
        urdf.update_cfg(dict(zip(chain.joint_names, q.tolist(), strict=True)))
        for link in chain.link_names:
            expected = urdf.get_transform(frame_to=link, frame_from="world")
            np.testing.assert_allclose(placed.fk(q, link), expected, atol=1e-10)
    # IK in the new base frame: targets are T_world_target
    q = rng.uniform(np.maximum(chain.lower, -1.0), np.minimum(chain.upper, 1.0))
    target = placed.fk(q)
    result = placed.ik(target, q + 0.05)
    assert result.success
    np.testing.assert_allclose(placed.fk(result.q), target, atol=1e-6)


def test_with_tool_and_base_compose_and_validate() -> None:
    chain = robots.load("ur5")
    a, b = _tool_pose(1), _tool_pose(2)
    twice = chain.with_tool(a, name="flange").with_tool(b, name="tcp")
    q = np.linspace(-1, 1, chain.dof)
    np.testing.assert_allclose(twice.fk(q), chain.fk(q) @ a @ b, atol=1e-12)
    np.testing.assert_allclose(twice.metadata["T_tip_tool"], a @ b, atol=1e-12)
    w = chain.with_base(a, name="w1").with_base(b, name="w2")
    np.testing.assert_allclose(w.fk(q), b @ a @ chain.fk(q), atol=1e-12)
    np.testing.assert_allclose(w.metadata["T_world_base"], b @ a, atol=1e-12)
    with pytest.raises(rk.InputError, match="already a frame"):
        chain.with_tool(a, name=chain.base_link)
    with pytest.raises(rk.InputError, match="non-empty string"):
        chain.with_base(a, name="")
    with pytest.raises(rk.NotSE3Error):
        chain.with_tool(2.0 * np.eye(4))
    with pytest.raises(rk.ShapeError, match="T_tip_tool"):
        chain.with_tool(np.stack([a, b]))
    frozen = a.copy()
    chain.with_tool(frozen)
    np.testing.assert_array_equal(frozen, a)  # caller arrays are not modified


@given(st.integers(0, 10_000))
def test_with_tool_keeps_mimics_and_solvers(seed: int) -> None:
    rng = np.random.default_rng(seed)
    screws = random_screws(rng, "RRPR")
    home = random_transform(rng)
    chain = rk.Chain.from_screws(screws, home)
    tool = random_transform(rng, 0.2)
    tooled = chain.with_tool(tool)
    q = rng.uniform(-2, 2, (5, 4))
    np.testing.assert_allclose(tooled.fk(q), chain.fk(q) @ tool, atol=1e-11)
    np.testing.assert_allclose(tooled.screws_space, chain.screws_space, atol=1e-15)
    np.testing.assert_array_equal(tooled.periodic, chain.periodic)


def _fd_tip_velocity(chain: rk.Chain, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Columns of d p_tip / dq and of the angular velocity from central differences."""
    out = np.zeros((6, chain.dof))
    for j in range(chain.dof):
        dq = np.zeros(chain.dof)
        dq[j] = h
        plus, minus = chain.fk(q + dq), chain.fk(q - dq)
        out[3:, j] = (plus[:3, 3] - minus[:3, 3]) / (2 * h)
        dr = (plus[:3, :3] - minus[:3, :3]) / (2 * h) @ chain.fk(q)[:3, :3].T  # [ω] = Ṙ Rᵀ
        out[:3, j] = [dr[2, 1], dr[0, 2], dr[1, 0]]
    return out


@given(st.integers(0, 10_000))
def test_world_jacobian_matches_differences_and_shifted_space_jacobian(seed: int) -> None:
    rng = np.random.default_rng(seed)
    types = "".join(rng.choice(["R", "P"], int(rng.integers(1, 8))))
    chain = rk.Chain.from_screws(random_screws(rng, types, pitch=True), random_transform(rng))
    q = rng.uniform(-2.0, 2.0, chain.dof)
    world = chain.jacobian(q, "world")
    np.testing.assert_allclose(world, _fd_tip_velocity(chain, q), atol=1e-6 * max(1.0, np.abs(world).max()))
    # J_w = [[I, 0], [-[p], I]] J_s with p the tip position
    space = chain.jacobian(q, "space")
    p = chain.fk(q)[:3, 3]
    shifted = space.copy()
    shifted[3:] = space[3:] - np.cross(p, space[:3].T).T
    np.testing.assert_allclose(world, shifted, atol=1e-10 * max(1.0, np.abs(shifted).max()))
    # and = diag(R, R) J_b
    body = chain.jacobian(q, "body")
    r = chain.fk(q)[:3, :3]
    np.testing.assert_allclose(
        world, np.vstack((r @ body[:3], r @ body[3:])), atol=1e-9 * max(1.0, np.abs(world).max())
    )
    # batched and fk_jacobian agree with the single path
    qb = np.stack([q, -q, 0.5 * q]).reshape(3, 1, -1)
    tb, jb = chain.fk_jacobian(qb, "world")
    assert jb.shape == (3, 1, 6, chain.dof)
    for i, qi in enumerate((q, -q, 0.5 * q)):
        np.testing.assert_allclose(
            jb[i, 0], chain.jacobian(qi, frame="world"), atol=1e-10 * max(1.0, np.abs(jb).max())
        )
        np.testing.assert_allclose(tb[i, 0], chain.fk(qi), atol=1e-12 * max(1.0, np.abs(tb).max()))


def test_world_jacobian_of_a_link_and_with_mimics() -> None:
    chain = robots.load("panda")
    q = np.linspace(-0.5, 0.8, chain.dof)
    link = chain.link_names[3]
    world = chain.jacobian(q, "world", link=link)
    p = chain.fk(q, link)[:3, 3]
    space = chain.jacobian(q, "space", link=link)
    np.testing.assert_allclose(world[3:], space[3:] - np.cross(p, space[:3].T).T, atol=1e-12)
    batch = chain.jacobian(np.stack([q, q]), "world", link=link)
    np.testing.assert_allclose(batch[1], world, atol=1e-12)


def test_ik_all_on_a_stack_of_targets() -> None:
    chain = robots.load("puma560")
    rng = np.random.default_rng(11)
    qs = rng.uniform(-1.0, 1.0, (5, chain.dof))
    targets = chain.fk(qs)
    batch = chain.ik_all(targets)
    assert isinstance(batch, rk.ik.IKSolutionsBatch)
    assert batch.q.shape[0] == 5
    for i in range(5):
        single = chain.ik_all(targets[i])
        assert isinstance(single, rk.ik.IKSolutions)
        assert int(batch.valid[i].sum()) == len(single)
        for q in batch.q[i][batch.valid[i]]:
            np.testing.assert_allclose(chain.fk(q), targets[i], atol=1e-8)
    with pytest.raises(rk.ShapeError, match=r"\(N, 4, 4\)"):
        chain.ik_all(targets.reshape(5, 1, 4, 4))
    numeric = rk.Chain.from_screws(chain.screws_space, chain.home)
    with pytest.raises(rk.ik.NotApplicable, match="analytic solver"):
        numeric.ik_all(targets, solver="robust")


def test_link_names_are_in_kinematic_order() -> None:
    for name in ROBOTS:
        chain = robots.load(name)
        names = chain.link_names
        assert (names[0], names[-1]) == (chain.base_link, chain.tip_link)
        depth = [chain.link_parent_joint(link) for link in names]
        assert depth == sorted(depth)


def test_periodic_is_public_and_read_only() -> None:
    chain = rk.Chain.from_screws(random_screws(np.random.default_rng(0), "RPR"), np.eye(4))
    np.testing.assert_array_equal(chain.periodic, [True, False, True])
    np.testing.assert_array_equal(chain._periodic(), chain.periodic)
    with pytest.raises(ValueError, match="read-only"):
        chain.periodic[0] = False


def test_mass_matrix_on_the_chain() -> None:
    chain = robots.load("panda")
    q = np.linspace(-0.3, 0.6, chain.dof)
    from robokin.ik._velocity import mass_matrix

    np.testing.assert_array_equal(chain.mass_matrix(q), mass_matrix(chain, q))
    m = chain.mass_matrix(np.stack([q, -q]))
    assert m.shape == (2, chain.dof, chain.dof)
    assert np.all(np.linalg.eigvalsh(m) > 0)
    with pytest.raises(rk.InputError, match="inertials"):
        rk.Chain.from_screws(chain.screws_space, chain.home).mass_matrix(q)
