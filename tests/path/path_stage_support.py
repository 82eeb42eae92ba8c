"""Shared set-up of the path-stage shortcut tests (test_path_stage_fast, test_path_stage_latpath)."""
import numpy as np

from pitom.path import CartesianLine
from pitom.robot.ik import rotation_exp


def line_pair(robot, rng, turn=True):
    """Two lazily checked puma560 lines meeting at a corner near qn (seeded by rng), turning the tool if ``turn``."""
    q0 = np.array(robot.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1]) + rng.uniform(-0.1, 0.1, 6)
    X0 = robot.fk(q0)
    X1, X2 = X0.copy(), X0.copy()
    X1[:3, 3] += rng.uniform(-0.08, 0.08, 3)
    X2[:3, 3] = X1[:3, 3] + rng.uniform(-0.08, 0.08, 3)
    if turn:
        X1[:3, :3] = rotation_exp(rng.uniform(-0.3, 0.3, 3)) @ X0[:3, :3]
        X2[:3, :3] = rotation_exp(rng.uniform(-0.3, 0.3, 3)) @ X1[:3, :3]
    a = CartesianLine(robot, X0, X1, q0, lazy_check=True)
    b = CartesianLine(robot, X1, X2, a.q_end, lazy_check=True)
    return a, b
