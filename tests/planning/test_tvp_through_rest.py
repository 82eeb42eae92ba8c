"""Plans through rest: the reproducer of the motion stage's "zero speed over a finite distance" refusals.

A puma560 L–L blend transition (from the seeded J+5L programs of benchmarks/bench_motion.py, seed 5,
program 2) with fast boundary requests: the free-boundary shape decelerates to rest at s_a (v = 0,
s_a = s_c, the collapsed region of (5.12)). The sequential tuning's step 2 then placed the last ramp
from w = 0 with the end's extreme acceleration at s_c' > s_a, i.e. a "cruise" at ṡ = 0 over [s_a, s_c']
(0.37 long for one request, 1.02e-12 — rounding — for another), which _phase_times refused
(PlanningError), for every boundary factor the motion planner retried but 0. Now a last ramp from rest
after s_a is not admissible there (_core.last_ramp) and the simultaneous tuning (5.25) keeps s_c = s_a.
Since the back-off from rest (_lower.lower, docs/planning.md 1.4 (vii)) such a through-rest shape is
replaced by scaled-down boundary speeds predicted faster, so the default answers here no longer stop; the
last-ramp fix is still what makes a through-rest plan valid where one remains (no factor predicted faster,
or the tuning itself reaching rest); test_through_rest_shape_is_planned_without_back_off keeps that covered.
"""

from __future__ import annotations

import numpy as np
import pytest

from pitom.path import CartesianLine, blend_transition
from pitom.planning import PlannerMode, TuningMode, _driver, plan_segment, tvp

from test_tvp_guarantee import check_guaranteed, check_thesis

_X0 = [[0.3482358927639505, 0.18036323093897239, 0.9198917696751883, 0.7898858011436082],
       [0.20977758958100873, 0.9414334782287137, -0.2640006988243934, -0.2223503925344667],
       [-0.9136329273293933, 0.28490719716328883, 0.29000476393342667, 0.5465669891263076],
       [0.0, 0.0, 0.0, 1.0]]
_X1 = [[0.3482358927639503, 0.18036323093897222, 0.9198917696751882, 0.823948243154259],
       [0.20977758958100864, 0.9414334782287137, -0.2640006988243932, -0.16673049169374105],
       [-0.9136329273293932, 0.2849071971632886, 0.29000476393342683, 0.5465669891263076],
       [0.0, 0.0, 0.0, 1.0]]
_X1B = [[0.34823589276395034, 0.18036323093897216, 0.9198917696751884, 0.8239482431542591],  # FK(_QB): _X1 to 1e-16
        [0.2097775895810089, 0.9414334782287136, -0.2640006988243932, -0.16673049169374102],
        [-0.9136329273293933, 0.28490719716328894, 0.29000476393342656, 0.5465669891263076],
        [0.0, 0.0, 0.0, 1.0]]
_X2 = [[0.3482358927639503, 0.18036323093897222, 0.9198917696751882, 0.8206662834359969],
       [0.20977758958100864, 0.9414334782287137, -0.2640006988243932, -0.16673049169374105],
       [-0.9136329273293932, 0.2849071971632886, 0.29000476393342683, 0.5173314435705821],
       [0.0, 0.0, 0.0, 1.0]]
_QA = [-0.09050413483711939, 0.1798375635640268, -2.1911885243409155, 0.26473160726924494, 0.7574897998687335,
       0.05239681551431108]
_QB = [-0.020204659197501584, 0.10279925257241684, -2.0297266276865376, 0.39152864363396844, 0.6983816318395482,
       -0.08073065522749978]
_RHO = 0.013298750596903115
_SD_MAX = 244.6500766534253  # the programmed TCP speed 5 m/s as the ṡ cap (pitom.motion)
# (sd0, sdf) requests the motion planner made: the first left a zero-speed cruise 0.374 long, the second one
# 1.02e-12 long
REQUESTS = [(90.76336890794548, 98.40014170385547), (51.03999315043459, 9.840014170385547),
            (27.22901067238364, 29.52004251115664)]


@pytest.fixture(scope="module")
def transition(puma560):
    a = CartesianLine(puma560, np.array(_X0), np.array(_X1), np.array(_QA), check_points=201, lazy_check=True)
    b = CartesianLine(puma560, np.array(_X1B), np.array(_X2), np.array(_QB), check_points=201, lazy_check=True)
    trans, _ = blend_transition(a, b, _RHO, robot=puma560, joint_cut="fraction")
    return trans


def _no_rest_cruise(plan):
    """A cruise of positive length moves (ṡ > 0 there); a plan through rest has s_c = s_a."""
    assert plan.s_c == plan.s_a or plan.sd_cruise > 0.0, (plan.s_a, plan.s_c, plan.sd_cruise)
    assert np.isfinite(plan.duration) and plan.duration > 0.0


@pytest.mark.parametrize("knots", [5, 9])
@pytest.mark.parametrize("req", REQUESTS)
def test_transition_through_rest_is_planned(puma560, transition, req, knots):
    plan = plan_segment(puma560, transition, *req, klc_knots=knots, sd_max=_SD_MAX)
    _no_rest_cruise(plan)
    check_guaranteed(puma560, transition, plan)
    assert 0.0 < plan.sd0 <= req[0] and 0.0 < plan.sdf <= req[1]


@pytest.mark.parametrize("req", REQUESTS[:2])
def test_transition_through_rest_other_modes(puma560, transition, req):
    thesis = plan_segment(puma560, transition, *req, sd_max=_SD_MAX, mode=PlannerMode.THESIS)
    _no_rest_cruise(thesis)
    check_thesis(puma560, transition, thesis)
    simul = plan_segment(puma560, transition, *req, sd_max=_SD_MAX, tuning=TuningMode.SIMULTANEOUS)
    _no_rest_cruise(simul)
    check_guaranteed(puma560, transition, simul)


@pytest.mark.parametrize("tuning", [TuningMode.SEQUENTIAL, TuningMode.SIMULTANEOUS])
def test_through_rest_shape_is_planned_without_back_off(puma560, transition, tuning):
    """The last-ramp fix on a shape that really goes through rest: with the back-off from rest disabled the
    initial shape of REQUESTS[0] brakes to rest at s_a = s_c inside the segment (what the tests above
    exercised before the back-off); the tuned plan keeps s_c = s_a and meets the default mode's contracts."""
    planner = tvp.TVPPlanner(puma560, tuning=tuning)
    planner._st0[_driver.S_BACK_OFF] = 0.0  # the compiled lowering (_lower.lower) without its back-off
    plan = planner.plan(transition, *REQUESTS[0], sd_max=_SD_MAX)
    assert plan.sd_cruise == 0.0 and plan.s_a == plan.s_c and 0.0 < plan.s_a < 1.0
    _no_rest_cruise(plan)
    check_guaranteed(puma560, transition, plan)


# The free-boundary sweep of docs/planning.md section 5 (benchmarks/free_boundary_sweep.py): sd0 = sdf = r.
SWEEP = (1.0, 10.0, 19.5, 19.8, 19.9, 20.0, 21.0, 22.0, 25.0, 30.0, 40.0, 98.4)


def test_free_boundary_answer_not_slower_than_rest_where_a_lower_request_is_faster(puma560, transition):
    """On the reproducer family (sd0 = sdf = r), no answer is slower than the rest-to-rest plan when a lower
    request of the family has an answer faster than it, and no answer stops inside the segment: for r in
    SWEEP, t_f(r) < t_f(0, 0) whenever t_f(r') < t_f(0, 0) for some r' < r, and ṡ > 0 on the open segment
    (cruise speed > 0 unless the cruise is at s = 0 or 1). Monotone-ish: t_f(r) ≤ 1.25 min_{r' < r} t_f(r')
    (1.074 measured, at r = 19.8, where the request is kept). Before the back-off, r in 19.9–98.4 braked
    to rest at s_a = s_c ≈ 0.17–0.53 (t_f 0.096–0.108 s against 0.086 s rest to rest, 0.042 s at r = 19.5)."""
    rest = plan_segment(puma560, transition, 0.0, 0.0, sd_max=_SD_MAX).duration
    best = np.inf
    for r in SWEEP:
        plan = plan_segment(puma560, transition, r, r, sd_max=_SD_MAX)
        assert 0.0 < plan.sd0 <= r and 0.0 < plan.sdf <= r
        assert plan.sd_cruise > 0.0 or plan.s_c in (0.0, 1.0) or plan.s_a in (0.0, 1.0), (r, plan.s_a, plan.s_c)
        if best < rest:
            assert plan.duration < rest, (r, plan.duration, rest)
        if np.isfinite(best):
            assert plan.duration <= 1.25 * best, (r, plan.duration, best)
        best = min(best, plan.duration)
        if r in (19.9, 40.0):  # answers that went through rest before: the default mode's contracts
            check_guaranteed(puma560, transition, plan)
