"""TVPPlanner (the planner object owning its evaluator and grids) and the plan's report as data."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.errors import PlanningError
from pitom.path import JointBezier, JointLine
from pitom.planning import Lowering, PlannerMode, PlanReport, TVPPlanner, plan_segment
from pitom.planning.dynamics import DynamicsEvaluator

_FIELDS = ("duration", "t_a", "t_c", "s_a", "s_c", "sd0", "sdf", "sd_cruise", "sdd_start", "sdd_end", "lowered",
           "region", "tuning", "dynamics_evaluations", "extra_dynamics_evaluations", "jacobian_evaluations",
           "path_evaluations", "verified")


@pytest.mark.parametrize("mode", list(PlannerMode))
def test_planner_reused_equals_plan_segment(planar2_vertical, mode):
    robot = planar2_vertical
    planner = TVPPlanner(robot, mode=mode, torque_scale=0.9)
    paths = [JointLine([-0.5, 1.2], [0.6, 0.4]), JointBezier([[-0.4, 1.1], [-0.35, 2.0], [-1.17, 2.34]]),
             JointLine([0.3, 0.9], [0.2, 1.6])]
    for path, (sd0, sdf) in zip(paths * 2, [(0.0, 0.0), (3.0, 1.0), (0.5, 9.0)] * 2):
        a = planner.plan(path, sd0, sdf)
        b = plan_segment(robot, path, sd0, sdf, mode=mode, torque_scale=0.9)
        for f in _FIELDS:
            assert getattr(a, f) == getattr(b, f), f
        assert np.array_equal(a.checkpoint_torque, b.checkpoint_torque)
        assert isinstance(a.report, PlanReport) and a.report.dynamics_evaluations == a.dynamics_evaluations


def test_report_holds_lowerings_as_data(planar2):
    plan = plan_segment(planar2, JointLine([-0.5, 0.3], [0.6, 1.2]), 0.0, 2.0, sd_max=1.0)
    first = plan.report.lowerings[0]
    assert isinstance(first, Lowering)
    assert (first.what, first.old, first.new, first.cause) == ("sdf", 2.0, 1.0, "sd_max")
    assert plan.lowered == tuple(e.message for e in plan.report.lowerings)
    for e in plan.report.lowerings:  # lowerings lower (never a raise in this plan)
        assert e.new < e.old


def test_planner_rejects_bad_options_and_foreign_evaluator(planar2, puma560):
    with pytest.raises(PlanningError, match="torque_scale"):
        TVPPlanner(planar2, torque_scale=2.0)
    with pytest.raises(PlanningError, match="sd_max"):
        TVPPlanner(planar2, sd_max=-1.0)
    with pytest.raises(PlanningError, match="evaluator"):
        TVPPlanner(planar2, evaluator=DynamicsEvaluator(puma560))
    with pytest.raises(PlanningError, match="robot"):
        TVPPlanner(None)


@pytest.mark.parametrize("mode", list(PlannerMode))
def test_sd_max_per_plan_equals_a_planner_built_with_it(puma560, mode):
    """sd_max is a per-plan input: one planner asked with caps that change from plan to plan (the motion stage's
    v/‖p'‖ per piece; the cap binding, lowering a boundary request or not binding) gives the plans of a planner built
    with each cap, and plan_segment's; None is the planner's own cap."""
    from planning_segments import random_cartesian_segment

    robot = puma560
    rng = np.random.default_rng(77)
    shared = TVPPlanner(robot, mode=mode, sd_max=3.0)
    for k in range(6):
        path = random_cartesian_segment("line" if k % 2 else "arc", robot, rng)
        free = plan_segment(robot, path, 0.0, 0.0, mode=mode).sd_cruise
        for frac, sd0, sdf in ((0.5, 0.0, 0.0), (0.8, 0.9, 0.2), (2.0, 0.3, 0.0)):  # binding, lowering, not binding
            cap = frac * free
            req0, reqf = sd0 * free, sdf * free
            a = shared.plan(path, req0, reqf, sd_max=cap)
            b = TVPPlanner(robot, mode=mode, sd_max=cap).plan(path, req0, reqf)
            c = plan_segment(robot, path, req0, reqf, mode=mode, sd_max=cap)
            t = np.linspace(0.0, a.duration, 41)
            for other in (b, c):
                for f in _FIELDS:
                    assert getattr(a, f) == getattr(other, f), (k, frac, f)
                assert np.array_equal(a.checkpoint_torque, other.checkpoint_torque)
                assert all(np.array_equal(x, y) for x, y in zip(a.at_time(t), other.at_time(t)))
            assert a.sd_cruise <= cap
        own = shared.plan(path, 0.0, 0.0)
        assert own.sd_cruise <= 3.0 and own.duration == TVPPlanner(robot, mode=mode, sd_max=3.0).plan(path).duration
    with pytest.raises(PlanningError, match="sd_max"):
        shared.plan(path, sd_max=-1.0)
    with pytest.raises(PlanningError, match="sd_max"):
        plan_segment(robot, path, sd_max=None)
