"""Review 16: the default mode's one-call route (tvp._FUSE True, _driver.plan_dense) against the two-call route
(tvp._FUSE False) on a larger seeded sweep than the test (tests/planning/test_review16_fuse_sweep.py's generators:
puma560 and heavy6 Cartesian lines, arcs, quadratic and cubic Béziers, speeds 0-5 1/s, torque scale 0.6-1, every
other request with boundary_slopes), counting plans equal bit for bit (repr of every field and lowering record), and
how the one-call route went on after the call (the spy counts the two-call route's _guarantee calls as "again" too).

Run:  .venv/bin/python benchmarks/review16_fuse_sweep.py
"""
import sys
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / 'tests' / 'planning'))
import numpy as np, pitom
from pitom.planning import tvp, _driver
import test_review16_fuse_sweep as T
class MP:  # a minimal monkeypatch
    def __init__(s): s.undo=[]
    def setattr(s,o,n,v): s.undo.append((o,n,getattr(o,n))); setattr(o,n,v)
    def close(s):
        for o,n,v in reversed(s.undo): setattr(o,n,v)
tot = {"requests": 0, "refused": 0, "bitwise": 0, "within_1e-12": 0, "differ": 0}
for name in ("puma560", "heavy6"):
    robot = pitom.load_robot(name)
    for seed in (100, 101, 102):
        reqs = T.requests(robot, seed, 20)
        mp = MP(); seen = T.spy(mp)
        a = [T.fields(robot, r)[0] for r in reqs]
        mp.setattr(tvp, "_FUSE", False)
        b = [T.fields(robot, r)[0] for r in reqs]
        mp.close()
        for x, y in zip(a, b):
            tot["requests"] += 1
            if isinstance(x[0], str): tot["refused"] += 1
            if repr(x) == repr(y): tot["bitwise"] += 1
            else:
                try: T.same(x, y, ""); tot["within_1e-12"] += 1
                except AssertionError: tot["differ"] += 1
        print(name, seed, {k: v for k, v in seen.items()}, flush=True)
print(tot)
# the C_GROWN / C_KNOTS resumes and refusals: few even knots, low torque scales (heavy6), as in the test
tot2 = {"requests": 0, "refused": 0, "bitwise": 0, "knots": 0, "grown": 0}
for name, seed, kn, ts in (("puma560", 17, 5, 1.0), ("heavy6", 18, 2, 0.6), ("heavy6", 18, 3, 0.35), ("heavy6", 19, 2, 0.45)):
    robot = pitom.load_robot(name)
    for i, p in enumerate(T.segments(robot, np.random.default_rng([16, seed]), 24)):
        for r in ((p, 0.0, 0.0, ts, False), (p, 4.0, 1.0, ts, True)):
            mp = MP(); seen = T.spy(mp)
            x = T.fields(robot, r, klc_knots=kn)[0]
            codes = dict(seen["codes"])
            mp.setattr(tvp, "_FUSE", False)
            y = T.fields(robot, r, klc_knots=kn)[0]
            mp.close()
            tot2["requests"] += 1
            tot2["refused"] += isinstance(x[0], str)
            tot2["bitwise"] += repr(x) == repr(y)
            tot2["knots"] += _driver.C_KNOTS in codes
            tot2["grown"] += _driver.C_GROWN in codes
print(tot2)
