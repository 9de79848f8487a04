"""Properties of the closed-form solvers on random chains: each family, perturbed copies, generic chains.

Chains are built to match a family from random DH-like parameters (MR §4.1 / Corke's standard DH,
converted to space screws here): PUMA-type with and without shoulder and elbow offsets, the
skew-elbow PUMA variant (axes 1 and 2 meeting), Stanford-type, UR-type and planar 2R/3R arms,
with random joint offsets, tool frames, joint limits, base placements and joint-axis flips. On
them, and on the same arms with one axis tilted by 1e-7…1e-5 rad, each test asserts that

* the family's solver matches (exactly, or approximately with every answer refined);
* every returned solution reproduces the target to 1e-9 (measured with the screw motions of
  the joints written out here, never with robokin's forward kinematics);
* the drawn configuration is among the solutions (revolute joints modulo 2π);
* ``within_limits`` is true to the limits and ``singular`` appears only where the task
  Jacobian (from the definition, MR eq. 5.11) loses rank.

On random generic chains every registered analytic solver either refuses with a reason or
returns only correct solutions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import robokin as rk
from robokin.ik import NotApplicable, get_solver, solver_names
from tests.strategies import ad, chains, poe_fk, poe_jacobian_space, random_transform, scaled

TOL = 1e-9
LIMIT_SLACK = 1e-10  # the solvers' default limit_tolerance
FAMILIES = ("puma", "puma-no-offsets", "puma-skew-elbow", "stanford", "ur", "planar2r", "planar3r")
EXPECTED = {
    "puma": "puma-type",
    "puma-no-offsets": "puma-type",
    "puma-skew-elbow": "puma-type",
    "stanford": "stanford-type",
    "ur": "ur-type",
    "planar2r": "planar-2r",
    "planar3r": "planar-3r",
}


# ---------------------------------------------------------------------------------- chain builders


def dh_transform(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Standard DH: Rz(θ) Tz(d) Tx(a) Rx(α)."""
    ct, st_, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array(
        [[ct, -st_ * ca, st_ * sa, a * ct], [st_, ct * ca, -ct * sa, a * st_], [0, sa, ca, d], [0, 0, 0, 1.0]]
    )


def dh_screws(rows: list[tuple[float, float, float, float]], types: str, tool: np.ndarray):
    """Space screws and home pose: joint i turns (slides) about z of frame i − 1 at q = 0."""
    t = np.eye(4)
    screws = []
    for (theta, d, a, alpha), kind in zip(rows, types, strict=True):
        z, o = t[:3, 2], t[:3, 3]
        screws.append(np.r_[z, -np.cross(z, o)] if kind == "R" else np.r_[0.0, 0.0, 0.0, z])
        t = t @ dh_transform(theta, d, a, alpha)
    return np.array(screws), t @ tool


@dataclass
class Arm:
    """A random arm of one family, with the points its solver's relations refer to."""

    family: str
    screws: np.ndarray
    home: np.ndarray
    types: str
    lower: np.ndarray
    upper: np.ndarray
    # (joint, point, partner): tilting that joint's axis about a pivot away from the point breaks
    # a relation (point None: any pivot does, e.g. for parallel axes). A partner joint means the
    # point is where only these two axes meet: the tilt must then leave their common plane.
    related: list[tuple[int, np.ndarray | None, int | None]]

    def chain(self) -> rk.Chain:
        return rk.Chain.from_screws(self.screws, self.home, lower=self.lower, upper=self.upper)


def twist_angle(rng: np.random.Generator) -> float:
    """A DH twist bounded away from 0 and π (the axes are then clearly not parallel)."""
    return float(rng.choice([-1.0, 1.0]) * rng.uniform(0.4, math.pi - 0.4))


def offset(rng: np.random.Generator, present: bool) -> float:
    return float(rng.choice([-1.0, 1.0]) * rng.uniform(0.05, 0.4)) if present else 0.0


def random_limits(rng: np.random.Generator, types: str) -> tuple[np.ndarray, np.ndarray]:
    """Per joint one of: none, ±2π, a range narrower than 2π, a wide range not containing
    (−π, π], a one-sided limit; prismatic joints get a finite range."""
    lo, hi = np.full(len(types), -np.inf), np.full(len(types), np.inf)
    for j, kind in enumerate(types):
        if kind == "P":
            lo[j], hi[j] = rng.uniform(-0.4, 0.0), rng.uniform(0.2, 1.0)
            continue
        pick = int(rng.integers(5))
        if pick == 1:
            lo[j], hi[j] = -2 * np.pi, 2 * np.pi
        elif pick == 2:
            c, w = rng.uniform(-2.0, 2.0), rng.uniform(1.5, 5.5)
            lo[j], hi[j] = c - w / 2, c + w / 2
        elif pick == 3:
            c, w = rng.uniform(1.5, 3.0) * rng.choice([-1.0, 1.0]), rng.uniform(6.5, 9.0)
            lo[j], hi[j] = c - w / 2, c + w / 2
        elif pick == 4:
            lo[j] = rng.uniform(-3.0, 0.0)
    return lo, hi


def build(family: str, rng: np.random.Generator, *, singular_wrist: bool = False) -> tuple[Arm, dict]:
    """A random arm of ``family`` and facts for drawing configurations (DH joint offsets)."""
    theta0 = rng.uniform(-np.pi, np.pi, 6)
    tool = random_transform(rng, scale=0.1)
    length = lambda: float(rng.uniform(0.2, 0.8))  # noqa: E731
    facts: dict = {}
    if family in ("puma", "puma-no-offsets", "puma-skew-elbow", "stanford"):
        with_offsets = family != "puma-no-offsets"
        alpha4 = twist_angle(rng)
        alpha5 = -alpha4 if singular_wrist else twist_angle(rng)
        wrist = [
            (theta0[3], length(), 0.0, alpha4),
            (theta0[4], 0.0, 0.0, alpha5),
            (theta0[5], length(), 0.0, 0.0),
        ]
        if family == "stanford":
            types = "RRPRRR"
            rows = [
                (theta0[0], length(), 0.0, twist_angle(rng)),
                (theta0[1], offset(rng, True), offset(rng, bool(rng.integers(2))), twist_angle(rng)),
                (theta0[2], length(), offset(rng, bool(rng.integers(2))), twist_angle(rng)),
            ]
        elif family == "puma-skew-elbow":
            types = "RRRRRR"
            rows = [
                (theta0[0], length(), 0.0, twist_angle(rng)),
                (theta0[1], offset(rng, True), length(), twist_angle(rng)),
                (theta0[2], offset(rng, True), offset(rng, True), twist_angle(rng)),
            ]
        else:
            types = "RRRRRR"
            present = [with_offsets and bool(rng.integers(2)) for _ in range(4)]
            rows = [
                (theta0[0], length(), offset(rng, present[0]), twist_angle(rng)),
                (theta0[1], offset(rng, present[1]), length(), 0.0),
                (theta0[2], offset(rng, present[2]), offset(rng, present[3]), twist_angle(rng)),
            ]
        rows += wrist
        screws, home = dh_screws(rows, types, tool)
        frames = np.eye(4)
        origins = []
        for row in rows:
            frames = frames @ dh_transform(*row)
            origins.append(frames[:3, 3].copy())
        centre = origins[3]  # o4: where axes 4, 5 and 6 meet
        related: list[tuple[int, np.ndarray | None, int | None]] = [
            (3, centre, None),
            (4, centre, None),
            (5, centre, None),
        ]
        if family in ("puma", "puma-no-offsets"):
            related += [(1, None, None), (2, None, None)]
        else:
            shoulder = origins[0]  # o1: where axes 1 and 2 meet
            related += [(0, shoulder, 1), (1, shoulder, 0)]
        facts["theta5"] = theta0[4]
    elif family == "ur":
        types = "RRRRRR"
        rows = [
            (theta0[0], length(), offset(rng, bool(rng.integers(2))), twist_angle(rng)),
            (theta0[1], offset(rng, bool(rng.integers(2))), length() * rng.choice([-1, 1]), 0.0),
            (theta0[2], offset(rng, bool(rng.integers(2))), length() * rng.choice([-1, 1]), 0.0),
            (theta0[3], offset(rng, True), 0.0, twist_angle(rng)),
            (theta0[4], offset(rng, True), 0.0, twist_angle(rng)),
            (theta0[5], length(), 0.0, 0.0),
        ]
        screws, home = dh_screws(rows, types, tool)
        frames = np.eye(4)
        for row in rows[:5]:
            frames = frames @ dh_transform(*row)
        point = frames[:3, 3].copy()  # o5: where axes 5 and 6 meet
        related = [(1, None, None), (2, None, None), (3, None, None), (4, point, 5), (5, point, 4)]
    else:
        n = 2 if family == "planar2r" else 3
        types = "R" * n
        rows = [(theta0[i], offset(rng, bool(rng.integers(2))), length(), 0.0) for i in range(n)]
        if n == 3:
            rows[2] = (theta0[2], 0.0, offset(rng, True), 0.0)
        tool = random_transform(rng, scale=0.05)
        screws, home = dh_screws(rows, types, tool)
        related = [(j, None, None) for j in range(n)]
    lower, upper = random_limits(rng, types)
    return Arm(family, screws, home, types, lower, upper, related), facts


def mount(arm: Arm, T_world_base: np.ndarray) -> None:
    """Place the arm's base at T_world_base (screws Ad_T S, home T M), in place."""
    arm.screws = (ad(T_world_base) @ arm.screws.T).T
    arm.home = T_world_base @ arm.home
    r, t = T_world_base[:3, :3], T_world_base[:3, 3]
    arm.related = [(j, None if p is None else r @ p + t, other) for j, p, other in arm.related]


def flip(arm: Arm, joints: list[int]) -> None:
    """Reverse the sign convention of ``joints`` (S → −S, limits negated), in place."""
    arm.screws[joints] *= -1
    lo, hi = arm.lower.copy(), arm.upper.copy()
    arm.lower[joints], arm.upper[joints] = -hi[joints], -lo[joints]


def tilt(arm: Arm, rng: np.random.Generator, angle: float) -> int:
    """Turn one related axis by ``angle`` about a normal through a pivot away from its point."""
    joint, point, partner = arm.related[int(rng.integers(len(arm.related)))]
    w, v = arm.screws[joint, :3], arm.screws[joint, 3:]
    foot = np.cross(w, v)
    if point is None:
        pivot = foot + rng.uniform(-0.5, 0.5) * w
    else:
        base = foot + ((point - foot) @ w) * w  # the point's foot on the axis
        pivot = base + rng.choice([-1.0, 1.0]) * rng.uniform(0.2, 0.5) * w
    # For a pair, turn about a normal within the pair's plane: the axis leaves the plane.
    n = rng.normal(size=3) if partner is None else np.cross(np.cross(w, arm.screws[partner, :3]), w)
    n -= (n @ w) * w
    w2 = Rotation.from_rotvec(n / np.linalg.norm(n) * angle).as_matrix() @ w
    arm.screws[joint] = np.r_[w2, -np.cross(w2, pivot)]
    return joint


# ---------------------------------------------------------------------------------- references


def screw_motion(screw: np.ndarray, theta: float) -> np.ndarray:
    """e^[S]θ as the screw motion it is (MR §3.3.2): Rodrigues' rotation about the axis through
    q = ω × v plus the translation hθω of the pitch h; for a prismatic joint a translation θv."""
    w, v = screw[:3], screw[3:]
    out = np.eye(4)
    if np.linalg.norm(w) < 0.5:
        out[:3, 3] = theta * v
        return out
    k = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    r = np.eye(3) + math.sin(theta) * k + (1.0 - math.cos(theta)) * (k @ k)  # MR eq. 3.51
    point = np.cross(w, v)
    out[:3, :3] = r
    out[:3, 3] = point - r @ point + (w @ v) * theta * w
    return out


def reference_fk(screws: np.ndarray, home: np.ndarray, q: np.ndarray) -> np.ndarray:
    """T(θ) = e^[S₁]θ₁ ⋯ e^[Sₙ]θₙ M (MR eq. 4.14), one screw motion at a time."""
    t = np.eye(4)
    for screw, theta in zip(screws, q, strict=True):
        t = t @ screw_motion(screw, float(theta))
    return t @ home


def reference_jacobian(screws: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Space Jacobian by its definition J_si = Ad(e^[S₁]θ₁ ⋯ e^[Sᵢ₋₁]θᵢ₋₁) Sᵢ (MR eq. 5.11)."""
    t = np.eye(4)
    columns = []
    for screw, theta in zip(screws, q, strict=True):
        columns.append(ad(t) @ screw)
        t = t @ screw_motion(screw, float(theta))
    return np.array(columns).T


def reference_errors(screws: np.ndarray, home: np.ndarray, q: np.ndarray, T: np.ndarray):
    """Position [m] and rotation-angle [rad] gaps of each row of q, by scipy's expm (MR eq. 4.14)."""
    dp, dw = [], []
    for row in np.atleast_2d(q):
        tip = reference_fk(screws, home, row)
        dp.append(np.linalg.norm(tip[:3, 3] - T[:3, 3]))
        dw.append(Rotation.from_matrix(tip[:3, :3].T @ T[:3, :3]).magnitude())
    return np.array(dp), np.array(dw)


def task_rank_deficiency(screws: np.ndarray, home: np.ndarray, q: np.ndarray, position_only: bool) -> float:
    """σ_min / σ_max of the task Jacobian at q: the space Jacobian (MR eq. 5.11), or for a
    position task the velocity of the tip point (v + ω × p); for planar arms the motion stays in
    a 3- (or 2-) dimensional space, so the generic rank is min(6, n) (position: min(3, n))."""
    jac = reference_jacobian(screws, q)
    if position_only:
        p = reference_fk(screws, home, q)[:3, 3]
        jac = jac[3:] + np.cross(jac[:3].T, p).T
    sigma = np.linalg.svd(jac, compute_uv=False)
    rank = min(jac.shape)
    return float(sigma[rank - 1] / sigma[0])


def revolute_mask(types: str) -> np.ndarray:
    return np.array([t == "R" for t in types])


def joint_gap(types: str, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Largest joint difference of each row of a from b, revolute joints modulo 2π."""
    d = np.atleast_2d(a) - b
    rev = revolute_mask(types)
    d[:, rev] = (d[:, rev] + np.pi) % (2 * np.pi) - np.pi
    return np.abs(d).max(axis=1)


def draw_q(arm: Arm, rng: np.random.Generator) -> np.ndarray:
    q = rng.uniform(-np.pi, np.pi, len(arm.types))
    for j, kind in enumerate(arm.types):
        if kind == "P":
            q[j] = rng.uniform(arm.lower[j] - 0.2, arm.upper[j] + 0.2)  # sometimes out of range
    return q


def check_answers(
    arm: Arm, found: rk.ik.IKSolutions, T: np.ndarray, *, position_only: bool, n_max: int
) -> None:
    """Every answer reproduces T, has true limit flags, and is singular only where it is."""
    q = np.asarray(found.q)
    assert q.shape == (len(found), len(arm.types))
    for name in ("q", "singular", "within_limits", "position_error", "orientation_error", "refined"):
        assert not getattr(found, name).flags.writeable, name
        assert getattr(found, name).shape[0] == len(found), name
    assert len(found) <= n_max
    assert np.isfinite(q).all()
    dp, dw = reference_errors(arm.screws, arm.home, q, T)
    assert (dp <= TOL).all(), dp
    if not position_only:
        assert (dw <= TOL).all(), dw
    # Reported errors are honest (they bound the true ones, up to rounding).
    assert (np.asarray(found.position_error) >= dp - 1e-12).all()
    inside = (q >= arm.lower - LIMIT_SLACK) & (q <= arm.upper + LIMIT_SLACK)
    assert (inside.all(axis=1) == np.asarray(found.within_limits)).all()
    # Revolute values are in (−π, π] where that is within the limits.
    rev = revolute_mask(arm.types)
    plain = np.pi - np.mod(np.pi - q, 2 * np.pi)
    usable = (plain >= arm.lower - LIMIT_SLACK) & (plain <= arm.upper + LIMIT_SLACK) & rev
    assert np.abs(np.where(usable, q - plain, 0.0)).max(initial=0.0) <= 1e-12
    for row, flagged in zip(q, np.asarray(found.singular), strict=True):
        if flagged:
            assert task_rank_deficiency(arm.screws, arm.home, row, position_only) < 1e-5
    # Distinct answers (the same configuration is never listed twice).
    if len(found) > 1:
        pairwise = np.array([joint_gap(arm.types, q, row) for row in q])
        assert (pairwise + np.eye(len(found)) > 1e-9).all()


def solve_family(
    arm: Arm, q: np.ndarray, expected: str, *, approximate: bool, near: float = 1e-5
) -> tuple[bool, bool]:
    """Solve fk(q) on the arm; check detection and answers.

    Returns:
        (q found, q near-singular: the task Jacobian's σ_min/σ_max below ``near``).
    """
    chain = arm.chain()
    assert chain.analytic_solver == expected, {m.name: m.reason for m in chain.solver_report()}
    solver = get_solver(expected).for_chain(chain)
    assert solver.approximate == approximate, solver.match_note
    assert solver.match_note.startswith("approximate geometry" if approximate else "exact geometry")
    position_only = expected == "planar-2r"
    T = reference_fk(arm.screws, arm.home, q)
    found = chain.ik_all(T)
    check_answers(arm, found, T, position_only=position_only, n_max=len(solver.branches))
    if approximate:
        assert np.asarray(found.refined).all()
    else:  # exact answers are polished only near a singularity, where the closed form loses digits
        for row in np.asarray(found.q)[np.asarray(found.refined)]:
            assert task_rank_deficiency(arm.screws, arm.home, row, position_only) < 1e-3
    # The batched paths agree: one target (floats) and nine (numpy arrays, 8 more random targets).
    others = [
        reference_fk(arm.screws, arm.home, row)
        for row in np.random.default_rng(1).uniform(-3, 3, (8, len(q)))
    ]
    for batch in (solver.solve_all_batch(T[None])[0], solver.solve_all_batch(np.stack([T, *others]))[0]):
        assert batch.labels == found.labels
        np.testing.assert_allclose(batch.q, found.q, atol=1e-9)
    hit = len(found) > 0 and joint_gap(arm.types, found.q, q).min() <= TOL
    near_singular = task_rank_deficiency(arm.screws, arm.home, q, position_only) < near
    inside = bool(((q >= arm.lower) & (q <= arm.upper)).all())
    if hit and inside and not near_singular:
        # The answer nearest a seed close to q is q itself, as q's own 2π-equivalent.
        seed = q + np.random.default_rng(0).normal(scale=1e-4, size=q.shape)
        result = chain.ik(T, q0=seed, solver=expected)
        assert result.success, result.message
        assert result.solver == expected
        assert np.abs(np.asarray(result.q) - q).max() <= TOL
        assert result.refined == approximate
        # auto: the closed form where it matches exactly, the numerical default on approximate
        # geometry (faster there for one solution); both reach the target.
        automatic = chain.ik(T, q0=seed)
        assert automatic.success, automatic.message
        assert automatic.solver == ("robust" if approximate else expected)
    return bool(hit), near_singular


# ---------------------------------------------------------------------------------- family properties


@settings(max_examples=scaled(300))
@given(
    family=st.sampled_from(FAMILIES),
    seed=st.integers(0, 2**32 - 1),
    mounted=st.booleans(),
    flips=st.lists(st.integers(0, 5), max_size=3),
)
def test_family_chains_are_detected_and_solved_completely(family, seed, mounted, flips):
    rng = np.random.default_rng(seed)
    arm, _ = build(family, rng)
    if mounted:
        mount(arm, random_transform(rng, scale=2.0))
    flipped = sorted({j % len(arm.types) for j in flips})
    flip(arm, flipped)
    q = draw_q(arm, rng)
    # Within σ_min/σ_max < 1e-5 of a singularity, joint values are only determined to about
    # ε/σ_min (the pose still to rounding): such draws are excused from the 1e-9 match.
    hit, near = solve_family(arm, q, EXPECTED[family], approximate=False)
    assert hit or near, f"q = {q} not among the solutions"


@settings(max_examples=scaled(150))
@given(
    family=st.sampled_from(FAMILIES),
    seed=st.integers(0, 2**32 - 1),
    exponent=st.floats(-7.0, -5.0),
)
def test_near_matching_geometry_is_approximate_and_refined(family, seed, exponent):
    rng = np.random.default_rng(seed)
    arm, _ = build(family, rng)
    mount(arm, random_transform(rng, scale=1.0))
    flip(arm, [int(rng.integers(len(arm.types)))])
    tilt(arm, rng, 10.0**exponent)
    q = draw_q(arm, rng)
    # Within ~ deviation / σ of a singularity the idealised answers can be far from the true ones
    # (Δq ~ deviation / σ_min), too far to seed Newton–Raphson: such draws are excused.
    hit, near = solve_family(arm, q, EXPECTED[family], approximate=True, near=30.0 * 10.0**exponent)
    assert hit or near, f"q = {q} not among the refined solutions"


@settings(max_examples=scaled(100))
@given(
    family=st.sampled_from(["puma", "puma-skew-elbow", "stanford"]),
    seed=st.integers(0, 2**32 - 1),
    mounted=st.booleans(),
)
def test_aligned_wrists_give_flagged_representatives(family, seed, mounted):
    """With α5 = −α4 and θ5 = 0 axes 4 and 6 line up: only θ4 + θ6 is determined."""
    rng = np.random.default_rng(seed)
    arm, facts = build(family, rng, singular_wrist=True)
    if mounted:
        mount(arm, random_transform(rng, scale=1.0))
    q = draw_q(arm, rng)
    q[4] = -facts["theta5"]  # DH θ5 = 0
    chain = arm.chain()
    T = reference_fk(arm.screws, arm.home, q)
    found = chain.ik_all(T)
    check_answers(arm, found, T, position_only=False, n_max=8)
    assert len(found)
    # The wrist branch that aligns the axes is a representative, flagged singular; the drawn q
    # matches it in every joint but 4 and 6, whose sum (signed by the axis directions) it keeps.
    singular = np.asarray(found.singular)
    d = found.q - q
    d[:, revolute_mask(arm.types)] = (d[:, revolute_mask(arm.types)] + np.pi) % (2 * np.pi) - np.pi
    same_arm = np.abs(d[:, [0, 1, 2, 4]]).max(axis=1) <= 1e-7
    assert same_arm.any(), d
    assert singular[same_arm].all()


# ---------------------------------------------------------------------------------- generic chains


def prepared(name: str, chain: rk.Chain):
    """The solver ``name`` prepared for ``chain``, or the NotApplicable it raised."""
    try:
        return get_solver(name).for_chain(chain)
    except NotApplicable as refusal:
        return refusal


def check_solver_on(chain: rk.Chain, screws: np.ndarray, home: np.ndarray, types: str, rng) -> int:
    """Each analytic solver refuses ``chain`` with a reason or answers correctly. Returns #matched."""
    report = {m.name: m for m in chain.solver_report()}
    matched = 0
    for name in solver_names(analytic=True):
        if not get_solver(name).auto:  # opt-in solvers (tests/test_ik_families.py and others)
            if get_solver(name).auto_all and report[name].matched:  # auto's ik_all solver
                # (or its ik solver too, where it matched exactly and nothing before it did)
                assert "solver='auto'" in report[name].reason or chain.analytic_solver == name
            else:
                assert not report[name].matched
                assert "opt in" in report[name].reason or get_solver(name).auto_all
            continue
        solver = prepared(name, chain)
        if isinstance(solver, NotApplicable):
            assert solver.solver == name
            assert solver.reason
            assert not report[name].matched
            assert report[name].reason == solver.reason
            continue
        matched += 1
        assert report[name].matched
        lower, upper = np.asarray(chain.lower), np.asarray(chain.upper)
        arm = Arm("generic", screws, home, types, lower, upper, [])
        for q in rng.uniform(-np.pi, np.pi, (3, len(types))):
            T = reference_fk(screws, home, q)
            found = solver.solve_all(T)
            check_answers(arm, found, T, position_only=solver.position_only, n_max=len(solver.branches))
    return matched


@settings(max_examples=scaled(200))
@given(chains(min_dof=1, max_dof=7), st.integers(0, 2**32 - 1))
def test_generic_chains_are_refused_with_reasons_or_solved_correctly(spec, seed):
    screws, home, types = spec
    chain = rk.Chain.from_screws(screws, home)
    check_solver_on(chain, screws, home, types, np.random.default_rng(seed))


@settings(max_examples=scaled(100))
@given(
    family=st.sampled_from(FAMILIES),
    seed=st.integers(0, 2**32 - 1),
    exponent=st.floats(-4.0, -1.0),
)
def test_family_chains_bent_beyond_refinement_are_refused_or_solved_correctly(family, seed, exponent):
    """Tilts of 1e-4…1e-1 rad: within angle_tolerance the answers must still all be right."""
    rng = np.random.default_rng(seed)
    arm, _ = build(family, rng)
    mount(arm, random_transform(rng, scale=1.0))
    tilt(arm, rng, 10.0**exponent)
    check_solver_on(arm.chain(), arm.screws, arm.home, arm.types, rng)


@pytest.mark.parametrize("pitch", [5e-10, 1e-7])
def test_revolute_joints_with_a_tiny_pitch_are_not_wrapped_away(pitch):
    """A screw pitch makes a 2π turn move the tip: answers must still reproduce the pose."""
    rng = np.random.default_rng(3)
    arm, _ = build("ur", rng)
    w = arm.screws[0, :3]
    arm.screws[0, 3:] += pitch * w
    chain = arm.chain()
    q = np.array([3.0, -2.5, 2.8, -3.0, 2.9, -2.7])
    T = reference_fk(arm.screws, arm.home, q)
    solver = prepared("ur-type", chain)
    if isinstance(solver, NotApplicable):
        assert "pitch" in solver.reason
        return
    found = solver.solve_all(T)
    check_answers(arm, found, T, position_only=False, n_max=8)
    assert joint_gap(arm.types, found.q, q).min() <= TOL


@settings(max_examples=scaled(20))
@given(chains(min_dof=1, max_dof=7), st.integers(0, 2**32 - 1))
def test_the_reference_kinematics_agree_with_the_matrix_exponential(spec, seed):
    screws, home, _ = spec
    q = np.random.default_rng(seed).uniform(-4.0, 4.0, len(screws))
    np.testing.assert_allclose(reference_fk(screws, home, q), poe_fk(screws, home, q), atol=1e-10)
    np.testing.assert_allclose(reference_jacobian(screws, q), poe_jacobian_space(screws, q), atol=1e-10)
