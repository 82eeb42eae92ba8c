"""The online path stage's shortcuts of task lat9 give what the routes they bypass give, bit for bit.

* ``CartesianLine._lazy_after`` memoizes its end alone in its check's kernel call (``_END_LIST``), not s = 0: the memo
  at s = 1 has the bits of the both-ends route, and s = 0, asked for later, the bits that route memoized;
* ``_lazy_after(..., zone=z)`` also memoizes s_b = z / L, the cut ``blend_transition`` takes on the line at an
  unshrunk zone: the memo there has the bits of the line's own evaluation, the blend reads it (no kernel call of its
  own) and gives the transition and report of the line built without it; a shrunk zone, or a zone that gives no cut
  inside (0, 1), only leaves the memo as before;
* ``blend._lazy_report`` (the (5.32) factors on their first read) = ``_report`` with them computed at once: fields,
  equality, repr, hash, ``vars``, copies, pickles, ``dataclasses.replace``/``asdict``; the fast route's report = the
  general route's;
* ``_cartesian_transition`` with the caller's line floats = without them.
"""
import copy
import dataclasses
import importlib
import math
import pickle

import numpy as np
import pytest

import pitom
from pitom.path import cartesian as cart
from pitom.path.blend import BlendReport, TransitionKind, blend_transition, blend_transition_from

from path_stage_support import line_pair

blend_mod = importlib.import_module("pitom.path.blend")  # (pitom.path.blend is also the function)

pytestmark = pytest.mark.portable  # (the kernel's evaluations compared within one environment: rerun in another)


@pytest.fixture(scope="module")
def puma():
    return pitom.load_robot("puma560")


def _bits(x):
    """Every bit of a float array (−0.0 ≠ +0.0), as a comparable list."""
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64)).view(np.int64).ravel().tolist()


def _still_pairs(puma, rng, count):
    """``count`` pairs (a, b) of lines that do not turn the tool (the planner's ``_lazy_after`` case), failures
    skipped."""
    n = tries = 0
    while n < count:
        tries += 1
        assert tries < 40 * count, "the draws keep failing"
        try:
            a, b = line_pair(puma, rng, turn=False)
        except pitom.PitomError:
            continue
        n += 1
        yield a, b


def _after(puma, a, X1, zone=0.0):
    """The next line from a's end by ``_lazy_after`` (the planner's route), with ``zone``."""
    opts = cart.lazy_options("CartesianLine", 201)
    return cart.CartesianLine._lazy_after(puma, cart._still_end(a), X1, a.q_end, opts, a._ctx, zone=zone)


def _same_memo(got, want):
    assert sorted(got) == sorted(want)  # (the keys; their order of insertion is no state: the memo only grows)
    for s in want:
        for x, y in zip(got[s], want[s]):
            assert _bits(x) == _bits(y), s


def test_lazy_after_memoizes_the_end_alone(puma):
    """_lazy_after's check call memoizes s = 1 alone, with the bits the both-ends route memoizes; s = 0 asked for
    afterwards (its own kernel call) has that route's bits; grid and branch the same."""
    rng = np.random.default_rng(901)
    opts = cart.lazy_options("CartesianLine", 201)
    for a, b in _still_pairs(puma, rng, 8):
        X1 = b.pose(1.0)
        got = _after(puma, a, X1)
        want = cart.CartesianLine._lazy(puma, a._poses(np.array([1.0]))[0], X1, a.q_end, opts, a._ctx)
        assert list(got._memo) == [1.0] and list(want._memo) == [0.0, 1.0]
        _same_memo(got._memo, {1.0: want._memo[1.0]})
        assert _bits(got._grid_q) == _bits(want._grid_q) and got._branch == want._branch
        for x, y in zip(got.evaluate(0.0), want.evaluate(0.0)):
            assert _bits(x) == _bits(y)
        _same_memo(got._memo, want._memo)


def _blend_counted(monkeypatch, a, b, rho, s_from):
    """blend_transition_from(a, b, rho, s_from) and the kernel evaluations b made for it."""
    calls = []
    orig = cart.CartesianSegment._compiled_eval

    def counted(self, s, scalar):
        if self is b:
            calls.append(s.tolist())
        return orig(self, s, scalar)
    monkeypatch.setattr(cart.CartesianSegment, "_compiled_eval", counted)
    try:
        out = blend_transition_from(a, b, rho, s_from, robot=a.robot, joint_cut="fraction")
    finally:
        monkeypatch.setattr(cart.CartesianSegment, "_compiled_eval", orig)
    return out, calls


def _same_transition(got, want):
    (tg, rg), (tw, rw) = got, want
    assert rg == rw and repr(rg) == repr(rw)
    assert _bits([rg.sd_factor_in, rg.sd_factor_out, rg.s_cut_a, rg.s_cut_b]) == \
        _bits([rw.sd_factor_in, rw.sd_factor_out, rw.s_cut_a, rw.s_cut_b])
    assert _bits(tg._kargs[2]) == _bits(tw._kargs[2]) and _bits(tg._grid_q) == _bits(tw._grid_q)
    _same_memo(tg._memo, tw._memo)


def test_zone_cut_memoized_as_evaluated(puma, monkeypatch):
    """_lazy_after(zone=z) memoizes s_b = z / L with the bits of the line's own evaluation there; the blend at radius z
    reads it (no kernel call of b's) and gives the transition and report of the line built without the zone; a zone
    the blend shrinks, or one without a cut in (0, 1), leaves the memo as without it (and the blend evaluates)."""
    rng = np.random.default_rng(902)
    for a, b in _still_pairs(puma, rng, 8):
        X1 = b.pose(1.0)
        plain = _after(puma, a, X1)
        L = plain._pos.length
        m = min(L, a._pos.length)
        for zone in (0.05 * m, 0.2 * m, 0.45 * m):  # (under half of both chords: not shrunk)
            got = _after(puma, a, X1, zone=zone)
            s_b = zone / L
            assert list(got._memo) == [s_b, 1.0]
            ref = _after(puma, a, X1)
            for x, y in zip(got._memo[s_b], ref.evaluate(s_b)):
                assert _bits(x) == _bits(y)
            _same_memo({1.0: got._memo[1.0]}, plain._memo)
            assert _bits(got._grid_q) == _bits(plain._grid_q) and _bits(got._kargs[2]) == _bits(plain._kargs[2])
            (tz, rz), calls = _blend_counted(monkeypatch, a, got, zone, 0.3)
            assert calls == [] and rz.s_cut_b == s_b  # (the blend's cut read from the memo)
            fresh = _after(puma, a, X1)  # (ref has s_b memoized now)
            (tp, rp), calls = _blend_counted(monkeypatch, a, fresh, zone, 0.3)
            assert calls == [[s_b]]
            _same_transition((tz, rz), (tp, rp))
        chord = float(np.linalg.norm(a._pos.p0 - a._pos.p1))
        shrunk = 0.6 * max(chord, L)  # larger than half of either chord: the blend cuts elsewhere
        got = _after(puma, a, X1, zone=shrunk)
        (tz, rz), calls = _blend_counted(monkeypatch, a, got, shrunk, 0.1)
        assert rz.reduced and rz.s_cut_b != shrunk / L and len(calls) == 1
        _same_transition((tz, rz), blend_transition_from(a, _after(puma, a, X1), shrunk, 0.1, robot=puma,
                                                         joint_cut="fraction"))
        for zone in (0.0, -0.01, math.nan, math.inf, L, 2.0 * L):
            got = _after(puma, a, X1, zone=zone)
            assert list(got._memo) == [1.0]
            _same_memo(got._memo, plain._memo)


def test_lazy_report_as_eager(puma):
    """_lazy_report = _report with the factors computed at once (every view of the object, before and after a read);
    the fast route's report = the general route's (a numpy radius takes it), factors every bit."""
    rng = np.random.default_rng(903)
    vecs = [rng.normal(size=6) * 10.0 ** rng.uniform(-3, 3) for _ in range(4)]
    head = (0.01, 0.008, True, "seg_b (chord 0.016 m)", "m", 0.93, 0.07, TransitionKind.ARC)
    norm = blend_mod._norm
    eager = blend_mod._report(*head, float(norm(vecs[0]) / norm(vecs[1])), float(norm(vecs[2]) / norm(vecs[3])))

    def lazy():
        return blend_mod._lazy_report(*head, tuple(vecs))
    for view in (lambda r: r, repr, hash, lambda r: pickle.loads(pickle.dumps(r)), copy.copy, copy.deepcopy,
                 dataclasses.asdict, dataclasses.replace, dataclasses.astuple):
        assert view(lazy()) == view(eager)
    r = lazy()
    assert _bits([r.sd_factor_out, r.sd_factor_in]) == _bits([eager.sd_factor_out, eager.sd_factor_in])
    assert vars(r) == vars(eager) and list(vars(r)) == list(vars(eager))
    assert type(r) is BlendReport
    with pytest.raises(AttributeError, match="'BlendReport' object has no attribute 'nothing'"):
        r.nothing
    with pytest.raises(dataclasses.FrozenInstanceError):
        lazy().sd_factor_in = 1.0
    for a, b in (line_pair(puma, rng, turn=t) for t in (False, True, False, True)):
        t_fast, r_fast = blend_transition(a, b, 0.012, robot=puma, joint_cut="fraction")
        t_gen, r_gen = blend_transition(a, b, np.float64(0.012), robot=puma, joint_cut="fraction")
        assert "_factors" in vars(r_fast) and "_factors" not in vars(r_gen)
        assert r_fast == r_gen and repr(r_fast) == repr(r_gen)
        assert _bits([r_fast.sd_factor_in, r_fast.sd_factor_out]) == _bits([r_gen.sd_factor_in, r_gen.sd_factor_out])


def test_transition_with_the_line_floats_as_without(puma):
    """_cartesian_transition with the caller's float triples of the lines = with its own tolist() of them."""
    rng = np.random.default_rng(904)
    for a, b in (line_pair(puma, rng, turn=t) for t in (False, True, False, True, False)):
        s_a, s_b, rho = 1.0 - 0.01 / a._pos.length, 0.01 / b._pos.length, 0.01
        qa = a._eval_shared(s_a)[0]
        lines = (tuple(a._pos.d.tolist()), tuple(b._pos.d.tolist()), tuple(a._pos.p0.tolist()),
                 tuple(b._pos.p0.tolist()))
        got, kg = blend_mod._cartesian_transition(a, b, s_a, s_b, rho, qa, lines)
        want, kw = blend_mod._cartesian_transition(a, b, s_a, s_b, rho, qa)
        assert kg is kw is TransitionKind.ARC
        for k in ("start", "centre", "u", "v"):
            if hasattr(want._pos, k):
                assert _bits(getattr(got._pos, k)) == _bits(getattr(want._pos, k)), k
        assert _bits([got._pos.r, got._pos.angle, got._pos.length]) == _bits([want._pos.r, want._pos.angle,
                                                                               want._pos.length])
        assert _bits(got._kargs[2]) == _bits(want._kargs[2]) and _bits(got._grid_q) == _bits(want._grid_q)
        _same_memo(got._memo, want._memo)


def test_gap_by_map_as_the_generator(puma):
    """The blend's joint gap and waypoint gap as max(map(abs, map(sub, x, y))) = the generator of abs(x − y) (NaN where
    it comes, ±0, ∞), and the blend's refusal of a seg_b that does not start at seg_a's end has the general route's
    text."""
    rng = np.random.default_rng(905)
    specials = [0.0, -0.0, math.nan, math.inf, -math.inf, 1e-300, -5e-324, 1e300]
    for _ in range(300):
        n = int(rng.integers(1, 8))
        x = [float(v) if rng.random() < 0.8 else specials[rng.integers(len(specials))] for v in rng.normal(size=n)]
        y = [float(v) if rng.random() < 0.8 else specials[rng.integers(len(specials))] for v in rng.normal(size=n)]
        got = max(map(abs, map(blend_mod._sub, x, y)))
        want = max(abs(a - b) for a, b in zip(x, y))
        assert _bits(got) == _bits(want)
    a, b = line_pair(puma, rng, turn=False)
    X0 = b.pose(0.0)
    X0[:3, 3] += 2e-7  # (inside start_tol of a.q_end, its IK 1e-7 rad away: the joint gap refuses it first)
    off = cart.CartesianLine(puma, X0, b.pose(1.0), a.q_end, lazy_check=True)
    with pytest.raises(pitom.PitomError) as got:
        blend_transition(a, off, 0.01, robot=puma, joint_cut="fraction")
    with pytest.raises(pitom.PitomError) as want:
        blend_transition(a, off, np.float64(0.01), robot=puma, joint_cut="fraction")
    assert type(got.value) is type(want.value) and str(got.value) == str(want.value) and "|Δq|" in str(got.value)


def test_part_laws_built_on_first_read(puma):
    """A still line's part keeps its laws' floats and builds its LineCurve and Slerp when one is first read (either
    first): the objects of the general route (``_setup_part``), every attribute and bit; copies and pickles of an
    unbuilt part build the same; a segment without either raises the plain AttributeError; the planner's pieces build none."""
    rng = np.random.default_rng(906)
    for a, b in _still_pairs(puma, rng, 4):
        for s0, s1, first in ((0.1, 0.7, "_pos"), (0.0, 0.3, "_orient"), (0.55, 1.0, "_pos")):
            q0, dq0, _ = a._eval_shared(s0)
            q1, dq1, _ = a._eval_shared(s1)
            ref = object.__new__(type(a))
            ref._setup_part(a, s0, s1, q0, q1, dq0, dq1)
            part = a.sub(s0, s1)
            assert "_laws" in vars(part) and "_pos" not in vars(part) and "_orient" not in vars(part)
            copies = [copy.copy(part), copy.deepcopy(part), pickle.loads(pickle.dumps(part))]
            for p in [part] + copies:
                getattr(p, first)
                assert "_laws" not in vars(p) and sorted(vars(p)) == sorted(vars(ref))
                for law in ("_pos", "_orient"):
                    got, want = getattr(p, law), getattr(ref, law)
                    assert type(got) is type(want) and list(vars(got)) == list(vars(want))
                    for k, v in vars(want).items():
                        assert _bits(getattr(got, k)) == _bits(v), (law, k)
            assert part._pos is part._pos and part._orient is part._orient  # (built once)
    with pytest.raises(AttributeError, match="'CartesianLine' object has no attribute '_pos'"):
        object.__new__(cart.CartesianLine)._pos
    planner = pitom.motion.planner.MotionPlanner(puma, a.q_start)
    T = [puma.fk(a.q_start) for _ in range(4)]
    for k, dx in enumerate(((0.05, 0.0, 0.02), (0.05, 0.05, 0.02), (0.0, 0.08, 0.0), (-0.04, 0.05, 0.03))):
        T[k][:3, 3] += dx
    for k, X in enumerate(T):
        planner.arrive(pitom.motion.MoveL(X, 0.5, 0.01), 0.05 * k)
    parts = [p.path for p in planner.pieces if p.kind != "blend" and p.path is not p.raw]
    assert parts and all("_laws" in vars(x) for x in parts)


def _read_at_once(obj, names, threads=4):
    """``getattr(obj, names[j % len(names)])`` in ``threads`` threads released at once (the interpreter switching
    threads every µs): what each read (or the exception it raised)."""
    import sys
    import threading
    start, got = threading.Barrier(threads), [None] * threads

    def work(j):
        start.wait()
        try:
            got[j] = getattr(obj, names[j % len(names)])
        except Exception as exc:  # noqa: BLE001  (the failure is the result)
            got[j] = exc
    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        ts = [threading.Thread(target=work, args=(j,)) for j in range(threads)]
        for t in ts:
            t.start()
        for t in ts:
            t.join()
    finally:
        sys.setswitchinterval(old)
    return got


def test_lazy_report_read_from_threads_at_once():
    """Fresh lazy reports read by 4 threads at once (review20): every thread gets the eager report's factors (no
    AttributeError, no KeyError of ``_factors``), the same objects as later reads; the report ends as the eager one."""
    rng = np.random.default_rng(907)
    head = (0.01, 0.01, False, "", "m", 0.9, 0.1, TransitionKind.ARC)
    norm = blend_mod._norm
    for _ in range(300):
        vecs = tuple(rng.normal(size=6) + 2.0 for _ in range(4))
        eager = blend_mod._report(*head, float(norm(vecs[0]) / norm(vecs[1])), float(norm(vecs[2]) / norm(vecs[3])))
        rep = blend_mod._lazy_report(*head, vecs)
        got = _read_at_once(rep, ("sd_factor_in", "sd_factor_out"))
        assert not [g for g in got if isinstance(g, BaseException)], got
        assert all(g is (rep.sd_factor_in, rep.sd_factor_out)[j % 2] for j, g in enumerate(got))
        assert _bits([rep.sd_factor_in, rep.sd_factor_out]) == _bits([eager.sd_factor_in, eager.sd_factor_out])
        assert vars(rep) == vars(eager) and list(vars(rep)) == list(vars(eager))


def test_part_laws_read_from_threads_at_once(puma):
    """A still line's unbuilt part read by 4 threads at once, two its ``_pos`` and two its ``_orient`` (review20): every
    thread gets a law (no AttributeError), the objects the part keeps afterwards; ``_laws`` gone."""
    rng = np.random.default_rng(908)
    (a, _), = _still_pairs(puma, rng, 1)
    for _ in range(200):
        part = a.sub(0.1, 0.7)
        assert "_laws" in vars(part)
        got = _read_at_once(part, ("_pos", "_orient"))
        assert not [g for g in got if isinstance(g, BaseException)], got
        assert all(g is (part._pos, part._orient)[j % 2] for j, g in enumerate(got))
        assert "_laws" not in vars(part)
