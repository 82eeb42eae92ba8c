"""The admissible-region types of Figure 5.4 and the single-switch condition (5.11), hand-checked.

Numbers in u = ṡ² and x = s − s_0 on D = 1; each expected switch point is worked out in the comment
from x* = (u_f − u_0 − 2cD)/(2(a − c)) (a: first line's acceleration, c: last line's).
"""

from __future__ import annotations

import numpy as np
import pytest

from pitom.planning import RegionType, admissible_region


def _check(reg, kind, up, lo):
    assert reg.kind is kind
    assert reg.upper.name == up[0] and reg.lower.name == lo[0]
    assert reg.upper.x_switch == pytest.approx(up[1], abs=1e-14)
    assert reg.upper.u_switch == pytest.approx(up[2], abs=1e-14)
    assert reg.lower.x_switch == pytest.approx(lo[1], abs=1e-14)
    assert reg.lower.u_switch == pytest.approx(lo[2], abs=1e-14)


def test_open_region_U11_L22():
    # u0 = uf = 1; DLC11: x = (0 + 4)/(2·4) = 0.5, u = 1 + 4·0.5 = 3; DLC22: x = (0 − 1)/(2(−0.5 − 0.5)) = 0.5,
    # u = 1 − 0.5 = 0.5; DLC12, DLC21 do not meet in [0, 1]
    reg = admissible_region(1.0, 1.0, a0max=2.0, a0min=-0.5, afmin=-2.0, afmax=0.5)
    _check(reg, RegionType.U11_L22, ("DLC11", 0.5, 3.0), ("DLC22", 0.5, 0.5))
    assert {c.name for c in reg.candidates} == {"DLC11", "DLC22"}


def test_U11_L12_start_below_the_final_acceleration_line():
    # L_f(0) = 4 − 2 = 2 > u0 = 0.25. DLC11: x = (4 − 0.25 + 6)/12 = 0.8125, u = 0.25 + 6·0.8125 = 5.125;
    # DLC12: x = (4 − 0.25 − 2)/(2·2) = 0.4375, u = 0.25 + 6·0.4375 = 2.875
    reg = admissible_region(0.25, 4.0, a0max=3.0, a0min=-1.0, afmin=-3.0, afmax=1.0)
    _check(reg, RegionType.U11_L12, ("DLC11", 0.8125, 5.125), ("DLC12", 0.4375, 2.875))


def test_U11_L21_mirror():
    # time-reversed U11_L12: u0 = 4, uf = 0.25; DLC11 x = 2.25/12 = 0.1875; DLC21: x = 2.25/4 = 0.5625, u = 4 − 1.125
    reg = admissible_region(4.0, 0.25, a0max=3.0, a0min=-1.0, afmin=-3.0, afmax=1.0)
    _check(reg, RegionType.U11_L21, ("DLC11", 0.1875, 5.125), ("DLC21", 0.5625, 2.875))


def test_U12_L22_end_speed_above_the_start_line():
    # U_o(1) = 5 < uf = 9. DLC12: x = (9 − 1 − 12)/(2(2 − 6)) = 0.5, u = 3; DLC22: x = −4/(2(−1 − 6)) = 2/7, u = 1 − 4/7
    reg = admissible_region(1.0, 9.0, a0max=2.0, a0min=-1.0, afmin=-2.0, afmax=6.0)
    _check(reg, RegionType.U12_L22, ("DLC12", 0.5, 3.0), ("DLC22", 2 / 7, 3 / 7))


def test_U21_L22_start_speed_above_the_end_line():
    # time-reversed U12_L22
    reg = admissible_region(9.0, 1.0, a0max=2.0, a0min=-6.0, afmin=-2.0, afmax=1.0)
    _check(reg, RegionType.U21_L22, ("DLC21", 0.5, 3.0), ("DLC22", 5 / 7, 3 / 7))


def test_rest_to_rest_collapses_onto_DLC11():
    # u0 = uf = 0: only DLC11 exists (x = 0.5, u = 2·1·0.5 = 1); the decelerating lines start below u = 0
    reg = admissible_region(0.0, 0.0, a0max=1.0, a0min=-1.0, afmin=-1.0, afmax=1.0)
    assert reg.kind is RegionType.COLLAPSED
    assert reg.upper.name == reg.lower.name == "DLC11"
    assert reg.upper.x_switch == 0.5 and reg.upper.u_switch == 1.0


def test_single_switch_condition_fails():
    # uf = 9 unreachable: U_o(1) = 4 and even DLC12 (g0 = −7, gD = −5) does not meet -> (5.11) fails
    assert admissible_region(0.0, 9.0, a0max=2.0, a0min=-1.0, afmin=-2.0, afmax=1.0) is None


def test_curves_evaluate_lines():
    reg = admissible_region(1.0, 1.0, a0max=2.0, a0min=-0.5, afmin=-2.0, afmax=0.5)
    up = reg.upper
    assert up.u(0.0) == 1.0 and up.u(0.25) == pytest.approx(2.0) and up.u(0.75) == pytest.approx(2.0)
    assert up.u(1.0) == pytest.approx(1.0)
    xs = [0.0, 0.25, 0.5, 0.75, 1.0]  # an array: the same two lines, element by element
    np.testing.assert_array_equal(up.u(np.array(xs)), [up.u(x) for x in xs])
    assert up.area == pytest.approx(0.5 * (1 + 3) * 0.5 * 2)


def test_an_interval_of_length_D():
    # the open region on D = 0.5: DLC11 x = (0 + 2·2·0.5)/(2·4) = 0.25, u = 1 + 4·0.25 = 2;
    # DLC22 x = (0 − 2·0.5·0.5)/(2(−0.5 − 0.5)) = 0.25, u = 1 − 0.25 = 0.75 (the kernel runs on D = 1, scaled)
    reg = admissible_region(1.0, 1.0, a0max=2.0, a0min=-0.5, afmin=-2.0, afmax=0.5, D=0.5)
    _check(reg, RegionType.U11_L22, ("DLC11", 0.25, 2.0), ("DLC22", 0.25, 0.75))
    assert reg.upper.D == 0.5 and reg.upper.a0 == 2.0 and reg.upper.u(0.5) == pytest.approx(1.0, abs=1e-14)
    assert reg.upper.area == pytest.approx(0.5 * (1 + 2) * 0.25 * 2)
