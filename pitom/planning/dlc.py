"""Dynamic limit curves (DLC, (5.9)–(5.11)) and the admissible region (5.12), Figure 5.4 (docs/planning.md 1.4).

With the boundary accelerations of (5.8) held constant, a DLC is a straight line in u = ṡ²
(u(s) = u_0 + 2s̈(s − s_0)), so everything here is exact arithmetic on lines: DLC_o,i (5.10a) with
s̈*_0 = [s̈_max,0, s̈_min,0], DLC_f,j (5.10b) with s̈*_f = [s̈_min,f, s̈_max,f], DLC_ij switching where they meet
(5.9), x* = (u_f − u_0 − 2cD) / (2(a − c)) for x = s − s_0, D = s_f − s_0, a = s̈*_0,i, c = s̈*_f,j; it exists
when they meet in [s_0, s_f] with u ≥ 0 (5.11). μDLC is the highest existing DLC_ij (largest ∫u ds), λDLC the
lowest; the pair names the region type of Figure 5.4 (the figure is not in the extracted text; the seed's
text — "if DLC11 is the upper bound one of the others is the lower bound, otherwise DLC12 or DLC21 is the
upper bound and DLC22 the lower" — fixes five types). ``COLLAPSED`` marks a region that is a single curve
(μ = λ) and ``OTHER`` a pair outside the five, which the tests have not produced.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from ..errors import PlanningError, frozen_result
from . import _core


class RegionType(Enum):
    U11_L12 = "mu=DLC11, lambda=DLC12"
    U11_L21 = "mu=DLC11, lambda=DLC21"
    U11_L22 = "mu=DLC11, lambda=DLC22"
    U12_L22 = "mu=DLC12, lambda=DLC22"
    U21_L22 = "mu=DLC21, lambda=DLC22"
    COLLAPSED = "mu=lambda"
    OTHER = "other pair"


@frozen_result("compute the region anew (admissible_region)")
@dataclass(frozen=True)
class BangBang:
    """A single-switch DLC_ij in u = ṡ² coordinates over x = s − s_0 ∈ [0, D].

    ``a0`` [1/s²] acceleration of the first line, ``af`` [1/s²] of the last; ``x_switch`` where they meet,
    ``u_switch`` = ṡ² there."""

    i: int
    j: int
    u0: float
    uf: float
    a0: float
    af: float
    D: float
    x_switch: float
    u_switch: float

    @property
    def name(self) -> str:
        return f"DLC{self.i}{self.j}"

    def u(self, x):
        """ṡ² along the curve at x (scalar -> float, array -> array)."""
        if isinstance(x, float):
            return self.u0 + 2 * self.a0 * x if x <= self.x_switch else self.uf - 2 * self.af * (self.D - x)
        x = np.asarray(x, dtype=float)
        return np.where(x <= self.x_switch, self.u0 + 2 * self.a0 * x, self.uf - 2 * self.af * (self.D - x))

    @property
    def area(self) -> float:
        """∫ u dx over [0, D] (trapezoids; exact for the two lines)."""
        xs, us = self.x_switch, self.u_switch
        return 0.5 * (self.u0 + us) * xs + 0.5 * (us + self.uf) * (self.D - xs)


@frozen_result("compute the region anew (admissible_region)")
@dataclass(frozen=True)
class AdmissibleRegion:
    """μDLC (upper), λDLC (lower) and the region type; ``candidates`` lists every DLC_ij that exists."""

    upper: BangBang
    lower: BangBang
    kind: RegionType
    candidates: tuple


_KINDS = tuple(RegionType)  # in the order of the region codes of pitom.planning._core (R_U11_L12 … R_OTHER)


def _curve(i: int, j: int, u0: float, uf: float, a0: float, af: float, D: float, x_sw: float, u_sw: float) -> BangBang:
    """DLC_ij on [0, D] from the kernel's result on [0, 1] (x scales by D, u does not)."""
    return BangBang(i, j, u0, uf, a0, af, D, float(x_sw) * D, float(u_sw))


def admissible_region(u0, uf, a0max, a0min, afmin, afmax, D=1.0) -> AdmissibleRegion | None:
    """The admissible region (5.12) between the boundary states, or None when (5.11) fails.

    u0 = ṡ_0², uf = ṡ_f² [1/s²]; a0max/a0min the bounds (5.8) at the start, afmin/afmax at the end; D the
    length of the s interval (s_f − s_0), finite and > 0; u0, uf finite ≥ 0 and no bound NaN (else PlanningError).

    A readable wrapper of the planner's one implementation, :func:`pitom.planning._core.admissible`
    (μDLC, λDLC and the region type) and its single-switch test ``_core._bang_bang`` (5.11) for the
    candidate list, both on D = 1: with x = D·x̂ the lines u = u_0 + 2a x become u = u_0 + 2(aD) x̂, so
    the region on [0, D] is the one on [0, 1] with the accelerations times D and x_switch times D.
    """
    u0, uf, D = float(u0), float(uf), float(D)
    if not (math.isfinite(D) and D > 0.0):  # the scaling x = D·x̂ below needs an interval of positive length
        raise PlanningError(f"admissible_region: D (the length s_f − s_0 of the interval) must be finite and > 0, "
                            f"got {D!r}")
    a0 = {1: float(a0max), 2: float(a0min)}
    af = {1: float(afmin), 2: float(afmax)}
    if not (math.isfinite(u0) and math.isfinite(uf) and u0 >= 0.0 and uf >= 0.0):
        raise PlanningError(f"admissible_region: u0 = ṡ_0², uf = ṡ_f² must be finite and ≥ 0, "
                            f"got {u0!r}, {uf!r}")
    if any(math.isnan(a) for a in (*a0.values(), *af.values())):  # the kernel's comparisons would skip a NaN line
        raise PlanningError(f"admissible_region: NaN acceleration bound (a0max, a0min, afmin, afmax = "
                            f"{a0[1]!r}, {a0[2]!r}, {af[1]!r}, {af[2]!r})")
    ok, kind, up, lo = _core.admissible(u0, uf, a0[1] * D, a0[2] * D, af[1] * D, af[2] * D)
    if not ok:
        return None
    found = []
    for i in (1, 2):
        for j in (1, 2):
            exists, x_sw, u_sw = _core._bang_bang(u0, uf, a0[i] * D, af[j] * D)
            if exists:
                found.append(_curve(i, j, u0, uf, a0[i], af[j], D, x_sw, u_sw))
    upper, lower = (_curve(int(c[0]), int(c[1]), u0, uf, a0[int(c[0])], af[int(c[1])], D, c[4], c[5]) for c in (up, lo))
    return AdmissibleRegion(upper, lower, _KINDS[kind], tuple(found))
