"""Task lat10: the joint trig of q computed once per path point. The path point's chain
(``pitom.robot._kernels.chain_placements``) leaves cos q_i, sin q_i for the dynamics (5.4) at the same q
(``path_dynamics_into`` / ``path_dynamics_many`` with ``cs``), which takes them instead of computing them again.

The contract is bit for bit: cos and sin of the same double are the same doubles, so the dynamics with the shared trig
must equal the dynamics that computes its own exactly (in the same process: both are this machine's libm), and the
path's f, f', f'' must be those of the kernels without the trig output. A trig of another q (a wrong offset or stride,
the q before its 2π shift, one ulp off) changes the dynamics' floats, which these tests check (the last test shows the
comparison sees a one-ulp fault). Seeded."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pitom.path import _compiled
from pitom.robot import _kernels as K

pytestmark = pytest.mark.portable  # (exact comparisons of two compiled forms and libm's trig: rerun for a generic CPU)


def _dyn_args(robot):
    parent, geom = K.model_arrays(robot.model)
    return parent, geom, K.drive_rows(robot.drive)


def _trig(Q):
    """(2 N n,): cos q_i then sin q_i of each row of Q (Python's libm; a tolerance check only)."""
    return np.concatenate([[math.cos(x) for x in q] + [math.sin(x) for x in q] for q in Q])


@pytest.mark.parametrize("kind", ["line", "arc", "bezier3"])
def test_points_trig_is_the_dynamics_own_exactly(robots, gen, kind):
    robot = robots["puma560"]
    dp, dg, drv = _dyn_args(robot)
    rng = np.random.default_rng(110)
    for _ in range(3):
        seg = gen.random_segment(kind, robot, rng)
        parent, geom, prm, grid_s, grid_q = seg.compiled_args()
        s = np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 17)])
        code, k, detail, out = _compiled.cartesian_points(s, parent, geom, prm, _compiled.NO_GEO, grid_s, grid_q)
        code2, k2, detail2, out2, cs = _compiled.cartesian_points_cs(s, parent, geom, prm, _compiled.NO_GEO, grid_s,
                                                                     grid_q)
        assert (code, k, detail) == (code2, k2, detail2) == (0, -1, 0.0)
        assert np.array_equal(out, out2) and cs.shape == (2 * robot.dof * s.size,)
        # the trig of each point's own q (its final 2π representation), to rounding
        assert np.abs(cs - _trig(out[0])).max() <= 4e-16
        code_a, own = K.path_dynamics_many(dp, dg, drv, out[0], out[1], out[2])
        code_b, shared = K.path_dynamics_many(dp, dg, drv, out[0], out[1], out[2], cs)
        assert code_a == code_b == 0 and np.array_equal(own, shared)
        # and point by point through the allocation-free form at offset 2nk, on a scratch full of NaN
        work = np.full(K.dyn_work_size(robot.dof), np.nan)
        one = np.full((5, robot.dof), np.nan)
        for j in range(s.size):
            assert K.path_dynamics_into(dp, dg, drv, out[0, j], out[1, j], out[2, j], work, one, cs,
                                        2 * robot.dof * j) == 0
            assert np.array_equal(one, own[:, j, :])


def test_one_point_leaves_its_trig_in_the_scratch(robots, gen):
    """``cartesian_point`` (the driver's) leaves the trig of its q in work[62 + 30n : 62 + 32n]; the dynamics at that
    offset equals the dynamics' own, point after point on the same scratch."""
    robot = robots["puma560"]
    n = robot.dof
    dp, dg, drv = _dyn_args(robot)
    seg = gen.random_segment("arc", robot, np.random.default_rng(111))
    parent, geom, prm, grid_s, grid_q = seg.compiled_args()
    work, piv = np.full(_compiled.cart_work_size(n), np.nan), np.zeros(6, dtype=np.int64)
    dw = np.full(K.dyn_work_size(n), np.nan)
    q, dq, ddq = np.empty(n), np.empty(n), np.empty(n)
    a, b = np.empty((5, n)), np.empty((5, n))
    for s in np.linspace(0.0, 1.0, 9):
        code, _ = _compiled.cartesian_point(float(s), 0, parent, geom, prm, _compiled.NO_GEO, grid_s, grid_q, work, piv,
                                            q, dq, ddq)
        assert code == 0
        assert np.abs(work[62 + 30 * n:] - _trig(q[None])).max() <= 4e-16
        assert K.path_dynamics_into(dp, dg, drv, q, dq, ddq, dw, a) == 0
        assert K.path_dynamics_into(dp, dg, drv, q, dq, ddq, dw, b, work, 62 + 30 * n) == 0
        assert np.array_equal(a, b)


def test_chain_placements_trig_output_changes_nothing_else(robots):
    robot = robots["puma560"]
    n = robot.dof
    parent, geom = K.model_arrays(robot.model)
    rng = np.random.default_rng(112)
    for _ in range(10):
        q = rng.uniform(-4, 4, n)
        Ro, po, Ro2, po2 = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 3, 3)), np.empty((n, 3))
        cs = np.full(2 * n + 5, np.nan)
        K.chain_placements(parent, geom, q, Ro, po)
        K.chain_placements(parent, geom, q, Ro2, po2, cs, 5)
        assert np.array_equal(Ro, Ro2) and np.array_equal(po, po2)
        assert np.isnan(cs[:5]).all() and np.abs(cs[5:] - _trig(q[None])).max() <= 4e-16


def test_the_comparison_sees_a_trig_of_another_q(robots, gen):
    """The deliberate faults: the trig of q one ulp off, of the neighbouring point, of q + 2π (the representation
    before the shift) — each changes the dynamics' floats at some point, so the exact comparisons above can fail."""
    robot = robots["puma560"]
    n = robot.dof
    dp, dg, drv = _dyn_args(robot)
    seg = gen.random_segment("line", robot, np.random.default_rng(113))
    parent, geom, prm, grid_s, grid_q = seg.compiled_args()
    s = np.linspace(0.05, 0.95, 7)
    _c, _k, _d, out, cs = _compiled.cartesian_points_cs(s, parent, geom, prm, _compiled.NO_GEO, grid_s, grid_q)
    _c, own = K.path_dynamics_many(dp, dg, drv, out[0], out[1], out[2])
    faults = [_trig(np.nextafter(out[0], np.inf)), _trig(np.roll(out[0], 1, axis=0)), _trig(out[0] + 2 * np.pi)]
    for bad in faults:
        _c, got = K.path_dynamics_many(dp, dg, drv, out[0], out[1], out[2], bad)
        assert not np.array_equal(got, own)
