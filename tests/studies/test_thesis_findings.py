"""Issue 14: where pitom and the thesis disagree, the measured experiment that explains it
(docs/compare.md, "Thesis claims → pitom → verdict"). Fast checks only; whole-study runs are in
test_compare.py and tests/control."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from pitom.shaping import Ei, Sma, ZvSma

T = 0.002   # planner period [s]
F1 = 10.0   # Figure 4.3: modes between 10 and 20 Hz
BAND = np.linspace(10.0, 20.0, 20001)


def _peak(response):
    return float(np.abs(response(BAND)).max())


def test_figure_4_3_ratios_explained():
    """Item 5. The thesis: the ZV+SMA peak over 10–20 Hz is "about 15 % and 20 %" of the EI's and
    the single SMA's. Design responses (continuous times), EI at 1.5 f_n1 undamped, V = 5 %: 22.7 %
    and 22.2 %; no V ≤ 0.10 gives less than 19.9 %, 15 % needs V = 0.321. Realized on the 2 ms
    planner grid (ZV half period 16.7 → 17 samples, EI times rounded) the SMA ratio is 20.5 % — the
    thesis' 20 % — and the EI ratio 19.9 % at V = 5 %, 17.6 % at V = 1 % (the closest with a usual
    tolerance); 15 % needs V ≈ 0.29. Finding: the 20 % is the filters as realized at 500 Hz; the 15 %
    matches only an EI of ≈ 30 % tolerance."""
    zs, sma = ZvSma(T, F1), Sma(T, 1.0 / F1)
    zs_d, zs_r = _peak(zs.design_frequency_response), _peak(zs.frequency_response)

    def ei_ratio(V, realized):
        e = Ei(T, 1.5 * F1, tolerance=V, grid_tolerance=1.0)
        return (zs_r if realized else zs_d) / _peak(e.frequency_response if realized else e.design_frequency_response)

    assert ei_ratio(0.05, False) == pytest.approx(0.227, abs=0.002)
    assert zs_d / _peak(sma.design_frequency_response) == pytest.approx(0.222, abs=0.002)
    assert min(ei_ratio(V, False) for V in np.linspace(0.01, 0.10, 10)) > 0.19
    v_design = brentq(lambda V: ei_ratio(V, False) - 0.15, 0.25, 0.4, xtol=1e-6)
    assert 0.30 < v_design < 0.34                                                    # 0.321
    # as realized at 2 ms
    assert zs_r / _peak(sma.frequency_response) == pytest.approx(0.205, abs=0.003)  # the thesis' 20 %
    assert ei_ratio(0.05, True) == pytest.approx(0.199, abs=0.003)
    assert ei_ratio(0.01, True) == pytest.approx(0.176, abs=0.003)
    v_real = brentq(lambda V: ei_ratio(V, True) - 0.15, 0.25, 0.35, xtol=1e-6)
    assert 0.27 < v_real < 0.31
