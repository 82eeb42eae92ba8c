"""Typed errors of pitom.

Every failure raises a subclass of :class:`PitomError` whose message names what failed and where
(robot file and field, joint, segment, path parameter s, limit). Subclasses also derive from the
matching builtin (``ValueError`` for bad input, ``RuntimeError`` for a run that had to stop), so
callers that only know the builtins still catch them.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import FrozenInstanceError
from fractions import Fraction

import numpy as np


class PitomError(Exception):
    """Base class of every error pitom raises on purpose."""


class RobotFileError(PitomError, ValueError):
    """A robot file (TOML/URDF) is missing, malformed or physically inconsistent."""


class RobotModelError(PitomError, ValueError):
    """A call on a robot got arrays of the wrong shape, non-finite values or an unknown name."""


class PathError(PitomError, ValueError):
    """A geometric path cannot be built or evaluated (unreachable, singular, bad parameters)."""


class ZeroLengthPathError(PathError):
    """A segment shorter than the path stage's floor (start and end coincide to 1e-9 m/rad for Cartesian
    segments, 1e-12 rad for joint lines); the caller may drop it (pitom.motion reports an empty move)."""


class PlanningError(PitomError, ValueError):
    """A time law cannot be planned under the given limits (e.g. gravity alone exceeds a limit)."""


class ControlDesignError(PitomError, ValueError):
    """Controller gains cannot be designed as asked (e.g. a stability condition fails)."""


class SimulationError(PitomError, RuntimeError):
    """A simulation was configured inconsistently (periods, shapes, initial state)."""


class MotionError(PitomError, ValueError):
    """A motion program cannot be planned as asked (pitom.motion): an unreachable target, an
    impossible zone, a bad move. The message names the move (its index and its ``name``)."""


class FrozenResultError(PitomError, FrozenInstanceError):
    """An attribute of a frozen public result was assigned or deleted: the results of planning
    (``TVPPlan``, ``PlanReport`` and its ``Lowering`` s, ``KinematicLimitCurve``, ``ReferencePlan``, ``SCurvePlan``,
    ``JointSamples``, ``PerformanceMeasures``, ``PathDynamics``, ``BangBang``, ``AdmissibleRegion``; the KLC knot rule
    ``CurvatureKnots``, a planner cache key), of motion (``Trajectory``, ``MotionSegment``, ``MotionEvent`` and its
    ``detail``), the robot's ``IKSolutions``, the simulator's ``SimResult`` and the analysis' ``Vibration`` are fixed
    when they are made. The message names the class, the attribute and how to get a changed result; ``name`` is the
    attribute. (The frozen dataclasses a caller makes and passes in — moves, gains, options, limits, program text —
    keep dataclasses' own FrozenInstanceError: tests/planning/test_frozen_results_everywhere.py lists them.)

    One rule for all of them (issue 11): before, a Trajectory raised MotionError, the dataclasses
    ``dataclasses.FrozenInstanceError`` and a KinematicLimitCurve took the assignment. It is also a
    ``dataclasses.FrozenInstanceError``, hence an ``AttributeError``, so ``except AttributeError`` (what
    Python raises on a read-only attribute) and ``except FrozenInstanceError`` keep working; it is not a
    ``ValueError``: no input value is wrong, the object cannot change."""

    def __reduce__(self):  # pickle / copy keep the attribute's name (AttributeError keeps it outside __dict__)
        return type(self), self.args, {**self.__dict__, "name": self.name}


def frozen_result(remedy: str):
    """Class decorator: assignment to and deletion of any attribute of an instance raise
    :class:`FrozenResultError` naming the class, the attribute and ``remedy`` (how to get a changed
    result). Put it above ``@dataclass(frozen=True)`` (it replaces the dataclass' refusing
    ``__setattr__``/``__delattr__``) or on a plain class whose own code sets its fields through
    ``object.__setattr__`` / the instance dict. Pickle, copy and deepcopy restore the instance dict
    directly, so they work as before."""

    def refuse(cls):
        label = cls.__name__

        def __setattr__(self, name, value):
            raise FrozenResultError(f"{label} is frozen ('{name}' cannot be set): {remedy}", name=name)

        def __delattr__(self, name):
            raise FrozenResultError(f"{label} is frozen ('{name}' cannot be deleted): {remedy}", name=name)

        __setattr__.__qualname__ = f"{cls.__qualname__}.__setattr__"
        __delattr__.__qualname__ = f"{cls.__qualname__}.__delattr__"
        __setattr__.__doc__ = f"{label} is frozen: every assignment raises FrozenResultError ({remedy})."
        __delattr__.__doc__ = f"{label} is frozen: every deletion raises FrozenResultError ({remedy})."
        cls.__setattr__, cls.__delattr__ = __setattr__, __delattr__
        return cls

    return refuse


def is_real(x) -> bool:
    """Whether ``x`` is a real scalar as pitom's checks of a scalar quantity take it (a period, a speed, a zone, a
    horizon, a path option): an instance of :class:`numbers.Real` that is not a bool.

    Accepted: int, float, :class:`fractions.Fraction`, numpy integer and floating scalars (``np.int8``,
    ``np.float32``, ...). Refused: ``bool`` and ``np.bool_`` (``True`` is not a time), str and bytes (``"0.1"``
    would pass ``float()``), complex and numpy complex, :class:`decimal.Decimal`, 0-d arrays and every other
    object, and an int or Fraction too large for a float (``10 ** 400``). Finiteness and range are the caller's check
    (with its own error naming what and where).

    The one check of the path (``pitom.path.cartesian``), motion (``pitom.motion.moves``, the Executor) and
    control (``pitom.control.reference``) stages; the planner's hot-path scalar checks (``pitom.planning.tvp``)
    inline the same test."""
    if not isinstance(x, numbers.Real) or isinstance(x, (bool, np.bool_)):
        return False
    if type(x) is float:
        return True
    try:  # an int or a Fraction beyond a float's range (10 ** 400) is no quantity a float can hold: refused, so the
        float(x)  # caller's own typed error names it (math.isfinite would raise a bare OverflowError)
    except (OverflowError, ValueError, TypeError):
        return False
    return True


SHOWN_MAX = 80  # [characters] the longest shown value of a message (``shown``)
_DIGITS_SHOWN = 20  # an integer of more digits is shown by its digit count


def _digits(n: int) -> str:
    """The number of decimal digits of |n| as text (exact up to Python's str limit of an int, else "about N")."""
    n = abs(int(n))
    try:
        return str(len(str(n)))
    except ValueError:  # beyond sys.get_int_max_str_digits (4300 by default): str() refuses
        return f"about {int(n.bit_length() * math.log10(2)) + 1}"


def shown(value, limit: int = SHOWN_MAX) -> str:
    """``value`` as a typed error's message shows a refused value: ``repr(value)`` for an ordinary one, so a message
    reads as before; an integer of more than 20 digits as "an integer of N digits" (``10 ** 400``: "an integer of
    401 digits", where the repr printed all 401); a Fraction of such a numerator or denominator as "a Fraction of N/M
    digits"; a tuple or list by its first 10 items shown so; any text longer than ``limit`` characters cut there,
    with "… (K characters)" (a long string, a large container). Never raises: an object whose repr raises is shown by
    its type."""
    try:
        if isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_)):
            n = int(value)
            if abs(n) >= 10 ** _DIGITS_SHOWN:
                return f"{'a negative' if n < 0 else 'an'} integer of {_digits(n)} digits"
        elif isinstance(value, Fraction) and max(abs(value.numerator), value.denominator) >= 10 ** _DIGITS_SHOWN:
            return f"a Fraction of {_digits(value.numerator)}/{_digits(value.denominator)} digits"
        if type(value) in (tuple, list):  # its items shown so (repr's text for ordinary ones), at most 10 of them
            items = [shown(x, limit) for x in value[:10]] + (["…"] if len(value) > 10 else [])
            text = ", ".join(items) + ("," if type(value) is tuple and len(value) == 1 else "")
            text = f"({text})" if type(value) is tuple else f"[{text}]"
        else:
            text = repr(value)
    except Exception:  # (a user object's __repr__ or __int__ that raises: the type names it)
        return f"a {type(value).__name__}"
    if len(text) > limit:
        return f"{text[:limit]}… ({len(text)} characters)"
    return text
