"""Inverse kinematics: OPW fit against the DH tables, round trips on every branch, planar 2R, DLS."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

import pitom
from pitom.errors import PathError
from pitom.robot import ik as IK


def _dh(name):
    path = Path(pitom.robot.loader.LIBRARY) / f"{name}.toml"
    with open(path, "rb") as fh:
        return tomllib.load(fh)["kinematics"]


def test_opw_parameters_match_the_dh_tables(robots):
    # puma560: c1 = d1, c2 = a2, c3 = d4, |b| = d3 (shoulder lateral offset), |a2_opw| = a3, a1 = 0, c4 = d6
    kin = _dh("puma560")
    p = IK.opw_parameters(robots["puma560"])
    assert p.c1 == pytest.approx(kin["d"][0], abs=1e-12)
    assert p.c2 == pytest.approx(kin["a"][1], abs=1e-12)
    assert p.c3 == pytest.approx(kin["d"][3], abs=1e-12)
    assert abs(p.b) == pytest.approx(kin["d"][2], abs=1e-12)
    assert abs(p.a2) == pytest.approx(kin["a"][2], abs=1e-12)
    assert p.a1 == pytest.approx(0.0, abs=1e-12) and p.c4 == pytest.approx(kin["d"][5], abs=1e-12)
    # heavy6: a1 = a1_DH, c1 = d1, c2 = a2_DH, c3 = d4, |a2_opw| = a3_DH, b = 0, c4 = d6
    kin = _dh("heavy6")
    p = IK.opw_parameters(robots["heavy6"])
    assert (p.a1, p.c1, p.c2, p.c3, p.c4) == pytest.approx(
        (kin["a"][0], kin["d"][0], kin["a"][1], kin["d"][3], kin["d"][5]), abs=1e-12
    )
    assert abs(p.a2) == pytest.approx(kin["a"][2], abs=1e-12) and p.b == pytest.approx(0.0, abs=1e-12)
    assert set(np.abs(p.sign)) == {1.0}


@pytest.mark.parametrize("name", ["puma560", "heavy6"])
def test_opw_canonical_forward_map_equals_pinocchio(robots, name):
    robot = robots[name]
    solver = IK.solver_for(robot)
    assert solver.kind == "opw"
    Q = np.random.default_rng(7).uniform(-np.pi, np.pi, size=(50, 6))
    assert np.abs(solver.fk_theta(solver.theta_of(Q)) - robot.fk(Q)).max() < 1e-12


@pytest.mark.parametrize("name", ["puma560", "heavy6", "planar2"])
def test_round_trip_every_branch(robots, name):
    robot = robots[name]
    rng = np.random.default_rng(11)
    rows = list(IK.solver_for(robot).task_rows)
    n_branches = []
    for _ in range(60):
        q = rng.uniform(robot.limits.q_min, robot.limits.q_max)
        X = robot.fk(q)
        sol = IK.ik_solutions(robot, X, within_limits=False)
        n_branches.append(len(sol.branch))
        for qb in sol.q:
            err = IK.pose_error(X, robot.fk(qb))[rows]
            assert np.abs(err[:3]).max() <= 1e-9  # m
            assert np.abs(err[3:]).max() <= 1e-9 if len(rows) == 6 else True  # rad
        # the branch of the drawn configuration is among them and reproduces q (mod 2π)
        b = IK.branch_of(robot, q)
        k = list(sol.branch).index(b)
        assert np.abs(IK._wrap(sol.q[k] - q)).max() < 1e-8
        # ik picks the branch closest to q_near
        assert np.abs(IK.ik(robot, X, q) - q).max() < 1e-8
        # distinct branches are distinct configurations
        d = np.abs(IK._wrap(sol.q[:, None] - sol.q[None])).max(-1)
        assert np.all(d[~np.eye(len(sol.q), dtype=bool)] > 1e-6)
    expected = {"puma560": 8, "heavy6": 8, "planar2": 2}[name]
    assert max(n_branches) == expected


def test_planar2_closed_form_against_textbook(robots):
    robot = robots["planar2"]
    l1, l2 = 0.72, 1.2
    rng = np.random.default_rng(5)
    for _ in range(20):
        q = rng.uniform(-2.5, 2.5, 2)
        x, y = l1 * np.cos(q[0]) + l2 * np.cos(q[0] + q[1]), l1 * np.sin(q[0]) + l2 * np.sin(q[0] + q[1])
        c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2 * l1 * l2)
        ref = []
        for s2 in (np.sqrt(1 - c2 * c2), -np.sqrt(1 - c2 * c2)):
            t2 = np.arctan2(s2, c2)
            ref.append([np.arctan2(y, x) - np.arctan2(l2 * s2, l1 + l2 * c2), t2])
        got = IK.ik_all(robot, np.array([x, y, 0.0]), within_limits=False)
        assert np.abs(IK._wrap(got - np.array(ref))).max() < 1e-12


def test_dls_agrees_with_analytic(robots):
    robot = robots["puma560"]
    rng = np.random.default_rng(3)
    for _ in range(10):
        q = rng.uniform(robot.limits.q_min, robot.limits.q_max) * 0.8
        X = robot.fk(q)
        q_dls = IK.ik(robot, X, q + 0.05 * rng.standard_normal(6), method=IK.IKMethod.DLS)
        assert np.abs(q_dls - q).max() < 1e-9


def _non_opw_robot(tmp_path):
    """heavy6 with a 0.05 m offset between the wrist axes: not spherical, so only DLS applies."""
    src = (Path(pitom.robot.loader.LIBRARY) / "heavy6.toml").read_text()
    src = src.replace("d = [0.675, 0.0, 0.0, 1.2, 0.0, 0.215]", "d = [0.675, 0.0, 0.0, 1.2, 0.05, 0.215]")
    path = tmp_path / "offset_wrist.toml"
    path.write_text(src)
    return pitom.load_robot(path)


def test_dls_fallback_for_a_non_opw_robot(tmp_path):
    robot = _non_opw_robot(tmp_path)
    assert IK.solver_for(robot).kind == "dls"
    with pytest.raises(PathError, match="DLS"):
        IK.ik(robot, robot.fk(np.zeros(6)), np.zeros(6), method=IK.IKMethod.ANALYTIC)
    rng = np.random.default_rng(9)
    for _ in range(5):
        q = rng.uniform(-1.0, 1.0, 6)
        X = robot.fk(q)
        q_sol = IK.ik(robot, X, q + 0.1 * rng.standard_normal(6))
        err = IK.pose_error(X, robot.fk(q_sol))
        assert np.abs(err).max() <= 1e-9
    sols = IK.ik_all(robot, X)
    assert len(sols) >= 1
    for qs in sols:
        assert np.abs(IK.pose_error(X, robot.fk(qs))).max() <= 1e-9


def test_rotation_log_exp_inverse_including_near_pi():
    rng = np.random.default_rng(0)
    r = rng.standard_normal((200, 3))
    r *= (rng.uniform(0, np.pi - 1e-9, 200) / np.linalg.norm(r, axis=1))[:, None]
    r[:5] *= 1e-9  # tiny rotations
    assert np.abs(IK.rotation_log(IK.rotation_exp(r)) - r).max() < 1e-7
    R = IK.rotation_exp(r)
    assert np.abs(IK.rotation_exp(IK.rotation_log(R)) - R).max() < 1e-12


def test_bad_poses_raise_typed_errors(robots):
    robot = robots["puma560"]
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 0.5]
    with pytest.raises(PathError, match="unreachable.*move the target"):
        IK.ik(robot, far, np.zeros(6))
    with pytest.raises(PathError, match="non-finite"):
        IK.ik_all(robot, np.full((4, 4), np.nan))
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(PathError, match="not a proper rotation"):
        IK.ik_all(robot, bad)
    with pytest.raises(PathError, match="shape"):
        IK.ik(robot, np.eye(4), np.zeros(5))
    with pytest.raises(PathError, match="off the robot's plane|unreachable"):
        IK.ik_all(robots["planar2"], np.array([0.5, 0.5, 0.3]))


def test_urdf_planar_robot_gets_the_closed_form():
    """The solvers read the joint axes off the model, so a URDF planar arm is recognised too."""
    robot = pitom.load_robot(Path(__file__).parents[1] / "data" / "planar2_urdf.toml")
    assert IK.solver_for(robot).kind == "planar2r"
    q = np.array([0.3, -1.0])
    X = robot.fk(q)
    sols = IK.ik_all(robot, X)
    assert len(sols) == 2
    for qs in sols:
        assert np.abs(robot.fk(qs)[:2, 3] - X[:2, 3]).max() <= 1e-12
    assert np.abs(IK.ik(robot, X, q) - q).max() < 1e-12


def test_opw_fit_handles_offsets_flipped_axes_and_a_tool(tmp_path):
    """Joint zero offsets, reversed twist signs and a tool off axis 6 change q*, σ, B and E, not
    the solver: the fitted OPW IK still round-trips every branch."""
    src = (Path(pitom.robot.loader.LIBRARY) / "puma560.toml").read_text()
    src = src.replace("offset = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]", "offset = [0.3, -0.2, 0.1, 0.5, -0.4, 0.2]")
    src = src.replace(
        "alpha = [1.5707963267948966, 0.0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, 0.0]",
        "alpha = [-1.5707963267948966, 0.0, 1.5707963267948966, -1.5707963267948966, 1.5707963267948966, 0.0]",
    )
    src += '\n[tool]\nxyz = [0.05, -0.02, 0.12]\nrpy = [0.1, 0.2, 0.3]\n'
    path = tmp_path / "puma_variant.toml"
    path.write_text(src)
    robot = pitom.load_robot(path)
    assert IK.solver_for(robot).kind == "opw"
    rng = np.random.default_rng(2)
    for _ in range(30):
        q = rng.uniform(-np.pi, np.pi, 6)
        X = robot.fk(q)
        sol = IK.ik_solutions(robot, X, within_limits=False)
        assert len(sol.branch) == 8
        for qb in sol.q:
            assert np.abs(IK.pose_error(X, robot.fk(qb))).max() <= 1e-9
        assert np.abs(IK._wrap(IK.ik(robot, X, q, within_limits=False) - q)).max() < 1e-8


# --------------------------------------------------------------------------- wrist singularity θ5 = 0
def _wrist_theta(robot, q):
    s = IK.solver_for(robot)
    return s.theta_of(np.asarray(q, float))


@pytest.mark.parametrize("name", ["puma560", "heavy6"])
def test_ik_round_trip_at_every_named_configuration(robots, name):
    """The named configurations (zero/home/qr/outstretched) include θ5 = 0, where θ4 and θ6 are
    not separately determined; ik(fk(q), q) must reach the pose and return q itself (θ4 kept
    from q_near, θ6 solved from the remaining rotation)."""
    robot = robots[name]
    for label, q in robot.configurations.items():
        X = robot.fk(q)
        q_ik = robot.ik(X, q)
        assert np.abs(IK.pose_error(X, robot.fk(q_ik))).max() <= 1e-9, label
        assert np.abs(q_ik - q).max() <= 1e-9, label
        for qb in IK.ik_all(robot, X, within_limits=False):
            assert np.abs(IK.pose_error(X, robot.fk(qb))).max() <= 1e-9, label


@pytest.mark.parametrize("name", ["puma560", "heavy6"])
@pytest.mark.parametrize("t5", [0.0, 1e-12, 1e-10, 1e-8, -1e-10, np.pi])
def test_ik_at_and_near_the_wrist_singularity(robots, name, t5):
    robot = robots[name]
    solver = IK.solver_for(robot)
    th = np.array([0.2, 0.7, -2.5, 0.4, t5, 0.3]) if name == "puma560" else np.array([0.2, 0.3, -0.4, 0.4, t5, 0.3])
    q = solver.q_of(th)
    X = robot.fk(q)
    sol = IK.ik_solutions(robot, X, within_limits=False)
    assert len(sol.branch) == (8 if name == "puma560" else 4)  # heavy6: the far-shoulder branches miss
    for qb in sol.q:
        assert np.abs(IK.pose_error(X, robot.fk(qb))).max() <= 1e-9
    q_ik = IK.ik(robot, X, q, within_limits=False)
    assert np.abs(IK.pose_error(X, robot.fk(q_ik))).max() <= 1e-9
    # q_near is itself a solution, so the nearest one is q (θ4 taken from q_near at the singularity);
    # near it the pose fixes θ4 − θ6 (θ5 → 0) only to rounding / |sin θ5|, θ4 + θ6 and the rest to 1e-8
    d = IK._wrap(solver.theta_of(q_ik) - th)
    assert np.abs(d[[0, 1, 2, 4]]).max() <= 1e-8
    assert abs(IK._wrap(d[3] + np.cos(t5) * d[5])) <= 1e-8 if abs(np.sin(t5)) < 1e-6 else True
    cond = 1e-8 + (1e-15 / abs(np.sin(t5)) if abs(np.sin(t5)) > 1e-12 else 0.0)
    assert max(abs(d[3]), abs(d[5])) <= cond
    # at the singularity θ4 + θ6 (θ5 = 0) or θ4 − θ6 (θ5 = π) is what the pose fixes: a q_near with
    # another θ4 gets that θ4 back and a θ6 that keeps the pose
    if abs(np.sin(t5)) < 1e-12:
        q_near = solver.q_of(th + np.array([0, 0, 0, 0.7, 0, 0]))
        q2 = IK.ik(robot, X, q_near, within_limits=False)
        assert np.abs(IK.pose_error(X, robot.fk(q2))).max() <= 1e-9
        th2 = solver.theta_of(q2)
        assert abs(IK._wrap(th2[3] - (th[3] + 0.7))) <= 1e-12
        combo = th2[3] + th2[5] if np.cos(t5) > 0 else th2[3] - th2[5]
        ref = th[3] + th[5] if np.cos(t5) > 0 else th[3] - th[5]
        assert abs(IK._wrap(combo - ref)) <= 1e-9


def test_ik_raises_when_a_returned_solution_misses_the_pose(robots, monkeypatch):
    """Every solution is verified by fk; a solver result that misses the pose raises, never returns."""
    robot = robots["puma560"]
    q = np.array([0.2, 0.7, -2.5, 0.4, 0.8, 0.3])
    X = robot.fk(q)
    solver = IK.solver_for(robot)
    good = solver.solve

    def corrupted(T, q_ref=None):
        out, valid, why = good(T, q_ref)
        out = out.copy()
        out[..., 5] += 1e-6  # joint 6 off by 1 µrad on every branch
        return out, valid, why

    monkeypatch.setattr(solver, "solve", corrupted)
    good_lists = solver._solve_lists  # the plain-float core ik uses for OPW arms

    def corrupted_lists(T, t4_ref, w_ref, branches):
        q, why = good_lists(T, t4_ref, w_ref, branches)
        return [[*row[:5], row[5] + 1e-6] for row in q], why

    monkeypatch.setattr(solver, "_solve_lists", corrupted_lists)
    with pytest.raises(PathError, match="residual"):
        IK.ik(robot, X, q)
    with pytest.raises(PathError, match="residual"):
        IK.ik_solutions(robot, X)


def test_a_dls_solver_does_not_keep_its_robot_alive(tmp_path):
    """The solver cache is keyed weakly by the robot; a DLS solver that held its robot strongly kept every robot it
    was built for alive (found by task pathc): the robot goes when its last user does, and its cache entry with it."""
    import gc
    import weakref

    robot = _non_opw_robot(tmp_path)
    solver = IK.solver_for(robot)
    assert solver.kind == "dls"
    q = np.array([0.1, -0.2, 0.3, 0.2, 0.4, -0.1])
    q_sol = IK.ik(robot, robot.fk(q), q + 0.05)  # the solver still works through its weak reference
    assert np.abs(IK.pose_error(robot.fk(q), robot.fk(q_sol))).max() <= 1e-9
    n_before = len(IK._SOLVERS)
    ref = weakref.ref(robot)
    del robot, solver
    gc.collect()
    assert ref() is None
    assert len(IK._SOLVERS) == n_before - 1
