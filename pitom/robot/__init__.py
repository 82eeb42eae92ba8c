"""Robot models: rigid-body dynamics (Pinocchio), drives, limits, tool, robot files, modes."""

from .chain import ChainArrays, ChainPart, CompiledChain, KernelBackend, compiled_chain
from .drive import Drive, Limits
from .loader import bundled_robots, load_robot
from .model import Provenance, Robot
from .modes import frequency_response, locked_motor_modes

__all__ = [
    "ChainArrays",
    "ChainPart",
    "CompiledChain",
    "Drive",
    "KernelBackend",
    "Limits",
    "Provenance",
    "Robot",
    "bundled_robots",
    "compiled_chain",
    "frequency_response",
    "load_robot",
    "locked_motor_modes",
]
