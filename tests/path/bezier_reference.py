"""BezierCurve's construction and tightest bend as main 5257d70 had them (numpy: pitom.path.joint's ``bernstein`` @ the
hodograph per Gauss–Legendre piece, ``bezier_eval`` on the grids), kept verbatim as the reference of
tests/path/test_bezier_kernels.py (task bez, issue 11: the compiled route of pitom.path._bezier replaced them).

``OldBezierCurve`` is a BezierCurve whose ``__init__`` and ``tightest_bend`` are main's; its other methods
(``arc_length``, ``u_of_s``, ``eval``, ``eval1``, ``_speed``) are the class's own, unchanged, so they run on the old
route's table."""
from __future__ import annotations

import math

import numpy as np

from pitom.errors import PathError
from pitom.path.curves import _GL_W, _GL_X, BezierCurve
from pitom.path.joint import bezier_eval


class OldBezierCurve(BezierCurve):
    def __init__(self, ctrl):
        self.ctrl = np.asarray(ctrl, float)
        u = np.linspace(0.0, 1.0, 401)
        if not np.all(np.isfinite(self.ctrl)):
            raise PathError("Bézier curve: the control points have non-finite entries (NaN/inf)")
        with np.errstate(over="ignore", invalid="ignore"):
            _, d1, d2 = bezier_eval(self.ctrl, u)
            speed = np.linalg.norm(d1, axis=1)
            scale = np.abs(self.ctrl - self.ctrl[0]).max()
        if not (np.all(np.isfinite(speed)) and np.all(np.isfinite(d2)) and np.isfinite(scale)):
            raise PathError(
                f"Bézier curve: the tangents overflow (control points up to {np.abs(self.ctrl).max():.3g} m); "
                "give the control points in metres of the robot's workspace"
            )
        if scale == 0.0 or speed.min() < 1e-9 * max(scale, 1e-300):
            raise PathError("Bézier curve has a zero tangent (cusp or coincident control points); "
                            "move the inner control points off the end points")
        self.u_tab = np.linspace(0.0, 1.0, self._N_TABLE + 1)
        pieces = np.array([self._integral(a, b) for a, b in zip(self.u_tab[:-1], self.u_tab[1:])])
        self.L_tab = np.concatenate([[0.0], np.cumsum(pieces)])
        self.length = float(self.L_tab[-1])

    def _integral(self, a, b):
        x = 0.5 * (b - a) * _GL_X + 0.5 * (a + b)
        return 0.5 * (b - a) * float(self._speed(x) @ _GL_W)

    def tightest_bend(self):
        got = getattr(self, "_bend", None)
        if got is not None:
            return got
        u = np.linspace(0.0, 1.0, 401)
        for _ in range(3):
            with np.errstate(divide="ignore", invalid="ignore"):
                _, d1, d2 = bezier_eval(self.ctrl, u)
                sp = np.linalg.norm(d1, axis=1)
                k = np.linalg.norm(np.cross(d1, d2), axis=1) / sp ** 3
                a, b = d1[:-1], d1[1:]
                theta = np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ij,ij->i", a, b))
                mean = theta / (0.5 * np.diff(u) * (sp[:-1] + sp[1:]))  # ΔL by the trapezoid rule on |B'|
            k = np.where(np.isnan(k), np.inf, k)
            # an interval whose mean curvature is more than twice its ends' κ holds a peak the points do not resolve
            # (a near cusp turns its tangent by ≈ 180°); only there the mean counts, so a resolved bend is decided by
            # κ alone as before (the mean's rounding, ~1e-9 relative, would move s on a flat peak)
            mean = np.where(mean > 2.0 * np.maximum(k[:-1], k[1:]), mean, 0.0)  # (NaN: an interval of no length)
            k = np.maximum(k, np.maximum(np.concatenate([mean, [0.0]]), np.concatenate([[0.0], mean])))
            i = int(np.argmax(k))
            lo, hi = u[max(i - 1, 0)], u[min(i + 1, u.size - 1)]
            best = (float(k[i]), float(u[i]))
            u = np.linspace(lo, hi, 201)
        kmax, u_at = best
        s = float(self.arc_length(np.array([u_at]))[0] / self.length)
        self._bend = (math.inf if kmax == 0.0 else 1.0 / kmax, s)
        return self._bend
