"""Online L–L arrivals on corners whose orientation turns (issue 11): the Superposed blend transitions.

Benchmark 1's programs (``cartesian_program``: puma560 MoveL of up to 8 cm, 5–20 mm zones) with every target
also rotated by 2–8° about a random axis, so each corner's transition carries the Section 5.3 orientation law
:class:`pitom.path.curves.Superposed` (benchmark 1 has none: its corners do not turn the tool).

Prints, for the seeded programs:

* the path stage of one arrival (``bench_path_stage.path_work``: resolve, _blend, the two parts, the transition
  piece), CPU min of ``--reps`` per corner, hot;
* every moving arrival's CPU time (``planner.arrive``, time.thread_time) of ``--programs`` programs: median, p90,
  max, and the plans per arrival;
* whether the transitions are evaluated by the compiled kernel alone (``compiled_args()`` not None);
* TOPP-RA(100) on benchmark 1's anchor line in the same process, and every figure's ratio to it.

Run:  PYTHONPATH=<tree> .venv/bin/python benchmarks/bench_turning.py [--programs 20] [--reps 200]
      PYTHONPATH=<tree> .venv/bin/python benchmarks/bench_turning.py --durations OUT.pkl   # plan durations
"""
from __future__ import annotations

import argparse
import pickle
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "motion"))

import pitom  # noqa: E402
from pitom.motion import MoveL  # noqa: E402
from pitom.motion.planner import MotionPlanner  # noqa: E402
from pitom.robot.ik import rotation_exp  # noqa: E402

from bench_motion import anchor_line, toppra_cpu  # noqa: E402
from bench_path_stage import path_work  # noqa: E402
from motion_support import cartesian_program  # noqa: E402


def turning_program(rng, robot, n=8, speed=0.5, deg=(2.0, 8.0)):
    """(q0, moves): ``cartesian_program`` with each target's orientation turned by deg[0]–deg[1] degrees about a
    random axis (cumulative, as the positions: a tool that reorients at every corner)."""
    q0, moves = cartesian_program(rng, robot, n=n, speed=speed)
    R = np.eye(3)
    out = []
    for mv in moves:
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = rotation_exp(np.radians(rng.uniform(*deg)) * axis) @ R
        X = np.array(mv.target, dtype=float)
        X[:3, :3] = R @ X[:3, :3]
        out.append(MoveL(X, mv.speed, zone=mv.zone))
    return q0, out


def programs(robot, n, seed=11):
    rng = np.random.default_rng(seed)
    return [turning_program(rng, robot) for _ in range(n)]


def corners(robot, progs, n):
    """(planner, move a, move b, zone a, s_now) of the first n programs whose 2nd and 3rd moves blend."""
    out = []
    for q0, moves in progs:
        if len(out) == n:
            break
        planner = MotionPlanner(robot, q0)
        planner.arrive(moves[0], 0.0)
        planner.check_pending()
        try:
            ma = planner.resolve(moves[1])
            planner.moves.append(ma)
            mb = planner.resolve(moves[2])
            planner._blend(ma, mb, moves[1].zone)
        except pitom.PitomError:
            continue
        finally:
            del planner.moves[1:]
            planner.pending.clear()
        out.append((planner, moves[1], moves[2], moves[1].zone, 0.1))
    return out


def arrivals(robot, progs):
    """Every moving arrival (k > 0, blended or a fallback while moving): CPU [s], plans, blended; the transitions'
    (compiled_args() is not None) counts; the plans' durations per arrival (for the before/after comparison)."""
    cpu, plans, blended, durations = [], [], [], []
    n_trans = n_compiled = 0
    for q0, moves in progs:
        planner = MotionPlanner(robot, q0)
        t = 0.0
        try:
            for k, mv in enumerate(moves):
                n_ev = len(planner.events)
                c0 = time.thread_time()
                planner.arrive(mv, t)
                dt = time.thread_time() - c0
                evs = planner.events[n_ev:]
                rep = next(e for e in evs if e.kind == "replan")
                moving = rep.detail["blended"] or any(
                    e.kind == "fine_point_fallback" and "after the robot stopped" not in e.detail.get("reason", "")
                    for e in evs)
                if moving and k > 0:
                    cpu.append(dt)
                    plans.append(rep.detail["plans"])
                    blended.append(rep.detail["blended"])
                planner.check_pending()
                durations.append([float(p.t_end - p.t_start) for p in planner.pieces])
                last = planner.pieces[-1]
                t = last.t_start + 0.25 * (last.t_end - last.t_start)
        except pitom.PitomError:
            durations.append(None)
        for p in planner.pieces:
            if type(p.path).__name__ == "CartesianTransition":
                n_trans += 1
                n_compiled += p.path.compiled_args() is not None
    return np.array(cpu), np.array(plans), np.array(blended), (n_trans, n_compiled), durations


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--programs", type=int, default=20)
    ap.add_argument("--reps", type=int, default=200)
    ap.add_argument("--corners", type=int, default=3)
    ap.add_argument("--durations")
    args = ap.parse_args(argv)
    robot = pitom.load_robot("puma560")
    progs = programs(robot, args.programs)
    arrivals(robot, progs[:2])  # warm-up (compiles or loads the kernels)
    if args.durations:
        *_, durations = arrivals(robot, progs)
        with open(args.durations, "wb") as fh:
            pickle.dump(durations, fh)
        print(f"{len(durations)} arrivals' plan durations dumped to {args.durations}")
        return
    topp = toppra_cpu(robot, anchor_line(robot), reps=10)
    cs = corners(robot, progs, args.corners)
    for c in cs:
        for _ in range(5):
            path_work(*c)
    best = [min(path_work(*c)[0] for _ in range(args.reps)) for c in cs]
    cpu, plans, blended, (n_trans, n_comp), _ = arrivals(robot, progs)
    topp = min(topp, toppra_cpu(robot, anchor_line(robot), reps=10))
    print(f"TOPP-RA(100) {1e3 * topp:.3f} ms CPU")
    print(f"path stage of one turning L-L arrival, CPU min of {args.reps}: "
          + ", ".join(f"{1e6 * b:.0f}" for b in best) + " µs; / TOPP-RA " + ", ".join(f"{b / topp:.4f}" for b in best))
    med, p90, mx = np.median(cpu), np.percentile(cpu, 90), cpu.max()
    print(f"arrivals while moving: {cpu.size} ({int(blended.sum())} blended), plans per arrival median "
          f"{np.median(plans):.0f}; CPU median {1e3 * med:.3f} ms, p90 {1e3 * p90:.3f} ms, max {1e3 * mx:.3f} ms; "
          f"/ TOPP-RA median {med / topp:.4f}, p90 {p90 / topp:.4f}")
    print(f"Cartesian transitions in the final plans: {n_trans}, evaluated by the kernel alone "
          f"(compiled_args): {n_comp}")


if __name__ == "__main__":
    main()
