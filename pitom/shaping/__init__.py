"""Reference filters for trajectory shaping (thesis Section 4.1.2, eqs (4.14)–(4.26)) and the path
distortion they cause (Figure 4.4).

All filters follow :class:`Filter`: streaming (``reset``/``step``) at their ``period`` and whole
arrays (``apply``), unit DC gain, ``delay`` (duration of the impulse response, as the thesis quotes
it) and ``group_delay`` (DC group delay), ``frequency_response`` (realized, discrete) and
``design_frequency_response`` (exact continuous-time design). Errors: :class:`ShapingError`.
:mod:`pitom.shaping.dynamic`: the dynamic input shaper (4.36) against the multi-mode ZV on the
linear model (4.2) (Figure 4.5).
"""

from .base import Filter, FirFilter, Kernel, samples
from .cascade import Cascade
from .distortion import PathDistortion, path_distortion, point_to_polyline
from .errors import ShapingError
from .impulse import Ei, ImpulseShaper, MultiModeZv, Zv, Zvd, residual_vibration
from .moving_average import DoubleSma, Sma
from .zv_sma import ZvSma

__all__ = [
    "Cascade",
    "DoubleSma",
    "Ei",
    "Filter",
    "FirFilter",
    "ImpulseShaper",
    "Kernel",
    "MultiModeZv",
    "PathDistortion",
    "ShapingError",
    "Sma",
    "Zv",
    "ZvSma",
    "Zvd",
    "path_distortion",
    "point_to_polyline",
    "residual_vibration",
    "samples",
]
