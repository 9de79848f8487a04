"""The ``robokin`` command: bundled robots, FK, IK, the viewer and the demo.

Nothing in the library imports this module; it sits on top of everything else. User errors (an
unknown robot, bad numbers, a malformed URDF, an unreachable target, the wrong number of joint
values) print one line on stderr and exit with status 2, never a traceback; ``--verbose`` adds
the traceback. Run ``robokin --help`` or ``robokin COMMAND --help`` for the options.
"""

from __future__ import annotations

import argparse
import csv
import io
import math
import os
import re
import sys
import time
import traceback
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, NoReturn, TextIO

import numpy as np

from . import robots
from ._chain import Chain, JointType
from .errors import RobokinError, UnknownNameError
from .ik import IKResult, IKSolutions, get_solver, solver_names
from .typing import FloatArray

__all__ = ["main"]

#: Exit status of every user error (as argparse uses for bad usage).
EXIT_USAGE = 2
#: Largest deviation from orthonormality of a typed-in rotation that is silently projected onto
#: SO(3) (rounded matrices such as 0.866 for cos 30°); larger ones are rejected by the library.
ROTATION_SNAP = 1e-3
#: File the demo writes when no browser can be opened and no ``--html`` is given.
DEMO_HTML = "robokin-demo.html"
#: Targets solved per call of ``Chain.ik_batch`` by ``ik --targets`` (the progress bar's step).
TARGET_CHUNK = 128
#: Candidate configurations the demo draws when it picks its target.
DEMO_CANDIDATES = 64

_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


class CommandError(RobokinError):
    """A command-line request that cannot be carried out (one line on stderr, exit status 2)."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line on stderr (exit status 2)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        # Let "-1e-3" be a number, not an option (argparse's own pattern misses exponents).
        self._negative_number_matcher = _NUMBER

    def error(self, message: str) -> NoReturn:
        """Print ``message`` as one line and exit with status 2."""
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


# ---------------------------------------------------------------------------- parsing values


def _number(text: str) -> float:
    """A finite decimal number from the command line (argparse ``type``)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _package(text: str) -> tuple[str, str]:
    """``NAME=DIR`` of ``--package`` (argparse ``type``)."""
    name, sep, folder = text.partition("=")
    if not sep or not name or not folder:
        raise argparse.ArgumentTypeError(f"expected NAME=DIR (the folder of a ROS package); got {text!r}")
    return name, folder


def _load(args: argparse.Namespace) -> Chain:
    """The chain of ``args.robot``: a bundled robot by name, or a URDF file by path."""
    spec: str = args.robot
    packages = dict(args.package) if args.package else None
    if spec in robots.names():
        return robots.load(spec, args.base, args.tip, package_dirs=packages)
    if os.path.exists(spec) or spec.lower().endswith((".urdf", ".xml", ".xacro")) or os.sep in spec:
        return Chain.from_urdf(spec, args.base, args.tip, package_dirs=packages)
    unknown = UnknownNameError("robot", spec, robots.names())
    raise CommandError(f"{unknown}; or give the path of a URDF file")


def _revolute(chain: Chain) -> FloatArray:
    return np.array([t is JointType.REVOLUTE for t in chain.joint_types])


def _joint_values(values: Sequence[float], degrees: bool, chain: Chain, what: str) -> FloatArray:
    """Joint values from the command line, revolute ones converted from degrees if asked."""
    q = np.array(values, dtype=np.float64)
    if q.shape != (chain.dof,):
        names = " ".join(chain.joint_names)
        raise CommandError(f"{what} needs {chain.dof} joint values ({names}); got {q.size}")
    return np.where(_revolute(chain), np.radians(q), q) if degrees else q


def _snap_rotation(T: FloatArray, what: str, err: TextIO) -> FloatArray:
    """Project a nearly orthonormal rotation block onto SO(3), saying so on ``err``."""
    r = T[:3, :3]
    deviation = float(np.abs(r.T @ r - np.eye(3)).max())
    if deviation <= 1e-9 or deviation > ROTATION_SNAP or np.linalg.det(r) <= 0.0:
        return T  # exact, or so far off that the library's own error message is the answer
    u, _, vt = np.linalg.svd(r)
    out = T.copy()
    out[:3, :3] = u @ vt
    err.write(
        f"robokin: note: {what} is not exactly a rotation (deviation {deviation:.1e}); "
        "using the nearest one\n"
    )
    return out


def _pose(position: Sequence[float], rotation: FloatArray) -> FloatArray:
    T = np.eye(4)
    T[:3, :3] = rotation
    T[:3, 3] = position
    return T


def _quaternion(wxyz: Sequence[float], what: str) -> FloatArray:
    """The rotation matrix of a quaternion (w, x, y, z), normalised first."""
    norm = math.hypot(*wxyz)
    if norm < 1e-9:
        raise CommandError(f"{what} (w, x, y, z) = {tuple(wxyz)} has zero length; give a unit quaternion")
    w, x, y, z = (v / norm for v in wxyz)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _rpy(rpy: Sequence[float], degrees: bool) -> FloatArray:
    """URDF roll-pitch-yaw: R = Rz(yaw) Ry(pitch) Rx(roll), about the fixed axes x, y, z."""
    roll, pitch, yaw = np.radians(rpy) if degrees else np.asarray(rpy, dtype=np.float64)
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))  # fmt: skip
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _rpy_of(r: FloatArray) -> FloatArray:
    """Roll, pitch, yaw [rad] of a rotation matrix (inverse of :func:`_rpy`, pitch in [−π/2, π/2])."""
    pitch = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
    if math.hypot(r[0, 0], r[1, 0]) < 1e-12:  # pitch = ±π/2: only roll ∓ yaw is defined; take yaw = 0
        return np.array([math.atan2(r[0, 1] * (1.0 if pitch > 0 else -1.0), r[1, 1]), pitch, 0.0])
    return np.array([math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0])])


def _quaternion_of(r: FloatArray) -> FloatArray:
    """Unit quaternion (w, x, y, z), w ≥ 0, of a rotation matrix (from its largest component)."""
    trace = float(np.trace(r))
    candidates = (trace, r[0, 0], r[1, 1], r[2, 2])
    k = int(np.argmax(candidates))
    if k == 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = np.array([0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s])
    elif k == 1:
        s = 2.0 * math.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2])
        q = np.array([(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s])
    elif k == 2:
        s = 2.0 * math.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2])
        q = np.array([(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s])
    else:
        s = 2.0 * math.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1])
        q = np.array([(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s])
    q /= np.linalg.norm(q)
    return q if q[0] >= 0.0 else -q


def _target_from_args(args: argparse.Namespace, err: TextIO) -> FloatArray:
    if args.matrix is not None:
        return _snap_rotation(np.array(args.matrix, dtype=np.float64).reshape(4, 4), "--matrix", err)
    if args.xyz is None:
        raise CommandError(
            "give the target as --xyz X Y Z [--rpy R P Y | --quat W X Y Z], --matrix, or --targets"
        )
    if args.quat is not None:
        return _pose(args.xyz, _quaternion(args.quat, "--quat"))
    return _pose(args.xyz, _rpy(args.rpy if args.rpy is not None else (0.0, 0.0, 0.0), args.deg))


def _target_from_numbers(values: Sequence[float], degrees: bool, what: str, err: TextIO) -> FloatArray:
    """A pose from 6 (x y z roll pitch yaw), 7 (x y z qw qx qy qz) or 16 (row-major) numbers."""
    if len(values) == 6:
        return _pose(values[:3], _rpy(values[3:], degrees))
    if len(values) == 7:
        return _pose(values[:3], _quaternion(values[3:], what))
    if len(values) == 16:
        return _snap_rotation(np.array(values, dtype=np.float64).reshape(4, 4), what, err)
    raise CommandError(
        f"{what} takes 6 numbers (x y z roll pitch yaw), 7 (x y z qw qx qy qz) or 16 (a 4x4 matrix, "
        f"row by row); got {len(values)}"
    )


# ---------------------------------------------------------------------------- formatting


def _num(value: float, digits: int) -> str:
    # Adding 0.0 turns −0.0 into 0.0, so that values that round to zero print without a sign.
    return f"{round(float(value), digits) + 0.0:.{digits}f}"


def _row(values: FloatArray, digits: int) -> str:
    return "  ".join(f"{_num(v, digits):>{digits + 4}}" for v in np.atleast_1d(values))


def _table(header: Sequence[str] | None, rows: Sequence[Sequence[str]]) -> str:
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


def _joint_header(chain: Chain, degrees: bool) -> list[str]:
    units = [("deg" if degrees else "rad") if t is JointType.REVOLUTE else "m" for t in chain.joint_types]
    return [f"{name}[{unit}]" for name, unit in zip(chain.joint_names, units, strict=True)]


def _display_q(chain: Chain, q: FloatArray, degrees: bool) -> FloatArray:
    return np.where(_revolute(chain), np.degrees(q), q) if degrees else np.asarray(q)


def _pose_lines(T: FloatArray, name: str, digits: int, degrees: bool) -> list[str]:
    rpy = _rpy_of(T[:3, :3])
    if degrees:
        rpy = np.degrees(rpy)
    quat = _quaternion_of(T[:3, :3])
    unit = "deg" if degrees else "rad"
    lines = [f"{name} ="]
    lines += ["  " + _row(row, digits) for row in T]
    lines.append(f"position [m]:              {_row(T[:3, 3], digits)}")
    lines.append(f"rpy [{unit}] (fixed x, y, z): {_row(rpy, digits)}")
    lines.append(f"quaternion (w, x, y, z):   {_row(quat, digits)}")
    return lines


def _solutions_table(chain: Chain, solutions: IKSolutions, digits: int, degrees: bool) -> str:
    header = [
        "#",
        "label",
        *_joint_header(chain, degrees),
        "pos_err[m]",
        "rot_err[rad]",
        "in_limits",
        "flags",
    ]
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
                *(_num(v, digits) for v in _display_q(chain, solutions.q[i], degrees)),
                f"{solutions.position_error[i]:.1e}",
                f"{solutions.orientation_error[i]:.1e}",
                "yes" if solutions.within_limits[i] else "no",
                ",".join(flags) or "-",
            ]
        )
    return _table(header, rows)


#: Slack [rad or m] of the "in_limits" column for single answers (rounding at a limit).
LIMIT_SLACK = 1e-9


def _as_solutions(chain: Chain, result: IKResult) -> IKSolutions:
    inside = (result.q >= chain.lower - LIMIT_SLACK) & (result.q <= chain.upper + LIMIT_SLACK)
    within = bool(np.all(inside))
    return IKSolutions(
        q=result.q[None],
        labels=(result.label,),
        singular=[result.singular],
        within_limits=[within],
        position_error=np.array([result.position_error]),
        orientation_error=np.array([result.orientation_error]),
        solver=result.solver,
        refined=[result.refined],
    )


# ---------------------------------------------------------------------------- commands


def _cmd_robots(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    rows = []
    for name in robots.names():
        chain = robots.load(name)
        types = "".join("R" if t is JointType.REVOLUTE else "P" for t in chain.joint_types)
        rows.append([name, f"dof={chain.dof}", f"joints={types}", f"analytic={chain.analytic_solver or '-'}"])
    out.write(_table(None, rows) + "\n")
    return 0


def _cmd_info(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    chain = _load(args)
    digits = args.digits
    name = chain.metadata.get("robot_name") or args.robot
    out.write(f"robot: {name}   {chain!r}\n")
    out.write(f"base link: {chain.base_link}   tip link: {chain.tip_link}\n\n")
    rows = [
        [j, str(t), _num(lo, digits), _num(hi, digits), _num(v, digits)]
        for j, t, lo, hi, v in zip(
            chain.joint_names, chain.joint_types, chain.lower, chain.upper, chain.velocity_limits, strict=True
        )
    ]
    out.write("joints [rad or m; velocity rad/s or m/s]:\n")
    out.write(_table(["name", "type", "lower", "upper", "velocity"], rows) + "\n\n")
    for title, screws in (("space screws S_i", chain.screws_space), ("body screws B_i", chain.screws_body)):
        header = ["joint", "ωx", "ωy", "ωz", "vx", "vy", "vz"]
        body = [
            [j, *(_num(x, digits) for x in s)] for j, s in zip(chain.moving_joint_names, screws, strict=True)
        ]
        out.write(f"{title} (rows (ω, v)):\n{_table(header, body)}\n\n")
    out.write("home pose M = T_base_tip at q = 0:\n" + "\n".join("  " + _row(r, digits) for r in chain.home))
    out.write(
        f"\n\nanalytic solver: {chain.analytic_solver or 'none (the robust numerical solver is used)'}\n"
    )
    for match in chain.solver_report():
        out.write(f"  {match.name:14s} {'matched' if match.matched else 'no':8s} {match.reason}\n")
    for warning in chain.warnings:
        out.write(f"warning: {warning}\n")
    return 0


def _cmd_fk(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    chain = _load(args)
    q = _joint_values(args.q, args.deg, chain, "fk")
    frame = "link" if args.link else "tip"
    name = f"T_base_{frame} ({chain.base_link} → {args.link or chain.tip_link})"
    out.write("\n".join(_pose_lines(chain.fk(q, args.link), name, args.digits, args.deg)) + "\n")
    return 0


def _solver_name(args: argparse.Namespace) -> str:
    if args.solver != "auto":
        get_solver(args.solver)  # an unknown name raises with the registered ones listed
    return str(args.solver)


def _cmd_ik(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    chain = _load(args)
    solver = _solver_name(args)
    q0 = None if args.q0 is None else _joint_values(args.q0, args.deg, chain, "--q0")
    if args.targets is not None:
        if args.xyz is not None or args.matrix is not None:
            raise CommandError("give either --targets or a single target (--xyz / --matrix), not both")
        return _ik_file(chain, args, solver, q0, out, err)
    target = _target_from_args(args, err)
    if args.all:
        solutions = _ik_all(chain, target, solver)
        out.write(f"{len(solutions)} solution(s) from solver {solutions.solver!r}\n")
        if len(solutions) == 0:
            raise CommandError("the target is out of reach: no IK solution exists")
        out.write(_solutions_table(chain, solutions, args.digits, args.deg) + "\n")
        return 0
    result = chain.ik(target, q0, solver=solver)
    analytic = get_solver(result.solver).analytic
    if not result.success and analytic and not _within_reach(chain, target, solver):
        raise CommandError(result.message)
    out.write(f"solver {result.solver!r}: {result.message}")
    out.write("" if analytic else f" ({result.iterations} iterations, {result.restarts} restarts)")
    out.write("\n" + _solutions_table(chain, _as_solutions(chain, result), args.digits, args.deg) + "\n")
    if not result.success:
        hint = "; see every solution with --all" if analytic else "; try another --q0 or --solver"
        raise CommandError(f"no IK solution reaches the target ({result.message}){hint}")
    return 0


def _ik_all(chain: Chain, target: FloatArray, solver: str = "auto") -> IKSolutions:
    """Every solution of one ``(4, 4)`` target."""
    solutions = chain.ik_all(target, solver=solver)
    if not isinstance(solutions, IKSolutions):
        raise CommandError(f"expected one target, got an array of shape {np.shape(target)}")
    return solutions


def _within_reach(chain: Chain, target: FloatArray, solver: str) -> bool:
    """Whether an analytic solver finds any solution (in or out of the joint limits)."""
    return len(_ik_all(chain, target, solver)) > 0


def _read_targets(path: Path, degrees: bool, err: TextIO) -> FloatArray:
    """``(N, 4, 4)`` targets from a CSV file of 6, 7 or 16 numbers per row."""
    if not path.is_file():
        raise CommandError(f"targets file {str(path)!r} does not exist")
    poses: list[FloatArray] = []
    with path.open(newline="", encoding="utf-8") as handle:
        for lineno, row in enumerate(csv.reader(handle), start=1):
            cells = [c.strip() for c in row]
            if not any(cells) or cells[0].startswith("#"):
                continue
            try:
                values = [_number(c) for c in cells if c]
            except argparse.ArgumentTypeError as exc:
                if not poses and lineno == 1:
                    continue  # a header line
                raise CommandError(f"{path}:{lineno}: {exc}") from None
            poses.append(_target_from_numbers(values, degrees, f"{path}:{lineno}", err))
    if not poses:
        raise CommandError(f"{path} holds no targets")
    return np.array(poses)


def _progress(total: int, stream: TextIO) -> Callable[[int], None]:
    """A progress bar on ``stream`` if it is a terminal, else a function that does nothing."""
    if not stream.isatty():
        return lambda done: None
    start = time.perf_counter()

    def update(done: int) -> None:
        width = 30
        filled = int(width * done / total)
        elapsed = time.perf_counter() - start
        stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} targets, {elapsed:.1f} s")
        if done >= total:
            stream.write("\n")
        stream.flush()

    return update


def _chunks(count: int, size: int) -> Iterator[slice]:
    for start in range(0, count, size):
        yield slice(start, min(start + size, count))


def _ik_file(
    chain: Chain, args: argparse.Namespace, solver: str, q0: FloatArray | None, out: TextIO, err: TextIO
) -> int:
    """Solve every row of a CSV file of targets and write a CSV of solutions."""
    targets = _read_targets(Path(args.targets), args.deg, err)
    count = targets.shape[0]
    q = np.empty((count, chain.dof))
    success = np.empty(count, bool)
    position_error = np.empty(count)
    orientation_error = np.empty(count)
    used = solver
    show = _progress(count, err)
    show(0)
    for part in _chunks(count, TARGET_CHUNK):
        batch = chain.ik_batch(targets[part], q0, solver=solver)
        q[part], success[part] = batch.q, batch.success
        position_error[part], orientation_error[part] = batch.position_error, batch.orientation_error
        used = batch.solver
        show(part.stop)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["row", *chain.joint_names, "success", "position_error", "orientation_error", "solver"])
    shown = _display_q(chain, q, args.deg)
    for i in range(count):
        writer.writerow(
            [
                i,
                *(repr(float(v)) for v in shown[i]),
                int(success[i]),
                f"{position_error[i]:.3e}",
                f"{orientation_error[i]:.3e}",
                used,
            ]
        )
    if args.output in (None, "-"):
        out.write(buffer.getvalue())
    else:
        Path(args.output).write_text(buffer.getvalue(), encoding="utf-8")
    failed = int(count - success.sum())
    if failed:
        raise CommandError(f"{failed} of {count} targets were not reached (rows with success = 0)")
    return 0


def _cmd_view(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    chain = _load(args)
    q = np.zeros(chain.dof) if args.q is None else _joint_values(args.q, args.deg, chain, "--q")
    target = None
    solutions = None
    if args.ik is not None:
        target = _target_from_numbers(args.ik, args.deg, "--ik", err)
        solutions = _ik_all(chain, target)
        if len(solutions) == 0:
            raise CommandError("the --ik target is out of reach: no IK solution to show")
        out.write(_solutions_table(chain, solutions, 6, args.deg) + "\n")
    return _show(chain, q, target, solutions, args, out, fallback_html=None)


def _demo_target(chain: Chain) -> FloatArray:
    """A reachable target whose solutions are many, within the limits and well conditioned.

    Draws seeded configurations within the joint limits and keeps the tip pose whose solutions
    score best: most solutions within the limits, then the largest smallest ratio
    σ_min/σ_max of their Jacobians (far from singularities).
    """
    rng = np.random.default_rng(560)
    low = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
    high = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
    best: tuple[int, float] = (-1, -1.0)
    chosen = chain.fk(np.clip(np.zeros(chain.dof), low, high))
    for q in rng.uniform(low, high, (DEMO_CANDIDATES, chain.dof)):
        target = chain.fk(q)
        solutions = _ik_all(chain, target)
        if len(solutions) == 0:
            continue
        sigma = np.linalg.svd(chain.jacobian(solutions.q), compute_uv=False)
        score = (int(solutions.within_limits.sum()), float((sigma[:, -1] / sigma[:, 0]).min()))
        if score > best:
            best, chosen = score, target
    return chosen


def _cmd_demo(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    chain = robots.load("puma560")
    target = _demo_target(chain)
    solutions = _ik_all(chain, target)
    out.write(
        f"robokin demo: the PUMA 560 ({chain.dof} joints; closed-form solver {chain.analytic_solver!r})\n"
        "target pose, reached by the tip at a random configuration within the joint limits:\n"
    )
    out.write("\n".join(_pose_lines(target, "T_base_target", 6, False)) + "\n\n")
    out.write(f"{len(solutions)} IK solutions, one per branch (shoulder, elbow, wrist):\n")
    out.write(_solutions_table(chain, solutions, 6, False) + "\n\n")
    return _show(chain, solutions.q[0], target, solutions, args, out, fallback_html=DEMO_HTML)


def _browser_available() -> bool:
    """Whether a graphical web browser can be opened from here."""
    import webbrowser

    unix = sys.platform.startswith(("linux", "freebsd", "openbsd", "netbsd"))
    if unix and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return False  # a terminal without a desktop (SSH, CI): only text browsers could start
    try:
        webbrowser.get()
    except webbrowser.Error:
        return False
    return True


def _show(
    chain: Chain,
    q: FloatArray,
    target: FloatArray | None,
    solutions: IKSolutions | None,
    args: argparse.Namespace,
    out: TextIO,
    *,
    fallback_html: str | None,
) -> int:
    """Serve the scene to a browser, or write it as a self-contained HTML file.

    With ``--html`` the file is written and nothing is served. Otherwise the viewer serves on
    the loopback address; it opens the browser unless ``--no-browser``, or when no browser can
    be opened, in which case a ``fallback_html`` file is written instead (for the demo) or the
    URL is printed for the user to open (for ``view``).
    """
    import webbrowser

    from .viz import Viewer

    browser = not args.no_browser and _browser_available()
    html = args.html if args.html is not None else (None if browser else fallback_html)
    with Viewer(chain, q, serve=html is None) as viewer:
        if target is not None:
            viewer.show_target(target)
        if solutions is not None and len(solutions):
            viewer.show_solutions(solutions)
        if html is not None:
            path = viewer.save_html(html).resolve()
            why = "" if args.html is not None else " (no web browser can be opened here)"
            out.write(f"wrote {path}{why}; open it in a web browser (it needs no server)\n")
            return 0
        out.write(f"viewer: {viewer.url}\n")
        if browser and not webbrowser.open(viewer.url, new=2):
            browser = False
        if not browser:
            out.write("open this address in a web browser on this machine (or run with --html FILE)\n")
        out.write("serving until Ctrl-C" if args.seconds is None else f"serving for {args.seconds:g} s")
        out.write(" (loopback only)\n")
        out.flush()
        _wait(args.seconds)
    return 0


def _wait(seconds: float | None) -> None:
    """Sleep for ``seconds`` (forever if None); Ctrl-C ends the wait quietly."""
    end = math.inf if seconds is None else time.monotonic() + seconds
    try:
        while (left := end - time.monotonic()) > 0:
            time.sleep(min(left, 1.0))
    except KeyboardInterrupt:
        pass


# ---------------------------------------------------------------------------- parser


def _parser() -> _Parser:
    common = _Parser(add_help=False)
    common.add_argument(
        "-v", "--verbose", action="store_true", default=argparse.SUPPRESS, help="show the traceback of errors"
    )
    parser = _Parser(
        prog="robokin",
        description="Robot arm kinematics after Modern Robotics ch. 4-6: bundled robots, forward and "
        "inverse kinematics, the browser viewer.",
        epilog="Run 'robokin COMMAND --help' for the options of a command. Errors print one line and "
        "exit with status 2.",
        parents=[common],
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def command(name: str, help_text: str, run: Callable[..., int]) -> _Parser:
        p: _Parser = sub.add_parser(name, help=help_text, description=help_text, parents=[common])
        p.set_defaults(run=run)
        return p

    def robot_arguments(p: _Parser) -> None:
        p.add_argument(
            "robot", help=f"a bundled robot ({', '.join(robots.names())}) or the path of a URDF file"
        )
        p.add_argument("--base", metavar="LINK", help="base link (default: the URDF's root link)")
        p.add_argument("--tip", metavar="LINK", help="tip link (default: the single leaf below the base)")
        p.add_argument(
            "--package",
            action="append",
            type=_package,
            metavar="NAME=DIR",
            help="folder of a ROS package, for package:// mesh files (repeatable)",
        )

    def digits(p: _Parser) -> None:
        p.add_argument(
            "--digits", type=int, default=6, choices=range(1, 17), metavar="N", help="decimals (default 6)"
        )

    def viewer_arguments(p: _Parser) -> None:
        p.add_argument(
            "--html", metavar="OUT.html", help="write a self-contained HTML file instead of serving"
        )
        p.add_argument("--no-browser", action="store_true", help="do not open a web browser")
        p.add_argument(
            "--seconds", type=_number, metavar="S", help="serve for S seconds (default: until Ctrl-C)"
        )

    command("robots", "list the bundled robots: dof, joint types, matched analytic solver", _cmd_robots)

    p = command("info", "joints, limits, screw axes, home pose and analytic solver of a robot", _cmd_info)
    robot_arguments(p)
    digits(p)

    p = command("fk", "forward kinematics: the tip pose at joint values q1 ... qn", _cmd_fk)
    robot_arguments(p)
    p.add_argument("q", nargs="+", type=_number, help="joint values [rad or m; deg with --deg]")
    p.add_argument("--link", metavar="LINK", help="evaluate this link's frame instead of the tip")
    p.add_argument(
        "--deg", action="store_true", help="revolute joint values (and the printed rpy) in degrees"
    )
    digits(p)

    p = command("ik", "inverse kinematics of a target pose (or of every row of a CSV file)", _cmd_ik)
    robot_arguments(p)
    where = p.add_argument_group("target (one of)")
    single = where.add_mutually_exclusive_group()
    single.add_argument("--xyz", nargs=3, type=_number, metavar=("X", "Y", "Z"), help="target position [m]")
    single.add_argument(
        "--matrix", nargs=16, type=_number, metavar="T", help="the 4x4 target T_base_target, row by row"
    )
    single.add_argument(
        "--targets",
        metavar="FILE.csv",
        help="solve every row of a CSV file: x,y,z,roll,pitch,yaw or x,y,z,qw,qx,qy,qz or 16 matrix entries",
    )
    turn = where.add_mutually_exclusive_group()
    turn.add_argument(
        "--rpy", nargs=3, type=_number, metavar=("R", "P", "Y"),
        help="orientation as URDF roll-pitch-yaw [rad] (fixed axes x, y, z; default 0 0 0)",
    )  # fmt: skip
    turn.add_argument(
        "--quat", nargs=4, type=_number, metavar=("W", "X", "Y", "Z"), help="orientation quaternion"
    )
    p.add_argument(
        "--output", metavar="OUT.csv", help="where --targets writes its CSV (default: standard output)"
    )
    p.add_argument(
        "--all", action="store_true", help="print every solution (every branch of an analytic solver)"
    )
    p.add_argument(
        "--solver",
        default="auto",
        metavar="NAME",
        help=f"auto (default) or one of: {', '.join(solver_names())}",
    )
    p.add_argument(
        "--q0", nargs="+", type=_number, metavar="Q", help="initial guess / preferred configuration"
    )
    p.add_argument("--deg", action="store_true", help="angles (rpy, q0, printed joint values) in degrees")
    digits(p)

    p = command("view", "show a robot (and the IK solutions of a target) in the browser viewer", _cmd_view)
    robot_arguments(p)
    p.add_argument("--q", nargs="+", type=_number, metavar="Q", help="joint values to show (default: zeros)")
    p.add_argument(
        "--ik",
        nargs="+",
        type=_number,
        metavar="V",
        help="a target whose IK solutions to show: x y z roll pitch yaw, x y z qw qx qy qz, or 16 numbers",
    )
    p.add_argument("--deg", action="store_true", help="angles in degrees")
    viewer_arguments(p)

    p = command(
        "demo",
        "the PUMA 560's eight IK solutions of a target, printed and shown in the browser viewer",
        _cmd_demo,
    )
    viewer_arguments(p)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``robokin`` command line.

    Args:
        argv: The arguments (default: ``sys.argv[1:]``).

    Returns:
        The exit status: 0 on success, 2 for a user error (reported in one line on stderr).
    """
    args = _parser().parse_args(argv)
    out, err = sys.stdout, sys.stderr
    try:
        status: int = args.run(args, out, err)
        out.flush()
    except (RobokinError, OSError) as exc:
        if getattr(args, "verbose", False):
            traceback.print_exc(file=err)
        if isinstance(exc, BrokenPipeError):
            # The reader of our output went away (e.g. `| head`): stop quietly.
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 1
        message = " ".join(str(exc).split()) or type(exc).__name__
        err.write(f"robokin {args.command}: error: {message}\n")
        return EXIT_USAGE
    except KeyboardInterrupt:
        err.write("\n")
        return 130
    return status


if __name__ == "__main__":
    sys.exit(main())
