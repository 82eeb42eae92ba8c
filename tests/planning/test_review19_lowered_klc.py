"""Review 19 (task pycall): a plan's KLC stays its own after later plans of the same planner, also on the route where
Python builds the KLC object from the driver's arrays in the loop (boundary_slopes: the lowering, C_LOWER), whose
arrays were views of the planner's output buffer that the next plan rewrites (the plan's klc changed under it).
"""

from __future__ import annotations

import numpy as np
import pytest

from pitom.planning import PlannerMode, TVPPlanner, plan_segment

from planning_segments import random_cartesian_segment


def _klc(plan):
    k = plan.klc
    return (k.knots.tolist(), k.values.tolist(), k.coef.tolist(), k.critical.tolist(), k.path_evaluations,
            [float(k(s)) for s in np.linspace(0.0, 1.0, 9)])


def _paths(robot, n, seed):
    rng = np.random.default_rng(seed)
    return [random_cartesian_segment(("line", "arc")[k % 2], robot, rng) for k in range(n)]


@pytest.mark.parametrize("mode", list(PlannerMode))
@pytest.mark.parametrize("touch", [False, True], ids=["unread", "read"])
def test_a_lowered_plans_klc_survives_later_plans(puma560, mode, touch):
    paths = _paths(puma560, 6, 3)
    shared = TVPPlanner(puma560, mode=mode, boundary_slopes=True)
    plans = []
    for p in paths:
        plans.append(shared.plan(p, 0.0, 0.0))
        if touch:  # read when made (the KLC's public views cached), then compared after the later plans
            _klc(plans[-1])
    alone = [_klc(TVPPlanner(puma560, mode=mode, boundary_slopes=True).plan(p, 0.0, 0.0)) for p in paths]
    assert [_klc(q) for q in plans] == alone


def test_plan_segment_lowered_klc_survives_the_next_call(puma560):
    a, b = _paths(puma560, 2, 5)
    first = plan_segment(puma560, a, boundary_slopes=True, mode=PlannerMode.THESIS)
    want = TVPPlanner(puma560, mode=PlannerMode.THESIS, boundary_slopes=True).plan(a).klc.values.tolist()
    plan_segment(puma560, b, boundary_slopes=True, mode=PlannerMode.THESIS)
    assert first.klc.values.tolist() == want
