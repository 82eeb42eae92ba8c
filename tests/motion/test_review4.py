"""Review 4 of the merge 08f12ee (issue 11): reproducers of defects found in the online arrivals.

Each test names the contract it checks; the programs are prefixes of the seeded random programs of
test_motion_random.py (seeds ≥ 200000, beyond CI's), cut right after the arrival that shows the defect."""

import numpy as np
import pytest

import pitom.motion.planner as mp
from pitom.errors import PathError
from pitom.motion import Wait, plan_motion
from pitom.path import CartesianSegment

from motion_support import switch_jumps
from test_motion_random import random_program


def _prefix(seed, n):
    r, q0, moves, arrivals = random_program(np.random.default_rng(seed))
    assert arrivals is not None
    return r, q0, moves[:n], arrivals[:n]


def test_REVIEW4_DEFECT_an_online_transition_the_planner_refuses_is_a_fallback_not_a_refused_move():
    """planar2 seed 200013, moves 0–6 arriving online: at the arrival of move 6 the planner refuses the
    transition at move 5's target (its KLC spline dips below 0). The robot can stop at move 5's target
    (its segment is planned to rest): the documented fallback (a shrunk zone or a fine point, reported)
    exists, as in look-ahead. On 08f12ee the arrival raised "move 5: the blend piece cannot be planned":
    plan_motion refused the whole program and Executor.submit refused move 6 (dropped from the queue)."""
    r, q0, moves, arrivals = _prefix(200013, 7)
    tr = plan_motion(r, q0, moves, arrivals)
    assert len(tr.waypoints) == len(moves)
    kinds = {e.kind for e in tr.events if e.move_index == 5}
    assert kinds & {"zone_shrunk", "fine_point_fallback"}
    dq, dqd = switch_jumps(tr)
    assert dq <= 1e-9 and dqd <= 1e-9
    q, qd, _ = tr.at_time(tr.duration)
    assert np.all(qd == 0) and np.allclose(q, tr.waypoints[-1], atol=1e-8)


def test_REVIEW4_DEFECT_a_discarded_zone_attempt_leaves_no_pending_check(monkeypatch):
    """An online zone attempt that fails (here: the first fixed-start chain refused, as in the budget
    test) discards its transition, but on 08f12ee the transition stayed in the planner's pending dense
    checks: plan_motion then ran the dense check of a path that is not in the trajectory, and raised a
    MotionError if that unused path failed it. Here the discarded transition is made to fail its dense
    check: the trajectory (blended with the halved zone) must still be returned."""
    from motion_support import thesis_jll

    real = mp.MotionPlanner.solve_chain
    calls = {"fixed": 0}

    def refuse_first_fixed_start(self, pieces, sd_start=0.0, fixed_start=False, **kw):
        if fixed_start and calls["fixed"] == 0 and isinstance(pieces[1].path, CartesianSegment):
            calls["fixed"] += 1
            bad = pieces[1].path  # the L–L transition of this (discarded) attempt, lazily checked

            def fail():
                raise PathError("made to fail (review test)")
            bad.check_dense = fail
            return False
        return real(self, pieces, sd_start, fixed_start, **kw)

    monkeypatch.setattr(mp.MotionPlanner, "solve_chain", refuse_first_fixed_start)
    r, q0, moves = thesis_jll(0.5)
    tr = plan_motion(r, q0, moves, arrivals=[0.0, 0.05, 0.2])
    assert calls["fixed"] == 1
    assert [s.kind for s in tr.segments].count("blend") == 2


def test_REVIEW4_DEFECT_the_replan_budget_bounds_the_plans_of_an_arrival():
    """docs/motion.md section 4 and ``_REPLAN_BUDGET``: an online arrival spends at most 9 plans on blend
    attempts (≈ 1.3 ms, one 2 ms cycle), the first zone's chain included. On 08f12ee the budget only gated a
    *further* zone: planar2 seed 200009, moves 0–5 online, the arrival of move 5 spent 25 plans (649 DT) and
    the arrival of move 1 22. Now the chain stops at the budget and the arrival is a reported fine point."""
    r, q0, moves, arrivals = _prefix(200009, 6)
    tr = plan_motion(r, q0, moves, arrivals)
    worst = max(e.detail["plans"] for e in tr.events if e.kind == "replan")
    assert worst <= mp._REPLAN_BUDGET + 1, worst  # + the new move from rest after a fallback
    spent = [e for e in tr.events if e.kind == "fine_point_fallback" and "budget" in e.detail.get("reason", "")]
    assert spent, [e for e in tr.events if e.kind != "replan"]


def test_REVIEW4_DEFECT_every_arrival_is_a_replan_event():
    """docs/motion.md section 4: "Each arrival is an event `replan` with its measured planning time [s],
    DT count and number of plans". A Wait (or an empty move) arriving gives none on 08f12ee."""
    from test_motion_online import _fig514

    r, q0, moves = _fig514()
    arrivals = [0.0, 0.05, 0.06]
    tr = plan_motion(r, q0, [moves[0], Wait(0.2), moves[1]], arrivals=arrivals)
    replans = [e for e in tr.events if e.kind == "replan"]
    assert [e.t for e in replans] == arrivals
    assert all(e.detail["planning_time"] >= 0 for e in replans)


def test_REVIEW4_DEFECT_the_replan_event_counts_the_plans_and_dts_of_retried_requests(monkeypatch):
    """The replan event's ``plans`` and ``dynamics_evaluations`` (and the budget that reads ``plans``) must
    count every plan the arrival ran. A request the planner refuses is retried (``_RETRIES``: 9 knots, lower
    boundary speeds); on 08f12ee only the last, accepted plan of the retries was counted. Here the first
    plan of the arrival's transition is refused once by the boundary check: the arrival ran one plan more than
    the events (and its DTs must include the refused request's accepted-then-rejected plan)."""
    import dataclasses

    from motion_support import thesis_jll

    real = mp._plan_piece
    seen = {"n": 0, "dt": 0, "refused": 0}

    def once_refused(robot, path, *a, **k):
        seen["n"] += 1
        plan = real(robot, path, *a, **k)
        seen["dt"] += plan.dynamics_evaluations
        if seen["refused"] == 0 and seen["n"] > 1 and isinstance(path, CartesianSegment) and path.dense_checked is False:
            seen["refused"] += 1  # the lazily checked L–L transition's first request: a plan whose time law (one
            # ramp to t_f) misses its reported end speed by 1 1/s, which _check_boundaries refuses and _plan retries
            return dataclasses.replace(plan, t_a=plan.t_f, t_c=plan.t_f, sdd_start=plan.sdd_start + 1.0 / plan.t_f)
        return plan

    r, q0, moves = thesis_jll(0.5)
    monkeypatch.setattr(mp, "_plan_piece", once_refused)
    before = dict(seen)
    tr = plan_motion(r, q0, moves, arrivals=[0.0, 0.05, 0.2])
    assert seen["refused"] == 1
    got = [e.detail for e in tr.events if e.kind == "replan"]
    assert sum(d["plans"] for d in got) == seen["n"] - before["n"]
    assert sum(d["dynamics_evaluations"] for d in got) == seen["dt"] - before["dt"]


def test_REVIEW4_DEFECT_the_boundary_check_refuses_a_plan_whose_speeds_are_not_numbers():
    """_check_boundaries (the plans' boundary check, in floats since 08f12ee, as at_time before) compares
    |ṡ(t) − reported| > tol: a NaN on either side compares False and the plan passes. A plan reporting
    sdf = NaN (or whose law gives NaN) must be refused like any other mismatch (PlanningError)."""
    import dataclasses

    from pitom.errors import PlanningError
    from pitom.path import JointLine
    from pitom.planning import plan_segment
    from motion_support import robot

    r = robot("planar2")
    q0 = np.array(r.configurations["start"])
    plan = plan_segment(r, JointLine(q0, q0 + np.array([0.5, -0.3])), 0.0, 0.0)
    mp._check_boundaries(plan)  # a real plan passes
    for bad in (dataclasses.replace(plan, sdf=float("nan")),
                dataclasses.replace(plan, t_a=plan.t_f, t_c=plan.t_f, sdd_start=float("nan"))):
        with pytest.raises(PlanningError):
            mp._check_boundaries(bad)


def test_REVIEW4_DEFECT_at_rest_between_a_stop_and_a_later_arrival_the_acceleration_is_zero():
    """A move arriving after the robot stopped starts at its arrival: between the stop and the arrival the
    robot is at rest, so q̈ = 0 there (as the Executor streams it: at that time its trajectory has ended).
    On 08f12ee Trajectory.at_time held the stopped piece's last s̈ in that gap (q̈ = f'·s̈_end ≠ 0 with
    q̇ = 0), so plan_motion and the Executor differed by up to 110 rad/s² on puma560 seed 200062 (steps
    99–103), and TrajectoryReference would difference that q̈ into q⁽³⁾, q⁽⁴⁾."""
    from motion_support import thesis_jll

    r, q0, moves = thesis_jll(0.5)
    solo = plan_motion(r, q0, moves[:1])
    late = solo.duration + 0.05
    tr = plan_motion(r, q0, moves[:2], arrivals=[0.0, late])
    gap = np.linspace(solo.duration + 1e-6, late - 1e-6, 7)
    q, qd, qdd = tr.at_time(gap)
    assert np.all(qd == 0.0) and np.all(qdd == 0.0), np.abs(qdd).max()
    assert np.allclose(q, tr.waypoints[0], atol=1e-9)
