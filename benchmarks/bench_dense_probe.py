"""Where the default plan's one compiled call goes (issue 11 benchmark 1, issue 13 item 1; task dense1):
``_driver.plan_dense`` = the thesis driver ``_driver.plan`` and, where it is done, the first dense round
``_dense.guarantee_round``.

Records every ``tvp._plan_dense`` call of benchmark 1's arrivals (``bench_motion.latency`` on ``--programs`` seeded
puma560 Cartesian programs) that starts the driver from its first stage and finishes it (C_DONE: the round ran in the
call), its arguments copied at entry; then replays each (the state copied per call; every other array the call
writes before it reads it — checked: each replay's state and round outcome are those of the recorded call):

* ``plan_dense``: the whole call from Python;
* ``plan``: the driver alone (``_driver.plan``, the same arguments);
* ``round``: ``_dense.guarantee_round`` alone from Python on the driver's finished state (as ``plan_dense`` calls it);
* the round's parts in numba loops (no dispatch; ``bench_guarantee.parts``): positions, path (5.3), dynamics (5.4),
  rows and reversals, the rescaling ``solve``; and its counts: sample positions, those evaluated (the rest are the
  driver's dyn-table rows), reversals, path evaluations and DTs of the round.

Each time is thread CPU time (``time.thread_time_ns``), the minimum of ``--reps`` loops of ``--calls`` calls per
request (hot), the median over the requests; ``--turn`` also times one pass over all requests each in turn (the
caches as an arrival leaves them) and prints the mean per request. TOPP-RA(100) on benchmark 2's first line is the
anchor in the same run. For an A/B run this file of this tree with ``PYTHONPATH=<tree>``, alternating.

Run:  [PYTHONPATH=<tree>] .venv/bin/python benchmarks/bench_dense_probe.py [--programs 6] [--calls 20] [--reps 5]
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time

import numpy as np

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, _HERE)
sys.path.insert(0, os.path.join(_HERE, "..", "tests", "motion"))

import pitom  # noqa: E402
from pitom.planning import _dense, _driver, tvp  # noqa: E402

import bench_motion  # noqa: E402
from bench_guarantee import _best, parts  # noqa: E402
from bench_tvp import puma_segments  # noqa: E402
from motion_support import cartesian_program  # noqa: E402

D = _driver
_tc = time.thread_time_ns
N_PLAN = 24  # plan's arguments (the state first); plan_dense's are these, then the round's


def record(robot, programs):
    """The recorded plan_dense calls: argument tuples (arrays copied at entry) of the calls that start at ST_KNOTS
    and return C_DONE, with the state and gout they left."""
    inner = tvp._plan_dense
    got = []

    def spy(*a):
        entry = tuple(x.copy() if isinstance(x, np.ndarray) else x for x in a)
        code = inner(*a)
        if code == D.C_DONE and entry[0][D.S_STAGE] == D.ST_KNOTS:
            got.append((entry, a[0].copy(), a[24].copy()))
        return code

    tvp._plan_dense = spy
    try:
        bench_motion.latency(robot, programs)
    finally:
        tvp._plan_dense = inner
    return got


def _round_args(a, st):
    """guarantee_round's arguments as plan_dense passes them, from plan_dense's arguments a and the finished state."""
    (tau, qd, kp, kg, prm, gs, gq, dp, dg, drv, k, nmin, nsub, vmargin, accept, tighten, free_only, cpos, cneg,
     no_geo) = (a[12], a[13], a[16], a[17], a[18], a[19], a[20], a[21], a[22], a[23], a[25], a[26], a[27], a[28],
                a[29], a[30], a[31], a[32], a[33], a[34])
    return (st[D.S_SH:D.S_SH + 7].copy(), k, nmin, nsub, vmargin, accept, tighten, free_only, tau, qd, cpos, cneg, kp,
            kg, prm, no_geo, gs, gq, dp, dg, drv, a[1], a[2], st[D.S_SV:D.S_SV + 4].copy())


def _anchor(line, robot):
    """TOPP-RA(100) on ``line`` [µs of CPU], the minimum of 5 (bench_motion.toppra_cpu)."""
    return bench_motion.toppra_cpu(robot, line) * 1e6


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--programs", type=int, default=6)
    ap.add_argument("--calls", type=int, default=20)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--max", type=int, default=60, help="requests replayed at most (evenly spaced)")
    ap.add_argument("--turn", action="store_true")
    ap.add_argument("--no-parts", action="store_true")
    args = ap.parse_args(argv)
    robot = pitom.load_robot("puma560")
    rng = np.random.default_rng(11)
    programs = [cartesian_program(rng, robot) for _ in range(args.programs)]
    bench_motion.latency(robot, programs[:1])  # warm-up (numba caches)
    reqs = record(robot, programs)
    n_all = len(reqs)
    reqs = reqs[:: max(1, math.ceil(n_all / args.max))]
    line = puma_segments(robot, 1, kind="line")[0]
    topp = _anchor(line, robot)
    t_pd, t_plan, t_round, n_dt, n_path = [], [], [], [], []
    rargs = []
    for entry, st_done, gout in reqs:
        a = entry
        st0 = a[0]
        # the replay is the recorded call: the same state and round outcome
        st = st0.copy()
        g = a[24].copy()
        assert D.plan_dense(st, *a[1:24], g, *a[25:]) == D.C_DONE
        assert np.array_equal(st, st_done, equal_nan=True) and np.array_equal(g, gout, equal_nan=True)
        ra = _round_args(a, st)
        rargs.append(ra)
        n_dt.append(g[D.G_NDT])
        n_path.append(g[D.G_NPATH])
        t_pd.append(_best(lambda: D.plan_dense(st0.copy(), *a[1:24], g, *a[25:]), args.calls, args.reps))
        t_plan.append(_best(lambda: D.plan(st0.copy(), *a[1:24]), args.calls, args.reps))
        t_round.append(_best(lambda: _dense.guarantee_round(*ra), args.calls, args.reps))
    topp = min(topp, _anchor(line, robot))
    print(f"pitom {pitom.__file__}; load {os.getloadavg()[0]:.2f}; TOPP-RA(100) {topp:.0f} µs CPU")
    print(f"   {n_all} plan_dense calls recorded (from ST_KNOTS to C_DONE), {len(reqs)} replayed")
    for name, t in (("plan_dense", t_pd), ("plan (driver alone)", t_plan), ("guarantee_round alone", t_round)):
        m = statistics.median(t)
        print(f"   {name:24s} median {m:7.1f} µs  mean {np.mean(t):7.1f} µs  TOPP-RA/it {topp / m:6.1f}")
    d = [x - y for x, y in zip(t_pd, t_plan)]
    print(f"   plan_dense − plan per request: median {statistics.median(d):.1f} µs; round's path evaluations median "
          f"{statistics.median(n_path):.0f}, DTs median {statistics.median(n_dt):.0f}")
    if args.turn:
        for name, fn in (("plan_dense", lambda e: D.plan_dense(e[0][0].copy(), *e[0][1:24], e[0][24].copy(),
                                                               *e[0][25:])),
                         ("plan", lambda e: D.plan(e[0][0].copy(), *e[0][1:24]))):
            best = math.inf
            for _ in range(args.reps):
                t0 = _tc()
                for e in reqs:
                    fn(e)
                best = min(best, (_tc() - t0) / len(reqs))
            print(f"   in turn: {name:12s} {best / 1e3:7.1f} µs per request")
    if args.no_parts:
        return
    ps = [parts(c) for c in rargs]
    keys = ("positions", "path", "dynamics", "rows", "solve")
    tot = sum(statistics.median([p[k] for p in ps]) for k in keys)
    print("   the round's parts in numba loops (no dispatch), median over the requests [µs]: "
          + ", ".join(f"{k} {statistics.median([p[k] for p in ps]):.2f}" for k in keys) + f" (sum {tot:.1f})")
    print(f"   positions {statistics.median([p['n_pos'] for p in ps]):.0f}, evaluated "
          f"{statistics.median([p['n_eval'] for p in ps]):.0f}, reversals mean {np.mean([p['n_rev'] for p in ps]):.2f}")


if __name__ == "__main__":
    main()
