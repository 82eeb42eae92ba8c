"""Review 15 of slowj (3942084): ``_core.shape`` allows 8.9e-16·|a| (the rounding of s_a, 1 − s_c times the ramp's
slope) in its check that the ramps meet the KLC at their switching points. Relative to KLC² that allowance is
largest for the slowest lines (KLC ~ f·q̇_max/|Δq|: at f = 1e-6 on puma560 it is ~1e-3 of KLC²), so the question is
whether it lets a plan's joint speed exceed the contract: q̇ ≤ q̇_max (1 + 1e-9) on dense samples in the default
(guaranteed) mode, and for joint lines in thesis mode too (docs/planning.md 1.7: a bound there).

It cannot by construction — the ramps' speed at the switching point *is* the cruise speed V (the allowance only
forgives the rounding of the expression that recomputes it), and the guaranteed mode's dense check bounds the speed
independently of ``shape`` — and measured: 6192 plans (3 robots × 6 random joint lines × 43 fractions 1e-7…1 × both
modes, seeds 0–3 of benchmarks/review15_slow_ramps.py, review 15) had a worst ratio 1 − 1.0e-10 guaranteed and 1 + 2.2e-16 thesis,
none refused. This test keeps a seeded part of that sweep, with samples at s_a, s_c and dense in both ramps."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.motion import MoveJ, plan_motion
from pitom.motion.planner import _LimitsView, _ScaledLimits
from pitom.path import JointLine
from pitom.planning import PlannerMode, plan_segment

pytestmark = pytest.mark.portable  # (a sweep of plans whose ramps are rounding-sized: rerun in another environment)

FRACTIONS = np.geomspace(1e-7, 1.0, 15)


def _speed_ratio(path, plan, qd_max):
    T = plan.duration
    t = np.concatenate([np.linspace(0.0, T, 3001), [plan.t_a, plan.t_c], np.linspace(0.0, plan.t_a, 65),
                        np.linspace(plan.t_c, T, 65)])
    s, sd, _ = (np.asarray(a, dtype=float) for a in plan.at_time(np.clip(t, 0.0, T)))
    _, dq, _ = path.evaluate(np.clip(s, 0.0, 1.0))
    return float(np.max(np.abs(dq * sd[:, None]) / qd_max))


@pytest.mark.parametrize("name", ["puma560", "planar2-vertical"])
@pytest.mark.parametrize("mode", [PlannerMode.GUARANTEED, PlannerMode.THESIS])
def test_slow_joint_lines_keep_the_joint_speed_limit_on_dense_samples(name, mode):
    r = pitom.load_robot(name)
    lo, hi = r.limits.q_min, r.limits.q_max
    rng = np.random.default_rng(15)
    worst = 0.0
    for _ in range(3):
        q0 = lo + (hi - lo) * rng.uniform(0.3, 0.7, r.dof)
        path = JointLine(q0, np.clip(q0 + rng.uniform(-0.4, 0.4, r.dof), lo, hi))
        for f in FRACTIONS:
            view = _LimitsView(r)
            view.limits = _ScaledLimits(r.limits, r.limits.qd_max * f)
            plan = plan_segment(view, path, 0.0, 0.0, mode=mode)  # (every fraction plans: review 14's finding)
            worst = max(worst, _speed_ratio(path, plan, view.limits.qd_max))
    assert worst <= 1.0 + 1e-9, worst
    assert worst >= 1.0 - 1e-6  # (the cruise is at the limit: the samples reach it)


def test_slow_movej_through_plan_motion_keeps_the_scaled_limit():
    r = pitom.load_robot("puma560")
    q0 = 0.3 * np.ones(6)
    for f in (1e-6, 3e-5, 1e-3):
        tr = plan_motion(r, q0, [MoveJ(q0 + np.array([0.2, -0.1, 0.15, 0.05, -0.2, 0.1]), f)])
        t = np.linspace(0.0, tr.duration, 4001)
        qd = tr.at_time(t)[1]
        assert np.max(np.abs(qd) / (f * r.limits.qd_max)) <= 1.0 + 1e-9
