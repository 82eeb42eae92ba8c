"""Benchmark 1's planner calls alone: every planner request of its arrivals (TVPPlanner.plan; pitom.motion.planner._plan_piece,
the motion stage's call, where it exists) recorded (895), then replanned 5 times each (min CPU time per plan, time.thread_time),
against TOPP-RA(100) on the anchor line in the same run. The planner's share of the latency without the path stage's and the motion stage's work (task lower).

Run:  [PYTHONPATH=<tree>] .venv/bin/python benchmarks/replay_plans.py
"""
import sys, time
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "motion"))
import numpy as np, pitom
from pitom.planning import tvp
import bench_motion
from motion_support import cartesian_program
# the motion stage's planner call: pitom.motion.planner._plan_piece (TVPPlanner._plan_valid) since the lean entry
# (latplan), TVPPlanner.plan before (this script runs on older trees too, for A/B)
import pitom.motion.planner as mp
if hasattr(mp, "_plan_piece"):
    owner, SEAM = mp, "_plan_piece"
    orig_seam = mp._plan_piece
    orig = lambda self, path, sd0, sdf, sd_max=None: orig_seam(self, path, sd0, sdf, sd_max=sd_max)  # noqa: E731
else:
    owner, SEAM = tvp.TVPPlanner, "plan"
    orig = orig_seam = tvp.TVPPlanner.plan
calls = []
def rec(self, path, sd0=0.0, sdf=0.0, sd_max=None):
    calls.append((self, path, sd0, sdf, sd_max))
    return orig(self, path, sd0, sdf, sd_max=sd_max)
setattr(owner, SEAM, rec)
robot = pitom.load_robot("puma560")
rng = np.random.default_rng(11)
bench_motion.latency(robot, [cartesian_program(rng, robot) for _ in range(40)])
setattr(owner, SEAM, orig_seam)
def one(c):
    try: orig(c[0], c[1], c[2], c[3], sd_max=c[4])
    except pitom.PitomError: pass
for c in calls: one(c)
times = np.zeros(len(calls))
for rep in range(5):
    for i, c in enumerate(calls):
        t = time.thread_time(); one(c); dt = time.thread_time() - t
        times[i] = dt if rep == 0 else min(times[i], dt)
topp = bench_motion.toppra_cpu(robot, bench_motion.anchor_line(robot), reps=10)
low = np.array([bool(c[2] or c[3]) for c in calls])
print(f"{pitom.__file__}: {len(calls)} plans, total {1e3*times.sum():.1f} ms, median {1e6*np.median(times):.0f} us, p99 {1e6*np.quantile(times,0.99):.0f} us, max {1e6*times.max():.0f} us; TOPP {1e3*topp:.2f} ms; total/TOPP {times.sum()/topp:.2f}, p99/TOPP {np.quantile(times,0.99)/topp:.4f}")
order = np.argsort(times)[::-1][:8]
print("slowest (us):", [int(1e6*times[i]) for i in order])
