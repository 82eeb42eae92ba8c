"""Infeasible or malformed requests raise typed errors (PlanningError / PathError), never None."""

from __future__ import annotations

import types

import numpy as np
import pytest

import pitom.planning
from pitom.errors import PathError, PitomError, PlanningError
from pitom.path import JointLine
from pitom.planning import plan_segment


def test_gravity_beyond_limit_at_the_start_pose(planar2_vertical):
    planar2 = planar2_vertical  # gravity is the point
    path = JointLine([0.0, 0.0], [0.5, 0.5])  # starts horizontal: |G_1| ≈ 307 N·m
    plan_segment(planar2, path)
    with pytest.raises(PlanningError, match="gravity alone exceeds the torque limit at s = 0.*joint 1"):
        plan_segment(planar2, path, torque_scale=0.55)


@pytest.mark.parametrize("kw", [dict(sd0=np.nan), dict(sdf=np.inf), dict(sd0=-0.1), dict(sdf="fast"),
                                dict(torque_scale=0.0), dict(torque_scale=-1.0), dict(torque_scale=np.nan),
                                dict(torque_scale=1.5), dict(verify="yes"), dict(klc_knots=1), dict(klc_knots=3.0)])
def test_bad_arguments(planar2, kw):
    path = JointLine([0.0, 1.0], [0.5, 0.5])
    with pytest.raises(PlanningError):
        plan_segment(planar2, path, **kw)


def test_dof_mismatch(planar2, puma560):
    with pytest.raises(PlanningError, match="dof"):
        plan_segment(puma560, JointLine([0.0, 1.0], [0.5, 0.5]))


@pytest.mark.parametrize("field", ["tau_max", "qd_max"])
@pytest.mark.parametrize("value", [0.0, -1.0, np.nan])
def test_non_positive_limits(planar2, field, value):
    lim = {"tau_max": np.array(planar2.limits.tau_max), "qd_max": np.array(planar2.limits.qd_max)}
    lim[field][1] = value
    fake = types.SimpleNamespace(dof=2, name="fake", model=planar2.model, drive=planar2.drive,
                                 limits=types.SimpleNamespace(**lim))
    with pytest.raises(PlanningError, match=field):
        plan_segment(fake, JointLine([0.0, 1.0], [0.5, 0.5]))


def test_non_finite_path(planar2):
    class Broken:
        dof = 2

        def evaluate(self, s):
            s = np.asarray(s, dtype=float)
            q = np.full((s.size, 2), np.nan) if s.ndim else np.full(2, np.nan)
            return q, q, q

    with pytest.raises(PathError):
        plan_segment(planar2, Broken())


def test_errors_are_pitom_errors():
    assert issubclass(PlanningError, PitomError) and issubclass(PlanningError, ValueError)


@pytest.mark.parametrize("name", ["sd0", "sdf", "torque_scale"])
@pytest.mark.parametrize("value", ["1", b"1", True, np.True_, 1 + 0j, None, [1.0], np.array([1.0])])
def test_non_real_scalars_rejected(planar2, name, value):
    """Review of issue 4, finding 3: plan_segment(r, p, "1", 0) used to be planned as sd0 = 1.0."""
    path = JointLine([0.0, 0.5], [0.4, 0.9])
    kw = {"sd0": 0.0, "sdf": 0.0, "torque_scale": 1.0, name: value}
    with pytest.raises(PlanningError, match=f"{name} must be a real number"):
        plan_segment(planar2, path, **kw)


@pytest.mark.parametrize("value", [1, 1.0, np.float32(1.0), np.int64(1), np.array(1.0)])
def test_real_scalars_accepted(planar2, value):
    path = JointLine([0.0, 0.5], [0.4, 0.9])
    ref = plan_segment(planar2, path, 1.0, 0.0)
    assert plan_segment(planar2, path, value, 0.0).duration == ref.duration
    assert plan_segment(planar2, path, 0.0, 0.0, torque_scale=value).duration == plan_segment(planar2, path).duration


@pytest.mark.parametrize("sd", [0.0, 1.0])
@pytest.mark.parametrize("length", [1e-12, 5e-12])
def test_degenerate_path_raises_clearly(planar2_vertical, sd, length):
    """Review of issue 4, finding 3: a 1e-12 rad JointLine (JointLine itself accepts it) raised "zero speed
    over a finite distance" after divide-by-zero RuntimeWarnings; now a PlanningError naming the
    degenerate (zero-length) path, and no warning at all."""
    planar2 = planar2_vertical  # gravity is the point
    import warnings

    q0 = np.array(planar2.configurations["start"], dtype=float)
    path = JointLine(q0, q0 + length)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(PlanningError, match=r"degenerate \(zero-length\) path"):
            plan_segment(planar2, path, sd, sd)


def test_short_but_resolvable_path_still_plans(planar2):
    """1e-10 rad is short but its m = M f' is resolved: a plan (warning-free), duration ~ 8.3e-6 s."""
    import warnings

    q0 = np.array(planar2.configurations["start"], dtype=float)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        plan = plan_segment(planar2, JointLine(q0, q0 + 1e-10), 0.0, 0.0)
    assert 0 < plan.duration < 1e-4


@pytest.mark.parametrize("kw", [{}, {"mode": pitom.planning.PlannerMode.THESIS}, {"boundary_slopes": True}])
def test_no_tvp_even_at_rest_names_the_joint_and_s_where_e_alone_exceeds(planar2_vertical, kw):
    """User trial 3, F3: "no single-switch DLC (5.11) … even at rest" named neither joint nor s, so a too-low
    torque_scale could not be told from a planner limitation. e = G + Coulomb of (5.4) at s = 0 is 1.0098 × the
    scaled limit on joint 1 here (independently: Pinocchio's gravity and the drive's Coulomb along f')."""
    r = planar2_vertical
    path = JointLine([0.3, -0.5], [0.8, 0.2])
    q, dq, _ = path.evaluate(0.0)
    e = r.gravity(q) + r.drive.link_friction(1e-12 * dq)
    assert abs(e[0]) > 0.8 * r.limits.tau_max[0] and abs(e[1]) < 0.8 * r.limits.tau_max[1]
    with pytest.raises(PlanningError, match=r"even at rest; at s = 0 joint 1's e = G \+ Coulomb of \(5\.4\) is .* × "
                                            r"its limit .*torque_scale"):
        plan_segment(r, path, torque_scale=0.8, **kw)
