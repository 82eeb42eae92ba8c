"""User trial 3, F1, F5, F6: a robot whose link inertia M_r(q) is singular, a zero gear ratio's warning, Robot methods
fed empty / mixed / complex / boolean input and a batch of poses to ik, URDF links that are not rigid bodies. Each was
loaded or computed silently (or raised an untyped ZeroDivisionError / ValueError / Boost.Python.ArgumentError) before."""

import math
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import pitom
from pitom.errors import PathError, RobotFileError, RobotModelError
from pitom.robot.ik import ik_solutions
from pitom.robot.loader import _tip_pivots

LIB = Path(pitom.__file__).parent / "robot" / "library"
MASS = "mass = [10.0, 21.0]"
INERTIA = "inertia = [[0.5, 0.5, 1.0, 0.0, 0.0, 0.0], [0.75, 0.75, 1.5, 0.0, 0.0, 0.0]]"


def _load(tmp_path, text, name="r.toml"):
    p = tmp_path / name
    p.write_text(text)
    return pitom.load_robot(p)


@pytest.fixture
def planar():
    text = (LIB / "planar2.toml").read_text()
    assert MASS in text and INERTIA in text
    return text


# --------------------------------------------------------------------------- F1: M_r(q) singular
@pytest.mark.parametrize(
    "mass, inertia, joint",
    [("mass = [0.0, 0.0]", "inertia = [[0.0, 0, 0, 0, 0, 0], [0.0, 0, 0, 0, 0, 0]]", 2),  # the trial's file
     ("mass = [10.0, 0.0]", "inertia = [[0.5, 0.5, 1.0, 0, 0, 0], [0.0, 0, 0, 0, 0, 0]]", 2),  # a massless tip link
     # link 1 massless, link 2 a point mass: M_r = m2·(J_p)ᵀJ_p is rank 1 when the arm is stretched (q2 = 0, the
     # middle of the range): joint 1's articulated inertia with joint 2 free is 0
     ("mass = [0.0, 21.0]", "inertia = [[0.0, 0, 0, 0, 0, 0], [0.0, 0, 0, 0, 0, 0]]", 1)],
)
def test_a_singular_link_inertia_is_refused_at_load_naming_the_joint(tmp_path, planar, mass, inertia, joint):
    """It loaded; ElasticPlant(r).derivatives then raised an untyped ZeroDivisionError (compiled ABA) or returned
    NaN (Pinocchio)."""
    text = planar.replace(MASS, mass).replace(INERTIA, inertia)
    with pytest.raises(RobotFileError, match=rf"M_r\(q\) of \(3.1a\) is singular at the middle of the joint range .*"
                                             rf"joint {joint} \('joint{joint}'\) carries no inertia"):
        _load(tmp_path, text)


def test_a_point_mass_tip_link_is_a_valid_robot(tmp_path, planar):
    """Zero rotational inertia with a mass off the joint axis is a rigid body with a definite M_r: it loads, and the
    plant accelerates it (finite derivatives, both backends)."""
    r = _load(tmp_path, planar.replace(INERTIA, "inertia = [[0.5, 0.5, 1.0, 0, 0, 0], [0.0, 0, 0, 0, 0, 0]]"))
    q = np.array([0.1, 0.5])
    x0 = np.concatenate([q, [0, 0], q * r.drive.gear_ratio + 0.01, [0, 0]])
    for backend in ("compiled", "pinocchio"):
        assert np.all(np.isfinite(pitom.ElasticPlant(r, backend=backend).derivatives(x0, np.zeros(2))))


@pytest.mark.parametrize("name", ["planar2", "planar2-vertical", "puma560", "heavy6"])
def test_tip_pivots_are_the_articulated_inertias_pinocchio_factorises(name):
    """_tip_pivots (Schur complements from the tip) against Pinocchio's own M = U D Uᵀ (pinocchio.cholesky), which
    factorises in the ABA's order: the same D to 1e-12 relative, all > 0 for the bundled robots."""
    r = pitom.load_robot(name)
    model = r.model
    data = model.createData()
    for q in [0.5 * (r.limits.q_min + r.limits.q_max), *r.configurations.values()]:
        pin.crba(model, data, q)
        pin.cholesky.decompose(model, data)
        d = _tip_pivots(r.link_mass_matrix(q))
        np.testing.assert_allclose(d, data.D, rtol=1e-12)
        assert np.all(d > 1e-12 * np.diag(r.link_mass_matrix(q)).max())


def test_tip_pivots_stop_at_the_first_non_positive_one():
    M = np.array([[2.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    d = _tip_pivots(M)
    assert d[2] == 0.0 and np.isnan(d[:2]).all()
    M[2, 2] = 1.0
    np.testing.assert_allclose(_tip_pivots(M), [1.0, 1.0, 1.0])  # 2 − 1·1⁻¹·1 = 1


def test_a_zero_gear_ratio_is_refused_without_a_division_warning(tmp_path, planar):
    """gear_ratio = [0.0, 137.0] printed "RuntimeWarning: divide by zero" (motor_speed_max / gear_ratio) before the
    RobotFileError."""
    text = planar.replace("gear_ratio = [145.0, 137.0]", "gear_ratio = [0.0, 137.0]")
    assert text != planar
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(RobotFileError, match=r"gear_ratio must be > 0 for every joint; joint 1 has 0.0"):
            _load(tmp_path, text)


# --------------------------------------------------------------------------- F5: Robot methods' input
@pytest.fixture(scope="module")
def puma():
    return pitom.load_robot("puma560")


def test_empty_batches_give_empty_results(puma):
    """np.stack of an empty list raised an untyped ValueError; a (0, dof) batch now gives (0, …) of each row's shape."""
    E = np.zeros((0, 6))
    cases = {
        "fk": (puma.fk(E), (0, 4, 4)), "jacobian": (puma.jacobian(E), (0, 6, 6)),
        "mass_matrix": (puma.mass_matrix(E), (0, 6, 6)), "link_mass_matrix": (puma.link_mass_matrix(E), (0, 6, 6)),
        "gravity": (puma.gravity(E), (0, 6)), "coriolis": (puma.coriolis(E, E), (0, 6)),
        "link_torque": (puma.link_torque(E, E, E), (0, 6)), "inverse_dynamics": (puma.inverse_dynamics(E, E, E), (0, 6)),
        "link_forward_dynamics": (puma.link_forward_dynamics(E, E, E), (0, 6)),
        "jacobian_dot": (puma.jacobian_dot(E, E), (0, 6, 6)), "potential_energy": (puma.potential_energy(E), (0,)),
    }
    for name, (value, shape) in cases.items():
        assert value.shape == shape and value.dtype == np.float64, name
    # the empty result's shape is that of one row's value, stacked
    q = np.array([puma.configuration("home")] * 2)
    for name, f in (("fk", puma.fk), ("jacobian", puma.jacobian), ("mass_matrix", puma.mass_matrix)):
        assert f(q).shape[1:] == cases[name][1][1:], name


def test_mixed_single_and_time_first_inputs_are_refused_naming_both(puma):
    """(dof,) with (1, dof) reached pin.rnea with a 2-D array: Boost.Python.ArgumentError."""
    q, Z = puma.configuration("home"), np.zeros((1, 6))
    with pytest.raises(RobotModelError, match=r"q has shape \(6,\) but qd has \(1, 6\)"):
        puma.inverse_dynamics(q, Z, Z)
    with pytest.raises(RobotModelError, match=r"q has shape \(1, 6\) but qdd has \(6,\)"):
        puma.link_torque(Z, Z, np.zeros(6))
    with pytest.raises(RobotModelError, match=r"q has shape \(2, 6\) but qd has \(3, 6\)"):
        puma.coriolis(np.zeros((2, 6)), np.zeros((3, 6)))
    with pytest.raises(RobotModelError, match=r"q has shape \(6,\) but tau has \(1, 6\)"):
        puma.link_forward_dynamics(q, np.zeros(6), Z)
    with pytest.raises(RobotModelError, match=r"q has shape \(6,\) but qd has \(1, 6\)"):
        puma.jacobian_dot(q, Z)
    # matching time-first inputs still give the row-by-row values
    Q = np.array([q, q + 0.1])
    np.testing.assert_array_equal(puma.inverse_dynamics(Q, Q, Q)[1], puma.inverse_dynamics(Q[1], Q[1], Q[1]))


@pytest.mark.parametrize(
    "value, says",
    [(np.zeros(6) + 0j, r"q must be an array of real numbers, got dtype complex128 \(complex: the imaginary part"),
     (np.zeros(6, bool), r"q must be an array of real numbers, got dtype bool"),
     (["a"] * 6, r"q must be an array of real numbers, got dtype <U1"),
     ([0, 0, 0, 0, 0, [1]], r"q must be an array of real numbers, got a list that is not a regular array"),
     (np.array([None] * 6), r"q must be an array of real numbers, got dtype object")],
)
def test_non_real_q_is_refused_not_cast(puma, value, says):
    """complex q lost its imaginary part with a ComplexWarning and gave a pose; a boolean q was q = 0."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for f in (puma.fk, puma.mass_matrix, puma.gravity, puma.jacobian):
            with pytest.raises(RobotModelError, match=says):
                f(value)
    with pytest.raises(RobotModelError, match=says.replace("q must", "qd must")):
        puma.inverse_dynamics(np.zeros(6), value, np.zeros(6))


def test_integer_and_list_q_are_real_numbers(puma):
    np.testing.assert_array_equal(puma.fk(np.zeros(6, int)), puma.fk(np.zeros(6)))
    np.testing.assert_array_equal(puma.fk([0] * 6), puma.fk(np.zeros(6)))
    np.testing.assert_array_equal(puma.gravity(np.zeros((2, 6), np.float32)), puma.gravity(np.zeros((2, 6))))


def test_ik_of_a_batch_of_poses_is_refused(puma):
    """ik(fk(q)[None], q) raised "ValueError: not enough values to unpack" inside the OPW solver."""
    q = puma.configuration("home")
    X = puma.fk(q)
    with pytest.raises(PathError, match=r"X must be one \(4, 4\) pose, got a stack of shape \(1, 4, 4\)"):
        puma.ik(X[None], q)
    with pytest.raises(PathError, match=r"X must be one \(4, 4\) pose, got a stack of shape \(2, 4, 4\)"):
        ik_solutions(puma, np.array([X, X]))
    np.testing.assert_allclose(puma.fk(puma.ik(X, q)), X, atol=1e-9)  # one pose still solves


# --------------------------------------------------------------------------- F6: URDF links
@pytest.fixture(scope="module")
def ur5_urdf():
    from pitom.program.robotfile import example_robot_data_urdf

    return example_robot_data_urdf().read_text()


UPPER_ARM = ('<mass value="8.393"/>', 'xyz="0.0 0.0 0.28"',
             'ixx="0.22689067591" ixy="0.0" ixz="0.0" iyy="0.22689067591" iyz="0.0" izz="0.0151074"')


def _edit_upper_arm(text, old, new):
    i = text.index('<link name="upper_arm_link">')
    j = text.index("</link>", i)
    block = text[i:j]
    assert block.count(old) == 1, old
    return text[:i] + block.replace(old, new) + text[j:]


URDF_CASES = [
    ('<mass value="8.393"/>', '<mass value="-3.7"/>', r"link 'upper_arm_link': mass -3.7 kg .* not a rigid body"),
    ('ixy="0.0"', 'ixy="5.0"', r"link 'upper_arm_link': .* not a rigid body .* they are -4.77311"),
    ('izz="0.0151074"', 'izz="-0.5"', r"link 'upper_arm_link': .*izz\) = \(.*, -0.5\) kg·m² are not a rigid body"),
    ('<mass value="8.393"/>', '<mass value="nan"/>', r"link 'upper_arm_link' <mass>: value=\"nan\" is not a finite"),
    ('izz="0.0151074"', 'izz="inf"', r"link 'upper_arm_link' <inertia>: izz=\"inf\" is not a finite"),
    ('xyz="0.0 0.0 0.28"', 'xyz="0.0 nan 0.28"', r"upper_arm_link' <inertial><origin>: xyz=\"0.0 nan 0.28\" is not 3"),
    (' ixy="0.0"', "", r"link 'upper_arm_link' <inertia> has no ixy="),
    ('<mass value="8.393"/>', "", r"link 'upper_arm_link': <inertial> needs <mass value=...>"),
]


@pytest.mark.parametrize("old, new, says", URDF_CASES)
def test_urdf_links_that_are_not_rigid_bodies_are_refused_at_load_and_init(tmp_path, ur5_urdf, capsys, old, new, says):
    """A negative mass, an indefinite inertia loaded as given; "nan" (and any value urdfdom cannot read) loaded as a
    massless link, zero mass and inertia, after a log line kept off the terminal."""
    from pitom.cli import main

    urdf = tmp_path / "arm.urdf"
    urdf.write_text(_edit_upper_arm(ur5_urdf, old, new))
    out = tmp_path / "arm.toml"
    assert main(["robot", "init", str(urdf), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert not out.exists()
    assert len([line for line in err.splitlines() if line.strip()]) == 1, err
    import re

    assert re.search(says, err), err
    # a TOML wrapping the bad URDF (written from the good one) is refused at load_robot, naming the same
    urdf.write_text(ur5_urdf)
    assert main(["robot", "init", str(urdf), "-o", str(out)]) == 0
    capsys.readouterr()
    pitom.load_robot(out)
    urdf.write_text(_edit_upper_arm(ur5_urdf, old, new))
    with pytest.raises(RobotFileError, match=rf"{re.escape(str(out))}: URDF .*arm.urdf: .*{says}"):
        pitom.load_robot(out)


def test_urdfdom_errors_after_a_parse_are_refused(tmp_path, ur5_urdf):
    """urdfdom refuses " 8.393 " (blanks) and zeroes the link; the message carries urdfdom's own line when the XML
    check passes (here: the XML check refuses first, naming the value)."""
    from pitom.robot.loader import urdf_model

    urdf = tmp_path / "arm.urdf"
    urdf.write_text(_edit_upper_arm(ur5_urdf, '<mass value="8.393"/>', '<mass value=" 8.393 "/>'))
    with pytest.raises(RobotFileError, match=r"value=\" 8.393 \" is not a finite decimal number"):
        urdf_model(urdf)
    urdf.write_text(ur5_urdf)
    assert urdf_model(urdf).inertias[2].mass == pytest.approx(8.393)


def test_the_example_robot_data_urdfs_pass_the_link_checks_but_one_indefinite_inertia():
    """The check refuses none of example-robot-data's (6.0.0, pinned) URDFs that Pinocchio reads but one: romeo's
    small model, whose 'body' link has the principal moments -0.0213, 0.0521, 0.0990 kg·m² (an inertia no rigid
    body has; checked here independently from Pinocchio's parsed inertia of that link)."""
    from pitom.program.robotfile import example_robot_data_urdf
    from pitom.robot.loader import _check_urdf_inertials

    root = example_robot_data_urdf().parents[2]
    checked, refused = 0, []
    for path in sorted(root.glob("*_description/urdf/*.urdf")):
        try:
            model = pin.buildModelFromUrdf(str(path))
        except Exception:  # noqa: BLE001  (files Pinocchio does not read: not ours to check)
            continue
        checked += 1
        try:
            _check_urdf_inertials(path, "")
        except RobotFileError as exc:
            assert "link 'body'" in str(exc) and "not a rigid body" in str(exc)
            refused.append(path.name)
            body = model.inertias[model.frames[model.getFrameId("body")].parentJoint].inertia
            assert np.linalg.eigvalsh(body)[0] < -0.02
    assert checked >= 30 and refused == ["romeo_laas_small.urdf"]
    assert math.isclose(pitom.program.robotfile.resolve_robot("ur5").model.inertias[2].mass, 8.393)


def test_a_namespaced_urdf_is_checked_too(tmp_path, ur5_urdf):
    """urdfdom ignores an XML namespace on <robot>; the XML check reads the links' local names, so it is not skipped."""
    from pitom.robot.loader import urdf_model

    text = _edit_upper_arm(ur5_urdf, '<mass value="8.393"/>', '<mass value="-3.7"/>')
    assert text.count('<robot name="ur5"') == 1
    urdf = tmp_path / "ns.urdf"
    urdf.write_text(text.replace('<robot name="ur5"', '<robot xmlns="http://example.org/urdf" name="ur5"'))
    with pytest.raises(RobotFileError, match=r"link 'upper_arm_link': mass -3.7 kg"):
        urdf_model(urdf)


def test_branch_of_takes_one_real_configuration(puma):
    """branch_of cast a complex q with a ComplexWarning (np.asarray(q, dtype=float)) and took a stack silently."""
    from pitom.robot.ik import branch_of

    q = puma.configuration("home")
    assert branch_of(puma, q) == branch_of(puma, q.tolist())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(PathError, match=r"q must be an array of real numbers, got dtype complex128"):
            branch_of(puma, q + 0j)
    with pytest.raises(PathError, match=r"branch_of: q must be one finite configuration of shape \(6,\), got shape \(2, 6\)"):
        branch_of(puma, np.array([q, q]))
    with pytest.raises(PathError, match=r"got shape \(6,\)"):
        branch_of(puma, np.full(6, np.nan))


# --------------------------------------------------------------------------- F14: perturbed / with_drive
@pytest.mark.parametrize(
    "make, says",
    [(lambda r: r.perturbed(inertia_scale=1e300), r"perturbed\(inertia_scale=1e\+300, stiffness_scale=1\): link masses"
                                                  r"\[1\] = 1.74e\+301 kg is beyond the physically sensible"),
     (lambda r: r.perturbed(stiffness_scale=1e-12), r"perturbed\(.*\): drive.stiffness\[0\] = 5.1652e-08 N·m/rad is below"),
     (lambda r: r.with_drive(motor_inertia=np.full(6, 1e-30)),
      r"with_drive\(motor_inertia\): drive.motor_inertia\[0\] = 1e-30 kg·m² is below the physically sensible 1e-12"),
     (lambda r: r.with_drive(damping=np.full(6, 1e13)), r"with_drive\(damping\): drive.damping\[0\] = 1e\+13")],
)
def test_perturbed_and_with_drive_get_a_robot_files_checks(puma, make, says):
    """perturbed(inertia_scale=1e300) gave an infinite M(q) and locked_motor_modes an untyped scipy ValueError;
    with_drive took a motor inertia below the loader's bound (trial 3 F14)."""
    with pytest.raises(RobotModelError, match=rf"puma560: {says}"):
        make(puma)


def test_in_range_perturbations_are_unchanged(puma):
    p = puma.perturbed(inertia_scale=1.1, stiffness_scale=0.9)
    q = puma.configuration("qn")
    M = puma.link_mass_matrix(q)
    np.testing.assert_allclose(p.link_mass_matrix(q), 1.1 * M, rtol=1e-12, atol=1e-12 * np.abs(M).max())
    np.testing.assert_array_equal(puma.with_drive(damping=np.ones(6)).drive.damping, np.ones(6))
