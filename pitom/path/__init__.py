"""Geometric paths q = f(s), s ∈ [0, 1], with f' and f'' for the planner ((5.2), (5.3)), and blends.

Segments: :class:`JointLine`, :class:`JointBezier` (joint space), :class:`CartesianLine`,
:class:`CartesianArc`, :class:`CartesianBezier` (TCP paths solved by inverse kinematics,
:mod:`pitom.robot.ik`). Blends at a bypass radius and the speed hand-over of Section 5.3:
:func:`blend`, :func:`speed_handover` ((5.30)–(5.32)). See docs/paths.md.
"""

from .blend import BlendReport, TransitionKind, blend, blend_transition, speed_handover
from .cartesian import CartesianArc, CartesianBezier, CartesianLine, CartesianSegment, CartesianTransition
from .joint import JointBezier, JointLine
from .segment import Segment, joint_states

__all__ = [
    "BlendReport",
    "CartesianArc",
    "CartesianBezier",
    "CartesianLine",
    "CartesianSegment",
    "CartesianTransition",
    "JointBezier",
    "JointLine",
    "Segment",
    "joint_states",
    "TransitionKind",
    "blend",
    "blend_transition",
    "speed_handover",
]
