"""Headless Chromium for the viewer's browser tests, driven by Selenium.

Uses Debian's ``chromium`` and ``chromium-driver`` packages only (explicit binary and driver
paths, ``SE_OFFLINE=true``): no tool may download a browser. When they are missing the tests
skip locally with the reason, and fail in CI (``CI=true``), where ``.ci/run`` installs them.
"""

from __future__ import annotations

import base64
import importlib.util
import io
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import psutil
import pytest

#: The module the viewer's server process runs (how its command line is recognised).
SERVER_MODULE = "robokin.viz._server_main"
CHROMIUM = Path(os.environ.get("ROBOKIN_CHROMIUM", "/usr/bin/chromium"))
CHROMEDRIVER = Path(os.environ.get("ROBOKIN_CHROMEDRIVER", "/usr/bin/chromedriver"))

#: Flags that render WebGL headlessly on this kind of machine (SwiftShader, no GPU, no network).
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=800,600",
)


def server_processes() -> list[psutil.Process]:
    """Viewer servers started by this process or its children (zombies excluded)."""
    found = []
    for child in psutil.Process().children(recursive=True):
        try:
            if SERVER_MODULE in " ".join(child.cmdline()) and child.status() != psutil.STATUS_ZOMBIE:
                found.append(child)
        except psutil.NoSuchProcess:
            continue
    return found


def _in_ci() -> bool:
    return os.environ.get("CI", "").lower() in ("1", "true", "yes")


def require_viz_extra() -> None:
    """Skip the calling test module (locally) or fail it (in CI) when meshcat is not installed."""
    if importlib.util.find_spec("meshcat") is None:
        reason = 'the viewer needs the viz extra (pip install "robokin[viz]"): meshcat is not installed'
        if _in_ci():
            pytest.fail(reason, pytrace=False)
        pytest.skip(reason, allow_module_level=True)


def require_browser() -> None:
    """Skip (locally) or fail (in CI) when Chromium, its driver or Selenium is missing."""
    problems = [f"{p} not found" for p in (CHROMIUM, CHROMEDRIVER) if not p.exists()]
    try:
        import selenium  # noqa: F401
    except ImportError:
        problems.append("selenium is not installed")
    if problems:
        reason = "browser tests need Debian's chromium and chromium-driver and selenium: " + "; ".join(
            problems
        )
        if _in_ci():
            pytest.fail(reason + " (CI=true: .ci/run must install them)", pytrace=False)
        pytest.skip(reason)


@contextmanager
def chromium() -> Iterator[Any]:
    """A headless Chromium WebDriver with browser console logging, closed on exit."""
    require_browser()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    os.environ["SE_OFFLINE"] = "true"  # Selenium Manager must never download anything
    profile = tempfile.mkdtemp(prefix="robokin-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={profile}")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(executable_path=str(CHROMEDRIVER)), options=options)
    driver.set_page_load_timeout(30)
    driver.set_script_timeout(30)
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def severe_console_entries(driver: Any) -> list[dict[str, Any]]:
    """Browser console entries of level SEVERE (errors) since the last call."""
    return [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]


def png_pixels(data_url_or_bytes: str | bytes) -> Any:
    """``(H, W, 4)`` uint8 RGBA pixels of a PNG given as bytes or as a data URL."""
    import numpy as np
    from PIL import Image

    if isinstance(data_url_or_bytes, str):
        header, _, encoded = data_url_or_bytes.partition(",")
        assert header.startswith("data:image/png"), header[:40]
        raw = base64.b64decode(encoded)
    else:
        raw = data_url_or_bytes
    return np.asarray(Image.open(io.BytesIO(raw)).convert("RGBA"))
