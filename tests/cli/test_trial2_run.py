"""`pitom run` on programs a user trial found mishandled (2026-12-24, usertrial2 D3–D5): a motion or a pre-filter too
long to simulate, a path that cannot be followed — errors before any output —, and a failure after the plans, which
keeps the plans and the error in the report folder and the JSON. Each failed before its fix."""

import json

import pytest

import pitom.job.pipeline as pipeline
from pitom.cli import main
from pitom.errors import PitomError

Q = "[0.707107, 0, 0.707107, 0]"
MOVES = (f"MoveJ [[646.3, -150.05, 657.48], {Q}], v300, fine, tool0;\n"
         f"MoveL [[646.3, -110.05, 657.48], {Q}], v300, fine, tool0;\n")


def _run(tmp_path, text, *flags, scheme="proposed"):
    prog = tmp_path / "p.mod"
    prog.write_text(text)
    return main(["run", str(prog), "--scheme", scheme, "--out", str(tmp_path / "o"), *flags])


def test_a_wait_too_long_to_simulate_is_refused_before_any_output(tmp_path, capsys):
    # before: a numpy MemoryError (7 TiB of planned-path samples) with a traceback, rc 1, --out created
    rc = _run(tmp_path, MOVES + "WaitTime 1e9;\n" + MOVES.splitlines()[1] + "\n")
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err
    assert "WaitTime" in err and "--max-sim-time" in err and "600 s" in err, err
    assert not (tmp_path / "o").exists()


def test_a_prefilter_too_long_to_simulate_is_refused_before_any_output(tmp_path, capsys):
    # before: --prefilter 1e9 (ms) started a simulation of 2,000,001.9 s
    rc = _run(tmp_path, MOVES, "--prefilter", "1e9")
    err = capsys.readouterr().err
    assert rc == 2 and "--max-sim-time" in err and "a 1e+09 ms pre-filter" in err, err
    assert not (tmp_path / "o").exists()


def test_the_limit_can_be_raised_and_is_in_the_command_that_reproduces_the_run(tmp_path, capsys):
    prog = tmp_path / "p.mod"
    prog.write_text(MOVES + "WaitTime 2;\n")
    assert main(["run", str(prog), "--scheme", "proposed", "--out", str(tmp_path / "o"), "--max-sim-time", "1"]) == 2
    assert "max_sim_time 1 s" in capsys.readouterr().err
    assert main(["run", str(prog), "--scheme", "proposed", "--out", str(tmp_path / "o"), "--max-sim-time", "60",
                 "--json", str(tmp_path / "r.json")]) == 0
    rec = json.loads((tmp_path / "r.json").read_text())
    assert rec["status"] == "completed" and "--max-sim-time 60" in rec["command"]
    assert rec["options"]["max_sim_time_s"] == 60.0


def test_a_path_that_cannot_be_followed_fails_before_any_output(tmp_path, capsys):
    # a MoveC whose via lies on the chord passes the compile step and fails in planning: before, --out was created
    # and left empty
    text = (f"MoveJ [[696.3, -150.05, 657.48], {Q}], v300, fine, tool0;\n"
            f"MoveL [[696.3, -100.05, 657.48], {Q}], v300, fine, tool0;\n"
            f"MoveC [[696.3, -50.05, 657.48], {Q}], [[696.3, -0.05, 657.48], {Q}], v300, fine, tool0;\n")
    rc = _run(tmp_path, text)
    err = capsys.readouterr().err
    assert rc == 2 and "collinear" in err and "line 3" in err, err
    assert not (tmp_path / "o").exists()


def test_a_failure_after_the_plans_keeps_them_and_the_error(tmp_path, capsys, monkeypatch):
    # e.g. --prefilter auto finding no filter: before, run_job raised after the plans and the simulations of the
    # search, and nothing was written (an empty --out)
    def no_filter(run, robot, scheme, options, progress=None):
        raise PitomError("--prefilter auto: no double SMA up to 300 ms keeps it below 0.1 mm (tried: …)")

    monkeypatch.setattr(pipeline, "auto_prefilter", no_filter)
    rc = _run(tmp_path, MOVES, "--prefilter", "auto", "--json", str(tmp_path / "r.json"))
    err = capsys.readouterr().err
    assert rc == 2 and "no double SMA" in err and "report of the failed run" in err, err
    rec = json.loads((tmp_path / "r.json").read_text())
    assert rec["status"] == "failed" and rec["exit_code"] == 2 and "no double SMA" in rec["error"]
    (run,) = rec["runs"]
    assert run["motion_time_s"] > 0 and run["segments"] and "cases" not in run
    page = (tmp_path / "o" / "index.html").read_text()
    assert "the run failed" in page and "no double SMA" in page
    assert f'data-value="{run["motion_time_s"]!r}"' in page


@pytest.mark.parametrize("value", ["0", "-1", "nan"])
def test_a_bad_limit_is_named(tmp_path, capsys, value):
    with pytest.raises(SystemExit):
        _run(tmp_path, MOVES, "--max-sim-time", value)
    err = capsys.readouterr().err
    assert ("--max-sim-time must be" in err or "--max-sim-time needs a finite" in err) and f"got '{value}'" in err, err


def test_json_never_overwrites_the_program_or_the_report(tmp_path, capsys):
    # before: --json progs/small.mod replaced the program with the record (rc 0); --json OUT/index.html the report
    prog = tmp_path / "p.mod"
    prog.write_text(MOVES)
    for target, what in ((prog, "the program file"), (tmp_path / "o" / "index.html", "the report")):
        rc = main(["run", str(prog), "--scheme", "proposed", "--out", str(tmp_path / "o"), "--json", str(target)])
        assert rc == 2 and what in capsys.readouterr().err
    assert prog.read_text() == MOVES and not (tmp_path / "o").exists()


def test_a_scheme_the_robot_cannot_have_is_refused_before_any_simulation(tmp_path, capsys):
    # before: the conventional case was simulated, then "FSPC: … has joint damping", rc 2
    from pitom.robot.loader import LIBRARY

    text = (LIBRARY / "puma560.toml").read_text()
    text = text.replace("damping = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]", "damping = [0.5, 0.5, 0.5, 0.5, 0.5, 0.5]", 1)
    assert "damping = [0.5" in text
    robot = tmp_path / "damped.toml"
    robot.write_text(text)
    prog = tmp_path / "p.mod"
    prog.write_text(MOVES)
    rc = main(["run", str(prog), "--robot", str(robot), "--scheme", "conventional,fspc", "--out", str(tmp_path / "o")])
    assert rc == 2 and "joint damping" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_chapter5_by_name_is_the_default_experiment(tmp_path, monkeypatch):
    # before: `pitom run chapter5` ran at the program's v1000 only; without a program, at 100, 500, 1000 mm/s
    import pitom.job

    seen = []

    def capture(program, robot, options):
        seen.append(options.speeds)
        raise PitomError("captured")

    monkeypatch.setattr(pitom.job, "plan_job", capture)
    for argv in (["run"], ["run", "chapter5"]):
        assert main(argv + ["--out", str(tmp_path / "o")]) == 2
    assert seen == [pytest.approx((0.1, 0.5, 1.0))] * 2


def test_the_reproducing_command_keeps_every_digit():
    # before: --torque-scale 0.123456789 was written back as 0.123457 (another planner limit)
    from pitom.job import RunOptions
    from pitom.job.record import reproduce_command

    import shlex

    import numpy as np

    from pitom.cli import _parse_prefilter, _parse_speeds, build_parser

    rng = np.random.default_rng(3)
    for _ in range(200):
        # the options as the CLI makes them from what a user types (mm/s and ms read as float(text) × 1e-3)
        mm_s, ms = (float(x) for x in rng.uniform(10.0, 2000.0, 2)), float(rng.uniform(4.0, 300.0))
        opts = RunOptions(torque_scale=float(rng.uniform(0.05, 1.0)), speeds=_parse_speeds(",".join(map(repr, mm_s))),
                          prefilter=_parse_prefilter(repr(ms)), settle=float(rng.uniform(0.3, 2.0)),
                          following_error=float(rng.uniform(1e-4, 0.1)))
        args = build_parser().parse_args(shlex.split(reproduce_command("p.mod", "puma560", opts))[1:])
        back = RunOptions(speeds=_parse_speeds(args.speeds), prefilter=_parse_prefilter(args.prefilter),
                          torque_scale=args.torque_scale, settle=args.settle, following_error=args.following_error)
        assert back == opts
    cmd = reproduce_command("p.mod", "puma560", RunOptions(torque_scale=0.123456789, prefilter=0.08))
    assert "--torque-scale 0.123456789" in cmd and "--prefilter 80 " in cmd and "--settle 0.6" in cmd


def test_auto_says_when_every_candidate_tripped_the_safety_stop(tmp_path, capsys):
    # before: "no double SMA … keeps the residual vibration below 0.1 mm (tried: [[0.02, None], …])" — blaming the
    # vibration, which was never measured
    rc = _run(tmp_path, MOVES, "--prefilter", "auto", "--following-error", "1e-6", scheme="conventional")
    assert rc == 2
    err = capsys.readouterr().err
    assert "tripped" in err and "safety stop" in err and "--following-error" in err, err
    assert (tmp_path / "o" / "index.html").exists()  # the failure page (the plans and the error)


def test_the_unknown_robot_message_lists_the_urdf_wrappers(tmp_path, capsys):
    assert _run(tmp_path, MOVES, "--robot", "nosuch") == 2
    err = capsys.readouterr().err
    assert "unknown robot 'nosuch'" in err and "URDF wrappers: ur5" in err, err


def test_a_zero_encoder_resolution_is_an_error_not_the_ideal_encoder(capsys):
    # before: `if counts:` ran the study with the ideal encoder for --encoder-counts 0
    assert main(["study", "spc", "--encoder-counts", "0"]) == 2
    assert "--encoder-counts must be a resolution > 0" in capsys.readouterr().err


def test_a_stopped_case_reports_no_cycle_time(tmp_path, capsys):
    # before: a case stopped at 0.02 s showed the planned reference's cycle time (0.519 s) in the summary and JSON
    rc = _run(tmp_path, MOVES, "--following-error", "1e-6", "--json", str(tmp_path / "r.json"), scheme="conventional")
    assert rc == 3
    (case,) = json.loads((tmp_path / "r.json").read_text())["runs"][0]["cases"]
    assert not case["completed"] and case["metrics"]["cycle_time_s"] is None and case["stop"]["time_s"] < 0.1
    row = next(line for line in capsys.readouterr().out.splitlines() if "STOP" in line and "conventional" in line)
    assert " - " in row or "| -" in row or " -  " in row, row


def test_json_at_the_out_folder_is_refused_before_any_output(tmp_path, capsys):
    # review22 F1: --json equal to --out (not made yet) passed the early checks; --out was made, then refused
    for json_arg in (tmp_path / "o", tmp_path):
        assert _run(tmp_path, MOVES, "--json", str(json_arg)) == 2
        assert "is the --out folder or a folder above it" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("bad", [(), (0.02, -0.04), (0.02, float("nan")), [0.02]])
def test_bad_auto_candidates_are_named(bad):
    # review22 F7: () raised a bare ValueError from max() inside simulated_time
    from pitom.job import RunOptions

    with pytest.raises(PitomError, match="auto_candidates"):
        RunOptions(prefilter="auto", auto_candidates=bad)


def test_max_sim_time_takes_numpy_reals():
    import numpy as np

    from pitom.job import RunOptions

    assert RunOptions(max_sim_time=np.float32(60)).max_sim_time == 60
    with pytest.raises(PitomError, match="max_sim_time"):
        RunOptions(max_sim_time=True)


def test_the_record_is_kept_when_the_report_cannot_be_written(tmp_path, capsys):
    # review22 F12: the report was written first; an OSError there lost the simulations' record, naming no flag
    (tmp_path / "o" / "index.html").mkdir(parents=True)
    rc = _run(tmp_path, MOVES, "--json", str(tmp_path / "r.json"))
    assert rc == 2 and "index.html is a folder" in capsys.readouterr().err  # now refused before the work
    import pitom.report.run_report as rr

    (tmp_path / "o" / "index.html").rmdir()

    def full_disk(result, record, out_dir):
        raise OSError(28, "No space left on device")

    mp = pytest.MonkeyPatch()
    mp.setattr(rr, "write_report", full_disk)
    try:
        rc = _run(tmp_path, MOVES, "--json", str(tmp_path / "r.json"))
    finally:
        mp.undo()
    err = capsys.readouterr().err
    assert rc == 2 and "--out" in err and "No space left" in err and "the record is in" in err, err
    assert json.loads((tmp_path / "r.json").read_text())["status"] == "completed"


def test_the_following_error_help_says_what_is_measured(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "motor setpoint - motor|/r" in out and "the rigid scheme: |reference - motor/r|" in out


def test_the_report_is_kept_when_the_record_cannot_be_written(tmp_path, capsys, monkeypatch):
    # review22 D6: a --json write failing after the work (a full disk) raised before the report was written
    import pitom.cli as cli

    def full_disk(path, record):
        raise PitomError(f"--json {path}: the record could not be written: No space left on device")

    monkeypatch.setattr(cli, "_write_json", full_disk)
    rc = _run(tmp_path, MOVES, "--json", str(tmp_path / "r.json"))
    err = capsys.readouterr().err
    assert rc == 2 and "No space left" in err and "the report is in" in err, err
    assert (tmp_path / "o" / "index.html").exists()


def test_an_interrupted_run_keeps_its_plans(tmp_path, capsys, monkeypatch):
    # review22 D5: Ctrl-C during the simulations left a fresh, empty --out and no record
    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "simulate", interrupted)
    with pytest.raises(KeyboardInterrupt):
        _run(tmp_path, MOVES, "--json", str(tmp_path / "r.json"))
    rec = json.loads((tmp_path / "r.json").read_text())
    assert rec["status"] == "failed" and "interrupted" in rec["error"] and rec["runs"][0]["segments"]
    assert "interrupted" in (tmp_path / "o" / "index.html").read_text()
