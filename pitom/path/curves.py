"""TCP position curves and orientation laws of the Cartesian segments, parameterized by s ∈ [0, 1].

Position curves are parameterized proportionally to arc length, |p'(s)| = L (the translation
length [m]) for every s: lines and circular arcs by construction, Bézier curves through a numerical
arc-length reparameterization u(s) (Gauss–Legendre quadrature of |B'(u)| and Newton's method), with

    p' = B'(u) u',  p'' = B''(u) u'² + B'(u) u'',  u' = L / |B'|,  u'' = −L² (B'·B'') / |B'|⁴.

Orientation laws give R(s), the angular velocity ω(s) = (dR/ds) Rᵀ (as a vector, base frame,
[rad]) and ω'(s):

* ``Slerp``: R(s) = Exp(s r) R0 with r = Log(R1 R0ᵀ), ω = r, ω' = 0 (rotation angle linear in s);
* ``Superposed``: the blend orientation of Section 5.3, see :class:`Superposed`.
"""

from __future__ import annotations

import bisect
import math
from math import comb

import numpy as np

from ..errors import PathError
from ..robot.ik import rotation_exp, rotation_log
from . import _bezier
from .joint import bernstein, bezier_eval, bezier_split

_GL_X, _GL_W = np.polynomial.legendre.leggauss(10)


class LineCurve:
    kind = "line"

    def __init__(self, p0, p1):
        self.p0, self.p1 = np.asarray(p0, float), np.asarray(p1, float)
        self.d = self.p1 - self.p0
        if self.d.ndim == 1 and not max(map(abs, self.d.tolist()), default=0.0) < 1e150:  # d·d would overflow
            raise PathError(f"line from {self.p0.tolist()} to {self.p1.tolist()} m: the end lies beyond 1e150 m of the "
                            f"start (or is not finite); give points within the robot's workspace")
        # np.linalg.norm of a vector is sqrt(d·d) (its own code: x.dot(x), then sqrt), without its dispatch
        self.length = math.sqrt(float(self.d.dot(self.d))) if self.d.ndim == 1 else float(np.linalg.norm(self.d))

    @classmethod
    def _from(cls, p0: tuple, p1):
        """``LineCurve(np.array(p0), p1)`` for p0 three floats and p1 a float64 (3,) array (kept as it is, as the
        constructor's ``np.asarray(p1, float)`` keeps it): d = p1 − p0 per component in floats (numpy's elementwise
        subtraction is the same IEEE difference), the same overflow test on its floats, the length numpy's d·d — the
        same object without the constructor's conversions (tests/path/test_path_stage_lat11.py)."""
        line = object.__new__(cls)
        a0, a1, a2 = p0
        b0, b1, b2 = p1.tolist()
        e = (b0 - a0, b1 - a1, b2 - a2)
        line.p0, line.p1 = np.array(p0), p1
        line.d = d = np.array(e)
        if not max(map(abs, e)) < 1e150:  # d·d would overflow (the constructor's test and message)
            raise PathError(f"line from {line.p0.tolist()} to {p1.tolist()} m: the end lies beyond 1e150 m of the "
                            f"start (or is not finite); give points within the robot's workspace")
        line.length = math.sqrt(d.dot(d))
        return line

    def eval(self, s):
        p = self.p0 + s[:, None] * self.d
        return p, np.broadcast_to(self.d, p.shape).copy(), np.zeros_like(p)

    def eval1(self, s: float):
        """eval at one float s: p, p', p'' each (3,)."""
        return self.p0 + s * self.d, self.d.copy(), np.zeros(3)

    def sub(self, s0, s1):
        part = object.__new__(LineCurve)  # LineCurve(p0 + s0 d, p0 + s1 d) without re-converting its points
        # p0 + s0 d, p0 + s1 d and their difference in floats: numpy's elementwise multiply and add are the same two
        # IEEE roundings per component (no fused multiply-add between two ufunc calls), so the same floats
        # (tests/path/test_path_stage_lat7.py); the length stays numpy's d·d (its dot is not a plain float sum)
        if self.d.shape != (3,) or self.p0.shape != (3,):
            part.p0, part.p1 = self.p0 + s0 * self.d, self.p0 + s1 * self.d
            part.d = part.p1 - part.p0
            part.length = math.sqrt(float(part.d @ part.d))
            return part
        (a0, a1, a2), (d0, d1, d2) = self.p0.tolist(), self.d.tolist()
        b0, b1, b2 = a0 + s0 * d0, a1 + s0 * d1, a2 + s0 * d2
        c0, c1, c2 = a0 + s1 * d0, a1 + s1 * d1, a2 + s1 * d2
        part.p0, part.p1 = np.array((b0, b1, b2)), np.array((c0, c1, c2))
        part.d = d = np.array((c0 - b0, c1 - b1, c2 - b2))
        part.length = math.sqrt(float(d.dot(d)))  # (np.linalg.norm's sqrt(d·d) for a vector; .dot: @'s ddot, lat8)
        return part


class ArcCurve:
    """p(s) = c + r (cos φ u + sin φ v), φ = φ0 + s·angle; u, v orthonormal, n = u × v.

    Evaluated from the start point p_0 = p(0) (``start``, default c + r(cos φ0 u + sin φ0 v)) as
    p = p_0 + r[(cos φ − cos φ0) u + (sin φ − sin φ0) v] with the differences in product form
    (−2 sin((φ+φ0)/2) sin(Δ/2), 2 cos((φ+φ0)/2) sin(Δ/2)), so a huge radius with a tiny angle (a
    blend of nearly collinear lines, r = ρ/tan(δ/2)) does not lose the position to cancellation.
    """

    kind = "arc"

    def __init__(self, centre, u, v, radius, angle, phi0=0.0, start=None):
        self.c, self.u, self.v = (np.asarray(x, float) for x in (centre, u, v))
        self.r, self.angle, self.phi0 = float(radius), float(angle), float(phi0)
        self.length = abs(self.r * self.angle)
        if start is None:
            start = self.c + self.r * (np.cos(self.phi0) * self.u + np.sin(self.phi0) * self.v)
        self.start = np.asarray(start, float)

    @property
    def normal(self):
        return np.cross(self.u, self.v)

    def eval(self, s):
        half = 0.5 * s * self.angle  # (φ − φ0)/2
        mid = self.phi0 + half  # (φ + φ0)/2
        sh = np.sin(half)[:, None]
        dc, ds = -2.0 * np.sin(mid)[:, None] * sh, 2.0 * np.cos(mid)[:, None] * sh
        p = self.start + self.r * (dc * self.u + ds * self.v)
        phi = self.phi0 + s * self.angle
        c, sn = np.cos(phi)[:, None], np.sin(phi)[:, None]
        dp = self.r * self.angle * (-sn * self.u + c * self.v)
        ddp = -self.r * self.angle**2 * (c * self.u + sn * self.v)
        return p, dp, ddp

    def eval1(self, s: float):
        """eval at one float s: p, p', p'' each (3,) (the same formulas)."""
        p = self.point1(s)
        phi = self.phi0 + s * self.angle
        c, sn = math.cos(phi), math.sin(phi)
        dp = self.r * self.angle * (-sn * self.u + c * self.v)
        ddp = -self.r * self.angle**2 * (c * self.u + sn * self.v)
        return p, dp, ddp

    def point1(self, s: float):
        """p (3,) at one float s (the chord form of :meth:`eval`'s p; :meth:`eval1` takes it from here)."""
        half = 0.5 * s * self.angle
        mid = self.phi0 + half
        sh = math.sin(half)
        return self.start + self.r * ((-2.0 * math.sin(mid) * sh) * self.u + (2.0 * math.cos(mid) * sh) * self.v)

    @classmethod
    def _of(cls, centre, u, v, radius: float, angle: float, phi0: float, start):
        """``ArcCurve(centre, u, v, radius, angle, phi0, start)`` from float (3,) arrays and floats already (what
        the constructor's conversions return unchanged), without them."""
        arc = object.__new__(cls)
        arc.c, arc.u, arc.v = centre, u, v
        arc.r, arc.angle, arc.phi0 = radius, angle, phi0
        arc.length = abs(radius * angle)
        arc.start = start
        return arc

    def sub(self, s0, s1):
        start = self.eval(np.array([float(s0)]))[0][0]
        return ArcCurve(self.c, self.u, self.v, self.r, (s1 - s0) * self.angle, self.phi0 + s0 * self.angle, start)


class BezierCurve:
    """Bézier curve in R³ with control points (k, 3), reparameterized by arc length."""

    kind = "bezier"
    _N_TABLE = 64

    def __init__(self, ctrl):
        self.ctrl = np.asarray(ctrl, float)
        if not np.isfinite(self.ctrl).all():  # (np.all's test without its dispatch)
            raise PathError("Bézier curve: the control points have non-finite entries (NaN/inf)")
        if self.ctrl.ndim != 2 or self.ctrl.shape[1] != 3 or self.ctrl.shape[0] < 1:
            raise PathError(f"Bézier curve: the control points must be a (k, 3) array (k points in R³), got shape "
                            f"{self.ctrl.shape}")
        self.u_tab = _U_TAB  # (np.linspace(0.0, 1.0, _N_TABLE + 1); read-only, shared by every curve; the kernels
        # take _U_TAB itself: a pickled or copied curve's u_tab is a writable copy, another numba specialization)
        # the checks on 401 points of u (|B'| and B'' finite, |B'| ≥ 1e-9 × the control points' extent) and the
        # arc-length table L_tab[j] = L(u_tab[j]) by 10-point Gauss–Legendre per piece, in one compiled call (_bezier)
        if self.ctrl.shape[0] >= 2:
            code, self.L_tab = _bezier.table(np.ascontiguousarray(self.ctrl), self.u_tab, _GL_X, _GL_W, 401)
        else:  # one point: no tangent (the extent is 0)
            code = _bezier.TABLE_ZERO_TANGENT
        if code == _bezier.TABLE_OVERFLOW:
            raise PathError(
                f"Bézier curve: the tangents overflow (control points up to {np.abs(self.ctrl).max():.3g} m); "
                "give the control points in metres of the robot's workspace"
            )
        if code == _bezier.TABLE_ZERO_TANGENT:
            raise PathError("Bézier curve has a zero tangent (cusp or coincident control points); "
                            "move the inner control points off the end points")
        self.length = float(self.L_tab[-1])

    def _speed(self, u):
        """|B'(u)| (N,): bezier_eval's first derivative alone (the same products, bit for bit)."""
        n = self.ctrl.shape[0] - 1
        if not hasattr(self, "_d1"):
            self._d1 = n * np.diff(self.ctrl, axis=0)
        return np.linalg.norm(bernstein(n - 1, np.atleast_1d(u)) @ self._d1, axis=1)

    def arc_length(self, u):
        """L(u) = ∫₀ᵘ |B'(t)| dt for u (N,) [m] (table + 10-point Gauss–Legendre on the last piece)."""
        i = np.clip(np.floor(u * self._N_TABLE).astype(int), 0, self._N_TABLE - 1)
        a = self.u_tab[i]
        half = 0.5 * (u - a)
        x = half[:, None] * (_GL_X + 1.0) + a[:, None]
        sp = self._speed(x.ravel()).reshape(x.shape)
        return self.L_tab[i] + half * (sp @ _GL_W)

    def u_of_s(self, s):
        """Curve parameter u with L(u) = s·L (Newton's method from the tabulated inverse)."""
        target = s * self.length
        u = np.interp(target, self.L_tab, self.u_tab)
        tol = 4.0 * np.finfo(float).eps * self.length  # at the root to rounding: further steps move u by ulps
        for _ in range(8):
            f = self.arc_length(u) - target
            if np.all(np.abs(f) <= tol):
                break
            u = np.clip(u - f / self._speed(u), 0.0, 1.0)
        u = np.where(s <= 0.0, 0.0, np.where(s >= 1.0, 1.0, u))
        return u

    def eval(self, s):
        u = self.u_of_s(s)
        b, db, ddb = bezier_eval(self.ctrl, u)
        sp = np.linalg.norm(db, axis=1)
        L = self.length
        du = L / sp
        ddu = -(L**2) * np.einsum("ij,ij->i", db, ddb) / sp**4
        return b, db * du[:, None], ddb * (du**2)[:, None] + db * ddu[:, None]

    # ---- one float s: the same arc-length Newton iteration and derivatives in plain floats
    def _float_tables(self):
        n = self.ctrl.shape[0] - 1
        d1 = n * np.diff(self.ctrl, axis=0)
        d2 = (n - 1) * np.diff(d1, axis=0)
        self._ft = (n, self.ctrl.tolist(), d1.tolist(), d2.tolist(), self.u_tab.tolist(), self.L_tab.tolist(),
                    list(zip(_GL_X.tolist(), _GL_W.tolist())))
        return self._ft

    @staticmethod
    def _bern1(m, u):
        return [comb(m, k) * u**k * (1.0 - u) ** (m - k) for k in range(m + 1)]

    def _point1(self, m, pts, u):
        b = self._bern1(m, u)
        return [sum(bk * p[c] for bk, p in zip(b, pts)) for c in range(3)]

    def _speed1(self, u, ft):
        """|B'(u)| for one float u; the hodograph (degree 1 or 2) in Bernstein form written out."""
        d = ft[2]
        v = 1.0 - u
        if len(d) == 2:
            (a0, a1, a2), (b0, b1, b2) = d
            x, y, z = v * a0 + u * b0, v * a1 + u * b1, v * a2 + u * b2
        elif len(d) == 3:
            (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = d
            w0, w1, w2 = v * v, 2.0 * u * v, u * u
            x, y, z = w0 * a0 + w1 * b0 + w2 * c0, w0 * a1 + w1 * b1 + w2 * c1, w0 * a2 + w1 * b2 + w2 * c2
        else:
            x, y, z = self._point1(ft[0] - 1, d, u)
        return math.sqrt(x * x + y * y + z * z)

    def eval1(self, s: float):
        """eval at one float s: p, p', p'' each (3,) (:meth:`u_of_s` and the derivatives in floats)."""
        ft = getattr(self, "_ft", None) or self._float_tables()
        n, ctrl, d1, d2, u_tab, L_tab, gl = ft
        L = self.length
        target = s * L
        j = min(max(bisect.bisect_right(L_tab, target) - 1, 0), len(L_tab) - 2)
        u = u_tab[j] + (target - L_tab[j]) * (u_tab[j + 1] - u_tab[j]) / (L_tab[j + 1] - L_tab[j])
        tol = 4.0 * np.finfo(float).eps * L
        for _ in range(8):
            i = min(max(math.floor(u * self._N_TABLE), 0), self._N_TABLE - 1)
            a = u_tab[i]
            half = 0.5 * (u - a)
            f = L_tab[i] + half * sum(w * self._speed1(half * (x + 1.0) + a, ft) for x, w in gl) - target
            if abs(f) <= tol:
                break
            u = min(max(u - f / self._speed1(u, ft), 0.0), 1.0)
        u = 0.0 if s <= 0.0 else 1.0 if s >= 1.0 else u
        p = np.array(self._point1(n, ctrl, u))
        db = np.array(self._point1(n - 1, d1, u))
        ddb = np.array(self._point1(n - 2, d2, u)) if n >= 2 else np.zeros(3)
        sp = math.sqrt(float(db @ db))
        du = L / sp
        ddu = -(L**2) * float(db @ ddb) / sp**4
        return p, db * du, ddb * (du * du) + db * ddu

    def sub(self, s0, s1):
        u0, u1 = self.u_of_s(np.array([s0, s1]))
        return BezierCurve(bezier_split(self.ctrl, float(u0), float(u1)))

    def _curvature(self, u):
        """κ(u) = |B' × B''| / |B'|³ [1/m] (N,): the curvature of the curve, invariant under reparameterization."""
        _, d1, d2 = bezier_eval(self.ctrl, u)
        return np.linalg.norm(np.cross(d1, d2), axis=1) / np.linalg.norm(d1, axis=1) ** 3

    def tightest_bend(self):
        """(r_min [m], s) — the smallest radius of curvature 1/max κ of the curve and the arc-length fraction s where
        it is: κ on 401 points of u, then twice 201 points on the two grid intervals around the largest, where each
        point's value is the larger of its κ and the mean curvature θ / ΔL of a grid interval beside it whose mean is
        more than twice its ends' κ (θ the angle between the tangents at the interval's ends, ΔL its arc length:
        θ ≤ ∫κ dσ, so θ / ΔL ≤ max κ there; ΔL by the trapezoid rule on |B'|, which over a near cusp, where |B'|
        dips to ≈ 0 inside the interval, overestimates it by up to 2 ×: the mean is then a lower bound the more). The
        mean catches a bend narrower than the grid that κ's grid values do not show: a cubic folding back along a line
        has κ ≈ 0 on both sides of its fold, yet its tangent turns by ≈ 180° between two grid points (tests/path/test_review21_bend.py: r_min / L = 2.8e-18 was reported as 16).
        r_min = inf for a straight curve, 0 where κ is not defined at a grid point (a zero tangent). Memoized (the
        curve is immutable). One compiled call, :func:`pitom.path._bezier.bend` (the three rounds and s = L(u) / L
        at the largest value, as :meth:`arc_length`)."""
        got = getattr(self, "_bend", None)
        if got is not None:
            return got
        kmax, _, s = _bezier.bend(np.ascontiguousarray(self.ctrl), _U_TAB, self.L_tab, _GL_X, _GL_W)
        self._bend = (math.inf if kmax == 0.0 else 1.0 / kmax, float(s))
        return self._bend

    def check_bend(self, what, remedy: str):
        """PathError when the curve bends tighter than :data:`BEND_RATIO_MIN` × its length (see there): "{what} bends
        to a radius of curvature of … ; {remedy}". ``what``: the text, or a function giving it (made only on failure:
        a blend's corner angle)."""
        r, s = self.tightest_bend()
        if r < BEND_RATIO_MIN * self.length:
            if callable(what):
                what = what()
            raise PathError(
                f"{what} bends to a radius of curvature of {r * 1e3:.3g} mm at s = {s:.4g}, below "
                f"{BEND_RATIO_MIN:g} × its length ({self.length * 1e3:.3g} mm): the planner's dense limit guarantee does "
                f"not resolve a bend this sharp (the acceleration peak is narrower than its samples); {remedy}")


_U_TAB = np.linspace(0.0, 1.0, BezierCurve._N_TABLE + 1)  # BezierCurve.u_tab: the pieces of its arc-length table
_U_TAB.setflags(write=False)
BezierCurve.gl = (_GL_X, _GL_W)  # (its quadrature's nodes and weights, for the segment array: pitom.path._compiled)

#: The smallest radius of curvature a Bézier position curve may have, as a fraction of its length L (r_min ≥ 0.02 L).
#: The default planner's dense guarantee (docs/planning.md 1.7) samples 18 intervals of the motion, uniform in time per
#: phase; a bend's acceleration peak ∝ κ is ≈ r_min / L wide in s, and a peak between the samples escapes it. Measured
#: with those 18 (2026-12-24, dense torque on 20,001 samples): above 1.005 × τ_max at r_min / L ≤ 4.6e-3 on line–arc
#: blends near a reversal (puma560 up to 2.3 ×, planar2 up to 4,600 ×) and at 0.042 on a seeded cubic
#: CartesianBezier (1.07 ×). So a Bézier path asks the planner for 8 intervals per bend width
#: (``CartesianSegment.dense_intervals``, ≤ 400 with this bound), and sharper bends — which would need thousands of
#: samples, more than TOPP-RA's work — are refused: a blend then stops at its waypoint (the motion stage's fine-point
#: fallback), a ``CartesianBezier`` is a PathError (tests/planning/test_bezier_bend.py).
BEND_RATIO_MIN = 0.02


#: (R0 bytes, R1 bytes) -> (r, angle, K, K R0, K² R0) of the Slerps built so far (read-only arrays): a program whose
#: moves keep the tool's orientation builds the Slerp of the same two rotations at every move (benchmark 1: each
#: line's, from the previous line's end rotation); the floats are a function of the two rotations' values only
_SLERP_MEMO: dict = {}
_SLERP_MEMO_MAX = 64
#: R0 bytes -> (r = 0, K = 0, block) of ``Slerp(R0, R0)`` (read-only), as :meth:`Slerp.block` would compute the block
_STILL_MEMO: dict = {}


class Slerp:
    """R(s) = Exp(s r) R0, r = Log(R1 R0ᵀ) (base-frame axis): geodesic orientation, angle linear in s."""

    def __init__(self, R0, R1):
        self.R0 = np.asarray(R0, float)
        self.R1 = np.asarray(R1, float)
        if R1 is R0:  # one rotation given twice (a transition between segments that do not turn): R(s) = R0
            self.angle = 0.0  # Log(R0 R0ᵀ) = 0 exactly, without the rounding of R0 R0ᵀ
            if self.R0.shape == (3, 3):  # r = 0, K = K R0 = K² R0 = 0 and the block R0, 0, 0, 0, 0 of these floats,
                key = self.R0.tobytes()  # kept per rotation value (read-only; benchmark 1 builds one per transition)
                hit = _STILL_MEMO.get(key)
                if hit is None:
                    if len(_STILL_MEMO) >= _SLERP_MEMO_MAX:
                        _STILL_MEMO.clear()
                    zero3, zero33 = np.zeros(3), np.zeros((3, 3))
                    block = np.concatenate((self.R0.ravel(), zero33.ravel(), zero33.ravel(), (0.0,), zero3))
                    for a in (zero3, zero33, block):
                        a.setflags(write=False)
                    hit = _STILL_MEMO[key] = (zero3, zero33, block)
                self.r, self._K, self._oblock = hit
                self._KR0 = self._K2R0 = self._K
                return
            self.r = np.zeros(3)
            self._K = self._KR0 = self._K2R0 = np.zeros((3, 3))
            return
        if self.R0.shape == (3, 3) and self.R1.shape == (3, 3):
            key = (self.R0.tobytes(), self.R1.tobytes())  # the two rotations' values (C order, every bit)
            hit = _SLERP_MEMO.get(key)
            if hit is not None:  # the same two rotations as a Slerp built before: its floats (a pure function of them)
                self.r, self.angle, self._K, self._KR0, self._K2R0 = hit[:5]
                self._shared = hit  # (and its constant() / constant_block() once computed: functions of the same)
                return
        else:
            key = None
        self.r = rotation_log(self.R1 @ self.R0.T)
        self.angle = math.sqrt(float(self.r.dot(self.r))) if self.r.ndim == 1 else float(np.linalg.norm(self.r))
        if self.angle > np.pi - 1e-6:
            raise PathError(
                f"orientation change of {np.degrees(self.angle):.4f}° is (nearly) 180°, where the rotation axis is "
                "ambiguous; split the move with an intermediate orientation"
            )
        # Exp(s r) = I + sin(sθ) K + (1 − cos(sθ)) K² (Rodrigues, K = [n]×, n = r/θ), so
        # R(s) = R0 + sin(sθ) K R0 + 2 sin²(sθ/2) K² R0 with K R0 and K² R0 computed once
        n = self.r / self.angle if self.angle > 0 else np.zeros(3)
        n0, n1, n2 = n.tolist()
        K = np.array([[0.0, -n2, n1], [n2, 0.0, -n0], [-n1, n0, 0.0]])
        self._K = K  # the axis' cross-product matrix, shared by every part (sub) of the same geodesic
        self._KR0 = K @ self.R0
        self._K2R0 = K @ self._KR0
        if key is not None:
            for a in (self.r, K, self._KR0, self._K2R0):  # shared by the Slerps of the same rotations: read-only
                a.setflags(write=False)
            if len(_SLERP_MEMO) >= _SLERP_MEMO_MAX:
                _SLERP_MEMO.clear()
            self._shared = _SLERP_MEMO[key] = [self.r, self.angle, K, self._KR0, self._K2R0, False, None, None]

    def eval(self, s):
        a = s * self.angle
        h = np.sin(0.5 * a)
        R = self.R0 + np.sin(a)[:, None, None] * self._KR0 + (2.0 * h * h)[:, None, None] * self._K2R0
        w = np.broadcast_to(self.r, (s.size, 3)).copy()
        return R, w, np.zeros_like(w)

    def eval1(self, s: float):
        """eval at one float s: R (3, 3), ω (3,), ω' (3,)."""
        return self.rot1(s), self.r.copy(), np.zeros(3)

    def rot1(self, s: float):
        """R (3, 3) at one float s (:meth:`eval`'s R in floats; :meth:`eval1` takes it from here)."""
        a = s * self.angle
        h = math.sin(0.5 * a)
        return self.R0 + math.sin(a) * self._KR0 + (2.0 * h * h) * self._K2R0

    def constant(self):
        """For a Slerp of angle exactly 0 (the segments that do not turn): (R, K R, K² R) with R = ``rot1(s)`` for
        every s ≥ +0 (a = s·0 = +0, sin(+0) = +0: R0 + 0·KR0 + 0·K²R0, one matrix) and K its axis matrix, computed
        once — the end rotations of every part and the products a part's evaluation needs (the same matmuls on the
        same matrix); None for a turning Slerp."""
        c = getattr(self, "_const", False)
        if c is False:
            shared = getattr(self, "_shared", None)  # the memo entry of this Slerp's rotations (Slerp.__init__)
            c = shared[5] if shared is not None else False
            if c is False:
                c = None
                if self.angle == 0.0:
                    R = self.rot1(0.0)
                    KR = self._K @ R
                    c = (R, KR, self._K @ KR)
                    for a in c:  # (shared by the parts: read-only)
                        a.setflags(write=False)
                if shared is not None:
                    shared[5] = c
            self._const = c
        return c

    def constant_block(self):
        """(27,) R, K R, K² R of :meth:`constant` row-major, one after the other (the orientation block of a segment
        array, :func:`pitom.path._compiled.segment_array`, of every part of a Slerp that does not turn), read-only."""
        b = getattr(self, "_cblock", None)
        if b is None:
            shared = getattr(self, "_shared", None)
            b = shared[6] if shared is not None else None
            if b is None:
                b = np.concatenate([a.ravel() for a in self.constant()])
                b.setflags(write=False)
                if shared is not None:
                    shared[6] = b
            self._cblock = b
        return b

    def block(self):
        """(31,) R0, K R0, K² R0 row-major, the angle, r: the orientation block ``prm[81:112]`` of a segment array
        (:func:`pitom.path._compiled.segment_array` of a Slerp writes these floats one by one), read-only; kept per
        Slerp and shared through the memo by the Slerps of the same two rotations (functions of them: R0's values are
        the memo key's)."""
        b = getattr(self, "_oblock", None)
        if b is None:
            shared = getattr(self, "_shared", None)
            b = shared[7] if shared is not None else None
            if b is None:
                b = np.concatenate((self.R0.ravel(), self._KR0.ravel(), self._K2R0.ravel(), (self.angle,), self.r))
                b.setflags(write=False)
                if shared is not None:
                    shared[7] = b
            self._oblock = b
        return b

    def sub(self, s0, s1):
        R = self.eval(np.array([float(s0), float(s1)]))[0]
        return Slerp(R[0], R[1])


class Fixed:
    """Orientation not part of the task (position-only robots): R = I, ω = 0."""

    angle = 0.0
    r = np.zeros(3)

    def eval(self, s):
        n = s.size
        return np.broadcast_to(np.eye(3), (n, 3, 3)).copy(), np.zeros((n, 3)), np.zeros((n, 3))

    def eval1(self, s: float):
        return np.eye(3), np.zeros(3), np.zeros(3)

    def sub(self, s0, s1):
        return self


def hermite(y0, m0, y1, m1, u):
    """Cubic Hermite h(u) with h(0)=y0, h'(0)=m0, h(1)=y1, h'(1)=m1: returns h, h', h''."""
    u2, u3 = u * u, u * u * u
    h = (2 * u3 - 3 * u2 + 1) * y0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * y1 + (u3 - u2) * m1
    dh = (6 * u2 - 6 * u) * y0 + (3 * u2 - 4 * u + 1) * m0 + (-6 * u2 + 6 * u) * y1 + (3 * u2 - 2 * u) * m1
    ddh = (12 * u - 6) * y0 + (6 * u - 4) * m0 + (-12 * u + 6) * y1 + (6 * u - 2) * m1
    return h, dh, ddh


class Superposed:
    """Blend orientation: the rest of segment a's rotation superposed on the start of segment b's.

    With both segments' orientations R_a(s) = Exp((s − 1) r_a) R_w and R_b(s) = Exp(s r_b) R_w
    (R_w the orientation at the shared waypoint),

        R(u) = Exp(h_b(u) r_b) Exp((h_a(u) − 1) r_a) R_w,
        ω    = h_b' r_b + h_a' Exp(h_b r_b) r_a,
        ω'   = h_b'' r_b + h_a'' Exp(h_b r_b) r_a + h_a' (h_b' r_b) × (Exp(h_b r_b) r_a),

    with cubic Hermite h_a: (s_a, m_a) → (1, 0) and h_b: (0, 0) → (s_b, m_b). Choosing m_a = A/L_a
    and m_b = A/L_b (A the transition's translation length, L the segments') makes the 6-D twist of
    the transition parallel to the segments' at both ends, i.e. (5.30) holds for f' = J⁻¹x'.
    """

    def __init__(self, R_w, r_a, r_b, s_a, m_a, s_b, m_b):
        self.R_w, self.r_a, self.r_b = (np.asarray(x, float) for x in (R_w, r_a, r_b))
        self.ha = (float(s_a), float(m_a), 1.0, 0.0)
        self.hb = (0.0, 0.0, float(s_b), float(m_b))
        R0, R1 = self.end_rotations()
        self.angle = float(np.linalg.norm(rotation_log(R1 @ R0.T)))

    def end_rotations(self):
        """R(0), R(1) (3, 3): the floats of ``eval(np.array([0.0]))[0][0]`` and ``eval(np.array([1.0]))[0][0]``
        without its Hermite polynomials and identity factors. The Hermite values at the ends are exact
        (h_a(0) = s_a, h_b(0) = 0, h_a(1) = 1, h_b(1) = s_b: every other term is 0·y), so R(0) = I Exp((s_a − 1) r_a) R_w
        and R(1) = Exp(s_b r_b) Exp(0 r_a) R_w with Exp(0) = I exactly (Rodrigues: I + K + K²/2 of K = 0), and a
        product with an exact identity is exact: R(0) = Exp((s_a − 1) r_a) R_w, R(1) = Exp(s_b r_b) R_w, with eval's
        shapes ((1, 3) rotation vectors, (1, 3, 3) @ (3, 3)) so numpy runs the same loops — both ends in one call of
        each, (2, 3) rotation vectors and (2, 3, 3) @ (3, 3): numpy's loops are elementwise and the products one 3 × 3
        per matrix, so each row gets the floats of its own (1, 3) call (tests/path/test_path_stage_latpath.py)."""
        E = rotation_exp(np.array([(self.ha[0] - 1.0) * self.r_a, self.hb[2] * self.r_b]))  # Exp of both, (2, 3, 3)
        P = E @ self.R_w
        return P[0], P[1]

    def eval(self, u):
        ha, dha, ddha = hermite(*self.ha, u)
        hb, dhb, ddhb = hermite(*self.hb, u)
        A = rotation_exp(hb[:, None] * self.r_b)
        C = rotation_exp((ha - 1.0)[:, None] * self.r_a)
        R = A @ C @ self.R_w
        Ara = A @ self.r_a
        wb = dhb[:, None] * self.r_b
        w = wb + dha[:, None] * Ara
        dw = ddhb[:, None] * self.r_b + ddha[:, None] * Ara + dha[:, None] * np.cross(wb, Ara)
        return R, w, dw

    def sub(self, s0, s1):
        raise PathError("a blend transition cannot be cut; blend the original segments instead")
