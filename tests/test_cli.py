"""The ``robokin`` command, run as a separate process: outputs parsed and checked against the library.

The commands of one test module are started side by side (a few at a time) by one fixture, since
most of their cost is the start of a Python process; each test then checks its own result.
Usage errors are also checked in-process through :func:`robokin.cli.main`, which is faster.
"""

from __future__ import annotations

import base64
import json
import os
import pty
import re
import socket
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlparse

import numpy as np
import pytest

import robokin.robots
from robokin.cli import main
from robokin.ik import pose_errors

ROOT = Path(__file__).resolve().parents[1]
TOOL_URDF = ROOT / "examples" / "data" / "arm_with_tool.urdf"
TIMEOUT = 600.0  # a hang guard: a first run on an empty numba cache compiles the solvers (minutes)


def _command() -> list[str]:
    """The installed console script next to this interpreter, else the module itself."""
    script = Path(sys.executable).with_name("robokin")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "robokin.cli"]


def _environment() -> dict[str, str]:
    env = dict(os.environ)
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "BROWSER"):  # never open a browser from the tests
        env.pop(name, None)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


@dataclass(frozen=True)
class Run:
    args: tuple[str, ...]
    returncode: int
    stdout: str
    stderr: str


def _run(args: tuple[str, ...], cwd: Path, stderr_tty: bool = False) -> Run:
    if not stderr_tty:
        done = subprocess.run(
            [*_command(), *args], cwd=cwd, env=_environment(), capture_output=True, text=True, timeout=TIMEOUT
        )
        return Run(args, done.returncode, done.stdout, done.stderr)
    leader, follower = pty.openpty()
    try:
        proc = subprocess.run(
            [*_command(), *args], cwd=cwd, env=_environment(), stdout=subprocess.PIPE, stderr=follower,
            timeout=TIMEOUT, text=True,
        )  # fmt: skip
        os.close(follower)
        follower = -1
        chunks = []
        while True:
            try:
                chunk = os.read(leader, 4096)
            except OSError:  # the terminal is closed once the child has exited and all is read
                break
            if not chunk:
                break
            chunks.append(chunk)
    finally:
        if follower >= 0:
            os.close(follower)
        os.close(leader)
    return Run(args, proc.returncode, proc.stdout, b"".join(chunks).decode())


# Targets for `ik --targets`: x, y, z, roll, pitch, yaw [m, rad]; the last row is out of reach.
TARGET_ROWS = [
    (0.30, 0.20, 0.50, 0.0, 3.0, 0.0),
    (0.40, -0.10, 0.60, 0.1, 2.8, 0.2),
    (0.20, 0.35, 0.30, -0.3, 2.9, 1.0),
]
UNREACHABLE_ROW = (5.0, 0.0, 0.0, 0.0, 0.0, 0.0)
Q_PUMA = (0.3, -0.2, 0.4, 0.5, -0.6, 0.7)
Q_STANFORD_DEG = (20.0, -30.0, 0.6, 40.0, 50.0, -60.0)  # joint 3 is prismatic [m]


def _cases(tmp: Path) -> dict[str, tuple[tuple[str, ...], bool]]:
    """Name → (arguments, stderr on a terminal)."""
    rows = "x,y,z,roll,pitch,yaw\n" + "".join(",".join(map(str, r)) + "\n" for r in TARGET_ROWS)
    (tmp / "targets.csv").write_text(rows + "# a comment line\n\n")
    (tmp / "with_unreachable.csv").write_text(rows + ",".join(map(str, UNREACHABLE_ROW)) + "\n")
    (tmp / "broken.urdf").write_text('<robot name="broken"><link name="a"/>')
    q = tuple(map(str, Q_PUMA))
    return {
        "help": (("--help",), False),
        "robots": (("robots",), False),
        "robots_solvers": (("robots", "--solvers"), False),
        "info_ur5": (("info", "ur5", "--digits", "9"), False),
        "info_urdf": (("info", str(TOOL_URDF), "--tip", "tool_tip"), False),
        "fk_puma": (("fk", "puma560", *q, "--digits", "10"), False),
        "ik_all_puma": (
            ("ik", "puma560", "--matrix", *_matrix_args(_puma_target()), "--all", "--digits", "10"),
            False,
        ),
        "ik_targets": (("ik", "puma560", "--targets", str(tmp / "targets.csv")), False),
        "ik_targets_tty": (
            ("ik", "ur5", "--targets", str(tmp / "targets.csv"), "--output", str(tmp / "out.csv")),
            True,
        ),
        "ik_targets_unreachable": (("ik", "panda", "--targets", str(tmp / "with_unreachable.csv")), False),
        "view_serve": (("view", "planar2r", "--no-browser", "--seconds", "1"), False),
        "demo_html": (("demo", "--html", str(tmp / "demo.html")), False),
        "error_robot": (("fk", "pumaa", "0"), False),
        "error_urdf": (("info", str(tmp / "broken.urdf")), False),
        "error_unreachable": (("ik", "puma560", "--xyz", "5", "0", "0"), False),
        "error_verbose": (("fk", "puma560", "0.1", "--verbose"), False),
    }


def _puma_target() -> np.ndarray:
    return robokin.robots.load("puma560").fk(np.array(Q_PUMA))


def _matrix_args(T: np.ndarray) -> tuple[str, ...]:
    return tuple(repr(float(x)) for x in T.ravel())


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Run]:
    tmp = tmp_path_factory.mktemp("cli")
    cases = _cases(tmp)

    def start(item: tuple[str, tuple[tuple[str, ...], bool]]) -> tuple[str, Run]:
        name, (args, tty) = item
        return name, _run(args, tmp, tty)

    with ThreadPoolExecutor(max_workers=4) as pool:
        results = dict(pool.map(start, cases.items()))
    results["_tmp"] = Run((), 0, str(tmp), "")
    return results


def _ok(run: Run) -> Run:
    assert run.returncode == 0, f"robokin {' '.join(run.args)} failed:\n{run.stderr}"
    assert "Traceback" not in run.stderr
    return run


def _main(argv: list[str], capsys: pytest.CaptureFixture[str]) -> Run:
    """Run the command line in this process (faster than a new one)."""
    try:
        status = main(argv)
    except SystemExit as exc:  # argparse's --help and usage errors
        status = int(exc.code or 0)
    captured = capsys.readouterr()
    return Run(tuple(argv), status, captured.out, captured.err)


def _floats(text: str) -> list[float]:
    return [float(x) for x in re.findall(r"[-+]?\d+\.\d+(?:e[-+]?\d+)?", text)]


def _block(text: str, title: str, rows: int) -> list[str]:
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(title))
    return lines[start + 1 : start + 1 + rows]


def _solution_rows(text: str, chain: robokin.Chain) -> tuple[list[str], np.ndarray, list[str]]:
    """(labels, (k, n) joint values, in_limits column) of a solutions table."""
    lines = text.splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("#  label"))
    labels, values, limits = [], [], []
    for line in lines[head + 1 :]:
        cells = line.split()
        if not cells or not cells[0].isdigit():
            break
        labels.append(cells[1])
        values.append([float(c) for c in cells[2 : 2 + chain.dof]])
        limits.append(cells[4 + chain.dof])
    return labels, np.array(values), limits


# ---------------------------------------------------------------------------- commands


def test_help_lists_every_command(runs: dict[str, Run]) -> None:
    text = _ok(runs["help"]).stdout
    for command in ("robots", "info", "links", "fk", "ik", "view", "demo"):
        assert re.search(rf"^\s+{command}\s", text, re.MULTILINE), command


@pytest.mark.parametrize("command", ["robots", "info", "links", "fk", "ik", "view", "demo"])
def test_every_command_has_help(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    run = _ok(_main([command, "--help"], capsys))
    assert run.stdout.startswith(f"usage: robokin {command}")
    if command == "ik":
        for option in (
            "--xyz",
            "--rpy",
            "--quat",
            "--matrix",
            "--targets",
            "--all",
            "--position",
            "--solver",
            "--q0",
            "--deg",
        ):
            assert option in run.stdout


def test_robots_lists_the_bundled_models(runs: dict[str, Run]) -> None:
    lines = _ok(runs["robots"]).stdout.splitlines()
    detailed = _ok(runs["robots_solvers"]).stdout.splitlines()
    assert [line.split()[0] for line in lines] == list(robokin.robots.names())
    for line, long in zip(lines, detailed, strict=True):
        name, dof, joints = line.split()
        chain = robokin.robots.load(name)
        assert dof == f"dof={chain.dof}"
        assert joints == "joints=" + "".join(
            "R" if t is robokin.JointType.REVOLUTE else "P" for t in chain.joint_types
        )
        assert long.split() == [name, dof, joints, f"analytic={chain.analytic_solver or '-'}"]


def test_robots_imports_no_urdf_reader_solver_or_viewer() -> None:
    # `robokin robots` reads the files with the standard library: a quick start (issue 16.6)
    code = (
        "import sys, io; from robokin.cli import main; main(['robots']); "
        "print(sorted(m for m in sys.modules if m.split('.')[0] in "
        "('yourdfpy', 'trimesh', 'scipy', 'lxml', 'networkx') or m.startswith(('robokin.ik', 'robokin.viz', "
        "'robokin._urdf'))))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=_environment(), timeout=TIMEOUT
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[]"


def test_import_robokin_is_light() -> None:
    code = (
        "import sys, robokin; print(sorted(m for m in sys.modules if m.split('.')[0] in "
        "('yourdfpy', 'trimesh', 'scipy', 'lxml', 'networkx', 'meshcat') "
        "or m.startswith(('robokin.viz', 'robokin.cli'))))"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=_environment(), timeout=TIMEOUT
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_registry_names_one_module_per_command() -> None:
    import importlib

    from robokin.cli import COMMANDS

    names = [c.name for c in COMMANDS]
    assert len(set(names)) == len(names)
    for command in COMMANDS:
        module = importlib.import_module(command.module)
        assert callable(module.configure)
        assert callable(module.run)


def test_ik_position_only(capsys: pytest.CaptureFixture[str]) -> None:
    run = _ok(_main(["ik", "panda", "--position", "0.3", "0.2", "0.5", "--digits", "10"], capsys))
    chain = robokin.robots.load("panda")
    _, q, _ = _solution_rows(run.stdout, chain)
    np.testing.assert_allclose(chain.fk(q[0])[:3, 3], [0.3, 0.2, 0.5], atol=1e-6)
    bad = _main(["ik", "panda", "--position", "0.3", "0.2", "0.5", "--rpy", "0", "0", "0"], capsys)
    assert bad.returncode == 2
    assert "--position" in bad.stderr


def test_unreachable_target_is_one_line_naming_the_flags(capsys: pytest.CaptureFixture[str]) -> None:
    run = _main(["ik", "panda", "--xyz", "5", "0", "0"], capsys)
    assert run.returncode == 2
    assert run.stdout == ""
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].count("iterations") == 1
    assert "best attempt misses by" in lines[0]
    assert "--q0" in lines[0]
    run = _main(["fk", "puma560", *["0"] * 6, "--tip", "tool"], capsys)
    assert "--tip 'tool'" in run.stderr
    assert "tip=" not in run.stderr
    run = _main(["fk", "puma560", *["0"] * 6, "--link", "tol0"], capsys)
    assert "--link 'tol0'" in run.stderr
    run = _main(
        ["ik", "puma560", "--matrix", *(str(x) for x in (1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 2))],
        capsys,
    )
    assert "--matrix is not a homogeneous transform" in run.stderr


def test_info_prints_screws_home_and_solver_report(runs: dict[str, Run]) -> None:
    text = _ok(runs["info_ur5"]).stdout
    chain = robokin.robots.load("ur5")
    for title, expected in (("space screws", chain.screws_space), ("body screws", chain.screws_body)):
        rows = _block(text, title, 7)[1:]  # a header line, then one row per joint
        assert [r.split()[0] for r in rows] == list(chain.joint_names)
        np.testing.assert_allclose([[float(x) for x in r.split()[1:]] for r in rows], expected, atol=1e-9)
    home = [[float(x) for x in r.split()] for r in _block(text, "home pose M", 4)]
    np.testing.assert_allclose(home, chain.home, atol=1e-9)
    limits = _block(text, "joints [", 7)[1:]
    np.testing.assert_allclose([float(r.split()[2]) for r in limits], chain.lower, atol=1e-9)
    np.testing.assert_allclose([float(r.split()[3]) for r in limits], chain.upper, atol=1e-9)
    assert "analytic solver: ur-type" in text
    for match in chain.solver_report():
        line = next(x for x in text.splitlines() if x.split()[:1] == [match.name])
        assert line.split()[1] == ("matched" if match.matched else "no")


def test_info_loads_a_urdf_file_with_a_chosen_tip(runs: dict[str, Run]) -> None:
    text = _ok(runs["info_urdf"]).stdout
    assert "tip link: tool_tip" in text
    assert "Chain(dof=3" in text


def _pose_block(text: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(matrix, position, rpy, quaternion) printed by fk."""
    lines = text.splitlines()
    matrix = np.array([[float(x) for x in line.split()] for line in lines[1:5]])
    position = np.array(_floats(next(x for x in lines if x.startswith("position"))))
    rpy = np.array(_floats(next(x for x in lines if x.startswith("rpy")).split(":")[1]))
    quaternion = np.array(_floats(next(x for x in lines if x.startswith("quaternion")).split(":")[1]))
    return matrix, position, rpy, quaternion


def _rotation_from_rpy(r: float, p: float, y: float) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw, Rz(y) Ry(p) Rx(r), written out by hand."""
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


def _rotation_from_quaternion(w: float, x: float, y: float, z: float) -> np.ndarray:
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def test_fk_prints_the_library_pose_and_consistent_rpy_and_quaternion(runs: dict[str, Run]) -> None:
    matrix, position, rpy, quaternion = _pose_block(_ok(runs["fk_puma"]).stdout)
    expected = robokin.robots.load("puma560").fk(np.array(Q_PUMA))
    np.testing.assert_allclose(matrix, expected, atol=1e-9)
    np.testing.assert_allclose(position, expected[:3, 3], atol=1e-9)
    np.testing.assert_allclose(_rotation_from_rpy(*rpy), expected[:3, :3], atol=1e-9)
    assert quaternion[0] >= 0.0
    np.testing.assert_allclose(_rotation_from_quaternion(*quaternion), expected[:3, :3], atol=1e-9)


def test_fk_degrees_convert_revolute_joints_only(capsys: pytest.CaptureFixture[str]) -> None:
    run = _main(["fk", "stanford", *map(str, Q_STANFORD_DEG), "--deg", "--digits", "10"], capsys)
    matrix, _, rpy_deg, _ = _pose_block(_ok(run).stdout)
    q = np.array(Q_STANFORD_DEG)
    q[[0, 1, 3, 4, 5]] = np.radians(q[[0, 1, 3, 4, 5]])
    expected = robokin.robots.load("stanford").fk(q)
    np.testing.assert_allclose(matrix, expected, atol=1e-9)
    np.testing.assert_allclose(_rotation_from_rpy(*np.radians(rpy_deg)), expected[:3, :3], atol=1e-8)


def test_ik_all_prints_every_branch_and_each_reproduces_the_target(runs: dict[str, Run]) -> None:
    run = _ok(runs["ik_all_puma"])
    chain = robokin.robots.load("puma560")
    target = _puma_target()
    labels, q, limits = _solution_rows(run.stdout, chain)
    library = chain.ik_all(target)
    assert len(labels) == len(library) == 8
    assert sorted(labels) == sorted("/".join(label) for label in library.labels)
    position_error, orientation_error = pose_errors(chain.fk(q), np.broadcast_to(target, (8, 4, 4)))
    assert position_error.max() < 1e-9
    assert orientation_error.max() < 1e-8
    inside = np.all((q >= chain.lower - 1e-9) & (q <= chain.upper + 1e-9), axis=1)
    assert limits == ["yes" if ok else "no" for ok in inside]
    # The configuration the target came from is one of them.
    assert np.abs(q - np.array(Q_PUMA)).max(axis=1).min() < 1e-9


def test_ik_single_target_in_degrees(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["ik", "ur5", "--xyz", "0.3", "-0.2", "0.4", "--rpy", "180", "0", "45", "--deg"]
    run = _ok(_main(argv, capsys))
    chain = robokin.robots.load("ur5")
    _, q_deg, limits = _solution_rows(run.stdout, chain)
    target = np.eye(4)
    target[:3, :3] = _rotation_from_rpy(np.pi, 0.0, np.pi / 4)
    target[:3, 3] = (0.3, -0.2, 0.4)
    position_error, orientation_error = pose_errors(chain.fk(np.radians(q_deg[0])), target)
    assert position_error < 1e-5  # 6 printed decimals of degrees
    assert orientation_error < 1e-5
    assert limits == ["yes"]
    assert "solver 'ur-type'" in run.stdout


def test_ik_numerical_solver_with_a_quaternion(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["ik", "panda", "--xyz", "0.4", "0.2", "0.5", "--quat", "0", "1", "0", "0", "--digits", "10"]
    run = _ok(_main(argv, capsys))
    chain = robokin.robots.load("panda")
    _, q, _ = _solution_rows(run.stdout, chain)
    target = np.eye(4)
    target[:3, :3] = _rotation_from_quaternion(0.0, 1.0, 0.0, 0.0)
    target[:3, 3] = (0.4, 0.2, 0.5)
    position_error, orientation_error = pose_errors(chain.fk(q[0]), target)
    assert position_error < 1e-6
    assert orientation_error < 1e-6
    assert "solver 'robust'" in run.stdout


def test_ik_snaps_a_rounded_rotation_and_says_so(capsys: pytest.CaptureFixture[str]) -> None:
    # A PUMA pose rounded to four decimals, as one would type it.
    T = _puma_target()
    rounded = [f"{x:.4f}" for x in T[:3].ravel()] + ["0", "0", "0", "1"]
    run = _ok(_main(["ik", "puma560", "--matrix", *rounded, "--all", "--digits", "10"], capsys))
    assert "not exactly a rotation" in run.stderr
    chain = robokin.robots.load("puma560")
    _, q, _ = _solution_rows(run.stdout, chain)
    snapped = np.array([float(x) for x in rounded]).reshape(4, 4)
    u, _, vt = np.linalg.svd(snapped[:3, :3])
    snapped[:3, :3] = u @ vt
    for row in q:
        position, angle = pose_errors(chain.fk(row), snapped)
        assert position < 1e-8
        assert angle < 1e-8
    assert np.abs(q - np.array(Q_PUMA)).max(axis=1).min() < 5e-3  # the configuration it came from


def test_ik_of_the_books_rounded_planar_target(capsys: pytest.CaptureFixture[str]) -> None:
    # MR Example 6.1's T_sd, to the book's three decimals: a 2R arm meets its position exactly but
    # its orientation only to ~2e-5 rad, so the full pose is not reached within the tolerances
    # (one success contract: a 4x4 target is the full pose); the position alone has both branches.
    rounded = [str(x) for x in (-0.5, -0.866, 0, 0.366, 0.866, -0.5, 0, 1.366, 0, 0, 1, 0, 0, 0, 0, 1)]
    run = _main(["ik", "planar2r", "--matrix", *rounded, "--all", "--digits", "10"], capsys)
    assert run.returncode == 2
    assert "not exactly a rotation" in run.stderr
    miss = re.search(r"no IK solution within the tolerances: .* misses by (\S+) m, (\S+) rad", run.stderr)
    assert miss is not None, run.stderr
    assert float(miss.group(1)) < 1e-9
    assert 1e-6 < float(miss.group(2)) < 1e-4
    run = _ok(
        _main(["ik", "planar2r", "--position", "0.366", "1.366", "0", "--all", "--digits", "10"], capsys)
    )
    chain = robokin.robots.load("planar2r")
    _, q, _ = _solution_rows(run.stdout, chain)
    assert len(q) == 2
    # MR Example 6.1's goal, (30°, 90°), is one of the two solutions (to the matrix's 3 decimals).
    assert np.abs(np.degrees(q) - [30.0, 90.0]).max(axis=1).min() < 0.05


def test_all_with_a_position_needs_a_finite_solution_set(capsys: pytest.CaptureFixture[str]) -> None:
    run = _main(
        ["ik", "puma560", "--position", "0.3", "0.2", "0.4", "--all", "--solver", "puma-type"], capsys
    )
    assert run.returncode == 2
    assert "--all with --position needs a finite set of solutions" in run.stderr


def _targets_from_rows(rows: list[tuple[float, ...]]) -> np.ndarray:
    out = np.tile(np.eye(4), (len(rows), 1, 1))
    for i, (x, y, z, r, p, yaw) in enumerate(rows):
        out[i, :3, :3] = _rotation_from_rpy(r, p, yaw)
        out[i, :3, 3] = (x, y, z)
    return out


def _read_csv(text: str, chain: robokin.Chain) -> tuple[np.ndarray, np.ndarray]:
    lines = text.strip().splitlines()
    assert lines[0].split(",") == [
        "row", *chain.joint_names, "success", "position_error", "orientation_error", "solver",
    ]  # fmt: skip
    cells = [line.split(",") for line in lines[1:]]
    return np.array([[float(c) for c in r[1 : 1 + chain.dof]] for r in cells]), np.array(
        [r[1 + chain.dof] == "1" for r in cells]
    )


def test_ik_targets_file_writes_csv_of_solutions(runs: dict[str, Run]) -> None:
    run = _ok(runs["ik_targets"])
    assert run.stderr == ""  # piped: no progress bar
    chain = robokin.robots.load("puma560")
    q, success = _read_csv(run.stdout, chain)
    assert len(q) == len(TARGET_ROWS)
    assert success.all()
    position_error, orientation_error = pose_errors(chain.fk(q), _targets_from_rows(TARGET_ROWS))
    assert position_error.max() < 1e-9
    assert orientation_error.max() < 1e-9


def test_ik_targets_progress_bar_on_a_terminal_and_output_file(runs: dict[str, Run]) -> None:
    run = _ok(runs["ik_targets_tty"])
    assert f"{len(TARGET_ROWS)}/{len(TARGET_ROWS)} targets" in run.stderr
    assert "\r[" in run.stderr
    assert run.stdout == ""
    chain = robokin.robots.load("ur5")
    q, success = _read_csv((Path(runs["_tmp"].stdout) / "out.csv").read_text(), chain)
    assert success.all()
    position_error, _ = pose_errors(chain.fk(q), _targets_from_rows(TARGET_ROWS))
    assert position_error.max() < 1e-6


def test_ik_targets_with_an_unreachable_row(runs: dict[str, Run]) -> None:
    run = runs["ik_targets_unreachable"]
    assert run.returncode == 2
    assert run.stderr.strip() == "robokin ik: error: 1 of 4 targets were not reached (rows with success = 0)"
    chain = robokin.robots.load("panda")
    q, success = _read_csv(run.stdout, chain)
    assert success.tolist() == [True, True, True, False]
    position_error, _ = pose_errors(chain.fk(q[:3]), _targets_from_rows(TARGET_ROWS))
    assert position_error.max() < 1e-6


def _scene(path: Path) -> list[dict[str, object]]:
    """The meshcat commands recorded in a static HTML page."""
    import umsgpack

    text = path.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    encoded = json.loads(re.search(r"var commands = (\[.*?\]);", text, re.DOTALL).group(1))  # type: ignore[union-attr]
    return [umsgpack.unpackb(base64.b64decode(c)) for c in encoded]


def _transform(commands: list[dict[str, object]], path: str) -> np.ndarray:
    found = [c for c in commands if c.get("type") == "set_transform" and c.get("path") == path]
    assert found, f"no transform of {path}"
    return np.array(found[-1]["matrix"], dtype=float).reshape(4, 4).T  # sent column-major


@pytest.mark.viz
def test_demo_writes_the_scene_with_every_solution(runs: dict[str, Run]) -> None:
    run = _ok(runs["demo_html"])
    chain = robokin.robots.load("puma560")
    lines = run.stdout.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("T_base_target ="))
    target = np.array([[float(x) for x in line.split()] for line in lines[start + 1 : start + 5]])
    labels, q, _ = _solution_rows(run.stdout, chain)
    assert len(set(labels)) == len(labels) == 8
    position_error, _ = pose_errors(chain.fk(q), np.broadcast_to(target, (8, 4, 4)))
    assert position_error.max() < 1e-5  # printed to 6 decimals
    written = Path(runs["_tmp"].stdout) / "demo.html"
    assert f"wrote {written.resolve()}" in run.stdout
    commands = _scene(written)
    paths = {str(c.get("path")) for c in commands}
    ghosts = {p.split("/")[3] for p in paths if p.startswith("/meshcat/solutions/")}
    assert ghosts == {str(i) for i in range(8)}
    np.testing.assert_allclose(_transform(commands, "/meshcat/targets/target"), target, atol=1e-6)


@pytest.mark.viz
def test_demo_without_a_browser_writes_html_and_says_where(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "BROWSER"):
        monkeypatch.delenv(name, raising=False)
    monkeypatch.setattr(sys, "platform", "linux")  # a desktop-less Linux terminal
    monkeypatch.chdir(tmp_path)
    run = _ok(_main(["demo"], capsys))
    written = (tmp_path / "robokin-demo.html").resolve()
    assert f"wrote {written} (no web browser can be opened here)" in run.stdout
    assert len({c.get("path") for c in _scene(written)}) > 20


@pytest.mark.viz
def test_view_html_shows_the_robot_at_q(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "view.html"
    _ok(_main(["view", "ur5", "--q", "0", "-1", "1", "0", "1", "0", "--html", str(out)], capsys))
    commands = _scene(out)
    assert any(str(c.get("path", "")).startswith("/meshcat/robot/") for c in commands)
    assert not any(str(c.get("path", "")).startswith("/meshcat/solutions/") for c in commands)


def test_view_package_folder_that_does_not_exist_is_a_usage_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "nowhere"
    run = _main(
        ["view", "ur5", "--package", f"ur_description={missing}", "--html", str(tmp_path / "v.html")], capsys
    )
    assert run.returncode == 2
    assert f"--package ur_description={missing}: the folder does not exist" in run.stderr
    assert not (tmp_path / "v.html").exists()


def test_view_camera_geometry_and_default_pose_within_limits(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("meshcat", reason="robokin view needs the viz extra")
    near, far = tmp_path / "near.html", tmp_path / "far.html"
    _ok(
        _main(
            ["view", "panda", "--html", str(near), "--camera", "1", "1", "1", "--target", "0", "0", "0.4"],
            capsys,
        )
    )
    _ok(_main(["view", "panda", "--html", str(far), "--geometry", "both", "--camera", "3", "3", "3"], capsys))
    assert near.read_bytes() != far.read_bytes()
    from robokin.viz import Viewer

    chain = robokin.robots.load("panda")
    with Viewer(chain, serve=False) as viewer:
        assert np.all(viewer.q >= chain.lower)
        assert np.all(viewer.q <= chain.upper)


@pytest.mark.viz
def test_view_serves_on_loopback_with_a_token_and_leaves_nothing_running(runs: dict[str, Run]) -> None:
    run = _ok(runs["view_serve"])
    url = urlparse(re.search(r"viewer: (\S+)", run.stdout).group(1))  # type: ignore[union-attr]
    assert url.hostname == "127.0.0.1"
    assert len(url.path.strip("/")) >= 16  # the secret token
    assert "loopback only" in run.stdout
    with pytest.raises(ConnectionRefusedError), socket.create_connection(("127.0.0.1", url.port), timeout=2):
        pass  # the server stopped with the command


# ---------------------------------------------------------------------------- user errors


def _one_line_error(run: Run, command: str, *fragments: str) -> None:
    assert run.returncode == 2
    assert "Traceback" not in run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1, run.stderr
    assert lines[0].startswith(f"robokin {command}: error: ")
    for fragment in fragments:
        assert fragment in lines[0]


def test_errors_from_the_console_script(runs: dict[str, Run]) -> None:
    _one_line_error(runs["error_robot"], "fk", "unknown robot 'pumaa'", "Did you mean 'puma560'")
    _one_line_error(runs["error_urdf"], "info", "broken.urdf", "malformed XML")
    _one_line_error(runs["error_unreachable"], "ik", "out of reach")


def test_verbose_shows_the_traceback(runs: dict[str, Run]) -> None:
    run = runs["error_verbose"]
    assert run.returncode == 2
    assert "Traceback" in run.stderr
    assert run.stderr.strip().splitlines()[-1].startswith("robokin fk: error: fk needs 6 joint values")


ERRORS: list[tuple[list[str], str]] = [
    (
        ["fk", "puma560", "0.1", "0.2"],
        "needs 6 joint values (joint1 joint2 joint3 joint4 joint5 joint6); got 2",
    ),
    (["fk", "puma560", "1", "2", "x", "4", "5", "6"], "'x' is not a number"),
    (["fk", "puma560", "nan", "0", "0", "0", "0", "0"], "not a finite number"),
    (["fk", "puma560", "0", "0", "0", "0", "0", "0", "--tip", "tool"], "Did you mean 'tool0'"),
    (["fk", str(ROOT / "no-such-file.urdf"), "0"], "not found"),
    (["ik", "puma560", "--xyz", "1", "2"], "expected 3 arguments"),
    (["ik", "puma560", "--xyz", "0.3", "0", "0.5", "--quat", "0", "0", "0", "0"], "zero length"),
    (["ik", "puma560", "--xyz", "0.3", "0", "0.5", "--solver", "nwton"], "Did you mean 'newton'"),
    (
        ["ik", "puma560", "--xyz", "0.3", "0", "0.5", "--rpy", "0", "0", "0", "--quat", "1", "0", "0", "0"],
        "not allowed",
    ),
    (
        ["ik", "puma560", "--matrix", *(str(x) for x in (1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 2))],
        "not a homogeneous transform",
    ),
    (["ik", "puma560", "--targets", str(ROOT / "no-such-file.csv")], "does not exist"),
    (["ik", "puma560", "--xyz", "0.3", "0", "0.5", "--q0", "0", "0"], "needs 6 joint values"),
    (["ik", "puma560"], "give the target"),
    (["view", "puma560", "--ik", "1", "2", "3"], "takes 6 numbers"),
    (["view", "puma560", "--ik", "5", "0", "0", "0", "0", "0"], "out of reach"),
    (["view", "puma560", "--max-triangles", "0"], "'0' must be positive"),
    (["reach", "puma560", "--resolution", "x"], "'x' is not a number"),
    (["reach", "puma560", "--orientations", "2.5"], "'2.5' is not an integer"),
    (["reach", "puma560", "--seed", "-1"], "'-1' must be >= 0"),
    ([], "required: COMMAND"),
]


@pytest.mark.parametrize(("argv", "fragment"), ERRORS, ids=[" ".join(a[:3]) or "none" for a, _ in ERRORS])
def test_user_errors_are_one_line_with_status_2(
    argv: list[str], fragment: str, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _main(argv, capsys)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1, run.stderr
    assert fragment in lines[0]
    assert ": error: " in lines[0]


def test_targets_file_with_a_malformed_row(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("0.3,0.2,0.5,0,3,0\n0.3,0.2\n")
    assert main(["ik", "puma560", "--targets", str(bad)]) == 2
    assert f"{bad}:2 takes 6 numbers" in capsys.readouterr().err


def test_module_entry_point_matches_the_script() -> None:
    # `python -m robokin.cli` is the fallback when the console script is not installed.
    text = Path(ROOT / "pyproject.toml").read_text()
    assert re.search(r'^robokin = "robokin\.cli:main"$', text, re.MULTILINE)


def test_links_lists_the_tree_of_a_file(capsys: pytest.CaptureFixture[str]) -> None:
    from robokin._urdf import urdf_structure

    run = _ok(_main(["links", str(TOOL_URDF)], capsys))
    structure = urdf_structure(TOOL_URDF)
    for link in structure.link_names:
        assert link in run.stdout
    for joint in structure.joints:
        assert f"{joint.name} [{joint.describe()}] → {joint.child}" in run.stdout
    assert "leaves (candidate --tip): tool_tip, camera" in run.stdout
    bundled = _ok(_main(["links", "puma560"], capsys))
    assert "tool0" in bundled.stdout
    missing = _main(["links", str(ROOT / "no-such-file.urdf")], capsys)
    assert missing.returncode == 2
    assert "not found" in missing.stderr


def test_library_messages_are_worded_with_flags(capsys: pytest.CaptureFixture[str]) -> None:
    run = _main(["fk", str(TOOL_URDF), "0", "0", "0"], capsys)
    assert run.returncode == 2
    assert "pass --tip LINK with one of 'tool_tip', 'camera'" in run.stderr
    assert "tip=" not in run.stderr
    from robokin.cli._common import cli_wording

    assert cli_wording("pass package_dirs={'ur_description': ...}") == "pass --package ur_description=DIR"
    assert cli_wording("or pass base=...") == "or pass --base LINK"
