"""KLC (5.2.1.1): the spline equals scipy's not-a-knot CubicSpline; knots; exact minimum."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from pitom.errors import PathError, PlanningError
from pitom.path import JointBezier, JointLine
from pitom.planning import CurvatureKnots
from pitom.planning.dynamics import velocity_limit
from pitom.planning.klc import KinematicLimitCurve, build_klc


@pytest.mark.parametrize("n", [2, 3, 4, 5, 7, 12])
def test_spline_equals_scipy(n):
    rng = np.random.default_rng(n)
    for _ in range(10):
        x = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0.05, 0.95, n - 2)]))
        if np.min(np.diff(x)) < 0.05:
            continue
        y = rng.uniform(2.0, 2.5, n)  # mild data: the spline stays > 0 (a dip <= 0 raises, tested below)
        ref = CubicSpline(x, y)  # not-a-knot is scipy's default
        klc = KinematicLimitCurve(x, y, n)
        np.testing.assert_allclose(klc.coef, ref.c, rtol=1e-10, atol=1e-10 * np.abs(ref.c).max())
        xs = np.linspace(0, 1, 301)
        np.testing.assert_allclose(klc(xs), ref(xs), rtol=1e-11)
        np.testing.assert_allclose([klc(float(v)) for v in xs[::17]], ref(xs[::17]), rtol=1e-11)
        np.testing.assert_allclose(klc.derivative(xs), ref(xs, 1), rtol=1e-9, atol=1e-9)


def test_min_on_is_exact():
    rng = np.random.default_rng(2)
    for _ in range(20):
        x = np.linspace(0, 1, 6)
        y = rng.uniform(1.0, 3.0, 6)
        try:
            klc = KinematicLimitCurve(x, y, 6)
        except PlanningError:
            continue
        a, b = sorted(rng.uniform(0, 1, 2))
        dense = klc(np.linspace(a, b, 200001))
        v, s = klc.min_on(a, b)
        assert v <= dense.min() + 1e-12
        assert v >= dense.min() - 1e-9
        assert a <= s <= b and abs(klc(s) - v) < 1e-15


def test_even_knots_on_a_line_are_exact(planar2):
    path = JointLine([0.0, 0.5], [1.0, -0.7])
    klc, samples = build_klc(path, planar2.limits.qd_max, 5)
    np.testing.assert_allclose(klc.knots, np.linspace(0, 1, 5))
    expect = velocity_limit(np.array([1.0, -1.2]), planar2.limits.qd_max)
    np.testing.assert_allclose(klc(np.linspace(0, 1, 11)), expect, rtol=1e-14)
    assert klc.path_evaluations == 5
    assert set(samples) == {0.0, 1.0, "knots"}
    np.testing.assert_array_equal(samples["knots"][0], klc.knots)  # f', f'' at the knots kept for the speed bound


def test_curvature_knots(planar2):
    line = JointLine([0.0, 0.5], [1.0, -0.7])
    klc_l, _ = build_klc(line, planar2.limits.qd_max, CurvatureKnots(ds0=0.25, tol=0.02))
    np.testing.assert_allclose(klc_l.knots, [0, 0.25, 0.5, 0.75, 1.0])  # f'' = 0: never refined
    assert klc_l.path_evaluations == 5
    curve = JointBezier([[0.0, 0.5], [2.0, 2.0], [1.0, -0.7]])
    klc_c, _ = build_klc(curve, planar2.limits.qd_max, CurvatureKnots(ds0=0.25, tol=0.02))
    assert klc_c.knots.size > 5  # curvature forces smaller steps
    assert klc_c.path_evaluations >= klc_c.knots.size
    # the KLC must interpolate (5.7) at every knot
    _, dq, _ = curve.evaluate(klc_c.knots)
    np.testing.assert_allclose(klc_c.values, velocity_limit(dq, planar2.limits.qd_max), rtol=1e-14)
    # finer knots approximate (5.7) better than the default five
    s = np.linspace(0, 1, 2001)
    true = velocity_limit(curve.evaluate(s)[1], planar2.limits.qd_max)
    klc5, _ = build_klc(curve, planar2.limits.qd_max, 5)
    assert np.max(np.abs(klc_c(s) - true) / true) < np.max(np.abs(klc5(s) - true) / true)


def test_bad_knots_and_paths(planar2):
    line = JointLine([0.0, 0.5], [1.0, -0.7])
    for bad in (1, 0, True, "five", 2.5):
        with pytest.raises(PlanningError):
            build_klc(line, planar2.limits.qd_max, bad)
    for kw in (dict(ds0=0.0), dict(ds0=1.5), dict(tol=0.0), dict(tol=np.nan), dict(max_halvings=-1)):
        with pytest.raises(PlanningError):
            CurvatureKnots(**kw)

    class Still:
        dof = 2

        def evaluate(self, s):
            s = np.asarray(s, dtype=float)
            z = np.zeros((s.size, 2)) if s.ndim else np.zeros(2)
            return z, z, z

    with pytest.raises(PathError, match="zero"):
        build_klc(Still(), planar2.limits.qd_max, 5)
    with pytest.raises(PlanningError, match="dips"):
        KinematicLimitCurve([0, 0.25, 0.5, 0.75, 1.0], [1.0, 0.05, 1.0, 0.05, 1.0], 5)


def test_dipping_spline_is_refined():
    """ṡ_max = 1, 0.05, 1, 0.05, 1 at the five knots: the not-a-knot spline dips below 0, so the interval
    of the dip is halved (one more tangent evaluation each time, counted) until it stays positive."""

    class Spiky:
        dof = 1

        def evaluate(self, s):
            s = np.asarray(s, dtype=float)
            v = 0.05 + 0.95 * np.abs(np.cos(2 * np.pi * s))
            dq = (1.0 / v)[..., None] if s.ndim else np.array([1.0 / v])
            z = np.zeros_like(dq)
            return z, dq, z

    with pytest.raises(PlanningError, match="dips"):
        KinematicLimitCurve(np.linspace(0, 1, 5), [1.0, 0.05, 1.0, 0.05, 1.0], 5)
    klc, _ = build_klc(Spiky(), np.array([1.0]), 5)
    assert klc.knots.size > 5 and klc.path_evaluations == klc.knots.size
    assert np.min(klc(np.linspace(0, 1, 4001))) > 0
