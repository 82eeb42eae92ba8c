"""Elastic-model feedforward (4.27) with the motor reference (4.29): the delay-free dynamic input
shaper (4.36); with joint damping, (4.29) becomes the deflection ODE K δ + D δ̇ = τ^d
(:class:`ElasticFeedforward`).

With τ^d(t) = M_r(q^d) q̈^d + C_r(q^d, q̇^d) + G(q^d) the link torque the reference needs (the
left-hand side of (3.1a) along q^d), the link equation (3.1a) M_r q̈_r + C_r + G = K(q_m/r − q_r)
solved for the motor gives the motor reference

    q_m^d = r (q^d + K⁻¹ τ^d)                                                             (4.29)
    q̇_m^d = r (q̇^d + K⁻¹ τ̇^d),   q̈_m^d = r (q̈^d + K⁻¹ τ̈^d)                           (4.32)

and the motor equation (3.1b) J_m q̈_m + f_m(q̇_m) − r⁻¹K(q_r − q_m/r) = u along (q^d, q_m^d) the
feedforward torque

    u_ff = J_m q̈_m^d + r⁻¹K(r⁻¹q_m^d − q^d) + f_m(q̇_m^d) = J_m q̈_m^d + r⁻¹τ^d + f_m(q̇_m^d)   (4.27)

τ̇^d needs q^(3), τ̈^d needs q^(4) (hence a reference with four derivatives, e.g. a double-SMA
filtered TVP). :class:`SecondDerivative` selects

* ``FULL``: the exact derivatives of τ^d along the reference (4.32). They are computed by a
  fourth-order central difference of τ evaluated on the reference's own Taylor polynomial of degree
  4 (which has exactly the reference's derivatives at t), steps ±h, ±2h with h = ``fd_step``:
  τ̇ = [τ(−2h) − 8τ(−h) + 8τ(h) − τ(2h)]/(12h), τ̈ = [−τ(−2h) + 16τ(−h) − 30τ(0) + 16τ(h) − τ(2h)]/(12h²).
  The truncation error is O(h⁴); tests/control check τ̇ against Pinocchio's analytic RNEA derivatives
  (τ̇ = ∂τ/∂q q̇ + ∂τ/∂q̇ q̈ + M_r q^(3)) and τ̈ against finite differences of that.
* ``SIMPLIFIED``: (4.33), τ̇ ≈ M_r q^(3), τ̈ ≈ M_r q^(4) (the variation of M_r, C_r, G neglected).

In the frequency domain at steady state (4.36) q_m^d = r(I − ω²K⁻¹M_r) q^d, the exact inverse of the
locked-motor link dynamics (4.35): the link follows q^d with neither delay nor residual vibration.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np
import pinocchio as pin

from ..errors import ControlDesignError, SimulationError


class SecondDerivative(Enum):
    """How τ̇^d, τ̈^d in (4.32) are formed: FULL (exact along the reference) or SIMPLIFIED (4.33)."""

    FULL = "full"
    SIMPLIFIED = "simplified"


@dataclass(frozen=True)
class MotorReference:
    """Motor reference of (4.29)/(4.32) [rad, rad/s, rad/s², motor side], the feedforward torque
    u_ff of (4.27) [N·m, motor side] and the link torque τ^d and its derivatives [N·m, N·m/s,
    N·m/s²], each of shape (dof,)."""

    q_m: np.ndarray
    qd_m: np.ndarray
    qdd_m: np.ndarray
    u_ff: np.ndarray
    tau: np.ndarray
    tau_d: np.ndarray
    tau_dd: np.ndarray


def check_no_joint_damping(robot, who: str) -> None:
    """Raise :class:`ControlDesignError` if ``robot`` (the model a link-state controller or the
    observer believes) has joint damping D > 0: the plant (3.1) supports τ_s = K(q_r − q_m/r) +
    D(q̇_r − q̇_m/r), but the error model (6.1) and the observer's innovation assume D = 0 (the
    elastic feedforward itself models D, see :class:`ElasticFeedforward`). A model without damping
    on a damped plant is allowed (model error)."""
    bad = np.flatnonzero(np.asarray(robot.drive.damping) > 0)
    if bad.size:
        j = int(bad[0])
        raise ControlDesignError(
            f"{who}: {robot.name} has joint damping {robot.drive.damping[j]:g} N·m·s/rad on joint {j + 1}; "
            f"the error model (6.1) / observer of this controller has no joint damping — build it on a "
            f"model with damping = 0"
        )


def taylor(reference, tau: float, order: int) -> tuple:
    """The held reference sample's derivatives 0..min(order, available) evaluated at
    t_sample + tau [s] by its Taylor polynomial (an industrial fine interpolator). Derivatives
    above ``order`` are treated as zero. Returns a tuple of ``order + 1`` arrays; orders the sample
    does not carry raise :class:`SimulationError` (from ``ReferenceSample.derivative``)."""
    d = [np.asarray(reference.derivative(k), dtype=float) for k in range(order + 1)]
    if tau == 0.0:
        return tuple(d)
    out = []
    for k in range(order + 1):
        acc = d[order].copy()
        for j in range(order - 1, k - 1, -1):  # Horner in tau: sum_j d[j] tau^(j-k)/(j-k)!
            acc = d[j] + acc * (tau / (j - k + 1))
        out.append(acc)
    return tuple(out)


def taylor_point(derivs, h: float) -> tuple:
    """(q, q̇, q̈) at offset h [s] of the degree-4 Taylor polynomial with derivatives ``derivs`` =
    (q, q̇, q̈, q⁽³⁾, q⁽⁴⁾) at 0."""
    q, qd, qdd, q3, q4 = derivs
    h2, h3, h4 = h * h, h**3, h**4
    return (
        q + h * qd + (h2 / 2) * qdd + (h3 / 6) * q3 + (h4 / 24) * q4,
        qd + h * qdd + (h2 / 2) * q3 + (h3 / 6) * q4,
        qdd + h * q3 + (h2 / 2) * q4,
    )


class ElasticFeedforward:
    """Motor reference (4.29) and feedforward torque (4.27) on the elastic model of ``robot``.

    Parameters
    ----------
    robot : the model the controller believes (may differ from the plant's, for robustness runs).
    second_derivative : :class:`SecondDerivative`.
    friction : include f_m(q̇_m^d) in u_ff.
    fd_step : h [s] of the central differences of the FULL option.

    **Joint damping** D > 0 (the plant's τ_s = K(q_r − q_m/r) + D(q̇_r − q̇_m/r)): the link equation
    along the reference then fixes the deflection δ = q_m^d/r − q^d only through the ODE

        K δ + D δ̇ = τ^d                                       ((4.29) with damping, re-derived)

    so on the damped joints δ is a state: :meth:`at` integrates it in time (RK4 along the held
    sample's Taylor polynomial, from δ = K⁻¹τ^d — the rest solution — at the first call after
    :meth:`reset`), and δ̇ = D⁻¹(τ^d − Kδ), δ̈ = D⁻¹(τ̇^d − Kδ̇) give q̇_m^d = r(q̇^d + δ̇),
    q̈_m^d = r(q̈^d + δ̈); (4.27) is unchanged (the spring and damper together carry τ^d). Undamped
    joints keep the algebraic (4.29). Calls must then come in non-decreasing time (``advance=False``
    evaluates ahead without moving the state, for the hold compensation).
    """

    def __init__(self, robot, *, second_derivative: SecondDerivative = SecondDerivative.FULL,
                 friction: bool = True, fd_step: float = 1e-3):
        if not fd_step > 0:
            raise ControlDesignError(f"fd_step must be > 0 s, got {fd_step}")
        self.robot = robot
        self.second_derivative = SecondDerivative(second_derivative)
        self.friction = bool(friction)
        self.fd_step = float(fd_step)
        self._model = robot.model
        self._data = robot.model.createData()
        d = robot.drive
        self._r = d.gear_ratio
        self._k = d.stiffness
        self._jm = d.motor_inertia
        self._damping = np.asarray(d.damping, dtype=float)
        self._damped = self._damping > 0
        self.damped = bool(np.any(self._damped))
        self._d_safe = np.where(self._damped, self._damping, 1.0)
        self._kd = self._k / self._d_safe  # K/D per joint [1/s] (the undamped joints' never used)
        self._rate = float(np.max(np.where(self._damped, self._kd, 0.0)))  # K/D [1/s]
        self.reset()

    def reset(self) -> None:
        """Forget the deflection state of the damped joints (the next :meth:`at` starts at rest)."""
        self._delta = None
        self._t_delta = None
        self._rest_from = None  # (t₀, δ(t₀) − K⁻¹τ, K⁻¹τ, q) where a reference at rest took over (closed form)

    def link_torque_derivatives(self, q, qd, qdd, q3, q4) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """τ^d, τ̇^d, τ̈^d [N·m, N·m/s, N·m/s²] along a reference with the given derivatives."""
        model, data = self._model, self._data
        tau0 = pin.rnea(model, data, q, qd, qdd).copy()
        if self.second_derivative is SecondDerivative.SIMPLIFIED:
            m = self.robot.link_mass_matrix(q)
            return tau0, m @ q3, m @ q4  # (4.33)
        h = self.fd_step
        ders = (q, qd, qdd, q3, q4)
        t = {}
        for s in (-2, -1, 1, 2):
            t[s] = pin.rnea(model, data, *taylor_point(ders, s * h)).copy()
        # the stencils grouped by the symmetric pairs (the same sums): at rest (q̇ = q̈ = q⁽³⁾ = q⁽⁴⁾ = 0) every
        # Taylor point is q itself, τ(±h) = τ(±2h) = τ(0) bit for bit, and the pair differences are exactly 0 (the
        # left-to-right sum G − 8G + 8G − G left an ulp of G, q̇_m^d ≈ ±1e-15 and a full Coulomb term in u_ff);
        # 16(τ₁ + τ₋₁) − (τ₂ + τ₋₂) = fl(30G) = 30·τ(0) as well. While moving the same O(h⁴) stencils.
        tau_d = (8.0 * (t[1] - t[-1]) - (t[2] - t[-2])) / (12.0 * h)
        tau_dd = (16.0 * (t[1] + t[-1]) - (t[2] + t[-2]) - 30.0 * tau0) / (12.0 * h * h)
        return tau0, tau_d, tau_dd

    def motor_reference(self, q, qd, qdd, q3, q4, *, delta=None) -> MotorReference:
        """(4.29), (4.32)/(4.33) and (4.27) for the link reference and its four derivatives.
        With joint damping the deflection state ``delta`` = δ [rad] of the damped joints is needed
        (class docstring; :meth:`at` keeps it)."""
        tau, tau_d, tau_dd = self.link_torque_derivatives(q, qd, qdd, q3, q4)
        r, k = self._r, self._k
        dl, dld, dldd = tau / k, tau_d / k, tau_dd / k  # (4.29), (4.32) / (4.33)
        if self.damped:
            if delta is None:
                raise SimulationError("ElasticFeedforward with joint damping needs the deflection state δ "
                                      "(use at(), which integrates K δ + D δ̇ = τ^d)")
            m, kd = self._damped, self._kd
            delta = np.asarray(delta, dtype=float)
            # δ̇ = D⁻¹(τ^d − Kδ) written (K⁻¹τ^d − δ)(K/D), δ̈ = (K⁻¹τ̇^d − δ̇)(K/D): the same ODE, and at the rest value
            # δ = fl(K⁻¹τ^d) (the first call's, and where the closed form at rest arrives) δ̇ = δ̈ = 0 exactly; the
            # form τ − K·fl(τ/K) left its rounding, q̇_m^d ≈ ±1e-14 and a Coulomb term in a sign set by rounding
            dl_dot = (dl - delta) * kd  # (dl = K⁻¹τ^d, dld = K⁻¹τ̇^d here: the undamped joints' (4.29), (4.32))
            dldd = np.where(m, (dld - dl_dot) * kd, dldd)
            dl = np.where(m, delta, dl)
            dld = np.where(m, dl_dot, dld)
        q_m = r * (q + dl)
        qd_m = r * (qd + dld)
        qdd_m = r * (qdd + dldd)
        u = self._jm * qdd_m + tau / r  # (4.27): r⁻¹K(r⁻¹q_m^d − q^d) = r⁻¹τ^d
        if self.friction:
            u = u + self.robot.drive.motor_friction(qd_m)
        return MotorReference(q_m=q_m, qd_m=qd_m, qdd_m=qdd_m, u_ff=u, tau=tau, tau_d=tau_d, tau_dd=tau_dd)

    def at(self, reference, tau: float = 0.0, *, advance: bool = True) -> MotorReference:
        """:meth:`motor_reference` of a held :class:`ReferenceSample` evaluated ``tau`` [s] after its
        time (Taylor interpolation). The sample must carry q⁽³⁾ and q⁽⁴⁾. With joint damping the
        deflection state is integrated up to that time (and kept unless ``advance=False``)."""
        if len(reference.higher) < 2:
            raise SimulationError(
                f"the elastic feedforward (4.27) needs the reference up to its 4th derivative; the sample at "
                f"t = {reference.t:.6g} s carries {2 + len(reference.higher)}"
            )
        if not self.damped:
            return self.motor_reference(*taylor(reference, tau, 4))
        return self.motor_reference(*taylor(reference, tau, 4), delta=self._deflection(reference, tau, advance))

    def _tau_at(self, reference, tau: float) -> np.ndarray:
        return pin.rnea(self._model, self._data, *taylor(reference, tau, 4)[:3]).copy()

    def _deflection(self, reference, tau: float, advance: bool) -> np.ndarray:
        """δ at t = reference.t + tau on the damped joints: RK4 of δ̇ = D⁻¹(τ^d − Kδ) from the last
        committed time, τ^d along the sample's Taylor polynomial; steps ≤ 0.5/(K/D). On a sample at rest
        (τ^d constant) the ODE's closed form from where the rest began instead."""
        t = reference.t + tau
        if self._delta is None:
            self._delta = self._tau_at(reference, tau) / self._k
            self._t_delta = t
            return self._delta.copy()
        span = t - self._t_delta
        if span < -1e-12:
            raise SimulationError(
                f"ElasticFeedforward with joint damping is evaluated backwards in time (t = {t:.6g} s after "
                f"{self._t_delta:.6g} s); call reset() first"
            )
        delta = self._delta
        if _at_rest(reference):
            # τ^d is constant along a sample at rest (every Taylor point is q itself), so K δ + D δ̇ = τ^d has the
            # closed form δ(t) = K⁻¹τ + (δ(t₀) − K⁻¹τ) e^{−(K/D)(t − t₀)} from the state where the rest began: δ
            # reaches fl(K⁻¹τ) itself (the RK4 state stalled a few ulps from it, its δ̇ the stall's residual)
            start = self._rest_from
            if start is None or not np.array_equal(start[3], reference.q):  # (a new rest: from the present state)
                c = self._tau_at(reference, 0.0) / self._k
                start = (self._t_delta, delta - c, c, np.array(reference.q, dtype=float))
            if span > 0:
                t0, e0, c, _ = start
                decay = np.exp(-self._kd * (t - t0))
                # past ln 2⁵³ ≈ 36.7 time constants D/K the transient is below the doubles' resolution of where it
                # started (2⁻⁵³|δ(t₀) − K⁻¹τ|): δ is the rest value (else a deflection resting at K⁻¹τ = 0, joint 1
                # of a vertical axis, kept a decaying 1e-200 and its δ̇ a Coulomb sign until e^{−x} underflowed)
                delta = np.where(decay <= _U, c, c + e0 * decay)
            if advance:
                self._rest_from = start
                if span > 0:
                    self._delta, self._t_delta = delta, t
            return delta.copy()
        if advance:
            self._rest_from = None
        if span > 0:
            n = max(1, int(np.ceil(span * self._rate / 0.5)))
            h = span / n
            k, kd = self._k, self._kd
            s0 = self._t_delta - reference.t

            def f(s, x):  # D⁻¹(τ^d − Kx) as (K⁻¹τ^d − x)(K/D) (motor_reference's form)
                return (self._tau_at(reference, s) / k - x) * kd

            for i in range(n):
                s = s0 + i * h
                k1 = f(s, delta)
                k2 = f(s + 0.5 * h, delta + 0.5 * h * k1)
                k3 = f(s + 0.5 * h, delta + 0.5 * h * k2)
                k4 = f(s + h, delta + h * k3)
                delta = delta + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
        if advance:
            self._delta, self._t_delta = delta, t
        return delta.copy()


_U = 2.0**-53  # the unit roundoff of doubles


def _at_rest(reference) -> bool:
    """Whether a held sample is at rest: q̇ = q̈ = q⁽³⁾ = q⁽⁴⁾ = 0 exactly (its Taylor polynomial is constant)."""
    return not any(np.any(reference.derivative(k)) for k in range(1, 5))


def rigid_motor_reference(robot, q, qd, qdd, *, friction: bool = True) -> MotorReference:
    """The rigid counterpart: q_m^d = r q^d (the static conversion of Section 3.2.2) and the rigid
    feedforward (3.6), u_ff = r⁻¹[(r²J_m + M_r)q̈^d + C_r + G] + f_m(r q̇^d)."""
    d = robot.drive
    r = d.gear_ratio
    tau = robot.link_torque(q, qd, qdd)
    u = tau / r + d.motor_inertia * r * qdd
    if friction:
        u = u + d.motor_friction(r * qd)
    z = np.zeros_like(tau)
    return MotorReference(q_m=r * q, qd_m=r * qd, qdd_m=r * qdd, u_ff=u, tau=tau, tau_d=z, tau_dd=z)
