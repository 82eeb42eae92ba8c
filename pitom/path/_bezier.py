"""Compiled (numba) construction of :class:`pitom.path.curves.BezierCurve`: its checks and arc-length table in one call,
its tightest bend in another (issue 11: an online corner's Bézier transition — the connecting segment f_c of Section
5.3, which needs only (5.30) at its ends — must cost less to build than to plan).

Both kernels evaluate the hodographs point by point in Bernstein form,

    B'(u) = Σₖ C(n−1, k) uᵏ (1 − u)ⁿ⁻¹⁻ᵏ Dₖ,  Dₖ = n (Pₖ₊₁ − Pₖ),   B''(u) likewise with Eₖ = (n − 1)(Dₖ₊₁ − Dₖ),

with the powers as products, where the numpy route (:func:`pitom.path.joint.bernstein` @ the hodograph) takes them
from ``pow`` and sums the products in OpenBLAS's order: the values agree to rounding, not bit for bit (see
:func:`table` and :func:`bend` for the bounds, tests/path/test_bezier_kernels.py for the measured differences).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ._compiled import _JIT

#: codes of :func:`table`: the checks of BezierCurve's constructor, in its order (after its finiteness test of the
#: control points, made by the caller)
TABLE_OK, TABLE_OVERFLOW, TABLE_ZERO_TANGENT = 0, 1, 2


@nb.njit(**_JIT)
def _hodographs(ctrl):
    """(n, D (n, 3), E (max(n − 1, 0), 3)): the degree and the control points of B' and B'' (numpy's n·Δ, (n − 1)·Δ)."""
    n = ctrl.shape[0] - 1
    D = np.empty((n, 3))
    for k in range(n):
        for c in range(3):
            D[k, c] = n * (ctrl[k + 1, c] - ctrl[k, c])
    E = np.empty((max(n - 1, 0), 3))
    for k in range(n - 1):
        for c in range(3):
            E[k, c] = (n - 1) * (D[k + 1, c] - D[k, c])
    return n, D, E


@nb.njit(**_JIT)
def _bern(P, u):
    """Σₖ C(m, k) uᵏ (1 − u)ᵐ⁻ᵏ P[k] (x, y, z) for the m + 1 points P (m + 1, 3), (0, 0, 0) for none: the products
    C(m, k)·uᵏ·(1 − u)ᵐ⁻ᵏ (powers as running products) summed from k = 0 on; written out for m ≤ 2 (the hodographs of
    quadratics and cubics: (1 − u)², 2u(1 − u), u² — the same products in the same order)."""
    m = P.shape[0] - 1
    v = 1.0 - u
    if m == 2:
        b0, b1, b2 = v * v, 2.0 * u * v, u * u
        return (b0 * P[0, 0] + b1 * P[1, 0] + b2 * P[2, 0], b0 * P[0, 1] + b1 * P[1, 1] + b2 * P[2, 1],
                b0 * P[0, 2] + b1 * P[1, 2] + b2 * P[2, 2])
    if m == 1:
        return v * P[0, 0] + u * P[1, 0], v * P[0, 1] + u * P[1, 1], v * P[0, 2] + u * P[1, 2]
    if m == 0:
        return P[0, 0], P[0, 1], P[0, 2]
    x = y = z = 0.0
    c = 1.0
    for k in range(m + 1):
        b = c
        for _ in range(k):
            b *= u
        w = 1.0
        for _ in range(m - k):
            w *= v
        b *= w
        x += b * P[k, 0]
        y += b * P[k, 1]
        z += b * P[k, 2]
        c = c * (m - k) / (k + 1)  # C(m, k + 1), exact (integers)
    return x, y, z


@nb.njit(**_JIT)
def table(ctrl, u_tab, gl_x, gl_w, n_check):
    """BezierCurve's constructor after its finiteness test of ``ctrl`` (k ≥ 2, 3), one call: (code, L_tab (M + 1,)).

    The checks on ``n_check`` points u = i / (n_check − 1) (numpy's linspace(0, 1, n_check)), in the constructor's
    order: ``TABLE_OVERFLOW`` where |B'| or B'' is not finite at a point or the control points' extent
    max |Pₖ − P₀| is not (overflow), ``TABLE_ZERO_TANGENT`` where that extent is 0 or min |B'| < 1e-9 × it (a cusp,
    coincident control points); L_tab is then not computed (zeros).

    L_tab[j] = Σ_{i<j} ½ (b − a) Σ_g w_g |B'(½ (b − a) x_g + ½ (a + b))| over the pieces [a, b] = [u_tab[i], u_tab[i + 1]]
    (Gauss–Legendre nodes x_g, weights w_g), summed piece by piece as numpy's cumsum.

    Agreement with the numpy route (main 5257d70: ``bernstein`` @ D per piece, ``@`` W, cumsum), from the rounding of
    both: a component of B'(u) carries ≤ (2m + 3) ε Σₖ bₖ |Dₖ| in either route (m = n − 1; the basis products bₖ ≥ 0
    to (m + 2) ε, the sum of m + 1 products), so |B'| differs by ≤ 2 ((2m + 3) S + 2 |B'|) ε with S = Σₖ bₖ |Dₖ| ≥ |B'|;
    a piece, a weighted sum of 10 positive terms times ½ (b − a), by ≤ ((4m + 10) cond + 22) ε of itself (cond ≥ 1 the
    largest S / |B'| over the nodes: the evaluation's condition number, 1–3 away from a near cusp); the running sums
    round by ≤ ε/2 of the partial sum per addition in each route. Together
    |ΔL_tab[j]| ≤ (j + 22 + (4m + 10) cond) ε L_tab[j] — for a cubic with cond = 1 at j = M = 64: 104 ε ≈ 2.3e-14 of L
    (tests/path/test_bezier_kernels.py asserts it; the measured differences are a few ε)."""
    M = u_tab.shape[0] - 1
    L_tab = np.zeros(M + 1)
    n, D, E = _hodographs(ctrl)
    scale = 0.0
    for k in range(ctrl.shape[0]):
        for c in range(3):
            a = abs(ctrl[k, c] - ctrl[0, c])
            if not a <= scale:  # (the largest, inf included; the entries are finite: no NaN)
                scale = a
    ok = math.isfinite(scale)
    sp_min = math.inf
    step = 1.0 / (n_check - 1)
    for i in range(n_check):
        u = i * step + 0.0 if i < n_check - 1 else 1.0  # (numpy's linspace: arange · step + start, the last = stop)
        x, y, z = _bern(D, u)
        e0, e1, e2 = _bern(E, u)
        sp = math.sqrt(x * x + y * y + z * z)
        if not (math.isfinite(sp) and math.isfinite(e0) and math.isfinite(e1) and math.isfinite(e2)):
            ok = False
        if sp < sp_min:
            sp_min = sp
    if not ok:
        return TABLE_OVERFLOW, L_tab
    if scale == 0.0 or sp_min < 1e-9 * max(scale, 1e-300):
        return TABLE_ZERO_TANGENT, L_tab
    acc = 0.0
    for j in range(M):
        a, b = u_tab[j], u_tab[j + 1]
        half, mid = 0.5 * (b - a), 0.5 * (a + b)
        t = 0.0
        for g in range(gl_x.shape[0]):
            x, y, z = _bern(D, half * gl_x[g] + mid)
            t += math.sqrt(x * x + y * y + z * z) * gl_w[g]
        acc = acc + half * t
        L_tab[j + 1] = acc
    return TABLE_OK, L_tab


@nb.njit(**_JIT)
def _grid_round(D, E, lo, hi, N, u, sp, k, d):
    """One round of :func:`bend` on the N points of numpy's linspace(lo, hi, N): u, |B'| (sp), B' (d, (N, 3)) and the
    points' values k (κ, raised to the mean curvature of an interval beside the point where that counts); returns the
    index of the largest value (the first)."""
    step = (hi - lo) / (N - 1)
    for i in range(N):
        u[i] = i * step + lo if i < N - 1 else hi
        x, y, z = _bern(D, u[i])
        e0, e1, e2 = _bern(E, u[i])
        d[i, 0], d[i, 1], d[i, 2] = x, y, z
        s = math.sqrt(x * x + y * y + z * z)
        sp[i] = s
        c0, c1, c2 = y * e2 - z * e1, z * e0 - x * e2, x * e1 - y * e0  # B' × B''
        num, s3 = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2), s * s * s  # (numpy's sp ** 3 is pow: ≤ 1 ulp apart)
        if s3 != 0.0:
            kk = num / s3
        else:  # (numpy's x / 0: inf, or NaN for 0 / 0)
            kk = math.inf if num > 0.0 else math.nan
        k[i] = math.inf if math.isnan(kk) else kk  # (κ undefined, a zero tangent: counted as infinite)
    # an interval whose mean curvature θ / ΔL exceeds twice its ends' κ counts with that mean at both its ends: it holds
    # a peak the points do not resolve (a near cusp turns its tangent by ≈ 180°); only there, so a resolved bend is
    # decided by κ alone (the mean's rounding, ~1e-9 relative, would move s on a flat peak)
    prev = 0.0  # the mean of the interval left of point i where it counts, else 0
    best, kbest = 0, -1.0
    for i in range(N):
        right = 0.0
        if i < N - 1:
            dl = 0.5 * (u[i + 1] - u[i]) * (sp[i] + sp[i + 1])  # ΔL by the trapezoid rule on |B'|
            ends = 2.0 * max(k[i], k[i + 1])
            # θ ≤ π < 4 (atan2 of a non-negative y), so θ / ΔL ≤ 4 / ΔL (division rounds monotonically): where 4 / ΔL
            # does not exceed twice the ends' κ the mean does not either, and θ is not needed
            if dl == 0.0 or 4.0 / dl > ends:
                ax, ay, az, bx, by, bz = d[i, 0], d[i, 1], d[i, 2], d[i + 1, 0], d[i + 1, 1], d[i + 1, 2]
                x, y, z = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
                sn, cn = math.sqrt(x * x + y * y + z * z), ax * bx + ay * by + az * bz
                # θ = atan2(sn, cn) ≤ tan θ = sn / cn for cn > 0: where sn / cn ≤ (1 − 1e-12) · ends · ΔL, the mean
                # θ / ΔL is not above ends — the margin ≫ the few ulps of atan2, the two divisions and the products —
                # so the interval does not count and θ is not needed: the same values as with it (task bez2: the atan2
                # of every interval was most of a round's time; tests/path/test_bezier_law_bez2.py)
                lim = ends * dl  # (≥ 1e-300: a normal float, whose rounding is relative)
                if cn > 0.0 and lim >= 1e-300 and sn / cn <= (1.0 - 1e-12) * lim:
                    v = max(k[i], prev)
                    k[i] = v
                    prev = 0.0
                    if v > kbest:
                        best, kbest = i, v
                    continue
                theta = math.atan2(sn, cn)
                if dl != 0.0:
                    mean = theta / dl
                else:  # (numpy's x / 0)
                    mean = math.inf if theta > 0.0 else math.nan
                if mean > ends:  # (NaN: an interval of no length, not counted)
                    right = mean
        v = max(k[i], max(prev, right))
        k[i] = v
        prev = right
        if v > kbest:
            best, kbest = i, v
    return best


@nb.njit(**_JIT)
def bend(ctrl, u_tab, L_tab, gl_x, gl_w):
    """BezierCurve.tightest_bend's (κ_max, u, s) of the curve ``ctrl`` (k ≥ 2, 3) with its arc-length table (u_tab,
    L_tab): three rounds on 401, 201 and 201 points of u, each on numpy's linspace of the two intervals around the
    previous round's largest value, the values of a round κ(u) = |B' × B''| / |B'|³ (∞ where undefined: a zero
    tangent) raised to the mean curvature θ / ΔL of an interval beside the point where that mean exceeds twice the
    interval's ends' κ (θ the angle between B' at its ends, ΔL by the trapezoid rule on |B'|); s = L(u) / L at the
    last round's largest, L(u) from the table and 10-point Gauss–Legendre on the last piece (BezierCurve.arc_length).

    The numpy route's values differ by the hodographs' rounding (:func:`table`) and the dot products' order; where two
    points of a round hold equal values to within that rounding (a flat peak between them) the two routes may take
    different ones: κ_max then differs by at most κ's variation over one point of the last round (2.5e-7 in u), s by
    at most that step's arc length / L."""
    n, D, E = _hodographs(ctrl)
    u = np.empty(401)
    sp = np.empty(401)
    k = np.empty(401)
    d = np.empty((401, 3))
    lo, hi, N = 0.0, 1.0, 401
    kmax, u_at = 0.0, 0.0
    for _ in range(3):
        i = _grid_round(D, E, lo, hi, N, u, sp, k, d)
        kmax, u_at = k[i], u[i]
        lo, hi = u[max(i - 1, 0)], u[min(i + 1, N - 1)]
        N = 201
    # s = L(u_at) / L (arc_length: the table and Gauss–Legendre on the last piece)
    M = u_tab.shape[0] - 1
    j = min(max(int(math.floor(u_at * M)), 0), M - 1)
    a = u_tab[j]
    half = 0.5 * (u_at - a)
    t = 0.0
    for g in range(gl_x.shape[0]):
        x, y, z = _bern(D, half * (gl_x[g] + 1.0) + a)
        t += math.sqrt(x * x + y * y + z * z) * gl_w[g]
    return kmax, u_at, (L_tab[j] + half * t) / L_tab[M]
