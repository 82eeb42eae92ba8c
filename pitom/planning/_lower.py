"""The boundary-speed lowering of the thesis-mode planner as compiled code (numba): called by the driver
(:func:`._driver.plan`) when the requested boundary speeds have no initial trajectory as they are, and by
:meth:`.tvp.TVPPlanner._lower` before ``boundary_slopes`` places the ramps.

:func:`lower` takes the request (ṡ_0, ṡ_f) down, each step reported as an event row, until the initial
trajectory (5.9)–(5.13) of 5.2.1.3 exists (:func:`._core.shape`):

1. at each boundary, in this order: the path-speed cap ``sd_max``, the KLC at the boundary (5.7), the largest
   speed at which (5.8) leaves a torque-feasible acceleration (:func:`._core.feasible_speed`);
2. rounds (≤ :data:`MAX_LOWERINGS`) of one-sided lowering — the side the shape's failure names, by 50 bisection
   steps as far as that failure goes away (:func:`._core.bisect_speeds`) — or, for equal speeds with no
   single switch (5.11), both by one factor; after every both-sides lowering each side is raised back towards
   the request as far as a shape exists (:func:`_raise_back`). A round without progress (1e-9 relative: the
   9-digit message) ends them; both are then lowered by one factor to the largest at which a shape exists, and
   raised back;
3. the back-off from rest (beyond the seed, docs/planning.md 1.4 (vii)): a shape through rest inside the segment
   (v = 0, 0 < s_a ≤ s_c < 1) is replaced by the one at k ṡ_0, k ṡ_f for the largest factor k of
   :data:`BACK_OFF` whose predicted tuned duration (:func:`._core.back_off_durations`) is within
   :data:`BACK_OFF_SLACK` of the fastest candidate below the shape's own.

The events are rows (kind, o0, n0, of, nf, x, y, z) of the driver's ``events`` buffer after its own kinds: for one
side (E_SD_MAX, E_KLC, E_ACC, E_SIDE, E_RAISE) the old and new speed in o0, n0 and the side in x; E_SIDE: y the
shape's failure code (``_core.F_*``), z the s of a (5.13) failure; E_RAISE: y the speed the bisection went towards;
E_BOTH, E_BOTH_NC (one factor for both; NC: after one-sided rounds without progress): old and new of both sides, x the
failure code, y its s; E_BACK_OFF: both sides, x the shape's own predicted duration, y the candidate's, z the
factor. :mod:`.tvp` writes the :class:`.tvp.Lowering` records and their messages from them. Failures return a
status (L_*) with the side and the shape's failure; :mod:`.tvp` raises the PlanningError naming them.

numba keys a function's on-disk cache by its own source file only: the functions are built in a factory whose
closure holds the sha256 of :mod:`._core`, whose kernels are compiled into them (as :mod:`._dense`).
"""

from __future__ import annotations

import hashlib

import numba as nb
import numpy as np

from . import _core
from ._core import EXISTS, F_LAMBDA, SH_OK, V_BOTH, back_off_durations, bisect_speeds, feasible_speed, shape, speeds_pass

_JIT = dict(cache=True, error_model="numpy")  # no fastmath: NaN and inf as in numpy

# event kinds: after the driver's E_FREE_SA, E_FREE, E_KNOT_CRUISE, E_KNOT_FREE (0–3)
E_SD_MAX, E_KLC, E_ACC, E_SIDE, E_BOTH, E_BOTH_NC, E_RAISE, E_BACK_OFF = range(4, 12)
N_COLS = 8  # columns of an event row
# at most 6 (step 1) + 3 a round (a both-sides lowering and two raises) × MAX_LOWERINGS + 3 (the final joint
# lowering and its raises) + 1 (back-off) = 34 rows; the driver's buffer holds them and its own (≤ 4)
MAX_ROWS = 34
# statuses of lower: a shape; none even at rest (the failure of both sides, or of the final joint lowering); none
# with the named side at 0; no shape where the lowering ended (a bisection's invariant broken: not expected)
L_OK, L_AT_REST, L_SIDE_ZERO, L_NO_SHAPE = range(4)
MAX_LOWERINGS = 8  # rounds of step 2 before the joint lowering
# the factors of the back-off (geometric towards 1: the cruise speed rises steeply just below the edge)
BACK_OFF = np.array([0.9999, 0.9995, 0.999, 0.998, 0.995, 0.99, 0.98, 0.95, 0.9, 0.8, 0.6, 0.4, 0.2, 0.0])
BACK_OFF_SLACK = 0.05  # relative: a factor predicted within 5 % of the fastest one keeps the higher junction speed
_STEPS = 50  # bisection halvings


def _sha(module) -> str:
    with open(module.__file__, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


SOURCES_SHA256 = _sha(_core)


def _build(sources_sha256):
    # module globals, not closure cells of each other (a dispatcher in a closure pickles with a per-process uuid);
    # each holds sources_sha256 itself (the kernels of _core are compiled into it)
    global _ev, _raise_back, lower

    @nb.njit(**_JIT)
    def _ev(events, n, kind, o0, n0, of, nf, x, y, z):
        """Event row n (MAX_ROWS bounds the rows a lowering writes; the buffer is sized for them). Returns n + 1."""
        sources_sha256  # noqa: B018  (the sources' hashes: a closure cell, so in the cache key)
        r = events[n]
        r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7] = kind, o0, n0, of, nf, x, y, z
        return n + 1

    @nb.njit(**_JIT)
    def _raise_back(sd0, sdf, req0, reqf, events, n, bt, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern):
        """After a both-sides lowering to (sd0, sdf): if a shape exists there, raise sd0, then sdf, by bisection
        towards (req0, reqf), the speeds that entered step 2 (never above them), as far as a shape exists; each
        raise by more than 1e-9 relative is an event. Bisection keeps a value where a shape exists, so the result
        has one; the set of such speeds need not be an interval, so it is the value bisection finds, not
        necessarily the largest. Returns (sd0, sdf, n)."""
        sources_sha256  # noqa: B018
        ok = shape(sd0, sdf, bt, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern)[0]
        if ok != SH_OK:
            return sd0, sdf, n
        for side in range(2):  # side 0, 1: V_FIRST, V_LAST
            cur, top = (sd0, req0) if side == 0 else (sdf, reqf)
            if not top > cur:
                continue
            if speeds_pass(side, EXISTS, sd0, sdf, top, bt, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern):
                new = top
            else:
                new = bisect_speeds(side, EXISTS, sd0, sdf, cur, top, _STEPS, bt, tau, caps, xs, k2, k2s, nsl, knots,
                                    coef, crit, bern)
            if not new > cur * (1.0 + 1e-9):
                continue  # no report of a no-op
            n = _ev(events, n, E_RAISE, cur, new, np.nan, np.nan, side, top, np.nan)
            if side == 0:
                sd0 = new
            else:
                sdf = new
        return sd0, sdf, n

    @nb.njit(**_JIT)
    def lower(sd0, sdf, vmax, kl0, kl1, bt, tau, xs, k2, k2s, nsl, knots, coef, crit, bern, back_off, events, n):
        """The lowering of the module docstring from the request (sd0, sdf), this plan's sd_max ``vmax``, the KLC
        at the ends kl0, kl1 (5.7), the boundary terms ``bt`` (2, 4, dof) and the shape kernel's KLC arguments;
        ``back_off``: step 3 on. Events from row n of ``events``. Returns (status, n, sd0, sdf, out, side, reason,
        s): the speeds reached and ``out`` = (a1, a2, v, s_a, s_c, kind) of their shape (:func:`._core.shape`); on
        failure the side that failed (0, 1, 2 = both) and the shape's failure code, with its s for (5.13)."""
        sources_sha256  # noqa: B018
        caps = np.array([np.nan, np.nan, vmax])  # no ramp caps while lowering
        for which in range(2):  # 1. sd_max, the KLC (5.7), (5.8)
            val = sd0 if which == 0 else sdf
            kl = kl0 if which == 0 else kl1
            if val > vmax:
                n = _ev(events, n, E_SD_MAX, val, vmax, np.nan, np.nan, which, np.nan, np.nan)
                val = vmax
            if val > kl:
                n = _ev(events, n, E_KLC, val, kl, np.nan, np.nan, which, np.nan, np.nan)
                val = kl
            new = feasible_speed(bt, which, tau, val, np.nan)
            if new < val:
                n = _ev(events, n, E_ACC, val, new, np.nan, np.nan, which, np.nan, np.nan)
                val = new
            if which == 0:
                sd0 = val
            else:
                sdf = val
        req0, reqf = sd0, sdf
        sts, side, reason, kb, out = -1, 0, 0, 0, np.zeros(6)
        for _ in range(MAX_LOWERINGS):  # 2. one side at a time, or both for equal speeds (5.11)
            sts, side, reason, kb, out = shape(sd0, sdf, bt, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern)
            if sts == SH_OK:
                break
            rs = xs[kb] if reason == F_LAMBDA else np.nan
            if side == 2:  # lower both boundary speeds by one factor
                if not speeds_pass(V_BOTH, 2, sd0, sdf, 0.0, bt, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern):
                    return L_AT_REST, n, sd0, sdf, out, 2, reason, rs
                a = bisect_speeds(V_BOTH, 2, sd0, sdf, 0.0, 1.0, _STEPS, bt, tau, caps, xs, k2, k2s, nsl, knots, coef,
                                  crit, bern)
                new0, newf = a * sd0, a * sdf
                if not (new0 < sd0 * (1.0 - 1e-9) or newf < sdf * (1.0 - 1e-9)):
                    sts = -1
                    break  # no progress: to the joint lowering below
                n = _ev(events, n, E_BOTH, sd0, new0, sdf, newf, reason, rs, np.nan)
                sd0, sdf, n = _raise_back(new0, newf, req0, reqf, events, n, bt, tau, caps, xs, k2, k2s, nsl, knots,
                                          coef, crit, bern)
                continue
            cur = sd0 if side == 0 else sdf
            # a pass is a shape or a failure naming the other side (side 0, 1: V_FIRST, V_LAST)
            if cur <= 0.0 or not speeds_pass(side, side, sd0, sdf, 0.0, bt, tau, caps, xs, k2, k2s, nsl, knots, coef,
                                             crit, bern):
                other = sdf if side == 0 else sd0
                if other > 0.0:  # lowering this side cannot help: try the other one
                    side = 1 - side
                    cur = other
                if cur <= 0.0 or not speeds_pass(side, side, sd0, sdf, 0.0, bt, tau, caps, xs, k2, k2s, nsl, knots,
                                                 coef, crit, bern):
                    return L_SIDE_ZERO, n, sd0, sdf, out, side, reason, rs
            new = bisect_speeds(side, side, sd0, sdf, 0.0, cur, _STEPS, bt, tau, caps, xs, k2, k2s, nsl, knots, coef,
                                crit, bern)
            if not new < cur * (1.0 - 1e-9):
                sts = -1
                break  # no progress (the failure moved to where the sides meet): to the joint lowering below
            n = _ev(events, n, E_SIDE, cur, new, np.nan, np.nan, side, reason, rs)
            if side == 0:
                sd0 = new
            else:
                sdf = new
        if sts != SH_OK:
            # One side at a time can ping-pong without progress where the failures of the two sides meet (a seeded
            # puma560 arc: sd0 and sdf re-lowered to the same values, alternating (5.11) and (5.13)): lower both by
            # one factor to the largest one (bisection) at which the shape exists, then raise each side back
            # towards the request as far as a shape exists.
            sts, side, reason, kb, out = shape(sd0, sdf, bt, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern)
        if sts != SH_OK:
            rs = xs[kb] if reason == F_LAMBDA else np.nan
            if shape(0.0, 0.0, bt, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern)[0] != SH_OK:
                return L_AT_REST, n, sd0, sdf, out, side, reason, rs
            a = bisect_speeds(V_BOTH, EXISTS, sd0, sdf, 0.0, 1.0, _STEPS, bt, tau, caps, xs, k2, k2s, nsl, knots, coef,
                              crit, bern)
            n = _ev(events, n, E_BOTH_NC, sd0, a * sd0, sdf, a * sdf, reason, rs, np.nan)
            sd0, sdf, n = _raise_back(a * sd0, a * sdf, req0, reqf, events, n, bt, tau, caps, xs, k2, k2s, nsl, knots,
                                      coef, crit, bern)
            sts, side, reason, kb, out = shape(sd0, sdf, bt, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern)
            if sts != SH_OK:
                return L_NO_SHAPE, n, sd0, sdf, out, side, reason, np.nan
        # 3. the back-off from a shape through rest strictly inside the segment
        if back_off and (sd0 > 0.0 or sdf > 0.0) and not out[2] > 0.0 and 0.0 < out[3] and out[4] < 1.0:
            tf = back_off_durations(sd0, sdf, BACK_OFF, bt, tau, caps, xs, k2, k2s, nsl, knots, coef, crit, bern)
            own = tf[0]
            fastest = np.inf
            for j in range(BACK_OFF.size):
                if tf[j + 1] < own:
                    fastest = min(fastest, tf[j + 1])
            if fastest < own:
                for j in range(BACK_OFF.size):
                    t = tf[j + 1]
                    if t < own and t <= fastest * (1.0 + BACK_OFF_SLACK):
                        k = BACK_OFF[j]
                        new0, newf = k * sd0, k * sdf
                        sts, side, reason, kb, out = shape(new0, newf, bt, tau, caps, xs, k2, k2s, nsl, knots, coef,
                                                           crit, bern)
                        if sts != SH_OK:  # its duration is finite: the shape exists
                            return L_NO_SHAPE, n, new0, newf, out, side, reason, np.nan
                        n = _ev(events, n, E_BACK_OFF, sd0, new0, sdf, newf, own, t, k)
                        sd0, sdf = new0, newf
                        break
        return L_OK, n, sd0, sdf, out, 0, 0, np.nan

    return lower


lower = _build(SOURCES_SHA256)
