"""Moving averages: the SMA (4.23)/(4.24) and the double SMA (two SMAs in series, Section 4.2.1).

SMA design (continuous time, window T_m):
    h(t) = T_m⁻¹ [γ(t) − γ(t − T_m)]                                              (4.23)
    H(jω) = (1 − e^{−jωT_m}) / (jωT_m) = e^{−jωT_m/2} sinc(f T_m)                  (4.24)
(4.24) as printed reads j ω⁻¹ T_m⁻¹ [1 − e^{−jT_mω}], whose DC value is −1; the sign of j is
lost in the extraction — the magnitude is the same and the correct form is the one above.
|H| has zeros at f = k / T_m, k = 1, 2, ...

Realization at a period T: the window is n = floor(T_m/T + ½) samples (nearest, half up; a window
shorter than one period raises), realized window n T and first zero ``frequency_hz`` = 1/(nT). The
taps are the trapezoid rule [1/(2n), 1/n, ..., 1/n, 1/(2n)] on lags 0..n, so that each output
sample is *exactly* (4.23) with window nT applied to the piecewise-linear interpolation of the input
samples. Its discrete response e^{−jnθ} sin(nθ) cos θ / (n sin θ), θ = πfT, has the same zeros
k/(nT) as (4.24) plus one at the Nyquist frequency; delay nT, group delay nT/2, as (4.24).

Double SMA (windows T_1, T_2): h = h_1 * h_2, duration T_1 + T_2. Applied to a trapezoidal-velocity
profile (position C¹, acceleration piecewise constant) each SMA adds one order of smoothness: the
output has continuous 1st, 2nd and 3rd derivatives and a piecewise-constant 4th derivative
(jumps where the input's acceleration jumps, shifted by 0, T_1, T_2, T_1 + T_2), bounded by
(from y⁽⁴⁾ = D_1 D_2 q̈_in, D_i x = (x(t) − x(t − T_i))/T_i)
|q⁽⁴⁾| ≤ 4 max|q̈_in| / (T_1 T_2) and |q⁽³⁾| ≤ 2 max|q̈_in| / min(T_1, T_2).
:meth:`DoubleSma.derivatives` gives q, q̇, q̈, q⁽³⁾, q⁽⁴⁾ by central differences of the discrete
output (see there).
"""

from __future__ import annotations

import numpy as np

from .base import FirFilter, Kernel, check_positive, finite_array, samples
from .cascade import Cascade
from .errors import ShapingError


class Sma(FirFilter):
    """Simple moving average of ``window`` T_m [s] realized at ``period`` T [s] (see module
    docstring for the rounding and the taps)."""

    def __init__(self, period: float, window: float):
        T = check_positive("period", period, "Sma")
        Tm = check_positive("window", window, "Sma")
        if Tm < T:
            raise ShapingError(f"Sma: window {Tm:.6g} s is shorter than one sample ({T:.6g} s)")
        n = samples(Tm, T)
        taps = np.full(n + 1, 1.0 / n)
        taps[0] = taps[-1] = 0.5 / n
        super().__init__(Kernel(lags=np.arange(n + 1), weights=taps, period=T), "Sma")
        self.design_window = Tm
        self.window_samples = n

    @property
    def window(self) -> float:
        """Realized window n T [s]."""
        return self.window_samples * self.period

    @property
    def frequency_hz(self) -> float:
        """Realized first zero of |H|, 1/(nT) [Hz]."""
        return 1.0 / self.window

    @property
    def design_delay(self) -> float:
        return self.design_window

    def design_frequency_response(self, f_hz) -> np.ndarray:
        """(4.24) with the exact window T_m (sign of j corrected, see module docstring)."""
        f = finite_array(f_hz, "Sma.design_frequency_response", "f_hz")
        Tm = self.design_window
        return np.exp(-1j * np.pi * f * Tm) * np.sinc(f * Tm)


class DoubleSma(Cascade):
    """Two SMAs in series, windows ``window`` and ``second_window`` [s] (default: equal)."""

    #: derivatives are returned for the time t_k − DERIVATIVE_LAG_SAMPLES · period
    DERIVATIVE_LAG_SAMPLES = 2

    def __init__(self, period: float, window: float, second_window: float | None = None):
        first = Sma(period, window)
        second = Sma(period, window if second_window is None else second_window)
        super().__init__([first, second], name="DoubleSma")
        self._yhist: np.ndarray | None = None

    def reset(self, x0) -> None:
        super().reset(x0)
        # the output history at rest is the filter's output for x0 (what step returns while x0 is held), not x0:
        # Σ w·x0 rounds (1e-16 on puma560's joint 5), which left q̈ ≈ 7e-9 and q⁽⁴⁾ ≈ 1e-5 in step_derivatives at rest
        k, n = self._kernel, self.length + 1
        self._yhist = np.tile(k.weights @ self._buf[(self._pos - k.lags) % n], (5, 1))

    def step(self, x) -> np.ndarray:
        y = super().step(x)
        self._yhist = np.vstack([self._yhist[1:], y])
        return y

    def step_derivatives(self, x, *, order: int = 4) -> np.ndarray:
        """Streaming form of :meth:`derivatives`: feed one sample, get (order + 1, dof), the
        derivatives 0..order of the output at t_k − 2T."""
        self.step(x)
        return _central(self._yhist[None], self.period, order)[:, 0]

    def derivatives(self, x, *, order: int = 4) -> np.ndarray:
        """Filter ``x`` (N, dof) and return its derivatives 0..``order`` (≤ 4), shape
        (order + 1, N, dof), entry [m, k] the m-th derivative [unit/s^m] at time t_k − 2T.

        Central differences over the five output samples y[k−4..k] (at rest at x[0] before the
        start, as in streaming), centred at c = k − 2:
        q = y_c, q̇ = (y_{c+1} − y_{c−1})/2T, q̈ = (y_{c+1} − 2y_c + y_{c−1})/T²,
        q⁽³⁾ = [(y_{c+2} − y_{c−2}) − 2(y_{c+1} − y_{c−1})]/2T³,
        q⁽⁴⁾ = [(y_{c+2} + y_{c−2}) − 4(y_{c+1} + y_{c−1}) + 6y_c]/T⁴
        (summed by these symmetric pairs: where the five samples are equal, before the start and after
        the output rests, every derivative is exactly 0).
        Accuracy against the continuous-time double SMA y_c of the sampled signal (measured in
        tests/shaping on a TVP): each trapezoid SMA adds (T²/12)·ÿ to the output, so
        |q − y_c| ≤ (T²/6) max|y_c''|, |q̇ − ẏ_c| ≤ (T²/3) max|y_c⁽³⁾|,
        |q̈ − ÿ_c| ≤ (T²/4) max|y_c⁽⁴⁾|; q⁽³⁾ and q⁽⁴⁾ are exact where the output is one quartic
        piece over the 5-sample stencil (for a TVP: ≥ 2T from any jump of y_c⁽⁴⁾); next to a jump
        q⁽⁴⁾ is a weighted average of the values on both sides (never beyond them) and
        |q⁽³⁾ − y_c⁽³⁾| ≤ T max|y_c⁽⁴⁾|. All orders describe the same instant t_k − 2T, so
        the derivative delay is 2T on top of the filter's group delay.
        """
        y = self.apply(x)
        pad = np.repeat(y[:1], 4, axis=0)
        yp = np.vstack([pad, y])
        windows = np.stack([yp[i : i + y.shape[0]] for i in range(5)], axis=1)  # (N, 5, dof)
        return _central(windows, self.period, order)


def _central(windows: np.ndarray, T: float, order: int) -> np.ndarray:
    """windows (N, 5, dof) = y[k−4..k] → (order + 1, N, dof) derivatives at the centre."""
    if isinstance(order, (bool, np.bool_)) or not isinstance(order, (int, np.integer)) or not 0 <= order <= 4:
        raise ShapingError(f"DoubleSma.derivatives: order must be an integer in 0..4, got {order!r}")
    ym2, ym1, y0, yp1, yp2 = (windows[:, i] for i in range(5))
    # q⁽³⁾, q⁽⁴⁾ summed by the symmetric pairs (the same stencils): where the five samples are one float Y (at rest
    # before the start and after the output rests) the pair differences are 0 and fl(2Y − 8Y) = −fl(6Y), so both
    # are exactly 0; the left-to-right sum Y − 4Y + 6Y − 4Y + Y left the rounding of 3Y and 6Y, ≈ 1–3e-5 rad/s⁴
    # on the bundled robots (issue 11 leftovers; as the elastic feedforward's stencils, control/feedforward.py)
    out = [
        y0,
        (yp1 - ym1) / (2 * T),
        (yp1 - 2 * y0 + ym1) / T**2,
        ((yp2 - ym2) - 2 * (yp1 - ym1)) / (2 * T**3),
        ((yp2 + ym2) - 4 * (yp1 + ym1) + 6 * y0) / T**4,
    ]
    return np.stack(out[: order + 1])


__all__ = ["DoubleSma", "Sma"]
