"""The achieved (planned) TCP speed per segment against the programmed one, in the record and the report (user trial
2, Q5: a cell engineer's first check was missing)."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.analysis.metrics import MetricError, tcp_positions, tcp_speeds
from pitom.job import RunOptions, plan_job
from pitom.job.record import segment_rows
from pitom.program.rapid import parse_program

from run_support import corner_program


@pytest.fixture(scope="module")
def run():
    robot = pitom.load_robot("puma560")
    program = parse_program(corner_program((0, 0, -1), (0, 1, 0), length=120, zone=10, speed=200), "corner.mod")
    return robot, plan_job(program, robot, RunOptions(schemes=("proposed",)))[0]


def test_tcp_speeds_are_the_derivative_of_the_tcp_positions(run):
    """‖J_v q̇‖ against a central difference of fk along the planned trajectory (error O(h²) ≈ 1e-7 m/s here)."""
    robot, r = run
    t = np.linspace(0.01, r.traj.duration - 0.01, 200)
    h = 1e-5
    q, qd = r.traj.at_time(t)[:2]
    fd = (tcp_positions(robot, r.traj.at_time(t + h)[0]) - tcp_positions(robot, r.traj.at_time(t - h)[0])) / (2 * h)
    np.testing.assert_allclose(tcp_speeds(robot, q, qd), np.linalg.norm(fd, axis=1), rtol=0, atol=1e-6)
    with pytest.raises(MetricError, match="differ in shape"):
        tcp_speeds(robot, q, qd[:-1])


def test_segment_rows_give_the_largest_planned_tcp_speed_and_the_programmed_one(run):
    robot, r = run
    rows = segment_rows(r)
    lines = [row for row in rows if row["kind"] == "line"]
    assert len(lines) == 2 and all(row["programmed_mm_s"] == pytest.approx(200.0, rel=1e-12) for row in lines)
    for row in lines:  # the cap ṡ ≤ v/‖p'‖ is kept (docs/motion.md section 7) and 120 mm lines reach it
        assert 0.99 * 200.0 <= row["tcp_speed_max_mm_s"] <= 200.0 * (1 + 1e-9)
    blends = [row for row in rows if row["kind"] == "blend"]
    assert blends and all(row["programmed_mm_s"] is None for row in blends)
    assert all(0.0 < row["tcp_speed_max_mm_s"] <= 200.0 * (1 + 1e-9) for row in blends)
    # the largest over the run's 1 ms grid of each segment: the same as the grid's own maximum in all
    assert max(row["tcp_speed_max_mm_s"] for row in rows) == pytest.approx(1e3 * r.planned_tcp_speed.max(), rel=1e-15)
