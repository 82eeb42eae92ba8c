"""The path-layer pieces motion relies on: lazy reachability checks, parts from the parent's grid,
the joint-space cut rule, closed-form Cartesian cuts."""

import numpy as np
import pytest

from pitom.errors import MotionError, PathError
from pitom.motion import Executor, plan_motion
from pitom.path import CartesianLine, CartesianSegment, JointLine, blend_transition

from motion_support import offset, robot, thesis_jll


def _line(lazy):
    r = robot("puma560")
    q0 = np.array(r.configurations["qn"]) + np.array([0.0, -0.4, 0.5, 0.0, 0.3, 0.0])
    X0 = r.fk(q0)
    return r, CartesianLine(r, X0, offset(X0, [0.1, 0.05, 0.0]), q0, lazy_check=lazy)


def test_lazy_segment_evaluates_as_the_full_one_and_checks_later():
    r, full = _line(False)
    _, lazy = _line(True)
    assert full.dense_checked and not lazy.dense_checked
    s = np.linspace(0.0, 1.0, 301)
    before = lazy.evaluate(s)
    for a, b in zip(full.evaluate(s), before):
        assert np.abs(a - b).max() <= 1e-12
    part = lazy.sub(0.2, 0.7)
    assert not part.dense_checked
    part.check_dense()  # a part is checked by checking its whole
    assert part.dense_checked and lazy.dense_checked
    for a, b in zip(before, lazy.evaluate(s)):
        assert np.array_equal(a, b)  # the check leaves every evaluation as it was
    with pytest.raises(PathError, match="lazy_check must be True or False"):
        CartesianLine(r, r.fk(full.q_start), r.fk(full.q_end), full.q_start, lazy_check="yes")


def test_part_from_the_parent_grid_is_the_parent_reparameterized():
    _, seg = _line(True)
    s0, s1 = 0.15, 0.8
    part = seg.sub(s0, s1)
    u = np.linspace(0.0, 1.0, 41)
    q, dq, ddq = part.evaluate(u)
    qp, dqp, ddqp = seg.evaluate(s0 + u * (s1 - s0))
    assert np.abs(q - qp).max() <= 1e-12
    assert np.abs(dq - dqp * (s1 - s0)).max() <= 1e-10 * np.abs(dqp).max()
    assert np.abs(ddq - ddqp * (s1 - s0) ** 2).max() <= 1e-9 * max(1.0, np.abs(ddqp).max())


def test_joint_fraction_cut_and_closed_form_line_cut():
    r = robot("puma560")
    q0 = np.array(r.configurations["qn"]) + np.array([0.0, -0.4, 0.5, 0.0, 0.3, 0.0])
    q1 = q0 + np.array([0.2, 0.1, -0.1, 0.0, 0.1, 0.0])
    ja = JointLine(q0, q1, robot=r)
    X1 = r.fk(q1)
    lb = CartesianLine(r, X1, offset(X1, [0.1, 0.0, 0.0]), q1)
    rho = 0.02
    trans, rep = blend_transition(ja, lb, rho, robot=r, joint_cut="fraction")
    chord = np.linalg.norm(r.fk(q1)[:3, 3] - r.fk(q0)[:3, 3])
    assert rep.s_cut_a == pytest.approx(1.0 - rho / chord, rel=1e-14)
    assert rep.s_cut_b == pytest.approx(rho / 0.1, rel=1e-12)
    # the Cartesian cut is on the sphere of radius ρ about the corner
    p_cut = lb.pose(rep.s_cut_b)[:3, 3]
    assert np.linalg.norm(p_cut - X1[:3, 3]) == pytest.approx(rho, rel=1e-12)
    # the transition starts and ends on the segments, tangent (5.30)
    qa, dqa, _ = ja.evaluate(rep.s_cut_a)
    qc, dqc, _ = trans.evaluate(0.0)
    assert np.abs(qa - qc).max() <= 1e-12
    assert np.linalg.norm(dqa / np.linalg.norm(dqa) - dqc / np.linalg.norm(dqc)) <= 1e-12
    with pytest.raises(PathError, match="joint_cut"):
        blend_transition(ja, lb, rho, robot=r, joint_cut="sphere")


def _cartesian_paths(traj):
    return [s.path for s in traj.segments if isinstance(s.path, CartesianSegment)]


def test_plan_motion_and_the_executor_run_every_dense_check():
    r, q0, moves = thesis_jll(0.5)
    tr = plan_motion(r, q0, moves)
    paths = _cartesian_paths(tr)
    assert paths and all(p.dense_checked for p in paths)
    ex = Executor(r, q0)
    for mv in moves:
        ex.submit(mv)
    assert not all(p.dense_checked for p in _cartesian_paths(ex.trajectory()))
    while not ex.done:
        ex.step()
    assert all(p.dense_checked for p in _cartesian_paths(ex.trajectory()))


def test_a_failing_dense_check_is_a_motion_error_naming_the_move(monkeypatch):
    r, q0, moves = thesis_jll(0.5)

    def fail(self):
        raise PathError(f"{self._name} at s = 0.4: the path leaves the workspace (test)")

    monkeypatch.setattr(CartesianSegment, "check_dense", fail)
    with pytest.raises(MotionError, match=r'move 1 \("L p2"\): the path fails the dense reachability check'):
        plan_motion(r, q0, moves)
    # the Executor stops before the failing path itself (tests/motion/test_motion_online.py) and raises
    # only where the robot is already on it: here a path re-queued for its check while the robot runs it
    monkeypatch.undo()
    ex = Executor(r, q0)
    ex.submit(moves[0])
    ex.submit(moves[1])
    line = ex._planner.moves[1].raw
    while not any(s.kind == "line" and s.t_start < ex.t for s in ex.trajectory().segments):
        ex.step()
    monkeypatch.setattr(CartesianSegment, "check_dense", fail)
    ex._planner.pending.append((line, 1))
    with pytest.raises(MotionError, match=r'move 1 \("L p2"\): the path fails the dense reachability'):
        ex.step()
