"""The motion-control schemes ``pitom run`` compares (thesis Table 5.3, and the f-SPC of Chapter 6).

=============  ==========================================  ==========================================
scheme         pre-filter (double SMA, windows T₁ + T₂)     servo (2.5 kHz)
=============  ==========================================  ==========================================
conventional   "4 Hz BW": 160 ms = 100 ms + 60 ms           cascaded PD + rigid feedforward (3.6)
proposed       "8 Hz BW": 80 ms = 50 ms + 30 ms             cascaded PD + elastic feedforward (4.27)
fspc           as proposed                                  f-SPC (6.72) on joints 1–3, PD + (4.27)
=============  ==========================================  ==========================================

Every scheme runs on the time-optimal TVP of the motion (5.2) with the program's speeds and the
torque limit scaled (80 % in Section 5.5). The window sizes are the thesis' own (Section 5.5:
"160 ms (100 ms, 60 ms)" and "80 ms (50 ms, 30 ms)"); a filter of total length T is split in the
same 5 : 3 ratio, rounded to whole trajectory periods (2 ms). The cascaded PD has the thesis'
bandwidths, 100 Hz inner and 10 Hz outer loop (Section 4.3), tuned at the start pose.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import PitomError

TRAJECTORY_PERIOD = 2e-3  # [s] the reference rate, 500 Hz (Hi5a, Section 5.5)
SPLIT = 5.0 / 8.0  # T₁ / (T₁ + T₂) of the thesis' filters (100/160, 50/80)


@dataclass(frozen=True)
class Scheme:
    name: str
    label: str  # plain words for tables and the report
    window_total: float  # [s] default T₁ + T₂ of the double SMA
    servo: str  # "rigid" | "elastic" | "fspc"


SCHEMES = {
    "conventional": Scheme("conventional", "TVP + 160 ms double SMA + PD with rigid-body feedforward", 0.160, "rigid"),
    "proposed": Scheme("proposed", "TVP + 80 ms double SMA + PD with elastic-joint feedforward", 0.080, "elastic"),
    "fspc": Scheme("fspc", "TVP + 80 ms double SMA + f-SPC (joints 1-3) with elastic feedforward", 0.080, "fspc"),
}


def windows_for(total: float) -> tuple[float, float]:
    """(T₁, T₂) [s] of a double SMA of total length ``total`` [s], split 5 : 3 (Section 5.5), each a
    whole number (≥ 1) of trajectory periods."""
    if not (total > 0):
        raise PitomError(f"a pre-filter length must be > 0 s, got {total!r}")
    n = max(2, int(round(total / TRAJECTORY_PERIOD)))
    n1 = max(1, int(round(SPLIT * n)))
    n2 = max(1, n - n1)
    return round(n1 * TRAJECTORY_PERIOD, 9), round(n2 * TRAJECTORY_PERIOD, 9)


def controller_for(scheme: Scheme, robot, q0):
    """The servo of ``scheme`` tuned at q0 [rad]."""
    from ..control import CascadedPD, CascadedPDGains
    from ..control.pd import Feedforward

    gains = CascadedPDGains.by_bandwidth(robot, q0, velocity_bandwidth=100.0, position_bandwidth=10.0)
    if scheme.servo == "rigid":
        return CascadedPD(robot, gains, feedforward=Feedforward.RIGID)
    if scheme.servo == "elastic":
        return CascadedPD(robot, gains, feedforward=Feedforward.ELASTIC)
    from ..control.spc import GainMethod
    from ..studies.spc import fspc

    joints = (0, 1, 2) if robot.dof >= 3 else None
    return fspc(robot, robot, q0, GainMethod.FULL, 7.0, 0.7, 2.5, joints=joints)


def start_state(scheme: Scheme, plant, q0):
    """The plant at rest at q0 under the scheme's servo: the rigid-feedforward PD holds the motors at
    r q0 (the links sag in the springs); the elastic schemes hold the links at q0 (4.29)."""
    if scheme.servo == "rigid":
        return plant.rest_state_for_motor(plant.robot.drive.gear_ratio * q0)
    return plant.static_equilibrium(q0)[0]
