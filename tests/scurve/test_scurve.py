"""The S-curve with T_j = 1/f_n1 (Section 4.1.1, (4.4)–(4.9)) and the 3/f_n1 bound of Section 4.4."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import quad, solve_ivp

import pitom
from pitom.errors import PlanningError
from pitom.path import CartesianArc, JointLine
from pitom.planning import plan_segment
from pitom.planning.scurve import ModeAt, SCurvePlan, plan_scurve
from pitom.robot.modes import locked_motor_modes


@pytest.fixture(scope="module")
def robots():
    return {name: pitom.load_robot(name) for name in ("planar2", "puma560", "heavy6")}


def _random_lines(robot, rng, n):
    lo, hi = robot.limits.q_min, robot.limits.q_max
    out = []
    while len(out) < n:
        q0 = rng.uniform(lo + 0.2 * (hi - lo), hi - 0.2 * (hi - lo))
        q1 = np.clip(q0 + rng.uniform(-1.5, 1.5, robot.dof), lo + 0.05, hi - 0.05)
        if np.linalg.norm(q1 - q0) > 0.3:
            out.append(JointLine(q0, q1))
    return out


def _half_circle(robot):
    q0 = robot.configuration("home")
    X0 = robot.fk(q0)
    return CartesianArc.from_centre(robot, X0, X0[:3, 3] + [0.05, 0.0, 0.0], (0.0, 1.0, 0.0), np.pi, q0)


@pytest.mark.parametrize("name", ["planar2", "puma560", "heavy6"])
def test_contract_on_seeded_segments(robots, name):
    """Rest to rest, s ∈ [0, 1] monotone, peaks within the TVP's, limits met on the exact check,
    T_j = 1/f_n1 of (4.8) at the end pose."""
    robot = robots[name]
    rng = np.random.default_rng(7)
    for path in _random_lines(robot, rng, 6):
        sc = plan_scurve(robot, path)
        f_end = locked_motor_modes(robot, path.q_end).frequencies[0]
        assert sc.f_n1 == pytest.approx(f_end, rel=1e-12)
        assert sc.t_j == pytest.approx(1.0 / f_end, rel=1e-12)
        t = np.linspace(0.0, sc.duration, 3001)
        s, sd, sdd, jerk = sc.at_time(t, order=3)
        assert abs(s[0]) < 1e-12 and abs(s[-1] - 1.0) < 1e-12
        for x in (sd, sdd):
            assert abs(x[0]) < 1e-9 and abs(x[-1]) < 1e-9
        assert np.all(np.diff(s) >= -1e-12) and np.all(sd >= -1e-12)
        assert sd.max() <= sc.sd_max * (1 + 1e-12)
        assert sdd.max() <= sc.sdd_start * (1 + 1e-12) and sdd.min() >= sc.sdd_end * (1 + 1e-12)
        # the S-curve never asks more than the TVP (up to the lambda scaling)
        assert sc.sd_max <= sc.tvp.sd_cruise * (1 + 1e-12)
        assert sc.sdd_start <= sc.tvp.sdd_start * (1 + 1e-12) and sc.sdd_end >= sc.tvp.sdd_end * (1 + 1e-12)
        assert sc.duration == pytest.approx(sc.tvp_duration + sc.t_j, rel=1e-12)
        assert sc.torque_ratio <= 1.005 and sc.speed_ratio <= 1.005
        # each ramp of the underlying TVP lasts at least T_j (so every jerk pulse lasts exactly T_j)
        t1, t2, t3 = sc.tvp_phase_times
        assert t1 >= sc.t_j * (1 - 1e-12) and t3 - t2 >= sc.t_j * (1 - 1e-12)
        # the jerk takes only the values ±a/T_j, their sums, or 0 (piecewise constant)
        levels = np.array([0.0, sc.sdd_start, -sc.sdd_start, sc.sdd_end, -sc.sdd_end,
                           sc.sdd_end - sc.sdd_start, sc.sdd_start - sc.sdd_end]) / sc.t_j
        assert np.min(np.abs(jerk[:, None] - levels[None, :]), axis=1).max() < 1e-6 * np.abs(levels).max()


def test_derivatives_agree_with_finite_differences(robots):
    sc = plan_scurve(robots["puma560"], _half_circle(robots["puma560"]))
    # sample away from the jerk switching instants (s⃛ jumps there)
    t = np.linspace(0.003, sc.duration - 0.003, 61)
    h = 1e-6
    up, dn, mid = sc.at_time(t + h, order=3), sc.at_time(t - h, order=3), sc.at_time(t, order=3)
    for k, scale in ((0, sc.sd_max), (1, sc.sdd_start), (2, sc.sdd_start / sc.t_j)):
        fd = (up[k] - dn[k]) / (2 * h)
        near_jump = np.zeros(t.size, bool)
        if k == 2:
            t1, t2, t3 = sc.tvp_phase_times
            for tk in (0.0, t1, t2, t3):
                for sh in (0.0, sc.t_j):
                    near_jump |= np.abs(t - tk - sh) < 2 * h
        assert np.max(np.abs(fd - mid[k + 1])[~near_jump]) < 1e-5 * scale


def test_is_the_box_average_of_the_tvp_when_no_ramp_is_stretched(robots):
    """Independent check of (4.4)/(4.5): s(t) = T_j⁻¹∫_{t−T_j}^t s_tvp by quadrature of plan_segment's
    own TVP (a short T_j, so that the TVP's ramps are longer than T_j and nothing is changed)."""
    robot = robots["puma560"]
    path = JointLine(robot.configuration("home"), robot.configuration("home") + [1.0, -0.6, 0.8, 0, 0, 0])
    tvp = plan_segment(robot, path)
    tj = 0.5 * min(tvp.t_a, tvp.t_f - tvp.t_c)
    sc = plan_scurve(robot, path, first_mode_hz=1.0 / tj)
    assert sc.lowered == () and sc.scale == 1.0

    def s_tvp(x):
        return 0.0 if x <= 0 else (1.0 if x >= tvp.duration else tvp.at_time(x)[0])

    for t in np.linspace(0.0, sc.duration, 23):
        ref = quad(s_tvp, t - tj, t, points=[0.0, tvp.t_a, tvp.t_c, tvp.duration], epsabs=1e-13, limit=200)[0] / tj
        assert sc.at_time(t)[0] == pytest.approx(ref, abs=1e-10)
    # spectrum of the S-curve: s(jω) = s_tvp(jω)(1 − e^{−jωT_j})/(jωT_j): the acceleration's
    # transform vanishes at f = 1/T_j and 2/T_j (4.5)
    t = np.linspace(0.0, sc.duration, 40001)
    sdd = sc.at_time(t)[2]
    sdd_tvp = tvp.at_time(np.minimum(t, tvp.duration))[2] * (t <= tvp.duration)
    for k in (1, 2):
        w = 2 * np.pi * k / tj
        a = np.trapezoid(sdd * np.exp(-1j * w * t), t)
        b = np.trapezoid(sdd_tvp * np.exp(-1j * w * t), t)
        assert abs(a) < 1e-4 * abs(b)


def _modal_residual(m_r, k, q_of_t, t_end, q_final):
    """Simulate (4.2) M_r q̈ + K q = K q^d(t) from rest (scipy DOP853) to t_end and return each mode's
    residual amplitude sqrt(η² + (η̇/ω)²) [rad·√kg·m²] about q_final, η = Φᵀ M_r (q − q_final)."""
    n = m_r.shape[0]
    minv = np.linalg.inv(m_r)

    def rhs(t, x):
        q, qd = x[:n], x[n:]
        return np.concatenate([qd, minv @ (k @ (q_of_t(t) - q))])

    x0 = np.concatenate([q_of_t(0.0), np.zeros(n)])
    sol = solve_ivp(rhs, (0.0, t_end), x0, method="DOP853", rtol=1e-12, atol=1e-14, max_step=1e-3)
    w2, phi = sla.eigh(k, m_r)  # Φᵀ M_r Φ = I, Φᵀ K Φ = diag(ω²)
    q, qd = sol.y[:n, -1] - q_final, sol.y[n:, -1]
    eta, etad = phi.T @ m_r @ q, phi.T @ m_r @ qd
    return np.sqrt(eta**2 + etad**2 / w2), np.sqrt(w2) / (2 * np.pi)


def test_no_residual_vibration_of_the_first_mode_of_a_linear_two_mode_model(robots):
    """(4.7)/(4.9): on the locked-motor link model (4.2) of planar2 (two modes, M_r at the end pose,
    where f_n1 is taken) the S-curve with T_j = 1/f_n1 leaves no first-mode vibration; the TVP and a
    mistuned S-curve do."""
    robot = robots["planar2"]
    q0, q1 = np.array([0.3, 1.2]), np.array([1.1, 0.5])
    path = JointLine(q0, q1)
    m_r = robot.link_mass_matrix(q1)
    k = np.diag(robot.drive.stiffness)

    def joint(plan, dur):
        def q_of_t(t):
            s = plan.at_time(min(max(t, 0.0), dur))[0]
            return q0 + s * (q1 - q0)
        return q_of_t

    sc = plan_scurve(robot, path)
    f_modes = locked_motor_modes(robot, q1).frequencies
    assert sc.t_j == pytest.approx(1.0 / f_modes[0], rel=1e-12)
    res_s, f_check = _modal_residual(m_r, k, joint(sc, sc.duration), sc.duration, q1)
    np.testing.assert_allclose(f_check, f_modes, rtol=1e-10)
    tvp = sc.tvp
    res_t, _ = _modal_residual(m_r, k, joint(tvp, tvp.duration), tvp.duration, q1)
    bad = plan_scurve(robot, path, first_mode_hz=0.8 * f_modes[0])
    res_b, _ = _modal_residual(m_r, k, joint(bad, bad.duration), bad.duration, q1)
    print("residual mode amplitudes: S-curve", res_s, "TVP", res_t, "mistuned", res_b)
    assert res_t[0] > 0 and res_s[0] < 1e-6 * res_t[0]       # mode 1 cancelled
    assert res_b[0] > 1e-2 * res_t[0]                          # ... only by the tuned T_j
    assert res_s[1] > 1e-4 * res_t[1] and res_s[1] < res_t[1]  # mode 2 is attenuated, not cancelled


@pytest.mark.parametrize("name", ["planar2", "puma560", "heavy6"])
def test_short_point_to_point_move_takes_at_least_three_jerk_periods(robots, name):
    """Section 4.4: with T_j = 1/f_n1 a point-to-point move lasts ≥ 3/f_n1 (stop → ramp-up,
    ramp-up → ramp-down, ramp-down → stop); the shortest ones take exactly that, while the TVP of
    the same move is shorter than one period."""
    robot = robots[name]
    rng = np.random.default_rng(11)
    q = robot.configuration("home") if "home" in robot.configurations else robot.configuration("qn")
    for dist in (1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3):
        d = rng.standard_normal(robot.dof)
        path = JointLine(q, q + dist * d / np.linalg.norm(d))
        sc = plan_scurve(robot, path)
        assert sc.duration >= 3.0 * sc.t_j * (1 - 1e-12)
        if dist <= 1e-2:
            assert sc.duration == pytest.approx(3.0 * sc.t_j, rel=1e-9)
            assert sc.tvp.duration < sc.t_j


def test_mode_at_and_measured_frequency(robots):
    robot = robots["puma560"]
    path = _half_circle(robot)
    f0 = locked_motor_modes(robot, path.q_start).frequencies[0]
    f1 = locked_motor_modes(robot, path.q_end).frequencies[0]
    assert plan_scurve(robot, path, mode_at=ModeAt.START).f_n1 == pytest.approx(f0, rel=1e-12)
    assert plan_scurve(robot, path, mode_at=ModeAt.END).f_n1 == pytest.approx(f1, rel=1e-12)
    assert plan_scurve(robot, path, mode_at=ModeAt.LOWEST).f_n1 == pytest.approx(min(f0, f1), rel=1e-12)
    assert plan_scurve(robot, path, first_mode_hz=12.5).t_j == pytest.approx(0.08, rel=1e-12)


def test_lambda_scaling_is_reported_and_needed(robots):
    """When the S-curve at the TVP's speed and acceleration would exceed a torque limit, it is slowed
    by λ < 1 and the exact check then meets the limit (to the 0.5 % of the planner's contract)."""
    robot = robots["planar2"]
    hits = 0
    for path in _random_lines(robot, np.random.default_rng(1), 15):
        sc = plan_scurve(robot, path)
        if sc.scale < 1.0:
            hits += 1
            assert any("lambda" in m for m in sc.lowered)
            assert 0.995 <= sc.torque_ratio <= 1.005 or 0.995 <= sc.speed_ratio <= 1.005
    assert hits >= 2


def test_errors(robots):
    robot = robots["puma560"]
    path = _half_circle(robot)
    with pytest.raises(PlanningError, match="mode_at"):
        plan_scurve(robot, path, mode_at="end")
    for bad in (0.0, -3.0, float("nan"), "x"):
        with pytest.raises(PlanningError, match="first_mode_hz"):
            plan_scurve(robot, path, first_mode_hz=bad)
    with pytest.raises(PlanningError, match="check_samples"):
        plan_scurve(robot, path, check_samples=5)
    with pytest.raises(PlanningError, match="dynamics_grid"):
        plan_scurve(robot, path, dynamics_grid=2)
    sc = plan_scurve(robot, path)
    assert isinstance(sc, SCurvePlan)
    for t in (-0.1, sc.duration + 0.1, float("nan")):
        with pytest.raises(PlanningError, match="at_time"):
            sc.at_time(t)
    with pytest.raises(PlanningError, match="order"):
        sc.at_time(0.0, order=4)


def test_exact_limit_check_is_enforced(robots, monkeypatch):
    """Review finding 7: the final exact-dynamics check enforces torque and speed ratios
    ≤ 1 + LIMIT_TOLERANCE instead of only reporting them. A spline that under-reports the torque by
    10 % (as a badly resolved dynamics grid could) lets λ = 1 through the search; the exact check must
    then lower λ until the exact torque ratio is within the tolerance, and say so in ``lowered``."""
    from pitom.planning import scurve as S

    robot = pitom.load_robot("planar2-vertical")  # gravity makes the S-curve hit a limit on these lines
    rng = np.random.default_rng(7)
    # a line on which the S-curve itself hits a limit (the honest search needs λ < 1)
    path, honest = next((p, h) for p in _random_lines(robot, rng, 20) if (h := plan_scurve(robot, p)).scale < 0.9999)
    original = S._DynamicsSpline.ratios

    def optimistic(self, s, sd, sdd, tau, qd):
        tr, vr = original(self, s, sd, sdd, tau, qd)
        return 0.9 * tr, 0.9 * vr

    monkeypatch.setattr(S._DynamicsSpline, "ratios", optimistic)
    sc = plan_scurve(robot, path)
    assert S.LIMIT_TOLERANCE == 1e-6
    assert sc.torque_ratio <= 1.0 + S.LIMIT_TOLERANCE and sc.speed_ratio <= 1.0 + S.LIMIT_TOLERANCE
    assert max(sc.torque_ratio, sc.speed_ratio) > 0.99          # lowered to the limit, not far below
    assert any("exact-dynamics check" in note for note in sc.lowered)
    # independent check with the robot's inverse dynamics on a dense grid
    t = np.linspace(0.0, sc.duration, 4001)
    s, sd, sdd = sc.at_time(t)
    q, dq, ddq = path.evaluate(np.clip(s, 0.0, 1.0))
    tau = robot.inverse_dynamics(q, dq * sd[:, None], dq * sdd[:, None] + ddq * (sd**2)[:, None])
    assert np.max(np.abs(tau) / sc.tau_limit) <= 1.0 + 1e-4
    # the optimistic spline asked for more than the honest one; the enforced plan is no faster
    assert sc.duration >= honest.duration * (1 - 1e-6)

    def hopeless(self, s, sd, sdd, tau, qd):
        return 0.0, 0.0

    monkeypatch.setattr(S._DynamicsSpline, "ratios", hopeless)
    monkeypatch.setattr(S, "LIMIT_TOLERANCE", -1.0)   # nothing can pass: the loop must give up
    with pytest.raises(PlanningError, match="exact-dynamics check still exceeds"):
        plan_scurve(robot, path)


@pytest.mark.parametrize("name", ["planar2", "puma560", "heavy6"])
def test_s_stays_in_the_path_domain_and_the_path_can_be_sampled(robots, name):
    """User trial 3, F2: at t = duration s came out 1 + 2.2e-16 (the integral's difference), so path.evaluate of
    at_time's s raised PathError at the end of a short S-curve. s ∈ [0, 1] on every route (scalar and array), the
    end exactly 1, and the path evaluates on dense samples."""
    robot = robots[name]
    rng = np.random.default_rng(3)
    lo, hi = robot.limits.q_min, robot.limits.q_max
    paths = [JointLine(q0, q0 + d) for q0, d in
             ((rng.uniform(lo + 0.3 * (hi - lo), hi - 0.3 * (hi - lo)), rng.uniform(-0.05, 0.05, robot.dof))
              for _ in range(12))]
    if name == "planar2":  # the trial's segment (planar2-vertical's pose), here on the horizontal arm
        paths.append(JointLine([-1.30172153, -0.74415076], [-1.27761958, -0.7375778]))
    for path in paths:
        sc = plan_scurve(robot, path)
        assert sc.at_time(sc.duration)[0] == 1.0 and sc.at_time(0.0)[0] == 0.0
        t = np.linspace(0.0, sc.duration, 2001)
        s = sc.at_time(t)[0]
        assert s.min() >= 0.0 and s.max() <= 1.0 and s[-1] == 1.0
        assert all(0.0 <= sc.at_time(float(x))[0] <= 1.0 for x in t[-50:])
        path.evaluate(s)  # (raised PathError for s > 1)
