"""A compiled (numba) elastic plant for serial/tree robots whose joints all turn about their z axis.

The articulated-body algorithm (Featherstone, *Rigid Body Dynamics Algorithms*, 2008, Table 7.1) in
body coordinates with spatial vectors ordered [angular; linear], and the RK4 step of (3.1) around it,
so that a servo-rate simulation step costs one call into compiled code instead of dozens of small
numpy operations. It is checked against Pinocchio's ``aba`` (tests/sim/test_plant.py) and runs on the
model arrays of the robot's compiled chain (:func:`pitom.robot.compiled_chain`), where the chain's
dynamics are compiled (revolute-z joints, no armature, checked against Pinocchio once per robot);
otherwise the plant uses Pinocchio.
"""

from __future__ import annotations

import numpy as np
import numba as nb

_JIT = dict(cache=True)  # no fastmath: the checks below must see NaN and inf


@nb.njit(**_JIT)
def _geom(geom, n):
    Rp = geom[: 9 * n].reshape((n, 3, 3))
    pp = geom[9 * n : 12 * n].reshape((n, 3))
    I6 = geom[12 * n : 48 * n].reshape((n, 6, 6))
    g = geom[48 * n : 48 * n + 3]
    return Rp, pp, I6, g


@nb.njit(**_JIT)
def _cross(a, b, out):
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


def workspace_size(n: int) -> int:
    return n * (9 + 6 + 6 + 36 + 6 + 6 + 1 + 1 + 6 + 1) + 3 + 3 + 6 + 36 + 6 + 4 * 9 + 6


@nb.njit(**_JIT)
def _carve(W, n):
    o = 0
    E = W[o : o + 9 * n].reshape((n, 3, 3)); o += 9 * n
    v = W[o : o + 6 * n].reshape((n, 6)); o += 6 * n
    c = W[o : o + 6 * n].reshape((n, 6)); o += 6 * n
    IA = W[o : o + 36 * n].reshape((n, 6, 6)); o += 36 * n
    pA = W[o : o + 6 * n].reshape((n, 6)); o += 6 * n
    U = W[o : o + 6 * n].reshape((n, 6)); o += 6 * n
    D = W[o : o + n]; o += n
    u = W[o : o + n]; o += n
    a = W[o : o + 6 * n].reshape((n, 6)); o += 6 * n
    qdd = W[o : o + n]; o += n
    tmp = W[o : o + 3]; o += 3
    tmp2 = W[o : o + 3]; o += 3
    f = W[o : o + 6]; o += 6
    Ia = W[o : o + 36].reshape((6, 6)); o += 36
    pa = W[o : o + 6]; o += 6
    Ap = W[o : o + 9].reshape((3, 3)); o += 9
    Bp = W[o : o + 9].reshape((3, 3)); o += 9
    Cp = W[o : o + 9].reshape((3, 3)); o += 9
    T1 = W[o : o + 9].reshape((3, 3)); o += 9
    a0 = W[o : o + 6]; o += 6
    return E, v, c, IA, pA, U, D, u, a, qdd, tmp, tmp2, f, Ia, pa, Ap, Bp, Cp, T1, a0


@nb.njit(**_JIT)
def aba(parent, geom, q, qd, tau, W):
    """q̈ = M_r(q)⁻¹(τ − C(q, q̇)q̇ − G(q)) for revolute-z joints; W: scratch of workspace_size(n).

    Returns a view into W (copy it if it must outlive the next call)."""
    n = q.shape[0]
    Rp, pp, I6, g = _geom(geom, n)
    E, v, c, IA, pA, U, D, u, a, qdd, tmp, tmp2, f, Ia, pa, Ap, Bp, Cp, T1, a0 = _carve(W, n)
    IA[:] = I6
    v[:] = 0.0
    pA[:] = 0.0
    for i in range(n):
        cq, sq = np.cos(q[i]), np.sin(q[i])
        for r in range(3):  # (Rp Rz)ᵀ: row r of E = column r of Rp·Rz
            E[i, 0, r] = Rp[i, r, 0] * cq + Rp[i, r, 1] * sq
            E[i, 1, r] = -Rp[i, r, 0] * sq + Rp[i, r, 1] * cq
            E[i, 2, r] = Rp[i, r, 2]
        lam = parent[i]
        if lam >= 0:
            # ω' = E ω_λ ;  v' = E (v_λ − p × ω_λ)
            _cross(pp[i], v[lam, :3], tmp)
            for r in range(3):
                w = 0.0
                lin = 0.0
                for k in range(3):
                    w += E[i, r, k] * v[lam, k]
                    lin += E[i, r, k] * (v[lam, 3 + k] - tmp[k])
                v[i, r] = w
                v[i, 3 + r] = lin
        v[i, 2] += qd[i]
        # c = v ×m v_J with v_J = [0, 0, q̇, 0, 0, 0]:  [ω × ω_J ; v_lin × ω_J]
        c[i, 0] = v[i, 1] * qd[i]
        c[i, 1] = -v[i, 0] * qd[i]
        c[i, 2] = 0.0
        c[i, 3] = v[i, 4] * qd[i]
        c[i, 4] = -v[i, 3] * qd[i]
        c[i, 5] = 0.0
        # pA = v ×* (I v):  [ω × n + v_lin × f_lin ; ω × f_lin]
        for r in range(6):
            s = 0.0
            for k in range(6):
                s += I6[i, r, k] * v[i, k]
            f[r] = s
        _cross(v[i, :3], f[:3], tmp)
        _cross(v[i, 3:], f[3:], tmp2)
        for r in range(3):
            pA[i, r] = tmp[r] + tmp2[r]
        _cross(v[i, :3], f[3:], tmp)
        for r in range(3):
            pA[i, 3 + r] = tmp[r]
    for i in range(n - 1, -1, -1):
        for r in range(6):
            U[i, r] = IA[i, r, 2]
        D[i] = U[i, 2]
        u[i] = tau[i] - pA[i, 2]
        lam = parent[i]
        if lam < 0:
            continue
        for r in range(6):
            for k in range(6):
                Ia[r, k] = IA[i, r, k] - U[i, r] * U[i, k] / D[i]
        for r in range(6):
            s = pA[i, r] + U[i, r] * u[i] / D[i]
            for k in range(6):
                s += Ia[r, k] * c[i, k]
            pa[r] = s
        # Xᵀ Ia X with X = diag(E, E)·[[1, 0], [P, 1]], P = −p̃
        for blk in range(3):
            r0 = 0 if blk < 2 else 3
            c0 = 0 if blk == 0 else 3
            for r in range(3):  # T1 = Block · E
                for k in range(3):
                    s = 0.0
                    for m in range(3):
                        s += Ia[r0 + r, c0 + m] * E[i, m, k]
                    T1[r, k] = s
            out = Ap if blk == 0 else (Bp if blk == 1 else Cp)
            for r in range(3):  # out = Eᵀ · T1
                for k in range(3):
                    s = 0.0
                    for m in range(3):
                        s += E[i, m, r] * T1[m, k]
                    out[r, k] = s
        px, py, pz = pp[i, 0], pp[i, 1], pp[i, 2]
        # CP = C'P, BP = B'P (P = [[0, pz, -py], [-pz, 0, px], [py, -px, 0]])
        for r in range(3):
            T1[r, 0] = -Cp[r, 1] * pz + Cp[r, 2] * py
            T1[r, 1] = Cp[r, 0] * pz - Cp[r, 2] * px
            T1[r, 2] = -Cp[r, 0] * py + Cp[r, 1] * px
            Ia[r, 0] = -Bp[r, 1] * pz + Bp[r, 2] * py
            Ia[r, 1] = Bp[r, 0] * pz - Bp[r, 2] * px
            Ia[r, 2] = -Bp[r, 0] * py + Bp[r, 1] * px
        for r in range(3):
            for k in range(3):
                # TL = A' + B'P + Pᵀ(B'ᵀ + C'P);  Pᵀ[r, m] = P[m, r]
                s = Ap[r, k] + Ia[r, k]
                m0 = Bp[k, 0] + T1[0, k]
                m1 = Bp[k, 1] + T1[1, k]
                m2 = Bp[k, 2] + T1[2, k]
                if r == 0:
                    s += -pz * m1 + py * m2
                elif r == 1:
                    s += pz * m0 - px * m2
                else:
                    s += -py * m0 + px * m1
                IA[lam, r, k] += s
                # TR = B' + Pᵀ C' = B' + (C'P)ᵀ
                tr = Bp[r, k] + T1[k, r]
                IA[lam, r, 3 + k] += tr
                IA[lam, 3 + k, r] += tr
                IA[lam, 3 + r, 3 + k] += Cp[r, k]
        # pA_λ += Xᵀ pa = [Eᵀn + p × (Eᵀf) ; Eᵀf]
        for r in range(3):
            sn = 0.0
            sf = 0.0
            for k in range(3):
                sn += E[i, k, r] * pa[k]
                sf += E[i, k, r] * pa[3 + k]
            tmp[r] = sf
            tmp2[r] = sn
        _cross(pp[i], tmp, f[:3])
        for r in range(3):
            pA[lam, r] += tmp2[r] + f[r]
            pA[lam, 3 + r] += tmp[r]
    a0[:3] = 0.0
    for r in range(3):
        a0[3 + r] = -g[r]
    for i in range(n):
        lam = parent[i]
        al = a0 if lam < 0 else a[lam]
        _cross(pp[i], al[:3], tmp)
        for r in range(3):
            w = 0.0
            lin = 0.0
            for k in range(3):
                w += E[i, r, k] * al[k]
                lin += E[i, r, k] * (al[3 + k] - tmp[k])
            a[i, r] = w + c[i, r]
            a[i, 3 + r] = lin + c[i, 3 + r]
        s = u[i]
        for r in range(6):
            s -= U[i, r] * a[i, r]
        qdd[i] = s / D[i]
        a[i, 2] += qdd[i]
    return qdd


def drive_array(drive) -> np.ndarray:
    """(7, n): r, k, damping, J_m, f_v, f_c+, f_c− — the drive data the kernel reads."""
    return np.ascontiguousarray(
        np.vstack([drive.gear_ratio, drive.stiffness, drive.damping, drive.motor_inertia,
                   drive.viscous, drive.coulomb_pos, drive.coulomb_neg])
    )


def plant_data(parent, geom, drv, friction) -> tuple:
    """The model data of the compiled plant as the one record its kernels take, ``plant`` =
    (parent, geom, drv, friction): the link model of the robot's compiled chain
    (:class:`pitom.robot.ChainArrays`), the drive rows of :func:`drive_array` and the friction code
    (:attr:`FrictionModel.code`: OFF, SIGN, KARNOPP); the kernels unpack it by these names. A plain tuple:
    numba unboxes it in ~0.1 µs, a NamedTuple in ~1.3 µs (typing its class on every call), a tenth of a
    plant step."""
    return (parent, geom, np.ascontiguousarray(drv, dtype=float), int(friction))


# friction codes (pitom.control.friction.FrictionModel.code) and the per-step motor modes
OFF, SIGN, KARNOPP = 0, 1, 2
STUCK, SLIP_POS, SLIP_NEG, FREE = 0, 1, -1, 2


@nb.njit(**_JIT)
def motor_into(drv, friction, mode, x, u, tau, out):
    """The motor half of ẋ (3.1b) and the joint torque −τ_s for (3.1a), written into ``tau`` and
    ``out`` (out[:n] = q̇_r, out[2n:3n] = q̇_m, out[3n:] = q̈_m). ``mode[i]`` (KARNOPP only): STUCK —
    the motor is held, q̇_m = q̈_m = 0 (friction balances the net torque); SLIP_POS / SLIP_NEG — the
    Coulomb torque f_c⁺ / f_c⁻ held for the step, plus f_v q̇_m; FREE — the SIGN law at q̇_m."""
    n = drv.shape[1]
    for i in range(n):
        r = drv[0, i]
        ts = drv[1, i] * (x[i] - x[2 * n + i] / r) + drv[2, i] * (x[n + i] - x[3 * n + i] / r)
        tau[i] = -ts
        out[i] = x[n + i]
        qdm = x[3 * n + i]
        m = mode[i] if friction == KARNOPP else FREE
        if m == STUCK:
            out[2 * n + i] = 0.0
            out[3 * n + i] = 0.0
            continue
        fm = 0.0
        if friction != OFF:
            fm = drv[4, i] * qdm
            if m == SLIP_POS or (m == FREE and qdm > 0):
                fm += drv[5, i]
            elif m == SLIP_NEG or (m == FREE and qdm < 0):
                fm += drv[6, i]
        out[2 * n + i] = qdm
        out[3 * n + i] = (u[i] + ts / r - fm) / drv[3, i]


@nb.njit(**_JIT)
def decide_modes(drv, x, u, h, forced, mode):
    """Karnopp's stick/slip decision of every motor for one step h [s] from its start state x
    (pitom.control.friction). With the net torque T = u + r⁻¹τ_s (at q̇_m = 0) and the band
    Δv = h·max(f_c⁺, −f_c⁻)/J_m:

    - |q̇_m| ≤ Δv and f_c⁻ ≤ T ≤ f_c⁺: STUCK — q̇_m is set to 0 in x (in place);
    - |q̇_m| ≤ Δv, T beyond the static limit and the motor at rest or moving its way: it breaks
      away, SLIP_POS (T > f_c⁺) or SLIP_NEG (T < f_c⁻), its speed kept;
    - otherwise (outside the band, or inside it moving against T) it slips the way it moves.

    A motor marked in ``forced`` (it came to rest earlier in this step, see
    :func:`first_crossing`) is decided at rest: q̇_m ← 0, then STUCK or breakaway by T. STUCK and forced
    motors are marked in ``forced`` (a reversal within the step then stops them). h = 0: the
    continuous-time law, stick only at q̇_m = 0 exactly."""
    n = drv.shape[1]
    for i in range(n):
        r = drv[0, i]
        v = x[3 * n + i]
        band = h * max(drv[5, i], -drv[6, i]) / drv[3, i]
        if forced[i]:
            v = 0.0
            x[3 * n + i] = 0.0
        if abs(v) <= band:
            ts = drv[1, i] * (x[i] - x[2 * n + i] / r) + drv[2, i] * x[n + i]
            net = u[i] + ts / r
            if net > drv[5, i] and v >= 0:
                mode[i] = SLIP_POS
            elif net < drv[6, i] and v <= 0:
                mode[i] = SLIP_NEG
            elif drv[6, i] <= net <= drv[5, i]:
                mode[i] = STUCK
                forced[i] = True
                x[3 * n + i] = 0.0
            else:  # in the band, moving against a net torque beyond the limit: it reverses in this step
                mode[i] = SLIP_POS if v > 0 else SLIP_NEG
        else:
            mode[i] = SLIP_POS if v > 0 else SLIP_NEG


@nb.njit(**_JIT)
def derivatives_into(plant, mode, x, u, W, out):
    """ẋ of (3.1a)/(3.1b) written into ``out`` (see pitom.sim.plant for the equations); ``plant``: :func:`plant_data`."""
    parent, geom, drv, friction = plant
    n = drv.shape[1]
    tau = out[n : 2 * n]  # used as scratch for the joint torque, overwritten by q̈ below
    motor_into(drv, friction, mode, x, u, tau, out)
    qdd = aba(parent, geom, x[:n], x[n : 2 * n], tau, W)
    for i in range(n):
        out[n + i] = qdd[i]


@nb.njit(**_JIT)
def derivatives(plant, x, u, W):
    """ẋ at x; under KARNOPP the continuous-time law (band 0): a motor at exactly q̇_m = 0 sticks
    while its net torque is within [f_c⁻, f_c⁺]."""
    _, _, drv, friction = plant
    n = drv.shape[1]
    out = np.empty(x.shape[0])
    mode = np.full(n, FREE)
    y = x
    if friction == KARNOPP:
        y = x.copy()
        decide_modes(drv, y, u, 0.0, np.zeros(n, dtype=np.bool_), mode)
    derivatives_into(plant, mode, y, u, W, out)
    return out


@nb.njit(**_JIT)
def first_crossing(drv, mode, forced, x, y, h):
    """After a KARNOPP step of length h from x to y: the earliest time (0, h] at which a slipping
    motor not yet ``forced`` came to rest — its speed ended with the sign opposite to its held
    Coulomb torque; the time by linear interpolation of its speed, h·|v_0|/(|v_0| + |v_h|) — and
    that motor (0-based); (-1.0, -1) if none did. A ``forced`` motor (decided at rest in this step)
    that ends reversed had its net torque reverse within the step: it is stopped, q̇_m ← 0 in y
    (friction removes that kinetic energy; it never adds energy)."""
    n = drv.shape[1]
    tc = -1.0
    jc = -1
    for i in range(n):
        v0 = x[3 * n + i]
        v = y[3 * n + i]
        if (mode[i] == SLIP_POS and v < 0) or (mode[i] == SLIP_NEG and v > 0):
            if forced[i]:
                y[3 * n + i] = 0.0
                continue
            t = h * abs(v0) / (abs(v0) + abs(v))
            if jc < 0 or t < tc:
                tc = t
                jc = i
    return tc, jc


@nb.njit(**_JIT)
def _rk4_interval(plant, mode, x, u, h, W, K):
    """One classical RK4 step of length h from x under constant u and held modes, into y = K[4]
    (K (5, m): the stages k1..k4 and y)."""
    m = x.shape[0]
    k1, k2, k3, k4, y = K[0], K[1], K[2], K[3], K[4]
    derivatives_into(plant, mode, x, u, W, k1)
    for j in range(m):
        y[j] = x[j] + 0.5 * h * k1[j]
    derivatives_into(plant, mode, y, u, W, k2)
    for j in range(m):
        y[j] = x[j] + 0.5 * h * k2[j]
    derivatives_into(plant, mode, y, u, W, k3)
    for j in range(m):
        y[j] = x[j] + h * k3[j]
    derivatives_into(plant, mode, y, u, W, k4)
    for j in range(m):
        y[j] = x[j] + (h / 6.0) * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j])


@nb.njit(**_JIT)
def rk4(plant, x, u, h, substeps, W):
    """``substeps`` classical RK4 steps of size h/substeps under constant u; returns the new state.

    Under KARNOPP every motor's mode is decided at the start of each substep (:func:`decide_modes`,
    band of the substep) and held through its four stages; if a slipping motor comes to rest inside
    the substep (:func:`first_crossing`), the substep is cut at that time, the motor's speed set to 0,
    the modes decided again there (that motor at rest: stuck, or breakaway by its net torque) and
    the rest of the substep integrated the same way — at most one cut per motor. ``plant``: :func:`plant_data`."""
    m = x.shape[0]
    _, _, drv, friction = plant
    n = drv.shape[1]
    K = np.empty((5, m))  # the RK4 stages and their result y
    y = K[4]
    xs = np.empty(m)
    mode = np.full(n, FREE)
    forced = np.zeros(n, dtype=np.bool_)
    xn = x.copy()
    hs = h / substeps
    for _ in range(substeps):
        if friction != KARNOPP:
            _rk4_interval(plant, mode, xn, u, hs, W, K)
            xn[:] = y
            continue
        forced[:] = False
        left = hs
        xs[:] = xn
        for _cut in range(n + 1):
            decide_modes(drv, xs, u, hs, forced, mode)
            _rk4_interval(plant, mode, xs, u, left, W, K)
            tc, jc = first_crossing(drv, mode, forced, xs, y, left)
            if jc < 0:
                break
            _rk4_interval(plant, mode, xs, u, tc, W, K)
            y[3 * n + jc] = 0.0
            forced[jc] = True
            xs[:] = y
            left -= tc
        xn[:] = y
    return xn


@nb.njit(**_JIT)
def servo_checks(q_ref, q_link, q_m, limits, cmd, u_out, sat, sat_count, sat_max):
    """Drive saturation, the following-error checks and the saturation-time check of one tick.

    Writes the saturated torque into ``u_out`` and the saturation flags into ``sat``, counts
    consecutive saturated ticks in ``sat_count``. Returns (code, joint): code 0 ok, 1 following
    error |q_ref − q_m/r| beyond ``ferr`` (joint of the largest excess), 2 a motor saturated for more
    than ``sat_max`` ticks, 3 a non-finite (NaN) command (the drive outputs 0 N·m on that joint; the
    caller stops at once), 4 the link-side error |q_link − q_m/r| beyond the loose bound ``ferr2``
    (checked after code 1; ``ferr2`` = inf where there is none). ``limits`` rows: 1/r, following-error
    bound [rad], peak motor torque [N·m], the loose link-side bound [rad]."""
    n = q_ref.shape[0]
    rinv = limits[0]
    u_max = limits[2]
    for i in range(n):
        c = cmd[i]
        if c > u_max[i]:
            u_out[i] = u_max[i]
            sat[i] = True
        elif c < -u_max[i]:
            u_out[i] = -u_max[i]
            sat[i] = True
        else:
            u_out[i] = c
            sat[i] = not (c == c)  # a NaN command counts as saturated
            if not (c == c):
                u_out[i] = 0.0
    for i in range(n):
        if not (cmd[i] == cmd[i]):
            return 3, i
    jw = largest_excess(q_ref, q_m, rinv, limits[1])
    if jw >= 0:
        return 1, jw
    jw = largest_excess(q_link, q_m, rinv, limits[3])
    if jw >= 0:
        return 4, jw
    js = count_saturation(sat, sat_count, sat_max)
    if js >= 0:
        return 2, js
    return 0, -1


@nb.njit(**_JIT)
def largest_excess(q, q_m, rinv, bound):
    """The joint whose |q − q_m/r| exceeds ``bound`` the most (a NaN error counts as the largest), or −1."""
    worst = 0.0
    jw = -1
    for i in range(q.shape[0]):
        e = abs(q[i] - q_m[i] * rinv[i]) - bound[i]
        if e > worst or not (e == e):
            worst = e if e == e else np.inf
            jw = i
    return jw


@nb.njit(**_JIT)
def count_saturation(sat, sat_count, sat_max):
    """Advance the consecutive-saturation counters; returns the joint beyond sat_max ticks or -1."""
    jw = -1
    for i in range(sat.shape[0]):
        if sat[i]:
            sat_count[i] += 1
            if sat_count[i] > sat_max and jw < 0:
                jw = i
        else:
            sat_count[i] = 0
    return jw


@nb.njit(**_JIT)
def state_check(x, n, qd_runaway):
    """0 ok, 1 non-finite state, 2 runaway motor speed; with the joint (or -1)."""
    for j in range(x.shape[0]):
        if not np.isfinite(x[j]):
            return 1, j % n
    for i in range(n):
        if abs(x[3 * n + i]) > qd_runaway[i]:
            return 2, i
    return 0, -1


@nb.njit(**_JIT)
def rk4_checked(plant, x, u, h, substeps, W, qd_runaway):
    """:func:`rk4` followed by :func:`state_check`: (x_new, code, joint)."""
    xn = rk4(plant, x, u, h, substeps, W)
    code, j = state_check(xn, plant[2].shape[1], qd_runaway)
    return xn, code, j
