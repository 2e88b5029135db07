# Quick start: `make run` (the main job on the default hand) and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test test-all lint docs sdist-check reproduce-check bench bench-sweep clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -q -e '.[test,docs,interop,optimize,viz,browser-test,objects]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/handsynth workspace

# The suite on two xdist workers (tests/conftest.py groups the tests that start processes of
# their own); the kernels are compiled once first and shared through their cache.
PYTEST_PARALLEL := -n 2 --dist loadgroup --durations=25

test: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m tests.compile_kernels
	$(BIN)/python -m pytest $(PYTEST_PARALLEL)

# Everything make test runs, and the long reproductions and full-length doc snippets behind
# the "slow" marker (the paper's tables on the full grid, the 600-evaluation optimization, the
# full Table 1 sweep).
test-all: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m tests.compile_kernels
	$(BIN)/python -m pytest $(PYTEST_PARALLEL) -m "slow or not slow"

reproduce-check: $(STAMP)
	$(BIN)/python -m pytest -m slow -s tests/slow

docs: $(STAMP)
	$(BIN)/python -m handsynth.cli.reference > docs/cli.md
	$(BIN)/mkdocs build --strict
	@echo "API reference and guides: build/site/index.html"

# Build the sdist, unpack it, and run its own tests against an install of it.
sdist-check: $(STAMP)
	$(BIN)/python -m pip install -q build
	rm -rf build/sdist-check && mkdir -p build/sdist-check
	$(BIN)/python -m build --sdist --outdir build/sdist-check .
	cd build/sdist-check && tar xzf handsynth-*.tar.gz && cd handsynth-*/ && \
	  $(PYTHON) -m venv .venv && .venv/bin/python -m pip install -q '.[test]' && \
	  .venv/bin/python -m pytest -q -p no:cacheprovider tests

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks

clean:
	rm -rf $(VENV) build dist src/*.egg-info .pytest_cache .ruff_cache

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_workspace.py --big

bench-sweep: $(STAMP)
	$(BIN)/python benchmarks/bench_sweep.py
