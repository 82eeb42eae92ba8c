"""The online TVP planner's arithmetic, compiled (numba): the one implementation of Section 5.2.

On flat float arrays: the KLC spline (5.2.1.1) and its tangent-peak check, the admissible region
(5.9)–(5.12), the switching points (5.2.1.3, Illinois regula falsi), the tuning (5.20)–(5.27) with the
interior predictor, the exact largest-feasible solves and the interior gravity check. Division by zero
follows numpy (``error_model="numpy"``: inf/nan, no exception); no fastmath, so NaN and inf behave as in
numpy. Kernels return status codes; messages and typed errors are built by the Python callers in
:mod:`pitom.planning.tvp` and :mod:`~pitom.planning.klc`. Checked by the recorded plans (to 1e-12), the
dense physical contracts on seeded sets and hand-derived cases (tests/planning).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

_JIT = dict(cache=True, error_model="numpy")  # no fastmath: NaN and inf must behave as in numpy
_LEAF = dict(_JIT, _nrt=False)  # no allocation, no reference counts (pitom.robot._kernels._LEAF; task lat13)

# the shape vector (7,) of a TVP, as the kernels pass it: ṡ_0, ṡ_f, a_1, a_2 (ramp accelerations), v (cruise),
# s_a, s_c (switching points, Figure 5.7)
I_SD0, I_SDF, I_A1, I_A2, I_V, I_SA, I_SC = range(7)

# the fields of a dyn-table row (tab (4, 6, dof): the DT points 0, s_a, s_c, 1; bterms (2, 4, dof): s = 0, 1):
# m, b, d, e of (5.4), G (the gravity part of e) and f'
F_M, F_B, F_D, F_E, F_G, F_DQ = range(6)
# the rows of the friction coefficients fric (3, dof): r²f_v, r·f_c for q̇ > 0, r·f_c for q̇ < 0
FR_VISC, FR_CPOS, FR_CNEG = range(3)

NODE_MIN_GAP = 1e-3  # pred_nodes: DT points closer than this in s are one node of the interior predictor
DIP_TOL = 0.05  # knot_pass: insert a knot where the predicted ṡ_max (5.7) dips > 5 % below both knots of its interval
CHORD_TOL = 0.05  # knot_pass: the Hermite of f' and the knots' Δq disagree by > 5 % of the tangent budget
SNAP = 1e-12  # switching points within SNAP outside [0, 1] (rounding of (5.9)-(5.10)) are put on the interval


@nb.njit(**_JIT)
def snap_unit(x, stop):
    """x moved onto [0, 1] if it lies within SNAP outside (a rounding excursion of a switching point); with
    ``stop`` (cruise speed 0) also from within SNAP inside an end onto it: a ramp that brakes to rest at s = 1
    up to rounding must not leave a last phase of ~1e-13 at zero speed (no finite time covers it). Other x
    unchanged."""
    if -SNAP <= x < 0.0 or (stop and 0.0 < x <= SNAP):
        return 0.0
    if 1.0 < x <= 1.0 + SNAP or (stop and 1.0 - SNAP <= x < 1.0):
        return 1.0
    return x


# ------------------------------------------------------------------------------------- small helpers
# (hand-written instead of np.sort/np.unique/slice assignment: numba compiles those slowly, and on
# finite values every correct sort gives the same array)
@nb.njit(**_JIT)
def _sift_down(x, root, end):
    """Restore the max-heap order of x[:end] below ``root`` (the one sift of the heap helpers)."""
    while True:
        child = 2 * root + 1
        if child >= end:
            return
        if child + 1 < end and x[child] < x[child + 1]:
            child += 1
        if x[root] < x[child]:
            x[root], x[child] = x[child], x[root]
            root = child
        else:
            return


@nb.njit(**_JIT)
def _sort(a):
    """A sorted copy of the finite 1-d array a (heapsort, ascending)."""
    x = a.copy()
    n = x.size
    for k in range(n + n // 2 - 1, 0, -1):  # heapify (k ≥ n), then pop the maximum to the end (k < n)
        if k >= n:
            root, end = k - n, n
        else:
            x[0], x[k] = x[k], x[0]
            root, end = 0, k
        _sift_down(x, root, end)
    return x


@nb.njit(**_JIT)
def _head3(a):
    """The first 3 rows of a (a copy: the rows of tune's step 1 without the predicted ones)."""
    out = np.empty((3, a.shape[1]))
    for k in range(3):
        for i in range(a.shape[1]):
            out[k, i] = a[k, i]
    return out


# ---------------------------------------------------------------------------------------------- KLC
@nb.njit(**_JIT)
def finite_positive(a):
    """np.isfinite(a).all() and (a > 0).all()."""
    for x in a:
        if not (np.isfinite(x) and x > 0):
            return False
    return True


@nb.njit(**_JIT)
def knot_pass(s_arr, q, dq, ddq, qd, basis, tau):
    """ṡ_max (5.7) at the knots and one pass of the tangent-peak check (klc._tangent_peak_knots; the
    Hermite basis (4, G) at the interior fractions tau (G,)): (status, ṡ_max at the knots, k, s_new);
    status 0: no knot to insert, 1: insert s_new after knot k, 2: a non-finite q, f' or f'' at knot k
    (s_new = its s; the caller raises), 3: a zero tangent at a knot (ṡ_max infinite; reported by the caller)."""
    K, dof = dq.shape
    for k in range(K):  # q, f', f'' finite at every knot (a NaN would fail every comparison below silently)
        for i in range(dof):
            if not (np.isfinite(q[k, i]) and np.isfinite(dq[k, i]) and np.isfinite(ddq[k, i])):
                return 2, np.empty(0), k, s_arr[k]
    # (5.7) per knot: min_i |qd_i|/|f'_i| (inf where f' = 0), as dynamics.velocity_limit
    v_arr = np.empty(K)
    finite = True
    for k in range(K):
        best = np.inf
        for i in range(dof):
            a = abs(dq[k, i])
            r = abs(qd[i]) / a if a > 0 else np.inf
            if r < best:
                best = r
        v_arr[k] = best
        finite = finite and np.isfinite(best)
    if not finite:
        return 3, v_arr, -1, 0.0
    # klc._tangent_peak_knots: the deepest predicted dip of (5.7) below both knot values of its interval
    G = tau.size
    best = np.inf
    bk, bj = 0, 0
    for k in range(K - 1):
        h = s_arr[k + 1] - s_arr[k]
        vmin = min(v_arr[k], v_arr[k + 1])
        for j in range(G):
            h10h = basis[1, j] * h
            h11h = basis[3, j] * h
            pred = np.inf
            for i in range(dof):
                H = basis[0, j] * dq[k, i] + h10h * ddq[k, i] + basis[2, j] * dq[k + 1, i] + h11h * ddq[k + 1, i]
                r = abs(qd[i]) / abs(H)
                if r < pred:
                    pred = r
            depth = pred / vmin
            if depth < best or (k == 0 and j == 0):  # np.argmin: the first minimum
                best, bk, bj = depth, k, j
    if best * (1.0 + DIP_TOL) < 1.0:
        return 1, v_arr, bk, s_arr[bk] + tau[bj] * (s_arr[bk + 1] - s_arr[bk])
    # klc._tangent_peak_knots, the chord check: the Hermite H_i of f'_i integrates to
    # h (f'_i,k + f'_i,k+1)/2 + h² (f''_i,k − f''_i,k+1)/12, which must match the knots' own Δq_i = ∫ f'_i ds (5.3);
    # a mean deviation |Δq_i − ∫H_i|/h above CHORD_TOL of the joint's tangent budget q̇_max,i / min(ṡ_max,k,
    # ṡ_max,k+1) (5.7) is a peak of |f'_i| that the Hermite does not show (a wrist near its singularity): the
    # worst interval is halved
    worst = CHORD_TOL
    bk = -1
    for k in range(K - 1):
        h = s_arr[k + 1] - s_arr[k]
        vmin = min(v_arr[k], v_arr[k + 1])
        for i in range(dof):
            integ = h * 0.5 * (dq[k, i] + dq[k + 1, i]) + h * h * (ddq[k, i] - ddq[k + 1, i]) / 12.0
            dev = abs(q[k + 1, i] - q[k, i] - integ) / h * vmin / abs(qd[i])
            if dev > worst:
                worst, bk = dev, k
    if bk < 0:
        return 0, v_arr, -1, 0.0
    return 1, v_arr, bk, 0.5 * (s_arr[bk] + s_arr[bk + 1])


@nb.njit(**_LEAF)
def _right(a, x):
    """np.searchsorted(a, x, side="right") (bisect.bisect_right) on an ascending array."""
    lo, hi = 0, a.size
    while lo < hi:
        mid = (lo + hi) // 2
        if x < a[mid]:
            hi = mid
        else:
            lo = mid + 1
    return lo


@nb.njit(**_LEAF)
def _left(a, x):
    """np.searchsorted(a, x, side="left") (bisect.bisect_left) on an ascending array, x not nan."""
    lo, hi = 0, a.size
    while lo < hi:
        mid = (lo + hi) // 2
        if a[mid] < x:
            lo = mid + 1
        else:
            hi = mid
    return lo


@nb.njit(**_LEAF)
def _interval(knots, s):
    """min(max(bisect_right(knots, s) − 1, 0), K − 2)."""
    k = _right(knots, s) - 1
    if k < 0:
        k = 0
    if k > knots.size - 2:
        k = knots.size - 2
    return k


@nb.njit(**_LEAF)
def klc_at(knots, coef, s):
    k = _interval(knots, s)
    t = s - knots[k]
    return ((coef[0, k] * t + coef[1, k]) * t + coef[2, k]) * t + coef[3, k]


@nb.njit(**_JIT)
def klc_many(knots, coef, s):
    out = np.empty(s.size)
    for i in range(s.size):
        out[i] = klc_at(knots, coef, s[i])
    return out


@nb.njit(**_JIT)
def klc_min_on(knots, coef, crit, a, b):
    """The cruise level of 5.2.1.3: (min KLC on [a, b], its location), exact from the ends and the critical points."""
    best_s, best = a, klc_at(knots, coef, a)
    vb = klc_at(knots, coef, b)
    if vb < best:
        best_s, best = b, vb
    lo = _right(crit, a)
    for i in range(lo, crit.size):
        s = crit[i]
        if s >= b:
            break
        v = klc_at(knots, coef, s)
        if v < best:
            best_s, best = s, v
    return best, best_s


# scratch layout of ramp_excess (one array per call): h (7), P (4), the derivatives h^(k), k = 1..6 (6 each, ascending
# powers), the candidate points (the ends and the roots of every derivative, 2 + 15)
_RX_H, _RX_P, _RX_D, _RX_C = 0, 7, 11, 47
_RX_SIZE = _RX_C + 2 + 15


@nb.njit(**_JIT)
def _horner_up(c, o, n, x):
    """Σ_{j ≤ n} c[o + j] x^j (coefficients in ascending powers)."""
    v = c[o + n]
    for j in range(n - 1, -1, -1):
        v = v * x + c[o + j]
    return v


@nb.njit(**_JIT)
def _monotone_root(c, o, n, do, l, r, fl):
    """The root of p(x) = Σ c[o + j] x^j (degree n) in [l, r] where p is monotone (p' — its coefficients at
    c[do:] — has no root inside) and p(l), p(r) differ in sign (fl = p(l) ≠ 0): Newton's method safeguarded by
    bisection (rtsafe: a Newton step leaving the bracket or not halving the step before last is a bisection),
    the bracket kept by sign. To |step| ≤ 4e-16 on [0, 1], at most 100 steps."""
    x = 0.5 * (l + r)
    dxold = r - l
    dx = dxold
    neg = fl < 0.0
    for _ in range(100):
        f = _horner_up(c, o, n, x)
        if f == 0.0:
            return x
        if (f < 0.0) == neg:
            l = x
        else:
            r = x
        df = _horner_up(c, do, n - 1, x)
        if not (df != 0.0 and abs(2.0 * f) < abs(dxold * df)):
            dxold, dx = dx, 0.5 * (r - l)
            xn = l + dx
        else:
            dxold, dx = dx, f / df
            xn = x - dx
            if not (l < xn < r):
                dx = 0.5 * (r - l)
                xn = l + dx
        if abs(dx) <= 4e-16 or xn == x:
            return xn
        x = xn
    return x


@nb.njit(**_JIT)
def _unit_critical_points(w, top):
    """The real roots in (0, 1) of every derivative h^(k), k = 1 … top − 1, of h(τ) = Σ_{j ≤ top} w[j] τ^j
    (ascending, top ≤ 6), by the derivative cascade: h^(k) is monotone between consecutive roots of h^(k+1)
    (and the ends 0, 1), so each of those brackets holds at most one root of h^(k), found where the ends differ
    in sign (:func:`_monotone_root`). Writes the derivatives' coefficients at w[_RX_D + 6(k − 1):] and the points
    0, 1 and then the roots (level top − 1 first, each level ascending) at w[_RX_C:]; returns their count."""
    for k in range(1, top + 1):  # h^(k)[j] = (j + k)!/j! · h[j + k], one rounding
        o = _RX_D + 6 * (k - 1)
        for j in range(top - k + 1):
            f = 1.0
            for m in range(j + 1, j + k + 1):
                f *= m
            w[o + j] = f * w[_RX_H + j + k]
    w[_RX_C], w[_RX_C + 1] = 0.0, 1.0
    n = 2
    ps, pe = n, n  # the roots of h^(k+1) (none for the constant h^(top))
    for k in range(top - 1, 0, -1):
        o, do, deg = _RX_D + 6 * (k - 1), _RX_D + 6 * k, top - k
        start = n
        l = 0.0
        fl = _horner_up(w, o, deg, l)
        for i in range(ps, pe + 1):
            r = w[_RX_C + i] if i < pe else 1.0
            if not r > l:
                continue
            fr = _horner_up(w, o, deg, r)
            if fr == 0.0:
                if r < 1.0:
                    w[_RX_C + n] = r
                    n += 1
            elif fl != 0.0 and (fl < 0.0) != (fr < 0.0):
                x = _monotone_root(w, o, deg, do, l, r, fl)
                if 0.0 < x < 1.0:
                    w[_RX_C + n] = x
                    n += 1
            l, fl = r, fr
        ps, pe = start, n
    return n


@nb.njit(**_JIT)
def ramp_excess(knots, coef, bern, a, b, u_a, slope, tol):
    """KinematicLimitCurve.ramp_excess: (max excess of u − KLC², location) — every cubic piece settled by its
    Bernstein bound when that leaves an excess ≤ tol, else maximised exactly (ends and real roots of h')."""
    K1 = knots.size - 1
    k0 = _interval(knots, a)
    k1 = _left(knots, b) - 1
    k1 = min(max(k1, 0), K1 - 1)
    best, best_s = -np.inf, a
    h = np.empty(_RX_SIZE)  # the one scratch array: h, P, the derivatives and the candidates (_RX_*)
    for k in range(k0, max(k0, k1) + 1):
        lo = a if k == k0 else knots[k]
        hi = b if k == k1 else knots[k + 1]
        if hi < lo:
            continue
        c0, c1, c2, c3 = coef[0, k], coef[1, k], coef[2, k], coef[3, k]
        t0, w = lo - knots[k], hi - lo
        h[_RX_P] = ((c0 * t0 + c1) * t0 + c2) * t0 + c3
        h[_RX_P + 1] = ((3 * c0 * t0 + 2 * c1) * t0 + c2) * w
        h[_RX_P + 2] = (3 * c0 * t0 + c1) * w * w
        h[_RX_P + 3] = c0 * w * w * w
        for m in range(7):
            h[m] = 0.0
        for i in range(4):
            for j in range(4):
                h[i + j] += h[_RX_P + i] * h[_RX_P + j]
        h[0] -= u_a + slope * (lo - a)
        h[1] -= slope * w
        bmin = np.inf
        for m in range(7):
            acc = 0.0
            for j in range(m + 1):
                acc += bern[m, j] * h[j]
            if acc < bmin:
                bmin = acc
        if -bmin <= tol:
            if -bmin > best:
                best, best_s = -bmin, lo
            continue
        # not settled by the bound: the exact maximum of u − KLC² = −h on the piece, at its ends and the real roots
        # of h' in (0, 1) — found with the roots of every higher derivative (the derivative cascade,
        # :func:`_unit_critical_points`, no allocation); those extra points can only raise the maximum towards the
        # truth, and they hold h' at a double root that rounding leaves without a sign change
        top = 6
        while top > 0 and h[top] == 0.0:
            top -= 1
        ncand = 2
        if top >= 2:
            ncand = _unit_critical_points(h, top)
        else:
            h[_RX_C], h[_RX_C + 1] = 0.0, 1.0
        for c in range(ncand):
            t = h[_RX_C + c]
            ex = -(((((h[6] * t + h[5]) * t + h[4]) * t + h[3]) * t + h[2]) * t + h[1]) * t - h[0]
            if ex > best:
                best, best_s = ex, lo + w * t
    return best, best_s


@nb.njit(**_JIT)
def klc_grid(xs, knots, coef):
    """KLC² on the switching-point grid xs (the bracketing of 5.2.1.3), and the slack arrays k2 + slack, −slack
    (slack = 1e-12 (1 + KLC²), the rounding allowance of the comparisons with the KLC)."""
    k2 = np.empty(xs.size)
    k2s = np.empty(xs.size)
    nsl = np.empty(xs.size)
    k, last = 0, knots.size - 2
    for i in range(xs.size):  # xs ascending: the interval index of _interval, walked instead of searched
        x = xs[i]
        while k < last and knots[k + 1] <= x:
            k += 1
        t = x - knots[k]
        v = ((coef[0, k] * t + coef[1, k]) * t + coef[2, k]) * t + coef[3, k]
        k2[i] = v * v
        sl = 1e-12 * (1.0 + k2[i])
        k2s[i] = k2[i] + sl
        nsl[i] = -sl
    return k2, k2s, nsl


@nb.njit(**_JIT)
def klc_build(knots, values):
    """The KLC of 5.2.1.1: the not-a-knot cubic spline through ṡ_max (5.7) at the knots (coefficients), its
    critical points and the smallest value at the knots and critical points with its location (the dip check)."""
    # the not-a-knot cubic spline through (knots, values): (4, K-1), highest power first (scipy's CubicSpline.c)
    n = knots.size
    h = np.empty(n - 1)
    delta = np.empty(n - 1)
    for k in range(n - 1):
        h[k] = knots[k + 1] - knots[k]
        delta[k] = (values[k + 1] - values[k]) / h[k]
    slopes = np.empty(n)
    if n == 2:
        slopes[0] = delta[0]
        slopes[1] = delta[0]
    elif n == 3:
        c2 = (delta[1] - delta[0]) / (knots[2] - knots[0])
        slopes[0] = delta[0] - c2 * h[0]
        slopes[1] = delta[0] + c2 * h[0]
        slopes[2] = delta[1] + c2 * h[1]
    else:
        sub = np.zeros(n)
        dia = np.zeros(n)
        sup = np.zeros(n)
        r = np.zeros(n)
        for k in range(1, n - 1):
            sub[k], dia[k], sup[k] = h[k], 2.0 * (h[k - 1] + h[k]), h[k - 1]
            r[k] = 3.0 * (h[k] * delta[k - 1] + h[k - 1] * delta[k])
        d0 = h[0] + h[1]
        dia[0], sup[0] = h[1], d0
        r[0] = ((h[0] + 2.0 * d0) * h[1] * delta[0] + h[0] ** 2 * delta[1]) / d0
        d1 = h[n - 2] + h[n - 3]
        sub[n - 1], dia[n - 1] = d1, h[n - 3]
        r[n - 1] = (h[n - 2] ** 2 * delta[n - 3] + (2.0 * d1 + h[n - 2]) * h[n - 3] * delta[n - 2]) / d1
        for k in range(1, n):
            w = sub[k] / dia[k - 1]
            dia[k] -= w * sup[k - 1]
            r[k] -= w * r[k - 1]
        slopes[n - 1] = r[n - 1] / dia[n - 1]
        for k in range(n - 2, -1, -1):
            slopes[k] = (r[k] - sup[k] * slopes[k + 1]) / dia[k]
    c = np.empty((4, n - 1))
    for k in range(n - 1):
        t = (slopes[k] + slopes[k + 1] - 2.0 * delta[k]) / h[k]
        c[0, k] = t / h[k]
        c[1, k] = (delta[k] - slopes[k]) / h[k] - t
        c[2, k] = slopes[k]
        c[3, k] = values[k]
    # the sorted interior critical points (KinematicLimitCurve.__init__)
    K = knots.size
    crit = np.empty(2 * (K - 1))
    nc = 0
    for k in range(K - 1):
        A, B, C = 3.0 * c[0, k], 2.0 * c[1, k], c[2, k]
        hk = knots[k + 1] - knots[k]
        r0 = r1 = np.nan
        if abs(A) <= 1e-14 * (abs(B) + abs(C) + 1e-300):
            if B != 0:
                r0 = -C / B
        else:
            disc = B * B - 4 * A * C
            if disc >= 0:
                sq = np.sqrt(disc)
                qq = -0.5 * (B + (sq if B >= 0 else -sq))
                r0 = qq / A
                if qq != 0:
                    r1 = C / qq
        if 0.0 < r0 < hk:
            crit[nc] = knots[k] + r0
            nc += 1
        if 0.0 < r1 < hk:
            crit[nc] = knots[k] + r1
            nc += 1
    crit = _sort(crit[:nc])
    coef = c
    vmin, smin = values[0], knots[0]
    for i in range(1, knots.size):
        if values[i] < vmin:
            vmin, smin = values[i], knots[i]
    for i in range(crit.size):
        v = klc_at(knots, coef, crit[i])
        if v < vmin:
            vmin, smin = v, crit[i]
    return coef, crit, vmin, smin


# ---------------------------------------------------------------------------- (5.8) at a state
@nb.njit(**_JIT)
def bounds(m, b, d, e, tau, sd):
    """(s̈_min, s̈_max) of (5.8) on arrays: the bounds every joint's |m s̈ + b ṡ² + d ṡ + e| ≤ τ leaves."""
    lo, hi = -np.inf, np.inf
    for i in range(m.size):
        mi, bi, di, ei, ti = m[i], b[i], d[i], e[i], tau[i]
        c = (bi * sd + di) * sd + ei
        scale = 1e-12 * (abs(bi) + abs(ei) + abs(mi) + 1.0)
        if mi > scale:
            up, dn = (ti - c) / mi, (-ti - c) / mi
        elif mi < -scale:
            up, dn = (-ti - c) / mi, (ti - c) / mi
        else:
            if abs(c) > ti:
                return np.inf, -np.inf
            continue
        if up < hi:
            hi = up
        if dn > lo:
            lo = dn
    return lo, hi


@nb.njit(**_JIT)
def boundary_bounds(bterms, which, tau, sd, cap):
    """The boundary accelerations (5.8) at boundary ``which`` of bterms (2, 4, dof), narrowed by the cap (nan = none)."""
    t = bterms[which]
    lo, hi = bounds(t[F_M], t[F_B], t[F_D], t[F_E], tau, sd)
    if cap == cap:
        if which == 0:
            hi = min(hi, cap)
        else:
            lo = max(lo, cap)
    return lo, hi


@nb.njit(**_JIT)
def feasible_speed(bterms, which, tau, sd, cap):
    """The largest boundary speed ≤ sd at which (5.8) leaves a non-empty acceleration interval (bisection; cap
    nan = none)."""
    lo, hi = boundary_bounds(bterms, which, tau, sd, cap)
    if lo <= hi:
        return sd
    a, bb = 0.0, sd
    for _ in range(60):
        mid = 0.5 * (a + bb)
        l_, h_ = boundary_bounds(bterms, which, tau, mid, cap)
        if l_ <= h_:
            a = mid
        else:
            bb = mid
    return a


# ------------------------------------------------------------------------- admissible region, shape
# region codes: the order of dlc.RegionType
R_U11_L12, R_U11_L21, R_U11_L22, R_U12_L22, R_U21_L22, R_COLLAPSED, R_OTHER = 0, 1, 2, 3, 4, 5, 6


@nb.njit(**_JIT)
def _bang_bang(u0, uf, a0, af):
    """A single-switch DLC_ij (5.9) on D = 1: the lines u = u_0 + 2a_0 x (5.10a) and u = u_f − 2a_f (1 − x) (5.10b)
    meet in [0, 1] with u ≥ 0 (5.11), to 1e-12 relative: (exists, x_switch, u_switch)."""
    g0 = u0 - (uf - 2 * af)
    gD = (u0 + 2 * a0) - uf
    scale = 1e-12 * (abs(u0) + abs(uf) + abs(a0) + abs(af) + 1e-300)
    if abs(a0 - af) <= 1e-15 * (abs(a0) + abs(af)) + 1e-300:
        if abs(g0) <= scale:
            return True, 0.0, u0
        return False, 0.0, 0.0
    if not ((g0 <= scale and gD >= -scale) or (g0 >= -scale and gD <= scale)):
        return False, 0.0, 0.0
    x = (uf - u0 - 2 * af) / (2 * (a0 - af))
    x = min(max(x, 0.0), 1.0)
    us = u0 + 2 * a0 * x
    if us < -scale:
        return False, 0.0, 0.0
    return True, x, max(us, 0.0)


@nb.njit(**_JIT)
def admissible(u0, uf, a0max, a0min, afmin, afmax):
    """The admissible region (5.12) of Figure 5.4 with D = 1 (μDLC the highest existing DLC_ij (5.9)–(5.11), λDLC
    the lowest): (ok, kind, upper (i, j, a0, af, x_sw, u_sw), lower (same)) as
    arrays; ok = False when (5.11) fails."""
    found = np.zeros((4, 7))  # i, j, a0, af, x_switch, u_switch, area
    nf = 0
    for i in (1, 2):
        for j in (1, 2):
            a0 = a0max if i == 1 else a0min
            af = afmin if j == 1 else afmax
            ok, xs, us = _bang_bang(u0, uf, a0, af)
            if ok:
                found[nf, 0], found[nf, 1], found[nf, 2], found[nf, 3] = i, j, a0, af
                found[nf, 4], found[nf, 5] = xs, us
                found[nf, 6] = 0.5 * (u0 + us) * xs + 0.5 * (us + uf) * (1.0 - xs)
                nf += 1
    if nf == 0:
        return False, R_OTHER, found[0], found[0]
    ku, kl = 0, 0
    for k in range(1, nf):
        ak, sk = found[k, 6], found[k, 0] + found[k, 1]
        # max by (area, -(i+j)), first of the largest
        au, su = found[ku, 6], found[ku, 0] + found[ku, 1]
        if ak > au or (ak == au and -sk > -su):
            ku = k
        al, sl = found[kl, 6], found[kl, 0] + found[kl, 1]
        if ak < al or (ak == al and sk < sl):
            kl = k
    au, al = found[ku, 6], found[kl, 6]
    if ku == kl or abs(au - al) <= 1e-12 * (abs(au) + 1e-300):
        kind = R_COLLAPSED
    else:
        ui, uj, li, lj = found[ku, 0], found[ku, 1], found[kl, 0], found[kl, 1]
        kind = R_OTHER
        if ui == 1 and uj == 1:
            if li == 1 and lj == 2:
                kind = R_U11_L12
            elif li == 2 and lj == 1:
                kind = R_U11_L21
            elif li == 2 and lj == 2:
                kind = R_U11_L22
        elif li == 2 and lj == 2:
            if ui == 1 and uj == 2:
                kind = R_U12_L22
            elif ui == 2 and uj == 1:
                kind = R_U21_L22
    return True, kind, found[ku], found[kl]


@nb.njit(**_JIT)
def _bb_u(x, u0, uf, a0, af, xsw):
    """u = ṡ² on the single-switch DLC (5.10a)/(5.10b) of D = 1 at x."""
    return u0 + 2 * a0 * x if x <= xsw else uf - 2 * af * (1.0 - x)


@nb.njit(**_LEAF)
def _hfun(x, knots, coef, u0, uf, a0, af, xsw):
    """KLC² − u on that DLC: the function whose zero is the switching point of 5.2.1.3."""
    return klc_at(knots, coef, x) ** 2 - _bb_u(x, u0, uf, a0, af, xsw)


@nb.njit(**_LEAF)
def _gap(k2, xs, i, u0, uf, a0, af, xsw):
    """KLC² − u at grid point i on that DLC (k2 = KLC² on the grid xs): :func:`_hfun` from the grid's table."""
    return k2[i] - _bb_u(xs[i], u0, uf, a0, af, xsw)


@nb.njit(**_LEAF)
def _illinois(a, b, fa, fb, knots, coef, u0, uf, a0, af, xsw):
    side = 0
    for _ in range(60):
        c = (a * fb - b * fa) / (fb - fa) if fb != fa else 0.5 * (a + b)
        fc = _hfun(c, knots, coef, u0, uf, a0, af, xsw)
        if abs(b - a) < 1e-13 or fc == 0.0:
            return c
        if (fc > 0) == (fb > 0):
            b, fb = c, fc
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = c, fc
            if side == 1:
                fb *= 0.5
            side = 1
    return 0.5 * (a + b)


# shape status codes
SH_OK, SH_FAIL = 0, 1
# failure reasons (tvp._SHAPE_REASONS holds the messages in this order)
F_DLC, F_DLC_EQUAL, F_LAMBDA, F_ACC_START, F_BRAKE_START, F_BRAKE_END, F_ACC_END, F_OVERLAP, F_RAMP1, F_RAMP2 = range(10)


@nb.njit(**_JIT)
def shape(sd0, sdf, bterms, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern):
    """The initial trajectory (5.9)–(5.13), 5.2.1.3: (5.8) at the boundaries from bterms (2, 4, dof) = m, b, d, e at s = 0, 1, the
    ramp caps caps[0:2] (nan = none) and the scalar speed cap caps[2] = sd_max (inf = none; sd0, sdf ≤ it).
    Returns (status, side, reason, kb, out), out = (a1, a2, v, s_a, s_c, kind).

    The speed cap: the limit curve is min(KLC, sd_max). With ṡ_0, ṡ_f ≤ sd_max the cruise level of 5.2.1.3
    over it is min(v_KLC, sd_max) (v_KLC the KLC's minimum between its intersections with μDLC), and where
    μDLC alone is the trajectory but peaks above sd_max, a cruise at sd_max: both ramps are monotone in ṡ,
    so the TVP never exceeds the cap."""
    out = np.zeros(6)
    a0min, a0max = boundary_bounds(bterms, 0, tau, sd0, caps[0])
    afmin, afmax = boundary_bounds(bterms, 1, tau, sdf, caps[1])
    u0, uf = sd0 * sd0, sdf * sdf
    ok, kind, up, lw = admissible(u0, uf, a0max, a0min, afmin, afmax)
    if not ok:
        if sd0 > sdf * (1 + 1e-9):
            return SH_FAIL, 0, F_DLC, 0, out
        if sdf > sd0 * (1 + 1e-9):
            return SH_FAIL, 1, F_DLC, 0, out
        return SH_FAIL, 2, F_DLC_EQUAL, 0, out
    n = xs.size
    li, lj = lw[0], lw[1]
    low_12 = li == 1 and lj == 2
    low_21 = li == 2 and lj == 1
    for kb in range(n):
        x = xs[kb]
        lo_o = u0 + 2 * a0min * x
        lo_f = uf - 2 * afmax * (1.0 - x)
        if low_12 or low_21:
            lam = _bb_u(x, u0, uf, lw[2], lw[3], lw[4])
        else:
            lam = max(max(lo_o, lo_f), 0.0)
        if lam > k2s[kb]:
            if low_12:
                side = 1
            elif low_21:
                side = 0
            else:
                side = 0 if lo_o >= lo_f else 1
            return SH_FAIL, side, F_LAMBDA, kb, out
    mu_a0, mu_af, mu_xs, mu_us = up[2], up[3], up[4], up[5]
    first, last = -1, -1
    # KLC² − μDLC on the grid (below −slack: μDLC above the KLC); not stored: the few used again are recomputed
    # below, the same floats
    for i in range(n):
        if _gap(k2, xs, i, u0, uf, mu_a0, mu_af, mu_xs) < nsl[i]:
            if first < 0:
                first = i
            last = i
    if first < 0:
        xw = mu_xs
        hw = _hfun(xw, knots, coef, u0, uf, mu_a0, mu_af, mu_xs)
        peak_ok = hw >= -1e-12 * (1.0 + mu_us)
        if peak_ok and mu_us <= caps[2] * caps[2]:
            xw = snap_unit(mu_xs, mu_us == 0.0)
            a1 = 0.0 if xw == 0.0 else mu_a0  # a ramp of zero length has no acceleration (as the plan reports)
            a2 = 0.0 if xw == 1.0 else mu_af
            out[0], out[1], out[2], out[3], out[4], out[5] = a1, a2, np.sqrt(mu_us), xw, xw, kind
            return SH_OK, 0, 0, 0, out
        k = _left(xs, xw)
        if peak_ok:  # μDLC under the KLC, over the cap: cruise at the cap (s_1, s_2 not needed)
            s1 = s2 = -1.0
        elif k == 0:
            s1 = 0.0
        else:
            s1 = _illinois(xs[k - 1], xw, _gap(k2, xs, k - 1, u0, uf, mu_a0, mu_af, mu_xs), hw, knots, coef, u0, uf,
                           mu_a0, mu_af, mu_xs)
        if k >= n:
            s2 = 1.0
        elif xw < xs[k]:
            s2 = _illinois(xw, xs[k], hw, _gap(k2, xs, k, u0, uf, mu_a0, mu_af, mu_xs), knots, coef, u0, uf, mu_a0,
                           mu_af, mu_xs)
        else:
            s2 = xw
    else:
        if first == 0:
            s1 = 0.0
        else:
            s1 = _illinois(xs[first - 1], xs[first], _gap(k2, xs, first - 1, u0, uf, mu_a0, mu_af, mu_xs),
                           _gap(k2, xs, first, u0, uf, mu_a0, mu_af, mu_xs), knots, coef, u0, uf, mu_a0, mu_af, mu_xs)
        if last == n - 1:
            s2 = 1.0
        else:
            s2 = _illinois(xs[last], xs[last + 1], _gap(k2, xs, last, u0, uf, mu_a0, mu_af, mu_xs),
                           _gap(k2, xs, last + 1, u0, uf, mu_a0, mu_af, mu_xs), knots, coef, u0, uf, mu_a0, mu_af,
                           mu_xs)
    vmin = caps[2]
    if s1 >= 0.0:
        vk, _ = klc_min_on(knots, coef, crit, s1, s2)
        vmin = min(vk, vmin)
    V = vmin * vmin
    eps = 1e-12 * (V + u0 + uf + 1e-300)
    if V > u0 + eps:
        a1 = a0max
        if a1 <= 0:
            return SH_FAIL, 0, F_ACC_START, 0, out
    elif V < u0 - eps:
        a1 = mu_a0 if mu_a0 < 0 else a0min
        if a1 >= 0:
            return SH_FAIL, 0, F_BRAKE_START, 0, out
    else:
        a1 = 0.0
        V = u0
    s_a = 0.0 if a1 == 0.0 else (V - u0) / (2 * a1)
    if V > uf + eps:
        a2 = mu_af if mu_af < 0 else afmin
        if a2 >= 0:
            return SH_FAIL, 1, F_BRAKE_END, 0, out
    elif V < uf - eps:
        a2 = afmax
        if a2 <= 0:
            return SH_FAIL, 1, F_ACC_END, 0, out
    else:
        a2 = 0.0
    s_c = 1.0 if a2 == 0.0 else 1.0 - (uf - V) / (2 * a2)
    s_a, s_c = snap_unit(s_a, V == 0.0), snap_unit(s_c, V == 0.0)
    if s_a > s_c + 1e-12:
        return SH_FAIL, 0 if sd0 >= sdf else 1, F_OVERLAP, 0, out
    s_a = min(s_a, s_c)
    if s_a == 0.0:  # a ramp of zero length has no acceleration (as the plan reports; the tuning checks that row)
        a1 = 0.0
    if s_c == 1.0:
        a2 = 0.0
    n1 = _right(xs, s_a)
    for i in range(n1):
        if u0 + 2 * a1 * xs[i] > k2s[i]:
            return SH_FAIL, 0, F_RAMP1, 0, out
    # the ramps' speed at their switching point is V by construction; the allowance adds the rounding of s_a, 1 − s_c
    # (an ulp of s ≤ 1 times the ramp's slope 2|a|): a short last ramp (1 − s_c ≈ 5e-9, a slow MoveJ) carries a relative
    # error 1e-16/(1 − s_c) ≫ 1e-12 into uf − 2 a2 (1 − s_c), which refused such segments at some speeds and not others
    if u0 + 2 * a1 * s_a > klc_at(knots, coef, s_a) ** 2 * (1 + 1e-12) + 8.9e-16 * abs(a1):
        return SH_FAIL, 0, F_RAMP1, 0, out
    n2 = _left(xs, s_c)
    for i in range(n2, n):
        if uf - 2 * a2 * (1.0 - xs[i]) > k2s[i]:
            return SH_FAIL, 1, F_RAMP2, 0, out
    if uf - 2 * a2 * (1 - s_c) > klc_at(knots, coef, s_c) ** 2 * (1 + 1e-12) + 8.9e-16 * abs(a2):
        return SH_FAIL, 1, F_RAMP2, 0, out
    tol = 1e-12 * (1.0 + V) + 1e-12
    if s_a > 0:
        r, _ = ramp_excess(knots, coef, bern, 0.0, s_a, u0, 2 * a1, tol)
        if r > tol:
            return SH_FAIL, 0, F_RAMP1, 0, out
    if s_c < 1:
        r, _ = ramp_excess(knots, coef, bern, s_c, 1.0, uf - 2 * a2 * (1.0 - s_c), 2 * a2, tol)
        if r > tol:
            return SH_FAIL, 1, F_RAMP2, 0, out
    out[0], out[1], out[2], out[3], out[4], out[5] = a1, a2, np.sqrt(V), s_a, s_c, kind
    return SH_OK, 0, 0, 0, out


# what the bisection of :func:`bisect_speeds` varies: the first speed (v, ṡ_f), the last one (ṡ_0, v), or both by
# one factor (v ṡ_0, v ṡ_f); and, as ``accept``, the failure side that still counts as a pass (EXISTS: none)
V_FIRST, V_LAST, V_BOTH = 0, 1, 2
EXISTS = -1


@nb.njit(**_JIT)
def speeds_pass(vary, accept, sd0, sdf, v, bterms, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern):
    """The predicate of the lowering loop's bisections at v: the boundary speeds (``vary``: (v, sdf), (sd0, v) or
    (v sd0, v sdf)) pass if :func:`shape` (same further arguments) finds the trajectory there or, with ``accept``
    ≥ 0 a side (0, 1, 2 = both), fails naming another side than ``accept``."""
    if vary == V_FIRST:
        x0, xf = v, sdf
    elif vary == V_LAST:
        x0, xf = sd0, v
    else:
        x0, xf = v * sd0, v * sdf
    st, side, _, _, _ = shape(x0, xf, bterms, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern)
    return st == SH_OK or (accept != EXISTS and side != accept)


@nb.njit(**_JIT)
def bisect_speeds(vary, accept, sd0, sdf, lo, hi, steps, bterms, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern):
    """The boundary-speed bisection of the lowering loop (:func:`._lower.lower` and its raise back) in one call: from
    [lo, hi], ``steps`` halvings at mid = (lo + hi)/2, mid the new lo where :func:`speeds_pass` (the same
    ``vary``, ``accept``) holds at it, the new hi otherwise. Returns lo."""
    a, b = lo, hi
    for _ in range(steps):
        mid = 0.5 * (a + b)
        if speeds_pass(vary, accept, sd0, sdf, mid, bterms, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern):
            a = mid
        else:
            b = mid
    return a


@nb.njit(**_JIT)
def interp_bounds(bterms, x, sd, tau):
    """(5.8) at (x, ṡ) with m, b, d, e interpolated linearly between s = 0, 1."""
    dof = tau.size
    t = np.empty((4, dof))
    w0, w1 = 1.0 - x, x
    for f in range(4):
        for i in range(dof):
            t[f, i] = w0 * bterms[0, f, i] + w1 * bterms[1, f, i]
    return bounds(t[F_M], t[F_B], t[F_D], t[F_E], tau, sd)


# ------------------------------------------------------------------------- exact largest-feasible solves
@nb.njit(**_JIT)
def _candidates(c, lo, hi):
    """The finite candidates in [lo, hi], as a max-heap (they are then taken largest first)."""
    n = c.size
    keep = np.empty(n)
    m = 0
    for i in range(n):
        x = c[i]
        if np.isfinite(x) and x >= lo and x <= hi:
            keep[m] = x
            m += 1
    x = keep[:m]
    for root0 in range(m // 2 - 1, -1, -1):  # heapify: sift every inner node down
        _sift_down(x, root0, m)
    return x


@nb.njit(**_JIT)
def _pop_max(x, end):
    """The largest of the heap x[:end]; the heap shrinks to x[:end − 1]."""
    top = x[0]
    x[0] = x[end - 1]
    _sift_down(x, 0, end - 1)
    return top


# a row's failure at x is sure (its exact value beyond the allowance too) only if the computed excess exceeds the
# evaluation's rounding, bounded by this many units of 2^-52 of the sum of the terms' magnitudes
_FAIL_ULPS = 16.0 * 2.220446049250313e-16
_QUAD, _SPEED = 0, 1  # the row kinds: (5.27) P x² + Q x + R; (5.24) A w² + B σ + C, σ = sqrt(α w² + β)


@nb.njit(**_JIT)
def _quad_row_roots(p, q, R, t, out, n):
    """The roots of one row's p x² + q x + R = ∓t (5.27; the numerically stable pair qq/p, (R ± t)/qq, nan where
    undefined) written to out[n:]; returns the new n. The one formula of the scan and the descent, so both see
    the same floats."""
    for sgn in (-1.0, 1.0):
        rr = R + sgn * t
        disc = q * q - 4.0 * p * rr
        if disc >= 0.0:
            sq = np.sqrt(disc)
            qq = -0.5 * (q + (sq if q >= 0.0 else -sq))
            out[n] = qq / p if p != 0 else np.nan
            out[n + 1] = rr / qq if qq != 0 else np.nan
            n += 2
    return n


@nb.njit(**_JIT)
def _speed_row_roots(a, b1, ck, alk, bek, t, out, n):
    """The candidate cruise speeds w ≥ 0 of one row of (5.24), A w² + B σ + C = ±t with σ = sqrt(α w² + β): the
    roots of the quadratic in σ mapped to w (or of the one in w² for α = 0), at most 4, written to out[n:];
    returns the new n. The one formula of the scan and the descent, so both see the same floats."""
    for sgn in (1.0, -1.0):
        if alk > 0:
            a2 = a / alk
            c0 = (ck - a * bek / alk) - sgn * t
            disc = b1 * b1 - 4 * a2 * c0
            if disc >= 0:
                sq = np.sqrt(disc)
                qq = -0.5 * (b1 + (sq if b1 >= 0 else -sq))
                for r in range(2):
                    if r == 0:
                        sig = qq / a2 if a2 != 0 else np.nan
                    else:
                        sig = c0 / qq if qq != 0 else np.nan
                    W = (sig * sig - bek) / alk
                    if sig >= 0 and W >= 0 and np.isfinite(W):
                        out[n] = np.sqrt(W)
                        n += 1
        else:
            fz = b1 * np.sqrt(bek) + ck
            W = -(fz - sgn * t) / a if a != 0 else np.nan
            if np.isfinite(W) and W >= 0:
                out[n] = np.sqrt(W)
                n += 1
    return n


@nb.njit(**_JIT)
def _row_roots(kind, A, B, C, al, be, t, k, i, out, n):
    """The candidates of row (k, i) of ``kind`` (at most 4) written to out[n:]; returns the new n."""
    if kind == _QUAD:
        return _quad_row_roots(A[k, i], B[k, i], C[k, i], t, out, n)
    return _speed_row_roots(A[k, i], B[k, i], C[k, i], al[k, i], be[k, i], t, out, n)


@nb.njit(**_JIT)
def _row_value(kind, A, B, C, al, be, k, i, x):
    """Row (k, i) at x, and the sum of its terms' magnitudes (the scale of its rounding), for the row ``kind``."""
    if kind == _QUAD:
        p, q, r = A[k, i], B[k, i], C[k, i]
        return (p * x + q) * x + r, (abs(p) * x + abs(q)) * x + abs(r)
    sig = np.sqrt(al[k, i] * x * x + be[k, i])
    return A[k, i] * x * x + B[k, i] * sig + C[k, i], abs(A[k, i]) * x * x + abs(B[k, i]) * sig + abs(C[k, i])


@nb.njit(**_JIT)
def _failing_row(kind, A, B, C, al, be, tau, x, last):
    """The first row (flat index) with |value at x| > τ (1 + 1e-12), the row ``last`` (the one that failed last)
    tested first: the same per-row test, so the same answer, with fewer rows evaluated; −1 if every row holds."""
    K, dof = A.shape
    k, i = last // dof, last % dof
    if not abs(_row_value(kind, A, B, C, al, be, k, i, x)[0]) <= tau[i] * (1.0 + 1e-12):
        return last
    for k in range(K):  # then in flat order (row k, joint i: the flat index k·dof + i), without a division per row
        for i in range(dof):
            if not abs(_row_value(kind, A, B, C, al, be, k, i, x)[0]) <= tau[i] * (1.0 + 1e-12):
                return k * dof + i
    return -1


@nb.njit(**_JIT)
def _scan(kind, A, B, C, al, be, tau, lo, hi):
    """The scan that decides where the descent cannot (rows of ``kind``; al, be unused for _QUAD): the largest
    holding point of every candidate (the rows' roots, lo, hi) and every candidate stepped inward by 1e-10 (one
    that fails, x (1 − 1e-10) ≥ lo); nan if none. The candidates are tried largest first; a failing one's step
    inward is kept as the best so far, returned once no candidate left is above it. The computed root of an
    ill-conditioned row (large terms that cancel: a first ramp of s_a ~ 1e-5 in (5.24)) can fail its own row — by
    its rounding or, with the root's own error, by a few times more (review 14) — where the row holds 1e-10 inward:
    that step inward then competes with the candidates below it on equal terms, so the answer does not jump between
    neighbouring inputs nor depend on the order the rows are tested in (the history: docs/planning.md 4, review 14)."""
    K, dof = A.shape
    c = np.empty(4 * K * dof + 2)
    c[0], c[1] = hi, lo
    n = 2
    for k in range(K):  # (the order of the candidates does not change the answer: the largest holding point)
        for i in range(dof):
            n = _row_roots(kind, A, B, C, al, be, tau[i], k, i, c, n)
    h = _candidates(c[:n], lo, hi)
    last = 0
    best = -np.inf  # the largest holding candidate stepped inward so far
    for m in range(h.size, 0, -1):
        x = _pop_max(h, m)
        if best >= x:
            return best
        last = _failing_row(kind, A, B, C, al, be, tau, x, last)
        if last < 0:
            return x
        y = x * (1 - 1e-10)
        if y >= lo and y > best and _failing_row(kind, A, B, C, al, be, tau, y, last) < 0:
            best = y
    return best if best > -np.inf else np.nan


@nb.njit(**_JIT)
def _below(c, n, lo, hi, x):
    """The largest finite c[:n] in [lo, hi] and below x, −inf if none."""
    best = -np.inf
    for m in range(n):
        v = c[m]
        if np.isfinite(v) and v >= lo and v <= hi and v < x and v > best:
            best = v
    return best


@nb.njit(**_JIT)
def _descent(kind, A, B, C, al, be, tau, lo, hi):
    """The descent of :func:`largest_feasible` (its docstring: the steps and the three exits to the scan) on rows
    of ``kind`` (al, be unused for _QUAD): the answer, or nan where the scan must decide."""
    K, dof = A.shape
    x = hi
    last = 0
    c = np.empty(4)
    for _ in range(4 * K * dof + 2):  # each step moves to a smaller candidate (at most 4 per row)
        fail = _failing_row(kind, A, B, C, al, be, tau, x, last)
        if fail < 0:
            return x
        last = fail
        k, i = fail // dof, fail % dof
        v, mag = _row_value(kind, A, B, C, al, be, k, i, x)
        if abs(v) - tau[i] * (1.0 + 1e-12) <= _FAIL_ULPS * mag:
            break  # a failure within the row's rounding (x at its own root): not a sure one, the scan decides
        if abs(_row_value(kind, A, B, C, al, be, k, i, x * (1 - 1e-10))[0]) <= tau[i] * (1.0 + 1e-12):
            break  # the row holds 1e-10 inward (its computed root off by more than its rounding): the scan decides
        x = _below(c, _row_roots(kind, A, B, C, al, be, tau[i], k, i, c, 0), lo, hi, x)
        if x == -np.inf:
            break
    return np.nan


@nb.njit(**_JIT)
def largest_feasible(P, Q, R, tau, lo, hi):
    """The free-boundary scale λ of (5.27): on rows τ = λ²P + λQ + R (K, dof), P = m s̈* + b ṡ*², Q = d ṡ*,
    R = e* (5.25)–(5.26), with the limit tau (dof,) per column, the largest x in [lo, hi] with
    −τ ≤ P x² + Q x + R ≤ τ for every row; nan if none. (Also the fixed-boundary cruise speed w of (5.24) when
    σ = w.) The candidates are hi and the roots of P x² + Q x + R = ±τ in [lo, hi]; the answer is the largest
    candidate at which every row holds. Found by descent: from x = hi, while a row fails at x, x moves to that
    row's largest root below x — the row holds at the answer and fails at x, so one of its roots lies in between
    and no candidate at or above the answer is skipped (up to the test's 1e-12 allowance: a candidate of another
    row that passes the failing row only by it, within 1e-12 beyond that row's root, is stepped over). Where the
    failing row has no root below x, or fails at x by no more than its evaluation's rounding (``_FAIL_ULPS``: x at
    or near its own root, where the computed root of an ill-conditioned row, large terms that cancel, may lie
    just outside the band it bounds — the step to the row's next root would skip the band), or holds 1e-10 below x
    (a root, of a speed row, off by more than that rounding: review 14), the scan of every candidate decides
    (:func:`_scan`, which also steps inward by 1e-10)."""
    x = _descent(_QUAD, P, Q, R, P, P, tau, lo, hi)
    return x if x == x else _scan(_QUAD, P, Q, R, P, P, tau, lo, hi)


@nb.njit(**_JIT)
def largest_feasible_speed(A, B, C, al, be, tau, lo, hi):
    """The fixed-boundary cruise speed w of (5.22)–(5.24) on rows (K, dof): the largest w in [lo, hi] with
    −τ ≤ A w² + B σ + C ≤ τ, σ = sqrt(α w² + β), every row (σ = w at a switching point, α = 0 at a boundary
    whose speed is fixed, ρ-blends inside a ramp); nan if none. Exact: the candidates are hi and the roots of
    the quadratics in σ (or in w² for α = 0); the answer is found as in :func:`largest_feasible`."""
    x = _descent(_SPEED, A, B, C, al, be, tau, lo, hi)
    return x if x == x else _scan(_SPEED, A, B, C, al, be, tau, lo, hi)


# ------------------------------------------------------------------------------------------ predictor
# dyn table: (4, 6, dof) rows dyn0, dA, dC, dyn1; fields m, b, d, e, g, f'; node positions sv (4,)
@nb.njit(**_JIT)
def pred_nodes(sv, dyn, use):
    """The interior predictor's nodes (pitom's addition to 5.2.2: m, b, G, f' by the Lagrange polynomial
    through the DT points) from the rows ``use`` of the dyn table: nodes sorted by s (stable), closer than
    1e-3 merged; (x (K,), vall (K, 4 dof) = m, b, G, f', 1/denominators (K,))."""
    nu = use.size
    order = np.arange(nu)  # stable insertion sort of the rows by s (np.argsort kind="mergesort")
    for r in range(1, nu):
        k = r
        while k > 0 and sv[use[order[k - 1]]] > sv[use[order[k]]]:
            order[k - 1], order[k] = order[k], order[k - 1]
            k -= 1
    dof = dyn.shape[2]
    keep = np.empty(nu, dtype=np.int64)
    K = 0
    for r in range(nu):
        idx = use[order[r]]
        if K == 0 or sv[idx] - sv[keep[K - 1]] > NODE_MIN_GAP:
            keep[K] = idx
            K += 1
    x = np.empty(K)
    vall = np.empty((K, 4 * dof))
    for j in range(K):
        idx = keep[j]
        x[j] = sv[idx]
        for i in range(dof):
            vall[j, i] = dyn[idx, F_M, i]
            vall[j, dof + i] = dyn[idx, F_B, i]
            vall[j, 2 * dof + i] = dyn[idx, F_G, i]
            vall[j, 3 * dof + i] = dyn[idx, F_DQ, i]
    invl = np.empty(K)
    for j in range(K):
        p = 1.0
        for k in range(K):
            if k != j:
                p *= x[j] - x[k]
        invl[j] = 1.0 / p
    return x, vall, invl


@nb.njit(**_JIT)
def _lagrange_t(x, invl, s, vall, c0, c1):
    """(W @ vall)[:, c0:c1] transposed, (c1 − c0, N): W (N, K) the Lagrange weights
    L_j(s) = 1/denom_j · Π_{k≠j} (s − x_k) of the interior predictor. The inner loops run over the points
    and vectorize."""
    K, N = x.size, s.size
    Wt = np.empty((K, N))
    for j in range(K):
        first = True
        for k in range(K):
            if k == j:
                continue
            xk = x[k]
            if first:
                for n in range(N):
                    Wt[j, n] = invl[j] * (s[n] - xk)
                first = False
            else:
                for n in range(N):
                    Wt[j, n] *= s[n] - xk
        if first:  # a single node: the constant 1/denom
            for n in range(N):
                Wt[j, n] = invl[j]
    M = c1 - c0
    out = np.empty((M, N))
    for c in range(M):
        v = vall[0, c0 + c]
        o = out[c]
        w0 = Wt[0]
        for n in range(N):
            o[n] = w0[n] * v
        for k in range(1, K):
            v = vall[k, c0 + c]
            wk = Wt[k]
            for n in range(N):
                o[n] += wk[n] * v
    return out


@nb.njit(**_JIT)
def pred_at(x, vall, invl, fric, s):
    """The predicted m, b, d, e of (5.4) at s (N ≥ 2; d = r²f_v f', e = G + r f_c(sign f')), each (N, dof); fric (3, dof) = r²f_v, r f_c+, r f_c−."""
    dof = fric.shape[1]
    At = _lagrange_t(x, invl, s, vall, 0 * dof, 4 * dof)
    N = s.size
    m = np.empty((N, dof))
    b = np.empty((N, dof))
    d = np.empty((N, dof))
    e = np.empty((N, dof))
    for n in range(N):
        for i in range(dof):
            m[n, i] = At[i, n]
            b[n, i] = At[dof + i, n]
            dq = At[3 * dof + i, n]
            d[n, i] = fric[FR_VISC, i] * dq
            coul = fric[FR_CPOS, i] if dq > 0 else (fric[FR_CNEG, i] if dq < 0 else 0.0)
            e[n, i] = At[2 * dof + i, n] + coul
    return m, b, d, e


@nb.njit(**_JIT)
def _over(v, t, tol):
    """|torque| v / limit t > 1 + tol, the ratio test of (5.20)/(5.21), with the division only where it can hold
    (v ≤ t gives v / t ≤ 1 in correctly rounded arithmetic; NaN fails both, as it failed the ratio alone)."""
    return v > t and v / t > 1.0 + tol


@nb.njit(**_JIT)
def pred_static(x, vall, invl, fric, s, tau):
    """Whether |e_i| = |G_i + Coulomb_i| predicted at s exceeds τ_i (1e-9) anywhere (pred_at's e only)."""
    dof = fric.shape[1]
    # a joint whose predicted |G_i| on [0, 1] — bounded by the Bernstein coefficients of the cubic, with 1e-9
    # for rounding (nodes ≥ 1e-3 apart keep the evaluation's rounding below 1e-10 of the values) — plus its
    # larger Coulomb term stays within τ_i cannot exceed it at any s: the grid is evaluated only if one may
    cg = pred_coef(x, vall, invl, 2 * dof, dof)
    may = False
    for i in range(dof):
        b0, b1 = cg[i, 0], cg[i, 0] + cg[i, 1] / 3.0
        b2, b3 = cg[i, 0] + (2.0 * cg[i, 1] + cg[i, 2]) / 3.0, cg[i, 0] + cg[i, 1] + cg[i, 2] + cg[i, 3]
        bound = max(max(abs(b0), abs(b1)), max(abs(b2), abs(b3)))
        cmax = max(abs(fric[FR_CPOS, i]), abs(fric[FR_CNEG, i]))
        if not bound * (1.0 + 1e-9) + cmax <= tau[i]:
            may = True
            break
    if not may:
        return False
    At = _lagrange_t(x, invl, s, vall, 2 * dof, 4 * dof)
    for n in range(s.size):
        for i in range(dof):
            dq = At[dof + i, n]
            coul = fric[FR_CPOS, i] if dq > 0 else (fric[FR_CNEG, i] if dq < 0 else 0.0)
            if _over(abs(At[i, n] + coul), tau[i], 1e-9):
                return True
    return False


@nb.njit(**_JIT)
def pred_coef(x, vall, invl, c0, dof):
    """Columns c0 .. c0 + dof − 1 of the predictor (vall's m, b, G, f' blocks) as monomials (dof, 4): for the
    f' block c_0 + c_1 s + c_2 s² + c_3 s³ = Σ_j f'_i(x_j) L_j(s), L_j(s) = 1/denom_j · Π_{k≠j} (s − x_k) (the
    Lagrange form of :func:`_lagrange_t`; K ≤ 4 nodes, so degree ≤ 3)."""
    K = x.size
    c = np.zeros((dof, 4))
    basis = np.empty(4)
    for j in range(K):
        basis[0] = invl[j]  # the monomial coefficients of L_j, built one factor (s − x_k) at a time
        basis[1] = basis[2] = basis[3] = 0.0
        deg = 0
        for k in range(K):
            if k == j:
                continue
            xk = x[k]
            for p in range(deg + 1, 0, -1):
                basis[p] = basis[p - 1] - xk * basis[p]
            basis[0] = -xk * basis[0]
            deg += 1
        for i in range(dof):
            v = vall[j, c0 + i]
            for p in range(4):
                c[i, p] += v * basis[p]
    return c


@nb.njit(**_JIT)
def _root_between(c, i, lo, hi, plo):
    """The root of the monotone polynomial c[i] in (lo, hi), where it changes sign (plo = its value at lo):
    Newton steps kept inside the bracket, bisection where a step leaves it (rtsafe), to the last bits."""
    d1, d2, d3 = c[i, 1], 2.0 * c[i, 2], 3.0 * c[i, 3]
    neg_lo = plo < 0.0
    r = 0.5 * (lo + hi)
    for _ in range(100):
        p = _horner_up(c[i], 0, 3, r)
        if p == 0.0:
            return r
        if (p < 0.0) == neg_lo:
            lo = r
        else:
            hi = r
        dp = (d3 * r + d2) * r + d1
        nr = r - p / dp if dp != 0.0 else 0.5 * (lo + hi)
        if not (lo < nr < hi):
            nr = 0.5 * (lo + hi)
        if nr == r or hi - lo <= 4.0 * 2.220446049250313e-16 * max(abs(lo), abs(hi)):
            return nr
        r = nr
    return r


@nb.njit(**_JIT)
def _pow2_exponent(m):
    """The exponent e of math.frexp(m) (m · 2^−e in [0.5, 1)) for a largest |entry| m > 0 and finite, else 0 (no
    scaling: ldexp(x, 0) is x)."""
    if not (m > 0.0 and math.isfinite(m)):
        return 0
    return math.frexp(m)[1]


@nb.njit(**_JIT)
def _opposite(u, v):
    """u and v non-zero and of opposite signs (NaN: False) — by comparisons, not u·v < 0, whose product
    underflows to ∓0 for |u v| below 1e-323 (f' values below 1e-162 would lose their sign change)."""
    return (u < 0.0 and v > 0.0) or (u > 0.0 and v < 0.0)


@nb.njit(**_JIT)
def poly_sign_changes(c, a, b):
    """Every s in (a, b) where one of the cubics c (dof, 4) (monomials, ascending: :func:`_horner_up`) changes
    sign: its real roots of odd multiplicity, found exactly — a cubic is monotone between the zeros of its derivative (a
    quadratic, closed form), so each monotone piece holds at most one root, where the piece's end values differ
    in sign; that root is bracketed and polished (:func:`_root_between`). Order: by row, then by s."""
    dof = c.shape[0]
    out = np.empty(3 * dof)
    n = 0
    br = np.empty(4)
    pv = np.empty(4)
    if not b > a:
        return out[:0]
    c = c.copy()  # each row scaled by a power of 2 (exact: the same roots, the same floats in the normal range)
    for i in range(dof):  # to its largest coefficient in [0.5, 1), so that no product under- or overflows
        m = 0.0
        for p in range(4):
            m = max(m, abs(c[i, p]))
        e = _pow2_exponent(m)  # in place, no array per row
        for p in range(4):
            c[i, p] = math.ldexp(c[i, p], -e)
    for i in range(dof):
        br[0] = a
        nb_ = 1
        # zeros of f''_i = c1 + 2 c2 s + 3 c3 s² inside (a, b), ascending (the quadratic scaled as the rows)
        A, B, Cq = 3.0 * c[i, 3], 2.0 * c[i, 2], c[i, 1]
        e = _pow2_exponent(max(max(max(0.0, abs(A)), abs(B)), abs(Cq)))  # the order of a loop from 0 (NaN)
        A, B, Cq = math.ldexp(A, -e), math.ldexp(B, -e), math.ldexp(Cq, -e)
        r1 = r2 = np.nan
        if A != 0.0:
            disc = B * B - 4.0 * A * Cq
            if disc > 0.0:
                qq = -0.5 * (B + math.copysign(math.sqrt(disc), B))
                r1, r2 = qq / A, (Cq / qq if qq != 0.0 else np.nan)
                if r2 < r1:
                    r1, r2 = r2, r1
        elif B != 0.0:
            r1 = -Cq / B
        for r in (r1, r2):
            if r == r and a < r < b:
                br[nb_] = r
                nb_ += 1
        br[nb_] = b
        nb_ += 1
        for k in range(nb_):
            pv[k] = _horner_up(c[i], 0, 3, br[k])
        for k in range(nb_ - 1):
            if _opposite(pv[k], pv[k + 1]):
                out[n] = _root_between(c, i, br[k], br[k + 1], pv[k])
                n += 1
            elif pv[k + 1] == 0.0 and 0 < k + 1 < nb_ - 1 and _opposite(pv[k], pv[k + 2]):
                out[n] = br[k + 1]  # a zero exactly at an extremum of f'_i that still changes sign (an inflection)
                n += 1
    return out[:n]


@nb.njit(**_JIT)
def pred_reversals(x, vall, invl, dof, a, b):
    """The joint reversals of the interior check in (a, b): where a predicted f'_i changes sign, so that the
    Coulomb term r·f_c(sign f'_i) of e in (5.4) switches (:func:`pred_at`) — all of them, as the sign changes of
    the predictor's polynomial f'_i (:func:`pred_coef` of the f' block, :func:`poly_sign_changes`)."""
    return poly_sign_changes(pred_coef(x, vall, invl, 3 * dof, dof), a, b)


@nb.njit(**_JIT)
def pred_rho(rev, base, a, b):
    """The fractions ρ of a phase [a, b] the interior check samples: the even fractions plus both sides (±1e-6) of every reversal inside (a, b)."""
    ni = 0
    for r in rev:
        if r > a and r < b:
            ni += 1
    if ni == 0:  # (also b ≤ a) base itself, not a copy: the callers only read the fractions
        return base
    extra = np.empty(base.size + 2 * ni)
    for i in range(base.size):
        extra[i] = base[i]
    m = base.size
    for sgn in (-1.0, 1.0):
        for r in rev:
            if r > a and r < b:
                y = (r - a) / (b - a) + sgn * 1e-6
                if y > 0 and y < 1:
                    extra[m] = y
                    m += 1
    x = _sort(extra[:m])  # np.unique: sorted, repeated values once
    out = np.empty(x.size)
    out[0] = x[0]
    n = 1
    for i in range(1, x.size):
        if x[i] != out[n - 1]:
            out[n] = x[i]
            n += 1
    return out[:n].copy()


@nb.njit(**_JIT)
def interior_samples(sh, which, rev, base):
    """The samples of the interior check inside the phases of the TVP (5.14): s, ṡ² as planned, s̈ and the phase
    of each sample (0 ramp 1, 1 cruise, 2 ramp 2) with its ρ; which = (ramp1, cruise, ramp2) flags."""
    sd0, sdf, a1, a2, v, s_a, s_c = sh[I_SD0], sh[I_SDF], sh[I_A1], sh[I_A2], sh[I_V], sh[I_SA], sh[I_SC]
    u0, uf, x2 = sd0 ** 2, sdf ** 2, 1.0 - s_c
    V = v * v
    r1 = pred_rho(rev, base, 0.0, s_a) if which[0] and s_a > 0 else np.empty(0)
    rc = pred_rho(rev, base, s_a, s_c) if which[1] and s_c > s_a else np.empty(0)
    r2 = 1.0 - pred_rho(rev, base, s_c, 1.0) if which[2] and x2 > 0 else np.empty(0)  # ρ in (0, 1): 1 − ρ > 0
    n = r1.size + rc.size + r2.size
    s = np.empty(n)
    u = np.empty(n)
    sdd = np.empty(n)
    ph = np.empty(n, dtype=np.int64)
    rho = np.empty(n)
    k = 0
    for r in r1:
        s[k], u[k], sdd[k], ph[k], rho[k] = r * s_a, u0 + r * (V - u0), a1, 0, r
        k += 1
    for r in rc:
        s[k], u[k], sdd[k], ph[k], rho[k] = s_a + r * (s_c - s_a), V, 0.0, 1, r
        k += 1
    for r in r2:
        s[k], u[k], sdd[k], ph[k], rho[k] = 1.0 - r * x2, uf + r * (V - uf), a2, 2, r
        k += 1
    return s, u, sdd, ph, rho


@nb.njit(**_JIT)
def free_rows(m, b, d, e, u, sdd):
    """The free-boundary rows (5.27) at the interior samples: P = m s̈ + b ṡ², Q = d ṡ, R = e (scaled by λ², λ, 1)."""
    N, dof = m.shape
    P = np.empty((N, dof))
    Q = np.empty((N, dof))
    for n in range(N):
        un = max(u[n], 0.0)
        sd = np.sqrt(un)
        for i in range(dof):
            P[n, i] = m[n, i] * sdd[n] + b[n, i] * un
            Q[n, i] = d[n, i] * sd
    return P, Q, e


@nb.njit(**_JIT)
def fixed_rows(m, b, d, e, ph, rho, sh):
    """The fixed-boundary rows (5.23)/(5.24) at the interior samples, s_a and s_c kept: (A, B, C, α, β) of
    τ = A w² + B σ + C, σ = sqrt(α w² + β) — on ramp 1 s̈ = (w² − ṡ_0²)/(2 s_a), ṡ² = ṡ_0²(1 − ρ) + ρ w²; on
    ramp 2 s̈ = (ṡ_f² − w²)/(2(1 − s_c)), ṡ² = ṡ_f²(1 − ρ) + ρ w²; in the cruise ṡ = w, s̈ = 0."""
    N, dof = m.shape
    u0, uf, s_a, x2 = sh[I_SD0] ** 2, sh[I_SDF] ** 2, sh[I_SA], 1.0 - sh[I_SC]
    A = np.empty((N, dof))
    C = np.empty((N, dof))
    al = np.empty((N, dof))
    be = np.empty((N, dof))
    for n in range(N):
        r = rho[n]
        for i in range(dof):
            tm, tb, te = m[n, i], b[n, i], e[n, i]
            if ph[n] == 1:
                A[n, i], C[n, i], al[n, i], be[n, i] = tb, te, 1.0, 0.0
            elif ph[n] == 0:
                A[n, i] = tm / (2 * s_a) + tb * r
                C[n, i] = te - tm * u0 / (2 * s_a) + tb * u0 * (1 - r)
                al[n, i], be[n, i] = r, u0 * (1 - r)
            else:
                A[n, i] = -tm / (2 * x2) + tb * r
                C[n, i] = te + tm * uf / (2 * x2) + tb * uf * (1 - r)
                al[n, i], be[n, i] = r, uf * (1 - r)
    return A, d, C, al, be


# ----------------------------------------------------------------------------------------------- tuning
T_NONE, T_FIXED, T_FREE, T_ERROR = 0, 1, 2, 3


@nb.njit(**_JIT)
def _pack3(a, b, c):
    out = np.zeros(7)
    out[0], out[1], out[2] = a, b, c
    return out


@nb.njit(**_JIT)
def _torque(t, i, sd, sdd):
    """Joint i's torque (5.4)/(5.20), m s̈ + b ṡ² + d ṡ + e, from the dyn-table row t."""
    return t[F_M, i] * sdd + t[F_B, i] * (sd * sd) + t[F_D, i] * sd + t[F_E, i]


@nb.njit(**_JIT)
def _rows_over(P, Q, R, tau):
    """Whether a predicted interior row's torque ratio (5.20), |P + Q + R| / τ, exceeds 1 + 1e-12."""
    for n in range(P.shape[0]):
        for i in range(tau.size):
            if _over(abs(P[n, i] + Q[n, i] + R[n, i]), tau[i], 1e-12):
                return True
    return False


@nb.njit(**_JIT)
def _sw_sdd(r, cruise, a1, a2):
    """s̈ of switching row r of :func:`tune_rows`: (a1, 0, 0, a2) with a cruise (both sides of s_a and s_c), else
    (a1, a2)."""
    if cruise:
        return a1 if r == 0 else (a2 if r == 3 else 0.0)
    return a1 if r == 0 else a2


@nb.njit(**_JIT)
def tune_rows(sh, terms, tau, fP, fQ, fR, iA, iB, iC, ial, ibe):
    """The tuning of Section 5.2.2 at the switching points: the torque (5.20)/(5.21) τ = m s̈ + b ṡ² + d ṡ + e of
    every row (boundaries, both sides of s_a and s_c), and if a limit is exceeded the rescaling with fixed
    boundary speeds (5.22)–(5.24), γ = e* − m*ṡ_0²/(2(s* − s_0)) re-derived: the largest cruise speed w with
    s_a, s_c kept (:func:`largest_feasible_speed`), else free boundary speeds (5.25)–(5.27): ṡ → λṡ, s̈ → λ²s̈,
    the largest λ (:func:`largest_feasible`). terms (4, ≥ 4, dof): m, b, d, e (, ...) of dyn0, dA, dC, dyn1;
    sh (7,) = sd0, sdf, a1, a2, v, s_a, s_c; with ``interior`` the predicted rows inside the phases (free P, Q,
    R; fixed A, B, C, α, β) in the same two families. Returns (case, out shape (7,), λ)."""
    dof = tau.size
    interior = fP.shape[0] > 0  # predicted rows given (never empty when a predictor runs)
    sd0, sdf, a1, a2, v, s_a, s_c = sh[I_SD0], sh[I_SDF], sh[I_A1], sh[I_A2], sh[I_V], sh[I_SA], sh[I_SC]
    cruise = s_c > s_a
    u0, uf = sd0 ** 2, sdf ** 2
    nsw = 4 if cruise else 2
    nr = 2 + nsw
    # the rows: dyn0, dyn1, then the switching rows — table rows (0, 3, 1, 1, 2, 2) (the first 4 without a cruise),
    # s̈ of the switching rows (a1, 0, 0, a2) with a cruise, (a1, a2) without (_sw_sdd); constants, not arrays
    rid = (0, 3, 1, 1, 2, 2)
    over = False  # a torque ratio (5.20) above 1 + 1e-12 at a switching row or a predicted interior row
    for r in range(nsw):
        t = terms[rid[2 + r]]
        sdd_r = _sw_sdd(r, cruise, a1, a2)
        for i in range(dof):
            over = over or _over(abs(_torque(t, i, v, sdd_r)), tau[i], 1e-12)
    if interior and not over:
        over = _rows_over(fP, fQ, fR, tau)
    out = sh.copy()
    if not over:
        return T_NONE, out, 1.0
    x2 = 1.0 - s_c
    if s_a > 0 and x2 > 0:
        r1a, r1b, r2a, r2b = 1 / (2 * s_a), -u0 / (2 * s_a), -1 / (2 * x2), uf / (2 * x2)
        ni = iA.shape[0] if interior else 0  # the exact rows, then the predicted ones (one array each)
        P = np.empty((nr + ni, dof))
        Q = np.empty((nr + ni, dof))
        R = np.empty((nr + ni, dof))
        for r in range(nr):
            t = terms[rid[r]]
            isw = 0.0 if r < 2 else 1.0
            sdb = sd0 if r == 0 else (sdf if r == 1 else 0.0)
            # the coefficients of w² and 1 in s̈ of the row: rows dyn0, dyn1, then the switching rows (the first
            # ramp's at s_a, the cruise's 0, the last ramp's at s_c)
            first = r == 0 or r == 2
            last = r == 1 or (r == 5 if cruise else r == 3)
            a2r = r1a if first else (r2a if last else 0.0)
            a0r = r1b if first else (r2b if last else 0.0)
            for i in range(dof):
                M, Bv, Dv, E = t[F_M, i], t[F_B, i], t[F_D, i], t[F_E, i]
                P[r, i] = M * a2r + Bv * isw
                Q[r, i] = Dv * isw
                R[r, i] = M * a0r + E + (1 - isw) * (Bv * (sdb * sdb) + Dv * sdb)
        if not interior:
            w = largest_feasible(P, Q, R, tau, 1e-9 * v, v)
        else:
            alpha = np.empty((nr + ni, dof))
            beta = np.empty((nr + ni, dof))
            for r in range(nr):
                for i in range(dof):
                    alpha[r, i] = 0.0 if r < 2 else 1.0
                    beta[r, i] = 0.0
            for n in range(ni):
                for i in range(dof):
                    P[nr + n, i], Q[nr + n, i], R[nr + n, i] = iA[n, i], iB[n, i], iC[n, i]
                    alpha[nr + n, i], beta[nr + n, i] = ial[n, i], ibe[n, i]
            w = largest_feasible_speed(P, Q, R, alpha, beta, tau, 1e-9 * v, v)
        if w == w and w > 0:
            out[I_A1] = (w * w - u0) / (2 * s_a)
            out[I_A2] = (uf - w * w) / (2 * x2)
            out[I_V] = w
            return T_FIXED, out, 1.0
    nP = nr + (fP.shape[0] if interior else 0)
    P = np.empty((nP, dof))
    Q = np.empty((nP, dof))
    R = np.empty((nP, dof))
    for r in range(nr):
        t = terms[rid[r]]
        sd = sd0 if r == 0 else (sdf if r == 1 else v)
        sdd = a1 if r == 0 else (a2 if r == 1 else _sw_sdd(r - 2, cruise, a1, a2))
        for i in range(dof):
            P[r, i] = t[F_M, i] * sdd + t[F_B, i] * sd * sd
            Q[r, i] = t[F_D, i] * sd
            R[r, i] = t[F_E, i]
    if interior:
        for n in range(fP.shape[0]):
            for i in range(dof):
                P[nr + n, i], Q[nr + n, i], R[nr + n, i] = fP[n, i], fQ[n, i], fR[n, i]
    lam = largest_feasible(P, Q, R, tau, 1e-9, 1.0)
    if not (lam == lam) or lam <= 1e-9:
        return T_ERROR, out, lam
    l2 = lam ** 2
    out[I_SD0], out[I_SDF], out[I_A1], out[I_A2], out[I_V] = sd0 * lam, sdf * lam, a1 * l2, a2 * l2, v * lam
    return T_FREE, out, lam


@nb.njit(**_JIT)
def tune(step, sh, tab, tau, sv, use, fric, base, sgrid):
    """The tuning on the dyn table tab (4, 6, dof) of 0, s_a, s_c, 1 (one compiled function for both steps,
    so that the predictor and the solves are compiled once).

    step 0: the tuning (5.20)–(5.27) of :func:`tune_rows` — with a predictor on the rows ``use`` (empty: none) the predicted interior rows of
    every phase are constrained too; if no rescaling meets them, the exact rows alone decide. Also the
    screen of the interior gravity check (tvp._check_interior_static) with the same predictor on sgrid (False without one).
    Returns (case, shape (7,), λ, static).

    step 1: step 1 of the sequential tuning (:mod:`._driver`, stage ST_TUNE_A) — the torque at s_a (row 1) with the first ramp and the
    following phase, and inside the first ramp predicted from the DTs at 0, s_a, 1 (use = [0, 1, 3], empty
    without the interior check); if a limit is exceeded, the fixed-boundary rescaling with s_a pinned,
    else the free-boundary one on [0, s_a]. Returns (case, (w, ṡ_0, a_1, 0, ...), λ, False); case T_ERROR
    when no scale exists."""
    dof = tau.size
    e2 = np.empty((0, dof))
    if step == 1:
        sd0, sdf, a1, a2, v, s_a, s_c = sh[I_SD0], sh[I_SDF], sh[I_A1], sh[I_A2], sh[I_V], sh[I_SA], sh[I_SC]
        u0 = sd0 ** 2
        cruise0 = s_c > s_a
        dA, d0 = tab[1], tab[0]
        over = False  # a torque ratio (5.20) above 1 + 1e-12 at the two rows at s_a (or inside the first ramp)
        for r in range(2):
            sdd_r = a1 if r == 0 else (0.0 if cruise0 else a2)
            for i in range(dof):
                over = over or _over(abs(_torque(dA, i, v, sdd_r)), tau[i], 1e-12)
        have_int = False
        fP, fQ, fR = e2, e2, e2
        m = b = d = e = e2
        ph = np.empty(0, dtype=np.int64)
        rho = np.empty(0)
        if use.size:
            x, vall, invl = pred_nodes(sv, tab, use)
            rev = pred_reversals(x, vall, invl, dof, 0.0, s_a)
            which = np.zeros(3, dtype=np.bool_)
            which[0] = True
            s, u, sdd, ph, rho = interior_samples(sh, which, rev, base)
            if s.size:
                have_int = True
                m, b, d, e = pred_at(x, vall, invl, fric, s)
                fP, fQ, fR = free_rows(m, b, d, e, u, sdd)
                over = over or _rows_over(fP, fQ, fR, tau)
        if not over:
            return T_NONE, _pack3(v, sd0, a1), 1.0, False
        if s_a > 0:
            A2, A0 = 1 / (2 * s_a), -u0 / (2 * s_a)
            ni = m.shape[0] if have_int else 0  # the 3 exact rows, then the predicted ones (one array each)
            P = np.empty((3 + ni, dof))
            Q = np.empty((3 + ni, dof))
            R = np.empty((3 + ni, dof))
            for i in range(dof):
                c = d0[F_B, i] * sd0 ** 2 + d0[F_D, i] * sd0 + d0[F_E, i]
                P[0, i], Q[0, i], R[0, i] = d0[F_M, i] * A2, 0.0, d0[F_M, i] * A0 + c
                P[1, i], Q[1, i], R[1, i] = dA[F_M, i] * A2 + dA[F_B, i], dA[F_D, i], dA[F_M, i] * A0 + dA[F_E, i]
                P[2, i], Q[2, i], R[2, i] = dA[F_M, i] * 0.0 + dA[F_B, i], dA[F_D, i], dA[F_M, i] * 0.0 + dA[F_E, i]
            ww = np.nan
            if have_int:
                iA, iB, iC, ial, ibe = fixed_rows(m, b, d, e, ph, rho, sh)
                al = np.empty((3 + ni, dof))
                be = np.empty((3 + ni, dof))
                for i in range(dof):
                    al[0, i], al[1, i], al[2, i] = 0.0, 1.0, 1.0
                    be[0, i], be[1, i], be[2, i] = 0.0, 0.0, 0.0
                for n in range(ni):
                    for i in range(dof):
                        P[3 + n, i], Q[3 + n, i], R[3 + n, i] = iA[n, i], iB[n, i], iC[n, i]
                        al[3 + n, i], be[3 + n, i] = ial[n, i], ibe[n, i]
                ww = largest_feasible_speed(P, Q, R, al, be, tau, 1e-9 * v, v)
            if not (ww == ww):
                if ni:  # the exact rows alone
                    P, Q, R = _head3(P), _head3(Q), _head3(R)
                ww = largest_feasible(P, Q, R, tau, 1e-9 * v, v)
            if ww == ww and ww > 0:
                return T_FIXED, _pack3(ww, sd0, (ww * ww - u0) / (2 * s_a)), 1.0, False
        ni = fP.shape[0] if have_int else 0  # the 3 exact rows, then the predicted ones (one array each)
        P = np.empty((3 + ni, dof))
        Q = np.empty((3 + ni, dof))
        R = np.empty((3 + ni, dof))
        for r in range(3):
            t = d0 if r == 0 else dA
            sd = sd0 if r == 0 else v
            sdd_r = 0.0 if r == 2 else a1
            for i in range(dof):
                P[r, i] = t[F_M, i] * sdd_r + t[F_B, i] * sd * sd
                Q[r, i] = t[F_D, i] * sd
                R[r, i] = t[F_E, i]
        for n in range(ni):
            for i in range(dof):
                P[3 + n, i], Q[3 + n, i], R[3 + n, i] = fP[n, i], fQ[n, i], fR[n, i]
        lam = np.nan
        if have_int:
            lam = largest_feasible(P, Q, R, tau, 1e-9, 1.0)
        if not (lam == lam) or lam <= 1e-9:
            if ni:  # the exact rows alone
                P, Q, R = _head3(P), _head3(Q), _head3(R)
            lam = largest_feasible(P, Q, R, tau, 1e-9, 1.0)
        if not (lam == lam) or lam <= 1e-9:
            return T_ERROR, _pack3(v, sd0, a1), lam, False
        return T_FREE, _pack3(v * lam, sd0 * lam, a1 * lam * lam), lam, False


    static = False
    if use.size:
        x, vall, invl = pred_nodes(sv, tab, use)
        static = pred_static(x, vall, invl, fric, sgrid, tau)
        rev = pred_reversals(x, vall, invl, dof, 0.0, 1.0)
        which = np.ones(3, dtype=np.bool_)
        s, u, sdd, ph, rho = interior_samples(sh, which, rev, base)
        if s.size:
            m, b, d, e = pred_at(x, vall, invl, fric, s)
            fP, fQ, fR = free_rows(m, b, d, e, u, sdd)
            iA, iB, iC, ial, ibe = fixed_rows(m, b, d, e, ph, rho, sh)
            case, out, lam = tune_rows(sh, tab, tau, fP, fQ, fR, iA, iB, iC, ial, ibe)
            if case != T_ERROR:
                return case, out, lam, static
    case, out, lam = tune_rows(sh, tab, tau, e2, e2, e2, e2, e2, e2, e2, e2)
    return case, out, lam, static


@nb.njit(**_JIT)
def state_feasible(m, b, d, e, g, tau, at_rest):
    """The pass condition of dynamics.check_state_feasible (which raises its message otherwise): at rest
    |G_i| ≤ τ_i, and (5.8) at ṡ = 0 bounded on both sides and non-empty."""
    if at_rest:
        for i in range(tau.size):
            if abs(g[i]) > tau[i]:
                return False
    lo, hi = bounds(m, b, d, e, tau, 0.0 * tau[0])
    if lo == -np.inf or hi == np.inf:
        return False
    return not lo > hi


@nb.njit(**_JIT)
def predicted_tune(shv, bterms, tau):
    """The simultaneous tuning (5.20)–(5.27) of the shape ``shv`` (7,) with predicted dynamics (no DT): m, b, d, e
    at the switching points interpolated linearly between the boundary DTs ``bterms``, no interior rows.
    Returns (case, tuned shape (7,)) of :func:`tune_rows`."""
    dof = tau.size
    e2 = np.empty((0, dof))
    terms = np.empty((4, 4, dof))
    for f in range(4):
        for i in range(dof):
            terms[0, f, i] = bterms[0, f, i]
            terms[3, f, i] = bterms[1, f, i]
    for r in range(1, 3):
        x = shv[I_SA] if r == 1 else shv[I_SC]
        w0, w1 = 1.0 - x, x
        for f in range(4):
            for i in range(dof):
                terms[r, f, i] = w0 * bterms[0, f, i] + w1 * bterms[1, f, i]
    case, out, _ = tune_rows(shv, terms, tau, e2, e2, e2, e2, e2, e2, e2, e2)
    return case, out


@nb.njit(**_JIT)
def phase_times(shv):
    """(t_a, t_c, t_f) [s] of the TVP ``shv`` (7,): each phase's length over its mean speed, (sd0 + v)/2 on the
    first ramp, v on the cruise, (v + sdf)/2 on the last ramp ((5.14) integrated; a phase of zero length takes
    no time). t_f is inf (or nan) where a phase of positive length has zero mean speed or a non-finite time."""
    s_a, s_c, v = shv[I_SA], shv[I_SC], shv[I_V]
    t = np.zeros(3)
    for leg in range(3):
        if leg == 0:
            length, speed = s_a, 0.5 * (shv[I_SD0] + v)
        elif leg == 1:
            length, speed = s_c - s_a, v
        else:
            length, speed = 1.0 - s_c, 0.5 * (v + shv[I_SDF])
        if length <= 0.0:
            continue
        t[leg] = length / speed if speed > 0.0 else np.inf
    t_a = t[0]
    t_c = t_a + t[1]
    return t_a, t_c, t_c + t[2]


@nb.njit(**_JIT)
def predicted_duration(shv, bterms, tau):
    """t_f [s] of the shape ``shv`` after :func:`predicted_tune` (:func:`phase_times`); inf where the tuning finds
    no scale (5.27) or the tuned plan is degenerate (a phase of positive length at zero mean speed, or a
    non-finite time)."""
    case, o = predicted_tune(shv, bterms, tau)
    if case == T_ERROR:
        return np.inf
    tf = phase_times(o)[2]
    return tf if np.isfinite(tf) else np.inf


@nb.njit(**_JIT)
def back_off_durations(sd0, sdf, factors, bterms, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern):
    """The candidates of the back-off from rest (step 3 of :func:`._lower.lower`) in one call: for k = 1 and each k of
    ``factors``, :func:`predicted_duration` of the shape (:func:`shape`, the same further arguments) at
    (k sd0, k sdf); inf where there is no shape. Returns (1 + factors.size,): k = 1 first."""
    n = factors.size
    res = np.empty(n + 1)
    shv = np.empty(7)
    for j in range(n + 1):
        k = 1.0 if j == 0 else factors[j - 1]
        x0, xf = (sd0, sdf) if j == 0 else (k * sd0, k * sdf)
        st, _, _, _, out = shape(x0, xf, bterms, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern)
        if st != SH_OK:
            res[j] = np.inf
            continue
        shv[0], shv[1], shv[2], shv[3], shv[4], shv[5], shv[6] = x0, xf, out[0], out[1], out[2], out[3], out[4]
        res[j] = predicted_duration(shv, bterms, tau)
    return res


@nb.njit(**_JIT)
def predict_caps(sd0, sdf, shv, bterms, tau, xs, k2, k2s, nsl, knots, coef, crit, bern, sd_max):
    """``predict_ramps`` of plan_segment (beyond the seed): cap the ramp accelerations by (5.8) with m, b, d, e
    interpolated linearly between the boundary DTs at the predicted switching points, and keep the capped
    shape if its tuned duration, predicted the same way (tune_rows on the interpolated terms), is shorter.
    Returns (code, out, caps (3,): first, last ramp cap (nan = none), sd_max); code 0: keep the initial
    shape, 1: the capped shape ``out`` (6,) as shape's; 3: the predicted tuning has no scale (5.27);
    4: a predicted tuned plan is degenerate (zero speed over a finite distance), ``out`` (7,) its shape."""
    out = np.zeros(6)
    caps = np.full(3, np.nan)
    caps[2] = sd_max
    a1, a2, v, s_a, s_c = shv[I_A1], shv[I_A2], shv[I_V], shv[I_SA], shv[I_SC]
    if s_a > 0 and a1 > 0:
        lo, hi = interp_bounds(bterms, s_a, v, tau)
        if 0 < hi < a1 * (1 - 1e-9):
            caps[0] = hi
    if s_c < 1 and a2 < 0:
        lo, hi = interp_bounds(bterms, s_c, v, tau)
        if a2 * (1 - 1e-9) < lo < 0:
            caps[1] = lo
    if not (caps[0] == caps[0]) and not (caps[1] == caps[1]):
        return 0, out, caps  # alt is sh: not better
    st, side, reason, kb, new = shape(sd0, sdf, bterms, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern)
    failed = st != SH_OK  # no capped shape: the initial one, whose predicted tuning must still exist
    alt = shv.copy()
    if not failed:
        alt[0], alt[1], alt[2], alt[3], alt[4], alt[5], alt[6] = sd0, sdf, new[0], new[1], new[2], new[3], new[4]
    ca, o1 = predicted_tune(alt, bterms, tau)  # the predicted tuning of both shapes
    cs, o2 = predicted_tune(shv, bterms, tau)
    if ca == T_ERROR or cs == T_ERROR:
        return 3, out, caps
    tf = np.empty(2)
    for r in range(2):  # t_f of both tuned shapes (phase_times' sum, written as 2x/(sd0 + v): kept, the recorded
        # plans depend on this comparison's rounding)
        o = o1 if r == 0 else o2
        sd0_, sdf_, v_, xa_, xc_ = o[0], o[1], o[4], o[5], o[6]
        t_a = 0.0 if xa_ <= 0 else 2 * xa_ / (sd0_ + v_)
        t_cr = 0.0 if xc_ <= xa_ else (xc_ - xa_) / v_
        t_d = 0.0 if xc_ >= 1.0 else 2 * (1.0 - xc_) / (v_ + sdf_)
        tf[r] = t_a + t_cr + t_d
        if not np.isfinite(tf[r]):
            return 4, o.copy(), caps
    ta, ts = tf[0], tf[1]
    if not failed and ta < ts:
        return 1, new, caps
    return 0, out, caps


@nb.njit(**_JIT)
def last_ramp(w, shv, bterms, tau, cap1, knots, coef, crit, bern):
    """Step 2 of the sequential tuning (:mod:`._driver`) after a rescaling at s_a: the last ramp from the cruise speed w with
    the end's extreme acceleration (5.8). Returns (code, s_c, a_2); code 1: placed, 2: not admissible
    (the simultaneous tuning follows): x_c outside [s_a, 1], the cruise above the KLC, the ramp crossing it,
    or w = 0 with x_c > s_a (a plan through rest at s_a keeps its last ramp from s_a)."""
    sdf, s_a = shv[I_SDF], shv[I_SA]
    uf = sdf ** 2
    afmin, afmax = boundary_bounds(bterms, 1 + 0 * shv.size, tau, sdf, cap1)
    W = w * w
    if W > uf * (1 + 1e-12) and afmin < 0:
        a2 = afmin
    elif W < uf * (1 - 1e-12) and afmax > 0:
        a2 = afmax
    elif abs(W - uf) <= 1e-12 * (uf + W):
        a2 = 0.0
    else:
        return 2, np.nan, np.nan
    xc = 1.0 if a2 == 0.0 else 1.0 - (uf - W) / (2 * a2)
    ok = s_a <= xc <= 1.0
    if ok and xc > s_a and w <= 0.0:
        # step 1 left a plan through rest at s_a (w = 0): a last ramp from rest placed after s_a would leave a
        # cruise at ṡ = 0 over [s_a, x_c] (never traversed; also x_c − s_a ~ 1e-12 by rounding) — not a TVP
        ok = False
    if ok and xc > s_a:
        vmin, _ = klc_min_on(knots, coef, crit, s_a, xc)
        ok = w <= vmin * (1 + 1e-12)
    if ok and xc < 1.0:
        tol = 1e-12 * (1.0 + uf) + 1e-12
        r, _ = ramp_excess(knots, coef, bern, xc, 1.0, uf - 2 * a2 * (1.0 - xc), 2 * a2, tol)
        ok = r <= tol
    if ok:
        return 1, xc, a2
    return 2, np.nan, np.nan


@nb.njit(**_JIT)
def checkpoints(tab, sd0, sdf, a1, a2, v, s_a, s_c):
    """The plan's checkpoints — boundaries and switching points, one row per adjoining acceleration — and their
    torque (5.4)/(5.20) from the dyn table, as one (K, 3 + dof) array: s, ṡ, s̈, torque."""
    cruise = s_c > s_a
    n = 6 if cruise else 4
    dof = tab.shape[2]
    out = np.empty((n, 3 + dof))
    # rows (s, ṡ, s̈, dyn-table row): 0; s_a of the first ramp; (with a cruise: s_a and s_c of the cruise; s_c of the
    # last ramp); without one s_a of the last ramp; 1 — written into out directly (no arrays per row field)
    for k in range(n):
        if k == 0:
            c_s, sd, sdd, r = 0.0, sd0, a1, 0
        elif k == n - 1:
            c_s, sd, sdd, r = 1.0, sdf, a2, 3
        elif k == 1:
            c_s, sd, sdd, r = s_a, v, a1, 1
        elif not cruise:
            c_s, sd, sdd, r = s_a, v, a2, 1
        elif k == 2:
            c_s, sd, sdd, r = s_a, v, 0.0, 1
        elif k == 3:
            c_s, sd, sdd, r = s_c, v, 0.0, 2
        else:
            c_s, sd, sdd, r = s_c, v, a2, 2
        t = tab[r]
        out[k, 0], out[k, 1], out[k, 2] = c_s, sd, sdd
        for i in range(dof):
            out[k, 3 + i] = _torque(t, i, sd, sdd)
    return out
