"""Design inputs the review of task ctl found (review22 F9, F14): absurdly large bandwidths raised an untyped
OverflowError ((a·w) ** 2 on Python floats) before the gains' finite check; FSPC took joints=[True] as joint 1 and
[1, 1] as [1]."""

import numpy as np
import pytest

import pitom
from pitom.control import FSPC, CascadedPDGains, CompositeGains, FullStateGains, SPCGains
from pitom.errors import ControlDesignError


@pytest.fixture(scope="module")
def planar2():
    return pitom.load_robot("planar2")


@pytest.mark.parametrize("make", [
    lambda r, q: FullStateGains.by_bandwidth(r, q, 1e200),
    lambda r, q: FullStateGains.by_bandwidth(r, q, 5.0, a=1e200),
    lambda r, q: SPCGains.design(1e200),
    lambda r, q: SPCGains.design(5.0, a=1e200),
    lambda r, q: CompositeGains.design(r, q, 1e200),
])
def test_overflowing_designs_are_control_design_errors(planar2, make):
    with pytest.raises(ControlDesignError):
        make(planar2, np.asarray(planar2.configuration("home")))


@pytest.mark.parametrize("joints", [[True], [1, 1], ["1"], "01", [0.5]])
def test_fspc_joints_are_distinct_integer_indices(planar2, joints):
    q = np.asarray(planar2.configuration("home"))
    with pytest.raises(ControlDesignError, match="joints"):
        FSPC(planar2, SPCGains.design(5.0), joints=joints, pd_gains=CascadedPDGains.by_bandwidth(planar2, q))
    ok = FSPC(planar2, SPCGains.design(5.0), joints=[np.int64(1)], pd_gains=CascadedPDGains.by_bandwidth(planar2, q))
    assert ok.joints.tolist() == [1]


def test_overflowing_pd_and_observer_gains_are_refused(planar2):
    from pitom.control import LinkObserver

    q = np.asarray(planar2.configuration("home"))
    with pytest.raises(ControlDesignError, match="kv"):
        CascadedPDGains.by_bandwidth(planar2, q, velocity_bandwidth=1e308, position_bandwidth=1.0)
    with pytest.raises(ControlDesignError, match="h2"):
        LinkObserver(planar2, bandwidth=1e200)


def test_fspc_takes_one_joint_as_a_scalar(planar2):
    q = np.asarray(planar2.configuration("home"))
    f = FSPC(planar2, SPCGains.design(5.0), joints=1, pd_gains=CascadedPDGains.by_bandwidth(planar2, q))
    assert f.joints.tolist() == [1]
