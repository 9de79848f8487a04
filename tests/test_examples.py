"""Every script in ``examples/`` runs, and prints the numbers it is meant to reproduce.

The scripts run side by side in separate processes (one fixture starts them all); viewer parts
write their HTML into a temporary folder. Key numbers are checked against the book's values
(Modern Robotics Example 6.1, Exercises 6.9, 6.12, 6.13) and against forward kinematics written
here from the published parameters (tests/reference.py), independently of robokin.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import expm

from tests.reference import (
    PUMA_DH,
    PUMA_LIMITS_DEG,
    UR5_HOME,
    UR5_POSE,
    UR5_SPACE,
    UR5_TARGET,
    WAM_BODY,
    WAM_HOME,
    WAM_TARGET,
)

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
TIMEOUT = 120.0


@dataclass(frozen=True)
class Output:
    returncode: int
    stdout: str
    stderr: str
    folder: Path


def _floats(text: str) -> list[float]:
    return [float(x) for x in re.findall(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:e[-+]?\d+)?", text)]


def _line(text: str, start: str) -> str:
    return next(line for line in text.splitlines() if line.strip().startswith(start))


def _twist_matrix(screw: np.ndarray) -> np.ndarray:
    w, v = screw[:3], screw[3:]
    return np.array([[0, -w[2], w[1], v[0]], [w[2], 0, -w[0], v[1]], [-w[1], w[0], 0, v[2]], [0, 0, 0, 0]])


def _poe(screws: np.ndarray, home: np.ndarray, q: np.ndarray, frame: str) -> np.ndarray:
    """MR eq. 4.14 (space) or 4.16 (body) with scipy's matrix exponential."""
    factors = [expm(_twist_matrix(s) * t) for s, t in zip(screws, q, strict=True)]
    T = np.eye(4)
    for f in factors:
        T = T @ f
    return T @ home if frame == "space" else home @ T


def _puma_dh(q: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    for (d, a, alpha), theta in zip(PUMA_DH, q, strict=True):
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        T = T @ np.array(
            [[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]]
        )
    return T


def _table_rows(text: str) -> list[list[float]]:
    """Numbers of the rows of an IKTrace table (lines starting with the iteration number)."""
    return [_floats(line.split("|", 1)[1]) for line in text.splitlines() if re.match(r"^\d+ \|", line)]


# ---------------------------------------------------------------------------- checks


def check_quickstart(out: Output) -> None:
    lines = out.stdout.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("T_base_tip at q"))
    matrix = np.array([_floats(line) for line in lines[start + 1 : start + 5]])
    np.testing.assert_allclose(matrix, UR5_POSE, atol=1e-4)  # MR Example 4.5 at θ = (0, −π/2, 0, 0, π/2, 0)
    assert "batched fk: (1000, 4, 4)" in out.stdout


def check_example_6_1(out: Output) -> None:
    rows = _table_rows(out.stdout)
    assert len(rows) == 4  # the book's iterations 0 … 3
    # The book's table (MR p. 231), to its printed precision.
    np.testing.assert_allclose(rows[0], [0, 30, 1.866, 0.5, 1.571, 0.498, 1.858, 1.571, 1.924], atol=1e-3)
    np.testing.assert_allclose(rows[1][:2], [34.23, 79.18], atol=0.01)
    np.testing.assert_allclose(rows[1][2:], [0.429, 1.480, 0.115, -0.074, 0.108, 0.115, 0.131], atol=1e-3)
    np.testing.assert_allclose(rows[2][:4], [29.98, 90.22, 0.363, 1.364], atol=0.01)
    np.testing.assert_allclose(rows[3], [30, 90, 0.366, 1.366, 0, 0, 0, 0, 0], atol=1e-3)
    assert "converged after 3 iterations" in out.stdout


def check_exercise_6_9(out: Output) -> None:
    body, space = out.stdout.split("space form:")
    for part in (body, space):
        rows = _table_rows(part)
        np.testing.assert_allclose(rows[0][:4], [0, 30, 1.866, 0.5], atol=1e-3)
        np.testing.assert_allclose(rows[-1][:2], [90, 120], atol=1e-3)
        x, y = np.cos(np.pi / 2) + np.cos(np.radians(210)), np.sin(np.pi / 2) + np.sin(np.radians(210))
        np.testing.assert_allclose(rows[-1][2:4], [x, y], atol=1e-3)  # the 2R tip at (90°, 120°)
        assert abs(rows[0][4]) == pytest.approx(np.pi, abs=1e-3)  # a half turn away at θ0
        assert "converged" in part


def check_exercise_6_1(out: Output) -> None:
    lines = [line for line in out.stdout.splitlines() if "θ =" in line]
    assert len(lines) == 2
    assert "2 solutions" in out.stdout
    for line in lines:
        theta = np.radians(_floats(line.split("θ =")[1].split("deg")[0]))
        angles = np.cumsum(theta)
        x = (np.array([3.0, 2.0, 1.0]) * np.cos(angles)).sum()
        y = (np.array([3.0, 2.0, 1.0]) * np.sin(angles)).sum()
        assert (x, y) == pytest.approx((4.0, 2.0), abs=1e-3)  # θ printed to 0.001°
        assert np.degrees(angles[-1]) == pytest.approx(60.0, abs=2e-3)


def _joint_line(text: str, start: str) -> np.ndarray:
    return np.array(_floats(_line(text, start).split("=", 1)[1]))


def _check_wrapped_nr(
    out: Output, screws: np.ndarray, home: np.ndarray, frame: str, T_sd: np.ndarray
) -> None:
    raw = _joint_line(out.stdout, "θ ")
    wrapped = _joint_line(out.stdout, "wrapped θ")
    assert np.abs(raw).max() > 2 * np.pi  # the book's iteration winds joints up
    assert np.all((wrapped > -np.pi - 1e-4) & (wrapped <= np.pi + 1e-4))
    turns = (raw - wrapped) / (2 * np.pi)
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-4)
    for q in (raw, wrapped):
        np.testing.assert_allclose(_poe(screws, home, q, frame), T_sd, atol=2e-3)  # 4 printed decimals
    robust = _joint_line(out.stdout.split("robust solver")[1], "θ ")
    np.testing.assert_allclose(_poe(screws, home, robust, frame), T_sd, atol=2e-3)
    assert np.abs(robust).max() <= np.pi + 1e-4


def check_exercise_6_12_ur5(out: Output) -> None:
    _check_wrapped_nr(out, UR5_SPACE, UR5_HOME, "space", UR5_TARGET)
    assert float(_line(out.stdout, "largest |θ|").split("=")[1].split()[0]) == pytest.approx(82.79, abs=0.01)
    closed = out.stdout.split("closed form")[1].splitlines()[1:]
    q_closed = np.array([_floats(line.split(maxsplit=1)[1]) for line in closed if line.strip()])
    assert q_closed.shape == (8, 6)
    wrapped = _joint_line(out.stdout, "wrapped θ")
    assert np.abs(q_closed - wrapped).max(axis=1).min() < 1e-3  # NR found one of the 8 branches


def check_exercise_6_13_wam(out: Output) -> None:
    _check_wrapped_nr(out, WAM_BODY, WAM_HOME, "body", WAM_TARGET)


def _scene_paths(html: Path) -> set[str]:
    import base64
    import json

    import umsgpack

    text = html.read_text(encoding="utf-8")
    encoded = json.loads(re.search(r"var commands = (\[.*?\]);", text, re.DOTALL).group(1))  # type: ignore[union-attr]
    return {str(umsgpack.unpackb(base64.b64decode(c)).get("path")) for c in encoded}


def check_puma560_solutions(out: Output) -> None:
    lines = [line for line in out.stdout.splitlines() if "limits" in line and "/" in line]
    assert len(lines) == 8
    q_pose = np.array([0.6, 0.5, -0.4, 0.9, 0.7, -0.5])
    T_target = _puma_dh(q_pose)
    limits = np.radians(PUMA_LIMITS_DEG)
    for line in lines:
        q = np.array(_floats(line.split(maxsplit=1)[1])[:6])
        np.testing.assert_allclose(_puma_dh(q), T_target, atol=2e-3)  # DH, independent of the URDF
        inside = bool(np.all((q >= limits[:, 0] - 1e-4) & (q <= limits[:, 1] + 1e-4)))
        assert line.endswith("within limits") == inside
    html = Path(_line(out.stdout, "wrote").split(maxsplit=1)[1])
    assert out.folder.resolve() in html.resolve().parents
    ghosts = {p.split("/")[3] for p in _scene_paths(html) if p.startswith("/meshcat/solutions/")}
    assert ghosts == {str(i) for i in range(8)}


def check_stanford_arm(out: Output) -> None:
    lines = [line for line in out.stdout.splitlines() if "d3 =" in line and "/" in line]
    assert len(lines) == 8
    for line in lines:
        d3 = float(line.split("d3 =")[1].split()[0])
        assert (d3 > 0) == ("extended" in line)
        assert abs(d3) == pytest.approx(0.8, abs=1e-4)  # the configuration the target came from
        if d3 < 0:
            assert line.endswith("outside limits")  # joint 3 travels 0.3048 … 1.27 m
    assert sum(line.endswith("ok") for line in lines) >= 1
    assert float(_line(out.stdout, "robust solver").split("differs by")[1]) < 1e-5


def check_panda_null_space(out: Output) -> None:
    plain, centred = (_line(out.stdout, start) for start in ("no objective", 'secondary="center"'))
    cost = [float(line.split("range cost")[1]) for line in (plain, centred)]
    assert cost[1] < cost[0]
    for line in (plain, centred):
        assert float(line.split("tip error")[1].split()[0]) < 1e-6
    assert float(_line(out.stdout, "self-motion").split("‖J θ̇‖ =")[1]) < 1e-9
    assert float(_line(out.stdout, "range cost changes").split("rate")[1].split()[0]) < 0


def check_cartesian_path(out: Output) -> None:
    ur5, panda = _line(out.stdout, "ur5:"), _line(out.stdout, "panda:")
    for line in (ur5, panda):
        assert "all reached: True" in line
        assert float(line.split("largest tip error")[1].split()[0]) < 1e-6
        assert float(line.split("largest joint step")[1].split()[0]) <= 0.1
    gaps = [line for line in out.stdout.splitlines() if "joint gap" in line]
    assert "closed: True" in gaps[0]  # UR5: back where it started
    assert "closed: False" in gaps[1]  # Panda: drifted along its self-motion (MR §6.4)
    assert float(gaps[1].split("joint gap")[1].split()[0]) > 1e-3
    assert "closed: True" in gaps[2]  # Panda tied to a rest posture
    assert (out.folder / "path.html").stat().st_size > 100_000


def check_urdf_tool_frame(out: Output) -> None:
    assert "the tip is ambiguous" in _line(out.stdout, "without a tip")
    assert "tip='tool_tip'" in out.stdout
    assert float(_line(out.stdout, "|fk(q)").split("=")[1]) < 1e-12
    for start in ("pose IK", "position IK"):
        line = _line(out.stdout, start)
        assert "converged" in line
        assert float(line.split("tip error")[1].split()[0]) < 1e-6


def check_tool_and_manipulability(out: Output) -> None:
    assert "analytic solver kept: ur-type" in out.stdout
    assert float(_line(out.stdout, "|fk_tool(q)").split("=")[1]) < 1e-12
    assert float(_line(out.stdout, "|J_world[3:] q_dot").split("=")[1]) < 1e-8
    rows = [_floats(line) for line in out.stdout.splitlines() if re.match(r"^\s+\d\.\d\d\s", line)]
    elbow = [r[0] for r in rows]
    assert elbow == [1.4, 0.7, 0.2, 0.0]
    yoshikawa, sigma = [r[1] for r in rows], [r[3] for r in rows]
    assert yoshikawa == sorted(yoshikawa, reverse=True)
    assert yoshikawa[-1] < 1e-9
    assert sigma[-1] < 1e-9
    radii = _floats(_line(out.stdout, "radii").split("force")[0])
    force = _floats(_line(out.stdout, "radii").split("force radii")[1])
    np.testing.assert_allclose(sorted(force), sorted(1 / np.array(radii)), rtol=1e-3)
    drawn = _scene_paths(out.folder / "ellipsoids.html")
    assert {"/meshcat/ellipsoids/bent", "/meshcat/ellipsoids/stretched"} <= drawn


def check_timed_line(out: Output) -> None:
    assert float(_line(out.stdout, "40 poses").split(":")[1].split()[0]) < 1e-12
    asked = _line(out.stdout, "as asked")
    assert "all reached: True" in asked
    assert float(asked.split("peak joint speed")[1].split()[0]) > 1.0
    retimed = _line(out.stdout, "retimed")
    scale = float(retimed.split("time_scale")[1].split(",")[0])
    assert scale > 1.0
    assert float(retimed.split("duration")[1].split()[0]) == pytest.approx(0.3 * scale, abs=2e-3)
    assert float(retimed.split("peak joint speed")[1].split()[0]) <= 1.0
    assert "same joint path: True" in out.stdout


def check_view_ik_solutions(out: Output) -> None:
    assert re.search(r"viewer: http://127\.0\.0\.1:\d+/\S+/", out.stdout)
    assert (out.folder / "view.html").stat().st_size > 100_000


# Every example with the arguments it runs with in the tests and the check of its output.
EXAMPLE_CHECKS: dict[str, tuple[Callable[[Path], list[str]], Callable[[Output], None]]] = {
    "quickstart": (lambda tmp: [], check_quickstart),
    "example_6_1": (lambda tmp: [], check_example_6_1),
    "exercise_6_1": (lambda tmp: [], check_exercise_6_1),
    "exercise_6_9": (lambda tmp: [], check_exercise_6_9),
    "exercise_6_12_ur5": (lambda tmp: [], check_exercise_6_12_ur5),
    "exercise_6_13_wam": (lambda tmp: [], check_exercise_6_13_wam),
    "puma560_solutions": (lambda tmp: [], check_puma560_solutions),  # writes into TMPDIR
    "stanford_arm": (lambda tmp: [], check_stanford_arm),
    "panda_null_space": (lambda tmp: [], check_panda_null_space),
    "cartesian_path": (lambda tmp: ["--html", str(tmp / "path.html")], check_cartesian_path),
    "urdf_tool_frame": (lambda tmp: [], check_urdf_tool_frame),
    "tool_and_manipulability": (
        lambda tmp: ["--html", str(tmp / "ellipsoids.html")],
        check_tool_and_manipulability,
    ),
    "timed_line": (lambda tmp: [], check_timed_line),
    "view_ik_solutions": (
        lambda tmp: ["--html", str(tmp / "view.html"), "--seconds", "0"],
        check_view_ik_solutions,
    ),
}


def _run(name: str, folder: Path) -> Output:
    folder.mkdir()
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env["TMPDIR"] = str(folder)  # examples that default to a temporary folder write here
    args = EXAMPLE_CHECKS[name][0](folder)
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / f"{name}.py"), *args],
        cwd=folder, env=env, capture_output=True, text=True, timeout=TIMEOUT,
    )  # fmt: skip
    return Output(done.returncode, done.stdout, done.stderr, folder)


@pytest.fixture(scope="module")
def outputs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Output]:
    tmp = tmp_path_factory.mktemp("examples")
    with ThreadPoolExecutor(max_workers=4) as pool:
        return dict(zip(EXAMPLE_CHECKS, pool.map(lambda n: _run(n, tmp / n), EXAMPLE_CHECKS), strict=True))


def test_every_example_is_checked() -> None:
    assert sorted(p.stem for p in EXAMPLES.glob("*.py")) == sorted(EXAMPLE_CHECKS)


#: Examples that draw in the viewer (they need the viz extra).
VIEWER_EXAMPLES = frozenset(
    {"puma560_solutions", "cartesian_path", "tool_and_manipulability", "view_ik_solutions"}
)


@pytest.mark.parametrize(
    "name",
    [pytest.param(n, marks=pytest.mark.viz) if n in VIEWER_EXAMPLES else n for n in EXAMPLE_CHECKS],
)
def test_example(name: str, outputs: dict[str, Output]) -> None:
    out = outputs[name]
    assert out.returncode == 0, out.stderr
    EXAMPLE_CHECKS[name][1](out)
