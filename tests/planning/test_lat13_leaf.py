"""Task lat13: the leaf kernels compiled without NRT (``_nrt=False``: no reference counts of their array arguments and
views) allocate nothing and leave nothing allocated — a leaf that called a function returning a new array would leak
it (no decref without NRT), and these tests count NRT's allocations and frees (``memsys_enable_stats``) around whole
compiled calls of the planner and the path kernels to catch that. The plans themselves (the same floats) are the
recorded plans' and the bit-for-bit tools' business (tests/planning/test_tvp_regression.py, benchmarks/)."""

from __future__ import annotations

import numba as nb
import numpy as np
import pytest
from numba.core.runtime import _nrt_python, rtsys

import pitom
from pitom import plan_segment
from pitom.path import CartesianArc, CartesianLine
from pitom.path import _compiled as _pathc
from pitom.planning import _core, _driver, tvp
from pitom.robot import _kernels

LEAVES = [(_kernels, n) for n in ("chain_placements", "tcp_kinematics", "tcp_jacobian_dot_into", "pose_residual",
                                  "opw_frame", "opw_branch_frame", "path_dynamics_into", "_lu_factor_6", "_lu_solve_6",
                                  "_lu_factor_n", "_lu_solve_n")] + \
         [(_pathc, n) for n in ("_superposed_law", "_pivot_ratio", "_pose_rest", "cartesian_point", "_points_leaf")] + \
         [(_core, n) for n in ("_right", "_left", "_interval", "klc_at", "_hfun", "_gap", "_illinois")] + \
         [(_driver, n) for n in ("_row", "_event")]


@pytest.fixture
def nrt_stats():
    was = _nrt_python.memsys_stats_enabled()
    _nrt_python.memsys_enable_stats()
    yield
    if not was:
        _nrt_python.memsys_disable_stats()


def _balance(fn):
    """(allocations, meminfo allocations) made by fn() and not freed when it returns."""
    a = rtsys.get_allocation_stats()
    fn()
    b = rtsys.get_allocation_stats()
    return (b.alloc - a.alloc) - (b.free - a.free), (b.mi_alloc - a.mi_alloc) - (b.mi_free - a.mi_free)


def test_leaf_kernels_compiled_without_nrt():
    for mod, name in LEAVES:
        assert getattr(mod, name).targetoptions.get("_nrt") is False, (mod.__name__, name)
    # the pose law reaches the Bézier law's scratch arrays: NRT on explicitly (callees inherit a caller's _nrt)
    assert _pathc._pose_law.targetoptions.get("_nrt") is True


def test_a_leaking_leaf_is_seen(nrt_stats):
    """The control: a kernel without NRT that drops a new array from a callee leaks one meminfo a call, and the
    balance sees it (so the tests below can fail)."""

    @nb.njit(_nrt=True)
    def make(n):
        return np.empty(n)

    @nb.njit(_nrt=False)
    def leaf(n):
        make(n)
        return n

    @nb.njit
    def fine(n):
        make(n)
        return n

    leaf(3), fine(3)
    assert _balance(lambda: [leaf(3) for _ in range(5)]) == (5, 5)
    assert _balance(lambda: [fine(3) for _ in range(5)]) == (0, 0)


def _recorded_calls(r, paths):
    """plan_dense's argument tuples (arrays copied at entry) of the default plans of ``paths`` (tvp._plan_dense
    spied on, as benchmarks/bench_dense_probe.py records them)."""
    inner = tvp._plan_dense
    got = []

    def spy(*a):
        got.append(tuple(x.copy() if isinstance(x, np.ndarray) else x for x in a))
        return inner(*a)

    tvp._plan_dense = spy
    try:
        for path, sd0, sdf in paths:
            plan_segment(r, path, sd0, sdf)
    finally:
        tvp._plan_dense = inner
    return got


def test_plan_dense_frees_what_it_allocates(nrt_stats):
    """The driver and the first dense round in one compiled call (every leaf kernel above runs in it: the path
    points, the DTs, the KLC and switching-point searches) on puma560 lines and arcs, from rest and between speeds:
    every NRT allocation of the call is freed by its end."""
    r = pitom.load_robot("puma560")
    q = r.configuration("home")
    X0, X1 = r.fk(q), r.fk(q + 0.15)
    Xm = r.fk(q + np.array([0.1, 0.12, -0.08, 0.1, 0.1, 0.05]))
    line = CartesianLine(r, X0, X1, q)
    arc = CartesianArc(r, X0, Xm[:3, 3], X1, q)
    calls = _recorded_calls(r, [(line, 0.0, 0.0), (line, 3.0, 1.0), (arc, 0.0, 0.0), (arc, 2.0, 2.0)])
    assert len(calls) >= 4
    done = 0
    for a in calls:
        st = a[0].copy()
        code = _driver.plan_dense(st, *a[1:24], a[24].copy(), *a[25:])
        done += code == _driver.C_DONE
        assert _balance(lambda: _driver.plan_dense(a[0].copy(), *a[1:24], a[24].copy(), *a[25:])) == (0, 0)
    assert done >= 4  # the round ran inside the call


def test_path_kernels_from_python_free_what_they_allocate(nrt_stats):
    """cartesian_points(_cs) (NRT callers of the leaves) and cartesian_point, tcp_kinematics, path_dynamics_into
    (leaves called from Python: arrays unboxed without a meminfo) leave nothing allocated but what they return."""
    r = pitom.load_robot("puma560")
    q = r.configuration("home")
    seg = CartesianLine(r, r.fk(q), r.fk(q + 0.1), q)
    kp, kg, prm, gs, gq = seg.compiled_args()
    s = np.linspace(0.0, 1.0, 7)
    n = r.dof
    work = np.empty(_pathc.cart_work_size(n))
    piv = np.empty(6, np.int64)
    qv, dq, ddq = np.empty(n), np.empty(n), np.empty(n)
    _pathc.cartesian_points(s, kp, kg, prm, _pathc.NO_GEO, gs, gq)
    _pathc.cartesian_points_cs(s, kp, kg, prm, _pathc.NO_GEO, gs, gq)
    _pathc.cartesian_point(0.3, 0, kp, kg, prm, _pathc.NO_GEO, gs, gq, work, piv, qv, dq, ddq)
    # the returned arrays are Python's (boxed, one meminfo each, freed when dropped): dropped inside the lambda
    assert _balance(lambda: _pathc.cartesian_points(s, kp, kg, prm, _pathc.NO_GEO, gs, gq) and None) == (0, 0)
    assert _balance(lambda: _pathc.cartesian_points_cs(s, kp, kg, prm, _pathc.NO_GEO, gs, gq) and None) == (0, 0)
    assert _balance(lambda: _pathc.cartesian_point(0.3, 0, kp, kg, prm, _pathc.NO_GEO, gs, gq, work, piv, qv, dq,
                                                   ddq)) == (0, 0)
    code, out, cs = (lambda c: (c[0], c[3], c[4]))(_pathc.cartesian_points_cs(s, kp, kg, prm, _pathc.NO_GEO, gs, gq))
    assert code == 0
    dyn = r.kernels.dynamics
    assert dyn.compiled
    dp, dg, drv = dyn.arrays.parent, dyn.arrays.geom, dyn.arrays.drive
    dw = np.empty(_kernels.dyn_work_size(n))
    o5 = np.empty((5, n))
    _kernels.path_dynamics_into(dp, dg, drv, out[0, 0], out[1, 0], out[2, 0], dw, o5)
    assert _balance(lambda: _kernels.path_dynamics_into(dp, dg, drv, out[0, 0], out[1, 0], out[2, 0], dw, o5)) == (0, 0)
