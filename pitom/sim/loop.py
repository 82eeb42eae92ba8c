"""The multi-rate simulation loop with a controller-style safety stop.

Every block owns its period; the plant is integrated at the base period h (the servo period by
default) and every other period must be an integer multiple of h. Zero-order holds sit between
rates: the reference is held between trajectory ticks, the torque command between servo ticks.

Order of events at a base tick t_k = k·h (pinned by tests/sim/test_loop.py):

1. **measure**    y_k = sensor(x(t_k))
2. **trajectory** if t_k is a trajectory tick: r ← reference.sample(t_k) (held otherwise)
3. **control**    if t_k is a servo tick: u ← saturate(controller.command(t_k, y_k, r))
4. **hold**       u is held (zero-order) over [t_k, t_k + h)
5. **log**        (t_k, x(t_k), u, r, y_k) is written
6. **safety**     a non-finite command, the following error and the saturation time are checked
                  (a stop ends the run at t_k); the following error is |q_m^d − q_m|/r against the
                  controller's ``motor_setpoint`` q_m^d of its last command where it has one (the
                  elastic schemes: r(q^d + K⁻¹τ^d), (4.29)), else |q^d − q_m/r| against the held
                  reference (the rigid scheme, q_m^d = r q^d)
7. **integrate**  x(t_k + h) = RK4(x(t_k), u, h); a non-finite or runaway state stops the run at t_k + h

The drive saturates the command at ±motor_torque_max as a real amplifier does; saturation is
logged (``SimLog.saturated``) and a run saturated for longer than ``SafetyLimits.saturation_time``
stops with :attr:`StopReason.TORQUE_SATURATION`.
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass
from enum import Enum
from typing import Callable

import numpy as np

from ..errors import SimulationError, frozen_result, is_real, shown
from ..control.base import ReferenceSample
from . import _compiled as _c
from .sensors import Measurement, MotorEncoder


class StopReason(Enum):
    COMPLETED = "completed"
    NON_FINITE = "non-finite state"
    RUNAWAY = "runaway (motor speed beyond the runaway bound)"
    TORQUE_SATURATION = "motor torque saturated too long"
    FOLLOWING_ERROR = "following error beyond bound"


@dataclass(frozen=True)
class SafetyLimits:
    """Safety stop settings.

    following_error : bound [rad, link side] on the servo's following error per joint (a scalar or
        (dof,)), formed from the motor encoder as a real drive does: |q_m^d − q_m|/r against the motor
        position q_m^d the controller tracks (its ``motor_setpoint``, see
        :class:`pitom.control.base.Controller`; for the elastic schemes r(q^d + K⁻¹τ^d) of (4.29), so
        the springs' deflection K⁻¹τ^d is no error), or |q_ref − q_m/r| for a controller without one
        (the rigid scheme, whose motor reference is r q_ref). ``math.inf`` disables it. Against a motor
        setpoint a second, loose bound keeps a gross-error stop on the link side (review 22): |q^d − q_m/r| ≤
        following_error + r·τ_m,max/K per joint — the setpoint's offset K⁻¹τ^d from r q^d cannot exceed the
        largest spring deflection the drive can hold, so only a τ^d beyond the drive's peak torque (a wrong
        model, a runaway feedforward) or a real following error trips it.
    saturation_time : the longest time [s] any motor may stay saturated.
    runaway_factor : the state counts as run away once |q̇_m| exceeds this multiple of the motor's
        peak speed (catches divergence long before a floating-point overflow).
    """

    following_error: float | np.ndarray = 0.25
    saturation_time: float = 0.1
    runaway_factor: float = 10.0

    def __post_init__(self):
        try:  # (numpy would read "0.01" as a number; an int beyond a float, 10 ** 400, is an OverflowError)
            fe = np.array(np.nan) if isinstance(self.following_error, (str, bytes)) else \
                np.asarray(self.following_error, dtype=float)
        except (TypeError, ValueError, OverflowError):
            fe = np.array(np.nan)
        if fe.ndim > 1 or np.isnan(fe).any() or (fe <= 0).any():
            raise SimulationError(
                f"SafetyLimits.following_error must be > 0 rad (math.inf disables it), a scalar or one value per "
                f"joint, got {shown(self.following_error)}"
            )
        if not (is_real(self.saturation_time) and self.saturation_time > 0):  # NaN fails too; math.inf disables it
            raise SimulationError(f"SafetyLimits.saturation_time must be > 0 s (math.inf disables it), got {shown(self.saturation_time)}")
        if not (is_real(self.runaway_factor) and self.runaway_factor >= 1):  # (10 ** 400 passed the comparison)
            raise SimulationError(
                f"SafetyLimits.runaway_factor must be >= 1 (a multiple of the motors' peak speed), got {shown(self.runaway_factor)}"
            )


@dataclass
class SimLog:
    """Time-first record of a run; row i is the base tick t[i]. Shapes: t (N,), x (N, 4·dof),
    u (N, dof) applied motor torque, q_ref/qd_ref/qdd_ref (N, dof) the reference as held (the last
    trajectory sample), t_ref (N,) the time that sample was taken, q_m_meas/qd_m_meas (N, dof),
    saturated (N, dof) bool."""

    t: np.ndarray
    t_ref: np.ndarray
    x: np.ndarray
    u: np.ndarray
    q_ref: np.ndarray
    qd_ref: np.ndarray
    qdd_ref: np.ndarray
    q_m_meas: np.ndarray
    qd_m_meas: np.ndarray
    saturated: np.ndarray
    dof: int

    @classmethod
    def allocate(cls, rows: int, dof: int, states: int | None = None) -> "SimLog":
        """Empty log of ``rows`` ticks; ``states``: the plant's state length (default 4·dof; a plant
        variant's extra states follow the four (N, dof) parts in ``x``)."""
        z = lambda k=dof: np.full((rows, k), np.nan)  # noqa: E731
        return cls(
            t=np.full(rows, np.nan),
            t_ref=np.full(rows, np.nan),
            x=z(states or 4 * dof),
            u=z(),
            q_ref=z(),
            qd_ref=z(),
            qdd_ref=z(),
            q_m_meas=z(),
            qd_m_meas=z(),
            saturated=np.zeros((rows, dof), dtype=bool),
            dof=dof,
        )

    def truncate(self, rows: int) -> "SimLog":
        return SimLog(
            **{k: (v[:rows] if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}
        )

    def _part(self, i):
        n = self.dof
        return self.x[:, i * n : (i + 1) * n]

    def reference_interpolated(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, q̇) of the held reference carried to each tick by its own derivatives,
        q + q̇ τ + ½ q̈ τ² and q̇ + q̈ τ with τ = t − t_ref — what an interpolating servo tracks."""
        tau = (self.t - self.t_ref)[:, None]
        return self.q_ref + tau * (self.qd_ref + 0.5 * tau * self.qdd_ref), self.qd_ref + tau * self.qdd_ref

    q_r = property(lambda self: self._part(0), doc="link position [rad], (N, dof)")
    qd_r = property(lambda self: self._part(1), doc="link velocity [rad/s], (N, dof)")
    q_m = property(lambda self: self._part(2), doc="motor position [rad, motor side], (N, dof)")
    qd_m = property(lambda self: self._part(3), doc="motor velocity [rad/s, motor side], (N, dof)")


@frozen_result("run the simulation anew (Simulator.run)")
@dataclass(frozen=True)
class SimResult:
    log: SimLog
    reason: StopReason
    t_end: float
    message: str
    joint: int | None = None  # 1-based joint that triggered the stop, if one did
    wall_time: float = 0.0

    @property
    def completed(self) -> bool:
        return self.reason is StopReason.COMPLETED


def _ticks(period: float, base: float, what: str) -> int:
    try:
        ratio = float(period) / base
    except (TypeError, ValueError):
        raise SimulationError(f"{what} period must be a number of seconds, got {shown(period)}") from None
    if not math.isfinite(ratio):
        raise SimulationError(f"{what} period {period} s is not a finite multiple of the base period {base} s")
    k = int(round(ratio))
    if k < 1 or abs(ratio - k) > 1e-9 * max(1.0, ratio):
        raise SimulationError(f"{what} period {period} s is not an integer multiple of the base period {base} s")
    return k


def _real_command(cmd, n: int, ctrl, t: float):
    """The controller's command as a float64 array (n,) and None, or, for a complex command, the command
    itself and the joint of its largest imaginary part (the caller stops with NON_FINITE). Shapes other
    than (n,) and non-numeric commands (strings, booleans, None, objects) raise SimulationError."""
    who = f"controller {type(ctrl).__name__}"
    try:
        arr = np.asarray(cmd)
    except (TypeError, ValueError) as exc:  # ragged nestings
        raise SimulationError(f"{who} returned a command that is not an array at t = {t:.4f} s ({exc})") from None
    if arr.shape != (n,):
        raise SimulationError(
            f"{who} returned a command of shape {arr.shape} at t = {t:.4f} s; a motor torque of shape ({n},) is needed"
        )
    if arr.dtype.kind == "c":
        return arr, int(np.argmax(np.abs(arr.imag)))
    if arr.dtype.kind not in "iuf":
        raise SimulationError(
            f"{who} returned a command of dtype {arr.dtype} ({arr.tolist()!r:.60}) at t = {t:.4f} s; "
            "a motor torque is an array of real numbers [N·m]"
        )
    return arr.astype(np.float64), None


def _setpoint(ctrl, n: int, t: float, rinv: np.ndarray):
    """The controller's ``motor_setpoint`` q_m^d [rad, motor side] as the link-side q_m^d/r (float64
    (n,)), or None if it has none at this tick; a setpoint of another shape or kind is a SimulationError."""
    sp = ctrl.motor_setpoint
    if sp is None:
        return None
    arr = np.asarray(sp)
    if arr.shape != (n,) or arr.dtype.kind not in "iuf":
        raise SimulationError(
            f"controller {type(ctrl).__name__} has a motor_setpoint of shape {arr.shape} and dtype {arr.dtype} at "
            f"t = {t:.4f} s; a motor position of shape ({n},) [rad] is needed"
        )
    return arr.astype(np.float64) * rinv


class Simulator:
    """Closed loop of reference → controller → elastic plant (see the module docstring).

    ``max_log_bytes``: the most memory a run's log may take (4 GiB: about an hour of a 6-axis robot at 2.5 kHz); a
    longer run is a SimulationError before anything is allocated."""

    max_log_bytes: int = 4 * 2**30

    def __init__(
        self,
        plant,
        controller,
        reference,
        *,
        sensor: MotorEncoder | None = None,
        base_period: float | None = None,
        safety: SafetyLimits = SafetyLimits(),
    ):
        self.plant = plant
        self.controller = controller
        self.reference = reference
        self.sensor = sensor or MotorEncoder(plant.dof)
        sensor_dof = getattr(self.sensor, "dof", None)
        if isinstance(sensor_dof, (bool, np.bool_)) or not isinstance(sensor_dof, (int, np.integer)) \
                or sensor_dof != plant.dof:
            raise SimulationError(
                f"sensor {type(self.sensor).__name__} measures {sensor_dof!r:.40} joints but the plant has {plant.dof} "
                f"({plant.robot.name}); build it as MotorEncoder({plant.dof}, ...)"
            )
        try:
            if isinstance(base_period, (bool, np.bool_, str, bytes)):
                raise TypeError
            self.h = float(base_period if base_period is not None else controller.period)
        except (TypeError, ValueError):
            raise SimulationError(f"base period must be a number of seconds, got {shown(base_period)}") from None
        if not (self.h > 0 and math.isfinite(self.h)):
            raise SimulationError(f"base period must be a finite number > 0 s, got {self.h}")
        self.ctrl_every = _ticks(controller.period, self.h, "controller")
        self.ref_every = _ticks(reference.period, self.h, "reference")
        self.safety = safety
        d = plant.robot.drive
        self._u_max = d.motor_torque_max
        self._rinv = 1.0 / d.gear_ratio
        self._qd_runaway = safety.runaway_factor * d.motor_speed_max
        fe = np.asarray(safety.following_error, dtype=float)
        if fe.shape not in ((), (plant.dof,)):
            raise SimulationError(
                f"SafetyLimits.following_error must be a scalar or have shape ({plant.dof},), got {fe.shape}"
            )
        self._ferr = np.broadcast_to(fe, (plant.dof,))
        # the loose link-side bound against a motor setpoint (SafetyLimits): the bound plus the largest deflection
        # r·τ_m,max/K the drive can hold (0 for a rigid transmission, K = inf)
        self._ferr_link = self._ferr + d.gear_ratio * d.motor_torque_max / np.asarray(d.stiffness, dtype=float)

    def run(
        self,
        duration: float,
        x0: np.ndarray,
        *,
        progress: Callable[[float, float], None] | None = None,
    ) -> SimResult:
        """Simulate ``duration`` [s] from state x0; ``progress(t, duration)`` is called about every 10 %.

        A duration off the base grid is rounded up to whole base periods (the run covers at least the
        requested time; ``SimResult.t_end`` and the message say how far it went)."""
        if not (duration > 0 and math.isfinite(duration)):
            raise SimulationError(f"duration must be a positive finite time, got {duration}")
        n = self.plant.dof
        size = getattr(self.plant, "state_size", 4 * n)
        x = np.array(x0, dtype=float)
        if x.shape != (size,) or not np.all(np.isfinite(x)):
            raise SimulationError(f"x0 must be a finite array of shape ({size},), got {x.shape}")
        h = self.h
        ratio = duration / h
        steps = int(round(ratio))
        if abs(ratio - steps) > 1e-9 * max(1.0, ratio) or steps < 1:  # off the base grid: round up, never cut
            steps = max(math.ceil(ratio), 1)
        ref_n = steps // self.ref_every + 1
        need = (steps + 1) * (8 * (2 + size + 6 * n) + n) + ref_n * 3 * n * 8  # the log's arrays and the held references
        if need > self.max_log_bytes:  # (numpy's MemoryError, untyped, after minutes of swapping: user trial 3, F4)
            raise SimulationError(
                f"Simulator.run: {duration:.6g} s at the base period {h:g} s is {steps + 1} ticks, whose log would take "
                f"{need / 2**30:.3g} GiB, more than Simulator.max_log_bytes ({self.max_log_bytes / 2**30:.3g} GiB); "
                "simulate a shorter time or raise max_log_bytes")
        log = SimLog.allocate(steps + 1, n, size)
        log.t[:] = np.arange(steps + 1) * h
        ref_rows = np.empty((ref_n, 3, n))
        sensor, ctrl, ref_src, plant = self.sensor, self.controller, self.reference, self.plant
        log_meas = not sensor.ideal
        u_max, rinv, ferr, qd_run = self._u_max, self._rinv, self._ferr, self._qd_runaway
        has_setpoint = hasattr(self.controller, "motor_setpoint")
        sat_max = self.safety.saturation_time / h
        limits = np.ascontiguousarray(np.vstack([rinv, ferr, u_max, self._ferr_link if has_setpoint else
                                                 np.full(n, np.inf)]))
        sat_count = np.zeros(n)
        servo_checks, step_checked = _c.servo_checks, plant.step_checked
        sensor.reset()
        meas = sensor.measure(0.0, x)
        ctrl.reset(0.0, meas)
        ref = None  # sampled at tick 0 (every period divides 0)
        u = np.zeros(n)
        sat = np.zeros(n, dtype=bool)
        reason, message, joint, rows = StopReason.COMPLETED, "", None, steps + 1
        integrate_stop = False
        setpoint = None
        ref_every, ctrl_every = self.ref_every, self.ctrl_every
        log_x, log_u, log_sat = log.x, log.u, log.saturated
        next_progress = 0.1 * duration
        wall0 = _time.perf_counter()
        for k in range(steps + 1):
            t = k * h
            if k:  # 1. measure (tick 0 was measured for reset)
                meas = sensor.measure(t, x)
            if k % ref_every == 0:  # 2. trajectory
                ref = ref_src.sample(t)
                shapes = (np.shape(ref.q), np.shape(ref.qd), np.shape(ref.qdd))
                if shapes != ((n,), (n,), (n,)):
                    raise SimulationError(
                        f"reference {type(ref_src).__name__} returned q, qd, qdd of shapes {shapes} at "
                        f"t = {t:.4f} s; ({n},) each is needed"
                    )
                row = ref_rows[k // ref_every]
                row[0], row[1], row[2] = ref.q, ref.qd, ref.qdd
            if k % ctrl_every == 0:  # 3. control, 4. hold (saturated at the drive)
                cmd = ctrl.command(t, meas, ref)
                if type(cmd) is not np.ndarray or cmd.dtype != np.float64 or cmd.shape != (n,):
                    cmd, j = _real_command(cmd, n, ctrl, t)
                    if j is not None:  # a complex torque: stopped as a non-finite one, the drive outputs nothing
                        log_x[k] = x
                        if log_meas:
                            log.q_m_meas[k] = meas.q_m
                            log.qd_m_meas[k] = meas.qd_m
                        reason, joint, rows = StopReason.NON_FINITE, j + 1, k + 1
                        message = (f"joint {j + 1}: controller {type(ctrl).__name__} commanded a complex motor torque "
                                   f"({cmd[j]}) at t = {t:.4f} s; a motor torque is real")
                        break
                # u is reused: the log keeps copies, and the plant reads it before the next command
                held = cmd  # the raw command, held until the next servo tick
                # the following error's reference, link side: the controller's motor setpoint q_m^d/r
                # (held with the command) or, without one, the held reference q^d
                setpoint = _setpoint(ctrl, n, t, rinv) if has_setpoint else None
                code, j = servo_checks(ref.q if setpoint is None else setpoint, ref.q, meas.q_m, limits, cmd, u,
                                       sat, sat_count, sat_max)
            else:  # the held raw command again: the same u, and a saturated joint stays saturated
                code, j = servo_checks(ref.q if setpoint is None else setpoint, ref.q, meas.q_m, limits, held, u,
                                       sat, sat_count, sat_max)
            # 5. log
            log_x[k] = x
            log_u[k] = u
            log_sat[k] = sat
            if log_meas:
                log.q_m_meas[k] = meas.q_m
                log.qd_m_meas[k] = meas.qd_m
            # 6. safety
            if code == 1:
                against = ref.q if setpoint is None else setpoint
                err = abs(against[j] - meas.q_m[j] * rinv[j])
                reason, joint, rows = StopReason.FOLLOWING_ERROR, j + 1, k + 1
                message = f"joint {j + 1}: following error {err:.4g} rad > {ferr[j]:.4g} rad at t = {t:.4f} s"
                if setpoint is not None:
                    message += " (against the motor setpoint)"
                break
            if code == 4:  # the loose link-side bound against the reference (only with a motor setpoint)
                err = abs(ref.q[j] - meas.q_m[j] * rinv[j])
                reason, joint, rows = StopReason.FOLLOWING_ERROR, j + 1, k + 1
                message = (f"joint {j + 1}: link-side error |q^d - q_m/r| {err:.4g} rad > {self._ferr_link[j]:.4g} rad "
                           f"(the following-error bound plus the largest spring deflection r·τ_m,max/K the drive can "
                           f"hold) at t = {t:.4f} s")
                break
            if code == 3:
                reason, joint, rows = StopReason.NON_FINITE, j + 1, k + 1
                message = (f"joint {j + 1}: controller {type(ctrl).__name__} commanded a non-finite motor torque "
                           f"({held[j]}) at t = {t:.4f} s")
                break
            if code == 2:
                reason, joint, rows = StopReason.TORQUE_SATURATION, j + 1, k + 1
                message = (
                    f"joint {j + 1}: motor torque saturated at {u_max[j]:.4g} N·m for more than "
                    f"{self.safety.saturation_time:.4g} s (t = {t:.4f} s)"
                )
                break
            if k == steps:
                break
            # 7. integrate
            x, code, j = step_checked(x, u, h, qd_run)
            if code:
                integrate_stop = True
                rows = k + 1
                joint = j + 1
                if code == 1:
                    reason = StopReason.NON_FINITE
                    message = f"joint {j + 1}: state became non-finite integrating from t = {t:.4f} s"
                else:
                    reason = StopReason.RUNAWAY
                    message = (
                        f"joint {j + 1}: motor speed {x[3 * n + j]:.4g} rad/s beyond the runaway bound "
                        f"{qd_run[j]:.4g} rad/s at t = {t + h:.4f} s"
                    )
                break
            if progress is not None and t >= next_progress:
                progress(t, duration)
                next_progress += 0.1 * duration
        wall = _time.perf_counter() - wall0
        # the reference is held between trajectory ticks: expand the rows it produced
        idx = np.arange(steps + 1) // ref_every
        log.q_ref[:], log.qd_ref[:], log.qdd_ref[:] = (ref_rows[idx, i] for i in range(3))
        log.t_ref[:] = idx * (ref_every * h)
        if not log_meas:
            log.q_m_meas[:] = log.x[:, 2 * n : 3 * n]
            log.qd_m_meas[:] = log.x[:, 3 * n : 4 * n]
        log = log.truncate(rows)
        t_end = float(log.t[-1])
        if integrate_stop:  # the state that failed is x(t_k + h), one tick after the last row
            t_end += h
        if reason is StopReason.COMPLETED:
            message = f"completed {t_end:.6g} s"
            if abs(t_end - duration) > 1e-9 * max(1.0, duration):
                message += f" (the requested {duration:.6g} s rounded up to whole base periods of {h:.6g} s)"
        return SimResult(log=log, reason=reason, t_end=t_end, message=message, joint=joint, wall_time=wall)


__all__ = ["Measurement", "SafetyLimits", "SimLog", "SimResult", "Simulator", "StopReason"]
