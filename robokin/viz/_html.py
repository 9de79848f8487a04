"""The viewer's web pages: the live page its server sends, and self-contained static snapshots.

Both pages run :data:`HOOK` right after creating meshcat's viewer. It extends meshcat with four
things of robokin's own, all carried by ordinary meshcat commands on paths under ``/robokin``
(so they are recorded, replayed to late browsers and saved in static pages like the rest):

* **Shared geometry.** ``set_object`` at ``/robokin/library/<uuid>`` stores a geometry instead of
  drawing it; later objects whose geometry carries the same uuid and ``userData.robokinShared``
  use that one geometry (one copy in the page and on the GPU, however many ghosts draw it).
* **A legend.** ``set_property`` of ``"text"`` at ``/robokin/legend/<key>`` shows (or, with an
  empty value, removes) one line of an HTML legend in the top-left corner.
* **Labels.** A ``Sprite`` whose ``userData.robokinLabel`` is ``{"text": …, "color": "#rrggbb"}``
  gets the text drawn on a canvas (coloured, with a dark outline) as its texture, and is
  widened to fit the text (its scale gives the height).
* **A camera.** ``set_property`` of ``"view"`` at ``/robokin/camera`` with
  ``{"position": [x, y, z], "target": [x, y, z]}`` (base frame, z up) places the camera and the
  point it orbits around.

The hook also runs the page's drawing loop (meshcat's own is not started), so that a page
spends as few frames as possible before it shows the whole scene: in a browser without a GPU
(SwiftShader, llvmpipe: headless and remote machines) one frame of a robot with 16 ghosts costs
seconds, so frames that would be thrown away matter.

* **One first frame.** Nothing is drawn while objects whose textures are still loading (images
  decode asynchronously: e.g. objects drawn through ``Viewer.visualizer``) are missing from the
  scene, for at most :data:`LOAD_WAIT_MS`; the window's ``load`` event resizes the view only
  when its size changed. The first frame that shows everything sets ``viewer.robokinDrawn``
  (milliseconds since the navigation started, after the pixels exist).
* **No multisampling on a software rasteriser.** Multisampled antialiasing triples the cost
  of a frame there (it is free on a GPU), so on such a renderer the page draws with a plain
  WebGL context instead; ``viewer.robokinRenderer`` names the renderer and whether it is
  software.
"""

from __future__ import annotations

import base64
import functools
import html
import importlib.util
import json
import re
from collections.abc import Sequence
from pathlib import Path

__all__ = ["HOOK", "LOAD_WAIT_MS", "live_page", "meshcat_script", "static_page"]

#: Where the live page's script and websocket are served, relative to the page (see ``_server_main``).
SCRIPT_ROUTE = "meshcat.min.js"
WEBSOCKET_ROUTE = "websocket"

#: The longest the first frame waits for textures still loading [ms]; later frames never wait.
LOAD_WAIT_MS = 3000

#: Font size of the ghost labels' text in the page's canvas [px] (the sprite's size is in metres).
LABEL_PX = 44

#: Renderer names (WebGL ``RENDERER``) of software rasterisers, as a JavaScript regular expression.
SOFTWARE_RENDERERS = "swiftshader|llvmpipe|softpipe|software|mesa offscreen"

_PAGE = """<!DOCTYPE html>
<html>
<head>
<meta charset="utf-8">
<title>{title}</title>
<link rel="icon" href="data:,">
<style>
  body {{ margin: 0; }}
  #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
  #robokin-legend {{ position: absolute; left: 8px; top: 8px; max-width: 45vw; z-index: 10;
    font: 12px/1.35 sans-serif; color: #eee; background: rgba(20, 20, 28, 0.72);
    padding: 4px 8px; border-radius: 4px; pointer-events: none; white-space: pre-wrap; }}
  #robokin-legend:empty {{ display: none; }}
  .robokin-gradient {{ display: inline-block; width: 80px; height: 9px; margin: 0 4px; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="robokin-legend"></div>
{script}
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"), false);
{hook}
{body}
</script>
</body>
</html>
"""

HOOK = (
    """(function (viewer) {
  var THREE = MeshCat.THREE;
  var library = {};
  var legend = {};
  var loading = {};  // uuid of an object whose textures are loading → when its parsing began
  var setObject = viewer.set_object.bind(viewer);
  var fromJson = viewer.set_object_from_json.bind(viewer);
  var setProperty = viewer.set_property.bind(viewer);
  var deletePath = viewer.delete_path.bind(viewer);
  function keep(geometry) {
    geometry.dispose = function () {};  // shared: meshcat must not free it with one user
    library[geometry.uuid] = geometry;
  }
  function share(object) {
    object.traverse(function (o) {
      var g = o.geometry;
      if (g && g.userData && g.userData.robokinShared) {
        var kept = library[g.uuid];
        if (kept === undefined) { console.warn("robokin: geometry " + g.uuid + " was never sent"); return; }
        g.dispose();
        o.geometry = kept;
      }
    });
  }
  function drawLabels(object) {
    // Sprites carrying userData.robokinLabel get their text drawn here, and the width it needs.
    object.traverse(function (o) {
      var label = o.isSprite && o.userData ? o.userData.robokinLabel : undefined;
      if (!label) { return; }
      var canvas = document.createElement("canvas");
      var ctx = canvas.getContext("2d");
      var font = "bold " + LABEL_PX + "px sans-serif";
      ctx.font = font;
      var pad = LABEL_PX / 8;
      canvas.width = Math.ceil(ctx.measureText(label.text).width + 2 * pad);
      canvas.height = Math.ceil(1.2 * LABEL_PX + 2 * pad);
      ctx.font = font;  // resizing the canvas resets its state
      ctx.textBaseline = "middle";
      ctx.lineJoin = "round";
      ctx.lineWidth = LABEL_PX / 5;
      ctx.strokeStyle = "rgb(20, 20, 28)";
      ctx.fillStyle = label.color;
      ctx.strokeText(label.text, pad, canvas.height / 2);
      ctx.fillText(label.text, pad, canvas.height / 2);
      var texture = new THREE.CanvasTexture(canvas);
      texture.minFilter = THREE.LinearFilter;
      o.material.map = texture;
      o.material.needsUpdate = true;
      o.scale.x = o.scale.y * canvas.width / canvas.height;
    });
  }
  function drawLegend() {
    var box = document.getElementById("robokin-legend");
    if (!box) { return; }
    box.textContent = "";
    Object.keys(legend).sort().forEach(function (key) {
      var entry = legend[key];
      var line = document.createElement("div");
      line.className = "robokin-legend-entry";
      line.dataset.key = key;
      if (typeof entry === "string") {
        line.textContent = entry;
      } else {
        line.appendChild(document.createTextNode(entry.text));
        if (entry.gradient) {
          var bar = document.createElement("span");
          bar.className = "robokin-gradient";
          bar.style.background = "linear-gradient(to right, " + entry.gradient.join(", ") + ")";
          line.appendChild(document.createTextNode(" " + entry.low + " "));
          line.appendChild(bar);
          line.appendChild(document.createTextNode(" " + entry.high));
        }
      }
      box.appendChild(line);
    });
  }
  function placeCamera(view) {
    // meshcat turns its scene so that the base frame's z axis points up on screen, and turns
    // the camera's parent node back, so the camera and its orbit controls work in three.js's
    // y-up world frame, where a base-frame point (x, y, z) is (x, z, -y).
    var camera = viewer.camera;
    var p = view.position, t = view.target;
    camera.position.set(p[0], p[2], -p[1]);
    viewer.controls.target.set(t[0], t[2], -t[1]);
    var reach = camera.position.distanceTo(viewer.controls.target);
    camera.near = Math.max(1e-4, reach / 1000);
    camera.far = Math.max(100, reach * 100);
    camera.updateProjectionMatrix();
    viewer.controls.update();
    viewer.robokinView = view;
  }
  function plainRenderer() {
    // A software rasteriser pays for every multisample: draw with a context without them.
    var old = viewer.renderer;
    var gl = old.getContext();
    var info = gl.getExtension("WEBGL_debug_renderer_info");
    var name = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER));
    var software = new RegExp("SOFTWARE_RENDERERS", "i").test(name);
    viewer.robokinRenderer = {name: name, software: software};
    if (!software || !gl.getContextAttributes().antialias) { return; }
    var plain = new THREE.WebGLRenderer({antialias: false, alpha: true});
    plain.shadowMap.enabled = old.shadowMap.enabled;
    plain.shadowMap.type = old.shadowMap.type;
    plain.setPixelRatio(old.getPixelRatio());
    old.domElement.replaceWith(plain.domElement);
    old.dispose();
    old.forceContextLoss();
    viewer.renderer = plain;
    viewer.set_3d_pane_size();
  }
  function waiting() {
    var now = performance.now();
    return Object.keys(loading).some(function (uuid) { return now - loading[uuid] < LOAD_WAIT_MS; });
  }
  function draw() {
    requestAnimationFrame(draw);
    viewer.animator.update();
    if (!viewer.needs_render || (viewer.robokinDrawn === undefined && waiting())) { return; }
    viewer.render();
    if (viewer.robokinDrawn === undefined) {
      var gl = viewer.renderer.getContext();
      gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));  // waits for the pixels
      viewer.robokinDrawn = performance.now();
    }
  }
  viewer.set_object_from_json = function (path, json) {
    var images = json.images || [];
    if (json.object && images.some(function (i) { return typeof i.url === "string"; })) {
      loading[json.object.uuid] = performance.now();  // ObjectLoader calls back once they load
    }
    fromJson(path, json);
  };
  viewer.set_object = function (path, object) {
    delete loading[object.uuid];
    if (path[0] === "robokin") {
      if (path[1] === "library" && object.geometry) { keep(object.geometry); }
      return;
    }
    share(object);
    drawLabels(object);
    setObject(path, object);
  };
  viewer.set_property = function (path, property, value) {
    if (path[0] !== "robokin") { return setProperty(path, property, value); }
    if (path[1] === "legend" && property === "text") {
      var key = path.slice(2).join("/");
      if (value === "" || value === null) { delete legend[key]; } else { legend[key] = value; }
      drawLegend();
    } else if (path[1] === "camera" && property === "view") {
      placeCamera(value);
    }
  };
  viewer.delete_path = function (path) {
    if (path[0] !== "robokin") { return deletePath(path); }
    if (path[1] === "legend") {
      var prefix = path.slice(2).join("/");
      Object.keys(legend).forEach(function (key) {
        if (prefix === "" || key === prefix || key.indexOf(prefix + "/") === 0) { delete legend[key]; }
      });
      drawLegend();
    }
  };
  viewer.robokinLegend = legend;
  viewer.robokinLibrary = library;
  plainRenderer();
  window.onload = function () {
    // meshcat resizes (and so redraws) at load; only a size that changed needs it.
    var size = viewer.renderer.getSize(new THREE.Vector2());
    var pane = viewer.dom_element;
    if (size.x !== pane.offsetWidth || size.y !== window.innerHeight) { viewer.set_3d_pane_size(); }
  };
  requestAnimationFrame(draw);
})(viewer);""".replace("SOFTWARE_RENDERERS", SOFTWARE_RENDERERS)
    .replace("LOAD_WAIT_MS", str(LOAD_WAIT_MS))
    .replace("LABEL_PX", str(LABEL_PX))
)

_CONNECT = f"""var scheme = location.protocol === "https:" ? "wss://" : "ws://";
var folder = location.pathname.replace(/[^/]*$/, "");
viewer.connect(scheme + location.host + folder + "{WEBSOCKET_ROUTE}");"""

_REPLAY = """(function () {{
  var commands = {commands};
  for (var i = 0; i < commands.length; i++) {{
    var text = atob(commands[i]);
    var bytes = new Uint8Array(text.length);
    for (var j = 0; j < text.length; j++) {{ bytes[j] = text.charCodeAt(j); }}
    viewer.handle_command_bytearray(bytes);
  }}
}})();"""


@functools.cache
def _script_path() -> Path:
    # Located without importing meshcat, so that the server process need not import it.
    spec = importlib.util.find_spec("meshcat")
    if spec is None or not spec.submodule_search_locations:
        raise FileNotFoundError("the meshcat package is not installed")
    return Path(next(iter(spec.submodule_search_locations))) / "viewer" / "dist" / "main.min.js"


@functools.cache
def meshcat_script() -> str:
    """The meshcat viewer's JavaScript bundle (three.js included), as text."""
    return _script_path().read_text(encoding="utf-8")


def live_page(title: str) -> str:
    """The page a viewer's server sends: it loads the script and follows the websocket."""
    script = f'<script src="{SCRIPT_ROUTE}"></script>'
    return _PAGE.format(title=html.escape(title), script=script, hook=HOOK, body=_CONNECT)


def static_page(commands: Sequence[bytes], title: str) -> str:
    """A self-contained page that rebuilds a scene from its recorded commands, with no server.

    Args:
        commands: msgpack-encoded meshcat commands, in replay order.
        title: The page title.

    Returns:
        HTML with the viewer script and the commands inlined; it opens from ``file://``.
    """
    # "</script" inside the inlined code would end the script element early; "<\/" is the same
    # text to JavaScript wherever it can appear (strings, regular expressions, comments).
    code = re.sub(r"</(script)", r"<\\/\1", meshcat_script(), flags=re.IGNORECASE)
    script = "<script>\n" + code + "\n</script>"
    encoded = json.dumps([base64.b64encode(c).decode("ascii") for c in commands])
    body = _REPLAY.format(commands=encoded)
    return _PAGE.format(title=html.escape(title), script=script, hook=HOOK, body=body)
