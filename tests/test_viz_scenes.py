# ruff: noqa: E402  (the optional-dependency check must run before the viewer imports)
"""The viewer on real scenes, without a browser: shared meshes, stand-ins, camera, geometry kinds, drawings.

What the page receives is read back from the viewer's static page (its recorded commands), with
the helpers of ``test_viz``; what it draws is checked in ``test_viz_browser_scenes``.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh
from browser import require_viz_extra

require_viz_extra()

import robokin
import robokin.robots
from robokin import Chain, JointType, Visual
from robokin.errors import InputError, MeshWarning, NonFiniteError, OptionError, ShapeError, UnknownNameError
from robokin.viz import StandInWarning, Viewer
from robokin.viz._camera import default_q, fit_view, grid_transform, nice_step, sample_q
from robokin.viz._mesh import TriangleSoup, simplified
from robokin.viz._rig import STAND_IN_RGBA
from robokin.viz._scene import COLORMAPS, Shape, colormap
from tests.test_viz import leaves, objects, recorded, transforms
from tests.third_party import erd_arm, erd_package_dirs, erd_path

MISSING = Path(__file__).parent / "fixtures" / "viz" / "missing_meshes.urdf"


def _hex(rgba) -> int:
    r, g, b = (round(255 * c) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def library(commands: list[dict]) -> dict[str, dict]:
    """uuid → geometry JSON of the geometries sent to the page's library."""
    return {
        c["path"].rsplit("/", 1)[1]: c["object"]["geometries"][0]
        for c in commands
        if c["type"] == "set_object" and c["path"].startswith("/robokin/library/")
    }


def views(commands: list[dict]) -> list[dict]:
    return [c["value"] for c in commands if c["type"] == "set_property" and c["path"] == "/robokin/camera"]


def legend(commands: list[dict]) -> dict[str, object]:
    return {
        c["path"].removeprefix("/robokin/legend/"): c["value"]
        for c in commands
        if c["type"] == "set_property" and c["path"].startswith("/robokin/legend/")
    }


@pytest.fixture(scope="module")
def puma() -> Chain:
    return robokin.robots.load("puma560")


@pytest.fixture(scope="module")
def ur5() -> Chain:
    arm = erd_arm("ur5")
    return Chain.from_urdf(erd_path(arm.urdf), arm.base, arm.tip, package_dirs=erd_package_dirs())


def missing_chain() -> Chain:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshWarning)  # the loader's own finding
        return Chain.from_urdf(MISSING)


# --------------------------------------------------------------------------- each mesh once


def test_vendor_ur5_with_8_ghosts_is_at_most_1_2_times_the_robot_alone(ur5):
    rng = np.random.default_rng(4)
    with Viewer(ur5, serve=False) as alone:
        size_alone = len(alone.static_html())
    with Viewer(ur5, serve=False) as ghosts:
        ghosts.show_solutions(rng.uniform(ur5.lower, ur5.upper, size=(8, 6)))
        ghosts.animate(rng.uniform(-1, 1, size=(20, 6)))
        page = ghosts.static_html()
        commands = recorded(ghosts)
    assert len(page) <= 1.2 * size_alone, (len(page), size_alone)
    stored = library(commands)
    meshes = [leaf for leaf in leaves(commands).values() if leaf["geometry"] is not None]
    shared = [m for m in meshes if m["geometry"].get("userData", {}).get("robokinShared")]
    assert len(shared) == 9 * len(stored)  # the robot and 8 ghosts each refer to every mesh
    assert {m["geometry"]["uuid"] for m in shared} == set(stored)
    assert all(not m["geometry"]["data"]["attributes"]["position"]["array"] for m in shared)
    assert len([c for c in commands if c["path"].startswith("/robokin/library/")]) == len(stored)


def test_indexed_soup_draws_the_same_triangles_with_outward_normals():
    for mesh in (trimesh.creation.icosphere(subdivisions=2), trimesh.creation.box((0.2, 0.3, 0.4))):
        unmerged = mesh.vertices[mesh.faces].reshape(-1, 3)  # every corner its own vertex
        faces = np.arange(len(unmerged)).reshape(-1, 3)
        soup = TriangleSoup(unmerged, faces)
        np.testing.assert_allclose(soup.positions, unmerged, atol=1e-6)
        assert len(soup.points) < len(unmerged)  # corners shared again
        centroid = soup.points - soup.points.mean(axis=0)
        assert np.einsum("ij,ij->i", soup.normals, centroid).min() > 0
    ball = TriangleSoup(
        trimesh.creation.icosphere(subdivisions=3).vertices, trimesh.creation.icosphere(3).faces
    )
    radial = ball.points / np.linalg.norm(ball.points, axis=1, keepdims=True)
    assert np.einsum("ij,ij->i", ball.normals, radial).min() > 0.99  # smooth, merged sphere


def test_display_simplification_meets_the_budget_keeps_the_shape_and_says_so(tmp_path):
    ball = trimesh.creation.icosphere(subdivisions=4, radius=0.1)  # 5120 triangles
    shape = Shape(TriangleSoup(ball.vertices, ball.faces), np.eye(4), (0.5, 0.5, 0.5, 1.0))
    smaller, before = simplified(shape, 500)
    assert before == 5120
    assert 100 < smaller.geometry.triangles <= 500
    np.testing.assert_allclose(np.linalg.norm(smaller.geometry.points, axis=1), 0.1, rtol=0.08)
    same, count = simplified(shape, 10_000)
    assert same is shape
    assert count == 5120
    ball.export(tmp_path / "ball.stl")
    chain = _one_link_chain(
        [Visual("l1", "mesh", np.ones(3), np.eye(4), mesh=str(tmp_path / "ball.stl"), mesh_uri="ball.stl")]
    )
    with Viewer(chain, serve=False, max_triangles=300) as viewer:
        commands = recorded(viewer)
    assert any("ball.stl simplified for display: 5120 →" in str(v) for v in legend(commands).values())
    with Viewer(chain, serve=False) as plain:
        assert not any("simplified" in line for line in plain.legend)
    with pytest.raises(InputError, match="max_triangles"):
        Viewer(chain, serve=False, max_triangles=0)


# --------------------------------------------------------------------------- never silently empty


def test_unresolved_meshes_get_stand_ins_a_legend_and_a_warning(tmp_path):
    chain = missing_chain()
    with pytest.warns(StandInWarning) as caught:
        viewer = Viewer(chain, serve=False)
    message = str(caught[0].message)
    assert issubclass(StandInWarning, MeshWarning)
    assert issubclass(StandInWarning, robokin.errors.RobokinWarning)
    for uri in ("package://absent_description/meshes/base.stl", "meshes/does_not_exist.stl"):
        assert uri in message
    assert "package_dirs={'absent_description':" in message
    assert "--package absent_description=DIR" in message
    assert caught[0].message.packages == ("absent_description",)
    commands = recorded(viewer)
    drawn = leaves(commands)
    magenta = _hex(STAND_IN_RGBA)
    for link in ("base_link", "link1", "link3"):
        parts = [p for p, leaf in drawn.items() if p.startswith(viewer.link_path(link) + "/")]
        assert parts, link
        assert all(drawn[p]["material"]["color"] == magenta for p in parts), link
    blue = [leaf for p, leaf in drawn.items() if p.startswith(viewer.link_path("link2") + "/")]
    assert [leaf["material"]["color"] for leaf in blue] == [_hex((0.1, 0.3, 0.9))]
    entries = legend(commands)
    assert sum("stand-in" in str(v) for v in entries.values()) == 3
    assert {s[0] for s in viewer.stand_ins} == {"base_link", "link1", "link3"}
    with pytest.warns(StandInWarning):
        viewer.save_html(tmp_path / "scene.html")
    assert "robokin-legend" in (tmp_path / "scene.html").read_text()


def test_a_stand_in_capsule_spans_the_link_to_its_child_joint():
    chain = missing_chain()
    with pytest.warns(StandInWarning):
        viewer = Viewer(chain, serve=False)
    drawn = leaves(recorded(viewer))
    home = chain.link_frames(np.zeros(chain.dof))
    # link1's child link (link2) is 0.3 up in link1's frame: the capsule's end ball sits there
    balls = [
        leaf["pose"][:3, 3]
        for p, leaf in drawn.items()
        if p.startswith(viewer.link_path("link1") + "/") and leaf["geometry"]["type"] == "SphereGeometry"
    ]
    expected = np.linalg.solve(home[1], home[2][:, 3])[:3]
    assert any(np.allclose(b, expected, atol=1e-12) for b in balls), balls
    assert any(np.allclose(b, 0.0, atol=1e-12) for b in balls)


def test_unreadable_mesh_files_get_stand_ins_too(tmp_path):
    (tmp_path / "broken.stl").write_bytes(b"solid nonsense\nfacet normal x y z\n")
    chain = _one_link_chain([Visual("l1", "mesh", np.ones(3), np.eye(4), mesh=str(tmp_path / "broken.stl"))])
    with pytest.warns(StandInWarning, match="cannot read mesh file"):
        viewer = Viewer(chain, serve=False)
    assert viewer.stand_ins[0][0] == "l1"


# --------------------------------------------------------------------------- camera


def test_the_opening_view_frames_the_reach_and_the_grid_is_sized_to_the_robot(puma):
    with Viewer(puma, serve=False) as viewer:
        commands = recorded(viewer)
        position, target = viewer.camera
    (view,) = views(commands)
    np.testing.assert_allclose(view["position"], position)
    np.testing.assert_allclose(view["target"], target)
    # every link origin, at every sampled configuration, lies inside the 75° x 4:3 view ...
    samples = sample_q(puma, viewer.q, viewer.size)
    origins = puma.link_frames(samples)[..., :3, 3].reshape(-1, 3)
    forward = (target - position) / np.linalg.norm(target - position)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    rays = origins - position
    depth = rays @ forward
    tan_v = math.tan(math.radians(37.5))
    horizontal, vertical = np.abs(rays @ right) / depth / (tan_v * 4 / 3), np.abs(rays @ up) / depth / tan_v
    assert max(horizontal.max(), vertical.max()) < 1.0
    # ... and the robot is not a speck: it spans most of the view in one direction
    assert max(horizontal.max(), vertical.max()) > 0.6
    grid = transforms(commands)["/Grid"]
    cell = 0.5 * grid[0, 0]  # meshcat's grid has 0.5 m cells before scaling
    assert viewer.size / 16 <= cell <= viewer.size / 8 + 1e-12


def test_set_camera_and_look_at_are_recorded_and_checked(puma):
    with Viewer(puma, serve=False) as viewer:
        viewer.set_camera([2.0, 0.0, 1.0], [0.0, 0.0, 0.5])
        assert views(recorded(viewer))[-1] == {"position": [2.0, 0.0, 1.0], "target": [0.0, 0.0, 0.5]}
        position, target = viewer.look_at([0.1, 0.2, 0.3], direction=[0, 0, 5], distance=2.0)
        np.testing.assert_allclose(position, [0.1, 0.2, 2.3])
        np.testing.assert_allclose(target, [0.1, 0.2, 0.3])
        assert len(views(recorded(viewer))) == 1  # the latest view replaces the earlier ones
        with pytest.raises(InputError, match="differ"):
            viewer.set_camera([1, 1, 1], [1, 1, 1])
        with pytest.raises(ShapeError):
            viewer.set_camera([1, 1], [0, 0, 0])
        with pytest.raises(NonFiniteError):
            viewer.look_at([0, 0, np.nan])
        with pytest.raises(InputError, match="direction"):
            viewer.look_at(direction=[0, 0, 0])
        with pytest.raises(InputError, match="distance"):
            viewer.look_at(distance=-1.0)


def test_nice_steps_and_fit_view():
    assert nice_step(0.37) == pytest.approx(0.2)
    assert nice_step(1.0) == pytest.approx(1.0)
    assert nice_step(7.0) == pytest.approx(5.0)
    np.testing.assert_allclose(np.diag(grid_transform(1.0))[:3], 2 * 0.1)
    # a ball of radius 1 at the target fits a 4:3 view from 1/sin(37.5°) away (vertical limit)
    position, target = fit_view(np.zeros((1, 3)), np.ones(1), np.array([1.0, 0.0, 0.0]))
    np.testing.assert_allclose(target, 0.0)
    assert np.linalg.norm(position) == pytest.approx(1.05 * (1 / math.tan(math.radians(37.5)) + 1))


def test_robots_are_shown_within_their_limits_by_default():
    chain = missing_chain()
    q = default_q(chain)
    np.testing.assert_allclose(q, [0.0, 1.25, 0.0])  # joint2's limits [0.5, 2] exclude 0
    with pytest.warns(StandInWarning):
        viewer = Viewer(chain, serve=False)
    np.testing.assert_allclose(viewer.q, q)
    for name in robokin.robots.names():
        robot = robokin.robots.load(name)
        q = default_q(robot)
        assert np.all((robot.lower <= q) & (q <= robot.upper)), name


# --------------------------------------------------------------------------- geometry kinds


def _one_link_chain(visuals: list[Visual]) -> Chain:
    return Chain(
        np.array([[0, 0, 1, 0, 0, 0]], float),
        np.eye(4),
        joint_names=["j1"],
        joint_types=[JointType.REVOLUTE],
        lower=np.array([-1.0]),
        upper=np.array([1.0]),
        links={"l1": (1, np.eye(4))},
        visuals=visuals,
    )


def _two_link_chain(collisions: bool) -> Chain:
    links = {"l1": (1, np.eye(4)), "l2": (2, np.eye(4))}
    visuals = [Visual("l1", "box", [0.1, 0.1, 0.4], np.eye(4), rgba=(0.2, 0.8, 0.2, 1.0))]
    hits = [Visual("l1", "sphere", [0.15], np.eye(4)), Visual("l2", "cylinder", [0.05, 0.3], np.eye(4))]
    return Chain(
        np.array([[0, 0, 1, 0, 0, 0], [0, 1, 0, 0, 0, 0]], float),
        np.eye(4),
        joint_names=["j1", "j2"],
        joint_types=[JointType.REVOLUTE, JointType.REVOLUTE],
        lower=np.array([-1.0, -1.0]),
        upper=np.array([1.0, 1.0]),
        links=links,
        visuals=visuals,
        collisions=hits if collisions else (),
    )


def test_geometry_option_draws_visual_collision_or_both():
    chain = _two_link_chain(collisions=True)
    kinds = {}
    for kind in ("visual", "collision", "both"):
        with Viewer(chain, serve=False, geometry=kind) as viewer:
            drawn = leaves(recorded(viewer))
            assert viewer.geometry == kind
        kinds[kind] = sorted(p.rsplit("/", 1)[1] for p in drawn if p.startswith("/meshcat/robot/"))
        types = {p.rsplit("/", 1)[1]: leaf["geometry"]["type"] for p, leaf in drawn.items()}
        if kind != "visual":
            assert types["collision_0"] in ("SphereGeometry", "CylinderGeometry")
    assert kinds["visual"] == ["visual_0"]
    assert kinds["collision"] == ["collision_0", "collision_0"]  # one on each link
    assert kinds["both"] == ["collision_0", "collision_0", "visual_0"]
    with pytest.raises(OptionError, match="geometry"):
        Viewer(chain, serve=False, geometry="collisions")


def test_a_chain_without_collision_geometry_says_so_and_is_not_empty():
    chain = _two_link_chain(collisions=False)
    with Viewer(chain, serve=False, geometry="collision") as viewer:
        commands = recorded(viewer)
    assert any("no collision geometry" in str(v) for v in legend(commands).values())
    assert leaves(commands)  # a stick figure, not an empty scene


def test_collision_geometry_of_a_vendor_urdf(ur5):
    with Viewer(ur5, serve=False, geometry="collision") as viewer:
        drawn = leaves(recorded(viewer))
    names = {p.rsplit("/", 1)[1] for p in drawn if p.startswith("/meshcat/robot/")}
    assert names
    assert all(n.startswith("collision_") for n in names)


# --------------------------------------------------------------------------- drawing primitives


def test_an_ellipsoid_is_the_image_of_the_unit_sphere(puma):
    q = np.array([0.3, -0.5, 0.4, 0.2, 0.6, -0.1])
    ellipsoid = puma.ellipsoids(q).linear
    with Viewer(puma, serve=False) as viewer:
        viewer.show_ellipsoid("tip", ellipsoid.center, ellipsoid.axes, ellipsoid.radii)
        commands = recorded(viewer)
    pose = transforms(commands)["/meshcat/ellipsoids/tip"]
    assert objects(commands)["/meshcat/ellipsoids/tip"]["geometries"][0]["radius"] == 1.0
    u = np.random.default_rng(2).normal(size=(50, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    x = (pose[:3, :3] @ u.T).T + pose[:3, 3] - ellipsoid.center
    local = x @ ellipsoid.axes / ellipsoid.radii  # coordinates along the principal axes, scaled
    np.testing.assert_allclose(np.linalg.norm(local, axis=1), 1.0, atol=1e-9)


def test_ellipsoid_input_is_checked(puma):
    with Viewer(puma, serve=False) as viewer:
        with pytest.raises(InputError, match="orthonormal"):
            viewer.show_ellipsoid("e", [0, 0, 0], np.diag([1.0, 2.0, 1.0]), [1, 1, 1])
        with pytest.raises(InputError, match="non-negative"):
            viewer.show_ellipsoid("e", [0, 0, 0], np.eye(3), [1, -1, 1])
        with pytest.raises(ShapeError):
            viewer.show_ellipsoid("e", [0, 0], np.eye(3), [1, 1, 1])
        viewer.show_ellipsoid("flat", [0, 0, 0], np.eye(3)[:, ::-1], [0.2, 0.1, 0.0])  # singular, reflected
        pose = transforms(recorded(viewer))["/meshcat/ellipsoids/flat"]
    assert np.linalg.det(pose[:3, :3]) > 0
    np.testing.assert_allclose(sorted(np.linalg.norm(pose[:3, :3], axis=0)), [2e-4, 0.1, 0.2])


def test_a_hundred_thousand_voxels_are_one_light_object(puma):
    rng = np.random.default_rng(5)
    centers = rng.uniform(-1, 1, size=(100_000, 3))
    values = rng.uniform(0, 1, size=100_000)
    with Viewer(puma, serve=False) as viewer:
        before = len(viewer.static_html())
        viewer.show_voxels("reach", centers, 0.02, values, title="reachability")
        commands = recorded(viewer)
        grown = len(viewer.static_html()) - before
    voxel_objects = [
        c for c in commands if c["type"] == "set_object" and c["path"].startswith("/meshcat/voxels")
    ]
    assert len(voxel_objects) == 1
    obj = voxel_objects[0]["object"]
    assert obj["object"]["type"] == "Points"
    assert obj["materials"][0]["size"] == 0.02
    assert obj["materials"][0]["vertexColors"]
    colors = np.frombuffer(obj["geometries"][0]["data"]["attributes"]["color"]["array"].data, np.float32)
    np.testing.assert_allclose(colors.reshape(-1, 3), colormap(values, "viridis"), atol=1e-6)
    assert grown < 4.0e6  # two float32 arrays, base64: about 3.2 MB
    (entry,) = [v for k, v in legend(commands).items() if k.startswith("voxels/")]
    assert entry["text"].startswith("reachability")
    assert len(entry["gradient"]) > 2


def test_colormaps_hit_their_anchors_and_voxel_input_is_checked(puma):
    for name, anchors in COLORMAPS.items():
        at = np.linspace(0, 1, len(anchors))
        np.testing.assert_allclose(colormap(at, name), anchors, atol=1e-12)
    with Viewer(puma, serve=False) as viewer:
        with pytest.raises(InputError, match=r"\[0, 1\]"):
            viewer.show_voxels("v", np.zeros((2, 3)), 0.1, [0.5, 1.5])
        with pytest.raises(ShapeError):
            viewer.show_voxels("v", np.zeros((2, 3)), 0.1, [0.5])
        with pytest.raises(OptionError, match="colormap"):
            viewer.show_voxels("v", np.zeros((2, 3)), 0.1, [0.5, 0.5], colormap="jet")
        with pytest.raises(InputError, match="size"):
            viewer.show_voxels("v", np.zeros((2, 3)), 0.0, [0.5, 0.5])
        viewer.show_voxels("v", np.zeros((2, 3)), 0.1, [0.5, 0.5])
        viewer.clear("voxels")
        commands = recorded(viewer)
    assert not [c for c in commands if c["path"].startswith("/meshcat/voxels/")]
    assert not [k for k in legend(commands) if k.startswith("voxels/")]


def test_link_colours_are_set_and_reset(puma):
    red = (1.0, 0.0, 0.0, 1.0)
    with Viewer(puma, serve=False) as viewer:
        original = {p: leaf["material"]["color"] for p, leaf in leaves(recorded(viewer)).items()}
        viewer.set_link_colors({"link2": red})
        now = {p: leaf["material"]["color"] for p, leaf in leaves(recorded(viewer)).items()}
        changed = {p for p in original if now[p] != original[p]}
        assert changed
        assert all(p.startswith(viewer.link_path("link2") + "/") for p in changed)
        assert all(now[p] == 0xFF0000 for p in changed)
        viewer.reset_link_colors()
        assert {p: leaf["material"]["color"] for p, leaf in leaves(recorded(viewer)).items()} == original
        with pytest.raises(UnknownNameError, match="link2"):
            viewer.set_link_colors({"link22": red})
        with pytest.raises(InputError):
            viewer.set_link_colors({"link2": (2.0, 0, 0, 1)})


def test_a_segment_joins_its_two_points(puma):
    p, q = np.array([0.1, 0.2, 0.3]), np.array([0.4, -0.2, 0.9])
    with Viewer(puma, serve=False) as viewer:
        viewer.show_segment("gap", p, q)
        placed = transforms(recorded(viewer))
        viewer.show_segment("dot", p, p)
        assert "/meshcat/segments/dot/rod" not in transforms(recorded(viewer))
    np.testing.assert_allclose(placed["/meshcat/segments/gap/start"][:3, 3], p)
    np.testing.assert_allclose(placed["/meshcat/segments/gap/end"][:3, 3], q)
    rod = placed["/meshcat/segments/gap/rod"]
    # three.js cylinders run along their local y, from -height/2 to +height/2 (height = |q - p|)
    half = 0.5 * np.linalg.norm(q - p)
    ends = (rod @ np.array([[0, -half, 0, 1], [0, half, 0, 1]]).T)[:3].T
    np.testing.assert_allclose(ends, [p, q], atol=1e-12)


def test_obstacles_from_visuals_and_trimeshes(puma):
    T = np.eye(4)
    T[:3, 3] = [0.5, 0.0, 0.2]
    with Viewer(puma, serve=False) as viewer:
        viewer.show_geometry("box", Visual("world", "box", [0.2, 0.3, 0.4], np.eye(4)), T)
        viewer.show_geometry("mesh", trimesh.creation.icosphere(radius=0.1), T, rgba=(0.9, 0.1, 0.1, 0.5))
        commands = recorded(viewer)
        with pytest.raises(InputError, match="Visual or a trimesh"):
            viewer.show_geometry("bad", "a box", T)
        with pytest.raises(InputError, match="cannot draw"):
            viewer.show_geometry("bad", Visual("world", "mesh", np.ones(3), np.eye(4), mesh_uri="x.stl"))
    placed, drawn = transforms(commands), leaves(commands)
    np.testing.assert_allclose(placed["/meshcat/geometry/box"], T)
    assert drawn["/meshcat/geometry/box/part_0"]["geometry"]["type"] == "BoxGeometry"
    mesh = drawn["/meshcat/geometry/mesh/part_0"]
    assert mesh["geometry"]["uuid"] in library(commands)
    assert mesh["material"]["opacity"] == 0.5
