"""Checks of the controllers' design inputs: every gain constructor of pitom.control takes its
arguments through these, so a wrong input is a :class:`~pitom.errors.ControlDesignError` naming the
argument, its value and the constructor — never a silent clamp, a NaN gain or an untyped numpy error.

Stability of a target polynomial is decided by the Routh–Hurwitz conditions of the monic quartic
s⁴ + a_3 s³ + a_2 s² + a_1 s + a_0 (all roots in the open left half plane iff)

    a_3 > 0, a_2 > 0, a_1 > 0, a_0 > 0,  Δ_2 = a_3 a_2 − a_1 > 0,  Δ_3 = a_3 a_2 a_1 − a_1² − a_3² a_0 > 0

(the leading principal minors of the Hurwitz matrix; positive coefficients alone are necessary, not
sufficient); the message names the roots (np.roots) that are not in the left half plane.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from ..errors import ControlDesignError


def real_number(where: str, name: str, value, *, minimum: float | None = 0.0, strict: bool = True,
                maximum: float | None = None, strict_max: bool = False) -> float:
    """``value`` as a finite real float with minimum < value (``strict``) or ≤, and value ≤ / <
    ``maximum``; otherwise ControlDesignError naming ``where``, ``name`` and the value."""
    if isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
        value = value.item()
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise ControlDesignError(f"{where}: {name} must be a real number, got {value!r} ({type(value).__name__})")
    v = float(value)
    if not math.isfinite(v):
        raise ControlDesignError(f"{where}: {name} must be finite, got {value!r}")
    if minimum is not None and not (v > minimum if strict else v >= minimum):
        raise ControlDesignError(f"{where}: {name} must be {'>' if strict else '>='} {minimum:g}, got {value!r}")
    if maximum is not None and not (v < maximum if strict_max else v <= maximum):
        raise ControlDesignError(f"{where}: {name} must be {'<' if strict_max else '<='} {maximum:g}, got {value!r}")
    return v


def unstable_roots(c: np.ndarray) -> np.ndarray | None:
    """None if the monic quartic ``c`` = [1, a_3, a_2, a_1, a_0] is Hurwitz (module docstring),
    else its roots outside the open left half plane (all roots if rounding hides which)."""
    a3, a2, a1, a0 = (float(x) for x in c[1:])
    if a3 > 0 and a2 > 0 and a1 > 0 and a0 > 0 and a3 * a2 - a1 > 0 and a3 * a2 * a1 - a1 * a1 - a3 * a3 * a0 > 0:
        return None
    roots = np.roots(c)
    bad = roots[roots.real >= 0]
    return bad if bad.size else roots


def hurwitz_quartic(where: str, name: str, coefficients, rows: int | None = None) -> np.ndarray:
    """``coefficients`` [1, a_3, a_2, a_1, a_0] of a monic quartic with real, finite coefficients
    whose roots are all in the open left half plane, as a float array (5,) — or, with ``rows``,
    one row for all or one per joint, broadcast to (rows, 5)."""
    shapes = "(5,)" if rows is None else f"(5,) or ({rows}, 5)"
    if isinstance(coefficients, (str, bytes)):
        raise ControlDesignError(f"{where}: {name} must be {shapes} real numbers [1, a_3, a_2, a_1, a_0], got {coefficients!r}")
    try:
        arr = np.asarray(coefficients)
    except (TypeError, ValueError) as exc:
        raise ControlDesignError(f"{where}: {name} is not an array of numbers ({exc})") from None
    if arr.dtype.kind == "c":
        if np.any(arr.imag != 0):
            raise ControlDesignError(
                f"{where}: {name} has complex coefficients {arr.tolist()} — complex poles need their conjugates "
                "(a real polynomial); the imaginary parts are not dropped"
            )
        arr = arr.real
    if arr.dtype.kind not in "iuf" or arr.dtype == np.bool_:
        raise ControlDesignError(f"{where}: {name} must be real numbers, got {coefficients!r:.80} (dtype {arr.dtype})")
    arr = arr.astype(float)
    ok = arr.shape == (5,) or (rows is not None and arr.shape == (rows, 5))
    if not ok:
        raise ControlDesignError(
            f"{where}: {name} must have shape {shapes} (the monic quartic [1, a_3, a_2, a_1, a_0]), got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ControlDesignError(f"{where}: {name} must be finite, got {arr.tolist()}")
    c = arr if rows is None else np.broadcast_to(arr, (rows, 5))
    for i, row in enumerate(np.atleast_2d(c)):
        which = "" if arr.ndim == 1 else f" (row {i}, joint {i + 1})"
        if row[0] != 1.0:
            raise ControlDesignError(f"{where}: {name}{which} must be monic (leading coefficient 1), got {row.tolist()}")
        bad = unstable_roots(row)
        if bad is not None:
            raise ControlDesignError(
                f"{where}: {name}{which} = {row.tolist()} is not Hurwitz (Routh–Hurwitz): roots "
                f"{np.round(bad, 4).tolist()} 1/s are not in the open left half plane — the closed loop would be unstable"
            )
    return np.array(c, dtype=float)


def finite_gains(where: str, what: str, **gains) -> None:
    """Every array in ``gains`` finite, else ControlDesignError naming the gain and ``what`` caused it."""
    for name, g in gains.items():
        g = np.asarray(g, dtype=float)
        if not np.all(np.isfinite(g)):
            raise ControlDesignError(f"{where}: gain {name} = {g.tolist()} is not finite ({what})")


def configuration(where: str, robot, q) -> np.ndarray:
    """The design configuration q [rad] as a finite float array (dof,)."""
    n = robot.dof
    try:
        arr = np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise ControlDesignError(f"{where}: q must be a configuration of {n} joint angles [rad], got {q!r:.80}") from None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ControlDesignError(
            f"{where}: q must be a finite configuration of shape ({n},) [rad], got {arr.tolist()!r:.80} (shape {arr.shape})"
        )
    return arr
