"""Series connection of filters (convolution of impulse responses), as in (4.20) and (4.25).

The realized kernel is the convolution of the realized stage kernels; the design response is the
product of the stage design responses; delays add (4.38)."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .base import FirFilter, Kernel, finite_array
from .errors import ShapingError


class Cascade(FirFilter):
    """``stages`` (a non-empty sequence of filters of one period) in series."""

    def __init__(self, stages: Sequence[FirFilter], *, name: str = "Cascade"):
        stages = tuple(stages)
        if not stages or not all(isinstance(s, FirFilter) for s in stages):
            raise ShapingError(f"{name}: stages must be a non-empty sequence of pitom filters")
        kernel = stages[0]._kernel
        for s in stages[1:]:
            kernel = kernel.convolve(s._kernel)
        # products of positive weights summing to 1: renormalize the last ulps away
        kernel = Kernel(lags=kernel.lags.copy(), weights=kernel.weights / np.sum(kernel.weights),
                        period=kernel.period)
        super().__init__(kernel, name)
        self.stages = stages

    @property
    def design_delay(self) -> float:
        """Sum of the stage design durations [s] (4.38)."""
        return float(sum(s.design_delay for s in self.stages))

    def design_frequency_response(self, f_hz) -> np.ndarray:
        """Product of the stage design responses."""
        f_hz = finite_array(f_hz, f"{self.name}.design_frequency_response", "f_hz")
        out = np.ones(np.shape(f_hz), dtype=complex)
        for s in self.stages:
            out = out * s.design_frequency_response(f_hz)
        return out
