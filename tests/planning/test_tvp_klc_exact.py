"""ṡ ≤ KLC between grid points: the exact ramp-versus-spline check (review of issue 4, finding 1).

The sequential tuning's step 2 moves s_c and so builds a new last ramp, linear in ṡ²; it used to be
checked against the KLC only on the planner's grid, and the spline curves between grid points: the
10th seeded puma560 arc below went 1.98e-3 1/s above its own KLC at s = 0.919 (contract: 1e-9).
"""

from __future__ import annotations

import numpy as np
import pytest

from pitom.planning import TuningMode, plan_segment
from pitom.planning.klc import KinematicLimitCurve

from planning_segments import random_cartesian_segment


def _draws(robot, seed, n):
    """The review's draw order: path, sd0, sdf, torque scale (speeds up to 6 1/s, 30 % zero)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        path = random_cartesian_segment("arc", robot, rng)
        sd0 = rng.uniform(0, 6) if rng.random() < 0.7 else 0.0
        sdf = rng.uniform(0, 6) if rng.random() < 0.7 else 0.0
        out.append((path, sd0, sdf, float(rng.uniform(0.5, 1.0))))
    return out


def _max_excess(plan, n=20001):
    t = np.linspace(0.0, plan.duration, n)
    s, sd, _ = plan.at_time(t)
    return float(np.max(sd - plan.klc(s)))


def test_ramp_excess_matches_dense_sampling():
    """KinematicLimitCurve.ramp_excess: never below the dense-sampled maximum of u − KLC², equal to it when
    positive (seeded random splines and ramps)."""
    rng = np.random.default_rng(7)
    n_pos = 0
    for _ in range(300):
        k = int(rng.integers(2, 8))
        x = np.sort(np.r_[0.0, rng.uniform(0, 1, k - 2), 1.0])
        y = rng.uniform(1, 5, k)
        try:
            c = KinematicLimitCurve(x, y, 0)
        except Exception:  # a dipping spline: not this test's subject
            continue
        a, b = np.sort(rng.uniform(0, 1, 2))
        ua, slope = rng.uniform(0, 25), rng.uniform(-40, 40)
        ex, s_ex = c.ramp_excess(a, b, ua, slope)
        ss = np.linspace(a, b, 100001)
        dense = ua + slope * (ss - a) - c(ss) ** 2
        assert ex >= dense.max() - 1e-12 * (1.0 + abs(dense.max()))  # rounding of the piece-local form
        if ex > 0:
            n_pos += 1
            assert ex == pytest.approx(dense.max(), abs=1e-7)
            assert a <= s_ex <= b
    assert n_pos > 50  # both outcomes exercised
    from pitom.errors import PlanningError

    with pytest.raises(PlanningError, match="empty interval"):  # b < a: no interval to bound
        c.ramp_excess(0.6, 0.4, 1.0, 0.0)


def test_review_case_sequential_stays_under_klc(puma560):
    """The reviewed case: 10th arc of default_rng(999), sd0 = 0.965, sdf = 4.016, torque scale 1 and the
    drawn 0.894. Before the fix max(ṡ − KLC) = 1.983e-3 (scale 1) and 4.19e-4 (0.894); now ≤ 1e-9."""
    path, sd0, sdf, ts = _draws(puma560, 999, 10)[9]
    assert sd0 == pytest.approx(0.9651718, abs=1e-6) and sdf == pytest.approx(4.0163341, abs=1e-6)
    for scale in (1.0, ts):
        for mode in TuningMode:
            plan = plan_segment(puma560, path, sd0, sdf, torque_scale=scale, tuning=mode)
            assert _max_excess(plan) <= 1e-9, (scale, mode)


def test_seeded_arc_sweep_under_klc(puma560):
    """Fast boundary speeds on seeded puma560 arcs, default (sequential) tuning: ṡ ≤ KLC + 1e-9 on
    20001 dense samples."""
    for seed in (999, 5):
        for path, sd0, sdf, ts in _draws(puma560, seed, 12):
            plan = plan_segment(puma560, path, sd0, sdf, torque_scale=ts)
            assert _max_excess(plan) <= 1e-9, (seed, sd0, sdf, ts)


def test_initial_shape_ramp_stays_under_klc(planar2):
    """The initial shape's ramps were also checked on the grid only: the 30th planar2 Bézier of
    default_rng(2) (speeds up to 6 1/s, both lowered to the KLC) had its last ramp, nearly tangent to the
    KLC near the knot s = 0.75, 7.78e-7 1/s above it at s = 0.7481, in both tuning modes; now ≤ 1e-9."""
    from planning_segments import random_joint_segment

    rng = np.random.default_rng(2)
    for _ in range(30):
        path = random_joint_segment("bezier", planar2, rng)
        sd0 = rng.uniform(0, 6) if rng.random() < 0.7 else 0.0
        sdf = rng.uniform(0, 6) if rng.random() < 0.7 else 0.0
        ts = float(rng.uniform(0.5, 1.0))
    assert sd0 == pytest.approx(4.3707449, abs=1e-6) and ts == pytest.approx(0.9597068, abs=1e-6)
    for mode in TuningMode:
        plan = plan_segment(planar2, path, sd0, sdf, torque_scale=ts, tuning=mode)
        assert _max_excess(plan, 200001) <= 1e-9, mode
