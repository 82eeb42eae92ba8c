"""Inputs the fuzz properties found escaping the contract in pitom/path/cartesian.py (issue 10, item 3),
fixed since: regression tests (before the fix: TypeError from solver_for, and a 10**5-point check that ran
past the 1 s contract)."""

from __future__ import annotations

import signal
import time

import pytest

from pitom.errors import PitomError
from pitom.path import CartesianArc, CartesianBezier, CartesianLine

from fuzz_support import TIME_LIMIT, robot


class Overran(Exception):
    """The call ran past the contract's time limit (raised by a timer in the test)."""


def _interrupted_after(seconds, call, *args, **kwargs):
    """call(...) with a timer that raises Overran in it after ``seconds`` (the main thread's SIGALRM)."""
    def on_alarm(signum, frame):
        raise Overran(f"still running after {seconds} s")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        return call(*args, **kwargs)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old)


def _line_args():
    r = robot("puma560")
    q = r.configuration("home")
    return r, r.fk(q), r.fk(q + 0.1), q


@pytest.mark.parametrize("bad", ["puma560", None, 3])
def test_cartesian_segments_with_a_robot_that_is_not_a_robot(bad):
    _, X0, X1, q = _line_args()
    with pytest.raises(PitomError):
        CartesianLine(bad, X0, X1, q)
    with pytest.raises(PitomError):
        CartesianArc(bad, X0, 0.5 * (X0[:3, 3] + X1[:3, 3]) + 0.01, X1, q)
    with pytest.raises(PitomError):
        CartesianBezier(bad, X0, X1, [0.5 * (X0[:3, 3] + X1[:3, 3]) + 0.01], q)


def test_an_absurd_check_point_count_is_refused_up_front():
    r, X0, X1, q = _line_args()
    t0 = time.perf_counter()
    with pytest.raises(PitomError, match="check_points"):
        _interrupted_after(TIME_LIMIT, CartesianLine, r, X0, X1, q, check_points=10**5)
    assert time.perf_counter() - t0 < TIME_LIMIT
