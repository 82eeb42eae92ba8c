"""The path stage of one online L–L arrival (issue 11, benchmark 1's path work), without its plans.

What :meth:`pitom.motion.planner.MotionPlanner._arrive_blend` asks of the path stage when a MoveL arrives while
the robot is on the previous MoveL: the new move's lazily checked ``CartesianLine`` (``resolve``), the transition
(``_blend``: ``blend_transition``, the L–L arc and its lazily checked ``CartesianTransition``), the part of the
current segment from its present s to the blend entry and the part of the new one after the blend exit
(``_new_piece``: ``sub_ends`` and ``_prepare``) and the transition piece (``_transition_piece``: its ends, KLC, cap).

Each timing starts from a freshly resolved previous move (untimed), so no scalar evaluation of it is memoized from
an earlier timing — as in an arrival, where the cut and the present s are new. CPU time (``time.thread_time``), min
over ``--reps`` timings (hot cache: the same code and data again and again), for each of ``--programs`` seeded
corners of benchmark 1's programs; TOPP-RA(100) on the anchor line in the same process for the ratio.

Run:  PYTHONPATH=<tree> .venv/bin/python benchmarks/bench_path_stage.py [--reps 300] [--programs 3] [--parts]
      (``--parts``: the pieces alone — resolve, _blend, the two parts, the transition piece — min of the reps each)
      PYTHONPATH=<tree> .venv/bin/python benchmarks/bench_path_stage.py --dump OUT.pkl   # the pieces' floats
"""
from __future__ import annotations

import argparse
import inspect
import pickle
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "motion"))

import pitom  # noqa: E402
from pitom.motion.planner import MotionPlanner  # noqa: E402

from bench_motion import anchor_line, toppra_cpu  # noqa: E402
from motion_support import cartesian_program  # noqa: E402


def corners(robot, n):
    """(planner, move a, move b, zone a, s_now) of the first ``n`` benchmark-1 programs whose 2nd and 3rd moves blend."""
    rng = np.random.default_rng(11)
    out = []
    while len(out) < n:
        q0, moves = cartesian_program(rng, robot)
        planner = MotionPlanner(robot, q0)
        planner.arrive(moves[0], 0.0)
        planner.check_pending()
        try:  # the corner must be blendable (else the arrival falls back before any path work of interest)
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


_BLEND_S_NOW = "s_now" in inspect.signature(MotionPlanner._blend).parameters  # (lat7's planner; main before it: no)


def path_work(planner, move_a, move_b, zone, s_now, clock=None, parts=None):
    """The path work of the arrival of move_b on move_a (the previous move resolved afresh first, untimed);
    returns (CPU seconds, the pieces). ``parts``: a dict that collects the pieces' own times."""
    del planner.moves[1:]
    planner.pending.clear()
    ma = planner.resolve(move_a)
    planner.moves.append(ma)
    ma.raw.q_end  # (as after ma's own arrival: its end was evaluated then)
    clock = clock or time.thread_time
    t0 = clock()
    mb = planner.resolve(move_b)
    t1 = clock()
    # (as _arrive_blend: with the present s where the tree's _blend takes it — the cut and s_now in one call)
    trans, rep = planner._blend(ma, mb, zone, s_now) if _BLEND_S_NOW else planner._blend(ma, mb, zone)
    t2 = clock()
    Pn = planner._new_piece(ma, s_now, rep.s_cut_a)
    t3 = clock()
    C = planner._transition_piece(trans, ma, mb)
    t4 = clock()
    N = planner._new_piece(mb, rep.s_cut_b, 1.0)
    t5 = clock()
    if parts is not None:
        for key, dt in (("resolve", t1 - t0), ("_blend", t2 - t1), ("part P", t3 - t2), ("transition piece", t4 - t3),
                        ("part N", t5 - t4)):
            parts[key] = min(parts.get(key, np.inf), dt)
    planner.pending.clear()
    return t5 - t0, (mb, trans, rep, Pn, C, N)


def record(pieces):
    """The floats of the pieces (exact reprs), for a bit-for-bit comparison of two trees."""
    mb, trans, rep, Pn, C, N = pieces
    rows = [repr(rep), mb.q_to.tolist()]
    ss = np.linspace(0.0, 1.0, 7)
    for p in (Pn, C, N):
        rows.append([np.asarray(x).tolist() for x in (p.q0, p.dq0, p.q1, p.dq1)] + [p.klc0, p.klc1, p.sd_cap])
        rows.append([a.tolist() for a in p.path.evaluate(ss)])
        rows.append((p.path.length, p.path.translation_length, p.path.rotation_angle))
        rows.append([a.tolist() for a in (p.path._grid_s, p.path._grid_q)])
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--reps", type=int, default=300)
    ap.add_argument("--programs", type=int, default=3)
    ap.add_argument("--parts", action="store_true")
    ap.add_argument("--dump")
    args = ap.parse_args(argv)
    robot = pitom.load_robot("puma560")
    cs = corners(robot, args.programs if not args.dump else 12)
    if args.dump:
        data = [record(path_work(*c)[1]) for c in cs]
        with open(args.dump, "wb") as fh:
            pickle.dump(data, fh)
        print(f"{len(data)} corners dumped to {args.dump}")
        return
    topp = toppra_cpu(robot, anchor_line(robot), reps=10)
    for c in cs:  # warm-up
        for _ in range(5):
            path_work(*c)
    best, parts = [], {}
    for c in cs:
        best.append(min(path_work(*c, parts=parts if args.parts else None)[0] for _ in range(args.reps)))
    topp = min(topp, toppra_cpu(robot, anchor_line(robot), reps=10))
    print(f"path work of one L-L arrival (resolve, _blend, two parts, transition piece), CPU min of {args.reps}: "
          + ", ".join(f"{1e6 * b:.0f}" for b in best) + f" µs ({len(cs)} corners); TOPP-RA(100) {1e3 * topp:.3f} ms; "
          f"/ TOPP-RA " + ", ".join(f"{b / topp:.4f}" for b in best))
    if args.parts:
        print("   pieces (min over all corners' timings): " + ", ".join(f"{k} {1e6 * v:.0f} µs" for k, v in parts.items()))


if __name__ == "__main__":
    main()
