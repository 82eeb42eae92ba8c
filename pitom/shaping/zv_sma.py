"""The thesis' ZV + SMA reference filter, (4.25)/(4.26).

    H(jω) = (1 + e^{−jωT_z})/2 · (1 − e^{−jωT_m})/(jωT_m)                               (4.25)
    T_m = 1/f_n1,  T_z = 1/(3 f_n1)                                                      (4.26)

(4.25) as printed has j/(2T_mω) where 1/(2jT_mω) is meant (DC gain −1 otherwise; same magnitude).
With (4.26) the SMA zeros sit at f_n1, 2 f_n1, ... and the ZV zero at 1/(2T_z) = 1.5 f_n1, so the
band f_n1..2 f_n1 is suppressed; the delay (duration) is T_m + T_z = 4/(3 f_n1) (Section 4.1.2),
twice that of an EI shaper at 1.5 f_n1 (2/(3 f_n1)). Realized as Zv(1.5 f_n1) → Sma(1/f_n1).
"""

from __future__ import annotations

import numpy as np

from .base import check_positive, finite_array
from .cascade import Cascade
from .impulse import Zv
from .moving_average import Sma


class ZvSma(Cascade):
    """ZV + SMA tuned by (4.26) to the first mode ``first_mode_hz`` f_n1 [Hz], at ``period`` [s]."""

    def __init__(self, period: float, first_mode_hz: float):
        f1 = check_positive("first_mode_hz", first_mode_hz, "ZvSma")
        zv = Zv(period, 1.5 * f1)          # T_z = 1/(2 · 1.5 f_n1) = 1/(3 f_n1)   (4.26)
        sma = Sma(period, 1.0 / f1)        # T_m = 1/f_n1                          (4.26)
        super().__init__([zv, sma], name="ZvSma")
        self.first_mode_hz = f1
        self.zv, self.sma = zv, sma

    def design_frequency_response(self, f_hz) -> np.ndarray:
        """(4.25) with the exact T_z, T_m of (4.26), written out (the product of the stages)."""
        w = 2.0 * np.pi * finite_array(f_hz, "ZvSma.design_frequency_response", "f_hz")
        Tz, Tm = 1.0 / (3.0 * self.first_mode_hz), 1.0 / self.first_mode_hz
        sma = np.exp(-0.5j * w * Tm) * np.sinc(w * Tm / (2.0 * np.pi))  # (1−e^{−jωTm})/(jωTm)
        return 0.5 * (1.0 + np.exp(-1j * w * Tz)) * sma
