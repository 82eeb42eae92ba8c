"""A piece the planner refuses reaches the user as the public ``pitom.motion.PieceRefused`` (a MotionError
naming the move, with the move's index, the piece's kind and the planner's error as its cause), not as a private
type (issue 13 notes)."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.errors import MotionError, PlanningError
from pitom.motion import MoveJ, PieceRefused, plan_motion


def test_a_refused_move_is_a_public_piece_refused():
    r = pitom.load_robot("planar2-vertical")  # against gravity: at 0.3 of τ_max gravity alone exceeds the limit
    q0 = np.array([0.0, 1.5707963267948966])
    with pytest.raises(PieceRefused) as info:
        plan_motion(r, q0, [MoveJ(q0 + [0.3, 0.2], 0.5, 0.0)], torque_scale=0.3)
    exc = info.value
    assert type(exc) is pitom.motion.PieceRefused and isinstance(exc, MotionError)
    assert not type(exc).__name__.startswith("_")
    assert (exc.move_index, exc.kind) == (0, "joint")
    assert isinstance(exc.__cause__, PlanningError)
    assert str(exc).startswith("move 0") and "gravity alone exceeds the torque limit" in str(exc)


def test_the_refused_move_is_the_one_named():
    r = pitom.load_robot("planar2-vertical")
    up = np.array([1.5707963267948966, 0.0])  # the arm upright: gravity ≈ 0
    moves = [MoveJ(up + [-0.2, 0.0], 0.5, 0.0), MoveJ(up + [-0.77, 0.0], 0.5, 0.0)]  # then |G_1| ≈ 214 N·m
    assert plan_motion(r, up, moves[:1], torque_scale=0.3).duration > 0
    with pytest.raises(PieceRefused) as info:
        plan_motion(r, up, moves, torque_scale=0.3)
    assert (info.value.move_index, info.value.kind) == (1, "joint")
    assert str(info.value).startswith("move 1")
