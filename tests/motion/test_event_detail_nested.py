"""Issue 11 leftovers, item 3: the values inside a MotionEvent's ``detail`` are read-only too.

Before, ``detail`` refused its own changes but its values were the planner's objects: a ``stop`` event's
``moves_not_reached`` list could be appended to (``ev.detail["moves_not_reached"].append(9)`` changed the reported
event, review22 F6), as could a list, dict or array given to ``MotionEvent``. Now a list is a read-only list, a dict
a read-only detail, an array a read-only copy (made where the events are built: ``_event`` and
``MotionEvent.__post_init__``), and repr, equality, pickling, copies, ``dataclasses.asdict``, JSON and the run
record's events read as before."""

from __future__ import annotations

import copy
import dataclasses
import json
import pickle

import numpy as np
import pytest

from pitom.errors import FrozenResultError
from pitom.job.record import _clean
from pitom.motion import Executor, MotionEvent
from pitom.motion.trajectory import _event

from motion_support import thesis_jll

_LIST_CHANGES = (lambda x: x.append(9), lambda x: x.extend([9]), lambda x: x.insert(0, 9), lambda x: x.remove(x[0]),
                 lambda x: x.pop(), lambda x: x.clear(), lambda x: x.sort(), lambda x: x.reverse(),
                 lambda x: x.__setitem__(0, 9), lambda x: x.__delitem__(0), lambda x: x.__setitem__(slice(0, 1), [9]),
                 lambda x: x.__iadd__([9]), lambda x: x.__imul__(2), lambda x: x.__init__([9]))


@pytest.fixture(scope="module")
def stop_event():
    """A real ``stop`` event (the Executor stopped before a line that failed its dense check), whose detail holds
    the list of the moves not reached."""
    from pitom.errors import PathError

    r, q0, moves = thesis_jll(0.5)
    ex = Executor(r, q0)
    for mv in moves:
        ex.submit(mv)
    bad = ex._planner.moves[2].raw

    def fail():
        raise PathError("the path leaves the workspace (test)")

    bad.check_dense = fail
    while not ex.done:
        ex.step()
    stops = [e for e in ex.trajectory().events if e.kind == "stop"]
    assert len(stops) == 1 and stops[0].detail["moves_not_reached"]
    return stops[0]


@pytest.mark.parametrize("change", _LIST_CHANGES)
def test_the_moves_not_reached_cannot_change(stop_event, change):
    before = list(stop_event.detail["moves_not_reached"])
    with pytest.raises(FrozenResultError, match="MotionEvent.detail is read-only"):
        change(stop_event.detail["moves_not_reached"])
    assert stop_event.detail["moves_not_reached"] == before


def test_nested_values_of_a_made_event_are_read_only():
    given = {"moves": [1, [2, 3]], "sub": {"x": [4], "y": 1.0}, "arr": np.arange(3.0), "pair": ([5], 6), "set": {7}}
    for ev in (MotionEvent("stop", 1, 0.5, given), _event("stop", 1, 0.5, given)):
        d = ev.detail
        for change in (lambda: d["moves"].append(0), lambda: d["moves"][1].append(0), lambda: d["sub"].update(z=0),
                       lambda: d["sub"]["x"].append(0), lambda: d["pair"][0].append(0)):
            with pytest.raises(FrozenResultError):
                change()
        with pytest.raises(ValueError, match="read-only"):
            d["arr"][0] = 9.0
        assert type(d["set"]) is frozenset and d["set"] == {7}
        given["moves"].append(8)  # the caller's values stay its own (copies)
        given["arr"][0] = 9.0
        assert d["moves"] == [1, [2, 3]] and d["arr"][0] == 0.0
        given["moves"].pop()
        given["arr"][0] = 0.0
        writable = d["moves"].copy()
        writable.append(0)
        assert type(writable) is list and type(d["moves"] + [0]) is list


def test_reads_prints_compares_pickles_as_before(stop_event):
    ev = stop_event
    lst = ev.detail["moves_not_reached"]
    plain = list(lst)
    assert lst == plain and isinstance(lst, list) and repr(lst) == repr(plain)
    assert repr(ev.detail) == repr(dict(ev.detail)) and "'moves_not_reached': [" in repr(ev)
    for clone in (pickle.loads(pickle.dumps(ev)), copy.copy(ev), copy.deepcopy(ev), dataclasses.replace(ev)):
        assert clone == ev and repr(clone) == repr(ev)
        with pytest.raises(FrozenResultError):
            clone.detail["moves_not_reached"].append(9)
    assert dataclasses.asdict(ev)["detail"] == dict(ev.detail)
    assert json.dumps(ev.detail) == json.dumps({k: (list(v) if isinstance(v, list) else v) for k, v in ev.detail.items()})
    assert _clean(dict(ev.detail)) == {k: (list(v) if isinstance(v, list) else v) for k, v in ev.detail.items()}
    assert ev == MotionEvent(ev.kind, ev.move_index, ev.t, {**ev.detail, "moves_not_reached": plain})
