"""Review 18: numba's on-disk cache follows an edit of the LU that s2s inlines (``inline="always"``).

s2s made :func:`pitom.robot._kernels.lu_factor` / :func:`~pitom.robot._kernels.lu_solve` ``inline="always"``: their
bodies are now part of their callers' numba IR (:func:`pitom.path._compiled.cartesian_points`, ``check_grid``), and
numba keys a cached function by its own file only. The callers' closure holds the sha256 of ``_kernels.py``
(tests/path/test_path_cache.py edits a called, not inlined, kernel); this test edits the inlined dispatcher
``lu_solve`` itself (its x[0] gets + 1 after the solve) in a copy of the package and sees the next process recompile
the caller and run the edited code: the evaluation's f' changes. Slow: three processes that compile the kernels.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from cache_support import package_copy, run_script

SCRIPT = r"""
import json, sys
sys.path.insert(0, sys.argv[1])
import numpy as np
import pitom
from pitom.path import CartesianLine, _compiled

assert pitom.__file__.startswith(sys.argv[1]), pitom.__file__
r = pitom.load_robot("puma560")
q0 = np.array([0.3, -0.6, 0.4, 0.2, 0.8, 0.1])
seg = CartesianLine(r, r.fk(q0), r.fk(q0 + 0.2), q0)  # (the check does not solve: the evaluation below does)
res = {"compiled": seg._prm is not None, "dq": seg.evaluate(np.array([0.4]))[1][0].tolist()}
st = _compiled.cartesian_points.stats
res["hits"] = sum(st.cache_hits.values())
res["misses"] = sum(st.cache_misses.values())
print(json.dumps(res))
"""


def _run(root: Path) -> dict:
    return run_script(SCRIPT, root)


@pytest.mark.slow
def test_editing_the_inlined_lu_recompiles_its_callers(tmp_path):
    package_copy(tmp_path)
    warm = _run(tmp_path)  # compiles and writes the caches
    assert warm["compiled"]
    again = _run(tmp_path)  # unchanged files: the cache is used (so the next step tests the cache)
    assert again["hits"] >= 1 and again["misses"] == 0 and again["dq"] == warm["dq"]
    kernels = tmp_path / "pitom" / "robot" / "_kernels.py"
    text = kernels.read_text()
    old = "    else:\n        _lu_solve_n(LU, piv, b, x)\n"
    assert text.count(old) == 1 and 'inline="always"' in text
    kernels.write_text(text.replace(old, old + "    x[0] += 1.0\n"))
    edited = _run(tmp_path)
    # the caller was compiled again and runs the edited inline body: f'(0.4)_0 = J⁻¹x' + 1 (the other rows move with it)
    assert edited["misses"] >= 1 and edited["hits"] == 0
    assert abs(edited["dq"][0] - warm["dq"][0]) > 0.5, (edited, warm)
