"""The online path stage's shortcuts of task lat7 decide and compute as the routes they bypass, bit for bit.

* ``LineCurve.sub`` and the one-point end pose (``CartesianSegment._poses`` of one s) in floats = the numpy
  formulas they replace (p0 + s d per component), zero signs, tiny and huge scales included;
* ``Slerp.block()`` (kept per Slerp, shared through the memo) = the fields ``segment_array`` wrote one by one, and
  ``segment_array`` with it = without it;
* ``CartesianLine._lazy(..., ctx)`` (the planner's kept context) = ``_lazy`` looking it up, refusals included;
* ``CartesianSegment._prefetch`` (two points in one kernel call) = two evaluations, and it never raises;
* ``blend_transition_from`` = ``blend_transition`` (transition, report, errors), and the L–L arc (5.30) built in
  floats, its end check (``_arc_end_gap``) and the lines' waypoint and chords = the numpy formulas they replace.
"""
import importlib
import math
import types

import numpy as np
import pytest

import pitom
from pitom.errors import PathError
from pitom.motion import MoveL
from pitom.motion.planner import MotionPlanner
from pitom.path import CartesianArc, CartesianLine, JointLine, blend_transition
from pitom.path import _compiled
from pitom.path import cartesian as cart
from pitom.path import curves
from pitom.path.blend import blend_transition_from
from pitom.path.curves import ArcCurve, LineCurve

from path_stage_support import line_pair

blend_mod = importlib.import_module("pitom.path.blend")  # (pitom.path.blend is also the function)

pytestmark = pytest.mark.portable  # (numpy's float loops and dots compared within one environment: rerun in another)


@pytest.fixture(scope="module")
def puma():
    return pitom.load_robot("puma560")


def _pairs(puma, rng, count):
    """``count`` line pairs (a, b) of ``path_stage_support.line_pair``, every second one turning the tool, the draws
    that raise a PitomError skipped (at most 40 draws a pair)."""
    n = tries = 0
    while n < count:
        tries += 1
        assert tries < 40 * count, "the draws keep failing"
        try:
            a, b = line_pair(puma, rng, turn=bool(n % 2))
        except pitom.PitomError:
            continue
        n += 1
        yield a, b


def _bits(x):
    """Every bit of a float array (−0.0 ≠ +0.0), as a comparable list."""
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64)).view(np.int64).ravel().tolist()


def _random_points(rng, n):
    """(p0, p1) pairs of 3-vectors over many scales, with exact zeros of both signs and equal components."""
    out = []
    for k in range(n):
        scale = 10.0 ** rng.uniform(-300, 150) if k % 4 == 0 else 10.0 ** rng.uniform(-3, 3)
        p0, p1 = rng.normal(size=3) * scale, rng.normal(size=3) * scale
        if k % 5 == 1:
            p0[rng.integers(3)] = -0.0
            p1[rng.integers(3)] = 0.0
        if k % 7 == 2:
            p1[0] = p0[0]
        out.append((p0, p1))
    return out


def _params(rng):
    return [0.0, -0.0, 1.0, 0.5, 1e-300, 1.0 - 2.0 ** -53] + rng.uniform(0.0, 1.0, 6).tolist()


def test_line_sub_as_numpy():
    """LineCurve.sub's float route = the numpy formulas it replaces (p0 + s d, p1 − p0, sqrt(d·d)), every bit."""
    rng = np.random.default_rng(71)
    for p0, p1 in _random_points(rng, 400):
        line = LineCurve(p0, p1)
        ss = _params(rng)
        for s0, s1 in zip(ss, ss[1:] + ss[:1]):
            part = line.sub(s0, s1)
            want_p0, want_p1 = line.p0 + s0 * line.d, line.p0 + s1 * line.d
            want_d = want_p1 - want_p0
            assert _bits(part.p0) == _bits(want_p0) and _bits(part.p1) == _bits(want_p1)
            assert _bits(part.d) == _bits(want_d)
            assert _bits(part.length) == _bits(math.sqrt(float(want_d @ want_d)))


def test_one_point_pose_as_numpy(puma):
    """The one-point pose of a line with a Slerp (the end pose an arrival starts from) = the numpy formulas (p0 + s d
    with numpy's scalar) and the general route's row, every bit, turning or not."""
    rng = np.random.default_rng(73)
    for a, _ in _pairs(puma, rng, 12):
        for s in _params(rng):
            X = a._poses(np.array([s]))
            s0 = np.array([s])[0]
            assert _bits(X[0, :3, 3]) == _bits(a._pos.p0 + s0 * a._pos.d)
            assert _bits(X[0]) == _bits(a._poses(np.array([s, s]))[0])
    for p0, p1 in _random_points(rng, 100):  # the float route on the lines' extreme scales: the pose law's p alone
        seg = object.__new__(cart.CartesianSegment)
        seg._pos, seg._orient = LineCurve(p0, p1), curves.Slerp(np.eye(3), np.eye(3))
        for s in _params(rng)[2:]:  # (s > 0: the Slerp's constant R)
            assert _bits(seg._poses(np.array([s]))[0, :3, 3]) == _bits(seg._pos.p0 + s * seg._pos.d)


def test_slerp_block_as_its_fields(puma):
    """Slerp.block() = R0, K R0, K² R0, angle, r as segment_array wrote them, shared by the Slerps of the same
    rotations, read-only; segment_array with it = the field-by-field route (an object without ``block``)."""
    rng = np.random.default_rng(79)
    a, _ = line_pair(puma, rng, turn=True)
    ctx = a._ctx
    for k in range(30):
        R0 = pitom.robot.ik.rotation_exp(rng.uniform(-2.0, 2.0, 3))
        R1 = R0.copy() if k % 3 == 0 else pitom.robot.ik.rotation_exp(rng.uniform(-0.5, 0.5, 3)) @ R0
        for o in (curves.Slerp(R0, R1), curves.Slerp(R0.copy(), R1.copy()), curves.Slerp(R0, R0)):
            want = np.concatenate((o.R0.ravel(), o._KR0.ravel(), o._K2R0.ravel(), [o.angle], o.r))
            assert _bits(o.block()) == _bits(want) and not o.block().flags.writeable
            bare = types.SimpleNamespace(R0=o.R0, _KR0=o._KR0, _K2R0=o._K2R0, angle=o.angle, r=o.r)
            args = (_compiled.POS_LINE, _compiled.ORIENT_SLERP, 0, ctx.chain[2], ctx.opw, a._pos)
            assert _bits(_compiled.segment_array(*args, o, ctx.template)) == \
                _bits(_compiled.segment_array(*args, bare, ctx.template))
    o1, o2 = curves.Slerp(R0, R1), curves.Slerp(R0.copy(), R1.copy())
    assert o1.block() is o2.block()  # (through the memo)


def test_lazy_with_the_kept_context_as_without(puma):
    """``_lazy`` with the context the planner keeps = ``_lazy`` looking it up (and so the constructor, test_path_stage_
    latpath): segments every bit; bad targets raise the same errors; the planner keeps its first line's context."""
    rng = np.random.default_rng(83)
    opts = cart.lazy_options("CartesianLine", 201)
    ctx = cart._context(puma, opts["method"])
    for a, b in _pairs(puma, rng, 20):
        X_from, X_to, q_from = a._poses(np.array([1.0]))[0], b.pose(1.0), a.q_end
        try:
            ref = CartesianLine._lazy(puma, X_from, X_to, q_from, opts)
        except pitom.PitomError as exc:
            with pytest.raises(type(exc)) as got:
                CartesianLine._lazy(puma, X_from, X_to, q_from, opts, ctx)
            assert str(got.value) == str(exc)
            continue
        mine = CartesianLine._lazy(puma, X_from, X_to, q_from, opts, ctx)
        for x, y in ((mine._grid_s, ref._grid_s), (mine._grid_q, ref._grid_q), (mine._prm, ref._prm)):
            assert _bits(x) == _bits(y)
        assert sorted(mine._memo) == sorted(ref._memo)
        for k in mine._memo:
            assert [_bits(x) for x in mine._memo[k]] == [_bits(x) for x in ref._memo[k]]
        X_to[0, 3] += 1.0  # the segment keeps its own copy of the target
        assert _bits(mine.pose(1.0)) == _bits(ref.pose(1.0))
    X = a.pose(1.0)
    bad = [X * np.array([[1.001], [1.0], [1.0], [1.0]]), np.full((4, 4), np.nan), X[:3], "pose", X.astype(np.float32)]
    for target in bad:
        with pytest.raises(PathError) as want:
            CartesianLine._lazy(puma, a.pose(0.0), target, a.q_start, opts)
        with pytest.raises(PathError) as got:
            CartesianLine._lazy(puma, a.pose(0.0), target, a.q_start, opts, ctx)
        assert str(got.value) == str(want.value)
    planner = MotionPlanner(puma, a.q_start)
    assert planner._line_ctx is None
    planner.arrive(MoveL(a.pose(1.0), speed=0.5), 0.0)
    assert planner._line_ctx is ctx


def _fresh(seg):
    """The same lazily checked line again (nothing memoized but its ends)."""
    return CartesianLine(seg.robot, seg.pose(0.0), seg.pose(1.0), seg.q_start, lazy_check=True)


def test_prefetch_as_two_evaluations(puma, monkeypatch):
    """_prefetch(s, t) memoizes what _eval_shared(s), (t) compute one call each, every bit; a no-op where it does not
    apply; a point the kernel refuses (and the points after it) is left out, without raising."""
    rng = np.random.default_rng(89)
    for a, _ in _pairs(puma, rng, 12):
        for s, t in zip(rng.uniform(0.0, 1.0, 4).tolist(), rng.uniform(0.0, 1.0, 4).tolist()):
            seg, ref = _fresh(a), _fresh(a)
            seg._prefetch(s, t)
            assert s in seg._memo and t in seg._memo
            for x in (s, t):
                assert [_bits(y) for y in seg._memo[x]] == [_bits(y) for y in ref._eval_shared(x)]
    seg = _fresh(a)
    before = dict(seg._memo)
    for s, t in ((0.3, 0.3), (0.3, 1.0), (np.float64(0.3), 0.4), (0.3, 1.5), (-0.1, 0.2), (float("nan"), 0.2)):
        seg._prefetch(s, t)  # equal points, one memoized already, not floats, outside [0, 1]: nothing
        assert seg._memo == before
    for k in range(cart._MEMO_MAX - len(seg._memo) - 1):
        seg._eval_shared(0.01 * (k + 1))
    seg._prefetch(0.5, 0.6)  # no room for both
    assert 0.5 not in seg._memo and 0.6 not in seg._memo
    real = _compiled.cartesian_points
    for fail_at in (0, 1):
        def refusing(s, *args, _k=fail_at):
            code, k, detail, out = real(s, *args)
            return 1, _k, 0.0, out
        monkeypatch.setattr(_compiled, "cartesian_points", refusing)
        seg = _fresh(a)
        seg._prefetch(0.25, 0.75)  # no error
        monkeypatch.setattr(_compiled, "cartesian_points", real)
        assert (0.25 in seg._memo) == (fail_at == 1) and 0.75 not in seg._memo
        if fail_at == 1:
            assert [_bits(y) for y in seg._memo[0.25]] == [_bits(y) for y in _fresh(a)._eval_shared(0.25)]


def _old_arc(pa, pb, s_a, s_b, rho):
    """The L–L arc of main before task lat7 (numpy on 3-vectors): (centre, u, v, r, angle, start, |end − P3|)."""
    P0, P3 = pa.p0 + float(s_a) * pa.d, pb.p0 + float(s_b) * pb.d
    (a0, a1, a2), (b0, b1, b2) = pa.d.tolist(), pb.d.tolist()
    na, nb = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2), math.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
    a0, a1, a2, b0, b1, b2 = a0 / na, a1 / na, a2 / na, b0 / nb, b1 / nb, b2 / nb
    n0, n1, n2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    nn = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    delta = math.atan2(nn, a0 * b0 + a1 * b1 + a2 * b2)
    n0, n1, n2 = n0 / nn, n1 / nn, n2 / nn
    m = np.array([n1 * a2 - n2 * a1, n2 * a0 - n0 * a2, n0 * a1 - n1 * a0])
    rc = rho / math.tan(delta / 2.0)
    arc = ArcCurve(P0 + rc * m, -m, np.array([a0, a1, a2]), float(rc), float(delta), 0.0, P0)
    end = arc.point1(1.0)
    return arc, float(np.linalg.norm(end - P3)), end - P3, P3


def test_blend_from_as_blend_transition(puma):
    """blend_transition_from = blend_transition (report, transition every bit), s_from memoized as a fresh
    evaluation; the L–L arc = main's numpy construction (centre, axes, radius, angle, start every bit) and its end
    gap = ArcCurve.point1(1.0) − P3 every bit; the reports = the general route's (a numpy radius); the errors."""
    rng = np.random.default_rng(97)
    n = tries = 0
    while n < 24:
        tries += 1
        assert tries < 960, "the draws keep failing"
        try:
            a, b = line_pair(puma, rng, turn=bool(n % 2))
            if n % 4 == 3:
                via = 0.5 * (a.pose(0.0)[:3, 3] + a.pose(1.0)[:3, 3]) + rng.uniform(-0.01, 0.01, 3)
                a = CartesianArc(puma, a.pose(0.0), via, a.pose(1.0), a.q_start, lazy_check=True)
                b = CartesianLine(puma, a.pose(1.0), b.pose(1.0), a.q_end, lazy_check=True)
            rho = float(rng.uniform(0.002, 0.05))
            ref_t, ref_r = blend_transition(a, b, rho, robot=puma)
        except pitom.PitomError:
            continue
        n += 1
        gen_t, gen_r = blend_transition(a, b, np.float64(rho), robot=puma)  # the general route
        assert repr(gen_r) == repr(ref_r) and _bits(gen_t._prm) == _bits(ref_t._prm)
        try:  # a zone larger than half of both chords: the radius used is half the shorter chord (the chords' bits)
            big = blend_transition(a, b, 10.0, robot=puma)[1]
        except PathError as exc:
            with pytest.raises(PathError) as got:
                blend_transition(a, b, np.float64(10.0), robot=puma)
            assert str(got.value) == str(exc)
        else:
            assert big.reduced and repr(big) == repr(blend_transition(a, b, np.float64(10.0), robot=puma)[1])
        s_from = float(rng.uniform(0.0, ref_r.s_cut_a))
        if type(a) is CartesianLine:  # (two copies of a, nothing memoized but their ends)
            a1, a2 = _fresh(a), _fresh(a)
            ref_t, ref_r = blend_transition(a1, b, rho, robot=puma)
        else:
            a2 = a
        got_t, got_r = blend_transition_from(a2, b, rho, s_from, robot=puma, joint_cut="fraction")
        assert repr(got_r) == repr(ref_r)
        for x, y in ((got_t._grid_s, ref_t._grid_s), (got_t._grid_q, ref_t._grid_q), (got_t._prm, ref_t._prm)):
            assert _bits(x) == _bits(y)
        if type(a) is CartesianLine:  # s_from memoized as its twin evaluates it alone
            assert s_from in a2._memo
            assert [_bits(y) for y in a2._eval_shared(s_from)] == [_bits(y) for y in a1.evaluate(s_from)]
        if type(a._pos) is LineCurve and type(got_t._pos) is ArcCurve:
            old, gap_norm, gap, P3 = _old_arc(a._pos, b._pos, ref_r.s_cut_a, ref_r.s_cut_b, ref_r.radius_used)
            pos = got_t._pos
            for x, y in ((pos.c, old.c), (pos.u, old.u), (pos.v, old.v), (pos.start, old.start)):
                assert _bits(x) == _bits(y)
            assert (pos.r, pos.angle, pos.phi0, pos.length) == (old.r, old.angle, old.phi0, old.length)
            mine = blend_mod._arc_end_gap(pos.start.tolist(), pos.u.tolist(), pos.v.tolist(), pos.r, pos.angle,
                                          pos.phi0, P3.tolist())
            assert _bits(mine) == _bits(gap) and _bits(blend_mod._norm(mine)) == _bits(gap_norm)
    for bad in (float("nan"), -0.01, 0.0, math.inf):  # the same errors
        with pytest.raises(PathError) as want:
            blend_transition(a, b, bad, robot=puma)
        with pytest.raises(PathError) as got:
            blend_transition_from(a, b, bad, 0.1, robot=puma)
        assert str(got.value) == str(want.value)
    X1 = a.pose(1.0)
    X1[0, 3] += 5e-9  # a line ending 5e-9 m off b's start (its q_end within the joint tolerance): the waypoint error
    far = CartesianLine(puma, a.pose(0.0), X1, a.q_start, lazy_check=True)
    c = CartesianLine(puma, a.pose(1.0), b.pose(1.0), far.q_end, lazy_check=True)
    for sa, sb in ((far, c), (a, b)):
        for radius in (0.01, np.float64(0.01)):
            try:
                want = blend_transition(sa, sb, radius, robot=puma)[1]
            except PathError as exc:
                with pytest.raises(PathError) as got:
                    blend_transition_from(sa, sb, radius, 0.1, robot=puma)
                assert str(got.value) == str(exc)
                continue
            assert repr(blend_transition_from(sa, sb, radius, 0.1, robot=puma)[1]) == repr(want)
    ja = JointLine(a.q_start, a.q_end, robot=puma)  # joint segments: the general route itself
    jb = JointLine(a.q_end, b.q_end, robot=puma)
    want = blend_transition(ja, jb, 0.01, robot=puma, joint_cut="fraction")[1]
    assert repr(blend_transition_from(ja, jb, 0.01, 0.2, robot=puma, joint_cut="fraction")[1]) == repr(want)
    with pytest.raises(PathError) as want:
        blend_transition(a, b, 0.01, robot=puma, joint_cut="sphere")
    with pytest.raises(PathError) as got:
        blend_transition_from(a, b, 0.01, 0.1, robot=puma, joint_cut="sphere")
    assert str(got.value) == str(want.value)
