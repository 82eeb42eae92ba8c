"""Where a state-to-state thesis-mode plan spends its time (issue 13 item 4): the requests of benchmark 2's
"state to state" comparison (``bench_tvp.state_speeds``: ṡ_0, ṡ_f at half the velocity limit curve (5.7) at the
ends, or the lower ones the planner's torque check keeps) on puma560 Cartesian lines and arcs
(``bench_tvp.puma_segments``), each against the rest-to-rest request of the same segment, split as
``bench_tvp_call.py`` splits a call:

* ``plan_segment``: the call as a user makes it (the previous call's planner reused);
* ``TVPPlanner.plan``: the same on a planner held by the caller;
* the driver alone: ``_driver.plan`` with the same arguments on a fresh copy of the state it was called with;
* the Python alone: ``TVPPlanner.plan`` with the driver replaced by a copy of its finished state;
* the driver's stages: the driver resumed at the entry of each stage, on the state it had there (rebuilt from
  the finished state, the same floats: checked — every resumed run ends in the finished state bit for bit), so
  the time of a stage is the difference of two resumes: the knots (5.2.1.1: path at 5 knots, (5.7), the spline,
  the 2 boundary DTs), the shape (5.9)–(5.13) with its lowering if any, the ramp prediction, tuning step 1 (the DT
  at s_a, (5.23)–(5.27) there, the last ramp, the DT at s_c), the final tuning (5.20)–(5.27) and the final stage
  (the joint-speed bound between the knots (5.5), the phase times, the checkpoints; the dispatch of a resume
  and the driver's scratch included: the "final" column is one whole resume);
* what the request reached: the lowering (``_lower.lower``) or not, the tuning cases of step 1 and of the final
  tuning (none, fixed boundary (5.23)/(5.24), free boundary (5.25)), the joint-speed bound's lowering, the driver
  calls.

Times are thread CPU time (``time.thread_time_ns``) of loops of ``--calls`` calls, the minimum of ``--reps`` loops
per request, then the median over the segments, with TOPP-RA(100 grid points, 1 solve) as the anchor in the same run
(idle-equivalent: scaled by TOPP-RA's 3.5 ms on an idle machine, as docs/planning.md does).

Run:  .venv/bin/python benchmarks/bench_tvp_s2s.py [--segments 10] [--calls 100] [--reps 5]
"""

from __future__ import annotations

import argparse
import collections
import os
import statistics
import sys

import numba as nb
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import pitom  # noqa: E402
from pitom.planning import PlannerMode, TVPPlanner, _core, _driver, plan_segment  # noqa: E402
from pitom.planning import _lower as _lowerk  # noqa: E402
from pitom.planning.reference import toppra_reference  # noqa: E402

from bench_tvp import puma_segments, state_speeds  # noqa: E402
from bench_tvp_call import _loop  # noqa: E402  (the same timing loop)

THESIS = PlannerMode.THESIS
TOPPRA_IDLE_S = 3.5e-3  # TOPP-RA(100) on puma560 on an idle machine (docs/planning.md, benchmark 2)
D = _driver
STAGES = ("knots", "shape", "predict", "tune", "tune_c", "final")
_CASE = {0: "none", 1: "fixed", 2: "free", 3: "error"}


def _capture(planner, path, sd0, sdf):
    """planner.plan(path, sd0, sdf) with the driver spied on: the codes of its calls, the state and arguments of its
    last call (the state copied at entry) and the finished state."""
    got = {"codes": []}
    inner = D.plan

    def spy(*args):
        got["st_in"] = args[0].copy()
        got["args"] = args
        code = inner(*args)
        got["codes"].append(code)
        got["final"] = args[0].copy()
        return code

    D.plan = spy
    try:
        planner.plan(path, sd0, sdf)
    finally:
        D.plan = inner
    return got


def _entry_states(got):
    """The state at the entry of each stage of the last driver call (see the module docstring), or None where it
    cannot be rebuilt (a request the driver did not start at ST_KNOTS, or whose shape stage lowered)."""
    st_in, F, args = got["st_in"], got["final"], got["args"]
    if st_in[D.S_STAGE] != D.ST_KNOTS:
        return None
    tab, xs, knots, coef, crit, tau = args[1], args[11], args[5], args[7], args[8], args[12]
    out = {"knots": st_in.copy()}
    s = F.copy()
    s[D.S_SD0], s[D.S_SDF] = st_in[D.S_SD0], st_in[D.S_SDF]
    s[D.S_NEV], s[D.S_NDT], s[D.S_NPATH] = 0.0, 2.0, st_in[D.S_NPATH]
    s[D.S_STAGE] = D.ST_SHAPE
    out["shape"] = s
    # the shape stage's output as the driver computes it (no lowering: else None for the later stages)
    sd0, sdf, vmax = st_in[D.S_SD0], st_in[D.S_SDF], st_in[D.S_SD_MAX]
    bt = np.ascontiguousarray(tab[0::3, :4])
    values = args[6]
    k2, k2s, nsl = _core.klc_grid(xs, knots, coef)
    cv = crit[:int(F[D.S_NCRIT])]
    low = sd0 > vmax or sdf > vmax or sd0 > values[0] or sdf > values[-1]
    if not low:
        low = (_core.feasible_speed(bt, 0, tau, sd0, np.nan) < sd0 or _core.feasible_speed(bt, 1, tau, sdf, np.nan) < sdf)
    if not low:
        sts, _, _, _, o6 = _core.shape(sd0, sdf, bt, tau, np.array([np.nan, np.nan, vmax]), xs, k2, k2s, nsl, knots,
                                       coef, cv, D._BERN)
        low = sts != _core.SH_OK or ((sd0 > 0.0 or sdf > 0.0) and not o6[2] > 0.0 and 0.0 < o6[3] and o6[4] < 1.0)
    nlow = sum(1 for r in got["args"][3][:int(F[D.S_NEV])] if r[0] >= _lowerk.E_SD_MAX)
    if low:
        return out, True, nlow
    s = F.copy()
    s[D.S_SH:D.S_SH + 7] = (sd0, sdf, o6[0], o6[1], o6[2], o6[3], o6[4])
    s[D.S_KIND] = o6[5]
    s[D.S_CAP0] = s[D.S_CAP1] = np.nan
    s[D.S_NEV] = 0.0
    s[D.S_STAGE] = D.ST_PREDICT
    out["predict"] = s
    s = F.copy()
    s[D.S_SH:D.S_SH + 7] = F[D.S_SH0:D.S_SH0 + 7]
    s[D.S_NEV] = 0.0
    s[D.S_STAGE] = D.ST_TUNE
    out["tune"] = s
    s = F.copy()
    s[D.S_STAGE] = D.ST_TUNE_C
    out["tune_c"] = s
    s = F.copy()
    s[D.S_SH:D.S_SH + 7] = F[D.S_TUNED:D.S_TUNED + 7]
    s[D.S_STAGE] = D.ST_FINAL
    out["final"] = s
    return out, False, nlow


def _check_resumes(entries, got):
    """Every resumed run ends where the real one did (the shape, the times, the checkpoints), bit for bit."""
    F, rest = got["final"], got["args"][1:]
    keep = [D.S_TA, D.S_TC, D.S_TF, D.S_A1, D.S_A2, *range(D.S_SH, D.S_SH + 7), *range(D.S_TUNED, D.S_TUNED + 7),
            D.S_CASE, D.S_NCP]
    cp_ref = rest[3].copy()
    for name, st in entries.items():
        s = st.copy()
        code = D.plan(s, *rest)
        if code != D.C_DONE or s[keep].tolist() != F[keep].tolist() or rest[3].tolist() != cp_ref.tolist():
            raise AssertionError(f"the resume at {name} does not end in the finished state (code {code})")


def _split(robot, path, sd0, sdf, calls, reps):
    planner = TVPPlanner(robot, mode=THESIS)
    got = _capture(planner, path, sd0, sdf)
    rest, final = got["args"][1:], got["final"]
    F = final
    inner = D.plan
    out = {}
    info = {"codes": tuple(got["codes"]), "case_a": _CASE[int(F[D.S_CASE_A])], "case": _CASE[int(F[D.S_CASE])],
            "fallback": bool(F[D.S_FALLBACK]), "knot_event": False, "lowered": False}
    ev = got["args"][3][:int(F[D.S_NEV])]
    info["knot_event"] = any(r[0] in (D.E_KNOT_CRUISE, D.E_KNOT_FREE) for r in ev)
    info["free_event"] = any(r[0] in (D.E_FREE_SA, D.E_FREE) for r in ev)
    plan_segment(robot, path, sd0, sdf, mode=THESIS)
    out["plan_segment"] = _loop(lambda: plan_segment(robot, path, sd0, sdf, mode=THESIS), calls, reps)
    out["TVPPlanner.plan"] = _loop(lambda: planner.plan(path, sd0, sdf), calls, reps)
    st_in = got["st_in"]
    out["driver alone"] = _loop(lambda: inner(st_in.copy(), *rest), calls, reps)

    def finished(st, *args):
        st[:] = final
        return D.C_DONE

    D.plan = finished
    try:
        out["Python alone"] = _loop(lambda: planner.plan(path, sd0, sdf), calls, reps)
    finally:
        D.plan = inner
    out["interference"] = out["TVPPlanner.plan"] - out["driver alone"] - out["Python alone"]
    got_e = _entry_states(got)
    res = {}
    if got_e is not None:
        entries, low, nlow = got_e
        info["lowered"] = low
        info["lowering rows"] = nlow
        _check_resumes(entries, got)
        for name, st in entries.items():
            res[name] = _loop(lambda: inner(st.copy(), *rest), calls, reps)
        names = [n for n in STAGES if n in res]
        for a, b in zip(names, names[1:]):
            out[f"stage {a}"] = res[a] - res[b]
        out[f"stage {names[-1]}"] = res[names[-1]]
    return out, info


def _table(rows_r, rows_s, scale):
    names = list(dict.fromkeys([*rows_r[0], *rows_s[0]]))
    print(f"  {'':28s} {'rest to rest':>16s} {'state to state':>16s} {'s2s - r2r':>16s}")
    for name in names:
        a = [r[name] for r in rows_r if name in r]
        b = [r[name] for r in rows_s if name in r]
        d = [rs[name] - rr[name] for rr, rs in zip(rows_r, rows_s) if name in rr and name in rs]
        f = lambda x: f"{statistics.median(x):7.2f} ({statistics.median(x) * scale:5.2f})" if x else " " * 15  # noqa: E731
        print(f"  {name:28s} {f(a):>16s} {f(b):>16s} {f(d):>16s}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--segments", type=int, default=10, help="segments of each kind (default 10)")
    ap.add_argument("--calls", type=int, default=100, help="calls per timed loop (default 100)")
    ap.add_argument("--reps", type=int, default=5, help="loops per request, the minimum kept (default 5)")
    ap.add_argument("--kinds", default="line,arc")
    args = ap.parse_args(argv)
    print(f"pitom {pitom.__version__} ({pitom.__file__}), numpy {np.__version__}, numba {nb.__version__}, "
          f"python {sys.version.split()[0]}, load average {os.getloadavg()[0]:.2f}")
    robot = pitom.load_robot("puma560")
    for kind in args.kinds.split(","):
        segs = puma_segments(robot, args.segments, kind=kind)
        rows_r, rows_s, infos = [], [], collections.Counter()
        for p in segs:
            sd0, sdf, _ = state_speeds(robot, p)
            r, _ = _split(robot, p, 0.0, 0.0, args.calls, args.reps)
            s, info = _split(robot, p, sd0, sdf, args.calls, args.reps)
            rows_r.append(r)
            rows_s.append(s)
            for k, v in info.items():
                infos[(k, v)] += 1
        topp = statistics.median(_loop(lambda: toppra_reference(robot, p, gridpoints=100, viscous_passes=0,
                                                                n_dense=0), 1, 3) for p in segs)
        scale = TOPPRA_IDLE_S * 1e6 / topp
        print(f"== puma560 Cartesian {kind}s ({len(segs)} segments): median µs per call, CPU (idle-equivalent); "
              f"TOPP-RA(100) {topp:.0f} µs")
        _table(rows_r, rows_s, scale)
        print("  state-to-state requests: " + ", ".join(f"{k}={v}: {n}" for (k, v), n in sorted(infos.items(),
                                                                                                 key=str)))
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
