"""The pipeline of ``pitom run``: program → motion → pre-filter → controller → elastic plant.

For each speed: the program is compiled for the robot (:mod:`pitom.program.compile`) and planned
as one continuous motion (:func:`pitom.motion.plan_motion`, time-optimal TVP (5.2) per segment,
torque limits scaled); for each scheme (:mod:`pitom.job.schemes`) the plan is served through its
double SMA at 500 Hz (:class:`pitom.control.TrajectoryReference`, four derivatives) to its servo
at 2.5 kHz on the elastic plant (3.1) (:class:`pitom.sim.Simulator`, with the controller's safety
stop), and measured (:data:`METRICS`).

``prefilter="auto"`` first searches, per scheme, the smallest double SMA whose residual vibration
after the stop stays below ``vibration_threshold`` (at the fastest speed of the run, where it is
largest), then runs with it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import PitomError, is_real, shown
from .schemes import SCHEMES, TRAJECTORY_PERIOD, Scheme, controller_for, start_state, windows_for

# metric key -> (plain label, unit, one sentence); the report and the summary use these
METRICS = {
    "cycle_time_s": ("cycle time", "s",
                     "Time from the start until the filtered reference comes to rest at the last target."),
    "motion_time_s": ("planned motion time", "s",
                      "Duration of the planned (unfiltered) motion; the cycle time adds the pre-filter's delay."),
    "path_dev_max_mm": ("path deviation, peak", "mm",
                        "Largest distance of the tool centre point from the planned path while moving."),
    "path_dev_rms_mm": ("path deviation, RMS", "mm",
                        "Root-mean-square distance of the tool centre point from the planned path while moving."),
    "path_dev_corner_mm": ("path deviation near the waypoints", "mm",
                           "Largest distance from the planned path within two zone radii of a corner waypoint."),
    "path_dev_where": ("where the peak deviation is", "",
                       "The programmed move and the distance along the planned path where the peak deviation occurs."),
    "vibration_mm": ("residual vibration", "mm",
                     "Largest oscillation of the tool centre point after the reference stops (its slow drift removed)."),
    "settling_mm": ("settling deviation", "mm",
                    "Largest distance of the tool centre point from where it finally rests, after the reference stops."),
    "motor_err_max_mrad": ("motor tracking error, peak", "mrad",
                           "Largest difference between a motor's commanded and measured position, on the joint side."),
    "torque_peak_pct": ("peak motor torque", "% of limit",
                        "Largest motor torque over all joints, as a share of that motor's peak torque."),
    "torque_peak_joint": ("joint with the peak torque", "", "The joint whose motor torque came closest to its limit."),
    "speed_peak_pct": ("peak joint speed", "% of limit",
                       "Largest joint speed over all joints, as a share of that joint's speed limit."),
    "speed_peak_joint": ("joint with the peak speed", "", "The joint whose speed came closest to its limit."),
    "saturation_s": ("time at the torque limit", "s", "How long any motor's torque was clipped at its limit."),
}


@dataclass(frozen=True)
class RunOptions:
    """What ``pitom run`` does. ``speeds`` [m/s] replace the program's (None: the program's own);
    ``prefilter``: None (each scheme's own), ``"auto"``, or a total double-SMA length [s];
    ``torque_scale`` in (0, 1]: the share of the torque limits the planner may use; ``settle`` [s]
    simulated after the reference stops; ``vibration_threshold`` [m] for ``"auto"``;
    ``following_error`` [rad, joint side] of the safety stop."""

    schemes: tuple = ("conventional", "proposed")
    speeds: tuple | None = None
    prefilter: object = None
    torque_scale: float = 0.8
    settle: float = 0.6
    vibration_threshold: float = 0.1e-3
    following_error: float = 0.05
    auto_candidates: tuple = tuple(0.02 * k for k in range(1, 16))  # [s] 20 ... 300 ms
    max_sim_time: float = 600.0  # [s] the most simulated time a run may take (all cases, the auto search included)

    def __post_init__(self):
        for s in self.schemes:
            if s not in SCHEMES:
                raise PitomError(f"unknown scheme '{s}' (known: {', '.join(SCHEMES)})")
        if not self.schemes:
            raise PitomError("no scheme to run")
        if self.speeds is not None:
            if not self.speeds or not all(isinstance(v, float) and math.isfinite(v) and v > 0 for v in self.speeds):
                raise PitomError(f"speeds must be TCP speeds > 0 m/s, got {shown(self.speeds)}")
        if not (isinstance(self.torque_scale, float) and 0 < self.torque_scale <= 1):
            raise PitomError(f"torque_scale must be in (0, 1], got {shown(self.torque_scale)}")
        p = self.prefilter
        if not (p is None or p == "auto" or (isinstance(p, float) and math.isfinite(p) and p > 0)):
            raise PitomError(f"prefilter must be 'auto' or a length > 0 s, got {shown(p)}")
        if not (self.settle >= 0.3):
            raise PitomError(f"settle must be >= 0.3 s (the vibration is measured there), got {shown(self.settle)}")
        m = self.max_sim_time
        if not (is_real(m) and math.isfinite(m) and m > 0):
            raise PitomError(f"max_sim_time must be a time > 0 s, got {shown(m)}")
        c = self.auto_candidates
        if not (isinstance(c, tuple) and c and all(is_real(x) and math.isfinite(x) and x > 0 for x in c)):
            raise PitomError(f"auto_candidates must be a non-empty tuple of pre-filter lengths > 0 s, got {shown(c)}")

    def as_dict(self) -> dict:
        return {"schemes": list(self.schemes), "speeds_m_s": None if self.speeds is None else list(self.speeds),
                "prefilter": self.prefilter, "torque_scale": self.torque_scale, "settle_s": self.settle,
                "vibration_threshold_mm": 1e3 * self.vibration_threshold,
                "following_error_rad": self.following_error, "max_sim_time_s": self.max_sim_time}


@dataclass(eq=False)
class CaseRun:
    """One scheme at one speed: ``metrics`` (keys of :data:`METRICS`, plain values) and the series
    the report draws (time-first arrays)."""

    scheme: Scheme
    windows: tuple
    completed: bool
    stop_reason: str
    stop_message: str
    stop_time: float | None
    metrics: dict
    t: np.ndarray = field(repr=False)
    tcp: np.ndarray = field(repr=False)  # (N, 3) [m] aligned at the rest pose (see measure())
    dev: np.ndarray = field(repr=False)  # (N,) [m] distance to the planned path (NaN after the stop)
    along: np.ndarray = field(repr=False)  # (N,) [m] arc length of the nearest planned point
    motor_t: np.ndarray = field(repr=False)
    motor_err: np.ndarray = field(repr=False)  # (K, dof) [rad, joint side]
    u_frac: np.ndarray = field(repr=False)  # (N, dof) |u| / u_max
    qd_frac: np.ndarray = field(repr=False)  # (N, dof) |q̇| / q̇_max
    t_stop: float = 0.0  # [s] reference at rest
    wall_time: float = 0.0


@dataclass(eq=False)
class SpeedRun:
    """The plan at one speed and its scheme runs."""

    speed: float | None
    compiled: object
    traj: object
    planning_time: float  # [s] wall time of plan_motion, warm (the second of two identical calls)
    first_planning_time: float  # [s] wall time of the first call (kernel loading / JIT compilation included)
    planned_t: np.ndarray
    planned_tcp: np.ndarray  # (M, 3) [m]
    planned_along: np.ndarray  # (M,) [m]
    planned_tcp_speed: np.ndarray  # (M,) [m/s] the reference's TCP speed on the same 1 ms grid
    f_n1: float  # [Hz] lowest locked-motor mode at the last target
    cases: list = field(default_factory=list)

    @property
    def label(self) -> str:
        return "program speeds" if self.speed is None else f"{1e3 * self.speed:g} mm/s"


@dataclass(eq=False)
class JobResult:
    program: object
    robot: object
    options: RunOptions
    runs: list
    prefilter: dict  # scheme -> chosen total [s] and, for "auto", the search
    notes: tuple
    wall_time: float = 0.0

    @property
    def stopped(self) -> list:
        return [(r, c) for r in self.runs for c in r.cases if not c.completed]

    @property
    def exit_code(self) -> int:
        return 3 if self.stopped else 0


# ------------------------------------------------------------------------------------ helpers
def motion_moves(compiled) -> list:
    """The :mod:`pitom.motion` moves of a compiled program (MoveJ takes the joint target its
    confdata chose; MoveL / MoveC the robot-TCP pose)."""
    from ..motion import MoveC, MoveJ, MoveL, Wait

    out = []
    for m in compiled.moves:
        if m.kind == "wait":
            out.append(Wait(m.duration, name=m.name))
        elif m.kind == "joint":
            out.append(MoveJ(m.q, speed=m.speed, zone=m.zone, name=m.name))
        elif m.kind == "line":
            out.append(MoveL(m.pose, speed=m.speed, zone=m.zone, name=m.name))
        else:
            out.append(MoveC(m.via, m.pose, speed=m.speed, zone=m.zone, name=m.name))
    return out


def _plan(program, robot, speed, options):
    from ..analysis.metrics import tcp_positions, tcp_speeds
    from ..motion import plan_motion
    from ..program.compile import compile_program
    from ..robot.modes import locked_motor_modes

    compiled = compile_program(program, robot, speed=speed)
    # planned twice: the first call of a process also loads (on a fresh machine: compiles) the numba
    # kernels, so the figure reported is the second, warm one; the first is kept beside it
    times = []
    for _ in range(2):
        t0 = time.perf_counter()
        traj = plan_motion(robot, compiled.q_start, motion_moves(compiled), torque_scale=options.torque_scale)
        times.append(time.perf_counter() - t0)
        if traj.duration > options.max_sim_time:  # (before the 1 ms samples of the planned path below)
            where = "" if speed is None else f" at {1e3 * speed:g} mm/s"
            waits = sum(m.duration for m in compiled.moves if m.kind == "wait")
            raise PitomError(f"the planned motion{where} lasts {traj.duration:.6g} s ({waits:.6g} s of it WaitTime), "
                             f"more than the run may simulate (max_sim_time {options.max_sim_time:g} s, "
                             "--max-sim-time); shorten the program's waits or raise the limit")
    first, planning = times
    n = max(2, int(math.ceil(traj.duration / 1e-3)) + 1)
    t = np.linspace(0.0, traj.duration, n)
    q, qd = traj.at_time(t)[:2]
    tcp = tcp_positions(robot, q)
    speed_tcp = tcp_speeds(robot, q, qd)
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(tcp, axis=0), axis=1))])
    f_n1 = float(locked_motor_modes(robot, compiled.q_targets[-1]).frequencies[0])
    return SpeedRun(speed=speed, compiled=compiled, traj=traj, planning_time=planning, first_planning_time=first, planned_t=t,
                    planned_tcp=tcp, planned_along=along, planned_tcp_speed=speed_tcp, f_n1=f_n1)


def _where_text(run: SpeedRun, along: float) -> str:
    """Where a point of the planned path at arc length ``along`` [m] is, in the program's words:
    'the corner at p1 (MoveJ p1, line 18:5)' within two zone radii of a corner waypoint, else 'on
    MoveL p2 (line 19:5), 153 mm along the path'."""
    from scipy.spatial import cKDTree

    ins = run.compiled.instructions
    tree = cKDTree(run.planned_tcp)
    ends = [run.planned_along[tree.query(p)[1]] for p in run.compiled.tcp_targets]
    point = run.planned_tcp[int(np.argmin(np.abs(run.planned_along - along)))]
    for k, (p, z) in enumerate(zip(run.compiled.tcp_targets, run.compiled.zones)):
        if z > 0 and np.linalg.norm(point - p) <= max(2 * z, 0.01):
            name = ins[k].target.name if ins[k].target is not None else ins[k].what
            return f"the corner at {name} ({ins[k].what}, {ins[k].where}), {1e3 * along:.0f} mm along the path"
    k = min(int(np.searchsorted(ends, along)), len(ins) - 1)
    return f"on {ins[k].what} ({ins[k].where}), {1e3 * along:.0f} mm along the path"


def simulate(run: SpeedRun, robot, scheme: Scheme, windows, options: RunOptions, progress=None) -> CaseRun:
    """One scheme on the plan of ``run`` with a double SMA of ``windows`` (T₁, T₂) [s]."""
    from ..control import TrajectoryReference
    from ..shaping import DoubleSma
    from ..sim import ElasticPlant, SafetyLimits, Simulator

    q0 = run.compiled.q_start
    filt = DoubleSma(TRAJECTORY_PERIOD, windows[0], windows[1])
    ref = TrajectoryReference(run.traj, filter=filt, period=TRAJECTORY_PERIOD, derivatives=4)
    plant = ElasticPlant(robot)
    ctrl = controller_for(scheme, robot, q0)
    sim = Simulator(plant, ctrl, ref, safety=SafetyLimits(following_error=options.following_error))
    # at least two periods of the lowest mode after the stop, where the residual vibration is measured
    duration = float(ref.duration) + max(options.settle, 2.0 / run.f_n1)
    cb = None if progress is None else (lambda t, d: progress(t))
    res = sim.run(duration, start_state(scheme, plant, q0), progress=cb)
    if progress is not None:
        progress(duration)
    return measure(run, robot, scheme, windows, res, float(ref.duration), options)


def measure(run: SpeedRun, robot, scheme: Scheme, windows, res, t_stop: float, options: RunOptions) -> CaseRun:
    """The metrics of one simulated run (:data:`METRICS`).

    The TCP is taken relative to its rest position at t = 0 and put on the planned start (a
    tracker registered at the rest pose, as in the thesis' measurements; this removes the static
    sag of the rigid-feedforward PD and keeps its variation along the path). Path deviation: the
    distance of each TCP sample (at the 500 Hz trajectory ticks) to the planned TCP polyline
    (1 ms samples) while the reference moves. Residual vibration: the oscillatory part of the TCP
    after the stop (the TCP minus its centred moving average over one period of the lowest
    locked-motor mode (4.8) at the last target). Motor error: e_m = (q_m^d − q_m)/r with q_m^d the
    servo's motor reference, r q^d (rigid) or r(q^d + K⁻¹τ^d) (4.29)."""
    from ..analysis.metrics import residual_vibration, tcp_positions
    from ..shaping.distortion import point_to_polyline
    from ..studies.compare import oscillation

    log = res.log
    every = max(1, int(round(TRAJECTORY_PERIOD / (log.t[1] - log.t[0])))) if log.t.size > 1 else 1
    rows = np.arange(0, log.t.size, every)
    t = log.t[rows]
    tcp_raw = tcp_positions(robot, log.q_r[rows])
    tcp = tcp_raw - tcp_raw[0] + run.planned_tcp[0]
    moving = t <= t_stop
    dev = np.full(t.size, np.nan)
    dev[moving] = point_to_polyline(tcp[moving], run.planned_tcp)
    from scipy.spatial import cKDTree

    along = run.planned_along[cKDTree(run.planned_tcp).query(tcp)[1]]
    # the cycle time of a case that completed (a stopped case never reached its last target: None, its stop time is
    # the record's stop.time_s)
    m: dict = {"cycle_time_s": t_stop if res.completed else None, "motion_time_s": float(run.traj.duration)}
    dm = dev[moving]
    if dm.size:
        i = int(np.nanargmax(dm))
        m["path_dev_max_mm"] = 1e3 * float(dm[i])
        m["path_dev_rms_mm"] = 1e3 * float(np.sqrt(np.mean(dm**2)))
        m["path_dev_where"] = _where_text(run, float(along[moving][i]))
        corners = [p for p, z in zip(run.compiled.tcp_targets, run.compiled.zones) if z > 0]
        radii = [max(2 * z, 0.01) for z in run.compiled.zones if z > 0]
        near = np.zeros(dm.size, dtype=bool)
        for p, rad in zip(corners, radii):
            near |= np.linalg.norm(tcp[moving] - p, axis=1) <= rad
        if near.any():
            m["path_dev_corner_mm"] = 1e3 * float(dm[near].max())
    if res.completed:
        m["vibration_mm"] = 1e3 * oscillation(t, tcp, t_stop, 1.0 / run.f_n1)
        m["settling_mm"] = 1e3 * float(residual_vibration(t, tcp, t_stop, tail=0.1).amplitude)
    r = robot.drive.gear_ratio
    q_ref, qd_ref, qdd_ref = log.q_ref[rows], log.qd_ref[rows], log.qdd_ref[rows]
    if scheme.servo == "rigid":
        qm_d = r * q_ref
    else:
        qm_d = r * (q_ref + robot.link_torque(q_ref, qd_ref, qdd_ref) / robot.drive.stiffness)  # (4.29)
    e_m = (qm_d - log.q_m[rows]) / r
    m["motor_err_max_mrad"] = 1e3 * float(np.abs(e_m).max())
    u_frac = np.abs(log.u) / robot.drive.motor_torque_max
    qd_frac = np.abs(log.qd_r) / robot.limits.qd_max
    ju, jq = np.unravel_index(np.argmax(u_frac), u_frac.shape)[1], np.unravel_index(np.argmax(qd_frac), qd_frac.shape)[1]
    m["torque_peak_pct"] = 100.0 * float(u_frac.max())
    m["torque_peak_joint"] = int(ju) + 1
    m["speed_peak_pct"] = 100.0 * float(qd_frac.max())
    m["speed_peak_joint"] = int(jq) + 1
    h = float(log.t[1] - log.t[0]) if log.t.size > 1 else 0.0
    m["saturation_s"] = h * float(np.any(log.saturated, axis=1).sum())
    stop_time = None if res.completed else float(res.t_end)
    return CaseRun(scheme=scheme, windows=tuple(windows), completed=res.completed, stop_reason=res.reason.value,
                   stop_message=res.message, stop_time=stop_time, metrics=m, t=t, tcp=tcp, dev=dev, along=along,
                   motor_t=t, motor_err=e_m, u_frac=u_frac[rows], qd_frac=qd_frac[rows], t_stop=t_stop,
                   wall_time=float(res.wall_time))


def auto_prefilter(run: SpeedRun, robot, scheme: Scheme, options: RunOptions, progress=None) -> dict:
    """The smallest total double-SMA length among ``options.auto_candidates`` whose residual
    vibration after the stop is below ``options.vibration_threshold``, tried from the shortest up;
    ``{"total_s", "windows_s", "vibration_mm", "tried": [[total_s, vibration_mm | None], ...]}``
    (None: the run tripped the safety stop). Raises PitomError if none qualifies."""
    tried = []
    for total in options.auto_candidates:
        w = windows_for(total)
        case = simulate(run, robot, scheme, w, options, progress)
        vib = case.metrics.get("vibration_mm")
        tried.append([round(sum(w), 6), vib])
        if case.completed and vib is not None and vib < 1e3 * options.vibration_threshold:
            return {"total_s": round(sum(w), 6), "windows_s": [w[0], w[1]], "vibration_mm": vib, "tried": tried,
                    "speed_m_s": run.speed, "threshold_mm": 1e3 * options.vibration_threshold}
    if all(v is None for _, v in tried):  # every candidate tripped the safety stop: the vibration was never measured
        raise PitomError(f"--prefilter auto: every double SMA up to {1e3 * options.auto_candidates[-1]:.0f} ms tripped "
                         f"the {scheme.name} scheme's safety stop ({case.stop_reason}: {case.stop_message}), so no "
                         "residual vibration could be measured; check --following-error and the program")
    raise PitomError(f"--prefilter auto: no double SMA up to {1e3 * options.auto_candidates[-1]:.0f} ms keeps the "
                     f"{scheme.name} scheme's residual vibration below {1e3 * options.vibration_threshold:g} mm "
                     f"(tried [total s, vibration mm or None where the safety stop tripped]: {tried})")


class _Meter:
    """The run's progress callback (or None) and its running total."""

    def __init__(self, progress):
        self.progress = progress

    def total(self, seconds: float) -> None:
        if self.progress is not None:
            self.progress("total", seconds)


def plan_job(program, robot, options: RunOptions = RunOptions()) -> list:
    """The planning stage of :func:`run_job`: the program compiled and planned at each speed (a :class:`SpeedRun`
    each, no case simulated yet). Raises the PitomError of the first speed whose program cannot be planned (a
    MotionError naming the move), or whose motion is longer than ``options.max_sim_time``, and the error of a scheme
    whose servo the robot cannot have (each scheme's controller is built at the start). ``pitom run`` calls it
    before it creates ``--out``."""
    speeds = options.speeds if options.speeds is not None else (None,)
    runs = [_plan(program, robot, v, options) for v in speeds]
    for name in options.schemes:  # each scheme's servo at the start: one the robot cannot have (f-SPC with joint
        controller_for(SCHEMES[name], robot, runs[0].compiled.q_start)  # damping) is refused before any simulation
    return runs


def _span(options: RunOptions, run, windows_total: float) -> float:
    """The time [s] one case of ``run`` simulates with a pre-filter of ``windows_total`` [s]: the motion, the filter,
    the derivatives' lag (2 trajectory periods) and the settle time (at least two periods of the lowest mode)."""
    return run.traj.duration + windows_total + 2 * TRAJECTORY_PERIOD + max(options.settle, 2.0 / run.f_n1)


def simulated_time(runs, options: RunOptions) -> float:
    """The most time [s] the cases of ``runs`` simulate: each scheme at each speed (the motion, its pre-filter, the
    settle time) and, for ``prefilter="auto"``, every candidate of the search at the fastest speed."""
    schemes = [SCHEMES[s] for s in options.schemes]

    if options.prefilter == "auto":
        worst = max(runs, key=lambda r: -1 if r.speed is None else r.speed)
        longest = max(options.auto_candidates)
        search = sum(_span(options, worst, c) for c in options.auto_candidates) * len(schemes)
        return search + sum(_span(options, r, longest) for r in runs) * len(schemes)
    total = 0.0
    for sc in schemes:
        length = sc.window_total if options.prefilter is None else float(options.prefilter)
        total += sum(_span(options, r, sum(windows_for(length))) for r in runs)
    return total


def check_simulated_time(runs, options: RunOptions) -> float:
    """:func:`simulated_time`, or a PitomError naming it when it is above ``options.max_sim_time``."""
    total = simulated_time(runs, options)
    if total > options.max_sim_time:
        longest = max(r.traj.duration for r in runs)
        pf = ("the auto search's candidates up to " + f"{1e3 * max(options.auto_candidates):.0f} ms"
              if options.prefilter == "auto" else
              "each scheme's own pre-filter" if options.prefilter is None else f"a {1e3 * options.prefilter:g} ms pre-filter")
        raise PitomError(f"the run would simulate up to {total:.6g} s ({len(runs)} speed(s) × {len(options.schemes)} "
                         f"scheme(s): motion up to {longest:.6g} s, {pf}, {options.settle:g} s settle each), more than "
                         f"max_sim_time {options.max_sim_time:g} s (--max-sim-time); shorten the program or the "
                         "pre-filter, or raise the limit")
    return total


def run_job(program, robot, options: RunOptions = RunOptions(), progress=None, runs=None) -> JobResult:
    """Run ``program`` on ``robot`` (see the module docstring). ``progress(kind, value)`` is told
    ``("total", seconds to simulate)`` (may grow as the auto search goes on) and ``("advance",
    seconds simulated)``. ``runs``: the planning stage already done (:func:`plan_job` of the same program, robot and
    options); None plans here. Before any simulation the most simulated time is checked against
    ``options.max_sim_time`` (:func:`check_simulated_time`)."""
    wall0 = time.perf_counter()
    notes: list = []
    if runs is None:
        runs = plan_job(program, robot, options)
    check_simulated_time(runs, options)
    for r in runs:
        for n in r.compiled.notes:
            if n not in notes:
                notes.append(n)
    schemes = [SCHEMES[s] for s in options.schemes]
    meter = _Meter(progress)

    chosen: dict = {}
    total = 0.0
    if options.prefilter == "auto":
        worst = max(runs, key=lambda r: -1 if r.speed is None else r.speed)
        for sc in schemes:
            # estimate: the search stops near the scheme's own filter (x 1.5)
            guess = [c for c in options.auto_candidates if c <= 1.5 * sc.window_total] or options.auto_candidates[:1]
            meter.total(total + sum(_span(options, worst, c) for c in guess))
            chosen[sc.name] = auto_prefilter(worst, robot, sc, options, _Step(meter))
            total += sum(_span(options, worst, t) for t, _ in chosen[sc.name]["tried"])
    else:
        for sc in schemes:
            length = sc.window_total if options.prefilter is None else float(options.prefilter)
            w = windows_for(length)
            chosen[sc.name] = {"total_s": round(sum(w), 6), "windows_s": [w[0], w[1]]}
    meter.total(total + sum(_span(options, r, chosen[sc.name]["total_s"]) for r in runs for sc in schemes))
    for r in runs:
        for sc in schemes:
            r.cases.append(simulate(r, robot, sc, tuple(chosen[sc.name]["windows_s"]), options, _Step(meter)))
    return JobResult(program=program, robot=robot, options=options, runs=runs, prefilter=chosen, notes=tuple(notes),
                     wall_time=time.perf_counter() - wall0)


class _Step:
    """The per-simulation progress callback: absolute simulated time t [s] -> meter increments."""

    def __init__(self, meter: _Meter):
        self.meter, self.last = meter, 0.0

    def __call__(self, t: float) -> None:
        if t < self.last:
            self.last = 0.0
        if self.meter.progress is not None:
            self.meter.progress("advance", max(t - self.last, 0.0))
        self.last = t
