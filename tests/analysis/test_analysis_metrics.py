"""pitom.analysis.metrics on signals with known answers, and its input checks."""

import numpy as np
import pytest

from pitom.analysis.metrics import MetricError, residual_vibration, tcp_positions, tracking_error


def test_residual_vibration_of_a_decaying_oscillation():
    """y = y_f + A e^{-σ(t−t_s)} cos(ω(t−t_s)) after t_s: amplitude A (at t_s), settled value y_f, and the
    RMS equals the numerically integrated one of the same samples."""
    t = np.linspace(0.0, 3.0, 30001)
    ts, A, sig, w = 1.0, 2e-3, 3.0, 2 * np.pi * 8
    y = np.where(t < ts, 0.0, 0.5 + A * np.exp(-sig * (t - ts)) * np.cos(w * (t - ts)))
    y = np.where(t < ts, 0.5, y)
    v = residual_vibration(t, y, ts, tail=0.1)
    assert v.settled == pytest.approx([0.5], abs=A * np.exp(-sig * 1.9))  # the tail has decayed to < 7e-6
    assert v.amplitude == pytest.approx(A, rel=1e-3)
    after = t >= ts
    rms = np.sqrt(np.mean((y[after] - v.settled[0]) ** 2))
    assert v.rms == pytest.approx(rms, rel=1e-9)


def test_tracking_error_of_a_constant_offset_and_a_window():
    t = np.linspace(0.0, 1.0, 101)
    ref = np.stack([np.sin(t), np.cos(t), t], axis=1)
    off = np.array([3e-3, -4e-3, 0.0])  # |off| = 5e-3
    mx, rms = tracking_error(t, ref, ref + off)
    assert mx == pytest.approx(5e-3, rel=1e-12) and rms == pytest.approx(5e-3, rel=1e-12)
    y = ref.copy()
    y[t > 0.5] += off
    mx, rms = tracking_error(t, ref, y, t0=0.0, t1=0.5)
    assert mx == 0.0 and rms == 0.0


def test_bad_inputs_are_metric_errors():
    t = np.linspace(0.0, 1.0, 11)
    y = np.zeros((11, 3))
    with pytest.raises(MetricError, match=r"time-first \(11, k\)"):
        residual_vibration(t, y.T, 0.5)  # transposed: once reshaped silently into garbage
    with pytest.raises(MetricError, match="no samples in the window"):
        residual_vibration(t, y, 2.0)
    with pytest.raises(MetricError, match="disagree"):
        tracking_error(t, y, y[:, :2])
    with pytest.raises(MetricError, match="non-finite"):
        tracking_error(t, y, np.full((11, 3), np.nan))
    with pytest.raises(MetricError, match="non-decreasing"):
        tracking_error(t[::-1], y, y)
    with pytest.raises(MetricError, match="tail"):
        residual_vibration(t, y, 0.5, tail=0.0)


def test_tcp_positions_are_the_fk_translations():
    import pitom

    r = pitom.load_robot("planar2")
    q = np.array([[0.0, 0.0], [np.pi / 2, 0.0]])
    np.testing.assert_allclose(tcp_positions(r, q)[:, :2], [[1.92, 0.0], [0.0, 1.92]], atol=1e-12)
