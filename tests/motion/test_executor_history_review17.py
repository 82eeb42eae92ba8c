"""Review 17 of the Executor's history horizon (issue 11): what a user sees through the public API.

Every event is in ``Executor.events`` from the submit or step that reported it until the next step at least, with any
horizon (a ``stop`` reported inside a step, with its ``moves_not_reached``, included: with a horizon below the period
the step that reported it used to drop it before it returned)."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.errors import MotionError, PathError
from pitom.motion import Executor

from motion_support import thesis_jll
from test_executor_history import _events, _script_of
from test_motion_random import random_program


def _fail(path):
    def fail():
        raise PathError(f"{path._name} at s = 0.6: the path leaves the workspace (test)")

    path.check_dense = fail


def _public_log(r, q0, script, history, fail_at=None, tail=20):
    """Drive an Executor through ``script`` (step → moves) and collect every event it shows in ``events`` after each
    submit and each step (the public API only). Returns (executor, events in order of appearance, samples bytes)."""
    ex = Executor(r, q0, history=history)
    seen, log, out, pos, n = set(), [], [], 0, 0

    def collect():
        for e in ex.events:
            if id(e) not in seen:
                seen.add(id(e))
                log.append(e)

    last = max(script)
    while n <= last or not ex.done or tail > 0:
        for mv in script.get(n, ()):
            try:
                ex.submit(mv)
            except MotionError:
                pass
            else:
                m = ex._planner.moves[-1]
                if pos == fail_at and m.raw is not None and any(p is m.raw for p, _ in ex._planner.pending):
                    _fail(m.raw)
            collect()
            pos += 1
        out.append(np.concatenate(ex.step()))
        collect()
        if n > last and ex.done:
            tail -= 1
        n += 1
    return ex, log, np.array(out).tobytes()


@pytest.mark.parametrize("history", [0.0, 0.001])
def test_a_stop_reported_inside_a_step_is_seen_in_events(history):
    """A Cartesian line failing its dense check: the Executor stops before it inside a step and reports a ``stop``
    naming the moves not reached. With a horizon below the period (0 and 1 ms at 2 ms) the event is in
    ``Executor.events`` after that step (as without a horizon), and the next steps drop it (counted)."""
    r, q0, moves = thesis_jll(0.5)
    script = {0: list(moves)}
    runs = {h: _public_log(r, q0, script, h, fail_at=2) for h in (None, history)}
    (ex0, log0, raw0), (ex, log, raw) = runs[None], runs[history]
    stops0 = [e for e in log0 if e.kind == "stop"]
    assert len(stops0) == 1 and stops0[0].detail["moves_not_reached"] == [1, 2]  # (short of the first line's target)
    assert raw == raw0
    assert _events(log) == _events(log0)  # every event seen, the stop with its detail among them
    assert ex.dropped["event_kinds"].get("stop") == 1 and not any(e.kind == "stop" for e in ex.events)


def test_every_event_is_seen_in_events_with_a_zero_horizon():
    """Seeded programs (refusals, fine points, waits, submits at rest and moving, an Executor stop on puma560): with
    history = 0 every event the run without a horizon reports appears in ``Executor.events`` after the submit or
    step that reported it, in the same order with the same move indices and details."""
    stops = 0
    for seed in (7300, 7302, 7303):
        rng = np.random.default_rng(seed)
        r, q0, moves, arrivals = random_program(rng)
        script = _script_of(rng, r, q0, moves, arrivals)
        cart = [k for k, m in enumerate(moves) if type(m).__name__ in ("MoveL", "MoveC")]
        fail_at = None
        if cart:
            k = int(rng.choice(cart))
            fail_at = k + (k > len(moves) // 2)
        (ex0, log0, raw0), (ex, log, raw) = (_public_log(r, q0, script, h, fail_at) for h in (None, 0.0))
        assert raw == raw0
        assert _events(log) == _events(log0)
        assert ex.dropped["events"] + len(ex.events) == len(ex0.events)
        stops += any(e.kind == "stop" for e in log0)
    assert stops >= 1


def test_a_reference_from_a_pruned_trajectory_raises_a_clear_motion_error():
    """``pitom.control.TrajectoryReference`` samples its source from t = 0: on the kept part of an Executor's history
    (t_kept > 0) it raises the Trajectory's MotionError, which names t_kept, the horizon and what to use instead; the
    same for ``tcp`` before t_kept; from t_kept on the kept trajectory answers (as the whole one)."""
    from pitom.control import TrajectoryReference

    from motion_support import robot, square_corners
    from pitom.motion import MoveL

    r = robot("puma560")
    q0, corners = square_corners(r)
    exs = {h: Executor(r, q0, history=h) for h in (None, 0.05)}
    for k in range(6):
        for ex in exs.values():
            ex.submit(MoveL(corners[k % 4], 0.3, zone=0.01))
        while exs[None].t < exs[None].t_end - 0.1:
            for ex in exs.values():
                ex.step()
    tr, tr0 = exs[0.05].trajectory(), exs[None].trajectory()
    assert tr.t_kept > 0.0 and exs[0.05].dropped["pieces"] > 0
    with pytest.raises(MotionError, match=r"before t_kept .*TrajectoryReference.*without a history horizon"):
        TrajectoryReference(tr)
    with pytest.raises(MotionError, match="before t_kept"):
        tr.tcp(0.0)
    assert np.array_equal(tr.tcp([tr.t_kept, tr.duration]), tr0.tcp([tr.t_kept, tr.duration]))
    TrajectoryReference(tr0)  # (the whole trajectory: from t = 0)


def test_the_speed_fraction_caches_are_bounded_and_a_rebuilt_planner_plans_the_same(monkeypatch):
    """The planners kept per MoveJ speed fraction (``MotionPlanner._planners``, ``_scaled``) are bounded by
    ``_MAX_FRACTIONS`` (``_qd_lists`` with them; a long run of ever new fractions, an operator's speed override, grew them by ≈ 11 KB a
    fraction, review 17): with the bound at 2 a program cycling over 6 fractions (evicting and rebuilding planners
    all the time) steps the same samples bit for bit as with the default bound (no eviction), and keeps ≤ 2
    fractions; with the default bound 40 distinct fractions keep ≤ 32."""
    from pitom.motion import MoveJ
    from pitom.motion import planner as planner_mod

    from motion_support import robot

    r = robot("puma560")
    q0 = np.array(r.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])
    qa = q0 + np.array([0.1, -0.05, 0.1, 0.05, 0.05, 0.05])
    fractions = [0.31, 0.47, 0.52, 0.66, 0.73, 0.89]

    def run(bound, fracs):
        monkeypatch.setattr(planner_mod, "_MAX_FRACTIONS", bound, raising=False)
        ex = Executor(r, q0, history=0.5)
        out = []
        for k, f in enumerate(fracs):
            ex.submit(MoveJ(qa if k % 2 == 0 else q0, f, zone=0.02 if k % 3 else 0.0))
            for _ in range(60):  # (the next move arrives while this one moves: blends at the lower fraction)
                out.append(np.concatenate(ex.step()))
        while not ex.done:
            out.append(np.concatenate(ex.step()))
        p = ex._planner
        assert sum(1 for f in p._qd_lists if f < 1.0) == len(p._scaled)  # (_prepare's limits go with their fraction)
        return np.array(out).tobytes(), len(p._scaled), sum(1 for key in p._planners if key[0] < 1.0)

    program = fractions * 3
    raw32, n32, _ = run(32, program)
    raw2, n2, np2 = run(2, program)
    assert n32 == len(fractions) and raw2 == raw32
    assert n2 <= 2 and np2 <= 2 * 2
    _, n, npl = run(32, [0.3 + 0.01 * k for k in range(40)])
    assert n == 32 and npl <= 2 * 32


def test_a_program_submitted_at_once_is_freed_as_it_runs():
    """100 puma560 MoveL submitted at once, then stepped to the end with history = 0.5 s and no other submit: the
    plans of the first pieces are freed as the robot passes them (the step's window, built at the submit from every
    piece, held them all until the next submit), the samples are the same bytes as without a horizon."""
    import gc
    import weakref

    from pitom.motion import MoveL

    from motion_support import robot, square_corners

    r = robot("puma560")
    q0, corners = square_corners(r)
    out, refs = {}, []
    for h in (None, 0.5):
        ex = Executor(r, q0, history=h)
        for k in range(100):
            ex.submit(MoveL(corners[k % 4], 0.3, zone=0.01))
        if h is not None:
            refs = [weakref.ref(p.plan) for p in ex._planner.pieces[:50]]
        samples = []
        while not ex.done:
            samples.append(np.concatenate(ex.step()))
        for _ in range(300):
            samples.append(np.concatenate(ex.step()))
        out[h] = np.array(samples).tobytes()
    gc.collect()
    assert out[0.5] == out[None]
    assert ex.dropped["pieces"] >= 190 and len(ex._planner.pieces) <= 3
    assert len(ex._window().segments) <= 2 * len(ex._planner.pieces) + 2
    assert refs and all(ref() is None for ref in refs)
