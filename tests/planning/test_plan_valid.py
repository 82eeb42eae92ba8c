"""The motion stage's lean planner call (``TVPPlanner._plan_valid`` on ``tvp._default_planner``'s planner, issue 11:
replanning latency) gives plan_segment's plan bit for bit, and the plans' lazily built parts (the report, its
lowerings, the guaranteed plan's checkpoints) are the same whether read before or after one another.

Requests: seeded segments (puma560 Cartesian lines and arcs, joint lines and Béziers on puma560 and
planar2-vertical, a blend transition), boundary speeds from rest to far above the KLC (lowered), below
SPEED_FLOOR (rest), with and without a speed cap, 5 and 9 knots, torque scales 1 and 0.8, both planners' call
orders. A refusal must be the same error with the same text.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import pitom
from pitom.errors import PitomError, PlanningError
from pitom.path import CartesianLine, blend_transition
from pitom.planning import plan_segment
from pitom.planning import tvp

from planning_segments import random_cartesian_segment, random_joint_segment

_TS = np.linspace(0.0, 1.0, 23)


def _record(plan):
    """Everything a plan says, as exact text (repr of floats is exact): fields, report, checkpoints, KLC, samples."""
    fields = [f.name for f in dataclasses.fields(plan)]
    rec = [(name, repr(getattr(plan, name))) for name in fields if name not in ("klc",) and
           not name.startswith("checkpoint") and name not in ("tau_limit", "qd_limit")]
    rec += [(name, np.asarray(getattr(plan, name)).tolist()) for name in fields if name.startswith("checkpoint")]
    rec += [("limits", plan.tau_limit.tolist(), plan.qd_limit.tolist()),
            ("klc", plan.klc.knots.tolist(), plan.klc.values.tolist(), plan.klc.path_evaluations),
            ("lowered", plan.lowered),
            ("at_time", [tuple(float(x) for x in plan.at_time(t * plan.duration)) for t in _TS])]
    return rec


def _outcome(call):
    try:
        return ("plan", _record(call()))
    except PitomError as exc:
        return ("error", type(exc).__name__, str(exc))


def _requests(rng, n):
    """(robot name, path maker, sd0, sdf, sd_max, knots, torque_scale) of n seeded requests."""
    speeds = [0.0, 0.0, 3e-13, 0.05, 0.4, 1.0, 2.5, 40.0]
    for k in range(n):
        name, kind = [("puma560", "line"), ("puma560", "arc"), ("puma560", "jline"), ("puma560", "jbezier"),
                      ("planar2-vertical", "jline"), ("planar2-vertical", "jbezier")][k % 6]
        sd0 = float(rng.choice(speeds)) * float(rng.uniform(0.5, 1.5))
        sdf = float(rng.choice(speeds)) * float(rng.uniform(0.5, 1.5))
        cap = math.inf if rng.uniform() < 0.5 else float(rng.uniform(0.3, 3.0))
        yield name, kind, sd0, sdf, cap, int(rng.choice([5, 9])), float(rng.choice([1.0, 0.8]))


def _path(robot, kind, rng):
    if kind in ("line", "arc"):
        return random_cartesian_segment(kind, robot, rng)
    return random_joint_segment("line" if kind == "jline" else "bezier", robot, rng)


@pytest.mark.portable
def test_the_lean_call_gives_plan_segments_plan_bit_for_bit():
    rng = np.random.default_rng(1111)
    robots = {n: pitom.load_robot(n) for n in ("puma560", "planar2-vertical")}
    n_plans = n_errors = 0
    for i, (name, kind, sd0, sdf, cap, knots, ts) in enumerate(_requests(rng, 60)):
        robot = robots[name]
        path = _path(robot, kind, rng)
        planner = tvp._default_planner(robot, ts, knots)

        def ref():
            return plan_segment(robot, path, sd0, sdf, torque_scale=ts, klc_knots=knots, sd_max=cap)

        def lean():
            return planner._plan_valid(path, sd0, sdf, cap)

        if i % 2:  # both orders: the planner's scratch is rewritten by every plan
            a, b = _outcome(ref), _outcome(lean)
        else:
            b, a = _outcome(lean), _outcome(ref)
        assert a == b, (i, name, kind, sd0, sdf, cap, knots, ts)
        n_plans += a[0] == "plan"
        n_errors += a[0] == "error"
    assert n_plans >= 40  # most requests are planned (the rest: refusals, compared as errors)


def test_the_lean_call_on_a_blend_transition_and_its_planner_is_plan_segments(puma560):
    rng = np.random.default_rng(7)
    a = random_cartesian_segment("line", puma560, rng)
    X = puma560.fk(a.q_end)
    X2 = X.copy()
    X2[:3, 3] += [0.0, 0.1, 0.05]
    b = CartesianLine(puma560, X, X2, a.q_end)
    trans, _ = blend_transition(a, b, 0.02, robot=puma560)
    planner = tvp._default_planner(puma560, 1.0, 5)
    for sd0, sdf in ((0.0, 0.0), (1.5, 2.0), (30.0, 30.0)):
        assert _outcome(lambda: planner._plan_valid(trans, sd0, sdf, math.inf)) == _outcome(
            lambda: plan_segment(puma560, trans, sd0, sdf))
    # the same cached planner object plan_segment uses for these options
    plan_segment(puma560, trans, 0.0, 0.0)
    assert tvp._LAST[2] is planner
    assert tvp._default_planner(puma560, 1.0, 5) is planner


def test_the_comparison_sees_a_changed_plan(puma560):
    """The record of the test above differs for a plan that differs in one float, in a checkpoint, in a request."""
    rng = np.random.default_rng(3)
    path = random_cartesian_segment("line", puma560, rng)
    plan = plan_segment(puma560, path, 0.3, 0.2)
    rec = _record(plan)
    assert _record(plan_segment(puma560, path, 0.3, 0.2)) == rec
    assert _record(dataclasses.replace(plan, duration=math.nextafter(plan.duration, 1.0))) != rec
    torque = plan.checkpoint_torque.copy()
    torque[0, 0] += 1e-9
    assert _record(dataclasses.replace(plan, checkpoint_torque=torque)) != rec
    assert _record(tvp._default_planner(puma560, 1.0, 5)._plan_valid(path, 0.3, 0.2 * (1 + 1e-15), math.inf)) != rec


def test_bad_boundary_speeds_raise_plans_errors(puma560):
    rng = np.random.default_rng(5)
    path = random_cartesian_segment("line", puma560, rng)
    planner = tvp._default_planner(puma560, 1.0, 5)
    for bad in (math.nan, math.inf, -1.0, -1e-300, "0.1", True, np.float64(math.nan)):
        with pytest.raises(PlanningError) as want:
            planner.plan(path, bad, 0.0)
        with pytest.raises(PlanningError) as got:
            planner._plan_valid(path, bad, 0.0, math.inf)
        assert str(got.value) == str(want.value)
        with pytest.raises(PlanningError) as want:
            planner.plan(path, 0.0, bad)
        with pytest.raises(PlanningError) as got:
            planner._plan_valid(path, 0.0, bad, math.inf)
        assert str(got.value) == str(want.value)
    # below the floor is rest, as plan_segment reads it; a numpy float is read as its value
    assert _record(planner._plan_valid(path, 5e-13, np.float64(0.25), math.inf)) == _record(
        plan_segment(puma560, path, 5e-13, np.float64(0.25)))


def test_lazy_parts_agree_in_any_order_of_access(puma560):
    """The counters read before the report is built equal the report's; lowerings and checkpoints read in either
    order equal each other (the lazy parts are built from copies: later plans of the planner do not change them)."""
    rng = np.random.default_rng(9)
    path = random_cartesian_segment("arc", puma560, rng)
    planner = tvp._default_planner(puma560, 1.0, 5)
    names = ("dynamics_evaluations", "extra_dynamics_evaluations", "jacobian_evaluations", "path_evaluations",
             "region", "tuning", "verified", "verify_torque_ratio", "verify_speed_ratio")
    first = planner._plan_valid(path, 40.0, 40.0, math.inf)  # far above the KLC: lowered (records)
    second = planner._plan_valid(path, 40.0, 40.0, math.inf)
    early = [getattr(first, n) for n in names]  # before its report
    assert "report" not in first.__dict__
    for _ in range(3):  # other plans rewrite the planner's scratch
        planner._plan_valid(random_cartesian_segment("line", puma560, rng), 0.5, 0.1, math.inf)
    cp_first = first.checkpoint_torque.tolist()  # checkpoints before the report
    rep = first.report
    assert [repr(x) for x in early] == [repr(getattr(rep, n)) for n in names]
    assert first.lowered and first.lowered == tuple(e.message for e in rep.lowerings)
    rep2 = second.report  # the other order: the report first, then the checkpoints
    assert repr(rep2) == repr(rep)
    assert second.checkpoint_torque.tolist() == cp_first
    assert second.checkpoint_torque is second.checkpoint_torque  # built once
    assert not second.checkpoint_torque.flags.writeable


def test_same_floats_tells_the_sign_of_zero():
    assert tvp._same_floats([0.5, 0.0, 1.0], [0.5, 0.0, 1.0])
    assert not tvp._same_floats([0.5, -0.0, 1.0], [0.5, 0.0, 1.0])
    assert not tvp._same_floats([0.5, 0.0], [0.5, -0.0])
    assert not tvp._same_floats([0.5, 1.0], [0.5, math.nextafter(1.0, 2.0)])
