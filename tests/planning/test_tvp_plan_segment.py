"""plan_segment on seeded random segments: the numerical contract of docs/planning.md.

Joint lines and quadratic Béziers on planar2, Cartesian lines and arcs on puma560, random boundary
speeds (30 % of them zero). Checked on every plan:
* boundary states met, or lowered (never raised) and reported;
* ṡ ≤ the plan's KLC on dense samples (1e-9);
* torque at the boundaries and switching points within the limits (1e-9), recomputed independently
  with robot.inverse_dynamics at the checkpoint states;
* the default mode (PlannerMode.GUARANTEED): joint speed ≤ limit (1e-9 relative) and torque ≤ 1.005 ×
  limit on 3001 dense samples, the dense DTs counted, the plan never faster than the thesis' plan;
* the thesis' mode (PlannerMode.THESIS): ≤ 4 dynamics evaluations and 5 Jacobian (tangent) evaluations,
  joint speed ≤ THESIS_SPEED × limit on the dense samples (the KLC spline bound, docs/planning.md 1.3); its
  dense torque is not bounded (the seed checks torque at the boundaries and switching points only: a
  puma560 arc of issue 13 reaches 2.55 ×), so only the checkpoints are asserted there;
for both tuning modes (sequential, the default, and simultaneous).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pitom.errors import PathError, PlanningError
from pitom.planning import PlannerMode, TuningMode, joint_samples, plan_segment

from planning_segments import random_cartesian_segment, random_joint_segment

THESIS = PlannerMode.THESIS
THESIS_SPEED = 1.005  # the thesis mode's dense joint-speed bound (docs/planning.md 1.7, 3)

CASES = [("planar2", "line", 20), ("planar2", "bezier", 20), ("puma560", "line", 6), ("puma560", "arc", 6)]


def _draw(robot_name, kind, n, seed, planar2, puma560):
    rng = np.random.default_rng(seed)
    robot = planar2 if robot_name == "planar2" else puma560
    gen = random_joint_segment if robot_name == "planar2" else random_cartesian_segment
    out = []
    for _ in range(n):
        p = gen(kind, robot, rng)
        sd0 = rng.uniform(0, 1.5) if rng.random() < 0.7 else 0.0
        sdf = rng.uniform(0, 1.5) if rng.random() < 0.7 else 0.0
        out.append((p, sd0, sdf))
    return robot, out


def _torque_at(robot, path, s, sd, sdd):
    """τ from robot.inverse_dynamics at states on the path (independent of the planner's m, b, d, e)."""
    q, dq, ddq = path.evaluate(np.asarray(s, dtype=float))
    qd = dq * np.asarray(sd)[:, None]
    qdd = dq * np.asarray(sdd)[:, None] + ddq * (np.asarray(sd) ** 2)[:, None]
    tau = robot.inverse_dynamics(q, qd, qdd)
    rest = np.asarray(sd) == 0
    if rest.any():  # one-sided Coulomb friction in the direction of motion at a start/stop
        visc = robot.drive.gear_ratio**2 * robot.drive.viscous
        tau[rest] += robot.drive.link_friction(dq[rest]) - visc * dq[rest]
    return tau


def _check_plan(robot, path, plan, sd0, sdf, verified):
    # boundary states
    assert plan.sd0 <= sd0 + 1e-12 and plan.sdf <= sdf + 1e-12
    if plan.sd0 < sd0 - 1e-12:
        assert any("sd0" in m for m in plan.lowered)
    if plan.sdf < sdf - 1e-12:
        assert any("sdf" in m for m in plan.lowered)
    s0, v0, _ = plan.at_time(0.0)
    s1, v1, _ = plan.at_time(plan.duration)
    assert s0 == 0.0 and abs(v0 - plan.sd0) <= 1e-12
    assert abs(s1 - 1.0) <= 1e-12 and abs(v1 - plan.sdf) <= 1e-9
    assert 0 <= plan.t_a <= plan.t_c <= plan.t_f == plan.duration
    # dense samples
    t = np.linspace(0.0, plan.duration, 3001)
    s, sd, sdd = plan.at_time(t)
    assert np.all(np.diff(s) >= -1e-12)
    assert np.all(sd <= plan.klc(s) + 1e-9), float(np.max(sd - plan.klc(s)))
    # ∫ṡ dt = 1 (trapezoid on a fine grid; ṡ is piecewise linear in t)
    tt = np.unique(np.concatenate([np.linspace(0, plan.duration, 20001), plan.phase_times]))
    assert abs(np.trapezoid(plan.at_time(tt)[1], tt) - 1.0) < 1e-9
    # checkpoints: boundaries and switching points, independent torque
    tau_cp = _torque_at(robot, path, plan.checkpoint_s, plan.checkpoint_sd, plan.checkpoint_sdd)
    np.testing.assert_allclose(tau_cp, plan.checkpoint_torque, rtol=1e-9, atol=1e-9 * plan.tau_limit.max())
    assert np.all(np.abs(tau_cp) <= plan.tau_limit * (1 + 1e-9)), np.max(np.abs(tau_cp) / plan.tau_limit)
    js = joint_samples(robot, path, plan, t)
    vr = np.max(np.abs(js.qd) / plan.qd_limit)
    tr = np.max(np.abs(js.tau) / plan.tau_limit)
    if verified:
        assert vr <= 1.0 + 1e-9, vr
        assert tr <= 1.005, tr
        assert plan.verify_torque_ratio <= 1.004 and plan.verify_speed_ratio <= 1.0 + 1e-12
    else:
        assert vr <= THESIS_SPEED, vr
        assert plan.dynamics_evaluations <= 4
        assert plan.extra_dynamics_evaluations == 0
        assert plan.jacobian_evaluations == plan.klc.knots.size >= 5  # 5 unless a dipping spline was refined
    return tr, vr


@pytest.mark.parametrize("mode", [TuningMode.SEQUENTIAL, TuningMode.SIMULTANEOUS])
@pytest.mark.parametrize("robot_name,kind,n", CASES)
def test_random_segments_contract(robot_name, kind, n, mode, planar2, puma560):
    robot, draws = _draw(robot_name, kind, n, 1000 + n + len(kind), planar2, puma560)
    for path, sd0, sdf in draws:
        plan = plan_segment(robot, path, sd0, sdf, tuning=mode, mode=THESIS)
        _check_plan(robot, path, plan, sd0, sdf, verified=False)
        ver = plan_segment(robot, path, sd0, sdf, tuning=mode)  # the default: the dense guarantee
        _check_plan(robot, path, ver, sd0, sdf, verified=True)
        assert ver.verified and ver.extra_dynamics_evaluations > 0
        assert ver.dynamics_evaluations == ver.extra_dynamics_evaluations + plan.dynamics_evaluations
        assert ver.duration >= plan.duration * (1 - 1e-12)  # verify only lowers speeds
        assert ver.tuning == plan.tuning


@pytest.mark.parametrize("robot_name,kind,n", CASES)
def test_random_segments_contract_reduced_torque_scale(robot_name, kind, n, planar2, puma560):
    """The contract with torque_scale drawn in [0.6, 1] (the stated tolerance covers it, docs/planning.md),
    default and verify mode. A PlanningError is allowed only where the segment really needs more than the
    limit at rest: e_i(s) = τ at (ṡ, s̈) = (0+, 0), from robot.inverse_dynamics on dense s, beyond τ_max,i."""
    robot, draws = _draw(robot_name, kind, n, 2000 + n + len(kind), planar2, puma560)
    rng = np.random.default_rng(3000 + n + len(kind))
    planned = 0
    for path, sd0, sdf in draws:
        ts = float(rng.uniform(0.6, 1.0))
        try:
            plan = plan_segment(robot, path, sd0, sdf, torque_scale=ts, mode=THESIS)
        except PlanningError:
            s = np.linspace(0.0, 1.0, 2001)
            e = _torque_at(robot, path, s, np.zeros_like(s), np.zeros_like(s))
            assert np.max(np.abs(e) / (ts * robot.limits.tau_max)) > 1.0
            continue
        planned += 1
        np.testing.assert_allclose(plan.tau_limit, ts * robot.limits.tau_max)
        _check_plan(robot, path, plan, sd0, sdf, verified=False)
        ver = plan_segment(robot, path, sd0, sdf, torque_scale=ts)
        _check_plan(robot, path, ver, sd0, sdf, verified=True)
    assert planned >= n // 2


def test_gravity_beyond_the_scaled_limit_inside_raises(planar2_vertical):
    """Review of issue 4, finding 2: planar2 rest to rest with torque scale 0.7, where gravity + Coulomb on
    joint 2 reach 1.09 × the limit mid-segment (never at s = 0 or 1). Before: a plan at 1.292 × the limit on
    dense samples, no error; now PlanningError naming s and the joint, in both tuning modes."""
    planar2 = planar2_vertical  # found on the arm with gravity in the plane
    from pitom.path import JointLine

    path = JointLine([-1.0491, -0.9321], [-2.3381, -2.3702])
    ts = 0.7
    s = np.linspace(0.0, 1.0, 2001)
    e = np.abs(_torque_at(planar2, path, s, np.zeros_like(s), np.zeros_like(s))) / (ts * planar2.limits.tau_max)
    assert e[0].max() <= 1.0 and e[-1].max() <= 1.0 and e[:, 1].max() > 1.08  # interior only, joint 2 (1.090)
    for mode in TuningMode:
        with pytest.raises(PlanningError, match=r"joint 2 .* at s = 0\.\d+"):
            plan_segment(planar2, path, 0.0, 0.0, torque_scale=ts, tuning=mode, mode=THESIS)
    with pytest.raises(PlanningError):
        plan_segment(planar2, path, 0.0, 0.0, torque_scale=ts)
    plan = plan_segment(planar2, path, 0.0, 0.0, torque_scale=1.0, mode=THESIS)  # the full limit holds it
    _check_plan(planar2, path, plan, 0.0, 0.0, verified=False)
    _check_plan(planar2, path, plan_segment(planar2, path, 0.0, 0.0), 0.0, 0.0, verified=True)

def test_at_time_vectorized_equals_scalar(planar2):
    rng = np.random.default_rng(5)
    path = random_joint_segment("bezier", planar2, rng)
    plan = plan_segment(planar2, path, 0.3, 0.2)
    t = np.linspace(0, plan.duration, 37)
    s, sd, sdd = plan.at_time(t)
    for k, tk in enumerate(t):
        assert plan.at_time(float(tk)) == (s[k], sd[k], sdd[k])
    # continuity of s and ṡ at the phase times (C¹ TVP)
    for tp in plan.phase_times[:2]:
        a = plan.at_time(max(tp - 1e-9, 0.0))
        b = plan.at_time(min(tp + 1e-9, plan.duration))
        assert abs(a[0] - b[0]) < 1e-7 and abs(a[1] - b[1]) < 1e-7
    with pytest.raises(PlanningError):
        plan.at_time(plan.duration * 1.01)
    with pytest.raises(PlanningError):
        plan.at_time(np.nan)
    for huge in (10**400, -(10**400)):  # beyond the floats: float(t) overflows on the one-time path
        with pytest.raises(PlanningError, match="at_time: t must lie in"):
            plan.at_time(huge)


def test_only_typed_errors_on_hard_random_requests(planar2):
    """High boundary speeds and low torque scales: a plan or a typed error, nothing else."""
    rng = np.random.default_rng(11)
    planned = 0
    for _ in range(30):
        path = random_joint_segment(["line", "bezier"][rng.integers(2)], planar2, rng)
        try:
            plan = plan_segment(planar2, path, rng.uniform(0, 5), rng.uniform(0, 5), torque_scale=rng.uniform(0.6, 1.0))
        except (PlanningError, PathError):
            continue
        planned += 1
        assert plan.duration > 0 and np.isfinite(plan.duration)
        s, sd, _ = plan.at_time(np.linspace(0, plan.duration, 501))
        assert np.all(sd <= plan.klc(s) + 1e-9)
    assert planned >= 20


def test_lowering_is_reported(planar2):
    """A requested end speed above the KLC at s = 1 is lowered to the KLC and reported."""
    from pitom.path import JointLine

    path = JointLine([0.0, 1.0], [1.0, 0.5])
    klc_end = min(planar2.limits.qd_max / np.abs(np.array([1.0, -0.5])))
    plan = plan_segment(planar2, path, 0.0, 10.0)
    assert plan.sdf <= klc_end + 1e-12
    assert plan.sdf_requested == 10.0
    assert any("sdf lowered" in m for m in plan.lowered)


def test_torque_scale_scales_limits(planar2):
    from pitom.path import JointLine

    path = JointLine([-0.5, 1.2], [0.8, 0.4])
    full = plan_segment(planar2, path)
    part = plan_segment(planar2, path, torque_scale=0.8)
    np.testing.assert_allclose(part.tau_limit, 0.8 * planar2.limits.tau_max)
    assert part.duration > full.duration
    assert np.all(np.abs(part.checkpoint_torque) <= part.tau_limit * (1 + 1e-9))


def test_sequential_versus_simultaneous_tuning(planar2):
    """Sequential tuning keeps the last ramp at its boundary extreme. It is not better on every
    segment (the moved s_c' may need a larger rescaling: up to +2.7 % measured on this set) but it is
    on average: measured mean duration ratio 0.986, min 0.920 on these 60 seeded segments."""
    rng = np.random.default_rng(21)
    ratios = []
    for _ in range(60):
        path = random_joint_segment(["line", "bezier"][rng.integers(2)], planar2, rng)
        a = plan_segment(planar2, path, tuning=TuningMode.SEQUENTIAL, mode=THESIS)
        b = plan_segment(planar2, path, tuning=TuningMode.SIMULTANEOUS, mode=THESIS)
        assert a.dynamics_evaluations <= 4 and b.dynamics_evaluations <= 4
        ratios.append(a.duration / b.duration)
    assert np.mean(ratios) < 1.0
    assert max(ratios) < 1.05


def test_bad_tuning_mode(planar2):
    from pitom.path import JointLine

    with pytest.raises(PlanningError):
        plan_segment(planar2, JointLine([0.0, 1.0], [0.5, 0.5]), tuning="sequential")


def test_equal_boundary_speeds_lowered_together(planar2_vertical):
    """Regression (seeded sweep): at ṡ_0 ≈ ṡ_f ≈ 1.76 the dynamics allow no single switch (5.11); lowering
    only the higher speed ping-ponged. Both are lowered by one factor and reported."""
    planar2 = planar2_vertical  # found on the arm with gravity in the plane
    from pitom.path import JointBezier

    path = JointBezier([[-0.5540909036701578, 0.4322275337744603], [-0.3585904163272099, -0.08080924059484595],
                        [0.18740860790326952, -0.13836128613587673]])
    plan = plan_segment(planar2, path, 1.9405518332936, 1.7569879839539335, mode=THESIS)
    assert any("sd0 and sdf lowered" in m for m in plan.lowered)
    _check_plan(planar2, path, plan, 1.9405518332936, 1.7569879839539335, verified=False)


def test_predicted_ramps(planar2):
    """predict_ramps narrows the ramps with boundary-interpolated dynamics when that predicts a shorter
    plan. Measured on these 40 seeded segments: never more than 7 % slower, faster on average."""
    rng = np.random.default_rng(8)
    ratios = []
    for i in range(40):
        path = random_joint_segment(["line", "bezier"][i % 2], planar2, rng)
        a = plan_segment(planar2, path, predict_ramps=True, mode=THESIS)
        b = plan_segment(planar2, path, predict_ramps=False, mode=THESIS)
        assert a.dynamics_evaluations <= 4
        assert np.all(np.abs(a.checkpoint_torque) <= a.tau_limit * (1 + 1e-9))
        ratios.append(a.duration / b.duration)
    assert np.mean(ratios) < 1.0 and max(ratios) < 1.07
    with pytest.raises(PlanningError):
        plan_segment(planar2, path, predict_ramps="yes")


def test_region_types_seen_by_the_planner(planar2_vertical):
    """With fast boundary states the planner meets open and collapsed regions, not only rest-to-rest ones."""
    planar2 = planar2_vertical  # found on the arm with gravity in the plane
    from pitom.planning import RegionType

    rng = np.random.default_rng(3)
    seen = set()
    for _ in range(300):
        path = random_joint_segment(["line", "bezier"][rng.integers(2)], planar2, rng)
        plan = plan_segment(planar2, path, rng.uniform(0, 1.5), rng.uniform(0, 1.5), mode=THESIS)
        seen.add(plan.region)
    assert {RegionType.COLLAPSED, RegionType.U11_L22, RegionType.U11_L12} <= seen


def test_lazy_plan_fields_and_repeated_options(puma560):
    """The thesis-mode plan builds ``klc`` and the checkpoint views on first access (TVPPlan.__getattr__): each
    is the same object on every access, read-only, equal after pickling and dataclasses.replace, and the KLC is
    the spline through its knots. plan_segment's reuse of the previous call's planner still refuses an option
    of the wrong type (True == 1 must not reuse the planner of True)."""
    import dataclasses
    import pickle

    from pitom.planning import KinematicLimitCurve

    rng = np.random.default_rng(13)
    path = random_cartesian_segment("line", puma560, rng)
    plan = plan_segment(puma560, path, mode=THESIS)
    assert isinstance(plan.klc, KinematicLimitCurve) and plan.klc is plan.klc
    ref = KinematicLimitCurve(plan.klc.knots, plan.klc.values, plan.klc.path_evaluations)
    s = np.linspace(0.0, 1.0, 41)
    np.testing.assert_allclose(plan.klc(s), ref(s), rtol=1e-12, atol=0.0)
    assert plan.klc.path_evaluations == plan.jacobian_evaluations == 5
    for name in ("checkpoint_s", "checkpoint_sd", "checkpoint_sdd", "checkpoint_torque"):
        a = getattr(plan, name)
        assert a is getattr(plan, name) and not a.flags.writeable
    assert plan.checkpoint_torque.shape == (plan.checkpoint_s.size, puma560.dof)
    assert plan.checkpoint_s[0] == 0.0 and plan.checkpoint_s[-1] == 1.0
    with pytest.raises(AttributeError):
        plan.no_such_field  # noqa: B018
    from pitom.planning import PlanReport

    assert isinstance(plan.report, PlanReport) and plan.report is plan.report
    assert plan.dynamics_evaluations == plan.report.dynamics_evaluations == 4 and plan.report.verified is False
    assert plan.lowered == () and plan.report.lowerings == ()
    fresh = plan_segment(puma560, path, mode=THESIS)  # a plan whose lazy fields were never read
    for other in (pickle.loads(pickle.dumps(fresh)), dataclasses.replace(fresh)):
        assert other.duration == plan.duration
        np.testing.assert_array_equal(other.checkpoint_torque, plan.checkpoint_torque)
        assert not other.checkpoint_s.flags.writeable
        np.testing.assert_array_equal(other.klc.values, plan.klc.values)
        assert repr(other.report) == repr(plan.report)  # the same counters (the ratios nan in THESIS mode)
    # a boundary speed of −0.0 or below the speed floor is rest, as before the fast path of floats
    for tiny in (-0.0, 1e-13, 5e-324):
        p0 = plan_segment(puma560, path, tiny, tiny, mode=THESIS)
        assert math.copysign(1.0, p0.sd0_requested) == 1.0 and p0.sd0_requested == p0.sdf_requested == 0.0
        assert p0.duration == plan.duration
    with pytest.raises(PlanningError, match="interior_check"):
        plan_segment(puma560, path, mode=THESIS, interior_check=1)  # the previous call's options but for a type


def test_repeated_call_with_array_options(planar2):
    """plan_segment's reuse of the previous call's planner (review 10): an array option after a float one is the
    option's PlanningError (the tuple comparison's == of an array against the float raised ValueError), and a
    0-d array torque_scale changed in place between two calls plans with its new value (the identity test reused
    the planner of the old one: the plan kept the old torque limits)."""
    path = random_joint_segment("line", planar2, np.random.default_rng(5))
    plan_segment(planar2, path, 1.0, 0.5, mode=THESIS, torque_scale=0.7)
    with pytest.raises(PlanningError, match="torque_scale"):
        plan_segment(planar2, path, 1.0, 0.5, mode=THESIS, torque_scale=np.array([0.7, 0.7]))
    scale = np.array(0.7)
    first = plan_segment(planar2, path, 1.0, 0.5, mode=THESIS, torque_scale=scale)
    np.testing.assert_allclose(first.tau_limit, 0.7 * np.asarray(planar2.limits.tau_max), rtol=1e-15)
    scale[...] = 0.4
    again = plan_segment(planar2, path, 1.0, 0.5, mode=THESIS, torque_scale=scale)
    np.testing.assert_allclose(again.tau_limit, 0.4 * np.asarray(planar2.limits.tau_max), rtol=1e-15)
    assert again.duration == plan_segment(planar2, path, 1.0, 0.5, mode=THESIS, torque_scale=0.4).duration
