"""The error type of :mod:`pitom.shaping`."""

from __future__ import annotations

from ..errors import PitomError


class ShapingError(PitomError, ValueError):
    """A reference filter cannot be built or fed as asked: non-positive or non-finite frequency,
    period or window, damping outside [0, 1), a window or impulse spacing shorter than one sample,
    NaN/inf samples, wrong array shapes, or streaming before :meth:`reset`."""
