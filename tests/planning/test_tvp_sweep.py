"""Issue 13's seeded sweeps: the default mode's guarantee and the thesis mode's velocity bound on 3001 dense samples.

Families: joint lines and quadratic Béziers on planar2 and planar2-vertical, Cartesian lines and arcs on puma560;
per draw ṡ_0, ṡ_f uniform in [0, 5] 1/s (30 % at rest each) and the torque scale uniform in [0.6, 1]; both modes
are planned on every draw (a "segment" is one draw). Draw k of family f under seed S is drawn with
``np.random.default_rng([S, f, k])`` alone, so every request is reproducible by its (seed, family, index):
``_request(robots, S, f, k)``.

Contracts, on 3001 samples uniform in t (the checks of test_tvp_guarantee, with the fast dense evaluation below):
* default mode: joint speed ≤ q̇_max (1e-9 relative), torque ≤ 1.005 × the scaled τ_max, ``verify_torque_ratio``
  honest, at_time(t_f) = (1, sdf) to 1e-12;
* thesis mode: joint speed ≤ 1.005 × q̇_max, ≤ 4 DT, the end state;
* a request without a thesis plan raises PlanningError in both modes; the default mode refuses only with the
  typed "alone" error, where e = G + Coulomb alone exceeds the scaled limit (checked with Pinocchio).

The dense evaluation does not reuse the planner's dense check (tvp._guarantee samples ṡ(s) on its own grid through
the DynamicsEvaluator's (5.4) rows): it samples the plan's ``at_time`` on 3001 times, evaluates the path's own
batch ``evaluate`` (q, f', f'') and computes τ = M q̈ + C q̇ + G + r·f_m(r q̇) by the compiled chain's batch RNEA
(`_kernels.path_dynamics_many` fed (q, q̇, q̈): its b + d + e rows are exactly inverse dynamics), 5–7 × faster than
Pinocchio's per-sample calls. Pinocchio stays the reference: every ``PINOCCHIO_EVERY``-th plan is evaluated with
both (``joint_samples``, i.e. ``robot.inverse_dynamics``) and must agree to 1e-9 of τ_max, and the worst plan of
every (family, mode) is re-evaluated with Pinocchio at the end; the figures reported are Pinocchio's.

The large sweep (``-m slow``) runs ``PITOM_SWEEP_SEGMENTS`` draws (default 10⁵, split evenly over the families),
prints progress with ``-s`` and appends JSON lines (progress, every violation, the summary) to
``PITOM_SWEEP_LOG`` (default /tmp/pitom_sweep_<pid>.jsonl), so a long run never loses what it found. Violations are
collected (not raised at the first) and asserted at the end, each with its request.
"""

from __future__ import annotations

import json
import os
import time

import numpy as np
import pytest

import pitom
from pitom.errors import PlanningError
from pitom.path import CartesianArc, JointBezier
from pitom.planning import PlannerMode, plan_segment
from pitom.robot import _kernels

from planning_segments import random_cartesian_segment, random_joint_segment
from test_tvp_guarantee import check_end_state, check_guaranteed, check_thesis, dense_ratios

GUARANTEED, THESIS = PlannerMode.GUARANTEED, PlannerMode.THESIS
FAMILIES = [("planar2", "line"), ("planar2", "bezier"), ("planar2-vertical", "line"), ("planar2-vertical", "bezier"),
            ("puma560", "line"), ("puma560", "arc")]
N_DENSE = 3001
PINOCCHIO_EVERY = 97  # every 97th plan: the compiled torque against Pinocchio's on all its samples
KERNEL_AGREE = 1e-9  # |τ_kernel − τ_Pinocchio| / τ_max: the chain is checked to 1e-10 relative on (5.4)'s rows


def load_robots():
    return {name: pitom.load_robot(name) for name in ("planar2", "planar2-vertical", "puma560")}


def _request(robots, seed, f, k):
    """Draw k of family f under seed: (robot, path, sd0, sdf, torque_scale), from default_rng([seed, f, k]) alone."""
    name, kind = FAMILIES[f]
    robot = robots[name]
    rng = np.random.default_rng([seed, f, k])
    path = (random_joint_segment if robot.dof == 2 else random_cartesian_segment)(kind, robot, rng)
    sd0 = rng.uniform(0, 5) if rng.random() < 0.7 else 0.0
    sdf = rng.uniform(0, 5) if rng.random() < 0.7 else 0.0
    return robot, path, float(sd0), float(sdf), float(rng.uniform(0.6, 1.0))


def _batch_torque(robot, q, qd, qdd, dq, rest):
    """τ = M(q)q̈ + C(q, q̇)q̇ + G(q) + r·f_m(r·q̇) (5.1) at N samples by the compiled chain's RNEA, with the
    one-sided Coulomb term of joint_samples at ṡ = 0 (direction of f'); None if the chain is not compiled.

    path_dynamics_point at (q, q̇, q̈) in place of (q, f', f''): b = M_r q̈ + C(q, q̇)q̇ + r²J_m q̈, d = r²f_v q̇,
    e = G + r·f_c(sign q̇), so b + d + e is the inverse dynamics of Robot.inverse_dynamics."""
    part = robot.kernels.dynamics
    if not part.compiled:
        return None
    a = part.arrays
    code, out = _kernels.path_dynamics_many(a.parent, a.geom, a.drive, np.ascontiguousarray(q),
                                            np.ascontiguousarray(qd), np.ascontiguousarray(qdd))
    assert code == 0, f"non-finite sample {code - 1}"
    tau = out[1] + out[2] + out[3]
    if np.any(rest):  # at rest: Coulomb in the direction of motion f' (q̇ = 0 gave none); no viscous term
        drive = robot.drive
        tau[rest] += drive.link_friction(dq[rest]) - drive.gear_ratio**2 * drive.viscous * dq[rest]
    return tau


def fast_ratios(robot, path, plan, n=N_DENSE, *, with_tau=False):
    """dense_ratios (max joint speed ratio, max torque ratio on n samples uniform in t) by the compiled chain."""
    t = np.linspace(0.0, plan.duration, n)
    s, sd, sdd = plan.at_time(t)
    q, dq, ddq = (np.asarray(x, dtype=float) for x in path.evaluate(s))
    qd = dq * sd[:, None]
    qdd = dq * sdd[:, None] + ddq * (sd**2)[:, None]
    tau = _batch_torque(robot, q, qd, qdd, dq, sd == 0.0)
    if tau is None:
        return dense_ratios(robot, path, plan, n)
    r = float(np.max(np.abs(qd) / plan.qd_limit)), float(np.max(np.abs(tau) / plan.tau_limit))
    return (r, tau) if with_tau else r


def _rest_torque_ratio(robot, path, ts):
    """max_i,s |e_i(s)| / (ts τ_max,i): the torque at (ṡ, s̈) = (0+, 0) from robot.inverse_dynamics, dense s."""
    s = np.linspace(0.0, 1.0, 4001)
    q, dq, _ = path.evaluate(s)
    tau = robot.inverse_dynamics(q, 1e-9 * dq, np.zeros_like(dq))
    return float(np.max(np.abs(tau) / (ts * robot.limits.tau_max)))


class SweepResult:
    """Counts per family and mode, the worst (speed, torque) per (family, mode) with its request, violations."""

    def __init__(self, seed):
        self.seed = seed
        self.draws = [0] * len(FAMILIES)
        self.planned = {}  # (f, mode) → plans
        self.no_plan = [0] * len(FAMILIES)  # no thesis plan: PlanningError in both modes
        self.alone = [0] * len(FAMILIES)  # thesis plan, default mode refused ("alone exceed")
        self.worst = {}  # (f, mode, "speed"|"torque") → [value, k, sd0, sdf, ts]
        self.honest_gap = {}  # f → max(dense torque − verify_torque_ratio) of the default mode
        self.pinocchio_checks = 0
        self.kernel_gap = 0.0  # max |τ_kernel − τ_Pinocchio| / τ_max over the Pinocchio checks
        self.violations = []

    def note(self, f, mode, k, req, vr, tr):
        self.planned[(f, mode)] = self.planned.get((f, mode), 0) + 1
        for what, v in (("speed", vr), ("torque", tr)):
            w = self.worst.get((f, mode, what))
            if w is None or v > w[0]:
                self.worst[(f, mode, what)] = [v, k, *req]

    def table(self):
        rows = []
        for f, (name, kind) in enumerate(FAMILIES):
            row = {"family": f"{name} {kind}", "f": f, "draws": self.draws[f], "no_plan": self.no_plan[f],
                   "alone": self.alone[f], "honest_gap": self.honest_gap.get(f)}
            for mode in (GUARANTEED, THESIS):
                row[f"planned_{mode.name}"] = self.planned.get((f, mode.name), 0)
                for what in ("speed", "torque"):
                    row[f"{mode.name}_{what}"] = self.worst.get((f, mode.name, what))
            rows.append(row)
        return rows


def _draw(robots, res, f, k, log):
    seed = res.seed
    robot, path, sd0, sdf, ts = _request(robots, seed, f, k)
    req = (sd0, sdf, ts)
    where = dict(seed=seed, f=f, family=" ".join(FAMILIES[f]), k=k, sd0=sd0, sdf=sdf, torque_scale=ts)
    res.draws[f] += 1

    def violation(mode, exc):
        res.violations.append(dict(where, mode=mode, error=f"{type(exc).__name__}: {exc}"))
        if log is not None:
            log(dict(event="violation", **res.violations[-1]))

    try:
        thesis = plan_segment(robot, path, sd0, sdf, torque_scale=ts, mode=THESIS)
    except PlanningError:  # no thesis plan (e.g. gravity + Coulomb beyond the scaled limit): none by default
        res.no_plan[f] += 1
        try:
            with pytest.raises(PlanningError):
                plan_segment(robot, path, sd0, sdf, torque_scale=ts)
        except BaseException as exc:  # noqa: BLE001  (pytest's Failed is a BaseException)
            violation("GUARANTEED", exc)
        return
    for mode in (GUARANTEED, THESIS):
        try:
            if mode is THESIS:
                plan = thesis
            else:
                try:
                    plan = plan_segment(robot, path, sd0, sdf, torque_scale=ts)
                except PlanningError as exc:  # only where e = G + Coulomb alone exceeds the limit
                    assert "alone" in str(exc), str(exc)
                    assert _rest_torque_ratio(robot, path, ts) > 1.0
                    res.alone[f] += 1
                    continue
            assert plan.sd0 <= sd0 + 1e-12 and plan.sdf <= sdf + 1e-12
            vr, tr = fast_ratios(robot, path, plan)
            res.note(f, mode.name, k, req, vr, tr)  # recorded before the checks: a violation's figures count too
            if mode is GUARANTEED:
                res.honest_gap[f] = max(res.honest_gap.get(f, -np.inf), tr - plan.verify_torque_ratio)
            (check_guaranteed if mode is GUARANTEED else check_thesis)(robot, path, plan, ratios=lambda *_: (vr, tr))
            if sum(res.planned.values()) % PINOCCHIO_EVERY == 0:
                (_, tr_k), tau_k = fast_ratios(robot, path, plan, with_tau=True)
                tau_p = dense_ratios_tau(robot, path, plan)
                gap = float(np.max(np.abs(tau_k - tau_p) / robot.limits.tau_max))
                res.pinocchio_checks += 1
                res.kernel_gap = max(res.kernel_gap, gap)
                assert gap <= KERNEL_AGREE, gap
        except BaseException as exc:  # noqa: BLE001  (AssertionError, or an unexpected error: recorded)
            if isinstance(exc, KeyboardInterrupt):
                raise
            violation(mode.name, exc)


def dense_ratios_tau(robot, path, plan, n=N_DENSE):
    """The torque samples of dense_ratios (joint_samples: Pinocchio's robot.inverse_dynamics)."""
    from pitom.planning import joint_samples

    return joint_samples(robot, path, plan, np.linspace(0.0, plan.duration, n)).tau


def sweep(n_total, seed, *, log=None, progress_every=0, robots=None):
    """n_total draws split evenly over the families (family f gets n_total // 6, the first n_total % 6 one more),
    interleaved so that a partial run covers every family. Returns a SweepResult."""
    robots = robots or load_robots()
    nf = len(FAMILIES)
    per = [n_total // nf + (f < n_total % nf) for f in range(nf)]
    res = SweepResult(seed)
    t0 = time.time()
    done = 0
    for k in range(max(per)):
        for f in range(nf):
            if k < per[f]:
                _draw(robots, res, f, k, log)
                done += 1
                if progress_every and done % progress_every == 0:
                    rate = (time.time() - t0) / done
                    msg = dict(event="progress", seed=seed, done=done, of=n_total, elapsed_s=round(time.time() - t0, 1),
                               eta_s=round(rate * (n_total - done), 1), violations=len(res.violations),
                               table=res.table())
                    print(f"[sweep] {done}/{n_total} draws, {msg['elapsed_s']:.0f} s, eta {msg['eta_s']:.0f} s, "
                          f"{len(res.violations)} violations", flush=True)
                    if log is not None:
                        log(msg)
    return res


def pinocchio_worst(robots, res):
    """Re-plan the worst request of every (family, mode, figure) and evaluate it with Pinocchio (joint_samples):
    {(f, mode, what): (pinocchio value, kernel value, request)}; the two must agree to KERNEL_AGREE."""
    out = {}
    for (f, mode, what), (v, k, sd0, sdf, ts) in sorted(res.worst.items()):
        robot, path, *_ = _request(robots, res.seed, f, k)
        plan = plan_segment(robot, path, sd0, sdf, torque_scale=ts, mode=PlannerMode[mode])
        vr, tr = dense_ratios(robot, path, plan)
        pv = vr if what == "speed" else tr
        assert abs(pv - v) <= KERNEL_AGREE * max(1.0, v), (f, mode, what, pv, v)
        out[(f, mode, what)] = (pv, v, dict(seed=res.seed, f=f, k=k, sd0=sd0, sdf=sdf, torque_scale=ts))
    return out


def _assert_contracts(res, pin_worst):
    assert not res.violations, json.dumps(res.violations[:5], indent=1)
    for (f, mode, what), (pv, _, req) in pin_worst.items():
        if mode == "GUARANTEED":
            assert pv <= (1.0 + 1e-9 if what == "speed" else 1.005), (FAMILIES[f], mode, what, pv, req)
        elif what == "speed":
            assert pv <= 1.005, (FAMILIES[f], mode, what, pv, req)


def test_seeded_sweep_small():
    """CI: 24 draws (4 per family), seed 1313."""
    robots = load_robots()
    res = sweep(24, 1313, robots=robots)
    _assert_contracts(res, pinocchio_worst(robots, res))
    assert sum(res.planned.values()) >= 40
    assert res.pinocchio_checks == 0 or res.kernel_gap <= KERNEL_AGREE


def test_fast_ratios_equal_pinocchio():
    """The compiled dense evaluation equals joint_samples' (Pinocchio) on the first planned draw of every family,
    both modes, from rest (ṡ_0 = 0: the one-sided Coulomb term) to the drawn ṡ_f."""
    robots = load_robots()
    for f in range(len(FAMILIES)):
        for k in range(20):
            robot, path, _, sdf, ts = _request(robots, 77, f, k)
            try:
                plans = [plan_segment(robot, path, 0.0, sdf, torque_scale=ts, mode=mode) for mode in PlannerMode]
            except PlanningError:
                continue
            break
        else:
            raise AssertionError(f"no plan in 20 draws of {FAMILIES[f]}")
        assert robot.kernels.dynamics.compiled
        for plan in plans:
            (vr, tr), tau = fast_ratios(robot, path, plan, with_tau=True)
            vr_p, tr_p = dense_ratios(robot, path, plan)
            assert np.max(np.abs(tau - dense_ratios_tau(robot, path, plan)) / robot.limits.tau_max) <= KERNEL_AGREE
            assert abs(vr - vr_p) <= 1e-12 * vr_p and abs(tr - tr_p) <= KERNEL_AGREE


@pytest.mark.slow
def test_seeded_sweep_large():
    """10⁵ draws (PITOM_SWEEP_SEGMENTS), seed PITOM_SWEEP_SEED (default 202613); progress with -s, JSON lines in
    PITOM_SWEEP_LOG. Prints the worst figures per family and mode (Pinocchio's) with their requests."""
    n = int(os.environ.get("PITOM_SWEEP_SEGMENTS", "100000"))
    seed = int(os.environ.get("PITOM_SWEEP_SEED", "202613"))
    path = os.environ.get("PITOM_SWEEP_LOG", f"/tmp/pitom_sweep_{os.getpid()}.jsonl")
    t0 = time.time()

    def log(rec):
        with open(path, "a") as fh:
            fh.write(json.dumps(rec, default=str) + "\n")

    log(dict(event="start", n=n, seed=seed, time=time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())))
    print(f"[sweep] {n} draws, seed {seed}, log {path}", flush=True)
    robots = load_robots()
    res = sweep(n, seed, log=log, progress_every=max(1, min(1000, n // 20)), robots=robots)
    pin = pinocchio_worst(robots, res)
    summary = dict(event="summary", n=n, seed=seed, wall_s=round(time.time() - t0, 1), table=res.table(),
                   pinocchio_worst={f"{FAMILIES[f][0]} {FAMILIES[f][1]} {m} {w}": v for (f, m, w), v in pin.items()},
                   pinocchio_checks=res.pinocchio_checks, kernel_gap=res.kernel_gap, violations=res.violations,
                   time=time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()))
    log(summary)
    for row in res.table():
        print(f"[sweep] {row['family']}: {row['draws']} draws, planned G {row['planned_GUARANTEED']} "
              f"T {row['planned_THESIS']}, no plan {row['no_plan']}, default 'alone' {row['alone']}")
    for (f, m, w), (pv, _, req) in pin.items():
        print(f"[sweep]   {FAMILIES[f][0]} {FAMILIES[f][1]} {m} {w}: {pv:.6f} at {req}")
    print(f"[sweep] Pinocchio checks {res.pinocchio_checks}, kernel gap {res.kernel_gap:.2e}, "
          f"{len(res.violations)} violations, {time.time() - t0:.0f} s", flush=True)
    _assert_contracts(res, pin)
    assert sum(res.planned.values()) >= n  # most draws plan in both modes


# ------------------------------------------------------------------ violations the sweep found (reproducers)
# The requests written out (constructor arguments captured from planning_segments; X0 = fk(q0), X1 = X0 with the
# translation X1p), so that they do not depend on the generator. Found by the 10⁵-draw sweep of seed 202613
# (docs/planning.md, section 3); (f, k) is the draw: _request(load_robots(), 202613, f, k) gives the same request.
def _build(robots, d):
    robot = robots[d["robot"]]
    if d["cls"] == "CartesianArc":
        q0 = np.array(d["q0"])
        X0 = robot.fk(q0)
        X1 = X0.copy()
        X1[:3, 3] = d["X1p"]
        path = CartesianArc(robot, X0, d["via"], X1, q0)
    else:
        path = JointBezier(d["ctrl"])
    return robot, path, d["sd0"], d["sdf"], d["ts"]


_ARC_8634 = dict(
    robot='puma560', cls='CartesianArc', f=5, k=8634, sd0=0.0, sdf=2.600010509015828,
    ts=0.6130056956311611,
    q0=[0.19237922364477056, 0.7721332331535976, -3.5424737531750354, 0.41628861228565917, 0.4210063897314953,
        -0.27622016857000464],
    via=[0.6076801398998597, -0.10952933762814689, 0.6131407087826207],
    X1p=[0.6962084812945372, 0.017659453860081872, 0.593450140625865],
)
_BEZ_15394 = dict(
    robot='planar2', cls='JointBezier', f=1, k=15394, sd0=4.54216038911404, sdf=4.8417356465715775,
    ts=0.6027717549838559,
    ctrl=[[0.1349972291928001, -0.6456250499391991], [-0.24178276184201788, -0.3376728154385254],
        [-0.6604107168667193, -0.5857622663428153]],
)
_ARC_98 = dict(
    robot='puma560', cls='CartesianArc', f=5, k=98, sd0=0.0, sdf=0.0,
    ts=0.8294677401466014,
    q0=[0.06404895713651892, 0.650893807648656, -3.0504802046371093, -0.19275899328938007, 0.8565709293807127,
        -0.18663110641832847],
    via=[0.5000786337956821, -0.15545223379412376, 0.5494756594226984],
    X1p=[0.45930201920468255, -0.04468918293053302, 0.4636186767528807],
)
_ARC_10187 = dict(
    robot='puma560', cls='CartesianArc', f=5, k=10187, sd0=0.0, sdf=0.0,
    ts=0.7591246611865226,
    q0=[-0.3647357808944145, 0.8883741459266317, -3.378992006681904, 0.3900990606924519, 0.441281394426833,
        0.02987717230498199],
    via=[0.47872795109185623, -0.3629369928005785, 0.7685856544640298],
    X1p=[0.41575178077114555, -0.47763478312674656, 0.7903094634101373],
)
_BEZ_6680 = dict(
    robot='planar2', cls='JointBezier', f=1, k=6680, sd0=1.1230173964024726, sdf=4.592024903875686,
    ts=0.7255092312716191,
    ctrl=[[0.3309157420264337, -0.5108171816294598], [0.9991273020333158, -0.5060243645949111], [1.2738674506529475,
        0.10311232840463269]],
)
_VBEZ_16117 = dict(
    robot='planar2-vertical', cls='JointBezier', f=3, k=16117, sd0=2.8101572525225045, sdf=0.0,
    ts=0.6174004987355908,
    ctrl=[[1.0062533693134865, 1.955767388885556], [0.5432107090257074, 2.2361848023865596], [0.5528231677419351,
        2.777433388230814]],
)
_VBEZ_241 = dict(
    robot='planar2-vertical', cls='JointBezier', f=3, k=241, sd0=0.0009340003849800382, sdf=4.190474561597959,
    ts=0.6233591748695869,
    ctrl=[[-0.90393900045711, 1.6692824238019952], [-0.443514400202219, 2.268146341032746], [0.11438837576964178,
        2.777433388230814]],
)
_ARC_6285 = dict(
    robot='puma560', cls='CartesianArc', f=5, k=6285, sd0=4.756147401854292, sdf=0.0,
    ts=0.9318491672030231,
    q0=[-0.0060730053859706645, 1.1698656362573425, -3.6030363809381267, 0.32487940567494744, 0.3512670758016637,
        0.39294058093605244],
    via=[0.44977892065477504, -0.16226805996782556, 0.8174555756274127],
    X1p=[0.38943405657791985, -0.2259910830931876, 0.8423564978023153],
)
_ARC_3760 = dict(
    robot='puma560', cls='CartesianArc', f=5, k=3760, sd0=3.5944182337284873, sdf=0.0, ts=0.6176002974841995,
    q0=[0.32306955310397356, 0.445676130665808, -3.095312327423085, -0.407675454960152, 0.43747439711831504,
        0.2769745449080171],
    via=[0.7341638329854823, 0.011388269411542168, 0.5143223000094922],
    X1p=[0.750006780360766, -0.13526224247399443, 0.4822492204046815],
)
_ARC_11514 = dict(
    robot='puma560', cls='CartesianArc', f=5, k=11514, sd0=0.5950892481106801, sdf=0.0,
    ts=0.6895167103595161,
    q0=[0.45905565060638265, 0.30081967845389324, -2.889772822946003, 0.4123320181496095, 0.49930514548516436,
        -0.1580448222860693],
    via=[0.5150629215533672, 0.09693301357229665, 0.4052219980078583],
    X1p=[0.45709616591346247, 0.13423979382653162, 0.5016924164666996],
)
_BEZ_3560 = dict(
    robot='planar2', cls='JointBezier', f=1, k=3560, sd0=3.3114688643275576, sdf=2.670094431058618,
    ts=0.7545314789938726,
    ctrl=[[-1.3554234667605625, -1.2879848625936807], [-1.596352846675425, -0.759579319260534], [-2.141382608128493,
        -0.5590750962083249]],
)

# found by a biased hunt after the fix of k = 3760 (not a sweep draw): the sweep's arc generator fed
# default_rng([9, k]), then sd0 ~ U(2.5, 5), sdf 0 (60 %) else ~ U(0, 5), torque scale ~ U(0.6, 0.7); k = 17955
_ARC_HUNT_17955 = dict(
    robot='puma560', cls='CartesianArc', f=5, k=17955, sd0=2.6501079627354667, sdf=4.410313993702286,
    ts=0.6961399906772561,
    q0=[-0.3071059758598754, 0.7333388725399337, -3.2085450944319236, 0.3081551605098606, 0.31532187460152494,
        -0.25151214253336307],
    via=[0.5155879475645389, -0.3449678938858555, 0.73626350812218],
    X1p=[0.6296387225604128, -0.41067258761295894, 0.7368434965282886],
)

@pytest.fixture(scope="module")
def robots():
    return load_robots()


def _plan(robots, d, mode=GUARANTEED):
    robot, path, sd0, sdf, ts = _build(robots, d)
    return robot, path, plan_segment(robot, path, sd0, sdf, torque_scale=ts, mode=mode)


def test_sweep_default_torque_above_the_guarantee(robots):
    """Issue 13 sweep, the only default-mode torque violation in 10⁵ draws (fixed): a puma560 arc from rest, torque
    scale 0.613, reached 1.0110 × the scaled τ_max on 3001 dense samples (Pinocchio) while verify_torque_ratio
    reported 1.0030. Cause: the last ramp (0.15 of 1.91 s) had 2 sample intervals, one triple, whose second
    difference missed its interior peak; now ≥ 4 per phase."""
    robot, path, plan = _plan(robots, _ARC_8634)
    vr, tr = dense_ratios(robot, path, plan)
    assert vr <= 1.0 + 1e-9  # the speed holds
    assert tr <= 1.005, tr


def test_sweep_verify_torque_ratio_underreported(robots):
    """Issue 13 sweep (fixed): verify_torque_ratio under-reported the dense torque by more than 4e-3 inside the
    segment on 39 of 10⁵ draws, puma560 arcs in the collapsed region, the peak in a final ramp sampled with 2
    intervals: here 1.0012 × reported 0.9756."""
    robot, path, plan = _plan(robots, _ARC_98)
    vr, tr = dense_ratios(robot, path, plan)  # Pinocchio
    assert tr <= 1.005 and vr <= 1.0 + 1e-9  # the guarantee holds
    assert tr <= plan.verify_torque_ratio + 4e-3, (tr, plan.verify_torque_ratio)  # its report does not


def test_sweep_verify_torque_ratio_underreported_at_a_phase_end(robots):
    """Issue 13 sweep (fixed): with ≥ 4 intervals per phase one under-report of item 2 was left, a puma560 arc
    decelerating to rest, 0.99649 × dense, verify_torque_ratio 0.99218: the peak lies in the first of the last
    ramp's intervals (uniform in time, longest in s where ṡ is largest), whose curvature the phase's first second
    difference under-estimated; the end triples now take the second difference extrapolated from their
    neighbour."""
    robot, path, plan = _plan(robots, _ARC_11514)
    vr, tr = dense_ratios(robot, path, plan)
    assert tr <= 1.005 and vr <= 1.0 + 1e-9  # the guarantee holds
    assert tr <= plan.verify_torque_ratio + 4e-3, (tr, plan.verify_torque_ratio)


def test_sweep_at_time_zero_of_an_empty_first_phase(robots):
    """Issue 13 sweep, 26 of 10⁵ draws (fixed): a plan whose first two phases are empty (t_a = t_c = 0) gave
    at_time(0) = (0, ṡ_0, 0), the empty phases' s̈, not the ramp's (−0.841 here); at_time's s̈ is now
    right-continuous (the phase that starts at t)."""
    robot, path, plan = _plan(robots, _BEZ_15394)
    assert plan.t_a == plan.t_c == 0.0
    assert plan.at_time(0.0)[2] == pytest.approx(plan.at_time(1e-12)[2], abs=1e-6)  # s̈ continuous from the right
    vr, tr = dense_ratios(robot, path, plan)
    assert tr <= plan.verify_torque_ratio + 4e-3, (tr, plan.verify_torque_ratio)


def test_sweep_thesis_speed_arc_near_the_wrist_singularity(robots):
    """The sweep's worst thesis-mode speed (16.7 × q̇_max, torque 39.7 ×; 16 puma560 arcs above 1.005 × in 10⁵
    draws): this rest-to-rest arc passes the wrist near its singularity (|q_5| ≥ 0.0065) at s ≈ 0.856, between the
    knots 0.75 and 1, where |f'_4|, |f'_6| peak at 63 while f', f'' at the knots are unremarkable, so neither the
    KLC nor the Hermite of f' showed it. The chord check of the knots (∫ Hermite of f'_i against Δq_i, 1.3) halves
    that interval until the peak is resolved (8 knots added, counted in JT; no DT). The other 15 arcs were the
    fixed-family cap of the speed bound (test_sweep_thesis_speed_bound_on_beziers)."""
    robot, path, plan = _plan(robots, _ARC_10187, THESIS)
    vr, _ = dense_ratios(robot, path, plan)
    assert vr <= 1.005, vr
    assert plan.jacobian_evaluations == plan.klc.knots.size > 5 and plan.dynamics_evaluations <= 4
    assert np.sum((plan.klc.knots > 0.75) & (plan.klc.knots < 1.0)) >= 2


@pytest.mark.parametrize("d", [_BEZ_6680, _VBEZ_16117], ids=["planar2-bezier-6680", "planar2-vertical-bezier-16117"])
def test_sweep_thesis_speed_bound_on_beziers(robots, d):
    """The sweep's joint Béziers above 1.005 × q̇_max in the thesis mode (1.0111 ×, 1.0124 ×; 6 of 10⁵ draws): the
    speed bound between the knots lowered the cruise by one cap taken at the old speed maximum, and on a ramp
    ṡ² = ρ w² + β (5.23) the maximum moves as w falls. The bound is now iterated to hold (f' is exact between
    the knots of a Bézier, so 1 + 1e-9 on the dense samples), with no tangent evaluation beyond the 5 knots."""
    robot, path, plan = _plan(robots, d, THESIS)
    vr, _ = dense_ratios(robot, path, plan)
    assert vr <= 1.0 + 1e-9, vr
    assert plan.jacobian_evaluations == 5 and plan.dynamics_evaluations <= 4
    assert any("between the KLC knots" in m for m in plan.lowered)


def test_sweep_default_refusal_alone_misstated(robots):
    """Issue 13 sweep, 9 of 10⁵ draws (fixed): the default mode refused requests that have a thesis plan with
    'gravity and Coulomb friction alone exceed the torque limit' although e = G + Coulomb is within the scaled
    limit (0.99955 × here): the dense guarantee's tightened sample limit (313.5 N·m against the scaled τ_max
    316.35 N·m) left no rescale and was quoted as the limit. Now more samples are taken instead, and a refusal
    quotes the true limit."""
    robot, path, sd0, sdf, ts = _build(robots, _VBEZ_241)
    plan_segment(robot, path, sd0, sdf, torque_scale=ts, mode=THESIS)  # a thesis plan exists
    assert _rest_torque_ratio(robot, path, ts) < 1.0
    plan = plan_segment(robot, path, sd0, sdf, torque_scale=ts)
    check_guaranteed(robot, path, plan)


def test_sweep_default_guarantee_did_not_converge(robots):
    """Issue 13 sweep, 1 of 10⁵ draws (fixed): the default mode refused a puma560 arc that has a thesis plan, 'the
    dense guarantee did not converge: torque ratio 1.00661 ... after 4 rounds': its short ramps (2 intervals each)
    kept the estimate above 1.004 while the tightening lowered the samples; with ≥ 4 intervals per phase it plans."""
    robot, path, sd0, sdf, ts = _build(robots, _ARC_6285)
    plan_segment(robot, path, sd0, sdf, torque_scale=ts, mode=THESIS)  # a thesis plan exists
    check_guaranteed(robot, path, plan_segment(robot, path, sd0, sdf, torque_scale=ts))


def test_sweep_default_plans_where_the_fixed_family_does_not_converge(robots):
    """The 10⁵ re-run after the fixes (commit c397651, fixed): a puma560 arc braking from ṡ_0 = 3.59 (2.69 after the
    thesis' own free-boundary tuning) that has a thesis plan, refused by the default mode with 'the dense guarantee
    did not converge'. Lowering the cruise w of the fixed family (5.23) steepens the first ramp's braking from ṡ_0,
    so every round placed for the lowered shape found more torque there and lowered w again (0.90 → 0.59 → 0.37)
    until the rounds ran out. Now the rounds run again from the thesis plan with the free family (5.25) alone,
    whose samples uniform in time stay at the same s (every time scales by 1/λ): a plan within the contract (dense,
    Pinocchio), ṡ_0 lowered by λ and reported."""
    robot, path, sd0, sdf, ts = _build(robots, _ARC_3760)
    thesis = plan_segment(robot, path, sd0, sdf, torque_scale=ts, mode=THESIS)  # a thesis plan exists
    plan = plan_segment(robot, path, sd0, sdf, torque_scale=ts)
    check_guaranteed(robot, path, plan)
    assert plan.sd0 <= thesis.sd0 and plan.sdf <= thesis.sdf
    by_guarantee = [ev for ev in plan.report.lowerings if ev.cause == "dense guarantee"]
    if plan.sd0 < thesis.sd0:  # never a silent lowering
        assert any(ev.what == "sd0" and ev.old == thesis.sd0 and ev.new == plan.sd0 for ev in by_guarantee)
    else:
        assert not any(ev.what == "sd0" for ev in by_guarantee)


def test_sweep_default_plans_where_a_short_ramp_never_refined(robots):
    """Found by a biased hunt of 20,000 puma560 arcs (after the fix above): braking from ṡ_0 = 2.52 to the cruise
    0.17 over s_a = 0.05 (0.8 % of t_f = 4.6 s), a thesis plan, refused with 'did not converge': the short ramps
    kept the minimum of 4 intervals while k doubled (18 → 144), so the estimate between samples stayed at 1.00871 in
    every round of both families. The fallback's rounds double that minimum as well: a plan within the contract."""
    robot, path, sd0, sdf, ts = _build(robots, _ARC_HUNT_17955)
    thesis = plan_segment(robot, path, sd0, sdf, torque_scale=ts, mode=THESIS)
    plan = plan_segment(robot, path, sd0, sdf, torque_scale=ts)
    check_guaranteed(robot, path, plan)
    assert plan.sd0 <= thesis.sd0 and plan.sdf <= thesis.sdf
    for what, old, new in (("sd0", thesis.sd0, plan.sd0), ("sdf", thesis.sdf, plan.sdf)):  # reported iff lowered
        assert (new < old) == any(ev.cause == "dense guarantee" and ev.what == what for ev in plan.report.lowerings)


class _PythonRoute:
    """The path without ``compiled_args``: _guarantee then evaluates in Python and calls the kernels one by one."""

    def __init__(self, path):
        self._path = path

    def evaluate(self, s):
        return self._path.evaluate(s)


@pytest.mark.parametrize("d", [_ARC_3760, _ARC_HUNT_17955], ids=["arc-3760", "arc-hunt-17955"])
def test_sweep_fallback_compiled_round_equals_the_python_round(robots, monkeypatch, d):
    """The fallback (free family alone, the minimum per phase doubled) runs on both requests above, and the compiled
    round (_dense.guarantee_round) gives the Python round's plan there (the same kernels one by one)."""
    from pitom.planning import tvp

    robot, path, sd0, sdf, ts = _build(robots, d)
    rounds, guarantee = tvp._rounds, tvp._guarantee
    seen = []
    monkeypatch.setattr(tvp, "_rounds", lambda shp, fallback, *a: seen.append(fallback) or rounds(shp, fallback, *a))
    fast = plan_segment(robot, path, sd0, sdf, torque_scale=ts)
    assert seen == [False, True]  # the fixed family's rounds failed, the fallback's accepted
    # the Python round from the start: the two-call route (tvp._FUSE off; on, the first round runs in the driver's call)
    monkeypatch.setattr(tvp, "_FUSE", False)
    monkeypatch.setattr(tvp, "_guarantee", lambda sh, ev, p, *a, **kw: guarantee(sh, ev, _PythonRoute(p), *a, **kw))
    slow = plan_segment(robot, path, sd0, sdf, torque_scale=ts)
    assert seen == [False, True, False, True]
    for f in ("duration", "t_a", "t_c", "sd0", "sdf", "sd_cruise", "verify_torque_ratio"):
        a, b = float(getattr(fast, f)), float(getattr(slow, f))
        assert abs(a - b) <= 1e-12 * max(1.0, abs(b)), (f, a, b)


@pytest.mark.parametrize("mode", list(PlannerMode))
def test_sweep_end_state_off_by_1_6e_12(robots, mode):
    """Issue 13 sweep (fixed): at_time(t_f) ṡ = 1.982580768052853 against plan.sdf = 1.98258076805602 (1.6e-12
    relative), both modes, a planar2 Bézier cruising to the end (s_c = 1, t_c = t_f): the cruise speed and sdf
    differed by rounding. The driver now sets the cruise to the end's speed, and at_time(t_f) is (1, sdf)."""
    robot, path, plan = _plan(robots, _BEZ_3560, mode)
    check_end_state(plan)
