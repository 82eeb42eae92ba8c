"""fix1 D6: the elastic feedforward (4.27) at rest adds no Coulomb friction.

At rest (q̇ = q̈ = q⁽³⁾ = q⁽⁴⁾ = 0) every Taylor point of the FULL option is q itself, so τ(±h) = τ(±2h) = τ(0)
bit for bit and τ̇^d, τ̈^d are exactly 0: q̇_m^d = r(q̇ + K⁻¹τ̇) = 0 and f_m(0) carries no Coulomb term. Before the fix
the stencil's left-to-right sum τ₋₂ − 8τ₋₁ + 8τ₁ − τ₂ left an ulp of G, q̇_m^d ≈ ±1e-15 rad/s, and the friction law's
``q̇_m > 0`` test added the full Coulomb torque (0.07–0.13 N·m on puma560's joints 2, 3), in a direction set by
rounding. Exact zeros here are the contract (the same inputs to the same RNEA, differences of equal floats), not
printed floats.
"""

import numpy as np
import pytest

pytestmark = pytest.mark.portable  # exact zeros: rerun under another CPU target and BLAS kernel (make test-portable)

from pitom.control import ElasticFeedforward, SecondDerivative, TrajectoryReference
from pitom.motion import MoveJ, plan_motion
from pitom.shaping import DoubleSma


def _rest(robot, q):
    z = np.zeros(robot.dof)
    return q, z, z, z, z


@pytest.mark.parametrize("name", ["puma560", "heavy6", "planar2_vertical"])
def test_motor_reference_at_rest_is_at_rest_without_coulomb(name, request):
    robot = request.getfixturevalue(name)
    rng = np.random.default_rng(11)
    lo, hi = robot.limits.q_min, robot.limits.q_max
    for _ in range(20):
        q = rng.uniform(np.maximum(lo, -3.0), np.minimum(hi, 3.0))
        m = ElasticFeedforward(robot).motor_reference(*_rest(robot, q))
        assert np.all(m.tau_d == 0.0) and np.all(m.tau_dd == 0.0)
        assert np.all(m.qd_m == 0.0) and np.all(m.qdd_m == 0.0)
        # u_ff = r⁻¹τ^d = r⁻¹G(q) (4.27): no Coulomb term (it would be ≥ min|f_c| > 1e-3 N·m off)
        g = robot.gravity(q) / robot.drive.gear_ratio
        np.testing.assert_allclose(m.u_ff, g, rtol=1e-12, atol=1e-12)
        assert np.all(np.abs(m.u_ff - m.tau / robot.drive.gear_ratio) == 0.0)


def test_user_trial_reference_before_and_after_the_motion(puma560):
    """The trial's case: a MoveJ on puma560 through the double SMA; at t = 0 and 1 s after the table the motor
    reference is at rest and u_ff holds gravity alone."""
    r = puma560
    q0 = r.configurations["qn"]
    tr = plan_motion(r, q0, [MoveJ(q0 + np.array([0.2, 0.1, -0.1, 0.1, 0.1, 0.1]), 0.5)])
    ref = TrajectoryReference(tr, filter=DoubleSma(0.002, 0.05, 0.03))
    coulomb = np.minimum(r.drive.coulomb_pos, -r.drive.coulomb_neg)
    assert coulomb.min() > 1e-3
    for t in (0.0, ref.t[-1] + 1.0):
        s = ref.sample(t)
        assert np.all(s.qd == 0.0) and np.all(s.qdd == 0.0) and np.all(s.higher[0] == 0.0)
        for mode in SecondDerivative:
            m = ElasticFeedforward(r, second_derivative=mode).at(s)
            assert np.all(m.qd_m == 0.0)
            off = np.abs(m.u_ff - r.gravity(s.q) / r.drive.gear_ratio - r.drive.motor_inertia * m.qdd_m)
            assert np.all(off < 1e-3 * coulomb)
