"""Motion time against TOPP-RA on seeded sets (with the recorded plans and the dense contracts, what checks the
compiled planner now that it exists once): T/T_TOPP-RA(100) is never clearly below 1 — the default plan meets
the limits densely, so it cannot beat the time-optimal one by more than TOPP-RA's grid error — and its
median meets issue 13's goals (planar2 lines ≤ 1.05, curves ≤ 1.15; puma560 Cartesian lines held to the
curves' goal)."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.planning import PlannerMode, plan_segment
from pitom.planning.reference import toppra_reference

from planning_segments import random_cartesian_segment, random_joint_segment

GRID_SLACK = 0.98  # TOPP-RA(100) constrains its 100 grid points only: a feasible plan may be ~1 % faster


@pytest.mark.parametrize("name,kind,goal", [("planar2", "line", 1.05), ("planar2", "bezier", 1.15),
                                            ("puma560", "line", 1.15)])
def test_seeded_ratio_to_toppra(name, kind, goal):
    robot = pitom.load_robot(name)
    gen = random_joint_segment if robot.dof == 2 else random_cartesian_segment
    rng = np.random.default_rng(1313)
    ratios = {mode: [] for mode in PlannerMode}
    for _ in range(8):
        path = gen(kind, robot, rng)
        ref = toppra_reference(robot, path)
        for mode in PlannerMode:
            ratios[mode].append(plan_segment(robot, path, mode=mode).duration / ref.duration)
    for mode, r in ratios.items():
        assert float(np.median(r)) <= goal, (mode, r)
    assert min(ratios[PlannerMode.GUARANTEED]) >= GRID_SLACK
    # the guarantee only ever slows the thesis' plan down
    assert all(g >= t * (1 - 1e-12) for g, t in zip(ratios[PlannerMode.GUARANTEED], ratios[PlannerMode.THESIS]))
