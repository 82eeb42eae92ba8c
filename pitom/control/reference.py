"""The public plan → servo reference chain: a :class:`~pitom.control.base.Reference` from a planned
motion, through an optional shaping filter, with q⁽³⁾ and q⁽⁴⁾ for the elastic feedforward (4.27).

It lives in ``control`` because it produces :class:`~pitom.control.base.ReferenceSample` and runs
:mod:`pitom.shaping` filters; ``motion`` (above shaping in the one-way flow) cannot import either.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import SimulationError
from ..errors import shown
from ..errors import is_real as _real  # (a real number, neither a bool nor a numpy bool: the one check)
from ..path import joint_states
from ..robot import Robot
from .base import TRAJECTORY_PERIOD, ReferenceSample


class _PlanSource:
    """One TVP plan on one path as a source of (q, q̇, q̈) (5.2), at rest after the end."""

    def __init__(self, plan, path):
        self.plan, self.path, self.duration = plan, path, float(plan.duration)

    def at_time(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        s, sd, sdd = (np.asarray(a, dtype=float).reshape(t.size) for a in self.plan.at_time(np.minimum(t, self.duration)))
        done = t >= self.duration
        sd, sdd = np.where(done, 0.0, sd), np.where(done, 0.0, sdd)
        return joint_states(self.path, s, sd, sdd)


def _differences(qdd, T):
    """q⁽³⁾, q⁽⁴⁾ by central differences of q̈ (K, dof) on the grid, at rest outside it:
    q⁽³⁾_k = (q̈_{k+1} − q̈_{k−1})/2T, q⁽⁴⁾_k = (q̈_{k+1} − 2q̈_k + q̈_{k−1})/T²."""
    z = np.zeros((1,) + qdd.shape[1:])
    p = np.concatenate([z, qdd, z])
    return (p[2:] - p[:-2]) / (2.0 * T), (p[2:] - 2.0 * p[1:-1] + p[:-2]) / (T * T)


class TrajectoryReference:
    """A reference source (the :class:`~pitom.control.base.Reference` protocol) from a planned motion.

    ``TrajectoryReference(source, filter=None, period=0.002, derivatives=4, *, path=None)``:

    * ``source``: a :class:`pitom.motion.Trajectory` (anything with ``duration`` and
      ``at_time(t) -> (q, q̇, q̈)``), or one :class:`~pitom.planning.TVPPlan` with its ``path=``
      (q̇ = f'ṡ, q̈ = f's̈ + f''ṡ² (5.2)).
    * The planned q, q̇, q̈ are sampled on t_k = k·period up to the first tick ≥ the duration and held
      at rest afterwards.
    * ``filter``: any :mod:`pitom.shaping` filter, or None. A filter with ``derivatives`` (the double
      SMA of Section 5.5) filters q and returns q … q⁽⁴⁾ of the filtered signal by its central
      differences, which describe the instant t_k − ``DERIVATIVE_LAG_SAMPLES``·period (so the
      reference comes to rest that much after the filter's delay, as in the studies). Any other
      filter is applied to each of q, q̇, q̈ (a linear filter commutes with d/dt).
    * ``derivatives``: 2, 3 or 4 — the highest order carried (``higher`` = (q⁽³⁾,) or (q⁽³⁾, q⁽⁴⁾)).
      Without a derivative-capable filter q⁽³⁾ and q⁽⁴⁾ are central differences of the sampled q̈
      (the unfiltered TVP has jumps of q̈ at its switching points: there q⁽³⁾ is a 1/(2T)-scaled
      jump, the reason the thesis filters the reference before the feedforward (4.27)).

    ``sample(t)`` returns the row nearest t/period (t < 0 raises); after the table the final pose
    at rest. ``duration`` [s]: when the reference is at rest (filter delay and lag included).
    ``planned`` (3, K, dof): the unfiltered q, q̇, q̈ on the grid ``t`` (with a filter: its input,
    held at the final pose over the rows after the end). ``planned_end`` [s]: t_{K−1}, the first
    tick ≥ the source's duration, from which the planned samples are at rest. ``rest_time`` [s]:
    the first tick from which the served q is at its final pose, ``planned_end`` + the filter's
    delay and lag (``duration`` ≤ ``rest_time`` < ``duration`` + period); the derivatives the
    double SMA's central differences give come to rest up to 2·lag ticks after it, and the table
    holds rows until all carried orders are at rest.
    ``start_state(robot)``: the static plant state [q, 0, q_m, 0] holding the first sample's q
    against gravity (q_m = r(q + K⁻¹G(q)), the springs carry G), the state a plant at rest there has.
    """

    def __init__(self, source, filter=None, period: float = TRAJECTORY_PERIOD, derivatives: int = 4, *, path=None):
        if not (_real(period) and math.isfinite(period) and period > 0):  # numpy real scalars too, bools not
            raise SimulationError(f"TrajectoryReference: period must be a finite number > 0 [s], got {shown(period)}")
        if derivatives not in (2, 3, 4) or isinstance(derivatives, bool):
            raise SimulationError(f"TrajectoryReference: derivatives must be 2, 3 or 4, got {derivatives!r}")
        if path is not None:
            source = _PlanSource(source, path)
        if not (hasattr(source, "at_time") and hasattr(source, "duration")):
            raise SimulationError("TrajectoryReference: source must be a Trajectory, or a plan given with path=")
        if filter is not None and not (all(hasattr(filter, a) for a in ("period", "delay", "apply"))
                                       and _real(filter.period) and _real(filter.delay)):
            raise SimulationError(f"TrajectoryReference: filter must be a pitom.shaping filter (period, delay, apply) "
                                  f"or None, got {type(filter).__name__} {filter!r:.60}")
        self.period = T = float(period)
        self.source, self.filter, self.order = source, filter, int(derivatives)
        dur = float(source.duration)
        K = int(math.ceil(dur / T - 1e-9)) + 1
        t = np.arange(K) * T
        q, qd, qdd = source.at_time(np.minimum(t, dur))
        q, qd, qdd = np.atleast_2d(q), np.atleast_2d(qd), np.atleast_2d(qdd)
        if not (q.ndim == 2 and q.shape[0] == K and qd.shape == q.shape and qdd.shape == q.shape):
            # a TVPPlan has at_time and duration too, but its at_time gives (s, ṡ, s̈) of shape (K,) each
            raise SimulationError(f"TrajectoryReference: source.at_time(t) on {K} times must give q, q̇, q̈ of shape "
                                  f"({K}, dof), got {q.shape}, {qd.shape}, {qdd.shape}; a plan needs its path= "
                                  "(TrajectoryReference(plan, path=segment))")
        done = t >= dur
        qd[done], qdd[done] = 0.0, 0.0
        planned = np.stack([q, qd, qdd])
        lag = 0
        if filter is None:
            derivs = planned
            q3, q4 = _differences(qdd, T)
            derivs = np.concatenate([planned, q3[None], q4[None]])
        else:
            if abs(filter.period - T) > 1e-12 * T:
                raise SimulationError(f"TrajectoryReference: the filter's period {filter.period} s differs from "
                                      f"the reference's {T} s")
            n_len = int(round(filter.delay / T))
            use_derivs = hasattr(filter, "derivatives") and self.order > 2
            lag = int(getattr(filter, "DERIVATIVE_LAG_SAMPLES", 0)) if use_derivs else 0
            # rows after the end until every carried order is at rest: the filter's output rests
            # n_len ticks after its input; the double SMA's stencil y[k−2·lag..k] then rests 2·lag
            # ticks later; the central differences of a filtered q̈ need one more rest row after it
            hold = np.zeros((3, n_len + (2 * lag if use_derivs else 1)) + planned.shape[2:])
            hold[0] = planned[0, -1]
            padded = np.concatenate([planned, hold], axis=1)
            if use_derivs:
                derivs = filter.derivatives(padded[0], order=4)
            else:
                base = np.stack([filter.apply(padded[i]) for i in range(3)])
                q3, q4 = _differences(base[2], T)
                derivs = np.concatenate([base, q3[None], q4[None]])
            t = np.arange(padded.shape[1]) * T
        self.t = t
        self.derivs = derivs[: self.order + 1]
        self.derivs.setflags(write=False)
        self.planned = planned if filter is None else padded
        self.planned.setflags(write=False)
        delay = (n_len + lag) * T if filter is not None else 0.0
        self.duration = float(dur + delay)
        self.planned_end = float(t[K - 1])
        self.rest_time = float(self.planned_end + delay)
        self._rest = [self.derivs[0, -1].copy()] + [np.zeros_like(self.derivs[0, -1])] * self.order

    def sample(self, t: float) -> ReferenceSample:
        try:  # a str ("0.1") or a bool would pass float(): not times either (as Trajectory.at_time refuses them)
            if isinstance(t, (str, bytes, bool, np.bool_)):
                raise TypeError
            t = float(t)
        except (TypeError, ValueError, OverflowError):
            raise SimulationError(f"TrajectoryReference.sample: t must be a real number [s], got {shown(t)}") from None
        if not math.isfinite(t) or t < 0.0:
            raise SimulationError(f"TrajectoryReference.sample: t must be finite and ≥ 0, got {t!r}")
        k = int(round(t / self.period))
        row = self._rest if k >= self.t.size else [self.derivs[i, k] for i in range(self.order + 1)]
        return ReferenceSample(t, row[0], row[1], row[2], tuple(row[3:]))

    def start_state(self, robot) -> np.ndarray:
        """[q, 0, q_m, 0] (4·dof,) at rest at the first sample's q, the springs carrying gravity."""
        if not isinstance(robot, Robot):
            raise SimulationError(f"TrajectoryReference.start_state: robot must be a pitom Robot (pitom.load_robot), "
                                  f"got {type(robot).__name__} {robot!r:.60}")
        q = np.array(self.derivs[0, 0], dtype=float)
        if q.shape != (robot.dof,):
            raise SimulationError(f"TrajectoryReference.start_state: the reference has {q.size} joints, "
                                  f"{robot.name} {robot.dof}")
        d = robot.drive
        q_m = d.gear_ratio * (q + robot.gravity(q) / d.stiffness)
        z = np.zeros_like(q)
        return np.concatenate([q, z, q_m, z])
