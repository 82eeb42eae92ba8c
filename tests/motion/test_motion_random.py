"""Seeded random programs of 5–15 moves: a trajectory or a typed error, and every contract on the
trajectory (CI: 200 programs; the slow marker: 10⁴)."""

import numpy as np
import pytest

from pitom.errors import MotionError, PitomError
from pitom.motion import MoveC, MoveJ, MoveL, Wait, plan_motion

from motion_support import max_tcp_speed_ratio, offset, robot, switch_jumps, target_misses

SPEED_TOL, TORQUE_TOL = 1.0 + 1e-9, 1.005  # the default planner's guaranteed contract (docs/planning.md, 1.7)


def random_program(rng):
    """(robot, q_start, moves, arrivals or None): planar2 joint moves (mostly) or puma560 joint moves
    and short Cartesian moves, zones from fine points to larger than the segments, a few waits."""
    n = int(rng.integers(5, 16))
    if rng.random() < 0.6:
        r = robot("planar2")
        lo, hi = r.limits.q_min, r.limits.q_max
        q = np.array(r.configurations["start"])
        q0, moves = q, []
        for _ in range(n):
            if rng.random() < 0.08:
                moves.append(Wait(float(rng.uniform(0.0, 0.05))))
                continue
            q = np.clip(q + rng.uniform(-0.8, 0.8, 2), lo + 0.05, hi - 0.05)
            moves.append(MoveJ(q, float(rng.uniform(0.2, 1.0)), zone=float(rng.choice([0.0, 0.02, 0.1, 0.3]) if rng.random() < 0.995 else 2.0)))
    else:
        r = robot("puma560")
        q0 = np.array(r.configurations["qn"]) + np.array([0.0, -0.2, 0.2, 0.1, 0.2, 0.1]) + rng.uniform(-0.1, 0.1, 6)
        q, moves = q0, []
        for _ in range(n):
            u = rng.random()
            zone = float(rng.choice([0.0, 0.005, 0.02, 0.05]))
            if u < 0.4:
                q = q + rng.uniform(-0.25, 0.25, 6)
                moves.append(MoveJ(q, float(rng.uniform(0.3, 1.0)), zone=zone))
            else:
                X = r.fk(q)
                d = rng.uniform(-0.06, 0.06, 3)
                if u < 0.85:
                    moves.append(MoveL(offset(X, d), float(rng.uniform(0.05, 1.0)), zone=zone))
                else:
                    via = X[:3, 3] + 0.5 * d + np.cross(d, [0.0, 0.0, 1.0]) * 0.5
                    moves.append(MoveC(via, offset(X, d), float(rng.uniform(0.05, 1.0)), zone=zone))
                try:  # the next move starts where this one ends (if it is reachable)
                    q = r.ik(offset(X, d), q)
                except PitomError:
                    pass
    arrivals = None
    if rng.random() < 0.4:
        arrivals = list(np.cumsum(rng.uniform(0.0, 0.15, len(moves))) - 0.0)
        arrivals[0] = 0.0
    return r, q0, moves, arrivals


def check_contracts(r, q0, moves, tr):
    assert tr.duration > 0
    dq, dqd = switch_jumps(tr)
    assert dq <= 1e-9 and dqd <= 1e-9, (dq, dqd)
    assert max_tcp_speed_ratio(tr, moves, n=30) <= 1.0 + 1e-9
    q, qd, qdd = tr.at_time(tr.duration)
    assert np.all(qd == 0) and np.allclose(q, tr.waypoints[-1], atol=1e-8)
    assert np.allclose(tr.at_time(0.0)[0], q0, atol=1e-12)
    for seg in tr.segments:
        if seg.plan is None:
            continue
        t = np.linspace(seg.t_start, seg.t_end, 12)
        _, qd, _ = tr._piece(seg, t)
        # a MoveJ's own segment keeps its speed fraction of qd_max (review 5: a stale planner once ran a fraction
        # at the previous one's limit); blends and Cartesian moves the full limit
        frac = moves[seg.move_index].speed if seg.kind == "joint" else 1.0
        assert np.max(np.abs(qd) / (frac * np.asarray(r.limits.qd_max))) <= SPEED_TOL, (seg.move_index, frac)
    # every move's target is passed (fine points) or blended within its zone
    moving = [k for k, m in enumerate(moves) if not isinstance(m, Wait)]
    assert len(tr.waypoints) == len(moves) and all(0.0 <= z for z in tr.zones)
    assert moving
    fine, blended = target_misses(tr, moves, n=40)
    assert fine <= 1e-9 and blended <= 1.0 + 1e-9, (fine, blended)


def run_programs(seeds):
    planned = refused = 0
    for seed in seeds:
        rng = np.random.default_rng(seed)
        r, q0, moves, arrivals = random_program(rng)
        try:
            tr = plan_motion(r, q0, moves, arrivals)
        except MotionError as exc:  # typed and naming the move
            assert "move " in str(exc)
            refused += 1
            continue
        check_contracts(r, q0, moves, tr)
        planned += 1
    return planned, refused


@pytest.mark.parametrize("chunk", range(10))
def test_random_programs(chunk):
    planned, refused = run_programs(range(1000 + 20 * chunk, 1000 + 20 * (chunk + 1)))
    assert planned >= 10  # most programs plan (refusals are typed errors naming the move)


@pytest.mark.slow
def test_random_programs_many():
    planned, refused = run_programs(range(100_000, 110_000))
    assert planned >= 5000


def test_two_blends_meeting_at_a_slow_junction_settle_without_a_stop():
    """Seed 1168 (planar2, look-ahead): two transitions meet at a junction far slower than their other ends
    (one brakes into it, the other accelerates out). The free-boundary answers (5.25) scale both ends of
    each, so lowering both junctions every time spiralled them down together (to the floor with a growing
    back-off, or 24 rounds at ~1 % a round without it: a stop either way). The chain lowers the larger end
    of such a piece only and settles: no corner of the program stops, and the contracts hold."""
    r, q0, moves, arrivals = random_program(np.random.default_rng(1168))
    assert arrivals is None
    tr = plan_motion(r, q0, moves, arrivals)
    stops = [e for e in tr.events if e.kind == "fine_point_fallback"]
    assert not stops, [e.detail["reason"] for e in stops]
    check_contracts(r, q0, moves, tr)
