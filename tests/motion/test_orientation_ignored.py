"""Issue 11 leftovers, item 6: a position-only robot reports a pose target's rotation it does not reach.

planar2's IK (the planar 2R solver) solves the TCP position only: a MoveJ/MoveL/MoveC to a 4×4 pose whose rotation
differs from the one the arm has there went to the position and dropped the rotation silently. Programs' robtargets
always carry a rotation, so the move is not refused: an ``orientation_ignored`` MotionEvent (once per move, detail:
the move, the angle not reached, the tolerance) reports it when the angle exceeds ORIENTATION_TOL."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.motion import Executor, MoveC, MoveJ, MoveL, plan_motion
from pitom.motion.moves import ORIENTATION_TOL
from pitom.robot.ik import rotation_log


@pytest.fixture(scope="module")
def planar2():
    return pitom.load_robot("planar2")


def _pose(robot, q, rotation=None):
    X = np.array(robot.fk(q), dtype=float)
    if rotation is not None:
        X[:3, :3] = rotation
    return X


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _program(r):
    q0 = r.configurations["start"]
    qa, qb, qc = q0 + [0.3, -0.2], q0 + [0.1, 0.25], q0 + [-0.2, 0.1]
    via = r.fk(q0 + [0.0, 0.2])[:3, 3]
    moves = [MoveL(_pose(r, qa, np.eye(3)), 0.3, name="L a"),               # identity: not what the arm reaches
             MoveJ(_pose(r, qb), 0.5, name="J b"),                           # the arm's own rotation: nothing to say
             MoveC(via, _pose(r, qc, _rz(0.4) @ r.fk(qc)[:3, :3]), 0.3, name="C c"),  # 0.4 rad off about the normal
             MoveJ(qa, 0.5, name="J joints")]                                # a joint target: no rotation given
    return q0, moves


def test_a_rotation_the_arm_cannot_hold_is_reported_once_per_move(planar2):
    r = planar2
    q0, moves = _program(r)
    tr = plan_motion(r, q0, moves)
    ev = [e for e in tr.events if e.kind == "orientation_ignored"]
    assert [e.move_index for e in ev] == [0, 2]
    for e, m in zip(ev, (moves[0], moves[2])):
        q_end = tr.waypoints[e.move_index]
        R = r.fk(q_end)[:3, :3]
        angle = float(np.linalg.norm(rotation_log(m.target[:3, :3] @ R.T)))
        assert e.detail["angle_rad"] == pytest.approx(angle, abs=1e-12) and angle > ORIENTATION_TOL
        assert e.detail["tolerance_rad"] == ORIENTATION_TOL and m.name in e.detail["move"]
        assert "position" in e.detail["reason"]
        np.testing.assert_allclose(r.fk(q_end)[:3, 3], m.target[:3, 3], atol=1e-9)  # the position is reached
    assert ev[1].detail["angle_rad"] == pytest.approx(0.4, abs=1e-9)
    assert ev[0].t == 0.0


def test_the_executor_reports_the_same_events(planar2):
    r = planar2
    q0, moves = _program(r)
    ex = Executor(r, q0)
    for m in moves:
        ex.submit(m)
    arrivals = [0.0] * len(moves)
    tr = plan_motion(r, q0, moves, arrivals=arrivals)
    a = [(e.move_index, e.t, dict(e.detail)) for e in ex.events if e.kind == "orientation_ignored"]
    b = [(e.move_index, e.t, dict(e.detail)) for e in tr.events if e.kind == "orientation_ignored"]
    assert a == b and [i for i, _, _ in a] == [0, 2]


def test_full_pose_robots_and_position_targets_report_nothing(planar2, puma560=None):
    r = planar2
    q0 = r.configurations["start"]
    tr = plan_motion(r, q0, [MoveL(r.fk(q0 + [0.3, -0.2])[:3, 3], 0.3)])  # a (3,) position target
    assert not [e for e in tr.events if e.kind == "orientation_ignored"]
    p = pitom.load_robot("puma560")
    qn = p.configurations["qn"]
    tr = plan_motion(p, qn, [MoveL(_pose(p, qn + [0.1, 0.05, -0.1, 0.0, 0.05, 0.0]), 0.3)])
    assert not [e for e in tr.events if e.kind == "orientation_ignored"]
