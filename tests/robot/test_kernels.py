"""The compiled chain kernels (pitom.robot._kernels) against Pinocchio, LAPACK, the Python OPW solver
and finite differences, on seeded random configurations."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.linalg.lapack import dgesv, dgetrf

import pitom
import pitom.robot.ik as IK
from pitom.robot import _kernels as K

from robot_variants_support import random_poses

NAMES = ("planar2", "puma560", "heavy6")


@pytest.fixture(scope="module")
def robots():
    return {n: pitom.load_robot(n) for n in NAMES}


def _chain(robot):
    m = robot.model
    fid = [i for i, f in enumerate(m.frames) if f.name == "tcp"][-1]
    return (*K.model_arrays(m), K.frame_array(m, fid))


def _kin(chain, q, dq=None):
    parent, geom, frame = chain
    n = q.size
    Ro, po, X, J, Jd = np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((4, 4)), np.empty((6, n)), np.empty((6, n))
    K.tcp_kinematics(parent, geom, frame, q, Ro, po, X, J)
    if dq is not None:
        K.tcp_jacobian_dot(parent, frame, Ro, po, X, dq, Jd)
    return X, J, Jd


def _rel(a, b):
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / max(np.abs(b).max(), 1e-300))


def test_constants_equal_the_python_ones():
    assert K._WRIST_SINGULAR == IK._WRIST_SINGULAR
    assert K.TWO_PI == IK.TWO_PI


@pytest.mark.parametrize("name", NAMES)
def test_tcp_kinematics_equal_pinocchio(robots, name):
    """fk, J (base frame, rows [v; ω]) and J̇ against Robot.fk / jacobian / jacobian_dot (Pinocchio), 1e-12."""
    robot = robots[name]
    assert K.supports(robot.model)
    chain = _chain(robot)
    rng = np.random.default_rng(60)
    for _ in range(40):
        q, dq = rng.uniform(-np.pi, np.pi, robot.dof), rng.uniform(-3, 3, robot.dof)
        X, J, Jd = _kin(chain, q, dq)
        assert _rel(X, robot.fk(q)) <= 1e-12
        assert _rel(J, robot.jacobian(q)) <= 1e-12
        assert _rel(Jd, robot.jacobian_dot(q, dq)) <= 1e-12


@pytest.mark.parametrize("name", ["puma560", "heavy6"])
def test_jacobian_dot_formula_by_finite_differences(robots, name):
    """J̇_j = [ż_j × (p − o_j) + z_j × (ṗ − v_j); ż_j] equals dJ/dt = Σ ∂J/∂q_k q̇_k (central differences)."""
    robot = robots[name]
    chain = _chain(robot)
    rng = np.random.default_rng(61)
    h = 1e-6
    for _ in range(10):
        q, dq = rng.uniform(-np.pi, np.pi, robot.dof), rng.uniform(-2, 2, robot.dof)
        _, _, Jd = _kin(chain, q, dq)
        fd = (_kin(chain, q + h * dq)[1] - _kin(chain, q - h * dq)[1]) / (2 * h)
        assert np.abs(Jd - fd).max() <= 1e-7 * max(1.0, np.abs(fd).max())


def test_a_tree_joint_off_the_tcp_branch_has_a_zero_column():
    """A joint that is not an ancestor of the TCP gets a zero column, as Pinocchio's frame Jacobian."""
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j1")
    j2 = model.addJoint(j1, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([0.5, 0.0, 0.0])), "j2")
    R = pin.utils.rpyToMatrix(0.3, -0.2, 0.7)
    j3 = model.addJoint(j1, pin.JointModelRZ(), pin.SE3(R, np.array([0.0, 0.4, 0.1])), "j3")
    for j in (j1, j2, j3):
        model.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
    fid = model.addFrame(pin.Frame("tcp", j2, pin.SE3(R.T, np.array([0.2, 0.1, 0.3])), pin.FrameType.OP_FRAME))
    data = model.createData()
    chain = (*K.model_arrays(model), K.frame_array(model, fid))
    rng = np.random.default_rng(62)
    for _ in range(5):
        q, dq = rng.uniform(-3, 3, 3), rng.uniform(-2, 2, 3)
        X, J, Jd = _kin(chain, q, dq)
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
        assert _rel(X, data.oMf[fid].homogeneous) <= 1e-13
        assert _rel(J, pin.getFrameJacobian(model, data, fid, lwa)) <= 1e-13
        assert np.all(J[:, 2] == 0.0) and np.all(Jd[:, 2] == 0.0)
        pin.computeJointJacobiansTimeVariation(model, data, q, dq)
        pin.updateFramePlacements(model, data)
        assert _rel(Jd, pin.getFrameJacobianTimeVariation(model, data, fid, lwa)) <= 1e-12
        tau = np.empty((5, 3))
        code, out = K.path_dynamics_point(*K.model_arrays(model), np.zeros((4, 3)), q, dq, 2 * dq)
        g = pin.rnea(model, data, q, np.zeros(3), np.zeros(3))
        tau[0] = pin.rnea(model, data, q, np.zeros(3), dq) - g
        tau[1] = pin.rnea(model, data, q, dq, 2 * dq) - g
        assert code == 0 and _rel(out[4], g) <= 1e-12 and _rel(out[0], tau[0]) <= 1e-12 and _rel(out[1], tau[1]) <= 1e-12


@pytest.mark.parametrize("name", ["puma560", "heavy6"])
def test_opw_branch_equals_the_python_solver(robots, name):
    """Each of the 8 branches: the same why code as _OPWSolver._solve_lists and q to 1e-12 (θ4, θ6 alone are
    ill-conditioned near sin θ5 = 0, where only θ4 ± θ6 is determined: rounding grows as 1/|sin θ5|)."""
    robot = robots[name]
    solver = IK.solver_for(robot)
    opw = K.opw_array(solver.p, solver.k, solver.psi3, solver.base_inv, solver.tool_inv)
    rng = np.random.default_rng(63)
    q, X = random_poses(robot, rng, 80)
    X[-6:, :3, 3] *= 4.0  # out of reach: why 3
    X[-3:, :2, 3] = 0.0  # wrist centre on axis 1: why 1 where b ≠ 0
    ref = q + rng.normal(0, 0.3, q.shape)
    whys = set()
    out = np.empty(6)
    for i in range(X.shape[0]):
        sg, qz = solver._sign_list, solver._q_zero_list
        t4_ref = sg[3] * (ref[i, 3] - qz[3])
        w_ref = -1.0 if math.sin(sg[4] * (ref[i, 4] - qz[4])) < 0 else 1.0
        want, why = solver._solve_lists(solver.base_inv @ X[i] @ solver.tool_inv, t4_ref, w_ref, range(8))
        for b in range(8):
            got = K.opw_branch(opw, X[i], b, t4_ref, w_ref, out)
            assert got == why[b]
            whys.add(got)
            if got:
                continue
            s5 = abs(math.sin(solver.theta_of(np.array(want[b]))[4]))
            d = np.abs(IK._wrap(out - np.array(want[b])))
            tol = np.where(np.isin(np.arange(6), [3, 5]), 1e-12 + 1e-15 / max(s5, 1e-300), 1e-12)
            assert np.all(d <= tol), (i, b, d)
            # the solution reaches the target pose X[i] itself (not only fk of the Python port's answer):
            # to 1e-12, plus, inside the wrist-singular band |sin θ5| < 1e-10 where θ4 is taken from the
            # reference, the O(|sin θ5|) pose change that choice makes (measured ≤ 1.9 |sin θ5|)
            res_tol = 1e-12 + (2.0 * s5 if s5 < K._WRIST_SINGULAR else 0.0)
            assert IK._pose_residual(X[i], robot.fk(out), range(6)) <= res_tol, (i, b, s5)
    assert 0 in whys and 3 in whys


def test_pose_residual_equals_the_python_one(robots):
    robot = robots["puma560"]
    rng = np.random.default_rng(64)
    X = robot.fk(rng.uniform(-np.pi, np.pi, (40, 6)))
    for k, angle in enumerate([0.0, 1e-14, 1e-9, 1e-7, 1e-3, 0.5, 2.0, np.pi - 1e-9, np.pi] * 4):
        axis = rng.normal(size=3)
        Y = X[k].copy()
        Y[:3, :3] = IK.rotation_exp(angle * axis / np.linalg.norm(axis)) @ X[k][:3, :3]
        Y[:3, 3] += rng.normal(0, 1e-3 if k % 2 else 0.0, 3)
        want = IK._pose_residual(Y, X[k], (0, 1, 2, 3, 4, 5))
        got = K.pose_residual(Y, X[k])
        if angle > np.pi - 1e-6:  # the θ ≈ π branch: θ itself, ≥ the largest component of θ·n, far above 1e-9
            assert got >= want - 1e-12 and want > 1.0
        else:
            assert abs(got - want) <= 1e-15 * max(1.0, want)
    Y = X[0].copy()
    Y[0, 3] = np.nan
    assert math.isnan(K.pose_residual(Y, X[0]))


def test_lu_equals_lapack():
    rng = np.random.default_rng(65)
    piv = np.empty(6, dtype=np.int64)
    x = np.empty(6)
    for _ in range(200):
        A = rng.normal(size=(6, 6)) * rng.uniform(0.1, 10.0, 6)
        b = rng.normal(size=6)
        LU = A.copy()
        assert K.lu_factor(LU, piv) == 0
        K.lu_solve(LU, piv, b, x)
        want = dgesv(A, b)[2]
        assert np.abs(x - want).max() <= 1e-12 * np.abs(want).max() * np.linalg.cond(A) / 10
        assert np.abs(A @ x - b).max() <= 1e-13 * np.abs(A).max() * np.abs(x).max() * 6
    # exactly singular: LAPACK's info (first zero pivot, 1-based)
    for zero_col in range(6):
        A = rng.normal(size=(6, 6))
        A[:, zero_col] = 0.0
        LU = A.copy()
        assert K.lu_factor(LU, piv) == dgetrf(A)[2] == zero_col + 1
    A = np.triu(rng.normal(size=(6, 6)))
    A[3, 3] = 0.0  # upper triangular: no pivoting, U = A, info names the zero diagonal entry
    assert K.lu_factor(A.copy(), piv) == dgetrf(A)[2] == 4


@pytest.mark.parametrize("name", NAMES)
def test_path_dynamics_point_equals_pinocchio_rnea(robots, name):
    """m, b, d, e, g of one evaluation against three pin.rnea passes plus the drive terms, 1e-12 relative."""
    robot = robots[name]
    parent, geom = K.model_arrays(robot.model)
    drv = K.drive_rows(robot.drive)
    model, data = robot.model, robot.model.createData()
    free = pin.Model(model)  # the same links without gravity: rnea gives M_r f' and M_r f'' + C f' directly
    free.gravity = pin.Motion.Zero()
    free_data = free.createData()
    d = robot.drive
    r = d.gear_ratio
    z = np.zeros(robot.dof)
    rng = np.random.default_rng(66)
    for _ in range(40):
        q, dq, ddq = rng.uniform(-3, 3, (3, robot.dof))
        dq[rng.integers(robot.dof)] = 0.0
        code, out = K.path_dynamics_point(parent, geom, drv, q, dq, ddq)
        assert code == 0
        g = pin.rnea(model, data, q, z, z)
        want = [pin.rnea(free, free_data, q, z, dq) + d.reflected_inertia * dq,
                pin.rnea(free, free_data, q, dq, ddq) + d.reflected_inertia * ddq,
                r**2 * d.viscous * dq,
                g + r * np.where(dq > 0, d.coulomb_pos, np.where(dq < 0, d.coulomb_neg, 0.0)),
                g]
        for row, w in zip(out, want):
            assert np.abs(row - w).max() <= 1e-12 * max(np.abs(w).max(), 1e-300)
        # the planner's former arithmetic, rnea(q, 0, f') − G: equal to the rounding of G it carries
        for row, v, a in ((out[0], z, dq), (out[1], dq, ddq)):
            w = pin.rnea(model, data, q, v, a) - g + d.reflected_inertia * a
            assert np.abs(row - w).max() <= 1e-12 * max(np.abs(w).max(), np.abs(g).max())
        # the identity with the full rigid model (5.1)/(5.4) at some (ṡ, s̈)
        sd, sdd = 0.8, -1.7
        tau = out[0] * sdd + out[1] * sd**2 + out[2] * sd + out[3]
        assert np.abs(tau - robot.inverse_dynamics(q, dq * sd, dq * sdd + ddq * sd**2)).max() <= 1e-11 * np.abs(tau).max()
    # the allocation-free form on a reused scratch full of NaN, into a strided view (a point of path_dynamics_many),
    # and the batch: the same numbers as the single point
    Q, DQ, DDQ = rng.uniform(-3, 3, (3, 7, robot.dof))
    work = np.full(K.dyn_work_size(robot.dof), np.nan)
    big = np.full((5, 7, robot.dof), np.nan)
    code_m, many = K.path_dynamics_many(parent, geom, drv, Q, DQ, DDQ)
    assert code_m == 0
    for k in range(7):
        assert K.path_dynamics_into(parent, geom, drv, Q[k], DQ[k], DDQ[k], work, big[:, k, :]) == 0
        code, out = K.path_dynamics_point(parent, geom, drv, Q[k], DQ[k], DDQ[k])
        assert np.array_equal(big[:, k, :], out) and np.array_equal(many[:, k, :], out)
    for bad in (np.nan, np.inf):
        q = rng.uniform(-1, 1, robot.dof)
        q[0] = bad
        assert K.path_dynamics_into(parent, geom, drv, q, z, z, work, big[:, 0, :]) == 1
        assert K.path_dynamics_point(parent, geom, drv, q, z, z)[0] == 1
        assert K.path_dynamics_point(parent, geom, drv, z, q, z)[0] == 1
        assert K.path_dynamics_point(parent, geom, drv, z, z, q)[0] == 1


def test_supports_only_revolute_z_models():
    model = pin.Model()
    j = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "a")
    assert K.supports(model)
    model.addJoint(j, pin.JointModelRX(), pin.SE3.Identity(), "b")
    assert not K.supports(model)


def test_supports_rejects_armature_for_the_dynamics_kernels(robots):
    """Pinocchio's rnea/crba add model.armature to M, the kernels do not: such a model is not supported
    for dynamics (the kinematics kernels do not depend on it)."""
    model = pin.Model(robots["puma560"].model)
    assert K.supports(model) and K.supports(model, dynamics=False)
    model.armature = np.r_[0.0, 0.0, 0.5, 0.0, 0.0, 0.0]
    assert not K.supports(model) and K.supports(model, dynamics=False)
