"""The JSON record of a run (``pitom run --json FILE``): every metric, the robot, the options, the
program's sha256 and pitom's version — and the command that reproduces it."""

from __future__ import annotations

import hashlib
import math
import shlex
from pathlib import Path

import numpy as np

from .pipeline import METRICS, JobResult
from .schemes import SCHEMES

SCHEMA = "pitom.run/2"  # 2: "status", a stopped case's cycle_time_s null, the max_sim_time_s option


def _clean(v):
    """JSON-ready: numpy scalars to Python, NaN/inf to None (JSON has no NaN)."""
    if isinstance(v, dict):
        return {str(k): _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, np.ndarray):
        return _clean(v.tolist())
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        f = float(v)
        return f if math.isfinite(f) else None
    return v


def _file_digest(path) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except (OSError, TypeError):
        return None


def _exact(v: float, unit: float = 1.0) -> str:
    """The text of a flag whose value the CLI reads as ``float(text) * unit`` giving back ``v`` (``v`` in SI units; the
    CLI's mm/s and ms have ``unit`` 1e-3): ``:g`` where that reads back as the same float (0.8, 100), else more digits
    (0.123456789: ``:g`` gave 0.123457, another planner limit)."""
    v = float(v)
    x = v / unit
    for text in (f"{x:g}", repr(x), f"{x:.17g}"):
        if float(text) * unit == v:  # (unit 1.0: x is v, and x · 1.0 is x)
            return text
    down, up = math.nextafter(x, -math.inf), math.nextafter(x, math.inf)
    for y in (math.nextafter(down, -math.inf), down, up, math.nextafter(up, math.inf)):  # x's neighbours: the
        if float(repr(y)) * unit == v:  # product with the unit rounds to v from one of them
            return repr(y)
    return repr(x)  # (not reached for the CLI's values: within 2 ulps of x)


def reproduce_command(program_arg: str, robot_arg: str, options) -> str:
    """The ``pitom run`` command line of these options (the speeds in mm/s, the pre-filter in ms)."""
    parts = ["pitom", "run", program_arg, "--robot", robot_arg, "--scheme", ",".join(options.schemes)]
    if options.speeds is not None:
        parts += ["--speeds", ",".join(_exact(v, 1e-3) for v in options.speeds)]
    if options.prefilter is not None:
        parts += ["--prefilter", "auto" if options.prefilter == "auto" else _exact(options.prefilter, 1e-3)]
    parts += ["--torque-scale", _exact(options.torque_scale), "--settle", _exact(options.settle),
              "--following-error", _exact(options.following_error)]
    if options.max_sim_time != type(options).max_sim_time:  # (the dataclass default)
        parts += ["--max-sim-time", _exact(options.max_sim_time)]
    return shlex.join(parts)


def segment_rows(run) -> list[dict]:
    """Per planned segment: kind, the move it belongs to, times [s], the planner's counts, the reference's largest
    TCP speed on the segment [mm/s] (on the run's 1 ms grid, both ends included) and, for a line or an arc, the
    move's programmed TCP speed [mm/s] (the cap the planner keeps: docs/motion.md section 3)."""
    out = []
    ins, moves = run.compiled.instructions, run.compiled.moves
    t, v = run.planned_t, run.planned_tcp_speed
    for seg in run.traj.segments:
        plan = seg.plan
        k = int(seg.move_index)
        on = (t >= seg.t_start) & (t <= seg.t_end)
        programmed = moves[k].speed if seg.kind in ("line", "arc") and 0 <= k < len(moves) else None
        out.append({
            "kind": seg.kind,
            "move": ins[k].what if 0 <= k < len(ins) else str(k),
            "line": ins[k].where.line if 0 <= k < len(ins) else None,
            "t_start_s": float(seg.t_start),
            "t_end_s": float(seg.t_end),
            "tcp_speed_max_mm_s": 1e3 * float(v[on].max()) if on.any() else None,
            "programmed_mm_s": None if programmed is None else 1e3 * float(programmed),
            "dynamics_evaluations": None if plan is None else int(plan.dynamics_evaluations),
            "jacobian_evaluations": None if plan is None else int(plan.jacobian_evaluations),
        })
    return out


def event_rows(run) -> list[dict]:
    ins = run.compiled.instructions
    return [{"kind": e.kind, "move": ins[e.move_index].what if 0 <= e.move_index < len(ins) else str(e.move_index),
             "t_s": float(e.t), "detail": _clean(dict(e.detail))} for e in run.traj.events]


def _program_rec(prog) -> dict:
    return {"name": prog.name, "source": prog.source, "sha256": prog.digest,
            "instructions": [{"where": str(i.where), "what": i.what,
                              "speed_mm_s": None if i.speed is None else 1e3 * i.speed.tcp,
                              "zone_mm": None if i.zone is None else 1e3 * i.zone.radius}
                             for i in prog.instructions]}


def _robot_rec(robot, robot_arg) -> dict:
    return {"name": robot.name, "argument": robot_arg, "dof": robot.dof, "description": robot.description,
            "file": robot.provenance.file, "file_sha256": _file_digest(robot.provenance.file),
            "assumptions": dict(robot.provenance.assumptions)}


def _plan_rec(r) -> dict:
    return {"speed_mm_s": None if r.speed is None else 1e3 * r.speed,
            "planning_time_s": r.planning_time,
            "first_planning_time_s": r.first_planning_time,
            "motion_time_s": float(r.traj.duration),
            "lowest_mode_hz": r.f_n1,
            "segments": segment_rows(r),
            "events": event_rows(r)}


def failure_record(program, robot, options, runs, error: str, *, program_arg: str, robot_arg: str,
                   version: str, wall_time: float = 0.0) -> dict:
    """The record of a run that failed after its planning stage (``pitom run`` writes it to ``--json`` and the report
    folder, so the plans and the error are kept): ``status`` "failed", ``error`` the message, the program, robot and
    options as in :func:`build_record`, ``runs`` the plans at each speed (no cases), ``exit_code`` 2."""
    return _clean({
        "schema": SCHEMA,
        "status": "failed",
        "error": error,
        "pitom_version": version,
        "command": reproduce_command(program_arg, robot_arg, options),
        "program": _program_rec(program),
        "robot": _robot_rec(robot, robot_arg),
        "options": options.as_dict(),
        "notes": list(dict.fromkeys(n for r in runs for n in r.compiled.notes)),
        "runs": [_plan_rec(r) for r in runs],
        "exit_code": 2,
        "wall_time_s": wall_time,
    })


def build_record(result: JobResult, *, program_arg: str, robot_arg: str, version: str) -> dict:
    prog, robot, opts = result.program, result.robot, result.options
    runs = []
    for r in result.runs:
        runs.append({
            **_plan_rec(r),
            "cases": [{
                "scheme": c.scheme.name,
                "label": c.scheme.label,
                "prefilter_ms": [1e3 * c.windows[0], 1e3 * c.windows[1]],
                "completed": c.completed,
                "stop": None if c.completed else {"reason": c.stop_reason, "message": c.stop_message,
                                                  "time_s": c.stop_time},
                "metrics": c.metrics,
                "sim_wall_time_s": c.wall_time,
            } for c in r.cases],
        })
    return _clean({
        "schema": SCHEMA,
        "pitom_version": version,
        "command": reproduce_command(program_arg, robot_arg, opts),
        "status": "completed",
        "program": _program_rec(prog),
        "robot": _robot_rec(robot, robot_arg),
        "options": opts.as_dict(),
        "prefilter": result.prefilter,
        "schemes": {name: SCHEMES[name].label for name in opts.schemes},
        "metric_definitions": {k: {"label": a, "unit": b, "definition": c} for k, (a, b, c) in METRICS.items()},
        "notes": list(result.notes),
        "runs": runs,
        "exit_code": result.exit_code,
        "wall_time_s": result.wall_time,
    })
