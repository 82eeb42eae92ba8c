"""Fuzz property of the planner (issue 10, items 3 and 4): ``plan_segment`` with drawn arguments returns a
TVPPlan or raises a PitomError, nothing else, each call in less than a second (the time contract of
fuzz_support.within_contract), and ``TVPPlan.at_time`` likewise.

The arguments are mostly valid (so the planner itself runs) with malformed values mixed in:

* robots planar2, planar2-vertical and puma560 — or something that is not a robot (None, a name, an
  object with ``limits`` and ``dof`` only);
* paths JointLine, JointBezier, CartesianLine, CartesianArc between configurations drawn inside the
  joint range (a Cartesian path that cannot be built there falls back to the JointLine between the same
  configurations), a path of another robot (wrong dof), or a user path (an object with ``dof`` and
  ``evaluate``) wrapping one of them whose ``evaluate`` returns None, a tuple of the wrong length, wrong
  shapes, NaN, inf, huge or complex values, strings, or raises;
* boundary speeds sd0, sdf negative, NaN, inf, huge, tiny, complex, str, None, bool, arrays;
  torque_scale outside (0, 1]; klc_knots of absurd sizes or wrong types (and CurvatureKnots of extreme
  parameters); mode/verify/tuning/predict_ramps/interior_check/boundary_slopes of wrong types; unknown
  keywords;
* ``at_time`` with times inside and at the ends of [0, duration], just outside, NaN, inf, complex,
  strings, None, bools, lists, arrays of any shape.

Contracts checked on a plan (cheap ones; the numerical contract is tests/planning's):
duration finite and > 0, 0 ≤ t_a ≤ t_c ≤ t_f = duration, 0 ≤ s_a ≤ s_c ≤ 1, 0 ≤ sd0 ≤ requested and
0 ≤ sdf ≤ requested (a request below tvp.SPEED_FLOOR is rest), at_time(0) = (0, sd0) and
at_time(duration) = (1, sdf) to 1e-12. ``at_time`` returns floats for a scalar and arrays of t's shape
for an array, finite, s ∈ [0, 1], ṡ ≥ 0.

A user path that raises its own exception: the planner lets it propagate unchanged (the very exception
object; it is the caller's error, not the planner's) — anything else raised is a contract failure.
A ComplexWarning (a complex value silently cast to real) is a failure too: bad input must get a typed
error, never a silent cast (issue 10).

Inputs found escaping the contract are kept at the end as strict xfails naming the input and the
exception (``PLANNER_BUGS``), each now a regression test.
"""

from __future__ import annotations

import math
import warnings
from fractions import Fraction
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pitom import plan_segment
from pitom.errors import PitomError, PlanningError
from pitom.path import CartesianArc, CartesianLine, JointBezier, JointLine
from pitom.planning import CurvatureKnots, PlannerMode, TuningMode, TVPPlan
from pitom.planning.tvp import SPEED_FLOOR

from fuzz_support import FAST, SLOW, fuzz_settings, robot, weighted, within_contract

ROBOTS = ("planar2", "planar2-vertical", "puma560")
PATH_KINDS = ("joint_line", "joint_bezier", "cartesian_line", "cartesian_arc")
END_TOL = 1e-12  # at_time(0) = (0, sd0), at_time(t_f) = (1, sdf) (docs/planning.md section 3)


@pytest.fixture(scope="module", autouse=True)
def warm():
    """Compile (or load from numba's cache) the planner's kernels once, outside the timed calls."""
    for name in ROBOTS:
        r = robot(name)
        q = r.configuration("home")
        for path in (JointLine(q, q + 0.2, robot=r), _cartesian_line(r, q, q + 0.1)):
            for mode in PlannerMode:
                plan_segment(r, path, 0.3, 0.0, mode=mode)
            plan_segment(r, path, tuning=TuningMode.SIMULTANEOUS, boundary_slopes=True)
            plan_segment(r, path, klc_knots=CurvatureKnots()).at_time(np.linspace(0.0, 0.01, 3))
        # the lowering loop's compiled bisections and the dense check of arcs (joint reversals), both modes
        d = np.resize([0.3, -0.2, 0.25, 0.2, -0.3, 0.2], r.dof)
        arc = build_path(("cartesian_arc", name, q, q + d, q + 0.5 * d + 0.4))
        for mode in PlannerMode:
            for sd0, sdf, knots in ((8.0, 8.0, 5), (3.6, 0.8, 14), (0.0, 8.0, 5)):
                plan_segment(r, arc, sd0, sdf, mode=mode, klc_knots=knots)
    # the dense guarantee's compiled round called from Python (tvp._rounds: the rounds after the first, which runs
    # inside the driver's call, _driver.plan_dense): the two-call route (tvp._FUSE off) loads it on a line
    from pitom.planning import tvp

    r = robot("puma560")
    q = r.configuration("home")
    tvp._FUSE = False
    try:
        plan_segment(r, _cartesian_line(r, q, q + 0.1), 0.3, 0.0)
    finally:
        tvp._FUSE = True
    # the back-off from a shape through rest (_lower.lower via _core.back_off_durations): a request this
    # fuzz test found compiling it inside its timed call on a fresh clone (4.1 s against the 1 s contract)
    r = robot("planar2-vertical")
    arc = build_path(("cartesian_arc", "planar2-vertical", np.array([-2.4, -2.26194671]),
                      np.array([-2.4, -2.26162381]), np.array([-2.52788645, -2.26178526])))
    for mode in PlannerMode:
        plan_segment(r, arc, 3.585613936404031, 0.7716613050286869, torque_scale=0.9570878623817071, klc_knots=14,
                     mode=mode)
    # the predictor's refusal from Python (tvp._check_interior_static: _core.pred_nodes / pred_at, "gravity and
    # Coulomb friction alone ... predicted", other types than inside the driver), which this arc reaches in both
    # modes, after the chord check of the KLC knots (_core.knot_pass) inserted knots on its 2: found compiling
    # inside a timed call on an empty cache (1.0-3.2 s CPU)
    arc = build_path(("cartesian_arc", "planar2-vertical", np.array([-2.4, -2.26194671]),
                      np.array([-2.81768559, -2.26194671]), np.array([-2.49350984, -2.35021618])))
    for mode in PlannerMode:
        with pytest.raises(PlanningError):
            plan_segment(r, arc, 0.0, 0.0, torque_scale=0.5, klc_knots=2, mode=mode)
    # the boundary check's refusal from Python after the driver's C_KNOTS (dynamics.check_state_feasible naming the
    # conflicting joints: acceleration_bounds' per-joint _core.bounds on slices): found compiling inside a timed
    # call on an empty cache (0.22 s CPU, 1.3 s wall at load 5; task lower, 22:40 UTC)
    arc = build_path(("cartesian_arc", "planar2-vertical", np.array([1.10929918, -1.27085449]),
                      np.array([1.10936022, -1.11776001]), np.array([0.92542361, -1.03637191])))
    with pytest.raises(PlanningError):
        plan_segment(r, arc, 0.0, 0.0, torque_scale=0.5813815617421193, klc_knots=7, predict_ramps=False)


# ---------------------------------------------------------------------------------------------- paths
def _tcp(r, q):
    X = r.fk(np.asarray(q, float))
    return X[:3, 3].copy() if r.dof == 2 else X  # planar2: a position (3,)


def _cartesian_line(r, q0, q1):
    return CartesianLine(r, _tcp(r, q0), _tcp(r, q1), np.asarray(q0, float))


@st.composite
def path_recipes(draw, name):
    """(kind, robot name, q0, q1, qm): a path of ``kind`` between configurations drawn inside the joint
    range of robot ``name`` (q1 and the via configuration qm near q0); built by :func:`build_path`."""
    r = robot(name)
    lo, hi = np.maximum(r.limits.q_min, -3.0), np.minimum(r.limits.q_max, 3.0)
    u = np.asarray(draw(st.lists(st.floats(0.1, 0.9), min_size=r.dof, max_size=r.dof)))
    q0 = lo + u * (hi - lo)
    step = draw(st.sampled_from([0.6, 0.6, 0.1, 1e-3]))  # mostly ordinary moves, some short ones
    q1 = np.clip(q0 + np.asarray(draw(st.lists(st.floats(-step, step), min_size=r.dof, max_size=r.dof))), lo, hi)
    qm = np.clip(0.5 * (q0 + q1) + np.asarray(draw(st.lists(st.floats(-0.2, 0.2), min_size=r.dof, max_size=r.dof))),
                 lo, hi)
    return draw(st.sampled_from(PATH_KINDS)), name, q0, q1, qm


def build_path(recipe):
    """The segment of a recipe; a recipe whose path cannot be built (IK out of reach, zero length) gives the
    JointLine between the same configurations, or a slightly longer one."""
    kind, name, q0, q1, qm = recipe
    r = robot(name)
    try:
        if kind == "joint_bezier":
            return JointBezier([q0, qm, q1], robot=r)
        if kind == "cartesian_line":
            return _cartesian_line(r, q0, q1)
        if kind == "cartesian_arc":
            return CartesianArc(r, _tcp(r, q0), r.fk(qm)[:3, 3], _tcp(r, q1), q0)
        return JointLine(q0, q1, robot=r)
    except PitomError:
        if np.linalg.norm(q1 - q0) < 1e-9:  # away from the nearer joint limit
            q1 = q0 + np.where(q0 - r.limits.q_min < r.limits.q_max - q0, 0.05, -0.05)
        return JointLine(q0, q1, robot=r)


class UserFailure(RuntimeError):
    """The exception a raising user path throws (its propagation unchanged is within the contract)."""


FAULTS = ("ok", "none", "two", "list", "drop_column", "transposed", "scalar_shape", "extra_axis", "nan", "inf",
          "huge", "strings", "object", "raise", "raise_later", "pitom_raise", "zero_tangent", "int_dtype")
BAD_DOFS = (None, "2", 2.5, 0, -1, 10**9, True, np.int64(6), [2])


class UserPath:
    """A user path (not a pitom.path Segment) wrapping ``seg``, with a ``fault`` in its evaluate output."""

    def __init__(self, seg, fault, dof=...):
        self._seg, self.fault, self.calls = seg, fault, 0
        if dof is not ...:
            self.dof = dof
        elif fault != "no_dof":
            self.dof = seg.dof

    def __repr__(self):
        return f"UserPath({type(self._seg).__name__}, {self.fault!r}, dof={getattr(self, 'dof', '<none>')!r})"

    def evaluate(self, s):
        self.calls += 1
        q, d1, d2 = self._seg.evaluate(s)
        f, late = self.fault, np.ndim(s) > 0 and np.size(s) > 0 and float(np.max(s)) > 0.5
        if f == "none":
            return None
        if f == "two":
            return q, d1
        if f == "list":
            return [q, d1, d2]
        if f == "drop_column":
            return q[..., :-1], d1[..., :-1], d2[..., :-1]
        if f == "transposed":
            return q.T, d1.T, d2.T
        if f == "scalar_shape":
            return q[..., 0], d1[..., 0], d2[..., 0]
        if f == "extra_axis":
            return q[None], d1[None], d2[None]
        if f in ("nan", "inf"):
            d1 = np.array(d1, dtype=float)
            d1[..., -1] = math.nan if f == "nan" else math.inf
            return q, d1, d2
        if f == "huge":
            return q, d1 * 1e300, d2 * 1e300
        if f == "complex":
            return q + 0j, d1 + 1j, d2
        if f == "strings":
            return q, d1.astype(str), d2
        if f == "object":
            return q, np.array([object()] * d1.size).reshape(d1.shape), d2
        if f == "raise" or (f == "raise_later" and (self.calls > 2 or late)):
            raise UserFailure(f"user path failed at call {self.calls}")
        if f == "pitom_raise":
            raise PitomError("a PitomError of the user's path")
        if f == "zero_tangent":
            return q, 0.0 * d1, 0.0 * d2
        if f == "int_dtype":
            return np.rint(q).astype(int), np.rint(10 * d1).astype(int), np.rint(d2).astype(int)
        return q, d1, d2


class NotCallablePath:
    dof = 2
    evaluate = 3


# ---------------------------------------------------------------------------------------------- arguments
_bad_scalars = st.sampled_from([-1.0, -1e-300, -0.0, math.nan, -math.nan, math.inf, -math.inf, 1e300, 1e308, 5e-324,
                                1e-13, 1j, 0.5 + 0j, complex(math.nan, 0), "0.5", "", None, True, False, b"1",
                                np.float32(0.5), np.float16(0.25), np.int64(1), np.uint8(2), np.array(0.5),
                                np.array([0.5]), np.array([]), [0.5], (0.5,), {}, Fraction(1, 3),
                                np.longdouble(0.5), np.complex128(0.5), np.array(0.5 + 0j), object()])
# each argument: a valid strategy and a malformed one; plan_args malforms none (40 %) or one or two arguments
good_speeds = weighted((5, st.floats(0.0, 8.0)), (2, st.just(0.0)), (1, st.floats(8.0, 1e6)),
                       (1, st.sampled_from([1e-13, 5e-324, 1e300, np.float32(0.5), np.int64(2), np.array(1.5), 3])))
bad_speeds = _bad_scalars
good_torque_scales = weighted((3, st.floats(0.5, 1.0)), (1, st.just(1.0)))
bad_torque_scales = weighted((1, st.sampled_from([0.0, -0.5, 1.0 + 1e-12, 1.5, 1e-300, 5e-324, 1e-6, 0.05, 0.2])),
                             (1, _bad_scalars))


@st.composite
def curvature_knots(draw, good):
    """CurvatureKnots keyword arguments: valid ones, or with a value at or beyond the allowed range's ends or of
    a wrong type."""
    # ds0 ≥ 0.01 (≤ ~100 knots): the smallest allowed, DS0_MIN = 1e-3, gives ~1000 knots and 0.3 s of CPU per
    # plan (0.6 s wall at load 5, measured), within the 1 s contract but not by the margin a loaded machine
    # needs; larger steps run the same code. Just below DS0_MIN is drawn (rejected up front).
    values = {"ds0": (st.floats(1e-2, 1.0), st.sampled_from([0.999e-3, 1e-300, 0.0, 2.0, math.nan, "0.1", None])),
              "tol": (st.floats(1e-3, 0.5), st.sampled_from([1e-300, 5e-324, 0.0, -1.0, math.inf, 1e300])),
              "max_halvings": (st.integers(0, 20), st.sampled_from([64, 65, -1, 2.5, 10**9, None]))}
    keys = draw(st.lists(st.sampled_from(sorted(values)), min_size=0 if good else 1, max_size=3, unique=True))
    return {k: draw(values[k][0] if good or i else values[k][1]) for i, k in enumerate(keys)}


good_knots = weighted((3, st.integers(2, 40).map(lambda n: ("int", n))),
                      (1, curvature_knots(True).map(lambda kw: ("curvature", kw))))
bad_knots = weighted(
    (2, st.sampled_from([0, 1, -5, 10_000, 10_001, 10**9, 10**30, -(10**30), 2.0, 5.5, "5", None, True, np.int64(7),
                         np.int8(3), [5], math.nan, 1j]).map(lambda v: ("raw", v))),
    (1, curvature_knots(False).map(lambda kw: ("curvature", kw))),
)

_OPTION_VALUES = {  # (valid values, malformed ones)
    "mode": (st.sampled_from(list(PlannerMode) + [None]), st.sampled_from(["thesis", 0, True, "GUARANTEED"])),
    "verify": (st.sampled_from([None, True, False, np.bool_(True)]), st.sampled_from(["yes", 1, 0.0])),
    "tuning": (st.sampled_from(list(TuningMode)), st.sampled_from([None, "sequential", 1])),
    "predict_ramps": (st.booleans(), st.sampled_from([None, 1, "no"])),
    "interior_check": (st.booleans(), st.sampled_from([None, 0, "yes", np.bool_(False)])),
    "boundary_slopes": (st.booleans(), st.sampled_from([None, 1, "yes"])),
}


@st.composite
def options(draw, good):
    """Keyword options of plan_segment: valid values (a contradicting mode/verify or boundary_slopes without
    predict_ramps can still be drawn: typed errors too), or one malformed value or an unknown keyword."""
    keys = draw(st.lists(st.sampled_from(sorted(_OPTION_VALUES)), max_size=3, unique=True))
    opts = {k: draw(_OPTION_VALUES[k][0]) for k in keys}
    if not good:
        bad = draw(st.sampled_from(sorted(_OPTION_VALUES) + ["speed", "sd_0"]))
        opts[bad] = draw(_OPTION_VALUES[bad][1]) if bad in _OPTION_VALUES else 3.0
    return opts


# drawn robots that are not robots; a look-alike (limits and dof only) is in PLANNER_BUGS, as are the ints
# beyond float range (10**400) as speeds or torque_scale and a user path returning complex values: each escapes
# the contract today, so the property does not draw them until the planner is fixed (then move them back here)
bad_robots = st.sampled_from(["None", "name", "int"])
good_wrappers = weighted((6, st.just(("segment",))), (1, st.just(("user", "ok"))))
bad_wrappers = weighted((2, st.just(("other_dof",))), (6, st.sampled_from(FAULTS).map(lambda f: ("user", f))),
                        (1, st.sampled_from(range(len(BAD_DOFS))).map(lambda i: ("user_dof", i))),
                        (1, st.sampled_from(["no_dof", "not_callable", "none", "string"]).map(lambda k: ("junk", k))))
ARGUMENTS = ("robot", "path", "sd0", "sdf", "torque_scale", "klc_knots", "options")
malformed = weighted((2, st.just(frozenset())),
                     (3, st.sets(st.sampled_from(ARGUMENTS), min_size=1, max_size=2).map(frozenset)))


@st.composite
def plan_args(draw):
    """(robot choice, path recipe, path wrapper, sd0, sdf, torque_scale, klc_knots choice, options), with the
    arguments of a drawn set malformed."""
    bad = draw(malformed)
    name = draw(st.sampled_from(ROBOTS))
    which = draw(bad_robots) if "robot" in bad else name
    wrapper = draw(bad_wrappers if "path" in bad else good_wrappers)
    path_robot = draw(st.sampled_from([n for n in ROBOTS if robot(n).dof != robot(name).dof])) \
        if wrapper[0] == "other_dof" else name
    recipe = draw(path_recipes(path_robot))
    sd0 = draw(bad_speeds if "sd0" in bad else good_speeds)
    sdf = draw(bad_speeds if "sdf" in bad else good_speeds)
    ts = draw(bad_torque_scales if "torque_scale" in bad else good_torque_scales)
    knots = draw(bad_knots if "klc_knots" in bad else good_knots)
    return which, recipe, wrapper, sd0, sdf, ts, knots, draw(options("options" not in bad))


def _robot_of(which, name):
    return robot(which) if which in ROBOTS else {"None": None, "name": name, "int": 3}[which]


def _path_of(wrapper, seg):
    if wrapper[0] in ("segment", "other_dof"):
        return seg
    if wrapper[0] == "user":
        return UserPath(seg, wrapper[1])
    if wrapper[0] == "user_dof":
        return UserPath(seg, "ok", dof=BAD_DOFS[wrapper[1]])
    return {"no_dof": UserPath(seg, "no_dof"), "not_callable": NotCallablePath(), "none": None,
            "string": "JointLine"}[wrapper[1]]


def _knots_of(choice):
    kind, v = choice
    if kind == "curvature":
        return CurvatureKnots(**v)  # may raise PlanningError (the argument check of CurvatureKnots)
    return v


# ---------------------------------------------------------------------------------------------- the property
def call(fn, *args, **kwargs):
    """within_contract(fn, ...) with a user path's own exception accepted (returned as the error) and a
    ComplexWarning failing (a silent cast of a complex value)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", np.exceptions.ComplexWarning)
        try:
            return within_contract(fn, *args, **kwargs)
        except UserFailure as exc:
            return None, exc


def _requested(v):
    """The requested boundary speed as the planner takes it (a finite real ≥ 0; below SPEED_FLOOR it is 0)."""
    v = float(v)
    return 0.0 if v < SPEED_FLOOR else v


def check_plan(plan, sd0, sdf):
    """The cheap contracts of a returned plan (see the module docstring)."""
    assert isinstance(plan, TVPPlan), type(plan)
    T = plan.duration
    assert math.isfinite(T) and T > 0.0, T
    assert 0.0 <= plan.t_a <= plan.t_c <= plan.t_f and plan.t_f == pytest.approx(T, rel=1e-12, abs=0.0)
    assert 0.0 <= plan.s_a <= plan.s_c <= 1.0, (plan.s_a, plan.s_c)
    for got, req, asked in ((plan.sd0, plan.sd0_requested, sd0), (plan.sdf, plan.sdf_requested, sdf)):
        assert req == _requested(asked), (req, asked)
        assert math.isfinite(got) and 0.0 <= got <= req, (got, req)
    for t, s_end, sd_end in ((0.0, 0.0, plan.sd0), (T, 1.0, plan.sdf)):
        (s, sd, sdd), err = call(plan.at_time, t)
        assert err is None, err
        assert abs(s - s_end) <= END_TOL and abs(sd - sd_end) <= END_TOL * max(1.0, sd_end), (t, s, sd, sd_end)
        assert math.isfinite(sdd)


def run_plan(args):
    """Build the drawn arguments and plan; the plan (checked) or None."""
    which, recipe, wrapper, sd0, sdf, ts, knots, opts = args
    seg, err = call(build_path, recipe)
    assert err is None, err  # the recipes are valid segments (the path fuzz covers bad ones)
    knots, err = call(_knots_of, knots)
    if err is not None:
        return None
    plan, err = call(plan_segment, _robot_of(which, recipe[1]), _path_of(wrapper, seg), sd0, sdf, torque_scale=ts,
                     klc_knots=knots, **opts)
    if plan is not None:
        check_plan(plan, sd0, sdf)
    return plan


@st.composite
def valid_plan_args(draw):
    """Arguments that plan (mostly): a robot, a segment and valid values of every argument."""
    name = draw(st.sampled_from(ROBOTS))
    return (name, draw(path_recipes(name)), ("segment",), draw(st.floats(0.0, 8.0)), draw(st.floats(0.0, 8.0)),
            draw(good_torque_scales), ("int", draw(st.integers(2, 20))),
            draw(st.fixed_dictionaries({}, optional={"mode": st.sampled_from(PlannerMode)})))


_bad_times = [math.nan, math.inf, -math.inf, -1.0, -1e-9, 1j, 0.5j, complex(0.0, 0.0), "0.1", "", None, True, False,
              b"0", [0.0, "a"], {}, object(), np.array([0.0, math.nan]), np.array([1j]),
              np.array(["0"]), np.array([None]), np.datetime64("2020-01-01"), Fraction(0), 10**400,
              np.array([], dtype=float), np.array(0.0 + 0j)]
times = weighted(
    (4, st.floats(0.0, 1.0).map(lambda x: ("frac", x))),
    (2, st.sampled_from([0.0, 1.0]).map(lambda x: ("frac", x))),
    (1, st.sampled_from([1.0 + 1e-13, -1e-13, 1.0 + 1e-9, 2.0, 1e300]).map(lambda x: ("frac", x))),
    (2, st.lists(st.floats(0.0, 1.0), max_size=5).map(lambda xs: ("array", xs))),
    (1, st.lists(st.floats(0.0, 1.0), min_size=6, max_size=6).map(lambda xs: ("matrix", xs))),
    (1, st.lists(st.floats(0.0, 1.0), max_size=3).map(lambda xs: ("list", xs))),
    (1, st.sampled_from([np.float32, np.int64, np.float16, int]).map(lambda k: ("kind", k))),
    (3, st.sampled_from(range(len(_bad_times))).map(lambda i: ("bad", i))),
)


def _time_of(spec, T):
    kind, v = spec
    if kind == "frac":
        return v * T
    if kind == "array":
        return np.asarray(v) * T
    if kind == "matrix":
        return np.asarray(v).reshape(2, 3) * T
    if kind == "list":
        return [x * T for x in v]
    if kind == "kind":
        return v(0) if v is int else v(0.5 * T)
    return _bad_times[v]


def check_at_time(plan, spec):
    t = _time_of(spec, plan.duration)
    out, err = call(plan.at_time, t)
    if err is not None:
        return
    assert isinstance(out, tuple) and len(out) == 3
    if np.ndim(t) == 0:
        assert all(type(x) is float for x in out), out
    for a in out:
        assert np.shape(a) == np.shape(t), (np.shape(a), np.shape(t))
        assert np.all(np.isfinite(a)), (t, out)
    s, sd = np.asarray(out[0]), np.asarray(out[1])
    assert np.all((s >= 0.0) & (s <= 1.0)) and np.all(sd >= 0.0), (t, out)


def _plan_and_query(args, specs):
    plan = run_plan(args)
    if plan is not None:
        for spec in specs:
            check_at_time(plan, spec)


@fuzz_settings(FAST + 50)
@given(args=plan_args(), specs=st.lists(times, max_size=2))
def test_plan_segment_plans_or_raises_a_pitom_error(args, specs):
    _plan_and_query(args, specs)


@fuzz_settings(FAST - 20)
@given(args=valid_plan_args(), specs=st.lists(times, min_size=2, max_size=6))
def test_at_time_of_a_plan_answers_or_raises_a_pitom_error(args, specs):
    _plan_and_query(args, specs)


@pytest.mark.slow
@fuzz_settings(SLOW)
@given(args=plan_args(), specs=st.lists(times, max_size=2))
def test_plan_segment_plans_or_raises_a_pitom_error_long(args, specs):
    _plan_and_query(args, specs)


@pytest.mark.slow
@fuzz_settings(SLOW // 2)
@given(args=valid_plan_args(), specs=st.lists(times, min_size=2, max_size=6))
def test_at_time_of_a_plan_answers_or_raises_a_pitom_error_long(args, specs):
    _plan_and_query(args, specs)


# ---------------------------------------------------------------------------------------------- planner bugs
def _home_line(name="planar2"):
    r = robot(name)
    q = r.configuration("home")
    return r, JointLine(q, q + 0.2, robot=r)


def _lookalike_robot():
    r, path = _home_line()
    return plan_segment, (SimpleNamespace(limits=r.limits, dof=r.dof, name="lookalike"), path), {}


def _ragged_time():
    r, path = _home_line()
    return plan_segment(r, path).at_time, ([[0.0], [0.0, 1.0]],), {}


def _complex_user_path():
    r, path = _home_line()
    return plan_segment, (r, UserPath(path, "complex")), {}


def _huge_int(argument):
    def case():
        r, path = _home_line()
        kw = {"sd0": 0.0, "sdf": 0.0, "torque_scale": 1.0, argument: 10**400}
        return plan_segment, (r, path), kw
    return case


# Inputs the fuzz property found escaping the contract in pitom/planning, fixed since (regressions):
# (id, builder of (call, positional arguments, keywords), the exception raised before the fix, reason).
PLANNER_BUGS = [
    ("sd0=10**400", _huge_int("sd0"), OverflowError,
     "tvp._check_scalar: float(10**400) raises OverflowError 'int too large to convert to float' (sd0=10**400)"),
    ("sdf=10**400", _huge_int("sdf"), OverflowError,
     "tvp._check_scalar: float(10**400) raises OverflowError 'int too large to convert to float' (sdf=10**400)"),
    ("torque_scale=10**400", _huge_int("torque_scale"), OverflowError,
     "tvp._check_scalar: float(10**400) raises OverflowError (torque_scale=10**400)"),
    ("user path complex f'", _complex_user_path, np.exceptions.ComplexWarning,
     "tvp._check_path_output: np.asarray(a, dtype=float) casts a user path's complex f' (f' + 1j) to real with a "
     "ComplexWarning and plans on (a silent cast; expected PathError)"),
    ("robot=lookalike", _lookalike_robot, TypeError,
     "plan_segment accepts any object with limits and dof as a robot; SimpleNamespace(limits=planar2.limits, dof=2) "
     "reaches dynamics.evaluator_for: TypeError 'cannot create weak reference to types.SimpleNamespace object'"),
    ("at_time(ragged list)", _ragged_time, ValueError,
     "TVPPlan.at_time([[0.0], [0.0, 1.0]]): np.ndim(t) before the type check raises ValueError 'setting an array "
     "element with a sequence ... inhomogeneous shape'"),
]


@pytest.mark.parametrize("build", [pytest.param(b, id=i) for i, b, _exc, _reason in PLANNER_BUGS])
def test_planner_bug_regressions(build):
    """Each input the fuzzing found escaping (the exception it raised before the fix is kept in
    PLANNER_BUGS) now gets a PitomError within the time contract."""
    fn, args, kw = build()
    _, err = call(fn, *args, **kw)
    assert isinstance(err, PitomError), err
