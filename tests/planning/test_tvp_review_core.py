"""Findings of the issue-4 review of the compiled planner core, each on the reviewer's seeded case.

Seeds: the review sweep's stream (tests/planning/review_cases.py), draw k of seed 31337 or 9001. Each test
failed before its fix (the failure named in its docstring)."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.errors import PathError, PlanningError
from pitom.path import JointLine
from pitom.planning import RegionType, TuningCase, plan_segment
from pitom.planning import _core, tvp

from review_cases import sweep_case
from test_tvp_guarantee import check_guaranteed


def _contract(robot, plan, req0, reqf):
    t = np.linspace(0.0, plan.duration, 2001)
    s, sd, _ = plan.at_time(t)
    assert np.all(np.isfinite([plan.duration, plan.t_a, plan.t_c])) and plan.duration > 0
    assert np.all(sd <= np.asarray(plan.klc(s)) * (1 + 1e-9) + 1e-12)
    assert np.all(np.abs(plan.checkpoint_torque) <= plan.tau_limit * (1 + 1e-9))
    assert plan.sd0 <= req0 and plan.sdf <= reqf
    assert 0.0 <= plan.s_a <= plan.s_c <= 1.0


# ------------------------------------------------------------------ 1. division by zero -> typed error
def test_brake_to_rest_at_the_end_plans():
    """31337 #127 (puma560 arc, 21.4999 -> 0, CurvatureKnots, SIMULTANEOUS): μDLC brakes to rest at
    s = 1 − 7.1e-13; the last phase of 7e-13 at zero speed raised a bare ZeroDivisionError (the kernel's
    float v, where the reference's np.float64 gave inf). With v = 0 the switching point snaps onto s = 1."""
    robot, path, sd0, sdf, opts = sweep_case(31337, 127)
    plan = plan_segment(robot, path, sd0, sdf, **opts)
    _contract(robot, plan, sd0, sdf)
    assert plan.s_a == plan.s_c == 1.0 and plan.sd_cruise == 0.0 and plan.sdf == 0.0
    assert plan.at_time(plan.duration) == (1.0, 0.0, 0.0) or plan.at_time(plan.duration)[:2] == (1.0, 0.0)


def test_zero_cruise_speed_case_is_planned_through_rest():
    """9001 #34 (puma560 arc, 16.33/85.09, 3 knots): the tuned plan cruised at ṡ = 0 over s ∈ [0.116, 0.886]
    (ZeroDivisionError first, then a PlanningError naming the phase): the sequential tuning's last ramp from
    w = 0 was placed at s_c' > s_a. A last ramp from rest now starts at s_a (_core.last_ramp; reproducer in
    test_tvp_through_rest.py): a TVP through rest that meets the default mode's contracts."""
    robot, path, sd0, sdf, opts = sweep_case(9001, 34)
    plan = plan_segment(robot, path, sd0, sdf, **opts)
    assert plan.s_c == plan.s_a or plan.sd_cruise > 0.0
    check_guaranteed(robot, path, plan)


@pytest.mark.parametrize("num", [float, np.float64])
def test_phase_times_guards_are_explicit(num):
    """Same result and the same typed error for Python and numpy floats (a float divides by zero with
    ZeroDivisionError, an np.float64 with inf and a warning)."""
    f = lambda *a: tvp._Shape(*(num(x) for x in a), RegionType.COLLAPSED)  # noqa: E731
    assert tvp._phase_times(f(0.0, 0.0, 1.0, -1.0, 1.0, 0.5, 0.5)) == (1.0, 1.0, 2.0)
    assert tvp._phase_times(f(1.0, 0.0, 0.0, -1.0, 1.0, 0.0, 0.5)) == (0.0, 0.5, 1.5)  # no first ramp
    for bad in (f(0.0, 0.0, 1.0, -1.0, 0.0, 0.3, 0.6), f(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1e-13),
                f(1.0, 0.0, -1.0, 0.0, 0.0, 0.5, 0.5), f(0.0, 0.0, 0.0, 0.0, 0.0, 1e-300, 1e-300)):
        with pytest.raises(PlanningError, match="zero speed"):
            tvp._phase_times(bad)


# ------------------------------------------------------------------ 2. switching points just outside [0, 1]
def test_switching_point_rounding_below_zero():
    """31337 #162 (planar2 Bézier, 13.14/43.87, 3 knots): x_a = x_c = −7.5e-13 reached path.evaluate, whose
    PathError blamed the path. Snapped onto 0 in the kernel."""
    robot, path, sd0, sdf, opts = sweep_case(31337, 162)
    plan = plan_segment(robot, path, sd0, sdf, **opts)
    _contract(robot, plan, sd0, sdf)
    assert plan.s_a == plan.s_c == 0.0 and plan.sdd_start == 0.0


def test_snap_unit_window():
    eps = _core.SNAP
    xs = [-2 * eps, -eps, -0.5 * eps, -5e-324, 0.0, 5e-324, 0.5 * eps, eps, 2 * eps, 0.5, 1 - 2 * eps,
          1 - eps, 1 - 0.5 * eps, np.nextafter(1.0, 0.0), 1.0, np.nextafter(1.0, 2.0), 1 + 0.5 * eps, 1 + eps, 1 + 2 * eps]
    for stop in (False, True):
        for x in xs:
            got = _core.snap_unit(x, stop)
            if 0.0 <= x <= 1.0 and not stop:
                assert got == x  # points on the interval never move (existing plans unchanged)
            if -eps <= x < 0 or 1 < x <= 1 + eps:
                assert 0.0 <= got <= 1.0
        assert _core.snap_unit(-2 * eps, stop) == -2 * eps  # beyond the window: left to the callers' checks
    assert _core.snap_unit(1 - 0.5 * eps, True) == 1.0 and _core.snap_unit(0.5 * eps, True) == 0.0


# ------------------------------------------------------------------ 3. boundary-speed lowering
def _messages_lower(plan):
    for m in plan.lowered:
        if " lowered from " in m and " to the KLC" not in m:
            body = m.split(" lowered from ")[1].split(" 1/s")[0]
            frm, to = body.split(" to ")
            assert frm != to, m  # never a no-op
            assert all(float(b) <= float(a) for a, b in zip(frm.split(", "), to.split(", "))), m
        if " raised back from " in m:
            frm, to = m.split(" raised back from ")[1].split(" 1/s")[0].split(" to ")
            assert float(to) > float(frm), m
    assert len(set(plan.lowered)) == len(plan.lowered)


def test_no_op_lowering_not_reported():
    """31337 #113 (heavy6 arc, torque scale 0.6): the old loop reported "sdf lowered from 0.253054153 to
    0.253054153" (no progress) and repeated such rounds. Now a round without progress ends the loop and every
    reported lowering lowers."""
    robot, path, sd0, sdf, opts = sweep_case(31337, 113)
    plan = plan_segment(robot, path, sd0, sdf, **opts)
    _messages_lower(plan)
    assert not any("0.253054153 to 0.253054153" in m for m in plan.lowered)
    _contract(robot, plan, sd0, sdf)


def _raises_back(plan, side):
    """(from, to) of every "<side> raised back from a to b 1/s" message of the plan."""
    out = []
    for m in plan.lowered:
        if m.startswith(f"{side} raised back from "):
            a, b = m.split(" raised back from ")[1].split(" 1/s")[0].split(" to ")
            out.append((float(a), float(b)))
    return out


def test_joint_lowering_raises_each_side_back():
    """After lowering both speeds by one factor, each side is raised back by bisection as far as a shape
    exists (never above what entered the lowering): 31337 #274 (puma560 arc) sdf 9.574 -> 9.815 (plan
    0.1429 -> 0.1399 s); 31337 #403, the (5.11) equal-speed branch, (1.079, 1.079) -> (4.131, 1.544)
    where (4.131, 1.714) entered (plan 3.61 -> 1.92 s). Before: no raise-back messages.

    The route to the raise-back depends on rounding (issue 10: on another x86-64 machine #274 took the
    "lowering one side at a time did not converge" branch and was raised back from 9.776, ending at the same
    speed), so the outcome is asserted — a raise-back that raises, the speeds within the requests, the
    contract and the duration — not the printed intermediate."""
    robot, path, sd0, sdf, opts = sweep_case(31337, 274)
    plan = plan_segment(robot, path, sd0, sdf, **{"verify": False, **opts})  # the thesis' lowering
    up = _raises_back(plan, "sdf")
    assert up and all(b > a for a, b in up)
    assert 9.5 < up[-1][1] <= sdf and plan.sdf <= up[-1][1]  # the bisection's end (9.815 here), then tuned
    _messages_lower(plan)
    _contract(robot, plan, sd0, sdf)
    assert plan.duration < 0.1429 * 0.99
    robot, path, sd0, sdf, opts = sweep_case(31337, 403)
    plan = plan_segment(robot, path, sd0, sdf, **{"verify": False, **opts})
    up0, upf = _raises_back(plan, "sd0"), _raises_back(plan, "sdf")
    assert up0 and upf and all(b > a for a, b in up0 + upf)
    assert 4.0 < up0[-1][1] <= sd0 and 1.5 < upf[-1][1] <= sdf  # (4.131, 1.714) entered here; the route may differ
    _messages_lower(plan)
    _contract(robot, plan, sd0, sdf)
    assert plan.duration < 2.0


def test_zero_length_ramp_has_no_acceleration():
    """31337 #418 (puma560 line, torque scale 0.3): with the raise-back the shape has x_a = min(x_a, x_c) = 0
    and a1 ≠ 0; the tuning checked the s = 0 row with that a1 while the plan reports s̈ = 0 there (torque
    1.0077 × limit). A ramp of zero length now has zero acceleration in the shape (kernel and reference)."""
    robot, path, sd0, sdf, opts = sweep_case(31337, 418)
    plan = plan_segment(robot, path, sd0, sdf, **opts)
    _contract(robot, plan, sd0, sdf)
    assert plan.s_a == 0.0 and plan.sdd_start == 0.0


# ------------------------------------------------------------------ 5. non-finite q, f', f'' at a knot
class _NanPath:
    """Joint line with a NaN in q, f' or f'' at s = w only (nan0.py of the review)."""

    dof = 2

    def __init__(self, w, which):
        self.w, self.which = w, which

    def evaluate(self, x):
        x = np.asarray(x, float)
        q = np.stack([0.3 + 0.5 * x, 0.4 + 0.2 * x], -1)
        d = np.ones_like(q) * [0.5, 0.2]
        dd = np.zeros_like(q)
        bad = np.where(np.abs(x - self.w) < 1e-9, np.nan, 0.0)[..., None]
        if self.which == "q":
            q = q + bad
        elif self.which == "d":
            d = d + bad
        else:
            dd = dd + bad
        return q, d, dd


@pytest.mark.parametrize("which, name", [("q", "position"), ("d", "tangent"), ("dd", "curvature")])
@pytest.mark.parametrize("w", [0.0, 0.5, 0.75, 1.0])
def test_non_finite_knot_values_raise(planar2, which, name, w):
    """A NaN f'' at an interior knot (s = 0.5, 0.75 of 5 knots) was accepted silently (NaN comparisons skip
    it) and a plan returned; now a PathError names s and the quantity (status 2 of the kernel)."""
    with pytest.raises(PathError, match=f"non-finite {name}.* s = {w:g}"):
        plan_segment(planar2, _NanPath(w, which), 0.2, 0.2)


def test_non_finite_knot_values_curvature_knots(planar2):
    from pitom.planning import CurvatureKnots

    with pytest.raises(PathError, match="non-finite curvature.* s = 0.25"):
        plan_segment(planar2, _NanPath(0.25, "dd"), klc_knots=CurvatureKnots())


def test_knot_pass_status_names_the_knot():
    s = np.linspace(0, 1, 5)
    q = np.outer(s, np.ones(2))  # consistent with f' = 1 (the chord check compares Δq with ∫f')
    dq = np.ones((5, 2))
    ddq = np.zeros((5, 2))
    ddq[3, 1] = np.inf
    from pitom.planning.klc import _PEAK_BASIS, _PEAK_TAU

    st, _, k, s_bad = _core.knot_pass(s, q, dq, ddq, np.ones(2), _PEAK_BASIS, _PEAK_TAU)
    assert (st, k, s_bad) == (2, 3, 0.75)
    ddq[3, 1] = 0.0
    assert _core.knot_pass(s, q, dq, ddq, np.ones(2), _PEAK_BASIS, _PEAK_TAU)[0] == 0
    q[2:] += 0.1  # a jump of q between the knots 0.25 and 0.5 that f' does not show: the chord check halves it
    st, _, k, s_new = _core.knot_pass(s, q, dq, ddq, np.ones(2), _PEAK_BASIS, _PEAK_TAU)
    assert (st, k, s_new) == (1, 1, 0.375)


# ------------------------------------------------------------------ 6. coverage of the region types and tuning cases
# hand-made planar2 joint lines (direction, length L, sd0·L, sdf·L) found to produce each region type
_REGION_CASES = [((0.8, -0.6), 0.3, 0.0, 0.0), ((0.8, -0.6), 0.3, 0.0, 3.0), ((0.8, -0.6), 0.1, 1.0, 3.0),
                 ((0.8, -0.6), 0.03, 3.0, 0.2), ((-0.8, 0.6), 0.1, 3.0, 1.0), ((0.0, 1.0), 0.1, 1.0, 3.0),
                 ((0.8, -0.6), 0.3, 1.0, 0.0)]


def test_every_region_type_and_tuning_case(planar2_vertical):
    """Every admissible-region type a plan can end in (U11_L12, U11_L21, U11_L22, U12_L22, U21_L22,
    COLLAPSED) and every tuning case (NONE, FIXED_BOUNDARY, FREE_BOUNDARY) occurs. (OTHER is the label of an upper/lower pair outside Figure 5.4; no
    plan of the sweeps ended in it.)"""
    planar2 = planar2_vertical  # found on the arm with gravity in the plane
    regions, cases = set(), set()
    for d, L, a, b in _REGION_CASES:
        path = JointLine([-0.5, 1.2], [-0.5 + d[0] * L, 1.2 + d[1] * L])
        plan = plan_segment(planar2, path, a / L, b / L)
        regions.add(plan.region)
        cases.add(plan.tuning)
    assert regions == set(RegionType) - {RegionType.OTHER}
    assert cases == set(TuningCase)
