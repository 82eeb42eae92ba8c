"""Progress on stderr where it is not a terminal (a log file, a pipe, ``2>&1``): whole lines, never a tqdm frame
redrawn with carriage returns (user trial 2, D9: the bar stayed at 0 % and the summary table was glued to it)."""

from __future__ import annotations

import time

import pytest

from pitom import cli


@pytest.fixture
def pipe(monkeypatch, capsys):
    """stderr as pytest captures it: not a terminal (as a log file or a pipe)."""
    monkeypatch.setattr(cli, "_LOG_EVERY", 0.0)
    assert not cli.sys.stderr.isatty()
    return capsys


def test_run_progress_writes_whole_lines_off_a_terminal(pipe):
    bar = cli._RunProgress()
    bar("total", 2.0)
    for _ in range(4):
        bar("step", 0.5)
    bar.close()
    text = pipe.readouterr().err
    assert "\r" not in text and text.endswith("\n")
    lines = text.splitlines()
    assert len(lines) == 4
    assert lines[0].startswith("simulating:  25% (0.5/2.0 s simulated")
    assert lines[-1].startswith("simulating: 100% (2.0/2.0 s simulated")


def test_run_progress_total_grows_when_the_estimate_was_short(pipe):
    bar = cli._RunProgress()
    bar("total", 1.0)
    bar("step", 1.5)
    assert pipe.readouterr().err.startswith("simulating: 100% (1.5/1.5 s simulated")


def test_heartbeat_writes_whole_lines_off_a_terminal(pipe, monkeypatch):
    monkeypatch.setattr(cli, "_LOG_EVERY", 0.05)
    with cli._Heartbeat("pitom study x: running", after=0.0):
        time.sleep(0.3)
    text = pipe.readouterr().err
    assert "\r" not in text and text.endswith("\n")
    assert text.splitlines()[0].startswith("pitom study x: running: ")
    assert text.splitlines()[0].endswith(" s elapsed")
