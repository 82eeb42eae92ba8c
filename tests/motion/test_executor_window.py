"""Executor.step on a long program (review 15): the samples come from the pieces from the one active on (the
planner's ``window``), not from the whole Trajectory rebuilt after every submit — equal samples, equal end time
and events, and a cost per step that does not grow with the number of moves (the whole trajectory is not built)."""

from __future__ import annotations

import numpy as np

from pitom.motion import Executor, MoveL
from pitom.motion.planner import MotionPlanner

from motion_support import robot, square_corners


def _run(monkeypatch, n_moves, forbid_whole):
    r = robot("puma560")
    q0, corners = square_corners(r)
    ex = Executor(r, q0)
    if forbid_whole:  # a step that builds the whole trajectory fails the test
        def whole(self):
            raise AssertionError("Executor.step built the whole trajectory")
        monkeypatch.setattr(MotionPlanner, "trajectory", whole)
    out = [np.concatenate(ex.step())]
    for k in range(n_moves):
        ex.submit(MoveL(corners[k % 4], 0.3, zone=0.01))
        end = ex.t_end
        while ex.t < end - 0.1:
            out.append(np.concatenate(ex.step()))
    while not ex.done:
        out.append(np.concatenate(ex.step()))
    monkeypatch.undo()
    return ex, np.array(out)


def test_steps_do_not_build_the_whole_trajectory_and_equal_it(monkeypatch):
    ex, out = _run(monkeypatch, 12, forbid_whole=True)
    tr = ex.trajectory()  # the whole one, built once at the end
    t = np.arange(len(out)) * ex.period
    ref = np.concatenate(tr.at_time(t), axis=1)
    assert np.array_equal(out, ref)  # the same pieces and the same scalar evaluation
    assert ex.t_end == tr.duration and ex.events == tr.events
    assert len(tr.segments) > 20 and all(e.kind != "fine_point_fallback" for e in tr.events)
    assert ex.done and np.array_equal(ex.q_now(), tr.at_time(tr.duration)[0])


def test_the_window_equals_the_whole_trajectory_from_its_time_on():
    r = robot("puma560")
    q0, corners = square_corners(r)
    p = MotionPlanner(r, q0)
    for k in range(6):
        p.arrive(MoveL(corners[k % 4], 0.3, zone=0.01), 0.25 * k)
    whole = p.trajectory()
    for t0 in (0.0, 0.3, 0.9, 1.31, whole.duration - 1e-3, whole.duration, whole.duration + 1.0):
        win = p.window(t0)
        assert win.duration == whole.duration and len(win.segments) <= len(whole.segments)
        if t0 > 0.9:
            assert len(win.segments) < len(whole.segments)
        t = np.concatenate([[t0], np.linspace(t0, whole.duration + 0.5, 257)])
        for a, b in zip(win.at_time(t), whole.at_time(t)):
            assert np.array_equal(a, b)


def test_at_rest_before_the_first_arrival():
    """Before the first move arrives the robot is at rest: q = the start, q̇ = q̈ = 0 (the first piece's law
    clipped at its start gave its starting s̈ f'(0), 8.2 rad/s² here, while at rest)."""
    from pitom.motion import MoveJ, plan_motion
    r = robot("planar2")
    q0 = np.array(r.configurations["start"])
    tr = plan_motion(r, q0, [MoveJ(q0 + [0.5, 0.2], 1.0, zone=0.0)], arrivals=[0.5])
    assert tr.segments[0].t_start == 0.5
    q, qd, qdd = tr.at_time(np.array([0.0, 0.2, 0.4999]))
    assert np.abs(q - q0).max() <= 1e-12 and not qd.any() and not qdd.any()
    q, qd, qdd = tr.at_time(0.5 + 1e-9)  # the move itself starts with its first ramp
    assert np.abs(qdd).max() > 1.0
