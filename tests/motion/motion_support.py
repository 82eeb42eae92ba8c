"""Shared programs and contract checks of the motion tests."""

from __future__ import annotations

import numpy as np

import pitom
from pitom.motion import MoveC, MoveJ, MoveL

_ROBOTS = {}


def robot(name):
    if name not in _ROBOTS:
        _ROBOTS[name] = pitom.load_robot(name)
    return _ROBOTS[name]


def offset(X, d):
    Y = np.array(X, dtype=float).copy()
    Y[:3, 3] += d
    return Y


def square_corners(r):
    """(q0, corners): a puma560 start near ``qn`` and the four poses of a 6 cm square in x, y from its TCP
    (orientation kept), the last one the start pose — the long streamed program of bench_executor_long."""
    q0 = np.array(r.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])
    X0 = r.fk(q0)
    return q0, [offset(X0, d) for d in ([0.06, 0, 0], [0.06, 0.06, 0], [0, 0.06, 0], [0, 0, 0])]


def puma_program(v, zone=0.02):
    """A puma560 program of joint moves, lines and an arc with zones; Cartesian speed v [m/s]."""
    r = robot("puma560")
    q0 = np.array(r.configurations["qn"]) + np.array([0.0, -0.2, 0.2, 0.1, 0.2, 0.1])
    qj = q0 + np.array([0.25, -0.15, 0.2, 0.1, 0.15, 0.1])
    Xj = r.fk(qj)
    moves = [
        MoveJ(qj, 0.8, zone=zone, name="J1"),
        MoveL(offset(Xj, [0.10, 0.0, 0.0]), v, zone=zone, name="L1"),
        MoveL(offset(Xj, [0.10, 0.10, 0.0]), v, zone=zone, name="L2"),
        MoveC(offset(Xj, [0.05, 0.15, 0.02])[:3, 3], offset(Xj, [0.0, 0.10, 0.0]), v, zone=zone, name="C1"),
        MoveJ(q0 + np.array([0.1, 0.05, 0.1, 0.0, 0.1, 0.0]), 0.6, zone=0.0, name="J2"),
    ]
    return r, q0, moves


def thesis_jll(v, zone=0.02):
    """The thesis' experiment program (Section 5.5): J to a point, then two 100 mm lines, 20 mm zones."""
    r = robot("puma560")
    q0 = np.array(r.configurations["qn"]) + np.array([0.0, -0.4, 0.5, 0.0, 0.3, 0.0])
    qa = q0 + np.array([0.15, 0.05, -0.1, 0.0, 0.05, 0.0])
    Xa = r.fk(qa)
    moves = [
        MoveJ(qa, 1.0, zone=zone, name="J p1"),
        MoveL(offset(Xa, [0.1, 0.0, 0.0]), v, zone=zone, name="L p2"),
        MoveL(offset(Xa, [0.1, 0.1, 0.0]), v, zone=0.0, name="L p3"),
    ]
    return r, q0, moves


def cartesian_program(rng, r, n=8, speed=0.5):
    """(q0, moves): n puma560 MoveL of up to 8 cm along two random axes, 5–20 mm zones (benchmark 1's programs)."""
    q0 = np.array(r.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1]) + rng.uniform(-0.1, 0.1, 6)
    X = r.fk(q0)
    moves = []
    for _ in range(n):
        d = rng.uniform(-0.08, 0.08, 3)
        d[rng.integers(0, 3)] = 0.0
        X = offset(X, d)
        moves.append(MoveL(X, speed, zone=float(rng.uniform(0.005, 0.02))))
    return q0, moves


def j5l_program(rng, r, speed=5.0):
    """(q0, moves): a MoveJ (20 mm zone) and five MoveL of cartesian_program moved onto its target
    (benchmark 2's seeded programs; at 5 m/s only the joint limits bind)."""
    q0, moves = cartesian_program(rng, r, n=5, speed=speed)
    qj = q0 + rng.uniform(-0.2, 0.2, 6)
    Xj, X0 = r.fk(qj), r.fk(q0)
    return q0, [MoveJ(qj, 1.0, zone=0.02)] + [MoveL(offset(Xj, m.target[:3, 3] - X0[:3, 3]), speed, zone=m.zone)
                                              for m in moves]


def piece_ends(traj, seg):
    """(q, q̇) of a segment's own law at its start and end times."""
    a = traj._piece(seg, np.array([seg.t_start]))
    b = traj._piece(seg, np.array([seg.t_end]))
    return (a[0][0], a[1][0]), (b[0][0], b[1][0])


def switch_jumps(traj):
    """max |Δq| and |Δq̇| over the switches between consecutive segments."""
    dq = dqd = 0.0
    segs = traj.segments
    for a, b in zip(segs[:-1], segs[1:]):
        (_, _), (qa, qda) = piece_ends(traj, a)
        (qb, qdb), _ = piece_ends(traj, b)
        dq = max(dq, float(np.abs(qa - qb).max()))
        dqd = max(dqd, float(np.abs(qda - qdb).max()))
    return dq, dqd


def max_tcp_speed_ratio(traj, moves, n=40):
    """max over Cartesian-speed pieces of (TCP speed from J q̇) / (the programmed speed)."""
    r = traj.robot
    worst = 0.0
    for seg in traj.segments:
        if seg.plan is None:
            continue
        mv = moves[seg.move_index]
        speeds = [m.speed for m in (mv, moves[seg.move_index + 1] if seg.kind == "blend" else None)
                  if isinstance(m, (MoveL, MoveC))]
        if not speeds:
            continue
        t = np.linspace(seg.t_start, seg.t_end, n)
        q, qd, _ = traj._piece(seg, t)
        J = r.jacobian(q)[:, :3, :]
        v = np.linalg.norm(np.einsum("nij,nj->ni", J, qd), axis=1)
        worst = max(worst, float(v.max() / min(speeds)))
    return worst


def point_to_polyline(points, poly):
    """max over points of the distance to the polyline ``poly`` (M, 3) [m]."""
    a, b = poly[:-1], poly[1:]
    d = b - a
    L2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
    worst = 0.0
    for chunk in np.array_split(points, max(1, len(points) // 500)):
        u = np.clip(np.einsum("nij,ij->ni", chunk[:, None, :] - a[None], d) / L2, 0.0, 1.0)
        proj = a[None] + u[..., None] * d[None]
        dist = np.linalg.norm(chunk[:, None, :] - proj, axis=2).min(axis=1)
        worst = max(worst, float(dist.max()))
    return worst


def target_misses(traj, moves, n=200):
    """(worst |q − target| [rad] at the fine points, worst (TCP distance to the target) / zone at the
    blended targets) over the moves that move: a fine point must be passed exactly (a segment ends
    there), a blended target within its zone as used. Sampled on the move's and the next move's pieces
    (their ends included)."""
    r = traj.robot
    fine = ratio = 0.0
    for k, m in enumerate(moves):
        segs = [s for s in traj.segments if s.move_index in (k, k + 1) and s.plan is not None]
        if m is None or type(m).__name__ == "Wait" or not any(s.move_index == k for s in segs):
            continue  # a wait, or an empty move (no piece of its own)
        t = np.concatenate([np.linspace(s.t_start, s.t_end, n) for s in segs])
        q = traj.at_time(t)[0]
        if traj.zones[k] == 0.0:
            fine = max(fine, float(np.abs(q - traj.waypoints[k]).max(axis=1).min()))
        else:
            d = np.linalg.norm(r.fk(q)[:, :3, 3] - r.fk(traj.waypoints[k])[:3, 3], axis=1).min()
            ratio = max(ratio, float(d / traj.zones[k]))
    return fine, ratio
