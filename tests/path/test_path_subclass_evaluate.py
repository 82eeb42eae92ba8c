"""A CartesianSegment subclass that overrides ``evaluate`` is planned on its own evaluate, never on the compiled
kernel's geometry of the base class (review 6 of lat: the driver and the dense round bypassed the override)."""

import numpy as np
import pytest

import pitom
from pitom.path import CartesianLine
from pitom.planning import PlannerMode, plan_segment


class _Slowed(CartesianLine):
    """The same line with f' doubled (a user's override; wrong geometry on purpose, but the user's)."""

    def evaluate(self, s):
        q, dq, ddq = super().evaluate(s)
        return q, 2.0 * dq, 4.0 * ddq


@pytest.mark.parametrize("mode", list(PlannerMode))
def test_override_of_evaluate_is_what_is_planned(mode):
    r = pitom.load_robot("puma560")
    q0 = np.array([0.1, 0.6, -2.9, 0.3, 0.8, 0.1])
    q1 = np.array([0.35, 0.75, -2.7, 0.1, 0.95, -0.1])
    base = CartesianLine(r, r.fk(q0), r.fk(q1), q0)
    over = _Slowed(r, r.fk(q0), r.fk(q1), q0)
    assert base.compiled_args() is not None
    assert over.compiled_args() is None
    p_base = plan_segment(r, base, mode=mode)
    p_over = plan_segment(r, over, mode=mode)
    # twice f' at every s: the joint-speed limit caps ṡ at half as much, so the plan is slower
    assert p_over.duration > 1.2 * p_base.duration
    t = np.linspace(0.0, p_over.duration, 1001)
    s, sd, _ = p_over.at_time(t)
    _, dq, _ = over.evaluate(s)
    assert np.max(np.abs(dq * sd[:, None]) / r.limits.qd_max) <= 1.0 + (1e-9 if mode is PlannerMode.GUARANTEED else 5e-3)
