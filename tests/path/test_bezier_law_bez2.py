"""The compiled Bézier pose law of pitom.path._compiled (task bez2): its points in scalars, the degrees of a cubic written
out (``_bezier_xyz``), give the floats of the loop it replaced — kept here verbatim (``_ref_*``, task bez's kernel) — bit
for bit, at every s and degree; the segment evaluations built on it are therefore those of main's kernel."""
from __future__ import annotations

import math

import numba as nb
import numpy as np
import pytest

from pitom.path import _compiled
from pitom.path.curves import BezierCurve


# ---- the law before task bez2, verbatim (its scratch arrays and the general Bernstein loop for every degree)
@nb.njit
def _ref_point(prm, o, m, u, out):
    out[0] = 0.0
    out[1] = 0.0
    out[2] = 0.0
    c = 1.0
    for k in range(m + 1):
        b = c * u**k * (1.0 - u) ** (m - k)
        for r in range(3):
            out[r] += b * prm[o + 3 * k + r]
        c = c * (m - k) / (k + 1)


@nb.njit
def _ref_speed(prm, o, m, u, tmp):
    _ref_point(prm, o, m, u, tmp)
    return math.sqrt(tmp[0] * tmp[0] + tmp[1] * tmp[1] + tmp[2] * tmp[2])


@nb.njit
def _ref_law(s, prm, X, xp, xpp):
    n, L, M = int(prm[112]), prm[113], int(prm[114])
    oc = 115
    o1 = oc + 3 * (n + 1)
    o2 = o1 + 3 * n
    ou = o2 + 3 * (n - 1)
    oL = ou + M + 1
    ox = oL + M + 1
    ow = ox + 10
    tmp = np.empty(3)
    target = s * L
    j = 0
    for i in range(M + 1):
        if prm[oL + i] <= target:
            j = i
    j = min(max(j, 0), M - 1)
    u = prm[ou + j] + (target - prm[oL + j]) * (prm[ou + j + 1] - prm[ou + j]) / (prm[oL + j + 1] - prm[oL + j])
    tol = 4.0 * 2.220446049250313e-16 * L
    for _ in range(8):
        i = min(max(int(math.floor(u * M)), 0), M - 1)
        a = prm[ou + i]
        half = 0.5 * (u - a)
        acc = 0.0
        for g in range(10):
            acc += prm[ow + g] * _ref_speed(prm, o1, n - 1, half * (prm[ox + g] + 1.0) + a, tmp)
        f = prm[oL + i] + half * acc - target
        if abs(f) <= tol:
            break
        u = min(max(u - f / _ref_speed(prm, o1, n - 1, u, tmp), 0.0), 1.0)
    u = 0.0 if s <= 0.0 else (1.0 if s >= 1.0 else u)
    _ref_point(prm, oc, n, u, tmp)
    for r in range(3):
        X[r, 3] = tmp[r]
    db = np.empty(3)
    ddb = np.zeros(3)
    _ref_point(prm, o1, n - 1, u, db)
    if n >= 2:
        _ref_point(prm, o2, n - 2, u, ddb)
    sp = math.sqrt(db[0] * db[0] + db[1] * db[1] + db[2] * db[2])
    du = L / sp
    ddu = -(L**2) * (db[0] * ddb[0] + db[1] * ddb[1] + db[2] * ddb[2]) / sp**4
    for r in range(3):
        xp[r] = db[r] * du
        xpp[r] = ddb[r] * (du * du) + db[r] * ddu


def _curves():
    """Seeded Bézier curves of degree 1–5 at scales 1e-3–1e2 m (with negative and zero coordinates), and the
    blends' near reversals (a cubic whose inner points almost meet)."""
    rng = np.random.default_rng(2512)
    out = []
    for deg in (1, 2, 3, 3, 3, 4, 5):
        for scale in (1e-3, 0.1, 1.0, 1e2):
            for _ in range(6):
                ctrl = scale * rng.normal(size=(deg + 1, 3))
                if rng.uniform() < 0.3:
                    ctrl[:, rng.integers(3)] = 0.0  # a planar curve: exact zeros (the sign of a zero sum)
                out.append(ctrl)
    for eps in (1e-3, 1e-6):
        p = np.array([[0.0, 0.0, 0.0], [0.5, eps, 0.0], [0.5 + 1e-4, -eps, 1e-5], [0.0, 2 * eps, 0.0]])
        out.append(p)
    return out


def _prm(ctrl):
    c = BezierCurve(ctrl)
    return _compiled.segment_array(_compiled.POS_BEZIER, _compiled.ORIENT_GIVEN, 0, None, np.zeros(53), c,
                                   template=np.zeros(_compiled.PRM_SIZE))


S = np.concatenate([[0.0, 1.0, 5e-324, 1e-17, 1.0 - 2**-53, 0.5], np.random.default_rng(7).uniform(0, 1, 60)])


@pytest.mark.portable
def test_the_law_is_the_loops_floats_bit_for_bit():
    n_curves = 0
    for ctrl in _curves():
        try:
            prm = _prm(ctrl)
        except Exception:  # (a curve BezierCurve refuses: nothing to evaluate)
            continue
        n_curves += 1
        for s in S:
            X, xp, xpp = np.zeros((4, 4)), np.zeros(6), np.zeros(6)
            Xr, xpr, xppr = np.zeros((4, 4)), np.zeros(6), np.zeros(6)
            _compiled._bezier_law(float(s), prm, X, xp, xpp)
            _ref_law(float(s), prm, Xr, xpr, xppr)
            assert X[:3, 3].tobytes() == Xr[:3, 3].tobytes(), (ctrl.shape, s)
            assert xp[:3].tobytes() == xpr[:3].tobytes(), (ctrl.shape, s)
            assert xpp[:3].tobytes() == xppr[:3].tobytes(), (ctrl.shape, s)
    assert n_curves >= 150


@pytest.mark.portable
def test_the_point_is_the_loops_at_every_degree():
    """``_bezier_xyz`` (through ``_bezier_speed``'s callers) against the loop on raw control points of degree 0–6."""
    rng = np.random.default_rng(99)
    for m in range(7):
        for _ in range(20):
            prm = rng.normal(size=3 * (m + 1)) * 10.0 ** rng.integers(-3, 3)
            for u in np.concatenate([[0.0, 1.0, 0.5], rng.uniform(0, 1, 10)]):
                ref = np.zeros(3)
                _ref_point(prm, 0, m, float(u), ref)
                got = np.array(_bezier_xyz_py(prm, m, float(u)))
                assert got.tobytes() == ref.tobytes(), (m, u)


@nb.njit
def _bezier_xyz_call(prm, m, u):
    return _compiled._bezier_xyz(prm, 0, m, u)


def _bezier_xyz_py(prm, m, u):
    return _bezier_xyz_call(prm, m, u)


# ---- tightest_bend's rounds before task bez2, verbatim (θ by atan2 on every interval the 4 / ΔL test lets through)
from pitom.path import _bezier  # noqa: E402
from pitom.path.curves import _GL_W, _GL_X, _U_TAB  # noqa: E402


@nb.njit
def _ref_grid_round(D, E, lo, hi, N, u, sp, k, d):
    step = (hi - lo) / (N - 1)
    for i in range(N):
        u[i] = i * step + lo if i < N - 1 else hi
        x, y, z = _bezier._bern(D, u[i])
        e0, e1, e2 = _bezier._bern(E, u[i])
        d[i, 0], d[i, 1], d[i, 2] = x, y, z
        s = math.sqrt(x * x + y * y + z * z)
        sp[i] = s
        c0, c1, c2 = y * e2 - z * e1, z * e0 - x * e2, x * e1 - y * e0
        num, s3 = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2), s * s * s
        if s3 != 0.0:
            kk = num / s3
        else:
            kk = math.inf if num > 0.0 else math.nan
        k[i] = math.inf if math.isnan(kk) else kk
    prev = 0.0
    best, kbest = 0, -1.0
    for i in range(N):
        right = 0.0
        if i < N - 1:
            dl = 0.5 * (u[i + 1] - u[i]) * (sp[i] + sp[i + 1])
            ends = 2.0 * max(k[i], k[i + 1])
            if dl == 0.0 or 4.0 / dl > ends:
                ax, ay, az, bx, by, bz = d[i, 0], d[i, 1], d[i, 2], d[i + 1, 0], d[i + 1, 1], d[i + 1, 2]
                x, y, z = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
                theta = math.atan2(math.sqrt(x * x + y * y + z * z), ax * bx + ay * by + az * bz)
                if dl != 0.0:
                    mean = theta / dl
                else:
                    mean = math.inf if theta > 0.0 else math.nan
                if mean > ends:
                    right = mean
        v = max(k[i], max(prev, right))
        k[i] = v
        prev = right
        if v > kbest:
            best, kbest = i, v
    return best


@nb.njit
def _ref_bend(ctrl, u_tab, L_tab, gl_x, gl_w):
    n, D, E = _bezier._hodographs(ctrl)
    u = np.empty(401)
    sp = np.empty(401)
    k = np.empty(401)
    d = np.empty((401, 3))
    lo, hi, N = 0.0, 1.0, 401
    kmax, u_at = 0.0, 0.0
    for _ in range(3):
        i = _ref_grid_round(D, E, lo, hi, N, u, sp, k, d)
        kmax, u_at = k[i], u[i]
        lo, hi = u[max(i - 1, 0)], u[min(i + 1, N - 1)]
        N = 201
    M = u_tab.shape[0] - 1
    j = min(max(int(math.floor(u_at * M)), 0), M - 1)
    a = u_tab[j]
    half = 0.5 * (u_at - a)
    t = 0.0
    for g in range(gl_x.shape[0]):
        x, y, z = _bezier._bern(D, half * (gl_x[g] + 1.0) + a)
        t += math.sqrt(x * x + y * y + z * z) * gl_w[g]
    return kmax, u_at, (L_tab[j] + half * t) / L_tab[M]


def _bend_curves():
    """The law's curves, review21's fold, seeded blend cubics up to near reversals (the mean-curvature rule's cases) and
    curves of 1e-6–1e3 m (ΔL, so 4 / ΔL and the skip's bound, over many scales)."""
    fold = np.array([[0.39239911620695844, -6.463121695967601e-05, 0.0],  # (tests/path/test_review21_bend.py's FOLD)
                     [-0.10738386136414275, 4.151562165956628e-05, 0.0],
                     [-0.023956121955906687, -2.6668150481541083e-05, 0.0],
                     [0.07508638197505618, 1.7131144881110075e-05, 0.0]])
    out = list(_curves()) + [fold]
    rng = np.random.default_rng(2113)
    for turn in np.linspace(0.0, np.pi * 0.999, 40):
        ta, tb = np.array([1.0, 0.0, 0.0]), np.array([np.cos(turn), np.sin(turn), 0.0])
        rho = 10.0 ** rng.uniform(-3, 0)
        P0, P3 = -rho * ta, rho * tb
        ctrl = np.array([P0, P0 + (2 / 3) * rho * ta, P3 - (2 / 3) * rho * tb, P3]) + 1e-4 * rho * rng.normal(size=(4, 3))
        out.append(ctrl)
    for scale in (1e-6, 1e-4, 1e3):
        out.extend(scale * rng.normal(size=(4, 3)) for _ in range(10))
    return out


@pytest.mark.portable
def test_tightest_bend_is_the_atan2_rounds_bit_for_bit():
    n_mean = 0
    for ctrl in _bend_curves():
        try:
            c = BezierCurve(ctrl)
        except Exception:
            continue
        ctrl = np.ascontiguousarray(c.ctrl)
        got = _bezier.bend(ctrl, _U_TAB, c.L_tab, _GL_X, _GL_W)
        ref = _ref_bend(ctrl, _U_TAB, c.L_tab, _GL_X, _GL_W)
        assert np.array(got).tobytes() == np.array(ref).tobytes(), ctrl
        n_mean += c._curvature(np.array([got[1]]))[0] < 0.5 * got[0]  # (decided by a mean, not by κ there)
    assert n_mean >= 1
