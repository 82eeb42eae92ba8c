"""Seeded L–L programs whose corners turn the tool (every MoveL target rotated by 2–8° about a random axis, as
benchmarks/bench_turning.py): the blend transitions carry the Superposed orientation, evaluated by the compiled
kernel (ORIENT_SUPERPOSED, compiled_args given), and the plans keep the default planner's dense contracts —
joint speed ≤ q̇_max (1e-9), torque ≤ 1.005 τ_max on dense samples, no jump at the switches, the programmed TCP
speed — online (moves arriving while the robot moves) and with look-ahead."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.motion import MoveL, plan_motion
from pitom.path import _compiled
from pitom.path.curves import Superposed
from pitom.robot.ik import rotation_exp

from motion_support import cartesian_program, max_tcp_speed_ratio, switch_jumps

PLANNER_SPEED_TOL, PLANNER_TORQUE_TOL = 1.0 + 1e-9, 1.005  # (test_motion_plan: docs/planning.md 1.7)


def _turning(rng, r, speed):
    q0, moves = cartesian_program(rng, r, n=6, speed=speed)
    R = np.eye(3)
    out = []
    for mv in moves:
        axis = rng.normal(size=3)
        R = rotation_exp(np.radians(rng.uniform(2.0, 8.0)) * axis / np.linalg.norm(axis)) @ R
        X = np.array(mv.target, dtype=float)
        X[:3, :3] = R @ X[:3, :3]
        out.append(MoveL(X, mv.speed, zone=mv.zone))
    return q0, out


@pytest.mark.parametrize("speed, online", [(0.5, True), (2.0, True), (2.0, False)])
def test_turning_programs_keep_the_contracts(speed, online):
    r = pitom.load_robot("puma560")
    rng = np.random.default_rng(9100 + int(10 * speed))
    n_prog = n_trans = 0
    while n_prog < 3:
        q0, moves = _turning(rng, r, speed)
        arrivals = [0.0] + [0.05 * k for k in range(1, len(moves))] if online else None
        try:
            tr = plan_motion(r, q0, moves, arrivals=arrivals)
        except pitom.PitomError:
            continue  # a seeded program that leaves the workspace or crosses a singularity: typed refusal
        n_prog += 1
        for seg in tr.segments:
            path = seg.path
            if path is not None and type(getattr(path, "_orient", None)) is Superposed:
                n_trans += 1
                assert path._prm[1] == _compiled.ORIENT_SUPERPOSED and path.compiled_args() is not None
        dq, dqd = switch_jumps(tr)
        assert dq <= 1e-9 and dqd <= 1e-9
        assert max_tcp_speed_ratio(tr, moves, n=40) <= 1.0 + 1e-9
        for seg in tr.segments:
            t = np.linspace(seg.t_start, seg.t_end, 200)
            q, qd, qdd = tr._piece(seg, t)
            assert np.max(np.abs(qd) / r.limits.qd_max) <= PLANNER_SPEED_TOL
            moving = np.abs(qd).max(axis=1) > 1e-6
            tau = r.inverse_dynamics(q[moving], qd[moving], qdd[moving])
            assert np.max(np.abs(tau) / r.limits.tau_max) <= PLANNER_TORQUE_TOL
    assert n_trans >= 6  # the turning transitions were there (blended corners, not fine points)
