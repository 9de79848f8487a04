"""Relations between joint axes, read off a chain's space screws, with tolerances.

Closed-form solvers are chosen by the geometry of the joint axes at the home configuration:
which axes are parallel, which meet in a point. Everything here works on the lines carried by
the space screws (MR §3.3.2.2: a revolute screw (ω, v) with zero pitch is the line through
q = ω × v with direction ω; a prismatic screw (0, v) is a direction v), never on joint names or
link frames, so a chain is recognised whatever its base placement, URDF frame convention or
joint sign convention (S → −S).

An :class:`AxisMatcher` checks the relations a solver needs, raising :class:`NotApplicable`
with the measured deviation when one fails, and builds the *idealised* axes in which the
relations hold exactly (parallel axes get one common direction, intersecting axes one common
point). When the measured deviations exceed :attr:`GeometryTolerances.exact`, the match is
approximate: the solver answers for the idealised axes and refines each answer on the true
chain.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..._chain import Chain, JointType
from ...typing import FloatArray
from .._base import NotApplicable
from .._joints import periodic_joints

__all__ = ["AxisMatcher", "GeometryTolerances", "IdealAxes", "JointAxes", "line_distance"]


@dataclass(frozen=True)
class GeometryTolerances:
    """How closely the axes must satisfy a solver's relations.

    Attributes:
        angle: Largest angle [rad] between two axes that still count as parallel, and the
            smallest angle between axes that must *not* be parallel.
        distance: Largest distance [m] between two lines that still count as intersecting (or
            between a line and a point on it), and the smallest distance between lines that
            must be distinct.
        exact: Deviations up to this value [rad or m] are rounding noise: the match is exact and
            answers are not refined. Larger deviations (up to ``angle`` / ``distance``) make the
            match approximate.
        pitch: Largest screw pitch [m/rad] of a revolute joint treated as a pure rotation. A
            joint the chain itself does not treat as a pure rotation (its forward kinematics
            keeps pitches from 1e-12 m/rad on, so a 2π turn moves the tip) is refused whatever
            this value: closed forms assume rotations, and answers are wrapped by 2π.
    """

    angle: float = 1e-3
    distance: float = 1e-3
    exact: float = 1e-10
    pitch: float = 1e-12


@dataclass(frozen=True, eq=False)
class JointAxes:
    """The joint axes of a chain at its home configuration, in the base frame.

    Attributes:
        directions: ``(n, 3)`` unit directions: ω for revolute joints, v for prismatic ones.
        points: ``(n, 3)`` for revolute joints the point of the axis closest to the base origin
            (ω × v); zeros for prismatic joints.
        revolute: ``(n,)`` True for revolute joints.
        pitch: ``(n,)`` screw pitch ω·v [m/rad] (0 for prismatic joints).
        tip: ``(3,)`` home position of the tip.
        scale: A length [m] typical of the arm (largest distance between axis points and the
            tip, at least 1 nm); tolerances on squared lengths are relative to it.
    """

    directions: FloatArray
    points: FloatArray
    revolute: np.ndarray
    pitch: FloatArray
    tip: FloatArray
    scale: float

    @classmethod
    def from_chain(cls, chain: Chain) -> JointAxes:
        """Read the axes off ``chain.screws_space`` (one row per moving joint)."""
        screws = np.asarray(chain.screws_space, dtype=np.float64)
        revolute = np.linalg.norm(screws[:, :3], axis=1) > 0.5
        w, v = screws[:, :3], screws[:, 3:]
        directions = np.where(revolute[:, None], w, v)
        points = np.where(revolute[:, None], np.cross(w, v), 0.0)
        pitch = np.where(revolute, np.einsum("ij,ij->i", w, v), 0.0)
        tip = np.array(chain.home[:3, 3])
        cloud = np.vstack((points[revolute], tip[None]))
        spread = float(np.max(np.linalg.norm(cloud[:, None] - cloud[None], axis=-1)))
        return cls(directions, points, revolute, pitch, tip, max(spread, 1e-9))

    def angle(self, i: int, j: int) -> float:
        """Angle [rad] in [0, π/2] between the lines of axes i and j (0-based)."""
        a, b = self.directions[i], self.directions[j]
        return float(np.arctan2(np.linalg.norm(np.cross(a, b)), abs(a @ b)))


def line_distance(p1: FloatArray, d1: FloatArray, p2: FloatArray, d2: FloatArray) -> float:
    """Distance [m] between the lines p1 + t d1 and p2 + t d2 (unit directions)."""
    n = np.cross(d1, d2)
    nn = float(np.linalg.norm(n))
    if nn < 1e-9:
        return point_line_distance(p2, p1, d1)
    return float(abs((p2 - p1) @ n) / nn)


def point_line_distance(x: FloatArray, p: FloatArray, d: FloatArray) -> float:
    """Distance [m] from point x to the line p + t d (unit direction)."""
    r = x - p
    return float(np.linalg.norm(r - (r @ d) * d))


def common_point(points: FloatArray, directions: FloatArray) -> FloatArray:
    """The point nearest, in the least-squares sense, to lines pₖ + t dₖ (not all parallel).

    Minimises Σ‖(I − dₖdₖᵀ)(x − pₖ)‖², i.e. solves Σ(I − dₖdₖᵀ) x = Σ(I − dₖdₖᵀ) pₖ.
    """
    projectors = np.eye(3)[None] - directions[:, :, None] * directions[:, None, :]
    x: FloatArray = np.linalg.solve(projectors.sum(axis=0), np.einsum("kij,kj->i", projectors, points))
    return x


@dataclass(frozen=True, eq=False)
class IdealAxes:
    """Axes in which a solver's relations hold exactly, and how far the true chain is from them.

    Attributes:
        directions: ``(n, 3)`` unit directions (ω or v).
        points: ``(n, 3)`` points on the revolute axes.
        home: ``(4, 4)`` home pose of the tip (the chain's own).
        scale: Typical length of the arm [m].
        deviation: Largest deviation from the relations [rad or m].
        approximate: True when ``deviation`` exceeds the exact tolerance.
        note: What matched, in words (with the deviations when approximate).
    """

    directions: FloatArray
    points: FloatArray
    home: FloatArray
    scale: float
    deviation: float
    approximate: bool
    note: str


def _joints(indices: Sequence[int]) -> str:
    names = [str(i + 1) for i in indices]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


class AxisMatcher:
    """Checks a solver's axis relations on one chain and idealises the axes.

    Joint numbers in messages are 1-based, as in the book; arguments are 0-based indices.
    Each check raises :class:`NotApplicable` (with the solver's name and the measured value)
    when the relation does not hold within tolerance.
    """

    def __init__(self, solver: str, chain: Chain, tolerances: GeometryTolerances) -> None:
        self.solver = solver
        self.chain = chain
        self.tol = tolerances
        self.axes = JointAxes.from_chain(chain)
        self.directions = self.axes.directions.copy()
        self.points = self.axes.points.copy()
        self.deviation = 0.0
        self._relations: list[str] = []
        self._deviations: list[str] = []

    def fail(self, reason: str) -> NotApplicable:
        """The exception to raise for ``reason``."""
        return NotApplicable(self.solver, reason)

    def structure(self, kinds: str) -> None:
        """Require exactly ``len(kinds)`` joint variables of the given types ("R"/"P" each).

        Also refuses mimic joints and revolute joints with a screw pitch.
        """
        chain = self.chain
        moving = chain.screws_space.shape[0]
        if moving != chain.dof:
            raise self.fail(
                f"the chain has {moving} moving joints for {chain.dof} variables (mimic joints); "
                "closed-form solvers need one independent joint per variable"
            )
        got = "".join("R" if t is JointType.REVOLUTE else "P" for t in chain.joint_types)
        if got != kinds:
            raise self.fail(f"needs joints {kinds} ({len(kinds)} DOF); the chain has {got} ({chain.dof} DOF)")
        periodic = periodic_joints(chain)
        screw = (np.abs(self.axes.pitch) > self.tol.pitch) | (self.axes.revolute & ~periodic)
        for i in np.flatnonzero(screw):
            raise self.fail(
                f"joint {i + 1} is a screw joint with pitch {self.axes.pitch[i]:.3g} m/rad, "
                "not a pure rotation"
            )

    def _record(self, relation: str, deviation: float, unit: str) -> None:
        self._relations.append(relation)
        if deviation > self.tol.exact:
            self._deviations.append(f"{relation} within {deviation:.2g} {unit}")
        self.deviation = max(self.deviation, deviation)

    def parallel(self, joints: Sequence[int]) -> FloatArray:
        """Require the axes of ``joints`` to be parallel; give them one common direction.

        Returns:
            ``(3,)`` the common unit direction (with the first joint's sign).
        """
        first = joints[0]
        d0 = self.axes.directions[first]
        worst = 0.0
        for j in joints[1:]:
            angle = self.axes.angle(first, j)
            if angle > self.tol.angle:
                raise self.fail(
                    f"axes {_joints([first, j])} are not parallel (angle {angle:.3g} rad > "
                    f"angle_tolerance {self.tol.angle:g} rad)"
                )
            worst = max(worst, angle)
        group = self.axes.directions[list(joints)]
        signs = np.sign(group @ d0)
        mean = (signs[:, None] * group).sum(axis=0)
        mean /= np.linalg.norm(mean)
        for j, s in zip(joints, signs, strict=True):
            self.directions[j] = s * mean
        self._record(f"axes {_joints(joints)} parallel", worst, "rad")
        return mean

    def not_parallel(self, i: int, j: int, why: str) -> None:
        """Require axes i and j not to be parallel (``why`` completes the message)."""
        angle = self.axes.angle(i, j)
        if angle <= self.tol.angle:
            raise self.fail(f"axes {_joints([i, j])} are parallel (angle {angle:.3g} rad); {why}")

    def not_all_parallel(self, joints: Sequence[int], why: str) -> None:
        """Require the axes of ``joints`` not all to be parallel (``why`` completes the message)."""
        first = joints[0]
        angles = [self.axes.angle(first, j) for j in joints[1:]]
        if max(angles) <= self.tol.angle:
            raise self.fail(
                f"axes {_joints(list(joints))} are all parallel (angles ≤ {max(angles):.3g} rad); {why}"
            )

    def distinct(self, i: int, j: int) -> None:
        """Require the (parallel) lines of axes i and j not to coincide."""
        d = line_distance(self.points[i], self.directions[i], self.points[j], self.directions[j])
        if d <= self.tol.distance:
            raise self.fail(
                f"axes {_joints([i, j])} lie on one line (distance {d:.3g} m ≤ distance_tolerance "
                f"{self.tol.distance:g} m)"
            )

    def intersecting(self, joints: Sequence[int], what: str) -> FloatArray:
        """Require the axes of ``joints`` to meet in one point; move their points onto it.

        Consecutive axes of ``joints`` must not be parallel. ``what`` names the point in
        messages (e.g. "the wrist centre").

        Returns:
            ``(3,)`` the common point (least-squares nearest to the lines).
        """
        for a, b in itertools.pairwise(joints):
            self.not_parallel(a, b, f"they cannot define {what}")
        point = common_point(self.points[list(joints)], self.directions[list(joints)])
        worst = 0.0
        for j in joints:
            d = point_line_distance(point, self.points[j], self.directions[j])
            if d > self.tol.distance:
                raise self.fail(
                    f"axes {_joints(joints)} do not meet in a point ({what}): axis {j + 1} passes "
                    f"{d:.3g} m from the nearest common point (distance_tolerance {self.tol.distance:g} m)"
                )
            worst = max(worst, d)
        for j in joints:
            self.points[j] = point
        self._record(f"axes {_joints(joints)} meet at {what}", worst, "m")
        return point

    def point_off_axis(self, point: FloatArray, j: int, why: str) -> None:
        """Require ``point`` not to lie on axis j (``why`` completes the message)."""
        d = point_line_distance(point, self.points[j], self.directions[j])
        if d <= self.tol.distance:
            raise self.fail(f"{why}: the point lies {d:.3g} m from axis {j + 1}")

    def finish(self) -> IdealAxes:
        """The idealised axes and a note describing the match."""
        approximate = self.deviation > self.tol.exact
        if approximate:
            note = (
                f"approximate geometry: {'; '.join(self._deviations)}; closed-form answers for the "
                "idealised axes are refined by Newton–Raphson on the true chain"
            )
        else:
            note = "exact geometry: " + "; ".join(self._relations)
        return IdealAxes(
            directions=self.directions.copy(),
            points=self.points.copy(),
            home=np.array(self.chain.home),
            scale=self.axes.scale,
            deviation=self.deviation,
            approximate=approximate,
            note=note,
        )
