"""Run a benchmark script with the motion stage's call of ``CartesianLine._lazy_after`` given the previous move's zone
(``zone=``, lat9: the line's check call also memoizes its blend cut s_b = zone / L), as ``MotionPlanner.resolve`` would
pass it — until pitom.motion passes it itself (``bench_arrival_pairs.install_zone``: a wrapper of ``resolve``).

Run:  PYTHONPATH=<tree> .venv/bin/python benchmarks/with_zone.py SCRIPT [ARGS...]
      e.g. benchmarks/with_zone.py benchmarks/motion_outcomes.py dump OUT.pkl
"""
from __future__ import annotations

import runpy
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_arrival_pairs import install_zone  # noqa: E402

if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    install_zone()
    script = sys.argv[1]
    sys.argv = sys.argv[1:]
    runpy.run_path(script, run_name="__main__")
