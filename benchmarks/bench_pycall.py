"""The Python around the planner's compiled call, A/B in one process (task pycall; issue 13 item 4, issue 11): another
tree's ``pitom/planning/tvp.py`` (``--base``, e.g. a detached worktree of main) loaded as a second module on this
tree's kernels (the same compiled driver, the same ``_core``/``_dense``/``dlc``/``klc``), against this tree's
``tvp``, on benchmark 2's puma560 Cartesian lines and arcs (``bench_tvp.puma_segments``), state to state
(``bench_tvp.state_speeds``) or rest to rest (``--rest``), in the thesis mode or the default one (``--mode``).

Per segment the two ``plan_segment`` forms run in blocks of ``--calls`` calls whose plans are kept (as
``bench_tvp.py``'s loops of 200), the order of the two shuffled per round, ``--blocks`` rounds; thread CPU time per
call, the median over the rounds, then the median over the segments of the per-segment ratio this / base. Both trees'
plans of every request are checked equal first (the law's floats, counts, lowerings, the KLC values, the checkpoint
torques). TOPP-RA(100 grid points, 1 solve; the minimum of 3 per segment, the median over them) is the anchor of the
same run, printed as TOPP-RA / each. One process: the machine's load moves both sides alike, which the separate runs of
``bench_tvp.py`` (through ``PYTHONPATH``) cannot offer at a few per cent.

Run:  .venv/bin/python benchmarks/bench_pycall.py --base /work/wt/base_X/pitom/planning/tvp.py [--mode default] [--rest]
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import random
import statistics
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import pitom  # noqa: E402
from pitom.planning import tvp  # noqa: E402

from bench_motion import toppra_cpu  # noqa: E402
from bench_tvp import puma_segments, state_speeds  # noqa: E402

_tc = time.thread_time_ns


def _load_base(path):
    """The other tree's tvp.py as the module pitom.planning._tvp_base (its relative imports: this tree's modules)."""
    spec = importlib.util.spec_from_file_location("pitom.planning._tvp_base", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def _same(a, b):
    return ((a.duration, a.t_a, a.t_c, a.s_a, a.s_c, a.sd0, a.sdf, a.sd_cruise, a.sdd_start, a.sdd_end)
            == (b.duration, b.t_a, b.t_c, b.s_a, b.s_c, b.sd0, b.sdf, b.sd_cruise, b.sdd_start, b.sdd_end)
            and a.dynamics_evaluations == b.dynamics_evaluations and a.path_evaluations == b.path_evaluations
            and a.lowered == b.lowered and a.klc.values.tolist() == b.klc.values.tolist()
            and a.checkpoint_torque.tolist() == b.checkpoint_torque.tolist())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, help="the other tree's pitom/planning/tvp.py")
    ap.add_argument("--mode", choices=("thesis", "default"), default="thesis")
    ap.add_argument("--rest", action="store_true", help="rest to rest (default: state to state)")
    ap.add_argument("--segments", type=int, default=10, help="segments of each kind (default 10)")
    ap.add_argument("--blocks", type=int, default=20, help="rounds per segment (default 20)")
    ap.add_argument("--calls", type=int, default=50, help="calls per block (default 50)")
    args = ap.parse_args(argv)
    base = _load_base(args.base)
    robot = pitom.load_robot("puma560")
    print(f"pitom {pitom.__version__} ({pitom.__file__}); base tvp {args.base}; mode {args.mode}, "
          f"{'rest to rest' if args.rest else 'state to state'}; load average {os.getloadavg()[0]:.2f}")
    rng = random.Random(3)
    for kind in ("line", "arc"):
        segs = puma_segments(robot, args.segments, kind=kind)

        def form(mod):
            if args.mode == "thesis":
                return lambda p, a, b: mod.plan_segment(robot, p, a, b, mode=mod.PlannerMode.THESIS)
            return lambda p, a, b: mod.plan_segment(robot, p, a, b)

        fa, fb = form(base), form(tvp)
        ta, tb, topp = [], [], []
        for p in segs:
            a, b = (0.0, 0.0) if args.rest else state_speeds(robot, p)[:2]
            if not _same(fa(p, a, b), fb(p, a, b)):
                raise SystemExit(f"the two trees plan this {kind} differently: not an A/B of the same plans")
            xa, xb = [], []
            for _ in range(args.blocks):
                order = [(fa, xa), (fb, xb)]
                rng.shuffle(order)
                for f, acc in order:
                    t0 = _tc()
                    keep = [f(p, a, b) for _ in range(args.calls)]
                    acc.append((_tc() - t0) / args.calls / 1e3)
                    del keep
            ta.append(statistics.median(xa))
            tb.append(statistics.median(xb))
            best = toppra_cpu(robot, p, reps=3) * 1e6  # (µs)
            topp.append(best)
        rat = [y / x for x, y in zip(ta, tb)]
        t0, t1, tt = statistics.median(ta), statistics.median(tb), statistics.median(topp)
        print(f"  {kind}s ({len(segs)}): base {t0:.2f} µs, this {t1:.2f} µs per plan_segment (CPU); this / base median "
              f"{statistics.median(rat):.4f} (per segment {min(rat):.3f}-{max(rat):.3f}); TOPP-RA(100) {tt:.0f} µs: "
              f"TOPP-RA / base {tt / t0:.1f}x, TOPP-RA / this {tt / t1:.1f}x", flush=True)
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
