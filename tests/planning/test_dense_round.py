"""The dense guarantee's round in one compiled call (:func:`pitom.planning._dense.guarantee_round`, used for a
Cartesian segment and a robot with compiled kernels) gives the plan of the Python round (the same kernels called
one by one from :func:`pitom.planning.tvp._guarantee`, the route of paths without ``compiled_args``): on a line, an
arc with joint reversals (both sides of each reversal, the Newton step) and an L–L blend transition, with and
without boundary speeds. The default route runs the driver and the first round in one compiled call
(:func:`pitom.planning._driver.plan_dense`); ``tvp._FUSE = False`` (the private switch for tests) runs them as two
calls, through ``tvp._guarantee``, which the test wraps (``*args``: any signature) to give it a path without
``compiled_args``. The routes run the same float operations in the same order; the tolerance is a rounding margin."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.path import CartesianArc, CartesianLine, blend_transition
from pitom.planning import plan_segment, tvp

FIELDS = ("duration", "t_a", "t_c", "t_f", "s_a", "s_c", "sd0", "sdf", "sd_cruise", "sdd_start", "sdd_end",
          "verify_torque_ratio")


class _PythonRoute:
    """The path without ``compiled_args``: _guarantee then evaluates in Python and calls the kernels one by one."""

    def __init__(self, path):
        self._path = path

    def evaluate(self, s):
        return self._path.evaluate(s)


def _paths():
    r = pitom.load_robot("puma560")
    q = np.array(r.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])
    X0 = r.fk(q)
    X1, X2 = X0.copy(), X0.copy()
    X1[:3, 3] += [0.08, 0.02, 0.0]
    X2[:3, 3] = X1[:3, 3] + [0.0, 0.08, 0.02]
    a = CartesianLine(r, X0, X1, q, lazy_check=True)
    b = CartesianLine(r, X1, X2, a.q_end, lazy_check=True)
    trans, _ = blend_transition(a, b, 0.02, robot=r)
    X3 = X0.copy()
    X3[:3, 3] += [0.12, 0.0, 0.0]
    arc = CartesianArc(r, X0, X0[:3, 3] + [0.06, 0.06, 0.0], X3, q)
    return r, {"line": a, "transition": trans, "arc": arc}


_GUARANTEE, _PLAN_DENSE = tvp._guarantee, tvp._plan_dense  # the functions themselves (routed wraps them anew)


def routed(monkeypatch, route):
    """Set the dense guarantee's route for the plans that follow: "fused" (the default: the driver and the first round
    in one compiled call), "compiled" (two calls, every round compiled) or "python" (two calls, every round in Python).
    Returns the counts of the calls seen: plan_dense (fused), _guarantee with a compiled path (compiled)."""
    seen = {"fused": 0, "compiled": 0}
    original, dense = _GUARANTEE, _PLAN_DENSE

    def counting_dense(*args):
        seen["fused"] += 1
        return dense(*args)

    def guarantee(shp, ev, path, *rest, **kw):
        seen["compiled"] += path.compiled_args() is not None
        return original(shp, ev, _PythonRoute(path) if route == "python" else path, *rest, **kw)

    monkeypatch.setattr(tvp, "_FUSE", route == "fused")
    monkeypatch.setattr(tvp, "_plan_dense", counting_dense)
    monkeypatch.setattr(tvp, "_guarantee", guarantee)
    return seen


@pytest.mark.parametrize("sd0, sdf", [(0.0, 0.0), (3.0, 1.0), (8.0, 8.0)])
def test_compiled_round_equals_the_python_round(monkeypatch, sd0, sdf):
    r, paths = _paths()
    for name, path in paths.items():
        plans, seen = {}, {}
        for route in ("fused", "compiled", "python"):
            seen[route] = routed(monkeypatch, route)
            plans[route] = plan_segment(r, path, sd0, sdf)
        for route in ("compiled", "python"):
            for f in FIELDS:
                a, b = float(getattr(plans["fused"], f)), float(getattr(plans[route], f))
                assert abs(a - b) <= 1e-12 * max(1.0, abs(b)), (name, route, f, a, b)
            assert plans["fused"].dynamics_evaluations == plans[route].dynamics_evaluations, (name, route)
        assert seen["fused"]["fused"] >= 1  # the one-call route ran
        assert seen["compiled"] == {"fused": 0, "compiled": 1}  # the two-call route's rounds compiled
        assert seen["python"] == {"fused": 0, "compiled": 1}  # (the path handed to them without compiled_args)


def test_arc_has_joint_reversals_in_its_dense_round():
    """The arc above exercises the reversal rows (both Coulomb signs) of the compiled round."""
    from pitom.planning import _dense

    _, paths = _paths()
    arc = paths["arc"]
    s = np.linspace(0.0, 1.0, 41)
    _, dq, ddq = arc.evaluate(s)
    S, _ = _dense.reversals(s, dq, ddq, 8)
    assert S.size > 0


def test_compiled_same_positions_decides_as_the_python_test():
    """The compiled round's acceptance test (:func:`pitom.planning._dense.same_positions`, returned by
    guarantee_round) takes the decision of :func:`pitom.planning.tvp._same_positions` (the Python round's): random
    sorted positions, perturbed around 1 % of the local spacing, with NaN, inf, other lengths and 0–1 points."""
    from pitom.planning import _dense

    rng = np.random.default_rng(20261223)
    seen = set()
    for i in range(3000):
        n = int(rng.integers(0, 12))
        a = np.sort(rng.uniform(0.0, 1.0, n))
        h = np.diff(a) if n > 1 else np.ones(1)
        b = a + rng.uniform(-0.02, 0.02, n) * (h.min() if h.size else 1.0)
        if i % 7 == 0 and n:
            (a if i % 2 else b)[int(rng.integers(0, n))] = [np.nan, np.inf, -np.inf][i % 3]
        if i % 11 == 0:
            b = b[:-1]
        want = tvp._same_positions(a, b)
        assert _dense.same_positions(a, b) is want, (a, b)
        seen.add(want)
    assert seen == {True, False}
