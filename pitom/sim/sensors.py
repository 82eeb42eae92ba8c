"""Measurements as a real industrial robot has them: motor encoders only.

A :class:`Measurement` carries the motor position and velocity [rad, rad/s, motor side] the servo may
use, and the link truth (q_r, q̇_r) for "ideal sensor" studies and for evaluation only.
"""

from __future__ import annotations

from enum import Enum

import numpy as np

from ..errors import SimulationError


class Measurement:
    """What the servo sees at time t [s]: q_m [rad], qd_m [rad/s] (motor side, shape (dof,)), and the
    link truth q_r, qd_r [rad, rad/s] for ideal-sensor runs and evaluation. Treat as read-only; the
    arrays may be views of the simulator's state, valid until the next tick."""

    __slots__ = ("t", "q_m", "qd_m", "q_r", "qd_r")

    def __init__(self, t, q_m, qd_m, q_r, qd_r):
        self.t, self.q_m, self.qd_m, self.q_r, self.qd_r = t, q_m, qd_m, q_r, qd_r

    def __repr__(self) -> str:
        return f"Measurement(t={self.t}, q_m={self.q_m}, qd_m={self.qd_m})"


class VelocityEstimate(Enum):
    """How the encoder's velocity is formed: the true motor speed (plus noise), or the backward
    difference of successive (quantized) position readings over the sampling period."""

    TRUTH = "truth"
    DIFFERENCE = "difference"


class MotorEncoder:
    """Motor-side encoder: optional quantization (counts per motor revolution) and seeded noise.

    Parameters
    ----------
    dof : number of joints.
    counts_per_rev : encoder resolution [counts/rev]; None for an ideal (unquantized) encoder.
    position_noise, velocity_noise : standard deviation of additive white noise [rad], [rad/s].
    velocity : :class:`VelocityEstimate`.
    seed : seed of the noise generator (runs are reproducible).
    """

    def __init__(
        self,
        dof: int,
        *,
        counts_per_rev: int | None = None,
        position_noise: float = 0.0,
        velocity_noise: float = 0.0,
        velocity: VelocityEstimate = VelocityEstimate.TRUTH,
        seed: int = 0,
    ):
        if counts_per_rev is not None and (int(counts_per_rev) != counts_per_rev or counts_per_rev <= 0):
            raise SimulationError(f"counts_per_rev must be a positive integer or None, got {counts_per_rev}")
        if not (position_noise >= 0 and velocity_noise >= 0):
            raise SimulationError("encoder noise levels must be >= 0")
        self.dof = dof
        self.resolution = None if counts_per_rev is None else 2 * np.pi / counts_per_rev
        self.position_noise = float(position_noise)
        self.velocity_noise = float(velocity_noise)
        self.velocity = VelocityEstimate(velocity)
        self.seed = seed
        self.reset()

    @property
    def ideal(self) -> bool:
        """True when readings equal the true motor state (no noise, no quantization)."""
        return (
            self.resolution is None
            and not self.position_noise
            and not self.velocity_noise
            and self.velocity is VelocityEstimate.TRUTH
        )

    def reset(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        self._last = None  # (t, position reading) for the difference estimate

    def _position(self, q_m: np.ndarray) -> np.ndarray:
        y = q_m
        if self.position_noise:
            y = y + self._rng.normal(0.0, self.position_noise, self.dof)
        if self.resolution is not None:
            y = np.floor(y / self.resolution) * self.resolution
        return y

    def measure(self, t: float, x: np.ndarray) -> Measurement:
        n = self.dof
        q_r, qd_r, q_m, qd_m = x[:n], x[n : 2 * n], x[2 * n : 3 * n], x[3 * n : 4 * n]
        pos = self._position(q_m) if (self.position_noise or self.resolution is not None) else q_m
        if self.velocity is VelocityEstimate.DIFFERENCE:
            if self._last is None or t <= self._last[0]:
                vel = np.zeros(n) if self._last is None else self._last[2]
            else:
                vel = (pos - self._last[1]) / (t - self._last[0])
            self._last = (t, pos, vel)
        else:
            vel = qd_m
            if self.velocity_noise:
                vel = vel + self._rng.normal(0.0, self.velocity_noise, n)
        return Measurement(t, pos, vel, q_r, qd_r)
