"""Scalar evaluations of a compiled Cartesian segment are memoized per segment (the motion planner asks for the
same ends and cuts several times per arrival): a repeated s gives the values of a fresh evaluation, as new arrays
(a caller writing into them does not change the next answer), and the memo does not outlive a change of the
segment's branch or construction grid (check_dense restores both)."""

from __future__ import annotations

import numpy as np

import pitom
from pitom.path import CartesianLine


def _line():
    r = pitom.load_robot("puma560")
    q = np.array(r.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])
    X0 = r.fk(q)
    X1 = X0.copy()
    X1[:3, 3] += [0.08, 0.02, 0.0]
    return CartesianLine(r, X0, X1, q, lazy_check=True)


def test_memoized_scalar_evaluation_equals_a_fresh_one_and_returns_new_arrays():
    seg = _line()
    assert seg._prm is not None  # the compiled route (the memo's)
    for s in (0.0, 0.37, 1.0):
        first = seg.evaluate(s)
        fresh = seg._compiled_eval(np.array([s]), True)
        for a, b in zip(first, fresh):
            np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-15)
        for a in first:
            a[:] = np.nan  # the caller's arrays are its own
        again = seg.evaluate(s)
        for a, b in zip(again, fresh):
            np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-15)
        # the array route (not memoized) agrees
        arr = seg.evaluate(np.array([s, 0.5]))
        np.testing.assert_allclose(arr[1][0], again[1], rtol=0.0, atol=1e-12)


def test_memo_survives_the_dense_check_unchanged():
    seg = _line()
    before = [a.copy() for a in seg.evaluate(0.6)]
    seg.check_dense()  # runs the construction check on 201 points, then restores the grid and the branch
    after = seg.evaluate(0.6)
    fresh = seg._compiled_eval(np.array([0.6]), True)
    for a, b, c in zip(before, after, fresh):
        np.testing.assert_allclose(a, c, rtol=0.0, atol=1e-15)
        np.testing.assert_allclose(b, c, rtol=0.0, atol=1e-15)
