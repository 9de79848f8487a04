"""The 1-D search family: 6R arms with only two intersecting axes at one end."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import robokin
import robokin.robots
from robokin.ik import NotApplicable
from robokin.ik.analytic._search import SAMPLES, SearchReport, ShoulderPairSearch, WristPairSearch
from tests.strategies import poe_fk


def _unit(v):
    return v / np.linalg.norm(v)


def pair_arm(seed: int, end: str):
    """A random 6R arm whose last (``end="wrist"``) or first two axes meet; all others general."""
    rng = np.random.default_rng(seed)
    point = rng.normal(size=3) * 0.3
    rows = []
    for j in range(6):
        w = _unit(rng.normal(size=3))
        meets = j >= 4 if end == "wrist" else j < 2
        on = point if meets else rng.normal(size=3) * 0.5
        rows.append(np.r_[w, -np.cross(w, on)])
    home = np.eye(4)
    home[:3, :3] = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
    home[:3, 3] = rng.normal(size=3)
    return np.array(rows), home, rng


@pytest.mark.parametrize(
    ("cls", "end", "seed"), [(WristPairSearch, "wrist", 1), (ShoulderPairSearch, "shoulder", 2)]
)
def test_search_finds_most_drawn_configurations_and_only_true_solutions(cls, end, seed):
    screws, home, rng = pair_arm(seed, end)
    chain = robokin.Chain.from_screws(screws, home)
    solver = cls.for_chain(chain)
    assert "1-D search" in solver.match_note
    q = rng.uniform(-np.pi, np.pi, (40, 6))
    T = np.array([poe_fk(screws, home, row) for row in q])
    batch = solver.solve_all_batch(T)
    found = 0
    for i in range(40):
        rows = batch.q[i][batch.valid[i]]
        for row in rows:  # never a false solution
            np.testing.assert_allclose(poe_fk(screws, home, row), T[i], atol=1e-9)
        if len(rows):
            found += np.abs((rows - q[i] + np.pi) % (2 * np.pi) - np.pi).max(axis=1).min() <= 1e-9
    # Measured completeness is 100 % over 2 x 1000 poses of random arms (docs/families.md): a miss
    # here is a regression (one allowed for a drawn q next to a double root).
    assert found >= 39


def test_single_pose_agrees_with_the_batch_and_reports_its_search():
    screws, home, rng = pair_arm(3, "wrist")
    chain = robokin.Chain.from_screws(screws, home)
    solver = WristPairSearch.for_chain(chain)
    q = rng.uniform(-np.pi, np.pi, (3, 6))
    T = chain.fk(q)
    batch = solver.solve_all_batch(T)
    for i in range(3):
        one = solver.solve_all(T[i])
        assert len(one) == int(batch.valid[i].sum())
        report = solver.search_report(T[i])
        assert isinstance(report, SearchReport)
        assert report.samples == SAMPLES
        assert report.solutions == len(one) <= report.brackets
        assert report.complete == (report.unresolved == 0)


def test_out_of_reach_has_no_solution_and_closed_form_arms_use_their_own_solver():
    screws, home, _ = pair_arm(4, "wrist")
    chain = robokin.Chain.from_screws(screws, home)
    solver = WristPairSearch.for_chain(chain)
    far = np.eye(4)
    far[:3, 3] = 40.0
    assert len(solver.solve_all(far)) == 0
    with pytest.raises(NotApplicable, match="RRRRRR"):
        WristPairSearch.for_chain(robokin.robots.load("stanford"))
    screws[5, 3:] -= np.cross(screws[5, :3], 0.4 * _unit(np.cross(screws[5, :3], [1.0, 0.0, 0.0])))
    with pytest.raises(NotApplicable, match="do not meet"):
        WristPairSearch.for_chain(robokin.Chain.from_screws(screws, home))


@pytest.mark.slow  # minutes of plain Python: run with -m slow
def test_the_kernel_uncompiled_gives_the_compiled_answers():
    """The kernel is the one source: run as plain Python (NUMBA_DISABLE_JIT=1) it agrees to 1e-12."""
    import json
    import os
    import subprocess
    import sys

    screws, home, rng = pair_arm(5, "shoulder")
    chain = robokin.Chain.from_screws(screws, home)
    T = chain.fk(rng.uniform(-np.pi, np.pi, 6))
    compiled = ShoulderPairSearch.for_chain(chain).solve_all_batch(T[None])
    script = (
        "import json, sys, numpy as np, robokin\n"
        "from robokin.ik.analytic._search import ShoulderPairSearch\n"
        "screws, home, T = (np.array(v) for v in json.loads(sys.stdin.read()))\n"
        "b = ShoulderPairSearch.for_chain(robokin.Chain.from_screws(screws, home)).solve_all_batch(T[None])\n"
        "print(json.dumps([np.nan_to_num(b.q[0], nan=99.0).tolist(), b.valid[0].tolist()]))\n"
    )
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run(
        [sys.executable, "-c", script],
        input=json.dumps([screws.tolist(), home.tolist(), T.tolist()]),
        capture_output=True,
        text=True,
        env=env,
        check=True,
        timeout=600,
    )
    q, valid = json.loads(out.stdout)
    np.testing.assert_array_equal(valid, compiled.valid[0])
    np.testing.assert_allclose(np.array(q)[valid], compiled.q[0][compiled.valid[0]], atol=1e-12)


def test_labels_follow_the_searched_angle_and_every_solution_is_exact():
    screws, home, rng = pair_arm(6, "wrist")
    chain = robokin.Chain.from_screws(screws, home)
    solver = WristPairSearch.for_chain(chain)
    assert solver.branches[0] == ("search-1",)
    q = rng.uniform(-np.pi, np.pi, (20, 6))
    batch = solver.solve_all_batch(chain.fk(q))
    for i in range(20):
        rows = batch.q[i][batch.valid[i]]
        assert batch.valid[i][: len(rows)].all()  # solutions fill the first slots
        assert np.all(np.diff(rows[:, 3]) > 0)  # ordered by θ4, distinct
        assert not batch.singular[i][batch.valid[i]].any()  # random poses are regular


def test_a_degenerate_subproblem_moves_the_search_to_the_far_joint():
    """The Panda with q1 locked: searching next to the shoulder pair leaves joints 5 and 7 parallel
    in subproblem 5, so the search runs over the far joint, and still finds every drawn pose."""
    from robokin.ik.analytic._redundant import FreeJointSolver

    panda = robokin.robots.load("panda")
    solver = FreeJointSolver.for_chain(panda, free_joint=0)
    assert solver.inner.name == "search-shoulder-pair"
    assert solver.inner.searched_joint == 5
    assert "1-D search over joint 6" in solver.inner.match_note
    rng = np.random.default_rng(3)
    q = rng.uniform(panda.lower, panda.upper, (60, 7))
    batch = solver.solve_all_batch(panda.fk(q), q[:, 0])
    for i in range(60):
        rows = batch.q[i][batch.valid[i]]
        assert np.abs((rows - q[i] + np.pi) % (2 * np.pi) - np.pi).max(axis=1).min() <= 1e-9


@pytest.mark.parametrize("seed", range(6))
def test_three_circles_cs_gives_the_roots_of_three_circles_with_their_cosines_and_sines(seed):
    """The search's subproblem 5 carries (cos, sin) of every root: they match the angles, each root
    solves the equation, and :func:`three_circles` (the compatible entry point) gives the same angles."""
    from robokin._kernels._subproblems import rotate_vector, three_circles, three_circles_cs

    rng = np.random.default_rng(seed)
    k1, k2, k3 = (_unit(v) for v in rng.normal(size=(3, 3)))
    # A reachable instance: both sides built from drawn angles, so at least one root exists.
    t1, t2, t3 = rng.uniform(-np.pi, np.pi, 3)
    d3, v3, v1 = rng.normal(size=(3, 3)) * 0.5
    right = np.array(rotate_vector(k2, t2, *(d3 + np.array(rotate_vector(k3, t3, *v3)))))
    d1 = right - np.array(rotate_vector(k1, -t1, *v1))
    out, work = np.empty((4, 9)), np.empty((7, 5))
    count = three_circles_cs(k1, k2, k3, d1, v1, d3, v3, 1.0, out, work)
    assert 1 <= count <= 4
    plain = np.empty((4, 3))
    assert three_circles(k1, k2, k3, d1, v1, d3, v3, 1.0, plain, np.empty((7, 5))) == count
    np.testing.assert_allclose(plain[:count], out[:count, :3], atol=1e-12)
    for a, b, c in out[:count, :3]:
        lhs = d1 + np.array(rotate_vector(k1, -a, *v1))
        rhs = np.array(rotate_vector(k2, b, *(d3 + np.array(rotate_vector(k3, c, *v3)))))
        np.testing.assert_allclose(lhs, rhs, atol=1e-9)
    for j in range(3):
        np.testing.assert_allclose(out[:count, 3 + 2 * j], np.cos(out[:count, j]), atol=1e-12)
        np.testing.assert_allclose(out[:count, 4 + 2 * j], np.sin(out[:count, j]), atol=1e-12)
    drawn = (out[:count, :3] - [t1, t2, t3] + np.pi) % (2 * np.pi) - np.pi
    assert np.abs(drawn).max(axis=1).min() < 1e-8  # the drawn angles are one of the roots


@pytest.mark.parametrize("seed", range(20))
def test_quartic_roots_are_the_real_roots_of_the_polynomial(seed):
    """Ferrari with the resolvent's largest root taken directly: every real root found, no other."""
    from robokin._kernels._subproblems import quartic_roots

    rng = np.random.default_rng(seed)
    real = rng.uniform(-3.0, 3.0, rng.integers(0, 3) * 2)
    pairs = [
        np.poly([complex(a, b), complex(a, -b)]) for a, b in rng.uniform(0.2, 2.0, (2 - len(real) // 2, 2))
    ]
    coeffs = np.poly(real) if len(real) else np.array([1.0])
    for p in pairs:
        coeffs = np.polymul(coeffs, p.real)
    coeffs = coeffs * rng.uniform(0.5, 2.0)
    roots = np.empty(4)
    n = quartic_roots(*coeffs, 1e-12, roots)
    assert n == len(real)
    np.testing.assert_allclose(np.sort(roots[:n]), np.sort(real), atol=1e-8)
