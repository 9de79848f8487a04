"""robokin against peer libraries on the same URDFs: FK/Jacobian latency, batches, IK.

Peers: Pinocchio (``pin``), the Robotics Toolbox for Python (``roboticstoolbox-python``), IKPy
(``ikpy``) and the book's own code (``modern_robotics``). Each loads the bundled URDF itself
(``modern_robotics`` has no URDF loader: its screw list and home pose are built here from
yourdfpy's joint frames at q = 0, without robokin). Before anything is timed, every peer's
forward kinematics base_link → tool0 (and its Jacobian, where it has one, converted to robokin's
space Jacobian with rows (ω, v)) must agree with robokin's at random configurations within the
limits; the script stops with an error if one does not.

Timings: single call = median over repeats of the mean time of one call on varied
configurations [µs]; batched = time per configuration over N = 10 000 configurations, with the
peer's batch API where it has one (robokin: ``fk``/``jacobian`` on (N, n) arrays; the Robotics
Toolbox: ``ETS.eval`` on (N, n)) and a Python loop otherwise. Ratios are peer time / robokin time.

IK, on the targets of the IK benchmark (``benchmarks/bench_ik.py``): 500 poses ``fk(q)`` of q
drawn uniformly within the limits with ``np.random.default_rng(0)``; start (a) uniform within
the limits, (b) q + N(0, 0.1 rad). Success: the returned configuration lies within the limits
and robokin's ``fk`` of it is within 1e-6 m and 1e-6 rad of the target (no post-processing of
peers' answers, e.g. no wrapping by 2π). Peer solvers and their settings:

* Robotics Toolbox: ``ETS.ik_LM`` (C++ Levenberg–Marquardt with random restarts, joint limits
  on), ``tol=1e-14`` on its error ½‖e‖² so that it can meet the 1e-6 criterion;
* IKPy: ``Chain.inverse_kinematics_frame`` with ``orientation_mode="all"`` (scipy least squares
  within the limits, no restarts);
* modern_robotics: ``IKinSpace`` (the book's Newton–Raphson, 20 iterations at most),
  ``eomg = ev = 1e-7``;
* Pinocchio has no IK solver; its row uses a damped least-squares loop written here on its
  ``log6``/``Jlog6``/frame-Jacobian functions (damping λ = 1e-2, full steps, 500 iterations at
  most, stop at ‖log6‖ < 1e-10; no limits, no restarts), the recipe of its documentation. It is
  indicative only: the best of a few dampings tried (1e-10 … 1e-2, steps 0.1 and 1).

Run (in a separate environment holding the peers; see docs/peers.md)::

    python benchmarks/compare_peers.py [--n 500] [--quick] [--write-docs docs/peers.md]
"""

from __future__ import annotations

import argparse
import datetime
import gc
import importlib.metadata
import os
import platform
import statistics
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import robokin as rk
import robokin.robots
from benchmarks._common import table
from robokin.ik import pose_errors

ROBOTS = ("ur5", "puma560", "panda")
BASE, TIP = "base_link", "tool0"
AGREE_TOL = 1e-9  # [m], [rad] and Jacobian entries
PEER_PACKAGES = {
    "pinocchio": "pin",
    "rtb": "roboticstoolbox-python",
    "ikpy": "ikpy",
    "mr": "modern_robotics",
}

Array = np.ndarray


@dataclass
class Lib:
    """One library loaded on one robot, wrapped in robokin's conventions.

    ``fk`` and ``jacobian`` are the library's native calls (timed as they are); ``fk_T`` and
    ``space_jacobian`` convert their results to a 4x4 array and robokin's space Jacobian with rows
    (ω, v) for the agreement check; ``world_jacobian`` gives the library's tip-point Jacobian in
    base axes (rtb ``jacob0``, pinocchio ``LOCAL_WORLD_ALIGNED``) as robokin's
    ``jacobian(q, frame="world")``, rows (ω, v). ``body_jacobian`` is the native call of the tip-frame
    Jacobian (rtb ``jacobe``, pinocchio ``LOCAL``), timed; ``body_jacobian_rk`` converts it to
    robokin's ``jacobian(q, frame="body")`` (rows (ω, v)) for the agreement check. ``ik(T, q0)``
    returns a configuration or None.
    """

    name: str
    fk: Callable[[Array], Any]
    fk_T: Callable[[Array], Array]
    jacobian: Callable[[Array], Any] | None = None
    space_jacobian: Callable[[Array], Array] | None = None
    fk_batch: Callable[[Array], Any] | None = None
    jacobian_batch: Callable[[Array], Any] | None = None
    ik: Callable[[Array, Array], Array | None] | None = None
    ik_note: str = ""
    world_jacobian: Callable[[Array], Array] | None = None
    body_jacobian: Callable[[Array], Any] | None = None
    body_jacobian_rk: Callable[[Array], Array] | None = None
    notes: list[str] = field(default_factory=list)


def geometric_to_space(j_geometric: Array, p_tip: Array) -> Array:
    """Rows (v_tip, ω) in base axes → space Jacobian (ω, v_s) with v_s = v_tip − ω × p (MR §5.1.1)."""
    v, w = j_geometric[:3], j_geometric[3:]
    return np.vstack((w, v - np.cross(w.T, p_tip).T))


# ----------------------------------------------------------------------------- the libraries


def robokin_lib(chain: rk.Chain, solver: str) -> Lib:
    def ik(target: Array, q0: Array) -> Array | None:
        return chain.ik(target, q0, solver=solver).q

    return Lib(
        f"robokin ({solver})",
        fk=chain.fk,
        fk_T=chain.fk,
        jacobian=chain.jacobian,
        space_jacobian=chain.jacobian,
        fk_batch=chain.fk,
        jacobian_batch=chain.jacobian,
        ik=ik,
        body_jacobian=lambda q: chain.jacobian(q, "body"),
        body_jacobian_rk=lambda q: chain.jacobian(q, "body"),
    )


def pinocchio_lib(path: str, chain: rk.Chain) -> Lib:
    import pinocchio as pin

    model = pin.buildModelFromUrdf(path)  # root link fixed to "universe" at the identity
    data = model.createData()
    if model.nq != chain.dof:
        raise RuntimeError(f"pinocchio has nq = {model.nq}, robokin {chain.dof} joints")
    frame = model.getFrameId(TIP)

    def fk(q: Array) -> Any:
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[frame].homogeneous

    def jacobian(q: Array) -> Any:
        return pin.computeFrameJacobian(model, data, q, frame, pin.WORLD)

    def space_jacobian(q: Array) -> Array:
        j = np.asarray(jacobian(q))  # rows (v, ω) of the spatial velocity at the world origin
        return np.vstack((j[3:], j[:3]))

    def world_jacobian(q: Array) -> Array:
        j = np.asarray(pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED))
        return np.vstack((j[3:], j[:3]))  # rows (v, ω) → robokin's (ω, v)

    def body_jacobian(q: Array) -> Any:
        return pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL)

    def body_jacobian_rk(q: Array) -> Array:
        j = np.asarray(body_jacobian(q))
        return np.vstack((j[3:], j[:3]))

    def ik(target: Array, q0: Array) -> Array | None:
        goal = pin.SE3(target[:3, :3].copy(), target[:3, 3].copy())
        q = q0.copy()
        for _ in range(500):
            pin.framesForwardKinematics(model, data, q)
            error_motion = data.oMf[frame].actInv(goal)
            err = pin.log6(error_motion).vector
            if np.linalg.norm(err) < 1e-10:
                break
            j = pin.Jlog6(error_motion) @ pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL)
            dq = j.T @ np.linalg.solve(j @ j.T + 1e-2 * np.eye(6), err)
            q = pin.integrate(model, q, dq)
        return q

    return Lib(
        "pinocchio",
        fk=fk,
        fk_T=lambda q: np.asarray(fk(q)),
        jacobian=jacobian,
        space_jacobian=space_jacobian,
        ik=ik,
        ik_note="DLS loop written here, no restarts",
        world_jacobian=world_jacobian,
        body_jacobian=body_jacobian,
        body_jacobian_rk=body_jacobian_rk,
    )


def rtb_lib(path: str, chain: rk.Chain) -> Lib:
    import roboticstoolbox as rtb

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Robot.URDF's deprecation notice
        robot = rtb.Robot.URDF(path)
    ets = robot.ets(start=BASE, end=TIP)
    if ets.n != chain.dof:
        raise RuntimeError(f"the Robotics Toolbox has {ets.n} joints, robokin {chain.dof}")

    def space_jacobian(q: Array) -> Array:
        return geometric_to_space(np.asarray(ets.jacob0(q)), np.asarray(ets.eval(q))[:3, 3])

    def ik(target: Array, q0: Array) -> Array | None:
        solution = ets.ik_LM(target, q0=q0, tol=1e-14, joint_limits=True)
        return np.asarray(solution.q)

    return Lib(
        "roboticstoolbox",
        fk=ets.eval,
        fk_T=lambda q: np.asarray(ets.eval(q)),
        jacobian=ets.jacob0,
        space_jacobian=space_jacobian,
        fk_batch=ets.eval,
        ik=ik,
        ik_note="ETS.ik_LM",
        world_jacobian=lambda q: np.vstack(np.split(np.asarray(ets.jacob0(q)), 2)[::-1]),
        body_jacobian=ets.jacobe,
        body_jacobian_rk=lambda q: np.vstack(np.split(np.asarray(ets.jacobe(q)), 2)[::-1]),
    )


def ikpy_lib(path: str, chain: rk.Chain) -> Lib:
    from ikpy.chain import Chain as IKPyChain

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        probe = IKPyChain.from_urdf_file(path, base_elements=[BASE])
        mask = [link.joint_type != "fixed" and i > 0 for i, link in enumerate(probe.links)]
        ikc = IKPyChain.from_urdf_file(path, base_elements=[BASE], active_links_mask=mask)
    active = np.flatnonzero(mask)
    if len(active) != chain.dof:
        raise RuntimeError(f"ikpy's chain {[link.name for link in ikc.links]} does not match robokin's")
    size = len(ikc.links)

    def full(q: Array) -> Array:
        out = np.zeros(size)
        out[active] = q
        return out

    def fk(q: Array) -> Any:
        return ikc.forward_kinematics(full(q))

    def ik(target: Array, q0: Array) -> Array | None:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            q = ikc.inverse_kinematics_frame(target, initial_position=full(q0), orientation_mode="all")
        return np.asarray(q)[active]

    return Lib("ikpy", fk=fk, fk_T=lambda q: np.asarray(fk(q)), ik=ik, ik_note="inverse_kinematics_frame")


def mr_lib(path: str, chain: rk.Chain) -> Lib:
    import modern_robotics as mr
    import yourdfpy

    model = yourdfpy.URDF.load(path, build_scene_graph=True, load_meshes=False)
    model.update_cfg(np.zeros(len(model.actuated_joint_names)))
    screws = []
    for name in model.actuated_joint_names:
        joint = model.joint_map[name]
        pose = np.asarray(model.get_transform(frame_to=joint.child, frame_from=BASE))
        w = pose[:3, :3] @ (np.asarray(joint.axis, dtype=float) / np.linalg.norm(joint.axis))
        screws.append(np.concatenate((w, -np.cross(w, pose[:3, 3]))))
    s_list = np.array(screws).T  # MR's Slist: one column per joint
    home = np.asarray(model.get_transform(frame_to=TIP, frame_from=BASE))
    if s_list.shape[1] != chain.dof:
        raise RuntimeError(f"yourdfpy lists {s_list.shape[1]} actuated joints, robokin {chain.dof}")

    def ik(target: Array, q0: Array) -> Array | None:
        q, _ = mr.IKinSpace(s_list, home, target, q0, 1e-7, 1e-7)
        return np.asarray(q)

    return Lib(
        "modern_robotics",
        fk=lambda q: mr.FKinSpace(home, s_list, q),
        fk_T=lambda q: np.asarray(mr.FKinSpace(home, s_list, q)),
        jacobian=lambda q: mr.JacobianSpace(s_list, q),
        space_jacobian=lambda q: np.asarray(mr.JacobianSpace(s_list, q)),
        ik=ik,
        ik_note="IKinSpace",
    )


PEERS: dict[str, Callable[[str, rk.Chain], Lib]] = {
    "pinocchio": pinocchio_lib,
    "rtb": rtb_lib,
    "ikpy": ikpy_lib,
    "mr": mr_lib,
}


# ----------------------------------------------------------------------------- checks and timing


def check_agreement(reference: Lib, lib: Lib, chain: rk.Chain, robot: str) -> None:
    """Stop the script if ``lib`` disagrees with robokin on FK or the space Jacobian."""
    rng = np.random.default_rng(123)
    for q in rng.uniform(chain.lower, chain.upper, (25, chain.dof)):
        expected = reference.fk_T(q)
        got = lib.fk_T(q)
        if not np.allclose(got, expected, rtol=0, atol=AGREE_TOL):
            raise SystemExit(
                f"FK DISAGREEMENT on {robot}: {lib.name} vs robokin at q = {q.tolist()}:\n"
                f"{np.array2string(got, precision=12)}\nvs\n{np.array2string(expected, precision=12)}"
            )
        if lib.space_jacobian is not None:
            got_j, expected_j = lib.space_jacobian(q), chain.jacobian(q)
            if not np.allclose(got_j, expected_j, rtol=0, atol=AGREE_TOL):
                worst = float(np.abs(got_j - expected_j).max())
                raise SystemExit(
                    f"JACOBIAN DISAGREEMENT on {robot}: {lib.name} vs robokin at q = {q.tolist()} "
                    f"(largest difference {worst:.3g})"
                )
        if lib.body_jacobian_rk is not None:
            got_b, expected_b = lib.body_jacobian_rk(q), chain.jacobian(q, "body")
            if not np.allclose(got_b, expected_b, rtol=0, atol=AGREE_TOL):
                worst = float(np.abs(got_b - expected_b).max())
                raise SystemExit(
                    f"BODY JACOBIAN DISAGREEMENT on {robot}: {lib.name} vs robokin at q = {q.tolist()} "
                    f"(largest difference {worst:.3g})"
                )
        if lib.world_jacobian is not None:
            got_w, expected_w = lib.world_jacobian(q), chain.jacobian(q, "world")
            if not np.allclose(got_w, expected_w, rtol=0, atol=AGREE_TOL):
                worst = float(np.abs(got_w - expected_w).max())
                raise SystemExit(
                    f"WORLD JACOBIAN DISAGREEMENT on {robot}: {lib.name} vs robokin at q = {q.tolist()} "
                    f"(largest difference {worst:.3g})"
                )


def per_call_us(fns: Sequence[Callable[[Array], Any] | None], qs: Array, repeat: int) -> list[float]:
    """Median over ``repeat`` rounds of the mean time of one call over the rows of ``qs`` [µs].

    The functions take turns within every round (one pass each), so that a change of the load on a
    shared machine affects all of them alike and the ratios stay comparable; None gives NaN.
    """
    live = [fn for fn in fns if fn is not None]
    for fn in live:
        fn(qs[0])
    samples: dict[int, list[float]] = {id(fn): [] for fn in live}
    gc.collect()
    gc.disable()  # as timeit does: a collection triggered by one library's garbage hits another's pass
    try:
        for _ in range(repeat):
            for fn in live:
                start = time.perf_counter()
                for q in qs:
                    fn(q)
                samples[id(fn)].append((time.perf_counter() - start) / len(qs))
    finally:
        gc.enable()
    return [np.nan if fn is None else 1e6 * statistics.median(samples[id(fn)]) for fn in fns]


def batch_us(single: Callable[[Array], Any], batch: Callable[[Array], Any] | None, qs: Array) -> float:
    """Time per configuration [µs] of one pass over ``qs`` (batch API, else a loop); best of 3."""
    best = np.inf
    for _ in range(3):
        start = time.perf_counter()
        if batch is not None:
            batch(qs)
        else:
            for q in qs:
                single(q)
        best = min(best, time.perf_counter() - start)
    return 1e6 * best / len(qs)


def ik_stats(lib: Lib, chain: rk.Chain, targets: Array, starts: Array) -> tuple[float, float]:
    """(success rate [%], median time per solve [ms]), successes re-checked with robokin."""
    assert lib.ik is not None
    answers, seconds = [], []
    for target, q0 in zip(targets, starts, strict=True):
        start = time.perf_counter()
        try:
            q = lib.ik(target, q0)
        except Exception:  # a peer's solver failing counts as a failure, not as a crash
            q = None
        seconds.append(time.perf_counter() - start)
        answers.append(np.full(chain.dof, np.nan) if q is None else np.asarray(q, dtype=float))
    q_all = np.array(answers)
    finite = np.isfinite(q_all).all(axis=1)
    ok = np.zeros(len(targets), dtype=bool)
    if finite.any():
        dp, dw = pose_errors(chain.fk(q_all[finite]), targets[finite])
        inside = np.all((q_all[finite] >= chain.lower) & (q_all[finite] <= chain.upper), axis=1)
        ok[finite] = (dp <= 1e-6) & (dw <= 1e-6) & inside
    return 100.0 * ok.mean(), 1e3 * float(np.median(seconds))


def ratio(value: float, reference: float) -> str:
    if not (np.isfinite(value) and reference > 0):
        return "–"
    r = value / reference
    return f"{r:.2f}×" if r < 10 else f"{r:.0f}×"


def fmt(value: float, digits: int = 3) -> str:
    return f"{value:.{digits}g}" if np.isfinite(value) else "n/a"


# ----------------------------------------------------------------------------- start-up costs

# Run in a fresh interpreter: the time of each step of a first session on the UR5 [s].
_FIRST_SESSION = """
import json, sys, time
start = time.perf_counter()
import robokin as rk
import robokin.robots
steps = {"import robokin": time.perf_counter() - start, "numba imported": "numba" in sys.modules}
import numpy as np
chain = rk.Chain.from_urdf(str(robokin.robots.path("ur5")))
q = np.linspace(0.1, 0.6, chain.dof)
calls = {
    "fk": lambda: chain.fk(q),
    "jacobian (space)": lambda: chain.jacobian(q),
    "jacobian (body)": lambda: chain.jacobian(q, "body"),
    "fk batch": lambda: chain.fk(np.tile(q, (8, 1))),
    "jacobian batch": lambda: chain.jacobian(np.tile(q, (8, 1)), "world"),
    "link_frames": lambda: chain.link_frames(q),
    "ik (auto)": lambda: chain.ik(chain.fk(q + 0.2), q),
    "ik (robust)": lambda: chain.ik(chain.fk(q + 0.2), q, solver="robust"),
}
for name, call in calls.items():
    start = time.perf_counter()
    try:
        call()
        steps[name] = time.perf_counter() - start
    except Exception as exc:
        steps[name] = f"error: {type(exc).__name__}: {exc}"
print(json.dumps(steps))
"""
_IMPORT = "import time; t = time.perf_counter(); import robokin; print(time.perf_counter() - t)"


def _run(code: str, env: dict[str, str]) -> str:
    import subprocess

    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=False, timeout=900
    )
    if done.returncode != 0:
        raise SystemExit(f"start-up run failed:\n{done.stderr}")
    return done.stdout.strip().splitlines()[-1]


def startup_costs(imports: int = 7) -> str:
    """First-call compile cost (empty numba cache, then the filled cache) and warm import time.

    Each session runs in a fresh interpreter with ``NUMBA_CACHE_DIR`` pointing to a new empty
    folder: the first session compiles every kernel it calls and writes it to that folder, the
    second loads them from it (what every later session on the machine does).
    """
    import json
    import tempfile

    with tempfile.TemporaryDirectory(prefix="robokin-numba-cache-") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        sessions = [json.loads(_run(_FIRST_SESSION, env)) for _ in range(2)]
        size = sum(p.stat().st_size for p in Path(cache).rglob("*") if p.is_file())
    times = sorted(float(_run(_IMPORT, dict(os.environ))) for _ in range(imports))
    rows = []
    for name, cold in sessions[0].items():
        if name == "numba imported":
            continue
        warm = sessions[1][name]
        cell = [f"{1e3 * v:.1f}" if isinstance(v, float) else str(v) for v in (cold, warm)]
        rows.append([name, *cell])
    rows.append(
        [f"warm `import robokin` (median of {imports} runs)", f"{1e3 * times[len(times) // 2]:.1f}", ""]
    )
    loaded = "yes" if sessions[0]["numba imported"] else "no"
    return table(
        f"First session on the UR5 in a fresh interpreter [ms]: empty numba cache (compiles) vs filled "
        f"cache ({size / 1e6:.1f} MB written); numba loaded by `import robokin`: {loaded}",
        ["step", "empty cache", "filled cache"],
        rows,
    )


# ----------------------------------------------------------------------------- main


def load_peers(wanted: Sequence[str]) -> tuple[dict[str, Callable[[str, rk.Chain], Lib]], list[str]]:
    """The peers that import, and a message for each that does not."""
    modules = {"pinocchio": "pinocchio", "rtb": "roboticstoolbox", "ikpy": "ikpy", "mr": "modern_robotics"}
    usable, skipped = {}, []
    for key in wanted:
        try:
            __import__(modules[key])
        except ImportError as exc:
            hint = f"pip install {PEER_PACKAGES[key]}"
            skipped.append(f"{key}: skipped, `{modules[key]}` does not import ({exc}); {hint}")
            continue
        usable[key] = PEERS[key]
    return usable, skipped


def versions() -> str:
    parts = [f"robokin {getattr(rk, '__version__', '?')}", f"numpy {np.__version__}"]
    for package in PEER_PACKAGES.values():
        try:
            parts.append(f"{package} {importlib.metadata.version(package)}")
        except importlib.metadata.PackageNotFoundError:
            parts.append(f"{package} (not installed)")
    return ", ".join(parts)


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            cpu = next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), cpu)
    except OSError:
        pass
    system = f"{platform.system()} {platform.release()}"
    return f"{cpu}, {os.cpu_count()} cores, {system}, Python {platform.python_version()}"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--n", type=int, default=500, help="IK targets per robot (default 500)")
    parser.add_argument("--batch", type=int, default=10_000, help="configurations per batch")
    parser.add_argument("--quick", action="store_true", help="50 IK targets, 1 000 per batch (smoke run)")
    parser.add_argument("--peers", default="pinocchio,rtb,ikpy,mr", help="comma-separated subset")
    parser.add_argument("--write-docs", type=Path, help="also write the tables to this Markdown file")
    parser.add_argument("--no-ik", action="store_true", help="FK and Jacobian tables only (no IK runs)")
    parser.add_argument(
        "--no-startup", action="store_true", help="skip the compile-cost and import-time runs"
    )
    args = parser.parse_args(argv)
    count, batch = (50, 1_000) if args.quick else (args.n, args.batch)
    peers, skipped = load_peers([p for p in args.peers.split(",") if p])
    for message in skipped:
        print(message, file=sys.stderr)

    speed_rows: list[list[str]] = []
    ik_rows: list[list[str]] = []
    for robot in ROBOTS:
        path = str(robokin.robots.path(robot))
        chain = rk.Chain.from_urdf(path)
        libs = [robokin_lib(chain, "auto"), robokin_lib(chain, "robust")]
        for key, factory in peers.items():
            try:
                libs.append(factory(path, chain))
            except Exception as exc:  # a peer that cannot load the file is reported, not fatal
                message = (
                    f"{key} on {robot}: skipped, it could not load the URDF ({type(exc).__name__}: {exc})"
                )
                print(message, file=sys.stderr)
                skipped.append(message)
        for lib in libs[1:]:
            check_agreement(libs[0], lib, chain, robot)
        names = ", ".join(lib.name for lib in libs[2:])
        print(f"{robot}: FK and Jacobians of {names} agree with robokin (to {AGREE_TOL:g})")

        rng = np.random.default_rng(1)
        qs = rng.uniform(chain.lower, chain.upper, (batch, chain.dof))
        few = qs[:200]
        base = libs[0]
        timed = [base, *libs[2:]]
        singles = {
            what: per_call_us([getattr(lib, what) for lib in timed], few, 15)
            for what in ("fk", "jacobian", "body_jacobian")
        }
        for index, lib in enumerate(timed):
            fk_us, jac_us, body_us = (singles[what][index] for what in ("fk", "jacobian", "body_jacobian"))
            fkb = batch_us(lib.fk, lib.fk_batch, qs)
            jacb = batch_us(lib.jacobian, lib.jacobian_batch, qs) if lib.jacobian else np.nan
            if lib is base:
                ref = {"fk": fk_us, "jac": jac_us, "body": body_us, "fkb": fkb, "jacb": jacb}
            speed_rows.append(
                [
                    robot,
                    "robokin" if lib is base else lib.name,
                    fmt(fk_us),
                    ratio(fk_us, ref["fk"]),
                    fmt(jac_us),
                    ratio(jac_us, ref["jac"]),
                    fmt(body_us),
                    ratio(body_us, ref["body"]),
                    fmt(fkb) + ("" if lib.fk_batch else " (loop)"),
                    ratio(fkb, ref["fkb"]),
                    fmt(jacb) + ("" if lib.jacobian_batch or not lib.jacobian else " (loop)"),
                    ratio(jacb, ref["jacb"]),
                ]
            )
        if args.no_ik:
            continue

        rng = np.random.default_rng(0)  # the targets and starts of benchmarks/bench_ik.py
        q_true = rng.uniform(chain.lower, chain.upper, (count, chain.dof))
        targets = chain.fk(q_true)
        starts = {
            "a": rng.uniform(chain.lower, chain.upper, (count, chain.dof)),
            "b": q_true + rng.normal(0.0, 0.1, (count, chain.dof)),
        }
        reference: dict[str, float] = {}
        for lib in libs:
            if lib.ik is None:
                continue
            row = [robot, lib.name + (f" ({lib.ik_note})" if lib.ik_note else "")]
            for start, q0 in starts.items():
                rate, median_ms = ik_stats(lib, chain, targets, q0)
                reference.setdefault(start, median_ms)
                row += [f"{rate:.1f}", fmt(median_ms), ratio(median_ms, reference[start])]
            ik_rows.append(row)
            print(f"  IK {robot} {lib.name}: {row[2:]}", flush=True)

    speed = table(
        f"FK, space and body Jacobian base_link → tool0: single call [µs] (libraries timed in turns, "
        f"median of 15 rounds) and batched [µs/config] at N = {batch}; ratio = peer time / robokin time",
        [
            "robot",
            "library",
            "fk",
            "ratio",
            "space jac",
            "ratio",
            "body jac",
            "ratio",
            "fk batch",
            "ratio",
            "jac batch",
            "ratio",
        ],
        speed_rows,
    )
    ik = table(
        f"IK on {count} targets per robot (success: ≤ 1e-6 m, ≤ 1e-6 rad, within limits, re-checked "
        "with robokin's fk); median time per solve [ms]; ratio = time / robokin (auto) time",
        ["robot", "solver", "success (a) %", "ms (a)", "ratio", "success (b) %", "ms (b)", "ratio"],
        ik_rows,
    )
    startup = "" if args.no_startup else startup_costs()
    closed = "" if args.no_ik else closed_form_table(args.quick, skipped)
    auto = "" if args.no_ik else auto_table(args.quick)
    print()
    print(speed)
    if not args.no_ik:
        print()
        print(ik)
    if closed:
        print()
        print(closed)
    if auto:
        print()
        print(auto)
    if startup:
        print()
        print(startup)
    for message in skipped:
        print(message)
    if args.write_docs is not None:
        write_docs(
            args.write_docs, speed, "\n\n".join(p for p in (ik, closed, auto) if p), skipped, argv, startup
        )


def closed_form_table(quick: bool, skipped: list[str]) -> str:
    """Closed-form IK, every solution, against EAIK (``benchmarks/peers_closed_form.py``), if installed."""
    try:
        import eaik  # noqa: F401
    except ImportError:
        skipped.append("EAIK is not installed: no closed-form comparison (pip install eaik)")
        return ""
    from benchmarks.peers_closed_form import HEADER, rows

    return table(
        "Closed-form IK, every solution of one pose and batched per pose, against EAIK (same run; "
        "ratio = robokin / EAIK, medians of alternating blocks)",
        list(HEADER),
        rows(quick=quick),
    )


def auto_table(quick: bool) -> str:
    """``Chain.ik`` through ``auto`` against every applicable robokin solver (issue 12's ≤ 1.2× rule)."""
    from benchmarks.peers_closed_form import AUTO_HEADER, auto_rows

    return table(
        "Chain.ik(T, q0) through solver='auto' against the analytic and the robust solver, near "
        "(q + 0.05 rad noise) and random seeds (process CPU time, medians; auto/best from this run)",
        list(AUTO_HEADER),
        auto_rows(quick=quick),
    )


def write_docs(
    path: Path, speed: str, ik: str, skipped: list[str], argv: list[str] | None, startup: str = ""
) -> None:
    command = "python benchmarks/compare_peers.py " + " ".join(sys.argv[1:] if argv is None else argv)
    when = datetime.date.today().isoformat()
    text = path.read_text(encoding="utf-8") if path.exists() else ""
    marker = "<!-- compare_peers.py output -->"
    head = text.split(marker)[0] if marker in text else text
    body = (
        f"{marker}\n\nGenerated on {when} by\n\n```bash\n{command.strip()}\n```\n\n"
        f"Machine: {machine()}.\n\nVersions: {versions()}.\n\n"
        + "".join(f"```text\n{part}\n```\n\n" for part in (speed, ik, startup) if part)
    )
    if skipped:
        body += "\nSkipped:\n\n" + "".join(f"* {m}\n" for m in skipped)
    path.write_text(head + body, encoding="utf-8")
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
