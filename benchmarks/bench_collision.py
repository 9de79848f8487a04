"""Collision checking: robokin (coal) against pinocchio + coal, and coal against python-fcl.

On the Panda and the UR5 of ``example-robot-data`` (their ``<collision>`` meshes and SRDFs):

1. **Agreement.** ``CollisionChecker.in_collision`` against pinocchio's ``computeCollisions``
   on the same geometry (pinocchio's own ``buildGeomFromUrdf``) and the same pairs (exactly
   ``checker.pairs``), for configurations drawn uniformly within the limits (within ±π for
   unlimited joints; ``np.random.default_rng(0)``); also, with fewer configurations, on the UR3,
   UR10, xArm7, Z1 and SO-100 of example-robot-data. Every disagreement is listed with
   robokin's signed distance of that configuration (within the contact tolerance: ``|d|`` ≈ 0).
2. **Speed.** One self-collision check (``in_collision(q)``) against pinocchio's
   ``computeCollisions(..., stop_at_first_collision=True)`` (which includes its geometry
   placement update), each the median over repeats of the mean over varied configurations,
   measured alternately in the same run (``--clock cpu``, the default, times the thread's CPU
   time, which other processes on a shared machine barely disturb); the batched check ``in_collision(Q)`` per
   configuration; ``min_distance`` with closest points (triangles, and ``meshes="convex"``)
   against pinocchio's ``computeDistances``.
3. **coal vs python-fcl.** The narrow phase alone on the same meshes and the same transforms:
   one collision and one distance query (with closest points) per pair, looping over every
   checked pair in Python, in both libraries; and their installed size with dependencies.

4. **IK.** ``collision_free_ik`` on targets ``fk(q)`` of random collision-free configurations:
   success rate, and every success checked again (collision-free, pose within 1e-6).

Run in the environment that holds the peers (pinocchio, python-fcl)::

    python benchmarks/bench_collision.py [--n 10000] [--quick] [--only agreement|speed|narrow|ik]
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.metadata as md
import os
import re
import statistics
import sys
import sysconfig
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import robokin as rk
from benchmarks._common import table
from robokin.collision import CollisionChecker

# The arms of example-robot-data measured here: URDF and SRDF below robots/, base and tip links.
ARMS = {
    "panda": (
        "panda_description/urdf/panda.urdf",
        "panda_description/srdf/panda.srdf",
        "panda_link0",
        "panda_link8",
    ),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "ur_description/srdf/ur5.srdf", "base_link", "tool0"),
}
# Further arms for the agreement check only (fewer configurations): URDF, SRDF or None, base, tip.
OTHER_ARMS: dict[str, tuple[str, str | None, str | None, str]] = {
    "ur3": ("ur_description/urdf/ur3_robot.urdf", None, "base_link", "tool0"),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", None, "base_link", "tool0"),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", "xarm_description/srdf/xarm7.srdf", None, "link_eef"),
    "z1": ("z1_description/urdf/z1.urdf", "z1_description/srdf/z1.srdf", None, "gripperMover"),
    "so100": ("so_arm_description/urdf/so100.urdf", None, None, "jaw"),
}


def erd_root() -> Path | None:
    """The ``example-robot-data`` share folder (installed by its PyPI package), or None."""
    for key in ("purelib", "platlib"):
        root = Path(sysconfig.get_paths()[key]) / "cmeel.prefix" / "share" / "example-robot-data"
        if root.is_dir():
            return root
    return None


def _load(name: str) -> tuple[rk.Chain, CollisionChecker, str]:
    root = erd_root()
    if root is None:
        raise SystemExit("example-robot-data is not installed (pip install example-robot-data)")
    urdf_rel, srdf_rel, base, tip = ARMS[name] if name in ARMS else OTHER_ARMS[name]
    urdf = str(root / "robots" / urdf_rel)
    chain = rk.Chain.from_urdf(urdf, base, tip, package_dirs={"example-robot-data": str(root)})
    srdf = None if srdf_rel is None else root / "robots" / srdf_rel
    return chain, CollisionChecker(chain, srdf=srdf), urdf


class _Pinocchio:
    """pinocchio + coal on the same URDF, with exactly the checker's pairs."""

    def __init__(self, chain: rk.Chain, checker: CollisionChecker, urdf: str) -> None:
        import pinocchio as pin

        self.pin = pin
        root = erd_root()
        assert root is not None
        self.model = pin.buildModelFromUrdf(urdf)
        self.geom = pin.buildGeomFromUrdf(
            self.model, urdf, pin.GeometryType.COLLISION, package_dirs=[str(root.parent)]
        )
        by_link: dict[str, list[int]] = {}
        for i, obj in enumerate(self.geom.geometryObjects):
            by_link.setdefault(self.model.frames[obj.parentFrame].name, []).append(i)
        for a, b in checker.pairs:
            for ga in by_link.get(a, []):
                for gb in by_link.get(b, []):
                    self.geom.addCollisionPair(pin.CollisionPair(ga, gb))
        self.data = self.model.createData()
        self.gdata = pin.GeometryData(self.geom)
        self.index = [self.model.joints[self.model.getJointId(j)].idx_q for j in chain.joint_names]
        self.pairs = len(self.geom.collisionPairs)

    def q(self, q: np.ndarray) -> np.ndarray:
        out = self.pin.neutral(self.model)
        out[self.index] = q
        return out

    def collides(self, q: np.ndarray, first: bool = True) -> bool:
        return bool(self.pin.computeCollisions(self.model, self.data, self.geom, self.gdata, q, first))

    def distance(self, q: np.ndarray) -> float:
        self.pin.computeDistances(self.model, self.data, self.geom, self.gdata, q)
        return min(r.min_distance for r in self.gdata.distanceResults)


# The clock of the speed sections: "cpu" (the measuring thread's CPU time, time.thread_time:
# little affected by other processes on a shared machine; every candidate is single-threaded)
# or "wall" (time.perf_counter). Set by --clock.
CLOCK = {"cpu": time.thread_time, "wall": time.perf_counter}
_clock = CLOCK["cpu"]


def _alternate(fns: dict[str, Callable[[], object]], number: int, repeat: int) -> dict[str, float]:
    """Median over ``repeat`` rounds of the mean time per call [s]; the candidates alternate."""
    samples: dict[str, list[float]] = {k: [] for k in fns}
    for fn in fns.values():
        fn()
    for _ in range(repeat):
        for key, fn in fns.items():
            start = _clock()
            for _ in range(number):
                fn()
            samples[key].append((_clock() - start) / number)
    return {k: statistics.median(v) for k, v in samples.items()}


def agreement(n: int, others: int) -> None:
    rows = []
    for name in (*ARMS, *OTHER_ARMS):
        count = n if name in ARMS else others
        chain, checker, urdf = _load(name)
        peer = _Pinocchio(chain, checker, urdf)
        rng = np.random.default_rng(0)
        lower, upper = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)
        q = rng.uniform(lower, upper, (count, chain.dof))
        ours = checker.in_collision(q)
        theirs = np.array([peer.collides(peer.q(x), False) for x in q])
        bad = np.flatnonzero(ours != theirs)
        rows.append(
            (
                name,
                count,
                len(checker.pairs),
                peer.pairs,
                f"{ours.mean():.1%}",
                len(bad),
                f"{1 - len(bad) / count:.4%}",
            )
        )
        for i in bad[:20]:
            d = checker.min_distance(q[i])
            print(
                f"  {name} disagreement at sample {i}: robokin {ours[i]}, pinocchio {theirs[i]}, "
                f"d = {d.distance:.3g} m"
            )
    print(
        table(
            "in_collision agreement with pinocchio + coal (same meshes, same pairs)",
            ("arm", "configs", "link pairs", "geometry pairs", "colliding", "disagree", "agreement"),
            rows,
        )
    )


def _speed_row(name: str, number: int, repeat: int) -> tuple[str, ...]:
    chain, checker, urdf = _load(name)
    peer = _Pinocchio(chain, checker, urdf)
    rng = np.random.default_rng(1)
    q = rng.uniform(chain.lower, chain.upper, (number, chain.dof))
    pq = [peer.q(x) for x in q]
    qs = list(q)

    def ours_single() -> None:
        for x in qs:
            checker.in_collision(x)

    def theirs_single() -> None:
        for x in pq:
            peer.collides(x)

    def ours_batch() -> None:
        checker.in_collision(q)

    def ours_distance() -> None:
        for x in qs[:10]:
            checker.min_distance(x)

    hulls = CollisionChecker(chain, srdf=checker.disabled_pairs, meshes="convex")

    def hull_distance() -> None:
        for x in qs[:10]:
            hulls.min_distance(x)

    def theirs_distance() -> None:
        for x in pq[:10]:
            peer.distance(x)

    fns = {"ours": ours_single, "pin": theirs_single, "batch": ours_batch}
    t = _alternate({**fns, "od": ours_distance, "hd": hull_distance, "pd": theirs_distance}, 1, repeat)
    per = {k: t[k] / number for k in fns}
    return (
        f"{name} ({chain.dof}-DOF, {len(checker.pairs)} pairs)",
        f"{per['ours'] * 1e6:.1f}",
        f"{per['pin'] * 1e6:.1f}",
        f"{per['ours'] / per['pin']:.2f}",
        f"{per['batch'] * 1e6:.1f}",
        f"{per['batch'] / per['ours']:.2f}",
        f"{per['batch'] / per['pin']:.2f}",
        f"{t['od'] / 10 * 1e6:.0f}",
        f"{t['hd'] / 10 * 1e6:.0f}",
        f"{t['pd'] / 10 * 1e6:.0f}",
    )


def speed(number: int, repeat: int) -> None:
    rows = [_speed_row(name, number, repeat) for name in ARMS]
    print(
        table(
            f"self-collision check, median of {repeat} rounds over {number} configurations "
            "[µs per configuration]",
            (
                "arm",
                "robokin single",
                "pinocchio",
                "robokin/pin",
                "robokin batched",
                "batched/single",
                "batched/pin",
                "min_distance",
                "min_distance (convex)",
                "pin computeDistances",
            ),
            rows,
        )
    )


def narrow_phase(number: int, repeat: int) -> None:
    import coal
    import fcl
    import trimesh

    chain, checker, _ = _load("panda")
    rng = np.random.default_rng(2)
    q = rng.uniform(chain.lower, chain.upper, (number, chain.dof))
    meshes = {v.link: trimesh.load(v.mesh, force="mesh") for v in chain.collisions if v.kind == "mesh"}
    coal_shapes, fcl_shapes = {}, {}
    for link, mesh in meshes.items():
        v, f = np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64)
        model = coal.BVHModelOBBRSS()
        model.beginModel(len(f), len(v))
        model.addVertices(v)
        model.addTriangles(f)
        model.endModel()
        coal_shapes[link] = model
        bvh = fcl.BVHModel()
        bvh.beginModel(len(v), len(f))
        bvh.addSubModel(v, f)
        bvh.endModel()
        fcl_shapes[link] = bvh
    pairs = [(a, b) for a, b in checker.pairs if a in meshes and b in meshes]
    frames = [{link: chain.fk(x, link) for link in meshes} for x in q]
    fcl_objects = {link: fcl.CollisionObject(shape, fcl.Transform()) for link, shape in fcl_shapes.items()}

    def coal_collide() -> None:
        request = coal.CollisionRequest()
        for poses in frames:
            t = {k: coal.Transform3s(p[:3, :3].copy(), p[:3, 3].copy()) for k, p in poses.items()}
            for a, b in pairs:
                coal.collide(coal_shapes[a], t[a], coal_shapes[b], t[b], request, coal.CollisionResult())

    def fcl_collide() -> None:
        request = fcl.CollisionRequest()
        for poses in frames:
            for k, p in poses.items():
                fcl_objects[k].setTransform(fcl.Transform(p[:3, :3].copy(), p[:3, 3].copy()))
            for a, b in pairs:
                fcl.collide(fcl_objects[a], fcl_objects[b], request, fcl.CollisionResult())

    few = frames[: max(1, number // 20)]

    def coal_distance() -> None:
        request = coal.DistanceRequest()
        for poses in few:
            t = {k: coal.Transform3s(p[:3, :3].copy(), p[:3, 3].copy()) for k, p in poses.items()}
            for a, b in pairs:
                r = coal.DistanceResult()
                coal.distance(coal_shapes[a], t[a], coal_shapes[b], t[b], request, r)
                r.getNearestPoint1()

    def fcl_distance() -> None:
        request = fcl.DistanceRequest(enable_nearest_points=True)
        for poses in few:
            for k, p in poses.items():
                fcl_objects[k].setTransform(fcl.Transform(p[:3, :3].copy(), p[:3, 3].copy()))
            for a, b in pairs:
                r = fcl.DistanceResult()
                fcl.distance(fcl_objects[a], fcl_objects[b], request, r)

    t = _alternate(
        {"cc": coal_collide, "fc": fcl_collide, "cd": coal_distance, "fd": fcl_distance}, 1, repeat
    )
    checks = number * len(pairs)
    dchecks = len(few) * len(pairs)
    rows = [
        ("coal 3", f"{t['cc'] / checks * 1e6:.2f}", f"{t['cd'] / dchecks * 1e6:.0f}", _installed("coal")),
        (
            "python-fcl",
            f"{t['fc'] / checks * 1e6:.2f}",
            f"{t['fd'] / dchecks * 1e6:.0f}",
            _installed("python-fcl"),
        ),
    ]
    print(
        table(
            f"narrow phase on the Panda's meshes ({len(pairs)} pairs, Python loop) [µs per pair]",
            ("library", "collide", "distance + closest points", "installed size with dependencies [MB]"),
            rows,
        )
    )


def _installed(dist: str) -> str:
    """Installed size of a distribution and its (transitive) requirements [MB]."""
    seen: set[str] = set()
    stack = [dist]
    total = 0
    skip = {"numpy"}  # robokin needs it anyway
    while stack:
        name = stack.pop().lower().replace("_", "-")
        if name in seen or name in skip:
            continue
        seen.add(name)
        try:
            d = md.distribution(name)
        except md.PackageNotFoundError:
            continue
        for f in d.files or ():
            with contextlib.suppress(OSError):
                total += os.path.getsize(f.locate())
        for req in d.requires or ():
            if "extra ==" in req:
                continue
            stack.append(re.split(r"[\s;<>=~!\[(]", req, maxsplit=1)[0])
    return f"{total / 1e6:.0f} ({', '.join(sorted(seen))})"


def ik_success(count: int) -> None:
    """``collision_free_ik`` on targets ``fk(q)`` of random collision-free q within the limits."""
    from robokin.collision import collision_free_ik
    from robokin.ik import pose_errors

    rows = []
    for name in ARMS:
        chain, checker, _ = _load(name)
        rng = np.random.default_rng(3)
        q = rng.uniform(chain.lower, chain.upper, (4 * count, chain.dof))
        q = q[~checker.in_collision(q)][:count]
        targets = chain.fk(q)
        ok = colliding_success = pose_wrong = 0
        start = time.perf_counter()
        for target in targets:
            result = collision_free_ik(chain, target, None, checker)
            if not result.success:
                continue
            ok += 1
            dp, dw = pose_errors(chain.fk(result.q), target)
            colliding_success += bool(checker.in_collision(result.q))
            pose_wrong += bool(dp > 1e-6 or dw > 1e-6)
        elapsed = (time.perf_counter() - start) / len(targets)
        solver = chain.analytic_solver or "robust"
        rows.append(
            (
                name,
                solver,
                len(targets),
                f"{ok / len(targets):.1%}",
                colliding_success,
                pose_wrong,
                f"{elapsed * 1e3:.1f}",
            )
        )
    print(
        table(
            "collision_free_ik on reachable collision-free targets (fk of random collision-free q)",
            ("arm", "solver", "targets", "success", "colliding successes", "pose off", "ms per target"),
            rows,
        )
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10_000, help="configurations for the agreement check")
    parser.add_argument("--quick", action="store_true", help="fewer configurations and repeats")
    parser.add_argument(
        "--only",
        choices=("agreement", "speed", "narrow", "ik"),
        action="append",
        help="run only these sections (repeatable); agreement, speed and narrow need pinocchio / python-fcl",
    )
    parser.add_argument(
        "--clock",
        choices=tuple(CLOCK),
        default="cpu",
        help="timer of the speed sections: this thread's CPU time (default) or wall time",
    )
    args = parser.parse_args()
    global _clock
    _clock = CLOCK[args.clock]
    run = set(args.only or ("agreement", "speed", "narrow", "ik"))
    if "agreement" in run:
        agreement(1000 if args.quick else args.n, 200 if args.quick else 1000)
    if "speed" in run:
        speed(100 if args.quick else 300, 5 if args.quick else 11)
    if "narrow" in run:
        narrow_phase(50 if args.quick else 200, 5 if args.quick else 9)
    if "ik" in run:
        ik_success(50 if args.quick else 300)


if __name__ == "__main__":
    main()
