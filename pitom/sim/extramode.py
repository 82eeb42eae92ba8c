"""A plant variant with one unmodeled, lightly damped high-frequency mode per joint (issue 14, item 3d).

The thesis (Section 6.5) blames the instability of Controllers 1 and 2 on "unmodeled high-frequency
dynamics" acting on their larger K_p, K_d. The model (3.1) has one elasticity per joint; this
variant splits it into two springs in series with the gearbox output inertia between them — a
second elasticity between motor and link (assumption: an idealised harmonic-drive chain, wave
generator/flexspline compliance and output bearing/link-flange compliance; the split K_1 = K_2 = 2K
keeps the static stiffness K of (3.1), so the controllers' model is right at low frequency):

    J_m q̈_m + f_m(q̇_m) − r⁻¹τ_1 = u,              τ_1 = K_1(q_g − q_m/r)                (3.1b)
    J_g q̈_g + τ_1 − τ_2 = 0,                         τ_2 = K_2(q_r − q_g) + D_2(q̇_r − q̇_g)
    M_r(q_r) q̈_r + C_r + G(q_r) + τ_2 = 0                                                  (3.1a)

with 1/K_1 + 1/K_2 = 1/K. With motor and link held, the output inertia rings at
ω_g = √((K_1 + K_2)/J_g); J_g is chosen per joint so that ω_g = ρ·√(K/M_r,jj(q_at)), ρ times the
joint's own locked-motor frequency at the pose q_at: J_g = 4 M_r,jj/ρ². D_2 = 2ζ_g ω_g J_g gives
that ring the damping ratio ζ_g (lightly damped: 0.02 by default).

State x = [q_r, q̇_r, q_m, q̇_m, q_g, q̇_g] (6·dof): the first four parts as in :class:`ElasticPlant`
(the sensors, the log and the controllers read them unchanged), q_g, q̇_g the output inertia's
position and speed [rad, rad/s, link side]. The motor friction is the plant's law
(:class:`~pitom.control.friction.FrictionModel`, Karnopp by default) with the motor's net torque
u + r⁻¹τ_1; integration is the same fixed-step RK4 with the same stick–slip substeps as
:class:`ElasticPlant` (Pinocchio's ABA for the links).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import SimulationError
from . import _compiled
from .plant import ElasticPlant, PlantBackend


@dataclass(frozen=True)
class ExtraMode:
    """The extra mode's design: ``ratio`` ρ = ω_g / (joint's locked-motor frequency) [-] and its
    damping ratio ``damping`` ζ_g [-] (module docstring)."""

    ratio: float = 5.0
    damping: float = 0.02

    def __post_init__(self):
        if not (isinstance(self.ratio, (int, float)) and math.isfinite(self.ratio) and self.ratio > 1):
            raise SimulationError(f"ExtraMode ratio must be a finite number > 1, got {self.ratio!r}")
        if not (isinstance(self.damping, (int, float)) and math.isfinite(self.damping) and 0 <= self.damping < 1):
            raise SimulationError(f"ExtraMode damping must be in [0, 1), got {self.damping!r}")


class ExtraModePlant(ElasticPlant):
    """(3.1) with a second elasticity and the gearbox output inertia per joint (module docstring).

    ``mode``: the :class:`ExtraMode`; ``at``: the pose q [rad] whose M_r,jj sizes J_g (default
    the zero pose). Other keywords as :class:`ElasticPlant` (the backend is Pinocchio's)."""

    def __init__(self, robot, mode: ExtraMode = ExtraMode(), *, at=None, friction=True, substeps: int = 1):
        if not isinstance(mode, ExtraMode):
            raise SimulationError(f"ExtraModePlant needs an ExtraMode, got {mode!r}")
        if np.any(robot.drive.damping > 0):
            raise SimulationError(f"{robot.name}: ExtraModePlant splits an undamped joint spring (drive damping > 0)")
        super().__init__(robot, friction=friction, substeps=substeps, backend=PlantBackend.PINOCCHIO)
        n = self.dof
        self.state_size = 6 * n
        self.mode = mode
        q_at = np.zeros(n) if at is None else self._vector(at, n, "at")
        k = robot.drive.stiffness
        self.k1 = self.k2 = 2.0 * k  # 1/K_1 + 1/K_2 = 1/K
        self.j_g = 4.0 * np.diag(robot.link_mass_matrix(q_at)) / mode.ratio**2
        self.omega_g = np.sqrt((self.k1 + self.k2) / self.j_g)
        self.d2 = 2.0 * mode.damping * self.omega_g * self.j_g
        # the motor side of (3.1b) sees the first spring: the shared kernels run on [q_g, q̇_g, q_m, q̇_m]
        self._drv = _compiled.drive_array(replace(robot.drive, stiffness=self.k1))

    def _motor_view(self, x) -> np.ndarray:
        n = self.dof
        return np.concatenate([x[4 * n :], x[2 * n : 4 * n]])

    def state(self, q_r, qd_r=None, q_m=None, qd_m=None, q_g=None, qd_g=None) -> np.ndarray:
        """Assemble x; by default at rest, springs relaxed (q_g = q_r, q_m = r q_r)."""
        base = super().state(q_r, qd_r, q_m, qd_m)
        n = self.dof
        q_g = base[:n] if q_g is None else self._vector(q_g, n, "q_g")
        qd_g = base[n : 2 * n] if qd_g is None else self._vector(qd_g, n, "qd_g")
        return np.concatenate([base, q_g, qd_g])

    def static_equilibrium(self, q_r) -> tuple[np.ndarray, np.ndarray]:
        """(x, u) holding the links at q_r: τ_2 = τ_1 = −G, q_g = q_r + G/K_2, q_m = r(q_g + G/K_1)
        (= r(q_r + G/K), the motor position of (3.1)), u = r⁻¹G."""
        q_r = np.asarray(q_r, dtype=float)
        g = self.robot.gravity(q_r)
        q_g = q_r + g / self.k2
        return self.state(q_r, q_m=self._r * (q_g + g / self.k1), q_g=q_g), g * self._rinv

    def rest_state_for_motor(self, q_m, **kw) -> np.ndarray:
        raise SimulationError("ExtraModePlant: rest_state_for_motor is not provided; use static_equilibrium")

    def spring_torque(self, x) -> np.ndarray:
        """τ_2 [N·m], the torque the transmission exerts on the link."""
        return self._tau2(self._vector(x, self.state_size, "state x"))

    def _tau2(self, x) -> np.ndarray:
        """τ_2 = K_2(q_r − q_g) + D_2(q̇_r − q̇_g) of a checked state x."""
        n = self.dof
        return self.k2 * (x[:n] - x[4 * n : 5 * n]) + self.d2 * (x[n : 2 * n] - x[5 * n :])

    def derivatives(self, x, u) -> np.ndarray:
        x, u = self._vector(x, self.state_size, "state x"), self._vector(u, self.dof, "motor torque u")
        self._finite(x, u)  # (a NaN gave a NaN ẋ without a word, as ElasticPlant's did)
        return self._derivatives_numpy(x, u)

    def _decide_modes(self, x, u, h: float, forced, mode) -> None:
        v = self._motor_view(x)
        _compiled.decide_modes(self._drv, v, u, h, forced, mode)
        x[3 * self.dof : 4 * self.dof] = v[3 * self.dof :]  # a stuck motor's speed set to 0

    def _derivatives_numpy(self, x, u, mode=None) -> np.ndarray:
        n = self.dof
        if mode is None:
            mode = self._mode
            if self._code == _compiled.KARNOPP:
                x = x.copy()
                self._decide_modes(x, u, 0.0, np.zeros(n, dtype=bool), mode)
        v = self._motor_view(x)
        dv = np.empty(4 * n)
        minus_tau1 = np.empty(n)
        _compiled.motor_into(self._drv, self._code, mode, v, u, minus_tau1, dv)  # motor half, spring 1
        tau2 = self._tau2(x)
        out = np.empty(6 * n)
        out[:n] = x[n : 2 * n]
        out[n : 2 * n] = self._aba(self._model, self._data, x[:n], x[n : 2 * n], -tau2)
        out[2 * n : 4 * n] = dv[2 * n :]
        out[4 * n : 5 * n] = x[5 * n :]
        out[5 * n :] = (minus_tau1 + tau2) / self.j_g
        return out

    def energy(self, x) -> float:
        """Total mechanical energy [J]: link, output-inertia and motor kinetic, both springs, gravity."""
        n = self.dof
        x = self._vector(x, self.state_size, "state x")
        q_r, qd_r, q_m, qd_m, q_g, qd_g = (x[i * n : (i + 1) * n] for i in range(6))
        return float(
            0.5 * qd_r @ self.robot.link_mass_matrix(q_r) @ qd_r
            + 0.5 * np.sum(self.robot.drive.motor_inertia * qd_m**2) + 0.5 * np.sum(self.j_g * qd_g**2)
            + 0.5 * np.sum(self.k1 * (q_g - q_m * self._rinv) ** 2) + 0.5 * np.sum(self.k2 * (q_r - q_g) ** 2)
            + self.robot.potential_energy(q_r)
        )
