"""Elastic plant (3.1), encoders, and the multi-rate simulation loop with a safety stop."""

from .loop import SafetyLimits, SimLog, SimResult, Simulator, StopReason
from .extramode import ExtraMode, ExtraModePlant
from .plant import ElasticPlant
from .sensors import Measurement, MotorEncoder, VelocityEstimate

__all__ = [
    "ElasticPlant",
    "ExtraMode",
    "ExtraModePlant",
    "Measurement",
    "MotorEncoder",
    "SafetyLimits",
    "SimLog",
    "SimResult",
    "Simulator",
    "StopReason",
    "VelocityEstimate",
]
