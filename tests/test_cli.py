"""The command line: robots, modes, demo (the main job) and typed errors as exit code 2."""

import json

import numpy as np
import pytest

from pitom.cli import main


def test_robots_lists_bundled_with_modes(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    for name in ("planar2", "puma560", "heavy6"):
        assert name in out
    assert "10.00, 21.00" in out  # puma560's two lowest modes at home (= qn)


def test_modes_at_a_named_and_an_explicit_configuration(capsys):
    assert main(["modes", "planar2"]) == 0
    out = capsys.readouterr().out
    assert "10.000" in out and "21.500" in out
    assert main(["modes", "planar2", "--q", "0", "0"]) == 0
    assert "q = [0. 0.]" in capsys.readouterr().out


def test_bad_input_is_a_clear_error(capsys):
    assert main(["modes", "planar2", "--q", "0"]) == 2
    assert "--q needs 2 values" in capsys.readouterr().err
    assert main(["modes", "nosuchrobot"]) == 2
    assert "unknown robot" in capsys.readouterr().err


def test_demo_runs_and_writes_a_figure(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "residual TCP vibration" in out
    assert (tmp_path / "demo.png").stat().st_size > 10_000


def test_demo_result_shows_the_tvp_exciting_the_link_mode():
    """The industrial default on a TVP leaves a residual vibration at the lowest mode (Section 3.3)."""
    from pitom.demo import run_demo

    res = run_demo(out=None)
    assert res.stop_reason.startswith("completed")
    assert 1e-4 < res.tcp_vibration < 0.05  # [m]: visible, but the run is stable
    assert res.lowest_modes[0] == pytest.approx(10.0, rel=1e-3)
