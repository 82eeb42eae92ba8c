"""Issue 13: the default mode guarantees the limits on any dense sampling; the thesis' mode bounds the joint
speed between the KLC knots; issue 10: bad planner inputs are typed errors.

Contracts on 3001 dense samples in t (torque with the one-sided Coulomb term at stops, joint_samples):
* default mode (PlannerMode.GUARANTEED): joint speed ≤ q̇_max (1e-9 relative), torque ≤ 1.005 × the
  scaled τ_max, and ``verify_torque_ratio`` honest (the dense ratio is not above it by more than 4e-3);
* thesis mode (PlannerMode.THESIS, ≤ 4 DT): joint speed ≤ 1.005 × q̇_max;
* both: at_time(t_f) = (1, sdf) to 1e-12.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

import pitom
from pitom.errors import PathError, PitomError, PlanningError
from pitom.path import CartesianArc, CartesianLine, JointBezier, JointLine
from pitom.planning import CurvatureKnots, PlannerMode, joint_samples, performance_measures, plan_segment


GUARANTEED, THESIS = PlannerMode.GUARANTEED, PlannerMode.THESIS
SPEED_TOL = 1e-9  # default mode, relative
TORQUE_TOL = 1.005  # default mode
THESIS_SPEED = 1.005  # thesis mode
HONEST_TOL = 4e-3  # the estimate between samples is not a bound: it undershot by 2.3e-3 on one slow-sweep arc


def dense_ratios(robot, path, plan, n=3001):
    """(max joint speed ratio, max torque ratio) on n samples uniform in t, against the plan's limits."""
    t = np.linspace(0.0, plan.duration, n)
    js = joint_samples(robot, path, plan, t)
    return float(np.max(np.abs(js.qd) / plan.qd_limit)), float(np.max(np.abs(js.tau) / plan.tau_limit))


def check_end_state(plan):
    s, sd, _ = plan.at_time(plan.duration)
    assert abs(s - 1.0) <= 1e-12 and abs(sd - plan.sdf) <= 1e-12 * max(1.0, plan.sdf)
    s0, sd0, _ = plan.at_time(0.0)
    assert s0 == 0.0 and abs(sd0 - plan.sd0) <= 1e-12 * max(1.0, plan.sd0)


def check_guaranteed(robot, path, plan, *, ratios=dense_ratios):
    vr, tr = ratios(robot, path, plan)
    assert plan.verified
    assert vr <= 1.0 + SPEED_TOL, vr
    assert tr <= TORQUE_TOL, tr
    # reported honestly, to the accuracy of its estimate between samples (which undershot by 2.3e-3 on one
    # slow-sweep arc, a torque bump narrower than the samples' spacing in s)
    assert tr <= plan.verify_torque_ratio + HONEST_TOL, (tr, plan.verify_torque_ratio)
    assert plan.verify_torque_ratio <= 1.004 and plan.verify_speed_ratio <= 1.0 + 1e-12
    check_end_state(plan)
    return vr, tr


def check_thesis(robot, path, plan, *, ratios=dense_ratios):
    vr, tr = ratios(robot, path, plan)
    assert not plan.verified and plan.dynamics_evaluations <= 4
    assert vr <= THESIS_SPEED, vr
    check_end_state(plan)
    return vr, tr


# ------------------------------------------------------------------ the reproducers of issue 13
def _issue_arc(puma560):
    q0 = np.array([0.07, 1.444, -2.515, 0.418, 1.567, 0.096])
    q1 = np.array([0.337, 1.271, -2.352, 0.163, 1.359, -0.11])
    return CartesianArc(puma560, puma560.fk(q0), [0.523, -0.048, 1.371], puma560.fk(q1), q0)


def test_issue_arc_at_2_5_times_the_torque_limit(puma560):
    """puma560 arc: the former default (the thesis' plan: torque checked at the boundaries and switching points
    only) reached 2.548 × τ_max on dense samples; the thesis mode now also bounds the joint speed between its
    knots, which lowers this arc's cruise, and still reaches 1.35 ×; the default plan stays within 1.005 ×."""
    path = _issue_arc(puma560)
    thesis = plan_segment(puma560, path, 0.0, 0.856, mode=THESIS)
    assert dense_ratios(puma560, path, thesis)[1] > 1.3  # the thesis mode's torque is not bounded
    old = plan_segment(puma560, path, 0.0, 0.856, mode=THESIS, interior_check=False)
    assert dense_ratios(puma560, path, old)[1] > 1.3
    plan = plan_segment(puma560, path, 0.0, 0.856)
    check_guaranteed(puma560, path, plan)
    assert plan.extra_dynamics_evaluations > 0 and plan.duration > thesis.duration


def test_issue_line_verify_torque_ratio_honest(puma560):
    """Rest-to-rest puma560 line where the old verify=True returned 1.00537 × (peak on joint 1 at s = 0.0021,
    between its samples spaced in s: the viscous term d ṡ grows like √s after the start) while reporting
    1.0000. Sampled uniformly in time now, within 1.005 × and reported honestly; verify=True is the default."""
    q0 = np.array([0.329, 0.047, -3.514, 0.752, 0.866, 0.033])
    q1 = np.array([0.083, 0.28, -3.258, 0.551, 1.013, -0.155])
    path = CartesianLine(puma560, puma560.fk(q0), puma560.fk(q1), q0)
    thesis = plan_segment(puma560, path, mode=THESIS)
    assert dense_ratios(puma560, path, thesis)[1] > 1.005
    for plan in (plan_segment(puma560, path), plan_segment(puma560, path, verify=True)):
        check_guaranteed(puma560, path, plan)


@pytest.mark.parametrize("name", ["planar2", "planar2-vertical"])
def test_issue_end_state_after_lowering_a_large_start_speed(name):
    """sd0 = 143.8 on a short line: lowered to a braking ramp that ends at s = 1 (the switching point snapped
    onto the end); at_time(t_f) returned ṡ = 5.9e-5 against plan.sdf = 0."""
    robot = pitom.load_robot(name)
    path = JointLine([-0.8188, 0.6176], [-0.8062, 0.6351])
    for mode in PlannerMode:
        plan = plan_segment(robot, path, 143.8, 0.0, mode=mode)
        assert plan.at_time(plan.duration)[:2] == (1.0, 0.0) and plan.sdf == 0.0
        check_end_state(plan)


# Béziers from the start (−0.4, 1.1) (found with default_rng(13) as in issue 13's sweep) whose spline KLC rang
# past a kink of the true ṡ_max: 1.056 × (vertical arm, rest to rest) and 1.037 × (horizontal) before.
_BEZIERS = [("planar2-vertical", [-0.3506, 1.9928], [-1.1726, 2.3447], 0.0, 0.0),
            ("planar2", [-1.0376, 1.0899], [-1.2653, 1.6854], 0.05453565884019951, 1.3815941744595617)]


@pytest.mark.parametrize("name,mid,q1,sd0,sdf", _BEZIERS)
def test_issue_bezier_spline_overshoot_bounded_in_thesis_mode(name, mid, q1, sd0, sdf):
    robot = pitom.load_robot(name)
    path = JointBezier([[-0.4, 1.1], mid, q1])
    plan = plan_segment(robot, path, sd0, sdf, mode=THESIS)
    vr, _ = check_thesis(robot, path, plan)
    assert plan.jacobian_evaluations == 5  # the bound costs no tangent evaluation
    assert any("between the KLC knots" in m for m in plan.lowered)
    # the spline itself still overshoots there: the bound is what holds the plan down
    s = np.linspace(0.0, 1.0, 4001)
    true = np.min(robot.limits.qd_max / np.abs(path.evaluate(s)[1]), axis=1)
    assert np.max(plan.klc(s) / true) > 1.03
    check_guaranteed(robot, path, plan_segment(robot, path, sd0, sdf))


# The seeded sweeps (CI and the 10⁵-draw slow sweep) are in test_tvp_sweep.py.


# ------------------------------------------------------------------ issue 10: planner inputs
class _UserPath:
    dof = 2

    def __init__(self, out):
        self._out = out

    def evaluate(self, s):
        return self._out(s)


def _line():
    return JointLine([-0.5, 1.2], [0.8, 0.4])


@pytest.mark.parametrize("bad, exc, match", [
    (lambda r: plan_segment(None, _line()), PlanningError, "robot"),
    (lambda r: plan_segment(r, _line(), speed=3.0), PlanningError, "unknown keyword.*speed"),
    (lambda r: plan_segment(r, _line()).at_time(1j), PlanningError, "at_time: t must be a real"),
    (lambda r: plan_segment(r, _line()).at_time("0.1"), PlanningError, "at_time: t must be a real"),
    (lambda r: plan_segment(r, _UserPath(lambda s: None)), PathError, "path.evaluate returned NoneType"),
    (lambda r: plan_segment(r, _UserPath(lambda s: (np.zeros(3),) * 3)), PathError, "path.evaluate returned q of shape"),
    (lambda r: plan_segment(r, _UserPath(lambda s: (1.0, 2.0))), PathError, "path.evaluate returned tuple"),
    (lambda r: plan_segment(r, object()), PlanningError, "path must have dof and evaluate"),
    (lambda r: plan_segment(r, _line(), klc_knots=10**9), PlanningError, r"klc_knots must be an int in \[2, 10000\]"),
    (lambda r: plan_segment(r, _line(), klc_knots=CurvatureKnots(ds0=1e-300)), PlanningError, r"ds0 must be in \[0.001, 1\]"),
    (lambda r: plan_segment(r, _line(), mode="thesis"), PlanningError, "mode must be a PlannerMode"),
    (lambda r: plan_segment(r, _line(), mode=THESIS, verify=True), PlanningError, "contradict"),
])
def test_bad_planner_inputs_are_typed_errors(planar2, bad, exc, match):
    t0 = time.perf_counter()
    with pytest.raises(exc, match=match) as info:
        bad(planar2)
    assert isinstance(info.value, PitomError)
    assert time.perf_counter() - t0 < 5.0  # never a hang (generous: shared machines)


def test_curvature_knots_ranges():
    with pytest.raises(PlanningError, match="max_halvings"):
        CurvatureKnots(max_halvings=10**6)
    with pytest.raises(PlanningError, match="real number"):
        CurvatureKnots(ds0="0.1")
    CurvatureKnots(ds0=1e-3, max_halvings=64)  # the ends of the ranges are allowed


def test_user_path_is_planned_and_its_arrays_checked(planar2):
    """A correct user path (not a pitom Segment) plans like the segment it wraps."""
    line = _line()
    plan = plan_segment(planar2, _UserPath(line.evaluate), 0.2, 0.1)
    ref = plan_segment(planar2, line, 0.2, 0.1)
    assert plan.duration == pytest.approx(ref.duration, rel=1e-12)


@pytest.mark.parametrize("tiny", [5e-324, 1e-300, 9.9e-13])
def test_boundary_speed_below_the_floor_is_rest(planar2, tiny):
    """Issue 10: sdf = 5e-324 underflowed the joint speeds to 0 in some terms and dropped the Coulomb term
    (R_τ 1.2234 against 1.0000 for sdf = 0). Below 1e-12 1/s a boundary speed is rest."""
    path = _line()
    ref = plan_segment(planar2, path, 0.0, 0.0)
    for kw in (dict(sd0=tiny), dict(sdf=tiny)):
        plan = plan_segment(planar2, path, **kw)
        assert plan.sd0 == plan.sdf == 0.0 and plan.duration == ref.duration
        assert performance_measures(planar2, path, plan).R_tau == performance_measures(planar2, path, ref).R_tau
    assert plan_segment(planar2, path, 1e-12, 0.0).sd0 == 1e-12  # at the floor: a speed


def test_speed_bound_is_not_inflated_by_a_near_zero_ramp_next_to_an_interval():
    """The Hermite error margin of _dense._speed_points estimates f'''' from the jump of H''' to the
    neighbouring intervals; an interval of 2.3e-9 (a first ramp snapped almost onto the start) has an
    H''' that is pure rounding (12 ε|f'|/h³) and once made the bound 5140 × the exact speed, lowering a
    planar2 blend by λ = 1.9e-4 (the motion stage then nearly stopped at the junction). f' linear in s:
    the Hermite is exact, so the bound must be the exact max of ṡ|f'_i|/q̇_max,i."""
    from pitom.planning import _dense

    # the shape (sd0, sdf, a1, a2, v, s_a, s_c) of that plan; rows as knot_rows gives them
    sh = np.array([6.84579812, 9.21447506, 42.676706, 19.3354846, 6.84579814, 2.26914977e-09, 1.62750160e-02])
    rs = np.array([0.0, sh[5], sh[5], sh[6], sh[6], 0.25, 0.5, 0.75, 1.0])
    rph = np.array([0, 0, 1, 1, 2, 2, 2, 2, 2], dtype=np.int64)
    a, b = np.array([0.13, -0.09]), np.array([-0.05, 0.21])  # f'(s) = a + b s, f'' = b
    DQ = a + rs[:, None] * b
    DDQ = np.repeat(b[None, :], rs.size, axis=0)
    s = np.linspace(0.0, 1.0, 200001)
    u = np.where(s <= sh[5], sh[0] ** 2 + 2 * sh[2] * s,
                 np.where(s <= sh[6], sh[4] ** 2, sh[1] ** 2 - 2 * sh[3] * (1.0 - s)))
    ratio = np.sqrt(u)[:, None] * np.abs(a + s[:, None] * b)
    qd = 0.98 * ratio.max(axis=0)  # the joints' limits just below the peak: the bound must be checked
    exact = (ratio / qd).max()
    got = _dense.speed_bound(sh, rs, rph, np.ascontiguousarray(DQ), DDQ, qd, 16)
    assert exact * (1 - 1e-6) <= got <= exact * (1 + 1e-6)
