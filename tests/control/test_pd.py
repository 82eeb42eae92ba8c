"""Cascaded PD (3.9) tuning and the feedforward options of Controller 4/5."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.control import CascadedPD, CascadedPDGains
from pitom.control.pd import Feedforward


def _inner_loop(kv, jm, jr, k, r, f):
    """(3.10): motor velocity per velocity command of the inner loop (re-derived: motor J_m, spring
    k/r² on the motor side, link J_r), T_v = K_v(J_r s² + k)/(J_m J_r s³ + J_r K_v s² + k(J_m + J_r/r²)s + K_v k)."""
    s = 2j * np.pi * f
    return kv * (jr * s**2 + k) / (jm * jr * s**3 + jr * kv * s**2 + k * (jm + jr / r**2) * s + kv * k)


@pytest.mark.parametrize("name, config", [("heavy6", "outstretched"), ("planar2", "home"), ("puma560", "qn")])
def test_inner_loop_gain_bounded_and_rigid_bandwidth(name, config, heavy6, planar2, puma560):
    robot = {"heavy6": heavy6, "planar2": planar2, "puma560": puma560}[name]
    q = robot.configuration(config)
    g = CascadedPDGains.by_bandwidth(robot, q, velocity_bandwidth=100.0)
    d = robot.drive
    jr = np.diag(robot.link_mass_matrix(q))
    f = np.logspace(-1, 3.5, 5000)
    for j in range(robot.dof):
        t = _inner_loop(g.kv[j], d.motor_inertia[j], jr[j], d.stiffness[j], d.gear_ratio[j], f)
        assert np.abs(t).max() <= 1 + 1e-9  # (3.11)
        # rigid limit (k → ∞): T_v → K_v/(J s + K_v), J = J_m + J_r/r², crossover at the asked 100 Hz
        stiff = _inner_loop(g.kv[j], d.motor_inertia[j], jr[j], 1e6 * d.stiffness[j], d.gear_ratio[j], np.array([100.0]))
        assert abs(stiff[0]) == pytest.approx(1 / np.sqrt(2), rel=1e-3)
    # outer loop below the lowest locked-motor mode (rule of thumb after (3.13))
    from pitom.robot.modes import locked_motor_modes

    assert g.kp[0] / (2 * np.pi) < locked_motor_modes(robot, q).frequencies[0]


def test_feedforward_flag_compatibility(planar2):
    g = CascadedPDGains.by_bandwidth(planar2, planar2.configuration("home"))
    assert CascadedPD(planar2, g, feedforward=True).mode is Feedforward.RIGID
    assert CascadedPD(planar2, g, feedforward=False).mode is Feedforward.NONE
    assert CascadedPD(planar2, g, feedforward=Feedforward.ELASTIC).elastic is not None


@pytest.mark.parametrize("interpolate", [True, False])
def test_rigid_feedforward_honours_friction_off(planar2, interpolate):
    """friction=False leaves f_m(r q̇^d) out of the rigid feedforward (3.6), on the servo-rate
    polynomial path too; friction=True is robot.inverse_dynamics / r (5.1)."""
    from pitom.control.base import ReferenceSample
    from pitom.control.feedforward import rigid_motor_reference
    from pitom.sim.sensors import Measurement

    rng = np.random.default_rng(3)
    q, qd, qdd = (rng.uniform(-1, 1, 2) for _ in range(3))
    ref = ReferenceSample(0.0, q, qd, qdd)
    r = planar2.drive.gear_ratio
    g = CascadedPDGains.by_bandwidth(planar2, q)
    on = CascadedPD(planar2, g, feedforward=Feedforward.RIGID, friction=True, interpolate=interpolate)
    off = CascadedPD(planar2, g, feedforward=Feedforward.RIGID, friction=False, interpolate=interpolate)
    np.testing.assert_allclose(on.feedforward_torque(ref), planar2.inverse_dynamics(q, qd, qdd) / r, rtol=1e-12)
    no_fric = (planar2.link_torque(q, qd, qdd) + planar2.drive.reflected_inertia * qdd) / r
    np.testing.assert_allclose(off.feedforward_torque(ref), no_fric, rtol=1e-12)
    for c, fr in ((on, True), (off, False)):
        np.testing.assert_allclose(c.feedforward_torque(ref),
                                   rigid_motor_reference(planar2, q, qd, qdd, friction=fr).u_ff, rtol=1e-12)
    fm = planar2.drive.motor_friction(r * qd)
    assert np.all(np.abs(fm) > 0.1)  # planar2's motors have friction: the test can tell
    m = Measurement(1e-3, r * q + 1e-3, r * qd - 0.1, q, qd)
    for c in (on, off):
        c.reset(0.0, m)
    np.testing.assert_allclose(on.command(1e-3, m, ref) - off.command(1e-3, m, ref), fm, rtol=1e-9)


def test_rigid_feedforward_rejects_a_reference_of_the_wrong_shape(planar2):
    from pitom.control.base import ReferenceSample
    from pitom.errors import SimulationError

    c = CascadedPD(planar2, CascadedPDGains.by_bandwidth(planar2, np.zeros(2)), feedforward=Feedforward.RIGID)
    z = np.zeros(3)
    with pytest.raises(SimulationError, match="t = 0.5 s"):
        c.feedforward_torque(ReferenceSample(0.5, z, z, z))
