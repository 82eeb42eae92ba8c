"""The dense round's rescaling on caller scratch (task dense1): :func:`pitom.planning._dense.solve` makes the scratch of
its steps once — the rows of both families (5.23)–(5.27) (:func:`._dense._torque_rows_into`) and those of the
measure (:func:`._dense._measure_into`: the ratios, their smooth part, the estimate per joint, H''' of each interval
of the joint-speed scan :func:`._dense._speed_scan_into`) — and every step writes over it. What the steps read must
therefore be what they wrote in the same step, never what an earlier step or shape left: the outcome of a step on
scratch filled with NaN, with huge values or with the left-overs of another shape's step is the outcome on fresh
arrays (:func:`._dense.torque_rows`, :func:`._dense.measure`, :func:`._dense._speed_scan`: each makes its own), in
every float. The rows are those of real dense rounds: puma560 Cartesian lines and an arc, default mode, their
first round's samples, path points (5.3) and dynamics (5.4)."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.path import CartesianArc, CartesianLine
from pitom.path import _compiled as _pathc
from pitom.planning import _dense, plan_segment, tvp
from pitom.robot import _kernels


def _rounds():
    """The first compiled round's arguments of default plans (the two-call route records them)."""
    r = pitom.load_robot("puma560")
    q = np.array(r.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])
    X0 = r.fk(q)
    paths = []
    for d in ([0.08, 0.02, 0.0], [0.0, -0.1, 0.05], [0.15, 0.05, -0.04]):
        X1 = X0.copy()
        X1[:3, 3] += d
        paths.append(CartesianLine(r, X0, X1, q, lazy_check=True))
    X3 = X0.copy()
    X3[:3, 3] += [0.12, 0.0, 0.0]
    paths.append(CartesianArc(r, X0, X0[:3, 3] + [0.06, 0.06, 0.0], X3, q))
    got = []
    orig, fuse = _dense.guarantee_round, tvp._FUSE

    def rec(*a):
        got.append(tuple(x.copy() if isinstance(x, np.ndarray) else x for x in a))
        return orig(*a)

    _dense.guarantee_round, tvp._FUSE = rec, False
    try:
        for p in paths:
            for sd in ((0.0, 0.0), (0.5, 0.3)):
                plan_segment(r, p, *sd)
    finally:
        _dense.guarantee_round, tvp._FUSE = orig, fuse
    return got


def _rows(c):
    """The rows a round's solve gets: (shape, rows, reversal rows, limits, ...) as guarantee_round builds them."""
    shp, k, nmin, nsub, vmargin, accept, tighten, free_only, tau, qd, cpos, cneg = c[:12]
    kp, kg, prm, nog, gs, gq, dp, dg, drv, tab, f2, sv = c[12:24]
    pos, rpos, rph = _dense.positions(shp, k, nmin)
    src, sub = _dense.table_points(pos, sv)
    code, _, _, out = _pathc.cartesian_points(sub, kp, kg, prm, nog, gs, gq)
    assert code == 0
    code, dyn = _kernels.path_dynamics_many(dp, dg, drv, out[0], out[1], out[2])
    assert code == 0
    DQ, DDQ, Mp, Bp, Dp, Ep = _dense.with_table(src, tab, f2, out[1], out[2], dyn[0], dyn[1], dyn[2], dyn[3])
    rs, F1, F2, M, B, D, E, S, J = _dense.rows_and_reversals(pos, rpos, DQ, DDQ, Mp, Bp, Dp, Ep, nsub)
    dof = tau.size
    xs, xph = np.empty(0), np.empty(0, np.int64)
    XM = XB = XD = XE = np.empty((0, dof))
    if S.size:
        Su, jj, inv, lo, hi = _dense.unique_points(S, J, pos)
        code, _, _, outr = _pathc.cartesian_points(Su, kp, kg, prm, nog, gs, gq)
        assert code == 0
        code, dr = _kernels.path_dynamics_many(dp, dg, drv, outr[0], outr[1], outr[2])
        xs, xph, XM, XB, XD, XE = _dense.reversal_rows(Su, J, inv, dr[0], dr[1], dr[2], dr[4], dr[3], cpos, cneg,
                                                       shp[5], shp[6])
    return dict(shp=shp, rs=rs, rph=rph, F1=F1, F2=F2, M=M, B=B, D=D, E=E, xs=xs, xph=xph, XM=XM, XB=XB, XD=XD,
                XE=XE, tau=tau, qd=qd, cpos=cpos, cneg=cneg, nsub=nsub, vmargin=vmargin, free_only=free_only,
                accept=accept, tighten=tighten)


@pytest.fixture(scope="module")
def rounds():
    rs = [_rows(c) for c in _rounds()]
    assert len(rs) >= 8 and any(r["xs"].size for r in rs)  # lines and an arc, rest to rest and moving; reversals
    return rs


def _fills(shape, rng):
    return (np.full(shape, np.nan), np.full(shape, 1e300), rng.standard_normal(shape))


def _same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and np.array_equal(x, y, equal_nan=True)
        else:
            assert x == y or (x != x and y != y)


def test_torque_rows_into_any_scratch(rounds):
    rng = np.random.default_rng(1)
    for r in rounds:
        alls, allph, allM, allB, allD, allE = _dense.stack_rows(r["rs"], r["rph"], r["M"], r["B"], r["D"], r["E"],
                                                               r["xs"], r["xph"], r["XM"], r["XB"], r["XD"], r["XE"])
        ref = _dense.torque_rows(r["shp"], alls, allph, allM, allB, allD, allE)
        for fill in _fills((6, alls.size + 3, allM.shape[1]), rng):  # larger than the rows: the first rows written
            sc = fill.copy()
            _dense._torque_rows_into(r["shp"], alls, allph, allM, allB, allD, allE, *sc)
            n = alls.size
            got = (sc[0, :n], sc[1, :n], allE, sc[2, :n], allD, sc[3, :n], sc[4, :n], sc[5, :n])
            _same(got, ref)
            assert np.array_equal(sc[:, n:], fill[:, n:], equal_nan=True)  # nothing beyond the rows written


def test_measure_into_any_scratch(rounds):
    """_measure_into on stale scratch (NaN, 1e300, random, or another round's left-overs) is measure in every float, its
    speed ratio _speed_scan's; the estimate per joint returned is the scratch est_j."""
    rng = np.random.default_rng(2)
    prev = None
    for r in rounds:
        args = (r["shp"], r["rs"], r["rph"], r["F1"], r["F2"], r["M"], r["B"], r["D"], r["E"], r["xs"], r["xph"],
                r["XM"], r["XB"], r["XD"], r["XE"], r["tau"], r["qd"], r["nsub"], r["cpos"], r["cneg"])
        ref = _dense.measure(*args)
        R_, dof = r["M"].shape
        assert ref[2] == _dense._speed_scan(r["shp"], r["rs"], r["rph"], r["F1"], r["F2"], r["qd"], r["nsub"], 0.0,
                                            False)[0]
        fills = list(_fills((3 * R_ + 2, dof), rng))
        if prev is not None and prev.shape[0] >= 3 * R_ + 2:
            fills.append(prev)
        for fill in fills:
            sc = fill.copy()
            r_, sm, d3s = sc[:R_], sc[R_:2 * R_], sc[2 * R_:3 * R_]
            est_j, curv = sc[3 * R_], sc[3 * R_ + 1]
            got = _dense._measure_into(*args, r_, sm, est_j, curv, d3s)
            _same(got, ref)
            assert got[3] is est_j or np.shares_memory(got[3], est_j)
        prev = sc


def test_speed_scan_into_any_scratch(rounds):
    rng = np.random.default_rng(3)
    for r in rounds:
        for vm, caps in ((0.0, False), (r["vmargin"], True)):
            a = (r["shp"], r["rs"], r["rph"], r["F1"], r["F2"], r["qd"], r["nsub"], vm, caps)
            ref = _dense._speed_scan(*a)
            for fill in _fills((r["rs"].size + 2, r["F1"].shape[1]), rng):
                _same(_dense._speed_scan_into(*a, fill.copy()), ref)


def test_solve_once_any_scratch(rounds):
    """_solve_once (every step on the same scratch) on stale scratch gives the same outcome as on NaN-free zeros; and
    solve, which makes that scratch once, the outcome of the steps on arrays of their own (measure, torque_rows) —
    the former allocation per step — reproduced here in Python."""
    rng = np.random.default_rng(4)
    for r in rounds:
        alls, allph, allM, allB, allD, allE = _dense.stack_rows(r["rs"], r["rph"], r["M"], r["B"], r["D"], r["E"],
                                                               r["xs"], r["xph"], r["XM"], r["XB"], r["XD"], r["XE"])
        RA, R_, dof = alls.size, r["rs"].size, r["tau"].size
        common = (r["shp"], alls, allph, allM, allB, allD, allE, r["rs"], r["rph"], r["F1"], r["F2"], r["M"], r["B"],
                  r["D"], r["E"], r["xs"], r["xph"], r["XM"], r["XB"], r["XD"], r["XE"], r["tau"].copy(), r["tau"],
                  r["qd"], r["cpos"], r["cneg"], r["nsub"], r["vmargin"], r["free_only"])
        outs = []
        for fill in (np.zeros,) + tuple(lambda sh, f=f: f for f in _fills((6 * RA + 3 * R_ + 2, dof), rng)):
            sc = fill((6 * RA + 3 * R_ + 2, dof)).copy()
            P, Qc, A, C, al, be = (sc[i * RA:(i + 1) * RA] for i in range(6))
            o = 6 * RA
            r_, sm, d3s = sc[o:o + R_], sc[o + R_:o + 2 * R_], sc[o + 2 * R_:o + 3 * R_]
            est_j, curv = sc[o + 3 * R_], sc[o + 3 * R_ + 1]
            out = _dense._solve_once(*common, P, Qc, A, C, al, be, r_, sm, est_j, curv, d3s)
            outs.append(tuple(x.copy() if isinstance(x, np.ndarray) else x for x in out))
        for o in outs[1:]:
            _same(o, outs[0])
        # the steps on arrays of their own: the same outcome (the algorithm of _solve_once, one step at a time)
        ok, shp = outs[0][0], outs[0][1]
        if ok:
            m = _dense.measure(shp, r["rs"], r["rph"], r["F1"], r["F2"], r["M"], r["B"], r["D"], r["E"], r["xs"],
                               r["xph"], r["XM"], r["XB"], r["XD"], r["XE"], r["tau"], r["qd"], r["nsub"], r["cpos"],
                               r["cneg"])
            _same(outs[0][2:], m)
        full = _dense.solve(r["shp"], r["rs"], r["rph"], r["F1"], r["F2"], r["M"], r["B"], r["D"], r["E"], r["xs"],
                            r["xph"], r["XM"], r["XB"], r["XD"], r["XE"], r["tau"], r["qd"], r["cpos"], r["cneg"],
                            r["nsub"], r["vmargin"], r["accept"], r["tighten"], r["free_only"])
        if full[0] and np.array_equal(full[4], r["tau"]):  # no tightening: solve's outcome is the one step's
            assert np.array_equal(full[1], outs[0][1]) and full[2] == outs[0][3] and full[3] == outs[0][4]
