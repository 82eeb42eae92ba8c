"""Robot files: misspelt keys, half-given friction, non-physical bodies, bad shapes, configurations and
limits the drives cannot deliver are typed errors naming the file and the field (foundation review)."""

from pathlib import Path

import pytest

import pitom
from pitom.errors import RobotFileError

LIB = Path(pitom.__file__).parent / "robot" / "library"


def _load(tmp_path, text):
    p = tmp_path / "r.toml"
    p.write_text(text)
    return pitom.load_robot(p)


@pytest.fixture
def planar():
    return (LIB / "planar2.toml").read_text()


@pytest.mark.parametrize(
    "old, new, match",
    [
        ("damping =", "dampng =", r"unknown key in \[drive\] 'dampng'; did you mean 'damping'"),
        ("viscous =", "viscos =", r"'viscos'; did you mean 'viscous'"),
        ("[limits]", "[limits]\nqd_mx = [1.0, 1.0]", r"'qd_mx'; did you mean 'qd_max'"),
        ("[configurations]", "[tools]\nxyz = [0.0, 0.0, 0.1]\n\n[configurations]", r"unknown section 'tools'; did you mean 'tool'"),
        ('type = "dh"', 'type = "dh"\nfile = "x.urdf"', r"type = 'dh' does not use file"),
    ],
)
def test_unknown_keys_are_refused(tmp_path, planar, old, new, match):
    assert old in planar
    with pytest.raises(RobotFileError, match=match):
        _load(tmp_path, planar.replace(old, new, 1))


def test_half_given_coulomb_friction_is_refused(tmp_path, planar):
    lines = [ln for ln in planar.splitlines() if not ln.startswith("coulomb_neg")]
    with pytest.raises(RobotFileError, match="gives coulomb_pos but not coulomb_neg"):
        _load(tmp_path, "\n".join(lines))


def test_non_physical_inertia_and_bad_shapes(tmp_path, planar):
    text = planar.replace("mass = [10.0, 21.0]", "mass = [10.0, -21.0]")
    assert text != planar
    with pytest.raises(RobotFileError, match=r"\[links\] joint 2: mass -21"):
        _load(tmp_path, text)
    start = planar.index("inertia = [")
    end = planar.index("\n", start)
    bad = "inertia = [[0.0, 0.0, -1.0, 0.0, 0.0, 0.0], [0.75, 0.75, 1.5, 0.0, 0.0, 0.0]]"
    with pytest.raises(RobotFileError, match=r"\[links\] joint 1: .* not a rigid body"):
        _load(tmp_path, planar[:start] + bad + planar[end:])
    with pytest.raises(RobotFileError, match=r"inertia must have shape \(2, 6\)"):
        _load(tmp_path, planar[:start] + "inertia = [[1.0, 1.0, 1.0], [1.0, 1.0, 1.0]]" + planar[end:])
    dstart = planar.index("\nd = [") + 1
    dend = planar.index("\n", dstart)
    with pytest.raises(RobotFileError, match="d must be a list of one number per joint"):
        _load(tmp_path, planar[:dstart] + "d = [[0.0], [0.0]]" + planar[dend:])


def test_configurations_and_limits_are_checked(tmp_path, planar):
    with pytest.raises(RobotFileError, match=r"\[configurations\] horizontal: joint 2 at 3.5 rad is outside"):
        _load(tmp_path, planar.replace("horizontal = [0.0, 0.0]", "horizontal = [0.0, 3.5]"))
    with pytest.raises(RobotFileError, match=r"\[configurations\] horizontal .*non-finite"):
        _load(tmp_path, planar.replace("horizontal = [0.0, 0.0]", "horizontal = [0.0, nan]"))
    with pytest.raises(RobotFileError, match=r"\[limits\] tau_max of joint 1 is 1e\+06, above what its motor delivers"):
        _load(tmp_path, planar.replace("[limits]", "[limits]\ntau_max = [1e6, 10.0]"))
    r = _load(tmp_path, planar.replace("[limits]", "[limits]\ntau_max = [100.0, 10.0]"))  # below: a valid choice
    assert r.limits.tau_max.tolist() == [100.0, 10.0]


def test_bundled_robots_pass_the_checks():
    for name in ("planar2", "puma560", "heavy6"):
        assert pitom.load_robot(name).dof in (2, 6)
