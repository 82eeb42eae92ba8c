"""Bézier position curves that bend too sharply for the default planner's dense guarantee are refused (a user trial,
2026-12-24): a line–arc blend near a reversal folds its cubic into a near cusp (radius of curvature 0.36 µm on
planar2) whose acceleration peak is narrower than the guarantee's ≈ 20 samples of s, and the planned blend reached
4,551 × τ_max (puma560: 2.27 ×) while its report said 0.965. ``BezierCurve.tightest_bend`` finds the smallest radius of
curvature; a Cartesian blend below ``BEND_RATIO_MIN`` × its length is a PathError (the motion stage then stops at the
waypoint: a fine-point fallback event), a ``CartesianBezier`` too. Above the bound a Bézier path asks the planner for
8 sample intervals per bend width (``dense_intervals``) and the guarantee holds (seeded sweeps; with the planner's
18 intervals a seeded cubic with r_min / L = 0.042 reached 1.07 ×).
"""
from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.errors import PathError
from pitom.motion import MoveC, MoveL, plan_motion
from pitom.path import CartesianBezier
from pitom.path.curves import BEND_RATIO_MIN, BezierCurve
from pitom.planning import plan_segment
from test_tvp_guarantee import check_guaranteed

TORQUE_TOL = 1.005  # the default mode's contract (docs/planning.md 1.7)


def _dense_torque(r, tr, n=5001):
    """max |τ| / τ_max of the trajectory on n samples of each piece (moving samples: the Coulomb term's sign)."""
    worst = 0.0
    for seg in tr.segments:
        q, qd, qdd = tr.at_time(np.linspace(seg.t_start, seg.t_end, n))
        moving = np.abs(qd).max(axis=1) > 1e-6
        if moving.any():
            tau = r.inverse_dynamics(q[moving], qd[moving], qdd[moving])
            worst = max(worst, float(np.max(np.abs(tau) / r.limits.tau_max)))
    return worst


# ------------------------------------------------------------------ the bend itself
def test_tightest_bend_of_a_parabola_is_its_vertex_radius():
    # B(u) = (a(2u − 1), h(1 − 2u)², 0): the parabola y = h x² / a², radius a² / (2h) at its vertex, s = 1/2
    for a, h in ((1.0, 1.0), (0.05, 0.3), (0.2, 1e-3)):
        c = BezierCurve(np.array([[-a, h, 0.0], [0.0, -h, 0.0], [a, h, 0.0]]))
        r, s = c.tightest_bend()
        assert r == pytest.approx(a * a / (2.0 * h), rel=1e-9)
        assert s == pytest.approx(0.5, abs=1e-6)  # the last grid of u: 2.5e-7 apart


def test_tightest_bend_against_a_brute_force_curvature():
    rng = np.random.default_rng(20261224)
    for _ in range(10):
        ctrl = rng.normal(size=(4, 3))
        c = BezierCurve(ctrl)
        r, s = c.tightest_bend()
        u = np.linspace(0.0, 1.0, 100_001)  # brute force on another grid: 1e-5, then 4e-10 around its largest
        i = int(np.argmax(c._curvature(u)))
        u = np.linspace(u[max(i - 2, 0)], u[min(i + 2, u.size - 1)], 100_001)
        k = c._curvature(u)
        i = int(np.argmax(k))
        assert r == pytest.approx(1.0 / k[i], rel=1e-6)
        assert s == pytest.approx(float(c.arc_length(u[i:i + 1])[0] / c.length), abs=1e-5)
    straight = BezierCurve(np.array([[0.0, 0, 0], [1.0, 0, 0], [2.0, 0, 0], [3.0, 0, 0]]))
    assert straight.tightest_bend()[0] == np.inf


def test_cartesian_bezier_refuses_a_near_cusp(puma560):
    q0 = np.array(puma560.configurations["qn"]) + np.array([0.1, -0.3, 0.3, -0.1, 0.25, -0.2])
    X0 = puma560.fk(q0)
    p0 = X0[:3, 3]
    X1 = X0.copy()
    X1[:3, 3] = p0 + [0.0, 0.0, 0.001]
    with pytest.raises(PathError, match=r"CartesianBezier: the curve bends to a radius of curvature of .* at s = 0\.5"):
        CartesianBezier(puma560, X0, X1, np.array([p0 + [0.08, 0.005, 0], p0 + [0.08, -0.005, 0]]), q0)
    # a rounder bend of the same family is a path (r_min / L ≈ 0.083) and planned within the contract
    path = CartesianBezier(puma560, X0, X1, np.array([p0 + [0.08, 0.05, 0], p0 + [0.08, -0.05, 0]]), q0)
    check_guaranteed(puma560, path, plan_segment(puma560, path))


# ------------------------------------------------------------------ the user trial's blends
def _trial_planar2():
    r = pitom.load_robot("planar2")
    q0 = np.array([-0.814724, 1.571302])
    moves = [MoveC([1.344755, 0.287913, 0], [1.319544, 0.357524, 0], 0.5, zone=0.005),
             MoveL([1.260102, 0.318547, 0], 0.8)]
    return r, q0, moves


@pytest.mark.parametrize("arrivals", [None, [0.0, 0.05]])
def test_the_trials_arc_line_reversal_stops_instead_of_4551_times_the_torque(arrivals):
    r, q0, moves = _trial_planar2()
    tr = plan_motion(r, q0, moves, arrivals=arrivals)
    assert "fine_point_fallback" in [e.kind for e in tr.events]
    assert "blend" not in [seg.kind for seg in tr.segments]
    assert _dense_torque(r, tr) <= TORQUE_TOL


def _puma_line_arc(turn_deg, zone=0.01):
    r = pitom.load_robot("puma560")
    q0 = np.array(r.configurations["qn"]) + np.array([0.1, -0.3, 0.3, -0.1, 0.25, -0.2])
    X0 = r.fk(q0)
    W = X0[:3, 3] + np.array([0.06, 0.0, 0.0])

    def pose(p):
        X = X0.copy()
        X[:3, 3] = p
        return X

    d = np.radians(180.0 - turn_deg)
    t, n, R = np.array([-np.cos(d), np.sin(d), 0.0]), np.array([np.sin(d), np.cos(d), 0.0]), 0.03
    C = W + R * n

    def p(th):
        return C - R * n * np.cos(th) + R * t * np.sin(th)

    return r, q0, [MoveL(pose(W), 0.5, zone=zone, name="L"), MoveC(p(np.pi / 3), pose(p(2 * np.pi / 3)), 0.5, name="C")]


@pytest.mark.parametrize("turn", [177.0, 178.0, 179.5, 179.8])
def test_puma560_line_arc_near_reversal_within_the_torque_contract(turn):
    r, q0, moves = _puma_line_arc(turn)
    tr = plan_motion(r, q0, moves)
    assert _dense_torque(r, tr) <= TORQUE_TOL  # was 1.37, 1.06, 1.56, 2.27 ×


@pytest.mark.parametrize("turn", [90.0, 135.0, 150.0])
def test_puma560_line_arc_corners_below_the_bound_still_blend(turn):
    r, q0, moves = _puma_line_arc(turn)
    tr = plan_motion(r, q0, moves)
    assert [seg.kind for seg in tr.segments].count("blend") == 1
    assert "fine_point_fallback" not in [e.kind for e in tr.events]
    assert _dense_torque(r, tr) <= TORQUE_TOL


# ------------------------------------------------------------------ above the bound the guarantee holds
def test_seeded_beziers_just_above_the_bound_keep_the_guarantee(puma560):
    """Cubic CartesianBeziers that turn back on themselves, their tightest bend 1–3 × BEND_RATIO_MIN × L."""
    rng = np.random.default_rng(7)
    qn = np.array(puma560.configurations["qn"])
    done = 0
    while done < 6:
        q0 = qn + rng.uniform(-0.3, 0.3, size=6)
        X0 = puma560.fk(q0)
        p0 = X0[:3, 3]
        out = rng.normal(size=3)
        out *= rng.uniform(0.04, 0.1) / np.linalg.norm(out)
        side = np.cross(out, rng.normal(size=3))
        side *= rng.uniform(0.2, 0.8) * np.linalg.norm(out) / np.linalg.norm(side)
        X1 = X0.copy()
        X1[:3, 3] = p0 + rng.uniform(-0.01, 0.01, size=3)
        ctrl = np.array([p0, p0 + out + side, p0 + out - side, X1[:3, 3]])
        ratio = BezierCurve(ctrl).tightest_bend()[0] / BezierCurve(ctrl).length
        if not BEND_RATIO_MIN <= ratio <= 3.0 * BEND_RATIO_MIN:
            continue
        try:
            path = CartesianBezier(puma560, X0, X1, ctrl[1:3], q0)
        except PathError:  # out of reach or through a singularity on the way: another draw
            continue
        check_guaranteed(puma560, path, plan_segment(puma560, path))
        done += 1


def test_seeded_sharp_line_arc_corners_on_planar2_keep_the_contract():
    """Line–arc and arc–line corners turning 150–179.9° on planar2 (where the trial's blend reached 4,551 ×): each is
    blended within the contract or stopped at."""
    r = pitom.load_robot("planar2")
    rng = np.random.default_rng(11)
    q0 = np.array([-0.814724, 1.571302])
    W = np.array([1.319544, 0.357524, 0.0])
    for _ in range(10):
        d = np.radians(rng.uniform(0.1, 30.0))
        t, n = np.array([-np.cos(d), np.sin(d), 0.0]), np.array([np.sin(d), np.cos(d), 0.0])
        R = rng.uniform(0.02, 0.08)
        C = W + R * n

        def p(th):
            return C - R * n * np.cos(th) + R * t * np.sin(th)

        zone = rng.uniform(0.003, 0.012)
        if rng.random() < 0.5:
            moves = [MoveL(W - np.array([0.08, 0, 0]), 0.8), MoveL(W, 0.8, zone=zone),
                     MoveC(p(np.pi / 3), p(2 * np.pi / 3), 0.5)]
        else:  # the same corner driven backwards: arc, then line
            moves = [MoveL(p(2 * np.pi / 3), 0.8), MoveC(p(np.pi / 3), W, 0.5, zone=zone),
                     MoveL(W - np.array([0.08, 0, 0]), 0.8)]
        tr = plan_motion(r, q0, moves)
        assert _dense_torque(r, tr) <= TORQUE_TOL
