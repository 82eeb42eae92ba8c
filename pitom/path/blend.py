"""Blends at a bypass radius (Sections 3.2.1 and 5.3) and the speed hand-over (5.31)/(5.32).

``blend(seg_a, seg_b, radius)`` cuts both segments where the TCP enters / leaves the sphere of
radius ρ around the shared waypoint (the TCP position of seg_a(1) = seg_b(0)) and joins the cut
points with a transition f_c whose end tangents have the segments' directions, (5.30):

* two ``CartesianLine`` s → a circular arc tangent to both lines (radius ρ / tan(δ/2), δ the
  turning angle), lying in the triangle (cut a, waypoint, cut b);
* two other Cartesian segments → a cubic Bézier of the TCP with control points
  P0, P0 + ⅔ρ t_a, P3 − ⅔ρ t_b, P3 (t the unit TCP tangents at the cuts), inside its control polygon;
* any pair with a joint-space segment → a cubic joint-space Bézier with control points
  q_a, q_a + ⅔|q_w − q_a| u_a, q_b − ⅔|q_b − q_w| u_b, q_b (u = f'/|f'|, q_w the waypoint
  configuration; for two joint lines this is the quadratic Bézier with control point q_w).

Cartesian transitions carry the orientation of :class:`~pitom.path.curves.Superposed`, so the whole
6-D twist — and with it f' = J⁻¹x' — is parallel to the segments' at both ends.

A joint-space transition is checked against the joint range of ``robot=`` (else of the Cartesian
segment's robot, else of the joint segments' own ``robot``); one that leaves it raises PathError
naming s and the joint.

Radii are TCP distances [m] whenever a robot is known (a Cartesian segment is involved, or
``robot=`` is given); a blend of two joint segments without a robot measures ρ in joint space
[rad]. ρ larger than half of either segment's chord (the distance between its end points) is
reduced to that half and the reduction is reported in :class:`BlendReport` — never silently. The
geometry depends only on the segments and ρ, never on speeds (requirement (ii) of Section 3.2.1).

(5.32): at a junction where (5.30) holds, q̇ is continuous if ṡ_to = (‖f'_from‖ / ‖f'_to‖) ṡ_from;
:func:`speed_handover` returns that factor.
"""

from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass

import math
from operator import sub as _sub

import numpy as np
from scipy.optimize import brentq

from ..errors import PathError, frozen_result
from .cartesian import CartesianArc, CartesianBezier, CartesianLine, CartesianSegment, CartesianTransition
from .curves import ArcCurve, BezierCurve, LineCurve, Slerp, Superposed
from .joint import JointBezier, JointLine, check_joint_range
from .segment import Segment, check_scalar

_JOINT_TOL = 1e-8  # [rad] waypoint configurations must agree this well
_CART_TYPES = frozenset((CartesianLine, CartesianArc, CartesianBezier))  # blend_transition's Cartesian fast route
_DIR_TOL = 1e-6  # unit-tangent mismatch accepted by speed_handover


class TransitionKind(enum.Enum):
    ARC = "arc"
    CARTESIAN_BEZIER = "cartesian_bezier"
    JOINT_BEZIER = "joint_bezier"


@frozen_result("blend the corner anew (pitom.path.blend_transition)")
@dataclass(frozen=True)
class BlendReport:
    """What :func:`blend` did.

    radius_requested, radius_used : ρ [m] (TCP) or [rad] (joint space, see ``units``).
    reduced : True when radius_used < radius_requested; ``limited_by`` says which segment.
    s_cut_a, s_cut_b : where the original segments were cut (seg_a on [0, s_cut_a], seg_b on [s_cut_b, 1]).
    kind : the transition curve.
    sd_factor_in, sd_factor_out : (5.32) factors, ṡ_transition(0) = sd_factor_in · ṡ_a_cut(1) and
        ṡ_b_cut(0) = sd_factor_out · ṡ_transition(1).
    """

    radius_requested: float
    radius_used: float
    reduced: bool
    limited_by: str
    units: str
    s_cut_a: float
    s_cut_b: float
    kind: TransitionKind
    sd_factor_in: float
    sd_factor_out: float

    def __getattr__(self, name):
        # (only for an attribute not found: the two factors of a report built by _lazy_report, computed on the first
        # read — the same expressions on the same arrays, which are the segments' memoized evaluations, never written)
        # (threads reading one report at once, review20: the fields stored before _factors goes, each stored once —
        # dict.setdefault, atomic — and _factors dropped by pop; a reader that finds no _factors takes the stored field)
        if name == "sd_factor_in" or name == "sd_factor_out":
            d = self.__dict__
            lazy = d.get("_factors")
            if lazy is not None:
                dqa, dc0, dc1, dqb = lazy
                d.setdefault("sd_factor_in", float(_norm(dqa) / _norm(dc0)))
                d.setdefault("sd_factor_out", float(_norm(dc1) / _norm(dqb)))
                d.pop("_factors", None)
                return d[name]
            if name in d:  # (another thread stored it after this lookup missed)
                return d[name]
        raise AttributeError(f"'{type(self).__name__}' object has no attribute '{name}'", name=name, obj=self)


def _norm(v) -> float:
    """‖v‖ of a 1-D vector: what np.linalg.norm computes for it (sqrt(v·v)), without its dispatch (≈ 2 µs a
    call, a dozen calls per transition). ``v.dot(v)`` for an ndarray: the same BLAS ddot call as ``v @ v`` (numpy's
    vector–vector matmul and ndarray.dot both reach cblas_ddot, or the same DOUBLE_dot loop without BLAS) at half of
    matmul's dispatch cost (≈ 0.45 against 1.0 µs; tests/path/test_path_stage_lat8.py compares the bits)."""
    return math.sqrt(float(v.dot(v) if type(v) is np.ndarray else v @ v))


def _unit(v, what):
    n = float(_norm(v))
    if n < 1e-12:
        raise PathError(f"{what}: the tangent f' is zero, its direction (5.30) is undefined; move the control points")
    return v / n


def speed_handover(seg_from: Segment, seg_to: Segment) -> float:
    """(5.32): the factor k with ṡ_to(0) = k · ṡ_from(1) that keeps q̇ continuous across the junction.

    k = ‖f'_from(1)‖ / ‖f'_to(0)‖ (joint space). Raises PathError if the segments do not meet
    (q_end ≠ q_start) or their tangent directions differ (5.30), since then no k keeps q̇ continuous.
    """
    for what, seg in (("seg_from", seg_from), ("seg_to", seg_to)):
        if not callable(getattr(seg, "evaluate", None)):
            raise PathError(f"speed_handover: {what} must be a path segment (with evaluate(s)), got {type(seg).__name__}")
    qa, dqa, _ = seg_from.evaluate(1.0)
    qb, dqb, _ = seg_to.evaluate(0.0)
    return speed_handover_at(qa, dqa, qb, dqb)


def speed_handover_at(q_from, dq_from, q_to, dq_to) -> float:
    """:func:`speed_handover` from the end point and tangent (q, f') of ``seg_from`` at 1 and of ``seg_to``
    at 0 already evaluated (pitom.motion keeps them per piece: no evaluation here)."""
    # in plain floats (numpy's per-call cost dominated on 6 joints): the same tests and the same ratio
    return speed_handover_floats(np.asarray(q_from, dtype=float).tolist(), np.asarray(dq_from, dtype=float).tolist(),
                                 np.asarray(q_to, dtype=float).tolist(), np.asarray(dq_to, dtype=float).tolist())


def speed_handover_floats(qa: list, da: list, qb: list, db: list) -> float:
    """:func:`speed_handover` from (q, f') of both ends as lists of floats (``ndarray.tolist()`` of float64 (dof,)
    arrays; :func:`speed_handover_at` converts its arrays and calls this). pitom.motion keeps these lists per piece
    (its KLC (5.7) reads the same f' lists), so a junction costs none."""
    if len(qa) != len(qb):
        raise PathError(f"speed_handover: the segments have {len(qa)} and {len(qb)} joints")
    # one pass for the gap and both squared norms: max()'s result (the first item, then each larger one; a NaN
    # first stays) and sum()'s (0 + the first square, then each square added in order: 3.11's float sum)
    gap, sa, sb = None, 0.0, 0.0
    for a, b, x, y in zip(qa, qb, da, db):
        d = abs(a - b)
        if gap is None or d > gap:
            gap = d
        sa += x * x
        sb += y * y
    if len(da) != len(qa) or len(db) != len(qb):  # (zip stopped at the shortest: the remaining squares too)
        sa, sb = sum([x * x for x in da]), sum([x * x for x in db])
    if gap is None:
        max(())  # (0 joints: max()'s own ValueError, in this Python's words — 3.12 changed them; review 15)
    if gap > _JOINT_TOL:
        raise PathError(f"speed_handover: the segments do not meet (|q_end − q_start| = {gap:.3e} rad)")
    na, nb = math.sqrt(sa), math.sqrt(sb)
    if na < 1e-12 or nb < 1e-12:  # (_unit's test and message; seg_from's end first)
        where = "end of seg_from" if na < 1e-12 else "start of seg_to"
        raise PathError(f"speed_handover ({where}): the tangent f' is zero, its direction (5.30) is undefined; "
                        "move the control points")
    m = 0.0
    for x, y in zip(da, db):
        m += (x / na - y / nb) ** 2
    mis = math.sqrt(m)
    if mis > _DIR_TOL:
        raise PathError(
            f"speed_handover: tangent directions differ by {mis:.3e} (5.30 violated); q̇ cannot be continuous "
            "at any speed — blend the segments or stop at the junction"
        )
    return na / nb  # (5.32)


def _cross(a, b):
    """a × b of two (3,) vectors (np.cross' formula, without its axis handling)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _pos_point(pos, s: float):
    """(p, p') (3,) of a position curve at one float s (its ``eval1`` where it has one)."""
    if hasattr(pos, "eval1"):
        return pos.eval1(s)[:2]
    p, dp, _ = pos.eval(np.array([s]))
    return p[0], dp[0]


def _tcp_fn(seg, robot):
    """TCP position (or joint position without a robot) along seg, vectorized in s (a float s: (1, 3))."""
    if isinstance(seg, CartesianSegment):
        pos = seg._pos
        return lambda s: _pos_point(pos, s)[0][None] if isinstance(s, float) else pos.eval(np.atleast_1d(s))[0]
    if robot is None:
        return lambda s: seg.evaluate(np.atleast_1d(s))[0]
    return lambda s: robot.fk(seg.evaluate(np.atleast_1d(s))[0])[:, :3, 3]


def _cut(fn, w, rho, from_end: bool):
    """s where the curve crosses the sphere |x − w| = ρ last (from_end) / first (else), by Brent's method."""
    grid = np.linspace(0.0, 1.0, 401)
    d = np.linalg.norm(fn(grid) - w, axis=1) - rho
    if from_end:
        idx = np.flatnonzero(d >= 0)
        k = int(idx[-1])
        a, b = grid[k], grid[k + 1]
    else:
        idx = np.flatnonzero(d >= 0)
        k = int(idx[0])
        a, b = grid[k - 1], grid[k]
    if d[k] == 0.0:
        return float(grid[k])
    f = lambda s: float(_norm(fn(np.array([s]))[0] - w) - rho)
    return float(brentq(f, a, b, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))


def _closed_form_cut(seg, rho, from_end):
    """The cut s of a Cartesian line or arc in closed form (the TCP moves by arc length), else None.

    Line: |p(s) − p_w| = (1 − s)L (from the end) or sL → s = 1 − ρ/L, ρ/L. Arc of radius r and angle
    φ: the chord to the end point is 2r sin(Δφ/2) → Δφ = 2 asin(ρ/2r), s = 1 − Δφ/φ or Δφ/φ (ρ ≤ the
    half-chord rule keeps Δφ ≤ φ/2 < π)."""
    if not isinstance(seg, CartesianSegment) or isinstance(seg, CartesianTransition):
        return None
    pos = seg._pos
    if isinstance(pos, LineCurve):
        frac = rho / pos.length
    elif isinstance(pos, ArcCurve):
        x = rho / (2.0 * pos.r)
        if not x <= 1.0:
            return None
        frac = float(2.0 * np.arcsin(x) / abs(pos.angle))  # (a Python float, as a line's: the cut's type is the same)
    else:
        return None
    if not 0.0 < frac < 1.0:
        return None
    return 1.0 - frac if from_end else frac


def _shrunk_radius(rho_req, chord_a, chord_b, units):
    """The zone radius used: at most half of either segment's chord (docs/motion.md 2), and which segment limited
    it ("" if none); PathError if that leaves less than 1 µm (or µrad)."""
    rho, limited_by = rho_req, ""
    if rho > 0.5 * chord_a:
        rho, limited_by = 0.5 * chord_a, f"seg_a (chord {chord_a:.6g} {units})"
    if rho > 0.5 * chord_b:
        rho, limited_by = 0.5 * chord_b, f"seg_b (chord {chord_b:.6g} {units})"
    if rho < 1e-6:
        raise PathError(
            f"blend: radius {rho_req} {units} reduced to {rho:.3e} by {limited_by}, too small to blend; "
            "the segment barely moves the TCP — stop at the waypoint (no blend) or lengthen the segment"
        )
    return rho, limited_by


def blend_transition(seg_a: Segment, seg_b: Segment, radius: float, *, robot=None, joint_cut: str = "tcp"):
    """The transition of :func:`blend` without building the cut segments: (transition, BlendReport).

    ``joint_cut``: where a joint-space segment is cut — ``"tcp"`` (default, as :func:`blend`): where its
    TCP crosses the sphere of radius ρ about the waypoint; ``"fraction"``: at the fraction ρ/c of its
    parameter from the waypoint, c the TCP chord of the segment (the distance of its end points' TCPs;
    joint-space distance without a robot) — the joint-space rule of :mod:`pitom.motion`: exact where the
    TCP moves uniformly, no root search, and the half-chord rule keeps the cut in the segment's half at
    the waypoint. Cartesian segments are always cut on the sphere (closed form for lines and arcs).

    The report's ``sd_factor_in`` / ``sd_factor_out`` are the (5.32) factors against the *uncut*
    segments' parameters: ṡ_c(0) = sd_factor_in · ṡ_a(s_cut_a) and ṡ_b(s_cut_b) = sd_factor_out · ṡ_c(1).
    """
    if joint_cut not in ("tcp", "fraction"):
        raise PathError(f"blend: joint_cut must be 'tcp' or 'fraction', got {joint_cut!r}")
    if type(seg_a) in _CART_TYPES and type(seg_b) in _CART_TYPES and type(radius) is float:
        return _cartesian_blend(seg_a, seg_b, radius, robot)
    for name, seg in (("seg_a", seg_a), ("seg_b", seg_b)):
        if not isinstance(seg, (JointLine, JointBezier, CartesianSegment)) or isinstance(seg, CartesianTransition):
            raise PathError(f"blend: {name} must be a JointLine, JointBezier or Cartesian segment (not a transition), "
                            f"got {type(seg).__name__}")
    if seg_a.dof != seg_b.dof:
        raise PathError(f"blend: segments have {seg_a.dof} and {seg_b.dof} joints")
    rho_req = radius if type(radius) is float else check_scalar(radius, "blend: radius")
    if not np.isfinite(rho_req) or rho_req <= 0.0:
        raise PathError(f"blend: radius must be finite and > 0 (got {radius}); for a stop at the waypoint do not blend")
    qw = seg_a.q_end
    gap = float(np.abs(qw - seg_b.q_start).max())
    if gap > _JOINT_TOL:
        raise PathError(f"blend: seg_a ends at a different configuration than seg_b starts (|Δq| = {gap:.3e} rad); "
                        "build seg_b from seg_a.q_end")
    cart_a, cart_b = isinstance(seg_a, CartesianSegment), isinstance(seg_b, CartesianSegment)
    if robot is None:
        robot = seg_a.robot if cart_a else (seg_b.robot if cart_b else None)
    units = "m" if robot is not None else "rad"
    fa, fb = _tcp_fn(seg_a, robot), _tcp_fn(seg_b, robot)
    w = fa(1.0)[0]
    wb = fb(0.0)[0]
    if np.abs(w - wb).max() > 1e-9:
        raise PathError(f"blend: the segments' waypoints differ by {np.abs(w - wb).max():.3e} {units}")
    chord_a = float(_norm(fa(0.0)[0] - w))
    chord_b = float(_norm(fb(1.0)[0] - w))
    rho, limited_by = _shrunk_radius(rho_req, chord_a, chord_b, units)

    def cut(seg, fn, chord, from_end):
        if joint_cut == "fraction" and not isinstance(seg, CartesianSegment):
            return 1.0 - rho / chord if from_end else rho / chord
        s = _closed_form_cut(seg, rho, from_end)
        return _cut(fn, w, rho, from_end=from_end) if s is None else s

    s_a = cut(seg_a, fa, chord_a, True)
    s_b = cut(seg_b, fb, chord_b, False)

    qa, dqa, _ = seg_a.evaluate(s_a)
    qb, dqb, _ = seg_b.evaluate(s_b)
    if cart_a and cart_b:
        trans, kind = _cartesian_transition(seg_a, seg_b, s_a, s_b, rho, qa)
    else:
        ua, ub = _unit(dqa, "blend (seg_a at the cut)"), _unit(dqb, "blend (seg_b at the cut)")
        ctrl = np.array([qa, qa + (2.0 / 3.0) * _norm(qw - qa) * ua,
                         qb - (2.0 / 3.0) * _norm(qb - qw) * ub, qb])
        # the joint range: of robot= / the Cartesian segment's robot, else of the joint segments' own
        limit_robot = robot if robot is not None else (seg_a.robot if seg_a.robot is not None else seg_b.robot)
        check_joint_range(ctrl, limit_robot, "blend: the joint-space transition",
                          hint="use a smaller radius or move the waypoint away from the limit")
        trans, kind = JointBezier(ctrl, robot=limit_robot), TransitionKind.JOINT_BEZIER
    if isinstance(trans, CartesianSegment):
        (_, dc0, _), (_, dc1, _) = trans.evaluate_ends()  # (one compiled call; memoized for the planner's ends)
    else:
        _, dc0, _ = trans.evaluate(0.0)
        _, dc1, _ = trans.evaluate(1.0)
    report = BlendReport(
        radius_requested=rho_req, radius_used=rho, reduced=rho < rho_req, limited_by=limited_by, units=units,
        s_cut_a=s_a, s_cut_b=s_b, kind=kind,
        sd_factor_in=float(_norm(dqa) / _norm(dc0)),
        sd_factor_out=float(_norm(dc1) / _norm(dqb)),
    )
    return trans, report


def _tcp_point(pos, s: float):
    """The TCP position (3,) of a Cartesian segment's position curve at one float s: ``_tcp_fn``'s value (a line's
    p0 + s d, the other curves' ``eval1``) without its closure and (1, 3) wrapping."""
    if type(pos) is LineCurve:
        return pos.p0 + s * pos.d
    if type(pos) is ArcCurve:  # (eval1's p is point1's: without the tangent and curvature it computes besides)
        return pos.point1(s)
    return _pos_point(pos, s)[0]


def _tcp_floats(pos, s: float):
    """:func:`_tcp_point` as three floats: a line's p0 + s d and an arc's chord form start + r (c_u u + c_v v) (point1's
    scalar factors) per component — numpy's elementwise multiply and add are the same IEEE roundings, so the same floats
    as the arrays' (tests/path/test_blend_floats_bez2.py) —, any other curve's point ``tolist()``."""
    t = type(pos)
    if t is LineCurve and pos.d.shape == (3,):
        (a0, a1, a2), (d0, d1, d2) = pos.p0.tolist(), pos.d.tolist()
        return a0 + s * d0, a1 + s * d1, a2 + s * d2
    if t is ArcCurve and pos.start.shape == (3,):
        half = 0.5 * s * pos.angle
        mid = pos.phi0 + half
        sh = math.sin(half)
        cu, cv, r = -2.0 * math.sin(mid) * sh, 2.0 * math.cos(mid) * sh, pos.r
        return tuple(p_ + r * (cu * u_ + cv * v_) for p_, u_, v_ in zip(pos.start.tolist(), pos.u.tolist(),
                                                                        pos.v.tolist()))
    return tuple(_tcp_point(pos, s).tolist())


def _point_tangent(pos, s: float):
    """(p, p') (3,) of :func:`_pos_point` — eval1's, without its p'' — from floats for a line (p0 + s d; p' is its d,
    not a copy: read only) and an arc (its chord form and r·angle·(−sin φ u + cos φ v) per component): the arrays'
    roundings (tests/path/test_blend_floats_bez2.py)."""
    if type(pos) is LineCurve and pos.d.shape == (3,):
        return np.array(_tcp_floats(pos, s)), pos.d  # (p' = d itself: the caller only reads it)
    if type(pos) is ArcCurve and pos.start.shape == (3,):
        phi = pos.phi0 + s * pos.angle
        c, sn = math.cos(phi), math.sin(phi)
        ra = pos.r * pos.angle
        return (np.array(_tcp_floats(pos, s)),
                np.array([ra * (-sn * u_ + c * v_) for u_, v_ in zip(pos.u.tolist(), pos.v.tolist())]))
    return _pos_point(pos, s)


def blend_transition_from(seg_a: Segment, seg_b: Segment, radius: float, s_from: float, *, robot=None,
                          joint_cut: str = "tcp"):
    """:func:`blend_transition` for a caller that evaluates ``seg_a`` at ``s_from`` next (the motion planner's present
    s on the current segment, where its part to the blend entry starts): on the Cartesian route that evaluation and
    the cut's share one kernel call (:meth:`CartesianSegment._prefetch`; the same floats, memoized). The same
    transition, report and errors as :func:`blend_transition` (tests/path/test_path_stage_lat7.py)."""
    if joint_cut in ("tcp", "fraction") and type(seg_a) in _CART_TYPES and type(seg_b) in _CART_TYPES \
            and type(radius) is float:
        return _cartesian_blend(seg_a, seg_b, radius, robot, s_from)
    return blend_transition(seg_a, seg_b, radius, robot=robot, joint_cut=joint_cut)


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
        ca = (a0 + 0.0 * d0 - w0, a1 + 0.0 * d1 - w1, a2 + 0.0 * d2 - w2)  # (p_a(0) − w, p_b(1) − w)
        cb = (b0 + 1.0 * e0 - w0, b1 + 1.0 * e1 - w1, b2 + 1.0 * e2 - w2)
        lines = ((d0, d1, d2), (e0, e1, e2), (a0, a1, a2), (b0, b1, b2))  # (the transition's: its tolist() again)
        if _clearly_within(rho_req, ca, cb):  # the zone rule keeps the radius: its chords' values are not needed
            rho, limited_by = rho_req, ""
        else:
            rho, limited_by = _shrunk_radius(rho_req, float(_norm(np.array(ca))), float(_norm(np.array(cb))), units)
    else:
        lines = None
        # the waypoint and the chords from the points in floats (_tcp_floats: the arrays' floats); the zone rule as for
        # two lines (_clearly_within), numpy's chords only where it may shrink or refuse the radius
        w = _tcp_floats(pa, 1.0)
        wb = _tcp_floats(pb, 0.0)
        dw = max(map(abs, map(_sub, w, wb)))
        if dw > 1e-9:
            raise PathError(f"blend: the segments' waypoints differ by {dw:.3e} {units}")
        ca = tuple(map(_sub, _tcp_floats(pa, 0.0), w))
        cb = tuple(map(_sub, _tcp_floats(pb, 1.0), w))
        if _clearly_within(rho_req, ca, cb):
            rho, limited_by = rho_req, ""
        else:
            rho, limited_by = _shrunk_radius(rho_req, float(_norm(np.array(ca))), float(_norm(np.array(cb))), units)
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


_REPORT_FIELDS = tuple(f.name for f in dataclasses.fields(BlendReport))


def _report(*values) -> BlendReport:
    """``BlendReport(*values)`` (its fields in order) without the frozen dataclass' per-field ``object.__setattr__``:
    the same object (fields, equality, repr)."""
    rep = object.__new__(BlendReport)
    rep.__dict__.update(zip(_REPORT_FIELDS, values))
    return rep


_LAZY_FIELDS = _REPORT_FIELDS[:8]
_ARC = TransitionKind.ARC  # (the member itself, without the enum class' attribute lookup: ≈ 1 µs inside an arrival)


def _lazy_report(*values) -> BlendReport:
    """``_report(*values[:8], float(_norm(dqa) / _norm(dc0)), float(_norm(dc1) / _norm(dqb)))`` for values[8] = (dqa,
    dc0, dc1, dqb): the two factors computed when first read (``BlendReport.__getattr__``), the same floats, so the same
    object for its fields, equality, repr, hash, copies and pickles (tests/path/test_path_stage_lat9.py)."""
    rep = object.__new__(BlendReport)
    d = rep.__dict__
    d.update(zip(_LAZY_FIELDS, values))
    d["_factors"] = values[8]
    return rep


def blend(seg_a: Segment, seg_b: Segment, radius: float, *, robot=None, joint_cut: str = "tcp"):
    """Blend consecutive segments at bypass radius ρ: returns (seg_a_cut, transition, seg_b_cut, BlendReport).

    See the module docstring for the curves, units and the radius rule, and :func:`blend_transition`
    for ``joint_cut``. The report's (5.32) factors are against the cut segments.
    """
    trans, rep = blend_transition(seg_a, seg_b, radius, robot=robot, joint_cut=joint_cut)
    a_cut, b_cut = seg_a.sub(0.0, rep.s_cut_a), seg_b.sub(rep.s_cut_b, 1.0)
    report = dataclasses.replace(rep, sd_factor_in=speed_handover(a_cut, trans),
                                 sd_factor_out=speed_handover(trans, b_cut))
    return a_cut, trans, b_cut, report


def _slerp_parts(seg):
    o = seg._orient
    if type(o) is Slerp or isinstance(o, Slerp):
        return o.r
    return np.zeros(3)  # position-only robots: orientation is not part of the task


def _internal_q(q, dof) -> bool:
    """Whether q (seg_a's evaluation at the cut) is a float64 (dof,) array: the transition takes it as its start
    without another copy and test (:meth:`CartesianSegment._setup`'s ``q_internal``; finite: an evaluation)."""
    return type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (dof,)


def _arc_end_gap(start, u, v, r: float, angle: float, phi0: float, p3):
    """``ArcCurve.point1(1.0) − p3`` (3,) of the arc (start, u, v, r, angle, phi0) from floats (3-tuples): the chord form
    start + r((−2 sin(mid) sh) u + (2 cos(mid) sh) v) per component, with point1's scalar factors and the same roundings
    as numpy's per-component operations (tests/path/test_path_stage_lat7.py)."""
    half = 0.5 * 1.0 * angle
    mid = phi0 + half
    sh = math.sin(half)
    cu, cv = -2.0 * math.sin(mid) * sh, 2.0 * math.cos(mid) * sh
    return np.array([s_ + r * (cu * u_ + cv * v_) - p_ for s_, u_, v_, p_ in zip(start, u, v, p3)])


# The zone rule decided in floats: sqrt(x² + y² + z²) in Python floats and numpy's ‖v‖ (_norm: BLAS ddot, which may
# fuse the multiply-adds) are the same sum of three squares to a few ulp (≈ 1e-15 relative) for the chords a zone of
# ≥ 1 µm can be compared with (≥ 2e-6 m: no underflow); so a radius more than _NORM_MARGIN (relative) inside both half
# chords is kept by _shrunk_radius on numpy's chords too, and only the others (and NaN, inf) ask numpy
# (tests/path/test_path_stage_lat11.py)
_NORM_MARGIN = 1e-9


def _clearly_within(rho: float, ca, cb) -> bool:
    """True where :func:`_shrunk_radius` keeps ``rho`` (rho ≤ half of either chord ‖ca‖, ‖cb‖ — the vectors from the
    waypoint to the segments' far ends, 3 floats each — and rho ≥ 1e-6) beyond doubt; False where it may shrink or
    refuse it (then it runs, on numpy's chords)."""
    if not 1e-6 <= rho < math.inf:
        return False
    x, y, z = ca
    na = math.sqrt(x * x + y * y + z * z)
    x, y, z = cb
    nb = math.sqrt(x * x + y * y + z * z)
    lim = (1.0 - _NORM_MARGIN) * 0.5
    return rho < na * lim and rho < nb * lim and na < math.inf and nb < math.inf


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
        P0, da = _point_tangent(pa, float(s_a))
        P3, db = _point_tangent(pb, float(s_b))
        ta, tb = da / _norm(da), db / _norm(db)  # the unit TCP directions (tangent())
        ctrl = np.array([P0, P0 + (2.0 / 3.0) * rho * ta, P3 - (2.0 / 3.0) * rho * tb, P3])
        pos, kind = BezierCurve(ctrl), TransitionKind.CARTESIAN_BEZIER

        def what():  # (made only when the bend is refused: a near reversal folds the cubic)
            turn = math.degrees(math.acos(min(1.0, max(-1.0, float(ta @ tb)))))
            return f"blend: the corner turns by {turn:.1f}°; its Bézier transition"

        pos.check_bend(what, "stop at the waypoint instead")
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
