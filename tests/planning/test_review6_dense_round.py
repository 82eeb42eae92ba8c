"""Review 6 of the dense guarantee's compiled round (:func:`pitom.planning._dense.guarantee_round`): the plan
equals the Python round's (the same kernels called one by one from :func:`pitom.planning.tvp._guarantee`) on
segments the first tests of test_dense_round.py do not cover — orientation changes, Béziers, lazily checked
segments, parts of parts, a second OPW robot (heavy6) — and a sample the compiled round cannot evaluate falls
back to the Python round, which raises the same typed error with the same message as the Python route. Three routes:
"fused" (the default: the driver and the first round in one compiled call, :func:`pitom.planning._driver.plan_dense`),
"compiled" and "python" (``tvp._FUSE = False``, the private switch for tests: two calls, the rounds through
``tvp._guarantee``, wrapped here with ``*args`` so that any signature passes)."""

from __future__ import annotations

import copy
import re

import numpy as np
import pinocchio as pin
import pytest

import pitom
from pitom.errors import PathError, PitomError
from pitom.path import CartesianArc, CartesianBezier, CartesianLine
from pitom.planning import plan_segment, tvp

FIELDS = ("duration", "t_a", "t_c", "t_f", "s_a", "s_c", "sd0", "sdf", "sd_cruise", "sdd_start", "sdd_end",
          "verify_torque_ratio", "dynamics_evaluations")


class _PythonRoute:
    """The path without ``compiled_args``: _guarantee then evaluates in Python and calls the kernels one by one."""

    def __init__(self, path):
        self._path = path
        self.dof = path.dof
        self.dense_intervals = path.dense_intervals  # (the path's sample count, not a compiled route)

    def evaluate(self, s):
        return self._path.evaluate(s)


def _outcome(robot, path, sd0, sdf, ts, monkeypatch, route, wrap=lambda p: p):
    """The plan's fields, or (error type, message), by ``route``: "fused", "compiled" or "python" (the module
    docstring). ``wrap``: applied to the path the rounds see (two-call routes only)."""
    original = tvp._guarantee
    used = []

    def guarantee(sh, ev, p, *rest, **kw):
        p = wrap(p)
        used.append(getattr(p, "compiled_args", lambda: None)() is not None)
        return original(sh, ev, _PythonRoute(p) if route == "python" else p, *rest, **kw)

    assert route == "fused" and wrap(path) is path or route in ("compiled", "python")
    monkeypatch.setattr(tvp, "_FUSE", route == "fused")
    monkeypatch.setattr(tvp, "_guarantee", guarantee)
    try:
        plan = plan_segment(robot, path, sd0, sdf, torque_scale=ts)
        out = tuple(float(getattr(plan, f)) for f in FIELDS)
    except PitomError as exc:
        out = (type(exc).__name__, str(exc))
    finally:
        monkeypatch.setattr(tvp, "_guarantee", original)
        monkeypatch.setattr(tvp, "_FUSE", True)
    if route != "fused":
        assert used and all(used)  # the segment has compiled_args: the compiled round is the default route
    return out


def _same(fast, slow, what=None):
    """The same typed error with the same message (the same kernels in the same order give the same figures), or
    the same plan to a rounding margin."""
    if isinstance(slow[0], str) or isinstance(fast[0], str):
        assert fast == slow, (what, fast, slow)
        return
    for f, a, b in zip(FIELDS, fast, slow):
        assert abs(a - b) <= 1e-12 * max(1.0, abs(b)), (what, f, a, b)


def _segment(robot, rng, kind):
    base = np.array(robot.configurations["qn" if "qn" in robot.configurations else "home"], dtype=float)
    for _ in range(100):
        q0 = np.clip(base + rng.uniform(-0.5, 0.5, robot.dof), robot.limits.q_min + 0.1, robot.limits.q_max - 0.1)
        X0 = robot.fk(q0)
        X1 = X0.copy()
        a = rng.standard_normal(3)
        a *= rng.uniform(0.05, 0.2) / np.linalg.norm(a)
        X1[:3, 3] += a
        axis = rng.standard_normal(3)
        X1[:3, :3] = pin.exp3(axis / np.linalg.norm(axis) * rng.uniform(0.1, 0.8)) @ X0[:3, :3]
        lazy = bool(rng.random() < 0.5)
        try:
            if kind == "line":
                path = CartesianLine(robot, X0, X1, q0, lazy_check=lazy)
            elif kind == "arc":
                b = rng.standard_normal(3)
                b -= (b @ a) / (a @ a) * a
                b *= 0.4 * np.linalg.norm(a) / np.linalg.norm(b)
                path = CartesianArc(robot, X0, X0[:3, 3] + 0.5 * a + b, X1, q0, lazy_check=lazy)
            else:
                inner = X0[:3, 3] + np.outer([1 / 3, 2 / 3], a) + rng.normal(0.0, 0.03, (2, 3))
                path = CartesianBezier(robot, X0, X1, inner, q0, lazy_check=lazy)
            if kind != "line":  # a part of a part (the motion planner's cuts)
                path = path.sub(float(rng.uniform(0.0, 0.3)), float(rng.uniform(0.7, 1.0)))
                path = path.sub(float(rng.uniform(0.0, 0.2)), float(rng.uniform(0.8, 1.0)))
            return path
        except PathError:
            continue
    raise AssertionError("segment generator failed")


@pytest.mark.parametrize("name", ["puma560", "heavy6"])
@pytest.mark.parametrize("kind", ["line", "arc", "bezier"])
def test_compiled_round_equals_python_round_with_rotation_beziers_lazy_parts(monkeypatch, name, kind):
    robot = pitom.load_robot(name)
    for k in range(3):
        rng = np.random.default_rng([6, k, len(kind), len(name)])
        path = _segment(robot, rng, kind)
        sd0, sdf = (0.0, 0.0) if k == 0 else (float(rng.uniform(0, 10)), float(rng.uniform(0, 10)))
        ts = float(rng.uniform(0.4, 1.0))
        slow = _outcome(robot, path, sd0, sdf, ts, monkeypatch, "python")
        _same(_outcome(robot, path, sd0, sdf, ts, monkeypatch, "compiled"), slow, k)
        _same(_outcome(robot, path, sd0, sdf, ts, monkeypatch, "fused"), slow, k)


def _perturbed(seg, index, factor, shift=0.0):
    """seg with one entry of its kernel data changed (a wrong OPW parameter): its evaluations fail."""
    bad = copy.copy(seg)
    parent, geom, prm = seg._kargs
    prm = prm.copy()
    prm[index] = prm[index] * factor + shift
    bad._kargs, bad._prm, bad._memo = (parent, geom, prm), prm, {}
    return bad


# the first sample the rounds evaluate: s = 0 is the planner's dyn-table row (the driver's DT there), which the rounds
# take instead of evaluating it again (_dense.table_points), so the perturbed path first fails at the next sample
@pytest.mark.parametrize("index, factor, shift, message", [
    (16 + 6, 1.0, 1e-4, r"at s = 0\.00[0-9]+: the IK solution misses the pose \(fk residual"),  # code 2
    (16 + 4, 0.2, 0.0, r"at s = 0\.00[0-9]+: the pose is unreachable between the checked points"),  # code 1
])
def test_a_sample_the_compiled_round_cannot_evaluate_raises_the_python_rounds_error(monkeypatch, index, factor, shift,
                                                                                     message):
    """The compiled round returns code ≠ 0 where the path fails at a sample; the round then runs in Python and
    raises there: the same PathError, the same message, as the Python route."""
    robot = pitom.load_robot("puma560")
    q = np.array(robot.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])
    X0 = robot.fk(q)
    X1 = X0.copy()
    X1[:3, 3] += [0.08, 0.02, 0.0]
    arc = CartesianArc(robot, X0, X0[:3, 3] + [0.06, 0.06, 0.0], X1, q)
    wrap = lambda p: _perturbed(p, index, factor, shift)  # noqa: E731  (the guarantee's path only)
    fast = _outcome(robot, arc, 0.0, 0.0, 1.0, monkeypatch, "compiled", wrap=wrap)
    slow = _outcome(robot, arc, 0.0, 0.0, 1.0, monkeypatch, "python", wrap=wrap)
    assert fast == slow
    assert fast[0] == "PathError"
    assert re.search(message, fast[1]), fast


def test_the_non_converged_guarantee_fails_alike_on_both_rounds(monkeypatch):
    """The sweep's one non-converged guarantee (issue 13, draw 6285 of the puma560 arcs): the compiled rounds and
    the Python rounds end in the same PlanningError with the same figures (at d852dd0: "did not converge: torque
    ratio 1.00661 … after 4 rounds"; a fix of issue 13 may plan it, then both routes must give the same plan)."""
    from test_tvp_sweep import _ARC_6285, _build, load_robots

    robot, path, sd0, sdf, ts = _build(load_robots(), _ARC_6285)
    slow = _outcome(robot, path, sd0, sdf, ts, monkeypatch, "python")
    _same(_outcome(robot, path, sd0, sdf, ts, monkeypatch, "compiled"), slow)
    _same(_outcome(robot, path, sd0, sdf, ts, monkeypatch, "fused"), slow)
