"""A user trial's findings on the motion stage's inputs (2026-12-24): typed errors for moves / arrivals that are not
what plan_motion takes, numpy real scalars accepted and bools refused, arrival messages that say what is wrong, and a
zone larger than both segments that no longer blocks an online program (the robot stops at that corner instead)."""
from __future__ import annotations

import numpy as np
import pytest

from pitom.errors import MotionError, PathError
from pitom.motion import Executor, MoveJ, MoveL, plan_motion
from pitom.path import speed_handover
from motion_support import offset, robot, thesis_jll


@pytest.fixture(scope="module")
def jll():
    return thesis_jll(0.5)


@pytest.mark.parametrize("moves", [None, 3.0, "MoveJ", b"x"])
def test_moves_that_are_not_a_sequence_are_a_motion_error(jll, moves):
    r, q0, _ = jll
    with pytest.raises(MotionError, match="moves must be a sequence"):
        plan_motion(r, q0, moves)


def test_a_single_move_alone_is_a_motion_error_naming_the_remedy(jll):
    r, q0, moves = jll
    with pytest.raises(MotionError, match=r"a single move: \[move\]"):
        plan_motion(r, q0, moves[0])


@pytest.mark.parametrize("arrivals", ["01", b"01", [True, 0.1, 0.2], [0.0, np.bool_(True), 0.2], 5.0, [0.0, "0.1", 0.2]])
def test_arrivals_must_be_real_times(jll, arrivals):
    r, q0, moves = jll
    with pytest.raises(MotionError, match="arrivals must be a sequence of times"):
        plan_motion(r, q0, moves, arrivals=arrivals)


@pytest.mark.parametrize("bad, message", [(np.nan, "is not finite"), (np.inf, "is not finite"),
                                          (-1.0, "arrivals start at 0 s")])
def test_arrival_messages_say_what_is_wrong(jll, bad, message):
    r, q0, moves = jll
    with pytest.raises(MotionError, match=message):
        plan_motion(r, q0, moves[:1], arrivals=[bad])


def test_numpy_scalars_are_accepted_where_floats_are(jll):
    r, q0, moves = jll
    a = plan_motion(r, q0, moves, arrivals=[0.0, 0.1, 0.2], torque_scale=0.8)
    b = plan_motion(r, q0, moves, arrivals=[np.float32(0.0), np.float64(0.1), np.float64(0.2)],
                    torque_scale=np.float64(0.8))
    assert a.duration == b.duration
    Executor(r, q0, torque_scale=np.float32(0.5))
    for bad in (True, np.bool_(True), "0.8"):
        with pytest.raises(MotionError, match="torque_scale"):
            plan_motion(r, q0, moves, torque_scale=bad)


def test_speed_handover_of_a_non_segment_is_a_path_error(jll):
    r, q0, moves = jll
    seg = plan_motion(r, q0, moves).segments[0].path
    with pytest.raises(PathError, match="seg_to must be a path segment"):
        speed_handover(seg, None)
    with pytest.raises(PathError, match="seg_from must be a path segment"):
        speed_handover(object(), seg)


def _big_zone():
    r = robot("puma560")
    q0 = np.array(r.configurations["qn"]) + np.array([0.1, -0.3, 0.3, -0.1, 0.25, -0.2])
    X0 = r.fk(q0)
    return r, q0, [MoveL(offset(X0, [0.06, 0, 0]), 0.4, zone=0.5, name="z50cm"),
                   MoveL(offset(X0, [0.06, 0.06, 0]), 0.4, name="next")]


def test_a_zone_larger_than_both_segments_online_stops_at_the_corner_and_blocks_nothing():
    r, q0, moves = _big_zone()
    with pytest.raises(MotionError, match=r'move 0 \("z50cm"\).*larger than both'):  # look-ahead: a program error
        plan_motion(r, q0, moves)
    early = plan_motion(r, q0, moves, arrivals=[0.0, 0.05])  # was: MotionError naming move 0
    late = plan_motion(r, q0, moves, arrivals=[0.0, 1.0])  # after the stop (as before)
    for tr in (early, late):
        fb = [e for e in tr.events if e.kind == "fine_point_fallback"]
        assert [e.move_index for e in fb] == [0] and "blend" not in [s.kind for s in tr.segments]
        q, qd, _ = tr.at_time(tr.duration + 1.0)
        assert np.max(np.abs(qd)) == 0.0
    assert "larger than both" in [e for e in early.events if e.kind == "fine_point_fallback"][0].detail["reason"]
    # the Executor takes the next move while moving, and the one after it
    ex = Executor(r, q0)
    ex.submit(moves[0])
    for _ in range(25):
        ex.step()
    ex.submit(moves[1])
    ex.submit(MoveL(offset(r.fk(q0), [0.0, 0.06, 0]), 0.4, name="third"))
    while not ex.done:
        ex.step()
