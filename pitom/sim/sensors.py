"""Measurements as a real industrial robot has them: motor encoders only.

A :class:`Measurement` carries the motor position and velocity [rad, rad/s, motor side] the servo may
use, and the link truth (q_r, q̇_r) for "ideal sensor" studies and for evaluation only.
"""

from __future__ import annotations

import math
from enum import Enum

import numpy as np

from ..errors import SimulationError, is_real, shown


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


def _real_number(value, what: str) -> float:
    """value as a float if it is a real number (:func:`pitom.errors.is_real`: not a boolean, string or complex, nor
    an int beyond a float's range, whose float() overflowed), else SimulationError naming the MotorEncoder
    parameter."""
    if not is_real(value):
        raise SimulationError(f"MotorEncoder {what} must be a real number, got {type(value).__name__} {shown(value)}")
    return float(value)


class MotorEncoder:
    """Motor-side encoder: optional quantization (counts per motor revolution) and seeded noise.

    Parameters
    ----------
    dof : number of joints, a positive integer (the :class:`~pitom.sim.Simulator` refuses an encoder whose dof is
        not the plant's).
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
        if isinstance(dof, (bool, np.bool_)) or not isinstance(dof, (int, np.integer)) or dof < 1:
            raise SimulationError(f"MotorEncoder dof must be a positive integer (the number of joints), got "
                                  f"{type(dof).__name__} {dof!r:.40}")
        if counts_per_rev is not None:
            counts = _real_number(counts_per_rev, "counts_per_rev")
            if not (counts > 0 and math.isfinite(counts) and counts == int(counts)):
                raise SimulationError(f"MotorEncoder counts_per_rev must be a positive integer [counts/rev] or None, "
                                      f"got {counts_per_rev!r:.40}")
        noise = {}
        for what, value in (("position_noise", position_noise), ("velocity_noise", velocity_noise)):
            noise[what] = _real_number(value, what)
            if not (noise[what] >= 0 and math.isfinite(noise[what])):
                raise SimulationError(f"MotorEncoder {what} must be a finite standard deviation >= 0, got {value!r:.40}")
        try:
            velocity = VelocityEstimate(velocity)
        except ValueError:
            raise SimulationError(f"MotorEncoder velocity must be a VelocityEstimate "
                                  f"({', '.join(repr(v.value) for v in VelocityEstimate)}), got {velocity!r:.40}") from None
        if isinstance(seed, (bool, np.bool_)):
            raise SimulationError(f"MotorEncoder seed must be an integer seed of numpy's generator, got {seed!r}")
        try:
            np.random.default_rng(seed)
        except (TypeError, ValueError) as exc:
            raise SimulationError(f"MotorEncoder seed {seed!r:.40} is not a seed of numpy's generator: {exc}") from None
        self.dof = int(dof)
        self.resolution = None if counts_per_rev is None else 2 * np.pi / counts
        self.position_noise = noise["position_noise"]
        self.velocity_noise = noise["velocity_noise"]
        self.velocity = velocity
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
