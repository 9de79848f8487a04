"""Hypothesis strategies and independent reference implementations shared by the tests.

The references here are deliberately naive (scipy's matrix exponential, explicit loops) so that
they share no code with robokin's fast paths.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from hypothesis import settings
from hypothesis import strategies as st
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

REVOLUTE, PRISMATIC = "R", "P"


def hat6(s: np.ndarray) -> np.ndarray:
    w, v = s[:3], s[3:]
    return np.array([[0, -w[2], w[1], v[0]], [w[2], 0, -w[0], v[1]], [-w[1], w[0], 0, v[2]], [0, 0, 0, 0]])


def ad(t: np.ndarray) -> np.ndarray:
    r, p = t[:3, :3], t[:3, 3]
    ph = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
    out = np.zeros((6, 6))
    out[:3, :3] = r
    out[3:, 3:] = r
    out[3:, :3] = ph @ r
    return out


def poe_fk(screws: np.ndarray, home: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Space-form product of exponentials with scipy.linalg.expm (MR eq. 4.14)."""
    t = np.eye(4)
    for s, th in zip(screws, q, strict=True):
        t = t @ expm(hat6(s) * th)
    return t @ home


def poe_jacobian_space(screws: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Space Jacobian by its definition J_si = Ad(e^[S1]θ1 ⋯ e^[S(i-1)]θ(i-1)) S_i (MR eq. 5.11)."""
    t = np.eye(4)
    cols = []
    for s, th in zip(screws, q, strict=True):
        cols.append(ad(t) @ s)
        t = t @ expm(hat6(s) * th)
    return np.array(cols).T


def poe_fk_body(screws_body: np.ndarray, home: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Body-form product of exponentials M e^[B1]θ1 ⋯ e^[Bn]θn with scipy (MR eq. 4.16)."""
    t = np.array(home, dtype=float)
    for b, th in zip(screws_body, q, strict=True):
        t = t @ expm(hat6(b) * th)
    return t


def poe_jacobian_body(screws_body: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Body Jacobian by its definition J_bi = Ad(e^-[Bn]θn ⋯ e^-[B(i+1)]θ(i+1)) B_i (MR eq. 5.18)."""
    n = len(q)
    t = np.eye(4)
    cols = [np.zeros(6)] * n
    for i in reversed(range(n)):
        cols[i] = ad(t) @ screws_body[i]
        t = t @ expm(-hat6(screws_body[i]) * q[i])
    return np.array(cols).T


def poe_fk_screw_motions(screws: np.ndarray, home: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Space product of exponentials with each factor written as the screw motion it is.

    A revolute factor rotates about its axis (scipy's Rotation, from sin/cos of θ, so huge θ are
    reduced exactly) and translates hθ along it; a prismatic factor translates θv (MR §3.3.2).
    Unlike :func:`poe_fk` it stays finite for joints wound up to 1e9.
    """
    t = np.eye(4)
    for screw, theta in zip(screws, q, strict=True):
        w, v = screw[:3], screw[3:]
        factor = np.eye(4)
        if np.linalg.norm(w) > 0.5:
            point = np.cross(w, v)  # the foot of the axis
            r = Rotation.from_rotvec(w * np.arctan2(np.sin(theta), np.cos(theta))).as_matrix()
            factor[:3, :3] = r
            factor[:3, 3] = point - r @ point + (w @ v) * theta * w
        else:
            factor[:3, 3] = v * theta
        t = t @ factor
    return t @ home


def body_twist(T_base_tip: np.ndarray, T_base_target: np.ndarray) -> np.ndarray:
    """Vb = log(T⁻¹ T_d) as (ω, v): ω from scipy's Rotation, v = G⁻¹(θ) p (MR eq. 3.92)."""
    r_tip, p_tip = T_base_tip[:3, :3], T_base_tip[:3, 3]
    r = r_tip.T @ T_base_target[:3, :3]
    p = r_tip.T @ (T_base_target[:3, 3] - p_tip)
    phi = Rotation.from_matrix(r).as_rotvec()
    theta = float(np.linalg.norm(phi))
    if theta < 1e-12:
        return np.concatenate((phi, p))
    k = np.array([[0, -phi[2], phi[1]], [phi[2], 0, -phi[0]], [-phi[1], phi[0], 0]]) / theta
    g_inv = np.eye(3) / theta - 0.5 * k + (1 / theta - 0.5 / np.tan(theta / 2)) * (k @ k)
    return np.concatenate((phi, theta * (g_inv @ p)))


def rotation_error(T_base_tip: np.ndarray, T_base_target: np.ndarray) -> np.ndarray:
    """Rotation vector of R_target Rᵀ in base axes (scipy), the robust solver's ω error."""
    r = T_base_target[:3, :3] @ T_base_tip[:3, :3].T
    return Rotation.from_matrix(r).as_rotvec()


def wrapped(diff: np.ndarray, revolute: np.ndarray) -> np.ndarray:
    """Joint differences with revolute entries taken modulo 2π into [−π, π)."""
    return np.where(revolute, (diff + np.pi) % (2 * np.pi) - np.pi, diff)


def scaled(examples: int) -> int:
    """``examples`` under the CI profile, proportionally more under the thorough or fuzz ones."""
    return max(1, round(examples * settings().max_examples / settings.get_profile("ci").max_examples))


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    qv = rng.normal(size=4)
    qv /= np.linalg.norm(qv)
    w, x, y, z = qv
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def random_transform(rng: np.random.Generator, scale: float = 1.0) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = random_rotation(rng)
    t[:3, 3] = rng.normal(size=3) * scale
    return t


def random_screws(rng: np.random.Generator, types: str, *, pitch: bool = False) -> np.ndarray:
    """Unit screws: revolute with random axis through a random point (optionally with pitch)."""
    rows = []
    for kind in types:
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        if kind == PRISMATIC:
            rows.append(np.concatenate((np.zeros(3), d)))
        else:
            point = rng.normal(size=3)
            h = rng.normal() * 0.2 if pitch else 0.0
            rows.append(np.concatenate((d, -np.cross(d, point) + h * d)))
    return np.array(rows)


# Special relations a random joint axis may have with the previous one: the angle [rad] between
# near-parallel axes, the distance [m] between near-intersecting ones (0 = exact).
NEAR = (0.0, 1e-9, 1e-8, 1e-7, 1e-6)
RELATIONS = ("free", "free", "parallel", "intersecting", "coaxial")


@dataclass(frozen=True)
class ChainCase:
    """A random chain: its screws, home pose and limits, and how it was built (for messages).

    ``notes`` lists the planted special geometry, e.g. ``("3 parallel 1e-08",)``: joint 3's axis
    is 1e-8 rad from joint 2's. ``lower``/``upper`` are ±inf for unlimited joints.
    """

    screws: np.ndarray
    home: np.ndarray
    types: str
    lower: np.ndarray
    upper: np.ndarray
    notes: tuple[str, ...]

    @property
    def n(self) -> int:
        return len(self.types)

    @property
    def revolute(self) -> np.ndarray:
        return np.array([t == REVOLUTE for t in self.types])

    @property
    def limited(self) -> bool:
        return bool(np.isfinite(self.lower).any() or np.isfinite(self.upper).any())

    def chain(self, *, limits: bool = True):  # -> robokin.Chain (imported lazily)
        from robokin import Chain

        if not limits:
            return Chain.from_screws(self.screws, self.home)
        return Chain.from_screws(self.screws, self.home, lower=self.lower, upper=self.upper)

    def sample(self, rng: np.random.Generator, size: int | None = None) -> np.ndarray:
        """Configurations within the limits (±π rad, ±1 m where a side is unlimited)."""
        default = np.where(self.revolute, np.pi, 1.0)
        low = np.where(np.isfinite(self.lower), self.lower, -default)
        high = np.where(np.isfinite(self.upper), self.upper, default)
        low, high = np.minimum(low, high), np.maximum(low, high)
        return rng.uniform(low, high, (self.n,) if size is None else (size, self.n))

    def reach(self) -> float | None:
        """A bound on the distance from a fixed point (returned by :meth:`anchor`) to the tip.

        Consecutive points on the revolute axes are fixed relative to each other up to the
        travel of the prismatic joints between them (MR §4.1: each link is rigid), so the tip
        stays within the sum of those distances and travels. None when the workspace is
        unbounded (a screw with pitch, or a prismatic joint without limits).
        """
        point = self.anchor()
        total = 0.0
        for kind, screw, lo, hi in zip(self.types, self.screws, self.lower, self.upper, strict=True):
            if kind == PRISMATIC:
                if not (np.isfinite(lo) and np.isfinite(hi)):
                    return None
                total += max(abs(lo), abs(hi))
                continue
            w, v = screw[:3], screw[3:]
            if abs(w @ v) > 1e-12:
                return None
            on_axis = np.cross(w, v)
            nearest = on_axis + (point - on_axis) @ w * w
            total += float(np.linalg.norm(nearest - point))
            point = nearest
        return total + float(np.linalg.norm(self.home[:3, 3] - point))

    def anchor(self) -> np.ndarray:
        """A point fixed in the base: on the first revolute axis before any prismatic joint."""
        if self.types[0] == REVOLUTE:
            w, v = self.screws[0, :3], self.screws[0, 3:]
            return np.cross(w, v)
        return np.zeros(3)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _perpendicular(d: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A random unit vector perpendicular to the unit vector d."""
    x = rng.normal(size=3)
    return _unit(x - (x @ d) * d)


def _tilted(d: np.ndarray, angle: float, rng: np.random.Generator) -> np.ndarray:
    """The unit vector at exactly ``angle`` from d (in a random direction)."""
    return np.cos(angle) * d + np.sin(angle) * _perpendicular(d, rng)


def random_chain_case(
    rng: np.random.Generator,
    types: str,
    relations: tuple[str, ...],
    gaps: tuple[float, ...],
    *,
    pitch: bool = False,
    limits: bool = False,
    scale: float = 1.0,
) -> ChainCase:
    """Build a :class:`ChainCase` joint by joint.

    Args:
        rng: Source of the continuous values (directions, points, home, limits).
        types: ``"R"``/``"P"`` per joint.
        relations: Per joint, how its axis relates to the previous joint's: ``"free"``,
            ``"parallel"`` (direction within ``gaps[k]`` rad), ``"intersecting"`` (passes within
            ``gaps[k]`` m of it) or ``"coaxial"`` (both).
        gaps: Per joint, the angle or distance of the relation (0 = exact).
        pitch: Give revolute joints a random screw pitch.
        limits: Draw joint limits (some joints still unlimited, some wider than 2π).
        scale: Typical link length [m].
    """
    rows, notes = [], []
    direction = _unit(rng.normal(size=3))
    point = rng.normal(size=3) * 0.3 * scale
    for k, (kind, relation, gap) in enumerate(zip(types, relations, gaps, strict=True)):
        new_point = point + rng.normal(size=3) * 0.5 * scale
        new_direction = _unit(rng.normal(size=3))
        if k > 0 and relation in ("parallel", "coaxial"):
            new_direction = _tilted(direction, gap, rng) * rng.choice([-1.0, 1.0])
            notes.append(f"{k + 1} parallel {gap:g}")
        if k > 0 and relation in ("intersecting", "coaxial") and kind == REVOLUTE:
            # Put the new axis through a point at distance `gap` from the previous axis, offset
            # along the common normal so that the closest distance is exactly `gap`.
            base = point + rng.normal() * scale * direction
            normal = np.cross(direction, new_direction)
            if np.linalg.norm(normal) < 1e-3:  # (nearly) parallel: any perpendicular works
                normal = _perpendicular(direction, rng)
            new_point = base + gap * _unit(normal)
            if relation == "coaxial":
                new_point = base + gap * _perpendicular(direction, rng)
            notes.append(f"{k + 1} intersecting {gap:g}")
        if kind == PRISMATIC:
            rows.append(np.concatenate((np.zeros(3), new_direction)))
        else:
            h = rng.normal() * 0.2 * scale if pitch else 0.0
            rows.append(
                np.concatenate((new_direction, -np.cross(new_direction, new_point) + h * new_direction))
            )
            point = new_point
        direction = new_direction
    home = random_transform(rng, scale)
    home[:3, 3] += point
    lower, upper = _random_limits(rng, types, scale) if limits else (np.full(len(types), -np.inf),) * 2
    if not limits:
        upper = np.full(len(types), np.inf)
    return ChainCase(np.array(rows), home, types, lower, upper, tuple(notes))


def _random_limits(rng: np.random.Generator, types: str, scale: float) -> tuple[np.ndarray, np.ndarray]:
    lower, upper = [], []
    for kind in types:
        u = rng.random()
        if kind == PRISMATIC:
            lo = rng.uniform(-1.0, 0.5) * scale
            lower.append(lo)
            upper.append(lo + rng.uniform(0.2, 2.0) * scale)
        elif u < 0.25:
            lower.append(-np.inf)
            upper.append(np.inf)
        elif u < 0.35:  # multi-turn range
            lo = rng.uniform(-3 * np.pi, -np.pi)
            lower.append(lo)
            upper.append(lo + rng.uniform(2 * np.pi, 5 * np.pi))
        else:
            lo = rng.uniform(-np.pi, 0.5)
            lower.append(lo)
            upper.append(lo + rng.uniform(0.5, 2 * np.pi))
    return np.array(lower), np.array(upper)


@st.composite
def chain_cases(
    draw: st.DrawFn,
    min_dof: int = 1,
    max_dof: int = 9,
    *,
    limits: bool | None = None,
    pitch: bool | None = None,
    prismatic: bool = True,
) -> ChainCase:
    """Random valid chains: 1–9 joints, revolute and prismatic mixed, random axes, offsets and home
    pose, with and without limits, with planted near-parallel and near-intersecting axes.

    The structure (joint count, types, special relations and their size) is drawn by hypothesis,
    so failures shrink to the simplest structure; the continuous values come from a seeded
    generator.
    """
    n = draw(st.integers(min_dof, max_dof))
    kinds = [REVOLUTE, REVOLUTE, PRISMATIC] if prismatic else [REVOLUTE]
    types = "".join(draw(st.sampled_from(kinds)) for _ in range(n))
    relations = tuple(draw(st.sampled_from(RELATIONS)) for _ in range(n))
    gaps = tuple(draw(st.sampled_from(NEAR)) for _ in range(n))
    with_pitch = draw(st.booleans()) if pitch is None else pitch
    with_limits = draw(st.booleans()) if limits is None else limits
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    return random_chain_case(rng, types, relations, gaps, pitch=with_pitch, limits=with_limits)


@st.composite
def chains(draw: st.DrawFn, min_dof: int = 1, max_dof: int = 9) -> tuple[np.ndarray, np.ndarray, str]:
    """(space screws (n, 6), home (4, 4), joint types) of a random chain (see :func:`chain_cases`)."""
    case = draw(chain_cases(min_dof, max_dof, limits=False))
    return case.screws, case.home, case.types


def configurations(n: int, scale: float = np.pi) -> st.SearchStrategy[np.ndarray]:
    return st.lists(
        st.floats(-scale, scale, allow_nan=False, allow_infinity=False), min_size=n, max_size=n
    ).map(np.array)


def scaled_chain(chain, scale: float):  # (robokin.Chain, float) -> robokin.Chain
    """The same arm with every length multiplied by ``scale`` (revolute v = −ω × p scales too)."""
    from robokin import Chain, JointType

    s = np.array(chain.screws_space)
    revolute = np.array([t is JointType.REVOLUTE for t in chain.joint_types])
    s[revolute, 3:] *= scale
    home = np.array(chain.home)
    home[:3, 3] *= scale
    lower, upper = np.array(chain.lower), np.array(chain.upper)
    lower[~revolute] *= scale
    upper[~revolute] *= scale
    return Chain.from_screws(s, home, lower=lower, upper=upper)
