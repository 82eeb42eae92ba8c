"""Cascaded PD on the motor side (3.9), Figure 3.5, with the rigid-model feedforward (3.6).

    u = u_ff,rigid + K̄_p e_m + K_v ė_m,   K̄_p = K_p K_v,   e_m = q_m^d − q_m,   q_m^d = r q_r^d

i.e. an outer position loop (P, K_p [1/s]) whose output is a motor-speed command, and an inner
velocity loop (P, K_v [N·m·s/rad]; optional integral K_i [1/s], which the thesis leaves out):

    u_fb = K_v (K_p e_m + ė_m) [+ K_v K_i ∫(K_p e_m + ė_m) dt]

The rigid feedforward (3.6) is u_ff = r⁻¹[(r²M_m + M_r^d) q̈^d + C_r^d + G^d] + f_m(r q̇^d), which is
exactly ``robot.inverse_dynamics(q^d, q̇^d, q̈^d) / r`` of (5.1); ``friction=False`` leaves f_m out
(:func:`~pitom.control.feedforward.rigid_motor_reference`). With it this is the industrial
default ("Controller 4" of Table 5.3).

With ``feedforward=Feedforward.ELASTIC`` the motor reference is (4.29) instead of r q^d and the
feedforward is (4.27) (see :mod:`pitom.control.feedforward`): "Controller 5", the proposed scheme
of Table 5.3 — the feedback then only has to stabilize (4.31), r M_m ë_m + u_fb,m = 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np
import pinocchio as pin

from ..errors import ControlDesignError, SimulationError
from ._checks import configuration, finite_gains, real_number
from ._kernels import pd_polynomial
from .base import SERVO_PERIOD
from .feedforward import ElasticFeedforward, SecondDerivative


class Feedforward(Enum):
    """Feedforward of the cascaded PD: NONE, RIGID (3.6) with q_m^d = r q^d, or ELASTIC (4.27)
    with the motor reference (4.29)."""

    NONE = "none"
    RIGID = "rigid"
    ELASTIC = "elastic"


@dataclass(frozen=True)
class CascadedPDGains:
    """K_p [1/s] (outer position loop), K_v [N·m·s/rad, motor side] (inner velocity loop),
    K_i [1/s] (inner integral, 0 = none), each (dof,)."""

    kp: np.ndarray
    kv: np.ndarray
    ki: np.ndarray

    @staticmethod
    def by_bandwidth(robot, q, *, velocity_bandwidth: float = 100.0, position_bandwidth: float | None = None,
                     integral_bandwidth: float = 0.0) -> "CascadedPDGains":
        """Gains from loop bandwidths [Hz] at configuration q, rigid approximation of each axis.

        The inner loop sees the motor inertia plus the reflected link inertia,
        J = J_m + M_r,jj(q)/r², so K_v = 2π f_v J places its crossover at f_v (80–120 Hz in industry,
        Section 3.2.2). The outer loop's K_p = 2π f_p; by default f_p is half the lowest locked-motor
        mode (4.8) at q, below it as the rule of thumb after (3.13) asks.
        """
        from ..robot.modes import locked_motor_modes

        where = "CascadedPDGains.by_bandwidth"
        d = robot.drive
        q = configuration(where, robot, q)
        velocity_bandwidth = real_number(where, "velocity_bandwidth [Hz]", velocity_bandwidth)
        if position_bandwidth is None:
            position_bandwidth = 0.5 * float(locked_motor_modes(robot, q).frequencies[0])
        position_bandwidth = real_number(where, "position_bandwidth [Hz]", position_bandwidth)
        if not position_bandwidth < velocity_bandwidth:
            raise ControlDesignError(
                f"{where}: position_bandwidth ({position_bandwidth} Hz) must be below the velocity "
                f"bandwidth ({velocity_bandwidth} Hz)"
            )
        integral_bandwidth = real_number(where, "integral_bandwidth [Hz]", integral_bandwidth, strict=False)
        j = d.motor_inertia + np.diag(robot.link_mass_matrix(q)) / d.gear_ratio**2
        n = robot.dof
        g = CascadedPDGains(
            kp=np.full(n, 2 * np.pi * position_bandwidth),
            kv=2 * np.pi * velocity_bandwidth * j,
            ki=np.full(n, 2 * np.pi * integral_bandwidth),
        )
        finite_gains(where, f"velocity bandwidth {velocity_bandwidth:g} Hz overflows", kp=g.kp, kv=g.kv, ki=g.ki)
        return g


class CascadedPD:
    """Motor-side cascaded P/PI servo (3.9) with optional rigid feedforward (3.6).

    ``command(t, measurement, reference)`` uses only ``measurement.q_m``, ``measurement.qd_m``.

    ``interpolate``: the reference arrives at the trajectory rate and is held; with interpolation on
    (the default, as an industrial servo's fine interpolator does) the servo evaluates the held
    sample's Taylor polynomial at its own tick, q^d(t) ≈ q + q̇ τ + ½ q̈ τ², q̇^d(t) ≈ q̇ + q̈ τ with
    τ = t − t_sample, instead of a staircase that steps every trajectory period (at 2.3 rad/s and
    500 Hz a 4.6 mrad step of the motor reference on the link side).

    ``feedforward``: a :class:`Feedforward` (``True``/``False`` mean RIGID/NONE). With ELASTIC the
    motor reference and its rate come from (4.29)/(4.32) at every servo tick (Taylor-interpolated
    from the held sample, which must carry four derivatives), and ``hold_compensation`` evaluates
    u_ff at the middle of the hold interval, t + period/2: the zero-order-held torque then equals the
    interval mean of the continuous (4.27) up to O(period²) instead of O(period).
    ``model``: the robot the feedforward believes (default ``robot``; pass a perturbed copy for
    robustness runs).
    """

    def __init__(self, robot, gains: CascadedPDGains, *, feedforward=True, interpolate: bool = True,
                 period: float = SERVO_PERIOD, second_derivative: SecondDerivative = SecondDerivative.FULL,
                 hold_compensation: bool = True, friction: bool = True, model=None):
        if not isinstance(gains, CascadedPDGains):
            raise ControlDesignError(
                f"CascadedPD needs CascadedPDGains (see CascadedPDGains.by_bandwidth), got {type(gains).__name__}"
            )
        n = robot.dof
        for name in ("kp", "kv", "ki"):
            g = np.asarray(getattr(gains, name), dtype=float)
            if g.shape != (n,) or np.any(~np.isfinite(g)) or np.any(g < 0):
                raise ControlDesignError(f"gain {name} must be a finite non-negative array of shape ({n},)")
        period = real_number("CascadedPD", "period [s]", period)
        self.robot = robot
        self.model = model or robot
        self.gains = gains
        if isinstance(feedforward, bool):
            feedforward = Feedforward.RIGID if feedforward else Feedforward.NONE
        self.mode = Feedforward(feedforward)
        self.feedforward = self.mode is not Feedforward.NONE
        self.hold_compensation = bool(hold_compensation)
        self.friction = bool(friction)
        self.elastic = (
            ElasticFeedforward(model or robot, second_derivative=second_derivative, friction=friction)
            if self.mode is Feedforward.ELASTIC
            else None
        )
        self.interpolate = bool(interpolate)
        self.period = float(period)
        self._r = robot.drive.gear_ratio
        self._drive_model = self.model.drive
        self._jm_r = self._drive_model.motor_inertia * self._drive_model.gear_ratio
        self._pin_model = self.model.model
        self._pin_data = self._pin_model.createData()
        self._integral = np.zeros(n)
        self._has_integral = bool(np.any(np.asarray(gains.ki) > 0))
        self._ff_for = None  # the reference sample the cached feedforward belongs to
        self._poly_for = None  # ... and the polynomial coefficients of _command_polynomial
        self._poly = np.zeros((5, n))
        self._poly[3] = np.asarray(gains.kv, dtype=float) * np.asarray(gains.kp, dtype=float)
        self._poly[4] = np.asarray(gains.kv, dtype=float)
        self._ff = np.zeros(n)

    #: q_m^d [rad, motor side] of the last command with the elastic motor reference (4.29); None with
    #: RIGID/NONE, whose motor reference is r q^d (see base.Controller)
    motor_setpoint = None

    def reset(self, t0: float, measurement) -> None:
        self.motor_setpoint = None
        self._integral = np.zeros(self.robot.dof)
        self._ff_for = None
        self._poly_for = None
        if self.elastic is not None:
            self.elastic.reset()

    def feedforward_torque(self, reference) -> np.ndarray:
        """u_ff,rigid of (3.6) [N·m, motor side], with the motor friction f_m(r q̇^d) only if
        ``friction`` (then equal to ``robot.inverse_dynamics(q^d, q̇^d, q̈^d) / r`` of (5.1))."""
        # = rigid_motor_reference(model, q, q̇, q̈, friction=self.friction).u_ff (tested), one RNEA on
        # the controller's own scratch data: this runs once per reference sample on the servo path
        try:
            tau = pin.rnea(self._pin_model, self._pin_data, reference.q, reference.qd, reference.qdd)
        except (TypeError, ValueError, RuntimeError) as exc:
            raise SimulationError(
                f"rigid feedforward (3.6) at t = {reference.t:.6g} s: the reference must have shape "
                f"({self.robot.dof},) for q, qd, qdd ({exc})"
            ) from None
        u = tau / self._r + self._jm_r * reference.qdd
        if self.friction:
            u += self._drive_model.motor_friction(self._r * reference.qd)
        return u

    def command(self, t: float, measurement, reference) -> np.ndarray:
        if self.mode is Feedforward.ELASTIC:
            return self._command_elastic(t, measurement, reference)
        if not self._has_integral:
            return self._command_polynomial(t, measurement, reference)
        g = self.gains
        r = self._r
        q_d, qd_d = reference.q, reference.qd
        if self.interpolate:
            tau = t - reference.t
            if tau > 0:
                q_d = q_d + tau * (qd_d + (0.5 * tau) * reference.qdd)
                qd_d = qd_d + tau * reference.qdd
        # inner-loop error: the speed command K_p e_m + q̇_m^d minus q̇_m, e_m = r q^d − q_m
        v_err = g.kp * (r * q_d - measurement.q_m) + (r * qd_d - measurement.qd_m)
        self._integral += v_err * self.period
        u = g.kv * (v_err + g.ki * self._integral)
        if self.mode is Feedforward.RIGID:
            u = u + self._feedforward_for(reference)
        return u

    def _feedforward_for(self, reference) -> np.ndarray:
        # the reference is zero-order held between trajectory ticks, so is its feedforward
        if reference is not self._ff_for:
            self._ff = self.feedforward_torque(reference)
            self._ff_for = reference
        return self._ff

    def _command_polynomial(self, t: float, measurement, reference) -> np.ndarray:
        """The same law without the integral, as a polynomial in τ = t − t_sample whose
        coefficients are formed once per reference sample (at the trajectory rate):

            K_v[K_p(q_m^d(τ) − q_m) + q̇_m^d(τ) − q̇_m] + u_ff = A + τ(B + τC) − K_v K_p q_m − K_v q̇_m

        with q_m^d = r(q + q̇τ + ½q̈τ²), q̇_m^d = r(q̇ + q̈τ):  A = K_v(K_p r q + r q̇) + u_ff,
        B = K_v(K_p r q̇ + r q̈), C = ½ K_v K_p r q̈ (C = B = 0 without interpolation)."""
        if reference is not self._poly_for:
            g, r = self.gains, self._r
            c = self._poly
            ff = self._feedforward_for(reference) if self.mode is Feedforward.RIGID else 0.0
            c[0] = g.kv * (g.kp * r * reference.q + r * reference.qd) + ff
            if self.interpolate:
                c[1] = g.kv * (g.kp * r * reference.qd + r * reference.qdd)
                c[2] = 0.5 * g.kv * g.kp * r * reference.qdd
            self._poly_for = reference
        tau = t - reference.t if self.interpolate else 0.0
        return pd_polynomial(self._poly, tau if tau > 0 else 0.0, measurement.q_m, measurement.qd_m)

    def _feedback(self, v_err: np.ndarray) -> np.ndarray:
        g = self.gains
        if self._has_integral:
            self._integral += v_err * self.period
            return g.kv * (v_err + g.ki * self._integral)
        return g.kv * v_err

    def _command_elastic(self, t: float, measurement, reference) -> np.ndarray:
        tau = max(t - reference.t, 0.0) if self.interpolate else 0.0
        ref = self.elastic.at(reference, tau)  # (4.29), (4.32)
        self.motor_setpoint = ref.q_m  # the safety stop's following error is against it (base.Controller)
        # (3.9) on the elastic motor reference: K_v (K_p e_m + ė_m)
        v_err = self.gains.kp * (ref.q_m - measurement.q_m) + (ref.qd_m - measurement.qd_m)
        u_ff = (self.elastic.at(reference, tau + 0.5 * self.period, advance=False).u_ff if self.hold_compensation
                else ref.u_ff)
        return u_ff + self._feedback(v_err)
