"""Closed-form IK on robot descriptions written by others (issue 12, analytic rows).

* **Approximate geometry** — vendor files whose constants are rounded: an ABB IRB 4600 written
  with ``rpy="0 1.57076 0"``, a Gen3-like arm whose wrist axes pass 0.18 mm apart, a PUMA 560 with
  rounded offsets (``tests/fixtures/industrial/``), the ABB IRB 2400 fixture (π/2 as 1.5708) and
  the UR arms of example-robot-data. The closed form runs on the idealised axes and every leaf of
  every pose is refined together; the checks are completeness (the configuration a target was made
  from is among its solutions), every solution within 1e-9 m / 1e-9 rad by yourdfpy's forward
  kinematics (not robokin's), one target and a batch agreeing, and the refinement being batched
  (no per-leaf Jacobians for ordinary targets).
* **One success contract** — a 4×4 target is the full pose for the 2-DOF planar arm of
  example-robot-data (``TwoDofs.urdf``) too; ``task="position"`` solves the position alone where a
  closed form can, and the 6-DOF families say ``NotApplicable`` so that dispatch can fall back.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import yourdfpy

from robokin import Chain
from robokin.ik import NotApplicable, get_solver
from tests.third_party import erd_arm, erd_package_dirs, erd_path

FIXTURES = Path(__file__).resolve().parent / "fixtures" / "industrial"
TOL = 1e-9
N = 150

# name: (file, tip, expected solver, share of q found required).
VENDOR = {
    "abb_irb4600": (FIXTURES / "abb_irb4600_like.urdf", None, "puma-type", 1.0),
    "abb_irb2400": (FIXTURES / "abb_irb2400_like.urdf", "tool0", "puma-type", 1.0),
    "kinova_gen3_6dof": (FIXTURES / "kinova_gen3_6dof_like.urdf", None, "puma-type", 0.99),
    "puma560_rounded": (FIXTURES / "puma560_rounded.urdf", None, "puma-type", 0.99),
    "kuka_kr6_rounded": (FIXTURES / "kuka_kr6_rounded.urdf", None, "puma-type", 1.0),
    "ur5_rounded": (FIXTURES / "ur5_rounded.urdf", None, "ur-type", 1.0),
}
# The rounded PUMA's targets near its folded arm (forearm back over the upper arm, wrist centre
# near axis 2) have true roots up to radians from the idealised leaves, some with more roots than
# the 8 slots: 150 poses may miss one, so its bar here is 99 %; over 3000 poses the 99.9 %
# is asserted by test_rounded_puma_near_its_folded_arm.


def _load(path: Path, tip: str | None, base: str | None = None) -> Chain:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # missing meshes of the fixtures
        return Chain.from_urdf(str(path), base, tip, package_dirs=erd_package_dirs())


def _random_q(chain: Chain, rng: np.random.Generator, count: int) -> np.ndarray:
    lo = np.maximum(chain.lower, -np.pi)
    hi = np.minimum(chain.upper, np.pi)
    return rng.uniform(lo, hi, (count, chain.dof))


def _gaps(chain: Chain, solutions: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Largest joint difference (modulo 2π) of each solution from ``q``."""
    d = solutions - q
    return np.abs((d + np.pi) % (2 * np.pi) - np.pi).max(axis=-1)


def _yourdfpy_fk(path: Path, chain: Chain, qs: np.ndarray) -> np.ndarray:
    """Tip poses by yourdfpy's scene graph (an independent forward kinematics)."""
    urdf = yourdfpy.URDF.load(
        str(path), load_meshes=False, build_collision_scene_graph=False, load_collision_meshes=False
    )
    out = np.empty((len(qs), 4, 4))
    for i, q in enumerate(qs):
        # yourdfpy leaves a joint's transform as it was when its new value is close to the old
        # one (two solutions of one target share joints to ~1e-9): move every joint away first.
        urdf.update_cfg(dict(zip(chain.joint_names, (q + 0.5).tolist(), strict=True)))
        urdf.update_cfg(dict(zip(chain.joint_names, q.tolist(), strict=True)))
        out[i] = urdf.get_transform(frame_to=chain.tip_link, frame_from=chain.base_link)
    return out


def _pose_gaps(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    dp = np.linalg.norm(a[..., :3, 3] - b[..., :3, 3], axis=-1)
    r = np.swapaxes(a[..., :3, :3], -1, -2) @ b[..., :3, :3]
    anti = np.stack(
        (r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]), -1
    )
    dw = np.arctan2(0.5 * np.linalg.norm(anti, axis=-1), 0.5 * (np.trace(r, axis1=-2, axis2=-1) - 1.0))
    return dp, dw


@pytest.fixture(params=sorted(VENDOR), scope="module")
def vendor(request: pytest.FixtureRequest) -> tuple[str, Path, Chain]:
    path, tip, _, _ = VENDOR[request.param]
    return request.param, path, _load(path, tip)


def test_rounded_vendor_files_match_approximately(vendor: tuple[str, Path, Chain]) -> None:
    name, _, chain = vendor
    solver = get_solver(chain.analytic_solver).for_chain(chain)
    assert solver.name == VENDOR[name][2]
    assert solver.approximate, solver.match_note
    assert solver.match_note.startswith("approximate geometry")


def test_every_solution_reaches_the_target_by_yourdfpy(vendor: tuple[str, Path, Chain]) -> None:
    name, path, chain = vendor
    rng = np.random.default_rng(abs(hash(name)) % 2**32)
    q = _random_q(chain, rng, 12)
    T = _yourdfpy_fk(path, chain, q)
    found = chain.ik_all(T)
    rows, slots = np.nonzero(found.valid)
    assert rows.size >= len(q)
    reached = _yourdfpy_fk(path, chain, found.q[rows, slots])
    dp, dw = _pose_gaps(reached, T[rows])
    assert dp.max() <= TOL, dp.max()
    assert dw.max() <= TOL, dw.max()
    np.testing.assert_allclose(found.position_error[rows, slots], dp, atol=1e-12)


def test_completeness_on_approximate_geometry(vendor: tuple[str, Path, Chain]) -> None:
    name, _, chain = vendor
    rng = np.random.default_rng(5)
    q = _random_q(chain, rng, N)
    found = chain.ik_all(chain.fk(q))
    gaps = np.where(found.valid, _gaps(chain, np.nan_to_num(found.q, nan=1e9), q[:, None]), np.inf)
    share = float(np.mean(gaps.min(axis=1) <= TOL))
    assert share >= VENDOR[name][3], share
    assert found.refined[found.valid].all()


def test_one_target_and_a_batch_agree(vendor: tuple[str, Path, Chain]) -> None:
    _, _, chain = vendor
    solver = get_solver(chain.analytic_solver).for_chain(chain)
    q = _random_q(chain, np.random.default_rng(8), 20)
    T = chain.fk(q)
    batch = solver.solve_all_batch(T)
    for i in range(len(q)):
        single = solver.solve_all(T[i])
        rows = batch.q[i][batch.valid[i]]
        assert len(single) == len(rows)
        for row in single.q:
            assert _gaps(chain, rows, row).min() <= 1e-12


def test_refinement_is_batched_not_per_leaf(
    vendor: tuple[str, Path, Chain], monkeypatch: pytest.MonkeyPatch
) -> None:
    # Issue 12: the refinement used to run Newton–Raphson leaf by leaf through Chain.fk and
    # Chain.jacobian (4–100 ms per pose). Now every leaf of every pose is stepped together on
    # stacked Jacobians; only a leaf that does not converge goes one by one.
    _, _, chain = vendor
    solver = get_solver(chain.analytic_solver).for_chain(chain)
    T = chain.fk(_random_q(chain, np.random.default_rng(13), 6))
    calls = {"jacobian": 0}
    original = Chain.jacobian

    def counting(self: Chain, *args: object, **kwargs: object) -> np.ndarray:
        calls["jacobian"] += 1
        return original(self, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(Chain, "jacobian", counting)
    found = solver.solve_all_batch(T)
    assert found.valid.sum() >= 6 * 4
    assert calls["jacobian"] == 0
    for t in T:
        solver.solve_all(t)
    assert calls["jacobian"] == 0


def test_rounded_quarter_turn_of_the_abb_4600_is_what_makes_it_approximate() -> None:
    path = VENDOR["abb_irb4600"][0]
    text = path.read_text()
    assert 'rpy="0 1.57076 0"' in text
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the missing base mesh
        exact = Chain.from_urdf(text.replace('rpy="0 1.57076 0"', f'rpy="0 {math.pi / 2!r} 0"'))
    solver = get_solver(exact.analytic_solver).for_chain(exact)
    assert not solver.approximate, solver.match_note
    # The same targets give the same solutions on both (the rounding moves the tip by < 5 um).
    approx = _load(path, None)
    q = _random_q(exact, np.random.default_rng(3), 10)
    T = exact.fk(q)
    a, e = approx.ik_all(T), exact.ik_all(T)
    assert (a.valid.sum(axis=1) == e.valid.sum(axis=1)).all()


@pytest.mark.parametrize("name", ["ur3", "ur5", "ur10"])
def test_example_robot_data_ur_arms(name: str) -> None:
    arm = erd_arm(name)
    path = erd_path(arm.urdf)
    chain = _load(path, arm.tip, arm.base)
    assert chain.analytic_solver == "ur-type"
    q = _random_q(chain, np.random.default_rng(2), 60)
    T = _yourdfpy_fk(path, chain, q[:8])
    np.testing.assert_allclose(chain.fk(q[:8]), T, atol=1e-10)
    found = chain.ik_all(chain.fk(q))
    gaps = np.where(found.valid, _gaps(chain, np.nan_to_num(found.q, nan=1e9), q[:, None]), np.inf)
    assert (gaps.min(axis=1) <= TOL).all()


# Humanoid legs of example-robot-data: a spherical hip, then hip pitch, knee and ankle pitch
# parallel and the ankle roll; the iCub's pitch axes are parallel only to 3.7e-6 rad.
LEGS = {
    "talos": ("talos_data/robots/talos_reduced.urdf", "base_link", "left_sole_link", False),
    "romeo": ("romeo_description/urdf/romeo.urdf", None, "l_sole", False),
    "simple_humanoid": ("simple_humanoid_description/urdf/simple_humanoid.urdf", None, "l_ankle", False),
    "icub": ("icub_description/robots/icub_reduced.urdf", None, "l_sole", True),
}


@pytest.mark.parametrize("name", sorted(LEGS))
def test_humanoid_legs_get_every_solution_through_auto(name: str) -> None:
    relative, base, tip, approximate = LEGS[name]
    path = erd_path(relative)
    chain = _load(path, tip, base)
    # ik: the closed form on exact geometry; on approximate geometry the numerical default,
    # faster than the refinement for one solution.
    assert chain.analytic_solver == (None if approximate else "spherical-shoulder")
    report = {m.name: m for m in chain.solver_report()}
    assert report["spherical-shoulder"].matched
    assert ("every solution" in report["spherical-shoulder"].reason) == approximate
    assert ("approximate" in report["spherical-shoulder"].reason) == approximate
    q = _random_q(chain, np.random.default_rng(3), 400)
    T = _yourdfpy_fk(path, chain, q[:8])
    np.testing.assert_allclose(chain.fk(q[:8]), T, atol=1e-10)
    found = chain.ik_all(chain.fk(q))
    assert found.solver == "spherical-shoulder"
    gaps = np.where(found.valid, _gaps(chain, np.nan_to_num(found.q, nan=1e9), q[:, None]), np.inf)
    missed = np.flatnonzero(gaps.min(axis=1) > TOL)
    if approximate:  # ~1 in 1000 draws lands within ~1e-5 of a singularity (a stretched knee,
        # the hip's axes 1 and 3 aligned), where the refined roots may merge: only there
        sigma = np.linalg.svd(chain.jacobian(q[missed], frame="space"), compute_uv=False)
        assert np.all(sigma[:, -1] < 1e-4 * sigma[:, 0]), q[missed]
        assert len(missed) <= 2
    else:
        assert len(missed) == 0, q[missed]
    assert np.all(found.position_error[found.valid] <= TOL)
    assert np.all(found.orientation_error[found.valid] <= TOL)
    one = chain.ik_all(T[0])
    assert one.solver == "spherical-shoulder"
    assert len(one) == found.valid[0].sum()
    # Every solution reaches the target by yourdfpy's own transforms.
    dp, dw = _pose_gaps(_yourdfpy_fk(path, chain, one.q), np.broadcast_to(T[0], (len(one), 4, 4)))
    assert dp.max() <= 1e-9
    assert dw.max() <= 1e-9
    answer = chain.ik(T[0], q0=q[0] + 0.01)
    assert answer.solver == ("robust" if approximate else "spherical-shoulder")
    assert answer.success
    if not approximate:  # the nearest branch: the drawn configuration itself
        assert _gaps(chain, answer.q, q[0]) <= TOL


def test_a_search_is_used_for_every_solution_only_where_it_proves_complete() -> None:
    # Alex's shoulder chain (axes 1 and 2 meeting, nothing else): the 1-D search, complete.
    path = erd_path("alex_description/urdf/alex_nub_hands.urdf")
    chain = _load(path, "LeftShoulderYawIMULink")
    report = {m.name: m for m in chain.solver_report()}
    assert report["search-shoulder-pair"].matched
    assert "every solution" in report["search-shoulder-pair"].reason
    q = _random_q(chain, np.random.default_rng(4), 200)
    found = chain.ik_all(chain.fk(q))
    assert found.solver == "search-shoulder-pair"
    gaps = np.where(found.valid, _gaps(chain, np.nan_to_num(found.q, nan=1e9), q[:, None]), np.inf)
    assert (gaps.min(axis=1) <= TOL).all()
    one = chain.ik_all(chain.fk(q[0]))
    assert one.solver == "search-shoulder-pair"
    dp, dw = _pose_gaps(_yourdfpy_fk(path, chain, one.q), np.broadcast_to(chain.fk(q[0]), (len(one), 4, 4)))
    assert dp.max() <= 1e-9
    assert dw.max() <= 1e-9
    assert chain.ik(chain.fk(q[0])).solver == "robust"
    # The iCub's torso-to-head chain matches the other search, which misses roots there: auto
    # keeps the numerical solver and the report says why.
    icub = _load(erd_path("icub_description/robots/icub.urdf"), "imu_frame", "root_link")
    report = {m.name: m for m in icub.solver_report()}
    assert not report["search-wrist-pair"].matched
    assert "not used by solver='auto'" in report["search-wrist-pair"].reason
    assert "random poses not recovered" in report["search-wrist-pair"].reason
    assert icub.ik_all(icub.fk(np.zeros(6))).solver == "robust"


# ----------------------------------------------------------------------------- one success contract


def _two_dofs() -> Chain:
    arm = erd_arm("twodof")
    return _load(erd_path(arm.urdf), arm.tip, arm.base)


def test_two_dofs_full_pose_target_with_another_orientation_is_not_a_success() -> None:
    chain = _two_dofs()
    assert chain.analytic_solver == "planar-2r"
    T = chain.fk(np.array([0.3, -0.5]))
    T[:3, :3] = np.eye(3)  # a reachable point, an orientation no branch has there
    result = chain.ik(T)
    assert not result.success
    assert result.orientation_error > 0.1
    assert result.position_error < 1e-9  # the best attempt reaches the point
    assert len(chain.ik_all(T)) == 0
    good = chain.ik(chain.fk(np.array([0.3, -0.5])))
    assert good.success
    np.testing.assert_allclose(good.q, [0.3, -0.5], atol=1e-9)


def test_two_dofs_position_task() -> None:
    chain = _two_dofs()
    T = chain.fk(np.array([0.3, -0.5]))
    T[:3, :3] = np.eye(3)
    result = chain.ik(T, solver="planar-2r", task="position")
    assert result.success
    assert result.position_error < 1e-9
    both = chain.ik_all(T, solver="planar-2r", task="position")
    assert len(both) == 2
    assert _gaps(chain, both.q, np.array([0.3, -0.5])).min() <= TOL


def test_position_task_is_refused_by_the_six_dof_families_with_not_applicable() -> None:
    # Issue 12: task="position" used to raise a garbled UnknownNameError.
    arm = erd_arm("ur5")
    chain = _load(erd_path(arm.urdf), arm.tip, arm.base)
    with pytest.raises(NotApplicable, match="task='position'"):
        get_solver("ur-type").for_chain(chain, task="position")


def test_rounded_puma_near_its_folded_arm() -> None:
    # 3000 poses hold ~40 targets whose drawn q lies far from every idealised leaf (the true
    # Jacobian there has σ_min/σ_max ~1e-3): the near-null search of the refinement finds them.
    path, tip, _, _ = VENDOR["puma560_rounded"]
    chain = _load(path, tip)
    solver = get_solver(chain.analytic_solver).for_chain(chain)
    q = _random_q(chain, np.random.default_rng(1), 3000)
    T = chain.fk(q)
    found = solver.solve_all_batch(T)
    gaps = np.where(found.valid, _gaps(chain, np.nan_to_num(found.q, nan=1e9), q[:, None]), np.inf)
    assert float(np.mean(gaps.min(axis=1) <= TOL)) >= 0.999
    rows, slots = np.nonzero(found.valid)
    dp, dw = _pose_gaps(chain.fk(found.q[rows, slots]), T[rows])
    assert max(dp.max(), dw.max()) <= TOL
    # every solution of a target listed once (the search adds roots only where they are new)
    for i in range(len(q)):
        rows_i = found.q[i][found.valid[i]]
        for k in range(1, len(rows_i)):
            assert _gaps(chain, rows_i[:k], rows_i[k]).min() > 1e-9
