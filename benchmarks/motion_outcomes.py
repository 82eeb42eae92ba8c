"""Benchmarks 1 and 2 of bench_motion.py as data, to compare two trees bit for bit (no timing): every plan_segment
result inside benchmark 1's arrivals (durations, shape, report, 37 at_time samples), the events and pieces after
every arrival, and benchmark 2's look-ahead trajectories (duration, segments, events, 301 at_time samples).

Run:  PYTHONPATH=<tree> .venv/bin/python benchmarks/motion_outcomes.py dump OUT.pkl [--quick]
      .venv/bin/python benchmarks/motion_outcomes.py compare A.pkl B.pkl       # EQUAL, or the first differences
"""
import pickle
import sys
from pathlib import Path

import numpy as np

if len(sys.argv) >= 4 and sys.argv[1] == "compare":
    a, b = (pickle.load(open(p, "rb")) for p in sys.argv[2:4])
    bad = 0
    for key in a:
        if len(a[key]) != len(b[key]):
            print(key, "length", len(a[key]), len(b[key]))
            bad += 1
        for i, (x, y) in enumerate(zip(a[key], b[key])):
            if repr(x) != repr(y):  # repr of floats is exact (shortest round trip)
                bad += 1
                if bad < 6:
                    print(key, i, "differs:", repr(x)[:300], "|", repr(y)[:300])
    print("EQUAL" if bad == 0 else f"{bad} DIFFERENCES")
    sys.exit(0 if bad == 0 else 1)
if len(sys.argv) < 3 or sys.argv[1] != "dump":
    sys.exit(__doc__)
sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "motion"))
import pitom
import pitom.motion.planner as mp
from pitom.motion import plan_motion
from motion_support import cartesian_program, j5l_program, thesis_jll

out = {"plans": [], "arrivals": [], "traj": []}
# the motion stage's planner call: _plan_piece (its planner, path, sd0, sdf, sd_max=) since the lean entry, plan_segment
# before (the A/B runs this script on older trees too)
SEAM = "_plan_piece" if hasattr(mp, "_plan_piece") else "plan_segment"
orig = getattr(mp, SEAM)
TS = np.linspace(0, 1, 37)

def rec(plan):
    d = plan.duration
    r = plan.report
    return (d, plan.sd0, plan.sdf, plan.sd0_requested, plan.sdf_requested, plan.s_a, plan.s_c, plan.sd_cruise,
            plan.sdd_start, plan.sdd_end, repr(r), [tuple(np.asarray(x).tolist() for x in plan.at_time(t * d)) for t in TS])

def wrapped(robot, path, sd0=0.0, sdf=0.0, **kw):
    try:
        p = orig(robot, path, sd0, sdf, **kw)
    except pitom.PitomError as e:
        out["plans"].append(("err", type(e).__name__, str(e)))
        raise
    out["plans"].append(rec(p))
    return p
setattr(mp, SEAM, wrapped)

def ev_rec(evs):
    res = []
    for e in evs:
        det = {k: v for k, v in e.detail.items() if k != "planning_time"}
        res.append((e.kind, repr(sorted(det.items(), key=lambda kv: kv[0])) , repr({k: v for k, v in vars(e).items() if k != "detail"})))
    return res

robot = pitom.load_robot("puma560")
quick = "--quick" in sys.argv
rng = np.random.default_rng(11)
programs = [cartesian_program(rng, robot) for _ in range(10 if quick else 40)]
for q0, moves in programs:
    planner = mp.MotionPlanner(robot, q0)
    t = 0.0
    try:
        for k, mv in enumerate(moves):
            n_ev = len(planner.events)
            planner.arrive(mv, t)
            out["arrivals"].append(ev_rec(planner.events[n_ev:]))
            planner.check_pending()
            last = planner.pieces[-1]
            t = last.t_start + 0.25 * (last.t_end - last.t_start)
            out["arrivals"].append([(p.kind, p.move_index, p.s0, p.s1, p.t_start, p.t_end, p.duration) for p in planner.pieces])
    except pitom.PitomError as e:
        out["arrivals"].append(("err", type(e).__name__, str(e)))

def traj_rec(tr):
    ts = np.linspace(0, tr.duration, 301)
    q, dq, ddq = tr.at_time(ts)
    return (tr.duration, [(s.kind, s.t_start, s.t_end) for s in tr.segments], ev_rec(tr.events), q.tolist(), dq.tolist(), ddq.tolist())

r, q0, moves = thesis_jll(5.0)
out["traj"].append(traj_rec(plan_motion(robot, q0, moves)))
rng = np.random.default_rng(5)
for _ in range(8 if quick else 20):
    q0, moves = j5l_program(rng, robot)
    try:
        out["traj"].append(traj_rec(plan_motion(robot, q0, moves)))
    except pitom.PitomError as e:
        out["traj"].append(("err", type(e).__name__, str(e)))
pickle.dump(out, open(sys.argv[2], "wb"))
print(len(out["plans"]), "plans", len(out["arrivals"]), "arrival records", len(out["traj"]), "trajectories")
