"""The thesis-mode planner of Section 5.2 as one compiled driver (numba): the orchestration of one plan.

:func:`plan` runs the stages of :meth:`pitom.planning.tvp.TVPPlanner.plan` in one call, on the kernels of
:mod:`._core` and :mod:`._dense` — the KLC (5.2.1.1), the boundary dynamics and (5.8), the initial
trajectory (5.9)–(5.13), the ramp prediction, the tuning (5.20)–(5.27) one switching point after the other
(or both at once), the joint-speed bound between the knots (5.5) and the checkpoints (5.20) — with the path
evaluation (5.3, :func:`pitom.path._compiled.cartesian_points`, ``cartesian_point``) and the dynamics evaluation (5.4,
:func:`pitom.robot._kernels.path_dynamics_into`) called from inside when the segment and the robot have
compiled kernels. It is a resumable state machine: it returns to Python, with a status code, where Python
must act, and Python calls it again with the same state to go on:

* ``C_POINT``: the path and the dynamics at ``st[S_NEED_S]`` are needed in dyn-table row ``st[S_NEED_ROW]``
  (a path or robot without compiled kernels: Python evaluates, fills the row, resumes);
* ``C_GROWN``: the tangent-peak check (:func:`._core.knot_pass`) inserted knots, evaluated inside as
  :func:`.klc._tangent_peak_knots` does (rows of ``grow``: s, ṡ_max (5.7), q, f', f''; ``st[S_NK]`` of them):
  Python sizes the KLC arrays and the switching-point grid to them and resumes at ``ST_KLC``;
* ``C_KNOTS``: the KLC from the compiled knots did not come out (a spline dip, a non-finite or zero tangent, an
  infeasible boundary, a failed evaluation): Python builds it (:func:`.klc.build_klc`), raises the error if there
  is one, and resumes at ``ST_SHAPE``;
* ``C_LOWER``: ``boundary_slopes`` is on: Python lowers the boundary speeds (:func:`._lower.lower`), places the
  ramps by the torque predicted along them (2 more DT) and resumes at ``ST_TUNE``;
* ``C_ERR_*``: an error whose message Python builds; ``C_DONE``: the plan, its shape and checkpoints.

Requested boundary speeds that need a lowering (sd_max, the KLC, (5.8), (5.11)/(5.13), the back-off from rest) are
lowered inside (:func:`._lower.lower`). The lowering events — of the boundary speeds, the tuning and the speed
bound — are returned as rows of ``events`` (E_* kinds here and in :mod:`._lower`), in the order they happened;
Python turns them into :class:`.tvp.Lowering` records. The state ``st`` is one float array with the named
slots S_* below.

:func:`plan_dense` is :func:`plan` followed, where it is done, by the first round of the default mode's dense guarantee
(:func:`._dense.guarantee_round`) in the same compiled call, its outcome in the G_* slots of a buffer; Python takes the
round from there or goes on with the rounds after it (:func:`pitom.planning.tvp._rounds`).

numba keys a function's on-disk cache by its own source file only: the driver is built in a factory whose
closure holds the sha256 of every module whose kernels or constants it uses (``SOURCE_MODULES``; see
:mod:`pitom.robot._kernels`).
"""

from __future__ import annotations

import hashlib

import numba as nb
import numpy as np

from ..path import _compiled as _pathc
from ..robot import _kernels
from . import _core, _dense, _lower, klc as _klc
from ._core import (F_DQ, I_A1, I_A2, I_SA, I_SC, I_SD0, I_SDF, I_V, SH_OK, T_ERROR, T_FIXED, T_FREE, T_NONE,
                    admissible, boundary_bounds, checkpoints, feasible_speed, klc_build, klc_grid, knot_pass,
                    largest_feasible, largest_feasible_speed, last_ramp, phase_times, predict_caps, shape, state_feasible,
                    tune)
from ._dense import _speed_scan, fixed_shape, free_shape, knot_rows, speed_bound, speed_caps, torque_rows, w_cap
from .klc import _MAX_PEAK_KNOTS, _PEAK_BASIS, _PEAK_TAU, BERNSTEIN

# stages (st[S_STAGE])
ST_KNOTS, ST_SHAPE, ST_PREDICT, ST_TUNE, ST_TUNE_A, ST_TUNE_C, ST_FINAL, ST_KLC = range(8)
# status codes
(C_DONE, C_POINT, C_KNOTS, C_LOWER, C_ERR_PATH, C_ERR_SA, C_ERR_SCALE, C_ERR_PREDICT_SCALE, C_ERR_DEGENERATE,
 C_ERR_KNOT_SPEED, C_ERR_LOWER, C_GROWN) = range(12)
# event kinds (rows of ``events`` (N_EVENTS, _lower.N_COLS): kind, old sd0, new sd0, old sdf, new sdf, λ;
# E_KNOT_CRUISE: kind, old, new cruise speed; the boundary-speed lowering's kinds 4–11: see _lower)
E_FREE_SA, E_FREE, E_KNOT_CRUISE, E_KNOT_FREE = range(4)
N_EVENTS = _lower.MAX_ROWS + 4  # the lowering's rows, then ≤ 4 of the tuning and the speed bound

# named slots of the state array st
(S_STAGE, S_COMPILED, S_SEQUENTIAL, S_INTERIOR, S_PREDICT, S_SLOPES, S_SD0, S_SDF, S_SD_MAX, S_CAP0, S_CAP1,
 S_KIND, S_NDT, S_NPATH, S_NEED_S, S_NEED_ROW, S_CASE_A, S_CASE, S_FALLBACK, S_NEV, S_STATIC, S_TA, S_TC,
 S_TF, S_A1, S_A2, S_ERR_S) = range(27)
S_SH = 27  # the current shape (7): sd0, sdf, a1, a2, v, s_a, s_c (the I_* order of _core)
S_SH0 = 34  # the shape that entered the tuning (7)
S_STEP1 = 41  # step 1 of the sequential tuning: w, sd0, a1, s_c, a2 (5)
S_SV = 46  # s of the dyn-table rows 0, s_a, s_c, 1 (4)
S_TUNED = 50  # the tuned shape before the ends and the speed bound (7; the interior gravity check's)
S_NCRIT = 57  # the KLC's critical points: crit[:st[S_NCRIT]]
S_NCP = 58  # the checkpoints: cp[:st[S_NCP]]
S_BACK_OFF = 59  # 1: the lowering's back-off from rest on (_lower.lower; 0 only for tests of a plan through rest)
S_LERR = 60  # a failed lowering (C_ERR_LOWER): its status (_lower.L_*), side, the shape's failure code and its s
S_NK = 64  # knots after the tangent-peak insertions of ST_KNOTS (C_GROWN)
N_ST = 65

_KNOT_NSUB = 16  # Hermite sub-samples per interval of the joint-speed bound (_dense.speed_bound, speed_caps)
_KNOT_SPEED_TOL = 1.0 + 1e-9
_KNOT_ITER = 8  # Newton steps of the fixed family in the joint-speed bound (_knot_speed)
# kernel constants (frozen into the compiled code; tvp's Python uses the same arrays)
_INTERIOR = 8  # predicted samples inside each phase checked by the tuning (no DT; _core.interior_samples)
_RHO_EVEN = np.arange(1, _INTERIOR + 1) / (_INTERIOR + 1)  # the even fractions ρ of every phase checked
_STATIC_GRID = np.linspace(0.0, 1.0, 65)[1:-1].copy()  # interior s of the static (gravity + Coulomb) screen
_USE_ALL = np.arange(4)  # dyn-table rows of the 4-point predictor (0, s_a, s_c, 1)
_USE_FIRST = np.array([0, 1, 3])  # the 3-point predictor of the first switching point (0, s_a, 1)
_USE_NONE = np.zeros(0, dtype=np.int64)  # no predictor (interior_check=False)
_BERN = BERNSTEIN.copy()
_PB, _PT = _PEAK_BASIS.copy(), _PEAK_TAU.copy()
_NO_GEO = np.zeros((0, 24))


def _sha(module) -> str:
    with open(module.__file__, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


# the sources of every kernel the driver calls and of the constants it freezes (klc: the Bernstein matrix and
# the tangent-peak basis) — the cache key, see the module docstring
SOURCE_MODULES = (_kernels, _pathc, _core, _dense, _lower, _klc)
SOURCES_SHA256 = "".join(_sha(m) for m in SOURCE_MODULES)


def _build(sources_sha256):
    # the helpers (and plan, which plan_dense calls) are module globals, not closure cells of plan: numba pickles
    # closure cells into the cache index key, and a dispatcher pickles with a per-process uuid (the key would never
    # match: a compile per process);
    # each helper holds sources_sha256 itself, as the kernels of the other modules are compiled into it too
    global _row, _copy_row, _event, _bterms, _tune_final, _end_cap, _knot_speed, _peak_knots, plan, plan_dense

    @nb.njit(cache=True, error_model="numpy", _nrt=False)  # no allocation: no reference counts (_kernels._LEAF)
    def _row(st, tab, f2, row, s, kin_parent, kin_geom, prm, grid_s, grid_q, dyn_parent, dyn_geom, drive, cw, dw, piv,
             qv):
        """Path (5.3) and dynamics (5.4) at s into dyn-table row ``row`` (the kernels' allocation-free forms, on the
        plan's scratch cw, dw, piv, qv): 0 done, else the status to return (C_POINT: Python evaluates;
        C_ERR_PATH: the path failed at s, Python re-evaluates to raise)."""
        sources_sha256  # noqa: B018  (the sources' hashes: a closure cell, so in the cache key)
        if st[S_COMPILED] == 0.0:
            st[S_NEED_S], st[S_NEED_ROW] = s, row
            return C_POINT
        q, dq, ddq = qv[0], qv[1], qv[2]
        code, detail = _pathc.cartesian_point(s, 0, kin_parent, kin_geom, prm, _NO_GEO, grid_s, grid_q, cw, piv, q, dq,
                                              ddq)
        st[S_NPATH] += 1
        if code != 0:
            st[S_ERR_S] = s
            return C_ERR_PATH
        # m, b, d, e, G; the joint trig of q the path point's chain left in cw (cartesian_point)
        if _kernels.path_dynamics_into(dyn_parent, dyn_geom, drive, q, dq, ddq, dw, tab[row], cw,
                                       62 + 30 * q.size) != 0:
            st[S_ERR_S] = s
            return C_ERR_PATH
        st[S_NDT] += 1
        for i in range(q.size):
            tab[row, F_DQ, i], f2[row, i] = dq[i], ddq[i]
        st[S_SV + row] = s
        return 0

    @nb.njit(cache=True, error_model="numpy")
    def _copy_row(st, tab, f2, dst, src):
        sources_sha256  # noqa: B018  (the sources' hashes: a closure cell, so in the cache key)
        tab[dst] = tab[src]
        f2[dst] = f2[src]
        st[S_SV + dst] = st[S_SV + src]

    @nb.njit(cache=True, error_model="numpy", _nrt=False)  # no allocation: no reference counts (_kernels._LEAF)
    def _event(st, events, kind, a, b, c, d, e):
        sources_sha256  # noqa: B018  (the sources' hashes: a closure cell, so in the cache key)
        n = int(st[S_NEV])
        if n < events.shape[0]:
            events[n, 0], events[n, 1], events[n, 2], events[n, 3], events[n, 4], events[n, 5] = kind, a, b, c, d, e
            st[S_NEV] = n + 1

    @nb.njit(cache=True, error_model="numpy")
    def _bterms(tab):
        sources_sha256  # noqa: B018  (the sources' hashes: a closure cell, so in the cache key)
        bt = np.empty((2, 4, tab.shape[2]))
        for f in range(4):
            bt[0, f] = tab[0, f]
            bt[1, f] = tab[3, f]
        return bt

    @nb.njit(cache=True, error_model="numpy")
    def _tune_final(st, tab, tau, fric, events, cur):
        """Section 5.2.2 on the whole table: the tuning (5.20)–(5.27) of ``cur`` with the 4-point
        interior predictor (if on); the free-boundary lowerings as events. Returns the case (T_ERROR: no scale)."""
        sources_sha256  # noqa: B018  (the sources' hashes: a closure cell, so in the cache key)
        sv = st[S_SV:S_SV + 4].copy()
        use = _USE_ALL if st[S_INTERIOR] != 0.0 else _USE_NONE
        code, out, lam, static = tune(0, cur, tab, tau, sv, use, fric, _RHO_EVEN, _STATIC_GRID)
        st[S_STATIC] = 1.0 if static else 0.0
        if code == T_ERROR:
            return T_ERROR
        if code == T_NONE:
            out = cur
        if code == T_FREE and (out[I_SD0] < cur[I_SD0] or out[I_SDF] < cur[I_SDF]):
            _event(st, events, E_FREE, cur[I_SD0], out[I_SD0], cur[I_SDF], out[I_SDF], lam)
        for k in range(7):
            st[S_SH + k] = out[k]
        return code

    @nb.njit(cache=True, error_model="numpy")
    def _end_cap(shp, kdq, kddq, qd):
        """The fixed family's cap w² on the joint speed (5.5) at the ends of the ramps, where the boundary speed
        is the joint's ṡ_max (5.7) (the KLC lowering puts it there): with K_i = ṡ_max,i² = q̇_max,i²/f'_i² and
        ṡ² = ṡ_0² + (w² − ṡ_0²) s/s_a on the first ramp (5.23), ṡ² ≤ K_i near s = 0 needs
        (w² − ṡ_0²)/s_a ≤ K_i'(0), K_i' = −2 q̇_max,i² sign(f'_i) f''_i/|f'_i|³ (mirrored at s = 1 on the last
        ramp). The sampled maxima approach such an end only in the limit (a double root of the bound: linear
        convergence of the caps of :func:`_dense.speed_caps`). Returns the cap on w² (inf if none)."""
        sources_sha256  # noqa: B018  (the sources' hashes: a closure cell, so in the cache key)
        cap = np.inf
        for end in range(2):
            x = shp[I_SA] if end == 0 else 1.0 - shp[I_SC]
            u0 = shp[I_SD0] ** 2 if end == 0 else shp[I_SDF] ** 2
            if not x > 0.0:
                continue
            k = 0 if end == 0 else kdq.shape[0] - 1
            for i in range(qd.size):
                g, m = kdq[k, i], kddq[k, i]
                if g == 0.0:
                    continue
                F = abs(g)
                K = qd[i] * qd[i] / (F * F)
                if u0 < K * (1.0 - 1e-9):
                    continue  # not at the joint's limit: the maximum is inside the ramp, the sampled caps find it
                dK = -2.0 * qd[i] * qd[i] * (m if g > 0.0 else -m) / (F * F * F)  # dK/ds at the end
                if end == 1:
                    dK = -dK  # towards the inside of the last ramp
                cap = min(cap, u0 + x * dK)
        return cap

    @nb.njit(cache=True, error_model="numpy")
    def _knot_speed(st, tab, f2, kdq, kddq, knots, tau, qd, events):
        """The joint speed (5.5) between the KLC knots (tvp docs, 1.7): the cubic Hermite of every f'_i through
        the knots and switching points bounds |f'_i| ṡ; where it exceeds q̇_max the TVP is lowered in the
        families of 5.2.2 — the cruise speed w (s_a, s_c kept), else λ (5.25) — to the largest value at which
        the torque at the boundaries and switching points (their DT rows) stays within the limits. Returns 0
        or C_ERR_KNOT_SPEED.

        The fixed family moves the speed maxima: on a ramp ṡ² = ρ w² + β (5.23) with β = ṡ_0²(1 − ρ) fixed, so
        lowering w lowers ṡ least where ρ is small, and the cap w² = (q̇_max,i²/F² − β)/ρ taken at the old
        maximum can leave another point of the ramp too fast (issue 13 sweep: planar2 Béziers up to 1.0124 ×
        q̇_max). The bound B(x)² = max over the points of (ρ x + β) F²/q̇_max² is convex and increasing in
        x = w², and that cap is the Newton step on B(x)² = 1 from the right, so it is repeated at the new
        maxima until the bound holds (≤ _KNOT_ITER steps; monotone, quadratic near the root), then λ (5.25),
        which scales ṡ² uniformly and leaves the maxima in place, for what is left. Where the bound is reached at an
        end of a ramp whose boundary speed is at the limit, the maxima converge to that end only linearly (a
        double root); :func:`_end_cap` gives that cap exactly."""
        sources_sha256  # noqa: B018  (the sources' hashes: a closure cell, so in the cache key)
        shp = st[S_SH:S_SH + 7].copy()
        s_a, s_c = shp[I_SA], shp[I_SC]
        rs, rph, F1, F2 = knot_rows(knots, kdq, kddq, s_a, tab[1, F_DQ], f2[1], s_c, tab[2, F_DQ], f2[2])
        if speed_bound(shp, rs, rph, F1, F2, qd, _KNOT_NSUB) <= _KNOT_SPEED_TOL:
            return 0
        dof = tau.size
        cs = np.empty(6)
        cph = np.empty(6, np.int64)
        ck = np.empty(6, np.int64)
        n = 0
        for ph in range(3):  # the exact torque rows: boundaries and both sides of each switching point
            a = 0.0 if ph == 0 else (s_a if ph == 1 else s_c)
            b = s_a if ph == 0 else (s_c if ph == 1 else 1.0)
            if b > a:
                cs[n], cph[n], ck[n] = a, ph, ph
                cs[n + 1], cph[n + 1], ck[n + 1] = b, ph, ph + 1
                n += 2
        M = np.empty((n, dof))
        B = np.empty((n, dof))
        D = np.empty((n, dof))
        E = np.empty((n, dof))
        for r in range(n):
            M[r], B[r], D[r], E[r] = tab[ck[r], 0], tab[ck[r], 1], tab[ck[r], 2], tab[ck[r], 3]
        cs, cph = cs[:n].copy(), cph[:n].copy()
        # the fixed family's rows (A w² + B σ + C, σ = sqrt(α w² + β)) do not depend on w: s_a, s_c, ṡ_0, ṡ_f kept
        _, _, _, A, Bc, C, al, be = torque_rows(shp, cs, cph, M, B, D, E)
        v = shp[I_V]
        ok = False
        # the caps of speed_caps (vmargin 0) of the current shape: one scan per shape gives the bound and the caps
        have, lam_c = False, np.nan
        if s_a > 0.0 and s_c < 1.0 and v > 0.0:
            w2_end = _end_cap(shp, kdq, kddq, qd)
            w_end = np.sqrt(w2_end) if w2_end > 0.0 else np.nan
            _, lam_c, w2_c, fok = _speed_scan(shp, rs, rph, F1, F2, qd, _KNOT_NSUB, 0.0, True)
            have = True
            for _ in range(_KNOT_ITER):  # Newton on B(w²)² = 1 from the right (docstring)
                wc = w_cap(w2_c, fok)
                if not w_end >= wc:  # nan (no cruise speed keeps an end within) wins too
                    wc = w_end
                if not (wc == wc and wc < shp[I_V]):
                    break
                w = largest_feasible_speed(A, Bc, C, al, be, tau, 1e-12 * v, wc)
                if not (w == w and w > 0.0):
                    break
                shp = fixed_shape(shp, w)
                vr, lam_c, w2_c, fok = _speed_scan(shp, rs, rph, F1, F2, qd, _KNOT_NSUB, 0.0, True)
                if vr <= _KNOT_SPEED_TOL:
                    ok = True
                    break
            if shp[I_V] < v:
                _event(st, events, E_KNOT_CRUISE, v, shp[I_V], 0.0, 0.0, 0.0)
        if not ok:  # λ (5.25) from the current shape: the maxima stay where they are
            lam_cap = lam_c if have else speed_caps(shp, rs, rph, F1, F2, qd, _KNOT_NSUB, 0.0)[0]
            if lam_cap < 1.0:
                P, Qc, R, _, _, _, _, _ = torque_rows(shp, cs, cph, M, B, D, E)
                lam = largest_feasible(P, Qc, R, tau, 1e-12, lam_cap)
                if not lam == lam:
                    return C_ERR_KNOT_SPEED
                new = free_shape(shp, lam)
                _event(st, events, E_KNOT_FREE, shp[I_SD0], new[I_SD0], shp[I_SDF], new[I_SDF], lam)
                shp = new
        for k in range(7):
            st[S_SH + k] = shp[k]
        return 0

    @nb.njit(cache=True, error_model="numpy")
    def _peak_knots(knots, q, dq, ddq, qd, grow, kin_parent, kin_geom, prm, grid_s, grid_q, cw, piv):
        """:func:`.klc._tangent_peak_knots` on the compiled path: up to _MAX_PEAK_KNOTS times, the knot the
        tangent-peak or chord check (:func:`._core.knot_pass`) asks for, evaluated (5.3) and inserted, with its
        ṡ_max (5.7) as :func:`.dynamics.velocity_limit`. Writes the rows s, ṡ_max, q, f', f'' into ``grow`` and
        returns their count, or 0 where Python must build the KLC (a failed or non-finite evaluation, a zero
        tangent)."""
        sources_sha256  # noqa: B018  (the sources' hashes: a closure cell, so in the cache key)
        dof = qd.size
        sa, qa, da, dda = knots.copy(), q.copy(), dq.copy(), ddq.copy()
        qn, dqn, ddqn = np.empty(dof), np.empty(dof), np.empty(dof)
        for _ in range(_MAX_PEAK_KNOTS):
            status, _, k, s_new = knot_pass(sa, qa, da, dda, qd, _PB, _PT)
            if status == 2 or status == 3:
                return 0
            if k < 0:
                break
            code, _ = _pathc.cartesian_point(s_new, 0, kin_parent, kin_geom, prm, _NO_GEO, grid_s, grid_q, cw, piv,
                                             qn, dqn, ddqn)
            if code != 0:
                return 0
            for i in range(dof):
                if not (np.isfinite(qn[i]) and np.isfinite(dqn[i]) and np.isfinite(ddqn[i])):
                    return 0
            K = sa.size
            s2, q2, d2, dd2 = np.empty(K + 1), np.empty((K + 1, dof)), np.empty((K + 1, dof)), np.empty((K + 1, dof))
            for j in range(K + 1):  # np.insert at k + 1
                src = j if j <= k else j - 1
                if j == k + 1:
                    s2[j], q2[j], d2[j], dd2[j] = s_new, qn, dqn, ddqn
                else:
                    s2[j], q2[j], d2[j], dd2[j] = sa[src], qa[src], da[src], dda[src]
            sa, qa, da, dda = s2, q2, d2, dd2
        K = sa.size
        for j in range(K):
            best = np.inf  # (5.7): min_i |q̇_max,i|/|f'_i|, inf where f' = 0 (velocity_limit)
            for i in range(dof):
                a = abs(da[j, i])
                r = abs(qd[i]) / a if a > 0 else np.inf
                if r < best:
                    best = r
            if not np.isfinite(best):
                return 0
            grow[j, 0], grow[j, 1] = sa[j], best
            grow[j, 2:2 + dof] = qa[j]
            grow[j, 2 + dof:2 + 2 * dof] = da[j]
            grow[j, 2 + 2 * dof:2 + 3 * dof] = dda[j]
        return K

    @nb.njit(cache=True, error_model="numpy")
    def plan(st, tab, f2, events, cp, knots, values, coef, crit, kdq, kddq, xs, tau, qd, fric, grow,
             kin_parent, kin_geom, prm, grid_s, grid_q, dyn_parent, dyn_geom, drive):
        """Run the planner from stage st[S_STAGE] until it is done or needs Python (see the module docstring);
        returns the status code. Written in place (no arrays returned: boxing one costs about a microsecond):
        at ST_KNOTS the KLC at the knots — ṡ_max ``values`` (K,), spline coefficients ``coef`` (4, K − 1),
        critical points ``crit[:st[S_NCRIT]]`` (buffer ≥ 2(K − 1)) — and f', f'' at the knots ``kdq``, ``kddq``
        (K, dof); when done the checkpoints ``cp[:st[S_NCP]]`` (buffer (6, 3 + dof)): s, ṡ, s̈, torque (5.20).
        ``grow`` (K + _MAX_PEAK_KNOTS, 2 + 3 dof): the knots of C_GROWN."""
        sources_sha256  # noqa: B018  (the kernels' source hashes: a closure cell, so in the cache key)
        dof = tau.size
        cv = crit[:int(st[S_NCRIT])]
        # the scratch of the path and dynamics kernels (pitom.path._compiled.cart_work_size,
        # pitom.robot._kernels.dyn_work_size), allocated once per call
        cw = np.empty(62 + 32 * dof)
        dw = np.empty(51 * dof + 12)
        piv = np.empty(6, dtype=np.int64)
        qv = np.empty((3, dof))
        args = (kin_parent, kin_geom, prm, grid_s, grid_q, dyn_parent, dyn_geom, drive, cw, dw, piv, qv)
        k2 = k2s = nsl = np.empty(0)  # KLC² on the grid xs (klc_grid), once per call
        while True:
            stage = int(st[S_STAGE])
            if stage == ST_KNOTS:  # 5.2.1.1: f at the even knots, (5.7), the spline; the boundary DTs (5.4)
                code, k, detail, out, kcs = _pathc.cartesian_points_cs(knots, kin_parent, kin_geom, prm, _NO_GEO,
                                                                       grid_s, grid_q)
                if code != 0:
                    return C_KNOTS
                q, dq, ddq = out[0], out[1], out[2]
                status, v_arr, kk, s_new = knot_pass(knots, q, dq, ddq, qd, _PB, _PT)
                nk = 0
                if status == 1 and grow.shape[0] > 0:  # knots to insert: evaluated here (C_GROWN)
                    nk = _peak_knots(knots, q, dq, ddq, qd, grow, kin_parent, kin_geom, prm, grid_s, grid_q, cw, piv)
                    if nk == 0:
                        return C_KNOTS
                elif status != 0:
                    return C_KNOTS
                K = knots.size
                for w in range(2):
                    kw = 0 if w == 0 else K - 1
                    row = 0 if w == 0 else 3
                    d = tab[row]  # m, b, d, e, G
                    if _kernels.path_dynamics_into(dyn_parent, dyn_geom, drive, q[kw], dq[kw], ddq[kw], dw, d, kcs,
                                                   2 * dof * kw) != 0:  # the knot's joint trig from the path's chain
                        return C_KNOTS
                    for i in range(dof):
                        tab[row, F_DQ, i], f2[row, i] = dq[kw, i], ddq[kw, i]
                    rest = st[S_SD0] == 0.0 if w == 0 else st[S_SDF] == 0.0
                    if not state_feasible(d[0], d[1], d[2], d[3], d[4], tau, rest):
                        return C_KNOTS
                if nk > 0:  # the ends are the even knots' (insertions are interior): Python sizes the arrays
                    st[S_NK] = nk
                    st[S_STAGE] = ST_KLC
                    return C_GROWN
                c_, cr_, vmin, s_bad = klc_build(knots, v_arr)
                if not vmin > 0:
                    return C_KNOTS
                st[S_NDT] += 2
                values[:] = v_arr
                coef[:, :] = c_
                crit[:cr_.size] = cr_
                st[S_NCRIT] = cr_.size
                cv = crit[:cr_.size]
                kdq[:, :] = dq
                kddq[:, :] = ddq
                st[S_STAGE] = ST_SHAPE
            elif stage == ST_KLC:  # after C_GROWN: the spline through the grown knots (values: ṡ_max there, 5.7)
                c_, cr_, vmin, s_bad = klc_build(knots, values)
                if not vmin > 0:
                    return C_KNOTS  # a dip: Python's refinement (klc._klc_refined)
                st[S_NDT] += 2
                coef[:, :] = c_
                crit[:cr_.size] = cr_
                st[S_NCRIT] = cr_.size
                cv = crit[:cr_.size]
                st[S_STAGE] = ST_SHAPE
            elif stage == ST_SHAPE:  # the requested speeds as they are if they have a shape, else lowered
                sd0, sdf, vmax = st[S_SD0], st[S_SDF], st[S_SD_MAX]
                if st[S_SLOPES] != 0.0:
                    return C_LOWER
                bt = _bterms(tab)
                if k2.size == 0:
                    k2, k2s, nsl = klc_grid(xs, knots, coef)
                low = sd0 > vmax or sdf > vmax or sd0 > values[0] or sdf > values[-1]
                if not low:
                    low = feasible_speed(bt, 0, tau, sd0, np.nan) < sd0 or feasible_speed(bt, 1, tau, sdf, np.nan) < sdf
                if not low:
                    caps = np.array([np.nan, np.nan, vmax])
                    sts, side, reason, kb, out6 = shape(sd0, sdf, bt, tau, caps, xs, k2, k2s, nsl, knots, coef, cv,
                                                        _BERN)
                    # no shape, or one through rest inside (the back-off): the lowering
                    low = sts != SH_OK or ((sd0 > 0.0 or sdf > 0.0) and not out6[2] > 0.0 and 0.0 < out6[3]
                                           and out6[4] < 1.0)
                if low:
                    code, nev, sd0, sdf, out6, side, reason, rs = _lower.lower(
                        sd0, sdf, vmax, values[0], values[-1], bt, tau, xs, k2, k2s, nsl, knots, coef, cv, _BERN,
                        st[S_BACK_OFF] != 0.0, events, int(st[S_NEV]))
                    st[S_NEV] = nev
                    if code != _lower.L_OK:
                        st[S_LERR], st[S_LERR + 1], st[S_LERR + 2], st[S_LERR + 3] = code, side, reason, rs
                        return C_ERR_LOWER
                a1, a2, v, s_a, s_c, kind = out6[0], out6[1], out6[2], out6[3], out6[4], out6[5]
                sh = st[S_SH:S_SH + 7]
                sh[I_SD0], sh[I_SDF], sh[I_A1], sh[I_A2], sh[I_V], sh[I_SA], sh[I_SC] = sd0, sdf, a1, a2, v, s_a, s_c
                st[S_SD0], st[S_SDF] = sd0, sdf
                st[S_KIND] = kind
                st[S_CAP0], st[S_CAP1] = np.nan, np.nan
                st[S_STAGE] = ST_PREDICT
            elif stage == ST_PREDICT:  # predict_ramps (beyond the seed): the capped shape if predicted shorter
                if st[S_PREDICT] != 0.0:
                    sd0, sdf = st[S_SD0], st[S_SDF]
                    bt = _bterms(tab)
                    if k2.size == 0:
                        k2, k2s, nsl = klc_grid(xs, knots, coef)
                    shv = st[S_SH:S_SH + 7].copy()
                    code, new, pc = predict_caps(sd0, sdf, shv, bt, tau, xs, k2, k2s, nsl, knots, coef, cv, _BERN,
                                                 st[S_SD_MAX])
                    if code == 3:
                        return C_ERR_PREDICT_SCALE
                    if code == 4:
                        for k in range(7):
                            st[S_SH + k] = new[k]
                        return C_ERR_DEGENERATE
                    if code == 1:
                        sh = st[S_SH:S_SH + 7]
                        sh[I_A1], sh[I_A2], sh[I_V], sh[I_SA], sh[I_SC] = new[0], new[1], new[2], new[3], new[4]
                        st[S_KIND] = new[5]
                        st[S_CAP0], st[S_CAP1] = pc[0], pc[1]
                    else:
                        st[S_CAP0], st[S_CAP1] = np.nan, np.nan
                st[S_STAGE] = ST_TUNE
            elif stage == ST_TUNE:  # 5.2.2: the DT at s_a (and at s_c for the simultaneous tuning), once each (5.20)
                for k in range(7):
                    st[S_SH0 + k] = st[S_SH + k]
                st[S_SV], st[S_SV + 3] = 0.0, 1.0
                st[S_FALLBACK] = 0.0
                st[S_STAGE] = ST_TUNE_A
                c = _row(st, tab, f2, 1, st[S_SH + I_SA], *args)
                if c != 0:
                    return c
            elif stage == ST_TUNE_A:
                sh0 = st[S_SH0:S_SH0 + 7].copy()
                s_a, s_c = sh0[I_SA], sh0[I_SC]
                cruise0 = s_c > s_a
                st[S_STAGE] = ST_TUNE_C
                if st[S_SEQUENTIAL] == 0.0:  # both switching points pinned (TuningMode.SIMULTANEOUS)
                    st[S_CASE_A] = T_NONE
                    st[S_FALLBACK] = 1.0
                    if cruise0:
                        c = _row(st, tab, f2, 2, s_c, *args)
                        if c != 0:
                            return c
                    else:
                        _copy_row(st, tab, f2, 2, 1)
                    continue
                # the sequential tuning (docs/planning.md 1.6), still ≤ 4 DT. Step 1: the torque at s_a (5.20) with
                # the first ramp and the following phase, and inside the first ramp predicted from the DTs at 0, s_a,
                # 1; if a limit is exceeded, the fixed-boundary rescaling with s_a pinned (5.23)/(5.24), else the free
                # one on [0, s_a] (5.25)-(5.27): the cruise speed w. Step 2: the last ramp from w with the end's
                # extreme acceleration (5.8), at s_c' (the initial s_c when step 1 changed nothing), DT there. Step 3
                # (ST_TUNE_C): the tuning with s_a, s_c' fixed. If s_c' is not admissible, the simultaneous tuning
                # on the initial switching points.
                _copy_row(st, tab, f2, 2, 1)
                sv = st[S_SV:S_SV + 4].copy()
                use = _USE_FIRST if st[S_INTERIOR] != 0.0 else _USE_NONE
                code, first, lam, _ = tune(1, sh0, tab, tau, sv, use, fric, _RHO_EVEN, _STATIC_GRID)
                if code == T_ERROR:
                    return C_ERR_SA
                w, sd0, a1 = first[0], first[1], first[2]
                st[S_CASE_A] = code
                if code == T_FREE and sd0 < sh0[I_SD0]:
                    _event(st, events, E_FREE_SA, sh0[I_SD0], sd0, sh0[I_SDF], sh0[I_SDF], lam)
                keep_c = False
                if code == T_NONE:
                    xc, a2, keep_c = s_c, sh0[I_A2], True
                else:  # the last ramp from w with the end's extreme acceleration (5.8)
                    bt = _bterms(tab)
                    code2, xc, a2 = last_ramp(w, sh0, bt, tau, st[S_CAP1], knots, coef, cv, _BERN)
                    if code2 != 1:  # not admissible: the simultaneous tuning on the initial switching points
                        st[S_FALLBACK] = 1.0
                        if cruise0:
                            c = _row(st, tab, f2, 2, s_c, *args)
                            if c != 0:
                                return c
                        continue
                step = st[S_STEP1:S_STEP1 + 5]
                step[0], step[1], step[2], step[3], step[4] = w, sd0, a1, xc, a2
                if keep_c:
                    if cruise0:
                        c = _row(st, tab, f2, 2, s_c, *args)
                        if c != 0:
                            return c
                elif xc >= 1.0:
                    _copy_row(st, tab, f2, 2, 3)
                elif xc <= s_a:
                    pass  # row 2 is dA already
                else:
                    c = _row(st, tab, f2, 2, xc, *args)
                    if c != 0:
                        return c
            elif stage == ST_TUNE_C:  # the tuning with the DTs of 0, s_a, s_c, 1
                sh0 = st[S_SH0:S_SH0 + 7].copy()
                if st[S_FALLBACK] != 0.0:
                    cur = sh0
                else:
                    step = st[S_STEP1:S_STEP1 + 5]
                    cur = sh0.copy()
                    cur[I_SD0], cur[I_A1], cur[I_A2], cur[I_V], cur[I_SC] = step[1], step[2], step[4], step[0], step[3]
                case = _tune_final(st, tab, tau, fric, events, cur)
                if case == T_ERROR:
                    for k in range(7):
                        st[S_SH + k] = cur[k]
                    return C_ERR_SCALE
                caseA = int(st[S_CASE_A]) if st[S_FALLBACK] == 0.0 else T_NONE
                st[S_CASE] = max(caseA, case)
                st[S_STAGE] = ST_FINAL
            else:  # ST_FINAL: region, the ends, the joint-speed bound between knots, phase times, checkpoints
                sh = st[S_SH:S_SH + 7]
                if st[S_CASE] == T_FREE:  # the region (5.12) of the rescaled boundary states
                    bt = _bterms(tab)
                    sd0, sdf = sh[I_SD0], sh[I_SDF]
                    a0min, a0max = boundary_bounds(bt, 0, tau, sd0, st[S_CAP0])
                    afmin, afmax = boundary_bounds(bt, 1, tau, sdf, st[S_CAP1])
                    ok, kind, _, _ = admissible(sd0 * sd0, sdf * sdf, a0max, a0min, afmin, afmax)
                    if ok:
                        st[S_KIND] = kind
                for k in range(7):
                    st[S_TUNED + k] = sh[k]
                # a phase of zero length ends at the speed it starts with: a switching point snapped onto an
                # end (docs 1.5)
                # leaves a ramp of zero length whose speeds differ by rounding; the cruise is the end's speed then,
                # the ramp into it rebuilt from (5.23)
                sd0, sdf, v, a1, a2, s_a, s_c = sh[I_SD0], sh[I_SDF], sh[I_V], sh[I_A1], sh[I_A2], sh[I_SA], sh[I_SC]
                # (also a cruise to an end: s_c = 1 with s_a < 1 left ṡ(t_f) = v off sdf by 1.6e-12 relative on a
                # planar2 Bézier, issue 13 sweep item 6)
                if s_c >= 1.0 and v != sdf:
                    sh[I_V] = sdf
                    sh[I_A1] = (sdf * sdf - sd0 * sd0) / (2.0 * s_a) if s_a > 0.0 else 0.0
                elif s_a <= 0.0 and v != sd0:
                    sh[I_V] = sd0
                    sh[I_A2] = (sdf * sdf - sd0 * sd0) / (2.0 * (1.0 - s_c)) if s_c < 1.0 else 0.0
                c = _knot_speed(st, tab, f2, kdq, kddq, knots, tau, qd, events)
                if c != 0:
                    return c
                sd0, sdf, v, s_a, s_c = sh[I_SD0], sh[I_SDF], sh[I_V], sh[I_SA], sh[I_SC]
                t_a, t_c, t_f = phase_times(sh)
                if not np.isfinite(t_f):
                    return C_ERR_DEGENERATE
                a1 = 0.0 if t_a == 0 else (v - sd0) / t_a
                a2 = 0.0 if t_f == t_c else (sdf - v) / (t_f - t_c)
                st[S_TA], st[S_TC], st[S_TF], st[S_A1], st[S_A2] = t_a, t_c, t_f, a1, a2
                out = checkpoints(tab, sd0, sdf, a1, a2, v, s_a, s_c)
                cp[:out.shape[0]] = out
                st[S_NCP] = out.shape[0]
                return C_DONE

    @nb.njit(cache=True, error_model="numpy")
    def plan_dense(st, tab, f2, events, cp, knots, values, coef, crit, kdq, kddq, xs, tau, qd, fric, grow,
                   kin_parent, kin_geom, prm, grid_s, grid_q, dyn_parent, dyn_geom, drive, gout, k, nmin, nsub,
                   vmargin, accept, tighten, free_only, cpos, cneg, no_geo):
        """:func:`plan`, and where it is done (C_DONE) the first round of the default mode's dense guarantee
        (:func:`._dense.guarantee_round`, the fixed family (5.23) else the free one (5.25), ``k`` intervals, ≥ ``nmin``
        per phase) on the plan's shape ``st[S_SH:S_SH + 7]`` and its dyn table (tab, f2, the rows' s
        ``st[S_SV:S_SV + 4]``), in the same call — what :func:`pitom.planning.tvp._rounds` passes for the first round,
        for a segment and a robot with compiled kernels (``free_only`` False; ``no_geo`` tvp's empty pose-law rows: passed,
        not frozen here, so the round is the specialization Python's calls use, not a second one of a readonly array and
        a literal). One call instead of two: no Python and no second dispatch between them, and one compiled library
        holding the path (5.3) and dynamics (5.4) kernels both use. Returns
        :func:`plan`'s status; when it is C_DONE the round's outcome is in ``gout`` (the G_* slots below); any other
        status leaves ``gout`` as it was (Python goes on as after :func:`plan`, and calls this again to resume)."""
        sources_sha256  # noqa: B018  (the kernels' source hashes: a closure cell, so in the cache key)
        code = plan(st, tab, f2, events, cp, knots, values, coef, crit, kdq, kddq, xs, tau, qd, fric, grow, kin_parent,
                    kin_geom, prm, grid_s, grid_q, dyn_parent, dyn_geom, drive)
        if code != C_DONE:
            return code
        shp = st[S_SH:S_SH + 7].copy()
        rc, ok, shp2, est, vr, _lim, _alls, _allE, n_p, n_dt, same = _dense.guarantee_round(
            shp, k, nmin, nsub, vmargin, accept, tighten, free_only, tau, qd, cpos, cneg, kin_parent, kin_geom, prm, no_geo,
            grid_s, grid_q, dyn_parent, dyn_geom, drive, tab, f2, st[S_SV:S_SV + 4])
        gout[G_CODE], gout[G_OK], gout[G_EST], gout[G_VR] = rc, 1.0 if ok else 0.0, est, vr
        gout[G_NPATH], gout[G_NDT], gout[G_SAME] = n_p, n_dt, 1.0 if same else 0.0
        for i in range(7):
            gout[G_SH + i] = shp2[i]
        return code

    return plan, plan_dense


# the slots of plan_dense's gout (the first dense round, _dense.guarantee_round's outputs): its code (≠ 0: a sample
# failed), ok, the estimate, the speed ratio, path evaluations, DTs, same (1: accepted as it is, tvp._rounds' test),
# the new shape (7)
G_CODE, G_OK, G_EST, G_VR, G_NPATH, G_NDT, G_SAME, G_SH = range(8)
N_GOUT = G_SH + 7

plan, plan_dense = _build(SOURCES_SHA256)
