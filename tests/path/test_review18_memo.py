"""Review 18: after ``check_dense`` (lat8 efad41b keeps a segment's memoized evaluations through it) every memoized
evaluation is the segment's fresh evaluation at that s, every bit — for lines that turn and that do not, arcs, blend
transitions, parts and parts of parts (the dense check of their whole), a shallow copy, and checks that fail."""
import copy

import numpy as np
import pytest

import pitom
from pitom.errors import PathError
from pitom.path import CartesianArc, CartesianLine, blend_transition

from path_stage_support import line_pair

pytestmark = pytest.mark.portable  # (bits compared within one environment)


def _bits(x):
    return np.ascontiguousarray(np.asarray(x, dtype=np.float64)).view(np.int64).ravel().tolist()


def _memo_is_fresh(seg, rng, fail=False):
    """Memoize a few evaluations, run the dense check (made to fail if ``fail``), compare the memo with fresh kernel
    evaluations on the segment's state after it; returns whether the check passed."""
    for s in rng.uniform(0.0, 1.0, 3).tolist():
        seg._eval_shared(s)
    if fail:
        whole = getattr(seg, "_whole", seg)
        whole._opts = dict(whole._opts, singular_tol=0.99)  # (every margin fails: the dense check raises)
    before = {k: tuple(_bits(x) for x in v) for k, v in seg._memo.items()}
    try:
        seg.check_dense()
        ok = True
    except PathError:
        ok = False
    assert ok != fail and seg.dense_checked == ok
    memo = {k: tuple(_bits(x) for x in v) for k, v in seg._memo.items()}
    assert memo == before and len(memo) >= 3
    for s, got in memo.items():
        assert tuple(_bits(x) for x in seg._compiled_eval(np.array((s,)), True)) == got, s
    return ok


def _fresh(seg):
    """The same lazily checked line again (not checked densely)."""
    return CartesianLine(seg.robot, seg.pose(0.0), seg.pose(1.0), seg.q_start, lazy_check=True)


def test_memo_after_check_dense_is_fresh():
    puma = pitom.load_robot("puma560")
    rng = np.random.default_rng(1801)
    n = kinds = 0
    seen = set()
    for t in range(12):
        try:
            a, b = line_pair(puma, rng, turn=bool(t % 2))
        except pitom.PitomError:
            continue
        segs = [("line", a), ("copy", copy.copy(b)), ("part", _fresh(b).sub(0.2, 0.8)),
                ("part of part", _fresh(a).sub(0.1, 0.9).sub(0.2, 0.7))]
        try:
            segs.append(("transition", blend_transition(a, b, 0.01, robot=puma)[0]))
        except pitom.PitomError:
            pass
        via = 0.5 * (a.pose(0.0)[:3, 3] + a.pose(1.0)[:3, 3]) + rng.uniform(-0.01, 0.01, 3)
        try:
            segs.append(("arc", CartesianArc(puma, a.pose(0.0), via, a.pose(1.0), a.q_start, lazy_check=True)))
        except pitom.PitomError:
            pass
        for kind, seg in segs:
            assert seg._prm is not None and not seg.dense_checked
            assert _memo_is_fresh(seg, rng)
            seen.add(kind)
            n += 1
        fresh = _fresh(a)
        assert not _memo_is_fresh(fresh.sub(0.3, 0.6) if t % 2 else fresh, rng, fail=True)
    assert n >= 40 and seen == {"line", "copy", "part", "part of part", "transition", "arc"}
