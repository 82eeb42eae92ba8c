"""The main job on the embedded default (``make demo``).

puma560 moves its TCP along a 50 mm half circle in a vertical plane from its home pose, rest to
rest, as fast as its torque and speed limits allow:

1. **path** — a :class:`~pitom.path.CartesianArc` (analytic IK on its branch, f′ and f″ of (5.3));
2. **plan** — the online near time-optimal TVP along it (5.2), with its dynamics-evaluation count;
3. **shape, control, simulate** — on the elastic plant (3.1) at 2.5 kHz, reference at 500 Hz, two
   motion-control systems (Section 4.3, Table 4.1):

   * the industrial practice: TVP + ZV+SMA input shaper + cascaded PD with rigid feedforward (3.6);
   * the proposed scheme: TVP + double SMA + PD with the elastic feedforward (4.27)/(4.29), the
     delay-free dynamic input shaper;

4. **measure** — cycle time, TCP path error, residual TCP vibration, motor tracking error; figures.

The same machinery runs every case of ``pitom study compare``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .studies import compare


@dataclass(frozen=True)
class DemoCase:
    label: str
    cycle_time: float  # [s]
    path_error: float  # [m] peak TCP distance to the programmed half circle while moving
    vibration: float  # [m] residual TCP vibration after the stop (oscillatory part)
    motor_error: float  # [rad] peak motor tracking error, link side
    completed: bool
    message: str


@dataclass(frozen=True)
class DemoResult:
    robot: str
    path_length: float  # [m]
    plan_duration: float  # [s]
    dynamics_evaluations: int
    jacobian_evaluations: int
    first_mode: float  # [Hz]
    cases: tuple[DemoCase, ...]
    figures: tuple[Path, ...]


def run_demo(out: str | Path | None = "demo-out", settle: float = 0.5) -> DemoResult:
    """Run the demo; writes Figures 4.9/4.10-style PNGs into ``out`` (None: no figures)."""
    options = compare.StudyOptions(settle=settle)
    st = compare.setup(options)
    results = [compare.run_case(c, st, options) for c in (compare.Case.II, compare.Case.III)]
    figures: tuple[Path, ...] = ()
    if out is not None:
        from .report.compare import plot_compare

        figures = tuple(plot_compare(st, results, out))
    cases = tuple(
        DemoCase(
            label=r.label,
            cycle_time=r.cycle_time,
            path_error=r.path_err_peak,
            vibration=r.vibration,
            motor_error=r.motor_err_peak,
            completed=r.completed,
            message=r.stop_message,
        )
        for r in results
    )
    return DemoResult(
        robot=st.robot.name,
        path_length=float(st.path.length),
        plan_duration=float(st.tvp.duration),
        dynamics_evaluations=int(st.tvp.dynamics_evaluations),
        jacobian_evaluations=int(st.tvp.jacobian_evaluations),
        first_mode=st.f_n1,
        cases=cases,
        figures=figures,
    )
