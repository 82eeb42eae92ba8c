"""Joint-space samples of a planned time law and the performance measures (5.33)–(5.35).

* R_v(t) = max_i |q̇_i(t)/q̇_max,i|, R_τ(t) = max_i |τ_i(t)/τ_max,i|
* R_v,k = max_t R_v(t) (5.33), R_τ,k = max_t R_τ(t) (5.34), R_p,k = (1/T)∫ max(R_v, R_τ) dt (5.35)

The torque is the rigid model (5.1) from :meth:`pitom.robot.Robot.inverse_dynamics` at
q = f(s), q̇ = f'ṡ, q̈ = f's̈ + f''ṡ² (5.2). Where ṡ = 0 (a start or a stop) the Coulomb term is
taken one-sided, in the direction of the planned motion (the model's sign(0) = 0 would describe a
robot that stays at rest); see :mod:`pitom.planning.dynamics`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import PlanningError, frozen_result

MAX_DENSE_SAMPLES = 1_000_000  # time samples of a dense check at most (performance_measures n, toppra_reference n_dense)


def check_count(name: str, value, lo: int, hi: int, *, zero: bool = False) -> int:
    """``value`` as an int in [lo, hi] (or 0 if ``zero``), else PlanningError naming ``name``: a Python or numpy
    integer only (not bool, not a float: 3.7 would be truncated by int()), bounded above so that a huge count is
    refused before any work instead of hanging or allocating without end."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise PlanningError(f"{name} must be an integer in [{lo}, {hi}]{' or 0' if zero else ''}, got "
                            f"{type(value).__name__} {value!r}")
    v = int(value)
    if not (lo <= v <= hi or (zero and v == 0)):
        raise PlanningError(f"{name} must be an integer in [{lo}, {hi}]{' or 0' if zero else ''}, got {v}")
    return v


@frozen_result("sample the plan anew (joint_samples)")
@dataclass(frozen=True)
class JointSamples:
    """Time-first samples: t (N,) [s]; s, sd, sdd (N,); q, qd, qdd [rad, rad/s, rad/s²] and tau [N·m] (N, dof)."""

    t: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray


def joint_samples(robot, path, plan, t) -> JointSamples:
    """Sample any plan with ``at_time`` (a TVP, or a reference) on times t (N,)."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    s, sd, sdd = (np.asarray(a, dtype=float) for a in plan.at_time(t))
    q, dq, ddq = path.evaluate(s)
    q, dq, ddq = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, dq, ddq))
    qd = dq * sd[:, None]
    qdd = dq * sdd[:, None] + ddq * (sd**2)[:, None]
    tau = robot.inverse_dynamics(q, qd, qdd)
    rest = sd == 0.0
    if np.any(rest):  # one-sided Coulomb friction in the direction of motion at ṡ = 0
        drive = robot.drive
        visc = drive.gear_ratio**2 * drive.viscous
        tau = tau.copy()
        tau[rest] += drive.link_friction(dq[rest]) - visc * dq[rest]
    return JointSamples(t, s, sd, sdd, q, qd, qdd, tau)


@frozen_result("measure the plan anew (performance_measures)")
@dataclass(frozen=True)
class PerformanceMeasures:
    """R_v (5.33), R_τ (5.34), R_p (5.35) as fractions (1.0 = 100 %), and the sampled series."""

    R_v: float
    R_tau: float
    R_p: float
    n_samples: int


def performance_measures(robot, path, plan, *, n: int = 2001, tau_max=None, qd_max=None) -> PerformanceMeasures:
    """(5.33)–(5.35) on n uniform time samples over [0, plan.duration].

    tau_max, qd_max default to the robot's limits (not the plan's torque_scale), as in the seed.
    n: an integer in [2, MAX_DENSE_SAMPLES] (10⁶), else PlanningError before any work.
    """
    n = check_count("performance_measures: n", n, 2, MAX_DENSE_SAMPLES)
    tau_max = np.asarray(robot.limits.tau_max if tau_max is None else tau_max, dtype=float)
    qd_max = np.asarray(robot.limits.qd_max if qd_max is None else qd_max, dtype=float)
    t = np.linspace(0.0, plan.duration, int(n))
    js = joint_samples(robot, path, plan, t)
    rv = np.max(np.abs(js.qd) / qd_max, axis=1)
    rt = np.max(np.abs(js.tau) / tau_max, axis=1)
    rp = np.trapezoid(np.maximum(rv, rt), t) / plan.duration
    return PerformanceMeasures(float(rv.max()), float(rt.max()), float(rp), int(n))
