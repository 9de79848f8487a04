"""The general 6R families and the 7-DOF free-joint solver, side by side with EAIK.

Run (EAIK is a peer, never a dependency; it lives in the peers' venv with robokin editable):
``/tmp/peers-venv/bin/python benchmarks/bench_families.py`` (``--quick`` for a smoke run,
``--samples N`` configurations per completeness row, ``--batch N`` poses per batched call).
Without EAIK installed the robokin columns are still measured.

* Timings are medians of repeated runs on a shared machine: read the ratios, measured in the same
  run. ``single`` is one pose, every solution (robokin ``solve_all``; EAIK ``IK``); ``batched`` is
  the time per pose of one call on N poses (robokin ``solve_all_batch``; EAIK ``IK_batched``).
  The UR5 (``ur-type``, robokin's fastest closed form) is timed as a baseline of this machine.
* Arms: a random 6R with a spherical wrist on general positioning axes (robokin
  ``spherical-wrist``), random 6R arms whose last / first two axes meet and no others (robokin
  ``search-wrist-pair`` / ``search-shoulder-pair``, the 1-D search; EAIK where it accepts them),
  the Panda with q7 locked (robokin ``free-joint`` → ``spherical-shoulder``; EAIK
  ``fixed_axes=[(6, q7)]``).
* 7-DOF vendor arms with q7 locked, side by side with EAIK locking the same joint at the same
  value: the Panda and the xArm7 of example-robot-data, the KUKA LBR iiwa 14 R820 of
  roboticstoolbox's data (``rtbdata``, in the peers' venv; its shoulder axes miss each other by
  0.44 mm, so it matches only approximately) and the same iiwa built from its published link
  lengths (exact). EAIK takes one locked value per
  model, so the timed batch shares one value (robokin's batch also takes one value per pose,
  which the completeness rows use). The same arms with the SEW angle as the free parameter
  (robokin ``sew-angle``, where the arm has a spherical shoulder and wrist; EAIK has no
  counterpart). For the 1-D search the robust numerical solver's single solve (one
  answer from a random seed, not every solution) is timed too, the question being whether the
  search could serve ``solver="auto"``.
* ``--search``: only the two 1-D search arms, timed by process CPU time as well as wall time (on
  a shared machine the CPU time is the steadier figure: it leaves out the time spent waiting for
  a core), batched in calls of ``--batch`` poses over ``--samples`` poses, with their completeness.
  Compare trees by alternating runs of each.
* Completeness: for N random in-limit configurations q, the share of poses fk(q) whose
  solutions (at q's own free value for 7-DOF arms) include q to 1e-9 rad and to 1e-6 rad, and the
  largest pose error of any returned solution (measured with ``Chain.fk``).
"""

from __future__ import annotations

import argparse
import sysconfig
from pathlib import Path

import numpy as np

import robokin
import robokin.robots
from benchmarks._common import median_seconds, table
from robokin.ik import get_solver
from robokin.ik.analytic._families import SphericalWrist
from robokin.ik.analytic._redundant import FreeJointSolver
from robokin.ik.analytic._search import ShoulderPairSearch, WristPairSearch

try:  # a peer, for the side-by-side columns only
    from eaik.IK_HP import HPRobot
except ImportError:  # pragma: no cover - robokin's own venv
    HPRobot = None


def random_wrist_arm(rng: np.random.Generator) -> robokin.Chain:
    """A 6R arm: three general positioning axes, then three axes through one wrist centre."""
    centre = rng.normal(size=3) * 0.3
    rows = []
    for j in range(6):
        w = rng.normal(size=3)
        w /= np.linalg.norm(w)
        point = centre if j >= 3 else rng.normal(size=3) * 0.5
        rows.append(np.r_[w, -np.cross(w, point)])
    home = np.eye(4)
    home[:3, 3] = rng.normal(size=3)
    return robokin.Chain.from_screws(np.array(rows), home)


def random_pair_arm(rng: np.random.Generator, end: str) -> robokin.Chain:
    """A 6R arm whose last (``end="wrist"``) or first two axes meet at one point; the rest general."""
    point = rng.normal(size=3) * 0.3
    rows = []
    for j in range(6):
        w = rng.normal(size=3)
        w /= np.linalg.norm(w)
        meets = j >= 4 if end == "wrist" else j < 2
        on = point if meets else rng.normal(size=3) * 0.5
        rows.append(np.r_[w, -np.cross(w, on)])
    home = np.eye(4)
    home[:3, 3] = rng.normal(size=3)
    return robokin.Chain.from_screws(np.array(rows), home)


def eaik_model(chain: robokin.Chain, fixed: list[tuple[int, float]] | None = None):  # -> HPRobot
    """EAIK's (H, P) form of the chain (joint axes and offsets between points on them)."""
    screws = np.asarray(chain.screws_space)
    w = screws[:, :3]
    points = np.cross(w, screws[:, 3:])
    P = np.diff(np.vstack((np.zeros(3), points, chain.home[:3, 3])), axis=0)
    return HPRobot(w.copy(), P.copy(), fixed_axes=fixed)


def eaik_target(chain: robokin.Chain, T: np.ndarray) -> np.ndarray:
    """EAIK's end-effector frame has the base orientation at home: T with M's rotation removed."""
    out = np.array(T, dtype=np.float64)
    out[..., :3, :3] = out[..., :3, :3] @ chain.home[:3, :3].T
    return out


def iiwa_published() -> robokin.Chain:
    """The KUKA LBR iiwa 14 R820 from its published link lengths (0.36, 0.42, 0.4, 0.126 m): a SEW arm."""
    z, y = np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 0.0])
    axes = [z, y, z, -y, z, y, z]
    points = [(0, 0, 0.36)] * 3 + [(0, 0, 0.78)] + [(0, 0, 1.18)] * 3
    screws = np.array([np.r_[w, -np.cross(w, p)] for w, p in zip(axes, points, strict=True)])
    home = np.eye(4)
    home[2, 3] = 1.306
    limit = np.radians([170, 120, 170, 120, 170, 120, 175])
    return robokin.Chain.from_screws(screws, home, lower=-limit, upper=limit)


def vendor_arms() -> list[tuple[str, robokin.Chain]]:
    """The 7-DOF vendor arms found on this machine (and the iiwa from its datasheet): ``(name, chain)``."""
    arms = [("iiwa 14 (published lengths)", iiwa_published())]
    for key in ("purelib", "platlib"):  # example-robot-data's files (as tests/third_party.py finds them)
        root = Path(sysconfig.get_paths()[key]) / "cmeel.prefix" / "share" / "example-robot-data"
        if root.is_dir():
            break
    if root.is_dir():
        dirs = {"example-robot-data": str(root)}
        for name, urdf, base, tip in (
            ("panda (erd)", "panda_description/urdf/panda.urdf", "panda_link0", "panda_link8"),
            ("xarm7 (erd)", "xarm_description/urdf/xarm7.urdf", None, "link_eef"),
        ):
            path = root / "robots" / urdf
            arms.append((name, robokin.Chain.from_urdf(path, base, tip, package_dirs=dirs)))
    try:
        import rtbdata  # roboticstoolbox's robot files, a peer's data
    except ImportError:  # pragma: no cover - robokin's own venv
        return arms
    iiwa = Path(rtbdata.__file__).parent / "xacro/kuka_description/kuka_lbr_iiwa/urdf/lbr_iiwa_14_r820.urdf"
    if iiwa.exists():
        arms.append(("iiwa 14 (rtbdata)", robokin.Chain.from_urdf(iiwa, "base_link", "tool0")))
    return arms


def locked_rows(n_batch: int, repeat: int, rng: np.random.Generator) -> list[tuple[str, ...]]:
    """Single and batched times of the vendor 7-DOF arms with q7 locked, robokin vs EAIK."""
    rows = []
    for name, chain in vendor_arms():
        solver = FreeJointSolver.for_chain(chain, free_joint=6)
        lo, hi = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)
        q = rng.uniform(lo, hi, (n_batch, chain.dof))
        value = float(q[0, 6])
        q[:, 6] = value  # one locked value for the batch (EAIK's model locks one)
        T = chain.fk(q)
        values = np.full(n_batch, value)
        one = median_seconds(
            lambda s=solver, t=T[0], x=value: s.solve_all(t, free=x), number=20, repeat=repeat
        )
        many = median_seconds(
            lambda s=solver, t=T, x=values: s.solve_all_batch(t, x), number=1, repeat=repeat
        )
        peer_one = peer_many = float("nan")
        if HPRobot is not None:
            try:
                model = eaik_model(chain, [(6, value)])
                target = eaik_target(chain, T)
                model.IK(target[0])
            except RuntimeError:  # EAIK has no decomposition for this geometry
                model = None
            if model is not None:
                peer_one = median_seconds(lambda m=model, t=target[0]: m.IK(t), number=20, repeat=repeat)
                peer_many = (
                    median_seconds(lambda m=model, t=list(target): m.IK_batched(t), number=1, repeat=repeat)
                    / n_batch
                )
        rows.append(
            (
                f"{name}, q7 fixed ({solver.inner.name})",
                f"{one * 1e6:.0f}",
                f"{peer_one * 1e6:.0f}",
                f"{one / peer_one:.1f}" if peer_one == peer_one else "-",
                f"{many / n_batch * 1e6:.1f}",
                f"{peer_many * 1e6:.1f}",
                f"{many / n_batch / peer_many:.2f}" if peer_many == peer_many else "-",
            )
        )
    return rows


def completeness(chain, solve_batch, rng, samples: int, free: int | None = None):
    lo, hi = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)
    q = rng.uniform(lo, hi, (samples, chain.dof))
    T = chain.fk(q)
    batch = solve_batch(T, q[:, free]) if free is not None else solve_batch(T)
    strict = loose = 0
    worst = 0.0
    for i in range(samples):
        rows = batch.q[i][batch.valid[i]]
        if len(rows):
            gap = np.abs((rows - q[i] + np.pi) % (2 * np.pi) - np.pi).max(axis=1).min()
            strict += gap <= 1e-9
            loose += gap <= 1e-6
            worst = max(worst, float(np.abs(chain.fk(rows) - T[i]).max()))
    return 100.0 * strict / samples, 100.0 * loose / samples, worst


def search_rows(samples: int, n_batch: int) -> None:
    """The 1-D search alone: per pose batched and single (wall and CPU [µs], medians), completeness."""
    import time

    rng = np.random.default_rng(0)
    random_wrist_arm(rng)  # the arms of the full run (same seeds)
    arms = (
        ("random 6R, wrist pair (1-D search)", WristPairSearch, random_pair_arm(rng, "wrist")),
        ("random 6R, shoulder pair (1-D search)", ShoulderPairSearch, random_pair_arm(rng, "shoulder")),
    )
    rows = []
    for name, cls, chain in arms:
        solver = cls.for_chain(chain)
        lo, hi = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)
        q = np.random.default_rng(1).uniform(lo, hi, (samples, chain.dof))
        T = chain.fk(q)
        solver.solve_all_batch(T[:2])
        wall, cpu = time.perf_counter(), time.process_time()
        batches = [solver.solve_all_batch(T[i : i + n_batch]) for i in range(0, samples, n_batch)]
        wall, cpu = (time.perf_counter() - wall) / samples, (time.process_time() - cpu) / samples
        single_wall, single_cpu = [], []
        for t in T[:200]:
            w0, c0 = time.perf_counter(), time.process_time()
            solver.solve_all(t)
            single_wall.append(time.perf_counter() - w0)
            single_cpu.append(time.process_time() - c0)
        strict = 0
        for b, batch in enumerate(batches):
            for i in range(batch.q.shape[0]):
                found = batch.q[i][batch.valid[i]]
                gap = np.abs((found - q[b * n_batch + i] + np.pi) % (2 * np.pi) - np.pi)
                strict += len(found) > 0 and gap.max(axis=1).min() <= 1e-9
        rows.append(
            (
                name,
                f"{wall * 1e6:.0f}",
                f"{cpu * 1e6:.0f}",
                f"{np.median(single_wall) * 1e6:.0f}",
                f"{np.median(single_cpu) * 1e6:.0f}",
                f"{100.0 * strict / samples:.2f}",
            )
        )
    print(
        table(
            f"The 1-D search: per pose of batches of {n_batch} over {samples} poses, single (median of 200) "
            "[µs], completeness [%]",
            ("arm", "batched wall", "batched CPU", "single wall", "single CPU", "q found to 1e-9 rad"),
            rows,
        )
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a smoke run: few samples and repeats")
    parser.add_argument("--samples", type=int, default=2000, help="configurations per completeness row")
    parser.add_argument("--batch", type=int, default=1000, help="poses per batched call")
    parser.add_argument("--search", action="store_true", help="only the 1-D search rows (CPU and wall time)")
    args = parser.parse_args()
    if args.search:
        search_rows(args.samples, args.batch)
        return
    samples, n_batch, repeat = (200, 100, 3) if args.quick else (args.samples, args.batch, 7)
    rng = np.random.default_rng(0)

    arm = random_wrist_arm(rng)
    panda = robokin.robots.load("panda")
    ur5 = robokin.robots.load("ur5")
    wrist = SphericalWrist.for_chain(arm)
    free = FreeJointSolver.for_chain(panda)
    ur = get_solver("ur-type").for_chain(ur5)
    wrist_pair_arm, shoulder_pair_arm = random_pair_arm(rng, "wrist"), random_pair_arm(rng, "shoulder")
    wrist_pair = WristPairSearch.for_chain(wrist_pair_arm)
    shoulder_pair = ShoulderPairSearch.for_chain(shoulder_pair_arm)

    rows = []
    robust_rows = []
    for name, chain, solver, q_free in (
        ("ur5 (baseline)", ur5, ur, None),
        ("random 6R, spherical wrist", arm, wrist, None),
        ("random 6R, wrist pair (1-D search)", wrist_pair_arm, wrist_pair, None),
        ("random 6R, shoulder pair (1-D search)", shoulder_pair_arm, shoulder_pair, None),
        ("panda, q7 fixed", panda, free, 6),
    ):
        lo, hi = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)
        q = rng.uniform(lo, hi, (n_batch, chain.dof))
        T = chain.fk(q)
        if q_free is None:
            one = median_seconds(lambda s=solver, t=T[0]: s.solve_all(t), number=20, repeat=repeat)
            many = median_seconds(lambda s=solver, t=T: s.solve_all_batch(t), number=1, repeat=repeat)
        else:
            v = q[:, q_free]
            one = median_seconds(
                lambda s=solver, t=T[0], x=v[0]: s.solve_all(t, free=x), number=20, repeat=repeat
            )
            many = median_seconds(lambda s=solver, t=T, x=v: s.solve_all_batch(t, x), number=1, repeat=repeat)
        if "1-D search" in name:
            robust = get_solver("robust").for_chain(chain)
            seeds = rng.uniform(-np.pi, np.pi, (n_batch, chain.dof))
            nearest = median_seconds(
                lambda s=solver, t=T[0], x=seeds[0]: s.solve(t, x), number=20, repeat=repeat
            )
            numeric = median_seconds(
                lambda s=robust, t=T[0], x=seeds[0]: s.solve(t, x), number=5, repeat=repeat
            )
            robust_rows.append(
                (name, f"{nearest * 1e6:.0f}", f"{numeric * 1e6:.0f}", f"{nearest / numeric:.2f}")
            )
        peer_one = peer_many = float("nan")
        if HPRobot is not None and name != "ur5 (baseline)":
            fixed = None if q_free is None else [(q_free, float(q[0, q_free]))]
            try:
                model = eaik_model(chain, fixed)
                target = eaik_target(chain, T)
                model.IK(target[0])
            except RuntimeError:  # EAIK has no decomposition for this geometry
                model = None
            if model is not None:
                peer_one = median_seconds(lambda m=model, t=target[0]: m.IK(t), number=20, repeat=repeat)
                if q_free is None:
                    peer_many = (
                        median_seconds(
                            lambda m=model, t=list(target): m.IK_batched(t), number=1, repeat=repeat
                        )
                        / n_batch
                    )
        rows.append(
            (
                name,
                f"{one * 1e6:.0f}",
                f"{peer_one * 1e6:.0f}",
                f"{one / peer_one:.1f}" if peer_one == peer_one else "-",
                f"{many / n_batch * 1e6:.1f}",
                f"{peer_many * 1e6:.1f}",
                f"{many / n_batch / peer_many:.2f}" if peer_many == peer_many else "-",
            )
        )
    rows += locked_rows(n_batch, repeat, rng)
    print(
        table(
            f"Every solution of one pose / per pose of a batch of {n_batch} [µs] (medians)",
            ("arm", "robokin single", "EAIK single", "ratio", "robokin batched", "EAIK batched", "ratio"),
            rows,
        )
    )
    print()
    print(
        table(
            "The 1-D search as solve(T, q0) (nearest of every solution) vs the robust numerical solver "
            "(one answer from a random seed) [µs] (medians)",
            ("arm", "search solve", "robust solve", "ratio"),
            robust_rows,
        )
    )
    print()

    rows = []
    arms = [
        ("random 6R, spherical wrist", arm, wrist.solve_all_batch, None),
        ("random 6R, wrist pair (1-D search)", wrist_pair_arm, wrist_pair.solve_all_batch, None),
        ("random 6R, shoulder pair (1-D search)", shoulder_pair_arm, shoulder_pair.solve_all_batch, None),
    ]
    for name in ("panda", "wam"):
        chain = robokin.robots.load(name)
        solver = FreeJointSolver.for_chain(chain)
        arms.append(
            (
                f"{name} (bundled), q{solver.free_joint + 1} at drawn value",
                chain,
                solver.solve_all_batch,
                solver.free_joint,
            )
        )
    sew_rows = []
    for name, chain in vendor_arms():
        solver = FreeJointSolver.for_chain(chain, free_joint=6)
        arms.append((f"{name}, q7 at drawn value", chain, solver.solve_all_batch, 6))
        try:
            sew = get_solver("sew-angle").for_chain(chain)
        except robokin.ik.NotApplicable as exc:
            sew_rows.append((name, "-", "-", "-", f"not a SEW arm: {exc.reason[:60]}"))
            continue
        lo, hi = np.maximum(chain.lower, -np.pi), np.minimum(chain.upper, np.pi)
        q = rng.uniform(lo, hi, (samples, chain.dof))
        T, psi = chain.fk(q), sew.sew_angle(q)
        one = median_seconds(lambda s=sew, t=T[0], x=psi[0]: s.solve_all(t, free=x), number=20, repeat=repeat)
        many = median_seconds(
            lambda s=sew, t=T[:n_batch], x=psi[:n_batch]: s.solve_all_batch(t, x), number=1, repeat=repeat
        )
        batch = sew.solve_all_batch(T, psi)
        gaps = [
            np.abs((batch.q[i][batch.valid[i]] - q[i] + np.pi) % (2 * np.pi) - np.pi).max(axis=1).min()
            if batch.valid[i].any()
            else np.inf
            for i in range(samples)
        ]
        strict = 100.0 * np.mean(np.array(gaps) <= 1e-9)
        sew_rows.append(
            (name, f"{one * 1e6:.0f}", f"{many / n_batch * 1e6:.1f}", f"{strict:.2f}", sew.match_note[-60:])
        )
    for name, chain, solve, j in arms:
        strict, loose, worst = completeness(chain, solve, rng, samples, j)
        rows.append((name, f"{strict:.2f}", f"{loose:.2f}", f"{worst:.1e}"))
    print(
        table(
            f"Completeness over {samples} random in-limit configurations",
            ("arm", "q found to 1e-9 rad [%]", "to 1e-6 rad [%]", "worst pose error"),
            rows,
        )
    )
    print()
    print(
        table(
            f"SEW angle as the free parameter (sew-angle): every solution at the drawn q's angle; "
            f"single [µs], per pose of a batch of {n_batch} [µs], completeness over {samples} [%]",
            ("arm", "single", "batched", "q found to 1e-9 rad [%]", "note"),
            sew_rows,
        )
    )


if __name__ == "__main__":
    main()
