"""Bad input raises a typed PathError whose message says where (s, joint) and what to change."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.errors import PathError, PitomError
from pitom.path import CartesianArc, CartesianBezier, CartesianLine, JointBezier, JointLine, blend
from pitom.robot.ik import ik

Q_WRIST_SINGULAR = np.array([0.2, 0.7, -2.5, 0.4, 0.0, 0.3])  # puma560 with joint 5 at 0


def _shifted(X, d):
    Y = X.copy()
    Y[:3, 3] += d
    return Y


@pytest.mark.parametrize("d", [[0.05, 0.0, 0.0], [0.0, 0.0, 0.05]])
def test_singular_crossing(robots, d):
    robot = robots["puma560"]
    Xs = robot.fk(Q_WRIST_SINGULAR)
    X0, X1 = _shifted(Xs, -np.array(d)), _shifted(Xs, d)
    with pytest.raises(PathError, match=r"s = 0\.5.*singularity.*joint 5.*move the path") as err:
        CartesianLine(robot, X0, X1, ik(robot, X0, Q_WRIST_SINGULAR))
    assert isinstance(err.value, PitomError) and isinstance(err.value, ValueError)


def test_passing_close_to_a_singularity(robots):
    robot = robots["heavy6"]
    q_sing = np.array([0.2, 0.3, -0.4, 0.4, 0.0, 0.3])  # joint 5 at 0
    X0 = _shifted(robot.fk(q_sing), [-0.05, 0.0005, 0.0])  # passes 0.5 mm beside the singular pose
    X1 = _shifted(X0, [0.1, 0.0, 0.0])
    q0 = ik(robot, X0, q_sing)
    with pytest.raises(PathError, match=r"s = 0\.5: within .* singularity .*joint 5.*move the path"):
        CartesianLine(robot, X0, X1, q0)
    # a looser tolerance accepts it: the segment stays on its branch, with large but finite f'
    seg = CartesianLine(robot, X0, X1, q0, singular_tol=1e-4)
    dq = seg.evaluate(np.linspace(0, 1, 5))[1]
    assert np.isfinite(dq).all() and np.abs(dq).max() > 50.0


def test_elbow_singularity_on_planar2(robots):
    robot = robots["planar2"]
    q0 = np.array([0.3, 0.4])
    p0 = robot.fk(q0)[:3, 3]
    # straight through the base-centred circle of full reach: the arm would have to stretch and fold back
    direction = p0 / np.linalg.norm(p0)
    p1 = p0 + direction * (1.92 - np.linalg.norm(p0)) * 2.0
    with pytest.raises(PathError, match=r"s = .*(workspace|singularity).*joint"):
        CartesianLine(robot, p0, p1, q0)


def test_unreachable_end_pose(robots):
    robot = robots["heavy6"]
    q0 = np.array([0.0, 0.3, -0.5, 0.2, 0.8, 0.1])
    X0 = robot.fk(q0)
    with pytest.raises(PathError, match=r"s = .*leaves the workspace.*move the segment"):
        CartesianLine(robot, X0, _shifted(X0, [4.0, 0.0, 0.0]), q0)


def test_joint_range(robots):
    robot = robots["puma560"]
    q0 = np.array([0.2, 0.7, -2.5, 0.4, 1.6, 0.3])
    q1 = q0.copy()
    q1[4] = 1.9  # beyond the +100° limit of joint 5
    with pytest.raises(PathError, match=r"s = .*joint 5 = .* leaves its range \(limit 1\.745329 rad\)"):
        CartesianLine(robot, robot.fk(q0), robot.fk(q1), q0)


def test_zero_length_segments(robots):
    robot = robots["puma560"]
    q0 = np.array([0.2, 0.7, -2.5, 0.4, 0.8, 0.3])
    X0 = robot.fk(q0)
    with pytest.raises(PathError, match="zero-length segment.*drop it"):
        CartesianLine(robot, X0, X0, q0)
    with pytest.raises(PathError, match="zero-length segment.*drop it"):
        JointLine(q0, q0)
    with pytest.raises(PathError, match="zero-length"):
        JointBezier([q0, q0, q0])
    with pytest.raises(PathError, match="collinear.*CartesianLine"):
        CartesianArc(robot, X0, X0[:3, 3] + [0.01, 0, 0], _shifted(X0, [0.02, 0, 0]), q0)
    with pytest.raises(PathError, match="zero tangent"):
        CartesianBezier(robot, X0, X0, [X0[:3, 3]], q0)


def test_nan_and_malformed_input(robots):
    robot = robots["puma560"]
    q0 = np.array([0.2, 0.7, -2.5, 0.4, 0.8, 0.3])
    X0 = robot.fk(q0)
    X1 = _shifted(X0, [0.05, 0.0, 0.0])
    bad = X1.copy()
    bad[0, 3] = np.nan
    with pytest.raises(PathError, match="non-finite"):
        CartesianLine(robot, X0, bad, q0)
    with pytest.raises(PathError, match="non-finite"):
        JointLine(q0, np.full(6, np.nan))
    with pytest.raises(PathError, match="q_start .*non-finite"):
        CartesianLine(robot, X0, X1, np.full(6, np.nan))
    with pytest.raises(PathError, match="shape"):
        JointBezier(np.zeros((5, 6)))
    seg = CartesianLine(robot, X0, X1, q0)
    with pytest.raises(PathError, match="finite number in"):
        seg.evaluate(np.nan)
    with pytest.raises(PathError, match="clip s"):
        seg.evaluate(1.5)
    # q_start must be the configuration at X0, not an arbitrary hint
    with pytest.raises(PathError, match="q_start is not at the start pose.*ik\\(robot, X0, q_near\\)"):
        CartesianLine(robot, X0, X1, q0 + 0.1)


def test_bad_blend_radius(robots):
    robot = robots["puma560"]
    q0 = np.array([0.2, 0.7, -2.5, 0.4, 0.8, 0.3])
    X0 = robot.fk(q0)
    X1 = _shifted(X0, [0.05, 0.0, 0.0])
    X2 = _shifted(X1, [0.0, 0.05, 0.0])
    a = CartesianLine(robot, X0, X1, q0)
    b = CartesianLine(robot, X1, X2, a.q_end)
    for radius in (np.nan, -0.01, 0.0, np.inf):
        with pytest.raises(PathError, match="radius must be finite and > 0"):
            blend(a, b, radius)
    for radius in ("0.01", True, 0.01 + 0j, None, [0.01]):
        with pytest.raises(PathError, match="radius must be a real number"):
            blend(a, b, radius)
    # a segment that barely moves the TCP leaves no room for a blend: said, not hidden
    wrist = q0.copy()
    wrist[5] += 0.5  # joint 6 only: the TCP (on axis 6) does not move
    c = JointLine(a.q_end, a.q_end + (wrist - q0))
    with pytest.raises(PathError, match="too small to blend.*stop at the waypoint"):
        blend(a, c, 0.01)
    # segments that do not meet
    with pytest.raises(PathError, match="build seg_b from seg_a.q_end"):
        blend(a, CartesianLine(robot, X0, X2, q0), 0.01)
    # a 180° reversal cannot be blended
    back = CartesianLine(robot, X1, X0, a.q_end)
    with pytest.raises(PathError, match="reverses direction"):
        blend(a, back, 0.01)


def test_options_are_validated(robots):
    """singular_tol must be finite and > 0 (NaN, −1 or 0 would switch the singularity check off),
    check_points an integer ≥ 3 (3.9 is not silently truncated), unknown options are named."""
    robot = robots["heavy6"]
    q_sing = np.array([0.2, 0.3, -0.4, 0.4, 0.0, 0.3])
    X0 = _shifted(robot.fk(q_sing), [-0.05, 0.0005, 0.0])  # passes 0.5 mm beside the wrist singularity
    X1 = _shifted(X0, [0.1, 0.0, 0.0])
    q0 = ik(robot, X0, q_sing)
    for tol in (np.nan, -1.0, 0.0, np.inf, "0.01", None, True):
        with pytest.raises(PathError, match="singular_tol must be a finite number > 0"):
            CartesianLine(robot, X0, X1, q0, singular_tol=tol)
    for n in (3.9, 2, "a", 201.0, None, True, -5):
        with pytest.raises(PathError, match="check_points must be an integer ≥ 3"):
            CartesianLine(robot, X0, X1, q0, check_points=n)
    for ell in (np.nan, 0.0, "a"):
        with pytest.raises(PathError, match="rotation_length must be a finite number > 0"):
            CartesianLine(robot, X0, X1, q0, rotation_length=ell)
    with pytest.raises(PathError, match="method must be an IKMethod"):
        CartesianLine(robot, X0, X1, q0, method="newton")
    with pytest.raises(PathError, match="unknown option.*foo.*check_points"):
        CartesianLine(robot, X0, X1, q0, foo=1)
    with pytest.raises(PathError, match="unknown option"):
        CartesianArc.from_centre(robot, X0, X0[:3, 3] + [0.03, 0, 0], [0, 0, 1], 1.0, q0, singular=1e-3)
    # valid values are accepted: numpy integers, and the tolerance still rejects the near-singular path
    seg = CartesianLine(robot, X0, X1, q0, check_points=np.int64(51), singular_tol=1e-4)
    assert seg.evaluate(0.5)[0].shape == (6,)
    with pytest.raises(PathError, match="singularity"):
        CartesianLine(robot, X0, X1, q0, check_points=np.int64(51))


def test_malformed_inputs_raise_path_errors(gen, robots):
    """Empty s gives (0, dof) arrays for every segment type; strings, complex numbers, None, booleans
    and ragged arrays raise PathError (never a bare TypeError/ValueError, never accepted)."""
    robot = robots["puma560"]
    q0 = np.array([0.2, 0.7, -2.5, 0.4, 0.8, 0.3])
    X0 = robot.fk(q0)
    X1 = _shifted(X0, [0.05, 0.0, 0.0])
    rng = np.random.default_rng(6)
    segs = [CartesianLine(robot, X0, X1, q0), JointLine(q0, q0 + 0.1), JointBezier([q0, q0 + 0.1, q0 + 0.2])]
    segs += [gen.random_segment(k, robot, rng) for k in ("arc", "bezier3")]
    for seg in segs:
        name = type(seg).__name__
        out = seg.evaluate(np.array([]))
        assert len(out) == 3 and all(a.shape == (0, 6) and a.dtype == float for a in out), name
        assert seg.evaluate([]) [0].shape == (0, 6)
        if hasattr(seg, "pose"):
            assert seg.pose(np.array([])).shape == (0, 4, 4)
        for bad in ("0.5", b"0.5", 0.5 + 0j, np.array([0.5 + 0j]), None, True, [0.1, "a"], [[0.1], [0.2, 0.3]],
                    np.array([False]), object()):
            with pytest.raises(PathError, match="s must be"):
                seg.evaluate(bad)
        for s0, s1 in (("a", 0.5), (0.2, 0.5 + 0j), (None, 0.5), (0.2, [0.5]), (True, 0.5)):
            with pytest.raises(PathError, match="sub"):
                seg.sub(s0, s1)
        assert seg.sub(np.float64(0.2), 1).dof == 6  # numpy scalars and ints are numbers
    c = X0[:3, 3] + [0.03, 0, 0]
    for angle in ("x", 1.0 + 0j, None, [1.0]):
        with pytest.raises(PathError, match="angle must be"):
            CartesianArc.from_centre(robot, X0, c, [0, 0, 1], angle, q0)
    for R_end in (np.eye(2), "x", [[1, 0, 0], [0, 1]], np.diag([1.0, 1.0, -1.0]), np.full((3, 3), np.nan)):
        with pytest.raises(PathError, match="R_end"):
            CartesianArc.from_centre(robot, X0, c, [0, 0, 1], 1.0, q0, R_end=R_end)
    with pytest.raises(PathError, match="JointLine q0"):
        JointLine(["a"], ["b"])
    with pytest.raises(PathError, match="JointBezier"):
        JointBezier([[0, 1], [1]])
    with pytest.raises(PathError, match="JointBezier"):
        JointBezier([["a", "b"]] * 3)
    with pytest.raises(PathError, match="q_start"):
        CartesianLine(robot, X0, X1, ["a"] * 6)
    with pytest.raises(PathError, match="X0"):
        CartesianLine(robot, "pose", X1, q0)
    with pytest.raises(PathError, match="X1"):
        CartesianLine(robot, X0, [[1, 0], [0]], q0)
    with pytest.raises(PathError, match="inner_pts"):
        CartesianBezier(robot, X0, X1, [["a", 0, 0]], q0)
    with pytest.raises(PathError, match="via"):
        CartesianArc(robot, X0, "via", X1, q0)
    with pytest.raises(PathError, match="X1"):
        CartesianLine(robots["planar2"], [0.5, 0.5, 0.0], [[1, 0], [0]], [0.3, 0.4])
    with pytest.raises(PathError, match="q_near"):
        ik(robot, X0, ["a"] * 6)
    with pytest.raises(PathError, match="X"):
        ik(robot, [[1, 0], [0]], q0)
