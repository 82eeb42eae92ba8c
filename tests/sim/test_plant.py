"""The elastic plant (3.1): backends agree, energy is conserved, RK4 matches DOP853."""

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

import pitom
from pitom.errors import SimulationError
from pitom.sim import ElasticPlant
from pitom.robot._kernels import model_arrays
from pitom.sim import _compiled
from pitom.sim.plant import PlantBackend

ROBOTS = ["planar2", "puma560", "heavy6"]


@pytest.mark.parametrize("name", ROBOTS)
def test_compiled_aba_matches_pinocchio(name):
    r = pitom.load_robot(name)
    parent, geom = model_arrays(r.model)
    W = np.zeros(_compiled.workspace_size(r.dof))
    data = r.model.createData()
    rng = np.random.default_rng(4)
    for _ in range(20):
        q, qd, tau = rng.normal(size=(3, r.dof)) * [[2], [2], [50]]
        ref = pin.aba(r.model, data, q, qd, tau)
        np.testing.assert_allclose(_compiled.aba(parent, geom, q, qd, tau, W), ref, rtol=1e-10, atol=1e-10 * np.abs(ref).max())


@pytest.mark.parametrize("name", ROBOTS)
def test_backends_agree(name):
    r = pitom.load_robot(name)
    a = ElasticPlant(r, backend="compiled")
    b = ElasticPlant(r, backend="pinocchio")
    rng = np.random.default_rng(5)
    for _ in range(10):
        x = rng.normal(size=4 * r.dof)
        u = rng.normal(size=r.dof)
        da, db = a.derivatives(x, u), b.derivatives(x, u)
        np.testing.assert_allclose(da, db, rtol=1e-10, atol=1e-10 * np.abs(db).max())
        np.testing.assert_allclose(a.step(x, u, 4e-4), b.step(x, u, 4e-4), rtol=1e-12, atol=1e-12)


def test_derivatives_are_equation_3_1():
    """Spell (3.1a)/(3.1b) out with the robot's own M_r, C, G and compare."""
    r = pitom.load_robot("puma560")
    p = ElasticPlant(r)
    d = r.drive
    rng = np.random.default_rng(6)
    x = rng.normal(size=24)
    u = rng.normal(size=6)
    q_r, qd_r, q_m, qd_m = np.split(x, 4)
    spring = d.stiffness * (q_r - q_m / d.gear_ratio)
    qdd_r = np.linalg.solve(r.link_mass_matrix(q_r), -r.coriolis(q_r, qd_r) - r.gravity(q_r) - spring)
    # f_m = f_v q̇_m + f_c+ (q̇_m > 0) / f_c− (q̇_m < 0), written out here (not Drive.motor_friction)
    f_m = np.array([d.viscous[i] * w + (d.coulomb_pos[i] if w > 0 else d.coulomb_neg[i] if w < 0 else 0.0)
                    for i, w in enumerate(qd_m)])
    qdd_m = (u - f_m + spring / d.gear_ratio) / d.motor_inertia
    for backend in ("compiled", "pinocchio"):
        got = ElasticPlant(r, backend=backend).derivatives(x, u)
        np.testing.assert_allclose(got, np.concatenate([qd_r, qdd_r, qd_m, qdd_m]), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", ["planar2", "puma560"])
def test_equilibria(name):
    r = pitom.load_robot(name)
    p = ElasticPlant(r)
    q = r.configuration("home")
    x, u = p.static_equilibrium(q)
    assert np.max(np.abs(p.derivatives(x, u))) < 1e-9
    # resting under a servo that holds q_m = r q: the links hang in the springs, zero net torque
    xs = p.rest_state_for_motor(r.drive.gear_ratio * q)
    g = r.gravity(xs[: r.dof])
    np.testing.assert_allclose(p.spring_torque(xs), -g, atol=1e-8)
    np.testing.assert_allclose(p.derivatives(xs, g / r.drive.gear_ratio)[r.dof : 2 * r.dof], 0, atol=1e-7)


def _frictionless(name):
    r = pitom.load_robot(name)
    return r, ElasticPlant(r, friction=False)


def _kinetic_and_spring(r, p, x):
    n = r.dof
    return p.energy(x) - r.potential_energy(x[:n])


@pytest.mark.parametrize("name", ["planar2-vertical", "puma560", "heavy6"])  # gravity collapses the arm
def test_energy_conserved_without_input_damping_friction(name):
    """No input, damping or friction: the arm, released from its static equilibrium with 0.3 rad/s
    on every link, collapses under gravity (link speeds reach 3–9 rad/s). Total energy drifts
    < 1e-6 relative to the largest kinetic + spring energy of the run, over 2 s at the 0.4 ms
    default period (measured: 1.6e-8 planar2, 2.9e-8 puma560, 9e-8 heavy6; see docs/simulation.md)."""
    r, p = _frictionless(name)
    x, _ = p.static_equilibrium(r.configuration("home"))
    x[r.dof : 2 * r.dof] = 0.3
    e0 = p.energy(x)
    zero = np.zeros(r.dof)
    drift = 0.0
    scale = 0.0
    for _ in range(5000):
        x = p.step(x, zero, 4e-4)
        drift = max(drift, abs(p.energy(x) - e0))
        scale = max(scale, _kinetic_and_spring(r, p, x))
    assert np.max(np.abs(x[r.dof : 2 * r.dof])) > 2.0  # a large motion really happened
    assert drift / scale < 1e-6


def test_substeps_shrink_the_drift_of_a_violent_start():
    """Springs pre-stretched 0.05 rad excite the 40–60 Hz wrist modes of puma560 hard; RK4's
    amplitude error ∝ (ωh)⁶ then dominates, and substeps cut it by ~2⁴ per halving of h
    (measured relative drift over 0.4 s: 1 substep ~1e-5, 2 → ~3e-7, 4 → ~1e-8)."""
    r = pitom.load_robot("puma560")
    drifts = []
    for sub in (1, 2, 4):
        p = ElasticPlant(r, friction=False, substeps=sub)
        q0 = r.configuration("home")
        x = p.state(q0 + 0.05, qd_r=np.full(r.dof, 0.2), q_m=r.drive.gear_ratio * q0)
        e0 = p.energy(x)
        d = 0.0
        for _ in range(1000):
            x = p.step(x, np.zeros(6), 4e-4)
            d = max(d, abs(p.energy(x) - e0))
        drifts.append(d / e0)
    assert drifts[0] / drifts[1] > 10 and drifts[1] / drifts[2] > 10
    assert drifts[2] < 1e-6


def test_rk4_agrees_with_dop853_on_a_driven_motion():
    """Driven 1 s motion of puma560 (viscous friction on, Coulomb off so the right side is smooth):
    RK4 at the 0.4 ms servo period against DOP853 at rtol 1e-12 — bounds: 1e-6 rad on link and
    (÷ r) motor positions, 1e-3 of the peak link speed on link velocities (measured: see
    docs/simulation.md; the largest velocity error is on the 50–60 Hz wrist modes, RK4's phase
    error ∝ (ωh)⁴ accumulated over 2500 steps)."""
    r = pitom.load_robot("puma560")
    p = ElasticPlant(r)
    d = r.drive
    # Coulomb friction is a discontinuity no fixed-step or adaptive method resolves; turn it off
    p._kernel_data = _compiled.plant_data(
        *model_arrays(r.model),
        np.ascontiguousarray(np.vstack([d.gear_ratio, d.stiffness, d.damping, d.motor_inertia, d.viscous, 0 * d.viscous, 0 * d.viscous])),
        _compiled.SIGN,  # viscous friction, no Coulomb (its rows are 0)
    )
    q0 = r.configuration("qn")
    x0, u0 = p.static_equilibrium(q0)
    amp = 0.3 * d.motor_torque_max

    def u_of(t):
        return u0 + amp * np.sin(2 * np.pi * 3.0 * t + np.arange(6))

    h = 4e-4
    hold = 5  # the input is zero-order held for 5 steps (2 ms, the trajectory period)
    N = 2500
    x = x0.copy()
    xs = [x]
    for k in range(N):
        x = p.step(x, u_of((k // hold) * hold * h), h)
        xs.append(x)
    xs = np.array(xs)[::hold]

    # integrate piecewise so that DOP853 never steps across a change of the held input
    y = x0.copy()
    ref = [y]
    for k in range(N // hold):
        u = u_of(k * hold * h)
        sol = solve_ivp(lambda t, z: p.derivatives(z, u), (k * hold * h, (k + 1) * hold * h), y,
                        method="DOP853", rtol=1e-12, atol=1e-12)
        y = sol.y[:, -1]
        ref.append(y)
    ref = np.array(ref)
    n = 6
    assert np.max(np.abs(xs[:, :n] - ref[:, :n])) < 1e-6
    assert np.max(np.abs(xs[:, 2 * n : 3 * n] - ref[:, 2 * n : 3 * n]) / d.gear_ratio) < 1e-6
    peak_speed = np.max(np.abs(ref[:, n : 2 * n]))
    assert np.max(np.abs(xs[:, n : 2 * n] - ref[:, n : 2 * n])) < 1e-3 * peak_speed
    assert np.max(np.abs(xs[:, :n] - x0[:n])) > 1e-2  # the motion is not trivial
    print("RK4 vs DOP853: link pos", np.max(np.abs(xs[:, :n] - ref[:, :n])), "motor pos/r",
          np.max(np.abs(xs[:, 2 * n : 3 * n] - ref[:, 2 * n : 3 * n]) / d.gear_ratio), "link vel",
          np.max(np.abs(xs[:, n : 2 * n] - ref[:, n : 2 * n])), "peak speed", peak_speed)


def test_bad_plant_options():
    r = pitom.load_robot("planar2")
    with pytest.raises(SimulationError):
        ElasticPlant(r, substeps=0)
    with pytest.raises(SimulationError, match="cuda"):
        ElasticPlant(r, backend="cuda")
    with pytest.raises(SimulationError, match="substeps"):
        ElasticPlant(r, substeps="a")
    p = ElasticPlant(r)
    for bad in (lambda: p.derivatives(np.zeros(7), np.zeros(2)), lambda: p.derivatives(np.zeros(8), np.zeros(1)),
                lambda: p.step(np.zeros(9), np.zeros(2), 1e-3), lambda: p.step(np.zeros(8), np.zeros(2), -1e-3),
                lambda: p.state(np.zeros(3)), lambda: p.energy(np.zeros((2, 8)))):
        with pytest.raises(SimulationError, match="shape|dt"):
            bad()


def test_urdf_robot_uses_pinocchio_backend_when_joints_are_not_rz(tmp_path):
    from pathlib import Path

    data = Path(__file__).resolve().parents[1] / "data"
    r = pitom.load_robot(data / "planar2_urdf.toml")
    p = ElasticPlant(r)
    assert p.options.backend is PlantBackend.COMPILED  # joints about z: the compiled kernel applies
    dh = ElasticPlant(pitom.load_robot("planar2-vertical"))  # the URDF twin has gravity in the plane
    x = np.random.default_rng(0).normal(size=8)
    np.testing.assert_allclose(p.derivatives(x, np.ones(2)), dh.derivatives(x, np.ones(2)), rtol=1e-10, atol=1e-8)
    # the same arm with the world turned by R_x(90°): joint axes z -> -y, gravity -y -> -z, inertia yy <-> zz;
    # not revolute-z, so the Pinocchio backend runs it, and the joint-space dynamics are unchanged
    urdf = (data / "planar2.urdf").read_text()
    urdf = urdf.replace('axis xyz="0 0 1"', 'axis xyz="0 -1 0"')
    urdf = urdf.replace('iyy="0.5" iyz="0" izz="1.0"', 'iyy="1.0" iyz="0" izz="0.5"')
    urdf = urdf.replace('iyy="0.75" iyz="0" izz="1.5"', 'iyy="1.5" iyz="0" izz="0.75"')
    assert urdf.count('axis xyz="0 -1 0"') == 2 and 'izz="0.75"' in urdf and 'izz="0.5"' in urdf
    (tmp_path / "planar2.urdf").write_text(urdf)
    toml = (data / "planar2_urdf.toml").read_text().replace("gravity = [0.0, -9.81, 0.0]", "gravity = [0.0, 0.0, -9.81]")
    assert "gravity = [0.0, 0.0, -9.81]" in toml
    (tmp_path / "planar2_y.toml").write_text(toml)
    py = ElasticPlant(pitom.load_robot(tmp_path / "planar2_y.toml"))
    assert py.options.backend is PlantBackend.PINOCCHIO
    np.testing.assert_allclose(py.derivatives(x, np.ones(2)), dh.derivatives(x, np.ones(2)), rtol=1e-10, atol=1e-8)
