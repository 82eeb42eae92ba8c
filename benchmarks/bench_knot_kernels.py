"""Per-kernel cost of the thesis mode's joint-speed bound and of the ramp check (task roots, issue 13 item 4):
``_dense.knot_rows`` + ``_dense.speed_bound`` (what the driver's ``_knot_speed`` runs once per plan) and
``_core.ramp_excess`` — both on benchmark 2's puma560 Cartesian lines and arcs (``bench_tvp.puma_segments``,
``--segments`` of each), their inputs rebuilt from each thesis plan (the KLC knots with f', f'' there, f' and f''
at s_a and s_c, the plan's shape; the ramps of the plan against its own KLC), timed in numba loops (thread CPU
time per call, the minimum of ``--reps`` loops of ``--calls`` calls per segment, the median over the segments).
``ramp_excess`` is timed twice: as the plan calls it (every piece settled by its Bernstein bound on these
segments) and with ``tol = −inf`` (every piece maximised exactly: the root finding, np.roots on main). TOPP-RA(100)
runs in the same process as the anchor (its median per segment; ratios printed).

Run (A/B: the same script, two trees):
    PYTHONPATH=<tree> .venv/bin/python benchmarks/bench_knot_kernels.py [--segments 10] [--calls 2000] [--reps 7]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numba as nb
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import pitom  # noqa: E402
from pitom.planning import PlannerMode, _core, _dense, plan_segment  # noqa: E402
from pitom.planning.klc import BERNSTEIN  # noqa: E402
from pitom.planning.reference import toppra_reference  # noqa: E402

from bench_tvp import puma_segments  # noqa: E402

_NSUB = 16  # as _driver._KNOT_NSUB


@nb.njit(cache=False)
def _loop_speed(calls, ks, kd, kdd, sh, fa, fa2, fc, fc2, qd):
    acc = 0.0
    for _ in range(calls):
        rs, rph, F1, F2 = _dense.knot_rows(ks, kd, kdd, sh[5], fa, fa2, sh[6], fc, fc2)
        acc += _dense.speed_bound(sh, rs, rph, F1, F2, qd, _NSUB)
    return acc


@nb.njit(cache=False)
def _loop_ramp(calls, knots, coef, bern, sh, tol):
    acc = 0.0
    u0, uf = sh[0] * sh[0], sh[1] * sh[1]
    for _ in range(calls):
        if sh[5] > 0.0:
            acc += _core.ramp_excess(knots, coef, bern, 0.0, sh[5], u0, 2 * sh[2], tol)[0]
        if sh[6] < 1.0:
            acc += _core.ramp_excess(knots, coef, bern, sh[6], 1.0, uf - 2 * sh[3] * (1.0 - sh[6]), 2 * sh[3], tol)[0]
    return acc


def _best(fn, calls, reps):
    best = np.inf
    for _ in range(reps):
        t0 = time.thread_time_ns()
        fn()
        best = min(best, (time.thread_time_ns() - t0) / calls)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--segments", type=int, default=10)
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--reps", type=int, default=7)
    args = ap.parse_args()
    print(pitom.__file__)
    robot = pitom.load_robot("puma560")
    qd = np.array(robot.limits.qd_max, dtype=float)
    rows = {"knot_rows + speed_bound": [], "ramp_excess (as planned)": [], "ramp_excess (tol = -inf)": []}
    anchor = []
    for kind in ("line", "arc"):
        for p in puma_segments(robot, args.segments, kind=kind):
            plan = plan_segment(robot, p, mode=PlannerMode.THESIS)
            klc = plan.klc
            ks = np.ascontiguousarray(klc._k, dtype=float)
            _, kd, kdd = p.evaluate(ks)
            sh = np.array([plan.sd0, plan.sdf, plan.sdd_start, plan.sdd_end, plan.sd_cruise, plan.s_a, plan.s_c])
            _, fa, fa2 = p.evaluate(plan.s_a)
            _, fc, fc2 = p.evaluate(plan.s_c)
            kd, kdd = np.ascontiguousarray(kd), np.ascontiguousarray(kdd)
            a = (ks, kd, kdd, sh, np.ascontiguousarray(fa), np.ascontiguousarray(fa2), np.ascontiguousarray(fc),
                 np.ascontiguousarray(fc2), qd)
            coef = np.ascontiguousarray(klc._c)
            tol = 1e-12 * (1.0 + plan.sd_cruise ** 2) + 1e-12
            _loop_speed(1, *a)
            _loop_ramp(1, ks, coef, BERNSTEIN, sh, tol)
            _loop_ramp(1, ks, coef, BERNSTEIN, sh, -np.inf)
            c = args.calls
            rows["knot_rows + speed_bound"].append(_best(lambda: _loop_speed(c, *a), c, args.reps))
            rows["ramp_excess (as planned)"].append(_best(lambda: _loop_ramp(c, ks, coef, BERNSTEIN, sh, tol), c,
                                                          args.reps))
            rows["ramp_excess (tol = -inf)"].append(_best(lambda: _loop_ramp(c, ks, coef, BERNSTEIN, sh, -np.inf),
                                                          c, args.reps))
            t = []
            for _ in range(3):
                t0 = time.thread_time_ns()
                toppra_reference(robot, p, gridpoints=100, viscous_passes=0, n_dense=11)
                t.append(time.thread_time_ns() - t0)
            anchor.append(min(t))
    top = statistics.median(anchor)
    print(f"TOPP-RA(100) median {top / 1e3:.0f} us per segment ({2 * args.segments} segments)")
    for name, v in rows.items():
        m = statistics.median(v)
        print(f"  {name:26s} median {m:8.0f} ns per plan  (TOPP-RA / it {top / m:9.0f} x)")


if __name__ == "__main__":
    main()
