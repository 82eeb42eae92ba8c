"""Review 3 of merge 3a497e8 (issue 13 item 3): the public wrappers ``dlc.admissible_region`` and
``dynamics.acceleration_bounds`` over ``_core``.

REVIEW3-DEFECT tests fail on 3a497e8:

* ``admissible_region`` takes any D: a negative D gives a region (197ec73 gave None for the same call), an
  infinite D switch points NaN; D is "the length of the s interval" and bad input must be a PlanningError.
* ``acceleration_bounds`` with a τ_max of the wrong length: each joint's slice ``tau[i:i+1]`` past the end is
  empty and the kernel reads element 0 of it anyway (no bounds check in numba), so joints beyond len(τ_max)
  are bounded by a limit nobody gave; 197ec73 raised (numpy broadcasting). Must be a PlanningError.

The equivalence checks (pass on 3a497e8) pin what the wrappers must keep: the results of the implementations
they replaced (197ec73), on seeded inputs with degenerate ties.
"""

from __future__ import annotations

import itertools
import math
import subprocess
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from pitom.errors import PlanningError
from pitom.planning import acceleration_bounds, admissible_region

ROOT = Path(__file__).resolve().parents[2]


def _old_dlc():
    """pitom/planning/dlc.py of 197ec73 (self-contained: numpy only), or skip where git history is absent."""
    try:
        src = subprocess.run(["git", "show", "197ec73:pitom/planning/dlc.py"], cwd=ROOT, capture_output=True,
                             text=True, check=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        pytest.skip("git history of 197ec73 not available")
    ns: dict = {}
    exec(compile(src, "dlc@197ec73", "exec"), ns)
    return ns["admissible_region"]


def _old_bounds(dyn, sd, tau_max):
    """dynamics.acceleration_bounds of 197ec73 (numpy), verbatim."""
    c = dyn.b * sd * sd + dyn.d * sd + dyn.e
    m = dyn.m
    scale = np.abs(dyn.b) + np.abs(dyn.e) + np.abs(m) + 1.0
    pos, neg = m > 1e-12 * scale, m < -1e-12 * scale
    zero = ~(pos | neg)
    if np.any(zero & (np.abs(c) > tau_max)):
        j = int(np.flatnonzero(zero & (np.abs(c) > tau_max))[0])
        return np.inf, -np.inf, j, j
    with np.errstate(divide="ignore", invalid="ignore"):
        up, lo = (tau_max - c) / m, (-tau_max - c) / m
    hi = np.where(pos, up, np.where(neg, lo, np.inf))
    lw = np.where(pos, lo, np.where(neg, up, -np.inf))
    jmax, jmin = int(np.argmin(hi)), int(np.argmax(lw))
    return float(lw[jmin]), float(hi[jmax]), jmin, jmax


def _same_region(a, b, D):
    if a is None or b is None:
        return a is None and b is None
    if a.kind.name != b.kind.name or [c.name for c in a.candidates] != [c.name for c in b.candidates]:
        return False
    return all(p.name == q.name and abs(p.x_switch - q.x_switch) <= 1e-12 * max(1.0, D)
               and abs(p.u_switch - q.u_switch) <= 1e-12 * max(1.0, q.u_switch)
               for p, q in zip((a.upper, a.lower, *a.candidates), (b.upper, b.lower, *b.candidates)))


def test_admissible_region_equals_the_replaced_implementation_on_ties_and_random_inputs():
    old = _old_dlc()
    grid_u, grid_a = (0.0, 1.0, 4.0), (0.0, 0.5, 1.0, 2.0)  # small exact values: many exact area ties
    cases = [(u0, uf, a, -b, -c, d, D) for u0, uf, a, b, c, d, D in
             itertools.product(grid_u, grid_u, grid_a, grid_a, grid_a, grid_a, (1.0, 0.3, 3.7))]
    rng = np.random.default_rng(13)
    for _ in range(2000):
        u0, uf = rng.uniform(0, 5, 2) ** 2
        cases.append((u0, uf, *rng.uniform(-1, 6, 1), *-rng.uniform(-1, 6, 2), *rng.uniform(-1, 6, 1),
                      float(rng.choice([1.0, 0.5, 0.013, 3.7]))))
    bad = [c for c in cases if not _same_region(admissible_region(*c), old(*c), c[-1])]
    assert not bad, (len(bad), bad[:3])


def test_acceleration_bounds_equals_the_replaced_implementation():
    rng = np.random.default_rng(14)
    for _ in range(3000):
        m, b, d, e = rng.normal(size=(4, 6)) * rng.choice([1.0, 10.0], (4, 6))
        m[rng.random(6) < 0.15] = 0.0  # joints with m_i = 0: infeasible or unconstrained
        tau, sd = rng.uniform(0.5, 20, 6), float(rng.choice([0.0, rng.uniform(0, 5)]))
        dyn = SimpleNamespace(m=m, b=b, d=d, e=e)
        new, old = acceleration_bounds(dyn, sd, tau), _old_bounds(dyn, sd, tau)
        assert new[2:] == old[2:]
        for x, y in zip(new[:2], old[:2]):
            assert x == y or abs(x - y) <= 1e-12 * max(1.0, abs(y))


@pytest.mark.parametrize("D", [-1.0, 0.0, math.inf, math.nan])
def test_REVIEW3_DEFECT_admissible_region_refuses_a_bad_interval_length(D):
    """Fails on 3a497e8: D = −1 gives a COLLAPSED region (197ec73: None), D = inf NaN switch points."""
    with pytest.raises(PlanningError, match="D"):
        admissible_region(1.0, 1.0, a0max=2.0, a0min=-0.5, afmin=-2.0, afmax=0.5, D=D)


def test_REVIEW3_DEFECT_acceleration_bounds_refuses_a_tau_max_of_the_wrong_length():
    """Fails on 3a497e8: joint 3 (m = 10) binds at s̈_max = (5 − 1)/10 = 0.4 under τ_max = 5; given a τ_max of
    two entries (100, 5) the wrapper bounds joints 2 and 3 by τ_max[0] = 100 and returns s̈_max = 4.0 without a
    word (197ec73 raised on the broadcast)."""
    dyn = SimpleNamespace(m=np.array([1.0, 1.0, 1.0, 10.0]), b=np.ones(4), d=np.zeros(4), e=np.zeros(4))
    assert acceleration_bounds(dyn, 1.0, np.full(4, 5.0))[1] == pytest.approx(0.4, rel=1e-14)
    assert acceleration_bounds(dyn, 1.0, 5.0)[1] == pytest.approx(0.4, rel=1e-14)  # a scalar: every joint's limit
    with pytest.raises(PlanningError, match="tau_max"):
        acceleration_bounds(dyn, 1.0, np.array([100.0, 5.0]))


@pytest.mark.parametrize("what", ["sd nan", "sd inf", "tau nan", "b nan"])
def test_REVIEW3_DEFECT_acceleration_bounds_refuses_non_finite_input(what):
    """Fails on 3a497e8: the kernel's comparisons skip a NaN, so ṡ = NaN returns (−inf, +inf, 0, 0), no limit at all,
    and a NaN τ_max,1 drops joint 1 (197ec73: NaN bounds, which the callers' checks see); a NaN b_1 was dropped
    by 197ec73 too."""
    dyn = SimpleNamespace(s=0.5, m=np.array([1.0, 3.0, 2.0]), b=np.ones(3), d=np.zeros(3), e=np.zeros(3))
    sd, tau = 1.0, np.full(3, 5.0)
    if what == "sd nan":
        sd = math.nan
    elif what == "sd inf":
        sd = math.inf
    elif what == "tau nan":
        tau[1] = math.nan
    else:
        dyn.b = np.array([1.0, math.nan, 1.0])
    with pytest.raises(PlanningError, match="non-finite"):
        acceleration_bounds(dyn, sd, tau)


@pytest.mark.parametrize("bad", [dict(u0=-1.0), dict(uf=math.nan), dict(u0=math.inf), dict(a0max=math.nan),
                                 dict(afmax=math.nan)])
def test_REVIEW3_DEFECT_admissible_region_refuses_bad_boundary_states(bad):
    """Fails on 3a497e8 (and on 197ec73: pre-existing): u0 = ṡ_0² = −1 gives a U11_L12 region, a NaN
    acceleration bound is skipped by the comparisons (a COLLAPSED region of the other lines)."""
    args = dict(u0=1.0, uf=1.0, a0max=2.0, a0min=-0.5, afmin=-2.0, afmax=0.5) | bad
    with pytest.raises(PlanningError):
        admissible_region(**args)
