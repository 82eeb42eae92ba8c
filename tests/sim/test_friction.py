"""Motor friction in the plant (pitom.control.friction, pitom.sim.plant): Karnopp's stick–slip law
holds a motor below the static friction and releases it above (exact thresholds, both signs, both
backends), never adds energy, makes a closed-loop run insensitive to a 1e-12 change of its start
state; the plain sign() law of (3.1) stays selectable and does none of the last two."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pitom
from pitom.control import CascadedPD, CascadedPDGains
from pitom.control.base import FunctionReference
from pitom.control.friction import FrictionModel, motor_friction, stick_band
from pitom.control.pd import Feedforward
from pitom.errors import SimulationError
from pitom.sim import ElasticPlant, Simulator
from pitom.studies.spc import SmoothTVP, joint_line_reference

H = 4e-4  # the servo period [s]
BACKENDS = ["compiled", "pinocchio"]


@pytest.fixture(scope="module")
def planar2():
    return pitom.load_robot("planar2")


def _limit(robot, sign):
    d = robot.drive
    return d.coulomb_pos if sign > 0 else d.coulomb_neg


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("sign", [1, -1], ids=["positive", "negative"])
def test_stuck_motor_holds_below_the_static_friction_and_breaks_away_above(planar2, backend, sign):
    """At the static equilibrium (net motor torque T = u + r⁻¹τ_s = 0) add T = f_c±·(1 ∓ 1e-9) on one
    motor: for 200 steps it does not move (q_m bit-identical, q̇_m exactly 0) and nothing else does.
    With T = f_c±·(1 + 1e-9) it breaks away in the direction of T in the first step."""
    p = ElasticPlant(planar2, backend=backend)
    n = planar2.dof
    x_eq, u_eq = p.static_equilibrium(planar2.configuration("home"))
    fc = _limit(planar2, sign)
    for j in range(n):
        u = u_eq.copy()
        u[j] += fc[j] * (1 - 1e-9)
        x = x_eq.copy()
        for _ in range(200):
            x = p.step(x, u, H)
        np.testing.assert_array_equal(x[2 * n : 3 * n], x_eq[2 * n : 3 * n])
        assert np.all(x[3 * n :] == 0.0)
        np.testing.assert_allclose(x[:n], x_eq[:n], rtol=0, atol=1e-12)
        u[j] = u_eq[j] + fc[j] * (1 + 1e-9)
        x = p.step(x_eq, u, H)
        assert np.sign(x[3 * n + j]) == sign
        others = [i for i in range(n) if i != j]
        assert np.all(x[3 * n + np.array(others)] == 0.0)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("sign", [1, -1], ids=["positive", "negative"])
def test_breakaway_follows_the_slip_dynamics(planar2, backend, sign):
    """Under T = 1.5 f_c± from rest the motor accelerates out of the stick band (its speed is kept
    across steps, not restarted from 0), and the run agrees with DOP853 (rtol 1e-11) on the
    continuous-time law, f_m = f_v q̇_m + f_c± while it slips: 1e-7 of the motor speed reached after
    25 steps and 1e-6 of the motor travel (DOP853's rtol on q_m ≈ 215 rad dominates; the Coulomb
    torque is constant while q̇_m keeps its sign, so the right side is smooth)."""
    p = ElasticPlant(planar2, backend=backend)
    n = planar2.dof
    x, u = p.static_equilibrium(planar2.configuration("home"))
    u = u + 1.5 * _limit(planar2, sign)
    xs = [x]
    for _ in range(25):
        xs.append(p.step(xs[-1], u, H))
    xs = np.array(xs)
    v = xs[1:, 3 * n :]
    assert np.all(np.sign(v) == sign)
    assert np.all(np.abs(v[-1]) > 5 * stick_band(planar2.drive, H))   # well out of the band
    sol = solve_ivp(lambda t, z: p.derivatives(z, u), (0.0, 25 * H), x, method="DOP853", rtol=1e-11,
                    atol=1e-13, t_eval=H * np.arange(26))
    ref = sol.y.T
    np.testing.assert_allclose(xs[:, 3 * n :], ref[:, 3 * n :], rtol=0, atol=1e-7 * np.abs(v[-1]).max())
    moved = np.abs(xs[-1, 2 * n : 3 * n] - x[2 * n : 3 * n]).max()                 # motor side, ≈ 0.02 rad
    np.testing.assert_allclose(xs[:, 2 * n : 3 * n], ref[:, 2 * n : 3 * n], rtol=0, atol=1e-6 * moved)


@pytest.mark.parametrize("name", ["planar2", "puma560"])
def test_friction_never_adds_energy(name):
    """Seeded random motor torques (held 2 ms, ±1.5 f_c about the gravity torque, so the motors
    stick and slip: 40–60 % of the motor-steps are stuck) for 1000 steps. Per step, the energy
    balance E(x_{k+1}) − E(x_k) − u·(q_m,k+1 − q_m,k) (the input's work) is what friction did plus
    RK4's error; the error is bounded by the frictionless plant's balance from the same state,
    ε_k. Karnopp: ≤ 10 ε_k + 1e-12 J on every step (measured ≤ 4e-14 J, ε ≤ 5e-10 J). The sign()
    law adds energy when a motor's speed crosses zero inside a step: measured up to 3.8e-5 J
    (planar2) / 1.7e-5 J (puma560) on a step, asserted > 1e-7 J."""
    r = pitom.load_robot(name)
    n = r.dof
    plants = {m: ElasticPlant(r, friction=m) for m in (FrictionModel.KARNOPP, FrictionModel.SIGN)}
    off = ElasticPlant(r, friction=False)
    fc = np.maximum(r.drive.coulomb_pos, -r.drive.coulomb_neg)
    excess = {}
    for model, p in plants.items():
        rng = np.random.default_rng(11)
        x, u_eq = p.static_equilibrium(r.configuration("home"))
        worst, stuck = -np.inf, 0
        for k in range(1000):
            if k % 5 == 0:
                u = u_eq + 1.5 * fc * rng.uniform(-1, 1, n)
            xn, y = p.step(x, u, H), off.step(x, u, H)
            d = p.energy(xn) - p.energy(x) - u @ (xn[2 * n : 3 * n] - x[2 * n : 3 * n])
            eps = abs(off.energy(y) - off.energy(x) - u @ (y[2 * n : 3 * n] - x[2 * n : 3 * n]))
            worst = max(worst, d - 10 * eps)
            stuck += np.count_nonzero(xn[3 * n :] == 0.0)
            x = xn
        excess[model] = worst
        if model is FrictionModel.KARNOPP:
            assert 0.2 < stuck / (1000 * n) < 0.8, stuck   # stick and slip both exercised
    assert excess[FrictionModel.KARNOPP] <= 1e-12
    assert excess[FrictionModel.SIGN] > 1e-7


def _hold_run(robot, law, x0_shift):
    q0 = np.array(robot.configuration("home"))
    prof = SmoothTVP(sd_max=2.0, sdd_max=8.0, t1=0.02, t2=0.02)
    fn = joint_line_reference(q0, np.full(robot.dof, 0.2), prof)
    plant = ElasticPlant(robot, friction=law)
    x0 = plant.static_equilibrium(q0)[0] + x0_shift
    ctrl = CascadedPD(robot, CascadedPDGains.by_bandwidth(robot, q0), feedforward=Feedforward.RIGID)
    return Simulator(plant, ctrl, FunctionReference(fn)).run(prof.duration + 0.6, x0), prof.duration


def test_a_closed_loop_run_is_insensitive_to_a_rounding_level_change(planar2):
    """A 0.2 rad move of both joints of planar2 under the cascaded PD (rigid feedforward) and 0.6 s
    of holding, started from x0 and from x0 + 1e-12·ξ: under Karnopp the link traces agree to 1e-9
    rad (measured 8e-13; about half the motor-steps after the stop are stuck), under the sign() law
    they part by 5e-6 rad after the stop (asserted > 1e-8: the chattering motors amplify it)."""
    shift = 1e-12 * np.random.default_rng(1).standard_normal(4 * planar2.dof)
    for law, bound in ((FrictionModel.KARNOPP, None), (FrictionModel.SIGN, 1e-8)):
        (a, t_f), (b, _) = _hold_run(planar2, law, 0.0), _hold_run(planar2, law, shift)
        assert a.completed and b.completed
        d = np.abs(a.log.q_r - b.log.q_r).max()
        if bound is None:
            assert d < 1e-9, d
            assert np.mean(a.log.qd_m[a.log.t > t_f] == 0.0) > 0.3
        else:
            assert d > bound, d


@pytest.mark.parametrize("model", list(FrictionModel))
def test_backends_agree_on_every_law(model):
    """Both plant backends implement each law alike: derivatives (the continuous-time law, with
    motors at exactly q̇_m = 0 stuck or breaking away by their net torque) and steps from states
    with motors at rest, inside the stick band and outside it (puma560, seeded)."""
    r = pitom.load_robot("puma560")
    n = r.dof
    a = ElasticPlant(r, backend="compiled", friction=model)
    b = ElasticPlant(r, backend="pinocchio", friction=model)
    band = stick_band(r.drive, H)
    rng = np.random.default_rng(7)
    x_eq, u_eq = a.static_equilibrium(r.configuration("home"))
    fc = np.maximum(r.drive.coulomb_pos, -r.drive.coulomb_neg)
    for k in range(12):
        x = x_eq + 1e-3 * rng.normal(size=4 * n)
        x[3 * n :] = rng.choice([0.0, 0.5, 3.0], size=n) * band * rng.choice([-1, 1], size=n)
        u = u_eq + 2 * fc * rng.uniform(-1, 1, n)
        da, db = a.derivatives(x, u), b.derivatives(x, u)
        np.testing.assert_allclose(da, db, rtol=1e-10, atol=1e-10 * np.abs(db).max())
        xa, xb = x, x
        for _ in range(5):
            xa, xb = a.step(xa, u, H), b.step(xb, u, H)
        np.testing.assert_allclose(xa, xb, rtol=1e-11, atol=1e-11)
        if model is FrictionModel.KARNOPP:  # stuck motors are held exactly by both
            np.testing.assert_array_equal(xa[3 * n :] == 0.0, xb[3 * n :] == 0.0)


def test_continuous_law_and_options(planar2):
    """The law of FrictionModel at its edges (drive of planar2): SIGN is 0 at rest; KARNOPP at rest is
    clip(T, f_c⁻, f_c⁺); outside the band both are f_v q̇_m + f_c±. The plant reports it with
    the net torque, and bad friction options are a SimulationError naming the choices."""
    d = planar2.drive
    net = np.array([0.3, -5.0])
    rest = np.zeros(2)
    np.testing.assert_array_equal(motor_friction(d, FrictionModel.SIGN, rest, net, 0.0), 0.0)
    np.testing.assert_array_equal(motor_friction(d, FrictionModel.KARNOPP, rest, net, 0.0), [0.3, d.coulomb_neg[1]])
    w = np.array([2.0, -2.0])
    for m in (FrictionModel.SIGN, FrictionModel.KARNOPP):
        np.testing.assert_allclose(motor_friction(d, m, w, net, 0.1), d.viscous * w + [d.coulomb_pos[0], d.coulomb_neg[1]])
    np.testing.assert_array_equal(motor_friction(d, FrictionModel.OFF, w, net, 0.1), 0.0)
    p = ElasticPlant(planar2)
    assert p.options.friction is FrictionModel.KARNOPP
    assert ElasticPlant(planar2, friction=False).options.friction is FrictionModel.OFF
    assert ElasticPlant(planar2, friction="sign").options.friction is FrictionModel.SIGN
    np.testing.assert_array_equal(p.motor_friction(rest, net), [0.3, d.coulomb_neg[1]])
    with pytest.raises(SimulationError, match="net torque"):
        p.motor_friction(rest)
    with pytest.raises(SimulationError, match="karnopp"):
        ElasticPlant(planar2, friction="stribeck")
    np.testing.assert_allclose(stick_band(d, H), H * d.coulomb_pos / d.motor_inertia)
