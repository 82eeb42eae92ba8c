"""A blend from a Cartesian arc cuts it at a Python float, as a blend from a line does (lat8's finding: the arc's
closed-form cut (5.28) was a numpy float, so ``_prefetch`` — which takes floats only — skipped the arc and the
report's ``s_cut_a`` changed type with the segment). The value is the same closed form; the transition built from
the prefetched memo equals the one built without it, every bit."""
import math

import numpy as np
import pytest

import pitom
from pitom.path import CartesianArc, CartesianLine, blend_transition
from pitom.path.blend import blend_transition_from

from path_stage_support import line_pair

pytestmark = pytest.mark.portable


def _bits(x):
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64)).view(np.int64).ravel().tolist()


def _arc_line(puma, rng):
    a, b = line_pair(puma, rng, turn=False)
    via = 0.5 * (a.pose(0.0)[:3, 3] + a.pose(1.0)[:3, 3]) + rng.uniform(-0.01, 0.01, 3)
    arc = CartesianArc(puma, a.pose(0.0), via, a.pose(1.0), a.q_start, lazy_check=True)
    return arc, CartesianLine(puma, arc.pose(1.0), b.pose(1.0), arc.q_end, lazy_check=True), (a, via)


def test_arc_cut_is_a_float_and_prefetched():
    puma = pitom.load_robot("puma560")
    rng = np.random.default_rng(2024)
    n = tries = 0
    while n < 8:
        tries += 1
        assert tries < 320, "the draws keep failing"
        try:
            arc, line, (a, via) = _arc_line(puma, rng)
            rho = float(rng.uniform(0.002, 0.02))
            ref_t, ref_r = blend_transition(arc, line, rho, robot=puma)
        except pitom.PitomError:
            continue
        n += 1
        pos = arc._pos
        assert type(ref_r.s_cut_a) is float and type(ref_r.s_cut_b) is float
        assert ref_r.s_cut_a == 1.0 - float(2.0 * np.arcsin(rho / (2.0 * pos.r)) / abs(pos.angle))
        # blend_transition_from with s_from: both arc points memoized by one kernel call (_prefetch), and the
        # transition and report the same as from an arc that evaluated them one at a time
        s_from = float(rng.uniform(0.0, ref_r.s_cut_a))
        fresh = CartesianArc(puma, a.pose(0.0), via, a.pose(1.0), a.q_start, lazy_check=True)
        fresh_ref = CartesianArc(puma, a.pose(0.0), via, a.pose(1.0), a.q_start, lazy_check=True)
        got_t, got_r = blend_transition_from(fresh, line, rho, s_from, robot=puma, joint_cut="fraction")
        assert s_from in fresh._memo and ref_r.s_cut_a in fresh._memo
        assert repr(got_r) == repr(ref_r)
        for x, y in ((got_t._grid_s, ref_t._grid_s), (got_t._grid_q, ref_t._grid_q), (got_t._prm, ref_t._prm)):
            assert _bits(x) == _bits(y)
        assert [_bits(y) for y in fresh._eval_shared(s_from)] == [_bits(y) for y in fresh_ref.evaluate(s_from)]
        assert math.isfinite(got_r.s_cut_a)
