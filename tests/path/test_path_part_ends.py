"""The motion stage's construction shortcuts (task lat3): a part's ends from its whole (``sub_ends``, the chain
rule f_p' = (s1 − s0) f'), a Slerp of one rotation given twice (exactly constant) and a part's orientation sharing
its whole's axis. (The construction check's one-reduction tests of the margins, the fk residual and the joint range
are covered by tests/path/test_path_compiled.py: the messages of the Python check for every failing line.)"""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.errors import PathError
from pitom.path import CartesianArc, CartesianLine, blend_transition
from pitom.path.curves import Slerp
from pitom.robot.ik import rotation_exp


@pytest.fixture(scope="module")
def r():
    return pitom.load_robot("puma560")


def _q(r):
    return np.array(r.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])


def _turned(X, rot, d):
    Y = X.copy()
    Y[:3, :3] = rotation_exp(np.array(rot)) @ X[:3, :3]
    Y[:3, 3] += d
    return Y


@pytest.mark.parametrize("lazy", [False, True])
def test_sub_ends_equal_the_parts_own_evaluation(r, lazy):
    q = _q(r)
    X0 = r.fk(q)
    line = CartesianLine(r, X0, _turned(X0, [0.0, 0.2, 0.1], [0.08, 0.02, 0.0]), q, lazy_check=lazy)
    arc = CartesianArc(r, X0, X0[:3, 3] + [0.06, 0.06, 0.0], _turned(X0, [0.1, 0.0, 0.0], [0.08, 0.02, 0.0]), q,
                       lazy_check=lazy)
    for seg in (line, arc):
        for s0, s1 in ((0.2, 0.6), (0.0, 0.37), (0.61, 1.0)):
            part, (q0, dq0, q1, dq1) = seg.sub_ends(s0, s1)
            own0, own1 = part._compiled_eval(np.array([0.0]), True), part._compiled_eval(np.array([1.0]), True)
            # the same point and tangent of the same curve, by the chain rule: equal to rounding
            np.testing.assert_allclose(q0, own0[0], rtol=0.0, atol=1e-12)
            np.testing.assert_allclose(q1, own1[0], rtol=0.0, atol=1e-12)
            np.testing.assert_allclose(dq0, own0[1], rtol=0.0, atol=1e-12 * max(1.0, np.abs(dq0).max()))
            np.testing.assert_allclose(dq1, own1[1], rtol=0.0, atol=1e-12 * max(1.0, np.abs(dq1).max()))
            assert type(part) is type(seg) and part.length == pytest.approx((s1 - s0) * seg.length, rel=1e-12)
            # and sub is sub_ends' part
            again = seg.sub(s0, s1)
            for a, b in zip(again.evaluate(np.array([0.0, 0.5, 1.0])), part.evaluate(np.array([0.0, 0.5, 1.0]))):
                np.testing.assert_array_equal(a, b)


def _corner(r, turn):
    """Two lazily checked lines meeting at a corner (the second turned by ``turn``) and their transition."""
    q = _q(r)
    X0 = r.fk(q)
    X1 = _turned(X0, [0.0, 0.0, 0.0], [0.08, 0.02, 0.0])
    a = CartesianLine(r, X0, X1, q, lazy_check=True)
    b = CartesianLine(r, X1, _turned(X1, turn, [0.0, 0.08, 0.02]), a.q_end, lazy_check=True)
    trans, _ = blend_transition(a, b, 0.02, robot=r)
    return a, b, trans


def test_a_transition_has_no_part_ends(r):
    _, _, trans = _corner(r, [0.0, 0.0, 0.0])
    with pytest.raises(PathError, match="cannot be cut"):
        trans.sub_ends(0.2, 0.6)


def test_slerp_of_one_rotation_twice_is_exactly_constant(r):
    R = r.fk(_q(r))[:3, :3]
    o = Slerp(R, R)
    assert o.angle == 0.0 and not np.any(o.r)
    Rs, w, dw = o.eval(np.linspace(0.0, 1.0, 7))
    assert np.array_equal(Rs, np.broadcast_to(R, Rs.shape)) and not np.any(w) and not np.any(dw)
    # equal copies (not the same object) still go through the logarithm: the same law to rounding
    o2 = Slerp(R, R.copy())
    np.testing.assert_allclose(o2.eval(np.array([0.5]))[0][0], R, rtol=0.0, atol=1e-15)


def test_a_slerp_part_keeps_its_wholes_axis(r):
    R0 = r.fk(_q(r))[:3, :3]
    R1 = rotation_exp(np.array([0.3, -0.2, 0.1])) @ R0
    whole = Slerp(R0, R1)
    from pitom.path.cartesian import _orient_part
    part = _orient_part(whole, 0.25, 0.75)
    assert part._K is whole._K
    u = np.linspace(0.0, 1.0, 9)
    np.testing.assert_allclose(part.eval(u)[0], whole.eval(0.25 + 0.5 * u)[0], rtol=0.0, atol=1e-15)
    np.testing.assert_allclose(part.r, 0.5 * whole.r, rtol=1e-15, atol=0.0)


def test_evaluate_ends_is_the_two_scalar_evaluations(r):
    _, b, trans = _corner(r, [0.0, 0.1, 0.0])  # (the transition's ends were asked for by evaluate_ends)
    for seg in (trans, b):
        ends = seg.evaluate_ends()
        for s, got in zip((0.0, 1.0), ends):
            fresh = seg._compiled_eval(np.array([s]), True)
            for x, y in zip(got, fresh):
                np.testing.assert_array_equal(x, y)
            again = seg.evaluate(s)
            for x, y in zip(again, fresh):
                np.testing.assert_array_equal(x, y)


def test_speed_handover_at_in_floats_keeps_its_tests():
    from pitom.path.blend import speed_handover_at
    q = np.array([0.1, -0.2, 0.3])
    d = np.array([0.3, 0.4, 1.2])
    assert speed_handover_at(q, 2.0 * d, q, d) == pytest.approx(2.0, rel=1e-15)  # (5.32) ‖f'_from‖ / ‖f'_to‖
    with pytest.raises(PathError, match="do not meet"):
        speed_handover_at(q, d, q + 1e-6, d)
    with pytest.raises(PathError, match="directions differ"):
        speed_handover_at(q, d, q, d + np.array([0.0, 1e-3, 0.0]))
    with pytest.raises(PathError, match="tangent f' is zero"):
        speed_handover_at(q, np.zeros(3), q, d)
    with pytest.raises(PathError, match="3 and 2 joints"):
        speed_handover_at(q, d, q[:2], d[:2])
