"""Continuous motion along many segments, planned online (thesis Sections 5.3 and 5.5).

Moves (:class:`MoveJ`, :class:`MoveL`, :class:`MoveC`, :class:`Wait`) are planned into one
:class:`Trajectory` by :func:`plan_motion` (look-ahead, or moves arriving at given times), or streamed
by :class:`Executor` (whose construction first runs :func:`warm_up`: the kernels an arrival reaches loaded). Corners with a zone are blended ((5.28)–(5.32)); the programmed speeds are caps
on ṡ. The plan → servo reference chain is :class:`pitom.control.TrajectoryReference`. See docs/motion.md.
"""

from .executor import Executor
from .moves import MoveC, MoveJ, MoveL, Wait
from .planner import CheckFailed, PieceRefused, plan_motion
from .trajectory import MotionEvent, MotionSegment, Trajectory
from .warm import warm_up

__all__ = ["CheckFailed", "Executor", "MotionEvent", "MotionSegment", "MoveC", "MoveJ", "MoveL", "PieceRefused", "Trajectory",
           "Wait", "plan_motion", "warm_up"]
