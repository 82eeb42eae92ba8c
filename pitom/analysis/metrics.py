"""Metrics over time-first logs.

* :func:`residual_vibration` — the amplitude of what is left after the reference has stopped:
  max over t ≥ t_stop of ‖y(t) − y_final‖, with y_final the mean over the last ``tail`` seconds
  (the settled value; for a stable, damped run it is the rest pose).
* :func:`tracking_error` — max and RMS of ‖y_ref − y‖ over a window.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import PitomError, frozen_result


class MetricError(PitomError, ValueError):
    """A metric was asked of data that cannot give it (empty window, shapes that disagree)."""


@frozen_result("measure it anew (residual_vibration)")
@dataclass(frozen=True)
class Vibration:
    amplitude: float  # max deviation from the settled value after t_stop, in y's unit
    rms: float  # RMS deviation after t_stop
    settled: np.ndarray  # the settled value, shape (k,)


def _rows(t, y, what: str) -> np.ndarray:
    """y as (N, k) with N = t.size: (N,) becomes (N, 1); anything else is a MetricError (no silent reshaping)."""
    y = np.asarray(y, dtype=float)
    if y.ndim == 1:
        y = y[:, None]
    if y.ndim != 2 or y.shape[0] != t.size:
        raise MetricError(f"{what} must be time-first ({t.size}, k) for {t.size} samples, got shape {y.shape}")
    if not np.isfinite(y).all():
        raise MetricError(f"{what} has non-finite samples")
    return y


def _times(t) -> np.ndarray:
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size == 0 or not np.isfinite(t).all() or (np.diff(t) < 0).any():
        raise MetricError(f"t must be a non-empty, finite, non-decreasing 1-D array of times [s], got shape {t.shape}")
    return t


def _window(t, t0, t1):
    t = np.asarray(t, dtype=float)
    mask = (t >= t0) & (t <= t1)
    if not mask.any():
        raise MetricError(f"no samples in the window [{t0}, {t1}] s (log spans [{t[0]}, {t[-1]}] s)")
    return mask


def residual_vibration(t, y, t_stop: float, *, tail: float = 0.1) -> Vibration:
    """Residual vibration of y (N, k) after ``t_stop`` [s]; the settled value is the mean of the
    last ``tail`` seconds of the log."""
    t = _times(t)
    y = _rows(t, y, "y")
    if not tail > 0:
        raise MetricError(f"tail must be > 0 s, got {tail}")
    after = _window(t, t_stop, t[-1])
    settled = y[_window(t, t[-1] - tail, t[-1])].mean(axis=0)
    dev = np.linalg.norm(y[after] - settled, axis=1)
    return Vibration(amplitude=float(dev.max()), rms=float(np.sqrt(np.mean(dev**2))), settled=settled)


def tracking_error(t, y_ref, y, *, t0: float = -np.inf, t1: float = np.inf) -> tuple[float, float]:
    """(max, RMS) of ‖y_ref − y‖ over [t0, t1]; y, y_ref of shape (N, k)."""
    t = _times(t)
    y_ref, y = _rows(t, y_ref, "y_ref"), _rows(t, y, "y")
    if y_ref.shape != y.shape:
        raise MetricError(f"y_ref {y_ref.shape} and y {y.shape} disagree")
    m = _window(t, t0, t1)
    e = np.linalg.norm(y_ref[m] - y[m], axis=1)
    return float(e.max()), float(np.sqrt(np.mean(e**2)))


def tcp_positions(robot, q) -> np.ndarray:
    """TCP positions [m], (N, 3), of a joint trajectory q (N, dof)."""
    return robot.fk(np.asarray(q, dtype=float).reshape(-1, robot.dof))[:, :3, 3]


def tcp_speeds(robot, q, qd) -> np.ndarray:
    """TCP speeds [m/s], (N,), of joint states q, q̇ (N, dof): ‖J_v(q) q̇‖, J_v the rows of the TCP's linear velocity
    of the robot's world-frame Jacobian (the speed the MoveL/MoveC cap ṡ ≤ v/‖p'(s)‖ bounds)."""
    q = np.asarray(q, dtype=float).reshape(-1, robot.dof)
    qd = np.asarray(qd, dtype=float).reshape(-1, robot.dof)
    if q.shape != qd.shape:
        raise MetricError(f"tcp_speeds: q {q.shape} and q̇ {qd.shape} differ in shape")
    J = robot.jacobian(q)[:, :3, :]
    return np.linalg.norm(np.einsum("nij,nj->ni", J, qd), axis=1)

