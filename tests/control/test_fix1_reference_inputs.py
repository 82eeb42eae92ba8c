"""fix1 (a user trial of the public API): TrajectoryReference's inputs — typed errors (D3), periods as pitom's other
checks take them: real numbers, numpy's included, bools refused (D4)."""

import numpy as np
import pytest

import pitom
from pitom.control import TrajectoryReference
from pitom.errors import SimulationError
from pitom.motion import MoveJ, plan_motion
from pitom.shaping import DoubleSma


@pytest.fixture(scope="module")
def case():
    r = pitom.load_robot("planar2")
    q0 = np.array(r.configurations["start"])
    return r, plan_motion(r, q0, [MoveJ(q0 + [0.3, -0.2], 0.8)])


def test_a_plan_without_its_path_is_refused(case):
    """D3: a TVPPlan has at_time and duration (it passed the duck-type test) and raised IndexError."""
    _, tr = case
    seg = tr.segments[0]
    with pytest.raises(SimulationError, match="a plan needs its path="):
        TrajectoryReference(seg.plan)
    ref = TrajectoryReference(seg.plan, path=seg.path)  # with its path: the same samples as the trajectory's
    np.testing.assert_allclose(ref.derivs[0], TrajectoryReference(tr).derivs[0], rtol=0, atol=1e-12)


@pytest.mark.parametrize("bad", ["dsma", object(), 0.002, np.float64(0.002)])
def test_a_filter_that_is_not_one_is_refused(case, bad):
    """D3: filter="dsma" or object() raised AttributeError on filter.period."""
    _, tr = case
    with pytest.raises(SimulationError, match="filter must be a pitom.shaping filter"):
        TrajectoryReference(tr, filter=bad)


@pytest.mark.parametrize("bad", [None, "planar2", 2, object()])
def test_start_state_needs_a_robot(case, bad):
    """D3: start_state(None) raised AttributeError on robot.drive."""
    _, tr = case
    with pytest.raises(SimulationError, match="start_state: robot must be a pitom Robot"):
        TrajectoryReference(tr).start_state(bad)


def test_start_state_needs_the_reference_s_joints(case):
    _, tr = case
    with pytest.raises(SimulationError, match="2 joints, puma560 6"):
        TrajectoryReference(tr).start_state(pitom.load_robot("puma560"))


@pytest.mark.parametrize("bad", [True, False, np.True_, "0.002", None, 0.0, -0.002, np.float32("nan"), np.inf, 1j])
def test_periods_refused(case, bad):
    """D4: period=True gave a 1.0 s period (isinstance(True, int))."""
    _, tr = case
    with pytest.raises(SimulationError, match="period must be a finite number > 0"):
        TrajectoryReference(tr, period=bad)


@pytest.mark.parametrize("period", [np.float32(0.002), np.float64(0.002), 0.002, np.int64(1), 1])
def test_numpy_real_periods_accepted(case, period):
    """D4: period=np.float32(0.002) was refused "must be a finite number > 0"; the period is its value as a float."""
    _, tr = case
    ref = TrajectoryReference(tr, period=period)
    assert type(ref.period) is float and ref.period == float(period)
    assert ref.t[1] == ref.period
    k = min(10, ref.t.size - 1)
    for a, b in zip(ref.planned, tr.at_time(np.array([min(k * ref.period, tr.duration)]))):
        np.testing.assert_array_equal(a[k], b[0])


def test_a_numpy_period_with_its_filter(case):
    _, tr = case
    T = np.float64(0.002)
    ref = TrajectoryReference(tr, filter=DoubleSma(0.002, 0.05, 0.03), period=T)
    assert ref.period == 0.002 and ref.derivs.shape[0] == 5
