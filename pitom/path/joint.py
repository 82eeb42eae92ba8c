"""Joint-space segments: straight lines (P/J of Figure 3.2) and Bézier curves (Section 5.4, 5.3).

s is the natural parameter of each curve (the thesis' joint-space paths are used as they are):

* ``JointLine``: f(s) = q0 + s (q1 − q0), f' = q1 − q0, f'' = 0.
* ``JointBezier``: f(s) = Σ_i B_i^n(s) P_i (Bernstein form, n = 2 or 3), f' and f'' from the
  hodographs n Σ B_i^{n−1} ΔP_i and n(n−1) Σ B_i^{n−2} Δ²P_i. The curve lies in the convex hull of
  its control points, which the blends of Section 5.3 use.
"""

from __future__ import annotations

from math import comb

import numpy as np

from ..errors import PathError, ZeroLengthPathError
from .segment import Segment, check_robot, check_s, check_vector, real_array


JOINT_POSITION_MAX = 1e3
"""Largest |q| [rad or m] a joint path may reach: the bound robot files' joint ranges obey
(pitom.robot.loader); well inside it f', f'' and the planner's products of them stay finite."""


def check_joint_magnitude(ctrl: np.ndarray, name: str, rows) -> None:
    """PathError naming the point (rows[i]) and joint if a point of ctrl (k, dof) has |q| > JOINT_POSITION_MAX
    (a typo or a unit error: the tangents n ΔP and n(n − 1) Δ²P of a Bézier curve would overflow or
    lose every digit of the path's shape)."""
    over = np.argwhere(np.abs(ctrl) > JOINT_POSITION_MAX)
    if over.size:
        i, j = (int(x) for x in over[0])
        raise PathError(
            f"{name}: {rows[i]} joint {j + 1} = {ctrl[i, j]:.6g} is beyond |q| ≤ {JOINT_POSITION_MAX:g} rad (or m), "
            "the range any robot file's joint limits stay in"
        )


def check_joint_range(ctrl: np.ndarray, robot, name: str,
                      hint: str = "move the control points inside [q_min, q_max]") -> None:
    """PathError naming s and the joint if the Bézier curve with control points ctrl (k, dof) leaves
    robot's joint range [q_min, q_max] (1e-12 rad slack, as the Cartesian check).

    Exact, not sampled: each joint's extremes are at s = 0, 1 or at the roots in (0, 1) of its
    hodograph f'_j (degree ≤ 2, solved in closed form).
    """
    check_robot(robot, name, optional=True)
    if robot is None:
        return
    _check_range_of(ctrl, robot, name, hint)


def _check_range_of(ctrl: np.ndarray, robot, name: str, hint: str = "move the control points inside [q_min, q_max]"):
    """:func:`check_joint_range` for anything with ``dof``, ``name`` and ``limits`` (the planner's robot views)."""
    if robot.dof != ctrl.shape[1]:
        raise PathError(f"{name}: the segment has {ctrl.shape[1]} joints, {robot.name} has {robot.dof}")
    lo, hi = robot.limits.q_min, robot.limits.q_max
    n = ctrl.shape[0] - 1
    d = n * np.diff(ctrl, axis=0)  # hodograph control points (n, dof), Bernstein degree n − 1
    worst = (0.0, 0.0, 0, 0.0, 0.0)  # (violation, s, joint, q, limit)
    for j in range(ctrl.shape[1]):
        cand = [0.0, 1.0]
        if n == 2:  # f'_j linear: d0 (1 − s) + d1 s
            den = d[0, j] - d[1, j]
            if den != 0.0:
                cand.append(d[0, j] / den)
        elif n == 3:  # f'_j quadratic: (d0 − 2d1 + d2) s² + 2(d1 − d0) s + d0
            a2, a1, a0 = d[0, j] - 2 * d[1, j] + d[2, j], 2 * (d[1, j] - d[0, j]), d[0, j]
            if abs(a2) > 1e-15 * max(abs(a1), abs(a0), 1e-300):
                disc = a1 * a1 - 4 * a2 * a0
                if disc >= 0:
                    r = np.sqrt(disc)
                    cand += [(-a1 + r) / (2 * a2), (-a1 - r) / (2 * a2)]
            elif a1 != 0.0:
                cand.append(-a0 / a1)
        s = np.array([c for c in cand if 0.0 <= c <= 1.0])
        q = bezier_eval(ctrl[:, j : j + 1], s)[0][:, 0]
        for sk, qk in zip(s, q):
            for viol, lim in ((qk - hi[j], hi[j]), (lo[j] - qk, lo[j])):
                if viol > 1e-12 and viol > worst[0]:
                    worst = (viol, sk, j, qk, lim)
    if worst[0] > 0.0:
        _, sk, j, qk, lim = worst
        raise PathError(
            f"{name} ({robot.name}) at s = {sk:.6g}: joint {j + 1} = {qk:.6f} rad leaves its range "
            f"(limit {lim:.6f} rad); {hint}"
        )


class JointLine(Segment):
    """Straight line in joint space, q = q0 + s (q1 − q0) [rad].

    ``robot`` (optional): checked against its joint range at construction (PathError naming s and
    the joint); kept by :meth:`sub`.
    """

    def __init__(self, q0, q1, *, robot=None):
        self._q0 = check_vector(q0, None, "JointLine q0")
        self._q1 = check_vector(q1, self._q0.size, "JointLine q1")
        check_joint_magnitude(np.array([self._q0, self._q1]), "JointLine", ("q0", "q1"))
        self._d = self._q1 - self._q0
        if np.linalg.norm(self._d) < 1e-12:
            raise ZeroLengthPathError("JointLine: zero-length segment (q0 == q1); drop it or give a different target")
        self.dof = int(self._q0.size)
        check_joint_range(np.array([self._q0, self._q1]), robot, "JointLine")
        self.robot = robot

    def evaluate(self, s):
        s, scalar = check_s(s, "JointLine.evaluate")
        q = self._q0 + s[:, None] * self._d
        dq = np.broadcast_to(self._d, q.shape).copy()
        return self._shape(scalar, q, dq, np.zeros_like(q))

    def sub(self, s0, s1):
        s0, s1 = self._check_sub(s0, s1)
        return JointLine(self._q0 + s0 * self._d, self._q0 + s1 * self._d, robot=self.robot)

    def check_range(self, robot) -> None:
        """Exact: a line's joints are monotone, so its ends decide (PathError naming s and the joint)."""
        _check_range_of(np.array([self._q0, self._q1]), robot, "JointLine", "move its ends inside [q_min, q_max]")

    @property
    def q_start(self):
        return self._q0.copy()

    @property
    def q_end(self):
        return self._q1.copy()

    def __repr__(self):
        return f"JointLine(q0={self._q0.tolist()}, q1={self._q1.tolist()})"


def bernstein(n: int, s: np.ndarray) -> np.ndarray:
    """Bernstein basis B_i^n(s), shape (N, n + 1)."""
    i = np.arange(n + 1)
    c = np.array([comb(n, k) for k in i], dtype=float)
    return c * s[:, None] ** i * (1.0 - s[:, None]) ** (n - i)


def bezier_eval(ctrl: np.ndarray, s: np.ndarray):
    """Points, first and second derivatives of the Bézier curve with control points ctrl (k, m)."""
    n = ctrl.shape[0] - 1
    p = bernstein(n, s) @ ctrl
    d1 = n * np.diff(ctrl, axis=0)
    dp = bernstein(n - 1, s) @ d1
    if n >= 2:
        ddp = bernstein(n - 2, s) @ ((n - 1) * np.diff(d1, axis=0))
    else:
        ddp = np.zeros_like(p)
    return p, dp, ddp


def bezier_split(ctrl: np.ndarray, u0: float, u1: float) -> np.ndarray:
    """Control points of the part u ∈ [u0, u1] of a Bézier curve (de Casteljau, twice)."""

    def right(c, u):  # part [u, 1]
        pts = [c]
        while pts[-1].shape[0] > 1:
            prev = pts[-1]
            pts.append((1.0 - u) * prev[:-1] + u * prev[1:])
        return np.array([p[-1] for p in pts][::-1])

    def left(c, u):  # part [0, u]
        pts = [c]
        while pts[-1].shape[0] > 1:
            prev = pts[-1]
            pts.append((1.0 - u) * prev[:-1] + u * prev[1:])
        return np.array([p[0] for p in pts])

    c = left(ctrl, u1) if u1 < 1.0 else ctrl
    if u0 > 0.0:
        c = right(c, u0 / u1)
    return c


class JointBezier(Segment):
    """Quadratic (3 control points) or cubic (4) Bézier curve in joint space, ctrl_pts (k, dof) [rad].

    ``robot`` (optional): the curve is checked against its joint range at construction (exactly, at
    the ends and the stationary points of each joint; PathError naming s and the joint); kept by
    :meth:`sub`.
    """

    def __init__(self, ctrl_pts, *, robot=None):
        ctrl = real_array(ctrl_pts, "JointBezier: ctrl_pts must be a (3, dof) or (4, dof) array of real numbers").copy()
        if ctrl.ndim != 2 or ctrl.shape[0] not in (3, 4):
            raise PathError(
                f"JointBezier: ctrl_pts must have shape (3, dof) (quadratic) or (4, dof) (cubic), got {ctrl.shape}"
            )
        if not np.all(np.isfinite(ctrl)):
            raise PathError("JointBezier: ctrl_pts has non-finite entries (NaN/inf)")
        check_joint_magnitude(ctrl, "JointBezier", [f"ctrl_pts[{i}]" for i in range(ctrl.shape[0])])
        if np.abs(ctrl - ctrl[0]).max() < 1e-12:
            raise PathError("JointBezier: zero-length segment (all control points coincide)")
        ctrl.setflags(write=False)
        self._ctrl = ctrl
        self.dof = int(ctrl.shape[1])
        check_joint_range(ctrl, robot, "JointBezier")
        self.robot = robot

    @property
    def ctrl_pts(self) -> np.ndarray:
        """Control points (k, dof) [rad]."""
        return self._ctrl.copy()

    def evaluate(self, s):
        s, scalar = check_s(s, "JointBezier.evaluate")
        return self._shape(scalar, *bezier_eval(self._ctrl, s))

    def check_range(self, robot) -> None:
        """Exact: each joint's extremes at the ends or at the roots of its hodograph (PathError naming s, joint)."""
        _check_range_of(self._ctrl, robot, "JointBezier")

    def sub(self, s0, s1):
        s0, s1 = self._check_sub(s0, s1)
        return JointBezier(bezier_split(self._ctrl, s0, s1), robot=self.robot)

    @property
    def q_start(self):
        return self._ctrl[0].copy()

    @property
    def q_end(self):
        return self._ctrl[-1].copy()

    def __repr__(self):
        return f"JointBezier(ctrl_pts={self._ctrl.tolist()})"
