"""Cartesian segments: the TCP follows a line, a circular arc or a Bézier curve; f, f', f'' by (5.3).

For a TCP pose x(s) with twist derivative x'(s) = [p'(s); ω(s)] and x''(s) = [p''(s); ω'(s)]
(base frame; ω = (dR/ds)Rᵀ as a vector) the joint path is (5.3), re-derived from ẋ = J q̇:

    f(s)  = INV(x(s))                                   (on one IK branch)
    f'(s) = J(q)⁻¹ x'(s)
    f''(s) = J(q)⁻¹ (x''(s) − J̇(q, f') f'(s))          (J̇(q, f') = dJ/ds along the path)

J is the TCP Jacobian of :meth:`Robot.jacobian` restricted to the task rows (all 6 for 6-DOF arms,
x and y for a planar 2R arm, whose segments control the TCP position only).

**Parameterization.** The TCP position moves proportionally to arc length, |p'(s)| = L
(``translation_length`` [m]), and the orientation by a geodesic (slerp) whose angle is linear in s
(``rotation_angle`` [rad]). The segment's ``length`` is the equivalent arc length
σ = √(L² + (ℓ·θ)²) [m] with ℓ = ``rotation_length`` (default 0.1 m/rad, a point 0.1 m from the
rotation axis), so s = σ/length exactly, and a pure reorientation (L = 0) still has length ℓθ > 0.

**Checks at construction.** On ``check_points`` evenly spaced values of s (default 201) the segment
is solved by continuation from ``q_start`` (each point takes the IK solution nearest the previous
one). It raises PathError naming s and the joint when the pose leaves the workspace, a joint leaves
its range, the continuation would change IK branch (a singularity is crossed), or a singularity
margin drops below ``singular_tol`` (relative: |sin θ5| for the wrist, |sin(θ3+ψ3)| for the elbow,
the wrist-centre distance from the shoulder-singular surface over the arm reach). The branch found
at s = 0 is kept for every later ``evaluate``. Options (keywords): ``check_points`` (integer ≥ 3),
``singular_tol``, ``rotation_length`` [m/rad], ``start_tol`` [m, rad] (finite, > 0), ``method``
(:class:`~pitom.robot.ik.IKMethod`); anything else raises PathError.

**Evaluation.** On OPW arms whose compiled chain runs the kinematics (``robot.kernels.kinematics``,
:func:`pitom.robot.compiled_chain`: under the default backend AUTO every DH robot, whose kernels are
checked against Pinocchio once per robot), any s is one call of the compiled
:func:`pitom.path._compiled.cartesian_points`: the pose law, the kept OPW branch, the chain's fk, the
1e-9 fk check, J, one LU, f', J̇ and f'' per point (5.3); its failure codes raise the PathErrors below.
Elsewhere (planar 2R and DLS solvers, other joints, a robot with
``with_kernel_backend('pinocchio')``), and as the tests' reference, the Pinocchio implementation: a scalar s (and arrays of up to ``_LOOP_MAX`` points, point by point)
takes a one-point path: the OPW or planar IK on the kept branch in plain floats, the TCP pose and J
from one Pinocchio pass (``computeJointJacobians``), the 1e-9 fk check of the IK solution on that
pose, J̇ from ``computeJointJacobiansTimeVariation`` and one LU of J for f' and f''. Longer arrays use
the vectorized IK and the same per-point Pinocchio pass. All give (5.3) to rounding (tested).
"""

from __future__ import annotations

import bisect
import math
import numbers
import weakref

import numpy as np
import pinocchio as pin
from scipy.linalg.lapack import dgesv as _gesv, dgetrf as _getrf, dgetrs as _getrs

from ..errors import PathError, ZeroLengthPathError, shown
from ..robot import _kernels
from ..robot.chain import compiled_chain
from ..robot.ik import (_VERIFY_TOL, IKMethod, TWO_PI, _check_pose, _pose_ok, _pose_residual, pose_error,
                       solver_for)
from . import _compiled
from .curves import ArcCurve, BezierCurve, Fixed, LineCurve, Slerp, Superposed, hermite
from .segment import Segment, check_robot, check_s, check_scalar, check_vector, real_array


#: the largest construction grid (a 10⁵-point check takes about a second; issue 10: 10⁷ never returned)
CHECK_POINTS_MAX = 10_001  # 0.11 s of CPU on puma560 (OPW); beyond it a call may exceed the 1 s contract
#: the largest construction grid with the DLS solver (Newton per point, ~0.2 ms a point at load 2 on 2 cores:
#: 2001 points take ~0.4 s, inside the 1 s contract of issue 10 with a margin for a loaded machine)
DLS_CHECK_POINTS_MAX = 2001
_DEFAULTS = dict(check_points=201, rotation_length=0.1, singular_tol=1e-3, method=IKMethod.AUTO, start_tol=1e-6,
                 lazy_check=False)
#: construction grid of a lazily checked segment: 9 even points, the planner's 5 KLC knots among them
LAZY_CHECK_POINTS = 9
_LAZY_GRID = np.linspace(0.0, 1.0, LAZY_CHECK_POINTS)


def _real(x):
    from ..errors import is_real  # the one real-number check (pitom.errors.is_real; the rest of the file is lat12's)

    return is_real(x)


_OPTIONS_SEEN: dict = {}  # (name, (key, type, value) …) -> the checked options (the planner passes the same ones)


def _options(name, options) -> dict:
    """The Cartesian segment options with defaults, each checked (PathError naming the option); options seen
    before (the same keys, types and values) are not checked again."""
    try:
        key = (name, tuple(sorted((k, type(v), v) for k, v in options.items())))
        hit = _OPTIONS_SEEN.get(key)
    except TypeError:  # an unhashable value: checked below (and refused there)
        key = hit = None
    if hit is not None:
        return dict(hit)
    opts = _check_options(name, options)
    if key is not None and len(_OPTIONS_SEEN) < 256:
        _OPTIONS_SEEN[key] = dict(opts)
    return opts


def _check_options(name, options) -> dict:
    unknown = sorted(set(options) - set(_DEFAULTS))
    if unknown:
        raise PathError(f"{name}: unknown option(s) {', '.join(unknown)}; the options are {', '.join(_DEFAULTS)}")
    opts = {**_DEFAULTS, **options}
    n = opts["check_points"]
    if not (isinstance(n, numbers.Integral) and not isinstance(n, (bool, np.bool_)) and 3 <= n <= CHECK_POINTS_MAX):
        raise PathError(f"{name}: check_points must be an integer in [3, {CHECK_POINTS_MAX}], got {shown(n)}")
    opts["check_points"] = int(n)
    for key, unit in (("singular_tol", ""), ("rotation_length", " [m/rad]"), ("start_tol", " [m, rad]")):
        v = opts[key]
        if not (_real(v) and math.isfinite(v) and v > 0):  # (math: a Fraction too; np.isfinite raised TypeError)
            raise PathError(f"{name}: {key} must be a finite number > 0{unit}, got {shown(v)}")
        opts[key] = float(v)
    if not isinstance(opts["lazy_check"], (bool, np.bool_)):
        raise PathError(f"{name}: lazy_check must be True or False, got {opts['lazy_check']!r}")
    opts["lazy_check"] = bool(opts["lazy_check"])
    try:
        opts["method"] = IKMethod(opts["method"])
    except ValueError:
        raise PathError(f"{name}: method must be an IKMethod ({', '.join(m.value for m in IKMethod)}), "
                        f"got {opts['method']!r}") from None
    return opts


def _pivot_ratio(lu) -> float:
    """min|U_jj| / max|U_jj| of an LU factorization (as :func:`pitom.path._compiled._pivot_ratio`)."""
    d = np.abs(np.diagonal(lu))
    hi = float(d.max())
    return float(d.min()) / hi if hi > 0.0 else 0.0


def _singular_text(ratio) -> str:
    """The PathError text of a (near) singular J (LU pivot ratio below ``PIVOT_RATIO_MIN``)."""
    return (f"the Jacobian is singular or nearly so (LU pivot ratio min|U_jj|/max|U_jj| = {ratio:.2e} < "
            f"{_compiled.PIVOT_RATIO_MIN:g}, f' = J⁻¹x' would be rounding noise); move the path away from the singularity")


def _start_text(name, err) -> str:
    """The PathError text of a q_start that is not at the start pose (TCP error err [m, rad])."""
    return (f"{name}: q_start is not at the start pose (TCP error {err:.3e} m/rad); pass the "
            "configuration at the start pose, e.g. pitom.robot.ik.ik(robot, X0, q_near)")


def _sigma(L: float, rot: float) -> float:
    """The equivalent arc length √(L² + rot²) as ``float(np.hypot(L, rot))``; hypot(x, ±0) is |x| exactly (C99 F.9.4.3,
    NaN and ∞ included), so a segment that does not turn (rot = 0) takes it without the ufunc call."""
    if rot == 0.0:
        return abs(L)
    return float(np.hypot(L, rot))


def _interp_rows(s, grid_s, grid_q):
    return np.stack([np.interp(s, grid_s, grid_q[:, j]) for j in range(grid_q.shape[1])], -1)


_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_KINEMATICS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
_OPW_ARRAYS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()  # OPW solver -> its opw_array
_SCALARS = (float, int, np.float64, np.float32, np.int64, np.int32)  # s types of the scalar fast path
# evaluate loops the one-point path up to this many points and vectorizes beyond (measured on puma560:
# the loop costs ~30 µs a point, the vectorized path ~150 µs + ~8 µs a point; equal near 6-8 points)
_LOOP_MAX = 6
_MEMO_MAX = 8  # scalar evaluations kept per segment (the planner asks for its ends and cuts several times)
_ENDS_LIST = (0.0, 1.0)  # the ends a lazy construction check evaluates in its kernel call (memoized)
_ENDS = np.array(_ENDS_LIST)
_END_LIST = (1.0,)  # the end alone: a MoveL line after a line (_lazy_after), whose s = 0 a blended arrival never reads
_END = np.array(_END_LIST)
_ENDS_ARRAYS = {_ENDS_LIST: _ENDS, _END_LIST: _END}
_NO_ENDS = np.zeros(0)
_LOOP_SOLVE_MAX = 16  # construction grids up to this size solve pose by pose (lazy checks)


class _Kinematics:
    """fk, J and J̇ of the TCP in one Pinocchio pass per point, on the robot's model with our own
    scratch data (the same single-thread rule as the Robot's). ``computeJointJacobians`` runs the
    forward kinematics, so the pose verified against the IK target and J come from one pass; J̇
    needs f' = J⁻¹x' first and runs ``computeJointJacobiansTimeVariation``. Checked at creation
    against :meth:`Robot.fk`, :meth:`Robot.jacobian` and :meth:`Robot.jacobian_dot` (1e-12) on seeded
    configurations; if the TCP frame cannot be matched the Robot's methods are used instead.
    ``chain``: the compiled chain's arrays (parent, geom, frame) when the robot's compiled chain runs the
    kinematics (``backend`` COMPILED, ``backend_reason`` why), else None."""

    def __reduce__(self):  # (the weak reference does not pickle: the robot's own kinematics, looked up again)
        return _kinematics, (self._robot(),)

    def __init__(self, robot):
        self._robot = weakref.ref(robot)  # not a strong reference: the cache is keyed weakly by the robot
        model = robot.model
        self.model, self.data = model, model.createData()
        ids = [i for i, f in enumerate(model.frames) if f.name == "tcp"]
        self.fid = ids[-1] if ids else None
        rng = np.random.default_rng(2024)
        checks = [(q, rng.uniform(-1.0, 1.0, robot.dof))
                  for q in (np.zeros(robot.dof), *rng.uniform(-np.pi, np.pi, (2, robot.dof)))]
        if self.fid is not None:
            for q, dq in checks:
                X, J = self.pose_jacobian(q)
                Jd = self.jacobian_dot(q, dq)
                if (np.abs(X - robot.fk(q)).max() > 1e-12 or np.abs(J - robot.jacobian(q)).max() > 1e-12
                        or np.abs(Jd - robot.jacobian_dot(q, dq)).max() > 1e-12):
                    self.fid = None
                    break
        # the compiled chain (pitom.robot._kernels) as the robot's compiled chain decides (its backend and
        # why: robot.kernels.kinematics); None: the Pinocchio implementation below
        part = compiled_chain(robot).kinematics
        self.backend, self.backend_reason = part.backend, part.reason
        self.chain = None if part.arrays is None else (part.arrays.parent, part.arrays.geom, part.arrays.frame)

    def pose_jacobian(self, q):
        """TCP pose (4, 4) and Jacobian (6, dof), rows [v; ω], base frame, as Robot.fk / Robot.jacobian."""
        if self.fid is None:
            robot = self._robot()
            return robot.fk(q), robot.jacobian(q)
        m, d, f = self.model, self.data, self.fid
        pin.computeJointJacobians(m, d, q)
        X = pin.updateFramePlacement(m, d, f).homogeneous
        return X, pin.getFrameJacobian(m, d, f, _LWA)

    def jacobian_dot(self, q, dq):
        """dJ/dt along (q, q̇) (6, dof), as Robot.jacobian_dot."""
        if self.fid is None:
            return self._robot().jacobian_dot(q, dq)
        m, d, f = self.model, self.data, self.fid
        pin.computeJointJacobiansTimeVariation(m, d, q, dq)
        pin.updateFramePlacement(m, d, f)
        return pin.getFrameJacobianTimeVariation(m, d, f, _LWA)


_POS_KINDS = {LineCurve: _compiled.POS_LINE, ArcCurve: _compiled.POS_ARC, BezierCurve: _compiled.POS_BEZIER}
_RANGE: dict = {}  # id(limits) -> (limits, q_min, q_max, q_min − 1e-12, q_max + 1e-12)


def _singular_advice(s: float) -> str:
    """What to do about a singular point of a Cartesian path at ``s``: where the path starts there, the start pose
    itself is singular and moving the path cannot help (user trial 3, F15: heavy6's named poses all have q5 = 0, so a
    MoveL program failed at s = 0 with "move the path away from it")."""
    if s == 0.0:
        return ("the path starts there: its start pose itself is singular; move off it first with a joint move "
                "(MoveJ / MoveAbsJ to a pose off the singularity) and start the Cartesian move from there")
    return "move the path away from it"


def _range_bounds(robot):
    """(q_min − 1e-12, q_max + 1e-12) of the robot's limits (:meth:`CartesianSegment._check_range`'s bounds),
    computed once per limits object (and again if its arrays are replaced)."""
    lim = robot.limits
    hit = _RANGE.get(id(lim))
    if hit is None or hit[0] is not lim or hit[1] is not lim.q_min or hit[2] is not lim.q_max:
        if len(_RANGE) >= 64:
            _RANGE.clear()
        hit = _RANGE[id(lim)] = (lim, lim.q_min, lim.q_max, lim.q_min - 1e-12, lim.q_max + 1e-12)
    return hit[3], hit[4]


def _kinematics(robot) -> _Kinematics:
    kin = _KINEMATICS.get(robot)
    if kin is None:
        kin = _KINEMATICS[robot] = _Kinematics(robot)
    return kin


class _Context:
    """What a Cartesian segment takes from its robot and IK method and that never changes for them (the solver, the
    task rows, the kinematics, the compiled chain's arrays and OPW constants), gathered once per (robot, method):
    a construction or a part looks it up once instead of a dozen look-ups (``solver_for``, ``_kinematics``, …)."""

    __slots__ = ("solver", "rows", "position_only", "all_rows", "kin", "dof", "chain", "opw", "template")

    def __init__(self, robot, method):
        self.solver = solver = solver_for(robot, method)
        self.rows = tuple(solver.task_rows)
        self.position_only = len(self.rows) < 6
        self.all_rows = list(self.rows) == list(range(6))
        self.kin = kin = _kinematics(robot)
        self.dof = robot.dof
        self.chain = kin.chain if solver.kind == "opw" else None
        self.opw = self.template = None
        if self.chain is not None:
            opw = _OPW_ARRAYS.get(solver)
            if opw is None:  # the solver's constants, once per solver (read-only: segment_array copies them)
                opw = _OPW_ARRAYS[solver] = _kernels.opw_array(solver.p, solver.k, solver.psi3, solver.base_inv,
                                                               solver.tool_inv)
                opw.setflags(write=False)
            self.opw = opw
            self.template = _compiled.segment_template(self.chain[2], opw)  # prm's robot part, copied per segment


_CONTEXTS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()  # robot -> {IKMethod: _Context}


def _context(robot, method) -> _Context:
    per = _CONTEXTS.get(robot)
    if per is None:
        per = _CONTEXTS[robot] = {}
    ctx = per.get(method)
    if ctx is None:
        ctx = per[method] = _Context(robot, method)
    return ctx


class _PartLaws:
    """``CartesianSegment._pos`` / ``._orient`` at class level: a non-data descriptor, so a segment's own attribute (in
    its ``__dict__``: every segment but a part of :meth:`CartesianSegment._setup_still_line_part`) is found first, as
    without it. Such a part keeps the floats of its two laws (``_laws``) and builds them — the ``LineCurve`` and
    ``Slerp`` that method built before, the same objects attribute by attribute — when one is first read: no planner call reads
    a part's laws (its kernel array, grid and lengths are set), so an arrival builds none (tests/path/
    test_path_stage_lat9.py)."""

    __slots__ = ("name",)

    def __init__(self, name):
        self.name = name

    def __get__(self, obj, cls=None):
        if obj is None:
            return self
        d = obj.__dict__
        laws = d.get("_laws")  # (read, not popped: threads reading one part at once, review20 — see below)
        if laws is None:
            if self.name in d:  # (another thread stored it after this lookup missed)
                return d[self.name]
            raise AttributeError(f"'{type(obj).__name__}' object has no attribute '{self.name}'", name=self.name,
                                 obj=obj)
        b, c, dv, L, r, angle, R, KR, K2R, K, block = laws
        pos = object.__new__(LineCurve)
        pos.p0, pos.p1 = np.array(b), np.array(c)
        pos.d = dv
        pos.length = L
        orient = object.__new__(Slerp)
        orient.r = np.array(r)
        orient.angle = angle
        orient.R0 = orient.R1 = R
        orient._K, orient._KR0, orient._K2R0 = K, KR, K2R
        orient._block = block
        # (each stored once — dict.setdefault, atomic: a thread that built them too takes the stored objects — and
        # _laws dropped only after both are stored, so no reader finds neither)
        d.setdefault("_pos", pos)
        d.setdefault("_orient", orient)
        d.pop("_laws", None)
        return d[self.name]


class CartesianSegment(Segment):
    """Common machinery of the Cartesian segments (do not build directly)."""

    robot = None
    _pos = _PartLaws("_pos")  # (found only where a segment has no own _pos: a part whose laws are not built yet)
    _orient = _PartLaws("_orient")

    def _setup(self, robot, pos, orient, q_start, opts, *, name=None, ctx=None, q_internal=False, ends=_ENDS_LIST):
        """The segment on the pose law (pos, orient) from q_start, with the options ``opts`` (of
        :func:`_options`, already checked), and its construction check. ``ctx``: ``_context(robot, opts["method"])``
        already looked up; ``q_internal``: q_start is the planner's own joint vector (a previous segment's end or
        cut, a checked start: finite, float64, shape (dof,)), taken without :func:`check_vector`'s copy and tests (the
        check's kernel copies it; tests/path/test_path_stage_fast.py). ``ends``: the s a lazy check evaluates in its
        kernel call (memoized: ``_ENDS_LIST`` both ends, ``_END_LIST`` s = 1 alone; the memo is a pure function of s,
        so an end left out is evaluated, to the same floats, by its own call if asked for)."""
        self._name = name or type(self).__name__
        self._opts = opts
        check_points, rotation_length = opts["check_points"], opts["rotation_length"]
        singular_tol, method, start_tol = opts["singular_tol"], opts["method"], opts["start_tol"]
        self.robot = robot
        if ctx is None:
            ctx = _context(robot, method)
        self.dof = ctx.dof
        self._pos, self._orient = pos, orient
        self._solver = ctx.solver
        if self._solver.kind == "dls" and check_points > DLS_CHECK_POINTS_MAX:
            raise PathError(f"{self._name}: check_points must be an integer in [3, {DLS_CHECK_POINTS_MAX}] with the DLS "
                            f"solver ({robot.name} has no analytic IK; each point is a Newton solve), got {check_points}")
        self._rows = list(ctx.rows)
        self._position_only = ctx.position_only
        self.translation_length = float(pos.length)
        self.rotation_angle = 0.0 if self._position_only else float(orient.angle)
        self.rotation_length = float(rotation_length)
        self.length = _sigma(self.translation_length, rotation_length * self.rotation_angle)
        if self.length < 1e-9:
            raise ZeroLengthPathError(f"{self._name}: zero-length segment (start and end pose coincide to 1e-9: "
                                      f"sigma = {self.length:.3g}); drop it or move the target")
        q0 = q_start if q_internal else check_vector(q_start, ctx.dof, f"{self._name} q_start")
        self._kin = ctx.kin
        self._all_rows = ctx.all_rows
        self._dense = not opts["lazy_check"]
        grid = _LAZY_GRID.copy() if opts["lazy_check"] else np.linspace(0.0, 1.0, int(check_points))
        self._branch = 0  # q0's, set by the check
        self._ctx = ctx
        self._prm = self._compiled_data()
        if self._prm is not None:  # OPW arm, compiled chain: the whole check in one kernel call
            self._check_compiled(q0, grid, singular_tol, start_tol, nearest=not opts["lazy_check"],
                                 memo_ends=ends if opts["lazy_check"] else ())
            self._grid_list = self._grid_s.tolist()
            return
        X0 = self._poses(np.array([0.0]))[0]
        err = pose_error(X0, robot.fk(q0))[self._rows]
        if np.abs(err).max() > start_tol:
            raise PathError(_start_text(self._name, np.abs(err).max()))
        self._check(q0, grid, singular_tol, knots=opts["lazy_check"])
        self._grid_list = self._grid_s.tolist()

    def _compiled_data(self):
        """The segment array of :func:`pitom.path._compiled.cartesian_points`, or None where the
        compiled path does not apply (not an OPW arm, a joint not revolute about z, no matched TCP
        frame): then the Pinocchio implementation below evaluates."""
        ctx = self._ctx
        chain = ctx.chain
        if chain is None:
            return None
        parent, geom, frame = chain
        pos, orient = self._pos, self._orient
        pos_kind = _POS_KINDS.get(type(pos), _compiled.POS_GIVEN)
        otype = type(orient)
        orient_kind = (_compiled.ORIENT_SLERP if otype is Slerp else
                       _compiled.ORIENT_SUPERPOSED if otype is Superposed else _compiled.ORIENT_GIVEN)
        prm = _compiled.segment_array(pos_kind, orient_kind, self._branch, frame, ctx.opw, pos, orient, ctx.template)
        self._kargs = (parent, geom, prm)
        self._memo = {}  # float s -> (q, f', f'') of the scalar compiled evaluation (a pure function of s)
        self._given = pos_kind == _compiled.POS_GIVEN or orient_kind == _compiled.ORIENT_GIVEN
        return prm

    @property
    def dense_intervals(self) -> int:
        """Sample intervals in s the default planner's dense guarantee needs at least on this path (docs/planning.md
        1.7): for a Bézier position curve 8 per width r_min / L of its tightest bend (the acceleration peak of a bend
        is ≈ r_min / L wide in s; ceil(8 L / r_min), ≤ 400 as :data:`~pitom.path.curves.BEND_RATIO_MIN` bounds
        r_min / L from below; with 4 a seeded cubic reached 1.0051 × τ_max on 20,001 samples, with 8 the worst of 60
        was 1.0009, tests/planning/test_bezier_bend.py); 0 for lines and arcs (constant curvature: the planner's own
        count)."""
        pos = self.__dict__.get("_pos")  # (a still line's part keeps no _pos until read: _PartLaws, a line)
        if type(pos) is not BezierCurve:
            return 0
        r = pos.tightest_bend()[0]
        return 0 if r == math.inf else int(math.ceil(8.0 * pos.length / r))

    def compiled_args(self):
        """(parent, geom, prm, grid_s, grid_q): the arguments of :func:`pitom.path._compiled.cartesian_points`
        after s, for compiled callers that evaluate this segment themselves (the planner's driver), or None where
        the kernel alone cannot evaluate it (no compiled chain, pose laws evaluated in Python first, or a subclass
        whose own ``evaluate`` the kernel would bypass)."""
        if self._prm is None or self._given or type(self).evaluate is not CartesianSegment.evaluate:
            return None
        parent, geom, prm = self._kargs
        return parent, geom, prm, self._grid_s, self._grid_q

    # ------------------------------------------------------------------ geometry
    def _geometry(self, s):
        p, dp, ddp = self._pos.eval(s)
        R, w, dw = self._orient.eval(s)
        return p, dp, ddp, R, w, dw

    def _poses(self, s):
        pos, orient = self._pos, self._orient
        if type(pos) is LineCurve and type(orient) is Slerp:  # the p and R of their eval (the same expressions),
            if s.size == 1:  # one pose (the end pose every next move starts from): the same float operations on
                s0 = s[0]  # numpy scalars, without the (N, …) broadcasting (np.sin as for the arrays)
                X = np.zeros((1, 4, 4))
                if orient.angle == 0.0 and s0 > 0.0:  # a = +0, sin(+0) = +0: the Slerp's constant R (Slerp.constant)
                    X[0, :3, :3] = orient.constant()[0]
                else:
                    a = s0 * orient.angle
                    h = np.sin(0.5 * a)
                    X[0, :3, :3] = orient.R0 + np.sin(a) * orient._KR0 + (2.0 * h * h) * orient._K2R0
                # p0 + s0 d in floats: numpy's multiply and add on each component are these two IEEE roundings
                # (tests/path/test_path_stage_lat7.py)
                (a0, a1, a2), (d0, d1, d2), sf = pos.p0.tolist(), pos.d.tolist(), float(s0)
                X[0, :3, 3] = (a0 + sf * d0, a1 + sf * d1, a2 + sf * d2)
                X[0, 3, 3] = 1.0
                return X
            p = pos.p0 + s[:, None] * pos.d  # without the tangents the pose does not use (~10 µs: the end pose
            a = s * orient.angle  # of every previous line an arrival starts from)
            h = np.sin(0.5 * a)
            R = orient.R0 + np.sin(a)[:, None, None] * orient._KR0 + (2.0 * h * h)[:, None, None] * orient._K2R0
        else:
            p, _, _, R, _, _ = self._geometry(s)
        X = np.zeros((s.size, 4, 4))
        X[:, :3, :3] = R
        X[:, :3, 3] = p
        X[:, 3, 3] = 1.0
        return X

    def _where(self, s):
        return f"{self._name} ({self.robot.name}) at s = {s:.6g}"

    # ------------------------------------------------------------------ construction check
    def _check(self, q0, grid, singular_tol, knots=False):
        """The construction check on ``grid`` from q0; ``knots``: the knots of a lazy check (OPW: the
        kept branch only, no nearest-branch test — the dense check, ``knots`` False, makes it)."""
        robot, solver = self.robot, self._solver
        X = self._poses(grid)
        lo, hi = robot.limits.q_min, robot.limits.q_max
        qs = np.empty((grid.size, robot.dof))
        if solver.kind == "dls":
            q_prev, step = q0, np.zeros(robot.dof)
            for k, s in enumerate(grid):
                q, ok, e = self._newton_predicted(X[k], q_prev + step)
                if not ok:  # the damped least squares solver from the previous point
                    q, ok, e = solver.newton(X[k], q_prev)
                if not ok:
                    raise PathError(f"{self._where(s)}: the pose is unreachable (IK residual {e:.2e}); "
                                    "move the segment into the workspace")
                q = q + TWO_PI * np.round((q_prev - q) / TWO_PI)
                step = q - q_prev if k else step  # the next point's predictor: the last step repeated
                qs[k] = q_prev = q
            steps = np.linalg.norm(np.diff(qs, axis=0), axis=1)
            big = np.flatnonzero(steps > max(0.2, 20.0 * np.median(steps)))
            if big.size:
                k = int(big[0]) + 1
                j = int(np.argmax(np.abs(qs[k] - qs[k - 1])))
                raise PathError(f"{self._where(grid[k])}: the solution jumps (joint {j + 1} by "
                                f"{qs[k, j] - qs[k - 1, j]:.3f} rad), the path would flip IK branch; split the segment")
            self._branch = -1
            J = robot.jacobian(qs)[:, self._rows, :]
            _, dp, _, _, w, _ = self._geometry(grid)
            xp = np.concatenate([dp, w], 1)[:, self._rows]
            sv = np.linalg.svd(J, compute_uv=False)
            ratio = sv[:, -1] / sv[:, 0]
            k = int(np.argmin(ratio))
            if ratio[k] < singular_tol:
                _, _, Vt = np.linalg.svd(J[k])
                j = int(np.argmax(np.abs(Vt[-1])))
                raise PathError(f"{self._where(grid[k])}: near a singularity (σ_min/σ_max = {ratio[k]:.2e}, "
                                f"mostly joint {j + 1}); {_singular_advice(grid[k])}")
            self._grid_dq = np.linalg.solve(J, xp[..., None])[..., 0]  # (5.3) f' on the grid, for _q's start
        else:
            start_branch, _ = solver.branch_and_margin(q0)
            start_branch = int(start_branch[0])
            if knots and grid.size <= _LOOP_SOLVE_MAX and solver.kind == "opw":
                # the knots of a lazy check: the kept branch only, pose by pose in floats (the branch test
                # against the other branches is the dense check's; the margins below still apply)
                parts = [solver.solve_branch(X[k:k + 1], start_branch) for k in range(grid.size)]
                q_b, valid_b, why_b = (np.concatenate(a) for a in zip(*parts))
                qs = self._continuation(grid, q_b[:, None, :], valid_b[:, None], why_b[:, None], q0, 0)
            else:
                if grid.size <= _LOOP_SOLVE_MAX:  # a few poses: the one-pose float solver beats numpy's
                    parts = [solver.solve(X[k:k + 1]) for k in range(grid.size)]
                    sol, valid, why = (np.concatenate(a) for a in zip(*parts))
                else:
                    sol, valid, why = solver.solve(X)
                qs = self._continuation(grid, sol, valid, why, q0, start_branch)
            self._check_margins(grid, solver.branch_and_margin(qs)[1], singular_tol)
            self._branch = start_branch
            self._verify(grid, X, qs)
        self._check_range(grid, qs)
        self._grid_s, self._grid_q = grid, qs

    def _check_range(self, grid, qs):
        """PathError naming s and the joint where a grid solution leaves the joint range."""
        lo, hi = self.robot.limits.q_min, self.robot.limits.q_max
        out = (qs < lo - 1e-12) | (qs > hi + 1e-12)
        if np.any(out):
            k, j = np.argwhere(out)[0]
            lim = lo[j] if qs[k, j] < lo[j] else hi[j]
            raise PathError(
                f"{self._where(grid[k])}: joint {j + 1} = {qs[k, j]:.6f} rad leaves its range (limit {lim:.6f} rad); "
                "move the segment or start on another branch"
            )

    def _check_margins(self, grid, margins, singular_tol):
        """PathError naming s and the singularity where the smallest margin (N, 3) is below singular_tol."""
        solver = self._solver
        k, m = np.unravel_index(int(np.argmin(margins)), margins.shape)
        if margins[k, m] < singular_tol:
            raise PathError(
                f"{self._where(grid[k])}: within {margins[k, m]:.2e} of a singularity ({solver.margin_names[m]}, "
                f"joint {solver.margin_joints[m] + 1}); {_singular_advice(grid[k])} (singular_tol = {singular_tol})"
            )

    def _check_compiled(self, q0, grid, singular_tol, start_tol, nearest, memo_ends=()):
        """The construction check in one call of :func:`pitom.path._compiled.check_grid` (OPW arms with
        the compiled chain): the start pose, the IK continuation (``nearest``: the kept branch must be the
        nearest solution at every point, as :meth:`_continuation`; else it must exist), then the
        singularity margins, the joint range and the fk check of the solutions, in the order and with the
        messages of the Python check. Sets the grid and the branch (q0's) and ``prm[2]``; ``memo_ends``: the same call
        evaluates the segment at s = 0 and 1 on the new grid (the memo of ``evaluate(0.0)``, ``evaluate(1.0)``: the
        ends every planner asks for, ``_ENDS_LIST``, or s = 1 alone, ``_END_LIST``; () none; not for the pose laws
        evaluated in Python, ``_given``)."""
        parent, geom, prm = self._kargs
        geo = _compiled.NO_GEO
        if self._given:
            geo = np.concatenate([np.reshape(a, (grid.size, -1)) for a in self._geometry(grid)], axis=1)
        q0 = np.array(q0, dtype=float)  # a writable contiguous copy (one kernel specialization)
        lo, hi = _range_bounds(self.robot)
        if self._given:
            memo_ends = ()
        ends = _ENDS_ARRAYS.get(memo_ends) if memo_ends else _NO_ENDS
        if ends is None:
            ends = np.array(memo_ends)
        code, k, detail, branch, qs, margins, resid, fails, ecode, out = _compiled.check_grid(
            grid, parent, geom, prm, geo, q0, start_tol, nearest, singular_tol, lo, hi, ends)
        if code:
            if code == _compiled.CHECK_START:
                raise PathError(_start_text(self._name, detail))
            if code == _compiled.CHECK_WORKSPACE:
                reason = self._solver.why_text.get(int(detail), "unreachable")
                raise PathError(f"{self._where(grid[k])}: the path leaves the workspace ({reason}); move the segment")
            raise PathError(self._flip_text(grid[k], int(branch), int(detail)))  # CHECK_FLIP
        # the margins, the fk check and the joint range in this order, as in _check (_verify, _check_range); the
        # kernel made each test (``fails``: margins.min() >= singular_tol, resid.max() <= 1e-9, qs inside
        # [lo, hi]), the search for the failing point and its message only where one fails
        if fails:
            if fails & 1:
                self._check_margins(grid, margins, singular_tol)
            if fails & 2:
                j = int(np.argmax(resid))
                raise PathError(f"{self._where(grid[j])}: the IK solution misses the pose (fk residual {resid[j]:.2e} "
                                "m/rad); move the path away from the singularity")
            if fails & 4:
                self._check_range(grid, qs)
        self._branch = int(branch)
        prm[2] = branch
        self._grid_s, self._grid_q = grid, qs
        self._memo.clear()  # (the branch and the IK references may have changed)
        if ecode == 0:  # the ends evaluated on the new grid by the same kernel call: the memo of evaluate(0.0), (1.0)
            memo = self._memo
            for i, sv in enumerate(memo_ends):
                memo[sv] = (out[0, i], out[1, i], out[2, i])

    def _flip_text(self, s, start_branch, b):
        """The PathError text of a continuation that would flip from IK branch start_branch to b at s."""
        solver = self._solver
        bit = b ^ start_branch
        idx = {4: 0, 2: 1, 1: 2}.get(bit & -bit, 0) if solver.kind == "opw" else 0
        j = solver.margin_joints[idx]
        return (f"{self._where(s)}: the path crosses a singularity ({solver.margin_names[idx]}) and would "
                f"flip IK branch {start_branch} → {b} at joint {j + 1}; move the path away or split it there")

    def _newton_predicted(self, X, q, steps=4, tol=1e-13):
        """(q, converged, residual): Newton steps q ← q + J⁺e on fk(q) = X (task rows; J⁺ the
        pseudo-inverse, J⁻¹ for a square J) from a predicted q — the construction continuation of DLS
        segments, where the previous points predict the next to O(Δs²) and two steps reach ``tol``
        (the tolerance of the damped least squares solver, which takes over where this fails)."""
        rows, kin = self._rows, self._kin
        q = np.array(q, dtype=float)
        e = math.inf
        for _ in range(steps + 1):
            Xq, J = kin.pose_jacobian(q)
            err = pose_error(X, Xq)[rows]
            e = float(np.linalg.norm(err))
            if e < tol or not math.isfinite(e):
                break
            J = J[rows]
            try:
                q += np.linalg.solve(J, err) if J.shape[0] == J.shape[1] else np.linalg.lstsq(J, err, rcond=None)[0]
            except np.linalg.LinAlgError:  # a singular J: the damped solver's case
                break
        return q, e < tol, e

    def check_dense(self):
        """The construction check of a ``lazy_check`` segment on its full ``check_points`` grid (the same
        tests: workspace, IK branch continuity, singularity margins, joint range, fk), raising PathError
        naming s. The segment's own grid — and so every evaluation — is left as it was. A no-op once
        done (or for a segment built without ``lazy_check``)."""
        if self.dense_checked:
            return
        whole = getattr(self, "_whole", None)
        if whole is not None:
            whole.check_dense()
            return
        saved = (self._grid_s, self._grid_q, self._branch, getattr(self, "_grid_dq", None))
        # the memoized evaluations (functions of the grid and branch restored below: kept, as before the check — the
        # next arrival reads this segment's end and cuts; the check itself clears the memo, _check_compiled)
        memo = dict(self._memo) if self._prm is not None else None
        grid = np.linspace(0.0, 1.0, self._opts["check_points"])
        try:
            if self._prm is not None:  # the kernel's check; prm (the branch) is restored below
                self._check_compiled(self._grid_q[0], grid, self._opts["singular_tol"], math.inf, nearest=True)
            else:
                self._check(self._grid_q[0], grid, self._opts["singular_tol"])
        finally:
            self._grid_s, self._grid_q, self._branch, dq = saved
            if dq is not None:
                self._grid_dq = dq
            if self._prm is not None:
                self._prm[2] = self._branch
                self._memo.clear()
                self._memo.update(memo)
        self._dense = True

    @property
    def dense_checked(self) -> bool:
        """Whether the full construction check ran (for a part: on its whole)."""
        whole = getattr(self, "_whole", None)
        return self._dense or (whole is not None and whole.dense_checked)

    def _continuation(self, grid, sol, valid, why, q0, start_branch):
        """The IK continuation along the grid, vectorized: point k takes, among its valid solutions
        (each shifted by 2π to be nearest point k − 1's), the one nearest point k − 1's; that must be
        the start branch at every point (else the path crosses a singularity). On the start branch
        the 2π shifts follow by unwrapping (nearest to the previous point, as the loop did), and the
        branch test compares all candidates against the previous point at once."""
        solver = self._solver
        n = grid.size
        missing = ~valid.any(axis=1)
        own = sol[:, start_branch]  # NaN where the start branch does not exist
        prev = np.empty_like(own)
        # unwrap the start branch point to point, the first point nearest q0
        first = own[0] + TWO_PI * np.round((q0 - own[0]) / TWO_PI)
        if np.all(np.isfinite(own)):
            d = np.diff(own, axis=0)
            d -= TWO_PI * np.round(d / TWO_PI)
            qs = np.concatenate([first[None], first + np.cumsum(d, axis=0)])
        else:
            qs = np.full_like(own, np.nan)
            qs[0] = first
            for k in range(1, n):
                qs[k] = own[k] + TWO_PI * np.round((qs[k - 1] - own[k]) / TWO_PI)
        prev[0], prev[1:] = q0, qs[:-1]
        cand = sol + TWO_PI * np.round((prev[:, None, :] - sol) / TWO_PI)
        dist = np.where(valid, np.linalg.norm(cand - prev[:, None, :], axis=2), np.inf)
        best = np.argmin(dist, axis=1)
        bad = np.flatnonzero(missing | ((best != start_branch)
                                        & ~(dist[np.arange(n), start_branch] <= dist[np.arange(n), best])))
        if bad.size:
            k = int(bad[0])
            if missing[k]:
                reason = solver.why_text.get(int(why[k].max()), "unreachable")
                raise PathError(f"{self._where(grid[k])}: the path leaves the workspace ({reason}); move the segment")
            raise PathError(self._flip_text(grid[k], start_branch, int(best[k])))
        return qs

    # ------------------------------------------------------------------ evaluation (5.3)
    def _q(self, s, X, verify=True):
        """INV(x(s)) on the kept branch for s (N,), poses X (N, 4, 4); fk-verified unless ``verify``
        is False (then the caller verifies, as :meth:`evaluate` does from its Jacobian pass)."""
        solver = self._solver
        if solver.kind == "dls":
            return self._q_dls(s, X)
        q_ref = _interp_rows(s, self._grid_s, self._grid_q)
        if solver.kind == "opw":
            q, valid, _ = solver.solve_branch(X, self._branch, q_ref)
        else:
            sol, valid, _ = solver.solve(X, q_ref)
            q, valid = sol[:, self._branch], valid[:, self._branch]
        bad = np.flatnonzero(~valid)
        if bad.size:
            raise PathError(f"{self._where(s[bad[0]])}: the pose is unreachable between the checked points; "
                            "increase check_points to see where")
        q = q + TWO_PI * np.round((q_ref - q) / TWO_PI)
        if verify:
            self._verify(s, X, q)
        return q

    def _q_dls(self, s, X, newton_steps=4):
        """DLS segments: INV(x(s)) by batched Newton steps q ← q + J⁻¹ e from the cubic Hermite
        interpolation of the construction grid (q and f' = J⁻¹x' at the grid points, error O(Δs⁴)),
        so one or two steps reach the residual ‖e‖ < 1e-13 of the Levenberg–Marquardt solver; points
        that do not converge in ``newton_steps`` are handed to that solver, started at the same q."""
        gs, gq, gdq = self._grid_s, self._grid_q, self._grid_dq
        k = np.clip(np.searchsorted(gs, s, side="right") - 1, 0, gs.size - 2)
        h = (gs[k + 1] - gs[k])[:, None]
        u = (s[:, None] - gs[k][:, None]) / h
        q_ref, _, _ = hermite(gq[k], h * gdq[k], gq[k + 1], h * gdq[k + 1], u)
        q = q_ref.copy()
        rows, robot, tol = self._rows, self.robot, 1e-13  # tol: the same as _DLSSolver.newton's
        todo = np.arange(s.size)
        for _ in range(newton_steps):
            err = pose_error(X[todo], robot.fk(q[todo]))[:, rows]
            done = np.linalg.norm(err, axis=1) < tol
            todo, err = todo[~done], err[~done]
            if todo.size == 0:
                break
            J = robot.jacobian(q[todo])[:, rows, :]
            q[todo] += np.linalg.solve(J, err[..., None])[..., 0]
        else:
            err = pose_error(X[todo], robot.fk(q[todo]))[:, rows]
            todo = todo[np.linalg.norm(err, axis=1) >= tol]
        for i in todo:  # rare: fall back to damped least squares from the interpolated start
            qi, ok, e = self._solver.newton(X[i], q_ref[i])
            if not ok:
                raise PathError(f"{self._where(s[i])}: IK did not converge (residual {e:.2e})")
            q[i] = qi
        return q + TWO_PI * np.round((q_ref - q) / TWO_PI)

    def _verify(self, s, X, q):
        """PathError unless fk(q) reproduces the poses X on the task rows to 1e-9 [m, rad]."""
        err = np.abs(pose_error(X, self.robot.fk(q))[:, self._rows]).max(axis=1)
        k = int(np.argmax(err))
        if err[k] > _VERIFY_TOL:
            raise PathError(f"{self._where(s[k])}: the IK solution misses the pose (fk residual {err[k]:.2e} m/rad); "
                            "move the path away from the singularity")

    def evaluate(self, s):
        if type(s) in _SCALARS:  # the planner's scalar calls: no array conversion, no re-validation
            sv = float(s)
            if 0.0 <= sv <= 1.0:
                if self._prm is not None:  # memoized: the same s is asked for again (ends, cuts, sub, q_end)
                    hit = self._memo.get(sv)
                    if hit is None:
                        hit = self._compiled_eval(np.array((sv,)), True)
                        if len(self._memo) < _MEMO_MAX:
                            self._memo[sv] = hit
                    return hit[0].copy(), hit[1].copy(), hit[2].copy()
                return self._evaluate1(sv)
        elif type(s) is np.ndarray and self._prm is not None and s.dtype == np.float64 and s.ndim == 1 \
                and s.size and s.flags.c_contiguous:  # the planner's knot arrays: the kernel checks s itself
            return self._compiled_eval(s, False)
        s, scalar = check_s(s, f"{self._name}.evaluate")
        if s.size == 0:
            return tuple(np.zeros((0, self.dof)) for _ in range(3))
        if self._prm is not None:
            return self._compiled_eval(s, scalar)
        if scalar:
            return self._evaluate1(float(s[0]))
        if s.size <= _LOOP_MAX:
            return tuple(np.array(a) for a in zip(*(self._evaluate1(x) for x in s.tolist())))
        p, dp, ddp, R, w, dw = self._geometry(s)
        n, rows, kin = s.size, self._rows, self._kin
        X = np.zeros((n, 4, 4))
        X[:, :3, :3], X[:, :3, 3], X[:, 3, 3] = R, p, 1.0
        q = self._q(s, X, verify=False)
        J = np.empty((n, 6, self.dof))
        Xq = np.empty((n, 4, 4))
        for i in range(n):
            Xq[i], J[i] = kin.pose_jacobian(q[i])
        if self._solver.kind != "dls":  # DLS solutions come out of Newton at 1e-13 already
            err = np.abs(pose_error(X, Xq)[:, rows]).max(axis=1)  # fk from the Jacobian's own pass
            k = int(np.argmax(err))
            if not err[k] <= _VERIFY_TOL:
                raise PathError(f"{self._where(s[k])}: the IK solution misses the pose (fk residual {err[k]:.2e} "
                                "m/rad); move the path away from the singularity")
        if not self._all_rows:
            J = J[:, rows, :]
        xp = np.concatenate([dp, w], 1)[:, rows]
        for k in range(n):  # the singularity test of J, on its LU (the same as the scalar and compiled paths)
            lu, _, info = _getrf(J[k])
            ratio = 0.0 if info != 0 else _pivot_ratio(lu)
            if not ratio >= _compiled.PIVOT_RATIO_MIN:
                raise PathError(f"{self._where(s[k])}: {_singular_text(ratio)}")
        dq = np.linalg.solve(J, xp[..., None])[..., 0]  # (5.3) f' = J⁻¹ x'
        Jd = np.stack([kin.jacobian_dot(q[i], dq[i]) for i in range(n)])[:, rows, :]
        xpp = np.concatenate([ddp, dw], 1)[:, rows]
        ddq = np.linalg.solve(J, (xpp - np.einsum("nij,nj->ni", Jd, dq))[..., None])[..., 0]  # (5.3) f''
        return q, dq, ddq

    def _eval_shared(self, s: float):
        """``evaluate(s)`` at a float s without its three copies: on the compiled route the memo's own arrays (the path
        stage's reads — the blend's cuts and ends, ``sub_ends`` — which never write them; the same floats, memoized as
        ``evaluate`` memoizes them); elsewhere (and for a subclass with its own ``evaluate``) ``evaluate(s)``."""
        if self._prm is not None and 0.0 <= s <= 1.0 and type(self).evaluate is CartesianSegment.evaluate:
            hit = self._memo.get(s)
            if hit is None:
                hit = self._compiled_eval(np.array((s,)), True)
                if len(self._memo) < _MEMO_MAX:
                    self._memo[s] = hit
            return hit
        return self.evaluate(s)

    def _prefetch(self, s: float, t: float):
        """Memoize the compiled evaluations at two float s, t ∈ [0, 1] (neither memoized yet) in one kernel call — the
        values ``_eval_shared`` would memoize one call each (:func:`pitom.path._compiled.cartesian_points` computes each
        point alone: the same floats, tests/path/test_path_stage_lat7.py). Never raises: a point the kernel refuses
        (and those after it) is left out, so its own evaluation raises as before. A no-op off the compiled route (and
        for pose laws evaluated in Python), for a subclass with its own ``evaluate``, or without room in the memo."""
        if (self._prm is None or self._given or type(self).evaluate is not CartesianSegment.evaluate
                or type(s) is not float or type(t) is not float or not (0.0 <= s <= 1.0 and 0.0 <= t <= 1.0)):
            return
        memo = self._memo
        if s == t or s in memo or t in memo or len(memo) + 2 > _MEMO_MAX:
            return
        parent, geom, prm = self._kargs
        code, k, _, out = _compiled.cartesian_points(np.array((s, t)), parent, geom, prm, _compiled.NO_GEO,
                                                     self._grid_s, self._grid_q)
        for i, sv in enumerate((s, t)[: 2 if code == 0 else k]):
            memo[sv] = (out[0, i], out[1, i], out[2, i])

    def evaluate_ends(self):
        """(q, f', f'') at s = 0 and at s = 1, as ``evaluate(0.0)`` and ``evaluate(1.0)`` (memoized): on the compiled
        route in one kernel call for both (the same per-point computation as two scalar calls)."""
        if self._prm is not None and 0.0 not in self._memo and 1.0 not in self._memo and len(self._memo) + 2 <= _MEMO_MAX:
            q, dq, ddq = self._compiled_eval(np.array((0.0, 1.0)), False)
            self._memo[0.0] = (q[0], dq[0], ddq[0])
            self._memo[1.0] = (q[1], dq[1], ddq[1])
        return self.evaluate(0.0), self.evaluate(1.0)

    def _compiled_eval(self, s, scalar):
        """(5.3) at s (N,) in one call of :func:`pitom.path._compiled.cartesian_points`; the pose laws
        the kernel does not have (a position curve or an orientation law other than line, arc, Bézier, slerp and the
        blend orientation ``Superposed``) are evaluated here first (``eval1`` point by
        point up to ``_LOOP_MAX`` points, as the Python path, vectorized beyond)."""
        if not s.flags.writeable:  # a read-only s would compile (and cache) a second specialization
            s = s.copy()
        geo = _compiled.NO_GEO
        if self._given:
            if s.size <= _LOOP_MAX:
                parts = [self._geometry1(x) for x in s.tolist()]
                geo = np.array([np.concatenate([np.ravel(a) for a in g]) for g in parts])
            else:
                geo = np.concatenate([np.reshape(a, (s.size, -1)) for a in self._geometry(s)], axis=1)
        parent, geom, prm = self._kargs
        code, k, detail, out = _compiled.cartesian_points(s, parent, geom, prm, geo, self._grid_s, self._grid_q)
        if code == 4:  # NaN or s outside [0, 1] in an unchecked array: check_s says which and where
            check_s(s, f"{self._name}.evaluate")
            raise PathError(f"{self._name}.evaluate: s[{k}] = {s[k]!r} is outside [0, 1]")
        if code:
            self._compiled_error(code, float(s[k]), detail, out[0, k])
        if scalar:
            return out[0, 0], out[1, 0], out[2, 0]
        return out[0], out[1], out[2]

    def _compiled_error(self, code, s, detail, q):
        where = self._where(s)
        if code == 1:
            raise PathError(f"{where}: the pose is unreachable between the checked points; "
                            "increase check_points to see where")
        if code == 2:  # the residual as the Python path reports it (pose_residual's θ ≈ π case included)
            X = self._poses(np.array([s]))[0]
            err = _pose_residual(X, self.robot.fk(q), self._rows)
            raise PathError(f"{where}: the IK solution misses the pose (fk residual {err:.2e} m/rad); "
                            "move the path away from the singularity")
        raise PathError(f"{where}: {_singular_text(detail)}")

    def _geometry1(self, s: float):
        """p, p', p'', R, ω, ω' at one float s ((3,), (3, 3) arrays)."""
        pos, orient = self._pos, self._orient  # eval1: the curve's one-float evaluation, where it has one
        if hasattr(pos, "eval1"):
            p, dp, ddp = pos.eval1(s)
        else:
            p, dp, ddp = (a[0] for a in pos.eval(np.array([s])))
        if hasattr(orient, "eval1"):
            R, w, dw = orient.eval1(s)
        else:
            R, w, dw = (a[0] for a in orient.eval(np.array([s])))
        return p, dp, ddp, R, w, dw

    def _q_ref1(self, s: float):
        """Linear interpolation of the construction grid at s (the IK reference of :meth:`_q`)."""
        gs, gq = self._grid_list, self._grid_q
        k = min(max(bisect.bisect_right(gs, s) - 1, 0), len(gs) - 2)
        u = (s - gs[k]) / (gs[k + 1] - gs[k])
        return gq[k] + u * (gq[k + 1] - gq[k])

    def _evaluate1(self, s: float):
        """(q, f', f'') at one s ∈ [0, 1], the same (5.3) as the vectorized path: INV on the kept
        branch only, fk verification (1e-9) of that solution from the Jacobian's own kinematics pass."""
        p, dp, ddp, R, w, dw = self._geometry1(s)
        X = np.empty((4, 4))
        X[:3, :3], X[:3, 3], X[3] = R, p, (0.0, 0.0, 0.0, 1.0)
        solver, kin = self._solver, self._kin
        if solver.kind == "dls":
            q = self._q_dls(np.array([s]), X[None])[0]
            Xq, J = kin.pose_jacobian(q)
        else:
            q_ref = self._q_ref1(s)
            q, _ = solver.solve_one_branch(X, self._branch, q_ref)
            if q is None:
                raise PathError(f"{self._where(s)}: the pose is unreachable between the checked points; "
                                "increase check_points to see where")
            Xq, J = kin.pose_jacobian(q)
            err = _pose_residual(X, Xq, self._rows)
            if not err <= _VERIFY_TOL:
                raise PathError(f"{self._where(s)}: the IK solution misses the pose (fk residual {err:.2e} m/rad); "
                                "move the path away from the singularity")
        if self._all_rows:
            xp, xpp = np.concatenate((dp, w)), np.concatenate((ddp, dw))
        else:
            J = J[self._rows]
            xp, xpp = np.concatenate((dp, w))[self._rows], np.concatenate((ddp, dw))[self._rows]
        # one LU factorization of J for both solves (LAPACK gesv/getrs, as np.linalg.solve uses)
        lu, piv, dq, info = _gesv(J, xp)  # (5.3) f' = J⁻¹ x'
        ratio = 0.0 if info != 0 else _pivot_ratio(lu)
        if not ratio >= _compiled.PIVOT_RATIO_MIN:
            raise PathError(f"{self._where(s)}: {_singular_text(ratio)}")
        Jd = kin.jacobian_dot(q, dq)
        if not self._all_rows:
            Jd = Jd[self._rows]
        ddq = _getrs(lu, piv, xpp - Jd @ dq)[0]  # (5.3) f'' = J⁻¹ (x'' − J̇ f')
        return q, dq, ddq

    def pose(self, s):
        """TCP pose (4, 4) or (N, 4, 4) [m] in the base frame; for position-only robots the rotation is fk's."""
        s, scalar = check_s(s, f"{self._name}.pose")
        if s.size == 0:
            return np.zeros((0, 4, 4))
        X = self._poses(s)
        if self._position_only:
            X[:, :3, :3] = self.robot.fk(self._q(s, X))[:, :3, :3]
        return X[0] if scalar else X

    @property
    def branch(self) -> int:
        """IK branch index the segment stays on (−1 for the DLS solver)."""
        return self._branch

    @property
    def q_start(self):
        return self._grid_q[0].copy()

    @property
    def q_end(self):
        return self._eval_shared(1.0)[0].copy()  # (evaluate(1.0)[0]: its q alone copied)

    def tangent(self, s):
        """Unit TCP direction p'/|p'| at scalar s (3,)."""
        s, scalar = check_s(s, f"{self._name}.tangent")
        if not scalar:
            raise PathError(f"{self._name}.tangent: s must be a scalar, got shape {s.shape}")
        _, dp, _ = self._pos.eval(s)
        return dp[0] / np.linalg.norm(dp[0])

    def sub(self, s0, s1):
        """The part s ∈ [s0, s1] as a segment of the same kind over [0, 1] (σ = (s − s0)/(s1 − s0)).

        No new construction check: the part lies on this segment, which was checked on its grid, so
        the part's grid is this one's points inside (s0, s1) with the solutions there (the same
        branch, the same IK references) and the two new ends, evaluated on this segment. Costs two
        evaluations instead of a ``check_points`` continuation."""
        return self.sub_ends(s0, s1)[0]

    def sub_ends(self, s0, s1):
        """(``sub(s0, s1)``, (q(s0), (s1 − s0) f'(s0), q(s1), (s1 − s0) f'(s1))): the part and its end points and
        tangents in its own parameter σ (chain rule of f_p(σ) = f(s0 + σ(s1 − s0))), from the two evaluations of
        this segment that :meth:`sub` makes anyway — equal to the part's own evaluation at σ = 0, 1 to rounding."""
        obj, q0, dq0, q1, dq1, span = self._part(s0, s1)
        return obj, (q0.copy(), dq0 * span, q1.copy(), dq1 * span)

    def _sub_floats(self, s0, s1):
        """:meth:`sub_ends` with the ends as lists of floats (``ndarray.tolist()`` of its four arrays: q(s0), (s1 − s0)
        f'(s0), q(s1), (s1 − s0) f'(s1) — numpy's elementwise product by the float span is the IEEE product of each
        component, so the same floats), without the four arrays (pitom.motion keeps the floats of a piece's ends)."""
        obj, q0, dq0, q1, dq1, span = self._part(s0, s1)
        return obj, (q0.tolist(), [x * span for x in dq0.tolist()], q1.tolist(), [x * span for x in dq1.tolist()])

    def _part(self, s0, s1):
        """(``sub(s0, s1)``, q(s0), f'(s0), q(s1), f'(s1), s1 − s0) with this segment's memoized (read-only) end arrays."""
        if not (type(s0) is float and type(s1) is float and 0.0 <= s0 < s1 <= 1.0):  # (the planner's floats: valid)
            s0, s1 = self._check_sub(s0, s1)
        q0, dq0, _ = self._eval_shared(s0)  # (read only: the part's grid and the ends copy them)
        q1, dq1, _ = self._eval_shared(s1)
        obj = object.__new__(type(self))
        if (_still_line(self) and type(s0) is float and math.copysign(1.0, s0) > 0.0
                and self._prm is not None and self._prm.shape[0] == _compiled.PRM_SIZE and not hasattr(self, "_grid_dq")):
            obj._setup_still_line_part(self, s0, s1, q0, q1)  # (the parts of benchmark 1's lines: one route, lat8)
        else:
            obj._setup_part(self, s0, s1, q0, q1, dq0, dq1)
        return obj, q0, dq0, q1, dq1, s1 - s0

    def _setup_still_line_part(self, parent, s0: float, s1: float, q0, q1):
        """:meth:`_setup_part` of a part [s0, s1] (floats, 0 ≤ +s0 < s1 ≤ 1) of a CartesianLine whose Slerp does not turn
        (angle exactly 0; its axis matrix K known), on the compiled route with a whole segment array: the same state
        and floats in one function — ``LineCurve.sub``'s points and chord in floats, ``_orient_part``'s non-turning
        Slerp part, the grid, and ``_part_data``'s array with the line's six floats in one write — without the general
        route's calls and type tests (tests/path/test_path_stage_lat8.py checks every attribute against it)."""
        self._name, self._opts = parent._name, parent._opts
        self.robot, self.dof = parent.robot, parent.dof
        ppos, porient = parent._pos, parent._orient
        # LineCurve.sub (its float branch): p0 + s0 d, p0 + s1 d and their difference, the length by numpy's d·d
        (a0, a1, a2), (d0, d1, d2) = ppos.p0.tolist(), ppos.d.tolist()
        b0, b1, b2 = a0 + s0 * d0, a1 + s0 * d1, a2 + s0 * d2
        c0, c1, c2 = a0 + s1 * d0, a1 + s1 * d1, a2 + s1 * d2
        e0, e1, e2 = c0 - b0, c1 - b1, c2 - b2
        d = np.array((e0, e1, e2))
        L = math.sqrt(float(d.dot(d)))  # (d @ d's BLAS ddot without matmul's dispatch)
        # _orient_part of a Slerp that does not turn (+s0): its constant R, K R, K² R and block, r and angle scaled
        # (r · span in floats: numpy's elementwise product is the IEEE product of each component)
        span = s1 - s0
        R, KR, K2R = porient.constant()
        r0, r1, r2 = porient.r.tolist()
        r0, r1, r2 = r0 * span, r1 * span, r2 * span
        angle = porient.angle * span
        block = porient.constant_block()
        # the LineCurve (p0 + s0 d, p0 + s1 d, their difference d, L) and the Slerp part (r, angle, R, K, K R, K² R,
        # block) built on their first read (_PartLaws): the planner reads the kernel array below, not them
        self._laws = ((b0, b1, b2), (c0, c1, c2), d, L, (r0, r1, r2), angle, R, KR, K2R, porient._K, block)
        self._solver, self._rows, self._position_only = parent._solver, parent._rows, parent._position_only
        self.translation_length = L
        self.rotation_angle = 0.0 if self._position_only else angle
        self.rotation_length = parent.rotation_length
        self.length = _sigma(L, self.rotation_length * self.rotation_angle)
        if self.length < 1e-9:
            raise PathError(f"{self._name}.sub({s0}, {s1}): zero-length part; take a longer part")
        gl = parent._grid_list
        i0, i1 = bisect.bisect_right(gl, s0), bisect.bisect_left(gl, s1)  # the grid points in (s0, s1)
        self._grid_list = grid = [0.0, *[(x - s0) / span for x in gl[i0:i1]], 1.0]
        self._grid_s = np.array(grid)
        gq = self._grid_q = np.empty((i1 - i0 + 2, q0.shape[0]))
        gq[0], gq[1:-1], gq[-1] = q0, parent._grid_q[i0:i1], q1
        self._branch = branch = parent._branch
        self._kin, self._ctx = parent._kin, parent._ctx
        self._all_rows = parent._all_rows
        self._dense = parent.dense_checked
        self._whole = getattr(parent, "_whole", parent)
        # _part_data: the whole's array with the part's line (p0, d) and Slerp block, angle, r
        prm = parent._prm.copy()
        prm[2] = branch
        prm[69:75] = (b0, b1, b2, e0, e1, e2)
        prm[81:108] = block
        prm[108:112] = (angle, r0, r1, r2)
        self._prm = prm
        self._kargs = (parent._kargs[0], parent._kargs[1], prm)
        self._memo = {}
        self._given = False

    def _setup_part(self, parent, s0, s1, q0, q1, dq0, dq1):
        """The state of ``parent.sub(s0, s1)`` from the parent's construction grid (see :meth:`sub`)."""
        self._name, self._opts = parent._name, parent._opts
        self.robot, self.dof = parent.robot, parent.dof
        self._pos, self._orient = parent._pos.sub(s0, s1), _orient_part(parent._orient, s0, s1)
        self._solver, self._rows, self._position_only = parent._solver, parent._rows, parent._position_only
        self.translation_length = float(self._pos.length)
        self.rotation_angle = 0.0 if self._position_only else float(self._orient.angle)
        self.rotation_length = parent.rotation_length
        self.length = _sigma(self.translation_length, self.rotation_length * self.rotation_angle)
        if self.length < 1e-9:
            raise PathError(f"{self._name}.sub({s0}, {s1}): zero-length part; take a longer part")
        gs, gl = parent._grid_s, parent._grid_list
        i0, i1 = bisect.bisect_right(gl, s0), bisect.bisect_left(gl, s1)  # the grid points in (s0, s1)
        span = s1 - s0
        # the part's grid: 0, (gs[i0:i1] − s0)/span, 1 (the same float operations, in floats: a handful of points)
        self._grid_list = grid = [0.0, *[(x - s0) / span for x in gl[i0:i1]], 1.0]
        self._grid_s = np.array(grid)
        gq = self._grid_q = np.empty((i1 - i0 + 2, q0.shape[0]))
        gq[0], gq[1:-1], gq[-1] = q0, parent._grid_q[i0:i1], q1
        if hasattr(parent, "_grid_dq"):  # DLS: f' on the grid, in the part's parameter (× span)
            self._grid_dq = np.concatenate((dq0[None], parent._grid_dq[i0:i1], dq1[None])) * span
        self._branch = parent._branch
        self._kin, self._ctx = parent._kin, parent._ctx
        self._all_rows = parent._all_rows
        self._dense = parent.dense_checked
        self._whole = getattr(parent, "_whole", parent)  # a lazy part is checked by checking its whole
        self._prm = self._part_data(parent)

    def _part_data(self, parent):
        """:meth:`_compiled_data` of a part of ``parent`` whose laws are a line or an arc and a Slerp (the parent's
        kinds): the parent's segment array (its robot part, kinds and branch: the part's) copied, with the position
        and orientation laws written as :func:`pitom.path._compiled.segment_array` writes them (the orientation block
        of a Slerp that does not turn from its whole's ``constant_block``: the same floats); else the general route."""
        pprm, pos, orient = parent._prm, self._pos, self._orient
        ptype = type(pos)
        if (pprm is None or type(orient) is not Slerp or pprm.shape[0] != _compiled.PRM_SIZE
                or (ptype is not LineCurve and ptype is not ArcCurve)):
            return self._compiled_data()
        prm = pprm.copy()
        prm[2] = self._branch
        if ptype is LineCurve:
            prm[69:72], prm[72:75] = pos.p0, pos.d
        else:
            prm[69:72], prm[72:75], prm[75:78] = pos.start, pos.u, pos.v
            prm[78], prm[79], prm[80] = pos.r, pos.angle, pos.phi0
        block = getattr(orient, "_block", None)
        if block is None:
            prm[81:90], prm[90:99], prm[99:108] = orient.R0.ravel(), orient._KR0.ravel(), orient._K2R0.ravel()
        else:
            prm[81:108] = block
        prm[108], prm[109:112] = orient.angle, orient.r
        self._kargs = (parent._kargs[0], parent._kargs[1], prm)
        self._memo = {}
        self._given = False
        return prm

    def __repr__(self):
        return (f"{self._name}({self.robot.name}, length={self.length:.6g} m, "
                f"translation={self.translation_length:.6g} m, rotation={self.rotation_angle:.6g} rad)")


def _orient_part(orient, s0, s1):
    """``orient.sub(s0, s1)``; for a Slerp without its rotation_log: the part of R(s) = Exp(s r) R0 on
    [s0, s1] is Exp(σ (s1 − s0) r) R(s0), the same axis (so the same K), r and angle scaled by s1 − s0."""
    if type(orient) is not Slerp:
        return orient.sub(s0, s1)
    part = object.__new__(Slerp)
    s0, s1 = float(s0), float(s1)
    part.r = orient.r * (s1 - s0)
    part.angle = orient.angle * (s1 - s0)
    K = getattr(orient, "_K", None)  # the same axis n = r/θ, so the same K (computed once per whole Slerp)
    if K is not None and orient.angle == 0.0 and math.copysign(1.0, s0) > 0.0:
        # a Slerp that does not turn: R(s0) = R(s1) and the products K R(s0), K² R(s0) are its constant()'s (the same
        # expressions on the same matrix: computed once per whole instead of per part)
        R, KR, K2R = orient.constant()  # (read-only: shared by the parts, as K is)
        part.R0 = part.R1 = R
        part._K, part._KR0, part._K2R0 = K, KR, K2R
        part._block = orient.constant_block()  # the segment array's orientation block of these three
        return part
    part.R0, part.R1 = orient.rot1(s0), orient.rot1(s1)  # (eval1's R)
    if K is None:
        n = orient.r / orient.angle if orient.angle > 0 else np.zeros(3)
        K = np.array([[0.0, -n[2], n[1]], [n[2], 0.0, -n[0]], [-n[1], n[0], 0.0]])
    part._K = K
    part._KR0 = K @ part.R0
    part._K2R0 = K @ part._KR0
    return part


def _orientation(X0, X1, position_only):
    return Fixed() if position_only else Slerp(X0[:3, :3], X1[:3, :3])


def _pose_arg(robot, X, what):
    check_robot(robot, what.split()[0])  # every Cartesian constructor reads its poses here first
    kind = _context(robot, IKMethod.AUTO).solver.kind  # (solver_for(robot).kind, cached per robot)
    if type(X) is np.ndarray and X.dtype == np.float64 and X.shape == (4, 4) and _pose_ok(X):
        return X.astype(float)  # the common case (a float pose that passes): what the general route below returns
    X = real_array(X, f"{what} must be a (4, 4) pose of real numbers")
    if kind == "planar2r" and X.shape == (3,):
        T = np.eye(4)
        T[:3, 3] = check_vector(X, 3, what)
        return T
    X = _check_pose(X, what)
    if X.ndim != 2:  # (_check_pose takes a stack (N, 4, 4) too; a segment's pose is one: review 15)
        raise PathError(f"{what} must be one (4, 4) pose, got a stack of shape {X.shape}")
    return X


def _pos_only(robot, method):
    return _context(robot, method).position_only  # len(solver_for(robot, method).task_rows) < 6


class CartesianLine(CartesianSegment):
    """TCP on the straight line X0 → X1, orientation by slerp (L of Figure 3.2).

    X0, X1: (4, 4) TCP poses [m] in the base frame ((3,) positions for planar robots); q_start: the
    configuration at X0 [rad], which fixes the IK branch. Keywords: see the module docstring.
    """

    def __init__(self, robot, X0, X1, q_start, **options):
        options = _options(type(self).__name__, options)
        method = options["method"]
        X0, X1 = _pose_arg(robot, X0, "CartesianLine X0"), _pose_arg(robot, X1, "CartesianLine X1")
        po = _pos_only(robot, method)
        self._setup(robot, LineCurve(X0[:3, 3], X1[:3, 3]), _orientation(X0, X1, po), q_start, options)


    @classmethod
    def _lazy(cls, robot, X0, X1, q_start, opts, ctx=None):
        """``CartesianLine(robot, X0, X1, q_start, **options)`` for the motion planner's moves (pitom.motion
        ``resolve``): ``opts`` its options as :func:`_options` returns them (checked once, :func:`lazy_options`); X0
        the previous path's end pose or fk(q_start) and q_start the previous move's end or the planner's checked
        start (internal: a float (4, 4) pose that passes the pose test, a finite float (dof,) vector — the
        constructor's route would return a copy of each); X1, the move's target, checked as the constructor checks it
        (the same messages). The same segment as the constructor (tests/path/test_path_stage_fast.py).
        ``ctx``: the ``_context(robot, opts["method"])`` of a segment built by this route for the same robot and options
        before (so ``robot`` passed :func:`check_robot`, a pure test of it): neither is looked up again (the context
        lookup is a WeakKeyDictionary's, ≈ 1 µs hot, ≈ 8 µs inside an arrival; tests/path/test_path_stage_lat7.py)."""
        if ctx is None:
            X1 = _pose_arg(robot, X1, "CartesianLine X1")
            ctx = _context(robot, opts["method"])
        elif type(X1) is np.ndarray and X1.dtype == np.float64 and X1.shape == (4, 4) and _pose_ok(X1):
            X1 = X1.astype(float)  # (_pose_arg's common case: its robot test passed for this robot before, ctx)
        else:
            X1 = _pose_arg(robot, X1, "CartesianLine X1")
        X0 = X0.copy()
        obj = object.__new__(cls)
        internal = type(q_start) is np.ndarray and q_start.dtype == np.float64 and q_start.shape == (ctx.dof,)
        obj._setup(robot, LineCurve(X0[:3, 3], X1[:3, 3]), _orientation(X0, X1, ctx.position_only), q_start, opts,
                   ctx=ctx, q_internal=internal)
        return obj


    @classmethod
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
        pos = LineCurve._from(p_end, X1[:3, 3])  # (LineCurve(np.array(p_end), X1[:3, 3]))
        # (its end memoized by the check's call, not s = 0: a line after a line is entered by a blend, s_cut_b > 0, so
        # evaluate(0.0) comes only where the arrival does not blend — its own kernel call then, the same floats)
        ends = _END_LIST
        if zone > 0.0 and pos.length > 0.0:
            s_b = zone / pos.length  # (_cartesian_blend's s_b = ρ / L for ρ = the zone, the same division)
            if 0.0 < s_b < 1.0:
                ends = (s_b, 1.0)
        obj._setup(robot, pos, orient, q_start, opts, ctx=ctx, q_internal=internal, ends=ends)
        return obj


def _still_line(seg) -> bool:
    """True for a CartesianLine (exactly) on a LineCurve of 3-vectors whose Slerp does not turn (angle exactly 0, its
    axis matrix K known): the segments whose parts and end pose take the float routes (``_part``, :func:`_still_end`)."""
    if type(seg) is not CartesianLine:
        return False
    pos, orient = seg._pos, seg._orient
    return (type(pos) is LineCurve and type(orient) is Slerp and orient.angle == 0.0
            and getattr(orient, "_K", None) is not None and pos.d.shape == (3,) and pos.p0.shape == (3,))


def _still_end(seg):
    """(p(1) as three floats, R(1)) of a line of :func:`_still_line`: the position and rotation
    :meth:`CartesianSegment._poses` gives at s = 1 (p0 + 1·d per component; the Slerp's constant R, read-only), or None
    for any other segment."""
    if not _still_line(seg):
        return None
    pos = seg._pos
    (a0, a1, a2), (d0, d1, d2) = pos.p0.tolist(), pos.d.tolist()
    return (a0 + 1.0 * d0, a1 + 1.0 * d1, a2 + 1.0 * d2), seg._orient.constant()[0]


_LAZY_OPTIONS: dict = {}  # (name, check_points) -> the checked options of the planner's lazily checked moves


def lazy_options(name, check_points):
    """``_options(name, {"check_points": check_points, "lazy_check": True})``, checked once per (name, check_points)
    (the dict is shared by the segments built with it, as their parts and transitions share their options)."""
    key = (name, check_points)
    opts = _LAZY_OPTIONS.get(key)
    if opts is None:
        opts = _LAZY_OPTIONS[key] = _options(name, {"check_points": check_points, "lazy_check": True})
    return opts


class CartesianArc(CartesianSegment):
    """TCP on the circular arc from X0 through the point ``via`` (3,) to X1 [m]; orientation by slerp X0 → X1.

    Use :meth:`from_centre` for an arc given by centre, normal and angle.
    """

    def __init__(self, robot, X0, via, X1, q_start, **options):
        options = _options(type(self).__name__, options)
        method = options["method"]
        X0, X1 = _pose_arg(robot, X0, "CartesianArc X0"), _pose_arg(robot, X1, "CartesianArc X1")
        via = check_vector(via, 3, "CartesianArc via")
        p0, p1 = X0[:3, 3], X1[:3, 3]
        a, b = via - p0, p1 - p0
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # far points: checked below
            n = np.cross(a, b)
            nn = np.linalg.norm(n)
            scale = max(np.linalg.norm(a), np.linalg.norm(b), 1e-300)
            if nn < 1e-9 * scale**2:
                raise PathError("CartesianArc: start, via and end points are collinear (or coincide); "
                                "use a CartesianLine or move the via point off the line")
            n /= nn
            # circumcentre of (p0, via, p1)
            c = p0 + (np.dot(a, a) * np.cross(b, np.cross(a, b)) + np.dot(b, b) * np.cross(np.cross(a, b), a)) / (
                2 * nn**2)
            r = float(np.linalg.norm(p0 - c))
            u = (p0 - c) / r
            v = np.cross(n, u)
        if not (math.isfinite(nn) and math.isfinite(r) and r > 0.0 and np.isfinite(c).all() and np.isfinite(u).all()
                and np.isfinite(v).all()):
            with np.errstate(over="ignore"):
                na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
            raise PathError(f"CartesianArc: the circle through start, via and end cannot be computed in floating "
                            f"point (|via − start| = {na:.3g} m, |end − start| = {nb:.3g} m); give points within "
                            f"the robot's workspace")

        def ang(pt):
            d = pt - c
            return float(np.arctan2(d @ v, d @ u)) % (2 * np.pi)

        phi_v, phi_1 = ang(via), ang(p1)
        if not 0 < phi_v < phi_1:
            raise PathError("CartesianArc: could not order start, via and end on the circle (numerical degeneracy)")
        po = _pos_only(robot, method)
        self._setup(robot, ArcCurve(c, u, v, r, phi_1, start=p0), _orientation(X0, X1, po), q_start, options)

    @classmethod
    def from_centre(cls, robot, X0, centre, normal, angle, q_start, *, R_end=None, **options):
        """Arc from X0's position about the axis (centre (3,) [m], normal (3,)) by ``angle`` [rad] (right hand).

        Orientation slerps from X0's rotation to R_end (3, 3) (default: X0's rotation, constant).
        """
        options = _options("CartesianArc.from_centre", options)
        method = options["method"]
        X0 = _pose_arg(robot, X0, "CartesianArc X0")
        c = check_vector(centre, 3, "CartesianArc centre")
        n = check_vector(normal, 3, "CartesianArc normal")
        if np.linalg.norm(n) < 1e-12:
            raise PathError("CartesianArc: normal must be a non-zero vector")
        n = n / np.linalg.norm(n)
        angle = check_scalar(angle, "CartesianArc angle")
        if not (np.isfinite(angle) and abs(angle) > 1e-12 and abs(angle) <= 2 * np.pi):
            raise PathError(f"CartesianArc: angle must be finite, non-zero and at most 2π in size, got {angle}")
        d = X0[:3, 3] - c
        d_perp = d - (d @ n) * n
        r = float(np.linalg.norm(d_perp))
        if r < 1e-9:
            raise PathError("CartesianArc: the start point lies on the arc's axis (radius 0); move the centre")
        u = d_perp / r
        v = np.cross(n, u)
        obj = object.__new__(cls)
        X1 = X0.copy()
        if R_end is not None:
            R = real_array(R_end, "CartesianArc R_end must be a (3, 3) rotation matrix of real numbers")
            if R.shape != (3, 3):
                raise PathError(f"CartesianArc R_end must be a (3, 3) rotation matrix, got shape {R.shape}")
            T = np.eye(4)
            T[:3, :3] = R
            X1[:3, :3] = _check_pose(T, "CartesianArc R_end")[:3, :3]
        po = _pos_only(robot, method)
        centre_pt = c + (d @ n) * n
        arc = ArcCurve(centre_pt, u, v, r, float(angle), start=X0[:3, 3])
        obj._setup(robot, arc, _orientation(X0, X1, po), q_start, options)
        return obj


class CartesianBezier(CartesianSegment):
    """TCP on the Bézier curve with control polygon [p(X0), *inner_pts, p(X1)] [m] (quadratic: 1 inner
    point, cubic: 2), parameterized by arc length; orientation by slerp X0 → X1."""

    def __init__(self, robot, X0, X1, inner_pts, q_start, **options):
        options = _options(type(self).__name__, options)
        method = options["method"]
        X0, X1 = _pose_arg(robot, X0, "CartesianBezier X0"), _pose_arg(robot, X1, "CartesianBezier X1")
        inner = real_array(inner_pts, "CartesianBezier: inner_pts must be a (1, 3) or (2, 3) array of real numbers")
        if inner.ndim != 2 or inner.shape[1] != 3 or inner.shape[0] not in (1, 2):
            raise PathError(f"CartesianBezier: inner_pts must have shape (1, 3) or (2, 3), got {inner.shape}")
        if not np.all(np.isfinite(inner)):
            raise PathError("CartesianBezier: inner_pts has non-finite entries (NaN/inf)")
        ctrl = np.vstack([X0[:3, 3], inner, X1[:3, 3]])
        po = _pos_only(robot, method)
        curve = BezierCurve(ctrl)
        curve.check_bend("CartesianBezier: the curve",
                         "round the bend off (move the inner control points apart) or split the curve there")
        self._setup(robot, curve, _orientation(X0, X1, po), q_start, options)

    @property
    def ctrl_pts(self) -> np.ndarray:
        return self._pos.ctrl.copy()


class CartesianTransition(CartesianSegment):
    """Blend curve between two Cartesian segments, built by :func:`pitom.path.blend` (arc or Bézier
    position, :class:`~pitom.path.curves.Superposed` orientation)."""

    def __init__(self, robot, pos, orient, q_start, **options):
        self._setup(robot, pos, orient, q_start, _options("CartesianTransition", options), name="CartesianTransition")

    def sub(self, s0, s1):
        raise PathError("a blend transition cannot be cut; blend the original segments instead")

    def sub_ends(self, s0, s1):
        return self.sub(s0, s1), None

    def _part(self, s0, s1):
        return self.sub(s0, s1)  # (raises, as sub: _sub_floats too)
