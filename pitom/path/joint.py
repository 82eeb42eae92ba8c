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

from ..errors import PathError
from .segment import Segment, check_s, check_vector, real_array


class JointLine(Segment):
    """Straight line in joint space, q = q0 + s (q1 − q0) [rad]."""

    def __init__(self, q0, q1):
        self._q0 = check_vector(q0, None, "JointLine q0")
        self._q1 = check_vector(q1, self._q0.size, "JointLine q1")
        self._d = self._q1 - self._q0
        if np.linalg.norm(self._d) < 1e-12:
            raise PathError("JointLine: zero-length segment (q0 == q1); drop it or give a different target")
        self.dof = int(self._q0.size)

    def evaluate(self, s):
        s, scalar = check_s(s, "JointLine.evaluate")
        q = self._q0 + s[:, None] * self._d
        dq = np.broadcast_to(self._d, q.shape).copy()
        return self._shape(scalar, q, dq, np.zeros_like(q))

    def sub(self, s0, s1):
        s0, s1 = self._check_sub(s0, s1)
        return JointLine(self._q0 + s0 * self._d, self._q0 + s1 * self._d)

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
    """Quadratic (3 control points) or cubic (4) Bézier curve in joint space, ctrl_pts (k, dof) [rad]."""

    def __init__(self, ctrl_pts):
        ctrl = real_array(ctrl_pts, "JointBezier: ctrl_pts must be a (3, dof) or (4, dof) array of real numbers").copy()
        if ctrl.ndim != 2 or ctrl.shape[0] not in (3, 4):
            raise PathError(
                f"JointBezier: ctrl_pts must have shape (3, dof) (quadratic) or (4, dof) (cubic), got {ctrl.shape}"
            )
        if not np.all(np.isfinite(ctrl)):
            raise PathError("JointBezier: ctrl_pts has non-finite entries (NaN/inf)")
        if np.abs(ctrl - ctrl[0]).max() < 1e-12:
            raise PathError("JointBezier: zero-length segment (all control points coincide)")
        ctrl.setflags(write=False)
        self._ctrl = ctrl
        self.dof = int(ctrl.shape[1])

    @property
    def ctrl_pts(self) -> np.ndarray:
        """Control points (k, dof) [rad]."""
        return self._ctrl.copy()

    def evaluate(self, s):
        s, scalar = check_s(s, "JointBezier.evaluate")
        return self._shape(scalar, *bezier_eval(self._ctrl, s))

    def sub(self, s0, s1):
        s0, s1 = self._check_sub(s0, s1)
        return JointBezier(bezier_split(self._ctrl, s0, s1))

    @property
    def q_start(self):
        return self._ctrl[0].copy()

    @property
    def q_end(self):
        return self._ctrl[-1].copy()

    def __repr__(self):
        return f"JointBezier(ctrl_pts={self._ctrl.tolist()})"
