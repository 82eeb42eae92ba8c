"""Sensitivity of the study metrics to a 1e-12 perturbation of the initial plant state.

Under the plain sign() law of (3.1) (``--friction sign``) the residual vibration after the stop is
not a smooth function of the inputs: at standstill the motors' Coulomb friction f_c·sign(q̇_m), a
discontinuity the fixed-step RK4 of the plant integrates through, switches sign whenever a motor
speed crosses zero, and which step a crossing falls on — hence the friction impulse — is decided by
the last bits of the state. A rounding-level difference (1e-15 in a plan, 1e-12 in the start
state) then moves the post-stop TCP oscillation by up to 1.8× (2.9× on its first mode) on the
low-stiffness loops (Case IV on the observer). Under Karnopp's stick–slip law (the default,
``--friction karnopp``; pitom.control.friction, docs/simulation.md) a stuck motor is held exactly
and every metric agrees over the ensemble to the figures in docs/compare.md.

Ensemble: member 0 = the unperturbed run, members 1..N = every ``Simulator.run`` of the study
started from x0 + ``scale``·ξ, ξ ~ N(0, I) from ``numpy.random.default_rng(member)`` (one draw per
run, in a fixed order). ``--friction sign`` repeats it under the sign() law, ``--friction off`` on
plants without motor friction (the mechanism check).

Run:  .venv/bin/python benchmarks/study_sensitivity.py                 (compare study, 6 members, ≈ 1 min on 2 cores)
      .venv/bin/python benchmarks/study_sensitivity.py --study spc     (Chapter 6 residuals)
      .venv/bin/python benchmarks/study_sensitivity.py --friction sign (the plain law of (3.1))
      .venv/bin/python benchmarks/study_sensitivity.py --friction off  (mechanism check)
      .venv/bin/python benchmarks/study_sensitivity.py --study hunting (Controller 3 on the observer)
      .venv/bin/python benchmarks/study_sensitivity.py --study windows (its statistics vs window length)
Prints, per configuration / case / metric: the unperturbed value, min and max over all members,
and max/min.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from concurrent.futures import ProcessPoolExecutor

import numpy as np

METRICS = ("vibration_mm", "vibration_f1_mm", "settling_mm", "motor_err_j2_mrad", "path_err_mm")


@contextlib.contextmanager
def perturbed(member: int, scale: float = 1e-12, friction="karnopp"):
    """Within the block every ``Simulator.run`` starts from x0 + scale·ξ (member 0: unperturbed), and
    every ElasticPlant built with motor friction uses the law ``friction`` (a FrictionModel value;
    "off" builds them without motor friction), and so does every LinkObserver's motor model (which
    keeps its friction with "off": the mechanism check removes it from the plant only)."""
    from pitom.control.friction import FrictionModel
    from pitom.control.observer import LinkObserver
    from pitom.sim import ElasticPlant, Simulator

    rng = np.random.default_rng(member)
    run0, init0 = Simulator.run, ElasticPlant.__init__

    def run(self, duration, x0, **kw):
        x = np.array(x0, dtype=float)
        if member:
            x = x + scale * rng.standard_normal(x.size)
        return run0(self, duration, x, **kw)

    def init(self, robot, *, friction=FrictionModel.KARNOPP, **kw):
        own = FrictionModel.resolve(friction)
        init0(self, robot, friction=own if own is FrictionModel.OFF else fr, **kw)

    def obs_init(self, robot, *, friction=FrictionModel.KARNOPP, **kw):
        own = FrictionModel.resolve(friction)
        obs0(self, robot, friction=own if own is FrictionModel.OFF or fr is FrictionModel.OFF else fr, **kw)

    fr = FrictionModel.resolve(friction)
    obs0 = LinkObserver.__init__
    Simulator.run, ElasticPlant.__init__, LinkObserver.__init__ = run, init, obs_init
    try:
        yield
    finally:
        Simulator.run, ElasticPlant.__init__, LinkObserver.__init__ = run0, init0, obs0


# ------------------------------------------------------------------------------- compare study
def compare_member(member: int, scale: float = 1e-12, friction="karnopp") -> dict:
    """{(configuration, case): row} of one ensemble member: half circle and joint line under both
    readings (Case II's filter is the same under both: run once per path), Case IV on the observer,
    the 2 × 20 ms double SMA variant (III/IV) and the S-curve mistuned by 5 % (Case I)."""
    import dataclasses

    from pitom.planning.scurve import plan_scurve
    from pitom.studies import compare as C

    BW, DUR = C.FilterReading.BANDWIDTH, C.FilterReading.DURATION
    out = {}
    with perturbed(member, scale, friction):
        for path, pname in ((C.PathKind.HALF_CIRCLE, "arc"), (C.PathKind.JOINT_LINE, "line")):
            st = C.setup(C.StudyOptions(path=path))
            for reading in (BW, DUR):
                opt = C.StudyOptions(path=path, filter_reading=reading)
                for case in C.Case:
                    if case is C.Case.II and reading is DUR:
                        out[f"{pname}-duration", "II"] = out[f"{pname}-bandwidth", "II"]
                        continue
                    out[f"{pname}-{reading.value}", case.value] = C.run_case(case, st, opt).row()
            mis = plan_scurve(st.robot, st.path, first_mode_hz=1.05 * st.scurve.f_n1)
            out[f"{pname}-mistuned-Tj", "I"] = C.run_case(C.Case.I, dataclasses.replace(st, scurve=mis)).row()
            if path is C.PathKind.HALF_CIRCLE:
                out["arc-observer", "IV"] = C.run_case(C.Case.IV, st, C.StudyOptions(observer=True)).row()
                small = C.StudyOptions(double_sma_windows=(0.02, 0.02))
                for case in (C.Case.III, C.Case.IV):
                    out["arc-2x20ms", case.value] = C.run_case(case, st, small).row()
    return out


# ------------------------------------------------------------------------------- spc study
def spc_member(member: int, scale: float = 1e-12, friction="karnopp") -> dict:
    """{(configuration, controller): row} of one member: Section 6.5 (heavy6 line, Controllers 3, 4,
    5 on the 10 % wrong model, tests/control/test_thesis_results.py) and Figure 6.4 (one joint,
    fast reference: peak link error during the motion and after t_f + 0.2 s, f-SPC vs SPC)."""
    from pitom import load_robot
    from pitom.control.base import FunctionReference
    from pitom.control.pd import Feedforward
    from pitom.control.spc import FSPC, CompositeGains, CompositeSPC, GainMethod, SPCGains
    from pitom.sim import ElasticPlant, SafetyLimits, Simulator
    from pitom.studies import spc as study

    out = {}
    with perturbed(member, scale, friction):
        robot = load_robot("heavy6")
        q0 = study.start_pose(robot)
        fn, prof = study.fastest_line_reference(robot, q0, [0.1, 0.1, -0.1])
        model = study.perturbed_model(robot, inertia=1.1, stiffness=0.9)
        plant = ElasticPlant(robot)
        x0 = plant.static_equilibrium(q0)[0]
        for name, ctrl in (("C3 f-SPC", study.fspc(robot, model, q0, GainMethod.FULL, 7.0, 0.7, 2.5)),
                           ("C4 PD rigid FF", study.pd(robot, model, q0, Feedforward.RIGID)),
                           ("C5 PD elastic FF", study.pd(robot, model, q0, Feedforward.ELASTIC))):
            res = Simulator(plant, ctrl, FunctionReference(fn), safety=SafetyLimits(following_error=0.01)).run(
                prof.duration + 1.0, x0)
            row = study.evaluate(robot, res, fn, prof.duration)
            out["6.5 heavy6", name] = {k: row[k] for k in ("residual_mm", "residual_rms_mm", "final_tcp_err_mm",
                                                           "path_err_peak_mm")}
        from pitom.control.observer import LinkObserver

        def p2p_sat(res, lo, hi, joint=0):
            t = res.log.t
            m = (t >= lo) & (t < hi)
            q = res.log.q_r[m, joint]
            return 1e3 * float(q.max() - q.min()), float(res.log.saturated[m].mean())

        safety = SafetyLimits(following_error=0.01)
        c1 = Simulator(plant, study.fspc(robot, model, q0, GainMethod.REDUCED_M0, 7.0, 0.7, 2.5,
                                         link_states=LinkObserver(model)), FunctionReference(fn), safety=safety).run(1.6, x0)
        (e, sat0), (late, sat) = p2p_sat(c1, 0.8, 1.0), p2p_sat(c1, 1.2, 1.4)
        out["6.5 observer", "C1 a=2.5"] = {"p2p_0.8-1.0_mrad": e, "p2p_1.2-1.4_mrad": late, "saturated_0.8-1.0": sat0,
                                           "saturated_1.2-1.4": sat, "t_end_s": c1.t_end}
        c3 = Simulator(plant, study.fspc(robot, model, q0, GainMethod.FULL, 7.0, 0.7, 2.5,
                                         link_states=LinkObserver(model)), FunctionReference(fn), safety=safety).run(3.0, x0)
        out["6.5 observer", "C3"] = {"p2p_max_1-3s_mrad": max(p2p_sat(c3, lo, lo + 0.2)[0] for lo in (1.0, 2.0, 2.8))}
        joint1 = _joint1()
        jm = study.perturbed_model(joint1, inertia=1.1, stiffness=0.9)
        d = np.deg2rad(10.0)
        pr = study.SmoothTVP(sd_max=1.5 / d, sdd_max=3.0 / d, t1=0.01, t2=0.01)
        f1 = study.joint_line_reference([0.0], [d], pr)
        for name, ctrl in (("f-SPC", FSPC(joint1, SPCGains.design(8.0, 0.7, 2.5, GainMethod.FULL), model=jm)),
                           ("SPC", CompositeSPC(joint1, CompositeGains.design(jm, [0.0], 8.0, 0.7, 2.5), model=jm))):
            p1 = ElasticPlant(joint1)
            res = Simulator(p1, ctrl, FunctionReference(f1)).run(pr.duration + 0.5, p1.static_equilibrium(np.zeros(1))[0])
            t = res.log.t
            e = np.array([f1(x)[0][0] for x in t]) - res.log.q_r[:, 0]
            out["6.4 joint1", name] = {"moving_err_mrad": 1e3 * np.abs(e[t <= pr.duration]).max(),
                                       "late_err_urad": 1e6 * np.abs(e[t > pr.duration + 0.2]).max()}
    return out


def mechanism(scale: float = 1e-12) -> str:
    """Case IV on the observer (half circle, bandwidth reading), unperturbed vs member 1, with and
    without motor friction: when the two TCP traces part (first t with |Δ| > 1 nm, 1 µm), and per
    joint the sign changes of the motor speed q̇_m after the reference stops."""
    from pitom.studies import compare as C

    lines = []
    for friction in ("karnopp", "sign", "off"):
        runs = []
        for member in (0, 1):
            with perturbed(member, scale, friction):
                st = C.setup(C.StudyOptions())
                runs.append(C.run_case(C.Case.IV, st, C.StudyOptions(observer=True)))
        a, b = runs
        t = a.log.t
        d = np.linalg.norm(a.tcp - b.tcp, axis=1)
        t_stop = a.cycle_time

        def first(th):
            i = np.flatnonzero(d > th)
            return f"{t[i[0]]:.3f} s" if i.size else "never"

        after = t > t_stop
        qd = a.log.qd_m[after]
        flips = [int(np.count_nonzero(np.diff(np.sign(qd[:, j])) != 0)) for j in range(qd.shape[1])]
        lines.append(f"friction {friction}: stop at {t_stop:.3f} s; |ΔTCP| > 1 nm from {first(1e-9)}, "
                     f"> 1 µm from {first(1e-6)}; max |ΔTCP| {1e3 * d.max():.3g} mm; vibration {1e3 * a.vibration:.4g} vs "
                     f"{1e3 * b.vibration:.4g} mm; q̇_m sign changes after the stop per joint {flips} "
                     f"(of {int(after.sum())} steps)")
    return "\n".join(lines)


class _GravityFrom:
    """The robot ``model`` (what a LinkObserver is built on) with the gravity G(q) of ``truth``:
    link_forward_dynamics(q, q̇, τ) = M̂⁻¹(τ − Ĉq̇ − G) — to tell the observer's gravity error from
    the rest of the 10 % model error (``hunting``). Everything else is the model's."""

    def __init__(self, model, truth):
        self._model, self._truth = model, truth

    def __getattr__(self, name):
        return getattr(self._model, name)

    def gravity(self, q):
        return self._truth.gravity(q)

    def link_forward_dynamics(self, q, qd, tau):
        return self._model.link_forward_dynamics(q, qd, tau + self._model.gravity(q) - self._truth.gravity(q))


def _c3_observer_run(args):
    """One member of ``hunting`` / ``windows``: Controller 3 on the 500 Hz observer (or the truth)
    on the Section 6.5 line, the plant at ``substeps`` RK4 steps per 0.4 ms, optionally with joint
    damping of ratio ``damping`` on the plant only, for ``duration`` s (default 3.0), the
    controllers' and the observer's model off by ``model_error`` (default 0.1: +10 % inertia,
    −10 % stiffness); with ``observer_gravity_exact`` the observer's model keeps that error but
    takes G(q) from the true robot (``_GravityFrom``). args = (member, observer, substeps, damping,
    scale[, duration[, model_error[, observer_gravity_exact]]]).
    Returns a dict: t, q_r of joints 1–3, the TCP [m], ``stuck`` (motors 1–3 at exactly zero speed,
    per step), ``saturated`` (per step), t_stop, ``stuck_after`` (stuck fraction of motors 1–3
    after t_stop + 0.2 s) and ``p2p_metric`` (joint 1's figure of spc_member, max peak-to-peak over
    1.0–1.2, 2.0–2.2, 2.8–3.0 s [mrad])."""
    member, observer, substeps, damping, scale, *rest = args
    duration = rest[0] if rest else 3.0
    error = rest[1] if len(rest) > 1 else 0.1
    gravity_exact = rest[2] if len(rest) > 2 else False
    from pitom import load_robot
    from pitom.analysis.metrics import tcp_positions
    from pitom.control.base import FunctionReference
    from pitom.control.observer import LinkObserver
    from pitom.control.spc import GainMethod
    from pitom.sim import ElasticPlant, SafetyLimits, Simulator
    from pitom.studies import spc as study

    with perturbed(member, scale):
        robot = load_robot("heavy6")
        q0 = study.start_pose(robot)
        fn, prof = study.fastest_line_reference(robot, q0, [0.1, 0.1, -0.1])
        model = study.perturbed_model(robot, inertia=1.0 + error, stiffness=1.0 - error)
        real = robot
        if damping:
            real = robot.with_drive(damping=2 * damping * np.sqrt(robot.drive.stiffness * np.diag(robot.link_mass_matrix(q0))))
        plant = ElasticPlant(real, substeps=substeps)
        om = _GravityFrom(model, robot) if gravity_exact else model
        ctrl = study.fspc(robot, model, q0, GainMethod.FULL, 7.0, 0.7, 2.5,
                          link_states=LinkObserver(om) if observer else None)
        res = Simulator(plant, ctrl, FunctionReference(fn), safety=SafetyLimits(following_error=0.01)).run(
            duration, plant.static_equilibrium(q0)[0])
    t, n = res.log.t, robot.dof
    stuck = res.log.x[:, 3 * n:3 * n + 3] == 0.0
    after = t > prof.duration + 0.2

    def p2p(lo):
        m = (t >= lo) & (t < lo + 0.2)
        return 1e3 * float(np.ptp(res.log.q_r[m, 0]))

    return {"t": t, "q_r": res.log.q_r[:, :3], "tcp": tcp_positions(robot, res.log.q_r), "stuck": stuck,
            "saturated": np.asarray(res.log.saturated, dtype=bool), "t_stop": prof.duration,
            "completed": bool(res.completed),
            "stuck_after": [float(np.mean(stuck[after, j])) for j in range(3)],
            "p2p_metric": max(p2p(lo) for lo in (1.0, 2.0, 2.8)) if duration >= 3.0 else float("nan")}


def hunting(scale: float = 1e-12, jobs: int = 2) -> str:
    """Controller 3 on the observer (Section 6.5 line, 10 % model error): unperturbed vs member 1
    with the truth and with the observer, at the servo step h and at h/4, and with 1 % joint damping
    in the plant, and on the observer with an exact model and with the model's error but the true
    gravity in the observer (``_GravityFrom``): how far the link traces of joints 1–3
    part per 0.25 s window after the stop, and the fraction of the post-stop time motors 1–3 are
    stuck (q̇_m exactly 0)."""
    cfgs = [("truth", False, 1, 0.0, 0.1, False), ("observer", True, 1, 0.0, 0.1, False),
            ("observer, h/4", True, 4, 0.0, 0.1, False),
            ("observer, plant D 1 %", True, 1, 0.01, 0.1, False), ("observer, exact model", True, 1, 0.0, 0.0, False),
            ("observer, exact G", True, 1, 0.0, 0.1, True)]
    args = [(m, obs, sub, damp, scale, 3.0, err, g) for _, obs, sub, damp, err, g in cfgs for m in (0, 1)]
    if jobs <= 1:
        runs = [_c3_observer_run(a) for a in args]
    else:
        with ProcessPoolExecutor(jobs) as ex:
            runs = list(ex.map(_c3_observer_run, args))
    lines = []
    for i, (name, *_rest) in enumerate(cfgs):
        a, b = runs[2 * i], runs[2 * i + 1]
        t = a["t"]
        d = np.abs(a["q_r"] - b["q_r"]).max(axis=1)
        win = " ".join(f"{d[(t >= lo) & (t < lo + 0.25)].max():.1e}" for lo in np.arange(0.75, 3.0, 0.25))
        lines.append(f"{name:22s} max |Δq_r| [rad] per 0.25 s from 0.75 s: {win}; stuck after the stop "
                     f"{np.round(a['stuck_after'], 2).tolist()} / {np.round(b['stuck_after'], 2).tolist()}; "
                     f"joint-1 p2p {a['p2p_metric']:.4f} / {b['p2p_metric']:.4f} mrad")
    return "\n".join(lines)


# ------------------------------------------------------ window statistics of the hunting (issue 10)
WINDOW_START = 1.0                              # s: the first window of spc_member's figure (stop 0.76 s)
WINDOW_LENGTHS = (0.2, 0.5, 1.0, 2.0, 4.0, 8.0)  # s
WINDOW_STATS = ("p2p", "rms", "envelope")
PLATEAU = (5.0, 9.0)                            # s: joint 1's late window (motor 1 stuck for good)


def window_ensemble(members: int = 6, scale: float = 1e-12, jobs: int = 2, duration: float = 9.0,
                    model_error: float = 0.1, damping: float = 0.0) -> list[dict]:
    """[member 0 (unperturbed), 1..members] runs of Controller 3 on the observer for ``duration`` s
    (``_c3_observer_run``; every member's one run starts from x0 + scale·ξ, ξ the first draw of
    ``default_rng(member)`` — not the same draws as spc_member, whose sixth run it is)."""
    args = [(m, True, 1, damping, scale, duration, model_error) for m in range(members + 1)]
    if jobs <= 1:
        return [_c3_observer_run(a) for a in args]
    with ProcessPoolExecutor(jobs) as ex:
        return list(ex.map(_c3_observer_run, args))


def window_statistic(t, q, lo: float, length: float, kind: str, sub: float = 0.2) -> float:
    """A statistic of the link trace q over [lo, lo + length): ``p2p`` the peak-to-peak, ``rms``
    the RMS about the window's mean, ``envelope`` the mean of the peak-to-peak over consecutive
    ``sub``-second pieces, the last one cut at the window's end (the oscillation's mean size,
    insensitive to a slow drift of its centre)."""
    hi = lo + length - 1e-9
    m = (t >= lo) & (t < hi)
    x = q[m]
    if kind == "p2p":
        return float(np.ptp(x))
    if kind == "rms":
        return float(np.sqrt(np.mean((x - x.mean()) ** 2)))
    if kind == "envelope":
        return float(np.mean([np.ptp(q[(t >= a) & (t < min(a + sub - 1e-9, hi))]) for a in np.arange(lo, hi, sub)]))
    raise ValueError(kind)


def window_spreads(runs: list[dict], lengths=WINDOW_LENGTHS, start: float = WINDOW_START) -> dict:
    """{(joint 1..3, statistic, length): array over the members [rad]} of ``window_statistic``."""
    out = {}
    for j in range(3):
        for kind in WINDOW_STATS:
            for length in lengths:
                out[j + 1, kind, length] = np.array([window_statistic(r["t"], r["q_r"][:, j], start, length, kind)
                                                     for r in runs])
    return out


def window_residuals(runs: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """Over the members: the study row's TCP residual [mm] (``evaluate``: max ‖p − p_settled‖ over
    [t_stop + 0.1, t_stop + 1.0], settled = mean of the last 0.1 s), and the same over
    [t_stop + 0.1, end of the run]."""
    from pitom.analysis.metrics import residual_vibration

    row, long = [], []
    for r in runs:
        t, p, ts = r["t"], r["tcp"], r["t_stop"]
        m = t <= ts + 1.0 + 1e-9
        row.append(1e3 * residual_vibration(t[m], p[m], ts + 0.1).amplitude)
        long.append(1e3 * residual_vibration(t, p, ts + 0.1).amplitude)
    return np.array(row), np.array(long)


def windows(members: int = 6, scale: float = 1e-12, jobs: int = 2, model_error: float = 0.1,
            damping: float = 0.0) -> str:
    """Is there a well-posed statistic of Controller 3's post-stop hunting on the observer? Per joint
    1–3 and statistic (``window_statistic``) over [1.0, 1.0 + L] s, L = 0.2 … 8 s: min, max and
    max/min over the ensemble (``window_ensemble``, 9 s runs); joint 1's late plateau (5–9 s) per
    member; the stuck fractions; the TCP residual; spc_member's joint-1 figure on this ensemble."""
    runs = window_ensemble(members, scale, jobs, model_error=model_error, damping=damping)
    lines = [f"Controller 3 on the observer, {members} members + unperturbed, 9 s, model error {model_error:g}, "
             f"plant damping {damping:g}; all completed: {all(r['completed'] for r in runs)}, "
             f"saturated steps after the stop: {sum(int(r['saturated'][r['t'] > r['t_stop']].sum()) for r in runs)}",
             f"{'joint':5s} {'statistic':9s} " + " ".join(f"{f'[1, {WINDOW_START + L:g}] s':>27s}" for L in WINDOW_LENGTHS)]
    sp = window_spreads(runs)
    for j in (1, 2, 3):
        for kind in WINDOW_STATS:
            cells = []
            for L in WINDOW_LENGTHS:
                v = 1e6 * sp[j, kind, L]
                cells.append(f"{v.min():8.2f}–{v.max():8.2f} ({v.max() / v.min():5.3f})")
            lines.append(f"{j:<5d} {kind:9s} " + " ".join(f"{c:>27s}" for c in cells))
    lines.append("[µrad: min–max over the members (max/min)]")
    lo, hi = PLATEAU
    for i, r in enumerate(runs):
        t, q = r["t"], r["q_r"][:, 0]
        late = (t >= lo) & (t < hi)
        pieces = [np.ptp(q[(t >= a) & (t < a + 0.4 - 1e-9)]) for a in np.arange(lo, hi - 1e-9, 0.4)]
        x = q[late] - q[late].mean()
        f = np.fft.rfftfreq(x.size, t[1] - t[0])[np.argmax(np.abs(np.fft.rfft(x)))]
        lines.append(f"member {i}: joint 1 over {lo:g}–{hi:g} s p2p {1e6 * np.ptp(q[late]):6.2f} µrad, 0.4 s pieces "
                     f"{1e6 * min(pieces):6.2f}–{1e6 * max(pieces):6.2f} µrad, at {f:.2f} Hz; motors 1–3 stuck "
                     f"{np.round(r['stuck'][late].mean(axis=0), 3).tolist()}; spc_member's joint-1 figure "
                     f"{r['p2p_metric']:.5f} mrad")
    v = np.array([r["p2p_metric"] for r in runs])
    lines.append(f"spc_member's joint-1 figure on this ensemble: {v.min():.5f}–{v.max():.5f} mrad ({v.max() / v.min():.3f})")
    row, long = window_residuals(runs)
    lines.append(f"TCP residual, study row (t_stop + 0.1 … t_stop + 1 s): {row.min():.4f}–{row.max():.4f} mm "
                 f"({row.max() / row.min():.3f}); over t_stop + 0.1 … 9 s: {long.min():.4f}–{long.max():.4f} mm "
                 f"({long.max() / long.min():.3f})")
    return "\n".join(lines)


def _joint1():
    """The one-joint HS165 robot of tests/control/conftest.py (Figure 6.2)."""
    import importlib.util
    import pathlib
    import tempfile

    from pitom import load_robot

    here = pathlib.Path(__file__).resolve().parents[1] / "tests" / "control" / "conftest.py"
    spec = importlib.util.spec_from_file_location("_control_conftest", here)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    with tempfile.TemporaryDirectory() as d:
        path = pathlib.Path(d) / "joint1.toml"
        path.write_text(mod.ONE_JOINT)
        return load_robot(path)


def ensemble(kind: str = "compare", members: int = 6, scale: float = 1e-12, friction="karnopp", jobs: int = 2):
    """[member 0 (unperturbed), 1..members] results of ``compare_member`` / ``spc_member``."""
    fn = {"compare": compare_member, "spc": spc_member}[kind]
    ids = list(range(members + 1))
    if jobs <= 1:
        return [fn(m, scale, friction) for m in ids]
    with ProcessPoolExecutor(jobs) as ex:
        return list(ex.map(fn, ids, [scale] * len(ids), [friction] * len(ids)))


def table(results: list[dict], metrics=None) -> str:
    keys = list(results[0])
    lines = [f"{'configuration':18s} {'case':17s} {'metric':18s} {'unperturbed':>12s} {'min':>10s} {'max':>10s} {'max/min':>8s}"]
    for key in keys:
        for metric in (metrics or results[0][key]):
            if metric not in results[0][key]:
                continue
            v = np.array([r[key][metric] for r in results], dtype=float)
            ratio = v.max() / v.min() if v.min() > 0 else float("inf")
            lines.append(f"{key[0]:18s} {key[1]:17s} {metric:18s} {v[0]:12.5g} {v.min():10.5g} {v.max():10.5g} {ratio:8.3f}")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--study", choices=["compare", "spc", "mechanism", "hunting", "windows"], default="compare")
    p.add_argument("--members", type=int, default=6, help="perturbed runs (besides the unperturbed one)")
    p.add_argument("--scale", type=float, default=1e-12, help="std of the initial-state perturbation")
    p.add_argument("--friction", choices=["karnopp", "sign", "off"], default="karnopp",
                   help="motor friction law of the plants (pitom.control.friction.FrictionModel)")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--model-error", type=float, default=0.1,
                   help="--study windows: the controllers' and observer's model error (+e inertia, −e stiffness)")
    p.add_argument("--plant-damping", type=float, default=0.0,
                   help="--study windows: joint damping ratio added to the plant only")
    p.add_argument("--json", metavar="FILE", help="also write every member's rows to FILE")
    a = p.parse_args(argv)
    if a.study == "mechanism":
        print(mechanism(a.scale))
        return 0
    if a.study == "hunting":
        print(hunting(a.scale, a.jobs))
        return 0
    if a.study == "windows":
        print(windows(a.members, a.scale, a.jobs, a.model_error, a.plant_damping))
        return 0
    res = ensemble(a.study, a.members, a.scale, a.friction, a.jobs)
    print(f"{a.study} study, {a.members} members + unperturbed, x0 + {a.scale:g}·N(0, I), friction {a.friction}")
    print(table(res, METRICS if a.study == "compare" else None))
    if a.json:
        import json

        with open(a.json, "w") as f:
            json.dump([{f"{k[0]}/{k[1]}": v for k, v in r.items()} for r in res], f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
