"""The time-optimal S-curve along a path with the jerk period tuned to the first mode (Section 4.1.1;
docs/compare.md).

The thesis' argument, eqs (4.1)–(4.10): with a stiff motor servo q_m ≈ r q^d (4.1), the links obey
M_r q̈ + K q = K q^d (4.2), whose natural frequencies solve K⁻¹M_r x = ω⁻² x (4.8). An S-curve whose
jerk is a pulse of height J and length T_j (4.4) has the spectrum J ω⁻⁴ (1 − e^{−jωT_j}) (4.5)/(4.6),
zero at f = N/T_j; with T_j = 1 / f_n1 (4.9) the first mode of (4.2) cannot be excited and the higher
ones are attenuated by ω⁻⁴ (4.7); the TVP's spectrum ω⁻³ (1 − e^{−jωT_a}) A (4.10) has no such zero under
a time-optimal T_a. "The acceleration and speed can still be chosen in a time-optimal manner by utilizing
the rigid-body dynamic model, while the jerk period is selected as the period of the first mode."

Construction (rest to rest along s ∈ [0, 1]): (1) the TVP of :func:`pitom.planning.plan_segment` (5.2)
gives v and a_1, a_2; (2) f_n1 from (4.8) (:func:`pitom.robot.locked_motor_modes`) at the :class:`ModeAt`
configuration, T_j = 1/f_n1 (4.9); (3) the S-curve is that TVP averaged over a window T_j,
s(t) = T_j⁻¹ ∫_{t−T_j}^{t} s_tvp(τ) dτ, so every change of the TVP's acceleration becomes a jerk pulse of
length exactly T_j, as (4.4) (its factor (1 − e^{−jωT_j})/(jωT_j) of (4.5)); a ramp shorter than T_j is
stretched to T_j (else its jerk pulse would be shorter), the cruise speed lowered until both fit; (4) the
torque (5.4) and joint speed are checked on a dense time grid and the TVP slowed by λ (ṡ → λṡ, s̈ → λ²s̈,
as (5.25)), λ by bisection on a cubic spline of m, b, d, e, then re-checked with the exact dynamics and
enforced: a ratio above 1 + LIMIT_TOLERANCE (1e-6; the excess between check samples was measured ≤ 6e-7
on 40 001-sample grids) lowers λ by 1/ratio (conservative: speed ∝ λ, the velocity-dependent torque ∝ λ²,
gravity fixed), up to 30 times, else PlanningError.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from enum import Enum

import numpy as np
from scipy.interpolate import CubicSpline, PPoly

from ..errors import PlanningError, frozen_result, is_real, shown
from ..robot.modes import locked_motor_modes
from .dynamics import DynamicsEvaluator
from .metrics import check_count
from .tvp import PlannerMode, TVPPlan, plan_segment


class ModeAt(Enum):
    """Where the first mode f_n1 of (4.8) is taken: the segment's START or END configuration, or the
    LOWEST f_n1 of the two (the longest T_j)."""

    START = "start"
    END = "end"
    LOWEST = "lowest"


@frozen_result("plan it anew (plan_scurve)")
@dataclass(frozen=True, eq=False)
class SCurvePlan:
    """A rest-to-rest S-curve s(t) on s ∈ [0, 1]. Times [s], ṡ [1/s], s̈ [1/s²], s⃛ [1/s³].

    Attributes
    ----------
    duration : total motion time (= tvp_duration + t_j).
    t_j : jerk period T_j = 1/f_n1 (4.9) [s]; f_n1 : first locked-motor mode (4.8) [Hz].
    sd_max : peak path speed (the cruise speed of the underlying TVP) [1/s].
    sdd_start, sdd_end : peak acceleration (> 0) and deceleration (< 0) [1/s²].
    tvp_phase_times : (t_1, t_2, t_3) of the underlying TVP (end of ramp, start of ramp, end) [s];
        tvp_duration = t_3. Each ramp lasts ≥ t_j.
    scale : λ applied to the TVP's speed (λ²: acceleration) by the limit check (1 = none).
    tvp : the time-optimal TVP (5.2) the S-curve was built from.
    lowered : reasons for every change against the TVP (ramps stretched, speed lowered, λ).
    torque_ratio, speed_ratio : max |τ_i|/τ_limit,i and max |q̇_i|/q̇_max,i on the dense check with
        the exact dynamics (5.4) of the accepted plan; both ≤ 1 + LIMIT_TOLERANCE (enforced).
    check_samples : number of time samples of that check; dynamics_evaluations : DT spent by the
        S-curve (spline grid and final check; the TVP's own are in ``tvp``).
    tau_limit, qd_limit : (dof,) limits used [N·m], [rad/s].
    """

    duration: float
    t_j: float
    f_n1: float
    sd_max: float
    sdd_start: float
    sdd_end: float
    tvp_phase_times: tuple
    scale: float
    tvp: TVPPlan
    lowered: tuple
    torque_ratio: float
    speed_ratio: float
    check_samples: int
    dynamics_evaluations: int
    tau_limit: np.ndarray
    qd_limit: np.ndarray
    _pp: PPoly = None  # s_tvp(t) as a piecewise quadratic on [−T_j, t_3 + T_j]
    _ppi: PPoly = None  # its antiderivative

    @property
    def tvp_duration(self) -> float:
        return float(self.tvp_phase_times[2])

    def at_time(self, t, *, order: int = 2):
        """(s, ṡ, s̈[, s⃛]) at time(s) t ∈ [0, duration]: derivatives 0..``order`` (2 or 3).

        Scalar t gives floats, array t arrays of t's shape; s ∈ [0, 1] (the path's domain) and at t = duration
        exactly (1, 0, 0[, 0]). Raises PlanningError for t outside [0, duration] (beyond 1e-12 relative) or
        non-finite t.
        """
        if order not in (2, 3):
            raise PlanningError(f"SCurvePlan.at_time: order must be 2 or 3, got {order!r}")
        scalar = np.ndim(t) == 0
        tt = np.asarray(t, dtype=float)
        tol = 1e-12 * max(self.duration, 1.0)
        if not np.all(np.isfinite(tt)) or np.any(tt < -tol) or np.any(tt > self.duration + tol):
            raise PlanningError(f"SCurvePlan.at_time: t must lie in [0, {self.duration:.9g}] s, got {t}")
        out = _evaluate(self._pp, self._ppi, self.t_j, np.clip(tt, 0.0, self.duration), order)
        end = tt >= self.duration  # the window [t − T_j, t] past the TVP's end: at rest at s = 1 exactly (the
        if np.any(end):  # integral's difference gave 1 − 2.2e-16 there)
            out = tuple(np.where(end, 1.0 if i == 0 else 0.0, x) for i, x in enumerate(out))
        if scalar:
            return tuple(float(x) for x in out)
        return out


def _evaluate(pp: PPoly, ppi: PPoly, tj: float, t: np.ndarray, order: int):
    """Box average of s_tvp over [t − T_j, t] and its derivatives (step 3 of the module docstring)."""
    a = t - tj
    # the average of s_tvp ∈ [0, 1] lies in [0, 1]; the difference of the integral's values leaves it by rounding
    # (1 + 2.2e-16 at t = duration on a short segment, where the whole window sits at s_tvp = 1): clipped, so the
    # path is evaluated in its domain (user trial 3, F2)
    s = np.clip((ppi(t) - ppi(a)) / tj, 0.0, 1.0)
    sd = (pp(t) - pp(a)) / tj  # d/dt of the average: end points of the window
    d1 = pp.derivative(1)
    sdd = (d1(t) - d1(a)) / tj
    out = [s, sd, sdd]
    if order == 3:
        d2 = pp.derivative(2)
        # s̈_tvp is piecewise constant; take the value to the right of a jump at either end (a
        # one-sided value, as PPoly does), so the jerk is right-continuous
        out.append((d2(t) - d2(a)) / tj)
    return tuple(out)


def _tvp_ppoly(v: float, a1: float, a2: float, tj: float) -> tuple[PPoly, tuple]:
    """s_tvp(t) rest to rest (ramp a1, cruise v, ramp −a2) on [−T_j, t_3 + T_j], held at 0 / 1
    outside the motion, with ramps stretched to ≥ T_j; returns (PPoly, (t1, t2, t3))."""
    t1 = v / a1
    x1 = 0.5 * v * t1
    td = v / a2
    x2 = 0.5 * v * td
    cruise = max((1.0 - x1 - x2) / v, 0.0)
    t2 = t1 + cruise
    t3 = t2 + td
    # pieces: rest, ramp up, cruise, ramp down, rest; local polynomial c0 τ² + c1 τ + c2
    brk = [-tj, 0.0, t1]
    coef = [(0.0, 0.0, 0.0), (0.5 * a1, 0.0, 0.0)]
    if cruise > 0:
        brk.append(t2)
        coef.append((0.0, v, x1))
    brk += [t3, t3 + tj]
    coef += [(-0.5 * a2, v, 1.0 - x2), (0.0, 0.0, 1.0)]
    pp = PPoly(np.array(coef).T, np.array(brk), extrapolate=False)
    return pp, (t1, t2, t3)


def _stretched(v: float, a1: float, a2: float, tj: float) -> tuple[float, float, float, list]:
    """Ramps of ≥ T_j (acceleration ≤ v/T_j) and, if they no longer fit in s ∈ [0, 1], the largest
    speed whose ramps do: D(v) = Σ_i v²/(2 min(a_i, v/T_j)) = 1 (D increases with v)."""
    notes = []

    def dist(w):
        return sum(w * w / (2.0 * min(a, w / tj)) for a in (a1, a2))

    if dist(v) > 1.0:
        lo, hi = 0.0, v
        for _ in range(200):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if dist(mid) <= 1.0 else (lo, mid)
            if hi - lo <= 1e-15 * v:
                break
        notes.append(f"cruise speed lowered from {v:.9g} to {lo:.9g} 1/s so that both ramps last >= T_j")
        v = lo
    b1, b2 = min(a1, v / tj), min(a2, v / tj)
    for old, new, name in ((a1, b1, "sdd_start"), (a2, b2, "|sdd_end|")):
        if new < old * (1 - 1e-12):
            notes.append(f"{name} lowered from {old:.9g} to {new:.9g} 1/s^2 so that the ramp lasts T_j")
    return v, b1, b2, notes


#: Largest accepted relative excess of the exact-dynamics torque and speed ratios over 1 on the check
#: samples (step 4 of the module docstring).
LIMIT_TOLERANCE = 1e-6


class _DynamicsSpline:
    """m, b, d, e of (5.4) and f' on a grid in s, cubic splines in s (step 4 of the docstring)."""

    def __init__(self, ev: DynamicsEvaluator, path, n: int):
        s = np.linspace(0.0, 1.0, n)
        q, dq, ddq = path.evaluate(s)
        dyn = ev.at(s, q, dq, ddq)
        self.coef = CubicSpline(s, np.concatenate([dyn.m, dyn.b, dyn.d, dyn.e, dyn.dq_ds], axis=1), axis=0)
        self.dof = dyn.m.shape[1]

    def ratios(self, s, sd, sdd, tau, qd):
        c = self.coef(s)
        n = self.dof
        m, b, d, e, dq = (c[:, k * n : (k + 1) * n] for k in range(5))
        torque = m * sdd[:, None] + b * (sd**2)[:, None] + d * sd[:, None] + e
        return float(np.max(np.abs(torque) / tau)), float(np.max(np.abs(dq) * sd[:, None] / qd))


def _times(duration: float, tj: float, n: int, phase_times) -> np.ndarray:
    """Check grid: n uniform times plus the jerk switching instants (where s̈ peaks or plateaus)."""
    t1, t2, t3 = phase_times
    knots = np.array([0.0, t1, t2, t3])
    extra = np.concatenate([knots, knots + tj])
    t = np.concatenate([np.linspace(0.0, duration, n), extra])
    return np.unique(np.clip(t, 0.0, duration))


MAX_CHECK_SAMPLES = 100_000  # time samples of the limit check at most (it runs once per λ of the search)
MAX_DYNAMICS_GRID = 10_000  # s-grid points of the dynamics spline at most (one inverse dynamics each)
# [Hz] a given f_n1: T_j = 1/f_n1 of (4.9) between 1 ms (a servo period; no elastic robot's first mode is near
# 1 kHz) and 100 s. Measured: 1e6 Hz (T_j = 1 µs on a 0.56 s planar2 line) ran 437 s, 1e5 Hz 1.1 s; 0.01–1000 Hz
# at most 0.44 s (40 values, planar2 and puma560 lines)
FIRST_MODE_HZ_RANGE = (1e-2, 1e3)


def _first_mode(value) -> float:
    """A given first_mode_hz as a float in FIRST_MODE_HZ_RANGE, else PlanningError naming it (1e-300 Hz made
    T_j = 1/f overflow to a ZeroDivisionError, 1e-12 Hz a 3e12 s plan)."""
    lo, hi = FIRST_MODE_HZ_RANGE
    try:
        if not is_real(value):  # (float("10"), float(True): not Hz)
            raise TypeError
        f1 = float(value)
    except (TypeError, ValueError, OverflowError):
        raise PlanningError(f"first_mode_hz must be a positive number [Hz], got {shown(value)}") from None
    if not (lo <= f1 <= hi):
        raise PlanningError(f"first_mode_hz must be a finite number in [{lo:g}, {hi:g}] Hz (T_j = 1/f_n1 of (4.9) "
                            f"between 1 ms and 100 s), got {shown(value)}")
    return f1


def plan_scurve(
    robot,
    path,
    *,
    mode_at: ModeAt = ModeAt.END,
    first_mode_hz: float | None = None,
    torque_scale: float = 1.0,
    klc_knots=5,
    check_samples: int = 400,
    dynamics_grid: int = 129,
) -> SCurvePlan:
    """Plan the rest-to-rest S-curve along ``path`` with T_j = 1/f_n1 (4.9) (see module docstring).

    Parameters
    ----------
    robot : :class:`pitom.robot.Robot` (limits link side: qd_max [rad/s], tau_max [N·m]).
    path : object with ``dof`` and ``evaluate(s) -> (q, f', f'')`` for s ∈ [0, 1].
    mode_at : :class:`ModeAt`, the configuration whose first mode (4.8) sets T_j.
    first_mode_hz : f_n1 [Hz] to use instead of (4.8) (e.g. a measured value); in [0.01, 1000] Hz.
    torque_scale, klc_knots : passed to :func:`plan_segment` (and the check uses the same limits).
    check_samples : uniform time samples of the limit check, an integer in [20, 10⁵].
    dynamics_grid : s-grid points of the dynamics spline used while searching λ, an integer in [8, 10⁴].
    Options outside these bounds raise PlanningError naming the option before any work.

    Raises
    ------
    PlanningError : bad arguments, or no λ > 0 meets the limits (e.g. gravity alone beyond a limit).
    RobotModelError, PathError : from the modes (4.8) or the path.
    """
    if not isinstance(mode_at, ModeAt):
        raise PlanningError(f"mode_at must be a ModeAt, got {mode_at!r}")
    check_samples = check_count("check_samples", check_samples, 20, MAX_CHECK_SAMPLES)
    dynamics_grid = check_count("dynamics_grid", dynamics_grid, 8, MAX_DYNAMICS_GRID)
    if first_mode_hz is not None:  # before any work (the TVP below), as the counts
        first_mode_hz = _first_mode(first_mode_hz)
    # the thesis' TVP gives v and a (its dense torque is not bounded, but the S-curve is checked and scaled
    # on the exact dynamics below, so the guarantee of PlannerMode.GUARANTEED would only cost time here)
    tvp = plan_segment(robot, path, 0.0, 0.0, torque_scale=torque_scale, klc_knots=klc_knots,
                       mode=PlannerMode.THESIS)

    if first_mode_hz is None:
        q_a = np.asarray(path.evaluate(0.0)[0], dtype=float)
        q_b = np.asarray(path.evaluate(1.0)[0], dtype=float)
        f_a = float(locked_motor_modes(robot, q_a).frequencies[0])  # (4.8)
        f_b = float(locked_motor_modes(robot, q_b).frequencies[0])
        f1 = {ModeAt.START: f_a, ModeAt.END: f_b, ModeAt.LOWEST: min(f_a, f_b)}[mode_at]
    else:
        f1 = first_mode_hz
    tj = 1.0 / f1  # (4.9)

    tau, qd = tvp.tau_limit, tvp.qd_limit
    v0, a10, a20 = tvp.sd_cruise, tvp.sdd_start, -tvp.sdd_end
    if not (v0 > 0 and a10 > 0 and a20 > 0):
        raise PlanningError(
            f"the TVP along the segment has cruise speed {v0:.6g} 1/s and ramps {a10:.6g}, {-a20:.6g} 1/s^2; "
            "an S-curve needs a positive speed and two ramps"
        )
    ev = DynamicsEvaluator(robot)
    spline = _DynamicsSpline(ev, path, int(dynamics_grid))

    def sampled(lam):
        """The S-curve of the TVP scaled by λ, (v, a1, a2, notes, pp, ppi, phase times), and its check samples
        t, s (clipped to [0, 1]), ṡ (≥ 0), s̈."""
        v, a1, a2, notes = _stretched(lam * v0, lam * lam * a10, lam * lam * a20, tj)
        pp, ph = _tvp_ppoly(v, a1, a2, tj)
        ppi = pp.antiderivative()
        t = _times(ph[2] + tj, tj, int(check_samples), ph)
        s, sd, sdd = _evaluate(pp, ppi, tj, t, 2)
        return (v, a1, a2, notes, pp, ppi, ph), t, np.clip(s, 0.0, 1.0), np.maximum(sd, 0.0), sdd

    def spline_ok(lam):
        tr, vr = spline.ratios(*sampled(lam)[2:], tau, qd)
        return tr <= 1.0 and vr <= 1.0

    lam = 1.0
    lowered = []
    if not spline_ok(1.0):
        lo, hi = 0.0, 1.0
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if spline_ok(mid) else (lo, mid)
        if lo <= 0.0:
            raise PlanningError("S-curve: no scale of the TVP keeps the torque and joint speed within the limits")
        lam = lo
        lowered.append(f"TVP slowed by lambda = {lam:.9g} (speed), lambda^2 (acceleration) to meet the limits on the S-curve")
    # final check with the exact dynamics (5.4) at every sample, enforced (module docstring, step 4)
    def exact(lam):
        built, t, s, sd, sdd = sampled(lam)
        dyn = ev.at(s, *path.evaluate(s))
        tr = float(np.max(np.abs(dyn.torque(sd, sdd)) / tau))
        vr = float(np.max(np.abs(dyn.dq_ds) * sd[:, None] / qd))
        return built, t, tr, vr

    built, t, tr, vr = exact(lam)
    tries = 0
    while max(tr, vr) > 1.0 + LIMIT_TOLERANCE:
        tries += 1
        if tries > 30:
            raise PlanningError(
                f"S-curve: the exact-dynamics check still exceeds the limits after 30 reductions of "
                f"lambda (torque ratio {tr:.9g}, speed ratio {vr:.9g} > 1 + {LIMIT_TOLERANCE:g}, "
                f"lambda {lam:.9g})"
            )
        # speed ∝ λ, the velocity-dependent torque ∝ λ² (gravity is not scaled: hence the loop)
        # (lowering λ by the full ratio 1/tr is conservative: only the dynamic part shrinks, by ~1/tr²)
        factor = min(1.0 / vr if vr > 1.0 else 1.0, 1.0 / tr if tr > 1.0 else 1.0)
        old_lam, lam = lam, lam * factor * (1.0 - 1e-9)
        lowered.append(
            f"exact-dynamics check: torque ratio {tr:.9g}, speed ratio {vr:.9g} above 1 + {LIMIT_TOLERANCE:g}; "
            f"lambda lowered from {old_lam:.9g} to {lam:.9g}"
        )
        built, t, tr, vr = exact(lam)
    v, a1, a2, notes, pp, ppi, ph = built
    lowered = notes + lowered
    tau_c, qd_c = tau.copy(), qd.copy()
    tau_c.setflags(write=False)
    qd_c.setflags(write=False)
    return SCurvePlan(
        duration=float(ph[2] + tj), t_j=float(tj), f_n1=float(f1), sd_max=float(v), sdd_start=float(a1),
        sdd_end=float(-a2), tvp_phase_times=tuple(float(x) for x in ph), scale=float(lam), tvp=tvp,
        lowered=tuple(lowered), torque_ratio=tr, speed_ratio=vr, check_samples=int(t.size),
        dynamics_evaluations=int(ev.count), tau_limit=tau_c, qd_limit=qd_c, _pp=pp, _ppi=ppi,
    )


def unstretched_scurve(plan: SCurvePlan) -> SCurvePlan:
    """The S-curve ``plan`` rebuilt on its TVP's own ramps (issue 14, item 1, the experiment of
    docs/compare.md verdict 1b that isolates the ramp stretching): same T_j, speed and scale λ, but no
    ramp stretched to T_j — a ramp shorter than T_j then leaves a jerk pulse shorter than T_j and an
    acceleration below the TVP's peak. The box average of (4.4) keeps its zeros at N/T_j either way.
    Not limit-checked (the caller measures its torque); the plan's ``lowered`` says what was undone."""
    lam, tvp = plan.scale, plan.tvp
    v, a1, a2 = lam * tvp.sd_cruise, lam * lam * tvp.sdd_start, -lam * lam * tvp.sdd_end
    pp, ph = _tvp_ppoly(v, a1, a2, plan.t_j)
    return replace(plan, sd_max=v, sdd_start=a1, sdd_end=-a2, tvp_phase_times=tuple(float(x) for x in ph),
                   duration=float(ph[2] + plan.t_j), _pp=pp, _ppi=pp.antiderivative(),
                   lowered=(f"ramps of the TVP kept ({a1:.6g}, {-a2:.6g} 1/s^2; T_j {plan.t_j:.6g} s), "
                            "not stretched",))


__all__ = ["ModeAt", "SCurvePlan", "plan_scurve", "unstretched_scurve"]
