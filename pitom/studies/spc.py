"""The Chapter 6 experiment (Section 6.5, Table 6.1) in simulation: heavy6 (the HS165 stand-in) near
its outstretched, high-inertia pose moves its TCP 100 mm along X+, Y+ and Z− at once, as fast as the
drives allow, with Controllers 1–5:

1, 2, 3  f-SPC with gains from the reduced model on M_0 (6.57), on M_ε (6.66), the full model (6.72)
4        cascaded PD + rigid feedforward (3.6) (the industrial default)
5        cascaded PD + elastic feedforward (4.27)/(4.29)

Per controller: peak and RMS TCP path error during motion, residual TCP vibration and its settling
time after the stop, the final pose error (TCP distance to the target, per-joint link error), peak
motor torque, and how the run ended (the safety stop's reason, 10 mrad
following error). The controllers' model is exact (``--model-error 0``) or off by the given fraction
on the link inertia (+) and the joint stiffness (−), as in Section 6.4 (default 0.1). The f-SPC runs
on joints 1–3 (the wrist on Controller 5's PD, as on the HS165), once on the link truth and once on
the observer (:class:`~pitom.control.observer.LinkObserver`, 500 Hz; ``--no-observer`` skips it);
two more rows run Controller 1 at a = 1.8, violating (6.64), and at a = 2.2 as its stable control.
The f-SPC rows on the link truth also give ``loop_max_re_1_s``, the largest real part of the poles
of the sampled loop linearized about the start pose (:func:`sampled_loop_poles`): > 0 is unstable
(the 10 mrad following-error stop alone does not tell — it also trips for stable gains), and
``fspc_max_re_1_s`` / ``fspc_poles_1_s``, the same for the poles of the f-SPC joints alone
(:func:`joint_poles`, by participation), which separate the controllers. Results and
discussion: docs/control.md, Section 8.

The reference: a trapezoidal velocity profile of the path parameter, filtered by a double SMA
(4.23) analytically (so all four derivatives are exact), mapped through the IK of the line (joints
1–3, wrist held; a degree-7 spline of the IK on 401 points, chain rule to the 4th derivative); its
speed is scaled until the rigid model asks 90 % of a motor's peak torque.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import make_interp_spline

DESCRIPTION = "Chapter 6 / Table 6.1: f-SPC vs PD + rigid/elastic feedforward on heavy6, 100 mm X+Y+Z- line"


# ---------------------------------------------------------------------- references
@dataclass(frozen=True)
class SmoothTVP:
    """A rest-to-rest trapezoidal velocity profile of s ∈ [0, 1] (peak speed ``sd_max`` [1/s],
    acceleration ``sdd_max`` [1/s²]) filtered by a double SMA of windows T1, T2 [s], evaluated
    analytically: each acceleration step c·H(t − τ) contributes c/(T1T2)·Σ ±P(t − τ − shift),
    P(x) = x⁴/24 for x > 0, shifts 0 (+), T1 (−), T2 (−), T1 + T2 (+). Duration = TVP + T1 + T2."""

    sd_max: float
    sdd_max: float
    t1: float
    t2: float

    @property
    def _steps(self):
        v, a = self.sd_max, self.sdd_max
        ta = v / a
        if a * ta * ta >= 1.0:  # triangular
            ta = math.sqrt(1.0 / a)
            tc = 0.0
        else:
            tc = (1.0 - a * ta * ta) / v
        return [(a, 0.0), (-a, ta), (-a, ta + tc), (a, 2 * ta + tc)], 2 * ta + tc

    @property
    def duration(self) -> float:
        return self._steps[1] + self.t1 + self.t2

    def at(self, t: float) -> tuple:
        """(s, ṡ, s̈, s⁽³⁾, s⁽⁴⁾) at one time t [s] (plain floats; the servo-rate path)."""
        steps, _ = self._steps
        scale = 1.0 / (self.t1 * self.t2)
        out = [0.0, 0.0, 0.0, 0.0, 0.0]
        for c, tau in steps:
            for sh, sg in ((0.0, 1.0), (self.t1, -1.0), (self.t2, -1.0), (self.t1 + self.t2, 1.0)):
                x = t - tau - sh
                if x > 0:
                    w = sg * c * scale
                    x2 = x * x
                    out[0] += w * x2 * x2 / 24.0
                    out[1] += w * x2 * x / 6.0
                    out[2] += w * x2 / 2.0
                    out[3] += w * x
                    out[4] += w
        return tuple(out)

    def derivatives(self, t) -> np.ndarray:
        """(s, ṡ, s̈, s⁽³⁾, s⁽⁴⁾) at times t [s], shape (5, N)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        out = np.zeros((5, t.size))
        steps, _ = self._steps
        shifts = [(0.0, 1.0), (self.t1, -1.0), (self.t2, -1.0), (self.t1 + self.t2, 1.0)]
        fact = [24.0, 6.0, 2.0, 1.0, 1.0]
        for c, tau in steps:
            for sh, sg in shifts:
                x = np.maximum(t - tau - sh, 0.0)
                on = (t - tau - sh) > 0
                for k in range(5):
                    p = x ** (4 - k) / fact[k] if k < 4 else on.astype(float)
                    out[k] += sg * c / (self.t1 * self.t2) * p
        return out


class JointPathReference:
    """q(t) = f(s(t)) for a joint path given as a degree-7 spline f(s) (so f⁽⁴⁾ is continuous) and a
    :class:`SmoothTVP`; derivatives by the chain rule (Faà di Bruno):
    q̇ = f'ṡ, q̈ = f''ṡ² + f's̈, q⁽³⁾ = f'''ṡ³ + 3f''ṡs̈ + f's⁽³⁾,
    q⁽⁴⁾ = f''''ṡ⁴ + 6f'''ṡ²s̈ + f''(3s̈² + 4ṡs⁽³⁾) + f's⁽⁴⁾. Held after the end."""

    def __init__(self, s_grid, q_grid, profile: SmoothTVP):
        self.spline = make_interp_spline(np.asarray(s_grid, float), np.asarray(q_grid, float), k=7)
        self._d = [self.spline.derivative(k) for k in range(1, 5)]
        self.profile = profile

    def __call__(self, t):
        s = self.profile.at(min(max(float(t), 0.0), self.profile.duration + 1.0))
        s0 = min(max(s[0], 0.0), 1.0)
        f0 = self.spline(s0)
        f1, f2, f3, f4 = (d(s0) for d in self._d)
        _, v, a, j, sn = s
        return (
            f0,
            f1 * v,
            f2 * v * v + f1 * a,
            f3 * v**3 + 3 * f2 * v * a + f1 * j,
            f4 * v**4 + 6 * f3 * v * v * a + f2 * (3 * a * a + 4 * v * j) + f1 * sn,
        )


def joint_line_reference(q0, dq, profile: SmoothTVP):
    """fn(t) -> (q, q̇, q̈, q⁽³⁾, q⁽⁴⁾) of the joint-space line q0 + dq·s(t) [rad] with s from
    ``profile`` (exact derivatives)."""
    q0 = np.asarray(q0, dtype=float)
    dq = np.asarray(dq, dtype=float)

    def fn(t):
        s = profile.at(float(t))
        return (q0 + dq * s[0], dq * s[1], dq * s[2], dq * s[3], dq * s[4])

    return fn


def line_ik(robot, q0, displacement, *, points: int = 401, joints=(0, 1, 2)):
    """Joint positions (points, dof) along the straight TCP line from fk(q0) by ``displacement`` [m]
    (position only; the other joints held), by Newton steps on the position Jacobian of ``joints``.
    Returns (s_grid, q_grid)."""
    from ..errors import PlanningError

    q = np.array(q0, dtype=float)
    p0 = robot.fk(q)[:3, 3]
    idx = list(joints)
    s_grid = np.linspace(0.0, 1.0, points)
    out = np.empty((points, robot.dof))
    for i, s in enumerate(s_grid):
        target = p0 + s * np.asarray(displacement, float)
        for _ in range(50):
            err = target - robot.fk(q)[:3, 3]
            if np.linalg.norm(err) < 1e-12:
                break
            jac = robot.jacobian(q)[:3, idx]
            q[idx] += np.linalg.solve(jac, err)
        else:
            raise PlanningError(f"line IK did not converge at s = {s:.4g} (residual {np.linalg.norm(err):.3g} m)")
        out[i] = q
    return s_grid, out


def fastest_line_reference(robot, q0, displacement, *, torque_fraction: float = 0.9, window: float = 0.02,
                           speed_fraction: float = 0.9):
    """A :class:`JointPathReference` along the line, its TVP scaled (shape: peak speed reached after
    a quarter of the path) until the rigid feedforward (3.6) asks ``torque_fraction`` of some motor's
    peak torque or ``speed_fraction`` of a joint's speed limit. Returns (reference_fn, profile)."""
    s_grid, q_grid = line_ik(robot, q0, displacement)
    d = robot.drive

    def ratio(scale):
        prof = SmoothTVP(sd_max=scale, sdd_max=4.0 * scale * scale, t1=window, t2=window)
        fn = JointPathReference(s_grid, q_grid, prof)
        ts = np.linspace(0.0, prof.duration, 120)
        worst = 0.0
        for t in ts:
            q, qd, qdd, *_ = fn(t)
            u = robot.inverse_dynamics(q, qd, qdd) / d.gear_ratio
            worst = max(worst, np.max(np.abs(u) / d.motor_torque_max) / torque_fraction,
                        np.max(np.abs(qd) / robot.limits.qd_max) / speed_fraction)
        return worst

    lo, hi = 0.1, 50.0
    for _ in range(24):
        mid = math.sqrt(lo * hi)
        if ratio(mid) > 1.0:
            hi = mid
        else:
            lo = mid
    prof = SmoothTVP(sd_max=lo, sdd_max=4.0 * lo * lo, t1=window, t2=window)
    return JointPathReference(s_grid, q_grid, prof), prof


def perturbed_model(robot, *, inertia: float = 1.0, stiffness: float = 1.0):
    """A copy of ``robot`` whose link masses and inertias are scaled by ``inertia`` and joint
    stiffnesses by ``stiffness`` (the model a controller believes, Section 6.4's uncertainty), by
    :meth:`pitom.robot.model.Robot.perturbed` (provenance kept, the perturbation recorded)."""
    return robot.perturbed(inertia_scale=inertia, stiffness_scale=stiffness, name=robot.name + "-model")


# ---------------------------------------------------------------------- study
START_BEND = np.array([0.0, -0.3, 0.7, 0.0, 0.0, 0.0])  # from 'outstretched': the line must stay in reach


def start_pose(robot):
    """The line's start: heavy6 'outstretched' with the elbow bent by 0.7 rad and the shoulder by
    −0.3 rad, so that a 100 mm X+ move stays inside the reach (from the fully stretched pose X+ is
    outside the workspace; with a smaller bend the line crosses the elbow singularity) and the
    smallest singular value of the position Jacobian stays ≥ 0.17 m; the arm is still nearly
    horizontal (high inertia: lowest locked-motor mode 7.2 Hz vs 6.9 Hz outstretched)."""
    return np.array(robot.configuration("outstretched")) + START_BEND


# the CLI's bounds of this study's flags beyond pitom.cli's (by dest): the residual vibration is measured from
# RESIDUAL_DELAY after the stop about the mean of the log's last RESIDUAL_TAIL (:func:`evaluate`), so the run must go
# on that long after the stop (--settle 0.05 ran every case and then failed with "no samples in the window";
# user trial 3, F19)
def _flag_bounds() -> dict:
    need = RESIDUAL_DELAY + RESIDUAL_TAIL
    return {"settle": {"at_least": need, "why": f"the residual vibration is measured from {RESIDUAL_DELAY:g} s after "
                                                f"the stop about the mean of the last {RESIDUAL_TAIL:g} s"}}


def configure(parser) -> None:
    parser.add_argument("--bandwidth", type=float, default=7.0, help="slow bandwidth [Hz] (thesis: 7-8)")
    parser.add_argument("--zeta", type=float, default=0.7)
    parser.add_argument("--a", type=float, default=2.5, help="time-scale ratio a of (6.57)")
    parser.add_argument("--model-error", type=float, default=0.1,
                        help="relative error of the controllers' link inertia (+) and stiffness (-)")
    parser.add_argument("--settle", type=float, default=1.0, help="time simulated after the stop [s]")
    parser.add_argument("--following-error", type=float, default=0.01,
                        help="the safety stop's following-error bound [rad, link side]")
    parser.add_argument("--no-observer", action="store_true", help="skip the f-SPC runs on the observer")
    parser.add_argument("--second-derivative", choices=("full", "simplified"), default="full",
                        help="tau-derivatives of the elastic feedforward (4.32) (full) or (4.33) (simplified)")
    parser.add_argument("--observer-between-ticks", choices=("hold", "motor"), default="hold",
                        help="LinkObserver's estimate between its 500 Hz ticks")
    parser.add_argument("--fspc-joints", choices=("arm", "all"), default="arm",
                        help="f-SPC on joints 1-3 (wrist on Controller 5's PD, as on the HS165) or on all six")
    parser.add_argument("--fspc-friction", choices=("measured", "reference"), default="measured",
                        help="f-SPC friction compensation: f_m of the encoder speed or of the reference (4.27)")
    parser.add_argument("--delay-samples", type=int, default=0,
                        help="condition: servo periods of platform delay between every controller and the drive")
    parser.add_argument("--encoder-counts", type=int, default=None,
                        help="condition: motor encoder resolution [counts/rev], speed by backward difference")
    parser.add_argument("--extra-mode", type=float, default=None, metavar="RATIO",
                        help="condition: plant with one unmodeled mode per joint (second elasticity, gearbox "
                             "output inertia) at RATIO x the joint's locked-motor frequency (pitom.sim.extramode)")
    parser.add_argument("--extra-mode-damping", type=float, default=None,
                        help="damping ratio of the --extra-mode ring (default 0.02; only with --extra-mode)")


def fspc(robot, model, q0, method, bandwidth, zeta, a, *, link_states=None, friction=None, joints=(0, 1, 2),
         second_derivative="full"):
    """Controllers 1–3: f-SPC on ``joints`` (default 1–3, as on the HS165; ``None`` = all), the
    others on Controller 5's PD. ``friction``: a FrictionCompensation (default MEASURED, see
    docs/control.md Section 5); ``second_derivative``: of the elastic feedforward."""
    from ..control import CascadedPDGains
    from ..control.linkstate import FrictionCompensation
    from ..control.spc import FSPC, SPCGains

    g = SPCGains.design(bandwidth, zeta, a, method, check=False)
    return FSPC(robot, g, model=model, link_states=link_states, joints=joints,
                pd_gains=CascadedPDGains.by_bandwidth(model, q0), second_derivative=second_derivative,
                friction=FrictionCompensation.MEASURED if friction is None else friction)


def sampled_loop_map(robot, controller, q_hold, *, rel_step: float = 1e-6, plant=None) -> np.ndarray:
    """The one-period map x_k → x_{k+1} [m × m] of the sampled closed loop linearized about
    the rest at q_hold [rad]: the elastic plant (3.1) of ``robot`` (friction off; or ``plant``, a
    plant variant built without friction, e.g. :class:`~pitom.sim.extramode.ExtraModePlant`, whose
    state length m may exceed 4·dof; one with friction is a SimulationError), RK4 over one
    controller period T under the zero-order-held command of ``controller`` (which must read the
    link truth and keep no state of its own, e.g. an f-SPC on
    :class:`~pitom.control.observer.TrueLinkStates`), the reference held at q_hold with zero
    derivatives; central differences at the plant's static equilibrium at q_hold."""
    from ..control.base import ReferenceSample
    from ..sim import ElasticPlant
    from ..sim.sensors import Measurement

    from ..control.friction import FrictionModel
    from ..errors import SimulationError

    plant = ElasticPlant(robot, friction=False) if plant is None else plant
    n = robot.dof
    if plant.options.friction is not FrictionModel.OFF or plant.dof != n:
        # a Karnopp plant sticks at the rest: its differences would be the stick band's, not the loop's
        raise SimulationError(f"sampled_loop_map: plant= must be built for {robot.name} without friction "
                              f"(friction=False), got friction {plant.options.friction.name} on {plant.dof} joints")
    m = plant.state_size
    q_hold = np.asarray(q_hold, dtype=float)
    z = np.zeros(n)
    ref = ReferenceSample(0.0, q_hold, z, z, (z, z))
    T = float(controller.period)
    x0 = plant.static_equilibrium(q_hold)[0]

    def meas(x):
        return Measurement(0.0, x[2 * n:3 * n].copy(), x[3 * n:4 * n].copy(), x[:n].copy(), x[n:2 * n].copy())

    controller.reset(0.0, meas(x0))

    def step(x):
        return plant.step(x, np.asarray(controller.command(0.0, meas(x), ref), dtype=float), T)

    r = robot.drive.gear_ratio
    h = np.concatenate([np.full(n, rel_step), np.full(n, 100 * rel_step), r * rel_step, r * 100 * rel_step]
                       + [np.full(n, rel_step), np.full(n, 100 * rel_step)] * ((m - 4 * n) // (2 * n)))
    phi = np.empty((m, m))
    for i in range(m):
        d = np.zeros(m)
        d[i] = h[i]
        phi[:, i] = (step(x0 + d) - step(x0 - d)) / (2 * h[i])
    return phi


def sampled_loop_poles(robot, controller, q_hold, *, rel_step: float = 1e-6, plant=None) -> np.ndarray:
    """Poles [1/s] of the sampled closed loop linearized about the rest at q_hold
    (:func:`sampled_loop_map`, ``plant`` as there): its eigenvalues λ as s = ln(λ)/T (principal
    branch), so Re s > 0 ⇔ |λ| > 1: the loop is unstable. Shape (m,), m the state length."""
    phi = sampled_loop_map(robot, controller, q_hold, rel_step=rel_step, plant=plant)
    return np.log(np.linalg.eigvals(phi).astype(complex)) / float(controller.period)


def joint_poles(robot, controller, q_hold, joints, *, share: float = 0.5, rel_step: float = 1e-6, plant=None):
    """The poles [1/s] of the sampled loop (:func:`sampled_loop_poles`) that belong to ``joints``
    (0-based): those whose participation on the joints' states (q_r, q̇_r, q_m, q̇_m of each)
    is ≥ ``share``. Participation of state k in mode i: |v_ki w_ik| with v_i, w_i the right and left
    eigenvectors of the one-period map, w_i·v_i = 1 (Pérez-Arriaga, Verghese & Schweppe, IEEE
    Trans. PAS-101(9), 1982) — invariant to the scaling of the states; summed over all states it is
    ≥ 1 and equals 1 for a normal map. ``plant``: as :func:`sampled_loop_map` (a variant's extra
    per-joint states count as the joint's). Returns (poles, shares) sorted by decreasing real part."""
    phi = sampled_loop_map(robot, controller, q_hold, rel_step=rel_step, plant=plant)
    lam, V = np.linalg.eig(phi)
    W = np.linalg.inv(V)  # rows: left eigenvectors, normalized w_i·v_i = 1
    part = np.abs(V * W.T)  # part[k, i] = |v_ki w_ik|
    n = robot.dof
    idx = np.concatenate([np.asarray(joints) + m * n for m in range(phi.shape[0] // n)])
    sh = part[idx].sum(axis=0) / part.sum(axis=0)
    s = np.log(lam.astype(complex)) / float(controller.period)
    keep = sh >= share
    order = np.argsort(-s[keep].real)
    return s[keep][order], sh[keep][order]


class PlatformDelay:
    """A controller whose command reaches the drive ``samples`` servo periods late (a platform
    delay the controller does not know about; issue 14's Chapter 6 conditions). Until the first
    command arrives the drive gets the first one."""

    def __init__(self, controller, samples: int):
        from ..errors import ControlDesignError

        if isinstance(samples, bool) or int(samples) != samples or samples < 0:
            raise ControlDesignError(f"PlatformDelay: samples must be an integer >= 0, got {samples!r}")
        self.controller = controller
        self.samples = int(samples)
        self.period = controller.period

    def reset(self, t0: float, measurement) -> None:
        from collections import deque

        self.controller.reset(t0, measurement)
        self._queue = deque()
        self._setpoint = None

    def command(self, t: float, measurement, reference) -> np.ndarray:
        u = np.array(self.controller.command(t, measurement, reference), dtype=float)
        sp = getattr(self.controller, "motor_setpoint", None)  # (the setpoint of that command, where it has one)
        self._queue.append((u, None if sp is None else np.array(sp, dtype=float)))
        u, self._setpoint = self._queue.popleft() if len(self._queue) > self.samples else \
            (self._queue[0][0].copy(), self._queue[0][1])
        return u

    def __getattr__(self, name):
        # the safety stop's motor setpoint (pitom.sim: |q_m^d − q_m|/r) is that of the command the drive gets now —
        # the delayed one; a controller without a setpoint gives none (the loop then checks the link reference)
        inner = self.__dict__.get("controller")
        if name == "motor_setpoint" and inner is not None and hasattr(inner, "motor_setpoint"):
            return self.__dict__.get("_setpoint")
        raise AttributeError(name)


def pd(robot, model, q0, feedforward, *, second_derivative="full"):
    """Controllers 4 and 5: cascaded PD tuned by bandwidth on the controller's model."""
    from ..control import CascadedPD, CascadedPDGains

    return CascadedPD(robot, CascadedPDGains.by_bandwidth(model, q0), feedforward=feedforward, model=model,
                      second_derivative=second_derivative)


RESIDUAL_DELAY = 0.1  # [s] after the stop before the residual vibration is measured
RESIDUAL_TAIL = 0.1  # [s] the log's last RESIDUAL_TAIL is the settled pose of the residual vibration
FLAG_BOUNDS = _flag_bounds()


def evaluate(robot, result, fn, t_stop: float, *, delay: float = RESIDUAL_DELAY) -> dict:
    """The study's metrics of one run: TCP path error during the motion (peak, RMS) [mm] against the
    reference's TCP; residual vibration [mm] = max ‖p − p_settled‖ over [t_stop + delay, end]
    (``residual_mm``) and over [t_stop, end] (``residual_from_stop_mm``, which also counts the
    controller's transient from the stop); settling time [s] to 0.1 mm after the stop; peak |u|
    as a fraction of the motor's peak torque; at the end of the run the TCP's distance to the target
    (``final_tcp_err_mm``) and each joint's link error q^d − q_r (``final_err_j<k>_mrad``) — the
    static offset the residual, taken about the settled pose, does not show."""
    from ..analysis.metrics import residual_vibration, tcp_positions

    log = result.log
    row = {"stopped": result.reason.value, "t_end": float(result.t_end)}
    p = tcp_positions(robot, log.q_r)
    q_ref = np.stack([fn(t)[0] for t in log.t])
    p_ref = tcp_positions(robot, q_ref)
    e = np.linalg.norm(p - p_ref, axis=1)
    moving = log.t <= t_stop
    row["path_err_peak_mm"] = float(1e3 * e[moving].max())
    row["path_err_rms_mm"] = float(1e3 * np.sqrt(np.mean(e[moving] ** 2)))
    row["u_peak_frac"] = float(np.max(np.abs(log.u) / robot.drive.motor_torque_max))
    q_err = np.abs(q_ref - log.q_r).max(axis=0)
    for j in range(robot.dof):  # over the whole run (motion and after)
        row[f"link_err_peak_j{j + 1}_mrad"] = float(1e3 * q_err[j])
    if result.completed:
        vib = residual_vibration(log.t, p, t_stop + delay, tail=RESIDUAL_TAIL)
        full = residual_vibration(log.t, p, t_stop, tail=RESIDUAL_TAIL)
        dev = np.linalg.norm(p[log.t >= t_stop] - full.settled, axis=1)
        tt = log.t[log.t >= t_stop]
        above = np.flatnonzero(dev > 0.1e-3)
        row["residual_mm"] = float(1e3 * vib.amplitude)
        row["residual_rms_mm"] = float(1e3 * vib.rms)
        row["residual_from_stop_mm"] = float(1e3 * full.amplitude)
        row["settle_0.1mm_s"] = float(tt[above[-1]] - t_stop) if above.size else 0.0
        # the residual is measured against the settled pose, which hides a static offset from the
        # target (the f-SPC has no integral action): the final pose error says how far it stopped
        row["final_tcp_err_mm"] = float(1e3 * e[-1])
        e_q = fn(log.t[-1])[0] - log.q_r[-1]
        for j in range(robot.dof):
            row[f"final_err_j{j + 1}_mrad"] = float(1e3 * e_q[j])
    # a stopped run has no residual: the keys are left out (JSON has no NaN)
    return row


def run(args) -> list[dict]:
    from ..control.base import FunctionReference
    from ..control.linkstate import FrictionCompensation
    from ..control.observer import LinkObserver
    from ..control.pd import Feedforward
    from ..control.spc import GainMethod
    from ..errors import SimulationError
    from ..robot import load_robot
    from ..sim import ElasticPlant, SafetyLimits, Simulator

    robot = load_robot("heavy6")
    q0 = start_pose(robot)
    fn, prof = fastest_line_reference(robot, q0, [0.1, 0.1, -0.1])
    err = args.model_error
    model = perturbed_model(robot, inertia=1 + err, stiffness=1 - err) if err else robot
    extra = getattr(args, "extra_mode", None)
    damping = getattr(args, "extra_mode_damping", None)
    if damping is not None and extra is None:
        raise SimulationError(f"--extra-mode-damping {damping:g} given without --extra-mode: it sets the damping "
                              "of the extra mode's ring and has no effect on the nominal plant")
    damping = 0.02 if damping is None else damping
    if extra is not None:
        from ..sim.extramode import ExtraMode, ExtraModePlant

        plant = ExtraModePlant(robot, ExtraMode(extra, damping), at=q0)
        linear = ExtraModePlant(robot, plant.mode, at=q0, friction=False)  # the loop-pole columns' plant
    else:
        plant = ElasticPlant(robot)
        linear = None
    x0 = plant.static_equilibrium(q0)[0]
    ref = FunctionReference(fn)
    t_stop = prof.duration
    bw, z, a = args.bandwidth, args.zeta, args.a
    sd = getattr(args, "second_derivative", "full")
    fs = {"joints": None if getattr(args, "fspc_joints", "arm") == "all" else (0, 1, 2), "second_derivative": sd,
          "friction": FrictionCompensation(getattr(args, "fspc_friction", "measured"))}
    cases = []
    for states in ("truth", "observer 500 Hz") if not args.no_observer else ("truth",):
        for idx, meth in ((1, GainMethod.REDUCED_M0), (2, GainMethod.REDUCED_MEPS), (3, GainMethod.FULL)):
            ls = LinkObserver(model, between_ticks=args.observer_between_ticks) if states != "truth" else None
            cases.append((f"C{idx} f-SPC, {meth.value}", states, a,
                          fspc(robot, model, q0, meth, bw, z, a, link_states=ls, **fs)))
    cases.append(("C4 PD + rigid FF (3.6)", "motor only", float("nan"), pd(robot, model, q0, Feedforward.RIGID, second_derivative=sd)))
    cases.append(("C5 PD + elastic FF (4.27)", "motor only", float("nan"), pd(robot, model, q0, Feedforward.ELASTIC, second_derivative=sd)))
    cases.append(("C1 f-SPC at a = 1.8 (violates 6.64)", "truth", 1.8,
                  fspc(robot, model, q0, GainMethod.REDUCED_M0, bw, z, 1.8, **fs)))
    cases.append(("C1 f-SPC at a = 2.2 (control: meets 6.64)", "truth", 2.2,
                  fspc(robot, model, q0, GainMethod.REDUCED_M0, bw, z, 2.2, **fs)))
    methods = {1: GainMethod.REDUCED_M0, 2: GainMethod.REDUCED_MEPS, 3: GainMethod.FULL}
    delay = getattr(args, "delay_samples", 0)
    counts = getattr(args, "encoder_counts", None)
    if counts is not None and counts <= 0:  # (0 ran the ideal encoder silently: `if counts:`)
        raise SimulationError(f"--encoder-counts must be a resolution > 0 counts/rev, got {counts}; leave it out for "
                              "an ideal encoder")
    condition = ", ".join(([f"platform delay {delay} samples"] if delay else [])
                          + ([f"encoder {counts} counts/rev, differenced speed"] if counts else [])
                          + ([f"extra mode at {extra:g}x the locked-motor frequency, zeta "
                              f"{damping:g}"] if extra is not None else [])) or "none"
    rows = []
    for name, states, a_used, ctrl in cases:
        sensor = None
        if counts:
            from ..sim.sensors import MotorEncoder, VelocityEstimate

            sensor = MotorEncoder(robot.dof, counts_per_rev=counts, velocity=VelocityEstimate.DIFFERENCE)
        sim = Simulator(plant, PlatformDelay(ctrl, delay) if delay else ctrl, ref, sensor=sensor,
                        safety=SafetyLimits(following_error=getattr(args, "following_error", 0.01)))
        res = sim.run(t_stop + args.settle, x0)
        row = {"case": name, "link_states": states, "condition": condition}
        if a_used == a_used:  # the f-SPC rows
            row["a"] = a_used
        if a_used == a_used and states == "truth":
            # stability of the sampled loop itself (the 10 mrad stop also trips for stable gains):
            # the same controller without friction terms, linearized about the rest at the start
            twin = fspc(robot, model, q0, methods[int(name[1])], bw, z, a_used,
                        **dict(fs, friction=FrictionCompensation.NONE))
            row["loop_max_re_1_s"] = float(sampled_loop_poles(robot, twin, q0, plant=linear).real.max())
            # the poles of the f-SPC joints themselves (the column above is the wrist's lightly
            # damped PD pair for every stable f-SPC row; issue 14, item 4)
            jp, _ = joint_poles(robot, twin, q0, fs["joints"] if fs["joints"] is not None else range(robot.dof),
                                plant=linear)
            row["fspc_max_re_1_s"] = float(jp.real.max())
            row["fspc_poles_1_s"] = " ".join(f"{p.real:.1f}{p.imag:+.1f}j" for p in jp[:6] if p.imag >= 0)
        row.update({"model_error": err, "t_motion": t_stop})
        row.update(evaluate(robot, res, fn, t_stop))
        row["stop_message"] = res.message
        rows.append(row)
    return rows
