# Quick start: `make run` (the main job on the default hand) and `make test`.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test lint reproduce-check bench bench-sweep clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $(STAMP)

run: $(STAMP)
	$(BIN)/handsynth workspace

test: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest

reproduce-check: $(STAMP)
	$(BIN)/python -m pytest -m slow -s tests/slow

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/ruff format --check src tests benchmarks

clean:
	rm -rf $(VENV) build src/*.egg-info .pytest_cache .ruff_cache

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_workspace.py --big

bench-sweep: $(STAMP)
	$(BIN)/python benchmarks/bench_sweep.py
