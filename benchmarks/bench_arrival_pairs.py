"""One shortcut of the arrival's path stage against the route it bypasses, paired inside benchmark 1's arrivals.

Benchmark 1's 40 programs (bench_motion.latency), each run twice in one process — once with the shortcut, once with
the route it bypasses restored (a monkeypatch of this tree's code, the same floats either way: docs/motion.md 8,
lat8) — the order alternating from program to program and repetition to repetition; per blended arrival the CPU time
of ``MotionPlanner.arrive`` (time.thread_time). The paired differences (shortcut − bypassed route, arrival by arrival)
leave out most of a shared machine's drift, which two processes (``PYTHONPATH`` A/B) do not resolve at a few % of an
arrival. TOPP-RA(100) is timed in the same process before and after (its min) for the ratio.

Shortcuts (``SHORTCUT``):
  memo        check_dense keeps the segment's memoized evaluations (bypassed: the memo emptied by the dense check)
  part        the part of a line that does not turn in one route (bypassed: ``_setup_part``)
  lazy_after  the next line from the previous line's end pose as floats (bypassed: ``_poses`` + ``_lazy``)
  end_only    a line after a line memoizes its end alone in its check's call, not s = 0 (bypassed: both ends; lat9)
  zone_cut    the line's check also evaluates its blend cut s_b = zone / L (bypassed: zone 0 given to ``_lazy_after``:
              the blend's own call; lat9)
  lazy_report the blend report's (5.32) factors on their first read (bypassed: computed at once; lat9)
  part_laws   a still line's part builds its LineCurve and Slerp on their first read (bypassed: at once; lat9)
  plan        _plan and _check_boundaries without the min/max calls and repeated look-ups (bypassed: the same)
  all         every MotionPlanner method task motpy changed (motpy_reference.METHODS, _check_boundaries with _plan)
  lat11       every route task lat11 changed against main 8b5363f's (tests/path/lat11_reference.FUNCTIONS: the blend's
              zone rule, the next line's LineCurve, tvp._same_floats, _times and TVPPlanner._run); lat11:NAME one of them

Run:  .venv/bin/python benchmarks/bench_arrival_pairs.py SHORTCUT[,SHORTCUT…] [REPS]     (REPS: repetitions of the 40
      programs; several shortcuts: toggled together)
"""
from __future__ import annotations

import importlib
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "motion"))

import pitom  # noqa: E402

from bench_motion import anchor_line, latency, toppra_cpu, warm_python_klc  # noqa: E402
from motion_support import cartesian_program  # noqa: E402

import motpy_reference as ref  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "path"))
import lat11_reference as ref11  # noqa: E402

cart = importlib.import_module("pitom.path.cartesian")
planner_mod = importlib.import_module("pitom.motion.planner")


def install(name, on):
    """Install the toggle of shortcut ``name``; ``on[0]`` True runs the shortcut, False the route it bypasses."""
    if name == "memo":
        check_dense = cart.CartesianSegment.check_dense

        def toggled(self):
            check_dense(self)
            if not on[0] and self._prm is not None and getattr(self, "_whole", None) is None:
                self._memo.clear()  # (as before lat8: the dense check left the memo empty)
        cart.CartesianSegment.check_dense = toggled
    elif name == "part":
        still = cart.CartesianSegment._setup_still_line_part

        def toggled(self, parent, s0, s1, q0, q1):
            if on[0]:
                return still(self, parent, s0, s1, q0, q1)
            return self._setup_part(parent, s0, s1, q0, q1, None, None)  # (no DLS grid: dq unused)
        cart.CartesianSegment._setup_still_line_part = toggled
    elif name == "lazy_after":
        still_end = planner_mod._still_end
        planner_mod._still_end = lambda seg: still_end(seg) if on[0] else None
    elif name == "end_only":
        one, both = cart._END_LIST, cart._ENDS_LIST
        resolve = planner_mod.MotionPlanner.resolve

        def toggled(self, move):
            cart._END_LIST = one if on[0] else both
            return resolve(self, move)
        planner_mod.MotionPlanner.resolve = toggled
    elif name == "part_laws":
        still = cart.CartesianSegment._setup_still_line_part

        def toggled(self, parent, s0, s1, q0, q1):
            still(self, parent, s0, s1, q0, q1)
            if not on[0]:
                self._pos  # (the laws built at once, as before lat9)
        cart.CartesianSegment._setup_still_line_part = toggled
    elif name == "zone_cut":
        after = cart.CartesianLine._lazy_after

        def lazy_after(robot, end, X1, q_start, opts, ctx, zone=0.0):
            return after(robot, end, X1, q_start, opts, ctx, zone=zone if on[0] else 0.0)
        cart.CartesianLine._lazy_after = lazy_after
    elif name == "lazy_report":
        blend_mod = importlib.import_module("pitom.path.blend")
        lazy, eager = blend_mod._lazy_report, blend_mod._report
        norm = blend_mod._norm

        def toggled(*values):
            if on[0]:
                return lazy(*values)
            dqa, dc0, dc1, dqb = values[8]
            return eager(*values[:8], float(norm(dqa) / norm(dc0)), float(norm(dc1) / norm(dqb)))
        blend_mod._lazy_report = toggled
    elif name == "plan":  # a MotionPlanner method against its reference (tests/motion/motpy_reference.py)
        attr, old = "_plan", ref.plan
        new = getattr(planner_mod.MotionPlanner, attr)

        def toggled(self, *a, **k):
            return (new if on[0] else old)(self, *a, **k)
        setattr(planner_mod.MotionPlanner, attr, toggled)
    elif name == "all":
        for attr, old in ref.METHODS.items():
            new = getattr(planner_mod.MotionPlanner, attr)

            def toggled(self, *a, _new=new, _old=old, **k):
                return (_new if on[0] else _old)(self, *a, **k)
            setattr(planner_mod.MotionPlanner, attr, toggled)
    elif name == "lat11" or name.startswith("lat11:"):
        for owner, attr, old in ref11.FUNCTIONS:
            if name != "lat11" and attr != name[6:]:
                continue
            new = vars(owner)[attr] if isinstance(owner, type) else getattr(owner, attr)
            if isinstance(new, classmethod):  # (both as classmethods: the class passed on)
                def toggled(cls, *a, _new=new.__func__, _old=old.__func__, **k):
                    return (_new if on[0] else _old)(cls, *a, **k)
                setattr(owner, attr, classmethod(toggled))
                continue

            def toggled(*a, _new=new, _old=old, **k):
                return (_new if on[0] else _old)(*a, **k)
            setattr(owner, attr, toggled)
    else:
        sys.exit(__doc__)


def main(argv):
    if not argv:
        sys.exit(__doc__)
    name, reps = argv[0], int(argv[1]) if len(argv) > 1 else 3
    on = [True]
    for one in name.split(","):  # (several shortcuts toggled together: NAME,NAME,…)
        install(one, on)
    robot = pitom.load_robot("puma560")
    rng = np.random.default_rng(11)
    programs = [cartesian_program(rng, robot) for _ in range(40)]
    for flag in (True, False):  # warm-up of both routes
        on[0] = flag
        latency(robot, programs[:2])
    warm_python_klc(robot)
    topp = toppra_cpu(robot, anchor_line(robot), reps=10)
    res = {True: [], False: []}
    t0 = time.strftime("%H:%M:%S", time.gmtime())
    for rep in range(reps):
        for k, prog in enumerate(programs):
            for flag in ((True, False) if (k + rep) % 2 == 0 else (False, True)):
                on[0] = flag
                r = latency(robot, [prog])
                res[flag].append(r["cpu"][r["blended"].astype(bool)])
    topp = min(topp, toppra_cpu(robot, anchor_line(robot), reps=10))
    a, b = np.concatenate(res[True]), np.concatenate(res[False])
    d = a - b
    print(f"{name}: {a.size} blended arrivals ({reps} × 40 programs, {t0}–{time.strftime('%H:%M:%S', time.gmtime())} UTC), "
          f"CPU per arrival: shortcut median {1e6 * np.median(a):.1f} µs, bypassed route {1e6 * np.median(b):.1f} µs; "
          f"paired difference median {1e6 * np.median(d):+.1f} µs, mean {1e6 * d.mean():+.1f} µs "
          f"({np.median(d) / topp:+.4f}, {d.mean() / topp:+.4f} TOPP-RA(100) of {1e3 * topp:.3f} ms)")


if __name__ == "__main__":
    main(sys.argv[1:])
