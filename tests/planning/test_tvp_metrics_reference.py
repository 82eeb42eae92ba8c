"""R_v, R_τ, R_p (5.33)–(5.35) and the TOPP-RA reference."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.errors import PlanningError
from pitom.path import JointBezier, JointLine
from pitom.planning import performance_measures, plan_segment
from pitom.planning.dynamics import DynamicsEvaluator
from pitom.planning.reference import _rigid_no_friction, toppra_reference


def test_measures_hand_check(planar2):
    """On a joint line q̇ = f'ṡ with constant f', so R_v = max_i |f'_i| v / q̇_max,i exactly."""
    path = JointLine([-0.5, 1.5], [0.5, 1.0])
    plan = plan_segment(planar2, path)
    pm = performance_measures(planar2, path, plan, n=4001)
    f = np.array([1.0, -0.5])
    assert pm.R_v == pytest.approx(np.max(np.abs(f) * plan.sd_cruise / planar2.limits.qd_max), rel=1e-12)
    assert 0 < pm.R_p <= max(pm.R_v, pm.R_tau) + 1e-12
    # the saturated switching point lies between samples: R_τ sees it to within the sampling step
    assert pm.R_tau == pytest.approx(np.max(np.abs(plan.checkpoint_torque) / planar2.limits.tau_max), abs=2e-3)
    with pytest.raises(PlanningError):
        performance_measures(planar2, path, plan, n=1)


def test_rigid_callback_is_inverse_dynamics_without_friction(puma560):
    rng = np.random.default_rng(2)
    f = _rigid_no_friction(DynamicsEvaluator(puma560))
    for _ in range(10):
        q, qd, qdd = (rng.uniform(-1, 1, 6) for _ in range(3))
        expect = puma560.inverse_dynamics(q, qd, qdd) - puma560.drive.link_friction(qd)
        np.testing.assert_allclose(f(q, qd, qdd), expect, rtol=1e-12, atol=1e-10)


@pytest.mark.parametrize("path", [JointLine([-0.785, 1.571], [-2.0, 2.5]), JointBezier([[-0.785, 1.571], [1.0, 2.0], [1.5, 0.0]])])
def test_reference_is_near_optimal_and_feasible(planar2, path):
    ref = toppra_reference(planar2, path, gridpoints=100)
    assert ref.torque_ratio <= 1.02  # its own violation on 2001 dense samples (measured ≤ 0.9 % on the benchmark)
    assert ref.velocity_ratio <= 1.001
    s, sd, _ = ref.at_time(np.linspace(0, ref.duration, 501))
    assert s[0] == 0 and abs(s[-1] - 1) < 1e-9 and np.all(np.diff(s) >= -1e-12)
    ver = plan_segment(planar2, path, verify=True)
    # a verified TVP is feasible, so the optimum cannot be slower (beyond TOPP-RA's grid error)
    assert ref.duration <= ver.duration * 1.01
    assert ref.passes == 3


@pytest.mark.parametrize("kw, what", [(dict(gridpoints=2), "gridpoints"), (dict(n_dense=1), "n_dense"),
                                      (dict(torque_scale=0.0), "torque_scale"), (dict(torque_scale=1.5), "torque_scale"),
                                      (dict(sd0=-1.0), "sd0"), (dict(sdf=np.nan), "sdf"), (dict(sd0=np.inf), "sd0")])
def test_reference_rejects_bad_arguments(planar2, kw, what):
    """Each bad argument a PlanningError naming it, before any TOPP-RA solve."""
    with pytest.raises(PlanningError, match=what):
        toppra_reference(planar2, JointLine([0.0, 1.0], [0.5, 0.5]), **kw)


def test_reference_at_time_hits_grid(planar2):
    ref = toppra_reference(planar2, JointLine([-0.5, 1.2], [0.8, 0.4]), gridpoints=50, n_dense=0)
    assert np.isnan(ref.torque_ratio)
    s, sd, _ = ref.at_time(ref.times)
    np.testing.assert_allclose(s, ref.gridpoints, atol=1e-12)
    np.testing.assert_allclose(sd, ref.sd, atol=1e-9)
    t = 0.37 * ref.duration  # a scalar time: floats, the values of the array call
    one = ref.at_time(t)
    assert all(type(x) is float for x in one) and one == tuple(float(a[0]) for a in ref.at_time(np.array([t])))
    with pytest.raises(PlanningError):
        ref.at_time(-1.0)


def test_path_dynamics_helper(planar2):
    from pitom.planning import path_dynamics

    path = JointBezier([[-0.785, 1.571], [1.0, 2.0], [1.5, 0.0]])
    s = np.linspace(0, 1, 7)
    dyn = path_dynamics(planar2, path, s)
    q, dq, ddq = path.evaluate(s)
    tau = planar2.inverse_dynamics(q, dq * 0.9, dq * 0.3 + ddq * 0.81)
    np.testing.assert_allclose(dyn.torque(np.full(7, 0.9), np.full(7, 0.3)), tau, rtol=1e-11, atol=1e-9)


def test_joint_samples_one_sided_coulomb_at_stops(planar2):
    """docs/planning.md §1.1 warning: at ṡ = 0, s̈ ≠ 0 raw robot.inverse_dynamics drops Coulomb friction
    (q̇ = 0); joint_samples and the plan's checkpoint torques add the one-sided term r f_c(sign f') =
    drive.link_friction(f') − r²f_v f'. Stated numbers: 113.4 and −64.5 N·m on this line."""
    from pitom.planning import joint_samples

    path = JointLine([-0.5, 1.2], [0.8, 0.4])
    plan = plan_segment(planar2, path)
    t = np.array([0.0, 0.5 * plan.duration, plan.duration])
    js = joint_samples(planar2, path, plan, t)
    s, sd, sdd = plan.at_time(t)
    q, dq, ddq = path.evaluate(s)
    raw = planar2.inverse_dynamics(q, dq * sd[:, None], dq * sdd[:, None] + ddq * (sd**2)[:, None])
    assert sd[0] == 0.0 and sd[2] == 0.0 and sdd[0] != 0.0 and sdd[2] != 0.0
    drive = planar2.drive
    coulomb = drive.link_friction(dq) - drive.gear_ratio**2 * drive.viscous * dq
    np.testing.assert_allclose(js.tau[[0, 2]] - raw[[0, 2]], coulomb[[0, 2]], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(js.tau[1], raw[1], rtol=1e-12, atol=1e-9)  # moving: raw already has it
    np.testing.assert_allclose(coulomb[0], [113.3755, -64.5133], atol=1e-3)
    np.testing.assert_allclose(js.tau[[0, 2]], plan.checkpoint_torque[[0, -1]], rtol=1e-9, atol=1e-9)
