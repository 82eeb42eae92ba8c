"""A plan's copy of the driver's outputs as the bytes of its floats (task pycall2, issue 13 item 4): ``TVPPlanner._run``
copies the planner's output buffer as a bytearray, and the first read of ``klc`` / ``checkpoint_*`` makes float arrays
on that copy. The arrays must be those of a plan made alone, of the types the kernels were compiled for (float64,
C-contiguous, aligned; the KLC's writable, the checkpoints read-only), independent of the planner's buffer and of
other plans, and survive pickling a plan before and after the first read.
"""

from __future__ import annotations

import copy
import pickle

import numba
import numpy as np
import pytest

from pitom.planning import PlannerMode, TVPPlanner

from test_pycall import _record, _requests


def _fresh_type(a):
    """numba's type of a new float64 array of ``a``'s shape (what the kernels are compiled for)."""
    return numba.typeof(np.zeros(a.shape))


@pytest.mark.parametrize("mode", [PlannerMode.THESIS, PlannerMode.GUARANTEED])
def test_plan_arrays_are_of_the_kernels_types_and_the_plans_own(puma560, mode):
    planner = TVPPlanner(puma560, mode=mode)
    reqs = _requests(puma560, 10, 81)
    plans = [planner.plan(*r) for r in reqs]
    alone = [_record(TVPPlanner(puma560, mode=mode).plan(*r)) for r in reqs]
    packed_seen = 0
    for p in plans:
        packed = p.__dict__["_lazy"][4]
        if packed is not None:
            packed_seen += 1
            assert type(packed) is bytearray
            assert not np.shares_memory(np.frombuffer(packed), planner._out)
        klc = p.klc
        for arr in (klc._k, klc._v, klc._c, klc._cr):  # the kernel inputs (klc.values etc.: read-only views of them)
            assert arr.dtype == np.float64 and arr.flags.c_contiguous and arr.flags.aligned and arr.flags.writeable
            assert numba.typeof(arr) == _fresh_type(arr)
            assert not np.shares_memory(arr, planner._out)
        cpt = p.checkpoint_torque
        assert cpt.dtype == np.float64 and not cpt.flags.writeable
        assert not np.shares_memory(cpt, planner._out)
    assert packed_seen > 0  # the even-knot route (the bytes copy) is in the set
    assert [_record(p) for p in plans] == alone
    before = [_record(p) for p in plans]
    planner._out[:] = np.nan  # the planner's buffer rewritten: the plans keep theirs
    for r in reqs:
        planner.plan(*r)
    assert [_record(p) for p in plans] == before


@pytest.mark.parametrize("clone", [lambda p: pickle.loads(pickle.dumps(p)), copy.deepcopy], ids=["pickle", "deepcopy"])
def test_a_plan_cloned_before_or_after_its_first_read_reads_the_same(puma560, clone):
    planner = TVPPlanner(puma560, mode=PlannerMode.THESIS)
    reqs = _requests(puma560, 6, 82)
    for r in reqs:
        unread = planner.plan(*r)
        twin_unread = clone(unread)  # nothing read yet: the bytearray travels
        read = planner.plan(*r)
        want = _record(read)
        twin_read = clone(read)  # the arrays made on the first read travel
        planner.plan(*reqs[0])  # the planner's buffers rewritten
        assert _record(twin_unread) == want == _record(twin_read) == _record(unread)
