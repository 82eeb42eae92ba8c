"""Tuning at the switching points (5.2.2), hand-checked on constant one-joint dynamics."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.planning import RegionType, TuningCase
from pitom.planning.dynamics import PathDynamics
from pitom.planning import _core, _driver
from pitom.planning.tvp import _CASES, _RHO_EVEN, _STATIC_GRID, _Shape, _event_notes, _phase_times, _shape_vec


def _dyn(s, m=1.0, b=0.0, d=0.0, e=0.0):
    a = lambda v: np.array([v])  # noqa: E731
    return PathDynamics(np.float64(s), a(0.0), a(1.0), a(0.0), a(m), a(b), a(d), a(e), a(e))


TAU = np.array([1.0])


def _tune(sh, dyn0, dyn1, dA, dC, tau, lowered):
    """The compiled tuning (5.2.2, :func:`_core.tune` as the driver calls it) on the DT table of dyn0, dA, dC,
    dyn1 (no interior predictor): (shape, case, ṡ_0, ṡ_f), the free-boundary lowerings appended to ``lowered``."""
    rows = (dyn0, dA, dC, dyn1)
    tab = np.array([[d.m, d.b, d.d, d.e, d.g, d.dq_ds] for d in rows])
    sv = np.array([float(d.s) for d in rows])
    code, out, lam, _ = _core.tune(0, _shape_vec(sh), tab, tau, sv, np.zeros(0, np.int64), np.zeros((3, tau.size)),
                                   _RHO_EVEN, _STATIC_GRID)
    assert code != _core.T_ERROR
    case = _CASES[code]
    if code == _core.T_NONE:
        return sh, case, sh.sd0, sh.sdf
    new = _Shape(*out.tolist(), sh.region)
    if code == _core.T_FREE:
        _event_notes(np.array([[_driver.E_FREE, sh.sd0, new.sd0, sh.sdf, new.sdf, lam, 0.0, 0.0]]), 1, lowered)
    return new, case, new.sd0, new.sdf


def test_fixed_boundary_with_start_speed():
    """ṡ_0 = ṡ_f = 1, cruise 2 on [0.25, 0.75], s̈ = ±6; m = 1, b = 0.5, |τ| ≤ 1.

    Fixed boundary (5.23)/(5.24) with γ = e − m ṡ_0²/(2 s_a): at s_a 2.5w² − 2 ∈ [−1, 1] -> w² ≤ 1.2;
    cruise 0.5w² ≤ 1; at s_c 2 − 1.5w² ∈ [−1, 1] -> w² ≥ 2/3; at s_0 2w² − 1.5 -> w² ≤ 1.25; at s_f
    2.5 − 2w² -> w² ≥ 0.75. Largest: w² = 1.2 (the printed γ = e* would give 0.4), s̈ = ±0.4.
    """
    dyn = [_dyn(s, b=0.5) for s in (0.0, 1.0, 0.25, 0.75)]
    sh = _Shape(1.0, 1.0, 6.0, -6.0, 2.0, 0.25, 0.75, RegionType.U11_L22)
    out, case, sd0, sdf = _tune(sh, *dyn, TAU, lowered := [])
    assert case is TuningCase.FIXED_BOUNDARY
    assert out.v == pytest.approx(np.sqrt(1.2), rel=1e-12)
    assert out.a1 == pytest.approx(0.4, rel=1e-10) and out.a2 == pytest.approx(-0.4, rel=1e-10)
    assert (sd0, sdf, out.s_a, out.s_c) == (1.0, 1.0, 0.25, 0.75)  # boundaries and switching points kept
    assert lowered == []


def test_fixed_boundary_rest_to_rest():
    """ṡ_0 = ṡ_f = 0, single switch at 0.5 with s̈ = ±4 (ṡ* = 2); m = 1: τ = w² -> w = 1, s̈ = ±1, t_f = 2."""
    dyn = [_dyn(s) for s in (0.0, 1.0, 0.5, 0.5)]
    sh = _Shape(0.0, 0.0, 4.0, -4.0, 2.0, 0.5, 0.5, RegionType.COLLAPSED)
    out, case, _, _ = _tune(sh, *dyn, TAU, [])
    assert case is TuningCase.FIXED_BOUNDARY
    assert out.v == pytest.approx(1.0, rel=1e-12) and out.a1 == pytest.approx(1.0) and out.a2 == pytest.approx(-1.0)
    assert _phase_times(out) == pytest.approx((1.0, 1.0, 2.0))


def test_free_boundary():
    """Cruise from s = 0 at ṡ_0 = 2 (no first ramp: fixed boundary impossible), braking s̈ = −4 from 0.5.

    m = 1, b = 0.5: rows λ²·2 (s_0, cruise), λ²·(−2) (braking at s_c), λ²·(−4) (s_f) -> λ = 1/2 (5.27):
    ṡ_0 = 1, cruise 1, s̈ = −1 (5.25); the switching point stays at 0.5 (5.26).
    """
    dyn = [_dyn(s, b=0.5) for s in (0.0, 1.0, 0.0, 0.5)]
    sh = _Shape(2.0, 0.0, 0.0, -4.0, 2.0, 0.0, 0.5, RegionType.U11_L22)
    out, case, sd0, sdf = _tune(sh, *dyn, TAU, lowered := [])
    assert case is TuningCase.FREE_BOUNDARY
    assert sd0 == pytest.approx(1.0, rel=1e-12) and sdf == 0.0
    assert out.v == pytest.approx(1.0, rel=1e-12) and out.a2 == pytest.approx(-1.0, rel=1e-12)
    assert (out.s_a, out.s_c) == (0.0, 0.5)
    assert any("sd0 lowered" in m.message and "lambda = 0.5" in m.message for m in lowered)
    assert [(e.what, e.old, e.new, e.cause) for e in lowered] == [("sd0", 2.0, pytest.approx(1.0, rel=1e-12),
                                                                   "free-boundary tuning (5.25)")]


def test_no_tuning_when_within_limits():
    dyn = [_dyn(s) for s in (0.0, 1.0, 0.5, 0.5)]
    sh = _Shape(0.0, 0.0, 1.0, -1.0, 1.0, 0.5, 0.5, RegionType.COLLAPSED)
    out, case, _, _ = _tune(sh, *dyn, TAU, [])
    assert case is TuningCase.NONE and out is sh
