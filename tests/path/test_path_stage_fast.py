"""The online path stage's shortcuts (task pathc) decide and compute as the general routes they bypass.

* ``check_grid``'s ``fails`` bits = the Python reductions the construction check made on the kernel's outputs
  (``margins.min() >= singular_tol``, ``resid.max() <= 1e-9``, the joint range), NaN included;
* ``blend_transition``'s Cartesian route (two Cartesian segments, a float radius) = the general route (an integer
  radius takes it, as does a subclass): the same transition, report, floats and errors;
* a part's grid from ``sub`` in floats = the numpy expression it replaced;
* a one-point ``_poses`` = the array expression (the end pose an arrival starts from);
* ``_pose_arg``'s float fast route = the general check, and refuses what it refuses with its message.
"""
import numpy as np
import pytest

import pitom
from pitom.errors import PathError
from pitom.path import CartesianArc, CartesianLine, blend_transition
from pitom.path import _compiled
from pitom.path import cartesian as cart

from path_stage_support import line_pair


@pytest.fixture(scope="module")
def puma():
    return pitom.load_robot("puma560")


def test_check_grid_fails_bits_are_the_python_reductions(puma):
    """The kernel's verdicts on its own outputs against the reductions on the same outputs, over random segments
    with thresholds and bounds drawn around the actual values (so that each test passes and fails), NaN bounds too."""
    rng = np.random.default_rng(5)
    seen = set()
    n = 0
    while n < 60:
        try:
            a, _ = line_pair(puma, rng, turn=bool(n % 2))
        except pitom.PitomError:
            continue
        n += 1
        parent, geom, prm = a._kargs
        q0 = np.array(a._grid_q[0])
        _, _, _, _, qs, margins, resid, _, _, _ = _compiled.check_grid(
            cart._LAZY_GRID, parent, geom, prm, _compiled.NO_GEO, q0, 1e-6, False, 0.0, np.full(6, -np.inf),
            np.full(6, np.inf), cart._NO_ENDS)
        for _ in range(6):
            tol = float(rng.choice([margins.min(), np.nextafter(margins.min(), 1.0), rng.uniform(0.0, 1.0)]))
            lo = qs.min(axis=0) - rng.choice([0.0, 1e-3, -1e-3], 6)
            hi = qs.max(axis=0) + rng.choice([0.0, 1e-3, -1e-3], 6)
            if rng.uniform() < 0.2:
                lo[rng.integers(6)] = np.nan
            code, _, _, _, qs2, margins2, resid2, fails, ecode, out = _compiled.check_grid(
                cart._LAZY_GRID, parent, geom, prm, _compiled.NO_GEO, q0, 1e-6, False, tol, lo, hi, cart._ENDS)
            assert code == 0 and np.array_equal(qs2, qs) and np.array_equal(margins2, margins)
            expect = ((0 if margins2.min() >= tol else 1) | (0 if resid2.max() <= _compiled.VERIFY_TOL else 2)
                      | (0 if (qs2.min(axis=0) >= lo).all() and (qs2.max(axis=0) <= hi).all() else 4))
            assert fails == expect
            assert (ecode == -1) == (fails != 0) and out.shape == (3, 2, 6)  # the ends: only after a clean check
            seen.add(fails)
    assert {0, 1, 4, 5} <= seen  # both outcomes of the margin and the range test were exercised


def _same(x, y):
    assert repr(x) == repr(y)


def _record(trans, rep):
    q, dq, ddq = trans.evaluate(np.linspace(0.0, 1.0, 7))
    return (repr(rep), q.tolist(), dq.tolist(), ddq.tolist(), trans._grid_q.tolist(), trans.length)


@pytest.mark.parametrize("turn", [False, True])
def test_cartesian_blend_route_equals_the_general_route(puma, turn, monkeypatch):
    """Lines and arcs, with and without rotation: the fast route's transition and report bit for bit those of the
    general route (forced by giving the radius as a numpy float, which the fast route does not take)."""
    import pitom.path.blend as bl

    rng = np.random.default_rng(17 + turn)
    n = 0
    while n < 25:
        try:
            a, b = line_pair(puma, rng, turn)
            if n % 3 == 2:  # an arc into a line: the Bézier transition
                via = 0.5 * (a.pose(0.0)[:3, 3] + a.pose(1.0)[:3, 3]) + rng.uniform(-0.01, 0.01, 3)
                a = CartesianArc(puma, a.pose(0.0), via, a.pose(1.0), a.q_start, lazy_check=True)
                b = CartesianLine(puma, a.pose(1.0), b.pose(1.0), a.q_end, lazy_check=True)
            rho = float(rng.uniform(0.002, 0.05))
            fast = blend_transition(a, b, rho, robot=puma, joint_cut="fraction")
        except pitom.PitomError:
            continue
        n += 1
        for seg in (a, b):
            seg._memo.clear()
        slow = blend_transition(a, b, np.float64(rho), robot=puma, joint_cut="fraction")
        assert type(slow[0]) is type(fast[0])
        _same(_record(*fast), _record(*slow))


def test_cartesian_blend_route_errors_as_the_general_route(puma):
    """The refusals of the fast route (radius, meeting configuration, too small a radius) carry the general route's
    messages."""
    rng = np.random.default_rng(3)
    a, b = line_pair(puma, rng, turn=False)
    d_pose = b.pose(0.0)
    d_pose[:3, 3] += 1e-6  # seg_b starts 1 µm off seg_a's end: its first knot's IK is 2.5e-6 rad away
    d = CartesianLine(puma, d_pose, b.pose(1.0), b.q_start, lazy_check=True, start_tol=1.0)
    cases = [(a, b, np.nan), (a, b, -1.0), (a, b, np.inf), (a, d, 0.01), (a, b, 1e-7)]
    for x, y, rho in cases:
        with pytest.raises(PathError) as fast:
            blend_transition(x, y, float(rho), robot=puma)
        with pytest.raises(PathError) as slow:
            blend_transition(x, y, np.float64(rho), robot=puma)
        assert str(fast.value) == str(slow.value)


def test_part_grid_and_one_point_poses_as_the_array_expressions(puma):
    rng = np.random.default_rng(9)
    n = 0
    while n < 40:
        try:
            a, _ = line_pair(puma, rng, turn=bool(n % 2))
        except pitom.PitomError:
            continue
        n += 1
        s0, s1 = sorted(rng.uniform(0.0, 1.0, 2).tolist())
        part = a.sub(s0, s1)
        gs, gl = a._grid_s, a._grid_list
        inner = slice(np.searchsorted(gs, s0, side="right"), np.searchsorted(gs, s1, side="left"))
        expect = np.concatenate(((0.0,), (gs[inner] - s0) / (s1 - s0), (1.0,)))
        assert np.array_equal(part._grid_s, expect) and part._grid_list == expect.tolist()
        q0, q1 = a.evaluate(s0)[0], a.evaluate(s1)[0]
        assert np.array_equal(part._grid_q, np.concatenate((q0[None], a._grid_q[inner], q1[None])))
        for s in (0.0, 1.0, s0):
            one = a._poses(np.array([s]))[0]
            two = a._poses(np.array([s, 0.5]))[0]
            assert np.array_equal(one, two)


def test_pose_arg_fast_route_as_the_general_check(puma):
    X = puma.fk(np.array(puma.configurations["qn"]))
    out = cart._pose_arg(puma, X, "CartesianLine X1")
    assert out is not X and np.array_equal(out, X)
    bad = X.copy()
    bad[:3, :3] *= 1.001  # not orthonormal
    with pytest.raises(PathError, match="not a proper rotation"):
        cart._pose_arg(puma, bad, "CartesianLine X1")
    nan = X.copy()
    nan[0, 3] = np.nan
    with pytest.raises(PathError, match="non-finite"):
        cart._pose_arg(puma, nan, "CartesianLine X1")
    row = X.copy()
    row[3, 0] = 1e-6
    with pytest.raises(PathError, match="last row"):
        cart._pose_arg(puma, row, "CartesianLine X1")
    with pytest.raises(PathError, match="robot must be a pitom Robot"):
        cart._pose_arg("puma", X, "CartesianLine X1")


def test_lazy_construction_memoizes_its_ends_as_evaluate_computes_them(puma):
    """A lazy construction's kernel call evaluates s = 0 and 1 on its new grid: the memo it leaves equals the
    evaluation of the same segment with the memo cleared (the compiled evaluate), bit for bit — lines, arcs and the
    L–L and Bézier transitions, with and without rotation; an eager construction memoizes nothing."""
    rng = np.random.default_rng(23)
    n = 0
    while n < 30:
        try:
            a, b = line_pair(puma, rng, turn=bool(n % 2))
            if n % 3 == 2:
                via = 0.5 * (a.pose(0.0)[:3, 3] + a.pose(1.0)[:3, 3]) + rng.uniform(-0.01, 0.01, 3)
                a = CartesianArc(puma, a.pose(0.0), via, a.pose(1.0), a.q_start, lazy_check=True)
                b = CartesianLine(puma, a.pose(1.0), b.pose(1.0), a.q_end, lazy_check=True)
            trans, _ = blend_transition(a, b, float(rng.uniform(0.002, 0.03)), robot=puma)
        except pitom.PitomError:
            continue
        n += 1
        for seg in (a, trans):
            if seg._given:
                continue
            memo = {k: tuple(x.copy() for x in v) for k, v in seg._memo.items() if k in (0.0, 1.0)}
            assert set(memo) == {0.0, 1.0}
            seg._memo.clear()
            for sv in (0.0, 1.0):
                fresh = seg._compiled_eval(np.array((sv,)), True)
                assert all(np.array_equal(x, y) for x, y in zip(memo[sv], fresh))
    eager = CartesianLine(puma, a.pose(0.0), a.pose(1.0), a.q_start)
    assert not eager._memo


def test_parts_of_a_slerp_that_does_not_turn_as_the_general_formulas(puma):
    """A part of a non-turning Slerp (angle exactly 0: benchmark 1's lines) takes the whole's constant rotation and
    its products (Slerp.constant) — bit for bit the part's own rot1 and matmuls; a one-point pose and the segment array
    from the robot's template equal the general expressions too."""
    from pitom.path.curves import Slerp

    rng = np.random.default_rng(31)
    n = 0
    while n < 30:
        try:
            a, _ = line_pair(puma, rng, turn=False)
        except pitom.PitomError:
            continue
        n += 1
        o = a._orient
        assert type(o) is Slerp and o.angle == 0.0
        s0, s1 = sorted(rng.uniform(0.0, 1.0, 2).tolist())
        part = cart._orient_part(o, s0, s1)
        R0, R1 = o.rot1(s0), o.rot1(s1)
        for x, y in ((part.R0, R0), (part.R1, R1), (part._KR0, o._K @ R0), (part._K2R0, o._K @ (o._K @ R0))):
            assert repr(x.tolist()) == repr(y.tolist())
        assert part.angle == 0.0 and np.array_equal(part.r, o.r * (s1 - s0))
        X = a._poses(np.array([1.0]))[0]
        assert repr(X.tolist()) == repr(a._poses(np.array([1.0, 0.5]))[0].tolist())
        ctx = a._ctx
        pos_kind = cart._POS_KINDS[type(a._pos)]
        plain = _compiled.segment_array(pos_kind, _compiled.ORIENT_SLERP, a._branch, ctx.chain[2], ctx.opw, a._pos, o)
        assert np.array_equal(a._prm, plain)
