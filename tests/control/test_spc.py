"""f-SPC (Chapter 6): gains (6.57)/(6.66)/(6.72), the stability condition (6.64), and the poles of
the plant + controller linearized numerically against the designed roots of (6.71)."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.control.base import FunctionReference
from pitom.control.spc import FSPC, CompositeGains, CompositeSPC, GainMethod, SPCGains, reduced_model_kd_closed_form
from pitom.errors import ControlDesignError
from pitom.sim import ElasticPlant, SafetyLimits, Simulator, StopReason

from control_support import closed_loop_matrix, match_roots, without_gravity


@pytest.mark.parametrize("a", [2.2, 2.5, 4.0])
@pytest.mark.parametrize("bw", [4.0, 7.0, 8.0])
def test_full_model_gains_place_6_71(a, bw):
    g = SPCGains.design(bw, 0.7, a, GainMethod.FULL)
    target = SPCGains.target_polynomial(2 * np.pi * bw, 0.7, a)
    np.testing.assert_allclose(g.characteristic, target, rtol=1e-12)  # (6.63) == (6.71) via (6.72)
    assert min(g.kp, g.kd, g.lp, g.ld) > 0


@pytest.mark.parametrize("a", [2.1, 2.5, 3.0, 5.0])
@pytest.mark.parametrize("zeta", [0.5, 0.7, 1.0])
def test_reduced_model_gains_solve_6_65(a, zeta):
    w = 2 * np.pi * 7.0
    g = SPCGains.design(7.0, zeta, a, GainMethod.REDUCED_MEPS)
    c = g.ld / g.lp  # = 2ζ/(aω_s)
    assert c == pytest.approx(2 * zeta / (a * w), rel=1e-12)
    # (6.65a) must equal (6.57a)
    assert g.kd + c * (g.kd**2 - g.kp) == pytest.approx(2 * zeta * w, rel=1e-10)
    assert g.kp + c * g.kd * g.kp == pytest.approx(w * w, rel=1e-10)
    assert g.kp == pytest.approx(a * w**3 / (a * w + 2 * zeta * g.kd), rel=1e-12)  # (6.66a)
    assert g.kd > 0 and g.kp > 0  # (6.67)-(6.70)
    # the printed closed form (6.66b) gives the same k_d
    assert reduced_model_kd_closed_form(w, zeta, a) == pytest.approx(g.kd, rel=1e-9)


def test_gain_ordering_of_table_6_1():
    """Section 6.5: for the same bandwidth K_p, K_d are largest for Controller 1, smallest for 3."""
    g1, g2, g3 = (SPCGains.design(7.0, 0.7, 2.5, m) for m in GainMethod)
    assert g1.kp > g2.kp > g3.kp
    assert g1.kd > g2.kd > g3.kd


def test_6_64_routh_condition():
    """Controller 1's full loop (6.63) is Hurwitz iff a > 2; the design says so and refuses."""
    for a in (2.01, 2.5, 3.0, 6.0):
        assert SPCGains.design(8.0, 0.7, a, GainMethod.REDUCED_M0).stable
    for a in (1.2, 1.8, 1.99):
        g = SPCGains.design(8.0, 0.7, a, GainMethod.REDUCED_M0, check=False)
        assert not g.stable
        with pytest.raises(ControlDesignError, match=r"6\.64"):
            SPCGains.design(8.0, 0.7, a, GainMethod.REDUCED_M0)
    # Routh's s^1 entry 2ζa²ω³(a−2)/(a−1) changes sign at a = 2: the largest real part crosses 0
    g = SPCGains.design(8.0, 0.7, 2.0, GainMethod.REDUCED_M0, check=False)
    assert abs(g.closed_loop_roots.real.max()) < 1e-6 * abs(g.closed_loop_roots).max()


def test_bad_design_inputs_raise():
    for kw in ({"bandwidth": 0.0}, {"bandwidth": 7.0, "zeta": 0.0}, {"bandwidth": 7.0, "a": -1.0}):
        with pytest.raises(ControlDesignError):
            SPCGains.design(**kw)
    with pytest.raises(ControlDesignError):
        SPCGains.from_polynomial([1.0, 1.0, -2.0, 1.0, 1.0])


def _fspc_eigs(robot, q0, gains):
    ctrl = FSPC(robot, gains, friction=False)
    A, resid = closed_loop_matrix(robot, ctrl, q0)
    assert resid < 1e-6  # the rest state is an equilibrium of the closed loop
    return np.linalg.eigvals(A)


@pytest.mark.parametrize("a", [2.5, 3.0])
def test_poles_one_joint(joint1, a):
    g = SPCGains.design(8.0, 0.7, a, GainMethod.FULL)
    eigs = _fspc_eigs(joint1, [0.0], g)
    assert match_roots(eigs, g.closed_loop_roots, 1) < 1e-5


@pytest.mark.parametrize("name, config", [("planar2", "home"), ("heavy6", "outstretched"), ("puma560", "qn")])
def test_poles_coupled(name, config, planar2, heavy6, puma560):
    robot = without_gravity({"planar2": planar2, "heavy6": heavy6, "puma560": puma560}[name])
    g = SPCGains.design(7.0, 0.7, 2.5, GainMethod.FULL)
    eigs = _fspc_eigs(robot, robot.configuration(config), g)
    # (6.61) with scalar gains factors through M_r: every root of (6.71) n times
    assert match_roots(eigs, g.closed_loop_roots, robot.dof) < 1e-5


def test_poles_6_64_in_eigenvalues(heavy6):
    robot = without_gravity(heavy6)
    q0 = robot.configuration("outstretched")
    g_ok = SPCGains.design(7.0, 0.7, 2.5, GainMethod.REDUCED_M0)
    g_bad = SPCGains.design(7.0, 0.7, 1.8, GainMethod.REDUCED_M0, check=False)
    e_ok, e_bad = _fspc_eigs(robot, q0, g_ok), _fspc_eigs(robot, q0, g_bad)
    assert e_ok.real.max() < 0 and e_bad.real.max() > 0
    assert match_roots(e_ok, g_ok.closed_loop_roots, 6) < 1e-5
    assert match_roots(e_bad, g_bad.closed_loop_roots, 6) < 1e-5


@pytest.mark.parametrize("a, stable", [(2.5, True), (1.8, False)])
def test_6_64_in_simulation(joint1, a, stable):
    """Controller 1 holding the HS165 joint 1 from a 10 µrad link offset (2.5 kHz servo, RK4 plant):
    at a = 2.5 the offset decays; at a = 1.8 it grows until the safety stop's following-error bound
    (1 mrad) ends the run — reported, not a crash. (Larger offsets drive the motor into saturation,
    which bounds the growth to a limit cycle: see docs/control.md.)"""
    q0 = np.array([0.0])
    g = SPCGains.design(7.0, 0.7, a, GainMethod.REDUCED_M0, check=False)
    plant = ElasticPlant(joint1, friction=False)  # Coulomb stiction would leave an offset (no integral)
    x0 = plant.static_equilibrium(q0)[0]
    x0[0] += 1e-5
    z = np.zeros(1)
    ref = FunctionReference(lambda t: (q0, z, z, z, z))
    sim = Simulator(plant, FSPC(joint1, g, friction=False), ref, safety=SafetyLimits(following_error=1e-3))
    res = sim.run(3.0, x0)
    err = np.abs(res.log.q_r[:, 0] - q0[0])
    if stable:
        assert res.reason is StopReason.COMPLETED
        assert err[-1] < 1e-9
    else:
        assert res.reason is StopReason.FOLLOWING_ERROR
        assert res.joint == 1 and "following error" in res.message
        assert err.max() > 50 * 1e-5 and res.t_end < 3.0


def test_6_64_from_a_large_offset_is_a_saturation_limit_cycle(joint1):
    """From a 2 mrad link offset Controller 1 at a = 1.8 drives the motor into saturation, which bounds
    the growth: a steady limit cycle (measured 4.07 mrad peak-to-peak over 0.5–1.0 s and 2.5–3.0 s,
    the drive saturated ≈ 40 % of the time) instead of the following-error stop of the small offset."""
    q0, z = np.zeros(1), np.zeros(1)
    g = SPCGains.design(7.0, 0.7, 1.8, GainMethod.REDUCED_M0, check=False)
    plant = ElasticPlant(joint1, friction=False)
    x0 = plant.static_equilibrium(q0)[0]
    x0[0] += 2e-3
    sim = Simulator(plant, FSPC(joint1, g, friction=False), FunctionReference(lambda t: (q0, z, z, z, z)),
                    safety=SafetyLimits(following_error=1.0, saturation_time=100.0))
    res = sim.run(3.0, x0)
    assert res.reason is StopReason.COMPLETED
    t, e = res.log.t, res.log.q_r[:, 0]

    def p2p_sat(lo, hi):
        m = (t >= lo) & (t < hi)
        return e[m].max() - e[m].min(), res.log.saturated[m].mean()

    (a0, s0), (a1, s1) = p2p_sat(0.5, 1.0), p2p_sat(2.5, 3.0)
    assert a0 > 3e-3 and abs(a1 - a0) < 0.05 * a0  # bounded, not growing, not decaying
    assert s0 > 0.25 and s1 > 0.25


def test_fspc_keeps_a_static_offset_under_stiction(planar2_vertical):
    """The f-SPC has no integral action: planar2 held at 'home' from a 10 mrad link offset (a = 2.5,
    7 Hz) with Coulomb friction in the plant ends 2 s later with mrad offsets (measured 3.7 / −3.9
    mrad); the same run without friction returns to the pose (control)."""
    planar2 = planar2_vertical  # gravity is part of the point (the measured figures are on the vertical arm)
    qh = np.array(planar2.configuration("home"))
    z = np.zeros(2)
    ref = FunctionReference(lambda t: (qh, z, z, z, z))
    out = {}
    for friction in (True, False):
        plant = ElasticPlant(planar2, friction=friction)
        x0 = plant.static_equilibrium(qh)[0]
        x0[:2] += 1e-2
        res = Simulator(plant, FSPC(planar2, SPCGains.design(7.0, 0.7, 2.5), friction=friction), ref).run(2.0, x0)
        assert res.reason is StopReason.COMPLETED
        out[friction] = np.abs(qh - res.log.q_r[-1])
    assert np.all(out[True] > 1e-3)
    assert np.all(out[False] < 1e-5)


def test_composite_gains_boundary_layer(joint1):
    """(6.11) of one joint with the designed L_p, L_d has ω_f = aω_s and damping ζ."""
    g = CompositeGains.design(joint1, [0.0], 8.0, 0.7, 2.5)
    J, k, jr = 407.0, 3e6, 1600.0
    wf2 = k * ((1 + g.lp[0]) / J + 1 / jr)
    assert np.sqrt(wf2) == pytest.approx(2.5 * 2 * np.pi * 8.0, rel=1e-12)
    assert k * g.ld[0] / J == pytest.approx(2 * 0.7 * np.sqrt(wf2), rel=1e-12)


@pytest.mark.parametrize("bw", [4.0, 8.0])
def test_composite_control_misplaces_its_poles(joint1, bw):
    """The conventional composite control designs (6.14) with ζ = 0.7 on the reduced model, but the
    full loop (measured: linearized plant + controller) has a pair with ζ ≈ 0.13 — the resonance
    of Figure 6.2(b) — while the f-SPC with full-model gains hits its design exactly."""
    g = CompositeGains.design(joint1, [0.0], bw, 0.7, 2.5)
    A, _ = closed_loop_matrix(joint1, CompositeSPC(joint1, g, friction=False), [0.0])
    eigs = np.linalg.eigvals(A)
    zeta = -eigs.real / np.abs(eigs)
    assert eigs.real.max() < 0
    assert zeta.min() < 0.2  # designed: 0.7 (slow) and 0.7 (fast)
    f = SPCGains.design(bw, 0.7, 2.5, GainMethod.FULL)
    A, _ = closed_loop_matrix(joint1, FSPC(joint1, f, friction=False), [0.0])
    e = np.linalg.eigvals(A)
    assert (-e.real / np.abs(e)).min() == pytest.approx(-f.closed_loop_roots.real.max() / abs(f.closed_loop_roots[np.argmax(f.closed_loop_roots.real)]), rel=1e-5)
