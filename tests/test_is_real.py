"""Issue 11 leftovers, item 3: one public real-scalar check, ``pitom.errors.is_real``, for every stage.

Before, the path stage (``pitom.path.cartesian._real``), the motion stage (``pitom.motion.moves._real``, the
Executor's inline tests of period and history) each had a copy, and ``pitom.control.reference`` imported the path
stage's private one. The accept / refuse set is the same as the copies' (asserted here value by value, through
each stage's public entry point)."""

from __future__ import annotations

import decimal
import fractions

import numpy as np
import pytest

import pitom
from pitom.errors import MotionError, PathError, SimulationError, is_real

ACCEPTED = (1, 2.5, fractions.Fraction(1, 500), np.float64(0.002), np.float32(0.25), np.float16(0.5), np.int8(3),
            np.int64(7), np.uint16(2), 10**30)
REFUSED = (True, False, np.bool_(True), np.bool_(False), "0.002", b"0.002", 0.002 + 0j, np.complex128(0.002),
           decimal.Decimal("0.002"), np.array(0.002), np.array([0.002]), [0.002], None, object())


@pytest.mark.parametrize("x", ACCEPTED, ids=repr)
def test_real_scalars_are_accepted(x):
    assert is_real(x) is True


@pytest.mark.parametrize("x", REFUSED, ids=repr)
def test_everything_else_is_refused(x):
    assert is_real(x) is False


def test_the_stages_use_the_one_check():
    from pitom.control import reference
    from pitom.motion import moves
    from pitom.path import cartesian

    assert moves._real is is_real and reference._real is is_real
    for x in (*ACCEPTED, *REFUSED):
        assert cartesian._real(x) is is_real(x)


@pytest.fixture(scope="module")
def planar2():
    return pitom.load_robot("planar2")


def _entry_points(robot):
    """(name, call(x), error type) of public checks of one scalar; each call takes a valid value as accepted."""
    from pitom.control import TrajectoryReference
    from pitom.motion import Executor, MoveJ, plan_motion

    q0 = robot.configurations["start"]
    tr = plan_motion(robot, q0, [MoveJ(q0 + 0.1, 1.0)])
    return (("Executor period", lambda x: Executor(robot, q0, period=x), MotionError),
            ("Executor history", lambda x: Executor(robot, q0, history=x), MotionError),
            ("MoveJ speed", lambda x: MoveJ(q0, speed=x), MotionError),
            ("MoveJ zone", lambda x: MoveJ(q0, zone=x), MotionError),
            ("TrajectoryReference period", lambda x: TrajectoryReference(tr, period=x), SimulationError))


@pytest.mark.parametrize("x", [fractions.Fraction(1, 2), np.float32(0.5), np.int64(1), 1, 0.5])
def test_entry_points_take_real_scalars(planar2, x):
    for name, call, _ in _entry_points(planar2):
        if name.startswith("MoveJ speed") and x > 1:
            continue
        call(x)


@pytest.mark.parametrize("x", [True, np.bool_(True), "0.5", 0.5 + 0j, np.complex64(0.5), decimal.Decimal("0.5"),
                               np.array(0.5), "none"], ids=repr)
def test_entry_points_refuse_the_rest_with_their_typed_error(planar2, x):
    x = None if isinstance(x, str) and x == "none" else x
    for name, call, err in _entry_points(planar2):
        if x is None and name == "Executor history":
            continue  # (None: keep the whole history)
        with pytest.raises(err):
            call(x)
    from pitom.path.cartesian import _check_options

    with pytest.raises(PathError, match="rotation_length must be a finite number"):
        _check_options("CartesianLine", {"rotation_length": x})


def test_an_int_beyond_a_float_is_not_a_quantity():
    # review22 F15: is_real(10 ** 400) was True, and the callers' math.isfinite then raised a bare OverflowError
    from fractions import Fraction

    import pitom
    from pitom.errors import MotionError, PitomError, is_real
    from pitom.job import RunOptions
    from pitom.motion import Executor, MoveL

    assert not is_real(10 ** 400) and not is_real(-(10 ** 400)) and not is_real(Fraction(10 ** 400, 3))
    assert is_real(10 ** 300) and is_real(Fraction(1, 3)) and is_real(2 ** 1023)
    robot = pitom.load_robot("puma560")
    q = robot.configuration("home")
    for make in (lambda: Executor(robot, q, period=10 ** 400), lambda: RunOptions(max_sim_time=10 ** 400),
                 lambda: MoveL(robot.fk(q), speed=10 ** 400)):
        with pytest.raises(PitomError):
            make()
    with pytest.raises(MotionError):
        Executor(robot, q, history=10 ** 400)


def test_safety_limits_name_a_following_error_no_float_holds():
    from pitom.errors import SimulationError
    from pitom.sim import SafetyLimits

    for bad in (10 ** 400, "0.01", object()):
        with pytest.raises(SimulationError, match="following_error"):
            SafetyLimits(following_error=bad)


def test_a_fraction_path_option_is_taken():
    # left's finding: a Fraction passed _real, then np.isfinite(Fraction) raised a bare TypeError
    from fractions import Fraction

    import numpy as np

    import pitom
    from pitom.errors import PathError
    from pitom.path import CartesianLine

    r = pitom.load_robot("puma560")
    q = np.array(r.configuration("home"))
    X = r.fk(q)
    X1 = X.copy()
    X1[:3, 3] += [0.05, 0.0, 0.0]
    a = CartesianLine(r, X, X1, q, rotation_length=Fraction(1, 10))
    b = CartesianLine(r, X, X1, q, rotation_length=0.1)
    assert a.length == b.length
    with pytest.raises(PathError, match="rotation_length"):
        CartesianLine(r, X, X1, q, rotation_length=Fraction(-1, 10))
