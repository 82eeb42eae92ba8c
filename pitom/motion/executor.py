"""The streaming form of :func:`pitom.motion.plan_motion`: submit moves at any time, step at 500 Hz."""

from __future__ import annotations

import math

import numpy as np

from ..errors import MotionError, is_real, shown
from .planner import CheckFailed, MotionPlanner
from .warm import warm_up


class Executor:
    """Streams the reference of a program whose moves arrive while the robot moves (Section 5.5).

    ``Executor(robot, q_start, period=0.002)``: at rest at q_start [rad]. The clock is
    t = n · period after n calls of :meth:`step`. :meth:`submit` makes a move known at the present
    time t (the time of the next sample) and runs the three plans of Section 5.5 at once;
    :meth:`step` returns (q, q̇, q̈) at t and advances the clock. The samples equal
    ``plan_motion(robot, q_start, moves, arrivals)`` evaluated at the same times when the arrivals are
    the submit times n · period (the same planner code runs).

    ``history``: None (the default) keeps the whole history — every piece, plan, move and event —, so memory grows
    with the program. A horizon H [s] (a finite number ≥ 0) bounds it for a controller that runs for days: after
    every step, what ended more than H before the present time :attr:`t` is dropped
    (:meth:`MotionPlanner.prune`: the pieces with their plans and paths, the moves before the first kept piece's,
    the events older than t − H; the active piece and the one before it always stay). The samples of :meth:`step`
    are the same floats with or without a horizon; move indices count on from the program's start;
    :attr:`dropped` counts what went. :meth:`trajectory` is then the kept part: its ``t_kept`` is the first kept
    segment's start and ``at_time`` before it raises MotionError (the past is not guessed), ``first_move`` the
    index of ``waypoints[0]``; :attr:`events` the kept events.

    ``warm``: True (the default) runs :func:`pitom.motion.warm_up` for the robot's kind at construction, once per
    process, so the first :meth:`submit` loads no kernel from numba's cache (docs/motion.md section 4: 0.7–0.9 s CPU
    for the first Executor of a kind on a warm cache — puma560's first blended arrivals without it: 465 ms at rest,
    248 ms the first joint blend —, nothing for the next ones); False leaves the loads to the first arrivals.
    """

    def __init__(self, robot, q_start, period: float = 0.002, *, torque_scale: float = 1.0, history=None,
                 warm: bool = True):
        if not (is_real(period) and math.isfinite(period) and period > 0):  # (numpy numbers too, bools not)
            raise MotionError(f"Executor: period must be a finite number > 0 [s], got {shown(period)}")
        if history is not None and not (is_real(history) and math.isfinite(history) and history >= 0):
            raise MotionError(f"Executor: history must be None (keep everything) or a finite number ≥ 0 [s], "
                              f"got {shown(history)}")
        if not isinstance(warm, (bool, np.bool_)):
            raise MotionError(f"Executor: warm must be True or False, got {shown(warm)}")
        self._planner = MotionPlanner(robot, q_start, torque_scale=torque_scale)
        if warm:  # (after the robot's checks: a bad robot is the planner's MotionError, not the warm-up's)
            warm_up(robot, q_start)
        self.period = float(period)
        self.history = None if history is None else float(history)
        self._prune_next = -math.inf  # the time from which the next step prunes (a horizon only)
        self._n = 0
        self._traj = None  # the whole trajectory (built when asked for)
        self._win = None  # the pieces from the one active at its build time on (what step reads)

    @property
    def t(self) -> float:
        """The time of the next sample [s]."""
        return self._n * self.period

    def submit(self, move) -> None:
        """Make ``move`` known now (at :attr:`t`); raises MotionError naming the move if it cannot be
        planned (the executor then continues as before)."""
        self._prune_next = -math.inf  # (prune at the next step: the plan changed)
        self._planner.arrive(move, self.t)
        self._traj = self._win = None

    def step(self):
        """(q, q̇, q̈) at t [rad, rad/s, rad/s²], each (dof,); then t advances by one period.

        Cartesian paths are built with a lazy reachability check (at the knots when submitted); their
        dense check runs here, one path per step, and at the latest in the step where the robot
        reaches them. Where a path fails it, the executor plans its own stop before that path (from the
        present state, to rest; :meth:`MotionPlanner.stop_before`), reports a ``stop`` event naming the
        moves not reached, and goes on (the next submitted move starts from the stop). Only where no stop
        short of the path exists (the robot is already on it) it raises the MotionError naming the move.
        With a history horizon the step then drops what ended more than ``history`` before the new t
        (:meth:`MotionPlanner.prune`, run only from ``prune_next`` on: one comparison a step otherwise)."""
        planner = self._planner
        while planner.pending:
            # the paths the robot reaches by the next sample; the pieces before the window's are not pending
            # (each was checked by the step that reached it, or is a part of such a path)
            t1 = self.t + self.period
            soon = [seg.path for seg in self._window().segments if seg.path is not None and seg.t_start <= t1]
            try:
                planner.check_pending(paths=soon)
                planner.check_pending(limit=1)
                break
            except CheckFailed as exc:  # stop before the failed path; raise only where that is impossible
                self._traj = self._win = None
                self._prune_next = -math.inf
                if not planner.stop_before(exc.path, self.t, str(exc)):
                    raise
        out = self._window().at_time(self.t)
        self._n += 1
        t = self._n * self.period  # (the new t)
        if self.history is not None and t >= self._prune_next:  # (prune_next: the last prune's)
            if planner.prune(t, self.history, keep_new=True):
                self._traj = None  # (the window holds the pieces from the active one on: pruning keeps them all)
                if self._win is not None and len(self._win.segments) > 2 * len(planner.pieces) + 2:
                    # a window built long ago (a program submitted at once) holds the dropped pieces too: rebuilt at
                    # the next step from the active piece on (the same samples), when its dropped part outgrows the
                    # kept one (a cost of the kept pieces, as a submit's, at most once per as many dropped)
                    self._win = None
            self._prune_next = planner.prune_next
        return out

    def _window(self):
        """:meth:`MotionPlanner.window` at the time of the first step after a change of the plan: the samples
        of :meth:`trajectory` at every later time, at a cost that does not grow with the program's length."""
        if self._win is None:
            self._win = self._planner.window(self.t)
        return self._win

    def trajectory(self):
        """The :class:`Trajectory` planned so far (with a history horizon: its kept part, from ``t_kept`` on)."""
        if self._traj is None:
            self._traj = self._planner.trajectory()
        return self._traj

    @property
    def t_end(self) -> float:
        """The time [s] at which the robot comes to rest at the end of the moves submitted so far."""
        return self._window().duration

    @property
    def done(self) -> bool:
        """True once every submitted move has been executed (the robot is at rest at the end)."""
        return self.t >= self.t_end

    @property
    def events(self):
        """The events so far (as :attr:`Trajectory.events`; with a history horizon the kept ones, :attr:`dropped`
        counts the others: each event is here from the submit or step that reported it until the next step at least,
        whatever the horizon)."""
        return tuple(self._planner.events)

    @property
    def dropped(self) -> dict:
        """What the history horizon dropped so far: ``{"pieces": n, "moves": n, "events": n, "event_kinds":
        {kind: n}}`` (all 0 without a horizon), so no event is lost silently."""
        d = self._planner.dropped
        return {"pieces": d["pieces"], "moves": d["moves"], "events": d["events"],
                "event_kinds": dict(d["event_kinds"])}

    def q_now(self) -> np.ndarray:
        return self._window().at_time(self.t)[0]
