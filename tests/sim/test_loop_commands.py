"""Issue 10, item 3: a controller command that is not a real torque — complex (numpy cast it to real
with a warning and the run went on), strings, booleans, None, objects — stops the run with
NON_FINITE (complex) or raises a SimulationError naming the controller (non-numeric)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import pitom
from pitom.control import HoldReference
from pitom.errors import SimulationError
from pitom.sim import ElasticPlant, Simulator, StopReason


class Returns:
    """Commands 0 N·m until t_bad, then the given object."""

    period = 4e-4

    def __init__(self, bad, t_bad=0.004):
        self.bad, self.t_bad = bad, t_bad

    def reset(self, t0, m):
        pass

    def command(self, t, m, ref):
        return np.zeros(2) if t < self.t_bad - 1e-12 else self.bad


@pytest.fixture(scope="module")
def setup():
    robot = pitom.load_robot("planar2")
    plant = ElasticPlant(robot)
    x0, _ = plant.static_equilibrium(robot.configuration("home"))
    return plant, x0


@pytest.mark.parametrize("bad, joint", [(np.array([0.1 + 0.5j, 0.2]), 1), (np.array([0.1, 0.2 - 1e-9j]), 2),
                                        (np.array([1.0 + 0j, 2.0 + 0j]), 1), ([0.0, 1j], 2)])
def test_a_complex_command_stops_the_run_as_non_finite(setup, bad, joint):
    plant, x0 = setup
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no ComplexWarning: the command is not cast
        res = Simulator(plant, Returns(bad), HoldReference(x0[:2])).run(0.02, x0)
    assert res.reason is StopReason.NON_FINITE and res.joint == joint
    assert "complex motor torque" in res.message and "Returns" in res.message
    assert res.t_end == pytest.approx(0.004, abs=1e-12)  # stopped at the tick it was commanded, before integrating
    assert np.all(np.isfinite(res.log.x)) and res.log.t.size == 11
    assert np.all(np.isnan(res.log.u[-1])) and np.all(res.log.u[:-1] == 0.0)  # the drive never applied it


@pytest.mark.parametrize("bad, what", [(np.array(["a", "b"]), "dtype <U1"), ([None, 0.0], "dtype object"),
                                       (np.array([True, False]), "dtype bool"), ("ab", r"shape \(\)"),
                                       (None, r"shape \(\)"), ([[0.0], [0.0, 1.0]], "not an array"),
                                       (np.zeros(3), r"shape \(3,\)")])
def test_a_non_numeric_command_is_a_typed_error_naming_the_controller(setup, bad, what):
    plant, x0 = setup
    with pytest.raises(SimulationError, match=rf"controller Returns returned a command .*{what}.* t = 0.0040 s"):
        Simulator(plant, Returns(bad), HoldReference(x0[:2])).run(0.02, x0)


def test_integer_and_list_commands_are_still_real_torques(setup):
    plant, x0 = setup
    for good in ([0, 0], np.zeros(2, dtype=np.int32), np.zeros(2, dtype=np.float32), (0.0, 0.0)):
        assert Simulator(plant, Returns(good), HoldReference(x0[:2])).run(0.01, x0).completed
