"""Task motpy's cheaper routes of an arrival against the routes they replace (main 940ea51's, kept verbatim in
motpy_reference.py), every bit (issue 11, docs/motion.md 8):

* ``_check_boundaries`` (without the min/max calls) on random laws (NaN, ±inf, −0, the switching
  times at the boundaries) — the same pass or the same error message;
* ``_plan``, ``_prepare`` and ``resolve`` (the methods motpy changed; ``solve_chain``'s change, its sweep orders
  built once, faulted below) against the reference methods on whole programs: online arrivals and look-ahead on puma560
  (lines, a joint move, arcs, a turning target) — the same pieces, plans, events and trajectories;
* ``resolve``'s label (``_LabelOf``) formats as ``_label``, and its messages are the reference's.
"""

from __future__ import annotations

import math
import types

import numpy as np
import pytest

import pitom.motion.planner as mp
from pitom.errors import MotionError, PlanningError
from pitom.motion import MoveC, MoveJ, MoveL
from pitom.motion.moves import _label

import motpy_reference as ref
from motion_support import cartesian_program, offset, robot

pytestmark = pytest.mark.portable  # (floats compared within one environment: rerun in another)


# ------------------------------------------------------------------ _check_boundaries
def _laws(rng):
    special = [0.0, -0.0, 1.0, 1e-300, math.inf, -math.inf, math.nan, 1e-10, 1.0 + 1e-10, 2.0]
    for _ in range(3000):
        t_a, t_c, t_f = np.sort(rng.uniform(0.0, 2.0, 3)).tolist()
        sd0, sdf = (float(rng.choice([rng.uniform(0, 5), rng.choice(special)])) for _ in range(2))
        v = float(rng.choice([rng.uniform(0, 6), 1e-12, -1e-12]))
        a1, a2 = float(rng.uniform(-5, 5)), float(rng.uniform(-5, 5))
        duration = float(rng.choice([t_f, t_c, t_a, 0.0, rng.uniform(0, 2), math.nan]))
        if rng.random() < 0.5:  # a consistent law: each end met, or missed by about the tolerance
            sd_end = (sd0 + a1 * duration if duration <= t_a else v if duration <= t_c else v + a2 * (duration - t_c))
            sdf = max(sd_end, 0.0) * float(rng.choice([1.0, 1.0 + 5e-11, 1.0 + 2e-10, 1.0 - 2e-10]))
        if rng.random() < 0.1:
            t_a, t_c, t_f = (float(rng.choice(special)) for _ in range(3))
        yield types.SimpleNamespace(sd0=sd0, sdf=sdf, t_a=t_a, t_c=t_c, t_f=t_f, sd_cruise=v, sdd_start=a1,
                                    sdd_end=a2, duration=duration)


def _verdict(check, plan):
    try:
        check(plan)
        return "ok"
    except PlanningError as exc:
        return str(exc)


def test_check_boundaries_against_reference():
    seen = set()
    for plan in _laws(np.random.default_rng(3)):
        got, want = _verdict(mp._check_boundaries, plan), _verdict(ref.check_boundaries, plan)
        assert got == want, vars(plan)
        seen.add(got.split(" speed")[0])
    assert {"ok", "the plan's time law misses its start", "the plan's time law misses its end"} <= seen


def test_check_boundaries_fault_is_seen():
    """max(1.0, |want|) taken as |want| (a deliberate fault of the conditional form) changes some verdict."""
    src = mp._check_boundaries.__code__
    ns = dict(vars(mp))
    import inspect
    code = inspect.getsource(mp._check_boundaries).replace("(w if w > 1.0 else 1.0)", "w")
    exec(code, ns)
    faulty = ns["_check_boundaries"]
    assert faulty.__code__ is not src
    assert any(_verdict(faulty, p) != _verdict(ref.check_boundaries, p) for p in _laws(np.random.default_rng(3)))


# ------------------------------------------------------------------ whole programs against the reference methods
def _install(monkeypatch, reference):
    if reference:
        for name, f in ref.METHODS.items():
            monkeypatch.setattr(mp.MotionPlanner, name, f)


def _programs():
    r = robot("puma560")
    rng = np.random.default_rng(11)
    progs = [cartesian_program(rng, r) for _ in range(5)]
    q0, moves = progs[0]
    # a joint move, an arc and a target that turns the tool, with zones, after the first lines
    X = r.fk(q0)
    R = np.array([[math.cos(0.1), -math.sin(0.1), 0.0], [math.sin(0.1), math.cos(0.1), 0.0], [0.0, 0.0, 1.0]])
    turned = offset(X, [0.06, 0.0, -0.03])
    turned[:3, :3] = R @ turned[:3, :3]
    mixed = [MoveL(offset(X, [0.05, 0.0, 0.0]), 0.5, 0.01), MoveJ(q0 + 0.05, 0.6, 0.01),
             MoveC(offset(X, [0.03, 0.03, 0.0])[:3, 3], offset(X, [0.0, 0.06, 0.0]), 0.4, 0.01),
             MoveL(turned, 0.5, 0.01), MoveL(offset(X, [0.0, 0.0, -0.05]), 0.3, 0.0)]
    return r, progs + [(q0, mixed)]


def _outcome(r, q0, moves, arrivals):
    pl = mp.MotionPlanner(r, q0)
    out = []
    try:
        if arrivals:
            t = 0.0
            for mv in moves:
                pl.arrive(mv, t)
                pl.check_pending()
                last = pl.pieces[-1]
                t = last.t_start + 0.25 * (last.t_end - last.t_start)
        else:
            pl.plan_all(moves)
            pl.check_pending()
    except MotionError as exc:
        out.append((type(exc).__name__, str(exc)))
    for p in pl.pieces:
        plan = p.plan
        out.append((p.kind, p.move_index, p.s0, p.s1, p.t_start, p.t_end, p.klc0 if p.kind != "wait" else None,
                    p.sd_cap, None if plan is None else (plan.duration, plan.sd0, plan.sdf, plan.t_a, plan.t_c,
                                                          plan.sd_cruise, plan.dynamics_evaluations)))
    out.append([(e.kind, e.move_index, e.t, {k: v for k, v in e.detail.items() if k != "planning_time"})
                for e in pl.events])
    out.append((pl.plans_made, pl.dt_count, [m.q_to.tolist() for m in pl.moves], [m.zone_used for m in pl.moves]))
    return repr(out)


@pytest.mark.parametrize("arrivals", [True, False])
def test_programs_against_reference_methods(monkeypatch, arrivals):
    r, progs = _programs()
    got = [_outcome(r, q0, moves, arrivals) for q0, moves in progs]
    _install(monkeypatch, True)
    want = [_outcome(r, q0, moves, arrivals) for q0, moves in progs]
    assert got == want


def test_programs_fault_is_seen(monkeypatch):
    """The sweep order of the first sweep reversed (transitions last: a deliberate fault) changes the outcomes."""
    r, progs = _programs()
    want = [_outcome(r, q0, moves, True) for q0, moves in progs[:3]]
    import inspect
    code = inspect.getsource(mp.MotionPlanner.solve_chain).replace("(order0 if sweep == 0 else rev)", "rev")
    ns = dict(vars(mp))
    exec("class _X:\n" + code, ns)
    monkeypatch.setattr(mp.MotionPlanner, "solve_chain", ns["_X"].solve_chain)
    got = [_outcome(r, q0, moves, True) for q0, moves in progs[:3]]
    assert got != want


# ------------------------------------------------------------------ resolve's label and messages
def test_label_of_formats_as_label():
    for index, name in ((0, None), (3, "line 12: MoveL p2"), (17, ""), (2, "a {b} %s")):
        lab = mp._LabelOf(index, name)
        assert str(lab) == f"{lab}" == _label(index, name)
        assert f"{lab:>40}" == f"{_label(index, name):>40}"


def _resolve_messages():
    r = robot("puma560")
    q0 = np.array(r.configurations["qn"])
    X = r.fk(q0)
    far = offset(X, [5.0, 0.0, 0.0])
    msgs = []
    for mv in (MoveL(far, 0.5, 0.0, name="far"), MoveJ(q0 + 10.0, 0.5, 0.0, name="range"),
               MoveL(np.zeros(3), 0.5, 0.0, name="shape")):
        pl = mp.MotionPlanner(r, q0)
        with pytest.raises(MotionError) as info:
            pl.resolve(mv)
        msgs.append(str(info.value))
    return msgs


def test_resolve_messages(monkeypatch):
    """resolve's errors name the move as before (an unreachable MoveL target, a joint target outside the range, a
    pose of the wrong shape): the same messages as the reference methods'."""
    msgs = _resolve_messages()
    assert all(m.startswith('move 0 ("') for m in msgs)
    _install(monkeypatch, True)
    assert _resolve_messages() == msgs


def test_resolve_keeps_the_target():
    """A MoveL pose target is handed to the line routes uncopied: it stays read-only and unchanged, and the line equals
    the one from a copy of it."""
    r = robot("puma560")
    q0 = np.array(r.configurations["qn"])
    X = r.fk(q0)
    mv = MoveL(offset(X, [0.05, 0.02, 0.0]), 0.5, 0.01)
    before = mv.target.copy()
    pl = mp.MotionPlanner(r, q0)
    m = pl.resolve(mv)
    assert not mv.target.flags.writeable and np.array_equal(mv.target, before)
    from pitom.path import CartesianLine
    line = CartesianLine(r, X, np.array(mv.target), q0)
    s = np.linspace(0.0, 1.0, 7)
    for a, b in zip(m.raw.evaluate(s), line.evaluate(s)):
        assert np.array_equal(a, b)


def test_state_at_against_the_calls():
    """_state_at's clamp without min/max calls: the same (s, ṡ) bits as ``plan._law_at(min(max(t, 0.0), duration))``
    at times before, at, inside and after the plan (−0 included)."""
    import struct
    from pitom.planning import plan_segment
    from pitom.path import CartesianLine
    r = robot("puma560")
    q0 = np.array(r.configurations["qn"])
    X = r.fk(q0)
    plan = plan_segment(r, CartesianLine(r, X, offset(X, [0.08, 0.02, 0.0]), q0), 1.5, 0.5)
    d = plan.duration
    rng = np.random.default_rng(5)
    ts = [-0.0, 0.0, -1e-300, 5e-324, d, math.nextafter(d, 0.0), math.nextafter(d, 9.0), 2 * d, 1e300]
    ts += rng.uniform(-0.1 * d, 1.2 * d, 300).tolist()
    bits = lambda xs: struct.pack("<2d", *xs)  # noqa: E731
    for t in ts:
        assert bits(mp._state_at(plan, t)) == bits(plan._law_at(min(max(t, 0.0), plan.duration))[:2]), t
