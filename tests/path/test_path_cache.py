"""numba's on-disk cache of the compiled Cartesian kernel follows the file it calls into.

numba keys a function's cache by its own source file only; :func:`pitom.path._compiled.cartesian_points`
calls the kernels of ``pitom/robot/_kernels.py`` and carries that file's sha256 in its closure (part
of numba's cache key). The test copies the package to a temporary directory, warms the cache there
in one process, edits ``_kernels.py`` (the fk check's residual gets + 1, so every point fails it) and
sees the next process run the edited code (the compiled construction check, which calls it first, then
rejects q_start). Slow: three processes that compile the kernels.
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
from pitom.errors import PathError
from pitom.path import CartesianLine, _compiled
from pitom.robot import _kernels

assert pitom.__file__.startswith(sys.argv[1]), pitom.__file__
r = pitom.load_robot("puma560")
q0 = np.array([0.3, -0.6, 0.4, 0.2, 0.8, 0.1])
res = {}
try:  # the construction check (check_grid) and one evaluation (cartesian_points): both call pose_residual
    seg = CartesianLine(r, r.fk(q0), r.fk(q0 + 0.2), q0)
    res["compiled"] = seg._prm is not None
    res["ddq"] = seg.evaluate(0.4)[2].tolist()
except PathError as e:
    res["error"] = str(e)
# after the kernels ran: compiling pose_residual first would let its fresh code shadow the copy linked
# into a stale cached check_grid / cartesian_points (the same symbol), hiding the staleness
res["residual_direct"] = _kernels.pose_residual(np.eye(4), np.eye(4))
st = [_compiled.check_grid.stats, _compiled.cartesian_points.stats]
res["hits"] = sum(sum(x.cache_hits.values()) for x in st)
res["misses"] = sum(sum(x.cache_misses.values()) for x in st)
print(json.dumps(res))
"""


def _run(root: Path) -> dict:
    return run_script(SCRIPT, root)


@pytest.mark.slow
def test_editing_robot_kernels_recompiles_the_cartesian_kernel(tmp_path):
    package_copy(tmp_path)
    warm = _run(tmp_path)  # compiles and writes the caches
    assert warm["compiled"] and "error" not in warm and warm["residual_direct"] == 0.0
    again = _run(tmp_path)  # unchanged files: the cache is used (so the next step tests the cache)
    assert again["hits"] >= 1 and again["misses"] == 0 and again["ddq"] == warm["ddq"]
    kernels = tmp_path / "pitom" / "robot" / "_kernels.py"
    text = kernels.read_text()
    old = "    if err != err or rot != rot:\n        return math.nan\n    return err\n"
    assert text.count(old) == 1
    kernels.write_text(text.replace(old, old[:-len("    return err\n")] + "    return err + 1.0\n"))
    edited = _run(tmp_path)
    assert edited["residual_direct"] == 1.0  # the edit is live in _kernels itself
    # the cached check_grid ran the edited pose_residual: the start pose check sees a TCP error of 1
    assert edited["misses"] >= 1 and "q_start is not at the start pose (TCP error 1.000e+00" in edited.get("error", ""), edited
