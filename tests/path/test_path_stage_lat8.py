"""The online path stage's shortcuts of task lat8 decide and compute as the routes they bypass, bit for bit.

* ``CartesianSegment._setup_still_line_part`` (the part of a CartesianLine whose Slerp does not turn, one function) =
  ``_setup_part`` (``LineCurve.sub``, ``_orient_part``, the grid, ``_part_data``): every attribute, every bit;
* ``CartesianSegment._sub_floats`` (a part's ends as floats) = ``sub_ends``' four arrays' floats, and the planner's
  pieces give those arrays back (``_Piece.q0`` …);
* ``blend._norm`` and ``LineCurve.sub``'s length by ``ndarray.dot`` = by ``@`` (the same ddot);
* ``Slerp(R, R)``'s zeros and block, kept per rotation value = the fresh construction and ``block``'s concatenation;
* ``check_dense`` keeps the memoized evaluations; ``CartesianLine._lazy_after`` = ``_lazy`` from the end pose; the
  planner's target-range test and transition piece's TCP speed.
"""
import importlib

import numpy as np
import pytest

import pitom
from pitom.errors import PathError
from pitom.motion.planner import MotionPlanner, _Piece
from pitom.path import CartesianArc, CartesianLine, blend_transition
from pitom.path import cartesian as cart
from pitom.path import curves
from pitom.path.curves import ArcCurve, LineCurve, Slerp
from pitom.robot.ik import rotation_exp

from path_stage_support import line_pair

blend_mod = importlib.import_module("pitom.path.blend")  # (pitom.path.blend is also the function)

pytestmark = pytest.mark.portable  # (numpy's float loops and dots compared within one environment: rerun in another)


@pytest.fixture(scope="module")
def puma():
    return pitom.load_robot("puma560")


def _bits(x):
    """Every bit of a float array (−0.0 ≠ +0.0), as a comparable list."""
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64)).view(np.int64).ravel().tolist()


def _pairs(puma, rng, count, turn=None):
    """``count`` line pairs of ``path_stage_support.line_pair`` (turning the tool every second one, or as ``turn``
    says), the draws that raise a PitomError skipped."""
    n = tries = 0
    while n < count:
        tries += 1
        assert tries < 40 * count, "the draws keep failing"
        try:
            a, b = line_pair(puma, rng, turn=bool(n % 2) if turn is None else turn)
        except pitom.PitomError:
            continue
        n += 1
        yield a, b


def _same_state(x, y, path="", seen=None):
    """x and y hold the same state: floats and arrays every bit, containers element by element, objects of the path
    stage attribute by attribute (their ``__dict__``), anything else equal or identical."""
    seen = set() if seen is None else seen
    if isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
        assert type(x) is type(y) and x.shape == y.shape and x.dtype == y.dtype, path
        assert _bits(x) == _bits(y), path
        return
    if isinstance(x, float) or isinstance(y, float):
        assert type(x) is type(y) and _bits(x) == _bits(y), path
        return
    if isinstance(x, (list, tuple)):
        assert type(x) is type(y) and len(x) == len(y), path
        for i, (a, b) in enumerate(zip(x, y)):
            _same_state(a, b, f"{path}[{i}]", seen)
        return
    if isinstance(x, dict):
        assert type(y) is dict and list(x) == list(y), path
        for k in x:
            _same_state(x[k], y[k], f"{path}[{k!r}]", seen)
        return
    if type(x) in (LineCurve, Slerp, ArcCurve, curves.Superposed, curves.BezierCurve) and id(x) not in seen:
        seen.add(id(x))
        assert type(y) is type(x) and sorted(vars(x)) == sorted(vars(y)), path
        for k in vars(x):
            _same_state(vars(x)[k], vars(y)[k], f"{path}.{k}", seen)
        return
    assert x is y or x == y, path


def _parts_pair(seg, s0, s1):
    """The part [s0, s1] of seg by the shortcut and by the general route (the same memoized ends)."""
    q0, dq0, _ = seg._eval_shared(s0)
    q1, dq1, _ = seg._eval_shared(s1)
    fast, ref = object.__new__(type(seg)), object.__new__(type(seg))
    fast._setup_still_line_part(seg, s0, s1, q0, q1)
    ref._setup_part(seg, s0, s1, q0, q1, dq0, dq1)
    return fast, ref


def test_still_line_part_as_general_route(puma, monkeypatch):
    """_setup_still_line_part = _setup_part: the same attributes, every bit (the line, the Slerp part, the grid, the
    segment array and kernel arguments), for parts of wholes and parts of parts; sub_ends takes it for a line whose
    Slerp does not turn only, and its parts evaluate as the general route's."""
    rng = np.random.default_rng(131)
    for a, b in _pairs(puma, rng, 10, turn=False):
        for seg in (a, b):
            cuts = [(0.0, 1.0), (0.0, 0.125), (0.125, 0.875), (0.5, 1.0)]
            cuts += [tuple(sorted(rng.uniform(0.0, 1.0, 2).tolist())) for _ in range(4)]
            for s0, s1 in cuts:
                fast, ref = _parts_pair(seg, s0, s1)
                fast._pos  # (lat9: its laws built on their first read, tests/path/test_path_stage_lat9.py)
                assert sorted(vars(fast)) == sorted(vars(ref))
                for k in vars(ref):
                    if k in ("_kargs",):
                        assert fast._kargs[0] is ref._kargs[0] and fast._kargs[1] is ref._kargs[1]
                        _same_state(fast._kargs[2], ref._kargs[2], k)
                    else:
                        _same_state(getattr(fast, k), getattr(ref, k), k)
                ss = np.linspace(0.0, 1.0, 5)
                for x, y in zip(fast.evaluate(ss), ref.evaluate(ss)):
                    assert _bits(x) == _bits(y)
                for t0, t1 in ((0.0, 0.5), (0.25, 1.0)):  # a part of the part
                    f2, r2 = _parts_pair(fast, t0, t1)
                    _same_state(f2._prm, r2._prm, "prm of a part of a part")
                    _same_state(f2._pos, r2._pos, "pos of a part of a part")
                    assert f2._whole is seg and r2._whole is seg
    calls = []
    orig = cart.CartesianSegment._setup_still_line_part
    monkeypatch.setattr(cart.CartesianSegment, "_setup_still_line_part",
                        lambda self, *a: calls.append(1) or orig(self, *a))
    still, _ = next(_pairs(puma, rng, 1, turn=False))
    turning, _ = next(_pairs(puma, rng, 1, turn=True))
    still.sub_ends(0.2, 0.6)
    assert calls == [1]
    turning.sub_ends(0.2, 0.6)
    still.sub_ends(-0.0, 0.6)  # (−0: the general route, as _orient_part's sign test)
    assert calls == [1]


def test_sub_floats_as_sub_ends(puma):
    """_sub_floats' ends = sub_ends' four arrays as floats, every bit, and the same part; the planner's pieces keep
    them and give the arrays back (the transition piece its memo's)."""
    rng = np.random.default_rng(137)
    for a, b in _pairs(puma, rng, 8):
        via = 0.5 * (a.pose(0.0)[:3, 3] + a.pose(1.0)[:3, 3]) + rng.uniform(-0.01, 0.01, 3)
        segs = [a, b]
        try:
            segs.append(CartesianArc(puma, a.pose(0.0), via, a.pose(1.0), a.q_start, lazy_check=True))
        except pitom.PitomError:
            pass
        for seg in segs:
            for s0, s1 in [(0.0, 1.0), (0.3, 0.7)] + [tuple(sorted(rng.uniform(0.0, 1.0, 2).tolist()))]:
                part, floats = seg._sub_floats(s0, s1)
                ref, ends = seg.sub_ends(s0, s1)
                assert [_bits(f) for f in floats] == [_bits(e) for e in ends]
                assert _bits(part._prm) == _bits(ref._prm) and _bits(part._grid_q) == _bits(ref._grid_q)
    planner = MotionPlanner(puma, a.q_start)
    m = planner.resolve(pitom.motion.MoveL(a.pose(1.0), 0.5, 0.01))
    planner.moves.append(m)
    p = planner._new_piece(m, 0.2, 0.9)
    ref, ends = m.raw.sub_ends(0.2, 0.9)
    assert p._ends is None and [_bits(x) for x in (p.q0, p.dq0, p.q1, p.dq1)] == [_bits(e) for e in ends]
    whole = planner._new_piece(m, 0.0, 1.0)  # the whole: its evaluations, kept as arrays
    assert whole._ends is not None and [_bits(x) for x in (whole.q0, whole.dq1)] == [
        _bits(m.raw.evaluate(0.0)[0]), _bits(m.raw.evaluate(1.0)[1])]
    wait = _Piece("wait", None, 0)
    with pytest.raises(AttributeError):  # (a wait has no ends: an AttributeError, as its unset slot gave before)
        wait.q0


def test_norm_by_dot_as_matmul():
    """_norm's ndarray.dot and LineCurve.sub's length = sqrt(v @ v), every bit (scales, zeros of both signs, ∞, NaN)."""
    rng = np.random.default_rng(139)
    vecs = []
    for k in range(4000):
        n = (3, 6, 7)[k % 3]
        v = rng.normal(size=n) * 10.0 ** rng.uniform(-320, 300)
        if k % 11 == 0:
            v[rng.integers(n)] = -0.0
        if k % 97 == 0:
            v[rng.integers(n)] = (np.inf, -np.inf, np.nan)[k % 3]
        vecs.append(v)
    vecs += [np.zeros(3), -np.zeros(3), np.full(6, 1e-170), np.full(3, 1e200)]
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        for v in vecs:
            want = float(np.sqrt(v @ v))
            got = blend_mod._norm(v)
            assert _bits(got) == _bits(want) or (np.isnan(got) and np.isnan(want))
            assert _bits(blend_mod._norm(v[::1])) == _bits(got) or np.isnan(got)
        for p0, d in zip(vecs[:600:3], vecs[3:603:3]):
            if p0.shape != (3,) or d.shape != (3,) or not (np.isfinite(p0).all() and np.isfinite(d).all()):
                continue
            if np.abs(d).max() >= 1e150 or np.abs(p0).max() >= 1e150:
                continue
            line = LineCurve(p0, p0 + d)
            part = line.sub(0.25, 0.75)
            assert _bits(part.length) == _bits(float(np.sqrt(part.d @ part.d)))


def test_still_slerp_as_fresh(puma):
    """Slerp(R, R) (kept per rotation value) = its fresh construction: r, K, K R0, K² R0 zero, the block R0, 0, 0, 0, 0
    as block()'s concatenation, every bit; read-only; rotations differing in a zero's sign are two entries."""
    rng = np.random.default_rng(149)
    Rs = [rotation_exp(rng.uniform(-2.0, 2.0, 3)) for _ in range(20)]
    Rz = np.eye(3)
    Rz[0, 1] = -0.0
    Rs += [np.eye(3), Rz]
    for R in Rs:
        curves._STILL_MEMO.clear()
        first = Slerp(R, R)
        again = Slerp(R, R)  # (from the memo)
        for s in (first, again):
            assert s.angle == 0.0 and _bits(s.r) == _bits(np.zeros(3))
            for K in (s._K, s._KR0, s._K2R0):
                assert _bits(K) == _bits(np.zeros((3, 3)))
            want = np.concatenate((R.ravel(), np.zeros(9), np.zeros(9), (0.0,), np.zeros(3)))
            assert _bits(s.block()) == _bits(want)
            assert not s.r.flags.writeable and not s.block().flags.writeable
            assert _bits(s.rot1(0.3)) == _bits(R + np.sin(0.0) * np.zeros((3, 3)) + 0.0 * np.zeros((3, 3)))
        assert sorted(vars(first)) == sorted(vars(again))
    Ra = np.eye(3)
    a, b = Slerp(Ra, Ra), Slerp(Rz, Rz)
    assert _bits(a.block()) != _bits(b.block())  # (−0.0 kept: its own entry)
    assert _bits(b.block()[:9]) == _bits(Rz.ravel())


def _fresh(seg):
    """The same lazily checked segment again (nothing memoized but its ends)."""
    if type(seg) is CartesianLine:
        return CartesianLine(seg.robot, seg.pose(0.0), seg.pose(1.0), seg.q_start, lazy_check=True)
    via = seg._pos.point1(0.5)
    return CartesianArc(seg.robot, seg.pose(0.0), via, seg.pose(1.0), seg.q_start, lazy_check=True)


def test_planner_float_tests_as_numpy(puma):
    """The planner's target-range test with its bounds computed once = the numpy form's decisions and message (NaN, ±∞,
    the bounds ± 1e-12 and one ulp beyond); a transition piece's TCP speed = the smaller of those given."""
    planner = MotionPlanner(puma, np.array(puma.configurations["qn"]))
    lo, hi = puma.limits.q_min, puma.limits.q_max
    rng = np.random.default_rng(163)
    qs = [rng.uniform(lo - 0.1, hi + 0.1) for _ in range(200)]
    for j in range(puma.dof):
        for v in (lo[j] - 1e-12, hi[j] + 1e-12, np.nextafter(lo[j] - 1e-12, -np.inf),
                  np.nextafter(hi[j] + 1e-12, np.inf), np.nan, np.inf, -np.inf):
            q = np.array(puma.configurations["qn"], dtype=float)
            q[j] = v
            qs.append(q)
    for q in qs:
        out = np.flatnonzero((q < lo - 1e-12) | (q > hi + 1e-12))
        if out.size:
            with pytest.raises(pitom.MotionError) as exc:
                planner._check_target_range(q, "move 0")
            k = int(out[0])
            assert f"joint {k + 1} = {q[k]:.6g} rad" in str(exc.value)
        else:
            assert planner._check_target_range(q, "move 0") is None
    a, b = next(_pairs(puma, rng, 1, turn=False))
    trans = blend_transition(a, b, 0.01, robot=puma)[0]
    for va, vb in ((None, None), (None, 0.3), (0.2, None), (0.2, 0.3), (0.3, 0.2), (0.25, 0.25)):
        ma, mb = types_move(va, 0, a), types_move(vb, 1, b)
        got = planner._transition_piece(trans, ma, mb).tcp_speed
        given = [v for v in (va, vb) if v is not None]
        assert got == (min(given) if given else None)


def types_move(tcp_speed, index, raw):
    """A stand-in of a resolved move for _transition_piece (its fraction, TCP speed, index)."""
    import types

    return types.SimpleNamespace(fraction=1.0, tcp_speed=tcp_speed, index=index, raw=raw)


def test_dense_check_keeps_the_memo(puma):
    """check_dense leaves the memoized evaluations as they were (the next arrival's end and cuts, read without a kernel
    call), and they are the evaluations of a segment never checked densely, every bit; a failing check too."""
    rng = np.random.default_rng(167)
    for a, b in _pairs(puma, rng, 6):
        seg, ref = _fresh(a), _fresh(a)
        for s in (0.3, 0.71):
            seg._eval_shared(s)
        before = {k: tuple(_bits(x) for x in v) for k, v in seg._memo.items()}
        seg.check_dense()
        assert seg.dense_checked
        assert {k: tuple(_bits(x) for x in v) for k, v in seg._memo.items()} == before and len(before) == 4
        for s in (0.0, 0.3, 0.71, 1.0, 0.5):
            assert [_bits(x) for x in seg.evaluate(s)] == [_bits(x) for x in ref.evaluate(s)]
        assert _bits(seg._grid_s) == _bits(ref._grid_s) and _bits(seg._prm) == _bits(ref._prm)
    bad = _fresh(a)
    bad._eval_shared(0.4)
    keys = list(bad._memo)
    bad._opts = dict(bad._opts, singular_tol=0.99)  # (every margin fails: the dense check raises)
    with pytest.raises(PathError):
        bad.check_dense()
    assert list(bad._memo) == keys


def _seg_state(seg):
    return {k: v for k, v in vars(seg).items() if k not in ("_kargs", "robot", "_ctx", "_kin", "_solver", "_opts")}


def test_lazy_after_as_the_pose_route(puma, monkeypatch):
    """CartesianLine._lazy_after (the previous line's end pose as floats) = _lazy from that line's end pose
    (``_poses`` at s = 1): every attribute of the segment, every bit — its line, Slerp (memoized or not: the memo
    cleared first), grid, segment array and memoized ends —, refusals with the same text; the planner's MoveL after a
    line that does not turn takes it."""
    rng = np.random.default_rng(173)
    opts = cart.lazy_options("CartesianLine", 201)
    for a, b in _pairs(puma, rng, 10, turn=False):
        end = cart._still_end(a)
        assert end is not None
        X0 = a._poses(np.array([1.0]))[0]
        assert _bits(end[0]) == _bits(X0[:3, 3]) and _bits(end[1]) == _bits(X0[:3, :3])
        for clear in (True, False):
            targets = [b.pose(1.0)]
            T = b.pose(1.0)
            T[:3, :3] = rotation_exp(rng.uniform(-0.3, 0.3, 3)) @ T[:3, :3]  # a target that turns the tool
            targets.append(T)
            for X1 in targets:
                if clear:
                    curves._SLERP_MEMO.clear()
                got = cart.CartesianLine._lazy_after(puma, end, X1, a.q_end, opts, a._ctx)
                if clear:
                    curves._SLERP_MEMO.clear()
                want = cart.CartesianLine._lazy(puma, X0, X1, a.q_end, opts, a._ctx)
                assert sorted(vars(got)) == sorted(vars(want))
                for k, v in _seg_state(want).items():
                    # (lat9: _lazy_after's check call memoizes s = 1 alone, _lazy's both ends — the same bits at s = 1)
                    _same_state(getattr(got, k), {1.0: v[1.0]} if k == "_memo" else v, k)
                assert _bits(got._kargs[2]) == _bits(want._kargs[2])
    bad = b.pose(1.0)
    bad[0, 0] = np.nan
    for X1 in (bad, np.eye(3), "x", b.pose(1.0)[None]):
        with pytest.raises(PathError) as want:
            cart.CartesianLine._lazy(puma, X0, X1, a.q_end, opts, a._ctx)
        with pytest.raises(PathError) as got:
            cart.CartesianLine._lazy_after(puma, end, X1, a.q_end, opts, a._ctx)
        assert str(got.value) == str(want.value)
    turning, _ = next(_pairs(puma, rng, 1, turn=True))
    assert cart._still_end(turning) is None and cart._still_end(blend_transition(a, b, 0.01)[0]) is None
    calls = []
    orig = cart.CartesianLine._lazy_after.__func__
    monkeypatch.setattr(cart.CartesianLine, "_lazy_after",
                        classmethod(lambda cls, *x, **k: calls.append(k) or orig(cls, *x, **k)))
    planner = MotionPlanner(puma, a.q_start)
    T1, T2 = puma.fk(a.q_start), puma.fk(a.q_start)  # (benchmark 1's targets: the start's rotation, moved)
    T1[:3, 3] += (0.04, 0.0, 0.02)
    T2[:3, 3] += (0.04, 0.05, 0.02)
    for mv in (pitom.motion.MoveL(T1, 0.5, 0.01), pitom.motion.MoveL(T2, 0.5, 0.0)):
        planner.moves.append(planner.resolve(mv))
    # (the motion stage passes the previous move's zone, the corner the line starts at: lat9's memoized cut)
    assert calls == [{"zone": 0.01}] and planner.moves[0].raw._orient.angle == 0.0
