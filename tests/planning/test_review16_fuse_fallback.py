"""Review 16: the fallback of the dense guarantee (the free family (5.25) alone, from the thesis plan) after the
one-call route's round 0 (:func:`pitom.planning._driver.plan_dense`) was not accepted. The call's round is round 0 of
the fixed family (5.23) only: the fallback's round 0 (free family alone, from the thesis plan) must run itself, never
take the call's outcome (``_guarantee`` passes ``first`` to the first family's rounds only). On the two fallback
requests of the issue-13 sweep (tests/planning/test_tvp_sweep.py) the one-call plan equals the two-call route's
(``tvp._FUSE = False``), with the call's round 0 continued in ``_rounds`` and the fallback reached."""

from __future__ import annotations

import pitom
import pytest
from pitom.planning import plan_segment, tvp

from test_review16_fuse_sweep import FIELDS, same
from test_tvp_guarantee import check_guaranteed
from test_tvp_sweep import _ARC_3760, _ARC_HUNT_17955, _build


def _fields(plan):
    return tuple(float(getattr(plan, f)) for f in FIELDS) + tuple((ev.what, ev.cause) for ev in plan.report.lowerings)


@pytest.mark.portable
@pytest.mark.parametrize("d", [_ARC_3760, _ARC_HUNT_17955], ids=["arc-3760", "arc-hunt-17955"])
def test_review16_fallback_after_the_call_runs_its_own_round_0(monkeypatch, d):
    robot, path, sd0, sdf, ts = _build({"puma560": pitom.load_robot("puma560")}, d)
    rounds = tvp._rounds
    seen = []

    def rounds_spy(shp, fallback, ev, path, tau, qd, table, first=None):
        seen.append((fallback, first is not None))
        return rounds(shp, fallback, ev, path, tau, qd, table, first)

    monkeypatch.setattr(tvp, "_rounds", rounds_spy)
    fused = plan_segment(robot, path, sd0, sdf, torque_scale=ts)
    assert seen == [(False, True), (True, False)], seen  # the call's round 0 continued; the fallback from its own
    check_guaranteed(robot, path, fused)
    monkeypatch.setattr(tvp, "_FUSE", False)
    two = plan_segment(robot, path, sd0, sdf, torque_scale=ts)
    assert seen[2:] == [(False, False), (True, False)], seen
    same(_fields(fused), _fields(two), d["k"])
