"""The :class:`Viewer`: a chain, IK solutions, targets and motions in the browser (meshcat)."""

from __future__ import annotations

import html
import math
import threading
import warnings
import weakref
import webbrowser
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, Literal, cast, get_args

import numpy as np
import umsgpack

from .._chain import Chain
from .._validate import as_float_array, choice, require_finite, transform_batch, vector_batch
from ..errors import InputError, MeshWarning, ShapeError
from ..typing import ArrayLike, FloatArray
from . import _camera, _drawing, _scene
from . import _commands as cmd
from ._commands import Command
from ._errors import ViewerError
from ._html import static_page
from ._record import SceneRecord, split_path
from ._rig import GeometryKind, Rig, StandIn, node_name, rig_for
from ._scene import Colormap, Shape
from ._server import ServerProcess
from ._window import ViewerWindow
from ._wire import encode_frame

if TYPE_CHECKING:
    import meshcat

    from ..ik._base import IKResult, IKSolutions, IKTrace

__all__ = ["Layout", "StandInWarning", "Viewer"]

Layout = Literal["overlay", "side_by_side"]
RGBA = tuple[float, float, float, float]

#: Scene paths used by the viewer (meshcat's own elements live beside them: /Grid, /Axes, …).
ROBOT = "/meshcat/robot"
SOLUTIONS = "/meshcat/solutions"
TARGETS = "/meshcat/targets"
PATHS = "/meshcat/paths"
ELLIPSOIDS = "/meshcat/ellipsoids"
VOXELS = "/meshcat/voxels"
SEGMENTS = "/meshcat/segments"
GEOMETRY = "/meshcat/geometry"

Drawing = Literal["solutions", "targets", "paths", "ellipsoids", "voxels", "segments", "geometry"]
_DRAWINGS: dict[str, str] = {
    "solutions": SOLUTIONS,
    "targets": TARGETS,
    "paths": PATHS,
    "ellipsoids": ELLIPSOIDS,
    "voxels": VOXELS,
    "segments": SEGMENTS,
    "geometry": GEOMETRY,
}

#: Default colours of ellipsoids, segments and obstacles.
ELLIPSOID_RGBA: RGBA = (0.2, 0.55, 1.0, 0.35)
SEGMENT_RGBA: RGBA = (1.0, 0.15, 0.15, 1.0)
GEOMETRY_RGBA: RGBA = (0.55, 0.57, 0.62, 1.0)

#: Segment rod radius, end-ball radius, and axis length of the scaled meshcat axes, as
#: fractions of the robot's size.
SEGMENT_RADIUS = 0.006
SEGMENT_BALL = 2.5
AXES_LENGTH = 0.3

#: Default opacity of solution ghosts and colour of tip paths.
GHOST_OPACITY = 0.4
PATH_RGBA: RGBA = (1.0, 0.84, 0.1, 1.0)

#: Proportions, as fractions of the robot's size: ghost labels (height, lift above the ghosts,
#: spacing of the stacked labels, their distance to the side),
#: default spacing of side-by-side ghosts, default axis length of target triads, camera distance.
LABEL_HEIGHT = 0.07
LABEL_LIFT = 0.1
LABEL_GAP = 0.095
LEGEND_SIDE = 0.7
GHOST_SPACING = 2.0
TARGET_AXIS = 0.2

#: Seconds to wait for the server to start, and for a browser to answer a capture request.
STARTUP_TIMEOUT = 30.0
REQUEST_TIMEOUT = 15.0

_CAPTURE = umsgpack.packb({"type": "capture_image"})


def _translation(p: ArrayLike) -> FloatArray:
    t = np.eye(4)
    t[:3, 3] = np.asarray(p, dtype=float)
    return t


class StandInWarning(MeshWarning):
    """Meshes of the chain could not be found or read: the viewer draws stand-ins for them.

    Attributes:
        uris: The mesh references that could not be drawn, as written in the URDF.
        packages: The ROS package names among them (``package://NAME/...``).
    """

    def __init__(self, stand_ins: Sequence[StandIn]) -> None:
        self.uris = tuple(dict.fromkeys(s.uri for s in stand_ins))
        packages = [u[len("package://") :].split("/", 1)[0] for u in self.uris if u.startswith("package://")]
        self.packages = tuple(dict.fromkeys(packages))
        listed = "; ".join(f"{s.uri} (link {s.link!r}: {s.reason})" for s in stand_ins)
        if self.packages:
            dirs = ", ".join(f"{p!r}: '/path/to/{p}'" for p in self.packages)
            how = (
                f"pass package_dirs={{{dirs}}} to Chain.from_urdf or robokin.robots.load "
                f"(--package {self.packages[0]}=DIR on the command line)"
            )
        else:
            how = "check the paths (relative ones start at the URDF's folder) or load the URDF from a file"
        super().__init__(
            f"{len(stand_ins)} mesh(es) could not be drawn and are shown as magenta stand-ins: {listed}. "
            f"To draw them, {how}."
        )


def _shutdown(server: ServerProcess | None) -> None:
    if server is not None:
        server.close()


class Viewer:
    """Show a chain in the browser with meshcat: configurations, IK solutions, targets, motions.

    The viewer starts a small web server of its own, bound to ``host`` (loopback by default, so
    nothing is reachable from other machines) on a port the system picks, under a random path
    (so other users of the machine cannot find the page), and prints nothing:
    open :attr:`url` in a browser, pass ``open_browser=True``, or show it inline in Jupyter
    (:meth:`jupyter_cell`, or let the notebook display the viewer). The geometry is sent once;
    :meth:`display` then only moves the scene nodes, one transform per link, which keeps
    updates at interactive rates. Everything shown is also recorded, so :meth:`save_html` writes
    the current scene, animations included, as one self-contained HTML file.

    Chains with visual geometry (URDF boxes, cylinders, spheres and meshes read by trimesh, in the
    URDF's colours) are drawn with it, each link placed by ``chain.link_frames(q)``; chains built
    from screws are drawn as a stick-and-joint figure (a cylinder along each joint axis, sticks
    between the joints, a triad at the tip). Each mesh is sent to the page once, however many
    ghosts and animation frames draw it. A mesh that cannot be found or read is drawn as a
    magenta stand-in capsule from its link's origin to the next joint, named in the page's
    legend, and announced by a :class:`StandInWarning` (a :class:`robokin.errors.MeshWarning`).

    The camera opens on the robot's reach (link frames over a few configurations within the
    limits), with meshcat's floor grid at the base, scaled to the robot;
    :meth:`set_camera` and :meth:`look_at` move it, and saved pages keep the view.

    Use it as a context manager, or call :meth:`close`; the server also stops when the viewer
    is garbage-collected or the interpreter exits, and when this process dies.

    Args:
        chain: The chain to show.
        q: ``(n,)`` initial joint values [rad or m] (default: zeros, except the middle of the
            limits for joints whose limits exclude 0).
        host: Address the web server binds to. Use ``"0.0.0.0"`` only to share the scene with
            other machines on purpose.
        port: TCP port, or None to let the system choose a free one (see :attr:`url`).
        open_browser: Open :attr:`url` in the default web browser.
        serve: Start the web server. With False nothing is served, and the viewer only records
            the scene for :meth:`save_html` and inline notebook display.
        frames: Draw a small triad at every link frame.
        title: Title of the page (default: the robot's name, or the chain's description).
        startup_timeout: Seconds to wait for the server to start.
        geometry: ``"visual"`` (the chain's visuals), ``"collision"`` (its collision shapes,
            :attr:`Chain.collisions`) or ``"both"`` (collision shapes translucent over the
            visuals). A chain without the geometry asked for is drawn as a stick figure, and
            the legend says so.
        max_triangles: Decimate every mesh part with more triangles than this, for display
            only (None, the default: never). The legend states each reduction. Needs the
            ``fast_simplification`` package.

    Raises:
        ViewerError: The server did not start.
        ShapeError, NonFiniteError: Bad ``q``.
        OptionError: Unknown ``geometry``.
        InputError: ``max_triangles`` not a positive integer.
        MissingDependencyError: ``max_triangles`` without ``fast_simplification`` installed.

    Warns:
        StandInWarning: Meshes could not be found or read (stand-ins are drawn instead).

    Example:
        >>> with Viewer(chain) as viewer:               # doctest: +SKIP
        ...     viewer.display(q)
        ...     viewer.show_solutions(chain.ik_all(T_target))
        ...     viewer.show_target(T_target)
        ...     viewer.save_html("solutions.html")
    """

    def __init__(
        self,
        chain: Chain,
        q: ArrayLike | None = None,
        *,
        host: str = "127.0.0.1",
        port: int | None = None,
        open_browser: bool = False,
        serve: bool = True,
        frames: bool = False,
        title: str | None = None,
        startup_timeout: float = STARTUP_TIMEOUT,
        geometry: GeometryKind = "visual",
        max_triangles: int | None = None,
    ) -> None:
        if not isinstance(chain, Chain):
            raise InputError(f"Viewer needs a robokin Chain; got {type(chain).__name__}")
        kind: GeometryKind = choice(geometry, "geometry", get_args(GeometryKind))
        if max_triangles is not None and (
            isinstance(max_triangles, bool) or not isinstance(max_triangles, int) or max_triangles < 4
        ):
            raise InputError(f"max_triangles must be None or an integer ≥ 4; got {max_triangles!r}")
        self._chain = chain
        self._rig: Rig = rig_for(chain, frames=frames, geometry=kind, max_triangles=max_triangles)
        self._geometry: GeometryKind = kind
        self._library: set[str] = set()
        self._link_colors: dict[int, RGBA] = {}
        self._view: tuple[FloatArray, FloatArray] | None = None
        name = chain.metadata.get("robot_name")
        self._title = title if title is not None else f"robokin: {name if name else repr(chain)}"
        self._record = SceneRecord()
        self._lock = threading.Lock()
        self._closed = False
        self._animated = False
        q0 = _camera.default_q(chain) if q is None else self._check_q(q)
        if self._rig.stand_ins:
            warnings.warn(StandInWarning(self._rig.stand_ins), stacklevel=2)
        self._server = ServerProcess(host, port, self._title, startup_timeout) if serve else None
        self._finalizer = weakref.finalize(self, _shutdown, self._server)
        self._node_paths = tuple(f"{ROBOT}/{node}" for node in self._rig.nodes)
        self._draw()
        self._send(self._legend_commands())
        self._frame_camera(q0)
        self._q = q0
        self.display(q0)
        if open_browser:
            self.open()

    # ------------------------------------------------------------------ properties

    @property
    def chain(self) -> Chain:
        """The chain shown."""
        return self._chain

    @property
    def q(self) -> FloatArray:
        """``(n,)`` joint values last displayed (a copy)."""
        return self._q.copy()

    @property
    def url(self) -> str:
        """Address of the live page, as reported by the server (``http://127.0.0.1:<port>/<token>/``).

        The last part is a random token, so that other users of the machine cannot find the page.

        Raises:
            ViewerError: The viewer serves nothing (``serve=False``) or is closed.
        """
        return self._live().url

    @property
    def server_pid(self) -> int | None:
        """Process id of the web server, or None when nothing is served."""
        return None if self._server is None else self._server.pid

    @property
    def size(self) -> float:
        """Characteristic size of the robot [m]: its radius around the base at home."""
        return self._rig.size

    @property
    def geometry(self) -> GeometryKind:
        """Which geometry is drawn: ``"visual"``, ``"collision"`` or ``"both"``."""
        return self._geometry

    @property
    def stand_ins(self) -> tuple[tuple[str, str, str], ...]:
        """``(link, mesh URI, reason)`` of every mesh drawn as a stand-in (empty when none)."""
        return tuple((s.link, s.uri, s.reason) for s in self._rig.stand_ins)

    @property
    def legend(self) -> tuple[str, ...]:
        """The lines of the page's legend about the robot (stand-ins, simplified meshes, notes)."""
        return tuple(str(entry) for _, entry in self._robot_legend())

    @property
    def camera(self) -> tuple[FloatArray, FloatArray]:
        """``(position, target)`` of the camera in the base frame [m] (copies)."""
        assert self._view is not None  # set in __init__
        return self._view[0].copy(), self._view[1].copy()

    def link_path(self, link: str) -> str:
        """Scene path of the node that follows ``link`` (``"/meshcat/robot/links/…"``).

        Raises:
            UnknownNameError: ``link`` is not a frame of the chain.
        """
        self._chain.link_parent_joint(link)  # raises with close matches when unknown
        for path in self._node_paths:
            if path.endswith("/links/" + node_name(link)):
                return path
        raise ViewerError(f"link {link!r} has no node in this viewer's drawing of the chain")

    def solution_path(self, index: int) -> str:
        """Scene path of ghost ``index`` shown by :meth:`show_solutions`."""
        return f"{SOLUTIONS}/{int(index)}"

    # ------------------------------------------------------------------ sending

    def _live(self) -> ServerProcess:
        if self._server is None:
            raise ViewerError("this viewer serves nothing (serve=False); use save_html() or a notebook")
        if self._closed:
            raise ViewerError("the viewer is closed")
        return self._server

    def _send(self, commands: Sequence[Command]) -> None:
        """Record and send ``(kind, path, key, command)`` tuples, in order."""
        if self._closed:
            raise ViewerError("the viewer is closed")
        frames = []
        with self._lock:
            for kind, path, key, command in commands:
                data: bytes = umsgpack.packb(command)
                self._record.add(kind, split_path(path), data, key)
                if self._server is not None:
                    frames.append(encode_frame(kind, path, data, key))
            if frames and self._server is not None:
                self._server.send(b"".join(frames))

    def _shared(self, shapes: Sequence[Shape]) -> list[Command]:
        """Commands that send the geometries of ``shapes`` the page has not received yet."""
        commands = []
        for shape in shapes:
            uuid = str(shape.geometry.uuid)
            if shape.shared and uuid not in self._library:
                self._library.add(uuid)
                commands.append(cmd.set_object(f"{cmd.LIBRARY}/{uuid}", _scene.library_object(shape)))
        return commands

    def _node_object(self, node: int, color: RGBA | None, *, markers: bool) -> dict[str, Any] | None:
        """The group of every shape (and marker) on ``node``, in ``color`` when given; None if none."""
        tint = color if color is not None else self._link_colors.get(node)
        children = [
            (name, shape.lower(tint), shape.T_node_shape) for n, name, shape in self._rig.shapes if n == node
        ]
        if markers:
            children += [(name, obj, np.eye(4)) for n, name, obj in self._rig.markers if n == node]
        return _scene.group(children) if children else None

    def _draw(self) -> None:
        """Send the robot: its shared geometry once, then one object per node (all its shapes)."""
        commands = self._shared([shape for _, _, shape in self._rig.shapes])
        for k, node in enumerate(self._rig.nodes):
            obj = self._node_object(k, None, markers=True)
            if obj is not None:
                commands.append(cmd.set_object(f"{ROBOT}/{node}", obj))
        self._send(commands)

    def _ghost(self, poses: FloatArray, color: RGBA) -> dict[str, Any]:
        """One object drawing the robot at ``(K, 4, 4)`` node poses in ``color`` (a ghost).

        Ghosts do not move, so each is a single scene node: its links are children placed at
        their poses, their shapes grandchildren, the meshes references to the shared geometry.
        """
        children = []
        for k, node in enumerate(self._rig.nodes):
            obj = self._node_object(k, color, markers=False)
            if obj is not None:
                children.append((node, obj, poses[k]))
        return _scene.group(children)

    def _robot_legend(self) -> list[tuple[str, str]]:
        entries = []
        for i, s in enumerate(self._rig.stand_ins):
            what = "" if s.geometry == "visual" else f" {s.geometry}"
            entries.append((f"robot/stand-in/{i:03d}", f"magenta stand-in{what}: link {s.link}: {s.reason}"))
        for i, (uri, before, after) in enumerate(self._rig.simplified):
            entries.append(
                (f"robot/simplified/{i:03d}", f"{uri} simplified for display: {before} → {after} triangles")
            )
        for i, note in enumerate(self._rig.notes):
            entries.append((f"robot/note/{i:03d}", note))
        return entries

    def _legend_commands(self) -> list[Command]:
        return [cmd.legend_entry(key, text) for key, text in self._robot_legend()]

    def _frame_camera(self, q: FloatArray) -> None:
        """Fit the view to the robot's reach; put the grid (and axes) at the base, sized to it."""
        size = self._rig.size
        samples = _camera.sample_q(self._chain, q, size)
        self._reach = _camera.reach_points(self._rig, samples)
        position, centre = _camera.fit_view(*self._reach, cmd.CAMERA_DIRECTION)
        axes = np.diag([AXES_LENGTH * size / 0.5] * 3 + [1.0])
        self._send(
            [cmd.set_transform("/Grid", _camera.grid_transform(size)), cmd.set_transform("/Axes", axes)]
        )
        self.set_camera(position, centre)

    # ------------------------------------------------------------------ camera

    def set_camera(self, position: ArrayLike, target: ArrayLike) -> None:
        """Place the camera at ``position``, looking at ``target`` (the point it orbits around).

        The view is recorded: pages that connect later and saved HTML open on it.

        Args:
            position: ``(3,)`` camera position in the base frame [m].
            target: ``(3,)`` point looked at, in the base frame [m].

        Raises:
            ShapeError, NonFiniteError: Not finite ``(3,)`` points.
            InputError: ``position`` and ``target`` coincide.
        """
        eye, centre = _drawing.point(position, "position"), _drawing.point(target, "target")
        if np.linalg.norm(eye - centre) <= 1e-9 * max(1.0, float(np.abs(centre).max())):
            raise InputError("the camera position must differ from its target")
        self._send([cmd.camera_view(eye, centre)])
        self._view = (eye, centre)

    def look_at(
        self,
        target: ArrayLike | None = None,
        *,
        direction: ArrayLike | None = None,
        distance: float | None = None,
    ) -> tuple[FloatArray, FloatArray]:
        """Point the camera at ``target`` from ``direction``, ``distance`` away.

        Args:
            target: ``(3,)`` point [m] in the base frame (default: the centre of the robot's reach).
            direction: ``(3,)`` direction from the target towards the camera (any length;
                default: the opening view's, from the front right and above).
            distance: Camera distance from the target [m] (default: the distance at which the
                robot's reach, seen from ``direction``, fits the view).

        Returns:
            The camera's ``(position, target)``.

        Raises:
            ShapeError, NonFiniteError: Bad points.
            InputError: A zero ``direction`` or a non-positive ``distance``.
        """
        if direction is None:
            unit = cmd.CAMERA_DIRECTION
        else:
            d = _drawing.point(direction, "direction")
            if np.linalg.norm(d) == 0:
                raise InputError("direction must be a non-zero (3,) vector")
            unit = d / np.linalg.norm(d)
        position, fitted = _camera.fit_view(*self._reach, unit)
        centre = fitted if target is None else _drawing.point(target, "target")
        far = float(np.linalg.norm(position - fitted)) if distance is None else float(distance)
        if not (math.isfinite(far) and far > 0):
            raise InputError(f"distance must be a positive length [m]; got {distance}")
        self.set_camera(centre + far * unit, centre)
        return self.camera

    def _check_q(self, q: ArrayLike) -> FloatArray:
        n = self._chain.dof
        arr = vector_batch(q, n, "q", what="joint values")
        if arr.shape != (n,):
            raise ShapeError("q", arr.shape, f"({n},) joint values")
        return arr.copy()

    def _trajectory(self, q: ArrayLike, name: str) -> FloatArray:
        n = self._chain.dof
        arr = vector_batch(q, n, name, what="joint values")
        if arr.ndim != 2 or arr.shape[0] == 0:
            raise ShapeError(name, arr.shape, f"(N, {n}) joint values, N ≥ 1")
        return arr

    # ------------------------------------------------------------------ configurations

    def display(self, q: ArrayLike) -> None:
        """Move the robot to the joint values ``q``: one transform per scene node, no geometry.

        This also removes an animation set by :meth:`animate` (it would move the robot away).

        Args:
            q: ``(n,)`` joint values [rad or m].

        Raises:
            ShapeError, NonFiniteError: Bad ``q``.
            ViewerError: The viewer is closed or its server stopped.
        """
        arr = self._check_q(q)
        poses = self._rig.poses(arr[None])[0]
        commands = [cmd.set_transform(p, poses[i]) for i, p in enumerate(self._node_paths)]
        if self._animated:  # the robot was animated: that animation would fight these poses
            commands.append(cmd.no_animation())
            self._animated = False
        self._send(commands)
        self._q = arr

    def set_q(self, q: ArrayLike) -> None:
        """Same as :meth:`display`."""
        self.display(q)

    def show_solutions(
        self,
        solutions: IKSolutions | ArrayLike,
        labels: Sequence[str] | None = None,
        *,
        layout: Layout = "overlay",
        opacity: float = GHOST_OPACITY,
        spacing: float | None = None,
    ) -> list[RGBA]:
        """Show several configurations at once as translucent ghosts, each in its own colour.

        Replaces the ghosts shown before. Their labels, in the ghosts' colours, are stacked as a
        legend beside the group (the tips of IK solutions coincide, so labels on the ghosts
        would cover each other).

        Args:
            solutions: An :class:`~robokin.ik.IKSolutions` (from ``chain.ik_all``) or a
                ``(k, n)`` array of joint values.
            labels: k label texts (default: the solutions' numbers and branch labels, noting
                singular solutions and those outside the joint limits).
            layout: ``"overlay"`` draws every ghost on the robot's base; ``"side_by_side"``
                places ghost i at ``(i + 1) · spacing`` along the base's y axis.
            opacity: Ghost opacity in (0, 1].
            spacing: Distance between side-by-side ghosts [m] (default: twice the robot's size).

        Returns:
            The k colours (red, green, blue, 1) of the ghosts, in order.

        Raises:
            ShapeError, NonFiniteError: Bad joint values.
            InputError: Wrong number of labels, or opacity outside (0, 1].
            OptionError: Unknown layout.
        """
        form = choice(layout, "layout", ("overlay", "side_by_side"))
        if not 0.0 < opacity <= 1.0:
            raise InputError(f"opacity must lie in (0, 1]; got {opacity}")
        q_all, texts = self._solutions(solutions, labels)
        colors = _scene.distinct_colors(len(q_all))
        step = GHOST_SPACING * self._rig.size if spacing is None else float(spacing)
        self._send([cmd.delete(SOLUTIONS)])
        poses = self._rig.poses(q_all) if len(q_all) else np.empty((0, len(self._rig.nodes), 4, 4))
        size = self._rig.size
        anchors = cmd.label_anchors(
            poses[:, :, :3, 3], LABEL_LIFT * size, LABEL_GAP * size, LEGEND_SIDE * size
        )
        for i, color in enumerate(colors):
            root = self.solution_path(i)
            ghost: RGBA = (color[0], color[1], color[2], float(opacity))
            offset = _translation((0.0, (i + 1) * step, 0.0)) if form == "side_by_side" else np.eye(4)
            commands = self._shared([shape for _, _, shape in self._rig.shapes])
            commands.append(cmd.set_object(f"{root}/robot", self._ghost(poses[i], ghost)))
            commands.append(cmd.set_transform(root, offset))
            label = _scene.label(texts[i], color, LABEL_HEIGHT * self._rig.size)
            commands.append(cmd.set_object(f"{root}/label", label))
            commands.append(cmd.set_transform(f"{root}/label", _translation(anchors[i])))
            self._send(commands)
        return colors

    def _solutions(
        self, solutions: IKSolutions | ArrayLike, labels: Sequence[str] | None
    ) -> tuple[FloatArray, list[str]]:
        from ..ik._base import IKSolutions

        values = solutions.q if isinstance(solutions, IKSolutions) else solutions
        n = self._chain.dof
        q_all = as_float_array(values, "solutions")
        if q_all.ndim == 1 and q_all.shape == (n,):
            q_all = q_all[None]
        if q_all.ndim != 2 or q_all.shape[1] != n:
            raise ShapeError("solutions", q_all.shape, f"(k, {n}) joint values or an IKSolutions")
        require_finite(q_all, "solutions")
        k = q_all.shape[0]
        if labels is not None:
            texts = [str(t) for t in labels]
            if len(texts) != k:
                raise InputError(f"{k} solutions need {k} labels; got {len(texts)}")
        elif isinstance(solutions, IKSolutions):
            texts = []
            for i, branch in enumerate(solutions.labels):
                notes = list(branch)
                notes += ["singular"] if solutions.singular[i] else []
                notes += [] if solutions.within_limits[i] else ["outside limits"]
                texts.append(f"{i}: " + ", ".join(notes) if notes else str(i))
        else:
            texts = [str(i) for i in range(k)]
        return q_all, texts

    def show_target(
        self, T_base_target: ArrayLike, *, name: str = "target", scale: float | None = None
    ) -> None:
        """Show a target pose as a triad (x red, y green, z blue).

        Args:
            T_base_target: ``(4, 4)`` pose in the base frame.
            name: Targets with different names are shown together; the same name replaces.
            scale: Axis length [m] (default: a fifth of the robot's size).

        Raises:
            ShapeError, NonFiniteError, NotSE3Error: ``T_base_target`` is not a ``(4, 4)`` transform.
        """
        T = transform_batch(T_base_target, "T_base_target")
        if T.shape != (4, 4):
            raise ShapeError("T_base_target", T.shape, "(4, 4)")
        length = TARGET_AXIS * self._rig.size if scale is None else float(scale)
        path = f"{TARGETS}/{node_name(name)}"
        self._send([cmd.set_object(f"{path}/triad", _scene.triad(length)), cmd.set_transform(path, T)])

    def show_path(
        self,
        q: ArrayLike | None = None,
        *,
        points: ArrayLike | None = None,
        link: str | None = None,
        rgba: RGBA = PATH_RGBA,
        name: str = "path",
    ) -> FloatArray:
        """Draw the path of the tip (or ``link``) along a joint trajectory, or a given polyline.

        Args:
            q: ``(N, n)`` joint trajectory.
            points: ``(N, 3)`` points [m] in the base frame, instead of ``q``.
            link: Frame whose origin traces the path (default: the tip).
            rgba: Line colour.
            name: Paths with different names are shown together; the same name replaces.

        Returns:
            The ``(N, 3)`` points drawn.

        Raises:
            InputError: Neither or both of ``q`` and ``points`` given, or bad shapes.
        """
        if (q is None) == (points is None):
            raise InputError("show_path needs exactly one of q (an (N, n) trajectory) or points (N, 3)")
        if q is not None:
            pts = self._chain.fk(self._trajectory(q, "q"), link)[:, :3, 3]
        else:
            pts = as_float_array(cast(ArrayLike, points), "points")
            if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] == 0:
                raise ShapeError("points", pts.shape, "(N, 3) points, N ≥ 1")
            require_finite(pts, "points")
        self._send([cmd.set_object(f"{PATHS}/{node_name(name)}", _scene.polyline(pts, rgba))])
        return pts.copy()

    def clear(self, what: Drawing | Literal["all"] = "all") -> None:
        """Remove ghosts, targets, paths, ellipsoids, voxels, segments and/or geometry (the robot stays).

        Raises:
            OptionError: Unknown ``what``.
        """
        form = choice(what, "what", (*_DRAWINGS, "all"))
        kinds = tuple(_DRAWINGS) if form == "all" else (form,)
        commands = [cmd.delete(_DRAWINGS[k]) for k in kinds]
        if "voxels" in kinds:
            commands.append(cmd.delete(f"{cmd.LEGEND}/voxels"))
        self._send(commands)

    def set_visible(self, visible: bool, what: Drawing | Literal["robot"] = "robot") -> None:
        """Show or hide the robot, or one kind of drawing (``"solutions"``, ``"voxels"``, …).

        Raises:
            OptionError: Unknown ``what``.
        """
        paths = {"robot": ROBOT, **_DRAWINGS}
        self._send([cmd.set_property(paths[choice(what, "what", tuple(paths))], "visible", bool(visible))])

    # ------------------------------------------------------------------ drawing primitives

    def show_ellipsoid(
        self,
        name: str,
        center: ArrayLike,
        axes: ArrayLike,
        radii: ArrayLike,
        *,
        rgba: RGBA = ELLIPSOID_RGBA,
    ) -> None:
        """Draw an ellipsoid, e.g. a manipulability ellipsoid from :meth:`Chain.ellipsoids`.

        The ellipsoid is {center + axes · diag(radii) · u : ‖u‖ ≤ 1}. A zero radius (at a
        singularity) is drawn as a flat disc, a thousandth of the largest radius thick.

        Args:
            name: Ellipsoids with different names are shown together; the same name replaces.
            center: ``(3,)`` centre in the base frame [m].
            axes: ``(3, 3)`` principal directions as orthonormal columns (base frame).
            radii: ``(3,)`` semi-axis lengths along those columns [m] (or any unit you draw in).
            rgba: Colour (red, green, blue, alpha) in [0, 1]; translucent by default.

        Raises:
            ShapeError, NonFiniteError: Bad shapes or values.
            InputError: Non-orthonormal ``axes``, negative radii or a bad colour.
        """
        pose = _drawing.ellipsoid_pose(center, axes, radii)
        shape = _scene.sphere(1.0, np.eye(4), _drawing.check_rgba(rgba))
        path = f"{ELLIPSOIDS}/{node_name(str(name))}"
        self._send([cmd.set_object(path, shape.lower()), cmd.set_transform(path, pose)])

    def show_voxels(
        self,
        name: str,
        centers: ArrayLike,
        size: float,
        values: ArrayLike,
        *,
        colormap: Colormap = "viridis",
        title: str | None = None,
        opacity: float = 1.0,
    ) -> None:
        """Draw voxels (e.g. a reachability map) as one point cloud coloured by ``values``.

        All voxels share one geometry and one draw call, which keeps 10⁵ voxels light: each is
        a square ``size`` wide facing the camera, at its centre. A legend line gives the title
        and the colour scale from 0 to 1.

        Args:
            name: Voxel sets with different names are shown together; the same name replaces.
            centers: ``(N, 3)`` voxel centres in the base frame [m].
            size: Edge length of a voxel [m].
            values: ``(N,)`` values in [0, 1] (e.g. a reachability index), mapped to colours.
            colormap: ``"viridis"``, ``"plasma"``, ``"coolwarm"``, ``"red_green"`` or ``"gray"``.
            title: Legend title (default: ``name``).
            opacity: Opacity in (0, 1].

        Raises:
            ShapeError, NonFiniteError: Bad shapes or values.
            InputError: ``size`` not positive, values outside [0, 1], opacity outside (0, 1].
            OptionError: Unknown colour map.
        """
        c, colors, cmap = _drawing.voxel_colors(centers, size, values, colormap)
        if not 0.0 < opacity <= 1.0:
            raise InputError(f"opacity must lie in (0, 1]; got {opacity}")
        key = node_name(str(name))
        entry = {
            "text": f"{name if title is None else title} ({cmap}, {len(c)} voxels of {size:g} m):",
            "gradient": _drawing.gradient(cmap),
            "low": "0",
            "high": "1",
        }
        self._send(
            [
                cmd.set_object(f"{VOXELS}/{key}", _scene.points(c, colors, float(size), float(opacity))),
                cmd.legend_entry(f"voxels/{key}", entry),
            ]
        )

    def show_segment(
        self, name: str, p: ArrayLike, q: ArrayLike, *, rgba: RGBA = SEGMENT_RGBA, radius: float | None = None
    ) -> None:
        """Draw the segment from ``p`` to ``q`` (e.g. between two closest points) with balls at its ends.

        Args:
            name: Segments with different names are shown together; the same name replaces.
            p: ``(3,)`` start in the base frame [m].
            q: ``(3,)`` end in the base frame [m].
            rgba: Colour (red, green, blue, alpha) in [0, 1].
            radius: Rod radius [m] (default: 0.6 % of the robot's size); the balls are 2.5× wider.

        Raises:
            ShapeError, NonFiniteError: Bad points.
            InputError: A bad colour or a non-positive radius.
        """
        a, b = _drawing.point(p, "p"), _drawing.point(q, "q")
        color = _drawing.check_rgba(rgba)
        r = SEGMENT_RADIUS * self._rig.size if radius is None else float(radius)
        if not (math.isfinite(r) and r > 0):
            raise InputError(f"radius must be a positive length [m]; got {radius}")
        path = f"{SEGMENTS}/{node_name(str(name))}"
        commands = [cmd.delete(path)]
        for end, point in (("start", a), ("end", b)):
            ball = _scene.sphere(SEGMENT_BALL * r, np.eye(4), color)
            commands += [
                cmd.set_object(f"{path}/{end}", ball.lower()),
                cmd.set_transform(f"{path}/{end}", _translation(point)),
            ]
        length = float(np.linalg.norm(b - a))
        if length > 0:
            from ._rig import _segment_frames

            frame = _segment_frames(a, b)
            frame[:3, 2] /= length
            rod = _scene.cylinder(r, length, _translation((0.0, 0.0, 0.5 * length)), color)
            commands += [
                cmd.set_object(f"{path}/rod", rod.lower()),
                cmd.set_transform(f"{path}/rod", frame @ rod.T_node_shape),
            ]
        self._send(commands)

    def show_geometry(
        self,
        name: str,
        shape: Any,
        T_base_shape: ArrayLike | None = None,
        *,
        rgba: RGBA | None = None,
    ) -> None:
        """Draw a shape of your own (an obstacle, a tool): a :class:`robokin.Visual` or a ``trimesh.Trimesh``.

        A ``Visual`` (box, cylinder, sphere or resolved mesh) is placed by its own
        ``T_link_visual`` within ``T_base_shape``; a trimesh's vertices are taken in the
        ``T_base_shape`` frame [m].

        Args:
            name: Shapes with different names are shown together; the same name replaces.
            shape: The geometry.
            T_base_shape: ``(4, 4)`` pose of the shape's frame in the base frame (default identity).
            rgba: Colour (default: the visual's own, else grey).

        Raises:
            InputError: Not a Visual or Trimesh, an unreadable mesh, or a bad colour.
            ShapeError, NonFiniteError, NotSE3Error: A bad pose.
        """
        pose = _drawing.pose(T_base_shape, "T_base_shape")
        color = None if rgba is None else _drawing.check_rgba(rgba)
        pieces = _drawing.obstacle_shapes(shape, color)
        if color is None:
            pieces = [
                Shape(p.geometry, p.T_node_shape, p.rgba or GEOMETRY_RGBA, p.vertex_colors) for p in pieces
            ]
        path = f"{GEOMETRY}/{node_name(str(name))}"
        commands = [cmd.delete(path), *self._shared(pieces), cmd.set_transform(path, pose)]
        for i, piece in enumerate(pieces):
            commands += [
                cmd.set_object(f"{path}/part_{i}", piece.lower()),
                cmd.set_transform(f"{path}/part_{i}", piece.T_node_shape),
            ]
        self._send(commands)

    def set_link_colors(self, colors: Mapping[str, RGBA]) -> None:
        """Draw some links of the robot in other colours (e.g. colliding links in red).

        Links not named keep their colour; :meth:`reset_link_colors` restores them all. Only
        the geometry's material is re-sent (meshes are not).

        Args:
            colors: ``{link name: (red, green, blue, alpha)}``, values in [0, 1].

        Raises:
            UnknownNameError: A name is not a link of the chain (close matches listed).
            ViewerError: The link has no geometry node in this drawing (stick figures draw
                only the base and tip links).
            InputError: A bad colour.
        """
        if not isinstance(colors, Mapping):
            raise InputError(
                f"set_link_colors needs a mapping of link names to colours; got {type(colors).__name__}"
            )
        chosen = {
            self._link_node(link): _drawing.check_rgba(rgba, f"colour of {link!r}")
            for link, rgba in colors.items()
        }
        self._link_colors.update(chosen)
        self._recolor(set(chosen))

    def reset_link_colors(self) -> None:
        """Give every link back its own colour (undoes :meth:`set_link_colors`)."""
        changed = set(self._link_colors)
        self._link_colors.clear()
        self._recolor(changed)

    def _link_node(self, link: str) -> int:
        path = self.link_path(link)
        return self._node_paths.index(path)

    def _recolor(self, nodes: set[int]) -> None:
        commands = []
        for node in sorted(nodes):
            obj = self._node_object(node, None, markers=True)
            if obj is not None:
                commands.append(cmd.set_object(f"{ROBOT}/{self._rig.nodes[node]}", obj))
        self._send(commands)

    # ------------------------------------------------------------------ motion

    def animate(
        self, q_trajectory: ArrayLike, *, fps: float = 30.0, repetitions: int = 1, play: bool = True
    ) -> None:
        """Play a joint trajectory as a meshcat animation (with play/pause/scrub in the page).

        Every frame is computed here, so the page shows exact forward kinematics at each sample
        (three.js interpolates between samples). The robot is left displaying the last sample;
        the animation replaces the previous one, and stays playable until :meth:`display` is
        called.

        Args:
            q_trajectory: ``(N, n)`` joint values, one row per frame.
            fps: Frames per second of the playback.
            repetitions: Number of times the animation plays.
            play: Start playing at once.

        Raises:
            ShapeError, NonFiniteError: Bad trajectory.
            InputError: ``fps`` not positive or ``repetitions`` < 1.
        """
        traj = self._trajectory(q_trajectory, "q_trajectory")
        if not (math.isfinite(fps) and fps > 0):
            raise InputError(f"fps must be a positive number; got {fps}")
        if int(repetitions) < 1:
            raise InputError(f"repetitions must be at least 1; got {repetitions}")
        poses = self._rig.poses(traj)
        clips = [
            {"path": path, "clip": cmd.animation_clip(poses[:, k], fps)}
            for k, path in enumerate(self._node_paths)
        ]
        self.display(traj[-1])
        self._send([cmd.animation(clips, play=play, repetitions=int(repetitions))])
        self._animated = True

    def animate_trace(
        self,
        trace: IKTrace | IKResult,
        *,
        seconds_per_step: float = 0.6,
        fps: float = 30.0,
        repetitions: int = 1,
        path: bool = True,
    ) -> None:
        """Animate the iterations of an iterative IK solve (e.g. Newton–Raphson, MR §6.2).

        The joint values move linearly from each iterate θⁱ to the next, ``seconds_per_step``
        per iteration, and the tips of the iterates are joined by a path.

        Args:
            trace: An :class:`~robokin.ik.IKTrace`, or an ``IKResult`` that carries one.
            seconds_per_step: Playback time of one iteration.
            fps: Frames per second.
            repetitions: Number of times the animation plays.
            path: Also draw the polyline through the iterates' tips (named ``"iterations"``).

        Raises:
            InputError: The result has no trace (ask the solver to record one), or bad timing.
        """
        from ..ik._base import IKResult, IKTrace

        recorded = trace.trace if isinstance(trace, IKResult) else trace
        if not isinstance(recorded, IKTrace) or not recorded.steps:
            raise InputError(
                f"animate_trace needs an IKTrace with steps, or an IKResult carrying one; got {trace!r:.80}"
            )
        if not (math.isfinite(seconds_per_step) and seconds_per_step > 0):
            raise InputError(f"seconds_per_step must be a positive number; got {seconds_per_step}")
        iterates = np.array([step.q for step in recorded.steps], dtype=float)
        per = max(1, round(seconds_per_step * fps))
        if len(iterates) == 1:
            dense = iterates
        else:
            t = np.linspace(0.0, 1.0, per, endpoint=False)[:, None, None]
            segments = iterates[:-1][None] + t * (iterates[1:] - iterates[:-1])[None]
            dense = np.concatenate(
                [segments.transpose(1, 0, 2).reshape(-1, iterates.shape[1]), iterates[-1:]]
            )
        if path:
            self.show_path(iterates, name="iterations")
        self.animate(dense, fps=fps, repetitions=repetitions)

    # ------------------------------------------------------------------ output

    def static_html(self) -> str:
        """The current scene as one self-contained HTML page (script and scene inlined)."""
        with self._lock:
            commands = self._record.commands()
        return static_page(commands, self._title)

    def save_html(self, path: str | Path) -> Path:
        """Write the current scene (animations included) to a self-contained HTML file.

        The file needs no server or network: open it from ``file://`` or share it. Each mesh is
        stored once, however many ghosts draw it; the camera view is kept.

        Returns:
            The path written.

        Warns:
            StandInWarning: The scene shows stand-ins for meshes that could not be drawn.
        """
        target = Path(path)
        target.write_text(self.static_html(), encoding="utf-8")
        if self._rig.stand_ins:
            warnings.warn(StandInWarning(self._rig.stand_ins), stacklevel=2)
        return target

    def sync(self, timeout: float = REQUEST_TIMEOUT) -> int:
        """Wait until the server has forwarded every command sent so far.

        Returns:
            The number of browser pages connected.
        """
        reply = self._live().request("sync", b"", timeout)
        return int(reply.get("clients", 0))

    def wait_for_browser(self, timeout: float = STARTUP_TIMEOUT) -> None:
        """Block until a browser page shows the viewer.

        Raises:
            ViewerError: None connected within ``timeout`` seconds.
        """
        self._live().wait_for_clients(1, timeout)

    def screenshot(self, timeout: float = REQUEST_TIMEOUT) -> bytes:
        """A PNG image of the scene as rendered by the most recently connected browser page.

        Raises:
            ViewerError: No browser shows the viewer, or it did not answer within ``timeout``.
        """
        import base64

        reply = self._live().request("capture", _CAPTURE, timeout)
        if "error" in reply:
            raise ViewerError(f"cannot capture an image: {reply['error']}; open {self.url} first")
        data = str(reply.get("data", ""))
        header, _, encoded = data.partition(",")
        if not header.startswith("data:image/png"):
            raise ViewerError(f"the browser sent no PNG image (got {header[:40]!r})")
        return base64.b64decode(encoded)

    def open(self) -> None:
        """Open :attr:`url` in the system's web browser."""
        webbrowser.open(self.url, new=2)

    def jupyter_cell(self, height: int = 480, *, static: bool = False) -> Any:
        """The viewer for a Jupyter cell: an inline frame showing the live page (or a snapshot).

        Args:
            height: Height of the frame in pixels.
            static: Embed a snapshot of the current scene instead of the live page; use this when
                the notebook's browser cannot reach this machine's loopback address.

        Returns:
            An ``IPython.display.HTML`` object; make it the last expression of the cell.
        """
        from IPython.display import HTML

        return HTML(self._iframe(height, static=static))  # type: ignore[no-untyped-call]

    def _iframe(self, height: int, *, static: bool) -> str:
        box = f"width: 100%; height: {int(height)}px; overflow: hidden; resize: both"
        frame = "width: 100%; height: 100%; border: none"
        if static or self._server is None or self._closed:
            source = f'srcdoc="{html.escape(self.static_html(), quote=True)}"'
        else:
            source = f'src="{html.escape(self.url, quote=True)}"'
        return f'<div style="{box}"><iframe {source} style="{frame}"></iframe></div>'

    def _repr_html_(self) -> str:
        return self._iframe(480, static=False)

    @property
    def visualizer(self) -> meshcat.Visualizer:
        """A ``meshcat.Visualizer`` on this viewer's scene, for drawing objects of your own.

        Commands sent through it are shown live and recorded for :meth:`save_html` like the
        viewer's own.
        """
        import meshcat

        return meshcat.Visualizer(window=ViewerWindow(self))

    # ------------------------------------------------------------------ lifetime

    def close(self) -> None:
        """Stop the server (idempotent); the recorded scene stays available to :meth:`save_html`."""
        self._closed = True
        self._finalizer()

    @property
    def closed(self) -> bool:
        """Whether :meth:`close` has been called."""
        return self._closed

    def __enter__(self) -> Viewer:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def __repr__(self) -> str:
        where = "closed" if self._closed else ("not served" if self._server is None else self._server.url)
        return f"Viewer({self._chain!r}, {where})"
