"""BezierCurve.tightest_bend on a bend narrower than its grids (review21): a cubic that folds back along a line has
κ ≈ 0 on both sides of the fold, so κ's values on the 401 / 201 / 201 points of u miss it, while its tangent turns by
≈ 180° within one grid interval. The fold is a velocity jump of the planned motion (q̇ = f′ṡ with f′ flipping sign
across an arc length of ~1e-18 L), which no sample of the dense guarantee sees; tightest_bend now bounds max κ from
below by the mean curvature θ / ΔL of each grid interval, and a CartesianBezier with such a fold is refused."""
from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.errors import PathError
from pitom.path import CartesianBezier
from pitom.path.curves import BEND_RATIO_MIN, BezierCurve

# found by a seeded search (B'(u) = a + b t + c t², |a| = 1.4e-9, between two points of the 401-grid): r_min / L =
# 2.8e-18 (brute force below), reported as 16.4 by the κ grid alone
FOLD = np.array([[0.39239911620695844, -6.463121695967601e-05, 0.0],
                 [-0.10738386136414275, 4.151562165956628e-05, 0.0],
                 [-0.023956121955906687, -2.6668150481541083e-05, 0.0],
                 [0.07508638197505618, 1.7131144881110075e-05, 0.0]])


def _brute_min_radius(c):
    u = np.linspace(0.0, 1.0, 200_001)
    i = int(np.argmax(c._curvature(u)))
    for _ in range(3):  # zoom in around the largest value
        u = np.linspace(u[max(i - 2, 0)], u[min(i + 2, u.size - 1)], 200_001)
        k = c._curvature(u)
        i = int(np.argmax(k))
    return 1.0 / k[i]


def test_a_fold_between_grid_points_is_found():
    c = BezierCurve(FOLD)
    assert _brute_min_radius(c) < 1e-12 * c.length  # the fold is real
    r, s = c.tightest_bend()
    assert r < BEND_RATIO_MIN * c.length
    # its tangent reverses there: the unit tangents just before and after s point opposite ways
    _, d, _ = c.eval(np.array([s - 1e-5, s + 1e-5]))
    assert d[0] @ d[1] / (np.linalg.norm(d[0]) * np.linalg.norm(d[1])) < -0.99


def test_the_mean_curvature_never_exceeds_the_largest():
    """θ / ΔL ≤ max κ on the interval: the bound does not make a resolved bend sharper than it is."""
    rng = np.random.default_rng(2112)
    for _ in range(20):
        c = BezierCurve(rng.normal(size=(rng.integers(3, 5), 3)))
        r = c.tightest_bend()[0]
        assert r == pytest.approx(_brute_min_radius(c), rel=1e-6)


def test_cartesian_bezier_with_a_fold_is_refused():
    r = pitom.load_robot("puma560")
    q0 = np.array(r.configurations["qn"]) + np.array([0.1, -0.3, 0.3, -0.1, 0.25, -0.2])
    X0 = r.fk(q0)
    ctrl = X0[:3, 3] + 0.3 * (FOLD - FOLD[0])
    X1 = X0.copy()
    X1[:3, 3] = ctrl[3]
    with pytest.raises(PathError, match="CartesianBezier: the curve bends to a radius of curvature"):
        CartesianBezier(r, X0, X1, ctrl[1:3], q0)
