"""A long streamed program (issue 11: continuous motion): ``Executor`` on puma560 with MoveL submitted one at a
time while the robot moves (a square of 6 cm sides around the start pose, 10 mm zones, 0.3 m/s), stepped at
500 Hz; each move is submitted when the robot is 0.1 s before the end of what it knows. Prints, per block of
``--block`` moves, the CPU time per move (its submit and its ≈ 50 steps), per step (the block's CPU over its steps,
submits included), the CPU of ``step`` alone (the mean over the block's steps: its sample, and the dense checks and
window builds it runs) and the largest single step, so a cost that grows with the program's length shows. Ruckig/TOPP-RA are not the anchor here: the figure
that matters is the ratio of the last block to the first (≈ 1 when nothing grows).

At the end, the sample alone: ``Trajectory.at_time`` at 2000 float times of the last window (the one-float route
``step`` takes) against the array route at the same times as one-point arrays (the anchor, the same floats), in
alternating rounds.

Run:  .venv/bin/python benchmarks/bench_executor_long.py [--moves 1500] [--block 250]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import pitom
from pitom.motion import Executor, MoveL

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "motion"))
from motion_support import square_corners  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--moves", type=int, default=1500)
    ap.add_argument("--block", type=int, default=250)
    args = ap.parse_args(argv)
    r = pitom.load_robot("puma560")
    q0, corners = square_corners(r)
    ex = Executor(r, q0)
    ex.step()
    rows, block_cpu, block_steps, worst, step_cpu = [], 0.0, 0, 0.0, 0.0
    for k in range(args.moves):
        t0 = time.thread_time()
        ex.submit(MoveL(corners[k % 4], 0.3, zone=0.01))
        # Executor.t_end where the tree has it, else the full trajectory's duration (one build per move)
        end = ex.t_end if hasattr(ex, "t_end") else ex.trajectory().duration
        while ex.t < end - 0.1:
            a = time.thread_time()
            ex.step()
            d = time.thread_time() - a
            worst = max(worst, d)
            step_cpu += d
            block_steps += 1
        block_cpu += time.thread_time() - t0
        if (k + 1) % args.block == 0:
            rows.append((k + 1, block_cpu / args.block, block_cpu / max(block_steps, 1), worst,
                         step_cpu / max(block_steps, 1)))
            print(f"moves {k + 2 - args.block:5d}-{k + 1:5d}: {1e3 * rows[-1][1]:7.2f} ms CPU per move, "
                  f"{1e6 * rows[-1][2]:8.1f} us per step, step alone {1e6 * rows[-1][4]:7.1f} us, "
                  f"largest step {1e3 * worst:6.2f} ms", flush=True)
            block_cpu, block_steps, worst, step_cpu = 0.0, 0, 0.0, 0.0
    if len(rows) > 1:
        print(f"last block / first block, CPU per move: {rows[-1][1] / rows[0][1]:.2f}")
    win = ex._window()
    ts = np.linspace(win.segments[0].t_start, win.duration, 2000).tolist()
    one, arr = [], []
    for _ in range(3):  # alternating rounds: the float route, then the one-point array route
        a = time.thread_time()
        for t in ts:
            win.at_time(t)
        b = time.thread_time()
        for t in ts:
            win.at_time(np.array([t]))
        one.append((b - a) / len(ts))
        arr.append((time.thread_time() - b) / len(ts))
    print(f"sample alone (Trajectory.at_time, best of 3 rounds of {len(ts)}): float {1e6 * min(one):.1f} us, "
          f"one-point array {1e6 * min(arr):.1f} us, array / float {min(arr) / min(one):.1f}")


if __name__ == "__main__":
    main()
