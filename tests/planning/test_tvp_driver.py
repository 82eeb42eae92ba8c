"""The compiled driver of the planner (pitom.planning._driver, docs/planning.md 1.10): evaluating the path and
the dynamics inside it gives the plan Python gets when it answers the driver's point requests itself, and its
on-disk cache key carries the sources it depends on."""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

from pitom.planning import PlannerMode, plan_segment
from pitom.planning import _driver

from planning_segments import random_cartesian_segment

_FIELDS = ("duration", "t_a", "t_c", "s_a", "s_c", "sd0", "sdf", "sd_cruise", "sdd_start", "sdd_end")
_COUNTS = ("dynamics_evaluations", "jacobian_evaluations", "path_evaluations", "lowered", "region", "tuning")


class _Opaque:
    """The same path without compiled kernels (no ``compiled_args``): every point is answered in Python."""

    def __init__(self, path):
        self.dof, self._p = path.dof, path

    def evaluate(self, s):
        return self._p.evaluate(s)


def _segments(robot):
    rng = np.random.default_rng(13)
    arcs = [random_cartesian_segment("arc", robot, rng) for _ in range(21)]  # the 21st needs a tangent-peak knot
    rng = np.random.default_rng(5)
    return [random_cartesian_segment("line", robot, rng), arcs[0], arcs[20]]


@pytest.mark.parametrize("mode", list(PlannerMode))
def test_compiled_points_equal_python_answered(puma560, mode):
    """Knots, boundary and switching-point DTs inside the driver (one crossing) against the same segment
    answered point by point from Python (C_POINT, the KLC by build_klc): the same plan to 1e-12, the same counts —
    rest to rest, with boundary speeds, and with requests far above the KLC (the Python lowering loop, C_LOWER)."""
    segs = _segments(puma560)
    assert plan_segment(puma560, segs[2], mode=PlannerMode.THESIS).jacobian_evaluations > 5  # C_KNOTS covered
    for path in segs:
        for sd0, sdf in ((0.0, 0.0), (0.4, 0.2), (80.0, 60.0)):
            a = plan_segment(puma560, path, sd0, sdf, mode=mode)
            b = plan_segment(puma560, _Opaque(path), sd0, sdf, mode=mode)
            for f in _FIELDS:
                assert getattr(a, f) == pytest.approx(getattr(b, f), rel=1e-12, abs=1e-300), f
            for f in _COUNTS:
                assert getattr(a, f) == getattr(b, f), f
            np.testing.assert_allclose(a.checkpoint_torque, b.checkpoint_torque, rtol=1e-12, atol=1e-9)


def test_cache_key_carries_the_sources():
    """numba keys a cached function by its own file: the driver's closure must hold the hash of every module whose
    kernels or constants it uses, so that an edit there recompiles it (as pitom.path._compiled does)."""
    for module in (_driver._kernels, _driver._pathc, _driver._core, _driver._dense, _driver._klc):
        with open(module.__file__, "rb") as fh:
            assert hashlib.sha256(fh.read()).hexdigest() in _driver.SOURCES_SHA256, module.__name__
    cells = [c.cell_contents for c in _driver.plan.py_func.__closure__ or ()]
    assert _driver.SOURCES_SHA256 in cells


def test_one_crossing_for_a_compiled_segment(puma560, monkeypatch):
    """A rest-to-rest thesis plan of a puma560 Cartesian line is one call into the driver; the same path without
    compiled kernels needs the driver resumed for every switching-point evaluation (C_POINT)."""
    calls = []
    inner = _driver.plan

    def counted(*args):
        calls.append(1)
        return inner(*args)

    monkeypatch.setattr(_driver, "plan", counted)
    path = _segments(puma560)[0]
    plan_segment(puma560, path, mode=PlannerMode.THESIS)
    assert len(calls) == 1
    calls.clear()
    plan = plan_segment(puma560, _Opaque(path), mode=PlannerMode.THESIS)
    assert len(calls) == 1 + plan.path_evaluations - plan.jacobian_evaluations
