"""The robokin exception hierarchy.

Every error robokin raises on purpose derives from :class:`RobokinError`; every warning it
issues (findings a user should act on, that do not stop the work) derives from
:class:`RobokinWarning`. Errors about bad
arguments also derive from :class:`ValueError` (or :class:`LookupError` for unknown names), so
code that already catches those keeps working. Each error carries the data needed to debug it
as attributes, and its message says what was received and what is accepted.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Sequence

__all__ = [
    "InputError",
    "InvalidScrewError",
    "MeshWarning",
    "MissingDependencyError",
    "NonFiniteError",
    "NotApplicable",
    "NotSE3Error",
    "OptionError",
    "RobokinError",
    "RobokinWarning",
    "ShapeError",
    "SolverError",
    "SolverWarning",
    "URDFError",
    "URDFWarning",
    "UnknownNameError",
    "UnsupportedJointError",
    "XacroError",
]


# How many names an UnknownNameError lists, and searches for close matches.
_MAX_LISTED = 40
_MAX_FUZZY = 2000


class RobokinError(Exception):
    """Root of every error robokin raises on purpose."""


class InputError(RobokinError, ValueError):
    """An argument has a value robokin cannot use."""


class ShapeError(InputError):
    """An array argument has the wrong shape.

    Attributes:
        name: Name of the argument.
        shape: Shape that was received.
        expected: Human-readable description of the accepted shapes.
    """

    def __init__(self, name: str, shape: tuple[int, ...], expected: str) -> None:
        self.name = name
        self.shape = shape
        self.expected = expected
        super().__init__(f"{name} has shape {shape}; expected {expected}")


class NonFiniteError(InputError):
    """An array argument contains NaN or infinity.

    Attributes:
        name: Name of the argument.
    """

    def __init__(self, name: str) -> None:
        self.name = name
        super().__init__(f"{name} contains NaN or infinite values; only finite numbers are accepted")


class NotSE3Error(InputError):
    """A matrix that should be a homogeneous transform in SE(3) is not one.

    Attributes:
        name: Name of the argument.
        reason: What is wrong with it.
    """

    def __init__(self, name: str, reason: str) -> None:
        self.name = name
        self.reason = reason
        super().__init__(
            f"{name} is not a homogeneous transform in SE(3): {reason}; expected a 4x4 matrix "
            "[[R, p], [0, 0, 0, 1]] with R orthonormal and det(R) = +1"
        )


class InvalidScrewError(InputError):
    """A screw axis is not a unit screw.

    Attributes:
        index: Row of the offending screw.
        screw: The offending screw, (ω, v).
        reason: What is wrong with it.
    """

    def __init__(self, index: int, screw: Sequence[float], reason: str) -> None:
        self.index = index
        self.screw = tuple(float(x) for x in screw)
        self.reason = reason
        values = ", ".join(f"{x:.6g}" for x in self.screw)
        super().__init__(
            f"screw {index} = ({values}) is not a unit screw: {reason}; a screw row is (ω, v) with "
            "‖ω‖ = 1 (revolute) or ω = 0 and ‖v‖ = 1 (prismatic)"
        )


class OptionError(InputError):
    """An option string is not one of the accepted values.

    Attributes:
        name: Name of the option.
        value: Value that was received.
        choices: Accepted values.
    """

    def __init__(self, name: str, value: object, choices: Iterable[str]) -> None:
        self.name = name
        self.value = value
        self.choices = tuple(choices)
        accepted = ", ".join(repr(c) for c in self.choices)
        super().__init__(f"{name}={value!r} is not accepted; choose one of {accepted}")


class UnknownNameError(RobokinError, LookupError):
    """A link, joint, robot or solver name does not exist.

    Attributes:
        kind: What kind of name it is ("link", "joint", "robot", ...).
        name: The name that was asked for.
        available: The names that exist.
    """

    def __init__(self, kind: str, name: str, available: Iterable[str], *, reason: str | None = None) -> None:
        self.kind = kind
        self.name = name
        self.available = tuple(available)
        pool = self.available
        if len(pool) > _MAX_FUZZY:  # keep the fuzzy search fast on huge models
            pool = tuple(a for a in pool if a[:2] == name[:2])[:_MAX_FUZZY]
        close = difflib.get_close_matches(name, pool, n=3)
        hint = f" Did you mean {', '.join(repr(c) for c in close)}?" if close else ""
        shown = ", ".join(repr(a) for a in self.available[:_MAX_LISTED]) or "none"
        if len(self.available) > _MAX_LISTED:
            shown += f", … ({len(self.available) - _MAX_LISTED} more)"
        head = f"unknown {kind} {name!r}." if reason is None else reason
        super().__init__(f"{head}{hint} Available {kind} names: {shown}")

    def __str__(self) -> str:
        # LookupError would otherwise show the repr of the message.
        return str(self.args[0])


class URDFError(RobokinError):
    """A URDF cannot be loaded or does not describe a supported chain.

    Attributes:
        source: File name (or ``"<string>"``) of the URDF.
        element: The offending element (joint or link name), when known.
    """

    def __init__(self, message: str, *, source: str = "<string>", element: str | None = None) -> None:
        self.source = source
        self.element = element
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{message}")


class UnsupportedJointError(URDFError):
    """A joint on the requested chain has a type robokin does not model (planar, floating)."""


class XacroError(URDFError):
    """The file is a xacro macro file, not plain URDF."""


class SolverError(RobokinError):
    """An IK solver cannot be used as asked (for example it does not apply to the chain)."""


class NotApplicable(SolverError):
    """A solver does not apply to a chain; ``reason`` says why.

    Attributes:
        solver: Name of the solver.
        reason: What in the chain's geometry rules it out.
    """

    def __init__(self, solver: str, reason: str) -> None:
        self.solver = solver
        self.reason = reason
        super().__init__(f"solver {solver!r} does not apply: {reason}")


class MissingDependencyError(RobokinError, ImportError):
    """An optional dependency of a robokin feature is not installed.

    One class for every extra (the viewer, collision checking, Dask scale-out, plotting): the
    message names the feature, the missing distribution and the command that installs it.

    Attributes:
        package: The missing distribution (e.g. ``"meshcat"``, ``"coal"``, ``"distributed"``).
        extra: The robokin extra that installs it (e.g. ``"viz"``), or None when there is none.
        feature: What needed it (e.g. ``"robokin.viz (the browser viewer)"``).
    """

    def __init__(self, package: str, extra: str | None, feature: str) -> None:
        self.package = package
        self.extra = extra
        self.feature = feature
        how = f'pip install "robokin[{extra}]"' if extra else f"pip install {package}"
        super().__init__(
            f"{feature} needs the optional dependency {package!r}, which is not installed; "
            f"install it with: {how}",
            name=package,
        )


class RobokinWarning(UserWarning):
    """Root of every warning robokin issues: something worth acting on that did not stop the work.

    Filter them all with ``warnings.simplefilter("ignore", robokin.RobokinWarning)``, or turn them
    into errors with ``"error"``.
    """


class URDFWarning(RobokinWarning):
    """A robot description loaded, but with a finding (missing limits, ignored vendor elements, …)."""


class MeshWarning(URDFWarning):
    """A mesh referenced by a robot description could not be found or read."""


class SolverWarning(RobokinWarning):
    """A solver ran, but not as asked or not as well as it could (a slower path, a fallback, …)."""
