"""Review 12: an independent bit-for-bit comparison of two trees (e60b13e against main after `lower` and `arrive`).

    PYTHONPATH=<tree> .venv/bin/python benchmarks/review12_compare.py dump OUT.pkl [N_SEG] [N_PROG]
    .venv/bin/python benchmarks/review12_compare.py compare A.pkl B.pkl

Segments: seeded requests (seed 7121, not the helpers' 20261223) on planar2, planar2-vertical and puma560 — joint lines,
Béziers (3 and 4 points), Cartesian lines and arcs, blends' transitions, a user path without compiled kernels (the
driver's C_POINT route) — both modes, both tunings, boundary_slopes, predict_ramps/interior_check off, klc_knots 2..9
and random CurvatureKnots, torque scales 1 .. 0.02, sd_max caps, boundary speeds 0 .. 1e6, and requests that must fail
(bad speeds, sd_max, options, a user path giving NaN, wrong shapes or raising). Half of them go through one reused
TVPPlanner per robot and option set (the scratch buffers: events, grow, knots). Every field is recorded as repr/bytes
(NaN-safe): the plan's scalars, checkpoints, KLC, at_time samples (inside and beyond), the report (counters, lowerings:
what, old, new, cause, message), or the error's type and message.
Motion: seeded programs of tests/motion/test_motion_random.random_program (seeds 500000+) through plan_motion:
duration, events, segment count, at_time samples (q, q̇, q̈), or the error.
"""

from __future__ import annotations

import os
import pickle
import sys
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "motion"))

import pitom  # noqa: E402
from pitom.errors import PitomError  # noqa: E402
from pitom.path import CartesianArc, CartesianLine, JointBezier, JointLine, blend_transition  # noqa: E402
from pitom.planning import CurvatureKnots, PlannerMode, TuningMode, plan_segment  # noqa: E402
from pitom.planning.tvp import TVPPlanner  # noqa: E402


class UserPath:
    """A path object without compiled kernels: dof and evaluate only (wrapping a pitom path)."""

    def __init__(self, inner, bad=None):
        self.inner, self.dof, self.bad = inner, inner.dof, bad

    def evaluate(self, s):
        q, dq, ddq = self.inner.evaluate(s)
        if self.bad == "nan" and np.ndim(s) == 0 and 0.4 < s < 0.6:
            dq = np.full_like(np.asarray(dq, dtype=float), np.nan)
        elif self.bad == "shape":
            return q, dq
        elif self.bad == "raise" and np.ndim(s) == 0 and s > 0.7:
            raise ValueError("user path fails beyond 0.7")
        elif self.bad == "nanarr" and np.ndim(s) == 1:
            dq = np.asarray(dq, dtype=float).copy()
            dq[len(dq) // 2] = np.nan
        return q, dq, ddq


def fl(x):
    return repr(np.asarray(x, dtype=float).tolist()) if np.ndim(x) else repr(float(x))


def plan_record(p):
    rec = {}
    for name in ("duration", "t_a", "t_c", "t_f", "s_a", "s_c", "sd0", "sdf", "sd0_requested", "sdf_requested",
                 "sd_cruise", "sdd_start", "sdd_end"):
        rec[name] = fl(getattr(p, name))
    for name in ("checkpoint_s", "checkpoint_sd", "checkpoint_sdd", "checkpoint_torque", "tau_limit", "qd_limit"):
        v = getattr(p, name, None)
        rec[name] = None if v is None else fl(v)
    k = p.klc
    rec["klc"] = (fl(k.knots), fl(k.values)) if hasattr(k, "knots") else repr(k)
    t = np.linspace(0.0, p.duration, 41)
    s, sd, sdd = p.at_time(t)
    rec["at_time"] = (s.tobytes(), sd.tobytes(), sdd.tobytes(), fl(p.at_time(0.37 * p.duration)))
    try:
        p.at_time(p.duration * 1.5)
        rec["beyond"] = "no error"
    except PitomError as e:
        rec["beyond"] = (type(e).__name__, str(e))
    rep = p.report
    rec["report"] = (rep.dynamics_evaluations, rep.extra_dynamics_evaluations, rep.jacobian_evaluations,
                     rep.path_evaluations, str(rep.region), str(rep.tuning), rep.verified,
                     fl(rep.verify_torque_ratio), fl(rep.verify_speed_ratio))
    rec["lowerings"] = tuple((lw.what, repr(lw.old), repr(lw.new), lw.cause, lw.message) for lw in rep.lowerings)
    rec["lowered"] = p.lowered
    return rec


def run(fn):
    try:
        return ("plan", plan_record(fn()))
    except PitomError as e:
        return ("error", type(e).__name__, str(e))
    except Exception as e:  # noqa: BLE001  (an untyped error is a finding: recorded, compared)
        return ("untyped", type(e).__name__, str(e))


def make_path(rng, r, kind):
    lo, hi = np.maximum(r.limits.q_min, -3.0), np.minimum(r.limits.q_max, 3.0)
    q0 = lo + rng.uniform(0.1, 0.9, r.dof) * (hi - lo)
    q1 = np.clip(q0 + rng.uniform(-0.6, 0.6, r.dof) * rng.choice([1.0, 0.3, 0.05, 1e-3]), lo, hi)
    qm = np.clip(0.5 * (q0 + q1) + rng.uniform(-0.3, 0.3, r.dof), lo, hi)
    qn = np.clip(qm + rng.uniform(-0.3, 0.3, r.dof), lo, hi)
    tcp = (lambda q: r.fk(q)[:3, 3].copy()) if r.dof == 2 else r.fk
    if kind == "jline":
        return JointLine(q0, q1, robot=r)
    if kind == "jbez3":
        return JointBezier([q0, qm, q1], robot=r)
    if kind == "jbez4":
        return JointBezier([q0, qm, qn, q1], robot=r)
    if kind == "cline":
        return CartesianLine(r, tcp(q0), tcp(q1), q0)
    if kind == "carc":
        return CartesianArc(r, tcp(q0), r.fk(qm)[:3, 3], tcp(q1), q0)
    if kind == "trans":
        a = CartesianLine(r, tcp(q0), tcp(qm), q0)
        b = CartesianLine(r, tcp(qm), tcp(q1), a.q_end)
        rad = float(rng.uniform(0.1, 0.45)) * min(np.linalg.norm(r.fk(q0)[:3, 3] - r.fk(qm)[:3, 3]),
                                                   np.linalg.norm(r.fk(qm)[:3, 3] - r.fk(q1)[:3, 3]))
        return blend_transition(a, b, rad, robot=r)[0]
    if kind == "jtrans":
        a, b = JointLine(q0, qm, robot=r), JointLine(qm, q1, robot=r)
        return blend_transition(a, b, float(rng.uniform(0.05, 0.4)) * min(np.linalg.norm(qm - q0),
                                                                           np.linalg.norm(q1 - qm)), robot=r)[0]
    inner = JointBezier([q0, qm, q1], robot=r) if rng.random() < 0.5 else JointLine(q0, q1, robot=r)
    return UserPath(inner, bad=kind[5:] or None)  # "user", "user_nan", ...


KINDS = ["jline", "jbez3", "jbez4", "cline", "carc", "trans", "jtrans", "user"] * 3 + ["user_nan", "user_shape",
                                                                                   "user_raise", "user_nanarr"]
SCALES = [0.0, 0.3, 1.0, 3.0, 10.0, 30.0, 100.0, 1e3, 1e6]


def segments(n, rng, out):
    names = os.environ.get("R12_ROBOTS", "planar2,planar2-vertical,puma560").split(",")  # e.g. heavy6 too
    robots = {m: pitom.load_robot(m) for m in names}
    planners: dict = {}
    for i in range(n):
        name = str(rng.choice(list(robots)))
        r = robots[name]
        kind = str(rng.choice(KINDS, p=None))
        try:
            path = make_path(rng, r, kind)
        except PitomError as e:
            out.append((i, "path", type(e).__name__, str(e)))
            continue
        scale = float(rng.choice(SCALES))
        sd0 = float(rng.choice([0.0, 1.0, 1.0]) * scale * rng.uniform(0.3, 1.5))
        sdf = float(rng.choice([0.0, 1.0, 1.0]) * scale * rng.uniform(0.3, 1.5))
        u = rng.random()
        if u < 0.2:
            sdf = sd0
        elif u < 0.23:
            sd0 = [-1.0, np.nan, np.inf, "1", True][int(rng.integers(5))]
        kk = rng.choice(["3", "4", "5", "5", "6", "7", "8", "9", "2", "curv", "bad"])
        if kk == "curv":
            knots = CurvatureKnots(ds0=float(rng.choice([0.25, 0.1, 0.5])), tol=float(rng.choice([0.02, 0.005, 0.1])),
                                   max_halvings=int(rng.integers(2, 16)))
        elif kk == "bad":
            knots = [1, 0, 10_000, 5.5][int(rng.integers(4))]
        else:
            knots = int(kk)
        opts = dict(mode=list(PlannerMode)[int(rng.integers(2))], tuning=list(TuningMode)[int(rng.integers(2))],
                    torque_scale=float(rng.choice([1.0, 1.0, 1.0, 0.7, 0.5, 0.3, 0.1, 0.03])), klc_knots=knots)
        if rng.random() < 0.15:
            opts["boundary_slopes"] = True
        if rng.random() < 0.1:
            opts["predict_ramps"] = False
        if rng.random() < 0.1:
            opts["interior_check"] = False
        cap = None
        if rng.random() < 0.3:
            cap = float(max(scale, 1.0) * rng.uniform(0.05, 1.2))
            if rng.random() < 0.05:
                cap = [0.0, -1.0, np.nan][int(rng.integers(3))]
        reuse = rng.random() < 0.5
        if reuse:  # one planner per robot and options, reused by the plans of the run (its scratch buffers)
            key = (name, repr(sorted((k, repr(v)) for k, v in opts.items())))
            try:
                if key not in planners:
                    planners[key] = TVPPlanner(r, **opts)
                pl = planners[key]
                res = run(lambda: pl.plan(path, sd0, sdf, sd_max=cap))
            except PitomError as e:
                res = ("error", type(e).__name__, str(e))
        else:
            if cap is not None:
                opts["sd_max"] = cap
            res = run(lambda: plan_segment(r, path, sd0, sdf, **opts))
        out.append((i, name, kind, repr(sd0), repr(sdf), repr(cap), repr(opts), reuse, res))


def programs(n, out, first=500_000):
    from test_motion_random import random_program
    from pitom.motion import plan_motion
    for seed in range(first, first + n):
        rng = np.random.default_rng(seed)
        r, q0, moves, arrivals = random_program(rng)
        try:
            tr = plan_motion(r, q0, moves, arrivals)
        except PitomError as e:
            out.append((seed, "error", type(e).__name__, str(e)))
            continue
        t = np.concatenate([np.linspace(0.0, tr.duration, 301), [tr.duration + 0.5]])
        q, qd, qdd = tr.at_time(t)
        evs = tuple((e.kind, e.move_index, repr(e.t), repr({k: v for k, v in e.detail.items() if k != "planning_time"}))
                    for e in tr.events)  # planning_time: wall clock
        out.append((seed, "traj", repr(tr.duration), evs, len(tr.segments), q.tobytes(), qd.tobytes(),
                    qdd.tobytes()))


def dump(path_out, n_seg=3000, n_prog=150, seed=7121):
    seg, prog = [], []
    segments(n_seg, np.random.default_rng(seed), seg)
    programs(n_prog, prog, 500_000 + 1000 * (seed - 7121))
    with open(path_out, "wb") as fh:
        pickle.dump({"seg": seg, "prog": prog, "tree": pitom.__file__}, fh)
    print(pitom.__file__, len(seg), "segment records,", len(prog), "programs")


def compare(a, b):
    A, B = (pickle.load(open(x, "rb")) for x in (a, b))
    print("trees:", A["tree"], B["tree"])
    for part in ("seg", "prog"):
        ra, rb = A[part], B[part]
        diff = [i for i, (x, y) in enumerate(zip(ra, rb)) if x != y]
        print(f"{part}: {len(ra)} and {len(rb)} records, {len(diff)} differ")
        for i in diff[:10]:
            x, y = ra[i], rb[i]
            print("  A:", str(x)[:600])
            print("  B:", str(y)[:600])
    seg = A["seg"]
    kinds = Counter(r[-1][0] for r in seg if len(r) > 4)
    print("segment outcomes:", dict(kinds), "path errors:", sum(len(r) == 4 for r in seg))
    causes, nlow = Counter(), Counter()
    for r in seg:
        if len(r) > 4 and r[-1][0] == "plan":
            lws = r[-1][1]["lowerings"]
            nlow[len(lws)] += 1
            causes.update("KLC below lambdaDLC (5.13)" if lw[3].startswith("KLC below") else lw[3] for lw in lws)
    print("lowering causes:", dict(causes))
    print("lowerings per plan:", dict(sorted(nlow.items())))
    print("did not converge:", sum("did not converge" in lw[4] for r in seg if len(r) > 4 and r[-1][0] == "plan"
                                   for lw in r[-1][1]["lowerings"]))
    errs = Counter((r[-1][1], r[-1][2].split(":")[0][:60]) for r in seg if len(r) > 4 and r[-1][0] != "plan")
    for k, v in errs.most_common(25):
        print(f"  {v:5d} {k}")
    jt = Counter(r[-1][1]["report"][2] for r in seg if len(r) > 4 and r[-1][0] == "plan")
    print("jacobian evaluations:", dict(sorted(jt.items())))
    pr = A["prog"]
    print("programs: traj", sum(r[1] == "traj" for r in pr), "errors", sum(r[1] == "error" for r in pr))


if __name__ == "__main__":
    if sys.argv[1] == "dump":
        dump(sys.argv[2], *(int(x) for x in sys.argv[3:6]))
    else:
        compare(sys.argv[2], sys.argv[3])
