"""lat5's shortcuts of an arrival against the routes they replace, every bit (issue 11, docs/motion.md 8):

* ``speed_handover_floats`` (the junction chain's (5.32) factor from the float lists a piece keeps) against
  ``speed_handover_at`` — the ratio bit for bit, the same errors and messages, on random, scaled, subnormal, NaN,
  zero-tangent, mismatched and non-meeting inputs;
* ``_Piece.floats`` (what ``_prepare`` keeps) against the piece's arrays, and the KLC from them;
* the transition piece's ends (the memo's arrays, ``_eval_shared``) against ``evaluate``;
* ``_event`` against the frozen ``MotionEvent``.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

import pitom.motion.planner as mp
from pitom.errors import PathError
from pitom.motion.trajectory import MotionEvent, _event
from pitom.path.blend import _DIR_TOL, _JOINT_TOL, speed_handover_at, speed_handover_floats

from motion_support import cartesian_program, robot

pytestmark = pytest.mark.portable  # (floats compared within one environment: rerun in another)


def _bits(x):
    return struct.pack("<d", x)


def _outcome(f, *args):
    try:
        return "ok", _bits(f(*args))
    except (PathError, ValueError) as exc:
        return type(exc).__name__, str(exc)


def _cases(rng):
    """(qa, da, qb, db) arrays: meeting ends with parallel tangents (the planner's case), at many scales, and the
    ways a junction can be wrong."""
    for _ in range(300):
        n = int(rng.integers(1, 8))
        qa = rng.normal(size=n) * 10.0 ** rng.uniform(-3, 1)
        da = rng.normal(size=n) * 10.0 ** rng.uniform(-6, 3)
        k = 10.0 ** rng.uniform(-3, 3)
        qb = qa + rng.normal(size=n) * 10.0 ** rng.choice([-30.0, -12.0, -9.0, -8.5, -7.0])  # meeting, or not
        db = da * k + rng.normal(size=n) * abs(da).max() * k * 10.0 ** rng.choice([-20.0, -9.0, -6.5, -5.0, -1.0])
        yield qa, da, qb, db
    d = np.array([1.0, -2.0, 0.5, 0.0, -0.0, 3.0])
    q = np.array([0.1, 0.2, -0.3, 0.4, 0.5, -0.6])
    yield q, d, q.copy(), 2.0 * d  # exact
    yield q, d, q, -d  # reversed
    yield q, np.zeros(6), q, d  # zero tangents
    yield q, d, q, np.zeros(6)
    yield q, np.zeros(6), q, np.zeros(6)
    yield q, d * 1e-13, q, d  # below the zero-tangent floor
    yield q, d * 5e-324, q, d * 5e-324  # subnormal
    yield q, d * 1e200, q, d * 1e200  # squares overflow: inf norms, nan ratio
    yield q, np.full(6, np.nan), q, d
    yield np.full(6, np.nan), d, q, d  # a NaN gap first (max keeps it)
    yield np.array([0.0, np.nan, 0.0, 0.0, 0.0, 0.0]), d, np.zeros(6), d  # a NaN gap later
    yield np.array([0.0, np.nan, 0.0, 0.0, 0.0, 0.0]), d, np.array([1e-3, 0.0, 0.0, 0.0, 0.0, 0.0]), d  # … after a gap
    yield q, d, q + 1e-8 * np.array([0, 0, 0, 0, 0, 1.5]), d  # a gap just over the tolerance, last
    yield q, d, q[:5], d[:5]  # different joint counts
    yield q[:0], d[:0], q[:0], d[:0]  # no joints


def _sum_311(xs):
    """``sum()`` of floats as Python ≤ 3.11 computes it — 0 + the first, then each added in order, rounded at every
    step — which is what speed_handover_floats reproduces. Python 3.12 made ``sum()`` of floats compensated (Neumaier;
    cpython gh-100425): with the builtin here the comparison failed on 3.12 in 1 ulp of the factor (review 15, 3.12.1),
    though the implementation was the same; the former route itself moved by that ulp on 3.12."""
    total = 0
    for x in xs:
        total = total + x
    return total


def _reference_handover(q_from, dq_from, q_to, dq_to):
    """speed_handover_at as it was written before it called speed_handover_floats (the comparison's independent side):
    max() of the gap, sum() (as of 3.11: _sum_311) of the squares, the direction mismatch by a generator — the same
    tests and messages."""
    qa, qb = np.asarray(q_from, dtype=float).tolist(), np.asarray(q_to, dtype=float).tolist()
    if len(qa) != len(qb):
        raise PathError(f"speed_handover: the segments have {len(qa)} and {len(qb)} joints")
    gap = max(abs(a - b) for a, b in zip(qa, qb))
    if gap > _JOINT_TOL:
        raise PathError(f"speed_handover: the segments do not meet (|q_end − q_start| = {gap:.3e} rad)")
    da, db = np.asarray(dq_from, dtype=float).tolist(), np.asarray(dq_to, dtype=float).tolist()
    na, nb = math.sqrt(_sum_311(x * x for x in da)), math.sqrt(_sum_311(x * x for x in db))
    for n, where in ((na, "end of seg_from"), (nb, "start of seg_to")):
        if n < 1e-12:
            raise PathError(f"speed_handover ({where}): the tangent f' is zero, its direction (5.30) is undefined; "
                            "move the control points")
    mis = math.sqrt(_sum_311((x / na - y / nb) ** 2 for x, y in zip(da, db)))
    if mis > _DIR_TOL:
        raise PathError(
            f"speed_handover: tangent directions differ by {mis:.3e} (5.30 violated); q̇ cannot be continuous "
            "at any speed — blend the segments or stop at the junction"
        )
    return na / nb


def test_speed_handover_floats_equals_speed_handover_at_bit_for_bit():
    rng = np.random.default_rng(5)
    kinds = set()
    for qa, da, qb, db in _cases(rng):
        want = _outcome(_reference_handover, qa, da, qb, db)
        got = _outcome(speed_handover_floats, qa.tolist(), da.tolist(), qb.tolist(), db.tolist())
        assert got == want, (qa, da, qb, db)
        assert _outcome(speed_handover_at, qa, da, qb, db) == want, (qa, da, qb, db)
        kinds.add(want[0] if want[0] != "PathError" else want[1].split(":")[0].split("(")[0].strip()
                  + ("/zero" if "zero" in want[1] else "/dir" if "directions" in want[1] else ""))
    # every branch was reached: ratios, non-meeting ends, zero tangents, direction mismatches, joint counts, 0 joints
    assert {"ok", "ValueError"} <= kinds and len(kinds) >= 5, kinds


def _arrival_chain():
    r = robot("puma560")
    rng = np.random.default_rng(11)
    q0, moves = cartesian_program(rng, r)
    pl = mp.MotionPlanner(r, q0)
    a = pl.resolve(moves[0])
    pl.moves.append(a)
    b = pl.resolve(moves[1])
    pl.moves.append(b)
    trans, rep = pl._blend(a, b, a.move.zone)
    pieces = [pl._new_piece(a, 0.2, rep.s_cut_a), pl._transition_piece(trans, a, b), pl._new_piece(b, rep.s_cut_b, 1.0)]
    return pl, trans, pieces


def test_the_pieces_floats_and_the_transitions_ends_equal_the_routes_they_replace():
    pl, trans, pieces = _arrival_chain()
    P, C, N = pieces
    # the transition's ends: the memo's arrays are evaluate()'s floats
    for s, q, dq in ((0.0, C.q0, C.dq0), (1.0, C.q1, C.dq1)):
        qe, dqe, _ = trans.evaluate(s)
        assert q.tobytes() == qe.tobytes() and dq.tobytes() == dqe.tobytes()
    for p in pieces:
        assert [np.array(x).tobytes() for x in p.floats] == [a.tobytes() for a in (p.q0, p.dq0, p.q1, p.dq1)]
        qd = [p.fraction * v for v in pl.robot.limits.qd_max.tolist()]
        for dq, klc in ((p.dq0, p.klc0), (p.dq1, p.klc1)):  # _klc from the list against (5.7) in numpy
            with np.errstate(divide="ignore"):
                want = float(np.min(np.where(dq != 0.0, np.asarray(qd) / np.abs(dq), np.inf)))
            assert _bits(klc) == _bits(want)
    # the chain's (5.32) factors from the floats against speed_handover_at on the arrays
    for a, b in zip(pieces[:-1], pieces[1:]):
        h = speed_handover_floats(a.floats[2], a.floats[3], b.floats[0], b.floats[1])
        assert _bits(h) == _bits(speed_handover_at(a.q1, a.dq1, b.q0, b.dq0))
        assert math.isfinite(h) and h > 0.0


def test_event_equals_the_frozen_motion_event():
    for args in (("replan", 3, 0.25, {"plans": 3, "blended": True}), ("zone_shrunk", 0, 0.0, {}),
                 ("stop", -1, -0.0, {"moves_not_reached": [1, 2]})):
        want, got = MotionEvent(*args), _event(*args)
        assert type(got) is MotionEvent and got == want and repr(got) == repr(want)
        assert vars(got) == vars(want) and list(vars(got)) == list(vars(want))
        # (the detail a read-only copy of the planner's dict since issue 11's leftovers, item 2: was `is args[3]`)
        assert _bits(got.t) == _bits(want.t) and got.detail == args[3] and got.detail is not args[3]
        with pytest.raises(AttributeError):  # still frozen
            got.kind = "x"


def test_a_moves_fraction_and_tcp_speed_are_the_formulas_they_replace():
    """_Move keeps fraction (MoveJ's speed, else 1.0) and tcp_speed (MoveL's / MoveC's speed, else None) as attributes
    instead of properties re-reading the move for every piece."""
    from pitom.motion import MoveC, MoveJ, MoveL, Wait

    r = robot("puma560")
    q = np.array(r.configurations["qn"])
    X = r.fk(q)
    for mv in (MoveJ(q + 0.1, 0.35), MoveL(X, 0.27), MoveC(X[:3, 3] + 0.01, X, 0.4), Wait(0.5)):
        m = mp._Move(0, mv, q, q, None)
        assert m.fraction == (mv.speed if isinstance(mv, MoveJ) else 1.0)
        assert m.tcp_speed == (mv.speed if isinstance(mv, (MoveL, MoveC)) else None)
        assert type(m.fraction) is float and (m.tcp_speed is None or type(m.tcp_speed) is float)
