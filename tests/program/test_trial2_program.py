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


# ---------------------------------------------------------------- D2: speeddata's v_ori
import math  # noqa: E402

import numpy as np  # noqa: E402

import pitom  # noqa: E402
from pitom.program.compile import compile_program  # noqa: E402

_TURN = """VAR speeddata slow := [5, 10, 0, 0];
MoveJ [[596.3, -150.05, 657.48], [0.5, 0.5, 0.5, 0.5]], slow, fine, tool0;
"""


def test_movej_turning_in_place_is_slowed_by_v_ori():
    # puma560's home TCP: a 90° turn of the tool in place. Before, 100 % of the joint speed limits (v_ori unread)
    robot = pitom.load_robot("puma560")
    c = compile_program(parse_program(_TURN, "r.mod"), robot)
    (m,) = c.moves
    q0, q1 = np.asarray(robot.configuration("home")), c.q_targets[0]
    t_full = float(np.max(np.abs(q1 - q0) / robot.limits.qd_max))
    assert m.kind == "joint" and m.speed == pytest.approx(math.radians(10.0) * t_full / (math.pi / 2), rel=1e-6)
    assert m.speed < 0.05
    # the v_ori of a named speed (500 deg/s) does not bind this move: full joint speed as before
    fast = compile_program(parse_program(_TURN.replace("slow, fine", "v100, fine"), "r.mod"), robot)
    assert fast.moves[0].speed == pytest.approx(min(1.0, math.radians(500.0) * t_full / (math.pi / 2)), rel=1e-6)


def test_movel_v_ori_lowers_the_tcp_speed_where_the_turn_takes_longer():
    robot = pitom.load_robot("puma560")
    text = ("VAR speeddata slow := [50, 10, 0, 0];\n"
            "MoveL [[646.3, -150.05, 657.48], [0.5, 0.5, 0.5, 0.5]], slow, fine, tool0;\n")
    c = compile_program(parse_program(text, "r.mod"), robot)
    # 50 mm with a 60° turn (home's tool is [0.707, 0, 0.707, 0]: to [0.5]*4 is 60°) at 10 deg/s: 6 s, not 1 s
    turn = math.degrees(2 * math.acos(min(1.0, abs(0.5 * 0.707107 + 0.5 * 0.707107))))
    assert c.moves[0].speed == pytest.approx(0.05 * 10.0 / turn, rel=1e-4)
    assert any("limits the TCP speed" in n for n in c.notes)
    # a MoveL that turns in place but for 50 µm (the target rounded to 0.01 mm): capped through that tiny TCP speed
    near = compile_program(parse_program(_TURN.replace("MoveJ", "MoveL"), "r.mod"), robot)
    assert near.moves[0].speed < 1e-4 and any("limits the TCP speed" in n for n in near.notes)
    # one that only turns (the exact home TCP): the planner cannot cap a TCP speed that is 0; the note says so
    exact = _TURN.replace("MoveJ", "MoveL").replace("596.3, -150.05, 657.48", "596.30314857, -150.05, 657.47573234")
    only = compile_program(parse_program(exact, "r.mod"), robot)
    assert any("is not applied" in n and "MoveJ" in n for n in only.notes)


# ---------------------------------------------------------------- D10: infinite speeds and NaN zones
@pytest.mark.parametrize("speed, zone, what", [("1e999", "fine", "TCP speed must be finite"),
                                                ("[100, 1e999, 0, 0]", "fine", "is not finite"),  # (lists: refused before too)
                                                ("v100", "[FALSE, 1e999, 0, 0, 0, 0, 0]", "is not finite"),
                                                ("v100", "1e999", "must be finite and >= 0 mm")])
def test_infinite_speeds_and_zones_are_refused_at_their_line(speed, zone, what):
    text = f"MoveL [[646.3, -150.05, 657.48], [0.707107, 0, 0.707107, 0]], {speed}, {zone}, tool0;\n"
    with pytest.raises(ProgramError, match=r"x\.mod:1:") as exc:
        parse_program(text, "x.mod")
    assert what in str(exc.value)


# ---------------------------------------------------------------- D15: program documents
from pitom.program import program_from_json, program_from_toml  # noqa: E402

_DOC_MOVE = '[[moves]]\ninstr = "MoveL"\nto = [[646.3, -150.05, 657.48], [0.707107, 0, 0.707107, 0]]\nspeed = 100\nzone = "fine"\n'


def test_a_huge_json_integer_is_a_program_error():
    # before: an untyped OverflowError from float()
    text = ('{"moves": [{"instr": "MoveL", "to": [[646.3, -150.05, 657.48], [0.707107, 0, 0.707107, 0]], '
            '"speed": 1' + "0" * 400 + ', "zone": "fine"}]}')
    with pytest.raises(ProgramError, match=r"moves\[0\]\.speed.*too large"):
        program_from_json(text, "p.json")


@pytest.mark.parametrize("meta, what", [('nme = "x"', "unknown key 'nme'"), ("name = 5", "non-empty string"),
                                        ('name = ""', "non-empty string")])
def test_the_program_table_is_checked(meta, what):
    # before: a typo'd key was ignored and name = 5 accepted (docs/programs.md: unknown keys are errors)
    with pytest.raises(ProgramError, match=what):
        program_from_toml(f"[program]\n{meta}\n" + _DOC_MOVE, "p.toml")
    assert program_from_toml('[program]\nname = "cell"\n' + _DOC_MOVE, "p.toml").name == "cell"


# ---------------------------------------------------------------- Q7: PROCs expanding exponentially
def test_a_program_expanding_beyond_the_instruction_limit_is_refused():
    from pitom.program.rapid import MAX_INSTRUCTIONS

    procs = "".join(f" PROC p{k}()\n  p{k + 1};\n  p{k + 1};\n ENDPROC\n" for k in range(16))
    text = ("MODULE M\n CONST robtarget a := [[646.3, -150.05, 657.48], [0.707107, 0, 0.707107, 0]];\n"
            " PROC main()\n  p0;\n ENDPROC\n" + procs + " PROC p16()\n  MoveL a, v100, fine, tool0;\n ENDPROC\nENDMODULE")
    with pytest.raises(ProgramError, match=f"more than {MAX_INSTRUCTIONS} PROC calls"):
        parse_program(text, "x.mod")  # 2^16 = 65,536 moves before: parsed, then planned for minutes
    # a PROC of many moves called a few times: the instruction count's own limit
    body = "  MoveL a, v100, fine, tool0;\n" * 4000
    many = ("MODULE M\n CONST robtarget a := [[646.3, -150.05, 657.48], [0.707107, 0, 0.707107, 0]];\n"
            " PROC main()\n  b;\n  b;\n  b;\n ENDPROC\n PROC b()\n" + body + " ENDPROC\nENDMODULE")
    with pytest.raises(ProgramError, match=f"more than {MAX_INSTRUCTIONS} instructions"):
        parse_program(many, "x.mod")


# ---------------------------------------------------------------- D16: strings and bools are not frequencies
@pytest.mark.parametrize("bad", ["10", True, b"10"])
def test_shapers_refuse_strings_and_bools_as_frequencies(bad):
    from pitom.shaping import Ei, ShapingError, Zv, Zvd, ZvSma

    for cls in (Zv, Zvd, Ei, ZvSma):
        with pytest.raises(ShapingError, match="must be a number"):
            cls(0.002, bad)
    assert Zv(0.002, np.float32(10.0)).delay == Zv(0.002, 10).delay  # numpy reals stay accepted


def test_the_scurve_refuses_a_string_mode_frequency():
    from pitom.errors import PlanningError
    from pitom.path import JointLine
    from pitom.planning import plan_scurve

    robot = pitom.load_robot("planar2")
    path = JointLine([0.3, 0.5], [0.9, -0.2], robot=robot)
    assert plan_scurve(robot, path, first_mode_hz=10.0).duration > 0
    for bad in ("10", True):
        with pytest.raises(PlanningError, match="first_mode_hz"):
            plan_scurve(robot, path, first_mode_hz=bad)


# ---------------------------------------------------------------- review22 (the review of these fixes)
def test_proc_calls_that_emit_nothing_are_bounded_too():
    # review22 F2: a call tree of PROCs without moves was walked completely (3^21 calls: hours)
    from pitom.program.rapid import MAX_INSTRUCTIONS

    procs = "".join(f" PROC p{k}()\n  p{k + 1};\n  p{k + 1};\n  p{k + 1};\n ENDPROC\n" for k in range(12))
    text = ("MODULE M\n CONST robtarget a := [[646.3, -150.05, 657.48], [0.707107, 0, 0.707107, 0]];\n"
            " PROC main()\n  MoveL a, v100, fine, tool0;\n  p0;\n ENDPROC\n" + procs
            + " PROC p12()\n  ConfL \\Off;\n ENDPROC\nENDMODULE")
    with pytest.raises(ProgramError, match=f"more than {MAX_INSTRUCTIONS} PROC calls"):
        parse_program(text, "x.mod")


def test_a_document_of_too_many_moves_is_refused():
    from pitom.program.rapid import MAX_INSTRUCTIONS

    with pytest.raises(ProgramError, match=f"more than {MAX_INSTRUCTIONS}"):
        program_from_toml(_DOC_MOVE * (MAX_INSTRUCTIONS + 1), "p.toml")


def test_the_same_orientation_is_no_turn_and_makes_no_note():
    # review22 F3: acos((tr R − 1)/2) gave ≈ 1e-8 rad for equal orientations (fk/IK rounding), above the 1e-9 test:
    # a spurious "the TCP does not move … turns 0.0°" note on a MoveL to the target a MoveJ reached
    robot = pitom.load_robot("puma560")
    rng = np.random.default_rng(0)
    spurious = 0
    for _ in range(40):
        p = np.array([596.3, -150.05, 657.48]) + rng.uniform(-60, 60, 3)
        t = f"[[{p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}], [0.707107, 0, 0.707107, 0]]"
        c = compile_program(parse_program(f"MoveJ {t}, v100, fine, tool0;\nMoveL {t}, v100, fine, tool0;\n", "e.mod"),
                            robot)
        spurious += any("reorientation" in n for n in c.notes)
    assert spurious == 0


def test_a_movej_too_fast_for_the_joints_is_noted_with_a_turn_too():
    # review22 F4: where v_ori lowered the fraction but it stayed above 1, the clamp to full joint speed was silent
    robot = pitom.load_robot("puma560")
    text = "MoveJ [[646.3, -100.05, 600.48], [0.5, 0.5, 0.5, 0.5]], v7000, fine, tool0;\n"
    c = compile_program(parse_program(text, "f.mod"), robot)
    assert c.moves[0].speed == 1.0 and any("asks more than the joint speed limits" in n for n in c.notes)


def test_the_turn_is_the_rotation_angle():
    from pitom.program.compile import _turn
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(1)
    for _ in range(200):
        R0, R1 = Rotation.random(random_state=rng), Rotation.random(random_state=rng)
        X0, X1 = np.eye(4), np.eye(4)
        X0[:3, :3], X1[:3, :3] = R0.as_matrix(), R1.as_matrix()
        assert _turn(X0, X1) == pytest.approx((R0.inv() * R1).magnitude(), abs=1e-12)
    assert _turn(np.eye(4), np.eye(4)) == 0.0


def test_v_ori_does_not_limit_a_position_only_arm():
    # review22: on planar2 the tool's rotation is whatever the joints make (the program's orientation is ignored)
    robot = pitom.load_robot("planar2")
    text = ("VAR speeddata slow := [100, 1, 0, 0];\n"
            "MoveJ [[600, 900, 0], [1, 0, 0, 0]], slow, fine, tool0;\n"
            "MoveL [[700, 900, 0], [1, 0, 0, 0]], slow, fine, tool0;\n")
    c = compile_program(parse_program(text, "p2.mod"), robot)
    fast = compile_program(parse_program(text.replace("[100, 1, 0, 0]", "[100, 500, 0, 0]"), "p2.mod"), robot)
    assert [m.speed for m in c.moves] == [m.speed for m in fast.moves]
    assert not any("reorientation" in n for n in c.notes)
