"""Singular-perturbation control with feedforward (Chapter 6): the f-SPC and the conventional
composite control.

Error model (6.1)/(6.2). With the feedforward (4.27) the errors e_r = q^d − q_r, e_m = q_m^d − q_m
obey (J = r²J_m, v = r u_fb, μ = K(r⁻¹e_m − e_r), all link side)

    M_r ë_r = μ                                                  (6.1a)/(6.2a)
    μ̈ = −K(J⁻¹ + M_r⁻¹) μ − K J⁻¹ v                              (6.2b), real time (ε²K̄ = K)

**f-SPC** (Section 6.3). Decoupling fast control (6.36)/(6.37), in real time:

    v_f = J K⁻¹(L_p μ + L_d μ̇) − (I + J M_r⁻¹) μ                 (6.39)
  ⇒ μ̈ + L_d μ̇ + L_p μ = −K J⁻¹ v_s                              (6.38) with the slow input
    v_s = J K⁻¹ L_p M_r (K_p e_r + K_d ė_r)                        (6.47)

and, with μ = M_r ë_r, μ̇ = M_r e_r⁽³⁾, μ̈ = M_r e_r⁽⁴⁾ at steady state, the full closed loop

    M_r e⁽⁴⁾ + L_d M_r e⁽³⁾ + L_p M_r(ë + K_d ė + K_p e) = 0        (6.61)

which for scalar L_p = l_p I, L_d = l_d I (6.62) factors into n copies of

    s⁴ + l_d s³ + l_p s² + l_p k_d s + l_p k_p = 0                 (6.63), real time

(the thesis' l_p = ε²a²ω_s², l_d = 2εζaω_s become l_p = (aω_s)², l_d = 2ζaω_s in real time). Gains,
:class:`GainMethod`:

* REDUCED_M0 (Controller 1): the separate time scales (6.57) taken literally, k_p = ω_s²,
  k_d = 2ζω_s, l_p = (aω_s)², l_d = 2ζaω_s; its full loop (6.63) is Hurwitz iff a > 2 (6.64),
  Routh's s¹ entry 2ζa²ω_s³(a − 2)/(a − 1).
* REDUCED_MEPS (Controller 2): k_p, k_d making the reduced model on M_ε (6.55)/(6.65a),
  ë + [k_d + (l_d/l_p)(k_d² − k_p)] ė + [k_p + (l_d/l_p) k_d k_p] e = 0, equal to (6.57a); with
  c = l_d/l_p = 2ζ/(aω_s): k_p = ω_s²/(1 + c k_d) (6.66a) and k_d the one positive root of
  c²k_d³ + 2c k_d² + (1 − 2ζω_s c) k_d − 2ζω_s − cω_s² = 0 (one sign change: exactly one), the
  closed form (6.66b) of which is :func:`reduced_model_kd_closed_form` (checked in the tests).
* FULL (Controller 3): pole placement of the full model, (6.63) = (6.71)
  s⁴ + c_3 s³ + c_2 s² + c_1 s + c_0 ⇒ l_d = c_3, l_p = c_2, k_d = c_1/c_2, k_p = c_0/c_2 (6.72), by
  default with (6.71) = (s² + 2ζω_s s + ω_s²)(s² + 2ζaω_s s + a²ω_s²).

Building gains checks the full loop (6.63): REDUCED_M0 needs a > 2 (6.64); every method's (6.63)
must be Hurwitz; otherwise :class:`ControlDesignError` says so (``check=False`` builds anyway, to
demonstrate the instability).

**Conventional composite control** (Section 6.2): fast PD on μ (6.10), v_f = L_p μ + L_d μ̇, and the
slow PD (6.13) v_s = [J + (I + L_p)M_r](K_p e_r + K_d ė_r) designed on the modified manifold (6.12),
giving ë_r + K_d ė_r + K_p e_r = 0 (6.14) on M_0. Gains per joint, decentralized (J_r = M_r,jj):
the boundary layer (6.11) of joint j is μ̈ + (k/J)l_d μ̇ + k[(1 + l_p)/J + 1/J_r] μ = 0, so
ω_f = aω_s needs l_p = J(ω_f²/k − 1/J_r) − 1 and l_d = 2ζω_f J/k (Figure 6.2's l_d = 2ζJω_f with
l_p = 0 is the special case ω_f² = k(1/J + 1/J_r)).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np

from ..errors import ControlDesignError, is_real, shown
from ._checks import configuration, finite_gains, hurwitz_quartic, real_number
from .linkstate import LinkFeedforward, LinkStateController


class GainMethod(Enum):
    """How the f-SPC gains are computed (Table 6.1): Controller 1, 2, 3."""

    REDUCED_M0 = "reduced model on M_0 (6.57)"
    REDUCED_MEPS = "reduced model on M_eps (6.55)/(6.66)"
    FULL = "full model (6.71)/(6.72)"


def reduced_model_kd_closed_form(omega_s: float, zeta: float, a: float) -> float:
    """k_d of (6.66b) as printed (ξ read as ζ): β^{1/3}/6 − aω_s/(3ζ) + aω_s²(12ζ² + a)/(6β^{1/3}ζ²),
    β = 6√(3α) + (aω_s³/ζ³)[a² + 18(a + 3)ζ²], α = (a²ω_s⁶/ζ⁴)[(1 − ζ²)a² + 2ζ²(9 − 8ζ²)a + 27ζ²]."""
    w, z = omega_s, zeta
    alpha = a**2 * w**6 / z**4 * ((1 - z**2) * a**2 + 2 * z**2 * (9 - 8 * z**2) * a + 27 * z**2)
    beta = 6 * np.sqrt(3 * alpha) + a * w**3 / z**3 * (a**2 + 18 * (a + 3) * z**2)
    b3 = np.cbrt(beta)
    return float(b3 / 6 - a * w / (3 * z) + a * w**2 * (12 * z**2 + a) / (6 * b3 * z**2))


@dataclass(frozen=True)
class SPCGains:
    """f-SPC gains in real time: k_p [1/s²], k_d [1/s], l_p [1/s²], l_d [1/s] (scalars, (6.62)),
    with the design data (method, ω_s [rad/s], ζ, a)."""

    kp: float
    kd: float
    lp: float
    ld: float
    method: GainMethod
    omega_s: float
    zeta: float
    a: float

    @property
    def characteristic(self) -> np.ndarray:
        """Coefficients of the full closed loop (6.63), highest power first."""
        return np.array([1.0, self.ld, self.lp, self.lp * self.kd, self.lp * self.kp])

    @property
    def closed_loop_roots(self) -> np.ndarray:
        """Roots of (6.63) [1/s]: the poles of the linearized full model under this control."""
        return np.roots(self.characteristic)

    @property
    def stable(self) -> bool:
        return bool(np.all(self.closed_loop_roots.real < 0))

    @staticmethod
    def target_polynomial(omega_s: float, zeta: float, a: float) -> np.ndarray:
        """(6.71) as the product of the slow (6.57a) and the fast (6.57b, slow time) polynomials."""
        return np.polymul([1.0, 2 * zeta * omega_s, omega_s * omega_s],  # (products: inf, not an OverflowError, for
                          [1.0, 2 * zeta * a * omega_s, (a * omega_s) * (a * omega_s)])  # an absurd bandwidth)

    @staticmethod
    def from_polynomial(c, *, omega_s: float = float("nan"), zeta: float = float("nan"),
                        a: float = float("nan")) -> "SPCGains":
        """(6.72) from (6.71) s⁴ + c_3 s³ + c_2 s² + c_1 s + c_0, ``c`` = [1, c_3, c_2, c_1, c_0].

        (6.71) is the full closed loop (6.63) these gains give, so it must be real and Hurwitz
        (Routh–Hurwitz): otherwise ControlDesignError naming the roots not in the left half plane."""
        c = hurwitz_quartic("SPCGains.from_polynomial", "c (6.71)", c)
        return SPCGains(kp=c[4] / c[2], kd=c[3] / c[2], lp=c[2], ld=c[1], method=GainMethod.FULL,
                        omega_s=omega_s, zeta=zeta, a=a)

    @staticmethod
    def design(bandwidth: float, zeta: float = 0.7, a: float = 2.5, method: GainMethod = GainMethod.FULL,
               *, check: bool = True) -> "SPCGains":
        """Gains for a slow bandwidth ω_s = 2π·``bandwidth`` [Hz], damping ζ and time-scale ratio a
        (bandwidth finite > 0, 0 < ζ ≤ 1, a finite > 0; ControlDesignError naming the argument)."""
        where = "SPCGains.design"
        try:
            method = GainMethod(method)
        except (ValueError, TypeError):
            names = ", ".join(f"GainMethod.{m.name}" for m in GainMethod)
            raise ControlDesignError(f"{where}: method must be one of {names}, got {method!r}") from None
        bandwidth = real_number(where, "slow bandwidth [Hz]", bandwidth)
        zeta = real_number(where, "zeta", zeta, maximum=1.0)
        a = real_number(where, "a", a)
        w = 2 * np.pi * bandwidth
        lp, ld = (a * w) * (a * w), 2 * zeta * a * w
        if method is GainMethod.REDUCED_M0:
            kp, kd = w * w, 2 * zeta * w
            g = SPCGains(kp=kp, kd=kd, lp=lp, ld=ld, method=method, omega_s=w, zeta=zeta, a=a)
        elif method is GainMethod.REDUCED_MEPS:
            c = ld / lp
            roots = np.roots([c * c, 2 * c, 1 - 2 * zeta * w * c, -2 * zeta * w - c * w * w])
            pos = [x.real for x in roots if abs(x.imag) < 1e-9 * abs(x) and x.real > 0]
            if len(pos) != 1:
                raise ControlDesignError(f"(6.66): expected one positive k_d, got roots {roots}")
            kd = pos[0]
            kp = w * w / (1 + c * kd)  # (6.66a)
            g = SPCGains(kp=kp, kd=kd, lp=lp, ld=ld, method=method, omega_s=w, zeta=zeta, a=a)
        else:
            g = SPCGains.from_polynomial(SPCGains.target_polynomial(w, zeta, a), omega_s=w, zeta=zeta, a=a)
        finite_gains(where, f"bandwidth {bandwidth:g} Hz, a = {a:g} overflow", kp=g.kp, kd=g.kd, lp=g.lp, ld=g.ld)
        if check:
            if method is GainMethod.REDUCED_M0 and not a > 2:
                raise ControlDesignError(
                    f"f-SPC gains ({method.value}): a = {a:g} violates (6.64) a > 2 — the full closed loop (6.63) "
                    f"is unstable (roots {np.round(g.closed_loop_roots, 3)} 1/s)"
                )
            if not g.stable:
                raise ControlDesignError(
                    f"f-SPC gains ({method.value}, a = {a:g}): the full closed loop (6.63) is unstable, "
                    f"roots {np.round(g.closed_loop_roots, 3)} 1/s"
                )
        return g


class FSPC(LinkStateController):
    """f-SPC (6.59): u = u_ff + r⁻¹(v_s + v_f), v_f of (6.39), v_s of (6.47), with the elastic
    feedforward (4.27) (or the rigid one, for comparison). M_r is evaluated at the reference q^d(t).

    ``link_states``: :class:`~pitom.control.observer.TrueLinkStates` (default, ideal sensor) or a
    :class:`~pitom.control.observer.LinkObserver`. Other keywords: see
    :class:`~pitom.control.linkstate.LinkStateController`.

    ``joints`` (0-based indices, default all): the joints under f-SPC, as the thesis ran it on the
    first three axes of the HS165 (Section 6.5); the others keep the motor-side cascaded PD (3.9) of
    ``pd_gains`` on the elastic motor reference (Controller 5). For a subset S the decoupling term
    uses the S-rows of M_r⁻¹μ (exact: μ̈_S = K_S(ë̄_m,S − (M_r⁻¹μ)_S)) and the slow input M_r,SS in
    place of M_r: below the other joints' modes their links move with their stiffly held motors
    (ë_O ≈ 0), so M_r ë = μ gives μ_S = M_r,SS ë_S.
    """

    def __init__(self, robot, gains: SPCGains, *, joints=None, pd_gains=None, **kwargs):
        if not isinstance(gains, SPCGains):
            raise ControlDesignError("FSPC needs SPCGains (see SPCGains.design)")
        finite_gains("FSPC", "SPCGains must be finite", kp=gains.kp, kd=gains.kd, lp=gains.lp, ld=gains.ld)
        super().__init__(robot, **kwargs)
        self.gains = gains
        n = robot.dof
        if joints is None:
            self.joints = None
        else:
            try:
                given = None if isinstance(joints, (str, bytes)) else [joints] if is_real(joints) else list(joints)
                if given is None or not all(is_real(j) and int(j) == j for j in given):  # (bools, strings: no index)
                    raise ValueError
                sel = sorted({int(j) for j in given})
                if len(sel) != len(given):  # a joint twice: a typo, not a selection
                    raise ValueError
            except (TypeError, ValueError, OverflowError):
                raise ControlDesignError(f"FSPC: joints must be 0-based integer joint indices, got {shown(joints)}") from None
            if not sel or sel[0] < 0 or sel[-1] >= n:
                raise ControlDesignError(f"joints must be 0-based indices in [0, {n - 1}], got {joints}")
            self.joints = np.array(sel)
            self.others = np.array([j for j in range(n) if j not in sel], dtype=int)
            if self.others.size and pd_gains is None:
                raise ControlDesignError("FSPC on a subset of joints needs pd_gains for the others")
            self.pd_gains = pd_gains

    def feedback(self, t, err) -> np.ndarray:
        g = self.gains
        m = self.model.link_mass_matrix(err.q_d)
        jk = self._J / self._k
        if self.joints is None:
            v_s = jk * g.lp * (m @ (g.kp * err.e_r + g.kd * err.ed_r))  # (6.47)
            v_f = jk * (g.lp * err.mu + g.ld * err.mud) - err.mu - self._J * np.linalg.solve(m, err.mu)  # (6.39)
            return (v_s + v_f) / self._r
        S, O = self.joints, self.others
        m_inv = np.linalg.inv(m)
        w = m[np.ix_(S, S)]
        v_s = jk[S] * g.lp * (w @ (g.kp * err.e_r[S] + g.kd * err.ed_r[S]))  # (6.47) on S
        v_f = jk[S] * (g.lp * err.mu[S] + g.ld * err.mud[S]) - err.mu[S] - self._J[S] * (m_inv @ err.mu)[S]  # (6.39)
        u = np.empty(self.robot.dof)
        u[S] = (v_s + v_f) / self._r[S]
        if O.size:
            pg = self.pd_gains
            u[O] = pg.kv[O] * (pg.kp[O] * err.e_m[O] + err.ed_m[O])  # (3.9)
        return u


@dataclass(frozen=True)
class CompositeGains:
    """Conventional composite-control gains (6.9)–(6.14), per joint (dof,): K_p [1/s²], K_d [1/s]
    (slow), L_p [-], L_d [s] (fast)."""

    kp: np.ndarray
    kd: np.ndarray
    lp: np.ndarray
    ld: np.ndarray

    @staticmethod
    def design(robot, q, bandwidth: float, zeta: float = 0.7, a: float = 2.5) -> "CompositeGains":
        """Slow (6.14) at ω_s = 2π·bandwidth, boundary layer (6.11) of each joint at ω_f = aω_s
        (decentralized, J_r = M_r,jj(q)), see the module docstring."""
        where = "CompositeGains.design"
        bandwidth = real_number(where, "slow bandwidth [Hz]", bandwidth)
        zeta = real_number(where, "zeta", zeta, maximum=1.0)
        a = real_number(where, "a", a)
        q = configuration(where, robot, q)
        n = robot.dof
        w = 2 * np.pi * bandwidth
        wf = a * w
        J = robot.drive.reflected_inertia
        k = robot.drive.stiffness
        jr = np.diag(robot.link_mass_matrix(q))
        lp = J * (wf * wf / k - 1 / jr) - 1
        bad = np.flatnonzero(lp <= -1)
        if bad.size:
            raise ControlDesignError(f"joint {bad[0] + 1}: the boundary layer cannot be slowed to {wf:.4g} rad/s (L_p <= -1)")
        g = CompositeGains(kp=np.full(n, w * w), kd=np.full(n, 2 * zeta * w), lp=lp, ld=2 * zeta * wf * J / k)
        finite_gains(where, f"bandwidth {bandwidth:g} Hz, a = {a:g} overflow", kp=g.kp, kd=g.kd, lp=g.lp, ld=g.ld)
        return g


class CompositeSPC(LinkStateController):
    """Conventional composite control: u = u_ff + r⁻¹(v_f + v_s), v_f = L_p μ + L_d μ̇ (6.10),
    v_s = [J + (I + L_p)M_r](K_p e_r + K_d ė_r) (6.13). Default feedforward: RIGID (Spong's SPC,
    slow control on the rigid model); ELASTIC gives the conventional SPC with feedforward."""

    def __init__(self, robot, gains: CompositeGains, *, feedforward: LinkFeedforward = LinkFeedforward.RIGID,
                 **kwargs):
        if not isinstance(gains, CompositeGains):
            raise ControlDesignError(
                f"CompositeSPC needs CompositeGains (see CompositeGains.design), got {type(gains).__name__}"
            )
        n = robot.dof
        for name in ("kp", "kd", "lp", "ld"):
            g = np.asarray(getattr(gains, name), dtype=float)
            if g.shape != (n,) or not np.all(np.isfinite(g)):
                raise ControlDesignError(f"CompositeSPC: gain {name} must be a finite array of shape ({n},), got {g.tolist()}")
        super().__init__(robot, feedforward=feedforward, **kwargs)
        self.gains = gains

    def feedback(self, t, err) -> np.ndarray:
        g = self.gains
        m = self.model.link_mass_matrix(err.q_d)
        v_f = g.lp * err.mu + g.ld * err.mud  # (6.10)
        v_s = self._J * (g.kp * err.e_r + g.kd * err.ed_r) + (1 + g.lp) * (m @ (g.kp * err.e_r + g.kd * err.ed_r))  # (6.13)
        return (v_f + v_s) / self._r
