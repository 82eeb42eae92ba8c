"""Shared fixtures of the planner tests."""

from __future__ import annotations

import pytest

import pitom


@pytest.fixture(scope="session")
def planar2():
    return pitom.load_robot("planar2")


@pytest.fixture(scope="session")
def puma560():
    return pitom.load_robot("puma560")
