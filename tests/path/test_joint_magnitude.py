"""Issue 10, item 3: joint paths whose numbers would overflow f' or f'' are PathErrors up front (a control
point of 1e308 in JointBezier gave NaN tangents), and the Bézier curve under CartesianBezier refuses
overflowing tangents."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.errors import PathError
from pitom.path import JointBezier, JointLine
from pitom.path.curves import BezierCurve
from pitom.path.joint import JOINT_POSITION_MAX


@pytest.mark.parametrize("v", [1e308, -1e308, 1e200, 1e6, np.nextafter(JOINT_POSITION_MAX, np.inf)])
def test_a_control_point_beyond_the_joint_bound_is_a_path_error(v):
    with np.errstate(all="raise"):  # refused before any arithmetic could overflow
        with pytest.raises(PathError, match=r"JointBezier: ctrl_pts\[1\] joint 1 = .* is beyond \|q\| ≤ 1000"):
            JointBezier([[0.0, 0.0], [v, 0.0], [1.0, 1.0]])
        with pytest.raises(PathError, match=r"JointBezier: ctrl_pts\[3\] joint 2"):
            JointBezier([[0.0, 0.0], [0.5, 0.0], [1.0, 1.0], [1.0, v]])
        with pytest.raises(PathError, match=r"JointLine: q1 joint 2 = .* is beyond"):
            JointLine([0.0, 0.0], [1.0, v])


def test_at_the_bound_the_tangents_are_finite_and_exact():
    """The extreme admitted curve: f' and f'' from the hodographs are finite and equal the closed form."""
    m = JOINT_POSITION_MAX
    b = JointBezier([[-m, m], [m, -m], [-m, m], [m, -m]])
    s = np.linspace(0.0, 1.0, 11)
    q, dq, ddq = b.evaluate(s)
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(dq)) and np.all(np.isfinite(ddq))
    # P = m (−1, 1, −1, 1): f'(0) = 3(P1 − P0) = 6m, f''(0) = 6(P2 − 2P1 + P0) = −24m
    assert dq[0, 0] == pytest.approx(6 * m, rel=1e-15) and ddq[0, 0] == pytest.approx(-24 * m, rel=1e-15)
    line = JointLine([-m, -m], [m, m])
    assert np.all(line.evaluate(0.5)[1] == 2 * m)


@pytest.mark.parametrize("v", [1e308, 1.7e308])
def test_a_cartesian_bezier_curve_with_overflowing_tangents_is_a_path_error(v):
    with pytest.raises(PathError, match="tangents overflow"):
        BezierCurve([[0.0, 0.0, 0.0], [v, 0.0, 0.0], [-v, 1.0, 0.0]])
    with pytest.raises(PathError, match="non-finite"):
        BezierCurve([[0.0, 0.0, 0.0], [np.inf, 0.0, 0.0], [1.0, 1.0, 0.0]])
