"""Shared plumbing of the controllers that feed back link states (full-state (4.39), f-SPC (6.59),
conventional composite control (6.9)/(6.13)): the reference → motor reference conversion, the link
states (truth or observer) and the error signals of Chapter 6,

    e_r = q^d − q_r,  e_m = q_m^d − q_m,  μ = K(r⁻¹e_m − e_r)          (6.2)

all evaluated at the servo tick t (reference Taylor-interpolated from the held sample).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from ._checks import real_number
from .base import SERVO_PERIOD
from .friction import measured_compensation, stick_band
from .feedforward import ElasticFeedforward, SecondDerivative, check_no_joint_damping, rigid_motor_reference, taylor
from .observer import TrueLinkStates


class LinkFeedforward(Enum):
    """ELASTIC: (4.27) with the motor reference (4.29); RIGID: the rigid feedforward (3.6) with the
    static motor reference q_m^d = r(q^d + K⁻¹τ^d) (spring deflection of the rigid torque, no
    higher derivatives), as in the conventional SPC (Spong, 1987)."""

    ELASTIC = "elastic"
    RIGID = "rigid"


class FrictionCompensation(Enum):
    """Motor friction in the feedforward: NONE; REFERENCE, f_m(q̇_m^d) as in (4.27); MEASURED,
    f_m(q̇_m) of the encoder speed — cancels the plant's friction exactly when the model is right, so
    that (6.1b) holds without a friction residue (a stiff motor PD rejects that residue, the f-SPC's
    softer motor-side loop does not; see docs/control.md). MEASURED follows Karnopp's stick band
    (pitom.control.friction.measured_compensation): no compensation for an encoder speed inside the
    band, where the motor sticks and friction is no torque to cancel."""

    NONE = "none"
    REFERENCE = "reference"
    MEASURED = "measured"


@dataclass(frozen=True)
class Errors:
    """Errors at one tick [rad, rad/s link side; rad, rad/s motor side; N·m, N·m/s], each (dof,)."""

    e_r: np.ndarray
    ed_r: np.ndarray
    e_m: np.ndarray
    ed_m: np.ndarray
    mu: np.ndarray
    mud: np.ndarray
    u_ff: np.ndarray
    q_d: np.ndarray


class LinkStateController:
    """Base of the link-state controllers; subclasses implement ``feedback(t, errors)`` returning
    u_fb [N·m, motor side], and u = u_ff + u_fb (4.39)/(6.59)."""

    def __init__(self, robot, *, link_states=None, feedforward: LinkFeedforward = LinkFeedforward.ELASTIC,
                 second_derivative: SecondDerivative = SecondDerivative.FULL, friction: bool = True,
                 hold_compensation: bool = True, period: float = SERVO_PERIOD, model=None):
        period = real_number(type(self).__name__, "period [s]", period)
        self.robot = robot
        self.model = model or robot
        check_no_joint_damping(self.model, type(self).__name__)  # the error model (6.1) has D = 0
        self.period = float(period)
        self.link_states = link_states if link_states is not None else TrueLinkStates()
        self.feedforward = LinkFeedforward(feedforward)
        if isinstance(friction, bool):
            friction = FrictionCompensation.REFERENCE if friction else FrictionCompensation.NONE
        self.friction_mode = FrictionCompensation(friction)
        self._stick_band = stick_band(self.model.drive, self.period)
        self.friction = self.friction_mode is FrictionCompensation.REFERENCE
        self.hold_compensation = bool(hold_compensation)
        self._ff = ElasticFeedforward(self.model, second_derivative=second_derivative, friction=self.friction)
        d = self.model.drive
        self._r, self._k, self._jm = d.gear_ratio, d.stiffness, d.motor_inertia
        self._J = d.reflected_inertia  # J = r² M_m of (4.41)/(6.2)

    #: q_m^d [rad, motor side] of the last command: r(q^d + K⁻¹τ^d) of (4.29) (ELASTIC) or its static
    #: part (RIGID), see base.Controller
    motor_setpoint = None

    def reset(self, t0: float, measurement) -> None:
        self.motor_setpoint = None
        self.link_states.reset(t0, measurement)

    def _motor_reference(self, reference, tau):
        if self.feedforward is LinkFeedforward.ELASTIC:
            return self._ff.at(reference, tau)
        q, qd, qdd = taylor(reference, tau, 2)
        ref = rigid_motor_reference(self.model, q, qd, qdd, friction=self.friction)
        # the slow manifold of the rigid scheme: the spring carries the rigid link torque
        return type(ref)(q_m=ref.q_m + self._r * ref.tau / self._k, qd_m=ref.qd_m, qdd_m=ref.qdd_m,
                         u_ff=ref.u_ff, tau=ref.tau, tau_d=ref.tau_d, tau_dd=ref.tau_dd)

    def errors(self, t: float, measurement, reference) -> Errors:
        tau = max(t - reference.t, 0.0)
        ref = self._motor_reference(reference, tau)
        self.motor_setpoint = ref.q_m  # the safety stop's following error is against it (base.Controller)
        q_d, qd_d = taylor(reference, tau, min(4, 2 + len(reference.higher)))[:2]
        self.link_states.update(t, measurement)
        q_r, qd_r = self.link_states.estimate(t, measurement)
        e_r, ed_r = q_d - q_r, qd_d - qd_r
        e_m, ed_m = ref.q_m - measurement.q_m, ref.qd_m - measurement.qd_m
        r, k = self._r, self._k
        u_ff = ref.u_ff
        if self.hold_compensation:
            u_ff = self._motor_reference(reference, tau + 0.5 * self.period).u_ff
        if self.friction_mode is FrictionCompensation.MEASURED:
            u_ff = u_ff + measured_compensation(self.model.drive, measurement.qd_m, self._stick_band)
        return Errors(e_r=e_r, ed_r=ed_r, e_m=e_m, ed_m=ed_m, mu=k * (e_m / r - e_r), mud=k * (ed_m / r - ed_r),
                      u_ff=u_ff, q_d=q_d)

    def feedback(self, t: float, err: Errors) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def command(self, t: float, measurement, reference) -> np.ndarray:
        err = self.errors(t, measurement, reference)
        u = err.u_ff + self.feedback(t, err)
        self.link_states.applied(t, u)
        return u
