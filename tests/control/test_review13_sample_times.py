"""review13: TrajectoryReference.sample refuses every non-real time that Trajectory.at_time refuses (task lead's
typed errors): a string that float() would parse ("0.1") and a bool (float(True) = 1.0) were taken as times."""

import numpy as np
import pytest

import pitom
from pitom.control import TrajectoryReference
from pitom.errors import MotionError, SimulationError
from pitom.motion import MoveJ, plan_motion


@pytest.fixture(scope="module")
def traj():
    r = pitom.load_robot("planar2")
    q0 = np.array(r.configurations["start"])
    return plan_motion(r, q0, [MoveJ(q0 + [0.6, -0.4], 1.0)])


@pytest.mark.parametrize("bad", ["0.1", b"0.1", np.str_("0.1"), True, False, np.bool_(True)])
def test_sample_refuses_what_at_time_refuses(traj, bad):
    with pytest.raises(MotionError, match="Trajectory.at_time"):
        traj.at_time(bad)
    with pytest.raises(SimulationError, match="TrajectoryReference.sample: t must be a real number"):
        TrajectoryReference(traj).sample(bad)


def test_sample_still_takes_real_times(traj):
    ref = TrajectoryReference(traj)
    for t in (0, 0.1, np.float64(0.1), np.int64(0), np.float32(0.25)):
        assert ref.sample(t).t == float(t)
