"""User trial 3, F16 and the F12 addendum: plan_scurve's, toppra_reference's and performance_measures' counts and
first_mode_hz have upper bounds, checked before any work with a PlanningError naming the argument (they hung, ran
out of memory, divided by zero or truncated 3.7 to 3); sd_max's message says inf is valid; TVPPlanner's messages name
TVPPlanner."""

import math

import numpy as np
import pytest

import pitom
from pitom.errors import PlanningError
from pitom.planning import TVPPlanner, plan_scurve, plan_segment
from pitom.planning import metrics as M
from pitom.planning import reference as R
from pitom.planning import scurve as S


@pytest.fixture(scope="module")
def planar2():
    return pitom.load_robot("planar2")


@pytest.fixture(scope="module")
def line():
    return pitom.JointLine([0.1, 0.2], [0.5, 0.9])


def _no_work(monkeypatch, module, name):
    def must_not_run(*a, **k):
        raise AssertionError(f"{name} ran although an argument is out of bounds")

    monkeypatch.setattr(module, name, must_not_run)


@pytest.mark.parametrize("kw, what", [
    (dict(check_samples=10**7), "check_samples"), (dict(check_samples=10**9), "check_samples"),
    (dict(check_samples=S.MAX_CHECK_SAMPLES + 1), "check_samples"), (dict(check_samples=400.0), "check_samples"),
    (dict(dynamics_grid=10**7), "dynamics_grid"), (dict(dynamics_grid=S.MAX_DYNAMICS_GRID + 1), "dynamics_grid"),
    (dict(dynamics_grid=True), "dynamics_grid"),
    (dict(first_mode_hz=1e-300), "first_mode_hz"), (dict(first_mode_hz=1e-12), "first_mode_hz"),
    (dict(first_mode_hz=1e6), "first_mode_hz"), (dict(first_mode_hz=10**400), "first_mode_hz"),
    (dict(first_mode_hz=math.inf), "first_mode_hz"), (dict(first_mode_hz=0.0), "first_mode_hz"),
])
def test_plan_scurve_refuses_out_of_bound_options_before_any_work(planar2, line, kw, what, monkeypatch):
    _no_work(monkeypatch, S, "plan_segment")  # the first work plan_scurve does
    with pytest.raises(PlanningError, match=what):
        plan_scurve(planar2, line, **kw)


def test_plan_scurve_takes_its_bounds(planar2, line):
    # the ends of the stated ranges plan (the caps refuse no valid use)
    lo, hi = S.FIRST_MODE_HZ_RANGE
    for f in (lo, hi):
        sc = plan_scurve(planar2, line, first_mode_hz=f)
        assert sc.duration > 0 and math.isfinite(sc.duration)
    assert plan_scurve(planar2, line, check_samples=20, dynamics_grid=8).duration > 0
    assert plan_scurve(planar2, line, dynamics_grid=np.int64(129)).duration > 0


@pytest.mark.parametrize("kw, what", [
    (dict(gridpoints=10**9), "gridpoints"), (dict(gridpoints=R.MAX_GRIDPOINTS + 1), "gridpoints"),
    (dict(gridpoints=3.7), "gridpoints"), (dict(gridpoints=100.0), "gridpoints"), (dict(gridpoints=2), "gridpoints"),
    (dict(viscous_passes=10**6), "viscous_passes"), (dict(viscous_passes=-1), "viscous_passes"),
    (dict(viscous_passes=1.5), "viscous_passes"),
    (dict(n_dense=10**10), "n_dense"), (dict(n_dense=1), "n_dense"), (dict(n_dense=2001.0), "n_dense"),
])
def test_toppra_reference_refuses_out_of_bound_counts_before_any_work(planar2, line, kw, what, monkeypatch):
    _no_work(monkeypatch, R, "_toppra")  # the first work toppra_reference does
    with pytest.raises(PlanningError, match=what):
        R.toppra_reference(planar2, line, **kw)


def test_performance_measures_refuses_huge_or_fractional_n(planar2, line, monkeypatch):
    plan = plan_segment(planar2, line)
    _no_work(monkeypatch, M, "joint_samples")
    for n in (10**11, M.MAX_DENSE_SAMPLES + 1, 1, 4001.5, True):
        with pytest.raises(PlanningError, match="n must be an integer"):
            M.performance_measures(planar2, line, plan, n=n)


def test_sd_max_message_says_inf_is_valid(planar2, line):
    for bad in (-1, 0, 0.0, -math.inf, math.nan, "3"):
        for call in (lambda: plan_segment(planar2, line, sd_max=bad), lambda: TVPPlanner(planar2, sd_max=bad),
                     lambda: TVPPlanner(planar2).plan(line, sd_max=bad)):
            with pytest.raises(PlanningError, match=r"sd_max must be a real number > 0 \[1/s\] \(inf: no cap\)"):
                call()
    assert plan_segment(planar2, line, sd_max=math.inf).duration == plan_segment(planar2, line).duration


def test_tvp_planner_messages_name_tvp_planner(planar2):
    with pytest.raises(PlanningError, match=r"^TVPPlanner: robot must be a pitom Robot"):
        TVPPlanner("robot")
    with pytest.raises(PlanningError) as exc:
        TVPPlanner(planar2).plan("path")
    assert "plan_segment" not in str(exc.value) and "path must have dof" in str(exc.value)
    with pytest.raises(PlanningError, match=r"^plan_segment: robot must be a pitom Robot"):
        plan_segment("robot", pitom.JointLine([0.0, 0.0], [1.0, 1.0]))
