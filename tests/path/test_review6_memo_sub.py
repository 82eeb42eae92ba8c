"""Review 6 of the Cartesian segment's fast paths: the memoized scalar evaluation (keys that compare equal,
bad s after the memo is filled, parts not sharing their whole's memo), ``sub``'s grid by bisection (equal to
the inner grid points (s0, s1) at and beside grid points and at the ends) and its skipped re-validation (every
bad bound still a PathError), and the remembered checked options (1 / True / 1.0 and np.True_ keep their own
outcome, a refusal is refused again)."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.errors import PathError
from pitom.path import CartesianArc, CartesianLine


@pytest.fixture(scope="module")
def r():
    return pitom.load_robot("puma560")


def _ends(r):
    q = np.array(r.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1])
    X0 = r.fk(q)
    X1 = X0.copy()
    X1[:3, 3] += [0.08, 0.02, 0.0]
    return q, X0, X1


def _arc(r, **options):
    q, X0, X1 = _ends(r)
    return CartesianArc(r, X0, X0[:3, 3] + [0.06, 0.06, 0.0], X1, q, **options)


def _fresh(seg, s):
    return seg._compiled_eval(np.array([float(s)]), True)


def test_memo_keys_that_compare_equal_give_a_fresh_evaluation(r):
    seg = _arc(r)
    assert seg._prm is not None
    for first, second in ((-0.0, 0.0), (0.0, -0.0), (np.float32(0.3), float(np.float32(0.3))),
                          (np.float64(0.7), 0.7), (1, 1.0), (np.int64(0), 0.0)):
        seg._memo.clear()
        seg.evaluate(first)
        for a, b in zip(seg.evaluate(second), _fresh(seg, second)):  # (a rounding margin: -0.0 is not 0.0 inside)
            np.testing.assert_allclose(a, b, rtol=1e-15, atol=1e-15)


@pytest.mark.parametrize("bad", [float("nan"), np.nan, -1e-300, 1.0 + 1e-15, float("inf"), np.float32("nan")])
def test_bad_scalar_s_is_refused_after_the_memo_is_full(r, bad):
    seg = _arc(r)
    for s in np.linspace(0.0, 1.0, 12).tolist():  # more than the memo keeps
        seg.evaluate(s)
    with pytest.raises(PathError, match="evaluate"):
        seg.evaluate(bad)


def test_a_part_does_not_answer_from_its_wholes_memo(r):
    seg = _arc(r)
    part = seg.sub(0.2, 0.6)
    for s in (0.0, 0.5, 1.0):
        seg.evaluate(s)  # the whole's memo at the part's own parameter values
        got = part.evaluate(s)
        for a, b in zip(got, _fresh(part, s)):
            np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-15)
        q_whole, dq_whole, _ = seg.evaluate(0.2 + 0.4 * s)  # the same point of the whole: q equal, f' × span
        np.testing.assert_allclose(got[0], q_whole, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(got[1], 0.4 * dq_whole, rtol=0.0, atol=1e-12)


def _inner(parent, s0, s1):
    gs = parent._grid_s
    return gs[(gs > s0) & (gs < s1)]  # the grid points strictly inside (s0, s1), as before the bisection


@pytest.mark.parametrize("lazy", [False, True])
def test_sub_grid_by_bisection_at_and_beside_grid_points(r, lazy):
    seg = _arc(r, lazy_check=lazy)
    gs = seg._grid_s
    cands = {0.0, 1.0}
    for g in gs.tolist():
        cands |= {g, float(np.nextafter(g, -1.0)), float(np.nextafter(g, 2.0))}
    cands = sorted(c for c in cands if 0.0 <= c <= 1.0)
    rng = np.random.default_rng(6)
    pairs = [(cands[i], cands[j]) for i, j in rng.integers(0, len(cands), (120, 2)) if cands[i] < cands[j]]
    pairs += [(0.0, 1.0), (0.0, gs[1]), (gs[-2], 1.0), (gs[1], gs[2])]
    for s0, s1 in pairs:
        s0, s1 = float(s0), float(s1)
        try:
            part = seg.sub(s0, s1)
        except PathError as exc:  # a part too short to be a segment
            assert "zero-length" in str(exc), (s0, s1, exc)
            continue
        inner = _inner(seg, s0, s1)
        expect = np.concatenate([[0.0], (inner - s0) / (s1 - s0), [1.0]])
        np.testing.assert_array_equal(part._grid_s, expect)
        assert part._grid_q.shape == (expect.size, seg.dof)
        assert part._grid_list == expect.tolist()


@pytest.mark.parametrize("s0, s1", [(float("nan"), 0.5), (0.2, float("nan")), (float("-inf"), 0.5), (0.2, float("inf")),
                                    (0.6, 0.4), (0.5, 0.5), (-0.1, 0.5), (0.2, 1.0000000000000002),
                                    (np.float64("nan"), 0.5), (0.2, np.float64(1.5)), ("0.2", 0.5), (None, 0.5)])
def test_sub_refuses_every_bad_bound_with_a_path_error(r, s0, s1):
    seg = _arc(r)
    with pytest.raises(PathError, match=r"sub"):
        seg.sub(s0, s1)


def test_sub_takes_ints_and_numpy_scalars_as_their_floats(r):
    seg = _arc(r)
    ref = seg.sub(0.0, 1.0)
    for s0, s1 in ((0, 1), (np.float64(0.0), np.float64(1.0)), (np.int64(0), 1.0), (-0.0, 1.0)):
        part = seg.sub(s0, s1)
        np.testing.assert_array_equal(part._grid_s, ref._grid_s)
        np.testing.assert_array_equal(part._grid_q, ref._grid_q)


@pytest.mark.parametrize("option, values", [
    ("lazy_check", [True, 1, 1.0, np.True_, "yes", None]),
    ("check_points", [21, 21.0, True, np.int64(21), np.float64(21.0), -21]),
    ("singular_tol", [1e-3, np.float64(1e-3), True, 0.0, -0.0, float("nan"), np.float32(1e-3)]),
    ("rotation_length", [0.1, 1, True, 1.0, np.float64(0.1), np.bool_(True)]),
])
def test_remembered_options_keep_each_values_own_outcome(r, option, values):
    """The options memo keys on (name, value type, value): each value's outcome — accepted or a PathError — is
    the same on a second call, in either order, as on the first."""
    q, X0, X1 = _ends(r)

    def outcome(v):
        try:
            seg = CartesianLine(r, X0, X1, q, **{option: v})
        except PathError as exc:
            return "refused", str(exc)
        return "built", repr(seg._opts[option]), type(seg._opts[option]).__name__

    first = [outcome(v) for v in values]
    again = [outcome(v) for v in reversed(values)][::-1]
    assert first == again
    # and the expected ones: bools only for lazy_check, integers for check_points, finite reals > 0 for the tolerance
    kinds = [o[0] for o in first]
    expect = {"lazy_check": ["built", "refused", "refused", "built", "refused", "refused"],
              "check_points": ["built", "refused", "refused", "built", "refused", "refused"],
              "singular_tol": ["built", "built", "refused", "refused", "refused", "refused", "built"],
              "rotation_length": ["built", "built", "refused", "built", "built", "refused"]}[option]
    assert kinds == expect, first


def test_unhashable_option_values_are_checked_and_refused(r):
    q, X0, X1 = _ends(r)
    for kw in ({"singular_tol": [1e-3]}, {"check_points": np.array(21)}, {"lazy_check": {True: 1}}):
        for _ in range(2):
            with pytest.raises(PathError):
                CartesianLine(r, X0, X1, q, **kw)
