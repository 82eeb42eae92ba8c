"""Review 14 of the knife-edge fix of `_core._scan` (fabc7f9): what the scan returns, against its definition.

The definition (docs/planning.md 1.6, `_core._scan`): the largest point, of the candidates (the rows' roots, lo,
hi) and the failing candidates stepped inward by 1e-10, at which every row holds; nan if none. fabc7f9 counted a
step inward only where the failing row the scan happened to test first failed within ``_FAIL_ULPS``: on rows whose
computed root fails its own row by 1.8 times that bound (seeded case below) the descent skipped the band the scan
found, 6.3e-9 relative below it, and the scan could return less than before the fix (1.2e-13 below). Both asserted
here against an independent evaluation of the definition in Python (the candidates from the same root formula,
each point tested with `_core._failing_row`, the scan's own row test).
"""
import numpy as np
import pytest

from pitom.planning import _core

ST = 1.0 - 1e-10


def _kernels(kind):
    if kind == _core._QUAD:
        return (lambda A, B, C, al, be, tau, lo, hi: _core.largest_feasible(A, B, C, tau, lo, hi))
    return _core.largest_feasible_speed


def _candidates(kind, A, B, C, al, be, tau, lo, hi):
    K, dof = A.shape
    c = np.empty(4 * K * dof + 2)
    c[0], c[1] = hi, lo
    n = 2
    for k in range(K):
        for i in range(dof):
            n = _core._row_roots(kind, A, B, C, al, be, tau[i], k, i, c, n)
    v = c[:n]
    return np.sort(v[np.isfinite(v) & (v >= lo) & (v <= hi)])[::-1]


def _holds(kind, A, B, C, al, be, tau, x):
    return _core._failing_row(kind, A, B, C, al, be, tau, x, 0) < 0


def _reference(kind, A, B, C, al, be, tau, lo, hi):
    """(the definition's answer, the scan's answer before fabc7f9: the largest holding candidate, else the largest
    holding candidate stepped inward)."""
    xs = _candidates(kind, A, B, C, al, be, tau, lo, hi)
    held = [x for x in xs if _holds(kind, A, B, C, al, be, tau, x)]
    inward = [x * ST for x in xs if x * ST >= lo and not _holds(kind, A, B, C, al, be, tau, x)
              and _holds(kind, A, B, C, al, be, tau, x * ST)]
    new = max(held + inward) if held or inward else np.nan
    old = held[0] if held else (max(inward) if inward else np.nan)
    return new, old


def _rows(rng, kind):
    """Seeded rows whose terms are 10²–10⁹ times the limit, with band edges at one x0 (offsets of 0, ±1e-13, 1e-11
    of the limit): many candidates within rounding of each other, computed roots that fail their own row."""
    K, dof = int(rng.integers(1, 10)), int(rng.integers(1, 4))
    tau = rng.uniform(0.5, 2.0, dof)
    x0 = rng.uniform(0.3, 1.0)
    scale = 10 ** rng.uniform(2, 9, (K, 1))
    A = rng.normal(size=(K, dof)) * 2 * scale
    B = rng.normal(size=(K, dof)) * 0.5 * scale
    al = rng.uniform(0.0, 1.0, (K, dof))
    al[rng.uniform(size=(K, dof)) < 0.2] = 0.0
    be = rng.uniform(0.0, 0.5, (K, dof))
    off = rng.choice([0.0, 1.0, -1.0], size=(K, dof)) * tau * (1 + rng.choice([0, 1e-13, -1e-13, 1e-11], size=(K, dof)))
    if kind == _core._QUAD:
        return A, B, -(A * x0**2 + B * x0) + off, A, A, tau
    return A, B, -(A * x0**2 + B * np.sqrt(al * x0**2 + be)) + off, al, be, tau


def _check(kind, A, B, C, al, be, tau, lo, hi, where):
    got = _core._scan(kind, A, B, C, al, be, tau, lo, hi)
    new, old = _reference(kind, A, B, C, al, be, tau, lo, hi)
    assert got == new or (got != got and new != new), (where, got, new)
    if got == got:
        assert _holds(kind, A, B, C, al, be, tau, got), where
    assert not old > got and not (old == old and got != got), (where, "below the scan before the fix", old, got)
    d = _kernels(kind)(A, B, C, al, be, tau, lo, hi)
    assert (d != d) == (got != got), (where, d, got)
    if d == d:  # the descent may step over a candidate within the 1e-12 allowance of another row (_core docs)
        assert d <= got and got - d <= 1e-11 * got, (where, d, got)


@pytest.mark.portable
@pytest.mark.parametrize("kind", [0, 1])
def test_scan_is_its_definition_on_ill_conditioned_rows(kind):
    rng = np.random.default_rng(14 + kind)
    for trial in range(1500):
        A, B, C, al, be, tau = _rows(rng, kind)
        _check(kind, A, B, C, al, be, tau, 1e-9, float(rng.uniform(0.5, 3.0)), trial)


# the seeded cases (found by the generator above, seeds 2 and 1): rows (4, 1) whose top computed root fails its
# own row by 4.06e-6 with a rounding bound of 2.23e-6 (fabc7f9: the descent 6.3e-9 relative below the scan), and
# rows (1, 2) where fabc7f9's scan returned 1.2e-13 relative less than before it
_CASES = [
    dict(A=[[554148436.1496928], [-19217.953777056355], [27473.5307758706], [276150.1058558092]],
         B=[[9842903.554656858], [878.5498522929157], [-21527.74362685769], [29743.350315774103]],
         C=[[-314270172.53121746], [10001.583841443095], [569.5762537558512], [-174332.61166823187]],
         al=[[0.016769324068856672], [0.30729207366467937], [0.37368178039093813], [0.26162923713104946]],
         be=[[0.3700464261947142], [0.43725502358818374], [0.3342335727857848], [0.34084242044140717]],
         tau=[1.9670261672679548], lo=1e-09, hi=0.8489321084594541),
    dict(A=[[19405908.939112645, 6153322.129597285]], B=[[-1744521.3123678917, 205265.7346763132]],
         C=[[-707410.0527161474, -652614.5986907834]], al=[[0.0011128282665912037, 0.07721263037320047]],
         be=[[0.3627574239020519, 0.20762823831521326]], tau=[1.0819877297199856, 1.2591720421216697],
         lo=1e-09, hi=1.5929370773903069),
]


@pytest.mark.portable
@pytest.mark.parametrize("case", range(len(_CASES)))
def test_scan_and_descent_on_the_seeded_cases(case):
    c = {k: (np.array(v, dtype=float) if isinstance(v, list) else v) for k, v in _CASES[case].items()}
    _check(_core._SPEED, c["A"], c["B"], c["C"], c["al"], c["be"], c["tau"], c["lo"], c["hi"], case)
