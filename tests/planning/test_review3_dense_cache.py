"""Review 3 (item 3 of the brief: numba's on-disk cache). REVIEW3-DEFECT (pre-existing, dc0e047, not from
merge 3a497e8): the dense-check kernels of ``pitom/planning/_dense.py`` read the shape-vector offsets
``I_SD0 … I_SC`` of ``pitom/planning/_core.py`` as globals. numba freezes a global into the machine code and keys
a function's on-disk cache by its own file's stamp and bytecode only (the bytecode names the global, not its
value), so after an edit of the offsets in _core.py alone, _dense's cached code keeps reading the old offsets.

The test copies the package, warms ``_dense.positions`` there, swaps I_SD0 and I_SDF in _core.py (a consistent
edit: _core uses the names everywhere) and runs again: the fresh code would return the old code's answer for
the swapped shape vector; the cached code returns the old answer for the unswapped one. Fails on 3a497e8.
Slow: three small processes, one compile of ``positions``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import pitom

SCRIPT = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
import numpy as np
import pitom
from pitom.planning import _core, _dense
assert pitom.__file__.startswith(sys.argv[1]), pitom.__file__
sh = np.zeros(7)
sh[_core.I_SD0], sh[_core.I_SDF], sh[_core.I_A1], sh[_core.I_A2] = 0.2, 1.0, 2.0, -2.0
sh[_core.I_V], sh[_core.I_SA], sh[_core.I_SC] = 1.5, 0.3, 0.7
pos = _dense.positions(sh, 12)[0]
st = _dense.positions.stats
print(json.dumps({"pos": pos.tolist(), "hits": sum(st.cache_hits.values()), "misses": sum(st.cache_misses.values())}))
"""


def _run(root: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "NUMBA_CACHE_DIR", "NUMBA_DISABLE_JIT")}
    out = subprocess.run([sys.executable, "-c", SCRIPT, str(root)], env=env, cwd=root, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_REVIEW3_DEFECT_editing_core_offsets_recompiles_the_dense_kernels(tmp_path):
    src = Path(pitom.__file__).parent
    shutil.copytree(src, tmp_path / "pitom", ignore=shutil.ignore_patterns("__pycache__"))
    warm = _run(tmp_path)
    again = _run(tmp_path)  # unchanged files: the cache is used
    assert again["hits"] >= 1 and again["misses"] == 0 and again["pos"] == warm["pos"]
    core = tmp_path / "pitom" / "planning" / "_core.py"
    text = core.read_text()
    old = "I_SD0, I_SDF, I_A1, I_A2, I_V, I_SA, I_SC = range(7)"
    assert text.count(old) == 1
    core.write_text(text.replace(old, "I_SDF, I_SD0, I_A1, I_A2, I_V, I_SA, I_SC = range(7)"))
    # the script fills sh by name, so the same motion (sd0 = 0.2, sdf = 1.0): fresh code gives warm's positions
    edited = _run(tmp_path)
    assert edited["pos"] == pytest.approx(warm["pos"], rel=1e-12), (
        "stale: _dense.positions ran cached code with the old offsets of _core", edited)
