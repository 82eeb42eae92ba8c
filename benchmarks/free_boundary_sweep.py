"""The free-boundary answer against the request on the through-rest reproducer (docs/planning.md, section 5).

plan_segment on the puma560 L–L blend transition of tests/planning/test_tvp_through_rest.py with
sd0 = sdf = r: the returned boundary speeds, the cruise (peak) speed, the duration and the tuning case.

Run:  .venv/bin/python benchmarks/free_boundary_sweep.py
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "planning"))

import pitom  # noqa: E402
from pitom.planning import plan_segment  # noqa: E402

import test_tvp_through_rest as case  # noqa: E402


def main():
    robot = pitom.load_robot("puma560")
    path = case.transition.__wrapped__(robot)
    rest = plan_segment(robot, path, 0.0, 0.0, sd_max=case._SD_MAX)
    print(f"rest to rest: t_f {rest.duration:.5f} s")
    for r in (1, 5, 10, 15, 19, 19.5, 19.8, 19.9, 20, 21, 22, 25, 30, 40, 60, 98.4):
        p = plan_segment(robot, path, r, r, sd_max=case._SD_MAX)
        print(f"request {r:6.2f}: sd0 {p.sd0:8.4f} sdf {p.sdf:8.4f} peak {p.sd_cruise:8.4f} s_a {p.s_a:.4f} "
              f"s_c {p.s_c:.4f} t_f {p.duration:.5f} s  {p.report.tuning.name}")


if __name__ == "__main__":
    main()
