"""Decentralized full-state feedback (4.39)–(4.43) (Miyazaki et al., 2003/2004) on top of the
elastic feedforward (4.27).

    u = u_ff + u_fb,m + u_fb,r                                     (4.39)
    u_fb,m = K_v ė_m + K_i e_m                                     motor PD with the inner-loop integral
    u_fb,r = K_s e_s + K_r ė_r,  e_s = r⁻¹e_m − e_r                (4.40)

(the inner velocity PI's integral of ė_m is e_m, which is why (4.41) has no separate outer gain).
Per joint, with J = r²J_m, J_r = M_r,jj, K̂_v = r²K_v, K̂_i = r²K_i, K̂_s = rK_s, K̂_r = rK_r and
the error model (6.1), J_r ë_r = k(ē_m − e_r), J ë̄_m = −k(ē_m − e_r) − K̂_v ė̄_m − K̂_i ē_m −
K̂_s(ē_m − e_r) − K̂_r ė_r (ē_m = e_m/r), eliminating ē_m = (J_r s² + k)e_r/k gives

    J J_r s⁴ + K̂_v J_r s³ + [J_r(K̂_i + K̂_s) + k(J + J_r)] s² + k(K̂_v + K̂_r) s + k K̂_i = 0   (4.42)

— as printed except the constant term, where the extraction lost the factor k (dimensions: every
term is N·m·kg·m²/s⁴ only with k K̂_i). Placing the four roots at s⁴ + a_3 s³ + a_2 s² + a_1 s + a_0:

    K̂_v = a_3 J,  K̂_i = a_0 J J_r / k,  K̂_s = a_2 J − k(J + J_r)/J_r − K̂_i,  K̂_r = a_1 J J_r / k − K̂_v.

Decentralized: exact for one joint; the inertia coupling of M_r shifts the poles of a multi-joint
arm (the feedforward is assumed to cancel it, Section 4.2.2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ControlDesignError
from ._checks import configuration, finite_gains, hurwitz_quartic, real_number
from .linkstate import LinkStateController


@dataclass(frozen=True)
class FullStateGains:
    """Motor-side gains, (dof,) each: K_v [N·m·s/rad], K_i [N·m/rad] (motor PD), K_s [N·m/rad]
    (deflection), K_r [N·m·s/rad] (link velocity)."""

    kv: np.ndarray
    ki: np.ndarray
    ks: np.ndarray
    kr: np.ndarray

    @staticmethod
    def by_polynomial(robot, q, coefficients) -> "FullStateGains":
        """Gains placing the roots of (4.42) of every joint at the monic quartic ``coefficients``
        [1, a_3, a_2, a_1, a_0] (one row for all joints, or shape (dof, 5)); J_r = M_r,jj(q).

        The target must be real and Hurwitz (Routh–Hurwitz, :mod:`pitom.control._checks`): a
        polynomial with a root in the closed right half plane, complex coefficients (poles without
        their conjugates), the wrong number of coefficients or a non-finite one is a
        ControlDesignError naming it."""
        where = "FullStateGains.by_polynomial"
        n = robot.dof
        c = hurwitz_quartic(where, "coefficients", coefficients, rows=n)
        q = configuration(where, robot, q)
        d = robot.drive
        r, k, J = d.gear_ratio, d.stiffness, d.reflected_inertia
        jr = np.diag(robot.link_mass_matrix(q))
        a3, a2, a1, a0 = c[:, 1], c[:, 2], c[:, 3], c[:, 4]
        kv_h = a3 * J
        ki_h = a0 * J * jr / k
        ks_h = a2 * J - k * (J + jr) / jr - ki_h
        kr_h = a1 * J * jr / k - kv_h
        g = FullStateGains(kv=kv_h / r**2, ki=ki_h / r**2, ks=ks_h / r, kr=kr_h / r)
        finite_gains(where, f"coefficients {c[0].tolist()} overflow", kv=g.kv, ki=g.ki, ks=g.ks, kr=g.kr)
        return g

    @staticmethod
    def by_bandwidth(robot, q, bandwidth: float, zeta: float = 0.7, a: float = 2.5) -> "FullStateGains":
        """Roots of (s² + 2ζω s + ω²)(s² + 2ζaω s + a²ω²), ω = 2π·bandwidth [Hz] (as the f-SPC's (6.71)).
        bandwidth finite > 0, 0 < ζ ≤ 1, a finite > 0 (ControlDesignError naming the argument)."""
        where = "FullStateGains.by_bandwidth"
        bandwidth = real_number(where, "bandwidth [Hz]", bandwidth)
        zeta = real_number(where, "zeta", zeta, maximum=1.0)
        a = real_number(where, "a", a)
        w = 2 * np.pi * bandwidth
        return FullStateGains.by_polynomial(
            robot, q, np.polymul([1, 2 * zeta * w, w * w], [1, 2 * zeta * a * w, (a * w) * (a * w)])
        )

    def characteristic(self, robot, q) -> np.ndarray:
        """(4.42) of every joint, monic, shape (dof, 5)."""
        d = robot.drive
        r, k, J = d.gear_ratio, d.stiffness, d.reflected_inertia
        jr = np.diag(robot.link_mass_matrix(q))
        kv, ki, ks, kr = r**2 * self.kv, r**2 * self.ki, r * self.ks, r * self.kr
        c = np.stack([J * jr, kv * jr, jr * (ki + ks) + k * (J + jr), k * (kv + kr), k * ki], axis=1)
        return c / c[:, :1]


class FullStateFeedback(LinkStateController):
    """(4.39): elastic feedforward + motor PD + link-state feedback (4.40)."""

    def __init__(self, robot, gains: FullStateGains, **kwargs):
        if not isinstance(gains, FullStateGains):
            raise ControlDesignError(
                f"FullStateFeedback needs FullStateGains (see FullStateGains.by_bandwidth), got {type(gains).__name__}"
            )
        super().__init__(robot, **kwargs)
        n = robot.dof
        for name in ("kv", "ki", "ks", "kr"):
            g = np.asarray(getattr(gains, name), dtype=float)
            if g.shape != (n,) or np.any(~np.isfinite(g)):
                raise ControlDesignError(f"full-state gain {name} must be a finite array of shape ({n},)")
        self.gains = gains

    def feedback(self, t, err) -> np.ndarray:
        g = self.gains
        e_s = err.e_m / self._r - err.e_r
        return g.kv * err.ed_m + g.ki * err.e_m + g.ks * e_s + g.kr * err.ed_r  # (4.39)/(4.40)
