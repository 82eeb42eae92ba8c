"""The hypothesis of task fuse (issue 11 benchmark 1, issue 13 items 1 and 3), tested before any change to the planner:
does the default plan's pair — the compiled thesis driver ``_driver.plan`` and then the first dense round
``_dense.guarantee_round`` — get cheaper when both run in one compiled call (one library: the path (5.3) and the
dynamics (5.4) kernels linked once, no Python between them) than as two calls from Python (two libraries, each with
its own copies of those kernels)?

Records, from benchmark 1's arrivals (``bench_motion.latency`` on ``--programs`` seeded puma560 Cartesian programs) and
benchmark 2's default plans (``bench_tvp.puma_segments``, lines and arcs; on a tree with ``tvp._FUSE`` on its two-call
route), every plan whose driver finished in one call
(C_DONE) and whose guarantee then ran its first compiled round: the driver's arguments (its initial state) and the
round's constants. Then replays each request as

* ``two calls``: ``_driver.plan(st, ...)`` then ``_dense.guarantee_round(st[S_SH:S_SH + 7].copy(), ..., tab, f2,
  st[S_SV:S_SV + 4])`` from Python (the same arrays, the same order as ``tvp``);
* ``one call``: a jitted wrapper (this file, ``cache=False``) that runs the same two kernels in one call;

in alternating passes (two calls, one call, two calls, ...; ``--reps`` of each): every pass runs each recorded
request once in turn (the caches as an arrival sees them: other requests in between), and also each request
``--hot`` times in a row (hot). Thread CPU time (``time.thread_time_ns``); TOPP-RA(100) as the anchor in the same run.
Both forms are checked to give the same floats (the round's shape, estimate and speed ratio; the driver's state).

Run:  .venv/bin/python benchmarks/bench_fuse_probe.py [--programs 10] [--segments 10] [--reps 5]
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
from pitom.planning import _dense, _driver, plan_segment, tvp  # noqa: E402
from pitom.planning.reference import toppra_reference  # noqa: E402

import bench_motion  # noqa: E402
from bench_tvp import puma_segments  # noqa: E402
from motion_support import cartesian_program  # noqa: E402

_tc = time.thread_time_ns
S_SH, S_SV = _driver.S_SH, _driver.S_SV


@nb.njit(cache=False)
def _one_call(st, tab, f2, events, cp, knots, values, coef, crit, kdq, kddq, xs, tau, qd, fric, grow, kin_parent,
              kin_geom, prm, grid_s, grid_q, dyn_parent, dyn_geom, drive, k, nmin, nsub, vmargin, accept, tighten,
              cpos, cneg, no_geo):
    code = _driver.plan(st, tab, f2, events, cp, knots, values, coef, crit, kdq, kddq, xs, tau, qd, fric, grow,
                        kin_parent, kin_geom, prm, grid_s, grid_q, dyn_parent, dyn_geom, drive)
    shp = st[S_SH:S_SH + 7].copy()
    out = _dense.guarantee_round(shp, k, nmin, nsub, vmargin, accept, tighten, False, tau, qd, cpos, cneg, kin_parent,
                                 kin_geom, prm, no_geo, grid_s, grid_q, dyn_parent, dyn_geom, drive, tab, f2,
                                 st[S_SV:S_SV + 4])
    return code, out


def record(robot, programs, segments):
    """Requests (driver args with the initial state copied, round constants) of the plans whose driver ran once to
    C_DONE and whose first round was compiled: (benchmark 1's, benchmark 2's)."""
    inner_plan, inner_round, inner_run = _driver.plan, _dense.guarantee_round, tvp.TVPPlanner._run
    cur = {}
    got = []

    def plan_spy(*a):
        cur.setdefault("plans", []).append(tuple(x.copy() if isinstance(x, np.ndarray) else x for x in a))
        code = inner_plan(*a)
        cur.setdefault("codes", []).append(code)
        return code

    def round_spy(*a):
        if "round" not in cur:
            cur["round"] = a[1:8] + a[10:12] + (a[15],)  # k, nmin, nsub, vmargin, accept, tighten, free_only, cpos,
        return inner_round(*a)  # cneg, no_geo

    def run_spy(self, *a):
        cur.clear()
        try:
            return inner_run(self, *a)
        finally:
            if cur.get("codes") == [_driver.C_DONE] and "round" in cur and not cur["round"][6]:
                got.append((cur["plans"][0], cur["round"]))

    _driver.plan, _dense.guarantee_round, tvp.TVPPlanner._run = plan_spy, round_spy, run_spy
    fuse = getattr(tvp, "_FUSE", None)  # a tree with the one-call route: recorded on the two-call route (same plans)
    if fuse is not None:
        tvp._FUSE = False
    try:
        bench_motion.latency(robot, programs)
        n1 = len(got)
        for p in segments:
            plan_segment(robot, p)
    finally:
        _driver.plan, _dense.guarantee_round, tvp.TVPPlanner._run = inner_plan, inner_round, inner_run
        if fuse is not None:
            tvp._FUSE = fuse
    return got[:n1], got[n1:]


def _two(req):
    args, (k, nmin, nsub, vmargin, accept, tighten, _free, cpos, cneg, no_geo) = req
    st = args[0].copy()
    rest = args[1:]
    code = _driver.plan(st, *rest)
    tab, f2, tau, qd = rest[0], rest[1], rest[11], rest[12]
    kin, dyn = rest[15:20], rest[20:23]
    out = _dense.guarantee_round(st[S_SH:S_SH + 7].copy(), k, nmin, nsub, vmargin, accept, tighten, False, tau, qd, cpos,
                                 cneg, kin[0], kin[1], kin[2], no_geo, kin[3], kin[4], *dyn, tab, f2, st[S_SV:S_SV + 4])
    return code, out, st


def _one(req):
    args, (k, nmin, nsub, vmargin, accept, tighten, _free, cpos, cneg, no_geo) = req
    st = args[0].copy()
    code, out = _one_call(st, *args[1:], k, nmin, nsub, vmargin, accept, tighten, cpos, cneg, no_geo)
    return code, out, st


def _same(a, b):
    (ca, oa, sa), (cb, ob, sb) = a, b
    assert ca == cb == _driver.C_DONE
    assert np.array_equal(sa, sb, equal_nan=True)
    assert oa[0] == ob[0] == 0 and oa[1] == ob[1]
    assert np.array_equal(oa[2], ob[2]) and (oa[3] == ob[3] or oa[3] != oa[3]) and oa[4] == ob[4]


_BIG = np.ones(1 << 19)  # 4 MB: written between requests in the "caches flushed" pass (L2 512 KB here)


def _pass(fn, reqs, hot):
    """CPU µs per request: (each in turn once, each in turn after 4 MB of data written (the caches flushed, as the
    motion stage's Python and path building leave them in an arrival), each ``hot`` times in a row (median))."""
    t0 = _tc()
    for r in reqs:
        fn(r)
    cycled = (_tc() - t0) / len(reqs) / 1e3
    flushed = 0
    for r in reqs:
        _BIG[:] = 1.0
        t0 = _tc()
        fn(r)
        flushed += _tc() - t0
    flushed = flushed / len(reqs) / 1e3
    per = []
    for r in reqs:
        t0 = _tc()
        for _ in range(hot):
            fn(r)
        per.append((_tc() - t0) / hot / 1e3)
    return cycled, flushed, statistics.median(per)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--programs", type=int, default=10)
    ap.add_argument("--segments", type=int, default=10)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--hot", type=int, default=10)
    args = ap.parse_args(argv)
    robot = pitom.load_robot("puma560")
    rng = np.random.default_rng(11)
    programs = [cartesian_program(rng, robot) for _ in range(args.programs)]
    segs = puma_segments(robot, args.segments, kind="line") + puma_segments(robot, args.segments, kind="arc")
    bench_motion.latency(robot, programs[:2])  # warm-up (numba caches)
    b1, b2 = record(robot, programs, segs)
    t0 = time.perf_counter()
    for r in b1[:1]:
        _one(r)
    print(f"pitom {pitom.__file__}; compile of the one-call wrapper {time.perf_counter() - t0:.1f} s wall; "
          f"load {os.getloadavg()[0]:.2f}")
    for r in b1 + b2:
        _same(_two(r), _one(r))
    line = segs[0]
    topp = min(_anchor(robot, line) for _ in range(5))
    res = {}
    for name, reqs in (("benchmark 1 arrivals", b1), ("benchmark 2 default plans", b2)):
        for rep in range(args.reps):
            for form, fn in (("two calls", _two), ("one call", _one)):
                res.setdefault((name, form), []).append(_pass(fn, reqs, args.hot))
    topp = min(topp, min(_anchor(robot, line) for _ in range(5)))
    print(f"TOPP-RA(100) anchor {topp:.1f} µs CPU; load {os.getloadavg()[0]:.2f}")
    for name, reqs in (("benchmark 1 arrivals", b1), ("benchmark 2 default plans", b2)):
        two, one = res[(name, "two calls")], res[(name, "one call")]
        print(f"== {name}: {len(reqs)} requests; µs per request (driver + first round), per alternating rep")
        for i, label in enumerate(("each in turn", "each after a cache flush", f"hot ({args.hot} in a row), median")):
            a = [x[i] for x in two]
            b = [x[i] for x in one]
            print(f"   {label:28s} two calls " + " ".join(f"{x:6.1f}" for x in a)
                  + f" | one call " + " ".join(f"{x:6.1f}" for x in b)
                  + f" | ratio per rep " + " ".join(f"{y / x:.3f}" for x, y in zip(a, b))
                  + f" | median ratio {statistics.median(y / x for x, y in zip(a, b)):.3f}"
                  + f" | TOPP-RA / pair {topp / statistics.median(a):.1f} -> {topp / statistics.median(b):.1f}")


def _anchor(robot, line):
    t0 = _tc()
    toppra_reference(robot, line, gridpoints=100, viscous_passes=0, n_dense=0)
    return (_tc() - t0) / 1e3


if __name__ == "__main__":
    main()
