"""The interior static check (``tvp._check_interior_static``: e = G + Coulomb of (5.4) alone beyond the scaled limit
inside a segment) in the default mode (user trial 3, F7): its 4-point predictor of e is off by 15–140 % on curved
Béziers against gravity, and the default mode refused segments that TOPP-RA and the planner without the check plan
within the limits. The points the predictor flags are now evaluated (one DT each) and only a confirmed excess is
raised; the thesis mode (no DT beyond its four) keeps the prediction and says so."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.errors import PlanningError
from pitom.planning import PlannerMode, plan_segment

from test_tvp_guarantee import check_guaranteed

THESIS = PlannerMode.THESIS

# (control points, torque scale): the trial's request and two of a seeded search (default_rng(6), draws 45, 49)
# that the predictor refuses
FALSE_REFUSALS = [
    ([[1.341701, 1.835398], [-1.537072, -0.070411], [1.736051, -0.305918]], 0.9307301318226884),
    ([[-1.400103215217269, -0.7961685753519134], [1.4031805543243419, 0.4867093826372937],
      [1.3500768320948837, 0.4193287679633846]], 0.942021611905998),
    ([[1.928495156477776, -0.09385244816673888], [-1.394727121064851, -0.8396894196217475],
      [0.924587257114021, -0.9228020130495507]], 0.9956900933837017),
]
# the same search's draws 89 (a Bézier) and 96 (a line): e alone does exceed the scaled limit inside
TRUE_REFUSALS = [
    (pitom.JointBezier, [[0.775098623072469, 0.05134748085788576], [-1.3919127111607907, 1.1431766407698176],
                         [1.675091598310368, 0.5915320060396421]], 0.7186312125651904),
    (lambda c: pitom.JointLine(c[0], c[2]), [[0.15052407602110351, -1.6062177759278238],
                                             [0.07648260368194038, -1.1861309833607252],
                                             [-0.8775025706668549, 1.7267525552554077]], 0.7324831151953897),
]


@pytest.fixture(scope="module")
def robot():
    return pitom.load_robot("planar2-vertical")


def _static_ratio(robot, path, ts, n=20001):
    """max over s of |G(q(s)) + r f_c sign(f'(s))| / (ts τ_max): e of (5.4), independently (Pinocchio's gravity and
    the drive's friction at a vanishing speed along f', which leaves its Coulomb part)."""
    s = np.linspace(0.0, 1.0, n)
    q, dq, _ = path.evaluate(s)
    e = robot.gravity(q) + robot.drive.link_friction(1e-12 * dq)
    return float(np.max(np.abs(e) / (ts * np.asarray(robot.limits.tau_max))))


@pytest.mark.parametrize("k", range(len(FALSE_REFUSALS)))
def test_the_default_mode_plans_what_only_the_predictor_refused(robot, k):
    ctrl, ts = FALSE_REFUSALS[k]
    path = pitom.JointBezier(ctrl)
    assert _static_ratio(robot, path, ts) < 1.0  # e alone is within the scaled limit everywhere
    plan = plan_segment(robot, path, torque_scale=ts)
    check_guaranteed(robot, path, plan)  # the dense contract: speed ≤ q̇_max (1e-9), torque ≤ 1.005 τ on samples
    with pytest.raises(PlanningError, match=r"e of 5\.4, predicted\).*is predicted to need"):
        plan_segment(robot, path, torque_scale=ts, mode=THESIS)  # the thesis mode: the prediction decides


@pytest.mark.parametrize("k", range(len(TRUE_REFUSALS)))
def test_a_confirmed_interior_excess_is_still_refused_naming_the_joint(robot, k):
    build, ctrl, ts = TRUE_REFUSALS[k]
    path = build(ctrl)
    assert _static_ratio(robot, path, ts) > 1.0
    with pytest.raises(PlanningError, match=r"e of 5\.4, evaluated\) exceed the torque limit .*joint \d needs"):
        plan_segment(robot, path, torque_scale=ts)


def test_a_tiny_lowering_is_printed_with_the_digits_that_show_it():
    """User trial 3, F12: the dense guarantee's 1e-10-relative lowering read "from 7.28470064 to 7.28470064 1/s"."""
    r = pitom.load_robot("puma560")
    h = r.configuration("home")
    plan = plan_segment(r, pitom.JointLine(h, h + 0.4), 50.0, 50.0)
    for low in plan.report.lowerings:
        a, b = low.message.split(" lowered from ")[1].split(" 1/s")[0].replace("the KLC ", "").split(" to ")
        assert a != b and float(a) != float(b), low.message
