"""NRT allocations and the driver's time per thesis-mode plan (issue 13 item 4, task nrt): benchmark 2's
state-to-state requests (``bench_tvp.state_speeds``) on puma560 Cartesian lines and arcs (``bench_tvp.puma_segments``),
each planned once with the driver spied on (its arguments and entry state kept), then

* NRT allocations per driver call (``NUMBA_NRT_STATS=1``, set by this script before numba is imported;
  ``numba.core.runtime.rtsys.get_allocation_stats()``: the meminfo allocations of one call, the median over the
  segments, and their sum);
* the driver alone: ``_driver.plan`` on a fresh copy of the entry state, thread CPU time, the minimum of ``--reps``
  loops of ``--calls`` calls, the median over the segments;
* ``plan_segment`` (thesis mode) in the same way (the ratios against Ruckig: ``bench_tvp.py --part 2``).

For A/B: run this tree's script with ``PYTHONPATH`` at either tree, alternating.

Run:  .venv/bin/python benchmarks/bench_nrt.py [--segments 10] [--calls 100] [--reps 5]
"""

from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NRT_STATS", "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402

import numba as nb  # noqa: E402
import numpy as np  # noqa: E402
from numba.core.runtime import rtsys  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import pitom  # noqa: E402
from pitom.planning import PlannerMode, TVPPlanner, _driver, plan_segment  # noqa: E402

from bench_tvp import puma_segments, state_speeds  # noqa: E402
from bench_tvp_call import _loop  # noqa: E402  (the same timing loop)
from bench_tvp_s2s import _capture  # noqa: E402  (the driver's arguments and entry state of a plan)

THESIS = PlannerMode.THESIS
D = _driver
def _allocs(fn):
    a0 = rtsys.get_allocation_stats()
    fn()
    a1 = rtsys.get_allocation_stats()
    return a1.alloc - a0.alloc, a1.mi_alloc - a0.mi_alloc


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--segments", type=int, default=10)
    ap.add_argument("--calls", type=int, default=100)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--kinds", default="line,arc")
    args = ap.parse_args(argv)
    print(f"pitom ({pitom.__file__}), numba {nb.__version__}, load average {os.getloadavg()[0]:.2f}")
    robot = pitom.load_robot("puma560")
    for kind in args.kinds.split(","):
        segs = puma_segments(robot, args.segments, kind=kind)
        n_alloc, n_mi, t_drv, t_ps = [], [], [], []
        for p in segs:
            sd0, sdf, _ = state_speeds(robot, p)
            planner = TVPPlanner(robot, mode=THESIS)
            got = _capture(planner, p, sd0, sdf)
            st_in, rest = got["st_in"], got["args"][1:]
            D.plan(st_in.copy(), *rest)  # warm
            a, m = _allocs(lambda: D.plan(st_in.copy(), *rest))
            n_alloc.append(a)
            n_mi.append(m)
            t_drv.append(_loop(lambda: D.plan(st_in.copy(), *rest), args.calls, args.reps))
            plan_segment(robot, p, sd0, sdf, mode=THESIS)
            t_ps.append(_loop(lambda: plan_segment(robot, p, sd0, sdf, mode=THESIS), args.calls, args.reps))
        print(f"== puma560 Cartesian {kind}s ({len(segs)}), state to state: NRT allocations per driver call "
              f"median {statistics.median(n_alloc):.0f} (sum {sum(n_alloc)}; meminfo {statistics.median(n_mi):.0f}),"
              f" driver alone {statistics.median(t_drv):.1f} µs, plan_segment {statistics.median(t_ps):.1f} µs")
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
