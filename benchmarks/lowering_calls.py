"""The boundary-speed lowering (:func:`pitom.planning._lower.lower`) alone: its calls in benchmark 1's plan requests
(and, with ``--seeded N``, in the first N of benchmark/lowering_dump.py's seeded requests), captured once, then
replayed — the CPU time of each compiled call (min of 5, time.thread_time) and the number of ``shape`` evaluations
(5.9)–(5.13) it runs (the same call with the lowering's Python sources, the compiled ``shape`` counted), with
TOPP-RA(100) on benchmark 1's anchor line in the same run.

    PYTHONPATH=<tree> .venv/bin/python benchmarks/lowering_calls.py capture CALLS.pkl [--seeded N]
    PYTHONPATH=<tree> .venv/bin/python benchmarks/lowering_calls.py replay CALLS.pkl [OUT.pkl]
    .venv/bin/python benchmarks/lowering_calls.py compare OUT_A.pkl OUT_B.pkl

``capture`` runs the driver (:func:`pitom.planning._driver.plan`) from its Python source so that its call of
``_lower.lower`` can be recorded (the compiled kernels it calls stay compiled); the arguments are the driver's own,
so a capture from one tree replays in another. ``replay`` writes each call's outcome (status, events, speeds, the
shape) for ``compare``: bit for bit or the largest relative change of the lowered speeds.
"""

from __future__ import annotations

import copy
import pickle
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "motion"))

import pitom  # noqa: E402
from pitom.planning import _core, _driver, _lower, tvp  # noqa: E402


def capture(out, n_seeded):
    import bench_motion
    from motion_support import cartesian_program
    calls, requests = [], []
    orig_plan = tvp.TVPPlanner.plan

    from pitom.motion import planner as mp
    arrive = mp.MotionPlanner.arrive
    arrivals = []  # CPU time of each arrival (benchmark 1's latency() runs every one; it keeps the moving ones)

    def rec_plan(self, path, sd0=0.0, sdf=0.0, *, sd_max=None):
        requests.append((self, path, sd0, sdf, sd_max, len(arrivals) if inside else -2))
        return orig_plan(self, path, sd0, sdf, sd_max=sd_max)

    def rec_arrive(self, move, t):
        nonlocal inside
        c = time.thread_time()
        inside = True
        try:
            return arrive(self, move, t)
        finally:
            inside = False
            arrivals.append(time.thread_time() - c)

    inside = False

    tvp.TVPPlanner.plan = rec_plan
    mp.MotionPlanner.arrive = rec_arrive
    robot = pitom.load_robot("puma560")
    rng = np.random.default_rng(11)
    programs = [cartesian_program(rng, robot) for _ in range(40)]
    bench_motion.latency(robot, programs[:2])  # warm
    arrivals.clear()
    requests.clear()
    bench_motion.latency(robot, programs)
    tvp.TVPPlanner.plan = orig_plan
    mp.MotionPlanner.arrive = arrive
    compiled_lower, compiled_plan = _lower.lower, _driver.plan

    def rec_lower(*args):
        calls.append((tag, copy.deepcopy(args), who))
        return compiled_lower(*args)

    _lower.lower = rec_lower
    _driver.plan = compiled_plan.py_func
    tag = "bench"
    for c in requests:
        who = c[5]  # the arrival, or -2: the lazy dense checks after one
        try:
            orig_plan(c[0], c[1], c[2], c[3], sd_max=c[4])
        except pitom.PitomError:
            pass
    if n_seeded:
        import lowering_dump
        tag, who = "seeded", -1
        lowering_dump.N_SEEDED = n_seeded
        lowering_dump._seeded()
    _lower.lower, _driver.plan = compiled_lower, compiled_plan
    with open(out, "wb") as fh:
        pickle.dump({"calls": calls, "arrivals": arrivals}, fh)
    print(f"{len(requests)} plan requests of benchmark 1; {len(calls)} lowering calls "
          f"({sum(t == 'bench' for t, _, _ in calls)} of benchmark 1)")


class _Count:
    n = 0


def _counting():
    """Swap the lowering's compiled helpers for their Python sources, with ``shape`` (compiled) counted."""
    shape = _core.shape
    saved = {}

    def counted(*a):
        _Count.n += 1
        return shape(*a)

    for mod in (_core, _lower):
        for name, obj in list(vars(mod).items()):
            if name == "shape":
                saved[(mod, name)] = obj
                setattr(mod, name, counted)
            elif hasattr(obj, "py_func") and name not in ("_ev",) and name in _LOWERING_HELPERS:
                saved[(mod, name)] = obj
                setattr(mod, name, obj.py_func)
    return saved


# the functions between lower() and shape() (their Python sources run while counting)
_LOWERING_HELPERS = {"speeds_pass", "bisect_speeds", "back_off_durations", "_raise_back", "lower", "bisect_verified",
                     "head_pass", "cheap_pass", "_settled"}


def _outcome(res, args):
    code, nev, sd0, sdf, out, side, reason, rs = res
    ev = args[16]
    return (int(code), float(sd0), float(sdf), np.asarray(out, dtype=float).tobytes(), int(side), int(reason),
            np.float64(rs).tobytes(), ev[args[17]:nev].tobytes())


def replay(path, out):
    cap = pickle.load(open(path, "rb"))
    calls, arrivals = cap["calls"], np.array(cap["arrivals"])
    from bench_motion import anchor_line, toppra_cpu
    robot = pitom.load_robot("puma560")
    times = np.full(len(calls), np.inf)
    outcomes = []
    for i, (_, args, _) in enumerate(calls):
        a = copy.deepcopy(args)
        outcomes.append(_outcome(_lower.lower(*a), a))
    for _ in range(5):
        for i, (_, args, _) in enumerate(calls):
            a = copy.deepcopy(args)
            t = time.thread_time()
            _lower.lower(*a)
            times[i] = min(times[i], time.thread_time() - t)
    topp = toppra_cpu(robot, anchor_line(robot), reps=10)
    counts = np.zeros(len(calls), dtype=int)
    saved = _counting()
    for i, (_, args, _) in enumerate(calls):
        _Count.n = 0
        a = copy.deepcopy(args)
        res = _lower.lower(*a)
        counts[i] = _Count.n
        if _outcome(res, a) != outcomes[i]:
            print(f"call {i}: the Python sources' outcome differs from the compiled one")
    for (mod, name), obj in saved.items():
        setattr(mod, name, obj)
    tags = np.array([t for t, _, _ in calls])
    print(pitom.__file__)
    print(f"TOPP-RA(100) on the anchor line {1e3 * topp:.3f} ms CPU (min of 10)")
    for tag in ("bench", "seeded"):
        m = tags == tag
        if not m.any():
            continue
        t, c = times[m], counts[m]
        order = np.argsort(t)[::-1][:8]
        print(f"{tag}: {m.sum()} lowering calls: shape evaluations mean {c.mean():.1f}, median {np.median(c):.0f}, "
              f"p99 {np.quantile(c, 0.99):.0f}, max {c.max()}, total {c.sum()}; CPU total {1e3 * t.sum():.2f} ms "
              f"({t.sum() / topp:.3f} TOPP-RA), median {1e6 * np.median(t):.1f} µs, p99 {1e6 * np.quantile(t, 0.99):.1f} µs, "
              f"max {1e6 * t.max():.1f} µs ({t.max() / topp:.4f} TOPP-RA)")
        print(f"   slowest: " + ", ".join(f"{1e6 * t[j]:.0f} µs / {c[j]} shapes" for j in order))
    who = np.array([w for _, _, w in calls])
    low = np.zeros(arrivals.size)
    np.add.at(low, who[who >= 0], times[who >= 0])
    order = np.argsort(arrivals)[::-1][:max(1, arrivals.size // 100 + 2)]
    print(f"benchmark 1's {arrivals.size} arrivals (all, captured; CPU of the capture run): the slowest with the "
          f"lowering's share (replayed): " + ", ".join(f"{1e3 * arrivals[j]:.2f} ms / {1e3 * low[j]:.3f} ms" for j in order))
    if out:
        with open(out, "wb") as fh:
            pickle.dump({"outcomes": outcomes, "counts": counts, "times": times, "tags": tags}, fh)


def compare(a, b):
    A, B = (pickle.load(open(x, "rb")) for x in (a, b))
    oa, ob = A["outcomes"], B["outcomes"]
    same = sum(x == y for x, y in zip(oa, ob))
    worst, where = 0.0, -1
    moved = 0
    for i, (x, y) in enumerate(zip(oa, ob)):
        if x == y:
            continue
        moved += 1
        for u, v in ((x[1], y[1]), (x[2], y[2])):
            r = abs(u - v) / max(abs(u), abs(v), 1e-300)
            if r > worst:
                worst, where = r, i
    print(f"{len(oa)} and {len(ob)} calls: bit for bit {same}, different {moved}; largest relative change of a "
          f"lowered speed {worst:.3g}" + (f" (call {where}: {oa[where][:3]} vs {ob[where][:3]})" if where >= 0 else ""))
    for tag in ("bench", "seeded"):
        m = A["tags"] == tag
        if m.any():
            print(f"{tag}: shape evaluations total {A['counts'][m].sum()} → {B['counts'][m].sum()}, mean "
                  f"{A['counts'][m].mean():.1f} → {B['counts'][m].mean():.1f}, max {A['counts'][m].max()} → "
                  f"{B['counts'][m].max()}; CPU total {1e3 * A['times'][m].sum():.2f} → {1e3 * B['times'][m].sum():.2f} ms")
    return 0 if same == len(oa) == len(ob) else 1


if __name__ == "__main__":
    cmd = sys.argv[1]
    if cmd == "capture":
        n = int(sys.argv[sys.argv.index("--seeded") + 1]) if "--seeded" in sys.argv else 0
        capture(sys.argv[2], n)
    elif cmd == "replay":
        replay(sys.argv[2], sys.argv[3] if len(sys.argv) > 3 else None)
    else:
        sys.exit(compare(sys.argv[2], sys.argv[3]))
