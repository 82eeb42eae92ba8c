"""The Chapter 4 comparative study (Section 4.3, Table 4.1): the ordering it reproduces, with margins,
and what the model predicts where it departs from the thesis (docs/compare.md)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from pitom.cli import main
from pitom.errors import ControlDesignError, PitomError
from pitom.shaping import DoubleSma, Sma, ZvSma
from pitom.studies import compare as C


@pytest.fixture(scope="module")
def arc():
    st, res = C.run_study(C.StudyOptions())
    return st, {r.case: r for r in res}


@pytest.fixture(scope="module")
def line():
    st, res = C.run_study(C.StudyOptions(path=C.PathKind.JOINT_LINE))
    return st, {r.case: r for r in res}


def _others(res, case, attr):
    return min(getattr(r, attr) for c, r in res.items() if c is not case)


def test_setup_is_the_thesis_experiment(arc):
    st, res = arc
    assert st.robot.name == "puma560"
    assert np.allclose(st.path.q_start, st.robot.configuration("home"))
    p = st.planned_tcp
    centre = p[0] + [0.05, 0.0, 0.0]
    np.testing.assert_allclose(np.linalg.norm(p - centre, axis=1), 0.05, atol=1e-9)  # radius 50 mm
    assert np.ptp(p[:, 1]) < 1e-9  # in the vertical x–z plane
    np.testing.assert_allclose(p[-1] - p[0], [0.1, 0.0, 0.0], atol=1e-9)  # a half circle
    assert all(r.completed for r in res.values())


def test_cycle_times_are_planned_duration_plus_filter_delay(arc):
    st, res = arc
    T = C.TRAJECTORY_PERIOD
    grid = lambda d: np.ceil(d / T - 1e-9) * T  # noqa: E731 - first tick at or after the end
    assert res[C.Case.I].cycle_time == pytest.approx(grid(st.scurve.duration) + Sma(T, 0.02).delay, abs=1e-12)
    assert res[C.Case.II].cycle_time == pytest.approx(grid(st.tvp.duration) + ZvSma(T, st.f_n1).delay, abs=1e-12)
    dsma = DoubleSma(T, *C.StudyOptions().double_sma_windows)
    for c in (C.Case.III, C.Case.IV):   # + the 2T derivative lag, served causally (finding 6)
        assert res[c].cycle_time == pytest.approx(
            grid(st.tvp.duration) + dsma.delay + dsma.DERIVATIVE_LAG_SAMPLES * T, abs=1e-12)
    # the filtered references are at rest from there on, and not before
    for r in res.values():
        d = r.reference.derivs
        k = int(round(r.cycle_time / T))
        assert np.max(np.abs(d[0, k:] - d[0, -1])) < 1e-12 and np.max(np.abs(d[1, min(k + 2, d.shape[1] - 1):])) < 1e-12
        # (central differences of the double SMA see the last moving samples two ticks on)
        assert np.max(np.abs(d[1, k:])) < 1e-5 * np.max(np.abs(d[1]))
        assert np.max(np.abs(d[0, k - 1] - d[0, -1])) > 0


def test_section_4_3_ordering_on_the_half_circle(arc):
    """What the half circle reproduces, with the margins measured in docs/compare.md: Case III the
    best motor tracking (joint 2, Figure 4.10(a)), Case IV the smallest residual vibration of the first
    mode (active damping), Case II the most distorted reference and a path error above the control
    approach's; Cases III/IV the shortest cycle. Where it departs (Case I ≈ Case II in cycle time and
    path error, Case I's large vibration), the tests below assert what the model predicts."""
    _, res = arc
    I, II, III, IV = (res[c] for c in C.Case)
    assert III.motor_err_j2 < 0.5 * _others(res, C.Case.III, "motor_err_j2")      # 0.014 vs 0.052 mrad
    assert IV.vibration_f1 < 0.6 * _others(res, C.Case.IV, "vibration_f1")        # 0.005 vs 0.011 mm
    assert IV.vibration < 1.1 * III.vibration                                      # broadband: 0.018 vs 0.018 mm
    assert max(III.vibration, IV.vibration) < 0.2 * min(I.vibration, II.vibration)
    assert II.ref_distortion > 2.0 * _others(res, C.Case.II, "ref_distortion")     # 9.4 vs 3.6 mm (Figure 4.4)
    assert II.path_err_peak > 1.5 * max(III.path_err_peak, IV.path_err_peak)       # 7.1 vs 3.6 mm
    # (II vs I on the path error: test_path_error_aligned_and_raw)
    assert III.cycle_time == IV.cycle_time < 0.92 * min(I.cycle_time, II.cycle_time)  # 0.370 vs 0.410 s
    # Section 4.1.2: on a move this long the S-curve's extra time (T_j plus stretched ramps) and the
    # ZV+SMA's delay 4/(3 f_n1) are about equal
    assert abs(I.cycle_time - II.cycle_time) < 0.06 * II.cycle_time


def test_references_are_causal(arc):
    """Review finding 6: row k of every case's reference depends on the planned samples 0..k only
    (a streaming filter in the controller): changing the planned samples after tick k changes no
    row ≤ k. For the double SMA the rows are ``step_derivatives`` fed sample by sample, i.e. the
    filter output 2T back, not shifted forward."""
    st, res = arc
    T = C.TRAJECTORY_PERIOD
    t, planned = C.planned_samples(st.path, st.tvp.at_time, st.tvp.duration, T)
    k = t.size // 2
    bent = planned.copy()
    bent[:, k + 1 :] += 0.01
    for filt, four in ((ZvSma(T, st.f_n1), False), (Sma(T, 0.02), False), (DoubleSma(T, 0.05), True)):
        a = C.filtered_reference(t, planned, filt, four_derivatives=four).derivs
        b = C.filtered_reference(t, bent, filt, four_derivatives=four).derivs
        np.testing.assert_array_equal(a[:, : k + 1], b[:, : k + 1])
        assert np.max(np.abs(a[0, k + 1 :] - b[0, k + 1 :])) > 0
    # the double SMA's table is the streaming filter's output row by row
    ref = res[C.Case.III].reference
    f = DoubleSma(T, *C.StudyOptions().double_sma_windows)
    f.reset(ref.planned[0, 0])
    rows = np.stack([f.step_derivatives(ref.planned[0, i]) for i in range(ref.t.size)], axis=1)
    for m in range(5):  # rounding of y (≈ 1e-15 rad) amplified by the stencil's 1/T^m
        np.testing.assert_allclose(ref.derivs[m], rows[m], rtol=0, atol=16 * 1e-14 / T**m)


def test_case_i_is_slowest_on_short_moves():
    """Section 4.4: the S-curve needs ≥ 3/f_n1 whatever the distance, the ZV+SMA adds 4/(3 f_n1) to
    the TVP: on a 10 mm half circle Case I is the slowest by 20 % (references only, no simulation)."""
    opt = C.StudyOptions(radius=0.01)
    st = C.setup(opt)
    t = {c: C.reference_for(c, st, opt).t_end for c in C.Case}
    assert st.scurve.duration >= 3 * st.scurve.t_j * (1 - 1e-12)
    assert t[C.Case.I] > 1.15 * t[C.Case.II] and t[C.Case.II] > t[C.Case.III] == t[C.Case.IV]


def test_section_4_3_ordering_on_the_joint_line(line):
    """Between the same poses along a joint-space line (q linear in s, the setting of (4.2)–(4.7))
    the whole ordering of Section 4.3 holds, including Case I and Case IV as the smallest residual
    vibrations."""
    _, res = line
    I, II, III, IV = (res[c] for c in C.Case)
    assert I.cycle_time > 1.2 * II.cycle_time > 1.2 * III.cycle_time                # 0.342, 0.274, 0.232 s
    assert II.path_err_peak > 1.5 * _others(res, C.Case.II, "path_err_peak")      # 3.7 vs 2.3 mm
    assert III.motor_err_j2 < 0.75 * _others(res, C.Case.III, "motor_err_j2")     # 0.019 vs 0.032 mrad
    assert max(I.vibration, IV.vibration) < 0.8 * min(II.vibration, III.vibration)  # 0.016 vs 0.021 mm
    # joint-space filters do not distort a joint-space line (Figure 4.4)
    assert max(r.ref_distortion for r in res.values()) < 1e-7


def test_elastic_feedforward_follows_its_reference(arc):
    """Case III's TCP path error is the distortion of its filtered reference (the dynamic input shaper
    (4.36) leaves no lag), while Case I's (PD with rigid feedforward, barely distorted reference) is
    the joint deflection K⁻¹τ^d that nothing compensates: the quasi-static link pose q^d − K⁻¹τ^d
    (4.2) alone already leaves the path by most of what the simulation shows."""
    from pitom.analysis.metrics import tcp_positions
    from pitom.shaping import path_distortion

    st, res = arc
    III, I = res[C.Case.III], res[C.Case.I]
    assert abs(III.path_err_peak - III.ref_distortion) < 0.05 * III.ref_distortion
    assert I.path_err_peak > 10 * I.ref_distortion
    d = I.reference.derivs
    tau = st.robot.link_torque(d[0], d[1], d[2])
    p = tcp_positions(st.robot, d[0] - tau / st.robot.drive.stiffness)
    predicted = path_distortion(st.planned_tcp, p - p[0] + st.planned_tcp[0]).max  # 3.4 mm
    assert 0.5 * I.path_err_peak < predicted < I.path_err_peak                     # of 4.9 mm


def _quasi_static_path_error(st, ref):
    """Path error [m] (aligned at the start, and raw) of the quasi-static link pose
    q^d − K⁻¹τ^d (4.2) along a case's reference: the deflection a stiff motor servo with rigid
    feedforward leaves uncompensated, without any vibration."""
    from pitom.analysis.metrics import tcp_positions
    from pitom.shaping import path_distortion

    d = ref.derivs
    tau = st.robot.link_torque(d[0], d[1], d[2])
    p = tcp_positions(st.robot, d[0] - tau / st.robot.drive.stiffness)
    return (path_distortion(st.planned_tcp, p - p[0] + st.planned_tcp[0]).max,
            path_distortion(st.planned_tcp, p).max)


def test_path_error_aligned_and_raw(arc):
    """Review finding 3. The thesis measures the TCP with a laser tracker (Section 4.3) registered to
    the planned path at the rest pose: the *aligned* error (``path_err_mm``), on which the ordering is
    asserted. The *raw* error (base frame, static sag K⁻¹G ≈ 2.4 mm included) is reported too.

    What the model predicts for the PD cases I/II: the quasi-static deflection q^d − K⁻¹τ^d alone
    gives II 5.5 mm vs I 4.4 mm aligned (II's filter distortion, 9.4 mm inward, partly offset by the
    outward deflection), so II > 1.15 × I; Case I adds its first-mode vibration (2.7 mm) on top,
    Case II 1.5 mm (PD lag and 0.5 mm vibration), which brings the simulated aligned errors close
    (7.05 vs 6.76 mm): the model predicts "II largest" but not the thesis' "much larger". Raw,
    the sag adds to II's inward distortion and cancels part of I's deflection: 9.2 vs 6.2 mm."""
    st, res = arc
    I, II, III, IV = (res[c] for c in C.Case)
    pred = {c: _quasi_static_path_error(st, res[c].reference) for c in (C.Case.I, C.Case.II)}
    (pI, pI_raw), (pII, pII_raw) = pred[C.Case.I], pred[C.Case.II]
    assert pII > 1.15 * pI                                                         # 5.53 vs 4.36 mm
    assert pII_raw > 2.0 * pI_raw                                                  # 9.55 vs 3.70 mm
    # Case I = its quasi-static deflection + most of its vibration; Case II a little above its
    # quasi-static deflection (PD lag, 0.5 mm vibration)
    assert pI + 0.5 * I.vibration < I.path_err_peak < pI + 1.2 * I.vibration       # 4.36 + 2.40 (vib 2.69)
    assert pII < II.path_err_peak < 1.35 * pII                                     # 7.05 vs 5.53 mm
    # aligned (the thesis' measure): II the largest, above I, and 2× the control approach's
    assert II.path_err_peak > 1.02 * I.path_err_peak                               # 7.05 vs 6.76 mm
    assert II.path_err_peak > 1.9 * max(III.path_err_peak, IV.path_err_peak)       # 7.05 vs 3.57 mm
    # raw: the same ordering, with a wider margin
    assert II.path_err_raw_peak > 1.4 * I.path_err_raw_peak                        # 9.16 vs 6.24 mm
    assert II.path_err_raw_peak > 2.5 * max(III.path_err_raw_peak, IV.path_err_raw_peak)
    # the control approach starts with its links on q0 (4.29): raw = aligned; the PD cases start
    # sagged by K⁻¹G
    for r in (III, IV):
        assert r.path_err_raw_peak == pytest.approx(r.path_err_peak, abs=1e-6)
    for r in (I, II):
        assert abs(r.path_err_raw_peak - r.path_err_peak) > 0.3e-3
    row = II.row()
    assert row["path_err_mm"] == pytest.approx(1e3 * II.path_err_peak)
    assert row["path_err_raw_mm"] == pytest.approx(1e3 * II.path_err_raw_peak)


def _torque_rate_spectrum(st, plan, f_hz, T=2e-4):
    """|∫ τ̇^d(t) e^{−j2πft} dt| per joint [N·m], τ^d the link torque (M_r q̈ + C + G) along the
    planned q(t) = f(s(t)): under a stiff motor servo the link deflection obeys M_r δ̈ + K δ ≈ τ^d(t)
    ((4.2) with the nonlinear terms kept), so this is what rings the first mode after the stop."""
    t, pl = C.planned_samples(st.path, plan.at_time, plan.duration, T)
    tau = st.robot.link_torque(pl[0], pl[1], pl[2])
    rate = np.gradient(tau, T, axis=0)
    return np.abs(np.trapezoid(rate * np.exp(-2j * np.pi * f_hz * t)[:, None], t, axis=0))


def test_why_the_s_curve_vibrates_on_the_arc(arc, line):
    """(4.5)–(4.7) put the zero at f_n1 into s(t). On the joint line the link torque τ^d inherits it
    (the S-curve leaves < 3 % of the TVP's first-mode content on joints 2/3) and Case I's vibration
    has a sharp minimum at T_j = 1/f_n1; on the arc the centripetal and Coriolis terms of τ^d (TCP
    speed ≈ 1 m/s on a 50 mm radius) keep 45–80 % of it, and mistuning T_j changes little."""
    st_a, res_a = arc
    st_l, res_l = line
    f1 = st_a.scurve.f_n1
    ratio_arc = _torque_rate_spectrum(st_a, st_a.scurve, f1) / _torque_rate_spectrum(st_a, st_a.tvp, f1)
    ratio_line = _torque_rate_spectrum(st_l, st_l.scurve, f1) / _torque_rate_spectrum(st_l, st_l.tvp, f1)
    assert np.all(ratio_line[1:3] < 0.03)
    assert np.all(ratio_arc[1:3] > 0.3)
    I_arc, I_line = res_a[C.Case.I], res_l[C.Case.I]
    assert I_line.vibration < 0.3 * I_arc.vibration                                   # 0.015 vs 2.7 mm
    from pitom.planning.scurve import plan_scurve

    for st, base, sharp in ((st_l, I_line, True), (st_a, I_arc, False)):
        mis = plan_scurve(st.robot, st.path, first_mode_hz=1.05 * st.scurve.f_n1)
        r = C.run_case(C.Case.I, dataclasses.replace(st, scurve=mis))
        if sharp:
            assert r.vibration > 3.0 * base.vibration                                 # 0.069 vs 0.015 mm
        else:
            assert abs(r.vibration - base.vibration) < 0.15 * base.vibration         # 2.75 vs 2.69 mm


def test_small_double_sma_variant(arc):
    """With the double SMA of Figure 4.5 (2 × 20 ms) Cases III/IV are faster and their path error
    drops below a tenth of the planning approach's; their residual vibrations swap order
    (docs/compare.md)."""
    st, res = arc
    opt = C.StudyOptions(double_sma_windows=(0.02, 0.02))
    small = {c: C.run_case(c, st, opt) for c in (C.Case.III, C.Case.IV)}
    for r in small.values():
        assert r.completed
        assert r.cycle_time < res[C.Case.III].cycle_time - 0.05
        assert r.path_err_peak < 0.15 * min(res[C.Case.I].path_err_peak, res[C.Case.II].path_err_peak)
        assert r.vibration < 0.3 * min(res[C.Case.I].vibration, res[C.Case.II].vibration)
    assert small[C.Case.III].motor_err_j2 < 0.5 * small[C.Case.IV].motor_err_j2


def test_oscillation_metric():
    t = np.arange(0.0, 1.0, 4e-4)
    f = 10.0
    trend = np.stack([0.3 + 0.02 * t, -0.1 * t, np.zeros_like(t)], axis=1)
    assert C.oscillation(t, trend, 0.2, 1 / f) < 1e-12  # a linear trend is no vibration
    wave = 1e-4 * np.sin(2 * np.pi * f * t)[:, None] * np.array([1.0, 0.0, 0.0])
    assert C.oscillation(t, trend + wave, 0.2, 1 / f) == pytest.approx(1e-4, rel=1e-4)
    assert C.oscillation(t, trend + 0.5 * wave, 0.2, 1 / f) == pytest.approx(0.5e-4, rel=1e-4)
    with pytest.raises(PitomError, match="oscillation"):
        C.oscillation(t, trend, 0.95, 1 / f)
    # first-mode component: a quadratic trend is ignored, a 9.6 Hz sine (inside the ±15 % scan) is
    # found at its amplitude, a 30 Hz one barely counts
    quad = trend + 0.05 * t[:, None] ** 2
    assert C.first_mode_amplitude(t, quad, 0.2, f) < 1e-12
    w96 = 2e-5 * np.sin(2 * np.pi * 9.6 * t)[:, None] * np.array([0.0, 0.6, 0.8])
    assert C.first_mode_amplitude(t, quad + w96, 0.2, f) == pytest.approx(2e-5, rel=0.02)
    w30 = 2e-5 * np.sin(2 * np.pi * 30.0 * t)[:, None] * np.array([1.0, 0.0, 0.0])
    assert C.first_mode_amplitude(t, quad + w30, 0.2, f) < 0.1 * 2e-5


def test_split_full_state_rejects_bad_joints(arc):
    st, _ = arc
    with pytest.raises(ControlDesignError, match="joint index"):
        C.controller_for(C.Case.IV, st, C.StudyOptions(fullstate_joints=(1, 7)))


def test_cli_json_and_figures(tmp_path, arc):
    out = tmp_path / "c.json"
    assert main(["study", "compare", "--cases", "III", "--settle", "0.2", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["study"] == "compare" and [r["case"] for r in data["rows"]] == ["III"]
    row = data["rows"][0]
    for key in ("cycle_time_s", "motor_err_j2_mrad", "vibration_mm", "path_err_mm"):
        assert isinstance(row[key], float) and np.isfinite(row[key])
    assert main(["study", "compare", "--cases", "IV", "--observer", "--settle", "0.2"]) == 0
    assert main(["study", "compare", "--cases", "V"]) != 0  # the CLI reports the PitomError
    with pytest.raises(PitomError, match="--cases"):
        C.run(type("Args", (), {"cases": "V", "settle": 0.2, "observer": False, "path": "half-circle",
                                "figures": None})())
    from pitom.report.compare import plot_compare

    st, res = arc
    paths = plot_compare(st, list(res.values()), tmp_path / "fig")
    assert [p.name for p in paths] == ["compare_trajectories.png", "compare_results.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)
