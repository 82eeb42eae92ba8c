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


def _c3_observer_run(args):
    """One member of ``hunting``: Controller 3 on the 500 Hz observer (or the truth), the plant at
    ``substeps`` RK4 steps per 0.4 ms, optionally with joint damping of ratio ``damping`` on the
    plant only; returns (t, q_r of joints 1-3, stuck fraction of motors 1-3 after t_stop + 0.2 s,
    joint-1 p2p metric of spc_member)."""
    member, observer, substeps, damping, scale = args
    from pitom import load_robot
    from pitom.control.base import FunctionReference
    from pitom.control.observer import LinkObserver
    from pitom.control.spc import GainMethod
    from pitom.sim import ElasticPlant, SafetyLimits, Simulator
    from pitom.studies import spc as study

    with perturbed(member, scale):
        robot = load_robot("heavy6")
        q0 = study.start_pose(robot)
        fn, prof = study.fastest_line_reference(robot, q0, [0.1, 0.1, -0.1])
        model = study.perturbed_model(robot, inertia=1.1, stiffness=0.9)
        real = robot
        if damping:
            real = robot.with_drive(damping=2 * damping * np.sqrt(robot.drive.stiffness * np.diag(robot.link_mass_matrix(q0))))
        plant = ElasticPlant(real, substeps=substeps)
        ctrl = study.fspc(robot, model, q0, GainMethod.FULL, 7.0, 0.7, 2.5,
                          link_states=LinkObserver(model) if observer else None)
        res = Simulator(plant, ctrl, FunctionReference(fn), safety=SafetyLimits(following_error=0.01)).run(
            3.0, plant.static_equilibrium(q0)[0])
    t, n = res.log.t, robot.dof
    after = t > prof.duration + 0.2
    stuck = [float(np.mean(res.log.x[after, 3 * n + j] == 0.0)) for j in range(3)]

    def p2p(lo):
        m = (t >= lo) & (t < lo + 0.2)
        return 1e3 * float(np.ptp(res.log.q_r[m, 0]))

    return t, res.log.q_r[:, :3], stuck, max(p2p(lo) for lo in (1.0, 2.0, 2.8))


def hunting(scale: float = 1e-12, jobs: int = 2) -> str:
    """Controller 3 on the observer (Section 6.5 line, 10 % model error): unperturbed vs member 1
    with the truth and with the observer, at the servo step h and at h/4, and with 1 % joint damping
    in the plant: how far the link traces of joints 1–3 part per 0.25 s window after the stop, and
    the fraction of the post-stop time motors 1–3 are stuck (q̇_m exactly 0)."""
    cfgs = [("truth", False, 1, 0.0), ("observer", True, 1, 0.0), ("observer, h/4", True, 4, 0.0),
            ("observer, plant D 1 %", True, 1, 0.01)]
    args = [(m, obs, sub, damp, scale) for _, obs, sub, damp in cfgs for m in (0, 1)]
    if jobs <= 1:
        runs = [_c3_observer_run(a) for a in args]
    else:
        with ProcessPoolExecutor(jobs) as ex:
            runs = list(ex.map(_c3_observer_run, args))
    lines = []
    for i, (name, *_rest) in enumerate(cfgs):
        (t, qa, sa, ma), (_, qb, sb, mb) = runs[2 * i], runs[2 * i + 1]
        d = np.abs(qa - qb).max(axis=1)
        win = " ".join(f"{d[(t >= lo) & (t < lo + 0.25)].max():.1e}" for lo in np.arange(0.75, 3.0, 0.25))
        lines.append(f"{name:22s} max |Δq_r| [rad] per 0.25 s from 0.75 s: {win}; stuck after the stop "
                     f"{np.round(sa, 2).tolist()} / {np.round(sb, 2).tolist()}; joint-1 p2p {ma:.4f} / {mb:.4f} mrad")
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
    p.add_argument("--study", choices=["compare", "spc", "mechanism", "hunting"], default="compare")
    p.add_argument("--members", type=int, default=6, help="perturbed runs (besides the unperturbed one)")
    p.add_argument("--scale", type=float, default=1e-12, help="std of the initial-state perturbation")
    p.add_argument("--friction", choices=["karnopp", "sign", "off"], default="karnopp",
                   help="motor friction law of the plants (pitom.control.friction.FrictionModel)")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--json", metavar="FILE", help="also write every member's rows to FILE")
    a = p.parse_args(argv)
    if a.study == "mechanism":
        print(mechanism(a.scale))
        return 0
    if a.study == "hunting":
        print(hunting(a.scale, a.jobs))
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
