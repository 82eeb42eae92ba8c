"""Blends (Section 5.3): tangents (5.30), hull, cut radius, radius reduction, speed hand-over (5.32)."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from scipy.optimize import nnls

from pitom.errors import PathError
from pitom.path import CartesianLine, CartesianSegment, JointLine, TransitionKind, blend, speed_handover

PAIRS = [
    ("line", "line"),
    ("joint_line", "line"),
    ("line", "joint_line"),
    ("joint_line", "joint_line"),
    ("line", "arc"),
    ("arc", "line"),
    ("bezier3", "line"),
    ("joint_bezier2", "joint_bezier3"),
]


def _unit(v):
    return v / np.linalg.norm(v)


def _in_hull(points, vertices, tol=1e-9):
    """Each point a convex combination of the vertices (non-negative least squares, weights sum to 1)."""
    A = np.vstack([vertices.T, 1e3 * np.ones(len(vertices))])
    for p in points:
        lam, res = nnls(A, np.concatenate([p, [1e3]]))
        if res > tol:
            return False
    return True


def _tcp(robot, seg, s):
    return robot.fk(seg.evaluate(s)[0])[..., :3, 3]


@pytest.mark.parametrize("name", ["puma560", "heavy6", "planar2"])
@pytest.mark.parametrize("kinds", PAIRS, ids=["-".join(p) for p in PAIRS])
def test_blend_tangents_hull_and_cut(gen, robots, name, kinds):
    robot = robots[name]
    rng = np.random.default_rng(100 + PAIRS.index(kinds))
    rho = 0.02
    while True:
        seg_a, seg_b = gen.random_pair(*kinds, robot, rng)
        try:
            a_cut, trans, b_cut, rep = blend(seg_a, seg_b, rho, robot=robot)
            break
        except PathError as exc:  # a corner near a reversal whose Bézier would fold into a near cusp is refused
            # (curves.BEND_RATIO_MIN; tests/planning/test_bezier_bend.py): only there, then another draw
            assert "to a radius of curvature" in str(exc), exc
            assert float(str(exc).split("turns by ")[1].split("°")[0]) > 150.0, exc
    assert rep.units == "m"
    if kinds[0].startswith("joint") or kinds[1].startswith("joint"):
        assert rep.kind is TransitionKind.JOINT_BEZIER
    else:
        assert rep.kind is (TransitionKind.ARC if kinds == ("line", "line") else TransitionKind.CARTESIAN_BEZIER)
    # (5.30): equal unit tangents f'/|f'| at both junctions, and continuous q
    for left, right in ((a_cut, trans), (trans, b_cut)):
        q1, d1, _ = left.evaluate(1.0)
        q0, d0, _ = right.evaluate(0.0)
        assert np.abs(q1 - q0).max() <= 1e-9
        assert np.linalg.norm(_unit(d1) - _unit(d0)) <= 1e-9
    # the cut points lie on the sphere of radius ρ_used around the waypoint TCP
    w = robot.fk(seg_a.q_end)[:3, 3]
    assert np.linalg.norm(robot.fk(a_cut.q_end)[:3, 3] - w) == pytest.approx(rep.radius_used, abs=1e-9)
    assert np.linalg.norm(robot.fk(b_cut.q_start)[:3, 3] - w) == pytest.approx(rep.radius_used, abs=1e-9)
    # the cut segments are the original ones over [0, s_a] and [s_b, 1]
    t = np.linspace(0, 1, 5)
    assert np.abs(a_cut.evaluate(t)[0] - seg_a.evaluate(t * rep.s_cut_a)[0]).max() < 1e-9
    assert np.abs(b_cut.evaluate(t)[0] - seg_b.evaluate(rep.s_cut_b + t * (1 - rep.s_cut_b))[0]).max() < 1e-9
    # hull property of the transition
    u = np.linspace(0, 1, 41)
    if rep.kind is TransitionKind.ARC:
        P = _tcp(robot, trans, u)
        tri = np.array([_tcp(robot, a_cut, 1.0), w, _tcp(robot, b_cut, 0.0)])
        assert _in_hull(P, tri)
    elif rep.kind is TransitionKind.CARTESIAN_BEZIER:
        # polygon from the cut points on the sphere about the waypoint and the segments' TCP
        # directions there (J_v f', computed here): P0, P0 + ⅔ρ t_a, P3 − ⅔ρ t_b, P3
        qa, dqa, _ = a_cut.evaluate(1.0)
        qb, dqb, _ = b_cut.evaluate(0.0)
        P0, P3 = _tcp(robot, a_cut, 1.0), _tcp(robot, b_cut, 0.0)
        ta, tb = _unit(robot.jacobian(qa)[:3] @ dqa), _unit(robot.jacobian(qb)[:3] @ dqb)
        rho = rep.radius_used
        poly = np.array([P0, P0 + 2 / 3 * rho * ta, P3 - 2 / 3 * rho * tb, P3])
        assert _in_hull(_tcp(robot, trans, u), poly)
    else:
        # q_a, q_a + ⅔|q_w − q_a| u_a, q_b − ⅔|q_b − q_w| u_b, q_b from the waypoint configuration
        qw = seg_a.q_end
        qa, dqa, _ = a_cut.evaluate(1.0)
        qb, dqb, _ = b_cut.evaluate(0.0)
        poly = np.array([qa, qa + 2 / 3 * np.linalg.norm(qw - qa) * _unit(dqa),
                         qb - 2 / 3 * np.linalg.norm(qb - qw) * _unit(dqb), qb])
        assert _in_hull(trans.evaluate(u)[0], poly)
    # Cartesian transitions: the TCP pose is continuous at both junctions
    if isinstance(trans, CartesianSegment):
        assert np.abs(trans.pose(0.0) - a_cut.pose(1.0)).max() <= 1e-9
        assert np.abs(trans.pose(1.0) - b_cut.pose(0.0)).max() <= 1e-9


def test_line_line_blend_is_a_circular_arc_tangent_to_both_lines(robots):
    robot = robots["puma560"]
    q0 = np.array([0.1, 0.6, -2.6, 0.3, 0.8, 0.2])
    X0 = robot.fk(q0)
    X1, X2 = X0.copy(), X0.copy()
    X1[:3, 3] += [0.1, 0.0, 0.0]
    X2[:3, 3] += [0.1, 0.1, 0.0]  # a 90° corner, constant orientation
    a = CartesianLine(robot, X0, X1, q0)
    b = CartesianLine(robot, X1, X2, a.q_end)
    a_cut, trans, b_cut, rep = blend(a, b, 0.02)
    assert rep.kind is TransitionKind.ARC
    P = _tcp(robot, trans, np.linspace(0, 1, 21))
    centre = X1[:3, 3] + np.array([-0.02, 0.02, 0.0])  # radius ρ / tan(45°) = ρ
    assert np.abs(np.linalg.norm(P - centre, axis=1) - 0.02).max() <= 1e-9
    assert trans.translation_length == pytest.approx(0.02 * np.pi / 2, rel=1e-12)
    # TCP tangents continuous (Cartesian (5.30))
    assert np.linalg.norm(trans.tangent(0.0) - np.array([1.0, 0, 0])) < 1e-12
    assert np.linalg.norm(trans.tangent(1.0) - np.array([0.0, 1, 0])) < 1e-12


def test_radius_too_large_is_reduced_and_reported(robots):
    robot = robots["puma560"]
    q0 = np.array([0.1, 0.6, -2.6, 0.3, 0.8, 0.2])
    X0 = robot.fk(q0)
    X1, X2 = X0.copy(), X0.copy()
    X1[:3, 3] += [0.1, 0.0, 0.0]
    X2[:3, 3] += [0.1, 0.04, 0.0]
    a = CartesianLine(robot, X0, X1, q0)
    b = CartesianLine(robot, X1, X2, a.q_end)
    *_, rep = blend(a, b, 0.5)
    assert rep.reduced and rep.radius_requested == 0.5
    assert rep.radius_used == pytest.approx(0.02, abs=1e-12) and "seg_b" in rep.limited_by
    *_, rep = blend(a, b, 0.01)
    assert not rep.reduced and rep.radius_used == 0.01 and rep.limited_by == ""


def test_joint_blend_without_robot_measures_radius_in_joint_space():
    a = JointLine([0.0, 0.0], [1.0, 0.0])
    b = JointLine([1.0, 0.0], [1.0, 1.0])
    a_cut, trans, b_cut, rep = blend(a, b, 0.1)
    assert rep.units == "rad" and rep.kind is TransitionKind.JOINT_BEZIER
    assert np.allclose(a_cut.q_end, [0.9, 0.0], atol=1e-12) and np.allclose(b_cut.q_start, [1.0, 0.1], atol=1e-12)
    # for two joint lines the transition is the quadratic Bézier with control point q_w (degree-elevated)
    u = np.linspace(0, 1, 7)[:, None]
    quad = (1 - u) ** 2 * np.array([0.9, 0.0]) + 2 * u * (1 - u) * np.array([1.0, 0.0]) + u**2 * np.array([1.0, 0.1])
    assert np.abs(trans.evaluate(u[:, 0])[0] - quad).max() < 1e-15


def test_geometry_does_not_depend_on_speeds(gen, robots):
    """The blend takes no speeds; rebuilding gives the identical path, and (5.32) keeps q̇ continuous
    for any boundary speed ṡ, so whatever speeds are planned later the path is this one."""
    assert list(inspect.signature(blend).parameters) == ["seg_a", "seg_b", "radius", "robot", "joint_cut"]
    robot = robots["heavy6"]
    seg_a, seg_b = gen.random_pair("line", "line", robot, np.random.default_rng(5))
    first = blend(seg_a, seg_b, 0.03)
    second = blend(seg_a, seg_b, 0.03)
    u = np.linspace(0, 1, 9)
    for x, y in zip(first[:3], second[:3]):
        for ex, ey in zip(x.evaluate(u), y.evaluate(u)):
            assert np.array_equal(ex, ey)
    assert first[3] == second[3]
    a_cut, trans, b_cut, rep = first
    for sd in np.random.default_rng(0).uniform(0.01, 50.0, 20):
        qd_a = a_cut.evaluate(1.0)[1] * sd  # (5.2) q̇ = f' ṡ
        qd_c = trans.evaluate(0.0)[1] * (rep.sd_factor_in * sd)  # (5.32)
        assert np.abs(qd_a - qd_c).max() <= 1e-9 * np.abs(qd_a).max()
        qd_c1 = trans.evaluate(1.0)[1] * sd
        qd_b = b_cut.evaluate(0.0)[1] * (rep.sd_factor_out * sd)
        assert np.abs(qd_c1 - qd_b).max() <= 1e-9 * np.abs(qd_b).max()
    # (5.32) is the ratio of the tangent norms
    assert rep.sd_factor_in == pytest.approx(
        np.linalg.norm(a_cut.evaluate(1.0)[1]) / np.linalg.norm(trans.evaluate(0.0)[1]), rel=1e-14
    )


def test_speed_handover_rejects_a_corner():
    a = JointLine([0.0, 0.0], [1.0, 0.0])
    b = JointLine([1.0, 0.0], [1.0, 1.0])
    with pytest.raises(PathError, match="5.30"):
        speed_handover(a, b)
    c = JointLine([2.0, 0.0], [3.0, 0.0])
    with pytest.raises(PathError, match="do not meet"):
        speed_handover(a, c)
    d = JointLine([1.0, 0.0], [3.0, 0.0])  # collinear, twice as long: ṡ halves
    assert speed_handover(a, d) == pytest.approx(0.5, rel=1e-15)


@pytest.mark.parametrize("delta", [1e-10, 2e-9, 1e-8, 1e-7, 1e-5, 0.05, np.pi - 1e-5])
def test_nearly_collinear_and_nearly_reversing_line_blends(robots, delta):
    """The turning angle δ between the lines is taken as atan2(|t_a × t_b|, t_a·t_b), accurate at any
    δ (arccos of the dot product loses half the digits near 0 and π): the (5.30) tangents still
    agree to 1e-9, the arc ends on the cut point of seg_b and turns by exactly δ."""
    robot = robots["puma560"]
    q0 = np.array([0.1, 0.3, -1.8, 0.3, 0.8, 0.2])
    X0 = robot.fk(q0)
    d1 = np.array([0.0, 0.1, 0.0])
    e2 = np.array([0.0, 0.0, 0.1])
    X1, X2 = X0.copy(), X0.copy()
    X1[:3, 3] += d1
    X2[:3, 3] = X1[:3, 3] + 0.5 * (np.cos(delta) * d1 + np.sin(delta) * e2)
    a = CartesianLine(robot, X0, X1, q0)
    b = CartesianLine(robot, X1, X2, a.q_end)
    a_cut, trans, b_cut, rep = blend(a, b, 0.02)
    assert rep.kind is TransitionKind.ARC
    for left, right in ((a_cut, trans), (trans, b_cut)):
        q1, d1_, _ = left.evaluate(1.0)
        q0_, d0, _ = right.evaluate(0.0)
        assert np.abs(q1 - q0_).max() <= 1e-9
        assert np.linalg.norm(_unit(d1_) - _unit(d0)) <= 1e-9
    # the TCP turns by δ along the transition (from the end tangents, independent of the arc's internals)
    ta, tb = trans.tangent(0.0), trans.tangent(1.0)
    turn = np.arctan2(np.linalg.norm(np.cross(ta, tb)), ta @ tb)
    if delta < 1e-9:  # below the tangent tolerance the transition is the straight chord
        assert turn == 0.0
    else:
        assert abs(turn - delta) <= 1e-12 * max(1.0, delta) + 1e-15
    assert np.abs(trans.pose(1.0) - b_cut.pose(0.0)).max() <= 1e-9


def _vee(W):
    return np.stack([W[..., 2, 1] - W[..., 1, 2], W[..., 0, 2] - W[..., 2, 0], W[..., 1, 0] - W[..., 0, 1]], -1) / 2


@pytest.mark.parametrize("name", ["puma560", "heavy6"])
@pytest.mark.parametrize("kinds", PAIRS, ids=["-".join(p) for p in PAIRS])
def test_blend_transition_derivatives_match_finite_differences(gen, robots, name, kinds):
    """The transition's f', f'' agree with central differences of its f (1e-6, each relative to its
    own size), and for Cartesian transitions the superposed orientation's ω = (dR/ds)Rᵀ and ω' agree
    with differences of R(s) and ω(s)."""
    robot = robots[name]
    rng = np.random.default_rng(300 + PAIRS.index(kinds))
    seg_a, seg_b = gen.random_pair(*kinds, robot, rng)
    _, trans, _, rep = blend(seg_a, seg_b, 0.02, robot=robot)
    s = np.linspace(0.02, 0.98, 9)
    q, dq, ddq = trans.evaluate(s)
    fd1, fd2 = gen.fd_derivatives(trans, s)
    assert np.abs(fd1 - dq).max() <= 1e-6 * np.abs(dq).max()
    assert np.abs(fd2 - ddq).max() <= 1e-6 * np.abs(ddq).max()
    if isinstance(trans, CartesianSegment):
        # the TCP pose the joints reach is the transition's own pose (position and superposed orientation)
        assert np.abs(robot.fk(q) - trans.pose(s)).max() <= 1e-9
        # orientation: ω from R by Richardson-extrapolated central differences, ω' from ω
        R = lambda x: trans.pose(x)[:, :3, :3]
        h = 1e-3
        dR = lambda h: (R(s + h) - R(s - h)) / (2 * h)
        w_fd = _vee((4 * dR(h / 2) - dR(h)) / 3 @ np.swapaxes(R(s), -1, -2))
        w = robot.jacobian(q)[:, 3:] @ dq[..., None]  # ω the joints produce: J_ω f'
        assert np.abs(w_fd - w[..., 0]).max() <= 1e-6 * np.abs(w_fd).max()
        _, om, dom = trans._orient.eval(s)
        assert np.abs(om - w_fd).max() <= 1e-6 * np.abs(om).max()
        dom_fd = lambda h: (trans._orient.eval(s + h)[1] - trans._orient.eval(s - h)[1]) / (2 * h)
        assert np.abs((4 * dom_fd(h / 2) - dom_fd(h)) / 3 - dom).max() <= 1e-6 * np.abs(dom).max()
