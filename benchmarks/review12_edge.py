"""Review 12: edge requests on two trees (zero tangents at an end, a 1e-7 rad path, one joint moving, a cubic Bezier,
a user path with a zero tangent; speeds 0 .. 1e6, sd_max 1e-9 .. 1e300, 2/3/9/curvature knots, both modes, boundary_slopes;
200 plans in a row through one reused TVPPlanner and the first again).

    PYTHONPATH=<tree> .venv/bin/python benchmarks/review12_edge.py OUT.pkl   (compare the pickles with ==)
"""
import sys, pickle, numpy as np
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parent))
import review12_compare as rc
import pitom
from pitom.path import JointLine, JointBezier, CartesianLine
from pitom.planning import plan_segment, PlannerMode, TuningMode, CurvatureKnots
from pitom.planning.tvp import TVPPlanner
out = []
robots = {m: pitom.load_robot(m) for m in ("planar2", "planar2-vertical", "puma560")}
for name, r in robots.items():
    lo, hi = np.maximum(r.limits.q_min, -3.0), np.minimum(r.limits.q_max, 3.0)
    q0 = lo + 0.4 * (hi - lo); q1 = lo + 0.6 * (hi - lo); qm = lo + 0.55 * (hi - lo)
    paths = {"zero_tan0": lambda: JointBezier([q0, q0, q1], robot=r), "zero_tan1": lambda: JointBezier([q0, q1, q1], robot=r),
             "tiny": lambda: JointLine(q0, q0 + 1e-7, robot=r), "onejoint": lambda: JointLine(q0, q0 + np.eye(r.dof)[0] * 0.3, robot=r),
             "cubic": lambda: JointBezier([q0, qm + 0.5, q1 - 0.5, q1], robot=r),
             "user_zero": lambda: rc.UserPath(JointBezier([q0, q0, q1], robot=r))}
    for pk, mk in paths.items():
        try:
            path = mk()
        except Exception as e:
            out.append((name, pk, "path", type(e).__name__, str(e))); continue
        for sd0, sdf in [(0, 0), (1e6, 1e6), (1e6, 0), (0, 1e3), (1e3, 1e3), (5.0, 5.0)]:
            for cap in [None, 1e-9, 1e-3, 1e300]:
                for kn in [3, 9, CurvatureKnots(), 2]:
                    for mode in PlannerMode:
                        for bs in (False, True):
                            out.append((name, pk, sd0, sdf, cap, repr(kn), mode.value, bs, rc.run(lambda: plan_segment(
                                r, path, sd0, sdf, sd_max=cap if cap is not None else np.inf, klc_knots=kn, mode=mode,
                                boundary_slopes=bs))))
    # a reused planner through many requests in a row (scratch reuse), then the first one again
    pl = TVPPlanner(r, mode=PlannerMode.THESIS, klc_knots=7)
    rng = np.random.default_rng(5)
    first = None
    for i in range(200):
        kind = str(rng.choice(["cline", "carc", "trans", "jbez4", "jline", "user"]))
        try:
            path = rc.make_path(rng, r, kind)
        except Exception:
            continue
        v = float(rng.choice([0, 3, 30, 1e3, 1e6]))
        rec = rc.run(lambda: pl.plan(path, v, v * 0.7))
        if first is None and rec[0] == "plan":
            first = (path, v)
        out.append((name, "reuse", i, kind, v, rec))
    out.append((name, "again", rc.run(lambda: pl.plan(first[0], first[1], first[1] * 0.7))))
pickle.dump(out, open(sys.argv[1], "wb"))
print(len(out))
