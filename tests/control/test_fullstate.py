"""Decentralized full-state feedback (4.39)–(4.43): pole placement of the re-derived (4.42)."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.control.fullstate import FullStateFeedback, FullStateGains
from pitom.errors import ControlDesignError

from control_support import closed_loop_matrix, match_roots, without_gravity


@pytest.mark.parametrize("bw, a", [(4.0, 2.5), (7.0, 3.0)])
def test_one_joint_poles_are_placed(joint1, bw, a):
    g = FullStateGains.by_bandwidth(joint1, [0.0], bw, 0.7, a)
    w = 2 * np.pi * bw
    target = np.polymul([1, 1.4 * w, w * w], [1, 1.4 * a * w, (a * w) ** 2])
    np.testing.assert_allclose(g.characteristic(joint1, [0.0])[0], target, rtol=1e-12)
    A, resid = closed_loop_matrix(joint1, FullStateFeedback(joint1, g, friction=False), [0.0])
    assert resid < 1e-6
    assert match_roots(np.linalg.eigvals(A), np.roots(target), 1) < 1e-5


def test_coupled_arm_is_only_approximately_placed(planar2):
    """Decentralized on planar2 (J_r = M_r,jj): stable, but the inertia coupling moves the poles —
    measured, by more than 1e-3 relative — the limitation Section 4.2.2 names."""
    robot = without_gravity(planar2)
    q0 = robot.configuration("home")
    g = FullStateGains.by_bandwidth(robot, q0, 5.0, 0.7, 2.5)
    A, _ = closed_loop_matrix(robot, FullStateFeedback(robot, g, friction=False), q0)
    eigs = np.linalg.eigvals(A)
    w = 2 * np.pi * 5.0
    target = np.roots(np.polymul([1, 1.4 * w, w * w], [1, 3.5 * w, (2.5 * w) ** 2]))
    assert eigs.real.max() < 0
    assert match_roots(eigs, target, 2) > 1e-3


def test_bad_polynomial_raises(planar2):
    with pytest.raises(ControlDesignError):
        FullStateGains.by_polynomial(planar2, planar2.configuration("home"), [2.0, 1, 1, 1, 1])
