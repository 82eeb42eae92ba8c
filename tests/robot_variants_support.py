"""Robot test helpers shared across test folders: a variant that must take the Pinocchio fallbacks of the
compiled kernels, and seeded configurations near the wrist singularity."""

from __future__ import annotations

import numpy as np


def unaligned_twin(robot, name: str | None = None):
    """The same robot with every joint a JointModelRevoluteUnaligned about z: the same kinematics and
    dynamics, but not the revolute-z joints the compiled kernels take, so the Pinocchio paths must run."""
    import pinocchio as pin

    from pitom.robot import Robot

    src = robot.model
    model = pin.Model()
    for i in range(1, src.njoints):
        j = model.addJoint(src.parents[i], pin.JointModelRevoluteUnaligned(0.0, 0.0, 1.0), src.jointPlacements[i],
                           src.names[i])
        model.appendBodyToJoint(j, src.inertias[i], pin.SE3.Identity())
    model.gravity = src.gravity
    return Robot(name or robot.name + "_unaligned", model, robot._tcp_joint, robot._flange, robot._tool, robot.drive,
                 robot.limits)


def random_poses(robot, rng, n):
    """n seeded configurations (n, dof) uniform in (−π, π), a quarter of them with joint 5 at or near the
    wrist singularity (0, π, 1e-12, −1e-11, 1e-9), and their TCP poses (n, 4, 4)."""
    q = rng.uniform(-np.pi, np.pi, (n, robot.dof))
    q[: n // 4, 4] = rng.choice([0.0, np.pi, 1e-12, -1e-11, 1e-9], n // 4)
    return q, robot.fk(q)
