"""Issue 11 leftovers, item 1: after ``pitom.motion.warm_up(robot)`` (what ``Executor(..., warm=True)``, the default,
runs) no arrival loads a kernel.

A numba kernel cached on disk is loaded the first time a process calls it; a load (or a compile) adds a signature to
its dispatcher, a call of a loaded one does not. ``loaded_kernels()`` counts the signatures of every module-level
dispatcher of pitom, so the difference of two counts around the arrivals of a program names the kernels loaded
inside them. Each case runs in a fresh process (this one has loaded everything its earlier tests reached): without a
warm-up the same program loads kernels inside its arrivals (the check can fail), after it none. The program is not
the warm-up's own: lines, arcs and joint moves of motion_support and of the thesis' J–L–L program, streamed to an
Executor while the robot moves, then planned look-ahead by plan_motion."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import pitom
import pitom.motion.warm as warm_mod
from pitom.errors import MotionError
from pitom.motion import Executor, warm_up

from motion_support import puma_program, robot, thesis_jll

_CHILD = r'''
import json, sys
sys.path.insert(0, {here!r})
import numpy as np
import pitom
from pitom.motion import Executor, MoveL, MoveC, MoveJ, plan_motion, warm_up
from pitom.motion.warm import loaded_kernels
from motion_support import puma_program, thesis_jll

name, warm = sys.argv[1], sys.argv[2] == "1"
r = pitom.load_robot(name)
if name == "puma560":
    programs = [puma_program(0.5)[1:], thesis_jll(0.5)[1:]]
else:  # planar2: a line, an arc, a joint move and a line back, at the poses its joints make
    q0 = np.array(r.configurations["start"])
    qs = [q0 + d for d in ([0.1, -0.1], [0.2, 0.05], [0.05, 0.2], [-0.1, 0.1], [0.0, -0.05])]
    X = [np.asarray(r.fk(q)) for q in qs]
    programs = [(q0, [MoveL(X[0], 0.4, zone=0.01), MoveC(X[1][:3, 3], X[2], 0.4, zone=0.01),
                      MoveJ(qs[3], 0.5, zone=0.02), MoveL(X[4], 0.4, zone=0.01), MoveJ(q0, 0.5)])]
report = warm_up(r, programs[0][0]) if warm else None  # (what Executor(r, q0) runs)
before = loaded_kernels()
blended = 0
for q0, moves in programs:
    ex = Executor(r, q0, warm=False)
    for mv in moves:
        ex.submit(mv)
        for _ in range(8):
            ex.step()
    while not ex.done:
        ex.step()
    blended += sum(1 for e in ex.events if e.kind == "replan" and e.detail["blended"])
    plan_motion(r, q0, moves)
after = loaded_kernels()
print("RESULT " + json.dumps({{"loaded": {{k: n - before.get(k, 0) for k, n in after.items() if n != before.get(k, 0)}},
                              "blended": blended, "report": None if report is None else
                              {{k: v for k, v in report.items() if k in ("blended", "start", "error", "kernels_loaded")}}}}))
'''


def _fresh(name, warm):
    code = _CHILD.format(here=str(Path(__file__).resolve().parent))
    out = subprocess.run([sys.executable, "-c", code, name, "1" if warm else "0"], capture_output=True, text=True,
                         check=True).stdout
    return json.loads(next(x for x in out.splitlines() if x.startswith("RESULT "))[7:])


@pytest.mark.parametrize("name", ["puma560", "planar2"])
def test_no_kernel_loads_inside_arrivals_after_the_warm_up(name):
    cold = _fresh(name, warm=False)
    assert cold["loaded"], "the program loads no kernel even without a warm-up: the check would not see one"
    warmed = _fresh(name, warm=True)
    assert warmed["report"]["start"] is not None and warmed["report"]["error"] is None
    assert warmed["report"]["blended"] >= 8  # the warm program's corners (10 on both robots, one puma fallback)
    assert warmed["blended"] == cold["blended"] >= 3  # (the same programs, blended as without the warm-up)
    assert warmed["loaded"] == {}


def test_the_warm_up_runs_once_per_robot_kind(monkeypatch):
    calls = []
    run = warm_mod._run
    monkeypatch.setattr(warm_mod, "_run", lambda *a, **k: calls.append(a[0].name) or run(*a, **k))
    monkeypatch.setattr(warm_mod, "_DONE", {})
    r = robot("planar2")
    first = warm_up(r, r.configurations["start"])
    assert calls == ["planar2"] and first["memo"] is False and first["start"] is not None
    again = pitom.load_robot("planar2")  # another robot of the same kind
    Executor(again, again.configurations["start"])
    Executor(r, r.configurations["start"], warm=True)
    second = warm_up(again)
    assert calls == ["planar2"] and second["memo"] is True
    assert {k: v for k, v in second.items() if k != "memo"} == {k: v for k, v in first.items() if k != "memo"}
    second["blended"] = -1  # (a copy: the memo keeps its own)
    assert warm_up(r)["blended"] == first["blended"]
    warm_up(r, force=True)
    assert calls == ["planar2", "planar2"]
    Executor(r, r.configurations["start"], warm=False)
    assert len(calls) == 2


def _samples(r, q0, moves, warm):
    ex = Executor(r, q0, warm=warm)
    out = []
    for mv in moves:
        ex.submit(mv)
        for _ in range(10):
            out.append(np.concatenate(ex.step()))
    while not ex.done:
        out.append(np.concatenate(ex.step()))
    return np.array(out), ex.events


def test_the_warm_up_leaves_the_samples_unchanged(monkeypatch):
    """The warm-up plans on the robot (its IK solver and planner caches are filled) and nothing else: a fresh robot
    streamed with and without it gives the same floats and events."""
    monkeypatch.setattr(warm_mod, "_DONE", {})
    _, q0, moves = puma_program(0.5)
    a, ev_a = _samples(pitom.load_robot("puma560"), q0, moves, warm=True)
    b, ev_b = _samples(pitom.load_robot("puma560"), q0, moves, warm=False)
    assert a.shape == b.shape and np.array_equal(a, b)
    strip = [(e.kind, e.move_index, e.t, {k: v for k, v in e.detail.items() if k != "planning_time"}) for e in ev_a]
    assert strip == [(e.kind, e.move_index, e.t, {k: v for k, v in e.detail.items() if k != "planning_time"})
                     for e in ev_b]


def test_bad_warm_arguments_are_typed():
    r = robot("planar2")
    with pytest.raises(MotionError, match="warm must be True or False"):
        Executor(r, r.configurations["start"], warm="yes")
    with pytest.raises(MotionError, match="warm_up: robot must be a pitom Robot"):
        warm_up("planar2")
    _, q0, _ = thesis_jll(0.5)
    assert warm_mod.robot_kind(robot("puma560")) == ("puma560", 6, "auto", "opw")
