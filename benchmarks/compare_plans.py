"""Plans of two trees compared (issue 13 item 4: kernel rewrites must keep the plans): benchmark 2's puma560
Cartesian lines and arcs (12 each, ``bench_tvp.puma_segments``), 10 more of each (seed 11) also with seeded boundary
speeds (sd0, sdf ≤ 2, and sd0 ≤ 5 to rest), and the L–L blend transition of tests/planning/test_tvp_through_rest with
boundary requests 1–40 and its REQUESTS — each in both modes (THESIS, GUARANTEED) and both tunings. Per plan:
t_f, t_a, t_c, s_a, s_c, sd0, sdf, the cruise speed and the ramp accelerations, ``at_time`` at 41 times, the
checkpoint torques, the DT / JT / extra-DT counts, the lowerings, the tuning case and the region (or the error).

Run:  PYTHONPATH=<tree A> .venv/bin/python benchmarks/compare_plans.py dump a.pkl
      PYTHONPATH=<tree B> .venv/bin/python benchmarks/compare_plans.py dump b.pkl
      .venv/bin/python benchmarks/compare_plans.py compare a.pkl b.pkl
"""

from __future__ import annotations

import os
import pickle
import sys

import numpy as np

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, _HERE)
sys.path.insert(0, os.path.join(_HERE, "..", "tests", "planning"))


def dump(path_out):
    """Plan every job of the set in both modes and tunings; pickle the results to path_out."""
    import pitom
    from pitom.planning import PlannerMode, TuningMode, plan_segment
    from pitom.path import CartesianLine, blend_transition
    from bench_tvp import puma_segments
    from test_tvp_through_rest import _X0, _X1, _QA, _X1B, _X2, _QB, _RHO, REQUESTS
    print(pitom.__file__, file=sys.stderr)
    robot = pitom.load_robot("puma560")
    segs = [("line", p) for p in puma_segments(robot, 12, kind="line")] + [("arc", p) for p in puma_segments(robot, 12, kind="arc")]
    segs += [("line2", p) for p in puma_segments(robot, 10, seed=11, kind="line")] + [("arc2", p) for p in puma_segments(robot, 10, seed=11, kind="arc")]
    a = CartesianLine(robot, np.array(_X0), np.array(_X1), np.array(_QA), check_points=201, lazy_check=True)
    b = CartesianLine(robot, np.array(_X1B), np.array(_X2), np.array(_QB), check_points=201, lazy_check=True)
    trans, _ = blend_transition(a, b, _RHO, robot=robot, joint_cut="fraction")
    rng = np.random.default_rng(5)
    out = {}
    jobs = []
    for k, (kind, p) in enumerate(segs):
        jobs.append((f"{kind}{k}", p, 0.0, 0.0))
        if kind.endswith("2"):
            jobs.append((f"{kind}{k}b", p, float(rng.uniform(0, 2)), float(rng.uniform(0, 2))))
            jobs.append((f"{kind}{k}c", p, float(rng.uniform(0, 5)), 0.0))
    for r in [(1.0, 1.0), (10.0, 10.0), (20.0, 20.0), (40.0, 40.0)] + REQUESTS:
        jobs.append((f"trans{r}", trans, float(r[0]), float(r[1])))
    for name, p, sd0, sdf in jobs:
        for mode in (PlannerMode.THESIS, PlannerMode.GUARANTEED):
            for tun in (TuningMode.SEQUENTIAL, TuningMode.SIMULTANEOUS):
                key = f"{name}|{mode.name}|{tun.name}"
                try:
                    pl = plan_segment(robot, p, sd0, sdf, mode=mode, tuning=tun)
                except pitom.PitomError as e:
                    out[key] = ("err", type(e).__name__, str(e)); continue
                t = np.linspace(0, pl.t_f, 41)
                at = np.array([np.asarray(pl.at_time(x), dtype=float).ravel() for x in t])
                sc = np.array([pl.t_f, pl.t_a, pl.t_c, pl.s_a, pl.s_c, pl.sd0, pl.sdf, pl.sd_cruise, pl.sdd_start, pl.sdd_end])
                cnt = (pl.dynamics_evaluations, pl.jacobian_evaluations, getattr(pl, "extra_dynamics_evaluations", -1),
                       tuple(pl.lowered), str(pl.tuning), str(pl.region))
                out[key] = ("ok", sc, at, np.asarray(pl.checkpoint_torque), cnt)
    pickle.dump(out, open(path_out, "wb"))
    print(len(out), "plans", file=sys.stderr)


def compare(path_a, path_b):
    """Print the plans that differ between two dumps and the largest relative differences."""
    A, B = pickle.load(open(path_a, "rb")), pickle.load(open(path_b, "rb"))
    assert A.keys() == B.keys()
    worst = {"scalars": (0, None), "at_time": (0, None), "torque": (0, None)}
    diffs = 0; bit = 0
    for k in A:
        a, b = A[k], B[k]
        if a[0] != b[0] or (a[0] == "err" and a != b):
            print("DIFF status", k, a[:2], b[:2]); diffs += 1; continue
        if a[0] == "err":
            continue
        if a[4] != b[4]:
            print("DIFF counts", k, a[4], b[4]); diffs += 1
        same = True
        for name, i in (("scalars", 1), ("at_time", 2), ("torque", 3)):
            x, y = a[i], b[i]
            if x.shape != y.shape:
                print("DIFF shape", k, name); diffs += 1; same = False; continue
            d = float(np.max(np.abs(x - y) / (1 + np.abs(x)))) if x.size else 0.0
            if not np.array_equal(x, y, equal_nan=True):
                same = False
            if d > worst[name][0]:
                worst[name] = (d, k)
        bit += same
    print(f"{len(A)} plans, {bit} bit-identical, {diffs} differing in status/counts/shape; largest relative differences:", worst)


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "dump":
        dump(sys.argv[2])
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        compare(sys.argv[2], sys.argv[3])
    else:
        sys.exit(__doc__)
