"""Benchmarks of pitom.motion (issue 11), in one run.

1. Replanning latency on puma560 Cartesian programs: from the arrival of a move while the robot
   moves (MotionPlanner.arrive, what Executor.submit runs) to the three plans done, the new segment
   and the transition built — median and 99th percentile over seeded programs, with the anchor of
   one plan_segment call on a Cartesian line in the same run. The lazy dense checks that follow
   (run by Executor.step before the robot gets there) are timed separately.
2. Cycle time against TOPP-RA on the concatenated blended path (the pieces of the look-ahead
   trajectory joined with parameter spans that keep q̇ continuous), the same joint speed and torque
   limits, rest at both ends: the thesis' J–L–L program (Section 5.5) and seeded programs whose
   interior corners are all blended. TCP speeds are set high (5 m/s) so that only the joint limits
   bind, as TOPP-RA has no TCP-speed constraint here.

Run:  .venv/bin/python benchmarks/bench_motion.py [--quick]
      .venv/bin/python benchmarks/bench_motion.py --profile [--quick]   # where benchmark 1's arrivals spend their time
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "motion"))

import pitom  # noqa: E402
from pitom.motion import plan_motion  # noqa: E402
from pitom.motion.planner import MotionPlanner  # noqa: E402
from pitom.path import CartesianLine, blend_transition, speed_handover  # noqa: E402
from pitom.planning import plan_segment  # noqa: E402
from pitom.planning.reference import toppra_reference  # noqa: E402

from motion_support import cartesian_program, j5l_program, offset, thesis_jll  # noqa: E402


def _anchor_plan(robot, line, clock=time.perf_counter):
    t = clock()
    plan_segment(robot, line, 0.0, 0.0)
    return clock() - t


TOPP_IDLE = 3.5e-3  # s: TOPP-RA(100) on a puma560 Cartesian line on an idle machine (docs/planning.md, benchmark 2)


def toppra_cpu(robot, line, reps=5):
    """CPU time [s] of TOPP-RA(100) on ``line`` (rest to rest, no dense output), min of ``reps``: a machine-speed
    anchor that does not change with pitom's own planner."""
    best = np.inf
    for _ in range(reps):
        c0 = time.thread_time()
        toppra_reference(robot, line, gridpoints=100, viscous_passes=0, n_dense=0)
        best = min(best, time.thread_time() - c0)
    return best


def latency(robot, programs, line=None):
    """Per arrival while the robot moves (blended, or fallen back to a fine point while moving): dict of
    lists — ``wall`` [s] (the replan event's planning time), ``rel`` (wall / the anchor: one plan_segment
    on a Cartesian line timed right after the arrival, min of 3; the machine's load changes within a run),
    ``cpu_rel`` (the same ratio in this thread's CPU time, time.thread_time around ``arrive`` and the
    anchor: insensitive to the other processes of a shared machine), ``plans``, ``dts``, ``blended``;
    ``topp_local`` [s] (with ``line``: TOPP-RA(100)'s CPU time on ``line`` around the arrival's program, the
    min of 2 before and 2 after it: the machine-speed anchor of the same minute); and ``checks`` [s], the lazy
    dense checks after every arrival."""
    out = {k: [] for k in ("wall", "cpu", "rel", "cpu_rel", "plans", "dts", "blended", "checks", "topp_local")}
    for q0, moves in programs:
        planner = MotionPlanner(robot, q0)
        t = 0.0
        n_before = len(out["cpu"])
        topp_before = toppra_cpu(robot, line, reps=2) if line is not None else math.nan
        try:
            for k, mv in enumerate(moves):
                n_ev = len(planner.events)
                c0 = time.thread_time()
                planner.arrive(mv, t)
                cpu = time.thread_time() - c0
                evs = planner.events[n_ev:]
                rep = next(e for e in evs if e.kind == "replan")
                moving = rep.detail["blended"] or any(
                    e.kind == "fine_point_fallback" and "after the robot stopped" not in e.detail.get("reason", "")
                    for e in evs)
                if moving and k > 0:
                    out["wall"].append(rep.detail["planning_time"])
                    out["cpu"].append(cpu)
                    out["plans"].append(rep.detail["plans"])
                    out["dts"].append(rep.detail["dynamics_evaluations"])
                    out["blended"].append(rep.detail["blended"])
                    if line is not None:
                        out["rel"].append(rep.detail["planning_time"] / min(_anchor_plan(robot, line) for _ in range(3)))
                        out["cpu_rel"].append(cpu / min(_anchor_plan(robot, line, time.thread_time) for _ in range(3)))
                c0 = time.perf_counter()
                planner.check_pending()
                out["checks"].append(time.perf_counter() - c0)
                last = planner.pieces[-1]
                t = last.t_start + 0.25 * (last.t_end - last.t_start)  # the next move: early on this segment
        except pitom.PitomError:
            pass
        if line is not None:
            local = min(topp_before, toppra_cpu(robot, line, reps=2))
            out["topp_local"].extend([local] * (len(out["cpu"]) - n_before))
    return {k: np.array(v) for k, v in out.items()}


def profile(robot, programs):
    """Where an arrival's CPU time goes (benchmark 1's programs, every arrival): thread_time wrappers around the
    pieces of ``MotionPlanner.arrive`` — the new move's path (``resolve``: the lazily checked CartesianLine), the
    transition (``blend_transition``), the parts of segments (``sub_ends``), the pieces' ends and caps (``_prepare``),
    the present state (``_state_at``), the planner calls (``plan_segment``: its compiled thesis driver, its dense
    guarantee, the one compiled call of both where the tree has it, the rest of the call) — and the motion stage's own Python as the remainder (the junction chain, the
    fallbacks, events, the pieces' bookkeeping). Then the top of a cProfile of the same arrivals (a second pass:
    cProfile's overhead does not enter the table). Returns the table as (name, share, calls per arrival, µs per call)."""
    import cProfile
    import importlib
    import io
    import pstats

    mp = importlib.import_module("pitom.motion.planner")
    cart = importlib.import_module("pitom.path.cartesian")
    tvp = importlib.import_module("pitom.planning.tvp")
    drv = importlib.import_module("pitom.planning._driver")
    total, calls, saved = {}, {}, []

    def wrap(owner, name, label):
        f = getattr(owner, name)
        saved.append((owner, name, f))

        def timed(*a, **k):
            c = time.thread_time_ns()
            try:
                return f(*a, **k)
            finally:
                total[label] = total.get(label, 0) + time.thread_time_ns() - c
                calls[label] = calls.get(label, 0) + 1
        setattr(owner, name, timed)

    pieces = [(mp.MotionPlanner, "arrive", "arrival"),
              (mp.MotionPlanner, "resolve", "the new move's path (resolve: lazy CartesianLine, 9 knots)"),
              (mp, "blend_transition", "the transition (blend_transition: arc, lazy check)"),
              (cart.CartesianSegment, "_sub_floats" if hasattr(cart.CartesianSegment, "_sub_floats") else
               "sub_ends" if hasattr(cart.CartesianSegment, "sub_ends") else "sub",
               "parts of segments (sub_ends)"),  # (the planner's call: _sub_floats since lat8, sub_ends before, sub
              # before sub_ends existed: the A/B runs on older trees)
              (mp.MotionPlanner, "_prepare", "the pieces' ends, KLC, caps (_prepare)"),
              (mp, "_state_at", "the present (s, ṡ) (_state_at)"),
              (mp, "_plan_piece" if hasattr(mp, "_plan_piece") else "plan_segment", "planner calls (plan_segment)"),
              (drv, "plan", "  of which the compiled thesis driver (_driver.plan)"),
              (tvp, "_guarantee", "  of which the dense guarantee (_guarantee)")]
    if hasattr(drv, "plan_dense"):  # (fuse: the default mode's driver and first dense round in one compiled call)
        # (tvp calls it through its alias _plan_dense, bound at import: wrap that name, else no call is seen)
        pieces.append((tvp, "_plan_dense", "  of which the driver and the first dense round (_driver.plan_dense)")
                      if hasattr(tvp, "_plan_dense") else
                      (drv, "plan_dense", "  of which the driver and the first dense round (_driver.plan_dense)"))
    try:
        for owner, name, label in pieces:
            wrap(owner, name, label)
        if hasattr(mp, "blend_transition_from"):  # (lat7: the arrival's first blend attempt; its row is the same)
            wrap(mp, "blend_transition_from", pieces[2][2])
        latency(robot, programs)
    finally:
        for owner, name, f in reversed(saved):
            setattr(owner, name, f)
    n = calls["arrival"]
    top = [label for _, _, label in pieces[1:] if not label.startswith("  ")]
    total["the motion stage's own Python (chain, fallbacks, events, bookkeeping)"] = (
        total["arrival"] - sum(total.get(label, 0) for label in top))
    calls["the motion stage's own Python (chain, fallbacks, events, bookkeeping)"] = n
    plan = "planner calls (plan_segment)"
    total["  of which the rest of plan_segment (set-up, validation, assembly)"] = (
        total.get(plan, 0) - sum(total.get(label, 0) for _, _, label in pieces[7:]))
    calls["  of which the rest of plan_segment (set-up, validation, assembly)"] = calls.get(plan, 0)
    rows = []
    for label in [p[2] for p in pieces[1:]] + ["  of which the rest of plan_segment (set-up, validation, assembly)",
                                                 "the motion stage's own Python (chain, fallbacks, events, bookkeeping)"]:
        if label in total:
            rows.append((label, total[label] / total["arrival"], calls[label] / n, total[label] / calls[label] / 1e3))
    pr = cProfile.Profile()
    arrive = mp.MotionPlanner.arrive

    def profiled(self, move, t):  # the arrivals only (not the lazy dense checks that latency() runs after them)
        pr.enable()
        try:
            return arrive(self, move, t)
        finally:
            pr.disable()
    mp.MotionPlanner.arrive = profiled
    try:
        latency(robot, programs)
    finally:
        mp.MotionPlanner.arrive = arrive
    out = io.StringIO()
    pstats.Stats(pr, stream=out).sort_stats("tottime").print_stats(15)
    return rows, n, total["arrival"] / n * 1e-9, out.getvalue()


def warm_python_klc(robot):
    """Load the kernels of the planner's Python KLC route (``TVPPlanner._knots``: ``_core.knot_pass``, ``klc_build``,
    ``state_feasible``) and of the Python dense round from numba's cache: benchmark 1's first two programs do not reach
    them, and a few of its arrivals later do (the driver hands their KLC back to Python, ``C_KNOTS``), where each
    first use loaded a kernel inside the timed arrival (≈ 30 ms of CPU, three arrivals of a run; NUMBA_DEBUG_CACHE=1).
    A JointLine has no compiled path kernel, so its plans take that route."""
    from pitom.path import JointLine

    q = np.array(robot.configurations["qn"])
    for knots in (5, 9):
        plan_segment(robot, JointLine(q, q + 0.2, robot=robot), 0.5, 0.5, klc_knots=knots)


def anchor_line(robot):
    q0 = np.array(robot.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])
    X0 = robot.fk(q0)
    return CartesianLine(robot, X0, offset(X0, [0.08, 0.02, 0.0]), q0)


def anchor(robot, n=50):
    q0 = np.array(robot.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])
    X0 = robot.fk(q0)
    line = anchor_line(robot)
    plan_segment(robot, line, 0.0, 0.0)
    ts = []
    for _ in range(n):
        t = time.perf_counter()
        plan_segment(robot, line, 0.0, 0.0)
        ts.append(time.perf_counter() - t)
    build = []
    for _ in range(10):
        t = time.perf_counter()
        CartesianLine(robot, X0, offset(X0, [0.08, 0.02, 0.0]), q0, lazy_check=True)
        build.append(time.perf_counter() - t)
    full = []
    for _ in range(10):
        t = time.perf_counter()
        CartesianLine(robot, X0, offset(X0, [0.08, 0.02, 0.0]), q0)
        full.append(time.perf_counter() - t)
    # an L-L corner (20 mm zone) of lazily checked lines: the transition (arc + superposed orientation)
    X1 = offset(X0, [0.08, 0.02, 0.0])
    a = CartesianLine(robot, X0, X1, q0, lazy_check=True)
    b = CartesianLine(robot, X1, offset(X1, [0.0, 0.08, 0.02]), a.q_end, lazy_check=True)
    blends = []
    for _ in range(10):
        t = time.perf_counter()
        blend_transition(a, b, 0.02, robot=robot)
        blends.append(time.perf_counter() - t)
    return statistics.median(ts), statistics.median(build), statistics.median(full), statistics.median(blends)


class Concatenated:
    """The pieces of a trajectory as one path on s ∈ [0, 1]; piece j on [c_j, c_{j+1}] with spans
    chosen so that ‖f'‖ is continuous at every junction (span_{j+1} = span_j / h_j, (5.32))."""

    def __init__(self, segments):
        self.paths = [seg.path for seg in segments]
        self.dof = self.paths[0].dof
        spans = [1.0]
        for a, b in zip(self.paths[:-1], self.paths[1:]):
            spans.append(spans[-1] / speed_handover(a, b))
        spans = np.array(spans) / np.sum(spans)
        self.c = np.concatenate([[0.0], np.cumsum(spans)])
        self.c[-1] = 1.0
        self.spans = spans

    def evaluate(self, s):
        arr = np.atleast_1d(np.asarray(s, dtype=float))
        idx = np.clip(np.searchsorted(self.c, arr, side="right") - 1, 0, len(self.paths) - 1)
        q = np.empty((arr.size, self.dof))
        dq, ddq = np.empty_like(q), np.empty_like(q)
        for j in np.unique(idx):
            sel = idx == j
            u = np.clip((arr[sel] - self.c[j]) / self.spans[j], 0.0, 1.0)
            a, b, c = self.paths[j].evaluate(u)
            q[sel], dq[sel], ddq[sel] = a, b / self.spans[j], c / self.spans[j] ** 2
        if np.ndim(s) == 0:
            return q[0], dq[0], ddq[0]
        return q, dq, ddq


def cycle_ratio(robot, q0, moves, gridpoints):
    """(T_pitom / T_TOPP-RA, T_pitom, T_TOPP-RA, stops): stops counts the fine-point fallbacks (corners
    where pitom stops and TOPP-RA, on the same concatenated path, does not)."""
    tr = plan_motion(robot, q0, moves)
    stops = sum(e.kind == "fine_point_fallback" for e in tr.events)
    path = Concatenated(tr.segments)
    ref = toppra_reference(robot, path, gridpoints=gridpoints, n_dense=0)
    return tr.duration / ref.duration, tr.duration, ref.duration, stops


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--profile", action="store_true", help="benchmark 1's arrivals: where the time goes (no benchmarks)")
    args = ap.parse_args(argv)
    robot = pitom.load_robot("puma560")
    n_prog = 10 if args.quick else 40
    rng = np.random.default_rng(11)
    programs = [cartesian_program(rng, robot) for _ in range(n_prog)]
    latency(robot, programs[:2])  # warm-up (numba caches, first-use checks)
    warm_python_klc(robot)
    if args.profile:
        topp = toppra_cpu(robot, anchor_line(robot), reps=10)
        rows, n, mean, prof = profile(robot, programs)
        topp = min(topp, toppra_cpu(robot, anchor_line(robot), reps=10))
        print(f"Benchmark 1's arrivals ({n} over {n_prog} programs, all of them): mean CPU {1e3 * mean:.3f} ms an arrival "
              f"= {mean / topp:.3f} TOPP-RA(100) ({1e3 * topp:.3f} ms CPU, min of 20)")
        print(f"   {'piece':<72s} {'share':>6s} {'calls/arrival':>13s} {'µs/call':>8s} {'/ TOPP-RA':>9s}")
        for label, share, per, us in rows:
            print(f"   {label:<72s} {100 * share:5.1f}% {per:13.2f} {us:8.1f} {1e-6 * us / topp:9.4f}")
        print(prof)
        return
    t_plan, t_build, t_full, t_blend = anchor(robot)
    topp0 = toppra_cpu(robot, anchor_line(robot))
    r = latency(robot, programs, anchor_line(robot))
    topp = min(topp0, toppra_cpu(robot, anchor_line(robot)))
    b = r["blended"].astype(bool)
    lat, plans, dts, rel, crel = r["wall"][b], r["plans"][b], r["dts"][b], r["rel"][b], r["cpu_rel"][b]
    print("1. Replanning latency (puma560 Cartesian programs, arrivals early on the current segment)")
    print(f"   blended arrivals: {lat.size} over {n_prog} programs of 8 MoveL")
    print(f"   latency median {1e3 * np.median(lat):.3f} ms, p99 {1e3 * np.quantile(lat, 0.99):.3f} ms, "
          f"max {1e3 * lat.max():.3f} ms")
    print(f"   plans per arrival median {np.median(plans):.0f} (max {plans.max()}), DT median {np.median(dts):.0f}")
    print(f"   anchor: one plan_segment on a Cartesian line {1e3 * t_plan:.3f} ms (median of 50 at the start); "
          f"latency / the anchor timed after each arrival: median {np.median(rel):.1f}, p99 {np.quantile(rel, 0.99):.1f} plans")
    print(f"   the same ratio in CPU time (thread_time; the shared machine's load left out): median {np.median(crel):.2f}, "
          f"p99 {np.quantile(crel, 0.99):.2f}, max {crel.max():.2f} plans")
    cpu = r["cpu"][b]
    print(f"   CPU time per blended arrival: median {1e3 * np.median(cpu):.3f} ms, p99 {1e3 * np.quantile(cpu, 0.99):.3f} ms; "
          f"TOPP-RA(100) on the anchor line {1e3 * topp:.3f} ms CPU (min of 5 before and 5 after): latency / TOPP-RA "
          f"median {np.median(cpu) / topp:.3f}, p99 {np.quantile(cpu, 0.99) / topp:.3f}; idle-equivalent (x {1e3 * TOPP_IDLE:.1f} ms, "
          f"TOPP-RA(100) on an idle machine, docs/planning.md benchmark 2): median {1e3 * TOPP_IDLE * np.median(cpu) / topp:.2f} ms, "
          f"p99 {1e3 * TOPP_IDLE * np.quantile(cpu, 0.99) / topp:.2f} ms")
    loc = cpu / r["topp_local"][b]
    print(f"   the same against TOPP-RA(100) timed around each arrival's program (min of 2 before and 2 after it, "
          f"{1e3 * np.median(r['topp_local']):.3f} ms median): latency / TOPP-RA median {np.median(loc):.3f}, p99 "
          f"{np.quantile(loc, 0.99):.3f}; idle-equivalent median {1e3 * TOPP_IDLE * np.median(loc):.2f} ms, p99 "
          f"{1e3 * TOPP_IDLE * np.quantile(loc, 0.99):.2f} ms")
    fa = r["cpu_rel"]
    print(f"   every arrival while moving ({fa.size}: the blended ones and {int((~b).sum())} fallen back to a fine point), "
          f"CPU ratio: median {np.median(fa):.2f}, p99 {np.quantile(fa, 0.99):.2f}, max {fa.max():.2f}; "
          f"plans max {r['plans'].max()}")
    print(f"   CartesianLine build: lazy (9 knots) {1e3 * t_build:.3f} ms = {t_build / t_plan:.1f} plans, "
          f"full (201 points) {1e3 * t_full:.3f} ms = {t_full / t_plan:.1f} plans; "
          f"L-L transition (blend_transition, lazy) {1e3 * t_blend:.3f} ms = {t_blend / t_plan:.1f} plans")
    print(f"   lazy dense checks after an arrival: median {1e3 * np.median(r['checks']):.3f} ms")

    print("2. Cycle time / TOPP-RA on the concatenated blended path (joint limits only)")
    r, q0, moves = thesis_jll(5.0)
    ratio, t_m, t_t, _ = cycle_ratio(robot, q0, moves, 600)
    print(f"   thesis J-L-L (20 mm zones): T = {t_m:.4f} s, TOPP-RA {t_t:.4f} s, ratio {ratio:.3f}")
    ratios = []
    rng = np.random.default_rng(5)
    for _ in range(8 if args.quick else 20):
        q0, moves = j5l_program(rng, robot)
        try:
            out = cycle_ratio(robot, q0, moves, 800)
        except pitom.PitomError:
            continue
        ratios.append((out[0], out[3]))
    clean = [r for r, st in ratios if st == 0]
    every = [r for r, _ in ratios]
    print(f"   seeded J+5L programs without a fine-point fallback: {len(clean)}, ratio median {np.median(clean):.3f}, "
          f"min {min(clean):.3f}, max {max(clean):.3f}")
    print(f"   all {len(every)} planned programs (with {len(every) - len(clean)} that stop at a corner): "
          f"ratio median {np.median(every):.3f}, max {max(every):.3f}")


if __name__ == "__main__":
    main()
