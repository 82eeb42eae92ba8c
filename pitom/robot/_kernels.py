"""Compiled (numba) kinematics and dynamics of revolute-z chains: the per-point arithmetic of (5.3) and (5.4).

For robots whose joints all turn about their own z axis (every DH robot), one call into compiled
code replaces dozens of small Pinocchio/numpy calls:

* :func:`tcp_kinematics` — forward kinematics of the chain, the TCP pose and its Jacobian
  J = [z_j × (p − o_j); z_j] (base frame, rows [v; ω], as :meth:`Robot.jacobian`);
* :func:`tcp_jacobian_dot` — its time derivative along q̇ (the J̇ of (5.3)), column by column
  (re-derived below, checked against Pinocchio and finite differences in the tests);
* :func:`opw_branch` — one branch of the OPW inverse kinematics, the formulas of
  :meth:`pitom.robot.ik._OPWSolver._solve_lists` (Brandstötter et al. 2014);
* :func:`pose_residual` — the fk check of an IK solution (max |pose_error|, as ``_pose_residual``);
* :func:`lu_factor` / :func:`lu_solve` — LU with partial pivoting (LAPACK getrf/getrs order) for J⁻¹;
* :func:`path_dynamics_into` — the three recursive Newton–Euler passes of one dynamics evaluation
  (5.4), G(q), M_r f' and M_r f'' + C(q, f')f' in one forward/backward sweep, plus the drive terms, into the
  caller's output and scratch (no allocation; :func:`path_dynamics_point` and :func:`path_dynamics_many`
  allocate them once per call); optionally on the joint trig of q that :func:`chain_placements` left for the
  same q (the path point's kinematics: cos/sin of each q_i computed once per point, the same floats).

Model data: :func:`model_arrays` (joint tree, joint placements, body inertias, gravity) — shared with
the compiled plant of :mod:`pitom.sim._compiled`; :func:`supports` says whether a model qualifies.
No fastmath: NaN and inf must propagate to the checks.

One owner decides whether these kernels are used: :func:`pitom.robot.chain.compiled_chain` (``robot.kernels``)
checks them against Pinocchio once per robot on seeded configurations and records the backend in use
and why (:class:`pitom.robot.chain.KernelBackend`); the Cartesian paths, the planner's
:class:`~pitom.planning.dynamics.DynamicsEvaluator` and the elastic plant take its arrays and its decision.

Note: numba's on-disk cache of a function is keyed by its own source file only; a compiled function
in another module that calls these must carry this file's hash in its cache key, as
:func:`pitom.path._compiled.cartesian_points` does (a closure over sha256 of this file), or it keeps
running the old code of this file from its cache after an edit.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import pinocchio as pin

_JIT = dict(cache=True)  # no fastmath: the checks must see NaN and inf
# The leaf kernels (no allocation; every callee returns no new array): compiled without NRT, so they make no
# reference-count calls of their array arguments and views (NRT_incref / NRT_decref, an atomic operation in a call
# each: ≈ 18 a point of the path in tcp_kinematics alone; task lat13). The same arithmetic. A kernel given _LEAF
# must not allocate, nor call a function that returns a new array (nothing would free it).
_LEAF = dict(cache=True, _nrt=False)
TWO_PI = 2.0 * math.pi
_WRIST_SINGULAR = 1e-10  # as pitom.robot.ik._WRIST_SINGULAR (checked equal in the tests)


# --------------------------------------------------------------------------- model data (plain Python)
def supports(model: pin.Model, *, dynamics: bool = True) -> bool:
    """True if every joint of the Pinocchio model is a revolute joint about its own z axis and, for the
    dynamics kernels (``dynamics=True``: :func:`path_dynamics_point`, the plant of :mod:`pitom.sim._compiled`),
    the model has no armature: Pinocchio's rnea/crba add ``model.armature`` to M's diagonal, which these
    kernels do not model (pitom puts the motor inertia into the drive, r²J_m of (5.1)); such models take
    the Pinocchio path. The kinematics kernels do not depend on the armature."""
    if not all(model.joints[i].shortname() == "JointModelRZ" for i in range(1, model.njoints)):
        return False
    return not (dynamics and np.any(np.asarray(model.armature, dtype=float) != 0.0))


def model_arrays(model: pin.Model):
    """(parent, geom) from a Pinocchio model: parent indices (-1 = base) and one flat float array
    holding the joint placements Rp (n,3,3), pp (n,3), body spatial inertias I6 (n,6,6) and the
    gravity vector (3,) — one array, so that a call into the kernel unboxes few arguments."""
    n = model.njoints - 1
    parent = np.array([model.parents[i] - 1 for i in range(1, n + 1)], dtype=np.int64)
    Rp = np.array([model.jointPlacements[i].rotation for i in range(1, n + 1)])
    pp = np.array([model.jointPlacements[i].translation for i in range(1, n + 1)])
    I6 = np.zeros((n, 6, 6))
    for k in range(n):
        Y = model.inertias[k + 1]
        m, c, Ic = Y.mass, np.asarray(Y.lever), np.asarray(Y.inertia)
        cx = np.array([[0, -c[2], c[1]], [c[2], 0, -c[0]], [-c[1], c[0], 0]])
        I6[k, :3, :3] = Ic - m * cx @ cx
        I6[k, :3, 3:] = m * cx
        I6[k, 3:, :3] = -m * cx
        I6[k, 3:, 3:] = m * np.eye(3)
    g = np.asarray(model.gravity.linear, dtype=float).copy()
    return parent, np.concatenate([Rp.ravel(), pp.ravel(), I6.ravel(), g])


def frame_array(model: pin.Model, frame_id: int) -> np.ndarray:
    """(13,): the frame's parent joint (0-based, as a float), its placement in that joint's frame,
    rotation (row-major 9) and translation (3) — the TCP data of :func:`tcp_kinematics`."""
    f = model.frames[frame_id]
    j = f.parentJoint if hasattr(f, "parentJoint") else f.parent
    M = f.placement
    return np.concatenate([[float(j - 1)], np.asarray(M.rotation).ravel(), np.asarray(M.translation)])


def drive_rows(drive) -> np.ndarray:
    """(4, n): r²J_m, r²f_v, r·f_c+, r·f_c− — the link-side drive terms of (5.1) in (5.4)."""
    r = np.asarray(drive.gear_ratio, dtype=float)
    return np.ascontiguousarray(np.vstack([
        np.asarray(drive.reflected_inertia, dtype=float),
        np.asarray(r**2 * drive.viscous, dtype=float),
        r * np.asarray(drive.coulomb_pos, dtype=float),
        r * np.asarray(drive.coulomb_neg, dtype=float),
    ]))


def opw_array(p, k: float, psi3: float, base_inv: np.ndarray, tool_inv: np.ndarray) -> np.ndarray:
    """(53,): a1, a2, b, c1, c2, c3, c4, k, ψ3, σ (6), q* (6), B⁻¹ (16), E⁻¹ (16) for :func:`opw_branch`."""
    return np.concatenate([[p.a1, p.a2, p.b, p.c1, p.c2, p.c3, p.c4, k, psi3],
                           np.asarray(p.sign, float), np.asarray(p.q_zero, float),
                           np.asarray(base_inv, float).ravel(), np.asarray(tool_inv, float).ravel()])


# --------------------------------------------------------------------------- kinematics
@nb.njit(**_LEAF)
def chain_placements(parent, geom, q, Ro, po, cs=None, co=0):
    """World rotation Ro (n,3,3) and origin po (n,3) of every joint frame at q, as Pinocchio's
    forwardKinematics: oMi = oMλ · jointPlacement_i · Rz(q_i). With ``cs`` (flat) also the joint trig of q:
    cos q_i into cs[co + i], sin q_i into cs[co + n + i] (:func:`path_dynamics_into`'s ``cs``: the dynamics (5.4)
    at the same q takes them instead of computing them again; the same floats)."""
    n = q.shape[0]
    # geom by flat offsets (Rp (n,3,3) from 0, pp (n,3) from 9n) and E = Rp · Rz(q) in scalars: no views, no scratch
    # array (each a reshape or an allocation and a reference count per call; the same arithmetic)
    oPP = 9 * n
    for i in range(n):
        c, s = math.cos(q[i]), math.sin(q[i])
        if cs is not None:  # (a compile-time branch: cs None is its own specialization)
            cs[co + i] = c
            cs[co + n + i] = s
        e = 9 * i
        E00 = geom[e] * c + geom[e + 1] * s  # E = Rp · Rz(q)
        E01 = -geom[e] * s + geom[e + 1] * c
        E02 = geom[e + 2]
        E10 = geom[e + 3] * c + geom[e + 4] * s
        E11 = -geom[e + 3] * s + geom[e + 4] * c
        E12 = geom[e + 5]
        E20 = geom[e + 6] * c + geom[e + 7] * s
        E21 = -geom[e + 6] * s + geom[e + 7] * c
        E22 = geom[e + 8]
        p0, p1, p2 = geom[oPP + 3 * i], geom[oPP + 3 * i + 1], geom[oPP + 3 * i + 2]
        lam = parent[i]
        if lam < 0:
            po[i, 0], po[i, 1], po[i, 2] = p0, p1, p2
            Ro[i, 0, 0], Ro[i, 0, 1], Ro[i, 0, 2] = E00, E01, E02
            Ro[i, 1, 0], Ro[i, 1, 1], Ro[i, 1, 2] = E10, E11, E12
            Ro[i, 2, 0], Ro[i, 2, 1], Ro[i, 2, 2] = E20, E21, E22
        else:
            for r in range(3):
                R0, R1, R2 = Ro[lam, r, 0], Ro[lam, r, 1], Ro[lam, r, 2]
                acc = po[lam, r]
                acc += R0 * p0
                acc += R1 * p1
                acc += R2 * p2
                po[i, r] = acc
                Ro[i, r, 0] = R0 * E00 + R1 * E10 + R2 * E20
                Ro[i, r, 1] = R0 * E01 + R1 * E11 + R2 * E21
                Ro[i, r, 2] = R0 * E02 + R1 * E12 + R2 * E22


@nb.njit(**_LEAF)
def tcp_kinematics(parent, geom, frame, q, Ro, po, X, J, cs=None, co=0):
    """TCP pose X (4,4) and Jacobian J (6,n) (rows [v; ω], base frame) at q; fills Ro, po too (and with ``cs``
    the joint trig of q, as :func:`chain_placements`).

    Column j of J, for joints j on the TCP's branch: [z_j × (p − o_j); z_j] with z_j the world
    joint axis and o_j the joint origin (revolute joints); 0 for the other joints."""
    n = q.shape[0]
    chain_placements(parent, geom, q, Ro, po, cs, co)
    jt = int(frame[0])
    for r in range(3):
        acc = po[jt, r]
        for k in range(3):
            acc += Ro[jt, r, k] * frame[10 + k]
        X[r, 3] = acc
        for k in range(3):
            X[r, k] = Ro[jt, r, 0] * frame[1 + k] + Ro[jt, r, 1] * frame[4 + k] + Ro[jt, r, 2] * frame[7 + k]
    X[3, 0] = 0.0
    X[3, 1] = 0.0
    X[3, 2] = 0.0
    X[3, 3] = 1.0
    for r in range(6):
        for j in range(n):
            J[r, j] = 0.0
    j = jt
    while j >= 0:
        zx, zy, zz = Ro[j, 0, 2], Ro[j, 1, 2], Ro[j, 2, 2]
        dx, dy, dz = X[0, 3] - po[j, 0], X[1, 3] - po[j, 1], X[2, 3] - po[j, 2]
        J[0, j] = zy * dz - zz * dy
        J[1, j] = zz * dx - zx * dz
        J[2, j] = zx * dy - zy * dx
        J[3, j] = zx
        J[4, j] = zy
        J[5, j] = zz
        j = parent[j]


@nb.njit(**_JIT)
def tcp_jacobian_dot(parent, frame, Ro, po, X, dq, Jd):
    """dJ/dt (6,n) of :func:`tcp_kinematics`' J along q̇ = dq (after that call: Ro, po, X at q):
    :func:`tcp_jacobian_dot_into` with its own scratch."""
    n = dq.shape[0]
    tcp_jacobian_dot_into(parent, frame, Ro, po, X, dq, Jd, np.empty((n, 3)), np.empty((n, 3)))


@nb.njit(**_LEAF)
def tcp_jacobian_dot_into(parent, frame, Ro, po, X, dq, Jd, w, v):
    """dJ/dt (6,n) of :func:`tcp_kinematics`' J along q̇ = dq (after that call: Ro, po, X at q), on the caller's
    scratch w, v (n, 3) (the bodies' angular velocities and their origins' velocities; every row written).

    With ω_j the angular velocity of body j and v_j the velocity of its origin o_j (forward
    recursion ω_j = ω_λ + z_j q̇_j, v_j = v_λ + ω_λ × (o_j − o_λ)), the TCP velocity
    ṗ = v_t + ω_t × (p − o_t) (t the TCP's joint) and ż_j = ω_j × z_j, differentiating
    J_j = [z_j × (p − o_j); z_j] gives J̇_j = [ż_j × (p − o_j) + z_j × (ṗ − v_j); ż_j]."""
    n = dq.shape[0]
    for i in range(n):
        lam = parent[i]
        if lam >= 0:
            dx, dy, dz = po[i, 0] - po[lam, 0], po[i, 1] - po[lam, 1], po[i, 2] - po[lam, 2]
            wx, wy, wz = w[lam, 0], w[lam, 1], w[lam, 2]
            v[i, 0] = v[lam, 0] + wy * dz - wz * dy
            v[i, 1] = v[lam, 1] + wz * dx - wx * dz
            v[i, 2] = v[lam, 2] + wx * dy - wy * dx
            for r in range(3):
                w[i, r] = w[lam, r] + Ro[i, r, 2] * dq[i]
        else:
            for r in range(3):
                w[i, r] = Ro[i, r, 2] * dq[i]
                v[i, r] = 0.0
    jt = int(frame[0])
    px, py, pz = X[0, 3] - po[jt, 0], X[1, 3] - po[jt, 1], X[2, 3] - po[jt, 2]
    vpx = v[jt, 0] + w[jt, 1] * pz - w[jt, 2] * py
    vpy = v[jt, 1] + w[jt, 2] * px - w[jt, 0] * pz
    vpz = v[jt, 2] + w[jt, 0] * py - w[jt, 1] * px
    for r in range(6):
        for j in range(n):
            Jd[r, j] = 0.0
    j = jt
    while j >= 0:
        zx, zy, zz = Ro[j, 0, 2], Ro[j, 1, 2], Ro[j, 2, 2]
        wx, wy, wz = w[j, 0], w[j, 1], w[j, 2]
        ax, ay, az = wy * zz - wz * zy, wz * zx - wx * zz, wx * zy - wy * zx  # ż_j = ω_j × z_j
        dx, dy, dz = X[0, 3] - po[j, 0], X[1, 3] - po[j, 1], X[2, 3] - po[j, 2]
        ux, uy, uz = vpx - v[j, 0], vpy - v[j, 1], vpz - v[j, 2]
        Jd[0, j] = (ay * dz - az * dy) + (zy * uz - zz * uy)
        Jd[1, j] = (az * dx - ax * dz) + (zz * ux - zx * uz)
        Jd[2, j] = (ax * dy - ay * dx) + (zx * uy - zy * ux)
        Jd[3, j] = ax
        Jd[4, j] = ay
        Jd[5, j] = az
        j = parent[j]


@nb.njit(**_LEAF)
def pose_residual(Xt, X):
    """max |[p_t − p; log(R_t Rᵀ)]| [m, rad] for two (4,4) poses, the formulas of
    :func:`pitom.robot.ik._pose_residual` on all six rows. Near θ = π (sin θ < 1e-7, trace < −1)
    the general logarithm's axis branch is not reproduced: π is returned there (θ ≈ π), far above
    any verification tolerance."""
    e00 = Xt[0, 0] * X[0, 0] + Xt[0, 1] * X[0, 1] + Xt[0, 2] * X[0, 2]
    e11 = Xt[1, 0] * X[1, 0] + Xt[1, 1] * X[1, 1] + Xt[1, 2] * X[1, 2]
    e22 = Xt[2, 0] * X[2, 0] + Xt[2, 1] * X[2, 1] + Xt[2, 2] * X[2, 2]
    w0 = (Xt[2, 0] * X[1, 0] + Xt[2, 1] * X[1, 1] + Xt[2, 2] * X[1, 2]) - (
        Xt[1, 0] * X[2, 0] + Xt[1, 1] * X[2, 1] + Xt[1, 2] * X[2, 2])
    w1 = (Xt[0, 0] * X[2, 0] + Xt[0, 1] * X[2, 1] + Xt[0, 2] * X[2, 2]) - (
        Xt[2, 0] * X[0, 0] + Xt[2, 1] * X[0, 1] + Xt[2, 2] * X[0, 2])
    w2 = (Xt[1, 0] * X[0, 0] + Xt[1, 1] * X[0, 1] + Xt[1, 2] * X[0, 2]) - (
        Xt[0, 0] * X[1, 0] + Xt[0, 1] * X[1, 1] + Xt[0, 2] * X[1, 2])
    tr = min(max((e00 + e11 + e22 - 1.0) / 2.0, -1.0), 1.0)
    sin_t = 0.5 * math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    theta = math.atan2(sin_t, tr)
    if sin_t < 1e-7 and tr < 0:
        rot = theta
    else:
        scale = 0.5 + theta * theta / 12.0 if sin_t < 1e-7 else theta / (2.0 * sin_t)
        rot = max(abs(w0 * scale), abs(w1 * scale), abs(w2 * scale))
    err = max(abs(Xt[0, 3] - X[0, 3]), abs(Xt[1, 3] - X[1, 3]), abs(Xt[2, 3] - X[2, 3]), rot)
    if err != err or rot != rot:
        return math.nan
    return err


# --------------------------------------------------------------------------- inverse kinematics
@nb.njit(**_JIT)
def opw_branch(opw, X, branch, t4_ref, w_ref, q):
    """OPW branch ``branch`` (0–7) of the TCP pose X (4,4) into q (6,), wrapped to (−π, π] in θ;
    θ4 = t4_ref (flipped by π off the wrist branch w_ref) at the wrist singularity. Returns the
    why code of ``_solve_lists``: 0 solved, 1 wrist centre inside the shoulder offset, 3 out of reach.
    ``opw``: :func:`opw_array`."""
    T = np.empty((3, 4))
    opw_frame(opw, X, T)
    return opw_branch_frame(opw, T, branch, t4_ref, w_ref, q)


@nb.njit(**_LEAF)
def opw_frame(opw, X, T):
    """Rows 0..2 of T = B⁻¹ X E⁻¹ (the OPW frame of the TCP pose X (4,4)) into T (3,4)."""
    for r in range(3):
        t0 = opw[21 + 4 * r] * X[0, 0] + opw[22 + 4 * r] * X[1, 0] + opw[23 + 4 * r] * X[2, 0] + opw[24 + 4 * r] * X[3, 0]
        t1 = opw[21 + 4 * r] * X[0, 1] + opw[22 + 4 * r] * X[1, 1] + opw[23 + 4 * r] * X[2, 1] + opw[24 + 4 * r] * X[3, 1]
        t2 = opw[21 + 4 * r] * X[0, 2] + opw[22 + 4 * r] * X[1, 2] + opw[23 + 4 * r] * X[2, 2] + opw[24 + 4 * r] * X[3, 2]
        t3 = opw[21 + 4 * r] * X[0, 3] + opw[22 + 4 * r] * X[1, 3] + opw[23 + 4 * r] * X[2, 3] + opw[24 + 4 * r] * X[3, 3]
        for c in range(4):
            T[r, c] = t0 * opw[37 + c] + t1 * opw[41 + c] + t2 * opw[45 + c] + t3 * opw[49 + c]


@nb.njit(**_LEAF)
def opw_branch_frame(opw, T, branch, t4_ref, w_ref, q):
    """:func:`opw_branch` for the pose already in the OPW frame, T (3,4) of :func:`opw_frame`."""
    a1, b, c1, c2, c4, k, psi3 = opw[0], opw[2], opw[3], opw[4], opw[6], opw[7], opw[8]
    pi = math.pi
    r00, r02, r10, r12, r20, r22 = T[0, 0], T[0, 2], T[1, 0], T[1, 2], T[2, 0], T[2, 2]
    wx, wy, wz = T[0, 3] - c4 * r02, T[1, 3] - c4 * r12, T[2, 3] - c4 * r22
    disc = wx * wx + wy * wy - b * b
    if disc < 0:
        return 1
    sq = math.sqrt(disc)
    X1 = sq if (branch >> 2) == 0 else -sq
    t1 = math.atan2(wy, wx) - math.atan2(b, X1)
    xx, zz = X1 - a1, wz - c1
    D = (xx * xx + zz * zz - c2 * c2 - k * k) / (2.0 * c2 * k)
    if not abs(D) <= 1.0 + 1e-12:
        return 3
    acos_d = math.acos(min(max(D, -1.0), 1.0))
    ct1, st1 = math.cos(t1), math.sin(t1)
    a0, a2 = ct1 * r00 + st1 * r10, ct1 * r02 + st1 * r12
    m10, m12 = ct1 * r10 - st1 * r00, ct1 * r12 - st1 * r02
    phi = acos_d if ((branch >> 1) & 1) == 0 else -acos_d  # φ = θ3 + ψ3
    t3 = phi - psi3
    t2 = math.atan2(xx, zz) - math.atan2(k * math.sin(phi), c2 + k * math.cos(phi))
    c23, s23 = math.cos(t2 + t3), math.sin(t2 + t3)
    m00, m02 = c23 * a0 - s23 * r20, c23 * a2 - s23 * r22
    m20, m22 = s23 * a0 + c23 * r20, s23 * a2 + c23 * r22
    s5 = math.hypot(m02, m12)
    wr = 1.0 if (branch & 1) == 0 else -1.0
    t5 = math.atan2(wr * s5, m22)
    if s5 < _WRIST_SINGULAR:
        t4 = t4_ref + (0.0 if w_ref == wr else pi)
    else:
        t4 = math.atan2(wr * m12, wr * m02)
    cs4, sn4 = math.cos(t4), math.sin(t4)
    t6 = math.atan2(cs4 * m10 - sn4 * m00, math.cos(t5) * (cs4 * m00 + sn4 * m10) - math.sin(t5) * m20)
    th0, th1, th2, th3, th4, th5 = t1, t2, t3, t4, t5, t6
    q[0] = opw[9] * ((th0 + pi) % TWO_PI - pi) + opw[15]
    q[1] = opw[10] * ((th1 + pi) % TWO_PI - pi) + opw[16]
    q[2] = opw[11] * ((th2 + pi) % TWO_PI - pi) + opw[17]
    q[3] = opw[12] * ((th3 + pi) % TWO_PI - pi) + opw[18]
    q[4] = opw[13] * ((th4 + pi) % TWO_PI - pi) + opw[19]
    q[5] = opw[14] * ((th5 + pi) % TWO_PI - pi) + opw[20]
    return 0


# --------------------------------------------------------------------------- linear algebra
def _lu_kernels(N):
    """LU factor and solve for n × n systems; N > 0 fixes n at compile time (the loops unrolled: the same operations
    in the same order, so the same floats), N = 0 takes n from the array."""

    @nb.njit(**_LEAF)
    def factor(A, piv):
        n = A.shape[0] if N == 0 else N
        info = 0
        for j in range(n):
            p = j
            big = abs(A[j, j])
            for i in range(j + 1, n):
                if abs(A[i, j]) > big:
                    big = abs(A[i, j])
                    p = i
            piv[j] = p
            if A[p, j] != 0.0:
                if p != j:
                    for c in range(n):
                        t = A[j, c]
                        A[j, c] = A[p, c]
                        A[p, c] = t
                d = A[j, j]
                for i in range(j + 1, n):
                    A[i, j] /= d
            elif info == 0:
                info = j + 1
            for i in range(j + 1, n):
                f = A[i, j]
                if f != 0.0:
                    for c in range(j + 1, n):
                        A[i, c] -= f * A[j, c]
        return info

    @nb.njit(**_LEAF)
    def solve(LU, piv, b, x):
        n = LU.shape[0] if N == 0 else N
        for i in range(n):
            x[i] = b[i]
        for i in range(n):
            p = piv[i]
            if p != i:
                t = x[i]
                x[i] = x[p]
                x[p] = t
        for i in range(n):
            acc = x[i]
            for c in range(i):
                acc -= LU[i, c] * x[c]
            x[i] = acc
        for i in range(n - 1, -1, -1):
            acc = x[i]
            for c in range(i + 1, n):
                acc -= LU[i, c] * x[c]
            x[i] = acc / LU[i, i]

    return factor, solve


_lu_factor_n, _lu_solve_n = _lu_kernels(0)
_lu_factor_6, _lu_solve_6 = _lu_kernels(6)  # the Jacobian of a 6-joint arm (every path point of (5.3))


@nb.njit(inline="always", **_JIT)  # a dispatch on n: inlined into its callers (no call of 4 reference-counted arrays)
def lu_factor(A, piv):
    """In-place LU with partial pivoting of A (n,n), row interchanges in piv (as LAPACK getrf: the
    first largest |entry| of the column is the pivot). Returns LAPACK's info: 0, or j + 1 for the
    first exactly zero pivot U[j, j] (the factorization is completed, as LAPACK does)."""
    if A.shape[0] == 6 and A.shape[1] == 6:
        return _lu_factor_6(A, piv)
    return _lu_factor_n(A, piv)


@nb.njit(inline="always", **_JIT)  # a dispatch on n: inlined into its callers (no call of 4 reference-counted arrays)
def lu_solve(LU, piv, b, x):
    """x = A⁻¹ b from :func:`lu_factor`'s LU and piv (b is not changed)."""
    if LU.shape[0] == 6:
        _lu_solve_6(LU, piv, b, x)
    else:
        _lu_solve_n(LU, piv, b, x)


# --------------------------------------------------------------------------- dynamics (5.4)
def dyn_work_size(n: int) -> int:
    """Floats of scratch :func:`path_dynamics_into` needs for n joints."""
    return 51 * n + 12


@nb.njit(inline="always", **_JIT)  # inlined: the point loop inside, its array arguments bound once per call
def _dynamics(parent, geom, drv, Q, DQ, DDQ, work, out, cs, co, cstride):
    """The dynamics (5.4) at the N points (rows of Q, DQ, DDQ (N, n)) into out[:, k, :] (out (≥ 5, N, n), may be
    strided) on the scratch ``work`` (≥ :func:`dyn_work_size`): rows m, b, d, e, g; returns 0, or k + 1 where point k
    has a non-finite q, f' or f'' (out[:, k, :] and the points after it unset). ``cs``: None (cos q_i, sin q_i
    computed here) or the joint trig of point k at cs[co + cstride k + i] (cos q_i) and cs[co + cstride k + n + i]
    (sin q_i), as :func:`chain_placements` left them for the same q (the same floats). The one loop of
    :func:`path_dynamics_into` (N = 1, 1-row views) and :func:`path_dynamics_many` (an inlined function's array
    arguments and views are a reference count each where it is used: once per call here, not once per point).

    Three recursive Newton–Euler passes (Featherstone 2008, Table 5.1; body coordinates, spatial
    vectors [angular; linear]) share one forward/backward sweep and the joint transforms:
    G(q) (v = 0, q̈ = 0, base acceleration −g), M_r f' (v = 0, q̈ = f', no gravity) and
    M_r f'' + C(q, f')f' (v = f', q̈ = f'', no gravity) — rnea is linear in q̈ and in the base
    acceleration, so these equal rnea(q, 0, f') − G and rnea(q, f', f'') − G. Then (5.1)/(5.4):
    m = M_r f' + r²J_m f', b = M_r f'' + C f' + r²J_m f'', d = r²f_v f', e = G + r·f_c(sign f').
    ``drv``: :func:`drive_rows`."""
    N, n = Q.shape
    # flat offsets instead of reshaped views (a view is a reshape call and a reference count each; the same
    # arithmetic): geom = Rp (n,3,3), pp (n,3), I6 (n,6,6), g (3); work = E (n,3,3) (E[i] = (Rp_i Rz(q_i))ᵀ:
    # parent → body coordinates), vb (n,6) (velocity of the C pass, v = f'), acc and frc (3,n,6) (accelerations and
    # forces of the G, M and B passes), ipv (6), ia (6)
    oPP, oI6, oG = 9 * n, 12 * n, 48 * n
    oVB, oACC, oFRC, oIPV, oIA = 9 * n, 15 * n, 33 * n, 51 * n, 51 * n + 6
    n6 = 6 * n
    for kp in range(N):  # the points
        c0 = co + cstride * kp
        for i in range(n):
            if not (math.isfinite(Q[kp, i]) and math.isfinite(DQ[kp, i]) and math.isfinite(DDQ[kp, i])):
                return kp + 1
        for i in range(n):
            if cs is None:  # (a compile-time branch: cs None is its own specialization)
                cq, sq = math.cos(Q[kp, i]), math.sin(Q[kp, i])
            else:
                cq, sq = cs[c0 + i], cs[c0 + n + i]
            e0 = 9 * i
            for r in range(3):  # E = (Rp Rz)ᵀ: parent → body coordinates
                rp0, rp1, rp2 = geom[e0 + 3 * r], geom[e0 + 3 * r + 1], geom[e0 + 3 * r + 2]
                work[e0 + r] = rp0 * cq + rp1 * sq
                work[e0 + 3 + r] = -rp0 * sq + rp1 * cq
                work[e0 + 6 + r] = rp2
            lam = parent[i]
            px, py, pz = geom[oPP + 3 * i], geom[oPP + 3 * i + 1], geom[oPP + 3 * i + 2]
            vi = oVB + 6 * i
            if lam >= 0:
                # v = X v_λ: ω = E ω_λ, v_lin = E (v_λ − p × ω_λ)
                vl = oVB + 6 * lam
                wx, wy, wz = work[vl], work[vl + 1], work[vl + 2]
                t0 = work[vl + 3] - (py * wz - pz * wy)
                t1 = work[vl + 4] - (pz * wx - px * wz)
                t2 = work[vl + 5] - (px * wy - py * wx)
                for r in range(3):
                    E0, E1, E2 = work[e0 + 3 * r], work[e0 + 3 * r + 1], work[e0 + 3 * r + 2]
                    work[vi + r] = E0 * wx + E1 * wy + E2 * wz
                    work[vi + 3 + r] = E0 * t0 + E1 * t1 + E2 * t2
                for k in range(3):
                    al = oACC + n6 * k + 6 * lam
                    ai = oACC + n6 * k + 6 * i
                    ax, ay, az = work[al], work[al + 1], work[al + 2]
                    t0 = work[al + 3] - (py * az - pz * ay)
                    t1 = work[al + 4] - (pz * ax - px * az)
                    t2 = work[al + 5] - (px * ay - py * ax)
                    for r in range(3):
                        E0, E1, E2 = work[e0 + 3 * r], work[e0 + 3 * r + 1], work[e0 + 3 * r + 2]
                        work[ai + r] = E0 * ax + E1 * ay + E2 * az
                        work[ai + 3 + r] = E0 * t0 + E1 * t1 + E2 * t2
            else:
                a1i, a2i = oACC + n6 + 6 * i, oACC + 2 * n6 + 6 * i
                for r in range(6):
                    work[vi + r] = 0.0
                    work[a1i + r] = 0.0
                    work[a2i + r] = 0.0
                # G pass: the base accelerates upwards, a_0 = [0; −g]
                a0i = oACC + 6 * i
                for r in range(3):
                    work[a0i + r] = 0.0
                    work[a0i + 3 + r] = -(work[e0 + 3 * r] * geom[oG] + work[e0 + 3 * r + 1] * geom[oG + 1]
                                          + work[e0 + 3 * r + 2] * geom[oG + 2])
            a0i, a1i, a2i = oACC + 6 * i, oACC + n6 + 6 * i, oACC + 2 * n6 + 6 * i
            work[vi + 2] += DQ[kp, i]
            # a += S q̈ + v ×m S q̇ (S = e_z angular); only the B pass has v ≠ 0
            work[a1i + 2] += DQ[kp, i]
            work[a2i + 2] += DDQ[kp, i]
            work[a2i + 0] += work[vi + 1] * DQ[kp, i]
            work[a2i + 1] += -work[vi + 0] * DQ[kp, i]
            work[a2i + 3] += work[vi + 4] * DQ[kp, i]
            work[a2i + 4] += -work[vi + 3] * DQ[kp, i]
            # f = I a (+ v ×* I v in the B pass): the four products I v, I a_G, I a_M, I a_B in one pass over I
            # (each sum in the order of c, four independent chains)
            f0i, f1i, f2i = oFRC + 6 * i, oFRC + n6 + 6 * i, oFRC + 2 * n6 + 6 * i
            for r in range(6):
                s0 = s1 = s2 = s3 = 0.0
                ir = oI6 + 36 * i + 6 * r
                for c in range(6):
                    Irc = geom[ir + c]
                    s0 += Irc * work[vi + c]
                    s1 += Irc * work[a0i + c]
                    s2 += Irc * work[a1i + c]
                    s3 += Irc * work[a2i + c]
                work[oIPV + r] = s0
                work[f0i + r] = s1
                work[f1i + r] = s2
                work[f2i + r] = s3
            w0, w1, w2, l0, l1, l2 = work[vi], work[vi + 1], work[vi + 2], work[vi + 3], work[vi + 4], work[vi + 5]
            p0, p1, p2 = work[oIPV], work[oIPV + 1], work[oIPV + 2]
            p3, p4, p5 = work[oIPV + 3], work[oIPV + 4], work[oIPV + 5]
            # v ×* (I v) = [ω × n + v_lin × f_lin ; ω × f_lin]
            work[f2i + 0] += (w1 * p2 - w2 * p1) + (l1 * p5 - l2 * p4)
            work[f2i + 1] += (w2 * p0 - w0 * p2) + (l2 * p3 - l0 * p5)
            work[f2i + 2] += (w0 * p1 - w1 * p0) + (l0 * p4 - l1 * p3)
            work[f2i + 3] += w1 * p5 - w2 * p4
            work[f2i + 4] += w2 * p3 - w0 * p5
            work[f2i + 5] += w0 * p4 - w1 * p3
        for i in range(n - 1, -1, -1):
            lam = parent[i]
            px, py, pz = geom[oPP + 3 * i], geom[oPP + 3 * i + 1], geom[oPP + 3 * i + 2]
            e0 = 9 * i
            for k in range(3):
                fi = oFRC + n6 * k + 6 * i
                out[(4, 0, 1)[k], kp, i] = work[fi + 2]  # τ_i = Sᵀ f_i
                if lam < 0:
                    continue
                # f_λ += Xᵀ f = [Eᵀn + p × (Eᵀf); Eᵀf]
                for r in range(3):
                    sn = 0.0
                    sf = 0.0
                    for c in range(3):
                        Ecr = work[e0 + 3 * c + r]
                        sn += Ecr * work[fi + c]
                        sf += Ecr * work[fi + 3 + c]
                    work[oIA + r] = sn
                    work[oIA + 3 + r] = sf
                i0, i1, i2 = work[oIA], work[oIA + 1], work[oIA + 2]
                i3, i4, i5 = work[oIA + 3], work[oIA + 4], work[oIA + 5]
                fl = oFRC + n6 * k + 6 * lam
                work[fl + 0] += i0 + (py * i5 - pz * i4)
                work[fl + 1] += i1 + (pz * i3 - px * i5)
                work[fl + 2] += i2 + (px * i4 - py * i3)
                work[fl + 3] += i3
                work[fl + 4] += i4
                work[fl + 5] += i5
        for i in range(n):
            out[0, kp, i] += drv[0, i] * DQ[kp, i]  # M f' = M_r f' + r²J_m f'
            out[1, kp, i] += drv[0, i] * DDQ[kp, i]
            out[2, kp, i] = drv[1, i] * DQ[kp, i]  # d = r²f_v f'
            # e = G + r·f_c(sign(r f')): Coulomb friction in the direction of motion, none where f'_i = 0
            coul = drv[2, i] if DQ[kp, i] > 0 else (drv[3, i] if DQ[kp, i] < 0 else 0.0)
            out[3, kp, i] = out[4, kp, i] + coul
    return 0


@nb.njit(**_LEAF)
def path_dynamics_into(parent, geom, drv, q, dq, ddq, work, out, cs=None, co=0):
    """One dynamics evaluation (5.4) at (q, f', f''), written into out (≥ 5, n) rows m, b, d, e, g (out may be a
    strided view: a row of the dyn table, a point of :func:`path_dynamics_many`); ``work`` (≥
    :func:`dyn_work_size`) is the caller's scratch, so the call allocates nothing. Returns 0, or 1 (out unset)
    if q, f' or f'' is not finite. ``cs`` (flat, optional): cos q_i at cs[co + i], sin q_i at cs[co + n + i], as
    :func:`chain_placements` left them for this q (the path point's kinematics at the same q), taken instead of
    computing them (the same floats: cos and sin of the same double); without it they are computed here.
    :func:`_dynamics` on one-point views (the method there)."""
    return _dynamics(parent, geom, drv, q[None, :], dq[None, :], ddq[None, :], work, out[:, None, :], cs, co, 0)


@nb.njit(**_JIT)
def path_dynamics_point(parent, geom, drv, q, dq, ddq):
    """:func:`path_dynamics_into` with its own output and scratch: (code, out), out (5, n) rows m, b, d, e, g of
    (5.4); code 1 (and out unset) if q, f' or f'' is not finite."""
    n = q.shape[0]
    out = np.empty((5, n))
    work = np.empty(51 * n + 12)
    return path_dynamics_into(parent, geom, drv, q, dq, ddq, work, out), out


@nb.njit(**_JIT)
def path_dynamics_many(parent, geom, drv, Q, DQ, DDQ, CS=None):
    """:func:`path_dynamics_into` at N points (rows of Q, DQ, DDQ, each (N, n)), one scratch for all: (code,
    out) with out (5, N, n) = m, b, d, e, g of (5.4) per point. code k + 1 if point k has a non-finite q, f' or
    f''. ``CS`` (2 N n,; optional): the joint trig of every row of Q, point k's cos q_i at 2nk + i and sin q_i at
    2nk + n + i (:func:`pitom.path._compiled.cartesian_points_cs`), taken instead of computed."""
    N, n = Q.shape
    out = np.empty((5, N, n))
    work = np.empty(51 * n + 12)
    return _dynamics(parent, geom, drv, Q, DQ, DDQ, work, out, CS, 0, 2 * n), out
