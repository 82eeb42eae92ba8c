"""Review 12 (the compiled lowering of task `lower`): the event rows of the lowering fit the driver's buffer, and a
planner's reused scratch (events, the grown knots' rows) carries nothing from one plan into the next.

``_lower._ev`` writes its rows without a bounds check (numba, no boundscheck: a row past the buffer would be a silent
out-of-bounds write), so the buffer must hold the most rows :func:`._lower.lower` can write: 3 per side in step 1
(sd_max, the KLC (5.7), (5.8)), 3 per round of step 2 (a both-sides lowering and two raises back; a one-sided round
writes 1), 3 for the joint lowering after the rounds and its raises, 1 for the back-off; then the driver's own (≤ 4:
E_FREE_SA, E_FREE, E_KNOT_CRUISE, E_KNOT_FREE, each written once, and those are bounds-checked).
"""

from __future__ import annotations

import numpy as np

from pitom.path import CartesianArc, JointLine
from pitom.planning import PlannerMode, _driver, _lower, tvp

import test_tvp_through_rest as case
from test_tvp_through_rest import transition  # noqa: F401  (the fixture)


def test_the_event_buffer_holds_every_row_the_lowering_can_write(puma560):
    most = 2 * 3 + 3 * _lower.MAX_LOWERINGS + 3 + 1
    assert _lower.MAX_ROWS >= most
    assert _driver.N_EVENTS >= _lower.MAX_ROWS + 4
    pl = tvp.TVPPlanner(puma560)
    assert pl._scratch[2].shape == (_driver.N_EVENTS, _lower.N_COLS)


def _outcome(p):
    s, sd, sdd = p.at_time(np.linspace(0.0, p.duration, 23))
    rep = p.report
    return (p.duration, p.sd0, p.sdf, p.sd_cruise, s.tolist(), sd.tolist(), sdd.tolist(), rep.dynamics_evaluations,
            rep.jacobian_evaluations, rep.path_evaluations, str(rep.region), str(rep.tuning),
            [(lw.what, lw.old, lw.new, lw.cause, lw.message) for lw in rep.lowerings])


def test_a_reused_planner_carries_no_rows_into_the_next_plan(puma560, transition):
    """A plan with many lowering rows (the L–L transition's chain: (5.11)/(5.13), raise back, back-off) and one with
    grown KLC knots, then plans without lowerings and the first again: each the same as from a fresh planner."""
    q = np.array(puma560.configurations["qn"], dtype=float)
    line = JointLine(q, q + 0.3, robot=puma560)
    X0 = puma560.fk(q)
    X1 = X0.copy()
    d = np.array([0.172, 0.174, -0.268])
    X1[:3, 3] += d
    arc = CartesianArc(puma560, X0, X0[:3, 3] + 0.5 * d + [-0.078, -0.249, -0.184], X1, q)  # a knot inserted (C_GROWN)
    for mode in PlannerMode:
        reused = tvp.TVPPlanner(puma560, mode=mode, sd_max=case._SD_MAX)
        seq = [(transition, 40.0, 40.0), (line, 0.0, 0.0), (arc, 30.0, 5.0), (line, 0.0, 0.0), (transition, 40.0, 40.0)]
        got = [_outcome(reused.plan(p, a, b)) for p, a, b in seq]
        fresh = [_outcome(tvp.TVPPlanner(puma560, mode=mode, sd_max=case._SD_MAX).plan(p, a, b)) for p, a, b in seq]
        assert got == fresh
        assert len(got[0][-1]) >= 4 and got[1][-1] == [] and got[3][-1] == []
        assert got[2][8] > 5  # the arc's KLC: 5 even knots and the inserted one(s)
