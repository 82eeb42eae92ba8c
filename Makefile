# Quick start: `make demo` and `make test`; each creates .venv on first use.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-slow test-portable bench clean

# test-portable: the numerically sensitive tests (marker `portable`, tests/conftest.py) again as another
# x86-64 machine would compute them: numba kernels for a generic x86-64 CPU (own cache, so the normal one
# is not recompiled), OpenBLAS kernels without FMA (this kind of machine picks Haswell's), numpy's
# baseline SIMD loops instead of the AVX2/AVX-512 ones
PORTABLE_CORETYPE ?= Sandybridge
PORTABLE_ENV = NUMBA_CPU_NAME=generic NUMBA_CACHE_DIR=$(abspath $(VENV))/numba-generic \
	OPENBLAS_CORETYPE=$(PORTABLE_CORETYPE) NPY_DISABLE_CPU_FEATURES="X86_V3 X86_V4 AVX512_ICL AVX512_SPR"

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	MPLBACKEND=Agg $(BIN)/pitom demo --out demo-out

test: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest -q

test-portable: $(STAMP)
	MPLBACKEND=Agg $(PORTABLE_ENV) $(BIN)/python -m pytest -q -m 'portable and not slow'

test-slow: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest -q -m slow

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_sim_realtime.py

clean:
	rm -rf $(VENV) demo-out .pytest_cache
	find pitom -name __pycache__ -type d -prune -exec rm -rf {} +  # bytecode and numba caches (*.nbi, *.nbc)
