"""Review 16: the on-disk cache key of :func:`pitom.planning._driver.plan_dense` (task fuse). numba keys a cached
function by its own file's stamp, its bytecode and the pickled contents of its closure cells
(numba.core.caching._CacheImpl._index_key) — not by the sources of the kernels compiled into it. plan_dense calls
:func:`._driver.plan` and :func:`._dense.guarantee_round` (and, through them, _core, _lower, klc's constants,
pitom.path._compiled, pitom.robot._kernels): its closure must be exactly the driver's SOURCES_SHA256, the sha256 of
every one of those modules' current source, so that an edit of _dense.py alone recompiles it (measured once, a copy
of the package on an empty NUMBA_CACHE_DIR: docs/planning.md 3, review16). test_REVIEW5_DEFECT_driver_cache checks
the dispatchers it names; this checks every dispatcher defined in _driver, plan_dense, _end_cap and _peak_knots
among them."""

from __future__ import annotations

import hashlib

from pitom.path import _compiled as _pathc
from pitom.planning import _core, _dense, _driver, _lower, klc
from pitom.robot import _kernels


def _sha(module):
    with open(module.__file__, "rb") as fh:
        return hashlib.sha256(fh.read()).hexdigest()


def test_review16_every_driver_dispatcher_carries_the_sources_hash():
    own = {n: v for n, v in vars(_driver).items() if hasattr(v, "py_func") and v.py_func.__module__ == _driver.__name__}
    assert {"plan", "plan_dense", "_row", "_end_cap", "_peak_knots", "_knot_speed", "_tune_final"} <= set(own), own
    for name, disp in own.items():
        cells = [c.cell_contents for c in disp.py_func.__closure__ or ()]
        assert cells == [_driver.SOURCES_SHA256], (name, [type(c).__name__ for c in cells])
        assert type(disp._cache).__name__ == "FunctionCache", name  # cache=True (a NullCache otherwise)


def test_review16_the_hash_covers_the_modules_plan_dense_compiles_in():
    mods = (_kernels, _pathc, _core, _dense, _lower, klc)
    assert set(_driver.SOURCE_MODULES) == set(mods)
    assert _driver.SOURCES_SHA256 == "".join(_sha(m) for m in _driver.SOURCE_MODULES)  # the files as loaded
    # plan_dense reaches no other module's kernels: the dispatchers among its globals are the driver's own or
    # those modules'
    names = _driver.plan_dense.py_func.__code__.co_names
    for n in names:
        v = getattr(_driver, n, None)
        if v is not None and hasattr(v, "py_func"):
            assert v.py_func.__module__ in {m.__name__ for m in mods} | {_driver.__name__}, n
        if n == "_dense":
            assert v is _dense
