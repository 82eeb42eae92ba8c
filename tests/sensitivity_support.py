"""benchmarks/study_sensitivity.py loaded as a module, for the slow ensemble tests."""

import importlib.util
import sys
from pathlib import Path


def sensitivity_module():
    """The benchmark module, registered under its name (its worker processes unpickle the member
    functions by name)."""
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "study_sensitivity.py"
    spec = importlib.util.spec_from_file_location("study_sensitivity", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod
