"""Review 16: the default mode's one-call route (:func:`pitom.planning._driver.plan_dense`, task fuse) against the
two-call route (``tvp._FUSE = False``: :func:`pitom.planning._driver.plan`, then every dense round from
:func:`pitom.planning.tvp._guarantee`) on seeded sweeps the fuse tests did not cover: Cartesian lines, arcs and
quadratic / cubic Béziers on puma560, heavy6 and planar2-vertical, boundary speeds in [0, 5] 1/s, torque scales in
[0.6, 1], the default planner and ``boundary_slopes`` (the driver's C_LOWER resume), the driver's C_GROWN and C_KNOTS
resumes. Each plan's fields and lowering records equal the other route's (the same kernels in the same order; the
tolerance is a rounding margin), two continuations of :meth:`TVPPlanner._run` are reached (accepted in the call,
``_rounds`` from the call's round 0; the third, round 0 again after a failed sample or no rescale in the call, was
reached by none of ≈ 1,100 seeded plans and is forced in test_fused_round), and the one-call plans hold the dense contract (joint speed
≤ q̇_max 1e-9 relative, torque ≤ 1.005 × on 3001 samples uniform in t)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pitom
from pitom.errors import PathError, PitomError
from pitom.path import CartesianArc, CartesianBezier, CartesianLine
from pitom.planning import TVPPlanner, _driver, joint_samples, tvp

FIELDS = ("duration", "t_a", "t_c", "t_f", "s_a", "s_c", "sd0", "sdf", "sd_cruise", "sdd_start", "sdd_end",
          "verify_torque_ratio", "verify_speed_ratio", "dynamics_evaluations", "extra_dynamics_evaluations",
          "path_evaluations")
RTOL = 1e-12  # rounding margin between the routes (measured: 0 differing bits, docs/planning.md 3, review16)


def segments(robot, rng, n):
    """n seeded Cartesian segments (line, arc, quadratic Bézier, cubic Bézier in turn) near the robot's qn/home."""
    key = "qn" if "qn" in robot.configurations else "home"
    base = np.array(robot.configurations[key], dtype=float)
    planar = robot.dof == 2
    out = []
    tries = 0
    while len(out) < n:
        tries += 1
        assert tries < 50 * n, "segment generator failed"
        q0 = np.clip(base + rng.uniform(-0.5, 0.5, robot.dof), robot.limits.q_min + 0.1, robot.limits.q_max - 0.1)
        X0 = robot.fk(q0)
        X1 = X0.copy()
        a = rng.standard_normal(3)
        if planar:
            a[2] = 0.0
        a *= rng.uniform(0.05, 0.25) / np.linalg.norm(a)
        X1[:3, 3] += a
        if not planar:
            axis = rng.standard_normal(3)
            X1[:3, :3] = pin.exp3(axis / np.linalg.norm(axis) * rng.uniform(0.0, 0.6)) @ X0[:3, :3]
        b = rng.standard_normal(3)
        if planar:
            b[2] = 0.0
        b -= (b @ a) / (a @ a) * a
        b *= rng.uniform(0.2, 0.6) * np.linalg.norm(a) / np.linalg.norm(b)
        p0 = X0[:3, 3]
        kind = len(out) % 4
        try:
            if kind == 0:
                out.append(CartesianLine(robot, X0, X1, q0))
            elif kind == 1:
                out.append(CartesianArc(robot, X0, p0 + 0.5 * a + b, X1, q0))
            elif kind == 2:
                out.append(CartesianBezier(robot, X0, X1, [p0 + 0.5 * a + b], q0))
            else:
                out.append(CartesianBezier(robot, X0, X1, [p0 + 0.3 * a + b, p0 + 0.7 * a - 0.5 * b], q0))
        except PathError:
            continue
    return out


def requests(robot, seed, n):
    rng = np.random.default_rng([16, seed])
    out = []
    for i, p in enumerate(segments(robot, rng, n)):
        ts = float(rng.uniform(0.6, 1.0))
        out.append((p, 0.0, 0.0, ts, False))
        out.append((p, float(rng.uniform(0, 5)), float(rng.uniform(0, 5)), ts, bool(i % 2)))
        out.append((p, float(rng.uniform(2, 5)), 0.0, float(rng.uniform(0.6, 1.0)), not i % 2))
    return out


def fields(robot, req, **options):
    p, sd0, sdf, ts, slopes = req
    try:
        plan = TVPPlanner(robot, torque_scale=ts, boundary_slopes=slopes, **options).plan(p, sd0, sdf)
    except PitomError as exc:
        return (type(exc).__name__, str(exc)), None
    out = tuple(float(getattr(plan, f)) for f in FIELDS)
    return out + tuple((ev.what, ev.cause) for ev in plan.report.lowerings), plan


def same(a, b, what):
    assert len(a) == len(b), (what, a, b)
    if isinstance(a[0], str) or isinstance(b[0], str):
        assert a == b, (what, a, b)
        return
    for f, x, y in zip(FIELDS + ("lowering",) * 40, a, b):
        if isinstance(x, tuple):
            assert x == y, (what, f, x, y)
        else:
            assert abs(x - y) <= RTOL * max(1.0, abs(y)) or (x != x and y != y), (what, f, x, y)


def spy(monkeypatch):
    """Counts of the one-call route's status codes and of how Python went on after its C_DONE."""
    seen = {"codes": {}, "done": 0, "guarantee": 0, "continued": 0, "again": 0}
    guarantee, dense = tvp._guarantee, tvp._plan_dense

    def dense_spy(*args):
        code = dense(*args)
        seen["codes"][code] = seen["codes"].get(code, 0) + 1
        seen["done"] += code == _driver.C_DONE
        return code

    def guarantee_spy(*args, **kw):
        seen["guarantee"] += 1
        first = args[6] if len(args) > 6 else kw.get("first")
        seen["continued" if first is not None else "again"] += 1
        return guarantee(*args, **kw)

    monkeypatch.setattr(tvp, "_plan_dense", dense_spy)
    monkeypatch.setattr(tvp, "_guarantee", guarantee_spy)
    return seen


def dense_check(robot, path, plan, n=3001):
    t = np.linspace(0.0, plan.duration, n)
    js = joint_samples(robot, path, plan, t)
    vr = float(np.max(np.abs(js.qd) / plan.qd_limit))
    tr = float(np.max(np.abs(js.tau) / plan.tau_limit))
    assert vr <= 1.0 + 1e-9 and tr <= 1.005, (vr, tr)
    return vr, tr


@pytest.mark.portable
@pytest.mark.parametrize("name, seed, n", [("puma560", 0, 16), ("heavy6", 1, 16), ("planar2-vertical", 2, 12)])
def test_review16_one_call_route_equals_two_calls(monkeypatch, name, seed, n):
    robot = pitom.load_robot(name)
    reqs = requests(robot, seed, n)
    seen = spy(monkeypatch)
    fused = [fields(robot, r) for r in reqs]
    counts = {k: (dict(v) if isinstance(v, dict) else v) for k, v in seen.items()}
    monkeypatch.setattr(tvp, "_FUSE", False)
    for i, r in enumerate(reqs):
        same(fused[i][0], fields(robot, r)[0], (name, i, r[1:]))
    ok = [(r, pl) for r, (_, pl) in zip(reqs, fused) if pl is not None]
    assert len(ok) >= len(reqs) // 2, (len(ok), len(reqs))
    for r, pl in ok:  # the one-call plans hold the dense contract
        dense_check(robot, r[0], pl)
    if name == "planar2-vertical":  # its Cartesian segments have no compiled kernels: the two-call route only
        assert counts["done"] == 0 and not counts["codes"], counts
        return
    assert counts["done"] >= len(ok), counts
    assert counts["guarantee"] < counts["done"], counts  # accepted in the call on most plans
    assert counts["continued"] >= 1, counts  # _rounds from the call's round 0 on some
    assert counts["codes"].get(_driver.C_LOWER, 0) >= 1, counts  # boundary_slopes' resume


@pytest.mark.portable
def test_review16_grown_and_knots_resumes_equal_two_calls(monkeypatch):
    """The C_GROWN and C_KNOTS resumes of the one-call route (knots inserted by the driver's tangent-peak check;
    the KLC built in Python — here from 2 even knots on heavy6 at torque scale 0.6, a resume on segment 14 and
    refusals on others): the call's round after them is the two-call route's, and so are the refusals."""
    cases = []
    for name, seed, kn, ts in (("puma560", 7, 5, 1.0), ("heavy6", 8, 2, 0.6), ("heavy6", 8, 3, 0.35)):
        robot = pitom.load_robot(name)
        for p in segments(robot, np.random.default_rng([16, seed]), 16):
            cases += [(robot, (p, 0.0, 0.0, ts, False), kn), (robot, (p, 4.0, 1.0, ts, True), kn)]
    seen = spy(monkeypatch)
    per = []
    for robot, r, kn in cases:
        before = dict(seen["codes"])
        got = fields(robot, r, klc_knots=kn)[0]
        per.append((got, {c: seen["codes"][c] - before.get(c, 0) for c in seen["codes"]}))
    monkeypatch.setattr(tvp, "_FUSE", False)
    resumed = {_driver.C_GROWN: 0, _driver.C_KNOTS: 0, "knots then done": 0, "refused": 0}
    for i, (robot, r, kn) in enumerate(cases):
        same(per[i][0], fields(robot, r, klc_knots=kn)[0], (i, r[1:], kn))
        d = per[i][1]
        for c in (_driver.C_GROWN, _driver.C_KNOTS):
            resumed[c] += d.get(c, 0) > 0
        resumed["knots then done"] += d.get(_driver.C_KNOTS, 0) > 0 and d.get(_driver.C_DONE, 0) > 0
        resumed["refused"] += isinstance(per[i][0][0], str)
    assert resumed[_driver.C_GROWN] >= 1 and resumed["knots then done"] >= 1 and resumed["refused"] >= 1, resumed
