"""The command line: robots, modes, demo (the main job) and typed errors as exit code 2."""

import json

import numpy as np
import pytest
from reported_support import assert_reports

import pitom
from pitom.cli import main
from pitom.robot import locked_motor_modes


def test_robots_lists_bundled_with_modes(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    for name in ("planar2", "puma560", "heavy6"):
        assert name in out
    # puma560's lowest modes at home (= qn), as printed (2 decimals) against (4.8) computed here
    puma = pitom.load_robot("puma560")
    f = locked_motor_modes(puma, puma.configuration("home")).frequencies
    assert_reports(out, r"puma560\s+6\s+{}, {}, {}", f[:3].tolist())


def test_modes_at_a_named_and_an_explicit_configuration(capsys):
    assert main(["modes", "planar2"]) == 0
    out = capsys.readouterr().out
    planar = pitom.load_robot("planar2")
    f = locked_motor_modes(planar, planar.configuration("home")).frequencies
    assert_reports(out, r"\n\s+1\s+{}\s", f[0])
    assert_reports(out, r"\n\s+2\s+{}\s", f[1])
    assert main(["modes", "planar2", "--q", "0", "0"]) == 0
    assert "q = [0. 0.]" in capsys.readouterr().out


def test_bad_input_is_a_clear_error(capsys):
    assert main(["modes", "planar2", "--q", "0"]) == 2
    assert "--q needs 2 values" in capsys.readouterr().err
    assert main(["modes", "nosuchrobot"]) == 2
    assert "unknown robot" in capsys.readouterr().err


def test_demo_is_the_chapter5_experiment(tmp_path, monkeypatch):
    """`pitom demo` (= `make demo`) runs the default job: chapter5 on puma560 at 100, 500, 1000 mm/s,
    conventional vs proposed, torque limits at 80 % (the run itself: tests/cli, slow)."""
    import pitom.job
    import pitom.cli as cli

    seen = {}

    def capture(program, robot, options, progress=None, runs=None):
        seen.update(program=program, robot=robot, options=options)
        raise cli.PitomError("captured")

    monkeypatch.setattr(pitom.job, "run_job", capture)
    assert main(["demo", "--out", str(tmp_path)]) == 2
    assert seen["program"].name == "Chapter5" and seen["robot"].name == "puma560"
    o = seen["options"]
    assert o.speeds == pytest.approx((0.1, 0.5, 1.0)) and o.schemes == ("conventional", "proposed")
    assert o.torque_scale == 0.8 and o.prefilter is None


def test_the_chapter4_comparison_the_old_demo_ran():
    """The Chapter 4 comparison (`pitom study compare`): the TVP costs ≤ 4 dynamics evaluations,
    both runs complete, and the elastic feedforward leaves far less residual vibration and motor
    error than the industrial PD + rigid feedforward behind a ZV+SMA shaper, in a shorter cycle."""
    from pitom.studies import compare

    options = compare.StudyOptions(settle=0.4)
    st = compare.setup(options)
    industrial, proposed = (compare.run_case(c, st, options) for c in (compare.Case.II, compare.Case.III))
    assert st.tvp.dynamics_evaluations <= 4
    assert industrial.completed and proposed.completed
    assert proposed.vibration < 0.2 * industrial.vibration
    assert proposed.motor_err_peak < industrial.motor_err_peak
    assert proposed.cycle_time < industrial.cycle_time


def test_unwritable_outputs_are_refused_before_the_work(tmp_path, capsys, monkeypatch):
    """--out / --json that cannot be written fail at once with rc 2 (not a traceback after the run)."""
    import pitom.job
    from pitom.studies import available

    def must_not_run(*a, **k):
        raise AssertionError("the work ran although its output cannot be written")

    monkeypatch.setattr(pitom.job, "run_job", must_not_run)
    monkeypatch.setattr(available()["compare"], "run", must_not_run)
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["demo", "--out", str(blocker / "sub")]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["study", "compare", "--json", str(tmp_path / "missing" / "x.json")]) == 2
    err = capsys.readouterr().err
    assert "--json" in err and "not an existing folder" in err


def test_modes_of_a_folder_and_outside_the_range(tmp_path, capsys):
    assert main(["modes", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err
    assert main(["modes", "planar2", "--q", "0", "3.5"]) == 0
    assert "joint 2 at 3.5 rad is outside its range" in capsys.readouterr().err


def test_demo_says_when_it_compiles(monkeypatch, capsys, tmp_path):
    """The first run on a fresh checkout spends ~40 s compiling: it says so instead of going silent."""
    import pitom.cli as cli
    import pitom.job

    def stop(*a, **k):
        raise cli.PitomError("stopped after the banner")

    monkeypatch.setattr(pitom.job, "run_job", stop)
    monkeypatch.setattr(cli, "_kernels_cached", lambda: False)
    assert main(["demo", "--out", str(tmp_path)]) == 2
    assert "first run: compiling the numba kernels" in capsys.readouterr().err
    monkeypatch.setattr(cli, "_kernels_cached", lambda: True)
    assert main(["demo", "--out", str(tmp_path)]) == 2
    assert "compiling" not in capsys.readouterr().err
