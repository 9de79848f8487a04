"""The compiled refinement of approximate geometry (robokin._kernels._refine), issue 12 item 1.

On the rounded PUMA 560 (``tests/fixtures/industrial/puma560_rounded.urdf``) targets near the
folded arm have their true roots far from every idealised leaf: the near-null search must find
the configuration the target was made from, and the kernel run as plain Python
(``NUMBA_DISABLE_JIT=1``) must give the compiled answers to 1e-12.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np

from robokin import Chain
from robokin.ik import get_solver

ROOT = Path(__file__).resolve().parents[1]
PUMA = ROOT / "tests" / "fixtures" / "industrial" / "puma560_rounded.urdf"


def _solver():  # type: ignore[no-untyped-def]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the fixture's missing meshes
        chain = Chain.from_urdf(str(PUMA))
    return chain, get_solver(chain.analytic_solver).for_chain(chain)


def _gap(a: np.ndarray, q: np.ndarray) -> np.ndarray:
    return np.abs((a - q + np.pi) % (2 * np.pi) - np.pi).max(axis=-1)


def _refine_all(qs: np.ndarray, search: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """(q, converged, singular, lost) of the kernel's refinement of every leaf of fk(q) per q."""
    from robokin._kernels import _refine

    chain, solver = _solver()
    T = chain.fk(qs)
    leaves = solver._leaves(T, None)
    q = np.ascontiguousarray(leaves.q, dtype=np.float64)
    ok = np.ones(q.shape[:2], bool) if leaves.ok is None else np.ascontiguousarray(leaves.ok)
    shape = q.shape[:2]
    converged, iterations, singular = np.empty(shape, bool), np.zeros(shape, np.int64), np.zeros(shape, bool)
    params = solver._repair.params.copy()
    if not search:
        params[_refine.P_TRACE_LENGTH] = 0.0
    lost = _refine.refine(
        *solver._repair._fk, np.ascontiguousarray(T), q, ok, params, converged, iterations, singular
    )
    return q, converged, singular, int(lost)


def _found(qs: np.ndarray, q: np.ndarray, converged: np.ndarray) -> np.ndarray:
    return np.where(converged, _gap(q, qs[:, None]), np.inf).min(axis=1) <= 1e-9


def far_targets(count: int) -> list[list[float]]:
    """The first ``count`` drawn q (seed 1, 3000 poses) that the leaves' Newton steps miss."""
    chain, _ = _solver()
    lo, hi = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)
    qs = np.random.default_rng(1).uniform(lo, hi, (3000, 6))
    q, converged, _, _ = _refine_all(qs, search=False)
    return qs[np.flatnonzero(~_found(qs, q, converged))[:count]].tolist()


def refined(qs: list[list[float]]) -> dict[str, list]:  # type: ignore[type-arg]
    """The kernel's refinement (with the search) of every leaf of fk(q) for each q."""
    q, converged, singular, lost = _refine_all(np.array(qs), search=True)
    return {"q": q.tolist(), "converged": converged.tolist(), "singular": singular.tolist(), "lost": lost}


def test_far_roots_are_found_and_uncompiled_agrees() -> None:
    qs = far_targets(4)
    assert len(qs) == 4
    compiled = refined(qs)
    q = np.array(compiled["q"])
    converged = np.array(compiled["converged"])
    found = _found(np.array(qs), q, converged)
    assert found.sum() >= 3, found  # the search finds what the leaves' Newton steps missed
    script = (
        "import json, sys; sys.path.insert(0, 'tests'); import test_refine_kernel as t; "
        f"print(json.dumps(t.refined({qs!r})))"
    )
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    done = subprocess.run(
        [sys.executable, "-c", script], env=env, cwd=ROOT, capture_output=True, text=True, check=True
    )
    uncompiled = json.loads(done.stdout.strip().splitlines()[-1])
    assert uncompiled["converged"] == compiled["converged"]
    assert uncompiled["singular"] == compiled["singular"]
    assert uncompiled["lost"] == compiled["lost"]
    np.testing.assert_allclose(np.array(uncompiled["q"])[converged], q[converged], rtol=0, atol=1e-12)


def test_book_tolerances_reach_the_kernel_and_never_admit_an_answer_off_the_tolerances() -> None:
    """refine_eps_omega / refine_eps_v are the book iteration's twist tolerances; loose ones
    stop it sooner but a leaf is still kept only within the pose tolerances."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the fixture's missing meshes
        chain = Chain.from_urdf(str(PUMA))
    loose = get_solver(chain.analytic_solver).for_chain(chain, refine_eps_omega=0.5, refine_eps_v=0.5)
    from robokin._kernels import _refine

    params = loose._repair.params
    assert params.shape == (_refine.P_SIZE,)
    assert (params[_refine.P_BOOK_OMEGA], params[_refine.P_BOOK_V]) == (0.5, 0.5)
    rng = np.random.default_rng(5)
    q = rng.uniform(chain.lower, chain.upper, (200, chain.dof))
    T = chain.fk(q)
    batch = loose.solve_all_batch(T)
    found = chain.fk(np.where(batch.valid[..., None], batch.q, 0.0))
    for i, j in zip(*np.nonzero(batch.valid), strict=True):
        assert np.linalg.norm(found[i, j, :3, 3] - T[i, :3, 3]) <= loose.settings.position_tolerance
