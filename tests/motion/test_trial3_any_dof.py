"""Joint moves plan on any robot (user trial 3, F10: plan_motion and the Executor refused every program, MoveJ only
too, on a robot that is neither a 6-axis arm nor a planar 2R arm, at their start: "Cartesian poses need a 6-DOF arm
… use joint-space segments"). A pose target on such a robot is a MotionError naming the move."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.errors import MotionError

ONE = """[robot]
name = "one"
gravity = [0.0, -9.81, 0.0]
[kinematics]
type = "dh"
d = [0.0]
a = [0.5]
alpha = [0.0]
[links]
mass = [5.0]
com = [[-0.25, 0.0, 0.0]]
inertia = [[0.1, 0.1, 0.1, 0.0, 0.0, 0.0]]
[drive]
gear_ratio = [100.0]
motor_inertia = [1e-4]
stiffness = [2e4]
motor_torque_max = [1.0]
motor_speed_max = [300.0]
[limits]
q_min = [-3.0]
q_max = [3.0]
[configurations]
home = [0.0]
"""


@pytest.fixture(scope="module")
def one(tmp_path_factory):
    f = tmp_path_factory.mktemp("one") / "one.toml"
    f.write_text(ONE)
    return pitom.load_robot(f)


def test_joint_moves_with_a_zone_plan_on_a_one_axis_robot(one):
    tr = pitom.plan_motion(one, [0.0], [pitom.MoveJ([1.0], zone=0.05), pitom.MoveJ([-0.5])])
    assert [s.kind for s in tr.segments] == ["joint", "blend", "joint"]
    q, qd, _ = tr.at_time(np.linspace(0.0, tr.duration, 2001))
    assert q[0, 0] == 0.0 and abs(q[-1, 0] + 0.5) < 1e-12 and abs(qd[-1, 0]) < 1e-12
    assert np.abs(qd).max() <= one.limits.qd_max[0] * (1 + 1e-9)
    assert q.max() > 0.9  # it went through the first target's zone, not straight to the second


def test_the_executor_runs_joint_moves_on_a_one_axis_robot(one):
    ex = pitom.Executor(one, [0.0])
    ex.submit(pitom.MoveJ([1.0]))
    n = 0
    while not ex.done and n < 10_000:
        ex.step()
        n += 1
    assert ex.done and abs(ex.q_now()[0] - 1.0) < 1e-12


def test_a_pose_target_on_a_robot_without_ik_names_the_move(one):
    with pytest.raises(MotionError, match=r"^move 1.*Cartesian poses need a 6-DOF arm or a planar 2R arm"):
        pitom.plan_motion(one, [0.0], [pitom.MoveJ([1.0]), pitom.MoveL(np.eye(4), 0.1)])
