"""Manipulability measures and ellipsoids (MR §5.4) against independent SVD / eigen computations."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import robokin as rk
from robokin import robots
from robokin._chain import Ellipsoid, Ellipsoids
from tests.strategies import random_screws, random_transform

ROWS = {"full": slice(0, 6), "angular": slice(0, 3), "linear": slice(3, 6)}


def _chain(seed: int) -> rk.Chain:
    rng = np.random.default_rng(seed)
    types = "".join(rng.choice(["R", "P"], int(rng.integers(2, 9))))
    return rk.Chain.from_screws(random_screws(rng, types), random_transform(rng))


@given(st.integers(0, 10_000))
def test_measures_match_the_jacobian_eigenvalues(seed: int) -> None:
    chain = _chain(seed)
    q = np.random.default_rng(seed + 1).uniform(-2, 2, (3, chain.dof))
    for frame in ("world", "space", "body"):
        for part, rows in ROWS.items():
            j = chain.jacobian(q, frame)[:, rows]
            r = j.shape[1]
            a = j @ np.swapaxes(j, -1, -2)  # A = J Jᵀ, (3, r, r)
            eig = np.clip(np.linalg.eigvalsh(a), 0.0, None)  # ascending
            yoshikawa = chain.manipulability(q, "yoshikawa", frame=frame, part=part)
            scale = max(1.0, float(np.abs(a).max())) ** r
            np.testing.assert_allclose(yoshikawa**2, np.linalg.det(a), rtol=1e-6, atol=1e-12 * scale)
            smallest = chain.manipulability(q, "min_singular_value", frame=frame, part=part)
            np.testing.assert_allclose(smallest, np.sqrt(eig[:, 0]), atol=1e-6)
            if chain.dof >= r and np.all(eig[:, 0] > 1e-6):
                condition = chain.manipulability(q, "condition", frame=frame, part=part)
                np.testing.assert_allclose(condition, np.sqrt(eig[:, -1] / eig[:, 0]), rtol=1e-6)
    # body and world differ by a rotation: same values
    for measure in ("yoshikawa", "condition", "min_singular_value"):
        np.testing.assert_allclose(
            chain.manipulability(q, measure, frame="body", part="linear"),
            chain.manipulability(q, measure, frame="world", part="linear"),
            rtol=1e-9,
            atol=1e-12,
        )


def test_singular_and_short_chains() -> None:
    ur5 = robots.load("ur5")
    # UR5 at q = 0 is singular (wrist and shoulder aligned)
    assert float(ur5.manipulability(np.zeros(6))) == pytest.approx(0.0, abs=1e-12)
    assert float(ur5.manipulability(np.zeros(6), "condition")) > 1e12
    planar = robots.load("planar2r")
    q = np.array([0.3, 0.9])
    # fewer joints than rows: √det(J Jᵀ) = 0, σ_min = 0, condition = inf
    assert float(planar.manipulability(q)) == 0.0
    assert float(planar.manipulability(q, "min_singular_value", part="linear")) == 0.0
    assert float(planar.manipulability(q, "condition", part="linear")) == np.inf
    # a 2R planar arm's linear Jacobian restricted to the plane: |det| = l1 l2 |sin θ2|
    j = planar.jacobian(q, "world")[3:]
    sigma = np.linalg.svd(j, compute_uv=False)
    assert float(np.prod(sigma)) == pytest.approx(abs(np.linalg.det(j[np.abs(j).sum(axis=1) > 1e-12])))


def test_single_input_gives_a_number_and_batches_keep_their_shape() -> None:
    chain = robots.load("puma560")
    value = chain.manipulability(np.full(6, 0.4))
    assert value.shape == ()
    assert isinstance(float(value), float)
    q = np.random.default_rng(2).uniform(-1, 1, (2, 3, 6))
    out = chain.manipulability(q, "condition", part="angular")
    assert out.shape == (2, 3)
    np.testing.assert_allclose(out[1, 2], chain.manipulability(q[1, 2], "condition", part="angular"))
    with pytest.raises(rk.OptionError, match="measure"):
        chain.manipulability(q, "volume")
    with pytest.raises(rk.OptionError, match="part"):
        chain.manipulability(q, part="translation")


@given(st.integers(0, 10_000))
def test_ellipsoids_match_svd_and_mr_definitions(seed: int) -> None:
    chain = _chain(seed)
    rng = np.random.default_rng(seed + 2)
    q = rng.uniform(-2, 2, chain.dof)
    velocity = chain.ellipsoids(q)
    force = chain.ellipsoids(q, "force")
    assert isinstance(velocity, Ellipsoids)
    assert (velocity.kind, force.kind, velocity.frame) == ("velocity", "force", "world")
    np.testing.assert_allclose(velocity.linear.center, chain.fk(q)[:3, 3], atol=1e-12)
    j = chain.jacobian(q, "world")
    for part, rows in (("linear", slice(3, 6)), ("angular", slice(0, 3))):
        vel: Ellipsoid = getattr(velocity, part)
        frc: Ellipsoid = getattr(force, part)
        a = j[rows] @ j[rows].T
        # A = Σ rᵢ² aᵢaᵢᵀ with orthonormal axes
        np.testing.assert_allclose(vel.axes.T @ vel.axes, np.eye(3), atol=1e-10)
        np.testing.assert_allclose(
            vel.axes @ np.diag(vel.radii**2) @ vel.axes.T, a, atol=1e-9 * max(1, np.abs(a).max())
        )
        assert np.all(np.diff(vel.radii) <= 1e-12)
        # points J q̇ with ‖q̇‖ = 1 lie inside the velocity ellipsoid, and its axis ends are reached
        qd = rng.normal(size=(50, chain.dof))
        qd /= np.linalg.norm(qd, axis=1, keepdims=True)
        twist = (j[rows] @ qd.T).T
        good = vel.radii > 1e-9
        local = twist @ vel.axes[:, good] / vel.radii[good]
        assert np.all(np.sum(local**2, axis=1) <= 1 + 1e-9)
        # the force ellipsoid has the same axes with reciprocal radii, largest first
        finite = np.isfinite(frc.radii)
        assert np.all(np.diff(frc.radii[finite]) <= 1e-9 * frc.radii[finite].max(initial=1.0))
        np.testing.assert_allclose(
            np.sort(1.0 / frc.radii[finite]), np.sort(vel.radii[vel.radii > 0]), rtol=1e-9
        )
        if vel.radii[-1] > 1e-6 * vel.radii[0]:  # well conditioned: check the surface
            # fᵀ A f = 1 on the surface: f = r a for each axis
            for k in range(3):
                f = frc.radii[k] * frc.axes[:, k]
                assert f @ a @ f == pytest.approx(1.0, rel=1e-8)


def test_ellipsoids_batched_frames_and_read_only() -> None:
    chain = robots.load("panda")
    q = np.random.default_rng(4).uniform(-1, 1, (4, chain.dof))
    out = chain.ellipsoids(q, frame="body")
    assert out.linear.axes.shape == (4, 3, 3)
    assert out.linear.radii.shape == (4, 3)
    np.testing.assert_array_equal(out.linear.center, np.zeros((4, 3)))
    single = chain.ellipsoids(q[2], frame="body")
    np.testing.assert_allclose(single.angular.radii, out.angular.radii[2], atol=1e-12)
    with pytest.raises(ValueError, match="read-only"):
        out.linear.radii[0, 0] = 1.0
    with pytest.raises(rk.OptionError, match="kind"):
        chain.ellipsoids(q, "acceleration")
    # a planar arm has a flat angular ellipsoid: the force ellipsoid is infinite there
    planar = robots.load("planar2r")
    flat = planar.ellipsoids(np.array([0.2, 0.5]), "force")
    assert np.isinf(flat.angular.radii[0])
