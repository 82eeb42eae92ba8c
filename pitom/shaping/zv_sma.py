"""The thesis' ZV + SMA reference filter, (4.25)/(4.26).

    H(jω) = (1 + e^{−jωT_z})/2 · (1 − e^{−jωT_m})/(jωT_m)                               (4.25)
    T_m = 1/f_n1,  T_z = 1/(3 f_n1)                                                      (4.26)

(4.25) as printed has j/(2T_mω) where 1/(2jT_mω) is meant (DC gain −1 otherwise; same magnitude).
With (4.26) the SMA zeros sit at f_n1, 2 f_n1, ... and the ZV zero at 1/(2T_z) = 1.5 f_n1, so the
band f_n1..2 f_n1 is suppressed; the delay (duration) is T_m + T_z = 4/(3 f_n1) (Section 4.1.2),
twice that of an EI shaper at 1.5 f_n1 (2/(3 f_n1)). Realized as Zv(1.5 f_n1) → Sma(1/f_n1).

Grid check: the realized |H| at the three design zeros f_n1, 1.5 f_n1, 2 f_n1 (for an undamped mode
the residual vibration) must not exceed ``grid_tolerance`` (default 0.05, as for the impulse
shapers); at 500 Hz: 0.004 at f_n1 = 9.36 Hz, 0.020 at 40 Hz (SMA window 12.5 → 13 samples).
"""

from __future__ import annotations

import math

import numpy as np

from .base import check_positive, finite_array
from .cascade import Cascade
from .errors import ShapingError
from .impulse import GRID_TOLERANCE, Zv, check_grid_tolerance
from .moving_average import Sma


class ZvSma(Cascade):
    """ZV + SMA tuned by (4.26) to the first mode ``first_mode_hz`` f_n1 [Hz], at ``period`` [s]."""

    def __init__(self, period: float, first_mode_hz: float, *, grid_tolerance: float = GRID_TOLERANCE):
        f1 = check_positive("first_mode_hz", first_mode_hz, "ZvSma")
        tol = check_grid_tolerance(grid_tolerance, "ZvSma")
        zv = Zv(period, 1.5 * f1, grid_tolerance=math.inf)  # T_z = 1/(2 · 1.5 f_n1) = 1/(3 f_n1) (4.26)
        sma = Sma(period, 1.0 / f1)        # T_m = 1/f_n1                          (4.26)
        super().__init__([zv, sma], name="ZvSma")
        self.first_mode_hz = f1
        self.zv, self.sma = zv, sma
        zeros = np.array([1.0, 1.5, 2.0]) * f1
        realized = np.abs(self.frequency_response(zeros))
        if np.max(realized) > tol:
            i = int(np.argmax(realized))
            raise ShapingError(
                f"ZvSma: on the {self.period:.6g} s grid (T_z {zv.design_delay:.6g} → {zv.delay:.6g} s, "
                f"T_m {sma.design_window:.6g} → {sma.window:.6g} s) |H| at the design zero "
                f"{zeros[i]:.6g} Hz is {realized[i]:.3g}, more than grid_tolerance = {tol:.3g}; use a "
                f"shorter period, or pass a larger grid_tolerance to accept the detuned filter"
            )

    def design_frequency_response(self, f_hz) -> np.ndarray:
        """(4.25) with the exact T_z, T_m of (4.26), written out (the product of the stages)."""
        w = 2.0 * np.pi * finite_array(f_hz, "ZvSma.design_frequency_response", "f_hz")
        Tz, Tm = 1.0 / (3.0 * self.first_mode_hz), 1.0 / self.first_mode_hz
        sma = np.exp(-0.5j * w * Tm) * np.sinc(w * Tm / (2.0 * np.pi))  # (1−e^{−jωTm})/(jωTm)
        return 0.5 * (1.0 + np.exp(-1j * w * Tz)) * sma
