"""Review 8: the motion planner's float twin of TVPPlan.at_time (_state_at) against at_time itself.

at_time gives the end state exactly (1, sdf) at t ≥ t_f for every plan (issue 13); _state_at, which the online
blend uses for the state of the running piece and whose docstring claims at_time's values, still set it only where
a last ramp exists (t_f > t_c): plans whose cruise runs to s = 1 gave s = 1 − 1.1e-16 at their end (planar2 joint
lines, seeded draws of the issue 13 sweep: 3 of the first 70 thesis plans). _state_at is now at_time's float law
(TVPPlan._law_at, the path for one time); the reference here is at_time on an array, the numpy path."""

import numpy as np

import pitom
from pitom.errors import PlanningError
from pitom.motion.planner import _state_at
from pitom.path import JointLine
from pitom.planning import PlannerMode, plan_segment


def test_state_at_equals_at_time_on_seeded_joint_lines():
    robot = pitom.load_robot("planar2")
    rng = np.random.default_rng(20261223)
    lo, hi = robot.limits.q_min, robot.limits.q_max
    checked = no_last_ramp = 0
    for _ in range(150):
        q0, q1 = rng.uniform(0.8 * lo, 0.8 * hi), rng.uniform(0.8 * lo, 0.8 * hi)
        sd0, sdf, ts = rng.uniform(0.0, 5.0), rng.uniform(0.0, 5.0), rng.uniform(0.6, 1.0)
        try:
            plan = plan_segment(robot, JointLine(q0, q1), sd0, sdf, torque_scale=ts, mode=PlannerMode.THESIS)
        except PlanningError:
            continue
        checked += 1
        no_last_ramp += plan.t_f == plan.t_c
        for t in (0.0, plan.t_a, 0.5 * (plan.t_a + plan.t_c), plan.t_c, plan.duration):
            s, sd, sdd = (float(x[0]) for x in plan.at_time(np.array([t])))
            assert plan.at_time(t) == (s, sd, sdd), (q0, q1, sd0, sdf, ts, t)
            assert _state_at(plan, t) == (s, sd), (q0, q1, sd0, sdf, ts, t)
        assert _state_at(plan, plan.duration) == (1.0, plan.sdf)
    assert checked >= 100 and no_last_ramp >= 5  # the draws do reach the case
