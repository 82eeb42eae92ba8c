"""Dump every TVPPlanner.plan (and _plan_valid) outcome of benchmark 1's arrivals and of a seeded set of lowering requests, to compare
two trees bit for bit (the compiled lowering loop, task "lower").

    PYTHONPATH=<tree> .venv/bin/python benchmarks/lowering_dump.py dump OUT.pkl
    .venv/bin/python benchmarks/lowering_dump.py compare A.pkl B.pkl

Each record: the request (sd0, sdf, sd_max, the planner's options), then either the exception (type, message) or
the plan's floats — duration, t_a, t_c, s_a, s_c, sd0, sdf, sd_cruise, sdd_start, sdd_end, region, tuning case, DT
and path-evaluation counts, 37 ``at_time`` samples (s, ṡ, s̈) — and its lowerings (what, old, new, cause, message).
"""

from __future__ import annotations

import pickle
import sys
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "motion"))

import pitom  # noqa: E402
from pitom.errors import PitomError  # noqa: E402
from pitom.path import CartesianArc, CartesianLine, JointBezier, JointLine, blend_transition  # noqa: E402
from pitom.planning import CurvatureKnots, PlannerMode, TuningMode, plan_segment, tvp  # noqa: E402

RECORDS: list = []
N_SEEDED = 4000


def _record(plan_fn):
    def wrapped(self, path, sd0=0.0, sdf=0.0, *, sd_max=None):
        req = (type(path).__name__, float(sd0), float(sdf), None if sd_max is None else float(sd_max),
               self.boundary_slopes, self.guarantee, self.tuning.value, str(self.klc_knots), float(self.tau[0]))
        try:
            p = plan_fn(self, path, sd0, sdf, sd_max=sd_max)
        except PitomError as e:
            RECORDS.append((req, "error", type(e).__name__, str(e)))
            raise
        t = np.linspace(0.0, p.duration, 37)
        s, sd, sdd = p.at_time(t)
        rep = p.report
        low = tuple((lw.what, lw.old, lw.new, lw.cause, lw.message) for lw in rep.lowerings)
        vals = (p.duration, p.t_a, p.t_c, p.s_a, p.s_c, p.sd0, p.sdf, p.sd_cruise, p.sdd_start, p.sdd_end)
        RECORDS.append((req, "plan", vals, str(rep.region), str(rep.tuning), rep.dynamics_evaluations,
                        rep.path_evaluations, s.tobytes(), sd.tobytes(), sdd.tobytes(), low))
        return p
    return wrapped


def _seeded():
    """Lines, arcs, joint paths and L–L transitions on three robots with boundary speeds from rest to far above the
    KLC, random torque scales, sd_max caps, knot counts, both tunings, both modes, some with boundary_slopes."""
    rng = np.random.default_rng(20261223)
    robots = {n: pitom.load_robot(n) for n in ("puma560", "planar2", "planar2-vertical")}
    n_done = 0
    while n_done < N_SEEDED:
        name = rng.choice(list(robots))
        r = robots[name]
        lo, hi = np.maximum(r.limits.q_min, -3.0), np.minimum(r.limits.q_max, 3.0)
        q0 = lo + rng.uniform(0.15, 0.85, r.dof) * (hi - lo)
        q1 = np.clip(q0 + rng.uniform(-0.5, 0.5, r.dof) * rng.choice([1.0, 0.2, 0.02]), lo, hi)
        qm = np.clip(0.5 * (q0 + q1) + rng.uniform(-0.2, 0.2, r.dof), lo, hi)
        kind = rng.choice(["jline", "jbez", "cline", "carc", "trans"])
        tcp = (lambda q: r.fk(q)[:3, 3].copy()) if r.dof == 2 else r.fk
        try:
            if kind == "jline":
                path = JointLine(q0, q1, robot=r)
            elif kind == "jbez":
                path = JointBezier([q0, qm, q1], robot=r)
            elif kind == "cline":
                path = CartesianLine(r, tcp(q0), tcp(q1), q0)
            elif kind == "carc":
                path = CartesianArc(r, tcp(q0), r.fk(qm)[:3, 3], tcp(q1), q0)
            else:
                a = CartesianLine(r, tcp(q0), tcp(qm), q0)
                b = CartesianLine(r, tcp(qm), tcp(q1), a.q_end)
                path, _ = blend_transition(a, b, float(rng.uniform(0.1, 0.4)) * min(
                    np.linalg.norm(r.fk(q0)[:3, 3] - r.fk(qm)[:3, 3]), np.linalg.norm(r.fk(qm)[:3, 3] - r.fk(q1)[:3, 3])),
                    robot=r)
        except PitomError:
            continue
        scale = rng.choice([0.0, 0.5, 2.0, 10.0, 50.0, 300.0])
        sd0, sdf = (float(rng.choice([0.0, 1.0]) * scale * rng.uniform(0.2, 1.5)) for _ in range(2))
        if rng.uniform() < 0.2:
            sdf = sd0
        opts = dict(mode=rng.choice(list(PlannerMode)), tuning=rng.choice(list(TuningMode)),
                    torque_scale=float(rng.choice([1.0, 1.0, 0.7, 0.3])),
                    klc_knots=rng.choice([5, 5, 9, 2, 14, "curv"]))
        if opts["klc_knots"] == "curv":
            opts["klc_knots"] = CurvatureKnots()
        else:
            opts["klc_knots"] = int(opts["klc_knots"])
        if rng.uniform() < 0.1:
            opts["boundary_slopes"] = True
        if rng.uniform() < 0.3:
            opts["sd_max"] = float(scale * rng.uniform(0.1, 1.0) + 0.5)
        try:
            plan_segment(r, path, sd0, sdf, **opts)
        except PitomError:
            pass
        n_done += 1


def dump(out):
    import bench_motion
    from motion_support import cartesian_program
    tvp.TVPPlanner.plan = _record(tvp.TVPPlanner.plan)
    # the motion stage plans its pieces by TVPPlanner._plan_valid (plan() without the user-input checks), bound at
    # its import as pitom.motion.planner._plan_piece
    import pitom.motion.planner as mp
    mp._plan_piece = _record(mp._plan_piece)
    robot = pitom.load_robot("puma560")
    rng = np.random.default_rng(11)
    programs = [cartesian_program(rng, robot) for _ in range(40)]
    bench_motion.latency(robot, programs)
    n_bench = len(RECORDS)
    _seeded()
    with open(out, "wb") as fh:
        pickle.dump({"n_bench": n_bench, "records": RECORDS}, fh)
    print(pitom.__file__)
    print(f"{len(RECORDS)} plan requests ({n_bench} of benchmark 1's arrivals and their checks)")


def compare(a, b):
    A, B = (pickle.load(open(x, "rb")) for x in (a, b))
    ra, rb = A["records"], B["records"]
    print(f"records: {len(ra)} and {len(rb)}; benchmark 1: {A['n_bench']} and {B['n_bench']}")
    diff = [i for i, (x, y) in enumerate(zip(ra, rb)) if x != y]
    causes, errors = Counter(), Counter()
    n_low = 0
    for rec in ra:
        if rec[1] == "plan":
            n_low += bool(rec[-1])
            causes.update(lw[3] if not lw[3].startswith("KLC below") else "KLC below lambdaDLC (5.13)" for lw in rec[-1])
        else:
            errors[rec[3].split(":")[0][:70]] += 1
    print(f"plans {sum(r[1] == 'plan' for r in ra)} (with lowerings {n_low}), errors {sum(r[1] == 'error' for r in ra)}")
    print("lowering causes:", dict(causes))
    msgs = [lw[4] for rec in ra if rec[1] == "plan" for lw in rec[-1]]
    print("joint lowerings after one-sided rounds without progress:", sum("did not converge" in m for m in msgs))
    print("no TVP: even at rest", sum(r[1] == "error" and "even at rest" in r[3] for r in ra),
          "even with a side = 0", sum(r[1] == "error" and " = 0 (torque limits" in r[3] for r in ra))
    print("errors:", dict(errors))
    print(f"differing records: {len(diff)}" + (f", first at {diff[0]}: {ra[diff[0]]} vs {rb[diff[0]]}" if diff else ""))
    return 1 if diff or len(ra) != len(rb) else 0


if __name__ == "__main__":
    if sys.argv[1] == "dump":
        dump(sys.argv[2])
    else:
        sys.exit(compare(sys.argv[2], sys.argv[3]))
