"""Per-joint drive data (gear, motor, elastic transmission) and the link-side limits they imply.

All arrays have shape ``(dof,)``. Motor-side quantities carry ``motor`` in their name; the gear
ratio ``r > 0`` maps motor to link, ``q_link ≈ q_m / r`` (thesis Section 3.1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import RobotModelError


def _frozen(a) -> np.ndarray:
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class Drive:
    """Drive train of every joint (motor side unless stated).

    Attributes
    ----------
    gear_ratio : r [-], > 0.
    motor_inertia : J_m [kg·m²], rotor plus gear input inertia about the motor axis.
    stiffness : k [N·m/rad], joint (transmission) stiffness on the link side, (3.1).
    damping : d [N·m·s/rad], optional joint damping on the link side, in parallel with k.
    viscous : f_v [N·m·s/rad], motor viscous friction, f_m = f_v·q̇_m + f_c(q̇_m).
    coulomb_pos, coulomb_neg : motor Coulomb friction [N·m] for q̇_m > 0 (≥ 0) and q̇_m < 0 (≤ 0).
    motor_torque_max : peak motor torque [N·m].
    motor_speed_max : peak motor speed [rad/s].
    """

    gear_ratio: np.ndarray
    motor_inertia: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    viscous: np.ndarray
    coulomb_pos: np.ndarray
    coulomb_neg: np.ndarray
    motor_torque_max: np.ndarray
    motor_speed_max: np.ndarray

    def __post_init__(self):
        n = None
        for name in self.__dataclass_fields__:
            arr = _frozen(getattr(self, name))
            object.__setattr__(self, name, arr)
            if arr.ndim != 1:
                raise RobotModelError(f"drive.{name} must be a 1-D array, got shape {arr.shape}")
            if n is None:
                n = arr.size
            elif arr.size != n:
                raise RobotModelError(f"drive.{name} has {arr.size} entries, expected {n}")
            if not np.all(np.isfinite(arr)):
                raise RobotModelError(f"drive.{name} has non-finite entries: {arr}")
        for name in ("gear_ratio", "motor_inertia", "stiffness", "motor_torque_max", "motor_speed_max"):
            arr = getattr(self, name)
            bad = np.flatnonzero(arr <= 0)
            if bad.size:
                raise RobotModelError(
                    f"drive.{name} must be > 0 for every joint; joint {bad[0] + 1} has {arr[bad[0]]}"
                )
        for name in ("damping", "viscous", "coulomb_pos"):
            arr = getattr(self, name)
            bad = np.flatnonzero(arr < 0)
            if bad.size:
                raise RobotModelError(f"drive.{name} must be >= 0; joint {bad[0] + 1} has {arr[bad[0]]}")
        bad = np.flatnonzero(self.coulomb_neg > 0)
        if bad.size:
            raise RobotModelError(
                f"drive.coulomb_neg is the friction torque for negative speed and must be <= 0; "
                f"joint {bad[0] + 1} has {self.coulomb_neg[bad[0]]}"
            )

    @property
    def dof(self) -> int:
        return int(self.gear_ratio.size)

    @property
    def reflected_inertia(self) -> np.ndarray:
        """r²·J_m [kg·m²]: motor inertia seen from the link side, the diagonal added in (5.1)."""
        return self.gear_ratio**2 * self.motor_inertia

    def motor_friction(self, qd_m: np.ndarray) -> np.ndarray:
        """f_m(q̇_m) = f_v·q̇_m + f_c(q̇_m) [N·m], motor side; q̇_m of shape (..., dof)."""
        qd_m = np.asarray(qd_m, dtype=float)
        return self.viscous * qd_m + self.coulomb_pos * (qd_m > 0) + self.coulomb_neg * (qd_m < 0)

    def link_friction(self, qd: np.ndarray) -> np.ndarray:
        """r·f_m(r·q̇) [N·m]: motor friction reflected to the link side, as in (5.1)."""
        r = self.gear_ratio
        return r * self.motor_friction(r * np.asarray(qd, dtype=float))


@dataclass(frozen=True)
class Limits:
    """Link-side limits [rad, rad/s, N·m], each of shape (dof,).

    ``qd_max`` and ``tau_max`` default to the motor limits reflected through the gear:
    qd_max = motor_speed_max / r, tau_max = r · motor_torque_max.
    """

    q_min: np.ndarray
    q_max: np.ndarray
    qd_max: np.ndarray
    tau_max: np.ndarray

    def __post_init__(self):
        for name in self.__dataclass_fields__:
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        bad = np.flatnonzero(self.q_min >= self.q_max)
        if bad.size:
            j = bad[0]
            raise RobotModelError(
                f"joint {j + 1}: q_min ({self.q_min[j]}) must be below q_max ({self.q_max[j]})"
            )
        for name in ("qd_max", "tau_max"):
            arr = getattr(self, name)
            bad = np.flatnonzero(~(arr > 0))
            if bad.size:
                raise RobotModelError(f"limits.{name} must be > 0; joint {bad[0] + 1} has {arr[bad[0]]}")

    @staticmethod
    def from_drive(drive: Drive, q_min, q_max, qd_max=None, tau_max=None) -> "Limits":
        return Limits(
            q_min=q_min,
            q_max=q_max,
            qd_max=drive.motor_speed_max / drive.gear_ratio if qd_max is None else qd_max,
            tau_max=drive.gear_ratio * drive.motor_torque_max if tau_max is None else tau_max,
        )
