"""Review 5 (merge of `speed`): the compiled driver's on-disk cache.

numba keys a cached function by its file's stamp, its bytecode and the pickled contents of its closure cells
(numba.core.caching._CacheImpl._index_key). At b99e834 ``plan``, ``_tune_final`` and ``_knot_speed`` held other
dispatchers in their closure: a dispatcher pickles with a per-process uuid, so their index key never matched and
the driver was compiled again in every new process (the first thesis plan of a process: 27.6 s against 0.47 s at
844d8ae, /tmp/r5/t0.py). And ``_row``, ``_tune_final``, ``_knot_speed`` — cached on their own, with the kernels of
_kernels/_compiled/_core/_dense compiled into them — did not carry the sources' sha256, so an edit of those
modules would have left them stale."""

from __future__ import annotations

from pitom.planning import _driver


def _cached_dispatchers():
    """The cached njit functions the driver calls (its closure cells and the module's dispatchers)."""
    found = {"plan": _driver.plan}
    for cell in _driver.plan.py_func.__closure__ or ():
        v = cell.cell_contents
        if hasattr(v, "py_func"):
            found[v.py_func.__name__] = v
    for name in ("_row", "_copy_row", "_event", "_bterms", "_tune_final", "_knot_speed"):
        v = getattr(_driver, name, None)
        if v is not None:
            found[name] = v
    return found


def test_REVIEW5_DEFECT_driver_closures_hold_only_the_source_hash():
    """Every cached function of the driver: its closure is exactly the sources' sha256 (a str pickles the same in
    every process, and an edit of a dependency changes it)."""
    found = _cached_dispatchers()
    assert {"plan", "_row", "_tune_final", "_knot_speed"} <= set(found)
    for name, disp in found.items():
        cells = [c.cell_contents for c in disp.py_func.__closure__ or ()]
        assert cells == [_driver.SOURCES_SHA256], (name, [type(c).__name__ for c in cells])
