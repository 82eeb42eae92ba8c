"""pitom — path-invariant, time-optimal motion of industrial robots with elastic joints.

The curated public API; see README.md for the numerical contracts and units (SI throughout).
"""

from .errors import (
    ControlDesignError,
    MotionError,
    PathError,
    PitomError,
    PlanningError,
    RobotFileError,
    RobotModelError,
    SimulationError,
)
from .control import (
    FSPC,
    CascadedPD,
    CascadedPDGains,
    CompositeSPC,
    Feedforward,
    FullStateFeedback,
    FunctionReference,
    HoldReference,
    LinkObserver,
    ReferenceSample,
    TrajectoryReference,
)
from .motion import Executor, MotionEvent, MoveC, MoveJ, MoveL, Trajectory, Wait, plan_motion
from .path import CartesianArc, CartesianBezier, CartesianLine, JointBezier, JointLine, blend, speed_handover
from .planning import SCurvePlan, TVPPlan, plan_scurve, plan_segment
from .robot import Robot, bundled_robots, load_robot
from .sim import ElasticPlant, MotorEncoder, SafetyLimits, Simulator, StopReason

__version__ = "0.1.0"

__all__ = [
    "Executor",
    "MotionError",
    "MotionEvent",
    "MoveC",
    "MoveJ",
    "MoveL",
    "Trajectory",
    "TrajectoryReference",
    "Wait",
    "plan_motion",
    "CartesianArc",
    "CartesianBezier",
    "CartesianLine",
    "CascadedPD",
    "CompositeSPC",
    "FSPC",
    "Feedforward",
    "FullStateFeedback",
    "CascadedPDGains",
    "ElasticPlant",
    "FunctionReference",
    "HoldReference",
    "JointBezier",
    "JointLine",
    "LinkObserver",
    "MotorEncoder",
    "ReferenceSample",
    "SafetyLimits",
    "Simulator",
    "StopReason",
    "ControlDesignError",
    "PathError",
    "PitomError",
    "PlanningError",
    "Robot",
    "SCurvePlan",
    "TVPPlan",
    "RobotFileError",
    "RobotModelError",
    "SimulationError",
    "blend",
    "bundled_robots",
    "load_robot",
    "plan_scurve",
    "plan_segment",
    "speed_handover",
]
