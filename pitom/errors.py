"""Typed errors of pitom.

Every failure raises a subclass of :class:`PitomError` whose message names what failed and where
(robot file and field, joint, segment, path parameter s, limit). Subclasses also derive from the
matching builtin (``ValueError`` for bad input, ``RuntimeError`` for a run that had to stop), so
callers that only know the builtins still catch them.
"""

from __future__ import annotations


class PitomError(Exception):
    """Base class of every error pitom raises on purpose."""


class RobotFileError(PitomError, ValueError):
    """A robot file (TOML/URDF) is missing, malformed or physically inconsistent."""


class RobotModelError(PitomError, ValueError):
    """A call on a robot got arrays of the wrong shape, non-finite values or an unknown name."""


class PathError(PitomError, ValueError):
    """A geometric path cannot be built or evaluated (unreachable, singular, bad parameters)."""


class ZeroLengthPathError(PathError):
    """A segment shorter than the path stage's floor (start and end coincide to 1e-9 m/rad for Cartesian
    segments, 1e-12 rad for joint lines); the caller may drop it (pitom.motion reports an empty move)."""


class PlanningError(PitomError, ValueError):
    """A time law cannot be planned under the given limits (e.g. gravity alone exceeds a limit)."""


class ControlDesignError(PitomError, ValueError):
    """Controller gains cannot be designed as asked (e.g. a stability condition fails)."""


class SimulationError(PitomError, RuntimeError):
    """A simulation was configured inconsistently (periods, shapes, initial state)."""


class MotionError(PitomError, ValueError):
    """A motion program cannot be planned as asked (pitom.motion): an unreachable target, an
    impossible zone, a bad move. The message names the move (its index and its ``name``)."""
