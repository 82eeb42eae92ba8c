"""Statement timing of one function inside benchmark 1's arrivals (bench_motion.latency, 40 programs): every statement
of the function (at any depth) gets a clock read before it, so each statement's time runs to the next statement
executed (a call's time is on its line). Per statement: the mean over calls of the values below their 98th
percentile (a preempted call on a shared machine left out), the median where it ran, how often it ran per call.

The clock is time.perf_counter_ns (≈ 0.1 µs a read here; time.thread_time_ns costs ≈ 1.5 µs a read, which is also
what each wrapper of ``bench_motion.py --profile`` adds to its parent row). Statements on one line with their
compound header (``if x: return``) are timed with the header.

Run:  [PYTHONPATH=<tree>] .venv/bin/python benchmarks/arrival_lines.py MODULE QUALNAME [ROWS]
  e.g. benchmarks/arrival_lines.py pitom.planning.tvp TVPPlanner._run 30
       benchmarks/arrival_lines.py pitom.motion.planner MotionPlanner.solve_chain
"""
from __future__ import annotations

import ast
import importlib
import inspect
import sys
import textwrap
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "motion"))

import pitom  # noqa: E402
from bench_motion import latency, warm_python_klc  # noqa: E402
from motion_support import cartesian_program  # noqa: E402


def instrumented(mod, qual):
    """(owner, name, the function with a clock read before each statement, its source lines, the reads list)."""
    owner = mod
    parts = qual.split(".")
    for p in parts[:-1]:
        owner = getattr(owner, p)
    src = textwrap.dedent(inspect.getsource(getattr(owner, parts[-1]))).splitlines()
    fdef = ast.parse("\n".join(src)).body[0]
    method = isinstance(owner, type) and isinstance(vars(owner).get(parts[-1]), (classmethod, staticmethod))
    if method:  # (a classmethod or staticmethod: its decorator line(s) dropped, the function instrumented and wrapped again)
        kind = type(vars(owner)[parts[-1]])
        src = src[fdef.lineno - 1:]
        fdef = ast.parse("\n".join(src)).body[0]
    at = {}
    for node in ast.walk(fdef):
        for fld in ("body", "orelse", "finalbody", "handlers"):
            body = getattr(node, fld, None)
            for st in body if isinstance(body, list) else ():
                if not isinstance(st, ast.stmt) or (isinstance(st, ast.Expr) and isinstance(st.value, ast.Constant)):
                    continue
                line = src[st.lineno - 1]
                if line.lstrip().startswith(("elif", "else", "except", "finally")):
                    continue
                if len(line) - len(line.lstrip()) == st.col_offset:
                    at[st.lineno] = st.col_offset
    out = []
    for i, line in enumerate(src, 1):
        if i in at and i != 1:
            out.append(" " * at[i] + f"_TT.append(({i}, _tn()))")
        out.append(line)
    ns = dict(vars(mod))
    ns["_TT"], ns["_tn"] = [], time.perf_counter_ns
    exec(compile("\n".join(out), f"<{qual}, instrumented>", "exec"), ns)
    fn = ns[parts[-1]]
    if method:
        fn = kind(fn)
    return owner, parts[-1], fn, src, ns["_TT"]


def main(argv):
    modname, qual = argv[:2]
    rows = int(argv[2]) if len(argv) > 2 else 30
    owner, name, inst, src, reads = instrumented(importlib.import_module(modname), qual)
    acc: dict = {}
    n_calls = [0]

    call = inst.__get__(None, owner) if isinstance(inst, classmethod) else (
        inst.__func__ if isinstance(inst, staticmethod) else inst)

    def wrapper(*a, **k):
        reads.clear()
        try:
            return call(*a, **k)
        finally:
            reads.append((None, time.perf_counter_ns()))
            per: dict = {}
            for (l0, t0), (_, t1) in zip(reads[:-1], reads[1:]):
                per[l0] = per.get(l0, 0) + t1 - t0
            for l0, x in per.items():
                acc.setdefault(l0, []).append(x)
            n_calls[0] += 1

    robot = pitom.load_robot("puma560")
    rng = np.random.default_rng(11)
    programs = [cartesian_program(rng, robot) for _ in range(40)]
    latency(robot, programs[:2])  # warm-up, as bench_motion
    warm_python_klc(robot)
    original = vars(owner)[name] if isinstance(owner, type) and name in vars(owner) else getattr(owner, name)
    setattr(owner, name, staticmethod(wrapper) if isinstance(inst, (classmethod, staticmethod)) else wrapper)
    try:
        latency(robot, programs)
    finally:
        setattr(owner, name, original)
    n = n_calls[0]
    print(f"{qual}: {n} calls in benchmark 1's arrivals ({pitom.__file__})")
    mean = {l: sum(v for v in xs if v <= np.quantile(xs, 0.98)) / n for l, xs in acc.items()}
    for l in sorted(acc, key=lambda x: -mean[x])[:rows]:
        print(f"  {mean[l] / 1e3:8.2f} µs  (median {np.median(acc[l]) / 1e3:7.2f}, runs/call {len(acc[l]) / n:4.2f})  "
              f"L{l}: {src[l - 1].strip()[:90]}")


if __name__ == "__main__":
    main(sys.argv[1:])
