"""BezierCurve's construction and tightest bend in compiled form (pitom.path._bezier, task bez / issue 11) against main
5257d70's numpy route, kept verbatim in tests/path/bezier_reference.py (``OldBezierCurve``).

Not bit for bit (the numpy route sums the hodograph's Bernstein products in OpenBLAS's order, with fused multiply-adds
on this kind of machine, the kernels in their own): every comparison has a tolerance derived from the rounding of the
two routes (pitom.path._bezier.table, bend), computed per case, and a seeded sweep that straddles the refusal bound
BEND_RATIO_MIN checks the refusal decision is the same on every case away from its knife edge."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from pitom.errors import PathError
from pitom.path.curves import _GL_X, BEND_RATIO_MIN, BezierCurve
from pitom.path.joint import bernstein, bezier_eval

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bezier_reference import OldBezierCurve  # noqa: E402

pytestmark = pytest.mark.portable  # (rounding of numpy/OpenBLAS against the kernels': rerun for a generic CPU and BLAS)

EPS = np.finfo(float).eps
FOLD = np.array([[0.39239911620695844, -6.463121695967601e-05, 0.0],  # tests/path/test_review21_bend.py's fold
                 [-0.10738386136414275, 4.151562165956628e-05, 0.0],
                 [-0.023956121955906687, -2.6668150481541083e-05, 0.0],
                 [0.07508638197505618, 1.7131144881110075e-05, 0.0]])


def _blend_corner(rng):
    """turn [deg] → the control points of a blend's cubic (pitom.path.blend: P0, P0 + ⅔ρ t_a, P3 − ⅔ρ t_b, P3) at a
    seeded corner turning by that angle, with cut points at uneven distances from the waypoint (an arc's cut is not a
    line's)."""
    ta = rng.normal(size=3)
    ta /= np.linalg.norm(ta)
    n = np.cross(ta, rng.normal(size=3))
    n /= np.linalg.norm(n)
    w = rng.normal(size=3)
    rho = rng.uniform(0.005, 0.05)
    fa, fb = rng.uniform(0.7, 1.3, size=2)

    def ctrl(turn_deg):
        t = np.radians(turn_deg)
        tb = np.cos(t) * ta + np.sin(t) * np.cross(n, ta)
        p0, p3 = w - rho * fa * ta, w + rho * fb * tb
        return np.array([p0, p0 + (2.0 / 3.0) * rho * ta, p3 - (2.0 / 3.0) * rho * tb, p3])

    return ctrl


def _blend_cubic(rng, turn_deg):
    return _blend_corner(rng)(turn_deg)


def _near_the_bound(n=6, seed=2024):
    """Blend cubics whose r_min / L lies within 1e-6 of BEND_RATIO_MIN (relative) on either side: the turn angle bisected
    (on main's route) between a corner that passes and one that is refused until one end is within 1e-7, both ends of
    the last bracket kept."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < 2 * n:
        corner = _blend_corner(rng)

        def ratio(turn):
            c = OldBezierCurve(corner(turn))
            return c.tightest_bend()[0] / c.length - BEND_RATIO_MIN

        lo, hi = 150.0, 179.99
        if not (ratio(lo) > 0.0 > ratio(hi)):
            continue
        while ratio(lo) > 1e-7 * BEND_RATIO_MIN and -ratio(hi) > 1e-7 * BEND_RATIO_MIN and hi - lo > 1e-12:
            mid = 0.5 * (lo + hi)
            if ratio(mid) > 0.0:
                lo = mid
            else:
                hi = mid
        out += [corner(lo), corner(hi)]
    return out


def _cases(n=240, seed=1124):
    """Seeded control polygons: random curves of degree 1–4 at several scales, blend cubics up to near reversals (whose
    bends straddle BEND_RATIO_MIN), the review21 fold."""
    rng = np.random.default_rng(seed)
    out = [FOLD]
    for i in range(n):
        if i % 3 == 0:
            out.append(_blend_cubic(rng, rng.uniform(1.0, 179.9)))
        elif i % 3 == 1:
            out.append(_blend_cubic(rng, 180.0 - 10.0 ** rng.uniform(-3, 1)))  # near reversals
        else:
            out.append(rng.normal(size=(int(rng.integers(2, 6)), 3)) * 10.0 ** rng.uniform(-3, 2))
    return out


def _pairs(cases):
    """(old, new) of the cases both routes build (the others: the same PathError, test_errors_are_the_same)."""
    out = []
    for ctrl in cases:
        try:
            old = OldBezierCurve(ctrl)
        except PathError:
            with pytest.raises(PathError):
                BezierCurve(ctrl)
            continue
        out.append((old, BezierCurve(ctrl)))
    return out


PAIRS = _pairs(_cases())
NEAR = _pairs(_near_the_bound())


def _cond(c, u):
    """(S / |B'| (N,), S'' / max(|B''|, tiny)): Σₖ bₖ |Dₖ| over |B'| at u, the condition of the hodograph's evaluation
    (the same for B'': Σₖ bₖ |Eₖ|); S, S'' themselves as the third and fourth."""
    n = c.ctrl.shape[0] - 1
    D = n * np.diff(c.ctrl, axis=0)
    S1 = bernstein(n - 1, u) @ np.linalg.norm(D, axis=1)
    if n >= 2:
        E = (n - 1) * np.diff(D, axis=0)
        S2 = bernstein(n - 2, u) @ np.linalg.norm(E, axis=1)
    else:
        S2 = np.zeros_like(u)
    _, d1, d2 = bezier_eval(c.ctrl, u)
    return S1 / np.linalg.norm(d1, axis=1), S2, S1


def _table_tol(c):
    """The bound of pitom.path._bezier.table on |ΔL_tab[j]|: (j + 22 + (4m + 10) cond) ε L_tab[j], cond the largest
    S / |B'| over the Gauss–Legendre nodes of every piece."""
    m = c.ctrl.shape[0] - 2
    a, b = c.u_tab[:-1], c.u_tab[1:]
    x = (0.5 * (b - a)[:, None] * _GL_X + 0.5 * (a + b)[:, None]).ravel()
    cond = float(_cond(c, x)[0].max())
    j = np.arange(c.u_tab.size)
    return (j + 22 + (4 * m + 10) * cond) * EPS * c.L_tab, cond


def test_the_table_and_the_length_agree_within_the_rounding_bound():
    worst = 0.0
    for old, new in PAIRS:
        tol, _ = _table_tol(old)
        assert np.array_equal(new.u_tab, old.u_tab)
        assert np.all(np.abs(new.L_tab - old.L_tab) <= tol)
        assert abs(new.length - old.length) <= tol[-1]
        worst = max(worst, float(np.max(np.abs(new.L_tab - old.L_tab) / old.length)))
    assert worst < 64 * EPS  # (the bound is the worst case of rounding: measured a few ε, 2.3 ε on this sweep)


def _at_u(c, u):
    """eval's p, p', p'' at the curve parameters u (its formulas after u_of_s)."""
    b, db, ddb = bezier_eval(c.ctrl, u)
    sp = np.linalg.norm(db, axis=1)
    L = c.length
    du = L / sp
    ddu = -(L**2) * np.einsum("ij,ij->i", db, ddb) / sp**4
    return b, db * du[:, None], ddb * (du**2)[:, None] + db * ddu[:, None], (np.linalg.norm(ddb, axis=1) * du**2
                                                                              + sp * np.abs(ddu))


def test_u_of_s_eval_and_eval1_agree_within_the_tables_difference():
    """u(s) solves L(u) = s L to 4 ε L by Newton's method on the table: a table that differs by ΔL moves the root by
    ≤ (|ΔL| + 32 ε L) / |B'(u)| (the stopping tolerance of both, the arc length's own rounding at two points); p, p', p''
    are functions of u (and L) evaluated by the same code, so they move by their derivative in u times that (central
    differences, doubled) plus their rounding at two different u."""
    rng = np.random.default_rng(7)
    s = np.concatenate([np.linspace(0.0, 1.0, 21), rng.uniform(0.0, 1.0, 20)])
    for old, new in PAIRS[::4]:
        tol_l, cond = _table_tol(old)
        dl = float(np.max(np.abs(new.L_tab - old.L_tab)))
        uo, un = old.u_of_s(s), new.u_of_s(s)
        sp = np.minimum(old._speed(uo), old._speed(un))
        tol_u = (tol_l[-1] + 32 * EPS * old.length) / sp
        assert np.all(np.abs(un - uo) <= tol_u)
        h = 1e-6
        lo, hi = np.clip(uo - h, 0.0, 1.0), np.clip(uo + h, 0.0, 1.0)
        grads = [(b - a) / (hi - lo)[:, None] for a, b in zip(_at_u(old, lo)[:3], _at_u(old, hi)[:3])]
        mag = _at_u(old, uo)[3]  # |B''| u'² + |B'| |u''|: the size of p'''s terms before they cancel
        ro, rn = old.eval(s), new.eval(s)
        scale = (np.full(s.size, np.abs(old.ctrl).max()), np.full(s.size, old.length * cond), mag * cond)
        for k in range(3):
            lk = k * dl / old.length * np.linalg.norm(ro[k], axis=1)  # p' ∝ L, p'' ∝ L²
            tol = 2.0 * np.linalg.norm(grads[k], axis=1) * tol_u + lk + 64 * EPS * (np.linalg.norm(ro[k], axis=1)
                                                                                    + scale[k])
            assert np.all(np.linalg.norm(rn[k] - ro[k], axis=1) <= tol), k
            for i in range(0, s.size, 5):
                a, b = old.eval1(float(s[i])), new.eval1(float(s[i]))
                assert np.linalg.norm(b[k] - a[k]) <= tol[i] + 64 * EPS * (np.linalg.norm(a[k]) + scale[k][i]), (k, i)


def _kappa_rounding(c, u):
    """The relative rounding of κ = |B' × B''| / |B'|³ in either route at u (N,), twice it for their difference:
    B' and B'' carry ≤ (2m + 3) ε S per component (pitom.path._bezier.table), so the cross product
    ≤ ((2m + 3)(S |B''| + |B'| S'') + 3 |B'| |B''|) ε of |B' × B''|, the cube 3 (2m + 3) ε S / |B'| + 4 ε."""
    m = c.ctrl.shape[0] - 2
    cond1, S2, S1 = _cond(c, u)
    _, d1, d2 = bezier_eval(c.ctrl, u)
    n1, n2 = np.linalg.norm(d1, axis=1), np.linalg.norm(d2, axis=1)
    cr = np.linalg.norm(np.cross(d1, d2), axis=1)
    g = 2 * m + 3
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = (g * (S1 * n2 + n1 * S2) + 3 * n1 * n2) / cr + 3 * g * cond1 + 6
    return 2.0 * EPS * rel


def test_the_tightest_bend_agrees_within_its_rounding_and_one_point_of_its_last_grid():
    """(r_min, s) of both routes. Where the two routes take the same points in each round (every case of this sweep
    on this machine) they differ by κ's rounding at the point and s by the arc length's; where two points of a round
    hold values equal to within that rounding (a flat peak between them) they may take different ones — κ_max then
    differs by at most κ's variation over one point of the last round (h = 2.5e-7 in u) around either, s by that step's
    arc length. Bends decided by a mean curvature (a fold narrower than the grid: its value depends on the interval
    the round holds it in) are compared by the refusal decision alone (the next test)."""
    same = 0
    for old, new in PAIRS:
        ro, so = old.tightest_bend()
        rn, sn = new.tightest_bend()
        if ro == np.inf or rn == np.inf:
            assert ro == rn
            continue
        uo = old.u_of_s(np.array([so]))
        resolved = abs(1.0 / old._curvature(uo)[0] - ro) <= 1e-6 * ro
        if not resolved:
            continue
        h = 2.5e-7
        uu = np.clip(np.array([uo[0] - h, uo[0], uo[0] + h]), 0.0, 1.0)
        k = old._curvature(uu)
        tol_k = float(_kappa_rounding(old, uu[1:2])[0]) * k[1] + float(np.max(np.abs(k - k[1])))
        assert abs(1.0 / rn - 1.0 / ro) <= tol_k
        step = float(np.max(old._speed(uu))) * h / old.length
        assert abs(sn - so) <= step + 64 * EPS
        same += (rn, sn) == (ro, so)
    assert same > 0  # (bit for bit on many: the kernels round B' × B'' and |B'|³ as numpy does, but not the sums)


def test_the_refusal_decision_is_the_same_away_from_its_knife_edge():
    """r_min < BEND_RATIO_MIN · L on both routes alike, wherever |r/L − 0.02| > 1e-9 · 0.02 (the sweep straddles the
    bound: near reversals are refused, the rest pass; NEAR's corners lie within 1e-6 of it on either side), and
    check_bend's message (its rounded figures) the same."""
    refused = passed = near = 0
    for old, new in PAIRS + NEAR:
        ro = old.tightest_bend()[0] / old.length
        if abs(ro - BEND_RATIO_MIN) <= 1e-9 * BEND_RATIO_MIN:
            continue
        rn = new.tightest_bend()[0] / new.length
        assert (rn < BEND_RATIO_MIN) == (ro < BEND_RATIO_MIN)
        near += abs(ro - BEND_RATIO_MIN) < 1e-6 * BEND_RATIO_MIN
        if ro < BEND_RATIO_MIN:
            refused += 1
            with pytest.raises(PathError) as eo:
                old.check_bend("the curve", "fix it")
            with pytest.raises(PathError) as en:
                new.check_bend("the curve", "fix it")
            assert str(en.value) == str(eo.value)
        else:
            passed += 1
            new.check_bend("the curve", "fix it")
    assert refused >= 20 and passed >= 100 and near >= 8  # (NEAR: 12 within 1e-6 of the bound, 6 on each side)


@pytest.mark.parametrize("ctrl", [
    [[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0], [1.0, 1.0, 0.0]],  # non-finite control points
    [[0.0, 0.0, 0.0], [np.inf, 0.0, 0.0], [1.0, 1.0, 0.0]],
    [[0.0, 0.0, 0.0], [1e308, 0.0, 0.0], [-1e308, 1.0, 0.0]],  # the tangents overflow
    [[-1e308, 0.0, 0.0], [0.0, 0.0, 0.0], [1e308, 1.0, 0.0]],  # the extent overflows
    [[0.0, 0.0, 0.0], [1e200, 0.0, 0.0], [0.0, 1e200, 0.0], [1.0, 1.0, 1.0]],  # |B'|² overflows
    [[1.0, 2.0, 3.0], [1.0, 2.0, 3.0], [1.0, 2.0, 3.0]],  # coincident points
    [[1.0, 2.0, 3.0]],  # one point
    [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]],  # B'(0) = 0
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]],  # B'(1/2) = 0, a grid point (a cusp)
    [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1e-10, 1e-12, 0.0]],  # |B'| ≈ 1e-12 at a grid point: below 1e-9 × extent
])
def test_errors_are_the_same(ctrl):
    with pytest.raises(PathError) as eo:
        OldBezierCurve(ctrl)
    with pytest.raises(PathError) as en:
        BezierCurve(ctrl)
    assert str(en.value) == str(eo.value)


def test_a_control_polygon_not_in_r3_is_a_path_error():
    for ctrl in (np.zeros(3), np.zeros((3, 2)), np.zeros((0, 3)), np.zeros((2, 3, 1))):
        with pytest.raises(PathError, match=r"must be a \(k, 3\) array"):
            BezierCurve(ctrl)
