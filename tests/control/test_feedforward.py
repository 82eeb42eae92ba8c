"""Elastic feedforward (4.27)/(4.29)/(4.32)/(4.33) and Controller 5."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pitom.control import CascadedPD, CascadedPDGains
from pitom.control.base import FunctionReference, ReferenceSample
from pitom.control.feedforward import ElasticFeedforward, SecondDerivative, taylor
from pitom.control.pd import Feedforward
from pitom.errors import SimulationError
from pitom.sim import ElasticPlant, Simulator, StopReason
from pitom.studies.spc import SmoothTVP, joint_line_reference


def _random_state(robot, rng):
    n = robot.dof
    q = rng.uniform(-1, 1, n)
    return q, rng.uniform(-1, 1, n), rng.uniform(-3, 3, n), rng.uniform(-20, 20, n), rng.uniform(-200, 200, n)


def _tau_dot_analytic(robot, q, qd, qdd, q3):
    """τ̇ = ∂τ/∂q q̇ + ∂τ/∂q̇ q̈ + M_r q⁽³⁾ from Pinocchio's analytic RNEA derivatives."""
    model, data = robot.model, robot.model.createData()
    dq, dv, da = pin.computeRNEADerivatives(model, data, q, qd, qdd)
    da = np.triu(da) + np.triu(da, 1).T
    return dq @ qd + dv @ qdd + da @ q3


@pytest.mark.parametrize("name", ["planar2", "puma560", "heavy6"])
def test_link_torque_derivatives_against_pinocchio(name, planar2, puma560, heavy6):
    robot = {"planar2": planar2, "puma560": puma560, "heavy6": heavy6}[name]
    rng = np.random.default_rng(5)
    ff = ElasticFeedforward(robot)
    for _ in range(5):
        q, qd, qdd, q3, q4 = _random_state(robot, rng)
        tau, tau_d, tau_dd = ff.link_torque_derivatives(q, qd, qdd, q3, q4)
        np.testing.assert_allclose(tau, robot.link_torque(q, qd, qdd), rtol=1e-12, atol=1e-9)
        ref_d = _tau_dot_analytic(robot, q, qd, qdd, q3)
        np.testing.assert_allclose(tau_d, ref_d, rtol=1e-6, atol=1e-6 * np.abs(ref_d).max())
        # τ̈ = d/dt of the analytic τ̇ along the degree-4 Taylor curve (central difference, h = 1e-5 s)
        h = 1e-5

        def point(s):
            qq = q + s * qd + s**2 / 2 * qdd + s**3 / 6 * q3 + s**4 / 24 * q4
            vv = qd + s * qdd + s**2 / 2 * q3 + s**3 / 6 * q4
            aa = qdd + s * q3 + s**2 / 2 * q4
            jj = q3 + s * q4
            return qq, vv, aa, jj

        ref_dd = (_tau_dot_analytic(robot, *point(h)) - _tau_dot_analytic(robot, *point(-h))) / (2 * h)
        np.testing.assert_allclose(tau_dd, ref_dd, rtol=1e-5, atol=1e-5 * np.abs(ref_dd).max())


def test_simplified_second_derivative_is_4_33(puma560):
    rng = np.random.default_rng(1)
    q, qd, qdd, q3, q4 = _random_state(puma560, rng)
    ff = ElasticFeedforward(puma560, second_derivative=SecondDerivative.SIMPLIFIED)
    ref = ff.motor_reference(q, qd, qdd, q3, q4)
    d = puma560.drive
    m = puma560.link_mass_matrix(q)
    np.testing.assert_allclose(ref.qdd_m, d.gear_ratio * (m @ q4) / d.stiffness + d.gear_ratio * qdd, rtol=1e-12)
    np.testing.assert_allclose(ref.q_m, d.gear_ratio * (q + puma560.link_torque(q, qd, qdd) / d.stiffness), rtol=1e-12)


def test_feedforward_is_the_inverse_of_the_elastic_model(puma560):
    """Plugging (q^d, q_m^d) and u_ff into (3.1) returns exactly the reference's accelerations."""
    rng = np.random.default_rng(2)
    plant = ElasticPlant(puma560, friction=True)
    ff = ElasticFeedforward(puma560)
    for _ in range(3):
        q, qd, qdd, q3, q4 = _random_state(puma560, rng)
        ref = ff.motor_reference(q, qd, qdd, q3, q4)
        x = np.concatenate([q, qd, ref.q_m, ref.qd_m])
        xdot = plant.derivatives(x, ref.u_ff)
        np.testing.assert_allclose(xdot[6:12], qdd, rtol=1e-9, atol=1e-9)  # (3.1a)
        np.testing.assert_allclose(xdot[18:], ref.qdd_m, rtol=1e-9, atol=1e-6)  # (3.1b)


def test_taylor_of_held_sample():
    rng = np.random.default_rng(3)
    d = [rng.normal(size=3) for _ in range(5)]
    s = ReferenceSample(0.1, d[0], d[1], d[2], (d[3], d[4]))
    tau = 1.3e-3
    out = taylor(s, tau, 4)
    exact0 = d[0] + tau * d[1] + tau**2 / 2 * d[2] + tau**3 / 6 * d[3] + tau**4 / 24 * d[4]
    np.testing.assert_allclose(out[0], exact0, rtol=1e-14)
    np.testing.assert_allclose(out[2], d[2] + tau * d[3] + tau**2 / 2 * d[4], rtol=1e-14)
    np.testing.assert_allclose(out[4], d[4], rtol=0)


def test_elastic_feedforward_needs_four_derivatives(planar2):
    ff = ElasticFeedforward(planar2)
    z = np.zeros(2)
    with pytest.raises(SimulationError, match="4th derivative"):
        ff.at(ReferenceSample(0.0, z, z, z))


def _planar2_run(planar2, mode, period, *, hold=True):
    q0 = np.array(planar2.configuration("start"))
    prof = SmoothTVP(sd_max=1.2, sdd_max=5.0, t1=0.03, t2=0.03)
    fn = joint_line_reference(q0, [1.0, -0.8], prof)
    plant = ElasticPlant(planar2, friction=False)
    x0 = plant.static_equilibrium(q0)[0]
    ctrl = CascadedPD(planar2, CascadedPDGains.by_bandwidth(planar2, q0), feedforward=mode, period=period,
                      friction=False, hold_compensation=hold)
    res = Simulator(plant, ctrl, FunctionReference(fn, period=period)).run(prof.duration + 0.4, x0)
    assert res.reason is StopReason.COMPLETED
    e = np.stack([fn(t)[0] for t in res.log.t]) - res.log.q_r
    after = res.log.t > prof.duration
    return np.abs(e).max(), np.abs(e[after]).max()


def test_feedforward_exactness_and_order(planar2_vertical):
    """Model-exact plant, no noise, reference with four derivatives: the link error of Controller 5
    shrinks with the servo period (measured order ≈ 1.9 from 0.8 to 0.4 ms, ≈ 1.5 from 0.4 to 0.2 ms,
    with the hold compensation), while the rigid feedforward on the same reference leaves
    millirad errors and a residual link vibration after the stop."""
    planar2 = planar2_vertical  # gravity is part of the point (the measured figures are on the vertical arm)
    errs = [_planar2_run(planar2, Feedforward.ELASTIC, h)[0] for h in (8e-4, 4e-4, 2e-4)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert errs[0] < 5e-6
    assert np.all(orders > 1.3), orders
    rigid, rigid_after = _planar2_run(planar2, Feedforward.RIGID, 4e-4)
    elastic, elastic_after = _planar2_run(planar2, Feedforward.ELASTIC, 4e-4)
    assert rigid > 1000 * elastic
    assert rigid_after > 1e-3 and rigid_after > 1000 * elastic_after  # the link mode rings on


def test_hold_compensation_raises_the_order(planar2):
    """Without evaluating u_ff at mid-interval the ZOH costs half a period: order ≈ 0.8 (measured)."""
    a = _planar2_run(planar2, Feedforward.ELASTIC, 8e-4, hold=False)[0]
    b = _planar2_run(planar2, Feedforward.ELASTIC, 4e-4, hold=False)[0]
    assert 0.5 < np.log2(a / b) < 1.2


def test_controller_5_on_a_double_sma_filtered_tvp_from_pitom_shaping(planar2):
    """The reference chain of Section 4.2.1: a TVP sampled at 500 Hz, filtered by pitom.shaping's
    DoubleSma (2 × 20 ms), its four derivatives by the filter's central differences, fed to
    Controller 5 (elastic feedforward) and Controller 4 (rigid). Measured peak link errors: 6.1 µrad
    vs 3.2 mrad (the filter's finite-difference q⁽⁴⁾ near the TVP's acceleration jumps is the
    elastic residue)."""
    from pitom.control.base import ReferenceSample
    from pitom.shaping import DoubleSma

    T = 2e-3
    q0 = np.array(planar2.configuration("start"))
    dq = np.array([0.8, -0.6])
    t = np.arange(0.0, 1.6, T)
    a, v = 6.0, 1.5  # [1/s², 1/s] of s ∈ [0, 1]; ta = 0.25 s, cruise 0.417 s
    ta, tc = v / a, (1 - v * v / a) / v
    s = np.where(t < ta, 0.5 * a * t**2,
                 np.where(t < ta + tc, 0.5 * a * ta**2 + v * (t - ta),
                          np.where(t < 2 * ta + tc, 1 - 0.5 * a * (2 * ta + tc - t) ** 2, 1.0)))
    q = q0 + s[:, None] * dq
    d = DoubleSma(T, 0.02).derivatives(q, order=4)  # (5, N, 2), at t_k − 2T

    class Table:
        period = T

        def sample(self, tk):
            k = min(int(round(tk / T)), t.size - 1)
            return ReferenceSample(tk, d[0, k], d[1, k], d[2, k], (d[3, k], d[4, k]))

    def truth(k):  # the reference the table holds at tick k is the filter output at t_k − 2T
        return d[0, k]

    plant = ElasticPlant(planar2, friction=False)
    x0 = plant.static_equilibrium(q0)[0]
    errs = {}
    for mode in (Feedforward.ELASTIC, Feedforward.RIGID):
        ctrl = CascadedPD(planar2, CascadedPDGains.by_bandwidth(planar2, q0), feedforward=mode, friction=False)
        res = Simulator(plant, ctrl, Table()).run(1.5, x0)
        assert res.reason is StopReason.COMPLETED
        ks = np.arange(0, res.log.t.size, 5)  # trajectory ticks
        errs[mode] = np.abs(np.stack([truth(int(round(res.log.t[i] / T))) for i in ks]) - res.log.q_r[ks]).max()
    assert errs[Feedforward.ELASTIC] < 2e-5 and errs[Feedforward.ELASTIC] < errs[Feedforward.RIGID] / 200


def _damped(robot, damping):
    return robot.with_drive(damping=damping)


def test_damped_feedforward_is_the_inverse_of_the_damped_elastic_model(planar2):
    """With joint damping, K δ + D δ̇ = τ^d: for any deflection state δ the motor reference and u_ff
    plugged into the damped plant (3.1) return exactly the reference's accelerations."""
    rng = np.random.default_rng(5)
    damped = _damped(planar2, [200.0, 50.0])
    plant = ElasticPlant(damped, friction=True)
    ff = ElasticFeedforward(damped)
    assert ff.damped
    for _ in range(3):
        q, qd, qdd, q3, q4 = _random_state(damped, rng)
        delta = rng.uniform(-1e-3, 1e-3, 2)
        ref = ff.motor_reference(q, qd, qdd, q3, q4, delta=delta)
        np.testing.assert_allclose(ref.q_m, damped.drive.gear_ratio * (q + delta), rtol=1e-14)
        xdot = plant.derivatives(np.concatenate([q, qd, ref.q_m, ref.qd_m]), ref.u_ff)
        np.testing.assert_allclose(xdot[2:4], qdd, rtol=1e-9, atol=1e-9)  # (3.1a) with K and D
        np.testing.assert_allclose(xdot[6:], ref.qdd_m, rtol=1e-9, atol=1e-6)  # (3.1b)
    with pytest.raises(SimulationError, match="deflection state"):
        ff.motor_reference(q, qd, qdd, q3, q4)


def test_damped_feedforward_exact_on_the_damped_plant(planar2_vertical):
    """planar2 with D = [200, 50] N·m·s/rad (K/D = 815, 1055 1/s): Controller 5 on the damped model,
    exact plant without friction, reference and servo at 0.4 ms: the residual link error vanishes as
    without damping (measured 0.14 µrad; undamped planar2 0.37 µrad), while the undamped (4.29) — what
    the feedforward did before it modelled D — leaves 44 µrad on the damped plant; the deflection state
    follows K δ + D δ̇ = τ^d in time."""
    planar2 = planar2_vertical  # gravity is part of the point (the measured figures are on the vertical arm)
    damped = _damped(planar2, [200.0, 50.0])
    q0 = np.array(planar2.configuration("start"))
    prof = SmoothTVP(sd_max=1.2, sdd_max=5.0, t1=0.03, t2=0.03)
    fn = joint_line_reference(q0, [1.0, -0.8], prof)
    plant = ElasticPlant(damped, friction=False)
    x0 = plant.static_equilibrium(q0)[0]
    errs = {}
    for name, model in (("damped model", damped), ("undamped model", planar2)):
        ctrl = CascadedPD(damped, CascadedPDGains.by_bandwidth(planar2, q0), feedforward=Feedforward.ELASTIC,
                          friction=False, model=model)
        res = Simulator(plant, ctrl, FunctionReference(fn, period=4e-4)).run(prof.duration + 0.4, x0)
        assert res.reason is StopReason.COMPLETED
        errs[name] = np.abs(np.stack([fn(t)[0] for t in res.log.t]) - res.log.q_r).max()
    assert errs["damped model"] < 2e-6
    assert errs["undamped model"] > 100 * errs["damped model"]
    # the state: δ from the feedforward vs the deflection ODE integrated independently (scipy)
    from scipy.integrate import solve_ivp

    from pitom.control.base import ReferenceSample

    ff = ElasticFeedforward(damped)
    k, D = damped.drive.stiffness, damped.drive.damping
    ts = np.arange(0.0, 0.3, 4e-4)
    deltas = []
    for t in ts:
        out = fn(t)
        deltas.append(ff.at(ReferenceSample(t, *out[:3], out[3:])).q_m / damped.drive.gear_ratio - out[0])
    sol = solve_ivp(lambda t, x: (damped.link_torque(*fn(t)[:3]) - k * x) / D, (0.0, ts[-1]),
                    damped.link_torque(*fn(0.0)[:3]) / k, t_eval=ts, rtol=1e-10, atol=1e-13)
    # the feedforward integrates τ^d along the held samples' Taylor polynomials (the servo's view),
    # which miss the double SMA's steps of q⁽⁴⁾: measured 7.4e-9 rad off, of δ ≈ 1.7e-3 rad (RK4
    # steps ten times finer change it by 1e-10)
    np.testing.assert_allclose(np.array(deltas), sol.y.T, atol=2e-8)
    assert np.abs(sol.y).max() > 1e-3
    with pytest.raises(SimulationError, match="backwards"):
        out = fn(0.1)
        ff.at(ReferenceSample(0.1, *out[:3], out[3:]))
    ff.reset()
    ff.at(ReferenceSample(0.1, *out[:3], out[3:]))


def test_joint_damping_in_the_model_is_refused_by_the_link_state_controllers(planar2):
    """The error model (6.1) and the observer's innovation have no joint damping: the link-state
    controllers and LinkObserver built on a damped model raise ControlDesignError naming the joint
    instead of silently ignoring D (planar2 with D = [200, 50] N·m·s/rad). The elastic feedforward
    models D (tests above); the rigid (3.6) has no spring; an undamped model on a damped plant runs."""
    from pitom.control import (CompositeGains, CompositeSPC, FSPC, FullStateFeedback, FullStateGains,
                               LinkObserver, SPCGains)
    from pitom.errors import ControlDesignError

    damped = _damped(planar2, [200.0, 50.0])
    q0 = np.array(planar2.configuration("start"))
    g = CascadedPDGains.by_bandwidth(planar2, q0)
    builders = [
        lambda: FSPC(damped, SPCGains.design(5.0)),
        lambda: FSPC(planar2, SPCGains.design(5.0), model=damped),
        lambda: FullStateFeedback(damped, FullStateGains.by_bandwidth(planar2, q0, 5.0)),
        lambda: CompositeSPC(damped, CompositeGains.design(planar2, q0, 10.0)),
        lambda: LinkObserver(damped),
    ]
    for build in builders:
        with pytest.raises(ControlDesignError, match="damping 200 .* joint 1"):
            build()
    CascadedPD(damped, g, feedforward=Feedforward.RIGID)
    CascadedPD(damped, g, feedforward=Feedforward.ELASTIC)
    FSPC(damped, SPCGains.design(5.0), model=planar2)  # model error, not a design error
