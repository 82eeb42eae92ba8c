"""The dense guarantee's compiled round (issue 13 item 1, issue 11 benchmark 1): ``_dense.guarantee_round`` per call.

Records every ``guarantee_round`` call (its arguments, whatever this tree passes; on a tree with ``tvp._FUSE`` the
two-call route is set while recording, so that the first rounds are calls from Python too) of benchmark 1's arrivals
(``bench_motion.latency`` on ``--programs`` seeded puma560 Cartesian programs) and of benchmark 2's default-mode plans
(``bench_tvp.puma_segments``, ``--segments`` lines and arcs), then replays them:

* ``round``: the call from Python as ``tvp._rounds`` makes it (dispatch included), the minimum of ``--reps`` loops of
  ``--calls`` calls per recorded request, the median over the requests;
* ``plan``: ``plan_segment`` in the default mode on benchmark 2's segments (the whole plan, the guarantee included)
  and in the thesis mode (the difference is the guarantee's share), the same statistics; on a tree with the one-call
  route (``tvp._FUSE``: the driver and the first round in one compiled call, ``_driver.plan_dense``) the default mode
  also with ``tvp._FUSE = False`` (two calls), alternating with it segment by segment;
* the round's parts in numba loops (no dispatch), where this tree has them: the sample positions, the path (5.3) at
  the positions evaluated, the dynamics (5.4) there, the rows and the reversals, the rescaling ``solve``.

TOPP-RA(100 grid points, 1 solve) on benchmark 2's first line is the anchor in the same run (the minimum of 5 before
and 5 after); every time is thread CPU time (``time.thread_time_ns``) and printed with its ratio to the anchor. For
an A/B against another tree run this file of this tree with ``PYTHONPATH=<tree>``.

Run:  [PYTHONPATH=<tree>] .venv/bin/python benchmarks/bench_guarantee.py [--programs 10] [--segments 10]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time

import numba as nb
import numpy as np

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, _HERE)
sys.path.insert(0, os.path.join(_HERE, "..", "tests", "motion"))

import pitom  # noqa: E402
from pitom.path import _compiled as _pathc  # noqa: E402
from pitom.planning import PlannerMode, _dense, plan_segment, tvp  # noqa: E402
from pitom.planning.reference import toppra_reference  # noqa: E402
from pitom.robot import _kernels  # noqa: E402

import bench_motion  # noqa: E402
from bench_tvp import puma_segments  # noqa: E402
from motion_support import cartesian_program  # noqa: E402

TOPPRA_IDLE_S = 3.5e-3  # TOPP-RA(100) on puma560 on an idle machine (docs/planning.md, benchmark 2)
_tc = time.thread_time_ns


def _best(fn, calls, reps):
    """Minimum over reps loops of the thread CPU time per call [µs]."""
    best = math.inf
    for _ in range(reps):
        t0 = _tc()
        for _ in range(calls):
            fn()
        best = min(best, (_tc() - t0) / calls)
    return best / 1e3


def record(robot, programs, segments):
    """The guarantee_round calls of benchmark 1's arrivals and of the default plans of ``segments``: two lists of
    argument tuples (arrays copied)."""
    orig = _dense.guarantee_round
    calls = []

    def rec(*a):
        calls.append(tuple(x.copy() if isinstance(x, np.ndarray) else x for x in a))
        return orig(*a)

    _dense.guarantee_round = rec
    fuse = getattr(tvp, "_FUSE", None)
    if fuse is not None:
        tvp._FUSE = False
    try:
        bench_motion.latency(robot, programs)
        n1 = len(calls)
        for p in segments:
            plan_segment(robot, p)
    finally:
        _dense.guarantee_round = orig
        if fuse is not None:
            tvp._FUSE = fuse
    return calls[:n1], calls[n1:]


@nb.njit(cache=False)
def _loop_path(reps, s, kp, kg, prm, nog, gs, gq):
    c = 0
    for _ in range(reps):
        c += _pathc.cartesian_points(s, kp, kg, prm, nog, gs, gq)[0]
    return c


@nb.njit(cache=False)
def _loop_dyn(reps, dp, dg, drv, Q, DQ, DDQ):
    c = 0
    for _ in range(reps):
        c += _kernels.path_dynamics_many(dp, dg, drv, Q, DQ, DDQ)[0]
    return c


_CS = hasattr(_pathc, "cartesian_points_cs")  # the joint trig shared by the path and the dynamics (task lat10)
if _CS:
    @nb.njit(cache=False)
    def _loop_path_cs(reps, s, kp, kg, prm, nog, gs, gq):
        c = 0
        for _ in range(reps):
            c += _pathc.cartesian_points_cs(s, kp, kg, prm, nog, gs, gq)[0]
        return c

    @nb.njit(cache=False)
    def _loop_dyn_cs(reps, dp, dg, drv, Q, DQ, DDQ, CS):
        c = 0
        for _ in range(reps):
            c += _kernels.path_dynamics_many(dp, dg, drv, Q, DQ, DDQ, CS)[0]
        return c


@nb.njit(cache=False)
def _loop_pos(reps, shp, k, nmin):
    c = 0
    for _ in range(reps):
        c += _dense.positions(shp, k, nmin)[0].size
    return c


@nb.njit(cache=False)
def _loop_rows(reps, pos, rpos, DQ, DDQ, M, B, D, E, nsub):
    c = 0
    for _ in range(reps):
        c += _dense.rows_and_reversals(pos, rpos, DQ, DDQ, M, B, D, E, nsub)[0].size
    return c


@nb.njit(cache=False)
def _loop_solve(reps, shp, rs, rph, F1, F2, M, B, D, E, xs, xph, XM, XB, XD, XE, tau, qd, cpos, cneg, nsub, vmargin,
                accept, tighten, free_only):
    c = 0
    for _ in range(reps):
        c += _dense.solve(shp, rs, rph, F1, F2, M, B, D, E, xs, xph, XM, XB, XD, XE, tau, qd, cpos, cneg, nsub,
                          vmargin, accept, tighten, free_only)[0]
    return c


def _timed_loop(fn, reps, *a):
    fn(1, *a)
    best = math.inf
    for _ in range(5):
        t0 = _tc()
        fn(reps, *a)
        best = min(best, (_tc() - t0) / reps)
    return best / 1e3


def parts(c, reps=50):
    """The round's parts in numba loops [µs] for one recorded call (this tree's kernels): positions, path, dynamics,
    rows and reversals, solve; and the number of positions and of those evaluated."""
    shp, k, nmin, nsub, vmargin, accept, tighten, free_only, tau, qd, cpos, cneg = c[:12]
    kp, kg, prm, nog, gs, gq, dp, dg, drv = c[12:21]
    out = {"positions": _timed_loop(_loop_pos, reps, shp, k, nmin)}
    pos, rpos, rph = _dense.positions(shp, k, nmin)
    sub = pos
    if len(c) > 21 and hasattr(_dense, "table_points"):  # the dyn table's rows are not evaluated again
        src, sub = _dense.table_points(pos, c[23])
    if _CS:  # the round's kernels: the path's joint trig taken by the dynamics
        out["path"] = _timed_loop(_loop_path_cs, reps, sub, kp, kg, prm, nog, gs, gq)
        _, _, _, pv, cs = _pathc.cartesian_points_cs(sub, kp, kg, prm, nog, gs, gq)
        out["dynamics"] = _timed_loop(_loop_dyn_cs, reps, dp, dg, drv, pv[0], pv[1], pv[2], cs)
    else:
        out["path"] = _timed_loop(_loop_path, reps, sub, kp, kg, prm, nog, gs, gq)
        _, _, _, pv = _pathc.cartesian_points(sub, kp, kg, prm, nog, gs, gq)
        out["dynamics"] = _timed_loop(_loop_dyn, reps, dp, dg, drv, pv[0], pv[1], pv[2])
    _, dyn = _kernels.path_dynamics_many(dp, dg, drv, pv[0], pv[1], pv[2])
    if sub is not pos:
        DQ, DDQ, M, B, D, E = _dense.with_table(src, c[21], c[22], pv[1], pv[2], dyn[0], dyn[1], dyn[2], dyn[3])
    else:
        DQ, DDQ, M, B, D, E = pv[1], pv[2], dyn[0], dyn[1], dyn[2], dyn[3]
    out["rows"] = _timed_loop(_loop_rows, reps, pos, rpos, DQ, DDQ, M, B, D, E, nsub)
    rs, F1, F2, M, B, D, E, S, J = _dense.rows_and_reversals(pos, rpos, DQ, DDQ, M, B, D, E, nsub)
    xs, xph = np.empty(0), np.empty(0, np.int64)
    XM = XB = XD = XE = np.empty((0, M.shape[1]))
    if S.size:  # both sides of each reversal, after the Newton step (as the round)
        Su, jj, inv, lo, hi = _dense.unique_points(S, J, pos)
        _, _, _, pr = _pathc.cartesian_points(Su, kp, kg, prm, nog, gs, gq)
        Sn, moved = _dense.newton_points(Su, jj, pr[1], pr[2], lo, hi)
        if moved:
            _, _, _, pr = _pathc.cartesian_points(Sn, kp, kg, prm, nog, gs, gq)
            Su = Sn
        _, dr = _kernels.path_dynamics_many(dp, dg, drv, pr[0], pr[1], pr[2])
        xs, xph, XM, XB, XD, XE = _dense.reversal_rows(Su, J, inv, dr[0], dr[1], dr[2], dr[4], dr[3], cpos, cneg,
                                                       shp[5], shp[6])
    out["solve"] = _timed_loop(_loop_solve, reps, shp, rs, rph, F1, F2, M, B, D, E, xs, xph, XM, XB, XD, XE, tau, qd,
                               cpos, cneg, nsub, vmargin, accept, tighten, free_only)
    out["n_pos"], out["n_eval"], out["n_rev"] = pos.size, sub.size, S.size
    return out


def _anchor(line):
    best = math.inf
    for _ in range(5):
        t0 = _tc()
        toppra_reference(pitom.load_robot("puma560"), line, gridpoints=100, viscous_passes=0, n_dense=0)
        best = min(best, _tc() - t0)
    return best / 1e9


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--programs", type=int, default=10)
    ap.add_argument("--segments", type=int, default=10)
    ap.add_argument("--calls", type=int, default=20)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--no-parts", action="store_true")
    args = ap.parse_args(argv)
    robot = pitom.load_robot("puma560")
    rng = np.random.default_rng(11)
    programs = [cartesian_program(rng, robot) for _ in range(args.programs)]
    lines = puma_segments(robot, args.segments, kind="line")
    arcs = puma_segments(robot, args.segments, kind="arc")
    bench_motion.latency(robot, programs[:2])  # warm-up (numba caches)
    b1, b2 = record(robot, programs, lines + arcs)
    topp = _anchor(lines[0])
    rows = {}
    for name, calls in (("benchmark 1 arrivals", b1), ("benchmark 2 default plans", b2)):
        for c in calls[:3]:
            _dense.guarantee_round(*c)
        rows[name] = [_best(lambda c=c: _dense.guarantee_round(*c), args.calls, args.reps) for c in calls]
    plans = {}
    for mode in (PlannerMode.GUARANTEED, PlannerMode.THESIS):
        for kind, segs in (("lines", lines), ("arcs", arcs)):
            for p in segs[:2]:
                plan_segment(robot, p, mode=mode)
            plans[(mode.name, kind)] = [_best(lambda p=p: plan_segment(robot, p, mode=mode), args.calls, args.reps)
                                        for p in segs]
    if hasattr(tvp, "_FUSE"):  # the one-call route against two calls, alternating per segment (same process)
        for kind, segs in (("lines", lines), ("arcs", arcs)):
            one, two = [], []
            for p in segs:
                for fuse, out in ((True, one), (False, two)) if len(one) % 2 == 0 else ((False, two), (True, one)):
                    tvp._FUSE = fuse
                    plan_segment(robot, p)
                    out.append(_best(lambda p=p: plan_segment(robot, p), args.calls, args.reps))
            tvp._FUSE = True
            plans[("GUARANTEED one call", kind)] = one
            plans[("GUARANTEED two calls", kind)] = two
    topp = min(topp, _anchor(lines[0]))
    idle = TOPPRA_IDLE_S / topp
    print(f"pitom {pitom.__file__}; TOPP-RA(100) anchor {1e3 * topp:.3f} ms CPU (idle-equivalent factor {idle:.3f})")
    print(f"   {'':44s} {'calls':>5s} {'median µs':>10s} {'mean µs':>8s} {'TOPP-RA/it':>10s} {'idle-eq µs':>10s}")
    for name, t in rows.items():
        m = statistics.median(t)
        print(f"   guarantee_round, {name:27s} {len(t):5d} {m:10.1f} {np.mean(t):8.1f} {topp / (m * 1e-6):10.1f}"
              f" {m * idle:10.1f}")
    for (mode, kind), t in plans.items():
        m = statistics.median(t)
        print(f"   plan_segment {mode:20s} {kind:11s} {len(t):5d} {m:10.1f} {np.mean(t):8.1f} {topp / (m * 1e-6):10.1f}"
              f" {m * idle:10.1f}")
    for kind in ("lines", "arcs"):
        g = [a - b for a, b in zip(plans[("GUARANTEED", kind)], plans[("THESIS", kind)])]
        print(f"   default − thesis per segment ({kind}): median {statistics.median(g):.1f} µs "
              f"(idle-eq {statistics.median(g) * idle:.1f})")
        if ("GUARANTEED one call", kind) in plans:
            r = [a / b for a, b in zip(plans[("GUARANTEED one call", kind)], plans[("GUARANTEED two calls", kind)])]
            print(f"   default one call / two calls per segment ({kind}): median {statistics.median(r):.3f} "
                  f"(min {min(r):.3f}, max {max(r):.3f})")
    if args.no_parts:
        return
    print("   the round's parts in numba loops (no dispatch), median over the calls [µs]:")
    for name, calls in (("benchmark 1 arrivals", b1), ("benchmark 2 default plans", b2)):
        ps = [parts(c) for c in calls[:: max(1, len(calls) // 40)]]
        keys = ("positions", "path", "dynamics", "rows", "solve")
        tot = sum(statistics.median([p[k] for p in ps]) for k in keys)
        print(f"   {name}: " + ", ".join(f"{k} {statistics.median([p[k] for p in ps]):.2f}" for k in keys)
              + f" (sum {tot:.1f}); positions {statistics.median([p['n_pos'] for p in ps]):.0f}, evaluated "
              f"{statistics.median([p['n_eval'] for p in ps]):.0f}, reversals mean {np.mean([p['n_rev'] for p in ps]):.2f}")


if __name__ == "__main__":
    main()
