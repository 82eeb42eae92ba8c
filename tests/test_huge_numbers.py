"""Issue 11 leftovers, item 4: a refused huge number is named short in its typed error.

``pitom.errors.is_real`` refuses an int beyond a float's range (``10 ** 400``), and the callers' typed messages then
printed the whole 401-digit integer (review22). They now show a refused value through ``pitom.errors.shown``: an
integer of more than 20 digits as "an integer of N digits", any repr longer than 80 characters cut with its length.
Each public entry given 10 ** 400 raises its typed error naming the parameter, in less than 300 characters."""

from __future__ import annotations

import argparse
from fractions import Fraction

import numpy as np
import pytest

import pitom
from pitom.errors import PitomError, shown

HUGE = 10 ** 400
MAX_MESSAGE = 300


def _puma():
    r = pitom.load_robot("puma560")
    q0 = np.array(r.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])
    return r, q0


def _line(**opts):
    from pitom.path import CartesianLine

    r, q0 = _puma()
    X0 = r.fk(q0)
    X1 = X0.copy()
    X1[0, 3] += 0.05
    return CartesianLine(r, X0, X1, q0, **opts)


def _traj():
    from pitom.motion import MoveJ, plan_motion

    r, q0 = _puma()
    return plan_motion(r, q0, [MoveJ(q0 + 0.05, 0.5)])


def _reference(**kw):
    from pitom.control import TrajectoryReference

    return TrajectoryReference(_traj(), **kw)


def _executor(**kw):
    from pitom.motion import Executor

    r, q0 = _puma()
    return Executor(r, q0, warm=False, **kw)


def _plan_motion(**kw):
    from pitom.motion import MoveJ, plan_motion

    r, q0 = _puma()
    return plan_motion(r, q0, [MoveJ(q0 + 0.05, 0.5)], **kw)


def _fspc():
    from pitom.control import FSPC, SPCGains

    return FSPC(pitom.load_robot("planar2"), SPCGains.design(5.0), joints=HUGE)


def _scurve():
    from pitom.path import JointLine
    from pitom.planning.scurve import plan_scurve

    r = pitom.load_robot("planar2")
    q0 = r.configurations["start"]
    return plan_scurve(r, JointLine(q0, q0 + 0.1, robot=r), first_mode_hz=HUGE)


def _plan_segment():
    from pitom.path import JointLine

    r = pitom.load_robot("planar2")
    q0 = r.configurations["start"]
    return pitom.plan_segment(r, JointLine(q0, q0 + 0.1, robot=r), HUGE, 0.0)


def _run_options(**kw):
    from pitom.job.pipeline import RunOptions

    return RunOptions(**kw)


def _safety(**kw):
    from pitom.sim.loop import SafetyLimits

    return SafetyLimits(**kw)


def _moves(kind, **kw):
    from pitom.motion import MoveC, MoveJ, MoveL

    r, q0 = _puma()
    X = r.fk(q0)
    return {"MoveJ": lambda: MoveJ(q0, **{"speed": 0.5, **kw}), "MoveL": lambda: MoveL(X, **{"speed": 0.5, **kw}),
            "MoveC": lambda: MoveC(X[:3, 3] + 0.01, X, **{"speed": 0.5, **kw})}[kind]()


def _shaping(kind):
    from pitom.shaping import DoubleSma, Sma, Zv

    return {"Sma": lambda: Sma(HUGE, 0.05), "Sma window": lambda: Sma(0.002, HUGE),
            "DoubleSma": lambda: DoubleSma(0.002, HUGE, 0.03), "Zv": lambda: Zv(0.002, HUGE)}[kind]()


CASES = {
    "Executor period": (lambda: _executor(period=HUGE), "period"),
    "Executor history": (lambda: _executor(history=HUGE), "history"),
    "MoveJ speed": (lambda: _moves("MoveJ", speed=HUGE), "speed"),
    "MoveJ zone": (lambda: _moves("MoveJ", zone=HUGE), "zone"),
    "MoveL speed": (lambda: _moves("MoveL", speed=HUGE), "speed"),
    "MoveL zone": (lambda: _moves("MoveL", zone=HUGE), "zone"),
    "MoveC speed": (lambda: _moves("MoveC", speed=HUGE), "speed"),
    "plan_motion torque_scale": (lambda: _plan_motion(torque_scale=HUGE), "torque_scale"),
    "plan_motion arrivals": (lambda: _plan_motion(arrivals=[HUGE]), "arrival"),
    "TrajectoryReference period": (lambda: _reference(period=HUGE), "period"),
    "TrajectoryReference.sample t": (lambda: _reference().sample(HUGE), "t must be"),
    "Sma period": (lambda: _shaping("Sma"), "period"),
    "Sma window": (lambda: _shaping("Sma window"), "window"),
    "DoubleSma": (lambda: _shaping("DoubleSma"), "window"),
    "Zv frequency": (lambda: _shaping("Zv"), "frequency_hz"),
    "CartesianLine singular_tol": (lambda: _line(singular_tol=HUGE), "singular_tol"),
    "CartesianLine check_points": (lambda: _line(check_points=HUGE), "check_points"),
    "RunOptions max_sim_time": (lambda: _run_options(max_sim_time=HUGE), "max_sim_time"),
    "RunOptions auto_candidates": (lambda: _run_options(auto_candidates=(HUGE,)), "auto_candidates"),
    "RunOptions torque_scale": (lambda: _run_options(torque_scale=HUGE), "torque_scale"),
    "SafetyLimits following_error": (lambda: _safety(following_error=HUGE), "following_error"),
    "SafetyLimits saturation_time": (lambda: _safety(saturation_time=HUGE), "saturation_time"),  # (passed `> 0`)
    "SafetyLimits runaway_factor": (lambda: _safety(runaway_factor=HUGE), "runaway_factor"),
    "FSPC joints": (_fspc, "joints"),
    "plan_scurve first_mode_hz": (_scurve, "first_mode_hz"),
    "plan_segment sd0": (_plan_segment, "sd0"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_huge_integer_gets_a_short_typed_message_naming_the_parameter(case):
    call, name = CASES[case]
    with pytest.raises(PitomError) as info:
        call()
    msg = str(info.value)
    assert name in msg and len(msg) < MAX_MESSAGE, msg[:400]
    assert "0" * 30 not in msg  # (no run of the integer's digits)


@pytest.mark.parametrize("flag", ["--torque-scale", "--max-sim-time"])
def test_the_cli_flags_name_a_huge_number_short(flag):
    from pitom.cli import _number, _parse_prefilter, _parse_speeds

    text = str(HUGE)
    with pytest.raises(argparse.ArgumentTypeError) as info:
        _number(flag, positive=True)(text)
    assert flag in str(info.value) and len(str(info.value)) < MAX_MESSAGE
    for parse, name in ((_parse_speeds, "--speeds"), (_parse_prefilter, "--prefilter")):
        with pytest.raises(PitomError) as info:
            parse(text + "x")
        assert name in str(info.value) and len(str(info.value)) < MAX_MESSAGE


def test_shown():
    assert shown(HUGE) == "an integer of 401 digits" and shown(-HUGE) == "a negative integer of 401 digits"
    assert shown(np.int64(10 ** 18)) == repr(np.int64(10 ** 18)) and shown(10 ** 20) == "an integer of 21 digits"
    assert shown(Fraction(HUGE, 3)) == "a Fraction of 401/1 digits"
    for ordinary in (0.1, 3, "0.1", None, True, np.float32(2.5), (1, 2.0), [0.25], Fraction(1, 3), float("inf")):
        assert shown(ordinary) == repr(ordinary)
    long = "x" * 500
    assert shown(long) == repr(long)[:80] + "… (502 characters)"
    assert shown((HUGE, 0.5)) == "(an integer of 401 digits, 0.5)" and shown([HUGE]) == "[an integer of 401 digits]"
    assert shown((HUGE,)) == "(an integer of 401 digits,)" and shown(tuple(range(12))) == "(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, …)"
    assert shown((HUGE,) * 5).endswith("characters)") and len(shown((HUGE,) * 5)) < 110

    class Bad:
        def __repr__(self):
            raise RuntimeError("no repr")

    assert shown(Bad()) == "a Bad"
    import sys

    limit = sys.get_int_max_str_digits() if hasattr(sys, "get_int_max_str_digits") else 0
    if limit:  # beyond Python's int → str limit the count is estimated
        assert shown(10 ** (limit + 10)).startswith("an integer of about ")
