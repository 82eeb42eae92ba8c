"""Fixtures of the control tests: a one-joint robot with the thesis' HS165 joint-1 numbers
(Figure 6.2: J = r²J_m = 407 kg·m², k = 3e6 N·m/rad) and a link inertia J_r = 1600 kg·m² (heavy6's
M_r,11 at 'outstretched'), its axis vertical so that gravity does not act on it."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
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


def without_gravity(robot):
    """A copy of ``robot`` with gravity switched off (the linearization of (6.1) assumes G^d ≈ G)."""
    c = robot.copy()
    c.model.gravity = pin.Motion.Zero()
    return c


@pytest.fixture(scope="session")
def heavy6():
    return pitom.load_robot("heavy6")


@pytest.fixture(scope="session")
def planar2():
    return pitom.load_robot("planar2")


@pytest.fixture(scope="session")
def puma560():
    return pitom.load_robot("puma560")


def closed_loop_matrix(robot, controller, q0, *, rel_step: float = 1e-6):
    """A of ẋ = f(x, controller(x)) linearized by central differences at the rest state that holds
    q0 [rad] (continuous time: the controller is evaluated on the state, no sampling), for a
    controller that reads the link truth. Plant without friction."""
    from pitom.control.base import FunctionReference
    from pitom.sim import ElasticPlant
    from pitom.sim.sensors import Measurement

    plant = ElasticPlant(robot, friction=False)
    n = robot.dof
    z = np.zeros(n)
    q0 = np.asarray(q0, dtype=float)
    ref = FunctionReference(lambda t: (q0, z, z, z, z)).sample(0.0)
    x0 = plant.static_equilibrium(q0)[0]

    def meas(x):
        return Measurement(0.0, x[2 * n : 3 * n], x[3 * n :], x[:n], x[n : 2 * n])

    controller.reset(0.0, meas(x0))

    def f(x):
        return plant.derivatives(x, controller.command(0.0, meas(x), ref))

    r = robot.drive.gear_ratio
    steps = np.concatenate([np.full(n, rel_step), np.full(n, 100 * rel_step), r * rel_step, r * 100 * rel_step])
    A = np.empty((4 * n, 4 * n))
    for i in range(4 * n):
        d = np.zeros(4 * n)
        d[i] = steps[i]
        A[:, i] = (f(x0 + d) - f(x0 - d)) / (2 * steps[i])
    return A, np.max(np.abs(f(x0)))


def match_roots(eigs, designed, multiplicity):
    """Worst relative distance of the eigenvalues to the designed roots, after checking that each
    designed root is hit ``multiplicity`` times (greedy nearest assignment)."""
    eigs = list(np.asarray(eigs))
    worst = 0.0
    for root in designed:
        for _ in range(multiplicity):
            i = int(np.argmin([abs(e - root) for e in eigs]))
            worst = max(worst, abs(eigs[i] - root) / abs(root))
            eigs.pop(i)
    assert not eigs
    return worst
