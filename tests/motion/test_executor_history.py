"""The Executor's history horizon (issue 11): ``Executor(..., history=H)`` drops what ended more than H seconds before
the present time (pieces with their plans and paths, moves, events; ``MotionPlanner.prune``). Its step samples are
the same floats as without a horizon, move indices count on from the program's start, the kept trajectory equals
the whole one from ``t_kept`` on, nothing is dropped silently (``Executor.dropped``), and the memory stays bounded
over a long run while without a horizon it grows."""

from __future__ import annotations

import gc
import math
import weakref

import numpy as np
import pytest

from pitom.errors import MotionError
from pitom.motion import Executor, MoveJ, MoveL, Wait

from motion_support import offset, robot, square_corners, thesis_jll
from test_motion_random import random_program

HORIZONS = (None, 0.0, 0.05, 0.5)


def _fail_dense_check(path):
    """Make ``path``'s dense check fail (as a path leaving the workspace between its knots would)."""
    from pitom.errors import PathError

    def fail():
        raise PathError(f"{path._name} at s = 0.6: the path leaves the workspace (test)")

    path.check_dense = fail


def _refused_move(r, q):
    """A move the planner refuses at submit (MotionError naming it): a target outside the joint range (planar2), a
    pose 5 m away (puma560)."""
    if r.name == "planar2":
        return MoveJ(np.asarray(r.limits.q_max) + 0.5, 0.5, zone=0.0, name="out of range")
    X = r.fk(q)
    return MoveL(offset(X, [5.0, 0.0, 0.0]), 0.5, zone=0.01, name="far")


def _drive(r, q0, script, history, fail_at=None, tail=20, **kw):
    """Run an Executor through ``script`` (step index → moves submitted before that step, in order) until done and
    ``tail`` steps beyond. ``fail_at``: the script position (counting every submit) whose path is made to fail its
    dense check right after its submit (an Executor stop before it). Returns (executor, samples as bytes, the
    samples (N, 3 dof), the positions refused with MotionError, every event the run reported in order — collected
    before each prune drops any)."""
    ex = Executor(r, q0, history=history, **kw)
    out, refused, log, pos, n = [], [], [], 0, 0
    seen = set()

    def collect():
        for e in ex._planner.events:
            if id(e) not in seen:
                seen.add(id(e))
                log.append(e)

    prune = ex._planner.prune
    ex._planner.prune = lambda t, h, **kw: (collect(), prune(t, h, **kw))[1]
    last = max(script) if script else 0
    while n <= last or not ex.done or tail > 0:
        for mv in script.get(n, ()):
            try:
                ex.submit(mv)
            except MotionError as exc:
                assert "move " in str(exc)
                refused.append((pos, str(exc)))
            else:
                m = ex._planner.moves[-1]
                if pos == fail_at and m.raw is not None and any(p is m.raw for p, _ in ex._planner.pending):
                    _fail_dense_check(m.raw)
            pos += 1
        out.append(np.concatenate(ex.step()))
        if n > last and ex.done:
            tail -= 1
        n += 1
    collect()
    samples = np.array(out)
    return ex, samples.tobytes(), samples, refused, log


def _events(evs):
    """The events without the measured planning time (the only detail that differs from run to run)."""
    return [(e.kind, e.move_index, e.t, {k: v for k, v in e.detail.items() if k != "planning_time"}) for e in evs]


def _script_of(rng, r, q0, moves, arrivals, period=0.002):
    """A seeded script: the program's moves at their arrival steps (all at step 0 without arrivals), a move refused
    at submit in the middle, then — after the robot has stopped — a Wait, a fine-point MoveJ home and a last move
    submitted at rest, one while moving."""
    steps = [0] * len(moves) if arrivals is None else [int(math.ceil(a / period - 1e-9)) for a in arrivals]
    script: dict = {}
    for k, (mv, n) in enumerate(zip(moves, steps)):
        script.setdefault(n, []).append(mv)
        if k == len(moves) // 2:
            script[n].append(_refused_move(r, q0))
    late = max(steps) + int(rng.integers(1500, 2500))  # after the program's end for these programs (a few s)
    home = MoveJ(q0, 0.7, zone=0.0, name="home")
    script[late] = [Wait(0.03), home]
    script[late + 40] = [MoveJ(q0 + 0.05, 0.5, zone=0.02, name="away")]  # home is still moving
    return script


def _compare(runs):
    """Every run against the one without a horizon (runs[None])."""
    ex0, raw0, _, refused0, _ = runs[None]
    tr0 = ex0.trajectory()
    ev0 = _events(ex0.events)
    for h, (ex, raw, samples, refused, log) in runs.items():
        assert raw == raw0, f"history={h}: the step samples differ"
        assert refused == refused0
        # every event reported, in order, with the same move indices (counted from the program's start)
        assert _events(log) == ev0
        assert ex.t == ex0.t and ex.t_end == ex0.t_end and ex._planner.n_moves == ex0._planner.n_moves
        d = ex.dropped
        kept = _events(ex.events)
        if h is None:
            assert d == {"pieces": 0, "moves": 0, "events": 0, "event_kinds": {}}
            continue
        # the kept events are the whole run's from t − H on; the dropped ones are counted, by kind
        assert kept == [e for e in ev0 if e[2] >= ex.t - h]
        assert d["events"] + len(kept) == len(ev0) and sum(d["event_kinds"].values()) == d["events"]
        for kind, n in d["event_kinds"].items():
            assert n == sum(1 for e in ev0 if e[0] == kind and e[2] < ex.t - h)
        # the kept trajectory is the whole one's tail: the same segments (move indices from the program's start),
        # the same samples from t_kept on, an error before it
        tr = ex.trajectory()
        segs0 = [(s.kind, s.t_start, s.t_end, s.move_index, s.plan is None or s.plan.duration) for s in tr0.segments]
        segs = [(s.kind, s.t_start, s.t_end, s.move_index, s.plan is None or s.plan.duration) for s in tr.segments]
        assert d["pieces"] + len(segs) == len(segs0) and segs == segs0[d["pieces"]:]
        assert tr.first_move == d["moves"] == ex._planner.move0
        assert np.array_equal(tr.waypoints, tr0.waypoints[tr.first_move:])
        assert np.array_equal(tr.zones, tr0.zones[tr.first_move:])
        assert tr.duration == tr0.duration
        if d["pieces"]:
            assert tr.t_kept == tr.segments[0].t_start > 0.0
            assert f"kept from t = {tr.t_kept:.6g} s (move {tr.first_move} on)" in repr(tr)
            with pytest.raises(MotionError, match="before t_kept"):
                tr.at_time(float(np.nextafter(tr.t_kept, 0.0)))
            with pytest.raises(MotionError, match="before t_kept"):
                tr.at_time(np.array([tr.t_kept, 0.5 * tr.t_kept]))
        else:
            assert tr.t_kept == 0.0
        t = np.concatenate([[tr.t_kept], np.linspace(tr.t_kept, tr.duration + 0.1, 301)])
        for a, b in zip(tr.at_time(t), tr0.at_time(t)):
            assert np.array_equal(a, b)
        for x in t[::37].tolist():  # the one-float route too
            for a, b in zip(tr.at_time(x), tr0.at_time(x)):
                assert np.array_equal(a, b)


@pytest.mark.parametrize("chunk", range(2))
def test_seeded_programs_step_the_same_samples_with_a_horizon(chunk):
    """Seeded programs (test_motion_random's generator: planar2 joint moves, puma560 joint moves, lines and arcs,
    zones from fine points to larger than the segments, waits, look-ahead-free arrivals at once or while moving),
    each with a move refused at submit, a Wait and two moves submitted after the end (at rest, then in motion) and,
    on puma560, one Cartesian path failing its dense check (an Executor stop): with history 0, 0.05 and 0.5 s the
    step samples equal the run without a horizon bit for bit, and the kept history is the whole one's tail."""
    pruned = stops = planar = puma = 0
    for seed in range(7300 + 6 * chunk, 7306 + 6 * chunk):
        rng = np.random.default_rng(seed)
        r, q0, moves, arrivals = random_program(rng)
        script = _script_of(rng, r, q0, moves, arrivals)
        cart = [k for k, m in enumerate(moves) if type(m).__name__ in ("MoveL", "MoveC")]
        fail_at = None
        if cart:  # its position in the script (the refused move sits after move len // 2)
            k = int(rng.choice(cart))
            fail_at = k + (k > len(moves) // 2)
        runs = {h: _drive(r, q0, script, h, fail_at) for h in HORIZONS}
        _compare(runs)
        pruned += runs[0.0][0].dropped["pieces"] > 0
        stops += any(e.kind == "stop" for e in runs[None][0].events)
        planar += r.name == "planar2"
        puma += r.name == "puma560"
    assert pruned == 6 and planar >= 1 and puma >= 1 and stops >= 1  # (each chunk: 2–3 Executor stops)


def test_a_stop_before_a_failed_path_at_rest_and_while_moving():
    """The Executor's own stop (stop_before) after the history of the first moves was dropped: a line failing its
    dense check submitted after the robot stopped (the stop at the start of its first piece) and one submitted
    while moving; the same samples and the same ``stop`` event (its reason naming the move by index and name, the
    moves not reached) with a horizon of 0."""
    r, q0, moves = thesis_jll(0.5)
    pre = [MoveJ(q0 + 0.05, 0.8, zone=0.0, name="pre"), MoveJ(q0, 0.8, zone=0.0, name="back")]
    script = {0: pre, 300: [moves[0]], 800: [moves[1]], 801: [moves[2]], 1300: [MoveJ(q0, 0.5, zone=0.0, name="home")]}
    for fail_at in (3, 4):
        runs = {h: _drive(r, q0, script, h, fail_at) for h in (None, 0.0)}
        _compare(runs)
        ex0, ex, log = runs[None][0], runs[0.0][0], runs[0.0][4]
        stops = [e for e in log if e.kind == "stop"]
        assert len(stops) == 1 and f'move {fail_at} ("{moves[fail_at - 2].name}")' in stops[0].detail["reason"]
        # (at rest: the line's move only, the next one is not submitted yet; while moving: from the failing move on,
        # or from the one before when the stop falls short of its target)
        assert stops[0].detail["moves_not_reached"] in ([[3]] if fail_at == 3 else [[4], [3, 4]])
        assert ex.dropped["event_kinds"]["stop"] == 1 and ex.dropped["moves"] >= 3
    # at rest: the failing line is the first piece of its move and starts from rest at its submit
    runs = {h: _drive(r, q0, {0: [moves[0]], 400: [moves[1], moves[2]]}, h, fail_at=1) for h in (None, 0.0)}
    _compare(runs)
    ev = [e for e in runs[None][0].events if e.kind == "stop"]
    assert len(ev) == 1 and ev[0].detail["moves_not_reached"] == [1, 2]


def test_a_move_refused_by_the_planner_after_the_history_was_dropped():
    """A move the planner refuses (PieceRefused at submit: its rollback deletes the move by its index) after the
    first moves' history was dropped: the same error naming it by its place in the program, and the executor goes
    on as without a horizon (the same samples, the next move index 5)."""
    import pitom
    from pitom.motion.planner import PieceRefused

    r = pitom.load_robot("planar2-vertical")
    up = np.array([1.5707963267948966, 0.0])  # upright (test_review15_errors_events' refused program)
    a, b = MoveJ(up + [0.1, 0.0], 0.5, 0.0), MoveJ(up, 0.5, 0.0)
    heavy = MoveJ(up + [-0.77, 0.0], 0.5, 0.0, name="heavy")  # |G_1| ≈ 214 N·m at the end: refused
    script = {0: [a], 400: [b], 800: [a], 1200: [b], 1600: [a, heavy, MoveJ(up + [0.05, 0.0], 0.5, 0.0, name="next")]}
    runs = {h: _drive(r, up, script, h, torque_scale=0.3) for h in (None, 0.0)}
    _compare(runs)
    ex, refused = runs[0.0][0], runs[0.0][3]
    assert refused == [(5, 'move 5 ("heavy"): the joint piece cannot be planned: ' + refused[0][1].split(": ", 2)[2])]
    assert ex.dropped["moves"] >= 3 and [m.index for m in ex._planner.moves][-1] == 5
    assert ex._planner.moves[-1].move.name == "next" and ex._planner.n_moves == 6
    with pytest.raises(PieceRefused):
        Executor(r, up, torque_scale=0.3).submit(heavy)


def test_prune_keeps_the_piece_before_the_active_one_for_a_stop_at_its_start():
    """MotionPlanner.prune keeps the piece before the active one: a stop before the path of the active piece at its
    start (at rest: stop_before truncates the plan to the pieces before it) still knows the last move reached and
    where the robot rests, as without pruning."""
    from pitom.motion.planner import MotionPlanner

    r, q0, moves = thesis_jll(0.5)
    out = []
    for prune in (False, True):
        p = MotionPlanner(r, q0)
        p.arrive(moves[0], 0.0)
        p.check_pending()
        t = p.end_time + 0.5
        p.arrive(moves[1], t)  # after the stop at its target: from rest at t
        line = p.pieces[-1].path
        assert p.pieces[-1].t_start == t and p.pending
        if prune:
            p.prune(t, 0.0)  # the joint piece ended 0.5 s ago, but it is the one before the active piece
            assert len(p.pieces) == 2 and p.dropped["pieces"] == 0 and p.dropped["events"] > 0
            p.pieces.insert(0, p.pieces[0])  # (a piece before it: dropped)
            assert p.prune(t, 0.0) and len(p.pieces) == 2 and p.dropped["pieces"] == 1
        assert p.stop_before(line, t, "test")
        stop = p.events[-1]
        out.append((stop.detail["moves_not_reached"], p.window(t).at_time(t + 0.1)[0], len(p.pieces)))
    assert out[0][0] == out[1][0] == [1] and np.array_equal(out[0][1], out[1][1]) and out[0][2] == out[1][2] == 1


def test_move_indices_count_from_the_program_start():
    """After the history of the first moves is dropped, a new move's index, its pieces' and its events' move indices
    and the error of a refused move name it by its place in the whole program."""
    r = robot("planar2")
    q0 = np.array(r.configurations["start"])
    ex = Executor(r, q0, history=0.0)
    targets = [q0 + [0.3, -0.2], q0 + [0.5, 0.1], q0 + [0.2, 0.3], q0]
    for k in range(8):
        ex.submit(MoveJ(targets[k % 4], 1.0, zone=0.0))
        while not ex.done:
            ex.step()
        ex.step()
    p = ex._planner
    assert ex.dropped["moves"] >= 6 and p.move0 == ex.dropped["moves"] and p.n_moves == 8
    with pytest.raises(MotionError, match=r"move 8: the target has joint"):
        ex.submit(MoveJ(np.asarray(r.limits.q_max) + 0.5, 1.0, zone=0.0))
    assert p.n_moves == 8
    ex.submit(MoveJ(targets[1], 1.0, zone=0.1, name="ninth"))
    ex.submit(Wait(0.01))
    assert [e.move_index for e in ex.events if e.kind == "replan"] == [8, 9]  # (the older ones are dropped)
    for _ in range(3):
        ex.step()
    assert [m.index for m in p.moves][-2:] == [8, 9]
    assert p.pieces[-2].move_index == 8 and p.pieces[-1].move_index == 9
    tr = ex.trajectory()
    assert tr.first_move == p.move0 and len(tr.waypoints) == 10 - p.move0
    assert np.allclose(tr.waypoints[8 - tr.first_move], targets[1])


def test_memory_stays_bounded_with_a_horizon_and_grows_without():
    """300 streamed puma560 MoveL (benchmarks/bench_executor_long.py's square): with history = 0.5 s the pieces, moves
    and events kept stay below a constant after the first moves and the dropped plans and paths are freed (weak
    references die); without a horizon the pieces grow with the moves. The samples are the same."""
    r = robot("puma560")
    q0, corners = square_corners(r)
    exs = {None: Executor(r, q0), 0.5: Executor(r, q0, history=0.5)}
    out = {h: [] for h in exs}
    kept = []  # (pieces, moves, events) kept with the horizon after each move's steps
    refs = []
    for k in range(300):
        for ex in exs.values():
            ex.submit(MoveL(corners[k % 4], 0.3, zone=0.01))
        end = exs[None].t_end
        assert exs[0.5].t_end == end
        while exs[None].t < end - 0.1:
            for h, ex in exs.items():
                out[h].append(np.concatenate(ex.step()))
        p = exs[0.5]._planner
        kept.append((len(p.pieces), len(p.moves), len(p.events)))
        if k == 5:  # the plans and paths of the first pieces (dropped long before the end)
            refs = [weakref.ref(x) for piece in p.pieces[:3] for x in (piece.plan, piece.path)]
    assert np.array_equal(np.array(out[None]), np.array(out[0.5]))
    worst = np.max(np.array(kept[10:]), axis=0)
    assert worst[0] <= 12 and worst[1] <= 5 and worst[2] <= 12, worst
    assert len(exs[None]._planner.pieces) >= 3 * 300 - 10 and len(exs[None]._planner.moves) == 300
    d = exs[0.5].dropped
    assert d["pieces"] + len(exs[0.5]._planner.pieces) == len(exs[None]._planner.pieces)
    assert d["moves"] + len(exs[0.5]._planner.moves) == 300
    exs[0.5].trajectory()  # (a built trajectory is dropped at the next prune too)
    for _ in range(30):
        exs[0.5].step()
    gc.collect()
    assert refs and all(ref() is None for ref in refs)


def test_history_must_be_none_or_a_finite_number_at_least_0():
    r = robot("planar2")
    q0 = np.array(r.configurations["start"])
    for bad in (-1e-3, math.nan, math.inf, "1", True, [0.5]):
        with pytest.raises(MotionError, match="history must be None"):
            Executor(r, q0, history=bad)
    assert Executor(r, q0, history=0).history == 0.0 and Executor(r, q0).history is None
    # numpy numbers are numbers (review 17: np.int64 was refused), for the period too; bools are not
    assert Executor(r, q0, period=np.float32(0.004), history=np.int64(2)).history == 2.0
    for bad in (np.float64(-1.0), np.float64(math.nan), np.bool_(True)):
        with pytest.raises(MotionError, match="history must be None"):
            Executor(r, q0, history=bad)
    for bad in (True, np.int64(0), np.float64(math.inf)):
        with pytest.raises(MotionError, match="period must be"):
            Executor(r, q0, period=bad)
