"""The RAPID reader and the TOML/JSON reader: what they accept, and the errors naming line:column."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from pitom.errors import PitomError
from pitom.program import ProgramError, load_program, parse_program, program_from_dict, program_from_toml
from pitom.program.model import matrix_quaternion, quaternion_matrix

PASTED = """%%%
  VERSION:1
  LANGUAGE:ENGLISH
%%%
MODULE Cell_1(SYSMODULE)
  ! pasted from a controller
  LOCAL CONST robtarget p10 := [[600,0,500],[0,0,1,0],[0,0,0,1],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]];
  TASK PERS robtarget p20 := [[700,0,500],[0,0,1,0],[-1,0,-1,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  CONST jointtarget jhome := [[0,45,-180,0,45,0],[9E9,9E9,9E9,9E9,9E9,9E9]];
  VAR speeddata vslow := [250, 200, 0, 0];
  CONST zonedata zc := [FALSE, 15, 20, 20, 2, 20, 2];
  PERS tooldata gun := [TRUE, [[0, 0, 120], [1, 0, 0, 0]], [1, [0, 0, 50], [1, 0, 0, 0], 0, 0, 0]];
  PROC main()
    MoveAbsJ jhome, v1000, fine, tool0;
    moveJ p10, v1000, z20, tool0;   ! keywords are case-insensitive
    ConfL \\Off;
    MoveL p20, vslow, zc, gun \\WObj:=wobj0;
    WaitTime 0.25;
    Path_20;
  ENDPROC
  PROC Path_20()
    MoveC p10, p20, v100 \\V:=400, fine, tool0;
  ENDPROC
ENDMODULE
"""


def test_a_pasted_module_is_read_in_si_units():
    p = parse_program(PASTED, "cell.mod")
    kinds = [i.kind for i in p.instructions]
    assert kinds == ["MoveAbsJ", "MoveJ", "MoveL", "WaitTime", "MoveC"]
    absj, j, lin, wait, circ = p.instructions
    np.testing.assert_allclose(absj.target.joints, np.radians([0, 45, -180, 0, 45, 0]))
    assert j.target.position == pytest.approx((0.6, 0.0, 0.5))
    assert j.target.conf == (0, 0, 0, 1) and j.zone.radius == pytest.approx(0.02) and j.speed.tcp == pytest.approx(1.0)
    assert lin.speed.tcp == pytest.approx(0.25) and lin.speed.ori == pytest.approx(math.radians(200))
    assert lin.zone.radius == pytest.approx(0.015) and lin.use_conf is False and j.use_conf is True
    np.testing.assert_allclose(lin.tool.matrix()[:3, 3], [0, 0, 0.12])
    assert wait.duration == 0.25
    assert circ.via.name == "p10" and circ.target.name == "p20" and circ.speed.tcp == pytest.approx(0.4)
    assert circ.where.line == 22  # the instruction inside the called PROC
    assert p.name == "Cell_1" and len(p.digest) == 64


def _err(text):
    with pytest.raises(ProgramError) as exc:
        parse_program(text, "bad.mod")
    return str(exc.value)


@pytest.mark.parametrize("text, where, token", [
    ("MoveL p1 v100, z10, tool0;", "bad.mod:1:10:", "'v100'"),  # a missing comma
    ("CONST robtarget p1 := [[1,2,3],[1,0,0,0]];\nMoveL p1, v100, z10, tool0\n", "bad.mod:2:", "ends too early"),
    ("CONST robtarget p1 := [[1,2,3],[1,0,0,0]];\nMoveL p9, v100, z10, tool0;", "bad.mod:2:7:", "unknown target 'p9'"),
    ("MoveL [[1,2,3],[1,0,0,0]], v123, z10, tool0;", "bad.mod:1:28:", "unknown speeddata 'v123'"),
    ("MoveL [[1,2,3],[1,0,0,0]], v100, z11, tool0;", "bad.mod:1:34:", "unknown zonedata 'z11'"),
    ("MoveL [[1,2,3],[1,0,0,0]], v100, z10, tool7;", "bad.mod:1:39:", "unknown tool 'tool7'"),
    ("  Movx [[1,2,3],[1,0,0,0]], v100, z10, tool0;", "bad.mod:1:3:", "unknown instruction 'Movx'"),
    ("CONST robtarget p := [[1,2,3],[1,0,0,0],[0,0,0,0],[9E9,9E9,0,9E9,9E9,9E9]];", "bad.mod:1:", "eax_c = 0"),
    ("CONST robtarget p := [[1,2,3],[2,0,0,0]];", "bad.mod:1:", "not a unit quaternion"),
    ("CONST robtarget p := [[1,2,3],[1,0,0,0]];\nMoveL p, v100, z10, tool0 \\T:=2;", "bad.mod:2:28:", "\\T"),
    ("CONST robtarget p := [[1,2,3],[1,0,0,0]];\nCONST robtarget P := [[1,2,3],[1,0,0,0]];", "bad.mod:2:", "declared twice"),
    ("CONST string s := 1;", "bad.mod:1:7:", "unknown data type 'string'"),
    ("MODULE m\nPROC other()\nENDPROC\nENDMODULE", "bad.mod:1:1:", "no PROC main()"),
    ("MoveL [[1,2,3],[1,0,0,0]], v100, z10, tool0; @", "bad.mod:1:46:", "'@'"),
])
def test_errors_name_line_column_and_token(text, where, token):
    msg = _err(text)
    assert msg.startswith(where), msg
    assert token in msg, msg
    assert "Traceback" not in msg


def test_the_shipped_program_is_the_chapter5_experiment():
    p = load_program("chapter5")
    assert [i.kind for i in p.instructions] == ["MoveJ", "MoveL", "MoveL"]
    assert [1e3 * i.zone.radius for i in p.instructions] == pytest.approx([20, 20, 0])
    pos = np.array([i.target.position for i in p.instructions])
    import pitom

    home = pitom.load_robot("puma560")
    p0 = home.fk(home.configuration("home"))[:3, 3]
    steps = np.linalg.norm(np.diff(np.vstack([p0, pos]), axis=0), axis=1)
    np.testing.assert_allclose(steps, 0.1, atol=1e-5)  # 100 mm between waypoints


def test_the_same_program_from_toml_and_json():
    doc = {
        "program": {"name": "two"},
        "robtargets": {"p1": {"pos": [600, 0, 500], "quat": [0, 0, 1, 0], "conf": [0, 0, 0, 1]},
                       "p2": [[700, 0, 500], [0, 0, 1, 0]]},
        "jointtargets": {"home": [0, 45, -180, 0, 45, 0]},
        "moves": [{"instr": "MoveAbsJ", "to": "home", "speed": "v1000", "zone": "fine"},
                  {"instr": "MoveJ", "to": "p1", "speed": 1000, "zone": 20},
                  {"instr": "MoveL", "to": "p2", "speed": "v500", "zone": "fine"},
                  {"instr": "WaitTime", "time": 0.5}],
    }
    text = "MODULE two\nCONST robtarget p1 := [[600,0,500],[0,0,1,0],[0,0,0,1],[9E9,9E9,9E9,9E9,9E9,9E9]];\n" \
           "CONST robtarget p2 := [[700,0,500],[0,0,1,0]];\nCONST jointtarget home := [0,45,-180,0,45,0];\n" \
           "PROC main()\nMoveAbsJ home, v1000, fine, tool0;\nMoveJ p1, v1000, z20, tool0;\n" \
           "MoveL p2, v500, fine, tool0;\nWaitTime 0.5;\nENDPROC\nENDMODULE"
    a = program_from_dict(doc)
    b = parse_program(text)
    import tomllib  # noqa: F401  (the TOML reader is tomllib)

    assert [(i.kind, i.target and i.target.name, i.zone and i.zone.radius, i.speed and i.speed.tcp, i.duration)
            for i in a.instructions] == [(i.kind, i.target and i.target.name, i.zone and i.zone.radius,
                                           i.speed and i.speed.tcp, i.duration) for i in b.instructions]
    assert a.instructions[1].target == b.instructions[1].target
    from pitom.program import program_from_json

    assert program_from_json(json.dumps(doc)).instructions == a.instructions
    toml = ('[robtargets]\np1 = { pos = [600, 0, 500], quat = [0, 0, 1, 0] }\n'
            '[[moves]]\ninstr = "MoveL"\nto = "p1"\nspeed = "v100"\nzone = "fine"\n')
    assert program_from_toml(toml).instructions[0].speed.tcp == pytest.approx(0.1)


@pytest.mark.parametrize("doc, where", [
    ({"moves": [{"instr": "MoveL", "to": "nope", "speed": "v100", "zone": "fine"}]}, "moves[0].to"),
    ({"moves": [{"instr": "MoveL", "to": [[1, 2, 3], [1, 0, 0, 0]], "speed": "v100", "zone": "zz"}]}, "moves[0].zone"),
    ({"moves": [{"instr": "Jump", "to": "p"}]}, "moves[0].instr"),
    ({"moves": [{"instr": "MoveL", "to": "p", "sped": 1}]}, "moves[0].sped"),
    ({"robtargets": {"p": {"pos": [1, 2, 3]}}, "moves": []}, "robtargets.p"),
    ({"movs": []}, "movs"),
])
def test_document_errors_name_the_key(doc, where):
    with pytest.raises(ProgramError) as exc:
        program_from_dict(doc, "gen.json")
    assert str(exc.value).startswith(f"gen.json: {where}:"), str(exc.value)


def test_quaternion_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        q *= np.sign(q[0])
        R = quaternion_matrix(q)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(matrix_quaternion(R), q, atol=1e-12)


_ALPHABET = st.sampled_from(list("MoveLJC p1v10z2fine,;[]() :=.\\!-+9E\nABC_0PROCMODULEtool") + [
    "MoveL ", "MoveJ ", "CONST robtarget ", "[[1,2,3],[1,0,0,0]]", "v100", "z10", "tool0", ";\n", "ENDPROC",
    "PROC main()", "MODULE m", "ENDMODULE", "WaitTime ", "\\V:=", "9E+09", "%%%", "ConfL \\Off;"])


@settings(max_examples=300, deadline=None, derandomize=True)
@given(st.lists(_ALPHABET, max_size=40).map("".join))
def test_fuzz_a_program_or_a_typed_error(text):
    """Any text gives a Program or a ProgramError (a PitomError) naming where — nothing else."""
    try:
        p = parse_program(text, "fuzz.mod")
    except ProgramError as exc:
        assert str(exc).startswith("fuzz.mod:"), str(exc)
        assert isinstance(exc, PitomError)
        return
    assert p.instructions and all(i.kind in ("MoveJ", "MoveL", "MoveC", "MoveAbsJ", "WaitTime") for i in p.instructions)


@settings(max_examples=150, deadline=None, derandomize=True)
@given(st.recursive(st.none() | st.booleans() | st.integers(-5, 5) | st.floats(allow_nan=True) | st.text(max_size=5),
                    lambda c: st.lists(c, max_size=4) | st.dictionaries(
                        st.sampled_from(["moves", "instr", "to", "speed", "zone", "robtargets", "p", "pos", "quat",
                                         "time", "MoveL", "WaitTime"]), c, max_size=4), max_leaves=20))
def test_fuzz_documents(doc):
    try:
        program_from_dict(doc, "doc.json")
    except ProgramError as exc:
        assert str(exc).startswith("doc.json"), str(exc)
