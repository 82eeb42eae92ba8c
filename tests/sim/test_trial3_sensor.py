"""User trial 3, F8: the Simulator took a sensor of another joint count than the plant's (a 3-joint encoder read a
2-dof state's q_m from the wrong entries and the run stopped on a following error that did not exist; a 1-joint
encoder's stop blamed the controller), and MotorEncoder took a dof of any type, True as counts_per_rev and infinite
noise. Each is a SimulationError at construction now."""

import math

import numpy as np
import pytest

import pitom
from pitom.control import CascadedPD, CascadedPDGains, HoldReference
from pitom.errors import SimulationError
from pitom.sim import ElasticPlant, MotorEncoder, Simulator, StopReason, VelocityEstimate


@pytest.fixture(scope="module")
def setup():
    r = pitom.load_robot("planar2-vertical")
    q = np.array([0.3, -0.5])
    plant = ElasticPlant(r)
    x0, _ = plant.static_equilibrium(q)
    return r, q, plant, x0


@pytest.mark.parametrize("dof", [1, 3])
def test_a_sensor_of_another_joint_count_is_refused_at_construction(setup, dof):
    r, q, plant, _ = setup
    ctl = CascadedPD(r, CascadedPDGains.by_bandwidth(r, q))
    with pytest.raises(SimulationError, match=rf"sensor MotorEncoder measures {dof} joints but the plant has 2 "
                                              r"\(planar2-vertical\); build it as MotorEncoder\(2, ...\)"):
        Simulator(plant, ctl, HoldReference(q), sensor=MotorEncoder(dof))


def test_a_sensor_without_a_joint_count_is_refused(setup):
    r, q, plant, _ = setup

    class NoDof:
        def measure(self, t, x):  # pragma: no cover - never reached
            raise AssertionError

    with pytest.raises(SimulationError, match=r"sensor NoDof measures None joints but the plant has 2"):
        Simulator(plant, CascadedPD(r, CascadedPDGains.by_bandwidth(r, q)), HoldReference(q), sensor=NoDof())


def test_the_matching_encoder_holds_the_robot_at_rest_on_target(setup):
    """The run the trial's 3-joint encoder spoilt (stopped at t = 0 on a 0.5 rad "following error"): with the plant's
    joint count it completes, the PD (no gravity feedforward) letting the arm sag by about 1 mrad in 50 ms."""
    r, q, plant, x0 = setup
    ctl = CascadedPD(r, CascadedPDGains.by_bandwidth(r, q))
    res = Simulator(plant, ctl, HoldReference(q), sensor=MotorEncoder(2)).run(0.05, x0)
    assert res.reason is StopReason.COMPLETED
    assert np.abs(res.log.q_r - q).max() < 1e-2


@pytest.mark.parametrize(
    "kw, says",
    [(dict(dof=True), r"dof must be a positive integer \(the number of joints\), got bool True"),
     (dict(dof=2.0), r"dof must be a positive integer .*got float 2.0"),
     (dict(dof=0), r"dof must be a positive integer .*got int 0"),
     (dict(dof="2"), r"dof must be a positive integer .*got str '2'"),
     (dict(counts_per_rev=True), r"counts_per_rev must be a real number, got bool True"),
     (dict(counts_per_rev=np.True_), r"counts_per_rev must be a real number, got bool"),
     (dict(counts_per_rev=0), r"counts_per_rev must be a positive integer \[counts/rev\] or None, got 0"),
     (dict(counts_per_rev=4096.5), r"counts_per_rev must be a positive integer .*got 4096.5"),
     (dict(counts_per_rev=math.inf), r"counts_per_rev must be a positive integer .*got inf"),
     (dict(counts_per_rev="4096"), r"counts_per_rev must be a real number, got str"),
     (dict(position_noise=math.inf), r"position_noise must be a finite standard deviation >= 0, got inf"),
     (dict(velocity_noise=math.nan), r"velocity_noise must be a finite standard deviation >= 0, got nan"),
     (dict(position_noise=-1e-3), r"position_noise must be a finite standard deviation >= 0"),
     (dict(velocity_noise=True), r"velocity_noise must be a real number, got bool True"),
     (dict(position_noise=1e-3j), r"position_noise must be a real number, got complex"),
     (dict(velocity="diff"), r"velocity must be a VelocityEstimate \('truth', 'difference'\), got 'diff'"),
     (dict(seed=True), r"seed must be an integer seed of numpy's generator, got True"),
     (dict(seed=-1), r"seed -1 is not a seed of numpy's generator"),
     (dict(seed="a"), r"seed 'a' is not a seed of numpy's generator")],
)
def test_bad_encoder_parameters_are_typed_errors(kw, says):
    """True was 1 count/rev (resolution 2π rad), inf noise stopped the run at t = 0 on "following error inf rad";
    a bad velocity or seed raised numpy's ValueError / TypeError."""
    kw = {"dof": 2, **kw}
    dof = kw.pop("dof")
    with pytest.raises(SimulationError, match=rf"MotorEncoder {says}"):
        MotorEncoder(dof, **kw)


def test_good_encoder_parameters_are_kept():
    e = MotorEncoder(np.int64(2), counts_per_rev=4096.0, position_noise=np.float32(1e-4), velocity="difference",
                     seed=np.int64(3))
    assert isinstance(e.dof, int) and e.dof == 2 and e.resolution == 2 * np.pi / 4096
    assert e.position_noise == pytest.approx(1e-4) and e.velocity is VelocityEstimate.DIFFERENCE
    assert MotorEncoder(2, counts_per_rev=np.int32(8)).resolution == 2 * np.pi / 8
    assert MotorEncoder(2).ideal


@pytest.mark.parametrize("kw", [{"counts_per_rev": 10 ** 400}, {"position_noise": 10 ** 400}])
def test_an_int_beyond_a_float_is_a_typed_error(kw):
    """(float() of 10 ** 400 raised an untyped OverflowError inside the check: it now uses pitom.errors.is_real.)"""
    with pytest.raises(SimulationError, match="must be a real number, got int an integer of 401 digits"):
        MotorEncoder(2, **kw)
