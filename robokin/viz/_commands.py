"""meshcat commands as plain dicts: scene edits, animation clips, and where labels and camera go.

Every builder returns a :data:`Command`, ``(kind, path, property key, command dict)``: the dict is
what meshcat's page decodes (msgpack), the rest lets the scene record and the server file it.
Transforms travel column-major, as three.js stores them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..typing import FloatArray

__all__ = [
    "CAMERA_DIRECTION",
    "LEGEND",
    "LIBRARY",
    "Command",
    "animation",
    "animation_clip",
    "camera_view",
    "delete",
    "label_anchors",
    "legend_entry",
    "no_animation",
    "set_object",
    "set_property",
    "set_transform",
]

Command = tuple[str, str, str, dict[str, Any]]

#: Paths the page's hook handles itself (see ``_html``): shared geometries, legend lines, camera.
LIBRARY = "/robokin/library"
LEGEND = "/robokin/legend"
CAMERA = "/robokin/camera"

#: Direction from the orbit target (the base origin) to the default camera, in the base frame.
CAMERA_DIRECTION = np.array([0.8, 0.5, 0.35]) / np.linalg.norm([0.8, 0.5, 0.35])


def set_object(path: str, obj: dict[str, Any]) -> Command:
    """Place a lowered three.js object at ``path``."""
    return "set_object", path, "", {"type": "set_object", "path": path, "object": obj}


def set_transform(path: str, T: FloatArray) -> Command:
    """Set the ``(4, 4)`` transform of the node at ``path`` relative to its parent."""
    matrix: list[float] = T.T.ravel().tolist()
    return "set_transform", path, "", {"type": "set_transform", "path": path, "matrix": matrix}


def set_property(path: str, key: str, value: Any) -> Command:
    """Set a property (``"visible"``, ``"position"``, …) of the node at ``path``."""
    return "set_property", path, key, {"type": "set_property", "path": path, "property": key, "value": value}


def delete(path: str) -> Command:
    """Remove the node at ``path`` and everything below it."""
    return "delete", path, "", {"type": "delete", "path": path}


def animation(clips: list[dict[str, Any]], *, play: bool, repetitions: int) -> Command:
    """Replace the page's animation by ``clips`` (``{"path": …, "clip": …}`` each)."""
    options = {"play": bool(play), "repetitions": int(repetitions)}
    return (
        "set_animation",
        "",
        "",
        {"type": "set_animation", "path": "", "animations": clips, "options": options},
    )


def no_animation() -> Command:
    """Remove the page's animation."""
    return animation([], play=False, repetitions=1)


def camera_view(position: FloatArray, target: FloatArray) -> Command:
    """Put the camera at ``position`` looking at (and orbiting around) ``target``, base frame [m]."""
    view = {"position": [float(x) for x in position], "target": [float(x) for x in target]}
    return set_property(CAMERA, "view", view)


def legend_entry(key: str, entry: str | dict[str, Any]) -> Command:
    """Show one legend line (a text, or ``{"text", "gradient", "low", "high"}``); ``""`` removes it."""
    return set_property(f"{LEGEND}/{key}", "text", entry)


def label_anchors(points: FloatArray, lift: float, gap: float, side: float) -> FloatArray:
    """Where to put the labels of k ghosts, given their ``(k, K, 3)`` node positions.

    The ghosts of IK solutions share their tip and overlap elsewhere, so labels placed on the
    ghosts would cover each other: they are stacked instead as a legend in the ghosts' colours,
    first on top, from just above the group downwards, ``side`` to the right of it as seen by
    the default camera.
    """
    k = points.shape[0]
    if k == 0:
        return np.zeros((0, 3))
    right = np.cross(-CAMERA_DIRECTION, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    centre = points.reshape(-1, 3).mean(axis=0)
    anchors = np.empty((k, 3))
    anchors[:, :2] = centre[:2] + side * right[:2]
    anchors[:, 2] = float(points[..., 2].max()) + lift - gap * np.arange(k)
    return anchors


def animation_clip(poses: FloatArray, fps: float) -> dict[str, Any]:
    """A three.js animation clip of one node: ``(N, 4, 4)`` poses (rotation × scale) at ``fps``."""
    from scipy.spatial.transform import Rotation

    scale = np.linalg.norm(poses[:, :3, :3], axis=1)  # column norms, (N, 3)
    rotation = poses[:, :3, :3] / scale[:, None, :]
    quaternion = Rotation.from_matrix(rotation).as_quat()  # (x, y, z, w), three.js's order
    position = poses[:, :3, 3]
    frames = range(len(poses))
    tracks = [
        {
            "name": ".position",
            "type": "vector3",
            "keys": [{"time": i, "value": position[i].tolist()} for i in frames],
        },
        {
            "name": ".quaternion",
            "type": "quaternion",
            "keys": [{"time": i, "value": quaternion[i].tolist()} for i in frames],
        },
    ]
    if not np.allclose(scale, 1.0):
        tracks.append(
            {
                "name": ".scale",
                "type": "vector3",
                "keys": [{"time": i, "value": scale[i].tolist()} for i in frames],
            }
        )
    return {"fps": float(fps), "name": "default", "tracks": tracks}
