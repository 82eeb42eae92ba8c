"""Path dynamics (5.4), velocity limit (5.7), acceleration bounds (5.8): identities and brute force."""

from __future__ import annotations

import numpy as np
import pytest

from pitom.planning.dynamics import (
    DynamicsEvaluator,
    acceleration_bounds,
    check_state_feasible,
    velocity_limit,
)
from pitom.errors import PlanningError
from pitom.planning import _core
from pitom.robot import KernelBackend


@pytest.mark.parametrize("name", ["planar2", "puma560"])
def test_path_dynamics_equals_inverse_dynamics(name, planar2, puma560):
    """m s̈ + b ṡ² + d ṡ + e = robot.inverse_dynamics(f, f'ṡ, f's̈ + f''ṡ²) for ṡ > 0 (5.2)/(5.4)."""
    robot = planar2 if name == "planar2" else puma560
    rng = np.random.default_rng(3)
    ev = DynamicsEvaluator(robot)
    for _ in range(20):
        q = rng.uniform(-2, 2, robot.dof)
        dq = rng.uniform(-2, 2, robot.dof)
        ddq = rng.uniform(-3, 3, robot.dof)
        dq[rng.integers(robot.dof)] = 0.0  # a joint that does not move: no Coulomb term
        dyn = ev.at(0.5, q, dq, ddq)
        for sd, sdd in ((0.7, 1.3), (2.1, -4.0), (1e-3, 0.0)):
            tau = robot.inverse_dynamics(q, dq * sd, dq * sdd + ddq * sd**2)
            np.testing.assert_allclose(dyn.torque(sd, sdd), tau, rtol=1e-11, atol=1e-9)
    assert ev.count == 20


def test_batch_equals_single(puma560):
    rng = np.random.default_rng(4)
    ev = DynamicsEvaluator(puma560)
    Q, DQ, DDQ = (rng.uniform(-1, 1, (5, 6)) for _ in range(3))
    batch = ev.at(np.linspace(0, 1, 5), Q, DQ, DDQ)
    for k in range(5):
        one = ev.at(0.0, Q[k], DQ[k], DDQ[k])
        for f in ("m", "b", "d", "e"):
            np.testing.assert_allclose(getattr(batch, f)[k], getattr(one, f), rtol=1e-13, atol=1e-12)
    assert ev.count == 10


def test_velocity_limit():
    qd = np.array([2.0, 3.0])
    assert velocity_limit(np.array([1.0, -1.0]), qd) == 2.0
    assert velocity_limit(np.array([0.0, -6.0]), qd) == 0.5
    assert velocity_limit(np.array([0.0, 0.0]), qd) == np.inf
    np.testing.assert_allclose(velocity_limit(np.array([[4.0, 1.0], [0.1, 1.5]]), qd), [0.5, 2.0])


@pytest.mark.parametrize("name", ["planar2", "puma560"])
def test_acceleration_bounds_brute_force(name, planar2, puma560):
    """At s̈_max (s̈_min) one joint saturates its limit and all are within; beyond them some joint violates."""
    robot = planar2 if name == "planar2" else puma560
    tau = robot.limits.tau_max
    rng = np.random.default_rng(8)
    ev = DynamicsEvaluator(robot)
    n_checked = 0
    for _ in range(40):
        dyn = ev.at(0.0, rng.uniform(-2, 2, robot.dof), rng.uniform(-1, 1, robot.dof), rng.uniform(-1, 1, robot.dof))
        sd = rng.uniform(0, 1.0)
        lo, hi, jlo, jhi = acceleration_bounds(dyn, sd, tau)
        assert (lo, hi) == pytest.approx(_core.bounds(dyn.m, dyn.b, dyn.d, dyn.e, tau, sd), rel=1e-14)
        if lo > hi:
            continue
        n_checked += 1
        for a, j in ((hi, jhi), (lo, jlo)):
            t = dyn.torque(sd, a)
            assert np.all(np.abs(t) <= tau * (1 + 1e-12))
            assert abs(abs(t[j]) - tau[j]) <= 1e-9 * tau[j]
        span = hi - lo + 1.0
        assert np.any(np.abs(dyn.torque(sd, hi + 1e-6 * span)) > tau)
        assert np.any(np.abs(dyn.torque(sd, lo - 1e-6 * span)) > tau)
    assert n_checked >= 20


def test_gravity_beyond_limit_raises(planar2_vertical):
    planar2 = planar2_vertical  # gravity is the point
    ev = DynamicsEvaluator(planar2)
    dq = np.array([1.0, 0.0])
    dyn = ev.at(0.0, np.array([0.0, 0.0]), dq, np.zeros(2))  # arm horizontal: joint 1 holds ~307 N·m
    g1 = 9.81 * (10 * 0.36 + 21 * (0.72 + 0.6))  # hand check of G_1 at q = 0 (Table 5.1 masses)
    assert dyn.g[0] == pytest.approx(g1, rel=1e-12)
    check_state_feasible(dyn, planar2.limits.tau_max, "start")
    with pytest.raises(PlanningError, match="joint 1"):
        check_state_feasible(dyn, 0.55 * planar2.limits.tau_max, "start")  # 279 N·m < 307 N·m
    check_state_feasible(dyn, 0.55 * planar2.limits.tau_max, "start", at_rest=False)  # moving: may fall


@pytest.mark.parametrize("name", ["planar2", "puma560"])
def test_compiled_single_point_equals_the_pinocchio_path(name, planar2, puma560):
    """The compiled one-point DT (pitom.robot._kernels) against the Pinocchio passes it replaced (the
    evaluator's PINOCCHIO backend, forced here): same PathDynamics fields to 1e-12 relative to each quantity (m and
    b of the fallback carry the rounding of G, rnea(q, 0, f') − G), same count, same inputs kept."""
    robot = planar2 if name == "planar2" else puma560
    fast, slow = DynamicsEvaluator(robot), DynamicsEvaluator(robot, backend="pinocchio")
    assert fast._kargs is not None and fast.backend is KernelBackend.COMPILED
    assert slow._kargs is None and slow.backend is KernelBackend.PINOCCHIO
    rng = np.random.default_rng(9)
    for k in range(30):
        q, dq, ddq = rng.uniform(-3, 3, (3, robot.dof))
        dq[rng.integers(robot.dof)] = 0.0
        a, b = fast.at(0.1 * k, q, dq, ddq), slow.at(0.1 * k, q, dq, ddq)
        assert type(a) is type(b) and a.s == b.s and a.s.dtype == np.float64 and a.s.shape == ()
        for f in ("q", "dq_ds", "d2q_ds2", "d", "e", "g"):
            assert np.abs(getattr(a, f) - getattr(b, f)).max() <= 1e-12 * max(np.abs(getattr(b, f)).max(), 1e-300), f
        for f in ("m", "b"):
            assert np.abs(getattr(a, f) - getattr(b, f)).max() <= 1e-12 * max(np.abs(getattr(b, f)).max(), np.abs(b.g).max())
        assert all(getattr(a, f).shape == (robot.dof,) for f in ("m", "b", "d", "e", "g"))
    assert fast.count == slow.count == 30
    one = fast.at(0.5, list(q), tuple(dq), ddq.astype(np.float32))  # sequences and other dtypes: converted
    assert isinstance(one.q, np.ndarray) and one.q.dtype == np.float64 and fast.count == 31
    np.testing.assert_allclose(one.m, fast.at(0.5, q, dq, ddq.astype(np.float32).astype(float)).m, rtol=1e-15)
    strided = np.stack([q, dq, ddq], 1)  # non-contiguous rows
    np.testing.assert_array_equal(fast.at(0.5, strided[:, 0], strided[:, 1], strided[:, 2]).b, fast.at(0.5, q, dq, ddq).b)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_single_point_non_finite_input_raises(bad, puma560):
    from pitom.errors import PathError

    ev = DynamicsEvaluator(puma560)
    for k in range(3):
        args = [np.zeros(6), np.ones(6), np.zeros(6)]
        args[k] = args[k].copy()
        args[k][2] = bad
        with pytest.raises(PathError, match="non-finite"):
            ev.at(0.25, *args)
    assert ev.count == 0


def test_many_equals_on_both_backends_and_refuses_non_finite_rows(puma560):
    """DynamicsEvaluator.many (the dense guarantee's batch DT): the compiled batch and the Pinocchio passes per row
    (the PINOCCHIO backend's fallback through ``at``) give the same m, b, d, e, g to 1e-12 (relative to each
    quantity, m and b to G's scale as above) and count one DT per row; a non-finite row raises PathError on both
    backends, and on the Pinocchio single-point path too, before any DT is counted."""
    from pitom.errors import PathError

    fast, slow = DynamicsEvaluator(puma560), DynamicsEvaluator(puma560, backend="pinocchio")
    rng = np.random.default_rng(12)
    Q, DQ, DDQ = rng.uniform(-2, 2, (3, 7, 6))
    DQ[3, 2] = 0.0  # a joint at rest in one row: no Coulomb term there
    a, b = fast.many(Q, DQ, DDQ), slow.many(Q, DQ, DDQ)
    for k, f in enumerate("mbdeg"):
        assert a[k].shape == b[k].shape == (7, 6)
        scale = max(np.abs(b[k]).max(), np.abs(b[4]).max()) if f in "mb" else max(np.abs(b[k]).max(), 1e-300)
        assert np.abs(a[k] - b[k]).max() <= 1e-12 * scale, f
    assert fast.count == slow.count == 7
    DQ[4, 1] = np.nan
    for ev in (fast, slow):
        with pytest.raises(PathError, match="non-finite"):
            ev.many(Q, DQ, DDQ)
    with pytest.raises(PathError, match="non-finite"):
        slow.at(0.5, Q[4], DQ[4], DDQ[4])
    assert fast.count == slow.count == 7


def test_other_joint_types_use_the_pinocchio_passes(puma560):
    """A model with JointModelRevoluteUnaligned joints about z (the same dynamics, not the kernels' joint
    type): the evaluator falls back to Pinocchio and agrees with the compiled evaluation of puma560."""
    from robot_variants_support import unaligned_twin

    twin = unaligned_twin(puma560, "twin")
    slow, fast = DynamicsEvaluator(twin), DynamicsEvaluator(puma560)
    assert slow._kargs is None and fast._kargs is not None
    rng = np.random.default_rng(10)
    for _ in range(10):
        q, dq, ddq = rng.uniform(-2, 2, (3, 6))
        a, b = fast.at(0.0, q, dq, ddq), slow.at(0.0, q, dq, ddq)
        for f in ("m", "b", "d", "e", "g"):
            assert np.abs(getattr(a, f) - getattr(b, f)).max() <= 1e-12 * max(np.abs(getattr(b, f)).max(), np.abs(b.g).max())
    assert slow.count == fast.count == 10


def _twin(robot, model, name="twin"):
    from pitom.robot import Robot

    return Robot(name, model, robot._tcp_joint, robot._flange, robot._tool, robot.drive, robot.limits)


def test_armature_takes_the_pinocchio_passes(puma560):
    """Pinocchio's rnea adds model.armature to M's diagonal, the kernel does not model it: a model with
    armature 0.5 takes the Pinocchio passes, whose M f' and b carry 0.5 f' and 0.5 f'' more (the kernel's
    answer was off by 0.65 N·m here)."""
    import pinocchio as pin

    model = pin.Model(puma560.model)
    model.armature = np.full(6, 0.5)
    arm = DynamicsEvaluator(_twin(puma560, model))
    plain = DynamicsEvaluator(puma560)
    assert arm._kargs is None and plain._kargs is not None
    rng = np.random.default_rng(11)
    for _ in range(5):
        q, dq, ddq = rng.normal(size=(3, 6))
        a, b = arm.at(0.0, q, dq, ddq), plain.at(0.0, q, dq, ddq)
        np.testing.assert_allclose(a.m, b.m + 0.5 * dq, rtol=0, atol=1e-12 * np.abs(b.m).max() + 1e-12)
        np.testing.assert_allclose(a.b, b.b + 0.5 * ddq, rtol=0, atol=1e-12 * np.abs(b.b).max() + 1e-12)
        np.testing.assert_allclose(a.g, b.g, rtol=1e-13, atol=1e-12)


@pytest.mark.parametrize("what", ["placement", "inertia", "drive"])
def test_a_kernel_that_disagrees_with_pinocchio_is_not_used(puma560, monkeypatch, what):
    """The kernel's model data checked against Pinocchio at the first use per robot: kernel arrays that
    do not describe the robot (a joint placement off by 1 mm, a link mass 1 % heavy, a reflected motor
    inertia 1 % off) are caught and the evaluator takes the Pinocchio passes, with Pinocchio's answers."""
    import pinocchio as pin

    from pitom.planning import dynamics as D
    from pitom.robot import _kernels

    ref = D.DynamicsEvaluator(puma560)  # before the patch
    assert ref._kargs is not None
    real_arrays, real_rows = _kernels.model_arrays, _kernels.drive_rows

    def arrays(model):
        parent, geom = real_arrays(model)
        geom = geom.copy()
        n = parent.size
        if what == "placement":
            geom[9 * n + 3 * 2] += 1e-3  # joint 3's placement, x
        elif what == "inertia":
            geom[12 * n + 36 * 2 : 12 * n + 36 * 3] *= 1.01  # link 3's spatial inertia
        return parent, geom

    def rows(drive):
        r = real_rows(drive).copy()
        if what == "drive":
            r[0] *= 1.01
        return r

    monkeypatch.setattr(_kernels, "model_arrays", arrays)
    monkeypatch.setattr(_kernels, "drive_rows", rows)
    robot = _twin(puma560, pin.Model(puma560.model))  # a fresh robot: not yet checked
    ev = D.DynamicsEvaluator(robot)
    assert ev._kargs is None
    assert D.DynamicsEvaluator(robot)._kargs is None  # the check's result is kept per robot
    q, dq, ddq = np.random.default_rng(12).normal(size=(3, 6))
    a, b = ev.at(0.0, q, dq, ddq), ref.at(0.0, q, dq, ddq)
    for f in ("m", "b", "d", "e", "g"):
        assert np.abs(getattr(a, f) - getattr(b, f)).max() <= 1e-12 * max(np.abs(getattr(b, f)).max(), np.abs(b.g).max())
