"""Servo controllers for elastic-joint robots and the protocols they share.

Cascaded PD (3.9) with rigid (3.6) or elastic (4.27)/(4.29) feedforward (Controllers 4, 5),
decentralized full-state feedback (4.39)–(4.43), f-SPC (6.36)–(6.72) (Controllers 1–3), the
conventional composite control (6.9)–(6.14), the link-state observer, and the plan → reference chain (:class:`TrajectoryReference`). See
docs/control.md and docs/motion.md.
"""

from .base import (
    SERVO_PERIOD,
    TRAJECTORY_PERIOD,
    Controller,
    FunctionReference,
    HoldReference,
    Reference,
    ReferenceSample,
)
from .feedforward import ElasticFeedforward, MotorReference, SecondDerivative, rigid_motor_reference
from .fullstate import FullStateFeedback, FullStateGains
from .linkstate import FrictionCompensation, LinkFeedforward, LinkStateController
from .observer import LinkObserver, TrueLinkStates
from .pd import CascadedPD, CascadedPDGains, Feedforward
from .reference import TrajectoryReference
from .spc import FSPC, CompositeGains, CompositeSPC, GainMethod, SPCGains

__all__ = [
    "SERVO_PERIOD",
    "TRAJECTORY_PERIOD",
    "CascadedPD",
    "CascadedPDGains",
    "CompositeGains",
    "CompositeSPC",
    "Controller",
    "ElasticFeedforward",
    "FSPC",
    "Feedforward",
    "FrictionCompensation",
    "FullStateFeedback",
    "FullStateGains",
    "FunctionReference",
    "GainMethod",
    "HoldReference",
    "LinkFeedforward",
    "LinkObserver",
    "LinkStateController",
    "MotorReference",
    "Reference",
    "ReferenceSample",
    "SPCGains",
    "SecondDerivative",
    "TrajectoryReference",
    "TrueLinkStates",
    "rigid_motor_reference",
]
