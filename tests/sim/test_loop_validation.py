"""The loop's input validation and the saturation timer with a base period below the servo period
(independent review of the foundation, issue 2)."""

import math

import numpy as np
import pytest

import pitom
from pitom.control import FunctionReference, HoldReference
from pitom.errors import SimulationError
from pitom.sim import ElasticPlant, SafetyLimits, Simulator, StopReason


@pytest.fixture(scope="module")
def robot():
    return pitom.load_robot("planar2")


class ConstantTorque:
    """Commands a constant motor torque (beyond the drive's limit when asked)."""

    def __init__(self, u, period=4e-4):
        self.u = np.asarray(u, dtype=float)
        self.period = period

    def reset(self, t0, m):
        pass

    def command(self, t, m, ref):
        return self.u.copy()


@pytest.mark.parametrize("base", [4e-4, 2e-4, 1e-4])
def test_saturation_timer_counts_every_base_tick_of_a_held_command(robot, base):
    """A command beyond u_max held over several base ticks stays saturated on every one of them, so the
    saturation stop fires after saturation_time whatever the base period (it did not below the servo period)."""
    plant = ElasticPlant(robot)
    x0, _ = plant.static_equilibrium(robot.configuration("home"))
    sim = Simulator(plant, ConstantTorque([100.0, 0.0]), HoldReference(x0[:2]), base_period=base,
                    safety=SafetyLimits(following_error=math.inf, saturation_time=0.05, runaway_factor=1e6))
    res = sim.run(0.5, x0)
    assert res.reason is StopReason.TORQUE_SATURATION and res.joint == 1
    assert res.log.saturated[:, 0].all()  # every logged tick, servo or not
    assert res.t_end == pytest.approx(0.05, abs=base + 1e-12)
    np.testing.assert_array_equal(res.log.u[:, 0], robot.drive.motor_torque_max[0])


@pytest.mark.parametrize(
    "kw, what",
    [(dict(following_error=-1.0), "following_error"), (dict(following_error=math.nan), "following_error"),
     (dict(following_error=[[0.1, 0.1]]), "following_error"), (dict(saturation_time=math.nan), "saturation_time"),
     (dict(saturation_time=0.0), "saturation_time"), (dict(runaway_factor=-1.0), "runaway_factor"),
     (dict(runaway_factor=0.5), "runaway_factor")],
)
def test_bad_safety_limits_are_typed_errors(kw, what):
    with pytest.raises(SimulationError, match=what):
        SafetyLimits(**kw)


def test_safety_limits_per_joint_shape_and_disabling(robot):
    plant = ElasticPlant(robot)
    x0, _ = plant.static_equilibrium(robot.configuration("home"))
    with pytest.raises(SimulationError, match=r"shape \(2,\)"):
        Simulator(plant, ConstantTorque([0.0, 0.0]), HoldReference(x0[:2]),
                  safety=SafetyLimits(following_error=[0.1, 0.1, 0.1]))
    # math.inf disables a check (documented), per joint too
    res = Simulator(plant, ConstantTorque([0.0, 0.0]), HoldReference(x0[:2]),
                    safety=SafetyLimits(following_error=[math.inf, 0.25], saturation_time=math.inf)).run(0.01, x0)
    assert res.completed


def test_a_duration_off_the_base_grid_is_rounded_up_and_reported(robot):
    plant = ElasticPlant(robot)
    x0, _ = plant.static_equilibrium(robot.configuration("home"))
    sim = Simulator(plant, ConstantTorque([0.0, 0.0]), HoldReference(x0[:2]))
    res = sim.run(0.0101, x0)  # 25.25 base periods of 0.4 ms -> 26, never fewer than asked
    assert res.completed and res.t_end == pytest.approx(26 * 4e-4) and res.log.t.size == 27
    assert "completed 0.0104 s" in res.message and "rounded up" in res.message
    res = sim.run(1e-5, x0)
    assert res.t_end == pytest.approx(4e-4) and "rounded up" in res.message
    res = sim.run(0.01, x0)  # 25 periods (the float quotient is 24.999999999999996): exact, no note
    assert res.completed and res.t_end == pytest.approx(0.01) and res.log.t.size == 26
    assert res.message == "completed 0.01 s"


def test_a_reference_of_the_wrong_shape_is_a_typed_error(robot):
    plant = ElasticPlant(robot)
    x0, _ = plant.static_equilibrium(robot.configuration("home"))
    one = np.zeros(1)
    ref = FunctionReference(lambda t: (one, one, one), 2e-3)
    with pytest.raises(SimulationError, match=r"reference FunctionReference .* \(2,\) each"):
        Simulator(plant, ConstantTorque([0.0, 0.0]), ref).run(0.01, x0)
