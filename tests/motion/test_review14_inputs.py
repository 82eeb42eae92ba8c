"""Review 14 of latplan (65b1c3b, 6b4063d): the motion stage's planner call ``_plan_piece`` (TVPPlanner._plan_valid,
no checks of user input) sees only what the motion stage built — floats ≥ 0 for the boundary speeds, a float
> 0 (or inf) for the cap — whatever the program: bad speeds, zones and targets are the moves' typed errors before
any plan, through plan_motion and Executor.submit alike; extreme but valid ones plan."""
import math

import numpy as np
import pytest

import pitom
import pitom.motion.planner as mp
from pitom.errors import MotionError, PitomError
from pitom.motion import MoveJ, MoveL, plan_motion
from pitom.motion.executor import Executor


@pytest.fixture
def spied(monkeypatch):
    bad = []
    real = mp._plan_piece

    def spy(planner, path, sd0, sdf, sd_max):
        if not (type(sd0) is float and type(sdf) is float and 0.0 <= sd0 < math.inf and 0.0 <= sdf < math.inf
                and type(sd_max) is float and sd_max > 0.0):
            bad.append((sd0, sdf, sd_max))
        return real(planner, path, sd0, sdf, sd_max=sd_max)

    monkeypatch.setattr(mp, "_plan_piece", spy)
    return bad


def _run(how, robot, q0, moves):
    if how == "plan_motion":
        plan_motion(robot, q0, moves)
    else:
        ex = Executor(robot, q0)
        for m in moves:
            ex.submit(m)


@pytest.mark.parametrize("how", ["plan_motion", "executor"])
def test_bad_and_extreme_moves_never_reach_the_lean_call_unvalidated(spied, how):
    r = pitom.load_robot("puma560")
    q0 = np.full(r.dof, 0.3)
    T1, T2 = r.fk(q0 + 0.1), r.fk(q0 + 0.2)
    refused = [lambda: [MoveL(T1, math.nan)], lambda: [MoveL(T1, math.inf)], lambda: [MoveL(T1, 0.0)],
               lambda: [MoveJ(q0 + 0.2, -1.0)], lambda: [MoveJ(q0 + 0.2, 1e30)], lambda: [MoveL(T1, True)],
               lambda: [MoveL(T1, 1e-300)], lambda: [MoveJ(q0 + 0.2, 5e-324)], lambda: [MoveJ(q0 + np.nan, 1.0)],
               lambda: [MoveJ(q0 * 1e30, 1.0)], lambda: [MoveL(T1, 0.5, zone=math.nan), MoveL(T2, 0.5)]]
    huge = [MoveL(T1, 0.5, zone=1e308), MoveL(T2, 0.5)]  # a zone larger than both segments: look-ahead refuses it,
    if how == "plan_motion":  # online (the Executor) the robot stops at that corner instead (docs/motion.md 2)
        refused.append(lambda: huge)
    else:
        ex = Executor(r, q0)
        for m in huge:
            ex.submit(m)
        assert [e.move_index for e in ex.events if e.kind == "fine_point_fallback"] == [0]
    for k, make in enumerate(refused):
        with pytest.raises(MotionError):
            _run(how, r, q0, make())
    for make in (lambda: [MoveL(T1, 1e308)], lambda: [MoveL(T1, np.float32(0.5))],
                 lambda: [MoveL(T1, 0.5, zone=1e-300), MoveL(T2, 0.5)]):
        _run(how, r, q0, make())
    try:  # a valid fraction whose plan may be refused (a typed error), never an unchecked call
        _run(how, r, q0, [MoveJ(q0 + 0.2, 1e-4)])
    except PitomError:
        pass
    assert spied == []
