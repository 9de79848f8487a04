"""Reachability maps computed in-process: closed-form references, brute force, files, placements, CLI."""

from __future__ import annotations

import json
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from robokin import Chain, InputError, OptionError, robots
from robokin.workspace import (
    TILE,
    MapFormatError,
    MissingDependencyError,
    ReachabilityMap,
    VoxelGrid,
    approach_orientations,
    capability_orientations,
    manipulability,
    reach_sphere,
    reachability_map,
    so3_grid,
)
from robokin.workspace._compute import tile_seed
from robokin.workspace._placement import best_base_placements
from robokin.workspace._view import show_map


def _two_link(l1: float = 1.0, l2: float = 0.6, limits: tuple[float, float] | None = None) -> Chain:
    """A planar 2R arm in the xy plane: axes z through (0, 0, 0) and (l1, 0, 0), tip at (l1 + l2, 0, 0)."""
    screws = [[0, 0, 1, 0, 0, 0], [0, 0, 1, 0, -l1, 0]]
    home = np.eye(4)
    home[0, 3] = l1 + l2
    if limits is None:
        return Chain.from_screws(screws, home)
    return Chain.from_screws(screws, home, lower=[-np.pi, limits[0]], upper=[np.pi, limits[1]])


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    cos = (np.trace(np.swapaxes(a, -1, -2) @ b, axis1=-2, axis2=-1) - 1.0) / 2.0
    return np.arccos(np.clip(cos, -1.0, 1.0))


@pytest.fixture(scope="module")
def ur5() -> Chain:
    return robots.load("ur5")


@pytest.fixture(scope="module")
def ur5_map(ur5: Chain) -> ReachabilityMap:
    return reachability_map(ur5, 0.2, 12, client="process", keep_solutions=True)


# ---------------------------------------------------------------------------- orientation sets


@pytest.mark.parametrize("count", [1, 7, 64, 200])
def test_so3_grid_is_rotations_spread_over_so3(count: int) -> None:
    R = so3_grid(count)
    assert R.shape == (count, 3, 3)
    np.testing.assert_allclose(R @ np.swapaxes(R, 1, 2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)
    np.testing.assert_array_equal(so3_grid(count), R)  # deterministic
    if count >= 64:
        # Covering radius against the ideal: N balls of angle r cover SO(3) only if
        # N (r − sin r) / π ≥ 1 (the Haar measure of a ball). The spiral stays within 1.6× that
        # bound, better than uniformly random sets of the same size (≈ 1.8–2×).
        from scipy.optimize import brentq
        from scipy.spatial.transform import Rotation

        ideal = brentq(lambda r: r - np.sin(r) - np.pi / count, 1e-6, np.pi)
        probes = Rotation.random(3000, random_state=3).as_matrix()
        covering = _angle(probes[:, None], R[None]).min(axis=1).max()
        assert covering < 1.6 * ideal
        random_set = Rotation.random(count, random_state=4).as_matrix()
        assert covering < _angle(probes[:, None], random_set[None]).min(axis=1).max()
        pair = _angle(R[:, None], R[None]) + np.eye(count) * 10
        assert pair.min() > 0.3 * ideal  # no two grid rotations (nearly) coincide


def test_approach_orientations_point_the_tool_axis() -> None:
    R = approach_orientations([0, 0, -2], 6)
    np.testing.assert_allclose(R[:, :3, 2], np.broadcast_to([0, 0, -1.0], (6, 3)), atol=1e-12)
    x = R[:, :3, 0]
    np.testing.assert_allclose(np.arccos(np.clip(np.sum(x[0] * x[1:], axis=1), -1, 1))[0], np.pi / 3)
    R2 = approach_orientations([1, 0, 0], 3, tool_axis=[1, 0, 0])
    np.testing.assert_allclose(R2[:, :3, 0], np.broadcast_to([1.0, 0, 0], (3, 3)), atol=1e-12)
    with pytest.raises(InputError, match="nonzero"):
        approach_orientations([0, 0, 0], 3)


def test_capability_orientations_cover_the_sphere_of_approaches() -> None:
    R = capability_orientations(50, 3)
    assert R.shape == (150, 3, 3)
    axes = R[:, :3, 2]
    np.testing.assert_allclose(np.linalg.norm(axes, axis=1), 1.0)
    np.testing.assert_allclose(axes.mean(axis=0), 0.0, atol=0.02)  # evenly spread
    np.testing.assert_allclose(axes[0::3], axes[1::3], atol=1e-12)  # rolls share the axis


# ---------------------------------------------------------------------------- grid and reach


def test_voxel_grid_from_bounds_and_locate() -> None:
    grid = VoxelGrid.from_bounds([[-1, 1], [0, 0.45], [2, 2]], 0.1)
    assert grid.shape == (20, 5, 1)
    c = grid.centers()
    assert c.shape == (100, 3)
    np.testing.assert_allclose(c[:, 2], 2.0)
    np.testing.assert_allclose(c.mean(axis=0), [0.0, 0.225, 2.0], atol=1e-12)
    flat, inside = grid.locate(c + 0.049)
    np.testing.assert_array_equal(flat, np.arange(100))
    assert inside.all()
    _, inside = grid.locate(np.array([[5.0, 0, 2]]))
    assert not inside.any()
    with pytest.raises(InputError, match="min <= max"):
        VoxelGrid.from_bounds([[1, 0], [0, 1], [0, 1]], 0.1)
    with pytest.raises(InputError, match="resolution"):
        VoxelGrid.from_bounds([[0, 1], [0, 1], [0, 1]], 0.0)


@pytest.mark.parametrize("name", robots.names())
def test_reach_sphere_holds_every_reachable_position(name: str) -> None:
    chain = robots.load(name)
    centre, radius = reach_sphere(chain)
    rng = np.random.default_rng(11)
    lo = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
    hi = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
    q = rng.uniform(lo, hi, (4000, chain.dof))
    distance = np.linalg.norm(chain.fk(q)[:, :3, 3] - centre, axis=1)
    assert distance.max() <= radius + 1e-9
    # and the bound is not loose for all-revolute arms: some configuration comes close to it
    if all(t.value == "revolute" for t in chain.joint_types):
        assert distance.max() > 0.85 * radius


# ---------------------------------------------------------------------------- closed-form reference


@pytest.mark.parametrize("limits", [None, (0.0, np.pi)])
def test_planar_2r_map_is_the_annulus(limits: tuple[float, float] | None) -> None:
    l1, l2 = 1.0, 0.6
    chain = _two_link(l1, l2, limits)
    rmap = reachability_map(
        chain,
        0.05,
        4,
        bounds=[[-1.8, 1.8], [-1.8, 1.8], [0.0, 0.0]],
        solver_options={"task": "position"},
        client="process",
    )
    assert rmap.shape == (72, 72, 1)
    r = np.linalg.norm(rmap.centers[:, :2], axis=1)
    index = rmap.index.reshape(-1)
    inside = (r > abs(l1 - l2) + 1e-9) & (r < l1 + l2 - 1e-9)
    outside = (r > l1 + l2 + 1e-9) | (r < abs(l1 - l2) - 1e-9)
    assert inside.sum() > 1000
    assert outside.sum() > 1000
    np.testing.assert_array_equal(index[inside], 1.0)
    np.testing.assert_array_equal(index[outside], 0.0)
    # Voxels cut by the boundary circles hold both kinds of points: their index_at is between.
    edge = np.abs(r - (l1 + l2)) < 0.5 * rmap.resolution
    probes = rmap.centers[edge] + np.array([0.02, 0.02, 0.0])
    assert np.all((rmap.index_at(probes) >= 0) & (rmap.index_at(probes) <= 1))
    # Manipulability √det(JᵀJ) of the 6 × 2 Jacobian in closed form, with r² = l1² + l2² + 2 l1 l2 cos θ2:
    # in link 1's axes the columns are ω = (0, 0, 1) and v = ẑ × (tip − axis point), i.e.
    # (−l2 s2, l1 + l2 c2) and (−l2 s2, l2 c2).
    c2 = (r[inside] ** 2 - l1**2 - l2**2) / (2 * l1 * l2)
    s2 = np.sqrt(np.clip(1 - c2**2, 0, None))
    a = 1 + (l2 * s2) ** 2 + (l1 + l2 * c2) ** 2
    b = 1 + (l2 * s2) ** 2 + (l1 + l2 * c2) * l2 * c2
    d = 1 + l2**2
    want = np.sqrt(a * d - b * b)
    got = rmap.manipulability.reshape(-1)[inside]
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6)


def test_default_bounds_put_a_voxel_on_the_reach_centre(ur5: Chain) -> None:
    centre, radius = reach_sphere(ur5)
    rmap = reachability_map(ur5, 0.3, 2, client="process")
    assert all(n % 2 == 1 for n in rmap.shape)
    np.testing.assert_allclose(rmap.centers[rmap.grid.count // 2], centre, atol=1e-12)
    lo = np.asarray(rmap.grid.lower)
    assert np.all(lo <= centre - radius + 0.5 * rmap.resolution + 1e-12)


# ---------------------------------------------------------------------------- brute force


def test_ur5_map_equals_direct_ik_calls(ur5: Chain, ur5_map: ReachabilityMap) -> None:
    rmap = ur5_map
    assert rmap.info["solver"] == "ur-type"
    centers, R = rmap.centers, rmap.rotations
    rng = np.random.default_rng(5)
    voxels = rng.choice(rmap.grid.count, 150, replace=False)
    voxels = np.concatenate([voxels, np.flatnonzero(rmap.reached.any(axis=1))[:60]])
    checked = 0
    for v in voxels:
        for m in range(R.shape[0]):
            T = np.eye(4)
            T[:3, :3], T[:3, 3] = R[m], centers[v]
            sols = ur5.ik_all(T)
            ok = np.asarray(sols.within_limits, bool)
            assert rmap.reached[v, m] == ok.any(), (v, m)
            if ok.any():
                best = float(np.max(ur5.manipulability(sols.q[ok], frame="body")))
                assert rmap.orientation_manipulability[v, m] == pytest.approx(best, rel=1e-5)
                q = rmap.solutions[v, m]
                np.testing.assert_allclose(ur5.fk(q), T, atol=1e-6)
                checked += 1
            else:
                assert rmap.orientation_manipulability[v, m] == 0.0
                assert np.isnan(rmap.solutions[v, m]).all()
    assert checked > 50
    # index is the fraction reached
    np.testing.assert_array_equal(rmap.index.reshape(-1), rmap.reached.mean(axis=1))


def test_manipulability_matches_the_chain_measure(ur5: Chain) -> None:
    q = np.random.default_rng(2).uniform(-3, 3, (50, 6))
    np.testing.assert_allclose(manipulability(ur5, q), ur5.manipulability(q), rtol=1e-10)


def _mimic_arm() -> Chain:
    return Chain.from_urdf(Path(__file__).parent / "fixtures" / "collision" / "mimic_arm.urdf")


def _numpy_manipulability(chain: Chain, q: np.ndarray) -> np.ndarray:
    """The definition: the product of the min(6, n) singular values of J in world axes.

    (|det J| for n = 6, √det(J Jᵀ) for n > 6, √det(JᵀJ) for n < 6.)
    """
    sigma = np.linalg.svd(chain.jacobian(q, frame="world"), compute_uv=False)
    return np.prod(sigma, axis=-1)


@pytest.mark.parametrize("name", ["ur5", "panda", "planar2r", "planar3r", "two_link", "mimic_arm"])
def test_manipulability_kernel_matches_the_numpy_definition(name: str) -> None:
    """Every branch of the kernel: n = 6, n > 6, n < 6, mimic joints, a fixed tool frame."""
    chain = {"two_link": _two_link, "mimic_arm": _mimic_arm}.get(name, lambda: robots.load(name))()
    rng = np.random.default_rng(11)
    q = rng.uniform(-3, 3, (300, chain.dof))
    q[:5] = 0.0  # singular at home for several of them (folded or stretched)
    want = _numpy_manipulability(chain, q)
    got = manipulability(chain, q)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-14 * max(1.0, float(want.max())))
    assert (got >= 0).all()
    # Where the arm is not singular, the Gram-determinant form agrees too (there it squares
    # the rounding of an exact 0 into ~1e-8, which the kernel's QR form avoids).
    jac = chain.jacobian(q[5:], frame="world")
    n = chain.dof
    gram = jac @ np.swapaxes(jac, -1, -2) if n > 6 else np.swapaxes(jac, -1, -2) @ jac
    via_gram = np.abs(np.linalg.det(jac)) if n == 6 else np.sqrt(np.maximum(np.linalg.det(gram), 0.0))
    np.testing.assert_allclose(got[5:], via_gram, rtol=1e-9)
    assert manipulability(chain, q[:0]).shape == (0,)


def test_manipulability_rejects_bad_joint_arrays(ur5: Chain) -> None:
    from robokin import NonFiniteError, ShapeError

    with pytest.raises(ShapeError, match=r"\(N, 6\)"):
        manipulability(ur5, np.zeros(6))
    with pytest.raises(ShapeError):
        manipulability(ur5, np.zeros((3, 5)))
    with pytest.raises(NonFiniteError):
        manipulability(ur5, np.full((2, 6), np.nan))


def test_equally_manipulable_branches_go_to_the_lowest_slot(ur5: Chain) -> None:
    """Branches whose w ties to rounding (wrist flips): the first, whatever the rounding says."""
    from robokin.ik._dispatch import resolve_solver
    from robokin.workspace import BRANCH_TIE_RTOL
    from robokin.workspace._compute import _tip_constants, _workspace_kernels

    rng = np.random.default_rng(8)
    batch = resolve_solver(ur5, "auto", {}).solve_all_batch(ur5.fk(rng.uniform(-3, 3, (300, 6))))
    ok = np.array(batch.valid & batch.within_limits)
    q = np.ascontiguousarray(batch.q)
    w = np.zeros(ok.shape)
    w[ok] = manipulability(ur5, q[ok])
    for order in (slice(None), slice(None, None, -1)):  # the slots as given, and reversed
        qo, oko, wo = np.ascontiguousarray(q[:, order]), np.ascontiguousarray(ok[:, order]), w[:, order]
        found, best, chosen = np.empty(300, dtype=bool), np.empty(300), np.empty((300, 6))
        _workspace_kernels().best_branches(
            *_tip_constants(ur5), qo, oko, True, BRANCH_TIE_RTOL, found, best, chosen
        )
        top = wo.max(axis=1)
        tied = np.where(oko, wo >= top[:, None] / (1.0 + BRANCH_TIE_RTOL), False)
        first = np.argmax(tied, axis=1)
        rows = np.arange(300)
        np.testing.assert_array_equal(chosen[found], qo[rows, first][found])
        exact = np.where(oko, wo == top[:, None], False).sum(axis=1)
        near = tied.sum(axis=1)
        assert (near > exact).any()  # some ties are broken by rounding alone: the rule matters
        assert (near >= 2).sum() > 100  # UR5 branches pair up in manipulability


def _numpy_best(chain: Chain, q: np.ndarray, ok: np.ndarray, score: bool) -> tuple[np.ndarray, ...]:
    """The choice among branches as numpy defines it: argmax of w, −1 where not admissible."""
    count = q.shape[0]
    rows, slots = np.nonzero(ok)
    w_all = np.full(ok.shape, -1.0)
    w_all[rows, slots] = _numpy_manipulability(chain, q[rows, slots]) if score else 0.0
    best = np.argmax(w_all, axis=1)
    pick = np.arange(count)
    found = ok.any(axis=1)
    w = np.where(found, w_all[pick, best], 0.0)
    chosen = np.where(found[:, None], q[pick, best], np.nan)
    return found, w, chosen


@pytest.mark.parametrize("score", [True, False])
@pytest.mark.parametrize("name", ["ur5", "panda", "mimic_arm"])
def test_best_branch_kernel_matches_the_numpy_definition(name: str, score: bool) -> None:
    from robokin.workspace._compute import _tip_constants, _workspace_kernels

    chain = _mimic_arm() if name == "mimic_arm" else robots.load(name)
    rng = np.random.default_rng(3)
    q = rng.uniform(-3, 3, (400, 8, chain.dof))
    ok = rng.random((400, 8)) < 0.4
    ok[:20] = False  # targets without any admissible branch
    q[~ok] = np.nan  # as the solvers leave them
    found = np.empty(400, dtype=bool)
    w = np.empty(400)
    chosen = np.empty((400, chain.dof))
    _workspace_kernels().best_branches(*_tip_constants(chain), q, ok, score, 1e-9, found, w, chosen)
    want_found, want_w, want_q = _numpy_best(chain, q, ok, score)
    np.testing.assert_array_equal(found, want_found)
    assert not found[:20].any()
    assert found[20:].sum() > 300
    np.testing.assert_allclose(w, want_w, rtol=1e-12, atol=1e-14 * max(1.0, float(want_w.max())))
    np.testing.assert_array_equal(chosen, want_q)
    if not score:
        assert not w.any()


def _kernel_sample() -> list[list[object]]:
    """Manipulability and branch choices of a Panda sample, as JSON-able lists."""
    from robokin.workspace._compute import _tip_constants, _workspace_kernels

    chain = robots.load("panda")
    rng = np.random.default_rng(4)
    q = rng.uniform(-2, 2, (40, 3, 7))
    ok = rng.random((40, 3)) < 0.5
    found, w, chosen = np.empty(40, dtype=bool), np.empty(40), np.empty((40, 7))
    _workspace_kernels().best_branches(*_tip_constants(chain), q, ok, True, 1e-9, found, w, chosen)
    return [manipulability(chain, q[:, 0]).tolist(), found.tolist(), w.tolist(), chosen.tolist()]


def test_workspace_kernels_run_uncompiled_with_the_same_results() -> None:
    """The kernels are the one source: run as plain Python (NUMBA_DISABLE_JIT=1) they agree to 1e-12."""
    import os
    import subprocess

    script = (
        "import json, sys; sys.path.insert(0, 'tests'); import test_workspace as t; "
        "print(json.dumps(t._kernel_sample()))"
    )
    root = Path(__file__).resolve().parent.parent
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    done = subprocess.run(
        [sys.executable, "-c", script], env=env, cwd=root, capture_output=True, text=True, check=True
    )
    plain = json.loads(done.stdout.strip().splitlines()[-1])
    compiled = _kernel_sample()
    np.testing.assert_allclose(plain[0], compiled[0], rtol=1e-12, atol=0)
    assert plain[1] == compiled[1]
    np.testing.assert_allclose(plain[2], compiled[2], rtol=1e-12, atol=0)
    chosen_plain = np.array(plain[3], dtype=float)  # JSON turns NaN into NaN: none is lost
    np.testing.assert_allclose(chosen_plain, np.array(compiled[3], dtype=float), rtol=0, atol=1e-12)


class _FirstJointPositive:
    """A stand-in collision checker: every configuration with q1 > 0 'collides'."""

    calls = 0

    def in_collision(self, q: np.ndarray) -> np.ndarray:
        assert q.ndim == 2
        return q[:, 0] > 0.0


def test_collision_filter_drops_colliding_solutions(ur5: Chain) -> None:
    bounds = [[0.1, 0.7], [-0.6, 0.6], [0.0, 0.4]]
    free = reachability_map(ur5, 0.2, 6, bounds=bounds, client="process", keep_solutions=True)
    hit = reachability_map(
        ur5, 0.2, 6, bounds=bounds, client="process", collision=_FirstJointPositive(), keep_solutions=True
    )
    assert hit.reached.sum() < free.reached.sum()
    assert not (hit.reached & ~free.reached).any()
    for v, m in zip(*np.nonzero(free.reached), strict=True):
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = free.rotations[m], free.centers[v]
        sols = ur5.ik_all(T)
        allowed = np.asarray(sols.within_limits, bool) & (sols.q[:, 0] <= 0.0)
        assert hit.reached[v, m] == allowed.any()
    assert np.all(hit.solutions[hit.reached][:, 0] <= 0.0)


def test_numerical_maps_never_claim_false_reaches() -> None:
    panda = robots.load("panda")
    bounds = [[0.3, 0.6], [-0.15, 0.15], [0.3, 0.6]]
    rmap = reachability_map(panda, 0.15, 4, bounds=bounds, client="process", keep_solutions=True)
    assert rmap.info["solver"] == "robust"
    assert rmap.reached.mean() > 0.5
    for v, m in zip(*np.nonzero(rmap.reached), strict=True):
        q = rmap.solutions[v, m]
        assert np.all((q >= panda.lower - 1e-9) & (q <= panda.upper + 1e-9))
        T = panda.fk(q)
        np.testing.assert_allclose(T[:3, 3], rmap.centers[v], atol=1e-5)
        assert _angle(T[:3, :3], rmap.rotations[m]) < 1e-5


# ---------------------------------------------------------------------------- determinism


def test_map_does_not_depend_on_chunk_size(ur5: Chain) -> None:
    maps = [reachability_map(ur5, 0.25, 8, client="process", chunk=c) for c in (1, 40, 10_000)]
    for other in maps[1:]:
        np.testing.assert_array_equal(other.reached, maps[0].reached)
        np.testing.assert_array_equal(other.orientation_manipulability, maps[0].orientation_manipulability)
    assert maps[0].info["chunk_voxels"] == TILE


def test_default_chunks_share_a_small_map_among_workers() -> None:
    from robokin.workspace import MIN_CHUNKS_PER_WORKER, TARGETS_PER_CHUNK
    from robokin.workspace._run import _chunk_voxels

    full = TARGETS_PER_CHUNK // 64  # voxels of a default chunk with 64 orientations
    assert _chunk_voxels(None, 64, 1600, 0) == TILE * -(-full // TILE)  # in-process: no cap
    # A large map on a cluster: chunks four times the in-process default (fewer round trips).
    assert _chunk_voxels(None, 64, 10**6, 2) == TILE * -(-4 * full // TILE)
    small = _chunk_voxels(None, 64, 1600, 2)
    assert small % TILE == 0
    assert small < full
    assert -(-1600 // small) >= MIN_CHUNKS_PER_WORKER * 2 - 1  # rounded up to whole tiles
    assert _chunk_voxels(None, 64, 5, 2) == TILE
    assert _chunk_voxels(20, 64, 1600, 2) == 2 * TILE  # a given chunk is only rounded to tiles


def test_numerical_map_is_seeded_per_tile_not_per_chunk() -> None:
    panda = robots.load("panda")
    bounds = [[0.2, 0.8], [-0.3, 0.3], [0.2, 0.5]]
    a = reachability_map(panda, 0.15, 3, bounds=bounds, client="process", chunk=16, keep_solutions=True)
    b = reachability_map(panda, 0.15, 3, bounds=bounds, client="process", chunk=64, keep_solutions=True)
    np.testing.assert_array_equal(a.reached, b.reached)
    np.testing.assert_array_equal(a.solutions, b.solutions)
    c = reachability_map(panda, 0.15, 3, bounds=bounds, client="process", seed=7, keep_solutions=True)
    assert not np.array_equal(np.nan_to_num(a.solutions), np.nan_to_num(c.solutions))
    assert tile_seed(0, 1) != tile_seed(0, 2) != tile_seed(1, 1)


def test_progress_callback_sees_every_chunk(ur5: Chain) -> None:
    seen: list[tuple[int, int]] = []
    rmap = reachability_map(
        ur5, 0.3, 2, client="process", chunk=16, progress=lambda d, t: seen.append((d, t))
    )
    total = rmap.info["chunks"]
    assert seen == [(i + 1, total) for i in range(total)]


# ---------------------------------------------------------------------------- files and queries


def test_save_load_round_trip(tmp_path: Path, ur5_map: ReachabilityMap) -> None:
    path = ur5_map.save(tmp_path / "ur5.map")  # no suffix is added
    assert path == tmp_path / "ur5.map"
    assert path.exists()
    back = ReachabilityMap.load(path)
    assert back.grid == ur5_map.grid
    np.testing.assert_array_equal(back.rotations, ur5_map.rotations)
    np.testing.assert_array_equal(back.reached, ur5_map.reached)
    np.testing.assert_array_equal(back.orientation_manipulability, ur5_map.orientation_manipulability)
    np.testing.assert_array_equal(back.solutions, ur5_map.solutions)
    assert back.info == json.loads(json.dumps(ur5_map.info))
    # readable by numpy alone, without pickles
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["metadata"]))
    assert meta["format"] == "robokin.reachability_map"
    assert meta["version"] == 1


def test_save_without_solutions_and_bad_files(tmp_path: Path, ur5: Chain) -> None:
    rmap = reachability_map(ur5, 0.4, 3, client="process")
    back = ReachabilityMap.load(rmap.save(tmp_path / "m.npz"))
    assert back.solutions is None
    np.testing.assert_array_equal(back.reached, rmap.reached)
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(MapFormatError, match="not a reachability map"):
        ReachabilityMap.load(tmp_path / "junk.npz")
    np.savez(tmp_path / "other.npz", a=np.zeros(3))
    with pytest.raises(MapFormatError, match="no robokin map metadata"):
        ReachabilityMap.load(tmp_path / "other.npz")
    # a future version is refused with the versions named
    src = tmp_path / "m.npz"
    with np.load(src) as data:
        arrays = {k: data[k] for k in data.files}
    meta = json.loads(str(arrays["metadata"]))
    meta["version"] = 99
    arrays["metadata"] = np.array(json.dumps(meta))
    np.savez(tmp_path / "v99.npz", **arrays)
    with pytest.raises(MapFormatError, match="version 99"):
        ReachabilityMap.load(tmp_path / "v99.npz")
    assert zipfile.is_zipfile(src)


def test_index_at_and_lookup(ur5_map: ReachabilityMap) -> None:
    rmap = ur5_map
    c = rmap.centers
    np.testing.assert_array_equal(rmap.index_at(c), rmap.reached.mean(axis=1))
    np.testing.assert_array_equal(
        rmap.index_at(c.reshape(-1, 1, 3) + 0.09).reshape(-1), rmap.reached.mean(axis=1)
    )
    assert rmap.index_at([0.0, 0.0, 0.1]).shape == ()
    assert np.isnan(rmap.index_at([10.0, 0, 0]))
    assert np.isnan(rmap.manipulability_at([[10.0, 0, 0]])).all()
    v, m = np.argwhere(rmap.reached)[0]
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = rmap.rotations[m], c[v] + 0.05
    ok, w, inside = rmap.lookup(T)
    assert ok
    assert inside
    assert w == pytest.approx(float(rmap.orientation_manipulability[v, m]))
    assert not rmap.centers.flags.writeable or rmap.reached.flags.writeable is False
    with pytest.raises(ValueError, match="read-only"):
        rmap.reached[0, 0] = True


def test_plot_slice_writes_png(
    tmp_path: Path, ur5_map: ReachabilityMap, monkeypatch: pytest.MonkeyPatch
) -> None:
    pytest.importorskip("matplotlib")
    fig = ur5_map.plot_slice(tmp_path / "z.png")
    assert (tmp_path / "z.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert fig.axes
    ur5_map.plot_slice(tmp_path / "x.png", axis="x", value=0.0, quantity="manipulability")
    with pytest.raises(OptionError):
        ur5_map.plot_slice(axis="w")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="outside"):
        ur5_map.plot_slice(axis="z", value=50.0)
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    with pytest.raises(MissingDependencyError, match="matplotlib"):
        ur5_map.plot_slice()


class _RecordingViewer:
    def __init__(self) -> None:
        self.calls: list[tuple] = []

    def show_voxels(self, name, centers, size, values, *, colormap, title, opacity):  # type: ignore[no-untyped-def]
        self.calls.append((name, np.asarray(centers), size, np.asarray(values), colormap, title, opacity))


def test_show_map_sends_reachable_voxels(ur5_map: ReachabilityMap) -> None:
    viewer = _RecordingViewer()
    drawn = show_map(viewer, ur5_map)
    _name, centers, size, values, *_ = viewer.calls[0]
    keep = ur5_map.reached.any(axis=1)
    assert drawn == keep.sum() == len(centers)
    np.testing.assert_allclose(centers, ur5_map.centers[keep])
    np.testing.assert_allclose(values, ur5_map.reached.mean(axis=1)[keep])
    assert size == ur5_map.resolution
    show_map(viewer, ur5_map, quantity="manipulability", minimum=0.5)
    assert viewer.calls[1][3].max() == pytest.approx(1.0)
    with pytest.raises(InputError, match="show_voxels"):
        show_map(object(), ur5_map)


@pytest.mark.viz
def test_show_map_in_the_real_viewer(ur5: Chain, ur5_map: ReachabilityMap) -> None:
    viz = pytest.importorskip("robokin.viz")
    if not hasattr(viz.Viewer, "show_voxels"):
        pytest.skip("Viewer.show_voxels has not landed")
    with viz.Viewer(ur5, serve=False) as viewer:
        assert show_map(viewer, ur5_map) == int(ur5_map.reached.any(axis=1).sum())


# ---------------------------------------------------------------------------- inverse reachability


def _yaw_pose(x: float, y: float, yaw: float) -> np.ndarray:
    T = np.eye(4)
    c, s = np.cos(yaw), np.sin(yaw)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = x, y
    return T


def test_best_base_placements_finds_the_true_base(ur5_map: ReachabilityMap) -> None:
    rmap = ur5_map
    rng = np.random.default_rng(8)
    entries = np.argwhere(rmap.reached)
    pick = entries[rng.choice(len(entries), 12, replace=False)]
    local = np.tile(np.eye(4), (12, 1, 1))
    local[:, :3, :3] = rmap.rotations[pick[:, 1]]
    local[:, :3, 3] = rmap.centers[pick[:, 0]]
    true_base = _yaw_pose(2 * rmap.resolution, -3 * rmap.resolution, 2 * np.pi * 3 / 16)
    tasks = true_base @ local
    best = best_base_placements(rmap, tasks, k=3)
    assert len(best) == 3
    assert best[0].fraction == 1.0
    assert best[0].fraction >= best[1].fraction >= best[2].fraction
    # the true base is among the candidates and scores 1; the best one is at least as good
    scored = best_base_placements(rmap, tasks, k=2, candidates=[true_base, _yaw_pose(5.0, 5.0, 0.0)])
    np.testing.assert_allclose(scored[0].T_world_base, true_base)
    assert scored[0].fraction == 1.0
    assert scored[1].fraction == 0.0
    assert scored[0].reached.all()
    assert not scored[1].reached.any()
    assert scored[0].manipulability == pytest.approx(
        float(rmap.orientation_manipulability[pick[:, 0], pick[:, 1]].mean()), rel=1e-6
    )
    with pytest.raises(InputError):
        best_base_placements(rmap, tasks, k=0)


# ---------------------------------------------------------------------------- bad input


def test_bad_arguments_raise_clear_errors(ur5: Chain, monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(InputError, match="resolution"):
        reachability_map(ur5, -0.1, 4, client="process")
    with pytest.raises(InputError, match="orientations"):
        reachability_map(ur5, 0.1, 0, client="process")
    with pytest.raises(OptionError, match="client"):
        reachability_map(ur5, 0.5, 2, client="cloud")
    with pytest.raises(InputError, match="in_collision"):
        reachability_map(ur5, 0.5, 2, client="process", collision=object())
    with pytest.raises(InputError, match="seed"):
        reachability_map(ur5, 0.5, 2, client="process", seed=-1)
    with pytest.raises(InputError, match="chunk"):
        reachability_map(ur5, 0.5, 2, client="process", chunk=0)
    with pytest.raises(InputError, match="Chain"):
        reachability_map("ur5", 0.5, 2)  # type: ignore[arg-type]
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(MissingDependencyError, match=r"robokin\[scale\]"):
        reachability_map(ur5, 0.5, 2, client="local")
    # without Dask the default runs in-process, with the same answer
    rmap = reachability_map(ur5, 0.5, 2)
    assert rmap.info["executor"] == "process"


def test_inputs_are_not_modified(ur5: Chain) -> None:
    R = so3_grid(3)
    bounds = np.array([[0.0, 0.4], [0.0, 0.4], [0.0, 0.4]])
    R0, b0 = R.copy(), bounds.copy()
    reachability_map(ur5, 0.2, R, bounds=bounds, client="process")
    np.testing.assert_array_equal(R, R0)
    np.testing.assert_array_equal(bounds, b0)


# ---------------------------------------------------------------------------- CLI


def _reach(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    from robokin.cli import main

    try:
        status = main(["reach", *argv])
    except SystemExit as exc:  # argparse's usage errors
        status = int(exc.code or 0)
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_cli_reach_end_to_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("matplotlib", reason="--png plots need matplotlib")
    status, text, _ = _reach(
        ["ur5", "--resolution", "0.3", "--orientations", "4", "--workers", "0", "--out",
         str(tmp_path / "map.npz"), "--png", str(tmp_path / "z.png"), "--no-progress"], capsys
    )  # fmt: skip
    assert status == 0
    assert "wrote" in text
    assert "ur-type" in text
    rmap = ReachabilityMap.load(tmp_path / "map.npz")
    same = reachability_map(robots.load("ur5"), 0.3, 4, client="process")
    np.testing.assert_array_equal(rmap.reached, same.reached)
    assert (tmp_path / "z.png").exists()


def test_cli_reach_urdf_path_and_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    urdf = robots.path("planar2r")
    status, _, _ = _reach(
        [str(urdf), "--resolution", "0.5", "--orientations", "2", "--workers", "0",
         "--bounds", "-2", "2", "-2", "2", "0", "0", "--out", str(tmp_path / "p.npz")], capsys
    )  # fmt: skip
    assert status == 0
    assert ReachabilityMap.load(tmp_path / "p.npz").shape == (8, 8, 1)
    status, _, err = _reach(["no-such-robot", "--workers", "0"], capsys)
    assert status == 2
    assert "robokin reach: error:" in err
    assert "robot" in err
    status, _, err = _reach(["ur5", "--resolution", "-1"], capsys)
    assert status == 2
    assert "must be positive" in err


def test_view_shows_a_saved_map(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("meshcat", reason="robokin view needs the viz extra")
    from robokin.cli import main

    reachability_map(
        robots.load("planar2r"), 0.5, 2, bounds=[(-2, 2), (-2, 2), (0, 0)], client="process"
    ).save(tmp_path / "p.npz")
    html = tmp_path / "view.html"
    assert main(["view", "planar2r", "--reach", str(tmp_path / "p.npz"), "--html", str(html)]) == 0
    plain = tmp_path / "plain.html"
    assert main(["view", "planar2r", "--html", str(plain)]) == 0
    assert html.stat().st_size > plain.stat().st_size


def test_manipulability_can_be_skipped(ur5: Chain) -> None:
    full = reachability_map(ur5, 0.3, 6, client="process")
    bare = reachability_map(ur5, 0.3, 6, client="process", manipulability=False)
    np.testing.assert_array_equal(bare.reached, full.reached)
    assert not bare.orientation_manipulability.any()
    assert full.orientation_manipulability[full.reached].min() > 0.0
    assert bare.info["manipulability"] is False


def test_progress_bar_only_when_asked_or_on_a_terminal(
    ur5: Chain, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("tqdm")
    reachability_map(ur5, 0.4, 2, client="process", progress=True)
    assert "reachability map" in capsys.readouterr().err
    reachability_map(ur5, 0.4, 2, client="process")  # stderr is not a terminal here
    assert capsys.readouterr().err == ""
