"""A user trial's finding (2026-12-24, usertrial2 Q8): ZvSma(0.002, 0.001) did not finish in 60 s — the series
connection convolved two dense kernels of 167,000 and 500,000 taps (O(N·M)). Long kernels now shift-and-add the
sparser one's impulses; the result is np.convolve's to rounding."""

import numpy as np
import pytest

import pitom.shaping.base as base
from pitom.shaping import ZvSma
from pitom.shaping.base import Kernel


def _kernel(rng, n_lags, span):
    lags = np.sort(rng.choice(span, n_lags, replace=False))
    w = rng.uniform(0.1, 1.0, n_lags)
    return Kernel(lags=lags, weights=w / w.sum(), period=0.002)


@pytest.mark.parametrize("seed", range(20))
def test_the_shift_and_add_route_is_np_convolve_to_rounding(seed, monkeypatch):
    rng = np.random.default_rng(seed)
    a, b = _kernel(rng, int(rng.integers(1, 5)), 400), _kernel(rng, int(rng.integers(50, 300)), 600)
    want = np.convolve(a.dense(), b.dense())
    monkeypatch.setattr(base, "_DENSE_CONVOLVE_MAX", 0)  # the long-kernel route on these short kernels
    for got in (a.convolve(b), b.convolve(a)):
        dense = got.dense()
        assert dense.size == want.size
        # each tap a sum of at most len(a.lags) products of weights ≤ 1: rounding ≤ J ε of the tap's size
        assert np.max(np.abs(dense - want)) <= 4 * a.lags.size * np.finfo(float).eps * want.max()
        assert set(got.lags.tolist()) == set(np.flatnonzero(want).tolist())


def test_a_slow_mode_builds():
    z = ZvSma(0.002, 0.001)  # T_m = 1000 s: 500,000 taps
    assert z.sma.window == pytest.approx(1000.0) and z.delay > 1000.0


@pytest.mark.parametrize("seed", range(10))
def test_the_fft_route_is_np_convolve_to_rounding(seed, monkeypatch):
    # review22 D2: two dense long kernels (two slow SMAs) took the shift-and-add loop, O(N·M) in Python
    rng = np.random.default_rng(100 + seed)
    a, b = _kernel(rng, int(rng.integers(70, 300)), 400), _kernel(rng, int(rng.integers(70, 300)), 600)
    want = np.convolve(a.dense(), b.dense())
    monkeypatch.setattr(base, "_DENSE_CONVOLVE_MAX", 0)
    got = a.convolve(b)
    dense = got.dense()
    assert set(got.lags.tolist()) == set(np.flatnonzero(want).tolist())  # the support exactly
    assert np.max(np.abs(dense - want)) <= 1e-13 * want.max()  # FFT rounding: ≈ ε log N of the largest tap
    assert got.weights.sum() == pytest.approx(1.0, abs=1e-14)


def test_two_slow_smas_build():
    from pitom.shaping import DoubleSma

    d = DoubleSma(0.002, 60.0, 40.0)  # 30,000 and 20,000 taps (a Cascade: Kernel.convolve): the FFT route
    assert d.delay == pytest.approx(100.0, rel=1e-9)  # (the windows' sum, as for short windows)
    short = DoubleSma(0.002, 0.06, 0.04)
    assert short.delay == pytest.approx(0.1, rel=1e-9)
