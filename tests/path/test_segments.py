"""Segments: f', f'' against finite differences (5.2)/(5.3), geometry of lines/arcs/Béziers, shapes."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.interpolate import BPoly
from scipy.spatial.transform import Rotation, Slerp

from pitom.errors import PathError
from pitom.path import CartesianArc, CartesianLine, JointBezier, JointLine
from pitom.robot import ik as IK

ROBOTS = ("planar2", "puma560", "heavy6")
KINDS = ("joint_line", "joint_bezier2", "joint_bezier3", "line", "arc", "bezier2", "bezier3")


@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("kind", KINDS)
def test_derivatives_match_finite_differences(gen, robots, name, kind):
    """f' and f'' agree with Richardson-extrapolated central differences of f to 1e-6 relative,
    each relative to its own size: f' to the largest |f'| entry, f'' to the largest |f''| entry of
    the segment on the sample (f'' ≡ 0 for joint lines, where the differences must vanish to
    1e-6 |f'|)."""
    robot = robots[name]
    rng = np.random.default_rng(1000 + KINDS.index(kind))
    s = np.linspace(0.02, 0.98, 9)
    for _ in range(3):
        seg = gen.random_segment(kind, robot, rng)
        _assert_fd(gen, seg, s)


def _assert_fd(gen, seg, s, rel=1e-6):
    q, dq, ddq = seg.evaluate(s)
    fd1, fd2 = gen.fd_derivatives(seg, s)
    assert np.abs(fd1 - dq).max() <= rel * np.abs(dq).max()
    if isinstance(seg, JointLine):
        assert np.all(ddq == 0.0)
        assert np.abs(fd2).max() <= rel * np.abs(dq).max()
    else:
        assert np.abs(fd2 - ddq).max() <= rel * np.abs(ddq).max()


@pytest.mark.parametrize("kind", KINDS)
def test_shapes_and_bad_s(gen, robots, kind):
    robot = robots["puma560"]
    seg = gen.random_segment(kind, robot, np.random.default_rng(2))
    q, dq, ddq = seg.evaluate(0.3)
    assert q.shape == dq.shape == ddq.shape == (6,)
    q, dq, ddq = seg.evaluate(np.linspace(0, 1, 5))
    assert q.shape == dq.shape == ddq.shape == (5, 6)
    assert np.allclose(seg.evaluate(0.0)[0], seg.q_start) and np.allclose(seg.evaluate(1.0)[0], seg.q_end)
    for bad in (-1e-12, 1.0 + 1e-12, np.nan, [0.2, np.nan]):
        with pytest.raises(PathError, match=r"s\[0\]|s\[1\]|outside|finite"):
            seg.evaluate(bad)
    with pytest.raises(PathError, match="1-D"):
        seg.evaluate(np.zeros((2, 2)))
    if hasattr(seg, "pose"):
        assert seg.pose(0.5).shape == (4, 4) and seg.pose(np.array([0.1, 0.2])).shape == (2, 4, 4)
        assert seg.length > 0


@pytest.mark.parametrize("kind", KINDS)
def test_sub_segment_is_the_same_curve(gen, robots, kind):
    robot = robots["heavy6"]
    seg = gen.random_segment(kind, robot, np.random.default_rng(4))
    s0, s1 = 0.2, 0.7
    part = seg.sub(s0, s1)
    t = np.linspace(0, 1, 6)
    q_part, dq_part, _ = part.evaluate(t)
    q_full, dq_full, _ = seg.evaluate(s0 + t * (s1 - s0))
    assert np.abs(q_part - q_full).max() < 1e-9
    # reparameterized by a constant factor (arc length / linear map): f'_part = (s1 - s0) f'
    assert np.abs(dq_part - (s1 - s0) * dq_full).max() < 1e-8 * max(1.0, np.abs(dq_full).max())


def test_joint_bezier_against_scipy_bpoly():
    rng = np.random.default_rng(0)
    for k in (3, 4):
        ctrl = rng.standard_normal((k, 6))
        seg = JointBezier(ctrl)
        ref = BPoly(ctrl[:, None, :], [0.0, 1.0])
        s = np.linspace(0, 1, 11)
        q, dq, ddq = seg.evaluate(s)
        assert np.abs(q - ref(s)).max() < 1e-13
        assert np.abs(dq - ref.derivative(1)(s)).max() < 1e-12
        assert np.abs(ddq - ref.derivative(2)(s)).max() < 1e-12
    line = JointLine(ctrl[0], ctrl[-1])
    assert np.abs(line.evaluate(0.25)[0] - (0.75 * ctrl[0] + 0.25 * ctrl[-1])).max() < 1e-15


def _tcp(robot, seg, s):
    return robot.fk(seg.evaluate(s)[0])


@pytest.mark.parametrize("name", ["puma560", "heavy6"])
def test_cartesian_line_on_the_line_with_slerp_orientation(gen, robots, name):
    robot = robots[name]
    rng = np.random.default_rng(21)
    s = np.linspace(0, 1, 23)
    for _ in range(4):
        seg, given = gen.random_segment_with_inputs("line", robot, rng)
        X0, X1 = given["X0"], given["X1"]  # the poses the segment was asked to join
        T = _tcp(robot, seg, s)
        p_line = X0[:3, 3] + s[:, None] * (X1[:3, 3] - X0[:3, 3])  # arc length ∝ s
        assert np.abs(T[:, :3, 3] - p_line).max() <= 1e-9
        ref = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([X0[:3, :3], X1[:3, :3]])))(s)
        ang = (Rotation.from_matrix(T[:, :3, :3]) * ref.inv()).magnitude()
        assert ang.max() <= 1e-9
        # the branch chosen at s = 0 is kept
        assert all(IK.branch_of(robot, q) == seg.branch for q in seg.evaluate(s)[0])


def test_planar2_line_accepts_positions(gen, robots):
    robot = robots["planar2"]
    q0 = np.array([-0.7, 1.4])
    p0 = robot.fk(q0)[:3, 3]
    p1 = p0 + np.array([0.3, 0.4, 0.0])
    seg = CartesianLine(robot, p0, p1, q0)
    s = np.linspace(0, 1, 11)
    P = _tcp(robot, seg, s)[:, :3, 3]
    assert np.abs(P - (p0 + s[:, None] * (p1 - p0))).max() <= 1e-9
    assert seg.length == pytest.approx(0.5, abs=1e-15)


def _circle_through(p0, via, p1):
    """Centre, radius, unit normal and the angles of via and p1 (from p0, right hand about the
    normal) of the circle through three points, by a 3×3 linear solve (perpendicular bisectors)."""
    n = np.cross(via - p0, p1 - p0)
    A = np.array([via - p0, p1 - p0, n])
    rhs = np.array([(via - p0) @ (via + p0) / 2, (p1 - p0) @ (p1 + p0) / 2, n @ p0])
    c = np.linalg.solve(A, rhs)
    r = np.linalg.norm(p0 - c)
    n = n / np.linalg.norm(n)
    u = (p0 - c) / r
    v = np.cross(n, u)
    ang = lambda p: np.arctan2((p - c) @ v, (p - c) @ u) % (2 * np.pi)
    phi_v, phi_1 = ang(via), ang(p1)
    if phi_v > phi_1:  # via is passed going the other way round
        n, phi_v, phi_1 = -n, 2 * np.pi - phi_v, 2 * np.pi - phi_1
    return c, r, n, phi_v, phi_1


@pytest.mark.parametrize("name", ["puma560", "heavy6", "planar2"])
def test_cartesian_arc_on_the_circle(gen, robots, name):
    """The TCP runs on the circle through the given start, via and end points (centre computed here,
    not read from the segment), at a constant angle rate, and passes the via point at the s its angle
    gives to 1e-12 r."""
    robot = robots[name]
    rng = np.random.default_rng(31)
    s = np.linspace(0, 1, 21)
    for _ in range(3):
        seg, given = gen.random_segment_with_inputs("arc", robot, rng)
        X0, X1, via = given["X0"], given["X1"], given["via"]
        c, r, n, phi_v, phi_1 = _circle_through(X0[:3, 3], via, X1[:3, 3])
        assert seg.translation_length == pytest.approx(r * phi_1, rel=1e-12)
        P = _tcp(robot, seg, s)[:, :3, 3]
        assert np.abs(np.linalg.norm(P - c, axis=1) - r).max() <= 1e-9
        assert np.abs((P - c) @ n).max() <= 1e-9
        # equal angle per s step: chords between consecutive samples are equal (arc length ∝ s)
        chords = np.linalg.norm(np.diff(P, axis=0), axis=1)
        assert np.ptp(chords) <= 1e-9
        assert np.linalg.norm(P[0] - X0[:3, 3]) <= 1e-12 * r and np.linalg.norm(P[-1] - X1[:3, 3]) <= 1e-12 * r
        p_via = _tcp(robot, seg, phi_v / phi_1)[:3, 3]
        assert np.linalg.norm(p_via - via) <= 1e-12 * r
        if name != "planar2":
            ref = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([X0[:3, :3], X1[:3, :3]])))(s)
            T = _tcp(robot, seg, s)
            assert (Rotation.from_matrix(T[:, :3, :3]) * ref.inv()).magnitude().max() <= 1e-9


def test_arc_through_three_points_and_from_centre(gen, robots):
    robot = robots["puma560"]
    q0 = gen.random_q(robot, np.random.default_rng(8))
    X0 = robot.fk(q0)
    c = X0[:3, 3] + np.array([0.05, 0.02, 0.0])
    n = np.array([0.0, 0.0, 1.0])
    seg = CartesianArc.from_centre(robot, X0, c, n, 1.2, q0)
    r = np.linalg.norm(X0[:3, 3] - c)
    # the arc by definition: X0's position turned about the axis (c, n) by s · 1.2 rad (scipy rotation)
    s = np.linspace(0, 1, 9)
    P_ref = c + Rotation.from_rotvec(np.outer(s * 1.2, n)).apply(X0[:3, 3] - c)
    P = _tcp(robot, seg, s)[:, :3, 3]
    assert np.abs(P - P_ref).max() <= 1e-9
    assert seg.translation_length == pytest.approx(1.2 * r, rel=1e-12)
    # the same arc through three of its points (from the definition, not from the segment)
    via = c + Rotation.from_rotvec(0.4 * 1.2 * n).apply(X0[:3, 3] - c)
    X1 = X0.copy()
    X1[:3, 3] = c + Rotation.from_rotvec(1.2 * n).apply(X0[:3, 3] - c)
    seg3 = CartesianArc(robot, X0, via, X1, q0)
    assert np.abs(seg3.pose(np.linspace(0, 1, 7)) - seg.pose(np.linspace(0, 1, 7))).max() < 1e-12
    # it passes the via point at s = 0.4 (the via's share of the angle)
    assert np.linalg.norm(_tcp(robot, seg3, 0.4)[:3, 3] - via) <= 1e-12 * r


def test_cartesian_bezier_arc_length_parameterization(gen, robots):
    robot = robots["heavy6"]
    seg, given = gen.random_segment_with_inputs("bezier3", robot, np.random.default_rng(41))
    ctrl = np.vstack([given["X0"][:3, 3], given["inner"], given["X1"][:3, 3]])  # the polygon asked for
    assert np.array_equal(seg.ctrl_pts, ctrl)
    ref = BPoly(ctrl[:, None, :], [0.0, 1.0])
    speed = lambda u: np.linalg.norm(ref.derivative(1)(u))
    arc = lambda u: quad(speed, 0.0, u, epsabs=1e-14, epsrel=1e-13)[0]
    L = arc(1.0)
    assert seg.translation_length == pytest.approx(L, rel=1e-12)
    s = np.linspace(0, 1, 11)
    P = _tcp(robot, seg, s)[:, :3, 3]
    for si, p in zip(s, P):
        # the point at s is B(u) with ∫0^u |B'| = s L (u found here by Brent's method on scipy's quad)
        u = brentq(lambda x: arc(x) - si * L, 0.0, 1.0, xtol=1e-14) if 0 < si < 1 else si
        assert np.abs(p - ref(u)).max() <= 1e-9


def test_reorientation_only_line(gen, robots):
    robot = robots["puma560"]
    q0 = gen.random_q(robot, np.random.default_rng(13))
    X0 = robot.fk(q0)
    X1 = X0.copy()
    X1[:3, :3] = Rotation.from_rotvec([0.0, 0.3, 0.2]).as_matrix() @ X0[:3, :3]
    seg = CartesianLine(robot, X0, X1, q0, rotation_length=0.1)
    assert seg.translation_length == 0.0
    assert seg.length == pytest.approx(0.1 * np.hypot(0.3, 0.2), rel=1e-12)
    s = np.linspace(0.05, 0.95, 5)
    _assert_fd(gen, seg, s)
    assert np.abs(_tcp(robot, seg, s)[:, :3, 3] - X0[:3, 3]).max() <= 1e-9


def test_dls_segment_matches_analytic_segment(gen, robots):
    robot = robots["puma560"]
    rng = np.random.default_rng(17)
    seg, given = gen.random_segment_with_inputs("line", robot, rng)
    dls = CartesianLine(robot, given["X0"], given["X1"], given["q0"], method=IK.IKMethod.DLS, check_points=41)
    s = np.linspace(0, 1, 7)
    for a, b in zip(seg.evaluate(s), dls.evaluate(s)):
        assert np.abs(a - b).max() < 1e-8 * max(1.0, np.abs(a).max())


@pytest.mark.parametrize("kind", ["line", "arc", "bezier3"])
def test_dls_fast_evaluation_keeps_the_accuracy(gen, robots, kind):
    """DLS segments evaluate by batched Newton steps from a Hermite interpolation of the grid; the
    result is the Levenberg–Marquardt solution of every point (residual < 1e-13, the same q to 1e-12)."""
    robot = robots["heavy6"]
    rng = np.random.default_rng(51 + len(kind))
    _, given = gen.random_segment_with_inputs(kind, robot, rng)
    dls_opts = dict(method=IK.IKMethod.DLS, check_points=41, singular_tol=0.02)
    if kind == "line":
        seg = CartesianLine(robot, given["X0"], given["X1"], given["q0"], **dls_opts)
    elif kind == "arc":
        seg = CartesianArc(robot, given["X0"], given["via"], given["X1"], given["q0"], **dls_opts)
    else:
        from pitom.path import CartesianBezier

        seg = CartesianBezier(robot, given["X0"], given["X1"], given["inner"], given["q0"], **dls_opts)
    s = np.sort(np.concatenate([rng.uniform(0, 1, 40), [0.0, 1.0], seg._grid_s[[3, 17]]]))
    q = seg.evaluate(s)[0]
    X = seg.pose(s)
    assert np.linalg.norm(IK.pose_error(X, robot.fk(q)), axis=1).max() < 1e-13
    solver = IK.solver_for(robot, IK.IKMethod.DLS)
    lin = np.stack([np.interp(s, seg._grid_s, seg._grid_q[:, j]) for j in range(6)], -1)
    ref = np.array([solver.newton(X[i], lin[i])[0] for i in range(s.size)])
    assert np.abs(q - ref).max() < 1e-12
    # the fallback (no Newton step) is the same solver and gives the same q
    assert np.abs(seg._q_dls(s, X, newton_steps=0) - q).max() < 1e-12
