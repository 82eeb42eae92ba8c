"""From a program to resolved moves on one robot: joint targets, TCP poses, speeds, zones.

The result (:class:`CompiledProgram`) names no motion type: ``pitom.job`` turns each
:class:`ResolvedMove` into a :mod:`pitom.motion` move (the program layer sits above motion in the
one-way flow and imports only ``robot``).

* **Targets** — a robtarget is a TCP pose in the base frame (wobj0) of the program's tool; with a
  tool other than ``tool0`` (the robot file's TCP) the pose is carried to the robot's TCP,
  X_robot = X_prog · T_prog⁻¹ · T_robot (both tools fixed to the flange).
* **IK branch (confdata)** — for a robot with analytic IK (an OPW arm: puma560, heavy6) every
  solution within the joint ranges is considered and those matching the robtarget's confdata are
  kept: cf1, cf4, cf6 are the quadrants ⌊q/90°⌋ of axes 1, 4 and 6 (each axis may be shifted by
  360° inside its range to match), and bit 0 of cfx is the sign of axis 5 (1: negative), as in
  ABB's table; the other cfx bits (wrist centre in front of / behind axis 1 and the lower arm)
  are not used. Among the matches the one nearest the previous target is taken. No match, a robot
  without analytic IK (e.g. a UR5 from a URDF: damped least squares), a robtarget without confdata,
  or ``ConfJ \\Off`` / ``ConfL \\Off``: the branch nearest the previous target, with a note when
  confdata was given but not used.
* **Speeds** — MoveL/MoveC: the speeddata's TCP speed [m/s]. MoveJ/MoveAbsJ: the fraction of the
  joint speed limits at which the move's TCP chord takes |chord| / v_tcp: the move at full joint
  speed lasts T₁ = max_j |Δq_j| / q̇_max,j, so the fraction is min(1, v_tcp · T₁ / |chord|).
  ``speed`` (``--speeds``) replaces every move's v_tcp.
* **Zones** — a corner radius larger than half the shorter of its two neighbouring segments (TCP
  chords) is an error naming the instruction (the blend would need more than half a segment); the
  last move and a move before a WaitTime stop at the point (fine).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import PitomError
from .model import JointTarget, Program, ProgramError, RobTarget


@dataclass(frozen=True)
class ResolvedMove:
    """One instruction on the robot: ``kind`` "joint" | "line" | "arc" | "wait"; ``q`` the joint
    target [rad]; ``pose`` the robot-TCP target (4, 4) [m]; ``via`` the MoveC circle point (3,) [m];
    ``speed``: a fraction of q̇_max (joint) or the TCP speed [m/s] (line, arc); ``zone`` [m];
    ``duration`` [s] (wait); ``name`` "line 12:5: MoveL p2"."""

    kind: str
    q: np.ndarray
    pose: np.ndarray | None
    via: np.ndarray | None
    speed: float
    zone: float
    duration: float
    name: str


@dataclass(frozen=True)
class CompiledProgram:
    """The program on one robot: ``moves`` (:class:`ResolvedMove`), and per move (WaitTime included)
    its ``instructions`` entry, the joint target ``q_targets`` (n, dof) [rad] and the TCP target
    ``tcp_targets`` (n, 3) [m] of the robot's TCP, its zone radius ``zones`` (n,) [m]; ``q_start``
    (dof,) [rad]; ``notes``: what was decided on the user's behalf (IK branch, ignored confdata)."""

    moves: tuple
    instructions: tuple
    q_start: np.ndarray
    q_targets: np.ndarray
    tcp_targets: np.ndarray
    zones: np.ndarray
    notes: tuple


def _quadrant_fit(v: float, cf: int, lo: float, hi: float):
    """v + 2πk inside [lo, hi] whose quadrant ⌊·/(π/2)⌋ is cf, or None."""
    for k in range(-2, 3):
        c = v + 2 * math.pi * k
        if lo - 1e-9 <= c <= hi + 1e-9 and math.floor(c / (0.5 * math.pi) + 1e-12) == cf:
            return c
    return None


def conf_matches(robot, q: np.ndarray, conf: tuple):
    """``q`` shifted (by whole turns, inside the ranges) to match confdata (cf1, cf4, cf6, cfx), or
    None when it cannot (see the module docstring). Needs a 6-axis robot."""
    cf1, cf4, cf6, cfx = conf
    lo, hi = robot.limits.q_min, robot.limits.q_max
    out = np.array(q, dtype=float)
    for j, cf in ((0, cf1), (3, cf4), (5, cf6)):
        c = _quadrant_fit(out[j], cf, lo[j], hi[j])
        if c is None:
            return None
        out[j] = c
    neg5 = bool(cfx & 1)
    if abs(out[4]) > 1e-9 and (out[4] < 0) != neg5:
        return None
    return out


def _ik(robot, X, q_prev, target: RobTarget, use_conf: bool, label: str, notes: list, state: dict):
    from ..robot.ik import ik_solutions, solver_for

    try:
        analytic = solver_for(robot).kind == "opw"
        if target.conf is None or not use_conf or not analytic or robot.dof != 6:
            if target.conf is not None and use_conf and not state.get("dls_noted"):
                notes.append(f"{label}: {robot.name} has no analytic IK with confdata branches; every robtarget "
                             "takes the IK branch nearest the previous target (confdata not used)")
                state["dls_noted"] = True
            return robot.ik(X, q_prev)
        sols = ik_solutions(robot, X)
    except PitomError as exc:
        raise ProgramError(f"{label}: target {target.name} is unreachable for {robot.name}: {exc}") from None
    matches = [m for m in (conf_matches(robot, q, target.conf) for q in sols.q) if m is not None]
    if not matches:
        notes.append(f"{label}: confdata {list(target.conf)} of {target.name} matches no IK branch of {robot.name} "
                     "within the joint ranges; took the branch nearest the previous target")
        return robot.ik(X, q_prev)
    d = [float(np.linalg.norm(m - q_prev)) for m in matches]
    return matches[int(np.argmin(d))]


def _joint_target(robot, t: JointTarget, label: str) -> np.ndarray:
    q = np.array(t.joints, dtype=float)
    if q.shape != (robot.dof,):
        raise ProgramError(f"{label}: jointtarget {t.name} has {q.size} axes, {robot.name} has {robot.dof}")
    lo, hi = robot.limits.q_min, robot.limits.q_max
    for j in np.flatnonzero((q < lo - 1e-9) | (q > hi + 1e-9)):
        raise ProgramError(f"{label}: jointtarget {t.name}: axis {j + 1} at {math.degrees(q[j]):.2f} deg is outside "
                           f"its range [{math.degrees(lo[j]):.2f}, {math.degrees(hi[j]):.2f}] deg")
    return q


def _robot_pose(robot, target: RobTarget, tool) -> np.ndarray:
    X = target.pose()
    T_prog = tool.matrix()
    if T_prog is not None:
        X = X @ np.linalg.inv(T_prog) @ robot.tool
    return X


def _position_only(robot) -> bool:
    """Whether the robot's Cartesian targets are positions only (the planar 2R IK: the TCP's orientation follows)."""
    from ..robot.ik import solver_for

    try:
        return solver_for(robot).kind == "planar2r"
    except PitomError:  # (no Cartesian IK at all: joint targets only, no turn to limit either way)
        return False


def _turn(X0, X1) -> float:
    """The angle [rad] of the rotation R = R0ᵀR1 from X0's orientation to X1's (0 … π): atan2(|vee(R − Rᵀ)|/2,
    (tr R − 1)/2), which resolves small angles to rounding (acos of (tr R − 1)/2 gives ≈ 1e-8 rad for equal ones)."""
    R = X0[:3, :3].T @ X1[:3, :3]
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return math.atan2(0.5 * float(np.linalg.norm(w)), 0.5 * (float(np.trace(R)) - 1.0))


def _path_length(p0, via, p1) -> float:
    """The TCP path's length [m]: the chord of a line (via None), the arc p0 → via → p1 of a circle (its chord where
    the three points are collinear: the planner refuses that arc, naming the move)."""
    chord = float(np.linalg.norm(p1 - p0))
    if via is None:
        return chord
    a, b = p0 - via, p1 - via
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    if na <= 1e-12 or nb <= 1e-12:
        return chord
    inscribed = math.acos(min(1.0, max(-1.0, float(a @ b) / (na * nb))))  # the angle at the via, π − φ/2
    if math.sin(inscribed) <= 1e-12:
        return chord
    radius = chord / (2.0 * math.sin(inscribed))
    return radius * 2.0 * (math.pi - inscribed)  # the central angle φ of the arc through the via


def compile_program(program: Program, robot, q_start=None, *, speed: float | None = None) -> CompiledProgram:
    """The resolved moves of ``program`` on ``robot`` from ``q_start`` [rad] (default: its 'home').
    ``speed`` [m/s] replaces every move's TCP speed. Raises ProgramError naming the instruction."""
    if speed is not None and not (math.isfinite(speed) and speed > 0):
        raise ProgramError(f"the TCP speed must be > 0 m/s, got {speed!r}")
    q_prev = np.array(robot.configuration("home") if q_start is None else q_start, dtype=float)
    q0 = q_prev.copy()
    qd_max = robot.limits.qd_max
    notes: list = list(program.notes)
    state: dict = {}
    moves, instrs, qs, tcps, zones = [], [], [], [], []
    X_prev = robot.fk(q_prev)
    p_prev = X_prev[:3, 3]
    position_only = _position_only(robot)
    for ins in program.instructions:
        label = ins.what
        try:
            if ins.kind == "WaitTime":
                q, X_now = q_prev, X_prev
                moves.append(ResolvedMove("wait", q, None, None, 0.0, 0.0, ins.duration, ins.label))
            else:
                v = speed if speed is not None else ins.speed.tcp
                zone = ins.zone.radius
                if isinstance(ins.target, JointTarget):
                    q = _joint_target(robot, ins.target, label)
                    X = X_now = robot.fk(q)
                else:
                    X = _robot_pose(robot, ins.target, ins.tool)
                    q = _ik(robot, X, q_prev, ins.target, ins.use_conf, label, notes, state)
                    X_now = robot.fk(q)  # (the pose the robot reaches: the TCP of the next move's start)
                w = ins.speed.ori  # [rad/s] the reorientation speed v_ori (None: not limited by the program)
                # [rad] the tool's rotation over the move; a position-only arm (planar 2R) has no commanded
                # orientation, so v_ori does not apply to the turn its joints happen to make
                turn = 0.0 if position_only else _turn(X_prev, X_now)
                if ins.kind in ("MoveJ", "MoveAbsJ"):
                    chord = float(np.linalg.norm(X[:3, 3] - p_prev))
                    t_full = float(np.max(np.abs(q - q_prev) / qd_max))
                    # the fraction of the joint speed limits that takes the move's time to chord / v_tcp, or to
                    # turn / v_ori where the reorientation takes longer (RAPID: the slower of the two)
                    frac = 1.0 if chord <= 1e-9 or t_full <= 0 else v * t_full / chord
                    if w is not None and turn > 1e-9 and t_full > 0 and w * t_full / turn < frac:
                        frac = w * t_full / turn
                    if frac > 1.0:  # (both the TCP speed and v_ori ask more than the joints give)
                        notes.append(f"{ins.label}: {1e3 * v:g} mm/s asks more than the joint speed limits "
                                     f"allow on this move (at most {1e3 * chord / t_full:.0f} mm/s); it moves at "
                                     "full joint speed")
                        frac = 1.0
                    moves.append(ResolvedMove("joint", q, X, None, frac, zone, 0.0, ins.label))
                else:
                    via = None if ins.kind == "MoveL" else _robot_pose(robot, ins.via, ins.tool)[:3, 3]
                    length = _path_length(p_prev, via, X[:3, 3])
                    if w is not None and turn > 1e-9 and turn / w > length / v:
                        # the tool turns at a constant rate along a line or an arc (the Slerp), as the TCP moves:
                        # v_ori binds the whole move at the TCP speed length · v_ori / turn
                        if length > 1e-9:
                            notes.append(f"{ins.label}: the reorientation ({math.degrees(turn):.1f}° at "
                                         f"{math.degrees(w):g} deg/s) limits the TCP speed to "
                                         f"{1e3 * length * w / turn:.4g} mm/s (asked {1e3 * v:g})")
                            v = length * w / turn
                        else:
                            notes.append(f"{ins.label}: the TCP does not move, so the reorientation speed "
                                         f"{math.degrees(w):g} deg/s is not applied: the tool turns "
                                         f"{math.degrees(turn):.1f}° as fast as the joint limits allow (use MoveJ "
                                         "to limit it)")
                    moves.append(ResolvedMove("line" if via is None else "arc", q, X, via, v, zone, 0.0, ins.label))
        except ProgramError as exc:
            raise ProgramError(exc.detail, ins.where, program.source) from None
        except PitomError as exc:
            raise ProgramError(f"{label}: {exc}", ins.where, program.source) from None
        instrs.append(ins)
        qs.append(q)
        tcps.append(X_now[:3, 3])
        zones.append(0.0 if ins.kind == "WaitTime" else ins.zone.radius)
        q_prev, X_prev, p_prev = q, X_now, tcps[-1]
    zones = np.array(zones)
    # a corner needs a following move; before a WaitTime and at the end the robot stops (fine)
    for k in range(len(moves)):
        nxt = instrs[k + 1] if k + 1 < len(instrs) else None
        if zones[k] > 0 and (nxt is None or nxt.kind == "WaitTime"):
            if nxt is not None:
                notes.append(f"{instrs[k].label}: zone {instrs[k].zone.name} before a WaitTime is a stop point (fine)")
            zones[k] = 0.0
            moves[k] = replace(moves[k], zone=0.0)
    tcps_a = np.array(tcps)
    starts = np.vstack([robot.fk(q0)[:3, 3], tcps_a[:-1]])
    lengths = np.linalg.norm(tcps_a - starts, axis=1)
    for k in range(len(moves) - 1):
        if zones[k] <= 0:
            continue
        room = 0.5 * min(lengths[k], lengths[k + 1])
        if zones[k] > room + 1e-9:
            raise ProgramError(f"{instrs[k].what}: zone {instrs[k].zone.name} ({1e3 * zones[k]:.0f} mm) is too large: "
                               f"the segments meeting there are {1e3 * lengths[k]:.1f} mm and {1e3 * lengths[k + 1]:.1f} mm "
                               f"long, a corner may take at most half the shorter ({1e3 * room:.1f} mm)", instrs[k].where, program.source)
    return CompiledProgram(moves=tuple(moves), instructions=tuple(instrs), q_start=q0, q_targets=np.array(qs),
                           tcp_targets=tcps_a, zones=zones, notes=tuple(notes))

