"""The cost of a frozen ``Trajectory`` (fix1 D2): its sampling and its construction, against Ruckig's sampling.

A puma560 program (8 MoveL of the square around its start pose, 10 mm zones, ``plan_motion``); CPU time
(``time.thread_time``), best of 5 alternating rounds of:

* ``at_time(t)`` at 20000 float times (the one-float route the Executor's ``step`` and the studies take),
* ``at_time(ts)`` on one array of 2000 times (the array route),
* ``Trajectory(...)`` rebuilt 2000 times from the program's fields (what ``Executor``'s windows and
  ``trajectory()`` do),
* the anchor: ``ruckig.Trajectory.at_time`` of a 6-dof rest-to-rest Ruckig trajectory at 20000 float times.

Prints µs per call and each figure / the anchor's. A/B against main: run this script of this tree with
``PYTHONPATH=<the other tree>`` in alternating pairs.

Run:  .venv/bin/python benchmarks/bench_trajectory_frozen.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

import pitom
from pitom.motion import MoveL, Trajectory, plan_motion

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "motion"))
from motion_support import square_corners  # noqa: E402


def _ruckig_traj(dof):
    import ruckig

    inp = ruckig.InputParameter(dof)
    inp.current_position = [0.0] * dof
    inp.target_position = [0.5] * dof
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [1.0] * dof, [5.0] * dof, [50.0] * dof
    otg, traj = ruckig.Ruckig(dof), ruckig.Trajectory(dof)
    otg.calculate(inp, traj)
    return traj


def main():
    r = pitom.load_robot("puma560")
    q0, corners = square_corners(r)
    tr = plan_motion(r, q0, [MoveL(corners[k % 4], 0.3, zone=0.01) for k in range(8)])
    rk = _ruckig_traj(r.dof)
    ts = np.linspace(0.0, tr.duration, 20000).tolist()
    ts_rk = np.linspace(0.0, rk.duration, 20000).tolist()
    arr = np.linspace(0.0, tr.duration, 2000)
    fields = (r, q0, tr.segments, tr.events, tr.waypoints, tr.zones)
    out = {k: [] for k in ("float", "array", "build", "ruckig")}
    for _ in range(5):
        a = time.thread_time()
        for t in ts:
            tr.at_time(t)
        b = time.thread_time()
        tr.at_time(arr)
        c = time.thread_time()
        for _ in range(2000):
            Trajectory(*fields)
        d = time.thread_time()
        for t in ts_rk:
            rk.at_time(t)
        e = time.thread_time()
        out["float"].append((b - a) / len(ts))
        out["array"].append((c - b) / arr.size)
        out["build"].append((d - c) / 2000)
        out["ruckig"].append((e - d) / len(ts_rk))
    best = {k: min(v) for k, v in out.items()}
    print(f"pitom from {pitom.__file__}")
    for k in ("float", "array", "build", "ruckig"):
        print(f"{k:7s} {1e6 * best[k]:8.3f} us per call   / ruckig {best[k] / best['ruckig']:7.2f}")


if __name__ == "__main__":
    main()
