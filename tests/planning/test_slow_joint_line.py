"""A slow joint line plans at every speed fraction (review 14's finding).

With the joint-speed limits scaled down (a MoveJ at a fraction f of q̇_max) the last ramp is very short:
1 − s_c ≈ 5e-9 at f = 1e-4. The check that the ramp starts under the KLC, uf − 2 a2 (1 − s_c) ≤ KLC(s_c)² (1 + 1e-12),
then carried the relative rounding error of 1 − s_c (≈ 1e-16/(1 − s_c) ≫ 1e-12) and refused the segment ("last ramp
above the KLC even with sdf = 0") at f = 1e-4, 3e-5, 3e-6, 1e-6 but not at 1e-5 or 1e-3 — the direction of a rounding.
The check's allowance now includes that rounding (an ulp of s times the ramp's slope, _core.shape).
"""
import numpy as np
import pytest

import pitom
from pitom.motion import MoveJ, plan_motion
from pitom.motion.planner import _LimitsView, _ScaledLimits
from pitom.path import JointLine
from pitom.planning import PlannerMode, plan_segment

FRACTIONS = (1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6)


@pytest.fixture(scope="module")
def puma():
    return pitom.load_robot("puma560")


@pytest.mark.parametrize("mode", [PlannerMode.THESIS, PlannerMode.GUARANTEED])
def test_slow_joint_line_plans_at_every_fraction_and_its_time_scales_as_one_over_f(puma, mode):
    q0 = 0.3 * np.ones(6)
    path = JointLine(q0, q0 + 0.2)
    T = []
    for f in FRACTIONS:
        view = _LimitsView(puma)
        view.limits = _ScaledLimits(puma.limits, puma.limits.qd_max * f)
        plan = plan_segment(view, path, 0.0, 0.0, mode=mode)
        assert plan.sd_cruise <= np.min(view.limits.qd_max / 0.2) * (1 + 1e-9)
        T.append(plan.duration * f)
    # the cruise is the KLC (5.7), ṡ = f min(q̇_max)/0.2, and the ramps' share vanishes as f → 0: T·f → 0.2/min(q̇_max)
    T = np.array(T)
    assert np.allclose(T, 0.2 / np.min(puma.limits.qd_max), rtol=1e-4), T


def test_slow_movej_through_plan_motion(puma):
    q0 = 0.3 * np.ones(6)
    for f in (1e-4, 1e-6):
        tr = plan_motion(puma, q0, [MoveJ(q0 + 0.2, f)])
        assert np.allclose(tr.at_time(tr.duration)[0], q0 + 0.2, atol=1e-12)
        assert tr.duration * f == pytest.approx(0.2 / np.min(puma.limits.qd_max), rel=1e-4)
