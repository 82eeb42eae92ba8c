"""A program on a robot: confdata picks the IK branch, errors name the instruction's line."""

import math

import numpy as np
import pytest

import pitom
from pitom.program import ProgramError, load_program, parse_program
from pitom.program.compile import compile_program, conf_matches
from pitom.robot.ik import ik_solutions


@pytest.fixture(scope="module")
def puma():
    return pitom.load_robot("puma560")


def _target_line(text, name="p"):
    return f"CONST robtarget {name} := {text};\n"


def _pose_text(X, conf=None):
    from pitom.program.model import matrix_quaternion

    pos = ", ".join(f"{1e3 * v:.6f}" for v in X[:3, 3])
    q = ", ".join(f"{v:.9f}" for v in matrix_quaternion(X[:3, :3]))
    s = f"[[{pos}], [{q}]"
    if conf is not None:
        s += f", [{', '.join(str(c) for c in conf)}], [9E9, 9E9, 9E9, 9E9, 9E9, 9E9]"
    return s + "]"


def test_chapter5_targets_reach_their_poses_on_the_recorded_branch(puma):
    comp = compile_program(load_program("chapter5"), puma)
    assert [m.kind for m in comp.moves] == ["joint", "line", "line"]
    for ins, q in zip(comp.instructions, comp.q_targets):
        np.testing.assert_allclose(puma.fk(q), ins.target.pose(), atol=1e-8)
        assert conf_matches(puma, q, ins.target.conf) is not None
    assert comp.notes == ()
    np.testing.assert_allclose(comp.zones, [0.02, 0.02, 0.0])


def test_confdata_selects_another_branch_and_a_mismatch_falls_back_with_a_note(puma):
    q0 = puma.configuration("home")
    X = puma.fk(q0)
    X[:3, 3] += [0.1, 0.0, 0.0]
    sols = ik_solutions(puma, X)
    assert len(sols.q) >= 2
    # a solution far from home (another branch), and its confdata
    far = max(sols.q, key=lambda q: np.linalg.norm(q - q0))
    conf = (math.floor(far[0] / (math.pi / 2)), math.floor(far[3] / (math.pi / 2)),
            math.floor(far[5] / (math.pi / 2)), 1 if far[4] < 0 else 0)
    prog = parse_program(_target_line(_pose_text(X, conf)) + "MoveJ p, v1000, fine, tool0;", "b.mod")
    got = compile_program(prog, puma).q_targets[0]
    assert conf_matches(puma, got, conf) is not None
    np.testing.assert_allclose(puma.fk(got), X, atol=1e-8)
    near = puma.ik(X, q0)
    assert np.linalg.norm(got - near) > 0.5  # not the nearest branch: confdata decided
    # ConfJ \Off: the nearest branch, as RAPID does
    prog = parse_program(_target_line(_pose_text(X, conf)) + "ConfJ \\Off;\nMoveJ p, v1000, fine, tool0;", "b.mod")
    np.testing.assert_allclose(compile_program(prog, puma).q_targets[0], near, atol=1e-9)
    # a confdata no branch has: the nearest, with a note naming the target
    prog = parse_program(_target_line(_pose_text(X, (3, 3, 3, 0))) + "MoveJ p, v1000, fine, tool0;", "b.mod")
    comp = compile_program(prog, puma)
    np.testing.assert_allclose(comp.q_targets[0], near, atol=1e-9)
    assert any("matches no IK branch" in n and " p " in n for n in comp.notes)


def test_bad_programs_name_the_line(puma):
    far = "[[3000, 0, 500], [0, 0, 1, 0]]"
    prog = parse_program(f"CONST robtarget p1 := {far};\n\nMoveL p1, v100, fine, tool0;", "far.mod")
    with pytest.raises(ProgramError, match=r"^far\.mod:3:1: MoveL p1: target p1 is unreachable"):
        compile_program(prog, puma)
    text = load_program("chapter5").source
    src = open(text).read().replace("MoveL p2, v1000, z20", "MoveL p2, v1000, z60")
    prog = parse_program(src, "zone.mod")
    line = next(i for i, t in enumerate(src.splitlines(), 1) if "MoveL p2" in t)
    with pytest.raises(ProgramError, match=rf"^zone\.mod:{line}:5: MoveL p2: zone z60 \(60 mm\) is too large"):
        compile_program(prog, puma)
    prog = parse_program("CONST jointtarget j := [0, 45, -180, 0, 150, 0];\nMoveAbsJ j, v100, fine, tool0;", "j.mod")
    with pytest.raises(ProgramError, match=r"^j\.mod:2:1: MoveAbsJ j: jointtarget j: axis 5 at 150\.00 deg is outside"):
        compile_program(prog, puma)


def test_tool_and_movej_speed(puma):
    q0 = puma.configuration("home")
    X = puma.fk(q0)
    X[:3, 3] += [0.05, 0.0, -0.05]
    T = np.eye(4)
    T[:3, 3] = [0.0, 0.0, 0.1]
    # the program's TCP is 100 mm beyond the robot's along the tool z axis
    Xp = X @ np.linalg.inv(puma.tool) @ T
    tool = "PERS tooldata t1 := [TRUE, [[0, 0, 100], [1, 0, 0, 0]], [1, [0, 0, 0], [1, 0, 0, 0], 0, 0, 0]];\n"
    prog = parse_program(tool + _target_line(_pose_text(Xp)) + "MoveJ p, v200, fine, t1;")
    comp = compile_program(prog, puma)
    np.testing.assert_allclose(puma.fk(comp.q_targets[0]), X, atol=1e-8)
    m = comp.moves[0]
    chord = np.linalg.norm(X[:3, 3] - puma.fk(q0)[:3, 3])
    t_full = np.max(np.abs(comp.q_targets[0] - q0) / puma.limits.qd_max)
    assert m.speed == pytest.approx(min(1.0, 0.2 * t_full / chord))
    assert compile_program(prog, puma, speed=50.0).moves[0].speed == 1.0  # capped at full joint speed
