"""The Filter protocol, checked on every filter: streaming == arrays, DC gain 1, delays, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pitom.errors import PitomError
from pitom.shaping import (
    Cascade, DoubleSma, Ei, Filter, MultiModeZv, ShapingError, Sma, Zv, Zvd, ZvSma,
    path_distortion, residual_vibration, samples,
)

T = 0.002  # planner period [s]

FILTERS = {
    "sma": lambda: Sma(T, 0.02),
    "double_sma": lambda: DoubleSma(T, 0.02, 0.03),
    "zv": lambda: Zv(T, 10.0),
    "zv_damped": lambda: Zv(T, 9.3, damping=0.1),
    "zvd": lambda: Zvd(T, 12.0, damping=0.05),
    "ei": lambda: Ei(T, 15.0, tolerance=0.05),
    "ei_damped": lambda: Ei(T, 15.0, damping=0.1, tolerance=0.05),
    "multi_zv": lambda: MultiModeZv(T, [10.1, 21.4], damping=[0.02, 0.05]),
    "zv_sma": lambda: ZvSma(T, 10.0),
    "cascade": lambda: Cascade([Zv(T, 12.0), Sma(T, 0.01)]),
}


@pytest.fixture(params=sorted(FILTERS))
def filt(request):
    return FILTERS[request.param]()


def test_protocol(filt):
    assert isinstance(filt, Filter)
    assert filt.period == T


def test_streaming_equals_array(filt):
    rng = np.random.default_rng(6)
    x = np.cumsum(rng.normal(size=(300, 3)), axis=0)
    y = filt.apply(x)
    filt.reset(x[0])
    ys = np.array([filt.step(xk) for xk in x])
    assert y.shape == x.shape
    np.testing.assert_allclose(ys, y, rtol=0, atol=1e-12 * np.max(np.abs(x)))


def test_dc_gain_and_step_settles_after_delay(filt):
    assert abs(filt.dc_gain - 1.0) <= 1e-12
    assert abs(filt.frequency_response(0.0) - 1.0) <= 1e-12
    assert abs(filt.design_frequency_response(0.0) - 1.0) <= 1e-12
    n = filt.length
    x = np.ones((n + 20, 2))
    x[0] = 0.0
    y = filt.apply(x)
    # a unit step at sample 1 is complete exactly `delay` later, not one sample earlier
    np.testing.assert_allclose(y[1 + n :], 1.0, rtol=0, atol=1e-14)
    assert np.all(y[n] < 1.0 - 1e-6)
    assert math.isclose(filt.delay, n * T)


def test_group_delay_is_ramp_lag_and_phase_slope(filt):
    n = filt.length
    k = np.arange(n + 50, dtype=float)
    x = (k * T)[:, None]  # unit ramp, at rest (x = 0) before the start
    y = filt.apply(x)
    np.testing.assert_allclose(y[n:, 0], x[n:, 0] - filt.group_delay, rtol=0, atol=1e-13)
    df = 1e-3
    phase = np.angle(filt.frequency_response(np.array([df])))[0]
    assert abs(-phase / (2 * math.pi * df) - filt.group_delay) <= 1e-6
    assert 0.0 < filt.group_delay < filt.delay


def test_settle_ends_at_rest(filt):
    x = np.linspace([0.0, 1.0], [1.0, -2.0], 40)
    y = filt.apply(x, settle=True)
    assert y.shape == (40 + filt.length, 2)
    np.testing.assert_allclose(y[-1], x[-1], rtol=0, atol=1e-14)


def test_response_magnitude_at_most_one(filt):
    f = np.linspace(0.0, 0.5 / T, 997)
    assert np.max(np.abs(filt.frequency_response(f))) <= 1.0 + 1e-12
    assert np.max(np.abs(filt.design_frequency_response(f))) <= 1.0 + 1e-12


def test_straight_line_is_not_distorted(filt):
    """Any unit-DC-gain filter with non-negative taps maps points of a segment into the segment;
    TVP timing so that the speed varies."""
    t = np.arange(0.0, 1.0, T)
    s = np.clip(t / 0.2, 0, 1) ** 2 * 0.1 + np.clip((t - 0.2) / 0.6, 0, 1) * 0.8  # not uniform
    s = np.minimum(s + np.clip((t - 0.8) / 0.2, 0, 1) * 0.1, 1.0)
    p0, p1 = np.array([0.4, -0.1, 0.6]), np.array([0.1, 0.3, 0.2])
    planned = p0 + s[:, None] * (p1 - p0)
    filtered = filt.apply(planned, settle=True)
    d = path_distortion(planned, filtered)
    assert d.max <= 1e-12


def test_streaming_errors(filt):
    with pytest.raises(ShapingError, match="reset"):
        filt.step(np.zeros(2))
    filt.reset(np.zeros(2))
    with pytest.raises(ShapingError, match="shape"):
        filt.step(np.zeros(3))
    filt.step(np.zeros(2))
    with pytest.raises(ShapingError, match=r"sample 1, joint 1"):
        filt.step(np.array([0.0, np.nan]))
    with pytest.raises(ShapingError, match="x0"):
        filt.reset(np.array([np.inf]))
    with pytest.raises(ShapingError):
        filt.reset(np.zeros((2, 2)))


def test_array_errors(filt):
    with pytest.raises(ShapingError, match=r"sample 3, joint 0"):
        x = np.zeros((5, 2))
        x[3, 0] = np.nan
        filt.apply(x)
    with pytest.raises(ShapingError, match=r"\(N, dof\)"):
        filt.apply(np.zeros(5))
    with pytest.raises(ShapingError):
        filt.frequency_response([np.nan])


def test_error_type():
    assert issubclass(ShapingError, PitomError) and issubclass(ShapingError, ValueError)


def test_cascade_rejects_mixed_periods():
    with pytest.raises(ShapingError, match="periods"):
        Cascade([Sma(0.002, 0.02), Sma(0.001, 0.02)])
    with pytest.raises(ShapingError):
        Cascade([])


def test_grid_rounding_rule():
    from pitom.shaping import samples

    assert samples(0.05, 0.002) == 25 and samples(0.1, 0.002) == 50      # exact multiples stay
    assert samples(0.003, 0.002) == 2                                     # 1.5 → 2 (half up)
    assert samples(0.0029, 0.002) == 1 and samples(0.0031, 0.002) == 2
    rng = np.random.default_rng(0)
    for t in rng.uniform(0, 1, 200):
        assert abs(samples(t, 0.002) * 0.002 - t) <= 0.001 + 1e-15


BAD_INPUTS = {
    # what is fed -> the part of the message that must name what is wrong
    "multi_zv_str_freq": (lambda: MultiModeZv(T, [10, "a"]), "frequencies_hz must be numeric"),
    "multi_zv_nan_freq": (lambda: MultiModeZv(T, [10, float("nan")]), r"frequencies_hz\[1\] must be finite"),
    "multi_zv_damping_len": (lambda: MultiModeZv(T, [10, 20], damping=[0.1, 0.1, 0.1]),
                             r"one value per mode \(2\), got shape \(3,\)"),
    "multi_zv_damping_str": (lambda: MultiModeZv(T, [10, 20], damping="x"), "damping must be numeric"),
    "apply_str": (lambda: Zv(T, 10).apply("abc"), r"Zv.apply: x must be numeric"),
    "apply_ragged": (lambda: Sma(T, 0.02).apply([[1, 2], [3]]), r"Sma.apply: x must be numeric"),
    "reset_str": (lambda: Zv(T, 10).reset("a"), r"Zv.reset: x0 must be numeric"),
    "step_str": (lambda: (lambda f: (f.reset([0.0]), f.step(["a"])))(Zv(T, 10)), r"Zv.step: sample 0"),
    "fr_str": (lambda: Zv(T, 10).frequency_response("a"), r"frequency_response: f_hz must be numeric"),
    "dfr_nan_zv": (lambda: Zv(T, 10).design_frequency_response(np.nan), r"design_frequency_response: f_hz"),
    "dfr_nan_sma": (lambda: Sma(T, 0.02).design_frequency_response([1.0, np.inf]), r"f_hz\[1\] must be finite"),
    "dfr_nan_zvsma": (lambda: ZvSma(T, 10).design_frequency_response(np.nan), "ZvSma.design_frequency_response"),
    "dfr_nan_cascade": (lambda: DoubleSma(T, 0.02).design_frequency_response(np.nan), "DoubleSma.design_frequency_response"),
    "pd_str": (lambda: path_distortion("a", np.zeros((2, 3))), "planned must be numeric"),
    "resid_empty": (lambda: residual_vibration([], [], 10), "non-empty 1-D"),
    "resid_mismatch": (lambda: residual_vibration([0.5, 0.5], [0, 0.1, 0.2], 10),
                       r"shapes \(2,\) and \(3,\)"),
    "resid_freq_str": (lambda: residual_vibration([0.5, 0.5], [0, 0.1], "x"),
                       "frequency_hz must be numeric"),
    "samples_str": (lambda: samples("a", T), "samples: time must be a number"),
    "samples_negative": (lambda: samples(-0.1, T), "finite and ≥ 0"),
    "samples_period": (lambda: samples(0.1, 0.0), "period must be finite"),
    "derivatives_bool_order": (lambda: DoubleSma(T, 0.02).derivatives(np.zeros((5, 1)), order=True),
                               "order must be an integer in 0..4, got True"),
}


@pytest.mark.parametrize("name", sorted(BAD_INPUTS))
def test_bad_inputs_raise_shaping_error_naming_the_problem(name):
    """Review finding 5: non-numeric, NaN, empty or mismatched inputs raise ShapingError (not a bare
    ValueError/IndexError/TypeError from numpy), and the message names the argument."""
    call, message = BAD_INPUTS[name]
    with pytest.raises(ShapingError, match=message):
        call()
