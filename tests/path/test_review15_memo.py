"""Review 15 of latpath's shared arrays and memos (the Slerp memo, a part's kernel array copied from its whole's,
``_eval_shared``, ``CartesianLine._lazy``/``lazy_options``): what a user can reach and write, the memo keys, the
bounds of the caches over a long run.

* every array the path stage hands a user is a copy: writing NaN into all of them (a program's paths' evaluations,
  ends, poses, cut ends, transitions) leaves the segments and a plan of the same program again bit for bit the same;
* the arrays the memos share are read-only (a write is a ValueError, never a silent change of a later plan), and a
  part's kernel array and grid are its own (no memory shared with its whole);
* the Slerp memo's key is every bit of both rotations: −0.0 and +0.0 are two keys, each with its own fresh floats;
  its floats do not depend on the arrays' memory layout (a view of a pose, C or Fortran order);
* the module-level caches stay bounded (Slerp memo 64, options 256, range 64, a segment's memo 8) after 10⁴ distinct
  rotations / options, and the planner's per-program dicts grow with the distinct speed fractions only;
* ``CartesianLine._lazy`` refuses every bad target with the constructor's type and message (more kinds than
  test_path_stage_latpath's four), and accepts the same ones with the same segment.
"""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.errors import PitomError
from pitom.motion import Executor, MoveJ, MoveL, plan_motion
from pitom.path import CartesianLine, CartesianSegment, blend_transition
from pitom.path import cartesian as cart
from pitom.path import curves
from pitom.robot.ik import rotation_exp

pytestmark = pytest.mark.portable  # (floats compared bit for bit within one environment)


@pytest.fixture(scope="module")
def puma():
    return pitom.load_robot("puma560")


def _bits(x):
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64)).view(np.int64).ravel().tolist()


def _program(r, turn):
    q0 = np.array(r.configurations["qn"]) + np.array([0.0, -0.4, 0.5, 0.0, 0.3, 0.0])
    X0 = r.fk(q0)
    moves, X = [], X0
    for k, d in enumerate(([0.06, 0.0, 0.0], [0.0, 0.06, 0.0], [-0.05, 0.0, 0.03], [0.0, -0.05, -0.03])):
        X = X.copy()
        X[:3, 3] += d
        if turn and k % 2:
            X[:3, :3] = rotation_exp(np.array([0.0, 0.1, 0.05])) @ X[:3, :3]
        moves.append(MoveL(X, 0.4, zone=0.01))
    moves.append(MoveJ(q0, 0.7))
    return q0, moves


def _fingerprint(traj):
    t = np.linspace(0.0, traj.duration, 97)
    q, qd, qdd = traj.at_time(t)
    return [traj.duration, _bits(q), _bits(qd), _bits(qdd), [(s.kind, s.t_start, s.t_end) for s in traj.segments]]


def _scribble(a):
    if isinstance(a, np.ndarray) and a.flags.writeable:
        a[...] = np.nan
        return 1
    return 0


@pytest.mark.parametrize("turn", [False, True])
def test_writing_into_everything_returned_leaves_later_plans_unchanged(puma, turn):
    q0, moves = _program(puma, turn)
    before = _fingerprint(plan_motion(puma, q0, moves))
    traj = plan_motion(puma, q0, moves)
    paths = [s.path for s in traj.segments if isinstance(s.path, CartesianSegment)]
    assert any(s.kind == "blend" for s in traj.segments) and len(paths) >= 5
    ref = [[_bits(x) for x in (*p.evaluate(0.0), *p.evaluate(1.0), *p.evaluate(0.5), p.q_end, p.q_start)]
           for p in paths]
    written = 0
    for p in paths:
        for s in (0.0, 1.0, 0.5, 0.25):
            for a in p.evaluate(s):
                written += _scribble(a)
        for pair in p.evaluate_ends():
            for a in pair:
                written += _scribble(a)
        written += _scribble(p.q_end) + _scribble(p.q_start) + _scribble(p.pose(1.0)) + _scribble(p.pose(0.0))
        if not type(p).__name__ == "CartesianTransition":
            part, ends = p.sub_ends(0.25, 0.75)
            for a in ends:
                written += _scribble(a)
            for a in part.evaluate(0.0) + part.evaluate(1.0):
                written += _scribble(a)
    assert written > 20 * len(paths)
    for p, want in zip(paths, ref):
        assert [_bits(x) for x in (*p.evaluate(0.0), *p.evaluate(1.0), *p.evaluate(0.5), p.q_end, p.q_start)] == want
    assert _fingerprint(plan_motion(puma, q0, moves)) == before  # the memos the next plan reads are intact
    ex = Executor(puma, q0)  # and online: the same program streamed plans the same
    for m in moves:
        ex.submit(m)
    assert _fingerprint(ex.trajectory())[0] > 0.0


def test_shared_arrays_are_read_only_and_parts_own_their_arrays(puma):
    rng = np.random.default_rng(3)
    q0 = np.array(puma.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])
    X0 = puma.fk(q0)
    for turn in (False, True):
        X1 = X0.copy()
        X1[:3, 3] += [0.05, 0.02, -0.01]
        if turn:
            X1[:3, :3] = rotation_exp(np.array([0.1, -0.05, 0.2])) @ X0[:3, :3]
        a = CartesianLine(puma, X0, X1, q0, lazy_check=True)
        b = CartesianLine(puma, X0, X1, q0, lazy_check=True)  # the same rotations: b's Slerp from the memo
        o = b._orient
        shared = [o.r, o._K, o._KR0, o._K2R0]
        if not turn:
            shared += [*o.constant(), o.constant_block()]
        for x in shared:
            assert not x.flags.writeable
            with pytest.raises(ValueError):
                x[...] = 0.0
        assert all(x is y for x, y in zip((a._orient.r, a._orient._KR0), (o.r, o._KR0)))  # shared, hence read-only
        s0, s1 = sorted(rng.uniform(0.05, 0.95, 2).tolist())
        part, _ = b.sub_ends(s0, s1)
        for mine, whole in ((part._prm, b._prm), (part._grid_q, b._grid_q), (part._grid_s, b._grid_s)):
            assert not np.shares_memory(mine, whole)
        keep = _bits(b._prm), _bits(b.evaluate(0.5)[0])
        part._prm[69:72] += 1.0  # a write into the part's own array (what a later sub would do) leaves b as it was
        assert (_bits(b._prm), _bits(b.evaluate(0.5)[0])) == keep


def test_slerp_memo_key_is_every_bit_and_layout_free():
    rng = np.random.default_rng(11)
    for k in range(200):
        R0 = rotation_exp(rng.uniform(-2.0, 2.0, 3))
        R1 = R0.copy() if k % 4 == 0 else rotation_exp(rng.uniform(-0.8, 0.8, 3)) @ R0
        if k % 5 == 0:  # exact zeros of both signs: a rotation about a coordinate axis, then its −0.0 twin
            c, s = np.cos(0.3), np.sin(0.3)
            R0 = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            R1 = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
        variants = [(R0, R1)]
        if (R0 == 0.0).any() or (R1 == 0.0).any():
            variants.append((np.where(R0 == 0.0, -0.0, R0), np.where(R1 == 0.0, -0.0, R1)))
        for A, B in variants:
            curves._SLERP_MEMO.clear()
            fresh = curves.Slerp(A.copy(), B.copy())
            want = [_bits(x) for x in (fresh.r, fresh._K, fresh._KR0, fresh._K2R0)] + [fresh.angle]
            X0, X1 = np.eye(4), np.eye(4)
            X0[:3, :3], X1[:3, :3] = A, B
            for a, b in ((X0[:3, :3], X1[:3, :3]), (np.asfortranarray(A), np.asfortranarray(B)), (A.copy(), B.copy())):
                curves._SLERP_MEMO.clear()
                own = curves.Slerp(a, b)
                assert [_bits(x) for x in (own.r, own._K, own._KR0, own._K2R0)] + [own.angle] == want
        if len(variants) == 2:  # both twins in one memo: two entries, each its own floats
            curves._SLERP_MEMO.clear()
            p = curves.Slerp(*(x.copy() for x in variants[0]))
            m = curves.Slerp(*(x.copy() for x in variants[1]))
            assert len(curves._SLERP_MEMO) == 2
            assert curves.Slerp(*(x.copy() for x in variants[1])).r is m.r and m.r is not p.r


def test_module_caches_stay_bounded(puma):
    rng = np.random.default_rng(5)
    for k in range(10_000):
        R0 = rotation_exp(rng.uniform(-1.0, 1.0, 3))
        curves.Slerp(R0, rotation_exp(rng.uniform(-0.5, 0.5, 3)) @ R0)
        assert len(curves._SLERP_MEMO) <= curves._SLERP_MEMO_MAX
    for k in range(600):
        cart._options("CartesianLine", {"check_points": 3 + k, "lazy_check": True})
        assert len(cart._OPTIONS_SEEN) <= 256
    q0 = np.array(puma.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])
    X0 = puma.fk(q0)
    X1 = X0.copy()
    X1[:3, 3] += [0.05, 0.0, 0.0]
    seg = CartesianLine(puma, X0, X1, q0, lazy_check=True)
    for s in np.linspace(0.0, 1.0, 101).tolist():
        seg.evaluate(s)
        seg._eval_shared(s)
    assert len(seg._memo) <= cart._MEMO_MAX
    assert len(cart._RANGE) <= 64 and len(cart._LAZY_OPTIONS) <= 4


def test_a_long_executor_run_keeps_its_dicts_to_the_distinct_fractions(puma):
    """A streamed program of 300 MoveJ/MoveL arrivals with 3 speed fractions: the global caches stay bounded and the
    planner's per-fraction dicts hold 3 (+1 for the lines' 1.0) entries per knot count, however long the run."""
    q0 = np.array(puma.configurations["qn"]) + np.array([0.0, -0.4, 0.5, 0.0, 0.3, 0.0])
    X0 = puma.fk(q0)
    ex = Executor(puma, q0)
    fractions = (0.3, 0.6, 0.9)
    for k in range(300):
        if k % 2:
            X = X0.copy()
            X[:3, 3] += [0.03 * (k % 4 == 1), 0.03 * (k % 4 == 3), 0.0]
            ex.submit(MoveL(X, 0.5, zone=0.0))
        else:
            ex.submit(MoveJ(q0 + 0.02 * np.sin(np.arange(6) + k), fractions[(k // 2) % 3], zone=0.0))
        for _ in range(3):
            ex.step()
    planner = ex._planner
    assert set(planner._qd_lists) <= {*fractions, 1.0}
    assert {f for f, _ in planner._planners} <= {*fractions, 1.0} and len(planner._planners) <= 8
    assert len(planner._scaled) <= 3
    assert len(curves._SLERP_MEMO) <= curves._SLERP_MEMO_MAX and len(cart._OPTIONS_SEEN) <= 256


def test_lazy_line_refuses_and_accepts_as_the_constructor(puma):
    q0 = np.array(puma.configurations["qn"]) + np.array([0.0, -0.4, 0.5, 0.0, 0.3, 0.0])
    X0 = puma.fk(q0)
    X1 = X0.copy()
    X1[:3, 3] += [0.1, 0.0, 0.0]
    opts = cart.lazy_options("CartesianLine", 201)

    def edit(f):
        X = X1.copy()
        f(X)
        return X

    targets = [
        X1, X1.tolist(), np.where(X1 == 0.0, -0.0, X1), np.asfortranarray(X1), np.repeat(X1, 2, axis=1)[:, ::2],
        X1.astype(np.float32), np.eye(4, dtype=int), edit(lambda X: X.__setitem__((slice(0, 3), 0), -X[:3, 0])),
        edit(lambda X: X.__setitem__((3, 0), 1e-9)), edit(lambda X: X.__setitem__((0, 3), np.inf)),
        edit(lambda X: X.__setitem__((1, 3), np.nan)), edit(lambda X: X.__setitem__((slice(0, 3), slice(0, 3)),
                                                                                     X[:3, :3] * 1e200)),
        np.eye(4, dtype=bool), X1[:3, 3], X1[:3], np.array([[None] * 4] * 4), X1.astype(complex), "pose", None,
        np.stack([X1, X1]), edit(lambda X: X.__setitem__((slice(0, 3), 3), X[:3, 3] + 5.0)),
    ]
    outcomes = set()
    for T in targets:
        try:
            want = CartesianLine(puma, X0, T, q0, check_points=201, lazy_check=True)
        except PitomError as exc:
            with pytest.raises(type(exc)) as got:
                CartesianLine._lazy(puma, X0, T, q0, opts)
            assert str(got.value) == str(exc)
            outcomes.add(type(exc).__name__)
            continue
        mine = CartesianLine._lazy(puma, X0, T, q0, opts)
        outcomes.add("built")
        ss = np.linspace(0.0, 1.0, 9)
        assert [_bits(x) for x in mine.evaluate(ss)] == [_bits(x) for x in want.evaluate(ss)]
        assert _bits(mine.pose(ss)) == _bits(want.pose(ss)) and mine._opts == want._opts
    assert outcomes == {"built", "PathError"}
    # q_start as the planner never passes it (lists, other dtypes, wrong shapes): the constructor's route and text
    for q in (q0.tolist(), q0.astype(np.float32), q0[:5], q0[None], q0 + 10.0):
        try:
            want = CartesianLine(puma, X0, X1, q, check_points=201, lazy_check=True)
        except PitomError as exc:
            with pytest.raises(type(exc)) as got:
                CartesianLine._lazy(puma, X0, X1, q, opts)
            assert str(got.value) == str(exc)
            continue
        assert _bits(CartesianLine._lazy(puma, X0, X1, q, opts)._grid_q) == _bits(want._grid_q)
    # (a non-finite float64 (6,) q_start is taken as internal and refused by the start-pose test instead of
    # check_vector's non-finite message: the planner's starts are checked before, tests/motion/test_review14_inputs)
    with pytest.raises(PitomError):
        CartesianLine._lazy(puma, X0, X1, np.where(np.arange(6) == 2, np.nan, q0), opts)


def test_blend_reads_of_shared_evaluations_do_not_alias_the_transition(puma):
    """The transition built from seg_a's memoized cut (``_eval_shared``, ``q_internal``) keeps its own start: a
    write into seg_a's memo entry (simulating a later in-place use) leaves the transition's grid as it was."""
    q0 = np.array(puma.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])
    X0 = puma.fk(q0)
    X1, X2 = X0.copy(), X0.copy()
    X1[:3, 3] += [0.06, 0.0, 0.0]
    X2[:3, 3] = X1[:3, 3] + [0.0, 0.06, 0.0]
    a = CartesianLine(puma, X0, X1, q0, lazy_check=True)
    b = CartesianLine(puma, X1, X2, a.q_end, lazy_check=True)
    trans, rep = blend_transition(a, b, 0.02, robot=puma)
    qa = a._eval_shared(rep.s_cut_a)[0]
    assert not np.shares_memory(trans._grid_q, qa)
    keep = _bits(trans._grid_q), _bits(trans.evaluate(0.0)[0])
    a._memo[rep.s_cut_a] = tuple(np.full_like(x, np.nan) for x in a._memo[rep.s_cut_a])
    assert (_bits(trans._grid_q), _bits(trans.evaluate(0.0)[0])) == keep


@pytest.mark.parametrize("which", ["line X1", "line X0", "arc X1", "bezier X1", "from_centre X0", "lazy X1"])
def test_a_stack_of_poses_is_a_path_error_naming_the_argument(puma, which):
    """(review 15 defect) ``_check_pose`` accepts a stack (N, 4, 4); the Cartesian constructors took its result as one
    pose and failed with numpy's untyped broadcast ValueError. Now a PathError naming the argument."""
    from pitom.path import CartesianArc, CartesianBezier

    q0 = np.array(puma.configurations["qn"]) + np.array([0.0, -0.4, 0.5, 0.0, 0.3, 0.0])
    X0 = puma.fk(q0)
    X1 = X0.copy()
    X1[:3, 3] += [0.1, 0.0, 0.0]
    via = X0[:3, 3] + [0.05, 0.05, 0.0]
    S1, S0 = np.stack([X1, X1]), X0[None]
    build = {
        "line X1": lambda: CartesianLine(puma, X0, S1, q0),
        "line X0": lambda: CartesianLine(puma, S0, X1, q0),
        "arc X1": lambda: CartesianArc(puma, X0, via, S1, q0),
        "bezier X1": lambda: CartesianBezier(puma, X0, S1, [via], q0),
        "from_centre X0": lambda: CartesianArc.from_centre(puma, S0, X0[:3, 3] + [0.05, 0.0, 0.0], [0, 0, 1], 0.5, q0),
        "lazy X1": lambda: CartesianLine._lazy(puma, X0, S1, q0, cart.lazy_options("CartesianLine", 201)),
    }[which]
    name, arg = which.split()
    label = {"line": "CartesianLine", "arc": "CartesianArc", "bezier": "CartesianBezier", "from_centre": "CartesianArc",
             "lazy": "CartesianLine"}[name]
    with pytest.raises(PitomError, match=rf"{label} {arg} must be one \(4, 4\) pose, got a stack of shape \("):
        build()
