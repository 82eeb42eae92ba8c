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
