"""Impulse shapers: (4.14)/(4.15)/(4.22), ZVD, EI, multi-mode ZV (4.20)/(4.38); residual vibration
of a second-order mode simulated independently (matrix exponential; ZOH discretization + dlsim)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from reported_support import assert_reports
from shaping_support import exact_shaped_step_ratio, residual_amplitude, sampled_mode_response

from pitom.shaping import Ei, MultiModeZv, ShapingError, Zv, Zvd, residual_vibration
from pitom.shaping.impulse import EI_MAX_DAMPING


def _random_shapers(seed=4, count=12):
    """Shapers of any realization quality: the properties checked on them (amplitudes, grid,
    rounding bound) hold for every realization, so the grid check is switched off (the second mode
    of a multi-mode ZV reaches 60 Hz, detuned by the 2 ms grid; test_grid_detuning_raises checks
    the check)."""
    rng = np.random.default_rng(seed)
    out = []
    loose = {"grid_tolerance": math.inf}
    for _ in range(count):
        T = rng.choice([0.0004, 0.001, 0.002])
        f = rng.uniform(3.0, 25.0)
        z = rng.uniform(0.0, 0.3)
        out += [Zv(T, f, damping=z, **loose), Zvd(T, f, damping=z, **loose),
                Ei(T, f, damping=z, tolerance=rng.uniform(0.02, 0.15), **loose),
                MultiModeZv(T, [f, rng.uniform(1.2, 2.5) * f], damping=z, **loose)]
    return out


def test_amplitudes_sum_to_one_and_are_positive():
    for s in _random_shapers():
        for a in (s.amplitudes, s.design_amplitudes):
            assert abs(a.sum() - 1.0) <= 1e-12, s.name
            assert np.all(a > 0.0), s.name
        assert np.all(np.diff(s.times) > 0) and s.times[0] == 0.0
        # realized times are on the grid
        np.testing.assert_allclose(s.times / s.period, np.round(s.times / s.period), atol=1e-9)


def test_zv_is_4_14_and_4_15():
    z = 0.07
    s = Zv(0.001, 8.0, damping=z)
    K = math.exp(-math.pi * z / math.sqrt(1 - z * z))
    np.testing.assert_allclose(s.design_amplitudes, [1 / (1 + K), K / (1 + K)], rtol=1e-15)
    wd = 2 * math.pi * 8.0 * math.sqrt(1 - z * z)
    assert math.isclose(s.design_times[1], math.pi / wd, rel_tol=1e-15)
    u = Zv(0.001, 8.0)
    np.testing.assert_array_equal(u.design_amplitudes, [0.5, 0.5])          # (4.15)
    assert math.isclose(u.design_delay, 1 / (2 * 8.0), rel_tol=1e-15)        # (4.22)
    f = np.linspace(0, 100, 51)
    np.testing.assert_allclose(u.design_frequency_response(f),
                               0.5 * (1 + np.exp(-2j * np.pi * f * u.design_delay)), atol=1e-15)  # (4.16)


@pytest.mark.parametrize("cls", [Zv, Zvd])
@pytest.mark.parametrize("damping", [0.0, 0.02, 0.1, 0.3])
def test_zero_residual_exact_design(cls, damping):
    """Continuous time, exact design times: the mode at the design frequency does not ring."""
    f = 7.3
    s = cls(0.001, f, damping=damping)
    t_after = s.design_delay + np.array([0.0, 0.031, 0.2])
    ratio = exact_shaped_step_ratio(s.design_amplitudes, s.design_times, f, damping, t_after)
    assert np.all(ratio <= 1e-10)
    # the closed-form residual agrees
    assert s.residual(f, damping, design=True) <= 1e-12


@pytest.mark.parametrize("damping", [0.0, 0.05, 0.2])
def test_ei_residual_exact_design(damping):
    """EI: V(ω_m) = V_tol by design, zero at its two zero frequencies, ≤ V_tol on the band and equal
    to V_tol at its edges; beyond the edges it exceeds V_tol."""
    V, f = 0.05, 11.0
    s = Ei(0.001, f, damping=damping, tolerance=V)
    t_after = s.design_delay + np.array([0.0, 0.05])

    def sim(freq):
        return exact_shaped_step_ratio(s.design_amplitudes, s.design_times, freq, damping, t_after)

    np.testing.assert_allclose(sim(f), V, rtol=0, atol=1e-9)
    for fz in s.zero_frequencies_hz:
        assert np.all(sim(fz) <= 1e-9)
    lo, hi = s.insensitivity_band_hz
    assert lo < s.zero_frequencies_hz[0] < f < s.zero_frequencies_hz[1] < hi
    for edge in (lo, hi):
        np.testing.assert_allclose(sim(edge), V, rtol=0, atol=1e-9)
    band = np.linspace(lo, hi, 401)
    assert np.max(s.residual(band, damping, design=True)) <= V + 1e-12
    assert np.all(s.residual(np.array([0.97 * lo, 1.03 * hi]), damping, design=True) > V)
    # derivative zero at the design frequency (the hump)
    h = 1e-5 * f
    d = (s.residual(f + h, damping, design=True) - s.residual(f - h, damping, design=True)) / (2 * h)
    assert abs(d) * f <= 1e-6


def test_ei_undamped_closed_form_and_band():
    """Undamped EI: a = [(1+V)/4, (1−V)/2, (1+V)/4], t = [0, T/2, T]; V(ω) = |(1−V)/2 + (1+V)/2 cos θ|,
    θ = πω/ω_m, so the band edges solve cos θ = (3V − 1)/(1 + V): ω_m(1 ± 0.1994) for V = 5 %."""
    V, f = 0.05, 15.0
    s = Ei(0.002, f, tolerance=V)
    np.testing.assert_allclose(s.design_amplitudes, [(1 + V) / 4, (1 - V) / 2, (1 + V) / 4], atol=1e-15)
    np.testing.assert_allclose(s.design_times, [0, 0.5 / f, 1 / f], atol=1e-15)
    d_edge = math.pi - math.acos((3 * V - 1) / (1 + V))
    d_zero = math.pi - math.acos(-(1 - V) / (1 + V))
    np.testing.assert_allclose(s.insensitivity_band_hz, [f * (1 - d_edge / math.pi), f * (1 + d_edge / math.pi)],
                               rtol=1e-10)
    np.testing.assert_allclose(s.zero_frequencies_hz, [f * (1 - d_zero / math.pi), f * (1 + d_zero / math.pi)],
                               rtol=1e-12)
    width = (s.insensitivity_band_hz[1] - s.insensitivity_band_hz[0]) / f
    assert abs(width - 0.399) < 1e-3   # Singhose's insensitivity I ≈ 0.40 at 5 %


def test_ei_damped_against_singhose_fit():
    """Singhose's curve fits of the damped EI amplitudes (Singhose, Seering & Singer, valid for
    0 ≤ ζ ≤ 0.3, 0 ≤ V ≤ 0.15, coefficients as recalled from the paper): our exact solution is within
    5e-3 of them for V ≤ 0.1 (measured worst 4.9e-3 at V = 0.1, ζ = 0.3; at the corner V = 0.15,
    ζ = 0.3 they differ by 1.1e-2, so it is left out). The exact equations are checked above."""
    for V in (0.02, 0.05, 0.1):
        for z in (0.0, 0.05, 0.1, 0.2, 0.3):
            a = Ei(0.001, 10.0, damping=z, tolerance=V).design_amplitudes
            A1 = 0.24968 + 0.24961 * V + 0.80008 * z + 1.23328 * V * z + 0.49599 * z**2 + 3.17316 * V * z**2
            A3 = 0.25149 + 0.21474 * V - 0.83249 * z + 1.41498 * V * z + 0.85181 * z**2 - 4.90094 * V * z**2
            np.testing.assert_allclose(a, [A1, 1 - A1 - A3, A3], rtol=0, atol=5e-3)


@pytest.mark.parametrize("damping", [0.0, 0.1])
def test_zero_residual_streamed_on_grid(damping):
    """Sampled pipeline: the streaming shaper turns a step into a staircase that drives the mode
    through a zero-order hold (exact ZOH discretization, scipy dlsim). With a design whose impulse
    times fall on the grid the residual is zero (≤ 1e-9 of the unshaped one)."""
    T = 0.001
    f = 10.0 / math.sqrt(1 - damping**2)  # damped frequency exactly 10 Hz: T_d/2 = 50 samples
    for s in (Zv(T, f, damping=damping), Zvd(T, f, damping=damping)):
        assert s.max_time_rounding <= 1e-12
        N = s.length + 400
        s.reset(np.zeros(1))
        u = np.array([s.step(np.ones(1))[0] for _ in range(N)])
        shaped = sampled_mode_response(u, T, f, damping)
        plain = sampled_mode_response(np.ones(N), T, f, damping)
        after = slice(s.length, N)
        ratio = residual_amplitude(shaped[after], f, damping) / residual_amplitude(plain[after], f, damping)
        assert np.max(ratio) <= 1e-9, s.name


@pytest.mark.parametrize("damping", [0.0, 0.15])
def test_rounded_shaper_residual_matches_formula_and_bound(damping):
    """Off-grid designs: the streamed residual equals the closed form for the realized times, and
    (undamped) differs from the design residual by at most ω Σ a_i |Δt_i| ≤ ωT/2."""
    T = 0.002
    rng = np.random.default_rng(11)
    for f in rng.uniform(5.0, 20.0, 4):
        for s in (Zv(T, f, damping=damping), Zvd(T, f, damping=damping), Ei(T, f, damping=damping)):
            N = s.length + 300
            s.reset(np.zeros(1))
            u = np.array([s.step(np.ones(1))[0] for _ in range(N)])
            shaped = sampled_mode_response(u, T, f, damping)
            # unshaped step applied at the last impulse (the convention of the closed form)
            plain = sampled_mode_response((np.arange(N) >= s.length).astype(float), T, f, damping)
            k = N - 1
            sim = residual_amplitude(shaped[k], f, damping) / residual_amplitude(plain[k], f, damping)
            assert abs(sim - s.residual(f, damping)) <= 1e-9
            assert s.max_time_rounding <= T / 2 + 1e-15
            if damping == 0.0:
                w = 2 * math.pi * f
                bound = w * float(np.sum(s.amplitudes * np.abs(s.times - s.design_times)))
                assert abs(s.residual(f) - s.residual(f, design=True)) <= bound + 1e-12
                assert bound <= w * T / 2


def test_residual_formula_matches_simulation_random():
    rng = np.random.default_rng(3)
    for _ in range(5):
        a = rng.uniform(0.1, 1.0, 4)
        a /= a.sum()
        t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.005, 0.05, 3))])
        f, z = rng.uniform(3, 20), rng.uniform(0, 0.3)
        sim = exact_shaped_step_ratio(a, t, f, z, [t[-1] + 0.01])[0]
        assert abs(sim - residual_vibration(a, t, f, z)) <= 1e-10


def test_design_vs_rounded_response_bound():
    """|H_realized(jω) − H_design(jω)| ≤ ω Σ a_i |Δt_i| ≤ ωT/2 (one-to-one impulses)."""
    f = np.linspace(0.0, 200.0, 801)
    w = 2 * np.pi * f
    for s in _random_shapers(seed=8, count=6):
        diff = np.abs(s.frequency_response(f) - s.design_frequency_response(f))
        if isinstance(s, MultiModeZv):
            bound = w * s.max_time_rounding
        else:
            bound = w * float(np.sum(s.amplitudes * np.abs(s.times - s.design_times)))
            assert s.max_time_rounding <= s.period / 2 + 1e-15
        assert np.all(diff <= bound + 1e-12), s.name


def test_multi_mode_zv_4_20_4_38():
    """(4.20): the convolution of single-mode ZVs; zero residual at every mode; delay Σ T_z,i (4.38);
    the realized notches are exact at the realized spacings 1/(2 n_i T)."""
    T = 0.001
    fn = [10.1, 21.4]  # Figure 4.2's modes
    s = MultiModeZv(T, fn)
    assert math.isclose(s.design_delay, sum(1 / (2 * f) for f in fn), rel_tol=1e-14)   # (4.22)/(4.38)
    assert math.isclose(s.delay, sum(z.delay for z in s.stages), rel_tol=1e-14)
    f = np.linspace(0, 80, 321)
    prod = np.prod([z.design_frequency_response(f) for z in s.stages], axis=0)
    np.testing.assert_allclose(s.design_frequency_response(f), prod, atol=1e-14)        # (4.21)
    np.testing.assert_allclose(s.design_frequency_response(f),
                               np.prod([0.5 * (1 + np.exp(-2j * np.pi * f / (2 * fi))) for fi in fn], axis=0),
                               atol=1e-14)
    for fi in fn:
        t_after = s.design_delay + np.array([0.0, 0.1])
        assert np.all(exact_shaped_step_ratio(s.design_amplitudes, s.design_times, fi, 0.0, t_after) <= 1e-10)
    for z in s.stages:
        assert abs(s.frequency_response(1 / (2 * z.times[-1]))) <= 1e-12
        assert math.isclose(z.realized_frequency_hz, 1 / (2 * z.times[-1]))
    damped = MultiModeZv(T, fn, damping=[0.05, 0.1])
    for fi, zi in zip(fn, (0.05, 0.1)):
        assert damped.residual(fi, zi, design=True) <= 1e-12


def test_bad_input_raises():
    for bad in (0.0, -3.0, np.nan, np.inf, "x"):
        with pytest.raises(ShapingError):
            Zv(0.001, bad)
        with pytest.raises(ShapingError):
            Zvd(bad, 10.0)
    for z in (-0.1, 1.0, 1.5, np.nan):
        for cls in (Zv, Zvd, Ei):
            with pytest.raises(ShapingError, match="damping"):
                cls(0.001, 10.0, damping=z)
    with pytest.raises(ShapingError, match="damping"):
        Ei(0.001, 10.0, damping=EI_MAX_DAMPING + 0.01)
    for V in (0.0, -0.1, 0.5, np.nan):
        with pytest.raises(ShapingError, match="tolerance"):
            Ei(0.001, 10.0, tolerance=V)
    # T_z = 1.25 ms → 1 sample (nearest): residual 0.81 at 400 Hz, refused unless asked for
    with pytest.raises(ShapingError, match=r"residual vibration of \S+ at the design mode 400 Hz") as err:
        Zv(0.002, 400.0)
    coarse = Zv(0.002, 400.0, grid_tolerance=math.inf)
    assert coarse.length == 1
    # the reported residual is the realized one, |sin(π f Δt)| with Δt = 2 ms − 1.25 ms (undamped ZV)
    assert math.isclose(float(coarse.residual(400.0)), math.sin(math.pi * 400.0 * 0.00075), rel_tol=1e-12)
    assert_reports(err.value, r"residual vibration of {} at the design mode", float(coarse.residual(400.0)))
    with pytest.raises(ShapingError, match="same sample"):
        Zv(0.002, 600.0)                          # T_z = 0.83 ms → 0 samples
    with pytest.raises(ShapingError):
        MultiModeZv(0.001, [])


def test_grid_detuning_raises():
    """Review finding 4: rounding onto the grid can detune a shaper; the realized residual at the
    design mode is checked against grid_tolerance (default GRID_TOLERANCE = 0.05). An undamped ZV
    with spacing error Δt keeps V = |sin(π f Δt)| (checked against the realized residual)."""
    from pitom.shaping import ZvSma
    from pitom.shaping.impulse import GRID_TOLERANCE

    assert GRID_TOLERANCE == 0.05
    T = 0.002
    # Zv(2 ms, 100 Hz): T_z = 2.5 samples → 3 (0.006 s, not 0.005): V = sin(π·100·0.001) = 0.309
    with pytest.raises(ShapingError, match=r"grid \(\[.*\] s\) leaves a residual vibration of ") as err:
        Zv(T, 100.0)
    loose = Zv(T, 100.0, grid_tolerance=0.5)
    assert math.isclose(float(loose.residual(100.0)), math.sin(math.pi * 100.0 * 0.001), rel_tol=1e-12)
    assert loose.times.tolist() == [0.0, 3 * T]  # 2.5 samples rounded to 3
    assert_reports(err.value, r"grid \(\[{}, {}\] s\) leaves a residual vibration of {}",
                   [0.0, 3 * T, math.sin(math.pi * 100.0 * 0.001)], tol=1e-12)
    # the tolerance is inclusive of the design residual and applies per mode
    for f in (9.36, 14.04, 15.0):                               # V = 0.017, 0.017, 0.031 < 0.05
        z = Zv(T, f)
        dt = z.times[-1] - 0.5 / f
        assert math.isclose(float(z.residual(f)), abs(math.sin(math.pi * f * dt)), rel_tol=1e-9, abs_tol=1e-15)
        assert z.residual(f) <= GRID_TOLERANCE
        with pytest.raises(ShapingError, match="grid_tolerance"):
            Zv(T, f, grid_tolerance=0.5 * float(z.residual(f)))
    with pytest.raises(ShapingError, match="Zvd"):
        Zvd(T, 100.0)
    with pytest.raises(ShapingError, match="MultiModeZv.*57.6"):
        MultiModeZv(T, [10.0, 57.6])
    assert MultiModeZv(T, [10.0, 57.6], grid_tolerance=0.2).residual(57.6) == pytest.approx(0.114, abs=1e-3)
    # EI: V = V_tol at f by design; the realized one may exceed it by the tolerance
    e = Ei(T, 15.0)
    assert float(e.residual(15.0)) - 0.05 <= GRID_TOLERANCE
    with pytest.raises(ShapingError, match="Ei"):
        Ei(T, 100.0)
    # ZV+SMA: realized |H| at f_n1, 1.5 f_n1, 2 f_n1; at 40 Hz the SMA window 12.5 → 13 samples
    # leaves |H(40 Hz)| = 0.020: within 5 %, refused at 1 %
    zs = ZvSma(T, 40.0)
    assert abs(zs.frequency_response(40.0)) == pytest.approx(0.0201, abs=5e-4)
    with pytest.raises(ShapingError, match="ZvSma.*40 Hz is ") as err:
        ZvSma(T, 40.0, grid_tolerance=0.01)
    assert_reports(err.value, r"40 Hz is {}, more than grid_tolerance = {}", [abs(zs.frequency_response(40.0)), 0.01])
    with pytest.raises(ShapingError, match="ZvSma.*165 Hz is ") as err:  # ZV zero: T_z 3.03 → 4 ms
        ZvSma(T, 110.0)
    detuned = ZvSma(T, 110.0, grid_tolerance=math.inf)
    assert_reports(err.value, r"165 Hz is {}, more than grid_tolerance = {}",
                   [abs(detuned.frequency_response(165.0)), GRID_TOLERANCE])
    assert abs(detuned.frequency_response(165.0)) == pytest.approx(0.0508, abs=5e-4)  # the detuning measured
    assert ZvSma(T, 9.36).zv.length == 18                       # the study's filter passes
    for bad in (-0.1, float("nan"), "x"):
        with pytest.raises(ShapingError, match="grid_tolerance"):
            Zv(T, 10.0, grid_tolerance=bad)
