"""The thesis' Chapter 6 results, in simulation, with margins: Figure 6.4 (feedforward + SPC on a
fast reference with 10 % model error) and Section 6.5 (heavy6 line, Controllers 1, 3, 4, 5)."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.control.base import FunctionReference
from pitom.control.pd import Feedforward
from pitom.control.spc import FSPC, CompositeGains, CompositeSPC, GainMethod, SPCGains
from pitom.errors import ControlDesignError
from pitom.sim import ElasticPlant, SafetyLimits, Simulator, StopReason
from pitom.studies import spc as study


def _joint1_run(robot, ctrl, fn, duration):
    plant = ElasticPlant(robot)
    x0 = plant.static_equilibrium(np.zeros(1))[0]
    res = Simulator(plant, ctrl, FunctionReference(fn)).run(duration, x0)
    assert res.reason is StopReason.COMPLETED
    e = np.array([fn(t)[0][0] for t in res.log.t]) - res.log.q_r[:, 0]
    return res, e


def test_figure_6_4_fspc_beats_conventional_spc_on_a_fast_reference(joint1):
    """HS165 joint 1 (J = 407 kg·m², k = 3e6 N·m/rad), 10° at full speed with a 10 ms double SMA
    ("reference 2"), controllers built on a model with +10 % inertia and −10 % stiffness, ζ = 0.7,
    ω_n = 8 Hz, a = 2.5. Measured: f-SPC 0.4 mrad peak link error during the motion, the
    conventional SPC (Spong: rigid-model slow control) 1.1 mrad; after the stop the f-SPC's error is
    below 5 µrad while the conventional one still rings at ~110 µrad (measured 1.7 vs 107 µrad)."""
    model = study.perturbed_model(joint1, inertia=1.1, stiffness=0.9)
    d = np.deg2rad(10.0)
    prof = study.SmoothTVP(sd_max=1.5 / d, sdd_max=3.0 / d, t1=0.01, t2=0.01)
    fn = study.joint_line_reference([0.0], [d], prof)
    T = prof.duration
    fspc = FSPC(joint1, SPCGains.design(8.0, 0.7, 2.5, GainMethod.FULL), model=model)
    conv = CompositeSPC(joint1, CompositeGains.design(model, [0.0], 8.0, 0.7, 2.5), model=model)
    res_f, e_f = _joint1_run(joint1, fspc, fn, T + 0.5)
    res_c, e_c = _joint1_run(joint1, conv, fn, T + 0.5)
    t = res_f.log.t
    moving, late = t <= T, t > T + 0.2
    assert np.abs(e_f[moving]).max() < 0.6 * np.abs(e_c[moving]).max()
    assert np.abs(e_f[late]).max() < 0.2 * np.abs(e_c[late]).max()


def test_figure_6_4_variants_slow_reference_and_elastic_feedforward(joint1):
    """The same setting as above. With a slow reference (100 ms double SMA) the conventional SPC's
    transient error is the lower one (measured 0.25 vs 0.35 mrad); on the fast reference the
    conventional SPC *with* the elastic feedforward (4.27) beats the f-SPC during the motion
    (0.25 vs 0.39 mrad) but rings after the stop (53 vs 1.7 µrad)."""
    from pitom.control.linkstate import LinkFeedforward

    model = study.perturbed_model(joint1, inertia=1.1, stiffness=0.9)
    d = np.deg2rad(10.0)
    out = {}
    for win in (0.01, 0.1):
        prof = study.SmoothTVP(sd_max=1.5 / d, sdd_max=3.0 / d, t1=win, t2=win)
        fn = study.joint_line_reference([0.0], [d], prof)
        T = prof.duration
        cases = {"fspc": FSPC(joint1, SPCGains.design(8.0, 0.7, 2.5, GainMethod.FULL), model=model),
                 "conv": CompositeSPC(joint1, CompositeGains.design(model, [0.0], 8.0, 0.7, 2.5), model=model)}
        if win == 0.01:
            cases["conv_eff"] = CompositeSPC(joint1, CompositeGains.design(model, [0.0], 8.0, 0.7, 2.5), model=model,
                                             feedforward=LinkFeedforward.ELASTIC)
        for name, ctrl in cases.items():
            res, e = _joint1_run(joint1, ctrl, fn, T + 0.5)
            t = res.log.t
            out[win, name] = (np.abs(e[t <= T]).max(), np.abs(e[t > T + 0.2]).max())
    assert out[0.1, "conv"][0] < 0.8 * out[0.1, "fspc"][0]
    assert out[0.01, "conv_eff"][0] < 0.8 * out[0.01, "fspc"][0]
    assert out[0.01, "conv_eff"][1] > 10 * out[0.01, "fspc"][1]


@pytest.fixture(scope="module")
def section_6_5(heavy6):
    """heavy6 near 'outstretched', 100 mm X+Y+Z− at full speed; controllers on a model with +10 %
    inertia, −10 % stiffness; f-SPC on joints 1–3 with the link truth (ideal sensor). Safety stop:
    10 mrad following error (link side, from the motor encoder), 0.1 s of saturation."""
    robot = heavy6
    q0 = study.start_pose(robot)
    fn, prof = study.fastest_line_reference(robot, q0, [0.1, 0.1, -0.1])
    model = study.perturbed_model(robot, inertia=1.1, stiffness=0.9)
    plant = ElasticPlant(robot)
    x0 = plant.static_equilibrium(q0)[0]

    def run(ctrl, duration=prof.duration + 1.0):
        res = Simulator(plant, ctrl, FunctionReference(fn), safety=SafetyLimits(following_error=0.01)).run(duration, x0)
        return res, (study.evaluate(robot, res, fn, prof.duration) if res.completed else None)

    return robot, model, q0, run


def section_6_5_residual_claims(r3, r4, r5):
    """The Section 6.5 claims on the rows of Controllers 3, 4, 5, on the single run (Karnopp
    friction: a run is a result, the slow ensemble test below checks the spread); measured
    residuals 0.0134, 0.547, 0.139 mm (RMS 0.0077, 0.195, 0.058 mm)."""
    assert r3["residual_mm"] <= r4["residual_mm"] / 10               # 0.025
    assert r3["residual_mm"] <= 0.3 * r5["residual_mm"]             # 0.097
    assert r3["residual_rms_mm"] <= r4["residual_rms_mm"] / 10       # 0.040
    # the elastic feedforward already shrinks the path error of the rigid one during the motion
    assert r5["path_err_peak_mm"] < 0.5 * r4["path_err_peak_mm"]     # 1.12 vs 4.37 mm


def test_section_6_5_controller_3_residual_far_below_4_and_5(section_6_5):
    robot, model, q0, run = section_6_5
    r3 = run(study.fspc(robot, model, q0, GainMethod.FULL, 7.0, 0.7, 2.5))[1]
    r4 = run(study.pd(robot, model, q0, Feedforward.RIGID))[1]
    r5 = run(study.pd(robot, model, q0, Feedforward.ELASTIC))[1]
    # measured: 0.0134 mm, 0.547 mm, 0.139 mm (after the 0.1 s settling window; `pitom study spc`)
    section_6_5_residual_claims(r3, r4, r5)


def _sensitivity_module():
    from sensitivity_support import sensitivity_module

    return sensitivity_module()


@pytest.mark.slow
def test_controller_3_on_the_observer_hunts_after_the_stop():
    """Why the ensemble test leaves Controller 3's post-stop figure on the observer out (issue 10):
    with the observer the motors of joints 2–3 are stuck less than a third of the post-stop time
    (measured 6–11 %) and two runs 1e-12 apart part by more than 10 µrad after the stop (1.6e-4 rad),
    also at h/4 (1.4e-4 rad); with the link truth, and on the observer with an exact model, the
    motors stick (≥ 97 %) and the runs stay within 1e-9 rad (1.1e-11 / 1.5e-12) — the hunting needs
    the model error. Of that error it is the observer's gravity: with G(q) exact in the observer
    (inertia and stiffness still off) motors 2–3 are stuck all of 1.25–3 s (measured 100 %).
    benchmarks/study_sensitivity.py --study hunting."""
    sens = _sensitivity_module()
    t_after = 1.25
    for observer, substeps, error, exact_g in ((True, 1, 0.1, False), (True, 4, 0.1, False), (False, 1, 0.1, False),
                                               (True, 1, 0.0, False), (True, 1, 0.1, True)):
        a, b = (sens._c3_observer_run((m, observer, substeps, 0.0, 1e-12, 3.0, error, exact_g)) for m in (0, 1))
        t, sa, sb = a["t"], a["stuck_after"], b["stuck_after"]
        apart = np.abs(a["q_r"] - b["q_r"])[t > t_after].max()
        if exact_g:
            late = t > t_after
            assert min(a["stuck"][late, 1:].mean(), b["stuck"][late, 1:].mean()) > 0.97
        elif observer and error:
            assert apart > 1e-5 and max(sa[1:] + sb[1:]) < 0.33, substeps
        else:
            assert apart < 1e-9 and min(sa + sb) > 0.9, (observer, error)


@pytest.mark.slow
def test_controller_3_on_the_observer_no_window_statistic_converges(section_6_5):
    """Issue 10: is there a well-posed statistic for Controller 3's post-stop figure on the observer
    that the ≤ 1.02 ensemble assertion could cover? Measured, no (benchmarks/study_sensitivity.py
    --study windows; docs/compare.md "Sensitivity"). 9 s runs, unperturbed + 6 from x0 + 1e-12·ξ:

    * joint 1 (the figure's joint): from ≈ 3 s motor 1 is stuck for good and its link rings in the
      lossless (D = 0) 7.0 Hz locked-motor mode at the amplitude it had when the motor last stuck —
      constant within a member (0.4 s pieces over 5–9 s within ≤ 0.4 µrad), but 0.86–11.7 µrad
      from member to member: a frozen sample of the hunting, no window statistic converges (the
      spread of its p2p / RMS / mean 0.2 s p2p over [1, 1 + L] grows with L: 1.43 / 1.36 / 1.52 at
      0.5 s to 1.66 / 3.36 / 4.00 at 8 s);
    * joints 2–3 hunt to the end (motors stuck 5–8 % of 5–9 s), stationary but chaotic: their
      statistics' spread shrinks only slowly (mean 0.2 s p2p 1.22 → 1.09 from 0.5 to 8 s, RMS 1.22
      at both);
    * the study row's TCP residual (t_stop + 0.1 … + 1 s) is a sample too: 0.071–0.117 mm.

    Asserted on every member: the bound (completed, never saturated after the stop, peak-to-peak
    from 1 s on below 0.05 / 0.6 / 1.2 mrad on joints 1/2/3, measured ≤ 0.026 / 0.26 / 0.52) and the
    residual below Controller 5's (measured ≤ 0.84×); the hunting and the frozen joint-1 ring as
    above; and no candidate statistic over any window ≥ 0.5 s within 1.02 (measured ≥ 1.09). If this
    fails because the spreads closed, the entry may have become well posed: put it back into the
    ≤ 1.02 assertion of the next test."""
    robot, model, q0, run = section_6_5
    r5 = run(study.pd(robot, model, q0, Feedforward.ELASTIC))[1]["residual_mm"]   # 0.139 mm, deterministic
    sens = _sensitivity_module()
    runs = sens.window_ensemble(members=6)
    lo, hi = sens.PLATEAU
    plateau, wobble = [], []
    for r in runs:
        t, q = r["t"], r["q_r"]
        assert r["completed"] and not r["saturated"][t > r["t_stop"]].any()
        assert np.all(np.ptp(q[t >= 1.0], axis=0) < [5e-5, 6e-4, 1.2e-3])
        late = (t >= lo) & (t < hi)
        assert r["stuck"][late, 1:].mean(axis=0).max() < 1 / 3      # joints 2–3 hunt to the end
        assert r["stuck"][late, 0].mean() > 0.9                     # motor 1 stuck for good
        pieces = [np.ptp(q[(t >= a) & (t < a + 0.4 - 1e-9), 0]) for a in np.arange(lo, hi - 1e-9, 0.4)]
        plateau.append(np.ptp(q[late, 0]))
        wobble.append(max(pieces) - min(pieces))
    # joint 1's late ring differs between members far more than it varies within one
    assert max(plateau) - min(plateau) > 5 * max(wobble)             # measured 10.9 vs 0.39 µrad
    row, _ = sens.window_residuals(runs)
    assert row.max() < r5 and row.max() / row.min() > 1.02            # 0.071–0.117 vs 0.139 mm
    for (joint, kind, length), v in sens.window_spreads(runs).items():
        if length >= 0.5:
            assert v.min() > 0 and v.max() / v.min() > 1.02, (joint, kind, length)


@pytest.mark.slow
def test_section_6_5_claims_hold_on_the_ensemble():
    """Issue 10's figure for Chapter 6: over the perturbed ensemble (benchmarks/study_sensitivity.py
    --study spc, unperturbed + 6 runs from x0 + 1e-12·N(0, I)) max/min of every metric is ≤ 1.02
    (measured 1.000; under the sign() law C3's residual spread 1.37×) except Controller 3's
    post-stop peak-to-peak on the observer, and the claims of the Section 6.5 tests hold on every
    member. That one entry is excluded, not loosened, and its bound (< 0.05 mrad on joint 1) is
    asserted on every member: after the stop Controller 3 on the observer (10 % model error) hunts
    in an irregular stick–slip oscillation on joints 2–3 (motors stuck only 6–11 % of the time), and
    two runs 1e-12 apart part to the oscillation's own size (1.6e-12 → 1.5e-6 → 1.6e-4 rad within
    0.5 s) at the servo step h, at h/4 and with 1 % joint damping in the plant alike, while with the
    link truth or an exact model the motors stick (≥ 97 %) and the traces stay ≤ 1.1e-11 apart
    (test_controller_3_on_the_observer_hunts_after_the_stop). No longer or other window makes it
    well posed: joint 1's late ring is a frozen sample of the hunting (0.86–11.7 µrad from member to
    member, constant within one) and the spreads of p2p, RMS and mean envelope over [1, 1 + L] s
    stay ≥ 1.09 for L = 0.5 … 8 s (test_controller_3_on_the_observer_no_window_statistic_converges;
    benchmarks/study_sensitivity.py --study windows)."""
    sens = _sensitivity_module()
    members = sens.ensemble("spc", members=6)
    for m in members:
        section_6_5_residual_claims(m["6.5 heavy6", "C3 f-SPC"], m["6.5 heavy6", "C4 PD rigid FF"],
                                    m["6.5 heavy6", "C5 PD elastic FF"])
        c3 = m["6.5 heavy6", "C3 f-SPC"]
        assert c3["final_tcp_err_mm"] > 20 * c3["residual_mm"]      # 159× (test_study_spc)
        c1 = m["6.5 observer", "C1 a=2.5"]
        assert c1["t_end_s"] > 1.5 and c1["saturated_0.8-1.0"] == 0.0 and c1["saturated_1.2-1.4"] > 0.03
        assert c1["p2p_1.2-1.4_mrad"] > 2.0 * c1["p2p_0.8-1.0_mrad"] and c1["p2p_1.2-1.4_mrad"] > 3.0
        assert m["6.5 observer", "C3"]["p2p_max_1-3s_mrad"] < 0.05
    excluded = ("6.5 observer", "C3", "p2p_max_1-3s_mrad")   # the hunting (docstring): a sample, not a result
    assert list(members[0][excluded[:2]]) == [excluded[2]]
    for key in members[0]:
        for metric, v0 in members[0][key].items():
            if (*key, metric) == excluded:
                continue
            v = np.array([m[key][metric] for m in members])
            if v0 == 0:
                assert np.all(v == 0), (key, metric)
            else:
                assert v.min() > 0 and v.max() / v.min() <= 1.02, (key, metric)
    # the exclusion checks itself: if the entry ever agreed over the ensemble it would belong above
    v = np.array([m[excluded[:2]][excluded[2]] for m in members])
    assert v.max() / v.min() > 1.02                                # measured 1.487


def test_section_6_5_controller_1(section_6_5):
    """Controller 1 violating (6.64) (a = 1.8) is unstable on heavy6, with the 10 % model error;
    a = 2.2 (meets (6.64)) is the control, under the same conditions. (Reaching the 10 mrad
    following-error stop on the line is no evidence: a = 2.05 and 2.2 trip it too.)

    * the sampled loop (elastic plant, 2.5 kHz ZOH, f-SPC on the truth) linearized about the rest at
      the line's start and end: a = 1.8 has poles with Re s > 0 (measured +1.54 / +1.64 1/s), a = 2.2
      none (−2.78 1/s); without model error a = 1.8 gives +2.97 1/s, (6.63)'s +2.98;
    * simulated at rest at the start pose from a 0.1 mrad offset on joints 1–3 (friction off, as the
      linearization): the a = 1.8 link-oscillation envelope grows (peak-to-peak over 1.5–2.0 s is
      4.7× that over 0.5–1.0 s: e^{1.54·1 s}), while a = 2.2's decays (10 → 0.2 µrad).

    At the thesis' a = 2.5 the model predicts Controller 1 stable with the link truth (the thesis saw
    it unstable on the HIL and the robot; on the observer it is, see the next test and docs/control.md).
    """
    from pitom.control.linkstate import FrictionCompensation

    robot, model, q0, run = section_6_5
    fn, prof = study.fastest_line_reference(robot, q0, [0.1, 0.1, -0.1])
    q_end = fn(prof.duration + 0.1)[0]
    none = FrictionCompensation.NONE
    for q in (q0, q_end):
        bad = study.sampled_loop_poles(robot, study.fspc(robot, model, q0, GainMethod.REDUCED_M0, 7.0, 0.7, 1.8,
                                                         friction=none), q)
        ok = study.sampled_loop_poles(robot, study.fspc(robot, model, q0, GainMethod.REDUCED_M0, 7.0, 0.7, 2.2,
                                                        friction=none), q)
        assert bad.real.max() > 1.0
        assert ok.real.max() < -1.0

    plant = ElasticPlant(robot, friction=False)
    x0 = plant.static_equilibrium(q0)[0].copy()
    x0[:3] += 1e-4
    z = np.zeros(robot.dof)
    hold = FunctionReference(lambda t: (q0, z, z, z, z))
    envelope = {}
    for a in (1.8, 2.2):
        ctrl = study.fspc(robot, model, q0, GainMethod.REDUCED_M0, 7.0, 0.7, a, friction=none)
        res = Simulator(plant, ctrl, hold, safety=SafetyLimits(following_error=0.01)).run(2.0, x0)
        assert res.reason is StopReason.COMPLETED
        t, qr = res.log.t, res.log.q_r[:, :3]

        def p2p(lo, hi):
            m = (t >= lo) & (t < hi)
            return float(np.max(qr[m].max(axis=0) - qr[m].min(axis=0)))

        envelope[a] = (p2p(0.5, 1.0), p2p(1.5, 2.0))
    early, late = envelope[1.8]
    assert late > 3.0 * early and late > 1e-3  # grows (measured 0.44 → 2.09 mrad)
    early, late = envelope[2.2]
    assert late < 0.1 * early  # decays (measured 10.5 → 0.2 µrad)

    ok, _ = run(study.fspc(robot, model, q0, GainMethod.REDUCED_M0, 7.0, 0.7, 2.5))
    assert ok.reason is StopReason.COMPLETED
    c3, _ = run(study.fspc(robot, model, q0, GainMethod.FULL, 7.0, 0.7, 2.5))
    assert c3.reason is StopReason.COMPLETED


def test_section_6_5_controller_1_unstable_on_the_observer(section_6_5):
    """With the 500 Hz observer (motor encoders only, as on the Hi5a) Controller 1 at a = 2.5 — whose
    full loop has a ζ = 0.13 pair — oscillates with a growing envelope after the stop (t = 0.76 s)
    until the drive saturates: joint 1's link oscillation, peak-to-peak, measured 1.7 mrad over
    0.8–1.0 s, 5.3 mrad over 1.2–1.4 s and after, the drive saturated ≈ 10 % of the time from 1.2 s on
    (a saturation-bounded limit cycle; before the observer integrated the saturated torque it grew
    into the 10 mrad stop). Controller 3 on the same observer and run stays below 0.05 mrad on
    joint 1 for 3 s and never saturates."""
    from pitom.control.observer import LinkObserver

    robot, model, q0, run = section_6_5

    def p2p_sat(res, lo, hi, joint=0):
        t = res.log.t
        m = (t >= lo) & (t < hi)
        q = res.log.q_r[m, joint]
        return float(q.max() - q.min()), float(res.log.saturated[m].mean())

    c1, _ = run(study.fspc(robot, model, q0, GainMethod.REDUCED_M0, 7.0, 0.7, 2.5, link_states=LinkObserver(model)),
                duration=1.6)
    assert c1.t_end > 1.5  # no premature stop hides the oscillation
    early, sat_early = p2p_sat(c1, 0.8, 1.0)
    late, sat_late = p2p_sat(c1, 1.2, 1.4)
    assert late > 2.0 * early and late > 3e-3  # grows after the stop, to mrad
    assert sat_early == 0.0 and sat_late > 0.03  # until the drive limit bounds it
    c3, _ = run(study.fspc(robot, model, q0, GainMethod.FULL, 7.0, 0.7, 2.5, link_states=LinkObserver(model)),
                duration=3.0)
    assert c3.reason is StopReason.COMPLETED
    for lo in (1.0, 2.0, 2.8):
        amp, sat = p2p_sat(c3, lo, lo + 0.2)
        assert amp < 5e-5 and sat == 0.0


def test_chapter_6_condition_platform_delay(heavy6):
    """Issue 14, item 3 (docs/control.md, "Chapter 6 instabilities"): the thesis saw Controller 1
    unstable at once on its HIL set-up. Platform delay is not what does it in the model: Controller 1
    (a = 2.5, 10 % model error, truth states) held at the start pose from a 0.1 mrad offset on joints
    1–3 (friction off) decays with 0 or 2 servo periods of delay (peak-to-peak over 1.5–2.0 s below
    1e-3 of that over 0.5–1.0 s; measured 0.87 µrad → 2.7e-4 µrad and 0.80 µrad → 2.6e-4 µrad; 3
    samples alike). On the line, 2 samples trip the 10 mrad following-error stop during the motion
    (0.70 s) — tracking, not instability. PlatformDelay delays the command by exactly k periods."""
    from pitom.control.linkstate import FrictionCompensation

    class Clock:
        period = 4e-4

        def reset(self, t0, m):
            pass

        def command(self, t, m, ref):
            return np.array([t])

    d = study.PlatformDelay(Clock(), 2)
    d.reset(0.0, None)
    out = [d.command(k * 4e-4, None, None)[0] for k in range(5)]
    np.testing.assert_allclose(out, [0.0, 0.0, 0.0, 4e-4, 8e-4])
    with pytest.raises(ControlDesignError, match="samples"):
        study.PlatformDelay(Clock(), -1)

    robot = heavy6
    q0 = study.start_pose(robot)
    model = study.perturbed_model(robot, inertia=1.1, stiffness=0.9)
    plant = ElasticPlant(robot, friction=False)
    x0 = plant.static_equilibrium(q0)[0].copy()
    x0[:3] += 1e-4
    z = np.zeros(robot.dof)
    hold = FunctionReference(lambda t: (q0, z, z, z, z))
    for k in (0, 2):
        ctrl = study.fspc(robot, model, q0, GainMethod.REDUCED_M0, 7.0, 0.7, 2.5, friction=FrictionCompensation.NONE)
        res = Simulator(plant, study.PlatformDelay(ctrl, k), hold, safety=SafetyLimits(following_error=0.01)).run(2.0, x0)
        assert res.reason is StopReason.COMPLETED
        t, qr = res.log.t, res.log.q_r[:, :3]

        def p2p(lo, hi):
            m = (t >= lo) & (t < hi)
            return float(np.max(qr[m].max(axis=0) - qr[m].min(axis=0)))

        assert p2p(1.5, 2.0) < 1e-3 * p2p(0.5, 1.0), k


def test_chapter_6_controller_1_unstable_at_low_gain_through_gravity(heavy6):
    """Issue 14, item 3: the thesis' HIL saw Controller 1 unstable "even in case when the gain is very
    small (< 1 Hz)". Reproduced with the link truth on the sampled loop (2.5 kHz, a = 2.5, the
    study's 10 % model error) and explained: at a 0.8 Hz slow bandwidth the f-SPC joints' slowest
    pole is +1.07 1/s (C3 +0.86, exact model C1 +6.8 ± 12j), stable at 7 Hz (−9.0); with gravity
    switched off the same 0.8 Hz loop is stable (exact model, C1 −0.17 ± 6j). The f-SPC's error
    model (6.1) drops ∂G/∂q, and at low gains the gravity stiffness of the outstretched arm
    (∂G/∂q eigenvalues −693 / +997 N·m/rad on joints 2–3) decides."""
    import pinocchio as pin
    from pitom.control.linkstate import FrictionCompensation

    robot = heavy6
    q0 = study.start_pose(robot)
    model = study.perturbed_model(robot, inertia=1.1, stiffness=0.9)
    none = FrictionCompensation.NONE

    def slowest(r, m, bw, method=GainMethod.REDUCED_M0):
        poles, _ = study.joint_poles(r, study.fspc(r, m, q0, method, bw, 0.7, 2.5, friction=none), q0, (0, 1, 2))
        return poles[0].real

    assert slowest(robot, model, 0.8) > 0.5                                  # +1.07
    assert slowest(robot, model, 0.8, GainMethod.FULL) > 0.4                 # +0.86
    assert slowest(robot, model, 7.0) < -5.0                                 # −9.0
    flat = robot.copy()
    flat.model.gravity = pin.Motion.Zero()
    assert slowest(robot, robot, 0.8) > 3.0                                  # +6.8, exact model
    assert slowest(flat, flat, 0.8) < -0.05                                  # −0.17, no gravity
