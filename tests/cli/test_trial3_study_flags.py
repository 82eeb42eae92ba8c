"""User trial 3, F13 and F19: the spc study's --delay-samples, --extra-mode, --extra-mode-damping and both studies'
too-short --settle are refused by argparse (or, where the minimum depends on the robot, before any case runs), the
message naming the flag and the value as typed; compare's JSON cycle time is the float of k·T on the 500 Hz grid."""

import math

import pytest

from pitom.cli import build_parser, main
from pitom.errors import PitomError
from pitom.studies import available
from pitom.studies import compare as C
from pitom.studies import spc


@pytest.mark.parametrize("argv, flag, value, words", [
    (["--delay-samples", "-1"], "--delay-samples", "'-1'", ">= 0"),
    (["--delay-samples", "1.5"], "--delay-samples", "'1.5'", "integer"),
    (["--encoder-counts", "2.5"], "--encoder-counts", "'2.5'", "integer"),
    (["--extra-mode", "0.5"], "--extra-mode", "'0.5'", "> 1"),
    (["--extra-mode", "0"], "--extra-mode", "'0'", "> 1"),
    (["--extra-mode", "1"], "--extra-mode", "'1'", "> 1"),
    (["--extra-mode", "5", "--extra-mode-damping", "2"], "--extra-mode-damping", "'2'", "< 1"),
    (["--extra-mode", "5", "--extra-mode-damping", "1"], "--extra-mode-damping", "'1'", "< 1"),
    (["--extra-mode", "5", "--extra-mode-damping", "-0.1"], "--extra-mode-damping", "'-0.1'", ">= 0"),
    (["--settle", "0.05"], "--settle", "'0.05'", ">= 0.2 s"),
    (["--settle", "0.19"], "--settle", "'0.19'", ">= 0.2 s"),
])
def test_spc_flags_are_refused_by_argparse_naming_flag_and_value(argv, flag, value, words, capsys, monkeypatch):
    def must_not_run(*a, **k):
        raise AssertionError("the study ran")

    monkeypatch.setattr(available()["spc"], "run", must_not_run)
    with pytest.raises(SystemExit) as exc:
        main(["study", "spc", *argv])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert f"{flag} must" in err or f"{flag} needs" in err, err
    assert value in err and words in err, err
    assert "PlatformDelay" not in err and "ExtraMode" not in err, err


def test_spc_settle_minimum_is_its_measures_windows():
    assert spc.FLAG_BOUNDS["settle"]["at_least"] == spc.RESIDUAL_DELAY + spc.RESIDUAL_TAIL


def test_spc_values_inside_the_bounds_still_parse():
    seen = vars(build_parser().parse_args(["study", "spc", "--delay-samples", "0", "--extra-mode", "1.5",
                                           "--extra-mode-damping", "0", "--settle", "0.2"]))
    assert seen["delay_samples"] == 0 and type(seen["delay_samples"]) is int
    assert seen["extra_mode"] == 1.5 and seen["extra_mode_damping"] == 0.0 and seen["settle"] == 0.2


def test_compare_settle_below_one_first_mode_period_is_refused_before_any_case(capsys, monkeypatch):
    def must_not_run(*a, **k):
        raise AssertionError("a case ran although --settle is too short")

    monkeypatch.setattr(C, "run_case", must_not_run)
    assert main(["study", "compare", "--settle", "0.01", "--cases", "I"]) == 2
    err = capsys.readouterr().err
    st = C.setup(C.StudyOptions())
    need = max(1.0 / st.f_n1, C.SETTLED_TAIL) + C.TRAJECTORY_PERIOD
    assert "--settle must be >= " in err and "got 0.01" in err and f"{need:.4g} s" in err, err
    assert 0.1 < need < 0.12  # puma560's f_n1 ≈ 9.36 Hz: one period ≈ 0.107 s
    with pytest.raises(PitomError, match="StudyOptions.settle must be >= "):
        C.run_study(C.StudyOptions(settle=0.05), (C.Case.I,))


def test_compare_cycle_time_is_on_the_trajectory_grid():
    assert 205 * 0.002 == 0.41000000000000003  # the float product the JSON showed
    assert C.on_trajectory_grid(205 * 0.002) == 0.41
    for k in range(0, 3000, 7):
        assert C.on_trajectory_grid(k * C.TRAJECTORY_PERIOD) == k / 500  # the float nearest k·T
        assert math.isclose(C.on_trajectory_grid(k * C.TRAJECTORY_PERIOD), k * C.TRAJECTORY_PERIOD, rel_tol=1e-15)
    assert C.on_trajectory_grid(0.4105) == 0.4105  # off the grid: unchanged
