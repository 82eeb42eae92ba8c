"""Benchmarks of the online TVP planner (pitom.planning.plan_segment) against TOPP-RA, in one run.

1. The seed's single-segment study (Section 5.4, Figure 5.12/5.13) on planar2 (horizontal, G = 0) and on
   planar2-vertical: 44 segments from one start pose (24 joint lines, 20 quadratic joint Béziers, zero
   boundary speeds): R_v, R_τ, R_p (5.33)–(5.35) per family (mean ± std) of the thesis' mode, worst torque
   violation of the thesis' and the default mode, and the motion-time ratio T_pitom / T_TOPP-RA per
   segment (median, max) per family: thesis (≤ 4 DT), thesis with boundary_slopes (≤ 6 DT), default.
2. Planning time per segment on puma560 Cartesian lines and arcs (the path evaluations, i.e. the IK,
   included), median over the segments, thesis' mode and default (guaranteed) mode, with TOPP-RA (100
   grid points) and Ruckig's 6-DOF state-to-state solve (q̇_max of the robot, 10 rad/s², 100 rad/s³: only its
   computing time is compared) on the same segments in the same run (CPU time of the process: the machine is
   shared), and the DT/JT counts. Ruckig twice: rest to rest between the segment's end configurations (the
   planner at zero boundary speeds), and state to state with the joint velocities f'(0) ṡ_0, f'(1) ṡ_f of
   boundary speeds at half the velocity limit curve, or the lower ones the planner's torque check gives (the
   planner with the same ṡ_0, ṡ_f): Ruckig's general case costs about twice its rest-to-rest one. Ruckig is timed
   in loops of LOOP_CALLS calls (hot caches), the planner per single call (after WARM untimed ones, between the
   other variants: colder); the state-to-state comparison is also printed like for like, both in loops and both
   per single call.
   Ruckig comes with the ``bench`` extra (``pip install -e '.[bench]'``, done by ``make .venv/.installed``).

Run:  .venv/bin/python benchmarks/bench_tvp.py            (add --quick for fewer puma segments)
Prints ratios; absolute times are printed for information only.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

import pitom
from pitom.path import CartesianArc, CartesianLine, JointBezier, JointLine
from pitom.planning import PlannerMode, TuningMode, TVPPlanner, performance_measures, plan_segment
from pitom.planning.reference import toppra_reference


def planar2_targets(robot):
    """24 TCP targets on a polar grid around the base (3 radii × 8 directions), elbow branch of the start pose."""
    a1, a2 = 0.72, 1.2
    T = robot.fk(np.zeros(2))
    assert abs(T[0, 3] - (a1 + a2)) < 1e-9, "planar2 link lengths changed"
    out = []
    for rad in (0.85, 1.3, 1.75):
        for k in range(8):
            ang = -np.pi + (k + 0.5) * 2 * np.pi / 8
            x, y = rad * np.cos(ang), rad * np.sin(ang)
            c2 = (x * x + y * y - a1 * a1 - a2 * a2) / (2 * a1 * a2)
            q2 = np.arccos(np.clip(c2, -1, 1))  # elbow as the start pose (q2 > 0)
            q1 = np.arctan2(y, x) - np.arctan2(a2 * np.sin(q2), a1 + a2 * np.cos(q2))
            q1 = (q1 + np.pi) % (2 * np.pi) - np.pi
            q = np.array([q1, q2])
            assert np.allclose(robot.fk(q)[:2, 3], [x, y], atol=1e-9)
            out.append(q)
    return out


def planar2_segments(robot):
    q0 = np.array(robot.configurations["start"], dtype=float)
    targets = planar2_targets(robot)
    lines = [JointLine(q0, q1) for q1 in targets]
    curves = []
    for k, q1 in enumerate(targets[:20] if len(targets) >= 20 else targets):
        d = q1 - q0
        n = np.array([-d[1], d[0]])
        side = 1.0 if k % 2 == 0 else -1.0
        mid = 0.5 * (q0 + q1) + side * 0.35 * n  # control point off the chord by 0.35 |Δq|
        mid = np.clip(mid, robot.limits.q_min + 0.05, robot.limits.q_max - 0.05)
        curves.append(JointBezier([q0, mid, q1]))
    return lines, curves


def study_planar2(name="planar2"):
    """Benchmark 1 on one arm: the thesis' planner (PlannerMode.THESIS, ≤ 4 DT), the same with
    boundary_slopes (≤ 6 DT) and the default mode (the dense guarantee), each against TOPP-RA(100)."""
    robot = pitom.load_robot(name)
    lines, curves = planar2_segments(robot)
    print(f"== 1. {name} single-segment study (44 segments, zero boundary speeds, start pose 'start')")
    rows = {}
    for fam, paths in (("lines", lines), ("curves", curves)):
        res = {k: [] for k in ("Rv", "Rt", "Rp", "Rt_def", "ratio", "ratio_def", "ratio_slo", "Rt_slo", "dt_slo",
                               "ref_viol", "dt", "jt", "dt_def", "Rv_def")}
        for p in paths:
            plan = plan_segment(robot, p, mode=PlannerMode.THESIS)
            slo = plan_segment(robot, p, boundary_slopes=True, mode=PlannerMode.THESIS)  # 2 more DT
            dfl = plan_segment(robot, p)  # the default: the dense guarantee
            ref = toppra_reference(robot, p, gridpoints=100, viscous_passes=2)
            pm = performance_measures(robot, p, plan, n=4001)
            pd = performance_measures(robot, p, dfl, n=4001)
            res["Rv"].append(pm.R_v)
            res["Rt"].append(pm.R_tau)
            res["Rp"].append(pm.R_p)
            res["Rt_def"].append(pd.R_tau)
            res["Rv_def"].append(pd.R_v)
            res["ratio"].append(plan.duration / ref.duration)
            res["ratio_def"].append(dfl.duration / ref.duration)
            res["ratio_slo"].append(slo.duration / ref.duration)
            res["Rt_slo"].append(performance_measures(robot, p, slo, n=4001).R_tau)
            res["dt_slo"].append(slo.dynamics_evaluations)
            res["ref_viol"].append(ref.torque_ratio)
            res["dt"].append(plan.dynamics_evaluations)
            res["dt_def"].append(dfl.dynamics_evaluations)
            res["jt"].append(plan.jacobian_evaluations)
        rows[fam] = res
        f = lambda a: f"{100 * np.mean(a):5.1f} ± {100 * np.std(a):4.1f} %"  # noqa: E731
        print(f"  {fam:6s} (n={len(paths)}) THESIS: R_v {f(res['Rv'])}, R_tau {f(res['Rt'])}, R_p {f(res['Rp'])}; "
              f"DT max {max(res['dt'])}, JT max {max(res['jt'])}")
        print(f"         worst torque violation: thesis {100 * (max(res['Rt']) - 1):+.2f} %, "
              f"default {100 * (max(res['Rt_def']) - 1):+.2f} % (speed {100 * (max(res['Rv_def']) - 1):+.4f} %), "
              f"TOPP-RA itself {100 * (max(res['ref_viol']) - 1):+.2f} %")
        print(f"         T/T_TOPP-RA: thesis median {np.median(res['ratio']):.3f}, max {np.max(res['ratio']):.3f}; "
              f"default median {np.median(res['ratio_def']):.3f}, max {np.max(res['ratio_def']):.3f} "
              f"(DT median {np.median(res['dt_def']):.0f}, max {max(res['dt_def'])})")
        print(f"         boundary_slopes=True (THESIS, DT max {max(res['dt_slo'])}): median {np.median(res['ratio_slo']):.3f}, "
              f"max {np.max(res['ratio_slo']):.3f}, worst torque violation {100 * (max(res['Rt_slo']) - 1):+.2f} %")
    return rows


def puma_segments(robot, n, seed=7, kind="line"):
    """n seeded puma560 Cartesian segments from configurations within ±0.5 rad of qn, orientation kept:
    lines of 0.1–0.3 m, or arcs over the same chord through a via point 0.4 × the chord off its middle."""
    rng = np.random.default_rng(seed)
    lo, hi = robot.limits.q_min, robot.limits.q_max
    base = np.array(robot.configurations["qn"], dtype=float)
    out = []
    tries = 0
    while len(out) < n and tries < 50 * n:
        tries += 1
        q0 = np.clip(base + rng.uniform(-0.5, 0.5, robot.dof), lo + 0.1, hi - 0.1)
        X0 = robot.fk(q0)
        X1 = X0.copy()
        d = rng.normal(size=3)
        a = rng.uniform(0.1, 0.3) * d / np.linalg.norm(d)
        X1[:3, 3] += a
        try:
            if kind == "line":
                p = CartesianLine(robot, X0, X1, q0)
            else:
                b = rng.normal(size=3)
                b -= (b @ a) / (a @ a) * a
                b *= 0.4 * np.linalg.norm(a) / np.linalg.norm(b)
                p = CartesianArc(robot, X0, X0[:3, 3] + 0.5 * a + b, X1, q0)
            plan_segment(robot, p)
            toppra_reference(robot, p, gridpoints=100, viscous_passes=0, n_dense=11)
        except pitom.PitomError:
            continue
        out.append(p)
    return out


LOOP_CALLS = 200  # calls per timed repeat of Ruckig (its one solve is ≈ 4–9 µs) and of the planner's loop timing
WARM = 1  # untimed calls before the timed ones (--warm; 0: the method of the runs before 2026-12-23 19:30 UTC)


def _timed(fn, reps=5):
    """Median CPU time of the process (time.process_time) over reps calls, and the last result. CPU time, not
    wall time: on the shared 2-core machine the wall time of a long call (TOPP-RA) grows with the others'
    load far more than a short one's, which skews the in-run ratio. First WARM untimed calls: each variant is
    timed after another one's (TOPP-RA's, for the first), whose data and code have left the caches; the first
    one or two calls of a ≈ 50 µs plan run on cold caches (≈ 250 and ≈ 110 µs against ≈ 85 µs steady on the
    loaded machine), and without a warm call they were 2 of the 5 repeats of the first variant timed (a
    median at its edge), not of the next one."""
    for _ in range(WARM):
        fn()
    out = []
    for _ in range(reps):
        t0 = time.process_time()
        res = fn()
        out.append(time.process_time() - t0)
    return statistics.median(out), res


def _ruckig_time(robot, path, reps=5, calls=LOOP_CALLS, sd0=0.0, sdf=0.0):
    """Median CPU time of one Ruckig offline state-to-state calculation (6 DOF from f(0) to f(1); rest to rest by
    default, else the joint velocities f'(0) ṡ_0 and f'(1) ṡ_f of the path's boundary speeds, accelerations 0),
    from ``calls`` calls per repeat; nan without the ruckig package."""
    try:
        import ruckig
    except ImportError:
        return float("nan")
    dof = robot.dof
    (q0, dq0, _), (q1, dq1, _) = path.evaluate(0.0), path.evaluate(1.0)
    inp = ruckig.InputParameter(dof)
    inp.current_position = [float(x) for x in q0]
    inp.target_position = [float(x) for x in q1]
    inp.current_velocity = [float(x) * sd0 for x in dq0]
    inp.target_velocity = [float(x) * sdf for x in dq1]
    inp.current_acceleration = inp.target_acceleration = [0.0] * dof
    inp.max_velocity = [float(x) for x in robot.limits.qd_max]
    inp.max_acceleration = [10.0] * dof
    inp.max_jerk = [100.0] * dof
    otg, traj = ruckig.Ruckig(dof), ruckig.Trajectory(dof)

    if otg.calculate(inp, traj) not in (ruckig.Result.Working, ruckig.Result.Finished):
        raise RuntimeError(f"Ruckig refused the request (sd0 {sd0}, sdf {sdf})")

    def run():
        for _ in range(calls):
            otg.calculate(inp, traj)
    t, _ = _timed(run, reps)
    return t / calls


def _boundary_speeds(robot, path):
    """ṡ_0, ṡ_f at half the velocity limit curve (5.7) at the ends: min_j q̇_max,j / |f'_j| at s = 0 and 1 — the
    state-to-state comparison's boundary speeds (joint speeds ≤ q̇_max / 2 there)."""
    qd = np.asarray(robot.limits.qd_max, float)
    out = []
    for s in (0.0, 1.0):
        dq = np.abs(path.evaluate(s)[1])
        out.append(0.5 * float(np.min(qd[dq > 0] / dq[dq > 0])))
    return tuple(out)


def state_speeds(robot, path):
    """The state-to-state request of ``path``: ṡ_0, ṡ_f of :func:`_boundary_speeds`, or the lower ones a thesis-mode
    plan from them keeps (the torque limit lowered an end: both sides then compare from the lowered speeds), and
    whether they were lowered."""
    sd0, sdf = _boundary_speeds(robot, path)
    first = plan_segment(robot, path, sd0, sdf, mode=PlannerMode.THESIS)
    return first.sd0, first.sdf, first.sd0 != sd0 or first.sdf != sdf


def study_puma(n_segments):
    """Benchmark 2: planning time per puma560 Cartesian segment (path evaluations included), the thesis'
    mode and the default (guaranteed) mode, with TOPP-RA(100 grid points, 1 solve) on the same segments in
    the same run, and Ruckig's state-to-state solve; median CPU time of 5 repeats per segment (3 for TOPP-RA),
    then the median over the segments."""
    robot = pitom.load_robot("puma560")
    med = statistics.median
    out = {}
    for kind in ("line", "arc"):
        segs = puma_segments(robot, n_segments, kind=kind)
        print(f"== 2. puma560 Cartesian {kind}s ({len(segs)} segments, chord 0.1-0.3 m, zero boundary speeds)")
        r = {k: [] for k in ("thesis", "reused", "guar", "topp", "ruckig", "dt", "dt_g", "jt", "ratio", "ratio_g",
                             "thesis_sd", "ruckig_sd", "lowered", "thesis_sd_loop", "ruckig_sd_one")}
        planner = TVPPlanner(robot, mode=PlannerMode.THESIS)  # the online form: one planner for all segments
        for p in segs:
            t, plan = _timed(lambda: plan_segment(robot, p, mode=PlannerMode.THESIS))
            r["thesis"].append(t)
            t, _ = _timed(lambda: planner.plan(p))
            r["reused"].append(t)
            t, guar = _timed(lambda: plan_segment(robot, p))
            r["guar"].append(t)
            t, _ = _timed(lambda: toppra_reference(robot, p, gridpoints=100, viscous_passes=0, n_dense=0), reps=3)
            r["topp"].append(t)
            r["ruckig"].append(_ruckig_time(robot, p))
            sd0, sdf, lowered = state_speeds(robot, p)  # state to state: the same boundary speeds for both
            r["lowered"].append(lowered)
            t, _ = _timed(lambda: plan_segment(robot, p, sd0, sdf, mode=PlannerMode.THESIS))
            r["thesis_sd"].append(t)
            r["ruckig_sd"].append(_ruckig_time(robot, p, sd0=sd0, sdf=sdf))
            # like for like: the planner timed as Ruckig is (loops of LOOP_CALLS calls), Ruckig as the planner is
            # (single calls after WARM untimed ones; its first call right after the planner's loop)
            t, _ = _timed(lambda: [plan_segment(robot, p, sd0, sdf, mode=PlannerMode.THESIS) for _ in range(LOOP_CALLS)])
            r["thesis_sd_loop"].append(t / LOOP_CALLS)
            r["ruckig_sd_one"].append(_ruckig_time(robot, p, sd0=sd0, sdf=sdf, calls=1))
            ref3 = toppra_reference(robot, p, gridpoints=100, viscous_passes=2, n_dense=0)
            r["dt"].append(plan.dynamics_evaluations)
            r["dt_g"].append(guar.dynamics_evaluations)
            r["jt"].append(plan.jacobian_evaluations)
            r["ratio"].append(plan.duration / ref3.duration)
            r["ratio_g"].append(guar.duration / ref3.duration)
        print(f"  THESIS mode: median {1e6 * med(r['thesis']):.0f} us per segment; DT max {max(r['dt'])}, JT max {max(r['jt'])}; "
              f"TOPP-RA/pitom {med(r['topp']) / med(r['thesis']):.1f}x")
        print(f"  THESIS mode, one TVPPlanner reused: median {1e6 * med(r['reused']):.0f} us; TOPP-RA/pitom "
              f"{med(r['topp']) / med(r['reused']):.1f}x")
        print(f"  default (GUARANTEED): median {1e6 * med(r['guar']):.0f} us per segment; DT median {med(r['dt_g']):.0f}, "
              f"max {max(r['dt_g'])}; TOPP-RA/pitom {med(r['topp']) / med(r['guar']):.1f}x")
        print(f"  TOPP-RA 100 grid points, 1 solve: median {1e6 * med(r['topp']):.0f} us")
        print(f"  Ruckig 6-DOF rest to rest: median {1e6 * med(r['ruckig']):.1f} us; thesis mode / Ruckig "
              f"{med(r['thesis']) / med(r['ruckig']):.1f}x (reused planner {med(r['reused']) / med(r['ruckig']):.1f}x), "
              f"default / Ruckig {med(r['guar']) / med(r['ruckig']):.1f}x")
        print(f"  state to state (ṡ_0, ṡ_f at half the velocity limit curve at the ends, Ruckig from f'(0) ṡ_0 to "
              f"f'(1) ṡ_f): thesis mode median {1e6 * med(r['thesis_sd']):.0f} us, Ruckig {1e6 * med(r['ruckig_sd']):.1f} "
              f"us; thesis mode / Ruckig {med(r['thesis_sd']) / med(r['ruckig_sd']):.1f}x (on {sum(r['lowered'])} of "
              f"{len(segs)} segments the torque limit lowered a boundary speed: both then from the lowered speeds)")
        print(f"  state to state, like for like: both in loops of {LOOP_CALLS} calls: "
              f"thesis mode {1e6 * med(r['thesis_sd_loop']):.0f} us, Ruckig {1e6 * med(r['ruckig_sd']):.1f} us, "
              f"thesis mode / Ruckig {med(r['thesis_sd_loop']) / med(r['ruckig_sd']):.1f}x; both as single calls "
              f"({WARM} warm): thesis mode {1e6 * med(r['thesis_sd']):.0f} us, Ruckig {1e6 * med(r['ruckig_sd_one']):.1f} "
              f"us, thesis mode / Ruckig {med(r['thesis_sd']) / med(r['ruckig_sd_one']):.1f}x")
        print(f"  T/T_TOPP-RA(3 solves): thesis median {np.median(r['ratio']):.3f}, max {np.max(r['ratio']):.3f}; "
              f"default median {np.median(r['ratio_g']):.3f}, max {np.max(r['ratio_g']):.3f}")
        out[kind] = r
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="10 puma segments of each kind instead of 30")
    ap.add_argument("--part", choices=("1", "2", "all"), default="all", help="run benchmark 1, 2 or both")
    ap.add_argument("--warm", type=int, default=1, help="untimed calls before each timed variant (default 1; 0: "
                    "the method of the earlier runs, its first repeats on cold caches)")
    args = ap.parse_args(argv)
    global WARM
    WARM = args.warm
    print(f"pitom {pitom.__version__} ({pitom.__file__}), numpy {np.__version__}, python {sys.version.split()[0]}, "
          f"warm calls {WARM}")
    if args.part in ("1", "all"):
        study_planar2("planar2")
        study_planar2("planar2-vertical")
    if args.part in ("2", "all"):
        study_puma(10 if args.quick else 30)


if __name__ == "__main__":
    main()
