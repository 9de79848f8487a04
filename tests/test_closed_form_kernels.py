"""The compiled closed-form kernels: uncompiled source == compiled code, the limits convention, lazy numba."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robokin
import robokin.robots
from robokin._kernels import _closed_form_codes as codes
from robokin.ik import get_solver
from robokin.ik.analytic._limits import JointLimits

# One arm per compiled family; the shoulder-mode PUMA-type arm is built below.
ARMS = ("ur5", "puma560", "stanford", "planar2r", "planar3r")
_TWO_PI = 2.0 * math.pi


def shoulder_arm() -> robokin.Chain:
    """A 6R arm with axes 1 and 2 meeting, axes 2 and 3 not parallel, and a spherical wrist."""
    rows = []
    for w, point in (
        ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0)),
        ((0.0, 1.0, 0.0), (0.0, 0.0, 0.0)),
        ((1.0, 0.0, 0.3), (0.0, 0.0, 0.4)),
        ((0.0, 0.0, 1.0), (0.5, 0.0, 0.7)),
        ((0.0, 1.0, 0.0), (0.5, 0.0, 0.7)),
        ((0.0, 0.0, 1.0), (0.5, 0.0, 0.7)),
    ):
        w = np.array(w) / np.linalg.norm(w)
        rows.append(np.r_[w, -np.cross(w, point)])
    home = np.eye(4)
    home[:3, 3] = (0.5, 0.0, 0.8)
    return robokin.Chain.from_screws(np.array(rows), home)


def decoupled_arm() -> robokin.Chain:
    """A random 6R arm with a spherical wrist on general positioning axes (the DECOUPLED family)."""
    from tests.test_ik_families import decoupled_chain

    screws, home = decoupled_chain(np.random.default_rng(12), False)
    return robokin.Chain.from_screws(screws, home)


def _chain(name: str) -> robokin.Chain:
    if name == "decoupled":
        return decoupled_arm()
    return shoulder_arm() if name == "shoulder" else robokin.robots.load(name)


def _solver(name: str, chain: robokin.Chain):
    """The compiled closed form of an arm (the decoupled families are opt-in by name)."""
    return get_solver("spherical-wrist" if name == "decoupled" else chain.analytic_solver).for_chain(chain)


def _leaves(name: str, seed: int) -> dict[str, list]:
    """The compiled trees' leaves of a few random targets (run in this process or a subprocess)."""
    chain = _chain(name)
    solver = _solver(name, chain)
    rng = np.random.default_rng(seed)
    q = rng.uniform(np.maximum(chain.lower, -3), np.minimum(chain.upper, 3), (4, chain.dof))
    ref = rng.uniform(-3, 3, (4, chain.dof))
    leaves = solver._leaves(chain.fk(q), ref)
    # the single-pose kernel: every solution of one target, and the one nearest a seed
    every = solver.solve_all(chain.fk(q[0]))
    near = solver.solve(chain.fk(q[1]), ref[1])
    return {
        "family": [solver._compiled[0]],
        "ok": leaves.ok.tolist(),
        "singular": leaves.singular.tolist(),
        "q": leaves.q.tolist(),
        "wrapped": leaves.wrapped.tolist(),
        "norms": leaves.norms.tolist(),
        "labels": [list(label) for label in every.labels] + [list(near.label)],
        "flags": every.singular.tolist() + every.within_limits.tolist() + [near.success, near.singular],
        "one": np.concatenate(
            [every.q.ravel(), every.position_error, every.orientation_error, near.q]
        ).tolist(),
    }


def test_the_arms_cover_every_family() -> None:
    found = {_leaves(name, 0)["family"][0] for name in (*ARMS, "shoulder", "decoupled")}
    assert found == {
        codes.UR,
        codes.PUMA_ELBOW,
        codes.PUMA_SHOULDER,
        codes.STANFORD,
        codes.PLANAR_2R,
        codes.PLANAR_3R,
        codes.DECOUPLED,
    }


def test_kernels_run_uncompiled_with_the_same_results() -> None:
    script = (
        "import json, sys; sys.path.insert(0, 'tests'); import test_closed_form_kernels as t; "
        f"print(json.dumps({{n: t._leaves(n, 1) for n in {[*ARMS, 'shoulder', 'decoupled']!r}}}))"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    done = subprocess.run(
        [sys.executable, "-c", script], env=env, cwd=root, capture_output=True, text=True, check=True
    )
    uncompiled = json.loads(done.stdout.strip().splitlines()[-1])
    for name in (*ARMS, "shoulder", "decoupled"):
        compiled = _leaves(name, 1)
        for key in ("family", "ok", "singular", "labels", "flags"):
            assert uncompiled[name][key] == compiled[key], (name, key)
        for key in ("q", "wrapped", "norms"):
            ok = np.array(compiled["ok"])
            a, b = np.array(uncompiled[name][key])[ok], np.array(compiled[key])[ok]
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-12, err_msg=f"{name} {key}")
        np.testing.assert_allclose(uncompiled[name]["one"], compiled["one"], rtol=0, atol=1e-12)


def test_shoulder_mode_solves_its_targets() -> None:
    chain = shoulder_arm()
    solver = get_solver(chain.analytic_solver).for_chain(chain)
    assert solver._compiled[0] == codes.PUMA_SHOULDER
    rng = np.random.default_rng(5)
    for q in rng.uniform(-3, 3, (20, 6)):
        found = solver.solve_all(chain.fk(q))
        gaps = np.abs(np.angle(np.exp(1j * (found.q - q)))).max(axis=1)
        assert gaps.min() < 1e-9
        assert (found.position_error < 1e-9).all()


limit = st.floats(-7.0, 7.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(limit, limit, st.floats(-20.0, 20.0, allow_nan=False)), min_size=1, max_size=6))
def test_wrap_follows_the_reporting_convention(joints) -> None:
    lower = np.array([min(a, b) for a, b, _ in joints])
    upper = np.array([max(a, b) for a, b, _ in joints])
    q = np.array([x for _, _, x in joints])
    n = len(joints)
    screws = np.tile([0.0, 0.0, 1.0, 0.0, 0.0, 0.0], (n, 1))
    chain = robokin.Chain.from_screws(screws, np.eye(4), lower=lower, upper=upper)
    limits = JointLimits(chain, 1e-9)
    out, within = limits.wrap(q)
    lo, hi = lower - 1e-9, upper + 1e-9
    # the same angle, modulo 2π
    np.testing.assert_allclose(np.angle(np.exp(1j * (out - q))), 0.0, atol=1e-9)
    fits = []
    for j in range(n):
        principal = math.pi - (math.pi - q[j]) % _TWO_PI
        first = lo[j] + (q[j] - lo[j]) % _TWO_PI  # the lowest equivalent at or above lo
        exists = first <= hi[j] + 1e-12
        fits.append(exists)
        if lo[j] <= principal <= hi[j]:
            assert abs(out[j] - principal) < 1e-12  # (−π, π] first when it is within the limits
        elif exists:
            assert lo[j] - 1e-12 <= out[j] <= hi[j] + 1e-12
        else:
            assert abs(out[j] - principal) < 1e-12  # no equivalent in range: the principal value
    assert bool(within) == all(fits)


def test_matching_a_closed_form_does_not_load_numba() -> None:
    script = (
        "import sys, robokin.robots; from robokin.ik import get_solver; "
        "c = robokin.robots.load('ur5'); s = get_solver(c.analytic_solver).for_chain(c); "
        "assert 'numba' not in sys.modules, 'matching loaded numba'; "
        "s.solve_all(c.fk([0.1] * 6)); assert 'numba' in sys.modules"
    )
    subprocess.run([sys.executable, "-c", script], check=True)


@pytest.mark.parametrize("name", ARMS)
def test_a_single_pose_and_its_batch_of_one_agree(name: str) -> None:
    chain = robokin.robots.load(name)
    solver = get_solver(chain.analytic_solver).for_chain(chain)
    rng = np.random.default_rng(2)
    T = chain.fk(rng.uniform(np.maximum(chain.lower, -3), np.minimum(chain.upper, 3), (10, chain.dof)))
    batch = solver.solve_all_batch(T)
    for i in range(10):
        one = solver.solve_all(T[i])
        rows = batch.valid[i]
        np.testing.assert_array_equal(one.q, batch.q[i][rows])
        np.testing.assert_array_equal(one.position_error, batch.position_error[i][rows])
        assert one.labels == tuple(label for label, v in zip(batch.labels, rows, strict=True) if v)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.sampled_from(["ur5", "puma560", "stanford", "wam"]), st.booleans())
def test_nearest_solution_pick_matches_its_definition(seed: int, robot: str, huge: bool) -> None:
    """pick_nearest / JointLimits.nearest against the formula written with numpy here."""
    from robokin._kernels._closed_form import pick_nearest

    chain = robokin.robots.load(robot)
    limits = JointLimits(chain, 1e-9)
    rng = np.random.default_rng(seed)
    k, n = int(rng.integers(1, 9)), chain.dof
    q = rng.uniform(-math.pi, math.pi, (k, n))
    within = rng.random(k) < 0.5
    ref = rng.uniform(-8.0, 8.0, n) * (1e200 if huge else 1.0)
    # reference: each revolute value's 2π-equivalent nearest ref where that is within the limits
    near = ref + (np.mod(q - ref + math.pi, 2 * math.pi) - math.pi)
    ok = (near >= chain.lower - 1e-9) & (near <= chain.upper + 1e-9) & limits.revolute
    expected_q = np.where(ok, near, q)
    d = expected_q - ref
    scale = np.abs(d).max()
    dist = ((d / scale if scale > 1e100 else d) ** 2).sum(axis=1)
    expected = int(np.argmin(np.where(within, dist, np.inf))) if within.any() else int(np.argmin(dist))
    out = np.empty_like(q)
    q_before = q.copy()
    best, distance = pick_nearest(q, within, ref, limits.table, out)
    np.testing.assert_array_equal(q, q_before)
    np.testing.assert_allclose(out, expected_q, rtol=1e-15, atol=1e-12 * (1 + np.abs(ref).max()))
    np.testing.assert_allclose(limits.nearest(q, ref), out, rtol=0, atol=0)
    assert dist[best] == pytest.approx(dist[expected], rel=1e-12)
    assert distance == pytest.approx(dist[expected], rel=1e-12)
    # a stack of rows, each with its own seed, is the rows one at a time
    refs = rng.uniform(-8.0, 8.0, (k, 1, n))
    stacked = limits.nearest(np.broadcast_to(q, (k, k, n)), refs)
    for i in range(k):
        np.testing.assert_array_equal(stacked[i], limits.nearest(q, refs[i, 0]))


@pytest.mark.parametrize("name", [*ARMS, "shoulder", "decoupled"])
def test_the_single_pose_kernel_gives_the_answers_of_the_stages(name: str) -> None:
    """solve_one (one kernel call) against the general path (the batch kernel, then the stages)."""
    chain = _chain(name)
    fast = _solver(name, chain)
    staged = _solver(name, chain)
    staged._fast = False  # every call through Pipeline._one
    assert fast._fast
    rng = np.random.default_rng(4)
    q = rng.uniform(np.maximum(chain.lower, -3), np.minimum(chain.upper, 3), (40, chain.dof))
    q[:10, -1] = 0.0  # some planar or wrist joints at zero
    T = chain.fk(q)
    T[35:, :3, 3] *= 10.0  # out of reach
    seeds = q + rng.normal(0.0, 0.3, q.shape)
    for i in range(len(T)):
        a, b = fast.solve_all(T[i]), staged.solve_all(T[i])
        assert a.labels == b.labels
        np.testing.assert_array_equal(a.singular, b.singular)
        np.testing.assert_array_equal(a.within_limits, b.within_limits)
        for field in ("q", "position_error", "orientation_error"):
            np.testing.assert_allclose(getattr(a, field), getattr(b, field), rtol=0, atol=1e-12)
        assert not a.q.flags.writeable
        assert not a.position_error.flags.writeable
        for seed in (seeds[i], None):
            x, y = fast.solve(T[i], seed), staged.solve(T[i], seed)
            assert (x.success, x.label, x.singular, x.message) == (y.success, y.label, y.singular, y.message)
            np.testing.assert_allclose(x.q, y.q, rtol=0, atol=1e-12)
            assert x.position_error == pytest.approx(y.position_error, abs=1e-12)
            assert x.orientation_error == pytest.approx(y.orientation_error, abs=1e-12)


def _bent_poses(rng: np.random.Generator, count: int) -> list[np.ndarray]:
    """Rigid transforms, some bent by a few times the SE(3) tolerance either way (and worse)."""
    from scipy.spatial.transform import Rotation

    from robokin._validate import SE3_TOLERANCE

    out = []
    for k in range(count):
        T = np.eye(4)
        T[:3, :3] = Rotation.random(random_state=int(rng.integers(1 << 30))).as_matrix()
        T[:3, 3] = rng.normal(0.0, 2.0, 3)
        kind = k % 6
        size = SE3_TOLERANCE * rng.uniform(0.2, 3.0)
        if kind == 1:  # a rotation entry off
            T[rng.integers(3), rng.integers(3)] += size
        elif kind == 2:  # the bottom row off
            T[3, rng.integers(4)] += size
        elif kind == 3:  # a reflection
            T[:3, 0] *= -1.0
        elif kind == 4:  # non-finite
            T[rng.integers(4), rng.integers(4)] = (np.nan, np.inf, -np.inf)[k % 3]
        elif kind == 5:  # scaled
            T[:3, :3] *= 1.0 + size
        out.append(T)
    return out


def test_the_single_pose_kernel_checks_targets_as_the_validator_does() -> None:
    """is_pose gives transform_single's verdict on valid, nearly valid and invalid poses."""
    from robokin._kernels._closed_form import is_pose
    from robokin._validate import SE3_TOLERANCE, transform_single

    rng = np.random.default_rng(11)
    verdicts = []
    for T in _bent_poses(rng, 600):
        try:
            transform_single(T, "T")
            valid = True
        except (robokin.NotSE3Error, robokin.NonFiniteError):
            valid = False
        assert is_pose(T, SE3_TOLERANCE) == valid
        verdicts.append(valid)
    assert 100 < sum(verdicts) < 500  # both verdicts are exercised


@pytest.mark.parametrize("name", ["ur5", "puma560", "decoupled"])
def test_closed_forms_refuse_bad_targets_given_unchecked(name: str) -> None:
    """The closed forms check the (4, 4) float64 targets dispatch hands them unchecked."""
    chain = _chain(name)
    solver = _solver(name, chain)
    assert solver.validates_targets
    good = chain.fk(np.full(chain.dof, 0.3))
    bad = good.copy()
    bad[0, 0] += 1e-3
    reflected = good.copy()
    reflected[:3, 0] *= -1.0
    broken = good.copy()
    broken[1, 3] = np.nan
    for T, error, text in (
        (bad, robokin.NotSE3Error, "orthonormal"),
        (reflected, robokin.NotSE3Error, "reflection"),
        (broken, robokin.NonFiniteError, "T_base_target"),
    ):
        for call in (solver.solve_all, solver.solve, chain.ik_all, chain.ik):
            with pytest.raises(error, match=text):
                call(T)
    assert len(chain.ik_all(good)) > 0
