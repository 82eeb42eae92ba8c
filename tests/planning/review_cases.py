"""The seeded segment stream of the issue-4 review sweep (k-th draw of a seed), so its findings are tests.

The draws follow the reviewer's generator exactly (robot by k mod 3, segment kind, options, boundary speeds);
only the k-th case is returned (the earlier ones are drawn, not planned)."""

from __future__ import annotations

import numpy as np

import pitom
from pitom.errors import PathError
from pitom.path import CartesianArc, CartesianLine
from pitom.planning import CurvatureKnots, TuningMode

from planning_segments import random_cartesian_segment, random_joint_segment

_ROBOTS: dict = {}


def _robot(name):
    if name not in _ROBOTS:
        _ROBOTS[name] = pitom.load_robot(name)
    return _ROBOTS[name]


def _options():
    return [dict(), dict(tuning=TuningMode.SIMULTANEOUS), dict(predict_ramps=False), dict(interior_check=False),
            dict(torque_scale=0.6), dict(torque_scale=0.3), dict(klc_knots=3), dict(klc_knots=9),
            dict(klc_knots=CurvatureKnots()), dict(boundary_slopes=True), dict(verify=True),
            dict(verify=True, tuning=TuningMode.SIMULTANEOUS, torque_scale=0.5)]  # verify=None: THESIS (caller)


def _heavy6_cartesian(robot, kind, rng):
    base = np.array(robot.configurations["home"], float)
    for _ in range(200):
        q0 = np.clip(base + rng.uniform(-0.5, 0.5, robot.dof), robot.limits.q_min + 0.1, robot.limits.q_max - 0.1)
        X0 = robot.fk(q0)
        X1 = X0.copy()
        a = rng.standard_normal(3)
        a *= rng.uniform(0.08, 0.25) / np.linalg.norm(a)
        try:
            X1[:3, 3] += a
            if kind == "line":
                return CartesianLine(robot, X0, X1, q0)
            b = rng.standard_normal(3)
            b -= (b @ a) / (a @ a) * a
            b *= 0.4 * np.linalg.norm(a) / np.linalg.norm(b)
            return CartesianArc(robot, X0, X0[:3, 3] + 0.5 * a + b, X1, q0)
        except PathError:
            continue
    return None


def sweep_case(seed: int, index: int):
    """(robot, path, sd0, sdf, options) of draw ``index`` of the review sweep with ``seed``."""
    rng = np.random.default_rng(seed)
    opts_list = _options()
    for k in range(index + 1):
        name = ("planar2", "puma560", "heavy6")[k % 3]
        robot = _robot("planar2-vertical" if name == "planar2" else name)  # the reviewer's planar2 was vertical
        try:
            if name == "planar2":
                kind = ("line", "bezier")[rng.integers(2)]
                path = random_joint_segment(kind, robot, rng)
            elif name == "heavy6" and rng.random() < 0.5:
                path = random_joint_segment("line", robot, rng)
            else:
                kind = ("line", "arc")[rng.integers(2)]
                path = _heavy6_cartesian(robot, kind, rng) if name == "heavy6" else random_cartesian_segment(kind, robot, rng)
        except Exception:  # the reviewer's generator skipped failed draws (no options drawn for them)
            if k == index:
                raise
            continue
        opts = dict(opts_list[rng.integers(len(opts_list))])
        if rng.random() < 0.3:
            opts.update(tuning=TuningMode.SIMULTANEOUS)
        scale = rng.choice([0.3, 1.0, 2.0, 5.0, 100.0])
        sd0 = float(rng.uniform(0, scale)) if rng.random() < 0.8 else 0.0
        sdf = float(rng.uniform(0, scale)) if rng.random() < 0.8 else 0.0
    return robot, path, sd0, sdf, opts
