"""Review 11 (of lat3): a move after a MoveL/MoveC starts at the previous path's own end pose, not at the previous
target itself. A target rotation is accepted up to |RᵀR − I| = 1e-9 (pitom.robot.ik._check_pose); the path to it
ends at its geodesic end Exp(r) R0 (orthonormal), so the IK of the unprojected target at the next path's start
differed from the previous path's q_end — a jump in q at the fine point of up to 2e-8 rad near a wrist singularity
(seed 0 below; the continuity contract is |Δq| ≤ 1e-9)."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.motion import MoveC, MoveL, plan_motion

from motion_support import offset, robot, switch_jumps


def _skewed(X, seed, size=9e-10):
    """X with its rotation off orthonormal by ``size`` (|RᵀR − I| ≈ size: still accepted as a pose)."""
    rng = np.random.default_rng(seed)
    E = rng.normal(size=(3, 3))
    E = E + E.T
    E *= size / np.abs(E).max()
    Y = X.copy()
    Y[:3, :3] = X[:3, :3] @ (np.eye(3) + 0.5 * E)
    return Y


@pytest.mark.parametrize("seed", [0, 3])
@pytest.mark.parametrize("first", ["line", "arc"])
def test_no_jump_at_a_fine_point_after_a_target_of_accepted_rounding(seed, first):
    r = robot("puma560")
    q = np.array(r.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.3, 0.0, 0.1])
    q[4] = 0.05  # near the wrist singularity (the jump grows as 1/sin q5)
    X = r.fk(q)
    X1 = _skewed(offset(X, [0.03, 0.0, 0.0]), seed)
    orth = np.abs(X1[:3, :3].T @ X1[:3, :3] - np.eye(3)).max()
    assert 5e-10 < orth <= 1e-9  # (an accepted pose)
    to = MoveL(X1, 0.3, zone=0.0) if first == "line" else MoveC(offset(X, [0.015, 0.004, 0.0])[:3, 3], X1, 0.3)
    tr = plan_motion(r, q, [to, MoveL(offset(X1, [0.0, 0.03, 0.0]), 0.3, zone=0.0)])
    dq, dqd = switch_jumps(tr)
    assert dq <= 1e-9 and dqd <= 1e-9
