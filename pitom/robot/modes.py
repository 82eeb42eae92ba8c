"""Linear analysis of the elastic model at a configuration.

* Locked-motor link modes (4.8): with the motors held (q_m = r q_r^d), (4.2) is M_r q̈_r + K q_r = K q_r^d,
  whose natural frequencies solve K⁻¹M_r x = ω⁻² x, i.e. the generalized symmetric eigenproblem
  K x = ω² M_r x.
* The linearization of (3.1) about a rest state (q̇ = 0) and the frequency response from motor torque
  to motor velocity (Figures 4.8 and 5.17). Coulomb friction is not linearizable and is left out;
  viscous motor friction and joint damping are kept. The gravity stiffness ∂G/∂q is left out by
  default, as in (4.2)–(4.8); pass ``gravity_stiffness=True`` to keep it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..errors import RobotModelError


@dataclass(frozen=True)
class Modes:
    """Natural frequencies [Hz] in ascending order, shape (dof,), and mass-normalized mode shapes,
    ``shapes[:, i]`` the i-th (link-side joint displacements)."""

    frequencies: np.ndarray
    shapes: np.ndarray


@dataclass(frozen=True)
class LinearModel:
    """ẋ = A x + B u, y = C x with x = [δq_r, δq̇_r, δq_m, δq̇_m] and y = δq̇_m (motor velocity)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray


@dataclass(frozen=True)
class FrequencyResponse:
    """``frequencies`` [Hz] shape (N,); ``response`` shape (N, dof, dof) complex, from motor torque
    u_j [N·m] to motor velocity q̇_m,i [rad/s] as ``response[:, i, j]``."""

    frequencies: np.ndarray
    response: np.ndarray

    def magnitude_db(self) -> np.ndarray:
        return 20.0 * np.log10(np.abs(self.response))


def gravity_stiffness(robot, q, eps: float = 1e-6) -> np.ndarray:
    """∂G/∂q [N·m/rad] by central differences, shape (dof, dof)."""
    q = np.asarray(q, dtype=float)
    out = np.empty((robot.dof, robot.dof))
    for j in range(robot.dof):
        dq = np.zeros(robot.dof)
        dq[j] = eps
        out[:, j] = (robot.gravity(q + dq) - robot.gravity(q - dq)) / (2 * eps)
    return out


def locked_motor_modes(robot, q) -> Modes:
    """Link natural frequencies with the motors locked, (4.8), at configuration q [rad]."""
    m_r = robot.link_mass_matrix(q)
    if m_r.ndim != 2:
        raise RobotModelError("locked_motor_modes takes one configuration of shape (dof,)")
    k = np.diag(robot.drive.stiffness)
    try:
        w2, shapes = sla.eigh(k, m_r)
    except np.linalg.LinAlgError as exc:
        raise RobotModelError(
            f"{robot.name}: link inertia M_r is singular at q = {np.asarray(q)} (a massless joint?): {exc}"
        ) from None
    return Modes(frequencies=np.sqrt(np.maximum(w2, 0.0)) / (2 * np.pi), shapes=shapes)


def linear_model(robot, q, gravity_stiffness_on: bool = False) -> LinearModel:
    """Linearize (3.1) about the rest state at q (dof,) (joint damping and viscous friction kept)."""
    q = np.asarray(q, dtype=float)
    if q.shape != (robot.dof,) or not np.isfinite(q).all():
        raise RobotModelError(f"{robot.name}: linear_model takes one finite configuration of shape ({robot.dof},), got {q.shape}")
    n = robot.dof
    dr = robot.drive
    r, jm, k, d, fv = dr.gear_ratio, dr.motor_inertia, dr.stiffness, dr.damping, dr.viscous
    m_inv = np.linalg.inv(robot.link_mass_matrix(q))
    kg = gravity_stiffness(robot, q) if gravity_stiffness_on else np.zeros((n, n))
    K, D = np.diag(k), np.diag(d)
    R_inv = np.diag(1.0 / r)
    Z, I = np.zeros((n, n)), np.eye(n)
    # link: M_r q̈_r = -K(q_r - q_m/r) - D(q̇_r - q̇_m/r) - ∂G/∂q q_r
    a_link = np.hstack([-m_inv @ (K + kg), -m_inv @ D, m_inv @ K @ R_inv, m_inv @ D @ R_inv])
    # motor: J_m q̈_m = u - f_v q̇_m + r⁻¹[K(q_r - q_m/r) + D(q̇_r - q̇_m/r)]
    jm_inv = np.diag(1.0 / jm)
    a_motor = np.hstack(
        [
            jm_inv @ R_inv @ K,
            jm_inv @ R_inv @ D,
            -jm_inv @ R_inv @ K @ R_inv,
            -jm_inv @ (np.diag(fv) + R_inv @ D @ R_inv),
        ]
    )
    A = np.vstack([np.hstack([Z, I, Z, Z]), a_link, np.hstack([Z, Z, Z, I]), a_motor])
    B = np.vstack([Z, Z, Z, jm_inv])
    C = np.hstack([Z, Z, Z, I])
    return LinearModel(A=A, B=B, C=C)


def frequency_response(robot, q, frequencies, gravity_stiffness_on: bool = False) -> FrequencyResponse:
    """Motor torque → motor velocity FRF of the linearized elastic model at q (dof,), at ``frequencies`` [Hz]
    (> 0: the motor positions are free integrators, so the model has no response defined at 0 Hz)."""
    f = np.atleast_1d(np.asarray(frequencies, dtype=float))
    if f.ndim != 1 or np.any(~np.isfinite(f)) or np.any(f <= 0):
        raise RobotModelError(f"frequencies must be a 1-D array of finite values > 0 [Hz], got {frequencies!r}")
    lm = linear_model(robot, q, gravity_stiffness_on)
    n4 = lm.A.shape[0]
    eye = np.eye(n4)
    resp = np.stack([lm.C @ np.linalg.solve(2j * np.pi * fi * eye - lm.A, lm.B) for fi in f])
    return FrequencyResponse(frequencies=f, response=resp)
