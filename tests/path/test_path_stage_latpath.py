"""The online path stage's shortcuts of task latpath decide and compute as the routes they bypass, bit for bit.

* ``Slerp``'s memo (two rotations built before): the floats of a fresh construction, its ``constant()`` and
  ``constant_block()`` too; the arrays it shares are read-only; a refusal (≈ 180°) is not memoized;
* a part's segment array copied from its whole's (``_part_data``) = ``segment_array`` of the part (every bit, zero
  signs included), for lines and arcs, turning or not;
* ``CartesianLine._lazy`` (the planner's MoveL) = the public constructor with the planner's options: the same
  segment, and the same refusals of a bad target;
* the transition built with seg_a's context and cut (``q_internal``) = the public ``CartesianTransition``;
* ``_sigma`` = ``float(np.hypot(L, rot))``; ``_eval_shared`` = ``evaluate`` (and a subclass' own ``evaluate``);
  ``blend._report`` = ``BlendReport(...)``; the planner's cached target range = the range test it replaces.
"""
import numpy as np
import pytest

import pitom
from pitom.errors import MotionError, PathError
from pitom.path import CartesianArc, CartesianLine, blend_transition
from pitom.path import _compiled
from pitom.path import cartesian as cart
from pitom.path import curves
from pitom.path.blend import BlendReport, TransitionKind, _report
from pitom.path.cartesian import CartesianTransition
from pitom.robot.ik import rotation_exp

from path_stage_support import line_pair

pytestmark = pytest.mark.portable  # (BLAS products and libm's hypot compared within one environment: rerun in another)


@pytest.fixture(scope="module")
def puma():
    return pitom.load_robot("puma560")


def _bits(x):
    """Every bit of a float array (−0.0 ≠ +0.0, NaN payloads), as a comparable list."""
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64)).view(np.int64).ravel().tolist()


def _slerp_fields(o):
    return [_bits(x) for x in (o.r, o._K, o._KR0, o._K2R0)] + [_bits(o.angle)]


def test_slerp_memo_gives_the_floats_of_a_fresh_construction():
    """Random pairs, identical pairs (the non-turning lines), axis-aligned rotations with exact zeros of both signs:
    a Slerp built again from the same rotations (from the memo) = one built with the memo cleared, every bit, and its
    constant() / constant_block() too; the shared arrays cannot be written."""
    rng = np.random.default_rng(41)
    flips = np.diag([1.0, -1.0, -1.0])
    cases = []
    for k in range(40):
        R0 = rotation_exp(rng.uniform(-2.0, 2.0, 3))
        R1 = R0.copy() if k % 3 == 0 else rotation_exp(rng.uniform(-0.5, 0.5, 3)) @ R0
        cases.append((R0, R1))
    cases += [(flips, flips.copy()), (-np.eye(3) @ flips * -1.0, flips.copy()), (np.eye(3), rotation_exp([0.0, 0.0, 1.0]))]
    for R0, R1 in cases:
        curves._SLERP_MEMO.clear()
        fresh = curves.Slerp(R0.copy(), R1.copy())
        fresh_c = fresh.constant()
        fresh_b = fresh.constant_block() if fresh_c is not None else None
        again = curves.Slerp(R0.copy(), R1.copy())  # from the memo
        assert _slerp_fields(again) == _slerp_fields(fresh)
        c = again.constant()
        assert (c is None) == (fresh_c is None)
        if c is not None:
            assert [_bits(x) for x in c] == [_bits(x) for x in fresh_c]
            assert _bits(again.constant_block()) == _bits(fresh_b)
            # the general formulas of a construction without any memo
            R = fresh.rot1(0.0)
            assert [_bits(x) for x in c] == [_bits(R), _bits(fresh._K @ R), _bits(fresh._K @ (fresh._K @ R))]
        for a in (again.r, again._K, again._KR0, again._K2R0):
            with pytest.raises(ValueError):
                a[0] = 1.0
        # the memo against no memo at all: the formulas of Slerp.__init__ written out
        r = pitom.robot.ik.rotation_log(R1 @ R0.T)
        assert _bits(again.r) == _bits(r)


def test_slerp_memo_does_not_keep_a_refusal():
    R0 = np.eye(3)
    R1 = rotation_exp([np.pi - 1e-8, 0.0, 0.0])
    curves._SLERP_MEMO.clear()
    for _ in range(2):
        with pytest.raises(PathError, match="180°"):
            curves.Slerp(R0, R1)
    assert not curves._SLERP_MEMO


def test_part_segment_array_as_segment_array(puma):
    """The part's array copied from its whole's and rewritten (``_part_data``) = ``segment_array`` of the part's own
    laws, every bit: parts of lines and arcs, turning and not, parts of parts; and the part's evaluations = the
    general route's (``_compiled_data``)."""
    rng = np.random.default_rng(43)
    n = 0
    while n < 40:
        try:
            a, _ = line_pair(puma, rng, turn=bool(n % 2))
            if n % 4 == 3:
                via = 0.5 * (a.pose(0.0)[:3, 3] + a.pose(1.0)[:3, 3]) + rng.uniform(-0.01, 0.01, 3)
                a = CartesianArc(puma, a.pose(0.0), via, a.pose(1.0), a.q_start, lazy_check=True)
        except pitom.PitomError:
            continue
        n += 1
        s0, s1 = sorted(rng.uniform(0.0, 1.0, 2).tolist())
        for part in (a.sub(s0, s1), a.sub(s0, s1).sub(0.25, 0.75), a.sub(0.0, s1)):
            ctx = part._ctx
            plain = _compiled.segment_array(cart._POS_KINDS[type(part._pos)], _compiled.ORIENT_SLERP, part._branch,
                                            ctx.chain[2], ctx.opw, part._pos, part._orient)
            assert _bits(part._prm) == _bits(plain)
            ss = np.linspace(0.0, 1.0, 5)
            mine = part.evaluate(ss)
            part._prm = part._compiled_data()  # the general route's array and kernel arguments
            assert [_bits(x) for x in part.evaluate(ss)] == [_bits(x) for x in mine]


def test_planner_line_as_the_constructor(puma):
    """``CartesianLine._lazy`` with the planner's inputs (the previous line's end pose and end q) = the public
    constructor with the planner's options: grids, branch, segment array, memo and evaluations, every bit; a bad
    target raises the constructor's error with its message."""
    rng = np.random.default_rng(47)
    opts = cart.lazy_options("CartesianLine", 201)
    assert opts == cart._options("CartesianLine", {"check_points": 201, "lazy_check": True})
    n = 0
    while n < 30:
        try:
            a, b = line_pair(puma, rng, turn=bool(n % 2))
        except pitom.PitomError:
            continue
        n += 1
        X_from = a._poses(np.array([1.0]))[0]
        X_to = b.pose(1.0)
        q_from = a.q_end
        try:
            ref = CartesianLine(puma, X_from, X_to, q_from, check_points=201, lazy_check=True)
        except pitom.PitomError as exc:
            with pytest.raises(type(exc)) as got:
                CartesianLine._lazy(puma, X_from, X_to, q_from, opts)
            assert str(got.value) == str(exc)
            continue
        mine = CartesianLine._lazy(puma, X_from, X_to, q_from, opts)
        assert cart._pose_ok(X_from)  # (the internal start pose passes the test the shortcut skips)
        for x, y in ((mine._grid_s, ref._grid_s), (mine._grid_q, ref._grid_q), (mine._prm, ref._prm)):
            assert _bits(x) == _bits(y)
        assert mine._branch == ref._branch and mine._opts == ref._opts and mine.length == ref.length
        assert sorted(mine._memo) == sorted(ref._memo)
        for k in mine._memo:
            assert [_bits(x) for x in mine._memo[k]] == [_bits(x) for x in ref._memo[k]]
        ss = np.linspace(0.0, 1.0, 7)
        assert [_bits(x) for x in mine.evaluate(ss)] == [_bits(x) for x in ref.evaluate(ss)]
        X_from[0, 3] += 1.0  # the segment keeps its own copy of the start pose
        assert _bits(mine.pose(0.0)) == _bits(ref.pose(0.0))
    X = a.pose(1.0)
    bad = [X * np.array([[1.001], [1.0], [1.0], [1.0]]), np.full((4, 4), np.nan), X[:3], "pose"]
    for target in bad:
        with pytest.raises(PathError) as want:
            CartesianLine(puma, a.pose(0.0), target, a.q_start, check_points=201, lazy_check=True)
        with pytest.raises(PathError) as got:
            CartesianLine._lazy(puma, a.pose(0.0), target, a.q_start, opts)
        assert str(got.value) == str(want.value)


@pytest.mark.parametrize("turn", [False, True])
def test_transition_from_seg_a_context_as_the_constructor(puma, turn):
    """The transition built with seg_a's context and its cut q (``q_internal``) = ``CartesianTransition`` built by its
    public constructor from the same laws, every bit (arcs and Béziers, turning or not)."""
    rng = np.random.default_rng(53 + turn)
    n = 0
    while n < 20:
        try:
            a, b = line_pair(puma, rng, turn)
            if n % 3 == 2:
                via = 0.5 * (a.pose(0.0)[:3, 3] + a.pose(1.0)[:3, 3]) + rng.uniform(-0.01, 0.01, 3)
                a = CartesianArc(puma, a.pose(0.0), via, a.pose(1.0), a.q_start, lazy_check=True)
                b = CartesianLine(puma, a.pose(1.0), b.pose(1.0), a.q_end, lazy_check=True)
            trans, rep = blend_transition(a, b, float(rng.uniform(0.002, 0.03)), robot=puma)
        except pitom.PitomError:
            continue
        n += 1
        q_a = a.evaluate(rep.s_cut_a)[0]
        ref = CartesianTransition(puma, trans._pos, trans._orient, q_a, lazy_check=True)
        for x, y in ((trans._grid_s, ref._grid_s), (trans._grid_q, ref._grid_q), (trans._prm, ref._prm)):
            assert _bits(x) == _bits(y)
        ss = np.linspace(0.0, 1.0, 7)
        assert [_bits(x) for x in trans.evaluate(ss)] == [_bits(x) for x in ref.evaluate(ss)]
        assert rep.kind in (TransitionKind.ARC, TransitionKind.CARTESIAN_BEZIER)


def test_sigma_as_hypot():
    rng = np.random.default_rng(59)
    xs = np.concatenate([10.0 ** rng.uniform(-320, 308, 200), [0.0, -0.0, 5e-324, np.inf, -np.inf, np.nan, -3.5]])
    for x in xs.tolist():
        for rot in (0.0, -0.0):
            assert _bits(cart._sigma(x, rot)) == _bits(float(np.hypot(x, rot)))
        rot = float(rng.uniform(-1.0, 1.0))
        assert _bits(cart._sigma(x, rot)) == _bits(float(np.hypot(x, rot)))


class _Doubled(CartesianLine):
    """A subclass with its own evaluate (the kernel must not bypass it)."""

    def evaluate(self, s):
        q, dq, ddq = super().evaluate(s)
        return q * 2.0, dq, ddq


def test_eval_shared_as_evaluate(puma):
    rng = np.random.default_rng(61)
    a, b = line_pair(puma, rng)
    for s in (0.0, 1.0, 0.37, 0.37, 0.9):
        want = a.evaluate(s)
        got = a._eval_shared(s)
        assert [_bits(x) for x in got] == [_bits(x) for x in want]
        assert got is a._memo[s]  # (the memo's arrays: no copy)
    assert _bits(a.q_end) == _bits(a.evaluate(1.0)[0]) and a.q_end is not a._memo[1.0][0]
    d = _Doubled(puma, a.pose(0.0), a.pose(1.0), a.q_start, lazy_check=True)
    assert _bits(d._eval_shared(0.5)[0]) == _bits(d.evaluate(0.5)[0])
    assert _bits(d._eval_shared(0.5)[0]) == _bits(2.0 * a.evaluate(0.5)[0])


def test_report_as_the_dataclass():
    values = (0.02, 0.01, True, "seg_a (chord 0.02 m)", "m", 0.75, 0.25, TransitionKind.ARC, 1.25, 0.8)
    rep, ref = _report(*values), BlendReport(*values)
    assert rep == ref and repr(rep) == repr(ref) and hash(rep) == hash(ref)
    with pytest.raises(AttributeError):
        rep.radius_used = 1.0


def test_planner_target_range_as_the_range_test(puma):
    """The planner's target-range test with the limits' floats kept: the same acceptances and messages as the
    test on the limits' arrays."""
    from pitom.motion.planner import MotionPlanner

    q0 = np.array(puma.configurations["qn"])
    planner = MotionPlanner(puma, q0)
    lo, hi = puma.limits.q_min, puma.limits.q_max
    rng = np.random.default_rng(67)
    for _ in range(200):
        q = rng.uniform(lo - 0.2, hi + 0.2)
        j = int(rng.integers(6))
        q[j] = rng.choice([lo[j] - 1e-12, hi[j] + 1e-12, lo[j] - 2e-12, hi[j] + 2e-12, q[j]])
        out = np.flatnonzero((q < lo - 1e-12) | (q > hi + 1e-12))
        if out.size:
            j = int(out[0])
            with pytest.raises(MotionError, match=f"joint {j + 1} = "):
                planner._check_target_range(q, "move 1 (x)")
        else:
            planner._check_target_range(q, "move 1 (x)")


def test_superposed_end_rotations_in_one_call_as_two(puma):
    """``Superposed.end_rotations`` with both ends in one (2, 3) ``rotation_exp`` and one (2, 3, 3) @ (3, 3) product =
    the two (1, 3) calls it replaced and ``eval`` at 0 and 1, every bit: random, tiny (the series branch below 1e-8),
    zero and large rotation vectors."""
    from pitom.path.curves import Superposed

    rng = np.random.default_rng(71)
    scales = [0.0, 1e-12, 3e-9, 2e-8, 1e-4, 0.05, 0.7, 2.0]
    for k in range(80):
        R_w = rotation_exp(rng.uniform(-2.0, 2.0, 3))
        r_a = rng.normal(size=3) * scales[k % len(scales)]
        r_b = rng.normal(size=3) * scales[(k // len(scales)) % len(scales)]
        s_a, m_a, s_b, m_b = rng.uniform(0.5, 0.99), rng.uniform(0.01, 1.0), rng.uniform(0.01, 0.5), rng.uniform(0.01, 1.0)
        S = Superposed(R_w, r_a, r_b, s_a, m_a, s_b, m_b)
        R0, R1 = S.end_rotations()
        C0 = rotation_exp((S.ha[0] - 1.0) * S.r_a[None, :])  # the two calls of the route replaced
        A1 = rotation_exp(S.hb[2] * S.r_b[None, :])
        assert _bits(R0) == _bits((C0 @ S.R_w)[0]) and _bits(R1) == _bits((A1 @ S.R_w)[0])
        assert _bits(R0) == _bits(S.eval(np.array([0.0]))[0][0]) and _bits(R1) == _bits(S.eval(np.array([1.0]))[0][0])
