"""The motor friction law f_m of (3.1b), shared by the plant (pitom.sim) and the observer.

(3.1b)  J_m q̈_m = u + r⁻¹τ_s − f_m,   τ_s = K(q_r − q_m/r) + D(q̇_r − q̇_m/r)

so the torque that would accelerate the motor if there were no friction is the *net torque*
T = u + r⁻¹τ_s [N·m, motor side].

:attr:`FrictionModel.SIGN` is the plain law of (3.1): f_m = f_v q̇_m + f_c⁺ (q̇_m > 0), f_c⁻ (q̇_m < 0),
0 at q̇_m = 0. Integrated by fixed-step RK4 it is ill posed at standstill: a motor at rest sees no
friction, a motor at 1e-12 rad/s the full f_c, and a held motor chatters around zero speed with the
sign of every step decided by the last bits of the state.

:attr:`FrictionModel.KARNOPP` is Karnopp's model (D. Karnopp, "Computer simulation of stick-slip
friction in mechanical dynamic systems", ASME J. Dyn. Syst. Meas. Control 107(1):100–103, 1985):
inside a velocity band |q̇_m| ≤ Δv the motor sticks and friction balances the net torque up to the
static limit, f_m = clip(T, f_c⁻, f_c⁺) (f_c⁻ ≤ 0 ≤ f_c⁺); when T leaves [f_c⁻, f_c⁺] the motor breaks
away with f_m = f_c⁺ or f_c⁻; outside the band the law is SIGN's. The fixed-step plant holds the
stick/slip mode of every motor for a whole RK4 step (a discrete mode decided once per step, see
pitom.sim.plant), with the band tied to the step: Δv = h·max(f_c⁺, −f_c⁻)/J_m, the speed the
Coulomb torque alone removes in one step h.
"""

from __future__ import annotations

from enum import Enum

import numpy as np

from ..errors import ControlDesignError


class FrictionModel(Enum):
    """Motor friction law: OFF (f_m = 0), SIGN (f_v q̇_m + f_c sign(q̇_m), (3.1)), KARNOPP (stick band)."""

    OFF = "off"
    SIGN = "sign"
    KARNOPP = "karnopp"

    @classmethod
    def resolve(cls, friction, where: str = "friction") -> "FrictionModel":
        """``True`` → KARNOPP (the default law), ``False`` → OFF, a FrictionModel or its value as is;
        anything else is a ControlDesignError naming ``where``."""
        if friction is True or friction is False:
            return cls.KARNOPP if friction else cls.OFF
        if isinstance(friction, (bool, np.bool_)):
            return cls.KARNOPP if bool(friction) else cls.OFF
        try:
            return cls(friction)
        except ValueError:
            names = ", ".join(repr(m.value) for m in cls)
            raise ControlDesignError(f"{where}: unknown friction model {friction!r}; True, False or one of {names}") from None

    @property
    def code(self) -> int:
        """The integer the compiled plant kernel reads: 0 OFF, 1 SIGN, 2 KARNOPP."""
        return {FrictionModel.OFF: 0, FrictionModel.SIGN: 1, FrictionModel.KARNOPP: 2}[self]


def stick_band(drive, h: float) -> np.ndarray:
    """Karnopp's velocity band Δv = h·max(f_c⁺, −f_c⁻)/J_m [rad/s, motor side] for a step h [s]."""
    return h * np.maximum(drive.coulomb_pos, -drive.coulomb_neg) / drive.motor_inertia


def motor_friction(drive, model: FrictionModel, qd_m, net, band) -> np.ndarray:
    """f_m [N·m] under ``model`` at motor speed q̇_m [rad/s] and net torque T = u + r⁻¹τ_s [N·m]
    (module docstring); ``band``: Δv [rad/s] (0: stick only at exactly q̇_m = 0). Shapes (..., dof)."""
    qd_m = np.asarray(qd_m, dtype=float)
    if model is FrictionModel.OFF:
        return np.zeros_like(qd_m)
    f = drive.motor_friction(qd_m)
    if model is FrictionModel.SIGN:
        return f
    stuck = np.abs(qd_m) <= band
    return np.where(stuck, np.clip(net, drive.coulomb_neg, drive.coulomb_pos), f)
