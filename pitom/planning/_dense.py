"""Compiled kernels of the dense guarantee of the default planner mode (:class:`pitom.planning.PlannerMode`).

The thesis' planner (5.2) bounds the torque at the boundaries and switching points only; the default mode
then samples the planned TVP densely, computes the dynamic terms (5.4) there with the compiled chain, and
rescales the TVP within the two families of 5.2.2 — switching configurations s_a, s_c fixed and the cruise
speed w lowered (fixed boundary speeds, the ramps of (5.23)), or every speed scaled by λ (5.25) — to the
largest parameter at which every sampled torque is within its limit and the joint speed (5.5) is within its
limit everywhere on the samples' intervals. Both families keep ṡ ≤ the thesis plan pointwise, so the
KLC contract still holds.

Samples: per phase uniform in *time* (on a ramp ṡ is linear in t; sampling in s misses the √s growth of
the viscous term d ṡ after a start from rest, which put the old ``verify=True`` at 1.00537 × on a puma560
line); both sides of a joint reversal (f'_i = 0: the Coulomb torque r f_c(sign f'_i) of (5.4) jumps);
between samples the joint speed |f'_i(s)| ṡ(s) is bounded with the cubic Hermite of f'_i through the
sampled f', f'' (exact for joint lines and quadratic Béziers) at sub-samples, refined by Newton's method at
the largest, plus the Hermite's error estimated from the jump of its third derivative between intervals.
The torque between samples is estimated from the second differences of the sampled torque ratios; the
caller refines the samples while that estimate exceeds its bound.

Shape arrays ``sh`` are (sd0, sdf, a1, a2, v, s_a, s_c): boundary speeds, ramp accelerations, cruise speed
and switching points of the TVP [1/s, 1/s², 1/s, -].
"""

from __future__ import annotations

import hashlib
import math

import numba as nb
import numpy as np

from ..path import _compiled as _pathc
from ..robot import _kernels
from . import _core

# The shape-vector offsets, as pitom.planning._core defines them. Held here, not imported: numba freezes a
# global into the machine code and keys this file's on-disk cache by this file alone, so offsets imported
# from _core would stay stale in the cached kernels after an edit of _core.py (review 3). Kept equal to
# _core's by tests/planning/test_review3_dense_cache.py.
I_SD0, I_SDF, I_A1, I_A2, I_V, I_SA, I_SC = range(7)

_JIT = dict(cache=True, error_model="numpy")
MIN_INTERVALS = 4  # sample intervals per phase at least (the first round's; tvp._guarantee's fallback doubles it)


@nb.njit(**_JIT)
def positions(sh, k, nmin):
    """Sample positions of the TVP ``sh``: about k intervals over the whole motion, uniform in time on each
    phase (ends included), shared among the phases in proportion to their durations, at least nmin per phase
    (:data:`MIN_INTERVALS` = 4 by default: with 2, one triple of rows, the second-difference estimate of
    :func:`measure` missed a phase's interior peak; issue 13 sweep).

    Returns (pos (P,) sorted unique s, rpos (R,) row → index in pos, rph (R,) row → phase 0/1/2). A
    switching point is one position and a row of each adjoining phase."""
    sd0, sdf, a1, a2, v, s_a, s_c = sh[I_SD0], sh[I_SDF], sh[I_A1], sh[I_A2], sh[I_V], sh[I_SA], sh[I_SC]
    t1 = 2.0 * s_a / (sd0 + v) if s_a > 0.0 else 0.0
    t2 = (s_c - s_a) / v if s_c > s_a else 0.0
    t3 = 2.0 * (1.0 - s_c) / (v + sdf) if s_c < 1.0 else 0.0
    T = t1 + t2 + t3
    n1 = max(nmin, int(math.ceil(k * t1 / T))) if t1 > 0.0 else 0
    n2 = max(nmin, int(math.ceil(k * t2 / T))) if t2 > 0.0 else 0
    n3 = max(nmin, int(math.ceil(k * t3 / T))) if t3 > 0.0 else 0
    cap = n1 + n2 + n3 + 1
    pos = np.empty(cap)
    rpos = np.empty(cap + 3, np.int64)
    rph = np.empty(cap + 3, np.int64)
    r = 0
    pos[0] = 0.0
    n = 1
    if n1 > 0:  # first ramp: s = sd0 t + a1 t²/2, t uniform in [0, t_a]
        rpos[r], rph[r] = 0, 0
        r += 1
        for j in range(1, n1 + 1):
            t = t1 * j / n1
            s = min(max(sd0 * t + 0.5 * a1 * t * t, pos[n - 1]), s_a) if j < n1 else s_a
            pos[n] = s
            rpos[r], rph[r] = n, 0
            n += 1
            r += 1
    if n2 > 0:  # cruise: uniform in s (= in t)
        rpos[r], rph[r] = n - 1, 1
        r += 1
        for j in range(1, n2 + 1):
            s = s_a + (s_c - s_a) * j / n2 if j < n2 else s_c
            pos[n] = s
            rpos[r], rph[r] = n, 1
            n += 1
            r += 1
    if n3 > 0:  # last ramp: s = s_c + v τ + a2 τ²/2, τ uniform in [0, t_f − t_c]
        rpos[r], rph[r] = n - 1, 2
        r += 1
        for j in range(1, n3 + 1):
            t = t3 * j / n3
            s = min(max(s_c + v * t + 0.5 * a2 * t * t, pos[n - 1]), 1.0) if j < n3 else 1.0
            pos[n] = s
            rpos[r], rph[r] = n, 2
            n += 1
            r += 1
    return pos[:n].copy(), rpos[:r].copy(), rph[:r].copy()


@nb.njit(**_JIT)
def same_positions(a, b):
    """Whether sample positions b are a's up to 1 % of the local spacing min(h_{i-1}, h_i) (h the differences of a,
    inf beyond the ends; no spacing for fewer than 2 points): :func:`pitom.planning.tvp._same_positions`, the same
    comparisons in the same float operations (so the same decision, NaN included: a NaN gap or distance fails)."""
    n = a.size
    if n != b.size:
        return False
    for i in range(n):
        if n < 2:
            gap = math.inf
        elif i == 0:
            gap = a[1] - a[0]
        elif i == n - 1:
            gap = a[n - 1] - a[n - 2]
        else:
            gap = min(a[i + 1] - a[i], a[i] - a[i - 1])
        if not abs(a[i] - b[i]) <= 0.01 * gap + 1e-15:
            return False
    return True


@nb.njit(**_JIT)
def _chord_dev(g0, g1, m0, m1, h):
    """Bound on |H(s) − chord(s)| of the cubic Hermite through (g0, m0), (g1, m1) on an interval of length
    h: H − L = h t(1 − t)[(m0 − Δ)(1 − t) − (m1 − Δ)t], Δ = (g1 − g0)/h, and max t(1 − t)² = 4/27."""
    dl = (g1 - g0) / h
    return h * (4.0 / 27.0) * (abs(m0 - dl) + abs(m1 - dl))


@nb.njit(**_JIT)
def _hermite(g0, g1, m0, m1, h, t):
    """Cubic Hermite H of g through (g0, m0), (g1, m1) on an interval of length h at t ∈ [0, 1]:
    (H, dH/ds, d²H/ds²)."""
    t2 = t * t
    t3 = t2 * t
    H = (2 * t3 - 3 * t2 + 1) * g0 + (t3 - 2 * t2 + t) * h * m0 + (-2 * t3 + 3 * t2) * g1 + (t3 - t2) * h * m1
    H1 = ((6 * t2 - 6 * t) * g0 + (3 * t2 - 4 * t + 1) * h * m0 + (-6 * t2 + 6 * t) * g1 + (3 * t2 - 2 * t) * h * m1) / h
    H2 = ((12 * t - 6) * g0 + (6 * t - 4) * h * m0 + (-12 * t + 6) * g1 + (6 * t - 2) * h * m1) / (h * h)
    return H, H1, H2


@nb.njit(**_JIT)
def reversals(pos, DQ, DDQ, nsub):
    """Joint reversals between the positions: (s_r, joint) where the Hermite of f'_i changes sign on an
    interval (located by bisection to ~1e-15 of the interval) or where f'_i = 0 at a position with a
    non-zero neighbour. Returns (S (K,), J (K,))."""
    P, dof = DQ.shape
    S = np.empty(4 * P * dof + 4)
    J = np.empty(4 * P * dof + 4, np.int64)
    n = 0
    for p in range(P - 1):
        h = pos[p + 1] - pos[p]
        if h <= 0.0:
            continue
        for i in range(dof):
            g0, g1, m0, m1 = DQ[p, i], DQ[p + 1, i], DDQ[p, i], DDQ[p + 1, i]
            if g0 == 0.0 and g1 == 0.0:
                continue
            if g0 == 0.0:
                if p == 0 or DQ[p - 1, i] != 0.0:
                    S[n], J[n] = pos[p], i
                    n += 1
                continue
            if g0 * g1 > 0.0 and min(abs(g0), abs(g1)) > _chord_dev(g0, g1, m0, m1, h):
                continue  # the Hermite keeps the sign of its chord
            prev = g0
            tp = 0.0
            for j in range(1, nsub + 2):
                t = j / (nsub + 1)
                H = g1 if j == nsub + 1 else _hermite(g0, g1, m0, m1, h, t)[0]
                if H == 0.0 and j == nsub + 1:
                    break  # a zero at the next position is found from there
                if H * prev < 0.0:
                    lo, hi = tp, t
                    for _ in range(60):
                        mid = 0.5 * (lo + hi)
                        Hm = _hermite(g0, g1, m0, m1, h, mid)[0]
                        if Hm * prev > 0.0:
                            lo = mid
                        else:
                            hi = mid
                    if n < S.size:
                        S[n], J[n] = pos[p] + 0.5 * (lo + hi) * h, i
                        n += 1
                    prev = H
                tp = t
    return S[:n].copy(), J[:n].copy()


@nb.njit(**_JIT)
def _u_at(sh, ph, s):
    """(u = ṡ², du/ds, s̈) of the TVP sh on phase ph at s."""
    if ph == 0:
        return sh[I_SD0] * sh[I_SD0] + 2.0 * sh[I_A1] * s, 2.0 * sh[I_A1], sh[I_A1]
    if ph == 1:
        return sh[I_V] * sh[I_V], 0.0, 0.0
    return sh[I_SDF] * sh[I_SDF] - 2.0 * sh[I_A2] * (1.0 - s), 2.0 * sh[I_A2], sh[I_A2]


@nb.njit(**_JIT)
def _rho_beta(sh, ph, s):
    """Fixed family (cruise speed w, s_a and s_c kept): ṡ² = ρ w² + β at s on phase ph."""
    if ph == 0:
        rho = s / sh[I_SA]
        return rho, sh[I_SD0] * sh[I_SD0] * (1.0 - rho)
    if ph == 1:
        return 1.0, 0.0
    rho = (1.0 - s) / (1.0 - sh[I_SC])
    return rho, sh[I_SDF] * sh[I_SDF] * (1.0 - rho)


@nb.njit(**_JIT)
def torque_rows(sh, rs, rph, M, B, D, E):
    """Rows of both rescaling families at the sample rows (s rs (R,), phase rph, terms (R, dof)).

    Free (5.25)–(5.27): τ = P λ² + Q λ + R with P = m s̈ + b ṡ², Q = d ṡ, R = e.
    Fixed (5.23)–(5.24) generalised to any s of a phase: τ = A w² + B σ + C, σ = sqrt(α w² + β) = ṡ; on the
    first ramp s̈ = (w² − ṡ_0²)/(2 s_a), ṡ² = ρ w² + ṡ_0²(1 − ρ) with ρ = s/s_a; on the last ramp
    s̈ = (ṡ_f² − w²)/(2(1 − s_c)), ρ = (1 − s)/(1 − s_c); in the cruise α = 1, β = 0."""
    R_, dof = M.shape
    P = np.empty((R_, dof))
    Q = np.empty((R_, dof))
    A = np.empty((R_, dof))
    C = np.empty((R_, dof))
    al = np.empty((R_, dof))
    be = np.empty((R_, dof))
    s_a, x2 = sh[I_SA], 1.0 - sh[I_SC]
    u0, uf = sh[I_SD0] * sh[I_SD0], sh[I_SDF] * sh[I_SDF]
    for r in range(R_):
        ph = rph[r]
        u, _, sdd = _u_at(sh, ph, rs[r])
        u = max(u, 0.0)
        sd = math.sqrt(u)
        rho, beta = _rho_beta(sh, ph, rs[r]) if (ph == 1 or (ph == 0 and s_a > 0) or (ph == 2 and x2 > 0)) \
            else (1.0, 0.0)
        for i in range(dof):
            m, b, d, e = M[r, i], B[r, i], D[r, i], E[r, i]
            P[r, i] = m * sdd + b * u
            Q[r, i] = d * sd
            al[r, i], be[r, i] = rho, beta
            if ph == 1:
                A[r, i], C[r, i] = b, e
            elif ph == 0:
                A[r, i] = m / (2 * s_a) + b * rho
                C[r, i] = e - m * u0 / (2 * s_a) + b * beta
            else:
                A[r, i] = -m / (2 * x2) + b * rho
                C[r, i] = e + m * uf / (2 * x2) + b * beta
    return P, Q, E, A, D, C, al, be


@nb.njit(**_JIT)
def _cap_point(sh, ph, s, F, q, lam, w2, fixed_ok):
    """One point of :func:`speed_caps`: (λ, w², fixed_ok) after the joint-speed bound ṡ(s)·F ≤ q = q̇_max,i at s on
    phase ph — λ ≤ q / (ṡ F) (5.25), ρ w² + β ≤ (q / F)² (5.23); a point with ρ = 0 (a boundary) already too fast
    makes the fixed family infeasible (it cannot change a boundary speed)."""
    if F <= 0.0:
        return lam, w2, fixed_ok
    lim = q / F
    u = max(_u_at(sh, ph, s)[0], 0.0)
    if u > 0.0:
        lam = min(lam, lim / math.sqrt(u))
    rho, beta = _rho_beta(sh, ph, s) if ph == 1 or (ph == 0 and sh[I_SA] > 0) or \
        (ph == 2 and sh[I_SC] < 1) else (0.0, u)
    if rho > 0.0:
        w2 = min(w2, (lim * lim - beta) / rho)
    elif beta > lim * lim * (1.0 + 1e-12):
        fixed_ok = False
    return lam, w2, fixed_ok


@nb.njit(**_JIT)
def _speed_scan(sh, rs, rph, DQ, DDQ, qd, nsub, vmargin, caps):
    """The joint-speed bound (5.5) of the TVP sh on the sample rows and between them, in one pass and without arrays:
    it is constrained at every row (exact f') and, inside every interval between consecutive rows of a phase, at
    the sub-samples of the cubic Hermite of f'_i (plus its error estimate and the relative margin ``vmargin``) with
    the largest value refined by Newton's method on ṡ²·H². Returns (vr, λ cap, w² cap, fixed_ok): vr = max ṡ·F/q̇_max
    over the rows and the interval points; with ``caps`` the caps of :func:`speed_caps` (:func:`_cap_point`) over the
    rows whose ratio is ≥ 0.9 and the interval points, in that order (else inf, inf, True: a caller of vr alone; vr
    does not depend on them)."""
    R_, dof = DQ.shape
    vr = 0.0
    lam, w2, fixed_ok = math.inf, math.inf, True
    for r in range(R_):
        u = max(_u_at(sh, rph[r], rs[r])[0], 0.0)
        sd = math.sqrt(u)
        for i in range(dof):
            F = abs(DQ[r, i])
            vr = max(vr, sd * F / qd[i])
            if caps and sd * F >= 0.9 * qd[i]:
                lam, w2, fixed_ok = _cap_point(sh, rph[r], rs[r], F, qd[i], lam, w2, fixed_ok)
    # H''' of every interval of positive length (the Hermite of f'_i between rows q, q + 1), computed once: the
    # interval's own and its neighbours' in the error estimate below
    d3s = np.empty((max(R_ - 1, 0), dof))
    for q in range(R_ - 1):
        hq = rs[q + 1] - rs[q]
        if hq > 0.0:
            for i in range(dof):
                d3s[q, i] = (12 * (DQ[q, i] - DQ[q + 1, i]) + 6 * hq * (DDQ[q, i] + DDQ[q + 1, i])) / (hq * hq * hq)
    for r in range(R_ - 1):
        if rph[r + 1] != rph[r]:
            continue
        h = rs[r + 1] - rs[r]
        if h <= 0.0:
            continue
        ph = rph[r]
        # f' is the path's: the neighbouring intervals in s, in any phase. Intervals shorter than
        # 1e-3·h are skipped: their H''' is rounding, 12 ε|f'|/h_q³ (a first ramp of 2.3e-9 next to a
        # cruise of 0.016 gave a margin 5e3 × |f'| and lowered a planar2 blend by λ = 1.9e-4)
        q_lo = r - 1
        while 0 <= q_lo and not rs[q_lo + 1] - rs[q_lo] >= 1e-3 * h:
            q_lo -= 1
        q_hi = r + 1
        while q_hi + 1 < R_ and not rs[q_hi + 1] - rs[q_hi] >= 1e-3 * h:
            q_hi += 1
        for i in range(dof):
            g0, g1, m0, m1 = DQ[r, i], DQ[r + 1, i], DDQ[r, i], DDQ[r + 1, i]
            # Hermite error h⁴/384·|g''''| with g'''' ≈ the jump of H''' to the neighbouring intervals / h
            d3 = d3s[r, i]
            jump = 0.0
            if q_lo >= 0:
                jump = max(jump, abs(d3s[q_lo, i] - d3))
            if q_hi + 1 < R_:
                jump = max(jump, abs(d3s[q_hi, i] - d3))
            marg = 8.0 * h * h * h * jump / 384.0 + vmargin * max(abs(g0), abs(g1))  # 4 x the estimate
            umax = max(_u_at(sh, ph, rs[r])[0], _u_at(sh, ph, rs[r + 1])[0], 0.0)  # u is linear on a phase
            if umax * (max(abs(g0), abs(g1)) + _chord_dev(g0, g1, m0, m1, h) + marg) ** 2 < 0.81 * qd[i] * qd[i]:
                continue  # below 0.9 × the limit on the whole interval
            best, tb = -1.0, 0.0
            for j in range(1, nsub + 1):
                t = j / (nsub + 1)
                H = _hermite(g0, g1, m0, m1, h, t)[0]
                u = max(_u_at(sh, ph, rs[r] + t * h)[0], 0.0)
                val = u * (abs(H) + marg) ** 2
                if val > best:
                    best, tb = val, t
            if best < 0.81 * qd[i] * qd[i]:
                continue
            t = tb
            for _ in range(6):  # Newton on d/ds (u G²) = 0, G = |H| + marg
                H, H1, H2 = _hermite(g0, g1, m0, m1, h, t)
                sg = 1.0 if H >= 0 else -1.0
                G, G1, G2 = abs(H) + marg, sg * H1, sg * H2
                u, du, _ = _u_at(sh, ph, rs[r] + t * h)
                d1 = du * G * G + 2 * u * G * G1
                d2 = 4 * du * G * G1 + 2 * u * (G1 * G1 + G * G2)
                if not d2 < 0.0:
                    break
                tn = min(max(t - d1 / d2 / h, 0.0), 1.0)
                if abs(tn - t) < 1e-15:
                    t = tn
                    break
                t = tn
            for t_ in (tb, t):
                s_ = rs[r] + t_ * h
                F = abs(_hermite(g0, g1, m0, m1, h, t_)[0]) + marg
                vr = max(vr, math.sqrt(max(_u_at(sh, ph, s_)[0], 0.0)) * F / qd[i])
                if caps:
                    lam, w2, fixed_ok = _cap_point(sh, ph, s_, F, qd[i], lam, w2, fixed_ok)
    return vr, lam, w2, fixed_ok


@nb.njit(**_JIT)
def w_cap(w2, fixed_ok):
    """The fixed family's cap w of :func:`speed_caps` from :func:`_speed_scan`'s w² cap and fixed_ok."""
    return math.sqrt(w2) if (fixed_ok and w2 >= 0.0) else (math.inf if fixed_ok and w2 == math.inf else math.nan)


@nb.njit(**_JIT)
def speed_caps(sh, rs, rph, DQ, DDQ, qd, nsub, vmargin):
    """Largest λ (free family) and w (fixed family) at which the joint speed bound of
    :func:`_speed_scan` holds at every point: λ ≤ q̇_max,i / (ṡ F), ρ w² + β ≤ (q̇_max,i / F)².
    The fixed cap is nan where a point with ρ = 0 (a boundary) is already too fast (the fixed family cannot
    change the boundary speed)."""
    _vr, lam, w2, fixed_ok = _speed_scan(sh, rs, rph, DQ, DDQ, qd, nsub, vmargin, True)
    return lam, w_cap(w2, fixed_ok)


@nb.njit(**_JIT)
def fixed_shape(sh, w):
    """The TVP of the fixed family at cruise speed w (s_a, s_c, ṡ_0, ṡ_f kept; ramps from (5.23))."""
    out = sh.copy()
    out[I_V] = w
    out[I_A1] = (w * w - sh[I_SD0] * sh[I_SD0]) / (2.0 * sh[I_SA]) if sh[I_SA] > 0.0 else 0.0
    out[I_A2] = (sh[I_SDF] * sh[I_SDF] - w * w) / (2.0 * (1.0 - sh[I_SC])) if sh[I_SC] < 1.0 else 0.0
    return out


@nb.njit(**_JIT)
def free_shape(sh, lam):
    """The TVP scaled by λ (5.25): speeds × λ, accelerations × λ²."""
    out = sh.copy()
    out[I_SD0], out[I_SDF], out[I_V] = sh[I_SD0] * lam, sh[I_SDF] * lam, sh[I_V] * lam
    out[I_A1], out[I_A2] = sh[I_A1] * lam * lam, sh[I_A2] * lam * lam
    return out


@nb.njit(**_JIT)
def measure(sh, rs, rph, DQ, DDQ, M, B, D, E, xs, xph, XM, XB, XD, XE, tau, qd, nsub, cpos, cneg):
    """(sampled torque ratio, torque ratio with the inter-sample estimate, joint-speed bound ratio, the
    estimate per joint (dof,)) of the
    TVP sh on the ordered sample rows (rs, rph, ...) and the extra rows (xs, ...: both sides of the joint
    reversals; torque only). The estimate adds |r_{k−1} − 2 r_k + r_{k+1}|/8 (the interpolation error of
    a smooth ratio) to the rows of a phase where f'_i keeps its sign over the three rows."""
    R_, dof = M.shape
    r_ = np.empty((R_, dof))
    worst = 0.0
    for r in range(R_):
        u, _, sdd = _u_at(sh, rph[r], rs[r])
        u = max(u, 0.0)
        sd = math.sqrt(u)
        for i in range(dof):
            x = (M[r, i] * sdd + B[r, i] * u + D[r, i] * sd + E[r, i]) / tau[i]
            r_[r, i] = x
            worst = max(worst, abs(x))
    for r in range(xs.size):
        u, _, sdd = _u_at(sh, xph[r], xs[r])
        u = max(u, 0.0)
        sd = math.sqrt(u)
        for i in range(dof):
            worst = max(worst, abs((XM[r, i] * sdd + XB[r, i] * u + XD[r, i] * sd + XE[r, i]) / tau[i]))
    est = worst
    est_j = np.zeros(dof)  # per joint
    for r in range(R_):
        for i in range(dof):
            est_j[i] = max(est_j[i], abs(r_[r, i]))
    # the curvature of the smooth part: the ratio without the Coulomb term r f_c(sign f'_i), which only jumps
    curv_rev = np.zeros(dof)
    sm = np.empty((R_, dof))
    for r in range(R_):
        for i in range(dof):
            f = DQ[r, i]
            sm[r, i] = r_[r, i] - (cpos[i] if f > 0 else (cneg[i] if f < 0 else 0.0)) / tau[i]
    for r in range(1, R_ - 1):
        if rph[r - 1] != rph[r] or rph[r + 1] != rph[r] or rs[r - 1] >= rs[r] or rs[r] >= rs[r + 1]:
            continue
        # a phase's first (last) triple also covers its end interval, where the curvature can be larger than at
        # the triple's centre: there the second difference extrapolated linearly from the neighbouring triple,
        # 2Δ²_r − Δ²_(r±1) (a puma560 arc decelerating to rest: the peak in the last ramp's first interval,
        # 0.99649 dense, estimated 0.99218; issue 13 sweep)
        first = not (r >= 2 and rph[r - 2] == rph[r] and rs[r - 2] < rs[r - 1])
        last = not (r + 2 < R_ and rph[r + 2] == rph[r] and rs[r + 1] < rs[r + 2])
        nb_ = r + 1 if first and not last else (r - 1 if last and not first else -1)
        for i in range(dof):
            a, b, c = DQ[r - 1, i], DQ[r, i], DQ[r + 1, i]
            d2 = sm[r - 1, i] - 2 * sm[r, i] + sm[r + 1, i]
            curv = abs(d2) / 8.0
            if nb_ >= 0:
                curv = max(curv, abs(2 * d2 - (sm[nb_ - 1, i] - 2 * sm[nb_, i] + sm[nb_ + 1, i])) / 8.0)
            x = max(abs(r_[r - 1, i]), abs(r_[r, i]), abs(r_[r + 1, i])) + curv
            if not ((a > 0 and b > 0 and c > 0) or (a < 0 and b < 0 and c < 0) or (a == 0 and b == 0 and c == 0)):
                # a reversal among the three: its one-sided rows (below) carry the jump; the curvature here
                # is that of the smooth part, added to those rows
                curv_rev[i] = max(curv_rev[i], curv)
            est = max(est, x)
            est_j[i] = max(est_j[i], x)
    for r in range(xs.size):  # the reversal rows with the curvature of the smooth part beside them
        u, _, sdd = _u_at(sh, xph[r], xs[r])
        u = max(u, 0.0)
        sd = math.sqrt(u)
        for i in range(dof):
            x = abs((XM[r, i] * sdd + XB[r, i] * u + XD[r, i] * sd + XE[r, i]) / tau[i]) + curv_rev[i]
            est = max(est, x)
            est_j[i] = max(est_j[i], x)
    vr = _speed_scan(sh, rs, rph, DQ, DDQ, qd, nsub, 0.0, False)[0]  # the rows' speed ratios, then the interval points'
    return worst, est, vr, est_j


@nb.njit(**_JIT)
def speed_bound(sh, rs, rph, DQ, DDQ, qd, nsub):
    """max_i ṡ|f'_i|/q̇_max,i of the TVP sh at the rows and, between consecutive rows of a phase, on the
    cubic Hermite of f'_i (refined at its largest sub-sample by Newton's method): :func:`_speed_scan` with
    ``vmargin`` = 0."""
    return _speed_scan(sh, rs, rph, DQ, DDQ, qd, nsub, 0.0, False)[0]


@nb.njit(**_JIT)
def gather(pos, rpos, DQ, DDQ, M, B, D, E):
    """The sample rows from the position arrays: (s, f', f'', m, b, d, e) at pos[rpos]."""
    R_ = rpos.size
    dof = DQ.shape[1]
    rs = np.empty(R_)
    out = np.empty((6, R_, dof))
    for r in range(R_):
        p = rpos[r]
        rs[r] = pos[p]
        for i in range(dof):
            out[0, r, i] = DQ[p, i]
            out[1, r, i] = DDQ[p, i]
            out[2, r, i] = M[p, i]
            out[3, r, i] = B[p, i]
            out[4, r, i] = D[p, i]
            out[5, r, i] = E[p, i]
    return rs, out[0], out[1], out[2], out[3], out[4], out[5]


@nb.njit(**_JIT)
def unique_points(S, J, pos):
    """Distinct reversal positions Su (sorted), for each a joint that reverses there and the enclosing
    sample interval [lo, hi]; inv maps each reversal to its position."""
    order = np.argsort(S)
    Su = np.empty(S.size)
    jj = np.empty(S.size, np.int64)
    inv = np.empty(S.size, np.int64)
    n = 0
    for k in order:
        if n == 0 or S[k] != Su[n - 1]:
            Su[n] = S[k]
            jj[n] = J[k]
            n += 1
        inv[k] = n - 1
    lo = np.empty(n)
    hi = np.empty(n)
    for u in range(n):
        p = np.searchsorted(pos, Su[u])
        lo[u] = min(pos[max(p - 1, 0)], Su[u])
        hi[u] = max(pos[min(p, pos.size - 1)], Su[u])
    return Su[:n].copy(), jj[:n].copy(), inv, lo, hi


@nb.njit(**_JIT)
def newton_points(Su, jj, DQ, DDQ, lo, hi):
    """One Newton step on f'_j(s) = 0 from each point (clamped to its interval); (points, moved?)."""
    out = Su.copy()
    moved = False
    for u in range(Su.size):
        j = jj[u]
        if DDQ[u, j] != 0.0:
            x = min(max(Su[u] - DQ[u, j] / DDQ[u, j], lo[u]), hi[u])
            if x != Su[u]:
                out[u] = x
                moved = True
    return out, moved


@nb.njit(**_JIT)
def reversal_rows(Su, J, inv, Mr, Br, Dr, Gr, Er, cpos, cneg, s_a, s_c):
    """Two torque rows per reversal (joint j at Su[inv[k]]): the terms there with joint j's Coulomb torque
    r f_c of either sign (and no viscous term: f'_j = 0). Returns (s, phase, m, b, d, e) of the rows."""
    K = J.size
    dof = Mr.shape[1]
    xs = np.empty(2 * K)
    xph = np.empty(2 * K, np.int64)
    XM = np.empty((2 * K, dof))
    XB = np.empty((2 * K, dof))
    XD = np.empty((2 * K, dof))
    XE = np.empty((2 * K, dof))
    for k in range(K):
        u, j = inv[k], J[k]
        s = Su[u]
        ph = 0 if s < s_a else (2 if s > s_c else 1)
        for h in range(2):
            r = 2 * k + h
            xs[r], xph[r] = s, ph
            for i in range(dof):
                XM[r, i], XB[r, i], XD[r, i], XE[r, i] = Mr[u, i], Br[u, i], Dr[u, i], Er[u, i]
            XD[r, j] = 0.0
            XE[r, j] = Gr[u, j] + (cpos[j] if h == 0 else cneg[j])
    return xs, xph, XM, XB, XD, XE


@nb.njit(**_JIT)
def stack_rows(rs, rph, M, B, D, E, xs, xph, XM, XB, XD, XE):
    """The sample rows followed by the reversal rows (one array each)."""
    R_, X_ = rs.size, xs.size
    dof = M.shape[1]
    s = np.empty(R_ + X_)
    ph = np.empty(R_ + X_, np.int64)
    out = np.empty((4, R_ + X_, dof))
    for r in range(R_ + X_):
        src = r if r < R_ else r - R_
        s[r] = rs[src] if r < R_ else xs[src]
        ph[r] = rph[src] if r < R_ else xph[src]
        for i in range(dof):
            if r < R_:
                out[0, r, i], out[1, r, i], out[2, r, i], out[3, r, i] = M[src, i], B[src, i], D[src, i], E[src, i]
            else:
                out[0, r, i], out[1, r, i], out[2, r, i], out[3, r, i] = XM[src, i], XB[src, i], XD[src, i], XE[src, i]
    return s, ph, out[0], out[1], out[2], out[3]


@nb.njit(**_JIT)
def knot_rows(ks, kd, kdd, s_a, fa, fa2, s_c, fc, fc2):
    """Rows (s, phase, f', f'') of the thesis mode's speed bound: the knots and the switching points s_a, s_c
    (f', f'' from their DTs), per phase in order of s, a switching point a row of both adjoining phases. The
    rows are counted first and the four arrays made at their size (no copies)."""
    K = ks.size
    dof = kd.shape[1]
    n = 0
    for ph in range(3):
        a = 0.0 if ph == 0 else (s_a if ph == 1 else s_c)
        b = s_a if ph == 0 else (s_c if ph == 1 else 1.0)
        if b > a:
            n += 2
            for k in range(K):
                if a < ks[k] < b:
                    n += 1
    rs = np.empty(n)
    rph = np.empty(n, np.int64)
    F1 = np.empty((n, dof))
    F2 = np.empty((n, dof))
    n = 0
    for ph in range(3):
        a = 0.0 if ph == 0 else (s_a if ph == 1 else s_c)
        b = s_a if ph == 0 else (s_c if ph == 1 else 1.0)
        if not b > a:
            continue
        # the phase's points in order: its start, the knots strictly inside, its end
        for side in range(3):
            if side == 1:
                for k in range(K):
                    if a < ks[k] < b:
                        rs[n], rph[n] = ks[k], ph
                        for i in range(dof):
                            F1[n, i], F2[n, i] = kd[k, i], kdd[k, i]
                        n += 1
                continue
            x = a if side == 0 else b
            rs[n], rph[n] = x, ph
            if x == s_a and s_a > 0.0 and s_a < 1.0:
                for i in range(dof):
                    F1[n, i], F2[n, i] = fa[i], fa2[i]
            elif x == s_c and s_c > 0.0 and s_c < 1.0:
                for i in range(dof):
                    F1[n, i], F2[n, i] = fc[i], fc2[i]
            else:  # s = 0 or 1: a knot
                kk = 0 if x <= 0.0 else K - 1
                for i in range(dof):
                    F1[n, i], F2[n, i] = kd[kk, i], kdd[kk, i]
            n += 1
    return rs, rph, F1, F2


@nb.njit(**_JIT)
def table_points(pos, sv):
    """Which sample positions the planner's dyn table already holds: src (P,) the table row r with sv[r] == pos[p]
    (−1: none) and the positions to evaluate, ``sub`` (those with src −1, in order). ``sv`` (4,): the s of the
    table's rows 0, s_a, s_c, 1 (:data:`pitom.planning._driver.S_SV`: the thesis plan's DT points, which are sample
    positions of every round — both rescaling families keep s_a and s_c); the table row is the planner's own
    evaluation of (5.3) and (5.4) at that s, so it is used instead of a second evaluation. At least one position
    is evaluated (the first, if the table holds all of them: a degenerate sampling of coincident positions), so
    ``sub`` is never empty."""
    P = pos.size
    src = np.empty(P, np.int64)
    m = 0
    for p in range(P):
        src[p] = -1
        for r in range(sv.size):
            if pos[p] == sv[r]:
                src[p] = r
                break
        if src[p] < 0:
            m += 1
    if m == 0:
        src[0] = -1
        m = 1
    sub = np.empty(m)
    m = 0
    for p in range(P):
        if src[p] < 0:
            sub[m] = pos[p]
            m += 1
    return src, sub


@nb.njit(**_JIT)
def with_table(src, tab, f2, DQs, DDQs, Ms, Bs, Ds, Es):
    """f', f'', m, b, d, e (P, dof) at every sample position: the evaluated ones (rows of DQs … Es, in order) where
    src[p] < 0, the dyn table's row src[p] elsewhere (:func:`table_points`; tab (4, 6, dof) m, b, d, e, G, f' and
    f2 (4, dof) f'', as :mod:`pitom.planning._driver` keeps them)."""
    P = src.size
    dof = DQs.shape[1]
    out = np.empty((6, P, dof))
    j = 0
    for p in range(P):
        r = src[p]
        if r < 0:
            for i in range(dof):
                out[0, p, i], out[1, p, i] = DQs[j, i], DDQs[j, i]
                out[2, p, i], out[3, p, i], out[4, p, i], out[5, p, i] = Ms[j, i], Bs[j, i], Ds[j, i], Es[j, i]
            j += 1
        else:
            for i in range(dof):
                out[0, p, i], out[1, p, i] = tab[r, 5, i], f2[r, i]
                out[2, p, i], out[3, p, i], out[4, p, i], out[5, p, i] = tab[r, 0, i], tab[r, 1, i], tab[r, 2, i], tab[r, 3, i]
    return out[0], out[1], out[2], out[3], out[4], out[5]


@nb.njit(**_JIT)
def rows_and_reversals(pos, rpos, DQ, DDQ, M, B, D, E, nsub):
    """:func:`gather` and :func:`reversals` in one call: (rs, F1, F2, M, B, D, E, S, J)."""
    rs, F1, F2, Mr, Br, Dr, Er = gather(pos, rpos, DQ, DDQ, M, B, D, E)
    S, J = reversals(pos, DQ, DDQ, nsub)
    return rs, F1, F2, Mr, Br, Dr, Er, S, J


def _build(sources_sha256):
    # these call the kernels of pitom.planning._core (the rescaling), pitom.path._compiled (5.3) and
    # pitom.robot._kernels (5.4), compiled into them: numba keys this file's cache by this file alone, so the hashes
    # of those files are a closure cell of each function (in the cache key; as _driver). The functions are module
    # globals, not closure cells of each other (a dispatcher in a closure pickles with a per-process uuid).
    global _solve_once, solve, guarantee_round

    @nb.njit(**_JIT)
    def _solve_once(shp, alls, allph, allM, allB, allD, allE, rs, rph, F1, F2, M, B, D, E, xs, xph, XM, XB, XD, XE,
                    lim, tau, qd, cpos, cneg, nsub, vmargin, free_only):
        """The rescaling for one limit ``lim``: (ok, shape, sampled ratio, estimate, speed ratio,
        estimate per joint); ok False where no free scale fits (the caller raises). ``free_only``: the free
        family (5.25) alone, the fixed one (5.23) not tried (the fallback of :func:`pitom.planning.tvp._guarantee`
        where the fixed family does not converge)."""
        sources_sha256  # noqa: B018  (the kernels' source hashes: a closure cell, so in the cache key)
        worst, est, vr = 0.0, 0.0, 0.0
        est_j = np.zeros(tau.size)
        for _step in range(3):  # the speed caps depend (weakly) on the shape: repeat until they hold
            P, Qc, R, A, Bc, C, al, be = torque_rows(shp, alls, allph, allM, allB, allD, allE)
            lam_cap, w_cap = speed_caps(shp, rs, rph, F1, F2, qd, nsub, vmargin)
            found = False
            changed = False
            new = shp
            v = shp[I_V]
            if not free_only and shp[I_SA] > 0.0 and shp[I_SC] < 1.0 and v > 0.0 and w_cap == w_cap:
                w = _core.largest_feasible_speed(A, Bc, C, al, be, lim, 1e-12 * v, min(v, w_cap))
                if w == w and w > 0.0:
                    found = True
                    if w < v:
                        new, changed = fixed_shape(shp, w), True
            if not found:
                lam = _core.largest_feasible(P, Qc, R, lim, 1e-12, min(1.0, lam_cap))
                if not lam == lam:
                    return False, shp, worst, est, vr, est_j
                if lam < 1.0:
                    new, changed = free_shape(shp, lam), True
            shp = new
            worst, est, vr, est_j = measure(shp, rs, rph, F1, F2, M, B, D, E, xs, xph, XM, XB, XD, XE, tau, qd, nsub,
                                            cpos, cneg)
            if not changed or vr <= 1.0 + 1e-12:
                break
        if 1.0 + 1e-12 < vr <= 1.0 + 1e-6:  # the Newton-refined speed maxima moved with the shape: scale by λ (5.25)
            shp = free_shape(shp, (1.0 - 1e-12) / vr)
            worst, est, vr, est_j = measure(shp, rs, rph, F1, F2, M, B, D, E, xs, xph, XM, XB, XD, XE, tau, qd, nsub,
                                            cpos, cneg)
        return True, shp, worst, est, vr, est_j

    @nb.njit(**_JIT)
    def solve(base, rs, rph, F1, F2, M, B, D, E, xs, xph, XM, XB, XD, XE, tau, qd, cpos, cneg, nsub, vmargin,
              accept, tighten, free_only):
        """One round of the dense guarantee after its samples (:func:`pitom.planning.tvp._guarantee`): the rows
        stacked (:func:`stack_rows`), the largest TVP of the fixed (else free) family within the sampled limits
        (:func:`_solve_once`), the limits tightened per joint by the inter-sample estimate while it exceeds
        ``accept`` (4 solves at most); ``free_only`` as :func:`_solve_once`. One call where there were 5–10.
        Returns (ok, shape, estimate, speed ratio, the last limits); ok False where no rescaling fits (the caller
        raises with the last limits)."""
        sources_sha256  # noqa: B018  (the kernels' source hashes: a closure cell, so in the cache key)
        alls, allph, allM, allB, allD, allE = stack_rows(rs, rph, M, B, D, E, xs, xph, XM, XB, XD, XE)
        lim = tau.copy()
        shp = base
        est, vr = math.nan, math.nan
        for _step in range(4):  # solve; while the estimate between samples exceeds the bound, tighten and solve again
            ok, shp, worst, est, vr, est_j = _solve_once(base, alls, allph, allM, allB, allD, allE, rs, rph, F1, F2, M,
                                                         B, D, E, xs, xph, XM, XB, XD, XE, lim, tau, qd, cpos, cneg,
                                                         nsub, vmargin, free_only)
            if not ok:
                return False, shp, est, vr, lim
            if est <= accept and vr <= 1.0 + 1e-12:
                break
            # the samples' own limit lowered by the estimated excess between them, per joint (no new samples)
            lim = lim * np.minimum(1.0, tighten / np.maximum(est_j, 1e-300))
        return True, shp, est, vr, lim

    @nb.njit(**_JIT)
    def guarantee_round(shp, k, nmin, nsub, vmargin, accept, tighten, free_only, tau, qd, cpos, cneg, kin_parent,
                        kin_geom, prm, no_geo, grid_s, grid_q, dyn_parent, dyn_geom, drive, tab, f2, sv):
        """A whole round of the dense guarantee (:func:`pitom.planning.tvp._guarantee`) in one call, for a segment
        and a robot with compiled kernels: :func:`positions` of the TVP ``shp`` (about k intervals, ≥ nmin per
        phase), f, f', f'' there (:func:`pitom.path._compiled.cartesian_points`, 5.3), the terms of (5.4)
        (:func:`pitom.robot._kernels.path_dynamics_many`) — except at the positions the planner's dyn table ``tab``,
        ``f2`` holds (its rows at s = ``sv``: 0, s_a, s_c, 1; :func:`table_points`) — the rows and the joint reversals
        (:func:`rows_and_reversals`), both sides of each reversal after one Newton step on f'_j = 0
        (:func:`unique_points`, :func:`newton_points`, :func:`reversal_rows`), then :func:`solve`. The same
        kernels in the same order as the Python round. Returns (code, ok, shape, estimate, speed ratio, the last
        limits, stacked s, stacked e, path evaluations, DTs, same); code ≠ 0 where the path or the dynamics failed at
        a sample (the caller runs the round in Python, which raises the error with its message). ``same``: where the
        round is accepted (ok, estimate ≤ ``accept``, speed ratio ≤ 1 + 1e-12), whether the samples of ``shp`` are
        still those of the new shape (:func:`same_positions` of both :func:`positions`; the caller's acceptance test,
        :func:`pitom.planning.tvp._rounds`), else False."""
        sources_sha256  # noqa: B018  (the kernels' source hashes: a closure cell, so in the cache key)
        dof = grid_q.shape[1]
        z1 = np.empty(0)
        z2 = np.empty((0, dof))
        pos, rpos, rph = positions(shp, k, nmin)
        src, sub = table_points(pos, sv)  # the positions the dyn table does not hold
        # (the path's joint trig of each point, cs, is the dynamics' at the same q: not computed twice)
        code, _k, _detail, out, cs = _pathc.cartesian_points_cs(sub, kin_parent, kin_geom, prm, no_geo, grid_s, grid_q)
        if code != 0:
            return code, False, shp, math.nan, math.nan, tau, z1, z2, 0, 0, False
        n_path = sub.size
        code, dyn = _kernels.path_dynamics_many(dyn_parent, dyn_geom, drive, out[0], out[1], out[2], cs)
        if code != 0:
            return -1, False, shp, math.nan, math.nan, tau, z1, z2, 0, 0, False
        n_dt = sub.size
        DQ, DDQ, Mp, Bp, Dp, Ep = with_table(src, tab, f2, out[1], out[2], dyn[0], dyn[1], dyn[2], dyn[3])
        rs, F1, F2, M, B, D, E, S, J = rows_and_reversals(pos, rpos, DQ, DDQ, Mp, Bp, Dp, Ep, nsub)
        if S.size:  # both sides of each reversal: the Coulomb torque of joint j with either sign
            Su, jj, inv, lo, hi = unique_points(S, J, pos)
            code, _k, _detail, outr, csr = _pathc.cartesian_points_cs(Su, kin_parent, kin_geom, prm, no_geo, grid_s,
                                                                      grid_q)
            if code != 0:
                return code, False, shp, math.nan, math.nan, tau, z1, z2, 0, 0, False
            n_path += Su.size
            # one Newton step on f'_j(s) = 0 with the path's own f', f''
            Sn, moved = newton_points(Su, jj, outr[1], outr[2], lo, hi)
            if moved:
                code, _k, _detail, outr, csr = _pathc.cartesian_points_cs(Sn, kin_parent, kin_geom, prm, no_geo,
                                                                          grid_s, grid_q)
                if code != 0:
                    return code, False, shp, math.nan, math.nan, tau, z1, z2, 0, 0, False
                n_path += Sn.size
                Su = Sn
            code, dynr = _kernels.path_dynamics_many(dyn_parent, dyn_geom, drive, outr[0], outr[1], outr[2], csr)
            if code != 0:
                return -1, False, shp, math.nan, math.nan, tau, z1, z2, 0, 0, False
            n_dt += Su.size
            xs, xph, XM, XB, XD, XE = reversal_rows(Su, J, inv, dynr[0], dynr[1], dynr[2], dynr[4], dynr[3], cpos, cneg,
                                                    shp[I_SA], shp[I_SC])
        else:
            xs, xph = z1, np.empty(0, np.int64)
            XM, XB, XD, XE = z2, z2, z2, z2
        ok, shp2, est, vr, lim = solve(shp, rs, rph, F1, F2, M, B, D, E, xs, xph, XM, XB, XD, XE, tau, qd, cpos, cneg,
                                       nsub, vmargin, accept, tighten, free_only)
        alls = z1
        allE = z2
        same = False
        if not ok:  # the rows the caller's message names
            alls, _ph, _m, _b, _d, allE = stack_rows(rs, rph, M, B, D, E, xs, xph, XM, XB, XD, XE)
        elif est <= accept and vr <= 1.0 + 1e-12:  # the caller's acceptance: the samples of shp still those of shp2
            same = same_positions(pos, positions(shp2, k, nmin)[0])
        return 0, ok, shp2, est, vr, lim, alls, allE, n_path, n_dt, same


def _sha256(module) -> str:
    with open(module.__file__, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


_build(_sha256(_core) + _sha256(_pathc) + _sha256(_kernels))
