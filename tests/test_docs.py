"""The documentation: every public name is in the API reference, and the site builds without warnings."""

from __future__ import annotations

import importlib
import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
API = ROOT / "docs" / "api"
PUBLIC = (
    "robokin",
    "robokin.collision",
    "robokin.ik",
    "robokin.paths",
    "robokin.robots",
    "robokin.viz",
    "robokin.workspace",
)


def _documented() -> set[str]:
    """Objects rendered by a mkdocstrings directive (``::: robokin.ik.IKResult``) in the API pages."""
    text = "\n".join(page.read_text(encoding="utf-8") for page in sorted(API.glob("*.md")))
    return set(re.findall(r"^::: ([\w.]+)\s*$", text, re.MULTILINE))


@pytest.mark.parametrize("module", PUBLIC)
def test_every_public_name_exists_and_is_in_the_api_reference(module: str) -> None:
    if module == "robokin.viz":
        pytest.importorskip("meshcat", reason="robokin.viz needs the viz extra")
    if module == "robokin.collision":
        pytest.importorskip("coal", reason="robokin.collision needs the collision extra")
    package = importlib.import_module(module)
    documented = _documented()
    api_text = "\n".join(page.read_text(encoding="utf-8") for page in API.glob("*.md"))
    missing = []
    for name in package.__all__:
        assert hasattr(package, name), f"{module}.__all__ lists {name!r}, which does not exist"
        if name.startswith("__"):  # module attributes such as __version__ are named in the text
            if f"{module}.{name}" not in api_text:
                missing.append(name)
        elif f"{module}.{name}" not in documented:
            missing.append(name)
    assert not missing, f"not in docs/api/*.md as '::: {module}.NAME': {missing}"


def test_api_directives_name_public_objects() -> None:
    """No directive documents a private or stale name."""
    for target in _documented():
        module, _, name = target.rpartition(".")
        extra = {"robokin.viz": "meshcat", "robokin.collision": "coal"}.get(module)
        if extra is not None and importlib.util.find_spec(extra) is None:
            continue  # that extra is not installed (minimal-install run)
        package = importlib.import_module(module)
        assert not name.startswith("_"), target
        assert name in getattr(package, "__all__", ()), f"{target} is not public"


def test_docs_site_builds_strictly(tmp_path: Path) -> None:
    for package in ("mkdocs", "mkdocstrings", "mkdocstrings_handlers.python"):
        if importlib.util.find_spec(package.split(".")[0]) is None or (
            "." in package and importlib.util.find_spec(package) is None
        ):
            pytest.skip(
                f"{package} is not installed (it comes with the 'docs' extra: pip install -e '.[docs]')"
            )
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    page = (tmp_path / "site" / "api" / "ik" / "index.html").read_text(encoding="utf-8")
    assert "solve_path" in page  # mkdocstrings rendered the docstrings
