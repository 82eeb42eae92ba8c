# Quick start: `make demo` and `make test`; each creates .venv on first use.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-slow test-portable bench clean browser

# test-portable: the numerically sensitive tests (marker `portable`, tests/conftest.py) again as another
# x86-64 machine would compute them: numba kernels for a generic x86-64 CPU (own cache, so the normal one
# is not recompiled), OpenBLAS kernels without FMA (this kind of machine picks Haswell's), numpy's
# baseline SIMD loops instead of the AVX2/AVX-512 ones
PORTABLE_CORETYPE ?= Sandybridge
PORTABLE_ENV = NUMBA_CPU_NAME=generic NUMBA_CACHE_DIR=$(abspath $(VENV))/numba-generic \
	OPENBLAS_CORETYPE=$(PORTABLE_CORETYPE) NPY_DISABLE_CPU_FEATURES="X86_V3 X86_V4 AVX512_ICL AVX512_SPR"

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet -e '.[test,bench]'
	touch $(STAMP)

# the default job: the thesis' Chapter 5 experiment (report: demo-out/index.html, record: demo-out/run.json)
demo: $(STAMP)
	MPLBACKEND=Agg $(BIN)/pitom demo --out demo-out

# headless Chromium for the report's browser test (Debian's chromium; needs root, skipped otherwise)
browser:
	@command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 || \
	  { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1 && \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends chromium; } || \
	  echo "make browser: no chromium and cannot install it (not root or no apt-get); the browser test will skip"

test: $(STAMP) browser
	MPLBACKEND=Agg $(BIN)/python -m pytest -q

test-portable: $(STAMP)
	MPLBACKEND=Agg $(PORTABLE_ENV) $(BIN)/python -m pytest -q -m 'portable and not slow'

test-slow: $(STAMP)
	MPLBACKEND=Agg $(BIN)/python -m pytest -q -m slow

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_sim_realtime.py

clean:
	rm -rf $(VENV) demo-out pitom-run .pytest_cache
	find pitom -name __pycache__ -type d -prune -exec rm -rf {} +  # bytecode and numba caches (*.nbi, *.nbc)
