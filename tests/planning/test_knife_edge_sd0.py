"""The plan is continuous in its boundary speed where the first ramp is tiny (s_a ~ 1e-5).

The fixed-boundary tuning (5.22)–(5.24) with s_a pinned solves for the cruise w on rows with 1/(2 s_a) ~ 6e4: large
terms that cancel. The computed top root of such a row could fail the row by its rounding, and the scan of
`_core._scan` then took a lower candidate that held exactly — the cruise below ṡ_0 instead of just above it, the
duration 2.9e-4 relative longer at isolated ulps of ṡ_0 (benchmarks/review13_knife_edge.py; review 13). The
property asserted: over runs of 41 consecutive ulps of ṡ_0 and over 201 speeds 1e-9 apart (relative), neighbouring
durations differ by ≤ 1e-8 relative — the smooth change is ~4e-14 s per 1e-9 step here, the guarantee's rescale
leaves steps ≤ 1.4e-10 relative (measured), the jump was 2.9e-4.
"""
import numpy as np
import pytest

import pitom
from pitom.motion import MoveL, plan_motion
from pitom.planning import PlannerMode, plan_segment

Q0 = [-0.06087711657322675, 0.16491017091740473, -0.12147750287892342, 0.028916469043745563, -0.18607693740404704,
      -0.1358304134904064]
T1 = [[-0.05374837145964687, -0.11306491045612276, 0.9921327726614946, 1.8416497171672974],
      [0.10798084149398118, -0.988400768272644, -0.10678978953204547, -0.041768388273870444],
      [0.9926989727181587, 0.10139155438987903, 0.06533377581861217, 1.8139988187076217], [0.0, 0.0, 0.0, 1.0]]
T2 = [[0.2194710961758124, -0.12587123235074074, 0.9674651780864741, 1.9145607944978869],
      [0.5130059480118966, -0.8285941801690899, -0.22417979814053018, 0.06828242580283067],
      [0.8298538035387936, 0.5455163768911244, -0.11727978212709136, 1.9530038526608269], [0.0, 0.0, 0.0, 1.0]]


@pytest.mark.portable
@pytest.mark.parametrize("mode", [PlannerMode.THESIS, PlannerMode.GUARANTEED])
def test_duration_has_no_jump_in_sd0_where_the_first_ramp_is_tiny(mode):
    r = pitom.load_robot("heavy6")
    prog = [MoveL(np.array(T1), 0.9026565488900128, zone=0.02), MoveL(np.array(T2), 1.1092819059981023, zone=0.02)]
    path = plan_motion(r, np.array(Q0), prog).segments[-1].path
    x = 0.7583270327321245  # ≈ the handover speed of that program: 1e-4 below the KLC's minimum, s_a ≈ 7.9e-6
    runs = [x * (1.0 + 1e-9 * np.arange(-100, 101))]
    for base in (x, x * (1 + 1e-7), x * (1 - 1e-7)):
        run = [base]
        for _ in range(40):
            run.append(np.nextafter(run[-1], 2.0))
        runs.append(np.array(run))
    for sd0 in runs:
        plans = [plan_segment(r, path, float(v), 0.0, mode=mode) for v in sd0]
        assert all(p.s_a < 1e-4 for p in plans), "the case is not the tiny first ramp"
        T = np.array([p.duration for p in plans])
        jumps = np.abs(np.diff(T))
        assert jumps.max() <= 1e-8 * T.max(), (sd0[0], int(np.argmax(jumps)), float(jumps.max()))
