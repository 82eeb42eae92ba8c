"""Benchmark 1 of ``bench_motion.py`` alone (the replanning latency; no cycle-time benchmark 2): the same programs,
warm-up, anchors and figures as its part 1 — for A/B pairs of the compiled planner (task lat13), where benchmark 2's
minutes per run only stretch a pair over the machine's drift.

Run:  [PYTHONPATH=<tree>] .venv/bin/python benchmarks/bench_motion1.py [--quick]
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bench_motion as B  # noqa: E402
import pitom  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    robot = pitom.load_robot("puma560")
    n_prog = 10 if args.quick else 40
    rng = np.random.default_rng(11)
    programs = [B.cartesian_program(rng, robot) for _ in range(n_prog)]
    B.latency(robot, programs[:2])  # warm-up (numba caches, first-use checks)
    B.warm_python_klc(robot)
    topp0 = B.toppra_cpu(robot, B.anchor_line(robot))
    r = B.latency(robot, programs, B.anchor_line(robot))
    topp = min(topp0, B.toppra_cpu(robot, B.anchor_line(robot)))
    b = r["blended"].astype(bool)
    cpu = r["cpu"][b]
    print(f"pitom {pitom.__file__}; load {os.getloadavg()[0]:.2f}; blended arrivals {b.sum()} over {n_prog} programs; "
          f"plans median {np.median(r['plans'][b]):.0f}, DT median {np.median(r['dts'][b]):.0f}")
    print(f"   CPU per blended arrival median {1e3 * np.median(cpu):.3f} ms, p99 {1e3 * np.quantile(cpu, 0.99):.3f} ms; "
          f"TOPP-RA(100) {1e3 * topp:.3f} ms CPU; latency / TOPP-RA median {np.median(cpu) / topp:.3f}, "
          f"p99 {np.quantile(cpu, 0.99) / topp:.3f}")


if __name__ == "__main__":
    main()
