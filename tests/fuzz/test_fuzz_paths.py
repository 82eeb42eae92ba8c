"""Fuzz property of the path constructors (issue 10, item 4): JointLine, JointBezier, CartesianLine,
CartesianArc and CartesianBezier with drawn arguments build a segment or raise a PitomError, nothing
else, in less than a second; a built segment evaluates to finite f, f', f'' of its dof (or raises a
PitomError for a bad s), and its parts (``sub``) are segments or PitomErrors too."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from pitom.path import CartesianArc, CartesianBezier, CartesianLine, JointBezier, JointLine, blend_transition
from pitom.path.curves import BezierCurve

from fuzz_support import (FAST, SLOW, cartesian_args, check_evaluation, fuzz_settings, joint_bezier_args,
                          joint_line_args, robot, s_values, within_contract)

CARTESIAN = {"line": CartesianLine, "arc": CartesianArc, "bezier": CartesianBezier}


@pytest.fixture(scope="module", autouse=True)
def warm():
    """Compile (or load from numba's cache) the kernels once, outside the timed calls."""
    BezierCurve(np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.1, 0.1, 0.0], [0.2, 0.1, 0.0]])).tightest_bend()  # _bezier
    for name in ("planar2", "puma560"):
        r = robot(name)
        q = r.configuration("home")
        X0, X1 = r.fk(q), r.fk(q + 0.1)
        if r.dof == 2:
            X0, X1 = X0[:3, 3], X1[:3, 3]
        CartesianLine(r, X0, X1, q).evaluate(np.linspace(0.0, 1.0, 9))
        CartesianBezier(r, X0, X1, [r.fk(q + [0.06, 0.04] * (r.dof // 2))[:3, 3]], q).evaluate(0.5)
        if r.dof == 6:  # a blend transition whose corner turns the tool (the kernel's Superposed orientation)
            a = CartesianLine(r, X0, X1, q)
            X2 = r.fk(q + np.array([0.1, -0.1, 0.1, 0.1, 0.05, 0.1]))
            blend_transition(a, CartesianLine(r, X1, X2, a.q_end), 0.01, robot=r)[0].evaluate(np.linspace(0.0, 1.0, 3))


def _check_segment(seg, s, part):
    check_evaluation(seg, s)
    sub, _ = within_contract(seg.sub, *part)
    if sub is not None:
        check_evaluation(sub, 0.5)


parts = st.tuples(st.floats(-0.1, 1.1), st.floats(-0.1, 1.1))


def _joint_line(args, s, part):
    q0, q1, rob = args
    seg, _ = within_contract(JointLine, q0, q1, robot=rob)
    if seg is not None:
        _check_segment(seg, s, part)


def _joint_bezier(args, s, part):
    ctrl, rob = args
    seg, _ = within_contract(JointBezier, ctrl, robot=rob)
    if seg is not None:
        _check_segment(seg, s, part)


def _cartesian(kind, args, s, part):
    rob, pos, opts = args
    seg, _ = within_contract(CARTESIAN[kind], rob, *pos, **opts)
    if seg is not None:
        assert seg.dof == rob.dof
        _check_segment(seg, s, part)


@fuzz_settings(FAST)
@given(args=joint_line_args(), s=s_values, part=parts)
def test_joint_line_builds_or_raises_a_pitom_error(args, s, part):
    _joint_line(args, s, part)


@fuzz_settings(FAST)
@given(args=joint_bezier_args(), s=s_values, part=parts)
def test_joint_bezier_builds_or_raises_a_pitom_error(args, s, part):
    _joint_bezier(args, s, part)


@pytest.mark.parametrize("kind", sorted(CARTESIAN))
@fuzz_settings(FAST // 2)
@given(data=st.data())
def test_cartesian_segments_build_or_raise_a_pitom_error(kind, data):
    _cartesian(kind, data.draw(cartesian_args(kind)), data.draw(s_values), data.draw(parts))


@pytest.mark.slow
@fuzz_settings(SLOW)
@given(args=joint_line_args(), s=s_values, part=parts)
def test_joint_line_builds_or_raises_a_pitom_error_long(args, s, part):
    _joint_line(args, s, part)


@pytest.mark.slow
@fuzz_settings(SLOW)
@given(args=joint_bezier_args(), s=s_values, part=parts)
def test_joint_bezier_builds_or_raises_a_pitom_error_long(args, s, part):
    _joint_bezier(args, s, part)


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(CARTESIAN))
@fuzz_settings(SLOW // 2)
@given(data=st.data())
def test_cartesian_segments_build_or_raise_a_pitom_error_long(kind, data):
    _cartesian(kind, data.draw(cartesian_args(kind)), data.draw(s_values), data.draw(parts))
