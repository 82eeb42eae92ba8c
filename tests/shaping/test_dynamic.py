"""The dynamic input shaper (4.36) against the multi-mode ZV (4.21) on the two-mode linear model
(4.2) of Figure 4.2 (planar2 at home: modes 10.0 and 21.5 Hz) — Figure 4.5 (review finding 2)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pitom
from pitom.robot.modes import locked_motor_modes
from pitom.shaping import DoubleSma, MultiModeZv, ShapingError
from pitom.shaping import dynamic as D


@pytest.fixture(scope="module")
def model():
    r = pitom.load_robot("planar2")
    q0 = r.configuration("home")
    return r, q0, r.link_mass_matrix(q0), r.drive.stiffness


F = np.linspace(0.5, 100.0, 1991) + 0.0123  # keeps ≥ 0.01 Hz off the natural frequencies (10.0, 21.5 Hz)
SMA50 = 0.3189 / 50.0  # double SMA with −3 dB at 50 Hz (Figure 4.5's "bandwidth 50 Hz"), 2 × 6.38 ms


def test_modes_are_those_of_4_8(model):
    r, q0, M, K = model
    np.testing.assert_allclose(D.natural_frequencies(M, K), locked_motor_modes(r, q0).frequencies, rtol=1e-12)
    np.testing.assert_allclose(D.natural_frequencies(M, K), [10.0, 21.5], atol=1e-4)


def test_ideal_dynamic_shaper_cancels_every_mode_without_delay(model):
    """(4.37): T = G H_dyn = I at every frequency (zero phase, no delay); H_dyn = I − ω²K⁻¹M_r is
    real and singular exactly at the natural frequencies (4.8) — its 'zeros' sit where G's poles are."""
    _, _, M, K = model
    H = D.dynamic_shaper_response(M, K, F)
    T = D.shaped_response(M, K, F, H)
    np.testing.assert_allclose(T, np.broadcast_to(np.eye(2), T.shape), atol=1e-11)
    # independent product of the two responses
    G = D.link_response(M, K, F)
    np.testing.assert_allclose(G @ H, np.broadcast_to(np.eye(2), T.shape), atol=1e-9)
    assert np.max(np.abs(H.imag)) == 0.0
    np.testing.assert_allclose(D.phase_delay(T[:50], F[:50]), 0.0, atol=1e-14)
    w = 2 * np.pi * F
    np.testing.assert_allclose(H - np.eye(2), -(w**2)[:, None, None] * np.linalg.solve(np.diag(K), M), rtol=1e-13)
    for f in D.natural_frequencies(M, K):
        Hf = D.dynamic_shaper_response(M, K, f)[0].real
        assert abs(np.linalg.det(Hf)) < 1e-9 * np.linalg.norm(Hf) ** 2


def test_magnitude_and_phase_lag_against_the_multi_mode_zv(model):
    """Figure 4.5(a): the multi-mode ZV has |H| ≤ 1, zeros at both modes and a linear phase lag of
    Σ T_z,i / 2 = 36.6 ms; the dynamic shaper is not proper — its gain (largest singular value)
    grows as ω² (26.7 at 50 Hz, 109.5 at 100 Hz; ≤ 27.1 with the double SMA) — and with the 50 Hz double SMA that makes it proper its lag is the double SMA's
    (T_1 + T_2)/2 = 6.38 ms, 0.17 × the ZV's. Figure 4.5(b): T_ZV = H_ZV G stays ≤ 1 (the ZV's zeros
    cancel G's poles), T_proper = H_s I."""
    _, _, M, K = model
    fn = D.natural_frequencies(M, K)
    zv = MultiModeZv(1e-4, fn)
    ds = DoubleSma(1e-4, SMA50)
    Hz = D.scalar_shaper_response(zv, F, 2)
    Hd = D.dynamic_shaper_response(M, K, F)
    Hp = D.dynamic_shaper_response(M, K, F, smoothing=ds)
    assert np.max(np.abs(Hz)) <= 1.0 + 1e-12
    assert max(abs(zv.design_frequency_response(f)) for f in fn) < 1e-12
    sv = np.linalg.svd(Hd, compute_uv=False)[:, 0]
    # largest singular value: exactly that of ω²K⁻¹M_r − I, 26.7 at 50 Hz, 109.5 at 100 Hz
    w = 2 * np.pi * np.array([50.0, 100.0])
    A = np.linalg.solve(np.diag(K), M)
    exact = [np.linalg.svd(wi**2 * A - np.eye(2), compute_uv=False)[0] for wi in w]
    got = np.linalg.svd(D.dynamic_shaper_response(M, K, [50.0, 100.0]), compute_uv=False)[:, 0]
    np.testing.assert_allclose(got, exact, rtol=1e-12)
    assert got[0] == pytest.approx(26.67, abs=0.01) and got[1] == pytest.approx(109.46, abs=0.01)
    assert np.all(np.diff(sv[F > 25.0]) > 0)                             # grows above the modes
    sp = np.linalg.svd(Hp, compute_uv=False)[:, 0]
    assert sp.max() < 0.3 * sv.max()                                    # 27.1 vs 109.5: made proper
    Tz = D.shaped_response(M, K, F, Hz)
    Tp = D.shaped_response(M, K, F, Hp)
    assert np.max(np.abs(Tz)) < 1.0
    hs = ds.design_frequency_response(F)
    np.testing.assert_allclose(Tp, hs[:, None, None] * np.eye(2), atol=1e-11)
    low = F < 9.0
    lag_zv = D.phase_delay(Tz[low], F[low])
    lag_p = D.phase_delay(Tp[low], F[low])
    np.testing.assert_allclose(lag_zv, zv.design_delay / 2, rtol=1e-9)   # 36.63 ms, (4.38)/2
    np.testing.assert_allclose(lag_p, SMA50, rtol=1e-9)                  # 6.378 ms
    assert zv.design_delay / 2 == pytest.approx(0.5 * (1 / (2 * fn[0]) + 1 / (2 * fn[1])), rel=1e-12)
    assert SMA50 < 0.18 * zv.design_delay / 2


def _tvp(T, dist=1.0, v=1.0, a=10.0, tail=0.4):
    ta = v / a
    tc = dist / v - ta
    tf = 2 * ta + tc
    t = np.arange(0, tf + tail, T)
    s = np.where(t < ta, 0.5 * a * t**2, np.where(t < ta + tc, 0.5 * a * ta**2 + v * (t - ta),
                 np.where(t < tf, dist - 0.5 * a * (tf - t) ** 2, dist)))
    return t, s, tf


def test_shaped_response_of_the_two_mode_model(model):
    """Time domain on (4.2): a 1 s TVP of the joint reference along (0.3, −0.2) rad. Unshaped, the
    links ring (3.4e-4 rad after the end); the multi-mode ZV removes it (1.2e-6) but the link lags the
    plan by its 36.6 ms group delay (1.10e-2 rad); the dynamic shaper (4.36) on the 50 Hz double
    SMA's output (q + K⁻¹M_r q̈) is followed exactly by the link (2.8e-8 rad, first-order-hold
    error), rings 1.9e-8 after the end, and lags the plan only by the double SMA (2.0e-3 rad)."""
    _, q0, M, K = model
    T = 2e-4
    t, s, tf = _tvp(T)
    qd = q0 + s[:, None] * np.array([0.3, -0.2])
    zv = MultiModeZv(T, D.natural_frequencies(M, K))
    ds = DoubleSma(T, SMA50)

    def after(q, t0):
        return np.max(np.abs(q[t >= t0] - qd[-1]))

    qu, _ = D.link_motion(M, K, T, qd)
    uz = zv.apply(qd)
    qz, _ = D.link_motion(M, K, T, uz)
    der = ds.derivatives(qd, order=2)   # causal: row k is the double SMA output at t_k − 2T
    ud = D.dynamic_shaper_reference(M, K, der[0], der[2])
    qdyn, _ = D.link_motion(M, K, T, ud)
    end_dyn = tf + ds.delay + ds.DERIVATIVE_LAG_SAMPLES * T
    assert after(qu, tf) > 3e-4
    assert after(qz, tf + zv.delay) < 5e-6                  # realized ZV residual 0.4 % at 21.5 Hz
    assert after(qdyn, end_dyn) < 1e-7
    assert np.max(np.abs(qdyn - der[0])) < 1e-7             # the link follows its reference: T = I
    e_zv, e_dyn = np.max(np.abs(qz - qd)), np.max(np.abs(qdyn - qd))
    assert e_zv == pytest.approx(1.10e-2, rel=0.02)
    assert e_dyn < 0.2 * e_zv                               # 2.0e-3 vs 1.1e-2 rad
    assert np.max(np.abs(qz - uz)) > 1e3 * np.max(np.abs(qdyn - der[0]))


def test_link_motion_against_an_ode_solver(model):
    """The first-order-hold integration of (4.2) against DOP853 on the same piecewise-linear input.

    The reference integrates each sample interval [t_k, t_k+1] on its own, where the input is one
    linear function and the right-hand side is smooth (one solve across the kinks of u made DOP853's
    error estimate unreliable there: its error, 1e-9, moved with the step sequence from machine to
    machine). The tolerance is the reference's error bound, not a measured margin:

    * DOP853 accepts a step when the RMS over the 4 states of err_i / (atol + rtol·|x_i|) is ≤ 1,
      so each state's local error is ≤ √4 (atol + rtol·max|x_i|) =: ℓ_i;
    * the error dynamics are those of (4.2) unforced, e(τ) = exp(Aτ) e(0), with A's eigenvalues
      ±iω on the imaginary axis: |exp(Aτ)_ij| ≤ (|V| |V⁻¹|)_ij =: G_ij for every τ (A = V Λ V⁻¹);
    * so the reference's global error is ≤ G (N_steps ℓ), plus the rounding of both methods,
      G (N_samples · 16 ε max|x|) (a few ulps per step of Φx + Γ0u + Γ1Δu and of each DOP853 step).

    Either bound is orders above the errors seen (1e-15 rad, 1e-13 rad/s) and orders below what a
    wrong hold would give (a zero-order hold is off by ~ q̇ T/2 ≈ 1e-3 rad)."""
    _, q0, M, K = model
    T = 1e-3
    t = np.arange(0.0, 0.3, T)
    rng = np.random.default_rng(3)
    u = q0 + np.cumsum(rng.normal(0, 1e-3, (t.size, 2)), axis=0)
    q, qd = D.link_motion(M, K, T, u)
    minv_k = np.linalg.solve(M, np.diag(K))
    rtol, atol = 1e-13, 1e-15
    x = np.concatenate([u[0], [0.0, 0.0]])
    ref, n_steps = [x], 0
    for k in range(t.size - 1):
        slope = (u[k + 1] - u[k]) / T

        def rhs(tt, y, k=k, slope=slope):
            return np.concatenate([y[2:], minv_k @ (u[k] + (tt - t[k]) * slope - y[:2])])

        sol = solve_ivp(rhs, (t[k], t[k + 1]), x, method="DOP853", rtol=rtol, atol=atol)
        assert sol.success
        x = sol.y[:, -1]
        ref.append(x)
        n_steps += sol.t.size - 1
    ref = np.array(ref)
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-minv_k, np.zeros((2, 2))]])
    lam, V = np.linalg.eig(A)
    assert np.abs(lam.real).max() <= 1e-9 * np.abs(lam).max()  # undamped: the bound G holds for all τ
    G = np.abs(V) @ np.abs(np.linalg.inv(V))
    x_max = np.abs(ref).max(axis=0)
    local = np.sqrt(4.0) * (atol + rtol * x_max)
    rounding = 16.0 * np.finfo(float).eps * x_max
    bound = G @ (n_steps * local + t.size * rounding)
    assert bound[:2].max() < 1e-6 and bound[2:].max() < 1e-4  # the bound is sharp enough to mean something
    assert np.all(np.abs(q - ref[:, :2]) <= bound[:2])
    assert np.all(np.abs(qd - ref[:, 2:]) <= bound[2:])


def test_bad_inputs(model):
    _, _, M, K = model
    with pytest.raises(ShapingError, match="square"):
        D.dynamic_shaper_response(np.ones(3), K, 1.0)
    with pytest.raises(ShapingError, match="stiffness"):
        D.link_response(M, [1.0, 2.0, 3.0], 1.0)
    with pytest.raises(ShapingError, match="positive definite"):
        D.link_response(-M, K, 1.0)
    with pytest.raises(ShapingError, match="f_hz"):
        D.dynamic_shaper_response(M, K, "a")
    with pytest.raises(ShapingError, match="shaping must have shape"):
        D.shaped_response(M, K, [1.0, 2.0], np.zeros((1, 2, 2)))
    with pytest.raises(ShapingError, match="motor_reference"):
        D.link_motion(M, K, 1e-3, np.zeros((5, 3)))
    with pytest.raises(ShapingError, match="qdd"):
        D.dynamic_shaper_reference(M, K, np.zeros((4, 2)), np.zeros((3, 2)))
    with pytest.raises(ShapingError, match="n must be"):
        D.scalar_shaper_response(MultiModeZv(1e-4, [10.0]), [1.0], 0)
