"""The Chapter 4 comparative study (Section 4.3, Table 4.1) in simulation.

puma560 moves its TCP along a half circle of radius 50 mm in the vertical x–z plane from its home
pose (centre 50 mm along +x, the arc rising first), rest to rest and time-optimally:

=====  =========================================  ====================  ==========================
case   trajectory                                 filter                control
=====  =========================================  ====================  ==========================
I      S-curve, T_j = 1/f_n1 (Section 4.1.1)      SMA 50 Hz (4.23)      cascaded PD + rigid FF (3.6)
II     time-optimal TVP (5.2)                     ZV + SMA (4.25)/(4.26) cascaded PD + rigid FF
III    time-optimal TVP                           double SMA            PD + elastic FF (4.27)/(4.29)
IV     time-optimal TVP                           double SMA            full-state (4.39)/(4.40)
=====  =========================================  ====================  ==========================

The S-curve (:func:`pitom.planning.scurve.plan_scurve`) takes the TVP's speed and acceleration
(:func:`pitom.planning.plan_segment`) and f_n1 of (4.8) at the end pose; the ZV + SMA is tuned by
(4.26) to the lower first mode of the start and end poses. Table 4.1's "SMA 50 Hz" (Case I) and
"SMA 10 Hz" (III/IV) are read as −3 dB bandwidths by default (:class:`FilterReading`; 8.86 ms and
2 × 31.9 ms — the reading under which "ZV + SMA 4Hz" is the (4.26) filter, −3 dB at 3.64 Hz);
``filter_reading=FilterReading.DURATION`` reads them as 1/duration (20 ms, 2 × 50 ms). The double
SMA of Cases III/IV (two "small SMA filters") gives the four derivatives the elastic feedforward needs (4.32) and makes the dynamic input shaper
proper (Section 4.2.1). All filters act on the joint reference q(t) = f(s(t)), sampled at the
trajectory rate (500 Hz), as an industrial controller's would; the filtered samples (q, q̇, q̈ and,
for the double SMA, q⁽³⁾, q⁽⁴⁾) are the held reference the 2.5 kHz servo interpolates.

Controllers: the cascaded PD of all cases has the thesis' bandwidths, 100 Hz inner and 10 Hz outer
loop (Section 4.3); Case IV places the roots of (4.42) of every joint at a 10 Hz pair and a 25 Hz
pair (ζ = 0.7, :meth:`FullStateGains.by_bandwidth`) on the link truth by default (the thesis used
an observer at 500 Hz; ``--observer`` runs :class:`~pitom.control.observer.LinkObserver` at 10 Hz).

Rows (per case):

* ``cycle_time_s`` — when the filtered reference comes to rest: planned duration + filter delay
  (+ 2T = 4 ms for the double SMA of III/IV: its four derivatives by central differences describe
  the output 2T back, and the study serves them causally, as a streaming controller must);
* ``motor_err_j2_mrad`` / ``motor_err_max_mrad`` — peak of the motor tracking error
  e_m,i = q_m,i^d − q_m,i expressed link side (÷ r_i) [mrad] on joint 2 (Figure 4.10(a)) / over all
  joints, with q_m^d the motor reference the case's servo tracks: r q^d for PD, r(q^d + K⁻¹τ^d)
  (4.29) for III/IV; sampled at the trajectory ticks (where no interpolation is involved);
* ``vibration_mm`` — residual TCP vibration after the reference stops: the oscillatory part, the TCP
  minus its centred moving average over one period 1/f_n1 (:func:`oscillation`) [mm];
* ``vibration_f1_mm`` — its first-mode component (:func:`first_mode_amplitude`) [mm], the mode the
  S-curve and the shapers are tuned to and the full-state control damps;
* ``settling_mm`` — max deviation of the TCP from its settled position after the stop
  (:func:`pitom.analysis.metrics.residual_vibration`: vibration and slow drift) [mm];
* ``path_err_mm`` / ``path_err_rms_mm`` — distance of the TCP to the planned half circle while the
  reference moves [mm], *aligned*: TCP positions relative to the rest position at t = 0, put on
  the planned start point. This is what the thesis measures: its TCP is measured by a laser
  tracker (Tracker3, Section 4.3), whose frame is registered to the planned path at the robot's
  rest pose, where every case starts. It removes the static gravity sag of the rigid-feedforward
  PD (q_r = q^d − K⁻¹G at rest: 3.7 mrad on joint 2, ≈ 2.4 mm at the TCP, the same in Cases I and
  II), keeping its variation along the path; the ordering is asserted on it;
* ``path_err_raw_mm`` / ``path_err_raw_rms_mm`` — the same distance for the TCP in the robot's base
  frame, unshifted (the sag included; equal to the aligned one for III/IV, whose links start on q0);
* ``ref_distortion_mm`` — the same distance for the filtered *reference* itself (Figure 4.4, no
  dynamics): the part of the path error that the filter causes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from ..errors import ControlDesignError

DESCRIPTION = "Chapter 4 / Table 4.1: S-curve, ZV+SMA, elastic feedforward, full-state on puma560, 50 mm half circle"

TRAJECTORY_PERIOD = 2e-3  # [s], 500 Hz (pitom.control.base.TRAJECTORY_PERIOD)
SETTLED_TAIL = 0.1  # [s] the settled TCP of ``settling`` (and Figure 4.10(b)) is the mean of the log's last SETTLED_TAIL


class Case(Enum):
    """The four cases of Table 4.1."""

    I = "I"  # noqa: E741 - the thesis' name
    II = "II"
    III = "III"
    IV = "IV"


class PathKind(Enum):
    """HALF_CIRCLE: the study's TCP half circle; JOINT_LINE: the joint-space line between its end
    poses (same start and end, q linear in s: the setting of (4.2)–(4.7))."""

    HALF_CIRCLE = "half-circle"
    JOINT_LINE = "joint-line"


LABELS = {
    Case.I: "S-curve + SMA 50 Hz + PD",
    Case.II: "TVP + ZV+SMA + PD",
    Case.III: "TVP + double SMA + PD/elastic FF",
    Case.IV: "TVP + double SMA + full-state",
}


class FilterReading(Enum):
    """How Table 4.1's filter settings "SMA 50 Hz", "SMA 10 Hz" (double) and "ZV + SMA 4Hz" are read
    (docs/compare.md, "Reading Table 4.1").

    BANDWIDTH (default): the −3 dB bandwidth, |H(j2πf)| = 1/√2 of the design response: single SMA
    T_m = 0.4430/f (50 Hz: 8.86 ms), double SMA of equal windows T = 0.3189/f each (10 Hz: 2 ×
    31.9 ms). The only reading under which all three entries fit: the ZV+SMA of (4.26) tuned to
    f_n1 ≈ 10 Hz has its −3 dB point at 3.88 Hz ("4 Hz"; 3.63 Hz at puma560's 9.36 Hz), and the
    thesis calls Figure 4.5's double SMA setting a "bandwidth" (50 Hz).
    DURATION: the impulse-response duration (the filter delay) is 1/f: single T_m = 1/f (20 ms),
    double T_1 + T_2 = 1/f (2 × 50 ms). It cannot explain "ZV + SMA 4Hz" (4/(3 f_n1) = 250 ms would
    need f_n1 = 5.3 Hz); Case II stays tuned by (4.26) to f_n1 under both readings."""

    BANDWIDTH = "bandwidth"
    DURATION = "duration"


def _sinc_root(power: int) -> float:
    import scipy.optimize as so

    return float(so.brentq(lambda x: np.sinc(x) ** power - 2**-0.5, 1e-6, 0.99, xtol=1e-15))


def sma_window_for(hz: float, reading: FilterReading = FilterReading.BANDWIDTH) -> float:
    """Window T_m [s] of the single SMA (4.23) that Table 4.1's "SMA ``hz`` Hz" means."""
    hz = _positive_hz(hz, "sma_hz")
    if FilterReading(reading) is FilterReading.DURATION:
        return 1.0 / hz
    return _sinc_root(1) / hz  # |H| = |sinc(f T_m)| of (4.24) = 1/√2 at f = hz


def double_sma_windows_for(hz: float, reading: FilterReading = FilterReading.BANDWIDTH) -> tuple:
    """Equal windows (T, T) [s] of the double SMA that Table 4.1's "SMA ``hz`` Hz" (two small SMAs)
    means."""
    hz = _positive_hz(hz, "double_sma_hz")
    if FilterReading(reading) is FilterReading.DURATION:
        return (0.5 / hz, 0.5 / hz)
    w = _sinc_root(2) / hz  # |H| = sinc²(f T) = 1/√2 at f = hz
    return (w, w)


def bandwidth_hz(response, f_max: float = 500.0) -> float:
    """−3 dB frequency [Hz] of a low-pass response ``response(f_hz)`` (the first f with |H| = 1/√2,
    found on a 0.01 Hz scan, refined by brentq)."""
    import scipy.optimize as so

    f = np.arange(0.01, f_max, 0.01)
    g = np.abs(response(f)) - 2**-0.5
    i = int(np.argmax(g < 0))
    if g[i] >= 0:
        raise ControlDesignError(f"bandwidth_hz: |H| stays above 1/√2 up to {f_max} Hz")
    return float(so.brentq(lambda x: abs(complex(np.asarray(response(x)))) - 2**-0.5, f[i - 1], f[i], xtol=1e-12))


def _positive_hz(value, name):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ControlDesignError(f"StudyOptions.{name} must be a frequency [Hz], got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise ControlDesignError(f"StudyOptions.{name} must be finite and > 0 Hz, got {value!r}")
    return v


@dataclass(frozen=True)
class StudyOptions:
    """Settings of the study. Times [s], frequencies [Hz], radius [m]."""

    robot: str = "puma560"
    radius: float = 0.05
    path: PathKind = PathKind.HALF_CIRCLE
    settle: float = 0.5  # simulated time after the reference stops
    sma_hz: float = 50.0  # Case I filter, Table 4.1 "SMA 50 Hz"
    double_sma_hz: float = 10.0  # Cases III/IV, Table 4.1 "SMA 10 Hz" (two small SMAs)
    filter_reading: FilterReading = FilterReading.BANDWIDTH  # how Table 4.1's "X Hz" is read
    double_sma_windows: tuple | None = None  # explicit (T_1, T_2) [s], overrides double_sma_hz
    pd_inner_hz: float = 100.0
    pd_outer_hz: float = 10.0
    fullstate_hz: float = 10.0
    observer: bool = False  # Case IV on a LinkObserver instead of the link truth
    observer_hz: float = 10.0  # its bandwidth (Section 4.3: "about 10 Hz")
    fullstate_joints: tuple = (1, 2)  # 0-based: joints 2 and 3 (Section 4.3)


@dataclass(frozen=True, eq=False)
class Setup:
    """The shared pieces: robot, path, the two time laws, and the planned TCP polyline (N, 3) [m]."""

    robot: object
    path: object
    q0: np.ndarray
    tvp: object
    scurve: object
    f_n1: float  # lower first mode (4.8) of the start and end poses [Hz]
    planned_tcp: np.ndarray


@dataclass(frozen=True, eq=False)
class CaseResult:
    """One case: the metrics (see the module docstring) and what the figures need."""

    case: Case
    label: str
    cycle_time: float
    motor_err_j2: float  # [rad, link-side equivalent] peak on joint 2 (Figure 4.10(a))
    motor_err_peak: float  # [rad, link-side equivalent] peak over all joints
    motor_err_rms: float  # RMS over all joints and ticks
    vibration: float  # [m] residual TCP vibration (oscillatory part)
    vibration_f1: float  # [m] its first-mode component
    settling: float  # [m] max deviation from the settled TCP after the stop (drift included)
    path_err_peak: float  # [m] aligned at the rest pose (the thesis' tracker measurement)
    path_err_rms: float
    path_err_raw_peak: float  # [m] in the base frame, unshifted (static sag included)
    path_err_raw_rms: float
    ref_distortion: float  # [m]
    completed: bool
    stop_message: str
    reference: object  # the pitom.control.TrajectoryReference served to the servo
    log: object = field(repr=False)
    tcp: np.ndarray = field(repr=False)  # (N, 3) TCP relative to its start, shifted onto the planned start
    motor_error: np.ndarray = field(repr=False)  # (K, dof) e_m / r at the trajectory ticks
    motor_error_t: np.ndarray = field(repr=False)
    # (3,) [m] the settled TCP of ``settling`` (mean of the log's last SETTLED_TAIL; None if the run stopped early):
    # Figure 4.10(b) plots the deviation from it (it plotted the deviation from the last sample; user trial 3, F17)
    settled_tcp: np.ndarray | None = field(default=None, repr=False)

    def row(self) -> dict:
        return {
            "case": self.case.value,
            "setup": self.label,
            "cycle_time_s": on_trajectory_grid(self.cycle_time),
            "motor_err_j2_mrad": 1e3 * self.motor_err_j2,
            "motor_err_max_mrad": 1e3 * self.motor_err_peak,
            "vibration_mm": 1e3 * self.vibration,
            "vibration_f1_mm": 1e3 * self.vibration_f1,
            "settling_mm": 1e3 * self.settling,
            "path_err_mm": 1e3 * self.path_err_peak,
            "path_err_rms_mm": 1e3 * self.path_err_rms,
            "path_err_raw_mm": 1e3 * self.path_err_raw_peak,
            "path_err_raw_rms_mm": 1e3 * self.path_err_raw_rms,
            "ref_distortion_mm": 1e3 * self.ref_distortion,
            "completed": self.completed,
        }


# ---------------------------------------------------------------------------------------- set-up
def half_circle(robot, radius: float = 0.05):
    """The TCP half circle from the home pose in the vertical x–z plane (centre ``radius`` along +x,
    rotation about +y: the TCP rises first), orientation constant."""
    from ..path import CartesianArc

    q0 = np.array(robot.configuration("home"), dtype=float)
    X0 = robot.fk(q0)
    return CartesianArc.from_centre(robot, X0, X0[:3, 3] + [radius, 0.0, 0.0], (0.0, 1.0, 0.0), math.pi, q0), q0


def setup(options: StudyOptions = StudyOptions()) -> Setup:
    from ..analysis.metrics import tcp_positions
    from ..planning import PlannerMode, plan_segment
    from ..planning.scurve import plan_scurve
    from ..robot import load_robot
    from ..robot.modes import locked_motor_modes

    robot = load_robot(options.robot)
    path, q0 = half_circle(robot, options.radius)
    if PathKind(options.path) is PathKind.JOINT_LINE:
        from ..path import JointLine

        path = JointLine(path.q_start, path.q_end)
    # the thesis' online planner (4 DT, Section 5.2): the study reproduces its comparison (Section 4.3)
    tvp = plan_segment(robot, path, mode=PlannerMode.THESIS)
    sc = plan_scurve(robot, path)
    f_n1 = min(float(locked_motor_modes(robot, path.q_start).frequencies[0]),
               float(locked_motor_modes(robot, path.q_end).frequencies[0]))
    s = np.linspace(0.0, 1.0, 4001)  # polyline sagitta R(1 − cos(π/8000)) < 1e-8 m
    planned_tcp = tcp_positions(robot, path.evaluate(s)[0])
    return Setup(robot=robot, path=path, q0=q0, tvp=tvp, scurve=sc, f_n1=f_n1, planned_tcp=planned_tcp)


def reading_of(options: StudyOptions) -> FilterReading:
    r = options.filter_reading
    if r is None:
        return FilterReading.BANDWIDTH
    try:
        return FilterReading(r)
    except ValueError:
        raise ControlDesignError(f"StudyOptions.filter_reading must be a FilterReading, got {r!r}") from None


def double_sma_windows(options: StudyOptions) -> tuple:
    """(T_1, T_2) [s] of Cases III/IV: ``double_sma_windows`` if given, else from ``double_sma_hz``
    under the options' reading."""
    if options.double_sma_windows is not None:
        return tuple(float(w) for w in options.double_sma_windows)
    return double_sma_windows_for(options.double_sma_hz, reading_of(options))


def reference_for(case: Case, st: Setup, options: StudyOptions):
    """The case's :class:`pitom.control.TrajectoryReference` (Table 4.1): the S-curve through an SMA
    (I), the TVP through the ZV+SMA (II) or the double SMA with q⁽³⁾, q⁽⁴⁾ (III/IV)."""
    from ..control import TrajectoryReference
    from ..shaping import DoubleSma, Sma, ZvSma

    T = TRAJECTORY_PERIOD
    if case is Case.I:
        filt = Sma(T, sma_window_for(options.sma_hz, reading_of(options)))
        return TrajectoryReference(st.scurve, filt, T, derivatives=2, path=st.path)
    if case is Case.II:
        return TrajectoryReference(st.tvp, ZvSma(T, st.f_n1), T, derivatives=2, path=st.path)
    return TrajectoryReference(st.tvp, DoubleSma(T, *double_sma_windows(options)), T, derivatives=4, path=st.path)


def controller_for(case: Case, st: Setup, options: StudyOptions):
    """The servo of each case (2.5 kHz)."""
    from ..control import CascadedPD, CascadedPDGains

    robot, q0 = st.robot, st.q0
    pdg = CascadedPDGains.by_bandwidth(robot, q0, velocity_bandwidth=options.pd_inner_hz,
                                       position_bandwidth=options.pd_outer_hz)
    if case in (Case.I, Case.II):
        return CascadedPD(robot, pdg, feedforward=True)
    if case is Case.III:
        from ..control.pd import Feedforward

        return CascadedPD(robot, pdg, feedforward=Feedforward.ELASTIC)
    from ..control.fullstate import FullStateFeedback, FullStateGains
    from ..control.pd import Feedforward

    link_states = None
    if options.observer:
        from ..control.observer import LinkObserver

        link_states = LinkObserver(robot, bandwidth=options.observer_hz)
    gains = FullStateGains.by_bandwidth(robot, q0, options.fullstate_hz)
    return SplitFullState(
        FullStateFeedback(robot, gains, link_states=link_states),
        CascadedPD(robot, pdg, feedforward=Feedforward.ELASTIC),
        joints=options.fullstate_joints,
    )


class SplitFullState:
    """Case IV's servo: the full-state law (4.39)/(4.40) on ``joints`` (0-based; the thesis used it on
    the dominant joints 2 and 3, Section 4.3) and the PD with elastic feedforward on the others. Both
    laws share the feedforward (4.27) and are decentralized, so each joint's torque is its own law's;
    the link-state source is told the torque actually applied."""

    def __init__(self, fullstate, motor_pd, joints):
        if fullstate.period != motor_pd.period:
            raise ControlDesignError(f"SplitFullState: periods differ ({fullstate.period} s vs {motor_pd.period} s)")
        n = fullstate.robot.dof
        sel = np.zeros(n, dtype=bool)
        for j in joints:
            if not (isinstance(j, (int, np.integer)) and 0 <= j < n):
                raise ControlDesignError(f"SplitFullState: joint index {j!r} outside 0..{n - 1}")
            sel[j] = True
        self.fullstate, self.motor_pd, self.selected = fullstate, motor_pd, sel
        self.period = fullstate.period

    def reset(self, t0, measurement) -> None:
        self.fullstate.reset(t0, measurement)
        self.motor_pd.reset(t0, measurement)

    def command(self, t, measurement, reference) -> np.ndarray:
        fs = self.fullstate
        err = fs.errors(t, measurement, reference)
        u_fs = err.u_ff + fs.feedback(t, err)  # (4.39)
        u_pd = np.asarray(self.motor_pd.command(t, measurement, reference), dtype=float)
        u = np.where(self.selected, u_fs, u_pd)
        fs.link_states.applied(t, u)
        return u


def motor_reference(robot, case: Case, derivs: np.ndarray) -> np.ndarray:
    """q_m^d (K, dof) [rad, motor side] the case's servo tracks at the trajectory ticks: r q^d (PD),
    r(q^d + K⁻¹τ^d) with τ^d = M_r q̈^d + C_r + G the link torque of the reference (4.29) (III/IV)."""
    r = robot.drive.gear_ratio
    if case in (Case.I, Case.II):
        return r * derivs[0]
    tau = robot.link_torque(derivs[0], derivs[1], derivs[2])
    return r * (derivs[0] + tau / robot.drive.stiffness)  # (4.29)


# ---------------------------------------------------------------------------------------- runs
def first_mode_amplitude(t, y, t_stop: float, f_n1: float, *, band: float = 0.15, scan: int = 31) -> float:
    """Amplitude [unit of y] of the first-mode oscillation after ``t_stop`` [s]: on
    [t_stop + 1/(2 f_n1), t_end] y (N, k) is fitted by least squares with a quadratic trend plus
    A cos 2πft + B sin 2πft per coordinate, for ``scan`` frequencies f in f_n1 (1 ± band) (the closed
    loop's first mode sits a few % off the locked-motor value (4.8)); the largest ‖(A, B)‖ over the
    scan is returned (for a decaying oscillation: its mean amplitude over the window)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float).reshape(t.size, -1)
    m = t >= t_stop + 0.5 / f_n1
    if m.sum() < 8:
        from ..analysis.metrics import MetricError

        raise MetricError(f"first_mode_amplitude: the log ends before t_stop + half a period ({t_stop:.4g} s)")
    tt = t[m] - t[m][0]
    best = 0.0
    for f in np.linspace((1 - band) * f_n1, (1 + band) * f_n1, scan):
        w = 2 * np.pi * f
        A = np.stack([np.ones_like(tt), tt, tt * tt, np.cos(w * tt), np.sin(w * tt)], axis=1)
        coef = np.linalg.lstsq(A, y[m], rcond=None)[0]
        best = max(best, float(np.sqrt(np.sum(coef[3] ** 2 + coef[4] ** 2))))
    return best


def oscillation(t, y, t_stop: float, period: float) -> float:
    """Residual vibration: max ‖y − ȳ‖ after ``t_stop`` [s], ȳ the centred moving average of y
    (N, k) over one ``period`` [s] (the first mode's; rounded to an even number of samples). y − ȳ passes f = 1/period and its multiples
    unchanged and removes constants and linear trends exactly, so a slow creep after the stop (a
    friction-limited soft loop) is not counted as vibration. Evaluated on [t_stop + period/2,
    t_end − period/2], where the window lies inside the log."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float).reshape(t.size, -1)
    h = t[1] - t[0]
    half = int(round(0.5 * period / h))
    n = 2 * half + 1
    c = np.cumsum(np.vstack([np.zeros((1, y.shape[1])), y]), axis=0)
    # trapezoid-rule mean over y[i − half .. i + half] (window 2·half·h): exact zero for a sinusoid
    # of that period, exact for a linear trend; for i = half .. N − 1 − half
    total = c[n:] - c[:-n]
    mean = (total - 0.5 * (y[: t.size - 2 * half] + y[2 * half :])) / (2 * half)
    centre = np.arange(half, t.size - half)
    keep = t[centre] >= t_stop + 0.5 * period
    if not keep.any():
        from ..analysis.metrics import MetricError

        raise MetricError(f"oscillation: the log ends before t_stop + period = {t_stop + period:.4g} s")
    return float(np.max(np.linalg.norm(y[centre] - mean, axis=1)[keep]))


def run_case(case: Case, st: Setup, options: StudyOptions = StudyOptions()) -> CaseResult:
    """Simulate one case on the elastic plant (3.1) and measure it."""
    from ..analysis.metrics import residual_vibration, tcp_positions
    from ..shaping import path_distortion
    from ..sim import ElasticPlant, Simulator

    robot = st.robot
    ref = reference_for(case, st, options)
    plant = ElasticPlant(robot)
    r = robot.drive.gear_ratio
    if case in (Case.I, Case.II):  # at rest under the PD with rigid feedforward: motors at r q0
        x0 = plant.rest_state_for_motor(r * st.q0)
    else:  # at rest under the elastic motor reference (4.29): links at q0
        x0 = plant.static_equilibrium(st.q0)[0]
    ctrl = controller_for(case, st, options)
    sim = Simulator(plant, ctrl, ref)
    res = sim.run(ref.rest_time + options.settle, x0)
    log = res.log

    # TCP relative to its rest position at t = 0, put on the planned start (a tracker aligned there)
    tcp_raw = tcp_positions(robot, log.q_r)
    tcp = tcp_raw - tcp_raw[0] + st.planned_tcp[0]
    moving = log.t <= ref.rest_time
    dist = path_distortion(st.planned_tcp, tcp[moving])
    dist_raw = path_distortion(st.planned_tcp, tcp_raw[moving])
    ref_tcp = tcp_positions(robot, ref.derivs[0])
    ref_dist = path_distortion(st.planned_tcp, ref_tcp)
    settle = residual_vibration(log.t, tcp, ref.rest_time, tail=SETTLED_TAIL) if res.completed else None
    vib = oscillation(log.t, tcp, ref.rest_time, 1.0 / st.f_n1) if res.completed else float("nan")
    vib1 = first_mode_amplitude(log.t, tcp, ref.rest_time, st.f_n1) if res.completed else float("nan")

    # motor tracking error at the trajectory ticks
    every = int(round(TRAJECTORY_PERIOD / sim.h))
    rows = np.arange(0, log.t.size, every)
    k_ref = np.minimum(np.round(log.t[rows] / TRAJECTORY_PERIOD).astype(int), ref.t.size - 1)
    qm_d = motor_reference(robot, case, ref.derivs[:, k_ref])
    e_m = (qm_d - log.q_m[rows]) / r
    norm = np.abs(e_m)
    return CaseResult(
        case=case, label=LABELS[case], cycle_time=ref.rest_time, motor_err_j2=float(norm[:, 1].max()),
        motor_err_peak=float(norm.max()), motor_err_rms=float(np.sqrt(np.mean(e_m**2))), vibration=vib, vibration_f1=vib1,
        settling=float(settle.amplitude) if settle else float("nan"),
        path_err_peak=dist.max, path_err_rms=dist.rms, path_err_raw_peak=dist_raw.max,
        path_err_raw_rms=dist_raw.rms, ref_distortion=ref_dist.max, completed=res.completed,
        stop_message=res.message, reference=ref, log=log, tcp=tcp, motor_error=e_m, motor_error_t=log.t[rows],
        settled_tcp=settle.settled if settle else None,
    )


def settle_minimum(st: Setup) -> float:
    """The shortest ``settle`` [s] the measures can be taken on: :func:`oscillation` needs one first-mode period
    1/f_n1 after the stop (its centred average spans a period), ``settling`` a SETTLED_TAIL after it; plus one
    reference period for the sampling of the log's end."""
    return max(1.0 / st.f_n1, SETTLED_TAIL) + TRAJECTORY_PERIOD


def check_settle(settle: float, st: Setup, name: str = "settle") -> None:
    """MetricError naming ``name`` if ``settle`` is below :func:`settle_minimum` — before any case runs (a short
    --settle ran the case and then failed with "oscillation: the log ends before ..."; user trial 3, F19)."""
    need = settle_minimum(st)
    if not settle >= need:
        from ..analysis.metrics import MetricError

        raise MetricError(f"{name} must be >= {need:.4g} s, got {settle!r}: the residual vibration is measured over "
                          f"one first-mode period 1/f_n1 = {1.0 / st.f_n1:.4g} s after the stop ({st.robot.name}, "
                          f"f_n1 = {st.f_n1:.4g} Hz of (4.8)) and the settled TCP is the mean of the last "
                          f"{SETTLED_TAIL:g} s")


def on_trajectory_grid(t: float) -> float:
    """A time that lies on the 500 Hz reference grid (k·T, computed in floats as 0.41000000000000003) as the float
    nearest to k·T, k / 500 (1/T is an integer, so one correctly rounded division); other times unchanged."""
    rate = round(1.0 / TRAJECTORY_PERIOD)
    k = round(t * rate)
    return k / rate if abs(t * rate - k) < 1e-6 else t


def run_study(options: StudyOptions = StudyOptions(), cases=tuple(Case), *,
              settle_name: str = "StudyOptions.settle") -> tuple[Setup, list[CaseResult]]:
    """The setup and the cases; the settle time is checked before any case runs (its error names ``settle_name``:
    the CLI's is --settle)."""
    st = setup(options)
    check_settle(options.settle, st, settle_name)
    return st, [run_case(Case(c), st, options) for c in cases]


def configure(parser) -> None:
    parser.add_argument("--settle", type=float, default=StudyOptions.settle, help="time simulated after the stop [s]")
    parser.add_argument("--cases", default="I,II,III,IV", help="comma-separated subset of I,II,III,IV")
    parser.add_argument("--observer", action="store_true", help="Case IV on the link observer, not the link truth")
    parser.add_argument("--path", choices=[k.value for k in PathKind], default=PathKind.HALF_CIRCLE.value,
                        help="the TCP half circle, or the joint-space line between its end poses")
    parser.add_argument("--reading", choices=[r.value for r in FilterReading], default=FilterReading.BANDWIDTH.value,
                        help="read Table 4.1's 'SMA X Hz' as the -3 dB bandwidth (default) or as 1/duration")
    parser.add_argument("--figures", metavar="DIR", help="write Figures 4.9/4.10 (PNG) into DIR")


def run(args) -> list[dict]:
    from ..errors import PitomError

    try:
        cases = [Case(c.strip()) for c in args.cases.split(",") if c.strip()]
    except ValueError:
        raise PitomError(f"--cases must list I, II, III, IV (comma-separated), got {args.cases!r}") from None
    twice = sorted({c.value for c in cases if cases.count(c) > 1})
    if twice:  # (ran and printed the case twice: duplicate columns and JSON rows; user trial 3, F4)
        raise PitomError(f"--cases names {', '.join(twice)} more than once, got {args.cases!r}")
    options = StudyOptions(settle=args.settle, observer=args.observer, path=PathKind(args.path),
                           filter_reading=FilterReading(getattr(args, "reading", FilterReading.BANDWIDTH.value)))
    st, results = run_study(options, cases, settle_name="--settle")
    if args.figures:
        from ..report.compare import plot_compare

        for p in plot_compare(st, results, args.figures):
            print(f"figure written to {p}")
    return [r.row() for r in results]
