"""Argument checks shared by the public functions: shapes, finiteness, SE(3) membership."""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import TypeVar

import numpy as np

from .errors import InputError, NonFiniteError, NotSE3Error, OptionError, ShapeError
from .typing import ArrayLike, FloatArray

_T = TypeVar("_T", bound=str)

#: Largest deviation of RᵀR from I (entry-wise) and of det R from 1 accepted for a rotation.
SE3_TOLERANCE = 1e-6
# Rotation entries beyond this are reported by size alone (their squares could overflow).
_HUGE_ENTRY = 1e150
# numpy dtype kinds converted to float64: signed and unsigned integers, floats.
_REAL_KINDS = "iuf"
_KIND_NAMES = {
    "b": "booleans",
    "c": "complex numbers",
    "U": "strings",
    "S": "bytes",
    "M": "dates",
    "m": "time differences",
    "V": "raw records",
}
# Elements of object arrays that float() would accept but that are not numbers.
_NOT_REAL = (str, bytes, bool, np.bool_, complex, np.complexfloating)


def as_float_array(value: ArrayLike, name: str) -> FloatArray:
    """Convert ``value`` to a float64 array (a copy only when needed) or raise :class:`InputError`.

    Integers and floats of any width are accepted. Complex numbers (even with a zero imaginary
    part), booleans, strings, bytes, dates, ``None`` and other objects are refused rather than
    converted, since numpy would silently drop an imaginary part or parse ``"1.5"``.
    """
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InputError(
            f"{name} must be an array of real numbers; got {type(value).__name__}: {exc}"
        ) from None
    kind = raw.dtype.kind
    if kind in _REAL_KINDS:
        return raw.astype(np.float64, copy=False)
    if kind == "O":
        bad = [x for x in raw.flat if x is None or isinstance(x, _NOT_REAL)][:1]
        if not bad:
            try:
                return raw.astype(np.float64)
            except (TypeError, ValueError, OverflowError) as exc:
                raise InputError(
                    f"{name} must be an array of real numbers; got {type(value).__name__}: {exc}"
                ) from None
        what = "None" if bad[0] is None else f"{type(bad[0]).__name__} {bad[0]!r}"
    else:
        what = f"an array of {_KIND_NAMES.get(kind, str(raw.dtype))}"
    raise InputError(f"{name} must be an array of real numbers (integers or floats); got {what}")


def require_finite(array: FloatArray, name: str) -> None:
    """Raise :class:`NonFiniteError` if ``array`` holds NaN or infinity."""
    if not np.isfinite(array).all():
        raise NonFiniteError(name)


def vector_batch(value: ArrayLike, length: int, name: str, *, what: str = "values") -> FloatArray:
    """Return ``value`` as a finite float array of shape ``(..., length)``."""
    array = as_float_array(value, name)
    if array.ndim == 0 or array.shape[-1] != length:
        raise ShapeError(name, array.shape, f"({length},) or (..., {length}) {what}")
    require_finite(array, name)
    return array


def transform_batch(value: ArrayLike, name: str, *, tolerance: float = SE3_TOLERANCE) -> FloatArray:
    """Return ``value`` as a float array of shape ``(..., 4, 4)`` holding valid SE(3) elements.

    Raises:
        ShapeError: The trailing dimensions are not (4, 4).
        NonFiniteError: It holds NaN or infinity.
        NotSE3Error: The bottom row is not (0, 0, 0, 1), or the rotation block is not orthonormal
            with determinant +1 within ``tolerance``.
    """
    array = as_float_array(value, name)
    if array.ndim < 2 or array.shape[-2:] != (4, 4):
        raise ShapeError(name, array.shape, "(4, 4) or (..., 4, 4) homogeneous transforms")
    require_finite(array, name)
    bottom = array[..., 3, :]
    if bottom.size and np.abs(bottom - np.array([0.0, 0.0, 0.0, 1.0])).max() > tolerance:
        raise NotSE3Error(name, "the bottom row is not (0, 0, 0, 1)")
    check_rotation(array[..., :3, :3], name, tolerance)
    return array


def transform_single(value: ArrayLike, name: str, *, tolerance: float = SE3_TOLERANCE) -> FloatArray:
    """:func:`transform_batch` for one ``(4, 4)`` transform, with the checks in scalar code.

    Anything that fails a check (or is not ``(4, 4)``) goes through :func:`transform_batch`,
    which raises the precise error (or returns a valid batch).
    """
    if isinstance(value, np.ndarray) and value.dtype == np.float64:
        array = value
    else:
        array = as_float_array(value, name)
    if array.shape != (4, 4):
        return transform_batch(array, name, tolerance=tolerance)
    (r0, r1, r2, p0), (r4, r5, r6, p1), (r8, r9, r10, p2), (b0, b1, b2, b3) = array.tolist()
    if not math.isfinite(r0 + r1 + r2 + p0 + r4 + r5 + r6 + p1 + r8 + r9 + r10 + p2 + b0 + b1 + b2 + b3):
        return transform_batch(array, name, tolerance=tolerance)
    gram_error = max(
        abs(r0 * r0 + r4 * r4 + r8 * r8 - 1.0),
        abs(r1 * r1 + r5 * r5 + r9 * r9 - 1.0),
        abs(r2 * r2 + r6 * r6 + r10 * r10 - 1.0),
        abs(r0 * r1 + r4 * r5 + r8 * r9),
        abs(r0 * r2 + r4 * r6 + r8 * r10),
        abs(r1 * r2 + r5 * r6 + r9 * r10),
    )
    bottom_error = max(abs(b0), abs(b1), abs(b2), abs(b3 - 1.0))
    det = r0 * (r5 * r10 - r6 * r9) - r1 * (r4 * r10 - r6 * r8) + r2 * (r4 * r9 - r5 * r8)
    if gram_error > tolerance or bottom_error > tolerance or det < 0.0:
        return transform_batch(array, name, tolerance=tolerance)
    return array


def rotation_batch(value: ArrayLike, name: str, *, tolerance: float = SE3_TOLERANCE) -> FloatArray:
    """Return ``value`` as a float array of shape ``(..., 3, 3)`` holding rotation matrices.

    Raises:
        ShapeError: The trailing dimensions are not (3, 3).
        NonFiniteError: It holds NaN or infinity.
        NotSE3Error: It is not orthonormal with determinant +1 within ``tolerance``.
    """
    array = as_float_array(value, name)
    if array.ndim < 2 or array.shape[-2:] != (3, 3):
        raise ShapeError(name, array.shape, "(3, 3) or (..., 3, 3) rotation matrices")
    require_finite(array, name)
    check_rotation(array, name, tolerance)
    return array


def check_rotation(rotation: FloatArray, name: str, tolerance: float) -> None:
    """Raise :class:`NotSE3Error` unless ``rotation`` (``(..., 3, 3)``) is in SO(3)."""
    if rotation.size == 0:
        return
    largest = float(np.abs(rotation).max())
    if largest > 1.0 + tolerance:  # before forming RᵀR, whose entries could overflow
        if largest > _HUGE_ENTRY:
            raise NotSE3Error(
                name,
                f"the rotation block has an entry of size {largest:.3g}; rotation entries lie in [-1, 1]",
            )
        raise NotSE3Error(name, _column_lengths(rotation, tolerance))
    gram = np.swapaxes(rotation, -1, -2) @ rotation
    error = float(np.abs(gram - np.eye(3)).max())
    if error > tolerance:
        lengths = np.sqrt(np.abs(np.diagonal(gram, axis1=-2, axis2=-1)))
        if float(np.abs(lengths - 1.0).max()) > tolerance:
            raise NotSE3Error(name, _column_lengths(rotation, tolerance))
        raise NotSE3Error(
            name,
            f"the rotation block's columns are not perpendicular (max |RᵀR - I| = {_gap(error)}, "
            f"accepted up to {tolerance:g})",
        )
    if float(np.min(np.linalg.det(rotation))) < 0.0:
        raise NotSE3Error(name, "the rotation block is a reflection (det R = -1)")


def _gap(value: float) -> str:
    """A small deviation printed with enough digits to be seen (``2.0e-04``, not ``0``)."""
    return f"{value:.2g}" if value >= 1e-3 else f"{value:.1e}"


def _column_lengths(rotation: FloatArray, tolerance: float) -> str:
    """Why a rotation block whose columns are not unit vectors is refused, with their lengths."""
    flat = rotation.reshape(-1, 3, 3)
    lengths = np.linalg.norm(flat, axis=-2)  # (N, 3) column norms
    worst = int(np.argmax(np.abs(lengths - 1.0).max(axis=-1)))
    shown = ", ".join(f"{x:.10g}" for x in lengths[worst])
    index = tuple(int(i) for i in np.unravel_index(worst, rotation.shape[:-2]))
    where = f" (matrix {index})" if flat.shape[0] > 1 else ""
    scale = lengths[worst]
    hint = (
        f"; it looks like a rotation scaled by {float(scale.mean()):.10g}"
        if float(np.ptp(scale)) <= tolerance
        else ""
    )
    return (
        f"the rotation block's columns{where} have lengths {shown}, but a rotation's columns are "
        f"unit vectors (accepted deviation {tolerance:g}){hint}"
    )


def choice(value: object, name: str, choices: Iterable[_T]) -> _T:
    """Return ``value`` if it is one of ``choices``, else raise :class:`OptionError`."""
    options = tuple(choices)
    if isinstance(value, str):  # (an array would compare element-wise)
        for option in options:
            if value == option:
                return option
    raise OptionError(name, value, options)
