"""The predicted torque inside the phases (pitom's addition to the tuning of 5.2.2), hand-checked."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.path import JointLine
from pitom.planning import PlannerMode, performance_measures, plan_segment

THESIS = PlannerMode.THESIS
from pitom.planning.dynamics import PathDynamics, evaluator_for
from pitom.planning import _core
from pitom.planning.tvp import _RHO_EVEN, _USE_ALL, _friction


def _largest_feasible_speed(A, B, C, al, be, T, lo, hi):
    """_core.largest_feasible_speed on one-joint rows (N,) with limits T (N,) (one column per distinct T)."""
    w = _core.largest_feasible_speed(A[:, None] / T[:, None], B[:, None] / T[:, None], C[:, None] / T[:, None],
                                     al[:, None], be[:, None], np.ones(1), lo, hi)
    return None if w != w else w


def _pd(s, m, b, g, dq):
    a = lambda v: np.array([float(v)])  # noqa: E731
    return PathDynamics(np.float64(s), a(0.0), a(dq), a(0.0), a(m), a(b), a(0.0), a(g), a(g))


def test_predictor_is_exact_for_cubics_and_switches_coulomb(planar2):
    """Four nodes reproduce a cubic m(s) = s³ − s and g(s) = 2 − s² exactly; f'(s) = 0.5 − s reverses at
    s = 0.5, so the Coulomb part of e is r·f_c⁺ before and r·f_c⁻ after (joint 1 of planar2's drive)."""
    ev = evaluator_for(planar2)
    xs = [0.0, 0.2, 0.7, 1.0]
    dyn = []
    for x in xs:
        d = _pd(x, x**3 - x, 3.0, 2 - x * x, 0.5 - x)
        dyn.append(PathDynamics(d.s, *(np.repeat(a, 2) for a in (d.q, d.dq_ds, d.d2q_ds2, d.m, d.b, d.d, d.e, d.g))))
    tab = np.array([[d.m, d.b, d.d, d.e, d.g, d.dq_ds] for d in dyn])
    x, vall, invl = _core.pred_nodes(np.array(xs), tab, _USE_ALL)  # the tuning's 4-point predictor
    fric = _friction(ev)
    s = np.array([0.1, 0.45, 0.55, 0.9])
    m, b, d, e = _core.pred_at(x, vall, invl, fric, s)
    assert np.allclose(m[:, 0], s**3 - s, atol=1e-13)
    assert np.allclose(b[:, 0], 3.0, atol=1e-13)
    r, fv = planar2.drive.gear_ratio[0], planar2.drive.viscous[0]
    assert np.allclose(d[:, 0], r * r * fv * (0.5 - s), atol=1e-11)
    coul = np.where(0.5 - s > 0, r * planar2.drive.coulomb_pos[0], r * planar2.drive.coulomb_neg[0])
    assert np.allclose(e[:, 0], 2 - s * s + coul, atol=1e-11)
    # the checked fractions of a phase include both sides of the reversal
    rev = _core.pred_reversals(x, vall, invl, 2, 0.0, 1.0)
    assert np.allclose(rev, 0.5, atol=1e-15)  # the root of f' = 0.5 − s, exactly (both joints)
    rho = _core.pred_rho(rev, _RHO_EVEN, 0.0, 1.0)
    assert np.any(np.abs(rho - (0.5 - 1e-6)) < 1e-9) and np.any(np.abs(rho - (0.5 + 1e-6)) < 1e-9)


def test_reversals_are_every_sign_change_of_the_predicted_dq():
    """pred_reversals finds the sign changes of the cubic Lagrange f'_i exactly: on seeded random node values
    (4 nodes, 6 joints) against a dense scan (2·10⁵ points, each sign change bracketed to 1e-5), including
    two sign changes closer than the former 257-point grid's spacing; a double root (no sign change) is not
    a reversal; restricted to (a, b)."""
    rng = np.random.default_rng(11)
    xs = np.array([0.0, 0.3, 0.62, 1.0])
    grid = np.linspace(0.0, 1.0, 200001)
    for trial in range(40):
        dof = 6
        tab = np.zeros((4, 6, dof))
        if trial == 0:  # f'_0 = (s − 0.4)(s − 0.4015)(s − 0.9): two reversals 1.5e-3 apart; f'_1 = (s − 0.5)²
            tab[:, 5, 0] = (xs - 0.4) * (xs - 0.4015) * (xs - 0.9)
            tab[:, 5, 1] = (xs - 0.5) ** 2
            tab[:, 5, 2:] = 1.0
        else:
            tab[:, 5, :] = rng.normal(size=(4, dof))
        x, vall, invl = _core.pred_nodes(xs, tab, _USE_ALL)
        for a, b in ((0.0, 1.0), (0.2, 0.7)):
            rev = np.sort(_core.pred_reversals(x, vall, invl, dof, a, b))
            want = []
            for i in range(dof):
                F = np.polyval(np.polyfit(xs, tab[:, 5, i], 3), grid)
                k = np.nonzero(F[:-1] * F[1:] < 0)[0]
                want += [grid[j] for j in k if a < grid[j] and grid[j + 1] < b]
            assert rev.size == len(want), (trial, a, b, rev, want)
            assert np.allclose(rev, np.sort(want), atol=1e-5)
            for r in rev:  # each is a root of its polynomial to rounding
                assert np.min(np.abs(np.polyval(np.polyfit(xs, tab[:, 5, :], 3), r))) < 1e-12
        if trial == 0:
            rev = np.sort(_core.pred_reversals(x, vall, invl, dof, 0.0, 1.0))
            assert np.allclose(rev, [0.4, 0.4015, 0.9], atol=1e-14)


def _descent_equals_scan(trial, descent, scan, *args):
    """descent(*args) == scan(*args) (both nan counts as equal); returns whether the answer is nan."""
    a, b = descent(*args), scan(*args)
    assert (a == b) or (a != a and b != b), (trial, a, b)
    return a != a


def _quad_scan(P, Q, R, tau, lo, hi):
    """The scan of every candidate alone (_core._scan), on the rows of largest_feasible."""
    return _core._scan(_core._QUAD, P, Q, R, P, P, tau, lo, hi)


def _speed_scan(A, B, C, al, be, tau, lo, hi):
    """The scan of every candidate alone (_core._scan), on the rows of largest_feasible_speed."""
    return _core._scan(_core._SPEED, A, B, C, al, be, tau, lo, hi)


def _speed_rows(rng, K, dof):
    """Seeded α, β rows of largest_feasible_speed, 20 % with α = 0 (a fixed boundary speed)."""
    al = rng.uniform(0.0, 1.0, (K, dof))
    al[rng.uniform(size=(K, dof)) < 0.2] = 0.0
    return al, rng.uniform(0.0, 0.5, (K, dof))


def test_largest_feasible_speed_by_hand():
    """Ramp from rest to s_a = 0.5, sample at ρ = 1/4 (ṡ² = w²/4, σ = w/2): m = 1, d = 1 ->
    τ = w² (s̈ = w²/(2·0.5)) + σ = w² + w/2 ≤ 1 -> w = (−1/2 + sqrt(1/4 + 4))/2; with a second row
    τ = 2w² (α = 0: fixed speed) ≤ 1 -> w = 1/sqrt(2), the smaller wins."""
    w1 = (-0.5 + np.sqrt(0.25 + 4.0)) / 2
    one = dict(A=np.array([1.0]), B=np.array([1.0]), C=np.array([0.0]), al=np.array([0.25]), be=np.array([0.0]),
               T=np.array([1.0]))
    assert _largest_feasible_speed(**one, lo=1e-9, hi=5.0) == pytest.approx(w1, rel=1e-12)
    two = {k: np.append(v, x) for (k, v), x in zip(one.items(), (2.0, 0.0, 0.0, 0.0, 0.0, 1.0))}
    assert _largest_feasible_speed(**two, lo=1e-9, hi=5.0) == pytest.approx(np.sqrt(0.5), rel=1e-12)
    # with a start speed: ṡ_0² = 1, σ² = 1·(1 − ρ) + ρw² (ρ = 1/2), A = 1, B = 0: w² ≤ 1 holds up to w = 1
    assert _largest_feasible_speed(np.array([1.0]), np.array([0.0]), np.array([0.0]), np.array([0.5]),
                                   np.array([0.5]), np.array([1.0]), 1e-9, 3.0) == pytest.approx(1.0, rel=1e-12)


def test_interior_check_bounds_the_ramp_torque(planar2_vertical):
    """Line 0 of the benchmark (start pose to the TCP target at radius 0.85 m, direction −157.5°): the
    seed's checks at boundaries and switching points leave 5.4 % torque violation inside the first
    ramp (gravity's curvature along 2.6 rad of joint 1); the predicted interior rows bring it under 1.5 %
    with the same 4 DT."""
    planar2 = planar2_vertical  # found on the arm with gravity in the plane
    path = JointLine(planar2.configurations["start"], [1.800106, 2.36773503])
    old = plan_segment(planar2, path, interior_check=False, mode=THESIS)
    new = plan_segment(planar2, path, mode=THESIS)
    r_old = performance_measures(planar2, path, old, n=4001).R_tau
    r_new = performance_measures(planar2, path, new, n=4001).R_tau
    assert r_old > 1.05
    assert r_new < 1.015
    assert new.dynamics_evaluations == old.dynamics_evaluations == 4
    assert new.duration > old.duration  # the price of staying within the limits


def test_interior_check_must_be_bool(planar2):
    from pitom.errors import PlanningError

    path = JointLine(planar2.configurations["start"], [1.8, 2.3])
    with pytest.raises(PlanningError, match="interior_check"):
        plan_segment(planar2, path, interior_check=1)


def test_slope_predictor_is_exact_for_cubics(planar2):
    """Values and slopes at 0 and 1 fix a cubic: m = s³ (m' = 0, 3), g = 1 + 2s − s² (g' = 2, 0); the
    difference points carry the slope exactly (linear data around each boundary), so the Hermite
    polynomial must reproduce both cubics."""
    from pitom.planning.tvp import _SLOPE_STEP, _SlopePredictor

    ev = evaluator_for(planar2)
    h = _SLOPE_STEP

    def pd2(s, m, g):
        d = _pd(s, m, 0.0, g, 1.0)
        return PathDynamics(d.s, *(np.repeat(a, 2) for a in (d.q, d.dq_ds, d.d2q_ds2, d.m, d.b, d.d, d.e, d.g)))

    pred = _SlopePredictor(pd2(0.0, 0.0, 1.0), pd2(h, 0.0, 1.0 + 2 * h), pd2(1 - h, 1.0 - 3 * h, 2.0), pd2(1.0, 1.0, 2.0), ev)
    s = np.array([0.1, 0.37, 0.8])
    m, _, _, e = pred.terms(s)
    assert np.allclose(m[:, 0], s**3, atol=1e-12)
    r = planar2.drive.gear_ratio[0]
    assert np.allclose(e[:, 0], 1 + 2 * s - s * s + r * planar2.drive.coulomb_pos[0], atol=1e-10)


def test_boundary_slopes_option(planar2_vertical):
    """Benchmark line 16 (start pose to the TCP target at radius 1.75 m, direction −157.5°): with the slopes
    (2 more DT) the first ramp is placed by the predicted torque along it and ends later at a higher
    cruise (measured: s_a 0.166 -> 0.228, cruise 0.474 -> 0.549 1/s, t_f −7.5 %), within the limits."""
    planar2 = planar2_vertical  # found on the arm with gravity in the plane
    path = JointLine(planar2.configurations["start"], [2.97865263, 0.87766802])
    base = plan_segment(planar2, path, mode=THESIS)
    slo = plan_segment(planar2, path, boundary_slopes=True, mode=THESIS)
    assert base.dynamics_evaluations == 4 and slo.dynamics_evaluations == 6
    assert slo.path_evaluations == base.path_evaluations + 2
    assert slo.duration < 0.95 * base.duration
    assert slo.s_a > base.s_a and slo.sd_cruise > base.sd_cruise
    assert performance_measures(planar2, path, slo, n=4001).R_tau < 1.0 + 1e-6
    from pitom.errors import PlanningError

    with pytest.raises(PlanningError, match="predict_ramps"):
        plan_segment(planar2, path, boundary_slopes=True, predict_ramps=False)
    with pytest.raises(PlanningError, match="boundary_slopes"):
        plan_segment(planar2, path, boundary_slopes="yes")


@pytest.mark.parametrize("robot_name,kind,n", [("planar2", "line", 12), ("planar2", "bezier", 12), ("puma560", "arc", 4)])
def test_boundary_slopes_contract(robot_name, kind, n, planar2, puma560):
    """The numerical contract of docs/planning.md section 3 with ``boundary_slopes=True`` (≤ 6 DT):
    KLC, exact checkpoint torques within the limits, the thesis mode's dense speed bound; with the dense
    guarantee on top, its dense bounds. (Draw 6 of the lines is a
    rest-to-rest μDLC whose switch peaked 1.3e-3 1/s above the KLC between two grid points — in the
    default mode too — until the switch itself was checked.)"""
    from test_tvp_plan_segment import THESIS_SPEED, _draw, _torque_at

    robot, draws = _draw(robot_name, kind, n, 2000 + n + len(kind), planar2, puma560)
    for path, sd0, sdf in draws:
        ver = plan_segment(robot, path, sd0, sdf, boundary_slopes=True)
        pm = performance_measures(robot, path, ver, n=3001, tau_max=ver.tau_limit, qd_max=ver.qd_limit)
        assert pm.R_v <= 1.0 + 1e-9 and pm.R_tau <= 1.005, (pm.R_v, pm.R_tau)
        plan = plan_segment(robot, path, sd0, sdf, boundary_slopes=True, mode=THESIS)
        assert plan.dynamics_evaluations <= 6 and plan.sd0 <= sd0 + 1e-12 and plan.sdf <= sdf + 1e-12
        t = np.linspace(0.0, plan.duration, 3001)
        s, sd, _ = plan.at_time(t)
        assert np.all(sd <= plan.klc(s) + 1e-9)
        tau_cp = _torque_at(robot, path, plan.checkpoint_s, plan.checkpoint_sd, plan.checkpoint_sdd)
        assert np.all(np.abs(tau_cp) <= plan.tau_limit * (1 + 1e-9))
        pm = performance_measures(robot, path, plan, n=3001, tau_max=plan.tau_limit, qd_max=plan.qd_limit)
        assert pm.R_v <= THESIS_SPEED, pm.R_v


def test_largest_feasible_descent_equals_the_scan_of_every_candidate():
    """The descent of largest_feasible / largest_feasible_speed returns the scan's answer (the largest candidate
    where every row holds, the scan trying all of them largest first) on seeded random rows of the tuning's
    size, feasible and infeasible ones, including α = 0 rows (fixed boundary speeds)."""
    rng = np.random.default_rng(5)
    n_nan = 0
    for trial in range(400):
        K, dof = int(rng.integers(1, 40)), 6
        tau = rng.uniform(0.5, 2.0, dof)
        P, Q, R = (rng.normal(size=(K, dof)) * s for s in (2.0, 0.5, 0.25))
        lo, hi = 1e-9, float(rng.uniform(0.5, 3.0))
        _descent_equals_scan(trial, _core.largest_feasible, _quad_scan, P, Q, R, tau, lo, hi)
        al, be = _speed_rows(rng, K, dof)
        n_nan += _descent_equals_scan(trial, _core.largest_feasible_speed, _speed_scan, P, Q,
                                      R, al, be, tau, lo, hi)
    assert 100 < n_nan < 300  # both outcomes exercised (with an interior answer on the others)


def test_static_screen_equals_the_grid_test_of_every_joint():
    """pred_static (which skips the grid when the Bernstein bound of every joint's predicted G plus its Coulomb term
    is within τ) answers as the grid test on pred_at's e, |e| / τ > 1 + 1e-9 at one of the 63 points, on seeded
    random tables with G near the limit (both answers exercised)."""
    from pitom.planning.tvp import _STATIC_GRID
    rng = np.random.default_rng(23)
    fric = np.abs(rng.normal(size=(3, 6))) * 0.05
    tau = np.ones(6)
    answers = set()
    for trial in range(300):
        xs = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0.05, 0.95, 2)]))
        tab = np.zeros((4, 6, 6))
        tab[:, 4, :] = rng.uniform(-1.0, 1.0, (4, 6)) * rng.uniform(0.3, 1.1)  # G
        tab[:, 5, :] = rng.normal(size=(4, 6))  # f'
        x, vall, invl = _core.pred_nodes(xs, tab, _USE_ALL)
        got = _core.pred_static(x, vall, invl, fric, _STATIC_GRID, tau)
        e = _core.pred_at(x, vall, invl, fric, _STATIC_GRID)[3]
        assert got == bool((np.abs(e) / tau > 1.0 + 1e-9).any()), trial
        answers.add(got)
    assert answers == {True, False}


@pytest.mark.parametrize("scale", [1e-200, 1e-170, 1.0, 1e200])
def test_poly_sign_changes_at_any_scale(scale):
    """poly_sign_changes finds the sign changes of a cubic whatever its scale: f = scale·(s − 0.25)(s − 0.5)(s − 2)
    and the linear scale·(s − 0.5) — a sign test by u·v < 0 loses them below |f| ≈ 1e-162 (the product underflows
    to −0), review 7."""
    c = scale * np.array([[-0.25 * 0.5 * 2.0, 0.25 * 0.5 + 0.25 * 2.0 + 0.5 * 2.0, -(0.25 + 0.5 + 2.0), 1.0],
                          [-0.5, 1.0, 0.0, 0.0]])
    got = _core.poly_sign_changes(c, 0.0, 1.0)
    assert np.allclose(got, [0.25, 0.5, 0.5], rtol=0.0, atol=1e-14), got


def test_largest_feasible_descent_equals_the_scan_on_ill_conditioned_rows():
    """The descent returns the scan's answer on rows whose terms are 10³–10⁸ times the limit and cancel near the
    answer (x ≈ 0.7): there the computed root of a row may lie just outside the band it bounds (the row fails at its
    own root by more than the 1e-12 allowance), and a step to that row's next root skipped a strictly feasible
    candidate (up to 2.6e-6 below the scan before review 7); such failures within the row's rounding go to the
    scan."""
    rng = np.random.default_rng(7)
    for trial in range(1500):
        K, dof = int(rng.integers(1, 8)), 3
        tau = rng.uniform(0.5, 2.0, dof)
        P, Q = (rng.normal(size=(K, dof)) * s * 10 ** rng.uniform(3, 8) for s in (2.0, 0.5))
        R = -(P * 0.7**2 + Q * 0.7) + rng.normal(size=(K, dof)) * 0.5
        lo, hi = 1e-9, float(rng.uniform(0.5, 3.0))
        _descent_equals_scan(trial, _core.largest_feasible, _quad_scan, P, Q, R, tau, lo, hi)
        al, be = _speed_rows(rng, K, dof)
        C = -(P * 0.7**2 + Q * np.sqrt(al * 0.7**2 + be)) + rng.normal(size=(K, dof)) * 0.5
        _descent_equals_scan(trial, _core.largest_feasible_speed, _speed_scan, P, Q, C, al, be,
                             tau, lo, hi)
