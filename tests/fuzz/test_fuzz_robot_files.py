"""Fuzz property of load_robot (issue 10, item 4): a mutated robot file loads as a usable Robot or raises
a PitomError, nothing else, in less than a second. A loaded robot's rigid model is finite at every
configuration it names (out-of-range numbers are refused at load, not met later as NaN)."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from hypothesis import given

import pitom
from pitom.robot import Robot

from fuzz_support import DATA, FAST, SLOW, fuzz_settings, mutate_urdf, robot_files, urdf_numbers, within_contract


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("fuzz_robot_files")
    shutil.copy(DATA / "planar2.urdf", d / "planar2.urdf")  # the URDF the planar2_urdf file names
    return d


def _check_robot_file(folder, drawn):
    name, data, _ = drawn
    path = folder / "r.toml"
    path.write_bytes(data)
    robot, err = within_contract(pitom.load_robot, path)
    if err is not None:
        assert str(path) in str(err) or "load_robot" in str(err)  # the message names the file
        return
    assert isinstance(robot, Robot) and robot.dof in (2, 6)
    lim = robot.limits
    assert np.all(lim.q_min < lim.q_max) and np.all(lim.qd_max > 0) and np.all(lim.tau_max > 0)
    for q in [0.5 * (lim.q_min + lim.q_max), *robot.configurations.values()]:
        assert np.all(np.isfinite(robot.inverse_dynamics(q, lim.qd_max, lim.qd_max)))


@fuzz_settings(FAST)
@given(drawn=robot_files())
def test_mutated_robot_files_load_or_raise_a_pitom_error(folder, drawn):
    _check_robot_file(folder, drawn)


@pytest.mark.slow
@fuzz_settings(SLOW)
@given(drawn=robot_files())
def test_mutated_robot_files_load_or_raise_a_pitom_error_long(folder, drawn):
    _check_robot_file(folder, drawn)


def _check_urdf(folder, edits):
    (folder / "planar2.urdf").write_text(mutate_urdf(edits))
    shutil.copy(DATA / "planar2_urdf.toml", folder / "u.toml")
    try:
        robot, err = within_contract(pitom.load_robot, folder / "u.toml")
    finally:
        shutil.copy(DATA / "planar2.urdf", folder / "planar2.urdf")
    if robot is not None:
        q = robot.configuration("home") if "home" in robot.configurations else np.zeros(robot.dof)
        assert np.all(np.isfinite(robot.inverse_dynamics(q, robot.limits.qd_max, robot.limits.qd_max)))


@fuzz_settings(FAST // 2)
@given(edits=urdf_numbers)
def test_urdf_with_extreme_numbers_loads_or_raises_a_pitom_error(folder, edits):
    _check_urdf(folder, edits)


@pytest.mark.slow
@fuzz_settings(SLOW // 4)
@given(edits=urdf_numbers)
def test_urdf_with_extreme_numbers_loads_or_raises_a_pitom_error_long(folder, edits):
    _check_urdf(folder, edits)


@pytest.mark.parametrize("arg", [None, 123, b"planar2", ["planar2"], "x" * 5000, 1.5, ("planar2",)])
def test_load_robot_arguments_within_contract(arg):
    robot, err = within_contract(pitom.load_robot, arg)
    assert robot is None and "name_or_path" in str(err)
