"""The joint-speed bound without its scratch arrays (task roots, issue 13 item 4; task guar):
``_dense.speed_bound`` and ``_dense.speed_caps`` (one pass, ``_dense._speed_scan``) take the points of the former
array-building kernel (``_speed_points`` below, the reference) as they find them; they must equal, float for float,
the maximum ratio and the caps over those points as ``_speed_points`` returns them; and
``_dense.knot_rows`` (rows counted first, the arrays made at their size) must give the rows of its rule — per phase
its start, the knots strictly inside, its end; f', f'' of the knots, of s_a and s_c from their own arrays."""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import pytest

from pitom.planning import _dense

pytestmark = pytest.mark.portable


@nb.njit(cache=False)
def _speed_points(sh, rs, rph, DQ, DDQ, qd, nsub, vmargin):
    """The former kernel of the speed bound's points (before _dense._speed_scan), the reference: points (s, phase,
    |f'_i| bound, joint) at which the joint speed (5.5) is constrained: every sample row (exact f') and, inside every interval between consecutive rows of a phase, the sub-samples of the
    cubic Hermite of f'_i (plus its error estimate) with the largest value refined by Newton's method on
    ṡ²·H² for the TVP sh. Returns arrays (s, ph, F, joint) of the points whose speed ratio is ≥ 0.9."""
    R_, dof = DQ.shape
    cap = R_ * dof * (nsub + 3) + 8
    Ss = np.empty(cap)
    Ph = np.empty(cap, np.int64)
    Fv = np.empty(cap)
    Jn = np.empty(cap, np.int64)
    n = 0
    for r in range(R_):
        u = max(_dense._u_at(sh, rph[r], rs[r])[0], 0.0)
        for i in range(dof):
            F = abs(DQ[r, i])
            if math.sqrt(u) * F >= 0.9 * qd[i]:
                Ss[n], Ph[n], Fv[n], Jn[n] = rs[r], rph[r], F, i
                n += 1
    for r in range(R_ - 1):
        if rph[r + 1] != rph[r]:
            continue
        h = rs[r + 1] - rs[r]
        if h <= 0.0:
            continue
        ph = rph[r]
        for i in range(dof):
            g0, g1, m0, m1 = DQ[r, i], DQ[r + 1, i], DDQ[r, i], DDQ[r + 1, i]
            # Hermite error h⁴/384·|g''''| with g'''' ≈ the jump of H''' to the neighbouring intervals / h
            d3 = (12 * (g0 - g1) + 6 * h * (m0 + m1)) / (h * h * h)
            # f' is the path's: the neighbouring intervals in s, in any phase. Intervals shorter than
            # 1e-3·h are skipped: their H''' is rounding, 12 ε|f'|/h_q³ (a first ramp of 2.3e-9 next to a
            # cruise of 0.016 gave a margin 5e3 × |f'| and lowered a planar2 blend by λ = 1.9e-4)
            jump = 0.0
            for step in (-1, 1):
                q = r + step
                while 0 <= q and q + 1 < R_ and not rs[q + 1] - rs[q] >= 1e-3 * h:
                    q += step
                if 0 <= q and q + 1 < R_:
                    hq = rs[q + 1] - rs[q]
                    d3q = (12 * (DQ[q, i] - DQ[q + 1, i]) + 6 * hq * (DDQ[q, i] + DDQ[q + 1, i])) / (hq * hq * hq)
                    jump = max(jump, abs(d3q - d3))
            marg = 8.0 * h * h * h * jump / 384.0 + vmargin * max(abs(g0), abs(g1))  # 4 x the estimate
            umax = max(_dense._u_at(sh, ph, rs[r])[0], _dense._u_at(sh, ph, rs[r + 1])[0], 0.0)  # u is linear on a phase
            if umax * (max(abs(g0), abs(g1)) + _dense._chord_dev(g0, g1, m0, m1, h) + marg) ** 2 < 0.81 * qd[i] * qd[i]:
                continue  # below 0.9 × the limit on the whole interval
            best, tb = -1.0, 0.0
            for j in range(1, nsub + 1):
                t = j / (nsub + 1)
                H = _dense._hermite(g0, g1, m0, m1, h, t)[0]
                u = max(_dense._u_at(sh, ph, rs[r] + t * h)[0], 0.0)
                val = u * (abs(H) + marg) ** 2
                if val > best:
                    best, tb = val, t
            if best < 0.81 * qd[i] * qd[i]:
                continue
            t = tb
            for _ in range(6):  # Newton on d/ds (u G²) = 0, G = |H| + marg
                H, H1, H2 = _dense._hermite(g0, g1, m0, m1, h, t)
                sg = 1.0 if H >= 0 else -1.0
                G, G1, G2 = abs(H) + marg, sg * H1, sg * H2
                u, du, _ = _dense._u_at(sh, ph, rs[r] + t * h)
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
                H = _dense._hermite(g0, g1, m0, m1, h, t_)[0]
                if n < cap:
                    Ss[n], Ph[n], Fv[n], Jn[n] = rs[r] + t_ * h, ph, abs(H) + marg, i
                    n += 1
    return Ss[:n].copy(), Ph[:n].copy(), Fv[:n].copy(), Jn[:n].copy()


def _reference_caps(sh, rs, rph, DQ, DDQ, qd, nsub, vmargin):
    """speed_caps as it was: the caps over the points of _speed_points."""
    S, Ph, F, Jn = _speed_points(sh, rs, rph, DQ, DDQ, qd, nsub, vmargin)
    lam = w2 = math.inf
    fixed_ok = True
    for n in range(S.size):
        if F[n] <= 0.0:
            continue
        i = Jn[n]
        lim = qd[i] / F[n]
        u = max(_dense._u_at(sh, Ph[n], S[n])[0], 0.0)
        if u > 0.0:
            lam = min(lam, lim / math.sqrt(u))
        rho, beta = _dense._rho_beta(sh, Ph[n], S[n]) if Ph[n] == 1 or (Ph[n] == 0 and sh[5] > 0) or \
            (Ph[n] == 2 and sh[6] < 1) else (0.0, u)
        if rho > 0.0:
            w2 = min(w2, (lim * lim - beta) / rho)
        elif beta > lim * lim * (1.0 + 1e-12):
            fixed_ok = False
    wcap = math.sqrt(w2) if (fixed_ok and w2 >= 0.0) else (math.inf if fixed_ok and w2 == math.inf else math.nan)
    return lam, wcap


def _reference_bound(sh, rs, rph, DQ, DDQ, qd, nsub):
    """speed_bound as it was: the rows, then every point of _speed_points (vmargin 0)."""
    vr = 0.0
    for r in range(rs.size):
        sd = math.sqrt(max(_dense._u_at(sh, rph[r], rs[r])[0], 0.0))
        for i in range(DQ.shape[1]):
            vr = max(vr, sd * abs(DQ[r, i]) / qd[i])
    S, Ph, F, Jn = _speed_points(sh, rs, rph, DQ, DDQ, qd, nsub, 0.0)
    for n in range(S.size):
        vr = max(vr, math.sqrt(max(_dense._u_at(sh, Ph[n], S[n])[0], 0.0)) * F[n] / qd[Jn[n]])
    return vr, S.size


def _reference_rows(ks, kd, kdd, s_a, fa, fa2, s_c, fc, fc2):
    rs, rph, F1, F2 = [], [], [], []
    for ph, (a, b) in enumerate(((0.0, s_a), (s_a, s_c), (s_c, 1.0))):
        if not b > a:
            continue
        xs = [a] + [k for k in ks if a < k < b] + [b]
        for x in xs:
            rs.append(x)
            rph.append(ph)
            if x == s_a and 0.0 < s_a < 1.0:
                F1.append(fa), F2.append(fa2)
            elif x == s_c and 0.0 < s_c < 1.0:
                F1.append(fc), F2.append(fc2)
            elif x in ks and x not in (0.0, 1.0):
                j = list(ks).index(x)
                F1.append(kd[j]), F2.append(kdd[j])
            else:
                j = 0 if x <= 0.0 else ks.size - 1
                F1.append(kd[j]), F2.append(kdd[j])
    return np.array(rs), np.array(rph), np.array(F1), np.array(F2)


@pytest.mark.parametrize("seed", range(4))
def test_knot_rows_and_speed_bound_as_before(seed):
    rng = np.random.default_rng(seed)
    n_points = 0
    for _ in range(150):
        K = int(rng.integers(2, 12))
        ks = np.r_[0.0, np.sort(rng.uniform(0, 1, K - 2)), 1.0]
        dof = int(rng.integers(1, 7))
        kd = rng.normal(size=(K, dof)) * rng.uniform(0.1, 3)
        kdd = rng.normal(size=(K, dof)) * rng.uniform(0.1, 30)
        choice = rng.integers(0, 4)
        s_a, s_c = np.sort(rng.uniform(0, 1, 2))
        if choice == 1:
            s_a = 0.0
        elif choice == 2:
            s_c = 1.0
        elif choice == 3:
            s_c = s_a = float(ks[int(rng.integers(0, K))])  # on a knot, no cruise
        fa, fa2, fc, fc2 = (rng.normal(size=dof) for _ in range(4))
        rows = _dense.knot_rows(ks, kd, kdd, s_a, fa, fa2, s_c, fc, fc2)
        ref = _reference_rows(ks, kd, kdd, s_a, fa, fa2, s_c, fc, fc2)
        for got, want in zip(rows, ref):
            assert got.shape == want.shape and np.array_equal(got, want)
        rs, rph, F1, F2 = rows
        qd = rng.uniform(0.5, 3, dof)
        v = rng.uniform(0.1, 4)
        sd0, sdf = rng.uniform(0, v), rng.uniform(0, v)
        a1 = (v * v - sd0 * sd0) / (2 * s_a) if s_a > 0 else 0.0
        a2 = (sdf * sdf - v * v) / (2 * (1 - s_c)) if s_c < 1 else 0.0
        sh = np.array([sd0, sdf, a1, a2, v, s_a, s_c])
        for scale in (1.0, rng.uniform(0.2, 1.5)):  # limits near the speeds: the sub-sample and Newton branches
            qs = qd * scale * v
            want, npts = _reference_bound(sh, rs, rph, F1, F2, qs, 16)
            assert _dense.speed_bound(sh, rs, rph, F1, F2, qs, 16) == want
            for vm in (0.0, 1e-10):
                got, ref = _dense.speed_caps(sh, rs, rph, F1, F2, qs, 16, vm), _reference_caps(sh, rs, rph, F1, F2, qs, 16, vm)
                assert all(a == b or (a != a and b != b) for a, b in zip(got, ref)), (got, ref)
            n_points += npts
    assert n_points > 1000  # the interval points (not only the rows) were compared
