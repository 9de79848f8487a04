"""The viewer's web pages: the live page its server sends, and self-contained static snapshots.

Both pages run :data:`HOOK` right after creating meshcat's viewer. It extends meshcat with three
things of robokin's own, all carried by ordinary meshcat commands on paths under ``/robokin``
(so they are recorded, replayed to late browsers and saved in static pages like the rest):

* **Shared geometry.** ``set_object`` at ``/robokin/library/<uuid>`` stores a geometry instead of
  drawing it; later objects whose geometry carries the same uuid and ``userData.robokinShared``
  use that one geometry (one copy in the page and on the GPU, however many ghosts draw it).
* **A legend.** ``set_property`` of ``"text"`` at ``/robokin/legend/<key>`` shows (or, with an
  empty value, removes) one line of an HTML legend in the top-left corner.
* **A camera.** ``set_property`` of ``"view"`` at ``/robokin/camera`` with
  ``{"position": [x, y, z], "target": [x, y, z]}`` (base frame, z up) places the camera and the
  point it orbits around.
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

__all__ = ["HOOK", "live_page", "meshcat_script", "static_page"]

#: Where the live page's script and websocket are served, relative to the page (see ``_server_main``).
SCRIPT_ROUTE = "meshcat.min.js"
WEBSOCKET_ROUTE = "websocket"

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
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
{hook}
{body}
</script>
</body>
</html>
"""

HOOK = """(function (viewer) {
  var library = {};
  var legend = {};
  var setObject = viewer.set_object.bind(viewer);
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
  viewer.set_object = function (path, object) {
    if (path[0] === "robokin") {
      if (path[1] === "library" && object.geometry) { keep(object.geometry); }
      return;
    }
    share(object);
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
})(viewer);"""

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
