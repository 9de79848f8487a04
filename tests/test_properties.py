"""Properties of every public operation over random chains (``tests.strategies.chain_cases``).

The chains have 1–9 joints, revolute and prismatic mixed, random axes, offsets and home poses,
with and without limits, and planted near-parallel (1e-9…1e-6 rad) and near-intersecting
(1e-9…1e-6 m) axes. Every answer is checked against an independent reference: scipy's matrix
exponential and logarithm (tests/strategies.py), central finite differences, or the definition of
the quantity; never against robokin itself.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import robokin as rk
import robokin.robots
from robokin.ik import NotApplicable, get_solver, solver_names
from tests.reference import fd_jacobians
from tests.strategies import (
    ChainCase,
    ad,
    body_twist,
    chain_cases,
    poe_fk,
    poe_fk_body,
    poe_fk_screw_motions,
    poe_jacobian_body,
    poe_jacobian_space,
    random_transform,
    rotation_error,
    scaled,
    wrapped,
)

TOL = 1e-6  # the solvers' default success tolerances [m], [rad]
SLACK = 1.0 + 1e-6  # rounding differences between robokin's FK and the scipy reference
SEEDS = st.integers(0, 2**31 - 1)
BATCHES = st.sampled_from([(), (1,), (5,), (2, 3), (0,), (3, 0)])


def with_links(case: ChainCase, rng: np.random.Generator) -> tuple[rk.Chain, dict]:
    """The case's chain with three extra named frames after random numbers of joints."""
    links = {f"link{i}": (int(rng.integers(0, case.n + 1)), random_transform(rng)) for i in range(3)}
    chain = rk.Chain(
        case.screws,
        case.home,
        joint_names=[f"j{i}" for i in range(case.n)],
        joint_types=[rk.JointType.REVOLUTE if t == "R" else rk.JointType.PRISMATIC for t in case.types],
        lower=case.lower,
        upper=case.upper,
        links=links,
    )
    return chain, links


def with_mimics(case: ChainCase, rng: np.random.Generator) -> tuple[rk.Chain, np.ndarray, np.ndarray]:
    """The case's chain with some joints following others: q_full = A q + b."""
    m = case.n
    followers = sorted(rng.choice(m, size=int(rng.integers(1, m)), replace=False).tolist())
    variables = [j for j in range(m) if j not in followers]
    a = np.zeros((m, len(variables)))
    b = np.zeros(m)
    mimics = []
    for var, j in enumerate(variables):
        a[j, var] = 1.0
    for j in followers:
        master, mult, off = int(rng.integers(0, len(variables))), rng.uniform(-2, 2), rng.uniform(-1, 1)
        a[j, master], b[j] = mult, off
        mimics.append(rk.Mimic(j, master, mult, off))
    chain = rk.Chain(
        case.screws,
        case.home,
        joint_names=[f"v{i}" for i in range(len(variables))],
        joint_types=[rk.JointType.REVOLUTE if t == "R" else rk.JointType.PRISMATIC for t in case.types],
        lower=np.full(len(variables), -np.inf),
        upper=np.full(len(variables), np.inf),
        mimics=mimics,
    )
    return chain, a, b


def assert_within_limits(chain: rk.Chain, q: np.ndarray) -> None:
    assert np.all(q >= chain.lower), (q, chain.lower)
    assert np.all(q <= chain.upper), (q, chain.upper)


def assert_reaches(
    case: ChainCase, q: np.ndarray, target: np.ndarray, mask: np.ndarray | None = None
) -> None:
    """The independent FK at q meets the target within TOL in the constrained directions."""
    tip = poe_fk(case.screws, case.home, q)
    w = rotation_error(tip, target)
    v = target[:3, 3] - tip[:3, 3]
    mask = np.ones(6, bool) if mask is None else mask
    assert np.linalg.norm(w[mask[:3]]) <= TOL * SLACK, (case.notes, w)
    assert np.linalg.norm(v[mask[3:]]) <= TOL * SLACK, (case.notes, v)


# ------------------------------------------------------------------------------ FK and Jacobians


@settings(max_examples=scaled(40))
@given(chain_cases(), SEEDS)
def test_space_and_body_forms_agree_with_their_definitions(case: ChainCase, seed: int) -> None:
    rng = np.random.default_rng(seed)
    q = case.sample(rng)
    space = case.chain()
    screws_body = (ad(np.linalg.inv(case.home)) @ case.screws.T).T  # B_i = Ad(M⁻¹) S_i (MR eq. 4.15)
    body = rk.Chain.from_screws(screws_body, case.home, "body", lower=case.lower, upper=case.upper)
    expected = poe_fk(case.screws, case.home, q)
    scale = 1.0 + np.abs(expected[:3, 3]).max()
    atol = 1e-11 * scale
    np.testing.assert_allclose(space.screws_body, screws_body, atol=1e-11 * scale)
    np.testing.assert_allclose(body.screws_space, space.screws_space, atol=1e-11 * scale)
    for chain in (space, body):
        np.testing.assert_allclose(chain.fk(q), expected, atol=atol)
        np.testing.assert_allclose(chain.fk(q), poe_fk_body(screws_body, case.home, q), atol=atol)
        np.testing.assert_allclose(chain.jacobian(q, "space"), poe_jacobian_space(case.screws, q), atol=atol)
        np.testing.assert_allclose(chain.jacobian(q, "body"), poe_jacobian_body(screws_body, q), atol=atol)
        t, jb = chain.fk_jacobian(q, "body")
        np.testing.assert_allclose(t, expected, atol=atol)
        np.testing.assert_allclose(jb, poe_jacobian_body(screws_body, q), atol=atol)


@settings(max_examples=scaled(30))
@given(chain_cases(max_dof=7), SEEDS)
def test_jacobians_of_every_link_match_finite_differences(case: ChainCase, seed: int) -> None:
    rng = np.random.default_rng(seed)
    chain, links = with_links(case, rng)
    q = case.sample(rng)
    for link in (None, chain.base_link, *links):
        js, jb = fd_jacobians(chain, q, link)
        scale = 1.0 + np.abs(chain.fk(q, link)[:3, 3]).max()
        np.testing.assert_allclose(chain.jacobian(q, "space", link), js, atol=3e-7 * scale, err_msg=str(link))
        np.testing.assert_allclose(chain.jacobian(q, "body", link), jb, atol=3e-7 * scale, err_msg=str(link))
    for name, (k, pose) in links.items():
        # T_base_link(q) = e^[S1]θ1 ⋯ e^[Sk]θk · T_base_link(0)  (MR eq. 4.14 up to joint k)
        expected = poe_fk(case.screws[:k], pose, q[:k])
        np.testing.assert_allclose(chain.fk(q, name), expected, atol=1e-10 * (1 + np.abs(expected).max()))


@settings(max_examples=scaled(30))
@given(chain_cases(min_dof=2), SEEDS)
def test_mimic_joints_follow_the_chain_rule(case: ChainCase, seed: int) -> None:
    rng = np.random.default_rng(seed)
    chain, a, b = with_mimics(case, rng)
    q = rng.uniform(-2, 2, chain.dof)
    full = a @ q + b
    expected = poe_fk(case.screws, case.home, full)
    atol = 1e-10 * (1 + np.abs(expected[:3, 3]).max())
    np.testing.assert_allclose(chain.fk(q), expected, atol=atol)
    # ∂T/∂q = ∂T/∂θ · A: the Jacobian of the variables is that of the moving joints times A.
    np.testing.assert_allclose(chain.jacobian(q), poe_jacobian_space(case.screws, full) @ a, atol=atol)
    _, jb = fd_jacobians(chain, q)
    np.testing.assert_allclose(chain.jacobian(q, "body"), jb, atol=3e-7 * (1 + np.abs(expected).max()))
    qs = rng.uniform(-2, 2, (4, chain.dof))
    for i, row in enumerate(qs):
        np.testing.assert_allclose(chain.fk(qs)[i], poe_fk(case.screws, case.home, a @ row + b), atol=atol)
        np.testing.assert_allclose(chain.jacobian(qs, "body")[i], chain.jacobian(row, "body"), atol=atol)


@settings(max_examples=scaled(30))
@given(chain_cases(), BATCHES, SEEDS)
def test_batched_evaluation_equals_looped(case: ChainCase, batch: tuple[int, ...], seed: int) -> None:
    rng = np.random.default_rng(seed)
    chain, links = with_links(case, rng)
    q = case.sample(rng, int(np.prod(batch, dtype=int))).reshape(*batch, case.n)
    flat = q.reshape(-1, case.n)
    n, m, count = chain.dof, case.n, len(chain.link_names)
    link = str(rng.choice(list(links)))
    results = {
        "fk": (chain.fk(q), lambda x: chain.fk(x), (4, 4)),
        "fk link": (chain.fk(q, link), lambda x: chain.fk(x, link), (4, 4)),
        "jacobian": (chain.jacobian(q), lambda x: chain.jacobian(x), (6, n)),
        "jacobian body": (chain.jacobian(q, "body"), lambda x: chain.jacobian(x, "body"), (6, n)),
        "jacobian link": (chain.jacobian(q, "body", link), lambda x: chain.jacobian(x, "body", link), (6, n)),
        "fk_jacobian T": (chain.fk_jacobian(q, "body")[0], lambda x: chain.fk(x), (4, 4)),
        "fk_jacobian J": (chain.fk_jacobian(q, "body")[1], lambda x: chain.jacobian(x, "body"), (6, n)),
        "link_frames": (chain.link_frames(q), lambda x: chain.link_frames(x), (count, 4, 4)),
        "joint_frames": (chain.joint_frames(q), lambda x: chain.joint_frames(x), (m, 4, 4)),
    }
    for name, (batched, single, shape) in results.items():
        assert batched.shape == (*batch, *shape), name
        assert np.isfinite(batched).all(), name
        rows = batched.reshape(-1, *shape)
        for i, qi in enumerate(flat):
            expected = single(qi)
            np.testing.assert_allclose(
                rows[i], expected, atol=1e-11 * (1 + np.abs(expected).max()), err_msg=name
            )
    # The named frames of link_frames are fk of each link.
    if flat.shape[0]:
        for j, name in enumerate(chain.link_names):
            np.testing.assert_allclose(
                chain.link_frames(flat[0])[j], chain.fk(flat[0], name), atol=1e-11 * (1 + np.abs(q).max())
            )


# ------------------------------------------------------------------------------ numerical IK


@settings(max_examples=scaled(30))
@given(chain_cases(max_dof=8), SEEDS)
def test_robust_ik_reaches_reachable_targets_within_limits(case: ChainCase, seed: int) -> None:
    rng = np.random.default_rng(seed)
    chain = case.chain()
    target = poe_fk(case.screws, case.home, case.sample(rng))
    for q0 in (None, case.sample(rng)):
        result = chain.ik(target, q0, solver="robust", seed=seed % 1000)
        assert result.success, (case.notes, case.types, result.message)
        assert_reaches(case, result.q, target)
        assert_within_limits(chain, result.q)
        assert result.position_error <= TOL
        assert result.orientation_error <= TOL
        # Unlimited revolute joints come back in (−π, π], except screw joints (2π would move them).
        pitch = np.abs(np.einsum("ij,ij->i", case.screws[:, :3], case.screws[:, 3:]))
        wraps = case.revolute & (pitch < 1e-12) & ~np.isfinite(case.lower) & ~np.isfinite(case.upper)
        assert np.all(np.abs(result.q[wraps]) <= np.pi), result.q


@settings(max_examples=scaled(30))
@given(chain_cases(max_dof=7), st.lists(st.booleans(), min_size=6, max_size=6), SEEDS)
def test_masked_and_position_successes_verify_in_the_constrained_directions(
    case: ChainCase, mask_list: list[bool], seed: int
) -> None:
    assume(any(mask_list))
    rng = np.random.default_rng(seed)
    chain = case.chain()
    target = poe_fk(case.screws, case.home, case.sample(rng))
    # Disturb the target in the free directions only: it stays reachable.
    mask = np.array(mask_list)
    result = chain.ik(target, solver="robust", mask=mask, seed=seed % 1000)
    assert result.success, (case.notes, mask, result.message)
    assert_reaches(case, result.q, target, mask)
    assert_within_limits(chain, result.q)
    position = chain.ik(target, solver="robust", task="position", seed=seed % 1000)
    assert position.success, (case.notes, position.message)
    assert_reaches(case, position.q, target, np.array([False] * 3 + [True] * 3))
    assert_within_limits(chain, position.q)


@settings(max_examples=scaled(30))
@given(chain_cases(max_dof=7), st.sampled_from(["body", "space"]), SEEDS)
def test_newton_successes_meet_the_books_twist_test(case: ChainCase, form: str, seed: int) -> None:
    rng = np.random.default_rng(seed)
    chain = case.chain()
    q_true = case.sample(rng)
    target = poe_fk(case.screws, case.home, q_true)
    for q0 in (q_true + rng.normal(size=case.n) * 0.05, case.sample(rng)):
        result = chain.ik(target, q0, solver="newton", form=form, eps_omega=1e-7, eps_v=1e-7)
        tip = poe_fk_screw_motions(case.screws, case.home, result.q)
        twist = body_twist(tip, target)
        if form == "space":
            twist = ad(tip) @ twist  # Vs = Ad_Tsb Vb (MR p. 229)
        # Nearly parallel joints may send q to 1e9: allow for the rounding of T(q) at that size.
        size = (1.0 + np.abs(result.q).max()) * (1.0 + np.abs(tip[:3, 3]).max())
        rounding = 64 * np.finfo(float).eps * size
        met = max(np.linalg.norm(twist[:3]), np.linalg.norm(twist[3:])) <= 1e-7 * SLACK + rounding
        if result.success:
            assert met, (case.notes, twist, result.q)
        assert result.iterations <= 20


@settings(max_examples=scaled(30))
@given(chain_cases(max_dof=8, pitch=False, limits=True), SEEDS)
def test_targets_beyond_the_reach_bound_fail_cleanly(case: ChainCase, seed: int) -> None:
    reach = case.reach()
    assert reach is not None
    rng = np.random.default_rng(seed)
    direction = rng.normal(size=3)
    target = random_transform(rng)
    target[:3, 3] = case.anchor() + (1.5 * reach + 1.0) * direction / np.linalg.norm(direction)
    chain = case.chain()
    for solver, options in (("robust", {"max_restarts": 2}), ("auto", {})):
        result = chain.ik(target, case.sample(rng), solver=solver, **options)
        assert not result.success, (solver, result)
        assert result.position_error > reach * 0.5
        assert_within_limits(chain, result.q)
    # The book's iteration ignores the limits (and may so leave the bound): it must just not raise.
    assert isinstance(chain.ik(target, case.sample(rng), solver="newton").success, bool)
    batch = chain.ik_batch(np.stack([target] * 3), solver="robust", max_restarts=1)
    assert not batch.success.any()
    assert_within_limits(chain, batch.q)
    assert len(chain.ik_all(target, solver="robust", all_seeds=2)) == 0


@settings(max_examples=scaled(30))
@given(chain_cases(max_dof=7, limits=True), SEEDS)
def test_no_answer_ever_leaves_the_enforced_limits(case: ChainCase, seed: int) -> None:
    rng = np.random.default_rng(seed)
    chain = case.chain()
    # Reachable targets, random (mostly unreachable) poses, and a seed far outside the limits.
    targets = np.stack([poe_fk(case.screws, case.home, case.sample(rng)), random_transform(rng, 2.0)])
    wild = case.sample(rng) + rng.normal(size=case.n) * 10.0
    for target in targets:
        result = chain.ik(target, wild, solver="robust", max_restarts=3, seed=seed % 1000)
        assert_within_limits(chain, result.q)
        tip = poe_fk(case.screws, case.home, result.q)
        dp = np.linalg.norm(tip[:3, 3] - target[:3, 3])
        dw = np.linalg.norm(rotation_error(tip, target))
        assert result.position_error == pytest.approx(dp, abs=1e-9)
        assert result.orientation_error == pytest.approx(dw, abs=1e-9)
        if result.success:
            assert dp <= TOL * SLACK
            assert dw <= TOL * SLACK
        else:
            assert dp > TOL / SLACK or dw > TOL / SLACK
        for q in chain.ik_all(target, solver="robust", all_seeds=3).q:
            assert_within_limits(chain, q)
            assert_reaches(case, q, target)
    batch = chain.ik_batch(targets, np.stack([wild, wild]), solver="robust", max_restarts=3)
    assert_within_limits(chain, batch.q)
    for q, ok, target in zip(batch.q, batch.success, targets, strict=True):
        if ok:
            assert_reaches(case, q, target)


@settings(max_examples=scaled(20))
@given(chain_cases(max_dof=7), SEEDS)
def test_ik_batch_equals_ik_one_target_at_a_time(case: ChainCase, seed: int) -> None:
    rng = np.random.default_rng(seed)
    chain = case.chain()
    q_true = case.sample(rng, 16)  # more targets than the batched solver finishes one by one
    targets = np.stack([poe_fk(case.screws, case.home, q) for q in q_true])
    seeds = np.where(case.revolute, q_true + rng.normal(size=q_true.shape) * 0.02, q_true)
    seeds = np.clip(seeds, case.lower, case.upper)
    batch = chain.ik_batch(targets, seeds, solver="robust")
    assert batch.q.shape == (16, case.n)
    for i in range(16):
        single = chain.ik(targets[i], seeds[i], solver="robust")
        assert batch.success[i] == single.success, (case.notes, i)
        assert batch.success[i], (case.notes, single.message)
        assert_reaches(case, batch.q[i], targets[i])
        assert_within_limits(chain, batch.q[i])
        jac = poe_jacobian_space(case.screws, q_true[i])
        sigma = np.linalg.svd(jac, compute_uv=False)
        if case.n <= 6 and sigma[-1] > 1e-3 * sigma[0]:
            # Locally unique: both converge to the solution next to their common seed.
            np.testing.assert_allclose(wrapped(batch.q[i] - single.q, case.revolute), 0.0, atol=1e-5)
    newton = chain.ik_batch(targets[:4], seeds[:4], solver="newton")
    for i in range(4):
        single = chain.ik(targets[i], seeds[i], solver="newton")
        np.testing.assert_array_equal(newton.q[i], single.q)
        assert newton.success[i] == single.success


# ------------------------------------------------------------------------------ analytic IK

ANALYTIC_ROBOTS = ("ur5", "puma560", "stanford", "planar2r", "planar3r")


@st.composite
def analytic_variants(draw: st.DrawFn) -> ChainCase:
    """A bundled analytic arm remounted, rescaled, with flipped joints and one disturbed axis."""
    name = draw(st.sampled_from(ANALYTIC_ROBOTS))
    rng = np.random.default_rng(draw(SEEDS))
    chain = robokin.robots.load(name)
    screws = np.array(chain.screws_space)
    home = np.array(chain.home)
    lower, upper = np.array(chain.lower), np.array(chain.upper)
    scale = draw(st.sampled_from([1.0, 1.0, 0.05, 20.0]))
    revolute = np.array([t is rk.JointType.REVOLUTE for t in chain.joint_types])
    screws[revolute, 3:] *= scale  # v = −ω × p scales with the points; prismatic v is a direction
    lower[~revolute] *= scale
    upper[~revolute] *= scale
    home[:3, 3] *= scale
    flips = rng.random(chain.dof) < 0.3
    screws[flips] *= -1
    lower[flips], upper[flips] = -upper[flips], -lower[flips]
    tilt = draw(st.sampled_from([0.0, 0.0, 1e-12, 1e-9, 1e-6, 1e-4, 1e-3, 1e-2]))
    joint = int(rng.integers(chain.dof))
    notes = [f"{name} scale {scale:g}", f"flips {np.flatnonzero(flips).tolist()}"]
    if scale == 1.0 and not tilt:
        notes.append("exact")
    if tilt and chain.joint_types[joint] is rk.JointType.REVOLUTE:
        w, v = screws[joint, :3], screws[joint, 3:]
        pivot = np.cross(w, v) + rng.normal() * scale * w
        n = rng.normal(size=3)
        w2 = np.cos(tilt) * w + np.sin(tilt) * (n - (n @ w) * w) / np.linalg.norm(n - (n @ w) * w)
        shift = rng.normal(size=3) * tilt * scale
        screws[joint] = np.r_[w2, -np.cross(w2, pivot + shift)]
        notes.append(f"joint {joint + 1} tilted {tilt:g}")
    mount = random_transform(rng, scale) if draw(st.booleans()) else np.eye(4)
    screws = (ad(mount) @ screws.T).T
    types = "".join("R" if t is rk.JointType.REVOLUTE else "P" for t in chain.joint_types)
    return ChainCase(screws, mount @ home, types, lower, upper, tuple(notes))


@settings(max_examples=scaled(30))
@given(analytic_variants(), SEEDS)
def test_analytic_solvers_refuse_a_chain_or_return_only_correct_solutions(case: ChainCase, seed: int) -> None:
    rng = np.random.default_rng(seed)
    chain = case.chain()
    targets = [poe_fk(case.screws, case.home, case.sample(rng)) for _ in range(3)]
    targets.append(random_transform(rng, float(np.abs(case.home[:3, 3]).max())))
    matched = 0
    for name in solver_names(analytic=True):
        try:
            solver = get_solver(name).for_chain(chain)
        except NotApplicable:
            continue
        matched += 1
        position = np.array([False] * 3 + [True] * 3) if solver.position_only else None
        for target in targets:
            solutions = solver.solve_all(target)
            for q, inside in zip(solutions.q, solutions.within_limits, strict=True):
                assert_reaches(case, q, target, position)
                slack = 1e-9
                assert inside == bool(np.all(q >= case.lower - slack) and np.all(q <= case.upper + slack))
            result = chain.ik(target, solver=name)
            if result.success:
                assert_reaches(case, result.q, target, position)
                assert_within_limits(chain, result.q)
            batch = chain.ik_batch(np.stack([target] * 2), solver=name)
            assert batch.success[0] == result.success
    assert matched or "exact" not in case.notes, case.notes  # the unchanged geometry must match
