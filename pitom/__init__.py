"""pitom — path-invariant, time-optimal motion of industrial robots with elastic joints.

The curated public API; see README.md for the numerical contracts and units (SI throughout).
"""

from .errors import (
    ControlDesignError,
    PathError,
    PitomError,
    PlanningError,
    RobotFileError,
    RobotModelError,
    SimulationError,
)
from .robot import Robot, bundled_robots, load_robot

__version__ = "0.1.0"

__all__ = [
    "ControlDesignError",
    "PathError",
    "PitomError",
    "PlanningError",
    "Robot",
    "RobotFileError",
    "RobotModelError",
    "SimulationError",
    "bundled_robots",
    "load_robot",
]
