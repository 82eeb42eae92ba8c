"""The motion stage's routes as they were before task motpy (main 940ea51), kept verbatim as references: the
tests (tests/motion/test_motion_latency_motpy.py) run them against the cheaper routes of pitom.motion.planner, and
benchmarks/bench_arrival_pairs.py restores them to pair each shortcut against the route it bypasses inside benchmark
1's arrivals. ``_plan``, ``resolve`` and ``_prepare`` are MotionPlanner methods (installed with ``install``)."""
from __future__ import annotations

import pitom.motion.planner as mp

# the planner module's names (constants, helpers, classes) as these methods read them; the planner call through
# ``mp._plan_piece`` at call time (tests wrap it)
globals().update({k: v for k, v in vars(mp).items() if not k.startswith("__")})



class _Ref:
    def _plan(self, p: _Piece, sd0, sdf):
        """plan_segment on the piece: qd_max scaled by its fraction (MoveJ), ṡ ≤ its cap (``sd_max``,
        the programmed TCP speed), boundary requests above the cap lowered to it. A request the planner
        refuses (PlanningError, e.g. a stop a hair before the end) is retried with 9 KLC knots, then with
        the boundary speeds at 0.9×, 0.5× and 0 (the chain then lowers the junctions) before it is a
        MotionError."""
        cap = p.sd_cap
        sd0, sdf = min(sd0, cap), min(sdf, cap)
        fraction = p.fraction if p.fraction < 1.0 else 1.0
        try:
            for factor, knots in _RETRIES:
                if self._plan_limit is not None and self.plans_made >= self._plan_limit:
                    raise _BudgetSpent(f"the online replan budget of {_REPLAN_BUDGET} plans is spent")
                try:
                    self.plans_made += 1  # every request run counts (the replan event, the budget), refused ones too
                    planner = self._planners.get((fraction, knots))
                    if planner is None:
                        planner = self._planner(fraction, knots)
                    plan = mp._plan_piece(planner, p.path, sd0 * factor, sdf * factor, sd_max=cap)
                    self.dt_count += int(plan.dynamics_evaluations)  # (a PlanningError inside carries no count)
                    check_boundaries(plan)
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


    def resolve(self, move) -> _Move:
        """The raw segment of the next move (from the previous target); MotionError naming the move."""
        if not isinstance(move, MOVES):
            raise MotionError(f"move {self.n_moves}: expected MoveJ, MoveL, MoveC or Wait, got {type(move).__name__}")
        index = self.n_moves
        label = _label(index, move.name)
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
                if after is not None:  # (the same segment from the previous line's end pose as floats)
                    raw = CartesianLine._lazy_after(robot, end, X_to, q_from, opts, self._line_ctx)
                else:
                    raw = CartesianLine._lazy(robot, X_from, X_to, q_from, opts, self._line_ctx)
                self._line_ctx = raw._ctx
            else:
                raw = CartesianArc(robot, X_from, move.via, X_to, q_from, check_points=_CHECK_POINTS, lazy_check=True)
        except ZeroLengthPathError:  # below the Cartesian floor (sigma < 1e-9): an empty move
            if X_from is None:
                X_from = after._poses(_S_END)[0]
            if q_to is None:
                q_to = self._target_ik(X_to, q_from, label)
            return _empty(index, move, q_from, q_to, X_from, X_to)
        except PitomError as exc:
            if q_to is None:  # the target itself first: unreachable, or outside the joint range
                self._target_ik(X_to, q_from, label)
            raise MotionError(f"{label}: the path to the target cannot be followed: {exc}") from exc
        q_end = raw.q_end
        if q_to is None:
            self._check_target_range(q_end, label)
        if joint_target and np.abs(q_end - q_to).max() > 1e-6:
            raise MotionError(f"{label}: the Cartesian path ends on another IK branch than the joint target "
                              f"(|Δq| = {np.abs(q_end - q_to).max():.3g} rad); give the target as a pose or use MoveJ")
        if (type(raw) in _CART or isinstance(raw, CartesianSegment)) and not raw.dense_checked:
            self.pending.append((raw, index))
        return _Move(index, move, q_from, q_end, raw)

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
        p.klc0, p.klc1 = _klc(ends_l[1], qd), _klc(ends_l[3], qd)
        p.sd_cap = math.inf
        if p.tcp_speed is not None:
            if type(path) in _CART or isinstance(path, CartesianSegment):
                L = path.translation_length
                if L > 1e-12:
                    p.sd_cap = p.tcp_speed / L * (1.0 - _CAP_MARGIN)
            else:
                L = self._max_tcp_rate(path)
                if L > 1e-12:
                    p.sd_cap = p.tcp_speed / L * (1.0 - _JOINT_CAP_MARGIN)
        best = min(p.sd_cap, max(p.klc0, p.klc1))
        if best < _SD_FLOOR:  # the planner's resolution in s: its ramps would be shorter than ~1e-14
            what = (f"TCP speed {p.tcp_speed:.3g} m/s" if p.tcp_speed is not None and p.sd_cap <= max(p.klc0, p.klc1)
                    else f"speed fraction {p.fraction:.3g}")
            raise MotionError(f"{_label(p.move_index, self._name(p.move_index))}: the {what} gives a path speed of at "
                              f"most {best:.3g} 1/s on its {p.kind} piece, below the floor {_SD_FLOOR:g} 1/s (the "
                              f"piece would take more than 1e6 s); program at least {_SD_FLOOR / best:.3g} times "
                              "that speed")

def check_boundaries(plan):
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
    for t, want, where in ((0.0, sd0, "start"), (plan.duration, sdf, "end")):
        # ṡ(t) of at_time, for one t in [0, duration]
        if t <= t_a:
            got = sd0 + a1 * t
        elif t <= t_c:
            got = v
        else:
            got = v + a2 * (t - t_c)
        got = max(got, 0.0)
        if t_f > t_c and t >= t_f:
            got = sdf
        if not abs(got - want) <= 1e-10 * max(1.0, abs(want)):  # (a NaN on either side is a miss too)
            raise PlanningError(f"the plan's time law misses its {where} speed (ṡ = {got!r}, reported {want!r} 1/s)")




plan = _Ref._plan
#: the MotionPlanner methods this task changed, as they were (bench_arrival_pairs.py 'all', the tests)
METHODS = {name: getattr(_Ref, name) for name in ("_plan", "resolve", "_prepare")}
