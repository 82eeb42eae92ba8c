"""Trajectory.at_time for one float t (the one-time route, issue 11: Executor.step's sample) against the array route
at the same time: the same floats, bit for bit (the same operations in the same order, one point of the path).

Seeded programs (planar2 and puma560: joint moves, lines, arcs, blends, waits; look-ahead and online arrivals),
at t = 0 and −0.0, every piece's start and end and its plan's switching times t_a, t_c, t_f with their neighbouring
floats, random times, the duration and beyond; a program whose first move arrives after 0; the Executor's samples."""

import math

import numpy as np
import pytest

from pitom.errors import MotionError, PitomError
from pitom.motion import Executor, MoveJ, MoveL, Wait, plan_motion
from pitom.motion.trajectory import MotionSegment, Trajectory

from motion_support import robot, thesis_jll
from test_motion_random import random_program

pytestmark = pytest.mark.portable


def _times(tr, rng):
    """Times at and around every switch of ``tr``, 0, −0.0, the duration, beyond, and random ones."""
    ts = [0.0, -0.0, tr.duration, 2.0 * tr.duration + 1.0, 1e9]
    for seg in tr.segments:
        ts += [seg.t_start, seg.t_end]
        if seg.plan is not None:
            p = seg.plan
            ts += [seg.t_start + x for x in (p.t_a, p.t_c, p.t_f, p.duration)]
    ts += [math.nextafter(x, math.inf) for x in list(ts)] + [math.nextafter(x, -math.inf) for x in list(ts)]
    ts += list(rng.uniform(0.0, 1.05 * tr.duration, 40))
    return sorted(float(x) for x in ts if x >= 0.0 or x == 0.0)  # (−0.0 kept, nextafter(0, −inf) left out)


def _same(a, b):
    """Bit for bit (the sign of a zero included)."""
    return all(x.shape == y.shape and x.dtype == y.dtype and x.tobytes() == y.tobytes() for x, y in zip(a, b))


def _check_routes(tr, ts):
    batch = tr.at_time(np.array(ts))
    for i, t in enumerate(ts):
        one = tr.at_time(t)
        assert _same(one, tuple(a[0] for a in tr.at_time(np.array([t])))), (t, one)
        assert _same(one, tr.at_time(np.float64(t)))
        # the batched evaluation: the same plans, the path on N points (the contract: to 1e-12)
        for x, y in zip(one, batch):
            assert np.abs(x - y[i]).max() <= 1e-12 * max(1.0, np.abs(y[i]).max())
        assert all(x.flags.writeable and x.shape == (tr.robot.dof,) for x in one)


# 13 of the seeds 0–15 (8, 9 and 12 give typed errors: a target outside the joint range, a zone of 2 m, a line
# through a singularity): 4 planar2 (joint moves, blends, waits) and 9 puma560 (lines, arcs), 10 of them online
@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4, 5, 6, 7, 10, 11, 13, 14, 15])
def test_one_time_route_equals_the_array_route_on_seeded_programs(seed):
    rng = np.random.default_rng(7000 + seed)
    r, q0, moves, arrivals = random_program(rng)
    if seed % 2:  # half of them online (the random program has arrivals in 40 % of the seeds)
        arrivals = arrivals or list(np.cumsum(rng.uniform(0.0, 0.1, len(moves))) - 0.0)
        arrivals[0] = 0.0
    tr = plan_motion(r, q0, moves, arrivals)
    _check_routes(tr, _times(tr, rng))


def test_cartesian_program_lines_arcs_and_a_wait_online_and_look_ahead():
    r, q0, moves = thesis_jll(0.5)
    Xe = r.fk(q0)
    moves = moves + [Wait(0.05), MoveL(Xe, 0.3, zone=0.0)]
    for arrivals in (None, [0.0, 0.05, 0.2, 0.3, 0.31]):
        tr = plan_motion(r, q0, moves, arrivals)
        kinds = {s.kind for s in tr.segments}
        assert {"joint", "line", "wait", "blend"} <= kinds
        _check_routes(tr, _times(tr, np.random.default_rng(1)))


def test_before_the_first_arrival_and_after_the_end_at_rest():
    r = robot("planar2")
    q0 = np.array(r.configurations["start"])
    moves = [MoveJ(q0 + [0.5, -0.3], 1.0, zone=0.1), Wait(0.02), MoveJ(q0 + [0.9, 0.2], 0.8)]
    tr = plan_motion(r, q0, moves, arrivals=[0.05, 0.1, 0.15])
    assert tr.segments[0].t_start == 0.05
    ts = _times(tr, np.random.default_rng(2)) + [0.01, 0.049]
    _check_routes(tr, sorted(ts))
    for t in (0.0, 0.01, math.nextafter(0.05, 0.0)):
        q, qd, qdd = tr.at_time(t)
        assert np.array_equal(q, q0) and not qd.any() and not qdd.any()
    q, qd, qdd = tr.at_time(tr.duration + 1.0)
    assert np.abs(q - moves[-1].target).max() < 1e-9 and not qd.any() and not qdd.any()
    q[:] = 99.0  # the returned arrays are the caller's
    assert not np.array_equal(tr.at_time(tr.duration + 1.0)[0], q)


def test_no_pieces_and_a_plan_of_another_type():
    r = robot("planar2")
    q0 = np.array(r.configurations["start"])
    empty = Trajectory(r, q0, [], [], [], [])
    assert _same(empty.at_time(0.3), tuple(a[0] for a in empty.at_time(np.array([0.3]))))
    assert np.array_equal(empty.at_time(0.0)[0], q0)

    class Other:  # a plan object that is not a TVPPlan: the one-time route takes the array route for it
        def __init__(self, plan):
            self._p = plan

        def __getattr__(self, name):
            return getattr(self._p, name)

        def at_time(self, t):
            return self._p.at_time(t)

    tr = plan_motion(r, q0, [MoveJ(q0 + [0.5, -0.3], 1.0, zone=0.1), MoveJ(q0 + [0.9, 0.2], 0.8)])
    segs = [MotionSegment(s.kind, s.path, Other(s.plan), s.t_start, s.t_end, s.move_index) for s in tr.segments]
    other = Trajectory(r, q0, segs, (), tr.waypoints, tr.zones)
    for t in _times(tr, np.random.default_rng(3)):
        assert _same(other.at_time(t), tr.at_time(t))


@pytest.mark.parametrize("t", [math.nan, math.inf, -math.inf, -1e-300, -1.0])
def test_bad_float_times_are_motion_errors(t):
    r = robot("planar2")
    q0 = np.array(r.configurations["start"])
    tr = plan_motion(r, q0, [MoveJ(q0 + [0.5, -0.3], 1.0)])
    for x in (t, np.float64(t)):
        with pytest.raises(MotionError, match="finite and ≥ 0"):
            tr.at_time(x)
        with pytest.raises(MotionError, match="finite and ≥ 0"):
            tr.at_time(np.array([x]))


def test_executor_samples_equal_the_array_route_of_its_trajectory():
    """Executor.step (the one-time route on its window) ≡ the trajectory's array route at the same times, bit for bit,
    and ≡ plan_motion with the same arrivals to 1e-12 (the batched evaluation)."""
    r, q0, moves = thesis_jll(0.5)
    ex = Executor(r, q0, period=0.002)
    at = {0: moves[0], 25: moves[1], 100: moves[2]}
    out, n = [], 0
    while n < 150 or not ex.done:
        if n in at:
            ex.submit(at[n])
        out.append(ex.step())
        n += 1
    tr = ex.trajectory()
    for k in (0, 1, 24, 25, 26, 99, 100, 101, n // 2, n - 2, n - 1):
        assert _same(out[k], tuple(a[0] for a in tr.at_time(np.array([k * 0.002])))), k
    ref = plan_motion(r, q0, moves, arrivals=[0.0, 25 * 0.002, 100 * 0.002])
    got = np.array([np.concatenate(o) for o in out])
    want = np.concatenate(ref.at_time(np.arange(n) * 0.002), axis=1)
    assert np.abs(got - want).max() <= 1e-12


def test_a_piece_ending_before_it_starts_fails_as_on_the_array_route():
    """(Not built by the planner.) τ clips to t_end − t_start < 0: both routes give the plan's typed error."""
    r = robot("planar2")
    q0 = np.array(r.configurations["start"])
    tr = plan_motion(r, q0, [MoveJ(q0 + [0.5, -0.3], 1.0, zone=0.1), MoveJ(q0 + [0.9, 0.2], 0.8)])
    a, b = tr.segments[:2]
    bad = MotionSegment(a.kind, a.path, a.plan, a.t_start, a.t_start - 0.1, a.move_index)
    other = Trajectory(r, q0, [bad, b], (), tr.waypoints, tr.zones)
    t = 0.5 * (a.t_start + b.t_start)
    errors = []
    for x in (t, np.array([t])):
        with pytest.raises(PitomError) as info:
            other.at_time(x)
        errors.append((type(info.value), str(info.value)))
    assert errors[0] == errors[1]
