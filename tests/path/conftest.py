"""Seeded random instances of every segment type for the path tests.

Invalid draws (a segment that crosses a singularity or a joint limit) are redrawn, as Ruckig's
tests redraw invalid inputs; the number of redraws is bounded so a broken generator fails loudly.
"""

from __future__ import annotations

import numpy as np
import pytest

import pitom
from pitom.errors import PathError
from pitom.path import CartesianArc, CartesianBezier, CartesianLine, JointBezier, JointLine

ROBOTS = ("planar2", "puma560", "heavy6")


@pytest.fixture(scope="session")
def robots():
    return {name: pitom.load_robot(name) for name in ROBOTS}


def random_q(robot, rng):
    """A configuration inside the joint range, away from the limits and the wrist singularity."""
    lo, hi = robot.limits.q_min, robot.limits.q_max
    lo = np.maximum(lo, -np.pi)
    hi = np.minimum(hi, np.pi)
    while True:
        q = rng.uniform(lo + 0.15 * (hi - lo), hi - 0.15 * (hi - lo))
        if robot.dof == 6 and abs(np.sin(q[4])) < 0.3:
            continue
        if robot.dof == 2 and abs(np.sin(q[1])) < 0.3:
            continue
        return q




def _folded(points, max_turn_deg=60.0):
    """True if the control polygon turns by more than max_turn_deg at an inner vertex."""
    legs = np.diff(np.asarray(points), axis=0)
    for a, b in zip(legs[:-1], legs[1:]):
        c = a @ b / (np.linalg.norm(a) * np.linalg.norm(b))
        if c < np.cos(np.radians(max_turn_deg)):
            return True
    return False


def random_segment(kind, robot, rng, scale=0.25, max_tries=200, q0=None, singular_tol=0.02):
    """A random segment of ``kind`` for ``robot`` starting at q0 (random if None); redraws invalid ones.

    Test instances are kept well conditioned: Bézier control polygons turn by at most 60° per
    vertex and Cartesian segments keep a singularity margin of ``singular_tol`` (finite differences
    of f'' are then accurate; the construction checks themselves are tested in test_errors.py).
    """
    return random_segment_with_inputs(kind, robot, rng, scale, max_tries, q0, singular_tol)[0]


def random_segment_with_inputs(kind, robot, rng, scale=0.25, max_tries=200, q0=None, singular_tol=0.02):
    """As :func:`random_segment`, also returning the constructor inputs: dict with q0 and, for
    Cartesian kinds, X0, X1 (the given poses), via (arc) or inner (Bézier), so tests can compare the
    segment with what it was asked to be rather than with itself."""
    fixed = q0
    for _ in range(max_tries):
        q0 = random_q(robot, rng) if fixed is None else np.array(fixed, dtype=float)
        d = scale * rng.standard_normal(robot.dof)  # a main direction, so control polygons are not folded
        qs = [q0 + k * d + 0.3 * scale * rng.standard_normal(robot.dof) for k in (1.0, 2.0, 3.0)]
        try:
            opts = dict(singular_tol=singular_tol)
            if kind.startswith("joint_bezier") and _folded([q0, *qs[: int(kind[-1])]]):
                continue
            if kind.startswith("bezier") and _folded([robot.fk(q)[:3, 3] for q in [q0, *qs[: int(kind[-1])]]]):
                continue
            if kind == "joint_line":
                return JointLine(q0, qs[1]), dict(q0=q0, q1=qs[1])
            if kind == "joint_bezier2":
                return JointBezier([q0, qs[0], qs[1]]), dict(q0=q0, ctrl=np.array([q0, qs[0], qs[1]]))
            if kind == "joint_bezier3":
                return JointBezier([q0, *qs]), dict(q0=q0, ctrl=np.array([q0, *qs]))
            X0 = robot.fk(q0)
            Xs = [robot.fk(q) for q in qs]
            if kind == "line":
                return CartesianLine(robot, X0, Xs[1], q0, **opts), dict(q0=q0, X0=X0, X1=Xs[1])
            if kind == "arc":
                via = Xs[0][:3, 3]
                return CartesianArc(robot, X0, via, Xs[1], q0, **opts), dict(q0=q0, X0=X0, X1=Xs[1], via=via)
            if kind == "bezier2":
                inner = np.array([Xs[0][:3, 3]])
                return CartesianBezier(robot, X0, Xs[1], inner, q0, **opts), dict(q0=q0, X0=X0, X1=Xs[1], inner=inner)
            if kind == "bezier3":
                inner = np.array([Xs[0][:3, 3], Xs[1][:3, 3]])
                return CartesianBezier(robot, X0, Xs[2], inner, q0, **opts), dict(q0=q0, X0=X0, X1=Xs[2], inner=inner)
        except PathError:
            continue
    raise AssertionError(f"could not draw a valid {kind} for {robot.name} in {max_tries} tries")


def random_pair(kind_a, kind_b, robot, rng, max_tries=50):
    """Two consecutive random segments (seg_b starts at seg_a.q_end) that turn by more than ~10°."""
    for _ in range(max_tries):
        a = random_segment(kind_a, robot, rng)
        try:
            b = random_segment(kind_b, robot, rng, q0=a.q_end, max_tries=20)
        except AssertionError:
            continue
        return a, b
    raise AssertionError(f"could not draw a valid {kind_a}-{kind_b} pair for {robot.name}")


def fd_derivatives(seg, s, h=2e-3):
    """f' and f'' by central differences of f with two Richardson steps (error O(h⁶))."""

    def central(h):
        qp, q, qm = seg.evaluate(s + h)[0], seg.evaluate(s)[0], seg.evaluate(s - h)[0]
        return (qp - qm) / (2 * h), (qp - 2 * q + qm) / h**2

    a1, a2 = central(h)
    b1, b2 = central(h / 2)
    c1, c2 = central(h / 4)
    r1 = [(4 * b - a) / 3 for a, b in ((a1, b1), (a2, b2))]
    r2 = [(4 * c - b) / 3 for b, c in ((b1, c1), (b2, c2))]
    return [(16 * y - x) / 15 for x, y in zip(r1, r2)]


@pytest.fixture(scope="session")
def gen():
    """The generators above, for the test modules (tests/ is not a package)."""
    from types import SimpleNamespace

    return SimpleNamespace(random_q=random_q, random_segment=random_segment, fd_derivatives=fd_derivatives,
                           random_pair=random_pair, random_segment_with_inputs=random_segment_with_inputs)
