"""Robot variants for tests that must take the Pinocchio fallbacks of the compiled kernels."""

from __future__ import annotations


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
