"""The Filter protocol and its one realization: a causal FIR filter on the sample grid.

Every reference filter of the thesis (Section 4.1.2) is a linear, time-invariant filter whose impulse
response is a non-negative measure of unit mass (so the DC gain is exactly 1 and |H(jω)| ≤ 1):

* impulse shapers (4.14)–(4.22): Σ a_i δ(t − t_i);
* the moving average (4.23): T_m⁻¹ [γ(t) − γ(t − T_m)];
* series connections of them (4.20), (4.25): convolutions.

At a period T the realized filter is y[k] = Σ_j w_j x[k − d_j] with integer lags d_j ≥ 0 and
weights w_j > 0, Σ w_j = 1 (:class:`Kernel`). The *design* is the exact continuous-time filter; the
realization puts impulse times on the grid by rounding to the nearest sample and rounds a moving-
average window to the nearest whole number of samples (see :func:`samples`).

Two delays, both in seconds, both of the realized filter:

* ``delay`` — the *duration* of the impulse response, max d_j · T: the time from the first to the
  last impulse, T_m for a moving average, the sum over a series connection (4.38). It is the delay
  the thesis quotes: T_z (4.22) for a ZV, 4(3 f_n1)⁻¹ for ZV+SMA with (4.26), 2(3 f_n1)⁻¹ for an EI
  at 1.5 f_n1. A rest-to-rest move filtered by the filter ends exactly ``delay`` later.
* ``group_delay`` — the DC group delay −dφ/dω at ω = 0, the first moment Σ w_j d_j T. A ramp
  (constant velocity) comes out shifted by exactly this much; for symmetric filters it is delay / 2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ..errors import is_real, shown
from .errors import ShapingError

#: Relative slack when rounding a time onto the grid, so that a time that is a whole number of
#: periods up to floating-point error (0.05 / 0.002 = 25.000000000000004) is not moved.
_GRID_SLACK = 1e-9


#: Up to this many products (taps × taps) a series connection uses np.convolve (every filter of the thesis' periods and
#: modes, to its rounding); above it the shift-and-add of the sparser kernel's impulses.
_DENSE_CONVOLVE_MAX = 10_000_000
_SHIFT_ADD_MAX = 64  # impulses of the sparser kernel up to which a long series connection shifts and adds


def check_positive(name: str, value: float, where: str) -> float:
    """Return ``value`` as float if it is a real number (not a string or a bool), finite and > 0, else raise
    :class:`ShapingError`."""
    if not is_real(value):  # (float("10") and float(True) would pass: a typo'd unit, a flag)
        raise ShapingError(f"{where}: {name} must be a number, got {shown(value)}")
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ShapingError(f"{where}: {name} must be a number, got {shown(value)}") from exc
    if not math.isfinite(v) or v <= 0.0:
        raise ShapingError(f"{where}: {name} must be finite and > 0, got {shown(value)}")
    return v


def check_damping(value: float, where: str) -> float:
    """Return the damping ratio ζ as float if it is a real number, finite and in [0, 1), else raise."""
    if not is_real(value):
        raise ShapingError(f"{where}: damping must be a number, got {shown(value)}")
    try:
        z = float(value)
    except (TypeError, ValueError) as exc:
        raise ShapingError(f"{where}: damping must be a number, got {shown(value)}") from exc
    if not math.isfinite(z) or z < 0.0 or z >= 1.0:
        raise ShapingError(f"{where}: damping ratio must be in [0, 1), got {shown(value)}")
    return z


def samples(time: float, period: float) -> int:
    """Nearest whole number of periods to ``time`` [s] (round half up): floor(time/period + 1/2).

    The rounding error is at most period / 2 (plus the 1e-9 relative slack that keeps exact grid
    times exact). ``time`` must be finite and ≥ 0, ``period`` finite and > 0."""
    period = check_positive("period", period, "samples")
    try:
        time = float(time)
    except (TypeError, ValueError) as exc:
        raise ShapingError(f"samples: time must be a number, got {shown(time)}") from exc
    if not math.isfinite(time) or time < 0.0:
        raise ShapingError(f"samples: time must be finite and ≥ 0, got {shown(time)}")
    ratio = time / period
    k = math.floor(ratio + 0.5)
    if abs(ratio - round(ratio)) <= _GRID_SLACK * max(1.0, abs(ratio)):
        k = round(ratio)
    return int(k)


@dataclass(frozen=True, eq=False)
class Kernel:
    """A realized FIR kernel: y[k] = Σ_j weights[j] · x[k − lags[j]].

    ``lags`` shape (J,) int, strictly increasing, ≥ 0 [samples]; ``weights`` shape (J,) float, > 0,
    summing to 1; ``period`` [s]."""

    lags: np.ndarray
    weights: np.ndarray
    period: float

    @staticmethod
    def from_dense(dense: np.ndarray, period: float) -> "Kernel":
        """Kernel from dense taps ``dense[d]`` (lag d); exact zeros are dropped."""
        dense = np.asarray(dense, dtype=float)
        lags = np.flatnonzero(dense)
        return Kernel(lags=lags, weights=dense[lags].copy(), period=period)

    def dense(self) -> np.ndarray:
        """Dense taps, shape (max lag + 1,)."""
        out = np.zeros(int(self.lags[-1]) + 1)
        np.add.at(out, self.lags, self.weights)
        return out

    def convolve(self, other: "Kernel") -> "Kernel":
        """The kernel of the series connection self → other (periods must match)."""
        if other.period != self.period:
            raise ShapingError(
                f"series connection: periods differ ({self.period!r} s vs {other.period!r} s)"
            )
        a, b = self.dense(), other.dense()
        if a.size * b.size <= _DENSE_CONVOLVE_MAX:
            return Kernel.from_dense(np.convolve(a, b), self.period)
        # long kernels (a slow mode: an SMA of 1/f_n1 = 1000 s is 500,000 taps): np.convolve is O(N·M), minutes.
        sparse, dense = (self, b) if self.lags.size <= other.lags.size else (other, a)
        if sparse.lags.size <= _SHIFT_ADD_MAX:  # a few impulses (a ZV, ZVD, EI): each shifts and adds the other's
            out = np.zeros(a.size + b.size - 1)  # dense taps, O(J·M), every tap a sum of ≤ J products
            for lag, w in zip(sparse.lags.tolist(), sparse.weights.tolist()):
                out[lag:lag + dense.size] += w * dense
            return Kernel.from_dense(out, self.period)
        # both dense (two long SMAs): by FFT, O((N + M) log(N + M)), each tap to ≈ ε of the largest; the weights are
        # > 0, so the support is exactly the lags' sums — the FFT of the two supports' indicators (integer counts,
        # rounding ≪ 0.5) keeps it, and the FFT's rounding noise elsewhere is no tap
        from scipy.signal import fftconvolve

        out = fftconvolve(a, b)
        support = fftconvolve((a != 0.0).astype(float), (b != 0.0).astype(float)) > 0.5
        out = np.where(support, out, 0.0)
        return Kernel.from_dense(out / out.sum(), self.period)


@runtime_checkable
class Filter(Protocol):
    """What every reference filter offers (all times in s, frequencies in Hz).

    Streaming: ``reset(x0)`` puts the filter at rest at x0 (shape (dof,)), then ``step(x)`` takes
    one sample per ``period`` and returns one. Arrays: ``apply(x)`` on time-first (N, dof) gives the
    same samples as ``reset(x[0])`` followed by N ``step`` calls."""

    period: float

    @property
    def delay(self) -> float: ...

    @property
    def group_delay(self) -> float: ...

    @property
    def design_delay(self) -> float: ...

    def reset(self, x0) -> None: ...

    def step(self, x) -> np.ndarray: ...

    def apply(self, x, *, settle: bool = False) -> np.ndarray: ...

    def frequency_response(self, f_hz) -> np.ndarray: ...

    def design_frequency_response(self, f_hz) -> np.ndarray: ...


class FirFilter:
    """A filter realized by a :class:`Kernel`; the base of every filter in this package.

    Subclasses give the kernel and their continuous-time design response. Streaming keeps the last
    max-lag + 1 inputs in a ring buffer; ``apply`` evaluates the same sum on whole arrays."""

    def __init__(self, kernel: Kernel, name: str):
        w = kernel.weights
        if not (np.all(w > 0.0) and abs(float(np.sum(w)) - 1.0) <= 1e-12):
            raise ShapingError(f"{name}: kernel weights must be > 0 and sum to 1, got {w!r}")
        self._kernel = kernel
        self._name = name
        self.period = kernel.period
        self._buf: np.ndarray | None = None
        self._pos = 0
        self._count = 0

    # -- description -------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self._name

    @property
    def kernel(self) -> Kernel:
        """The realized taps (a copy)."""
        k = self._kernel
        return Kernel(lags=k.lags.copy(), weights=k.weights.copy(), period=k.period)

    @property
    def length(self) -> int:
        """Max lag in samples (the realized ``delay`` / period)."""
        return int(self._kernel.lags[-1])

    @property
    def delay(self) -> float:
        """Duration of the realized impulse response [s] (see module docstring)."""
        return self.length * self.period

    @property
    def group_delay(self) -> float:
        """DC group delay Σ w_j d_j T of the realized filter [s]."""
        k = self._kernel
        return float(np.dot(k.weights, k.lags)) * self.period

    @property
    def dc_gain(self) -> float:
        """Σ w_j (1 up to rounding)."""
        return float(np.sum(self._kernel.weights))

    def frequency_response(self, f_hz) -> np.ndarray:
        """Realized response H(e^{j2πfT}) = Σ_j w_j e^{−j2πf d_j T} at frequencies ``f_hz`` [Hz]
        (any shape; same shape back, complex): what the streaming filter does to a sampled
        sinusoid."""
        f = finite_array(f_hz, f"{self._name}.frequency_response", "f_hz")
        k = self._kernel
        phase = -2j * np.pi * np.multiply.outer(f, k.lags * self.period)
        return np.exp(phase) @ k.weights

    def design_frequency_response(self, f_hz) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    # -- streaming ---------------------------------------------------------------------------
    def reset(self, x0) -> None:
        """Put the filter at rest at ``x0`` (shape (dof,)): all past inputs equal x0."""
        x0 = float_array(x0, f"{self._name}.reset", "x0")
        if x0.ndim != 1 or x0.size == 0:
            raise ShapingError(f"{self._name}.reset: x0 must have shape (dof,), got {x0.shape}")
        bad = np.flatnonzero(~np.isfinite(x0))
        if bad.size:
            raise ShapingError(f"{self._name}.reset: x0[{bad[0]}] is {x0[bad[0]]!r}")
        self._buf = np.tile(x0, (self.length + 1, 1))
        self._pos = 0
        self._count = 0

    def step(self, x) -> np.ndarray:
        """Feed one sample (shape (dof,)) and return the filtered sample (shape (dof,))."""
        if self._buf is None:
            raise ShapingError(f"{self._name}.step: call reset(x0) before the first step")
        x = float_array(x, f"{self._name}.step", f"sample {self._count}")
        if x.shape != self._buf.shape[1:]:
            raise ShapingError(
                f"{self._name}.step: sample {self._count} has shape {x.shape}, "
                f"expected {self._buf.shape[1:]}"
            )
        bad = np.flatnonzero(~np.isfinite(x))
        if bad.size:
            raise ShapingError(
                f"{self._name}.step: sample {self._count}, joint {bad[0]} is {x[bad[0]]!r}"
            )
        n = self.length + 1
        self._pos = (self._pos + 1) % n
        self._buf[self._pos] = x
        self._count += 1
        k = self._kernel
        return k.weights @ self._buf[(self._pos - k.lags) % n]

    # -- arrays ------------------------------------------------------------------------------
    def apply(self, x, *, settle: bool = False) -> np.ndarray:
        """Filter a time-first array ``x`` (N, dof), at rest at x[0] before the start.

        Returns (N, dof), the same as streaming after ``reset(x[0])`` (to floating-point rounding,
        ≤ 1e-12 relative). With ``settle=True`` the input is held at x[-1] for ``length`` more
        samples and (N + length, dof) is returned, so the output ends at rest at x[-1]."""
        x = _check_series(x, f"{self._name}.apply")
        L = self.length
        if settle:
            x = np.vstack([x, np.repeat(x[-1:], L, axis=0)])
        n = x.shape[0]
        padded = np.vstack([np.repeat(x[:1], L, axis=0), x])
        k = self._kernel
        y = np.zeros_like(x)
        for d, w in zip(k.lags, k.weights):
            y += w * padded[L - d : L - d + n]
        return y


def float_array(values, where: str, name: str) -> np.ndarray:
    """``values`` as a float array, or :class:`ShapingError` naming ``where`` and ``name`` when it
    is not numeric (strings, ragged nesting, None)."""
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ShapingError(f"{where}: {name} must be numeric, got {values!r:.60}") from exc


def finite_array(values, where: str, name: str) -> np.ndarray:
    """:func:`float_array` that also rejects NaN/inf, naming the first bad entry."""
    a = float_array(values, where, name)
    if not np.all(np.isfinite(a)):
        idx = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0]) if a.ndim else ()
        raise ShapingError(f"{where}: {name}{list(idx) if idx else ''} must be finite, got {a[idx]!r}")
    return a



def _check_series(x, where: str) -> np.ndarray:
    x = float_array(x, where, "x")
    if x.ndim != 2 or x.shape[0] == 0 or x.shape[1] == 0:
        raise ShapingError(f"{where}: expected a time-first array (N, dof), got shape {x.shape}")
    bad = np.argwhere(~np.isfinite(x))
    if bad.size:
        i, j = bad[0]
        raise ShapingError(f"{where}: sample {i}, joint {j} is {x[i, j]!r}")
    return x
