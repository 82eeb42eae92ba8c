"""Issue 11 leftovers, item 1: the public results of planning are frozen with one typed error.

Before, TVPPlan and PlanReport raised ``dataclasses.FrozenInstanceError`` (not a PitomError) and a
KinematicLimitCurve took every assignment (``klc.knots = …`` replaced its public view, ``klc.path_evaluations``
was writable). Now each raises :class:`pitom.errors.FrozenResultError` (a PitomError and a FrozenInstanceError,
hence an AttributeError) naming the class and the attribute, and leaves the object as it was; the planner's
lazily built fields, pickle and deepcopy still work."""

from __future__ import annotations

import copy
import dataclasses
import pickle

import numpy as np
import pytest

from pitom.errors import FrozenResultError, PitomError
from pitom.path import JointLine
from pitom.planning import KinematicLimitCurve, PlanReport, TVPPlan, plan_segment


def _plan(robot):
    q0 = robot.configurations["qn"] if "qn" in robot.configurations else np.zeros(robot.dof)
    return plan_segment(robot, JointLine(q0, q0 + 0.3))


def _samples(plan):
    t = np.linspace(0.0, plan.duration, 23)
    return [np.asarray(a).copy() for a in plan.at_time(t)]


def _assert_refused(obj, name, value=0.0):
    """Assignment and deletion raise FrozenResultError naming the class and the attribute."""
    cls = type(obj).__name__
    had = name in vars(obj)
    before = vars(obj).get(name)
    with pytest.raises(FrozenResultError, match=f"{cls} is frozen .'{name}' cannot be set") as info:
        setattr(obj, name, value)
    assert info.value.name == name
    with pytest.raises(FrozenResultError, match=f"{cls} is frozen .'{name}' cannot be deleted"):
        delattr(obj, name)
    assert (name in vars(obj)) == had and vars(obj).get(name) is before


def test_the_error_is_a_pitom_error_and_an_attribute_error():
    assert issubclass(FrozenResultError, PitomError)
    assert issubclass(FrozenResultError, dataclasses.FrozenInstanceError)
    assert issubclass(FrozenResultError, AttributeError) and not issubclass(FrozenResultError, ValueError)
    err = FrozenResultError("X is frozen ('a' cannot be set): y", name="a")
    for clone in (pickle.loads(pickle.dumps(err)), copy.deepcopy(err)):
        assert type(clone) is FrozenResultError and clone.args == err.args and clone.name == "a"


@pytest.mark.parametrize("name", ["duration", "sd0", "tau_limit", "klc", "report", "checkpoint_s",
                                  "checkpoint_torque", "new_field", "_lazy"])
def test_a_plan_refuses_assignment_before_and_after_its_lazy_fields_are_built(puma560, name):
    """A lazy field (klc, report, checkpoint_*) is refused before its first access too, and is then built as
    it would have been (the same samples and values as an untouched plan of the same segment)."""
    plan, ref = _plan(puma560), _plan(puma560)
    _assert_refused(plan, name)
    assert plan.report.dynamics_evaluations == ref.report.dynamics_evaluations
    np.testing.assert_array_equal(plan.checkpoint_s, ref.checkpoint_s)
    np.testing.assert_array_equal(plan.klc.knots, ref.klc.knots)
    _assert_refused(plan, name)  # (and after every lazy field is built)
    for a, b in zip(_samples(plan), _samples(ref)):
        np.testing.assert_array_equal(a, b)


def test_a_plan_report_and_its_klc_refuse_assignment(puma560):
    plan = _plan(puma560)
    assert type(plan) is TVPPlan and type(plan.report) is PlanReport
    for name in ("dynamics_evaluations", "lowerings", "verified", "new_field"):
        _assert_refused(plan.report, name)
    klc = plan.klc
    values = klc(np.linspace(0.0, 1.0, 9))
    for name in ("knots", "values", "coef", "critical", "path_evaluations", "_k", "_c", "new_field"):
        _assert_refused(klc, name, value=np.zeros(3))
    np.testing.assert_array_equal(klc(np.linspace(0.0, 1.0, 9)), values)
    built = KinematicLimitCurve([0.0, 0.5, 1.0], [1.0, 2.0, 1.0], 3)  # a curve built by a user: the same rule
    assert built.path_evaluations == 3 and float(built(0.5)) == 2.0
    _assert_refused(built, "path_evaluations", value=7)
    assert built.path_evaluations == 3


def test_frozen_plans_pickle_and_copy_with_their_lazy_fields(puma560):
    ref = _plan(puma560)
    for fresh in (True, False):
        plan = _plan(puma560)
        if not fresh:
            plan.klc, plan.report, plan.checkpoint_sdd  # noqa: B018  (built before the copy)
        for other in (pickle.loads(pickle.dumps(plan)), copy.deepcopy(plan), copy.copy(plan)):
            assert type(other) is TVPPlan
            for a, b in zip(_samples(other), _samples(ref)):
                np.testing.assert_array_equal(a, b)
            np.testing.assert_array_equal(other.checkpoint_torque, ref.checkpoint_torque)
            np.testing.assert_array_equal(other.klc.values, ref.klc.values)
            assert other.report == ref.report
            _assert_refused(other, "duration")
            _assert_refused(other.klc, "knots")
            _assert_refused(other.report, "verified", value=True)
    klc = pickle.loads(pickle.dumps(ref.klc))
    np.testing.assert_array_equal(klc(np.linspace(0, 1, 7)), ref.klc(np.linspace(0, 1, 7)))


def test_replace_still_makes_a_changed_copy(puma560):
    """dataclasses.replace builds a new result through the constructor: allowed (the original is unchanged)."""
    plan = _plan(puma560)
    report = dataclasses.replace(plan.report, verified=not plan.report.verified)
    assert report.verified is not plan.report.verified and type(report) is PlanReport
    _assert_refused(report, "verified", value=True)
