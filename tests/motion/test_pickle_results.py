"""A result can be saved and sent to another process: a Robot, a Trajectory of plan_motion and a running Executor
pickle and come back with the same samples (review 17: Robot.configurations, a mappingproxy, made all three refuse)."""
import pickle

import numpy as np
import pytest

import pitom
from pitom.errors import RobotModelError
from pitom.motion import Executor, MoveJ, MoveL, plan_motion


def _bytes(traj_or_ex, times):
    return np.concatenate([np.concatenate(traj_or_ex.at_time(t)) for t in times]).tobytes()


@pytest.mark.parametrize("name", ["planar2", "puma560"])
def test_robot_pickles_to_the_same_model(name):
    r = pitom.load_robot(name)
    r2 = pickle.loads(pickle.dumps(r))
    rng = np.random.default_rng(5)
    q, qd, qdd = (rng.uniform(-1, 1, r.dof) for _ in range(3))
    assert np.array_equal(r.fk(q), r2.fk(q))
    assert np.array_equal(r.inverse_dynamics(q, qd, qdd), r2.inverse_dynamics(q, qd, qdd))
    assert r2.name == r.name and r2.dof == r.dof and r2.kernel_backend == r.kernel_backend
    assert set(r2.configurations) == set(r.configurations)
    assert all(np.array_equal(r2.configurations[k], r.configurations[k]) for k in r.configurations)
    with pytest.raises(RobotModelError):  # immutable again
        r2.name = "other"
    with pytest.raises(TypeError):
        r2.configurations["x"] = np.zeros(r.dof)
    assert r2._data is not r._data


def test_trajectory_and_executor_pickle_with_the_same_samples():
    r = pitom.load_robot("puma560")
    q0 = np.array(r.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])
    p0 = r.fk(q0)
    moves = [MoveL(p0 @ _shift(0.08, 0.0, 0.0), 0.5, 0.02), MoveL(p0 @ _shift(0.08, 0.06, 0.0), 0.5, 0.02),
             MoveJ(q0, 0.5, 0.0)]
    traj = plan_motion(r, q0, moves)
    times = np.linspace(0.0, traj.duration + 0.1, 97).tolist()
    back = pickle.loads(pickle.dumps(traj))
    assert back.duration == traj.duration and len(back.segments) == len(traj.segments)
    assert _bytes(back, times) == _bytes(traj, times)
    ex = Executor(r, q0, history=0.5)
    ex.submit(moves[0])
    for _ in range(20):
        ex.step()
    ex2 = pickle.loads(pickle.dumps(ex))
    for m in moves[1:]:
        ex.submit(m)
        ex2.submit(m)
        a = [np.concatenate(ex.step()) for _ in range(30)]
        b = [np.concatenate(ex2.step()) for _ in range(30)]
        assert np.array(a).tobytes() == np.array(b).tobytes()


def _shift(x, y, z):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T
