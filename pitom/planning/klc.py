"""The kinematic limit curve (KLC, Section 5.2.1.1): ṡ_max(s) of (5.7) at knots, joined by a cubic spline
(docs/planning.md 1.3).

Knots: ``n`` evenly spaced (the seed's experiment used five) or chosen by path curvature
(:class:`CurvatureKnots`, Figure 5.2). The figure as printed compares f'' with itself (a hat was lost), and a
prediction of f'' from f''' would never refine a quadratic Bézier (f''' = 0), so the rule predicts the KLC
itself, ṡ_max(s_n + Δs) ≈ ṡ_max(s_n) + Δs·dṡ_max/ds (:func:`_klc_slope`), accepted within ``tol``·ṡ_max(s_n).
Every trial costs one path evaluation (for a Cartesian path one IK solve and one Jacobian, (5.3)), counted.

The spline is scipy's not-a-knot ``CubicSpline`` rebuilt in closed form and compiled (:mod:`._core`; checked
against scipy to 1e-10) because scipy's constructor alone costs ~110 µs, half of the online planning budget.
Between evenly spaced knots ṡ_max can dip where some |f'_i| peaks (issue 4): the cubic Hermite of f'_i from
the knots' f', f'' predicts (5.7) inside, and its integral is checked against the knots' own Δq_i (5.3) for
a peak the Hermite misses (the chord check); a knot goes in where either fires, at most 8 times
(:func:`_tangent_peak_knots`). A spline that dips to ≤ 0 between knots has the interval of the dip halved
(counted) up to six times before `PlanningError`.
"""

from __future__ import annotations

import copyreg
import functools
from dataclasses import dataclass

import numpy as np

from ..errors import PathError, PlanningError, frozen_result
from . import _core
from .dynamics import velocity_limit

_MAX_DIP_REFINEMENTS = 6  # knot insertions allowed where the spline dips to <= 0
_PEAK_GRID = 32  # check points per knot interval (the planner's switching-point grid)
_MAX_PEAK_KNOTS = 8  # knot insertions allowed for tangent peaks between knots
# C(m, j)/C(6, j): power (ascending, on [0, 1]) to Bernstein coefficients of a degree-6 polynomial, (7, 7)
BERNSTEIN = np.zeros((7, 7))
for _m in range(7):
    for _j in range(_m + 1):
        BERNSTEIN[_m, _j] = float(np.prod(range(_m - _j + 1, _m + 1)) / np.prod(range(7 - _j, 7)))
# BERNSTEIN stays writable (a kernel input; read-only would be another compiled type); never written


MAX_KNOTS = 10_000  # KLC knots at most (klc_knots=n and CurvatureKnots alike): bounded work per plan
DS0_MIN = 1e-3  # smallest CurvatureKnots.ds0
MAX_HALVINGS = 64  # largest CurvatureKnots.max_halvings


@frozen_result("make another rule (CurvatureKnots(ds0=…, tol=…, max_halvings=…), or dataclasses.replace(knots, tol=…))")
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
        # one type per field, so equal rules (== and hash: plan_segment's planner cache) behave the same
        object.__setattr__(self, "ds0", float(self.ds0))
        object.__setattr__(self, "tol", float(self.tol))
        object.__setattr__(self, "max_halvings", int(self.max_halvings))


def _readonly(a):
    v = a.view()
    v.setflags(write=False)
    return v


class KLCDipError(PlanningError):
    """The KLC spline dips to ≤ 0 (knots too coarse for a rapidly changing ṡ_max); ``s`` locates it."""

    def __init__(self, s, message):
        super().__init__(message)
        self.s = float(s)

    def __reduce__(self):  # pickle / copy: BaseException's would call cls(message) (review 15)
        return copyreg.__newobj__, (type(self),), {**self.__dict__, "args": self.args}


@frozen_result("build a new curve (KinematicLimitCurve(knots, values, path_evaluations), or plan the segment anew)")
class KinematicLimitCurve:
    """KLC(s) [1/s]: the cubic spline through ṡ_max (5.7) at ``knots`` (K,) with ``values`` (K,).

    ``path_evaluations`` counts the tangent evaluations spent on the knots (the seed's JT).

    Frozen (a plan's ``klc`` is part of the plan): assigning or deleting an attribute raises
    :class:`pitom.errors.FrozenResultError` (before, assigning ``knots`` replaced the public view and
    ``path_evaluations`` took any value); the fields are set once through the instance dict."""

    def __init__(self, knots, values, path_evaluations: int):
        # private writable arrays for the kernels (one compiled type), public read-only views of them
        d = self.__dict__  # (frozen: the fields go into the instance dict, __setattr__ refuses)
        d["_k"] = k = np.array(knots, dtype=float)
        d["_v"] = values = np.array(values, dtype=float)
        d["path_evaluations"] = int(path_evaluations)
        # not-a-knot coefficients (4, K-1), the critical points (local extrema) inside each interval
        # (roots of 3c0 t² + 2c1 t + c2) and the smallest value at knots and critical points: compiled
        d["_c"], d["_cr"], vmin, s_bad = _core.klc_build(k, values)
        if vmin <= 0:
            raise KLCDipError(s_bad,
                f"the KLC spline through {self.knots.size} knots dips to {vmin:.3g} <= 0 near s = {s_bad:.4g}; "
                "use more knots"
            )

    @classmethod
    def _from_parts(cls, knots, values, coef, crit, path_evaluations: int):
        """The KLC from the arrays :func:`pitom.planning._core.klc_build` returned for these knots and values
        (the compiled planner's, whose dip check passed); the arrays are kept, not copied (never written)."""
        self = object.__new__(cls)
        self.__dict__.update(_k=knots, _v=values, _c=coef, _cr=crit, path_evaluations=int(path_evaluations))
        return self

    # public read-only views of the private kernel inputs, made on first access
    knots = functools.cached_property(lambda self: _readonly(self._k))
    knots.__doc__ = "(K,) the knots s_k"
    values = functools.cached_property(lambda self: _readonly(self._v))
    values.__doc__ = "(K,) ṡ_max (5.7) at the knots [1/s]"
    coef = functools.cached_property(lambda self: _readonly(self._c))
    coef.__doc__ = "(4, K − 1) the not-a-knot spline's coefficients per interval, highest power first"
    critical = functools.cached_property(lambda self: _readonly(self._cr))
    critical.__doc__ = "the spline's critical points (local extrema) inside the intervals, sorted"

    def __call__(self, s):
        """KLC at s (scalar -> float, array -> array), s in [knots[0], knots[-1]]."""
        if isinstance(s, float) or np.ndim(s) == 0:
            return float(_core.klc_at(self._k, self._c, float(s)))
        s = np.asarray(s, dtype=float)
        return _core.klc_many(self._k, self._c, np.ascontiguousarray(s.ravel())).reshape(s.shape)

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
        return float(best), float(best_s)

    def ramp_excess(self, a: float, b: float, u_a: float, slope: float, tol: float = 0.0) -> tuple[float, float]:
        """(max of u(s) − KLC(s)² on [a, b], its location) for a ramp that is linear in ṡ²:
        u(s) = u_a + slope·(s − a) [1/s², slope in 1/s² per unit s] (a constant-s̈ phase, slope = 2 s̈).

        Exact on the spline, not on a grid. On each cubic piece h = KLC² − u is a degree-6 polynomial;
        its Bernstein coefficients on the piece bound it from below (min h ≥ min coefficient). A piece
        whose bound leaves an excess ≤ ``tol`` is not refined and contributes that bound; any other piece
        is maximized exactly at its ends and the real roots of h' in (0, 1) (the derivative cascade of
        :func:`._core._unit_critical_points`: h^(k) is monotone between the roots of h^(k+1), each bracket
        solved by safeguarded Newton; the roots of the higher derivatives are sampled too). So the value
        returned is never below the true maximum, and equals it whenever it exceeds ``tol``."""
        a, b = float(a), float(b)
        if not b >= a:
            raise PlanningError(f"ramp_excess: empty interval [{a:.6g}, {b:.6g}]")
        best, best_s = _core.ramp_excess(self._k, self._c, BERNSTEIN, a, b, float(u_a), float(slope), float(tol))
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
        q, dq, ddq = (np.ascontiguousarray(a, dtype=float) for a in path.evaluate(s_arr))
        _check_shapes(q, dq, ddq, s_arr)
        qd = np.ascontiguousarray(qd_max, dtype=float)
        status, v_arr, k, s_new = _core.knot_pass(s_arr, q, dq, ddq, qd, _PEAK_BASIS, _PEAK_TAU)  # compiled
        if status == 2:
            _check_knot(q[k], dq[k], ddq[k], s_new)  # raises, naming s and the quantity
        samples[0.0] = (q[0], dq[0], ddq[0])
        samples[1.0] = (q[-1], dq[-1], ddq[-1])
        samples["knots"] = (s_arr, dq, ddq)
        if status == 0:  # finite ṡ_max at the knots and no knot to add (the common case)
            s_list, v_list, evals = s_arr, v_arr, s_arr.size
        else:
            s_list, v_list, evals = _tangent_peak_knots(path, qd_max, s_arr, q, dq, ddq, samples)
    return _klc_refined(path, qd_max, s_list, v_list, evals, samples), samples


def _klc_refined(path, qd_max, s_list, v_list, evals, samples):
    """The KLC through the knots s_list (ṡ_max v_list), halving a knot interval wherever the spline dips
    (KLCDipError), at most _MAX_DIP_REFINEMENTS times; ``evals`` tangent evaluations so far."""
    v_arr = np.ascontiguousarray(v_list, dtype=float)
    s_arr = np.ascontiguousarray(s_list, dtype=float)
    for _ in range(_MAX_DIP_REFINEMENTS + 1):
        if not np.isfinite(v_arr).all():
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
            ks, kd, kdd = samples["knots"]
            j = int(np.searchsorted(ks, mid))
            samples["knots"] = (np.insert(ks, j, mid), np.insert(kd, j, dq, axis=0),
                                np.insert(kdd, j, np.asarray(ddq_m, dtype=float), axis=0))
    raise last


def _tangent_peak_knots(path, qd_max, s_arr, q, dq, ddq, samples):
    """Evenly spaced knots plus a knot wherever ṡ_max dips between two knots (issue 4).

    ṡ_max(s) = min_i q̇_max,i/|f'_i(s)| (5.7) dips where some |f'_i| peaks. The knot data already hold
    f'(s_k) and f''(s_k), so on each interval the cubic Hermite H_i(s) of f'_i (matching f'_i and its
    derivative f''_i at both knots) predicts f'_i between the knots at no cost. Where the predicted limit
    min_i q̇_max,i/|H_i(s)| (on ``_PEAK_GRID`` points per interval) falls below the lower of the interval's
    two knot values by more than ``_core.DIP_TOL`` — a dip no spline through the knots can show — one knot is
    inserted at the predicted minimum (one more tangent evaluation, counted) and the check repeats, at most
    ``_MAX_PEAK_KNOTS`` times. For joint lines (f' constant) and quadratic Béziers (f' linear) H_i = f'_i,
    each q̇_max,i/|f'_i| is smallest at an end of the interval, so the rule never adds a knot there. Where no dip
    is predicted, the chord check (``_core.knot_pass``: ∫H_i against the knots' Δq_i) halves the interval of a
    peak the Hermite misses, in the same loop.
    Returns (knots, ṡ_max at them, tangent evaluations)."""
    # no copies: the arrays are only replaced (np.insert), never written
    s_arr, q, dq, ddq = (np.ascontiguousarray(a, dtype=float) for a in (s_arr, q, dq, ddq))
    qd = np.ascontiguousarray(qd_max, dtype=float)
    v_arr = np.asarray(velocity_limit(dq, qd_max), dtype=float)
    evals = s_arr.size
    for _ in range(_MAX_PEAK_KNOTS):
        # compiled (same arithmetic): ṡ_max at the knots and the deepest predicted dip
        _, _, k, s_new = _core.knot_pass(s_arr, q, dq, ddq, qd, _PEAK_BASIS, _PEAK_TAU)
        if k < 0:
            break  # no knot to insert, or a zero tangent (status 3: reported by build_klc)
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
    samples["knots"] = (s_arr, dq, ddq)
    return s_arr, v_arr, evals


# the cubic Hermite basis h00, h10, h01, h11 at the interior fractions j/_PEAK_GRID (kernel inputs, never written)
_PEAK_TAU = np.arange(1, _PEAK_GRID) / _PEAK_GRID
_PEAK_BASIS = np.array([2 * _PEAK_TAU**3 - 3 * _PEAK_TAU**2 + 1, _PEAK_TAU**3 - 2 * _PEAK_TAU**2 + _PEAK_TAU,
                        -2 * _PEAK_TAU**3 + 3 * _PEAK_TAU**2, _PEAK_TAU**3 - _PEAK_TAU**2])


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
    kd, kdd = [cur[1]], [cur[2]]  # f', f'' at the knots s_list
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
        kd.append(trial[1])
        kdd.append(trial[2])
    samples[1.0] = cur
    samples["knots"] = (np.array(s_list), np.array(kd), np.array(kdd))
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
