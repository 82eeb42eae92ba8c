"""TrajectoryReference: the public plan → servo reference chain (from a Trajectory or one plan)."""

import numpy as np
import pytest

import pitom
from pitom.control import Reference, TrajectoryReference
from pitom.errors import SimulationError
from pitom.motion import MoveJ, plan_motion
from pitom.path import JointLine
from pitom.planning import plan_segment
from pitom.shaping import DoubleSma


@pytest.fixture(scope="module")
def case():
    r = pitom.load_robot("planar2")
    q0 = np.array(r.configurations["start"])
    tr = plan_motion(r, q0, [MoveJ(q0 + [0.6, -0.4], 1.0, zone=0.1), MoveJ(q0 + [1.0, 0.2], 0.7)])
    return r, q0, tr


def test_unfiltered_reference_samples_the_trajectory(case):
    r, q0, tr = case
    ref = TrajectoryReference(tr)
    assert isinstance(ref, Reference) and ref.period == 0.002
    for t in (0.0, 0.1, 0.37, tr.duration * 0.9):
        smp = ref.sample(t)
        k = round(t / 0.002)
        q, qd, qdd = tr.at_time(k * 0.002)
        assert np.allclose(smp.q, q, atol=1e-14) and np.allclose(smp.qd, qd, atol=1e-14)
        assert np.allclose(smp.qdd, qdd, atol=1e-14) and len(smp.higher) == 2
    end = ref.sample(tr.duration + 1.0)
    assert np.allclose(end.q, tr.waypoints[-1]) and np.all(end.qd == 0) and np.all(end.higher[1] == 0)
    # q3 is the central difference of q̈ on the grid
    k = 100
    assert np.allclose(ref.derivs[3, k], (ref.derivs[2, k + 1] - ref.derivs[2, k - 1]) / 0.004)
    with pytest.raises(SimulationError):
        ref.sample(-0.1)
    for bad in ("x", None, 1j, 10**400):  # typed errors, not float()'s
        with pytest.raises(SimulationError, match="TrajectoryReference.sample"):
            ref.sample(bad)


def test_double_sma_reference_has_consistent_derivatives(case):
    r, q0, tr = case
    filt = DoubleSma(0.002, 0.05, 0.03)
    ref = TrajectoryReference(tr, filter=filt)
    assert ref.duration == pytest.approx(tr.duration + 0.08 + 2 * 0.002, abs=0.0021)
    d = ref.derivs
    T = 0.002
    # q̇ is the derivative of q (central differences of a smooth filtered signal), q⁽⁴⁾ of q⁽³⁾
    mid = slice(10, d.shape[1] - 10)
    num_qd = (d[0, 11:-9] - d[0, 9:-11]) / (2 * T)
    assert np.abs(num_qd - d[1, mid]).max() <= 1e-6 * max(1.0, np.abs(d[1]).max()) + 1e-9
    # q⁽³⁾ against the central difference of q̈: exact where q̈ is one quadratic piece, within T·max|q⁽⁴⁾|
    num_q3 = (d[2, 11:-9] - d[2, 9:-11]) / (2 * T)
    assert np.abs(num_q3 - d[3, mid]).max() <= 1.01 * T * np.abs(d[4]).max()
    assert np.all(np.isfinite(d[4])) and np.all(ref.sample(ref.duration + 0.01).higher[1] == 0)
    x0 = ref.start_state(r)
    g = r.gravity(q0)
    assert x0.shape == (8,) and np.allclose(x0[:2], q0) and np.all(x0[2:4] == 0)
    assert np.allclose(r.drive.stiffness * (x0[:2] - x0[4:6] / r.drive.gear_ratio), -g)


def test_reference_from_one_plan_and_its_path():
    r = pitom.load_robot("planar2")
    q0 = np.array(r.configurations["start"])
    path = JointLine(q0, q0 + [0.5, 0.3])
    plan = plan_segment(r, path, 0.0, 0.0)
    ref = TrajectoryReference(plan, path=path, derivatives=2)
    s, sd, _ = plan.at_time(0.1)
    q, dq, _ = path.evaluate(s)
    smp = ref.sample(0.1)
    assert np.allclose(smp.q, q) and np.allclose(smp.qd, dq * sd) and smp.higher == ()
    assert np.allclose(ref.sample(plan.duration + 0.5).q, path.q_end)


def test_planned_samples_and_rest_time(case):
    """``planned`` is the (held) filter input, ``planned_end`` the first tick ≥ the duration and
    ``rest_time`` the first tick with q at its final pose; the table ends with every order at rest."""
    r, q0, tr = case
    T = 0.002
    plain = TrajectoryReference(tr)
    k_end = int(np.ceil(tr.duration / T - 1e-9))
    assert plain.planned_end == pytest.approx(k_end * T, abs=1e-12) and plain.rest_time == plain.planned_end
    assert plain.planned.shape == (3, k_end + 1, 2) and np.array_equal(plain.planned, plain.derivs[:3])
    for filt in (DoubleSma(T, 0.05, 0.03), DoubleSma(T, 0.02)):
        ref = TrajectoryReference(tr, filter=filt)
        d, q_end = ref.derivs, tr.waypoints[-1]
        assert ref.planned.shape == (3, d.shape[1], 2) and np.allclose(ref.planned[0, k_end:], q_end, atol=1e-12)
        assert np.array_equal(ref.planned[:, : k_end + 1], plain.planned)
        assert ref.planned_end == plain.planned_end
        assert ref.duration <= ref.rest_time < ref.duration + T
        k = int(round(ref.rest_time / T))
        assert np.abs(d[0, k:] - q_end).max() <= 1e-12 and np.abs(d[0, k - 1] - q_end).max() > 1e-13
        # rounding of q (≈ 1e-15 rad) amplified by the stencil's 1/T^m
        for m in range(1, 5):
            assert np.abs(d[m, -1]).max() <= 16 * 1e-14 / T**m
