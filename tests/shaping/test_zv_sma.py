"""ZV+SMA (4.25)/(4.26): delays of Section 4.1.2 and the Figure 4.3 comparison with EI and SMA."""

from __future__ import annotations

import math

import numpy as np
import scipy.optimize as so

from pitom.shaping import Ei, Sma, Zv, ZvSma

F1 = 10.0          # first mode [Hz]; Figure 4.3 targets 10–20 Hz
T = 0.002          # planner period [s]


def test_4_26_parameters_and_delays():
    f = ZvSma(T, F1)
    ei = Ei(T, 1.5 * F1)  # EI centred on the band, as in Figure 4.3
    # exact designs: T_m = 1/f_n1, T_z = 1/(3 f_n1); delay 4(3 f_n1)⁻¹, EI 2(3 f_n1)⁻¹ (Section 4.1.2)
    assert math.isclose(f.sma.design_window, 1 / F1, rel_tol=1e-15)
    assert math.isclose(f.zv.design_delay, 1 / (3 * F1), rel_tol=1e-15)
    assert math.isclose(f.design_delay, 4 / (3 * F1), rel_tol=1e-15)
    assert math.isclose(ei.design_delay, 2 / (3 * F1), rel_tol=1e-15)
    assert math.isclose(f.design_delay / ei.design_delay, 2.0, rel_tol=1e-15)
    # ZV's delay (4.22) is half of the S-curve's jerk period (4.9)/(4.11) for one mode
    assert math.isclose(Zv(T, F1).design_delay, 0.5 / F1, rel_tol=1e-15)
    # realized at 2 ms: T_z = 16.67 → 17 samples, T_m = 50 samples
    assert f.zv.length == 17 and f.sma.window_samples == 50
    assert math.isclose(f.delay, 0.134) and abs(f.delay - f.design_delay) <= T / 2
    assert math.isclose(f.group_delay, f.delay / 2)
    # the short point-to-point comparison of Section 4.1.2: S-curve ≥ 3/f_n1 vs 4/(3 f_n1)
    assert f.design_delay < 3 / F1


def test_4_25_is_the_product():
    f = ZvSma(T, F1)
    fr = np.linspace(0.0, 100.0, 2001)
    prod = f.stages[0].design_frequency_response(fr) * f.stages[1].design_frequency_response(fr)
    np.testing.assert_allclose(f.design_frequency_response(fr), prod, atol=1e-14)
    w = 2 * np.pi * fr[1:]
    Tz, Tm = 1 / (3 * F1), 1 / F1
    by_hand = (1 + np.exp(-1j * Tz * w)) * (1 - np.exp(-1j * Tm * w)) / (2j * Tm * w)   # (4.25), 1/j
    np.testing.assert_allclose(f.design_frequency_response(fr[1:]), by_hand, atol=1e-14)
    # zeros at f_n1, 1.5 f_n1, 2 f_n1 (design and realized: 50·T = 0.1 s exactly; ZV at 1/(2·17T))
    assert np.max(np.abs(f.design_frequency_response(np.array([F1, 1.5 * F1, 2 * F1])))) <= 1e-15
    assert np.max(np.abs(f.frequency_response(np.array([F1, 2 * F1, 1 / (2 * 17 * T)])))) <= 1e-12


def _peak(fun, lo, hi):
    grid = np.linspace(lo, hi, 20001)
    i = int(np.argmax(fun(grid)))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    if i in (0, grid.size - 1):
        return grid[i], fun(grid[i])
    r = so.minimize_scalar(lambda x: -fun(x), bounds=(a, b), method="bounded", options={"xatol": 1e-10})
    return r.x, -r.fun


def test_figure_4_3_peak_magnitudes():
    """Peak |H| over 10–20 Hz. Closed forms (independent of the package):
    ZV+SMA |cos(πf/30)| |sinc(f/10)|, EI(15 Hz, 5 %) |(1−V)/2 + (1+V)/2 cos(πf/15)| (peak 0.2125 at
    the band edges), SMA(0.1 s) |sinc(f/10)| (first side lobe, 0.2172 at 14.30 Hz).
    Measured ratios: 0.227 (vs EI) and 0.222 (vs SMA); the thesis reads ≈ 15 % and ≈ 20 % off
    its figure. Asserted: the closed-form values, and both ratios below 1/4."""
    V = 0.05
    zvsma = ZvSma(T, F1)
    ei = Ei(T, 1.5 * F1, tolerance=V)
    sma = Sma(T, 1 / F1)

    def zs_closed(f):
        return np.abs(np.cos(np.pi * f / 30)) * np.abs(np.sinc(f / 10))

    def ei_closed(f):
        return np.abs((1 - V) / 2 + (1 + V) / 2 * np.cos(np.pi * f / 15))

    def sma_closed(f):
        return np.abs(np.sinc(f / 10))

    f = np.linspace(10, 20, 4001)
    np.testing.assert_allclose(np.abs(zvsma.design_frequency_response(f)), zs_closed(f), atol=1e-14)
    np.testing.assert_allclose(np.abs(ei.design_frequency_response(f)), ei_closed(f), atol=1e-14)
    np.testing.assert_allclose(np.abs(sma.design_frequency_response(f)), sma_closed(f), atol=1e-14)

    f_zs, p_zs = _peak(zs_closed, 10, 20)
    f_ei, p_ei = _peak(ei_closed, 10, 20)
    f_sma, p_sma = _peak(sma_closed, 10, 20)
    assert abs(p_ei - (0.25 - 0.75 * V)) <= 1e-12 and f_ei in (10.0, 20.0)   # cos(2π/3) = −½
    x = so.brentq(lambda x: np.tan(np.pi * x) - np.pi * x, 1.2, 1.49)           # side lobe of sinc
    assert abs(f_sma - 10 * x) <= 1e-6 and abs(p_sma - abs(np.sinc(x))) <= 1e-12
    assert abs(p_zs - 0.048225) <= 1e-6 and abs(f_zs - 12.07) <= 0.01
    assert abs(p_zs / p_ei - 0.2269) <= 1e-3 and abs(p_zs / p_sma - 0.2220) <= 1e-3
    assert p_zs / p_ei < 0.25 and p_zs / p_sma < 0.25

    # the realized filters at 2 ms keep the ordering (|H_realized| within the rounding bounds)
    fr = np.linspace(10, 20, 2001)
    r_zs = np.max(np.abs(zvsma.frequency_response(fr)))
    r_ei = np.max(np.abs(ei.frequency_response(fr)))
    r_sma = np.max(np.abs(sma.frequency_response(fr)))
    assert r_zs < 0.25 * r_ei and r_zs < 0.25 * r_sma
    # ZV+SMA is a low-pass filter (|H| ≤ 1/(π f T_m), the sinc envelope), EI is not: it comes back
    # to 1 at 30 Hz
    assert abs(ei.design_frequency_response(30.0)) > 0.99
    fh = np.linspace(20, 200, 2000)
    assert np.all(np.abs(zvsma.design_frequency_response(fh)) <= 1 / (np.pi * fh / F1) + 1e-15)
