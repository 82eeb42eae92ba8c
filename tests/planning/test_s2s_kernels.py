"""Task s2s (issue 13 item 4): two kernels of the thesis-mode driver made cheaper without changing a float.

* ``_core.knot_pass``: the tangent-peak check's predicted ṡ_max (5.7) at its 31 points per interval,
  min_i q̇_max,i / |H_i|, with one division per point instead of one per joint (the smallest rounded quotient is
  the rounded quotient of the exactly smallest: rounding is monotone; the joint found by products where they are
  sure). Against the former loop (every quotient), compiled here by the same compiler: the same status, ṡ_max at
  the knots, interval and new knot on seeded inputs, on exact and 1-ulp ties between joints, on zero and tiny
  |H|, and on dips put at the insertion threshold (1 + DIP_TOL) to the last bit of a scale of f'' (which leaves
  the knot values alone), where a pred off by one unit in the last place changes the answer (half of them with
  two joints one unit in the last place apart: the near ties the quotients, not the products, must decide). A pred
  one unit off fails 38 of the 40 threshold cases; the near-tie branch itself is not shown necessary here (with the
  products deciding every tie these cases pass too: the products of two 1-ulp-apart q̇_max by one |H| keep their
  order or round equal, as the quotients do) — it is what the monotonicity argument needs, kept for it.
* ``_core._failing_row``: the row ``last`` first, then the rows in flat order by two loops (no division per row):
  the same index as the former single loop on seeded row sets of both kinds.
"""

from __future__ import annotations

import numba as nb
import numpy as np
import pytest

from pitom.planning import _core, _driver

PB, PT = _driver._PB, _driver._PT


@nb.njit(cache=False, error_model="numpy")  # as the kernels: x / 0 is inf
def _knot_pass_ref(s_arr, q, dq, ddq, qd, basis, tau):
    """The former knot_pass (every quotient of the dip check computed), for the comparison."""
    K, dof = dq.shape
    for k in range(K):
        for i in range(dof):
            if not (np.isfinite(q[k, i]) and np.isfinite(dq[k, i]) and np.isfinite(ddq[k, i])):
                return 2, np.empty(0), k, s_arr[k], np.nan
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
        return 3, v_arr, -1, 0.0, np.nan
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
            if depth < best or (k == 0 and j == 0):
                best, bk, bj = depth, k, j
    if best * (1.0 + _core.DIP_TOL) < 1.0:
        return 1, v_arr, bk, s_arr[bk] + tau[bj] * (s_arr[bk + 1] - s_arr[bk]), best
    worst = _core.CHORD_TOL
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
        return 0, v_arr, -1, 0.0, best
    return 1, v_arr, bk, 0.5 * (s_arr[bk] + s_arr[bk + 1]), best


def _same(args):
    got = _core.knot_pass(*args, PB, PT)
    ref = _knot_pass_ref(*args, PB, PT)
    assert got[0] == ref[0] and got[2] == ref[2]
    assert got[1].tolist() == ref[1].tolist()
    assert got[3] == ref[3] or (np.isnan(got[3]) and np.isnan(ref[3]))
    return ref


def _case(rng, K, dof):
    s = np.linspace(0.0, 1.0, K)
    q = np.cumsum(rng.normal(size=(K, dof)), axis=0) * 0.2
    dq = rng.normal(size=(K, dof)) * 10.0 ** rng.uniform(-2, 1, size=(1, dof))
    ddq = rng.normal(size=(K, dof)) * 10.0 ** rng.uniform(-2, 2, size=(1, dof))
    qd = rng.uniform(0.5, 10.0, size=dof)
    return s, q, dq, ddq, qd


def test_knot_pass_equals_the_former_loop_on_seeded_inputs():
    rng = np.random.default_rng(2612)
    dips = 0
    for n in range(3000):
        K, dof = int(rng.integers(2, 9)), int(rng.integers(1, 8))
        s, q, dq, ddq, qd = _case(rng, K, dof)
        kind = n % 4
        if kind == 1 and dof > 1:  # exact ties: joint 1 the double of joint 0 in f' and q̇_max (a ×2 is exact)
            dq[:, 1], ddq[:, 1], qd[1] = 2.0 * dq[:, 0], 2.0 * ddq[:, 0], 2.0 * qd[0]
        elif kind == 2 and dof > 1:  # ties to one unit in the last place
            dq[:, 1], ddq[:, 1] = dq[:, 0], ddq[:, 0]
            qd[1] = np.nextafter(qd[0], np.inf if n % 8 == 2 else -np.inf)
        elif kind == 3:  # a joint whose Hermite vanishes or is tiny at some points (f' ≡ 0 or 1e-300 there)
            i = int(rng.integers(dof))
            dq[:, i] = 0.0
            ddq[:, i] = 0.0 if n % 8 == 3 else 1e-300
            dq[0, i] = 1.0  # (a finite ṡ_max at the knots needs one non-zero tangent per knot: another joint's)
        ref = _same((s, q, dq, ddq, qd))
        dips += ref[0] == 1
    assert dips > 100  # the set reaches the insertion


@pytest.mark.parametrize("seed", range(40))
def test_knot_pass_equals_the_former_loop_at_the_dip_threshold(seed):
    """A scale c of f'' moves the interior Hermite values (not ṡ_max at the knots): bisected to the last bit where
    the former loop's dip test best·(1 + DIP_TOL) < 1 switches, both sides of it give the same answers."""
    rng = np.random.default_rng(9000 + seed)
    K, dof = int(rng.integers(3, 7)), int(rng.integers(2, 7))
    s, q, dq, ddq0, qd = _case(rng, K, dof)
    if seed >= 20:  # joint 1 a copy of joint 0 with q̇_max one unit in the last place lower: a near tie at every point
        dq[:, 1], ddq0[:, 1], qd[1] = dq[:, 0], ddq0[:, 0], np.nextafter(qd[0], -np.inf)
    q = np.zeros((K, dof))  # no chord deviation check beyond the dip: q from the Hermite's own integral
    for k in range(K - 1):
        h = s[k + 1] - s[k]
        q[k + 1] = q[k] + h * 0.5 * (dq[k] + dq[k + 1]) + h * h * (ddq0[k] - ddq0[k + 1]) / 12.0

    def dip(c):
        return _knot_pass_ref(s, q, dq, c * ddq0, qd, PB, PT)[4] * (1.0 + _core.DIP_TOL) < 1.0

    lo, hi = 0.0, 1.0
    while not dip(hi) and hi < 1e8:
        hi *= 4.0
    if not dip(hi) or dip(lo):
        pytest.skip("no dip threshold along this scale")
    for _ in range(2000):  # to adjacent floats
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        lo, hi = (lo, mid) if dip(mid) else (mid, hi)
    for c in (lo, hi, np.nextafter(lo, -np.inf), np.nextafter(hi, np.inf)):
        _same((s, q, dq, c * ddq0, qd))


@nb.njit(cache=False, error_model="numpy")  # as the kernels: x / 0 is inf
def _failing_row_ref(kind, A, B, C, al, be, tau, x, last):
    """The former _failing_row (one loop over the flat indices, the row ``last`` first)."""
    K, dof = A.shape
    for f in range(-1, K * dof):
        idx = last if f < 0 else f
        k, i = idx // dof, idx % dof
        if not abs(_core._row_value(kind, A, B, C, al, be, k, i, x)[0]) <= tau[i] * (1.0 + 1e-12):
            return idx
    return -1


def test_failing_row_equals_the_former_loop():
    rng = np.random.default_rng(77)
    found = 0
    for n in range(4000):
        K, dof = int(rng.integers(1, 12)), int(rng.integers(1, 8))
        A, B, C = (rng.normal(size=(K, dof)) for _ in range(3))
        al, be = rng.uniform(0, 1, size=(K, dof)), rng.uniform(0, 1, size=(K, dof))
        tau = rng.uniform(0.5, 3.0, size=dof)
        x = float(rng.uniform(0, 2))
        last = int(rng.integers(K * dof))
        for kind in (_core._QUAD, _core._SPEED):
            got = _core._failing_row(kind, A, B, C, al, be, tau, x, last)
            assert got == _failing_row_ref(kind, A, B, C, al, be, tau, x, last)
            found += got >= 0
    assert found > 1000
