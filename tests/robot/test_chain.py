"""The compiled chain's one owner (pitom.robot.chain): the backend each part uses and why, checked once per
robot, chosen with KernelBackend; PINOCCHIO forced runs Pinocchio in path, planning and sim."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pitom
from pitom.errors import PitomError, PlanningError, RobotModelError, SimulationError
from pitom.robot import KernelBackend, Robot, _kernels, chain as C, compiled_chain

COMPILED, PINOCCHIO = KernelBackend.COMPILED, KernelBackend.PINOCCHIO


@pytest.fixture(scope="module")
def puma560():
    return pitom.load_robot("puma560")


def _twin(robot, model=None, name="twin"):
    """The robot's data under a new Robot object (not yet in any per-robot cache)."""
    return Robot(name, pin.Model(robot.model) if model is None else model, robot._tcp_joint, robot._flange,
                 robot._tool, robot.drive, robot.limits)


def test_auto_compiles_a_dh_robot_and_says_why(puma560):
    ch = puma560.kernels
    assert ch is compiled_chain(puma560) is puma560.kernels  # one record per robot
    assert puma560.kernel_backend is KernelBackend.AUTO and ch.requested is KernelBackend.AUTO
    for part in (ch.kinematics, ch.dynamics):
        assert part.backend is COMPILED and part.compiled and part.requested is KernelBackend.AUTO
        assert "Pinocchio" in part.reason and part.arrays is not None
    assert "fk, J and J̇" in ch.kinematics.reason and "(5.4)" in ch.dynamics.reason
    a = ch.dynamics.arrays
    assert a.parent.shape == (6,) and a.frame.shape == (13,) and a.drive.shape == (4, 6)
    np.testing.assert_array_equal(a.geom, _kernels.model_arrays(puma560.model)[1])
    assert puma560.copy().kernels is not ch  # another robot object: its own record
    forced = puma560.with_kernel_backend("compiled")
    assert forced.kernel_backend is COMPILED and forced.kernels.requested is COMPILED
    assert all(p.backend is COMPILED and p.requested is COMPILED for p in (forced.kernels.kinematics, forced.kernels.dynamics))
    assert forced.kernels.select("dynamics", "pinocchio").backend is PINOCCHIO  # a consumer's own choice wins
    assert puma560.kernel_backend is KernelBackend.AUTO  # the original is unchanged (Robot is immutable)


def test_a_model_supports_refuses_takes_pinocchio_under_auto_and_compiled_raises(puma560):
    from robot_variants_support import unaligned_twin

    twin = unaligned_twin(puma560, "unaligned")
    assert not _kernels.supports(twin.model, dynamics=False)
    for part in (twin.kernels.kinematics, twin.kernels.dynamics):
        assert part.backend is PINOCCHIO and part.arrays is None and part.requested is KernelBackend.AUTO
        assert "JointModelRevoluteUnaligned" in part.reason and "joint 1" in part.reason
    with pytest.raises(RobotModelError, match="compiled kinematics kernels cannot be used.*JointModelRevoluteUnaligned"):
        twin.with_kernel_backend("compiled")
    assert twin.kernels.select("dynamics", "pinocchio").reason.startswith("requested")


def test_armature_compiles_the_kinematics_only(puma560):
    model = pin.Model(puma560.model)
    model.armature = np.full(6, 0.5)
    arm = _twin(puma560, model, "armature")
    assert arm.kernels.kinematics.backend is COMPILED
    assert arm.kernels.dynamics.backend is PINOCCHIO and "armature" in arm.kernels.dynamics.reason
    with pytest.raises(RobotModelError, match="compiled dynamics kernels cannot be used.*armature"):
        arm.with_kernel_backend(KernelBackend.COMPILED)
    with pytest.raises(SimulationError, match="armature"):
        pitom.sim.ElasticPlant(arm, backend="compiled")


def test_kernels_that_disagree_are_recorded_and_refused(puma560, monkeypatch):
    real = _kernels.model_arrays

    def arrays(model):
        parent, geom = real(model)
        geom = geom.copy()
        geom[9 * parent.size + 3 * 2] += 1e-3  # joint 3's placement, x: 1 mm off
        return parent, geom

    monkeypatch.setattr(_kernels, "model_arrays", arrays)
    robot = _twin(puma560)
    for name, part in (("TCP pose", robot.kernels.kinematics), ("m", robot.kernels.dynamics)):
        assert part.backend is PINOCCHIO and part.arrays is None
        assert f"{name} " in part.reason and "differs from Pinocchio's at check configuration" in part.reason
    with pytest.raises(PlanningError, match="differs from Pinocchio"):
        pitom.planning.dynamics.DynamicsEvaluator(robot, backend="compiled")


def test_the_check_runs_once_per_robot(puma560, monkeypatch):
    calls = []
    real = C.pinocchio_path_dynamics
    monkeypatch.setattr(C, "pinocchio_path_dynamics", lambda *a: calls.append(1) or real(*a))
    robot = _twin(puma560)
    from pitom.planning.dynamics import DynamicsEvaluator

    DynamicsEvaluator(robot), DynamicsEvaluator(robot), pitom.sim.ElasticPlant(robot), robot.kernels.dynamics
    assert len(calls) == 3  # the three seeded configurations, once
    robot.with_kernel_backend("pinocchio").kernels.dynamics
    assert len(calls) == 3  # PINOCCHIO: nothing checked (nor compiled)


@pytest.mark.parametrize("bad", ["numba", 1, None, "Compiled"])
def test_a_bad_backend_is_a_typed_error_naming_the_values(puma560, bad):
    from pitom.planning.dynamics import DynamicsEvaluator

    allowed = "'auto', 'compiled', 'pinocchio'"
    cases = [(RobotModelError, lambda: puma560.with_kernel_backend(bad)),
             (SimulationError, lambda: pitom.sim.ElasticPlant(puma560, backend=bad))]
    if bad is not None:  # None: the robot's choice, where a backend is optional
        cases.append((PlanningError, lambda: DynamicsEvaluator(puma560, backend=bad)))
        cases.append((RobotModelError, lambda: puma560.kernels.select("kinematics", bad)))
    for err, make in cases:
        with pytest.raises(err, match=allowed) as info:
            make()
        assert isinstance(info.value, PitomError)
    with pytest.raises(RobotModelError, match="unknown chain part"):
        puma560.kernels.select("plant")


def test_pinocchio_forced_runs_pinocchio_in_path_planning_and_sim(puma560, monkeypatch):
    """A robot with kernel_backend PINOCCHIO: with every compiled entry point of path, planning and plant made
    to fail, a Cartesian line evaluates, plans and simulates — to the compiled robot's answers."""
    from pitom.path import CartesianLine, _compiled as path_compiled
    from pitom.planning import plan_segment
    from pitom.sim import ElasticPlant, _compiled as sim_compiled

    slow = puma560.with_kernel_backend("pinocchio")
    assert slow.kernel_backend is PINOCCHIO and slow.copy().kernel_backend is PINOCCHIO
    q0 = np.array([0.3, -0.6, 0.4, 0.2, 0.9, -0.1])
    X1 = puma560.fk(q0 + np.array([0.25, 0.15, -0.2, 0.1, -0.15, 0.2]))
    fast_seg = CartesianLine(puma560, puma560.fk(q0), X1, q0)
    fast_plan = plan_segment(puma560, fast_seg, 0.0, 0.0)
    fast_plant = ElasticPlant(puma560)
    x0, u0 = fast_plant.static_equilibrium(q0)
    fast_x = fast_plant.step(x0, u0 + 0.5, 1e-3)
    s = np.linspace(0.0, 1.0, 7)
    fast_f = fast_seg.evaluate(s)
    assert fast_seg._prm is not None and fast_plant.options.backend is COMPILED
    # the plant's explicit choice overrides the robot's
    assert ElasticPlant(slow, backend="compiled").options.backend is COMPILED

    def boom(*a, **k):
        raise AssertionError("a compiled kernel ran under backend PINOCCHIO")

    for mod, names in ((_kernels, ("path_dynamics_point", "path_dynamics_many", "path_dynamics_into", "tcp_kinematics",
                                   "tcp_jacobian_dot")),
                       (path_compiled, ("cartesian_points", "cartesian_point", "check_grid")),
                       (sim_compiled, ("aba", "rk4", "rk4_checked", "derivatives"))):
        for name in names:
            monkeypatch.setattr(mod, name, boom)
    seg = CartesianLine(slow, slow.fk(q0), X1, q0)
    assert seg._prm is None and seg._kin.backend is PINOCCHIO and seg._kin.chain is None
    for a, b in zip(seg.evaluate(s), fast_f):
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * max(1.0, np.abs(b).max()))
    plan = plan_segment(slow, seg, 0.0, 0.0)
    assert plan.t_f == pytest.approx(fast_plan.t_f, rel=1e-9)
    plant = ElasticPlant(slow)
    assert plant.options.backend is PINOCCHIO and plant.backend_reason.startswith("requested")
    np.testing.assert_allclose(plant.step(x0, u0 + 0.5, 1e-3), fast_x, rtol=1e-10, atol=1e-12)
