"""The safety stop's following error (user trial 2, Q1): against the motor position the servo
tracks. The elastic schemes track q_m^d = r(q^d + K⁻¹τ^d) of (4.29), so a robot resting exactly where
it should (the springs deflected by K⁻¹G) has no following error; the rigid scheme tracks r q^d and
keeps its old check, |q^d − q_m/r|; a real following error still stops every scheme."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import pitom
from pitom.control import (
    CascadedPD,
    CascadedPDGains,
    CompositeGains,
    CompositeSPC,
    Feedforward,
    FSPC,
    FullStateFeedback,
    FullStateGains,
    FunctionReference,
    LinkFeedforward,
    SPCGains,
)
from pitom.errors import SimulationError
from pitom.sim import ElasticPlant, SafetyLimits, Simulator, StopReason


@pytest.fixture(scope="module")
def puma():
    r = pitom.load_robot("puma560")
    return r, r.configuration("home")


def _elastic_controllers(r, q):
    pd = CascadedPDGains.by_bandwidth(r, q)
    return {
        "pd+elastic": CascadedPD(r, pd, feedforward=Feedforward.ELASTIC),
        "fullstate": FullStateFeedback(r, FullStateGains.by_bandwidth(r, q, 5.0)),
        "fspc": FSPC(r, SPCGains.design(5.0)),
        "composite": CompositeSPC(r, CompositeGains.design(r, q, 30.0)),
        "composite+elastic": CompositeSPC(r, CompositeGains.design(r, q, 30.0), feedforward=LinkFeedforward.ELASTIC),
    }


def _hold(q, step=None, at=np.inf):
    z = np.zeros_like(q)
    return FunctionReference(lambda t: (q + step if (step is not None and t >= at) else q, z, z, z, z))


@pytest.mark.parametrize("name", ["pd+elastic", "fullstate", "fspc", "composite", "composite+elastic"])
def test_elastic_scheme_at_rest_where_it_should_be_is_not_stopped(puma, name):
    """puma560 at home rests in the springs (K⁻¹G = 3.7 mrad on joint 2); a 10 µrad bound stopped the
    elastic schemes at t = 0 before (the deflection counted as error)."""
    r, q = puma
    plant = ElasticPlant(r)
    x0 = plant.static_equilibrium(q)[0]
    assert (r.gravity(q) / r.drive.stiffness)[1] > 3e-3
    ctrl = _elastic_controllers(r, q)[name]
    res = Simulator(plant, ctrl, _hold(q), safety=SafetyLimits(following_error=1e-5)).run(0.05, x0)
    assert res.reason is StopReason.COMPLETED, res.message
    np.testing.assert_allclose(res.log.q_r[-1], q, atol=1e-9)
    # the setpoint it was measured against is the deflected motor position r(q + K⁻¹G)
    np.testing.assert_allclose(ctrl.motor_setpoint, x0[2 * r.dof : 3 * r.dof], rtol=1e-12, atol=1e-12)


def test_rigid_scheme_keeps_its_check_against_the_link_reference(puma):
    """The rigid scheme's motor reference is r q^d: the motor resting at r(q + K⁻¹G) is K⁻¹G off it,
    and that is what its stop reports (unchanged)."""
    r, q = puma
    plant = ElasticPlant(r)
    x0 = plant.static_equilibrium(q)[0]
    ctrl = CascadedPD(r, CascadedPDGains.by_bandwidth(r, q), feedforward=Feedforward.RIGID)
    assert ctrl.motor_setpoint is None
    res = Simulator(plant, ctrl, _hold(q), safety=SafetyLimits(following_error=1e-3)).run(0.05, x0)
    assert res.reason is StopReason.FOLLOWING_ERROR and res.joint == 2 and res.t_end == 0.0
    dev = (r.gravity(q) / r.drive.stiffness)[1]
    assert f"following error {dev:.4g} rad" in res.message and "setpoint" not in res.message


@pytest.mark.parametrize("name", ["pd+elastic", "fullstate", "fspc", "composite"])
def test_a_real_following_error_still_stops_the_elastic_schemes(puma, name):
    """A 20 mrad step of joint 3's reference at t = 20 ms: the motor cannot follow within one tick,
    the stop comes at the step with an error of about the step (the gravity change of the stepped
    pose moves the setpoint by a few percent of it)."""
    r, q = puma
    plant = ElasticPlant(r)
    x0 = plant.static_equilibrium(q)[0]
    step = np.zeros(r.dof)
    step[2] = 0.02
    ctrl = _elastic_controllers(r, q)[name]
    res = Simulator(plant, ctrl, _hold(q, step, 0.02), safety=SafetyLimits(following_error=0.01)).run(0.05, x0)
    assert res.reason is StopReason.FOLLOWING_ERROR, res.message
    assert res.joint == 3 and 0.02 - 1e-9 <= res.t_end <= 0.02 + 2 * ctrl.period
    err = float(res.message.split("following error ")[1].split(" rad")[0])
    assert 0.018 < err < 0.022 and "setpoint" in res.message


def test_a_bad_motor_setpoint_is_a_simulation_error(puma):
    r, q = puma
    plant = ElasticPlant(r)
    x0 = plant.static_equilibrium(q)[0]

    class Odd(CascadedPD):
        def command(self, t, measurement, reference):
            u = super().command(t, measurement, reference)
            self.motor_setpoint = np.zeros(2)
            return u

    ctrl = Odd(r, CascadedPDGains.by_bandwidth(r, q), feedforward=Feedforward.ELASTIC)
    with pytest.raises(SimulationError, match="motor_setpoint of shape"):
        Simulator(plant, ctrl, _hold(q)).run(0.01, x0)


@pytest.mark.parametrize("period", [np.inf, np.nan, "2e-3", True, 0.0])
def test_reference_and_base_periods_must_be_finite_positive(puma, period):
    r, q = puma
    with pytest.raises(SimulationError, match="period"):
        FunctionReference(lambda t: (q, q, q), period=period)
    plant = ElasticPlant(r)
    ctrl = CascadedPD(r, CascadedPDGains.by_bandwidth(r, q))
    with pytest.raises(SimulationError, match="base period must be a"):
        Simulator(plant, ctrl, _hold(q), base_period=period)


def test_a_controller_period_that_is_not_finite_is_a_simulation_error(puma):
    r, q = puma

    class Odd:
        period = np.inf

    with pytest.raises(SimulationError, match="period"):
        Simulator(ElasticPlant(r), Odd(), _hold(q), base_period=4e-4)


@pytest.mark.parametrize("q_bad", ["ab", [[0.0, 1.0], [2.0]], [0.0, np.nan]])
def test_hold_reference_pose_is_checked(q_bad):
    from pitom.control import HoldReference

    with pytest.raises(SimulationError, match="HoldReference"):
        HoldReference(q_bad)


def test_a_gross_model_error_still_stops_an_elastic_scheme_on_the_link_side(puma):
    """Review 22, D4: against the motor setpoint r(q^d + K⁻¹τ^d) a wrong τ^d moves the tracked position away from
    the link reference unchecked. A controller tracking q^d + c·t on joint 1 (its setpoint follows, so the
    setpoint error stays small) is stopped by the loose link-side bound following_error + r·τ_m,max/K once
    c·t exceeds it, with its own message; before, the run completed 25 mrad off the reference."""
    r, q = puma
    plant = ElasticPlant(r)
    x0 = plant.static_equilibrium(q)[0]
    c = 0.05  # [rad/s] on joint 1
    drift = np.zeros(r.dof)
    drift[0] = c

    class WrongModel(CascadedPD):  # tracks a reference that drifts from the true one
        def command(self, t, measurement, reference):
            wrong = dataclasses.replace(reference, q=reference.q + drift * t, qd=reference.qd + drift)
            return super().command(t, measurement, wrong)

    ctrl = WrongModel(r, CascadedPDGains.by_bandwidth(r, q), feedforward=Feedforward.ELASTIC)
    res = Simulator(plant, ctrl, _hold(q), safety=SafetyLimits(following_error=0.01)).run(0.5, x0)
    bound = 0.01 + (r.drive.gear_ratio * r.drive.motor_torque_max / r.drive.stiffness)[0]
    assert res.reason is StopReason.FOLLOWING_ERROR and res.joint == 1, res.message
    assert "link-side error" in res.message and f"> {bound:.4g} rad" in res.message
    # the motor is off the drifting setpoint by its tracking error (≈ 30 µrad here, c × the 0.6 ms it is off by):
    # the stop comes when c·t ≈ bound, within 1.5 mrad of it
    assert abs(res.t_end - bound / c) <= 0.03
    # with the bound disabled (following_error = inf disables both) the same run completes, far off the reference
    res = Simulator(plant, ctrl, _hold(q), safety=SafetyLimits(following_error=np.inf)).run(0.5, x0)
    assert res.reason is StopReason.COMPLETED
