"""Fixtures of the control tests: a one-joint robot with the thesis' HS165 joint-1 numbers
(Figure 6.2: J = r²J_m = 407 kg·m², k = 3e6 N·m/rad) and a link inertia J_r = 1600 kg·m² (heavy6's
M_r,11 at 'outstretched'), its axis vertical so that gravity does not act on it."""

from __future__ import annotations

import pytest

import pitom

ONE_JOINT = """
[robot]
name = "joint1"
description = "HS165 joint 1 (Figure 6.2): J = 407 kg m^2, k = 3e6 N m/rad; J_r = 1600 kg m^2"
gravity = [0.0, 0.0, -9.81]

[kinematics]
type = "dh"
d = [0.0]
a = [1.0]
alpha = [0.0]
offset = [0.0]

[links]
mass = [1.0]
com = [[-1.0, 0.0, 0.0]]
inertia = [[1.0, 1.0, 1600.0, 0.0, 0.0, 0.0]]

[drive]
gear_ratio = [200.0]
motor_inertia = [0.010175]
stiffness = [3.0e6]
damping = [0.0]
viscous = [0.01]
coulomb_pos = [0.5]
coulomb_neg = [-0.5]
motor_torque_max = [40.0]
motor_speed_max = [314.16]

[limits]
q_min = [-3.14]
q_max = [3.14]

[configurations]
home = [0.0]
"""


@pytest.fixture(scope="session")
def joint1(tmp_path_factory):
    path = tmp_path_factory.mktemp("robots") / "joint1.toml"
    path.write_text(ONE_JOINT)
    return pitom.load_robot(path)


@pytest.fixture(scope="session")
def heavy6():
    return pitom.load_robot("heavy6")


@pytest.fixture(scope="session")
def planar2():
    return pitom.load_robot("planar2")


@pytest.fixture(scope="session")
def planar2_vertical():
    return pitom.load_robot("planar2-vertical")


@pytest.fixture(scope="session")
def puma560():
    return pitom.load_robot("puma560")


