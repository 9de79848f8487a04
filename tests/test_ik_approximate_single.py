"""One target on approximate geometry takes one kernel call (issue 12 item 1, single pose).

``solve_all`` / ``solve`` of one target on a rounded vendor file run the tree, the refinement
on the true chain, the wrap, the check and the de-duplication in
:func:`robokin._kernels._closed_form.solve_one`; the batched call runs the same stages step by
step (:meth:`Pipeline._stages`). Both must give the same solutions, flags and errors, on random
configurations and on the singular ones where the stages do most (straight wrists, folded
elbows, joints at their limits).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from robokin import Chain
from robokin.ik import get_solver

FIXTURES = Path(__file__).resolve().parent / "fixtures" / "industrial"
ROUNDED = (
    "abb_irb4600_like",
    "abb_irb2400_like",
    "kinova_gen3_6dof_like",
    "puma560_rounded",
    "kuka_kr6_rounded",
    "ur5_rounded",
)


def _load(name: str) -> Chain:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the fixtures' missing meshes
        return Chain.from_urdf(str(FIXTURES / f"{name}.urdf"))


def _configurations(chain: Chain, count: int, rng: np.random.Generator) -> np.ndarray:
    lo, hi = (np.clip(np.asarray(b, float), -np.pi, np.pi) for b in (chain.lower, chain.upper))
    q = rng.uniform(lo, hi, (count, chain.dof))
    quarter = count // 4
    q[:quarter, 4] = 0.0  # straight wrist: a free joint pair
    q[quarter : 2 * quarter, 2] = rng.choice([0.0, np.pi / 2, -np.pi / 2], quarter)  # near-folded elbows
    q[2 * quarter : 2 * quarter + 4] = hi  # at the limits
    return q


@pytest.mark.parametrize("name", ROUNDED)
def test_single_target_kernel_equals_the_staged_batch(name: str) -> None:
    chain = _load(name)
    solver = get_solver(chain.analytic_solver).for_chain(chain)
    assert solver.approximate
    rng = np.random.default_rng(sum(map(ord, name)))
    T = chain.fk(_configurations(chain, 120, rng))
    batch = solver.solve_all_batch(T)
    refined = 0
    for i, t in enumerate(T):
        one = solver.solve_all(t)
        valid = np.flatnonzero(batch.valid[i])
        assert [batch.labels[k] for k in valid] == list(one.labels)
        np.testing.assert_allclose(one.q, batch.q[i, valid], rtol=0, atol=1e-12)
        np.testing.assert_array_equal(one.singular, batch.singular[i, valid])
        np.testing.assert_array_equal(one.within_limits, batch.within_limits[i, valid])
        np.testing.assert_array_equal(one.refined, batch.refined[i, valid])
        for field in ("position_error", "orientation_error"):
            expected = getattr(batch, field)[i, valid]
            np.testing.assert_allclose(getattr(one, field), expected, rtol=0, atol=1e-15)
        refined += int(one.refined.sum())
    assert refined > 0  # the kernel refined (the fixture is approximate, not exact)


@pytest.mark.parametrize("name", ["puma560_rounded", "ur5_rounded", "kinova_gen3_6dof_like"])
def test_nearest_solution_equals_the_staged_batch(name: str) -> None:
    chain = _load(name)
    solver = get_solver(chain.analytic_solver).for_chain(chain)
    rng = np.random.default_rng(7)
    q = _configurations(chain, 80, rng)
    T = chain.fk(q)
    seeds = q + rng.normal(0.0, 0.3, q.shape)
    batch = solver.solve_batch(T, seeds)
    for i, t in enumerate(T):
        one = solver.solve(t, seeds[i])
        assert one.success == bool(batch.success[i])
        np.testing.assert_allclose(one.q, batch.q[i], rtol=0, atol=1e-12)
        assert abs(one.position_error - batch.position_error[i]) <= 1e-15
        assert abs(one.orientation_error - batch.orientation_error[i]) <= 1e-15
        assert one.iterations == batch.iterations[i]
