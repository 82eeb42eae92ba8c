"""Review 5: CurvatureKnots(max_halvings=15.0) passed validation (an integral value) but the KLC build ran
range(15.0 + 1): a bare TypeError, not a PlanningError. Since the merge of `speed`, plan_segment's planner cache
keys on the option values, and CurvatureKnots(max_halvings=15.0) == CurvatureKnots(max_halvings=15) (equal
hashes): after one such request the valid CurvatureKnots(max_halvings=15) got the cached planner holding 15.0 and
failed the same way."""

from __future__ import annotations

import pitom
from pitom.path import JointLine
from pitom.planning import CurvatureKnots, PlannerMode, plan_segment


def test_REVIEW5_DEFECT_integral_float_max_halvings_plans_and_does_not_poison_the_cache():
    r = pitom.load_robot("planar2")  # a fresh robot object: its own planner cache
    path = JointLine([0.3, 0.9], [1.2, 1.6])
    a = plan_segment(r, path, mode=PlannerMode.THESIS, klc_knots=CurvatureKnots(max_halvings=15.0))
    b = plan_segment(r, path, mode=PlannerMode.THESIS, klc_knots=CurvatureKnots(max_halvings=15))
    assert a.duration == b.duration
    assert a.jacobian_evaluations == b.jacobian_evaluations
    assert isinstance(CurvatureKnots(max_halvings=15.0).max_halvings, int)
