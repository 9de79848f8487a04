"""What the subcommands share: the parser class, value types, loading a robot, and formatting.

Only the standard library, numpy and the light part of robokin are imported here: the solvers,
the URDF reader and the viewer are imported inside the functions that need them, so that a
command pays only for what it uses.
"""

from __future__ import annotations

import argparse
import math
import os
import re
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, NoReturn, Protocol, TextIO

import numpy as np

from .. import robots
from .._chain import Chain, JointType
from .._lie import (
    ROTATION_SNAP,
    quaternion_to_rotation,
    rotation_to_quaternion,
    rotation_to_rpy,
    rpy_to_rotation,
)
from .._lie import snap_rotation as _snap
from .._validate import transform_batch
from ..errors import InputError, RobokinError, UnknownNameError
from ..typing import FloatArray

if TYPE_CHECKING:
    from ..ik import IKResult, IKSolutions

#: Exit status of every user error (as argparse uses for bad usage).
EXIT_USAGE = 2
#: Slack [rad or m] of the "in_limits" column for single answers (rounding at a limit).
LIMIT_SLACK = 1e-9

_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


# Library messages name Python arguments; on the command line they are flags.
_FLAG_WORDING = (
    (re.compile(r"\btip=\.\.\."), "--tip LINK"),
    (re.compile(r"\btip=('[^']*')"), r"--tip \1"),
    (re.compile(r"\bbase=\.\.\."), "--base LINK"),
    (re.compile(r"\bbase=('[^']*')"), r"--base \1"),
    (re.compile(r"package_dirs=\{'([^']+)': \.\.\.\}"), r"--package \1=DIR"),
    (re.compile(r"\bpackage_dirs\b"), "--package"),
    (re.compile(r"\bT_base_target\b"), "the target"),
)


def cli_wording(message: str) -> str:
    """A library message with its Python argument names replaced by the command-line flags."""
    for pattern, flag in _FLAG_WORDING:
        message = pattern.sub(flag, message)
    return message


class CommandError(RobokinError):
    """A command-line request that cannot be carried out (one line on stderr, exit status 2)."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line on stderr (exit status 2)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        # Let "-1e-3" be a number, not an option (argparse's own pattern misses exponents).
        self._negative_number_matcher = _NUMBER

    def error(self, message: str) -> NoReturn:
        """Print ``message`` as one line and exit with status 2."""
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


class Runner(Protocol):
    """The function a subcommand runs: parsed arguments in, exit status out."""

    def __call__(self, args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
        """Carry out the command, writing results on ``out`` and notes on ``err``."""
        ...


# ---------------------------------------------------------------------------- parsing values


def number(text: str) -> float:
    """A finite decimal number from the command line (argparse ``type``)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def positive(kind: type[int] | type[float]) -> Callable[[str], Any]:
    """An argparse ``type`` accepting a finite value of ``kind`` greater than zero."""

    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not a{'n integer' if kind is int else ' number'}"
            ) from None
        if not math.isfinite(value) or value <= 0:
            raise argparse.ArgumentTypeError(f"{text!r} must be positive")
        return value

    return parse


def count(text: str) -> int:
    """A whole number ≥ 0 from the command line (argparse ``type``)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return value


def package(text: str) -> tuple[str, str]:
    """``NAME=DIR`` of ``--package`` (argparse ``type``)."""
    name, sep, folder = text.partition("=")
    if not sep or not name or not folder:
        raise argparse.ArgumentTypeError(f"expected NAME=DIR (the folder of a ROS package); got {text!r}")
    if not os.path.isdir(os.path.expanduser(folder)):
        raise argparse.ArgumentTypeError(f"--package {name}={folder}: the folder does not exist")
    return name, folder


def robot_arguments(p: Parser, *, chain: bool = True) -> None:
    """The robot (name or URDF path) and, for commands that build a chain, ``--base``/``--tip``."""
    p.add_argument("robot", help=f"a bundled robot ({', '.join(robots.names())}) or the path of a URDF file")
    if chain:
        p.add_argument("--base", metavar="LINK", help="base link (default: the URDF's root link)")
        p.add_argument("--tip", metavar="LINK", help="tip link (default: the single leaf below the base)")
    p.add_argument(
        "--package",
        action="append",
        type=package,
        metavar="NAME=DIR",
        help="folder of a ROS package, for package:// mesh files (repeatable)",
    )


def digits_argument(p: Parser) -> None:
    """``--digits N``: decimals of printed numbers."""
    p.add_argument(
        "--digits", type=int, default=6, choices=range(1, 17), metavar="N", help="decimals (default 6)"
    )


def robot_source(args: argparse.Namespace) -> str:
    """The URDF path of ``args.robot``: a bundled robot's file, or the path given."""
    spec: str = args.robot
    if spec in robots.names():
        return str(robots.path(spec))
    if os.path.exists(spec) or spec.lower().endswith((".urdf", ".xml", ".xacro")) or os.sep in spec:
        return spec
    unknown = UnknownNameError("robot", spec, robots.names())
    raise CommandError(f"{unknown}; or give the path of a URDF file")


def load(args: argparse.Namespace) -> Chain:
    """The chain of ``args.robot`` from ``--base`` to ``--tip``; errors name those flags."""
    packages = dict(args.package) if args.package else None
    try:
        if args.robot in robots.names():
            return robots.load(args.robot, args.base, args.tip, package_dirs=packages)
        return Chain.from_urdf(robot_source(args), args.base, args.tip, package_dirs=packages)
    except UnknownNameError as exc:
        flag = {args.tip: "--tip", args.base: "--base"}.get(exc.name)
        if flag is None:
            raise
        raise CommandError(f"{flag} {exc.name!r}: {exc}") from None


def revolute(chain: Chain) -> np.ndarray:
    """``(n,)`` True for the revolute joints."""
    return np.array([t is JointType.REVOLUTE for t in chain.joint_types])


def joint_values(values: Sequence[float], degrees: bool, chain: Chain, what: str) -> FloatArray:
    """Joint values from the command line, revolute ones converted from degrees if asked."""
    q = np.array(values, dtype=np.float64)
    if q.shape != (chain.dof,):
        names = " ".join(chain.joint_names)
        raise CommandError(f"{what} needs {chain.dof} joint values ({names}); got {q.size}")
    return np.where(revolute(chain), np.radians(q), q) if degrees else q


def snap_rotation(T: FloatArray, what: str, err: TextIO) -> FloatArray:
    """Project a nearly orthonormal rotation block onto SO(3), saying so on ``err``.

    Matrices farther than :data:`~robokin._lie.ROTATION_SNAP` from a rotation are checked as
    they are, and refused with the flag's name in the message.
    """
    snapped, deviation = _snap(T, ROTATION_SNAP)
    if not np.array_equal(snapped, T):
        err.write(
            f"robokin: note: {what} is not exactly a rotation (deviation {deviation:.1e}); "
            "using the nearest one\n"
        )
    return transform_batch(snapped, what)


def pose(position: Sequence[float], rotation: FloatArray) -> FloatArray:
    """The ``(4, 4)`` transform of a position and a rotation matrix."""
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, 3] = position
    return T


def quaternion(wxyz: Sequence[float], what: str) -> FloatArray:
    """The rotation matrix of a quaternion (w, x, y, z); errors name the flag ``what``."""
    try:
        return quaternion_to_rotation(np.asarray(wxyz, dtype=np.float64))
    except InputError as exc:
        raise CommandError(f"{what} {exc}") from None


def rpy(values: Sequence[float], degrees: bool) -> FloatArray:
    """URDF roll-pitch-yaw (fixed axes x, y, z) from the command line, in degrees if asked."""
    angles = np.radians(values) if degrees else np.asarray(values, dtype=np.float64)
    return rpy_to_rotation(angles)


def target_from_numbers(values: Sequence[float], degrees: bool, what: str, err: TextIO) -> FloatArray:
    """A pose from 6 (x y z roll pitch yaw), 7 (x y z qw qx qy qz) or 16 (row-major) numbers."""
    if len(values) == 6:
        return pose(values[:3], rpy(values[3:], degrees))
    if len(values) == 7:
        return pose(values[:3], quaternion(values[3:], what))
    if len(values) == 16:
        return snap_rotation(np.array(values, dtype=np.float64).reshape(4, 4), what, err)
    raise CommandError(
        f"{what} takes 6 numbers (x y z roll pitch yaw), 7 (x y z qw qx qy qz) or 16 (a 4x4 matrix, "
        f"row by row); got {len(values)}"
    )


# ---------------------------------------------------------------------------- formatting


def num(value: float, digits: int) -> str:
    """``value`` with ``digits`` decimals; values that round to zero print without a sign."""
    return f"{round(float(value), digits) + 0.0:.{digits}f}"


def row(values: FloatArray, digits: int) -> str:
    """Numbers in fixed-width columns."""
    return "  ".join(f"{num(v, digits):>{digits + 4}}" for v in np.atleast_1d(values))


def table(header: Sequence[str] | None, rows: Sequence[Sequence[str]]) -> str:
    """Columns padded to their widest cell; columns of numbers are right-aligned."""
    cells = ([list(header)] if header is not None else []) + [list(r) for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(cells[0]))]

    def numeric(text: str) -> bool:
        try:
            float(text)
        except ValueError:
            return False
        return True

    right = [bool(rows) and all(numeric(r[i]) for r in rows) for i in range(len(widths))]
    lines = []
    for r in cells:
        parts = [c.rjust(w) if ra else c.ljust(w) for c, w, ra in zip(r, widths, right, strict=True)]
        lines.append("  ".join(parts).rstrip())
    return "\n".join(lines)


def joint_header(chain: Chain, degrees: bool) -> list[str]:
    """Column titles ``name[unit]`` of the joints."""
    units = [("deg" if degrees else "rad") if t is JointType.REVOLUTE else "m" for t in chain.joint_types]
    return [f"{name}[{unit}]" for name, unit in zip(chain.joint_names, units, strict=True)]


def display_q(chain: Chain, q: FloatArray, degrees: bool) -> FloatArray:
    """Joint values as printed: revolute ones in degrees if asked."""
    return np.where(revolute(chain), np.degrees(q), q) if degrees else np.asarray(q)


def pose_lines(T: FloatArray, name: str, digits: int, degrees: bool) -> list[str]:
    """A transform, its position, URDF rpy and quaternion, one per line."""
    angles = rotation_to_rpy(T[:3, :3])
    if degrees:
        angles = np.degrees(angles)
    quat = rotation_to_quaternion(T[:3, :3])
    unit = "deg" if degrees else "rad"
    lines = [f"{name} ="]
    lines += ["  " + row(r, digits) for r in T]
    lines.append(f"position [m]:              {row(T[:3, 3], digits)}")
    lines.append(f"rpy [{unit}] (fixed x, y, z): {row(angles, digits)}")
    lines.append(f"quaternion (w, x, y, z):   {row(quat, digits)}")
    return lines


def solutions_table(chain: Chain, solutions: IKSolutions, digits: int, degrees: bool) -> str:
    """One row per IK solution: label, joint values, errors, limits and flags."""
    header = ["#", "label", *joint_header(chain, degrees), "pos_err[m]", "rot_err[rad]", "in_limits", "flags"]
    rows = []
    for i in range(len(solutions)):
        flags = [
            name
            for name, on in (("singular", solutions.singular[i]), ("refined", solutions.refined[i]))
            if on
        ]
        rows.append(
            [
                str(i),
                "/".join(solutions.labels[i]) or "-",
                *(num(v, digits) for v in display_q(chain, solutions.q[i], degrees)),
                f"{solutions.position_error[i]:.1e}",
                f"{solutions.orientation_error[i]:.1e}",
                "yes" if solutions.within_limits[i] else "no",
                ",".join(flags) or "-",
            ]
        )
    return table(header, rows)


def as_solutions(chain: Chain, result: IKResult) -> IKSolutions:
    """One IK answer as a one-row :class:`~robokin.ik.IKSolutions` (for the table)."""
    from ..ik import IKSolutions

    inside = (result.q >= chain.lower - LIMIT_SLACK) & (result.q <= chain.upper + LIMIT_SLACK)
    return IKSolutions(
        q=result.q[None],
        labels=(result.label,),
        singular=[result.singular],
        within_limits=[bool(np.all(inside))],
        position_error=np.array([result.position_error]),
        orientation_error=np.array([result.orientation_error]),
        solver=result.solver,
        refined=[result.refined],
    )


def all_solutions(chain: Chain, target: FloatArray, solver: str = "auto", **options: Any) -> IKSolutions:
    """Every IK solution of one ``(4, 4)`` target (or ``(3,)`` position with ``task="position"``)."""
    from ..ik import IKSolutions

    solutions = chain.ik_all(target, solver=solver, **options)
    if not isinstance(solutions, IKSolutions):  # (only a stack of targets gives a batch)
        raise CommandError(f"expected one target, got an array of shape {np.shape(target)}")
    return solutions
