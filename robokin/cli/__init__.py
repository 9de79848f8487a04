"""The ``robokin`` command: bundled robots, FK, IK, the viewer and the demo.

Nothing in the library imports this package; it sits on top of everything else. User errors (an
unknown robot, bad numbers, a malformed URDF, an unreachable target, the wrong number of joint
values) print one line on stderr and exit with status 2, never a traceback; ``--verbose`` adds
the traceback. Run ``robokin --help`` or ``robokin COMMAND --help`` for the options.

Each subcommand lives in its own module, listed once in :data:`COMMANDS`; a module defines
``configure(parser)`` (its arguments) and ``run(args, out, err) -> int``. Only the module of
the command being run is imported, and the modules import the heavy parts of robokin (the URDF
reader, the solvers, the viewer) inside the functions that use them, so that ``robokin robots``
starts about as fast as ``import robokin``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback
from collections.abc import Sequence
from dataclasses import dataclass

from ..errors import RobokinError
from ._common import EXIT_USAGE, CommandError, Parser, cli_wording

__all__ = ["COMMANDS", "Command", "CommandError", "main"]


@dataclass(frozen=True)
class Command:
    """One subcommand of ``robokin``.

    Attributes:
        name: What the user types (``robokin NAME …``).
        module: Module that defines ``configure(parser)`` and ``run(args, out, err) -> int``.
        help: One line for ``robokin --help``.
    """

    name: str
    module: str
    help: str


#: The subcommands, in the order ``robokin --help`` lists them.
COMMANDS: tuple[Command, ...] = (
    Command(
        "robots",
        "robokin.cli._robots",
        "list the bundled robots: dof and joint types (--solvers: analytic solver)",
    ),
    Command(
        "info", "robokin.cli._info", "joints, limits, screw axes, home pose and analytic solver of a robot"
    ),
    Command(
        "links",
        "robokin.cli._links",
        "the tree of links and joints of a URDF: types, axes, limits (choose --base/--tip)",
    ),
    Command("fk", "robokin.cli._fk", "forward kinematics: the tip pose at joint values q1 ... qn"),
    Command(
        "ik",
        "robokin.cli._ik",
        "inverse kinematics of a target pose or position (or of every row of a CSV file)",
    ),
    Command(
        "view", "robokin.cli._view", "show a robot (and the IK solutions of a target) in the browser viewer"
    ),
    Command(
        "reach",
        "robokin.cli._reach",
        "compute a reachability map (voxels x orientations) of a robot and save it as .npz",
    ),
    Command(
        "demo",
        "robokin.cli._demo",
        "the PUMA 560's eight IK solutions of a target, printed and shown in the browser viewer",
    ),
)


def _chosen(argv: Sequence[str]) -> str | None:
    """The subcommand named in ``argv`` (the first argument that is not an option)."""
    return next((a for a in argv if not a.startswith("-")), None)


def _parser(argv: Sequence[str]) -> Parser:
    """The parser, with the arguments of the chosen subcommand only (the others stay unimported)."""
    common = Parser(add_help=False)
    common.add_argument(
        "-v", "--verbose", action="store_true", default=argparse.SUPPRESS, help="show the traceback of errors"
    )
    parser = Parser(
        prog="robokin",
        description="Robot arm kinematics after Modern Robotics ch. 4-6: bundled robots, forward and "
        "inverse kinematics, the browser viewer.",
        epilog="Run 'robokin COMMAND --help' for the options of a command. Errors print one line and "
        "exit with status 2.",
        parents=[common],
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    chosen = _chosen(argv)
    for command in COMMANDS:
        p: Parser = sub.add_parser(
            command.name, help=command.help, description=command.help, parents=[common]
        )
        if command.name == chosen:
            module = importlib.import_module(command.module)
            module.configure(p)
            p.set_defaults(run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``robokin`` command line.

    Args:
        argv: The arguments (default: ``sys.argv[1:]``).

    Returns:
        The exit status: 0 on success, 2 for a user error (reported in one line on stderr).
    """
    arguments = list(sys.argv[1:] if argv is None else argv)
    args = _parser(arguments).parse_args(arguments)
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
        message = cli_wording(" ".join(str(exc).split())) or type(exc).__name__
        err.write(f"robokin {args.command}: error: {message}\n")
        return EXIT_USAGE
    except KeyboardInterrupt:
        err.write("\n")
        return 130
    return status
