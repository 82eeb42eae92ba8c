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
        with pytest.raises(PathError, match=r"check_points must be an integer in \[3, 10001\]"):
            CartesianLine(robot, X0, X1, q0, check_points=n)
    # issue 10: an absurd grid is refused up front with the allowed range (10**7 never returned)
    for n in (10**7, 10**5 + 2, 2**63):
        with pytest.raises(PathError, match=r"check_points must be an integer in \[3, 10001\], got"):
            CartesianLine(robot, X0, X1, q0, check_points=n)
    # with the DLS solver (a Newton solve per point) the grid is capped lower, the range stated
    from pitom.path.cartesian import DLS_CHECK_POINTS_MAX
    from pitom.robot.ik import IKMethod

    assert DLS_CHECK_POINTS_MAX == 2001
    for n in (2002, 10001):
        with pytest.raises(PathError, match=r"check_points must be an integer in \[3, 2001\] with the DLS solver.*got"):
            CartesianLine(robot, X0, X1, q0, check_points=n, method=IKMethod.DLS)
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


def test_joint_segments_and_joint_blends_respect_the_joint_range(robots):
    """Joint segments given a robot are checked against its joint range at construction (exactly:
    at the ends and where f'_j = 0), like Cartesian segments; so are joint-space blend transitions."""
    robot = robots["planar2"]
    hi = robot.limits.q_max
    q0 = np.array([0.3, 0.2])
    with pytest.raises(PathError, match=r"JointLine \(planar2\) at s = 1: joint 2 = 2\.9.* leaves its range "
                       r"\(limit 2\.827433"):
        JointLine(q0, [0.3, 2.9], robot=robot)
    # quadratic with equal end values a and middle control point b: the extreme (a + b)/2 is at s = 0.5
    a, b = 2.7, 3.2
    with pytest.raises(PathError, match=r"JointBezier \(planar2\) at s = 0\.5: joint 2 = 2\.950000 rad "
                       r"leaves its range"):
        JointBezier([[0.0, a], [0.1, b], [0.2, a]], robot=robot)
    JointBezier([[0.0, a], [0.1, 2.9], [0.2, a]], robot=robot)  # peak 2.8 < 2.827: fine
    JointBezier([[0.0, a], [0.1, b], [0.2, a]])  # without a robot there is no range to check
    with pytest.raises(PathError, match="3 joints.*planar2 has 2"):
        JointLine([0, 0, 0], [1, 1, 1], robot=robot)
    # sub-segments keep the robot
    seg = JointLine(q0, [0.3, 2.8], robot=robot)
    assert seg.sub(0.1, 0.9).robot is robot
    # a blend whose transition overshoots joint 1's range, although both segments stay inside it:
    # seg_a turns from +q1 to +q2 within about ρ of the waypoint, ⅔ρ along its cut tangent is beyond it
    w = np.array([hi[0] - 0.001, 0.3])
    A = np.array([w + [-0.6, 0.0], w + [-0.4, 0.0], w + [0.0, -0.4], w])
    B = w + [0.0, 0.5]
    seg_a, seg_b = JointBezier(A, robot=robot), JointLine(w, B, robot=robot)
    s = np.linspace(0, 1, 2001)
    assert seg_a.evaluate(s)[0][:, 0].max() <= hi[0] and seg_b.evaluate(s)[0][:, 0].max() <= hi[0]
    _, trans, _, _ = blend(JointBezier(A), JointLine(w, B), 0.15)  # no robot: not checked
    over = trans.evaluate(s)[0][:, 0] - hi[0]
    assert over.max() > 5e-3
    s_peak, q_peak = s[np.argmax(over)], hi[0] + over.max()
    with pytest.raises(PathError, match=r"blend: the joint-space transition \(planar2\) at s = 0\.\d+: joint 1 = .* "
                       r"leaves its range \(limit 3\.141593 rad\); use a smaller radius") as err:
        blend(seg_a, seg_b, 0.15)
    msg = str(err.value)
    assert abs(float(msg.split("at s = ")[1].split(":")[0]) - s_peak) <= 1e-3
    assert abs(float(msg.split("joint 1 = ")[1].split(" rad")[0]) - q_peak) <= 1e-6
    assert blend(seg_a, seg_b, 0.05)[1].robot is robot  # a smaller radius fits, and is checked
    # the robot may also come with blend(..., robot=), the radius then a TCP distance [m]
    with pytest.raises(PathError, match="joint-space transition .* leaves its range"):
        blend(JointBezier(A), JointLine(w, B), 0.25, robot=robot)


def test_joint_range_check_agrees_with_dense_sampling(robots):
    """Seeded random Béziers near the range boundary: the exact check raises exactly when a dense
    sample of the curve (20001 points) is outside the range, up to the sample's resolution."""
    robot = robots["planar2"]
    lo, hi = robot.limits.q_min, robot.limits.q_max
    rng = np.random.default_rng(77)
    s = np.linspace(0, 1, 20001)
    raised = 0
    for _ in range(150):
        k = rng.choice([2, 3, 4])  # line, quadratic, cubic
        ctrl = rng.uniform(lo, hi, size=(k, 2)) * rng.uniform(0.8, 1.3, size=(k, 2))
        q = JointBezier(ctrl).evaluate(s)[0] if k > 2 else JointLine(*ctrl).evaluate(s)[0]
        worst = max((q - hi).max(), (lo - q).max())
        try:
            JointBezier(ctrl, robot=robot) if k > 2 else JointLine(*ctrl, robot=robot)
        except PathError as exc:
            raised += 1
            assert worst > -1e-7, exc  # a violation the samples see (or one between two samples)
            continue
        assert worst <= 1e-12
    assert 20 < raised < 130  # both outcomes occur
