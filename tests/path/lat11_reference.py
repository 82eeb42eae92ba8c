"""The routes of main 8b5363f that task lat11 made cheaper, kept verbatim as references: the tests
(tests/path/test_path_stage_lat11.py) run them against the new routes, and benchmarks/bench_arrival_pairs.py (``lat11``)
restores them to pair the new routes against them inside benchmark 1's arrivals. Each function is compiled in the
globals of the module it comes from (``BLEND``, ``CART``, ``TVP``: its names as that module has them now, so the
references call the helpers those modules still have; ``_cartesian_transition`` is main's, unchanged, the reference
blend's own)."""
from __future__ import annotations

import importlib

# (the modules themselves: ``import pitom.path.blend as m`` gives the package's attribute, the function ``blend``)
_blend_mod = importlib.import_module("pitom.path.blend")
_cart_mod = importlib.import_module("pitom.path.cartesian")
_tvp_mod = importlib.import_module("pitom.planning.tvp")

BLEND_SRC = r'''
def _cartesian_blend(seg_a, seg_b, rho_req: float, robot, s_from=None):
    """:func:`blend_transition` of two Cartesian segments (of the classes in ``_CART_TYPES``, not transitions) at a
    float radius: the same tests, messages and floats in the same order, without the general route's type tests and
    callables (joint_cut does not apply: Cartesian segments are always cut on the sphere)."""
    if seg_a.dof != seg_b.dof:
        raise PathError(f"blend: segments have {seg_a.dof} and {seg_b.dof} joints")
    if not (rho_req > 0.0 and rho_req < math.inf):  # (not finite or ≤ 0; NaN too)
        raise PathError(f"blend: radius must be finite and > 0 (got {rho_req}); for a stop at the waypoint do not blend")
    qw = seg_a._eval_shared(1.0)[0]  # (q_end; read only)
    # |q_end − q_start| in floats (map(abs, map(sub, …)): the generator's abs(x − y) item by item, without its frame)
    gap = max(map(abs, map(_sub, qw.tolist(), seg_b._grid_q[0].tolist())))
    if gap > _JOINT_TOL:
        raise PathError(f"blend: seg_a ends at a different configuration than seg_b starts (|Δq| = {gap:.3e} rad); "
                        "build seg_b from seg_a.q_end")
    if robot is None:
        robot = seg_a.robot
    units = "m"
    pa, pb = seg_a._pos, seg_b._pos
    if type(pa) is LineCurve and type(pb) is LineCurve and pa.d.shape == pb.d.shape == (3,):
        # two lines: _tcp_point's p0 + s d (s = 1, 0, 0, 1) and the differences in floats — numpy's multiply and add
        # per component are the same roundings; the chords' norms stay numpy's dot (_norm)
        (a0, a1, a2), (d0, d1, d2) = pa.p0.tolist(), pa.d.tolist()
        (b0, b1, b2), (e0, e1, e2) = pb.p0.tolist(), pb.d.tolist()
        w = (a0 + 1.0 * d0, a1 + 1.0 * d1, a2 + 1.0 * d2)
        wb = (b0 + 0.0 * e0, b1 + 0.0 * e1, b2 + 0.0 * e2)
        dw = max(map(abs, map(_sub, w, wb)))
        if dw > 1e-9:
            raise PathError(f"blend: the segments' waypoints differ by {dw:.3e} {units}")
        w0, w1, w2 = w
        chord_a = float(_norm(np.array((a0 + 0.0 * d0 - w0, a1 + 0.0 * d1 - w1, a2 + 0.0 * d2 - w2))))
        chord_b = float(_norm(np.array((b0 + 1.0 * e0 - w0, b1 + 1.0 * e1 - w1, b2 + 1.0 * e2 - w2))))
        lines = ((d0, d1, d2), (e0, e1, e2), (a0, a1, a2), (b0, b1, b2))  # (the transition's: its tolist() again)
    else:
        lines = None
        w = _tcp_point(pa, 1.0)
        wb = _tcp_point(pb, 0.0)
        dw = max(abs(x - y) for x, y in zip(w.tolist(), wb.tolist()))
        if dw > 1e-9:
            raise PathError(f"blend: the segments' waypoints differ by {dw:.3e} {units}")
        chord_a = float(_norm(_tcp_point(pa, 0.0) - w))
        chord_b = float(_norm(_tcp_point(pb, 1.0) - w))
    rho, limited_by = _shrunk_radius(rho_req, chord_a, chord_b, units)
    # _closed_form_cut (a line: s = 1 − ρ/L, ρ/L; its type tests are known here), else the root search
    frac = rho / pa.length if type(pa) is LineCurve else None
    s_a = (1.0 - frac if 0.0 < frac < 1.0 else None) if frac is not None else _closed_form_cut(seg_a, rho, True)
    if s_a is None:
        s_a = _cut(_tcp_fn(seg_a, robot), np.asarray(w, float), rho, from_end=True)
    frac = rho / pb.length if type(pb) is LineCurve else None
    s_b = (frac if 0.0 < frac < 1.0 else None) if frac is not None else _closed_form_cut(seg_b, rho, False)
    if s_b is None:
        s_b = _cut(_tcp_fn(seg_b, robot), np.asarray(w, float), rho, from_end=False)
    if s_from is not None:  # (seg_a at s_a and at the caller's s_from in one kernel call, both memoized)
        seg_a._prefetch(s_a, s_from)
    qa, dqa, _ = seg_a._eval_shared(s_a)  # (read only: the transition's check copies qa; the norms below)
    _, dqb, _ = seg_b._eval_shared(s_b)
    trans, kind = _cartesian_transition(seg_a, seg_b, s_a, s_b, rho, qa, lines)
    dc0, dc1 = trans._eval_shared(0.0)[1], trans._eval_shared(1.0)[1]  # (memoized by its construction check)
    # (the (5.32) factors float(|f_a'(s_a)| / |f_c'(0)|), float(|f_c'(1)| / |f_b'(s_b)|) on their first read: the motion
    # stage never reads them, its junctions take the pieces' own ends; each norm is nonzero — f' = J⁻¹x' of a finite,
    # checked evaluation with x' ≠ 0 on a segment of length ≥ 1e-9 —, so the divisions raise nowhere, eager or lazy)
    report = _lazy_report(rho_req, rho, rho < rho_req, limited_by, units, s_a, s_b, kind, (dqa, dc0, dc1, dqb))
    return trans, report


def _cartesian_transition(seg_a, seg_b, s_a, s_b, rho, q_a, lines=None):
    """(transition, kind) of the corner cut at s_a, s_b with radius rho from q_a = seg_a's q(s_a); ``lines``: for two
    LineCurves, (pa.d, pb.d, pa.p0, pb.p0) as the float triples their ``tolist()`` gives (the caller's)."""
    robot = seg_a.robot
    if seg_a.translation_length < 1e-9 or seg_b.translation_length < 1e-9:
        raise PathError("blend: a pure reorientation segment has no TCP path to blend along; stop at the waypoint")
    pa, pb = seg_a._pos, seg_b._pos
    if type(pa) is LineCurve and type(pb) is LineCurve \
            and (type(seg_a) is CartesianLine or isinstance(seg_a, CartesianLine)) \
            and (type(seg_b) is CartesianLine or isinstance(seg_b, CartesianLine)):  # (the exact class: no ABC check)
        # two lines (the common corner): the same construction in plain floats (numpy's per-call cost dominates
        # on 3-vectors); p(s) = p0 + s d, p' = d
        # P0 = p_a(s_a), P3 = p_b(s_b) in floats: numpy's multiply and add per component are the same two roundings
        sa_, sb_ = float(s_a), float(s_b)
        if lines is None:
            lines = pa.d.tolist(), pb.d.tolist(), pa.p0.tolist(), pb.p0.tolist()
        (a0, a1, a2), (b0, b1, b2), (x0, x1, x2), (y0, y1, y2) = lines
        P0l = (x0 + sa_ * a0, x1 + sa_ * a1, x2 + sa_ * a2)
        P3l = (y0 + sb_ * b0, y1 + sb_ * b1, y2 + sb_ * b2)
        na, nb = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2), math.sqrt(b0 * b0 + b1 * b1 + b2 * b2)
        a0, a1, a2, b0, b1, b2 = a0 / na, a1 / na, a2 / na, b0 / nb, b1 / nb, b2 / nb  # t_a, t_b (tangent())
        # turning angle δ = atan2(|t_a × t_b|, t_a·t_b): full precision at any δ (arccos(t_a·t_b) has an
        # error of ~1e-8 rad near 0 and π, which bends the arc's end tangent off t_b by as much)
        n0, n1, n2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
        nn = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
        delta = math.atan2(nn, a0 * b0 + a1 * b1 + a2 * b2)
        if delta > math.pi - 1e-6:
            raise PathError("blend: the path reverses direction at the waypoint (turn of 180°); stop there instead")
        if delta < 1e-9:
            pos = LineCurve(np.array(P0l), np.array(P3l))
        else:
            n0, n1, n2 = n0 / nn, n1 / nn, n2 / nn
            m0, m1, m2 = n1 * a2 - n2 * a1, n2 * a0 - n0 * a2, n0 * a1 - n1 * a0  # n × t_a: towards the centre
            rc = rho / math.tan(delta / 2.0)
            # ArcCurve(P0 + rc m, −m, t_a, rc, δ, start=P0): its arguments as float arrays (P0 + rc m and −m in
            # floats: the same roundings as numpy's per component; negation is exact)
            p0_, p1_, p2_ = P0l
            pos = ArcCurve._of(np.array((p0_ + rc * m0, p1_ + rc * m1, p2_ + rc * m2)), np.array((-m0, -m1, -m2)),
                               np.array((a0, a1, a2)), float(rc), float(delta), 0.0, np.array(P0l))
            gap = _arc_end_gap(P0l, (-m0, -m1, -m2), (a0, a1, a2), pos.r, pos.angle, 0.0, P3l)
            if _norm(gap) > 1e-9 * max(1.0, rho):  # (|end − P3|: numpy's dot, as before)
                raise PathError("blend: internal error, the arc does not end at the cut point of seg_b")
        kind = _ARC
    else:
        P0, da = _pos_point(pa, float(s_a))
        P3, db = _pos_point(pb, float(s_b))
        ta, tb = da / _norm(da), db / _norm(db)  # the unit TCP directions (tangent())
        ctrl = np.array([P0, P0 + (2.0 / 3.0) * rho * ta, P3 - (2.0 / 3.0) * rho * tb, P3])
        pos, kind = BezierCurve(ctrl), TransitionKind.CARTESIAN_BEZIER
    A = pos.length
    r_a, r_b = _slerp_parts(seg_a), _slerp_parts(seg_b)
    o_a, o_b = seg_a._orient, seg_b._orient
    if type(o_a) is Slerp:
        # (eval1's R; for a Slerp that does not turn rot1(1.0) = rot1(0.0): a = 1.0·0 = 0·0 — its constant R, read-only)
        R_w = o_a.constant()[0] if o_a.angle == 0.0 else o_a.rot1(1.0)
    else:
        R_w = o_a.eval1(1.0)[0] if hasattr(o_a, "eval1") else o_a.eval(np.array([1.0]))[0][0]
    if type(o_a) is Slerp and type(o_b) is Slerp and o_a.angle == 0.0 and o_b.angle == 0.0:
        still = True  # angle 0: r·r is 0 (r = 0, or its squares underflow as in |r|'s), so |r| = 0 for both
    else:
        still = max(_norm(r_a), _norm(r_b)) < 1e-12
    if still:  # neither segment turns (to rounding)
        orient = Slerp(R_w, R_w)  # Superposed with r_a = r_b = 0: R_w throughout (the compiled kernel's own law)
    else:
        orient = Superposed(R_w, r_a, r_b, s_a, A / seg_a.translation_length, s_b, A / seg_b.translation_length)
    # CartesianTransition(robot, pos, orient, q_a, **seg_a._opts) without checking seg_a's options again (they are
    # _options' checked dict already; parts share their whole's the same way)
    trans = object.__new__(CartesianTransition)
    trans._setup(robot, pos, orient, q_a, seg_a._opts, name="CartesianTransition", ctx=getattr(seg_a, "_ctx", None),
                 q_internal=_internal_q(q_a, seg_a.dof))
    return trans, kind


'''

BLEND = {}
CART_SRC = r'''
def _lazy_after(cls, robot, end, X1, q_start, opts, ctx, zone=0.0):
    """``_lazy(robot, prev._poses(np.array([1.0]))[0], X1, q_start, opts, ctx)`` for ``end = _still_end(prev)`` (a
    line whose Slerp does not turn: its end point p0 + 1·d in floats and its constant R, the floats of that pose)
    and ``ctx`` not None, without the (4, 4) pose and its copy: the same segment (the line's and the Slerp's floats;
    the Slerp's R0 is the shared read-only R, whose floats do not depend on its layout: review 15;
    tests/path/test_path_stage_lat8.py). ``zone``: the blend radius of the corner this line starts at (the previous
    move's zone, 0 for none): its check's kernel call also evaluates the line at s = zone / length — the cut
    ``blend_transition`` takes on it where the zone is not shrunk (``_cartesian_blend``: s_b = ρ/L) — into the memo,
    one kernel call less per blended arrival; a pure function of s, so a cut elsewhere (a shrunk zone) only misses
    the memo (tests/path/test_path_stage_lat9.py)."""
    p_end, R = end
    if type(X1) is np.ndarray and X1.dtype == np.float64 and X1.shape == (4, 4) and _pose_ok(X1):
        X1 = X1.astype(float)  # (_pose_arg's common case: its robot test passed for this robot before, ctx)
    else:
        X1 = _pose_arg(robot, X1, "CartesianLine X1")
    obj = object.__new__(cls)
    internal = type(q_start) is np.ndarray and q_start.dtype == np.float64 and q_start.shape == (ctx.dof,)
    orient = Fixed() if ctx.position_only else Slerp(R, X1[:3, :3])
    pos = LineCurve(np.array(p_end), X1[:3, 3])
    # (its end memoized by the check's call, not s = 0: a line after a line is entered by a blend, s_cut_b > 0, so
    # evaluate(0.0) comes only where the arrival does not blend — its own kernel call then, the same floats)
    ends = _END_LIST
    if zone > 0.0 and pos.length > 0.0:
        s_b = zone / pos.length  # (_cartesian_blend's s_b = ρ / L for ρ = the zone, the same division)
        if 0.0 < s_b < 1.0:
            ends = (s_b, 1.0)
    obj._setup(robot, pos, orient, q_start, opts, ctx=ctx, q_internal=internal, ends=ends)
    return obj
'''

CART = {}
TVP_SRC = r'''
def _run(self, path, sd0, sdf, vmax):
    """:meth:`plan` after its checks: ``sd0``, ``sdf`` as :func:`_boundary_speed` returns them, ``vmax`` this
    plan's sd_max, ``path`` a Segment or a checked user path of the robot's dof."""
    req0, reqf = sd0, sdf
    tau, qd = self.tau, self.qd
    dof = self._dof
    ev = self.evaluator
    ev.count = 0
    D = _driver
    kin = getattr(path, "compiled_args", None)
    kin = kin() if kin is not None else None
    dyn = ev._kargs
    compiled = kin is not None and dyn is not None
    even = self._even if compiled else None
    st, sv = self._st, self._stv  # the driver state (and its memoryview): the options set (TVPPlanner.__init__;
    sv[:] = self._st0v  # st[S_COMPILED] = 1, ST_KNOTS), the boundary speeds and the cap
    sv[_S_SD0] = sd0
    sv[_S_SDF] = sdf
    sv[_S_SD_MAX] = vmax
    tab, f2, events = self._scratch  # the dyn table (4, 6, dof): m, b, d, e, G, f' of the DT points 0, s_a, s_c,
    # 1; f'' of the same points (4, dof); the driver's lowering events — the planner's, rewritten by every plan
    klc = None
    if even is not None:  # all of it in the driver, its outputs in the planner's buffer (_out_views; copied below):
        # the checkpoints cp (s, ṡ, s̈, torque (5.20), cp[:st[S_NCP]] when done), the KLC's values, coef, crit
        knots, xs, kdq, kddq, cp, values, coef, crit, n_jt = even
    else:
        cp = np.empty((6, 3 + dof))  # the checkpoints: s, ṡ, s̈, torque (5.20), cp[:st[S_NCP]] when done
        n_jt = 0
        st[D.S_COMPILED] = compiled
        st[D.S_STAGE] = D.ST_SHAPE
        klc, knots, values, coef, crit, kdq, kddq, xs = self._knots(path, tab, f2, sd0, sdf)
        st[D.S_NCRIT] = crit.size
    if not compiled:
        kin, dyn = _no_kin(dof)
    grow = self._grow
    n_slope = 0
    # the default mode on compiled kernels: the driver and the first dense round in one call (_driver.plan_dense;
    # the round's outcome in gout), the rest of the guarantee, if any, in _guarantee below
    fused = compiled and self.guarantee and _FUSE
    fric = self._fric
    if fused:
        gout = self._gout
    while True:
        if fused:  # (gout, the round's k, minimum intervals, sub-samples, margins, free_only, Coulomb, no pose laws)
            code = _plan_dense(st, tab, f2, events, cp, knots, values, coef, crit, kdq, kddq, xs, tau, qd, fric,
                               grow, *kin, *dyn, *self._gtail)
        else:
            code = D.plan(st, tab, f2, events, cp, knots, values, coef, crit, kdq, kddq, xs, tau, qd, fric, grow,
                          *kin, *dyn)
        if code == _C_DONE:
            break
        if code == D.C_POINT:  # a path without compiled kernels: the point and its DT here
            s, row = float(st[D.S_NEED_S]), int(st[D.S_NEED_ROW])
            q, dq, ddq = path.evaluate(s)
            d = ev.at(np.float64(s), q, dq, ddq)
            tab[row] = (d.m, d.b, d.d, d.e, d.g, d.dq_ds)
            f2[row] = d.d2q_ds2
            st[D.S_SV + row] = s
            st[D.S_NPATH] += 1
        elif code == D.C_GROWN:  # knots inserted by the driver: the KLC arrays and the grid sized to them
            K, g = int(st[D.S_NK]), grow
            knots, values = g[:K, 0].copy(), g[:K, 1].copy()
            kdq, kddq = g[:K, 2 + dof:2 + 2 * dof].copy(), g[:K, 2 + 2 * dof:].copy()
            coef, crit = np.empty((4, K - 1)), np.empty(2 * (K - 1))
            xs = self._grid(K)
            if not knots.tolist() == xs[:: _GRID_PER_INTERVAL].tolist():  # uneven knots: put them on the grid
                xs = np.unique(np.concatenate([xs, knots]))
            n_jt = K
        elif code == D.C_KNOTS:  # not in one compiled pass: the KLC and the boundary DTs here
            klc, knots, values, coef, crit, kdq, kddq, xs = self._knots(path, tab, f2, sd0, sdf)
            n_jt = 0
            st[D.S_NCRIT] = crit.size
            st[D.S_STAGE] = D.ST_SHAPE
        elif code == D.C_LOWER:  # boundary_slopes: the lowering and the ramps placed here
            if klc is None:
                klc = KinematicLimitCurve._from_parts(knots, values, coef, crit[:int(st[D.S_NCRIT])], n_jt)
            n_slope = self._lower(path, klc, tab, xs, st, events, vmax)
        else:
            self._fail(code, path, ev, st, tab, klc, knots, coef, crit, values, n_jt)
    v = sv[_V0:_V1].tolist()  # the slots read here (v[_V_X] = st[S_X])
    ncrit, ncp = sv[_S_NCRIT], sv[_S_NCP]
    packed = None
    if even is not None:  # the planner's output buffer: this plan's copy (the checkpoints, and the KLC arrays
        packed = bytearray(self._outv)  # where the driver did not insert knots, C_GROWN), its views on first
        # access (the bytes of the driver's floats; an array of them on first access, TVPPlan.__getattr__)
        cp = None
        if values is even[5]:
            values = coef = crit = None
            if klc is not None and klc._v is even[5]:  # the KLC the lowering built on the buffer (C_LOWER): the
                pv, pc, pcr = _klc_views(packed, n_jt, dof)  # same arrays of the plan's copy (review 19)
                klc = KinematicLimitCurve._from_parts(knots, pv, pc, pcr[:klc._cr.size], klc.path_evaluations)
    if klc is None:  # the driver's KLC: built on first access of plan.klc (the arrays are the plan's; the
        klc = (knots, values, coef, crit, int(ncrit), n_jt)  # critical points crit[:ncrit])
        n_knot_path = n_jt
    else:
        n_knot_path = klc.path_evaluations
    ncp = int(ncp)  # the checkpoints: cp[:ncp]
    # the lowering records are built on first access of plan.report (the driver's rows copied: the scratch is
    # the next plan's), with the dense guarantee's after them, as they happened (_lowerings)
    rows = self._eventsv[:int(v[_V_NEV])].tolist() if v[_V_NEV] else None  # (the rows' floats, a list each)
    dense = None
    if v[_V_STATIC] and self.interior_check:  # the compiled screen of the final tuning saw |e| beyond a limit
        _check_interior_static(_Table(st[D.S_SV:D.S_SV + 4].copy(), tab, self._fric), _shape_at(st, D.S_TUNED), tau)
    shv = v[_V_SH:_V_SH + 7]
    region = _REGIONS[int(v[_V_KIND])]
    n_dt = ev.count + int(v[_V_NDT])
    n_path = n_knot_path + int(v[_V_NPATH]) + n_slope
    extra_dt = 0
    vratio = vspeed = math.nan
    if self.guarantee:
        before = ev.count
        thesis = shv  # the thesis plan's shape: the floats of st[S_SH:S_SH + 7]
        first = None
        if fused:  # the first round ran in the driver's call: its outcome (gout, the G_* slots of _driver)
            g = self._goutv.tolist()
            if g[_G_CODE] == 0.0 and g[_G_OK] != 0.0:  # a rescale found (else: round 0 again in _guarantee)
                if g[_G_SAME] != 0.0:  # accepted as it is (_rounds' test, made in the kernel): the guarantee done
                    ev.count += int(g[_G_NDT])
                    shv, vratio, vspeed, n_extra = g[_G_SH:], g[_G_EST], g[_G_VR], int(g[_G_NPATH])
                    first = False
                else:  # _rounds goes on from this round
                    first = (gout[_G_SH:].copy(), g[_G_EST], g[_G_VR], int(g[_G_NPATH]), int(g[_G_NDT]))
        if first is not False:
            shv, vratio, vspeed, n_extra = _guarantee(st[_S_SH:_S_SH + 7].copy(), ev, path, tau, qd,
                                                      (tab, f2, st[D.S_SV:D.S_SV + 4]), first)
        extra_dt = ev.count - before
        n_dt += extra_dt
        n_path += n_extra
        if shv[0] < thesis[0] or shv[1] < thesis[1]:
            dense = [(name, old, nw) for old, nw, name in ((thesis[0], shv[0], "sd0"), (thesis[1], shv[1], "sdf"))
                     if nw < old]
        if _same_floats(shv, thesis):  # the thesis plan kept: its times, ramps and checkpoints are the driver's
            # (the driver's final stage computed them from this shape, st[S_SH:S_SH + 7])
            t_a, t_c, t_f, a1, a2 = v[_V_TA:_V_A2 + 1]
        else:  # the times of the new shape; its checkpoints (5.20) on first access, from a copy of the dyn table
            t_a, t_c, t_f, a1, a2 = _times(shv, region)
            cp = (tab.copy(), shv[0], shv[1], a1, a2, shv[4], shv[5], shv[6])
    else:  # as the driver computed them
        t_a, t_c, t_f, a1, a2 = v[_V_TA:_V_A2 + 1]
    sd0, sdf, _, _, vc, s_a, s_c = shv
    tau_ro, qd_ro = self._limits_ro
    # the frozen TVPPlan (the counters ints, the ratios floats already); klc, checkpoint_* and report are built
    # on first access (TVPPlan.__getattr__; cp made read-only there), the counters in PlanReport's field order
    counts = (n_dt, extra_dt, n_knot_path, n_path, () if rows is None and dense is None else [rows, dense],
              region, _CASES[int(v[_V_CASE])],
              self.guarantee, vratio, vspeed)
    fields = {
        "duration": t_f, "t_a": t_a, "t_c": t_c, "t_f": t_f, "s_a": s_a, "s_c": s_c, "sd0": sd0, "sdf": sdf,
        "sd0_requested": req0, "sdf_requested": reqf, "sd_cruise": vc, "sdd_start": a1, "sdd_end": a2,
        "tau_limit": tau_ro, "qd_limit": qd_ro, "_lazy": (cp, ncp, klc, counts, packed)}
    if type(klc) is not tuple:  # a KinematicLimitCurve built in Python (not the driver's arrays)
        fields["klc"] = klc
    plan = _new(TVPPlan)  # TVPPlan(**fields) without a frozen dataclass's 21 __setattr__ calls (the same
    _setattr(plan, "__dict__", fields)  # instance: every field set once, frozen afterwards)
    return plan


def _times(shv, region):
    """(t_a, t_c, t_f, a_1, a_2) of the shape ``shv`` (sd0, sdf, a1, a2, v, s_a, s_c as floats; after the dense
    guarantee): the phase times of the law (5.14) (the kernel :func:`._core.phase_times`) and the two ramps'
    accelerations."""
    sd0, sdf, _, _, v, s_a, s_c = shv
    t_a, t_c, t_f = _core.phase_times(np.array(shv, dtype=float))  # _phase_times' kernel on _shape_vec's array
    if not math.isfinite(t_f):
        t_a, t_c, t_f = _phase_times(_Shape(*shv, region))  # raises (a degenerate plan), naming the phase
    a1 = 0.0 if t_a == 0 else (v - sd0) / t_a
    a2 = 0.0 if t_f == t_c else (sdf - v) / (t_f - t_c)
    return t_a, t_c, t_f, a1, a2


def _same_floats(a, b):
    """Whether the float sequences a and b are the same floats (== and, for zeros, the same sign)."""
    if a != b:
        return False
    return 0.0 not in a or all(x != 0.0 or math.copysign(1.0, x) == math.copysign(1.0, y) for x, y in zip(a, b))


'''

TVP = {}


def _compile(src, mod):
    ns = dict(vars(mod))
    exec(compile(src, f"<main 8b5363f: {mod.__name__}>", "exec"), ns)
    return ns


for _src, _mod, _out, _names in ((BLEND_SRC, _blend_mod, BLEND, ("_cartesian_blend", "_cartesian_transition")),
                                 (CART_SRC, _cart_mod, CART, ("_lazy_after",)),
                                 (TVP_SRC, _tvp_mod, TVP, ("_same_floats", "_times", "_run"))):
    _ns = _compile(_src, _mod)
    _out.update({name: _ns[name] for name in _names})

# (owner, attribute, reference): module functions, and methods as the class holds them (a classmethod as a classmethod)
FUNCTIONS = [(_blend_mod, "_cartesian_blend", BLEND["_cartesian_blend"]),
             (_tvp_mod, "_same_floats", TVP["_same_floats"]),
             (_tvp_mod, "_times", TVP["_times"]),
             (_tvp_mod.TVPPlanner, "_run", TVP["_run"]),
             (_cart_mod.CartesianLine, "_lazy_after", classmethod(CART["_lazy_after"]))]
