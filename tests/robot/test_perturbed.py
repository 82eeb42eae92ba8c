"""Robot.perturbed: scaled link inertias and joint stiffness in an independent copy, provenance kept."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.errors import RobotModelError


@pytest.mark.parametrize("name", ["planar2", "heavy6"])
def test_perturbed_scales_dynamics_and_stiffness_only(name):
    robot = pitom.load_robot(name)
    rng = np.random.default_rng(7)
    q, qd, qdd = (rng.uniform(-1, 1, robot.dof) for _ in range(3))
    m0, g0, t0 = robot.link_mass_matrix(q), robot.gravity(q), robot.link_torque(q, qd, qdd)
    fk0 = robot.fk(q)
    p = robot.perturbed(inertia_scale=1.1, stiffness_scale=0.9)
    # M_r, C q̇ and G are linear in the body inertias (masses and rotational inertias together)
    np.testing.assert_allclose(p.link_mass_matrix(q), 1.1 * m0, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(p.gravity(q), 1.1 * g0, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(p.link_torque(q, qd, qdd), 1.1 * t0, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(p.drive.stiffness, 0.9 * robot.drive.stiffness, rtol=1e-15)
    np.testing.assert_array_equal(p.drive.motor_inertia, robot.drive.motor_inertia)
    np.testing.assert_array_equal(p.drive.viscous, robot.drive.viscous)
    np.testing.assert_allclose(p.fk(q), fk0, atol=1e-14)
    np.testing.assert_array_equal(p.limits.qd_max, robot.limits.qd_max)
    # the rigid model (5.1) keeps the (unscaled) reflected motor inertia
    np.testing.assert_allclose(p.mass_matrix(q) - p.link_mass_matrix(q), np.diag(robot.drive.reflected_inertia))
    # independent: the original is untouched
    np.testing.assert_array_equal(robot.link_mass_matrix(q), m0)
    np.testing.assert_array_equal(robot.drive.stiffness, pitom.load_robot(name).drive.stiffness)
    assert p.name == f"{name}-perturbed" and robot.name == name
    assert dict(p.configurations).keys() == dict(robot.configurations).keys()


def test_perturbed_keeps_provenance_and_records_the_change():
    robot = pitom.load_robot("heavy6")
    p = robot.perturbed(inertia_scale=1.1, stiffness_scale=0.9, name="heavy6-model")
    assert p.name == "heavy6-model"
    assert dict(p.provenance.sources) == dict(robot.provenance.sources) and p.provenance.sources
    assert p.provenance.file == robot.provenance.file
    for key, value in robot.provenance.assumptions.items():
        assert p.provenance.assumptions[key] == value
    assert "x1.1" in p.provenance.assumptions["perturbed"] and "x0.9" in p.provenance.assumptions["perturbed"]
    pp = p.perturbed(inertia_scale=2.0)
    assert "x1.1" in pp.provenance.assumptions["perturbed"] and "x2" in pp.provenance.assumptions["perturbed"]
    q = robot.configuration("outstretched")
    np.testing.assert_allclose(pp.link_mass_matrix(q), 2.2 * robot.link_mass_matrix(q), rtol=1e-12)


@pytest.mark.parametrize("kw", [{"inertia_scale": 0.0}, {"stiffness_scale": -1.0},
                                {"inertia_scale": float("nan")}, {"stiffness_scale": "2"}])
def test_perturbed_rejects_bad_scales(kw):
    with pytest.raises(RobotModelError, match="perturbed"):
        pitom.load_robot("planar2").perturbed(**kw)


def test_robot_is_immutable_and_with_drive_makes_a_changed_copy():
    import pytest

    from pitom.errors import RobotModelError

    r = pitom.load_robot("planar2")
    with pytest.raises(RobotModelError, match="immutable"):
        r.drive = None
    with pytest.raises(RobotModelError, match="immutable"):
        r.limits = None
    d = r.with_drive(damping=np.array([5.0, 2.0]))
    assert d.drive.damping.tolist() == [5.0, 2.0] and r.drive.damping.tolist() == [0.0, 0.0]
    np.testing.assert_allclose(d.drive.reflected_inertia, r.drive.reflected_inertia)
    q = np.array([0.3, -0.4])
    np.testing.assert_allclose(d.mass_matrix(q), r.mass_matrix(q), rtol=1e-15)
    with pytest.raises(RobotModelError, match="unknown Drive fields"):
        r.with_drive(dampng=np.zeros(2))
    with pytest.raises(RobotModelError):
        r.with_drive(gear_ratio=np.array([-1.0, 1.0]))  # validated as any Drive
