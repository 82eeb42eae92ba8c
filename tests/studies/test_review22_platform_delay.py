"""PlatformDelay (the spc study's --delay-samples) passes the safety stop the motor setpoint of the command the drive
gets (review22 F10): it did not forward `motor_setpoint`, so the delayed elastic rows were stopped by the springs'
deflection (|q^d − q_m/r|) at t = 0 while the undelayed ones completed."""

import numpy as np

import pitom
from pitom.control import FSPC, CascadedPD, CascadedPDGains, FunctionReference, SPCGains
from pitom.control.pd import Feedforward
from pitom.sim import ElasticPlant, SafetyLimits, Simulator, StopReason
from pitom.studies.spc import PlatformDelay


def _hold(robot, q, ctrl, bound, duration=0.05):
    plant = ElasticPlant(robot)
    z = np.zeros_like(q)
    return Simulator(plant, ctrl, FunctionReference(lambda t: (q, z, z, z, z)),
                     safety=SafetyLimits(following_error=bound)).run(duration, plant.static_equilibrium(q)[0])


def test_a_delayed_elastic_servo_at_rest_is_not_stopped_by_the_springs():
    r = pitom.load_robot("puma560")
    q = np.asarray(r.configuration("home"))
    for k in (0, 1, 3):
        res = _hold(r, q, PlatformDelay(FSPC(r, SPCGains.design(5.0)), k), 1e-3)
        assert res.reason is StopReason.COMPLETED, (k, res.message)


def test_the_setpoint_is_the_delayed_commands_and_none_without_one():
    r = pitom.load_robot("planar2")
    q = np.asarray(r.configuration("home"))
    elastic = CascadedPD(r, CascadedPDGains.by_bandwidth(r, q), feedforward=Feedforward.ELASTIC)
    assert hasattr(PlatformDelay(elastic, 2), "motor_setpoint")

    class Plain:  # a controller with no setpoint: the delayed one has none either (the loop checks the link side)
        period = 4e-4

        def reset(self, t0, m):
            pass

        def command(self, t, m, ref):
            return np.array([t])

    assert not hasattr(PlatformDelay(Plain(), 2), "motor_setpoint")

    class Ramp:  # a controller whose command and setpoint at t are both t
        period = 4e-4

        def reset(self, t0, m):
            self.motor_setpoint = None

        def command(self, t, m, ref):
            self.motor_setpoint = np.array([t])
            return np.array([t])

    d = PlatformDelay(Ramp(), 2)
    d.reset(0.0, None)
    for k in range(6):
        u = d.command(k * 4e-4, None, None)
        assert d.motor_setpoint[0] == u[0]  # the setpoint goes with the command it belongs to
    # a real following error still stops the delayed elastic servo (a 20 mrad step of the reference at 20 ms)
    rr = pitom.load_robot("puma560")
    qh = np.asarray(rr.configuration("home"))
    plant = ElasticPlant(rr)
    z = np.zeros_like(qh)
    step = lambda t: (qh + (0.02 if t >= 0.02 else 0.0), z, z, z, z)  # noqa: E731
    res = Simulator(plant, PlatformDelay(FSPC(rr, SPCGains.design(5.0)), 1), FunctionReference(step),
                    safety=SafetyLimits(following_error=5e-3)).run(0.1, plant.static_equilibrium(qh)[0])
    assert res.reason is not StopReason.COMPLETED and 0.02 <= res.t_end < 0.1
