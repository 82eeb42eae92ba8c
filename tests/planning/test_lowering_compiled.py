"""The boundary-speed lowering inside the driver (pitom.planning._lower.lower; before task `lower` the Python loop of
tvp._Planner): its events become the same Lowering records as before, consistent with the plan.

Pinned: every record's message states its own old and new speeds (9 digits) and cause; the records of one side
form a chain (each starts where the previous one of that side ended) from the request to the plan's boundary speed;
nothing is raised above the request; the raise-back and back-off records of the puma560 L–L transition of
test_tvp_through_rest; the lowering called from Python (``boundary_slopes=True``) writes the same records as the
one inside the driver; switching the back-off off removes its record only. (Bit for bit against the Python loop, errors
included: benchmarks/lowering_dump.py, docs/planning.md 4.)
"""

from __future__ import annotations

import pytest

from pitom.path import JointLine
from pitom.planning import PlannerMode, _driver, plan_segment, tvp

import test_tvp_through_rest as case
from test_tvp_through_rest import transition  # noqa: F401  (the fixture)

_BOUNDARY = ("sd_max", "KLC (5.7)", "no torque-feasible acceleration (5.8)")


def _speeds_before_tuning(plan):
    """The (sd0, sdf) chains of the boundary-speed lowering: the records up to the first of the tuning, the
    speed bound or the dense guarantee."""
    out = []
    for lw in plan.report.lowerings:
        if lw.cause.startswith(("free-boundary", "joint speed between", "dense guarantee")) or lw.what == "cruise":
            break
        out.append(lw)
    return out


def _check_chain(plan, req0, reqf):
    cur = [req0, reqf]
    for lw in _speeds_before_tuning(plan):
        fmt = lambda x: f"{x:.9g}"  # noqa: E731
        if lw.what == "sd0 and sdf":
            assert (lw.old[0], lw.old[1]) == (cur[0], cur[1]), (lw, cur)
            assert f"from {fmt(lw.old[0])}, {fmt(lw.old[1])} to {fmt(lw.new[0])}, {fmt(lw.new[1])} 1/s" in lw.message
            assert lw.new[0] <= lw.old[0] and lw.new[1] <= lw.old[1]
            cur = list(lw.new)
        else:
            side = ("sd0", "sdf").index(lw.what)
            assert lw.old == cur[side], (lw, cur)
            assert lw.message.startswith(f"{lw.what} ")
            assert fmt(lw.old) in lw.message and fmt(lw.new) in lw.message
            if lw.cause == "raised back":
                assert lw.old < lw.new <= (req0, reqf)[side]
            else:
                assert lw.new < lw.old
            cur[side] = lw.new
        if lw.cause not in _BOUNDARY + ("raised back", "back-off from rest"):
            assert lw.cause in lw.message  # a (5.11)/(5.13) failure: its reason is the message's tail
    assert cur[0] <= req0 and cur[1] <= reqf
    return cur


@pytest.mark.parametrize("r", [20.0, 40.0])
@pytest.mark.parametrize("mode", list(PlannerMode))
def test_transition_lowering_records(puma560, transition, r, mode):
    trans = transition
    plan = plan_segment(puma560, trans, r, r, sd_max=case._SD_MAX, mode=mode)
    cur = _check_chain(plan, r, r)
    causes = [lw.cause for lw in plan.report.lowerings]
    assert "raised back" in causes and "back-off from rest" in causes, causes
    if mode is PlannerMode.THESIS:  # no dense guarantee after: the chain ends at the plan's speeds unless tuned
        if not any(c.startswith(("free-boundary", "joint speed")) for c in causes):
            assert (plan.sd0, plan.sdf) == tuple(cur)
    slopes = plan_segment(puma560, trans, r, r, sd_max=case._SD_MAX, mode=mode, boundary_slopes=True)
    assert _speeds_before_tuning(slopes) == _speeds_before_tuning(plan)  # the kernel from Python = inside


def test_boundary_caps_and_klc_records(planar2):
    q = planar2.configuration("home")
    path = JointLine(q, q + 0.2, robot=planar2)
    kl = plan_segment(planar2, path, mode=PlannerMode.THESIS).klc.values
    plan = plan_segment(planar2, path, 300.0, 50.0, sd_max=0.5 * kl[0], mode=PlannerMode.THESIS)
    recs = _speeds_before_tuning(plan)
    assert [(lw.what, lw.cause) for lw in recs[:2]] == [("sd0", "sd_max"), ("sdf", "sd_max")]
    assert recs[0].message == f"sd0 lowered from 300 to sd_max {0.5 * kl[0]:.9g} 1/s"
    plan = plan_segment(planar2, path, 300.0, 50.0, mode=PlannerMode.THESIS)
    recs = _speeds_before_tuning(plan)
    assert [(lw.what, lw.cause, lw.new) for lw in recs[:2]] == [("sd0", "KLC (5.7)", kl[0]), ("sdf", "KLC (5.7)", kl[-1])]
    _check_chain(plan, 300.0, 50.0)


def test_back_off_switch_changes_only_the_back_off(puma560, transition):
    trans = transition
    on = tvp.TVPPlanner(puma560, mode=PlannerMode.THESIS)
    off = tvp.TVPPlanner(puma560, mode=PlannerMode.THESIS)
    off._st0[_driver.S_BACK_OFF] = 0.0
    a = on.plan(trans, 40.0, 40.0, sd_max=case._SD_MAX)
    b = off.plan(trans, 40.0, 40.0, sd_max=case._SD_MAX)
    ra, rb = _speeds_before_tuning(a), _speeds_before_tuning(b)
    assert ra[-1].cause == "back-off from rest" and "back-off from rest" not in [lw.cause for lw in rb]
    assert ra[:-1] == rb
