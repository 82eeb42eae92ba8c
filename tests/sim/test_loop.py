"""The multi-rate loop: order of events, zero-order holds, safety stop, encoders."""

import numpy as np
import pytest

import pitom
from pitom.control import CascadedPD, CascadedPDGains, FunctionReference, HoldReference
from pitom.errors import SimulationError
from pitom.sim import ElasticPlant, MotorEncoder, SafetyLimits, Simulator, StopReason, VelocityEstimate


@pytest.fixture(scope="module")
def robot():
    return pitom.load_robot("planar2-vertical")  # gravity is the point: static errors, unstable loops


class Recorder:
    """A controller that records what it sees and commands a time-varying torque."""

    def __init__(self, period, events):
        self.period = period
        self.events = events
        self.seen = []

    def reset(self, t0, m):
        self.events.append(("reset", t0))

    def command(self, t, m, ref):
        self.events.append(("control", t))
        self.seen.append((t, m.t, m.q_m.copy(), ref.t))
        return 0.01 * np.array([np.sin(50 * t), np.cos(30 * t)])


class RecordingReference(FunctionReference):
    def __init__(self, q0, events, period=2e-3):
        z = np.zeros_like(q0)
        super().__init__(lambda t: (q0 + 0.01 * t, z + 0.01, z), period)
        self.events = events

    def sample(self, t):
        self.events.append(("trajectory", t))
        return super().sample(t)


class RecordingEncoder(MotorEncoder):
    def __init__(self, dof, events):
        super().__init__(dof)
        self.events = events

    def measure(self, t, x):
        self.events.append(("measure", t))
        return super().measure(t, x)


def test_order_of_events_and_holds(robot):
    """measure → trajectory → control → hold → integrate, each block at its own period."""
    plant = ElasticPlant(robot)
    x0, _ = plant.static_equilibrium(robot.configuration("home"))
    events = []
    ctrl = Recorder(period=8e-4, events=events)  # servo at half the base rate: u held for 2 ticks
    sim = Simulator(plant, ctrl, RecordingReference(x0[:2], events), sensor=RecordingEncoder(2, events),
                    base_period=4e-4, safety=SafetyLimits(following_error=np.inf))
    res = sim.run(0.01, x0)
    assert res.completed and res.log.t.size == 26
    # the order within each tick
    names = [e[0] for e in events]
    assert names[:4] == ["measure", "reset", "trajectory", "control"]
    tick_events = [(n, t) for n, t in events if n != "reset"]
    for k in range(26):
        t = k * 4e-4
        mine = [n for n, tt in tick_events if abs(tt - t) < 1e-12]
        expect = ["measure"] + (["trajectory"] if k % 5 == 0 else []) + (["control"] if k % 2 == 0 else [])
        assert mine == expect, (k, mine)
    # the controller sees the measurement of the same tick and the reference sampled at or before it
    for t, tm, q_m, tref in ctrl.seen:
        assert tm == t
        assert tref == pytest.approx(np.floor(t / 2e-3 + 1e-9) * 2e-3)
    # u logged at t_k is the command of the latest servo tick (held), and x(t_k+1) = RK4(x(t_k), u_k)
    log = res.log
    for k in range(25):
        tc = (k // 2) * 8e-4
        cmd = 0.01 * np.array([np.sin(50 * tc), np.cos(30 * tc)])
        np.testing.assert_allclose(log.u[k], cmd, rtol=1e-15)
        np.testing.assert_array_equal(log.x[k + 1], plant.step(log.x[k], log.u[k], 4e-4))
    # the reference log is held between trajectory ticks
    for k in range(26):
        ts = (k // 5) * 2e-3
        np.testing.assert_allclose(log.q_ref[k], x0[:2] + 0.01 * ts, rtol=1e-15)
    np.testing.assert_allclose(log.t_ref, (np.arange(26) // 5) * 2e-3, rtol=1e-12)
    q_i, qd_i = log.reference_interpolated()  # the sample carried forward by its derivatives
    np.testing.assert_allclose(q_i, x0[:2] + 0.01 * log.t[:, None], rtol=1e-14)
    np.testing.assert_allclose(qd_i, 0.01, rtol=1e-14)
    # the measurement seen at tick k is the state at tick k
    for k, (t, tm, q_m, tref) in enumerate(ctrl.seen):
        np.testing.assert_array_equal(q_m, log.x[2 * k, 4:6])


def test_periods_must_be_multiples(robot):
    plant = ElasticPlant(robot)
    with pytest.raises(SimulationError, match="integer multiple"):
        Simulator(plant, Recorder(4e-4, []), HoldReference(np.zeros(2), period=1e-3 + 1e-5))
    with pytest.raises(SimulationError, match="duration"):
        Simulator(plant, Recorder(4e-4, []), HoldReference(np.zeros(2))).run(-1.0, np.zeros(8))
    with pytest.raises(SimulationError, match="x0"):
        Simulator(plant, Recorder(4e-4, []), HoldReference(np.zeros(2))).run(0.1, np.zeros(7))


class PositiveFeedback:
    """A deliberately unstable servo: u = +K (q_m − q_m^d) pushes away from the reference."""

    period = 4e-4

    def __init__(self, robot, gain):
        self.r = robot.drive.gear_ratio
        self.gain = gain

    def reset(self, t0, m):
        pass

    def command(self, t, m, ref):
        return self.gain * (m.q_m - self.r * ref.q) + self.gain * 0.01 * m.qd_m


def test_safety_stop_on_an_unstable_loop(robot):
    """An unstable loop ends with a stated reason within 0.5 s, never an overflow."""
    plant = ElasticPlant(robot)
    q0 = robot.configuration("home")
    x0 = plant.rest_state_for_motor(robot.drive.gear_ratio * q0)
    # a disturbance of motor 1 the friction cannot hold (positive feedback 2.5 N·m against its
    # 0.78 N·m Coulomb friction; a motor-speed kick of 1e-3 rad/s is inside Karnopp's stick band and
    # stops in one step, docs/simulation.md)
    x0[4] += 0.5
    sim = Simulator(plant, PositiveFeedback(robot, 5.0), HoldReference(q0))
    with np.errstate(all="raise"):  # no floating-point overflow may happen on the way
        res = sim.run(5.0, x0)
    assert res.reason in (StopReason.FOLLOWING_ERROR, StopReason.TORQUE_SATURATION)
    assert res.t_end < 0.5
    assert "joint" in res.message and res.joint in (1, 2)
    assert np.all(np.isfinite(res.log.x))


def test_saturation_and_runaway_stops(robot):
    plant = ElasticPlant(robot)
    q0 = robot.configuration("home")
    x0 = plant.rest_state_for_motor(robot.drive.gear_ratio * q0)
    # saturation: a huge following-error bound leaves only the saturation timer to act
    sim = Simulator(plant, PositiveFeedback(robot, 5.0), HoldReference(q0),
                    safety=SafetyLimits(following_error=np.inf, saturation_time=0.05, runaway_factor=1e6))
    x1 = x0.copy()
    x1[6] += 1e-3
    res = sim.run(5.0, x1)
    assert res.reason is StopReason.TORQUE_SATURATION
    assert res.log.saturated[-1].any()
    sat_run = np.flatnonzero(~res.log.saturated[:, res.joint - 1])
    assert res.t_end - res.log.t[sat_run[-1]] == pytest.approx(0.05, abs=2 * 4e-4)
    # runaway: the motor speed bound catches divergence before anything overflows
    sim = Simulator(plant, PositiveFeedback(robot, 5.0), HoldReference(q0),
                    safety=SafetyLimits(following_error=np.inf, saturation_time=np.inf, runaway_factor=2.0))
    res = sim.run(5.0, x1)
    assert res.reason is StopReason.RUNAWAY and "runaway" in res.message


class NaNController:
    period = 4e-4

    def reset(self, t0, m):
        pass

    def command(self, t, m, ref):
        return np.array([np.nan, 0.0]) if t > 0.01 else np.zeros(2)


def test_non_finite_command_stops_the_run(robot):
    plant = ElasticPlant(robot)
    x0, _ = plant.static_equilibrium(robot.configuration("home"))
    res = Simulator(plant, NaNController(), HoldReference(x0[:2]),
                    safety=SafetyLimits(following_error=np.inf, saturation_time=0.02)).run(1.0, x0)
    # a NaN torque is refused by the drive (zero output) and stops the run at once, naming the controller
    assert res.reason is StopReason.NON_FINITE and res.joint == 1
    assert "NaNController commanded a non-finite motor torque" in res.message
    first = int(np.ceil(0.01 / 4e-4 + 1e-9))  # the first servo tick with t > 0.01 s
    assert res.t_end == pytest.approx(first * 4e-4) and res.log.t.size == first + 1
    assert np.all(np.isfinite(res.log.u)) and res.log.u[-1, 0] == 0.0


def test_pd_holds_a_pose_with_the_predicted_static_error(robot):
    """At rest under (3.6)+(3.9): u_ff + K_v K_p e_m = τ_spring / r = G(q_r)/r, and the links sag in
    the springs, so the motor error settles at e_m = (G(q_r) − G(q^d)) / (r K_v K_p)."""
    plant = ElasticPlant(robot, friction=False)
    q0 = robot.configuration("home")
    x0 = plant.rest_state_for_motor(robot.drive.gear_ratio * (q0 + 0.01))
    gains = CascadedPDGains.by_bandwidth(robot, q0)
    ctrl = CascadedPD(robot, gains)
    res = Simulator(plant, ctrl, HoldReference(q0)).run(5.0, x0)  # the link mode is damped only via the motor
    assert res.completed
    r = robot.drive.gear_ratio
    q_r = res.log.q_r[-1]
    e_m = (robot.gravity(q_r) - robot.gravity(q0)) / (r * gains.kv * gains.kp)
    np.testing.assert_allclose(r * q0 - res.log.q_m[-1], e_m, rtol=1e-2)
    assert np.max(np.abs(res.log.qd_r[-50:])) < 1e-5


def test_encoder_quantization_noise_and_difference_velocity():
    x = np.zeros(8)
    x[4:6] = [1.00001, -2.5]  # motor positions
    x[6:8] = [3.0, -1.0]
    enc = MotorEncoder(2, counts_per_rev=4096)
    m = enc.measure(0.0, x)
    res = 2 * np.pi / 4096
    assert np.all(np.abs(m.q_m - x[4:6]) < res) and np.allclose(m.q_m / res, np.round(m.q_m / res))
    a = MotorEncoder(2, position_noise=1e-3, velocity_noise=1e-2, seed=7)
    b = MotorEncoder(2, position_noise=1e-3, velocity_noise=1e-2, seed=7)
    ma, mb = a.measure(0.0, x), b.measure(0.0, x)
    np.testing.assert_array_equal(ma.q_m, mb.q_m)
    assert not np.array_equal(ma.q_m, x[4:6])
    d = MotorEncoder(2, velocity=VelocityEstimate.DIFFERENCE)
    d.measure(0.0, x)
    x2 = x.copy()
    x2[4:6] += x[6:8] * 4e-4
    np.testing.assert_allclose(d.measure(4e-4, x2).qd_m, x[6:8], rtol=1e-9)
    with pytest.raises(SimulationError):
        MotorEncoder(2, counts_per_rev=-5)


class WrongShape:
    period = 4e-4

    def reset(self, t0, m):
        pass

    def command(self, t, m, ref):
        return [0.0, 0.0, 0.0]


def test_a_command_of_the_wrong_shape_is_a_typed_error(robot):
    plant = ElasticPlant(robot)
    x0, _ = plant.static_equilibrium(robot.configuration("home"))
    with pytest.raises(SimulationError, match=r"shape \(3,\)"):
        Simulator(plant, WrongShape(), HoldReference(x0[:2])).run(0.01, x0)


def test_a_run_whose_log_does_not_fit_is_refused_before_allocating(robot):
    """User trial 3, F4: run(1e9) was numpy's untyped MemoryError (18 TiB); `pitom study … --settle 1e9` a
    traceback. The log's size is checked against Simulator.max_log_bytes before anything is allocated."""
    q = robot.configuration("home") if "home" in robot.configurations else np.zeros(robot.dof)
    plant = ElasticPlant(robot)
    x0 = plant.static_equilibrium(q)[0]
    sim = Simulator(plant, CascadedPD(robot, CascadedPDGains.by_bandwidth(robot, q)), HoldReference(q))
    with pytest.raises(SimulationError, match=r"1e\+09 s at the base period .* GiB, more than Simulator.max_log_bytes"):
        sim.run(1e9, x0)
    sim.max_log_bytes = 10_000  # (an instance's own cap) a 0.1 s run of this 2-axis robot needs ≈ 45 kB
    with pytest.raises(SimulationError, match="max_log_bytes"):
        sim.run(0.1, x0)
    sim.max_log_bytes = 100_000
    assert sim.run(0.1, x0).reason is StopReason.COMPLETED
