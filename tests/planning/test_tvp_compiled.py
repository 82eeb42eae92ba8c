"""The compiled planner core (pitom.planning._core) against the Python reference it replaces, bit for bit.

With ``_core.CROSS_CHECK`` on, every kernel call site in tvp/klc also runs its Python reference (the
numpy/Python code of the planner before the compilation: shape, tuning, predictor, largest-feasible
solves, KLC spline, checkpoints, boundary checks) and asserts identical results; seeded plans on both
robots with random boundary speeds and all options exercise them. Separately: the FMA chain of the
predictor against numpy's matrix product, the libm pow of ``x ** 2``, and the exact solves on random rows.
"""

from __future__ import annotations

import numpy as np
import pytest

from pitom.errors import PitomError
from pitom.planning import CurvatureKnots, TuningMode, plan_segment
from pitom.planning import _core, tvp

from planning_segments import random_cartesian_segment, random_joint_segment


OPTIONS = [dict(), dict(tuning=TuningMode.SIMULTANEOUS), dict(predict_ramps=False), dict(interior_check=False),
           dict(torque_scale=0.6), dict(klc_knots=3), dict(klc_knots=CurvatureKnots()), dict(boundary_slopes=True),
           dict(verify=True)]


def _cases(planar2, puma560, n, seed):
    rng = np.random.default_rng(seed)
    for k in range(n):
        kind = ("line", "bezier", "line", "arc")[k % 4]
        if k % 2 == 0:
            robot, path = planar2, random_joint_segment(kind, planar2, rng)
        else:
            robot, path = puma560, random_cartesian_segment(kind, puma560, rng)
        sd0 = float(rng.uniform(0, 2.0)) if rng.random() < 0.7 else 0.0
        sdf = float(rng.uniform(0, 2.0)) if rng.random() < 0.7 else 0.0
        yield robot, path, sd0, sdf


def _lagrange_case(rng, K, N, M):
    """(x, invl, s, V, W): K Lagrange nodes x, their 1/∏(x_j − x_k), N points s, values V (K, 4M) and the
    weights W (N, K) of _Predictor.weights written out."""
    V = rng.normal(size=(K, 4 * M))
    x = np.sort(rng.uniform(0, 1, K))
    s = rng.uniform(0, 1, N)
    invl = 1.0 / np.array([np.prod([x[j] - x[k] for k in range(K) if k != j]) for j in range(K)])
    W = np.empty((N, K))
    for j in range(K):
        others = [k for k in range(K) if k != j]
        w = invl[j] * (s - x[others[0]])
        for k in others[1:]:
            w *= s - x[k]
        W[:, j] = w
    return x, invl, s, V, W


def _blas_rounds_like_the_kernels() -> bool:
    """True where numpy's matrix product (the BLAS build's kernel) rounds as the compiled FMA chain does.

    The Python twin of the planner computes the predictor with ``W @ V``; it is bit-identical to the
    kernels only on BLAS builds whose small-product kernel is that FMA chain (OpenBLAS' Haswell/Zen
    kernels), not on others (e.g. OPENBLAS_CORETYPE=Sandybridge, as ``make test-portable`` runs)."""
    rng = np.random.default_rng(5)
    for K, N, M in ((2, 8, 2), (3, 63, 6), (4, 257, 24)):
        x, invl, s, V, W = _lagrange_case(rng, K, N, M)
        if not np.array_equal(_core._lagrange_t(x, invl, s, V, 0, 4 * M).T, W @ V):
            return False
    return True


def test_kernels_equal_python_reference_on_seeded_plans(planar2, puma560, cross_check):
    """Bit-identity of the kernels and their Python twin: a property only where the twin's matrix
    products round as the kernels' FMA chain (checked first; elsewhere the contract tests and the
    recorded plans to 1e-12 carry the comparison)."""
    if not _blas_rounds_like_the_kernels():
        pytest.skip("this BLAS build rounds W @ V differently from the kernels' FMA chain, so the Python twin "
                    "cannot be bit-identical here (see test_lagrange_product_equals_numpy_matmul for the bound)")
    n_plans = n_err = 0
    cases = {c: 0 for c in tvp.TuningCase}
    for robot, path, sd0, sdf in _cases(planar2, puma560, 16, 20261214):
        for opts in OPTIONS:
            for speeds in ((sd0, sdf), (0.0, 0.0)):
                try:
                    plan = plan_segment(robot, path, *speeds, **opts)
                except PitomError:
                    n_err += 1  # the typed errors are cross-checked up to where they are raised
                    continue
                n_plans += 1
                cases[plan.tuning] += 1
    assert n_plans > 150
    assert cases[tvp.TuningCase.NONE] and cases[tvp.TuningCase.FIXED_BOUNDARY]  # both branches exercised


def test_cross_check_catches_a_difference(planar2, cross_check, monkeypatch):
    """The cross-check is not vacuous: a kernel off by one ulp in its result fails it."""
    from pitom.path import JointLine

    real = _core.checkpoints

    def off(*a):
        out = real(*a).copy()
        out[1, 3] = np.nextafter(out[1, 3], np.inf)  # the torque of joint 1 at the second checkpoint
        return out

    monkeypatch.setattr(_core, "checkpoints", off)
    with pytest.raises(AssertionError, match="checkpoints"):
        plan_segment(planar2, JointLine([-0.5, 1.2], [0.8, 0.4]))


def test_plan_fields_complete(planar2):
    """_new_plan fills exactly the dataclass fields of TVPPlan."""
    import dataclasses

    from pitom.path import JointLine

    plan = plan_segment(planar2, JointLine([-0.5, 1.2], [0.8, 0.4]), 0.2, 0.1)
    assert set(vars(plan)) == {f.name for f in dataclasses.fields(tvp.TVPPlan)}
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.duration = 1.0


def test_lagrange_product_equals_numpy_matmul():
    """The compiled Lagrange product equals W @ V to rounding: each entry is a K-term dot product, whose
    forward error is at most γ_K Σ|w||v| (γ_K = K·u/(1 − K·u), u = 2⁻⁵³) in each of the two evaluations,
    so they differ by at most 2γ_K (|W| @ |V|) — bit-identity holds only on FMA BLAS kernels."""
    rng = np.random.default_rng(5)
    u = np.finfo(float).eps / 2
    for K in (2, 3, 4):
        gamma = K * u / (1 - K * u)
        for N in (2, 8, 63, 257):
            for M in (2, 6, 8, 24):
                x, invl, s, V, W = _lagrange_case(rng, K, N, M)
                bound = 2 * gamma * (np.abs(W) @ np.abs(V))
                # the weights themselves carry K rounding steps each: a relative K·u on every w
                bound += 2 * K * u * (np.abs(W) @ np.abs(V))
                for lo in (0, 3 * M):
                    got = _core._lagrange_t(x, invl, s, V, lo, 4 * M).T
                    assert np.all(np.abs(got - W @ V[:, lo:]) <= bound[:, lo:])
                assert not np.all(bound == 0)


def test_pow_is_libm_pow_not_a_product():
    """x ** 2 on a Python float is libm pow, which differs from x * x for some x; the kernels keep pow."""
    x = np.random.default_rng(1).uniform(0, 10, 20000)
    spline = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0], [0.0, 0.5]])  # KLC(s) = s on [0, 1] (two pieces)
    knots = np.array([0.0, 0.5, 1.0])
    py = np.array([v**2 for v in (x / 10).tolist()])
    got = np.array([_core._hfun(v, knots, spline, 0.0, 0.0, 0.0, 0.0, 0.5, _core.EXPONENTS) for v in (x / 10).tolist()])
    assert np.array_equal(got, py)
    assert not np.array_equal(py, (x / 10) * (x / 10))  # the distinction matters on this sample


def test_exact_solves_equal_python_on_random_rows():
    rng = np.random.default_rng(11)
    for _ in range(300):
        K, dof = int(rng.integers(1, 12)), int(rng.integers(1, 7))
        tau = rng.uniform(0.5, 2.0, dof)
        P, Q, R = (rng.normal(size=(K, dof)) for _ in range(3))
        got = _core.largest_feasible(P, Q, R, tau, 1e-9, 1.0)
        ref = tvp._largest_feasible(P, Q, R, np.broadcast_to(tau, P.shape), 1e-9, 1.0)
        assert (ref is None and got != got) or got == ref
        A, B, C = (rng.normal(size=(K, dof)) for _ in range(3))
        al = np.where(rng.random((K, dof)) < 0.3, 0.0, rng.uniform(0, 1, (K, dof)))
        be = rng.uniform(0, 1, (K, dof))
        got = _core.largest_feasible_speed(A, B, C, al, be, tau, 1e-9, 2.0)
        ref = tvp._largest_feasible_speed(A, B, C, al, be, np.broadcast_to(tau, A.shape).copy(), 1e-9, 2.0)
        assert (ref is None and got != got) or got == ref


def test_sort_helper():
    rng = np.random.default_rng(3)
    for n in (0, 1, 2, 7, 100):
        a = np.round(rng.normal(size=n), 1)
        assert np.array_equal(_core._sort(a), np.sort(a))
