"""Points and poses far outside any workspace (fuzz finding, issue 13 notes): a typed PathError naming the input,
never a numpy RuntimeWarning (overflow, inf/inf); an orthogonality measure that overflows (inf, or NaN from
inf − inf, depending on the BLAS) is a refusal."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import pitom
from pitom.errors import PathError
from pitom.path import CartesianArc
from pitom.robot.ik import _check_pose


@pytest.fixture(scope="module")
def puma():
    r = pitom.load_robot("puma560")
    q = r.configuration("home")
    return r, q, r.fk(q), r.fk(q + 0.1)


@pytest.mark.parametrize("via", [[1e200, 0.0, 0.0], [1e160, 1e160, 0.0], [1e300, -1e300, 1e300]])
def test_arc_through_a_far_via_point_is_a_path_error_without_warnings(puma, via):
    r, q, X0, X1 = puma
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(PathError, match="CartesianArc"):
            CartesianArc(r, X0, via, X1, q)


def test_arc_in_the_workspace_still_builds(puma):
    r, q, X0, X1 = puma
    via = 0.5 * (X0[:3, 3] + X1[:3, 3]) + np.array([0.0, 0.0, 0.02])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        arc = CartesianArc(r, X0, via, X1, q)
    p = arc.evaluate(1.0)[0]
    assert np.allclose(r.fk(p)[:3, 3], X1[:3, 3], atol=1e-9)


def _huge_rotation():
    X = np.eye(4)
    # RᵀR overflows: inf on the diagonal, inf − inf off it
    X[:3, :3] = [[1e300, 1e300, 0.0], [-1e300, 1e300, 0.0], [0.0, 0.0, 1.0]]
    return X


@pytest.mark.parametrize("batched", [False, True])
def test_pose_with_overflowing_rotation_is_refused(batched):
    X = _huge_rotation()
    X = np.stack([np.eye(4), X]) if batched else X
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(PathError, match="not a proper rotation"):
            _check_pose(X, "X")


@pytest.mark.parametrize("far", [1e155, 1e200, 1e300])
def test_line_to_a_far_target_is_a_path_error_without_warnings(puma, far):
    from pitom.path import CartesianLine
    r, q, X0, _ = puma
    X1 = X0.copy()
    X1[0, 3] = far
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(PathError):
            CartesianLine(r, X0, X1, q)
