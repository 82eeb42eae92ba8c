"""Review 8: _driver._end_cap, the tangent cap at a ramp end whose boundary speed is the joint's ṡ_max (5.7),
against finite differences of K_i(s) = q̇_max,i²/f'_i(s)² (5.5) on a quadratic Bézier's linear f': every sign of
f'_i and f''_i at both ends, and the cases where no cap applies (a ramp of zero length, a boundary speed below the
limit, f'_i = 0 at the end)."""

import numpy as np
import pytest

from pitom.planning import _driver as D
from pitom.planning._core import I_SA, I_SC, I_SD0, I_SDF

QD = np.array([2.0, 3.0])


def _case(g0, m):
    g0, m = np.asarray(g0, float), np.asarray(m, float)
    kdq = np.array([g0, g0 + m])
    kddq = np.array([m, m])

    def K(s):  # the joint's ṡ_max² (5.7), the smallest over the joints with f'_i ≠ 0
        f = g0 + m * s
        with np.errstate(divide="ignore"):
            return np.min(np.where(f != 0.0, QD**2 / f**2, np.inf))
    return kdq, kddq, K


def _slope(K, s, d, h=1e-5):
    """dK/ds at the end s towards the inside (d = ±1): one-sided, second order (error ~h² K''')."""
    return (-3.0 * K(s) + 4.0 * K(s + d * h) - K(s + 2 * d * h)) / (2.0 * h)


def _shape(s_a, s_c, sd0, sdf):
    shp = np.zeros(7)
    shp[I_SA], shp[I_SC], shp[I_SD0], shp[I_SDF] = s_a, s_c, sd0, sdf
    return shp


@pytest.mark.parametrize("g0, m", [([1.0, -0.5], [0.8, -1.5]), ([-1.0, 0.5], [0.8, 1.5]), ([1.0, 0.4], [-0.3, 0.2]),
                                   ([-1.2, 0.3], [-0.4, -0.1])])
def test_end_cap_is_the_tangent_condition_at_both_ends(g0, m):
    kdq, kddq, K = _case(g0, m)
    s_a, s_c = 0.2, 0.7
    cap = D._end_cap(_shape(s_a, s_c, np.sqrt(K(0.0)), 0.0), kdq, kddq, QD)
    want = K(0.0) + s_a * _slope(K, 0.0, 1.0)  # (w² − ṡ_0²)/s_a = dK/ds(0)
    assert cap == pytest.approx(want, rel=1e-6, abs=1e-6)
    cap = D._end_cap(_shape(s_a, s_c, 0.0, np.sqrt(K(1.0))), kdq, kddq, QD)
    want = K(1.0) + (1.0 - s_c) * _slope(K, 1.0, -1.0)  # mirrored: towards the inside of the last ramp
    assert cap == pytest.approx(want, rel=1e-6, abs=1e-6)


def test_end_cap_none_where_it_does_not_apply():
    kdq, kddq, K = _case([1.0, -0.5], [0.8, -1.5])
    at0, at1 = np.sqrt(K(0.0)), np.sqrt(K(1.0))
    assert D._end_cap(_shape(0.0, 1.0, at0, at1), kdq, kddq, QD) == np.inf  # no ramps
    assert D._end_cap(_shape(0.2, 0.7, 0.99 * at0, 0.99 * at1), kdq, kddq, QD) == np.inf  # below the limit
    assert D._end_cap(_shape(0.2, 0.7, 0.0, 0.0), kdq, kddq, QD) == np.inf  # from and to rest
    # f'_1 = 0 at s = 0: joint 1 imposes nothing there, joint 2 at its limit does
    kdq2, kddq2, K2 = _case([0.0, -0.5], [0.8, -1.5])
    cap = D._end_cap(_shape(0.2, 0.7, np.sqrt(K2(0.0)), 0.0), kdq2, kddq2, QD)
    assert np.isfinite(cap) and cap == pytest.approx(K2(0.0) + 0.2 * _slope(K2, 0.0, 1.0), rel=1e-6)
