"""Inverse kinematics INV(x) of (5.3): analytic where the arm allows it, damped least squares otherwise.

Three solvers, chosen per robot from its kinematics (joint axes read off the model, so DH and URDF
robots are treated alike):

* **OPW** — an ortho-parallel arm with a spherical wrist (axis 1 ⟂ axis 2, axes 2 ∥ 3, axes 4, 5,
  6 meeting in the wrist centre), the parameterization of Brandstötter, Angerer and Hofbaur (2014):
  lengths a1, a2, b, c1, c2, c3, c4 and per-joint signs σ_i and zero offsets, fitted from the
  robot's joint axes (:func:`opw_parameters`). Up to 8 branches, numbered
  ``4·shoulder + 2·elbow + wrist`` (bit = 1 for the "negative" solution of each sub-problem).
  Covers puma560 (lateral offset b = d3, elbow offset a2 = a3) and heavy6.
* **Planar 2R** — two parallel revolute axes (planar2), position only (x, y of the TCP), 2 branches
  (elbow sign).
* **DLS** — damped least squares (Levenberg–Marquardt) Newton iteration for any robot; one
  solution per start; :func:`ik_all` collects distinct solutions from a fixed, seeded set of starts
  (not guaranteed complete).

The canonical OPW forward map (zero pose: arm straight up along the base z axis, wrist frame
aligned with the OPW base frame) is::

    W = Rz(θ1) [a1 + c2 sin θ2 + k sin(θ2+θ3+ψ3),  b,  c1 + c2 cos θ2 + k cos(θ2+θ3+ψ3)],
    k = √(a2² + c3²),  ψ3 = atan2(a2, c3),
    R = Rz(θ1) Ry(θ2+θ3) Rz(θ4) Ry(θ5) Rz(θ6),   flange = W + c4 R e_z,

with θ = σ ⊙ (q − q*), q* the robot configuration in the OPW zero pose, and the robot's TCP pose
``T(q) = B · [R, flange] · E`` (B the OPW base frame in the robot base frame, E the rest of the tool).

At the wrist singularity (|sin θ5| < 1e-10, axes 4 and 6 aligned) the pose fixes only θ4 + θ6
(θ5 = 0) or θ4 − θ6 (θ5 = π): θ4 is kept from ``q_near`` (0 without one) and θ6 solved from the
remaining rotation Rz(θ6) = Ry(−θ5) Rz(−θ4) M. θ6 is always taken from that remaining rotation, so
the rounding θ4 carries near the singularity does not reach the pose. Every returned solution is
verified by fk (task rows, 1e-9 m / rad); a miss raises PathError.

One pose is solved in plain Python floats (the same formulas as the vectorized solver, which
serves N > 1 poses and is the reference in the tests): ``solve`` for N = 1, ``solve_one_branch``
for a path that keeps one branch, and ``ik`` for OPW arms (limit fitting and the nearest branch
in floats too, then the fk verification of the returned solution).

Units: m and rad. Poses are (4, 4) homogeneous transforms of the TCP in the robot base frame.
Unreachable poses raise :class:`~pitom.errors.PathError` saying which sub-problem failed.
"""

from __future__ import annotations

import enum
import math
import weakref
from dataclasses import dataclass

import numpy as np

from ..errors import PathError, frozen_result

TWO_PI = 2.0 * np.pi
_STRUCT_TOL = 1e-9  # geometric tolerance [m, rad] for recognising an OPW / planar structure
# |sin θ5| below which the wrist is treated as singular (θ4 taken from q_near): the pose error of any
# θ4 there is at most 2|sin θ5| ≤ 2e-10 rad, inside the 1e-9 verification below
_WRIST_SINGULAR = 1e-10
_VERIFY_TOL = 1e-9  # every returned IK solution reproduces the pose to this [m, rad] (checked by fk)


class IKMethod(enum.Enum):
    """Which solver :func:`ik` uses: the robot's analytic one if it has one (AUTO), or always DLS."""

    AUTO = "auto"
    ANALYTIC = "analytic"
    DLS = "dls"


@dataclass(frozen=True)
class OPWParameters:
    """OPW lengths [m] (Brandstötter et al. 2014), signs σ (±1) and the zero configuration q* [rad].

    ``base`` (4, 4): the OPW base frame in the robot base frame; ``tool`` (4, 4): the TCP in the
    OPW flange frame. θ_OPW = σ ⊙ (q − q*), so the per-joint offset is −σ ⊙ q*.
    """

    a1: float
    a2: float
    b: float
    c1: float
    c2: float
    c3: float
    c4: float
    sign: np.ndarray
    q_zero: np.ndarray
    base: np.ndarray
    tool: np.ndarray

    @property
    def offset(self) -> np.ndarray:
        """Per-joint zero offset δ of θ_OPW = σ ⊙ q + δ [rad]."""
        return -self.sign * self.q_zero


@frozen_result("solve the pose anew (ik_solutions)")
@dataclass(frozen=True)
class IKSolutions:
    """All solutions of one pose: ``q`` (n, dof) [rad] and the branch index of each, ``branch`` (n,)."""

    q: np.ndarray
    branch: np.ndarray


# --------------------------------------------------------------------------- small helpers
def _rz(t):
    t = np.asarray(t, dtype=float)
    c, s = np.cos(t), np.sin(t)
    R = np.zeros(t.shape + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1], R[..., 2, 2] = c, -s, s, c, 1.0
    return R


def _ry(t):
    t = np.asarray(t, dtype=float)
    c, s = np.cos(t), np.sin(t)
    R = np.zeros(t.shape + (3, 3))
    R[..., 0, 0], R[..., 0, 2], R[..., 2, 0], R[..., 2, 2], R[..., 1, 1] = c, s, -s, c, 1.0
    return R


def _inv_h(T: np.ndarray) -> np.ndarray:
    R, p = T[..., :3, :3], T[..., :3, 3]
    out = np.zeros_like(T)
    Rt = np.swapaxes(R, -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, p)
    out[..., 3, 3] = 1.0
    return out


def rotation_log(R: np.ndarray) -> np.ndarray:
    """Rotation vector r (…, 3) with R = Exp(r), |r| ≤ π [rad] (Rodrigues, robust near 0 and π)."""
    R = np.asarray(R, dtype=float)
    if R.shape == (3, 3):  # one rotation (the segment constructors'): the same formulas in plain floats
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
        t = min(max((r00 + r11 + r22 - 1.0) / 2.0, -1.0), 1.0)
        w0, w1, w2 = r21 - r12, r02 - r20, r10 - r01
        sin_t = 0.5 * math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
        if not (sin_t < 1e-7 and t < 0):  # θ ≈ π: the symmetric-part branch below
            theta = math.atan2(sin_t, t)
            scale = 0.5 + theta * theta / 12.0 if sin_t < 1e-7 else theta / (2.0 * sin_t)
            return np.array([w0 * scale, w1 * scale, w2 * scale])
    tr = np.clip((np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    w = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1)
    sin_t = 0.5 * np.linalg.norm(w, axis=-1)
    theta = np.arctan2(sin_t, tr)
    small = sin_t < 1e-7
    near_pi = small & (tr < 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(small, 0.5 + theta**2 / 12.0, theta / (2.0 * np.where(small, 1.0, sin_t)))
    r = w * scale[..., None]
    if np.any(near_pi):
        # θ ≈ π: axis from the symmetric part, R + I = 2 n nᵀ (sign of n is arbitrary here)
        idx = np.argwhere(near_pi)
        for i in map(tuple, idx):
            B = (R[i] + np.eye(3)) / 2.0
            j = int(np.argmax(np.diag(B)))
            n = B[:, j] / np.sqrt(B[j, j])
            r[i] = n * theta[i]
    return r


def rotation_exp(r: np.ndarray) -> np.ndarray:
    """Exp of rotation vectors r (…, 3) → (…, 3, 3) (Rodrigues)."""
    r = np.asarray(r, dtype=float)
    th = np.linalg.norm(r, axis=-1)
    small = th < 1e-8
    ths = np.where(small, 1.0, th)
    a = np.where(small, 1.0 - th**2 / 6.0, np.sin(th) / ths)
    b = np.where(small, 0.5 - th**2 / 24.0, (1.0 - np.cos(th)) / ths**2)
    K = np.zeros(r.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -r[..., 2], r[..., 1], -r[..., 0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = r[..., 2], -r[..., 1], r[..., 0]
    return np.eye(3) + a[..., None, None] * K + b[..., None, None] * (K @ K)


def pose_error(X_target: np.ndarray, X: np.ndarray) -> np.ndarray:
    """[p_t − p; log(R_t Rᵀ)] (…, 6) in the base frame [m, rad]: the 6-D error of X against X_target."""
    dp = X_target[..., :3, 3] - X[..., :3, 3]
    dw = rotation_log(X_target[..., :3, :3] @ np.swapaxes(X[..., :3, :3], -1, -2))
    return np.concatenate([dp, dw], -1)


def _real(x, what):
    """x as a float array of real numbers, PathError for strings, booleans, complex, objects, ragged input."""
    if isinstance(x, (str, bytes)):
        raise PathError(f"{what} must be an array of real numbers, got the string {x!r}")
    try:
        arr = np.asarray(x)
    except (TypeError, ValueError):
        raise PathError(f"{what} must be an array of real numbers, got a {type(x).__name__} "
                        "that is not a regular array") from None
    if arr.dtype.kind not in "iuf":
        raise PathError(f"{what} must be an array of real numbers, got dtype {arr.dtype}")
    return arr.astype(float)


def _pose_ok(X) -> bool:
    """True if the (4, 4) array X is a finite homogeneous pose by _check_pose's tests (plain floats)."""
    (r00, r01, r02, px), (r10, r11, r12, py), (r20, r21, r22, pz), last = X.tolist()
    if not all(map(math.isfinite, (r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz, *last))):
        return False
    gram = (  # RᵀR − I, entry by entry
        r00 * r00 + r10 * r10 + r20 * r20 - 1.0, r00 * r01 + r10 * r11 + r20 * r21, r00 * r02 + r10 * r12 + r20 * r22,
        r01 * r01 + r11 * r11 + r21 * r21 - 1.0, r01 * r02 + r11 * r12 + r21 * r22,
        r02 * r02 + r12 * r12 + r22 * r22 - 1.0,
    )
    det = r00 * (r11 * r22 - r12 * r21) - r01 * (r10 * r22 - r12 * r20) + r02 * (r10 * r21 - r11 * r20)
    return (max(map(abs, gram)) <= 1e-9 and det >= 0 and abs(last[0]) <= 1e-12 and abs(last[1]) <= 1e-12
            and abs(last[2]) <= 1e-12 and abs(last[3] - 1.0) <= 1e-12)


def _check_pose(X, what="X") -> np.ndarray:
    X = _real(X, what)
    if X.shape == (4, 4) and _pose_ok(X):
        return X
    if X.shape[-2:] != (4, 4) or X.ndim > 3:
        raise PathError(f"{what} must be a (4, 4) homogeneous pose or (N, 4, 4), got shape {X.shape}")
    if not np.all(np.isfinite(X)):
        raise PathError(f"{what} has non-finite entries (NaN/inf); pass a finite (4, 4) pose")
    R = X[..., :3, :3]
    with np.errstate(over="ignore", invalid="ignore"):  # huge entries: orth is inf or NaN, refused below
        orth = np.abs(np.swapaxes(R, -1, -2) @ R - np.eye(3)).max()
        det_negative = np.any(np.linalg.det(R) < 0)
    if not orth <= 1e-9 or det_negative:
        raise PathError(f"{what}: rotation part is not a proper rotation (|RᵀR − I| = {orth:.2e}); re-orthonormalise it")
    if np.abs(X[..., 3, :] - np.array([0.0, 0.0, 0.0, 1.0])).max() > 1e-12:
        raise PathError(f"{what}: last row must be [0, 0, 0, 1]")
    return X


def _axes(robot, q):
    """Joint axis directions w (dof, 3) and one point on each axis o (dof, 3) at q, base frame."""
    J = robot.jacobian(q)
    T = robot.fk(q)
    w = J[3:].T
    v = J[:3].T
    norms = np.linalg.norm(w, axis=1)
    if np.any(np.abs(norms - 1.0) > 1e-9):
        return None, None, T
    o = T[:3, 3] + np.cross(w, v)  # v = w × (p − o)  ⇒  o = p + w × v (foot of the perpendicular)
    return w, o, T


def _align_angle(axis, v, target):
    """Angle φ about unit ``axis`` that turns v onto target (both ⟂ axis; Paden–Kahan subproblem 1)."""
    return float(np.arctan2(axis @ np.cross(v, target), v @ target))


def _wrap(x):
    return (np.asarray(x) + np.pi) % TWO_PI - np.pi


# --------------------------------------------------------------------------- solvers
class _OPWSolver:
    kind = "opw"
    n_branches = 8
    task_rows = (0, 1, 2, 3, 4, 5)

    def __init__(self, p: OPWParameters):
        self.p = p
        self.k = float(np.hypot(p.a2, p.c3))
        self.psi3 = float(np.arctan2(p.a2, p.c3))
        self.base_inv = _inv_h(p.base)
        self.tool_inv = _inv_h(p.tool)
        self._sign_list, self._q_zero_list = [float(x) for x in p.sign], [float(x) for x in p.q_zero]

    # canonical forward map, used by the fit check and the tests
    def fk_theta(self, th):
        p = self.p
        th = np.atleast_2d(th)
        t1, t2, t3, t4, t5, t6 = th.T
        x1 = p.a1 + p.c2 * np.sin(t2) + self.k * np.sin(t2 + t3 + self.psi3)
        z1 = p.c1 + p.c2 * np.cos(t2) + self.k * np.cos(t2 + t3 + self.psi3)
        W = np.einsum("nij,nj->ni", _rz(t1), np.stack([x1, np.full_like(x1, p.b), z1], -1))
        R = _rz(t1) @ _ry(t2 + t3) @ _rz(t4) @ _ry(t5) @ _rz(t6)
        T = np.zeros((th.shape[0], 4, 4))
        T[:, :3, :3] = R
        T[:, :3, 3] = W + p.c4 * R[:, :, 2]
        T[:, 3, 3] = 1.0
        return p.base @ T @ p.tool

    def theta_of(self, q):
        return self.p.sign * (np.asarray(q) - self.p.q_zero)

    def q_of(self, th):
        return self.p.sign * th + self.p.q_zero

    def _wrist_ref(self, q_ref, n):
        """(θ4 (N,), wrist sign (N,)) of q_ref kept at the wrist singularity (θ4 = 0, + without q_ref)."""
        if q_ref is None:
            return np.zeros(n), np.ones(n)
        th_ref = self.theta_of(np.broadcast_to(q_ref, (n, 6)))
        return th_ref[:, 3], np.where(np.sin(th_ref[:, 4]) < 0, -1.0, 1.0)

    def solve(self, X, q_ref=None):
        """X (N, 4, 4) → q (N, 8, 6) (NaN where a branch does not exist), valid (N, 8), why (N, 8) codes.

        q_ref (N, 6) or None: configurations whose θ4 is kept where the wrist is singular
        (|sin θ5| < ``_WRIST_SINGULAR``), where only θ4 ± θ6 is fixed by the pose (θ4 = 0 without q_ref).
        One pose (N = 1) is solved in plain floats (:meth:`_solve_one`), more poses vectorized.
        """
        return self._solve(X, q_ref, range(8))

    def solve_branch(self, X, branch, q_ref=None):
        """Only branch ``branch`` of :meth:`solve`: q (N, 6) (NaN where it does not exist), valid (N,), why (N,)."""
        q, valid, why = self._solve(X, q_ref, (int(branch),))
        return q[:, 0], valid[:, 0], why[:, 0]

    def _solve(self, X, q_ref, branches):
        n = X.shape[0]
        if n == 1:
            if q_ref is None:
                t4_ref, w_ref = 0.0, 1.0
            else:
                p = self.p
                qr = np.reshape(q_ref, 6)
                t4_ref = float(p.sign[3] * (qr[3] - p.q_zero[3]))
                w_ref = -1.0 if math.sin(float(p.sign[4] * (qr[4] - p.q_zero[4]))) < 0 else 1.0
            return self._solve_one(self.base_inv @ X[0] @ self.tool_inv, t4_ref, w_ref, branches)
        t4_ref, w_ref = self._wrist_ref(q_ref, n)
        T = self.base_inv @ X @ self.tool_inv
        p = self.p
        R = T[:, :3, :3]
        W = T[:, :3, 3] - p.c4 * R[:, :, 2]
        wx, wy, wz = W.T
        out = np.full((n, len(branches), 6), np.nan)
        why = np.zeros((n, len(branches)), dtype=int)  # 0 ok, 1 shoulder (joint 1), 3 elbow reach (joints 2/3)
        disc = wx**2 + wy**2 - p.b**2
        col = {b: i for i, b in enumerate(branches)}
        for si, sh in enumerate((1.0, -1.0)):
            if not any(4 * si <= b < 4 * si + 4 for b in branches):
                continue
            with np.errstate(invalid="ignore"):
                X1 = sh * np.sqrt(disc)
            t1 = np.arctan2(wy, wx) - np.arctan2(p.b, X1)
            xx, zz = X1 - p.a1, wz - p.c1
            D = (xx**2 + zz**2 - p.c2**2 - self.k**2) / (2.0 * p.c2 * self.k)
            # |D| ≤ 1 + 1e-12 is reachable; the clip only removes rounding beyond ±1
            D_ok = np.abs(D) <= 1.0 + 1e-12
            Dc = np.clip(D, -1.0, 1.0)
            for ei, el in enumerate((1.0, -1.0)):
                if not any(4 * si + 2 * ei + wi in col for wi in (0, 1)):
                    continue
                phi = el * np.arccos(Dc)  # φ = θ3 + ψ3, law of cosines in the arm plane
                t3 = phi - self.psi3
                A = p.c2 + self.k * np.cos(phi)
                Bk = self.k * np.sin(phi)
                t2 = np.arctan2(xx, zz) - np.arctan2(Bk, A)
                M = np.swapaxes(_rz(t1) @ _ry(t2 + t3), -1, -2) @ R  # = Rz(θ4) Ry(θ5) Rz(θ6), ZYZ
                s5 = np.hypot(M[:, 0, 2], M[:, 1, 2])
                singular = s5 < _WRIST_SINGULAR
                for wi, wr in enumerate((1.0, -1.0)):
                    b = 4 * si + 2 * ei + wi
                    if b not in col:
                        continue
                    t5 = np.arctan2(wr * s5, M[:, 2, 2])
                    # θ4 from the third column of M = (cos θ4 sin θ5, sin θ4 sin θ5, cos θ5); at the wrist
                    # singularity that column is ±e_z and θ4 is free: keep q_ref's on its wrist branch
                    # (the other branch is the same configuration flipped, θ4 + π)
                    t4_sing = t4_ref + np.where(w_ref == wr, 0.0, np.pi)
                    t4 = np.where(singular, t4_sing, np.arctan2(wr * M[:, 1, 2], wr * M[:, 0, 2]))
                    # θ6 from the remaining rotation Rz(θ6) = Ry(−θ5) Rz(−θ4) M, so R is met exactly
                    # whatever rounding θ4 carries (near θ5 = 0 only θ4 + θ6 is well determined);
                    # first column of that product written out
                    c4, s4, c5, sn5 = np.cos(t4), np.sin(t4), np.cos(t5), np.sin(t5)
                    n00 = c5 * (c4 * M[:, 0, 0] + s4 * M[:, 1, 0]) - sn5 * M[:, 2, 0]
                    n10 = c4 * M[:, 1, 0] - s4 * M[:, 0, 0]
                    t6 = np.arctan2(n10, n00)
                    th = np.stack([t1, t2, t3, t4, t5, t6], -1)
                    ok = (disc >= 0) & D_ok
                    out[:, col[b]] = np.where(ok[:, None], self.q_of(_wrap(th)), np.nan)
                    why[:, col[b]] = np.where(disc < 0, 1, np.where(D_ok, 0, 3))
        return out, why == 0, why

    def _solve_one(self, T, t4_ref, w_ref, branches):
        """:meth:`solve` for one pose T (OPW frame, (4, 4)) as arrays q (1, nb, 6), valid (1, nb), why (1, nb)."""
        q, why = self._solve_lists(T, t4_ref, w_ref, branches)
        why = np.array(why)[None]
        return np.array(q)[None], why == 0, why

    def solve_one_branch(self, X, branch, q_ref):
        """One pose X (4, 4) on one branch, θ4 from q_ref (6,) at the wrist singularity, in plain
        floats: (q (6,), 0) with q shifted by 2π per joint to the representation nearest q_ref, or
        (None, why code) if the branch does not exist."""
        sg, qz = self._sign_list, self._q_zero_list
        qr = q_ref.tolist()
        t4_ref = sg[3] * (qr[3] - qz[3])
        w_ref = -1.0 if math.sin(sg[4] * (qr[4] - qz[4])) < 0 else 1.0
        q, why = self._solve_lists(self.base_inv @ X @ self.tool_inv, t4_ref, w_ref, (branch,))
        if why[0]:
            return None, why[0]
        return np.array([x + TWO_PI * round((r - x) / TWO_PI) for x, r in zip(q[0], qr)]), 0

    def _solve_lists(self, T, t4_ref, w_ref, branches):
        """The OPW solution of one pose T (OPW frame, (4, 4)) in plain floats — the formulas of
        :meth:`_solve`, a few µs instead of ~100 numpy calls: q (list of nb lists of 6), why (nb,)."""
        p, k, psi3, pi = self.p, self.k, self.psi3, math.pi
        (r00, r01, r02, px), (r10, r11, r12, py), (r20, r21, r22, pz) = T[:3].tolist()
        wx, wy, wz = px - p.c4 * r02, py - p.c4 * r12, pz - p.c4 * r22
        nb = len(branches)
        col = [-1] * 8
        for i, b in enumerate(branches):
            col[b] = i
        q = [[math.nan] * 6] * nb
        why = [0] * nb
        (g1, g2, g3, g4, g5, g6), (z1, z2, z3, z4, z5, z6) = self._sign_list, self._q_zero_list
        disc = wx * wx + wy * wy - p.b * p.b
        if disc < 0:
            why = [1] * nb
        else:
            atw, sq = math.atan2(wy, wx), math.sqrt(disc)
            for si, X1 in ((0, sq), (1, -sq)):
                if max(col[4 * si : 4 * si + 4]) < 0:
                    continue
                t1 = atw - math.atan2(p.b, X1)
                xx, zz = X1 - p.a1, wz - p.c1
                D = (xx * xx + zz * zz - p.c2 * p.c2 - k * k) / (2.0 * p.c2 * k)
                if not abs(D) <= 1.0 + 1e-12:  # |D| ≤ 1 + 1e-12 is reachable, the clip removes rounding
                    for c in col[4 * si : 4 * si + 4]:
                        if c >= 0:
                            why[c] = 3
                    continue
                acos_d = math.acos(min(max(D, -1.0), 1.0))
                q1 = g1 * ((t1 + pi) % TWO_PI - pi) + z1  # q = σ ⊙ wrap(θ) + q*, wrap as _wrap
                ct1, st1 = math.cos(t1), math.sin(t1)
                a0, a2 = ct1 * r00 + st1 * r10, ct1 * r02 + st1 * r12  # row 0 of Rz(θ1)ᵀR, columns 0 and 2
                m10, m12 = ct1 * r10 - st1 * r00, ct1 * r12 - st1 * r02  # row 1
                at_xz = math.atan2(xx, zz)
                for ei, phi in ((0, acos_d), (1, -acos_d)):  # φ = θ3 + ψ3, law of cosines in the arm plane
                    b0 = 4 * si + 2 * ei
                    if col[b0] < 0 and col[b0 + 1] < 0:
                        continue
                    t3 = phi - psi3
                    t2 = at_xz - math.atan2(k * math.sin(phi), p.c2 + k * math.cos(phi))
                    c23, s23 = math.cos(t2 + t3), math.sin(t2 + t3)
                    # M = (Rz(θ1) Ry(θ2+θ3))ᵀ R = Rz(θ4) Ry(θ5) Rz(θ6) (ZYZ), the entries used below
                    m00, m02 = c23 * a0 - s23 * r20, c23 * a2 - s23 * r22
                    m20, m22 = s23 * a0 + c23 * r20, s23 * a2 + c23 * r22
                    s5 = math.hypot(m02, m12)
                    q2 = g2 * ((t2 + pi) % TWO_PI - pi) + z2
                    q3 = g3 * ((t3 + pi) % TWO_PI - pi) + z3
                    for wi, wr in ((0, 1.0), (1, -1.0)):
                        c = col[b0 + wi]
                        if c < 0:
                            continue
                        t5 = math.atan2(wr * s5, m22)
                        if s5 < _WRIST_SINGULAR:  # θ4 free: q_ref's on its wrist branch, else flipped by π
                            t4 = t4_ref + (0.0 if w_ref == wr else pi)
                        else:
                            t4 = math.atan2(wr * m12, wr * m02)
                        # θ6 from Rz(θ6) = Ry(−θ5) Rz(−θ4) M (first column), so R is met exactly
                        c4, s4 = math.cos(t4), math.sin(t4)
                        t6 = math.atan2(c4 * m10 - s4 * m00, math.cos(t5) * (c4 * m00 + s4 * m10) - math.sin(t5) * m20)
                        q[c] = [q1, q2, q3, g4 * ((t4 + pi) % TWO_PI - pi) + z4,
                                g5 * ((t5 + pi) % TWO_PI - pi) + z5, g6 * ((t6 + pi) % TWO_PI - pi) + z6]
        return q, why

    def branch_and_margin(self, q):
        """Branch index (N,), relative singularity margins (N, 3) for (shoulder, elbow, wrist)."""
        th = self.theta_of(np.atleast_2d(q))
        t2, t3, t5 = th[:, 1], th[:, 2], th[:, 4]
        p = self.p
        X1 = p.a1 + p.c2 * np.sin(t2) + self.k * np.sin(t2 + t3 + self.psi3)
        se = np.sin(t3 + self.psi3)
        sw = np.sin(t5)
        branch = 4 * (X1 < 0) + 2 * (se < 0) + (sw < 0)
        margins = np.stack([np.abs(X1) / (abs(p.c2) + self.k), np.abs(se), np.abs(sw)], -1)
        return branch.astype(int), margins

    margin_joints = (0, 2, 4)  # joints named by the shoulder, elbow and wrist singularities
    margin_names = (
        "shoulder singularity: wrist centre on the axis of joint 1",
        "elbow singularity: arm stretched or folded (joint 3)",
        "wrist singularity: joint 5 at 0 (axes 4 and 6 aligned)",
    )
    why_text = {
        1: "the wrist centre is closer to axis 1 than the shoulder offset b (joint 1)",
        3: "the wrist centre is out of reach of the upper arm and forearm (joints 2, 3)",
    }


class _Planar2RSolver:
    """Two parallel revolute axes; the task is the TCP position in the plane ⟂ the axes.

    A pose's rotation is not solved (the arm's rotation at a position is fixed by q₁ + q₂): the IK of a
    (4, 4) pose reaches its position; the motion stage reports a target rotation the arm then misses
    (``orientation_ignored`` events, pitom.motion)."""

    kind = "planar2r"
    n_branches = 2
    margin_joints = (1,)
    margin_names = ("elbow singularity: arm stretched or folded (joint 2)",)
    why_text = {3: "the point is out of reach of the two links (joints 1, 2)", 4: "the point is off the robot's plane"}

    def __init__(self, robot):
        w, o, T = _axes(robot, np.zeros(2))
        n = w[0]
        self.sign = np.array([1.0, float(np.sign(w[1] @ n))])
        # in-plane frame (e1, e2, n); axis 1 through o1
        e1 = np.array([1.0, 0.0, 0.0]) - n * n[0]
        if np.linalg.norm(e1) < 0.5:
            e1 = np.array([0.0, 1.0, 0.0]) - n * n[1]
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(n, e1)
        self.frame = np.stack([e1, e2, n])  # rows
        self.origin = o[0]
        p = T[:3, 3]
        self.height = float((p - self.origin) @ n)
        r1 = self.frame[:2] @ (o[1] - o[0])
        r2 = self.frame[:2] @ (p - o[1])
        self.l1, self.l2 = float(np.linalg.norm(r1)), float(np.linalg.norm(r2))
        self.phi1 = float(np.arctan2(r1[1], r1[0]))
        self.phi2 = float(np.arctan2(r2[1], r2[0])) - self.phi1
        self.task_rows = tuple(int(i) for i in np.argmax(np.abs(self.frame[:2]), axis=1))
        self._sign2 = float(self.sign[1])

    def local(self, P):
        d = P - self.origin
        return d @ self.frame.T

    def solve(self, X, q_ref=None):
        P = X[:, :3, 3]
        loc = self.local(P)
        x, y, z = loc.T
        n = X.shape[0]
        out = np.full((n, 2, 2), np.nan)
        why = np.zeros((n, 2), dtype=int)
        D = (x**2 + y**2 - self.l1**2 - self.l2**2) / (2 * self.l1 * self.l2)
        D_ok = np.abs(D) <= 1.0 + 1e-12
        in_plane = np.abs(z - self.height) <= 1e-9
        for b, el in enumerate((1.0, -1.0)):
            t2 = el * np.arccos(np.clip(D, -1, 1))
            t1 = np.arctan2(y, x) - np.arctan2(self.l2 * np.sin(t2), self.l1 + self.l2 * np.cos(t2))
            q1 = t1 - self.phi1
            q2 = self.sign[1] * (t2 - self.phi2)
            ok = D_ok & in_plane
            out[:, b] = np.where(ok[:, None], _wrap(np.stack([q1, q2], -1)), np.nan)
            why[:, b] = np.where(~in_plane, 4, np.where(D_ok, 0, 3))
        return out, why == 0, why

    def solve_one_branch(self, X, branch, q_ref):
        """:meth:`solve` for one pose X (4, 4) and one branch in plain floats: (q (2,), 0) shifted by
        2π per joint to the representation nearest q_ref (2,), or (None, why code)."""
        (x, y, z) = ((X[:3, 3] - self.origin) @ self.frame.T).tolist()
        l1, l2 = self.l1, self.l2
        D = (x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2)
        if not abs(z - self.height) <= 1e-9:
            return None, 4
        if not abs(D) <= 1.0 + 1e-12:
            return None, 3
        t2 = (1.0 if branch == 0 else -1.0) * math.acos(min(max(D, -1.0), 1.0))
        t1 = math.atan2(y, x) - math.atan2(l2 * math.sin(t2), l1 + l2 * math.cos(t2))
        pi, qr = math.pi, q_ref.tolist()
        q = ((t1 - self.phi1 + pi) % TWO_PI - pi, (self._sign2 * (t2 - self.phi2) + pi) % TWO_PI - pi)
        return np.array([v + TWO_PI * round((r - v) / TWO_PI) for v, r in zip(q, qr)]), 0

    def branch_and_margin(self, q):
        q = np.atleast_2d(q)
        t2 = self.sign[1] * q[:, 1] + self.phi2
        s = np.sin(t2)
        return (s < 0).astype(int), np.abs(s)[:, None]


class _DLSSolver:
    """Levenberg–Marquardt (damped least squares) on the task rows of the 6-D pose error."""

    kind = "dls"
    n_branches = 1
    margin_joints = ()
    margin_names = ()
    why_text = {}

    def __init__(self, robot, task_rows):
        # a weak reference: the solver lives in _SOLVERS, keyed weakly by this robot, so a strong one would keep
        # every robot a DLS solver was built for alive
        self._robot = weakref.ref(robot)
        self.task_rows = tuple(task_rows)

    @property
    def robot(self):
        return self._robot()

    def __reduce__(self):  # (the weak reference does not pickle: the same solver of the same robot)
        return _DLSSolver, (self._robot(), self.task_rows)

    def newton(self, X, q0, tol=1e-13, max_iter=200):
        """Solve fk(q) = X on the task rows from q0; returns (q, converged, residual)."""
        r = self.robot
        rows = list(self.task_rows)
        q = np.array(q0, dtype=float)
        lam2 = 1e-2
        err = pose_error(X, r.fk(q))[rows]
        e = float(np.linalg.norm(err))
        for _ in range(max_iter):
            if e < tol:
                return q, True, e
            J = r.jacobian(q)[rows]
            # damped least squares step Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e, λ adapted (Levenberg–Marquardt)
            dq = J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(len(rows)), err)
            step = np.linalg.norm(dq)
            if step > 0.5:
                dq *= 0.5 / step
            q_new = q + dq
            err_new = pose_error(X, r.fk(q_new))[rows]
            e_new = float(np.linalg.norm(err_new))
            if e_new < e:
                q, err, e = q_new, err_new, e_new
                lam2 = max(lam2 / 10.0, 1e-14)
            else:
                lam2 = min(lam2 * 10.0, 1e4)
                if lam2 >= 1e4:
                    break
        return q, e < tol, e

    def solve_many(self, X, robot, n_starts=24, seed=0):
        rng = np.random.default_rng(seed)
        lo, hi = robot.limits.q_min, robot.limits.q_max
        lo = np.maximum(lo, -np.pi)
        hi = np.minimum(hi, np.pi)
        sols = []
        for q0 in rng.uniform(lo, hi, size=(n_starts, robot.dof)):
            q, ok, _ = self.newton(X, q0)
            if not ok:
                continue
            q = _wrap(q)
            if not any(np.abs(_wrap(q - s)).max() < 1e-6 for s in sols):
                sols.append(q)
        return sols


_SOLVERS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _fit_opw(robot) -> OPWParameters | None:
    """Fit OPW parameters from the robot's joint axes; None if the arm is not ortho-parallel + spherical wrist."""
    if robot.dof != 6:
        return None
    tol = _STRUCT_TOL
    q = np.zeros(6)
    w, o, T = _axes(robot, q)
    if w is None:
        return None
    # structure: 1 ⟂ 2, 2 ∥ 3, 3 ⟂ 4, 4 ⟂ 5, 5 ⟂ 6, axes 4, 5, 6 through one point
    if abs(w[0] @ w[1]) > tol or np.linalg.norm(np.cross(w[1], w[2])) > tol:
        return None
    if abs(w[2] @ w[3]) > tol or abs(w[3] @ w[4]) > tol or abs(w[4] @ w[5]) > tol:
        return None

    def wrist_centre(w, o):
        A = np.zeros((3, 3))
        rhs = np.zeros(3)
        for i in (3, 4, 5):
            P = np.eye(3) - np.outer(w[i], w[i])
            A += P
            rhs += P @ o[i]
        c = np.linalg.solve(A, rhs)
        res = max(np.linalg.norm((np.eye(3) - np.outer(w[i], w[i])) @ (c - o[i])) for i in (3, 4, 5))
        return c, res

    try:
        _, res = wrist_centre(w, o)
    except np.linalg.LinAlgError:
        return None
    if res > tol:
        return None
    z_b, y_b = w[0], w[1]
    x_b = np.cross(y_b, z_b)
    # q2*: the common normal from axis 2 to axis 3 along +z_B (arm straight up)
    n23 = (o[2] - o[1]) - ((o[2] - o[1]) @ w[1]) * w[1]
    c2 = float(np.linalg.norm(n23))
    if c2 < tol:
        return None
    q[1] += _align_angle(w[1], n23, z_b)
    w, o, T = _axes(robot, q)
    # q3*: axis 4 ∥ z_B, choosing the side with the wrist centre above axis 3 (c3 ≥ 0)
    best = None
    for target in (z_b, -z_b):
        qq = q.copy()
        qq[2] += _align_angle(w[2], w[3], target)
        ww, oo, _ = _axes(robot, qq)
        c, _ = wrist_centre(ww, oo)
        rel = c - oo[2]
        key = (rel @ z_b, rel @ x_b)
        if best is None or key > best[0]:
            best = (key, qq)
    q = best[1]
    w, o, T = _axes(robot, q)
    # q4*: axis 5 ∥ +y_B; q5*: axis 6 ∥ +z_B
    q[3] += _align_angle(w[3], w[4], y_b)
    w, o, T = _axes(robot, q)
    q[4] += _align_angle(w[4], w[5], z_b)
    w, o, T = _axes(robot, q)
    Wc, _ = wrist_centre(w, o)
    sign = np.array([1.0, 1.0, np.sign(w[2] @ y_b), np.sign(w[3] @ z_b), np.sign(w[4] @ y_b), np.sign(w[5] @ z_b)])
    # base origin: the point of axis 1 nearest the robot base origin
    o1 = o[0] + ((np.zeros(3) - o[0]) @ z_b) * z_b
    B = np.eye(4)
    B[:3, :3] = np.stack([x_b, y_b, z_b], 1)
    B[:3, 3] = o1
    Binv = _inv_h(B)

    def loc(pt):
        return Binv[:3, :3] @ pt + Binv[:3, 3]

    o2, o3, Wl = loc(o[1]), loc(o[2]), loc(Wc)
    a1, c1 = float(o2[0]), float(o2[2])
    c2 = float(o3[2] - o2[2])
    a2 = float(Wl[0] - a1)
    b = float(Wl[1])
    c3 = float(Wl[2] - c1 - c2)
    p_tcp = T[:3, 3]
    c4 = float((p_tcp - Wc) @ w[5])
    M = np.eye(4)
    M[:3, 3] = [a1 + a2, b, c1 + c2 + c3 + c4]
    E = _inv_h(M) @ Binv @ T
    params = OPWParameters(a1, a2, b, c1, c2, c3, c4, sign, q.copy(), B, E)
    # verify on seeded random configurations: the fit must reproduce fk to 1e-10 m / rad
    solver = _OPWSolver(params)
    Q = np.random.default_rng(12345).uniform(-np.pi, np.pi, size=(16, 6))
    Tf = robot.fk(Q)
    To = solver.fk_theta(solver.theta_of(Q))
    if np.abs(Tf - To).max() > 1e-10:
        return None
    return params


def _planar_ok(robot) -> bool:
    if robot.dof != 2:
        return False
    w, o, _ = _axes(robot, np.zeros(2))
    return w is not None and np.linalg.norm(np.cross(w[0], w[1])) <= _STRUCT_TOL


def _task_rows_for(robot):
    if robot.dof == 6:
        return (0, 1, 2, 3, 4, 5)
    if _planar_ok(robot):
        return _Planar2RSolver(robot).task_rows
    raise PathError(
        f"{robot.name}: Cartesian poses need a 6-DOF arm or a planar 2R arm (this one has {robot.dof} joints); "
        "use joint-space segments"
    )


def solver_for(robot, method: IKMethod = IKMethod.AUTO):
    """The (cached) IK solver of ``robot``; ``kind`` is 'opw', 'planar2r' or 'dls'."""
    method = IKMethod(method)
    cache = _SOLVERS.setdefault(robot, {})
    if method in cache:
        return cache[method]
    solver = None
    if method in (IKMethod.AUTO, IKMethod.ANALYTIC):
        params = _fit_opw(robot)
        if params is not None:
            solver = _OPWSolver(params)
        elif _planar_ok(robot):
            solver = _Planar2RSolver(robot)
        elif method is IKMethod.ANALYTIC:
            raise PathError(
                f"{robot.name}: no analytic inverse kinematics (not an ortho-parallel arm with a spherical wrist, "
                "not a planar 2R arm); use method=IKMethod.DLS"
            )
    if solver is None:
        solver = _DLSSolver(robot, _task_rows_for(robot))
    cache[method] = solver
    return solver


def opw_parameters(robot) -> OPWParameters:
    """The OPW parameters fitted from ``robot``'s joint axes; PathError if the arm is not of that class."""
    s = solver_for(robot, IKMethod.AUTO)
    if s.kind != "opw":
        raise PathError(f"{robot.name}: not an ortho-parallel arm with a spherical wrist")
    return s.p


# --------------------------------------------------------------------------- public functions
def _as_pose(robot, X, solver) -> np.ndarray:
    X = _real(X, "X")
    if solver.kind == "planar2r" and X.shape == (3,):
        if not np.all(np.isfinite(X)):
            raise PathError("X has non-finite entries (NaN/inf); pass a finite position")
        T = np.eye(4)
        T[:3, 3] = X
        return T
    if solver.kind == "planar2r":
        if X.shape != (4, 4) or not np.all(np.isfinite(X)):
            raise PathError(f"X must be a finite (4, 4) pose or a (3,) position for {robot.name}, got shape {X.shape}")
        return X
    X = _check_pose(X)
    if X.ndim != 2:  # (_check_pose takes a stack (N, 4, 4) too; the solvers take one pose)
        raise PathError(f"X must be one (4, 4) pose, got a stack of shape {X.shape}; solve the poses one by one")
    return X


_DK = TWO_PI * np.arange(-2.0, 3.0)  # the 2π shifts _fit_limits tries, in this order


def _fit_limits(robot, q, q_ref=None):
    """Shift each joint by multiples of 2π: into the limits and closest to q_ref (or to 0).

    Returns (q, ok, bad_joint) where ok is False when some joint has no representation in range
    (bad_joint: the first such joint, −1 where ok). Ties go to the most negative shift.
    """
    lo, hi = robot.limits.q_min, robot.limits.q_max
    ref = np.zeros_like(q) if q_ref is None else q_ref
    cand = q + TWO_PI * np.round((ref - q) / TWO_PI)
    # usual case: every joint's nearest representation is inside its range and strictly nearer than
    # π, so no other shift can tie or win — the general search below would return cand itself
    if np.all((cand >= lo - 1e-12) & (cand <= hi + 1e-12) & (np.abs(cand - ref) < np.pi)):
        shape = q.shape[:-1]
        return cand, np.ones(shape, dtype=bool), np.full(shape, -1)
    c = cand[..., None] + _DK  # (..., dof, 5)
    inside = (c >= lo[:, None] - 1e-12) & (c <= hi[:, None] + 1e-12)
    d = np.where(inside, np.abs(c - ref[..., None]), np.inf)
    best = cand + _DK[np.argmin(d, axis=-1)]  # = c at the nearest shift, bit for bit
    miss = ~inside.any(axis=-1)
    out = np.where(miss, cand, best)
    ok = ~miss.any(axis=-1)
    bad = np.where(ok, -1, np.argmax(miss, axis=-1))
    return out, ok, bad


def _pose_residual(X_target, X, rows) -> float:
    """max |pose_error(X_target, X)[rows]| [m, rad] for one pair of (4, 4) poses, in plain floats.

    The same Rodrigues logarithm as :func:`rotation_log` (near θ = π it is called itself).
    """
    (t00, t01, t02, tx), (t10, t11, t12, ty), (t20, t21, t22, tz), _ = X_target.tolist()
    (x00, x01, x02, xx), (x10, x11, x12, xy), (x20, x21, x22, xz), _ = X.tolist()
    # E = R_t Rᵀ: E_ij = row i of R_t · row j of R
    e00 = t00 * x00 + t01 * x01 + t02 * x02
    e11 = t10 * x10 + t11 * x11 + t12 * x12
    e22 = t20 * x20 + t21 * x21 + t22 * x22
    w0 = (t20 * x10 + t21 * x11 + t22 * x12) - (t10 * x20 + t11 * x21 + t12 * x22)  # E21 − E12
    w1 = (t00 * x20 + t01 * x21 + t02 * x22) - (t20 * x00 + t21 * x01 + t22 * x02)  # E02 − E20
    w2 = (t10 * x00 + t11 * x01 + t12 * x02) - (t00 * x10 + t01 * x11 + t02 * x12)  # E10 − E01
    tr = min(max((e00 + e11 + e22 - 1.0) / 2.0, -1.0), 1.0)
    sin_t = 0.5 * math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    theta = math.atan2(sin_t, tr)
    if sin_t < 1e-7 and tr < 0:  # θ ≈ π: the general function's symmetric-part branch
        r = rotation_log(X_target[:3, :3] @ X[:3, :3].T).tolist()
    else:
        scale = 0.5 + theta * theta / 12.0 if sin_t < 1e-7 else theta / (2.0 * sin_t)
        r = [w0 * scale, w1 * scale, w2 * scale]
    err = (tx - xx, ty - xy, tz - xz, *r)
    return max(abs(err[i]) for i in rows)


def _verify(robot, solver, T, qs, what):
    """Raise PathError unless fk(q) reproduces T on the task rows to _VERIFY_TOL for every row of qs."""
    rows = solver.task_rows
    if qs.shape[0] == 1:
        k, worst = 0, [_pose_residual(T, robot.fk(qs[0]), rows)]
    else:
        worst = np.abs(pose_error(T, robot.fk(qs))[..., list(rows)]).max(axis=-1)
        k = int(np.argmax(worst))
    if not worst[k] <= _VERIFY_TOL:
        raise PathError(
            f"{robot.name}: {what} {k} misses the pose (fk residual {worst[k]:.2e} m/rad > {_VERIFY_TOL:g}); "
            "the pose is numerically degenerate for the solver — move the target slightly"
        )


def ik_solutions(robot, X, *, within_limits: bool = True, method: IKMethod = IKMethod.AUTO) -> IKSolutions:
    """Every inverse-kinematics solution of the TCP pose X [(4, 4), base frame, m] with its branch index.

    Analytic solvers return one solution per existing branch (each joint wrapped into its range,
    the representation nearest 0); the DLS solver returns the distinct solutions found from a
    fixed seeded set of starts, with branch −1. Raises PathError when the pose is unreachable.
    """
    solver = solver_for(robot, method)
    T = _as_pose(robot, X, solver)
    if solver.kind == "dls":
        sols = solver.solve_many(T, robot)
        if within_limits and sols:
            fitted = [_fit_limits(robot, s) for s in sols]
            sols = [f[0] for f in fitted if f[1]]
        if not sols:
            raise PathError(f"{robot.name}: no inverse-kinematics solution found for the pose (DLS from 24 starts); "
                            "move the target into the workspace")
        sols = np.array(sols)
        _verify(robot, solver, T, sols, "IK solution")
        return IKSolutions(sols, np.full(len(sols), -1))
    q, valid, why = solver.solve(T[None], None)
    q, valid, why = q[0], valid[0], why[0]
    if not np.any(valid):
        reason = solver.why_text.get(int(why.max()), "unreachable")
        raise PathError(f"{robot.name}: pose unreachable: {reason}; move the target into the workspace")
    branches = np.flatnonzero(valid)
    qs = q[branches]
    if within_limits:
        qs, ok, bad = _fit_limits(robot, qs)
        if not np.any(ok):
            j = int(bad[0])
            raise PathError(
                f"{robot.name}: pose reachable only outside the joint range (joint {j + 1} would be "
                f"{qs[0, j]:.4f} rad, range [{robot.limits.q_min[j]:.4f}, {robot.limits.q_max[j]:.4f}]); move the target"
            )
        qs, branches = qs[ok], branches[ok]
    _verify(robot, solver, T, qs, "IK solution")
    return IKSolutions(qs, branches.astype(int))


def ik_all(robot, X, *, within_limits: bool = True, method: IKMethod = IKMethod.AUTO) -> np.ndarray:
    """All IK solutions of pose X, shape (n_branches, dof) [rad]; see :func:`ik_solutions`."""
    return ik_solutions(robot, X, within_limits=within_limits, method=method).q


def ik(robot, X, q_near, *, within_limits: bool = True, method: IKMethod = IKMethod.AUTO) -> np.ndarray:
    """The IK solution of pose X closest to q_near (Euclidean in joint space), shape (dof,) [rad].

    For analytic solvers every branch is considered and each joint shifted by multiples of 2π to
    be nearest q_near within its range; the DLS solver iterates from q_near. PathError if none.
    """
    solver = solver_for(robot, method)
    q_near = _real(q_near, "q_near")
    if q_near.shape != (robot.dof,) or not np.all(np.isfinite(q_near)):
        raise PathError(f"q_near must be a finite array of shape ({robot.dof},), got {q_near.shape}")
    T = _as_pose(robot, X, solver)
    if solver.kind == "dls":
        q, ok, e = solver.newton(T, q_near)
        if not ok:
            raise PathError(
                f"{robot.name}: damped least squares did not reach the pose from q_near (residual {e:.2e}); "
                "the pose is unreachable or q_near is too far from a solution"
            )
        if within_limits:
            q, inside, bad = _fit_limits(robot, q, q_near)
            if not inside:
                j = int(bad)
                raise PathError(f"{robot.name}: IK solution has joint {j + 1} = {q[j]:.4f} rad outside its range")
        return q
    if solver.kind == "opw" and within_limits:
        return _ik_opw(robot, solver, T, q_near)
    q, valid, why = solver.solve(T[None], q_near[None])
    q, valid = q[0], valid[0]
    if not np.any(valid):
        reason = solver.why_text.get(int(why[0].max()), "unreachable")
        raise PathError(f"{robot.name}: pose unreachable: {reason}; move the target into the workspace")
    qs = q[valid]
    if within_limits:
        qs, ok, bad = _fit_limits(robot, qs, np.broadcast_to(q_near, qs.shape))
        if not np.any(ok):
            j = int(bad[0])
            raise PathError(f"{robot.name}: every IK branch has joint {j + 1} outside its range; move the target")
        qs = qs[ok]
    else:
        qs = qs + TWO_PI * np.round((q_near - qs) / TWO_PI)
    best = qs[int(np.argmin(np.linalg.norm(qs - q_near, axis=1)))].copy()
    _verify(robot, solver, T, best[None], "IK solution")
    return best


def _fit_joint_search(c, r, lo, hi):
    """The general search of _fit_limits for one joint in plain floats: among c + 2πk, k = −2…2,
    inside [lo, hi] (±1e-12), the one nearest r (the first wins a tie), or None."""
    best, best_d = None, math.inf
    for dk in _DK_LIST:
        v = c + dk
        if lo - 1e-12 <= v <= hi + 1e-12 and abs(v - r) < best_d:
            best, best_d = v, abs(v - r)
    return best


_DK_LIST = _DK.tolist()


def _ik_opw(robot, solver, T, q_near):
    """:func:`ik` for the OPW solver with joint limits, in plain floats: every branch of
    :meth:`_OPWSolver._solve_lists` fitted into the range nearest q_near as :func:`_fit_limits`
    does, the nearest one (Euclidean) returned after fk verification."""
    sg, qz = solver._sign_list, solver._q_zero_list
    qr = q_near.tolist()
    t4_ref = sg[3] * (qr[3] - qz[3])
    w_ref = -1.0 if math.sin(sg[4] * (qr[4] - qz[4])) < 0 else 1.0
    sols, why = solver._solve_lists(solver.base_inv @ T @ solver.tool_inv, t4_ref, w_ref, range(8))
    if not any(w == 0 for w in why):
        reason = solver.why_text.get(max(why), "unreachable")
        raise PathError(f"{robot.name}: pose unreachable: {reason}; move the target into the workspace")
    lims = list(zip(robot.limits.q_min.tolist(), robot.limits.q_max.tolist(), qr))
    pi = math.pi
    best, best_d, first_bad = None, math.inf, None
    for sol, w in zip(sols, why):
        if w:
            continue
        fitted, d2 = [], 0.0
        for j, (x, (lo, hi, r)) in enumerate(zip(sol, lims)):
            c = x + TWO_PI * round((r - x) / TWO_PI)
            # inside and nearer than π: no other shift can be as near (see _fit_limits)
            if not (lo - 1e-12 <= c <= hi + 1e-12 and abs(c - r) < pi):
                c = _fit_joint_search(c, r, lo, hi)
                if c is None:
                    if first_bad is None:
                        first_bad = j
                    break
            fitted.append(c)
            d2 += (c - r) * (c - r)
        else:
            if d2 < best_d:
                best, best_d = fitted, d2
    if best is None:
        raise PathError(f"{robot.name}: every IK branch has joint {first_bad + 1} outside its range; move the target")
    best = np.array(best)
    _verify(robot, solver, T, best[None], "IK solution")
    return best


def branch_of(robot, q) -> int:
    """Branch index of configuration q for the robot's analytic solver (−1 for DLS robots)."""
    solver = solver_for(robot)
    if solver.kind == "dls":
        return -1
    q = _real(q, "q")
    if q.shape != (robot.dof,) or not np.all(np.isfinite(q)):
        raise PathError(f"branch_of: q must be one finite configuration of shape ({robot.dof},), got shape {q.shape}")
    b, _ = solver.branch_and_margin(q)
    return int(b[0])


__all__ = [
    "IKMethod",
    "IKSolutions",
    "OPWParameters",
    "branch_of",
    "ik",
    "ik_all",
    "ik_solutions",
    "opw_parameters",
    "pose_error",
    "rotation_exp",
    "rotation_log",
    "solver_for",
]
