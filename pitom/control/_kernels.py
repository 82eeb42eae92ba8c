"""Compiled servo-rate arithmetic (numba), kept apart so the controllers stay readable."""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True)
def pd_polynomial(coef, tau, q_m, qd_m):
    """u = A + τ(B + τC) − K̄_p q_m − K_v q̇_m with coef rows (A, B, C, K̄_p, K_v), shape (5, n):
    the cascaded PD (3.9) on a Taylor-interpolated reference plus its feedforward, see
    :meth:`pitom.control.pd.CascadedPD.command`."""
    n = q_m.shape[0]
    u = np.empty(n)
    for i in range(n):
        u[i] = coef[0, i] + tau * (coef[1, i] + tau * coef[2, i]) - coef[3, i] * q_m[i] - coef[4, i] * qd_m[i]
    return u
