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

With ``--history H`` (issue 11: ``Executor(..., history=H)``, the history horizon) the same program runs on two
Executors in the same process, without a horizon and with H, interleaved move by move (which one goes first
alternates), and the blocks print both CPU figures and their ratio (with / without), the pieces each keeps and
whether their samples are the same bytes (a SHA-256 of every step's (q, q̇, q̈) each); then the memory: each
configuration in turn on a fresh Executor under ``tracemalloc`` (after a short warm-up run, so the robot's and the
planner's caches are not counted), the traced memory after every block of moves (current, after gc.collect(),
minus the traced memory before the Executor was built), so a growth shows as the rise from block to block.

``--history H --alone``: the blocks of the first form for ``Executor(..., history=H)`` alone (the first form without
``--history`` is the run without a horizon): for alternating pairs in separate processes.

Run:  .venv/bin/python benchmarks/bench_executor_long.py [--moves 1500] [--block 250] [--history 0.5 [--alone]]
"""

from __future__ import annotations

import argparse
import gc
import hashlib
import sys
import time
import tracemalloc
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
    ap.add_argument("--history", type=float, default=None,
                    help="compare Executor(history=H) with the default (no horizon): CPU, samples, memory")
    ap.add_argument("--alone", action="store_true", help="with --history: the blocks for Executor(history=H) only")
    args = ap.parse_args(argv)
    r = pitom.load_robot("puma560")
    q0, corners = square_corners(r)
    if args.history is not None and not args.alone:
        return compare_history(r, q0, corners, args)
    ex = Executor(r, q0) if args.history is None else Executor(r, q0, history=args.history)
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


def _stream(ex, corners, k, on_step=None):
    """Submit move k of the square and step until 0.1 s before the end of what the executor knows (the program of
    main); returns the steps run."""
    ex.submit(MoveL(corners[k % 4], 0.3, zone=0.01))
    end = ex.t_end
    n = 0
    while ex.t < end - 0.1:
        out = ex.step()
        if on_step is not None:
            on_step(out)
        n += 1
    return n


def compare_history(r, q0, corners, args):
    """--history H: CPU per move and samples (interleaved), then memory (tracemalloc, one configuration at a time)."""
    H = args.history
    labels = ("none", f"H={H:g}")
    warm = Executor(r, q0)  # the robot's and the planner's caches, the compiled kernels: before either is timed
    warm.step()
    for k in range(8):
        _stream(warm, corners, k)
    del warm
    exs = (Executor(r, q0), Executor(r, q0, history=H))
    hashes = [hashlib.sha256(), hashlib.sha256()]
    for ex, h in zip(exs, hashes):
        for a in ex.step():
            h.update(a.tobytes())
    cpu, steps = [0.0, 0.0], [0, 0]
    rows = []
    print(f"CPU: {args.moves} moves, two Executors interleaved move by move ({labels[0]} / {labels[1]})", flush=True)
    for k in range(args.moves):
        order = (0, 1) if k % 2 == 0 else (1, 0)  # alternating: neither always runs first
        for i in order:
            h = hashes[i]

            def on_step(out, h=h):
                for a in out:
                    h.update(a.tobytes())

            t0 = time.thread_time()  # (the hash of the samples is inside: the same work for both)
            steps[i] += _stream(exs[i], corners, k, on_step)
            cpu[i] += time.thread_time() - t0
        if (k + 1) % args.block == 0:
            per = [1e3 * c / args.block for c in cpu]
            kept = [len(ex._planner.pieces) for ex in exs]
            rows.append(per)
            print(f"moves {k + 2 - args.block:5d}-{k + 1:5d}: CPU per move {labels[0]} {per[0]:6.2f} ms, "
                  f"{labels[1]} {per[1]:6.2f} ms, ratio {per[1] / per[0]:5.3f}; pieces kept {kept[0]:6d} / {kept[1]:3d}",
                  flush=True)
            cpu, steps = [0.0, 0.0], [0, 0]
    if rows:
        tot = [sum(row[i] for row in rows) for i in range(2)]
        print(f"all blocks: CPU per move {labels[1]} / {labels[0]} = {tot[1] / tot[0]:.3f}; last block / first block: "
              f"{labels[0]} {rows[-1][0] / rows[0][0]:.2f}, {labels[1]} {rows[-1][1] / rows[0][1]:.2f}")
    same = hashes[0].digest() == hashes[1].digest()
    print(f"samples: SHA-256 of every step's bytes {'EQUAL' if same else 'DIFFERENT'} ({hashes[0].hexdigest()[:16]}…)")
    print(f"dropped with {labels[1]}: {exs[1].dropped}")
    del exs
    # memory: one configuration at a time under tracemalloc (it slows every allocation: no CPU figure here)
    for label, hist in zip(labels, (None, H)):
        gc.collect()
        tracemalloc.start()
        base = tracemalloc.get_traced_memory()[0]
        ex = Executor(r, q0, history=hist)
        ex.step()
        mem = []
        for k in range(args.moves):
            _stream(ex, corners, k)
            if (k + 1) % args.block == 0:
                gc.collect()
                mem.append((tracemalloc.get_traced_memory()[0] - base) / 1e6)
        p = ex._planner
        kept = (len(p.pieces), len(p.moves), len(p.events))
        del ex, p
        tracemalloc.stop()
        print(f"memory {label:>7}: traced MB after every {args.block} moves: "
              + " ".join(f"{m:.2f}" for m in mem)
              + (f"; per 1000 moves {1e3 * (mem[-1] - mem[0]) / (args.moves - args.block):.2f} MB" if len(mem) > 1 else "")
              + f"; kept pieces/moves/events {kept}", flush=True)


if __name__ == "__main__":
    main()
