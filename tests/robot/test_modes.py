"""Locked-motor modes (4.8) and the motor-torque → motor-velocity frequency response."""

import numpy as np
import pytest

import pitom
from pitom.robot import frequency_response, locked_motor_modes
from pitom.robot.modes import linear_model

ONE_DOF = """
[robot]
name = "onedof"
gravity = [0.0, 0.0, -9.81]     # joint axis vertical: gravity does no work
[kinematics]
type = "dh"
d = [0.0]
a = [1.0]
alpha = [0.0]
[links]
mass = [0.0]
com = [[0.0, 0.0, 0.0]]
inertia = [[0.0, 0.0, 2.0, 0.0, 0.0, 0.0]]   # J_r = 2 kg m^2 about the joint axis
[drive]
gear_ratio = [100.0]
motor_inertia = [1e-4]
stiffness = [5000.0]
motor_torque_max = [5.0]
motor_speed_max = [300.0]
[limits]
q_min = [-3.0]
q_max = [3.0]
"""


@pytest.fixture(scope="module")
def onedof(tmp_path_factory):
    p = tmp_path_factory.mktemp("r") / "onedof.toml"
    p.write_text(ONE_DOF)
    return pitom.load_robot(p)


def test_puma560_modes_at_qn_near_targets():
    r = pitom.load_robot("puma560")
    f = locked_motor_modes(r, r.configuration("qn")).frequencies
    assert f[0] == pytest.approx(10.0, rel=0.10)
    assert f[1] == pytest.approx(21.0, rel=0.10)
    assert np.all(np.diff(f) > 0)


def test_planar2_modes_solve_the_2x2_eigenproblem():
    r = pitom.load_robot("planar2")
    q = r.configuration("home")
    M = r.link_mass_matrix(q)
    K = np.diag(r.drive.stiffness)
    m = locked_motor_modes(r, q)
    w = 2 * np.pi * m.frequencies
    for i in range(2):  # (K − ω²M) x = 0 and det(K − ω²M) = 0
        np.testing.assert_allclose((K - w[i] ** 2 * M) @ m.shapes[:, i], 0, atol=1e-6 * np.abs(K).max())
        assert abs(np.linalg.det(K - w[i] ** 2 * M)) < 1e-9 * np.linalg.det(K)
    assert m.frequencies == pytest.approx([10.0, 21.5], rel=1e-4)


def test_one_dof_frf_is_the_two_mass_model(onedof):
    """(3.10) with K_v → plant only: q̇_m/u = (J_r s² + k) / (s [J_m J_r s² + k (J_m + J_r/r²)])."""
    Jr, Jm, k, r = 2.0, 1e-4, 5000.0, 100.0
    f = np.logspace(-0.5, 2.5, 200)
    s = 2j * np.pi * f
    expect = (Jr * s**2 + k) / (s * (Jm * Jr * s**2 + k * (Jm + Jr / r**2)))
    got = frequency_response(onedof, np.zeros(1), f).response[:, 0, 0]
    np.testing.assert_allclose(got, expect, rtol=1e-9)
    # anti-resonance at the locked-motor mode (4.8), resonance at the free two-mass mode
    f_lock = np.sqrt(k / Jr) / (2 * np.pi)
    assert locked_motor_modes(onedof, np.zeros(1)).frequencies[0] == pytest.approx(f_lock, rel=1e-12)
    f_res = np.sqrt(k * (1 / Jr + 1 / (r**2 * Jm))) / (2 * np.pi)
    ev = np.linalg.eigvals(linear_model(onedof, np.zeros(1)).A)
    assert np.max(np.abs(ev.imag)) / (2 * np.pi) == pytest.approx(f_res, rel=1e-9)


def test_puma_frf_peaks_at_linear_model_eigenfrequencies():
    r = pitom.load_robot("puma560")
    q = r.configuration("qn")
    ev = np.linalg.eigvals(linear_model(r, q).A)
    f_free = np.sort(np.unique(np.round(np.abs(ev.imag[ev.imag > 1]) / (2 * np.pi), 6)))
    f0 = f_free[0]
    f = np.linspace(0.8 * f0, 1.2 * f0, 2001)
    mag = np.abs(frequency_response(r, q, f).response[:, 1, 1])
    assert f[np.argmax(mag)] == pytest.approx(f0, rel=2e-3)


def test_frf_rejects_bad_frequencies():
    r = pitom.load_robot("planar2")
    with pytest.raises(pitom.RobotModelError):
        frequency_response(r, r.configuration("home"), [1.0, np.nan])


def test_single_configuration_and_frequency_checks():
    import pytest

    from pitom.errors import RobotModelError
    from pitom.robot.modes import frequency_response, linear_model

    r = pitom.load_robot("planar2")
    q = r.configuration("home")
    with pytest.raises(RobotModelError, match="one finite configuration"):
        linear_model(r, np.stack([q, q]))
    with pytest.raises(RobotModelError, match="> 0"):
        frequency_response(r, q, [0.0, 1.0])
    assert frequency_response(r, q, [0.5, 1.0]).response.shape == (2, 2, 2)


def test_batched_link_forward_dynamics_and_potential_energy():
    import pytest

    from pitom.errors import RobotModelError

    r = pitom.load_robot("puma560")
    rng = np.random.default_rng(3)
    q, qd, tau = rng.uniform(-1, 1, (3, 4, 6))
    qdd = r.link_forward_dynamics(q, qd, tau)
    assert qdd.shape == (4, 6)
    np.testing.assert_allclose(r.link_torque(q, qd, qdd), tau, atol=1e-9)  # aba inverts rnea row by row
    pe = r.potential_energy(q)
    assert pe.shape == (4,) and pe[2] == pytest.approx(r.potential_energy(q[2]), rel=1e-15)
    with pytest.raises(RobotModelError, match="non-finite"):
        r.link_forward_dynamics(np.full(6, np.nan), qd[0], tau[0])
