# ruff: noqa: E402  (the optional-dependency check must run before the viewer imports)
"""The viewer in a real browser (headless Chromium through Selenium, see ``tests/browser.py``).

What the page holds is read from meshcat's own scene tree (``window.viewer.scene_tree``), walked
through ``children`` only (its ``find()`` would create missing nodes), and compared with
yourdfpy's transforms of the bundled URDF, with the product of exponentials of the screws, and
with what the page draws (pixels of ``viewer.capture_image()``). One browser serves the module.
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
import yourdfpy
from browser import chromium, png_pixels, require_viz_extra, server_processes, severe_console_entries

require_viz_extra()  # before anything that needs the viz extra

import robokin.robots
from robokin import Chain, se3_exp
from robokin.viz import Viewer
from tests.reference import UR5_HOME, UR5_SPACE

Q0 = np.array([0.4, -0.6, 0.5, 0.3, 0.7, -0.2])
Q1 = np.array([-0.8, 0.3, -0.9, -0.5, 0.4, 1.1])

JS_FIND = """
window.robokinFind = function (path) {
  var node = viewer.scene_tree;
  var parts = path.split("/").filter(function (p) { return p.length > 0; });
  for (var i = 0; i < parts.length; i++) {
    node = node.children[parts[i]];
    if (node === undefined) { return null; }
  }
  return node;
};
// The three.js object at a path: scene-tree nodes first, then (inside a node's <object>, which
// may be a group of a link's shapes or a whole ghost) children by name; names may hold "/".
// A path that ends at a scene-tree node gives that node's group, or with own=true its <object>.
window.robokinObject = function (path, own) {
  var node = viewer.scene_tree;
  var parts = path.split("/").filter(function (p) { return p.length > 0; });
  var i = 0;
  while (i < parts.length && node.children[parts[i]] !== undefined) { node = node.children[parts[i]]; i++; }
  if (i === parts.length && !own) { return node.object; }
  var holder = node.children["<object>"];
  var obj = holder === undefined ? null : holder.object;
  while (obj !== null && i < parts.length) {
    var found = null;
    for (var k = parts.length; k > i && found === null; k--) {
      var name = parts.slice(i, k).join("/");
      for (var c = 0; c < obj.children.length; c++) {
        if (obj.children[c].name === name) { found = obj.children[c]; i = k; break; }
      }
    }
    obj = found;
  }
  return obj;
};
window.robokinMatrices = function (paths) {
  var out = {};
  paths.forEach(function (p) {
    var object = robokinObject(p, false);
    if (object === null) { out[p] = null; return; }
    object.updateMatrix();
    out[p] = Array.from(object.matrix.elements);
  });
  return out;
};
window.robokinMaterials = function (paths) {
  var out = {};
  paths.forEach(function (p) {
    var object = robokinObject(p, true);
    if (object === null || !object.material) { out[p] = null; return; }
    var node = {object: object};
    var m = node.object.material;
    out[p] = {type: node.object.type, color: m.color ? m.color.getHex() : null,
              opacity: m.opacity, transparent: m.transparent};
  });
  return out;
};
window.robokinTree = function () {
  var out = {};
  function walk(node, prefix) {
    Object.keys(node.children).forEach(function (name) {
      var child = node.children[name];
      var path = prefix + "/" + name;
      child.object.updateMatrix();
      var m = child.object.material;
      out[path] = {matrix: Array.from(child.object.matrix.elements), type: child.object.type,
                   color: (m && m.color) ? m.color.getHex() : null};
      walk(child, path);
    });
  }
  walk(robokinFind("/meshcat"), "/meshcat");
  return out;
};
"""


def matrix(elements: list[float]) -> np.ndarray:
    return np.array(elements, dtype=float).reshape(4, 4).T  # three.js stores column-major


def eventually(check: Callable[[], Any], timeout: float = 15.0) -> Any:
    """Call ``check`` until it stops raising AssertionError (the page updates asynchronously)."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            return check()
        except AssertionError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.1)


def load_page(driver: Any, url: str) -> None:
    driver.get(url)
    driver.execute_script(JS_FIND)


@pytest.fixture(scope="module")
def driver():
    with chromium() as d:
        yield d
    gc.collect()
    alive = server_processes()
    assert not alive, f"viewer servers still running after the browser tests: {[p.pid for p in alive]}"


@pytest.fixture(scope="module")
def puma() -> Chain:
    return robokin.robots.load("puma560")


@pytest.fixture(scope="module")
def urdf() -> yourdfpy.URDF:
    return yourdfpy.URDF.load(str(robokin.robots.path("puma560")))


@pytest.fixture(scope="module")
def viewer(driver, puma):
    with Viewer(puma, Q0) as v:
        load_page(driver, v.url)
        v.wait_for_browser(30)
        yield v


def reference(urdf: yourdfpy.URDF, chain: Chain, q: np.ndarray) -> dict[str, np.ndarray]:
    urdf.update_cfg(dict(zip(chain.joint_names, q, strict=False)))
    return {link: urdf.get_transform(frame_to=link, frame_from=chain.base_link) for link in chain.link_names}


def link_matrices(driver: Any, viewer: Viewer, chain: Chain) -> dict[str, np.ndarray]:
    paths = [viewer.link_path(link) for link in chain.link_names]
    found = driver.execute_script("return robokinMatrices(arguments[0]);", paths)
    missing = [p for p in paths if found[p] is None]
    assert not missing, f"links missing from the scene: {missing}"
    return {link: matrix(found[viewer.link_path(link)]) for link in chain.link_names}


def test_every_link_is_in_the_scene_where_yourdfpy_puts_it(driver, viewer, puma, urdf):
    expected = reference(urdf, puma, Q0)

    def check() -> None:
        placed = link_matrices(driver, viewer, puma)
        for link in puma.link_names:
            np.testing.assert_allclose(placed[link], expected[link], atol=1e-9, err_msg=link)

    eventually(check)
    shapes = [f"{viewer.link_path(v.link)}/visual_{i}" for v, i in _visual_indices(puma)]
    materials = driver.execute_script("return robokinMaterials(arguments[0]);", shapes)
    for (visual, _), path in zip(_visual_indices(puma), shapes, strict=False):
        assert materials[path] is not None, path
        assert materials[path]["type"] == "Mesh"
        assert materials[path]["color"] == _hex(visual.rgba), path
    assert severe_console_entries(driver) == []


def _visual_indices(chain: Chain) -> list[tuple[Any, int]]:
    counts: dict[str, int] = {}
    out = []
    for visual in chain.visuals:
        out.append((visual, counts.get(visual.link, 0)))
        counts[visual.link] = counts.get(visual.link, 0) + 1
    return out


def _hex(rgba: Any) -> int:
    r, g, b = (round(255 * c) for c in rgba[:3])
    return (r << 16) | (g << 8) | b


def test_updating_q_moves_the_links(driver, viewer, puma, urdf):
    before = link_matrices(driver, viewer, puma)
    viewer.display(Q1)
    expected = reference(urdf, puma, Q1)

    def check() -> None:
        placed = link_matrices(driver, viewer, puma)
        for link in puma.link_names:
            np.testing.assert_allclose(placed[link], expected[link], atol=1e-9, err_msg=link)

    eventually(check)
    moved = [link for link in puma.link_names if not np.allclose(before[link], expected[link], atol=1e-6)]
    assert len(moved) >= puma.dof  # every link after the first joint
    viewer.display(Q0)


def test_ghosts_of_all_ik_solutions_exist_in_distinct_colours(driver, viewer, puma, urdf):
    target = puma.fk(Q0)
    solutions = puma.ik_all(target)
    k = len(solutions)
    assert k >= 2
    colors = viewer.show_solutions(solutions)
    drawn = list(dict.fromkeys(v.link for v in puma.visuals))  # a ghost holds the links with shapes
    ghost_links = {i: [f"{viewer.solution_path(i)}/robot/links/{link}" for link in drawn] for i in range(k)}

    def check() -> None:
        every = [path for paths in ghost_links.values() for path in paths]
        found = driver.execute_script("return robokinMatrices(arguments[0]);", every)
        for i, q in enumerate(solutions.q):
            expected = reference(urdf, puma, q)
            for link, path in zip(drawn, ghost_links[i], strict=True):
                assert found[path] is not None, path
                np.testing.assert_allclose(matrix(found[path]), expected[link], atol=1e-9, err_msg=path)
            np.testing.assert_allclose(puma.fk(q), target, atol=1e-6)  # each ghost solves the target

    eventually(check)
    hexes = []
    for i in range(k):
        shapes = [
            f"{viewer.solution_path(i)}/robot/links/{v.link}/visual_{n}" for v, n in _visual_indices(puma)
        ]
        materials = driver.execute_script("return robokinMaterials(arguments[0]);", shapes)
        assert all(materials[s] is not None for s in shapes)
        ghost = {materials[s]["color"] for s in shapes}
        assert ghost == {_hex(colors[i])}
        assert all(materials[s]["transparent"] and materials[s]["opacity"] < 1 for s in shapes)
        hexes.append(ghost.pop())
        label = driver.execute_script(
            "return robokinMaterials(arguments[0]);", [f"{viewer.solution_path(i)}/label"]
        )
        assert label[f"{viewer.solution_path(i)}/label"]["type"] == "Sprite"
    assert len(set(hexes)) == k
    assert not driver.execute_script("return robokinFind(arguments[0]) !== null;", viewer.solution_path(k))
    assert severe_console_entries(driver) == []
    viewer.clear("solutions")


JS_VISIBLE_PIXELS = """
// For each object: a pixel whose 3x3 neighbourhood shows that object in front of all others
// (checked by casting a ray through each of the nine pixel centres).
var THREE = MeshCat.THREE;
var canvas = viewer.renderer.domElement;
var w = canvas.width, h = canvas.height;
viewer.render();
var raycaster = new THREE.Raycaster();
function front(px, py) {
  raycaster.setFromCamera(new THREE.Vector2((px + 0.5) / w * 2 - 1, 1 - (py + 0.5) / h * 2), viewer.camera);
  var hits = raycaster.intersectObject(viewer.scene, true).filter(function (x) {
    return x.object.type === "Mesh" && x.object.visible;
  });
  return hits.length > 0 ? hits[0].object : null;
}
var out = [];
arguments[0].forEach(function (path) {
  var object = robokinObject(path, true);
  if (object === null) { return; }
  object.geometry.computeBoundingBox();
  var box = object.geometry.boundingBox;
  var fractions = [0.5, 0.3, 0.7];
  for (var i = 0; i < 27; i++) {
    var f = [fractions[i % 3], fractions[Math.floor(i / 3) % 3], fractions[Math.floor(i / 9)]];
    var p = new THREE.Vector3(
      box.min.x + f[0] * (box.max.x - box.min.x),
      box.min.y + f[1] * (box.max.y - box.min.y),
      box.min.z + f[2] * (box.max.z - box.min.z));
    object.localToWorld(p);
    var ndc = p.project(viewer.camera);
    var px = Math.floor((ndc.x + 1) / 2 * w), py = Math.floor((1 - ndc.y) / 2 * h);
    if (px < 2 || py < 2 || px > w - 3 || py > h - 3) { continue; }
    var all = true;
    for (var dx = -1; dx <= 1 && all; dx++) {
      for (var dy = -1; dy <= 1 && all; dy++) { all = front(px + dx, py + dy) === object; }
    }
    if (all) { out.push([path, px, py]); return; }
  }
});
return out;
"""


def chroma(pixels: np.ndarray) -> np.ndarray:
    rgb = pixels[..., :3].astype(float)
    return rgb / np.maximum(rgb.sum(axis=-1, keepdims=True), 1.0)


def test_the_image_has_the_robot_colours_where_its_parts_are(driver, viewer, puma):
    viewer.display(Q0)
    viewer.sync()
    eventually(
        lambda: np.testing.assert_allclose(
            link_matrices(driver, viewer, puma)["tool0"], puma.fk(Q0), atol=1e-9
        )
    )
    # the floor grid's grey lines behind a grey part would look like the part: hide the grid
    driver.execute_script("viewer.set_property(['Grid'], 'visible', false);")
    bright = [(v, k) for v, k in _visual_indices(puma) if max(v.rgba[:3]) >= 0.5]
    paths = {f"{viewer.link_path(v.link)}/visual_{k}": v.rgba for v, k in bright}
    visible = driver.execute_script(JS_VISIBLE_PIXELS, list(paths))
    assert len({tuple(np.round(paths[p][:3], 3)) for p, _, _ in visible}) >= 2, visible
    image = png_pixels(driver.execute_script("return viewer.capture_image();"))
    viewer.set_visible(False, "robot")
    viewer.sync()
    time.sleep(0.5)
    background = png_pixels(driver.execute_script("return viewer.capture_image();"))
    viewer.set_visible(True, "robot")
    driver.execute_script("viewer.set_property(['Grid'], 'visible', true);")
    for path, c, r in visible:
        expected = chroma(np.array(paths[path][:3]) * 255)
        window = image[r - 1 : r + 2, c - 1 : c + 2]
        behind = background[r - 1 : r + 2, c - 1 : c + 2]
        near = np.linalg.norm(chroma(window) - expected, axis=-1)
        assert np.median(near) < 0.03, (path, window[1, 1], paths[path])
        assert np.median(np.linalg.norm(chroma(behind) - expected, axis=-1)) > 0.06, path
        assert np.abs(window.astype(int) - behind.astype(int)).max() > 30, path


def test_screenshot_through_the_server(viewer):
    pixels = png_pixels(viewer.screenshot())
    assert pixels.shape[0] > 100
    assert pixels.shape[1] > 100
    assert pixels[..., :3].std() > 5  # a scene, not a blank canvas


def test_animation_plays_in_the_page_with_the_sampled_poses(driver, viewer, puma):
    trajectory = np.linspace(Q0, Q1, 21)
    viewer.animate(trajectory, fps=10.0, play=False)

    def loaded() -> None:
        count = driver.execute_script("return viewer.animator.actions.length;")
        assert count == len(puma.link_names)

    eventually(loaded)
    assert driver.execute_script("return viewer.animator.duration;") == pytest.approx(2.0)
    _check_seek(driver, viewer, puma, trajectory, fps=10.0)


def _check_seek(driver: Any, viewer: Viewer, puma: Chain, trajectory: np.ndarray, fps: float) -> None:
    for i in (0, 7, 20):
        driver.execute_script(
            "viewer.animator.play(); viewer.animator.pause(); viewer.animator.seek(arguments[0]);", i / fps
        )
        placed = link_matrices(driver, viewer, puma)
        for link in ("link3", "tool0"):
            np.testing.assert_allclose(
                placed[link], puma.fk(trajectory[i], link), atol=1e-6, err_msg=(i, link)
            )


def test_newton_iterations_play_in_the_page(driver, viewer, puma):
    target = puma.fk(Q0)
    result = puma.ik(target, Q0 + 0.3, solver="newton", trace=True)
    assert result.success
    assert result.trace is not None
    iterates = np.array([step.q for step in result.trace.steps])
    assert len(iterates) >= 3
    viewer.animate_trace(result, seconds_per_step=0.5, fps=10.0)

    def loaded() -> None:
        duration = driver.execute_script("return viewer.animator.duration;")
        assert duration == pytest.approx(0.5 * (len(iterates) - 1))
        line = driver.execute_script("return robokinMaterials(arguments[0]);", ["/meshcat/paths/iterations"])
        assert line["/meshcat/paths/iterations"]["type"] == "Line"

    eventually(loaded)
    for i, q in enumerate(iterates):
        driver.execute_script(
            "viewer.animator.play(); viewer.animator.pause(); viewer.animator.seek(arguments[0]);", 0.5 * i
        )
        placed = link_matrices(driver, viewer, puma)
        np.testing.assert_allclose(placed["tool0"], puma.fk(q), atol=1e-6, err_msg=f"iterate {i}")
    np.testing.assert_allclose(placed["tool0"], puma.fk(result.q), atol=1e-6)  # ends at the answer
    viewer.clear("paths")


def test_saved_html_renders_the_same_scene_from_a_file(driver, viewer, puma, tmp_path):
    viewer.clear()
    viewer.display(Q1)
    viewer.show_solutions(np.stack([Q0, Q1]), layout="side_by_side")
    viewer.show_target(puma.fk(Q0))
    viewer.show_path(np.linspace(Q0, Q1, 15))
    viewer.sync()
    live: dict[str, Any] = {}

    def settled() -> None:
        live.clear()
        live.update(driver.execute_script("return robokinTree();"))
        assert f"{viewer.solution_path(1)}/label/<object>" in live
        np.testing.assert_allclose(matrix(live[viewer.link_path("tool0")]["matrix"]), puma.fk(Q1), atol=1e-9)

    eventually(settled)
    time.sleep(0.5)  # label textures load asynchronously
    live_image = png_pixels(driver.execute_script("return viewer.capture_image();"))
    page = viewer.save_html(tmp_path / "scene.html")
    live_tab = driver.current_window_handle
    driver.switch_to.new_window("tab")
    try:
        load_page(driver, page.as_uri())
        static = driver.execute_script("return robokinTree();")
        assert set(static) == set(live)
        for path, node in live.items():
            assert static[path]["type"] == node["type"], path
            assert static[path]["color"] == node["color"], path
            np.testing.assert_allclose(static[path]["matrix"], node["matrix"], atol=1e-9, err_msg=path)
        time.sleep(0.5)
        static_image = png_pixels(driver.execute_script("return viewer.capture_image();"))
        assert static_image.shape == live_image.shape
        differs = np.abs(static_image.astype(int) - live_image.astype(int)).max(axis=-1) > 40
        assert differs.mean() < 0.01
        assert severe_console_entries(driver) == []
    finally:
        driver.close()
        driver.switch_to.window(live_tab)


def test_saved_animation_plays_from_a_file(driver, viewer, puma, tmp_path):
    trajectory = np.linspace(Q1, Q0, 11)
    viewer.animate(trajectory, fps=5.0)
    page = viewer.save_html(tmp_path / "motion.html")
    live_tab = driver.current_window_handle
    driver.switch_to.new_window("tab")
    try:
        load_page(driver, page.as_uri())
        assert driver.execute_script("return viewer.animator.actions.length;") == len(puma.link_names)
        assert driver.execute_script("return viewer.animator.duration;") == pytest.approx(2.0)
        for i in (0, 4, 10):
            driver.execute_script("viewer.animator.pause(); viewer.animator.seek(arguments[0]);", i / 5.0)
            placed = link_matrices(driver, viewer, puma)
            np.testing.assert_allclose(placed["tool0"], puma.fk(trajectory[i]), atol=1e-6)
        assert severe_console_entries(driver) == []
    finally:
        driver.close()
        driver.switch_to.window(live_tab)


def test_a_screw_chain_is_drawn_as_sticks_and_joints(driver):
    screws, home = UR5_SPACE, UR5_HOME  # MR Example 4.5
    chain = Chain.from_screws(screws, home)
    q = np.array([0.5, -0.7, 0.9, -0.4, 0.6, 0.3])
    tip = np.eye(4)
    for s, qi in zip(screws, q, strict=False):
        tip = tip @ se3_exp(s * qi)
    tip = tip @ home
    tab = driver.current_window_handle
    driver.switch_to.new_window("tab")
    try:
        with Viewer(chain, q) as sticks:
            load_page(driver, sticks.url)
            sticks.wait_for_browser(30)
            paths = [f"/meshcat/robot/joints/joint{k}" for k in range(1, 7)] + ["/meshcat/robot/links/tip"]
            paths += [f"/meshcat/robot/sticks/{i}" for i in range(7)]

            def check() -> dict[str, Any]:
                found = driver.execute_script("return robokinMatrices(arguments[0]);", paths)
                assert all(found[p] is not None for p in paths), found
                np.testing.assert_allclose(matrix(found["/meshcat/robot/links/tip"]), tip, atol=1e-9)
                return found

            found = eventually(check)
            origins = [np.zeros(3)] + [matrix(found[p])[:3, 3] for p in paths[:7]]
            for i in range(7):
                stick = matrix(found[f"/meshcat/robot/sticks/{i}"])
                np.testing.assert_allclose(stick @ [0, 0, 1, 1], [*origins[i + 1], 1], atol=1e-6)
            orange = chroma(np.array([0.93, 0.55, 0.13]) * 255)

            def orange_pixels() -> int:
                pixels = png_pixels(sticks.screenshot())
                return int((np.linalg.norm(chroma(pixels) - orange, axis=-1) < 0.03).sum())

            drawn = orange_pixels()
            sticks.set_visible(False)
            sticks.sync()
            time.sleep(0.3)
            assert drawn > 50
            assert orange_pixels() < drawn / 10  # those pixels were the sticks
            assert severe_console_entries(driver) == []
    finally:
        driver.close()
        driver.switch_to.window(tab)


def test_no_errors_in_the_browser_console(driver, viewer):
    load_page(driver, viewer.url)
    viewer.wait_for_browser(30)
    time.sleep(0.5)
    assert severe_console_entries(driver) == []
