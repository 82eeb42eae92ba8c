"""The Python around the planner's compiled call (task pycall, issue 13 item 4): what it now shares between plans — the
planner's driver state and output buffer (read and written through memoryviews), the previous call's planner found by
identity of its option objects — keeps every plan its own and every plan the same.

- A plan's lazily built parts (KLC, checkpoints, report) read after later plans of the same planner are those of a
  plan made alone, in both modes, also where the driver inserted knots (C_GROWN) or lowered a boundary speed.
- A planner pickled or deep-copied (the Executor is pickled with its planners) plans what the original plans: its
  output views are rebuilt on the clone's own buffer, not left as copies the driver would write instead.
- plan_segment picks the same planner for identical and for equal option objects, another for the same value of
  another type (1 against 1.0, as before).
- The lowering rows kept as float lists give the records the array rows give.
"""

from __future__ import annotations

import copy
import math
import pickle

import numpy as np
import pytest

from pitom.planning import PlannerMode, TVPPlanner, plan_segment
from pitom.planning import _driver, tvp

from planning_segments import random_cartesian_segment

_TS = np.linspace(0.0, 1.0, 17)


def _record(plan):
    """The plan as exact floats and text: the law, the KLC arrays, the checkpoints, the report, samples."""
    klc = plan.klc
    rep = plan.report
    return (repr((plan.duration, plan.t_a, plan.t_c, plan.s_a, plan.s_c, plan.sd0, plan.sdf, plan.sd_cruise,
                  plan.sdd_start, plan.sdd_end)),
            klc.knots.tolist(), klc.values.tolist(), klc.coef.tolist(), klc.critical.tolist(), klc.path_evaluations,
            plan.checkpoint_s.tolist(), plan.checkpoint_sd.tolist(), plan.checkpoint_sdd.tolist(),
            plan.checkpoint_torque.tolist(), repr(rep), plan.lowered,
            [tuple(float(x) for x in plan.at_time(t * plan.duration)) for t in _TS])


def _requests(robot, n, seed):
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        path = random_cartesian_segment(("line", "arc")[k % 2], robot, rng)
        sd0, sdf = (0.0, 0.0) if k % 3 == 0 else (float(rng.uniform(0.0, 2.0)), float(rng.uniform(0.0, 2.0)))
        if k % 5 == 4:
            sd0 = 40.0  # far above the KLC: lowered (event rows)
        out.append((path, sd0, sdf))
    return out


def _grown(planner, reqs):
    """Whether some request of ``reqs`` made the driver insert knots (C_GROWN)."""
    seen = []
    inner = _driver.plan

    def spy(*args):
        code = inner(*args)
        seen.append(code)
        return code

    _driver.plan = spy
    try:
        for path, sd0, sdf in reqs:
            planner.plan(path, sd0, sdf)
    finally:
        _driver.plan = inner
    return _driver.C_GROWN in seen


@pytest.mark.parametrize("mode", [PlannerMode.THESIS, PlannerMode.GUARANTEED])
def test_plans_keep_their_parts_after_later_plans(puma560, mode):
    reqs = _requests(puma560, 24, 71)
    shared = TVPPlanner(puma560, mode=mode)
    unread = [shared.plan(*r) for r in reqs]  # nothing read: every later plan rewrites the planner's buffers
    alone = [_record(TVPPlanner(puma560, mode=mode).plan(*r)) for r in reqs]
    assert [_record(p) for p in unread] == alone
    assert any(p.lowered for p in unread)  # the lowering rows (kept as lists) are in the set
    if mode is PlannerMode.THESIS:  # the set reaches the route where the driver inserts knots
        assert _grown(TVPPlanner(puma560, mode=mode), reqs) and any(len(p.klc.knots) > 5 for p in unread)


@pytest.mark.parametrize("clone", [lambda p: pickle.loads(pickle.dumps(p)), copy.deepcopy], ids=["pickle", "deepcopy"])
@pytest.mark.parametrize("mode", [PlannerMode.THESIS, PlannerMode.GUARANTEED])
def test_a_cloned_planner_plans_what_the_original_plans(puma560, mode, clone):
    reqs = _requests(puma560, 8, 72)
    planner = TVPPlanner(puma560, mode=mode)
    for r in reqs[:3]:  # the buffers hold a previous plan's values when cloned
        planner.plan(*r)
    twin = clone(planner)
    assert twin._even[5].base is twin._out and twin._even[4].base is twin._out  # views of its own buffer
    assert twin._gtail[0] is twin._gout
    for r in reqs:
        a, b = planner.plan(*r), twin.plan(*r)
        assert _record(a) == _record(b)
    first = twin.plan(*reqs[0])
    want = _record(first)
    for r in reqs[1:]:
        twin.plan(*r)
    assert _record(first) == want


def test_plan_segment_reuses_the_planner_for_identical_and_equal_options(puma560):
    path, sd0, sdf = _requests(puma560, 2, 73)[1]
    ts = 0.8
    a = plan_segment(puma560, path, sd0, sdf, torque_scale=ts, mode=PlannerMode.THESIS)
    planner = tvp._LAST[2]
    b = plan_segment(puma560, path, sd0, sdf, torque_scale=ts, mode=PlannerMode.THESIS)  # the same objects
    assert tvp._LAST[2] is planner
    c = plan_segment(puma560, path, sd0, sdf, torque_scale=float("0.8"), mode=PlannerMode.THESIS)  # equal, not the same
    assert tvp._LAST[2] is planner
    assert _record(a) == _record(b) == _record(c)
    plan_segment(puma560, path, sd0, sdf, torque_scale=1, mode=PlannerMode.THESIS)  # 1 is not 1.0: its own planner
    one = tvp._LAST[2]
    plan_segment(puma560, path, sd0, sdf, torque_scale=1.0, mode=PlannerMode.THESIS)
    assert tvp._LAST[2] is not one and tvp._LAST[2] is not planner
    plan_segment(puma560, path, sd0, sdf, torque_scale=1, mode=PlannerMode.THESIS)
    assert tvp._LAST[2] is one


def test_bad_arguments_raise_as_before(puma560):
    path = _requests(puma560, 1, 74)[0][0]
    planner = TVPPlanner(puma560, mode=PlannerMode.THESIS)
    for kw, what in (({"sd0": -1.0}, "sd0"), ({"sdf": math.nan}, "sdf"), ({"sd0": math.inf}, "sd0"),
                     ({"sd_max": 0.0}, "sd_max"), ({"sd_max": -math.inf}, "sd_max"), ({"sd0": "1"}, "sd0")):
        for call in (lambda: planner.plan(path, **kw), lambda: plan_segment(puma560, path, **kw, mode=PlannerMode.THESIS)):
            with pytest.raises(tvp.PlanningError, match=what):
                call()
    # rest below the floor, -0.0 included; a numpy float and an int as their values
    ref = _record(planner.plan(path, 0.0, 0.0))
    for x in (-0.0, 1e-13, np.float64(0.0), 0):
        assert _record(planner.plan(path, x, x)) == ref


def test_lowering_rows_as_lists_give_the_same_records(puma560):
    planner = TVPPlanner(puma560, mode=PlannerMode.THESIS)
    for path, sd0, sdf in _requests(puma560, 10, 75):
        plan = planner.plan(path, 40.0, 40.0)
        rows = plan._lazy[3][4][0]
        assert type(rows) is list and rows
        from_list, from_array = [], []
        tvp._event_notes(rows, len(rows), from_list)
        tvp._event_notes(np.array(rows), len(rows), from_array)
        assert from_list == from_array and tuple(from_list) == plan.report.lowerings
