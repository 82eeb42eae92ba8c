"""The cascaded PD's servo-rate polynomial form equals (3.6)+(3.9) written out."""

import numpy as np
import pytest

import pitom
from pitom.control import CascadedPD, CascadedPDGains, Feedforward, ReferenceSample
from pitom.sim import Measurement


@pytest.mark.parametrize("ff", [Feedforward.NONE, Feedforward.RIGID])
@pytest.mark.parametrize("interpolate", [True, False])
def test_polynomial_form_equals_the_written_out_law(ff, interpolate):
    robot = pitom.load_robot("puma560")
    q0 = robot.configuration("qn")
    gains = CascadedPDGains.by_bandwidth(robot, q0)
    ctrl = CascadedPD(robot, gains, feedforward=ff, interpolate=interpolate)
    rng = np.random.default_rng(12)
    r = robot.drive.gear_ratio
    for _ in range(10):
        t_s = rng.uniform(0, 1)
        ref = ReferenceSample(t_s, q0 + rng.normal(0, 0.1, 6), rng.normal(0, 1, 6), rng.normal(0, 5, 6))
        for tau in (0.0, 4e-4, 1.2e-3):
            q_m = r * ref.q + rng.normal(0, 0.01, 6)
            qd_m = r * ref.qd + rng.normal(0, 0.1, 6)
            m = Measurement(t_s + tau, q_m, qd_m, None, None)
            T = tau if interpolate else 0.0
            q_d = ref.q + T * ref.qd + 0.5 * T**2 * ref.qdd
            qd_d = ref.qd + T * ref.qdd
            u = gains.kv * (gains.kp * (r * q_d - q_m) + (r * qd_d - qd_m))
            if ff is Feedforward.RIGID:
                u = u + robot.inverse_dynamics(ref.q, ref.qd, ref.qdd) / r
            np.testing.assert_allclose(ctrl.command(t_s + tau, m, ref), u, rtol=1e-12, atol=1e-12)


def test_integral_path_still_integrates():
    robot = pitom.load_robot("planar2")
    q0 = robot.configuration("home")
    g = CascadedPDGains.by_bandwidth(robot, q0, integral_bandwidth=5.0)
    ctrl = CascadedPD(robot, g, feedforward=False)
    ref = ReferenceSample(0.0, q0, np.zeros(2), np.zeros(2))
    m = Measurement(0.0, robot.drive.gear_ratio * q0 - 0.01, np.zeros(2), None, None)
    u1 = ctrl.command(0.0, m, ref)
    u2 = ctrl.command(4e-4, m, ref)
    assert np.all(u1 > 0) and np.all(u2 > u1)  # the integral of a constant error grows
