"""Seeded random segment generators for the planner tests (invalid draws are redrawn, boundedly)."""

from __future__ import annotations

import numpy as np

from pitom.errors import PathError
from pitom.path import CartesianArc, CartesianLine, JointBezier, JointLine


def _q_inside(robot, rng, margin=0.15):
    lo = np.maximum(robot.limits.q_min, -np.pi)
    hi = np.minimum(robot.limits.q_max, np.pi)
    while True:
        q = rng.uniform(lo + margin * (hi - lo), hi - margin * (hi - lo))
        if robot.dof == 2 and abs(np.sin(q[1])) < 0.3:
            continue
        if robot.dof == 6 and abs(np.sin(q[4])) < 0.3:
            continue
        return q


def random_joint_segment(kind, robot, rng):
    lo, hi = robot.limits.q_min, robot.limits.q_max
    for _ in range(200):
        q0 = _q_inside(robot, rng)
        q1 = np.clip(q0 + rng.uniform(-1.5, 1.5, robot.dof), lo + 0.05, hi - 0.05)
        if np.linalg.norm(q1 - q0) < 0.3:
            continue
        if kind == "line":
            return JointLine(q0, q1)
        d = q1 - q0
        n = np.array([-d[1], d[0]]) if robot.dof == 2 else rng.standard_normal(robot.dof)
        mid = 0.5 * (q0 + q1) + rng.uniform(-0.4, 0.4) * n * np.linalg.norm(d) / np.linalg.norm(n)
        mid = np.clip(mid, lo + 0.05, hi - 0.05)
        return JointBezier([q0, mid, q1])
    raise AssertionError("joint segment generator failed")


def random_cartesian_segment(kind, robot, rng):
    base = np.array(robot.configurations["qn"], dtype=float)
    for _ in range(200):
        q0 = np.clip(base + rng.uniform(-0.5, 0.5, robot.dof), robot.limits.q_min + 0.1, robot.limits.q_max - 0.1)
        X0 = robot.fk(q0)
        X1 = X0.copy()
        a = rng.standard_normal(3)
        a *= rng.uniform(0.08, 0.25) / np.linalg.norm(a)
        try:
            if kind == "line":
                X1[:3, 3] += a
                return CartesianLine(robot, X0, X1, q0)
            b = rng.standard_normal(3)
            b -= (b @ a) / (a @ a) * a
            b *= 0.4 * np.linalg.norm(a) / np.linalg.norm(b)
            via = X0[:3, 3] + 0.5 * a + b
            X1[:3, 3] += a
            return CartesianArc(robot, X0, via, X1, q0)
        except PathError:
            continue
    raise AssertionError("Cartesian segment generator failed")
