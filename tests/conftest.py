"""Puts tests/ on the import path (pytest's prepend mode adds a conftest's folder), so that helpers shared
across test folders live in uniquely named ``*_support.py`` modules here (never imported from a conftest).

Marks the numerically sensitive tests ``portable`` (``make test-portable`` reruns them under another CPU
target and BLAS kernel, README "Robustness"): every test under the paths below, and any test marked
``@pytest.mark.portable`` itself."""

from __future__ import annotations

from pathlib import Path

import pytest

_HERE = Path(__file__).parent
# the planner, the plant and loop, the shapers, the controllers, the rigid dynamics and kernels, the compiled
# path evaluation and the S-curve: results of float arithmetic in numba kernels, BLAS/LAPACK and libm
PORTABLE = tuple(_HERE / p for p in (
    "planning", "sim", "shaping", "control/test_pd.py", "control/test_pd_polynomial.py",
    "control/test_feedforward.py", "control/test_fullstate.py", "control/test_observer.py", "control/test_spc.py",
    "robot/test_rigid_dynamics.py", "robot/test_kernels.py", "robot/test_modes.py", "path/test_path_compiled.py",
    "path/test_path_fast.py", "path/test_segments.py", "path/test_blend.py", "path/test_ik.py", "scurve", "analysis",
))


def pytest_collection_modifyitems(config, items):
    for item in items:
        path = Path(str(item.fspath))
        if any(path == p or p in path.parents for p in PORTABLE):
            item.add_marker(pytest.mark.portable)
