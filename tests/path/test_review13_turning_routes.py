"""review13: the compiled Superposed law (turnc, ORIENT_SUPERPOSED) on the robot and the transitions its own tests do
not draw — heavy6 (an OPW arm with its own tool frame) and puma560, line–line (arc position) and arc–line / line–arc
(Bézier position) corners turning by up to 90° — against the Pinocchio route on Superposed.eval (the fallback of the
robots without kernels) and against the kernel with the orientation given from Python (main before turnc): the same
(q, f', f'') to rounding. Seeded; the review's wider run (760 transitions, 80 plans) is in docs/motion.md 8."""

import copy

import numpy as np
import pytest

import pitom
from pitom.path import CartesianArc, CartesianLine, _compiled, blend_transition
from pitom.path.curves import Superposed
from pitom.robot.ik import rotation_exp


def _pair(r, rng, deg, kind):
    cfg = r.configurations.get("qn", r.configurations["home"])
    q = np.array(cfg) + rng.uniform(-0.4, 0.4, 6)
    X0 = r.fk(q)
    X1, X2 = X0.copy(), X0.copy()
    X1[:3, 3] += rng.uniform(-0.08, 0.08, 3)
    X2[:3, 3] = X1[:3, 3] + rng.uniform(-0.08, 0.08, 3)
    for X in (X1, X2):
        ax = rng.normal(size=3)
        X[:3, :3] = rotation_exp(np.radians(deg * rng.uniform(0.2, 1.0)) * ax / np.linalg.norm(ax)) @ X[:3, :3]
    if kind == 1:
        via = 0.5 * (X0[:3, 3] + X1[:3, 3]) + rng.uniform(-0.02, 0.02, 3)
        a = CartesianArc(r, X0, via, X1, q, lazy_check=True)
    else:
        a = CartesianLine(r, X0, X1, q, lazy_check=True)
    if kind == 2:
        via = 0.5 * (X1[:3, 3] + X2[:3, 3]) + rng.uniform(-0.02, 0.02, 3)
        b = CartesianArc(r, X1, via, X2, a.q_end, lazy_check=True)
    else:
        b = CartesianLine(r, X1, X2, a.q_end, lazy_check=True)
    return a, b


def _given(t):
    """The transition as main before turnc evaluated it: the same kernel, the orientation from Superposed.eval."""
    g = copy.copy(t)
    parent, geom, prm = t._kargs
    prm = prm.copy()
    prm[1] = _compiled.ORIENT_GIVEN
    g._prm, g._kargs, g._given, g._memo = prm, (parent, geom, prm), True, {}
    return g


def _python(t):
    p = copy.copy(t)
    p._prm = None
    return p


@pytest.mark.portable
@pytest.mark.parametrize("robot", ["heavy6", "puma560"])
def test_turning_transitions_compiled_as_the_other_routes(robot):
    r = pitom.load_robot(robot)
    rng = np.random.default_rng(1313 + len(robot))
    seen = set()
    n = 0
    while n < 12:
        try:
            a, b = _pair(r, rng, (2.0, 20.0, 90.0)[n % 3], n % 3)
            t, _ = blend_transition(a, b, float(rng.uniform(0.005, 0.05)), robot=r)
        except pitom.PitomError:
            continue
        assert type(t._orient) is Superposed and t._prm[1] == _compiled.ORIENT_SUPERPOSED
        n += 1
        seen.add(type(t._pos).__name__)
        s = np.concatenate([[0.0, 1.0, 1e-9, 1.0 - 1e-9], rng.uniform(0.0, 1.0, 20)])
        fast = t.evaluate(s)
        for ref in (_given(t).evaluate(s), _python(t).evaluate(s)):
            for x, y in zip(fast, ref):  # f', f'' = J⁻¹(…): rounding of 1e-16 times cond(J) ≲ 1e3 here
                assert np.abs(x - y).max() <= 1e-11 * max(1.0, np.abs(y).max())
        for sv in (0.0, 0.41, 1.0):
            for x, y in zip(t.evaluate(sv), _python(t)._evaluate1(sv)):
                assert np.abs(x - y).max() <= 1e-11 * max(1.0, np.abs(y).max())
    assert seen == {"ArcCurve", "BezierCurve"}
