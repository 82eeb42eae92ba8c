"""plan_segment and plan_scurve check the joint range of a path not checked against the planning robot (user trial 3,
F11: DESIGN.md's example route, `JointLine(q0, q1)` then `plan_segment(robot, path)`, planned through joint 2's stop)."""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.errors import PathError
from pitom.planning import plan_scurve, plan_segment


@pytest.fixture(scope="module")
def puma():
    r = pitom.load_robot("puma560")
    return r, r.configuration("home")


def _beyond(r, q0):
    q1 = q0.copy()
    q1[1] = r.limits.q_max[1] + 0.3
    line = pitom.JointLine(q0, q1)
    up = r.limits.q_max[1] - q0[1]  # both ends inside, the curve's peak on joint 2 beyond q_max (≈ 4.09 rad)
    bez = pitom.JointBezier([q0, q0 + [0, up + 1.0, 0, 0, 0, 0], q0 + [0, up - 0.05, 0, 0, 0, 0]])
    return {"line": (line, 1.0), "bezier": (bez, None)}


@pytest.mark.parametrize("kind", ["line", "bezier"])
@pytest.mark.parametrize("planner", [plan_segment, plan_scurve])
def test_a_path_beyond_the_joint_range_is_refused_naming_the_joint_and_s(puma, kind, planner):
    r, q0 = puma
    path, s_at = _beyond(r, q0)[kind]
    s = np.linspace(0.0, 1.0, 2001)
    assert path.evaluate(s)[0][:, 1].max() > r.limits.q_max[1] + 0.1  # (independently: it does leave the range)
    with pytest.raises(PathError, match="joint 2 = .* rad leaves its range") as exc:
        planner(r, path)
    if s_at is not None:
        assert "at s = 1:" in str(exc.value)


def test_the_bezier_check_is_exact_at_the_peak(puma):
    r, q0 = puma
    path, _ = _beyond(r, q0)["bezier"]
    with pytest.raises(PathError) as exc:
        plan_segment(r, path)
    s_msg = float(str(exc.value).split("at s = ")[1].split(":")[0])
    s = np.linspace(0.0, 1.0, 200001)
    assert abs(s[np.argmax(path.evaluate(s)[0][:, 1])] - s_msg) < 1e-5  # the hodograph's root, not a sample


def test_a_user_path_is_checked_on_samples(puma):
    r, q0 = puma

    class Swing:  # not a pitom Segment: joint 2 swings 0.5 rad beyond q_max in the middle
        dof = 6

        def evaluate(self, s):
            s = np.atleast_1d(np.asarray(s, dtype=float))
            bump = np.zeros((s.size, 6))
            bump[:, 1] = (r.limits.q_max[1] - q0[1] + 0.5) * np.sin(np.pi * s)
            d = np.zeros_like(bump)
            d[:, 1] = (r.limits.q_max[1] - q0[1] + 0.5) * np.pi * np.cos(np.pi * s)
            dd = np.zeros_like(bump)
            dd[:, 1] = -(r.limits.q_max[1] - q0[1] + 0.5) * np.pi ** 2 * np.sin(np.pi * s)
            return q0 + bump, d, dd

    with pytest.raises(PathError, match=r"path Swing \(puma560\) at s = 0\.5: joint 2 .* checked on 201 even s"):
        plan_segment(r, Swing())


def test_paths_inside_the_range_plan_as_before(puma):
    r, q0 = puma
    q1 = q0 + 0.3
    plan = plan_segment(r, pitom.JointLine(q0, q1))  # checked here (built without robot=)
    assert plan.duration == plan_segment(r, pitom.JointLine(q0, q1, robot=r)).duration  # checked at construction
