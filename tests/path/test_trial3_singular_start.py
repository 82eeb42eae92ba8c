"""A Cartesian move whose start pose is singular says so (user trial 3, F15: heavy6's named poses all have q5 = 0, the
wrist singularity, and a MoveL program from `home` failed at s = 0 with "move the path away from it", which cannot
be done for a path that starts there)."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.errors import MotionError


@pytest.fixture(scope="module")
def heavy6():
    return pitom.load_robot("heavy6")


def _line_from(r, q):
    X = r.fk(q)
    X1 = X.copy()
    X1[:3, 3] += [0.1, 0.1, -0.1]
    return [pitom.MoveL(X1, 0.5)]


def test_a_singular_start_pose_advises_a_joint_move_first(heavy6):
    q = heavy6.configuration("home")
    with pytest.raises(MotionError, match=r"at s = 0: within .* of a singularity \(wrist singularity.*the path starts "
                                          r"there: its start pose itself is singular; move off it first with a joint "
                                          r"move"):
        pitom.plan_motion(heavy6, q, _line_from(heavy6, q))


def test_the_advised_joint_move_first_plans(heavy6):
    q = heavy6.configuration("home")
    off = q + np.array([0.0, 0.0, 0.0, 0.0, 0.5, 0.0])
    tr = pitom.plan_motion(heavy6, q, [pitom.MoveJ(off)] + _line_from(heavy6, off))
    assert tr.duration > 0 and [s.kind for s in tr.segments] == ["joint", "line"]
