"""The link-state observer: convergence from a wrong initial state during motion, its error
polynomial, and the truth source."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.control import CascadedPD, CascadedPDGains
from pitom.control.base import FunctionReference
from pitom.control.observer import LinkObserver, TrueLinkStates
from pitom.control.pd import Feedforward
from pitom.errors import ControlDesignError, SimulationError
from pitom.robot.modes import locked_motor_modes
from pitom.sim import ElasticPlant, Simulator, StopReason
from pitom.studies.spc import SmoothTVP, joint_line_reference

from control_support import match_roots, without_gravity


class _Watched(CascadedPD):
    """Controller 5 driving the robot, with a passive observer fed as a link-state controller would."""

    def __init__(self, robot, q0, observer):
        super().__init__(robot, CascadedPDGains.by_bandwidth(robot, q0), feedforward=Feedforward.ELASTIC)
        self.observer = observer
        self.record = []

    def reset(self, t0, m):
        super().reset(t0, m)
        self.observer.reset(t0, m)

    def command(self, t, m, ref):
        self.observer.update(t, m)
        q, p = self.observer.estimate(t, m)
        self.record.append((t, q - m.q_r, p - m.qd_r))
        u = super().command(t, m, ref)
        self.observer.applied(t, u)
        return u


def test_observer_converges_during_motion_puma560(puma560):
    """From a 10 mrad, zero-speed wrong start, while all six joints move 0.4 rad (0.96 s double-SMA
    TVP), the 500 Hz observer's position error falls by almost three orders of magnitude within 0.3 s;
    after the stop a stuck motor leaves its link unobserved."""
    q0 = np.array(puma560.configuration("qn"))
    prof = SmoothTVP(sd_max=1.5, sdd_max=6.0, t1=0.02, t2=0.02)
    fn = joint_line_reference(q0, np.full(6, 0.4), prof)
    plant = ElasticPlant(puma560)
    x0 = plant.static_equilibrium(q0)[0]
    obs = LinkObserver(puma560, bandwidth=40.0, initial=(q0 + 0.01, np.zeros(6)))
    ctrl = _Watched(puma560, q0, obs)
    res = Simulator(plant, ctrl, FunctionReference(fn)).run(prof.duration + 0.5, x0)
    assert res.reason is StopReason.COMPLETED
    t = np.array([r[0] for r in ctrl.record])
    eq = np.array([np.abs(r[1]).max() for r in ctrl.record])
    ep = np.array([np.abs(r[2]).max() for r in ctrl.record])
    assert eq[0] == pytest.approx(0.01, rel=1e-6)
    moving = (t > 0.3) & (t < prof.duration - 0.05)
    assert eq[moving].max() < 1e-5 * 1.5  # ≤ 15 µrad, from 10 mrad
    # rad/s; transient peak ≈ 3.8 rad/s. Measured 8.1e-3 (4.0e-3 on the SIGN-law plant): under
    # Karnopp's friction the wrist motors stick at the start and break away at once, which rings
    # the undamped wrist modes (link acceleration p2p on joints 4/6 7.2/10.4 vs 2.8/3.5 rad/s² under
    # SIGN, whose chattering damped them), and the 'hold' extrapolation between observer ticks
    # lags a vibrating link
    assert ep[moving].max() < 1.2e-2 and ep[moving].max() < 3e-3 * ep.max()
    # after the stop: with Karnopp's friction in plant and observer (docs/control.md) a stuck motor
    # carries no information about its link (friction absorbs the spring torque, the innovation is
    # zero) and the estimate keeps the error it had when the motor stuck — measured 22 mrad on
    # puma560's soft joint 6 (k = 5.7 N·m/rad), joints 4/5 1.8/2.5 mrad, the arm ≤ 0.8 mrad; the SIGN
    # law's switching at a near-zero ω_m made it 100 mrad (12/19 mrad on joints 4/5)
    e_after = np.stack([np.abs(r[1]) for r in ctrl.record])[t > prof.duration]
    assert e_after[:, 5].max() < 0.05 and e_after[:, 3:5].max() < 8e-3 and e_after[:, :3].max() < 3e-3


def test_observer_error_polynomial(heavy6):
    """Linear error dynamics: each locked-motor mode ω_i has s² + h_1 s + (ω_i² + h_2); the decay rate
    is ζ_o ω_o for every mode (h_1 = 2ζ_o ω_o). Checked on the observer itself: the Jacobian of
    LinkObserver's right-hand side ξ̇(ξ; q_m, ω_m, u) with respect to ξ (= ∂x̂̇/∂x̂ at fixed motor
    inputs, the estimation-error matrix) by central differences at rest at 'outstretched' (gravity
    off: the claim drops ∂G/∂q; friction off) has exactly those 2n roots (measured 4e-10 relative)."""
    obs = LinkObserver(heavy6, bandwidth=30.0, damping=0.7)
    w = 2 * np.pi * 30.0
    assert obs.h1 == pytest.approx(2 * 0.7 * w) and obs.h2 == pytest.approx(w * w)
    q0 = np.array(heavy6.configuration("outstretched"))
    modes = 2 * np.pi * locked_motor_modes(heavy6, q0).frequencies
    for wi in modes:
        roots = np.roots([1.0, obs.h1, wi * wi + obs.h2])
        assert roots.real.max() == pytest.approx(-0.7 * w, rel=1e-9)

    robot = without_gravity(heavy6)
    obs = LinkObserver(robot, bandwidth=30.0, damping=0.7, friction=False)
    n = robot.dof
    q_m, w_m, u = robot.drive.gear_ratio * q0, np.zeros(n), np.zeros(n)

    def rhs(z):
        a, b = obs._rhs(z[:n], z[n:], q_m, w_m, u)
        return np.concatenate([a, b])

    z0 = np.concatenate([q0 - obs.H1 * w_m, -obs.H2 * w_m])
    np.testing.assert_allclose(rhs(z0), 0.0, atol=1e-9)  # the rest state is the observer's equilibrium
    steps = np.concatenate([np.full(n, 1e-7), np.full(n, 1e-5)])
    A = np.column_stack([(rhs(z0 + h * e) - rhs(z0 - h * e)) / (2 * h) for h, e in zip(steps, np.eye(2 * n))])
    claimed = np.concatenate([np.roots([1.0, obs.h1, wi * wi + obs.h2]) for wi in modes])
    assert match_roots(np.linalg.eigvals(A), claimed, 1) < 1e-6
    # and the observer is not trivially placing them: a wrong injection gain moves the roots
    obs.H1 = obs.H1 * 1.2
    A2 = np.column_stack([(rhs(z0 + h * e) - rhs(z0 - h * e)) / (2 * h) for h, e in zip(steps, np.eye(2 * n))])
    assert match_roots(np.linalg.eigvals(A2), claimed, 1) > 1e-2


def test_observer_rejects_bad_settings_and_use_before_reset(planar2):
    for kw in ({"bandwidth": 0.0}, {"damping": -1.0}, {"period": 0.0}, {"between_ticks": "linear"}):
        with pytest.raises(ControlDesignError):
            LinkObserver(planar2, **kw)
    with pytest.raises(SimulationError, match="before reset"):
        LinkObserver(planar2).update(0.0, None)


def test_true_link_states_need_truth():
    class M:
        q_m = qd_m = np.zeros(1)
        q_r = qd_r = None

    with pytest.raises(SimulationError, match="link truth"):
        TrueLinkStates().reset(0.0, M())


def test_between_ticks_motor_moves_the_link_with_the_motor(planar2):
    class M:
        def __init__(self, q_m, qd_m):
            self.q_m, self.qd_m = np.asarray(q_m, float), np.asarray(qd_m, float)

    r = planar2.drive.gear_ratio
    obs = LinkObserver(planar2, between_ticks="motor")
    obs.reset(0.0, M([1.0, 2.0], [0.0, 0.0]))
    q0, p0 = obs.estimate(0.0, M([1.0, 2.0], [0.0, 0.0]))
    q1, p1 = obs.estimate(4e-4, M([1.5, 1.0], [3.0, -2.0]))
    np.testing.assert_allclose(q1 - q0, np.array([0.5, -1.0]) / r, rtol=1e-12)
    np.testing.assert_allclose(p1 - p0, np.array([3.0, -2.0]) / r, rtol=1e-12)


def test_observer_integrates_the_saturated_torque(planar2):
    """A command beyond ±motor_torque_max reaches the motor saturated (the drive, the simulator):
    the observer must integrate that torque, not the command. Motors driven at 4× their peak torque
    (opposite signs) for 40 ms from rest, plant stepped with the clipped torque: the observer's link
    error stays at the level of the same run commanded exactly at the limit (measured: 65 µrad,
    identical), while integrating the raw command put it 15.6 mrad off (measured before the fix)."""
    from pitom.sim.sensors import Measurement

    q0 = np.array(planar2.configuration("home"))
    plant = ElasticPlant(planar2)
    u_max = planar2.drive.motor_torque_max
    T = 4e-4

    def run(gain):
        x = plant.static_equilibrium(q0)[0].copy()
        n = 2
        obs = LinkObserver(planar2, bandwidth=40.0)
        meas = lambda t, x: Measurement(t, x[2 * n:3 * n].copy(), x[3 * n:].copy(), x[:n].copy(), x[n:2 * n].copy())
        obs.reset(0.0, meas(0.0, x))
        worst = 0.0
        for k in range(100):
            t = k * T
            m = meas(t, x)
            obs.update(t, m)
            q_hat, _ = obs.estimate(t, m)
            worst = max(worst, np.abs(q_hat - m.q_r).max())
            u_cmd = gain * u_max * np.array([1.0, -1.0])
            obs.applied(t, u_cmd)
            x = plant.step(x, np.clip(u_cmd, -u_max, u_max), T)
        return worst

    at_limit, beyond = run(1.0), run(4.0)
    assert beyond == pytest.approx(at_limit, rel=1e-12, abs=1e-15)
    assert at_limit < 2e-4
