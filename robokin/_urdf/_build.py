"""URDF → :class:`~robokin.Chain`: screw axes, home pose, limits and mimic joints of a path.

The path base → tip is walked once. With ``T`` the home pose of a joint's frame in the base
frame (the parent link's pose times the joint's ``<origin>``), rotation R and position p, and
``a`` the joint's unit axis in its own frame, the space screw (MR §4.1.1, ω first) is

* revolute / continuous: ``S = (R a, −(R a) × p)`` (a zero-pitch screw through p),
* prismatic: ``S = (0, R a)``,

and the child link's home pose is ``T`` itself (q = 0). Fixed joints only multiply ``T`` on, so
they leave no column in the Jacobian; their child links remain available as named frames, and so
does every link joined to the path through fixed joints only (tool frames, sensors, the parent
of a base chosen below the root).

Choices where URDFs in the wild differ from the specification:

* a revolute or prismatic joint without ``<limit>`` (or without lower/upper) is taken as
  unlimited and a warning is recorded, instead of the specification's default range [0, 0];
* ``velocity="0"`` (a common placeholder of exporters) is read as unknown (inf), with a warning;
* an axis that is not a unit vector is normalised (yourdfpy does not normalise prismatic axes);
* a mimic of a mimic follows the first master, composing multipliers and offsets;
* a mimic whose master is off the path (a gripper's second finger, driven by the first) becomes a
  variable of the chain: the first such joint on the path takes its own value as the variable,
  with the master's range mapped through the mimic relation (q = multiplier · q_master + offset),
  and the path's other followers of that master follow it; a warning says so.
"""

from __future__ import annotations

import io
import math
import os
from collections import deque
from collections.abc import Mapping
from typing import Any

import numpy as np
import yourdfpy

from .._chain import Chain, JointType, Mimic
from .._geometry import Inertial, Visual
from .._lie import _inverse
from ..errors import InputError, UnsupportedJointError, URDFError
from ..typing import FloatArray
from ._findings import Findings
from ._source import Source, parse_checked, read_source
from ._tree import Tree, close_matches
from ._visual import MeshResolver, collisions_of, inertial_of, visuals_of

__all__ = ["MAX_MOVING_JOINTS", "MAX_OFFSET", "chain_from_urdf", "read_model"]

#: Largest number of moving joints accepted between base and tip. No arm comes near it; a path
#: this long is a generated or broken file, refused clearly instead of loaded slowly.
MAX_MOVING_JOINTS = 1000

#: Largest accepted offset of a joint origin [m] (a million km). No robot comes near it; larger
#: values are junk or unit mistakes, and near 1e308 the products of forward kinematics overflow.
MAX_OFFSET = 1e9

#: Accepted deviation of a joint origin's rotation from orthonormal (it comes from rpy angles, so
#: anything beyond rounding means the file is broken).
_ROTATION_TOLERANCE = 1e-9

_MOVING = {"revolute": JointType.REVOLUTE, "continuous": JointType.REVOLUTE, "prismatic": JointType.PRISMATIC}


def chain_from_urdf(
    source: str | bytes | os.PathLike[str],
    base: str | None = None,
    tip: str | None = None,
    *,
    package_dirs: Mapping[str, str | os.PathLike[str]] | None = None,
    collision_from_visual: bool = False,
) -> Chain:
    """Build the chain from ``base`` to ``tip`` of a URDF; see :meth:`robokin.Chain.from_urdf`."""
    if not isinstance(collision_from_visual, bool):
        raise InputError(f"collision_from_visual must be True or False; got {collision_from_visual!r}")
    src, findings, model = read_model(source)
    tree = Tree.build(model.robot, src.name)
    base_link = tree.root() if base is None else tree.require_link(base)
    if tip is not None:
        tree.require_link(tip)
    tip_link = tree.default_tip(base_link) if tip is None else tip
    builder = _Builder(tree, findings)
    builder.walk(tree.path(base_link, tip_link))
    builder.attach()
    materials = {m.name: m for m in model.robot.materials if m.name}
    meshes = MeshResolver(src.folder, package_dirs)
    visuals: list[Visual] = []
    collisions: list[Visual] = []
    inertials: list[Inertial] = []
    for name in builder.links:
        link = tree.links[name]
        drawn = visuals_of(link, materials, meshes, findings)
        visuals.extend(drawn)
        solid = collisions_of(link, meshes, findings)
        collisions.extend(drawn if collision_from_visual and not solid else solid)
        inertial = inertial_of(link, findings)
        if inertial is not None:
            inertials.append(inertial)
    chain = builder.chain(
        base_link,
        tip_link,
        visuals,
        collisions,
        inertials,
        # Every link of the file, so that asking for one off the chain can say where it is.
        {"source": src.name, "robot_name": model.robot.name, "urdf_links": tuple(tree.links)},
    )
    findings.issue()
    return chain


def read_model(source: str | bytes | os.PathLike[str]) -> tuple[Source, Findings, Any]:
    """Read, check and parse a URDF; return its source, the findings so far, yourdfpy's model.

    Raises:
        URDFError: The file is missing, malformed or xacro, or yourdfpy cannot read it.
    """
    src = read_source(source)
    findings = Findings(src.name)
    xml = parse_checked(src, findings)
    try:
        # Junk numbers (inf in a visual origin) make yourdfpy's arithmetic warn; every value it
        # computes is checked where it is used, and unusable ones are refused or reported.
        with np.errstate(all="ignore"):
            model = yourdfpy.URDF.load(
                io.BytesIO(xml),
                build_scene_graph=False,
                build_collision_scene_graph=False,
                load_meshes=False,
                load_collision_meshes=False,
            )
    except (ValueError, TypeError, KeyError, AttributeError, IndexError) as exc:
        raise URDFError(f"yourdfpy could not read the URDF: {exc}", source=src.name) from exc
    return src, findings, model


class _Builder:
    """Accumulates the moving joints and link frames of one path."""

    def __init__(self, tree: Tree, findings: Findings) -> None:
        self.tree = tree
        self.findings = findings
        #: Off-path mimic masters → (moving joint standing in, multiplier, offset, master joint).
        self.stand_ins: dict[str, tuple[int, float, float, Any]] = {}
        self.source = tree.source
        self.screws: list[FloatArray] = []
        self.moving: list[Any] = []
        self.links: dict[str, tuple[int, FloatArray]] = {}
        self.home = np.eye(4)

    def fail(self, message: str, joint: Any) -> URDFError:
        return URDFError(message, source=self.source, element=joint.name)

    def origin(self, joint: Any) -> FloatArray:
        if joint.origin is None:
            return np.eye(4)
        origin = np.asarray(joint.origin, dtype=np.float64)
        if origin.shape != (4, 4) or not np.isfinite(origin).all():
            raise self.fail(f"joint {joint.name!r} has a non-finite <origin> (NaN or infinity)", joint)
        rotation = origin[:3, :3]
        if np.abs(rotation.T @ rotation - np.eye(3)).max() > _ROTATION_TOLERANCE:
            raise self.fail(f"joint {joint.name!r} has an <origin> that is not a rigid transform", joint)
        offset = float(np.abs(origin[:3, 3]).max())
        if offset > MAX_OFFSET:
            raise self.fail(
                f"joint {joint.name!r} has an <origin> offset of {offset:g} m, more than "
                f"{MAX_OFFSET:g} m; check the file's units",
                joint,
            )
        return origin

    def axis(self, joint: Any) -> FloatArray:
        axis = np.asarray(joint.axis, dtype=np.float64)
        if axis.shape != (3,) or not np.isfinite(axis).all():
            raise self.fail(f"joint {joint.name!r} has a non-finite <axis> {axis.tolist()}", joint)
        largest = float(np.abs(axis).max())
        if largest == 0.0:
            raise self.fail(
                f"joint {joint.name!r} ({joint.type}) has the zero axis (0, 0, 0); a moving joint "
                'needs a direction, e.g. <axis xyz="0 0 1"/>',
                joint,
            )
        axis = axis / largest  # first, so that the norm of huge or subnormal axes is exact
        return axis / np.linalg.norm(axis)

    def walk(self, path: list[Any]) -> None:
        """Fold the path's joints into screws (MR §4.1.1) and home poses of its links."""
        pose = np.eye(4)
        self.links[path[0].parent] = (0, pose)
        for joint in path:
            if joint.type in ("planar", "floating"):
                raise UnsupportedJointError(
                    f"joint {joint.name!r} on the path {path[0].parent!r} → {path[-1].child!r} is "
                    f"{joint.type}; robokin chains support revolute, continuous, prismatic and fixed "
                    "joints (choose a base beyond it, or replace it in the URDF)",
                    source=self.source,
                    element=joint.name,
                )
            pose = pose @ self.origin(joint)
            kind = _MOVING.get(joint.type)
            if kind is not None:
                direction = pose[:3, :3] @ self.axis(joint)
                if kind is JointType.REVOLUTE:
                    screw = np.concatenate((direction, np.cross(pose[:3, 3], direction)))
                else:
                    screw = np.concatenate((np.zeros(3), direction))
                self.screws.append(screw)
                self.moving.append(joint)
                if len(self.moving) > MAX_MOVING_JOINTS:
                    raise self.fail(
                        f"the path {path[0].parent!r} → {path[-1].child!r} has more than "
                        f"{MAX_MOVING_JOINTS} moving joints; robokin refuses such paths "
                        "(choose a shorter base → tip path)",
                        joint,
                    )
            self.links[joint.child] = (len(self.moving), pose)
        self.home = pose

    def attach(self) -> None:
        """Add every link joined to the path by fixed joints only (either direction)."""
        tree = self.tree
        queue = deque(self.links)
        while queue:
            name = queue.popleft()
            k, pose = self.links[name]
            neighbours = [(j, j.child, False) for j in tree.child_joints[name]]
            up = tree.parent_joint.get(name)
            if up is not None:
                neighbours.append((up, up.parent, True))
            for joint, other, upward in neighbours:
                if joint.type != "fixed" or other in self.links:
                    continue
                origin = self.origin(joint)
                self.links[other] = (k, pose @ (_inverse(origin) if upward else origin))
                queue.append(other)

    def mimics(self, index: dict[str, int]) -> tuple[list[Mimic], dict[int, int]]:
        """Resolve mimic joints to chain variables; return the mimics and moving → variable map."""
        joints = self.tree.joints
        followers: dict[int, tuple[str, float, float]] = {}
        for k, joint in enumerate(self.moving):
            if joint.mimic is None:
                continue
            multiplier, offset = 1.0, 0.0
            chain = [joint.name]
            current = joint
            while current.mimic is not None:
                spec = current.mimic
                factor = 1.0 if spec.multiplier is None else float(spec.multiplier)
                shift = 0.0 if spec.offset is None else float(spec.offset)
                if not (math.isfinite(factor) and math.isfinite(shift)):
                    raise self.fail(
                        f"joint {current.name!r} has a non-finite <mimic> multiplier or offset", current
                    )
                master = joints.get(spec.joint)
                if master is None:
                    raise self.fail(
                        f"joint {current.name!r} mimics joint {spec.joint!r}, which does not exist"
                        f"{close_matches(spec.joint, joints)}",
                        current,
                    )
                if master.name in chain:
                    loop = " → ".join(repr(n) for n in [*chain, master.name])
                    raise self.fail(f"mimic joints form a cycle: {loop}", joint)
                offset += multiplier * shift
                multiplier *= factor
                chain.append(master.name)
                current = master
            if current.type not in _MOVING:
                raise self.fail(
                    f"joint {joint.name!r} mimics {current.name!r}, a {current.type} joint; a mimic "
                    "master must be revolute, continuous or prismatic",
                    joint,
                )
            if not (math.isfinite(multiplier) and math.isfinite(offset)):
                raise self.fail(
                    f"the mimic chain {' → '.join(repr(n) for n in chain)} composes to a non-finite "
                    f"multiplier or offset ({multiplier:g}, {offset:g})",
                    joint,
                )
            if current.name not in index:  # the master is off the path
                stand_in = self.stand_ins.get(current.name)
                if stand_in is None:  # this joint is the variable: its own value, the master's range
                    if multiplier == 0.0:
                        raise self.fail(
                            f"joint {joint.name!r} lies on the chain and mimics {current.name!r}, "
                            "which does not, with multiplier 0 (it never moves); choose base and tip "
                            f"so that the path includes {current.name!r}, or remove the <mimic>",
                            joint,
                        )
                    self.stand_ins[current.name] = (k, multiplier, offset, current)
                    self.findings.add(
                        f"joint {joint.name!r} mimics {current.name!r}, which is not on the path: it is "
                        f"a variable of this chain (its own value, {multiplier:g} · {current.name} + "
                        f"{offset:g}), with {current.name!r}'s range mapped through that relation"
                    )
                    continue
                # Another follower of that master follows the stand-in: q = m q_M + o, q_s = m_s q_M + o_s.
                first, m_s, o_s, _ = stand_in
                ratio = multiplier / m_s
                followers[k] = (self.moving[first].name, ratio, offset - ratio * o_s)
                continue
            followers[k] = (current.name, multiplier, offset)
        variables = {k: v for v, k in enumerate(k for k in range(len(self.moving)) if k not in followers)}
        result = [
            Mimic(joint=k, master=variables[index[name]], multiplier=mult, offset=off)
            for k, (name, mult, off) in followers.items()
        ]
        return result, variables

    def variable_limits(self, k: int) -> tuple[float, float, float]:
        """:meth:`limits` of the chain variable of moving joint ``k``.

        A stand-in for an off-path master (see :meth:`mimics`) takes the master's range and
        velocity limit mapped through q = m · q_master + o (the bounds swap where m < 0).
        """
        for first, multiplier, offset, master in self.stand_ins.values():
            if first == k:
                lower, upper, velocity = self.limits(master)
                bounds = sorted(multiplier * b + offset for b in (lower, upper))
                return bounds[0], bounds[1], abs(multiplier) * velocity
        return self.limits(self.moving[k])

    def limits(self, joint: Any) -> tuple[float, float, float]:
        """Lower, upper [rad or m] and velocity limit [rad/s or m/s] of a chain variable."""
        limit = joint.limit
        lower, upper, velocity = -math.inf, math.inf, math.inf
        if limit is not None and limit.velocity is not None:
            velocity = float(limit.velocity)
            if math.isnan(velocity) or velocity < 0.0:
                raise self.fail(f"joint {joint.name!r} has velocity limit {velocity}", joint)
            if velocity == 0.0:
                velocity = math.inf
                self.findings.add(f"joint {joint.name!r}: velocity limit 0 read as unknown (inf)")
        if joint.type == "continuous":
            return lower, upper, velocity
        if limit is None or limit.lower is None or limit.upper is None:
            missing = "no <limit>" if limit is None else "a <limit> without lower or upper"
            self.findings.add(
                f"joint {joint.name!r} is {joint.type} but has {missing}; the missing bounds are "
                "taken as unlimited (±inf)"
            )
        if limit is not None:
            lower = lower if limit.lower is None else float(limit.lower)
            upper = upper if limit.upper is None else float(limit.upper)
        if math.isnan(lower) or math.isnan(upper):
            raise self.fail(f"joint {joint.name!r} has a NaN position limit", joint)
        if lower > upper:
            raise self.fail(f"joint {joint.name!r} has lower limit {lower} > upper limit {upper}", joint)
        if lower == math.inf or upper == -math.inf:
            raise self.fail(
                f"joint {joint.name!r} has the empty range [{lower}, {upper}]; a lower limit of +inf "
                "or an upper limit of -inf leaves no position",
                joint,
            )
        return lower, upper, velocity

    def chain(
        self,
        base: str,
        tip: str,
        visuals: list[Visual],
        collisions: list[Visual],
        inertials: list[Inertial],
        metadata: dict[str, object],
    ) -> Chain:
        """Assemble the :class:`Chain` from what :meth:`walk` and :meth:`attach` collected."""
        if not self.moving:
            raise URDFError(
                f"the path {base!r} → {tip!r} has no moving joint (only fixed ones)",
                source=self.source,
                element=tip,
            )
        index = {joint.name: k for k, joint in enumerate(self.moving)}
        mimics, variables = self.mimics(index)
        names = [self.moving[k].name for k in variables]
        bounds = np.array([self.variable_limits(k) for k in variables]).reshape(-1, 3)
        return Chain(
            np.array(self.screws),
            self.home,
            joint_names=names,
            joint_types=[_MOVING[joint.type] for joint in self.moving],
            lower=bounds[:, 0],
            upper=bounds[:, 1],
            velocity=bounds[:, 2],
            mimics=mimics,
            moving_names=[joint.name for joint in self.moving],
            links=self.links,
            base=base,
            tip=tip,
            visuals=visuals,
            collisions=collisions,
            inertials=inertials,
            warnings=self.findings.messages,
            metadata=metadata,
        )
