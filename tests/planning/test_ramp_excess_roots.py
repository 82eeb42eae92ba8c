"""The exact maximum of ``ramp_excess`` without ``np.roots`` (issue 13 item 4): the derivative cascade of
``_core._unit_critical_points`` against an independent solver (numpy's companion-matrix eigenvalues, plus a dense
grid) on seeded polynomials of degree ≤ 6 on [0, 1] — random coefficients over 12 decades, designed roots of h'
(double and triple, clustered 1e-9 apart, exactly at or 1e-9 from 0 and 1, outside [0, 1], complex pairs with small
imaginary parts), leading zeros and tiny leading coefficients — and as part of ``KinematicLimitCurve.ramp_excess``
with every piece forced through the exact path (``tol = −inf``).

The contract: the maximum of −h over the points found is never below the reference's maximum by more than
1e-12 of the polynomial's scale Σ|h_j| (a bound of |h| on [0, 1]), and every point lies in [0, 1] (so the value is
an evaluation of −h there: never above the true maximum beyond the rounding of that evaluation).
"""

from __future__ import annotations

import numpy as np
import pytest

from pitom.planning import _core
from pitom.planning.klc import KinematicLimitCurve

pytestmark = pytest.mark.portable


def _neg_h(h, t):
    return -np.polyval(np.asarray(h)[::-1], t)


def _reference_max(h):
    """max of −h on [0, 1] from numpy: the ends, the real parts in [0, 1] of every root of h' (complex ones too:
    any point of [0, 1] is a lower bound of the maximum) and 4001 grid points."""
    h = np.asarray(h, dtype=float)
    top = max((j for j in range(h.size) if h[j] != 0.0), default=0)
    pts = [np.array([0.0, 1.0]), np.linspace(0.0, 1.0, 4001)]
    if top >= 2:
        r = np.roots((h[1:top + 1] * np.arange(1, top + 1))[::-1])
        pts.append(np.clip(r.real, 0.0, 1.0))
    return float(_neg_h(h, np.concatenate(pts)).max())


def _found(h):
    """(max of −h over the cascade's points, the points) for h ascending, padded to degree 6."""
    w = np.full(_core._RX_SIZE, np.nan)
    w[:7] = 0.0
    w[:len(h)] = h
    top = 6
    while top > 0 and w[top] == 0.0:
        top -= 1
    if top < 2:
        pts = np.array([0.0, 1.0])
    else:
        n = _core._unit_critical_points(w, top)
        pts = w[_core._RX_C:_core._RX_C + n].copy()
    return float(_neg_h(w[:7], pts).max()), pts


def _from_roots(rng, roots, lead, const):
    """h with h' = lead · Π(τ − r), h(0) = const (ascending coefficients)."""
    dp = np.real(np.poly(roots))[::-1] * lead
    return np.r_[const, dp / np.arange(1, dp.size + 1)]


def _polynomials(rng, n):
    out = []
    special = np.array([0.0, 1.0, 1e-9, 1.0 - 1e-9, -1e-9, 1.0 + 1e-9, 0.5])
    for i in range(n):
        kind = i % 6
        deg = int(rng.integers(2, 7))
        if kind == 0:  # random coefficients over 12 decades
            out.append(rng.normal(size=deg + 1) * 10.0 ** rng.uniform(-6, 6, deg + 1))
            continue
        nr = deg - 1
        roots = rng.uniform(-0.3, 1.3, nr).astype(complex)
        if kind == 1 and nr >= 2:  # a double root, or a cluster
            roots[1] = roots[0] + rng.choice([0.0, 1e-12, 1e-9, 1e-6, 1e-3])
            if nr >= 3 and rng.random() < 0.5:  # a triple root
                roots[2] = roots[0]
        elif kind == 2:  # roots at or near the ends
            for j in range(min(nr, int(rng.integers(1, 3)))):
                roots[j] = rng.choice(special)
        elif kind == 3 and nr >= 2:  # a complex pair with a small imaginary part
            re, im = rng.uniform(0.0, 1.0), 10.0 ** rng.uniform(-12, -2)
            roots[0], roots[1] = re + 1j * im, re - 1j * im
        elif kind == 4 and nr >= 3:  # a double root and a root at an end
            roots[1] = roots[0]
            roots[2] = rng.choice(special)
        h = _from_roots(rng, roots, rng.normal() * 10.0 ** rng.uniform(-4, 4), rng.normal())
        if kind == 5:  # leading zeros or a tiny leading coefficient
            h = np.r_[h, np.zeros(7 - h.size)]
            h[-1] = rng.choice([0.0, 1e-18 * np.abs(h).max(), 1e-10 * np.abs(h).max()])
            if rng.random() < 0.5:
                h[-2] = 0.0
        out.append(h)
    return out


def test_cascade_maximum_never_below_numpy_roots():
    rng = np.random.default_rng(20261224)
    n_interior = 0
    for h in _polynomials(rng, 6000):
        found, pts = _found(h)
        assert np.all((pts >= 0.0) & (pts <= 1.0))
        ref = _reference_max(h)
        scale = float(np.abs(h).sum())
        assert found >= ref - 1e-12 * scale, (h.tolist(), found, ref)
        n_interior += bool(found > max(_neg_h(h, 0.0), _neg_h(h, 1.0)) + 1e-9 * scale)
    assert n_interior > 500  # the maximum inside (0, 1), at a root of h', is a frequent outcome, not a corner


def test_cascade_finds_designed_roots():
    """Simple roots of h' inside (0, 1), separated by ≥ 0.02, come back to their rounding: within 1e-13 × the
    root's condition number Σ|d_j| r^j / |d'(r)| (d = h' as rounded into coefficients) + 1e-15 of the designed
    root — the exact extrema of −h, not only points sampled near them."""
    rng = np.random.default_rng(5)
    n = 0
    for _ in range(500):
        deg = int(rng.integers(2, 7))
        roots = np.sort(rng.uniform(0.05, 0.95, deg - 1))
        if deg > 2 and np.diff(roots).min() < 0.02:
            continue
        h = _from_roots(rng, roots, rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-2, 2), 0.3)
        _, pts = _found(h)
        d = h[1:] * np.arange(1, deg + 1)  # h' ascending
        for r in roots:
            cond = np.polyval(np.abs(d)[::-1], r) / abs(np.polyval(np.polyder(d[::-1]), r))
            assert np.abs(pts - r).min() <= 1e-13 * cond + 1e-15, (roots, pts)
            n += 1
    assert n > 800


@pytest.mark.parametrize("seed", [3, 4])
def test_ramp_excess_exact_path_against_numpy(seed):
    """KinematicLimitCurve.ramp_excess with tol = −inf (no piece settled by its Bernstein bound: every piece through
    the cascade) against the maximum of u − KLC² from numpy's roots of h' on each piece and a dense grid."""
    rng = np.random.default_rng(seed)
    checked = 0
    for _ in range(300):
        k = int(rng.integers(2, 8))
        x = np.sort(np.r_[0.0, rng.uniform(0, 1, k - 2), 1.0])
        y = rng.uniform(1, 5, k)
        try:
            c = KinematicLimitCurve(x, y, 0)
        except Exception:  # a dipping spline: not this test's subject
            continue
        a, b = np.sort(rng.uniform(0, 1, 2))
        if b - a < 1e-6:
            continue
        ua, slope = rng.uniform(0, 25), rng.uniform(-40, 40)
        ex, s_ex = c.ramp_excess(a, b, ua, slope, tol=-np.inf)
        # the reference: on every piece [lo, hi] of [a, b] the roots of d/ds (u − KLC²), by numpy
        pts = [np.linspace(a, b, 20001), np.array([a, b])]
        edges = np.r_[a, x[(x > a) & (x < b)], b]
        for lo, hi in zip(edges[:-1], edges[1:]):
            kk = min(max(int(np.searchsorted(x, 0.5 * (lo + hi), side="right")) - 1, 0), k - 2)
            p = np.poly1d(c._c[:, kk])  # KLC on the piece in t = s − x[kk], highest power first
            d = np.polysub(np.poly1d([slope]), np.polyder(p * p))
            r = d.roots if d.order >= 1 else np.array([])
            s = np.real(r) + x[kk]
            pts.append(np.clip(s, lo, hi))
        s_all = np.concatenate(pts)
        ref = float(np.max(ua + slope * (s_all - a) - c(s_all) ** 2))
        scale = 1.0 + abs(ua) + abs(slope) + float(np.max(c(s_all)) ** 2)
        assert ex >= ref - 1e-12 * scale
        assert ex <= ref + 1e-12 * scale  # tol = −inf: the exact maximum, not a bound
        assert a <= s_ex <= b
        assert ua + slope * (s_ex - a) - float(c(s_ex)) ** 2 == pytest.approx(ex, abs=1e-12 * scale)
        checked += 1
    assert checked > 150
