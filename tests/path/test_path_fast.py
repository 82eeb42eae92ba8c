"""The fast paths of path evaluation and IK give what the general code gives.

Scalar OPW IK in plain floats vs the vectorized solver; the plain-float ik (branches, limit fitting,
nearest) vs the array pipeline it replaced (kept here as the reference); the one-pose residual vs
pose_error; the float pose check vs the array one; the one-pass Pinocchio kinematics vs Robot.fk /
jacobian / jacobian_dot; the precomputed slerp vs rotation_exp; and evaluate's scalar, loop and
vectorized paths against each other. Seeded.
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

import pitom.robot.ik as IK
from pitom.errors import PathError
from pitom.path import CartesianLine
from pitom.path.cartesian import _LOOP_MAX, _kinematics
from pitom.path.curves import Slerp

from robot_variants_support import random_poses


@pytest.mark.parametrize("name", ["puma560", "heavy6"])
def test_scalar_opw_solve_equals_the_vectorized_solver(robots, name):
    robot = robots[name]
    solver = IK.solver_for(robot)
    rng = np.random.default_rng(41)
    q, X = random_poses(robot, rng, 64)
    X[-4:, :3, 3] *= 4.0  # out of reach: why codes
    X[-2:, :2, 3] = 0.0  # wrist centre near axis 1
    q_ref = q + rng.normal(0, 0.3, q.shape)
    for ref in (None, q_ref):
        batch, vb, wb = solver.solve(X, ref)
        for i in range(X.shape[0]):
            one, v1, w1 = solver.solve(X[i : i + 1], None if ref is None else ref[i : i + 1])
            assert np.array_equal(v1[0], vb[i]) and np.array_equal(w1[0], wb[i])
            assert np.all(np.isnan(one[0]) == np.isnan(batch[i]))
            ok = v1[0]
            d = np.abs(IK._wrap(one[0][ok] - batch[i][ok]))
            # θ4, θ6 alone are ill-conditioned near sin θ5 = 0 (only θ4 ± θ6 is), rounding grows as 1/|sin θ5|
            s5 = np.abs(np.sin(solver.theta_of(one[0][ok])[:, 4]))
            tol = np.where(np.isin(np.arange(6), [3, 5]), 1e-12 + 1e-15 / np.maximum(s5, 1e-300)[:, None], 1e-12)
            assert np.all(d <= tol)
            if ok.any():
                assert np.abs(robot.fk(one[0][ok]) - robot.fk(batch[i][ok])).max() <= 1e-12
            for b in range(8):
                qb, vb1, wb1 = solver.solve_branch(X[i : i + 1], b, None if ref is None else ref[i : i + 1])
                assert vb1[0] == v1[0, b] and wb1[0] == w1[0, b]
                assert np.array_equal(np.isnan(qb[0]), np.isnan(one[0, b]))
                assert np.nanmax(np.abs(qb[0] - one[0, b]), initial=0.0) == 0.0
        for b in (0, 3, 6):
            qb, vbr, wbr = solver.solve_branch(X, b, ref)
            assert np.array_equal(vbr, vb[:, b]) and np.array_equal(wbr, wb[:, b])
            assert np.nanmax(np.abs(qb - batch[:, b]), initial=0.0) == 0.0


def _fit_limits_loop(robot, q, q_ref=None):
    """The per-joint loop _fit_limits was before it was vectorized (the reference)."""
    lo, hi = robot.limits.q_min, robot.limits.q_max
    ref = np.zeros_like(q) if q_ref is None else q_ref
    cand = q + IK.TWO_PI * np.round((ref - q) / IK.TWO_PI)
    out = cand.copy()
    ok = np.ones(q.shape[:-1], dtype=bool)
    bad = np.full(q.shape[:-1], -1)
    for j in range(q.shape[-1]):
        best = np.full(q.shape[:-1], np.nan)
        best_d = np.full(q.shape[:-1], np.inf)
        for dk in (-2, -1, 0, 1, 2):
            c = cand[..., j] + IK.TWO_PI * dk
            inside = (c >= lo[j] - 1e-12) & (c <= hi[j] + 1e-12)
            d = np.abs(c - ref[..., j])
            take = inside & (d < best_d)
            best = np.where(take, c, best)
            best_d = np.where(take, d, best_d)
        miss = ~np.isfinite(best)
        bad = np.where(miss & (bad < 0), j, bad)
        ok &= ~miss
        out[..., j] = np.where(miss, cand[..., j], best)
    return out, ok, bad


@pytest.mark.parametrize("name", ["puma560", "heavy6", "planar2"])
def test_fit_limits_equals_the_loop_it_replaced(robots, name):
    robot = robots[name]
    rng = np.random.default_rng(42)
    q = rng.uniform(-9.0, 9.0, (300, robot.dof))
    ref = rng.uniform(-4.0, 4.0, q.shape)
    ref[:20] = q[:20] + np.pi  # exact half-turn ties
    for r in (None, ref):
        got, want = IK._fit_limits(robot, q, r), _fit_limits_loop(robot, q, r)
        for a, b in zip(got, want):
            assert np.array_equal(a, b)
        for i in range(0, 300, 37):  # 1-D input (the DLS ik)
            for a, b in zip(IK._fit_limits(robot, q[i], None if r is None else r[i]),
                            _fit_limits_loop(robot, q[i], None if r is None else r[i])):
                assert np.array_equal(a, b)


@pytest.mark.parametrize("name", ["puma560", "heavy6"])
def test_plain_float_ik_equals_the_array_pipeline(robots, name):
    """ik (OPW, within limits) against solve → _fit_limits → nearest by np.linalg.norm, as it was."""
    robot = robots[name]
    solver = IK.solver_for(robot)
    rng = np.random.default_rng(43)
    q, X = random_poses(robot, rng, 80)
    lo, hi = robot.limits.q_min, robot.limits.q_max
    q = np.clip(q, lo, hi)
    X = robot.fk(q)
    near = q + rng.normal(0, 0.5, q.shape)
    n_raised = 0
    for i in range(q.shape[0]):
        sol, valid, _ = solver.solve(X[i][None], near[i][None])
        qs = sol[0][valid[0]]
        qs, ok, bad = _fit_limits_loop(robot, qs, np.broadcast_to(near[i], qs.shape))
        if not np.any(ok):
            n_raised += 1
            with pytest.raises(PathError, match=f"joint {int(bad[0]) + 1} outside its range"):
                IK.ik(robot, X[i], near[i])
            continue
        qs = qs[ok]
        want = qs[int(np.argmin(np.linalg.norm(qs - near[i], axis=1)))]
        assert np.array_equal(IK.ik(robot, X[i], near[i]), want)
    assert n_raised < q.shape[0] // 2


def test_pose_residual_equals_pose_error(robots):
    rng = np.random.default_rng(44)
    robot = robots["puma560"]
    X = robot.fk(rng.uniform(-np.pi, np.pi, (40, 6)))
    for k, angle in enumerate([0.0, 1e-14, 1e-9, 1e-7, 1e-3, 0.5, 2.0, np.pi - 1e-9, np.pi] * 4):
        axis = rng.normal(size=3)
        Y = X[k].copy()
        Y[:3, :3] = IK.rotation_exp(angle * axis / np.linalg.norm(axis)) @ X[k][:3, :3]
        Y[:3, 3] += rng.normal(0, 1e-3 if k % 2 else 0.0, 3)
        for rows in ((0, 1, 2, 3, 4, 5), (0, 1), (3, 4, 5)):
            want = np.abs(IK.pose_error(Y, X[k])[list(rows)]).max()
            assert abs(IK._pose_residual(Y, X[k], rows) - want) <= 1e-15 * max(1.0, want)


def test_float_pose_check_matches_the_array_check():
    rng = np.random.default_rng(45)
    good = np.eye(4)
    good[:3, :3] = IK.rotation_exp(rng.normal(size=3))
    good[:3, 3] = rng.normal(size=3)
    assert IK._pose_ok(good) and IK._check_pose(good) is not None
    bad = []
    for i, j, v in ((0, 0, 1e-8), (3, 2, 1e-11), (3, 3, 1.0 + 1e-11), (1, 2, np.nan), (2, 3, np.inf)):
        X = good.copy()
        X[i, j] += v
        bad.append(X)
    refl = good.copy()
    refl[:3, 0] *= -1.0  # det −1
    bad.append(refl)
    for X in bad:
        assert not IK._pose_ok(X)
        with pytest.raises(PathError):
            IK._check_pose(X)
    near = good.copy()
    near[3, 2] = 5e-13  # inside the 1e-12 of the last row
    assert IK._pose_ok(near)


@pytest.mark.parametrize("name", ["planar2", "puma560", "heavy6"])
def test_one_pass_kinematics_equals_the_robot(robots, name):
    robot = robots[name]
    kin = _kinematics(robot)
    assert kin.fid is not None
    rng = np.random.default_rng(46)
    for _ in range(20):
        q, dq = rng.uniform(-np.pi, np.pi, robot.dof), rng.uniform(-2, 2, robot.dof)
        X, J = kin.pose_jacobian(q)
        assert np.abs(X - robot.fk(q)).max() <= 1e-14
        assert np.abs(J - robot.jacobian(q)).max() <= 1e-13
        assert np.abs(kin.jacobian_dot(q, dq) - robot.jacobian_dot(q, dq)).max() <= 1e-13


def test_precomputed_slerp_equals_rotation_exp():
    rng = np.random.default_rng(47)
    for angle in (0.0, 1e-12, 1e-6, 0.4, 3.0):
        R0 = IK.rotation_exp(rng.normal(size=3))
        axis = rng.normal(size=3)
        R1 = IK.rotation_exp(angle * axis / np.linalg.norm(axis)) @ R0
        sl = Slerp(R0, R1)
        s = rng.uniform(0, 1, 30)
        want = IK.rotation_exp(s[:, None] * sl.r) @ R0
        R, w, dw = sl.eval(s)
        assert np.abs(R - want).max() <= 4e-16 * 4
        for k in range(5):
            R1k, w1, dw1 = sl.eval1(float(s[k]))
            assert np.abs(R1k - R[k]).max() <= 4e-16 * 2
            assert np.array_equal(w1, w[k]) and np.array_equal(dw1, dw[k])


@pytest.mark.parametrize("name,kind,method", [("puma560", "line", "auto"), ("heavy6", "arc", "auto"),
                                              ("puma560", "bezier2", "auto"), ("planar2", "line", "auto"),
                                              ("heavy6", "line", "dls")])
def test_scalar_loop_and_vectorized_evaluate_agree(robots, gen, name, kind, method):
    """The scalar path, the loop (≤ _LOOP_MAX points) and the vectorized path (more) of evaluate."""
    robot = robots[name]
    rng = np.random.default_rng(48)
    seg = gen.random_segment(kind, robot, rng)
    if method == "dls":
        seg = CartesianLine(robot, seg.pose(0.0), seg.pose(1.0), seg.q_start, method=IK.IKMethod.DLS)
    s = np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 38)])
    ref = copy.copy(seg)
    ref._prm = None  # the Pinocchio implementation (where seg evaluates compiled, the reference)
    vec = ref.evaluate(s)
    assert s.size > _LOOP_MAX
    for k in range(0, s.size - 1, 3):
        one = seg.evaluate(float(s[k]))
        loop = seg.evaluate(s[k : k + 2])
        for a, b, c in zip(one, loop, vec):
            assert a.shape == (robot.dof,) and b.shape == (2, robot.dof)
            assert np.array_equal(a, b[0])  # scalar and loop: the same code
            scale = max(1.0, np.abs(c[k]).max())
            assert np.abs(a - c[k]).max() <= 1e-10 * scale
    # every accepted scalar type gives the same numbers; bad ones raise
    for x in (np.float64(0.25), np.float32(0.25), np.array(0.25), 0.25):
        assert np.array_equal(seg.evaluate(x)[0], seg.evaluate(0.25)[0])
    assert np.array_equal(seg.evaluate(1)[1], seg.evaluate(1.0)[1])
    for x in (True, np.nan, -1e-12, 1.0 + 1e-12, "0.5", np.inf):
        with pytest.raises(PathError):
            seg.evaluate(x)


def test_one_float_curve_evaluations_equal_the_array_ones():
    from pitom.path.curves import ArcCurve, BezierCurve, LineCurve
    from pitom.path.joint import bezier_eval

    rng = np.random.default_rng(49)
    u, v = np.linalg.qr(rng.normal(size=(3, 3)))[0][:, :2].T
    curves = [LineCurve(rng.normal(size=3), rng.normal(size=3)),
              ArcCurve(rng.normal(size=3), u, v, 0.7, 2.5, phi0=0.3),
              ArcCurve(np.zeros(3), u, v, 1e7, 1e-8, start=1e7 * u)]  # huge radius, tiny angle
    for curve in curves:
        s = rng.uniform(0, 1, 20)
        P = curve.eval(s)
        for k in range(s.size):
            for a, b in zip(curve.eval1(float(s[k])), P):
                assert np.abs(a - b[k]).max() <= 1e-15 * max(1.0, np.abs(b[k]).max())
    bz = BezierCurve(rng.normal(size=(4, 3)))
    x = rng.uniform(0, 1, 50)
    assert np.array_equal(bz._speed(x), np.linalg.norm(bezier_eval(bz.ctrl, x)[1], axis=1))
    # Bézier: the arc-length Newton iteration in floats converges to the same u (quadratic, cubic, quartic)
    for k in (3, 4, 5):
        bz = BezierCurve(rng.normal(size=(k, 3)))
        s = np.concatenate([[0.0, 1.0, 1e-12, 1.0 - 1e-12], rng.uniform(0, 1, 30)])
        P = bz.eval(s)
        for i in range(s.size):
            for a, b in zip(bz.eval1(float(s[i])), P):
                assert np.abs(a - b[i]).max() <= 1e-13 * max(1.0, np.abs(b[i]).max())


def test_kinematics_cache_does_not_keep_robots_alive(robots):
    import gc
    import weakref

    robot = robots["puma560"].copy()
    kin = _kinematics(robot)
    assert kin is _kinematics(robot) and kin is not _kinematics(robots["puma560"])
    ref = weakref.ref(robot)
    del robot, kin
    gc.collect()
    assert ref() is None


def test_planar_one_branch_solve_equals_the_vectorized_solver(robots):
    robot = robots["planar2"]
    solver = IK.solver_for(robot)
    rng = np.random.default_rng(50)
    q = rng.uniform(-np.pi, np.pi, (60, 2))
    X = robot.fk(q)
    X[-5:, :3, 3] *= 3.0  # out of reach
    X[-8:-5, 2, 3] += 1e-6 * rng.choice([-1, 1], 3)  # off the plane
    ref = q + rng.normal(0, 4.0, q.shape)
    sol, valid, why = solver.solve(X, ref)
    for i in range(X.shape[0]):
        for b in (0, 1):
            qb, w = solver.solve_one_branch(X[i], b, ref[i])
            assert w == why[i, b]
            if valid[i, b]:
                want = sol[i, b] + IK.TWO_PI * np.round((ref[i] - sol[i, b]) / IK.TWO_PI)
                assert np.abs(qb - want).max() <= 1e-15 * 8
            else:
                assert qb is None


def test_a_singular_jacobian_raises_a_path_error_naming_s(robots, gen):
    """Both evaluation paths of the Pinocchio implementation turn a singular J into PathError
    (construction keeps segments away from singularities, so J is made singular here by a kinematics
    stand-in that zeroes joint 6's column; the compiled path is switched off to reach that code, its own
    singular case is in test_path_compiled.py)."""
    seg = gen.random_segment("line", robots["puma560"], np.random.default_rng(51))
    seg._prm = None
    real = seg._kin

    class Singular:
        def pose_jacobian(self, q):
            X, J = real.pose_jacobian(q)
            J = J.copy()
            J[:, 5] = 0.0
            return X, J

        def jacobian_dot(self, q, dq):
            return real.jacobian_dot(q, dq)

    seg._kin = Singular()
    with pytest.raises(PathError, match=r"at s = 0\.3.*singular"):
        seg.evaluate(0.3)
    with pytest.raises(PathError, match="singular"):
        seg.evaluate(np.linspace(0.0, 1.0, 20))
