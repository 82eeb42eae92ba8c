"""Servo controllers for elastic-joint robots and the protocols they share."""

from .base import (
    SERVO_PERIOD,
    TRAJECTORY_PERIOD,
    Controller,
    FunctionReference,
    HoldReference,
    Reference,
    ReferenceSample,
)
from .pd import CascadedPD, CascadedPDGains

__all__ = [
    "SERVO_PERIOD",
    "TRAJECTORY_PERIOD",
    "CascadedPD",
    "CascadedPDGains",
    "Controller",
    "FunctionReference",
    "HoldReference",
    "Reference",
    "ReferenceSample",
]
