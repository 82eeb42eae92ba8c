"""plan_motion with look-ahead: path invariance, continuity, programmed speeds, limits, results, errors."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

import pitom
from pitom.errors import MotionError, PitomError
from pitom.motion import MoveC, MoveJ, MoveL, Trajectory, Wait, plan_motion

from motion_support import j5l_program, max_tcp_speed_ratio, offset, puma_program, robot, switch_jumps, thesis_jll

# the default planner's guaranteed contract on dense samples (PlannerMode.GUARANTEED, docs/planning.md 1.7:
# joint speed ≤ q̇_max to 1e-9, torque ≤ 1.005 τ_max)
PLANNER_SPEED_TOL, PLANNER_TORQUE_TOL = 1.0 + 1e-9, 1.005


@pytest.fixture(scope="module")
def puma_runs():
    return {v: plan_motion(*puma_program(v)) for v in (0.1, 0.5, 1.0)}


def _dense_tcp(traj, dt=1e-4):
    t = np.arange(0.0, traj.duration + dt, dt)
    return traj.tcp(t)


def _distance(points, poly):
    """max distance of points to the polyline through poly (nearest vertices' adjacent segments)."""
    tree = cKDTree(poly)
    _, idx = tree.query(points, k=6)
    worst = 0.0
    for col in range(idx.shape[1]):
        for off in (-1, 0):
            i = np.clip(idx[:, col] + off, 0, len(poly) - 2)
            a, b = poly[i], poly[i + 1]
            d = b - a
            u = np.clip(np.einsum("ij,ij->i", points - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0, 1)
            dist = np.linalg.norm(points - (a + u[:, None] * d), axis=1)
            best = dist if (col == 0 and off == -1) else np.minimum(best, dist)
    worst = float(best.max())
    return worst


def test_path_invariance_at_100_500_1000_mm_s(puma_runs):
    """The same program at three TCP speeds traces the same TCP path: every dense sample of one run
    lies within 1e-6 m of the other run's polyline, both ways."""
    tcp = {v: _dense_tcp(tr) for v, tr in puma_runs.items()}
    for a in tcp:
        for b in tcp:
            if a != b:
                assert _distance(tcp[a], tcp[b]) <= 1e-6, (a, b)
    # the speeds do differ: the fast run is shorter
    assert puma_runs[1.0].duration < puma_runs[0.5].duration < puma_runs[0.1].duration


def test_continuity_at_every_switch(puma_runs):
    for tr in (*puma_runs.values(), plan_motion(*thesis_jll(1.0))):
        dq, dqd = switch_jumps(tr)
        assert dq <= 1e-9 and dqd <= 1e-9, (dq, dqd)
        # and at_time is continuous across the switch times
        for seg in tr.segments[1:]:
            q0, qd0, _ = tr.at_time(seg.t_start)
            q1, qd1, _ = tr.at_time(seg.t_start + 1e-9)
            assert np.abs(q1 - q0).max() < 1e-7 and np.abs(qd1 - qd0).max() < 1e-5


def test_no_stop_inside_the_program_and_a_stop_at_the_end(puma_runs):
    tr = puma_runs[0.5]
    # J2 is a fine point of the last move only; every interior switch moves
    for seg in tr.segments[1:]:
        _, qd, _ = tr.at_time(seg.t_start)
        assert np.linalg.norm(qd) > 1e-3
    q, qd, qdd = tr.at_time(tr.duration)
    assert np.abs(qd).max() == 0.0 and np.abs(qdd).max() == 0.0
    assert np.allclose(q, tr.waypoints[-1], atol=1e-9)


def test_tcp_speed_never_exceeds_the_programmed_speed(puma_runs):
    for v, tr in puma_runs.items():
        _, _, moves = puma_program(v)
        assert max_tcp_speed_ratio(tr, moves, n=200) <= 1.0 + 1e-9
    r, q0, moves = thesis_jll(1.0)
    tr = plan_motion(r, q0, moves)
    assert max_tcp_speed_ratio(tr, moves, n=200) <= 1.0 + 1e-9
    # at 100 mm/s the lines cruise at the programmed speed (the cap binds)
    r, q0, moves = thesis_jll(0.1)
    tr = plan_motion(r, q0, moves)
    ratio = max_tcp_speed_ratio(tr, moves, n=400)
    assert 0.99 <= ratio <= 1.0 + 1e-9


def test_joint_speed_and_torque_on_dense_samples(puma_runs):
    r = robot("puma560")
    for v, tr in puma_runs.items():
        _, _, moves = puma_program(v)
        for seg in tr.segments:
            t = np.linspace(seg.t_start, seg.t_end, 300)
            q, qd, qdd = tr._piece(seg, t)
            frac = min(m.speed if isinstance(m, MoveJ) else 1.0
                       for m in (moves[seg.move_index], moves[min(seg.move_index + 1, len(moves) - 1)]
                                 if seg.kind == "blend" else moves[seg.move_index]))
            assert np.max(np.abs(qd) / (frac * r.limits.qd_max)) <= PLANNER_SPEED_TOL
            moving = np.abs(qd).max(axis=1) > 1e-6
            tau = r.inverse_dynamics(q[moving], qd[moving], qdd[moving])
            assert np.max(np.abs(tau) / r.limits.tau_max) <= PLANNER_TORQUE_TOL


def test_trajectory_result_shapes_and_rest_after_the_end(puma_runs):
    tr = puma_runs[0.5]
    assert isinstance(tr, Trajectory) and tr.duration > 0
    q, qd, qdd = tr.at_time(0.1)
    assert q.shape == qd.shape == qdd.shape == (6,)
    t = np.linspace(0, tr.duration + 1.0, 50)
    q, qd, qdd = tr.at_time(t)
    assert q.shape == (50, 6)
    after = t >= tr.duration
    assert np.all(qd[after] == 0.0) and np.all(q[after] == q[-1])
    assert tr.waypoints.shape == (5, 6) and tr.zones.shape == (5,)
    assert tr.zones[-1] == 0.0 and tr.zones[0] == pytest.approx(0.02)
    kinds = [s.kind for s in tr.segments]
    assert kinds.count("blend") == 4 and "arc" in kinds and "line" in kinds and "joint" in kinds
    times = [(s.t_start, s.t_end) for s in tr.segments]
    assert all(a[1] == b[0] for a, b in zip(times[:-1], times[1:]))
    assert tr.tcp(t).shape == (50, 3)
    q0 = puma_program(0.5)[1]
    assert np.allclose(tr.at_time(0.0)[0], q0, atol=1e-12)
    with pytest.raises(MotionError):
        tr.at_time(-1.0)
    for bad in ("0.1", 1j, 10**400, [0.0, "a"], None, np.array([0.5j]), True):  # each a typed error, not numpy's
        with pytest.raises(MotionError, match="Trajectory.at_time"):
            tr.at_time(bad)
    assert np.array_equal(tr.at_time(np.int64(0))[0], tr.at_time(0.0)[0])  # integer times are times


def test_wait_and_fine_points():
    r = robot("planar2")
    q0 = np.array(r.configurations["start"])
    moves = [MoveJ(q0 + [0.4, 0.2], 1.0, zone=0.05), Wait(0.3), MoveJ(q0 + [0.6, -0.2], 0.5, zone=0.0)]
    tr = plan_motion(r, q0, moves)
    kinds = [s.kind for s in tr.segments]
    assert kinds == ["joint", "wait", "joint"]
    w = tr.segments[1]
    assert w.t_end - w.t_start == pytest.approx(0.3)
    q, qd, _ = tr.at_time(0.5 * (w.t_start + w.t_end))
    assert np.allclose(q, q0 + [0.4, 0.2]) and np.all(qd == 0)


def test_zone_shrunk_is_reported():
    r, q0, moves = thesis_jll(0.5, zone=0.08)  # 100 mm lines: half is 50 mm
    tr = plan_motion(r, q0, moves)
    shrunk = [e for e in tr.events if e.kind == "zone_shrunk"]
    assert shrunk and all(e.detail["used"] < e.detail["requested"] for e in shrunk)
    assert tr.zones[1] == pytest.approx(0.05, rel=1e-9)


def test_typed_errors_name_the_move():
    r, q0, moves = thesis_jll(0.5)
    Xa = r.fk(moves[0].target)
    with pytest.raises(MotionError, match=r'move 1 \("far"\)'):
        plan_motion(r, q0, [moves[0], MoveL(offset(Xa, [5.0, 0, 0]), 0.5, name="far")])
    with pytest.raises(MotionError, match=r'move 0 \("big zone"\).*larger than both'):
        plan_motion(r, q0, [MoveJ(moves[0].target, 1.0, zone=3.0, name="big zone"), moves[1]])
    with pytest.raises(MotionError, match="MoveJ"):
        plan_motion(r, q0, [moves[0], "MoveJ p1"])
    with pytest.raises(MotionError):
        MoveL(Xa, speed=-1.0)
    with pytest.raises(MotionError):
        MoveJ(q0, speed=1.5)
    with pytest.raises(MotionError):
        MoveL(Xa, 0.5, zone=float("nan"))
    with pytest.raises(MotionError):
        plan_motion(r, q0[:3], moves)
    assert issubclass(MotionError, PitomError)


def test_public_names():
    for name in ("MoveJ", "MoveL", "MoveC", "Wait", "plan_motion", "Trajectory", "Executor", "MotionEvent",
                 "TrajectoryReference", "MotionError"):
        assert hasattr(pitom, name)


def _blend_paths_patched(monkeypatch, change):
    """The planner call in pitom.motion.planner (_plan_piece: its planner, path, sd0, sdf, sd_max) replaced: on transition paths (a blend piece's path: a
    CartesianTransition or a joint Bézier) ``change(real, robot, path, sd0, sdf, kw)`` runs instead."""
    import pitom.motion.planner as mp
    from pitom.path import CartesianTransition, JointBezier

    real = mp._plan_piece

    def patched(robot, path, sd0, sdf, **kw):
        if isinstance(path, (CartesianTransition, JointBezier)):
            return change(real, robot, path, sd0, sdf, kw)
        return real(robot, path, sd0, sdf, **kw)

    monkeypatch.setattr(mp, "_plan_piece", patched)


def _at_rest_at_targets(traj, moves, indices):
    """(|q − target|, |q̇|) worst at the times where each move in ``indices`` reaches its target."""
    worst_q = worst_qd = 0.0
    for k in indices:
        seg = [s for s in traj.segments if s.move_index == k and s.kind != "blend"][-1]
        q, qd, _ = traj.at_time(seg.t_end)
        worst_q = max(worst_q, float(np.abs(q - traj.waypoints[k]).max()))
        worst_qd = max(worst_qd, float(np.abs(qd).max()))
    return worst_q, worst_qd


def test_a_refused_transition_becomes_a_reported_fine_point(monkeypatch):
    """Look-ahead: a transition the planner refuses (PlanningError) turns its corner into a fine point
    with a fine_point_fallback event; the neighbours then run to the corner and stop there."""
    def refuse(real, robot, path, sd0, sdf, kw):
        raise pitom.errors.PlanningError("refused (test)")

    _blend_paths_patched(monkeypatch, refuse)
    r, q0, moves = thesis_jll(0.5)
    traj = plan_motion(r, q0, moves)
    fallbacks = [e for e in traj.events if e.kind == "fine_point_fallback"]
    assert sorted(e.move_index for e in fallbacks) == [0, 1]
    assert all("refused the transition" in e.detail["reason"] for e in fallbacks)
    assert [s.kind for s in traj.segments] == ["joint", "line", "line"] and list(traj.zones) == [0.0, 0.0, 0.0]
    dq, dqd = switch_jumps(traj)
    assert dq <= 1e-9 and dqd <= 1e-9
    q_err, qd = _at_rest_at_targets(traj, moves, [0, 1])
    assert q_err <= 1e-9 and qd <= 1e-9


def test_a_junction_crawling_below_the_floor_becomes_a_reported_fine_point(monkeypatch):
    """A junction the plans lower below _JUNCTION_FLOOR of its first request is not crawled through at
    that speed: it becomes a stop (fine_point_fallback naming the junction), and q̇ stays continuous."""
    from pitom.motion.planner import _JUNCTION_FLOOR

    def crawl(real, robot, path, sd0, sdf, kw):  # the transition keeps at most 1e-4 1/s at its ends
        return real(robot, path, min(sd0, 1e-4), min(sdf, 1e-4), **kw)

    _blend_paths_patched(monkeypatch, crawl)
    r, q0, moves = thesis_jll(0.5)
    traj = plan_motion(r, q0, moves)
    floored = [e for e in traj.events if e.kind == "fine_point_fallback"]
    assert floored and all("fell below" in e.detail["reason"] for e in floored)
    assert all(e.detail["lowered_to"] < _JUNCTION_FLOOR * e.detail["requested"] for e in floored)
    dq, dqd = switch_jumps(traj)
    assert dq <= 1e-9 and dqd <= 1e-9
    for seg in traj.segments:  # every junction is either a stop or at least the floor of its request
        _, sd0, _ = seg.plan.at_time(0.0)
        assert float(sd0) == 0.0 or float(sd0) >= 1e-4


@pytest.mark.parametrize("index", [14, 17])
def test_a_junction_lowered_by_both_neighbours_in_turn_is_blended_not_stopped(index):
    """Benchmark 2's seeded J+5L programs 14 and 17 (rng seed 5): a short blend between a line that must
    brake and one that can only accelerate so far lowers its junctions many times in turn, each time for
    real (not a free-boundary crawl). Backing off every such lowering took the junction to 0 at the
    6th (a fine_point_fallback "fell below 0.01 of its request") although a blended trajectory within the
    contracts exists: no stop inside, q and q̇ continuous, joint speed and torque within the planner's
    contract on dense samples, the TCP speed within the programmed one."""
    r = robot("puma560")
    rng = np.random.default_rng(5)
    for _ in range(index + 1):
        q0, moves = j5l_program(rng, r)
    tr = plan_motion(r, q0, moves)
    assert not [e for e in tr.events if e.kind == "fine_point_fallback"]
    assert all(tr.zones[k] > 0.0 for k in range(len(moves) - 1))
    for seg in tr.segments[1:]:  # no stop at any switch (the switch speeds are tens of 1/s, > 1e-3)
        assert np.linalg.norm(tr.at_time(seg.t_start)[1]) > 1e-3
    dq, dqd = switch_jumps(tr)
    assert dq <= 1e-9 and dqd <= 1e-9
    assert max_tcp_speed_ratio(tr, moves, n=40) <= 1.0 + 1e-9
    for seg in tr.segments:
        t = np.linspace(seg.t_start, seg.t_end, 200)
        q, qd, qdd = tr._piece(seg, t)
        assert np.max(np.abs(qd) / r.limits.qd_max) <= PLANNER_SPEED_TOL
        moving = np.abs(qd).max(axis=1) > 1e-6
        tau = r.inverse_dynamics(q[moving], qd[moving], qdd[moving])
        assert np.max(np.abs(tau) / r.limits.tau_max) <= PLANNER_TORQUE_TOL
    q, qd, _ = tr.at_time(tr.duration)
    assert np.abs(qd).max() == 0.0 and np.allclose(q, tr.waypoints[-1], atol=1e-9)


def test_look_ahead_raises_settled_junctions_and_keeps_them_consistent():
    """The look-ahead raise: every junction is met exactly by both neighbours (the (5.32) handover of
    the plans' own end speeds), and the thesis' J–L–L program is faster than with the settled values."""
    import pitom.motion.planner as mp
    from pitom.path import speed_handover

    r, q0, moves = thesis_jll(5.0)
    traj = plan_motion(r, q0, moves)
    segs = traj.segments
    for a, b in zip(segs[:-1], segs[1:]):
        want = speed_handover(a.path, b.path) * a.plan.sdf
        assert abs(b.plan.sd0 - want) <= 1e-9 * max(1.0, want)
    saved = mp._RAISE_STEPS
    try:
        mp._RAISE_STEPS = 0
        settled = plan_motion(r, q0, moves)
    finally:
        mp._RAISE_STEPS = saved
    assert traj.duration < settled.duration


@pytest.mark.parametrize("d", [2e-12, 1e-11, 5e-10])
def test_a_move_below_the_floor_is_a_reported_empty_move_and_the_program_goes_on(d):
    """A target within the floor of the previous one (MoveJ: 1e-9 rad; MoveL: the path stage's 1e-9) is an
    empty move, not a refusal of the whole program (below ~1e-11 rad the planner cannot bound s̈ (5.8), a
    Cartesian segment below 1e-9 is a ZeroLengthPathError); the robot stays at the previous target, the
    event states the offset, and the next move runs from there."""
    r, q0, moves = thesis_jll(0.5)
    X0 = r.fk(q0)
    for tiny in (MoveJ(q0 + d, 0.5), MoveL(offset(X0, [d, 0, 0]), 0.5)):
        traj = plan_motion(r, q0, [tiny, moves[0]])
        (ev,) = [e for e in traj.events if e.kind == "empty_move"]
        assert ev.move_index == 0
        if isinstance(tiny, MoveJ):
            assert ev.detail["joint_offset_rad"] == pytest.approx(d, rel=1e-6)
        else:
            assert ev.detail["tcp_offset_m"] == pytest.approx(d, rel=1e-3)
        alone = plan_motion(r, q0, [moves[0]])  # the next move runs from the previous target, q0
        np.testing.assert_allclose(traj.at_time(traj.duration)[0], alone.at_time(alone.duration)[0], rtol=0, atol=1e-12)
        q, qd, _ = traj.at_time(0.0)
        np.testing.assert_array_equal(q, q0)
        assert traj.duration > 0 and switch_jumps(traj)[1] <= 1e-9


def test_a_move_above_the_floor_is_planned():
    r, q0, _ = thesis_jll(0.5)
    traj = plan_motion(r, q0, [MoveJ(q0 + 1e-8, 0.5)])
    assert not [e for e in traj.events if e.kind == "empty_move"]
    np.testing.assert_allclose(traj.at_time(traj.duration)[0], q0 + 1e-8, rtol=0, atol=1e-15)


def test_a_speed_below_the_path_speed_floor_is_refused_naming_the_move_and_the_factor():
    # MoveJ at 1e-8 of qd_max: a path speed of ~3e-7 1/s (the joint piece would take ~3e6 s), below the
    # stated floor of 1e-6 1/s: a MotionError naming the move, the floor and the factor to program
    r, q0, moves = thesis_jll(0.5)
    with pytest.raises(MotionError, match=r"move 0.*speed fraction 1e-08.*below the floor 1e-06 1/s.*at least") as exc:
        plan_motion(r, q0, [MoveJ(moves[0].target, 1e-8)])
    factor = float(str(exc.value).split("at least ")[1].split(" ")[0])
    traj = plan_motion(r, q0, [MoveJ(moves[0].target, 1e-8 * factor * 10)])  # 10x above the floor: planned
    assert traj.duration > 1e4


def test_each_movej_keeps_its_own_speed_fraction_on_dense_samples():
    """A program of joint moves at different speed fractions: every sample of a move's segment has
    |q̇_i| ≤ fraction·qd_max_i (1e-9 relative). Review 5: with the planner cached per robot object, the
    motion stage's limits view kept the first fraction's limits, and a MoveJ at 0.2 after one at 0.8 ran at
    3.2 × its limit (the plans' own qd_limit was the stale one, so a check against the plan did not see it)."""
    r = pitom.load_robot("puma560")
    q0 = np.array([0.0, 0.8, -1.6, 0.0, 0.7, 0.0])
    fracs = (0.8, 0.2, 0.5, 0.1)
    moves, q = [], q0
    for k, f in enumerate(fracs):
        q = q + 0.3 * np.array([1.0, -0.5, 0.4, 1.0, -0.6, 0.8]) * (-1) ** k
        moves.append(MoveJ(q.copy(), speed=f))
    tr = plan_motion(r, q0, moves)
    qd_max = np.asarray(r.limits.qd_max, dtype=float)
    seen = set()
    for seg in tr.segments:
        t = np.linspace(seg.t_start, seg.t_end, 801)
        _, qd, _ = tr.at_time(t)
        f = fracs[seg.move_index]
        assert np.all(np.abs(qd) <= f * qd_max * (1 + 1e-9)), (seg.move_index, f, np.max(np.abs(qd) / qd_max))
        # the limit binds: a slow fraction is not met by planning every move at the slowest
        seen.add((seg.move_index, bool(np.max(np.abs(qd) / (f * qd_max)) > 0.99)))
    assert {m for m, binds in seen if binds} >= {k for k, f in enumerate(fracs) if f <= 0.5}  # (0.8 is torque-bound)
