"""Slow joint lines (run: .venv/bin/python benchmarks/review15_slow_ramps.py SEED) (review 15, item 3): does the 8.9e-16|a| allowance at the switching points let a plan exceed the
joint-speed limit (1e-9 relative, default mode) on dense samples? Sweep: paths x fractions; samples: 3001 in t, plus
s_a, s_c exactly and 64 points in the last/first ramp (where the short ramps are)."""
import sys, time
import numpy as np
import pitom
from pitom.motion.planner import _LimitsView, _ScaledLimits
from pitom.path import JointLine
from pitom.planning import PlannerMode, plan_segment

def worst(robot, path, plan, qd_max):
    T = plan.duration
    t = np.concatenate([np.linspace(0.0, T, 3001), [plan.t_a, plan.t_c] if hasattr(plan, "t_a") else [],
                        np.linspace(max(0.0, plan.t_c if hasattr(plan, "t_c") else 0.0), T, 64),
                        np.linspace(0.0, plan.t_a if hasattr(plan, "t_a") else 0.0, 64)])
    t = np.clip(t, 0.0, T)
    s, sd, _ = (np.asarray(a, float) for a in plan.at_time(t))
    _, dq, _ = path.evaluate(np.clip(s, 0.0, 1.0))
    return float(np.max(np.abs(dq * sd[:, None]) / qd_max))

rng = np.random.default_rng(int(sys.argv[1]) if len(sys.argv) > 1 else 0)
names = ["puma560", "planar2", "planar2-vertical"]
fr = np.geomspace(1e-7, 1.0, 43)
out = {}
t0 = time.time()
for name in names:
    r = pitom.load_robot(name)
    lo, hi = r.limits.q_min, r.limits.q_max
    for k in range(6):
        q0 = lo + (hi - lo) * rng.uniform(0.3, 0.7, r.dof)
        q1 = np.clip(q0 + rng.uniform(-0.4, 0.4, r.dof), lo, hi)
        path = JointLine(q0, q1)
        for f in fr:
            for mode in (PlannerMode.GUARANTEED, PlannerMode.THESIS):
                view = _LimitsView(r)
                view.limits = _ScaledLimits(r.limits, r.limits.qd_max * f)
                try:
                    plan = plan_segment(view, path, 0.0, 0.0, mode=mode)
                except pitom.PitomError as e:
                    out.setdefault((name, mode.name, "refused"), []).append((k, f, str(e)[:80]))
                    continue
                w = worst(r, path, plan, view.limits.qd_max)
                key = (name, mode.name)
                if key not in out or w > out[key][0]:
                    out[key] = (w, k, f)
for k, v in sorted(out.items(), key=str):
    print(k, v if not isinstance(v, list) else (len(v), v[:3]))
print("seconds", round(time.time() - t0, 1))
