"""Shared fixtures of the planner tests."""

from __future__ import annotations

import pytest

import pitom


@pytest.fixture(scope="session")
def planar2():
    return pitom.load_robot("planar2")


@pytest.fixture(scope="session")
def planar2_vertical():
    """planar2 with gravity in the plane of motion (the bundled planar2 is horizontal, G = 0): the arm the
    planner's gravity cases, hand-made region cases and recorded plans were found on."""
    return pitom.load_robot("planar2-vertical")


@pytest.fixture(scope="session")
def puma560():
    return pitom.load_robot("puma560")
