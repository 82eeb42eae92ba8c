"""Build a Pinocchio model of a serial revolute arm from a standard Denavit–Hartenberg table.

Standard DH (Craig's "distal" convention, as the Robotics Toolbox's ``DHRobot``): the transform of
link i relative to link i-1 is ``T_i = Rz(q_i + offset_i) · Tz(d_i) · Tx(a_i) · Rx(alpha_i)``.
Pinocchio's revolute joints turn about their own z axis, so joint i is placed in joint i-1's frame
at ``X_{i-1} = Rz(offset_{i-1}) Tz(d_{i-1}) Tx(a_{i-1}) Rx(alpha_{i-1})`` (the base transform for
i = 1), and link i's inertia, given in DH frame i, is carried into joint i's frame through X_i.
The flange is DH frame n, i.e. joint n's frame composed with X_n.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import RobotFileError


def _rz(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rx(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def dh_transform(theta: float, d: float, a: float, alpha: float) -> pin.SE3:
    """Rz(theta) Tz(d) Tx(a) Rx(alpha) as an SE3."""
    rz = _rz(theta)
    return pin.SE3(rz @ _rx(alpha), rz @ np.array([a, 0.0, 0.0]) + np.array([0.0, 0.0, d]))


def inertia_matrix(six) -> np.ndarray:
    """(ixx, iyy, izz, ixy, ixz, iyz) → symmetric 3×3 [kg·m²]."""
    ixx, iyy, izz, ixy, ixz, iyz = (float(v) for v in six)
    return np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])


def build_dh_model(
    name: str,
    d,
    a,
    alpha,
    offset,
    mass,
    com,
    inertia,
    gravity,
    base: pin.SE3 | None = None,
    q_min=None,
    q_max=None,
) -> tuple[pin.Model, pin.SE3]:
    """Return (model, flange placement in the last joint's frame).

    ``mass`` (n,), ``com`` (n, 3) in DH link frames [m], ``inertia`` (n, 6) about the centre of
    mass in the DH link frame [kg·m²], ``gravity`` (3,) in the base frame [m/s²].
    """
    d, a, alpha, offset = (np.asarray(v, dtype=float) for v in (d, a, alpha, offset))
    n = d.size
    mass = np.asarray(mass, dtype=float)
    com = np.asarray(com, dtype=float).reshape(n, 3)
    inertia = np.asarray(inertia, dtype=float).reshape(n, 6)
    if np.any(mass < 0):
        raise RobotFileError(f"{name}: link masses must be >= 0, got {mass}")
    model = pin.Model()
    model.name = name
    model.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
    placement = pin.SE3.Identity() if base is None else base
    parent = 0
    for i in range(n):
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        x_i = pin.SE3(_rz(offset[i]), np.zeros(3)) * dh_transform(0.0, d[i], a[i], alpha[i])
        body = pin.Inertia(float(mass[i]), com[i], inertia_matrix(inertia[i]))
        model.appendBodyToJoint(jid, x_i.act(body), pin.SE3.Identity())
        model.addFrame(pin.Frame(f"link{i + 1}", jid, x_i, pin.FrameType.OP_FRAME))
        placement = x_i
        parent = jid
    if q_min is not None:
        model.lowerPositionLimit = np.asarray(q_min, dtype=float)
        model.upperPositionLimit = np.asarray(q_max, dtype=float)
    return model, placement
