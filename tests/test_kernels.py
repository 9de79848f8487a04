"""The compiled PoE kernels (robokin._kernels._poe) against the product of exponentials itself.

Random chains mix revolute joints, prismatic joints and revolute joints with a screw pitch; the
kernels must equal the definition T = e^[S₁]θ₁ ⋯ e^[Sₘ]θₘ M (MR eq. 4.14) built from se3_exp,
its space Jacobian (MR eq. 5.11) and finite differences, batch kernels must equal their loop, and
the uncompiled source (NUMBA_DISABLE_JIT=1) must give the compiled results.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from robokin import Chain, adjoint, se3_exp, so3_log, transform_inverse
from robokin._kinematics import PoEModel, kernels

ROOT = Path(__file__).resolve().parents[1]
SEEDS = range(6)


def random_chain(seed: int, m: int | None = None) -> tuple[np.ndarray, np.ndarray, PoEModel]:
    """``(m, 6)`` unit screws (revolute, pitched revolute, prismatic), a home pose, the model."""
    rng = np.random.default_rng(seed)
    m = int(rng.integers(1, 9)) if m is None else m
    screws = np.empty((m, 6))
    for k in range(m):
        kind = ("revolute", "pitched", "prismatic")[k % 3 if seed % 2 else int(rng.integers(3))]
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        point = rng.normal(size=3)
        if kind == "prismatic":
            screws[k] = (0.0, 0.0, 0.0, *direction)
        else:
            pitch = rng.uniform(-0.3, 0.3) if kind == "pitched" else 0.0
            screws[k] = (*direction, *(-np.cross(direction, point) + pitch * direction))
    home = se3_exp(rng.normal(size=6))
    return screws, home, PoEModel.build(screws, home)


def poe(screws: np.ndarray, home: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The definition: tip pose (MR eq. 4.14) and space Jacobian (MR eq. 5.11)."""
    t = np.eye(4)
    jac = np.empty((6, len(q)))
    for k, (screw, value) in enumerate(zip(screws, q, strict=True)):
        jac[:, k] = adjoint(t) @ screw
        t = t @ se3_exp(screw * value)
    return t @ home, jac


def constants(model: PoEModel) -> tuple[np.ndarray, ...]:
    return model.first_frame, model.steps, model.revolute, model.pitch


@pytest.mark.parametrize("seed", SEEDS)
def test_tip_pose_and_space_jacobian_equal_the_product_of_exponentials(seed: int) -> None:
    screws, home, model = random_chain(seed)
    rng = np.random.default_rng(100 + seed)
    poe_kernels = kernels()
    for q in rng.uniform(-3.0, 3.0, (5, model.dof)):
        expected_t, expected_j = poe(screws, home, q)
        t = np.empty((4, 4))
        poe_kernels.tip_pose(*constants(model), q, t)
        np.testing.assert_allclose(t, expected_t, atol=1e-12)
        t2, jac = np.empty((4, 4)), np.empty((6, model.dof))
        poe_kernels.tip_and_space_jacobian(*constants(model), q, t2, jac)
        np.testing.assert_allclose(t2, expected_t, atol=1e-12)
        np.testing.assert_allclose(jac, expected_j, atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_body_and_world_jacobians_match_finite_differences(seed: int) -> None:
    _screws, _home, model = random_chain(seed)
    q = np.random.default_rng(200 + seed).uniform(-2.0, 2.0, model.dof)
    poe_kernels = kernels()
    t = np.empty((4, 4))
    poe_kernels.tip_pose(*constants(model), q, t)
    body_fd = np.empty((6, model.dof))
    world_fd = np.empty((6, model.dof))
    step = 1e-6
    for k in range(model.dof):
        dq = np.zeros(model.dof)
        dq[k] = step
        plus, minus = np.empty((4, 4)), np.empty((4, 4))
        poe_kernels.tip_pose(*constants(model), q + dq, plus)
        poe_kernels.tip_pose(*constants(model), q - dq, minus)
        derivative = (plus - minus) / (2 * step)
        twist = transform_inverse(t) @ derivative  # [V_b] = T⁻¹ dT/dθ (MR §5.1.2)
        body_fd[:, k] = (twist[2, 1], twist[0, 2], twist[1, 0], *twist[:3, 3])
        world_fd[:3, k] = t[:3, :3] @ body_fd[:3, k]
        world_fd[3:, k] = derivative[:3, 3]  # the velocity of the tip origin in base axes
    for form, expected in ((poe_kernels.BODY, body_fd), (poe_kernels.WORLD, world_fd)):
        out_t, jac = np.empty((4, 4)), np.empty((6, model.dof))
        poe_kernels.frame_and_jacobian(*constants(model), q, model.dof, np.eye(4), form, out_t, jac)
        np.testing.assert_allclose(out_t, t, atol=1e-12)
        np.testing.assert_allclose(jac, expected, atol=1e-7)
    # The conversions on their own agree with the combined kernel.
    space = np.empty((6, model.dof))
    poe_kernels.tip_and_space_jacobian(*constants(model), q, np.empty((4, 4)), space)
    body = space.copy()
    poe_kernels.space_to_body(t, body)
    np.testing.assert_allclose(body, adjoint(transform_inverse(t)) @ space, atol=1e-12)
    world = space.copy()
    poe_kernels.space_to_world(t, world)
    np.testing.assert_allclose(world[3:], space[3:] + np.cross(space[:3].T, t[:3, 3]).T, atol=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_intermediate_frames_are_partial_products(seed: int) -> None:
    screws, _home, model = random_chain(seed)
    q = np.random.default_rng(300 + seed).uniform(-2.0, 2.0, model.dof)
    poe_kernels = kernels()
    m = model.dof
    running = np.empty((m + 1, 4, 4))
    poe_kernels.running_frames(*constants(model), q, running)
    partial = np.eye(4)
    for k in range(m + 1):
        # R_k = e^[S₁]θ₁ ⋯ e^[Sₖ]θₖ · G_{k+1}: the joint frame of joint k + 1 (the tip at k = m).
        np.testing.assert_allclose(running[k], partial @ model.axis_frames[k], atol=1e-12)
        if k < m:
            np.testing.assert_allclose(
                running[k][:3, 2], partial[:3, :3] @ model.axis_frames[k][:3, 2], atol=1e-12
            )
            partial = partial @ se3_exp(screws[k] * q[k])
    factors = np.empty((m, 4, 4))
    poe_kernels.factors(*constants(model), q, factors)
    product = np.eye(4)
    for a in factors:
        product = product @ a
    np.testing.assert_allclose(product, running[m], atol=1e-12)
    # A frame fixed after k joints, and its Jacobian (zero columns beyond k).
    rng = np.random.default_rng(seed)
    local = se3_exp(rng.normal(size=6))
    for k in range(m + 1):
        pose = np.empty((4, 4))
        poe_kernels.frame_pose(*constants(model), q, k, local, pose)
        np.testing.assert_allclose(pose, running[k] @ local, atol=1e-12)
        jt, jac = np.empty((4, 4)), np.empty((6, m))
        poe_kernels.frame_and_jacobian(*constants(model), q, k, local, poe_kernels.SPACE, jt, jac)
        np.testing.assert_allclose(jt, pose, atol=1e-12)
        np.testing.assert_allclose(jac[:, :k], poe(screws[:k], np.eye(4), q[:k])[1], atol=1e-12)
        assert not jac[:, k:].any()


@pytest.mark.parametrize("seed", SEEDS)
def test_batched_kernels_equal_their_loop_and_packed_equals_unpacked(seed: int) -> None:
    _screws, _home, model = random_chain(seed)
    m = model.dof
    qs = np.random.default_rng(400 + seed).uniform(-2.0, 2.0, (7, m))
    poe_kernels = kernels()
    local = se3_exp(np.random.default_rng(seed).normal(size=6))
    upto = m // 2
    levels = np.array([0, upto, m, m], dtype=np.intp)
    locals_ = np.stack([np.eye(4), local, np.eye(4), local])
    poses = np.empty((7, 4, 4))
    poe_kernels.frame_pose_batch(*constants(model), qs, upto, local, poses)
    bt, bj = np.empty((7, 4, 4)), np.empty((7, 6, m))
    poe_kernels.frame_and_jacobian_batch(*constants(model), qs, upto, local, poe_kernels.BODY, bt, bj)
    running = np.empty((7, m + 1, 4, 4))
    poe_kernels.running_frames_batch(*constants(model), qs, running)
    links = np.empty((7, 4, 4, 4))
    poe_kernels.link_poses_batch(*constants(model), qs, levels, locals_, links)
    packed = model.packed
    for n, q in enumerate(qs):
        one = np.empty((4, 4))
        poe_kernels.frame_pose(*constants(model), q, upto, local, one)
        assert np.array_equal(poses[n], one)
        st, sj = np.empty((4, 4)), np.empty((6, m))
        poe_kernels.frame_and_jacobian(*constants(model), q, upto, local, poe_kernels.BODY, st, sj)
        assert np.array_equal(bt[n], st)
        assert np.array_equal(bj[n], sj)
        r = np.empty((m + 1, 4, 4))
        poe_kernels.running_frames(*constants(model), q, r)
        assert np.array_equal(running[n], r)
        lp = np.empty((4, 4, 4))
        poe_kernels.link_poses(*constants(model), q, levels, locals_, lp)
        assert np.array_equal(links[n], lp)
        # The chain's packed entry points: the same results from the one-array constants.
        tip = np.empty((4, 4))
        poe_kernels.tip_pose(*constants(model), q, tip)
        pt = np.empty((4, 4))
        assert poe_kernels.packed_tip_pose(packed, q, pt)
        assert np.array_equal(pt, tip)
        for form, name in enumerate(
            ("packed_space_jacobian", "packed_body_jacobian", "packed_world_jacobian")
        ):
            ft, fj = np.empty((4, 4)), np.empty((6, m))
            poe_kernels.frame_and_jacobian(*constants(model), q, m, np.eye(4), form, ft, fj)
            pj = np.empty((6, m))
            assert getattr(poe_kernels, name)(packed, q, pj)
            np.testing.assert_array_equal(pj, fj)
            pt, pj = np.empty((4, 4)), np.empty((6, m))
            assert poe_kernels.packed_tip_jacobian(packed, q, form, pt, pj)
            np.testing.assert_array_equal(pj, fj)
            np.testing.assert_allclose(pt, ft, atol=1e-15)
    bad = qs[0].copy()
    bad[-1] = np.nan
    assert not poe_kernels.packed_tip_pose(packed, bad, np.empty((4, 4)))


def test_chain_calls_agree_with_the_kernels_and_the_definition() -> None:
    screws, home, _ = random_chain(11, m=7)
    chain = Chain.from_screws(screws, home)
    q = np.random.default_rng(5).uniform(-2.0, 2.0, (3, chain.dof))
    for row in q:
        expected_t, expected_j = poe(screws, home, row)
        np.testing.assert_allclose(chain.fk(row), expected_t, atol=1e-12)
        np.testing.assert_allclose(chain.jacobian(row), expected_j, atol=1e-12)
        body = adjoint(transform_inverse(expected_t)) @ expected_j
        np.testing.assert_allclose(chain.jacobian(row, "body"), body, atol=1e-12)
        t, jac = chain.fk_jacobian(row, "world")
        np.testing.assert_allclose(t, expected_t, atol=1e-12)
        np.testing.assert_allclose(jac[:3], expected_j[:3], atol=1e-12)
    np.testing.assert_allclose(chain.jacobian(q, "body")[1], chain.jacobian(q[1], "body"), atol=1e-15)
    # Inputs the kernels are not compiled for (read-only, strided, integer) are converted.
    frozen = q[0].copy()
    frozen.setflags(write=False)
    np.testing.assert_array_equal(chain.fk(frozen), chain.fk(q[0]))
    wide = np.repeat(q[0], 2)[::2]
    np.testing.assert_array_equal(chain.jacobian(wide), chain.jacobian(q[0]))
    np.testing.assert_allclose(chain.fk([0, 1, 0, 1, 0, 1, 0]), chain.fk(np.array([0.0, 1, 0, 1, 0, 1, 0])))


_UNCOMPILED = """
import json, sys
import numpy as np
sys.path.insert(0, {root!r})
from tests.test_kernels import random_chain
from robokin import Chain
out = {{}}
for seed in range(3):
    screws, home, model = random_chain(seed)
    chain = Chain.from_screws(screws, home)
    q = np.random.default_rng(seed).uniform(-2.0, 2.0, (2, chain.dof))
    out[seed] = [
        chain.fk(q[0]).tolist(),
        chain.jacobian(q[0], "body").tolist(),
        chain.fk_jacobian(q, "world")[1].tolist(),
        chain.link_frames(q[1]).tolist(),
        chain.joint_frames(q).tolist(),
    ]
from robokin._kernels._linalg import pseudo_inverse
from robokin._kernels._so3 import log_rotation
from robokin import so3_exp
rng = np.random.default_rng(5)
m = rng.normal(size=(6, 7))
pinv = np.empty((7, 6))
pseudo_inverse(m, 1e-15, pinv)
out["linalg"] = [pinv.tolist()]
out["so3"] = [[log_rotation(so3_exp(v)) for v in (rng.normal(size=3), [3.1, 0.2, 0.1], [1e-5, 0, 0])]]
out["jit"] = __import__("numba").config.DISABLE_JIT
print(json.dumps(out))
"""


def _run_session(disable_jit: bool) -> dict[str, object]:
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1" if disable_jit else "0"}
    done = subprocess.run(
        [sys.executable, "-c", _UNCOMPILED.format(root=str(ROOT))],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        timeout=600,
    )
    result: dict[str, object] = json.loads(done.stdout.strip().splitlines()[-1])
    return result


def test_the_uncompiled_source_gives_the_compiled_results() -> None:
    plain = _run_session(True)
    compiled = _run_session(False)
    assert plain.pop("jit")
    assert not compiled.pop("jit")
    for seed, values in plain.items():
        for a, b in zip(values, compiled[seed], strict=True):  # type: ignore[call-overload]
            np.testing.assert_allclose(np.array(a), np.array(b), atol=1e-12)


@pytest.mark.parametrize(
    "code",
    [
        "import robokin",
        "import robokin; from robokin.cli import main; main(['robots'])",
        "import robokin; robokin.Chain.from_screws([[0, 0, 1, 0, 0, 0]], [[1, 0, 0, 1], [0, 1, 0, 0], "
        "[0, 0, 1, 0], [0, 0, 0, 1]])",
    ],
    ids=["import", "cli-robots", "build-a-chain"],
)
def test_numba_is_loaded_only_by_a_compiled_call(code: str) -> None:
    probe = f"import sys\n{code}\nassert 'numba' not in sys.modules, 'numba was imported'\n"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr


_NO_CACHE_PROBE = """
import warnings
import numba

compile_for_real = numba.njit


def without_a_cache_directory(*args, cache=False, **kwargs):
    if cache:  # what numba raises where it finds no writable cache location
        raise RuntimeError("cannot cache function 'f': no locator available for file 'x.py'")
    return compile_for_real(*args, **kwargs)


numba.njit = without_a_cache_directory
import numpy as np
import robokin

chain = robokin.robots.load("ur5")
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    T = chain.fk(np.full(6, 0.3))
numba.njit = compile_for_real

expected = robokin.Chain.from_screws(chain.screws_space, chain.home).fk(np.full(6, 0.3))
assert np.abs(T - expected).max() < 1e-12
found = [w for w in caught if issubclass(w.category, robokin.RobokinWarning)]
assert len(found) == 1, [str(w.message) for w in caught]
assert "NUMBA_CACHE_DIR" in str(found[0].message)
"""


def test_kernels_compile_without_a_writable_cache_and_say_so() -> None:
    done = subprocess.run(
        [sys.executable, "-c", _NO_CACHE_PROBE], capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr


# ----------------------------------------------------------------------------- linear algebra
# robokin._kernels._linalg replaces numba's np.linalg.pinv / lstsq in the IK kernels: the same
# pseudo-inverse, with numpy's rank rule, without their compile cost.


def _matrices(rng: np.random.Generator, kind: str) -> np.ndarray:
    r, c = int(rng.integers(1, 7)), int(rng.integers(1, 10))
    m = rng.normal(size=(r, c))
    if kind == "rank-deficient":
        k = int(rng.integers(0, min(r, c)))
        m = rng.normal(size=(r, k)) @ rng.normal(size=(k, c))
    elif kind == "zero-column":  # a joint that does not move the task
        m[:, int(rng.integers(c))] = 0.0
    elif kind == "near-singular":
        u, s, vt = np.linalg.svd(m, full_matrices=False)
        s[-1] = s[0] * 1e-6
        m = (u * s) @ vt
    return m


@pytest.mark.parametrize("kind", ["random", "rank-deficient", "zero-column", "near-singular"])
def test_pseudo_inverse_equals_numpys(kind: str) -> None:
    from robokin._kernels._linalg import EPS, PINV_RCOND, pseudo_inverse

    rng = np.random.default_rng(11)
    for _ in range(200):
        m = _matrices(rng, kind)
        ref = np.linalg.pinv(m, rcond=PINV_RCOND)
        out = np.full(m.T.shape, np.nan)
        pseudo_inverse(m, PINV_RCOND, out)
        scale = max(np.abs(ref).max(), 1.0)
        singular = np.linalg.svd(m, compute_uv=False)
        kept = singular[singular > PINV_RCOND * singular.max()] if singular.max() > 0 else [1.0]
        # Both are backward stable: they agree to ~ε · condition number of the kept part.
        bound = max(1e-10, 100 * EPS * float(max(kept) / min(kept)))
        assert np.abs(out - ref).max() <= bound * scale, (kind, m.shape)
    # The work-array form gives the same M⁺ and the conditioning σ_min / σ_max of its k σ.
    from robokin._kernels._linalg import truncated_pinv

    for _ in range(100):
        m = _matrices(rng, kind)
        k = min(m.shape)
        out, ref = np.empty(m.T.shape), np.empty(m.T.shape)
        ratio = truncated_pinv(m, PINV_RCOND, np.empty((max(m.shape), k)), np.empty((k, k)), np.empty(k), out)
        pseudo_inverse(m, PINV_RCOND, ref)
        np.testing.assert_array_equal(out, ref)
        sigma = np.linalg.svd(m, compute_uv=False)
        expected = sigma.min() / sigma.max() if sigma.max() > 0 else 0.0
        assert ratio == pytest.approx(expected, rel=1e-6, abs=1e-14), (kind, m.shape)
    # Numpy's rank rule: a singular value at or below rcond · σ_max counts as zero.
    u, _, vt = np.linalg.svd(rng.normal(size=(6, 6)))
    m = (u * [1.0, 0.5, 0.2, 1e-3, 1e-12, 0.0]) @ vt
    for rcond, largest in ((1e-15, 1e12), (1e-9, 1e3), (1e-2, 5.0)):
        out = np.empty((6, 6))
        pseudo_inverse(m, rcond, out)
        assert np.linalg.norm(out, 2) == pytest.approx(largest, rel=1e-3)  # 1/σ of the smallest kept
        if largest < 1e6:  # well conditioned once the cut-off has dropped the rest
            np.testing.assert_allclose(out, np.linalg.pinv(m, rcond=rcond), atol=1e-10 * largest)


def test_spd_solve_and_its_least_squares_fallback() -> None:
    from robokin._kernels._linalg import solve_spd

    rng = np.random.default_rng(12)
    for _ in range(100):
        s = int(rng.integers(1, 8))
        g = rng.normal(size=(s, s + 2))
        b = rng.normal(size=s)
        cases = [
            g @ g.T + 1e-8 * np.eye(s),  # positive definite: Cholesky
            np.diag(rng.choice([-1.0, 1.0], s) * rng.uniform(0.5, 2.0, s)),  # indefinite
        ]
        singular = g @ g.T
        singular[:, -1] = singular[-1, :] = 0.0  # exactly singular: a zero row and column
        cases.append(singular)
        for a in cases:
            x = np.full(s, np.nan)
            solve_spd(a, b, s, x, np.empty((s, s)), np.empty(s))
            ref = np.linalg.lstsq(a, b, rcond=-1)[0]
            np.testing.assert_allclose(x, ref, rtol=0, atol=1e-10 * max(1.0, np.abs(ref).max()))


@pytest.mark.parametrize("kind", ["random", "rank-deficient", "zero-column", "near-singular"])
def test_lu_inverse_determinant_volume_and_svd_equal_numpys(kind: str) -> None:
    from robokin._kernels._linalg import determinant, invert, jacobi_svd, lu_factor, triangular_volume

    rng = np.random.default_rng(13)
    for _ in range(200):
        m = _matrices(rng, kind)
        r, c = m.shape
        before = m.copy()
        size = max(1.0, float(np.abs(m).max()))  # the rounding of a product of k σ is ~ε · sizeᵏ
        # Jacobi SVD: the unsorted σ are numpy's, and a V = W with V orthogonal.
        w, v, s = np.empty((r, c)), np.empty((c, c)), np.empty(c)
        jacobi_svd(m, w, v, s)
        np.testing.assert_array_equal(m, before)  # the input is left alone
        ref = np.zeros(c)
        ref[: min(r, c)] = np.linalg.svd(m, compute_uv=False)
        np.testing.assert_allclose(np.sort(s)[::-1], ref, rtol=0, atol=1e-12 * max(1.0, ref[0]))
        np.testing.assert_allclose(v.T @ v, np.eye(c), atol=1e-12)
        np.testing.assert_allclose(m @ v, w, atol=1e-12 * max(1.0, ref[0]))
        # Householder QR volume of the tall orientation: the product of the singular values.
        tall = m if r >= c else m.T.copy()
        volume = triangular_volume(tall.copy())
        assert volume == pytest.approx(
            float(np.prod(np.linalg.svd(tall, compute_uv=False))), rel=1e-9, abs=1e-12 * size ** tall.shape[1]
        )
        # LU of the square part: P A = L U, its determinant and inverse.
        k = min(r, c)
        a = np.ascontiguousarray(m[:k, :k])
        lu, perm = a.copy(), np.empty(k, dtype=np.int64)
        sign = lu_factor(lu, perm)
        det = np.linalg.det(a)
        scale = size**k
        assert determinant(a.copy(), np.empty(k, dtype=np.int64)) == pytest.approx(
            det, rel=1e-9, abs=1e-12 * scale
        )
        inverse = np.full((k, k), np.nan)
        if sign == 0.0:  # a zero pivot column: exactly singular
            assert abs(det) < 1e-12 * scale
            assert not invert(a, np.empty((k, k)), perm, inverse)
            continue
        low = np.tril(lu, -1) + np.eye(k)
        np.testing.assert_allclose(low @ np.triu(lu), a[perm], atol=1e-12 * max(1.0, np.abs(a).max()))
        assert sign == np.linalg.det(np.eye(k)[perm])
        assert invert(a, np.empty((k, k)), perm, inverse)
        condition = np.linalg.cond(a)
        if condition < 1e8:
            np.testing.assert_allclose(
                inverse @ a, np.eye(k), atol=1e-14 * condition * max(1.0, np.abs(a).max())
            )
    # Exactly singular by a zero column: no pivot, determinant 0, no inverse.
    a = rng.normal(size=(4, 4))
    a[:, 2] = 0.0
    assert determinant(a.copy(), np.empty(4, dtype=np.int64)) == 0.0
    assert not invert(a, np.empty((4, 4)), np.empty(4, dtype=np.int64), np.empty((4, 4)))


# ----------------------------------------------------------------------------- pose errors


def test_pose_errors_equal_their_definition_for_every_batch_shape() -> None:
    from robokin.ik import pose_errors

    rng = np.random.default_rng(13)
    poses = se3_exp(rng.normal(size=(2, 3, 6)) * 2.0)
    targets = se3_exp(rng.normal(size=(2, 3, 6)) * 2.0)
    # Half turns and tiny angles: the angle comes from atan2, never from acos or a division.
    targets[0, 0] = poses[0, 0] @ se3_exp(np.array([np.pi, 0, 0, 0.1, 0, 0]))
    targets[0, 1] = poses[0, 1] @ se3_exp(np.array([0, 1e-9, 0, 0, 0, 0]))
    before = poses.copy()
    position, angle = pose_errors(poses, targets)
    np.testing.assert_array_equal(poses, before)  # inputs untouched
    assert position.shape == angle.shape == (2, 3)
    relative = np.einsum("...ji,...jk->...ik", poses[..., :3, :3], targets[..., :3, :3])
    np.testing.assert_allclose(angle, np.linalg.norm(so3_log(relative), axis=-1), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(position, np.linalg.norm(targets[..., :3, 3] - poses[..., :3, 3], axis=-1))
    assert angle[0, 0] == pytest.approx(np.pi, abs=1e-12)
    assert angle[0, 1] == pytest.approx(1e-9, rel=1e-6)
    one = pose_errors(poses[1, 2], targets[1, 2])
    assert one == (position[1, 2], angle[1, 2])
    broadcast = pose_errors(poses, targets[1, 2])  # one target against a stack of poses
    assert broadcast[0].shape == (2, 3)
    assert broadcast[1][1, 2] == angle[1, 2]
