"""Survey every chain of example-robot-data's URDFs: which solver ``auto`` uses, and is it right.

For each URDF of the package, each path from the root link (or from the child of a floating
joint) to a leaf link with 5 to 8 moving joints is loaded as a chain and checked on random
in-limit configurations:

* forward kinematics against yourdfpy's own link transforms (worst entry difference);
* ``Chain.ik`` (no seed) on the poses of drawn configurations: successes, false successes (pose
  off by more than 1e-6 or joints outside the limits) and median time;
* ``Chain.ik_all`` on a stack of those poses (or pose by pose where ``auto`` is numerical):
  the solver it uses and the share of drawn configurations among its solutions.

Run from the repository root (needs the ``example-robot-data`` test dependency)::

    python benchmarks/survey_vendor.py [--samples 20] [--match talos ur_description ...]
"""

from __future__ import annotations

import argparse
import statistics
import time
import warnings
from pathlib import Path

import numpy as np
import yourdfpy

import robokin as rk
from robokin.ik._dispatch import complete_solver

try:
    from benchmarks._common import table
except ImportError:  # run as a script from another folder
    from _common import table  # type: ignore[no-redef]

MOVING = ("revolute", "continuous", "prismatic")


def _root() -> Path:
    from tests.third_party import erd_root

    root = erd_root()
    if root is None:
        raise SystemExit("example-robot-data is not installed (pip install example-robot-data)")
    return root


def _chains(urdf: yourdfpy.URDF) -> list[tuple[str, str, int]]:
    """(base, tip, moving joints) of each root-to-leaf path with 5–8 moving joints."""
    parent_joint = {j.child: j for j in urdf.robot.joints}
    has_child = {j.parent for j in urdf.robot.joints}
    found = []
    for leaf in (link.name for link in urdf.robot.links if link.name not in has_child):
        path, link = [], leaf
        while link in parent_joint:
            path.append(parent_joint[link])
            link = parent_joint[link].parent
        base = urdf.base_link
        floating = [i for i, j in enumerate(path) if j.type in ("floating", "planar")]
        if floating:  # the chain starts after the last floating joint
            base, path = path[floating[-1]].child, path[: floating[-1]]
        moving = len({_master(urdf, j.name)[0] for j in path if j.type in MOVING})
        if 5 <= moving <= 8:
            found.append((base, leaf, moving))
    return found


def _master(urdf: yourdfpy.URDF, name: str) -> tuple[str, float, float]:
    """(the joint ``name`` follows at the end of its mimic chain, multiplier, offset).

    A chain that names a missing joint ends at the last joint that exists (robokin refuses it).
    """
    joint, multiplier, offset = urdf.joint_map[name], 1.0, 0.0
    seen = {name}
    while joint.mimic is not None and joint.mimic.joint in urdf.joint_map and joint.mimic.joint not in seen:
        seen.add(joint.mimic.joint)
        offset += multiplier * (joint.mimic.offset or 0.0)
        multiplier *= 1.0 if joint.mimic.multiplier is None else joint.mimic.multiplier
        joint = urdf.joint_map[joint.mimic.joint]
    return joint.name, multiplier, offset


def _cfg(urdf: yourdfpy.URDF, names: tuple[str, ...], row: np.ndarray) -> dict[str, float]:
    """yourdfpy's configuration of chain values (a variable standing in for an off-path master sets it)."""
    cfg = {}
    for name, value in zip(names, row.tolist(), strict=True):
        master, multiplier, offset = _master(urdf, name)
        cfg[master] = (value - offset) / multiplier
    return cfg


def _found(solutions: np.ndarray, q: np.ndarray) -> bool:
    if len(solutions) == 0:
        return False
    gap = np.abs((solutions - q + np.pi) % (2.0 * np.pi) - np.pi).max(axis=-1)
    return bool(gap.min() <= 1e-6)


def survey(samples: int, match: list[str]) -> None:
    root = _root()
    package_dirs = {"example-robot-data": str(root)}
    rows = []
    for path in sorted((root / "robots").rglob("*.urdf")):
        relative = str(path.relative_to(root / "robots"))
        if match and not any(m in relative for m in match):
            continue
        try:
            urdf = yourdfpy.URDF.load(str(path), load_meshes=False, load_collision_meshes=False)
        except Exception as exc:  # a survey reports the failure and goes on
            rows.append([relative, "-", "-", f"yourdfpy: {type(exc).__name__}", "", "", "", "", "", ""])
            continue
        for base, tip, _ in _chains(urdf):
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")  # missing meshes and limits are not the question
                    chain = rk.Chain.from_urdf(path, base, tip, package_dirs=package_dirs)
            except rk.RobokinError as exc:
                rows.append([relative, tip, "-", f"refused: {type(exc).__name__}", "", "", "", "", "", ""])
                continue
            rng = np.random.default_rng(1)
            lo = np.maximum(chain.lower, -np.pi)
            hi = np.minimum(chain.upper, np.pi)
            q = rng.uniform(lo, hi, (samples, chain.dof))
            T = chain.fk(q)
            fk_gap = 0.0
            for row in q[:3]:
                urdf.update_cfg(_cfg(urdf, chain.joint_names, row + 0.5))
                urdf.update_cfg(_cfg(urdf, chain.joint_names, row))
                fk_gap = max(fk_gap, float(np.abs(chain.fk(row) - urdf.get_transform(tip, base)).max()))
            chain.ik(T[0])  # preparation and first-call compilation are not timed
            times, ok, false = [], 0, 0
            for target in T:
                start = time.perf_counter()
                answer = chain.ik(target)
                times.append(time.perf_counter() - start)
                if answer.success:
                    ok += 1
                    off = np.abs(chain.fk(answer.q) - target).max() > 1e-6
                    out = np.any(answer.q < chain.lower - 1e-9) or np.any(answer.q > chain.upper + 1e-9)
                    false += int(off or out)
            every = complete_solver(chain)
            if every is not None:
                batch = chain.ik_all(T)
                complete = np.mean([_found(batch.q[i][batch.valid[i]], q[i]) for i in range(samples)])
            else:
                complete = np.mean([_found(chain.ik_all(T[i]).q, q[i]) for i in range(samples)])
            rows.append(
                [
                    relative,
                    tip,
                    chain.dof,
                    answer.solver,
                    f"{ok}/{samples}",
                    false,
                    f"{1e3 * statistics.median(times):.3f}",
                    every.name if every is not None else "numerical sample",
                    f"{100 * complete:.1f}",
                    f"{fk_gap:.1e}",
                ]
            )
    print(
        table(
            f"example-robot-data chains with 5-8 moving joints ({samples} random in-limit q each)",
            [
                "urdf",
                "tip",
                "dof",
                "ik solver",
                "ik success",
                "false",
                "ik ms",
                "ik_all solver",
                "drawn q found %",
                "FK gap",
            ],
            rows,
        )
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--samples", type=int, default=20, help="random configurations per chain (default 20)"
    )
    parser.add_argument("--match", nargs="*", default=[], help="only URDF paths containing one of these")
    args = parser.parse_args()
    survey(args.samples, args.match)


if __name__ == "__main__":
    main()
