"""The dynamic input shaper (4.36) against the multi-mode ZV (4.21) on the linear link model (4.2),
thesis Section 4.2.1 and Figure 4.5.

Linear locked-motor link model (4.2), M_r constant (a rest pose), motors following q_m^d / r:

    M_r q̈_r + K q_r = K r⁻¹ q_m^d                                                    (4.2)
    G(jω) = (K − ω² M_r)⁻¹ K        (r⁻¹ q_m^d → q_r)                               (4.3)

Multi-mode ZV (4.21): the reference is shaped by the scalar H_ZV(jω) = Π_i ½(1 + e^{−jωT_z,i})
(one per mode, T_z,i = 1/(2 f_i)), so r⁻¹q_m^d = H_ZV q_r^d and T_ZV(jω) = G(jω) H_ZV(jω): the
zeros of H_ZV cancel the poles of G, at the price of the delay Σ T_z,i (4.38).

Dynamic input shaper (4.36): the motor reference (4.29) of the elastic feedforward, linearized
(C_r, G left out, M_r constant), r⁻¹ q_m^d = q_r^d + K⁻¹ M_r q̈_r^d, i.e.

    H_dyn(jω) = I − ω² K⁻¹ M_r                                                        (4.36)
    T_dyn(jω) = G(jω) H_dyn(jω) = (K − ω²M_r)⁻¹ K (I − ω²K⁻¹M_r) = I                   (4.37)

— every mode cancelled at once with no delay and no phase lag. H_dyn is not proper (|H| ∝ ω²); the
thesis makes it proper with a double SMA H_s(jω) (Figure 4.5: "bandwidth 50 Hz"), so that
T = H_s(jω) I: the phase lag is the double SMA's linear phase, −ω(T_1 + T_2)/2.

The elastic feedforward itself lives in :mod:`pitom.control.feedforward` (for the nonlinear
model); here the transfer functions are computed directly from (4.2)/(4.36) for a given M_r, K,
and :func:`link_motion` integrates (4.2) exactly for a piecewise-linear motor reference (first-
order hold, matrix exponential), for the time-domain comparison.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from .base import check_positive, finite_array
from .errors import ShapingError


def _model(mass, stiffness, where: str) -> tuple[np.ndarray, np.ndarray]:
    m = finite_array(mass, where, "mass")
    if m.ndim != 2 or m.shape[0] != m.shape[1] or m.shape[0] == 0:
        raise ShapingError(f"{where}: mass must be a square (n, n) matrix M_r [kg·m²], got shape {m.shape}")
    k = finite_array(stiffness, where, "stiffness")
    if k.ndim == 1:
        k = np.diag(k)
    if k.shape != m.shape:
        raise ShapingError(f"{where}: stiffness must be (n,) or (n, n) with n = {m.shape[0]}, got shape {k.shape}")
    if not np.allclose(m, m.T, rtol=1e-12, atol=0.0) or np.linalg.eigvalsh(m).min() <= 0.0:
        raise ShapingError(f"{where}: mass M_r must be symmetric positive definite")
    if np.linalg.eigvalsh(0.5 * (k + k.T)).min() <= 0.0:
        raise ShapingError(f"{where}: stiffness K must be positive definite")
    return m, k


def _omega(f_hz, where: str) -> np.ndarray:
    f = np.atleast_1d(finite_array(f_hz, where, "f_hz"))
    if f.ndim != 1:
        raise ShapingError(f"{where}: f_hz must be a scalar or 1-D, got shape {f.shape}")
    return 2.0 * np.pi * f


def natural_frequencies(mass, stiffness) -> np.ndarray:
    """Locked-motor natural frequencies [Hz] of (4.2), the roots of (4.8) K x = ω² M_r x, ascending."""
    m, k = _model(mass, stiffness, "natural_frequencies")
    return np.sqrt(sla.eigh(k, m, eigvals_only=True)) / (2.0 * np.pi)


def link_response(mass, stiffness, f_hz) -> np.ndarray:
    """G(jω) = (K − ω² M_r)⁻¹ K (4.3), shape (N, n, n), from r⁻¹ q_m^d to q_r at ``f_hz`` [Hz]
    (singular at the natural frequencies: there it is inf/nan)."""
    m, k = _model(mass, stiffness, "link_response")
    w = _omega(f_hz, "link_response")
    out = np.empty((w.size,) + m.shape, dtype=complex)
    for i, wi in enumerate(w):
        out[i] = np.linalg.solve(k - wi * wi * m, k)
    return out


def dynamic_shaper_response(mass, stiffness, f_hz, *, smoothing=None) -> np.ndarray:
    """H_dyn(jω) = I − ω² K⁻¹ M_r (4.36), shape (N, n, n) (real: zero phase). With ``smoothing``
    (a :class:`pitom.shaping.Filter`, e.g. the double SMA that makes it proper) multiplied by its
    design response H_s(jω) (scalar, the same filter on every joint)."""
    m, k = _model(mass, stiffness, "dynamic_shaper_response")
    w = _omega(f_hz, "dynamic_shaper_response")
    kinv_m = np.linalg.solve(k, m)
    h = np.eye(m.shape[0])[None] - (w * w)[:, None, None] * kinv_m[None]    # (4.36)
    h = h.astype(complex)
    if smoothing is not None:
        h = h * np.asarray(smoothing.design_frequency_response(w / (2.0 * np.pi)))[:, None, None]
    return h


def scalar_shaper_response(shaper, f_hz, n: int) -> np.ndarray:
    """A scalar reference filter (e.g. :class:`~pitom.shaping.MultiModeZv`, (4.21)) on every joint:
    H(jω) I, shape (N, n, n), from its design response."""
    w = _omega(f_hz, "scalar_shaper_response")
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ShapingError(f"scalar_shaper_response: n must be a positive integer, got {n!r}")
    return np.asarray(shaper.design_frequency_response(w / (2.0 * np.pi)))[:, None, None] * np.eye(n)[None]


def shaped_response(mass, stiffness, f_hz, shaping) -> np.ndarray:
    """T(jω) = G(jω) H(jω) (Figure 4.5(b)), shape (N, n, n): ``shaping`` is the (N, n, n) array of
    :func:`dynamic_shaper_response` or :func:`scalar_shaper_response` at the same ``f_hz``. Computed
    as (K − ω²M_r)⁻¹ K H, so that the product is exact where G alone is singular only if H cancels
    it (use frequencies off the natural frequencies for the ZV)."""
    m, k = _model(mass, stiffness, "shaped_response")
    w = _omega(f_hz, "shaped_response")
    h = np.asarray(shaping, dtype=complex)
    if h.shape != (w.size,) + m.shape:
        raise ShapingError(f"shaped_response: shaping must have shape {(w.size,) + m.shape}, got {h.shape}")
    out = np.empty_like(h)
    for i, wi in enumerate(w):
        out[i] = np.linalg.solve(k - wi * wi * m, k @ h[i])
    return out


def phase_delay(response, f_hz) -> np.ndarray:
    """−∠T / ω [s] of the diagonal of a (N, n, n) response at ``f_hz`` [Hz] (> 0), unwrapped along
    f: the lag a sinusoid of that frequency sees (0 for the ideal dynamic shaper)."""
    w = _omega(f_hz, "phase_delay")
    if np.any(w <= 0.0):
        raise ShapingError("phase_delay: frequencies must be > 0")
    r = np.asarray(response)
    if r.ndim != 3 or r.shape[0] != w.size or r.shape[1] != r.shape[2]:
        raise ShapingError(f"phase_delay: response must be (N = {w.size}, n, n), got shape {r.shape}")
    d = np.diagonal(r, axis1=1, axis2=2)
    return -np.unwrap(np.angle(d), axis=0) / w[:, None]


def dynamic_shaper_reference(mass, stiffness, q, qdd) -> np.ndarray:
    """Time-domain (4.36)/(4.29) on the linear model: r⁻¹ q_m^d = q^d + K⁻¹ M_r q̈^d, for q^d, q̈^d
    (N, n) [rad, rad/s²] (e.g. from :meth:`DoubleSma.derivatives`)."""
    m, k = _model(mass, stiffness, "dynamic_shaper_reference")
    q = finite_array(q, "dynamic_shaper_reference", "q")
    qdd = finite_array(qdd, "dynamic_shaper_reference", "qdd")
    if q.ndim != 2 or q.shape != qdd.shape or q.shape[1] != m.shape[0]:
        raise ShapingError(f"dynamic_shaper_reference: q and qdd must both be (N, {m.shape[0]}), got {q.shape}, {qdd.shape}")
    return q + np.linalg.solve(k, m @ qdd.T).T


def link_motion(mass, stiffness, period: float, motor_reference) -> tuple[np.ndarray, np.ndarray]:
    """Integrate (4.2) M_r q̈ + K q = K u for the motor reference u = r⁻¹ q_m^d (N, n) [rad] sampled
    every ``period`` [s] and linear in between (first-order hold: exact for that input, by the
    matrix exponential), from rest at u[0]. Returns (q (N, n) [rad], q̇ (N, n) [rad/s]) at the
    samples (undamped, as (4.2))."""
    m, k = _model(mass, stiffness, "link_motion")
    T = check_positive("period", period, "link_motion")
    u = finite_array(motor_reference, "link_motion", "motor_reference")
    n = m.shape[0]
    if u.ndim != 2 or u.shape[1] != n or u.shape[0] < 2:
        raise ShapingError(f"link_motion: motor_reference must be (N ≥ 2, {n}), got shape {u.shape}")
    minv_k = np.linalg.solve(m, k)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-minv_k, np.zeros((n, n))]])  # x = [q, q̇]
    B = np.vstack([np.zeros((n, n)), minv_k])
    # first-order hold: x_{k+1} = Φ x_k + Γ0 u_k + Γ1 (u_{k+1} − u_k)
    big = np.zeros((4 * n, 4 * n))
    big[: 2 * n, : 2 * n] = A * T
    big[: 2 * n, 2 * n : 3 * n] = B * T
    big[2 * n : 3 * n, 3 * n :] = np.eye(n)
    E = sla.expm(big)
    Phi, G0, G1 = E[: 2 * n, : 2 * n], E[: 2 * n, 2 * n : 3 * n], E[: 2 * n, 3 * n :]
    x = np.concatenate([u[0], np.zeros(n)])
    out = np.empty((u.shape[0], 2 * n))
    out[0] = x
    for i in range(u.shape[0] - 1):
        x = Phi @ x + G0 @ u[i] + G1 @ (u[i + 1] - u[i])
        out[i + 1] = x
    return out[:, :n], out[:, n:]


__all__ = [
    "dynamic_shaper_reference",
    "dynamic_shaper_response",
    "link_motion",
    "link_response",
    "natural_frequencies",
    "phase_delay",
    "scalar_shaper_response",
    "shaped_response",
]
