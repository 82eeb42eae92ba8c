"""Issue 10, item 3: every malformed robot-file input the seeded fuzzing found escaping the typed errors
is a RobotFileError naming the argument or the key (each reproducer as the issue states it)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

import pitom
from pitom.errors import PitomError, RobotFileError
from pitom.robot.loader import _BOUNDS

LIB = Path(pitom.__file__).parent / "robot" / "library"
DATA = Path(__file__).parent.parent / "data"


@pytest.fixture
def planar():
    return (LIB / "planar2.toml").read_text()


def _load(tmp_path, text: str | bytes):
    p = tmp_path / "r.toml"
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return pitom.load_robot(p)


@pytest.mark.parametrize("arg", [None, 123, b"planar2", ["planar2"], 1.5, {"name": "planar2"}])
def test_a_name_that_is_not_a_string_or_path_is_typed(arg):
    with pytest.raises(RobotFileError, match=r"load_robot: name_or_path must be .* got " + type(arg).__name__):
        pitom.load_robot(arg)


@pytest.mark.parametrize("arg, why", [("x" * 5000, "longer than 4096 characters"), ("planar\0" + "2", "NUL"),
                                      ("y" * 300, "not a usable path|unknown robot")])
def test_an_unusable_name_is_typed_not_an_os_error(arg, why):
    with pytest.raises(RobotFileError, match=why):
        pitom.load_robot(arg)


def test_a_path_like_still_loads(tmp_path):
    assert pitom.load_robot(LIB / "planar2.toml").name == "planar2"
    assert pitom.load_robot(os.fspath(LIB / "planar2.toml")).dof == 2


@pytest.mark.parametrize(
    "encode",
    [lambda s: s.encode().replace(b"Table 5.1", b"Tabl\xe9 5.1", 1),   # one latin-1 byte
     lambda s: s.encode("utf-16"),
     lambda s: bytes(b ^ 0x80 if i % 97 == 13 else b for i, b in enumerate(s.encode()))],  # flipped bytes
    ids=["latin-1 byte", "utf-16", "flipped bytes"],
)
def test_a_file_that_is_not_utf8_is_a_robot_file_error(tmp_path, planar, encode):
    with pytest.raises(RobotFileError, match="not UTF-8 text|not valid TOML"):
        _load(tmp_path, encode(planar))
    with pytest.raises(RobotFileError, match=r"not UTF-8 text .* byte 0xe9 at offset"):
        _load(tmp_path, planar.encode().replace(b"Table 5.1", b"Tabl\xe9 5.1", 1))


def _provenance(planar: str, table: str) -> str:
    return planar[: planar.index("[provenance.sources]")] + table


@pytest.mark.parametrize(
    "edit, match",
    [
        (lambda s: s.replace('type = "dh"', "type = []"), r"\[kinematics\] type must be the string 'dh' or 'urdf', got an array"),
        (lambda s: s.replace('type = "dh"', "type = 1"), r"\[kinematics\] type must be the string"),
        (lambda s: _provenance(s, '[provenance]\nsources = "1.0"\n'), r"\[provenance\] sources must be a table .* string '1.0'"),
        (lambda s: _provenance(s, "[provenance]\nsources = true\n"), r"\[provenance\] sources must be a table .* boolean"),
        (lambda s: _provenance(s, '[provenance.assumptions]\n"drive.k" = 3\n'), r"\[provenance.assumptions\] \"drive.k\" must be a string"),
        (lambda s: s.replace('name = "planar2"', "name = []"), r"\[robot\] name must be a string"),
        (lambda s: s.replace("gear_ratio = [145.0, 137.0]", 'gear_ratio = ["145.0", 137.0]'), r"\[drive\] gear_ratio is not numeric: it holds a string"),
        (lambda s: s.replace("gear_ratio = [145.0, 137.0]", "gear_ratio = [true, 137.0]"), r"\[drive\] gear_ratio is not numeric: it holds a boolean"),
        (lambda s: s.replace("gear_ratio = [145.0, 137.0]", "gear_ratio = [1" + "0" * 400 + ", 137.0]"), r"\[drive\] gear_ratio is not numeric"),
        (lambda s: s.replace("gear_ratio = [145.0, 137.0]", "gear_ratio = [inf, 137.0]"), r"\[drive\] gear_ratio has non-finite"),
    ],
)
def test_wrong_types_name_the_key(tmp_path, planar, edit, match):
    text = edit(planar)
    assert text != planar
    with pytest.raises(RobotFileError, match=match):
        _load(tmp_path, text)


@pytest.mark.parametrize(
    "old, new, key",
    [("d = [0.0, 0.0]", "d = [1e300, 0.0]", r"\[kinematics\] d\[0\] = 1e\+300 m"),
     ("a = [0.72, 1.2]", "a = [0.72, 1e300]", r"\[kinematics\] a\[1\] = 1e\+300 m"),
     ("gear_ratio = [145.0, 137.0]", "gear_ratio = [1e300, 137.0]", r"\[drive\] gear_ratio\[0\] = 1e\+300 is beyond"),
     ("gear_ratio = [145.0, 137.0]", "gear_ratio = [1e-300, 137.0]", r"\[drive\] gear_ratio\[0\] = 1e-300 is below"),
     ("mass = [10.0, 21.0]", "mass = [10.0, 1e30]", r"\[links\] mass\[1\] = 1e\+30 kg"),
     ("stiffness = [163060.0, 52768.0]", "stiffness = [163060.0, 1e200]", r"\[drive\] stiffness\[1\]"),
     ("motor_inertia = [0.909e-3, 0.169e-3]", "motor_inertia = [1e-320, 0.169e-3]", r"\[drive\] motor_inertia\[0\] = .* below"),
     ("horizontal = [0.0, 0.0]", "horizontal = [0.0, -1e300]", r"\[configurations\] horizontal\[1\]"),
     ("gravity = [0.0, -9.81, 0.0]", "gravity = [0.0, -1e300, 0.0]", r"\[robot\] gravity\[1\]")],
)
def test_overflowing_numbers_are_rejected_at_load_naming_the_key(tmp_path, planar, old, new, key):
    assert old in planar
    with pytest.raises(RobotFileError, match=key + ".*physically sensible"):
        _load(tmp_path, planar.replace(old, new, 1))


def test_the_bounds_admit_the_bundled_robots_and_keep_the_dynamics_finite(tmp_path, planar):
    """Every bundled robot is well inside the bounds; a file at the bounds' extremes (1 km links, 1e6 kg,
    1e5:1 gears, ...) still gives a finite rigid model (5.1) at the speed limits."""
    for name in pitom.robot.bundled_robots():
        r = pitom.load_robot(name)
        for field, (hi, lo, _) in _BOUNDS.items():
            section, _, key = field.partition(".")
            if section == "drive":
                v = getattr(r.drive, key)
                assert np.abs(v).max() <= hi and (lo is None or v.min() >= lo)
    big = (planar.replace("a = [0.72, 1.2]", "a = [1e3, 1e3]")
           .replace("mass = [10.0, 21.0]", "mass = [1e6, 1e6]")
           .replace("com = [[-0.36, 0.0, 0.0], [-0.6, 0.0, 0.0]]", "com = [[-1e3, 0.0, 0.0], [-1e3, 0.0, 0.0]]")
           .replace("gear_ratio = [145.0, 137.0]", "gear_ratio = [1e5, 1e-3]")
           .replace("motor_inertia = [0.909e-3, 0.169e-3]", "motor_inertia = [1e3, 1e3]")
           .replace("motor_speed_max = [314.16, 314.16]", "motor_speed_max = [1e6, 1e6]")
           .replace("motor_torque_max = [3.5, 1.8]", "motor_torque_max = [1e6, 1e6]"))
    r = _load(tmp_path, big)
    q = r.configuration("home")
    assert np.all(np.isfinite(r.inverse_dynamics(q, r.limits.qd_max, 1e3 * r.limits.qd_max)))
    assert np.all(np.isfinite(r.mass_matrix(q)))


def test_a_urdf_whose_numbers_overflow_the_dynamics_is_refused(tmp_path):
    """A URDF brings its own numbers: the finite-dynamics check at load catches them."""
    shutil.copy(DATA / "planar2_urdf.toml", tmp_path / "r.toml")
    urdf = (DATA / "planar2.urdf").read_text()
    assert '<mass value="21"/>' in urdf
    (tmp_path / "planar2.urdf").write_text(urdf.replace('<mass value="21"/>', '<mass value="1e308"/>'))
    with pytest.raises(RobotFileError, match=r"is not finite at the middle of the joint range"):
        pitom.load_robot(tmp_path / "r.toml")


def test_every_error_above_is_a_pitom_error():
    assert issubclass(RobotFileError, PitomError)
