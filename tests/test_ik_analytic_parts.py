"""Building blocks of the closed-form solvers: subproblem backends, axis geometry, result types."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import robokin.robots
from robokin._kernels import _subproblems as ks
from robokin.errors import SolverError
from robokin.ik import get_solver
from robokin.ik.analytic import IKSolutionsBatch
from robokin.ik.analytic._frames import Affine, axis_frame, cs_mul, turn, unturn
from robokin.ik.analytic._geometry import common_point, line_distance
from robokin.ik.analytic._subproblems import MERGE, distance_constants, two_axes_constants

finite = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)


def trig(a, b, c, tol, ref_c, ref_s, reach=1.0, compiled=True):
    """The compiled subproblem a cos θ + b sin θ = c (or its uncompiled source)."""
    fn = ks.trig if compiled else ks.trig.py_func
    return fn(a, b, c, tol, reach, ref_c, ref_s)


def pick(roots, sign):
    """``(cos θ, sin θ, ok, singular)`` of the + (sign > 0) or − root."""
    return ks.branch(roots, 0 if sign > 0 else 1)


@settings(max_examples=200)
@given(finite, finite, finite)
def test_trig_roots_solve_the_equation(a, b, c):
    tol = 1e-12
    roots = trig(a, b, c, tol, 1.0, 0.0)
    r = math.hypot(a, b)
    for sign in (1.0, -1.0):
        cos, sin, ok, _singular = pick(roots, sign)
        assert math.isfinite(cos)
        assert math.isfinite(sin)
        assert abs(cos * cos + sin * sin - 1.0) < 1e-12
        if ok and r > tol:
            assert abs(a * cos + b * sin - c) <= 1e-9 * max(1.0, r)
        # the second root exists unless the two agree to rounding error (or the angle is free)
        assert ok == ((abs(c) <= r + tol) and (sign > 0 or (r > tol and r - abs(c) > tol * MERGE)))
    # the uncompiled source agrees, branch by branch (to the rounding of the two hypot's)
    source = trig(a, b, c, tol, 1.0, 0.0, compiled=False)
    for k in range(2):
        cv, sv, okv, sgv = ks.branch.py_func(source, k)
        cs, ss, oks, sgs = ks.branch(roots, k)
        assert okv == oks
        assert sgv == sgs
        assert abs(cv - cs) < 1e-15
        assert abs(sv - ss) < 1e-15


@pytest.mark.parametrize("theta", [1e-4, 1e-6, 3e-7, 1e-7])
def test_near_double_roots_keep_full_precision(theta):
    # cos θ = c: the roots ±θ lie within the singularity tolerance of merging (flagged singular
    # below θ ≈ √(2e-12)) but are still two roots, as accurate as the rounding of c allows.
    for compiled in (True, False):
        roots = trig(1.0, 0.0, math.cos(theta), 1e-12, 1.0, 0.0, compiled=compiled)
        for sign in (1.0, -1.0):
            cos, sin, ok, singular = pick(roots, sign)
            assert ok
            assert bool(singular) == (theta <= 1.4e-6)
            # cos θ itself carries a rounding error of ~1e-16, worth 1e-16/θ in θ
            assert abs(math.atan2(sin, cos) - sign * theta) <= 4e-16 / theta
    # an exact double root (a slack of rounding size) is one root
    roots = trig(1.0, 0.0, math.cos(1e-9), 1e-12, 1.0, 0.0)
    assert pick(roots, 1.0)[2:] == (True, True)
    assert not pick(roots, -1.0)[2]


def test_near_double_square_roots():
    for v, two in ((1e-13, True), (1e-16, False), (-1e-16, False)):
        root = ks.root(v, 1e-12, 1.0)
        m, ok, singular = ks.root_branch(root, 0)
        assert ok
        assert singular
        assert m == (math.sqrt(v) if two else 0.0)
        assert ks.root_branch(root, 1)[1] == two


def test_trig_roots_degenerate_cases():
    # double root: flagged singular, reported once
    roots = trig(1.0, 0.0, 1.0, 1e-12, 1.0, 0.0)
    assert pick(roots, 1.0) == (1.0, 0.0, True, True)
    assert not pick(roots, -1.0)[2]
    # free angle: the reference
    roots = trig(0.0, 0.0, 0.0, 1e-12, 0.6, 0.8)
    assert pick(roots, 1.0) == (0.6, 0.8, True, True)
    # no root
    assert not pick(trig(1.0, 0.0, 1.5, 1e-12, 1.0, 0.0), 1.0)[2]
    # a widened reach (idealised axes) keeps both copies of a double root, apart
    roots = trig(1.0, 0.0, 1.0 + 1e-9, 1e-12, 1.0, 0.0, reach=1e6)
    _c1, s1, ok1, _ = pick(roots, 1.0)
    _c2, s2, ok2, _ = pick(roots, -1.0)
    assert ok1
    assert ok2
    assert s1 > 0 > s2


@settings(max_examples=100)
@given(st.integers(0, 2**32 - 1))
def test_rotation_angle_subproblem(seed):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=3)
    theta = rng.uniform(-np.pi, np.pi)
    y = turn(math.cos(theta), math.sin(theta), tuple(x))
    c, s, free = ks.angle(x[0], x[1], y[0], y[1], 1e-12, 1.0, 0.0)
    assert not free
    assert abs(math.atan2(s, c) - theta) < 1e-9 or abs(abs(theta) - np.pi) < 1e-9
    cv, sv, freev = ks.angle.py_func(x[0], x[1], y[0], y[1], 1e-12, 1.0, 0.0)
    assert abs(cv - c) < 1e-15
    assert abs(sv - s) < 1e-15
    assert not freev
    assert ks.angle(0.0, 0.0, y[0], y[1], 1e-12, 0.6, 0.8) == (0.6, 0.8, True)


@settings(max_examples=100)
@given(st.integers(0, 2**32 - 1))
def test_two_axes_subproblem(seed):
    rng = np.random.default_rng(seed)
    wa, wb = rng.normal(size=3), rng.normal(size=3)
    wa, wb = wa / np.linalg.norm(wa), wb / np.linalg.norm(wb)
    origin = rng.normal(size=3)
    fa, fb = axis_frame(wa, origin), axis_frame(wb, origin)
    ta, tb = rng.uniform(-np.pi, np.pi, 2)
    p = rng.normal(size=3)  # the vector before, in base axes
    q = Rotation.from_rotvec(wa * ta).as_matrix() @ Rotation.from_rotvec(wb * tb).as_matrix() @ p
    constants = np.array(two_axes_constants(fa, fb))
    prepared = ks.two_axes(
        constants, 0, *fb.inverse().const_vector(p), *fa.inverse().const_vector(q), float(p @ p), 1e-12, 1.0
    )
    found = []
    for k in range(2):
        ca, sa, cb, sb, ok, _ = ks.two_axes_branch(constants, 0, prepared, k, 1e-12, 1.0, 0.0, 1.0, 0.0)
        assert ok
        a_, b_ = math.atan2(sa, ca), math.atan2(sb, cb)
        rot = Rotation.from_rotvec(wa * a_).as_matrix() @ Rotation.from_rotvec(wb * b_).as_matrix()
        np.testing.assert_allclose(rot @ p, q, atol=1e-9)
        found.append((a_, b_))
    assert min(abs(np.angle(np.exp(1j * (np.array(f) - [ta, tb])))).max() for f in found) < 1e-7


def test_distance_constants_follow_the_law_of_cosines():
    rng = np.random.default_rng(0)
    w, c = rng.normal(size=3), rng.normal(size=3)
    a, b, k, r = distance_constants(w, c)
    for theta in np.linspace(-3, 3, 7):
        rotated = np.array(turn(math.cos(theta), math.sin(theta), tuple(w)))
        delta2 = float((rotated - c) @ (rotated - c))
        assert abs(a * math.cos(theta) + b * math.sin(theta) - (k - 0.5 * delta2)) < 1e-12
    assert abs(r - math.hypot(a, b)) < 1e-15


def test_frames_and_turns():
    rng = np.random.default_rng(1)
    frame = axis_frame(rng.normal(size=3), rng.normal(size=3), rng.normal(size=3))
    r = frame.rotation
    np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-15)
    assert np.linalg.det(r) > 0
    x = tuple(rng.normal(size=3))
    np.testing.assert_allclose(frame.inverse().point(frame.point(x)), x, atol=1e-14)
    composed = frame @ frame.inverse()
    assert isinstance(composed, Affine)
    np.testing.assert_allclose(composed.point(x), x, atol=1e-14)
    np.testing.assert_allclose(unturn(0.6, 0.8, turn(0.6, 0.8, x)), x, atol=1e-15)
    c, s = cs_mul((math.cos(0.3), math.sin(0.3)), (math.cos(0.5), math.sin(0.5)))
    assert abs(math.atan2(s, c) - 0.8) < 1e-15


def test_line_geometry():
    d1, d2 = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    assert abs(line_distance(np.zeros(3), d1, np.array([0.0, 2.0, 5.0]), d2) - 2.0) < 1e-15
    assert abs(line_distance(np.zeros(3), d1, np.array([3.0, 4.0, 0.0]), d1) - 5.0) < 1e-15
    points = np.array([[1.0, 2.0, 0.0], [0.0, 2.0, 3.0], [1.0, 0.0, 3.0]])
    dirs = np.eye(3)[[2, 0, 1]]
    np.testing.assert_allclose(common_point(points, dirs), [1.0, 2.0, 3.0], atol=1e-15)


def test_batch_result_type():
    chain = robokin.robots.load("ur5")
    solver = get_solver("ur-type").for_chain(chain)
    T = chain.fk(np.array([[0.3, -1.2, 1.4, -0.7, 1.1, 0.4], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]))
    T[1, :3, 3] += 5.0
    batch = solver.solve_all_batch(T)
    assert isinstance(batch, IKSolutionsBatch)
    assert len(batch) == 2
    assert batch.q.shape == (2, 8, 6)
    assert len(batch.labels) == 8
    assert list(batch.counts) == [8, 0]
    assert np.isnan(batch.q[1]).all()
    assert not batch.valid[1].any()
    assert not batch.q.flags.writeable
    assert len(batch[1]) == 0
    assert len(batch[0]) == 8
    quick = solver.solve_all_batch(T, verify=False)
    np.testing.assert_allclose(quick.q[0], batch.q[0], atol=1e-15)
    assert np.isnan(quick.position_error).all()
    with pytest.raises(SolverError, match="labels"):
        IKSolutionsBatch(
            q=np.zeros((1, 2, 6)),
            valid=np.ones((1, 2), bool),
            labels=((),),
            singular=np.zeros((1, 2), bool),
            within_limits=np.ones((1, 2), bool),
            position_error=np.zeros((1, 2)),
            orientation_error=np.zeros((1, 2)),
            solver="x",
        )


def tilted(chain, joint: int, angle: float, seed: int):
    """Axis ``joint`` turned by ``angle`` about a normal through a point 0.3 m along the axis."""
    s = np.array(chain.screws_space)
    w, v = s[joint, :3], s[joint, 3:]
    pivot = np.cross(w, v) + 0.3 * w
    n = np.cross(w, np.random.default_rng(seed).normal(size=3))
    w2 = Rotation.from_rotvec(n / np.linalg.norm(n) * angle).as_matrix() @ w
    s[joint] = np.r_[w2, -np.cross(w2, pivot)]
    return robokin.Chain.from_screws(s, chain.home, lower=chain.lower, upper=chain.upper)


@pytest.mark.parametrize("approximate", [False, True])
def test_batched_and_single_target_trees_agree_on_whole_solvers(approximate):
    rng = np.random.default_rng(3)
    for name in ["puma560", "stanford", "ur5", "planar3r", "planar2r"]:
        chain = robokin.robots.load(name)
        if approximate:
            chain = tilted(chain, 1, 1e-5, 0)
        solver = get_solver(chain.analytic_solver).for_chain(chain)
        assert solver.approximate == approximate
        q = rng.uniform(np.maximum(chain.lower, -3), np.minimum(chain.upper, 3), (20, chain.dof))
        T = chain.fk(q)
        ref = rng.uniform(-3, 3, (20, chain.dof))  # per-target references (free joints)
        for refs in (None, ref):
            batch = solver._leaves(T, refs)
            for i in range(T.shape[0]):
                one = solver._leaves(T[i : i + 1], None if refs is None else refs[i])
                for field in ("ok", "singular", "q", "wrapped", "within", "norms"):
                    np.testing.assert_array_equal(getattr(batch, field)[i], getattr(one, field)[0])
                # a compact call keeps the leaves with a root, in slot order
                kept = solver._leaves(T[i : i + 1], None if refs is None else refs[i], compact=True)
                np.testing.assert_array_equal(kept.slots, np.flatnonzero(batch.ok[i]))
                np.testing.assert_array_equal(kept.q[0], batch.q[i][batch.ok[i]])
                np.testing.assert_array_equal(kept.norms[0], batch.norms[i][batch.ok[i]])
        # the leaves hold the chain's own joint values where they have a root
        leaves = solver._leaves(T, None)
        ok = leaves.ok
        assert ok.any(axis=1).all()
        if not approximate:
            assert (leaves.norms[ok][:, 0] < 1e-9).all()  # the 2R arm does not choose its orientation
            gaps = np.abs(np.angle(np.exp(1j * (leaves.q - q[:, None]))))
            found = [gaps[i][ok[i]].max(axis=1).min() for i in range(20)]
            assert max(found) < 1e-9


def test_empty_batches_and_read_only_defaults() -> None:
    import robokin.robots
    from robokin.ik import get_solver
    from robokin.ik.analytic import OPTION_DEFAULTS

    solver = get_solver("ur-type").for_chain(robokin.robots.load("ur5"))
    assert solver.solve_all_batch(np.zeros((0, 4, 4))).q.shape == (0, 8, 6)
    assert solver.solve_batch(np.zeros((0, 4, 4))).q.shape == (0, 6)
    with pytest.raises(TypeError):
        OPTION_DEFAULTS["position_tolerance"] = 1.0  # type: ignore[index]


# ---------------------------------------------------------------------------------------------
# IK-Geo's subproblem 5 (three circles), the compiled kernel every general family calls
# ---------------------------------------------------------------------------------------------


def _rot(k, theta):
    return Rotation.from_rotvec(np.asarray(k) * theta).as_matrix()


def _unit(v):
    return v / np.linalg.norm(v)


def _angle_gap(a, b):
    return np.abs((np.asarray(a) - np.asarray(b) + np.pi) % (2 * np.pi) - np.pi)


def _three_circles_problem(rng, t):
    """d1 + R(k1, −θ1) v1 = R(k2, θ2)(d3 + R(k3, θ3) v3) with the drawn angles t as a root."""
    k1, k2, k3 = (_unit(rng.normal(size=3)) for _ in range(3))
    v1, d3, v3 = rng.normal(size=(3, 3))
    d1 = _rot(k2, t[1]) @ (d3 + _rot(k3, t[2]) @ v3) - _rot(k1, -t[0]) @ v1
    return k1, k2, k3, d1, v1, d3, v3


def _solve_three_circles(problem):
    from robokin._kernels._subproblems import three_circles_checked

    out, ok, singular = np.zeros((4, 3)), np.zeros(4, bool), np.zeros(4, bool)
    count = three_circles_checked(*problem, 1.0, 1e-9, 0.0, out, ok, singular, np.zeros((11, 5)))
    return out, ok, count


@settings(max_examples=200)
@given(st.integers(0, 2**32 - 1))
def test_three_circles_finds_the_drawn_solution_and_only_true_distinct_roots(seed):
    rng = np.random.default_rng(seed)
    t = rng.uniform(-np.pi, np.pi, 3)
    problem = _three_circles_problem(rng, t)
    k1, k2, k3, d1, v1, d3, v3 = problem
    out, ok, count = _solve_three_circles(problem)
    assert count == int(ok.sum()) >= 1
    kept = out[ok]
    for a, b, c in kept:  # every root kept solves the equation (against scipy's rotations)
        np.testing.assert_allclose(d1 + _rot(k1, -a) @ v1, _rot(k2, b) @ (d3 + _rot(k3, c) @ v3), atol=1e-8)
    assert min(_angle_gap(row, t).max() for row in kept) < 1e-7
    for i in range(len(kept)):  # distinct slots hold distinct roots
        for j in range(i):
            assert _angle_gap(kept[i], kept[j]).max() > 1e-9


def test_three_circles_theta_pi_is_no_special_case_and_unreachable_gives_none():
    rng = np.random.default_rng(3)
    for _ in range(50):
        t = np.array([np.pi, rng.uniform(-np.pi, np.pi), np.pi])  # a half-angle substitution loses these
        out, ok, _ = _solve_three_circles(_three_circles_problem(rng, t))
        assert min(_angle_gap(row, t).max() for row in out[ok]) < 1e-7
    k = np.array([0.0, 0.0, 1.0])
    far = (
        k,
        k,
        k,
        np.array([10.0, 0.0, 0.0]),
        np.array([1.0, 0.0, 0.0]),
        np.zeros(3),
        np.array([1.0, 0.0, 0.0]),
    )
    _, ok, count = _solve_three_circles(far)  # |d1| = 10 is out of reach of two unit circles
    assert count == 0
    assert not ok.any()
