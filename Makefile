# Two entry points, each works on a bare machine: it creates .venv and installs what it needs.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
CORE   := $(VENV)/.core-installed
FULL   := $(VENV)/.test-installed

.PHONY: run test reproduce bench check-report clean

$(CORE): pyproject.toml
	@echo "installing rungait and its core dependencies into $(VENV) (first time only)"
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e .
	touch $@

$(FULL): pyproject.toml
	@echo "installing rungait with the test, baselines, dask and sim extras into $(VENV) (first time only)"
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
	$(BIN)/lint-imports
	$(BIN)/pytest

bench: $(FULL)
	$(BIN)/python benchmarks/bench_evaluate.py

# Open results/report.html in headless Chromium (Debian: apt-get install chromium), screenshot it, and fail if an
# image does not load, the page logs a console error or fetches anything from outside. Not part of `make test`.
check-report:
	test -f results/report.html || $(MAKE) run
	$(PYTHON) tools/check_report.py results/report.html --screenshot results/report_screenshot.png

clean:
	rm -rf $(VENV) results
