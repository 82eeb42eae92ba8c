"""Moves arriving while the robot moves (Section 5.5): the three plans, fallbacks, the Executor."""

import numpy as np
import pytest

from pitom.errors import MotionError
from pitom.motion import Executor, MoveJ, MoveL, Wait, plan_motion

from motion_support import max_tcp_speed_ratio, robot, switch_jumps, thesis_jll


def _fig514():
    r = robot("planar2")
    q0 = np.array(r.configurations["start"])
    moves = [MoveJ(q0 + [1.0, -0.6], 1.0, zone=0.15, name="s1"), MoveJ(q0 + [1.6, 0.2], 1.0, zone=0.15, name="s2"),
             MoveJ(q0 + [0.8, 0.8], 1.0, zone=0.0, name="s3")]
    return r, q0, moves


def test_figure_5_14_moves_at_0_01_042_s_no_stop_between_a_stop_at_the_end():
    r, q0, moves = _fig514()
    tr = plan_motion(r, q0, moves, arrivals=[0.0, 0.1, 0.42])
    kinds = [s.kind for s in tr.segments]
    assert kinds.count("blend") == 2  # both corners blended, no fallback
    assert not [e for e in tr.events if e.kind == "fine_point_fallback"]
    replans = [e for e in tr.events if e.kind == "replan"]
    assert [e.t for e in replans] == [0.0, 0.1, 0.42] and all(e.detail["blended"] for e in replans[1:])
    assert all(e.detail["planning_time"] > 0 and e.detail["dynamics_evaluations"] > 0 for e in replans)
    t = np.linspace(0.0, tr.duration, 4001)
    _, qd, _ = tr.at_time(t)
    speed = np.linalg.norm(qd, axis=1)
    assert speed[1:-1].min() > 1e-3  # never at rest in between
    q, qd_end, qdd_end = tr.at_time(tr.duration)
    assert np.all(qd_end == 0) and np.allclose(q, moves[-1].target, atol=1e-9)
    dq, dqd = switch_jumps(tr)
    assert dq <= 1e-9 and dqd <= 1e-9
    # the part before each arrival is what was planned then: the first 0.1 s is the rest-to-rest plan of s1
    solo = plan_motion(r, q0, moves[:1])
    tt = np.linspace(0.0, 0.1, 30)
    assert np.abs(tr.at_time(tt)[0] - solo.at_time(tt)[0]).max() < 1e-12
    assert np.abs(qd[t <= 0.1] / r.limits.qd_max).max() <= 1.0 + 1e-9


def test_executor_equals_plan_motion_for_the_same_arrivals():
    r, q0, moves = _fig514()
    ex = Executor(r, q0, period=0.002)
    at = {0: moves[0], 50: moves[1], 210: moves[2]}
    out = []
    n = 0
    while n < 300 or not ex.done:
        if n in at:
            ex.submit(at[n])
        out.append(np.concatenate(ex.step()))
        n += 1
    out = np.array(out)
    tr = plan_motion(r, q0, moves, arrivals=[0 * 0.002, 50 * 0.002, 210 * 0.002])
    t = np.arange(len(out)) * 0.002
    ref = np.concatenate(tr.at_time(t), axis=1)
    assert np.abs(out - ref).max() <= 1e-12  # scalar vs batched evaluation of the same plans
    # the same plans: identical segment tables
    a, b = ex.trajectory().segments, tr.segments
    assert [(s.kind, s.t_start, s.t_end, s.plan.duration) for s in a] == [(s.kind, s.t_start, s.t_end, s.plan.duration) for s in b]


def test_cartesian_program_online_keeps_the_contracts():
    r, q0, moves = thesis_jll(0.5)
    look = plan_motion(r, q0, moves)
    tr = plan_motion(r, q0, moves, arrivals=[0.0, 0.05, 0.2])
    assert [s.kind for s in tr.segments].count("blend") == 2
    dq, dqd = switch_jumps(tr)
    assert dq <= 1e-9 and dqd <= 1e-9
    assert max_tcp_speed_ratio(tr, moves, n=200) <= 1.0 + 1e-9
    assert tr.duration <= 1.2 * look.duration
    # all moves at t = 0: the same blended geometry as the look-ahead
    tr0 = plan_motion(r, q0, moves, arrivals=[0.0, 0.0, 0.0])
    assert [s.kind for s in tr0.segments] == [s.kind for s in look.segments]


def test_too_late_arrival_falls_back_to_a_fine_point():
    r, q0, moves = thesis_jll(0.5)
    solo = plan_motion(r, q0, moves[:1])
    # arrives after the robot stopped at J's target: a fine point, started at the arrival
    late = solo.duration + 0.05
    tr = plan_motion(r, q0, moves[:2], arrivals=[0.0, late])
    fb = [e for e in tr.events if e.kind == "fine_point_fallback"]
    assert fb and fb[0].move_index == 0 and "stopped" in fb[0].detail["reason"]
    assert tr.segments[-1].t_start == pytest.approx(late)
    # arrives just before the end of J (past the blend entry): the zone is shrunk, or a fine point
    tr = plan_motion(r, q0, moves[:2], arrivals=[0.0, solo.duration - 0.004])
    kinds = {e.kind for e in tr.events}
    assert kinds & {"zone_shrunk", "fine_point_fallback"}
    dq, dqd = switch_jumps(tr)
    assert dq <= 1e-9 and dqd <= 1e-9
    q, qd, _ = tr.at_time(tr.duration)
    assert np.allclose(q, tr.waypoints[-1], atol=1e-9)


def test_wait_online_and_bad_arrivals():
    r, q0, moves = _fig514()
    tr = plan_motion(r, q0, [moves[0], Wait(0.2), moves[1]], arrivals=[0.0, 0.05, 0.06])
    assert [s.kind for s in tr.segments] == ["joint", "wait", "joint"]
    with pytest.raises(MotionError, match="non-decreasing"):
        plan_motion(r, q0, moves, arrivals=[0.0, 0.2, 0.1])
    with pytest.raises(MotionError, match="3 moves but 2"):
        plan_motion(r, q0, moves, arrivals=[0.0, 0.2])


def test_executor_survives_a_refused_move():
    r, q0, moves = thesis_jll(0.5)
    ex = Executor(r, q0)
    ex.submit(moves[0])
    for _ in range(20):
        ex.step()
    X = r.fk(moves[0].target)
    X[:3, 3] += [5.0, 0, 0]
    with pytest.raises(MotionError, match='move 1 \\("far"\\)'):
        ex.submit(MoveL(X, 0.5, name="far"))
    ex.submit(moves[1])  # the queue goes on; the refused move left no trace
    assert len(ex.trajectory().waypoints) == 2
    while not ex.done:
        ex.step()
    assert np.allclose(ex.q_now(), ex.trajectory().waypoints[-1], atol=1e-9)


def _fail_dense_check(path):
    """Make ``path``'s dense check fail (as a path leaving the workspace between its knots would)."""
    from pitom.errors import PathError

    def fail():
        raise PathError(f"{path._name} at s = 0.6: the path leaves the workspace (test)")

    path.check_dense = fail


def _run(ex, steps=None):
    out = []
    while not ex.done if steps is None else len(out) < steps:
        out.append(ex.step())
    return np.array([o[0] for o in out]), np.array([o[1] for o in out])


@pytest.mark.parametrize("bad_move, steps_before", [(2, 0), (2, 40), (1, 0), (1, 40)])
def test_executor_stops_itself_before_a_path_failing_its_dense_check(bad_move, steps_before):
    """A lazily checked path that fails its dense check in step(): the executor plans the stop itself —
    at rest before any piece on that path, from the present state (no jump in q or q̇), inside the
    speed limits and the programmed TCP speed — reports a ``stop`` event naming the moves not reached,
    and takes the next move from the stop."""
    r, q0, moves = thesis_jll(0.5)
    ex = Executor(r, q0)
    ex.submit(moves[0])
    q_a, qd_a = _run(ex, steps_before)  # moving (for steps_before > 0) when the other moves arrive
    ex.submit(moves[1])
    ex.submit(moves[2])
    bad = ex._planner.moves[bad_move].raw
    _fail_dense_check(bad)
    q_b, qd_b = _run(ex)
    traj = ex.trajectory()
    stops = [e for e in traj.events if e.kind == "stop"]
    assert len(stops) == 1 and "dense reachability check" in stops[0].detail["reason"]
    assert stops[0].detail["moves_not_reached"] == list(range(bad_move, 3)) or \
        stops[0].detail["moves_not_reached"] == list(range(bad_move - 1, 3))
    assert all(s.path is not bad and getattr(s.path, "_whole", None) is not bad for s in traj.segments)
    q = np.concatenate([q_a, q_b]) if steps_before else q_b
    qd = np.concatenate([qd_a, qd_b]) if steps_before else qd_b
    qd_max = np.asarray(r.limits.qd_max)
    assert np.all(np.abs(qd) <= qd_max * (1.0 + 1e-9))
    assert np.abs(np.diff(q, axis=0)).max() <= qd_max.max() * ex.period * (1.0 + 1e-9)  # no jump in q
    dq, dqd = switch_jumps(traj)
    assert dq <= 1e-9 and dqd <= 1e-9  # q̇ continuous at the replanned switches
    assert max_tcp_speed_ratio(traj, moves) <= 1.0 + 1e-9
    q_stop, qd_stop, _ = ex.step()  # done: the sample after the end
    assert np.abs(qd_stop).max() <= 1e-9 and np.abs(q_stop - q_b[-1]).max() <= qd_max.max() * ex.period
    # the next move starts from the stop, at rest
    ex.submit(MoveJ(q0, 0.5, name="home"))
    _run(ex)
    assert np.allclose(ex.q_now(), q0, atol=1e-9)
    home = [s for s in ex.trajectory().segments if s.move_index == 3]
    assert np.allclose(home[0].path.evaluate(0.0)[0], q_stop, atol=1e-9)


@pytest.mark.parametrize("chunk", range(2))
def test_seeded_programs_with_a_failing_dense_check_stop_in_the_executor(chunk):
    """Seeded puma560 programs (tests/motion/test_motion_random.py's generator) streamed through the
    Executor, one Cartesian move's path made to fail its dense check right after it is submitted: a
    MotionError naming a move (at submit) or a run that meets the step contracts — q̇ within the limits,
    no jump in q from step to step, q̇ continuous at every switch, the TCP speed within the programmed
    one, at rest at the end — with a ``stop`` event whenever the failing path was still ahead."""
    from test_motion_random import random_program

    stops = runs = 0
    for seed in range(5000 + 400 * chunk, 5400 + 400 * chunk):
        rng = np.random.default_rng(seed)
        r, q0, moves, arrivals = random_program(rng)
        cart = [k for k, m in enumerate(moves) if isinstance(m, (MoveL,)) or type(m).__name__ == "MoveC"]
        if r.name != "puma560" or not cart or runs >= 6:
            continue
        bad_k = int(rng.choice(cart))
        arrivals = arrivals or [0.0] * len(moves)
        ex = Executor(r, q0)
        qd_max = np.asarray(r.limits.qd_max)
        q_prev, k = None, 0
        try:
            while k < len(moves) or not ex.done:
                while k < len(moves) and arrivals[k] <= ex.t + 1e-12:
                    try:
                        ex.submit(moves[k])
                    except MotionError as exc:
                        assert "move " in str(exc)
                    else:
                        m = ex._planner.moves[-1]
                        if m.index == bad_k and m.raw is not None and any(p is m.raw for p, _ in ex._planner.pending):
                            _fail_dense_check(m.raw)
                    k += 1
                q, qd, _ = ex.step()
                assert np.all(np.abs(qd) <= qd_max * (1.0 + 1e-9))
                if q_prev is not None:
                    assert np.abs(q - q_prev).max() <= qd_max.max() * ex.period * (1.0 + 1e-9)
                q_prev = q
        except MotionError as exc:  # only where no stop short of the path exists (not expected here)
            pytest.fail(f"seed {seed}: {exc}")
        traj = ex.trajectory()
        dq, dqd = switch_jumps(traj)
        assert dq <= 1e-9 and dqd <= 1e-9, seed
        # the planner's moves: a move refused at submit leaves no trace, so later indices shift
        assert max_tcp_speed_ratio(traj, [m.move for m in ex._planner.moves], n=30) <= 1.0 + 1e-9
        assert np.abs(traj.at_time(traj.duration)[1]).max() == 0.0
        stops += any(e.kind == "stop" for e in traj.events)
        runs += 1
    assert runs == 6 and stops >= 1


def test_an_arrival_stops_trying_zones_when_its_replan_budget_is_spent(monkeypatch):
    """Each zone tried for an arrival costs at least 3 plans; when the next one would exceed the budget the
    arrival falls back to the fine point at once (reported, naming the budget) instead of trying on. The
    current segment is made unable to keep its present speed (every fixed-start chain refused after its
    plans), the budget lowered to 6 plans: two zones are tried, then the fine point."""
    import pitom.motion.planner as mp

    real = mp.MotionPlanner.solve_chain

    def refuse_fixed_start(self, pieces, sd_start=0.0, fixed_start=False, **kw):
        ok = real(self, pieces, sd_start, fixed_start, **kw)
        return ok and not fixed_start

    monkeypatch.setattr(mp.MotionPlanner, "solve_chain", refuse_fixed_start)
    monkeypatch.setattr(mp, "_REPLAN_BUDGET", 6)
    r, q0, moves = thesis_jll(0.5)
    tr = plan_motion(r, q0, moves[:2], arrivals=[0.0, 0.05])
    replan = [e for e in tr.events if e.kind == "replan"][1]
    fallback = [e for e in tr.events if e.kind == "fine_point_fallback"]
    shrunk = [e for e in tr.events if e.kind == "zone_shrunk" and "present speed" in e.detail["reason"]]
    assert len(fallback) == 1 and "budget of 6 plans is spent" in fallback[0].detail["reason"]
    assert len(shrunk) == 1  # the requested zone and one halving were tried
    assert not replan.detail["blended"] and replan.detail["plans"] <= 6 + 1  # + the next move from rest
    assert "blend" not in [s.kind for s in tr.segments]
    dq, dqd = switch_jumps(tr)
    assert dq <= 1e-9 and dqd <= 1e-9
    assert np.allclose(tr.at_time(tr.segments[0].t_end)[0], tr.waypoints[0], atol=1e-9)


class _Answer:
    """A stand-in for a plan: only the boundary speeds the junction chain reads."""

    def __init__(self, sd0, sdf):
        self.sd0, self.sdf, self.dynamics_evaluations, self.duration = sd0, sdf, 0, 1.0


def _online_chain(monkeypatch, answer_p):
    """The three pieces of an online arrival on the thesis' J–L–L (P: the rest of the first line from
    s = 0.2, C: the L–L transition, N: the second line), with the planner replaced by ``answer_p`` for P
    (a function (sd0, sdf) -> (sd0, sdf)) and by "kept" for C and N; returns (chain result, the requests
    P was planned with, sd_start)."""
    import pitom.motion.planner as mp

    r, q0, moves = thesis_jll(0.5)
    pl = mp.MotionPlanner(r, q0)
    for mv in moves[:3]:
        pl.moves.append(pl.resolve(mv))
    a, b = pl.moves[1], pl.moves[2]
    trans, rep = pl._blend(a, b, 0.02)
    P, C, N = pl._new_piece(a, 0.2, rep.s_cut_a), pl._transition_piece(trans, a, b), pl._new_piece(b, rep.s_cut_b, 1.0)
    asked = []

    def fake(self, p, sd0, sdf):
        if p is P:
            asked.append((sd0, sdf))
            return _Answer(*answer_p(sd0, sdf))
        return _Answer(sd0, sdf)

    monkeypatch.setattr(mp.MotionPlanner, "_plan", fake)
    h = mp.speed_handover_at(P.q1, P.dq1, C.q0, C.dq0)
    v0 = min(P.sd_cap, P.klc1, C.sd_cap / h, C.klc0 / h)  # the chain's first request at the blend entry
    return pl, [P, C, N], asked, v0


def test_a_braking_replan_that_cannot_keep_its_present_speed_gives_up_without_a_ladder(monkeypatch):
    """P brakes to the blend entry (its present speed above the entry request) and the plan lowers the
    present speed for real: a lower entry speed only asks for more braking, so the chain gives up after
    that one plan (the caller shrinks the zone) instead of lowering the entry speed again and again."""
    pl, pieces, asked, v0 = _online_chain(monkeypatch, lambda a, b: (0.9 * a, 0.9 * b))
    assert not pl.solve_chain(pieces, 2.0 * v0, fixed_start=True)
    assert len(asked) == 1 and asked[0][1] < asked[0][0]


def test_a_braking_crawl_gets_one_lower_entry_speed(monkeypatch):
    """The same, but the plan lowers the present speed by a crawl (λ = 1 − 1e-5, the free-boundary
    tuning's tiny lowering): one lower entry speed is tried, then the chain gives up."""
    pl, pieces, asked, v0 = _online_chain(monkeypatch, lambda a, b: ((1 - 1e-5) * a, (1 - 1e-5) * b))
    assert not pl.solve_chain(pieces, 2.0 * v0, fixed_start=True)
    assert len(asked) == 2 and asked[1][1] < asked[0][1]


def test_an_accelerating_replan_lowers_its_entry_speed_until_it_keeps_the_present_speed(monkeypatch):
    """P accelerates to the blend entry and cannot reach it: lowering the entry speed is what helps, so the
    chain lowers it (to the plan's, backed off) until P keeps its present speed, and the chain is planned."""
    def answer(a, b):  # P keeps its start when the end is at most 1.2 × the start
        return (a, b) if b <= 1.2 * a * (1 + 1e-12) else (0.95 * a, 0.95 * 1.2 * a)

    pl, pieces, asked, v0 = _online_chain(monkeypatch, answer)
    assert pl.solve_chain(pieces, 0.5 * v0, fixed_start=True)
    assert len(asked) >= 2 and asked[0][1] > asked[0][0]  # it accelerates to the entry
    assert pieces[0].plan.sd0 == 0.5 * v0 and pieces[0].plan.sdf <= 1.2 * 0.5 * v0 * (1 + 1e-12)


def test_present_state_in_floats_equals_at_time():
    """The arrival's present (s, ṡ) (planner._state_at, floats) is the plan's at_time at that t (clipped to the
    duration), on every phase and past the end; the junction then starts where the old piece's law is."""
    from pitom.motion.planner import _state_at
    from pitom.path import CartesianLine
    from pitom.planning import plan_segment

    r = robot("puma560")
    q = np.array(r.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])
    X0 = r.fk(q)
    X1 = X0.copy()
    X1[:3, 3] += [0.08, 0.02, 0.0]
    line = CartesianLine(r, X0, X1, q, lazy_check=True)
    for sd0, sdf in ((0.0, 0.0), (1.0, 0.5), (2.0, 0.0), (0.0, 1.5)):
        plan = plan_segment(r, line, sd0, sdf)
        ts = np.concatenate([np.linspace(0.0, plan.duration, 301), [plan.t_a, plan.t_c, plan.t_f, 1.5 * plan.duration]])
        for t in ts:
            s_ref, sd_ref, _ = (float(x[0]) for x in plan.at_time(np.array([min(float(t), plan.duration)])))
            s, sd = _state_at(plan, float(t))
            assert abs(s - s_ref) <= 1e-15 and abs(sd - sd_ref) <= 1e-15 * max(1.0, abs(sd_ref)), (t, s, s_ref, sd, sd_ref)
