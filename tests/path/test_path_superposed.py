"""The compiled blend orientation (``pitom.path._compiled.ORIENT_SUPERPOSED``) against
:class:`pitom.path.curves.Superposed` (numpy, kept for robots without kernels) and against the derivative
identities of R; a turning transition evaluated by the kernel alone and planned on the compiled round. Seeded.

The identities (Section 5.3's blend orientation; re-derived, the thesis text of the derivatives lost marks):
with A = Exp(h_b r_b), C = Exp((h_a − 1) r_a), R = A C R_w and constant axes r_a, r_b,

    R' Rᵀ = A' Aᵀ + A (C' Cᵀ) Aᵀ = [h_b' r_b]× + [h_a' A r_a]×           (A [v]× Aᵀ = [A v]×)
    ⇒ ω = h_b' r_b + h_a' A r_a,
    ω' = h_b'' r_b + h_a'' A r_a + h_a' A' r_a,  A' r_a = [h_b' r_b]× A r_a = (h_b' r_b) × (A r_a),

and R'' Rᵀ = [ω']× + [ω]×² (differentiate R' = [ω]× R): its skew part is [ω']×, its symmetric part [ω]×².
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

import pitom
from pitom.path import CartesianLine, _compiled, blend_transition
from pitom.path.curves import Superposed
from pitom.robot.ik import rotation_exp

# rotation magnitudes [rad] of r_a, r_b: none, tiny (the Rodrigues series branch, θ < 1e-8, and just above it),
# small, ordinary, near π
MAGNITUDES = (0.0, 1e-12, 3e-9, 2e-8, 1e-4, 0.05, 0.7, 2.0, np.pi - 1e-7)


def _draw(rng, mag_a, mag_b):
    def vec(m):
        v = rng.normal(size=3)
        return m * v / np.linalg.norm(v)

    R_w = rotation_exp(rng.uniform(-np.pi, np.pi) * (lambda v: v / np.linalg.norm(v))(rng.normal(size=3)))
    return Superposed(R_w, vec(mag_a), vec(mag_b), rng.uniform(0.5, 0.99), rng.uniform(0.01, 0.8),
                      rng.uniform(0.01, 0.5), rng.uniform(0.01, 0.8))


def _prm(o):
    prm = _compiled.segment_array(_compiled.POS_LINE, _compiled.ORIENT_SUPERPOSED, 0, np.zeros(13), np.zeros(53),
                                  pos=type("P", (), {"p0": np.zeros(3), "d": np.ones(3)})(), orient=o)
    assert prm[1] == _compiled.ORIENT_SUPERPOSED
    return prm


def _kernel(prm, s):
    """R, ω, ω' of the kernel's pose law at the floats s."""
    X, xp, xpp = np.zeros((4, 4)), np.zeros(6), np.zeros(6)
    R, w, dw = np.empty((len(s), 3, 3)), np.empty((len(s), 3)), np.empty((len(s), 3))
    for k, sk in enumerate(s):
        _compiled._pose_law(float(sk), prm, _compiled.NO_GEO, 0, X, xp, xpp)
        R[k], w[k], dw[k] = X[:3, :3], xp[3:], xpp[3:]
    return R, w, dw


def _cases():
    rng = np.random.default_rng(811)
    for ma in MAGNITUDES:
        for mb in MAGNITUDES:
            if ma == mb == 0.0:
                continue  # blend_transition takes the Slerp there (neither segment turns)
            yield _draw(rng, ma, mb)


def test_kernel_law_equals_superposed_eval():
    s = np.concatenate([[0.0, 1.0], np.random.default_rng(812).uniform(0.0, 1.0, 15)])
    n = 0
    for o in _cases():
        R, w, dw = o.eval(s)
        Rk, wk, dwk = _kernel(_prm(o), s)
        assert np.abs(Rk - R).max() <= 1e-12
        assert np.abs(wk - w).max() <= 1e-12 * max(1.0, np.abs(w).max())
        assert np.abs(dwk - dw).max() <= 1e-12 * max(1.0, np.abs(dw).max())
        # the rotation stays orthonormal to rounding at every magnitude (near π included)
        assert np.abs(Rk @ np.swapaxes(Rk, 1, 2) - np.eye(3)).max() <= 1e-14
        n += 1
    assert n == len(MAGNITUDES) ** 2 - 1


def _vee(M):
    return np.array([M[2, 1], M[0, 2], M[1, 0]])


def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@pytest.mark.portable
def test_kernel_omega_and_its_derivative_by_finite_differences_of_R():
    """ω = vee(R' Rᵀ) and R'' Rᵀ = [ω']× + [ω]×² with R', R'' central differences of the kernel's own R (step h:
    errors O(h²) plus rounding 1e-16/h, 1e-16/h²; tolerances well above both, far below the quantities)."""
    n = 0
    for o in _cases():
        prm = _prm(o)
        for s in (0.0, 0.13, 0.5, 0.87, 1.0):
            _, w, dw = _kernel(prm, [s])
            w, dw = w[0], dw[0]
            h1, h2 = 1e-5, 1e-4  # (one-sided past the ends: the Hermite polynomials extend smoothly beyond [0, 1])
            Rp, R0, Rm = _kernel(prm, [s + h1, s, s - h1])[0]
            d1 = (Rp - Rm) / (2 * h1)
            scale = max(1.0, np.abs(w).max())
            assert np.abs(_vee(d1 @ R0.T) - w).max() <= 1e-8 * scale**3
            assert np.abs(d1 @ R0.T + (d1 @ R0.T).T).max() <= 1e-8 * scale**3  # R' Rᵀ is skew
            Rp, R0, Rm = _kernel(prm, [s + h2, s, s - h2])[0]
            M = (Rp - 2 * R0 + Rm) / h2**2 @ R0.T
            scale2 = max(1.0, np.abs(dw).max(), scale**2)
            assert np.abs(_vee(0.5 * (M - M.T)) - dw).max() <= 1e-6 * scale2**2
            assert np.abs(0.5 * (M + M.T) - _skew(w) @ _skew(w)).max() <= 1e-6 * scale2**2
            n += 1
    assert n == 5 * (len(MAGNITUDES) ** 2 - 1)


def _turning_pair(r, rng, deg):
    q = np.array(r.configurations["qn"]) + np.array([0.0, -0.3, 0.4, 0.1, 0.3, 0.1]) + rng.uniform(-0.1, 0.1, 6)
    X0 = r.fk(q)
    X1, X2 = X0.copy(), X0.copy()
    X1[:3, 3] += rng.uniform(-0.08, 0.08, 3)
    X2[:3, 3] = X1[:3, 3] + rng.uniform(-0.08, 0.08, 3)
    for X in (X1, X2):
        axis = rng.normal(size=3)
        X[:3, :3] = rotation_exp(np.radians(deg) * axis / np.linalg.norm(axis)) @ X[:3, :3]
    a = CartesianLine(r, X0, X1, q, lazy_check=True)
    b = CartesianLine(r, X1, X2, a.q_end, lazy_check=True)
    return a, b


def _python(seg):
    ref = copy.copy(seg)
    ref._prm = None
    return ref


def test_turning_transition_is_evaluated_by_the_kernel_alone():
    """An L–L transition whose corner turns the tool: ORIENT_SUPERPOSED, compiled_args() given, (5.3) within rounding
    of the Pinocchio path on Superposed.eval (the fallback of robots without kernels)."""
    r = pitom.load_robot("puma560")
    rng = np.random.default_rng(813)
    n = 0
    while n < 6:
        try:
            a, b = _turning_pair(r, rng, deg=(1e-6, 0.5, 3.0, 8.0, 25.0, 60.0)[n])
            trans, _ = blend_transition(a, b, float(rng.uniform(0.005, 0.02)), robot=r)
        except pitom.PitomError:
            continue
        assert type(trans._orient) is Superposed
        assert trans._prm[1] == _compiled.ORIENT_SUPERPOSED and not trans._given
        kargs = trans.compiled_args()
        assert kargs is not None and kargs[2] is trans._prm
        ref = _python(trans)
        s = np.linspace(0.0, 1.0, 21)
        for x, y in zip(trans.evaluate(s), ref.evaluate(s)):
            assert np.abs(x - y).max() <= 1e-11 * max(1.0, np.abs(y).max())
        for x in (0.0, 0.37, 1.0):
            for u, v in zip(trans.evaluate(x), ref._evaluate1(x)):
                assert np.abs(u - v).max() <= 1e-11 * max(1.0, np.abs(v).max())
        n += 1


def test_turning_transition_plans_on_the_compiled_round(monkeypatch):
    """plan_segment on a turning transition takes the one-call compiled guarantee round (the path has
    compiled_args), and its plan is the Python round's to rounding."""
    from pitom.planning import plan_segment, tvp

    class PythonRoute:  # the path without compiled_args: _guarantee evaluates it and calls the kernels one by one
        def __init__(self, path):
            self._path = path

        def evaluate(self, s):
            return self._path.evaluate(s)

    r = pitom.load_robot("puma560")
    a, b = _turning_pair(r, np.random.default_rng(814), deg=6.0)
    trans, _ = blend_transition(a, b, 0.015, robot=r)
    original = tvp._guarantee
    seen = []
    monkeypatch.setattr(tvp, "_FUSE", False)  # the two-call route: every round through _guarantee (the switch for tests)
    monkeypatch.setattr(tvp, "_guarantee", lambda sh, ev, p, *a, **kw: seen.append(p.compiled_args() is not None)
                        or original(sh, ev, p, *a, **kw))
    for sd0, sdf in ((0.0, 0.0), (3.0, 1.0)):
        seen.clear()
        fast = plan_segment(r, trans, sd0, sdf)
        assert seen and all(seen)
        monkeypatch.setattr(tvp, "_guarantee", lambda sh, ev, p, *a, **kw: original(sh, ev, PythonRoute(p), *a, **kw))
        slow = plan_segment(r, trans, sd0, sdf)
        for f in ("duration", "t_a", "t_c", "t_f", "sd0", "sdf", "sd_cruise", "verify_torque_ratio"):
            x, y = float(getattr(fast, f)), float(getattr(slow, f))
            assert abs(x - y) <= 1e-12 * max(1.0, abs(y)), (f, x, y)
        monkeypatch.setattr(tvp, "_guarantee", lambda sh, ev, p, *a, **kw: seen.append(p.compiled_args() is not None)
                            or original(sh, ev, p, *a, **kw))


def test_end_rotations_are_eval_at_the_ends():
    """Superposed.end_rotations (its angle's R(0), R(1)) are eval's floats at s = 0 and 1: the Hermite values there
    and the identity factors are exact, and the remaining products run in eval's shapes."""
    n = 0
    for o in _cases():
        R0, R1 = o.end_rotations()
        assert np.array_equal(R0, o.eval(np.array([0.0]))[0][0])
        assert np.array_equal(R1, o.eval(np.array([1.0]))[0][0])
        n += 1
    assert n == len(MAGNITUDES) ** 2 - 1
