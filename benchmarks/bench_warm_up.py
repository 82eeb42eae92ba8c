"""A process's first blended arrivals with and without the warm-up (pitom.motion.warm_up; docs/motion.md section 4).

Each sample is a fresh Python process (numba's cache warm unless --cold): it loads puma560 (or --robot), builds an
Executor with ``warm=True`` or ``warm=False`` (its construction timed), then streams a program of lines, an arc and
joint moves (not the warm-up's own program), each move submitted 8 steps (16 ms) after the previous one, so every
arrival after the first blends while the robot moves; the CPU time (time.thread_time) of each ``submit`` and the
kernels it loaded (pitom.motion.warm.loaded_kernels before and after: the signatures numba loaded from its cache or
compiled). Then TOPP-RA(100) on a puma560 Cartesian line in the same process (min of 5 after one call) as the anchor:
each arrival's CPU time is reported as a ratio to it. The processes alternate warm / not warm in pairs (the order
swapped every pair), so a shared machine's drift falls on both.

With ``--debug-cache`` each child runs with NUMBA_DEBUG_CACHE=1 and the parent counts numba's "data loaded" lines
printed between the child's "ARRIVALS BEGIN" and "ARRIVALS END" marks (numba's own account of a load inside an
arrival).

Run:  .venv/bin/python benchmarks/bench_warm_up.py [PAIRS] [--debug-cache] [--cold] [--robot NAME]
      (--cold: each child gets an empty NUMBA_CACHE_DIR — every kernel compiles; minutes per child)
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
N_FIRST = 5  # the first blended arrivals reported one by one


def child(warm: bool, robot_name: str):
    sys.path.insert(0, str(HERE))
    sys.path.insert(0, str(HERE.parent / "tests" / "motion"))
    import numpy as np

    import pitom
    from pitom.motion import Executor, MoveC, MoveJ, MoveL
    from pitom.motion.warm import loaded_kernels

    r = pitom.load_robot(robot_name)
    if r.dof == 6:
        q0 = np.array(r.configurations["qn"]) + np.array([0.0, -0.2, 0.2, 0.1, 0.2, 0.1])
    else:
        q0 = np.array(r.configurations["start"])
    X0 = np.asarray(r.fk(q0))
    qj = q0 + np.resize([0.2, -0.1, 0.15, 0.1, 0.1, 0.1], r.dof)
    Xj = np.asarray(r.fk(qj))

    def at(X, d):
        Y = X.copy()
        Y[:3, 3] += d
        return Y

    e, f = (np.array([0.06, 0, 0]), np.array([0, 0.06, 0])) if r.dof == 6 else \
        (np.array([0.06, 0, 0]), np.array([0, 0.06, 0]))
    moves = [MoveL(at(X0, e), 0.5, zone=0.01), MoveL(at(X0, e + f), 0.5, zone=0.01),
             MoveC(at(X0, 0.5 * e + 1.5 * f + [0, 0, 0.01 * (r.dof == 6)])[:3, 3], at(X0, f), 0.5, zone=0.01),
             MoveL(at(X0, 0 * e), 0.5, zone=0.01), MoveJ(qj, 0.5, zone=0.02), MoveL(at(Xj, 0.8 * e), 0.5, zone=0.01),
             MoveJ(q0, 0.5, zone=0.02), MoveL(at(X0, 0.5 * f), 0.5, zone=0.01), MoveJ(qj, 0.5, zone=0.0)]
    if r.dof != 6:  # a position-only arm: the poses its joints make at the targets (no orientation to ignore)
        from pitom.robot.ik import ik
        fixed, qp = [], q0
        for mv in moves:
            if isinstance(mv, MoveJ):
                fixed.append(mv)
                qp = mv.target
                continue
            qp = ik(r, mv.target, qp)
            X = np.asarray(r.fk(qp))
            fixed.append(MoveL(X, mv.speed, zone=mv.zone) if isinstance(mv, MoveL) else
                         MoveC(mv.via, X, mv.speed, zone=mv.zone))
        moves = fixed

    c0 = time.thread_time()
    ex = Executor(r, q0, warm=warm)
    construct = time.thread_time() - c0
    print("ARRIVALS BEGIN", flush=True)
    rows = []
    for mv in moves:
        before = loaded_kernels()
        c0 = time.thread_time()
        ex.submit(mv)
        cpu = time.thread_time() - c0
        after = loaded_kernels()
        rep = [ev for ev in ex.events if ev.kind == "replan"][-1]
        rows.append({"kind": mv.kind, "blended": bool(rep.detail["blended"]), "cpu": cpu,
                     "loaded": sum(n - before.get(k, 0) for k, n in after.items())})
        for _ in range(8):
            ex.step()
    print("ARRIVALS END", flush=True)
    while not ex.done:
        ex.step()

    from bench_motion import anchor_line, toppra_cpu

    line = anchor_line(pitom.load_robot("puma560"))
    toppra_cpu(pitom.load_robot("puma560"), line, reps=1)
    topp = toppra_cpu(pitom.load_robot("puma560"), line, reps=5)
    print("RESULT " + json.dumps({"warm": warm, "construct": construct, "rows": rows, "toppra": topp}), flush=True)


def run_child(warm, robot_name, debug_cache, cache_dir):
    env = dict(os.environ)
    if debug_cache:
        env["NUMBA_DEBUG_CACHE"] = "1"
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run([sys.executable, __file__, "--child", "1" if warm else "0", robot_name], env=env,
                         capture_output=True, text=True, check=True).stdout.splitlines()
    res = json.loads(next(x for x in out if x.startswith("RESULT "))[7:])
    a, b = out.index("ARRIVALS BEGIN"), out.index("ARRIVALS END")
    res["numba_loads"] = sum(1 for x in out[a:b] if "data loaded" in x)
    return res


def main(argv):
    pairs = int(next((a for a in argv if a.isdigit()), 5))
    debug_cache, cold = "--debug-cache" in argv, "--cold" in argv
    robot_name = argv[argv.index("--robot") + 1] if "--robot" in argv else "puma560"
    print(f"{robot_name}, {pairs} pairs of fresh processes (warm-up / none, alternating), numba cache "
          f"{'EMPTY (compiles)' if cold else 'warm'}; {time.strftime('%H:%M UTC', time.gmtime())}")
    res = {True: [], False: []}
    for i in range(pairs):
        for warm in ((True, False) if i % 2 == 0 else (False, True)):
            with tempfile.TemporaryDirectory() as tmp:
                res[warm].append(run_child(warm, robot_name, debug_cache, tmp if cold else None))
    for warm in (False, True):
        runs = res[warm]
        label = "warm=True " if warm else "warm=False"
        con = [r["construct"] for r in runs]
        topp = statistics.median(r["toppra"] for r in runs)
        firsts = [[row for row in r["rows"] if row["blended"]][:N_FIRST] for r in runs]
        laters = [row["cpu"] for r in runs for row in [x for x in r["rows"] if x["blended"]][N_FIRST:]]
        print(f"\n{label}: Executor construction CPU median {1e3 * statistics.median(con):.1f} ms "
              f"(min {1e3 * min(con):.1f}, max {1e3 * max(con):.1f}); TOPP-RA(100) {1e3 * topp:.2f} ms")
        print("  first arrival (at rest):   CPU median "
              f"{1e3 * statistics.median(r['rows'][0]['cpu'] for r in runs):.2f} ms, kernels loaded "
              f"{[r['rows'][0]['loaded'] for r in runs]}")
        for k in range(N_FIRST):
            cpus = [f[k]["cpu"] for f in firsts if len(f) > k]
            rel = [f[k]["cpu"] / r["toppra"] for f, r in zip(firsts, runs) if len(f) > k]
            kinds = sorted({f[k]["kind"] for f in firsts if len(f) > k})
            print(f"  blended arrival {k + 1} ({'/'.join(kinds)}): CPU median {1e3 * statistics.median(cpus):7.2f} ms "
                  f"(max {1e3 * max(cpus):7.2f}), / TOPP-RA {statistics.median(rel):6.2f}, kernels loaded "
                  f"{[f[k]['loaded'] for f in firsts if len(f) > k]}")
        tot = [sum(x["cpu"] for x in f) for f in firsts]
        print(f"  sum of the first {N_FIRST} blended arrivals: median {1e3 * statistics.median(tot):.1f} ms "
              f"(/ TOPP-RA {statistics.median(t / r['toppra'] for t, r in zip(tot, runs)):.1f}); later blended "
              f"arrivals median {1e3 * statistics.median(laters):.2f} ms" if laters else "")
        print(f"  kernels loaded inside all arrivals: {[sum(x['loaded'] for x in r['rows']) for r in runs]}"
              + (f"; numba's 'data loaded' lines inside them: {[r['numba_loads'] for r in runs]}" if debug_cache else ""))


if __name__ == "__main__":
    if len(sys.argv) >= 4 and sys.argv[1] == "--child":
        child(sys.argv[2] == "1", sys.argv[3])
    else:
        main(sys.argv[1:])
