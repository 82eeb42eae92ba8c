"""Issue 4: ṡ_max (5.7) dipping between the five even KLC knots (a peak of some |f'_i| there).

The even-knot KLC predicts f'_i between knots by the cubic Hermite of (f'_i, f''_i) at the knots and
inserts a knot where the predicted ṡ_max falls > 5 % below both knots of an interval (pitom.planning.klc).
Checked here: the seeded puma560 arc that reached 1.64 × qd_max on joint 6 (docs/planning.md) now stays
within the stated default tolerance, ṡ·|f'_i(s)| ≤ 1.05·q̇_max,i on dense samples, with the extra knot
counted in jacobian_evaluations; the Hermite prediction against the true f' on dense s; no knot is added on
joint lines and quadratic Béziers (where the rule provably never fires); and a seeded Cartesian sweep.
"""

from __future__ import annotations

import numpy as np
import pytest

from pitom.planning import PlannerMode, TuningMode, plan_segment
from pitom.planning.dynamics import velocity_limit
from pitom.planning.klc import build_klc

from planning_segments import random_cartesian_segment, random_joint_segment

TOL_SPEED = {"planar2": 1.02, "puma560": 1.05}  # the KLC's own tolerance against the true ṡ_max at the dip
THESIS_SPEED = 1.005  # the thesis mode's dense joint-speed bound (docs/planning.md 1.7, 3)


def _dense_speed_ratio(robot, path, plan, n=3001):
    """max_i,s ṡ(t)·|f'_i(s(t))| / q̇_max,i on n dense samples in t (the true joint speed, f' from the path)."""
    t = np.linspace(0.0, plan.duration, n)
    s, sd, _ = plan.at_time(t)
    _, dq, _ = path.evaluate(s)
    return float(np.max(np.abs(dq) * sd[:, None] / robot.limits.qd_max))


def _issue_arc(puma560):
    """default_rng(2023), 13th arc of random_cartesian_segment, with its draws (sd0 = 1.416, sdf = 0.087)."""
    rng = np.random.default_rng(2023)
    for _ in range(13):
        path = random_cartesian_segment("arc", puma560, rng)
        sd0 = rng.uniform(0, 1.5) if rng.random() < 0.7 else 0.0
        sdf = rng.uniform(0, 1.5) if rng.random() < 0.7 else 0.0
        ts = rng.uniform(0.6, 1.0)
    return path, sd0, sdf, ts


def test_issue_arc_dip_is_caught(puma560):
    path, sd0, sdf, ts = _issue_arc(puma560)
    assert round(sd0, 3) == 1.416 and round(sdf, 3) == 0.087
    s = np.linspace(0.0, 1.0, 4001)
    _, dq, _ = path.evaluate(s)
    true = velocity_limit(dq, puma560.limits.qd_max)
    assert true.min() < 0.96 and 0.55 < s[np.argmin(true)] < 0.6  # the dip: 0.953 1/s near s = 0.58
    for kw in ({}, {"torque_scale": ts}, {"tuning": TuningMode.SIMULTANEOUS}):
        plan = plan_segment(puma560, path, sd0, sdf, **kw, mode=PlannerMode.THESIS)
        assert plan.klc.knots.size > 5  # a knot was added inside the dip's interval ...
        assert plan.jacobian_evaluations == plan.klc.knots.size  # ... and counted
        assert plan.dynamics_evaluations <= 4
        assert np.any((plan.klc.knots > 0.5) & (plan.klc.knots < 0.75))
        vr = _dense_speed_ratio(puma560, path, plan)
        assert vr <= THESIS_SPEED, (kw, vr)  # was 1.64
        # the KLC now sees the dip: at most the stated tolerance above the true limit there
        assert plan.klc(float(s[np.argmin(true)])) <= TOL_SPEED["puma560"] * true.min()


def test_hermite_prediction_of_the_tangent(puma560):
    """The predictor's model: cubic Hermite of f'_i from f'_i, f''_i at two knots, against the true f' on a
    short interval (error shrinks like h⁴: halving h divides it by > 8)."""
    path, *_ = _issue_arc(puma560)
    errs = []
    for h in (0.05, 0.025):
        a, b = 0.55, 0.55 + h
        _, dk, ddk = path.evaluate(np.array([a, b]))
        s = np.linspace(a, b, 101)
        _, dq, _ = path.evaluate(s)
        t = ((s - a) / h)[:, None]
        H = ((2 * t**3 - 3 * t**2 + 1) * dk[0] + (t**3 - 2 * t**2 + t) * h * ddk[0]
             + (-2 * t**3 + 3 * t**2) * dk[1] + (t**3 - t**2) * h * ddk[1])
        errs.append(np.max(np.abs(H - dq)))
    assert errs[1] < errs[0] / 8, errs


@pytest.mark.parametrize("kind", ["line", "bezier"])
def test_no_knot_added_on_joint_paths(kind, planar2):
    rng = np.random.default_rng(31)
    for _ in range(40):
        path = random_joint_segment(kind, planar2, rng)
        klc, _ = build_klc(path, planar2.limits.qd_max, 5)
        np.testing.assert_array_equal(klc.knots, np.linspace(0.0, 1.0, 5))
        assert klc.path_evaluations == 5


@pytest.mark.parametrize("kind,n,seed", [("arc", 16, 2023), ("line", 6, 2024), ("arc", 10, 515)])
def test_seeded_cartesian_sweep_speed_within_tolerance(kind, n, seed, puma560):
    """Seeded sweep (path, ṡ_0, ṡ_f, torque scale from one rng, as the issue arc was drawn): dense joint
    speed ≤ 1.05 × by default (arc-16-2023 contains the issue arc; it failed before the dip refinement)."""
    rng = np.random.default_rng(seed)
    worst = 0.0
    for _ in range(n):
        path = random_cartesian_segment(kind, puma560, rng)
        sd0 = rng.uniform(0, 1.5) if rng.random() < 0.7 else 0.0
        sdf = rng.uniform(0, 1.5) if rng.random() < 0.7 else 0.0
        ts = rng.uniform(0.6, 1.0)
        plan = plan_segment(puma560, path, sd0, sdf, torque_scale=ts, mode=PlannerMode.THESIS)
        assert plan.jacobian_evaluations == plan.klc.knots.size
        worst = max(worst, _dense_speed_ratio(puma560, path, plan))
    assert worst <= THESIS_SPEED, worst


@pytest.mark.slow
@pytest.mark.parametrize("seed", [2023, 2024, 7, 8])
def test_seeded_cartesian_sweep_speed_within_tolerance_long(seed, puma560):
    rng = np.random.default_rng(seed)
    for kind in ("arc", "line"):
        for _ in range(20):
            path = random_cartesian_segment(kind, puma560, rng)
            sd0 = rng.uniform(0, 1.5) if rng.random() < 0.7 else 0.0
            sdf = rng.uniform(0, 1.5) if rng.random() < 0.7 else 0.0
            plan = plan_segment(puma560, path, sd0, sdf, torque_scale=rng.uniform(0.6, 1.0), mode=PlannerMode.THESIS)
            assert _dense_speed_ratio(puma560, path, plan) <= THESIS_SPEED


class _BumpPath:
    """A joint path whose f'_1 has a narrow bump (height A, width w) at s = c, between the knots 0.25 and 0.5:
    invisible in f', f'' at the knots (exp(−39) there), so no Hermite of f' shows it; the knots' q does (Δq_1
    carries the bump's integral A w √π)."""

    dof = 2

    def __init__(self, A=3.0, c=0.375, w=0.02):
        self.A, self.c, self.w = A, c, w

    def evaluate(self, s):
        from math import erf, sqrt, pi
        s_arr = np.atleast_1d(np.asarray(s, dtype=float))
        z = (s_arr - self.c) / self.w
        g = np.exp(-z * z)
        erf_v = np.vectorize(erf)
        q = np.stack([0.1 + s_arr + self.A * self.w * sqrt(pi) / 2 * (erf_v(z) + erf(self.c / self.w)),
                      0.2 + 0.5 * s_arr], axis=1)
        dq = np.stack([1.0 + self.A * g, np.full_like(s_arr, 0.5)], axis=1)
        ddq = np.stack([-2.0 * z / self.w * self.A * g, np.zeros_like(s_arr)], axis=1)
        if np.ndim(s) == 0:
            return q[0], dq[0], ddq[0]
        return q, dq, ddq


def test_chord_check_finds_a_peak_the_hermite_misses(planar2):
    """Issue 13 sweep (puma560 arc k = 10187 at 16.7 × q̇_max in the thesis mode): a peak of |f'_i| between two knots
    whose f', f'' show nothing. The knots' own q tells: ∫ of the Hermite of f'_i over the interval (end-corrected
    trapezoid) against Δq_i — here a mean deviation of 0.42 of the tangent budget, above the 5 % of
    _core.CHORD_TOL, so the interval is halved (counted in JT) until the peak is resolved."""
    path = _BumpPath()
    qd = planar2.limits.qd_max
    s = np.linspace(0.0, 1.0, 20001)
    true = velocity_limit(path.evaluate(s)[1], qd)
    assert true.min() < 0.3 * true.max()  # the bump: ṡ_max falls to 1/4
    plan = plan_segment(planar2, path, 0.0, 0.0, mode=PlannerMode.THESIS)
    knots = plan.klc.knots
    assert knots.size > 5 and plan.jacobian_evaluations == knots.size  # knots added, counted
    assert np.any((knots > 0.25) & (knots < 0.5)) and plan.dynamics_evaluations <= 4
    assert _dense_speed_ratio(planar2, path, plan, n=20001) <= THESIS_SPEED
    # without the bump: no knot is added (the chord check is exact for f' of degree ≤ 3)
    flat = plan_segment(planar2, _BumpPath(A=0.0), 0.0, 0.0, mode=PlannerMode.THESIS)
    assert flat.jacobian_evaluations == 5
