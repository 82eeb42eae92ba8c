"""Cost of the Robot methods' input checks (``Robot._vec`` / ``_map``) on the single-configuration path.

Times, in CPU time (``time.thread_time``) per call, best of --repeat blocks of --number calls, on puma560:
``inverse_dynamics(q, qd, qdd)`` (the 1-D fast path), ``gravity(q)``, ``fk(q)`` and a time-first
``inverse_dynamics`` of 100 rows; the anchor, in the same process, is Pinocchio's own ``rnea`` /
``computeGeneralizedGravity`` call on the same arrays (no checks), and the ratio method / anchor is printed. Run it
under two trees in alternating pairs (PYTHONPATH=<tree>) to A/B a change of the checks.

    .venv/bin/python benchmarks/bench_robot_input.py [--repeat 7] [--number 20000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pinocchio as pin

import pitom


def per_call(fn, number: int, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.thread_time()
        for _ in range(number):
            fn()
        best = min(best, (time.thread_time() - t0) / number)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--number", type=int, default=20000)
    args = ap.parse_args(argv)
    robot = pitom.load_robot("puma560")
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(0)
    q, qd, qdd = rng.normal(size=(3, 6))
    Q, QD, QDD = rng.normal(size=(3, 100, 6))
    n, r = args.number, args.repeat
    rows = [
        ("inverse_dynamics(q, qd, qdd)", lambda: robot.inverse_dynamics(q, qd, qdd),
         lambda: pin.rnea(model, data, q, qd, qdd), n),
        ("gravity(q)", lambda: robot.gravity(q), lambda: pin.computeGeneralizedGravity(model, data, q), n),
        ("fk(q)", lambda: robot.fk(q), lambda: pin.forwardKinematics(model, data, q), n),
        ("inverse_dynamics, 100 rows", lambda: robot.inverse_dynamics(Q, QD, QDD),
         lambda: [pin.rnea(model, data, Q[i], QD[i], QDD[i]) for i in range(100)], max(1, n // 100)),
    ]
    print(f"puma560, CPU time per call, best of {r} blocks (anchor: Pinocchio's call alone, same process)")
    for name, method, anchor, k in rows:
        t_m, t_a = per_call(method, k, r), per_call(anchor, k, r)
        print(f"  {name:30s} {1e6 * t_m:8.2f} us   anchor {1e6 * t_a:8.2f} us   ratio {t_m / t_a:5.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
