"""Compiled (numba) evaluation of Cartesian segments on OPW arms with revolute-z joints: (5.3) per point.

One call evaluates f, f', f'' at every s of an array: the TCP pose law (line, arc or arc-length
parameterized Bézier position and slerp orientation in the formulas of :mod:`pitom.path.curves`'
``eval1``, the blend orientation of :class:`pitom.path.curves.Superposed` in ``eval``'s, or the pose and its
derivatives precomputed by the caller for the other laws), INV on the segment's kept OPW branch
with θ4 and the 2π representation from the linearly interpolated construction grid (as
:meth:`CartesianSegment._q_ref1`), the fk check of that solution (1e-9 m/rad), and

    f' = J⁻¹ x',    f'' = J⁻¹ (x'' − J̇(q, f') f')        (5.3)

with J, J̇ of the revolute chain and one LU of J (:mod:`pitom.robot._kernels`). The Python
implementation in :mod:`pitom.path.cartesian` (Pinocchio, LAPACK) stays the fallback and the
reference of the tests.

Segment data (:func:`segment_array`), offsets in ``prm``:
``[0]`` position law (0 line, 1 arc, 2 given, 3 Bézier), ``[1]`` orientation law (0 slerp, 1
given, 2 superposed), ``[2]`` the IK branch, ``[3:16]`` the TCP frame (:func:`pitom.robot._kernels.frame_array`),
``[16:69]`` OPW data (:func:`pitom.robot._kernels.opw_array`), ``[69:81]`` position law (line:
p0, d; arc: start, u, v, r, angle, φ0), ``[81:112]`` slerp (R0, K R0, K² R0 row-major, angle, r) or
superposed (``[81:100]``: R_w row-major, r_a, r_b, s_a, m_a, s_b, m_b of :class:`pitom.path.curves.Superposed`);
for a Bézier curve ``[112:]``: degree n, length L, table size M, the control points, the first and
second hodograph's points (B' = n Δ ctrl, B'' = (n − 1) Δ B'), the arc-length table u (M + 1), L(u)
(M + 1), the 10 Gauss–Legendre nodes and weights (:class:`pitom.path.curves.BezierCurve`).
``geo`` (N, 24) holds p, p', p'', R (row-major), ω, ω' per point for the "given" laws.

Return codes of :func:`cartesian_points`: 0 ok; 1 the pose is unreachable on the branch (detail:
the IK why code); 2 the IK solution misses the pose (detail: the fk residual); 3 J is singular or nearly
so, its LU pivot ratio below ``PIVOT_RATIO_MIN`` (detail: the ratio, 0 for an exactly zero pivot); 4 s
outside [0, 1] or NaN (detail: s); with the index of the point.
"""

from __future__ import annotations

import hashlib
import math

import numba as nb
import numpy as np

from ..robot import _kernels
from ..robot._kernels import (lu_factor, lu_solve, opw_branch_frame, opw_frame, pose_residual,
                              tcp_jacobian_dot_into, tcp_kinematics)

_JIT = dict(cache=True)
# no allocation, no reference counts (pitom.robot._kernels._LEAF; task lat13). numba compiles a function's callees that
# do not set _nrt themselves with its _nrt (inherited), so a kernel that may reach an allocation sets _nrt=True
_LEAF = dict(cache=True, _nrt=False)
TWO_PI = 2.0 * math.pi
VERIFY_TOL = 1e-9  # as pitom.robot.ik._VERIFY_TOL (checked equal in the tests)
POS_LINE, POS_ARC, POS_GIVEN, POS_BEZIER = 0, 1, 2, 3
ORIENT_SLERP, ORIENT_GIVEN, ORIENT_SUPERPOSED = 0, 1, 2
PRM_SIZE = 112
# J counts as singular where its LU pivots' ratio min|U_jj| / max|U_jj| (an estimate of 1/cond(J)) is
# below this: f' = J⁻¹x' carries a relative rounding error of about 2.2e-16 / ratio, 2e-6 at the threshold.
# The same test in the Python path (pitom.path.cartesian); valid paths of the tests and benchmarks stay
# far above it (construction keeps every singularity margin ≥ singular_tol, default 1e-3).
PIVOT_RATIO_MIN = 1e-10
NO_GEO = np.zeros((0, 24))


def segment_template(frame, opw) -> np.ndarray:
    """A ``prm`` array with only the robot's part filled (``[3:69]``: the TCP frame and the OPW data), zeros elsewhere:
    :func:`segment_array`'s start for every segment of the robot (read-only; each segment copies it)."""
    prm = np.zeros(PRM_SIZE)
    prm[3:16] = frame
    prm[16:69] = opw
    prm.setflags(write=False)
    return prm


def segment_array(pos_kind, orient_kind, branch, frame, opw, pos=None, orient=None, template=None) -> np.ndarray:
    """The ``prm`` array of :func:`cartesian_points` (see the module docstring); ``template``: the robot's
    :func:`segment_template` of (frame, opw), copied instead of filling those."""
    if template is None:
        prm = np.zeros(PRM_SIZE)
        prm[3:16] = frame
        prm[16:69] = opw
    else:
        prm = template.copy()
    prm[0], prm[1], prm[2] = pos_kind, orient_kind, branch
    if pos_kind == POS_LINE:
        prm[69:72], prm[72:75] = pos.p0, pos.d
    elif pos_kind == POS_ARC:
        prm[69:72], prm[72:75], prm[75:78] = pos.start, pos.u, pos.v
        prm[78], prm[79], prm[80] = pos.r, pos.angle, pos.phi0
    if orient_kind == ORIENT_SLERP:
        block = getattr(orient, "block", None)  # (pitom.path.curves.Slerp: these floats, kept once per Slerp)
        if block is not None:
            prm[81:112] = block()
        else:
            prm[81:90], prm[90:99], prm[99:108] = orient.R0.ravel(), orient._KR0.ravel(), orient._K2R0.ravel()
            prm[108], prm[109:112] = orient.angle, orient.r
    elif orient_kind == ORIENT_SUPERPOSED:
        prm[81:90], prm[90:93], prm[93:96] = orient.R_w.ravel(), orient.r_a, orient.r_b
        prm[96], prm[97], prm[98], prm[99] = orient.ha[0], orient.ha[1], orient.hb[2], orient.hb[3]
    if pos_kind == POS_BEZIER:
        ctrl = pos.ctrl
        n = ctrl.shape[0] - 1
        d1 = n * (ctrl[1:] - ctrl[:-1])  # (np.diff's own difference, without its call: the same floats)
        d2 = (n - 1) * (d1[1:] - d1[:-1])
        gl_x, gl_w = pos.gl  # (pitom.path.curves' 10-point Gauss–Legendre nodes and weights)
        prm = np.concatenate((prm, (n, pos.length, pos._N_TABLE), ctrl.ravel(), d1.ravel(), d2.ravel(), pos.u_tab,
                              pos.L_tab, gl_x, gl_w))
    return prm


@nb.njit(inline="always", **_JIT)
def _bezier_xyz(prm, o, m, u):
    """(x, y, z) of the Bézier point of degree m with control points prm[o : o + 3(m + 1)] at u: the sum
    0 + b_0 P_0 + b_1 P_1 + … from k = 0 on, b_k = c_k · u^k · (1 − u)^(m−k) with c_k the binomial C(m, k) as the running
    product c_{k+1} = c_k (m − k) / (k + 1) and the powers as numba's integer powers (repeated squaring: x¹ = 1·x,
    x² = 1·(x·x), x³ = x·(x·x)). Degrees 0–3 (a cubic's point, hodograph and second hodograph) are written out with
    those very products, each exact factor 1.0 (c = 1, x⁰) dropped (1.0·y = y in IEEE arithmetic) and the binomials
    exact (1, 2, 1 and 1, 3, 3, 1): the same floats as the loop, which stays for higher degrees
    (tests/path/test_bezier_law_bez2.py compares the bits with the loop kept verbatim)."""
    v = 1.0 - u
    if m == 3:
        b0, b1, b2, b3 = v * (v * v), (3.0 * u) * (v * v), (3.0 * (u * u)) * v, u * (u * u)
        x = 0.0 + b0 * prm[o]
        y = 0.0 + b0 * prm[o + 1]
        z = 0.0 + b0 * prm[o + 2]
        x += b1 * prm[o + 3]
        y += b1 * prm[o + 4]
        z += b1 * prm[o + 5]
        x += b2 * prm[o + 6]
        y += b2 * prm[o + 7]
        z += b2 * prm[o + 8]
        x += b3 * prm[o + 9]
        y += b3 * prm[o + 10]
        z += b3 * prm[o + 11]
        return x, y, z
    if m == 2:
        b0, b1, b2 = v * v, (2.0 * u) * v, u * u
        x = 0.0 + b0 * prm[o]
        y = 0.0 + b0 * prm[o + 1]
        z = 0.0 + b0 * prm[o + 2]
        x += b1 * prm[o + 3]
        y += b1 * prm[o + 4]
        z += b1 * prm[o + 5]
        x += b2 * prm[o + 6]
        y += b2 * prm[o + 7]
        z += b2 * prm[o + 8]
        return x, y, z
    if m == 1:
        x = 0.0 + v * prm[o]
        y = 0.0 + v * prm[o + 1]
        z = 0.0 + v * prm[o + 2]
        x += u * prm[o + 3]
        y += u * prm[o + 4]
        z += u * prm[o + 5]
        return x, y, z
    if m == 0:
        return 0.0 + prm[o], 0.0 + prm[o + 1], 0.0 + prm[o + 2]
    x = y = z = 0.0
    c = 1.0
    for k in range(m + 1):
        b = c * u**k * (1.0 - u) ** (m - k)
        x += b * prm[o + 3 * k]
        y += b * prm[o + 3 * k + 1]
        z += b * prm[o + 3 * k + 2]
        c = c * (m - k) / (k + 1)
    return x, y, z


@nb.njit(inline="always", **_JIT)
def _bezier_speed(prm, o, m, u):
    """|B'(u)| with the hodograph (degree m) at prm[o:]."""
    x, y, z = _bezier_xyz(prm, o, m, u)
    return math.sqrt(x * x + y * y + z * z)


@nb.njit(**_JIT)
def _bezier_law(s, prm, X, xp, xpp):
    """p, p', p'' of the arc-length parameterized Bézier curve at s: the Newton iteration of
    BezierCurve.eval1 on L(u) = s·L (table + 10-point Gauss–Legendre on the last piece), then
    p' = B'(u) u', p'' = B''(u) u'² + B'(u) u'', u' = L/|B'|, u'' = −L² (B'·B'')/|B'|⁴. The points in scalars
    (:func:`_bezier_xyz`: no scratch arrays, the degrees of a cubic written out; the same floats as before, task bez2)."""
    n, L, M = int(prm[112]), prm[113], int(prm[114])
    oc = 115
    o1 = oc + 3 * (n + 1)
    o2 = o1 + 3 * n
    ou = o2 + 3 * (n - 1)
    oL = ou + M + 1
    ox = oL + M + 1
    ow = ox + 10
    target = s * L
    j = 0
    for i in range(M + 1):  # bisect_right(L_tab, target) − 1, clamped
        if prm[oL + i] <= target:
            j = i
    j = min(max(j, 0), M - 1)
    u = prm[ou + j] + (target - prm[oL + j]) * (prm[ou + j + 1] - prm[ou + j]) / (prm[oL + j + 1] - prm[oL + j])
    tol = 4.0 * 2.220446049250313e-16 * L
    for _ in range(8):
        i = min(max(int(math.floor(u * M)), 0), M - 1)
        a = prm[ou + i]
        half = 0.5 * (u - a)
        acc = 0.0
        for g in range(10):
            acc += prm[ow + g] * _bezier_speed(prm, o1, n - 1, half * (prm[ox + g] + 1.0) + a)
        f = prm[oL + i] + half * acc - target
        if abs(f) <= tol:
            break
        u = min(max(u - f / _bezier_speed(prm, o1, n - 1, u), 0.0), 1.0)
    u = 0.0 if s <= 0.0 else (1.0 if s >= 1.0 else u)
    X[0, 3], X[1, 3], X[2, 3] = _bezier_xyz(prm, oc, n, u)
    d0, d1, d2 = _bezier_xyz(prm, o1, n - 1, u)
    e0 = e1 = e2 = 0.0
    if n >= 2:
        e0, e1, e2 = _bezier_xyz(prm, o2, n - 2, u)
    sp = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
    du = L / sp
    ddu = -(L**2) * (d0 * e0 + d1 * e1 + d2 * e2) / sp**4
    xp[0], xp[1], xp[2] = d0 * du, d1 * du, d2 * du
    xpp[0] = e0 * (du * du) + d0 * ddu
    xpp[1] = e1 * (du * du) + d1 * ddu
    xpp[2] = e2 * (du * du) + d2 * ddu


@nb.njit(**_JIT)
def _hermite(y0, m0, y1, m1, u):
    """Cubic Hermite h, h', h'' at u (the expressions of :func:`pitom.path.curves.hermite`)."""
    u2, u3 = u * u, u * u * u
    h = (2 * u3 - 3 * u2 + 1) * y0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * y1 + (u3 - u2) * m1
    dh = (6 * u2 - 6 * u) * y0 + (3 * u2 - 4 * u + 1) * m0 + (-6 * u2 + 6 * u) * y1 + (3 * u2 - 2 * u) * m1
    ddh = (12 * u - 6) * y0 + (6 * u - 4) * m0 + (-12 * u + 6) * y1 + (6 * u - 2) * m1
    return h, dh, ddh


@nb.njit(**_JIT)
def _rodrigues(r0, r1, r2):
    """Exp(r) = I + a K + b K² row-major (9 floats), K = [r]×, a = sin θ / θ, b = (1 − cos θ) / θ² (θ = |r|; the series
    1 − θ²/6, 1/2 − θ²/24 below θ = 1e-8): the Rodrigues formula as :func:`pitom.robot.ik.rotation_exp`."""
    th = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    if th < 1e-8:
        a, b = 1.0 - th**2 / 6.0, 0.5 - th**2 / 24.0
    else:
        a, b = math.sin(th) / th, (1.0 - math.cos(th)) / th**2
    # K² = r rᵀ − θ² I entry by entry as the product K K (k00 = k11 = k22 = 0)
    return (1.0 + b * (-r2 * r2 - r1 * r1), -a * r2 + b * (r1 * r0), a * r1 + b * (r2 * r0),
            a * r2 + b * (r0 * r1), 1.0 + b * (-r2 * r2 - r0 * r0), -a * r0 + b * (r2 * r1),
            -a * r1 + b * (r0 * r2), a * r0 + b * (r1 * r2), 1.0 + b * (-r1 * r1 - r0 * r0))


@nb.njit(**_LEAF)
def _superposed_law(s, prm, X, xp, xpp):
    """R(s) into X[:3, :3], ω into xp[3:], ω' into xpp[3:] of :class:`pitom.path.curves.Superposed` (Section 5.3's
    blend orientation) from prm[81:100]: R = Exp(h_b r_b) Exp((h_a − 1) r_a) R_w, ω = h_b' r_b + h_a' Exp(h_b r_b) r_a,
    ω' = h_b'' r_b + h_a'' Exp(h_b r_b) r_a + h_a' (h_b' r_b) × (Exp(h_b r_b) r_a)."""
    ha, dha, ddha = _hermite(prm[96], prm[97], 1.0, 0.0, s)
    hb, dhb, ddhb = _hermite(0.0, 0.0, prm[98], prm[99], s)
    A = _rodrigues(hb * prm[93], hb * prm[94], hb * prm[95])  # (row-major tuples: no allocation per point)
    ham = ha - 1.0
    C = _rodrigues(ham * prm[90], ham * prm[91], ham * prm[92])
    for r in range(3):  # X = (A C) R_w
        ar0, ar1, ar2 = A[3 * r], A[3 * r + 1], A[3 * r + 2]
        ac0 = ar0 * C[0] + ar1 * C[3] + ar2 * C[6]
        ac1 = ar0 * C[1] + ar1 * C[4] + ar2 * C[7]
        ac2 = ar0 * C[2] + ar1 * C[5] + ar2 * C[8]
        for c in range(3):
            X[r, c] = ac0 * prm[81 + c] + ac1 * prm[84 + c] + ac2 * prm[87 + c]
    a0 = A[0] * prm[90] + A[1] * prm[91] + A[2] * prm[92]  # A r_a
    a1 = A[3] * prm[90] + A[4] * prm[91] + A[5] * prm[92]
    a2 = A[6] * prm[90] + A[7] * prm[91] + A[8] * prm[92]
    wb0, wb1, wb2 = dhb * prm[93], dhb * prm[94], dhb * prm[95]
    xp[3], xp[4], xp[5] = wb0 + dha * a0, wb1 + dha * a1, wb2 + dha * a2
    xpp[3] = ddhb * prm[93] + ddha * a0 + dha * (wb1 * a2 - wb2 * a1)
    xpp[4] = ddhb * prm[94] + ddha * a1 + dha * (wb2 * a0 - wb0 * a2)
    xpp[5] = ddhb * prm[95] + ddha * a2 + dha * (wb0 * a1 - wb1 * a0)


@nb.njit(_nrt=True, **_JIT)  # NRT set, not inherited from a _LEAF caller: the Bézier law allocates
def _pose_law(s, prm, geo, k, X, xp, xpp):
    """Target pose X (4,4), x' = [p'; ω], x'' = [p''; ω'] at s (the curves' eval1 formulas): a Bézier position by
    :func:`_bezier_law`, then :func:`_pose_rest` (the other position laws and the orientation)."""
    if int(prm[0]) == POS_BEZIER:
        _bezier_law(s, prm, X, xp, xpp)
    _pose_rest(s, prm, geo, k, X, xp, xpp)


@nb.njit(**_LEAF)
def _pose_rest(s, prm, geo, k, X, xp, xpp):
    """:func:`_pose_law` but the Bézier position (left as it is: the caller's :func:`_bezier_law`, which allocates its
    scratch) — the whole pose law of the other positions, without reference counts (_LEAF; task lat13)."""
    kind = int(prm[0])
    if kind == POS_LINE:
        for r in range(3):
            X[r, 3] = prm[69 + r] + s * prm[72 + r]
            xp[r] = prm[72 + r]
            xpp[r] = 0.0
    elif kind == POS_ARC:
        rad, ang, phi0 = prm[78], prm[79], prm[80]
        half = 0.5 * s * ang
        mid = phi0 + half
        sh = math.sin(half)
        dc, ds = -2.0 * math.sin(mid) * sh, 2.0 * math.cos(mid) * sh
        phi = phi0 + s * ang
        c, sn = math.cos(phi), math.sin(phi)
        ra, ra2 = rad * ang, -rad * ang**2
        for r in range(3):
            u, v = prm[72 + r], prm[75 + r]
            X[r, 3] = prm[69 + r] + rad * (dc * u + ds * v)
            xp[r] = ra * (-sn * u + c * v)
            xpp[r] = ra2 * (c * u + sn * v)
    elif kind == POS_BEZIER:
        pass  # (the caller's _bezier_law)
    else:
        for r in range(3):
            X[r, 3] = geo[k, r]
            xp[r] = geo[k, 3 + r]
            xpp[r] = geo[k, 6 + r]
    okind = int(prm[1])
    if okind == ORIENT_SLERP:
        a = s * prm[108]
        h = math.sin(0.5 * a)
        sa, h2 = math.sin(a), 2.0 * h * h
        for r in range(3):
            for c in range(3):
                i = 3 * r + c
                X[r, c] = prm[81 + i] + sa * prm[90 + i] + h2 * prm[99 + i]
            xp[3 + r] = prm[109 + r]
            xpp[3 + r] = 0.0
    elif okind == ORIENT_SUPERPOSED:
        _superposed_law(s, prm, X, xp, xpp)
    else:
        for r in range(3):
            for c in range(3):
                X[r, c] = geo[k, 9 + 3 * r + c]
            xp[3 + r] = geo[k, 18 + r]
            xpp[3 + r] = geo[k, 21 + r]
    X[3, 0] = 0.0
    X[3, 1] = 0.0
    X[3, 2] = 0.0
    X[3, 3] = 1.0


@nb.njit(**_LEAF)
def _pivot_ratio(LU):
    """min|U_jj| / max|U_jj| of an LU factorization (n,n) (0 where U is 0): the singularity test of J."""
    lo = abs(LU[0, 0])
    hi = lo
    for j in range(1, LU.shape[0]):
        a = abs(LU[j, j])
        lo = min(lo, a)
        hi = max(hi, a)
    return lo / hi if hi > 0.0 else 0.0


def _source_sha256(module) -> str:
    """sha256 of a module's source file (the bytes on disk)."""
    with open(module.__file__, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


# numba keys a function's on-disk cache by its own source file only, not by the files of the
# compiled functions it calls (numba 0.68): a cached cartesian_points would keep running the old
# pitom.robot._kernels code after that file changes. The kernel is therefore built in a factory
# whose closure holds the sha256 of _kernels.py; closure cells are part of numba's cache index key,
# so a changed _kernels.py changes the key and the kernel is recompiled (tested in a subprocess).
KERNELS_SHA256 = _source_sha256(_kernels)


def cart_work_size(n: int) -> int:
    """Floats of scratch :func:`cartesian_point` needs for n joints (its last 2n: the joint trig of the point's q,
    see :func:`cartesian_point`)."""
    return 62 + 32 * n


def _build_cartesian_points(kernels_sha256):
    # cartesian_point, _points and _views are module globals, not closure cells of cartesian_points (numba pickles closure
    # cells into the cache index key; a dispatcher pickles with a per-process uuid); each holds kernels_sha256 itself
    global cartesian_point, cartesian_points_cs, _points, _points_leaf, _views

    @nb.njit(inline="always", **_JIT)  # inlined: its 11 views are no call's reference-counted return tuple
    def _views(work, n):
        """The scratch views of :func:`_points` in ``work`` (≥ :func:`cart_work_size`): X, Xq (4, 4), x', x'', the
        right-hand side (6,), T (3, 4), Ro (n, 3, 3), po (n, 3), J, J̇ (6, n), J̇'s ω and v (2, n, 3)."""
        kernels_sha256  # noqa: B018  (the dependency's source hash: a closure cell, so in the cache key)
        o = 62
        return (work[0:16].reshape((4, 4)), work[16:32].reshape((4, 4)), work[32:38], work[38:44], work[44:50],
                work[50:62].reshape((3, 4)), work[o : o + 9 * n].reshape((n, 3, 3)),
                work[o + 9 * n : o + 12 * n].reshape((n, 3)), work[o + 12 * n : o + 18 * n].reshape((6, n)),
                work[o + 18 * n : o + 24 * n].reshape((6, n)), work[o + 24 * n : o + 30 * n].reshape((2, n, 3)))

    @nb.njit(inline="always", **_JIT)  # inlined into cartesian_point(s): once per call, not once per point
    def _points(s, sk0, k0, parent, geom, prm, geo, grid_s, grid_q, work, piv, out, q, dq, ddq, cs, co, cstride):
        """(code, index, detail): f, f', f'' (5.3) at every s (N,) into out (3, N, n), each point computed in q, dq, ddq
        (n,; scratch) and copied into out[:, k] by index; or, with s and out empty (N = 0), at the one s = sk0 into q,
        dq, ddq. ``geo`` row k0 + k for point k. The chain's joint trig of point k's q (cos q_i, then sin q_i: the
        cos/sin the dynamics (5.4) at that q needs, :func:`pitom.robot._kernels.path_dynamics_into`'s ``cs``) into
        cs[co + cstride k :][: 2n] (cstride 0: each point over the last one's). Its scratch views (:func:`_views`), the
        frame and OPW slices are made once per call and the points evaluated in its own loop (an inlined function's
        array arguments and a view are a reference count each where it is used, once per call here instead of once
        per point). Stops at the first
        point that fails (code ≠ 0, see the module docstring); q (and out[0, index]) then holds the IK solution on
        codes 2 and 3."""
        kernels_sha256  # noqa: B018  (the dependency's source hash: a closure cell, so in the cache key)
        N = s.shape[0]
        single = N == 0
        n = grid_q.shape[1]
        G = grid_s.shape[0]
        X, Xq, xp, xpp, rhs, T, Ro, po, J, Jd, wv = _views(work, n)
        w, v = wv[0], wv[1]
        frame = prm[3:16]
        opw = prm[16:69]
        branch = int(prm[2])
        bez = int(prm[0]) == POS_BEZIER
        for k in range(max(N, 1)):
            sk = sk0 if single else s[k]
            if not (0.0 <= sk <= 1.0):  # NaN too: the caller's check_s raises the message
                return 4, k, sk
            if bez:
                _pose_law(sk, prm, geo, k0 + k, X, xp, xpp)
            else:  # the same law without the Bézier branch's reference-counted call (_pose_rest is _LEAF)
                _pose_rest(sk, prm, geo, k0 + k, X, xp, xpp)
            # IK reference: the construction grid interpolated linearly (bisect_right, as _q_ref1)
            # bisect_right(grid_s, sk) − 1 (np.searchsorted(side="right"), without its array call)
            lo, hi = 0, G
            while lo < hi:
                mid = (lo + hi) // 2
                if sk < grid_s[mid]:
                    hi = mid
                else:
                    lo = mid + 1
            j = min(max(lo - 1, 0), G - 2)
            u = (sk - grid_s[j]) / (grid_s[j + 1] - grid_s[j])
            q3 = grid_q[j, 3] + u * (grid_q[j + 1, 3] - grid_q[j, 3])
            q4 = grid_q[j, 4] + u * (grid_q[j + 1, 4] - grid_q[j, 4])
            t4_ref = opw[12] * (q3 - opw[18])
            w_ref = -1.0 if math.sin(opw[13] * (q4 - opw[19])) < 0 else 1.0
            opw_frame(opw, X, T)
            why = opw_branch_frame(opw, T, branch, t4_ref, w_ref, q)
            if why != 0:
                return 1, k, float(why)
            for i in range(n):  # the 2π representation nearest the reference
                r = grid_q[j, i] + u * (grid_q[j + 1, i] - grid_q[j, i])
                q[i] = q[i] + TWO_PI * np.round((r - q[i]) / TWO_PI)
            tcp_kinematics(parent, geom, frame, q, Ro, po, Xq, J, cs, co + cstride * k)
            err = pose_residual(X, Xq)
            if not err <= VERIFY_TOL:
                if not single:
                    for i in range(n):
                        out[0, k, i] = q[i]
                return 2, k, err
            info = lu_factor(J, piv)  # J now holds its LU factors
            ratio = 0.0 if info != 0 else _pivot_ratio(J)
            if not ratio >= PIVOT_RATIO_MIN:  # (near) singular J: f' = J⁻¹x' would be rounding noise
                if not single:
                    for i in range(n):
                        out[0, k, i] = q[i]
                return 3, k, ratio
            lu_solve(J, piv, xp, dq)  # (5.3) f' = J⁻¹ x'
            tcp_jacobian_dot_into(parent, frame, Ro, po, Xq, dq, Jd, w, v)
            for r in range(6):
                acc = 0.0
                for c in range(n):
                    acc += Jd[r, c] * dq[c]
                rhs[r] = xpp[r] - acc
            lu_solve(J, piv, rhs, ddq)  # (5.3) f'' = J⁻¹ (x'' − J̇ f')
            if not single:
                for i in range(n):
                    out[0, k, i] = q[i]
                    out[1, k, i] = dq[i]
                    out[2, k, i] = ddq[i]
        return 0, -1, 0.0

    @nb.njit(**_LEAF)
    def _points_leaf(s, sk0, k0, parent, geom, prm, geo, grid_s, grid_q, work, piv, out, q, dq, ddq, cs, co, cstride):
        """:func:`_points` as one call without NRT (_LEAF: its point loop's views and array arguments make no
        reference-count calls; task lat13), for the callers that allocate (:func:`cartesian_points`,
        :func:`cartesian_points_cs`)."""
        kernels_sha256  # noqa: B018  (the dependency's source hash: a closure cell, so in the cache key)
        return _points(s, sk0, k0, parent, geom, prm, geo, grid_s, grid_q, work, piv, out, q, dq, ddq, cs, co, cstride)

    @nb.njit(**_LEAF)
    def cartesian_point(sk, k, parent, geom, prm, geo, grid_s, grid_q, work, piv, q, dq, ddq):
        """(code, detail): f, f', f'' at one s = sk (5.3) into q, dq, ddq (n,) — the pose law (``geo`` row k for
        the "given" laws), INV on the kept branch, the fk check, f' = J⁻¹x', f'' = J⁻¹(x'' − J̇ f'); ``work`` (≥
        :func:`cart_work_size`) and ``piv`` (6, int) are the caller's scratch, so the call allocates nothing.
        code as :func:`cartesian_points` (see the module docstring); on code 2, q holds the IK solution. On code 0
        (and 2, 3) ``work[62 + 30n : 62 + 32n]`` holds the joint trig of q, cos q_i then sin q_i (the ``cs`` of
        :func:`pitom.robot._kernels.path_dynamics_into` at this q, offset 62 + 30n)."""
        kernels_sha256  # noqa: B018  (the dependency's source hash: a closure cell, so in the cache key)
        n = grid_q.shape[1]
        none = work[0:0]  # no s array, no out: the one point sk into q, dq, ddq (views, no allocation)
        code, _i, detail = _points(none, sk, k, parent, geom, prm, geo, grid_s, grid_q, work, piv,
                                   none.reshape((3, 0, n)), q, dq, ddq, work, 62 + 30 * n, 0)
        return code, detail

    @nb.njit(**_JIT)
    def cartesian_points(s, parent, geom, prm, geo, grid_s, grid_q):
        """(code, index, detail, out): f, f', f'' at every s (N,) into out (3, N, dof) (5.3), as
        :func:`cartesian_point` at each, with one scratch; stops at the first point that fails (code ≠ 0, see the
        module docstring; on code 2 out[0, index] holds the IK solution)."""
        kernels_sha256  # noqa: B018  (the dependency's source hash: a closure cell, so in the cache key)
        N = s.shape[0]
        n = grid_q.shape[1]
        out = np.empty((3, N, n))
        if N == 0:
            return 0, -1, 0.0, out
        o = 62 + 32 * n  # cart_work_size(n) (the trig of each point at 62 + 30n), then f, f', f'' of the point
        work = np.empty(o + 3 * n)
        piv = np.empty(6, dtype=np.int64)
        code, k, detail = _points_leaf(s, 0.0, 0, parent, geom, prm, geo, grid_s, grid_q, work, piv, out,
                                       work[o : o + n], work[o + n : o + 2 * n], work[o + 2 * n : o + 3 * n], work,
                                       62 + 30 * n, 0)
        return code, k, detail, out

    @nb.njit(**_JIT)
    def cartesian_points_cs(s, parent, geom, prm, geo, grid_s, grid_q):
        """(code, index, detail, out, cs): :func:`cartesian_points` and the joint trig of every point's q, cs (2 N n,):
        point k's cos q_i at 2nk + i, sin q_i at 2nk + n + i, as the chain computed them (the ``CS`` of
        :func:`pitom.robot._kernels.path_dynamics_many`: the dynamics (5.4) at these points without computing them
        again). Valid for the points before ``index`` where a point fails (code ≠ 0)."""
        kernels_sha256  # noqa: B018  (the dependency's source hash: a closure cell, so in the cache key)
        N = s.shape[0]
        n = grid_q.shape[1]
        out = np.empty((3, N, n))
        cs = np.empty(2 * n * N)
        if N == 0:
            return 0, -1, 0.0, out, cs
        o = 62 + 32 * n  # cart_work_size(n), then f, f', f'' of the point
        work = np.empty(o + 3 * n)
        piv = np.empty(6, dtype=np.int64)
        code, k, detail = _points_leaf(s, 0.0, 0, parent, geom, prm, geo, grid_s, grid_q, work, piv, out,
                                       work[o : o + n], work[o + n : o + 2 * n], work[o + 2 * n : o + 3 * n], cs, 0,
                                       2 * n)
        return code, k, detail, out, cs

    return cartesian_points


cartesian_points = _build_cartesian_points(KERNELS_SHA256)


# --------------------------------------------------------------------------- construction check
CHECK_OK, CHECK_START, CHECK_WORKSPACE, CHECK_FLIP = 0, 1, 2, 3
#: [rad²] the nearest-branch test of :func:`check_grid` skips the two branches of an arm solution (θ1–θ3) whose
#: squared distance from the previous point over θ1–θ3 alone exceeds the kept branch's whole squared distance by more
#: than this: the sum over all six joints adds squares to it (≥ 0: rounding is monotone), so such a branch is farther
#: than the kept one and cannot fail the test. The margin only covers a difference of the arm joints of
#: :func:`_opw_arm` from :func:`pitom.robot._kernels.opw_branch_frame`'s (they are the same expressions: bit for bit,
#: tests/path/test_check_grid_bez2.py); a difference of δ rad moves the sum by ≤ 6π·δ.
PRUNE_MARGIN = 1e-9


@nb.njit(inline="always", **_JIT)
def _opw_arm(opw, T, arm):
    """(exists, q1, q2, q3): the first three joints of the OPW solutions of branch 2·arm and 2·arm + 1 (``arm`` = the
    branch's shoulder and elbow bits, branch >> 1) for the pose in the OPW frame T (3, 4) — the expressions of
    :func:`pitom.robot._kernels.opw_branch_frame` up to θ3 and its wrapping, in its order (the same floats);
    ``exists`` False where that function returns a why code ≠ 0 before the wrist (no such arm solution)."""
    a1, b, c1, c2, c4, k, psi3 = opw[0], opw[2], opw[3], opw[4], opw[6], opw[7], opw[8]
    pi = math.pi
    r02, r12, r22 = T[0, 2], T[1, 2], T[2, 2]
    wx, wy, wz = T[0, 3] - c4 * r02, T[1, 3] - c4 * r12, T[2, 3] - c4 * r22
    disc = wx * wx + wy * wy - b * b
    if disc < 0:
        return False, 0.0, 0.0, 0.0
    sq = math.sqrt(disc)
    X1 = sq if (arm >> 1) == 0 else -sq
    t1 = math.atan2(wy, wx) - math.atan2(b, X1)
    xx, zz = X1 - a1, wz - c1
    D = (xx * xx + zz * zz - c2 * c2 - k * k) / (2.0 * c2 * k)
    if not abs(D) <= 1.0 + 1e-12:
        return False, 0.0, 0.0, 0.0
    acos_d = math.acos(min(max(D, -1.0), 1.0))
    phi = acos_d if (arm & 1) == 0 else -acos_d  # φ = θ3 + ψ3
    t3 = phi - psi3
    t2 = math.atan2(xx, zz) - math.atan2(k * math.sin(phi), c2 + k * math.cos(phi))
    return (True, opw[9] * ((t1 + pi) % TWO_PI - pi) + opw[15], opw[10] * ((t2 + pi) % TWO_PI - pi) + opw[16],
            opw[11] * ((t3 + pi) % TWO_PI - pi) + opw[17])


@nb.njit(**_JIT)
def opw_arm(opw, T, arm):
    """:func:`_opw_arm` called from Python (the tests compare it with ``opw_branch_frame``)."""
    return _opw_arm(opw, T, arm)


def _build_check_grid(kernels_sha256):
    @nb.njit(**_JIT)
    def check_grid(s, parent, geom, prm, geo, q0, start_tol, nearest, singular_tol, lo, hi, ends):
        """The construction check of a Cartesian segment on an OPW arm at the grid s (N,), one call
        (the tests of :meth:`pitom.path.cartesian.CartesianSegment._check`, in its order):

        * the start pose: fk(q0) against the pose at s = 0 (code 1, detail: the residual, > start_tol);
        * the IK continuation from q0: at each point all 8 OPW branches (θ4 from the previous point at
          the wrist singularity), each shifted by 2π to the representation nearest the previous point;
          the branch of q0 must exist (code 2, detail: the largest why code of the 8 if none exists)
          and be the nearest (code 3, detail: the nearest branch); with ``nearest`` False only q0's
          branch is solved and must exist (code 2, detail: its why code) — the knots of a lazy check,
          too far apart for the nearest-branch test, which the dense check makes;
        * then for every point, into the outputs: q on the kept branch (N, 6), the singularity margins
          (N, 3) of :meth:`_OPWSolver.branch_and_margin` (|X1|/(|c2| + k), |sin(θ3 + ψ3)|, |sin θ5|) and
          the fk residual (N,) of that solution (the chain's TCP pose against the target pose).

        Returns (code, index, detail, branch, qs, margins, resid, fails); ``prm[2]`` is not read (the branch is
        q0's). ``fails`` (code 0 only) says which of the tests the caller makes on the outputs fail, as bits: 1 a margin
        not ≥ ``singular_tol``, 2 a residual not ≤ ``VERIFY_TOL``, 4 a solution outside [lo, hi] (N, n bounds, NaN
        fails each test) — the same decisions as ``margins.min() >= singular_tol``, ``resid.max() <= VERIFY_TOL`` and
        ``(qs.min(0) >= lo).all() and (qs.max(0) <= hi).all()`` (min/max are exact: no rounding), so the caller
        searches for the failing point only where one fails.

        ``ends`` (M,): where a check that passes every test (code 0, ``fails`` 0) is followed by the evaluation of
        the segment on its new grid (s, qs) and branch — :func:`cartesian_point` at each, as
        :func:`cartesian_points` would give them (the caller's memo of its ends); ``prm[2]`` is set to the branch
        for it (as the caller sets it after the check). Returns ``ecode`` (:func:`cartesian_points`' code of the
        first failing point, −1 where not evaluated) and ``out`` (3, M, n) after ``fails``; M = 0 (or any failure)
        evaluates nothing."""
        kernels_sha256  # noqa: B018  (the dependency's source hash: a closure cell, so in the cache key)
        N = s.shape[0]
        n = q0.shape[0]
        out = np.empty((3, ends.shape[0], n))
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
        # q0's branch (branch_and_margin): 4·(X1 < 0) + 2·(sin(θ3 + ψ3) < 0) + (sin θ5 < 0)
        t2, t3, t5 = opw[10] * (q0[1] - opw[16]), opw[11] * (q0[2] - opw[17]), opw[13] * (q0[4] - opw[19])
        x1 = a1 + c2 * math.sin(t2) + k * math.sin(t2 + t3 + psi3)
        branch = 4 * (x1 < 0.0) + 2 * (math.sin(t3 + psi3) < 0.0) + (math.sin(t5) < 0.0)
        _pose_law(s[0], prm, geo, 0, X, xp, xpp)
        tcp_kinematics(parent, geom, frame, q0, Ro, po, Xq, J)
        err0 = pose_residual(X, Xq)
        if not err0 <= start_tol:
            return CHECK_START, 0, err0, branch, qs, margins, resid, 0, -1, out
        prev = q0.copy()
        for i in range(N):
            _pose_law(s[i], prm, geo, i, X, xp, xpp)
            opw_frame(opw, X, T)
            t4_ref = opw[12] * (prev[3] - opw[18])
            w_ref = -1.0 if math.sin(opw[13] * (prev[4] - opw[19])) < 0 else 1.0
            # the nearest-branch test, first without the branches that cannot fail it: the kept branch, then each other
            # arm solution's two branches unless θ1–θ3 alone put them farther (PRUNE_MARGIN); a branch nearer than the
            # kept one, or no kept branch, runs the whole test below (its code and detail)
            full = True
            if nearest and opw_branch_frame(opw, T, branch, t4_ref, w_ref, qb) == 0:
                d_own = 0.0
                for j in range(n):
                    qb[j] = qb[j] + TWO_PI * np.round((prev[j] - qb[j]) / TWO_PI)
                    cand[branch, j] = qb[j]
                    d_own += (qb[j] - prev[j]) ** 2
                full = False
                # the wrist partner (branch ^ 1, the same arm joints): its θ4 is the kept one's ± π (atan2 of the negated
                # pair, or θ4_ref + π at the wrist singularity) up to a few ulps, so its squared distance is at least
                # (π − |Δθ4| − 1e-6)², Δθ4 the kept branch's step of θ4 (≤ π: the 2π shift)
                gap4 = math.pi - abs(cand[branch, 3] - prev[3]) - 1e-6
                skip_partner = gap4 > 0.0 and gap4 * gap4 > d_own + PRUNE_MARGIN
                for arm in range(4):
                    if full:
                        break
                    if arm != branch >> 1:
                        ok, x0, x1_, x2 = _opw_arm(opw, T, arm)
                        if ok:
                            x0 = x0 + TWO_PI * np.round((prev[0] - x0) / TWO_PI)
                            x1_ = x1_ + TWO_PI * np.round((prev[1] - x1_) / TWO_PI)
                            x2 = x2 + TWO_PI * np.round((prev[2] - x2) / TWO_PI)
                            d_arm = (x0 - prev[0]) ** 2 + (x1_ - prev[1]) ** 2 + (x2 - prev[2]) ** 2
                            if d_arm > d_own + PRUNE_MARGIN:
                                continue
                    elif skip_partner:
                        continue
                    for b in range(2 * arm, 2 * arm + 2):
                        if b == branch or opw_branch_frame(opw, T, b, t4_ref, w_ref, qb) != 0:
                            continue
                        d = 0.0
                        for j in range(n):
                            qj = qb[j] + TWO_PI * np.round((prev[j] - qb[j]) / TWO_PI)
                            d += (qj - prev[j]) ** 2
                        if d < d_own:
                            full = True
                            break
            best, d_best, d_own, why_max = branch, 0.0, 0.0, 0
            for b in range(8):
                if not full:
                    break
                if b == 0:
                    best, d_best, d_own = -1, math.inf, math.inf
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
                return CHECK_WORKSPACE, i, float(why_max), branch, qs, margins, resid, 0, -1, out
            if best != branch and not d_own <= d_best:
                return CHECK_FLIP, i, float(best), branch, qs, margins, resid, 0, -1, out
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
            if not resid[i] <= VERIFY_TOL:
                fails |= 2
            for j in range(n):
                if not (qs[i, j] >= lo[j] and qs[i, j] <= hi[j]):
                    fails |= 4
        ecode = -1
        if fails == 0 and ends.shape[0] > 0:
            prm[2] = branch
            work = np.empty(62 + 32 * n)  # cart_work_size(n)
            piv = np.empty(6, dtype=np.int64)
            ecode = 0
            for k in range(ends.shape[0]):
                c, _ = cartesian_point(ends[k], k, parent, geom, prm, geo, s, qs, work, piv, out[0, k], out[1, k],
                                       out[2, k])
                if c != 0:
                    ecode = c
                    break
        return CHECK_OK, -1, 0.0, branch, qs, margins, resid, fails, ecode, out

    return check_grid


check_grid = _build_check_grid(KERNELS_SHA256)
