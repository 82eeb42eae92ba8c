"""The Chapter 4 comparative study (Section 4.3, Table 4.1): the ordering it reproduces, with margins,
and what the model predicts where it departs from the thesis (docs/compare.md)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from pitom.cli import main
from pitom.control import TrajectoryReference
from pitom.errors import ControlDesignError, PitomError
from pitom.planning.scurve import unstretched_scurve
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


BW, DUR = C.FilterReading.BANDWIDTH, C.FilterReading.DURATION


def _other_reading(base, path):
    """The study under FilterReading.DURATION on the same set-up; Case II's filter (4.26) is the
    same under both readings, so its result is shared (checked in test_table_4_1_readings)."""
    st, res = base
    opt = C.StudyOptions(path=path, filter_reading=DUR)
    out = {c: C.run_case(c, st, opt) for c in (C.Case.I, C.Case.III, C.Case.IV)}
    out[C.Case.II] = res[C.Case.II]
    return st, out


@pytest.fixture(scope="module")
def arc_duration(arc):
    return _other_reading(arc, C.PathKind.HALF_CIRCLE)


@pytest.fixture(scope="module")
def line_duration(line):
    return _other_reading(line, C.PathKind.JOINT_LINE)


def _reading(request, kind, reading):
    return request.getfixturevalue(kind if reading is BW else f"{kind}_duration")


def _others(res, case, attr):
    return min(getattr(r, attr) for c, r in res.items() if c is not case)


def _rows(res):
    return {c.value: r.row() for c, r in res.items()}


# ------------------------------------------------------------------ residual-vibration claims
# Under Karnopp's stick–slip friction (the plant's default, docs/simulation.md) a single run is a
# result: over the ensemble of benchmarks/study_sensitivity.py (the unperturbed run + 6 runs from
# x0 + 1e-12·N(0, I)) every metric of every configuration agrees to max/min = 1.000
# (docs/compare.md, "Sensitivity"). The claims below are asserted on the single run with the
# measured value in the comment (mm; the sign() law's former ranges in docs/compare.md);
# test_vibration_claims_hold_on_the_ensemble (slow) repeats them on every member. After the stop
# the motors stick and the links ring in their undamped springs (no joint damping in (3.1)): what
# vibrates is what the move left when the motors stuck, and a controller whose torque stays below
# the static friction cannot damp it (Case IV's active damping acts only while its motors slip).
# Arguments: {case: CaseResult.row()} (mm).
def arc_vibration_claims(rows, reading):
    """Half circle. Bandwidth reading: Case IV vibrates least of the control approach (IV < III,
    the thesis' "IV smallest" against III), its first mode equal to III's; duration reading: IV
    above III, its first mode 2.5× III's. III and IV far below I and II under both."""
    f1 = {k: r["vibration_f1_mm"] for k, r in rows.items()}
    vib = {k: r["vibration_mm"] for k, r in rows.items()}
    ratio_f1 = f1["IV"] / f1["III"]
    ratio = vib["IV"] / vib["III"]
    if reading is BW:
        assert ratio < 0.9, ratio                                     # 0.0412 / 0.0507 = 0.81
        assert abs(ratio_f1 - 1.0) < 0.1, ratio_f1                    # 0.00642 / 0.00617 = 1.04
        big = max(vib["III"], vib["IV"]) / min(vib["I"], vib["II"])
        assert big < 0.15, big                                        # 0.0507 / 0.516 = 0.098
    else:
        # (before fix1's at-rest feedforward, 1.29 / 2.98 / 0.023: a Coulomb term of rounding-set sign after the stop;
        # docs/compare.md "After fix1")
        assert ratio > 1.03, ratio                                    # 0.0130 / 0.0121 = 1.07
        assert ratio_f1 > 2.0, ratio_f1                               # 0.00799 / 0.00346 = 2.31
        big = max(vib["III"], vib["IV"]) / min(vib["I"], vib["II"])
        assert big < 0.05, big                                        # 0.0130 / 0.516 = 0.025


def line_vibration_claims(rows, reading):
    """Joint line: Case I the smallest residual vibration and II the largest; the thesis' "I and IV
    the smallest" holds under the duration reading, under the bandwidth one IV equals III."""
    vib = {k: r["vibration_mm"] for k, r in rows.items()}
    assert vib["II"] > 2.5 * max(vib["I"], vib["III"], vib["IV"])   # 0.146 vs ≤ 0.053
    if reading is BW:
        assert vib["I"] < 0.85 * min(vib["III"], vib["IV"])          # 0.0377 vs 0.0517: 0.73
        assert abs(vib["IV"] / vib["III"] - 1) < 0.08                # 0.0517 / 0.0534 = 0.97
    else:
        ratio = max(vib["I"], vib["IV"]) / min(vib["II"], vib["III"])
        assert ratio < 0.85, ratio                                   # 0.0343 / 0.0457 = 0.75


def observer_claims(obs, truth_rows):
    """Case IV on the LinkObserver (10 Hz), half circle, bandwidth reading: it vibrates 2.3× more
    than on the link truth (first mode 7×) and stays far below the planning approach (Case II).
    Issue 14, item 2: on the observer — the thesis' Case IV set-up, "outside the control loop" at
    500 Hz — Case IV has the worst motor tracking, as the thesis measured (joint 2 and over all
    joints; on the link truth it does not: 0.041 vs II's 0.400 mrad)."""
    IV, II = truth_rows["IV"], truth_rows["II"]
    assert obs["vibration_mm"] > 1.8 * IV["vibration_mm"]                         # 0.0955 vs 0.0412
    assert obs["vibration_f1_mm"] > 4 * IV["vibration_f1_mm"]                     # 0.0445 vs 0.0064
    assert obs["vibration_mm"] < 0.3 * II["vibration_mm"]                         # 0.18×
    assert obs["motor_err_j2_mrad"] == pytest.approx(0.438, abs=0.01)            # (sign law: 0.434)
    worst = max(r["motor_err_j2_mrad"] for r in truth_rows.values())
    assert obs["motor_err_j2_mrad"] > 1.05 * worst                                # 0.438 vs II 0.400
    assert obs["motor_err_max_mrad"] > 3 * max(r["motor_err_max_mrad"] for r in truth_rows.values())  # 1.45 vs 0.40
    assert IV["motor_err_j2_mrad"] < 0.2 * II["motor_err_j2_mrad"]                # truth: 0.041 vs 0.400


def small_double_sma_claims(small, duration_rows):
    """2 × 20 ms double SMA: III/IV far below the planning approach, and IV below III."""
    for r in small.values():
        assert r["vibration_mm"] < 0.15 * min(duration_rows["I"]["vibration_mm"],
                                              duration_rows["II"]["vibration_mm"])  # ≤ 0.055 vs 0.516
    ratio = small["IV"]["vibration_mm"] / small["III"]["vibration_mm"]
    assert ratio < 0.93, ratio                                                    # 0.0468 / 0.0551 = 0.85


def mistuned_claims(line_base, line_mis, arc_base, arc_mis):
    """T_j = 1/(1.05 f_n1): Case I's vibration ×2.1 on the joint line, +2 % on the arc."""
    assert line_mis["vibration_mm"] > 1.7 * line_base["vibration_mm"]             # 0.0786 vs 0.0377
    assert abs(arc_mis["vibration_mm"] / arc_base["vibration_mm"] - 1) < 0.1      # 2.912 / 2.855
    assert line_base["vibration_mm"] < 0.02 * arc_base["vibration_mm"]            # 0.013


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
    sma = Sma(T, C.sma_window_for(C.StudyOptions().sma_hz))                 # 8 ms (bandwidth reading)
    assert res[C.Case.I].cycle_time == pytest.approx(grid(st.scurve.duration) + sma.delay, abs=1e-12)
    assert res[C.Case.II].cycle_time == pytest.approx(grid(st.tvp.duration) + ZvSma(T, st.f_n1).delay, abs=1e-12)
    dsma = DoubleSma(T, *C.double_sma_windows(C.StudyOptions()))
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


#: margins per reading, set from the measured tables in docs/compare.md (value in the comment)
ARC_MARGINS = {
    BW: dict(iii_motor=0.6, ii_path=4.0, ii_ref=4.0, cycle=0.88),
    #        0.0205/0.0405  7.07/1.56  9.45/1.54  0.338/0.398
    DUR: dict(iii_motor=0.5, ii_path=1.9, ii_ref=2.5, cycle=0.92),
    #        0.0142/0.0378  7.07/3.57  9.45/3.56  0.374/0.410
}


@pytest.mark.parametrize("reading", [BW, DUR], ids=["bandwidth", "duration"])
def test_section_4_3_ordering_on_the_half_circle(request, reading):
    """What the half circle reproduces under each reading of Table 4.1, with the margins measured in
    docs/compare.md: Case III the best motor tracking (joint 2, Figure 4.10(a)); the residual
    vibrations of arc_vibration_claims (bandwidth: IV the smallest of the control approach);
    Case II the most distorted reference and a path error far above the control approach's;
    Cases III/IV the shortest cycle. Where it departs (Case I ≈ Case II in cycle time and path
    error, Case I's large vibration), the tests below assert what the model predicts."""
    _, res = _reading(request, "arc", reading)
    m = ARC_MARGINS[reading]
    I, II, III, IV = (res[c] for c in C.Case)
    assert III.motor_err_j2 < m["iii_motor"] * _others(res, C.Case.III, "motor_err_j2")
    arc_vibration_claims(_rows(res), reading)
    assert II.ref_distortion > m["ii_ref"] * _others(res, C.Case.II, "ref_distortion")  # (Figure 4.4)
    assert II.path_err_peak > m["ii_path"] * max(III.path_err_peak, IV.path_err_peak)
    assert III.cycle_time == IV.cycle_time < m["cycle"] * min(I.cycle_time, II.cycle_time)
    # Section 4.1.2: on a move this long the S-curve's extra time (T_j plus stretched ramps) and the
    # ZV+SMA's delay 4/(3 f_n1) are about equal (I − II: −14 ms / −2 ms)
    assert abs(I.cycle_time - II.cycle_time) < 0.06 * II.cycle_time
    # (II vs I on the path error: test_path_error_aligned_and_raw)


def test_table_4_1_readings(arc, arc_duration):
    """Review finding 1: what each reading of Table 4.1 makes of its three settings. Bandwidth
    (default): |H| = 1/√2 at the stated frequency — SMA 50 Hz is 8.86 ms (realized 4 samples, 8 ms,
    52.5 Hz), the double SMA 10 Hz 2 × 31.9 ms (realized 2 × 16 samples, 9.93 Hz), and the ZV+SMA of
    (4.26) has its −3 dB point at 3.88 Hz for f_n1 = 10 Hz (3.64 Hz at puma560's 9.36 Hz) — Table
    4.1's "4 Hz". Duration: 1/f is the impulse-response duration — 20 ms and 2 × 50 ms, whose −3 dB
    points are 22.2 Hz and 6.38 Hz, and "4 Hz" would be a 250 ms ZV+SMA (f_n1 = 5.3 Hz), which is not
    the robot's: Case II is the (4.26) filter under both readings."""
    from scipy.optimize import brentq

    T = C.TRAJECTORY_PERIOD
    for hz in (50.0, 10.0, 4.0):
        w = C.sma_window_for(hz, BW)
        assert abs(np.sinc(hz * w)) == pytest.approx(2**-0.5, abs=1e-12)
        w2 = C.double_sma_windows_for(hz, BW)
        assert w2[0] == w2[1] and np.sinc(hz * w2[0]) ** 2 == pytest.approx(2**-0.5, abs=1e-12)
        assert C.sma_window_for(hz, DUR) == 1 / hz and sum(C.double_sma_windows_for(hz, DUR)) == pytest.approx(1 / hz)
    assert C.sma_window_for(50.0, BW) == pytest.approx(8.859e-3, abs=1e-6)
    assert C.double_sma_windows_for(10.0, BW)[0] == pytest.approx(31.89e-3, abs=1e-5)
    # the realized filters' −3 dB points (independent: brentq on the design response)
    sma_bw = Sma(T, C.sma_window_for(50.0, BW))
    assert sma_bw.window == pytest.approx(0.008)
    assert C.bandwidth_hz(sma_bw.frequency_response, 249.0) == pytest.approx(52.5, abs=0.1)
    dsma_bw = DoubleSma(T, *C.double_sma_windows_for(10.0, BW))
    assert C.bandwidth_hz(dsma_bw.frequency_response, 249.0) == pytest.approx(10.0, abs=0.1)
    assert C.bandwidth_hz(Sma(T, 0.02).design_frequency_response) == pytest.approx(22.15, abs=0.01)
    assert C.bandwidth_hz(DoubleSma(T, 0.05).design_frequency_response) == pytest.approx(6.38, abs=0.01)
    for f1, expect in ((10.0, 3.88), (arc[0].f_n1, 3.64)):
        h = ZvSma(1e-4, f1).design_frequency_response
        bw = brentq(lambda f: abs(h(f)) - 2**-0.5, 0.5, 9.0)
        assert bw == pytest.approx(expect, abs=0.01)
        assert C.bandwidth_hz(h) == pytest.approx(bw, abs=1e-9)
        assert 3.5 < bw < 4.5                    # Table 4.1: "ZV + SMA 4Hz"
    # the study uses them: default = bandwidth
    assert C.reading_of(C.StudyOptions()) is BW
    assert C.double_sma_windows(C.StudyOptions()) == C.double_sma_windows_for(10.0, BW)
    assert C.double_sma_windows(C.StudyOptions(filter_reading=DUR)) == (0.05, 0.05)
    assert C.double_sma_windows(C.StudyOptions(double_sma_windows=(0.02, 0.03))) == (0.02, 0.03)
    st, res = arc
    _, dur = arc_duration
    np.testing.assert_array_equal(C.reference_for(C.Case.II, st, C.StudyOptions()).derivs,
                                  C.reference_for(C.Case.II, st, C.StudyOptions(filter_reading=DUR)).derivs)
    # what each reading predicts: the bandwidth reading's filters are shorter — Case I 12 ms
    # faster (8 vs 20 ms), III/IV 36 ms faster (64 vs 100 ms) and their path error less than half
    assert res[C.Case.I].cycle_time == pytest.approx(dur[C.Case.I].cycle_time - 0.012, abs=1e-9)
    for c in (C.Case.III, C.Case.IV):
        assert res[c].cycle_time == pytest.approx(dur[c].cycle_time - 0.036, abs=1e-9)
        assert res[c].path_err_peak < 0.5 * dur[c].path_err_peak             # 1.55 vs 3.56 mm
    with pytest.raises(ControlDesignError, match="filter_reading"):
        C.reading_of(C.StudyOptions(filter_reading="3dB"))
    with pytest.raises(ControlDesignError, match="sma_hz"):
        C.sma_window_for(-1.0)


class _Table:
    """Given samples (3, K, dof) on t_k = kT as a trajectory of ``duration`` (t in (t_{K−2}, t_{K−1}]
    reads row K−1), to feed altered samples to :class:`TrajectoryReference`."""

    def __init__(self, rows, duration, T):
        self.rows, self.duration, self.T = rows, duration, T

    def at_time(self, t):
        k = np.minimum(np.ceil(np.asarray(t) / self.T - 1e-9).astype(int), self.rows.shape[1] - 1)
        return tuple(self.rows[i, k].copy() for i in range(3))


def test_references_are_causal(arc):
    """Review finding 6: row k of every case's reference depends on the planned samples 0..k only
    (a streaming filter in the controller): changing the planned samples after tick k changes no
    row ≤ k. For the double SMA the rows are ``step_derivatives`` fed sample by sample, i.e. the
    filter output 2T back, not shifted forward."""
    st, res = arc
    T = C.TRAJECTORY_PERIOD
    planned = TrajectoryReference(st.tvp, period=T, derivatives=2, path=st.path).planned
    k = planned.shape[1] // 2
    bent = planned.copy()
    bent[:, k + 1 :] += 0.01
    for filt, four in ((ZvSma(T, st.f_n1), False), (Sma(T, 0.02), False), (DoubleSma(T, 0.05), True)):
        a = TrajectoryReference(_Table(planned, st.tvp.duration, T), filt, T, 4 if four else 2).derivs
        b = TrajectoryReference(_Table(bent, st.tvp.duration, T), filt, T, 4 if four else 2).derivs
        np.testing.assert_array_equal(a[:, : k + 1], b[:, : k + 1])
        assert np.max(np.abs(a[0, k + 1 :] - b[0, k + 1 :])) > 0
    # the double SMA's table is the streaming filter's output row by row
    ref = res[C.Case.III].reference
    f = DoubleSma(T, *C.double_sma_windows(C.StudyOptions()))
    f.reset(ref.planned[0, 0])
    rows = np.stack([f.step_derivatives(ref.planned[0, i]) for i in range(ref.t.size)], axis=1)
    for m in range(5):  # rounding of y (≈ 1e-15 rad) amplified by the stencil's 1/T^m
        np.testing.assert_allclose(ref.derivs[m], rows[m], rtol=0, atol=16 * 1e-14 / T**m)


def test_case_i_is_slowest_on_short_moves():
    """Section 4.4: the S-curve needs ≥ 3/f_n1 whatever the distance, the ZV+SMA adds 4/(3 f_n1) to
    the TVP: on a 10 mm half circle Case I is the slowest, by 15 % with the bandwidth reading's 8 ms
    SMA and 19 % with the duration reading's 20 ms (references only, no simulation)."""
    opt = C.StudyOptions(radius=0.01)
    st = C.setup(opt)
    t = {c: C.reference_for(c, st, opt).rest_time for c in C.Case}
    assert st.scurve.duration >= 3 * st.scurve.t_j * (1 - 1e-12)
    assert t[C.Case.I] > 1.12 * t[C.Case.II] and t[C.Case.II] > t[C.Case.III] == t[C.Case.IV]  # 0.312 vs 0.272 s
    t_dur = C.reference_for(C.Case.I, st, C.StudyOptions(radius=0.01, filter_reading=DUR)).rest_time
    assert t_dur > 1.15 * t[C.Case.II]                                             # 0.324 vs 0.272 s


@pytest.mark.parametrize("reading", [BW, DUR], ids=["bandwidth", "duration"])
def test_section_4_3_ordering_on_the_joint_line(request, reading):
    """Between the same poses along a joint-space line (q linear in s, the setting of (4.2)–(4.7))
    the whole ordering of Section 4.3 holds under both readings, including Case I the slowest and
    Cases I and IV the smallest residual vibrations (margins from docs/compare.md; the vibration
    ordering of line_vibration_claims)."""
    _, res = _reading(request, "line", reading)
    I, II, III, IV = (res[c] for c in C.Case)
    assert I.cycle_time > 1.18 * II.cycle_time > 1.18 * III.cycle_time           # BW 0.330, 0.274, 0.200 s; DUR 0.342, 0.274, 0.236 s
    assert II.path_err_peak > 1.5 * _others(res, C.Case.II, "path_err_peak")      # 3.70 vs 2.33 mm
    # III the best motor tracking: BW 0.031 vs 0.033 (I), DUR 0.019 vs 0.032 mrad
    assert III.motor_err_j2 < {BW: 0.97, DUR: 0.75}[reading] * _others(res, C.Case.III, "motor_err_j2")
    line_vibration_claims(_rows(res), reading)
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


@pytest.mark.parametrize("reading", [BW, DUR], ids=["bandwidth", "duration"])
def test_path_error_aligned_and_raw(request, reading):
    """Review finding 3. The thesis measures the TCP with a laser tracker (Section 4.3) registered to
    the planned path at the rest pose: the *aligned* error (``path_err_mm``), on which the ordering is
    asserted. The *raw* error (base frame, static sag K⁻¹G ≈ 2.4 mm included) is reported too.

    What the model predicts for the PD cases I/II (numbers: duration reading; bandwidth: I 4.66 mm
    quasi-static, 7.11 mm simulated, vibration 2.84 mm): the quasi-static deflection q^d − K⁻¹τ^d alone
    gives II 5.5 mm vs I 4.4 mm aligned (II's filter distortion, 9.4 mm inward, partly offset by the
    outward deflection), so II > 1.15 × I; Case I adds its first-mode vibration (2.7 mm) on top,
    Case II 1.5 mm (PD lag and 0.5 mm vibration), which brings the simulated aligned errors close
    (7.05 vs 6.76 mm): the model predicts "II largest" but not the thesis' "much larger". Raw,
    the sag adds to II's inward distortion and cancels part of I's deflection: 9.2 vs 6.2 mm."""
    st, res = _reading(request, "arc", reading)
    I, II, III, IV = (res[c] for c in C.Case)
    pred = {c: _quasi_static_path_error(st, res[c].reference) for c in (C.Case.I, C.Case.II)}
    (pI, pI_raw), (pII, pII_raw) = pred[C.Case.I], pred[C.Case.II]
    assert pII > 1.15 * pI                                                         # 5.53 vs 4.36 mm
    assert pII_raw > 2.0 * pI_raw                                                  # 9.55 vs 3.70 mm
    # Case I = its quasi-static deflection + most of its vibration; Case II a little above its
    # quasi-static deflection (PD lag, 0.5 mm vibration)
    assert pI + 0.5 * I.vibration < I.path_err_peak < pI + 1.2 * I.vibration       # 4.36 + 2.40 (vib 2.69)
    assert pII < II.path_err_peak < 1.35 * pII                                     # 7.05 vs 5.53 mm
    # aligned (the thesis' measure): II ≈ I (within 6 %) — above I under the duration reading
    # (7.05 vs 6.76 mm), just below under the bandwidth one (7.05 vs 7.11 mm: I's larger vibration)
    # — and ≥ 1.9× the control approach's (3.57 / 1.56 mm)
    assert abs(II.path_err_peak - I.path_err_peak) < 0.06 * I.path_err_peak
    if reading is DUR:
        assert II.path_err_peak > 1.02 * I.path_err_peak
    else:
        assert II.path_err_peak < I.path_err_peak
    assert II.path_err_peak > 1.9 * max(III.path_err_peak, IV.path_err_peak)
    # raw: II clearly the largest
    assert II.path_err_raw_peak > 1.4 * I.path_err_raw_peak                        # 9.16 vs 6.24 / 6.39 mm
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
    ref = TrajectoryReference(plan, period=T, derivatives=2, path=st.path)
    t, pl = ref.t, ref.planned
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
    from pitom.planning.scurve import plan_scurve

    mis = {}
    for name, st in (("line", st_l), ("arc", st_a)):
        sc = plan_scurve(st.robot, st.path, first_mode_hz=1.05 * st.scurve.f_n1)
        mis[name] = C.run_case(C.Case.I, dataclasses.replace(st, scurve=sc)).row()
    mistuned_claims(res_l[C.Case.I].row(), mis["line"], res_a[C.Case.I].row(), mis["arc"])  # 0.0786 vs 0.0377 mm; 2.91 vs 2.85 mm


def test_the_stretched_deceleration_ramp_is_not_why_case_i_vibrates_on_the_arc(arc):
    """Issue 14, item 1: the half circle's S-curve stretches the TVP's deceleration ramp to T_j
    (74 → 57 1/s²). Rebuilt on the TVP's own ramps (`pitom.planning.scurve.unstretched_scurve`) Case I is faster
    (cycle 0.398 → 0.386 s; Case II 0.412 s stays the slowest) and vibrates a little *more*
    (2.85 → 3.09 mm, first mode 2.62 → 2.77 mm), so the stretch neither makes Case I the
    vibrating case nor costs it the "longest duration" ordering by itself."""
    st, res = arc
    sc = st.scurve
    assert any("sdd_end" in note for note in sc.lowered)  # the ramp was stretched
    un = unstretched_scurve(sc)
    assert un.sdd_end < sc.sdd_end * 1.2 and un.duration < sc.duration - 0.005  # −74 vs −57; 0.377 vs 0.389 s
    np.testing.assert_allclose(un.at_time(un.duration)[0], 1.0, atol=1e-12)
    r = C.run_case(C.Case.I, dataclasses.replace(st, scurve=un))
    base = res[C.Case.I]
    assert r.completed and r.cycle_time < base.cycle_time < res[C.Case.II].cycle_time
    assert r.vibration > base.vibration  # 3.09 vs 2.85 mm: the stretch reduces it (docs/compare.md 1b says so, asserted)
    assert r.vibration > 10 * max(res[C.Case.III].vibration, res[C.Case.IV].vibration)


def test_figure_4_5_bandwidth_50_hz_double_sma_excites_the_structure(arc):
    """Figure 4.5's "bandwidth 50 Hz" double SMA under the bandwidth reading (2 × 6.4 ms) is too
    short for this model, the thesis' warning: under Karnopp friction Case III vibrates 1.29 mm
    after the stop (its default filter: 0.051 mm), Case IV 0.254 mm — its link feedback damps the
    first mode (0.114 vs 1.28 mm); motor error on joint 2 1.45 / 1.66 mrad (sign() law: 1.26 /
    0.25 mm, 1.45 / 1.67 mrad)."""
    st, res = arc
    opt = C.StudyOptions(double_sma_hz=50.0)
    fast = {c: C.run_case(c, st, opt) for c in (C.Case.III, C.Case.IV)}
    assert all(r.completed for r in fast.values())
    assert fast[C.Case.III].vibration > 10 * res[C.Case.III].vibration          # 1.29 vs 0.051 mm
    assert fast[C.Case.IV].vibration < 0.4 * fast[C.Case.III].vibration          # 0.254 vs 1.29 mm
    assert fast[C.Case.III].motor_err_j2 > 5 * res[C.Case.III].motor_err_j2      # 1.45 vs 0.020 mrad


def test_small_double_sma_variant(arc_duration):
    """With a double SMA of 2 × 20 ms (Figure 4.5's "50 Hz" read as the first zero of one SMA)
    Cases III/IV are faster than with the duration reading's 2 × 50 ms and their path error drops
    below a tenth of the planning approach's; IV vibrates less than III
    (docs/compare.md)."""
    st, res = arc_duration
    opt = C.StudyOptions(double_sma_windows=(0.02, 0.02))
    small = {c: C.run_case(c, st, opt) for c in (C.Case.III, C.Case.IV)}
    for r in small.values():
        assert r.completed
        assert r.cycle_time < res[C.Case.III].cycle_time - 0.05                      # 0.314 vs 0.374 s
        assert r.path_err_peak < 0.15 * min(res[C.Case.I].path_err_peak, res[C.Case.II].path_err_peak)
    assert small[C.Case.III].motor_err_j2 < 0.5 * small[C.Case.IV].motor_err_j2     # 0.032 vs 0.085 mrad
    small_double_sma_claims(_rows(small), _rows(res))                                # III 0.0551 vs IV 0.0468 mm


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
    """The CLI's JSON rows are the study's: Case III at settle 0.2 s has the same reference-phase
    metrics as the fixture (0.5 s), and the observer run of Case IV (review finding 8) equals
    run_case on the same inputs exactly (1e-9) and shows what docs/compare.md says — with estimated
    link states (LinkObserver, 10 Hz) Case IV still completes but vibrates 2.3× more than on the
    link truth (0.0955 vs 0.041 mm; first mode 0.045 vs 0.0064 mm), far below the planning
    approach's 0.52 mm (observer_claims)."""
    st, res = arc
    out = tmp_path / "c.json"
    assert main(["study", "compare", "--cases", "III", "--settle", "0.2", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["study"] == "compare" and [r["case"] for r in data["rows"]] == ["III"]
    row = data["rows"][0]
    ref = res[C.Case.III].row()
    assert set(row) == set(ref)
    for key in ("cycle_time_s", "path_err_mm", "path_err_raw_mm", "ref_distortion_mm"):
        assert isinstance(row[key], float) and row[key] == pytest.approx(ref[key], rel=1e-9), key
    assert row["motor_err_j2_mrad"] == pytest.approx(ref["motor_err_j2_mrad"], rel=1e-6)
    assert row["completed"] is True and row["setup"] == C.LABELS[C.Case.III]
    assert all(np.isfinite(v) for k, v in row.items() if isinstance(v, float))

    obs = tmp_path / "obs.json"
    assert main(["study", "compare", "--cases", "IV", "--observer", "--json", str(obs)]) == 0
    orow = json.loads(obs.read_text())["rows"][0]
    direct = C.run_case(C.Case.IV, st, C.StudyOptions(observer=True)).row()
    for key, value in direct.items():
        assert orow[key] == (pytest.approx(value, rel=1e-9) if isinstance(value, float) else value), key
    assert orow["completed"] is True
    observer_claims(orow, _rows(res))
    assert main(["study", "compare", "--cases", "V"]) != 0  # the CLI reports the PitomError
    with pytest.raises(PitomError, match="--cases"):
        C.run(type("Args", (), {"cases": "V", "settle": 0.2, "observer": False, "path": "half-circle",
                                "figures": None})())
    from pitom.report.compare import plot_compare

    paths = plot_compare(st, list(res.values()), tmp_path / "fig")
    assert [p.name for p in paths] == ["compare_trajectories.png", "compare_results.png"]
    assert all(p.stat().st_size > 10_000 for p in paths)


def _sensitivity_module():
    from sensitivity_support import sensitivity_module

    return sensitivity_module()


@pytest.mark.slow
def test_vibration_claims_hold_on_the_ensemble():
    """Issue 10's figure: over the ensemble of benchmarks/study_sensitivity.py (unperturbed + 6 runs
    from x0 + 1e-12·N(0, I); a few minutes on 2 cores) max/min of every study metric of every
    configuration is ≤ 1.02 (measured 1.000 under Karnopp's friction; up to 1.79×, 2.87× on the
    first mode, under the sign() law), the cycle times are identical, and every claim above holds
    on every member."""
    sens = _sensitivity_module()
    members = sens.ensemble("compare", members=6)

    def rows(m, cfg):
        return {case: row for (c, case), row in m.items() if c == cfg}

    for m in members:
        for reading in (BW, DUR):
            arc_vibration_claims(rows(m, f"arc-{reading.value}"), reading)
            line_vibration_claims(rows(m, f"line-{reading.value}"), reading)
        observer_claims(m["arc-observer", "IV"], rows(m, "arc-bandwidth"))
        small_double_sma_claims(rows(m, "arc-2x20ms"), rows(m, "arc-duration"))
        mistuned_claims(m["line-bandwidth", "I"], m["line-mistuned-Tj", "I"], m["arc-bandwidth", "I"],
                        m["arc-mistuned-Tj", "I"])
    for key in members[0]:
        assert all(m[key]["cycle_time_s"] == members[0][key]["cycle_time_s"] for m in members)
        for metric in sens.METRICS:
            v = np.array([m[key][metric] for m in members])
            assert v.min() > 0 and v.max() / v.min() <= 1.02, (key, metric)
