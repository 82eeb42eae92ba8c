"""Benchmarks of the online TVP planner (pitom.planning.plan_segment) against TOPP-RA, in one run.

1. The seed's single-segment study on planar2 (Section 5.4, Figure 5.12/5.13): 44 segments from one
   start pose (24 joint lines, 20 quadratic joint Béziers, zero boundary speeds): R_v, R_τ, R_p
   (5.33)–(5.35) per family (mean ± std), worst torque violation, default and verified, and the
   motion-time ratio T_pitom / T_TOPP-RA per segment (median, max) per family.
2. Planning time per segment on puma560 Cartesian lines (the path evaluations at the KLC knots,
   i.e. the IK, included), median over the segments, with TOPP-RA (100 grid points) on the same
   segments in the same run; also the time outside ``path.evaluate``, the planner's own time
   (outside ``path.evaluate`` and the dynamics evaluations ``DynamicsEvaluator.at``) and the DT/JT counts.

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
from pitom.path import CartesianLine, JointBezier, JointLine
from pitom.planning import TuningMode, performance_measures, plan_segment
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


def study_planar2(gravity=True):
    robot = pitom.load_robot("planar2")
    label = "vertical plane, as in the robot file"
    if not gravity:  # sensitivity: the seed's Table 5.1 does not say whether its 2-DOF arm works against gravity
        import pinocchio as pin

        robot = robot.copy()
        robot.model.gravity = pin.Motion.Zero()  # a private copy; the bundled robot is untouched
        label = "SENSITIVITY: gravity off (horizontal plane)"
    lines, curves = planar2_segments(robot)
    print(f"== 1. planar2 single-segment study (44 segments, zero boundary speeds, start pose 'start'; {label})")
    rows = {}
    for fam, paths in (("lines", lines), ("curves", curves)):
        res = {k: [] for k in ("Rv", "Rt", "Rp", "Rt_ver", "ratio", "ratio_ver", "ratio_sim", "Rt_sim", "ratio_nop", "ref_viol", "dt", "jt", "ratio_noi", "Rt_noi", "ratio_slo", "Rt_slo", "dt_slo")}
        for p in paths:
            plan = plan_segment(robot, p)
            sim = plan_segment(robot, p, tuning=TuningMode.SIMULTANEOUS)
            nop = plan_segment(robot, p, predict_ramps=False)
            noi = plan_segment(robot, p, interior_check=False)  # the seed's checkpoints only
            slo = plan_segment(robot, p, boundary_slopes=True)  # beyond the budget: 2 more DT
            ver = plan_segment(robot, p, verify=True)
            ref = toppra_reference(robot, p, gridpoints=100, viscous_passes=2)
            pm = performance_measures(robot, p, plan, n=4001)
            pv = performance_measures(robot, p, ver, n=4001)
            res["Rv"].append(pm.R_v)
            res["Rt"].append(pm.R_tau)
            res["Rp"].append(pm.R_p)
            res["Rt_ver"].append(pv.R_tau)
            res["ratio"].append(plan.duration / ref.duration)
            res["ratio_ver"].append(ver.duration / ref.duration)
            res["ratio_sim"].append(sim.duration / ref.duration)
            res["ratio_nop"].append(nop.duration / ref.duration)
            res["ratio_noi"].append(noi.duration / ref.duration)
            res["Rt_noi"].append(performance_measures(robot, p, noi, n=4001).R_tau)
            res["ratio_slo"].append(slo.duration / ref.duration)
            res["Rt_slo"].append(performance_measures(robot, p, slo, n=4001).R_tau)
            res["dt_slo"].append(slo.dynamics_evaluations)
            res["Rt_sim"].append(performance_measures(robot, p, sim, n=4001).R_tau)
            res["dt"].append(sim.dynamics_evaluations)
            res["ref_viol"].append(ref.torque_ratio)
            res["dt"].append(plan.dynamics_evaluations)
            res["jt"].append(plan.jacobian_evaluations)
        rows[fam] = res
        f = lambda a: f"{100 * np.mean(a):5.1f} ± {100 * np.std(a):4.1f} %"  # noqa: E731
        print(f"  {fam:6s} (n={len(paths)}): R_v {f(res['Rv'])}, R_tau {f(res['Rt'])}, R_p {f(res['Rp'])}")
        print(f"         worst torque violation: default {100 * (max(res['Rt']) - 1):+.2f} %, "
              f"verified {100 * (max(res['Rt_ver']) - 1):+.2f} %, TOPP-RA itself {100 * (max(res['ref_viol']) - 1):+.2f} %")
        print(f"         T_pitom/T_TOPP-RA: median {np.median(res['ratio']):.3f}, max {np.max(res['ratio']):.3f}  "
              f"(verified: median {np.median(res['ratio_ver']):.3f}, max {np.max(res['ratio_ver']):.3f}); "
              f"DT max {max(res['dt'])}, JT {max(res['jt'])}")
        print(f"         predict_ramps=False: T ratio median {np.median(res['ratio_nop']):.3f}, max {np.max(res['ratio_nop']):.3f}")
        print(f"         interior_check=False (checkpoints only): T ratio median {np.median(res['ratio_noi']):.3f}, "
              f"max {np.max(res['ratio_noi']):.3f}, worst torque violation {100 * (max(res['Rt_noi']) - 1):+.2f} %")
        print(f"         boundary_slopes=True (DT max {max(res['dt_slo'])}): T ratio median {np.median(res['ratio_slo']):.3f}, "
              f"max {np.max(res['ratio_slo']):.3f}, worst torque violation {100 * (max(res['Rt_slo']) - 1):+.2f} %")
        print(f"         tuning=SIMULTANEOUS (the seed read literally): T ratio median {np.median(res['ratio_sim']):.3f}, "
              f"max {np.max(res['ratio_sim']):.3f}, worst torque violation {100 * (max(res['Rt_sim']) - 1):+.2f} %")
    return rows


class TimedDynamics:
    """Accumulates the wall time of the planner's dynamics evaluations (the robot's cached
    DynamicsEvaluator.at, wrapped on the instance) while active."""

    def __init__(self, robot):
        from pitom.planning.dynamics import evaluator_for

        self.ev = evaluator_for(robot)
        self.spent = 0.0
        self._at = self.ev.at

    def __enter__(self):
        at = self._at

        def timed(*a):
            t0 = time.perf_counter()
            out = at(*a)
            self.spent += time.perf_counter() - t0
            return out

        self.ev.at = timed
        return self

    def __exit__(self, *exc):
        del self.ev.at  # back to the class method


class TimedPath:
    """Forwards ``evaluate`` and accumulates the wall time spent in it."""

    def __init__(self, path):
        self._p = path
        self.dof = path.dof
        self.spent = 0.0

    def evaluate(self, s):
        t0 = time.perf_counter()
        out = self._p.evaluate(s)
        self.spent += time.perf_counter() - t0
        return out


def puma_segments(robot, n, seed=7):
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
        X1[:3, 3] += rng.uniform(0.1, 0.3) * d / np.linalg.norm(d)
        try:
            p = CartesianLine(robot, X0, X1, q0)
            plan_segment(robot, p)
            toppra_reference(robot, p, gridpoints=100, viscous_passes=0, n_dense=11)
        except pitom.PitomError:
            continue
        out.append(p)
    return out


def study_puma(n_segments):
    robot = pitom.load_robot("puma560")
    segs = puma_segments(robot, n_segments)
    print(f"== 2. puma560 Cartesian lines ({len(segs)} segments, 0.1-0.3 m, zero boundary speeds)")
    t_plan, t_plan_own, t_ref1, t_ref3, n_dt, n_jt, ratio = [], [], [], [], [], [], []
    t_sim, t_sim_own, ratio_sim = [], [], []
    t_plan_self, t_sim_self = [], []  # outside path.evaluate and the DTs
    for p in segs:
        for mode, tl, tlo, tls in ((TuningMode.SIMULTANEOUS, t_sim, t_sim_own, t_sim_self),
                                   (TuningMode.SEQUENTIAL, t_plan, t_plan_own, t_plan_self)):
            reps = []
            own = []
            self_ = []
            for _ in range(5):
                tp = TimedPath(p)
                with TimedDynamics(robot) as td:
                    t0 = time.perf_counter()
                    plan = plan_segment(robot, tp, tuning=mode)
                    dt = time.perf_counter() - t0
                reps.append(dt)
                own.append(dt - tp.spent)
                self_.append(dt - tp.spent - td.spent)
            tl.append(statistics.median(reps))
            tlo.append(statistics.median(own))
            tls.append(statistics.median(self_))
            n_dt.append(plan.dynamics_evaluations)
            if mode is TuningMode.SIMULTANEOUS:
                sim_duration = plan.duration
        n_jt.append(plan.jacobian_evaluations)
        r1, r3 = [], []
        for _ in range(3):
            t0 = time.perf_counter()
            toppra_reference(robot, p, gridpoints=100, viscous_passes=0, n_dense=0)
            r1.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        ref3 = toppra_reference(robot, p, gridpoints=100, viscous_passes=2, n_dense=0)
        r3.append(time.perf_counter() - t0)
        t_ref1.append(statistics.median(r1))
        t_ref3.append(statistics.median(r3))
        ratio.append(plan.duration / ref3.duration)
        ratio_sim.append(sim_duration / ref3.duration)
    med = statistics.median
    print(f"  plan_segment (default, sequential tuning): median {1e6 * med(t_plan):.0f} us per segment (of which "
          f"outside path.evaluate {1e6 * med(t_plan_own):.0f} us, outside path.evaluate and the DTs "
          f"{1e6 * med(t_plan_self):.0f} us); DT max {max(n_dt)}, JT {max(n_jt)}")
    print(f"  plan_segment (tuning=SIMULTANEOUS): median {1e6 * med(t_sim):.0f} us (outside path.evaluate "
          f"{1e6 * med(t_sim_own):.0f} us, outside path.evaluate and the DTs {1e6 * med(t_sim_self):.0f} us); "
          f"T ratio median {np.median(ratio_sim):.3f}, max {np.max(ratio_sim):.3f}")
    print(f"  TOPP-RA 100 grid points, 1 pass: median {1e6 * med(t_ref1):.0f} us; 3 passes: {1e6 * med(t_ref3):.0f} us")
    print(f"  speed-up TOPP-RA(1 pass)/pitom: {med(t_ref1) / med(t_plan):.1f}x (simultaneous {med(t_ref1) / med(t_sim):.1f}x); "
          f"excluding pitom's path evaluations: {med(t_ref1) / med(t_plan_own):.1f}x ({med(t_ref1) / med(t_sim_own):.1f}x)")
    print(f"  T_pitom/T_TOPP-RA on these segments: median {np.median(ratio):.3f}, max {np.max(ratio):.3f}")
    return dict(t_plan=t_plan, t_plan_own=t_plan_own, t_plan_self=t_plan_self, t_ref1=t_ref1, t_ref3=t_ref3, dt=n_dt,
                jt=n_jt)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="10 puma segments instead of 40")
    ap.add_argument("--part", choices=("1", "2", "all"), default="all", help="run benchmark 1, 2 or both")
    args = ap.parse_args(argv)
    print(f"pitom {pitom.__version__}, numpy {np.__version__}, python {sys.version.split()[0]}")
    if args.part in ("1", "all"):
        study_planar2()
        study_planar2(gravity=False)
    if args.part in ("2", "all"):
        study_puma(10 if args.quick else 40)


if __name__ == "__main__":
    main()
