"""review13: a knife edge of plan_segment in the boundary speed (pre-existing: the same on 3c1e7ec and on main 9015717).

The last line of a two-MoveL heavy6 program (look-ahead, zone 0.02) planned from rest-free starts sd0 = x0 + k ulp,
k = 0 … 40, to sdf = 0: the duration is a smooth function of sd0 (±1e-9 over the 40 ulps) except at a few isolated
ulps, where it is ≈ 2.9e-4 relative longer (1.32549 → 1.32587 s; the cruise 0.758417 → 0.758195 falls below sd0).
A rounding change of the boundary speed upstream (turnc's compiled Superposed law: ≤ 2.6e-15 on the transition) moves
the whole program's duration by 2e-4. Cause and fix (2026-12-24, docs/planning.md 1.6): the scan of `_core.largest_feasible_speed` let a lower candidate
that held exactly win over the band's top root failing its ill-conditioned row (s_a ≈ 7.9e-6) by rounding; the top
root is now also tried stepped inward. After the fix this prints no odd ulps (tests/planning/test_knife_edge_sd0.py).
Run: PYTHONPATH=<tree> .venv/bin/python benchmarks/review13_knife_edge.py
"""
import sys
from pathlib import Path

import numpy as np

import pitom
from pitom.motion import MoveL, plan_motion
from pitom.planning import plan_segment

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "planning"))
from test_knife_edge_sd0 import Q0, T1, T2  # noqa: E402  (the program of the regression test)


def main():
    r = pitom.load_robot("heavy6")
    prog = [MoveL(np.array(T1), 0.9026565488900128, zone=0.02), MoveL(np.array(T2), 1.1092819059981023, zone=0.02)]
    tr = plan_motion(r, np.array(Q0), prog)
    print(f"program duration {tr.duration!r}; last segment sd0 {tr.segments[-1].plan.sd0!r}")
    path = tr.segments[-1].path
    x = 0.7583270327321245
    durs = []
    for k in range(41):
        p = plan_segment(r, path, float(x), 0.0)
        durs.append(p.duration)
        x = np.nextafter(x, 1.0)
    d = np.array(durs)
    base = np.median(d)
    odd = [(k, d[k], float(d[k] / base - 1.0)) for k in range(d.size) if abs(d[k] / base - 1.0) > 1e-9]
    print(f"41 consecutive ulps of sd0: median duration {base!r}; off the median by > 1e-9 relative: {odd}")


if __name__ == "__main__":
    main()
