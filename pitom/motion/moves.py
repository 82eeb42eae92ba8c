"""The moves of a motion program (RAPID-like): MoveJ, MoveL, MoveC and Wait.

Each move is a frozen value object, checked at construction (a bad argument raises
:class:`~pitom.errors.MotionError` naming the move by its ``name`` when given). Targets are
resolved against the robot only when the program is planned (:func:`pitom.motion.plan_motion`):

* ``target``: a joint vector (dof,) [rad] or a (4, 4) TCP pose [m] in the base frame (a (3,) TCP
  position for a planar 2R arm). A pose is solved by inverse kinematics on the branch nearest the
  previous target (:func:`pitom.robot.ik.ik` with ``q_near`` = the previous joint target).
* ``speed``: for MoveJ a fraction in (0, 1] of the joint speed limits qd_max (every joint's limit is
  scaled); for MoveL / MoveC the TCP speed [m/s] (> 0), a cap ṡ ≤ v/‖p'(s)‖ on the path speed, so
  the programmed TCP speed is never exceeded.
* ``zone``: the blend radius [m] at the move's target (the corner to the next move); 0 is a fine
  point, the robot stops there.
* ``name``: an optional label ("line 12: MoveL p2") used in every error and event of the move.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import MotionError, is_real, shown
from ..robot.ik import rotation_log


def _label(index, name) -> str:
    """How errors and events name a move: 'move 3 ("line 12: MoveL p2")'."""
    where = f"move {index}" if index is not None else "move"
    return f'{where} ("{name}")' if name else where


_real = is_real  # the motion stage's real-number check: pitom.errors.is_real (the planner imports this name)


#: [rad] a pose target's rotation that a position-only robot (planar2: its IK solves the TCP position) misses by more
#: than this is reported as an ``orientation_ignored`` event (not refused: programs' robtargets always carry one)
ORIENTATION_TOL = 1e-6


def orientation_ignored(robot, target, q, label) -> dict | None:
    """The ``orientation_ignored`` event detail of a move to the pose ``target`` (4, 4) that a position-only robot
    ends at ``q``: the angle [rad] of R_target R(q)ᵀ (the rotation the arm does not make, the geodesic angle
    ‖log(R_target R(q)ᵀ)‖), or None when it is within :data:`ORIENTATION_TOL`."""
    R = np.asarray(robot.fk(q), dtype=float)[:3, :3]
    angle = float(np.linalg.norm(rotation_log(np.asarray(target, dtype=float)[:3, :3] @ R.T)))
    if not angle > ORIENTATION_TOL:
        return None
    return {"move": str(label), "angle_rad": angle, "tolerance_rad": ORIENTATION_TOL,
            "reason": f"{robot.name} reaches the target's position only: its rotation differs by {angle:.6g} rad "
                      "from the one the arm has there, which the motion keeps"}


def _check_name(name, kind):
    if name is not None and not isinstance(name, str):
        raise MotionError(f"{kind}: name must be a str or None, got {type(name).__name__}")
    return name


def _check_number(value, what, kind, name, *, lo=0.0, lo_open=True, hi=None):
    who = _label(None, name) if name else kind
    if not _real(value) or not math.isfinite(float(value)):
        raise MotionError(f"{who}: {what} must be a finite real number, got {shown(value)}")
    v = float(value)
    if (lo_open and not v > lo) or (not lo_open and not v >= lo):
        raise MotionError(f"{who}: {what} must be {'>' if lo_open else '≥'} {lo:g}, got {v!r}")
    if hi is not None and v > hi:
        raise MotionError(f"{who}: {what} must be ≤ {hi:g}, got {v!r}")
    return v


def _check_target(target, what, kind, name):
    who = _label(None, name) if name else kind
    if isinstance(target, (str, bytes)) or target is None:
        raise MotionError(f"{who}: {what} must be a joint vector or a (4, 4) pose, got {target!r}")
    try:  # the dtype is checked before any float cast (a complex target cast first warned ComplexWarning)
        raw = np.asarray(target)
        arr = np.array(raw, dtype=float) if raw.dtype.kind in "iufO" else None
    except (TypeError, ValueError):
        raise MotionError(f"{who}: {what} must be a joint vector or a (4, 4) pose of real numbers, "
                          f"got {type(target).__name__}") from None
    if raw.dtype.kind not in "iuf":
        raise MotionError(f"{who}: {what} must hold real numbers, got dtype {raw.dtype}")
    if not (arr.ndim == 1 and arr.size > 0) and arr.shape != (4, 4):
        raise MotionError(f"{who}: {what} must be a joint vector (dof,) or a (4, 4) pose, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise MotionError(f"{who}: {what} has non-finite entries")
    arr.setflags(write=False)
    return arr


def _check_move(move, kind, speed_what, speed_hi=None):
    """Check (and freeze) the name, target, speed and zone of a motion (MotionError naming it)."""
    _check_name(move.name, kind)
    object.__setattr__(move, "target", _check_target(move.target, "target", kind, move.name))
    object.__setattr__(move, "speed", _check_number(move.speed, speed_what, kind, move.name, hi=speed_hi))
    object.__setattr__(move, "zone", _check_number(move.zone, "zone [m]", kind, move.name, lo_open=False))


@dataclass(frozen=True, eq=False)
class MoveJ:
    """Joint-space line to ``target``; ``speed`` a fraction in (0, 1] of qd_max; ``zone`` [m]."""

    target: np.ndarray
    speed: float = 1.0
    zone: float = 0.0
    name: str | None = None

    kind = "joint"

    def __post_init__(self):
        _check_move(self, "MoveJ", "speed (fraction of qd_max)", speed_hi=1.0)


@dataclass(frozen=True, eq=False)
class MoveL:
    """Cartesian line to ``target`` at TCP speed ``speed`` [m/s]; ``zone`` [m]."""

    target: np.ndarray
    speed: float
    zone: float = 0.0
    name: str | None = None

    kind = "line"

    def __post_init__(self):
        _check_move(self, "MoveL", "speed [m/s]")


@dataclass(frozen=True, eq=False)
class MoveC:
    """Cartesian circular arc through ``via`` ((4, 4) pose or (3,) point [m]) to ``target``, TCP speed
    ``speed`` [m/s]; ``zone`` [m]. The orientation slerps from the start to the target (a via pose's
    rotation is not used)."""

    via: np.ndarray
    target: np.ndarray
    speed: float
    zone: float = 0.0
    name: str | None = None

    kind = "arc"

    def __post_init__(self):
        _check_name(self.name, "MoveC")
        via = _check_target(self.via, "via", "MoveC", self.name)
        if via.shape == (4, 4):
            via = np.array(via[:3, 3])
            via.setflags(write=False)
        elif via.shape != (3,):
            raise MotionError(f"{_label(None, self.name) if self.name else 'MoveC'}: via must be a (4, 4) pose "
                              f"or a (3,) point, got shape {via.shape}")
        object.__setattr__(self, "via", via)
        _check_move(self, "MoveC", "speed [m/s]")


@dataclass(frozen=True, eq=False)
class Wait:
    """Stand still for ``duration`` [s] (RAPID WaitTime); acts as a fine point (the robot stops
    before it)."""

    duration: float
    name: str | None = None

    kind = "wait"
    zone = 0.0

    def __post_init__(self):
        _check_name(self.name, "Wait")
        object.__setattr__(self, "duration", _check_number(self.duration, "duration [s]", "Wait", self.name,
                                                           lo_open=False))


MOVES = (MoveJ, MoveL, MoveC, Wait)
