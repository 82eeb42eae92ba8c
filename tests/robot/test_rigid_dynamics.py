"""Rigid dynamics (5.1) and kinematics of the bundled robots against independent implementations."""

import json
from pathlib import Path

import numpy as np
import pytest

import pitom
from pitom.errors import RobotModelError

REF = Path(__file__).resolve().parents[1] / "reference" / "puma560_rtb.json"


def planar2_closed_form(q, qd, qdd, g=9.81):
    """Textbook 2-link planar arm in a vertical plane (gravity −y), link-side, no motors:
    m1, m2, l1, lc1, lc2, I1, I2 from Table 5.1 and ROBOTS.md (independent of pitom's DH code)."""
    m1, m2, l1, lc1, lc2, i1, i2 = 10.0, 21.0, 0.72, 0.36, 0.6, 1.0, 1.5
    c2 = np.cos(q[1])
    s2 = np.sin(q[1])
    m11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + i1 + i2
    m12 = m2 * (lc2**2 + l1 * lc2 * c2) + i2
    m22 = m2 * lc2**2 + i2
    M = np.array([[m11, m12], [m12, m22]])
    h = m2 * l1 * lc2 * s2
    C = np.array([-h * (2 * qd[0] * qd[1] + qd[1] ** 2), h * qd[0] ** 2])
    G = np.array(
        [(m1 * lc1 + m2 * l1) * g * np.cos(q[0]) + m2 * lc2 * g * np.cos(q[0] + q[1]), m2 * lc2 * g * np.cos(q[0] + q[1])]
    )
    return M, C, G, M @ qdd + C + G


@pytest.fixture(scope="module")
def planar2():
    return pitom.load_robot("planar2-vertical")  # the closed form has gravity along -y in the plane


@pytest.fixture(scope="module")
def puma():
    return pitom.load_robot("puma560")


def test_planar2_matches_closed_form(planar2):
    rng = np.random.default_rng(2)
    for _ in range(25):
        q, qd, qdd = rng.uniform(-3, 3, (3, 2))
        M, C, G, tau = planar2_closed_form(q, qd, qdd)
        np.testing.assert_allclose(planar2.link_mass_matrix(q), M, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(planar2.coriolis(q, qd), C, rtol=1e-11, atol=1e-10)
        np.testing.assert_allclose(planar2.gravity(q), G, rtol=1e-12, atol=1e-10)
        np.testing.assert_allclose(planar2.link_torque(q, qd, qdd), tau, rtol=1e-11, atol=1e-10)


def test_planar2_tcp_at_tip(planar2):
    q = np.array([0.3, -0.8])
    p = planar2.fk(q)[:3, 3]
    expect = [0.72 * np.cos(0.3) + 1.2 * np.cos(-0.5), 0.72 * np.sin(0.3) + 1.2 * np.sin(-0.5), 0.0]
    np.testing.assert_allclose(p, expect, atol=1e-14)


def test_inverse_dynamics_adds_reflected_inertia_and_friction(planar2):
    """(5.1): τ = M_r q̈ + C + G + r²J_m q̈ + r f_m(r q̇), f_m = f_v q̇_m + f_c sign(q̇_m)."""
    d = planar2.drive
    q, qd, qdd = np.array([0.2, 0.4]), np.array([0.5, -0.7]), np.array([1.0, 2.0])
    M, C, G, tau_r = planar2_closed_form(q, qd, qdd)
    qd_m = d.gear_ratio * qd
    f_m = d.viscous * qd_m + np.where(qd_m > 0, d.coulomb_pos, d.coulomb_neg)
    expect = tau_r + d.gear_ratio**2 * d.motor_inertia * qdd + d.gear_ratio * f_m
    np.testing.assert_allclose(planar2.inverse_dynamics(q, qd, qdd), expect, rtol=1e-12)
    np.testing.assert_allclose(planar2.mass_matrix(q), M + np.diag(d.gear_ratio**2 * d.motor_inertia), rtol=1e-12)


def test_time_first_arrays(puma):
    rng = np.random.default_rng(3)
    q, qd, qdd = rng.normal(size=(3, 7, 6))
    tau = puma.inverse_dynamics(q, qd, qdd)
    assert tau.shape == (7, 6)
    for i in range(7):
        np.testing.assert_allclose(tau[i], puma.inverse_dynamics(q[i], qd[i], qdd[i]), rtol=1e-14)
    assert puma.fk(q).shape == (7, 4, 4)
    assert puma.jacobian(q).shape == (7, 6, 6)
    assert puma.link_mass_matrix(q).shape == (7, 6, 6)


def test_bad_input_raises_typed_errors(puma):
    with pytest.raises(RobotModelError, match="shape"):
        puma.gravity(np.zeros(5))
    with pytest.raises(RobotModelError, match="non-finite"):
        puma.inverse_dynamics(np.full(6, np.nan), np.zeros(6), np.zeros(6))
    with pytest.raises(RobotModelError, match="no configuration"):
        puma.configuration("nope")


# --------------------------------------------------------------------------- PUMA 560 vs the toolbox
@pytest.fixture(scope="module")
def rtb():
    return json.loads(REF.read_text())


def test_puma560_parameters_match_reference(puma, rtb):
    joints = rtb["parameters"]["joints"]
    np.testing.assert_allclose(puma.drive.gear_ratio, [abs(j["G"]) for j in joints], rtol=1e-12)
    np.testing.assert_allclose(puma.drive.motor_inertia, [j["Jm"] for j in joints], rtol=1e-12)
    np.testing.assert_allclose(puma.drive.viscous, [j["B"] for j in joints], rtol=1e-12)
    np.testing.assert_allclose(puma.drive.coulomb_pos, [j["Tc"][0] for j in joints], rtol=1e-12)
    np.testing.assert_allclose(puma.drive.coulomb_neg, [j["Tc"][1] for j in joints], rtol=1e-12)
    np.testing.assert_allclose(puma.limits.q_min, [j["qlim"][0] for j in joints], rtol=1e-12)
    np.testing.assert_allclose(puma.limits.q_max, [j["qlim"][1] for j in joints], rtol=1e-12)


def test_puma560_dynamics_match_robotics_toolbox(puma, rtb):
    for smp in rtb["samples"]:
        q, qd, qdd = (np.array(smp[k]) for k in ("q", "qd", "qdd"))
        np.testing.assert_allclose(puma.link_mass_matrix(q), np.array(smp["M_link"]), rtol=1e-9, atol=1e-11)
        np.testing.assert_allclose(puma.gravity(q), smp["G"], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(puma.coriolis(q, qd), smp["Cqd"], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(puma.link_torque(q, qd, qdd), smp["tau_link"], rtol=1e-9, atol=1e-9)
        # the toolbox's full model adds J_m G² q̈ and its friction: the same as (5.1) with r = |G|
        np.testing.assert_allclose(puma.inverse_dynamics(q, qd, qdd), smp["tau_full"], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(puma.mass_matrix(q), np.array(smp["M_full"]), rtol=1e-9, atol=1e-11)


def test_puma560_kinematics_match_robotics_toolbox(puma, rtb):
    for smp in rtb["samples"]:
        q = np.array(smp["q"])
        np.testing.assert_allclose(puma.fk(q), np.array(smp["fkine"]), atol=1e-12)
        np.testing.assert_allclose(puma.jacobian(q), np.array(smp["jacob0"]), atol=1e-12)


# --------------------------------------------------------------------------- identities
@pytest.mark.parametrize("name", ["planar2", "puma560", "heavy6"])
def test_identities_and_finite_differences(name):
    robot = pitom.load_robot(name)
    rng = np.random.default_rng(11)
    n = robot.dof
    h = 1e-6
    for _ in range(5):
        q, qd, qdd = rng.uniform(-1.5, 1.5, (3, n))
        # M q̈ + C(q, q̇)q̇ + G = rnea (links only)
        lhs = robot.link_mass_matrix(q) @ qdd + robot.coriolis(q, qd) + robot.gravity(q)
        np.testing.assert_allclose(lhs, robot.link_torque(q, qd, qdd), rtol=1e-10, atol=1e-9)
        # forward dynamics inverts inverse dynamics
        tau = robot.link_torque(q, qd, qdd)
        np.testing.assert_allclose(robot.link_forward_dynamics(q, qd, tau), qdd, rtol=1e-8, atol=1e-8)
        # G = ∂U/∂q
        dU = np.array([(robot.potential_energy(q + h * e) - robot.potential_energy(q - h * e)) / (2 * h) for e in np.eye(n)])
        np.testing.assert_allclose(dU, robot.gravity(q), rtol=1e-6, atol=1e-6)
        # Jacobian vs central differences of fk: v from the position, ω from dR Rᵀ
        T = robot.fk(q)
        J = robot.jacobian(q)
        Jfd = np.zeros((6, n))
        for j in range(n):
            e = np.zeros(n)
            e[j] = h
            Tp, Tm = robot.fk(q + e), robot.fk(q - e)
            Jfd[:3, j] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
            W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T[:3, :3].T
            Jfd[3:, j] = [W[2, 1], W[0, 2], W[1, 0]]
        np.testing.assert_allclose(J, Jfd, atol=1e-7 * max(1.0, np.abs(J).max()))
        # J̇ = dJ/dt along q̇
        Jd_fd = (robot.jacobian(q + h * qd) - robot.jacobian(q - h * qd)) / (2 * h)
        np.testing.assert_allclose(robot.jacobian_dot(q, qd), Jd_fd, atol=1e-6 * max(1.0, np.abs(Jd_fd).max()))


def test_copy_is_independent(puma):
    c = puma.copy()
    q = np.full(6, 0.3)
    np.testing.assert_array_equal(c.fk(q), puma.fk(q))
    assert c._data is not puma._data


@pytest.mark.parametrize("name", ["planar2", "puma560", "heavy6"])
def test_robot_ik_round_trip_near_the_start(name):
    """Robot.ik delegates to pitom.robot.ik and returns the branch nearest q_near."""
    robot = pitom.load_robot(name)
    rng = np.random.default_rng(8)
    home = robot.configuration("home")
    for _ in range(5):
        q = home + rng.uniform(-0.2, 0.2, robot.dof)
        sol = robot.ik(robot.fk(q), q + 0.01)
        np.testing.assert_allclose(robot.fk(sol), robot.fk(q), atol=1e-9)
        np.testing.assert_allclose(sol, q, atol=1e-6)
