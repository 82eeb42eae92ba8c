"""Headless Chromium for the report tests: find (or install) it, load a page, read its DOM, take a
screenshot. Debian's ``chromium`` package; ``make browser`` (or this module, as root with apt-get)
installs it when missing. Tests skip with the reason only where no browser can be had."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars", "--force-device-scale-factor=1", "--disable-extensions"]
CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def find_browser() -> str | None:
    for name in CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    return None


def install_browser() -> tuple[str | None, str]:
    """(path, why): the browser, installing Debian's chromium with apt-get when missing and root."""
    path = find_browser()
    if path:
        return path, ""
    if os.environ.get("PITOM_NO_BROWSER_INSTALL"):
        return None, "no chromium on PATH and PITOM_NO_BROWSER_INSTALL is set"
    if not shutil.which("apt-get"):
        return None, "no chromium on PATH and no apt-get to install it (install chromium or google-chrome)"
    if os.geteuid() != 0:
        return None, "no chromium on PATH and not root to apt-get install it (run: sudo make browser)"
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    for cmd in (["apt-get", "update"], ["apt-get", "install", "-y", "--no-install-recommends", "chromium"]):
        r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=900)
        if r.returncode != 0:
            return None, f"{' '.join(cmd)} failed: {r.stderr.strip()[-300:]}"
    path = find_browser()
    return (path, "") if path else (None, "apt-get installed chromium but it is not on PATH")


def _run(browser: str, args: list, timeout: float = 120.0) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory(prefix="pitom-chromium-") as profile:
        cmd = [browser, *FLAGS, f"--user-data-dir={profile}", *args]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def dump_dom(browser: str, page: Path, budget_ms: int = 5000) -> str:
    """The DOM after the page has loaded and its scripts ran (``--dump-dom``)."""
    r = _run(browser, [f"--virtual-time-budget={budget_ms}", "--dump-dom", page.resolve().as_uri()])
    if r.returncode != 0 or "<html" not in r.stdout:
        raise RuntimeError(f"chromium --dump-dom failed (rc {r.returncode}): {r.stderr[-500:]}")
    return r.stdout


def screenshot(browser: str, page: Path, out: Path, width: int, height: int, budget_ms: int = 5000) -> Path:
    r = _run(browser, [f"--virtual-time-budget={budget_ms}", f"--window-size={width},{height}",
                       f"--screenshot={out}", page.resolve().as_uri()])
    if r.returncode != 0 or not out.is_file():
        raise RuntimeError(f"chromium --screenshot failed (rc {r.returncode}): {r.stderr[-500:]}")
    return out
