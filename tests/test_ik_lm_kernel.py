"""The compiled Levenberg–Marquardt kernel of the robust solver (robokin._kernels._lm).

One source for one target and for many: a batch equals the looped single solves bit for bit;
the uncompiled source (``NUMBA_DISABLE_JIT=1``) agrees with the compiled code; joint limits are
never left; a reported success is re-checked with ``chain.fk``; the caller's arrays are left as
they were.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from robokin import Chain, JointType
from robokin.ik import RobustSolver, pose_errors
from tests.reference import UR5_HOME, UR5_SPACE, WAM_BODY, WAM_HOME

ROOT = Path(__file__).resolve().parents[1]


def ur5(limit: float = 2 * np.pi) -> Chain:
    return Chain.from_screws(UR5_SPACE, UR5_HOME, lower=-limit, upper=limit)


def wam() -> Chain:
    return Chain.from_screws(WAM_BODY, WAM_HOME, "body", lower=-2.6, upper=2.6)


def tight_ur5() -> Chain:
    """A UR5 whose joints may move ±1.2 rad only: limits are active in most solves."""
    return ur5(1.2)


def problems(chain: Chain, count: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(targets, exact q, near starts)`` within the limits."""
    rng = np.random.default_rng(seed)
    lo = np.maximum(chain.lower, -3.0)
    hi = np.minimum(chain.upper, 3.0)
    q = rng.uniform(lo, hi, (count, chain.dof))
    near = np.clip(q + rng.normal(0.0, 0.3, q.shape), chain.lower, chain.upper)
    return chain.fk(q), q, near


CASES = [
    ("ur5", ur5, {}),
    ("ur5-tight", tight_ur5, {}),
    ("wam", wam, {}),
    ("wam-rest", wam, {"secondary": "rest"}),
    ("wam-center", wam, {"secondary": "center"}),
    ("ur5-position", ur5, {"task": "position"}),
    ("ur5-partial", ur5, {"mask": (False, False, True, True, True, True)}),
    ("ur5-few-restarts", tight_ur5, {"max_restarts": 3, "max_iterations": 15}),
]


@pytest.mark.parametrize(("name", "factory", "options"), CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("seeded", [True, False], ids=["q0", "random"])
def test_batch_equals_looped_single_bit_for_bit(name, factory, options, seeded) -> None:
    chain = factory()
    solver = RobustSolver.for_chain(chain, **options)
    targets, _, near = problems(chain, 12, 3)
    q0 = near if seeded else None
    batch = solver.solve_batch(targets, q0)
    for i in range(targets.shape[0]):
        single = solver.solve(targets[i], None if q0 is None else q0[i])
        np.testing.assert_array_equal(batch.q[i], single.q)
        assert bool(batch.success[i]) == single.success
        assert int(batch.iterations[i]) == single.iterations
        assert float(batch.position_error[i]) == single.position_error
        assert float(batch.orientation_error[i]) == single.orientation_error


def test_timed_search_equals_the_untimed_one() -> None:
    """A generous time budget drives the search attempt by attempt, with the same answers."""
    chain = tight_ur5()
    targets, _, near = problems(chain, 6, 8)
    fast = RobustSolver.for_chain(chain, max_restarts=20, max_iterations=20)
    timed = RobustSolver.for_chain(chain, max_restarts=20, max_iterations=20, timeout=600.0)
    many = RobustSolver.for_chain(chain, max_restarts=300, max_iterations=20)
    for i in range(targets.shape[0]):
        a, b = fast.solve(targets[i], near[i]), timed.solve(targets[i], near[i])
        np.testing.assert_array_equal(a.q, b.q)
        assert (a.success, a.iterations, a.restarts) == (b.success, b.iterations, b.restarts)
    # More restarts than one block of draws: the same kernel steps, driven from Python.
    np.testing.assert_array_equal(many.solve_batch(targets).q, np.stack([many.solve(t).q for t in targets]))


@pytest.mark.parametrize("factory", [ur5, tight_ur5, wam], ids=["ur5", "ur5-tight", "wam"])
def test_limits_are_never_left_and_successes_are_real(factory) -> None:
    chain = factory()
    solver = RobustSolver.for_chain(chain, max_restarts=4, max_iterations=30)
    targets, _, near = problems(chain, 40, 5)
    # Unreachable targets too: the best attempt must still be within the limits.
    far = targets[:5].copy()
    far[:, :3, 3] = [[5.0 + i, 1.0, 0.0] for i in range(5)]  # out of reach of both arms
    everything = np.concatenate((targets, far))
    for q0 in (None, np.concatenate((near, near[:5]))):
        result = solver.solve_batch(everything, q0)
        assert np.all(result.q >= chain.lower)
        assert np.all(result.q <= chain.upper)
        dp, dw = pose_errors(chain.fk(result.q), everything)
        assert np.all(dp[result.success] <= solver.position_tolerance)
        assert np.all(dw[result.success] <= solver.orientation_tolerance)
        np.testing.assert_allclose(result.position_error, dp, rtol=0, atol=1e-12)
        np.testing.assert_allclose(result.orientation_error, dw, rtol=0, atol=1e-12)
        assert not result.success[-5:].any()
        assert result.success[:40].mean() > 0.9


def test_caller_arrays_are_not_mutated() -> None:
    chain = tight_ur5()
    solver = RobustSolver.for_chain(chain)
    targets, _, near = problems(chain, 5, 9)
    near[0] = 5.0  # outside the limits: the solver clamps its own copy
    t_copy, q_copy = targets.copy(), near.copy()
    solver.solve_batch(targets, near)
    solver.solve(targets[0], near[0])
    solver.solve_all(targets[1])
    np.testing.assert_array_equal(targets, t_copy)
    np.testing.assert_array_equal(near, q_copy)
    targets.setflags(write=False)
    near.setflags(write=False)
    assert solver.solve(targets[0], near[0]).q.shape == (chain.dof,)  # read-only inputs accepted


def test_mimic_joints_and_a_tool_frame_solve_on_the_actuated_variables() -> None:
    urdf = """<robot name="m">
      <link name="base"/><link name="a"/><link name="b"/><link name="c"/><link name="tool"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
        <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 0.4"/>
        <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
      <joint name="j3" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0.5 0 0"/>
        <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
        <mimic joint="j2" multiplier="0.5" offset="0.1"/></joint>
      <joint name="t" type="fixed"><parent link="c"/><child link="tool"/><origin xyz="0.3 0 0.05"/></joint>
    </robot>"""
    chain = Chain.from_urdf(urdf, "base", "tool")
    assert chain.dof == 2
    solver = RobustSolver.for_chain(chain, task="position")
    q = np.array([[0.4, 0.7], [-1.0, 1.2], [2.0, -0.5]])
    targets = chain.fk(q)
    result = solver.solve_batch(targets)
    assert result.success.all()
    dp, _ = pose_errors(chain.fk(result.q), targets)
    assert np.all(dp <= 1e-6)


_SCRIPT = """
import json, sys
import numpy as np
from tests.test_ik_lm_kernel import CASES, problems
from robokin.ik import RobustSolver
out = {}
for name, factory, options in CASES:
    if name not in ("ur5-tight", "wam-rest", "ur5-partial"):
        continue
    chain = factory()
    solver = RobustSolver.for_chain(chain, max_restarts=2, max_iterations=25, **options)
    targets, _, near = problems(chain, 2, 4)
    result = solver.solve_batch(targets, near)
    out[name] = [result.q.tolist(), result.success.tolist(), result.iterations.tolist()]
json.dump(out, sys.stdout)
"""


def _run_script(disable_jit: bool) -> dict[str, list[object]]:
    env = dict(os.environ)
    env["NUMBA_DISABLE_JIT"] = "1" if disable_jit else "0"
    done = subprocess.run(
        [sys.executable, "-c", _SCRIPT], cwd=ROOT, env=env, capture_output=True, text=True, check=True
    )
    data: dict[str, list[object]] = json.loads(done.stdout)
    return data


def test_uncompiled_source_agrees_with_the_compiled_kernel() -> None:
    compiled = _run_script(False)
    source = _run_script(True)
    assert compiled.keys() == source.keys()
    assert compiled
    for name in compiled:
        q_c, ok_c, it_c = compiled[name]
        q_s, ok_s, it_s = source[name]
        assert ok_c == ok_s, name
        assert it_c == it_s, name
        np.testing.assert_allclose(np.array(q_c), np.array(q_s), rtol=0, atol=1e-12, err_msg=name)


def test_singular_test_matches_the_svd() -> None:
    from robokin._kernels._lm import _buffers, _singular, _singular_values_ratio

    rng = np.random.default_rng(2)
    lin = _buffers(7, 7)[10]
    for rows, cols in ((6, 6), (6, 7), (3, 6), (6, 2)):
        for exponent in (0, 3, 5, 5.9, 6.1, 7, 9):
            u, _ = np.linalg.qr(rng.normal(size=(rows, rows)))
            v, _ = np.linalg.qr(rng.normal(size=(cols, cols)))
            k = min(rows, cols)
            sigma = np.geomspace(1.0, 10.0**-exponent, k)
            j = np.ascontiguousarray(u[:, :k] @ np.diag(sigma) @ v[:, :k].T)
            svd = np.linalg.svd(j, compute_uv=False)
            expected = svd[-1] <= 1e-6 * svd[0]
            assert _singular(j, rows, 1e-6, lin) == expected, (rows, cols, exponent)
            np.testing.assert_allclose(_singular_values_ratio(j, rows), svd[-1] / svd[0], rtol=1e-6)


def test_prismatic_and_revolute_mixture_stays_in_its_limits() -> None:
    screws = np.array(
        [[0, 0, 1, 0, 0, 0], [0, 0, 0, 0, 0, 1], [0, 1, 0, -0.3, 0, 0], [0, 1, 0, -0.3, 0, 0.5]],
        dtype=float,
    )
    home = np.eye(4)
    home[:3, 3] = (0.9, 0.0, 0.3)
    chain = Chain.from_screws(screws, home, lower=[-3.0, 0.0, -2.0, -2.0], upper=[3.0, 0.5, 2.0, 2.0])
    assert chain.joint_types[1] is JointType.PRISMATIC
    solver = RobustSolver.for_chain(chain, task="position", max_restarts=5)
    rng = np.random.default_rng(1)
    q = rng.uniform(chain.lower, chain.upper, (30, 4))
    result = solver.solve_batch(chain.fk(q))
    assert np.all(result.q >= chain.lower)
    assert np.all(result.q <= chain.upper)
    assert result.success.mean() > 0.9


_SIGNATURES = """
import json, sys
import numpy as np
from tests.test_ik_lm_kernel import problems, ur5, wam
from robokin.ik import RobustSolver
from robokin._kernels import _linalg, _lm, _so3
for chain, options in ((ur5(1.2), {}), (wam(), {"secondary": "rest"})):
    targets, _, near = problems(chain, 3, 5)
    for extra in ({}, {"timeout": 600.0}):
        solver = RobustSolver.for_chain(chain, max_restarts=3, max_iterations=20, **options, **extra)
        solver.solve(targets[0], near[0])
        solver.solve(targets[1])
        solver.solve_batch(targets, near)
out = {}
for module in (_lm, _linalg, _so3):
    for name, value in vars(module).items():
        if getattr(value, "signatures", None):
            out[module.__name__ + "." + name] = [str(s) for s in value.signatures]
json.dump(out, sys.stdout)
"""


@pytest.mark.slow
def test_each_kernel_function_is_compiled_once(tmp_path: Path) -> None:
    """The compile cost guard: no second specialisation of a kernel function in ordinary use.

    numba compiles a function once per distinct argument types, and a literal bool or int
    argument is a type of its own, as is a read-only array or a non-contiguous view; each
    duplicate would add its whole compile time (seconds) to the first solve on an empty cache.
    An empty cache (kernels loaded from a filled one never compile their callees) makes this
    a full compile of the solver: slow.
    """
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path), "NUMBA_DISABLE_JIT": "0"}
    done = subprocess.run(
        [sys.executable, "-c", _SIGNATURES], cwd=ROOT, env=env, capture_output=True, text=True, check=True
    )
    compiled: dict[str, list[str]] = json.loads(done.stdout)
    assert "robokin._kernels._lm._run" in compiled
    assert "robokin._kernels._linalg.pseudo_inverse" in compiled
    # _copy also copies read-only rows of the problem's arrays (the range centres).
    allowed = {"robokin._kernels._lm._copy": 2}
    twice = {name: sigs for name, sigs in compiled.items() if len(sigs) > allowed.get(name, 1)}
    assert not twice
