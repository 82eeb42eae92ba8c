"""The main job on the embedded default (``make demo``): puma560 moves joint 2 with a rest-to-rest
trapezoidal velocity profile under the industrial default servo (cascaded PD on the motor side plus
rigid feedforward, "Controller 4"), on the elastic plant at 2.5 kHz with the reference at 500 Hz.
It prints the residual link vibration after the reference stops and writes a figure.

A TVP excites the joint elasticity (Section 3.3): this run shows the vibration that the rest of
pitom (time-optimal planning along paths, elastic feedforward, f-SPC) is there to remove.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .analysis.metrics import residual_vibration, tcp_positions, tracking_error
from .control import CascadedPD, CascadedPDGains, FunctionReference
from .errors import PitomError
from .robot import load_robot
from .robot.modes import locked_motor_modes
from .sim import ElasticPlant, Simulator


def trapezoid(distance: float, v_max: float, a_max: float):
    """Rest-to-rest trapezoidal profile of ``distance`` [rad] → (fn(t) -> (p, v, a), duration [s])."""
    if not (v_max > 0 and a_max > 0):
        raise PitomError("trapezoid needs v_max > 0 and a_max > 0")
    d = abs(distance)
    sign = np.sign(distance)
    t_a = v_max / a_max
    if a_max * t_a**2 > d:  # triangular: never reaches v_max
        t_a = np.sqrt(d / a_max)
        v_max = a_max * t_a
    t_c = d / v_max - t_a
    T = 2 * t_a + t_c

    def fn(t: float):
        if t <= 0:
            return 0.0, 0.0, 0.0
        if t < t_a:
            return sign * 0.5 * a_max * t * t, sign * a_max * t, sign * a_max
        if t < t_a + t_c:
            return sign * (0.5 * a_max * t_a**2 + v_max * (t - t_a)), sign * v_max, 0.0
        if t < T:
            tr = T - t
            return sign * (d - 0.5 * a_max * tr * tr), sign * a_max * tr, -sign * a_max
        return sign * d, 0.0, 0.0

    return fn, T


@dataclass(frozen=True)
class DemoResult:
    robot: str
    joint: int
    move_time: float
    lowest_modes: np.ndarray
    link_vibration: float  # [rad] residual link vibration of the moving joint after the stop
    tcp_vibration: float  # [m] residual TCP vibration after the stop
    tcp_error_peak: float  # [m] peak TCP deviation from the reference during the move
    realtime_factor: float
    stop_reason: str
    figure: Path | None


def run_demo(robot_name: str = "puma560", joint: int = 2, distance: float = 0.5, out: str | Path | None = "demo-out",
             duration: float = 1.6, progress=None) -> DemoResult:
    """Run the demo; ``joint`` is 1-based. Returns the measured figures (and writes the plot)."""
    robot = load_robot(robot_name)
    j = joint - 1
    if not 0 <= j < robot.dof:
        raise PitomError(f"{robot.name} has joints 1..{robot.dof}, not {joint}")
    q0 = robot.configuration("home").copy()
    v_max = 0.8 * robot.limits.qd_max[j]
    a_max = 8.0  # [rad/s²]; gravity and inertia of puma560 joint 2 leave torque for this at home
    fn1, T = trapezoid(distance, v_max, a_max)

    def ref(t):
        p, v, a = fn1(t)
        q = q0.copy()
        qd = np.zeros(robot.dof)
        qdd = np.zeros(robot.dof)
        q[j] += p
        qd[j] = v
        qdd[j] = a
        return q, qd, qdd

    plant = ElasticPlant(robot)
    x0 = plant.rest_state_for_motor(robot.drive.gear_ratio * q0)  # at rest under the servo: q_m = r q0
    ctrl = CascadedPD(robot, CascadedPDGains.by_bandwidth(robot, q0), feedforward=True)
    sim = Simulator(plant, ctrl, FunctionReference(ref))
    res = sim.run(max(duration, T + 0.5), x0, progress=progress)
    log = res.log
    vib = residual_vibration(log.t, log.q_r[:, j], T)
    tcp = tcp_positions(robot, log.q_r)
    tcp_ref = tcp_positions(robot, log.reference_interpolated()[0])
    tcp_vib = residual_vibration(log.t, tcp, T)
    peak, _ = tracking_error(log.t, tcp_ref, tcp, t1=T)
    fig = None
    if out is not None:
        from .report.figures import plot_step_response

        fig = plot_step_response(
            log, robot, j, T, Path(out) / "demo.png",
            title=f"{robot.name}: joint {joint} TVP move, cascaded PD + rigid feedforward",
        )
    return DemoResult(
        robot=robot.name,
        joint=joint,
        move_time=T,
        lowest_modes=locked_motor_modes(robot, q0).frequencies[:2],
        link_vibration=vib.amplitude,
        tcp_vibration=tcp_vib.amplitude,
        tcp_error_peak=peak,
        realtime_factor=log.t[-1] / res.wall_time if res.wall_time > 0 else float("inf"),
        stop_reason=res.message,
        figure=fig,
    )
