"""The general decoupled 6R families (spherical wrist / shoulder on arbitrary axes, IK-Geo)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

import robokin
import robokin.robots
from robokin.ik import NotApplicable
from robokin.ik.analytic._families import SphericalShoulder, SphericalWrist
from tests.strategies import poe_fk


def _unit(v):
    return v / np.linalg.norm(v)


def decoupled_chain(rng, meeting_first: bool, *, gap: float = 0.0, parallel=None, tilt: float = 0.0):
    """A random 6R arm: three axes through one point (the middle one ``gap`` m off it), three free.

    ``parallel``: two 0-based joints whose axes are made parallel (the second turned ``tilt``
    rad off the first's direction).
    """
    centre = rng.normal(size=3) * 0.3
    rows = []
    directions = [_unit(rng.normal(size=3)) for _ in range(6)]
    if parallel is not None:
        first, second = parallel
        off = _unit(np.cross(directions[first], rng.normal(size=3)))
        directions[second] = Rotation.from_rotvec(tilt * off).apply(directions[first])
    for j in range(6):
        w = directions[j]
        meeting = (j < 3) if meeting_first else (j >= 3)
        point = centre if meeting else rng.normal(size=3) * 0.5
        if meeting and j in (1, 4):
            point = point + gap * _unit(np.cross(w, rng.normal(size=3)))
        rows.append(np.r_[w, -np.cross(w, point)])
    home = np.eye(4)
    home[:3, :3] = Rotation.from_rotvec(rng.normal(size=3)).as_matrix()
    home[:3, 3] = rng.normal(size=3)
    return np.array(rows), home


def _found(solutions_q, q, tol=1e-9):
    if len(solutions_q) == 0:
        return False
    gap = np.abs((np.asarray(solutions_q) - q + np.pi) % (2 * np.pi) - np.pi).max(axis=1)
    return bool(gap.min() <= tol)


CLASSES = [(SphericalWrist, False), (SphericalShoulder, True)]


@pytest.mark.parametrize(("cls", "first"), CLASSES)
@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_random_arms_every_drawn_configuration_is_found(cls, first, seed):
    rng = np.random.default_rng(seed)
    screws, home = decoupled_chain(rng, first)
    chain = robokin.Chain.from_screws(screws, home)
    solver = cls.for_chain(chain)
    q = rng.uniform(-np.pi, np.pi, (12, 6))
    T = np.array([poe_fk(screws, home, row) for row in q])  # independent forward kinematics
    batch = solver.solve_all_batch(T)
    for i in range(12):
        one = solver.solve_all(T[i])
        assert _found(one.q, q[i]), (i, one.q, q[i])
        assert _found(batch.q[i][batch.valid[i]], q[i])
        assert len(one) <= 8
        # every reported solution reaches the target
        for row in one.q:
            np.testing.assert_allclose(poe_fk(screws, home, row), T[i], atol=1e-9)


@pytest.mark.parametrize(("cls", "first"), CLASSES)
def test_near_matching_geometry_is_refined(cls, first):
    rng = np.random.default_rng(11)
    screws, home = decoupled_chain(rng, first, gap=1e-6)
    chain = robokin.Chain.from_screws(screws, home)
    solver = cls.for_chain(chain)
    assert solver.approximate
    q = rng.uniform(-np.pi, np.pi, (30, 6))
    T = chain.fk(q)
    hits = sum(_found(solver.solve_all(T[i]).q, q[i], 1e-8) for i in range(30))
    assert hits >= 29


# Two parallel positioning axes (a humanoid leg: hip pitch, knee and ankle pitch parallel after a
# spherical hip) make one block of subproblem 5 rank one; the decoupled solve must keep all roots.
PAIRS = [
    (SphericalWrist, False, (0, 1)),
    (SphericalWrist, False, (1, 2)),
    (SphericalShoulder, True, (3, 4)),
    (SphericalShoulder, True, (4, 5)),
]


@pytest.mark.parametrize(("cls", "first", "pair"), PAIRS)
@settings(max_examples=6, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_a_parallel_positioning_pair_is_solved_completely(cls, first, pair, seed):
    rng = np.random.default_rng(seed)
    screws, home = decoupled_chain(rng, first, parallel=pair)
    chain = robokin.Chain.from_screws(screws, home)
    solver = cls.for_chain(chain)
    assert not solver.approximate
    q = rng.uniform(-np.pi, np.pi, (12, 6))
    T = np.array([poe_fk(screws, home, row) for row in q])
    batch = solver.solve_all_batch(T)
    for i in range(12):
        one = solver.solve_all(T[i])
        assert _found(one.q, q[i]), (i, one.q, q[i])
        assert _found(batch.q[i][batch.valid[i]], q[i])
        for row in one.q:
            np.testing.assert_allclose(poe_fk(screws, home, row), T[i], atol=1e-9)


@pytest.mark.parametrize(("cls", "first", "pair"), PAIRS)
def test_a_nearly_parallel_pair_is_solved_as_parallel_and_refined(cls, first, pair):
    rng = np.random.default_rng(21)
    screws, home = decoupled_chain(rng, first, parallel=pair, tilt=4e-6)
    chain = robokin.Chain.from_screws(screws, home)
    solver = cls.for_chain(chain)
    assert solver.approximate
    assert "parallel" in solver.match_note
    q = rng.uniform(-np.pi, np.pi, (200, 6))
    T = chain.fk(q)
    batch = solver.solve_all_batch(T)
    missed = [i for i in range(200) if not _found(batch.q[i][batch.valid[i]], q[i], 1e-8)]
    # Misses only near a singularity of the true chain, where refined roots may merge.
    sigma = np.linalg.svd(chain.jacobian(q[missed], frame="space"), compute_uv=False).reshape(-1, 6)
    assert np.all(sigma[:, -1] < 1e-3 * sigma[:, 0]), q[missed]
    assert len(missed) <= 4
    assert np.all(batch.position_error[batch.valid] <= 1e-9)


def test_three_parallel_positioning_axes_are_refused():
    rng = np.random.default_rng(4)
    screws, home = decoupled_chain(rng, True, parallel=(3, 4))
    w = screws[3, :3]
    point = rng.normal(size=3)
    screws[5] = np.r_[w, -np.cross(w, point)]
    with pytest.raises(NotApplicable, match="all parallel"):
        SphericalShoulder.for_chain(robokin.Chain.from_screws(screws, home))


def test_every_branch_is_labelled_and_reaches_the_target():
    rng = np.random.default_rng(5)
    screws, home = decoupled_chain(rng, False)
    chain = robokin.Chain.from_screws(screws, home)
    solver = SphericalWrist.for_chain(chain)
    q = rng.uniform(-np.pi, np.pi, 6)
    sols = solver.solve_all(chain.fk(q))
    assert len(set(sols.labels)) == len(sols)
    assert all(
        label[0].startswith("position-") and label[1] in ("wrist-noflip", "wrist-flip")
        for label in sols.labels
    )
    # pairs of solutions sharing a position root differ by the wrist flip only
    assert np.all(sols.position_error < 1e-9)


def rotation_about(k, theta):
    return Rotation.from_rotvec(np.asarray(k) * float(theta)).as_matrix()


def orient_three(k, R, ref1, ref3=0.0):
    """The compiled three-axes orientation: ``(theta (2, 3), ok (2,), singular (2,))``."""
    from robokin._kernels._subproblems import three_axes_orientation

    out, flags = np.empty((2, 3)), np.empty((2, 2), dtype=bool)
    three_axes_orientation(k[0], k[1], k[2], np.ascontiguousarray(R), ref1, ref3, out, flags)
    return out, flags[:, 0], flags[:, 1]


def test_wrist_singularity_is_flagged_with_a_representative():
    # Axes 4 and 6 on one line (θ5 = 0 of a PUMA-like wrist): only θ4 + θ6 is fixed.
    rng = np.random.default_rng(8)
    k4 = _unit(rng.normal(size=3))
    k5 = _unit(np.cross(k4, rng.normal(size=3)))
    k = np.array([k4, k5, k4])
    R = rotation_about(k4, 0.7)
    theta, ok, singular = orient_three(k, R, 0.25)
    assert ok[0]
    assert singular[0]
    got = (
        rotation_about(k[0], theta[0, 0])
        @ rotation_about(k[1], theta[0, 1])
        @ rotation_about(k[2], theta[0, 2])
    )
    np.testing.assert_allclose(got, R, atol=1e-9)
    assert theta[0, 0] == pytest.approx(0.25)  # the free joint keeps its reference
    # off the singularity nothing is flagged, and both branches make the rotation
    R = rotation_about(k4, 0.7) @ rotation_about(k5, 0.4)
    theta, ok, singular = orient_three(k, R, 0.0)
    assert ok.all()
    assert not singular.any()
    for t in theta:
        got = rotation_about(k[0], t[0]) @ rotation_about(k[1], t[1]) @ rotation_about(k[2], t[2])
        np.testing.assert_allclose(got, R, atol=1e-12)


def test_out_of_reach_target_has_no_solution():
    rng = np.random.default_rng(2)
    screws, home = decoupled_chain(rng, False)
    chain = robokin.Chain.from_screws(screws, home)
    solver = SphericalWrist.for_chain(chain)
    T = np.eye(4)
    T[:3, 3] = [50.0, 0.0, 0.0]
    assert len(solver.solve_all(T)) == 0
    result = solver.solve(T, np.zeros(6))
    assert not result.success
    batch = solver.solve_all_batch(T[None])
    assert not batch.valid.any()


def test_degenerate_and_other_geometry_is_refused():
    rng = np.random.default_rng(3)
    screws, home = decoupled_chain(rng, False)
    # no three axes meeting at either end
    w = screws[5, :3]
    shift = 0.3 * np.cross(w, [1.0, 0.0, 0.0]) / np.linalg.norm(np.cross(w, [1.0, 0.0, 0.0]))
    screws[5, 3:] -= np.cross(w, shift)  # the axis moved 0.3 m off the wrist centre
    chain = robokin.Chain.from_screws(screws, home)
    with pytest.raises(NotApplicable, match="do not meet"):
        SphericalWrist.for_chain(chain)
    with pytest.raises(NotApplicable):
        SphericalShoulder.for_chain(robokin.robots.load("ur5"))
    with pytest.raises(NotApplicable, match="RRRRRR"):
        SphericalWrist.for_chain(robokin.robots.load("stanford"))


def test_puma_is_also_solved_by_the_general_family():
    puma = robokin.robots.load("puma560")
    solver = SphericalWrist.for_chain(puma)
    rng = np.random.default_rng(0)
    q = rng.uniform(puma.lower, puma.upper, (50, 6))
    T = puma.fk(q)
    reference = robokin.ik.get_solver("puma-type").for_chain(puma)
    for i in range(50):
        mine, theirs = solver.solve_all(T[i]), reference.solve_all(T[i])
        assert _found(mine.q, q[i], 1e-7)
        assert len(mine) == len(theirs)


def test_batch_and_single_agree_and_inputs_are_untouched():
    rng = np.random.default_rng(9)
    screws, home = decoupled_chain(rng, True)
    chain = robokin.Chain.from_screws(screws, home)
    solver = SphericalShoulder.for_chain(chain)
    q = rng.uniform(-np.pi, np.pi, (16, 6))
    T = chain.fk(q)
    before = T.copy()
    batch = solver.solve_all_batch(T)
    np.testing.assert_array_equal(T, before)
    for i in range(16):
        one = solver.solve_all(T[i])
        assert batch.valid[i].sum() == len(one)
    results = solver.solve_batch(T, q + 1e-3)
    assert results.success.all()
    np.testing.assert_allclose(results.q, q, atol=1e-2)


@pytest.mark.parametrize(("cls", "first"), CLASSES)
def test_the_closed_form_kernels_run_the_decoupled_tree(cls, first):
    # The pipeline runs the family through robokin._kernels._closed_form (code DECOUPLED): its
    # leaves are the angles of robokin._kernels._decoupled.tree, slot by slot.
    from robokin._kernels._closed_form_codes import DECOUPLED
    from robokin._kernels._decoupled import tree

    rng = np.random.default_rng(21)
    screws, home = decoupled_chain(rng, first)
    chain = robokin.Chain.from_screws(screws, home)
    solver = cls.for_chain(chain)
    assert solver._compiled is not None
    assert solver._compiled[0] == DECOUPLED
    q = rng.uniform(-np.pi, np.pi, (20, 6))
    T = chain.fk(q)
    block = solver._leaves(np.ascontiguousarray(T), None)
    ref = np.array(solver._default_ref_q[0])
    angles, oks, flags = np.empty((8, 6)), np.empty(8, dtype=bool), np.empty(8, dtype=bool)
    scratch, bits = np.empty((30, 5)), np.empty((4, 4), dtype=bool)
    for i in range(20):
        tree(solver._geometry, np.ascontiguousarray(T[i]), ref, angles, oks, flags, scratch, bits)
        np.testing.assert_array_equal(oks, block.ok[i])
        np.testing.assert_array_equal(flags, block.singular[i])
        gap = np.abs((angles - block.q[i] + np.pi) % (2 * np.pi) - np.pi)
        assert gap[oks].max() < 1e-12
        # and the one-pose path (one kernel call) lists the same solutions
        one = solver.solve_all(T[i])
        np.testing.assert_allclose(one.q, block.wrapped[i][block.ok[i]], rtol=0, atol=1e-12)


def test_the_kernels_uncompiled_give_the_compiled_answers():
    """One source: the decoupled and SEW trees run as plain Python (NUMBA_DISABLE_JIT=1) agree to 1e-12."""
    import json
    import os
    import subprocess
    import sys

    from robokin.ik.analytic._redundant import SEWAngleSolver
    from tests.test_ik_redundant import _iiwa_like

    rng = np.random.default_rng(31)
    screws, home = decoupled_chain(rng, True)
    chain = robokin.Chain.from_screws(screws, home)
    T = chain.fk(rng.uniform(-np.pi, np.pi, (3, 6)))
    compiled = SphericalShoulder.for_chain(chain).solve_all_batch(T)
    iiwa = _iiwa_like()
    q7 = rng.uniform(iiwa.lower, iiwa.upper, (3, 7))
    sew = SEWAngleSolver.for_chain(iiwa)
    psi = sew.sew_angle(q7)
    sew_compiled = sew.solve_all_batch(iiwa.fk(q7), psi)
    script = (
        "import json, sys, numpy as np, robokin\n"
        "from robokin.ik.analytic._families import SphericalShoulder\n"
        "from robokin.ik.analytic._redundant import SEWAngleSolver\n"
        "from tests.test_ik_redundant import _iiwa_like\n"
        "screws, home, T, q7, psi = (np.array(v) for v in json.loads(sys.stdin.read()))\n"
        "b = SphericalShoulder.for_chain(robokin.Chain.from_screws(screws, home)).solve_all_batch(T)\n"
        "iiwa = _iiwa_like()\n"
        "s = SEWAngleSolver.for_chain(iiwa).solve_all_batch(iiwa.fk(q7), psi)\n"
        "out = [np.nan_to_num(x.q, nan=99.0).tolist() for x in (b, s)]\n"
        "out += [b.valid.tolist(), s.valid.tolist()]\n"
        "print(json.dumps(out))\n"
    )
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run(
        [sys.executable, "-c", script],
        input=json.dumps([screws.tolist(), home.tolist(), T.tolist(), q7.tolist(), psi.tolist()]),
        capture_output=True,
        text=True,
        env=env,
        check=True,
        timeout=600,
        cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
    )
    q6, q7_out, valid6, valid7 = json.loads(out.stdout)
    for got, valid, ref in ((q6, valid6, compiled), (q7_out, valid7, sew_compiled)):
        np.testing.assert_array_equal(valid, ref.valid)
        np.testing.assert_allclose(np.array(got)[np.array(valid)], ref.q[ref.valid], atol=1e-12)
