"""The kinematic limit curve (KLC, Section 5.2.1.1): ṡ_max(s) of (5.7) at knots, joined by a cubic spline.

Knots are either ``n`` evenly spaced points (the seed's experiment used five) or chosen by path
curvature (:class:`CurvatureKnots`, the OptimalKnot idea of Figure 5.2). The spline is scipy's
``CubicSpline`` with not-a-knot end conditions; it is rebuilt here in closed form (slopes from the
same linear system scipy solves; tests check the coefficients against scipy to 1e-12) because
scipy's constructor alone costs ~110 µs, half of the online planning budget.

Figure 5.2 as printed compares f'' with itself (a hat was lost), and a prediction of f'' from f'''
would never refine a quadratic Bézier (f''' = 0) although its KLC is far from linear. pitom's rule
keeps the figure's loop — shrink the step Δs = Δs_0/(k+1) until a first-order prediction made with
the curvature at the last knot is good — and predicts the KLC itself:
ṡ_max(s_n + Δs) ≈ ṡ_max(s_n) + Δs·dṡ_max/ds(s_n), with dṡ_max/ds = −|q̇_max,i| sign(f'_i) f''_i/f'_i² for the
joint i active in (5.7), accepting when the evaluated ṡ_max(s_n + Δs) is within ``tol``·ṡ_max(s_n) of
the prediction. Every trial costs one path evaluation (for a Cartesian path one inverse-kinematics
solve and one Jacobian, (5.3)); all are counted.

Evenly spaced knots are complemented where ṡ_max itself dips between two knots (a peak of some |f'_i|,
issue 4): the cubic Hermite of f'_i from (f'_i, f''_i) at the interval's knots — data the knots already
cost — predicts (5.7) inside, and where it falls > 5 % below both knot values a knot is inserted at the
predicted minimum (counted), at most 8 times (:func:`_tangent_peak_knots`).

The spline build, its evaluation, min_on and the Bernstein screen of ramp_excess run compiled
(:mod:`pitom.planning._core`); the Python versions here are their reference (``_core.CROSS_CHECK``).

A not-a-knot spline through widely varying values can dip to ≤ 0 between knots; then the interval of
the dip is halved (one more tangent evaluation, counted) up to six times before `PlanningError`.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np

from ..errors import PathError, PlanningError
from . import _core
from .dynamics import velocity_limit

_MAX_DIP_REFINEMENTS = 6  # knot insertions allowed where the spline dips to <= 0
_DIP_TOL = 0.05  # insert a knot where the predicted ṡ_max (5.7) dips > 5 % below both knots of its interval
_PEAK_GRID = 32  # check points per knot interval (the planner's switching-point grid)
_MAX_PEAK_KNOTS = 8  # knot insertions allowed for tangent peaks between knots
# C(m, j)/C(6, j): power (ascending, on [0, 1]) to Bernstein coefficients of a degree-6 polynomial
_BERN = [[float(np.prod(range(m - j + 1, m + 1)) / np.prod(range(7 - j, 7))) for j in range(m + 1)] for m in range(7)]
BERNSTEIN = np.zeros((7, 7))  # _BERN as a (7, 7) array for the compiled screen
for _m, _row in enumerate(_BERN):
    BERNSTEIN[_m, :len(_row)] = _row
# BERNSTEIN stays writable (a kernel input; read-only would be another compiled type); never written


MAX_KNOTS = 10_000  # KLC knots at most (klc_knots=n and CurvatureKnots alike): bounded work per plan
DS0_MIN = 1e-3  # smallest CurvatureKnots.ds0
MAX_HALVINGS = 64  # largest CurvatureKnots.max_halvings


@dataclass(frozen=True)
class CurvatureKnots:
    """Curvature-chosen KLC knots (Figure 5.2): initial step ``ds0`` (in s), relative tolerance ``tol``,
    at most ``max_halvings`` step reductions per knot (Δs ≥ ds0/(max_halvings + 1))."""

    ds0: float = 0.25
    tol: float = 0.02
    max_halvings: int = 15

    def __post_init__(self):
        for name in ("ds0", "tol", "max_halvings"):
            x = getattr(self, name)
            if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.integer, np.floating)):
                raise PlanningError(f"CurvatureKnots.{name} must be a real number, got {type(x).__name__} {x!r}")
        if not (np.isfinite(self.ds0) and DS0_MIN <= self.ds0 <= 1):
            raise PlanningError(f"CurvatureKnots.ds0 must be in [{DS0_MIN:g}, 1], got {self.ds0}")
        if not (np.isfinite(self.tol) and self.tol > 0):
            raise PlanningError(f"CurvatureKnots.tol must be > 0, got {self.tol}")
        if int(self.max_halvings) != self.max_halvings or not 0 <= self.max_halvings <= MAX_HALVINGS:
            raise PlanningError(f"CurvatureKnots.max_halvings must be an integer in [0, {MAX_HALVINGS}], got "
                                f"{self.max_halvings}")


def not_a_knot_coefficients(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Coefficients (4, K-1) of the not-a-knot cubic spline through (x, y), highest power first
    (the layout of scipy's ``CubicSpline.c``): on [x_k, x_k+1], y = c0 t³ + c1 t² + c2 t + c3."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n = x.size
    h = np.diff(x)
    delta = np.diff(y) / h
    if n == 2:
        slopes = np.array([delta[0], delta[0]])
    elif n == 3:  # not-a-knot at both ends of 3 points: the parabola through them (as scipy)
        c2 = (delta[1] - delta[0]) / (x[2] - x[0])
        slopes = np.array([delta[0] - c2 * h[0], delta[0] + c2 * h[0], delta[1] + c2 * h[1]])
    else:
        hl, dl = h.tolist(), delta.tolist()
        sub, dia, sup, r = [0.0] * n, [0.0] * n, [0.0] * n, [0.0] * n
        for k in range(1, n - 1):  # C² continuity at interior knots
            sub[k], dia[k], sup[k] = hl[k], 2.0 * (hl[k - 1] + hl[k]), hl[k - 1]
            r[k] = 3.0 * (hl[k] * dl[k - 1] + hl[k - 1] * dl[k])
        d0 = hl[0] + hl[1]  # not-a-knot: third derivative continuous at x_1 ...
        dia[0], sup[0] = hl[1], d0
        r[0] = ((hl[0] + 2.0 * d0) * hl[1] * dl[0] + hl[0] ** 2 * dl[1]) / d0
        d1 = hl[-1] + hl[-2]  # ... and at x_{n-2}
        sub[-1], dia[-1] = d1, hl[-2]
        r[-1] = (hl[-1] ** 2 * dl[-2] + (2.0 * d1 + hl[-1]) * hl[-2] * dl[-1]) / d1
        for k in range(1, n):  # the system is tridiagonal: Thomas elimination (checked against scipy)
            w = sub[k] / dia[k - 1]
            dia[k] -= w * sup[k - 1]
            r[k] -= w * r[k - 1]
        sl = [0.0] * n
        sl[-1] = r[-1] / dia[-1]
        for k in range(n - 2, -1, -1):
            sl[k] = (r[k] - sup[k] * sl[k + 1]) / dia[k]
        slopes = np.array(sl)
    t = (slopes[:-1] + slopes[1:] - 2.0 * delta) / h  # cubic Hermite on each interval
    c = np.empty((4, n - 1))
    c[0] = t / h
    c[1] = (delta - slopes[:-1]) / h - t
    c[2] = slopes[:-1]
    c[3] = y[:-1]
    return c


def _critical_py(knots, coef):
    """The spline's critical points inside each interval, in Python (the reference of the kernel)."""
    kl, h = knots.tolist(), np.diff(knots).tolist()
    crit = []
    for k, (c0, c1, c2, _) in enumerate(coef.T.tolist()):
        A, B, C = 3.0 * c0, 2.0 * c1, c2  # KLC'(t) = A t² + B t + C on interval k
        if abs(A) <= 1e-14 * (abs(B) + abs(C) + 1e-300):
            roots = [-C / B] if B != 0 else []
        else:
            disc = B * B - 4 * A * C
            if disc < 0:
                roots = []
            else:
                qq = -0.5 * (B + (disc**0.5 if B >= 0 else -(disc**0.5)))
                roots = [qq / A] + ([C / qq] if qq != 0 else [])
        for r in roots:
            if 0.0 < r < h[k]:
                crit.append(kl[k] + r)
    return np.array(sorted(crit))


def _eval_py(knots, coef, s):
    """The spline at an array s with numpy (the reference of the kernels)."""
    s = np.asarray(s, dtype=float)
    k = np.clip(np.searchsorted(knots, s, side="right") - 1, 0, coef.shape[1] - 1)
    t = s - knots[k]
    c = coef[:, k]
    return ((c[0] * t + c[1]) * t + c[2]) * t + c[3]


def _eval1_py(kl, cl, s):
    k = min(max(bisect.bisect_right(kl, s) - 1, 0), len(cl) - 1)
    c0, c1, c2, c3 = cl[k]
    t = s - kl[k]
    return ((c0 * t + c1) * t + c2) * t + c3


def _peak_knot_py(s_arr, dq, ddq, v_arr, qd_max):
    """One pass of the tangent-peak check with numpy (the reference of _core.knot_pass): (k, s_new)."""
    qd = np.abs(np.asarray(qd_max, dtype=float))
    tau = (np.arange(1, _PEAK_GRID) / _PEAK_GRID)[None, :, None]
    h00, h10 = 2 * tau**3 - 3 * tau**2 + 1, tau**3 - 2 * tau**2 + tau
    h01, h11 = -2 * tau**3 + 3 * tau**2, tau**3 - tau**2
    h = np.diff(s_arr)[:, None, None]
    H = h00 * dq[:-1, None] + h10 * h * ddq[:-1, None] + h01 * dq[1:, None] + h11 * h * ddq[1:, None]
    with np.errstate(divide="ignore"):
        pred = np.min(qd / np.abs(H), axis=2)
    depth = pred / np.minimum(v_arr[:-1], v_arr[1:])[:, None]
    k, j = np.unravel_index(int(np.argmin(depth)), depth.shape)
    if not depth[k, j] * (1.0 + _DIP_TOL) < 1.0:
        return -1, 0.0
    return int(k), float(s_arr[k] + tau[0, j, 0] * h[k, 0, 0])


def _readonly(a):
    v = a.view()
    v.setflags(write=False)
    return v


class KLCDipError(PlanningError):
    """The KLC spline dips to ≤ 0 (knots too coarse for a rapidly changing ṡ_max); ``s`` locates it."""

    def __init__(self, s, message):
        super().__init__(message)
        self.s = float(s)


class KinematicLimitCurve:
    """KLC(s) [1/s]: the cubic spline through ṡ_max (5.7) at ``knots`` (K,) with ``values`` (K,).

    ``path_evaluations`` counts the tangent evaluations spent on the knots (the seed's JT)."""

    def __init__(self, knots, values, path_evaluations: int):
        # private writable arrays for the kernels (one compiled type), public read-only views of them
        self._k = np.array(knots, dtype=float)
        values = np.array(values, dtype=float)
        self.path_evaluations = int(path_evaluations)
        # coefficients (not_a_knot_coefficients), the critical points (local extrema) inside each interval
        # (roots of 3c0 t² + 2c1 t + c2) and the smallest value at knots and critical points: compiled
        self._c, self._cr, vmin, s_bad = _core.klc_build(self._k, values, _core.EXPONENTS)
        self.knots, self.values, self.coef, self.critical = (_readonly(a) for a in (self._k, values, self._c, self._cr))
        if _core.CROSS_CHECK:
            coef = not_a_knot_coefficients(self._k, values)
            crit = _critical_py(self._k, coef)
            pts = np.concatenate([self._k, crit])
            vals = np.concatenate([values, _eval_py(self._k, coef, crit)]) if crit.size else values
            _core.same((self._c, self._cr, vmin, s_bad), (coef, crit, vals.min(), pts[int(np.argmin(vals))]), "klc_build")
        if vmin <= 0:
            raise KLCDipError(s_bad,
                f"the KLC spline through {self.knots.size} knots dips to {vmin:.3g} <= 0 near s = {s_bad:.4g}; "
                "use more knots"
            )

    @property
    def _kl(self):
        return self.knots.tolist()

    @property
    def _cl(self):
        return self.coef.T.tolist()

    @property
    def _crit_list(self):
        return self.critical.tolist()

    def __call__(self, s):
        """KLC at s (scalar -> float, array -> array), s in [knots[0], knots[-1]]."""
        if isinstance(s, float) or np.ndim(s) == 0:
            v = float(_core.klc_at(self._k, self._c, float(s)))
            if _core.CROSS_CHECK:
                _core.same(v, _eval1_py(self._kl, self._cl, float(s)), "klc_at")
            return v
        s = np.asarray(s, dtype=float)
        v = _core.klc_many(self._k, self._c, np.ascontiguousarray(s.ravel())).reshape(s.shape)
        if _core.CROSS_CHECK:
            _core.same(v, _eval_py(self._k, self._c, s), "klc_many")
        return v

    def derivative(self, s):
        """dKLC/ds at s (array)."""
        s = np.asarray(s, dtype=float)
        k = np.clip(np.searchsorted(self.knots, s, side="right") - 1, 0, self.coef.shape[1] - 1)
        t = s - self.knots[k]
        c = self.coef[:, k]
        return (3 * c[0] * t + 2 * c[1]) * t + c[2]

    def min_on(self, a: float, b: float) -> tuple[float, float]:
        """(min KLC on [a, b], its location): exact, from the end points and the spline's critical points."""
        best, best_s = _core.klc_min_on(self._k, self._c, self._cr, float(a), float(b))
        if _core.CROSS_CHECK:
            _core.same((best, best_s), self._min_on_py(a, b), "klc_min_on")
        return float(best), float(best_s)

    def _min_on_py(self, a, b):
        """min_on in Python (the reference of the kernel)."""
        best_s, best = a, _eval1_py(self._kl, self._cl, a)
        vb = _eval1_py(self._kl, self._cl, b)
        if vb < best:
            best_s, best = b, vb
        lo = bisect.bisect_right(self._crit_list, a)
        for s in self._crit_list[lo:]:
            if s >= b:
                break
            v = _eval1_py(self._kl, self._cl, s)
            if v < best:
                best_s, best = float(s), v
        return best, best_s

    def ramp_excess(self, a: float, b: float, u_a: float, slope: float, tol: float = 0.0) -> tuple[float, float]:
        """(max of u(s) − KLC(s)² on [a, b], its location) for a ramp that is linear in ṡ²:
        u(s) = u_a + slope·(s − a) [1/s², slope in 1/s² per unit s] (a constant-s̈ phase, slope = 2 s̈).

        Exact on the spline, not on a grid. On each cubic piece h = KLC² − u is a degree-6 polynomial;
        its Bernstein coefficients on the piece bound it from below (min h ≥ min coefficient). A piece
        whose bound leaves an excess ≤ ``tol`` is not refined and contributes that bound; any other piece
        is maximized exactly at its ends and the real roots of h' (np.roots). So the value returned is
        never below the true maximum, and equals it whenever it exceeds ``tol``."""
        a, b = float(a), float(b)
        if not b >= a:
            raise PlanningError(f"ramp_excess: empty interval [{a:.6g}, {b:.6g}]")
        best, best_s, decided = _core.ramp_excess_bound(self._k, self._c, BERNSTEIN, a, b, float(u_a),
                                                        float(slope), float(tol))
        if decided:  # every piece settled by its Bernstein bound (the same arithmetic as below)
            if _core.CROSS_CHECK:
                _core.same((best, best_s), self._ramp_excess_py(a, b, u_a, slope, tol), "ramp_excess_bound")
            return float(best), float(best_s)
        return self._ramp_excess_py(a, b, u_a, slope, tol)

    def _ramp_excess_py(self, a, b, u_a, slope, tol):
        kl, cl = self._kl, self._cl
        k0 = min(max(bisect.bisect_right(kl, a) - 1, 0), len(cl) - 1)
        k1 = min(max(bisect.bisect_left(kl, b) - 1, 0), len(cl) - 1)
        best, best_s = -np.inf, a
        for k in range(k0, max(k0, k1) + 1):
            lo = a if k == k0 else kl[k]
            hi = b if k == k1 else kl[k + 1]
            if hi < lo:
                continue
            c0, c1, c2, c3 = cl[k]  # KLC = c0 t³ + c1 t² + c2 t + c3, t = s − knot_k
            t0, w = lo - kl[k], hi - lo
            # the cubic in τ ∈ [0, 1], s = lo + w τ (ascending powers)
            p0 = ((c0 * t0 + c1) * t0 + c2) * t0 + c3
            p1 = ((3 * c0 * t0 + 2 * c1) * t0 + c2) * w
            p2 = (3 * c0 * t0 + c1) * w * w
            p3 = c0 * w * w * w
            P = (p0, p1, p2, p3)
            h = [0.0] * 7  # KLC² − u in τ
            for i in range(4):
                for j in range(4):
                    h[i + j] += P[i] * P[j]
            h[0] -= u_a + slope * (lo - a)
            h[1] -= slope * w
            # Bernstein coefficients of degree 6: β_m = Σ_{j ≤ m} C(m, j)/C(6, j) h_j
            bmin = min(sum(_BERN[m][j] * h[j] for j in range(m + 1)) for m in range(7))
            if -bmin <= tol:
                if -bmin > best:
                    best, best_s = -bmin, lo
                continue
            cand = [0.0, 1.0]
            dh = [j * h[j] for j in range(6, 0, -1)]  # h'(τ), highest power first
            while dh and dh[0] == 0.0:
                dh.pop(0)
            # every root's real part in range is a candidate: a near-double root (tangency) may come back
            # with a small imaginary part, and an extra sample can only raise the maximum towards the truth
            if len(dh) > 1:
                cand += [float(z.real) for z in np.roots(dh) if 0.0 < z.real < 1.0]
            for tau in cand:
                ex = -(((((h[6] * tau + h[5]) * tau + h[4]) * tau + h[3]) * tau + h[2]) * tau + h[1]) * tau - h[0]
                if ex > best:
                    best, best_s = ex, lo + w * tau
        return float(best), float(best_s)

def build_klc(path, qd_max: np.ndarray, knots) -> tuple[KinematicLimitCurve, dict]:
    """KLC for ``path`` with link velocity limits ``qd_max`` (dof,).

    ``knots``: an int n >= 2 (evenly spaced s = 0, 1/(n-1), ..., 1) or :class:`CurvatureKnots`.
    Returns the KLC and the path samples at s = 0 and s = 1 as {s: (q, f', f'')}, reused by the
    planner for the boundary dynamics, plus ``samples["knots"]`` = (s (K,), f' (K, dof), f'' (K, dof)) at
    the knots whose tangents were evaluated (the thesis mode's joint-speed bound between knots).
    """
    samples: dict[float, tuple] = {}
    if isinstance(knots, (bool, np.bool_)) or not isinstance(knots, (int, np.integer, CurvatureKnots)):
        raise PlanningError(f"klc_knots must be an int >= 2 or CurvatureKnots, got {knots!r}")
    if isinstance(knots, CurvatureKnots):
        s_list, v_list, evals = _curvature_knots(path, qd_max, knots, samples)
    else:
        n = int(knots)
        if not 2 <= n <= MAX_KNOTS:
            raise PlanningError(f"klc_knots must be an int in [2, {MAX_KNOTS}], got {n}")
        s_arr = _even_knots(n)
        q, dq, ddq = path.evaluate(s_arr)
        q = np.ascontiguousarray(q, dtype=float)
        dq = np.ascontiguousarray(dq, dtype=float)
        ddq = np.ascontiguousarray(ddq, dtype=float)
        _check_shapes(q, dq, ddq, s_arr)
        qd = np.ascontiguousarray(qd_max, dtype=float)
        status, v_arr, k, s_new = _core.knot_pass(s_arr, q, dq, ddq, qd, _PEAK_BASIS, _PEAK_TAU)  # compiled
        if status == 2:
            _check_knot(q[k], dq[k], ddq[k], s_new)  # raises, naming s and the quantity
        samples[0.0] = (q[0], dq[0], ddq[0])
        samples[1.0] = (q[-1], dq[-1], ddq[-1])
        samples["knots"] = (s_arr, dq, ddq)
        if status == 0:  # finite ṡ_max at the knots and no knot to add (the common case)
            try:  # finite ṡ_max: the check of the loop below is known to pass
                fast = KinematicLimitCurve(s_arr, v_arr, s_arr.size)
            except KLCDipError:
                fast = None
            if _core.CROSS_CHECK:  # the production fast path against the general route below
                ref = _klc_refined(path, qd_max, *_tangent_peak_knots(path, qd_max, s_arr, q, dq, ddq))
                if fast is not None:
                    _core.same((fast.knots, fast.values, fast.coef, fast.critical, float(fast.path_evaluations)),
                               (ref.knots, ref.values, ref.coef, ref.critical, float(ref.path_evaluations)),
                               "build_klc fast path")
            if fast is not None:
                return fast, samples
            s_list, v_list, evals = s_arr, v_arr, s_arr.size
        else:
            s_list, v_list, evals = _tangent_peak_knots(path, qd_max, s_arr, q, dq, ddq, samples)
    return _klc_refined(path, qd_max, s_list, v_list, evals, samples), samples


def _klc_refined(path, qd_max, s_list, v_list, evals, samples=None):
    """The KLC through the knots s_list (ṡ_max v_list), halving a knot interval wherever the spline dips
    (KLCDipError), at most _MAX_DIP_REFINEMENTS times; ``evals`` tangent evaluations so far."""
    v_arr = np.ascontiguousarray(v_list, dtype=float)
    s_arr = np.ascontiguousarray(s_list, dtype=float)
    for _ in range(_MAX_DIP_REFINEMENTS + 1):
        if not _core.all_finite(np.atleast_2d(v_arr)):
            k = int(np.flatnonzero(~np.isfinite(v_arr))[0])
            raise PathError(f"path tangent f'(s) is zero for every joint at s = {s_arr[k]:.6g}; the KLC (5.7) is unbounded there")
        try:
            return KinematicLimitCurve(s_arr, v_arr, evals)
        except KLCDipError as dip:  # knots too coarse: halve the interval of the dip (one more tangent evaluation)
            last = dip
            k = min(max(int(np.searchsorted(s_arr, dip.s, side="right")) - 1, 0), s_arr.size - 2)
            mid = 0.5 * (s_arr[k] + s_arr[k + 1])
            q_m, dq, ddq_m = path.evaluate(float(mid))
            dq = np.asarray(dq, dtype=float)
            _check_knot(q_m, dq, ddq_m, mid)
            evals += 1
            s_arr = np.insert(s_arr, k + 1, mid)
            v_arr = np.insert(v_arr, k + 1, velocity_limit(dq, qd_max))
            if samples is not None and "knots" in samples:
                ks, kd, kdd = samples["knots"]
                j = int(np.searchsorted(ks, mid))
                samples["knots"] = (np.insert(ks, j, mid), np.insert(kd, j, dq, axis=0),
                                    np.insert(kdd, j, np.asarray(ddq_m, dtype=float), axis=0))
    raise last


def _tangent_peak_knots(path, qd_max, s_arr, q, dq, ddq, samples=None):
    """Evenly spaced knots plus a knot wherever ṡ_max dips between two knots (issue 4).

    ṡ_max(s) = min_i q̇_max,i/|f'_i(s)| (5.7) dips where some |f'_i| peaks. The knot data already hold
    f'(s_k) and f''(s_k), so on each interval the cubic Hermite H_i(s) of f'_i (matching f'_i and its
    derivative f''_i at both knots) predicts f'_i between the knots at no cost. Where the predicted limit
    min_i q̇_max,i/|H_i(s)| (on ``_PEAK_GRID`` points per interval) falls below the lower of the interval's
    two knot values by more than ``_DIP_TOL`` — a dip no spline through the knots can show — one knot is
    inserted at the predicted minimum (one more tangent evaluation, counted) and the check repeats, at most
    ``_MAX_PEAK_KNOTS`` times. For joint lines (f' constant) and quadratic Béziers (f' linear) H_i = f'_i,
    each q̇_max,i/|f'_i| is smallest at an end of the interval, so the rule never adds a knot there.
    Returns (knots, ṡ_max at them, tangent evaluations)."""
    # no copies: the arrays are only replaced (np.insert), never written
    s_arr, q, dq, ddq = (np.ascontiguousarray(a, dtype=float) for a in (s_arr, q, dq, ddq))
    qd = np.ascontiguousarray(qd_max, dtype=float)
    v_arr = np.asarray(velocity_limit(dq, qd_max), dtype=float)
    evals = s_arr.size
    for _ in range(_MAX_PEAK_KNOTS):
        # compiled (same arithmetic): ṡ_max at the knots and the deepest predicted dip
        status, v_k, k, s_new = _core.knot_pass(s_arr, q, dq, ddq, qd, _PEAK_BASIS, _PEAK_TAU)
        if _core.CROSS_CHECK:
            _core.same(v_k, v_arr, "knot_pass velocity_limit")
            if status != 3:
                ref = _peak_knot_py(s_arr, dq, ddq, v_arr, qd_max)
                _core.same((float(k), s_new if k >= 0 else 0.0), (float(ref[0]), ref[1]), "knot_pass")
        if status == 3:
            break  # a zero tangent: reported by build_klc
        if k < 0:
            break
        s_new = float(s_new)
        q_n, dq_n, ddq_n = path.evaluate(s_new)
        dq_n = np.asarray(dq_n, dtype=float)
        _check_knot(q_n, dq_n, ddq_n, s_new)
        evals += 1
        s_arr = np.insert(s_arr, k + 1, s_new)
        q = np.insert(q, k + 1, np.asarray(q_n, dtype=float), axis=0)
        dq = np.insert(dq, k + 1, dq_n, axis=0)
        ddq = np.insert(ddq, k + 1, np.asarray(ddq_n, dtype=float), axis=0)
        v_arr = np.insert(v_arr, k + 1, velocity_limit(dq_n, qd_max))
    if samples is not None:
        samples["knots"] = (s_arr, dq, ddq)
    return s_arr, v_arr, evals


def _peak_basis():
    """The cubic Hermite basis h00, h10, h01, h11 at the interior fractions j/_PEAK_GRID (numpy, as before)."""
    tau = np.arange(1, _PEAK_GRID) / _PEAK_GRID
    basis = np.array([2 * tau**3 - 3 * tau**2 + 1, tau**3 - 2 * tau**2 + tau, -2 * tau**3 + 3 * tau**2, tau**3 - tau**2])
    return basis, tau  # kernel inputs, never written


_PEAK_BASIS, _PEAK_TAU = _peak_basis()


_EVEN_KNOTS: dict = {}


def _even_knots(n):
    """np.linspace(0, 1, n), read-only and built once per n."""
    g = _EVEN_KNOTS.get(n)
    if g is None:
        g = _EVEN_KNOTS[n] = np.linspace(0.0, 1.0, n)  # writable: a kernel input, never written
    return g


def _check_knot(q, dq, ddq, s):
    """PathError naming s and the quantity unless q, f', f'' at the knot s are all finite."""
    for name, a in (("position q(s)", q), ("tangent f'(s)", dq), ("curvature f''(s)", ddq)):
        if not np.all(np.isfinite(np.asarray(a, dtype=float))):
            raise PathError(f"path returned a non-finite {name} at the KLC knot s = {float(s):.6g}: {np.asarray(a)}")


def _check_shapes(q, dq, ddq, s_arr):
    shape = (s_arr.size, dq.shape[-1] if dq.ndim == 2 else -1)
    for name, a in (("q", q), ("f'", dq), ("f''", ddq)):
        if a.shape != shape:
            raise PathError(f"path.evaluate at the {s_arr.size} KLC knots returned {name} of shape {a.shape}, "
                            f"expected (knots, dof) = {shape}")


def _curvature_knots(path, qd_max, rule: CurvatureKnots, samples):
    def ev(s):
        q, dq, ddq = path.evaluate(float(s))
        dq = np.asarray(dq, dtype=float)
        _check_knot(q, dq, ddq, s)
        return np.asarray(q, dtype=float), dq, np.asarray(ddq, dtype=float)

    evals = 1
    cur = ev(0.0)
    samples[0.0] = cur
    ks, kd, kdd = [0.0], [cur[1]], [cur[2]]
    s_n = 0.0
    s_list, v_list = [0.0], [velocity_limit(cur[1], qd_max)]
    while s_n < 1.0 - 1e-12:
        v_n, slope_n = _klc_slope(cur[1], cur[2], qd_max)
        for k in range(rule.max_halvings + 1):
            ds = min(rule.ds0 / (k + 1), 1.0 - s_n)
            trial = ev(s_n + ds)
            evals += 1
            pred = v_n + ds * slope_n  # first-order prediction of the KLC from the curvature f''(s_n)
            v_try = velocity_limit(trial[1], qd_max)
            if abs(v_try - pred) <= rule.tol * v_n or k == rule.max_halvings:
                break
        s_n = 1.0 if s_n + ds >= 1.0 - 1e-12 else s_n + ds
        cur = trial
        if len(s_list) >= MAX_KNOTS:
            raise PlanningError(f"CurvatureKnots({rule.ds0}, {rule.tol}, {rule.max_halvings}) needs more than "
                                f"{MAX_KNOTS} KLC knots on this path (at s = {s_n:.6g}); raise tol or ds0")
        s_list.append(s_n)
        v_list.append(v_try)
        ks.append(s_n)
        kd.append(trial[1])
        kdd.append(trial[2])
    samples[1.0] = cur
    samples["knots"] = (np.array(ks), np.array(kd), np.array(kdd))
    return np.array(s_list), np.array(v_list), evals


def _klc_slope(dq, ddq, qd_max):
    """ṡ_max(s) (5.7) and its slope d/ds = −|q̇_max,i| sign(f'_i) f''_i / f'_i² for the active joint i."""
    a = np.abs(dq)
    with np.errstate(divide="ignore"):
        ratio = np.where(a > 0, np.abs(qd_max) / np.where(a > 0, a, 1.0), np.inf)
    i = int(np.argmin(ratio))
    v = float(ratio[i])
    if not np.isfinite(v):
        raise PathError("path tangent f'(s) is zero for every joint; the KLC (5.7) is unbounded there")
    return v, float(-abs(qd_max[i]) * np.sign(dq[i]) * ddq[i] / dq[i] ** 2)
