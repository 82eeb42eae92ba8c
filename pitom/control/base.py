"""Protocols shared by references and controllers (Drake style: each block owns its period).

* A reference source (the trajectory generator, 500 Hz by default) produces a
  :class:`ReferenceSample` of the link-side reference and its derivatives.
* A controller (the servo, 2.5 kHz by default) maps a measurement and the held reference to a motor
  torque command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Protocol, runtime_checkable

import numpy as np

from ..errors import SimulationError

TRAJECTORY_PERIOD = 2e-3  # [s], 500 Hz planner / trajectory generation (Hi5a, Section 3.2.2)
SERVO_PERIOD = 4e-4  # [s], 2.5 kHz servo


@dataclass(frozen=True)
class ReferenceSample:
    """Link-side reference at time t [s]: q [rad], qd [rad/s], qdd [rad/s²] of shape (dof,) and
    ``higher`` = (q⁽³⁾, q⁽⁴⁾, ...) where the shaping provides them (may be empty)."""

    t: float
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    higher: tuple = field(default=())

    def derivative(self, order: int) -> np.ndarray:
        """The reference's derivative of the given order (0 = position)."""
        if order <= 2:
            return (self.q, self.qd, self.qdd)[order]
        try:
            return self.higher[order - 3]
        except IndexError:
            raise SimulationError(
                f"the reference carries derivatives up to order {2 + len(self.higher)}, order {order} was asked"
            ) from None


@runtime_checkable
class Reference(Protocol):
    period: float

    def sample(self, t: float) -> ReferenceSample: ...


@runtime_checkable
class Controller(Protocol):
    """A servo. Optionally it has ``motor_setpoint``: the motor position q_m^d [rad, motor side,
    (dof,)] its last command tracked, or None. The simulator's safety stop measures the following
    error against it, |q_m^d − q_m|/r — for the elastic schemes q_m^d = r(q^d + K⁻¹τ^d) of (4.29),
    so the spring's deflection is no error — and against the link reference, |q^d − q_m/r|,
    for a controller without one (the rigid scheme's q_m^d = r q^d)."""

    period: float

    def reset(self, t0: float, measurement) -> None: ...

    def command(self, t: float, measurement, reference: ReferenceSample) -> np.ndarray: ...


class FunctionReference:
    """A reference from a function ``fn(t) -> (q, qd, qdd[, q3, q4, ...])`` sampled every ``period``."""

    def __init__(self, fn: Callable, period: float = TRAJECTORY_PERIOD):
        if isinstance(period, bool) or not isinstance(period, (int, float, np.integer, np.floating)) or not (
                math.isfinite(period) and period > 0):
            raise SimulationError(f"reference period must be a finite number > 0 s, got {period!r}")
        self.fn = fn
        self.period = float(period)

    def sample(self, t: float) -> ReferenceSample:
        out = self.fn(t)
        arrs = tuple(np.asarray(a, dtype=float) for a in out)
        if len(arrs) < 3:
            raise SimulationError("a reference function must return at least (q, qd, qdd)")
        return ReferenceSample(t, arrs[0], arrs[1], arrs[2], arrs[3:])


class HoldReference(FunctionReference):
    """A constant pose q [rad] with zero derivatives."""

    def __init__(self, q, period: float = TRAJECTORY_PERIOD):
        try:
            q = np.asarray(q, dtype=float)
        except (TypeError, ValueError):
            raise SimulationError(f"HoldReference: q must be joint angles [rad], got {q!r:.80}") from None
        if q.ndim != 1 or not np.all(np.isfinite(q)):
            raise SimulationError(f"HoldReference: q must be a finite vector of joint angles [rad], got {q.tolist()!r:.80}")
        z = np.zeros_like(q)
        super().__init__(lambda t: (q, z, z), period)
