# ruff: noqa: E402  (the optional-dependency check must run before the viewer imports)
"""Real scenes in a real browser: shared meshes, stand-ins and legend, the camera, drawings (pixels).

Saved pages are opened from ``file://`` in headless Chromium (see ``tests/browser.py``); what they
draw is read from ``viewer.capture_image()`` and from the page's hook (``viewer.robokinLibrary``,
the legend's DOM).
"""

from __future__ import annotations

import gc
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from browser import chromium, png_pixels, require_viz_extra, server_processes, severe_console_entries

require_viz_extra()

import robokin.robots
from robokin import Chain
from robokin.errors import MeshWarning
from robokin.viz import StandInWarning, Viewer
from robokin.viz._rig import STAND_IN_RGBA
from tests.third_party import erd_arm, erd_package_dirs, erd_path

pytestmark = [pytest.mark.browser, pytest.mark.viz]

MISSING = Path(__file__).parent / "fixtures" / "viz" / "missing_meshes.urdf"


@pytest.fixture(scope="module")
def driver():
    with chromium() as d:
        d.set_page_load_timeout(180)
        d.set_script_timeout(120)
        yield d
    gc.collect()
    assert not server_processes()


def open_page(driver: Any, path: Path) -> np.ndarray:
    """Load a saved page, let it draw, and return its pixels."""
    driver.get(path.as_uri())
    time.sleep(0.3)
    return png_pixels(driver.execute_script("return viewer.capture_image();"))


def background_mask(pixels: np.ndarray, empty: np.ndarray) -> np.ndarray:
    """Pixels that differ from the empty scene's (where something is drawn)."""
    return np.abs(pixels[..., :3].astype(int) - empty[..., :3].astype(int)).max(axis=-1) > 25


def chroma(pixels: np.ndarray) -> np.ndarray:
    rgb = pixels[..., :3].astype(float)
    return rgb / np.maximum(rgb.sum(axis=-1, keepdims=True), 1.0)


def test_the_robot_fills_a_sensible_share_and_two_cameras_differ(driver, tmp_path):
    puma = robokin.robots.load("puma560")
    with Viewer(puma, serve=False) as viewer:
        viewer.save_html(tmp_path / "fit.html")
        opening = viewer.camera
        viewer.set_visible(False)
        viewer.save_html(tmp_path / "empty.html")
        viewer.set_visible(True)
        viewer.look_at(direction=[0.0, -1.0, 0.2], distance=0.6 * np.linalg.norm(np.subtract(*viewer.camera)))
        viewer.save_html(tmp_path / "near.html")
    fit = open_page(driver, tmp_path / "fit.html")
    position, target, _ = camera_in_base_frame(driver)
    np.testing.assert_allclose(position, opening[0], atol=1e-9)
    np.testing.assert_allclose(target, opening[1], atol=1e-9)
    empty = open_page(driver, tmp_path / "empty.html")
    near = open_page(driver, tmp_path / "near.html")
    share = background_mask(fit, empty).mean()
    assert 0.005 < share < 0.6, share  # a slender arm covers few pixels, but not none
    rows, cols = np.nonzero(background_mask(fit, empty))
    # it stands tall in the frame (at least a quarter of its height), in the middle, not cut off
    assert (rows.max() - rows.min()) / fit.shape[0] > 0.25
    assert rows.min() > 0
    assert rows.max() < fit.shape[0] - 1
    assert 0.2 < cols.mean() / fit.shape[1] < 0.8
    assert 0.15 < rows.mean() / fit.shape[0] < 0.85
    assert background_mask(near, empty).mean() > share  # closer: bigger
    assert np.abs(near.astype(int) - fit.astype(int)).max(axis=-1).mean() > 5
    assert severe_console_entries(driver) == []


def test_the_saved_camera_is_the_one_set(driver, tmp_path):
    puma = robokin.robots.load("puma560")
    with Viewer(puma, serve=False) as viewer:
        viewer.set_camera([1.5, -1.0, 0.8], [0.1, 0.0, 0.4])
        viewer.save_html(tmp_path / "camera.html")
    driver.get((tmp_path / "camera.html").as_uri())
    position, target, forward = camera_in_base_frame(driver)
    np.testing.assert_allclose(position, [1.5, -1.0, 0.8], atol=1e-9)
    np.testing.assert_allclose(target, [0.1, 0.0, 0.4], atol=1e-9)
    np.testing.assert_allclose(forward, _unit(np.subtract([0.1, 0.0, 0.4], [1.5, -1.0, 0.8])), atol=1e-6)
    up = driver.execute_script(
        "var q = viewer.camera.getWorldQuaternion(new MeshCat.THREE.Quaternion());"
        "var u = new MeshCat.THREE.Vector3(0, 1, 0).applyQuaternion(q);"
        "return u.applyQuaternion(viewer.scene.quaternion.clone().invert()).toArray();"
    )
    assert up[2] > 0.5  # the base's z axis points up on screen


def _unit(v: np.ndarray) -> np.ndarray:
    return np.asarray(v, dtype=float) / np.linalg.norm(v)


def camera_in_base_frame(driver: Any) -> np.ndarray:
    """Camera position, orbit target and viewing direction in the base frame, as the page has them."""
    return np.array(
        driver.execute_script(
            """
            var THREE = MeshCat.THREE;
            viewer.scene.updateMatrixWorld(true);
            var toBase = viewer.scene.quaternion.clone().invert();
            var p = new THREE.Vector3(); viewer.camera.getWorldPosition(p);
            var d = new THREE.Vector3(); viewer.camera.getWorldDirection(d);
            var t = viewer.controls.target.clone();  // three.js world frame, as the camera's
            return [viewer.scene.worldToLocal(p).toArray(), viewer.scene.worldToLocal(t).toArray(),
                    d.applyQuaternion(toBase).toArray()];
            """
        )
    )


def test_stand_ins_are_drawn_and_the_legend_names_them(driver, tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshWarning)
        chain = Chain.from_urdf(MISSING)
        viewer = Viewer(chain, serve=False)
        viewer.save_html(tmp_path / "standins.html")
        viewer.set_visible(False)
        viewer.save_html(tmp_path / "empty.html")
    with pytest.warns(StandInWarning):
        Viewer(chain, serve=False).close()
    pixels = open_page(driver, tmp_path / "standins.html")
    magenta = chroma(np.array(STAND_IN_RGBA[:3]) * 255)
    near = np.linalg.norm(chroma(pixels) - magenta, axis=-1) < 0.05
    empty = open_page(driver, tmp_path / "empty.html")
    assert near.sum() > 200, near.sum()
    assert (np.linalg.norm(chroma(empty) - magenta, axis=-1) < 0.05).sum() < near.sum() / 20
    driver.get((tmp_path / "standins.html").as_uri())
    lines = driver.execute_script(
        "return Array.from(document.querySelectorAll('#robokin-legend .robokin-legend-entry'))"
        ".map(function (e) { return e.textContent; });"
    )
    assert sum("stand-in" in line for line in lines) == 3
    assert any("package://absent_description/meshes/base.stl" in line for line in lines)
    assert severe_console_entries(driver) == []


def test_vendor_ur5_ghosts_share_one_copy_of_each_mesh_in_the_page(driver, tmp_path):
    arm = erd_arm("ur5")
    ur5 = Chain.from_urdf(erd_path(arm.urdf), arm.base, arm.tip, package_dirs=erd_package_dirs())
    rng = np.random.default_rng(8)
    with Viewer(ur5, serve=False, max_triangles=1500) as viewer:
        viewer.show_solutions(rng.uniform(-2.0, 2.0, size=(2, 6)))
        viewer.save_html(tmp_path / "ur5.html")
        meshes = sum(1 for _, _, shape in viewer._rig.shapes if shape.shared)
        triangles = sum(shape.geometry.triangles for _, _, shape in viewer._rig.shapes if shape.shared)
        reduced = len(viewer._rig.simplified)
    driver.get((tmp_path / "ur5.html").as_uri())
    counts = driver.execute_script(
        """
        var shared = new Set(), users = 0;
        viewer.scene.traverse(function (o) {
          if (o.isMesh && o.geometry.uuid in viewer.robokinLibrary) { shared.add(o.geometry); users++; }
        });
        viewer.render();
        var legend = Array.from(document.querySelectorAll('#robokin-legend .robokin-legend-entry'));
        return [Object.keys(viewer.robokinLibrary).length, shared.size, users,
                viewer.renderer.info.render.triangles,
                legend.filter(function (e) { return e.textContent.indexOf("simplified") >= 0; }).length];
        """
    )
    library, distinct, users, drawn, listed = counts
    assert library == distinct == meshes
    assert users == 3 * meshes  # robot and two ghosts draw the same geometry objects
    # the ghosts draw the simplified meshes too, and the legend states every reduction
    assert 0 < reduced == listed
    assert 3 * triangles <= drawn <= 3 * triangles + 100  # + background and label quads
    assert triangles <= 1500 * meshes
    assert severe_console_entries(driver) == []


def test_ellipsoid_voxels_segment_and_obstacle_are_drawn(driver, tmp_path):
    puma = robokin.robots.load("puma560")
    with Viewer(puma, serve=False) as viewer:
        viewer.set_visible(False)
        viewer.save_html(tmp_path / "empty.html")
        rng = np.random.default_rng(1)
        centers = rng.uniform([-0.6, 0.3, 0.0], [-0.2, 0.7, 0.4], size=(20_000, 3))
        viewer.show_voxels("reach", centers, 0.02, rng.uniform(0, 1, size=20_000), colormap="red_green")
        viewer.save_html(tmp_path / "voxels.html")
        viewer.clear("voxels")
        e = puma.ellipsoids(np.array([0.3, -0.5, 0.4, 0.2, 0.6, -0.1])).linear
        viewer.show_ellipsoid(
            "tip", e.center, e.axes, e.radii / e.radii.max() * 0.3, rgba=(0.1, 0.4, 1.0, 0.8)
        )
        viewer.save_html(tmp_path / "ellipsoid.html")
    empty = open_page(driver, tmp_path / "empty.html")
    for name in ("voxels", "ellipsoid"):
        pixels = open_page(driver, tmp_path / f"{name}.html")
        assert background_mask(pixels, empty).mean() > 0.01, name
        assert severe_console_entries(driver) == []
    lines = driver.execute_script("return document.getElementById('robokin-legend').textContent;")
    assert "reach" not in lines  # cleared with the voxels


def wait_for_first_frame(driver: Any, path: Path, timeout: float) -> float:
    """Load a saved page and wait for its first complete frame; seconds from navigation to it."""
    driver.get("about:blank")
    driver.get(path.as_uri())
    deadline = time.monotonic() + timeout
    while (drawn := driver.execute_script("return viewer.robokinDrawn;")) is None:
        assert time.monotonic() < deadline, f"{path.name}: no complete frame within {timeout} s"
        time.sleep(0.05)
    return float(drawn) / 1e3


def test_a_vendor_ur5_with_16_ghosts_draws_its_first_frame_within_30_s(driver, tmp_path):
    # A generous bound for a loaded shared machine (benchmarks/bench_viz.py measures it).
    arm = erd_arm("ur5")
    ur5 = Chain.from_urdf(erd_path(arm.urdf), arm.base, arm.tip, package_dirs=erd_package_dirs())
    with Viewer(ur5, serve=False) as viewer:
        viewer.show_solutions(np.random.default_rng(16).uniform(-2.0, 2.0, size=(16, 6)))
        viewer.save_html(tmp_path / "ur5_16.html")
    seconds = wait_for_first_frame(driver, tmp_path / "ur5_16.html", timeout=60.0)
    frames, triangles, shown = driver.execute_script(
        """
        var labels = 0;
        viewer.scene.traverse(function (o) { if (o.isSprite && o.material.map) { labels++; } });
        return [viewer.renderer.info.render.frame, viewer.renderer.info.render.triangles, labels];
        """
    )
    assert seconds <= 30.0, seconds
    assert frames == 1  # drawn once, with everything in place (labels included)
    assert shown == 16
    assert triangles > 17 * 90_000  # the robot and 16 ghosts at full detail
    assert severe_console_entries(driver) == []


def test_labels_are_drawn_in_their_ghosts_colours(driver, tmp_path):
    puma = robokin.robots.load("puma560")
    with Viewer(puma, serve=False) as viewer:
        viewer.set_visible(False)
        viewer.save_html(tmp_path / "empty.html")
        viewer.set_visible(True)
        colors = viewer.show_solutions(np.zeros((1, 6)), labels=["a label of some length"], opacity=0.05)
        viewer.set_visible(False, "robot")
        viewer.save_html(tmp_path / "label.html")
    wait_for_first_frame(driver, tmp_path / "label.html", timeout=60.0)
    pixels = png_pixels(driver.execute_script("return viewer.capture_image();"))
    empty = open_page(driver, tmp_path / "empty.html")
    text = np.linalg.norm(chroma(pixels) - chroma(np.array(colors[0][:3]) * 255), axis=-1) < 0.04
    text &= background_mask(pixels, empty)
    assert text.sum() > 100, text.sum()
    rows, cols = np.nonzero(text)
    assert np.ptp(cols) > 3 * np.ptp(rows)  # a line of text: wider than tall


def test_a_software_renderer_draws_without_multisampling(driver, tmp_path):
    puma = robokin.robots.load("puma560")
    with Viewer(puma, serve=False) as viewer:
        viewer.save_html(tmp_path / "puma.html")
    wait_for_first_frame(driver, tmp_path / "puma.html", timeout=60.0)
    renderer, antialias, canvases = driver.execute_script(
        "return [viewer.robokinRenderer, viewer.renderer.getContext().getContextAttributes().antialias,"
        " document.querySelectorAll('#meshcat-pane canvas').length];"
    )
    assert renderer["software"] == ("SwiftShader" in renderer["name"])
    assert antialias is not renderer["software"]
    assert canvases == 1  # the plain canvas replaced meshcat's
