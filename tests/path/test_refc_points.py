"""Task refc: ``pitom.path._compiled.cartesian_points`` evaluates every point on scratch made once per call (the views
of the point, the frame and OPW slices, f, f', f'' of the point copied into ``out`` by index): the one-point kernel's
numbers exactly, point by point, on success and on each failure code (out[0, index] the IK solution on code 2).
Seeded."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.path import _compiled

from test_path_compiled import _perturbed


def _one(kargs, s, dof):
    """cartesian_point at each s on a reused scratch full of NaN: (codes, details, q, f', f'')."""
    parent, geom, prm, grid_s, grid_q = kargs
    work, piv = np.full(_compiled.cart_work_size(dof), np.nan), np.zeros(6, dtype=np.int64)
    codes, details, out = [], [], np.full((3, s.size, dof), np.nan)
    for k in range(s.size):
        c, d = _compiled.cartesian_point(float(s[k]), k, parent, geom, prm, _compiled.NO_GEO, grid_s, grid_q, work, piv,
                                         out[0, k], out[1, k], out[2, k])
        codes.append(c)
        details.append(d)
    return codes, details, out


@pytest.mark.parametrize("kind", ["line", "arc", "bezier3"])
def test_points_equal_the_one_point_kernel_exactly(robots, gen, kind):
    robot = robots["puma560"]
    rng = np.random.default_rng(90)
    for _ in range(3):
        seg = gen.random_segment(kind, robot, rng)
        kargs = seg.compiled_args()
        assert kargs is not None
        parent, geom, prm, grid_s, grid_q = kargs
        s = np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 25)])
        code, k, detail, out = _compiled.cartesian_points(s, parent, geom, prm, _compiled.NO_GEO, grid_s, grid_q)
        codes, _, ref = _one(kargs, s, robot.dof)
        assert code == 0 and k == -1 and detail == 0.0 and set(codes) == {0}
        assert out.shape == (3, s.size, robot.dof) and np.array_equal(out, ref)


def test_points_failures_as_the_one_point_kernel(robots, gen):
    """Code 2 (a wrong wrist offset: the fk check misses; out[0, index] holds the IK solution, the points before it
    are the one-point kernel's), code 1 (a short upper arm: unreachable), code 4 (s outside [0, 1])."""
    robot = robots["puma560"]
    seg = gen.random_segment("line", robot, np.random.default_rng(91))
    grid_s, grid_q = seg.compiled_args()[3:]
    s = np.linspace(0.0, 1.0, 11)
    for index, factor, shift, want in ((16 + 6, 1.0, 1e-4, 2), (16 + 4, 0.2, 0.0, 1)):
        bad = _perturbed(seg, index, factor, shift)
        parent, geom, prm = bad._kargs
        kargs = (parent, geom, prm, grid_s, grid_q)
        codes, details, ref = _one(kargs, s, robot.dof)
        first = next(i for i, c in enumerate(codes) if c != 0)
        code, k, detail, out = _compiled.cartesian_points(s, parent, geom, prm, _compiled.NO_GEO, grid_s, grid_q)
        assert (code, k, detail) == (codes[first], first, details[first]) and code == want
        assert np.array_equal(out[:, :first], ref[:, :first])
        if code == 2:
            assert np.array_equal(out[0, first], ref[0, first])
    parent, geom, prm, grid_s, grid_q = seg.compiled_args()
    s4 = np.array([0.5, 0.25, 1.5])
    code, k, detail, out = _compiled.cartesian_points(s4, parent, geom, prm, _compiled.NO_GEO, grid_s, grid_q)
    codes, _, ref = _one(seg.compiled_args(), s4, robot.dof)
    assert (code, k, detail) == (4, 2, 1.5) and codes == [0, 0, 4]
    assert np.array_equal(out[:, :2], ref[:, :2])
