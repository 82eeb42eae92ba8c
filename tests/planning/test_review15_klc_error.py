"""Review 15: KLCDipError (a public PlanningError with ``s``) pickles and copies. Its ``__init__(s, message)`` made
BaseException's ``__reduce__`` (``cls(message)``) a TypeError for pickle, copy.copy and copy.deepcopy — the defect
review 15 found in pitom.motion's PieceRefused/CheckFailed (tests/motion/test_review15_errors_events.py)."""

from __future__ import annotations

import copy
import pickle

import pytest

from pitom.errors import PlanningError
from pitom.planning.klc import KinematicLimitCurve, KLCDipError


@pytest.mark.parametrize("clone", [lambda e: pickle.loads(pickle.dumps(e)), copy.copy, copy.deepcopy],
                         ids=["pickle", "copy", "deepcopy"])
def test_klc_dip_error_survives_pickle_and_copy(clone):
    with pytest.raises(KLCDipError) as info:
        KinematicLimitCurve([0.0, 0.5, 1.0], [1.0, -1.0, 1.0], 0)  # a spline through a negative value dips
    exc = info.value
    got = clone(exc)
    assert type(got) is KLCDipError and isinstance(got, PlanningError)
    assert got.s == exc.s == 0.5 and str(got) == str(exc) and got.args == exc.args
