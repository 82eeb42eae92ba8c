"""Construction of a Cartesian Bézier path against one plan of it, in one process (issue 11, task bez).

An online arrival at a corner of a line and an arc (L–C), an arc and a line (C–L) or two arcs (C–C) builds a cubic
Bézier transition (pitom.path.blend_transition → ``BezierCurve(ctrl)`` + ``check_bend``) before it plans it; a
``CartesianBezier`` pays the same. Seeded cases on puma560, each timed in this thread's CPU time (time.thread_time),
the minimum of ``--reps`` calls:

* ``curve``: ``BezierCurve(ctrl)`` + ``tightest_bend()`` on the case's control points (the Bézier part alone);
* ``build``: the whole construction — ``blend_transition(seg_a, seg_b, ρ, robot=…)`` on segments built afresh for every
  call (outside the timer: their memoized evaluations would otherwise be reused) with ``lazy_check=True`` as the motion
  stage builds them, or ``CartesianBezier(…)`` with the default options (its construction check on 201 points);
* ``plan``: ``plan_segment(robot, path)`` of the path just built (rest to rest), the anchor: the construction of an
  online corner should cost less than its plan;
* TOPP-RA(100) on benchmark 1's anchor line (bench_motion.toppra_cpu) at the start and the end, for the machine;
* ``arrival``: ``MotionPlanner.arrive`` of ``--programs`` seeded programs of 8 MoveL / MoveC (5–20 mm zones), each move
  arriving a quarter into the current piece (bench_motion.latency's rule), CPU µs per blended arrival by corner kind
  (L–L as benchmark 1's, L–C, C–L, C–C), and its ratio to the smaller TOPP-RA(100) figure; after the first 3 programs
  once untimed (a process's first blended arrivals load kernels from numba's cache: ``path._compiled.cartesian_points``
  ≈ 25–40 ms, ``planning._dense.guarantee_round`` ≈ 60–110 ms at the first plan with a second dense round).

Cases whose transition the bend check refuses (a PathError: the motion stage would stop at the waypoint) are counted
and timed as ``curve`` only (the refusal is part of the cost). Prints per kind the median and max over the cases of
µs and of the ratios curve / plan and build / plan.

Run:  .venv/bin/python benchmarks/bench_bezier.py [--cases N] [--reps R] [--seed S]       (~30 s at the defaults)
A/B against another tree: PYTHONPATH=/that/tree .venv/bin/python benchmarks/bench_bezier.py (this script, its pitom).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import pitom  # noqa: E402
from pitom.errors import PathError  # noqa: E402
from pitom.path import CartesianArc, CartesianBezier, CartesianLine, blend_transition  # noqa: E402
from pitom.path.curves import BezierCurve  # noqa: E402
from pitom.planning import plan_segment  # noqa: E402

from bench_motion import anchor_line, toppra_cpu  # noqa: E402

from pitom.motion import MoveC, MoveL  # noqa: E402
from pitom.motion.planner import MotionPlanner  # noqa: E402


def cpu_us(fn, reps, setup=None):
    """min over ``reps`` of fn(setup()) in this thread's CPU time [µs] (setup outside the timer), and fn's last value."""
    best, out = np.inf, None
    for _ in range(reps):
        arg = setup() if setup is not None else None
        c0 = time.thread_time()
        out = fn(arg)
        best = min(best, time.thread_time() - c0)
    return 1e6 * best, out


def _pose(X, dp):
    Y = X.copy()
    Y[:3, 3] = X[:3, 3] + dp
    return Y


def _segment(robot, kind, X0, q0, rng):
    """A seeded line or arc from X0, built as the motion stage builds a move's (``lazy_check=True``: the construction
    check on 9 points, the dense check later; the transition inherits the option)."""
    d = rng.normal(size=3)
    d *= rng.uniform(0.08, 0.15) / np.linalg.norm(d)
    X1 = _pose(X0, d)
    if kind == "L":
        return lambda: CartesianLine(robot, X0, X1, q0, lazy_check=True)
    side = np.cross(d, rng.normal(size=3))
    via = X0[:3, 3] + 0.5 * d + rng.uniform(0.2, 0.4) * np.linalg.norm(d) * side / np.linalg.norm(side)
    return lambda: CartesianArc(robot, X0, via, X1, q0, lazy_check=True)


def blend_cases(robot, pair, n, rng):
    """n seeded (make_a, make_b, ρ) of the corner kind ``pair`` ("LC", "CL", "CC") whose segments build."""
    out = []
    base = np.array(robot.configurations["qn"])
    while len(out) < n:
        q0 = base + rng.uniform(-0.3, 0.3, size=6)
        X0 = robot.fk(q0)
        try:
            make_a = _segment(robot, pair[0], X0, q0, rng)
            a = make_a()
            make_b = _segment(robot, pair[1], a.pose(1.0), a.q_end, rng)
            make_b()
        except PathError:
            continue
        out.append((make_a, make_b, float(rng.uniform(0.01, 0.03))))
    return out


def bezier_cases(robot, n, rng):
    """n seeded (X0, X1, inner, q0) of cubic CartesianBeziers that build (inner points off the chord)."""
    out = []
    base = np.array(robot.configurations["qn"])
    while len(out) < n:
        q0 = base + rng.uniform(-0.3, 0.3, size=6)
        X0 = robot.fk(q0)
        d = rng.normal(size=3)
        d *= rng.uniform(0.1, 0.2) / np.linalg.norm(d)
        X1 = _pose(X0, d)
        p0 = X0[:3, 3]
        inner = np.array([p0 + d / 3 + 0.05 * rng.normal(size=3), p0 + 2 * d / 3 + 0.05 * rng.normal(size=3)])
        try:
            CartesianBezier(robot, X0, X1, inner, q0)
        except PathError:
            continue
        out.append((X0, X1, inner, q0))
    return out


def curve_us(ctrl, reps):
    def run(_):
        c = BezierCurve(ctrl)
        c.tightest_bend()
        return c

    return cpu_us(run, reps)[0]


def arrival_programs(robot, n, rng):
    """n seeded puma560 programs of 8 moves, each a MoveL (up to 8 cm) or a MoveC (its via off the chord) with a 5–20 mm
    zone: online corners of every kind L–L, L–C, C–L, C–C."""
    out = []
    for _ in range(n):
        q0 = np.array(robot.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1]) + rng.uniform(-0.1, 0.1, 6)
        X = robot.fk(q0)
        moves = []
        for _ in range(8):
            d = rng.uniform(-0.08, 0.08, 3)
            X1 = _pose(X, d)
            zone = float(rng.uniform(0.005, 0.02))
            if rng.uniform() < 0.5:
                moves.append(MoveL(X1, 0.5, zone=zone))
            else:
                side = np.cross(d, rng.normal(size=3))
                via = X[:3, 3] + 0.5 * d + 0.3 * np.linalg.norm(d) * side / np.linalg.norm(side)
                moves.append(MoveC(via, X1, 0.5, zone=zone))
            X = X1
        out.append((q0, moves))
    return out


def arrivals(robot, programs):
    """CPU time [µs] of ``MotionPlanner.arrive`` per blended arrival while moving (as bench_motion.latency: each move
    arriving a quarter into the current piece), by corner kind ("LL", "LC", "CL", "CC")."""
    out = {k: [] for k in ("LL", "LC", "CL", "CC")}
    for q0, moves in programs:
        planner = MotionPlanner(robot, q0)
        t = 0.0
        try:
            for k, mv in enumerate(moves):
                n_ev = len(planner.events)
                c0 = time.thread_time()
                planner.arrive(mv, t)
                cpu = time.thread_time() - c0
                rep = next(e for e in planner.events[n_ev:] if e.kind == "replan")
                if k > 0 and rep.detail["blended"]:
                    kind = "".join("C" if isinstance(m, MoveC) else "L" for m in (moves[k - 1], mv))
                    out[kind].append(1e6 * cpu)
                planner.check_pending()
                last = planner.pieces[-1]
                t = last.t_start + 0.25 * (last.t_end - last.t_start)
        except pitom.PitomError:  # (a program the motion stage refuses: its arrivals so far count)
            pass
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=8, help="seeded cases per kind")
    ap.add_argument("--reps", type=int, default=5, help="calls per timing (their minimum)")
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--programs", type=int, default=20, help="seeded L/C programs for the online arrivals (0: none)")
    args = ap.parse_args()
    robot = pitom.load_robot("puma560")
    line = anchor_line(robot)
    plan_segment(robot, line)  # (compile / load the kernels)
    topp0 = toppra_cpu(robot, line) * 1e6
    rng = np.random.default_rng(args.seed)
    rows = {}
    for pair in ("LC", "CL", "CC"):
        res = rows[pair] = {"curve": [], "build": [], "plan": [], "refused": 0}
        for make_a, make_b, rho in blend_cases(robot, pair, args.cases, rng):
            try:
                trans = blend_transition(make_a(), make_b(), rho, robot=robot)[0]
            except PathError as e:
                if "bends to a radius" not in str(e):
                    raise
                res["refused"] += 1
                continue
            ctrl = trans._pos.ctrl
            res["curve"].append(curve_us(ctrl, args.reps))
            res["build"].append(cpu_us(lambda ab: blend_transition(ab[0], ab[1], rho, robot=robot),
                                       args.reps, lambda: (make_a(), make_b()))[0])
            plan_segment(robot, trans)
            res["plan"].append(cpu_us(lambda _: plan_segment(robot, trans), args.reps)[0])
    res = rows["bezier"] = {"curve": [], "build": [], "plan": [], "refused": 0}
    for X0, X1, inner, q0 in bezier_cases(robot, args.cases, rng):
        t, path = cpu_us(lambda _: CartesianBezier(robot, X0, X1, inner, q0), args.reps)
        res["build"].append(t)
        res["curve"].append(curve_us(path._pos.ctrl, args.reps))
        plan_segment(robot, path)
        res["plan"].append(cpu_us(lambda _: plan_segment(robot, path), args.reps)[0])
    arr = {}
    if args.programs:
        programs = arrival_programs(robot, args.programs, rng)
        arrivals(robot, programs[:3])  # (untimed: the kernels a process loads at its first arrivals, below)
        arr = arrivals(robot, programs)
    topp1 = toppra_cpu(robot, line) * 1e6
    print(f"pitom from {Path(pitom.__file__).resolve().parent}; {args.cases} cases per kind, min of {args.reps} calls, "
          f"CPU µs (time.thread_time); TOPP-RA(100) anchor line {topp0:.0f} / {topp1:.0f} µs (start / end)")
    print(f"{'kind':7s} {'n':>3s} {'refused':>7s} {'curve µs':>16s} {'build µs':>16s} {'plan µs':>16s} "
          f"{'curve/plan':>16s} {'build/plan':>16s}   (median / max)")
    for kind, r in rows.items():
        c, b, p = (np.array(r[k]) for k in ("curve", "build", "plan"))
        if p.size == 0:
            print(f"{kind:7s} {0:3d} {r['refused']:7d}")
            continue

        def mm(x, f="{:7.0f}"):
            return (f + " / " + f).format(np.median(x), np.max(x))

        print(f"{kind:7s} {p.size:3d} {r['refused']:7d} {mm(c):>16s} {mm(b):>16s} {mm(p):>16s} "
              f"{mm(c / p, '{:7.3f}'):>16s} {mm(b / p, '{:7.3f}'):>16s}")

    topp = min(topp0, topp1)
    for kind, v in arr.items():
        if v:
            v = np.array(v)
            print(f"arrival {kind}: {v.size:3d} blended, CPU median {np.median(v):6.0f} µs, max {v.max():6.0f} µs; "
                  f"/ TOPP-RA(100) median {np.median(v) / topp:.3f}, max {v.max() / topp:.3f}")


if __name__ == "__main__":
    main()
