"""Real-time factor of the 6-DOF puma560 closed loop (issue 2's benchmark).

Motor-side cascaded PD + rigid feedforward at 2.5 kHz, reference at 500 Hz (a smooth 0.5 Hz sweep of
all joints), RK4 at the servo period, logging on, 2 s of motion. The anchor, run in the same process,
is the same loop with the plant evaluated by Pinocchio's ``aba`` from numpy code; a second anchor
line times one Pinocchio ``aba`` call against one compiled ABA call. The plant's motor friction is
its default, Karnopp's stick–slip law; the compiled loop is also timed under the sign() law of (3.1)
(the ratio Karnopp / sign is the cost of the stick–slip decision).

    .venv/bin/python benchmarks/bench_sim_realtime.py [--repeat 5]

Prints the best-of-N real-time factor (simulated seconds per wall second) of each backend and the
ratio. Absolute times on a shared 2-core machine are noise; read the ratio.
"""

from __future__ import annotations

import argparse
import timeit

import numpy as np
import pinocchio as pin

import pitom
from pitom.control import CascadedPD, CascadedPDGains, FunctionReference
from pitom.sim import ElasticPlant, Simulator
from pitom.sim import _compiled


def closed_loop(backend: str, friction: str = "karnopp"):
    robot = pitom.load_robot("puma560")
    q0 = robot.configuration("qn")
    plant = ElasticPlant(robot, backend=backend, friction=friction)
    x0 = plant.rest_state_for_motor(robot.drive.gear_ratio * q0)
    ctrl = CascadedPD(robot, CascadedPDGains.by_bandwidth(robot, q0))
    s6 = np.array([1.0, 1.0, -1.0, 1.0, 1.0, 1.0])
    w = 2 * np.pi * 0.5

    def ref(t):
        s = np.sin(w * t)
        c = np.cos(w * t)
        return q0 + 0.3 * s * s6, 0.3 * w * c * s6, -0.3 * w * w * s * s6

    return Simulator(plant, ctrl, FunctionReference(ref)), x0


def best_rtf(backend: str, repeat: int, duration: float = 2.0, friction: str = "karnopp") -> tuple[float, str]:
    sim, x0 = closed_loop(backend, friction)
    sim.run(0.01, x0)  # warm-up (numba's cached compile is loaded here)
    best = 0.0
    for _ in range(repeat):
        res = sim.run(duration, x0)
        if not res.completed:
            raise SystemExit(f"benchmark run did not complete: {res.message}")
        best = max(best, duration / res.wall_time)
    return best, res.message


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    rtf_c, msg = best_rtf("compiled", args.repeat)
    rtf_p, _ = best_rtf("pinocchio", max(1, args.repeat // 2))
    rtf_s, _ = best_rtf("compiled", args.repeat, friction="sign")
    print("puma560 closed loop, cascaded PD + rigid FF at 2.5 kHz, RK4, logging on, 2 s of motion, Karnopp friction")
    print(f"  compiled plant   : real-time factor {rtf_c:6.1f}x   ({msg})")
    print(f"  compiled, sign() : real-time factor {rtf_s:6.1f}x   (the plain law of (3.1); ratio Karnopp / sign "
          f"{rtf_c / rtf_s:4.2f})")
    print(f"  pinocchio plant  : real-time factor {rtf_p:6.1f}x   (anchor, same loop, pin.aba from numpy)")
    print(f"  ratio compiled / pinocchio: {rtf_c / rtf_p:5.2f}")
    robot = pitom.load_robot("puma560")
    data = robot.model.createData()
    parent, geom = robot.kernels.dynamics.arrays[:2]  # the compiled chain's model arrays
    W = np.zeros(_compiled.workspace_size(6))
    q, qd, tau = np.random.default_rng(0).normal(size=(3, 6))
    _compiled.aba(parent, geom, q, qd, tau, W)
    n = 20000
    t_pin = min(timeit.repeat(lambda: pin.aba(robot.model, data, q, qd, tau), number=n, repeat=3)) / n
    t_nb = min(timeit.repeat(lambda: _compiled.aba(parent, geom, q, qd, tau, W), number=n, repeat=3)) / n
    print(f"  one ABA call from Python: pinocchio {1e6 * t_pin:.2f} us, compiled {1e6 * t_nb:.2f} us "
          f"(ratio {t_nb / t_pin:.2f})")
    print(f"  target >= 20x real time: {'met' if rtf_c >= 20 else 'NOT met'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
