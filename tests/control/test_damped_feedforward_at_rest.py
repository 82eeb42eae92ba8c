"""Issue 11 leftovers, item 5: with joint damping D > 0 the elastic feedforward is exactly at rest at rest.

On a damped model the deflection δ = q_m^d/r − q^d is a state, K δ + D δ̇ = τ^d. Before, δ̇ = D⁻¹(τ^d − Kδ) at rest
was the rounding residual of τ − K·fl(τ/K) (at the first call δ = fl(τ/K)) or of the RK4 state's stall a few ulps
from the rest value after a motion: q̇_m^d ≈ ±1e-14..1e-13 rad/s, and the friction law's q̇_m > 0 test added a full
Coulomb torque to u_ff in a sign set by rounding. Now δ̇ = (K⁻¹τ^d − δ)(K/D) (the same ODE), and on a reference at
rest (τ^d constant) δ follows the ODE's closed form from the state where the rest began, so it reaches the rest
value fl(K⁻¹τ^d) itself and δ̇ = 0 exactly. Exact zeros are the contract (equal floats), not printed values."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.control import ElasticFeedforward, TrajectoryReference
from pitom.control.base import ReferenceSample
from pitom.motion import MoveJ, plan_motion
from pitom.shaping import DoubleSma

pytestmark = pytest.mark.portable  # exact zeros: rerun under another CPU target (make test-portable)

# D [N·m·s/rad]: planar2's of tests/control/test_feedforward.py (K/D = 815, 1055 1/s), heavy6 200 on every joint
# (K/D ≥ 430 1/s), puma560 K/500 (its K spans 5.7–51652 N·m/rad)
VARIANTS = (("planar2-vertical", [200.0, 50.0]), ("puma560", "K/500"), ("heavy6", [200.0] * 6))


def _damped(name, damping):
    robot = pitom.load_robot(name)
    if damping == "K/500":
        damping = robot.drive.stiffness / 500.0
    return robot.with_drive(damping=damping)


def _rest_sample(t, q):
    z = np.zeros_like(q)
    return ReferenceSample(t, q, z, z, (z, z))


@pytest.mark.parametrize("name, damping", VARIANTS)
def test_at_rest_from_the_first_call(name, damping):
    robot = _damped(name, damping)
    rng = np.random.default_rng(5)
    lo, hi = robot.limits.q_min, robot.limits.q_max
    for _ in range(25):
        q = rng.uniform(np.maximum(lo, -3.0), np.minimum(hi, 3.0))
        ff = ElasticFeedforward(robot)
        assert ff.damped
        for k in range(6):  # the first call and five servo ticks on, at rest
            m = ff.at(_rest_sample(0.0, q), 0.0004 * k)
            assert np.all(m.qd_m == 0.0) and np.all(m.qdd_m == 0.0), (k, m.qd_m, m.qdd_m)
            np.testing.assert_array_equal(m.u_ff, m.tau / robot.drive.gear_ratio)  # no Coulomb term (4.27)


@pytest.mark.parametrize("name, damping", VARIANTS)
def test_at_rest_after_a_motion(name, damping):
    """A MoveJ through the double SMA, the feedforward stepped at 0.4 ms through the motion and 0.3 s past the
    reference's rest: the deflection's transient decays (K/D ≥ 430 1/s here: the 36.7 time constants after which it
    is below the doubles' resolution take ≤ 86 ms) to the rest value itself and stays there, q̇_m^d = q̈_m^d = 0 and
    u_ff = r⁻¹τ^d from 0.2 s after the reference rests on; while moving q̇_m^d ≠ 0."""
    robot = _damped(name, damping)
    q0 = robot.configurations["qn" if "qn" in robot.configurations else next(iter(robot.configurations))]
    step = np.where(np.arange(robot.dof) % 2 == 0, 0.2, -0.15)
    tr = plan_motion(robot, q0, [MoveJ(q0 + step, 0.6)])
    ref = TrajectoryReference(tr, filter=DoubleSma(0.002, 0.05, 0.03))
    ff = ElasticFeedforward(robot)
    T = 0.0004
    n_end = int(np.ceil((ref.rest_time + 0.3) / T))
    settled = int(np.ceil((ref.rest_time + 0.2) / T))
    moving_seen = False
    for i in range(n_end + 1):
        t = i * T
        s = ref.sample(t)
        m = ff.at(s, t - s.t)
        if np.any(s.qd != 0.0):
            moving_seen = moving_seen or bool(np.any(m.qd_m != 0.0))
        if i >= settled:
            assert np.all(m.qd_m == 0.0) and np.all(m.qdd_m == 0.0), (t, m.qd_m)
            np.testing.assert_array_equal(m.u_ff, m.tau / robot.drive.gear_ratio)
    assert moving_seen
