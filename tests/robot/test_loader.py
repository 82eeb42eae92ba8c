"""Robot files: bundled robots, URDF robots, provenance and the errors bad files raise."""

from pathlib import Path

import numpy as np
import pytest

import pitom
from pitom.errors import RobotFileError

DATA = Path(__file__).resolve().parents[1] / "data"
LIB = Path(pitom.robot.loader.LIBRARY)


def test_bundled_robots_load_with_provenance():
    assert pitom.bundled_robots() == ["heavy6", "planar2", "planar2-vertical", "puma560"]
    for name in pitom.bundled_robots():
        r = pitom.load_robot(name)
        assert r.dof == {"planar2": 2, "planar2-vertical": 2}.get(name, 6)
        assert r.provenance.sources and r.provenance.assumptions, name
        assert "home" in r.configurations
        # derived link-side limits: r * motor peak torque, motor peak speed / r
        np.testing.assert_allclose(r.limits.tau_max, r.drive.gear_ratio * r.drive.motor_torque_max)
        np.testing.assert_allclose(r.limits.qd_max, r.drive.motor_speed_max / r.drive.gear_ratio)
        home = r.configuration("home")
        assert np.all(home >= r.limits.q_min) and np.all(home <= r.limits.q_max)


def test_planar2_limits_as_documented():
    r = pitom.load_robot("planar2")
    np.testing.assert_allclose(r.limits.tau_max, [507.5, 246.6])
    np.testing.assert_allclose(r.limits.qd_max, [2.1666, 2.2931], atol=1e-4)


def test_heavy6_facts_from_the_thesis():
    r = pitom.load_robot("heavy6")
    assert r.drive.reflected_inertia[0] == pytest.approx(407.0)
    assert r.drive.stiffness[0] == 3e6
    f = pitom.robot.locked_motor_modes(r, r.configuration("outstretched")).frequencies
    assert f[0] == pytest.approx(7.0, rel=0.05)


def test_urdf_robot_equals_dh_robot():
    dh = pitom.load_robot("planar2-vertical")  # the URDF twin has gravity in the plane
    ur = pitom.load_robot(DATA / "planar2_urdf.toml")
    rng = np.random.default_rng(5)
    for _ in range(10):
        q, qd, qdd = rng.uniform(-2, 2, (3, 2))
        np.testing.assert_allclose(ur.inverse_dynamics(q, qd, qdd), dh.inverse_dynamics(q, qd, qdd), rtol=1e-12, atol=1e-10)
        np.testing.assert_allclose(ur.fk(q), dh.fk(q), atol=1e-12)
        np.testing.assert_allclose(ur.jacobian(q), dh.jacobian(q), atol=1e-12)


def _write(tmp_path, text, name="r.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _planar_text():
    return (LIB / "planar2.toml").read_text()


def test_unknown_robot_names_the_bundled_ones():
    with pytest.raises(RobotFileError, match="bundled: heavy6, planar2, planar2-vertical, puma560"):
        pitom.load_robot("kuka")


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda s: s.replace("[drive]", "[drivex]"), r"unknown section 'drivex'; did you mean 'drive'"),
        (lambda s: s.replace("gear_ratio = [145.0, 137.0]", "gear_ratio = [145.0]"), "gear_ratio has"),
        (lambda s: s.replace("gear_ratio = [145.0, 137.0]", "gear_ratio = [145.0, -1.0]"), "joint 2"),
        (lambda s: s.replace("stiffness = [163060.0, 52768.0]", 'stiffness = ["a", 1.0]'), "not numeric"),
        (lambda s: s.replace("coulomb_neg = [-0.7819, -0.4709]", "coulomb_neg = [0.7819, -0.4709]"), "coulomb_neg"),
        (lambda s: s.replace('type = "dh"', 'type = "mdh"'), "type must be"),
        (lambda s: s + "\n[[[", "not valid TOML"),
        (lambda s: s.replace("q_min = [-3.141592653589793", "q_min = [4.0"), "q_min"),
    ],
)
def test_bad_robot_files_raise_typed_errors(tmp_path, edit, match):
    with pytest.raises(RobotFileError, match=match):
        pitom.load_robot(_write(tmp_path, edit(_planar_text())))


def test_missing_urdf_file(tmp_path):
    text = (DATA / "planar2_urdf.toml").read_text()
    with pytest.raises(RobotFileError, match="not found"):
        pitom.load_robot(_write(tmp_path, text))


def test_tool_transform_moves_the_tcp(tmp_path):
    text = _planar_text() + '\n[tool]\nxyz = [0.1, 0.0, 0.05]\nrpy = [0.0, 0.0, 1.5707963267948966]\n'
    r = pitom.load_robot(_write(tmp_path, text))
    base = pitom.load_robot("planar2")
    q = np.array([0.4, -0.3])
    T_tool = r.tool
    np.testing.assert_allclose(T_tool[:3, 3], [0.1, 0.0, 0.05])
    np.testing.assert_allclose(r.fk(q), base.fk(q) @ T_tool, atol=1e-14)
    # the Jacobian is that of the offset point: v_tcp = v_flange + ω × (p_tcp − p_flange)
    J0, J = base.jacobian(q), r.jacobian(q)
    lever = r.fk(q)[:3, 3] - base.fk(q)[:3, 3]
    np.testing.assert_allclose(J[:3], J0[:3] + np.cross(J0[3:].T, lever).T, atol=1e-12)
