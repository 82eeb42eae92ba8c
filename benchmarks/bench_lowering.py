"""The cost of the lowering requests of the motion stage (docs/planning.md 4, "free boundary speeds").

plan_segment on the puma560 L–L blend transition of tests/planning/test_tvp_through_rest.py (sd_max 244.65)
with sd0 = sdf = r: r = 1, 10 need no lowering, r = 20 the (5.11) lowering, two raises back and the back-off
from rest, r = 40 also (5.8) lowerings (the Python loop of tvp._Planner, the driver's C_LOWER). Median CPU
time of 5 rounds of N calls, each request as a ratio to the rest-to-rest plan of the same path in the same run
(the anchor), in both planner modes; the plan's lowering causes and shape are printed so that a change of the
answer shows.

Run:  .venv/bin/python benchmarks/bench_lowering.py [N]
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "planning"))

import pitom  # noqa: E402
from pitom.planning import PlannerMode, plan_segment  # noqa: E402

import test_tvp_through_rest as case  # noqa: E402

REQUESTS = (1.0, 10.0, 20.0, 40.0)


def _cpu(fn, n, rounds=5):
    """Median over ``rounds`` of the CPU time per call of n calls [s]."""
    per = []
    for _ in range(rounds):
        t0 = time.process_time()
        for _ in range(n):
            fn()
        per.append((time.process_time() - t0) / n)
    return statistics.median(per)


def main(n=20):
    robot = pitom.load_robot("puma560")
    path = case.transition.__wrapped__(robot)
    for mode in (PlannerMode.THESIS, PlannerMode.GUARANTEED):
        def run(r, mode=mode):
            return plan_segment(robot, path, r, r, sd_max=case._SD_MAX, mode=mode)

        for r in (0.0, *REQUESTS):
            run(r)  # compile and warm
        rest = _cpu(lambda: run(0.0), n)
        print(f"{mode.name}: rest to rest {rest * 1e6:.0f} us")
        for r in REQUESTS:
            t = _cpu(lambda r=r: run(r), n)
            p = run(r)
            causes = ", ".join(lw.cause for lw in p.report.lowerings) or "none"
            print(f"  r = {r:4.0f}: {t * 1e6:6.0f} us = {t / rest:5.2f} x rest to rest | sd0 {p.sd0:.9g} sdf {p.sdf:.9g} "
                  f"t_f {p.duration:.9g} s | lowerings: {causes}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 20)
