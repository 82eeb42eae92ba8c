"""Helpers shared by the control tests (imported by name: pytest puts each test folder on
sys.path, so this module's name must be unique across the test tree)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def without_gravity(robot):
    """A copy of ``robot`` with gravity switched off (the linearization of (6.1) assumes G^d ≈ G)."""
    c = robot.copy()
    c.model.gravity = pin.Motion.Zero()
    return c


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
