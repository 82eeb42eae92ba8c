"""Link states for full-state controllers: the truth (ideal sensor) or an observer fed by the motor
encoders.

:class:`LinkObserver` is a nonlinear reduced-order observer in the spirit of Jankovic (1995) (the
one the thesis ran on the Hi5a, Section 6.5): it estimates only the unmeasured link states
(q_r, q̇_r) from the motor position and velocity (q_m, ω_m = q̇_m), the motor torque u and the
elastic model (3.1). The motor equation (3.1b)

    ω̇_m = J_m⁻¹ [u − f_m(ω_m) + r⁻¹K(q_r − q_m/r)]

carries q_r linearly, so the innovation ω̇_m − ω̂̇_m = β (q_r − q̂_r), β = K/(r J_m), is available
without knowing the link. With output injection H_1 = h_1 β⁻¹, H_2 = h_2 β⁻¹ into the model of the
link (3.1a),

    q̂̇_r = p̂ + H_1(ω̇_m − ω̂̇_m),   p̂̇ = M_r(q̂_r)⁻¹[K(q_m/r − q̂_r) − C_r(q̂_r, p̂) − G(q̂_r)] + H_2(ω̇_m − ω̂̇_m),

and the change of variables ξ_1 = q̂_r − H_1 ω_m, ξ_2 = p̂ − H_2 ω_m removes ω̇_m (no derivative of
a measurement is taken):

    ξ̇_1 = p̂ − H_1 ω̂̇_m(q̂_r),   ξ̇_2 = M_r(q̂_r)⁻¹[K(q_m/r − q̂_r) − C_r − G] − H_2 ω̂̇_m(q̂_r).

The estimation error ẽ = (q_r − q̂_r, q̇_r − p̂) obeys, to first order,
ẽ̇_1 = −h_1 ẽ_1 + ẽ_2, ẽ̇_2 = −(M_r⁻¹K + h_2 I) ẽ_1: in the modal coordinates of M_r⁻¹K (eigenvalues
ω_i², the locked-motor modes (4.8)) each mode has the error polynomial s² + h_1 s + (ω_i² + h_2),
Hurwitz for any h_1 > 0, h_2 > −ω_1². With h_1 = 2ζ_o ω_o, h_2 = ω_o² every mode's error decays at
least as fast as e^{−ζ_o ω_o t}.

The observer runs at its own period T (500 Hz in the thesis' Case IV): at its tick t_k it integrates
ξ from t_{k−1} to t_k with RK4, q_m and ω_m linearly interpolated between the two samples and u the
mean torque the servo applied over the interval (the controller feeds it every servo tick, the
observer saturates it at ±motor_torque_max as the drive does); between
ticks the estimate is extrapolated, q̂_r(t) = q̂_r(t_k) + p̂(t_k)(t − t_k) (``between_ticks='hold'``),
or the link is moved with the measured motor, q̂_r(t_k) + (q_m(t) − q_m(t_k))/r (``'motor'``).
"""

from __future__ import annotations

import numpy as np

from ..errors import ControlDesignError, SimulationError
from ._checks import finite_gains, real_number
from .base import SERVO_PERIOD, TRAJECTORY_PERIOD
from .friction import FrictionModel, motor_friction, stick_band
from .feedforward import check_no_joint_damping


def _initial_estimate(where: str, n: int, initial) -> tuple[np.ndarray, np.ndarray]:
    """``initial`` = (q̂_r, p̂) as two finite float arrays (n,), else ControlDesignError."""
    try:
        q_hat, p_hat = initial
        q_hat, p_hat = np.asarray(q_hat, dtype=float), np.asarray(p_hat, dtype=float)
    except (TypeError, ValueError):
        raise ControlDesignError(f"{where}: initial must be (q_hat [rad], p_hat [rad/s]), got {initial!r:.80}") from None
    for name, v in (("q_hat", q_hat), ("p_hat", p_hat)):
        if v.shape != (n,) or not np.all(np.isfinite(v)):
            raise ControlDesignError(
                f"{where}: initial {name} must be a finite array of shape ({n},), got {v.tolist()!r:.80} (shape {v.shape})"
            )
    return q_hat.copy(), p_hat.copy()


class TrueLinkStates:
    """The link truth (q_r, q̇_r) from the measurement: the ideal-sensor variant."""

    period = None

    def reset(self, t0: float, measurement) -> None:
        self._check(measurement)

    @staticmethod
    def _check(measurement):
        if getattr(measurement, "q_r", None) is None or getattr(measurement, "qd_r", None) is None:
            raise SimulationError("TrueLinkStates needs a measurement carrying the link truth q_r, qd_r")

    def update(self, t: float, measurement) -> None:
        pass

    def applied(self, t: float, u) -> None:
        pass

    def estimate(self, t: float, measurement) -> tuple[np.ndarray, np.ndarray]:
        """(q_r [rad], q̇_r [rad/s]) at t."""
        return measurement.q_r, measurement.qd_r


class LinkObserver:
    """Reduced-order nonlinear link-state observer (module docstring).

    Parameters
    ----------
    robot : the model the observer uses (no joint damping: ControlDesignError otherwise).
    bandwidth : ω_o / 2π [Hz] (h_2 = ω_o²).
    damping : ζ_o (h_1 = 2ζ_o ω_o).
    period : T [s], its own rate; 500 Hz by default.
    friction : the motor friction law f_m in ω̂̇_m, a :class:`~pitom.control.friction.FrictionModel`
        (True: KARNOPP, the plant's default; False: OFF). Under KARNOPP a measured motor speed
        within the plant's stick band at the servo period, |ω_m| ≤ Δv = T_s·max(f_c⁺, −f_c⁻)/J_m,
        is a stuck motor: f_m = clip(T̂, f_c⁻, f_c⁺) of the modelled net torque
        T̂ = u + r⁻¹K(q̂_r − q_m/r), so the model predicts ω̂̇_m = 0 for a motor the friction holds.
    initial : (q̂_r, p̂) at reset [rad, rad/s]; default: the rest state the motor position implies,
        q̂_r = q_m/r − K⁻¹G(q_m/r) (one fixed-point step), p̂ = ω_m/r.
    """

    def __init__(self, robot, *, bandwidth: float = 40.0, damping: float = 0.7,
                 period: float = TRAJECTORY_PERIOD, friction=FrictionModel.KARNOPP, initial=None,
                 between_ticks: str = "hold"):
        where = "LinkObserver"
        bandwidth = real_number(where, "bandwidth [Hz]", bandwidth)
        damping = real_number(where, "damping", damping)
        period = real_number(where, "period [s]", period)
        if initial is not None:
            initial = _initial_estimate(where, robot.dof, initial)
        check_no_joint_damping(robot, "LinkObserver")  # the innovation β(q_r − q̂_r) assumes D = 0
        self.robot = robot
        self.period = float(period)
        self.friction = FrictionModel.resolve(friction, "LinkObserver friction")
        self.initial = initial
        if between_ticks not in ("motor", "hold"):
            raise ControlDesignError(f"between_ticks must be 'motor' or 'hold', got {between_ticks!r}")
        self.between_ticks = between_ticks
        w = 2 * np.pi * bandwidth
        self.h1 = 2 * damping * w
        self.h2 = w * w
        d = robot.drive
        self._r, self._k, self._jm = d.gear_ratio, d.stiffness, d.motor_inertia
        self._u_max = d.motor_torque_max
        self._band = stick_band(d, SERVO_PERIOD)
        beta = self._k / (self._r * self._jm)
        self.H1 = self.h1 / beta
        self.H2 = self.h2 / beta
        finite_gains(where, f"bandwidth {bandwidth:g} Hz overflows", h1=self.h1, h2=self.h2, H1=self.H1, H2=self.H2)
        self._u_sum = None

    # ------------------------------------------------------------------ model
    def _motor_acc(self, q_hat, q_m, w_m, u):
        """ω̂̇_m of (3.1b) with the model's link estimate: (T̂ − f_m(ω_m, T̂))/J_m."""
        net = u + self._k * (q_hat - q_m / self._r) / self._r
        return (net - motor_friction(self.robot.drive, self.friction, w_m, net, self._band)) / self._jm

    def _rhs(self, xi1, xi2, q_m, w_m, u):
        q_hat = xi1 + self.H1 * w_m
        p_hat = xi2 + self.H2 * w_m
        a_m = self._motor_acc(q_hat, q_m, w_m, u)
        link_acc = self.robot.link_forward_dynamics(q_hat, p_hat, self._k * (q_m / self._r - q_hat))
        return p_hat - self.H1 * a_m, link_acc - self.H2 * a_m

    # ------------------------------------------------------------------ protocol
    def reset(self, t0: float, measurement) -> None:
        q_m, w_m = np.asarray(measurement.q_m, float), np.asarray(measurement.qd_m, float)
        if self.initial is None:
            q0 = q_m / self._r
            q_hat = q0 - self.robot.gravity(q0) / self._k
            p_hat = w_m / self._r
        else:
            q_hat, p_hat = (np.asarray(a, dtype=float) for a in self.initial)
        self._xi1 = q_hat - self.H1 * w_m
        self._xi2 = p_hat - self.H2 * w_m
        self._t_last = float(t0)
        self._meas_last = (q_m.copy(), w_m.copy())
        self._q_hat, self._p_hat = q_hat.copy(), p_hat.copy()
        self._t_est = float(t0)
        self._u_sum = np.zeros_like(q_m)
        self._u_time = 0.0
        self._u_prev = None

    def applied(self, t: float, u) -> None:
        """The controller reports the torque u [N·m] it commands from t on (held until its next tick).
        The drive saturates it at ±motor_torque_max (as the simulator's amplifier does), so the
        observer integrates the saturated torque, the one the motor actually gets."""
        u_max = self._u_max
        self._u_prev = (float(t), np.clip(np.asarray(u, dtype=float), -u_max, u_max))

    def update(self, t: float, measurement) -> None:
        """Called by the controller every servo tick before it computes its command; accounts the
        torque held since the previous tick and integrates when an observer tick is due."""
        if self._u_sum is None:
            raise SimulationError("LinkObserver.update before reset")
        if self._u_prev is not None and t > self._u_prev[0]:
            dt = t - self._u_prev[0]
            self._u_sum += dt * self._u_prev[1]
            self._u_time += dt
            self._u_prev = (float(t), self._u_prev[1])
        if t - self._t_last < self.period * (1 - 1e-9):
            return
        q1, w1 = np.asarray(measurement.q_m, float), np.asarray(measurement.qd_m, float)
        q0, w0 = self._meas_last
        T = t - self._t_last
        u = self._u_sum / self._u_time if self._u_time > 0 else np.zeros_like(q1)

        def inputs(s):  # linear interpolation of the motor samples over the interval
            return q0 + (q1 - q0) * s, w0 + (w1 - w0) * s

        xi1, xi2 = self._xi1, self._xi2
        qa, wa = inputs(0.0)
        qb, wb = inputs(0.5)
        qc, wc = inputs(1.0)
        k1 = self._rhs(xi1, xi2, qa, wa, u)
        k2 = self._rhs(xi1 + 0.5 * T * k1[0], xi2 + 0.5 * T * k1[1], qb, wb, u)
        k3 = self._rhs(xi1 + 0.5 * T * k2[0], xi2 + 0.5 * T * k2[1], qb, wb, u)
        k4 = self._rhs(xi1 + T * k3[0], xi2 + T * k3[1], qc, wc, u)
        self._xi1 = xi1 + (T / 6) * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        self._xi2 = xi2 + (T / 6) * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        self._q_hat = self._xi1 + self.H1 * w1
        self._p_hat = self._xi2 + self.H2 * w1
        # a diverging estimate is not raised here: the command it produces saturates the drive (or
        # turns non-finite) and the simulator's safety stop reports it, as a real controller's would
        self._t_last = self._t_est = float(t)
        self._meas_last = (q1.copy(), w1.copy())
        self._u_sum = np.zeros_like(q1)
        self._u_time = 0.0

    def estimate(self, t: float, measurement) -> tuple[np.ndarray, np.ndarray]:
        """(q̂_r [rad], p̂ [rad/s]) at t between observer ticks: with ``between_ticks='hold'``
        (default) extrapolated, q̂_r + p̂ (t − t_k), p̂ held; with ``'motor'`` the link is moved with
        the motor since the last tick, q̂_r + (q_m − q_m,k)/r, p̂ + (ω_m − ω_m,k)/r (deflection and
        its rate held). Measured on the Section 6.5 line (docs/control.md): 'motor' cuts the f-SPC's
        path error with an exact model from 0.75 to 0.2 mm but lengthens its settling after the
        stop (0.13 → 0.4 s), so it is not the default."""
        if self.between_ticks == "motor":
            q_k, w_k = self._meas_last
            return (self._q_hat + (np.asarray(measurement.q_m) - q_k) / self._r,
                    self._p_hat + (np.asarray(measurement.qd_m) - w_k) / self._r)
        return self._q_hat + (t - self._t_est) * self._p_hat, self._p_hat
