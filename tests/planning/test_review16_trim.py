"""Review 16: the removals of task trim (a39b040, d600fdc, fb23434) are equivalent on every input their callers can
give — each new kernel against the removed code, restated here in Python (the same IEEE operations in the same
order: numba compiles without fastmath, so the results are the same bits): ``pred_rho`` without its b ≤ a exit,
``interior_samples``' last ramp without the 1 − ρ > 0 filter, ``_horner_up(c[i], 0, 3, s)`` for ``_horner(c, i, s)``,
``knot_pass``' status 3 with k = −1 (the break klc._tangent_peak_knots dropped), ``DynamicsEvaluator.at``'s Pinocchio
single point as the batch loop's first row."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.planning import _core, _driver
from pitom.planning.dynamics import DynamicsEvaluator, pinocchio_path_dynamics


def _old_pred_rho(rev, base, a, b):  # d600fdc^: pred_rho with its b <= a exit
    if b <= a:
        return base
    inside = [r for r in rev if r > a and r < b]
    if not inside:
        return base
    extra = list(base)
    for sgn in (-1.0, 1.0):
        for r in inside:
            y = (r - a) / (b - a) + sgn * 1e-6
            if y > 0 and y < 1:
                extra.append(y)
    return np.unique(np.array(extra))


def _old_last_ramp(rev, base, s_c):  # d600fdc^: interior_samples' r2 with its filter
    rr = _old_pred_rho(rev, base, s_c, 1.0)
    return np.array([1.0 - r for r in rr if 1.0 - r > 0])


def _revs(rng, a, b):
    """Reversals in and around [a, b]: interior, within 1e-7 of either end (their ±1e-6 sides fall outside),
    outside, and non-finite."""
    span = b - a
    out = [a + span * rng.uniform(0, 1, rng.integers(0, 4)), [a + 1e-7 * span, b - 1e-7 * span, a - 0.1, b + 0.1]]
    if rng.uniform() < 0.2:
        out.append([np.nan, np.inf, -np.inf])
    r = np.concatenate(out)
    return r[rng.permutation(r.size)]


@pytest.mark.portable
def test_review16_pred_rho_and_the_last_ramp_as_before():
    rng = np.random.default_rng([16, 1])
    base = _driver._RHO_EVEN
    n_inside = 0
    for _ in range(3000):
        a = float(rng.uniform(0, 1))
        b = float(rng.choice([a, a - rng.uniform(0, 0.5), a + rng.uniform(0, 1 - a), a + 1e-12]))
        rev = _revs(rng, min(a, b), max(a, b))
        got, old = _core.pred_rho(rev, base, a, b), _old_pred_rho(rev, base, a, b)
        assert got.tobytes() == np.asarray(old, dtype=float).tobytes(), (a, b, rev)
        assert np.all((got > 0) & (got < 1))  # so 1 − ρ > 0: the dropped filter never removed one
        n_inside += got.size > base.size
        s_c = float(rng.uniform(0, 1))
        rev = _revs(rng, s_c, 1.0)
        got = 1.0 - _core.pred_rho(rev, base, s_c, 1.0)
        assert got.tobytes() == _old_last_ramp(rev, base, s_c).tobytes(), (s_c, rev)
    assert n_inside > 1000  # reversals inside the phase were drawn


@pytest.mark.portable
def test_review16_interior_samples_last_ramp_as_before():
    """interior_samples on whole shapes: its ramp-2 samples are the old filter's (s, u, ρ), every flag set."""
    rng = np.random.default_rng([16, 2])
    which = np.ones(3, dtype=np.bool_)
    for _ in range(500):
        s_a, s_c = np.sort(rng.uniform(0, 1, 2))
        sd0, sdf, v = rng.uniform(0, 3, 3)
        sh = np.array([sd0, sdf, 1.0, -1.0, v, s_a, s_c])
        rev = np.concatenate([_revs(rng, 0.0, s_a), _revs(rng, s_c, 1.0)])
        s, u, sdd, ph, rho = _core.interior_samples(sh, which, rev, _driver._RHO_EVEN)
        r2 = _old_last_ramp(rev, _driver._RHO_EVEN, s_c)
        m = ph == 2
        assert rho[m].tobytes() == r2.tobytes()
        assert s[m].tobytes() == (1.0 - r2 * (1.0 - s_c)).tobytes()
        assert u[m].tobytes() == (sdf ** 2 + r2 * (v * v - sdf ** 2)).tobytes()


@pytest.mark.portable
def test_review16_horner_up_is_the_removed_horner():
    rng = np.random.default_rng([16, 3])
    special = [0.0, -0.0, 1e-300, -1e300, np.inf, np.nan]
    for _ in range(20000):
        c = rng.standard_normal((2, 4)) * 10.0 ** rng.integers(-200, 200, (2, 4))
        if rng.uniform() < 0.05:
            c[rng.integers(2), rng.integers(4)] = rng.choice(special)
        s = float(rng.standard_normal() * 10.0 ** rng.integers(-10, 10))
        i = int(rng.integers(2))
        c0, c1, c2, c3 = (float(x) for x in c[i])  # Python floats: IEEE products, overflow to inf silently
        old = ((c3 * s + c2) * s + c1) * s + c0
        got = _core._horner_up(c[i], 0, 3, s)
        assert np.float64(got).tobytes() == np.float64(old).tobytes() or (got != got and old != old), (c[i], s)


def test_review16_knot_pass_zero_tangent_has_no_knot_index():
    """A zero tangent at a knot: status 3 with k = −1, so klc._tangent_peak_knots' k < 0 break covers it."""
    K, dof = 5, 3
    s = np.linspace(0, 1, K)
    q = np.tile(np.linspace(0, 1, K)[:, None], (1, dof))
    dq = np.ones((K, dof))
    dq[2] = 0.0
    status, _, k, _ = _core.knot_pass(s, q, dq, np.zeros((K, dof)), np.ones(dof), _driver._PB, _driver._PT)
    assert status == 3 and k == -1


@pytest.mark.parametrize("name", ["puma560", "planar2-vertical"])
def test_review16_pinocchio_single_point_as_the_direct_call(name):
    """DynamicsEvaluator.at's Pinocchio single point (now the batch loop's first row) gives the bits of one
    pinocchio_path_dynamics call (the removed branch), (dof,) fields that share no memory, one DT."""
    robot = pitom.load_robot(name)
    ev = DynamicsEvaluator(robot, backend="pinocchio")
    rng = np.random.default_rng([16, 4])
    for _ in range(20):
        q, dq, ddq = rng.standard_normal((3, robot.dof))
        before = ev.count
        d = ev.at(0.25, q, dq, ddq)
        assert ev.count == before + 1
        ref = pinocchio_path_dynamics(ev._model, ev._data, ev._terms, q, dq, ddq)
        fields = (d.m, d.b, d.d, d.e, d.g)
        for x, y in zip(fields, ref):
            assert x.shape == (robot.dof,) and x.tobytes() == np.asarray(y, dtype=float).tobytes()
        for i in range(5):
            for j in range(i):
                assert not np.shares_memory(fields[i], fields[j])
        assert d.q.tobytes() == q.tobytes() and d.s == 0.25
