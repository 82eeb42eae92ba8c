"""Issue 11 leftovers, item 4: the double SMA's q⁽³⁾, q⁽⁴⁾ are exactly 0 where its output is at rest.

DoubleSma.derivatives takes q … q⁽⁴⁾ from central differences over five output samples. Where those five are
one float Y (before the motion, and after the output has come to rest), the left-to-right q⁽⁴⁾ stencil
Y − 4Y + 6Y − 4Y + Y rounds (−3Y, then fl(6Y)): 1–3e-5 rad/s⁴ on the bundled robots' joint values, in the
reference the elastic feedforward reads at rest. Summed by symmetric pairs, (y₂ + y₋₂) − 4(y₁ + y₋₁) + 6y₀
(fl(2Y − 8Y) = −fl(6Y)) and (y₂ − y₋₂) − 2(y₁ − y₋₁) (the same O(T²) formulas), every derivative is exactly 0
there. Exact zeros are the contract here (differences of equal floats), not printed values."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.control import TrajectoryReference
from pitom.motion import MoveJ, plan_motion
from pitom.shaping import DoubleSma

pytestmark = pytest.mark.portable  # exact zeros: rerun under another CPU target (make test-portable)

ROBOTS = ("planar2", "planar2-vertical", "puma560", "heavy6")


def _move(name):
    r = pitom.load_robot(name)
    q0 = r.configurations["qn" if "qn" in r.configurations else next(iter(r.configurations))]
    step = np.where(np.arange(r.dof) % 2 == 0, 0.2, -0.15)
    return r, q0, plan_motion(r, q0, [MoveJ(q0 + step, 0.6)])


def _at_rest_rows(y):
    """Rows k whose stencil y[k−4..k] (padded with y[0] before the start, as DoubleSma.derivatives does) holds one
    float per joint, for every joint."""
    yp = np.vstack([np.repeat(y[:1], 4, axis=0), y])
    win = np.stack([yp[i : i + y.shape[0]] for i in range(5)], axis=1)
    return np.flatnonzero(np.all(win == win[:, :1], axis=(1, 2)))


@pytest.mark.parametrize("name", ROBOTS)
def test_derivatives_are_exactly_zero_before_and_after_the_motion(name):
    r, q0, tr = _move(name)
    T = 0.002
    f = DoubleSma(T, 0.05, 0.03)
    t = np.arange(int(np.ceil(tr.duration / T)) + 1 + 60) * T
    q = tr.at_time(np.minimum(t, tr.duration))[0]
    d = f.derivatives(q, order=4)
    rest = _at_rest_rows(f.apply(q))
    n = q.shape[0]
    assert rest.size and rest[0] == 0 and rest[-1] == n - 1  # both ends at rest (before the start: row 0)
    assert np.count_nonzero(rest > n // 2) > 4
    assert np.all(d[1:, rest] == 0.0), np.abs(d[1:, rest]).max(axis=(1, 2))
    moving = np.setdiff1d(np.arange(n), rest)
    assert np.all(np.abs(d[4, moving]).max(axis=0) > 0)  # (the stencil is not vacuous where the output moves)
    # streaming: the same stencil on the filter's five last outputs (its own sums: rest rows of its own output, the
    # history before the start being the output at rest, not x[0] itself: Σ w·x[0] rounds)
    f.reset(q[0])
    ys, ds = np.empty_like(q), np.empty((5,) + q.shape)
    for k in range(n):
        ds[:, k] = f.step_derivatives(q[k], order=4)
        ys[k] = f._yhist[-1]
    rest_s = _at_rest_rows(ys)
    assert rest_s[0] == 0 and rest_s[-1] == n - 1 and np.count_nonzero(rest_s > n // 2) > 4
    assert np.all(ds[1:, rest_s] == 0.0), np.abs(ds[1:, rest_s]).max(axis=(1, 2))


@pytest.mark.parametrize("name", ROBOTS)
def test_the_reference_chain_rests_exactly(name):
    """TrajectoryReference through the double SMA: at t = 0 and from the rows where the filtered output rests on,
    q̇ … q⁽⁴⁾ are exactly 0 (the elastic feedforward's input at rest)."""
    r, q0, tr = _move(name)
    ref = TrajectoryReference(tr, filter=DoubleSma(0.002, 0.05, 0.03))
    s0 = ref.sample(0.0)
    assert np.all(s0.qd == 0.0) and np.all(s0.qdd == 0.0) and all(np.all(h == 0.0) for h in s0.higher)
    last = ref.derivs[:, -1]  # the table's last row: the filtered output at rest (sample() holds it afterwards)
    assert np.all(last[1:] == 0.0), np.abs(last[1:]).max(axis=1)
    s_end = ref.sample(ref.t[-1])
    assert np.all(s_end.qd == 0.0) and all(np.all(h == 0.0) for h in s_end.higher)


def test_the_pair_sums_are_the_stencils_while_moving():
    """While moving, the grouped sums are the same central differences (to rounding): against the left-to-right
    stencils on a smooth signal, and q⁽³⁾, q⁽⁴⁾ of a quartic exact to rounding."""
    T = 0.002
    f = DoubleSma(T, 0.02)
    tt = np.arange(200) * T
    x = np.stack([np.sin(3 * tt) + 0.3 * tt**2, 0.5 * tt**4 - tt], axis=1)
    d = f.derivatives(x, order=4)
    y = f.apply(x)
    yp = np.vstack([np.repeat(y[:1], 4, axis=0), y])
    ym2, ym1, y0, yp1, yp2 = (yp[i : i + y.shape[0]] for i in range(5))
    q3 = (yp2 - 2 * yp1 + 2 * ym1 - ym2) / (2 * T**3)
    q4 = (yp2 - 4 * yp1 + 6 * y0 - 4 * ym1 + ym2) / T**4
    scale = np.abs(y).max() * np.finfo(float).eps
    np.testing.assert_allclose(d[3], q3, rtol=0, atol=16 * scale / T**3)
    np.testing.assert_allclose(d[4], q4, rtol=0, atol=32 * scale / T**4)
    # a quartic: the 4th difference is 24·a exactly (up to rounding of y, scale/T⁴)
    a = 0.7
    quart = (a * tt**4)[:, None]
    dq = f.derivatives(quart, order=4)
    inner = slice(40, 190)  # past the start's padding, the filter's output one quartic
    np.testing.assert_allclose(dq[4, inner, 0], 24 * a, rtol=0, atol=64 * np.abs(quart).max() * np.finfo(float).eps / T**4)
