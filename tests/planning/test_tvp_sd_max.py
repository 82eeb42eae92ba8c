"""plan_segment's scalar path-speed cap ``sd_max``: ṡ ≤ sd_max everywhere, in both modes, the modes' own
contracts kept; sd_max = inf is the plan without it; bad values are typed errors naming ``sd_max``."""

from __future__ import annotations

import math

import numpy as np
import pytest

import pitom
from pitom.errors import PlanningError
from pitom.path import CartesianLine, JointLine
from pitom.planning import PlannerMode, plan_segment

from planning_segments import random_cartesian_segment, random_joint_segment
from test_tvp_guarantee import check_guaranteed, check_thesis

_FIELDS = ("duration", "t_a", "t_c", "s_a", "s_c", "sd0", "sdf", "sd_cruise", "sdd_start", "sdd_end", "lowered",
           "tuning", "dynamics_evaluations", "path_evaluations")


def _peak_speed(plan, n=3001):
    t = np.linspace(0.0, plan.duration, n)
    return float(np.max(plan.at_time(t)[1]))


@pytest.mark.parametrize("name,kind", [("planar2", "line"), ("planar2", "bezier"), ("planar2-vertical", "bezier"),
                                       ("puma560", "line"), ("puma560", "arc")])
def test_seeded_cap_holds_on_dense_samples(name, kind):
    robot = pitom.load_robot(name)
    gen = random_joint_segment if robot.dof == 2 else random_cartesian_segment
    rng = np.random.default_rng(4242)
    capped = 0
    for _ in range(4):
        path = gen(kind, robot, rng)
        sd0 = rng.uniform(0, 5) if rng.random() < 0.7 else 0.0
        sdf = rng.uniform(0, 5) if rng.random() < 0.7 else 0.0
        free = plan_segment(robot, path, sd0, sdf, mode=PlannerMode.THESIS)
        top = _peak_speed(free)
        for frac in (0.2, 0.6, 0.95):
            cap = frac * top
            for mode, check in ((PlannerMode.THESIS, check_thesis), (PlannerMode.GUARANTEED, check_guaranteed)):
                plan = plan_segment(robot, path, sd0, sdf, mode=mode, sd_max=cap)
                assert _peak_speed(plan) <= cap * (1 + 1e-12)
                assert plan.sd_cruise <= cap and plan.sd0 <= cap and plan.sdf <= cap
                assert plan.duration >= 1.0 / cap * (1 - 1e-12)  # s from 0 to 1 at ṡ ≤ sd_max
                check(robot, path, plan)  # the mode's own contracts still hold
                for req, got, nm in ((sd0, plan.sd0, "sd0"), (sdf, plan.sdf, "sdf")):
                    if req > cap:  # lowered like any infeasible boundary request, and reported
                        assert any(m.startswith(f"{nm} lowered from") and "sd_max" in m for m in plan.lowered)
                capped += 1
    assert capped == 24


@pytest.mark.parametrize("mode", list(PlannerMode))
def test_infinite_or_inactive_cap_is_the_plan_without_it(planar2_vertical, puma560, mode):
    q0 = np.array(puma560.configurations["qn"], dtype=float)
    X0 = puma560.fk(q0)
    X1 = X0.copy()
    X1[:3, 3] += [0.1, 0.12, -0.08]
    cases = [(puma560, CartesianLine(puma560, X0, X1, q0), 0.5, 1.0),
             (planar2_vertical, JointLine([-0.5, 0.3], [0.6, 1.2]), 0.0, 2.0)]
    for robot, path, sd0, sdf in cases:
        ref = plan_segment(robot, path, sd0, sdf, mode=mode)
        for cap in (math.inf, np.inf, 1e6):
            plan = plan_segment(robot, path, sd0, sdf, mode=mode, sd_max=cap)
            for f in _FIELDS:
                assert getattr(plan, f) == getattr(ref, f), f
            assert np.array_equal(plan.checkpoint_torque, ref.checkpoint_torque)


@pytest.mark.parametrize("mode", list(PlannerMode))
def test_cap_below_the_klc_is_the_cruise(planar2, mode):
    """Boundary speeds at the cap (below the KLC and torque-feasible): the plan is a cruise at sd_max; from rest
    the cruise is at most the cap and the plan no shorter than at the cap throughout."""
    path = JointLine([-0.5, 0.3], [0.6, 1.2])
    free = plan_segment(planar2, path, mode=mode)
    cap = 0.3 * free.sd_cruise
    plan = plan_segment(planar2, path, cap, cap, mode=mode, sd_max=cap)
    assert plan.sd_cruise == cap and plan.sd0 == cap and plan.sdf == cap
    assert plan.duration == pytest.approx(1.0 / cap, rel=1e-12)
    over = plan_segment(planar2, path, 3 * cap, 3 * cap, mode=mode, sd_max=cap)  # requests above: lowered to it
    assert over.sd_cruise == cap and over.duration == plan.duration
    assert [m.split(" 1/s")[0] for m in over.lowered] == [f"{n} lowered from {3 * cap:.9g} to sd_max {cap:.9g}"
                                                          for n in ("sd0", "sdf")]
    rest = plan_segment(planar2, path, mode=mode, sd_max=cap)
    assert rest.t_c > rest.t_a and rest.sd_cruise <= cap and rest.duration > free.duration


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, -math.inf, "1", None, True, 1j, [1.0]])
def test_bad_cap_names_sd_max(planar2, bad):
    with pytest.raises(PlanningError, match="sd_max"):
        plan_segment(planar2, JointLine([0.0, 0.5], [0.4, 0.9]), sd_max=bad)
