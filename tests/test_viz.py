# ruff: noqa: E402  (the optional-dependency check must run before the viewer imports)
"""Tests of robokin.viz that need no browser: packaging, scene content, geometry, server hygiene.

References: yourdfpy's own link transforms for the bundled robots, the product of exponentials
written here from the screws (``robokin.se3_exp``), trimesh's own mesh data, and the operating
system's view of the server process (psutil, sockets, HTTP requests).
"""

from __future__ import annotations

import base64
import gc
import json
import os
import re
import socket
import subprocess
import sys
import textwrap
import time
import urllib.error
import urllib.request
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np
import psutil
import pytest
import trimesh
import yourdfpy
from browser import require_viz_extra, server_processes
from hypothesis import given, settings
from hypothesis import strategies as st

require_viz_extra()  # before anything that needs the viz extra

import umsgpack

import robokin
import robokin.robots
from robokin import Chain, InputError, JointType, OptionError, ShapeError, se3_exp
from robokin._geometry import Visual
from robokin.ik import IKSolutions
from robokin.ik._base import IKStep, IKTrace
from robokin.viz import MissingDependencyError, Viewer, ViewerError, distinct_colors
from robokin.viz._mesh import _corner_normals, load_mesh
from robokin.viz._record import SceneRecord
from robokin.viz._rig import _segment_frames
from robokin.viz._viewer import LABEL_HEIGHT
from robokin.viz._wire import encode_frame, read_frame
from tests.reference import UR5_HOME, UR5_SPACE

REPO = Path(__file__).resolve().parents[1]
ROBOTS = robokin.robots.names()

# --------------------------------------------------------------------------- helpers


def run_python(code: str, timeout: float = 60.0) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env,
        cwd=str(REPO),
    )


def gone(pid: int, timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            if psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
                return True
        except psutil.NoSuchProcess:
            return True
        time.sleep(0.05)
    return False


def recorded(viewer: Viewer) -> list[dict]:
    """The commands of the viewer's static page, decoded (replay order)."""
    match = re.search(r"var commands = (\[.*?\]);", viewer.static_html(), re.S)
    assert match is not None
    return [umsgpack.unpackb(base64.b64decode(c)) for c in json.loads(match.group(1))]


def transforms(commands: list[dict]) -> dict[str, np.ndarray]:
    """Path → 4×4 matrix of the set_transform commands (column-major on the wire)."""
    return {
        c["path"]: np.array(c["matrix"], dtype=float).reshape(4, 4).T
        for c in commands
        if c["type"] == "set_transform"
    }


def objects(commands: list[dict]) -> dict[str, dict]:
    return {c["path"]: c["object"] for c in commands if c["type"] == "set_object"}


def leaves(commands: list[dict]) -> dict[str, dict]:
    """Every drawn object of the set_object commands, groups expanded, by its path.

    A group's children are named; a child's path is its group's path, "/", its name (a robot
    link's shapes are ``<link path>/visual_<i>``, a ghost's ``<ghost>/robot/links/<link>/…``).
    Each entry holds the object, its material and geometry (when it has them) and ``pose``, its
    (4, 4) pose relative to the scene node of the set_object command. Library entries are left out.
    """
    out: dict[str, dict] = {}
    for c in commands:
        if c["type"] != "set_object" or c["path"].startswith("/robokin/"):
            continue
        data = c["object"]
        materials = {m["uuid"]: m for m in data.get("materials", [])}
        geometries = {g["uuid"]: g for g in data.get("geometries", [])}

        def walk(obj: dict, path: str, parent: np.ndarray, materials: dict, geometries: dict) -> None:
            pose = parent @ np.array(obj["matrix"], dtype=float).reshape(4, 4).T
            if obj["type"] == "Group":
                for child in obj.get("children", []):
                    walk(child, f"{path}/{child['name']}", pose, materials, geometries)
                return
            out[path] = {
                "object": obj,
                "material": materials.get(obj.get("material")),
                "geometry": geometries.get(obj.get("geometry")),
                "pose": pose,
            }

        walk(data["object"], c["path"], np.eye(4), materials, geometries)
    return out


def group_poses(commands: list[dict], path: str) -> dict[str, np.ndarray]:
    """Name → (4, 4) pose of the children of the group set at ``path`` (e.g. a ghost's links)."""
    obj = objects(commands)[path]["object"]
    return {c["name"]: np.array(c["matrix"], dtype=float).reshape(4, 4).T for c in obj["children"]}


def ur5_screws() -> Chain:
    """MR Example 4.5 (UR5), space screws: a chain without visuals."""
    return Chain.from_screws(UR5_SPACE, UR5_HOME)


def poe(screws: np.ndarray, home: np.ndarray, q: np.ndarray) -> np.ndarray:
    t = np.eye(4)
    for s, qi in zip(screws, q, strict=False):
        t = t @ se3_exp(s * qi)
    return t @ home


@pytest.fixture(autouse=True, scope="module")
def no_server_left_behind():
    yield
    gc.collect()
    alive = server_processes()
    assert not alive, f"viewer servers still running after the module: {[p.pid for p in alive]}"


@pytest.fixture(scope="module")
def puma() -> Chain:
    return robokin.robots.load("puma560")


# --------------------------------------------------------------------------- packaging


def test_import_robokin_never_imports_the_viewer():
    result = run_python(
        "import robokin, robokin.robots, sys\n"
        "robokin.robots.load('ur5')\n"
        "bad = [m for m in sys.modules if m.startswith(('meshcat', 'robokin.viz', 'tornado', 'zmq'))]\n"
        "assert not bad, bad\n"
    )
    assert result.returncode == 0, result.stderr


def test_viewer_without_meshcat_names_the_extra_and_chains_the_import_error():
    result = run_python(
        """
        import sys
        sys.modules["meshcat"] = None  # as if meshcat were not installed
        try:
            import robokin.viz
        except ImportError as exc:
            import robokin
            assert isinstance(exc, robokin.RobokinError), type(exc).__mro__
            assert isinstance(exc.__cause__, ImportError), repr(exc.__cause__)
            assert exc.package == "meshcat" and exc.extra == "viz"
            print(exc)
        else:
            raise SystemExit("robokin.viz imported without meshcat")
        """
    )
    assert result.returncode == 0, result.stderr
    assert 'pip install "robokin[viz]"' in result.stdout


def test_missing_dependency_error_is_an_import_error():
    err = MissingDependencyError("meshcat", "viz", "robokin.viz")
    assert isinstance(err, ImportError)
    assert isinstance(err, robokin.RobokinError)
    assert (err.package, err.extra, err.feature, err.name) == ("meshcat", "viz", "robokin.viz", "meshcat")
    # One class for every extra: the viewer, the workspace tools and collision share it.
    from robokin.workspace import MissingDependencyError as WorkspaceMissing

    assert MissingDependencyError is robokin.MissingDependencyError is WorkspaceMissing


# --------------------------------------------------------------------------- record and wire


def test_record_keeps_the_latest_command_per_key_in_the_order_last_sent():
    record = SceneRecord()
    record.add("set_object", ("a",), b"obj1")
    record.add("set_transform", ("a",), b"T1")
    record.add("set_property", ("a",), b"red", key="color")
    record.add("set_property", ("a",), b"hidden", key="visible")
    record.add("set_transform", ("a",), b"T2")
    record.add("set_object", ("a",), b"obj2")
    record.add("capture", (), b"ignored")
    assert record.commands() == [b"red", b"hidden", b"T2", b"obj2"]


def test_record_delete_drops_everything_below_and_replays_the_delete_first():
    record = SceneRecord()
    record.add("set_object", ("s", "0", "x"), b"x")
    record.add("set_transform", ("s", "1"), b"t")
    record.add("set_object", ("t",), b"other")
    record.add("set_animation", ("ignored", "path"), b"anim")
    record.add("delete", ("s",), b"del")
    record.add("set_object", ("s", "0", "y"), b"y")
    assert record.commands() == [b"other", b"anim", b"del", b"y"]
    record.add("delete", ("Grid",), b"grid")
    assert record.commands()[-1] == b"grid"


@settings(max_examples=40)
@given(
    frames=st.lists(
        st.tuples(
            st.sampled_from(["set_object", "set_transform", "sync", "capture"]),
            st.text(max_size=30),
            st.binary(max_size=300),
            st.text(max_size=8),
        ),
        max_size=6,
    )
)
def test_frames_round_trip_through_a_byte_stream(frames):
    import io

    stream = io.BytesIO(b"".join(encode_frame(k, p, d, key) for k, p, d, key in frames))
    decoded = []
    while (frame := read_frame(stream)) is not None:
        decoded.append(frame)
    assert decoded == [(k, p, key, d) for k, p, d, key in frames]


def test_a_truncated_frame_reads_as_end_of_input():
    import io

    frame = encode_frame("set_object", "/a", b"0123456789")
    assert read_frame(io.BytesIO(frame[:-3])) is None


# --------------------------------------------------------------------------- geometry


finite = st.floats(-5, 5, allow_nan=False)


@settings(max_examples=60)
@given(a=st.tuples(finite, finite, finite), b=st.tuples(finite, finite, finite))
def test_segment_frames_take_the_unit_z_segment_onto_the_segment(a, b):
    a, b = np.array(a), np.array(b)
    t = _segment_frames(a[None], b[None])[0]
    np.testing.assert_allclose(t[:3, 3], a, atol=1e-12)
    if np.linalg.norm(b - a) > 1e-6:
        np.testing.assert_allclose(t @ [0, 0, 1, 1], [*b, 1], atol=1e-9)
    r = t[:3, :3] / np.linalg.norm(t[:3, :3], axis=0)
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-9)
    assert np.linalg.det(r) > 0
    np.testing.assert_allclose(np.linalg.norm(t[:3, :2], axis=0), 1.0, atol=1e-12)


def test_segment_frames_handle_segments_along_minus_z():
    t = _segment_frames(np.array([[0.0, 0, 1]]), np.array([[0.0, 0, -1]]))[0]
    np.testing.assert_allclose(t @ [0, 0, 1, 1], [0, 0, -1, 1], atol=1e-12)


def test_corner_normals_of_a_box_are_its_face_normals():
    box = trimesh.creation.box((1.0, 2.0, 3.0))
    normals = _corner_normals(np.asarray(box.vertices), np.asarray(box.faces))
    expected = np.repeat(np.asarray(box.face_normals), 3, axis=0)
    np.testing.assert_allclose(normals, expected, atol=1e-12)


def test_corner_normals_of_a_sphere_are_nearly_radial():
    ball = trimesh.creation.icosphere(subdivisions=3)
    faces = np.asarray(ball.faces)
    normals = _corner_normals(np.asarray(ball.vertices), faces)
    radial = np.asarray(ball.vertices)[faces].reshape(-1, 3)
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    assert np.einsum("ij,ij->i", normals, radial).min() > 0.999


def _mesh_files(folder: Path) -> dict[str, tuple[trimesh.Trimesh, tuple[int, int, int]]]:
    shapes = {
        "arm.STL": (trimesh.creation.box((0.4, 0.1, 0.05)), (200, 30, 30)),
        "joint.Dae": (trimesh.creation.cylinder(0.05, 0.2), (30, 200, 30)),
        "ball.OBJ": (trimesh.creation.icosphere(radius=0.08), (30, 30, 220)),
    }
    for name, (mesh, color) in shapes.items():
        mesh.visual.face_colors = [*color, 255]
        mesh.export(folder / name, file_type=name.rsplit(".", 1)[1].lower())
    return shapes


def test_meshes_load_in_any_case_of_extension_with_their_shape_and_colours(tmp_path):
    for name, (mesh, color) in _mesh_files(tmp_path).items():
        shapes = load_mesh(str(tmp_path / name), [1.0, 2.0, 1.0], np.eye(4), None)
        points = np.concatenate([s.geometry.positions for s in shapes])
        expected = np.asarray(mesh.vertices) * [1.0, 2.0, 1.0]
        np.testing.assert_allclose(points.min(axis=0), expected.min(axis=0), atol=1e-6)
        np.testing.assert_allclose(points.max(axis=0), expected.max(axis=0), atol=1e-6)
        assert sum(len(s.geometry.positions) for s in shapes) == 3 * len(mesh.faces)
        if name.endswith("STL"):
            continue  # STL stores no colour
        rgba = shapes[0].rgba
        assert rgba is not None, name
        np.testing.assert_allclose(rgba[:3], np.array(color) / 255, atol=2 / 255)


def test_urdf_colour_wins_over_the_mesh_colour(tmp_path):
    _mesh_files(tmp_path)
    shapes = load_mesh(str(tmp_path / "joint.Dae"), [1, 1, 1], np.eye(4), (0.1, 0.2, 0.3, 1.0))
    assert all(s.rgba == (0.1, 0.2, 0.3, 1.0) for s in shapes)


def test_collada_unit_is_applied(tmp_path):
    _mesh_files(tmp_path)
    text = (tmp_path / "joint.Dae").read_text()
    assert "<unit" not in text
    (tmp_path / "mm.dae").write_text(text.replace("<asset>", '<asset><unit meter="0.001" name="mm"/>', 1))
    metres = np.concatenate(
        [s.geometry.positions for s in load_mesh(str(tmp_path / "joint.Dae"), [1] * 3, np.eye(4), None)]
    )
    mm = np.concatenate(
        [s.geometry.positions for s in load_mesh(str(tmp_path / "mm.dae"), [1] * 3, np.eye(4), None)]
    )
    np.testing.assert_allclose(mm, metres * 0.001, atol=1e-9)


def test_mirroring_scale_keeps_normals_pointing_outwards(tmp_path):
    trimesh.creation.icosphere(radius=0.1).export(tmp_path / "ball.stl")
    for scale in ([1, 1, 1], [-1, 1, 1], [1, -2, 1]):
        geometry = load_mesh(str(tmp_path / "ball.stl"), scale, np.eye(4), None)[0].geometry
        outward = np.einsum("ij,ij->i", geometry.normals, geometry.points)
        assert outward.min() > 0, scale


def test_bad_mesh_files_raise_viewer_errors(tmp_path):
    (tmp_path / "broken.stl").write_bytes(b"solid nonsense\nfacet normal x y z\n")
    (tmp_path / "part.xyz").write_text("1 2 3")
    with pytest.raises(ViewerError, match="does not exist"):
        load_mesh(str(tmp_path / "missing.stl"), [1, 1, 1], np.eye(4), None)
    with pytest.raises(ViewerError, match="unsupported file type"):
        load_mesh(str(tmp_path / "part.xyz"), [1, 1, 1], np.eye(4), None)
    with pytest.raises(ViewerError, match="cannot read"):
        load_mesh(str(tmp_path / "broken.stl"), [1, 1, 1], np.eye(4), None)


def test_distinct_colors_are_distinct():
    colors = np.array(distinct_colors(40))
    gaps = np.linalg.norm(colors[:, None, :3] - colors[None, :, :3], axis=-1) + np.eye(40)
    assert gaps.min() > 0.01
    assert (colors[:, 3] == 1).all()


# --------------------------------------------------------------------------- scene content (no server)


@pytest.mark.parametrize("name", ROBOTS)
def test_every_link_is_placed_where_yourdfpy_puts_it(name):
    chain = robokin.robots.load(name)
    urdf = yourdfpy.URDF.load(str(robokin.robots.path(name)))
    q = np.random.default_rng(7).uniform(chain.lower, chain.upper)
    with Viewer(chain, q, serve=False) as viewer:
        placed = transforms(recorded(viewer))
        urdf.update_cfg(dict(zip(chain.joint_names, q, strict=False)))
        for link in chain.link_names:
            expected = urdf.get_transform(frame_to=link, frame_from=chain.base_link)
            np.testing.assert_allclose(placed[viewer.link_path(link)], expected, atol=1e-12, err_msg=link)
        visuals = [p for p in leaves(recorded(viewer)) if p.startswith("/meshcat/robot/")]
        assert len(visuals) == len(chain.visuals)


def test_urdf_colours_reach_the_scene(puma):
    with Viewer(puma, serve=False) as viewer:
        colors = {
            leaf["material"]["color"]
            for p, leaf in leaves(recorded(viewer)).items()
            if p.startswith("/meshcat/robot")
        }
    expected = {
        (round(255 * v.rgba[0]) << 16) | (round(255 * v.rgba[1]) << 8) | round(255 * v.rgba[2])
        for v in puma.visuals
    }
    assert colors == expected


def test_a_screw_chain_gets_a_stick_figure_that_follows_the_screws():
    chain = ur5_screws()
    q = np.array([0.4, -0.9, 1.1, -0.3, 0.7, 0.2])
    with Viewer(chain, q, serve=False) as viewer:
        placed = transforms(recorded(viewer))
    np.testing.assert_allclose(
        placed["/meshcat/robot/links/tip"], poe(chain.screws_space, chain.home, q), atol=1e-12
    )
    t = np.eye(4)
    origins = [np.zeros(3)]
    for k, screw in enumerate(chain.screws_space):
        frame = placed[f"/meshcat/robot/joints/joint{k + 1}"]
        w, v = screw[:3], screw[3:]
        axis, point = t[:3, :3] @ w, t[:3, :3] @ np.cross(w, v) + t[:3, 3]
        np.testing.assert_allclose(frame[:3, 2], axis, atol=1e-12)
        np.testing.assert_allclose(np.cross(frame[:3, 3] - point, axis), 0, atol=1e-12)
        origins.append(frame[:3, 3])
        t = t @ se3_exp(screw * q[k])
    origins.append(placed["/meshcat/robot/links/tip"][:3, 3])
    for i in range(len(origins) - 1):
        stick = placed[f"/meshcat/robot/sticks/{i}"]
        np.testing.assert_allclose(stick @ [0, 0, 0, 1], [*origins[i], 1], atol=1e-12)
        np.testing.assert_allclose(stick @ [0, 0, 1, 1], [*origins[i + 1], 1], atol=1e-9)


def test_a_prismatic_joint_stretches_its_stick():
    screws = np.array([[0, 0, 1, 0, 0, 0], [0, 0, 0, 1, 0, 0]], float)
    home = np.eye(4)
    home[0, 3] = 0.5
    chain = Chain.from_screws(screws, home)
    assert chain.joint_types == (JointType.REVOLUTE, JointType.PRISMATIC)
    with Viewer(chain, [0.0, 0.3], serve=False) as viewer:
        stick = transforms(recorded(viewer))
    tip = stick["/meshcat/robot/links/tip"][:3, 3]
    np.testing.assert_allclose(tip, [0.8, 0, 0], atol=1e-12)
    last = stick["/meshcat/robot/sticks/2"]
    np.testing.assert_allclose(last @ [0, 0, 1, 1], [*tip, 1], atol=1e-12)


def test_display_updates_transforms_only(puma, monkeypatch):
    with Viewer(puma) as viewer:
        sent: list[bytes] = []
        real_send = viewer._server.send
        monkeypatch.setattr(viewer._server, "send", lambda data: (sent.append(data), real_send(data)))
        q = np.array([0.1, 0.2, -0.3, 0.4, 0.5, -0.6])
        viewer.display(q)
        import io

        stream = io.BytesIO(b"".join(sent))
        kinds = []
        while (frame := read_frame(stream)) is not None:
            kinds.append(frame[0])
            command = umsgpack.unpackb(frame[3])
            assert command["type"] == frame[0]
        assert kinds == ["set_transform"] * len(puma.link_names)
        np.testing.assert_array_equal(viewer.q, q)


def test_ghosts_show_every_solution_in_distinct_colours(puma):
    qs = np.random.default_rng(3).uniform(puma.lower, puma.upper, size=(5, 6))
    solutions = IKSolutions(
        q=qs,
        labels=tuple(("lefty" if i % 2 else "righty", f"b{i}") for i in range(5)),
        singular=np.zeros(5, bool),
        within_limits=np.ones(5, bool),
        position_error=np.zeros(5),
        orientation_error=np.zeros(5),
        solver="test",
    )
    with Viewer(puma, serve=False) as viewer:
        colors = viewer.show_solutions(solutions, layout="side_by_side", spacing=1.5)
        commands = recorded(viewer)
    placed, objs, drawn = transforms(commands), objects(commands), leaves(commands)
    assert len(set(colors)) == 5
    for i, q in enumerate(qs):
        np.testing.assert_allclose(placed[f"/meshcat/solutions/{i}"][:3, 3], [0, 1.5 * (i + 1), 0])
        links = group_poses(commands, f"/meshcat/solutions/{i}/robot")
        for link in puma.link_names:
            if f"links/{link}" in links:  # links without shapes have no node in a ghost
                np.testing.assert_allclose(links[f"links/{link}"], puma.fk(q, link), atol=1e-12)
        assert {v.link for v in puma.visuals} == {n.removeprefix("links/") for n in links}
        ghost = [o for p, o in drawn.items() if p.startswith(f"/meshcat/solutions/{i}/robot/")]
        assert len(ghost) == len(puma.visuals)
        hexes = {o["material"]["color"] for o in ghost}
        assert len(hexes) == 1
        assert all(o["material"]["transparent"] and o["material"]["opacity"] < 1 for o in ghost)
        assert objs[f"/meshcat/solutions/{i}/label"]["object"]["type"] == "Sprite"
    all_hexes = {
        drawn[f"/meshcat/solutions/{i}/robot/links/link2/visual_0"]["material"]["color"] for i in range(5)
    }
    assert len(all_hexes) == 5


def test_showing_solutions_again_replaces_the_ghosts(puma):
    with Viewer(puma, serve=False) as viewer:
        viewer.show_solutions(np.zeros((4, 6)))
        viewer.show_solutions(np.ones((2, 6)), labels=["a", "b"])
        paths = objects(recorded(viewer))
    assert not any(p.startswith(("/meshcat/solutions/2", "/meshcat/solutions/3")) for p in paths)
    assert any(p.startswith("/meshcat/solutions/1/") for p in paths)


def test_show_solutions_rejects_bad_input(puma):
    with Viewer(puma, serve=False) as viewer:
        with pytest.raises(ShapeError):
            viewer.show_solutions(np.zeros((2, 5)))
        with pytest.raises(InputError, match="labels"):
            viewer.show_solutions(np.zeros((2, 6)), labels=["only one"])
        with pytest.raises(InputError, match="opacity"):
            viewer.show_solutions(np.zeros((2, 6)), opacity=0.0)
        with pytest.raises(OptionError):
            viewer.show_solutions(np.zeros((2, 6)), layout="grid")
        with pytest.raises(robokin.NonFiniteError):
            viewer.show_solutions(np.full((1, 6), np.nan))


def test_display_rejects_bad_joint_values(puma):
    with Viewer(puma, serve=False) as viewer:
        with pytest.raises(ShapeError):
            viewer.display(np.zeros(5))
        with pytest.raises(ShapeError):
            viewer.display(np.zeros((2, 6)))
        with pytest.raises(robokin.NonFiniteError):
            viewer.display([0, 0, np.inf, 0, 0, 0])


def test_target_and_path(puma):
    q = np.linspace([0, 0, 0, 0, 0, 0], [0.5, -0.4, 0.3, 0.2, 0.1, 0.0], 12)
    target = puma.fk(q[-1])
    with Viewer(puma, serve=False) as viewer:
        viewer.show_target(target)
        drawn = viewer.show_path(q)
        viewer.show_path(points=[[0, 0, 0], [1, 1, 1]], name="line")
        with pytest.raises(InputError, match="exactly one"):
            viewer.show_path()
        with pytest.raises(robokin.NotSE3Error):
            viewer.show_target(np.ones((4, 4)))
        commands = recorded(viewer)
    np.testing.assert_allclose(drawn, [puma.fk(qi)[:3, 3] for qi in q], atol=1e-12)
    np.testing.assert_allclose(transforms(commands)["/meshcat/targets/target"], target, atol=1e-12)
    assert objects(commands)["/meshcat/paths/path"]["object"]["type"] == "Line"
    assert "/meshcat/paths/line" in objects(commands)


def test_clear_and_visibility(puma):
    with Viewer(puma, serve=False) as viewer:
        viewer.show_target(np.eye(4))
        viewer.show_path(points=[[0, 0, 0], [1, 0, 0]])
        viewer.clear("targets")
        viewer.set_visible(False, "robot")
        commands = recorded(viewer)
        with pytest.raises(OptionError):
            viewer.clear("everything")
    assert not any(p.startswith("/meshcat/targets") for p in objects(commands))
    assert "/meshcat/paths/path" in objects(commands)
    assert {
        "type": "set_property",
        "path": "/meshcat/robot",
        "property": "visible",
        "value": False,
    } in commands


def test_animation_samples_the_forward_kinematics_of_every_frame(puma):
    q = np.linspace([0, 0, 0, 0, 0, 0], [1.0, -0.5, 0.4, 0.8, -0.6, 1.2], 25)
    with Viewer(puma, serve=False) as viewer:
        viewer.animate(q, fps=12.5, repetitions=2)
        commands = recorded(viewer)
        np.testing.assert_array_equal(viewer.q, q[-1])
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    assert animation["options"] == {"play": True, "repetitions": 2}
    clips = {a["path"]: a["clip"] for a in animation["animations"]}
    assert set(clips) == {f"/meshcat/robot/links/{n}" for n in puma.link_names}
    from scipy.spatial.transform import Rotation

    for link in puma.link_names:
        clip = clips[f"/meshcat/robot/links/{link}"]
        assert clip["fps"] == 12.5
        tracks = {t["name"]: t for t in clip["tracks"]}
        times = [k["time"] for k in tracks[".position"]["keys"]]
        assert times == list(range(len(q)))
        position = np.array([k["value"] for k in tracks[".position"]["keys"]])
        rotation = Rotation.from_quat([k["value"] for k in tracks[".quaternion"]["keys"]]).as_matrix()
        expected = puma.fk(q, link)
        np.testing.assert_allclose(position, expected[:, :3, 3], atol=1e-12)
        np.testing.assert_allclose(rotation, expected[:, :3, :3], atol=1e-9)


def test_animate_rejects_bad_arguments(puma):
    with Viewer(puma, serve=False) as viewer:
        with pytest.raises(ShapeError):
            viewer.animate(np.zeros((0, 6)))
        with pytest.raises(InputError, match="fps"):
            viewer.animate(np.zeros((3, 6)), fps=0)
        with pytest.raises(InputError, match="trace"):
            viewer.animate_trace(IKTrace(frame="body", steps=()))


def test_animate_trace_interpolates_between_iterates(puma):
    iterates = np.array([[0.0] * 6, [0.2, 0.1, 0, 0, 0, 0], [0.3, 0.15, 0.05, 0, 0, 0]])
    steps = tuple(IKStep(i, q, puma.fk(q), np.zeros(6), 0.0, 0.0) for i, q in enumerate(iterates))
    with Viewer(puma, serve=False) as viewer:
        viewer.animate_trace(IKTrace(frame="body", steps=steps), seconds_per_step=0.5, fps=10)
        commands = recorded(viewer)
    (animation,) = [c for c in commands if c["type"] == "set_animation"]
    clip = next(a["clip"] for a in animation["animations"] if a["path"].endswith("/tool0"))
    keys = next(t for t in clip["tracks"] if t["name"] == ".position")["keys"]
    assert len(keys) == 2 * 5 + 1
    np.testing.assert_allclose(keys[5]["value"], puma.fk(iterates[1])[:3, 3], atol=1e-12)
    np.testing.assert_allclose(
        keys[3]["value"], puma.fk(iterates[0] + 0.6 * (iterates[1] - iterates[0]))[:3, 3], atol=1e-12
    )
    path = objects(commands)["/meshcat/paths/iterations"]
    assert path["object"]["type"] == "Line"


def test_static_page_is_self_contained(puma, tmp_path):
    with Viewer(puma, serve=False) as viewer:
        viewer.show_target(np.eye(4))
        page = viewer.save_html(tmp_path / "scene.html").read_text(encoding="utf-8")
    assert "new MeshCat.Viewer" in page
    assert len(page) > 500_000  # the meshcat bundle (three.js included) is inlined
    assert not re.search(r"<script[^>]*\bsrc=", page)
    assert not re.search(r"<link[^>]*href=\"(?!data:)", page)
    assert "viewer.connect" not in page
    assert page.lower().count("</script") == page.lower().count("<script")


def test_notebook_display(puma):
    with Viewer(puma) as viewer:
        assert f'src="{viewer.url}"' in viewer._repr_html_()
        cell = viewer.jupyter_cell(height=300, static=True)
        assert "srcdoc=" in cell.data
        assert "300px" in cell.data
    with Viewer(puma, serve=False) as offline:
        assert "srcdoc=" in offline._repr_html_()
        with pytest.raises(ViewerError, match="serve=False"):
            offline.url  # noqa: B018


def test_meshcat_visualizer_commands_are_shown_and_recorded(puma):
    import meshcat.geometry as g

    with Viewer(puma, serve=False) as viewer:
        viewer.visualizer["extra/box"].set_object(g.Box([0.1, 0.2, 0.3]))
        viewer.visualizer["extra/box"].set_transform(np.diag([1.0, 1, 1, 1]))
        commands = recorded(viewer)
    assert objects(commands)["/meshcat/extra/box"]["geometries"][0]["type"] == "BoxGeometry"
    assert "/meshcat/extra/box" in transforms(commands)


def test_link_path_of_an_unknown_link_suggests_close_names(puma):
    with Viewer(puma, serve=False) as viewer, pytest.raises(robokin.UnknownNameError, match="link2"):
        viewer.link_path("link22")


def test_mesh_visuals_are_drawn(tmp_path):
    files = _mesh_files(tmp_path)
    screws = np.array([[0, 0, 1, 0, 0, 0]], float)
    links = {"link1": (1, np.eye(4))}
    visuals = [Visual("link1", "mesh", np.ones(3), np.eye(4), mesh=str(tmp_path / n)) for n in files]
    chain = Chain(
        screws,
        np.eye(4),
        joint_names=["j1"],
        joint_types=[JointType.REVOLUTE],
        lower=np.array([-1.0]),
        upper=np.array([1.0]),
        links=links,
        visuals=visuals,
    )
    with Viewer(chain, serve=False) as viewer:
        commands = recorded(viewer)
    meshes = [o for p, o in leaves(commands).items() if p.startswith("/meshcat/robot/links/link1/")]
    assert len(meshes) == 3
    # each mesh is a reference to a geometry sent once to the page's library, with its data
    library = {
        c["path"].rsplit("/", 1)[1]: c["object"]
        for c in commands
        if c["path"].startswith("/robokin/library/")
    }
    assert len(library) == 3
    for mesh in meshes:
        assert mesh["geometry"]["userData"] == {"robokinShared": True}
        stored = library[mesh["geometry"]["uuid"]]["geometries"][0]
        assert stored["type"] == "BufferGeometry"
        assert stored["data"]["attributes"]["position"]["array"]


# --------------------------------------------------------------------------- the server


def _non_loopback_ipv4() -> str | None:
    for addresses in psutil.net_if_addrs().values():
        for a in addresses:
            if a.family == socket.AF_INET and not a.address.startswith("127."):
                return a.address
    return None


def _connects(host: str, port: int) -> bool:
    try:
        with socket.create_connection((host, port), timeout=2):
            return True
    except OSError:
        return False


def test_server_listens_on_loopback_only_on_the_port_it_reports(puma):
    with Viewer(puma) as viewer:
        port = urlsplit(viewer.url).port
        assert urlsplit(viewer.url).hostname == "127.0.0.1"
        listening = [
            c for c in psutil.Process(viewer.server_pid).net_connections("inet") if c.status == "LISTEN"
        ]
        assert [(c.laddr.ip, c.laddr.port) for c in listening] == [("127.0.0.1", port)]
        page = urllib.request.urlopen(viewer.url, timeout=10).read().decode()
        assert "MeshCat.Viewer" in page


def test_server_is_unreachable_from_other_addresses(puma):
    address = _non_loopback_ipv4()
    if address is None:
        pytest.skip("this machine has no non-loopback IPv4 address to test from")
    with Viewer(puma) as viewer:
        port = urlsplit(viewer.url).port
        assert _connects("127.0.0.1", port)
        assert not _connects(address, port)
    with Viewer(puma, host="0.0.0.0") as shared:  # the control: asked for, it is reachable
        assert _connects(address, urlsplit(shared.url).port)


def test_requests_for_other_host_names_are_refused(puma):
    with Viewer(puma) as viewer:
        request = urllib.request.Request(viewer.url, headers={"Host": "attacker.example:80"})
        with pytest.raises(urllib.error.HTTPError) as info:
            urllib.request.urlopen(request, timeout=10)
        assert info.value.code == 403
        local = urllib.request.Request(viewer.url, headers={"Host": f"localhost:{urlsplit(viewer.url).port}"})
        assert urllib.request.urlopen(local, timeout=10).status == 200


def test_explicit_port(puma):
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    with Viewer(puma, port=port) as viewer:
        assert viewer.url.startswith(f"http://127.0.0.1:{port}/")
        assert urllib.request.urlopen(viewer.url, timeout=10).status == 200


def test_a_taken_port_is_reported(puma):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        with pytest.raises(ViewerError, match="did not start"):
            Viewer(puma, port=taken.getsockname()[1], startup_timeout=15)


def test_close_stops_the_server_and_later_calls_say_so(puma):
    viewer = Viewer(puma)
    pid = viewer.server_pid
    viewer.close()
    assert gone(pid)
    viewer.close()  # idempotent
    with pytest.raises(ViewerError, match="closed"):
        viewer.display(np.zeros(6))
    assert "new MeshCat.Viewer" in viewer.static_html()  # the record outlives the server


def test_with_block_and_garbage_collection_stop_the_server(puma):
    with Viewer(puma) as viewer:
        pid = viewer.server_pid
    assert gone(pid)
    viewer = Viewer(puma)
    pid = viewer.server_pid
    del viewer
    gc.collect()
    assert gone(pid)


def test_closing_through_the_meshcat_visualizer_stops_the_server(puma):
    viewer = Viewer(puma)
    pid = viewer.server_pid
    vis = viewer.visualizer
    assert vis.url() == viewer.url
    vis.close()  # meshcat 0.3.2's own Visualizer.close() raises; this one closes the viewer
    assert viewer.closed
    assert gone(pid)


def test_screenshot_without_a_browser_fails_fast(puma):
    with Viewer(puma) as viewer:
        start = time.monotonic()
        with pytest.raises(ViewerError, match="no browser"):
            viewer.screenshot(timeout=10)
        assert time.monotonic() - start < 5
        assert viewer.sync() == 0
        with pytest.raises(ViewerError, match="browser page"):
            viewer.wait_for_browser(timeout=0.2)


CHILD = """
import sys, time
import robokin.robots
from robokin.viz import Viewer
viewer = Viewer(robokin.robots.load("planar2r"))
print(viewer.server_pid, flush=True)
{ending}
"""


def test_interpreter_exit_stops_the_server():
    result = run_python(CHILD.format(ending="pass  # no close(): exit must clean up"))
    assert result.returncode == 0, result.stderr
    assert gone(int(result.stdout.split()[0]))


def test_a_killed_viewer_process_leaves_no_server():
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD.format(ending="time.sleep(120)")],
        stdout=subprocess.PIPE,
        text=True,
        env=dict(os.environ, PYTHONPATH=str(REPO)),
    )
    try:
        assert child.stdout is not None
        pid = int(child.stdout.readline())
        assert psutil.pid_exists(pid)
        child.kill()  # SIGKILL: no atexit, no finalizers
        child.wait(10)
        assert gone(pid), "the server outlived its viewer's process"
    finally:
        child.kill()
        child.wait()


def test_host_header_parsing_and_allowed_names():
    from robokin.viz._server_main import _allowed_hosts, _host_name

    assert _host_name("127.0.0.1:8000") == "127.0.0.1"
    assert _host_name("localhost") == "localhost"
    assert _host_name("[::1]:8000") == "::1"
    assert _host_name("evil.example:80") == "evil.example"
    assert _allowed_hosts("127.0.0.1") == frozenset({"127.0.0.1", "localhost", "::1"})
    assert _allowed_hosts("192.0.2.7") == frozenset({"192.0.2.7"})
    assert _allowed_hosts("0.0.0.0") is None  # shared on purpose: any name


def test_solution_labels_come_from_the_branches_and_note_special_cases(puma):
    solutions = IKSolutions(
        q=np.zeros((3, 6)),
        labels=(("lefty", "elbow-up"), ("righty",), ()),
        singular=np.array([False, True, False]),
        within_limits=np.array([True, True, False]),
        position_error=np.zeros(3),
        orientation_error=np.zeros(3),
        solver="test",
    )
    with Viewer(puma, serve=False) as viewer:
        _, texts = viewer._solutions(solutions, None)
        _, plain = viewer._solutions(np.zeros((2, 6)), None)
    assert texts == ["0: lefty, elbow-up", "1: righty, singular", "2: outside limits"]
    assert plain == ["0", "1"]


def test_ghost_labels_travel_as_text_and_colour_without_images(puma):
    with Viewer(puma, serve=False) as viewer:
        colors = viewer.show_solutions(np.zeros((2, 6)), labels=["0: lefty", "1: righty"])
        drawn = objects(recorded(viewer))
    for i, text in enumerate(["0: lefty", "1: righty"]):
        label = drawn[f"/meshcat/solutions/{i}/label"]
        assert "images" not in label  # the page draws the text: nothing to decode
        assert "textures" not in label
        assert label["object"]["userData"]["robokinLabel"] == {
            "text": text,
            "color": "#" + "".join(f"{round(255 * c):02x}" for c in colors[i][:3]),
        }
        height = LABEL_HEIGHT * viewer.size
        diagonal = np.reshape(label["object"]["matrix"], (4, 4)).diagonal()
        np.testing.assert_allclose(diagonal, [height, height, 1, 1])


def test_frames_option_draws_a_triad_on_every_link(puma):
    with Viewer(puma, serve=False, frames=True) as viewer:
        drawn = leaves(recorded(viewer))
    for link in puma.link_names:
        triad = drawn[f"{viewer.link_path(link)}/frame"]
        assert triad["object"]["type"] == "LineSegments"
    with Viewer(puma, serve=False) as plain:
        assert not any(p.endswith("/frame") for p in leaves(recorded(plain)))


def test_the_page_lives_under_a_secret_path(puma):
    with Viewer(puma) as viewer, Viewer(puma) as other:
        parts = urlsplit(viewer.url)
        token = parts.path.strip("/")
        assert len(token) >= 20
        assert token != urlsplit(other.url).path.strip("/")
        for path in ("/", "/meshcat.min.js", "/websocket", f"/{token[:-1]}/"):
            with pytest.raises(urllib.error.HTTPError) as info:
                urllib.request.urlopen(f"http://127.0.0.1:{parts.port}{path}", timeout=10)
            assert info.value.code == 404, path
        script = urllib.request.urlopen(viewer.url + "meshcat.min.js", timeout=10)
        assert script.headers["Content-Type"].startswith("text/javascript")
        assert token not in " ".join(psutil.Process(viewer.server_pid).cmdline())


def test_display_after_an_animation_removes_it(puma, monkeypatch):
    with Viewer(puma) as viewer:
        viewer.animate(np.zeros((4, 6)), fps=4)
        (animation,) = [c for c in recorded(viewer) if c["type"] == "set_animation"]
        assert len(animation["animations"]) == len(puma.link_names)
        sent: list[bytes] = []
        real_send = viewer._server.send
        monkeypatch.setattr(viewer._server, "send", lambda data: (sent.append(data), real_send(data)))
        viewer.display(np.ones(6))
        viewer.display(np.zeros(6))
        (cleared,) = [c for c in recorded(viewer) if c["type"] == "set_animation"]
        assert cleared["animations"] == []
    import io

    stream = io.BytesIO(b"".join(sent))
    kinds = []
    while (frame := read_frame(stream)) is not None:
        kinds.append(frame[0])
    n = len(puma.link_names)
    assert kinds == ["set_transform"] * n + ["set_animation"] + ["set_transform"] * n  # cleared once
