"""Issue 11 leftovers, item 1: the public results of motion are frozen with one typed error.

Before, a Trajectory raised MotionError on assignment while its MotionSegment and MotionEvent raised
``dataclasses.FrozenInstanceError`` (not a PitomError). Now all three raise
:class:`pitom.errors.FrozenResultError` (a PitomError, a FrozenInstanceError and so an AttributeError)
naming the class and the attribute."""

from __future__ import annotations

import copy
import dataclasses
import pickle

import numpy as np
import pytest

import pitom
from pitom.errors import FrozenResultError, PitomError
from pitom.motion import MotionEvent, MotionSegment, MoveJ, MoveL, Trajectory, plan_motion


@pytest.fixture(scope="module")
def traj():
    r = pitom.load_robot("planar2")
    q0 = r.configurations["start"]
    qa = q0 + np.array([0.3, -0.2])
    X = r.fk(qa + np.array([0.1, 0.1]))
    return plan_motion(r, q0, [MoveJ(qa, 0.8, zone=0.02), MoveL(X, 0.4, zone=0.0)], arrivals=[0.0, 0.1])  # (a replan)


def _refused(obj, name):
    cls = type(obj).__name__
    with pytest.raises(FrozenResultError, match=f"{cls} is frozen .'{name}' cannot be set.: plan the changed"):
        setattr(obj, name, 0.0)
    with pytest.raises(FrozenResultError, match=f"{cls} is frozen .'{name}' cannot be deleted"):
        delattr(obj, name)


def test_segments_events_and_the_trajectory_raise_one_typed_error(traj):
    assert traj.segments and traj.events
    samples = traj.at_time(np.linspace(0.0, traj.duration, 31))
    for obj, names in ((traj, ("duration", "segments", "new")), (traj.segments[0], ("t_end", "plan", "new")),
                       (traj.events[0], ("kind", "detail", "t", "new"))):
        for name in names:
            _refused(obj, name)
            for catch in (PitomError, AttributeError, dataclasses.FrozenInstanceError):
                with pytest.raises(catch):
                    setattr(obj, name, 1)
    for a, b in zip(samples, traj.at_time(np.linspace(0.0, traj.duration, 31))):
        np.testing.assert_array_equal(a, b)


def test_constructors_replace_pickle_and_copies_still_work(traj):
    seg = traj.segments[0]
    ev = MotionEvent("zone_shrunk", 1, 0.5, {"requested": 0.1, "used": 0.05, "reason": "r"})
    assert ev.kind == "zone_shrunk" and ev.detail["used"] == 0.05
    seg2 = dataclasses.replace(seg, t_end=seg.t_end + 1.0)
    assert type(seg2) is MotionSegment and seg2.t_end == seg.t_end + 1.0 and seg2.plan is seg.plan
    for obj in (seg, ev, traj.events[0]):
        for clone in (pickle.loads(pickle.dumps(obj)), copy.copy(obj), copy.deepcopy(obj)):
            assert type(clone) is type(obj) and vars(clone).keys() == vars(obj).keys()
            _refused(clone, "t_end" if type(obj) is MotionSegment else "t")
    t = np.linspace(0.0, traj.duration, 19)
    for other in (pickle.loads(pickle.dumps(traj)), copy.deepcopy(traj)):
        assert type(other) is Trajectory
        for a, b in zip(traj.at_time(t), other.at_time(t)):
            np.testing.assert_array_equal(a, b)
        _refused(other, "events")
