"""Review 3 (numba's on-disk cache): the dense-check kernels of ``pitom/planning/_dense.py`` used to import the
shape-vector offsets ``I_SD0 … I_SC`` from ``pitom/planning/_core.py``. numba freezes a global into the machine
code and keys a function's on-disk cache by its own file's stamp and bytecode only, so after an edit of the
offsets in _core.py alone the cached _dense kernels kept the old offsets (shown by a copied package, a warm
cache and a swapped pair of offsets: positions 0.0636 instead of 0.0191). _dense now holds its own copy of
the offsets — an edit of it recompiles _dense — and this test keeps the two copies equal, so an edit of
_core alone fails here instead of running stale code."""

from __future__ import annotations

from pitom.planning import _core, _dense

NAMES = ("I_SD0", "I_SDF", "I_A1", "I_A2", "I_V", "I_SA", "I_SC")


def test_dense_shape_offsets_equal_the_cores():
    assert [getattr(_dense, n) for n in NAMES] == [getattr(_core, n) for n in NAMES]
    assert sorted(getattr(_core, n) for n in NAMES) == list(range(7))


def test_dense_does_not_import_compiled_globals_from_core():
    import inspect
    src = inspect.getsource(_dense)
    assert "from ._core import" not in src and "from pitom.planning._core import" not in src
