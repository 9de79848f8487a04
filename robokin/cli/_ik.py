"""``robokin ik``: inverse kinematics of a pose, a position, or every row of a CSV file."""

from __future__ import annotations

import argparse
import csv
import io
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, TextIO

import numpy as np

from ._common import (
    CommandError,
    Parser,
    all_solutions,
    as_solutions,
    digits_argument,
    display_q,
    joint_values,
    load,
    number,
    pose,
    quaternion,
    robot_arguments,
    rpy,
    snap_rotation,
    solutions_table,
    target_from_numbers,
)

if TYPE_CHECKING:
    from .._chain import Chain
    from ..typing import FloatArray

#: Targets solved per call of ``Chain.ik_batch`` by ``ik --targets`` (the progress bar's step).
TARGET_CHUNK = 128


def configure(p: Parser) -> None:
    """Add the options of ``robokin ik``."""
    from ..ik import solver_names

    robot_arguments(p)
    where = p.add_argument_group("target (one of)")
    single = where.add_mutually_exclusive_group()
    single.add_argument("--xyz", nargs=3, type=number, metavar=("X", "Y", "Z"), help="target position [m]")
    single.add_argument(
        "--position",
        nargs=3,
        type=number,
        metavar=("X", "Y", "Z"),
        help="position-only target [m]: any orientation of the tip will do",
    )
    single.add_argument(
        "--matrix", nargs=16, type=number, metavar="T", help="the 4x4 target T_base_target, row by row"
    )
    single.add_argument(
        "--targets",
        metavar="FILE.csv",
        help="solve every row of a CSV file: x,y,z,roll,pitch,yaw or x,y,z,qw,qx,qy,qz or 16 matrix entries",
    )
    turn = where.add_mutually_exclusive_group()
    turn.add_argument(
        "--rpy", nargs=3, type=number, metavar=("R", "P", "Y"),
        help="orientation as URDF roll-pitch-yaw [rad] (fixed axes x, y, z; default 0 0 0)",
    )  # fmt: skip
    turn.add_argument(
        "--quat", nargs=4, type=number, metavar=("W", "X", "Y", "Z"), help="orientation quaternion"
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
        "--q0", nargs="+", type=number, metavar="Q", help="initial guess / preferred configuration"
    )
    p.add_argument("--deg", action="store_true", help="angles (rpy, q0, printed joint values) in degrees")
    digits_argument(p)


def _solver_name(args: argparse.Namespace) -> str:
    from ..ik import get_solver

    if args.solver != "auto":
        get_solver(args.solver)  # an unknown name raises with the registered ones listed
    return str(args.solver)


def _target(args: argparse.Namespace, err: TextIO) -> FloatArray:
    if args.matrix is not None:
        return snap_rotation(np.array(args.matrix, dtype=np.float64).reshape(4, 4), "--matrix", err)
    if args.xyz is None:
        raise CommandError(
            "give the target as --xyz X Y Z [--rpy R P Y | --quat W X Y Z], --position X Y Z, --matrix, "
            "or --targets"
        )
    if args.quat is not None:
        return pose(args.xyz, quaternion(args.quat, "--quat"))
    return pose(args.xyz, rpy(args.rpy if args.rpy is not None else (0.0, 0.0, 0.0), args.deg))


def run(args: argparse.Namespace, out: TextIO, err: TextIO) -> int:
    """Solve the target(s) and print the solution(s)."""
    chain = load(args)
    solver = _solver_name(args)
    q0 = None if args.q0 is None else joint_values(args.q0, args.deg, chain, "--q0")
    if args.targets is not None:
        return _ik_file(chain, args, solver, q0, out, err)
    if args.position is not None:
        if args.rpy is not None or args.quat is not None:
            raise CommandError(
                "--position asks for any orientation; drop --rpy/--quat, or use --xyz with them"
            )
        position = np.array(args.position, dtype=np.float64)
        if not args.all:
            return _solve_one(chain, position, q0, solver, args, out, position=True)
        from ..errors import NotApplicable

        try:
            solutions = all_solutions(chain, position, solver, task="position")
        except NotApplicable as exc:
            raise CommandError(
                f"--all with --position needs a finite set of solutions, and {exc.reason}; "
                "drop --all for one solution"
            ) from None
        if len(solutions) == 0:
            raise CommandError(
                f"the position is out of reach: solver {solutions.solver!r} finds no IK solution"
            )
    else:
        target = _target(args, err)
        if not args.all:
            return _solve_one(chain, target, q0, solver, args, out, position=False)
        solutions = all_solutions(chain, target, solver)
        if len(solutions) == 0:
            raise CommandError(_no_solution(chain, target, q0, solver))
    out.write(f"{len(solutions)} solution(s) from solver {solutions.solver!r}\n")
    out.write(solutions_table(chain, solutions, args.digits, args.deg) + "\n")
    return 0


def _no_solution(chain: Chain, target: FloatArray, q0: FloatArray | None, solver: str) -> str:
    """Why ``--all`` lists nothing, with the best attempt's errors.

    The target is out of reach, or reached only outside the tolerances (a full pose typed to a
    few decimals for an arm of fewer than 6 joints).
    """
    best = chain.ik(target, q0, solver=solver)
    return (
        f"no IK solution within the tolerances: solver {best.solver!r} finds none, and its best "
        f"attempt misses by {best.position_error:.1e} m, {best.orientation_error:.1e} rad"
    )


def _solve_one(
    chain: Chain,
    target: FloatArray,
    q0: FloatArray | None,
    solver: str,
    args: argparse.Namespace,
    out: TextIO,
    *,
    position: bool,
) -> int:
    """Solve one target; a miss is one line on stderr (with the best attempt's errors)."""
    from ..ik import get_solver

    result = (
        chain.ik(target, q0, solver=solver, task="position")
        if position
        else chain.ik(target, q0, solver=solver)
    )
    analytic = get_solver(result.solver).analytic
    counts = "" if analytic else f", {result.iterations} iterations, {result.restarts} restarts"
    if not result.success:
        if analytic and not position and len(all_solutions(chain, target, solver)) == 0:
            raise CommandError(f"the target is out of reach: solver {result.solver!r} finds no IK solution")
        hint = (
            "see every solution with --all" if analytic and not position else "try another --q0 or --solver"
        )
        miss = f"{result.position_error:.1e} m" + (
            "" if position else f", {result.orientation_error:.1e} rad"
        )
        raise CommandError(
            f"no IK solution reaches the target: solver {result.solver!r}: {result.message}; "
            f"the best attempt misses by {miss}; {hint}"
        )
    out.write(f"solver {result.solver!r}: {result.message}")
    if counts and "iteration" not in result.message:
        out.write(f" ({counts[2:]})")
    out.write("\n" + solutions_table(chain, as_solutions(chain, result), args.digits, args.deg) + "\n")
    return 0


def _read_targets(path: Path, degrees: bool, err: TextIO) -> FloatArray:
    """``(N, 4, 4)`` targets from a CSV file of 6, 7 or 16 numbers per row."""
    if not path.is_file():
        raise CommandError(f"targets file {str(path)!r} does not exist")
    poses: list[FloatArray] = []
    with path.open(newline="", encoding="utf-8") as handle:
        for lineno, line in enumerate(csv.reader(handle), start=1):
            cells = [c.strip() for c in line]
            if not any(cells) or cells[0].startswith("#"):
                continue
            try:
                values = [number(c) for c in cells if c]
            except argparse.ArgumentTypeError as exc:
                if not poses and lineno == 1:
                    continue  # a header line
                raise CommandError(f"{path}:{lineno}: {exc}") from None
            poses.append(target_from_numbers(values, degrees, f"{path}:{lineno}", err))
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
    if args.xyz is not None or args.matrix is not None or args.position is not None:
        raise CommandError(
            "give either --targets or a single target (--xyz / --position / --matrix), not both"
        )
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
    shown = display_q(chain, q, args.deg)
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
