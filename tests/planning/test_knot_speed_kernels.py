"""The thesis mode's joint-speed bound without its scratch arrays (task roots, issue 13 item 4):
``_dense.speed_bound`` takes the speed ratios of :func:`_dense._speed_points`' points as it finds them; it must
equal, float for float, the maximum over the rows and over those points as ``_speed_points`` returns them; and
``_dense.knot_rows`` (rows counted first, the arrays made at their size) must give the rows of its rule — per phase
its start, the knots strictly inside, its end; f', f'' of the knots, of s_a and s_c from their own arrays."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pitom.planning import _dense

pytestmark = pytest.mark.portable


def _reference_bound(sh, rs, rph, DQ, DDQ, qd, nsub):
    """speed_bound as it was: the rows, then every point of _speed_points (vmargin 0)."""
    vr = 0.0
    for r in range(rs.size):
        sd = math.sqrt(max(_dense._u_at(sh, rph[r], rs[r])[0], 0.0))
        for i in range(DQ.shape[1]):
            vr = max(vr, sd * abs(DQ[r, i]) / qd[i])
    S, Ph, F, Jn = _dense._speed_points(sh, rs, rph, DQ, DDQ, qd, nsub, 0.0)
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
            n_points += npts
    assert n_points > 1000  # the interval points (not only the rows) were compared
