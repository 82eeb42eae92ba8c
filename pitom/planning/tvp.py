"""Online near time-optimal trapezoidal velocity profile (TVP) along one path segment (Section 5.2).

The plan s(t) on s ∈ [0, 1] is ramp (constant s̈ = a_1) – cruise (ṡ = v) – ramp (s̈ = a_2):

1. KLC (5.2.1.1): ṡ_max (5.7) at the knots, cubic spline (:mod:`pitom.planning.klc`).
2. Boundary dynamics: m, b, d, e (5.4) at s = 0 and s = 1 (2 DT), accelerations (5.8) there.
3. DLC (5.9)–(5.11) and the admissible region (5.12) (:mod:`pitom.planning.dlc`); when the
   single-switch condition (5.11) fails the higher boundary speed is lowered; when the KLC dips
   below λDLC (5.13, Figure 5.5) the boundary speed on that side is lowered.
4. Switching points (5.2.1.3): the first/last intersections s_1, s_2 of μDLC with the KLC (grid
   bracketing, Illinois refinement); the cruise speed is the smallest KLC value on [s_1, s_2] (exact,
   from the spline's critical points); without intersection μDLC is the trajectory (no cruise).
5. Tuning (5.2.2): the torque at the switching points (1 or 2 DT) is computed once (5.20) and, if a
   limit is exceeded, rescaled without moving the switching configurations — fixed boundary
   speeds (5.22)–(5.24), solved as quadratic inequalities in the cruise speed, otherwise free
   boundary speeds (5.25)–(5.27), quadratic inequalities in λ. ≤ 4 DT in total.
   Beyond the seed, ``predict_ramps`` (default on) first narrows the ramp accelerations with the
   dynamics interpolated between the boundary DTs when that predicts a shorter plan (no extra DT), and
   ``interior_check`` (default on) also bounds the torque predicted inside every phase — m, b, G, f'
   by the Lagrange polynomial through the DT points, Coulomb by the predicted sign of f' — in the
   same rescaling families (no extra DT). ``boundary_slopes`` (off; 2 more DT, outside the seed's
   budget) places the ramps by the torque predicted along them from boundary values and slopes.
6. The default mode (``PlannerMode.GUARANTEED``, beyond the seed): the plan is sampled densely on the compiled
   chain and rescaled within the families of 5.2.2 so that the joint speed and the torque hold on any dense
   sampling (:func:`_guarantee`, :mod:`pitom.planning._dense`; on compiled kernels its first round runs in the driver's
   call, :func:`._driver.plan_dense`); the extra evaluations are reported.

Steps 1–5 run as one compiled driver (:mod:`pitom.planning._driver`, numba) on the kernels of
:mod:`pitom.planning._core`, with the path (5.3) and the dynamics (5.4) evaluated inside it where the segment and
the robot have compiled kernels, and the boundary-speed lowering loop inside it (:mod:`pitom.planning._lower`). Python
keeps the argument checks, the answers to the driver's requests (the points of other paths, the KLC of knots the
driver does not take, ``boundary_slopes``), the messages and the frozen plan.

Re-derivations (the extracted text lost marks): in (5.24), γ = e* − m*ṡ_0²/(2(s* − s_0)) (the print
has γ = e*, exact only for ṡ_0 = 0); in (5.27), τ = λ²(m*s̈* + b*ṡ*²) + λd*ṡ* + e* (the print has
m*ṡ). Boundary speeds are lowered, never raised above the request, and every lowering (and every raise
back after a joint lowering, :func:`._lower.lower`) is reported in ``lowered``.
"""

from __future__ import annotations

import math
import numbers
import weakref
from dataclasses import dataclass
from enum import Enum

import numpy as np

from ..errors import PathError, PlanningError
from ..errors import frozen_result, shown  # (frozen_result: FrozenResultError on assignment)
from ..path.segment import Segment as _Segment
from ..path.segment import check_range_sampled
from . import _core, _dense, _driver, _lower as _lowerk
# the predictor's grids (kernel inputs, writable, never written): interior fractions ρ and the static grid
from ._driver import _INTERIOR, _RHO_EVEN, _STATIC_GRID, _USE_ALL
from ._driver import C_DONE as _C_DONE  # the hot path's names, bound once
from ._driver import (G_CODE as _G_CODE, G_EST as _G_EST, G_NDT as _G_NDT, G_NPATH as _G_NPATH, G_OK as _G_OK,
                      G_SAME as _G_SAME, G_SH as _G_SH, G_VR as _G_VR, plan_dense as _plan_dense)
from ._driver import (S_A2 as _S_A2, S_CASE as _S_CASE, S_KIND as _S_KIND,
                      S_NCP as _S_NCP, S_NCRIT as _S_NCRIT, S_NDT as _S_NDT, S_NEV as _S_NEV, S_NPATH as _S_NPATH,
                      S_SD0 as _S_SD0, S_SDF as _S_SDF, S_SD_MAX as _S_SD_MAX, S_SH as _S_SH,
                      S_STATIC as _S_STATIC, S_TA as _S_TA)
from .dlc import RegionType
from .dynamics import DynamicsEvaluator, PathDynamics, check_state_feasible, evaluator_for
from .klc import _MAX_PEAK_KNOTS, BERNSTEIN, MAX_KNOTS, CurvatureKnots, KinematicLimitCurve, _even_knots, build_klc

# the slots of the finished driver state that TVPPlanner._run reads, as one list v = st[_V0:_V1] of Python floats
# (through the state's memoryview): v[_V_X] is st[S_X]; the KLC's and the checkpoints' counts read beside it
_V0 = min(_S_KIND, _S_NDT, _S_NPATH, _S_CASE, _S_NEV, _S_STATIC, _S_TA, _S_A2, _S_SH)
_V1 = max(_S_KIND, _S_NDT, _S_NPATH, _S_CASE, _S_NEV, _S_STATIC, _S_TA, _S_A2, _S_SH + 6) + 1
(_V_KIND, _V_NDT, _V_NPATH, _V_CASE, _V_NEV, _V_STATIC, _V_TA, _V_A2, _V_SH) = (
    x - _V0 for x in (_S_KIND, _S_NDT, _S_NPATH, _S_CASE, _S_NEV, _S_STATIC, _S_TA, _S_A2, _S_SH))

_GRID_PER_INTERVAL = 32  # KLC grid points per knot interval for bracketing intersections


_REGIONS = [RegionType.U11_L12, RegionType.U11_L21, RegionType.U11_L22, RegionType.U12_L22, RegionType.U21_L22,
            RegionType.COLLAPSED, RegionType.OTHER]  # the region codes of _core
_SHAPE_REASONS = ["no single-switch DLC (5.11)", "no single-switch DLC (5.11) with equal boundary speeds", None,
                  "cannot accelerate from the start to the cruise speed",
                  "cannot brake from the start speed to the cruise speed",
                  "cannot brake from the cruise speed to the end speed",
                  "cannot accelerate from the cruise speed to the end speed", "ramps overlap",
                  "first ramp above the KLC", "last ramp above the KLC"]  # the failure codes of _core.shape


class PlannerMode(Enum):
    """What :func:`plan_segment` guarantees.

    GUARANTEED (default): the thesis' plan, then a dense check on the compiled chain and a rescale within
    the families of 5.2.2, so that on any dense sampling the joint speed is ≤ q̇_max (1e-9 relative) and
    the torque ≤ 1.005 × torque_scale·τ_max (docs/planning.md 1.7). Costs the DTs of the samples
    (``extra_dynamics_evaluations``, typically 30–40).
    THESIS: the budget-limited planner of Section 5.2 alone (≤ 4 DT; torque exact at the boundaries and
    switching points only, the joint speed bounded by the KLC spline): for the reproduction of the thesis
    and the budget benchmarks. Its dense torque is *not* bounded (docs/planning.md 3).
    """

    GUARANTEED = "guaranteed"
    THESIS = "thesis"


class TuningMode(Enum):
    """How the switching points are tuned (5.2.2); both cost ≤ 4 DT per segment."""

    SEQUENTIAL = "sequential"  # s_a first, then the last ramp placed from the tuned cruise speed (default)
    SIMULTANEOUS = "simultaneous"  # both switching points pinned at once (the seed read literally)


class TuningCase(Enum):
    """Which rescaling of Section 5.2.2 the plan needed."""

    NONE = "none"  # the initial trajectory met the limits at the switching points
    FIXED_BOUNDARY = "fixed boundary velocity (5.23)-(5.24)"
    FREE_BOUNDARY = "free boundary velocity (5.25)-(5.27)"


@frozen_result("plan the segment anew (plan_segment, TVPPlanner.plan)")
@dataclass(frozen=True)
class Lowering:
    """One change of a requested or planned path speed, as data.

    ``what``: "sd0", "sdf", "sd0 and sdf" (then ``old``/``new`` are pairs) or "cruise"; ``old``, ``new`` [1/s];
    ``cause``: what forced it ("sd_max", "KLC (5.7)", "no torque-feasible acceleration (5.8)", a (5.11)/(5.13)
    shape failure, "raised back", "back-off from rest", "free-boundary tuning (5.25)", "joint speed between the
    KLC knots (5.5)",
    "dense guarantee"); ``message``: the same as one line of text."""

    what: str
    old: float | tuple
    new: float | tuple
    cause: str
    message: str


def _note(events: list, what, old, new, cause, message):
    """Append the :class:`Lowering` (speeds as floats, pairs as tuples of floats) to ``events``."""
    num = lambda x: tuple(float(y) for y in x) if isinstance(x, tuple) else float(x)  # noqa: E731
    events.append(Lowering(what, num(old), num(new), cause, message))


@frozen_result("plan the segment anew (plan_segment, TVPPlanner.plan)")
@dataclass(frozen=True)
class PlanReport:
    """How a :class:`TVPPlan` was found: the counters of Table 5.2 and every lowering, as data.

    dynamics_evaluations : DT count (all of them, the dense guarantee included); ``extra_dynamics_evaluations``
        the part spent by the dense guarantee.
    jacobian_evaluations : tangent evaluations at the KLC knots (JT of Table 5.2: one Jacobian each for a
        Cartesian path, (5.3)); ``path_evaluations`` all path evaluations (knots, switching points, guarantee).
    lowerings : (:class:`Lowering`, ...) in the order they happened.
    region : the admissible-region type (Figure 5.4) of the final boundary states; tuning : which rescaling
        (5.2.2) was applied.
    verified : whether the dense guarantee ran (``PlannerMode.GUARANTEED``); verify_torque_ratio : the worst
        torque ratio max |τ_i|/τ_limit,i of its final check, including its estimate between samples (≤ 1.004
        when accepted; nan in THESIS mode); verify_speed_ratio : its bound of max |q̇_i|/q̇_max,i (≤ 1 + 1e-12).
    """

    dynamics_evaluations: int
    extra_dynamics_evaluations: int
    jacobian_evaluations: int
    path_evaluations: int
    lowerings: tuple
    region: RegionType
    tuning: TuningCase
    verified: bool
    verify_torque_ratio: float
    verify_speed_ratio: float


def _from_report(name, doc):
    """A plan attribute read from its report; a counter of a plan whose report is not built yet (the planner's plans
    build it on first access, TVPPlan.__getattr__) is read from the same counts without building it."""
    i = _COUNT_AT.get(name)

    def get(self):
        if i is not None:
            d = self.__dict__
            lazy = d.get("_lazy")
            if lazy is not None and "report" not in d:
                return lazy[3][i]
        return getattr(self.report, name)

    return property(get, doc=doc)


# the index of each PlanReport field in the counts of a plan's ``_lazy`` (TVPPlanner._run; lowerings: index 4, raw)
_COUNT_AT = {"dynamics_evaluations": 0, "extra_dynamics_evaluations": 1, "jacobian_evaluations": 2,
             "path_evaluations": 3, "region": 5, "tuning": 6, "verified": 7, "verify_torque_ratio": 8,
             "verify_speed_ratio": 9}


@frozen_result("plan the segment anew (plan_segment, TVPPlanner.plan)")
@dataclass(frozen=True, eq=False)
class TVPPlan:
    """A planned TVP s(t) on s ∈ [0, 1] (the time law). Times [s], path speed ṡ [1/s], path acceleration s̈ [1/s²].

    Attributes
    ----------
    duration : total motion time t_f.
    t_a, t_c, t_f : end of the first ramp, start of the last ramp, end (Figure 5.7).
    s_a, s_c : path parameter at the switching points (s_a = s_c without cruise).
    sd0, sdf : boundary path speeds as achieved (≤ the requested ones).
    sd0_requested, sdf_requested : as asked.
    sd_cruise : cruise speed v; sdd_start, sdd_end : ramp accelerations a_1, a_2.
    klc : the kinematic limit curve the plan used.
    tau_limit : (dof,) torque limit used [N·m] (torque_scale × robot tau_max); qd_limit (dof,) [rad/s].
    checkpoint_s : (K,) s of boundaries and switching points (a switching point appears once per
        adjoining acceleration); checkpoint_sd, checkpoint_sdd (K,); checkpoint_torque (K, dof) [N·m]
        from the computed dynamic terms (5.20)/(5.21).
    report : :class:`PlanReport` — counters, lowering events, region, tuning case, the guarantee's ratios; also
        readable as attributes of the plan (``plan.lowered`` the lowering messages, ``plan.region``,
        ``plan.tuning``, ``plan.dynamics_evaluations``, ``plan.verify_torque_ratio``, ...).
    """

    duration: float
    t_a: float
    t_c: float
    t_f: float
    s_a: float
    s_c: float
    sd0: float
    sdf: float
    sd0_requested: float
    sdf_requested: float
    sd_cruise: float
    sdd_start: float
    sdd_end: float
    klc: KinematicLimitCurve
    tau_limit: np.ndarray
    qd_limit: np.ndarray
    checkpoint_s: np.ndarray
    checkpoint_sd: np.ndarray
    checkpoint_sdd: np.ndarray
    checkpoint_torque: np.ndarray
    report: PlanReport

    lowered = property(lambda self: tuple(e.message for e in self.report.lowerings),
                       doc="human-readable reasons for every lowering (the messages of report.lowerings)")
    region = _from_report("region", "report.region")
    tuning = _from_report("tuning", "report.tuning")
    dynamics_evaluations = _from_report("dynamics_evaluations", "report.dynamics_evaluations")
    extra_dynamics_evaluations = _from_report("extra_dynamics_evaluations", "report.extra_dynamics_evaluations")
    jacobian_evaluations = _from_report("jacobian_evaluations", "report.jacobian_evaluations")
    path_evaluations = _from_report("path_evaluations", "report.path_evaluations")
    verified = _from_report("verified", "report.verified")
    verify_torque_ratio = _from_report("verify_torque_ratio", "report.verify_torque_ratio")
    verify_speed_ratio = _from_report("verify_speed_ratio", "report.verify_speed_ratio")

    @property
    def phase_times(self) -> tuple[float, float, float]:
        return (self.t_a, self.t_c, self.t_f)

    def __getattr__(self, name):
        """The fields the planner leaves to first access (``klc``, ``checkpoint_*``, ``report``): built from the
        arrays the driver filled and the counters, kept in the instance afterwards, so every access returns the
        same object. Only called for an attribute the instance does not hold."""
        lazy = self.__dict__.get("_lazy")
        if lazy is None or name not in _LAZY_FIELDS:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        cp, ncp, klc_parts, counts, packed = lazy
        if packed is not None and name != "report":  # the driver's outputs in one copied buffer (TVPPlanner._run):
            # the views the field reads, made now (cp None: the checkpoints there; klc_parts[1] None: the KLC arrays)
            if name == "klc":
                if type(klc_parts) is tuple and klc_parts[1] is None:  # (else the grown KLC's, or one from Python)
                    klc_parts = (klc_parts[0], *_klc_views(packed, klc_parts[0].size, self.tau_limit.size),
                                 klc_parts[4], klc_parts[5])
            elif cp is None:
                cp = _cp_view(packed, self.tau_limit.size)
            left = cp is None or (type(klc_parts) is tuple and klc_parts[1] is None)  # a view still to make
            lazy = self.__dict__["_lazy"] = (cp, ncp, klc_parts, counts, packed if left else None)
        if type(cp) is tuple and name.startswith("checkpoint"):  # the guaranteed plan's: computed on first access
            cp = _core.checkpoints(*cp)  # (the dyn table copied when planned, the final shape's floats)
            ncp = cp.shape[0]
            keep = packed if type(klc_parts) is tuple and klc_parts[1] is None else None  # (the KLC's views to make)
            lazy = self.__dict__["_lazy"] = (cp, ncp, klc_parts, counts, keep)
        if name == "klc":  # the driver's arrays, the critical points crit[:ncrit]
            knots, values, coef, crit, ncrit, n_jt = klc_parts
            val = KinematicLimitCurve._from_parts(knots, values, coef, crit[:ncrit], n_jt)
        elif name == "report":  # PlanReport(...) without the frozen dataclass's 10 __setattr__ calls
            val = object.__new__(PlanReport)
            n_dt, extra_dt, n_jt, n_path, lowerings, region, tuning, verified, vratio, vspeed = counts
            if type(lowerings) is list:  # the raw records [rows, dense] (TVPPlanner._run): the Lowering records now
                lowerings = _lowerings(*lowerings)
            object.__setattr__(val, "__dict__", {
                "dynamics_evaluations": n_dt, "extra_dynamics_evaluations": extra_dt, "jacobian_evaluations": n_jt,
                "path_evaluations": n_path, "lowerings": lowerings, "region": region, "tuning": tuning,
                "verified": verified, "verify_torque_ratio": vratio, "verify_speed_ratio": vspeed})
        else:  # read-only column views of the checkpoints cp[:ncp] (read-only from the first view on)
            cp.setflags(write=False)
            val = cp[:ncp, 3:] if name == "checkpoint_torque" else cp[:ncp, _LAZY_FIELDS[name]]
        self.__dict__[name] = val
        return val

    def at_time(self, t):
        """(s, ṡ, s̈) at time(s) t ∈ [0, duration]; scalar t -> floats, array t -> arrays of t's shape.

        Raises PlanningError for t outside [0, duration] (beyond 1e-12 relative) or non-finite t.
        """
        if type(t) is float or type(t) is int or type(t) is np.float64:  # one time: the law in floats (_law_at)
            try:
                tt = float(t)
            except OverflowError:  # an int beyond the floats (10**400): not a time of this plan
                raise PlanningError(f"at_time: t must lie in [0, {self.duration:.9g}] s, got {_short(t)}") from None
            if not (math.isfinite(tt) and -1e-12 * max(self.duration, 1.0) <= tt
                    <= self.duration + 1e-12 * max(self.duration, 1.0)):
                raise PlanningError(f"at_time: t must lie in [0, {self.duration:.9g}] s, got {t}")
            return self._law_at(min(max(tt, 0.0), self.duration))
        try:
            raw = np.asarray(t)
        except (TypeError, ValueError):  # e.g. a ragged list
            raw = np.asarray(None)
        scalar = raw.ndim == 0
        if raw.dtype.kind not in "iuf":  # complex, bool, str, object: not a time
            raise PlanningError(f"at_time: t must be a real number or array of them [s], got {type(t).__name__} "
                                f"{_short(t)}")
        tt = raw.astype(float)
        tol = 1e-12 * max(self.duration, 1.0)
        if not np.all(np.isfinite(tt)) or np.any(tt < -tol) or np.any(tt > self.duration + tol):
            raise PlanningError(f"at_time: t must lie in [0, {self.duration:.9g}] s, got {t}")
        tt = np.clip(tt, 0.0, self.duration)  # only rounding-level excursions reach here
        sd0, v, sdf, a1, a2 = self.sd0, self.sd_cruise, self.sdf, self.sdd_start, self.sdd_end
        t1 = tt
        t2 = tt - self.t_a
        t3 = tt - self.t_c
        s = np.where(
            tt <= self.t_a,
            sd0 * t1 + 0.5 * a1 * t1**2,
            np.where(tt <= self.t_c, self.s_a + v * t2, self.s_c + v * t3 + 0.5 * a2 * t3**2),
        )
        sd = np.where(tt <= self.t_a, sd0 + a1 * t1, np.where(tt <= self.t_c, v, v + a2 * t3))
        sd = np.maximum(sd, 0.0)  # ṡ ≥ 0 by construction; this removes −1e-16 rounding at a stop
        # s̈ is right-continuous: at a switching time (and at t = 0) the acceleration of the phase that starts
        # there, what a sampled controller applies from t on; at t_f that of the last non-empty phase. (With
        # `<=`, a plan whose first phases are empty, t_a = t_c = 0, gave at_time(0) the empty phases' s̈ = 0,
        # not the ramp's: issue 13 sweep item 2.)
        sdd = np.where(tt < self.t_a, a1, np.where(tt < self.t_c, 0.0, a2))
        end = tt >= self.t_f
        if self.t_f == self.t_c:  # no last ramp: the cruise's, else the first ramp's
            sdd = np.where(end, 0.0 if self.t_c > self.t_a else a1, sdd)
        s = np.where(end, 1.0, s)  # the end state exactly (1, sdf)
        sd = np.where(end, sdf, sd)
        s = np.minimum(s, 1.0)
        if scalar:
            return float(s), float(sd), float(sdd)
        return s, sd, sdd

    def _law_at(self, tt):
        """at_time's law for one float tt ∈ [0, duration]: the array expressions above in floats, in the same
        order (so the same values; numpy on a 0-d array cost ≈ 40–90 µs, the online arrival's present state and
        other single-time callers)."""
        sd0, v, a1, a2 = self.sd0, self.sd_cruise, self.sdd_start, self.sdd_end
        if tt <= self.t_a:
            s, sd = sd0 * tt + 0.5 * a1 * (tt * tt), sd0 + a1 * tt
        elif tt <= self.t_c:
            s, sd = self.s_a + v * (tt - self.t_a), v
        else:
            t3 = tt - self.t_c
            s, sd = self.s_c + v * t3 + 0.5 * a2 * (t3 * t3), v + a2 * t3
        sd = max(sd, 0.0)
        sdd = a1 if tt < self.t_a else (0.0 if tt < self.t_c else a2)
        if tt >= self.t_f:
            if self.t_f == self.t_c:
                sdd = 0.0 if self.t_c > self.t_a else a1
            s, sd = 1.0, self.sdf
        return min(s, 1.0), sd, sdd


# TVPPlan's fields built on first access (TVPPlan.__getattr__), with the checkpoint column of each view
_LAZY_FIELDS = {"klc": None, "checkpoint_s": 0, "checkpoint_sd": 1, "checkpoint_sdd": 2, "checkpoint_torque": None,
                "report": None}


def _out_layout(n, dof):
    """The driver's output buffer of a plan on n even knots, one 1-D float buffer, by offsets [floats]: the checkpoints
    (6, 3 + dof) in [0, a), the KLC's ṡ_max at the n knots (n,) in [a, b), its spline coefficients (4, n − 1) in
    [b, c), its critical points (2 (n − 1),) in [c, size): (a, b, c, size), size = 6 (3 + dof) + 7 n − 6."""
    a = 6 * (3 + dof)
    b = a + n
    c = b + 4 * (n - 1)
    return a, b, c, c + 2 * (n - 1)


def _out_views(buf, n, dof):
    """The driver's output buffers as views of the planner's float buffer ``buf`` (:func:`_out_layout`; C-contiguous
    each: the kernels' types of separate arrays): the checkpoints, the KLC's values, coef and crit."""
    a, b, c, size = _out_layout(n, dof)
    return buf[:a].reshape(6, 3 + dof), buf[a:b], buf[b:c].reshape(4, n - 1), buf[c:size]


def _cp_view(buf, dof):
    """The checkpoints' view of :func:`_out_views` in a plan's copy of the planner's buffer (``buf``: the bytearray of
    its floats; the arrays below are float arrays on its memory, C-contiguous and writable as those of _out_views)."""
    return np.ndarray((6, 3 + dof), _F8, buf)


def _klc_views(buf, n, dof):
    """The KLC arrays' views of :func:`_out_views` (values, coef, crit) in a plan's copy of the planner's buffer (the
    bytearray of its floats, n knots)."""
    a, b, c, size = _out_layout(n, dof)
    return (np.ndarray((n,), _F8, buf, 8 * a), np.ndarray((4, n - 1), _F8, buf, 8 * b),
            np.ndarray((size - c,), _F8, buf, 8 * c))


_F8 = np.dtype(np.float64)


# ----------------------------------------------------------------------------------------- helpers
@dataclass
class _Shape:
    sd0: float
    sdf: float
    a1: float
    a2: float
    v: float
    s_a: float
    s_c: float
    region: RegionType


def _check_scalar(name, value, lo=0.0, inclusive=True):
    # a real number only: int, float, numpy real scalars or 0-d real arrays — not str ("1" would pass
    # float()), bool, complex or anything else float() happens to accept
    if type(value) is float and math.isfinite(value) and (value >= lo if inclusive else value > lo):
        return value  # the common case, as below
    # (pitom.errors.is_real's test, inlined on the planner's hot path; here 0-d real arrays are taken too)
    real = isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))
    if not real and isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        real = True
    if not real:
        raise PlanningError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    try:
        v = float(value)
    except OverflowError:  # an int beyond the float range (e.g. 10**400)
        raise PlanningError(f"{name} must be finite and {'>=' if inclusive else '>'} {lo}, got an integer of "
                            f"{len(str(abs(int(value))))} digits, beyond the float range") from None
    if not np.isfinite(v) or (v < lo if inclusive else v <= lo):
        raise PlanningError(f"{name} must be finite and {'>=' if inclusive else '>'} {lo}, got {value!r}")
    return v


SPEED_FLOOR = 1e-12  # [1/s] boundary path speeds below this count as 0 (rest): friction terms, measures
_INF = math.inf


def _boundary_speed(name, value):
    """A requested boundary speed: a finite real ≥ 0; below SPEED_FLOOR it is rest (0.0). A speed of 5e-324
    would otherwise underflow the joint speeds f'ṡ to 0 in some terms and not in others (the Coulomb term of
    (5.4) at a stop is the one-sided value; issue 10: R_τ 1.2234 against 1.0000 at sdf = 0)."""
    if type(value) is float and (value == 0.0 or SPEED_FLOOR <= value < _INF):
        return value if value else 0.0  # the common case, as below (−0.0 as 0.0)
    v = _check_scalar(name, value)
    return 0.0 if v < SPEED_FLOOR else v


def _speed_cap(value):
    """sd_max of plan_segment: a real > 0 [1/s], or +inf (no cap)."""
    if type(value) is float and value > 0.0:  # the common case, as below (inf included; nan not)
        return value
    # (pitom.errors.is_real's test, inlined: the hot path)
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)) and value == math.inf:
        return math.inf
    try:
        return _check_scalar("sd_max", value, 0.0, inclusive=False)
    except PlanningError:  # the same refusals, in the words of the option: inf is its default and a valid value
        raise PlanningError(f"sd_max must be a real number > 0 [1/s] (inf: no cap), got {type(value).__name__} "
                            f"{shown(value)}") from None


def _check_path_output(path, out, s):
    """(q, f', f'') of ``path.evaluate(s)`` as float arrays of the shapes the planner needs, else PathError."""
    dof = path.dof
    n = np.size(s)
    shape = (dof,) if np.ndim(s) == 0 else (n, dof)
    if not isinstance(out, tuple) or len(out) != 3:
        raise PathError(f"path.evaluate returned {type(out).__name__} {_short(out)}, expected a tuple "
                        f"(q, f', f'') of arrays of shape {shape}")
    res = []
    for name, label, a in zip(("q", "f'", "f''"), ("position q(s)", "tangent f'(s)", "curvature f''(s)"), out):
        try:
            raw = np.asarray(a)
            if raw.dtype.kind == "c":  # never cast a complex value to real silently
                raise PathError(f"path.evaluate returned a complex {name} ({raw.dtype}), expected a float array "
                                f"of shape {shape}")
            arr = np.asarray(raw, dtype=float)
        except (TypeError, ValueError):
            raise PathError(f"path.evaluate returned {name} = {_short(a)}, expected a float array of shape {shape}") from None
        if arr.shape != shape:
            raise PathError(f"path.evaluate returned {name} of shape {arr.shape}, expected {shape}")
        if not np.isfinite(arr).all():
            bad = np.flatnonzero(~np.isfinite(arr).reshape(n, -1).all(axis=1))[0]
            raise PathError(f"path.evaluate returned a non-finite {label} at s = {float(np.ravel(s)[bad]):.6g}")
        res.append(np.ascontiguousarray(arr))
    return tuple(res)


class _CheckedPath:
    """A user path (not a pitom.path Segment) whose every ``evaluate`` output is checked (_check_path_output)."""

    def __init__(self, path):
        self._path = path
        self.dof = getattr(path, "dof", None)

    def evaluate(self, s):
        if isinstance(s, np.ndarray):
            s = s.copy()  # the user's code may keep or write it
        return _check_path_output(self, self._path.evaluate(s), s)


def _short(x, n=60):
    r = repr(x)
    return r if len(r) <= n else r[:n] + "..."


# ----------------------------------------------------------------------------------------- planner
class _Planner:
    """``boundary_slopes``' state after the lowering (:func:`._lower.lower`): the boundary DTs, the KLC on the
    switching-point grid, the ramp caps; the shape (5.9)–(5.13) under those caps."""

    def __init__(self, tau, klc: KinematicLimitCurve, bterms, sd_max, xs, k2):
        self.tau = tau
        self.sd_max = float(sd_max)  # the scalar path-speed cap (the limit curve is min(KLC, sd_max))
        self.klc = klc
        self.xs = xs  # the switching-point grid (the knots on it)
        # KLC² on the grid, and with the rounding slack 1e-12 (1 + KLC²) of the comparisons with the KLC
        self.k2, self._k2s, self._nslack = k2
        self._bterms = bterms  # (2, 4, dof): m, b, d, e at s = 0 and 1 (rows 0, 3 of the dyn table)
        self.cap = [None, None]

    def predict_ramps_along(self, sh, sd0, sdf, pred, passes=4):
        """Cap the ramp accelerations so the torque predicted by ``pred`` stays within the limits along each
        whole ramp (:func:`_ramp_cap`); a few passes, as capping can move the cruise speed."""
        def caps(sh):
            c0 = c1 = None
            V = sh.v * sh.v
            if sh.s_a > 0 and sh.a1 > 0:
                c = _ramp_cap(pred, self.tau, sd0 * sd0, V, sh.a1, True)
                if c is not None:
                    c0 = c if self.cap[0] is None else min(c, self.cap[0])
            if sh.s_c < 1 and sh.a2 < 0:
                c = _ramp_cap(pred, self.tau, sdf * sdf, V, sh.a2, False)
                if c is not None:
                    c1 = c if self.cap[1] is None else max(c, self.cap[1])
            return c0, c1

        return self._recap(sh, sd0, sdf, passes, caps)

    def _recap(self, sh, sd0, sdf, passes, caps):
        """Apply the ramp caps ``caps(shape) -> (cap_first or None, cap_last or None)`` and rebuild the
        shape, up to ``passes`` times (capping can move the cruise speed); if a capped shape does not
        exist, drop the caps and return the uncapped shape."""
        for _ in range(passes):
            c0, c1 = caps(sh)
            if c0 is None and c1 is None:
                break
            if c0 is not None:
                self.cap[0] = c0
            if c1 is not None:
                self.cap[1] = c1
            new = self.shape(sd0, sdf)
            if not isinstance(new, _Shape):
                self.cap = [None, None]
                return self.shape(sd0, sdf)
            sh = new
        return sh

    def _caps(self):
        """The kernels' caps (3,): the ramp caps (nan = none) and sd_max."""
        c0, c1 = self.cap
        return np.array([np.nan if c0 is None else c0, np.nan if c1 is None else c1, self.sd_max])

    def shape(self, sd0, sdf):
        """The initial trajectory for boundary speeds (sd0, sdf) (5.9)–(5.13), 5.2.1.3, under the ramp caps, or None
        (:func:`_core.shape`)."""
        st, side, reason, kb, out = _core.shape(float(sd0), float(sdf), *self._kargs())
        if st != _core.SH_OK:
            return None
        a1, a2, v, s_a, s_c, kind = out.tolist()
        return _Shape(sd0, sdf, a1, a2, v, s_a, s_c, _REGIONS[int(kind)])

    def _kargs(self):
        """The shape kernel's arguments after the boundary speeds."""
        klc = self.klc
        return (self._bterms, self.tau, self._caps(), self.xs, self.k2, self._k2s, self._nslack, klc._k, klc._c, klc._cr,
                BERNSTEIN)


class TVPPlanner:
    """The online TVP planner of Section 5.2 for one robot and one set of options: owns the dynamics
    evaluator, the friction coefficients of the kernels and the switching-point grids, so a sequence of
    segments is planned without rebuilding them (:meth:`plan`). :func:`plan_segment` is the one-call form.

    Options (keywords, as :func:`plan_segment`): torque_scale, klc_knots, mode, verify, tuning, predict_ramps,
    interior_check, boundary_slopes, sd_max (the default cap of :meth:`plan`, which takes one per plan). Bad options
    raise PlanningError naming them. ``evaluator``: a :class:`DynamicsEvaluator` of ``robot`` to use (default: a new
    one); like the robot, not to be shared between threads.
    """

    def __init__(self, robot, *, torque_scale: float = 1.0, klc_knots: int | CurvatureKnots = 5,
                 mode: PlannerMode | None = None, verify: bool | None = None, tuning: TuningMode = TuningMode.SEQUENTIAL,
                 predict_ramps: bool = True, interior_check: bool = True, boundary_slopes: bool = False,
                 sd_max: float = math.inf, evaluator: DynamicsEvaluator | None = None):
        _check_robot(robot, "TVPPlanner")
        ts = _check_scalar("torque_scale", torque_scale, 0.0, inclusive=False)
        vmax = _speed_cap(sd_max)
        if ts > 1.0:
            raise PlanningError(f"torque_scale must be in (0, 1], got {torque_scale}")
        if not isinstance(tuning, TuningMode):
            raise PlanningError(f"tuning must be a TuningMode, got {tuning!r}")
        if not isinstance(predict_ramps, (bool, np.bool_)):
            raise PlanningError(f"predict_ramps must be True or False, got {predict_ramps!r}")
        if not isinstance(boundary_slopes, (bool, np.bool_)):
            raise PlanningError(f"boundary_slopes must be True or False, got {boundary_slopes!r}")
        if boundary_slopes and not predict_ramps:
            raise PlanningError("boundary_slopes=True refines predict_ramps; it needs predict_ramps=True")
        if not isinstance(interior_check, (bool, np.bool_)):
            raise PlanningError(f"interior_check must be True or False, got {interior_check!r}")
        if verify is not None and not isinstance(verify, (bool, np.bool_)):
            raise PlanningError(f"verify must be True or False, got {verify!r}")
        if mode is not None and not isinstance(mode, PlannerMode):
            raise PlanningError(f"mode must be a PlannerMode, got {mode!r}")
        if mode is not None and verify is not None and (mode is PlannerMode.GUARANTEED) != bool(verify):
            raise PlanningError(f"mode={mode} and verify={verify} contradict each other; give one of them")
        guarantee = bool(verify) if verify is not None else mode is not PlannerMode.THESIS
        tau = ts * np.asarray(robot.limits.tau_max, dtype=float)
        qd = np.array(robot.limits.qd_max, dtype=float)  # a writable copy (kernel input)
        for name, arr in (("tau_max", tau), ("qd_max", qd)):
            if not _core.finite_positive(arr):
                raise PlanningError(f"robot {robot.name}: limits.{name} must be finite and > 0, got {arr}")
        self.robot, self.tau, self.qd = robot, tau, qd
        # the limits objects read (plan_segment reuses this planner only while the robot still has them)
        self._limits_src, self._qd_src, self._tau_src = robot.limits, robot.limits.qd_max, robot.limits.tau_max
        self._limits_ro = tuple(_frozen_copy(a) for a in (tau, qd))  # the plans' tau_limit, qd_limit (shared)
        self._dof = robot.dof
        D = _driver
        st0 = np.zeros(D.N_ST)  # the driver state of every plan before its boundary speeds (kernel input)
        st0[D.S_SEQUENTIAL] = tuning is TuningMode.SEQUENTIAL
        st0[D.S_INTERIOR], st0[D.S_PREDICT], st0[D.S_SLOPES] = interior_check, predict_ramps, boundary_slopes
        st0[D.S_SD_MAX] = vmax
        st0[D.S_CAP0] = st0[D.S_CAP1] = np.nan
        st0[D.S_BACK_OFF] = 1.0
        # the common case set: compiled kernels and even knots, the whole plan in the driver from its first stage (the
        # other routes set both slots in _run)
        st0[D.S_COMPILED], st0[D.S_STAGE] = 1.0, D.ST_KNOTS
        self._st0 = st0
        # the driver state of the plan that runs (the planner's, reset from _st0 by every plan; never kept by a plan),
        # written and read through memoryviews (Python floats, no numpy call between two driver calls)
        self._st = np.empty(D.N_ST)
        self._kbuf: dict = {}
        # per-plan scratch of the driver, read only while its plan runs (never kept by a plan): the dyn table, f''
        # at its points, the lowering events
        self._scratch = (np.empty((4, 6, robot.dof)), np.empty((4, robot.dof)), np.empty((D.N_EVENTS, _lowerk.N_COLS)))
        self._gout = np.empty(D.N_GOUT)  # the first dense round's outcome from _driver.plan_dense (read at once)
        self.klc_knots, self.tuning, self.predict_ramps, self.interior_check = klc_knots, tuning, predict_ramps, interior_check
        self.boundary_slopes, self.guarantee, self.sd_max = boundary_slopes, guarantee, vmax
        if evaluator is _SHARED:  # plan_segment: the robot's evaluator of dynamics.evaluator_for
            evaluator = evaluator_for(robot)
        elif evaluator is not None and getattr(evaluator, "robot", None) is not robot:
            raise PlanningError("TVPPlanner: evaluator must be a DynamicsEvaluator of this robot")
        self.evaluator = evaluator if evaluator is not None else DynamicsEvaluator(robot)
        self._fric = _friction(self.evaluator)
        terms = self.evaluator._terms  # the arguments of _driver.plan_dense after the dynamics' (the first dense round)
        self._gtail = (self._gout, _DENSE_K, _dense.MIN_INTERVALS, _DENSE_NSUB, _DENSE_VMARGIN, _DENSE_ACCEPT,
                       _DENSE_TIGHTEN, False, terms.coulomb_pos, terms.coulomb_neg, _NO_GEO)
        self._grids: dict = {}
        # the even knots of an int klc_knots, built once: the knots, the switching-point grid, the driver's scratch
        # for f', f'' at them (None: CurvatureKnots or a count the driver does not take, the KLC built in Python)
        self._even = None
        if type(klc_knots) is int and 2 <= klc_knots <= MAX_KNOTS:
            # and the driver's output buffers of such a plan: views of one planner buffer (_out_views), which every
            # plan copies once (a plan keeps its copy: the checkpoints, the KLC; TVPPlan.__getattr__)
            self._out = np.empty(_out_layout(klc_knots, robot.dof)[3])
            self._even = (_even_knots(klc_knots), self._grid(klc_knots), *self._knot_buffers(klc_knots))
        # the driver's rows of the knots it inserts (C_GROWN): s, ṡ_max, q, f', f'' (none without even knots)
        self._grow = np.empty((klc_knots + _MAX_PEAK_KNOTS if self._even is not None else 0, 2 + 3 * robot.dof))
        self._bind()

    def _bind(self):
        """The views of the planner's buffers (in __init__, and again after unpickling or a deep copy, which copy a view
        as an array of its own): memoryviews of the driver state, its template, the first dense round's outcome and the
        lowering rows (read and written as Python floats); the driver's output buffers of an even-knot plan, views of
        ``_out`` (:func:`_out_views`), appended to ``_even``."""
        self._stv, self._st0v = memoryview(self._st), memoryview(self._st0)
        self._goutv, self._eventsv = memoryview(self._gout), memoryview(self._scratch[2])
        if self._even is not None:
            self._outv = memoryview(self._out)  # (a plan's copy: bytearray(self._outv), no numpy call)
            n = self.klc_knots
            self._even = (*self._even[:4], *_out_views(self._out, n, self._dof), n)

    _VIEWS = ("_stv", "_st0v", "_goutv", "_eventsv", "_outv")  # the memoryviews (no pickle): rebuilt by _bind

    def __getstate__(self):
        state = self.__dict__.copy()
        for name in self._VIEWS:
            state.pop(name, None)  # (_outv: even knots only)
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._bind()

    def _knot_buffers(self, n):
        """The driver's scratch for f', f'' at n knots ((n, dof) each; the planner's, reused by every plan)."""
        b = self._kbuf.get(n)
        if b is None:
            b = self._kbuf[n] = (np.empty((n, self._dof)), np.empty((n, self._dof)))
        return b

    def _grid(self, nk):
        """The switching-point grid of even KLC knots (np.linspace, _GRID_PER_INTERVAL per interval), built once."""
        g = self._grids.get(nk)
        if g is None:  # np.linspace(0, 1, n) as numpy computes it (arange × 1/(n − 1), last point 1), at a tenth of its cost
            n = max(nk - 1, 1) * _GRID_PER_INTERVAL + 1
            g = self._grids[nk] = np.arange(n, dtype=float) * (1.0 / (n - 1))  # a kernel input, never written
            g[-1] = 1.0
        return g

    def plan(self, path, sd0: float = 0.0, sdf: float = 0.0, *, sd_max: float | None = None) -> TVPPlan:
        """The TVP along ``path`` from ṡ(0) = sd0 to ṡ(t_f) = sdf [1/s] (see :func:`plan_segment`).

        ``sd_max``: this plan's path-speed cap [1/s] (as plan_segment's; default None: the planner's own,
        ``TVPPlanner(sd_max=)``). The cap is a per-plan input — nothing the planner builds depends on it — so one
        planner serves pieces of different caps (the motion stage's v/‖p'‖ per piece) with the same plans as a
        planner built with that cap.

        The thesis' planner runs as one compiled driver (:func:`._driver.plan`), with the path and the dynamics
        evaluated inside it where both have compiled kernels; Python validates, answers the driver's requests
        (path points of other paths, the KLC of other knots, ``boundary_slopes``, error messages) and builds the plan."""
        vmax = self.sd_max if sd_max is None else _speed_cap(sd_max)  # the value, or PlanningError naming sd_max
        sd0 = _boundary_speed("sd0", sd0)
        sdf = _boundary_speed("sdf", sdf)
        kind = type(path)
        if kind not in _SEGMENT_TYPES:
            if isinstance(path, _Segment):
                _SEGMENT_TYPES.add(kind)
            else:
                if not callable(getattr(path, "evaluate", None)):
                    raise PlanningError(f"path must have dof and evaluate(s) -> (q, f', f''), got "
                                        f"{type(path).__name__}")
                path = _CheckedPath(path)  # a user path: every evaluate checked (shapes, finite), PathError naming it
        if getattr(path, "dof", None) != self._dof:
            robot = self.robot
            raise PlanningError(f"path has dof {getattr(path, 'dof', None)}, robot {robot.name} has {robot.dof}")
        if getattr(path, "robot", None) is not self.robot:  # not checked against this robot's joint range (a JointLine
            # built without robot=): checked here — planned through a joint stop before (user trial 3, F11)
            if isinstance(path, _CheckedPath):
                check_range_sampled(path, self.robot, f"path {type(path._path).__name__}")
            else:
                path.check_range(self.robot)
        return self._run(path, sd0, sdf, vmax)

    def _plan_valid(self, path, sd0, sdf, sd_max):
        """:meth:`plan` for a caller whose inputs are valid by construction (pitom.motion's pieces): ``path`` a
        pitom.path Segment of the robot's dof, ``sd0``, ``sdf`` floats ≥ 0, ``sd_max`` a float > 0 or inf. The
        boundary speeds are read as :meth:`plan` reads them (below SPEED_FLOOR: rest; anything else than a finite
        float ≥ 0: its PlanningError); the same plan as ``plan(path, sd0, sdf, sd_max=sd_max)``
        (tests/planning/test_plan_valid.py)."""
        return self._run(path, _boundary_speed("sd0", sd0), _boundary_speed("sdf", sdf), sd_max)

    def _run(self, path, sd0, sdf, vmax):
        """:meth:`plan` after its checks: ``sd0``, ``sdf`` as :func:`_boundary_speed` returns them, ``vmax`` this
        plan's sd_max, ``path`` a Segment or a checked user path of the robot's dof."""
        req0, reqf = sd0, sdf
        tau, qd = self.tau, self.qd
        dof = self._dof
        ev = self.evaluator
        ev.count = 0
        D = _driver
        kin = getattr(path, "compiled_args", None)
        kin = kin() if kin is not None else None
        dyn = ev._kargs
        compiled = kin is not None and dyn is not None
        even = self._even if compiled else None
        st, sv = self._st, self._stv  # the driver state (and its memoryview): the options set (TVPPlanner.__init__;
        sv[:] = self._st0v  # st[S_COMPILED] = 1, ST_KNOTS), the boundary speeds and the cap
        sv[_S_SD0] = sd0
        sv[_S_SDF] = sdf
        sv[_S_SD_MAX] = vmax
        tab, f2, events = self._scratch  # the dyn table (4, 6, dof): m, b, d, e, G, f' of the DT points 0, s_a, s_c,
        # 1; f'' of the same points (4, dof); the driver's lowering events — the planner's, rewritten by every plan
        klc = None
        if even is not None:  # all of it in the driver, its outputs in the planner's buffer (_out_views; copied below):
            # the checkpoints cp (s, ṡ, s̈, torque (5.20), cp[:st[S_NCP]] when done), the KLC's values, coef, crit
            knots, xs, kdq, kddq, cp, values, coef, crit, n_jt = even
        else:
            cp = np.empty((6, 3 + dof))  # the checkpoints: s, ṡ, s̈, torque (5.20), cp[:st[S_NCP]] when done
            n_jt = 0
            st[D.S_COMPILED] = compiled
            st[D.S_STAGE] = D.ST_SHAPE
            klc, knots, values, coef, crit, kdq, kddq, xs = self._knots(path, tab, f2, sd0, sdf)
            st[D.S_NCRIT] = crit.size
        if not compiled:
            kin, dyn = _no_kin(dof)
        grow = self._grow
        n_slope = 0
        # the default mode on compiled kernels: the driver and the first dense round in one call (_driver.plan_dense;
        # the round's outcome in gout), the rest of the guarantee, if any, in _guarantee below
        fused = compiled and self.guarantee and _FUSE
        fric = self._fric
        if fused:
            gout = self._gout
            gtail = self._gtail
            k_path = getattr(path, "dense_intervals", 0)  # a sharp bend needs more samples than _DENSE_K (curves.py)
            if k_path > _DENSE_K:
                gtail = (gtail[0], k_path) + gtail[2:]
        while True:
            if fused:  # (gout, the round's k, minimum intervals, sub-samples, margins, free_only, Coulomb, no pose laws)
                code = _plan_dense(st, tab, f2, events, cp, knots, values, coef, crit, kdq, kddq, xs, tau, qd, fric,
                                   grow, *kin, *dyn, *gtail)
            else:
                code = D.plan(st, tab, f2, events, cp, knots, values, coef, crit, kdq, kddq, xs, tau, qd, fric, grow,
                              *kin, *dyn)
            if code == _C_DONE:
                break
            if code == D.C_POINT:  # a path without compiled kernels: the point and its DT here
                s, row = float(st[D.S_NEED_S]), int(st[D.S_NEED_ROW])
                q, dq, ddq = path.evaluate(s)
                d = ev.at(np.float64(s), q, dq, ddq)
                tab[row] = (d.m, d.b, d.d, d.e, d.g, d.dq_ds)
                f2[row] = d.d2q_ds2
                st[D.S_SV + row] = s
                st[D.S_NPATH] += 1
            elif code == D.C_GROWN:  # knots inserted by the driver: the KLC arrays and the grid sized to them
                K, g = int(st[D.S_NK]), grow
                knots, values = g[:K, 0].copy(), g[:K, 1].copy()
                kdq, kddq = g[:K, 2 + dof:2 + 2 * dof].copy(), g[:K, 2 + 2 * dof:].copy()
                coef, crit = np.empty((4, K - 1)), np.empty(2 * (K - 1))
                xs = self._grid(K)
                if not knots.tolist() == xs[:: _GRID_PER_INTERVAL].tolist():  # uneven knots: put them on the grid
                    xs = np.unique(np.concatenate([xs, knots]))
                n_jt = K
            elif code == D.C_KNOTS:  # not in one compiled pass: the KLC and the boundary DTs here
                klc, knots, values, coef, crit, kdq, kddq, xs = self._knots(path, tab, f2, sd0, sdf)
                n_jt = 0
                st[D.S_NCRIT] = crit.size
                st[D.S_STAGE] = D.ST_SHAPE
            elif code == D.C_LOWER:  # boundary_slopes: the lowering and the ramps placed here
                if klc is None:
                    klc = KinematicLimitCurve._from_parts(knots, values, coef, crit[:int(st[D.S_NCRIT])], n_jt)
                n_slope = self._lower(path, klc, tab, xs, st, events, vmax)
            else:
                self._fail(code, path, ev, st, tab, klc, knots, coef, crit, values, n_jt)
        v = sv[_V0:_V1].tolist()  # the slots read here (v[_V_X] = st[S_X])
        ncrit, ncp = sv[_S_NCRIT], sv[_S_NCP]
        packed = None
        if even is not None:  # the planner's output buffer: this plan's copy (the checkpoints, and the KLC arrays
            packed = bytearray(self._outv)  # where the driver did not insert knots, C_GROWN), its views on first
            # access (the bytes of the driver's floats; an array of them on first access, TVPPlan.__getattr__)
            cp = None
            if values is even[5]:
                values = coef = crit = None
                if klc is not None and klc._v is even[5]:  # the KLC the lowering built on the buffer (C_LOWER): the
                    pv, pc, pcr = _klc_views(packed, n_jt, dof)  # same arrays of the plan's copy (review 19)
                    klc = KinematicLimitCurve._from_parts(knots, pv, pc, pcr[:klc._cr.size], klc.path_evaluations)
        if klc is None:  # the driver's KLC: built on first access of plan.klc (the arrays are the plan's; the
            klc = (knots, values, coef, crit, int(ncrit), n_jt)  # critical points crit[:ncrit])
            n_knot_path = n_jt
        else:
            n_knot_path = klc.path_evaluations
        ncp = int(ncp)  # the checkpoints: cp[:ncp]
        # the lowering records are built on first access of plan.report (the driver's rows copied: the scratch is
        # the next plan's), with the dense guarantee's after them, as they happened (_lowerings)
        rows = self._eventsv[:int(v[_V_NEV])].tolist() if v[_V_NEV] else None  # (the rows' floats, a list each)
        dense = None
        if v[_V_STATIC] and self.interior_check:  # the compiled screen of the final tuning saw |e| beyond a limit
            _check_interior_static(_Table(st[D.S_SV:D.S_SV + 4].copy(), tab, self._fric), _shape_at(st, D.S_TUNED), tau,
                                   (ev, path) if self.guarantee else None)
        shv = v[_V_SH:_V_SH + 7]
        region = _REGIONS[int(v[_V_KIND])]
        n_dt = ev.count + int(v[_V_NDT])
        n_path = n_knot_path + int(v[_V_NPATH]) + n_slope
        extra_dt = 0
        vratio = vspeed = math.nan
        if self.guarantee:
            before = ev.count
            thesis = shv  # the thesis plan's shape: the floats of st[S_SH:S_SH + 7]
            first = None
            if fused:  # the first round ran in the driver's call: its outcome (gout, the G_* slots of _driver)
                g = self._goutv.tolist()
                if g[_G_CODE] == 0.0 and g[_G_OK] != 0.0:  # a rescale found (else: round 0 again in _guarantee)
                    if g[_G_SAME] != 0.0:  # accepted as it is (_rounds' test, made in the kernel): the guarantee done
                        ev.count += int(g[_G_NDT])
                        shv, vratio, vspeed, n_extra = g[_G_SH:], g[_G_EST], g[_G_VR], int(g[_G_NPATH])
                        first = False
                    else:  # _rounds goes on from this round
                        first = (gout[_G_SH:].copy(), g[_G_EST], g[_G_VR], int(g[_G_NPATH]), int(g[_G_NDT]))
            if first is not False:
                shv, vratio, vspeed, n_extra = _guarantee(st[_S_SH:_S_SH + 7].copy(), ev, path, tau, qd,
                                                          (tab, f2, st[D.S_SV:D.S_SV + 4]), first)
            extra_dt = ev.count - before
            n_dt += extra_dt
            n_path += n_extra
            if shv[0] < thesis[0] or shv[1] < thesis[1]:
                dense = [(name, old, nw) for old, nw, name in ((thesis[0], shv[0], "sd0"), (thesis[1], shv[1], "sdf"))
                         if nw < old]
            if _same_floats(shv, thesis):  # the thesis plan kept: its times, ramps and checkpoints are the driver's
                # (the driver's final stage computed them from this shape, st[S_SH:S_SH + 7])
                t_a, t_c, t_f, a1, a2 = v[_V_TA:_V_A2 + 1]
            else:  # the times of the new shape; its checkpoints (5.20) on first access, from a copy of the dyn table
                t_a, t_c, t_f, a1, a2 = _times(shv, region)
                cp = (tab.copy(), shv[0], shv[1], a1, a2, shv[4], shv[5], shv[6])
        else:  # as the driver computed them
            t_a, t_c, t_f, a1, a2 = v[_V_TA:_V_A2 + 1]
        sd0, sdf, _, _, vc, s_a, s_c = shv
        tau_ro, qd_ro = self._limits_ro
        # the frozen TVPPlan (the counters ints, the ratios floats already); klc, checkpoint_* and report are built
        # on first access (TVPPlan.__getattr__; cp made read-only there), the counters in PlanReport's field order
        counts = (n_dt, extra_dt, n_knot_path, n_path, () if rows is None and dense is None else [rows, dense],
                  region, _CASES[int(v[_V_CASE])],
                  self.guarantee, vratio, vspeed)
        fields = {
            "duration": t_f, "t_a": t_a, "t_c": t_c, "t_f": t_f, "s_a": s_a, "s_c": s_c, "sd0": sd0, "sdf": sdf,
            "sd0_requested": req0, "sdf_requested": reqf, "sd_cruise": vc, "sdd_start": a1, "sdd_end": a2,
            "tau_limit": tau_ro, "qd_limit": qd_ro, "_lazy": (cp, ncp, klc, counts, packed)}
        if type(klc) is not tuple:  # a KinematicLimitCurve built in Python (not the driver's arrays)
            fields["klc"] = klc
        plan = _new(TVPPlan)  # TVPPlan(**fields) without a frozen dataclass's 21 __setattr__ calls (the same
        _setattr(plan, "__dict__", fields)  # instance: every field set once, frozen afterwards)
        return plan

    def _knots(self, path, tab, f2, sd0, sdf):
        """The KLC (:func:`.klc.build_klc`) and the boundary DTs into rows 0 and 3 of the dyn table, with the
        boundary states checked (PlanningError naming them); the driver's KLC arrays and switching-point grid."""
        klc, samples = build_klc(path, self.qd, self.klc_knots)
        ev = self.evaluator
        for row, s, where, rest in ((0, 0.0, "segment start", sd0 == 0.0), (3, 1.0, "segment end", sdf == 0.0)):
            q, dq, ddq = samples[s]
            dy = ev.at(np.float64(s), q, dq, ddq)  # one DT each
            if not _core.state_feasible(dy.m, dy.b, dy.d, dy.e, dy.g, self.tau, rest):  # compiled screen
                check_state_feasible(dy, self.tau, where, at_rest=rest)  # raises with its message
                raise AssertionError("state_feasible disagrees with check_state_feasible")  # pragma: no cover
            tab[row] = (dy.m, dy.b, dy.d, dy.e, dy.g, dy.dq_ds)
            f2[row] = dy.d2q_ds2
        ks, kd, kdd = samples["knots"]
        xs = self._grid(len(klc.knots))
        if not klc.knots.tolist() == xs[:: _GRID_PER_INTERVAL].tolist():  # uneven knots: put them on the grid
            xs = np.unique(np.concatenate([xs, klc.knots]))
        kd, kdd = (np.array(a, dtype=float) for a in (kd, kdd))  # writable, contiguous: kernel inputs
        return klc, klc._k, klc._v, klc._c, klc._cr, kd, kdd, xs

    def _lower(self, path, klc, tab, xs, st, events, vmax):
        """``boundary_slopes``: the boundary speeds as far as a shape exists (:func:`._lower.lower`, as the driver
        does without it: sd_max, the KLC (5.7), (5.8), (5.11)/(5.13), the back-off, each lowering an event row), then
        the ramps placed by the predicted torque along them (2 more DT); the shape and caps into the driver state.
        Returns the extra path evaluations (2). ``vmax``: this plan's sd_max."""
        D = _driver
        tau = self.tau
        bt = tab[0::3, :4].copy()  # (2, 4, dof): m, b, d, e at s = 0 and 1 (rows 0, 3 of the dyn table)
        k2 = _core.klc_grid(xs, klc._k, klc._c)
        code, nev, sd0, sdf, out, side, reason, rs = _lowerk.lower(
            float(st[D.S_SD0]), float(st[D.S_SDF]), vmax, float(klc._v[0]), float(klc._v[-1]), bt, tau, xs, *k2, klc._k,
            klc._c, klc._cr, BERNSTEIN, st[D.S_BACK_OFF] != 0.0, events, int(st[D.S_NEV]))
        st[D.S_NEV] = nev
        if code != _lowerk.L_OK:
            self._lower_error(code, side, reason, rs, _boundary_static(st[D.S_SV:D.S_SV + 4], tab, tau))
        a1, a2, v, s_a, s_c, kind = out.tolist()
        sh = _Shape(sd0, sdf, a1, a2, v, s_a, s_c, _REGIONS[int(kind)])
        pl = _Planner(tau, klc, bt, vmax, xs, k2)
        ev = self.evaluator
        dyn0, dyn1 = (PathDynamics(np.float64(s), None, tab[r, 5].copy(), None, *tab[r, :5].copy())
                      for r, s in ((0, 0.0), (3, 1.0)))
        dyn0h, dyn1h = _dyn_at(ev, path, [_SLOPE_STEP, 1.0 - _SLOPE_STEP])
        pred2 = _SlopePredictor(dyn0, dyn0h, dyn1h, dyn1, ev)
        alt = pl.predict_ramps_along(sh, sd0, sdf, pred2)
        if alt is not sh and _predicted_duration(alt, pl, tau, pred2) < _predicted_duration(sh, pl, tau, pred2):
            sh = alt
        else:
            pl.cap = [None, None]
        st[D.S_STAGE] = D.ST_TUNE
        st[D.S_SD0], st[D.S_SDF] = sd0, sdf
        st[D.S_SH:D.S_SH + 7] = _shape_vec(sh)
        st[D.S_KIND] = _REGIONS.index(sh.region)
        st[D.S_CAP0], st[D.S_CAP1] = (np.nan if c is None else c for c in pl.cap)
        return 2

    def _lower_error(self, code, side, reason, rs, cause=""):
        """The PlanningError of a failed lowering (:func:`._lower.lower`'s status, the side and the shape's failure);
        ``cause``: what the boundary DTs show (:func:`_boundary_static`), appended to the message at rest."""
        why = _reason(reason, rs)
        if code == _lowerk.L_AT_REST:
            raise PlanningError(f"no TVP exists along this segment: {why} even at rest{cause}")
        if code == _lowerk.L_SIDE_ZERO:
            raise PlanningError(f"no TVP exists along this segment: {why} even with {('sd0', 'sdf')[side]} = 0 "
                                f"(torque limits {self.tau}, velocity limits {self.qd})")
        raise AssertionError(f"the lowering ended without a shape ({why})")  # pragma: no cover

    def _fail(self, code, path, ev, st, tab, klc, knots, coef, crit, values, n_jt):
        """Raise the typed error of a driver status (the messages live here)."""
        D = _driver
        sh = _shape_at(st, D.S_SH)
        if code == D.C_ERR_PATH:  # the compiled path or DT failed at s: the same evaluation here raises its message
            s = float(st[D.S_ERR_S])
            q, dq, ddq = path.evaluate(s)
            ev.at(np.float64(s), q, dq, ddq)
            raise AssertionError(f"the compiled evaluation failed at s = {s} but the path evaluates")  # pragma: no cover
        if code == D.C_ERR_LOWER:
            self._lower_error(*(int(x) for x in st[D.S_LERR:D.S_LERR + 3]), float(st[D.S_LERR + 3]),
                              _boundary_static(st[D.S_SV:D.S_SV + 4], tab, self.tau))
        if code == D.C_ERR_SA:
            raise PlanningError(f"tuning (5.25)-(5.27) found no scale at the switching point s = "
                                f"{st[D.S_SH0 + _core.I_SA]:.6g}: gravity and friction alone exceed a torque limit there")
        if code in (D.C_ERR_SCALE, D.C_ERR_PREDICT_SCALE):
            _raise_no_scale(sh)
        if code == D.C_ERR_DEGENERATE:
            _phase_times(sh)  # raises: a degenerate plan
        if code == D.C_ERR_KNOT_SPEED:
            if self.interior_check and st[D.S_STATIC]:
                _check_interior_static(_Table(st[D.S_SV:D.S_SV + 4].copy(), tab, self._fric), _shape_at(st, D.S_TUNED),
                                       self.tau, (ev, path) if self.guarantee else None)
            raise PlanningError("no rescaling of the TVP keeps the joint speed between the KLC knots within q_max "
                                "and the torque at the switching points within the limits")
        raise AssertionError(f"driver status {code} not handled")  # pragma: no cover


def _no_kin(dof):
    """Empty kernel arguments of the driver's types (a path or robot without compiled kernels): (path, dynamics)."""
    got = _NO_KIN.get(dof)
    if got is None:
        got = _NO_KIN[dof] = ((np.zeros(0, np.int64), np.zeros(0), np.zeros(0), np.zeros(0), np.zeros((0, dof))),
                              (np.zeros(0, np.int64), np.zeros(0), np.zeros((4, 0))))
    return got


_NO_KIN: dict = {}  # dof -> the empty arguments of _no_kin (never written)


def _shape_at(st, at, region=RegionType.OTHER) -> _Shape:
    """The shape stored at st[at : at + 7] (the I_* order of _core)."""
    sd0, sdf, a1, a2, v, s_a, s_c = st[at:at + 7].tolist()
    return _Shape(sd0, sdf, a1, a2, v, s_a, s_c, region)


def _reason(code, s):
    """The text of a shape failure (_core.F_*; ``s`` the grid point of a (5.13) failure)."""
    return f"KLC below lambdaDLC at s = {s:.4g} (5.13)" if code == _core.F_LAMBDA else _SHAPE_REASONS[code]


def _event_notes(events, n, lowered):
    """The driver's lowering events (rows of ``events``, kinds _driver.E_* and _lower.E_*, in the order they
    happened; an array, or a list of the rows as lists) as :class:`Lowering` records."""
    D, L = _driver, _lowerk
    for row in events[:n].tolist() if isinstance(events, np.ndarray) else events[:n]:
        kind, o0, n0, of, nf, x, y, z = row
        kind = int(kind)
        if kind >= L.E_SD_MAX:  # the boundary-speed lowering (_lower.lower)
            if kind in (L.E_BOTH, L.E_BOTH_NC, L.E_BACK_OFF):
                msg = f"sd0 and sdf lowered from {o0:.9g}, {of:.9g} to {n0:.9g}, {nf:.9g} 1/s: "
                if kind == L.E_BACK_OFF:
                    _note(lowered, "sd0 and sdf", (o0, of), (n0, nf), "back-off from rest",
                          msg + f"the shape there goes through rest (predicted {x:.6g} s), {y:.6g} s at the factor "
                          f"{z:.6g}")
                else:
                    why = _reason(int(x), y)
                    _note(lowered, "sd0 and sdf", (o0, of), (n0, nf), why, msg + why + (
                        " (lowering one side at a time did not converge)" if kind == L.E_BOTH_NC else ""))
                continue
            name = ("sd0", "sdf")[int(x)]
            if kind == L.E_SD_MAX:
                _note(lowered, name, o0, n0, "sd_max", f"{name} lowered from {o0:.9g} to sd_max {n0:.9g} 1/s")
            elif kind == L.E_KLC:
                _note(lowered, name, o0, n0, "KLC (5.7)", f"{name} lowered from {o0:.9g} to the KLC {n0:.9g} 1/s (5.7)")
            elif kind == L.E_ACC:
                _note(lowered, name, o0, n0, "no torque-feasible acceleration (5.8)",
                      f"{name} lowered from {o0:.9g} to {n0:.9g} 1/s: no torque-feasible acceleration (5.8)")
            elif kind == L.E_SIDE:
                why = _reason(int(y), z)
                _note(lowered, name, o0, n0, why, f"{name} lowered from {o0:.9g} to {n0:.9g} 1/s: {why}")
            else:  # E_RAISE
                _note(lowered, name, o0, n0, "raised back",
                      f"{name} raised back from {o0:.9g} to {n0:.9g} 1/s (bisection towards the {y:.9g} 1/s "
                      f"that entered the (5.11)/(5.13) lowering, as far as a TVP exists)")
            continue
        if kind == D.E_KNOT_CRUISE:
            _note(lowered, "cruise", o0, n0, "joint speed between the KLC knots (5.5)",
                  f"cruise speed lowered from {o0:.9g} to {n0:.9g} 1/s: joint speed between the KLC knots "
                  "(5.5), bounded by the Hermite of f'")
            continue
        lam = x
        for name, old, new in (("sd0", o0, n0), ("sdf", of, nf)):
            if not new < old:
                continue
            a, b = _distinct(old, new)
            if kind == D.E_FREE_SA:
                _note(lowered, name, old, new, "free-boundary tuning (5.25)",
                      f"{name} lowered from {a} to {b} 1/s by free-boundary tuning (5.25) at s_a, lambda = {lam:.9g}")
            elif kind == D.E_FREE:
                _note(lowered, name, old, new, "free-boundary tuning (5.25)",
                      f"{name} lowered from {a} to {b} 1/s by free-boundary tuning (5.25), lambda = {lam:.9g}")
            else:
                _note(lowered, name, old, new, "joint speed between the KLC knots (5.5)",
                      f"{name} lowered from {a} to {b} 1/s: joint speed between the KLC knots (5.5), lambda = {lam:.9g}")


_new, _setattr = object.__new__, object.__setattr__  # (bound once: TVPPlanner._run's plan object)
_SEGMENT_TYPES: set = set()  # the pitom.path Segment classes met (an isinstance of the ABC costs a microsecond)
_SHARED = object()  # TVPPlanner(evaluator=_SHARED): the per-robot evaluator plan_segment uses (50 µs to build)


def _frozen_copy(a):
    c = a.copy()
    c.setflags(write=False)
    return c


def _check_robot(robot, who="plan_segment"):
    if not all(hasattr(robot, a) for a in ("limits", "dof", "model", "drive")):  # what the planner reads
        raise PlanningError(f"{who}: robot must be a pitom Robot (load_robot(...)), got {type(robot).__name__}")


def plan_segment(
    robot,
    path,
    sd0: float = 0.0,
    sdf: float = 0.0,
    *,
    torque_scale: float = 1.0,
    klc_knots: int | CurvatureKnots = 5,
    mode: PlannerMode | None = None,
    verify: bool | None = None,
    tuning: TuningMode = TuningMode.SEQUENTIAL,
    predict_ramps: bool = True,
    interior_check: bool = True,
    boundary_slopes: bool = False,
    sd_max: float = math.inf,
    **unknown,
) -> TVPPlan:
    """Plan the near time-optimal TVP s(t) along ``path`` from ṡ(0) = sd0 to ṡ(t_f) = sdf [1/s].

    The one-call form of :class:`TVPPlanner`: one planner per robot and option set is built on first use and
    reused (a Robot is immutable), so the options are validated once.

    Parameters
    ----------
    robot : :class:`pitom.robot.Robot` (limits qd_max [rad/s], tau_max [N·m], link side).
    path : any object with ``dof`` and ``evaluate(s) -> (q, f', f'')`` for s ∈ [0, 1].
    sd0, sdf : requested boundary path speeds (≥ 0) [1/s]; lowered (never raised) when infeasible.
    torque_scale : fraction of tau_max to plan with, in (0, 1] (the seed used 0.8 on the real robot).
    klc_knots : int n ≥ 2 — n evenly spaced KLC knots (default 5, as in the seed's experiment) — or
        :class:`CurvatureKnots`.
    mode : :class:`PlannerMode` — GUARANTEED (default: dense joint speed ≤ limit, torque ≤ 1.005 × limit on
        any sampling) or THESIS (the seed's budget planner alone, ≤ 4 DT).
    verify : the former name of the choice (True ≡ GUARANTEED, False ≡ THESIS); give at most one of the two.
    tuning : :class:`TuningMode` — SEQUENTIAL (default: s_a tuned first, then the last ramp
        placed from the tuned cruise speed with the end's extreme acceleration and tuned; docs/planning.md 1.6) or
        SIMULTANEOUS (both switching points pinned at once, the seed read literally).
    predict_ramps : narrow the initial ramp accelerations with the dynamics interpolated linearly between
        the two boundary DTs, kept only if the predicted tuned duration is shorter (no extra DT).
    interior_check : also bound the torque predicted inside every phase from the DTs in the tuning (no DT).
    boundary_slopes : beyond the 4-DT budget — 2 more DT at s = 1e-4 and 1 − 1e-4 give the slopes of the
        dynamic terms at the boundaries; the ramps are then capped so the torque predicted along each whole
        ramp (cubic Hermite) is within the limits (≤ 6 DT). Needs predict_ramps.
    sd_max : a cap on the path speed [1/s], > 0 (default inf: none): the plan has ṡ ≤ sd_max everywhere, in
        both modes. The limit curve becomes min(KLC, sd_max): the cruise is at most sd_max, and boundary
        requests above it are lowered to it (reported in ``lowered``). A programmed TCP speed v [m/s] on a
        Cartesian segment is sd_max = v / ‖p'‖ (p' = dp/ds, constant on a line).

    Raises
    ------
    PlanningError : bad arguments, or no feasible TVP (e.g. gravity alone beyond a torque limit).
    PathError : the path returns non-finite values or a zero tangent at a KLC knot.
    """
    if unknown:
        raise PlanningError(f"plan_segment: unknown keyword argument(s) {', '.join(sorted(unknown))} (allowed: "
                            "torque_scale, klc_knots, mode, verify, tuning, predict_ramps, interior_check, "
                            "boundary_slopes, sd_max)")
    # sd_max is no planner option: a per-plan input of TVPPlanner.plan (the motion stage's caps differ per piece);
    # checked here, as None (TVPPlanner.plan's "the planner's own") is no cap of plan_segment
    if type(sd_max) is not float or not sd_max > 0.0:  # a float > 0 (inf included) as it is, else checked
        sd_max = _speed_cap(sd_max)
    last = _LAST
    # the planner of the previous call with the very option objects of that call (the common case: the defaults, or
    # the caller's same values): identical objects are of the same types and equal, so the planner the test below
    # picks (the options of _LAST are hashable, and the robot still has the limits objects it was built from)
    o = last[1]
    if (robot is last[0] and torque_scale is o[0] and klc_knots is o[1] and mode is o[2] and verify is o[3]
            and tuning is o[4] and predict_ramps is o[5] and interior_check is o[6] and boundary_slopes is o[7]):
        planner = last[2]
        lim = robot.limits
        if planner._limits_src is lim and planner._qd_src is lim.qd_max and planner._tau_src is lim.tau_max:
            return planner.plan(path, sd0, sdf, sd_max=sd_max)
    opts = (torque_scale, klc_knots, mode, verify, tuning, predict_ramps, interior_check, boundary_slopes)
    # the planner of the previous call (a sequence of segments) if the options are the same: of the same types
    # (True == 1 must not reuse the planner of 1; as the key of _PLANNERS), then every value identical, else equal
    # (the tuple comparison is identity, else ==, per element). The types first: == of an array option against
    # the previous float is an array, whose truth value raised ValueError instead of the option's PlanningError
    # (review 10). _LAST holds hashable options only (below), so no == here is one of arrays.
    if robot is last[0] and tuple(map(type, opts)) == last[3] and opts == last[1] and _limits_current(last[2], robot):
        return last[2].plan(path, sd0, sdf, sd_max=sd_max)
    return _planner_for(robot, opts).plan(path, sd0, sdf, sd_max=sd_max)


def _default_planner(robot, torque_scale, klc_knots):
    """The planner :func:`plan_segment` uses for ``robot`` with ``torque_scale``, ``klc_knots`` and its other options
    at their defaults (the same cached object; PlanningError for bad ones). pitom.motion keeps it per speed fraction
    and knot count and plans its pieces with :meth:`TVPPlanner._plan_valid`."""
    return _planner_for(robot, (torque_scale, klc_knots, None, None, TuningMode.SEQUENTIAL, True, True, False))


def _planner_for(robot, opts):
    """plan_segment's planner for ``robot`` and the option tuple ``opts`` (torque_scale, klc_knots, mode, verify,
    tuning, predict_ramps, interior_check, boundary_slopes): cached per robot while the robot keeps the limits
    objects it was built from; built (the options validated) otherwise."""
    key = (opts, tuple(map(type, opts)))  # the types too: True == 1 must not reuse the planner of 1
    try:
        planner = _PLANNERS[robot][key]
        if not _limits_current(planner, robot):
            raise KeyError(key)
    except (KeyError, TypeError):  # not built yet; or a robot or option that is no cache key (validated below)
        _check_robot(robot)
        torque_scale, klc_knots, mode, verify, tuning, predict_ramps, interior_check, boundary_slopes = opts
        planner = TVPPlanner(robot, torque_scale=torque_scale, klc_knots=klc_knots, mode=mode, verify=verify,
                             tuning=tuning, predict_ramps=predict_ramps, interior_check=interior_check,
                             boundary_slopes=boundary_slopes, evaluator=_SHARED)
        try:
            per_robot = _PLANNERS.setdefault(robot, {})
            if len(per_robot) >= _MAX_PLANNERS:
                per_robot.clear()
            per_robot[key] = planner
        except TypeError:  # an option that is no dict key (it passed validation, so it is a valid value)
            pass
    try:  # a hashable option set only: an unhashable one (a 0-d array torque_scale, valid) may be changed in place
        hash(opts)  # between calls, and the identity test above then reused the planner of its old value (review 10)
        _LAST[:] = (robot, opts, planner, key[1])
    except TypeError:
        _LAST[:] = (None, _NO_OPTS, None, None)
    return planner


def _limits_current(planner, robot):
    """Whether ``robot`` still has the limits objects ``planner`` was built from (a Robot is immutable; a robot-like
    view may replace its limits between calls: pitom.motion's MoveJ speed fractions, review 5)."""
    lim = robot.limits
    return planner._limits_src is lim and planner._qd_src is lim.qd_max and planner._tau_src is lim.tau_max


# plan_segment's planners: robot -> {options: TVPPlanner}, reused while the robot still has the limits objects the
# planner was built from (_limits_current); like evaluator_for's evaluator, not to be shared between threads
_PLANNERS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
_MAX_PLANNERS = 32  # option sets kept per robot
# plan_segment's previous (robot, options, planner): a repeated call skips the key and the weak-dict lookup. It
# holds the robot, as the cached planner (a value of _PLANNERS) does anyway.
_NO_OPTS = (object(),) * 8  # the options of no call (_LAST before the first plan_segment and after an unhashable one)
_LAST: list = [None, _NO_OPTS, None, None]  # robot, options, planner, the options' types




def _check_interior_static(table, sh: _Shape, tau, exact=None):
    """Raise PlanningError where the velocity-independent torque e_i(s) = G_i + Coulomb_i of (5.4) alone
    exceeds τ_max,i inside the segment and the planned motion does not cancel it: predicted (no DT) at 63
    even s, with the plan's own ṡ, s̈ there (a Coulomb jump at a joint reversal is seen at the grid
    points beside it).

    Lowering speeds cannot help at such an s (ṡ, s̈ -> 0 leaves τ -> e), and the tuning's rescaling at the
    switching points does not see it: planar2 with torque scale 0.7 returned 1.29 × the limit on dense
    samples without this check. A point with |e_i| > τ_max,i whose predicted torque m s̈ + b ṡ² + d ṡ + e
    is within the limit is not an error (the acceleration carries the excess; boundary states with
    ṡ > 0 do so routinely). The boundaries themselves are checked exactly by check_state_feasible.

    ``exact`` = (evaluator, path): the points the predictor flags are evaluated (one DT each) and only an excess
    the exact (5.4) confirms is raised — the default mode, whose dense guarantee checks the plan afterwards anyway.
    The 4-point predictor is off by 15–140 % of e on a curved Bézier against gravity, and refused segments that
    TOPP-RA and the planner without this check plan within the limits (user trial 3, F7). Without it (the thesis
    mode: no DT beyond its four) the prediction decides, and the message says it is one."""
    s = _STATIC_GRID
    x, vall, invl = _core.pred_nodes(table.sv, table.tab, _USE_ALL)  # the tuning's 4-point predictor
    tm, tb, td, te = _core.pred_at(x, vall, invl, table.fric, s)
    r_e = np.abs(te) / tau
    if not (r_e > 1.0 + 1e-9).any():
        return
    # the plan's ṡ², s̈ at s: first ramp, cruise, last ramp (5.14)
    ramp1, ramp2 = s < sh.s_a, s > sh.s_c
    u = np.where(ramp1, sh.sd0**2 + 2 * sh.a1 * s, np.where(ramp2, sh.sdf**2 - 2 * sh.a2 * (1.0 - s), sh.v**2))
    sdd = np.where(ramp1, sh.a1, np.where(ramp2, sh.a2, 0.0))[:, None]
    u = np.maximum(u, 0.0)[:, None]
    tq = tm * sdd + tb * u + td * np.sqrt(u) + te
    bad = (r_e > 1.0 + 1e-9) & (np.abs(tq) > tau * (1.0 + 1e-9))
    how = "predicted"
    if bad.any() and exact is not None:  # the flagged points evaluated: only a confirmed excess is raised
        ev, path = exact
        rows = np.flatnonzero(bad.any(axis=1))
        s, u, sdd = s[rows], u[rows], sdd[rows]
        q, dq, ddq = path.evaluate(s)
        d = ev.at(s, q, dq, ddq)
        te = np.asarray(d.e).reshape(s.size, -1)
        tq = np.asarray(d.m).reshape(te.shape) * sdd + np.asarray(d.b).reshape(te.shape) * u \
            + np.asarray(d.d).reshape(te.shape) * np.sqrt(u) + te
        r_e = np.abs(te) / tau
        bad = (r_e > 1.0 + 1e-9) & (np.abs(tq) > tau * (1.0 + 1e-9))
        how = "evaluated"
    if bad.any():
        k, j = np.unravel_index(int(np.argmax(np.where(bad, r_e, 0.0))), r_e.shape)
        needs = "needs" if how == "evaluated" else "is predicted to need"
        raise PlanningError(
            f"gravity and Coulomb friction alone (e of 5.4, {how}) exceed the torque limit inside the segment: "
            f"joint {j + 1} {needs} |e| = {abs(te[k, j]):.6g} N·m at s = {s[k]:.4g} against the limit {tau[j]:.6g} "
            f"N·m ({r_e[k, j]:.3g} x), and the planned motion there {needs} {abs(tq[k, j]):.6g} N·m "
            "(lowering the speeds leaves the torque at e)"
        )

def _dyn_at(ev, path, pts):
    """One DT per point of ``pts`` (one batched path evaluation); a list of single-point PathDynamics."""
    qs, dqs, ddqs = path.evaluate(np.array(pts, dtype=float))
    d = ev.at(np.array(pts, dtype=float), qs, dqs, ddqs)
    fields = (d.q, d.dq_ds, d.d2q_ds2, d.m, d.b, d.d, d.e, d.g)
    return [PathDynamics(np.float64(x), *(np.asarray(a)[k] for a in fields)) for k, x in enumerate(pts)]


def _ramp_cap(pred, tau, u_from, V, a, first, iters=30):
    """Largest |a'| ≤ |a| (same sign) at which the predicted torque along the ramp between ṡ² = u_from
    (at its boundary) and ṡ² = V (at its switching point) is within the limits, or None if a itself is;
    ramp 1 (first) starts at s = 0, ramp 2 ends at s = 1. Bisection; no DT."""
    rho = np.arange(1, _INTERIOR + 2) / (_INTERIOR + 1)  # ρ = 1: the switching point

    def ok(acc):
        x = (V - u_from) / (2 * acc)  # ramp length
        if not 0 < x <= 1:
            return False
        s = rho * x if first else 1.0 - rho * x
        m, b, d, e = pred.terms(s)
        u = (u_from + rho * (V - u_from))[:, None]
        tq = m * acc + b * u + d * np.sqrt(np.maximum(u, 0.0)) + e
        return bool(np.all(np.abs(tq) <= tau * (1 + 1e-12)))

    if ok(a):
        return None
    k_lo = (V - u_from) / (2 * a)  # ramp over the whole segment
    if not 0 < k_lo < 1 or not ok(k_lo * a):
        return None
    lo, hi = k_lo, 1.0
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid * a) else (lo, mid)
    return lo * a

def _predicted_duration(sh, pl, tau, pred):
    """t_f after the simultaneous tuning (5.20)–(5.27) with dynamics predicted by the :class:`_SlopePredictor`
    ``pred`` (no DT), which also gives the interior rows of every phase (as the tuning's own check). Without a
    predictor (m, b, d, e interpolated linearly between the boundary DTs): :func:`_core.predicted_duration`."""
    shv = _shape_vec(sh)
    b0, b1 = pl._bterms
    e2 = np.empty((0, tau.size))
    mA, mC = (np.array(pred.terms(np.array([x])))[:, 0] for x in (sh.s_a, sh.s_c))  # (4, dof) each
    terms = np.array([b0, mA, mC, b1])
    s, u, sdd, ph, rho = _core.interior_samples(shv, np.ones(3, dtype=np.bool_), pred.reversals(), _RHO_EVEN)
    case = _core.T_ERROR
    if s.size:
        m, b, d, e = pred.terms(s)
        fP, fQ, fR = _core.free_rows(m, b, d, e, u, sdd)
        iA, iB, iC, ial, ibe = _core.fixed_rows(m, b, d, e, ph, rho, shv)
        case, out, _ = _core.tune_rows(shv, terms, tau, fP, fQ, fR, iA, iB, iC, ial, ibe)
    if case == _core.T_ERROR:  # no rescaling meets the predicted rows: the exact rows alone decide
        case, out, _ = _core.tune_rows(shv, terms, tau, e2, e2, e2, e2, e2, e2, e2, e2)
    if case == _core.T_ERROR:
        _raise_no_scale(sh)
    return _phase_times(_Shape(*out.tolist(), sh.region))[2]


_SLOPE_STEP = 1e-4  # the difference step in s of boundary_slopes




class _SlopePredictor:
    """m, b, G, f' of (5.4) as cubic Hermite polynomials on [0, 1] from their values and slopes at the two
    boundaries (the slopes by a forward / backward difference with one more DT at s = h and 1 − h); d and the
    Coulomb part of e follow from the predicted f' (pitom's addition; ``boundary_slopes=True``).

    Places the ramps before any switching-point DT: the boundary values alone (linear interpolation) miss
    the curvature of gravity along long segments."""

    def __init__(self, d0, d0h, d1h, d1, ev: DynamicsEvaluator):
        h0, h1 = float(d0h.s) - float(d0.s), float(d1.s) - float(d1h.s)
        names = ("m", "b", "g", "dq_ds")
        self._v = [(getattr(d0, f), getattr(d1, f)) for f in names]
        self._dv = [((getattr(d0h, f) - getattr(d0, f)) / h0, (getattr(d1, f) - getattr(d1h, f)) / h1) for f in names]
        self._ev = ev
        self._rev = None

    def _fields(self, s):
        t = np.asarray(s, dtype=float)[:, None]
        h00, h10 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t  # cubic Hermite basis on [0, 1]
        h01, h11 = -2 * t**3 + 3 * t**2, t**3 - t**2
        return [h00 * v0 + h10 * s0 + h01 * v1 + h11 * s1 for (v0, v1), (s0, s1) in zip(self._v, self._dv)]

    def terms(self, s):
        """Predicted (m, b, d, e) at s (N,), each (N, dof)."""
        m, b, g, dq = self._fields(np.atleast_1d(s))
        d, coul = self._ev.friction_parts(dq)
        return m, b, d, g + coul

    def reversals(self):
        """Every s in (0, 1) where a predicted f'_i changes sign (the Coulomb switch of (5.4)): the sign changes of
        its cubic Hermite, h00 v0 + h10 s0 + h01 v1 + h11 s1 = v0 + s0 t + (3(v1 − v0) − 2s0 − s1) t² +
        (2(v0 − v1) + s0 + s1) t³, found exactly (:func:`._core.poly_sign_changes`)."""
        if self._rev is None:
            (v0, v1), (s0, s1) = self._v[3], self._dv[3]
            c = np.ascontiguousarray(np.stack([v0, s0, 3 * (v1 - v0) - 2 * s0 - s1, 2 * (v0 - v1) + s0 + s1], axis=1),
                                     dtype=float)
            self._rev = _core.poly_sign_changes(c, 0.0, 1.0)
        return self._rev


_CASES = [TuningCase.NONE, TuningCase.FIXED_BOUNDARY, TuningCase.FREE_BOUNDARY]  # the case codes of _core
def _friction(ev):
    """(3, dof): r²f_v, r f_c(+), r f_c(−) of the evaluator, read through its friction_parts (5.4); kept on the
    evaluator (``_planner_fric``) once computed."""
    fr = getattr(ev, "_planner_fric", None)
    if fr is None:
        one = np.ones(ev.robot.dof)
        d, cp = ev.friction_parts(one)
        _, cn = ev.friction_parts(-one)
        fr = ev._planner_fric = np.array([d, cp, cn], dtype=float)  # a kernel input, never written
    return fr


class _Table:
    """The DT points for the kernels: s (4,) and m, b, d, e, G, f' (4, 6, dof) of 0, s_a, s_c, 1, the friction
    coefficients (3, dof); ``static`` is set by the final tuning (compiled screen of the interior check)."""

    __slots__ = ("sv", "tab", "fric", "static")

    def __init__(self, sv, tab, fric):
        self.sv, self.tab, self.fric, self.static = sv, tab, fric, False


def _raise_no_scale(sh: _Shape):
    raise PlanningError(
        "tuning (5.25)-(5.27) found no scale: gravity and friction alone exceed a torque limit at a switching point "
        f"(s = {sh.s_a:.6g}, {sh.s_c:.6g})"
    )


def _phase_times(sh: _Shape):
    """(t_a, t_c, t_f) [s] of :func:`._core.phase_times` (each phase's length over its mean speed; a phase of
    zero length takes no time, whatever its speeds). A phase of positive length at zero mean speed (or a
    non-finite time) is a degenerate plan: PlanningError naming the phase."""
    t_a, t_c, t_f = _core.phase_times(_shape_vec(sh))
    if math.isfinite(t_f):
        return t_a, t_c, t_f
    s_a, s_c, v = float(sh.s_a), float(sh.s_c), float(sh.v)
    times = (t_a, t_c - t_a, t_f - t_c)
    name, length = next((n, x) for n, x, dt in zip(("first ramp", "cruise", "last ramp"), (s_a, s_c - s_a, 1.0 - s_c),
                                                    times) if not math.isfinite(dt))
    raise PlanningError(f"the plan has a zero speed over a finite distance ({name} of length {length:.6g} "
                        f"on s in [{s_a:.6g}, {s_c:.6g}], boundary speeds {float(sh.sd0):.6g}, "
                        f"{float(sh.sdf):.6g}, cruise speed {v:.6g} 1/s)")


def _times(shv, region):
    """(t_a, t_c, t_f, a_1, a_2) of the shape ``shv`` (sd0, sdf, a1, a2, v, s_a, s_c as floats; after the dense
    guarantee): the phase times of the law (5.14) (the kernel :func:`._core.phase_times`) and the two ramps'
    accelerations."""
    sd0, sdf, _, _, v, s_a, s_c = shv
    t_a, t_c, t_f = _phase_times_floats(sd0, sdf, v, s_a, s_c)  # (the kernel _core.phase_times on these floats)
    if not math.isfinite(t_f):
        t_a, t_c, t_f = _phase_times(_Shape(*shv, region))  # raises (a degenerate plan), naming the phase
    a1 = 0.0 if t_a == 0 else (v - sd0) / t_a
    a2 = 0.0 if t_f == t_c else (sdf - v) / (t_f - t_c)
    return t_a, t_c, t_f, a1, a2


def _phase_times_floats(sd0, sdf, v, s_a, s_c):
    """:func:`._core.phase_times` of the shape (sd0, sdf, ·, ·, v, s_a, s_c) in Python floats: each phase's length over
    its mean speed, a phase of zero length no time, inf where its speed is not > 0 — the kernel's operations in its
    order (one addition, product, division each, no fused pair), so its floats, without a kernel call for three
    divisions (tests/path/test_path_stage_lat11.py)."""
    t0 = t1 = t2 = 0.0
    if not s_a <= 0.0:  # (the kernel's "length <= 0: no time", so a NaN length is divided as there)
        speed = 0.5 * (sd0 + v)
        t0 = s_a / speed if speed > 0.0 else math.inf
    length = s_c - s_a
    if not length <= 0.0:
        t1 = length / v if v > 0.0 else math.inf
    length = 1.0 - s_c
    if not length <= 0.0:
        speed = 0.5 * (v + sdf)
        t2 = length / speed if speed > 0.0 else math.inf
    t_c = t0 + t1
    return t0, t_c, t_c + t2


def _same_floats(a, b):
    """Whether the float sequences a and b are the same floats (== and, for zeros, the same sign)."""
    if a != b:
        return False
    if 0.0 not in a:
        return True
    for x, y in zip(a, b):  # (the zeros' signs: a loop, not all() of a generator — the same test, no generator frame)
        if x == 0.0 and math.copysign(1.0, x) != math.copysign(1.0, y):
            return False
    return True


def _lowerings(rows, dense):
    """The :class:`Lowering` records of a plan from its raw records: the driver's event rows (a list of the rows'
    float lists, or None) as :func:`_event_notes` reads them, then the dense guarantee's (name, old, new) (or None)."""
    out = []
    if rows is not None:
        _event_notes(rows, len(rows), out)
    for name, old, nw in dense or ():
        a, b = _distinct(old, nw)
        _note(out, name, old, nw, "dense guarantee", f"{name} lowered from {a} to {b} 1/s by the dense guarantee")
    return tuple(out)


def _distinct(old: float, new: float) -> tuple[str, str]:
    """``old`` and ``new`` with 9 significant digits, or as many more (up to 17) as tell them apart: a lowering by
    1e-10 relative printed "from 7.28470064 to 7.28470064" (user trial 3, F12)."""
    for digits in range(9, 18):
        a, b = f"{old:.{digits}g}", f"{new:.{digits}g}"
        if a != b:
            return a, b
    return a, b


# ----------------------------------------------------------------------------------------- dense guarantee
_DENSE_K = 18  # sample intervals over the motion in the first dense round (uniform in time per phase, ≥ 4 each)
_DENSE_ROUNDS = 4  # rounds, doubling the samples per phase while the inter-sample estimate exceeds _DENSE_ACCEPT
_DENSE_ACCEPT = 1.004  # accepted torque ratio including the inter-sample estimate (the contract is 1.005)
_DENSE_TIGHTEN = 1.003  # target of the tightened sample limits: lim_i = τ_i × 1.003 / (joint i's estimate)
_DENSE_NSUB = 8  # Hermite sub-samples of f' per interval for the joint-speed bound
_DENSE_VMARGIN = 1e-10  # relative margin on |f'| between samples (on top of the Hermite error estimate)
# private switch (tests only): False runs the default mode's driver and its first dense round as two calls (the
# driver, then _guarantee's rounds, which tests can wrap to force the Python round), True (the default) as one compiled
# call (_driver.plan_dense) where the segment and the robot have compiled kernels. The plans are the same floats.
_FUSE = True


def _shape_vec(sh: _Shape) -> np.ndarray:
    return np.array([sh.sd0, sh.sdf, sh.a1, sh.a2, sh.v, sh.s_a, sh.s_c], dtype=float)


def _guarantee(shp0, ev: DynamicsEvaluator, path, tau, qd, table, first=None):
    """Dense check and rescale of the planned TVP (PlannerMode.GUARANTEED; kernels in :mod:`._dense`).

    Samples every phase uniformly in time, computes (5.4) there with the compiled chain (one batched path
    evaluation and one kernel call per round; for a Cartesian segment on a robot with compiled kernels the whole
    round is one call, :func:`._dense.guarantee_round`), adds both sides of every joint reversal, and takes the
    largest cruise speed w of the fixed-boundary family (s_a, s_c, ṡ_0, ṡ_f kept), else the largest λ of
    the free family (5.25), at which every sampled torque is within τ_max and the joint-speed bound is
    within q̇_max (exact solves of the quadratic inequalities, :func:`_core.largest_feasible_speed` and
    :func:`_core.largest_feasible`). Repeats with twice the samples per phase while the torque ratio
    including the inter-sample estimate exceeds 1.004 (:func:`_rounds`).

    Fallback: where those rounds do not converge or find no rescale (and e = G + Coulomb alone is within the
    limit), the rounds run again from the thesis plan with the free family (5.25) alone. Lowering w in the fixed
    family steepens a first ramp that brakes from ṡ_0 (s̈_1 = (w² − ṡ_0²)/(2 s_a), 5.23) and moves its samples
    uniform in time, so each round can find more torque and lower w again (issue 13 sweep, puma560 arc
    k = 3760: w 0.90 → 0.59 → 0.37, then refused); λ scales every speed and the times by 1/λ, so the samples
    uniform in time stay at the same s (the switching configurations of (5.26), and every sample with them) and
    the rounds converge. ṡ_0, ṡ_f are then lowered by λ, which the caller reports. The fallback's rounds also
    double the minimum of 4 intervals per phase: a short ramp held at that minimum is not refined by doubling k
    (a puma560 arc braking from ṡ_0 = 2.5 over s_a = 0.05, 0.8 % of t_f, kept 4 intervals and its estimate
    1.00871 in every round of both families), and the second-difference estimate's error falls like h². ``table``:
    the driver's dyn table (tab, f2, its rows' s), whose rows at 0, s_a, s_c, 1 are sample positions of every round
    and are not evaluated again (:func:`._dense.table_points`). Returns (shape, torque ratio, speed ratio, path
    evaluations): the shapes as vectors of floats (sd0, sdf, a1, a2, v, s_a, s_c) — ``shp0`` the thesis plan's (an
    array of the caller's own), the result's a list. ``first``: the first round's outcome where it ran already and
    found a rescale (the compiled call of :func:`._driver.plan_dense`: new shape, estimate, speed ratio, path
    evaluations, DTs; :func:`_rounds` goes on from there), else None."""
    n_path = 0
    fail = None
    for fallback in (False, True):
        shp, est, vr, n_p, fail = _rounds(shp0, fallback, ev, path, tau, qd, table, None if fallback else first)
        n_path += n_p
        if fail is None:
            break
        if fail[0] == "no scale":
            _raise_if_alone(*fail[1:])  # e alone beyond the limit: no family helps
    else:
        if fail[0] == "no scale":
            _raise_no_dense_scale(*fail[1:])
        raise PlanningError(f"the dense guarantee did not converge: torque ratio {fail[1]:.6g} (with the estimate "
                            f"between samples), joint speed ratio {fail[2]:.6g} after the rounds of the fixed family "
                            f"(5.23) and {_DENSE_ROUNDS} of the free family (5.25) alone")
    return shp.tolist(), float(est), float(vr), n_path  # (the same floats as float() of each element)


def _rounds(shp, fallback, ev, path, tau, qd, table, first=None):
    """The rounds of :func:`_guarantee` from the shape vector ``shp``: the fixed family (5.23), else the free one
    (5.25), each round with twice the sample intervals k of the last; or (``fallback``) the free family alone,
    each round with twice k and twice the minimum of intervals per phase. Returns (shape, estimate, speed ratio,
    path evaluations, fail): fail None when accepted, else ("no scale", stacked s, stacked e, τ_max) where no rescale
    fits the samples, or ("no convergence", estimate, speed ratio) after _DENSE_ROUNDS rounds. ``first``: the outcome
    of round 0 (the compiled round with ok, run by :func:`._driver.plan_dense`: shape, estimate, speed ratio, path
    evaluations, DTs) instead of running it here."""
    k, nmin = max(_DENSE_K, getattr(path, "dense_intervals", 0)), _dense.MIN_INTERVALS
    n_path = 0
    cpos, cneg = ev._terms.coulomb_pos, ev._terms.coulomb_neg
    est = vr = math.nan
    # a Cartesian segment and a robot with compiled kernels: each round in one compiled call (the same kernels)
    cargs = path.compiled_args() if hasattr(path, "compiled_args") else None
    dargs = ev._kargs if cargs is not None else None
    for rnd in range(_DENSE_ROUNDS):
        code = -1
        if first is not None and rnd == 0:  # round 0 ran in the driver's call and found a rescale; not accepted as it
            shp_new, est, vr, n_p, n_dt = first  # is (same False, or the test below fails): go on from it
            ok, same, code = True, False, 0
            n_path += n_p
            ev.count += n_dt
        elif dargs is not None:
            code, ok, shp_new, est, vr, lim, alls, allE, n_p, n_dt, same = _dense.guarantee_round(
                shp, k, nmin, _DENSE_NSUB, _DENSE_VMARGIN, _DENSE_ACCEPT, _DENSE_TIGHTEN, fallback, tau, qd, cpos, cneg,
                cargs[0], cargs[1], cargs[2], _NO_GEO, cargs[3], cargs[4], *dargs, *table)
            if code == 0:
                n_path += n_p
                ev.count += n_dt
        if code != 0:  # no compiled kernels (or a sample failed there: evaluated again here, which raises its error)
            ok, shp_new, est, vr, lim, alls, allE, n_p = _python_round(shp, k, nmin, ev, path, tau, qd, cpos, cneg,
                                                                       fallback, table)
            n_path += n_p
            same = None
        if not ok:
            if not (rnd < _DENSE_ROUNDS - 1 and np.any(lim < tau)):
                return shp, est, vr, n_path, ("no scale", alls, allE, tau)
            # no rescale fits the limits tightened by the inter-sample estimate: more samples instead of a
            # refusal (issue 13 sweep, item 4)
        else:
            base, shp = shp, shp_new
            if est <= _DENSE_ACCEPT and vr <= 1.0 + 1e-12:
                # the estimate holds on samples uniform in time for the accepted shape only: a cruise speed lowered
                # in the fixed family (5.23) moves the ramps' times, so the rows, placed for `base`, are no longer
                # uniform in time for it (a start of the last ramp from ṡ ≈ 0, where τ grows like d ṡ ∝ √(s − s_c),
                # was then under-estimated: 1.0032 reported, 1.0057 dense; issue 13 sweep). Accept once they still
                # are (the compiled round tested it already: ``same``).
                if same is None:
                    same = _same_positions(_dense.positions(base, k, nmin)[0], _dense.positions(shp, k, nmin)[0])
                if same:
                    return shp, est, vr, n_path, None
                if rnd < _DENSE_ROUNDS - 1:
                    continue  # the same k, placed for the new shape
        k, nmin = 2 * k, (2 * nmin if fallback else nmin)
    return shp, est, vr, n_path, ("no convergence", est, vr)


def _python_round(shp, k, nmin, ev, path, tau, qd, cpos, cneg, free_only, table):
    """One round of :func:`_guarantee` with the path's own ``evaluate`` and the evaluator's batch (5.4) (paths
    without compiled kernels; the kernels of :func:`._dense.guarantee_round` in the same order). Returns (ok,
    shape, estimate, speed ratio, the last limits, stacked s, stacked e, path evaluations)."""
    pos, rpos, rph = _dense.positions(shp, k, nmin)
    src, sub = _dense.table_points(pos, table[2])  # the dyn table's rows (0, s_a, s_c, 1) are not evaluated again
    Q, DQ, DDQ = path.evaluate(sub)
    n_path = sub.size
    Mp, Bp, Dp, Ep, _ = ev.many(Q, DQ, DDQ)
    DQ, DDQ, Mp, Bp, Dp, Ep = _dense.with_table(src, table[0], table[1], DQ, DDQ, Mp, Bp, Dp, Ep)
    rs, F1, F2, M, B, D, E, S, J = _dense.rows_and_reversals(pos, rpos, DQ, DDQ, Mp, Bp, Dp, Ep, _DENSE_NSUB)
    if S.size:  # both sides of each reversal: the Coulomb torque of joint j with either sign
        Su, jj, inv, lo, hi = _dense.unique_points(S, J, pos)
        Qr, DQr, DDQr = path.evaluate(Su)
        n_path += Su.size
        # one Newton step on f'_j(s) = 0 with the path's own f', f'' (the Hermite root is off by up to
        # ~5e-4 in s on a long cruise; the torque beside a reversal can change by 1 % over that)
        Sn, moved = _dense.newton_points(Su, jj, DQr, DDQr, lo, hi)
        if moved:
            Qr, DQr, DDQr = path.evaluate(Sn)
            n_path += Sn.size
            Su = Sn
        Mr, Br, Dr, Er, Gr = ev.many(Qr, DQr, DDQr)
        xs, xph, XM, XB, XD, XE = _dense.reversal_rows(Su, J, inv, Mr, Br, Dr, Gr, Er, cpos, cneg, shp[_core.I_SA],
                                                       shp[_core.I_SC])
    else:
        xs, xph = _EMPTY, _EMPTY_INT
        XM = XB = XD = XE = np.empty((0, M.shape[1]))
    # the rows stacked, then the largest TVP of the fixed (else free) family within the sampled limits, tightened
    # per joint by the inter-sample estimate while it exceeds the bound (4 solves at most): one compiled call
    ok, shp_new, est, vr, lim = _dense.solve(shp, rs, rph, F1, F2, M, B, D, E, xs, xph, XM, XB, XD, XE, tau, qd, cpos,
                                             cneg, _DENSE_NSUB, _DENSE_VMARGIN, _DENSE_ACCEPT, _DENSE_TIGHTEN,
                                             free_only)
    alls = allE = None
    if not ok:
        alls, _, _, _, _, allE = _dense.stack_rows(rs, rph, M, B, D, E, xs, xph, XM, XB, XD, XE)
    return ok, shp_new, est, vr, lim, alls, allE, n_path


_EMPTY = np.empty(0)
_EMPTY_INT = np.empty(0, np.int64)
_NO_GEO = np.zeros((0, 24))  # no pose laws evaluated in Python (compiled_args() is None for those)


def _same_positions(a, b):
    """Whether sample positions b are a's up to 1 % of the local spacing (the inter-sample estimate's rows)."""
    n = a.size
    if n != b.size:
        return False
    if n < 2:  # no spacing: the gap is inf
        return bool((np.abs(a - b) <= np.inf).all())
    # the local spacing min(h_{i-1}, h_i) (h = np.diff(a), inf beyond the ends) without np.append/np.insert (≈ 6 ×
    # cheaper; the same values, so the same decision)
    h = a[1:] - a[:-1]
    gap = np.empty(n)
    gap[0], gap[-1] = h[0], h[-1]
    np.minimum(h[1:], h[:-1], out=gap[1:-1])
    return bool((np.abs(a - b) <= 0.01 * gap + 1e-15).all())


def _boundary_static(sv, tab, tau) -> str:
    """Why a segment has no TVP even at rest, where its boundary DTs show it: "" or "; at s = 0 joint j's e = G +
    Coulomb of (5.4) is x × its limit …" for the largest |e_j|/τ_j > 1 at s = 0 or 1 (the table's rows of those s,
    where they hold finite values). Starting or ending at rest there, the torque is m s̈ + e with s̈ of one sign: a
    lower torque scale, not the planner, is the reason (user trial 3, F3: the message named neither joint nor s)."""
    best = None  # (ratio, s, joint, |e|)
    for row, s in ((0, 0.0), (3, 1.0)):
        if sv[row] != s:
            continue
        e = np.abs(tab[row, 3])
        if not np.isfinite(e).all():
            continue
        r = e / tau
        j = int(np.argmax(r))
        if r[j] > (1.0 if best is None else best[0]):
            best = (float(r[j]), s, j, float(e[j]))
    if best is None:
        return ""
    x, s, j, e = best
    return (f"; at s = {s:g} joint {j + 1}'s e = G + Coulomb of (5.4) is {x:.4g} × its limit (|e| = {e:.6g} N·m "
            f"against {tau[j]:.6g} N·m): holding the path there while starting or stopping needs more than the limit "
            "(a larger torque_scale or another path)")


def _raise_if_alone(s, E, lim):
    """PlanningError naming the joint and s where the velocity-independent torque e = G + Coulomb of (5.4) alone
    exceeds the limit τ_max (ṡ, s̈ → 0 leave τ → e, so no rescaling of either family fits), if there is one.
    ``lim`` is the true limit, not the tightened sample limit (that quoted 313.5 N·m for a scaled τ_max of
    316.35 N·m and refused requests whose e is within it; issue 13 sweep, item 4)."""
    r = np.abs(E) / lim
    k, j = np.unravel_index(int(np.argmax(r)), r.shape)
    if r[k, j] > 1.0:
        raise PlanningError(f"gravity and Coulomb friction alone (e of 5.4) exceed the torque limit inside the segment: "
                            f"joint {j + 1} needs |e| = {abs(E[k, j]):.6g} N·m at s = {s[k]:.4g} against the limit "
                            f"{lim[j]:.6g} N·m ({r[k, j]:.4g} x; found by the dense guarantee)")


def _raise_no_dense_scale(s, E, lim):
    """PlanningError for a TVP that no rescaling fits: :func:`_raise_if_alone`'s where e alone exceeds the limit,
    else that neither family (nor the free family alone, the fallback of :func:`_guarantee`) fits."""
    _raise_if_alone(s, E, lim)
    raise PlanningError("the dense guarantee found no rescaling of the TVP (fixed or free boundary speeds, 5.2.2) "
                        "that meets the sampled torque and joint-speed limits; mode=PlannerMode.THESIS gives the "
                        "thesis' plan unchecked")


