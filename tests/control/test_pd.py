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
