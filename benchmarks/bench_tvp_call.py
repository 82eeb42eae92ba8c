"""Where the time of one thesis-mode plan goes (issue 13 item 4): one ``plan_segment(robot, path,
mode=PlannerMode.THESIS)`` call on puma560 Cartesian lines and arcs (the segments of benchmark 2,
``bench_tvp.puma_segments``), split into

* ``plan_segment``: the call as a user makes it, the previous call's planner reused (a sequence of segments);
* ``TVPPlanner.plan``: the same on a planner held by the caller;
* the driver alone: ``_driver.plan`` with the same arguments on a fresh copy of the initial state (the compiled
  planner: the path and dynamics kernels, the KLC, the tuning; its dispatch included);
* the Python alone: ``TVPPlanner.plan`` with the driver replaced by a copy of its finished state (validation, the
  state, the output buffers, reading the state, the plan object: no kernel runs);
* the dispatch: a compiled no-op of the driver's 24 arguments;
* the first access of the plan's lazy fields (``report``, ``klc``, ``checkpoint_torque``), paid only by a reader.

The "interference" is ``TVPPlanner.plan`` − driver alone − Python alone: the driver runs slower when Python runs
between its calls than back to back (caches); it is measured, not modelled. Times are thread CPU time
(``time.thread_time_ns``) of loops of ``--calls`` calls, the minimum of ``--reps`` loops per segment, then the
median over the segments, with TOPP-RA(100 grid points, 1 solve; the minimum of 3 per segment, the median over
them) as the anchor in the same run (idle-equivalent: scaled by TOPP-RA's 3.5 ms on an idle machine, as
docs/planning.md does).

Run:  .venv/bin/python benchmarks/bench_tvp_call.py [--segments 10] [--calls 200] [--reps 9]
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

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import pitom  # noqa: E402
from pitom.planning import PlannerMode, TVPPlanner, _driver, plan_segment  # noqa: E402
from pitom.planning.reference import toppra_reference  # noqa: E402

from bench_tvp import puma_segments  # noqa: E402

THESIS = PlannerMode.THESIS
TOPPRA_IDLE_S = 3.5e-3  # TOPP-RA(100) on puma560 on an idle machine (docs/planning.md, benchmark 2)
_tc = time.thread_time_ns


@nb.njit(cache=False)
def _noop24(a, b, c, d, e, f, g, h, i, j, k, l, m, n, o, p, q, r, s, t, u, v, w, x):  # noqa: E741
    return 0


def _loop(fn, calls, reps):
    """Minimum over reps loops of the thread CPU time per call [µs]."""
    best = math.inf
    for _ in range(reps):
        t0 = _tc()
        for _ in range(calls):
            fn()
        best = min(best, (_tc() - t0) / calls / 1e3)
    return best



def _captured(planner, path):
    """The driver's arguments of planner.plan(path) (a rest-to-rest plan: one crossing) and its finished state."""
    got = {}
    inner = _driver.plan

    def spy(*args):
        got["args"] = args
        code = inner(*args)
        got["final"] = args[0].copy()
        return code

    _driver.plan = spy
    try:
        planner.plan(path)
    finally:
        _driver.plan = inner
    st0 = planner._st0.copy()
    st0[_driver.S_COMPILED] = 1.0
    st0[_driver.S_STAGE] = _driver.ST_KNOTS
    return st0, got["args"][1:], got["final"]


def _split(robot, path, calls, reps):
    planner = TVPPlanner(robot, mode=THESIS)
    st0, rest, final = _captured(planner, path)
    inner = _driver.plan
    out = {}
    plan_segment(robot, path, mode=THESIS)
    out["plan_segment"] = _loop(lambda: plan_segment(robot, path, mode=THESIS), calls, reps)
    out["TVPPlanner.plan"] = _loop(lambda: planner.plan(path), calls, reps)
    out["driver alone"] = _loop(lambda: inner(st0.copy(), *rest), calls, reps)

    def finished(st, *args):
        st[:] = final
        return _driver.C_DONE

    _driver.plan = finished
    try:
        out["Python alone"] = _loop(lambda: planner.plan(path), calls, reps)
    finally:
        _driver.plan = inner
    _noop24(st0, *rest)
    out["dispatch (24 args)"] = _loop(lambda: _noop24(st0, *rest), calls, reps)
    for name in ("report", "klc", "checkpoint_torque"):
        plans = [planner.plan(path) for _ in range(calls)]
        t0 = _tc()
        for p in plans:
            getattr(p, name)
        out[f"first plan.{name}"] = (_tc() - t0) / calls / 1e3
    out["interference"] = out["TVPPlanner.plan"] - out["driver alone"] - out["Python alone"]
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--segments", type=int, default=10, help="segments of each kind (default 10)")
    ap.add_argument("--calls", type=int, default=200, help="calls per timed loop (default 200)")
    ap.add_argument("--reps", type=int, default=9, help="loops per segment, the minimum kept (default 9)")
    args = ap.parse_args(argv)
    print(f"pitom {pitom.__version__} ({pitom.__file__}), numpy {np.__version__}, numba {nb.__version__}, "
          f"python {sys.version.split()[0]}, load average {os.getloadavg()[0]:.2f}")
    robot = pitom.load_robot("puma560")
    for kind in ("line", "arc"):
        segs = puma_segments(robot, args.segments, kind=kind)
        rows = [_split(robot, p, args.calls, args.reps) for p in segs]
        topp = statistics.median(_loop(lambda: toppra_reference(robot, p, gridpoints=100, viscous_passes=0,
                                                                n_dense=0), 1, 3) for p in segs)
        scale = TOPPRA_IDLE_S * 1e6 / topp
        print(f"== puma560 Cartesian {kind}s ({len(segs)} segments): median µs per call, CPU (idle-equivalent); "
              f"TOPP-RA(100) {topp:.0f} µs")
        for name in rows[0]:
            m = statistics.median(r[name] for r in rows)
            print(f"  {name:28s} {m:7.2f} ({m * scale:6.2f})")
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
