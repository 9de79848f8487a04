"""The :class:`Chain`: an immutable open-chain kinematic model in product-of-exponentials form."""

from __future__ import annotations

import enum
import math
import os
import threading
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import TYPE_CHECKING, Any, Literal, TypeVar

import numpy as np
from numpy.typing import NDArray

from ._geometry import Inertial, Visual
from ._kinematics import PoEModel, kernels
from ._lie import _adjoint, _inverse
from ._validate import as_float_array, choice, require_finite, transform_batch, transform_single
from .errors import InputError, InvalidScrewError, ShapeError, UnknownNameError
from .typing import ArrayLike, FloatArray, Frame, FrameLike, JacobianFrame, JacobianFrameLike

if TYPE_CHECKING:
    from .collision import CollisionChecker
    from .ik._base import IKBatchResult, IKResult, IKSolutions, IKSolutionsBatch, IKSolver
    from .ik._dispatch import SolverMatch

__all__ = ["Chain", "Ellipsoid", "Ellipsoids", "JointType", "Mimic"]
_V = TypeVar("_V")

#: Accepted deviation of ‖ω‖ (revolute) or ‖v‖ (prismatic) from 1 in a screw row.
UNIT_SCREW_TOLERANCE = 1e-6
_FRAMES: tuple[Frame, Frame] = ("space", "body")
_JACOBIAN_FRAMES: tuple[JacobianFrame, ...] = ("space", "body", "world")
_BOTTOM_ROW = np.array([0.0, 0.0, 0.0, 1.0])
_BOTTOM_ROW.setflags(write=False)
_IDENTITY = np.eye(4)
_IDENTITY.setflags(write=False)
# Codes of the Jacobian frames in the kernels (robokin._kernels._poe.SPACE, BODY, WORLD).
_FORM_CODE: dict[str, int] = {"space": 0, "body": 1, "world": 2}
_FLOAT64 = np.dtype(np.float64)
_TIP_JACOBIANS: tuple[Callable[..., bool], ...] = ()


_DISPATCH: ModuleType | None = None


def _dispatch() -> ModuleType:
    """:mod:`robokin.ik._dispatch`, imported on the first solve and kept (it imports the chain).

    A function-level ``import`` statement costs microseconds per call; the solvers' entry points
    are called in loops.
    """
    global _DISPATCH
    if _DISPATCH is None:
        from .ik import _dispatch as module

        _DISPATCH = module
    return _DISPATCH


def _tip_jacobians() -> tuple[Callable[..., bool], ...]:
    """The tip-Jacobian kernels indexed by frame code (compiled kernels, loaded on first use)."""
    global _TIP_JACOBIANS
    if not _TIP_JACOBIANS:
        poe = kernels()
        _TIP_JACOBIANS = (poe.packed_space_jacobian, poe.packed_body_jacobian, poe.packed_world_jacobian)
    return _TIP_JACOBIANS


# Mimic multipliers within this of an integer turn their follower by whole turns.
_WHOLE_TURNS = 1e-12
# Guards the first computation of memoised data (Chain._cached). One lock for all chains keeps
# chains picklable; re-entrant because a factory may itself look up memoised data.
_CACHE_LOCK = threading.RLock()


class JointType(str, enum.Enum):
    """Kind of a chain joint: revolute (angle [rad]) or prismatic (displacement [m])."""

    REVOLUTE = "revolute"
    PRISMATIC = "prismatic"

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class Mimic:
    """A moving joint that follows a chain variable: ``q_joint = multiplier · q[master] + offset``.

    Attributes:
        joint: Index of the moving joint (row of ``Chain.screws_space``).
        master: Index of the chain variable it follows (entry of ``q``).
        multiplier: Factor applied to the master's value.
        offset: Added to the product [rad or m].
    """

    joint: int
    master: int
    multiplier: float = 1.0
    offset: float = 0.0


Measure = Literal["yoshikawa", "condition", "min_singular_value"]
"""Manipulability measure of :meth:`Chain.manipulability` (MR §5.4)."""
Part = Literal["full", "linear", "angular"]
"""Rows of the Jacobian a measure uses: all six, the three of v, or the three of ω."""
EllipsoidKind = Literal["velocity", "force"]
"""Manipulability (velocity) or force ellipsoid (MR §5.4)."""
_MEASURES: tuple[Measure, ...] = ("yoshikawa", "condition", "min_singular_value")
_PARTS: tuple[Part, ...] = ("full", "linear", "angular")
_ELLIPSOID_KINDS: tuple[EllipsoidKind, ...] = ("velocity", "force")
_ROWS = {"full": slice(0, 6), "angular": slice(0, 3), "linear": slice(3, 6)}


@dataclass(frozen=True, eq=False)
class Ellipsoid:
    """An ellipsoid {c + A·diag(r)·u : ‖u‖ ≤ 1} of MR §5.4, batched like the configurations.

    Attributes:
        center: ``(..., 3)`` centre: the point whose velocity the linear part describes (the link
            origin for ``frame="world"`` or ``"body"``, the base origin for ``"space"``), in the
            coordinates of the Jacobian's frame (zero for ``"body"``) [m].
        axes: ``(..., 3, 3)`` unit principal axes as columns, in the Jacobian frame's axes.
        radii: ``(..., 3)`` semi-axis lengths, largest first, along the columns of ``axes``:
            singular values σᵢ of the Jacobian part for a velocity ellipsoid [m/s or rad/s per
            unit joint speed], 1/σᵢ for a force ellipsoid [N or N·m per unit joint torque]
            (inf along a singular direction).
    """

    center: FloatArray
    axes: FloatArray
    radii: FloatArray

    def __post_init__(self) -> None:
        for name in ("center", "axes", "radii"):
            object.__setattr__(self, name, _readonly(getattr(self, name)))


@dataclass(frozen=True, eq=False)
class Ellipsoids:
    """The linear and angular ellipsoids of :meth:`Chain.ellipsoids`.

    Attributes:
        linear: Ellipsoid of the linear rows (v) of the Jacobian.
        angular: Ellipsoid of the angular rows (ω).
        kind: ``"velocity"`` (A = J Jᵀ, radii σᵢ) or ``"force"`` (B = (J Jᵀ)⁻¹, radii 1/σᵢ).
        frame: The Jacobian frame used.
    """

    linear: Ellipsoid
    angular: Ellipsoid
    kind: EllipsoidKind
    frame: JacobianFrame


def _readonly(array: FloatArray) -> FloatArray:
    out = np.array(array, dtype=np.float64)
    out.setflags(write=False)
    return out


def _validate_screws(screws: ArrayLike, tolerance: float) -> tuple[FloatArray, tuple[JointType, ...]]:
    s = as_float_array(screws, "screws")
    if s.ndim != 2 or s.shape[1] != 6 or s.shape[0] == 0:
        raise ShapeError(
            "screws", s.shape, "(n, 6) with n ≥ 1: one row (ω, v) per joint (MR's Slist transposed)"
        )
    require_finite(s, "screws")
    s = s.copy()
    types = []
    for i, row in enumerate(s):
        nw, nv = math.hypot(*row[:3].tolist()), math.hypot(*row[3:].tolist())  # (no overflow)
        if abs(nw - 1.0) <= tolerance:
            row[:3] /= nw
            types.append(JointType.REVOLUTE)
        elif nw <= tolerance:
            if abs(nv - 1.0) > tolerance:
                raise InvalidScrewError(i, row, f"ω = 0 but ‖v‖ = {nv:.6g}")
            row[:3] = 0.0
            row[3:] /= nv
            types.append(JointType.PRISMATIC)
        else:
            raise InvalidScrewError(i, row, f"‖ω‖ = {nw:.6g}")
    return s, tuple(types)


def _limits(value: ArrayLike | None, n: int, name: str, default: float) -> FloatArray:
    if value is None:
        return np.full(n, default)
    limits = as_float_array(value, name)
    if limits.ndim == 0:
        limits = np.full(n, float(limits))
    if limits.shape != (n,):
        raise ShapeError(name, limits.shape, f"({n},): one value per joint, or a scalar")
    if np.isnan(limits).any():
        raise InputError(f"{name} contains NaN; use ±inf for a joint without limits")
    return limits.copy()


class Chain:
    """An open chain of revolute and prismatic joints, T(θ) = e^[S₁]θ₁ ⋯ e^[Sₙ]θₙ M (MR eq. 4.14).

    Build one with :meth:`from_screws` (or ``from_urdf``). A chain is immutable: its arrays are
    returned read-only, and it can be shared between threads.

    Conventions:
        * Joint vectors ``q`` have shape ``(n,)`` or ``(..., n)`` in the order of
          :attr:`joint_names`, in [rad] for revolute and [m] for prismatic joints.
        * Screws and twists are ordered (ω, v); a screw list is ``(n, 6)``, one row per joint
          (Modern Robotics' ``Slist``/``Blist`` are the transpose, one column per joint).
        * Transforms are ``(..., 4, 4)``; ``T_base_tip`` maps tip coordinates to base coordinates.
        * Jacobians are ``(..., 6, n)`` with rows (ω, v), in the space (base) or body (link)
          frame, or world-aligned (the link origin's velocity in base axes; see :meth:`jacobian`).
        * :attr:`link_names` are in kinematic order: the base, the frames along the chain, the tip.

    Derived chains: :meth:`with_tool` and :meth:`with_base` move the tip or the base by a fixed
    transform, keeping everything else (names, limits, visuals, inertials, analytic solver).
    """

    __slots__ = (
        "_base",
        "_cache",
        "_collisions",
        "_home",
        "_inertials",
        "_jacobian_shape",
        "_joint_names",
        "_joint_types",
        "_link_index",
        "_link_levels",
        "_link_locals",
        "_link_names",
        "_links",
        "_lower",
        "_metadata",
        "_mimic_matrix",
        "_mimic_offset",
        "_mimics",
        "_model",
        "_moving_names",
        "_packed",
        "_screws_body",
        "_screws_space",
        "_single_shape",
        "_tip",
        "_upper",
        "_variable_joints",
        "_velocity",
        "_visuals",
        "_warnings",
    )

    def __init__(
        self,
        screws_space: FloatArray,
        home: FloatArray,
        *,
        joint_names: Sequence[str],
        joint_types: Sequence[JointType],
        lower: FloatArray,
        upper: FloatArray,
        velocity: FloatArray | None = None,
        mimics: Sequence[Mimic] = (),
        moving_names: Sequence[str] | None = None,
        links: Mapping[str, tuple[int, FloatArray]] | None = None,
        base: str = "base",
        tip: str = "tip",
        visuals: Sequence[Visual] = (),
        inertials: Sequence[Inertial] = (),
        warnings: Sequence[str] = (),
        metadata: Mapping[str, object] | None = None,
        collisions: Sequence[Visual] = (),
    ) -> None:
        """Assemble a chain from validated parts; use :meth:`from_screws` or ``from_urdf``.

        Args:
            screws_space: ``(m, 6)`` unit space screws of all moving joints, m ≥ n.
            home: ``(4, 4)`` home pose of the tip, ``T_base_tip`` at q = 0.
            joint_names: n variable names.
            joint_types: Type of each of the m moving joints.
            lower: ``(n,)`` lower limits.
            upper: ``(n,)`` upper limits.
            velocity: ``(n,)`` velocity limits [rad/s or m/s], inf when unknown.
            mimics: Moving joints that follow a variable; every other moving joint is a variable,
                in order.
            moving_names: Names of the m moving joints (default: the variable names).
            links: Extra named frames: name → (number k of moving joints before it, ``(4, 4)``
                home pose ``T_base_link``).
            base: Name of the base frame.
            tip: Name of the tip frame.
            visuals: Visual geometry of the frames in ``links`` (and base/tip).
            inertials: Mass properties of the frames in ``links``.
            collisions: Collision geometry of the frames in ``links`` (a URDF's ``<collision>``
                elements), in the same form as visuals.
            warnings: Problems found while building the chain that do not affect kinematics
                (for example mesh files that could not be found).
            metadata: Free-form information kept with the chain (source file, …).
        """
        m = screws_space.shape[0]
        n = len(joint_names)
        self._screws_space = _readonly(screws_space)
        self._home = _readonly(home)
        self._screws_body = _readonly((_adjoint(_inverse(home)) @ screws_space.T).T)
        self._model = PoEModel.build(self._screws_space, self._home)
        self._packed = self._model.packed
        self._single_shape = (len(joint_names),)
        self._jacobian_shape = (6, m)
        self._joint_names = tuple(joint_names)
        self._joint_types = tuple(joint_types)
        self._moving_names = tuple(moving_names) if moving_names is not None else self._joint_names
        self._lower = _readonly(lower)
        self._upper = _readonly(upper)
        self._velocity = _readonly(velocity if velocity is not None else np.full(n, np.inf))
        followers = {mm.joint for mm in mimics}
        variables = [j for j in range(m) if j not in followers]
        if len(variables) != n:
            raise InputError(
                f"{m} moving joints with {len(followers)} mimic joints leave "
                f"{len(variables)} variables, not {n}"
            )
        self._variable_joints = tuple(variables)
        self._mimics = tuple(mimics)
        if mimics:
            matrix = np.zeros((m, n))
            offset = np.zeros(m)
            for var, j in enumerate(variables):
                matrix[j, var] = 1.0
            for mm in mimics:
                matrix[mm.joint, mm.master] = mm.multiplier
                offset[mm.joint] = mm.offset
            self._mimic_matrix: FloatArray | None = _readonly(matrix)
            self._mimic_offset: FloatArray | None = _readonly(offset)
        else:
            self._mimic_matrix = None
            self._mimic_offset = None
        self._base = base
        self._tip = tip
        # Each named frame is R_k · L, with R_k the running product after k moving joints.
        frames: dict[str, tuple[int, FloatArray | None]] = {
            base: (0, _readonly(_inverse(self._model.first_frame))),
            tip: (m, None),
        }
        for name, (k, pose) in (links or {}).items():
            if name in (base, tip):
                continue
            local = _inverse(self._model.axis_frames[k]) @ pose
            local.setflags(write=False)
            frames[name] = (k, local)
        self._links = frames
        # Kinematic order: the base, the other frames by the number of joints before them (in the
        # order given among equals), the tip last.
        middle = sorted((name for name in frames if name not in (base, tip)), key=lambda x: frames[x][0])
        self._link_names = (base, *middle, tip) if tip != base else (base, *middle)
        self._link_index = {name: i for i, name in enumerate(self._link_names)}
        # The same frames as kernel input: joints before each frame, and its constant factor.
        levels = np.array([frames[name][0] for name in self._link_names], dtype=np.intp)
        locals_ = np.empty((len(self._link_names), 4, 4))
        for i, name in enumerate(self._link_names):
            fixed = frames[name][1]
            locals_[i] = _IDENTITY if fixed is None else fixed
        levels.setflags(write=False)
        locals_.setflags(write=False)
        self._link_levels: NDArray[np.intp] = levels
        self._link_locals: FloatArray = locals_
        for link in [v.link for v in (*visuals, *collisions)] + [i.link for i in inertials]:
            if link not in self._link_index:
                raise UnknownNameError("link", link, self._link_names)
        self._visuals = tuple(visuals)
        self._collisions = tuple(collisions)
        self._inertials = tuple(inertials)
        self._warnings = tuple(warnings)
        self._metadata = dict(metadata or {})
        self._cache: dict[object, Any] = {}

    def _cached(self, key: object, factory: Callable[[], _V]) -> _V:
        """Memoise derived data (prepared solvers); the chain's model itself never changes.

        Thread-safe: the first caller runs ``factory`` while holding a lock, so concurrent
        first calls wait for it and every caller gets the same object.
        """
        try:
            value: _V = self._cache[key]
        except KeyError:
            with _CACHE_LOCK:
                if key in self._cache:
                    value = self._cache[key]
                else:
                    value = factory()
                    self._cache[key] = value
        return value

    @property
    def periodic(self) -> NDArray[np.bool_]:
        """``(n,)`` True for the variables a 2π shift of which leaves every frame unchanged (read-only).

        That is a revolute variable whose joint has no screw pitch and whose mimic followers are
        zero-pitch revolute joints turning by whole multiples of it. Solvers may wrap these
        (and only these) by multiples of 2π.
        """
        return self._cached("periodic", self._find_periodic)

    def _periodic(self) -> NDArray[np.bool_]:
        """The same as :attr:`periodic` (kept for callers written before it was public)."""
        return self.periodic

    def _find_periodic(self) -> NDArray[np.bool_]:
        model = self._model
        rotary = model.revolute & (model.pitch == 0.0)
        n = self.dof
        matrix = np.eye(n) if self._mimic_matrix is None else self._mimic_matrix
        out = np.zeros(n, dtype=bool)
        for j in range(n):
            factors = matrix[:, j]
            moved = factors != 0.0
            whole = np.abs(factors[moved] - np.round(factors[moved])) <= _WHOLE_TURNS
            out[j] = bool(moved.any() and rotary[moved].all() and whole.all())
        out.setflags(write=False)
        return out

    # ------------------------------------------------------------------ construction

    @classmethod
    def from_screws(
        cls,
        screws: ArrayLike,
        home: ArrayLike,
        frame: FrameLike = "space",
        *,
        joint_names: Sequence[str] | None = None,
        lower: ArrayLike | None = None,
        upper: ArrayLike | None = None,
        velocity_limits: ArrayLike | None = None,
        unit_tolerance: float = UNIT_SCREW_TOLERANCE,
    ) -> Chain:
        """Build a chain from screw axes and a home pose (MR §4.1.1 space form, §4.1.3 body form).

        Args:
            screws: ``(n, 6)`` screw axes, one row (ω, v) per joint; this is the transpose of
                Modern Robotics' ``Slist``/``Blist``. ‖ω‖ = 1 makes a revolute joint; ω = 0 with
                ‖v‖ = 1 a prismatic joint.
            home: ``(4, 4)`` home pose M = ``T_base_tip`` at q = 0.
            frame: ``"space"`` if the screws are expressed in the base frame at home, ``"body"``
                if in the tip frame.
            joint_names: n unique names (default ``joint1`` … ``jointn``).
            lower: ``(n,)`` lower joint limits [rad or m] (default −inf).
            upper: ``(n,)`` upper joint limits [rad or m] (default +inf).
            velocity_limits: ``(n,)`` joint speed limits [rad/s or m/s] (default inf).
            unit_tolerance: Accepted deviation from a unit screw, in [0, 0.5); rows within it are
                normalised.

        Returns:
            The chain, with base frame ``"base"`` and tip frame ``"tip"``.

        Raises:
            ShapeError: ``screws`` is not ``(n, 6)`` or ``home`` not ``(4, 4)``.
            NonFiniteError: NaN or infinity in ``screws`` or ``home``.
            InvalidScrewError: A row is not a unit screw.
            NotSE3Error: ``home`` is not a rigid transform.
            OptionError: ``frame`` is neither ``"space"`` nor ``"body"``.
            InputError: Bad names or limits.
        """
        form = choice(frame, "frame", _FRAMES)
        real = isinstance(unit_tolerance, (int, float, np.integer, np.floating))
        if isinstance(unit_tolerance, bool) or not (real and 0.0 <= unit_tolerance < 0.5):
            raise InputError(f"unit_tolerance must be a number in [0, 0.5); got {unit_tolerance!r}")
        s, types = _validate_screws(screws, float(unit_tolerance))
        m_home = transform_batch(home, "home")
        if m_home.shape != (4, 4):
            raise ShapeError("home", m_home.shape, "(4, 4)")
        m_home = _orthonormalised(m_home)
        n = s.shape[0]
        if form == "body":
            s = (_adjoint(m_home) @ s.T).T
        names = _joint_names(joint_names, n)
        lo = _limits(lower, n, "lower", -np.inf)
        hi = _limits(upper, n, "upper", np.inf)
        bad = np.flatnonzero(lo > hi)
        if bad.size:
            j = int(bad[0])
            raise InputError(f"joint {names[j]!r} has lower limit {lo[j]} > upper limit {hi[j]}")
        vel = _limits(velocity_limits, n, "velocity_limits", np.inf)
        return cls(s, m_home, joint_names=names, joint_types=types, lower=lo, upper=hi, velocity=vel)

    @classmethod
    def from_urdf(
        cls,
        source: str | os.PathLike[str],
        base: str | None = None,
        tip: str | None = None,
        *,
        package_dirs: Mapping[str, str | os.PathLike[str]] | None = None,
        collision_from_visual: bool = False,
        tool: ArrayLike | None = None,
        tool_name: str = "tcp",
    ) -> Chain:
        """Build the chain from ``base`` to ``tip`` of a URDF (parsed with yourdfpy).

        Fixed joints are folded into the home pose and screws; revolute, continuous and prismatic
        joints become variables; mimic joints follow their master.

        Args:
            source: Path of a ``.urdf`` file, or the URDF XML text itself.
            base: Base link (default: the URDF's root link).
            tip: Tip link (default: the single leaf below ``base``).
            package_dirs: Folder of each ROS package, for ``package://`` mesh references.
            collision_from_visual: Use a link's visual geometry as its collision geometry when
                the link has no ``<collision>`` element (off by default: such a link has none).
            tool: ``(4, 4)`` pose ``T_tip_tool`` of a tool frame in the tip link's frame; the
                chain then ends at that frame, named ``tool_name`` (see :meth:`with_tool`).
            tool_name: Name of the tool frame when ``tool`` is given.

        Returns:
            The chain; its :attr:`link_names` cover every link rigidly attached to the path.

        Raises:
            URDFError: The file is missing, malformed, xacro, or describes no usable chain.
            UnknownNameError: ``base`` or ``tip`` is not a link of the URDF.
            UnsupportedJointError: A planar or floating joint lies on the path.
        """
        from ._urdf import chain_from_urdf

        chain = chain_from_urdf(
            source, base, tip, package_dirs=package_dirs, collision_from_visual=collision_from_visual
        )
        return chain if tool is None else chain.with_tool(tool, name=tool_name)

    # ------------------------------------------------------------------ derived chains

    def _parts(self) -> dict[str, Any]:
        """The constructor arguments that rebuild this chain (home poses of the named frames)."""
        axis_frames = self._model.axis_frames
        links = {
            name: (k, axis_frames[k] @ local)
            for name, (k, local) in self._links.items()
            if local is not None and name != self._base
        }
        return {
            "screws_space": np.array(self._screws_space),
            "home": np.array(self._home),
            "joint_names": self._joint_names,
            "joint_types": self._joint_types,
            "lower": self._lower,
            "upper": self._upper,
            "velocity": self._velocity,
            "mimics": self._mimics,
            "moving_names": self._moving_names,
            "links": links,
            "base": self._base,
            "tip": self._tip,
            "visuals": self._visuals,
            "inertials": self._inertials,
            "warnings": self._warnings,
            "metadata": dict(self._metadata),
            "collisions": self._collisions,
        }

    def _new_frame_name(self, name: object, what: str) -> str:
        if not isinstance(name, str) or not name:
            raise InputError(f"the {what} frame's name must be a non-empty string; got {name!r}")
        if name in self._link_index:
            raise InputError(
                f"the {what} frame's name {name!r} is already a frame of the chain; choose another "
                f"(frames: {', '.join(self._link_names)})"
            )
        return name

    def with_tool(self, T_tip_tool: ArrayLike, name: str = "tcp") -> Chain:
        """A copy of the chain whose tip is a tool frame fixed to the current tip.

        The new chain's :meth:`fk` (and :meth:`jacobian`, :meth:`ik`) refer to the tool frame
        ``T_base_tool = T_base_tip · T_tip_tool``; the old tip stays a named frame. Joints, limits,
        visuals, collisions, inertials, mimic joints, warnings and metadata are kept, and the
        analytic solver family is unchanged (a fixed tool offset does not change the joint axes).
        This is what a URDF with the tool added as a fixed joint below the tip would give.

        Args:
            T_tip_tool: ``(4, 4)`` pose of the tool frame in the current tip frame.
            name: Name of the tool frame (the new :attr:`tip_link`); must be new to the chain.

        Returns:
            The new chain; ``metadata["T_tip_tool"]`` holds ``T_tip_tool`` (composed with any earlier tool).

        Raises:
            ShapeError, NonFiniteError, NotSE3Error: ``T_tip_tool`` is not a rigid transform.
            InputError: ``name`` is empty or already a frame of the chain.
        """
        tool = _orthonormalised(_single_transform(T_tip_tool, "T_tip_tool"))
        new = self._new_frame_name(name, "tool")
        parts = self._parts()
        m = self._model.dof
        links = {**parts["links"], self._tip: (m, np.array(self._home))}  # (the old order kept)
        earlier = self._metadata.get("T_tip_tool")
        tool_total = tool if not isinstance(earlier, np.ndarray) else earlier @ tool
        parts.update(
            home=self._home @ tool,
            links=links,
            tip=new,
            metadata={**parts["metadata"], "T_tip_tool": _readonly(tool_total)},
        )
        return Chain(**parts)

    def with_base(self, T_world_base: ArrayLike, name: str = "world") -> Chain:
        """A copy of the chain placed in a new base frame ``name``.

        Every pose and space quantity of the new chain is expressed in the new frame:
        ``fk_new(q) = T_world_base · fk(q)``, space screws ``S' = Ad(T_world_base) S`` (MR
        Proposition 3.21), and targets of :meth:`ik` are ``T_world_target``. The old base stays
        a named frame; everything else is kept as by :meth:`with_tool`.

        Args:
            T_world_base: ``(4, 4)`` pose of the current base in the new base frame.
            name: Name of the new base frame (the new :attr:`base_link`); must be new to the chain.

        Returns:
            The new chain; ``metadata["T_world_base"]`` holds ``T_world_base`` (composed with any
            earlier one).

        Raises:
            ShapeError, NonFiniteError, NotSE3Error: ``T_world_base`` is not a rigid transform.
            InputError: ``name`` is empty or already a frame of the chain.
        """
        placement = _orthonormalised(_single_transform(T_world_base, "T_world_base"))
        new = self._new_frame_name(name, "base")
        parts = self._parts()
        links = {self._base: (0, placement)}
        for link, (k, pose) in parts["links"].items():
            links[link] = (k, placement @ pose)
        earlier = self._metadata.get("T_world_base")
        base_total = placement if not isinstance(earlier, np.ndarray) else placement @ earlier
        parts.update(
            screws_space=(_adjoint(placement) @ self._screws_space.T).T,
            home=placement @ self._home,
            links=links,
            base=new,
            metadata={**parts["metadata"], "T_world_base": _readonly(base_total)},
        )
        return Chain(**parts)

    # ------------------------------------------------------------------ properties

    @property
    def dof(self) -> int:
        """Number n of joint variables."""
        return len(self._joint_names)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Names of the joint variables, in the order of ``q``."""
        return self._joint_names

    @property
    def joint_types(self) -> tuple[JointType, ...]:
        """Type of each joint variable."""
        return tuple(self._joint_types[i] for i in self._variable_joints)

    @property
    def lower(self) -> FloatArray:
        """``(n,)`` lower joint limits [rad or m], −inf where unlimited (read-only)."""
        return self._lower

    @property
    def upper(self) -> FloatArray:
        """``(n,)`` upper joint limits [rad or m], +inf where unlimited (read-only)."""
        return self._upper

    @property
    def velocity_limits(self) -> FloatArray:
        """``(n,)`` joint speed limits [rad/s or m/s], inf where unknown (read-only)."""
        return self._velocity

    @property
    def home(self) -> FloatArray:
        """``(4, 4)`` home pose M = ``T_base_tip`` at q = 0 (read-only)."""
        return self._home

    @property
    def screws_space(self) -> FloatArray:
        """``(m, 6)`` screw axes (ω, v) of the moving joints in the base frame at home (read-only).

        m equals :attr:`dof` unless mimic joints follow other joints.
        """
        return self._screws_space

    @property
    def screws_body(self) -> FloatArray:
        """``(m, 6)`` screw axes (ω, v) of the moving joints in the tip frame at home (read-only)."""
        return self._screws_body

    @property
    def base_link(self) -> str:
        """Name of the base frame."""
        return self._base

    @property
    def tip_link(self) -> str:
        """Name of the tip frame (the one :meth:`fk` returns by default)."""
        return self._tip

    @property
    def link_names(self) -> tuple[str, ...]:
        """Names of every frame :meth:`fk` and :meth:`link_frames` can evaluate, in kinematic order.

        The base first, then the other frames by the number of moving joints between the base and
        them (in the URDF's order among equals), the tip last.
        """
        return self._link_names

    @property
    def visuals(self) -> tuple[Visual, ...]:
        """Visual geometry of the links (empty for chains built from screws)."""
        return self._visuals

    @property
    def collisions(self) -> tuple[Visual, ...]:
        """Collision geometry of the chain's links (URDF ``<collision>``), empty when none."""
        return self._collisions

    @property
    def inertials(self) -> tuple[Inertial, ...]:
        """Mass properties of the links that have them (empty for chains built from screws)."""
        return self._inertials

    @property
    def warnings(self) -> tuple[str, ...]:
        """Problems found while loading that do not affect kinematics (e.g. missing meshes)."""
        return self._warnings

    @property
    def moving_joint_names(self) -> tuple[str, ...]:
        """Names of the m moving joints (the rows of :attr:`screws_space`), mimic joints included."""
        return self._moving_names

    @property
    def poe_model(self) -> PoEModel:
        """The factored product-of-exponentials constants that the compiled kernels evaluate.

        For solver implementations: ``first_frame`` G₁, ``steps`` Kₖ, ``revolute`` and
        ``pitch`` of the m moving joints (read-only arrays; see ``robokin._kinematics.PoEModel``),
        with T_base_tip(θ) = G₁ Z(θ₁)K₁ ⋯ Z(θₘ)Kₘ evaluated at the moving joints' values
        (:attr:`mimic_map`). Everyday code wants :meth:`fk` and :meth:`jacobian` instead.
        """
        return self._model

    @property
    def mimic_map(self) -> tuple[FloatArray, FloatArray] | None:
        """The affine map from the n joint variables to the m moving joints, or None.

        Returns:
            ``(A, b)``, ``(m, n)`` and ``(m,)`` read-only, with θ_moving = A θ + b, when mimic
            joints follow other joints; None when the moving joints are the variables themselves.
        """
        if self._mimic_matrix is None or self._mimic_offset is None:
            return None
        return self._mimic_matrix, self._mimic_offset

    def frame_placement(self, link: str | None = None) -> tuple[int, FloatArray]:
        """Where a frame sits on the chain, in the terms of :attr:`poe_model`.

        Args:
            link: Name of the frame (default: the tip); see :attr:`link_names`.

        Returns:
            ``(k, T_k_link)``: the number k of moving joints before the frame and its constant
            ``(4, 4)`` pose (read-only) in the running frame R_k = G₁ Z(θ₁)K₁ ⋯ Z(θₖ)Kₖ of the
            product of exponentials, so that ``T_base_link(θ) = R_k(θ) T_k_link``.

        Raises:
            UnknownNameError: ``link`` is not a frame of the chain.
        """
        k, local = self._link(link)
        return k, _IDENTITY if local is None else local

    def link_parent_joint(self, link: str) -> int:
        """Number of moving joints between the base and ``link`` (0 for links fixed to the base).

        Raises:
            UnknownNameError: ``link`` is not a frame of the chain.
        """
        return self._link(link)[0]

    @property
    def metadata(self) -> Mapping[str, object]:
        """Information about where the chain came from (read-only view)."""
        return dict(self._metadata)

    def __repr__(self) -> str:
        types = "".join("R" if t is JointType.REVOLUTE else "P" for t in self.joint_types)
        return f"Chain(dof={self.dof}, joints={types}, base={self._base!r}, tip={self._tip!r})"

    # ------------------------------------------------------------------ evaluation

    def _internal(self, q: ArrayLike) -> tuple[FloatArray, tuple[int, ...]]:
        """Validate q and map it to the m moving joints: ``(m,)`` or ``(N, m)`` plus batch shape."""
        arr = q if type(q) is np.ndarray and q.dtype == np.float64 else as_float_array(q, "q")
        n = self.dof
        if arr.shape == (n,):
            # Scalar code: the quickest check for short vectors, and free of numpy warnings.
            if not all(map(math.isfinite, arr.tolist())):
                require_finite(arr, "q")
            batch: tuple[int, ...] = ()
        else:
            if arr.ndim == 0 or arr.shape[-1] != n:
                raise ShapeError("q", arr.shape, f"({n},) or (..., {n}) joint values")
            require_finite(arr, "q")
            batch = arr.shape[:-1]
            arr = arr.reshape(-1, n)
        if self._mimic_matrix is not None:
            return arr @ self._mimic_matrix.T + self._mimic_offset, batch
        if not arr.flags.carray:
            # The kernels are compiled for writable C-contiguous arrays only (one specialisation).
            arr = arr.copy()
        return arr, batch

    def _single(self, q: ArrayLike) -> FloatArray | None:
        """One configuration ``(n,)`` as kernel input ``(m,)``, or None for any other shape.

        The finiteness check is left to the kernel (it reports non-finite values); on a report the
        caller runs :meth:`_internal`, which raises the input error.
        """
        arr = q if type(q) is np.ndarray and q.dtype is _FLOAT64 else as_float_array(q, "q")
        if arr.shape != self._single_shape:
            return None
        if self._mimic_matrix is not None:
            mapped: FloatArray = self._mimic_matrix.dot(arr) + self._mimic_offset
            return mapped
        if not arr.flags.carray:
            arr = arr.copy()  # the kernels are compiled for writable C-contiguous arrays only
        return arr

    def _link(self, link: str | None) -> tuple[int, FloatArray | None]:
        if link is None:
            return self._links[self._tip]
        try:
            return self._links[link]
        except (KeyError, TypeError):
            in_file = self._metadata.get("urdf_links")  # every link of the URDF (from_urdf)
            if isinstance(link, str) and isinstance(in_file, tuple) and link in in_file:
                raise UnknownNameError(
                    "link",
                    link,
                    self._link_names,
                    reason=(
                        f"link {link!r} is not between base {self._base!r} and tip {self._tip!r}: it is "
                        "in the URDF, but neither on this chain nor fixed to it; load a chain whose "
                        "path includes it (Chain.from_urdf(source, base, tip))."
                    ),
                ) from None
            raise UnknownNameError("link", str(link), self._link_names) from None

    def fk(self, q: ArrayLike, link: str | None = None) -> FloatArray:
        """Forward kinematics: the pose ``T_base_link`` of the tip (or of ``link``).

        Args:
            q: ``(n,)`` or ``(..., n)`` joint values [rad or m].
            link: Name of the frame to return (default: the tip); see :attr:`link_names`.

        Returns:
            ``(4, 4)`` or ``(..., 4, 4)`` homogeneous transforms.

        Raises:
            ShapeError: ``q`` does not end in n values.
            NonFiniteError: ``q`` holds NaN or infinity.
            UnknownNameError: ``link`` is not a frame of the chain.
        """
        k, local = self._links[self._tip] if link is None else self._link(link)
        packed = self._packed
        qi = self._single(q)
        if qi is not None:
            out = np.empty((4, 4))
            if local is None:
                finite = kernels().packed_tip_pose(packed, qi, out)
            else:
                finite = kernels().packed_frame_pose(packed, qi, k, local, out)
            if not finite:
                self._internal(q)  # raises the error that names the bad input
            return out
        qi, batch = self._internal(q)
        poses = np.empty((qi.shape[0], 4, 4))
        kernels().packed_frame_pose_batch(packed, qi, k, _IDENTITY if local is None else local, poses)
        return poses.reshape(*batch, 4, 4)

    def link_frames(self, q: ArrayLike) -> FloatArray:
        """Poses ``T_base_link`` of every frame in :attr:`link_names`.

        Args:
            q: ``(n,)`` or ``(..., n)`` joint values.

        Returns:
            ``(L, 4, 4)`` or ``(..., L, 4, 4)`` transforms, in the order of :attr:`link_names`.
        """
        count = len(self._link_names)
        qi = self._single(q)
        if qi is not None:  # one configuration: one kernel call, the finiteness check inside it
            frames = np.empty((count, 4, 4))
            if not kernels().packed_link_poses(
                self._packed, qi, self._link_levels, self._link_locals, frames
            ):
                self._internal(q)  # raises the error that names the bad input
            return frames
        qi, batch = self._internal(q)
        qb = qi.reshape(-1, qi.shape[-1])
        out = np.empty((qb.shape[0], count, 4, 4))
        kernels().packed_link_poses_batch(self._model.packed, qb, self._link_levels, self._link_locals, out)
        return out.reshape(*batch, count, 4, 4)

    def joint_frames(self, q: ArrayLike) -> FloatArray:
        """Current frame of every moving joint: z along its axis, origin on the axis.

        At q = 0 the origin of joint k's frame is the point of its axis closest to the base
        origin. Column 2 is the joint's unit axis (the ω of its space screw, or the direction of
        travel of a prismatic joint).

        Args:
            q: ``(n,)`` or ``(..., n)`` joint values.

        Returns:
            ``(m, 4, 4)`` or ``(..., m, 4, 4)`` transforms ``T_base_jointk``.
        """
        qi, batch = self._internal(q)
        qb = qi.reshape(-1, qi.shape[-1])
        m = self._model.dof
        out = np.empty((qb.shape[0], m, 4, 4))
        kernels().packed_running_frames_batch(self._model.packed, qb, out)
        return out.reshape(*batch, m, 4, 4)

    def jacobian(
        self, q: ArrayLike, frame: JacobianFrameLike = "space", link: str | None = None
    ) -> FloatArray:
        """Geometric Jacobian with rows (ω, v) (MR §5.1.1 space, §5.1.2 body).

        ``J @ q_dot`` is the twist of the tip (or ``link``):

        * ``frame="space"``: in the base frame, v being the velocity of the point at the base
          origin (MR's space Jacobian J_s);
        * ``frame="body"``: in the link's own frame, v being the velocity of the link origin in
          link axes (MR's body Jacobian J_b);
        * ``frame="world"``: ω and the velocity of the link origin, both in base axes:
          ``J_w = [[I, 0], [−[p], I]] J_s = diag(R, R) J_b`` with (R, p) the link pose. This is
          roboticstoolbox's ``jacob0`` and pinocchio's ``LOCAL_WORLD_ALIGNED`` Jacobian, whose
          rows are ordered (v, ω): ``J_rtb = np.vstack((J_w[3:], J_w[:3]))``.

        Args:
            q: ``(n,)`` or ``(..., n)`` joint values.
            frame: ``"space"``, ``"body"`` or ``"world"``.
            link: Frame whose twist is wanted (default: the tip).

        Returns:
            ``(6, n)`` or ``(..., 6, n)``.

        Raises:
            OptionError: ``frame`` is not ``"space"``, ``"body"`` or ``"world"``.
            ShapeError, NonFiniteError, UnknownNameError: As for :meth:`fk`.
        """
        if link is None and frame.__class__ is str:
            # The common call, with the least Python per call: the tip, a frame given as a string.
            code = _FORM_CODE.get(frame)
            qi = None if code is None else self._single(q)
            if code is not None and qi is not None:
                jac = np.empty(self._jacobian_shape)
                if not (_TIP_JACOBIANS or _tip_jacobians())[code](self._packed, qi, jac):
                    self._internal(q)  # raises the error that names the bad input
                return jac if self._mimic_matrix is None else jac.dot(self._mimic_matrix)
        return self._pose_and_jacobian(q, frame, link)[1]

    def fk_jacobian(
        self, q: ArrayLike, frame: JacobianFrameLike = "space", link: str | None = None
    ) -> tuple[FloatArray, FloatArray]:
        """Pose and Jacobian of the tip (or ``link``) in one pass, cheaper than two calls.

        Args:
            q: ``(n,)`` or ``(..., n)`` joint values.
            frame: ``"space"``, ``"body"`` or ``"world"`` (for the Jacobian; see :meth:`jacobian`).
            link: Frame of interest (default: the tip).

        Returns:
            ``(T_base_link, J)``: ``(..., 4, 4)`` and ``(..., 6, n)``, as :meth:`fk` and
            :meth:`jacobian` would return them.
        """
        return self._pose_and_jacobian(q, frame, link)

    def _pose_and_jacobian(
        self, q: ArrayLike, frame: JacobianFrameLike, link: str | None
    ) -> tuple[FloatArray, FloatArray]:
        code = _FORM_CODE[_frame(frame)]
        k, local = self._links[self._tip] if link is None else self._link(link)
        packed = self._packed
        m = packed.shape[0] - 1
        qi = self._single(q)
        if qi is not None:
            t = np.empty((4, 4))
            jac = np.empty((6, m))
            if local is None:
                finite = kernels().packed_tip_jacobian(packed, qi, code, t, jac)
            else:
                finite = kernels().packed_frame_jacobian(packed, qi, k, local, code, t, jac)
            if not finite:
                self._internal(q)  # raises the error that names the bad input
            return t, jac if self._mimic_matrix is None else jac.dot(self._mimic_matrix)
        qi, batch = self._internal(q)
        count = qi.shape[0]
        t = np.empty((count, 4, 4))
        jac = np.empty((count, 6, m))
        kernels().packed_frame_jacobian_batch(
            packed, qi, k, _IDENTITY if local is None else local, code, t, jac
        )
        if self._mimic_matrix is not None:
            jac = jac @ self._mimic_matrix
        return t.reshape(*batch, 4, 4), jac.reshape(*batch, 6, self.dof)

    # ------------------------------------------------------------------ inverse kinematics

    def ik(
        self,
        T_base_target: ArrayLike,
        q0: ArrayLike | None = None,
        *,
        solver: str | IKSolver = "auto",
        collision: CollisionChecker | None = None,
        **options: Any,
    ) -> IKResult:
        """Inverse kinematics for one target pose of the tip.

        With ``solver="auto"`` an analytic solver is used when one matches the chain's geometry
        (returning the solution nearest ``q0``), otherwise the robust numerical solver.

        Args:
            T_base_target: ``(4, 4)`` target pose of the tip in the base frame.
            q0: ``(n,)`` initial guess / preferred configuration.
            solver: ``"auto"``, a registered solver name (see ``robokin.ik.solver_names()``), or
                a prepared solver instance.
            collision: A :class:`robokin.collision.CollisionChecker` of this chain: the answer is
                then collision-free (the nearest collision-free branch of an analytic solver, or
                restarts and null-space steps of a numerical one); a target reached only in
                collision gives ``success=False`` (see :func:`robokin.collision.collision_free_ik`
                for its options ``collision_restarts``, ``collision_seed``, ``nullspace_steps``).
            **options: Settings passed to the solver (tolerances, iteration caps, …).

        Returns:
            An :class:`~robokin.ik.IKResult`; ``success`` is False (with the best attempt) when the
            target is not reached.

        Raises:
            ShapeError, NonFiniteError, NotSE3Error: Bad target or seed.
            UnknownNameError: Unknown solver name.
            NotApplicable: The named solver does not apply to this chain.
        """
        if collision is not None:
            from .collision import collision_free_ik

            return collision_free_ik(self, T_base_target, q0, collision, solver=solver, **options)
        solve_one = _dispatch().solve_one

        return solve_one(self, T_base_target, q0, solver, options)

    def ik_batch(
        self,
        T_base_target: ArrayLike,
        q0: ArrayLike | None = None,
        *,
        solver: str | IKSolver = "auto",
        **options: Any,
    ) -> IKBatchResult:
        """Inverse kinematics for ``(..., 4, 4)`` targets, with ``q0`` shared ``(n,)`` or ``(..., n)``.

        Returns:
            An :class:`~robokin.ik.IKBatchResult` with the targets' batch shape.
        """
        solve_batch = _dispatch().solve_batch

        return solve_batch(self, T_base_target, q0, solver, options)

    def ik_all(
        self,
        T_base_target: ArrayLike,
        *,
        solver: str | IKSolver = "auto",
        collision: CollisionChecker | None = None,
        collision_free_only: bool = False,
        free: ArrayLike | None = None,
        free_joint: int | Literal["sew"] | None = None,
        **options: Any,
    ) -> IKSolutions | IKSolutionsBatch:
        """Every IK solution of one target, or of a stack of targets (all branches).

        Args:
            T_base_target: ``(4, 4)`` target pose of the tip, or ``(N, 4, 4)`` targets.
            solver: As for :meth:`ik`; a stack of targets needs an analytic solver (every
                branch of every target in one vectorised call).
            collision: A :class:`robokin.collision.CollisionChecker` of this chain: every
                solution's ``in_collision`` flag is filled.
            collision_free_only: With ``collision``, drop the colliding solutions (for a stack,
                their slots become empty).
            free: For a 7R arm: the value of the free parameter, the locked joint's angle [rad]
                (one value, or ``(N,)`` for a stack of targets); every solution with that joint
                at that value is returned, by the ``free-joint`` solver
                (:class:`~robokin.ik.analytic.FreeJointSolver`). Default with ``free_joint``:
                the joint's reference value (0, or the limit nearest it).
            free_joint: 0-based index of the joint used as the free parameter (default: chosen
                automatically, stated in :meth:`solver_report` of the ``free-joint`` solver), or
                ``"sew"`` for a 7R arm with a spherical shoulder and wrist: then ``free`` is the
                shoulder–elbow–wrist angle ψ [rad] (:class:`~robokin.ik.analytic.SEWAngleSolver`).
            **options: Settings passed to the solver.

        Returns:
            For one target an :class:`~robokin.ik.IKSolutions` with ``(k, n)`` solutions, their
            labels and flags; for ``(N, 4, 4)`` targets an :class:`~robokin.ik.IKSolutionsBatch`
            with one slot per branch label (``valid`` says which slots hold a solution).

        Raises:
            ShapeError, NonFiniteError, NotSE3Error: Bad target.
            UnknownNameError: Unknown solver name.
            NotApplicable: A stack of targets with a solver that has no batched form of
                ``ik_all`` (the numerical solvers: call :meth:`ik_all` per target instead).
            InputError: ``collision_free_only`` without ``collision``.
        """
        if free is not None or free_joint is not None:
            solutions = self._ik_all_free(T_base_target, solver, free, free_joint, options)
        else:
            solutions = self._ik_all(T_base_target, solver, options)
        if collision is None:
            if collision_free_only is not False:
                raise InputError("collision_free_only=True needs collision=CollisionChecker(chain, ...)")
            return solutions
        from .collision import flag_solutions

        result: IKSolutions | IKSolutionsBatch = flag_solutions(
            collision, solutions, collision_free_only=collision_free_only
        )
        return result

    def _free_joint_solver(
        self, solver: str | IKSolver, free_joint: int | Literal["sew"] | None, options: dict[str, Any]
    ) -> Any:
        """The prepared ``free-joint`` solver (``solver`` must be "auto" or "free-joint")."""
        from .ik._dispatch import resolve_solver

        if isinstance(solver, str) and solver not in ("auto", "free-joint"):
            raise InputError(
                f"free= and free_joint= need solver='free-joint' (or 'auto'); got solver={solver!r}"
            )
        if not isinstance(solver, str) and solver.name != "free-joint":
            raise InputError(f"free= and free_joint= need the 'free-joint' solver; got {solver.name!r}")
        if isinstance(solver, str):
            settings = dict(options) if free_joint is None else {**options, "free_joint": free_joint}
            return resolve_solver(self, "free-joint", settings)
        return solver

    def _ik_all_free(
        self,
        T_base_target: ArrayLike,
        solver: str | IKSolver,
        free: ArrayLike | None,
        free_joint: int | Literal["sew"] | None,
        options: dict[str, Any],
    ) -> IKSolutions | IKSolutionsBatch:
        prepared = self._free_joint_solver(solver, free_joint, options)
        if isinstance(T_base_target, np.ndarray) and T_base_target.shape == (4, 4):
            # One target: the scalar checks (the same ones; any failure raises transform_batch's
            # error). The solver reads the target without keeping or changing it.
            targets = transform_single(T_base_target, "T_base_target")
        else:
            targets = transform_batch(T_base_target, "T_base_target")
        if targets.ndim == 2:
            single: IKSolutions = prepared.solve_all(targets, free=free)
            return single
        if targets.ndim != 3:
            raise ShapeError("T_base_target", targets.shape, "(4, 4) or (N, 4, 4): one target or a stack")
        stacked: IKSolutionsBatch = prepared.solve_all_batch(targets, free)
        return stacked

    def self_motion(
        self,
        T_base_target: ArrayLike,
        samples: int = 64,
        *,
        free_joint: int | Literal["sew"] | None = None,
        **options: Any,
    ) -> Any:
        """Self-motion of a 7R arm: the solutions of one target as the free parameter sweeps its range.

        Args:
            T_base_target: ``(4, 4)`` target pose of the tip.
            samples: Number of free-parameter values, evenly over the free joint's range.
            free_joint: 0-based index of the joint used as the free parameter (default: chosen
                automatically, as for :meth:`ik_all` with ``free=``), or ``"sew"`` to sweep the
                shoulder–elbow–wrist angle ψ of a 7R arm with a spherical shoulder and wrist.
            **options: Settings of the ``free-joint`` solver and its 6R solver.

        Returns:
            A :class:`robokin.ik.analytic.SelfMotion`: the sampled parameter values and the
            solution curves continued across them (drawable as an animation in the viewer).

        Raises:
            NotApplicable: The chain is not a 7R arm that a locked joint reduces to a solvable 6R arm.
            ShapeError, NonFiniteError, NotSE3Error: Bad target.
        """
        prepared = self._free_joint_solver("free-joint", free_joint, options)
        return prepared.self_motion(transform_single(T_base_target, "T_base_target"), samples)

    def _ik_all(
        self, T_base_target: ArrayLike, solver: str | IKSolver, options: dict[str, Any]
    ) -> IKSolutions | IKSolutionsBatch:
        dispatch = _dispatch()
        resolve_solver, solve_all = dispatch.resolve_solver, dispatch.solve_all

        # One target (the usual call): dispatch's solve_all validates it (dtype, finiteness, SE(3)).
        # The shape test skips a conversion here for the common ndarray; anything else is converted
        # (and its dtype checked) to tell one target from a stack.
        one = isinstance(T_base_target, np.ndarray) and T_base_target.shape == (4, 4)
        if one or as_float_array(T_base_target, "T_base_target").ndim < 3:
            return solve_all(self, T_base_target, solver, options)
        targets = transform_batch(T_base_target, "T_base_target")
        if targets.ndim != 3:
            raise ShapeError("T_base_target", targets.shape, "(4, 4) or (N, 4, 4): one target or a stack")
        prepared = resolve_solver(self, solver, options, every=True)
        solve_all_batch = getattr(prepared, "solve_all_batch", None)
        if solve_all_batch is None:
            from .ik._base import NotApplicable

            raise NotApplicable(
                prepared.name,
                f"it gives every solution of one target at a time, and ik_all on {targets.shape[0]} "
                f"stacked targets needs an analytic solver (this chain's: "
                f"{self.analytic_solver or 'none'}); call ik_all per target",
            )
        result: IKSolutionsBatch = solve_all_batch(targets.copy())
        return result

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """Joint-space mass matrix M(θ) = Σᵢ Jᵢᵀ Gᵢ Jᵢ of the links' inertials (MR §8.3, eq. 8.59).

        Args:
            q: ``(n,)`` or ``(..., n)`` joint values [rad or m].

        Returns:
            ``(n, n)`` or ``(..., n, n)`` symmetric positive semi-definite matrices.

        Raises:
            InputError: The chain carries no inertial data (:attr:`inertials` is empty).
            ShapeError, NonFiniteError: Bad ``q``.
        """
        from .ik._velocity import mass_matrix

        return mass_matrix(self, q)

    # ------------------------------------------------------------------ manipulability

    def _singular_values(
        self, q: ArrayLike, frame: JacobianFrameLike, part: object, link: str | None
    ) -> tuple[FloatArray, int]:
        rows = _ROWS[choice(part, "part", _PARTS)]
        jac = self._pose_and_jacobian(q, frame, link)[1][..., rows, :]
        sigma = np.asarray(np.linalg.svd(jac, compute_uv=False), dtype=np.float64)
        return sigma, int(jac.shape[-2])

    def manipulability(
        self,
        q: ArrayLike,
        measure: Measure | str = "yoshikawa",
        *,
        frame: JacobianFrameLike = "world",
        part: Part | str = "full",
        link: str | None = None,
    ) -> FloatArray:
        """Manipulability of the tip (or ``link``) from the singular values σ of the Jacobian.

        With r the number of rows used (``part``) and σ₁ ≥ … ≥ σᵣ (missing ones zero when the chain
        has fewer than r joints):

        * ``"yoshikawa"``: √det(J Jᵀ) = σ₁⋯σᵣ, proportional to the volume of the manipulability
          ellipsoid (MR §5.4's μ₃); 0 at a singularity.
        * ``"condition"``: σ₁/σᵣ ≥ 1 (MR's μ₁; its μ₂ is the square), inf at a singularity.
        * ``"min_singular_value"``: σᵣ, the distance to the nearest singular Jacobian.

        The linear and angular parts have their own units; ``"full"`` mixes them (meaningful for
        comparing configurations of one arm, not across arms of different sizes). Body and world
        frames give the same values (they differ by a rotation); the space frame's linear part
        describes the point at the base origin, not the tip.

        Args:
            q: ``(n,)`` or ``(..., n)`` joint values.
            measure: ``"yoshikawa"``, ``"condition"`` or ``"min_singular_value"``.
            frame: Frame of the Jacobian, as for :meth:`jacobian` (default ``"world"``).
            part: ``"full"`` (6 rows), ``"linear"`` (v rows) or ``"angular"`` (ω rows).
            link: Frame of interest (default: the tip).

        Returns:
            ``()`` (a 0-d array; ``float()`` of it is the number) or ``(...)`` values.

        Raises:
            OptionError: Unknown ``measure``, ``frame`` or ``part``.
            ShapeError, NonFiniteError, UnknownNameError: As for :meth:`fk`.
        """
        kind = choice(measure, "measure", _MEASURES)
        sigma, r = self._singular_values(q, frame, part, link)
        if sigma.shape[-1] < r:  # fewer joints than rows: the missing singular values are zero
            sigma = np.concatenate((sigma, np.zeros((*sigma.shape[:-1], r - sigma.shape[-1]))), axis=-1)
        smallest = sigma[..., -1]
        if kind == "yoshikawa":
            out = np.prod(sigma, axis=-1)
        elif kind == "min_singular_value":
            out = smallest.copy()
        else:
            largest = sigma[..., 0]
            zero = smallest == 0.0
            out = np.where(zero, np.inf, largest / np.where(zero, 1.0, smallest))
        return np.asarray(out, dtype=np.float64)

    def ellipsoids(
        self,
        q: ArrayLike,
        kind: EllipsoidKind | str = "velocity",
        *,
        frame: JacobianFrameLike = "world",
        link: str | None = None,
    ) -> Ellipsoids:
        """Manipulability (velocity) and force ellipsoids of the tip (or ``link``) (MR §5.4).

        For each 3-row part J₃ (linear v rows, angular ω rows) of the Jacobian, with SVD
        J₃ = U Σ Vᵀ: the velocity ellipsoid {J₃ q̇ : ‖q̇‖ ≤ 1} has axes U and radii σᵢ (the
        eigenvalues of A = J₃J₃ᵀ are σᵢ²); the force ellipsoid {f : ‖J₃ᵀ f‖ ≤ 1} of the
        wrenches that unit joint torques can balance has the same axes and radii 1/σᵢ.

        Args:
            q: ``(n,)`` or ``(..., n)`` joint values.
            kind: ``"velocity"`` or ``"force"``.
            frame: Frame of the Jacobian, as for :meth:`jacobian` (default ``"world"``: axes in
                base axes, centred at the link origin, ready to draw in the base frame).
            link: Frame of interest (default: the tip).

        Returns:
            The linear and angular :class:`Ellipsoid` s (radii largest first).

        Raises:
            OptionError: Unknown ``kind`` or ``frame``.
            ShapeError, NonFiniteError, UnknownNameError: As for :meth:`fk`.
        """
        which = choice(kind, "kind", _ELLIPSOID_KINDS)
        form = _frame(frame)
        pose, jac = self._pose_and_jacobian(q, form, link)
        center = np.array(pose[..., :3, 3]) if form == "world" else np.zeros((*pose.shape[:-2], 3))
        parts = []
        for rows in (_ROWS["linear"], _ROWS["angular"]):
            u, sigma, _ = np.linalg.svd(jac[..., rows, :], full_matrices=True)
            if sigma.shape[-1] < 3:
                sigma = np.concatenate((sigma, np.zeros((*sigma.shape[:-1], 3 - sigma.shape[-1]))), axis=-1)
            if which == "force":
                zero = sigma == 0.0
                radii = np.where(zero, np.inf, 1.0 / np.where(zero, 1.0, sigma))[..., ::-1]
                u = u[..., ::-1]
            else:
                radii = sigma
            parts.append(Ellipsoid(center=center, axes=u, radii=radii))
        return Ellipsoids(linear=parts[0], angular=parts[1], kind=which, frame=form)

    @property
    def analytic_solver(self) -> str | None:
        """Name of the analytic solver ``solver="auto"`` matched to this chain, or None.

        ``auto`` uses it for :meth:`ik` and :meth:`ik_batch` where it matches exactly, and for
        :meth:`ik_all` always; on approximate geometry (a match within tolerance, which refines
        every leaf on the true chain) one solution per target is the numerical default's, which
        is faster there (:meth:`solver_report` says so). None also where a complete closed form
        or search that ``auto`` keeps for :meth:`ik_all` only matches (:meth:`solver_report`
        names it).
        """
        from .ik._dispatch import analytic_matches

        _, chosen = analytic_matches(self)
        return None if chosen is None else chosen.name

    def solver_report(self) -> tuple[SolverMatch, ...]:
        """For every registered analytic solver: whether it matches this chain, and why (not).

        A match's reason says how it matched (exactly or approximately) and, for the complete
        closed forms that ``solver="auto"`` takes only for every solution (``ik_all``), which
        solver ``ik`` and ``ik_all`` use.
        """
        from .ik._dispatch import solver_report

        return solver_report(self)


def _frame(frame: JacobianFrameLike) -> JacobianFrame:
    if frame.__class__ is str:  # the fast path for the literals
        if frame == "space":
            return "space"
        if frame == "body":
            return "body"
        if frame == "world":
            return "world"
    return choice(frame, "frame", _JACOBIAN_FRAMES)


def _single_transform(value: ArrayLike, name: str) -> FloatArray:
    t = transform_batch(value, name)
    if t.shape != (4, 4):
        raise ShapeError(name, t.shape, "(4, 4): one homogeneous transform")
    return t


def _orthonormalised(t: FloatArray) -> FloatArray:
    """Project the rotation block onto SO(3) (removes rounding in user-written matrices)."""
    u, _, vt = np.linalg.svd(t[:3, :3])
    out = t.copy()
    out[:3, :3] = u @ vt
    out[3] = _BOTTOM_ROW
    return out


def _joint_names(names: Sequence[str] | None, n: int) -> tuple[str, ...]:
    if names is None:
        return tuple(f"joint{i + 1}" for i in range(n))
    if isinstance(names, str):
        raise InputError(f"joint_names must be a sequence of {n} strings, not one string; got {names!r}")
    try:
        result = tuple(names)
    except TypeError:
        raise InputError(f"joint_names must be a sequence of {n} strings; got {names!r}") from None
    if len(result) != n or not all(isinstance(x, str) and x for x in result):
        raise InputError(f"joint_names must be {n} non-empty strings; got {result!r}")
    if len(set(result)) != n:
        raise InputError(f"joint_names must be unique; got {result!r}")
    return result
