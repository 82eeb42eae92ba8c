"""Path dynamics: the rigid model (5.1) written along a path, (5.2)–(5.4), and its limits (5.7)/(5.8)
(docs/planning.md 1.1–1.2).

Along q = f(s), q̇ = f'ṡ, q̈ = f's̈ + f''ṡ² (5.2), the model τ = M(q)q̈ + C(q, q̇)q̇ + G(q) + r·f_m(r·q̇),
M = M_r + r²J_m, becomes for ṡ > 0 τ = m(s)s̈ + b(s)ṡ² + d(s)ṡ + e(s) (5.4), with m = M f',
b = M f'' + C(q, f') f' (C(q, q̇)q̇ is quadratic in q̇), d = r²f_v f' and e = G + r·f_c(sign(r f')) (no Coulomb
term where f'_i = 0). At ṡ = 0 the Coulomb torque is set-valued; pitom uses the one-sided value of the
direction of motion, the value the planned motion needs.

One *dynamics evaluation* (the seed's "DT", Table 5.2) computes m, b, d, e at one s: under the COMPILED
backend of the robot's compiled chain (:func:`pitom.robot.compiled_chain`) one call of
:func:`pitom.robot._kernels.path_dynamics_point` (a batch: :func:`~pitom.robot._kernels.path_dynamics_many`),
under PINOCCHIO three RNEA passes plus the drive terms — both the arithmetic of
:meth:`pitom.robot.Robot.inverse_dynamics` (tests: to 1e-12) without its per-call validation.

(5.8) at a state (s, ṡ), re-derived: with c_i = b_iṡ² + d_iṡ + e_i, |m_i s̈ + c_i| ≤ τ_max,i gives
s̈ ≤ (τ_max,i − c_i)/m_i and s̈ ≥ (−τ_max,i − c_i)/m_i for m_i > 0, the two swapped for m_i < 0 (the PDF lost
the minus sign of −τ_max in the lower bound), and no bound but |c_i| ≤ τ_max,i for m_i = 0.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import numpy as np

from ..errors import PathError, PlanningError, frozen_result
from ..robot import _kernels
from ..robot.chain import DriveTerms, compiled_chain, pinocchio_path_dynamics
from . import _core


@frozen_result("evaluate the path anew (DynamicsEvaluator, path_dynamics)")
@dataclass(frozen=True)
class PathDynamics:
    """Coefficients of (5.4) at path parameters s.

    Shapes: ``s`` () or (N,); the rest (dof,) or (N, dof). Units: q [rad], f' [rad], f'' [rad],
    m [N·m], b [N·m], d [N·m·s], e [N·m] (per unit of s, ṡ [1/s], s̈ [1/s²]); g = G(q) [N·m], the
    gravity part of e.
    """

    s: np.ndarray
    q: np.ndarray
    dq_ds: np.ndarray
    d2q_ds2: np.ndarray
    m: np.ndarray
    b: np.ndarray
    d: np.ndarray
    e: np.ndarray
    g: np.ndarray

    def torque(self, sd, sdd) -> np.ndarray:
        """τ = m s̈ + b ṡ² + d ṡ + e (5.4) [N·m] for ṡ ≥ 0; sd, sdd scalars or (N,) matching s."""
        sd = np.asarray(sd, dtype=float)
        sdd = np.asarray(sdd, dtype=float)
        if self.m.ndim == 2:
            sd = sd[..., None]
            sdd = sdd[..., None]
        return self.m * sdd + self.b * sd**2 + self.d * sd + self.e


class DynamicsEvaluator:
    """Computes :class:`PathDynamics` for one robot; owns its Pinocchio scratch data.

    ``backend``: a :class:`pitom.robot.KernelBackend` (or its value); None or AUTO follow the robot's
    choice (:attr:`pitom.robot.Robot.kernel_backend`). The backend in use and why: ``backend`` (COMPILED
    or PINOCCHIO) and ``backend_reason``, from the robot's compiled chain. A bad value, or COMPILED where
    the kernel cannot be used, raises PlanningError. Counts every evaluation point in ``count`` (one DT
    per s).
    """

    def __init__(self, robot, backend=None):
        self.robot = robot
        self._model = robot.model
        self._data = self._model.createData()
        self._terms = DriveTerms.of(robot.drive)  # r²J_m, r²f_v, r·f_c(±) of (5.1) on the link side
        self._zero = np.zeros(robot.dof)
        # the compiled path (None: Pinocchio), as the robot's compiled chain decides
        part = compiled_chain(robot).select("dynamics", backend, error=PlanningError)
        self.backend, self.backend_reason = part.backend, part.reason
        # (parent, geom, drive) of pitom.robot.ChainArrays: the arguments of the kernels, as before; None: Pinocchio
        self._kargs = None if part.arrays is None else (part.arrays.parent, part.arrays.geom, part.arrays.drive)
        self.count = 0

    def friction_parts(self, dq_ds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(d, e_coulomb) of (5.4) for tangent(s) f': d = r²f_v f', e_c = r·f_c(r f') (motion ṡ > 0)."""
        return self._terms.friction(dq_ds)

    def at(self, s, q, dq_ds, d2q_ds2) -> PathDynamics:
        """One DT per point: m, b, d, e at (q, f', f'') given as (dof,) or (N, dof)."""
        q = np.asarray(q, dtype=float)
        dq = np.asarray(dq_ds, dtype=float)
        ddq = np.asarray(d2q_ds2, dtype=float)
        single = q.ndim == 1
        kargs = self._kargs
        if single and kargs is not None and dq.ndim == 1 and ddq.ndim == 1 and q.size == dq.size == ddq.size \
                == self._zero.size:  # the planner's hot path: one compiled call
            q, dq, ddq = np.ascontiguousarray(q), np.ascontiguousarray(dq), np.ascontiguousarray(ddq)
            code, out = _kernels.path_dynamics_point(kargs[0], kargs[1], kargs[2], q, dq, ddq)
            if code:
                raise PathError(f"path returned non-finite q, f' or f'' at s = {s}")
            self.count += 1
            return PathDynamics(np.float64(s), q, dq, ddq, out[0], out[1], out[2], out[3], out[4])
        Q, DQ, DDQ = np.atleast_2d(q), np.atleast_2d(dq), np.atleast_2d(ddq)
        if not (np.isfinite(Q).all() and np.isfinite(DQ).all() and np.isfinite(DDQ).all()):
            raise PathError(f"path returned non-finite q, f' or f'' at s = {s}")
        n = Q.shape[0]
        out = np.empty((5, n, Q.shape[1]))  # per point three Pinocchio RNEA passes and the drive terms
        for k in range(n):
            out[:, k] = pinocchio_path_dynamics(self._model, self._data, self._terms, Q[k], DQ[k], DDQ[k])
        self.count += n
        if single:  # one point: the inputs and (dof,) fields, as the compiled call above
            return PathDynamics(np.float64(s), q, dq, ddq, *out[:, 0])
        return PathDynamics(np.asarray(s, dtype=float), Q, DQ, DDQ, *out)


    def many(self, Q, DQ, DDQ):
        """One DT per row of Q, DQ, DDQ (N, dof): (m, b, d, e, g), each (N, dof), of (5.4).

        The compiled chain (:func:`pitom.robot._kernels.path_dynamics_many`, one call) under the COMPILED
        backend, else three Pinocchio RNEA passes per point. Used by the
        dense guarantee of :func:`pitom.planning.plan_segment` (the planner's own DTs keep :meth:`at`)."""
        kargs = self._kargs
        if kargs is not None:
            code, out = _kernels.path_dynamics_many(kargs[0], kargs[1], kargs[2], np.ascontiguousarray(Q, float),
                                                    np.ascontiguousarray(DQ, float), np.ascontiguousarray(DDQ, float))
            if code:
                raise PathError(f"path returned non-finite q, f' or f'' at sample {code - 1} of the dense check")
            self.count += Q.shape[0]
            return out[0], out[1], out[2], out[3], out[4]
        d = self.at(np.zeros(Q.shape[0]), Q, DQ, DDQ)
        return d.m, d.b, d.d, d.e, d.g


_EVALUATORS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def evaluator_for(robot) -> DynamicsEvaluator:
    """A cached :class:`DynamicsEvaluator` of ``robot`` (its count reset to 0); one per robot object,
    so, like the Robot itself, not to be shared between threads."""
    ev = _EVALUATORS.get(robot)
    if ev is None or ev._model is not robot.model:
        ev = DynamicsEvaluator(robot)
        _EVALUATORS[robot] = ev
    ev.count = 0
    return ev


def path_dynamics(robot, path, s) -> PathDynamics:
    """m(s), b(s), d(s), e(s) of (5.4) for a path with ``evaluate(s) -> (q, f', f'')``."""
    q, dq, ddq = path.evaluate(s)
    return DynamicsEvaluator(robot).at(s, q, dq, ddq)


def velocity_limit(dq_ds, qd_max) -> np.ndarray:
    """ṡ_max = min_i |q̇_max,i| / |f'_i| (5.7) [1/s]; inf where f' = 0 for every joint.

    dq_ds (dof,) or (N, dof); returns () or (N,).
    """
    dq = np.abs(np.asarray(dq_ds, dtype=float))
    with np.errstate(divide="ignore"):
        ratio = np.where(dq > 0, np.abs(qd_max) / np.where(dq > 0, dq, 1.0), np.inf)
    return ratio.min(axis=-1)


def acceleration_bounds(dyn: PathDynamics, sd: float, tau_max: np.ndarray) -> tuple[float, float, int, int]:
    """(s̈_min, s̈_max, joint of s̈_min, joint of s̈_max) at the state (dyn.s, ṡ), (5.8) [1/s²].

    For a single-point ``dyn``; ``tau_max`` one limit per joint (dof,) or a scalar (any other shape raises
    PlanningError, as does a non-finite ṡ, m, b, d, e or a NaN limit). When some joint with m_i = 0 has |c_i| > τ_max,i the state is
    infeasible for every s̈: returns (+inf, -inf, i, i). Joints are 0-based here.

    A readable wrapper of the planner's one implementation of (5.8), :func:`pitom.planning._core.bounds`:
    called on each joint alone it gives that joint's interval; s̈_max is the smallest upper end and
    s̈_min the largest lower end (the first joint on ties), which is what ``bounds`` returns on all
    joints at once.
    """
    m, b, d, e = (np.ascontiguousarray(a, dtype=float) for a in (dyn.m, dyn.b, dyn.d, dyn.e))
    try:  # one limit per joint (a scalar: every joint's); the kernel is called on slices and does not check lengths
        tau = np.ascontiguousarray(np.broadcast_to(np.asarray(tau_max, dtype=float), m.shape))
    except ValueError:
        raise PlanningError(f"acceleration_bounds: tau_max has shape {np.shape(tau_max)}, expected a scalar or "
                            f"{m.shape} (one limit per joint)") from None
    # the kernel's comparisons skip a NaN (a NaN ṡ would give (−inf, +inf): no limit at all), so refuse it here
    if not math.isfinite(sd) or np.isnan(tau).any() or not all(np.isfinite(a).all() for a in (m, b, d, e)):
        raise PlanningError(f"acceleration_bounds: non-finite input (ṡ = {sd!r}, or NaN in tau_max or in m, b, d, e "
                            f"at s = {getattr(dyn, 's', '?')})")
    lo, hi, jlo, jhi = -np.inf, np.inf, 0, 0
    for i in range(m.size):
        one = slice(i, i + 1)
        lo_i, hi_i = _core.bounds(m[one], b[one], d[one], e[one], tau[one], float(sd))
        if lo_i == np.inf:  # m_i = 0 and |c_i| > τ_max,i: no s̈ at all
            return np.inf, -np.inf, i, i
        if hi_i < hi:
            hi, jhi = hi_i, i
        if lo_i > lo:
            lo, jlo = lo_i, i
    return float(lo), float(hi), jlo, jhi


def check_state_feasible(dyn: PathDynamics, tau_max: np.ndarray, where: str, at_rest: bool = True) -> None:
    """Raise :class:`PlanningError` if the boundary state at dyn.s is infeasible.

    At rest (ṡ = 0) the robot must hold the pose: |G_i(q)| ≤ τ_max,i for every joint (static friction,
    which could help, is not counted). In any case (5.8) must leave some s̈ at ṡ = 0, and a bounded one:
    a path so short that every m_i = (M f')_i is numerically zero (a JointLine of 1e-12 rad) is a
    degenerate, zero-length path and raises here, before any division by its vanishing terms.
    """
    if at_rest and (np.abs(dyn.g) > tau_max).any():
        j = int(np.flatnonzero(np.abs(dyn.g) > tau_max)[0])
        raise PlanningError(
            f"{where}: gravity alone exceeds the torque limit at s = {float(dyn.s):.6g}: joint {j + 1} needs "
            f"|G| = {abs(dyn.g[j]):.6g} N·m against the limit {tau_max[j]:.6g} N·m"
        )
    lo, hi = _core.bounds(np.ascontiguousarray(dyn.m, dtype=float), np.ascontiguousarray(dyn.b, dtype=float),
                          np.ascontiguousarray(dyn.d, dtype=float), np.ascontiguousarray(dyn.e, dtype=float),
                          np.ascontiguousarray(tau_max, dtype=float), 0.0)
    if lo == -np.inf or hi == np.inf:  # every |m_i| = |(M f')_i| below the resolution of (5.8): no bound on s̈
        raise PlanningError(
            f"{where}: degenerate (zero-length) path at s = {float(dyn.s):.6g}: the tangent |f'| = "
            f"{float(np.max(np.abs(dyn.dq_ds))):.3g} rad is too small for (5.8) to bound s̈ (|M f'| = "
            f"{float(np.max(np.abs(dyn.m))):.3g} N·m); drop the segment or merge it with its neighbour"
        )
    if lo > hi:
        lo, hi, jlo, jhi = acceleration_bounds(dyn, 0.0, tau_max)
        raise PlanningError(
            f"{where}: no path acceleration satisfies the torque limits at s = {float(dyn.s):.6g} even at rest "
            f"(joints {jlo + 1} and {jhi + 1} conflict; limits {tau_max} N·m)"
        )
