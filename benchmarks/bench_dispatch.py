"""What the dispatch of the default plan's compiled call costs by its argument count (issue 11 benchmark 1, task lat12):
``tvp._plan_dense`` (= ``_driver.plan_dense``) takes 35 arguments, 28 of them arrays; a numba dispatcher types every
argument and unboxes every array (a MemInfo made and freed per array) before the compiled code runs.

Records the first ``tvp._plan_dense`` call of benchmark 1's arrivals (``bench_motion.latency`` on one seeded puma560
program; the very argument objects, not copies: their flags and types decide the dispatcher's route), then times
no-op kernels (``return 0``, compiled once here, no cache) called from Python with

* ``all``: the same 35 arguments;
* ``flat``: the arguments of the first ``tvp._plan_dense_flat`` call of the same arrivals (15: the planner's flat
  buffer, its layout and output buffer, k, the KLC's knots and grid, the path's 5 and the dynamics' 3 kernel arrays,
  Coulomb's 2; ``_driver.plan_dense_flat``, lat12), where the tree has it;
* ``ten``: 10 of plan_dense's arrays (what packing the KLC buffers and the dynamics' constants too would leave);
* ``one``: its first array alone (the dispatch floor);

each hot (a loop of ``--calls`` calls, the minimum of ``--reps`` loops) and one call at a time after reading a buffer
of ``--thrash`` bytes (the caches as other work leaves them: 1 MiB ≈ this machine's L2 per core, 32 MiB its L3;
median of ``--cold`` calls). Thread CPU time (``time.thread_time_ns``), ns per call. No pitom code is changed or
timed here: it bounds what a packed entry of ``_driver.plan_dense`` could save (docs/motion.md section 8, lat12).

Run:  .venv/bin/python benchmarks/bench_dispatch.py [--calls 20000] [--reps 5] [--cold 400] [--thrash 1048576 33554432]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numba as nb
import numpy as np

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, _HERE)
sys.path.insert(0, os.path.join(_HERE, "..", "tests", "motion"))

import pitom  # noqa: E402
from pitom.planning import tvp  # noqa: E402

import bench_motion  # noqa: E402
from motion_support import cartesian_program  # noqa: E402

_tc = time.thread_time_ns


def first_call_args(name="_plan_dense"):
    """The argument tuple of the first ``tvp.<name>`` call inside benchmark 1's arrivals (the objects themselves; a
    spy on ``_plan_dense`` turns the flat route off: TVPPlanner._run takes it only while that name is the driver's)."""
    robot = pitom.load_robot("puma560")
    rng = np.random.default_rng(11)
    programs = [cartesian_program(rng, robot) for _ in range(1)]
    inner, got = getattr(tvp, name), []

    def spy(*a):
        if not got:
            got.append(a)
        return inner(*a)

    setattr(tvp, name, spy)
    try:
        bench_motion.latency(robot, programs)
    finally:
        setattr(tvp, name, inner)
    return got[0]


def noop(n):
    """A compiled no-op kernel of n arguments (returns 0)."""
    ns: dict = {}
    names = ", ".join(f"a{i}" for i in range(n))
    exec(f"def f({names}):\n    return 0\n", ns)  # noqa: S102 (a fixed source of n names)
    return nb.njit(ns["f"])


def hot(fn, args, calls, reps):
    best = None
    for _ in range(reps):
        t = _tc()
        for _ in range(calls):
            fn(*args)
        dt = (_tc() - t) / calls
        best = dt if best is None else min(best, dt)
    return best


def cold(fn, args, buf, n):
    ts = []
    for _ in range(n):
        buf.sum()  # (reads the buffer: evicts what the call would find in the caches)
        t = _tc()
        fn(*args)
        ts.append(_tc() - t)
    return float(np.median(ts))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=20000)
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--cold", type=int, default=400)
    ap.add_argument("--thrash", type=int, nargs="*", default=[1 << 20, 32 << 20])
    args = ap.parse_args(argv)
    a = first_call_args()
    arrays = [x for x in a if isinstance(x, np.ndarray)]
    print(f"tvp._plan_dense's first call in benchmark 1's arrivals: {len(a)} arguments, {len(arrays)} arrays "
          f"({sum(not x.flags.writeable for x in arrays)} read-only, "
          f"{sum(not x.flags.c_contiguous for x in arrays)} not C-contiguous), {len(a) - len(arrays)} scalars")
    cases = {"all": (noop(len(a)), a)}
    if hasattr(tvp, "_plan_dense_flat"):
        f = first_call_args("_plan_dense_flat")
        cases["flat"] = (noop(len(f)), f)
    cases.update(ten=(noop(10), tuple(arrays[:10])), one=(noop(1), (arrays[0],)))
    for fn, fa in cases.values():
        fn(*fa)  # (compiled here, outside the timings)
    t0 = time.strftime("%H:%M:%S", time.gmtime())
    rows = {name: [hot(fn, fa, args.calls, args.reps)] for name, (fn, fa) in cases.items()}
    for size in args.thrash:
        buf = np.ones(max(size // 8, 1))
        for name, (fn, fa) in cases.items():
            rows[name].append(cold(fn, fa, buf, args.cold))
    heads = ["hot"] + [f"after {size / 2 ** 20:g} MiB" for size in args.thrash]
    print(f"no-op dispatch, ns per call (thread CPU, {t0}–{time.strftime('%H:%M:%S', time.gmtime())} UTC):")
    print("  " + "".join(f"{h:>16}" for h in ["arguments"] + heads))
    for name, vals in rows.items():
        n = len(cases[name][1])
        print("  " + f"{name + ' (' + str(n) + ')':>16}" + "".join(f"{v:16.0f}" for v in vals))
    for other in ("flat", "ten"):
        if other in rows:
            print("  " + f"{'all − ' + other:>16}" + "".join(f"{x - y:16.0f}" for x, y in zip(rows["all"], rows[other])))


if __name__ == "__main__":
    main()
