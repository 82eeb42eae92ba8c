"""Cost of the safety stop's motor setpoint (usertrial2 Q1) in the closed loop.

puma560, 2.5 kHz, RK4, 1 s holding a slow 0.5 Hz sweep. Times (CPU, ``time.thread_time``) of the
loop with three controllers in alternating rounds in one process:

* rigid PD (3.6) as it is: ``motor_setpoint`` is None, the loop asks for it every servo tick;
* the anchor: the same rigid PD with the attribute hidden (``hasattr`` false, the loop's old path);
* PD + elastic FF (4.27): the setpoint of (4.29) is converted and checked every tick.

    .venv/bin/python benchmarks/bench_sim_setpoint.py [--rounds 5]

Prints the medians and the ratios rigid / anchor (the overhead of asking) and elastic / rigid.
Run it under PYTHONPATH=<main> for the elastic/rigid ratio before the change (the anchor line then
measures nothing new).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import pitom
from pitom.control import CascadedPD, CascadedPDGains, Feedforward, FunctionReference
from pitom.sim import ElasticPlant, SafetyLimits, Simulator


class _Hidden:
    """The rigid PD without a ``motor_setpoint`` attribute (delegates command/reset/period)."""

    def __init__(self, inner):
        self._inner = inner
        self.period = inner.period

    def reset(self, t0, m):
        self._inner.reset(t0, m)

    def command(self, t, m, ref):
        return self._inner.command(t, m, ref)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    robot = pitom.load_robot("puma560")
    q0 = robot.configuration("qn")
    plant = ElasticPlant(robot)
    w = 2 * np.pi * 0.5
    a = 0.05

    def ref(t):
        s, c = np.sin(w * t), np.cos(w * t)
        one = np.ones(robot.dof)
        return (q0 + a * s * one, a * w * c * one, -a * w * w * s * one, -a * w**3 * c * one, a * w**4 * s * one)

    gains = CascadedPDGains.by_bandwidth(robot, q0)
    make = {
        "rigid": lambda: CascadedPD(robot, gains, feedforward=Feedforward.RIGID),
        "anchor": lambda: _Hidden(CascadedPD(robot, gains, feedforward=Feedforward.RIGID)),
        "elastic": lambda: CascadedPD(robot, gains, feedforward=Feedforward.ELASTIC),
    }
    x_rigid = plant.rest_state_for_motor(robot.drive.gear_ratio * q0)
    x_elastic = plant.static_equilibrium(q0)[0]
    times = {k: [] for k in make}
    for name in make:  # warm-up (kernels, caches)
        Simulator(plant, make[name](), FunctionReference(ref), safety=SafetyLimits(following_error=0.05)).run(
            0.05, x_elastic if name == "elastic" else x_rigid)
    for _ in range(args.rounds):
        for name in make:
            sim = Simulator(plant, make[name](), FunctionReference(ref), safety=SafetyLimits(following_error=0.05))
            t0 = time.thread_time()
            res = sim.run(1.0, x_elastic if name == "elastic" else x_rigid)
            times[name].append(time.thread_time() - t0)
            assert res.completed, (name, res.message)
    med = {k: statistics.median(v) for k, v in times.items()}
    for k, v in med.items():
        print(f"  {k:8s}: {v:.3f} s CPU per simulated second (median of {args.rounds}; min {min(times[k]):.3f})")
    print(f"  ratio rigid / anchor (asking for the setpoint): {med['rigid'] / med['anchor']:.3f}")
    print(f"  ratio elastic / rigid: {med['elastic'] / med['rigid']:.3f}")


if __name__ == "__main__":
    main()
