"""Rigid frames in component form, for preparing the closed-form solvers.

Each joint gets an *axis frame*: z along its axis, origin on it. In its own axis frame a joint's
rotation is the plain rotation about z and the subproblems reduce to planar formulas; constant
:class:`Affine` maps carry vectors from one joint's frame to the next. The solvers build these
maps once per chain and hand them to the compiled branch trees (:func:`pack`, in the layout of
:mod:`robokin._kernels._closed_form`). :class:`Target` holds target poses in component form
(each entry a float or an array of the batch shape) for the trees written with numpy.

Everything here is arithmetic only (``+ - *``), so it works for floats and arrays alike.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...typing import FloatArray

__all__ = [
    "Affine",
    "Target",
    "Vec",
    "axis_frame",
    "const",
    "cs_mul",
    "dot",
    "pack",
    "swing",
    "turn",
    "unturn",
]

Vec = tuple[Any, Any, Any]
"""Three components, each a float or an array of the batch shape."""


def const(v: FloatArray) -> Vec:
    """A constant ``(3,)`` vector as three floats."""
    return (float(v[0]), float(v[1]), float(v[2]))


def dot(a: Vec, b: Vec) -> Any:
    """a·b."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def turn(c: Any, s: Any, v: Vec) -> Vec:
    """Rz(θ) v for the angle with cosine c and sine s."""
    return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])


def unturn(c: Any, s: Any, v: Vec) -> Vec:
    """Rz(θ)ᵀ v = Rz(−θ) v."""
    return (c * v[0] + s * v[1], c * v[1] - s * v[0], v[2])


def cs_mul(a: tuple[Any, Any], b: tuple[Any, Any]) -> tuple[Any, Any]:
    """(cos, sin) of the sum of two angles given as (cos, sin)."""
    return (a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0])


class _RigidMap:
    """The component arithmetic shared by :class:`Affine` and :class:`Target`: x ↦ R x + p.

    R is held as its 9 entries ``r00`` … ``r22`` and p as ``p0``, ``p1``, ``p2``, each a float (a
    constant map) or an array of the batch shape (target poses). Every method is written out in
    ``+ - *`` so that it serves both.
    """

    __slots__ = ("p0", "p1", "p2", "r00", "r01", "r02", "r10", "r11", "r12", "r20", "r21", "r22")
    r00: Any
    r01: Any
    r02: Any
    r10: Any
    r11: Any
    r12: Any
    r20: Any
    r21: Any
    r22: Any
    p0: Any
    p1: Any
    p2: Any

    def point(self, v: Vec) -> Vec:
        """R v + p."""
        x, y, z = v
        return (
            self.r00 * x + self.r01 * y + self.r02 * z + self.p0,
            self.r10 * x + self.r11 * y + self.r12 * z + self.p1,
            self.r20 * x + self.r21 * y + self.r22 * z + self.p2,
        )

    def vector(self, v: Vec) -> Vec:
        """R v."""
        x, y, z = v
        return (
            self.r00 * x + self.r01 * y + self.r02 * z,
            self.r10 * x + self.r11 * y + self.r12 * z,
            self.r20 * x + self.r21 * y + self.r22 * z,
        )

    def inverse_vector(self, v: Vec) -> Vec:
        """Rᵀ v."""
        x, y, z = v
        return (
            self.r00 * x + self.r10 * y + self.r20 * z,
            self.r01 * x + self.r11 * y + self.r21 * z,
            self.r02 * x + self.r12 * y + self.r22 * z,
        )

    def turn_point(self, c: Any, s: Any, v: Vec) -> Vec:
        """R Rz(θ) v + p: turn about the local z-axis, then map (one step of a chain)."""
        x, y, z = v
        return self.point((c * x - s * y, s * x + c * y, z))

    def unturn_point(self, c: Any, s: Any, v: Vec) -> Vec:
        """R Rz(−θ) v + p."""
        x, y, z = v
        return self.point((c * x + s * y, c * y - s * x, z))

    def unturn_vectors(self, c: Any, s: Any, u: Vec, v: Vec) -> tuple[Vec, Vec]:
        """R Rz(−θ) applied to two vectors at once."""
        (ux, uy, uz), (vx, vy, vz) = u, v
        return self.vector((c * ux + s * uy, c * uy - s * ux, uz)), self.vector(
            (c * vx + s * vy, c * vy - s * vx, vz)
        )

    def unturn_pair(self, c: Any, s: Any, p: Vec, v: Vec) -> tuple[Vec, Vec]:
        """R Rz(−θ) p plus the translation, and R Rz(−θ) v: a point and a vector through one step."""
        # Written out (not point() and vector()): the UR5 solver's inner step, called per branch.
        (px, py, pz), (vx, vy, vz) = p, v
        px, py = c * px + s * py, c * py - s * px
        vx, vy = c * vx + s * vy, c * vy - s * vx
        r00, r01, r02, r10, r11, r12 = self.r00, self.r01, self.r02, self.r10, self.r11, self.r12
        r20, r21, r22 = self.r20, self.r21, self.r22
        return (
            (
                r00 * px + r01 * py + r02 * pz + self.p0,
                r10 * px + r11 * py + r12 * pz + self.p1,
                r20 * px + r21 * py + r22 * pz + self.p2,
            ),
            (r00 * vx + r01 * vy + r02 * vz, r10 * vx + r11 * vy + r12 * vz, r20 * vx + r21 * vy + r22 * vz),
        )


def _compose(outer: _RigidMap, inner: _RigidMap) -> Target:
    """The composition ``outer ∘ inner`` (inner first) as poses: R = R_o R_i, p = R_o p_i + p_o."""
    # Written out (not vector() and point() per column): called once or twice per solve.
    o00, o01, o02, o10, o11, o12 = outer.r00, outer.r01, outer.r02, outer.r10, outer.r11, outer.r12
    o20, o21, o22 = outer.r20, outer.r21, outer.r22
    i00, i01, i02, i10, i11, i12 = inner.r00, inner.r01, inner.r02, inner.r10, inner.r11, inner.r12
    i20, i21, i22, x, y, z = inner.r20, inner.r21, inner.r22, inner.p0, inner.p1, inner.p2
    out = Target.__new__(Target)
    out.r00 = o00 * i00 + o01 * i10 + o02 * i20
    out.r10 = o10 * i00 + o11 * i10 + o12 * i20
    out.r20 = o20 * i00 + o21 * i10 + o22 * i20
    out.r01 = o00 * i01 + o01 * i11 + o02 * i21
    out.r11 = o10 * i01 + o11 * i11 + o12 * i21
    out.r21 = o20 * i01 + o21 * i11 + o22 * i21
    out.r02 = o00 * i02 + o01 * i12 + o02 * i22
    out.r12 = o10 * i02 + o11 * i12 + o12 * i22
    out.r22 = o20 * i02 + o21 * i12 + o22 * i22
    out.p0 = o00 * x + o01 * y + o02 * z + outer.p0
    out.p1 = o10 * x + o11 * y + o12 * z + outer.p1
    out.p2 = o20 * x + o21 * y + o22 * z + outer.p2
    return out


class Affine(_RigidMap):
    """A constant rigid map x ↦ R x + p, stored as 12 Python floats.

    For an axis frame F (local → base), ``F`` maps local coordinates to base coordinates and
    ``F.inverse()`` base coordinates to local ones; ``A @ B`` applies B first.
    """

    __slots__ = ("_p", "_r")

    def __init__(self, rotation: FloatArray, translation: FloatArray | None = None) -> None:
        r = np.array(rotation, dtype=np.float64).reshape(3, 3)
        p = np.zeros(3) if translation is None else np.array(translation, dtype=np.float64).reshape(3)
        self._r, self._p = r, p
        (self.r00, self.r01, self.r02), (self.r10, self.r11, self.r12), (self.r20, self.r21, self.r22) = (
            tuple(float(x) for x in row) for row in r
        )
        self.p0, self.p1, self.p2 = (float(x) for x in p)

    @property
    def rotation(self) -> FloatArray:
        """``(3, 3)`` R (a copy)."""
        return self._r.copy()

    def inverse(self) -> Affine:
        """The inverse map, x ↦ Rᵀ(x − p)."""
        return Affine(self._r.T, -self._r.T @ self._p)

    def __matmul__(self, other: Affine) -> Affine:
        return Affine(self._r @ other._r, self._r @ other._p + self._p)

    def const_point(self, v: FloatArray) -> Vec:
        """R v + p for a constant ``(3,)`` vector, as floats."""
        return const(self._r @ np.asarray(v, dtype=np.float64) + self._p)

    def const_vector(self, v: FloatArray) -> Vec:
        """R v for a constant ``(3,)`` vector, as floats."""
        return const(self._r @ np.asarray(v, dtype=np.float64))

    def entries(self) -> tuple[float, ...]:
        """The 12 entries of the map as the compiled trees read them: R row-major, then p."""
        return (*(float(x) for x in self._r.ravel()), *(float(x) for x in self._p))


def pack(*parts: Any) -> FloatArray:
    """The constants of a compiled tree: floats, tuples of floats and maps, flattened in order."""
    out: list[float] = []
    for part in parts:
        if isinstance(part, Affine):
            out.extend(part.entries())
        elif isinstance(part, tuple | list):
            out.extend(float(x) for x in part)
        else:
            out.append(float(part))
    return np.array(out, dtype=np.float64)


def swing(a: Affine, v: FloatArray | Vec, *, sense: float, point: bool) -> tuple[float, ...]:
    """Constants of a(Rz(sense·θ) v) = cos θ · A + sin θ · B + C for a constant ``(3,)`` vector v.

    Rz(σθ) v = cos θ (v₀, v₁, 0) + σ sin θ (−v₁, v₀, 0) + (0, 0, v₂), so turning a constant
    vector (``sense`` +1) or turning it back (−1) and then mapping it by ``a`` (as a point, with
    the translation, or as a vector) is linear in (cos θ, sin θ).

    Returns:
        The 9 floats A₀, A₁, A₂, B₀, B₁, B₂, C₀, C₁, C₂.
    """
    v = np.asarray(v, dtype=np.float64).reshape(3)
    r = a.rotation
    c = r @ np.array([0.0, 0.0, v[2]])
    if point:
        c = c + a.const_point(np.zeros(3))
    return (
        *const(r @ np.array([v[0], v[1], 0.0])),
        *const(sense * (r @ np.array([-v[1], v[0], 0.0]))),
        *const(c),
    )


def axis_frame(direction: FloatArray, origin: FloatArray, x_hint: FloatArray | None = None) -> Affine:
    """An axis frame (local → base): z along ``direction``, origin at ``origin``.

    The x-axis is the part of ``x_hint`` normal to z when that is not (nearly) zero, otherwise a
    fixed perpendicular direction.
    """
    z = np.asarray(direction, dtype=np.float64)
    z = z / np.linalg.norm(z)
    x = None
    if x_hint is not None:
        h = np.asarray(x_hint, dtype=np.float64)
        h = h - (h @ z) * z
        if np.linalg.norm(h) > 1e-6:
            x = h / np.linalg.norm(h)
    if x is None:
        helper = np.eye(3)[int(np.argmin(np.abs(z)))]
        x = helper - (helper @ z) * z
        x /= np.linalg.norm(x)
    return Affine(np.column_stack((x, np.cross(z, x), z)), origin)


class Target(_RigidMap):
    """Target poses T_base_target in component form (9 rotation entries, 3 position entries)."""

    __slots__ = ()

    def __init__(self, values: Any) -> None:
        """Build from the first 12 row-major entries (floats, or arrays of one batch shape)."""
        (self.r00, self.r01, self.r02, self.p0, self.r10, self.r11, self.r12, self.p1) = values[:8]
        (self.r20, self.r21, self.r22, self.p2) = values[8:12]

    def mapped(self, a: Affine) -> Target:
        """The same poses expressed through the constant map ``a`` (A T: e.g. in an axis frame)."""
        return _compose(a, self)

    def composed(self, a: Affine) -> Target:
        """T A: the map ``a`` first, then the pose (e.g. a constant frame carried by the target)."""
        return _compose(self, a)
