"""The Executor's samples as one hash, to compare two trees bit for bit (no timing): puma560, 120 moves streamed one at
a time (MoveL around a 6 cm square with 10 mm zones, MoveJ with 20 mm zones, Waits; every 11th move submitted after
the robot came to rest), each step's (q, q̇, q̈) bytes into one SHA-256, to the end and 5 steps beyond it.

Run:  PYTHONPATH=<tree> .venv/bin/python benchmarks/executor_samples_hash.py      # prints: steps, hash
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import pitom
from pitom.motion import Executor, MoveJ, MoveL, Wait

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "motion"))
from motion_support import square_corners  # noqa: E402


def main():
    r = pitom.load_robot("puma560")
    q0, corners = square_corners(r)  # bench_executor_long's square
    ex = Executor(r, q0)
    h = hashlib.sha256()
    n = 0

    def step():
        nonlocal n
        for a in ex.step():
            h.update(a.tobytes())
        n += 1

    for k in range(120):
        if k % 7 == 0:
            mv = Wait(0.01)
        else:
            mv = [MoveL(corners[k % 4], 0.3, zone=0.01), MoveJ(q0 + 0.05 * (k % 3), 0.5, zone=0.02),
                  Wait(0.01)][k % 5 // 2]
        ex.submit(mv)
        end = ex.t_end
        while ex.t < end - 0.1 + (0.12 if k % 11 == 0 else 0.0):
            step()
    while not ex.done:
        step()
    steps = n
    for _ in range(5):
        step()
    print(steps, h.hexdigest())


if __name__ == "__main__":
    main()
