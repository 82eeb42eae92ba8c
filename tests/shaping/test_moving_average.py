"""SMA (4.23)/(4.24) realization and the double SMA's derivatives for the feedforward (4.33)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate as si
from shaping_support import Tvp, double_sma_exact

from pitom.shaping import DoubleSma, ShapingError, Sma


def test_window_rounding_and_realized_frequency():
    T = 0.002
    cases = {0.0105: 5, 0.011: 6, 0.0109: 5, 0.02: 10, 0.1: 50, 0.002: 1, 1 / 30: 17}
    for window, n in cases.items():
        s = Sma(T, window)
        assert s.window_samples == n, window
        assert math.isclose(s.window, n * T) and math.isclose(s.frequency_hz, 1 / (n * T))
        assert abs(s.window - window) <= T / 2 + 1e-15
        assert math.isclose(s.delay, n * T) and math.isclose(s.group_delay, n * T / 2)


def test_sma_response():
    T, n = 0.002, 20
    s = Sma(T, n * T)
    f = np.linspace(0.0, 0.5 / T, 1001)
    theta = np.pi * f * T
    with np.errstate(invalid="ignore", divide="ignore"):
        expect = np.exp(-1j * n * theta) * np.sin(n * theta) * np.cos(theta) / (n * np.sin(theta))
    expect[0] = 1.0
    np.testing.assert_allclose(s.frequency_response(f), expect, atol=1e-12)
    # zeros of the realized filter at k/(nT), as (4.24); design (4.24) with the sign of j fixed
    zeros = np.arange(1, n // 2 + 1) / (n * T)
    assert np.max(np.abs(s.frequency_response(zeros))) <= 1e-12
    w = 2 * np.pi * f[1:]
    Tm = n * T
    np.testing.assert_allclose(s.design_frequency_response(f[1:]), (1 - np.exp(-1j * w * Tm)) / (1j * w * Tm),
                               atol=1e-12)
    # the printed (4.24) j ω⁻¹ T⁻¹ (1 − e^{−jωT}) has the same magnitude but tends to −1 at DC
    printed = 1j / (w * Tm) * (1 - np.exp(-1j * w * Tm))
    np.testing.assert_allclose(np.abs(printed), np.abs(s.design_frequency_response(f[1:])), atol=1e-12)
    w0 = 1e-6
    assert abs(1j / (w0 * Tm) * (1 - np.exp(-1j * w0 * Tm)) + 1) < 1e-6


def test_sma_design_vs_realized_bound():
    """|H_realized − H_design| ≤ ω|ΔT_m|/2 (window rounding: H = ∫₀¹ e^{−jωT_m u} du, |∂H/∂T_m| ≤ ω/2)
    + |sin nθ|(1/θ − cot θ)/n (trapezoid taps vs continuous (4.24), θ = πfT, exact)."""
    T = 0.002
    f = np.linspace(1e-3, 0.25 / T, 2000)
    w, theta = 2 * np.pi * f, np.pi * f * T
    for window in (0.0105, 0.02, 0.0333, 0.1):
        s = Sma(T, window)
        n = s.window_samples
        bound = w * abs(s.window - window) / 2 + np.abs(np.sin(n * theta)) * (1 / theta - 1 / np.tan(theta)) / n
        diff = np.abs(s.frequency_response(f) - s.design_frequency_response(f))
        assert np.all(diff <= bound + 1e-12)


def test_sma_is_exact_on_piecewise_linear_input():
    """Each output sample equals (4.23) with window nT applied to the linear interpolation of the
    input samples (independent: adaptive quadrature of np.interp)."""
    T, n = 0.002, 7
    rng = np.random.default_rng(2)
    x = np.cumsum(rng.normal(size=60))
    t = np.arange(60) * T
    y = Sma(T, n * T).apply(x[:, None])[:, 0]

    def xin(tau):  # at rest at x[0] before the start
        return np.interp(tau, t, x, left=x[0])

    for k in (3, 10, 25, 59):
        a, b = t[k] - n * T, t[k]
        knots = [tk for tk in t if a < tk < b]
        val, _ = si.quad(xin, a, b, points=knots or None, limit=200, epsabs=1e-13)
        assert abs(val / (n * T) - y[k]) <= 1e-11


def test_window_shorter_than_a_sample_raises():
    with pytest.raises(ShapingError, match="shorter than one sample"):
        Sma(0.002, 0.0015)
    for bad in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ShapingError):
            Sma(0.002, bad)
        with pytest.raises(ShapingError):
            Sma(bad, 0.02)
    with pytest.raises(ShapingError):
        DoubleSma(0.002, 0.02, 0.001)


TVP = Tvp(A=10.0, ta=0.2, tc=0.3)   # 10 rad/s², cruise 2 rad/s


@pytest.mark.parametrize("T", [0.002, 0.001])
def test_double_sma_derivatives_against_continuous(T):
    """Central differences of the discrete double-SMA output against the exact continuous-time
    double SMA of the TVP (closed form, truncated powers): error bounds of DoubleSma.derivatives."""
    T1, T2 = 0.02, 0.03
    f = DoubleSma(T, T1, T2)
    t = np.arange(0.0, TVP.duration + 0.1, T)
    D = f.derivatives(TVP(t)[:, None])
    assert D.shape == (5, t.size, 1)
    tc = t - 2 * T
    fine = np.linspace(-0.01, TVP.duration + 0.1, 20001)
    peak = [np.max(np.abs(double_sma_exact(TVP, T1, T2, fine, m))) for m in range(5)]
    err = [np.abs(D[m, :, 0] - double_sma_exact(TVP, T1, T2, tc, m)) for m in range(5)]
    assert np.max(err[0]) <= 1.01 * T**2 / 6 * peak[2]
    assert np.max(err[1]) <= 1.01 * T**2 / 3 * peak[3]
    assert np.max(err[2]) <= 1.01 * T**2 / 4 * peak[4]
    assert np.max(err[3]) <= T * peak[4]
    # q4 never beyond the extreme values of y_c⁽⁴⁾, which obey |y⁽⁴⁾| ≤ 4 A/(T1 T2) (here A/(T1 T2)),
    # up to the rounding of a 4th difference: Σ|coefficients| = 16 times ~50 ulp of |y| over T⁴
    roundoff = 16 * 50 * np.finfo(float).eps * np.max(np.abs(D[0])) / T**4
    assert np.max(np.abs(D[4])) <= peak[4] + roundoff
    assert peak[4] <= 4 * TVP.A / (T1 * T2) and math.isclose(peak[4], TVP.A / (T1 * T2), rel_tol=1e-9)
    assert peak[3] <= 2 * TVP.A / min(T1, T2)
    # exact (to rounding) where the 5-sample stencil sees one quartic piece
    jumps = np.add.outer(TVP.knots, [0.0, T1, T2, T1 + T2]).ravel()
    far = np.min(np.abs(np.subtract.outer(tc, jumps)), axis=1) > 2.5 * T
    assert np.max(err[3][far]) <= 1e-6 * peak[3]
    assert np.max(err[4][far]) <= roundoff


def test_double_sma_smoothness():
    """Continuous 1st..3rd derivatives: sample-to-sample changes of q⁽³⁾ stay O(T) while q⁽⁴⁾ has
    jumps of order A/(T1T2)."""
    T1, T2, T = 0.02, 0.03, 0.001
    t = np.arange(0.0, TVP.duration + 0.1, T)
    D = DoubleSma(T, T1, T2).derivatives(TVP(t)[:, None])[:, :, 0]
    q4max = TVP.A / (T1 * T2)
    assert np.max(np.abs(np.diff(D[3]))) <= T * q4max * 1.01
    assert np.max(np.abs(np.diff(D[2]))) <= T * np.max(np.abs(D[3])) * 1.01
    assert np.max(np.abs(np.diff(D[4]))) >= 0.2 * q4max     # a genuine jump in the 4th


def test_step_derivatives_equal_array():
    f = DoubleSma(0.002, 0.02)
    rng = np.random.default_rng(5)
    x = np.cumsum(np.cumsum(rng.normal(size=(80, 2)), axis=0), axis=0) * 1e-3
    D = f.derivatives(x, order=4)
    f.reset(x[0])
    S = np.stack([f.step_derivatives(xk, order=4) for xk in x], axis=1)
    np.testing.assert_allclose(S, D, rtol=1e-10, atol=1e-10 * np.max(np.abs(D)))
    assert f.derivatives(x, order=2).shape == (3, 80, 2)
    with pytest.raises(ShapingError, match="order"):
        f.derivatives(x, order=5)


def test_double_sma_is_two_smas():
    f = DoubleSma(0.002, 0.02, 0.03)
    assert math.isclose(f.delay, 0.05) and math.isclose(f.design_delay, 0.05)
    x = np.random.default_rng(1).normal(size=(100, 2))
    np.testing.assert_allclose(f.apply(x), Sma(0.002, 0.03).apply(Sma(0.002, 0.02).apply(x)), atol=1e-13)
    assert DoubleSma(0.002, 0.02).stages[1].window_samples == 10
