"""Review 15: the motion stage's public errors and events after bbb517e (PieceRefused, CheckFailed exported) and
lat5 (MotionEvent built without the frozen dataclass' setattr).

A public exception must survive what Python does with exceptions: ``pickle`` (a ProcessPoolExecutor worker hands
its exception back pickled), ``copy.copy`` / ``copy.deepcopy``. An exception whose ``__init__`` takes other arguments
than its ``args`` fails all three with a TypeError (BaseException.__reduce__ calls ``cls(*args)``): PieceRefused
(piece, message) and CheckFailed (path, move_index, message) did, until review 15 gave them a ``__reduce__``."""

from __future__ import annotations

import copy
import dataclasses
import pickle

import numpy as np
import pytest

import pitom
from pitom.errors import MotionError, PathError, PlanningError
from pitom.motion import CheckFailed, Executor, MotionEvent, MoveJ, PieceRefused, plan_motion
from pitom.motion.trajectory import _event
from pitom.path import CartesianSegment

from motion_support import thesis_jll

_CLONES = (("pickle", lambda e: pickle.loads(pickle.dumps(e))), ("copy", copy.copy), ("deepcopy", copy.deepcopy))


def _refused():
    r = pitom.load_robot("planar2-vertical")  # gravity alone exceeds 0.3 of τ_max (tests/motion/test_piece_refused)
    q0 = np.array([0.0, 1.5707963267948966])
    with pytest.raises(PieceRefused) as info:
        plan_motion(r, q0, [MoveJ(q0 + [0.3, 0.2], 0.5, 0.0)], torque_scale=0.3)
    return info.value


@pytest.mark.parametrize("how", [c[0] for c in _CLONES])
def test_piece_refused_survives_pickle_and_copy(how):
    exc = _refused()
    clone = dict(_CLONES)[how](exc)
    assert type(clone) is PieceRefused and isinstance(clone, MotionError)
    assert str(clone) == str(exc) and clone.args == exc.args
    assert (clone.move_index, clone.kind) == (exc.move_index, exc.kind) == (0, "joint")
    with pytest.raises(PieceRefused):  # and it is raised and caught as the original
        raise clone


def _check_failed(monkeypatch):
    r, q0, moves = thesis_jll(0.5)

    def fail(self):
        raise PathError(f"{self._name} at s = 0.4: the path leaves the workspace (test)")

    monkeypatch.setattr(CartesianSegment, "check_dense", fail)
    with pytest.raises(CheckFailed) as info:
        plan_motion(r, q0, moves)
    monkeypatch.undo()
    return info.value


def test_check_failed_survives_copy(monkeypatch):
    """copy.copy (the path shared). Its pickle and deepcopy reach the path's Robot, which does not pickle
    (``configurations`` is a mappingproxy: a limitation of pitom.robot, not of the exception)."""
    exc = _check_failed(monkeypatch)
    clone = copy.copy(exc)
    assert type(clone) is CheckFailed and str(clone) == str(exc) and clone.args == exc.args
    assert clone.move_index == exc.move_index == 1 and clone.path is exc.path
    state = exc.__reduce__()[2]
    assert set(state) == {"path", "move_index", "args"} and state["args"] == exc.args


def test_executor_submit_raises_the_public_piece_refused_and_goes_on():
    """Online (Executor.submit): a refused joint move is the public PieceRefused naming the move; the executor
    continues as before (its docstring), and a plannable move submitted next is executed."""
    r = pitom.load_robot("planar2-vertical")
    up = np.array([1.5707963267948966, 0.0])  # upright: gravity ≈ 0 (test_piece_refused's second program)
    ex = Executor(r, up, torque_scale=0.3)
    ex.submit(MoveJ(up + [-0.2, 0.0], 0.5, 0.0))
    for _ in range(5):
        ex.step()
    with pytest.raises(PieceRefused) as info:
        ex.submit(MoveJ(up + [-0.77, 0.0], 0.5, 0.0))  # |G_1| ≈ 214 N·m at the end: refused
    assert (info.value.move_index, info.value.kind) == (1, "joint")
    assert isinstance(info.value.__cause__, PlanningError)
    ex.submit(MoveJ(up + [-0.3, 0.0], 0.5, 0.0))  # (plannable after the first: plan_motion plans both)
    while not ex.done:
        ex.step()
    assert np.allclose(ex.q_now(), up + [-0.3, 0.0], atol=1e-9)


def test_events_equal_the_dataclass_constructor():
    """_event's MotionEvent against MotionEvent(...): fields, equality, repr, vars order, pickle, copies, replace,
    asdict, frozen, unhashable (detail is a dict) as the constructor's, and a detail dict of its own."""
    detail = {"requested": 0.02, "used": 0.01, "reason": "x"}
    a, b = _event("zone_shrunk", 2, 0.25, dict(detail)), MotionEvent("zone_shrunk", 2, 0.25, dict(detail))
    assert type(a) is MotionEvent and a == b and repr(a) == repr(b) and list(vars(a).items()) == list(vars(b).items())
    for clone in (pickle.loads(pickle.dumps(a)), copy.copy(a), copy.deepcopy(a), dataclasses.replace(a)):
        assert clone == b and type(clone) is MotionEvent
    assert dataclasses.asdict(a) == dataclasses.asdict(b)
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.t = 1.0
    for ev in (a, b):
        with pytest.raises(TypeError):
            hash(ev)
    r, q0, moves = thesis_jll(0.5)
    tr = plan_motion(r, q0, moves)
    events = tr.events
    assert events and all(type(e) is MotionEvent for e in events)
    ids = [id(e.detail) for e in events]
    assert len(set(ids)) == len(ids)  # no detail dict shared by two events (a user's edit stays in its event)
    for e in events:
        assert e == MotionEvent(e.kind, e.move_index, e.t, dict(e.detail))
        assert pickle.loads(pickle.dumps(e)) == e
