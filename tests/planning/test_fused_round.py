"""The default mode's driver and first dense round in one compiled call (:func:`pitom.planning._driver.plan_dense`,
task fuse): the plan equals the two-call route's (``tvp._FUSE = False``: :func:`pitom.planning._driver.plan`, then
every round from :func:`pitom.planning.tvp._guarantee`) on seeded puma560 and heavy6 Cartesian lines, arcs and
blend transitions with boundary speeds and torque scales — in all three ways Python goes on after the call: the
round accepted in the call (no ``_guarantee``), a rescale found but not accepted as it is (``_rounds`` goes on from
the call's round 0), and no rescale or a failed sample (``_guarantee`` runs round 0 again, from the thesis plan).
The last two are also forced, by marking the call's round as failed, to show Python never takes a failed round's
outcome. The same kernels run in the same order on both routes; the tolerance is a rounding margin."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pitom
from pitom.errors import PathError, PitomError
from pitom.path import CartesianArc, CartesianLine, blend_transition
from pitom.planning import TVPPlanner, _driver, tvp

FIELDS = ("duration", "t_a", "t_c", "t_f", "s_a", "s_c", "sd0", "sdf", "sd_cruise", "sdd_start", "sdd_end",
          "verify_torque_ratio", "verify_speed_ratio", "dynamics_evaluations", "extra_dynamics_evaluations",
          "path_evaluations")


def _fields(planner, path, sd0, sdf):
    try:
        plan = planner.plan(path, sd0, sdf)
    except PitomError as exc:
        return (type(exc).__name__, str(exc))
    out = tuple(float(getattr(plan, f)) for f in FIELDS)
    return out + tuple((ev.what, ev.cause) for ev in plan.report.lowerings)


def _same(a, b, what):
    assert len(a) == len(b), (what, a, b)
    if isinstance(a[0], str) or isinstance(b[0], str):
        assert a == b, (what, a, b)
        return
    for f, x, y in zip(FIELDS + ("lowering",) * 20, a, b):
        if isinstance(x, tuple):
            assert x == y, (what, f, x, y)
        else:
            assert abs(x - y) <= 1e-12 * max(1.0, abs(y)) or (x != x and y != y), (what, f, x, y)


def _segments(robot, rng, n):
    base = np.array(robot.configurations["qn" if "qn" in robot.configurations else "home"], dtype=float)
    out = []
    while len(out) < n:
        q0 = np.clip(base + rng.uniform(-0.5, 0.5, robot.dof), robot.limits.q_min + 0.1, robot.limits.q_max - 0.1)
        X0 = robot.fk(q0)
        X1 = X0.copy()
        a = rng.standard_normal(3)
        a *= rng.uniform(0.05, 0.25) / np.linalg.norm(a)
        X1[:3, 3] += a
        axis = rng.standard_normal(3)
        X1[:3, :3] = pin.exp3(axis / np.linalg.norm(axis) * rng.uniform(0.0, 0.6)) @ X0[:3, :3]
        kind = len(out) % 3
        try:
            if kind == 0:
                out.append(CartesianLine(robot, X0, X1, q0, lazy_check=True))
            elif kind == 1:
                b = rng.standard_normal(3)
                b -= (b @ a) / (a @ a) * a
                b *= rng.uniform(0.2, 0.6) * np.linalg.norm(a) / np.linalg.norm(b)
                out.append(CartesianArc(robot, X0, X0[:3, 3] + 0.5 * a + b, X1, q0, lazy_check=True))
            else:
                l1 = CartesianLine(robot, X0, X1, q0, lazy_check=True)
                X2 = X1.copy()
                X2[:3, 3] += rng.uniform(0.05, 0.2) * np.cross(a / np.linalg.norm(a), rng.standard_normal(3))
                l2 = CartesianLine(robot, X1, X2, l1.q_end, lazy_check=True)
                out.append(blend_transition(l1, l2, 0.02, robot=robot)[0])
        except PathError:
            continue
    return out


def _spy(monkeypatch):
    """Counts of how each default plan's guarantee went on after the one-call route."""
    seen = {"guarantee": 0, "continued": 0, "again": 0, "plans": 0}
    guarantee, dense = tvp._guarantee, tvp._plan_dense

    def dense_spy(*args):
        code = dense(*args)
        seen["plans"] += code == _driver.C_DONE
        return code

    def guarantee_spy(*args, **kw):
        seen["guarantee"] += 1
        first = args[6] if len(args) > 6 else kw.get("first")
        seen["continued" if first is not None else "again"] += 1
        return guarantee(*args, **kw)

    monkeypatch.setattr(tvp, "_plan_dense", dense_spy)
    monkeypatch.setattr(tvp, "_guarantee", guarantee_spy)
    return seen


@pytest.mark.parametrize("name", ["puma560", "heavy6"])
def test_one_call_route_equals_two_calls_on_seeded_segments(monkeypatch, name):
    robot = pitom.load_robot(name)
    rng = np.random.default_rng([13, 0])
    requests = []
    for p in _segments(robot, rng, 12):  # rest to rest, fast boundaries on a scaled torque, a start at ts 0.5
        requests += [(p, 0.0, 0.0, 1.0), (p, float(rng.uniform(3, 10)), float(rng.uniform(3, 10)),
                                          float(rng.uniform(0.4, 1.0))), (p, float(rng.uniform(0, 3)), 0.0, 0.5)]
    seen = _spy(monkeypatch)
    fused = [_fields(TVPPlanner(robot, torque_scale=ts), p, sd0, sdf) for p, sd0, sdf, ts in requests]
    counts = dict(seen)
    monkeypatch.setattr(tvp, "_FUSE", False)
    for i, (p, sd0, sdf, ts) in enumerate(requests):
        _same(fused[i], _fields(TVPPlanner(robot, torque_scale=ts), p, sd0, sdf), (name, i, sd0, sdf, ts))
    # the one-call route ran on every plan whose driver finished; its round was accepted in the call on most, and
    # Python went on from it on some (the seeds are chosen so that this set reaches both)
    assert counts["plans"] >= len(requests) - 8, counts
    assert counts["guarantee"] < counts["plans"], counts
    assert counts["continued"] >= 1, counts


@pytest.mark.parametrize("slot, value", [(_driver.G_CODE, 1.0), (_driver.G_OK, 0.0)])
def test_a_failed_round_in_the_call_is_run_again_in_python(monkeypatch, slot, value):
    """The call's round marked failed (a sample it could not evaluate: code ≠ 0; no rescale: ok 0): Python does not use
    its outcome, _guarantee runs round 0 again from the thesis plan — the plan of the two-call route."""
    robot = pitom.load_robot("puma560")
    segs = _segments(robot, np.random.default_rng(7), 6)
    dense = tvp._plan_dense
    for sd0, sdf in ((0.0, 0.0), (4.0, 1.5)):
        for p in segs:
            planner = TVPPlanner(robot)

            def faulty(*args):
                code = dense(*args)
                if code == _driver.C_DONE:
                    planner._gout[slot] = value
                return code

            seen = _spy(monkeypatch)
            monkeypatch.setattr(tvp, "_plan_dense", faulty)
            got = _fields(planner, p, sd0, sdf)
            assert seen["again"] == 1 and seen["continued"] == 0, seen
            monkeypatch.setattr(tvp, "_FUSE", False)
            _same(got, _fields(TVPPlanner(robot), p, sd0, sdf), (sd0, sdf))
            monkeypatch.setattr(tvp, "_FUSE", True)
