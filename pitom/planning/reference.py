"""Offline time-optimal reference: TOPP-RA (``toppra``) along the same path, limits and model.

The same joint-velocity limits (5.5) and joint-torque limits (5.6) as :func:`plan_segment`, as
``toppra.constraint.JointVelocityConstraint`` and ``toppra.constraint.JointTorqueConstraint`` with
``DiscretizationType.Interpolation`` on a uniform grid of ``gridpoints`` points in s (100 by
default), solved by ``toppra.algorithm.TOPPRA``.

The torque constraint's inverse-dynamics callback is the rigid model (5.1) without friction:
M(q)q̈ + C(q, q̇)q̇ + G(q) with M = M_r + r²J_m (the arithmetic of ``robot.inverse_dynamics`` minus
``drive.link_friction``; tests check the identity). TOPP-RA's second-order form a(s)s̈ + b(s)ṡ² + c(s)
has no term linear in ṡ, so friction is handled as follows:

* Coulomb friction r·f_c(sign(r f')) — in the direction of motion, possibly asymmetric — is added to
  c(s) at every grid point (exact: it does not depend on ṡ for ṡ > 0);
* viscous friction d(s)ṡ = r²f_v f' ṡ is added to c(s) as d(s)ṡ_prev(s), with ṡ_prev the profile of
  the previous pass (a fixed-point iteration, ``viscous_passes`` passes after a first one without
  it). The remaining mismatch is measured, not assumed: the result reports the torque ratio of the
  parameterization on a dense grid with the full model (5.1).

The time law between grid points is TOPP-RA's constant-acceleration parameterization
(``ParametrizeConstAccel``): ṡ² is linear in s on every grid interval.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..errors import PlanningError, frozen_result
from .dynamics import DynamicsEvaluator
from .metrics import MAX_DENSE_SAMPLES, check_count, joint_samples

MAX_GRIDPOINTS = 10_000  # TOPP-RA grid points at most (one solve is O(gridpoints); 10⁴ take seconds)
MAX_VISCOUS_PASSES = 20  # extra TOPP-RA solves of the viscous fixed point at most (2 converge it to < 1e-6)


def _toppra():
    try:
        import toppra.algorithm as algo
        import toppra.constraint as constraint
        from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate
        from toppra.interpolator import AbstractGeometricPath
    except ImportError as exc:  # pragma: no cover - toppra is a declared dependency
        raise PlanningError("pitom.planning.reference needs the 'toppra' package (pip install toppra==0.6.10)") from exc
    import logging

    logging.getLogger("toppra").setLevel(logging.ERROR)
    return algo, constraint, AbstractGeometricPath, canlinear_colloc_to_interpolate


@frozen_result("plan the segment anew (toppra_reference)")
@dataclass(frozen=True, eq=False)
class ReferencePlan:
    """A TOPP-RA time law on s ∈ [0, 1].

    gridpoints (N+1,) s; sd (N+1,) [1/s]; times (N+1,) [s] at the grid points; duration [s];
    torque_ratio: max_i |τ_i|/τ_limit,i on the dense check grid (full model (5.1)); velocity_ratio
    likewise for q̇; n_dense the check samples; passes the TOPP-RA solves done.
    """

    gridpoints: np.ndarray
    sd: np.ndarray
    times: np.ndarray
    duration: float
    torque_ratio: float
    velocity_ratio: float
    n_dense: int
    passes: int

    def at_time(self, t):
        """(s, ṡ, s̈) at time(s) t ∈ [0, duration] (constant s̈ on each grid interval)."""
        scalar = np.ndim(t) == 0
        tt = np.atleast_1d(np.asarray(t, dtype=float))
        if not np.all(np.isfinite(tt)) or tt.min() < -1e-12 or tt.max() > self.duration * (1 + 1e-12) + 1e-12:
            raise PlanningError(f"ReferencePlan.at_time: t must lie in [0, {self.duration:.9g}] s")
        tt = np.clip(tt, 0.0, self.duration)
        k = np.clip(np.searchsorted(self.times, tt, side="right") - 1, 0, self.gridpoints.size - 2)
        ds = np.diff(self.gridpoints)
        x = self.sd**2
        a = (x[1:] - x[:-1]) / (2 * ds)
        tau = tt - self.times[k]
        sd = np.maximum(self.sd[k] + a[k] * tau, 0.0)  # ṡ ≥ 0 by construction; this removes −1e-16 rounding
        s = self.gridpoints[k] + self.sd[k] * tau + 0.5 * a[k] * tau**2
        s = np.minimum(s, self.gridpoints[k + 1])
        sdd = a[k]
        if scalar:
            return float(s[0]), float(sd[0]), float(sdd[0])
        return s, sd, sdd


def _toppra_path(path, base):
    """The pitom path contract as a toppra geometric path (subclass of ``base``; one evaluate per grid, cached)."""

    class P(base):
        _key = _val = None
        dof = property(lambda self: path.dof)
        path_interval = property(lambda self: np.array([0.0, 1.0]))

        def __call__(self, ss, order=0):
            arr = np.asarray(ss, dtype=float)
            key = arr.tobytes() + bytes([arr.ndim])
            if key != self._key:
                self._val, self._key = path.evaluate(arr), key
            return np.asarray(self._val[order])

    return P()


def _rigid_no_friction(ev: DynamicsEvaluator):
    import pinocchio as pin

    model, data, jr = ev._model, ev._data, ev._terms.reflected_inertia

    def inv_dyn(q, qd, qdd):
        # (5.1) without friction: rnea gives M_r q̈ + C q̇ + G; add r²J_m q̈
        return pin.rnea(model, data, q, qd, qdd) + jr * qdd

    return inv_dyn


def toppra_reference(
    robot,
    path,
    sd0: float = 0.0,
    sdf: float = 0.0,
    *,
    torque_scale: float = 1.0,
    gridpoints: int = 100,
    viscous_passes: int = 2,
    n_dense: int = 2001,
) -> ReferencePlan:
    """Time-optimal parameterization of ``path`` by TOPP-RA under q̇ ≤ qd_max and |τ| ≤ torque_scale·tau_max.

    ``gridpoints`` uniform points on [0, 1] (an integer in [3, 10⁴]); ``viscous_passes`` extra solves for
    the viscous fixed point (an integer in [0, 20]; 0: viscous friction ignored in the constraint, still
    measured); ``n_dense`` time samples of the dense check (0: no check, ratios nan — for timing — or an
    integer in [2, 10⁶]). Counts outside these bounds (or not integers: 3.7 is not truncated) raise
    PlanningError naming the argument before any work. Raises PlanningError if TOPP-RA finds the problem
    infeasible.
    """
    n = check_count("gridpoints", gridpoints, 3, MAX_GRIDPOINTS)
    n_dense = check_count("n_dense", n_dense, 2, MAX_DENSE_SAMPLES, zero=True)
    viscous_passes = check_count("viscous_passes", viscous_passes, 0, MAX_VISCOUS_PASSES)
    algo, constraint, Base, colloc_to_interp = _toppra()

    if not (0 < torque_scale <= 1):
        raise PlanningError(f"torque_scale must be in (0, 1], got {torque_scale}")
    for name, v in (("sd0", sd0), ("sdf", sdf)):
        if not (np.isfinite(v) and v >= 0):
            raise PlanningError(f"{name} must be finite and >= 0, got {v}")
    tau = torque_scale * np.asarray(robot.limits.tau_max, dtype=float)
    qd = np.asarray(robot.limits.qd_max, dtype=float)
    grid = np.linspace(0.0, 1.0, n)
    tpath = _toppra_path(path, Base)
    ev = DynamicsEvaluator(robot)
    q, dq, ddq = path.evaluate(grid)
    d_visc, coul = ev.friction_parts(np.asarray(dq))
    inv_dyn = _rigid_no_friction(ev)

    class TorqueWithFriction(constraint.JointTorqueConstraint):
        """JointTorqueConstraint plus friction added to c(s) at the grid points (see module docstring)."""

        extra_c = np.zeros_like(d_visc)

        def compute_constraint_params(self, path_, gridpoints_):
            self.set_discretization_type(constraint.DiscretizationType.Collocation)
            a, b, c, F, g, _, _ = super().compute_constraint_params(path_, gridpoints_)
            self.set_discretization_type(constraint.DiscretizationType.Interpolation)
            c = c + self.extra_c
            return colloc_to_interp(a, b, c, F, g, None, None, gridpoints_, identical=True)

    vel = constraint.JointVelocityConstraint(qd)
    tq = TorqueWithFriction(inv_dyn, np.stack([-tau, tau], axis=1), np.zeros(robot.dof),
                            discretization_scheme=constraint.DiscretizationType.Interpolation)
    sd_prev = np.zeros(n)
    passes = 0
    sd = None
    for k in range(1 + int(viscous_passes)):
        tq.extra_c = coul + d_visc * sd_prev[:, None]
        inst = algo.TOPPRA([vel, tq], tpath, gridpoints=grid, parametrizer="ParametrizeConstAccel")
        inst.compute_parameterization(float(sd0), float(sdf))
        passes += 1
        data = inst.problem_data
        if data.return_code != algo.ParameterizationReturnCode.Ok or data.sd_vec is None:
            raise PlanningError(f"TOPP-RA found no parameterization (pass {k + 1}): {data.return_code}")
        sd = np.asarray(data.sd_vec, dtype=float)
        sd_prev = sd
    ds = np.diff(grid)
    denom = sd[:-1] + sd[1:]
    if np.any(denom <= 0):
        raise PlanningError("TOPP-RA returned a zero-speed interval")
    times = np.concatenate([[0.0], np.cumsum(2 * ds / denom)])
    plan = ReferencePlan(grid, sd, times, float(times[-1]), np.nan, np.nan, int(n_dense), passes)
    if int(n_dense) == 0:  # timing runs: no dense check
        return plan
    js = joint_samples(robot, path, plan, np.linspace(0.0, plan.duration, int(n_dense)))
    return replace(plan, torque_ratio=float(np.max(np.abs(js.tau) / tau)),
                   velocity_ratio=float(np.max(np.abs(js.qd) / qd)))
