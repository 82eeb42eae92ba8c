"""A warm-up of the motion stage's compiled kernels, so a process's first arrivals cost what the later ones do.

pitom's kernels are numba functions cached on disk (``cache=True``). A process loads each one from that cache the first
time it is called — 1 to 100 ms a kernel (``_pathc.cartesian_points`` 25–40 ms, ``_dense.guarantee_round`` 60–110 ms;
on an empty cache the first call compiles it: seconds). Without a warm-up those loads land inside the first arrivals
of an :class:`~pitom.motion.Executor` (``submit``), i.e. inside the 2 ms cycle of a real-time user.
:func:`warm_up` plans a small program of the robot's kind once per process, through the same code an arrival runs,
so every kernel an arrival reaches is loaded before the first ``submit``. ``Executor(..., warm=True)`` (the default)
calls it. See docs/motion.md section 4.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from ..errors import MotionError, PitomError
from .moves import MoveC, MoveJ, MoveL, Wait

#: The warm-ups run so far in this process, by robot kind (:func:`robot_kind`): each its report (a dict).
_DONE: dict = {}

#: The warm program's targets: TCP positions (a, b) · _SIDE [m] in the plane the TCP moves in at the start (its two
#: main directions u, v), as (kind, target, via) — a square of lines, two arcs, joint moves and arcs between them
#: (corners of 14° to 110°), each corner blended with a zone of _ZONE [m].
_SIDE = 0.04
_ZONE = 0.01
_TARGETS = (("L", (1.0, 0.0), None), ("L", (1.0, 1.0), None), ("C", (0.0, 1.0), (0.5, 1.4)),
            ("C", (0.0, 0.0), (-0.4, 0.5)), ("L", (1.0, -0.5), None), ("J", (1.3, 0.3), None), ("J", (0.6, 0.8), None),
            ("L", (0.0, 0.3), None), ("J", (0.5, -0.3), None), ("C", (0.8, 0.7), (1.0, 0.1)), ("J", (0.2, 0.5), None))
_TURN = 0.1  # [rad] the tool's turn about u × v on the lines (a 6-axis arm: the transitions' superposed orientation)


def robot_kind(robot) -> tuple:
    """What decides which kernels an arrival of ``robot`` reaches: (name, dof, kernel backend, IK solver kind). Two
    robots of one kind (the same file loaded twice) share a warm-up (:func:`warm_up`'s per-process memo)."""
    from ..robot.ik import solver_for

    try:
        solver = solver_for(robot).kind
    except PitomError:
        solver = None
    backend = getattr(robot, "kernel_backend", None)
    return (getattr(robot, "name", type(robot).__name__), int(robot.dof), getattr(backend, "value", backend), solver)


def loaded_kernels() -> dict:
    """{qualified name: number of loaded signatures} of every module-level numba dispatcher of pitom's imported
    modules: a kernel loaded from numba's cache (or compiled) adds a signature; a call of a loaded one does not. The
    difference of two snapshots names the kernels a call loaded (tests/motion/test_warm_up.py)."""
    try:
        from numba.core.dispatcher import Dispatcher
    except ImportError:  # (numba is a dependency; without it nothing is compiled)
        return {}
    out = {}
    for name, mod in list(sys.modules.items()):
        if mod is None or not (name == "pitom" or name.startswith("pitom.")):
            continue
        for attr, value in list(vars(mod).items()):
            if isinstance(value, Dispatcher):
                out[f"{name}.{attr}"] = len(value.overloads)
    return out


def _program(robot, q0):
    """The warm program from q0: every move kind and every corner kind an arrival blends — L–L (the arc), L–C, C–C,
    C–L (TCP Béziers), L–J, J–J, J–L, J–C, C–J (joint Béziers) — with zones, then a fine point, a Wait and a move from
    rest. The targets (``_TARGETS``) lie in the plane of the two main directions of the TCP's motion at q0 (the
    translational Jacobian's first two singular vectors), the tool turned by ±``_TURN`` about its normal on the lines;
    each is solved by the IK branch nearest the previous target (PathError where it is out of reach: the caller tries
    another start) and given as the pose its joints make (a position-only arm, planar2, has no orientation to ignore)."""
    from ..robot.ik import ik, rotation_exp

    X0 = np.asarray(robot.fk(q0), dtype=float)
    J = np.asarray(robot.jacobian(q0), dtype=float).reshape(6, robot.dof)  # (a 1-axis robot's comes as (6,))
    U = np.linalg.svd(J[:3, :])[0]  # the TCP's translational Jacobian
    u, v = U[:, 0], U[:, 1]
    n = np.cross(u, v)

    def at(ab, turn=0.0):
        X = X0.copy()
        X[:3, 3] = X0[:3, 3] + _SIDE * (ab[0] * u + ab[1] * v)
        X[:3, :3] = rotation_exp(turn * n) @ X0[:3, :3]
        return X

    moves, q_prev = [], np.array(q0, dtype=float)
    for k, (kind, ab, via) in enumerate(_TARGETS):
        q = ik(robot, at(ab, _TURN * (-1) ** k if kind == "L" else 0.0), q_prev)
        pose = np.asarray(robot.fk(q), dtype=float)
        name = f"warm {k + 1} {kind}"
        if kind == "L":
            moves.append(MoveL(pose, 0.3, zone=_ZONE, name=name))
        elif kind == "C":
            moves.append(MoveC(at(via)[:3, 3], pose, 0.3, zone=_ZONE, name=name))
        else:
            moves.append(MoveJ(q, 0.5, zone=_ZONE, name=name))
        q_prev = q
    moves[-1] = MoveJ(q_prev, 0.5, zone=0.0, name=moves[-1].name)  # (the last: a fine point)
    moves += [Wait(0.01, name="warm wait"), MoveJ(q0, 0.5, zone=0.0, name="warm back")]
    return moves


def _starts(robot, q_start=None):
    """Start configurations to try: ``q_start`` (the Executor's own), the robot's named configurations (puma560's
    ``qn`` and planar2's ``start`` first: off the singularities of ``zero``/``home``), the middle of the joint range,
    then each of them turned by ±0.3 rad per joint (off a wrist or elbow singularity: heavy6's named ones all are)."""
    configs = dict(getattr(robot, "configurations", {}) or {})
    order = sorted(configs, key=lambda k: (k not in ("qn", "start"), k in ("zero", "home")))
    out = [] if q_start is None else [np.array(q_start, dtype=float).reshape(robot.dof)]
    out += [np.array(configs[k], dtype=float) for k in order]
    lim = getattr(robot, "limits", None)
    lo, hi = getattr(lim, "q_min", None), getattr(lim, "q_max", None)
    if lo is not None and hi is not None:
        mid = 0.5 * (np.asarray(lo, dtype=float) + np.asarray(hi, dtype=float))
        if np.all(np.isfinite(mid)):
            out.append(mid)
    turn = 0.3 * np.where(np.arange(robot.dof) % 2 == 0, 1.0, -1.0)
    out += [q + turn for q in out]
    unique = []
    for q in out:
        if not any(q.shape == u.shape and np.array_equal(q, u) for u in unique):
            unique.append(q)
    return unique


def _run(robot, q0, steps_between):
    """The warm program through an Executor (moves arriving while the robot moves: the three plans of Section 5.5,
    the lazy dense checks in step, the one-time sample route, the array route of at_time and tcp): the number of
    blended arrivals. (Not through plan_motion too: its look-ahead reaches no kernel the arrivals do not, on puma560
    and planar2, and cost 65 ms more.)"""
    from .executor import Executor

    moves = _program(robot, q0)
    ex = Executor(robot, q0, warm=False)
    for mv in moves:
        ex.submit(mv)
        for _ in range(steps_between):
            ex.step()
    while ex._planner.pending:  # the lazy dense checks, in step as the Executor runs them
        ex.step()
    traj = ex.trajectory()
    for seg in traj.segments:  # every piece's one-time sample (Executor.step's route) and the array route
        tm = 0.5 * (seg.t_start + seg.t_end)
        traj.at_time(float(tm))
        traj.at_time(np.array([seg.t_start, tm, seg.t_end]))
    traj.tcp(np.array([0.0, traj.duration]))
    return sum(1 for e in ex.events if e.kind == "replan" and e.detail.get("blended"))


def warm_up(robot, q_start=None, *, force: bool = False) -> dict:
    """Load (or, on an empty numba cache, compile) every kernel an arrival of ``robot`` reaches, once per process and
    robot kind (:func:`robot_kind`): a second call for the same kind returns the first call's report at once
    (``force=True`` runs it again).

    It plans a small internal program (:func:`_program`: MoveL, MoveC, MoveJ, a Wait; the corners L–L, L–C, C–C, C–L,
    L–J, J–J, J–L, J–C, C–J blended with 10 mm zones) from ``q_start`` (the Executor passes its own), else from the
    robot's first named configuration where it plans (puma560: ``qn``; planar2: ``start``; :func:`_starts`), streamed through a throwaway :class:`~pitom.motion.Executor` — moves
    arriving while the robot moves, the lazy dense checks of its steps, the samples (plan_motion's look-ahead
    reaches the same kernels). Nothing of it is kept but the robot's own caches (its IK solver, its planner),
    which the later plans build too: the samples of a later Executor are the same floats with or without it
    (benchmarks/executor_samples_hash.py).

    Returns a report (a dict, a copy): ``kind``, ``cpu_time`` [s] (this thread's), ``kernels_loaded`` (how many
    signatures were loaded or compiled), ``blended`` (the blended arrivals of the warm program), ``start`` (the
    start configuration used, None if none planned), ``memo`` (True when this call ran nothing). A robot on which
    no start plans (a program it cannot follow anywhere tried) is not an error — the warm-up is then partial
    (``start`` None, ``error`` the last error's message) and the kernels not reached load in the first arrivals as
    without a warm-up."""
    if not (hasattr(robot, "dof") and hasattr(robot, "limits") and hasattr(robot, "fk")):
        raise MotionError(f"warm_up: robot must be a pitom Robot, got {type(robot).__name__}")
    kind = robot_kind(robot)
    if not force and kind in _DONE:
        return {**_DONE[kind], "memo": True}
    before = loaded_kernels()
    c0 = time.thread_time()
    report = {"kind": kind, "start": None, "blended": 0, "error": None}
    try:
        starts = _starts(robot, q_start)
    except (TypeError, ValueError):  # (a q_start the Executor's planner would refuse: the named ones)
        starts = _starts(robot)
    for q0 in starts:
        try:
            report["blended"] = _run(robot, q0, steps_between=6)
        except PitomError as exc:  # (this start does not take the program: the next one)
            report["error"] = f"{type(exc).__name__}: {exc}"
            continue
        report["start"], report["error"] = tuple(float(x) for x in q0), None
        break
    after = loaded_kernels()
    report["cpu_time"] = time.thread_time() - c0
    report["kernels_loaded"] = sum(n - before.get(k, 0) for k, n in after.items())
    report["memo"] = False
    _DONE[kind] = report
    return dict(report)
