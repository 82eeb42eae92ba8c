"""`pitom run` end to end on short programs (one speed): exit codes, the JSON record, the report,
the safety stop, bad programs named by line, a URDF robot."""

import json
from pathlib import Path

import pytest

from pitom.cli import main
from run_support import corner_program

SHORT = corner_program((0, 0, -1), (0, 1, 0), speed=200)  # 40 mm down, 40 mm along y, z10


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("run")
    prog = d / "short.mod"
    prog.write_text(SHORT)
    rc = main(["run", str(prog), "--out", str(d / "out"), "--json", str(d / "run.json")])
    return rc, d


def test_a_short_program_runs_with_rc0_and_a_complete_record(short_run):
    rc, d = short_run
    assert rc == 0
    rec = json.loads((d / "run.json").read_text())
    assert rec["exit_code"] == 0 and rec["pitom_version"] and len(rec["program"]["sha256"]) == 64
    assert rec["robot"]["name"] == "puma560" and rec["options"]["torque_scale"] == 0.8
    assert "pitom run" in rec["command"] and "--robot puma560" in rec["command"]
    (run,) = rec["runs"]
    assert [c["scheme"] for c in run["cases"]] == ["conventional", "proposed"]
    for c in run["cases"]:
        assert c["completed"] and c["stop"] is None
        for k in ("cycle_time_s", "path_dev_max_mm", "path_dev_corner_mm", "vibration_mm", "motor_err_max_mrad",
                  "torque_peak_pct", "speed_peak_pct", "saturation_s"):
            assert isinstance(c["metrics"][k], float), k
        assert c["metrics"]["torque_peak_pct"] <= 100.0
        assert c["metrics"]["cycle_time_s"] > run["motion_time_s"]  # the pre-filter's delay
    conv, prop = run["cases"]
    assert conv["prefilter_ms"] == [100.0, 60.0] and prop["prefilter_ms"] == [50.0, 30.0]
    # the cycle time is the motion plus the filter's delay (+ 2 periods of the derivative lag)
    assert conv["metrics"]["cycle_time_s"] == pytest.approx(run["motion_time_s"] + 0.160 + 0.004, abs=2.5e-3)
    assert prop["metrics"]["cycle_time_s"] == pytest.approx(run["motion_time_s"] + 0.080 + 0.004, abs=2.5e-3)
    # the record reports the planner's counts of every planned segment; `pitom run` plans with the safe default
    # (PlannerMode.GUARANTEED): the thesis' 4 DT plus the dense check's sample DTs (>= 2 per phase), so > 4
    planned = [s for s in run["segments"] if s["kind"] != "wait"]
    assert planned and all(isinstance(s["dynamics_evaluations"], int) and s["dynamics_evaluations"] > 4
                           and isinstance(s["jacobian_evaluations"], int) and s["jacobian_evaluations"] >= 0
                           for s in planned)
    assert all(s["t_end_s"] >= s["t_start_s"] for s in run["segments"])
    # both planning times are recorded (warm and first call); both positive wall times
    assert run["planning_time_s"] > 0 and run["first_planning_time_s"] > 0
    assert (d / "out" / "index.html").stat().st_size > 50_000


def test_the_proposed_scheme_leaves_the_path_less_at_the_corner(short_run):
    """Chapter 5's claim on a short program: smaller filter + elastic feedforward, smaller deviation
    near the waypoint; the measured ratio is 0.36 (docs/programs.md), asserted below 0.6."""
    _, d = short_run
    conv, prop = json.loads((d / "run.json").read_text())["runs"][0]["cases"]
    assert prop["metrics"]["path_dev_corner_mm"] < 0.6 * conv["metrics"]["path_dev_corner_mm"]


def test_a_safety_stop_gives_rc3_and_the_report_says_when_and_why(tmp_path, capsys):
    prog = tmp_path / "short.mod"
    prog.write_text(SHORT)
    # a following-error bound below the servo's tracking error as the motion starts (measured 1e-5 rad
    # crossed at 0.023 s). (Before usertrial2 Q1 a bound below the springs' gravity deflection, 1 mrad,
    # stopped the elastic scheme at t = 0: its error was measured against r q^d, not its motor reference
    # r(q^d + K⁻¹τ^d) (4.29); it no longer does, tests/sim/test_trial2_following_error.py.)
    rc = main(["run", str(prog), "--scheme", "proposed", "--following-error", "1e-5", "--out", str(tmp_path / "o"),
               "--json", str(tmp_path / "r.json")])
    assert rc == 3
    out = capsys.readouterr().out
    assert "SAFETY STOP" in out and "following error" in out
    rec = json.loads((tmp_path / "r.json").read_text())
    stop = rec["runs"][0]["cases"][0]["stop"]
    assert rec["exit_code"] == 3 and stop["reason"] == "following error beyond bound"
    assert 0.0 < stop["time_s"] < 0.1 and "joint" in stop["message"] and "motor setpoint" in stop["message"]
    page = (tmp_path / "o" / "index.html").read_text()
    assert "Safety stop" in page and "following error beyond bound" in page
    assert f'data-value="{stop["time_s"]!r}"' in page


@pytest.mark.parametrize("body, line, what", [
    ("  MoveL a, v200, z10 tool0;\n", 5, "syntax error"),
    ("  MoveL nowhere, v200, z10, tool0;\n", 5, "unknown target 'nowhere'"),
    ("  MoveL far, v200, fine, tool0;\n", 5, "unreachable"),
    ("  MoveL a, v200, z50, tool0;\n  MoveL b, v200, fine, tool0;\n", 5, "too large"),
])
def test_bad_programs_give_rc2_naming_the_line(tmp_path, capsys, body, line, what):
    text = ("MODULE Bad\n  CONST robtarget a := [[596.3, -150.05, 617.48], [0.707107, 0, 0.707107, 0]];\n"
            "  CONST robtarget b := [[596.3, -110.05, 617.48], [0.707107, 0, 0.707107, 0]];\n"
            "  CONST robtarget far := [[2596.3, -150.05, 617.48], [0.707107, 0, 0.707107, 0]];\nPROC main()\n"
            + body + "ENDPROC\nENDMODULE\n")
    text = text.replace("PROC main()\n", "PROC main()\n", 1)
    prog = tmp_path / "bad.mod"
    # PROC main() is line 5; the first instruction line 6
    prog.write_text(text)
    assert main(["run", str(prog), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert f"bad.mod:{line + 1}:" in err and what in err, err
    assert "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_a_urdf_robot_runs_a_short_program(tmp_path):
    """The UR5 of example-robot-data (bundled wrapper, drives assumed) end to end."""
    prog = tmp_path / "ur5.mod"
    prog.write_text("""MODULE UR
  ! UR5 home: tool down at [486.5, 109.15, 431.55] mm (base frame)
  CONST robtarget a := [[486.5, 109.15, 401.55], [0, 0.707107, -0.707107, 0]];
  PROC main()
    MoveL a, v100, fine, tool0;
  ENDPROC
ENDMODULE
""")
    import pitom
    from pitom.program.robotfile import resolve_robot

    r = resolve_robot("ur5")
    X = r.fk(r.configuration("home"))
    from pitom.program.model import matrix_quaternion

    quat = ", ".join(f"{v:.9f}" for v in matrix_quaternion(X[:3, :3]))
    pos = 1e3 * X[:3, 3]
    prog.write_text(f"""MODULE UR
  CONST robtarget a := [[{pos[0]:.4f}, {pos[1]:.4f}, {pos[2] - 30:.4f}], [{quat}]];
  PROC main()
    MoveL a, v100, fine, tool0;
  ENDPROC
ENDMODULE
""")
    rc = main(["run", str(prog), "--robot", "ur5", "--scheme", "conventional", "--out", str(tmp_path / "o"),
               "--json", str(tmp_path / "r.json")])
    assert rc == 0
    rec = json.loads((tmp_path / "r.json").read_text())
    assert rec["robot"]["name"] == "ur5" and rec["robot"]["dof"] == 6
    (case,) = rec["runs"][0]["cases"]
    assert case["completed"] and case["metrics"]["path_dev_max_mm"] < 5.0
    assert pitom.__version__ == rec["pitom_version"]


def test_the_fspc_scheme_runs(tmp_path):
    prog = tmp_path / "short.mod"
    prog.write_text(SHORT)
    rc = main(["run", str(prog), "--scheme", "fspc", "--out", str(tmp_path / "o"), "--json", str(tmp_path / "r.json")])
    assert rc == 0
    (case,) = json.loads((tmp_path / "r.json").read_text())["runs"][0]["cases"]
    assert case["scheme"] == "fspc" and case["completed"] and case["prefilter_ms"] == [50.0, 30.0]
    m = case["metrics"]
    assert 0 < m["vibration_mm"] < 10 and 0 < m["path_dev_max_mm"] < 50 and m["torque_peak_pct"] <= 100
