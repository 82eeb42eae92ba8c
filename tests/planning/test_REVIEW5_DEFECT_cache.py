"""Review 5 (merge of `speed`): plan_segment's planner cache keyed by the robot object keeps the limits the planner
was built with. pitom.motion's MoveJ speed fractions pass one _LimitsView per robot whose ``limits`` is replaced
before every call, so the second fraction reused the first fraction's qd_max."""

from __future__ import annotations

import numpy as np

from pitom.motion import MoveJ, plan_motion
from pitom.planning import PlannerMode, plan_segment
from pitom.path import JointLine

import pitom


def robot(name):
    return pitom.load_robot(name)


class _View:
    """A robot-like object whose limits are replaced in place (as pitom.motion.planner._LimitsView)."""

    def __init__(self, r):
        self._r = r
        self.model, self.drive, self.dof, self.name, self.limits = r.model, r.drive, r.dof, r.name, r.limits

    def __getattr__(self, key):
        return getattr(self._r, key)


class _Scaled:
    def __init__(self, limits, f):
        self.q_min, self.q_max, self.tau_max = limits.q_min, limits.q_max, limits.tau_max
        self.qd_max = f * np.asarray(limits.qd_max, dtype=float)


def test_REVIEW5_DEFECT_plan_segment_reads_the_current_limits_of_a_view():
    r = robot("puma560")
    q0 = np.array(r.configurations["qn"])
    path = JointLine(q0, q0 + np.array([0.6, -0.4, 0.5, 0.3, 0.2, 0.4]))
    view = _View(r)
    view.limits = _Scaled(r.limits, 0.8)
    plan_segment(view, path, mode=PlannerMode.THESIS)
    view.limits = _Scaled(r.limits, 0.2)
    p = plan_segment(view, path, mode=PlannerMode.THESIS)
    np.testing.assert_allclose(p.qd_limit, 0.2 * r.limits.qd_max, rtol=1e-15)
    fresh = plan_segment(_fresh_view(r, 0.2), path, mode=PlannerMode.THESIS)
    assert p.duration == fresh.duration


def _fresh_view(r, f):
    v = _View(r)
    v.limits = _Scaled(r.limits, f)
    return v


def test_REVIEW5_DEFECT_movej_fractions_keep_their_own_joint_speed_limit():
    """Two MoveJ at fractions 0.8 then 0.2 (fine points): the second moves within 0.2 × qd_max on dense samples."""
    r = robot("puma560")
    q0 = np.array(r.configurations["qn"])
    qa = q0 + np.array([0.5, -0.3, 0.4, 0.3, 0.2, 0.3])
    qb = qa - np.array([0.5, -0.3, 0.4, 0.3, 0.2, 0.3])
    traj = plan_motion(r, q0, [MoveJ(qa, 0.8), MoveJ(qb, 0.2)])
    seg = traj.segments[-1]
    t = np.linspace(seg.t_start, min(seg.t_end, traj.duration) - 1e-9, 2001)
    _, qd, _ = traj.at_time(t)
    ratio = np.max(np.abs(qd) / (0.2 * r.limits.qd_max))
    assert ratio <= 1.0 + 1e-6, ratio
