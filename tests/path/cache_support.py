"""Shared by the numba on-disk cache tests (tests/path/test_path_cache.py, test_review18_inline_cache.py): a copy of
the package in a temporary directory and a fresh process running a script on it."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pitom


def package_copy(tmp_path: Path) -> Path:
    """The package copied to ``tmp_path / "pitom"`` (without bytecode or numba caches); returns ``tmp_path``."""
    shutil.copytree(Path(pitom.__file__).parent, tmp_path / "pitom", ignore=shutil.ignore_patterns("__pycache__"))
    return tmp_path


def run_script(script: str, root: Path) -> dict:
    """``script`` run by a new interpreter with ``root`` as its argument (and its directory), the package's own cache
    (no PYTHONPATH, NUMBA_CACHE_DIR or NUMBA_DISABLE_JIT of this process); the JSON of its last output line."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "NUMBA_CACHE_DIR", "NUMBA_DISABLE_JIT")}
    out = subprocess.run([sys.executable, "-c", script, str(root)], env=env, cwd=root, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])
