"""Impulse shapers (input shaping technique, thesis Section 4.1.2): ZV (4.14)/(4.15), multi-mode ZV
(4.20)–(4.22), ZVD and Singhose's extra-insensitive (EI) shaper.

An impulse shaper h(t) = Σ a_i δ(t − t_i) with Σ a_i = 1 has the response H(jω) = Σ a_i e^{−jωt_i}
(4.16). The residual vibration of a second-order mode ω_n, ζ (ω_d = ω_n √(1 − ζ²)) after the last
impulse, relative to the unshaped step applied at the last impulse time t_N, is (Singer & Seering
1990; Singhose 2010)

    V(ω_n, ζ) = e^{−ζω_n t_N} | Σ_i a_i e^{(ζω_n + jω_d) t_i} |                      (residual)

Designs (``frequency_hz`` is the mode's natural frequency f_n = ω_n / 2π, T_d = 2π/ω_d its damped
period, K = exp(−ζπ/√(1 − ζ²))):

* ZV (4.14): a = [1, K]/(1 + K), t = [0, T_d/2]; with ζ = 0, (4.15) a = [½, ½] and T_z = 1/(2 f_n)
  (4.22). V = 0 at the design mode.
* ZVD: a = [1, 2K, K²]/(1 + K)², t = [0, T_d/2, T_d]; V = 0 and ∂V/∂ω = 0 at the design mode.
* EI (Singhose, Seering & Singer 1994/1997), tolerance V_tol: three impulses with V(ω_m) = V_tol,
  ∂V/∂ω(ω_m) = 0 and V = 0 at two frequencies ω_a < ω_m < ω_b. Undamped, the closed form
  a = [(1+V)/4, (1−V)/2, (1+V)/4], t = [0, T/2, T]; damped, the same seven equations are solved
  numerically from the undamped solution. Note V(ω_m) = V_tol by design (not 0); the zeros lie at
  ω_a, ω_b (undamped: ω_m(1 ± 0.1402) for V_tol = 5 %) and V ≤ V_tol on the insensitivity band.
* multi-mode ZV (4.20): the series connection of single-mode ZVs, delay Σ T_z,i (4.38).

Realization at a period T: each design time is rounded to the nearest sample
(:func:`pitom.shaping.base.samples`, error ≤ T/2); amplitudes are kept. A multi-mode ZV is the
convolution of its *realized* single-mode ZVs, so each realized notch is exact at 1/(2 n_i T).
Rounding moves |H(jω)| by at most ω Σ a_i |Δt_i| ≤ ωT/2 per single-mode shaper.

Rounding can detune a shaper badly when T is not small against the mode's period (an undamped ZV
with spacing error Δt keeps V = |sin(πfΔt)|, up to sin(πfT/2): 0.31 for Zv(0.002 s, 100 Hz), whose
T_z = 2.5 samples becomes 3). Every shaper therefore checks its *realized* residual at each design
mode (with the design damping) and raises :class:`ShapingError` when it exceeds the design's by
more than ``grid_tolerance`` (default :data:`GRID_TOLERANCE` = 0.05, the 5 % residual Singer &
Seering and Singhose use as "vibration-free"; pass a larger value, up to ``math.inf``, to accept a
detuned realization knowingly). At 500 Hz an undamped ZV meets 5 % up to ≈ 16 Hz.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import scipy.optimize as sopt

from .base import FirFilter, Kernel, check_damping, check_positive, finite_array, samples
from .errors import ShapingError


#: Default largest excess of the realized over the design residual vibration at a design mode
#: (fraction of an unshaped step's), see the module docstring.
GRID_TOLERANCE = 0.05


def check_grid_tolerance(value, where: str) -> float:
    """``grid_tolerance`` as float: a number ≥ 0 (``math.inf`` allowed: no check)."""
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ShapingError(f"{where}: grid_tolerance must be a number, got {value!r}") from exc
    if math.isnan(v) or v < 0.0:
        raise ShapingError(f"{where}: grid_tolerance must be ≥ 0 (inf: no check), got {value!r}")
    return v


def residual_vibration(amplitudes, times, frequency_hz, damping: float = 0.0) -> np.ndarray:
    """Percentage residual vibration V (see module docstring) of a mode with natural frequency
    ``frequency_hz`` [Hz] (any shape) and damping ratio ``damping`` after the impulse sequence
    (``amplitudes``, ``times`` [s], shape (J,)); relative to an unshaped step applied at the last
    impulse time t_N (Singer & Seering's convention; compared with an unshaped step at t = 0 the
    ratio is e^{ζω_n t_N} times larger), so 1 means "no better than no shaper"."""
    a = finite_array(amplitudes, "residual_vibration", "amplitudes")
    t = finite_array(times, "residual_vibration", "times")
    if a.ndim != 1 or a.size == 0 or a.shape != t.shape:
        raise ShapingError(
            f"residual_vibration: amplitudes and times must be non-empty 1-D of equal length, got "
            f"shapes {a.shape} and {t.shape}"
        )
    zeta = check_damping(damping, "residual_vibration")
    w = 2.0 * np.pi * finite_array(frequency_hz, "residual_vibration", "frequency_hz")
    s = np.multiply.outer(w, (zeta + 1j * math.sqrt(1.0 - zeta**2)) * (t - t[-1]))
    return np.abs(np.exp(s) @ a)


class ImpulseShaper(FirFilter):
    """An impulse shaper Σ a_i δ(t − t_i) realized on the grid of ``period`` [s].

    ``design_amplitudes``, ``design_times`` [s] are the exact continuous-time design;
    ``amplitudes``, ``times`` [s] the realized impulses (times multiples of the period)."""

    def __init__(self, period: float, design_amplitudes, design_times, *, name: str,
                 realized: Kernel | None = None):
        period = check_positive("period", period, name)
        a = finite_array(design_amplitudes, name, "amplitudes")
        t = finite_array(design_times, name, "times")
        if a.shape != t.shape or a.ndim != 1 or a.size == 0:
            raise ShapingError(f"{name}: amplitudes and times must be 1-D of equal length")
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(t))):
            raise ShapingError(f"{name}: amplitudes and times must be finite")
        if t[0] != 0.0 or np.any(np.diff(t) <= 0.0):
            raise ShapingError(f"{name}: times must start at 0 and increase, got {t!r}")
        self._design_amplitudes = a
        self._design_times = t
        if realized is None:
            lags = np.array([samples(ti, period) for ti in t], dtype=int)
            same = np.flatnonzero(np.diff(lags) == 0)
            if same.size:
                i = int(same[0])
                raise ShapingError(
                    f"{name}: impulses at t = {t[i]:.6g} s and {t[i + 1]:.6g} s fall on the same "
                    f"sample at period {period:.6g} s; the design frequency is too high for this "
                    f"period"
                )
            realized = Kernel(lags=lags, weights=a.copy(), period=period)
        super().__init__(realized, name)

    @property
    def amplitudes(self) -> np.ndarray:
        """Realized impulse amplitudes, shape (J,), summing to 1."""
        return self._kernel.weights.copy()

    @property
    def times(self) -> np.ndarray:
        """Realized impulse times [s], shape (J,), on the sample grid."""
        return self._kernel.lags * self.period

    @property
    def design_amplitudes(self) -> np.ndarray:
        return self._design_amplitudes.copy()

    @property
    def design_times(self) -> np.ndarray:
        """Exact (continuous-time) impulse times [s]."""
        return self._design_times.copy()

    @property
    def design_delay(self) -> float:
        """Duration of the exact design [s] (last design time)."""
        return float(self._design_times[-1])

    @property
    def max_time_rounding(self) -> float:
        """Largest |realized − design| impulse time [s] (≤ period / 2)."""
        return float(np.max(np.abs(self.times - self._design_times)))

    def design_frequency_response(self, f_hz) -> np.ndarray:
        """Continuous-time H(jω) = Σ a_i e^{−jωt_i} (4.16) of the exact design, ω = 2πf."""
        f = finite_array(f_hz, f"{self.name}.design_frequency_response", "f_hz")
        return np.exp(-2j * np.pi * np.multiply.outer(f, self._design_times)) @ self._design_amplitudes

    def residual(self, frequency_hz, damping: float = 0.0, *, design: bool = False) -> np.ndarray:
        """:func:`residual_vibration` of the realized (default) or exact design impulses."""
        if design:
            return residual_vibration(self._design_amplitudes, self._design_times, frequency_hz, damping)
        return residual_vibration(self.amplitudes, self.times, frequency_hz, damping)

    def _check_grid(self, modes, tolerance: float) -> None:
        """Raise when the realized residual at a design mode (f [Hz], ζ) exceeds the design's by
        more than ``tolerance`` (module docstring)."""
        for f, z in modes:
            real = float(self.residual(f, z))
            exact = float(self.residual(f, z, design=True))
            if real - exact > tolerance:
                raise ShapingError(
                    f"{self.name}: rounding the impulse times {np.round(self._design_times, 9).tolist()} s "
                    f"onto the {self.period:.6g} s grid ({self.times.tolist()} s) leaves a residual "
                    f"vibration of {real:.3g} at the design mode {f:.6g} Hz (design {exact:.3g}), more "
                    f"than grid_tolerance = {tolerance:.3g}; use a shorter period, or pass a larger "
                    f"grid_tolerance to accept the detuned shaper"
                )


def _k_and_damped_period(frequency_hz: float, damping: float) -> tuple[float, float]:
    root = math.sqrt(1.0 - damping**2)
    return math.exp(-damping * math.pi / root), 1.0 / (frequency_hz * root)


class Zv(ImpulseShaper):
    """Zero-vibration shaper (4.14) for a mode of natural frequency ``frequency_hz`` [Hz] and
    damping ratio ``damping`` in [0, 1); ζ = 0 gives (4.15) with T_z = 1/(2 f_n) (4.22)."""

    def __init__(self, period: float, frequency_hz: float, *, damping: float = 0.0,
                 grid_tolerance: float = GRID_TOLERANCE):
        f = check_positive("frequency_hz", frequency_hz, "Zv")
        z = check_damping(damping, "Zv")
        tol = check_grid_tolerance(grid_tolerance, "Zv")
        K, Td = _k_and_damped_period(f, z)
        self.frequency_hz = f
        self.damping = z
        # (4.14): α0 = 1/(1+K), α1 = K/(1+K), K = e^{−πζ/√(1−ζ²)}; T_z = T_d / 2
        super().__init__(period, [1.0 / (1.0 + K), K / (1.0 + K)], [0.0, 0.5 * Td], name="Zv")
        self._check_grid([(f, z)], tol)

    @property
    def realized_frequency_hz(self) -> float:
        """Natural frequency whose ZV the realized spacing n·T is exactly: 1/(2 n T √(1−ζ²))."""
        return 1.0 / (2.0 * self.times[-1] * math.sqrt(1.0 - self.damping**2))


class Zvd(ImpulseShaper):
    """Zero-vibration-and-derivative shaper: a = [1, 2K, K²]/(1+K)², t = [0, T_d/2, T_d]."""

    def __init__(self, period: float, frequency_hz: float, *, damping: float = 0.0,
                 grid_tolerance: float = GRID_TOLERANCE):
        f = check_positive("frequency_hz", frequency_hz, "Zvd")
        z = check_damping(damping, "Zvd")
        tol = check_grid_tolerance(grid_tolerance, "Zvd")
        K, Td = _k_and_damped_period(f, z)
        self.frequency_hz = f
        self.damping = z
        a = np.array([1.0, 2.0 * K, K * K]) / (1.0 + K) ** 2
        super().__init__(period, a, [0.0, 0.5 * Td, Td], name="Zvd")
        self._check_grid([(f, z)], tol)


def _ei_design(damping: float, tolerance: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """EI shaper for ω_n = 1 rad/s: (amplitudes, times [s·rad], zeros [rad/s]). Scale times by
    1/ω_n. Solves V(1) = V_tol, dV²/dω(1) = 0, G(ω_a) = G(ω_b) = 0 (complex), Σ a = 1."""
    V = tolerance
    root = math.sqrt(1.0 - damping**2)
    lam = damping + 1j * root
    delta = math.acos((1.0 - V) / (1.0 + V))  # undamped zeros at θ = π ± δ, θ = ω T/2
    a1 = 0.25 * (1.0 + V)
    if damping == 0.0:
        times = np.array([0.0, math.pi, 2.0 * math.pi])
        amps = np.array([a1, 0.5 * (1.0 - V), a1])
        return amps, times, np.array([1.0 - delta / math.pi, 1.0 + delta / math.pi])

    def G(w, a, t):
        return np.exp(lam * w * (t - t[-1])) @ a

    def dG(w, a, t):
        return (np.exp(lam * w * (t - t[-1])) * lam * (t - t[-1])) @ a

    def equations(p):
        A1, A3, t2, t3, wa, wb = p
        a = np.array([A1, 1.0 - A1 - A3, A3])
        t = np.array([0.0, t2, t3])
        g1 = G(1.0, a, t)
        ga, gb = G(wa, a, t), G(wb, a, t)
        return [
            abs(g1) ** 2 - V**2,
            (np.conj(g1) * dG(1.0, a, t)).real,
            ga.real, ga.imag, gb.real, gb.imag,
        ]

    # start from the undamped solution on the damped period, amplitudes weighted by K as for ZVD,
    # and follow the solution in damping steps of ≤ 0.05 (continuation) up to the requested ζ
    def guess(z):
        r = math.sqrt(1.0 - z**2)
        K = math.exp(-z * math.pi / r)
        a0 = np.array([a1, 0.5 * (1.0 - V) * K, a1 * K * K])
        a0 /= a0.sum()
        return [a0[0], a0[2], math.pi / r, 2.0 * math.pi / r,
                1.0 - delta / math.pi, 1.0 + delta / math.pi]

    nsteps = max(1, math.ceil(damping / 0.05))
    p = guess(damping / nsteps)
    completed = 0
    for i in range(1, nsteps + 1):
        z_i = damping * i / nsteps
        lam = z_i + 1j * math.sqrt(1.0 - z_i**2)
        sol = sopt.root(equations, p, method="hybr", tol=1e-13)
        if not np.all(np.isfinite(sol.x)) or float(np.max(np.abs(equations(sol.x)))) > 1e-10:
            break
        p = sol.x
        completed = i
    A1, A3, t2, t3, wa, wb = sol.x
    amps = np.array([A1, 1.0 - A1 - A3, A3])
    times = np.array([0.0, t2, t3])
    ok = (
        np.all(np.isfinite(sol.x))
        and completed == nsteps
        and float(np.max(np.abs(equations(sol.x)))) < 1e-10
        and np.all(amps > 0.0)
        and 0.0 < t2 < t3
        and 0.0 < wa < 1.0 < wb
    )
    if not ok:
        raise ShapingError(
            f"Ei: no extra-insensitive shaper found for damping {damping!r}, tolerance {tolerance!r}"
            f" ({sol.message})"
        )
    return amps, times, np.array([wa, wb])


#: Largest damping ratio for which :class:`Ei` is designed (Singhose's damped EI range, 0..0.3).
EI_MAX_DAMPING = 0.3


class Ei(ImpulseShaper):
    """Singhose's extra-insensitive shaper for a mode ``frequency_hz`` [Hz], ``damping`` ζ ≤ 0.3 and
    vibration ``tolerance`` V_tol (fraction, default 0.05 = 5 %), 0 < V_tol < 0.5.

    ``zero_frequencies_hz``: the two frequencies with zero residual vibration;
    ``insensitivity_band_hz``: (f_lo, f_hi) where V ≤ V_tol (design, same ζ); f_hi = inf when V
    stays ≤ V_tol up to 10 f (large ζ and V_tol)."""

    def __init__(self, period: float, frequency_hz: float, *, damping: float = 0.0,
                 tolerance: float = 0.05, grid_tolerance: float = GRID_TOLERANCE):
        f = check_positive("frequency_hz", frequency_hz, "Ei")
        tol = check_grid_tolerance(grid_tolerance, "Ei")
        z = check_damping(damping, "Ei")
        if z > EI_MAX_DAMPING:
            raise ShapingError(
                f"Ei: damping {damping!r} above the supported {EI_MAX_DAMPING} (the range of "
                f"Singhose's damped EI designs)"
            )
        V = check_positive("tolerance", tolerance, "Ei")
        if V >= 0.5:
            raise ShapingError(f"Ei: tolerance must be < 0.5, got {tolerance!r}")
        amps, tau, zeros = _ei_design(z, V)
        wn = 2.0 * math.pi * f
        self.frequency_hz = f
        self.damping = z
        self.tolerance = V
        self.zero_frequencies_hz = zeros * f
        super().__init__(period, amps, tau / wn, name="Ei")
        # at f the design has V = V_tol: the realized V may exceed it by grid_tolerance
        self._check_grid([(f, z)], tol)
        self.insensitivity_band_hz = self._band()

    def _band(self) -> tuple[float, float]:
        f = self.frequency_hz

        def excess(x):
            return float(self.residual(x * f, self.damping, design=True)) - self.tolerance

        za, zb = self.zero_frequencies_hz / f
        # walk away from each zero until V exceeds V_tol, then bisect (V is above V_tol at ω → 0
        # and, for the designs supported here, within a few times the design frequency)
        a = za
        while excess(a) <= 0.0:
            a *= 0.9
            if a < 1e-3:
                raise ShapingError("Ei: no lower edge of the insensitivity band found")
        lo = sopt.brentq(excess, a, za, xtol=1e-14)
        b = zb
        while excess(b) <= 0.0:
            b *= 1.1
            if b > 10.0:  # heavily damped, large V_tol: V stays below V_tol upwards
                return lo * f, math.inf
        hi = sopt.brentq(excess, zb, b, xtol=1e-14)
        return lo * f, hi * f


class MultiModeZv(ImpulseShaper):
    """Series connection (4.20) of single-mode ZVs at ``frequencies_hz`` (sequence, Hz), each with
    its ``damping`` (scalar or one per mode). Delay Σ T_z,i (4.38); the realization is the
    convolution of the realized single-mode ZVs; the realized residual of the whole convolution is
    checked at every mode against ``grid_tolerance``."""

    def __init__(self, period: float, frequencies_hz: Sequence[float], *, damping=0.0,
                 grid_tolerance: float = GRID_TOLERANCE):
        tol = check_grid_tolerance(grid_tolerance, "MultiModeZv")
        freqs = np.atleast_1d(finite_array(frequencies_hz, "MultiModeZv", "frequencies_hz"))
        if freqs.ndim != 1 or freqs.size == 0:
            raise ShapingError(
                f"MultiModeZv: frequencies_hz must be a non-empty 1-D sequence, got shape {freqs.shape}"
            )
        damp = finite_array(damping, "MultiModeZv", "damping")
        if damp.ndim > 1 or (damp.ndim == 1 and damp.shape != freqs.shape):
            raise ShapingError(
                f"MultiModeZv: damping must be a scalar or one value per mode ({freqs.size}), got "
                f"shape {damp.shape}"
            )
        damp = np.broadcast_to(damp, freqs.shape)
        stages = [Zv(period, fi, damping=zi, grid_tolerance=math.inf) for fi, zi in zip(freqs, damp)]
        self.stages = tuple(stages)
        # exact design: convolution of the exact impulse trains, coincident times merged
        a, t = np.array([1.0]), np.array([0.0])
        for s in stages:
            a = np.multiply.outer(a, s.design_amplitudes).ravel()
            t = np.add.outer(t, s.design_times).ravel()
        order = np.argsort(t, kind="stable")
        a, t = a[order], t[order]
        keep = np.concatenate([[True], np.diff(t) > 1e-12 * max(1.0, t[-1])])
        groups = np.cumsum(keep) - 1
        a = np.bincount(groups, weights=a)
        t = t[keep]
        kernel = stages[0]._kernel
        for s in stages[1:]:
            kernel = kernel.convolve(s._kernel)
        super().__init__(stages[0].period, a, t, name="MultiModeZv", realized=kernel)
        self._check_grid(list(zip(freqs.tolist(), damp.tolist())), tol)

    @property
    def max_time_rounding(self) -> float:
        """Bound on how far any realized impulse is from its design counterpart [s]: the sum of
        the single-mode roundings (each ≤ T/2)."""
        return float(sum(s.max_time_rounding for s in self.stages))
