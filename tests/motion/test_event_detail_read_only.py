"""Issue 11 leftovers, item 2: a MotionEvent's ``detail`` is read-only.

Before, the frozen event held a plain dict: ``ev.detail["used"] = 0.0`` or ``ev.detail.clear()`` changed
what the planner reported. Now the detail (made in ``_event`` and in ``MotionEvent.__post_init__``) refuses
every change with FrozenResultError, and still reads, prints, compares, pickles, copies and goes through
``dataclasses.asdict`` and JSON as the dict did."""

from __future__ import annotations

import copy
import dataclasses
import json
import pickle

import numpy as np
import pytest

import pitom
from pitom.errors import FrozenResultError, MotionError
from pitom.motion import MotionEvent, MoveJ, MoveL, plan_motion
from pitom.motion.trajectory import _event

_CHANGES = (lambda d: d.__setitem__("used", 0.0), lambda d: d.__delitem__("used"), lambda d: d.update(used=0.0),
            lambda d: d.pop("used"), lambda d: d.popitem(), lambda d: d.setdefault("new", 1), lambda d: d.clear())


def _ior(d):
    d |= {"used": 0.0}


@pytest.fixture(scope="module")
def events():
    r = pitom.load_robot("planar2")
    q0 = r.configurations["start"]
    qa = q0 + np.array([0.3, -0.2])
    tr = plan_motion(r, q0, [MoveJ(qa, 0.8, zone=0.02), MoveL(r.fk(qa + 0.1), 0.4), MoveJ(qa, 0.5)],
                     arrivals=[0.0, 0.1, 0.2])
    assert tr.events
    return tr.events


@pytest.mark.parametrize("change", [*_CHANGES, _ior])
def test_every_change_of_a_detail_is_refused(events, change):
    made = (MotionEvent("zone_shrunk", 1, 0.5, {"requested": 0.1, "used": 0.05, "reason": "r"}),
            _event("zone_shrunk", 1, 0.5, {"requested": 0.1, "used": 0.05, "reason": "r"}))
    for ev in (*events, *made):
        before = dict(ev.detail)
        with pytest.raises(FrozenResultError, match="MotionEvent.detail is read-only"):
            change(ev.detail)
        assert dict(ev.detail) == before


def test_a_detail_is_a_copy_and_reads_as_the_dict(events):
    given = {"requested": 0.1, "used": 0.05, "reason": "r"}
    for ev in (MotionEvent("zone_shrunk", 1, 0.5, given), _event("zone_shrunk", 1, 0.5, given)):
        assert ev.detail == given and ev.detail is not given and isinstance(ev.detail, dict)
        assert repr(ev) == "MotionEvent(kind='zone_shrunk', move_index=1, t=0.5, detail={'requested': 0.1, " \
                           "'used': 0.05, 'reason': 'r'})"
        given_copy = dict(given)
        given["used"] = 1.0  # the caller's dict stays its own
        assert ev.detail["used"] == 0.05
        given.update(given_copy)
        writable = ev.detail.copy()
        writable["used"] = 0.0
        assert type(writable) is dict and ev.detail["used"] == 0.05
    assert MotionEvent("stop", 0, 0.0).detail == {}
    with pytest.raises(MotionError, match="detail must be a mapping"):
        MotionEvent("stop", 0, 0.0, None)


def test_a_read_only_detail_pickles_copies_and_serializes(events):
    for ev in events:
        for clone in (pickle.loads(pickle.dumps(ev)), copy.copy(ev), copy.deepcopy(ev), dataclasses.replace(ev)):
            assert clone == ev and repr(clone) == repr(ev) and type(clone.detail) is type(ev.detail)
            with pytest.raises(FrozenResultError):
                clone.detail["x"] = 1
        assert dataclasses.asdict(ev)["detail"] == dict(ev.detail)
        assert json.loads(json.dumps(ev.detail)) == json.loads(json.dumps(dict(ev.detail)))
        assert ev == MotionEvent(ev.kind, ev.move_index, ev.t, dict(ev.detail))


def test_dicts_init_cannot_add_keys_later():
    # review22 F6: ev.detail.__init__(z=3) (dict's inherited __init__) added a key to the read-only detail
    from pitom.errors import FrozenResultError
    from pitom.motion.trajectory import _event

    ev = _event("replan", 0, 0.0, {"plans": 3})
    for call in (lambda: ev.detail.__init__(z=3), lambda: ev.detail.__init__({"z": 3}),
                 lambda: ev.detail.__init__([("z", 3)])):
        with pytest.raises(FrozenResultError):
            call()
    assert ev.detail == {"plans": 3}
