"""The result of :func:`pitom.motion.plan_motion`: a frozen joint trajectory made of planned pieces.

Each piece is a :class:`MotionSegment`: a geometric path q = f(s) with its TVP s(t) (or a hold for a
Wait), active on [t_start, t_end]. q̇ = f'ṡ, q̈ = f's̈ + f''ṡ² (5.2). A piece whose plan was
superseded by an online replan keeps its plan and is cut at t_end (the plan then runs beyond it).
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import FrozenResultError, MotionError, frozen_result
from ..path import joint_states
from ..planning.tvp import TVPPlan


_REPLAN = "plan the changed motion anew (plan_motion, or an Executor)"


@frozen_result(_REPLAN)
@dataclass(frozen=True, eq=False)
class MotionSegment:
    """One piece of a trajectory.

    kind : "joint" | "line" | "arc" | "blend" | "wait".
    path : the piece's geometric path (a :mod:`pitom.path` segment; None for a wait).
    plan : its TVP (:class:`pitom.planning.TVPPlan`; None for a wait).
    t_start, t_end : when the piece is active [s].
    move_index : the move it belongs to (a blend belongs to the move whose target it rounds).
    q_hold : (dof,) the held configuration of a wait [rad] (None otherwise).
    """

    kind: str
    path: object
    plan: object
    t_start: float
    t_end: float
    move_index: int
    q_hold: np.ndarray | None = None


def _refuse(*args, **kwargs):
    raise FrozenResultError("MotionEvent.detail is read-only: an event is what the planner reported "
                            "(dict(event.detail) gives a writable copy)", name="detail")


_PLAIN = frozenset((float, int, str, bool, type(None)))  # detail values kept as they are (immutable)


def _frozen_value(v):
    """A detail value that cannot change: a dict as a :class:`_Detail`, a list as a :class:`_List` (both read-only,
    their items frozen in turn), a tuple of frozen items, a set as a frozenset, a numpy array as a read-only copy,
    a bytearray as bytes; floats, ints, strings, bools, None and other objects as given (numpy scalars, enums)."""
    t = type(v)
    if t in _PLAIN or t is _Detail or t is _List:  # (a _Detail's or _List's items were frozen when it was made)
        return v
    if isinstance(v, dict):
        return _Detail(v)
    if isinstance(v, list):
        return _List(v)
    if isinstance(v, tuple):
        items = [_frozen_value(x) for x in v]
        if all(x is y for x, y in zip(items, v)):
            return v
        return t(*items) if hasattr(v, "_fields") else (tuple(items) if t is tuple else t(items))
    if isinstance(v, (set, frozenset)):
        return frozenset(_frozen_value(x) for x in v)
    if isinstance(v, np.ndarray):
        a = np.array(v)  # (a copy: the caller's array stays its own)
        a.setflags(write=False)
        return a
    if isinstance(v, bytearray):
        return bytes(v)
    return v


class _MadeOnce(type):
    """The metaclass of the read-only containers: calling the class runs ``__new__`` only (which sets the items, once),
    so ``__init__`` — the list's or dict's own would clear and refill or add items — refuses every call."""

    def __call__(cls, *args, **kwargs):
        return cls.__new__(cls, *args, **kwargs)


class _List(list, metaclass=_MadeOnce):
    """A list inside a :class:`MotionEvent`'s ``detail`` (``moves_not_reached``): a list that refuses every change
    (item and slice assignment and deletion, ``append``, ``extend``, ``insert``, ``remove``, ``pop``, ``clear``,
    ``sort``, ``reverse``, ``+=``, ``*=`` raise :class:`FrozenResultError`). It reads, prints (``repr`` as a list),
    compares equal to the list it was made from, goes through JSON and ``dataclasses.asdict``, pickles and copies;
    ``copy()``, ``+`` and ``*`` give plain lists. Its items are frozen (:func:`_frozen_value`)."""

    __slots__ = ()

    __setitem__ = __delitem__ = append = extend = insert = remove = pop = clear = sort = reverse = _refuse
    __iadd__ = __imul__ = _refuse

    def __new__(cls, items=()):  # the items are set here, once (list's __init__ would clear and refill)
        self = list.__new__(cls)
        list.extend(self, (_frozen_value(x) for x in items))
        return self

    __init__ = _refuse  # (never called by the construction: _MadeOnce)

    def __reduce__(self):  # pickle / copy: list's own protocol would append the items one by one (refused)
        return _List, (list(self),)


class _Detail(dict, metaclass=_MadeOnce):
    """A :class:`MotionEvent`'s ``detail``: a dict that refuses every change (item assignment and deletion,
    ``update``, ``pop``, ``popitem``, ``setdefault``, ``clear``, ``|=`` raise :class:`FrozenResultError`), so an
    event stays what the planner reported. A dict subclass rather than ``types.MappingProxyType``: it reads, prints
    (``repr`` as a dict), compares equal to the dict it was made from, goes through ``dataclasses.asdict`` and JSON,
    pickles and deep-copies (a mapping proxy does neither); ``copy()`` and ``|`` give a plain, writable dict. The
    values are frozen too (:func:`_frozen_value`, issue 11 leftovers item 3: ``ev.detail["moves_not_reached"]
    .append(9)`` changed the event before): a list is a read-only :class:`_List`, a dict a read-only ``_Detail``, an
    array a read-only copy; the planner's own values are floats, strings, bools, ints and lists of move indices.
    (Only Python's base-class calls on the object itself — ``dict.__setitem__(ev.detail, k, v)``,
    ``list.append(...)`` — get past a subclass's refusal, as ``object.__setattr__`` gets past a frozen dataclass's.)"""

    __slots__ = ()

    __setitem__ = __delitem__ = update = pop = popitem = setdefault = clear = __ior__ = _refuse

    def __new__(cls, mapping=()):  # the items are set here, once; __init__ (dict's would add keys again) does nothing
        self = dict.__new__(cls)
        dict.update(self, mapping)
        for k, v in dict.items(self):
            if type(v) not in _PLAIN:
                dict.__setitem__(self, k, _frozen_value(v))
        return self

    __init__ = _refuse  # (never called by the construction: _MadeOnce; ev.detail.__init__(z=3) added a key, review22)

    def __reduce__(self):  # pickle / copy: dict's own protocol would set the items one by one (refused)
        return _Detail, (dict(self),)


@frozen_result(_REPLAN)
@dataclass(frozen=True)
class MotionEvent:
    """Something the planner did that the program did not say: kind, the move, the time [s], details.

    kinds: "zone_shrunk" (detail: requested, used [m], reason), "speed_lowered" (a junction speed below
    its first request: junction, requested, used [1/s: ṡ at the end of the piece before the junction], units), "replan" (an online
    arrival: planning_time [s], dynamics_evaluations, plans), "fine_point_fallback" (the robot stops at
    the move's target instead of blending: reason), "empty_move" (the target within the floor of the previous one: 1e-9 rad, or a Cartesian segment below 1e-9; detail: reason, joint_offset_rad, tcp_offset_m),
    "stop" (the Executor stopped before a path that failed its dense check: reason, t_rest [s] when at
    rest, moves_not_reached), "orientation_ignored" (a position-only robot, planar2, given a pose target whose
    rotation differs from the one the arm has at the reached position by more than moves.ORIENTATION_TOL = 1e-6 rad;
    once per move, at its arrival: move, angle_rad, tolerance_rad, reason).

    ``detail`` is read-only: a dict that refuses every change with :class:`pitom.errors.FrozenResultError`
    (a copy of the mapping given; before issue 11's leftovers a plain dict, ``ev.detail["used"] = 0`` was kept), and
    so are the values in it (a list, ``moves_not_reached``, is a read-only list; nested dicts and arrays likewise).
    """

    kind: str
    move_index: int
    t: float
    detail: dict = field(default_factory=dict)

    def __post_init__(self):  # the detail read-only (a copy of the mapping given: the caller's dict stays its own)
        if type(self.detail) is not _Detail:
            try:
                detail = _Detail(self.detail)
            except (TypeError, ValueError):
                raise MotionError(f"MotionEvent: detail must be a mapping, got {type(self.detail).__name__}") from None
            object.__setattr__(self, "detail", detail)


def _event(kind, move_index, t, detail) -> MotionEvent:
    """``MotionEvent(kind, move_index, t, detail)`` without the frozen dataclass' per-field ``object.__setattr__``
    (the planner makes one to a few per arrival): the same object (fields in order, equality, repr, the detail
    read-only as a copy of the planner's dict)."""
    ev = object.__new__(MotionEvent)
    ev.__dict__.update(kind=kind, move_index=move_index, t=t, detail=_Detail(detail))
    return ev


@frozen_result(_REPLAN)
class Trajectory:
    """A frozen multi-segment joint trajectory (see the module docstring).

    duration [s]; at_time(t) → (q, q̇, q̈); segments, events, waypoints (n_moves, dof) [rad] (the
    joint target of every move; a Wait's is where it waits), zones (n_moves,) [m] as used (0 at fine
    points), tcp(t) → (N, 3) [m].

    The kept part of an Executor's history (``Executor(..., history=H)``, docs/motion.md section 4): ``t_kept`` [s]
    is the start of the first kept segment, before which ``at_time`` raises MotionError (that part was dropped;
    0.0 when nothing was); ``first_move`` is the index of the move of ``waypoints[0]`` and ``zones[0]`` (0 when no
    move was dropped); segments and events keep their move indices from the program's start.
    """

    def __init__(self, robot, q_start, segments, events, waypoints, zones, *, first_move=0, t_kept=0.0):
        # the fields go into __dict__ at once: __setattr__ refuses every assignment (frozen_result: FrozenResultError),
        # and the reads of at_time are plain instance-dict lookups as before (no property, no per-call check)
        segments = tuple(segments)
        waypoints = np.array(waypoints, dtype=float).reshape(-1, robot.dof)
        zones = np.array(zones, dtype=float)
        q0 = np.array(q_start, dtype=float)
        t0 = np.array([seg.t_start for seg in segments])
        for arr in (waypoints, zones, q0, t0):
            arr.setflags(write=False)
        fields = dict(_robot=robot, segments=segments, events=tuple(events), waypoints=waypoints, zones=zones,
                      first_move=int(first_move), t_kept=float(t_kept), _t0=t0,
                      _t0_list=t0.tolist(),  # the same start times as floats, for the one-time route's bisect
                      duration=float(segments[-1].t_end) if segments else 0.0, _q_start=q0)
        self.__dict__.update(fields)
        if segments:
            last = segments[-1]
            q_end = last.q_hold if last.plan is None else self._piece(last, np.array([last.t_end]))[0][0]
        else:
            q_end = q0
        q_end = np.array(q_end, dtype=float)
        q_end.setflags(write=False)
        self.__dict__["_q_end"] = q_end

    def _piece(self, seg, t):
        """(q, q̇, q̈) of one piece at times t (N,) inside [t_start, t_end] (5.2)."""
        n = t.size
        if seg.plan is None:
            q = np.broadcast_to(seg.q_hold, (n, self._robot.dof)).copy()
            z = np.zeros_like(q)
            return q, z, z.copy()
        raw = t - seg.t_start
        tau = np.clip(raw, 0.0, min(seg.t_end - seg.t_start, seg.plan.duration))
        s, sd, sdd = (np.asarray(a, dtype=float).reshape(n) for a in seg.plan.at_time(tau))
        if seg.plan.sdf == 0.0:  # past a plan that ended at rest (a gap before a later arrival): at rest, s̈ = 0
            sdd = np.where(raw > seg.plan.duration, 0.0, sdd)
        return joint_states(seg.path, s, sd, sdd)

    def _at1(self, t: float):
        """``at_time`` for one float t: the array route's steps for one time in floats (Executor.step's sample: the
        array route on one time costs ≈ 170 µs of numpy calls, this one ≈ 15 µs, benchmarks/bench_executor_long.py).
        The same floats: the piece is the last one starting at or before t (``bisect_right`` as
        ``searchsorted(side="right")``), τ = clip(t − t_start, 0, min(t_end − t_start, duration)), the plan's law in
        floats (:meth:`TVPPlan._law_at`, the array law's expressions in the same order), s̈ = 0 past a plan that ended
        at rest, and the path evaluated at the one-point array [clip(s, 0, 1)] as ``joint_states`` evaluates it, so
        q̇ = f′ṡ, q̈ = f′s̈ + f″ṡ² (5.2) are the same products (tests/motion/test_trajectory_scalar.py compares both
        routes bit for bit). Where the path's own evaluation rounds one point differently from many — a
        ``JointBezier`` (the J–L, L–J, J–J transitions: numpy's Bernstein matrix product, whose BLAS kernel differs
        between one row and many) — the two routes can differ by an ulp there (≈ 1e-16 rad; a user trial measured
        4.4e-16 rad on q, 7e-15 rad/s² on q̈); the Executor and ``plan_motion`` sample through this route both."""
        if not (self.t_kept <= t < math.inf):  # NaN, ±inf, t < 0 (−0.0 is a time, as on the array route), dropped
            if 0.0 <= t < math.inf:
                raise MotionError(self._dropped_message(t))
            raise MotionError("Trajectory.at_time: t must be finite and ≥ 0 [s]")
        dof = self._robot.dof
        t0 = self._t0_list
        if t0 and t0[0] > 0.0 and t < t0[0]:  # before the first move's arrival: at rest at the start
            return self._q_start.copy(), np.zeros(dof), np.zeros(dof)
        if t >= self.duration:  # at rest at the end
            return self._q_end.copy(), np.zeros(dof), np.zeros(dof)
        k = min(max(bisect.bisect_right(t0, t) - 1, 0), len(t0) - 1)
        seg = self.segments[k]
        plan = seg.plan
        if plan is None:  # a wait: held
            return np.array(seg.q_hold, dtype=float).reshape(dof), np.zeros(dof), np.zeros(dof)
        raw = t - seg.t_start
        tau = min(max(raw, 0.0), min(seg.t_end - seg.t_start, plan.duration))
        if type(plan) is not TVPPlan or not tau >= 0.0:  # another plan type (its scalar law is not known here), or
            q, qd, qdd = self._piece(seg, np.array((t,)))  # a piece ending before it starts (at_time's error)
            return q[0], qd[0], qdd[0]
        s, sd, sdd = plan._law_at(tau)  # (tau lies in [0, duration]: TVPPlan.at_time's clip leaves it as it is)
        if plan.sdf == 0.0 and raw > plan.duration:  # past a plan that ended at rest: at rest, s̈ = 0
            sdd = 0.0
        q, dq, ddq = seg.path.evaluate(np.array((min(max(s, 0.0), 1.0),)))  # joint_states' call on one point
        q, dq, ddq = q[0], dq[0], ddq[0]
        return q.copy(), dq * sd, dq * sdd + ddq * (sd * sd)  # (q copied: the caller's, as on the array route)

    def at_time(self, t):
        """(q, q̇, q̈) [rad, rad/s, rad/s²] at t [s]: (dof,) each for a scalar t, (N, dof) for t (N,).
        At rest at the final configuration for t ≥ duration, at the start before the first piece (a first move
        that arrives after 0); t < 0 or NaN raises MotionError. A float t takes the one-time route (:meth:`_at1`, the
        same floats but on a JointBezier piece, within an ulp there)."""
        if type(t) is float or type(t) is np.float64:
            return self._at1(float(t))
        try:
            raw = np.asarray(t)
        except (TypeError, ValueError):  # e.g. a ragged list
            raw = np.asarray(None)
        if raw.dtype.kind not in "iuf":  # complex, bool, str, object (an int beyond int64 too): not a time
            raise MotionError(f"Trajectory.at_time: t must be a real number or a 1-D array of them [s], got "
                              f"{type(t).__name__} {repr(t)[:60]}")
        arr = raw.astype(float)
        scalar = arr.ndim == 0
        arr = np.atleast_1d(arr)
        if arr.ndim != 1:
            raise MotionError(f"Trajectory.at_time: t must be a scalar or a 1-D array, got shape {arr.shape}")
        if not np.all(np.isfinite(arr)) or np.any(arr < 0.0):
            raise MotionError("Trajectory.at_time: t must be finite and ≥ 0 [s]")
        if self.t_kept > 0.0 and np.any(arr < self.t_kept):
            raise MotionError(self._dropped_message(float(arr[arr < self.t_kept][0])))
        dof = self._robot.dof
        q = np.empty((arr.size, dof))
        qd = np.zeros((arr.size, dof))
        qdd = np.zeros((arr.size, dof))
        after = arr >= self.duration
        q[after] = self._q_end
        if self.segments and self._t0[0] > 0.0:  # before the first move's arrival: at rest at the start
            before = arr < self._t0[0]
            q[before] = self._q_start
            after |= before
        live = np.flatnonzero(~after)
        if live.size:
            idx = np.clip(np.searchsorted(self._t0, arr[live], side="right") - 1, 0, len(self.segments) - 1)
            for k in np.unique(idx):
                sel = live[idx == k]
                q[sel], qd[sel], qdd[sel] = self._piece(self.segments[k], arr[sel])
        if scalar:
            return q[0], qd[0], qdd[0]
        return q, qd, qdd

    def _dropped_message(self, t):
        return (f"Trajectory.at_time: t = {t!r} s is before t_kept = {self.t_kept!r} s, the start of the kept history "
                "(the Executor's history horizon dropped what ended before; Executor.dropped counts it); a consumer that "
                "samples from t = 0, as pitom.control.TrajectoryReference does, needs the whole trajectory: plan_motion, "
                "or an Executor without a history horizon")

    def tcp(self, t):
        """TCP positions [m] of the reference at t: (N, 3) (t scalar or (N,)); a t that is not a time raises
        MotionError as at_time does (t goes to at_time unconverted: a float cast first let a str "0.1" through
        and raised ValueError on "a")."""
        q = np.atleast_2d(self.at_time(t)[0])
        return self._robot.fk(q)[:, :3, 3]

    @property
    def robot(self):
        return self._robot

    def __repr__(self):
        kept = f", kept from t = {self.t_kept:.6g} s (move {self.first_move} on)" if self.t_kept > 0.0 else ""
        return (f"Trajectory({self._robot.name}, duration={self.duration:.6g} s, {len(self.segments)} segments, "
                f"{len(self.events)} events{kept})")
