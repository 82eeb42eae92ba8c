"""Time laws along path segments (Chapter 5.1–5.2 of the thesis).

* :func:`plan_segment` / :class:`TVPPlanner` — the online near time-optimal TVP (5.2) with ≤ 4 dynamics
  evaluations (the one-call form, and the planner object that keeps its evaluator and grids);
* :mod:`~pitom.planning.dynamics` — path dynamics (5.4), velocity limit (5.7), acceleration bounds (5.8);
* :mod:`~pitom.planning.klc` — kinematic limit curve (5.2.1.1);
* :mod:`~pitom.planning.dlc` — dynamic limit curves and admissible region (5.9)–(5.12);
* :mod:`~pitom.planning.metrics` — R_v, R_τ, R_p (5.33)–(5.35);
* :mod:`~pitom.planning.reference` — the TOPP-RA time-optimal reference;
* :func:`plan_scurve` — the S-curve with jerk period 1/f_n1 (4.9), the planning-approach baseline.

See docs/planning.md.
"""

from .dlc import AdmissibleRegion, RegionType, admissible_region
from .dynamics import PathDynamics, acceleration_bounds, path_dynamics, velocity_limit
from .klc import CurvatureKnots, KinematicLimitCurve
from .metrics import JointSamples, PerformanceMeasures, joint_samples, performance_measures
from .tvp import Lowering, PlanReport, PlannerMode, TuningCase, TuningMode, TVPPlan, TVPPlanner, plan_segment
from .scurve import ModeAt, SCurvePlan, plan_scurve  # noqa: E402  (uses plan_segment)

__all__ = [
    "AdmissibleRegion",
    "CurvatureKnots",
    "JointSamples",
    "KinematicLimitCurve",
    "Lowering",
    "PlanReport",
    "ModeAt",
    "PathDynamics",
    "PerformanceMeasures",
    "RegionType",
    "SCurvePlan",
    "TVPPlan",
    "TVPPlanner",
    "TuningCase",
    "TuningMode",
    "PlannerMode",
    "acceleration_bounds",
    "admissible_region",
    "joint_samples",
    "path_dynamics",
    "performance_measures",
    "plan_scurve",
    "plan_segment",
    "velocity_limit",
]
