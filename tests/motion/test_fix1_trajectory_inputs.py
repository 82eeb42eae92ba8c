"""fix1 (a user trial of the public API): a frozen Trajectory (D2), typed errors of Trajectory.tcp and MoveJ (D3)."""

import copy
import pickle
import warnings

import numpy as np
import pytest

import pitom
from pitom.errors import FrozenResultError, MotionError
from pitom.motion import MoveJ, MoveL, plan_motion


@pytest.fixture(scope="module")
def traj():
    p2 = pitom.load_robot("planar2")
    q0 = p2.configurations["start"]
    return plan_motion(p2, q0, [MoveJ(q0 + [0.3, -0.2], 0.8), MoveJ(q0, 0.5)])


@pytest.mark.parametrize("field", ["duration", "segments", "events", "waypoints", "zones", "first_move", "t_kept",
                                   "robot", "_t0", "_q_end", "new_field"])
def test_trajectory_is_frozen(traj, field):
    """D2: `tr.duration = 0.0` made at_time return rest, `tr.segments = ()` was accepted; every assignment and
    deletion now raises FrozenResultError (MotionError before issue 11's leftovers) and leaves the trajectory as it was."""
    before = traj.at_time(np.linspace(0.0, traj.duration, 17))
    with pytest.raises(FrozenResultError, match=f"frozen .'{field}'"):
        setattr(traj, field, 0.0)
    if field in traj.__dict__:
        with pytest.raises(FrozenResultError, match="frozen"):
            delattr(traj, field)
    after = traj.at_time(np.linspace(0.0, traj.duration, 17))
    for a, b in zip(before, after):
        assert np.array_equal(a, b)


def test_trajectory_arrays_are_read_only(traj):
    for arr in (traj.waypoints, traj.zones):
        with pytest.raises(ValueError):
            arr[0] = 1.0
    q, _, _ = traj.at_time(traj.duration + 1.0)
    q[0] = 99.0  # at_time hands out copies: the trajectory's end pose is unchanged
    assert traj.at_time(traj.duration + 1.0)[0][0] != 99.0


def test_frozen_trajectory_pickles_and_copies_with_the_same_samples(traj):
    t = np.linspace(0.0, traj.duration + 0.1, 41)
    for other in (pickle.loads(pickle.dumps(traj)), copy.copy(traj), copy.deepcopy(traj)):
        for a, b in zip(traj.at_time(t), other.at_time(t)):
            assert np.array_equal(a, b)
        assert other.at_time(0.3)[1].tolist() == traj.at_time(0.3)[1].tolist()
        with pytest.raises(FrozenResultError, match="frozen"):
            other.duration = 0.0


@pytest.mark.parametrize("t", ["a", "0.1", True, [True], 1j, None, b"0.1", [[0.1]], object()])
def test_tcp_refuses_non_times_as_at_time(traj, t):
    """D3: tr.tcp("a") raised ValueError from a float cast made before at_time's check (and "0.1", True passed)."""
    with pytest.raises(MotionError, match="Trajectory.at_time"):
        traj.tcp(t)


def test_tcp_of_times(traj):
    robot = traj.robot
    for t in (0.1, np.float64(0.1), np.array(0.1), [0.1]):
        np.testing.assert_array_equal(traj.tcp(t), robot.fk(traj.at_time(np.array([0.1]))[0])[:, :3, 3])
    ts = np.array([0.0, 0.05, traj.duration + 1.0])
    assert traj.tcp(ts).shape == (3, 3) and traj.tcp(1).shape == (1, 3)


@pytest.mark.parametrize("target", [np.array([1j, 0.0]), [1j, 0.0], np.array([1.0 + 0j, 0.0])])
def test_complex_target_refused_without_a_warning(target):
    """D3: MoveJ(np.array([1j, 0])) raised its MotionError after a ComplexWarning from the float cast."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(MotionError, match="real numbers, got dtype complex"):
            MoveJ(target)
        with pytest.raises(MotionError, match="real numbers, got dtype complex"):
            MoveL(np.array([0.1, 0.2, 1j]), 0.1)
