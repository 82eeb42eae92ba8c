"""Defects a user trial found in the program stage and the job (2026-12-24, usertrial2), each failing before its fix."""

from __future__ import annotations

import pytest

from pitom.program import ProgramError
from pitom.program import parse_program

_CALLED_TWICE = """MODULE M
 CONST robtarget p1 := [[696.3, -150.05, 657.48], [0.707107, 0, 0.707107, 0]];
 PROC main()
  VAR num j := 1;
  a;
  a;
 ENDPROC
 PROC a()
  VAR num k := 3;
  MoveJ p1, v100, fine, tool0;
  WaitTime k;
 ENDPROC
ENDMODULE"""


def test_a_proc_with_routine_data_runs_at_every_call():
    # RAPID creates a routine's data at each call: before, the second call was "'k' is declared twice"
    prog = parse_program(_CALLED_TWICE, "x.mod")
    assert [i.kind for i in prog.instructions] == ["MoveJ", "WaitTime", "MoveJ", "WaitTime"]
    assert [i.duration for i in prog.instructions if i.kind == "WaitTime"] == [3.0, 3.0]


def test_routine_data_twice_in_one_routine_is_still_refused():
    with pytest.raises(ProgramError, match=r"x\.mod:10:3: 'k' is declared twice"):
        parse_program(_CALLED_TWICE.replace("VAR num k := 3;", "VAR num k := 3;\n  VAR num k := 4;"), "x.mod")


def test_a_routine_sees_the_module_data_not_its_callers():
    # j is main's routine data: a PROC called from main does not see it (nor does main see a's k afterwards)
    with pytest.raises(ProgramError, match=r"x\.mod:11:12: WaitTime .*'j'"):
        parse_program(_CALLED_TWICE.replace("WaitTime k;", "WaitTime j;"), "x.mod")
    with pytest.raises(ProgramError, match=r"WaitTime .*'k'"):
        parse_program(_CALLED_TWICE.replace("  a;\n ENDPROC", "  a;\n  WaitTime k;\n ENDPROC", 1), "x.mod")
