"""A line's poses (``CartesianSegment._poses``: the end pose each Cartesian move of pitom.motion starts from, the Python
construction check's grid) take the p and R of the line's and the slerp's own ``eval`` without their tangents: the same
expressions, so the same floats as the full pose law (``_geometry``), on lines with and without a rotation and on
their parts."""

from __future__ import annotations

import numpy as np

import pitom
from pitom.path import CartesianLine
from pitom.robot.ik import rotation_exp


def test_line_poses_are_the_pose_law_bit_for_bit():
    r = pitom.load_robot("puma560")
    q0 = np.array(r.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])
    X0 = r.fk(q0)
    rng = np.random.default_rng(1223)
    checked = 0
    for k in range(12):
        X1 = X0.copy()
        X1[:3, 3] += rng.uniform(-0.06, 0.06, 3)
        if k % 2:
            X1[:3, :3] = rotation_exp(rng.uniform(-0.2, 0.2, 3)) @ X1[:3, :3]
        line = CartesianLine(r, X0, X1, q0, lazy_check=True)
        s = np.concatenate([[0.0, 1.0], rng.uniform(0.0, 1.0, 5)])
        for seg in (line, line.sub(0.2, 0.7)):
            p, _, _, R, _, _ = seg._geometry(s)
            X = seg._poses(s)
            assert np.array_equal(X[:, :3, 3], p) and np.array_equal(X[:, :3, :3], R)
            assert np.array_equal(X[:, 3], np.tile([0.0, 0.0, 0.0, 1.0], (s.size, 1)))
            checked += 1
    assert checked == 24
