"""The segment protocol every geometric path of pitom follows, and the path-parameter checks.

A segment is q = f(s), s ∈ [0, 1], with f'(s) and f''(s) as the phase-plane planner needs them
((5.2): q̇ = f' ṡ, q̈ = f' s̈ + f'' ṡ²). ``evaluate(s)`` returns ``(q, dq_ds, d2q_ds2)``: for a
scalar s each of shape (dof,), for s of shape (N,) each of shape (N, dof) (time-first). s outside
[0, 1] or NaN raises :class:`~pitom.errors.PathError`. Units: rad (joint angles); s is
dimensionless.
"""

from __future__ import annotations

import abc
import math

import numpy as np

from ..errors import PathError
from ..robot.model import Robot


def real_array(x, what: str) -> np.ndarray:
    """x as a float array if it holds real numbers (ints or floats, numpy or Python); else PathError.

    Strings, bytes, booleans, complex numbers, None, other objects and ragged nestings are refused
    (np.asarray(..., float) would parse "0.5", turn True into 1 and raise bare errors on the rest).
    """
    if isinstance(x, (str, bytes)):
        raise PathError(f"{what}, got the string {x!r}")
    try:
        arr = np.asarray(x)
    except (TypeError, ValueError) as exc:
        raise PathError(f"{what}, got {type(x).__name__} that is not a regular array ({exc})") from None
    if arr.size == 0 and arr.dtype.kind in "fO":
        return arr.astype(float)  # [] and np.array([]) are empty float arrays
    if arr.dtype.kind not in "iuf":
        raise PathError(f"{what}, got {type(x).__name__} of dtype {arr.dtype} ({np.ravel(arr)[:3].tolist()!r}...)")
    return arr.astype(float)


def check_scalar(x, what: str) -> float:
    """x as a float if it is one real number (a 0-d array or Python / numpy scalar); else PathError."""
    arr = real_array(x, f"{what} must be a real number")
    if arr.ndim != 0:
        raise PathError(f"{what} must be a real number (a scalar), got shape {arr.shape}")
    return float(arr)


def check_s(s, where: str) -> tuple[np.ndarray, bool]:
    """s as a float array of shape (N,) and whether it was a scalar; PathError if NaN or outside [0, 1].

    N = 0 (an empty array) is allowed and gives empty (0, dof) results.
    """
    arr = real_array(s, f"{where}: s must be a real number or a 1-D array of them in [0, 1]")
    scalar = arr.ndim == 0
    if arr.ndim > 1:
        raise PathError(f"{where}: s must be a scalar or a 1-D array (N,), got shape {arr.shape}")
    arr = np.atleast_1d(arr)
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise PathError(f"{where}: s[{bad[0]}] is {arr[bad[0]]}; s must be a finite number in [0, 1]")
    out = np.flatnonzero((arr < 0.0) | (arr > 1.0))
    if out.size:
        raise PathError(f"{where}: s[{out[0]}] = {arr[out[0]]!r} is outside [0, 1]; clip s to [0, 1] before evaluating")
    return arr, scalar


def check_vector(x, n: int | None, what: str) -> np.ndarray:
    """x as a read-only float vector of shape (n,) (any length if n is None), finite; else PathError."""
    if type(x) is np.ndarray and x.dtype == np.float64 and x.ndim == 1 and (n is None or x.shape == (n,)) \
            and all(map(math.isfinite, x.tolist())):  # the common case (the planner's joint vectors), as below
        arr = x.copy()
        arr.setflags(write=False)
        return arr
    arr = real_array(x, f"{what} must be a vector of real numbers").copy()
    if arr.ndim != 1 or (n is not None and arr.shape != (n,)):
        raise PathError(f"{what} must have shape ({n if n is not None else 'dof'},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise PathError(f"{what} has non-finite entries (NaN/inf): {arr}")
    arr.setflags(write=False)
    return arr


class Segment(abc.ABC):
    """A geometric path q = f(s), s ∈ [0, 1] (abstract)."""

    dof: int
    robot = None  # the Robot whose joint range the segment was checked against (None: unchecked)

    @abc.abstractmethod
    def evaluate(self, s):
        """(q, dq/ds, d²q/ds²) [rad, rad, rad] at s; shapes (dof,) for scalar s, (N, dof) for s (N,)."""

    @abc.abstractmethod
    def sub(self, s0: float, s1: float) -> "Segment":
        """The part s ∈ [s0, s1] of this segment as a segment of the same kind over [0, 1]."""

    @property
    def q_start(self) -> np.ndarray:
        """f(0) [rad], shape (dof,)."""
        return self.evaluate(0.0)[0]

    @property
    def q_end(self) -> np.ndarray:
        """f(1) [rad], shape (dof,)."""
        return self.evaluate(1.0)[0]

    def check_range(self, robot) -> None:
        """PathError naming s and the joint if the segment leaves ``robot``'s joint range [q_min, q_max] (1e-12 rad
        slack). This default samples 201 even s (a segment type of one's own); JointLine and JointBezier check
        exactly, and the Cartesian segments check at construction against the robot they are solved for.
        :func:`pitom.planning.plan_segment` calls it for a segment not checked against the planning robot."""
        check_range_sampled(self, robot, type(self).__name__)

    def _shape(self, scalar: bool, *arrays):
        if scalar:
            return tuple(a[0] for a in arrays)
        return arrays

    def _check_sub(self, s0, s1):
        """(s0, s1) as floats with 0 ≤ s0 < s1 ≤ 1; PathError otherwise."""
        where = f"{type(self).__name__}.sub"
        s0, s1 = check_scalar(s0, f"{where}: s0"), check_scalar(s1, f"{where}: s1")
        for v in (s0, s1):
            if not np.isfinite(v) or v < 0.0 or v > 1.0:
                raise PathError(f"{where}: s = {v} is outside [0, 1]")
        if not s1 > s0:
            raise PathError(f"{where}: need s0 < s1, got {s0}, {s1}")
        return s0, s1


def check_robot(robot, name: str, *, optional: bool = False) -> None:
    """PathError naming the segment ``name`` unless ``robot`` is a pitom Robot (or None where ``optional``)."""
    if (robot is None and optional) or isinstance(robot, Robot):
        return
    raise PathError(f"{name}: robot must be a pitom Robot (pitom.load_robot){' or None' if optional else ''}, got "
                    f"{type(robot).__name__} {robot!r:.60}")


def joint_states(path, s, sd, sdd):
    """(q, q̇, q̈) (N, dof) along ``path`` at path states s, ṡ, s̈ (N,) (s clipped to [0, 1] for rounding):
    q = f(s), q̇ = f′ṡ, q̈ = f′s̈ + f″ṡ² (5.2)."""
    q, dq, ddq = path.evaluate(np.clip(s, 0.0, 1.0))
    return q, dq * sd[:, None], dq * sdd[:, None] + ddq * (sd * sd)[:, None]


def check_range_sampled(path, robot, name: str, n: int = 201) -> None:
    """PathError naming s and the joint where ``path`` (anything with ``evaluate``) leaves ``robot``'s joint range
    on ``n`` even s (1e-12 rad slack): the check for paths without an exact one (a user's path type)."""
    s = np.linspace(0.0, 1.0, n)
    q = np.asarray(path.evaluate(s)[0], dtype=float).reshape(n, -1)
    lo, hi = np.asarray(robot.limits.q_min, dtype=float), np.asarray(robot.limits.q_max, dtype=float)
    viol = np.maximum(q - hi, lo - q)
    if viol.max() > 1e-12:
        k, j = np.unravel_index(int(np.argmax(viol)), viol.shape)
        lim = hi[j] if q[k, j] > hi[j] else lo[j]
        raise PathError(f"{name} ({robot.name}) at s = {s[k]:.6g}: joint {j + 1} = {q[k, j]:.6f} rad leaves its range "
                        f"(limit {lim:.6f} rad; checked on {n} even s)")

