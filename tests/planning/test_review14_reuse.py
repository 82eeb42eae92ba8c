"""Review 14 of latplan's plan parts (65b1c3b, 2dfef9b): the driver's times reused where the dense guarantee kept
the shape are the times computed from that shape; lazily built parts survive pickling and copying unbuilt and
agree with the eagerly read ones when read from several threads at once.
"""
from __future__ import annotations

import copy
import pickle
import threading

import numpy as np
import pytest

import pitom
from pitom.planning import PlannerMode, plan_segment
from pitom.planning import tvp
from test_plan_valid import _path, _record, _requests


def _plans(n, seed, mode=PlannerMode.GUARANTEED):
    rng = np.random.default_rng(seed)
    out = []
    robots = {}
    for name, kind, sd0, sdf, cap, knots, scale in _requests(rng, n):
        robot = robots.setdefault(name, pitom.load_robot(name))
        path = _path(robot, kind, rng)
        out.append(lambda robot=robot, path=path, sd0=sd0, sdf=sdf, cap=cap, knots=knots, scale=scale: plan_segment(
            robot, path, sd0, sdf, sd_max=cap, klc_knots=knots, torque_scale=scale, mode=mode))
    return out


def _outcome(call):
    try:
        return ("plan", _record(call()))
    except pitom.errors.PitomError as exc:
        return ("error", type(exc).__name__, str(exc))


@pytest.mark.portable
def test_the_reused_driver_times_are_the_times_of_the_kept_shape(monkeypatch):
    """2dfef9b: where _same_floats(shape after the guarantee, thesis shape) the driver's t_a, t_c, t_f, ramps and
    checkpoints are taken. The same requests with the reuse switched off (every plan's times and checkpoints computed
    from its final shape) give the same plans bit for bit; both branches are exercised."""
    calls = _plans(36, 1414)
    taken = []
    real = tvp._same_floats

    def counting(a, b):
        r = real(a, b)
        taken.append(r)
        return r

    monkeypatch.setattr(tvp, "_same_floats", counting)
    reused = [_outcome(c) for c in calls]
    assert any(taken) and not all(taken), (sum(taken), len(taken))
    monkeypatch.setattr(tvp, "_same_floats", lambda a, b: False)
    computed = [_outcome(c) for c in calls]
    for k, (a, b) in enumerate(zip(reused, computed)):
        assert a == b, k


def test_lazy_parts_survive_pickling_and_copying_unbuilt():
    """A plan pickled, copied or deep-copied before any lazy part is read builds the same parts as the original
    (the report, its lowerings, the checkpoints, the KLC)."""
    for call in _plans(18, 2414):
        try:
            plan = call()
        except pitom.errors.PitomError:
            continue
        clones = [pickle.loads(pickle.dumps(plan)), copy.copy(plan), copy.deepcopy(plan)]
        ref = _record(plan)
        for c in clones:
            assert _record(c) == ref


def test_lazy_parts_read_from_several_threads_agree():
    """Fresh plans whose lazy parts are read by 4 threads at once give every thread the parts an eager read gives."""
    calls = [c for c in _plans(12, 3414)]
    fresh, refs = [], []
    for call in calls:
        try:
            fresh.append(call())
            refs.append(_record(call()))
        except pitom.errors.PitomError:
            continue
    results = [[None] * len(fresh) for _ in range(4)]
    start = threading.Barrier(4)

    def work(j):
        start.wait()
        for k, p in enumerate(fresh):
            results[j][k] = _record(p)

    threads = [threading.Thread(target=work, args=(j,)) for j in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for j in range(4):
        assert results[j] == refs
