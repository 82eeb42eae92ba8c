"""CLI conventions for every subcommand: --version, flags named in errors, output paths checked
before the work, tables within 100 columns, `pitom robot init`, a bare URDF refused with advice."""

import subprocess
import sys

import pytest

import pitom
from pitom.cli import main


def test_version(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"pitom {pitom.__version__}"


@pytest.mark.parametrize("argv, flag, value", [
    (["study", "compare", "--settle", "-1"], "--settle", "'-1'"),
    (["study", "spc", "--bandwidth", "0"], "--bandwidth", "'0'"),
    (["study", "spc", "--zeta", "nan"], "--zeta", "'nan'"),
    (["run", "--torque-scale", "1.5"], "--torque-scale", "'1.5'"),
    (["run", "--settle", "0.1"], "--settle", "'0.1'"),
    (["modes", "planar2", "--q", "x", "0"], "--q", "'x'"),
])
def test_a_bad_flag_value_is_named_with_what_was_given(argv, flag, value, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert flag in err and value in err, err


@pytest.mark.parametrize("argv, flag, value", [
    (["run", "--speeds", "100,abc"], "--speeds", "'abc'"),
    (["run", "--speeds", ","], "--speeds", "','"),
    (["run", "--speeds", "-5"], "--speeds", "'-5'"),
    (["run", "--scheme", "fast"], "--scheme", "'fast'"),
    (["run", "--scheme", ""], "--scheme", "''"),
    (["run", "--prefilter", "soon"], "--prefilter", "'soon'"),
    (["run", "--prefilter", "1"], "--prefilter", "'1'"),
    (["study", "compare", "--cases", ""], "--cases", "''"),
    (["study", "compare", "--cases", " , "], "--cases", "' , '"),
    (["study", "compare", "--cases", "I,II,I"], "--cases names I more than once", "'I,II,I'"),  # trial 3 F4
])
def test_bad_run_and_study_values_give_rc2_naming_flag_and_value(argv, flag, value, capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert flag in err and value in err, err


def test_a_study_option_without_the_option_it_modifies_is_refused(capsys, monkeypatch, tmp_path):
    # --extra-mode-damping only shapes the --extra-mode plant; alone it would be silently ignored
    monkeypatch.chdir(tmp_path)
    assert main(["study", "spc", "--extra-mode-damping", "0.1"]) == 2
    err = capsys.readouterr().err
    assert "--extra-mode-damping" in err and "without --extra-mode" in err, err


def test_outputs_are_checked_before_the_work(tmp_path, capsys, monkeypatch):
    import pitom.job
    from pitom.studies import available

    def must_not_run(*a, **k):
        raise AssertionError("the work ran although its output cannot be written")

    monkeypatch.setattr(available()["compare"], "run", must_not_run)
    monkeypatch.setattr(pitom.job, "run_job", must_not_run)
    assert main(["study", "compare", "--json", str(tmp_path)]) == 2  # an existing folder: no raw [Errno 21]
    assert "is a folder" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["study", "compare", "--figures", str(blocker / "sub")]) == 2
    assert "--figures" in capsys.readouterr().err
    assert main(["run", "--out", str(blocker / "sub")]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["run", "--json", str(tmp_path), "--out", str(tmp_path / "o")]) == 2
    assert "--json" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_bad_program_and_robot_are_rc2_before_any_output(tmp_path, capsys):
    bad = tmp_path / "bad.mod"
    bad.write_text("MODULE m\nPROC main()\n  MoveL p1, v100, z10, tool0;\nENDPROC\nENDMODULE\n")
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "bad.mod:3:9: MoveL: unknown target 'p1'" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()
    urdf = tmp_path / "arm.urdf"
    urdf.write_text("<robot name='x'/>")
    assert main(["run", "--robot", str(urdf), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "pitom robot init" in err and "arm.toml" in err


def test_tables_fit_100_columns(capsys, monkeypatch):
    from pitom.report.text import rows_table

    wide = [{"case": f"C{i}", **{f"metric_number_{k}_with_a_long_name": 1.0 + k * i for k in range(30)}}
            for i in range(12)]
    out = rows_table(wide, width=100)
    assert max(len(line) for line in out.splitlines()) <= 100
    for k in range(30):
        assert f"metric_number_{k}_with_a_long_name" in out
    long_cell = rows_table([{"case": "C1", "stop_message": "x" * 150}, {"case": "C2", "stop_message": "ok"}])
    assert max(len(line) for line in long_cell.splitlines()) <= 100 and "x..." in long_cell
    assert main(["robots"]) == 0
    assert max(len(line) for line in capsys.readouterr().out.splitlines()) <= 100


def test_study_shows_progress_and_fits_the_screen(capsys, monkeypatch):
    """A study that works silently for a while shows elapsed time on stderr; its table fits."""
    import time

    from pitom.studies import available

    mod = available()["compare"]

    def slow(args):
        time.sleep(1.6)
        return [{"case": "I", **{f"a_rather_long_metric_name_{k}": 0.5 * k for k in range(20)}}]

    monkeypatch.setattr(mod, "run", slow)
    assert main(["study", "compare"]) == 0
    cap = capsys.readouterr()
    assert "pitom study compare: running" in cap.err
    assert max(len(line) for line in cap.out.splitlines()) <= 100


def test_robot_init_wraps_the_ur5_urdf(tmp_path, capsys):
    from pitom.program.robotfile import example_robot_data_urdf

    urdf = example_robot_data_urdf()
    out = tmp_path / "ur5.toml"
    assert main(["robot", "init", str(urdf), "-o", str(out), "--name", "myur5"]) == 0
    assert "ASSUMPTION" in capsys.readouterr().out
    text = out.read_text()
    assert text.count("ASSUMPTION") >= 6
    r = pitom.load_robot(out)
    assert r.name == "myur5" and r.dof == 6
    import numpy as np

    np.testing.assert_allclose(r.limits.tau_max, [150, 150, 150, 28, 28, 28])  # the URDF's effort limits
    np.testing.assert_allclose(r.limits.qd_max, [3.15, 3.15, 3.15, 3.2, 3.2, 3.2])
    assert "drive.stiffness" in r.provenance.assumptions
    assert main(["robot", "init", str(urdf), "-o", str(out)]) == 2  # no silent overwrite
    assert "--force" in capsys.readouterr().err


def test_the_bundled_ur5_wrapper_loads_from_example_robot_data():
    from pitom.program.robotfile import resolve_robot
    from pitom.robot import locked_motor_modes

    r = resolve_robot("ur5")
    f = locked_motor_modes(r, r.configuration("home")).frequencies
    assert r.dof == 6 and 5.0 < f[0] < 50.0


def test_the_installed_entry_point_runs():
    out = subprocess.run([sys.executable, "-m", "pitom.cli", "--version"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and "pitom" in out.stdout


def test_robot_init_into_a_folder_names_a_toml_file_not_force(tmp_path, capsys):
    """trial 2 D9: `-o FOLDER` said "the file exists; pass --force", and with --force advised FOLDER/run.json."""
    folder = tmp_path / "progs"
    folder.mkdir()
    for extra in ([], ["--force"]):
        assert main(["robot", "init", str(tmp_path / "one.urdf"), "-o", str(folder), *extra]) == 2
        err = capsys.readouterr().err
        assert "is a folder" in err and str(folder / "one.toml") in err and "--force" not in err


def test_a_bad_urdf_is_one_line_naming_what_urdfdom_found(tmp_path, capfd):
    """trial 2 D9: urdfdom (C++, inside Pinocchio) printed its log with its own source path to the process's stderr
    before pitom's error; it is kept off the terminal and its finding is in the one-line message."""
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot")
    assert main(["robot", "init", str(bad)]) == 2
    err = capfd.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "could not parse" in lines[0] and "urdfdom: " in lines[0] and "Line number=1" in lines[0]
    assert "model.cpp" not in err


@pytest.mark.parametrize("flag, value, says", [("--zeta", "2", "must be <= 1"),
                                               ("--model-error", "5", "must be > -1 and < 1"),
                                               ("--model-error", "-1", "must be > -1 and < 1")])
def test_study_flags_out_of_range_are_refused_at_once_naming_the_flag(flag, value, says, capsys):
    """trial 2 D9: `--model-error 5` failed after the study started, naming neither the flag nor the value
    (stiffness_scale -4.0); `--zeta 2` only in the study's own check."""
    with pytest.raises(SystemExit) as exc:
        main(["study", "spc", flag, value])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"{flag} {says}, got '{value}'" in err


@pytest.mark.parametrize("argv, name", [([], "COMMAND"), (["robot"], "ROBOT_COMMAND"), (["study"], "STUDY")])
def test_a_missing_command_is_named_as_the_usage_names_it(argv, name, capsys):
    """trial 2 D9: argparse's internal names leaked ("required: command", "required: robot_command")."""
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"the following arguments are required: {name}" in err and "robot_command" not in err


def test_an_output_folder_that_is_a_file_says_so(tmp_path, capsys, monkeypatch):
    """User trial 3, F13: `--figures FILE` said only "cannot create the folder: File exists"."""
    from pitom.studies import available

    def must_not_run(*a, **k):
        raise AssertionError("the study ran although its output cannot be written")

    monkeypatch.setattr(available()["compare"], "run", must_not_run)
    f = tmp_path / "figs"
    f.write_text("x")
    assert main(["study", "compare", "--figures", str(f)]) == 2
    err = capsys.readouterr().err
    assert f"--figures {f}: is a file, not a folder" in err and "File exists" not in err


def test_a_study_record_that_cannot_be_written_names_json(tmp_path, capsys, monkeypatch):
    """User trial 3, F13: a --json write failing after the study (a full disk) printed a bare OSError; the rows are
    on screen already, and the message names the flag."""
    from pitom.studies import available

    monkeypatch.setattr(available()["compare"], "run", lambda args: [{"case": "I", "x": 1.0}])
    target = tmp_path / "rows.json"
    real_open = open

    def full(path, mode="r", *a, **k):
        if str(path) == str(target) and "w" in mode:
            raise OSError(28, "No space left on device")
        return real_open(path, mode, *a, **k)

    monkeypatch.setattr("builtins.open", full)
    assert main(["study", "compare", "--json", str(target)]) == 2
    cap = capsys.readouterr()
    assert f"--json {target}: the record could not be written: No space left on device" in cap.err
    assert "case" in cap.out  # the table was printed first
