"""Issue 14, item 3d: the plant variant with one unmodeled lightly damped mode per joint
(pitom.sim.extramode) and the Chapter 6 verdict under it (docs/control.md, "Chapter 6: thesis
claim → pitom → verdict", row 3d)."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.control.base import FunctionReference
from pitom.control.linkstate import FrictionCompensation
from pitom.control.pd import Feedforward
from pitom.control.spc import GainMethod
from pitom.errors import SimulationError
from pitom.sim import ElasticPlant, ExtraMode, ExtraModePlant, SafetyLimits, Simulator, StopReason
from pitom.studies import spc as study


def _jacobian(plant, x, u, h=1e-7):
    m = x.size
    J = np.empty((m, m))
    for i in range(m):
        d = np.zeros(m)
        d[i] = h
        J[:, i] = (plant.derivatives(x + d, u) - plant.derivatives(x - d, u)) / (2 * h)
    return J


def test_extra_mode_plant_is_the_three_mass_chain(joint1):
    """One joint: the linearized plant (friction off, ζ_g = 0) has the natural frequencies of the
    chain motor r²J_m —K_1— J_g —K_2— link M (det(K − ω²M) = 0, solved independently), its static
    equilibrium has the motor position of (3.1) and is a rest state, its energy is conserved by the
    RK4 to the method's error, and the ring sits at ρ × the locked-motor frequency by construction."""
    rho = 5.0
    p = ExtraModePlant(joint1, ExtraMode(rho, 0.0), friction=False)
    x, u = p.static_equilibrium(np.zeros(1))
    assert x.shape == (6,) and p.state_size == 6
    np.testing.assert_allclose(p.derivatives(x, u), 0.0, atol=1e-9)
    x_nominal = ElasticPlant(joint1, friction=False).static_equilibrium(np.zeros(1))[0]
    np.testing.assert_allclose(x[:4], x_nominal, atol=1e-12)

    r, jm, k = joint1.drive.gear_ratio[0], joint1.drive.motor_inertia[0], joint1.drive.stiffness[0]
    m_link = joint1.link_mass_matrix(np.zeros(1))[0, 0]
    jg = p.j_g[0]
    np.testing.assert_allclose(jg, 4 * m_link / rho**2, rtol=1e-12)
    np.testing.assert_allclose(p.omega_g[0], rho * np.sqrt(k / m_link), rtol=1e-12)
    k1, k2 = p.k1[0], p.k2[0]
    np.testing.assert_allclose(1 / k1 + 1 / k2, 1 / k, rtol=1e-12)
    mass = np.diag([r * r * jm, jg, m_link])  # link-side coordinates r⁻¹q_m, q_g, q_r
    stiff = np.array([[k1, -k1, 0.0], [-k1, k1 + k2, -k2], [0.0, -k2, k2]])
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(mass, stiff)).real)
    expected = np.sqrt(w2[1:])  # the rigid-body mode is 0
    ev = np.linalg.eigvals(_jacobian(p, x, u))
    got = np.sort(ev.imag[ev.imag > 1.0])
    np.testing.assert_allclose(got, expected, rtol=1e-6)

    rng = np.random.default_rng(3)
    x1 = x + np.concatenate([1e-4 * rng.standard_normal(2), r * 1e-4 * rng.standard_normal(2), 1e-4 * rng.standard_normal(2)])
    x1[[1, 3, 5]] = 0.0
    fine = ExtraModePlant(joint1, ExtraMode(rho, 0.0), friction=False, substeps=4)
    e0 = fine.energy(x1) - fine.energy(x)
    y = x1.copy()
    for _ in range(250):  # 0.1 s at 2.5 kHz, 4 RK4 substeps each (h = 0.1 ms, ω_g h = 0.07)
        y = fine.step(y, u, 4e-4)
    assert abs(fine.energy(y) - fine.energy(x) - e0) < 1e-6 * abs(e0)  # RK4's O((ωh)^5) per step

    with pytest.raises(SimulationError, match="ratio"):
        ExtraMode(0.5)
    with pytest.raises(SimulationError, match="damping"):
        ExtraMode(5.0, 1.5)


def test_extra_mode_runs_in_the_simulator_with_karnopp_friction(heavy6):
    """The 6·dof state goes through the Simulator (sensor, log, safety) unchanged: at the static
    equilibrium under the gravity torque the arm stays put (motors stuck)."""
    q0 = study.start_pose(heavy6)
    p = ExtraModePlant(heavy6, at=q0)
    x0, u0 = p.static_equilibrium(q0)
    z = np.zeros(heavy6.dof)

    class Hold:
        period = 4e-4

        def reset(self, t0, m):
            pass

        def command(self, t, m, ref):
            return u0.copy()

    res = Simulator(p, Hold(), FunctionReference(lambda t: (q0, z, z, z, z))).run(0.04, x0)
    assert res.reason is StopReason.COMPLETED and res.log.x.shape[1] == 36
    np.testing.assert_allclose(res.log.q_r, np.broadcast_to(q0, res.log.q_r.shape), atol=1e-9)
    with pytest.raises(SimulationError, match="shape"):
        Simulator(p, Hold(), FunctionReference(lambda t: (q0, z, z, z, z))).run(0.01, x0[:24])


def test_chapter_6_condition_extra_mode(heavy6):
    """Issue 14 item 3d, the verdict: an unmodeled mode destabilizes the f-SPC Controllers 1 and 2
    through their large gains on the spring torque, while the motor-side PD (C4, C5) is unaffected.

    Sampled loop (2.5 kHz, 10 % model error, truth states, friction off) linearized at the line's
    start with the extra mode at ρ = 6 × each joint's locked-motor frequency, ζ_g = 0.1 (57–150 Hz on
    joints 1–3): slowest pole C1 +7.5 1/s (10 Hz), C2 +3.3 (9 Hz), C3 −2.8, C5 −1.7; at ρ = 10 every
    controller is stable (C1 −3.0). On the line with ρ = 5, ζ_g = 0.02 (`pitom study spc
    --extra-mode 5`), C1 and C2 trip the 10 mrad stop within 0.15 s of the start (measured 0.138 s,
    0.070 s) — the thesis' "unstable immediately after the control action was initiated" — where
    on the nominal plant they run to 0.62 s (C2) or complete (C1). With the same mode C2 is stable at
    the low-inertia 'home' pose and unstable outstretched (thesis: C2 stable at low inertia)."""
    q0 = study.start_pose(heavy6)
    model = study.perturbed_model(heavy6, inertia=1.1, stiffness=0.9)
    none = FrictionCompensation.NONE

    def slowest(ctrl, rho, zeta):
        plant = ExtraModePlant(heavy6, ExtraMode(rho, zeta), at=q0, friction=False)
        return study.sampled_loop_poles(heavy6, ctrl, q0, plant=plant).real.max()

    def fspc(method):
        return study.fspc(heavy6, model, q0, method, 7.0, 0.7, 2.5, friction=none)

    assert slowest(fspc(GainMethod.REDUCED_M0), 6.0, 0.1) > 3.0          # +7.5
    assert slowest(fspc(GainMethod.REDUCED_MEPS), 6.0, 0.1) > 1.0        # +3.3
    assert slowest(fspc(GainMethod.FULL), 6.0, 0.1) < -1.0               # −2.8
    assert slowest(study.pd(heavy6, model, q0, Feedforward.ELASTIC), 6.0, 0.1) < -0.5  # −1.7
    assert slowest(fspc(GainMethod.REDUCED_M0), 10.0, 0.1) < -1.0        # −3.0
    # the same hardware mode (J_g sized at the line's start, ρ = 6, ζ_g = 0.1) at other poses: at
    # 'home' (low inertia, M_r,11 514 vs 1604 kg·m²) C2 is stable (−4.5 1/s), outstretched it is not
    # (+25.9; C1 +28.9) — the thesis' "C2 stable at low inertia" on the robot
    plant = ExtraModePlant(heavy6, ExtraMode(6.0, 0.1), at=q0, friction=False)
    for pose, stable in (("home", True), ("outstretched", False)):
        q = np.array(heavy6.configuration(pose))
        c2 = study.fspc(heavy6, model, q, GainMethod.REDUCED_MEPS, 7.0, 0.7, 2.5, friction=none)
        worst = study.sampled_loop_poles(heavy6, c2, q, plant=plant).real.max()
        assert (worst < -1.0) if stable else (worst > 5.0), pose

    # "even when the gain is very small (< 1 Hz)": with gravity off (so ∂G/∂q, the nominal plant's
    # low-gain cause, is out) the 0.8 Hz C1 is stable on the nominal plant (−0.17 1/s, exact model;
    # test_chapter_6_controller_1_unstable_at_low_gain_through_gravity) but diverges with the mode:
    # a real pole at +66.5 1/s (10 % model error; exact model +125; C2, C3 alike), ρ = 8 +6.4, ρ = 10
    # stable — the gain-independent term −(I + J M_r⁻¹)μ of (6.39) acts on the extra mode's deflection
    import pinocchio as pin

    flat = heavy6.copy()
    flat.model.gravity = pin.Motion.Zero()
    fmodel = study.perturbed_model(flat, inertia=1.1, stiffness=0.9)
    c1 = study.fspc(flat, fmodel, q0, GainMethod.REDUCED_M0, 0.8, 0.7, 2.5, friction=none)
    bent = ExtraModePlant(flat, ExtraMode(6.0, 0.1), at=q0, friction=False)
    assert study.sampled_loop_poles(flat, c1, q0, plant=bent).real.max() > 20.0  # +66.5

    fn, prof = study.fastest_line_reference(heavy6, q0, [0.1, 0.1, -0.1])
    plant = ExtraModePlant(heavy6, ExtraMode(5.0, 0.02), at=q0)
    x0 = plant.static_equilibrium(q0)[0]
    for method in (GainMethod.REDUCED_M0, GainMethod.REDUCED_MEPS):
        res = Simulator(plant, study.fspc(heavy6, model, q0, method, 7.0, 0.7, 2.5), FunctionReference(fn),
                        safety=SafetyLimits(following_error=0.01)).run(0.3, x0)
        assert res.reason is StopReason.FOLLOWING_ERROR and res.t_end < 0.2, method


@pytest.mark.slow
def test_study_rows_under_the_extra_mode_condition():
    """`pitom study spc --extra-mode 6 --extra-mode-damping 0.1 --no-observer`: the rows carry the
    condition, their loop-pole columns are the extra-mode plant's (C1 +7.5, C2 +3.3, C3 −2.8 1/s;
    measured), C1 and C2 stop on the following error, C3, C4 and C5 complete."""
    import argparse

    parser = argparse.ArgumentParser()
    study.configure(parser)
    rows = study.run(parser.parse_args(["--extra-mode", "6", "--extra-mode-damping", "0.1", "--no-observer",
                                        "--settle", "0.2"]))
    assert all("extra mode at 6x" in r["condition"] for r in rows)
    c1, c2, c3, c4, c5 = rows[:5]
    assert c1["loop_max_re_1_s"] > 3.0 and c2["loop_max_re_1_s"] > 1.0 and c3["loop_max_re_1_s"] < -1.0
    assert c1["stopped"] == c2["stopped"] == StopReason.FOLLOWING_ERROR.value
    assert c3["stopped"] == c4["stopped"] == c5["stopped"] == StopReason.COMPLETED.value


def test_sampled_loop_map_refuses_a_plant_with_friction(heavy6):
    """plant= of the sampled-loop linearization must be frictionless: a Karnopp plant sticks at the
    rest, so its central differences would measure the stick band, not the loop — a typed error."""
    q0 = study.start_pose(heavy6)
    ctrl = study.pd(heavy6, heavy6, q0, Feedforward.ELASTIC)
    with pytest.raises(SimulationError, match="without friction"):
        study.sampled_loop_poles(heavy6, ctrl, q0, plant=ExtraModePlant(heavy6, at=q0))
    poles = study.sampled_loop_poles(heavy6, ctrl, q0, plant=ExtraModePlant(heavy6, at=q0, friction=False))
    assert poles.shape == (36,)
