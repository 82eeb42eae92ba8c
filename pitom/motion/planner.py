"""Planning a program of moves continuously (thesis Sections 5.3 and 5.5); see docs/motion.md.

Geometry (independent of speeds). Move k runs from the previous target to its own: a JointLine
(MoveJ), a CartesianLine (MoveL) or a CartesianArc (MoveC). At a target with zone ρ > 0 followed by
another motion the corner is replaced by a transition (:func:`pitom.path.blend_transition`): the
Cartesian segments are cut where the TCP is ρ from the corner; a joint segment is cut at the
fraction ρ/c of its parameter from the corner, c its TCP chord (the joint-space rule, exact where the
TCP moves uniformly). Transitions are tangent at both ends (5.30): a circular arc for L–L, a TCP
Bézier for other Cartesian pairs, a joint-space Bézier for J–L, L–J and J–J. ρ larger than half of
either segment's chord is shrunk to that half ("zone_shrunk"); ρ larger than both whole chords is a
MotionError (a programming mistake, e.g. mm for m) in look-ahead, online (the move with the zone already running
when the next arrives) a fine point ("fine_point_fallback").

Speeds. Every piece gets a TVP from :func:`pitom.planning.plan_segment`. Consecutive pieces hand
over with (5.32): ṡ_{j+1}(0) = h_j ṡ_j(1), h_j = ‖f'_j(1)‖/‖f'_{j+1}(0)‖, so q̇ is continuous.
The junction speeds start at the largest value both sides admit (their KLC ends and speed caps) and
are lowered wherever a plan lowers a boundary (free boundary) until every plan meets its
neighbours' (fixed boundary): to the plan's value, backed off only where it crawls (λ ≈ 1 of (5.25)
again); the first sweep plans the transitions first. A junction lowered below
``_JUNCTION_FLOOR`` of its first request, or one that does not settle in ``_MAX_ROUNDS`` rounds, is a
stop ("fine_point_fallback"). With every move known (look-ahead) each settled junction is then raised
towards its first request by bisection where both neighbours still meet it exactly.

Programmed speeds. MoveJ: qd_max scaled by its fraction (the planner sees a view of the robot with
those limits; lowering a limit never exceeds one). A TCP speed v (MoveL, MoveC, and transitions
touching them) is the planner's ``sd_max`` = v/max‖p'(s)‖ (for Cartesian pieces ‖p'‖ is the constant
translation length): one plan, ṡ ≤ sd_max guaranteed by the planner.

Online (arrivals). When move m arrives at t while the robot is on or before the last known
segment P (planned to rest at its target L), three plans run (Section 5.5): the new segment from
its blend exit to rest, the transition with the (5.32) boundaries, and P (from the robot's present
(s, ṡ) when it is active, else from its fixed start speed) to the handover speed at the blend entry;
the robot switches to the transition at the entry. Fallbacks, in this order: (1) the requested zone
(after the half-chord rule); (2) the zone halved, up to 3 times, when the robot is already past the
entry or P cannot keep its present speed ("zone_shrunk"), while another zone's plans fit the arrival's
budget (``_REPLAN_BUDGET``); (3) a fine point at L: P is kept as
planned, the new move starts from rest at L ("fine_point_fallback"). A move arriving after the
robot stopped at L starts from rest at the arrival (reported as a fine point fallback when L had a
zone). No arrival drops a move; q and q̇ never jump. (Only the Executor's own stop before a path
that failed its dense check, :meth:`MotionPlanner.stop_before`, leaves moves unreached, named in its
``stop`` event.)
"""

from __future__ import annotations

import copyreg
import math
import time

import numpy as np

from ..errors import MotionError, PathError, PitomError, PlanningError, ZeroLengthPathError, shown
from ..path import CartesianArc, CartesianLine, CartesianSegment, JointLine, blend_transition, speed_handover
from ..path.curves import LineCurve
from ..path.blend import blend_transition_from, speed_handover_at, speed_handover_floats  # noqa: F401 (…_at: tests)
from ..path.cartesian import CartesianTransition, _still_end, lazy_options
from ..planning.tvp import TVPPlanner, _default_planner
from ..robot.ik import ik, solver_for
from .moves import MOVES, MoveC, MoveJ, MoveL, Wait, _label, _real, orientation_ignored
from .trajectory import MotionEvent, MotionSegment, Trajectory, _event

_MAX_ROUNDS = 24  # junction-speed rounds before unsettled junctions are set to 0
_START_TRIES = 8  # end speeds tried for a replan that must keep the present speed (accelerating to the entry)
_BRAKE_CRAWL_TRIES = 1  # … braking to the entry, where the plan lowered the start by a crawl only (< _START_CRAWL;
# a real lowering there gives up at once)
_START_CRAWL = 1e-3  # (the one braking replan rescued by a lower entry speed on benchmark 1 had crawled by 3e-5)
_REPLAN_BUDGET = 9  # plans an online arrival may spend on blend attempts before the fine point (≈ 1.3 ms at
# 0.139 ms a plan: inside a 2 ms cycle); a zone is tried again only if its 3 plans fit. (12 gave the same
# outcomes on benchmark 1 and the 200 CI programs, the worst fallback at 13 plans instead of 9.)
#: (boundary-speed factor, KLC knots) tried in turn for a request the planner refuses (PlanningError)
_RETRIES = ((1.0, 5), (1.0, 9), (0.9, 9), (0.7, 9), (0.5, 9), (0.3, 9), (0.1, 9), (0.0, 9))
_JUNCTION_FLOOR = 1e-2  # a junction lowered below this fraction of its first request becomes a fine point
_RAISE_STEPS = 5  # bisection steps of the look-ahead's junction raise (the gap to the first request / 32)
_BACKOFF = 2e-3  # a junction crawling again goes 2e-3 below the plan's value, then 8e-3, 3.2e-2, … (≤ _BACKOFF_MAX)
_BACKOFF_MAX = 0.5  # the largest back-off of a crawl (never to 0: the floor and _MAX_ROUNDS end a chain that does not settle)
_ASYM = 2.0  # a piece whose boundary requests differ by more than this factor brakes or accelerates (solve_chain)
_CRAWL = 5e-2  # a lowering by less than this fraction of the junction's speed is a crawl (λ ≈ 1 of (5.25), again)
_EMPTY_JOINT = 1e-9  # [rad] a MoveJ whose target is this close to the previous one on every joint is empty
# (below it the planner cannot bound s̈, (5.8)); MoveL/MoveC: the path stage's floor, sigma < 1e-9
_MAX_FRACTIONS = 32  # MoveJ speed fractions < 1 whose planners a MotionPlanner keeps (_planner: the oldest goes first;
# ≈ 11 KB each, a rebuild ≈ 0.1 ms, the same plans: review 17)
_SD_FLOOR = 1e-6  # [1/s] the slowest path speed a piece may be programmed to (a MotionError below it)
_REL = 1e-12  # relative tolerance of "the plan met the requested boundary speed"
_CAP_MARGIN = 1e-10  # Cartesian pieces: ‖p'‖ = L exactly, so only a rounding margin
_FIXED_TOL = 1e-10  # the present speed kept by a replan to this relative error (|Δq̇| ≤ 1e-10·|q̇|)
_JOINT_CAP_MARGIN = 1e-3  # joint pieces under a TCP speed: max‖p'‖ from 33 samples + a parabola
_CHECK_POINTS = 201  # construction check of a move's Cartesian segment (the path default)


#: the planner call of every piece: ``plan_segment``'s plan for inputs the motion stage built (TVPPlanner._plan_valid:
#: the same plan, without plan_segment's checks of user input and its option lookup; the planner per speed fraction
#: and knot count is plan_segment's own, MotionPlanner._planner). A module name, so tests can wrap it.
_plan_piece = TVPPlanner._plan_valid


class _LimitsView:
    """What plan_segment reads of a robot (model, drive, dof, name, limits), with limits replaced.

    One view per robot (so the planner's per-robot caches are built once); ``limits`` is set before
    every call. Single-threaded, like the Robot itself."""

    def __init__(self, robot):
        self._robot = robot
        self.model, self.drive, self.dof, self.name = robot.model, robot.drive, robot.dof, robot.name
        self.limits = robot.limits

    def __getattr__(self, key):  # anything else the planner may read: the robot's
        if key == "_robot":  # (not set yet: an instance being unpickled or copied looks its hooks up first)
            raise AttributeError(key)
        return getattr(self._robot, key)


def _reduce_error(exc):
    """``__reduce__`` of an exception whose ``__init__`` takes more than its message (pickle, copy.copy, copy.deepcopy):
    BaseException's calls ``cls(*args)`` with ``args = (message,)``, a TypeError for such an ``__init__``; here the
    object is rebuilt with ``cls.__new__`` and its attributes and ``args`` set back (BaseException.__setstate__)."""
    return copyreg.__newobj__, (type(exc),), {**exc.__dict__, "args": exc.args}


class PieceRefused(MotionError):
    """The planner refused a piece of the program (a MotionError naming its move; ``__cause__`` is the planner's
    PitomError). ``move_index`` is the index of the move the piece belongs to (for a transition: the move whose
    corner it rounds), ``kind`` the piece's kind as in :class:`MotionSegment` (``"joint"``, ``"line"``, ``"arc"``,
    ``"blend"``). A refused transition is a fallback (fine point), never raised to the user."""

    def __init__(self, piece, message):
        super().__init__(message)
        self.move_index, self.kind = piece.move_index, piece.kind

    __reduce__ = _reduce_error  # (review 15: picklable and copyable, tests/motion/test_review15_errors_events.py)


class _BudgetSpent(MotionError):
    """An online arrival's blend attempts reached the replan budget (``_REPLAN_BUDGET`` plans)."""


class _ZoneTooLarge(MotionError):
    """A zone larger than both segments at its target (MotionError in look-ahead; online a fine point)."""


class CheckFailed(MotionError):
    """A lazily checked path failed its dense check (the MotionError naming the move); ``path`` is the
    path, ``move_index`` the move it was built for (for a transition: the move whose corner it rounds)."""

    def __init__(self, path, move_index, message):
        super().__init__(message)
        self.path, self.move_index = path, move_index

    __reduce__ = _reduce_error


class _ScaledLimits:
    """The robot's limits with qd_max replaced (already validated: a scaled copy of valid limits)."""

    __slots__ = ("q_min", "q_max", "qd_max", "tau_max")

    def __init__(self, limits, qd_max):
        self.q_min, self.q_max, self.tau_max = limits.q_min, limits.q_max, limits.tau_max
        self.qd_max = qd_max


class _Piece:
    """A piece of the program being planned (mutable while planning; frozen into a MotionSegment)."""

    __slots__ = ("kind", "raw", "s0", "s1", "path", "move_index", "fraction", "tcp_speed", "sd_cap",
                 "klc0", "klc1", "plan", "t_start", "t_end", "q_hold", "duration", "_ends",
                 "fixed_sd0", "floats")

    def __init__(self, kind, path, move_index, *, raw=None, s0=0.0, s1=1.0, fraction=1.0, tcp_speed=None):
        self.kind, self.path, self.move_index = kind, path, move_index
        self.raw, self.s0, self.s1 = raw, s0, s1
        self.fraction, self.tcp_speed = fraction, tcp_speed
        self.plan, self.t_start, self.t_end = None, 0.0, 0.0
        self.q_hold, self.duration, self.sd_cap = None, 0.0, math.inf
        self.fixed_sd0 = None
        self._ends = None

    # the ends q(0), f'(0), q(1), f'(1) (dof,) as _prepare got them; a part of a Cartesian segment keeps their floats
    # only (``floats``, what the planner reads): these arrays are built from them when asked (tests, benchmarks)
    def _end(self, i):
        return self._ends[i] if self._ends is not None else np.array(self.floats[i])

    q0 = property(lambda self: self._end(0))
    dq0 = property(lambda self: self._end(1))
    q1 = property(lambda self: self._end(2))
    dq1 = property(lambda self: self._end(3))


class _LabelOf:
    """A move's label, ``_label(index, name)``, formatted when a message is (f"{label}: …", str(label)): resolve's
    messages name the move, and most moves need none."""

    __slots__ = ("index", "name")

    def __init__(self, index, name):
        self.index, self.name = index, name

    def __str__(self):
        return _label(self.index, self.name)

    def __format__(self, spec):
        return format(_label(self.index, self.name), spec)


class _Move:
    """A resolved move: its raw segment (None for a wait or an empty move) and its data."""

    def __init__(self, index, move, q_from, q_to, raw):
        self.index, self.move, self.q_from, self.q_to, self.raw = index, move, q_from, q_to, raw
        self.zone_used = 0.0
        self.offset = None  # an empty move: how far the programmed target is from where the robot stays
        self.orientation = None  # a position-only robot's pose target: its orientation_ignored detail (moves.py)
        # the pieces' speed fraction (MoveJ) and TCP speed (MoveL, MoveC), read for every piece: once (moves are frozen)
        self.fraction = move.speed if isinstance(move, MoveJ) else 1.0
        self.tcp_speed = move.speed if isinstance(move, (MoveL, MoveC)) else None
        self.kind = move.kind  # (a class attribute of the move's class)

    @property
    def label(self):
        return _label(self.index, self.move.name)


def _empty(index, move, q_from, q_to, X_from, X_to) -> _Move:
    """An empty move: the robot stays at ``q_from``; the programmed target's offset is kept for its event."""
    m = _Move(index, move, q_from, q_from, None)
    m.offset = {"joint_offset_rad": float(np.abs(q_to - q_from).max()),
                "tcp_offset_m": float(np.linalg.norm(X_to[:3, 3] - X_from[:3, 3]))}
    return m


def _empty_detail(m: _Move) -> dict:
    """The event detail of an empty move (its target within the floor of the previous one)."""
    detail = {"reason": "the target equals the previous one to within the floor (MoveJ: 1e-9 rad on every joint; "
                        "MoveL/MoveC: the path stage's 1e-9), so the robot stays at the previous target"}
    if m.offset is not None:
        detail.update(m.offset)
    return detail


class MotionPlanner:
    """The planning state shared by :func:`plan_motion` and :class:`Executor` (internal)."""

    def __init__(self, robot, q_start, *, torque_scale=1.0):
        if not hasattr(robot, "dof") or not hasattr(robot, "limits"):
            raise MotionError(f"plan_motion: robot must be a pitom Robot, got {type(robot).__name__}")
        try:
            q0 = np.array(q_start, dtype=float)
        except (TypeError, ValueError):
            raise MotionError(f"plan_motion: q_start must be a joint vector of shape ({robot.dof},)") from None
        if q0.shape != (robot.dof,) or not np.all(np.isfinite(q0)):
            raise MotionError(f"plan_motion: q_start must be a finite joint vector of shape ({robot.dof},), "
                              f"got {q0.shape}")
        lo, hi = robot.limits.q_min, robot.limits.q_max
        if np.any(q0 < lo - 1e-12) or np.any(q0 > hi + 1e-12):
            j = int(np.flatnonzero((q0 < lo - 1e-12) | (q0 > hi + 1e-12))[0])
            raise MotionError(f"plan_motion: q_start joint {j + 1} = {q0[j]:.6g} rad is outside its range")
        if not (_real(torque_scale) and 0.0 < float(torque_scale) <= 1.0):
            raise MotionError(f"plan_motion: torque_scale must be in (0, 1], got {shown(torque_scale)}")
        self.robot, self.q_start, self.torque_scale = robot, q0, float(torque_scale)
        self._view = _LimitsView(robot)
        self._scaled: dict = {}  # MoveJ fraction -> its _ScaledLimits, one object per fraction (plan_segment reuses
        # its planner while the limits objects are the same: a new object every plan rebuilt the planner)
        self._planners: dict = {}  # (fraction < 1 or 1.0, KLC knots) -> plan_segment's planner for them (_plan)
        self._qd_lists: dict = {}  # fraction -> [fraction × qd_max_i] as floats (_prepare)
        self._position_only_ = None  # the IK solver's kind, asked for at the first pose (_position_only)
        self.moves: list[_Move] = []  # moves[i] is move move0 + i (prune drops the oldest; indices are not renumbered)
        self.move0 = 0
        self.pieces: list[_Piece] = []
        self.events: list[MotionEvent] = []
        self.dropped = {"pieces": 0, "moves": 0, "events": 0, "event_kinds": {}}  # what prune dropped
        self.t_kept = 0.0  # the earliest time the kept pieces describe (0 until prune drops a piece)
        self._ev_len, self._ev_min = 0, math.inf  # len(events) at the last prune and the earliest time among them
        self.prune_next = -math.inf  # prune(t) drops nothing for t < prune_next while pieces, events, pending stay
        self.last_arrival = 0.0
        self.plans_made = 0
        self._plan_limit = None  # plans_made at which an online arrival's blend attempts stop (_arrive_blend)
        self.dt_count = 0
        self.pending = []  # (path, move index): Cartesian paths built with lazy_check, not yet checked densely
        self.resume_q = None  # after a stop before a failed path: where the next move starts (no blend into it)
        self._line_ctx = None  # the path stage's context of the robot for the MoveL lines (CartesianLine._lazy)

    # ------------------------------------------------------------------ geometry
    def _position_only(self, label) -> bool:
        """Whether the robot's IK solves the position only (a planar 2R arm); asked at the first pose target, so
        joint moves plan on any robot (user trial 3, F10: a 1-axis robot and the 9-joint Panda refused every program,
        MoveJ only too, at plan_motion's start); a robot with no IK solver is a MotionError naming the move."""
        if self._position_only_ is None:
            try:
                self._position_only_ = len(solver_for(self.robot).task_rows) < 6
            except PitomError as exc:
                raise MotionError(f"{label}: a pose target needs the robot's inverse kinematics: {exc}") from None
        return self._position_only_

    def _pose(self, target, label, what="target"):
        """A (4, 4) pose from a pose target (a (3,) point for position-only robots)."""
        if target.shape == (4, 4):
            return np.array(target)
        if target.shape == (3,) and self._position_only(label):
            X = np.eye(4)
            X[:3, 3] = target
            return X
        raise MotionError(f"{label}: {what} must be a joint vector ({self.robot.dof},) or a (4, 4) pose, "
                          f"got shape {target.shape}")

    def resolve(self, move) -> _Move:
        """The raw segment of the next move (from the previous target); MotionError naming the move."""
        if not isinstance(move, MOVES):
            raise MotionError(f"move {self.n_moves}: expected MoveJ, MoveL, MoveC or Wait, got {type(move).__name__}")
        index = self.n_moves
        label = _LabelOf(index, move.name)  # (formatted only where a message names the move)
        q_from = self.resume_q if self.resume_q is not None else (self.moves[-1].q_to if self.moves else self.q_start)
        robot = self.robot
        if isinstance(move, Wait):
            return _Move(index, move, q_from, q_from, None)
        target = move.target
        joint_target = target.shape == (self._view.dof,)  # (robot.dof, read once: a Pinocchio attribute behind it)
        if joint_target:
            q_to = np.array(target)
            X_to = robot.fk(q_to)
            self._check_target_range(q_to, label)
        elif type(move) is MoveL and target.shape == (4, 4):  # (a checked read-only float pose: both line routes
            # copy it, CartesianLine._lazy and _lazy_after; _pose's copy only where the target is handed on below)
            X_to, q_to = target, None
        else:
            X_to = self._pose(target, label)
            # MoveL/MoveC: the target's IK is the Cartesian path's own end (its construction solves the IK on
            # the kept branch at its checked knots, s = 1 among them); the nearest-branch IK of the target is
            # solved only to name the reason when the path cannot be built (0.4 plans less per arrival)
            q_to = self._target_ik(X_to, q_from, label) if isinstance(move, MoveJ) else None
        prev = self.moves[-1] if self.moves and self.resume_q is None else None
        after = end = None  # a previous line whose end pose the next MoveL line takes as floats (_lazy_after)
        if (prev is not None and (type(prev.raw) in _CART or isinstance(prev.raw, CartesianSegment))
                and isinstance(prev.move, (MoveL, MoveC))
                and prev.move.target.shape == (4, 4)):
            # from the previous path's own end pose (its pose law at s = 1: the pose its q_end solves, checked by
            # fk to 1e-9) — fk(q_from) would only give the same pose again, to rounding. Not the previous target
            # itself: a target rotation is accepted up to |RᵀR − I| = 1e-9, the path ends at its orthonormal
            # geodesic end Exp(r) R0, and the IK of the unprojected target jumps q by up to ~1e-8 rad at the
            # fine point near a wrist singularity (review11)
            end = _still_end(prev.raw) if type(move) is MoveL and self._line_ctx is not None else None
            if end is not None:
                after, X_from = prev.raw, None  # (its pose only where an empty move reports its offset, below)
            else:
                X_from = prev.raw._poses(_S_END)[0]
        else:
            X_from = robot.fk(q_from)
        try:
            if isinstance(move, MoveJ):
                if np.abs(q_to - q_from).max() < _EMPTY_JOINT:
                    return _empty(index, move, q_from, q_to, X_from, X_to)
                raw = JointLine(q_from, q_to, robot=robot)
            elif isinstance(move, MoveL):
                # CartesianLine(robot, X_from, X_to, q_from, check_points=_CHECK_POINTS, lazy_check=True): X_from and
                # q_from are the planner's own (not checked again), the target is checked as the constructor does
                # (the robot's context once: the first line's, after its robot test passed)
                opts = lazy_options("CartesianLine", _CHECK_POINTS)
                if after is not None:  # (the same segment from the previous line's end pose as floats; its check
                    # call also memoizes the cut s = zone / length the corner's blend takes where the zone is not
                    # shrunk: prev's zone, the corner _arrive blends)
                    raw = CartesianLine._lazy_after(robot, end, X_to, q_from, opts, self._line_ctx, zone=prev.move.zone)
                else:
                    raw = CartesianLine._lazy(robot, X_from, X_to, q_from, opts, self._line_ctx)
                self._line_ctx = raw._ctx
            else:
                raw = CartesianArc(robot, X_from, move.via, X_to, q_from, check_points=_CHECK_POINTS, lazy_check=True)
        except ZeroLengthPathError:  # below the Cartesian floor (sigma < 1e-9): an empty move
            if X_from is None:
                X_from = after._poses(_S_END)[0]
            if q_to is None:
                q_to = self._target_ik(np.array(X_to), q_from, label)
            return _empty(index, move, q_from, q_to, X_from, X_to)
        except PitomError as exc:
            if q_to is None:  # the target itself first: unreachable, or outside the joint range
                self._target_ik(np.array(X_to), q_from, label)
            raise MotionError(f"{label}: the path to the target cannot be followed: {exc}") from exc
        q_end = raw.q_end
        if q_to is None:
            self._check_target_range(q_end, label)
        if joint_target and np.abs(q_end - q_to).max() > 1e-6:
            raise MotionError(f"{label}: the Cartesian path ends on another IK branch than the joint target "
                              f"(|Δq| = {np.abs(q_end - q_to).max():.3g} rad); give the target as a pose or use MoveJ")
        if (type(raw) in _CART or isinstance(raw, CartesianSegment)) and not raw.dense_checked:
            self.pending.append((raw, index))
        m = _Move(index, move, q_from, q_end, raw)
        if target.shape == (4, 4) and self._position_only(label):  # (the rotation its IK does not solve: reported)
            m.orientation = orientation_ignored(robot, target, q_end, label)
        return m

    def _target_ik(self, X_to, q_from, label):
        """The target's joint vector: the IK branch nearest q_from, within the joint range (MotionError)."""
        try:
            q_to = ik(self.robot, X_to, q_from)
        except PitomError as exc:
            raise MotionError(f"{label}: the target is unreachable: {exc}") from exc
        self._check_target_range(q_to, label)
        return q_to

    def _check_target_range(self, q_to, label):
        lim = self.robot.limits
        lo, hi = lim.q_min, lim.q_max
        bounds = getattr(self, "_bounds", None)  # (q_min, q_max, [(q_min_i − 1e-12, q_max_i + 1e-12)] as floats)
        if bounds is None or bounds[0] is not lo or bounds[1] is not hi:  # (the limits' arrays as floats, once: the
            # bounds a − 1e-12, b + 1e-12 as the float expressions give them, computed once)
            bounds = self._bounds = (lo, hi, [(a - 1e-12, b + 1e-12) for a, b in zip(lo.tolist(), hi.tolist())])
        for q, (a, b) in zip(q_to.tolist(), bounds[2]):  # (in floats: the numpy form below costs ~10× more on 6
            if not a <= q <= b:  # joints; the same comparisons)
                break
        else:
            return
        out = np.flatnonzero((q_to < lo - 1e-12) | (q_to > hi + 1e-12))
        if out.size:
            j = int(out[0])
            raise MotionError(f"{label}: the target has joint {j + 1} = {q_to[j]:.6g} rad outside its range "
                              f"[{lo[j]:.6g}, {hi[j]:.6g}]")

    def _chord(self, seg):
        """TCP distance between the end points of a segment [m] (a Cartesian segment's from its pose law)."""
        cart = type(seg) in _CART or isinstance(seg, CartesianSegment)
        if cart and type(seg._pos) is LineCurve:  # |p(1) − p(0)| = |d|
            return seg._pos.length
        if isinstance(seg, CartesianSegment) and hasattr(seg._pos, "eval1"):
            return float(np.linalg.norm(seg._pos.eval1(1.0)[0] - seg._pos.eval1(0.0)[0]))
        p = self.robot.fk(np.array([seg.q_start, seg.q_end]))[:, :3, 3]
        return float(np.linalg.norm(p[1] - p[0]))

    def _blend(self, ma: _Move, mb: _Move, zone, s_now=None):
        """(transition, report) for the corner at ma's target with radius ``zone``; _ZoneTooLarge (a MotionError:
        look-ahead raises it, an arrival while moving stops at the corner instead) for a zone larger than both
        segments; PathError (→ fine point) when no blend is possible. ``s_now``: the present s
        on ma's segment, where the caller's part of it starts (evaluated with the cut: blend_transition_from)."""
        ca, cb = self._chord(ma.raw), self._chord(mb.raw)
        if zone > ca and zone > cb:
            raise _ZoneTooLarge(f"{ma.label}: zone {zone:g} m is larger than both segments at its target "
                                f"(chords {ca:.6g} m and {cb:.6g} m); zones are radii in metres")
        if s_now is not None:
            return blend_transition_from(ma.raw, mb.raw, zone, s_now, robot=self.robot, joint_cut="fraction")
        return blend_transition(ma.raw, mb.raw, zone, robot=self.robot, joint_cut="fraction")

    # ------------------------------------------------------------------ pieces
    def _new_piece(self, m: _Move, s0, s1):
        raw, ends = m.raw, None
        if s0 == 0.0 and s1 == 1.0:
            path = raw
        elif type(raw) in _CART or isinstance(raw, CartesianSegment):
            # a part f_p(σ) = f(s0 + σ(s1 − s0)): its ends are the whole's at s0 and s1 with f_p' = (s1 − s0) f'
            # (chain rule), which ``sub`` evaluates anyway — not the part's own law again (two compiled calls); equal
            # to it to rounding (tests/motion)
            path, floats = raw._sub_floats(s0, s1)  # (sub_ends' four arrays as floats: the lists _prepare keeps)
            p = _Piece(m.kind, path, m.index, raw=raw, s0=s0, s1=s1, fraction=m.fraction, tcp_speed=m.tcp_speed)
            self._prepare(p, floats=floats)
            return p
        else:
            path = raw.sub(s0, s1)
        p = _Piece(m.kind, path, m.index, raw=raw, s0=s0, s1=s1, fraction=m.fraction, tcp_speed=m.tcp_speed)
        self._prepare(p, ends)
        return p

    def _transition_piece(self, trans, ma: _Move, mb: _Move):
        cart = type(trans) in _CART or isinstance(trans, CartesianSegment)
        if cart and not trans.dense_checked:
            self.pending.append((trans, ma.index))
        va, vb = ma.tcp_speed, mb.tcp_speed  # (the smaller of those given: min([va, vb]) when both are)
        p = _Piece("blend", trans, ma.index, fraction=min(ma.fraction, mb.fraction),
                   tcp_speed=vb if va is None else (va if vb is None else min(va, vb)))
        ends = None
        if cart:  # evaluate(0.0), evaluate(1.0) without their copies (the memo's arrays, which the blend's
            # construction check filled; _prepare only reads them)
            (q0, dq0, _), (q1, dq1, _) = trans._eval_shared(0.0), trans._eval_shared(1.0)
            ends = (q0, dq0, q1, dq1)
        self._prepare(p, ends)
        return p

    def _prepare(self, p: _Piece, ends=None, floats=None):
        """The piece's end tangents (``ends``: (q0, f'(0), q1, f'(1)) already known; ``floats``: the same as lists of
        floats), the KLC at its ends (with its fraction) and its ṡ cap."""
        path = p.path
        if floats is None:
            if ends is None:
                q0, dq0, _ = path.evaluate(0.0)
                q1, dq1, _ = path.evaluate(1.0)
                ends = (q0, dq0, q1, dq1)
            p._ends = ends
            # the ends as floats, once: the KLC (5.7) here and the junctions' (5.32) (speed_handover_floats) read them
            floats = (ends[0].tolist(), ends[1].tolist(), ends[2].tolist(), ends[3].tolist())
        p.floats = ends_l = floats
        qd = self._qd_lists.get(p.fraction)
        if qd is None:
            qd = self._qd_lists[p.fraction] = [p.fraction * v for v in self.robot.limits.qd_max.tolist()]
        p.klc0, p.klc1 = k0, k1 = _klc(ends_l[1], qd), _klc(ends_l[3], qd)
        cap, v = math.inf, p.tcp_speed
        if v is not None:
            if type(path) in _CART or isinstance(path, CartesianSegment):
                L = path.translation_length
                if L > 1e-12:
                    cap = v / L * (1.0 - _CAP_MARGIN)
            else:
                L = self._max_tcp_rate(path)
                if L > 1e-12:
                    cap = v / L * (1.0 - _JOINT_CAP_MARGIN)
        p.sd_cap = cap
        best = k1 if k1 > k0 else k0  # min(cap, max(k0, k1)): max(a, b) is a unless b is larger, min(a, b) a unless
        best = best if best < cap else cap  # b is smaller (NaN included)
        if best < _SD_FLOOR:  # the planner's resolution in s: its ramps would be shorter than ~1e-14
            what = (f"TCP speed {p.tcp_speed:.3g} m/s" if p.tcp_speed is not None and p.sd_cap <= max(p.klc0, p.klc1)
                    else f"speed fraction {p.fraction:.3g}")
            raise MotionError(f"{_label(p.move_index, self._name(p.move_index))}: the {what} gives a path speed of at "
                              f"most {best:.3g} 1/s on its {p.kind} piece, below the floor {_SD_FLOOR:g} 1/s (the "
                              f"piece would take more than 1e6 s); program at least {_SD_FLOOR / best:.3g} times "
                              "that speed")

    def _max_tcp_rate(self, path):
        """max over s of ‖p'(s)‖ = ‖J_v(f(s)) f'(s)‖ [m] for a joint-space piece: 33 samples and the
        vertex of the parabola through the largest one and its neighbours (the cap then keeps a
        margin of ``_JOINT_CAP_MARGIN`` for the interpolation error)."""
        grid = np.linspace(0.0, 1.0, 33)
        q, dq, _ = path.evaluate(grid)
        J = self.robot.jacobian(q)[:, :3, :]
        r = np.linalg.norm(np.einsum("nij,nj->ni", J, dq), axis=1)
        k = int(np.argmax(r))
        best = float(r[k])
        if 0 < k < grid.size - 1:
            y0, y1, y2 = r[k - 1], r[k], r[k + 1]
            den = y0 - 2.0 * y1 + y2
            if den < 0.0:
                best = max(best, float(y1 - 0.125 * (y2 - y0) ** 2 / den))
        return best

    # ------------------------------------------------------------------ one plan with the speed cap
    def _plan(self, p: _Piece, sd0, sdf):
        """plan_segment on the piece: qd_max scaled by its fraction (MoveJ), ṡ ≤ its cap (``sd_max``,
        the programmed TCP speed), boundary requests above the cap lowered to it. A request the planner
        refuses (PlanningError, e.g. a stop a hair before the end) is retried with 9 KLC knots, then with
        the boundary speeds at 0.9×, 0.5× and 0 (the chain then lowers the junctions) before it is a
        MotionError."""
        cap = p.sd_cap
        if cap < sd0:  # min(sd0, cap), min(sdf, cap): the first unless the second is smaller
            sd0 = cap
        if cap < sdf:
            sdf = cap
        fraction = p.fraction if p.fraction < 1.0 else 1.0
        limit, planners = self._plan_limit, self._planners  # (neither changes inside a plan)
        try:
            for factor, knots in _RETRIES:
                if limit is not None and self.plans_made >= limit:
                    raise _BudgetSpent(f"the online replan budget of {_REPLAN_BUDGET} plans is spent")
                try:
                    self.plans_made += 1  # every request run counts (the replan event, the budget), refused ones too
                    planner = planners.get((fraction, knots))
                    if planner is None:
                        planner = self._planner(fraction, knots)
                    plan = _plan_piece(planner, p.path, sd0 * factor, sdf * factor, sd_max=cap)
                    self.dt_count += int(plan.dynamics_evaluations)  # (a PlanningError inside carries no count)
                    _check_boundaries(plan)
                    break
                except PlanningError:
                    if factor == 0.0 or (sd0 == sdf == 0.0 and knots == 9):
                        raise
        except _BudgetSpent:
            raise
        except PitomError as exc:
            raise PieceRefused(p, f"{_label(p.move_index, self._name(p.move_index))}: the {p.kind} piece cannot be "
                                   f"planned: {exc}") from exc
        return plan

    def _planner(self, fraction, knots):
        """plan_segment's planner (:func:`pitom.planning.tvp._default_planner`) for the robot — with qd_max scaled by
        ``fraction`` < 1 (MoveJ) the robot's view with those limits — and ``knots`` KLC knots, kept for the program
        (a planner reads the limits when it is built only; at most ``_MAX_FRACTIONS`` fractions < 1, the oldest dropped
        first); PlanningError as plan_segment's."""
        if fraction < 1.0:
            lim = self._scaled.get(fraction)
            if lim is None:
                if len(self._scaled) >= _MAX_FRACTIONS:  # bounded (a program of ever new fractions: an operator's
                    # override): the oldest fraction's limits and planners go; a rebuilt planner plans the same floats
                    old = next(iter(self._scaled))
                    del self._scaled[old]
                    for key in [key for key in self._planners if key[0] == old]:
                        del self._planners[key]
                    self._qd_lists.pop(old, None)  # (_prepare's speed limits of that fraction: rebuilt if asked again)
                lim = self._scaled[fraction] = _ScaledLimits(
                    self.robot.limits, fraction * np.asarray(self.robot.limits.qd_max, dtype=float))
            self._view.limits = lim
            try:
                planner = _default_planner(self._view, self.torque_scale, knots)
            finally:
                self._view.limits = self.robot.limits
        else:
            planner = _default_planner(self.robot, self.torque_scale, knots)
        self._planners[(fraction, knots)] = planner
        return planner

    def _name(self, index):
        i = index - self.move0
        return self.moves[i].move.name if 0 <= i < len(self.moves) else None

    # ------------------------------------------------------------------ the junction-speed chain
    def solve_chain(self, pieces, sd_start=0.0, fixed_start=False, t_event=0.0, refine=False):
        """Plan ``pieces`` (continuous junctions) from ṡ = sd_start to rest (see the module docstring).

        Backward sweeps (the thesis' order: the next segment, the transition, then the current one):
        each piece is planned when its requested boundaries changed; a plan that lowers a boundary
        lowers that junction — to the plan's value (the plan then holds for it and only the neighbour
        is replanned), except at a repeated crawl (a lowering by less than ``_CRAWL``: a free-boundary
        tuning (5.25) keeps its switching point at the torque limit and lowers by a factor λ ≈ 1 again
        at every lower request), which is backed off below it, geometrically more at each crawl of the
        junction (at most ``_BACKOFF_MAX``) — which marks the neighbour. In look-ahead (``refine``) a
        piece that brakes or accelerates (ends requested ``_ASYM`` apart) and had both ends scaled
        lowers its larger end only. Returns
        False if ``fixed_start`` and the first piece cannot keep sd_start."""
        n = len(pieces)
        # (5.32): speed_handover_at(a.q1, a.dq1, b.q0, b.dq0) from the floats _prepare kept
        h = [speed_handover_floats(a.floats[2], a.floats[3], b.floats[0], b.floats[1])
             for a, b in zip(pieces[:-1], pieces[1:])]
        v = [max(0.0, min(a.sd_cap, a.klc1, b.sd_cap / x, b.klc0 / x)) for a, b, x in zip(pieces, pieces[1:], h)]
        first = list(v)
        crawls = [0] * (n - 1)  # crawls seen at each junction (lower())
        floored = {}  # junction -> the speed below the floor that made it a fine point
        start_tries = 0
        done = [None] * n  # the boundary requests each piece was last planned with

        def request(j):
            return (sd_start if j == 0 else h[j - 1] * v[j - 1], 0.0 if j == n - 1 else v[j])

        def settled(j):  # planned with (to rounding) the boundary speeds the junctions now ask for (request(j))
            d = done[j]
            if d is None:
                return False
            a0, a1 = d
            b0 = sd_start if j == 0 else h[j - 1] * v[j - 1]
            if not abs(a0 - b0) <= _REL * max(abs(a0), abs(b0)):
                return False
            b1 = 0.0 if j == n - 1 else v[j]  # (the second end only if the first holds)
            return abs(a1 - b1) <= _REL * max(abs(a1), abs(b1))

        def lower(j, value):
            # a real lowering (the neighbour cannot brake or accelerate to the junction speed) is taken as the
            # plan gives it; only a crawl (a free-boundary λ ≈ 1 of (5.25) again) is backed off below it, more at
            # each crawl of the junction. (Backing off every lowering sent a cascade of real lowerings — a short
            # blend between a line that brakes and one that accelerates — to 0 at the 6th: a stop.)
            if value >= v[j] * (1.0 - _CRAWL):
                if crawls[j]:
                    value *= 1.0 - min(_BACKOFF_MAX, _BACKOFF * 4.0 ** (crawls[j] - 1))
                crawls[j] += 1
            if value >= _JUNCTION_FLOOR * first[j]:
                v[j] = value
            else:  # crawling through the corner: a fine point instead (reported below)
                v[j] = 0.0
                floored[j] = value

        last, rel1 = n - 1, 1.0 - _REL
        rev = list(range(last, -1, -1))  # the sweeps' order; sweep 0 takes the transitions first (built once)
        order0 = [j for j in rev if pieces[j].kind == "blend"] + [j for j in rev if pieces[j].kind != "blend"]
        converged = False  # the sweeps ended at a check that found every piece settled (nothing planned since)
        for sweep in range(_MAX_ROUNDS + n):
            if all(settled(j) for j in range(n)):
                converged = True
                break
            if sweep >= _MAX_ROUNDS:  # unsettled: stop at the junctions still moving
                for j in range(n - 1):
                    if v[j] > 0.0 and not (settled(j) and settled(j + 1)):
                        v[j] = 0.0
                        self.events.append(_event("fine_point_fallback", pieces[j].move_index, t_event,
                                                       {"reason": "the junction speed did not settle; stopped there"}))
            # sweep 0: the transitions first: short, they set most junction speeds (each lowering they make would
            # otherwise replan the neighbour already planned)
            for j in (order0 if sweep == 0 else rev):
                req = request(j)
                if settled(j):
                    continue
                plan = self._plan(pieces[j], *req)
                pieces[j].plan, done[j] = plan, req
                while j == 0 and fixed_start and plan.sd0 < sd_start * (1.0 - _FIXED_TOL):
                    # cannot keep the present speed with this end speed: (5.25) scaled both ends; ask for
                    # its scaled end speed, backed off, until it keeps sd_start or gives up. Where the piece
                    # brakes (end ≤ present speed) and the plan lowered the present speed for real (not a
                    # crawl), a lower end speed only asks for more braking over the same distance: give up at
                    # once (the caller shrinks the zone: more distance to brake in).
                    # A crawl (λ ≈ 1 again) while braking gets at most _BRAKE_CRAWL_TRIES lower end speeds (on
                    # benchmark 1 none above rest was kept); an entry speed below _JUNCTION_FLOOR of its first
                    # request would stop the robot at the blend entry: not a blend (the caller shrinks the zone).
                    braking = req[1] <= sd_start
                    if n == 1 or start_tries >= (_BRAKE_CRAWL_TRIES if braking else _START_TRIES) or v[0] == 0.0:
                        return False
                    if braking and plan.sd0 < sd_start * (1.0 - _START_CRAWL):
                        return False
                    start_tries += 1
                    v[0] = min(v[0], plan.sdf) * (1.0 - min(_BACKOFF_MAX, _BACKOFF * 4.0 ** start_tries))
                    if v[0] < _JUNCTION_FLOOR * first[0]:
                        return False
                    req = request(0)
                    plan = self._plan(pieces[0], *req)
                    pieces[0].plan, done[0] = plan, req
                low0 = j > 0 and plan.sd0 < req[0] * rel1
                low1 = j < last and plan.sdf < req[1] * rel1
                keep = None
                if refine and low0 and low1 and min(req) > 0.0 and max(req) > _ASYM * min(req):
                    # (5.25) scaled both ends of a piece that brakes (or accelerates) by a factor: the larger end
                    # is what it cannot meet (too little distance to brake or accelerate); lowering the smaller
                    # end too only asks for more of it and makes the chain spiral down both junctions (two
                    # blends meeting at a slow point, planar2 seed 1168). Lower the larger end only and keep
                    # the smaller one, which the neighbour has met; this piece is planned again with it. Look-ahead
                    # only (``refine``): it costs a plan of the piece each time, which online arrivals do not spend.
                    keep = 1 if req[0] > req[1] else 0
                    low0, low1 = low0 and keep != 0, low1 and keep != 1
                if low0:
                    lower(j - 1, plan.sd0 / h[j - 1])
                if low1:
                    lower(j, plan.sdf)
                # the plan holds for the speeds it achieved: where a junction took them unchanged (its first
                # lowering) it is not replanned for it — only the neighbour is (fixed boundary)
                done[j] = None if keep is not None else (plan.sd0 if low0 else req[0], plan.sdf if low1 else req[1])
        if not (converged or all(settled(j) for j in range(n))):  # the last sweep still moved: stop at every junction
            for j in range(n - 1):
                if v[j] > 0.0:
                    self.events.append(_event("fine_point_fallback", pieces[j].move_index, t_event,
                                                   {"reason": "the junction speeds did not settle; stopped there"}))
                v[j] = 0.0
            for j in range(n):
                req = request(j)
                plan = self._plan(pieces[j], *req)
                if plan.sd0 < req[0] * (1.0 - _FIXED_TOL) or plan.sdf != 0.0:
                    if fixed_start and j == 0:
                        return False
                    raise MotionError(f"{_label(pieces[j].move_index, self._name(pieces[j].move_index))}: the "
                                      f"{pieces[j].kind} piece cannot be planned between stops")
                pieces[j].plan = plan
        elif refine:
            self._raise_junctions(pieces, v, first, h, request)
        for j, value in floored.items():
            if v[j] == 0.0:
                self.events.append(_event("fine_point_fallback", pieces[j].move_index, t_event, {
                    "junction": f"{pieces[j].kind} → {pieces[j + 1].kind}", "requested": first[j], "lowered_to": value,
                    "reason": f"the junction speed fell below {_JUNCTION_FLOOR:g} of its request; stopped there"}))
        for j in range(n - 1):
            if v[j] < first[j] * (1.0 - 1e-6) and not (v[j] == 0.0 and j in floored):
                self.events.append(_event("speed_lowered", pieces[j].move_index, t_event,
                                               {"junction": f"{pieces[j].kind} → {pieces[j + 1].kind}",
                                                "requested": first[j], "used": v[j], "units": "1/s (s of the piece)"}))
        return True

    def _raise_junctions(self, pieces, v, first, h, request):
        """Look-ahead only: raise each settled junction speed (in order) towards its first request by
        bisection (``_RAISE_STEPS`` steps), keeping a value only where both neighbours' plans meet it
        and their other boundary exactly (fixed boundaries: the chain stays consistent). The free-boundary
        tuning (5.25) that settled the junction lowers a boundary it cannot meet by a factor λ, often far
        below the highest speed the piece can take (e.g. a transition asked 21 1/s returns 17, asked
        19.6 keeps 19.6), and the planner's answer is not monotone in the request, so the settled value
        is a floor, not the optimum."""
        for j in range(len(pieces) - 1):
            a, b = pieces[j], pieces[j + 1]
            lo, hi = v[j], first[j]
            if not (lo > 0.0 and hi > lo * (1.0 + 1e-3)):
                continue
            best = None
            for _ in range(_RAISE_STEPS):
                x = math.sqrt(lo * hi)  # geometric: the first requests can be many times the settled value
                v[j] = x
                got = self._meet(a, request(j)), self._meet(b, request(j + 1))
                if got[0] is not None and got[1] is not None:
                    lo, best = x, got
                else:
                    hi = x
            v[j] = lo
            if best is not None:
                a.plan, b.plan = best

    def _meet(self, p, req):
        """The plan of piece p with boundary speeds req, or None where the planner does not keep both."""
        try:
            plan = self._plan(p, *req)
        except MotionError:
            return None
        ok = all(abs(got - want) <= _REL * max(abs(want), 1e-300) for got, want in ((plan.sd0, req[0]), (plan.sdf, req[1])))
        return plan if ok else None

    # ------------------------------------------------------------------ look-ahead (all moves known)
    def plan_all(self, moves):
        resolved = []
        for mv in moves:
            m = self.resolve(mv)
            self.moves.append(m)
            resolved.append(m)
            if m.raw is None and not isinstance(mv, Wait):
                self.events.append(_event("empty_move", m.index, 0.0, _empty_detail(m)))
            if m.orientation is not None:
                self.events.append(_event("orientation_ignored", m.index, 0.0, m.orientation))
        # corners: blend where a zone > 0 joins two motions
        cuts = {}  # index -> (transition piece or None)
        s_entry = [0.0] * len(resolved)
        s_exit = [1.0] * len(resolved)
        trans = {}
        for k in range(len(resolved) - 1):
            ma, mb = resolved[k], resolved[k + 1]
            zone = getattr(ma.move, "zone", 0.0)
            if zone <= 0.0 or ma.raw is None or mb.raw is None:
                continue
            try:
                tr, rep = self._blend(ma, mb, zone)
            except PathError as exc:
                self.events.append(_event("fine_point_fallback", ma.index, 0.0, {"reason": str(exc)}))
                continue
            if rep.reduced:
                self.events.append(_event("zone_shrunk", ma.index, 0.0,
                                               {"requested": zone, "used": rep.radius_used,
                                                "reason": f"larger than half of {rep.limited_by}"}))
            ma.zone_used = rep.radius_used
            s_exit[k], s_entry[k + 1] = rep.s_cut_a, rep.s_cut_b
            trans[k] = tr
        del cuts
        n_pieces, n_events, n_pending = len(self.pieces), len(self.events), len(self.pending)
        while True:
            try:
                self._plan_runs(resolved, s_entry, s_exit, trans)
                return
            except PieceRefused as exc:
                # a transition the planner refuses: that corner becomes a fine point and the runs are planned
                # again (the neighbours then run to the corner); any other refusal is the move's MotionError
                k = next((k for k in trans if resolved[k].index == exc.move_index), None)
                if exc.kind != "blend" or k is None:
                    raise
                del self.pieces[n_pieces:], self.events[n_events:], self.pending[n_pending:]
                self.events.append(_event("fine_point_fallback", resolved[k].index, 0.0, {
                    "reason": f"the planner refused the transition ({exc}); stopped at the target instead"}))
                n_events = len(self.events)
                del trans[k]
                resolved[k].zone_used = 0.0
                s_exit[k], s_entry[k + 1] = 1.0, 0.0

    def _plan_runs(self, resolved, s_entry, s_exit, trans):
        """Plan the look-ahead program: the pieces of every move between its cuts, the transitions, in
        runs between stops (each run one junction chain)."""
        t = 0.0
        run: list[_Piece] = []
        for k, m in enumerate(resolved):
            if m.raw is None:
                if run:
                    t = self._commit_run(run, t)
                    run = []
                if isinstance(m.move, Wait):
                    t = self._append_wait(m, t)
                continue
            if s_exit[k] - s_entry[k] > 1e-9:
                run.append(self._new_piece(m, s_entry[k], s_exit[k]))
            if k in trans:
                run.append(self._transition_piece(trans[k], m, resolved[k + 1]))
            else:
                t = self._commit_run(run, t)
                run = []
        if run:
            self._commit_run(run, t)

    def _commit_run(self, run, t):
        if not run:
            return t
        self.solve_chain(run, 0.0, t_event=t, refine=True)
        for p in run:
            p.t_start, p.t_end = t, t + p.plan.duration
            t = p.t_end
            self.pieces.append(p)
        return t

    def _append_wait(self, m, t):
        p = _Piece("wait", None, m.index)
        p.q_hold = np.array(m.q_to)
        p.t_start, p.t_end = t, t + m.move.duration
        self.pieces.append(p)
        return p.t_end

    # ------------------------------------------------------------------ online arrivals (Section 5.5)
    @property
    def n_moves(self):
        """The number of moves taken so far (the index of the next one), the dropped ones included."""
        return self.move0 + len(self.moves)

    @property
    def end_time(self):
        return self.pieces[-1].t_end if self.pieces else 0.0

    def arrive(self, move, t):
        """Move ``move`` becomes known at time t [s] (≥ the previous arrival)."""
        if not _real(t):
            raise MotionError(f"move {self.n_moves}: the arrival time must be a real number of seconds, got {shown(t)}")
        t = float(t)
        if not math.isfinite(t):
            raise MotionError(f"move {self.n_moves}: arrival time {t!r} s is not finite")
        if t < self.last_arrival:
            first = "; arrivals start at 0 s" if self.last_arrival == 0.0 else ""
            raise MotionError(f"move {self.n_moves}: arrival time {t!r} s is before the previous arrival "
                              f"({self.last_arrival} s); arrivals must be non-decreasing{first}")
        start = time.perf_counter()
        plans0, dt0, n_events, n_pending = self.plans_made, self.dt_count, len(self.events), len(self.pending)
        m = self.resolve(move)
        last, resume = self.last_arrival, self.resume_q
        try:
            self._arrive(m, move, t, start, plans0, dt0)
        except BaseException:
            self.last_arrival, self.resume_q = last, resume
            del self.moves[m.index - self.move0:]
            del self.events[n_events:]
            del self.pending[n_pending:]
            raise

    def _arrive(self, m, move, t, start, plans0, dt0):
        prev = self.moves[-1] if self.moves else None
        self.moves.append(m)
        self.last_arrival = t
        if m.orientation is not None:
            self.events.append(_event("orientation_ignored", m.index, t, m.orientation))
        if m.raw is None:
            if isinstance(move, Wait):
                self._append_wait(m, max(t, self.end_time))
            else:
                self.events.append(_event("empty_move", m.index, t, _empty_detail(m)))
            self.events.append(_event("replan", m.index, t, {  # every arrival is reported (docs 4)
                "planning_time": time.perf_counter() - start, "dynamics_evaluations": self.dt_count - dt0,
                "plans": self.plans_made - plans0, "blended": False}))
            return
        zone = getattr(prev.move, "zone", 0.0) if prev is not None and self.resume_q is None else 0.0
        self.resume_q = None
        blended = False
        if prev is not None and prev.raw is not None and zone > 0.0:
            if t >= self.end_time:
                self.events.append(_event("fine_point_fallback", prev.index, t,
                                               {"reason": "the move arrived after the robot stopped at the target"}))
            else:
                blended = self._arrive_blend(prev, m, zone, t)
        if not blended:
            p = self._new_piece(m, 0.0, 1.0)
            self._commit_run([p], max(t, self.end_time))
        self.events.append(_event("replan", m.index, t, {
            "planning_time": time.perf_counter() - start, "dynamics_evaluations": self.dt_count - dt0,
            "plans": self.plans_made - plans0, "blended": blended}))

    def _arrive_blend(self, prev: _Move, m: _Move, zone, t):
        """The three plans of Section 5.5 with the fallbacks of the module docstring; True if blended."""
        P = self.pieces[-1]
        if P.move_index != prev.index or P.raw is None:
            return False
        # the state of P at t in the raw segment's parameter
        if t <= P.t_start:
            s_now, sd_raw, split = P.s0, P.plan.sd0 * (P.s1 - P.s0), False
        else:
            s_p, sd_p = _state_at(P.plan, t - P.t_start)
            s_now = P.s0 + s_p * (P.s1 - P.s0)
            sd_raw, split = sd_p * (P.s1 - P.s0), True
        try:
            trans, rep = self._blend(prev, m, zone, s_now)
        except PathError as exc:
            self.events.append(_event("fine_point_fallback", prev.index, t, {"reason": str(exc)}))
            return False
        except _ZoneTooLarge as exc:  # look-ahead refuses the program; online prev runs already and only its stop
            # can be changed, so the corner is a fine point (the new move is not at fault: no error, nothing blocked)
            self.events.append(_event("fine_point_fallback", prev.index, t, {"reason": f"{exc}; stopped there"}))
            return False
        if rep.reduced:
            self.events.append(_event("zone_shrunk", prev.index, t, {
                "requested": zone, "used": rep.radius_used, "reason": f"larger than half of {rep.limited_by}"}))
        rho = rep.radius_used
        plans0 = self.plans_made
        for attempt in range(4):
            if attempt and self.plans_made - plans0 + 3 > _REPLAN_BUDGET:  # another zone: 3 plans at least
                reason = (f"the online replan budget of {_REPLAN_BUDGET} plans is spent ({self.plans_made - plans0} "
                          f"plans; the last attempt: {reason})")
                break
            if attempt:
                rho *= 0.5
                try:
                    trans, rep = blend_transition(prev.raw, m.raw, rho, robot=self.robot, joint_cut="fraction")
                except PathError as exc:
                    self.events.append(_event("fine_point_fallback", prev.index, t, {"reason": str(exc)}))
                    return False
            s_a = rep.s_cut_a
            if s_a - s_now <= 1e-6:
                reason = "the robot is past the blend entry"
            else:
                n_pending = len(self.pending)  # a discarded attempt's transition is not checked (not used)
                Pn = self._new_piece(prev, s_now, s_a)
                C = self._transition_piece(trans, prev, m)
                N = self._new_piece(m, rep.s_cut_b, 1.0)
                sd_start = sd_raw / (s_a - s_now)
                self._plan_limit = plans0 + _REPLAN_BUDGET  # a bound on the arrival, the first zone's chain included
                try:
                    ok = self.solve_chain([Pn, C, N], sd_start, fixed_start=True, t_event=t)
                    reason = "the current segment cannot be replanned to the blend at its present speed"
                except PieceRefused as exc:  # as in look-ahead: a refused piece of the blend is a fallback
                    ok, reason = False, f"the planner refused the {exc.kind} piece ({exc})"
                except _BudgetSpent:
                    del self.pending[n_pending:]
                    reason = (f"the online replan budget of {_REPLAN_BUDGET} plans is spent "
                              f"({self.plans_made - plans0} plans)")
                    break
                finally:
                    self._plan_limit = None
                if ok:
                    self._install(P, Pn, C, N, t, split)
                    prev.zone_used = rho
                    return True
                del self.pending[n_pending:]
            if attempt < 3 and self.plans_made - plans0 + 3 <= _REPLAN_BUDGET:
                self.events.append(_event("zone_shrunk", prev.index, t,
                                               {"requested": rho, "used": rho * 0.5, "reason": reason}))
        self.events.append(_event("fine_point_fallback", prev.index, t, {"reason": reason}))
        return False

    def _install(self, P, Pn, C, N, t, split):
        """Replace the last piece P by Pn (from t, or from P's start) followed by C and N."""
        if split:
            P.t_end = t
            t0 = t
        else:
            self.pieces.pop()
            t0 = P.t_start
        for p in (Pn, C, N):
            p.t_start, p.t_end = t0, t0 + p.plan.duration
            t0 = p.t_end
            self.pieces.append(p)

    # ------------------------------------------------------------------ the lazy reachability check
    def check_pending(self, limit=None, paths=None):
        """Run the dense construction check (:meth:`CartesianSegment.check_dense`) of pending paths —
        all, the first ``limit``, or those in ``paths`` — raising MotionError naming the move."""
        todo = [(p, k) for p, k in self.pending if paths is None or any(p is q or getattr(q, "_whole", None) is p
                                                                        for q in paths)]
        if limit is not None:
            todo = todo[:limit]
        for path, k in todo:
            try:
                path.check_dense()
            except PitomError as exc:
                raise CheckFailed(path, k, f"{_label(k, self._name(k))}: the path fails the dense reachability "
                                           f"check between the checked knots: {exc}") from exc
            finally:
                self.pending = [(p, i) for p, i in self.pending if p is not path]

    def stop_before(self, bad, t, reason) -> bool:
        """Stop the robot at rest before it reaches the path ``bad`` (which failed its dense check), from
        its state at t [s]; True if done, False if no stop is possible without entering it.

        The pieces to avoid start at the first piece on ``bad`` (or a part of it), or at the transition
        into such a piece. The pieces from the one active at t up to them are replanned as one chain from
        the present (s, ṡ) — fixed start, the active piece cut at its present s (a transition, which cannot
        be cut, keeps its plan and the chain starts after it) — to rest at the end of the last piece kept.
        Pieces and pending checks after it are dropped; the moves not reached are reported in a ``stop``
        event with the reason, and the next move starts from the stop, at rest."""
        def uses(p):
            return p.path is not None and (p.path is bad or getattr(p.path, "_whole", None) is bad)

        pieces = self.pieces
        f = next((i for i, p in enumerate(pieces) if uses(p)
                  or (p.kind == "blend" and i + 1 < len(pieces) and uses(pieces[i + 1]))), None)
        if f is None:  # no piece on it (e.g. its move was already replaced): nothing to avoid
            return True
        i = max([j for j, p in enumerate(pieces) if p.t_start <= t] or [0])
        if pieces[f].t_start <= t:
            if not (t <= pieces[f].t_start and pieces[f].plan.sd0 == 0.0):
                return False  # the robot is already on it
            # at rest at its start (t = its start, from rest): it is not started
            q_stop = pieces[f].path.evaluate(0.0)[0]
            del pieces[f:]
            self._stopped(q_stop, t, reason)
            return True
        saved = [(p.plan, p.t_start, p.t_end) for p in pieces]
        chain, t0, sd_start, split = [], pieces[i].t_start, 0.0, False
        first = pieces[i]
        if first.kind == "wait" or (first.plan is not None and t >= first.t_end):
            chain_from = i + 1  # at rest (a wait, or after the end): the pieces after it start from rest
            t0 = pieces[i + 1].t_start if i + 1 < len(pieces) else t
        elif t > first.t_start and first.raw is not None:  # cut the active piece at the present state
            s_p, sd_p, _ = first.plan.at_time(t - first.t_start)
            s_now = first.s0 + float(s_p) * (first.s1 - first.s0)
            if first.s1 - s_now <= 1e-9:
                return False
            m = self.moves[first.move_index - self.move0]
            cut = self._new_piece(m, s_now, first.s1)
            sd_start = float(sd_p) * (first.s1 - first.s0) / (first.s1 - s_now)
            chain, chain_from, t0, split = [cut], i + 1, t, True
        elif t > first.t_start:  # a transition in progress: kept; the chain starts at its end speed
            if i + 1 >= f:
                return False
            chain_from, t0 = i + 1, first.t_end
            sd_start = speed_handover(first.path, pieces[i + 1].path) * first.plan.sdf
        else:  # not started yet: from its planned start speed
            chain_from, sd_start = i, (first.plan.sd0 if first.plan is not None else 0.0)
        chain += [p for p in pieces[chain_from:f]]
        rest = next((j for j in range(i, f) if pieces[j].kind == "wait" or pieces[j].plan.sdf == 0.0), None)
        if rest is not None:  # the robot stops there anyway (a fine point or a wait): keep up to it
            del pieces[rest + 1:]
            ok, chain = True, []
        else:
            try:
                ok = not chain or self.solve_chain(chain, sd_start, fixed_start=sd_start > 0.0, t_event=t)
            except MotionError:
                ok = False
        if not ok:
            for p, (plan, a, b) in zip(pieces, saved):
                p.plan, p.t_start, p.t_end = plan, a, b
            return False
        if chain:
            if split:
                first.t_end = t
                del pieces[i + 1:]
            else:
                del pieces[chain_from:]
            for p in chain:
                p.t_start, p.t_end = t0, t0 + p.plan.duration
                t0 = p.t_end
                pieces.append(p)
        last = pieces[-1]
        self._stopped(np.array(last.q_hold) if last.kind == "wait" else last.path.evaluate(1.0)[0], t, reason)
        return True

    def _stopped(self, q_stop, t, reason):
        """After :meth:`stop_before` truncated the pieces: the next move starts at q_stop (at rest), the
        pending checks of dropped paths go, and a ``stop`` event names the moves not reached."""
        pieces = self.pieces
        self.resume_q = np.array(q_stop)
        last = pieces[-1] if pieces else None
        if last is None:
            done = -1
        else:  # the last piece's move is reached if that piece ends at its target
            done = last.move_index if (last.kind == "wait" or (last.kind != "blend" and last.s1 == 1.0)) \
                else last.move_index - 1
        dropped = [m.index for m in self.moves if m.index > done]
        keep = {id(p.path) for p in pieces if p.path is not None} | {id(getattr(p.path, "_whole", None)) for p in pieces}
        self.pending = [(p, k) for p, k in self.pending if id(p) in keep]
        self.events.append(_event("stop", dropped[0] if dropped else done, t, {
            "reason": reason, "t_rest": max(t, self.end_time), "moves_not_reached": dropped}))

    # ------------------------------------------------------------------ the history horizon (Executor(history=H))
    def prune(self, t, horizon, *, keep_new=False) -> bool:
        """Drop the history that ended more than ``horizon`` [s] before the present time t [s]; True if anything
        was dropped (counted in ``dropped``: pieces, moves, events and the events' kinds).

        Dropped: the pieces (with their plans and paths) that ended before t − horizon, except the piece active at
        t, the one before it (:meth:`stop_before` may cut the plan back to the active piece's start and then reads
        the piece before it: the last move reached) and any piece whose path still waits for its dense check
        (``pending``: never dropped unchecked); the moves before the first kept piece's move (never the last move:
        the next one starts from its target); the events whose time is before t − horizon (with ``keep_new``, the Executor's call, not those added
        since the previous prune: each event stays in ``events`` from the submit or step that reported it until the
        next step at least — a ``stop`` reported inside a step too, which a horizon below the period dropped before
        the step returned, review 17). Nothing is renumbered:
        ``moves[i]`` is move ``move0 + i``, pieces and events keep their move indices, and the next move's index
        counts on from the program's start. Every reader of old pieces and moves works on the kept ones (the
        active piece and all later ones are kept, the moves from the first kept piece's on): ``window``,
        ``stop_before`` and ``_stopped`` (the moves not reached are after the last piece kept), ``arrive`` (the
        last piece and the last move), ``_name`` (offset), ``resume_q`` and ``last_arrival`` (values, not
        indices). ``t_kept`` becomes the first kept piece's start: :meth:`trajectory` describes t ≥ t_kept.

        Afterwards ``prune_next`` is a time before which prune drops nothing as long as the pieces, the events and
        the pending checks do not change (the conditions only become true as t grows; a margin of 1e-9 relative
        covers the rounding of t − horizon): the Executor calls prune only from then on, and after a submit or a
        stop."""
        t_keep = t - horizon
        pieces, events = self.pieces, self.events
        dropped = False
        blocked = False
        # pieces: a prefix; piece j may go if it ended before t_keep and the piece two after it has started
        # (then j is before the one before the active piece: starts are in time order)
        def old(j):
            return j + 2 < len(pieces) and pieces[j].t_end < t_keep and pieces[j + 2].t_start <= t

        if old(0):
            busy = {id(p) for p, _ in self.pending}
            k = 0
            while old(k) and not (busy and (id(pieces[k].path) in busy
                                            or id(getattr(pieces[k].path, "_whole", None)) in busy)):
                k += 1
            blocked = old(k)  # (a piece that may go by time waits for its dense check)
            if k:
                del pieces[:k]
                self.dropped["pieces"] += k
                self.t_kept = pieces[0].t_start
                # the moves before the first kept piece's (its move and every later one stay, the last move too)
                j = min(pieces[0].move_index, self.n_moves - 1) - self.move0
                if j > 0:
                    del self.moves[:j]
                    self.move0 += j
                    self.dropped["moves"] += j
                dropped = True
        # events: those before t_keep (in any order: a chain's events carry the time its run starts, which may
        # lie after a later arrival's). The earliest time: over the events added since the last prune only (the
        # first _ev_len are the same: events are only appended, and a refused arrival's rollback truncates them to
        # their number at its start, never below the number at the last prune); with keep_new the added ones are
        # not candidates in this call (they join _ev_min for prune_next: the next step drops them if old enough)
        n_ev = len(events)
        if n_ev < self._ev_len:  # (not reached by the planner's own code: recomputed)
            self._ev_len, self._ev_min = n_ev, min((e.t for e in events), default=math.inf)
        if not keep_new and n_ev > self._ev_len:  # the new ones may go now too
            self._ev_min = min(self._ev_min, min(e.t for e in events[self._ev_len:]))
            self._ev_len = n_ev
        n_old = self._ev_len  # events[:n_old]: the ones that may go now, _ev_min the earliest time among them
        if self._ev_min < t_keep:
            kinds = self.dropped["event_kinds"]
            kept = []
            for e in events[:n_old]:
                if e.t < t_keep:
                    kinds[e.kind] = kinds.get(e.kind, 0) + 1
                else:
                    kept.append(e)
            self.dropped["events"] += n_old - len(kept)
            events[:n_old] = kept
            n_old, self._ev_min = len(kept), min((e.t for e in kept), default=math.inf)
            dropped = True
        if len(events) > n_old:  # (keep_new: the events added since the last prune, kept by this one)
            self._ev_min = min(self._ev_min, min(e.t for e in events[n_old:]))
        self._ev_len = len(events)
        nxt = self._ev_min + horizon
        if blocked:  # a piece waits for its dense check (the next step runs it): try again then
            nxt = t
        elif len(pieces) > 2:
            nxt = min(nxt, max(pieces[0].t_end + horizon, pieces[2].t_start))
        self.prune_next = nxt - 1e-9 * max(1.0, abs(nxt)) if nxt < math.inf else nxt
        return dropped

    # ------------------------------------------------------------------ result
    def trajectory(self) -> Trajectory:
        """The Trajectory of the kept pieces, events and moves (all of them unless :meth:`prune` dropped some: then
        ``first_move`` is the index of the first kept move, ``waypoints[i]`` move first_move + i, and ``t_kept`` the
        first kept piece's start, before which ``at_time`` raises)."""
        segs = _frozen(self.pieces)
        waypoints = [m.q_to for m in self.moves]
        zones = [m.zone_used for m in self.moves]
        return Trajectory(self.robot, self.q_start, segs, self.events, waypoints, zones, first_move=self.move0,
                          t_kept=self.t_kept)

    def window(self, t) -> Trajectory:
        """The pieces from the one active at t [s] on, as a Trajectory without events, waypoints or zones: its
        ``at_time`` equals :meth:`trajectory`'s for every time ≥ t (both take the last piece starting at or before
        the time; the pieces are in time order), its duration too — built from the last few pieces, not from
        all of them (Executor.step on a long program)."""
        pieces = self.pieces
        i = len(pieces) - 1
        while i > 0 and pieces[i].t_start > t:
            i -= 1
        return Trajectory(self.robot, self.q_start, _frozen(pieces[max(i, 0):]), (), (), ())


def _frozen(pieces):
    """The MotionSegments of planned pieces (what a Trajectory holds)."""
    return [MotionSegment(p.kind, p.path, p.plan, p.t_start, p.t_end, p.move_index, p.q_hold) for p in pieces]


# the Cartesian segment classes the planner builds: ``type(x) in _CART or isinstance(x, CartesianSegment)`` is the
# isinstance test without the ABC's __instancecheck__ for them (≈ 0.2 µs a test, a dozen an arrival)
_CART = frozenset((CartesianLine, CartesianArc, CartesianTransition))

_S_END = np.array([1.0])  # (read-only: the s of a path's end pose)
_S_END.setflags(write=False)


def _klc(dq, qd):
    """ṡ_max = min_i qd_i/|f'_i| (5.7) at one point (inf where f' = 0); dq: f' as a list of floats."""
    best = math.inf
    for q, d in zip(qd, dq):  # floats: a tenth of the numpy form's cost on 6 joints
        # q/|d| without the abs and min calls: -q/d is q/(-d) exactly (negation is exact, division rounds
        # symmetrically), and `r < best` keeps best where min(best, r) does (a NaN r included)
        r = q / d if d > 0.0 else (-q / d if d < 0.0 else math.inf)
        if r < best:
            best = r
    return best


def _state_at(plan, t):
    """(s, ṡ) of ``plan.at_time(min(t, duration))`` for one t ≥ 0 (the plan's float law, TVPPlan._law_at)."""
    t = float(t)
    if not math.isfinite(t):
        plan.at_time(t)  # raises its PlanningError
    x, d = (0.0 if 0.0 > t else t), plan.duration  # min(max(t, 0.0), duration), without the calls
    s, sd, _ = plan._law_at(d if d < x else x)  # at_time's law for a time in [0, duration]
    return s, sd


def _check_boundaries(plan):
    """PlanningError unless the plan's time law starts at ṡ = plan.sd0 and ends at ṡ = plan.sdf (to
    1e-10 relative; plans ending on their first ramp reach the end speed to ~3e-12): the junctions rely
    on both. (Seen once: a degenerate plan with t_a = t_c = t_f whose
    at_time(t_f) gave ṡ = 1.7e-5 1/s with sdf = 0 reported; planar2, random program seed 1127.)

    The TVP law (5.14) in time: ṡ(0) = sd0 on the first ramp; at t_f, sdf where a last ramp exists
    (t_f > t_c), else the end of the cruise (v) or of the first ramp (sd0 + s̈_start t_f), i.e. the law's
    left limit at t_f (``TVPPlan.at_time`` gives (1, sdf) at t_f for every plan since issue 13, so a miss
    here is a jump of ṡ just before t_f) — evaluated here in floats (``at_time`` on two points cost ~12 %
    of a plan)."""
    sd0, sdf, t_a, t_c, t_f = plan.sd0, plan.sdf, plan.t_a, plan.t_c, plan.t_f
    v, a1, a2 = plan.sd_cruise, plan.sdd_start, plan.sdd_end
    last = t_f > t_c  # (a last ramp)
    for t, want, where in ((0.0, sd0, "start"), (plan.duration, sdf, "end")):
        # ṡ(t) of at_time, for one t in [0, duration]
        if t <= t_a:
            got = sd0 + a1 * t
        elif t <= t_c:
            got = v
        else:
            got = v + a2 * (t - t_c)
        if 0.0 > got:  # max(got, 0.0): got unless 0.0 is larger
            got = 0.0
        if last and t >= t_f:
            got = sdf
        w = abs(want)  # max(1.0, |want|) below; a NaN on either side is a miss
        if not abs(got - want) <= 1e-10 * (w if w > 1.0 else 1.0):
            raise PlanningError(f"the plan's time law misses its {where} speed (ṡ = {got!r}, reported {want!r} 1/s)")


def plan_motion(robot, q_start, moves, arrivals=None, *, torque_scale=1.0) -> Trajectory:
    """Plan a program of moves into one continuous :class:`Trajectory` (see the module docstring).

    robot : a :class:`pitom.robot.Robot`; q_start : (dof,) the configuration at rest at t = 0 [rad].
    moves : a sequence of MoveJ / MoveL / MoveC / Wait.
    arrivals : None — every move known in advance (look-ahead); or one time [s] per move
        (non-decreasing): move k becomes known at arrivals[k] (Section 5.5, Figure 5.14).
    torque_scale : fraction of tau_max the plans use, in (0, 1].

    Raises MotionError naming the move (unreachable target, zone larger than both segments, a piece
    that cannot be planned, bad arguments).
    """
    try:
        moves = list(moves) if not isinstance(moves, (str, bytes)) else None
    except TypeError:  # None, or one move given alone
        moves = None
    if moves is None:
        raise MotionError("plan_motion: moves must be a sequence of MoveJ / MoveL / MoveC / Wait (a single move: "
                          "[move])")
    planner = MotionPlanner(robot, q_start, torque_scale=torque_scale)
    if arrivals is None:
        planner.plan_all(moves)
    else:
        try:
            arr = None if isinstance(arrivals, (str, bytes)) else list(arrivals)
        except TypeError:
            arr = None
        if arr is None or not all(_real(a) for a in arr):  # (a string's characters, bools: not times)
            raise MotionError("plan_motion: arrivals must be a sequence of times [s] (real numbers), one per move")
        if len(arr) != len(moves):
            raise MotionError(f"plan_motion: {len(moves)} moves but {len(arr)} arrival times")
        for mv, ta in zip(moves, arr):
            planner.arrive(mv, ta)
    planner.check_pending()  # every path of the result passed the full construction check
    return planner.trajectory()
