"""The elastic-joint plant (3.1) and its fixed-step integrator.

State ``x = [q_r, q̇_r, q_m, q̇_m]`` of shape (4·dof,): link position and velocity [rad, rad/s] and
motor position and velocity on the motor side [rad, rad/s] (q_r ≈ q_m / r). Input u: motor torque
[N·m], shape (dof,).

(3.1a)  M_r(q_r) q̈_r + C_r(q_r, q̇_r) + G(q_r) + τ_s = 0
(3.1b)  J_m q̈_m + f_m(q̇_m) − r⁻¹ τ_s = u
with the transmission torque τ_s = K (q_r − q_m / r) + D (q̇_r − q̇_m / r) (D: optional joint damping,
zero in the thesis). q̈_r comes from the articulated-body algorithm on the link-only Pinocchio model
(no r²J_m: the motor inertia sits on the motor side of the spring).

Motor friction f_m (:class:`pitom.control.friction.FrictionModel`): KARNOPP (default) or the plain
SIGN law of (3.1), or OFF. Under KARNOPP every RK4 (sub)step of size h is one discrete stick–slip
decision per motor, made at the step's start state and held through the four stages:

- |q̇_m| ≤ Δv = h·max(f_c⁺, −f_c⁻)/J_m (Karnopp's band, tied to the step) and f_c⁻ ≤ T ≤ f_c⁺ for
  the net torque T = u + r⁻¹τ_s: the motor is *stuck* for the step, q̇_m is set to 0 and
  q̇_m = q̈_m = 0 (friction balances T);
- in the band with T beyond the static limit, at rest or moving the way T pushes: it *breaks away*
  with the Coulomb torque f_c⁺ (T > f_c⁺) or f_c⁻ (T < f_c⁻) held for the step, its speed kept (so a
  motor under f_c < |T| < 2 f_c accelerates out of the band instead of restarting from 0);
- otherwise it slips with the Coulomb torque of its direction held for the step, plus f_v q̇_m;
- a slipping motor whose speed ends the step with the opposite sign came to rest inside it: the
  step is cut at that time (linear interpolation of its speed), the motor's speed set to 0 there,
  the modes decided again (that motor at rest: stuck, or breakaway by its net torque) and the rest
  of the step integrated the same way (a motor decided at rest that still ends reversed, i.e. its
  net torque reversed within the step, is stopped at q̇_m = 0).

Friction then never does positive work (it balances the net torque of a motor that does not move,
opposes the motion of one that does, and the only state change it makes, q̇_m → 0, removes motor
kinetic energy), and the result of a step is a piecewise smooth function of its start state whose
switching surfaces (|q̇_m| = Δv, T = f_c±) a trajectory crosses transversally — rather than the
SIGN law's chattering around q̇_m = 0, whose sign every step is decided by the last bits of the state
(docs/simulation.md, "Motor friction").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..control.friction import FrictionModel, motor_friction
from ..errors import PitomError, SimulationError
from ..robot.chain import KernelBackend, compiled_chain
from . import _compiled


#: How (3.1) is evaluated — the robot's :class:`pitom.robot.KernelBackend` (one enum for path, planning
#: and sim): PINOCCHIO calls ``pin.aba`` from numpy code (any joint type); COMPILED runs the numba kernel
#: of :mod:`pitom.sim._compiled` on the model arrays of the robot's compiled chain (revolute-z joints, no
#: armature, i.e. every DH robot; checked against Pinocchio once per robot by
#: :func:`pitom.robot.compiled_chain`, the ABA itself in the tests); AUTO follows the robot's
#: ``kernel_backend``, which by default picks COMPILED where the chain's dynamics are compiled.
PlantBackend = KernelBackend


@dataclass(frozen=True)
class PlantOptions:
    """``friction``: the :class:`FrictionModel` of the motor friction f_m; ``substeps``: RK4 steps per
    call of :meth:`ElasticPlant.step`; ``backend``: the :class:`PlantBackend` in use."""

    friction: FrictionModel = FrictionModel.KARNOPP
    substeps: int = 1
    backend: PlantBackend = PlantBackend.PINOCCHIO


def _kind_name(arr: np.ndarray) -> str:
    """What a non-real input holds, for a message: 'str 'abc'', 'complex128 array', ..."""
    if arr.ndim == 0:
        v = arr.item()
        return f"{type(v).__name__} {v!r}"
    return f"a {arr.dtype} array of shape {arr.shape}"


class ElasticPlant:
    """Flexible-joint robot (3.1) integrated with classical RK4.

    ``friction``: a :class:`FrictionModel` (or its value); True is KARNOPP (the default), False OFF.
    """

    def __init__(self, robot, *, friction=FrictionModel.KARNOPP, substeps: int = 1, backend=PlantBackend.AUTO):
        try:
            friction = FrictionModel.resolve(friction, "ElasticPlant friction")
        except PitomError as e:
            raise SimulationError(str(e)) from None
        if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 1:
            raise SimulationError(f"substeps must be a positive integer, got {substeps!r}")
        backend = PlantBackend.resolve(backend, f"{robot.name}: ElasticPlant backend", SimulationError)
        part = compiled_chain(robot).select("dynamics", backend, error=SimulationError)
        backend = part.backend
        self.backend_reason = part.reason  # why this backend (the robot's compiled chain)
        self.robot = robot
        self.options = PlantOptions(friction=friction, substeps=int(substeps), backend=backend)
        self.dof = n = robot.dof
        self.state_size = 4 * n  # the simulator's state length (a plant variant may carry more)
        d = robot.drive
        self._r = d.gear_ratio
        self._rinv = 1.0 / d.gear_ratio
        self._k = d.stiffness
        self._d = d.damping
        self._has_damping = bool(np.any(d.damping > 0))
        self._model = robot.model
        self._data = robot.model.createData()
        self._slices = (slice(0, n), slice(n, 2 * n), slice(2 * n, 3 * n), slice(3 * n, 4 * n))
        self._aba = pin.aba
        self._drv = _compiled.drive_array(d)
        self._code = friction.code
        self._mode = np.full(n, _compiled.FREE)
        self._forced = np.zeros(n, dtype=bool)
        if backend is PlantBackend.COMPILED:
            self._kernel_data = _compiled.plant_data(part.arrays.parent, part.arrays.geom, _compiled.drive_array(d),
                                                     friction.code)
            self._work = np.zeros(_compiled.workspace_size(n))

    # ------------------------------------------------------------------ state helpers
    def state(self, q_r, qd_r=None, q_m=None, qd_m=None) -> np.ndarray:
        """Assemble x; by default at rest with the spring relaxed at q_m = r q_r."""
        n = self.dof
        q_r = self._vector(q_r, n, "q_r")
        qd_r = np.zeros(n) if qd_r is None else self._vector(qd_r, n, "qd_r")
        q_m = self._r * q_r if q_m is None else self._vector(q_m, n, "q_m")
        qd_m = self._r * qd_r if qd_m is None else self._vector(qd_m, n, "qd_m")
        return np.concatenate([q_r, qd_r, q_m, qd_m])

    def _vector(self, a, size: int, what: str) -> np.ndarray:
        """a as a float array of shape (size,), or SimulationError naming it (no broadcasting, no reshaping, no
        cast of a string, complex or boolean value: np.asarray(dtype=float) raised an untyped ValueError on "abc"
        and dropped an imaginary part with only a ComplexWarning; user trial 3, F12)."""
        arr = np.asarray(a)
        if arr.dtype.kind not in "iuf":
            raise SimulationError(f"{self.robot.name}: {what} must be real numbers, got {_kind_name(arr)}")
        arr = arr.astype(float, copy=False)
        if arr.shape != (size,):
            raise SimulationError(f"{self.robot.name}: {what} must have shape ({size},), got {arr.shape}")
        return arr

    def static_equilibrium(self, q_r) -> tuple[np.ndarray, np.ndarray]:
        """(x, u) holding the links still at q_r against gravity: the spring carries G(q_r),
        q_m = r (q_r + K⁻¹ G(q_r)), u = r⁻¹ G(q_r) (+ nothing from friction at rest)."""
        q_r = np.asarray(q_r, dtype=float)
        g = self.robot.gravity(q_r)
        q_m = self._r * (q_r + g / self._k)
        return self.state(q_r, q_m=q_m), g * self._rinv

    def rest_state_for_motor(self, q_m, *, tol: float = 1e-12, max_iter: int = 100) -> np.ndarray:
        """The rest state with the motors held at q_m [rad, motor side]: the links hang in the springs,
        K(q_r − q_m/r) + G(q_r) = 0, solved by the fixed point q_r ← q_m/r − K⁻¹G(q_r) (a
        contraction while the gravity stiffness is below the joint stiffness)."""
        q_m = np.asarray(q_m, dtype=float)
        q_r = q_m * self._rinv
        for _ in range(max_iter):
            nxt = q_m * self._rinv - self.robot.gravity(q_r) / self._k
            if np.max(np.abs(nxt - q_r)) < tol:
                return self.state(nxt, q_m=q_m)
            q_r = nxt
        raise SimulationError(
            f"{self.robot.name}: no rest state for q_m = {q_m}: gravity stiffness too large for the joint springs"
        )

    def split(self, x):
        s = self._slices
        return x[s[0]], x[s[1]], x[s[2]], x[s[3]]

    def spring_torque(self, x) -> np.ndarray:
        """τ_s = K(q_r − q_m/r) + D(q̇_r − q̇_m/r) [N·m], the torque the transmission exerts."""
        q_r, qd_r, q_m, qd_m = self.split(x)
        tau = self._k * (q_r - q_m * self._rinv)
        if self._has_damping:
            tau = tau + self._d * (qd_r - qd_m * self._rinv)
        return tau

    def motor_friction(self, qd_m, net=None) -> np.ndarray:
        """f_m [N·m] of the plant's law in continuous time at motor speed q̇_m [rad/s]: SIGN's
        f_v q̇_m + f_c sign(q̇_m); under KARNOPP a motor at exactly q̇_m = 0 gets clip(T, f_c⁻, f_c⁺)
        of its net torque ``net`` = T = u + r⁻¹τ_s [N·m] (needed then); zero with friction OFF."""
        model = self.options.friction
        qd_m = np.asarray(qd_m, dtype=float)
        if model is FrictionModel.KARNOPP and net is None:
            if np.any(qd_m == 0):
                raise SimulationError("motor_friction: KARNOPP at q̇_m = 0 needs the net torque (net=)")
            net = np.zeros_like(qd_m)
        return motor_friction(self.robot.drive, model, qd_m, net, 0.0)

    # ------------------------------------------------------------------ dynamics
    def derivatives(self, x, u) -> np.ndarray:
        """ẋ of (3.1a)/(3.1b) for state x (4·dof,) and motor torque u (dof,), real and finite (else
        SimulationError naming x or u: a NaN gave a NaN ẋ without a word). The Simulator does not call this (it
        steps through :meth:`step_checked`), so the check costs nothing in a run."""
        x, u = self._vector(x, 4 * self.dof, "state x"), self._vector(u, self.dof, "motor torque u")
        self._finite(x, u)
        if self.options.backend is PlantBackend.COMPILED:
            return _compiled.derivatives(self._kernel_data, x, u, self._work)
        return self._derivatives_numpy(x, u)

    def _finite(self, x, u) -> None:
        """SimulationError naming x or u and the index of its first non-finite entry (derivatives' inputs)."""
        for what, arr in (("state x", x), ("motor torque u", u)):
            if not np.isfinite(arr).all():
                bad = int(np.flatnonzero(~np.isfinite(arr))[0])
                raise SimulationError(f"{self.robot.name}: {what} must be finite, got {arr[bad]} at index {bad}")

    def _derivatives_numpy(self, x, u, mode=None) -> np.ndarray:
        """ẋ with the Pinocchio ABA; ``mode`` the motors' held stick–slip modes (KARNOPP), by default
        the continuous-time law at x (band 0, as :func:`pitom.sim._compiled.derivatives`)."""
        n = self.dof
        if mode is None:
            mode = self._mode
            if self._code == _compiled.KARNOPP:
                x = x.copy()
                _compiled.decide_modes(self._drv, x, u, 0.0, np.zeros(n, dtype=bool), mode)
        out = np.empty(4 * n)
        tau = np.empty(n)
        _compiled.motor_into(self._drv, self._code, mode, x, u, tau, out)  # the motor half of (3.1b), shared
        out[n : 2 * n] = self._aba(self._model, self._data, x[:n], x[n : 2 * n], tau)
        return out

    def step(self, x, u, dt: float) -> np.ndarray:
        """Advance x by dt [s] under constant (zero-order-held) u with ``substeps`` RK4 steps (under
        KARNOPP each with its stick–slip decision, module docstring)."""
        n, size = self.dof, self.state_size
        if type(x) is not np.ndarray or x.dtype != np.float64 or x.shape != (size,):
            x = np.ascontiguousarray(self._vector(x, size, "state x"))
        if type(u) is not np.ndarray or u.dtype != np.float64 or u.shape != (n,):
            u = np.ascontiguousarray(self._vector(u, n, "motor torque u"))
        if not (dt > 0 and math.isfinite(dt)):
            raise SimulationError(f"step: dt must be a positive finite time [s], got {dt}")
        if self.options.backend is PlantBackend.COMPILED:
            return _compiled.rk4(self._kernel_data, x, u, dt, self.options.substeps, self._work)
        h = dt / self.options.substeps
        f = self._derivatives_numpy
        mode, forced = np.full(n, _compiled.FREE), self._forced

        def interval(x, length):  # one RK4 step under the held modes
            k1 = f(x, u, mode)
            k2 = f(x + (0.5 * length) * k1, u, mode)
            k3 = f(x + (0.5 * length) * k2, u, mode)
            k4 = f(x + length * k3, u, mode)
            return x + (length / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)

        with np.errstate(all="ignore"):  # a diverging state is caught by the caller's checks
            for _ in range(self.options.substeps):
                if self._code != _compiled.KARNOPP:
                    x = interval(x, h)
                    continue
                forced[:] = False
                left, xs = h, x.copy()
                for _cut in range(n + 1):  # the stick–slip substep of pitom.sim._compiled.rk4
                    self._decide_modes(xs, u, h, forced, mode)
                    y = interval(xs, left)
                    tc, jc = _compiled.first_crossing(self._drv, mode, forced, xs, y, left)
                    if jc < 0:
                        break
                    y = interval(xs, tc)
                    y[3 * n + jc] = 0.0
                    forced[jc] = True
                    xs, left = y, left - tc
                x = y
        return x

    def _decide_modes(self, x, u, h: float, forced, mode) -> None:
        """Karnopp's stick–slip decision of every motor for a step h from x (in place, as
        :func:`pitom.sim._compiled.decide_modes`)."""
        _compiled.decide_modes(self._drv, x, u, h, forced, mode)

    def step_checked(self, x, u, dt: float, qd_runaway: np.ndarray) -> tuple[np.ndarray, int, int]:
        """:meth:`step`, then (x_new, code, joint): code 0 ok, 1 non-finite state, 2 a motor speed
        beyond ``qd_runaway`` [rad/s]; joint 0-based or -1."""
        if self.options.backend is PlantBackend.COMPILED:
            return _compiled.rk4_checked(self._kernel_data, x, u, dt, self.options.substeps, self._work, qd_runaway)
        xn = self.step(x, u, dt)
        code, j = _compiled.state_check(xn, self.dof, qd_runaway)
        return xn, code, j

    # ------------------------------------------------------------------ energy
    def energy(self, x) -> float:
        """Total mechanical energy [J]: link and motor kinetic, spring, link gravity potential."""
        q_r, qd_r, q_m, qd_m = self.split(self._vector(x, 4 * self.dof, "state x"))
        m_r = self.robot.link_mass_matrix(q_r)
        defl = q_r - q_m * self._rinv
        return float(
            0.5 * qd_r @ m_r @ qd_r
            + 0.5 * np.sum(self.robot.drive.motor_inertia * qd_m**2)
            + 0.5 * np.sum(self._k * defl**2)
            + self.robot.potential_energy(q_r)
        )
