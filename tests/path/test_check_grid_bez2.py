"""The construction check's nearest-branch test with the pruned branches (task bez2, pitom.path._compiled.check_grid):
the same code, index, detail, branch, grid solutions, margins and residuals as the test on all 8 OPW branches at every
point — kept here verbatim (``_ref_check``, main's kernel without its ``ends``) — on seeded lines, arcs and Béziers of
puma560, the passing ones and those refused (the workspace, the joint range, and paths through the wrist, elbow and
shoulder singularities whose continuation would flip branch); and ``_opw_arm`` gives the arm joints of
``opw_branch_frame`` bit for bit."""
from __future__ import annotations

import math

import numba as nb
import numpy as np
import pytest

import pitom
from pitom.path.curves import ArcCurve, BezierCurve, LineCurve, Slerp
from pitom.path import _compiled
from pitom.path._compiled import TWO_PI, _pose_law
from pitom.robot._kernels import opw_branch_frame, opw_frame, pose_residual, tcp_kinematics

import importlib

_cart = importlib.import_module("pitom.path.cartesian")


@nb.njit
def _ref_check(s, parent, geom, prm, geo, q0, start_tol, nearest, singular_tol, lo, hi):
    """check_grid before task bez2 (every branch at every point), without the evaluation of the ends."""
    N = s.shape[0]
    n = q0.shape[0]
    qs = np.empty((N, n))
    margins = np.empty((N, 3))
    resid = np.empty(N)
    X = np.empty((4, 4))
    Xq = np.empty((4, 4))
    xp = np.empty(6)
    xpp = np.empty(6)
    Ro = np.empty((n, 3, 3))
    po = np.empty((n, 3))
    J = np.empty((6, n))
    cand = np.empty((8, n))
    qb = np.empty(n)
    T = np.empty((3, 4))
    frame = prm[3:16]
    opw = prm[16:69]
    a1, c2, k, psi3 = opw[0], opw[4], opw[7], opw[8]
    reach = abs(c2) + k
    t2, t3, t5 = opw[10] * (q0[1] - opw[16]), opw[11] * (q0[2] - opw[17]), opw[13] * (q0[4] - opw[19])
    x1 = a1 + c2 * math.sin(t2) + k * math.sin(t2 + t3 + psi3)
    branch = 4 * (x1 < 0.0) + 2 * (math.sin(t3 + psi3) < 0.0) + (math.sin(t5) < 0.0)
    _pose_law(s[0], prm, geo, 0, X, xp, xpp)
    tcp_kinematics(parent, geom, frame, q0, Ro, po, Xq, J)
    err0 = pose_residual(X, Xq)
    if not err0 <= start_tol:
        return 1, 0, err0, branch, qs, margins, resid, 0
    prev = q0.copy()
    for i in range(N):
        _pose_law(s[i], prm, geo, i, X, xp, xpp)
        opw_frame(opw, X, T)
        t4_ref = opw[12] * (prev[3] - opw[18])
        w_ref = -1.0 if math.sin(opw[13] * (prev[4] - opw[19])) < 0 else 1.0
        best, d_best, d_own, why_max = -1, math.inf, math.inf, 0
        for b in range(8):
            if not nearest and b != branch:
                continue
            why = opw_branch_frame(opw, T, b, t4_ref, w_ref, qb)
            if why != 0:
                why_max = max(why_max, why)
                continue
            d = 0.0
            for j in range(n):
                qb[j] = qb[j] + TWO_PI * np.round((prev[j] - qb[j]) / TWO_PI)
                cand[b, j] = qb[j]
                d += (qb[j] - prev[j]) ** 2
            if d < d_best:
                best, d_best = b, d
            if b == branch:
                d_own = d
        if best < 0:
            return 2, i, float(why_max), branch, qs, margins, resid, 0
        if best != branch and not d_own <= d_best:
            return 3, i, float(best), branch, qs, margins, resid, 0
        for j in range(n):
            prev[j] = cand[branch, j]
            qs[i, j] = prev[j]
        t2, t3, t5 = opw[10] * (prev[1] - opw[16]), opw[11] * (prev[2] - opw[17]), opw[13] * (prev[4] - opw[19])
        x1 = a1 + c2 * math.sin(t2) + k * math.sin(t2 + t3 + psi3)
        margins[i, 0] = abs(x1) / reach
        margins[i, 1] = abs(math.sin(t3 + psi3))
        margins[i, 2] = abs(math.sin(t5))
        tcp_kinematics(parent, geom, frame, prev, Ro, po, Xq, J)
        resid[i] = pose_residual(X, Xq)
    fails = 0
    for i in range(N):
        for m in range(3):
            if not margins[i, m] >= singular_tol:
                fails |= 1
        if not resid[i] <= 1e-9:
            fails |= 2
        for j in range(n):
            if not (qs[i, j] >= lo[j] and qs[i, j] <= hi[j]):
                fails |= 4
    return 0, -1, 0.0, branch, qs, margins, resid, fails


@pytest.fixture(scope="module")
def robot():
    return pitom.load_robot("puma560")


def _kernel_args(robot, pos, X0, X1):
    """(parent, geom, prm) of the pose law (pos, slerp X0 → X1) on puma560, as a segment's, without its check."""
    ctx = _cart._context(robot, pitom.robot.ik.IKMethod.AUTO)
    parent, geom, frame = ctx.chain
    kind = _cart._POS_KINDS[type(pos)]
    prm = _compiled.segment_array(kind, _compiled.ORIENT_SLERP, 0, frame, ctx.opw, pos, Slerp(X0[:3, :3], X1[:3, :3]),
                                  ctx.template)
    return parent, geom, prm


def _laws(robot):
    """(position curve, X0, X1, q0) of seeded lines, arcs and Béziers, and of lines placed across the wrist (θ5 = 0),
    elbow and shoulder singularities (one joint of the end configuration turned by 1–3 rad)."""
    rng = np.random.default_rng(1224)
    qn = np.array(robot.configurations["qn"])
    out = []
    for k in range(40):
        q0 = qn + rng.uniform(-1.2, 1.2, 6)
        X0 = robot.fk(q0)
        d = rng.normal(size=3)
        d *= rng.uniform(0.05, 0.6) / np.linalg.norm(d)
        X1 = X0.copy()
        X1[:3, 3] += d
        p0, p1 = X0[:3, 3], X1[:3, 3]
        inner = p0 + np.outer([1 / 3, 2 / 3], d) + 0.08 * rng.normal(size=(2, 3))
        out.append((LineCurve(p0, p1), X0, X1, q0))
        out.append((BezierCurve(np.vstack([p0, inner, p1])), X0, X1, q0))
        n = np.cross(d, rng.normal(size=3))
        n /= np.linalg.norm(n)
        u = -np.cross(n, d) / np.linalg.norm(d)  # towards p0 from a centre beside the chord
        c = p0 - 0.2 * u
        out.append((ArcCurve(c, u, np.cross(n, u), 0.2, rng.uniform(0.5, 2.5), start=p0), X0, X0, q0))
    for joint in (4, 2, 1):  # wrist, elbow, shoulder
        for k in range(14):
            q_a = qn + rng.uniform(-0.6, 0.6, 6)
            q_b = q_a + rng.uniform(-0.3, 0.3, 6)
            if joint == 4:
                q_a[4], q_b[4] = rng.uniform(0.01, 0.2), -rng.uniform(0.01, 0.2)
            else:
                q_b[joint] = q_a[joint] + rng.choice([-1, 1]) * rng.uniform(1.0, 3.0)
            X0, X1 = robot.fk(q_a), robot.fk(q_b)
            out.append((LineCurve(X0[:3, 3], X1[:3, 3]), X0, X1, q_a))
    return out


GRIDS = (np.linspace(0.0, 1.0, 201), np.linspace(0.0, 1.0, 9), np.linspace(0.0, 1.0, 41))


@pytest.mark.portable
def test_check_grid_is_the_all_branch_test(robot):
    lo, hi = _cart._range_bounds(robot)
    codes = {}
    for pos, X0, X1, q0 in _laws(robot):
        parent, geom, prm = _kernel_args(robot, pos, X0, X1)
        for grid in GRIDS:
            for nearest in (True, False):
                got = _compiled.check_grid(grid, parent, geom, prm.copy(), _compiled.NO_GEO, q0.copy(), 1e-6, nearest,
                                           1e-3, lo, hi, _cart._NO_ENDS)
                ref = _ref_check(grid, parent, geom, prm.copy(), _compiled.NO_GEO, q0.copy(), 1e-6, nearest, 1e-3,
                                 lo, hi)
                code, idx, detail, branch = got[:4]
                assert (code, idx, branch) == (ref[0], ref[1], ref[3])
                assert np.float64(detail).tobytes() == np.float64(ref[2]).tobytes()
                if code == 0:
                    for a, b in zip(got[4:7], ref[4:7]):
                        assert a.tobytes() == b.tobytes()
                    assert got[7] == ref[7]
                key = (code, bool(nearest))
                codes[key] = codes.get(key, 0) + 1
    # the seeded cases reach every outcome of the dense test: passes (with and without failing margins or range),
    # the workspace and flips of the branch
    assert codes.get((0, True), 0) >= 100 and codes.get((_compiled.CHECK_WORKSPACE, True), 0) >= 10
    assert codes.get((_compiled.CHECK_FLIP, True), 0) >= 10, codes


@pytest.mark.portable
def test_opw_arm_is_opw_branch_frames_arm(robot):
    """``_opw_arm`` (the prune's arm joints) against ``opw_branch_frame``'s θ1–θ3 and its existence, bit for bit, on
    seeded poses inside and outside the workspace and near the shoulder, elbow and wrist singularities."""
    ctx = _cart._context(robot, pitom.robot.ik.IKMethod.AUTO)
    opw = np.ascontiguousarray(ctx.template[16:69])
    rng = np.random.default_rng(51)
    T = np.empty((3, 4))
    q = np.empty(6)
    n_ok = n_no = 0
    for k in range(3000):
        qk = rng.uniform(-np.pi, np.pi, 6)
        if k % 5 == 1:
            qk[4] = rng.normal() * 1e-9  # the wrist singularity
        X = robot.fk(qk)
        if k % 3 == 2:
            X[:3, 3] *= rng.uniform(0.0, 3.0)  # out of reach, or towards the shoulder axis
        opw_frame(opw, X, T)
        for arm in range(4):
            ok, a0, a1, a2 = _compiled.opw_arm(opw, T, arm)
            for b in (2 * arm, 2 * arm + 1):
                why = opw_branch_frame(opw, T, b, 0.3, 1.0, q)
                assert ok == (why == 0)
                if ok:
                    assert np.array([a0, a1, a2]).tobytes() == q[:3].tobytes()
            n_ok += ok
            n_no += not ok
    assert n_ok > 1000 and n_no > 1000
