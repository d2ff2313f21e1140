# Two entry points, each works on a bare machine: it creates .venv and installs what it needs.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
CORE   := $(VENV)/.core-installed
FULL   := $(VENV)/.test-installed

.PHONY: run test reproduce bench clean

$(CORE): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e .
	touch $@

$(FULL): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[test,baselines,dask,sim]"
	touch $(CORE) $@

run: $(CORE)
	$(BIN)/rungait run --out results

reproduce: $(FULL)
	$(BIN)/rungait reproduce --out results/reproduce

test: $(FULL)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy src
	$(BIN)/pytest

bench: $(FULL)
	$(BIN)/python benchmarks/bench_evaluate.py

clean:
	rm -rf $(VENV) results
