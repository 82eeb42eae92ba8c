"""Every instruction kind through the job: MoveAbsJ, MoveL, WaitTime, MoveC; the record names the
program's lines for the planner's segments and events."""

import pytest

import pitom
from pitom.job import RunOptions, run_job
from pitom.job.record import build_record
from pitom.program import parse_program

SRC = """MODULE m
CONST jointtarget j0 := [0, 45, -180, 0, 45, 0];
CONST robtarget a := [[596.3, -150.05, 617.48], [0.707107, 0, 0.707107, 0]];
CONST robtarget via := [[596.3, -130.05, 597.48], [0.707107, 0, 0.707107, 0]];
CONST robtarget b := [[596.3, -110.05, 617.48], [0.707107, 0, 0.707107, 0]];
PROC main()
  MoveAbsJ j0, v500, fine, tool0;
  MoveL a, v200, fine, tool0;
  WaitTime 0.2;
  MoveC via, b, v200, fine, tool0;
ENDPROC
ENDMODULE"""


def test_all_instruction_kinds_run_and_the_record_names_their_lines():
    robot = pitom.load_robot("puma560")
    res = run_job(parse_program(SRC, "c.mod"), robot, RunOptions(schemes=("conventional",)))
    (run,) = res.runs
    (case,) = run.cases
    assert case.completed
    rec = build_record(res, program_arg="c.mod", robot_arg="puma560", version=pitom.__version__)
    segs = rec["runs"][0]["segments"]
    assert [(s["kind"], s["move"], s["line"]) for s in segs] == [
        ("line", "MoveL a", 8), ("wait", "WaitTime 0.2", 9), ("arc", "MoveC b", 10)]
    wait = segs[1]
    assert wait["t_end_s"] - wait["t_start_s"] == pytest.approx(0.2, abs=1e-9)
    # the MoveAbsJ to the start pose is empty, and said so
    assert [(e["kind"], e["move"]) for e in rec["runs"][0]["events"]] == [("empty_move", "MoveAbsJ j0")]
    # the arc's mid point (the via) is on the planned path: the planned TCP passes within 0.1 mm of it
    import numpy as np

    d = np.min(np.linalg.norm(run.planned_tcp - np.array([0.5963, -0.13005, 0.59748]), axis=1))
    assert d < 1e-4
