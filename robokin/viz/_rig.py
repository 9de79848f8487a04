"""How a chain is drawn: scene nodes that move with q, and the shapes fixed to each node.

A :class:`Rig` separates what is sent once (the shapes, each placed in its node's frame) from what
changes with the joint values (one ``(4, 4)`` transform per node), so that updating the viewer
costs one ``set_transform`` per node. Chains with visual geometry (from a URDF) get one node per
link frame (``links/<link>``, placed by :meth:`Chain.link_frames`); chains without any get a
generated stick-and-joint figure: a cylinder along every joint axis at its joint frame
(:meth:`Chain.joint_frames`), thin sticks between consecutive joint origins, and a triad at the tip.

A mesh that cannot be found or read never leaves its link empty: a capsule from the link's
origin to the origin of its child link (the next joint's frame) stands in for it, in
:data:`STAND_IN_RGBA`, and the rig lists it in :attr:`Rig.stand_ins`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal
from urllib.parse import quote

import numpy as np

from .._chain import Chain, JointType
from .._geometry import Visual
from ..typing import FloatArray
from . import _scene
from ._mesh import MeshProblem, load_mesh, simplified
from ._scene import Shape

__all__ = ["GeometryKind", "Rig", "StandIn", "node_name", "rig_for"]

GeometryKind = Literal["visual", "collision", "both"]

#: Colour of the stand-ins drawn for meshes that cannot be found or read (magenta, translucent).
STAND_IN_RGBA = (0.85, 0.2, 0.75, 0.65)
#: Colour of collision geometry without a colour of its own (alone, and beside the visuals).
COLLISION_RGBA = (0.95, 0.5, 0.1, 1.0)
COLLISION_OVERLAY_RGBA = (0.95, 0.5, 0.1, 0.4)
#: Stand-in radius as a fraction of the robot's size.
STAND_IN_RADIUS = 0.035

#: Colours of the generated stick figure.
JOINT_RGBA = (0.16, 0.18, 0.22, 1.0)
STICK_RGBA = (0.93, 0.55, 0.13, 1.0)
BASE_RGBA = (0.35, 0.36, 0.40, 1.0)

#: Stick-figure proportions, as fractions of the arm's length at home.
JOINT_RADIUS = 0.03
STICK_RADIUS = 0.012
TRIAD_LENGTH = 0.12

#: Stick lengths below this [m] are drawn as points (their direction is undefined).
_TINY = 1e-9


def node_name(name: str) -> str:
    """A frame or joint name made safe as one meshcat path element (``/`` would split it)."""
    return quote(name, safe="")


@dataclass(frozen=True)
class StandIn:
    """A mesh drawn as a stand-in capsule.

    Attributes:
        link: The link it belongs to.
        uri: The mesh reference as written in the URDF (or the path, when it has none).
        reason: Why it could not be drawn (not found, unreadable, …).
        geometry: ``"visual"`` or ``"collision"``.
    """

    link: str
    uri: str
    reason: str
    geometry: str


@dataclass(frozen=True, eq=False)
class Rig:
    """Nodes and shapes that draw one chain.

    Attributes:
        nodes: Node paths relative to the rig's root, e.g. ``"links/link1"``.
        shapes: ``(node index, name, shape)`` for every shape; ghosts repeat these.
        markers: ``(node index, name, lowered object)`` drawn only on the main robot (triads).
        size: Characteristic size [m] (radius of the arm around its base at home), for the
            camera, triads and labels.
        tip: Index of the node of the tip frame.
        pose_function: ``(N, n)`` joint values → ``(N, K, 4, 4)`` node poses in the base frame.
        stand_ins: Meshes that could not be drawn and got a stand-in.
        simplified: ``(mesh, triangles before, after)`` of meshes decimated for display.
        notes: Further legend lines (e.g. no collision geometry, stick figure shown).
        links: For each node, the link it follows, or None (stick-figure joints and sticks).
        radius: ``(K,)`` extent of each node's shapes around its origin [m], for the camera fit.
    """

    nodes: tuple[str, ...]
    shapes: tuple[tuple[int, str, Shape], ...]
    markers: tuple[tuple[int, str, dict[str, Any]], ...]
    size: float
    tip: int
    pose_function: Callable[[FloatArray], FloatArray]
    stand_ins: tuple[StandIn, ...] = ()
    simplified: tuple[tuple[str, int, int], ...] = ()
    notes: tuple[str, ...] = ()
    links: tuple[str | None, ...] = ()
    radius: tuple[float, ...] = ()

    def poses(self, q: FloatArray) -> FloatArray:
        """``(N, K, 4, 4)`` poses of the nodes for ``(N, n)`` joint values."""
        return self.pose_function(q)


def rig_for(
    chain: Chain,
    *,
    frames: bool = False,
    geometry: GeometryKind = "visual",
    max_triangles: int | None = None,
) -> Rig:
    """The rig of ``chain``: its visual and/or collision geometry if it has any, else a stick figure.

    Args:
        chain: The chain to draw.
        frames: Also draw a small triad at every link frame.
        geometry: ``"visual"``, ``"collision"`` or ``"both"`` (collision shapes translucent).
        max_triangles: Decimate meshes with more triangles than this, for display (None: never).

    Meshes that cannot be found or read get stand-ins (see :class:`StandIn`); nothing raises.
    """
    groups: list[tuple[str, Sequence[Visual], _scene.RGBA | None]] = []
    notes: list[str] = []
    if geometry in ("visual", "both") and chain.visuals:
        groups.append(("visual", chain.visuals, None))
    if geometry in ("collision", "both"):
        if chain.collisions:
            tint = COLLISION_OVERLAY_RGBA if geometry == "both" and chain.visuals else None
            groups.append(("collision", chain.collisions, tint))
            where = " (translucent orange)" if tint is not None else ""
            notes.append(f"collision geometry shown{where}")
        else:
            notes.append("the chain has no collision geometry")
    if not groups:
        if geometry == "collision" or (geometry == "both" and not chain.visuals):
            notes.append("stick figure shown")
        rig = _stick_rig(chain, frames)
        return Rig(**{**rig.__dict__, "notes": tuple(notes)})
    return _visual_rig(chain, frames, groups, tuple(notes), max_triangles)


def _visual_rig(
    chain: Chain,
    frames: bool,
    groups: list[tuple[str, Sequence[Visual], _scene.RGBA | None]],
    notes: tuple[str, ...],
    max_triangles: int | None,
) -> Rig:
    names = chain.link_names
    index = {name: i for i, name in enumerate(names)}
    shapes: list[tuple[int, str, Shape]] = []
    counts: dict[tuple[str, str], int] = {}
    home = chain.link_frames(np.zeros(chain.dof))
    extent = np.zeros(len(names))
    stand_ins: list[StandIn] = []
    reduced: list[tuple[str, int, int]] = []
    missing: list[tuple[int, str, Visual, str]] = []
    for kind, visuals, tint in groups:
        for visual in visuals:
            node = index[visual.link]
            try:
                pieces = _pieces(visual, kind, tint)
            except MeshProblem as exc:
                missing.append((node, kind, visual, str(exc)))
                continue
            if max_triangles is not None:
                for i, piece in enumerate(pieces):
                    smaller, before = simplified(piece, max_triangles)
                    if smaller is not piece:
                        after = smaller.geometry.triangles
                        reduced.append((visual.mesh_uri or str(visual.mesh), before, after))
                        pieces[i] = smaller
            for piece in pieces:
                extent[node] = max(extent[node], _shape_reach(piece))
                key = (visual.link, kind)
                shapes.append((node, f"{kind}_{counts.get(key, 0)}", piece))
                counts[key] = counts.get(key, 0) + 1
    origins = np.linalg.norm(home[:, :3, 3], axis=1)
    size = max(float((origins + extent).max()), 0.1)
    for node, kind, visual, reason in missing:
        uri = visual.mesh_uri or str(visual.mesh)
        stand_ins.append(StandIn(visual.link, uri, reason, kind))
        for piece in _capsule(chain, home, node, STAND_IN_RADIUS * size):
            extent[node] = max(extent[node], _shape_reach(piece))
            key = (visual.link, kind)
            shapes.append((node, f"{kind}_{counts.get(key, 0)}", piece))
            counts[key] = counts.get(key, 0) + 1
    markers = (
        tuple((i, "frame", _scene.triad(TRIAD_LENGTH * size)) for i in range(len(names))) if frames else ()
    )

    def poses(q: FloatArray) -> FloatArray:
        return chain.link_frames(q)

    return Rig(
        nodes=tuple(f"links/{node_name(n)}" for n in names),
        shapes=tuple(shapes),
        markers=markers,
        size=size,
        tip=index[chain.tip_link],
        pose_function=poses,
        stand_ins=tuple(stand_ins),
        simplified=tuple(reduced),
        notes=notes,
        links=tuple(names),
        radius=tuple(float(e) for e in extent),
    )


def _pieces(visual: Visual, kind: str, tint: _scene.RGBA | None) -> list[Shape]:
    """The shapes of one visual or collision element; a mesh that cannot be drawn raises."""
    rgba = visual.rgba if tint is None else tint
    if kind == "collision" and tint is None and rgba is None:
        rgba = COLLISION_RGBA
    if visual.kind == "box":
        return [_scene.box(visual.size, visual.T_link_visual, rgba)]
    if visual.kind == "cylinder":
        radius, length = (float(x) for x in visual.size)
        return [_scene.cylinder(radius, length, visual.T_link_visual, rgba)]
    if visual.kind == "sphere":
        return [_scene.sphere(float(visual.size[0]), visual.T_link_visual, rgba)]
    if visual.mesh is None:
        raise MeshProblem(f"mesh {visual.mesh_uri!r} was not found when the chain was loaded")
    pieces = load_mesh(visual.mesh, visual.size, visual.T_link_visual, rgba)
    if tint is not None:  # translucent overlay: one colour, whatever the file's own
        pieces = [Shape(p.geometry, p.T_node_shape, tint) for p in pieces]
    return pieces


def _shape_reach(shape: Shape) -> float:
    """Distance from the node origin to the farthest point of ``shape`` (bounded from above)."""
    return float(np.linalg.norm(shape.T_node_shape[:3, 3])) + _shape_radius(shape)


def _shape_radius(shape: Shape) -> float:
    geometry = shape.geometry
    scale = float(np.linalg.norm(shape.T_node_shape[:3, :3], axis=0).max())
    if hasattr(geometry, "vertices") and not hasattr(geometry, "radius"):
        return scale * _mesh_radius(shape)
    if hasattr(geometry, "lengths"):  # box
        return scale * 0.5 * float(np.linalg.norm(geometry.lengths))
    if hasattr(geometry, "height"):  # cylinder
        return scale * float(np.hypot(geometry.radiusTop, 0.5 * geometry.height))
    return scale * float(getattr(geometry, "radius", 0.0))


def _capsule(chain: Chain, home: FloatArray, node: int, radius: float) -> list[Shape]:
    """A capsule from link ``node``'s origin to its child link's origin (a sphere when it has none)."""
    names = chain.link_names
    k = chain.link_parent_joint(names[node])
    here = home[node, :3, 3]
    children = [i for i, n in enumerate(names) if chain.link_parent_joint(n) == k + 1]
    if children:
        child = min(children, key=lambda i: float(np.linalg.norm(home[i, :3, 3] - here)))
        end = np.linalg.solve(home[node], home[child, :, 3])[:3]
    else:
        end = np.zeros(3)
    length = float(np.linalg.norm(end))
    caps = [
        _scene.sphere(radius, np.eye(4), STAND_IN_RGBA),
        _scene.sphere(radius, _translation(*end), STAND_IN_RGBA),
    ]
    if length < 1e-9:
        return caps[:1]
    frame = _segment_frames(np.zeros(3), end)
    frame[:3, 2] /= length
    frame = frame @ _translation(0.0, 0.0, 0.5 * length)
    return [_scene.cylinder(radius, length, frame, STAND_IN_RGBA), *caps]


def _mesh_radius(shape: Shape) -> float:
    vertices = np.asarray(shape.geometry.vertices, dtype=float)
    if len(vertices):
        vertices = vertices @ np.asarray(shape.T_node_shape, dtype=float)[:3, :3].T
    return float(np.linalg.norm(vertices, axis=1).max()) if len(vertices) else 0.0


def _stick_poses(chain: Chain, q: FloatArray) -> FloatArray:
    """Poses of base, tip, joints and sticks for ``(N, n)`` joint values: ``(N, 2 + 2m + 1, 4, 4)``."""
    n_q = q.shape[0]
    joints = chain.joint_frames(q)  # (N, m, 4, 4)
    tip = chain.fk(q)  # (N, 4, 4)
    m = joints.shape[1]
    points = np.zeros((n_q, m + 2, 3))
    points[:, 1 : m + 1] = joints[:, :, :3, 3]
    points[:, m + 1] = tip[:, :3, 3]
    sticks = _segment_frames(points[:, :-1], points[:, 1:])  # (N, m + 1, 4, 4)
    out = np.empty((n_q, 2 + m + m + 1, 4, 4))
    out[:, 0] = np.eye(4)
    out[:, 1] = tip
    out[:, 2 : 2 + m] = joints
    out[:, 2 + m :] = sticks
    return out


def _segment_frames(a: FloatArray, b: FloatArray) -> FloatArray:
    """Transforms taking the unit segment from 0 to ẑ onto the segments from ``a`` to ``b``.

    The rotation is the smallest one turning ẑ onto b − a; the z column is scaled by the segment's
    length, so a unit-length shape along z spans the segment.
    """
    d = b - a
    length = np.linalg.norm(d, axis=-1)
    u = np.where(length[..., None] > _TINY, d / np.maximum(length, _TINY)[..., None], [0.0, 0.0, 1.0])
    # Rodrigues with axis ẑ × u and cos = u_z; antiparallel segments turn by π about x.
    x, y, z = u[..., 0], u[..., 1], u[..., 2]
    k = 1.0 / np.maximum(1.0 + z, _TINY)
    r = np.empty((*u.shape[:-1], 3, 3))
    r[..., 0, 0] = 1.0 - k * x * x
    r[..., 0, 1] = -k * x * y
    r[..., 0, 2] = x
    r[..., 1, 0] = -k * x * y
    r[..., 1, 1] = 1.0 - k * y * y
    r[..., 1, 2] = y
    r[..., 2, 0] = -x
    r[..., 2, 1] = -y
    r[..., 2, 2] = z
    flipped = z < -1.0 + 1e-9
    r[flipped] = np.diag([1.0, -1.0, -1.0])
    out = np.zeros((*u.shape[:-1], 4, 4))
    out[..., :3, :3] = r
    out[..., :3, 2] *= np.maximum(length, _TINY)[..., None]
    out[..., :3, 3] = a
    out[..., 3, 3] = 1.0
    return out


def _stick_rig(chain: Chain, frames: bool) -> Rig:
    q0 = np.zeros((1, chain.dof))
    home = _stick_poses(chain, q0)[0]
    m = len(chain.moving_joint_names)
    lengths = np.linalg.norm(home[2 + m :, :3, 2], axis=1)
    reach = float(lengths.sum())
    size = reach if reach > 1e-6 else 1.0
    joint_r, stick_r = JOINT_RADIUS * size, STICK_RADIUS * size
    types = _moving_joint_types(chain)
    shapes: list[tuple[int, str, Shape]] = [
        (
            0,
            "plate",
            _scene.cylinder(2.2 * joint_r, 0.6 * joint_r, _translation(0, 0, -0.3 * joint_r), BASE_RGBA),
        ),
        (1, "flange", _scene.sphere(0.8 * joint_r, np.eye(4), STICK_RGBA)),
    ]
    for k, kind in enumerate(types):
        if kind is JointType.REVOLUTE:
            shape = _scene.cylinder(joint_r, 3.0 * joint_r, np.eye(4), JOINT_RGBA)
        else:
            shape = _scene.box((1.6 * joint_r, 1.6 * joint_r, 3.0 * joint_r), np.eye(4), JOINT_RGBA)
        shapes.append((2 + k, "housing", shape))
    for i in range(m + 1):
        shapes.append(
            (2 + m + i, "stick", _scene.cylinder(stick_r, 1.0, _translation(0, 0, 0.5), STICK_RGBA))
        )
    markers = [(1, "frame", _scene.triad(TRIAD_LENGTH * size))]
    if frames:
        markers += [(0, "frame", _scene.triad(TRIAD_LENGTH * size))]
        markers += [(2 + k, "frame", _scene.triad(0.6 * TRIAD_LENGTH * size)) for k in range(m)]
    nodes: tuple[str, ...] = (f"links/{node_name(chain.base_link)}", f"links/{node_name(chain.tip_link)}")
    nodes += tuple(f"joints/{node_name(j)}" for j in chain.moving_joint_names)
    nodes += tuple(f"sticks/{i}" for i in range(m + 1))

    def poses(q: FloatArray) -> FloatArray:
        return _stick_poses(chain, q)

    return Rig(
        nodes=nodes, shapes=tuple(shapes), markers=tuple(markers), size=size, tip=1, pose_function=poses
    )


def _moving_joint_types(chain: Chain) -> list[JointType]:
    """Type of each of the m moving joints (mimic joints included), from its screw."""
    screws = chain.screws_space
    return [JointType.REVOLUTE if np.linalg.norm(s[:3]) > 0.5 else JointType.PRISMATIC for s in screws]


def _translation(x: float, y: float, z: float) -> FloatArray:
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t
