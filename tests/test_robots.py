"""Tests of the bundled robots: the loader, and each model's kinematics against independent references.

References: yourdfpy's own link transforms (after ``update_cfg``), central finite differences of
``fk``, and Modern Robotics' published screw axes for the UR5 (Example 4.5, space form) and the
WAM (Example 4.7, body form) fed to ``Chain.from_screws``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yourdfpy

import robokin.robots
from robokin import Chain, RobokinError, UnknownNameError
from robokin.robots import _locate
from tests import reference

ROBOTS = ("panda", "planar2r", "planar3r", "puma560", "stanford", "ur5", "wam")
N_SAMPLES = 20
TOL = 1e-10


def samples(chain: Chain, seed: int, count: int = N_SAMPLES) -> np.ndarray:
    assert np.isfinite(chain.lower).all()
    assert np.isfinite(chain.upper).all()
    return np.random.default_rng(seed).uniform(chain.lower, chain.upper, size=(count, chain.dof))


# ----------------------------------------------------------------------------- the loader


def test_names_lists_exactly_the_bundled_robots():
    assert robokin.robots.names() == ROBOTS


def test_paths_point_at_the_urdf_files():
    for name in ROBOTS:
        path = robokin.robots.path(name)
        assert path.is_file()
        assert path.name == f"{name}.urdf"
        assert path.is_absolute()


def test_unknown_robot_lists_the_valid_names():
    with pytest.raises(UnknownNameError, match="unknown robot 'nope'") as info:
        robokin.robots.load("nope")
    assert info.value.available == ROBOTS
    for name in ROBOTS:
        assert repr(name) in str(info.value)
    with pytest.raises(UnknownNameError, match="Did you mean 'ur5'"):
        robokin.robots.path("ur6")


def test_load_passes_base_and_tip_and_caches():
    chain = robokin.robots.load("puma560", tip="link3")
    assert chain.tip_link == "link3"
    assert chain.dof == 3
    assert robokin.robots.load("ur5") is robokin.robots.load("ur5")
    with pytest.raises(UnknownNameError, match="link"):
        robokin.robots.load("ur5", tip="tool1")


def test_load_collision_from_visual_is_cached_separately():
    plain = robokin.robots.load("ur5")
    solid = robokin.robots.load("ur5", collision_from_visual=True)
    assert plain.collisions == ()  # the bundled files have no <collision>
    assert solid is robokin.robots.load("ur5", collision_from_visual=True)
    assert solid is not plain
    assert [(c.link, c.kind) for c in solid.collisions] == [(v.link, v.kind) for v in solid.visuals]
    with pytest.raises(robokin.InputError, match="collision_from_visual must be True or False"):
        robokin.robots.load("ur5", collision_from_visual=1)


def test_locate_takes_the_first_folder_with_urdfs(tmp_path):
    empty, full = tmp_path / "empty", tmp_path / "full"
    empty.mkdir()
    full.mkdir()
    (full / "arm.urdf").write_text("<robot/>")
    assert _locate([tmp_path / "missing", empty, full]) == full
    with pytest.raises(RobokinError, match=r"bundled robot files were not found.*missing.*empty"):
        _locate([tmp_path / "missing", empty])


# ----------------------------------------------------------------------------- each robot


@pytest.mark.parametrize("name", ROBOTS)
def test_structure(name):
    chain = robokin.robots.load(name)
    assert chain.base_link == "base_link"
    assert chain.tip_link == "tool0"
    assert chain.joint_names == tuple(f"joint{i}" for i in range(1, chain.dof + 1))
    assert {f"link{i}" for i in range(1, chain.dof + 1)} <= set(chain.link_names)
    assert chain.warnings == ()
    assert chain.metadata["robot_name"] == name
    assert len(chain.inertials) == chain.dof
    assert chain.visuals
    assert (chain.lower < chain.upper).all()
    assert np.isfinite(chain.velocity_limits).all()


@pytest.mark.parametrize("name", ROBOTS)
def test_fk_matches_yourdfpy_for_every_link(name):
    chain = robokin.robots.load(name)
    model = yourdfpy.URDF.load(str(robokin.robots.path(name)), build_scene_graph=True, load_meshes=False)
    for q in samples(chain, seed=sum(map(ord, name))):
        model.update_cfg(dict(zip(chain.joint_names, q, strict=True)))
        np.testing.assert_allclose(chain.fk(q), model.get_transform("tool0", "base_link"), atol=TOL)
        for link in chain.link_names:
            expected = model.get_transform(frame_to=link, frame_from="base_link")
            np.testing.assert_allclose(chain.fk(q, link=link), expected, atol=TOL, err_msg=link)


@pytest.mark.parametrize("name", ROBOTS)
def test_jacobians_match_finite_differences(name):
    chain = robokin.robots.load(name)
    links = [None, *(f"link{i}" for i in range(2, chain.dof + 1, 2))]
    for q in samples(chain, seed=7, count=5):
        for link in links:
            js, jb = reference.fd_jacobians(chain, q, link)
            np.testing.assert_allclose(chain.jacobian(q, "space", link=link), js, atol=1e-7)
            np.testing.assert_allclose(chain.jacobian(q, "body", link=link), jb, atol=1e-7)


# ----------------------------------------------------------------------------- published screw models


def ur5_reference() -> Chain:
    """MR Example 4.5: space screws and M."""
    return Chain.from_screws(reference.UR5_SPACE, reference.UR5_HOME, "space")


def wam_reference() -> Chain:
    """MR Example 4.7: body screws and M."""
    return Chain.from_screws(reference.WAM_BODY, reference.WAM_HOME, "body")


@pytest.mark.parametrize(("name", "factory"), [("ur5", ur5_reference), ("wam", wam_reference)])
def test_urdf_matches_the_published_screw_model(name, factory):
    chain, ref = robokin.robots.load(name), factory()
    q = samples(chain, seed=11)
    np.testing.assert_allclose(chain.fk(q), ref.fk(q), atol=TOL)
    for frame in ("space", "body"):
        np.testing.assert_allclose(chain.jacobian(q, frame), ref.jacobian(q, frame), atol=TOL)
    np.testing.assert_allclose(chain.home, ref.home, atol=TOL)


def test_book_poses_of_ur5_and_wam():
    """The worked poses in MR Examples 4.5 and 4.7 (6 decimals in the book)."""
    np.testing.assert_allclose(robokin.robots.load("ur5").fk(reference.UR5_Q), reference.UR5_POSE, atol=1e-12)
    np.testing.assert_allclose(robokin.robots.load("wam").fk(reference.WAM_Q), reference.WAM_POSE, atol=1e-6)


def test_loader_does_not_depend_on_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert Path(robokin.robots.path("wam")).is_file()
    assert robokin.robots.load("wam", tip="link7").dof == 7
