"""Inverse velocity kinematics (MR §6.3) and the mass matrix, against their defining equations.

* J θ̇ = V for every formula (with an independent Jacobian from tests/strategies.py);
* the weighted solution minimises ½ θ̇ᵀMθ̇ among all solutions (random null-space moves only
  increase it), and equals M⁻¹Jᵀ(JM⁻¹Jᵀ)⁻¹V written out directly;
* the potential form minimises ½ θ̇ᵀMθ̇ − ∇hᵀθ̇ among all solutions;
* ½ θ̇ᵀM(θ)θ̇ is the kinetic energy Σ ½ Vᵢᵀ Gᵢ Vᵢ with each link twist Vᵢ from finite differences
  of its centre-of-mass frame.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import null_space

import robokin.robots
from robokin import Chain, Inertial, InputError, JointType, OptionError, ShapeError
from robokin.ik import joint_velocities, mass_matrix
from tests.reference import UR5_HOME, UR5_SPACE, WAM_BODY, WAM_HOME
from tests.strategies import ad, poe_jacobian_space, random_rotation


def wam() -> Chain:
    return Chain.from_screws(WAM_BODY, WAM_HOME, "body")


def jacobians(chain: Chain, q: np.ndarray) -> dict[str, np.ndarray]:
    """Independent space and body Jacobians (MR eq. 5.11 and J_b = Ad_{T⁻¹} J_s)."""
    js = poe_jacobian_space(chain.screws_space, q)
    return {"space": js, "body": ad(np.linalg.inv(chain.fk(q))) @ js}


def random_spd(rng: np.random.Generator, n: int) -> np.ndarray:
    a = rng.normal(size=(n, n))
    return a @ a.T + 0.1 * np.eye(n)


def wam_case(seed: int) -> tuple[np.random.Generator, Chain, np.ndarray, np.ndarray]:
    """A generator seeded with ``seed``, the WAM, and a configuration and a twist drawn from it."""
    rng = np.random.default_rng(seed)
    return rng, wam(), rng.uniform(-np.pi, np.pi, 7), rng.normal(size=6)


def check_solves(j: np.ndarray, qdot: np.ndarray, twist: np.ndarray) -> float:
    """Assert J θ̇ = V; returns the tolerance scale, the largest joint speed (at least 1)."""
    scale = max(1.0, float(np.abs(qdot).max()))  # random configurations may be near-singular
    np.testing.assert_allclose(j @ qdot, twist, atol=1e-8 * scale)
    return scale


@settings(max_examples=30)
@given(st.integers(0, 2**31 - 1), st.sampled_from(["space", "body"]))
def test_pseudoinverse_solves_j_qdot_equals_v(seed: int, frame: str) -> None:
    _, chain, q, twist = wam_case(seed)
    qdot = joint_velocities(chain, q, twist, frame)  # type: ignore[arg-type]
    j = jacobians(chain, q)[frame]
    scale = check_solves(j, qdot, twist)
    # Least norm (eq. 6.7): no component in the null space.
    assert np.abs(null_space(j).T @ qdot).max() <= 1e-8 * scale


@settings(max_examples=30)
@given(st.integers(0, 2**31 - 1))
def test_weighted_pseudoinverse_is_the_least_weighted_norm(seed: int) -> None:
    rng, chain, q, twist = wam_case(seed)
    m = random_spd(rng, 7)
    qdot = joint_velocities(chain, q, twist, weights=m)
    j = jacobians(chain, q)["space"]
    scale = check_solves(j, qdot, twist)
    m_inv = np.linalg.inv(m)
    expected = m_inv @ j.T @ np.linalg.solve(j @ m_inv @ j.T, twist)
    np.testing.assert_allclose(qdot, expected, rtol=1e-6, atol=1e-8 * scale)
    z = null_space(j)
    cost = qdot @ m @ qdot
    for _ in range(20):
        other = qdot + z @ rng.normal(size=z.shape[1]) * rng.uniform(1e-3, 1.0) * scale
        assert other @ m @ other > cost


@settings(max_examples=30)
@given(st.integers(0, 2**31 - 1))
def test_potential_gradient_form(seed: int) -> None:
    rng, chain, q, twist = wam_case(seed)
    m = random_spd(rng, 7)
    grad = rng.normal(size=7)
    qdot = joint_velocities(chain, q, twist, "body", weights=m, secondary_gradient=grad)
    j = jacobians(chain, q)["body"]
    scale = check_solves(j, qdot, twist)
    m_inv = np.linalg.inv(m)
    g = m_inv @ j.T @ np.linalg.inv(j @ m_inv @ j.T)
    expected = g @ twist + (np.eye(7) - g @ j) @ m_inv @ grad
    np.testing.assert_allclose(qdot, expected, rtol=1e-6, atol=1e-8 * scale)
    z = null_space(j)

    def objective(x: np.ndarray) -> float:
        return float(0.5 * x @ m @ x - grad @ x)

    for _ in range(20):
        other = qdot + z @ rng.normal(size=z.shape[1]) * rng.uniform(1e-3, 1.0) * scale
        assert objective(other) > objective(qdot)


def test_unweighted_gradient_moves_within_the_null_space() -> None:
    rng = np.random.default_rng(1)
    chain = wam()
    q = rng.uniform(-2, 2, 7)
    twist = rng.normal(size=6)
    grad = rng.normal(size=7)
    base = joint_velocities(chain, q, twist)
    moved = joint_velocities(chain, q, twist, secondary_gradient=grad)
    j = jacobians(chain, q)["space"]
    np.testing.assert_allclose(j @ (moved - base), 0.0, atol=1e-8)
    assert (moved - base) @ grad > 0.0  # it climbs h


def test_diagonal_weights_equal_the_diagonal_matrix() -> None:
    rng = np.random.default_rng(2)
    chain = wam()
    q = rng.uniform(-2, 2, 7)
    twist = rng.normal(size=6)
    w = rng.uniform(0.5, 3.0, 7)
    np.testing.assert_allclose(
        joint_velocities(chain, q, twist, weights=w), joint_velocities(chain, q, twist, weights=np.diag(w))
    )


def test_fewer_joints_give_the_least_squares_twist() -> None:
    screws = np.array([[0.0, 0, 1, 0, 0, 0], [0, 0, 1, 0, -1, 0]])
    home = np.eye(4)
    home[0, 3] = 2.0
    chain = Chain.from_screws(screws, home)
    q = np.array([0.3, 0.8])
    twist = np.array([0.1, 0.2, 0.5, 0.3, -0.4, 0.2])
    j = jacobians(chain, q)["space"]
    expected = np.linalg.lstsq(j, twist, rcond=None)[0]
    np.testing.assert_allclose(joint_velocities(chain, q, twist), expected, atol=1e-10)
    np.testing.assert_allclose(joint_velocities(chain, q, twist, weights=[1.0, 5.0]), expected, atol=1e-10)


# ----------------------------------------------------------------------------- mass matrix


def chain_with_inertials(rng: np.random.Generator) -> Chain:
    """A 4-joint chain (one prismatic) whose four links carry random mass properties."""
    screws = np.array(
        [[0.0, 0, 1, 0, 0, 0], [0, 1, 0, -0.3, 0, 0], [0, 0, 0, 0, 0, 1], [1, 0, 0, 0, 0.3, -0.1]],
        dtype=float,
    )
    home = np.eye(4)
    home[:3, 3] = (0.4, 0.1, 0.5)
    links = {}
    inertials = []
    for k in range(1, 5):
        pose = np.eye(4)
        pose[:3, :3] = random_rotation(rng)
        pose[:3, 3] = rng.normal(size=3) * 0.3
        links[f"link{k}"] = (k, pose)
        com = np.eye(4)
        com[:3, :3] = random_rotation(rng)
        com[:3, 3] = rng.normal(size=3) * 0.1
        inertials.append(Inertial(f"link{k}", float(rng.uniform(0.5, 3.0)), com, random_spd(rng, 3) * 0.05))
    return Chain(
        screws,
        home,
        joint_names=[f"j{k}" for k in range(1, 5)],
        joint_types=[JointType.REVOLUTE, JointType.REVOLUTE, JointType.PRISMATIC, JointType.REVOLUTE],
        lower=np.full(4, -np.inf),
        upper=np.full(4, np.inf),
        links=links,
        inertials=inertials,
    )


def kinetic_energy(chain: Chain, q: np.ndarray, qdot: np.ndarray, h: float = 1e-6) -> float:
    """Σ ½ Vᵀ G V, each body twist V of a centre-of-mass frame by central differences."""
    total = 0.0
    for inertial in chain.inertials:

        def pose(
            x: np.ndarray, link: str = inertial.link, com: np.ndarray = inertial.T_link_com
        ) -> np.ndarray:
            return chain.fk(x, link=link) @ com

        t = pose(q)
        dt = (pose(q + h * qdot) - pose(q - h * qdot)) / (2 * h)
        xi = np.linalg.inv(t) @ dt  # [V_b]
        v = np.array([xi[2, 1], xi[0, 2], xi[1, 0], xi[0, 3], xi[1, 3], xi[2, 3]])
        total += 0.5 * v @ inertial.spatial_inertia @ v
    return total


@settings(max_examples=30)
@given(st.integers(0, 2**31 - 1))
def test_mass_matrix_gives_the_kinetic_energy(seed: int) -> None:
    rng = np.random.default_rng(seed)
    chain = chain_with_inertials(np.random.default_rng(seed % 7))
    q = rng.uniform(-np.pi, np.pi, 4)
    qdot = rng.normal(size=4)
    m = mass_matrix(chain, q)
    np.testing.assert_allclose(m, m.T, atol=1e-12)
    assert np.linalg.eigvalsh(m).min() > 0.0
    assert 0.5 * qdot @ m @ qdot == pytest.approx(kinetic_energy(chain, q, qdot), rel=1e-6, abs=1e-9)


def test_mass_matrix_is_batched() -> None:
    chain = chain_with_inertials(np.random.default_rng(0))
    q = np.random.default_rng(1).uniform(-2, 2, (3, 2, 4))
    batch = mass_matrix(chain, q)
    assert batch.shape == (3, 2, 4, 4)
    np.testing.assert_allclose(batch[2, 1], mass_matrix(chain, q[2, 1]), atol=1e-12)


@pytest.mark.parametrize("name", ["ur5", "panda", "wam", "puma560"])
def test_bundled_robots_have_a_positive_definite_mass_matrix(name: str) -> None:
    chain = robokin.robots.load(name)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = rng.uniform(np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi))
        m = mass_matrix(chain, q)
        np.testing.assert_allclose(m, m.T, atol=1e-12)
        assert np.linalg.eigvalsh(m).min() > 0.0
        qdot = rng.normal(size=chain.dof)
        assert 0.5 * qdot @ m @ qdot == pytest.approx(kinetic_energy(chain, q, qdot), rel=1e-6)


def test_kinetic_energy_weighted_velocities_out_of_the_box() -> None:
    chain = robokin.robots.load("panda")
    rng = np.random.default_rng(4)
    q = rng.uniform(chain.lower, chain.upper)
    twist = rng.normal(size=6)
    qdot = joint_velocities(chain, q, twist, weights="mass")
    j = jacobians(chain, q)["space"]
    np.testing.assert_allclose(j @ qdot, twist, atol=1e-8)
    m = mass_matrix(chain, q)
    plain = joint_velocities(chain, q, twist)
    assert qdot @ m @ qdot <= plain @ m @ plain  # least kinetic energy among all solutions


def test_errors() -> None:
    chain = wam()
    q, twist = np.zeros(7) + 0.3, np.ones(6)
    with pytest.raises(InputError, match="inertials"):
        mass_matrix(chain, q)
    with pytest.raises(InputError, match="inertials"):
        joint_velocities(chain, q, twist, weights="mass")
    with pytest.raises(OptionError):
        joint_velocities(chain, q, twist, weights="kinetic")
    with pytest.raises(OptionError):
        joint_velocities(chain, q, twist, "world")  # type: ignore[arg-type]
    with pytest.raises(ShapeError):
        joint_velocities(chain, q, np.ones(5))
    with pytest.raises(ShapeError):
        joint_velocities(chain, np.zeros(6), twist)
    with pytest.raises(ShapeError):
        joint_velocities(chain, q, twist, weights=np.eye(6))
    with pytest.raises(InputError, match="positive"):
        joint_velocities(chain, q, twist, weights=-np.ones(7))
    with pytest.raises(InputError, match="symmetric"):
        joint_velocities(chain, q, twist, weights=np.triu(np.ones((7, 7))))
    with pytest.raises(InputError, match="positive definite"):
        joint_velocities(chain, q, twist, weights=-np.eye(7))
    with pytest.raises(ShapeError):
        joint_velocities(chain, q, twist, secondary_gradient=np.ones(3))


def test_ur5_regular_configuration_inverts_the_jacobian() -> None:
    chain = Chain.from_screws(UR5_SPACE, UR5_HOME)
    q = np.array([0.3, -1.0, 1.4, -0.6, 0.9, 0.3])
    twist = np.array([0.1, -0.2, 0.3, 0.05, 0.1, -0.1])
    j = jacobians(chain, q)["space"]
    np.testing.assert_allclose(joint_velocities(chain, q, twist), np.linalg.solve(j, twist), atol=1e-10)
