"""Task s2s (issue 13 item 4): ``_core._failing_row`` (the row test of the (5.24)/(5.27) solves' descent and scan)
tests the row ``last`` first, then the rows in flat order by two loops, without an integer division per row: the
same index as the former single loop over the flat indices, on seeded row sets of both kinds."""

from __future__ import annotations

import numba as nb
import numpy as np

from pitom.planning import _core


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
