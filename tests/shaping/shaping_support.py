"""Shared, independent references for the shaping tests: a trapezoidal-velocity profile in closed
form (truncated powers) and the exact response of a second-order mode (matrix exponential)."""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla
import scipy.signal as ss


def _tp(t, k):
    """Truncated power (t)_+^k / k!, with (t)_+^0 = 1 for t ≥ 0."""
    t = np.asarray(t, dtype=float)
    if k == 0:
        return (t >= 0.0).astype(float)
    return np.where(t > 0.0, t, 0.0) ** k / math.factorial(k)


class Tvp:
    """Rest-to-rest trapezoidal velocity profile from 0: acceleration A for ta, cruise tc, −A for
    ta. ``antiderivative(t, k)`` is the k-th derivative for k ≥ 0 and the (−k)-th antiderivative
    for k < 0 (all zero for t < 0)."""

    def __init__(self, A: float, ta: float, tc: float):
        self.A = A
        self.knots = np.array([0.0, ta, ta + tc, 2 * ta + tc])
        self.signs = np.array([1.0, -1.0, -1.0, 1.0])
        self.duration = 2 * ta + tc
        self.distance = A * ta * (ta + tc)

    def antiderivative(self, t, k):
        # position = A Σ s_i (t − t_i)_+^2 / 2!, so the k-th derivative has power 2 − k
        t = np.asarray(t, dtype=float)
        return self.A * sum(s * _tp(t - ti, 2 - k) for s, ti in zip(self.signs, self.knots))

    def __call__(self, t):
        return self.antiderivative(t, 0)


def double_sma_exact(tvp: Tvp, T1: float, T2: float, t, m: int):
    """m-th derivative (0..4) of the continuous-time double SMA (4.23)*(4.23) of the TVP at t:
    y = (F(t) − F(t−T1) − F(t−T2) + F(t−T1−T2)) / (T1 T2), F the 2nd antiderivative."""
    out = 0.0
    for c, s in ((0.0, 1.0), (T1, -1.0), (T2, -1.0), (T1 + T2, 1.0)):
        out = out + s * tvp.antiderivative(np.asarray(t) - c, m - 2)
    return out / (T1 * T2)


def mode_matrices(frequency_hz: float, damping: float):
    w = 2 * math.pi * frequency_hz
    A = np.array([[0.0, 1.0], [-w * w, -2 * damping * w]])
    B = np.array([[0.0], [w * w]])
    return A, B


def residual_amplitude(states, frequency_hz: float, damping: float):
    """Amplitude of the free oscillation about the final value 1, from states (…, 2) = [x, ẋ]."""
    w = 2 * math.pi * frequency_hz
    wd = w * math.sqrt(1 - damping**2)
    e0 = states[..., 0] - 1.0
    e1 = states[..., 1]
    return np.hypot(e0, (e1 + damping * w * e0) / wd)


def exact_shaped_step_ratio(amplitudes, times, frequency_hz, damping, t_after):
    """Residual amplitude of the mode's response to Σ a_i γ(t − t_i) at times ``t_after`` (all
    after the last impulse), divided by that of the unshaped step γ(t − t_N) applied at the last
    impulse time (Singer & Seering's convention), by the matrix exponential."""
    A, B = mode_matrices(frequency_hz, damping)
    Ainv = np.linalg.inv(A)

    def step_state(tau):
        return (Ainv @ (sla.expm(A * tau) - np.eye(2)) @ B).ravel()

    ratios = []
    for t in np.atleast_1d(t_after):
        shaped = sum(a * step_state(t - ti) for a, ti in zip(amplitudes, times))
        plain = step_state(t - times[-1])
        ratios.append(
            residual_amplitude(shaped, frequency_hz, damping)
            / residual_amplitude(plain, frequency_hz, damping)
        )
    return np.array(ratios)


def sampled_mode_response(u, period, frequency_hz, damping):
    """States (N, 2) of the mode driven by the zero-order hold of u (N,), exact ZOH discretization
    (scipy cont2discrete + dlsim), state after each hold interval."""
    A, B = mode_matrices(frequency_hz, damping)
    Ad, Bd, Cd, Dd, _ = ss.cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), period, method="zoh")
    _, _, x = ss.dlsim((Ad, Bd, Cd, Dd, period), np.asarray(u, dtype=float)[:, None])
    # dlsim's x[k] is the state at the start of interval k; the state after it is Ad x + Bd u
    return x @ Ad.T + np.asarray(u)[:, None] * Bd.T
