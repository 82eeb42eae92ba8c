"""Regression: plan_segment results recorded before the overhead removal of the planner (issue 4,
Benchmark 2) must not move (1e-12 relative).

The table was produced with the planner at commit bb829a5 (pitom/planning/tvp.py as of 9ffd17e) by a
scratch script: ``rng = np.random.default_rng(4242)``; for (planar2, line), (planar2, bezier),
(planar2, line), (puma560, line), (puma560, line), (puma560, arc) in that order, one segment from
``planning_segments.random_joint_segment`` / ``random_cartesian_segment`` with that rng, then
sd0 = round(rng.uniform(0, 1), 3), sdf = round(rng.uniform(0, 1), 3); each segment planned with
(sd0, sdf) and with (0, 0), in both tuning modes; printed with repr (duration, t_a, t_c, achieved
sd0, sdf, tuning case). The test regenerates the segments the same way.

The planar2 rows were recorded on the arm in a vertical plane, bundled as ``planar2-vertical`` since
issue 13 (``planar2`` is horizontal now), and with the planner of Section 5.2 alone, which is
``mode=PlannerMode.THESIS`` since the default became the dense guarantee.

Recorded anew (issue 13 item 4, branch chainfast): the two SIMULTANEOUS puma560 arc rows, by 9.0e-8 and 4.8e-8
relative in t_f. The interior check samples both sides (ρ ± 1e-6) of every predicted joint reversal; the
reversals were the zeros of a linear interpolation on a 257-point grid, up to 1.4e-5 in ρ off the predicted
f'_i = 0 on these arcs — both samples on one side of it. They are now the exact sign changes of the predictor's
cubic (``_core.pred_reversals``), and the straddling samples constrain the tuning on these two plans.
"""

from __future__ import annotations

import numpy as np
import pytest

from pitom.planning import PlannerMode, TuningMode, plan_segment

from planning_segments import random_cartesian_segment, random_joint_segment

# (robot, kind, sd0, sdf, tuning, duration, t_a, t_c, sd0 achieved, sdf achieved, tuning case)
RECORDED = [
    ('planar2', 'line', 0.347, 0.152, 'SEQUENTIAL', 0.7699227037664356, 0.35681414690912594, 0.35681414690912594, 0.347, 0.152, 'NONE'),
    ('planar2', 'line', 0.347, 0.152, 'SIMULTANEOUS', 0.7699227037664356, 0.35681414690912594, 0.35681414690912594, 0.347, 0.152, 'NONE'),
    ('planar2', 'line', 0.0, 0.0, 'SEQUENTIAL', 0.8542200463758213, 0.40979402381878444, 0.40979402381878444, 0.0, 0.0, 'NONE'),
    ('planar2', 'line', 0.0, 0.0, 'SIMULTANEOUS', 0.8542200463758213, 0.40979402381878444, 0.40979402381878444, 0.0, 0.0, 'NONE'),
    ('planar2', 'bezier', 0.76, 0.575, 'SEQUENTIAL', 0.6168129968131101, 0.11792111519047258, 0.5715451871340962, 0.76, 0.575, 'FIXED_BOUNDARY'),
    ('planar2', 'bezier', 0.76, 0.575, 'SIMULTANEOUS', 0.6178879856464582, 0.11792111519047258, 0.5694272740403116, 0.76, 0.575, 'FIXED_BOUNDARY'),
    ('planar2', 'bezier', 0.0, 0.0, 'SEQUENTIAL', 0.7132492283876192, 0.20809069472324745, 0.6467093272084374, 0.0, 0.0, 'FIXED_BOUNDARY'),
    ('planar2', 'bezier', 0.0, 0.0, 'SIMULTANEOUS', 0.7163406550716978, 0.20809069472324745, 0.643617900524359, 0.0, 0.0, 'FIXED_BOUNDARY'),
    ('planar2', 'line', 0.72, 0.123, 'SEQUENTIAL', 0.9542582289522874, 0.783581309328529, 0.783581309328529, 0.72, 0.123, 'NONE'),
    ('planar2', 'line', 0.72, 0.123, 'SIMULTANEOUS', 0.9542582289522874, 0.783581309328529, 0.783581309328529, 0.72, 0.123, 'NONE'),
    ('planar2', 'line', 0.0, 0.0, 'SEQUENTIAL', 1.3886660708194238, 1.206543027830653, 1.206543027830653, 0.0, 0.0, 'NONE'),
    ('planar2', 'line', 0.0, 0.0, 'SIMULTANEOUS', 1.3886660708194238, 1.206543027830653, 1.206543027830653, 0.0, 0.0, 'NONE'),
    ('puma560', 'line', 0.385, 0.142, 'SEQUENTIAL', 0.12654436268549266, 0.08105973328474537, 0.08105973328474537, 0.385, 0.142, 'NONE'),
    ('puma560', 'line', 0.385, 0.142, 'SIMULTANEOUS', 0.12654436268549266, 0.08105973328474537, 0.08105973328474537, 0.385, 0.142, 'NONE'),
    ('puma560', 'line', 0.0, 0.0, 'SEQUENTIAL', 0.12903205914603513, 0.08309708228328275, 0.08309708228328275, 0.0, 0.0, 'NONE'),
    ('puma560', 'line', 0.0, 0.0, 'SIMULTANEOUS', 0.12903205914603513, 0.08309708228328275, 0.08309708228328275, 0.0, 0.0, 'NONE'),
    ('puma560', 'line', 0.501, 0.824, 'SEQUENTIAL', 0.11896199189528758, 0.07115751013063938, 0.07527237417801277, 0.501, 0.824, 'FIXED_BOUNDARY'),
    ('puma560', 'line', 0.501, 0.824, 'SIMULTANEOUS', 0.11937812768309379, 0.07114735507982059, 0.07478053699359935, 0.501, 0.824, 'FIXED_BOUNDARY'),
    ('puma560', 'line', 0.0, 0.0, 'SEQUENTIAL', 0.12393077730569263, 0.07326341013833122, 0.0774011187593543, 0.0, 0.0, 'FIXED_BOUNDARY'),
    ('puma560', 'line', 0.0, 0.0, 'SIMULTANEOUS', 0.12453868202912707, 0.07325263924631865, 0.07676361502998898, 0.0, 0.0, 'FIXED_BOUNDARY'),
    ('puma560', 'arc', 0.817, 0.238, 'SEQUENTIAL', 0.3264801121009011, 0.061089103292260846, 0.27156850359901347, 0.817, 0.238, 'FIXED_BOUNDARY'),
    ('puma560', 'arc', 0.817, 0.238, 'SIMULTANEOUS', 0.32818445536233887, 0.06039610517234655, 0.26108102431079905, 0.817, 0.238, 'FIXED_BOUNDARY'),
    ('puma560', 'arc', 0.0, 0.0, 'SEQUENTIAL', 0.3451215609910957, 0.07822287015654102, 0.2861641943476736, 0.0, 0.0, 'FIXED_BOUNDARY'),
    ('puma560', 'arc', 0.0, 0.0, 'SIMULTANEOUS', 0.34765803533948986, 0.07729766617571815, 0.27616100223876605, 0.0, 0.0, 'FIXED_BOUNDARY'),
]

KINDS = [("planar2", "line"), ("planar2", "bezier"), ("planar2", "line"), ("puma560", "line"), ("puma560", "line"),
         ("puma560", "arc")]


def test_recorded_plans_unchanged(planar2_vertical, puma560):
    rng = np.random.default_rng(4242)
    rows = iter(RECORDED)
    checked = 0
    for robot_name, kind in KINDS:
        robot = planar2_vertical if robot_name == "planar2" else puma560
        gen = random_joint_segment if robot_name == "planar2" else random_cartesian_segment
        path = gen(kind, robot, rng)
        sd0 = round(float(rng.uniform(0, 1.0)), 3)
        sdf = round(float(rng.uniform(0, 1.0)), 3)
        for req in ((sd0, sdf), (0.0, 0.0)):
            for mode in (TuningMode.SEQUENTIAL, TuningMode.SIMULTANEOUS):
                rec = next(rows)
                assert rec[:5] == (robot_name, kind, req[0], req[1], mode.name)
                plan = plan_segment(robot, path, req[0], req[1], tuning=mode, mode=PlannerMode.THESIS)
                got = (plan.duration, plan.t_a, plan.t_c, plan.sd0, plan.sdf)
                for g, r in zip(got, rec[5:10]):
                    assert g == pytest.approx(r, rel=1e-12, abs=1e-300), (rec, got)
                assert plan.tuning.name == rec[10]
                checked += 1
    assert checked == len(RECORDED) == 24
